"""A flight stepped one output sample at a time, its commands coming from outside.

This is the simulator node's core: the same physics, actuators, faults, gusts and IMU as
:func:`swift_sim.flight.simulate`, but the controller is not in the loop. Each
:meth:`FlightStepper.step` takes the latest command (held for the sample: a zero-order
hold), adds the scenario's pilot excitation, and advances ``decimation`` physics steps.
Faults can be set and cleared while flying (the inject_fault service).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from swift_sim.actuators import FAULT_KINDS, NO_FAULT, Fault, actuators_step, fault_arrays
from swift_sim.airframe import SURFACES, SWIFT, Airframe
from swift_sim.dynamics import N_STATES, P, R, U, rk4_step, specific_force
from swift_sim.excitation import excitation_signal
from swift_sim.flight import OK, STATUS, _state_status
from swift_sim.jit import JIT
from swift_sim.scenario import Scenario
from swift_sim.trim import trim
from swift_sim.turbulence import dryden_gusts

#: Pilot excitation is computed this many physics steps at a time (it is a function of time).
_EXCITATION_CHUNK = 4096


# entered from Python once a sample, without the interpreter lock (JIT's nogil)
@numba.njit(**JIT)
def _advance(
    x: np.ndarray,
    pos: np.ndarray,
    base: np.ndarray,
    excitation: np.ndarray,
    gusts: np.ndarray,
    k0: int,
    n: int,
    dt_s: float,
    kind: np.ndarray,
    start: np.ndarray,
    value: np.ndarray,
    held: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    a: Airframe,
    cmd: np.ndarray,
    rec: np.ndarray,
    work: np.ndarray,
) -> int:
    """``n`` physics steps from step ``k0`` with the base command held, as
    :func:`swift_sim.flight.run_kernel` does. The sample is taken at the first step:
    ``rec`` = specific force (3), command sent (4), surface positions (4)."""
    nu = cmd.shape[0]
    for j in range(n):
        k = k0 + j
        for i in range(nu):
            cmd[i] = min(max(base[i] + excitation[j, i], lo[i]), hi[i])
        actuators_step(pos, cmd, k * dt_s, kind, start, value, held, lo, hi, a, dt_s)
        if j == 0:
            ax, ay, az = specific_force(x, pos, gusts[j], a)
            rec[0], rec[1], rec[2] = ax, ay, az
            for i in range(nu):
                rec[3 + i] = cmd[i]
                rec[3 + nu + i] = pos[i]
        rk4_step(x, pos, gusts[j], a, dt_s, work)
        status = _state_status(x, gusts[j + 1])
        if status != OK:
            return status
    return OK


@dataclass
class Sample:
    """One output sample: time (s), state (12), IMU measured and clean (6, body FRD, SI),
    the command sent to the servos and the positions they reached (4), active faults (4)."""

    t_s: float
    state: np.ndarray
    imu: np.ndarray
    imu_clean: np.ndarray
    command: np.ndarray
    actual: np.ndarray
    fault_active: np.ndarray


class FlightStepper:
    """Fly ``scenario`` (its controller is ignored: commands come from outside) from trim.

    The IMU model needs ``noise_std`` (an SNR needs the whole flight's signal power, which a
    live simulator does not know in advance).
    """

    def __init__(self, scenario: Scenario, airframe: Airframe = SWIFT) -> None:
        if scenario.imu.snr_db is not None:
            raise ValueError('a live flight needs an IMU noise_std, not an snr_db')
        sc = scenario
        self.scenario = sc
        self.airframe = airframe
        self.trim = trim(sc.airspeed_mps, sc.altitude_m, airframe=airframe)
        self.dt_s = 1.0 / sc.physics_rate_hz
        self.decimation = sc.decimation
        self.n_steps = sc.n_steps
        seeds = np.random.SeedSequence(sc.seed).spawn(2)
        rng_turb, self._rng_imu = (np.random.default_rng(s) for s in seeds)
        gusts = dryden_gusts(self.n_steps, self.dt_s, sc.airspeed_mps, sc.turbulence, rng_turb)
        # the same draws as simulate(); the last row repeated for the status check after it
        self._gusts = np.vstack([gusts, gusts[-1:]])
        self._noise_std = sc.imu.noise_std_for(np.zeros((0, 6)))
        self._bias = np.asarray(sc.imu.bias)
        self._kind, self._start, self._value = fault_arrays(sc.faults)
        self._held = np.full(len(SURFACES), np.nan)
        self._lo, self._hi = airframe.limits()
        self.x = self.trim.state_in_gust(gusts[0])
        self.pos = self.trim.u.copy()
        self._k = 0
        self._exc_k0 = -1
        self._exc = np.zeros((0, len(SURFACES)))
        self._work = np.empty((5, N_STATES))
        self._cmd = np.empty(len(SURFACES))
        self._rec = np.empty(3 + 2 * len(SURFACES))
        self.status = STATUS[OK]

    @property
    def t_s(self) -> float:
        """Sim time of the next sample (s)."""
        return self._k * self.dt_s

    @property
    def airspeed_mps(self) -> float:
        """The forward airspeed (body x, m/s) at :attr:`t_s`: what a pitot reads, and what a
        law on the airspeed feeds back (:func:`swift_sim.flight.run_kernel`'s rule)."""
        return float(self.x[U] - self._gusts[self._k, 0])

    @property
    def u_trim(self) -> np.ndarray:
        """The trim command (what is held when no command arrives)."""
        return self.trim.u.copy()

    @property
    def finished(self) -> bool:
        """True when the flight's duration is flown or it ended (see ``status``)."""
        return self.status != STATUS[OK] or self._k + self.decimation > self.n_steps

    def faults(self) -> list[Fault]:
        """The faults now scheduled or active."""
        names = {v: k for k, v in FAULT_KINDS.items()}
        return [
            Fault(s, names[int(self._kind[i])], float(self._start[i]), float(self._value[i]))
            for i, s in enumerate(SURFACES)
            if self._kind[i] != NO_FAULT
        ]

    def set_fault(self, fault: Fault) -> None:
        """Schedule ``fault`` on its surface (replacing any there); LOE 0 clears it."""
        i = SURFACES.index(fault.surface)
        if fault.clears:
            self._kind[i], self._start[i], self._value[i] = NO_FAULT, np.inf, 0.0
        else:
            self._kind[i] = FAULT_KINDS[fault.kind]
            self._start[i], self._value[i] = fault.start_s, fault.value
        self._held[i] = np.nan

    def _excitation(self, k: int, n: int) -> np.ndarray:
        if not (self._exc_k0 <= k and k + n <= self._exc_k0 + len(self._exc)):
            t = (k + np.arange(_EXCITATION_CHUNK + n)) * self.dt_s
            self._exc = excitation_signal(self.scenario.maneuvers, t)
            self._exc_k0 = k
        j = k - self._exc_k0
        return self._exc[j : j + n]

    def step(self, command: np.ndarray | None) -> Sample:
        """The sample at :attr:`t_s` under ``command`` (4; None = hold trim), then advance.

        RuntimeError once the flight is finished (see :attr:`status`)."""
        if self.finished:
            raise RuntimeError(f'the flight is over at t = {self.t_s:.3f} s: {self.status}')
        base = self.u_trim if command is None else np.asarray(command, dtype=float)
        if base.shape != (len(SURFACES),) or not np.isfinite(base).all():
            raise ValueError(f'command must be 4 finite numbers, got {base.tolist()}')
        k, n = self._k, self.decimation
        state = self.x.copy()
        rec = self._rec
        exc, gusts = self._excitation(k, n), self._gusts[k : k + n + 1]
        status = _advance(
            self.x,
            self.pos,
            base,
            exc,
            gusts,
            k,
            n,
            self.dt_s,
            self._kind,
            self._start,
            self._value,
            self._held,
            self._lo,
            self._hi,
            self.airframe,
            self._cmd,
            rec,
            self._work,
        )
        t = k * self.dt_s
        cmd, actual = rec[3:7].copy(), rec[7:11].copy()
        clean = np.concatenate([rec[:3], state[P : R + 1]])
        imu = clean + self._rng_imu.standard_normal(6) * self._noise_std + self._bias
        active = (self._kind != NO_FAULT) & (t >= self._start)
        self._k += n
        if status != OK:
            self.status = STATUS[status]
        return Sample(t, state, imu, clean, cmd, actual, active)
