"""The limit of detection: a sequential test that knows the model, the noise and the fault.

For a change from a known model H0 to a known model H1 at an unknown time, Page's CUSUM on
the exact log-likelihood ratio has the least worst-case mean delay for a given mean time
between false alarms (Lorden 1971); no monitor can be faster on average at the same false
alarm rate. Here both hypotheses are the aircraft linearised at trim
(:func:`swift_control.linearisation.linearise`, plus the specific force the accelerometers
read), with the servo lags and the Dryden gust filters of the flight's turbulence as states
driven by white noise (so gusts are coloured process noise, not a fault), the IMU's white
noise as measurement noise, and the surface commands as known inputs. H1 changes one
surface's input as the fault does (:mod:`swift_msgs_py.faults`): ``(1 - k) x`` the command
(LOE), a constant position (stuck, hard-over), the command plus a bias.

Both hypotheses share the dynamics and the noise, so they share the steady-state Kalman gain
and innovation covariance ``S``; H1's innovation is H0's plus the response of the filter to
the input change. The log-likelihood ratio of a sample is then
``-(e0' S^-1 de) - de' S^-1 de / 2``, and the CUSUM ``g_k = max(0, g_k-1 + llr_k)`` alarms at
``h``. Lorden's bound makes the mean time between false alarms at least ``e^h`` samples, so
:func:`threshold_for` sets ``h`` from a false-alarm budget, not from data; the campaign
measures the oracle's real false-alarm rate too (the model is linear, the aircraft is not).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
import math

import numba
import numpy as np
from scipy import linalg, signal
from swift_control.linearisation import linearise
from swift_sim.actuators import (
    FAULT_KINDS,
    HARD_OVER,
    NO_FAULT,
    STUCK,
    faulted_command,
    servo_step,
)
from swift_sim.airframe import SURFACES, SWIFT, THROTTLE, Airframe
from swift_sim.dynamics import (
    PHI,
    THETA,
    P,
    Q,
    R,
    U,
    V,
    W,
    derivatives,
    rk4_step,
    specific_force,
    state_derivative,
)
from swift_sim.jit import JIT
from swift_sim.trim import trim
from swift_sim.turbulence import DRYDEN, dryden_filters

#: The rigid-body states the IMU can see (position and heading change nothing it reads).
RIGID_STATES: tuple[int, ...] = (U, V, W, PHI, THETA, P, Q, R)
#: Model-error noise of the rigid-body states (per sqrt(s)): what the linear model misses of
#: the nonlinear aircraft near trim. Fixed before any campaign was run (docs/scorecard.md).
#: The filters step the aircraft at the simulator's physics rate: four RK4 steps a sample.
SUBSTEPS = 4
#: An innovation this large (m/s^2 or rad/s) means the filter lost the aircraft: its
#: hypothesis no longer describes the flight (the no-fault filter, long after a fault).
DIVERGED = 1e3
#: ... and an innovation covariance this large (a blown-up filter: S could not be inverted).
DIVERGED_COVARIANCE = 1e8
#: The extended filter's Jacobians are taken every this many samples (0.1 s at 50 Hz): the
#: aircraft's operating point moves slower than that; its covariance steps every sample.
RELINEARISE_EVERY = 5
FAULT_CODES = {k: v for k, v in FAULT_KINDS.items() if k != 'none'}
MODEL_NOISE_STD = {U: 0.05, V: 0.05, W: 0.05, PHI: 0.002, THETA: 0.002, P: 0.01, Q: 0.01, R: 0.01}


def threshold_for(fa_per_hour: float, sample_rate_hz: float) -> float:
    """CUSUM threshold ``h`` (nats) whose Lorden bound gives at most ``fa_per_hour``."""
    if not fa_per_hour > 0:
        raise ValueError(f'false-alarm budget must be > 0 per hour, got {fa_per_hour}')
    return math.log(3600.0 * sample_rate_hz / fa_per_hour)


@dataclass(frozen=True)
class OracleModel:
    """The discrete linear model of one flight condition and its steady-state filter.

    ``z[k+1] = F z[k] + G c[k]``, ``y[k] = H z[k] + J c[k]`` (deviations from trim on the
    states [rigid body (:data:`RIGID_STATES`), servos, gust filters]; ``c`` the four commands,
    ``y`` the six IMU channels); ``gain`` the steady-state Kalman gain of the update
    (``P H' S^-1``), ``S_inv`` the inverse innovation covariance; ``x0``, ``u0`` and ``y0``
    the trim state, inputs and outputs; ``Fg`` and ``Cg`` the gust filters over one physics
    step and their output (body gusts, m/s)."""

    F: np.ndarray
    G: np.ndarray
    H: np.ndarray
    J: np.ndarray
    gain: np.ndarray
    S_inv: np.ndarray
    P0: np.ndarray
    Qd: np.ndarray
    Rn: np.ndarray
    Ag: np.ndarray
    x0: np.ndarray
    u0: np.ndarray
    y0: np.ndarray
    Fg: np.ndarray
    Cg: np.ndarray
    dt_s: float


def _output(x: np.ndarray, delta: np.ndarray, wind: np.ndarray, a: Airframe) -> np.ndarray:
    ax, ay, az = specific_force(x, delta, wind, a)
    return np.array([ax, ay, az, x[P], x[Q], x[R]])


def _jacobian(f, x0: np.ndarray, step: float) -> np.ndarray:
    cols = []
    for j in range(len(x0)):
        d = np.zeros_like(x0)
        d[j] = step
        cols.append((f(x0 + d) - f(x0 - d)) / (2 * step))
    return np.column_stack(cols)


def _gust_model(airspeed_mps: float, turbulence: str) -> tuple[np.ndarray, ...]:
    """(A, B, C) of the three Dryden filters side by side, B scaled so each gust has the
    level's standard deviation for unit-intensity white noise."""
    if turbulence == 'none':
        return np.zeros((0, 0)), np.zeros((0, 3)), np.zeros((3, 0))
    blocks = []
    sigmas = DRYDEN[turbulence][3:]
    for (num, den), sigma in zip(
        dryden_filters(airspeed_mps, DRYDEN[turbulence]), sigmas, strict=True
    ):
        a, b, c, _ = signal.tf2ss(num, den)
        var = (c @ linalg.solve_continuous_lyapunov(a, -b @ b.T) @ c.T).item()
        blocks.append((a, b * sigma / math.sqrt(var), c))
    A = linalg.block_diag(*(b[0] for b in blocks))
    B = linalg.block_diag(*(b[1] for b in blocks))
    C = linalg.block_diag(*(b[2] for b in blocks))
    return A, B, C


@lru_cache(maxsize=16)
def oracle_model(
    airspeed_mps: float,
    turbulence: str,
    noise_std: tuple[float, ...],
    sample_rate_hz: float,
    altitude_m: float = 300.0,
    airframe: Airframe = SWIFT,
) -> OracleModel:
    """The oracle's model of flights at this trim, turbulence level, IMU noise and rate."""
    tp = trim(airspeed_mps, altitude_m, airframe=airframe)
    x0, u0 = np.array(tp.x), np.array(tp.u)
    lin = linearise(tp, airframe)
    rs = list(RIGID_STATES)
    w0 = np.zeros(3)
    A_rw = _jacobian(lambda w: state_derivative(x0, u0, w, airframe), w0, 1e-6)[rs]
    y0 = _output(x0, u0, w0, airframe)
    C_x = _jacobian(lambda x: _output(x, u0, w0, airframe), x0, 1e-6)[:, rs]
    C_d = _jacobian(lambda d: _output(x0, d, w0, airframe), u0, 1e-7)
    C_w = _jacobian(lambda w: _output(x0, u0, w, airframe), w0, 1e-6)
    Ag, Bg, Cg = _gust_model(airspeed_mps, turbulence)
    nr, nd, ng = len(rs), len(u0), Ag.shape[0]
    tau = np.array(
        [airframe.throttle_tau_s if i == THROTTLE else airframe.servo_tau_s for i in range(nd)]
    )
    n = nr + nd + ng
    Fc = np.zeros((n, n))
    Fc[:nr, :nr] = lin.A[np.ix_(rs, rs)]
    Fc[:nr, nr : nr + nd] = lin.B[rs]
    Fc[nr : nr + nd, nr : nr + nd] = -np.diag(1.0 / tau)
    Gc = np.zeros((n, nd))
    Gc[nr : nr + nd] = np.diag(1.0 / tau)
    Lc = np.zeros((n, 3 + nr))
    if ng:
        Fc[:nr, nr + nd :] = A_rw @ Cg
        Fc[nr + nd :, nr + nd :] = Ag
        Lc[nr + nd :, :3] = Bg
    Lc[:nr, 3:] = np.diag([MODEL_NOISE_STD[i] for i in rs])
    Hc = np.hstack([C_x, C_d, C_w @ Cg if ng else np.zeros((6, 0))])
    dt = 1.0 / sample_rate_hz
    F, G, *_ = signal.cont2discrete((Fc, Gc, Hc, np.zeros((6, nd))), dt, method='zoh')
    Qd = _van_loan(Fc, Lc @ Lc.T, dt)
    # the servo has taken one physics step towards the new command when the IMU samples
    alpha = 1.0 - np.exp(-(1.0 / 200.0) / tau)
    J = C_d @ np.diag(alpha)
    Rn = np.diag(np.asarray(noise_std, dtype=float) ** 2)
    Pp = linalg.solve_discrete_are(F.T, Hc.T, Qd + 1e-12 * np.eye(n), Rn)
    S = Hc @ Pp @ Hc.T + Rn
    gain = Pp @ Hc.T @ np.linalg.inv(S)
    Fg = linalg.expm(Ag * dt / SUBSTEPS) if ng else np.zeros((0, 0))
    Cg = Cg if ng else np.zeros((3, 0))
    return OracleModel(
        F,
        G,
        Hc,
        J,
        gain,
        np.linalg.inv(S),
        Pp,
        Qd,
        Rn,
        np.ascontiguousarray(Ag if ng else np.zeros((0, 0))),
        x0,
        u0,
        y0,
        np.ascontiguousarray(Fg),
        np.ascontiguousarray(Cg),
        dt,
    )


def _van_loan(A: np.ndarray, Qc: np.ndarray, dt: float) -> np.ndarray:
    """Discrete process-noise covariance of ``x' = A x + w``, ``E[w w'] = Qc delta``."""
    n = A.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -A
    M[:n, n:] = Qc
    M[n:, n:] = A.T
    E = linalg.expm(M * dt)
    Phi = E[n:, n:].T
    Qd = Phi @ E[:n, n:]
    return 0.5 * (Qd + Qd.T)


@numba.njit(**JIT)
def cusum(llr: np.ndarray) -> np.ndarray:
    """Page's statistic ``g_k = max(0, g_k-1 + llr_k)`` of a log-likelihood-ratio series."""
    g = np.empty(llr.shape[0])
    s = 0.0
    for k in range(llr.shape[0]):
        s = max(0.0, s + llr[k])
        g[k] = s
    return g


@numba.njit(**JIT)
def _wind(Cg: np.ndarray, g: np.ndarray, out: np.ndarray) -> None:
    for j in range(3):
        out[j] = 0.0
        for m in range(g.shape[0]):
            out[j] += Cg[j, m] * g[m]


@numba.njit(**JIT)
def _measure(x, seen, wind, a, out) -> None:
    ax, ay, az = specific_force(x, seen, wind, a)
    out[0], out[1], out[2] = ax, ay, az
    out[3], out[4], out[5] = x[P], x[Q], x[R]


@numba.njit(**JIT)
def _jacobians(x, pos, seen, g, rigid, Cg, Ag, tau, frozen, a, A, H) -> None:
    """Continuous Jacobian ``A`` of the augmented dynamics and ``H`` of the IMU reading at
    the current estimate, by one-sided differences of the nonlinear model."""
    nr, ng = rigid.shape[0], g.shape[0]
    nz = nr + 4 + ng
    wind = np.empty(3)
    _wind(Cg, g, wind)
    f0 = np.empty(x.shape[0])
    f1 = np.empty(x.shape[0])
    y0 = np.empty(6)
    y1 = np.empty(6)
    derivatives(x, pos, wind, a, f0)
    _measure(x, seen, wind, a, y0)
    A[:, :] = 0.0
    H[:, :] = 0.0
    eps = 1e-6
    for j in range(nr):
        xp = x.copy()
        xp[rigid[j]] += eps
        derivatives(xp, pos, wind, a, f1)
        _measure(xp, seen, wind, a, y1)
        for i in range(nr):
            A[i, j] = (f1[rigid[i]] - f0[rigid[i]]) / eps
        H[:, j] = (y1 - y0) / eps
    for j in range(4):
        dp = pos.copy()
        dp[j] += eps
        derivatives(x, dp, wind, a, f1)
        ds = seen.copy()
        ds[j] += eps
        _measure(x, ds, wind, a, y1)
        for i in range(nr):
            A[i, nr + j] = (f1[rigid[i]] - f0[rigid[i]]) / eps
        H[:, nr + j] = (y1 - y0) / eps
        A[nr + j, nr + j] = 0.0 if frozen[j] else -1.0 / tau[j]
    dw = np.empty((nr, 3))
    dy = np.empty((6, 3))
    for j in range(3):
        wp = wind.copy()
        wp[j] += eps
        derivatives(x, pos, wp, a, f1)
        _measure(x, seen, wp, a, y1)
        for i in range(nr):
            dw[i, j] = (f1[rigid[i]] - f0[rigid[i]]) / eps
        dy[:, j] = (y1 - y0) / eps
    if ng:
        A[:nr, nr + 4 :] = dw @ Cg
        H[:, nr + 4 :] = dy @ Cg
        A[nr + 4 :, nr + 4 :] = Ag
    _ = nz


@numba.njit(**JIT)
def _filter(
    x0: np.ndarray,
    u0: np.ndarray,
    command: np.ndarray,
    imu: np.ndarray,
    gains: np.ndarray,
    s_inv: np.ndarray,
    adapt: bool,
    P0: np.ndarray,
    Qd: np.ndarray,
    Rn: np.ndarray,
    rigid: np.ndarray,
    Ag: np.ndarray,
    Fg: np.ndarray,
    Cg: np.ndarray,
    kind: int,
    surface: int,
    value: float,
    lo: np.ndarray,
    hi: np.ndarray,
    a: Airframe,
    dt_s: float,
    n_sub: int,
) -> np.ndarray:
    """Innovations (n, 6) of a filter whose prediction is the nonlinear aircraft itself
    (RK4 of :func:`swift_sim.dynamics.rk4_step`, the servos of
    :func:`swift_sim.actuators.servo_step`, the gust filters), with the surface ``surface``
    behaving as fault ``kind`` (``value``) says from the start (``kind`` 0: no fault).

    ``adapt``: an extended Kalman filter, its gain and inverse innovation covariance of every
    sample written to ``gains`` (n, nz, 6) and ``s_inv`` (n, 6, 6); otherwise the filter
    corrects with those (the hypotheses' filters share the no-fault filter's gains, so their
    innovations have one covariance and their likelihoods compare sample by sample)."""
    n = command.shape[0]
    ng = Fg.shape[0]
    nr = rigid.shape[0]
    nz = nr + 4 + ng
    x = x0.copy()
    pos = u0.copy()
    g = np.zeros(ng)
    wind = np.zeros(3)
    target = np.zeros(4)
    tau = np.empty(4)
    frozen = np.zeros(4, dtype=np.bool_)
    for i in range(4):
        tau[i] = a.throttle_tau_s if i == THROTTLE else a.servo_tau_s
        frozen[i] = i == surface and kind == STUCK
    work = np.empty((5, x.shape[0]))
    out = np.empty((n, 6))
    yhat = np.empty(6)
    Pm = P0.copy()
    A = np.zeros((nz, nz))
    H = np.zeros((6, nz))
    eye = np.eye(nz)
    h = dt_s / n_sub
    F = eye.copy()
    for k in range(n):
        for i in range(4):
            c = command[k, i]
            if i == surface and kind != NO_FAULT:
                if kind == HARD_OVER:
                    c = hi[i] if value > 0.0 else lo[i]
                elif kind == STUCK:
                    c = value
                else:
                    c = faulted_command(kind, value, c)
            target[i] = c
        _wind(Cg, g, wind)
        # what the IMU read: the servos have taken one physics step towards the command
        seen = pos.copy()
        for i in range(4):
            rate = a.throttle_rate_ps if i == THROTTLE else a.servo_rate_radps
            if not frozen[i]:
                seen[i] = servo_step(pos[i], target[i], tau[i], rate, lo[i], hi[i], 0.005)
        _measure(x, seen, wind, a, yhat)
        e = out[k]
        for j in range(6):
            e[j] = imu[k, j] - yhat[j]
        if not (np.isfinite(e).all() and np.abs(e).max() < DIVERGED):
            out[k:] = np.nan  # the model no longer describes the flight: no evidence after
            return out
        if adapt:
            if k % RELINEARISE_EVERY == 0:
                _jacobians(x, pos, seen, g, rigid, Cg, Ag, tau, frozen, a, A, H)
                Ad = A * dt_s
                Ad2 = Ad @ Ad
                F = eye + Ad + Ad2 / 2.0 + Ad2 @ Ad / 6.0
            PHt = Pm @ H.T
            S = H @ PHt + Rn
            if not (np.isfinite(S).all() and np.abs(S).max() < DIVERGED_COVARIANCE):
                out[k:] = np.nan  # the filter's covariance blew up: it lost the aircraft
                return out
            Si = np.linalg.inv(S)
            K = PHt @ Si
            Pm = Pm - K @ PHt.T
            Pm = F @ Pm @ F.T + Qd
            Pm = 0.5 * (Pm + Pm.T)
            gains[k] = K
            s_inv[k] = Si
        dz = gains[k] @ e
        for j in range(nr):
            x[rigid[j]] += dz[j]
        for i in range(4):
            pos[i] += dz[nr + i]
        for m in range(ng):
            g[m] += dz[nr + 4 + m]
        for _ in range(n_sub):
            _wind(Cg, g, wind)
            for i in range(4):
                if frozen[i]:
                    pos[i] = value
                    continue
                rate = a.throttle_rate_ps if i == THROTTLE else a.servo_rate_radps
                pos[i] = servo_step(pos[i], target[i], tau[i], rate, lo[i], hi[i], h)
            rk4_step(x, pos, wind, a, h, work)
            g = Fg @ g
    return out


@dataclass(frozen=True)
class Hypothesis:
    """The fault the oracle tests for: ``surface``, ``kind`` and ``value`` as in a
    :class:`~swift_msgs_py.faults.Fault` (a stuck surface: its position, rad)."""

    surface: str
    kind: str
    value: float


class Oracle:
    """The optimal test of one flight's IMU and commands, for any fault hypothesis.

    The filter of each hypothesis predicts with the nonlinear aircraft (so that a gust's
    change of airspeed, which scales every surface's effect as an LOE would, is no evidence
    of one) and corrects with the linear model's steady-state gain."""

    def __init__(
        self, model: OracleModel, limits: tuple[np.ndarray, np.ndarray], airframe: Airframe = SWIFT
    ) -> None:
        self.model = model
        self.lo, self.hi = (np.asarray(v, dtype=float) for v in limits)
        self.airframe = airframe

    def run(
        self, command: np.ndarray, imu: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The no-fault extended Kalman filter over a flight: its innovations (n, 6), and
        the gains and inverse innovation covariances every hypothesis' filter then uses."""
        n = len(command)
        nz = self.model.P0.shape[0]
        gains, s_inv = np.zeros((n, nz, 6)), np.zeros((n, 6, 6))
        e0 = self._run(command, imu, gains, s_inv, True, None)
        return e0, gains, s_inv

    def innovations(
        self, command: np.ndarray, imu: np.ndarray, gains: np.ndarray, hypothesis: Hypothesis
    ) -> np.ndarray:
        """The innovations (n, 6) of the filter of ``hypothesis`` with the no-fault
        filter's ``gains`` (from :meth:`run`)."""
        return self._run(command, imu, gains, np.zeros((0, 6, 6)), False, hypothesis)

    def _run(self, command, imu, gains, s_inv, adapt, hypothesis) -> np.ndarray:
        m = self.model
        if hypothesis is None:
            kind, surface, value = NO_FAULT, -1, 0.0
        else:
            if hypothesis.kind not in FAULT_CODES:
                raise ValueError(f'oracle: no model of a {hypothesis.kind!r} fault')
            kind = FAULT_CODES[hypothesis.kind]
            surface, value = SURFACES.index(hypothesis.surface), float(hypothesis.value)
        return _filter(
            m.x0,
            m.u0,
            np.ascontiguousarray(command, dtype=float),
            np.ascontiguousarray(imu, dtype=float),
            gains,
            s_inv,
            adapt,
            m.P0,
            m.Qd,
            m.Rn,
            np.array(RIGID_STATES),
            m.Ag,
            m.Fg,
            m.Cg,
            kind,
            surface,
            value,
            self.lo,
            self.hi,
            self.airframe,
            m.dt_s,
            SUBSTEPS,
        )

    def statistic(
        self,
        h: Hypothesis,
        command: np.ndarray,
        imu: np.ndarray,
        run: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
    ) -> np.ndarray:
        """The CUSUM ``g`` (nats) of the flight under hypothesis ``h`` (``run``: the no-fault
        filter's :meth:`run`, when several hypotheses test one flight). Samples after a
        filter lost the aircraft (:func:`lost_at`) add no evidence."""
        e0, gains, s_inv = self.run(command, imu) if run is None else run
        e1 = self.innovations(command, imu, gains, h)
        llr = log_likelihood_ratio(e0, e1, s_inv)
        return cusum(np.where(np.isfinite(llr), llr, 0.0))


def lost_at(e: np.ndarray) -> int | None:
    """The first sample at which a filter lost the aircraft (its innovations NaN), or None."""
    bad = np.flatnonzero(~np.isfinite(e).all(axis=1))
    return int(bad[0]) if len(bad) else None


def log_likelihood_ratio(e0: np.ndarray, e1: np.ndarray, s_inv: np.ndarray) -> np.ndarray:
    """Per-sample ``log p(y | H1) - log p(y | H0)`` of two filters' innovations that share
    their covariance (``s_inv`` its inverse, one (6, 6) or one per sample)."""
    spec = 'ki,ij,kj->k' if s_inv.ndim == 2 else 'ki,kij,kj->k'
    return -0.5 * (np.einsum(spec, e1, s_inv, e1) - np.einsum(spec, e0, s_inv, e0))
