"""Simulate one flight: a :class:`~swift_sim.scenario.Scenario` in, a :class:`Flight` out.

The whole flight loop (controller, faults, servos, RK4, IMU, status checks) runs in one numba
kernel; pilot inputs and gusts are precomputed with numpy/scipy. A flight that diverges ends
at the first bad step with a status and the time: the arrays stop at the last valid sample,
they never carry NaN as if valid.

File format (one flight = one ``.npz``, written by :meth:`Flight.save`): arrays ``t_s`` (N),
``state`` (N, 12, see ``STATE_NAMES``), ``imu`` and ``imu_clean`` (N, 6: ax, ay, az m/s^2 and
p, q, r rad/s, body FRD), ``command`` and ``actual`` (N, 4: elevator, aileron, rudder rad,
throttle 0..1), ``wind`` (N, 3 body gust m/s), ``fault_active`` (N, 4 bool), and a JSON string
``meta`` with the scenario, the status, the end time and the format version.
"""

from __future__ import annotations

from dataclasses import dataclass
import json
import math
from pathlib import Path

import numba
import numpy as np

from swift_sim.actuators import actuators_step, fault_arrays
from swift_sim.aerodynamics import air_data
from swift_sim.airframe import SURFACES, SWIFT, Airframe
from swift_sim.dynamics import (
    N_STATES,
    PD,
    STATE_NAMES,
    P,
    Q,
    R,
    U,
    V,
    W,
    rk4_step,
    specific_force,
)
from swift_sim.excitation import excitation_signal
from swift_sim.feedback import feedback_command
from swift_sim.imu import IMU_CHANNELS
from swift_sim.jit import JIT
from swift_sim.scenario import Scenario
from swift_sim.trim import trim
from swift_sim.turbulence import dryden_gusts

FORMAT_VERSION = 1

#: Flight status codes of the kernel and their names.
STATUS: tuple[str, ...] = ('ok', 'non_finite_state', 'ground_contact', 'loss_of_control')
OK, NON_FINITE, GROUND, LOSS_OF_CONTROL = range(4)
#: Loss-of-control envelope (stall, spin, tumble): beyond it the model is no longer valid.
MAX_ABS_ALPHA_RAD = math.radians(45.0)
MIN_AIRSPEED_MPS = 5.0
MAX_ABS_RATE_RADPS = 10.0


@numba.njit(**JIT)
def _state_status(x: np.ndarray, wind: np.ndarray) -> int:
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return NON_FINITE
    if x[PD] >= 0.0:
        return GROUND
    va, alpha, _ = air_data(x[U] - wind[0], x[V] - wind[1], x[W] - wind[2])
    if va < MIN_AIRSPEED_MPS or abs(alpha) > MAX_ABS_ALPHA_RAD:
        return LOSS_OF_CONTROL
    if max(abs(x[P]), abs(x[Q]), abs(x[R])) > MAX_ABS_RATE_RADPS:
        return LOSS_OF_CONTROL
    return OK


# the entry point from Python: it releases the interpreter (JIT's nogil), so the flights of a
# batch fly on threads side by side (swift_sim.batch)
@numba.njit(**JIT)
def run_kernel(
    x0: np.ndarray,
    u_trim: np.ndarray,
    a: Airframe,
    dt_s: float,
    n_steps: int,
    decimation: int,
    control_decimation: int,
    use_controller: bool,
    airspeed_feedback: bool,
    K: np.ndarray,
    x_ref: np.ndarray,
    u_ref: np.ndarray,
    excitation: np.ndarray,
    gusts: np.ndarray,
    fault_kind: np.ndarray,
    fault_start: np.ndarray,
    fault_value: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    rec_state: np.ndarray,
    rec_accel: np.ndarray,
    rec_cmd: np.ndarray,
    rec_act: np.ndarray,
) -> tuple[int, int, int]:
    """Fly ``n_steps`` physics steps; record every ``decimation`` steps.

    Returns (status, number of recorded samples, step at which the flight ended).
    """
    x = x0.copy()
    pos = u_trim.copy()
    cmd = u_trim.copy()
    base = u_trim.copy()
    held = np.full(pos.shape[0], np.nan)
    work = np.empty((5, N_STATES))
    fed = np.empty(N_STATES)  # what a law on the airspeed is fed
    n_rec = 0
    for k in range(n_steps):
        t = k * dt_s
        if k % control_decimation == 0:
            if use_controller:
                if airspeed_feedback:  # the law's forward speed is the airspeed (a pitot's)
                    fed[:] = x
                    fed[U] -= gusts[k, 0]
                    feedback_command(K, x_ref, u_ref, fed, lo, hi, base)
                else:
                    feedback_command(K, x_ref, u_ref, x, lo, hi, base)
            for i in range(cmd.shape[0]):
                cmd[i] = min(max(base[i] + excitation[k, i], lo[i]), hi[i])
        actuators_step(pos, cmd, t, fault_kind, fault_start, fault_value, held, lo, hi, a, dt_s)
        if k % decimation == 0:
            rec_state[n_rec] = x
            ax, ay, az = specific_force(x, pos, gusts[k], a)
            rec_accel[n_rec, 0] = ax
            rec_accel[n_rec, 1] = ay
            rec_accel[n_rec, 2] = az
            rec_cmd[n_rec] = cmd
            rec_act[n_rec] = pos
            n_rec += 1
        rk4_step(x, pos, gusts[k], a, dt_s, work)
        status = _state_status(x, gusts[min(k + 1, n_steps - 1)])
        if status != OK:
            return status, n_rec, k + 1
    return OK, n_rec, n_steps


@dataclass
class Flight:
    """Time-stamped arrays of one flight (see the module docstring for shapes and units)."""

    t_s: np.ndarray
    state: np.ndarray
    imu: np.ndarray
    imu_clean: np.ndarray
    command: np.ndarray
    actual: np.ndarray
    wind: np.ndarray
    fault_active: np.ndarray
    scenario: Scenario
    status: str = 'ok'
    end_time_s: float = 0.0

    @property
    def ok(self) -> bool:
        """True when the flight ran its whole duration."""
        return self.status == 'ok'

    @property
    def label(self) -> np.ndarray:
        """Per-sample fault label: True from the first fault's start time on."""
        return self.fault_active.any(axis=1)

    def __len__(self) -> int:
        return len(self.t_s)

    def raise_for_status(self) -> Flight:
        """Raise RuntimeError if the flight did not complete; return self otherwise."""
        if not self.ok:
            raise RuntimeError(
                f'flight {self.scenario.name!r} ended at t = {self.end_time_s:.3f} s: '
                f'{self.status}'
            )
        return self

    def save(self, path: str | Path, compress: bool = False) -> Path:
        """Write the flight as one ``.npz`` (format in the module docstring).

        Uncompressed by default: zlib would take twice as long as simulating the flight.
        """
        path = Path(path)
        if path.suffix != '.npz':
            path = path.with_suffix('.npz')
        path.parent.mkdir(parents=True, exist_ok=True)
        meta = {
            'format_version': FORMAT_VERSION,
            'status': self.status,
            'end_time_s': self.end_time_s,
            'state_names': list(STATE_NAMES),
            'imu_channels': list(IMU_CHANNELS),
            'inputs': list(SURFACES),
            'scenario': self.scenario.to_dict(),
        }
        tmp = path.with_name(path.name + '.part')
        with open(tmp, 'wb') as fh:
            (np.savez_compressed if compress else np.savez)(
                fh,
                t_s=self.t_s,
                state=self.state,
                imu=self.imu,
                imu_clean=self.imu_clean,
                command=self.command,
                actual=self.actual,
                wind=self.wind,
                fault_active=self.fault_active,
                meta=np.array(json.dumps(meta)),
            )
        tmp.replace(path)  # atomic: a crash never leaves a half-written flight
        return path

    @classmethod
    def load(cls, path: str | Path) -> Flight:
        """Read a flight written by :meth:`save`; ValueError if it is not one."""
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as z:
                meta = json.loads(str(z['meta']))
                arrays = {k: z[k] for k in z.files if k != 'meta'}
        except (OSError, KeyError, ValueError, json.JSONDecodeError) as exc:
            raise ValueError(f'{path}: not a swift_sim flight file ({exc})') from exc
        if meta.get('format_version') != FORMAT_VERSION:
            raise ValueError(
                f'{path}: flight format {meta.get("format_version")} is not supported'
            )
        return cls(
            scenario=Scenario.from_dict(meta['scenario']),
            status=meta['status'],
            end_time_s=float(meta['end_time_s']),
            **arrays,
        )


def simulate(scenario: Scenario, airframe: Airframe = SWIFT) -> Flight:
    """Fly ``scenario`` from trim; the flight's ``status`` says whether it completed."""
    sc = scenario
    tp = trim(sc.airspeed_mps, sc.altitude_m, airframe=airframe)
    dt = 1.0 / sc.physics_rate_hz
    n = sc.n_steps
    decim = sc.decimation
    seeds = np.random.SeedSequence(sc.seed).spawn(2)
    rng_turb, rng_imu = (np.random.default_rng(s) for s in seeds)
    t_phys = np.arange(n) * dt
    excitation = excitation_signal(sc.maneuvers, t_phys)
    gusts = dryden_gusts(n, dt, sc.airspeed_mps, sc.turbulence, rng_turb)
    kind, start, value = fault_arrays(sc.faults)
    lo, hi = airframe.limits()
    if sc.controller is not None:
        ctl = sc.controller
        K, x_ref, u_ref = ctl.K, ctl.x_ref, ctl.u_ref
        control_decim = max(1, int(round(sc.physics_rate_hz / ctl.rate_hz)))
    else:
        K, x_ref, u_ref = np.zeros((4, N_STATES)), tp.x.copy(), tp.u.copy()
        control_decim = 1
    n_out = (n + decim - 1) // decim
    rec_state = np.empty((n_out, N_STATES))
    rec_accel = np.empty((n_out, 3))
    rec_cmd = np.empty((n_out, 4))
    rec_act = np.empty((n_out, 4))
    status, n_rec, k_end = run_kernel(
        tp.state_in_gust(gusts[0]),
        tp.u.copy(),
        airframe,
        dt,
        n,
        decim,
        control_decim,
        sc.controller is not None,
        sc.controller is not None and sc.controller.feeds_back_airspeed,
        K,
        x_ref,
        u_ref,
        excitation,
        gusts,
        kind,
        start,
        value,
        lo,
        hi,
        rec_state,
        rec_accel,
        rec_cmd,
        rec_act,
    )
    t_out = np.arange(n_rec) * decim * dt
    imu_clean = np.hstack([rec_accel[:n_rec], rec_state[:n_rec, P : R + 1]])
    imu = sc.imu.measure(imu_clean, rng_imu)
    fault_active = (kind[None, :] != 0) & (t_out[:, None] >= start[None, :])
    return Flight(
        t_s=t_out,
        state=rec_state[:n_rec],
        imu=imu,
        imu_clean=imu_clean,
        command=rec_cmd[:n_rec],
        actual=rec_act[:n_rec],
        wind=gusts[::decim][:n_rec],
        fault_active=fault_active,
        scenario=sc,
        status=STATUS[status],
        end_time_s=k_end * dt,
    )
