"""The aircraft model as a filter: an extended Kalman filter that predicts with the simulator.

The filters here predict with the nonlinear aircraft itself (RK4 of
:func:`swift_sim.dynamics.rk4_step`, the servos of :func:`swift_sim.actuators.servo_step`,
the Dryden gust filters of the flight's turbulence as states driven by white noise, so gusts
are coloured process noise, not a fault), read the IMU through its model (specific force and
body rates, white noise), and take the surface demands as known inputs. A filter may carry a
fault hypothesis (:mod:`swift_msgs_py.faults`): ``(1 - k) x`` the demand (LOE), a constant
position (stuck, hard-over), the demand plus a bias.

The no-fault filter is the extended Kalman filter (its covariance propagated with the
Jacobians of the nonlinear model every :data:`RELINEARISE_EVERY` samples); every hypothesis'
filter corrects with the no-fault filter's gains, so all innovations share one covariance
``S`` and their log-likelihoods compare sample by sample. Two users: the oracle
(:mod:`swift_fdi.scorecard.oracle`, which knows the fault) and the onboard effectiveness
estimator (:mod:`swift_fdi.estimation.bank`, which tests a grid of faults). One home for the
per-sample steps (:func:`innovation`, :func:`covariance_step`, :func:`correct_predict`), used by
both.

Lorden's bound makes the mean time between false alarms of Page's CUSUM on a log-likelihood
ratio at least ``e^h`` samples, so :func:`threshold_for` sets ``h`` from a false-alarm budget,
not from data.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
import math

import numba
import numpy as np
from scipy import linalg
from swift_control.linearisation import linearise
from swift_sim.actuators import (
    FAULT_KINDS,
    HARD_OVER,
    NO_FAULT,
    STUCK,
    faulted_command,
    servo_step,
)
from swift_sim.airframe import SWIFT, THROTTLE, Airframe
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
#: The IMU samples after the servos took one physics step (200 Hz) towards a new command.
SEEN_AFTER_S = 1.0 / 200.0
FAULT_CODES = {k: v for k, v in FAULT_KINDS.items() if k != 'none'}
MODEL_NOISE_STD = {U: 0.05, V: 0.05, W: 0.05, PHI: 0.002, THETA: 0.002, P: 0.01, Q: 0.01, R: 0.01}


def threshold_for(fa_per_hour: float, sample_rate_hz: float) -> float:
    """CUSUM threshold ``h`` (nats) whose Lorden bound gives at most ``fa_per_hour``."""
    if not fa_per_hour > 0:
        raise ValueError(f'false-alarm budget must be > 0 per hour, got {fa_per_hour}')
    return math.log(3600.0 * sample_rate_hz / fa_per_hour)


@dataclass(frozen=True)
class FilterModel:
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


@dataclass(frozen=True)
class Hypothesis:
    """The fault the oracle tests for: ``surface``, ``kind`` and ``value`` as in a
    :class:`~swift_msgs_py.faults.Fault` (a stuck surface: its position, rad)."""

    surface: str
    kind: str
    value: float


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
        a, b, c = _tf2ss(num, den)
        var = (c @ linalg.solve_continuous_lyapunov(a, -b @ b.T) @ c.T).item()
        blocks.append((a, b * sigma / math.sqrt(var), c))
    A = linalg.block_diag(*(b[0] for b in blocks))
    B = linalg.block_diag(*(b[1] for b in blocks))
    C = linalg.block_diag(*(b[2] for b in blocks))
    return A, B, C


@lru_cache(maxsize=16)
def filter_model(
    airspeed_mps: float,
    turbulence: str,
    noise_std: tuple[float, ...],
    sample_rate_hz: float,
    altitude_m: float = 300.0,
    airframe: Airframe = SWIFT,
) -> FilterModel:
    """The filters' model of flights at this trim, turbulence level, IMU noise and rate."""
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
    F, G = _zoh(Fc, Gc, dt)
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
    return FilterModel(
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


def _tf2ss(num, den) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C) of a strictly proper transfer function in controller canonical form, as
    ``scipy.signal.tf2ss`` gives them (tests/estimation/test_model_filter.py). Written out
    because scipy.signal costs the onboard process 25 MB and 1.2 s to import for two calls."""
    num, den = np.atleast_1d(np.asarray(num, dtype=float)), np.asarray(den, dtype=float)
    num, den = num / den[0], den / den[0]
    n = len(den) - 1
    num = np.concatenate([np.zeros(n + 1 - len(num)), num])
    if num[0] != 0.0:
        raise ValueError('the transfer function must be strictly proper')
    A = np.zeros((n, n))
    A[0] = -den[1:]
    A[1:, :-1] = np.eye(n - 1)
    B = np.zeros((n, 1))
    B[0, 0] = 1.0
    return A, B, num[1:].reshape(1, n)


def _zoh(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretisation of ``x' = A x + B u`` over ``dt``: the exponential of
    the augmented matrix, the computation of ``scipy.signal.cont2discrete(method='zoh')``."""
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    E = linalg.expm(M * dt)
    return E[:n, :n], E[:n, n:]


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
def fault_targets(command, kind, surface, value, lo, hi, target) -> None:
    """What the servos are driven to under fault ``kind`` (``value``) on ``surface``: the
    four ``command`` values as the fault changes them (kind 0 or surface -1: unchanged)."""
    for i in range(4):
        c = command[i]
        if i == surface and kind != NO_FAULT:
            if kind == HARD_OVER:
                c = hi[i] if value > 0.0 else lo[i]
            elif kind == STUCK:
                c = value
            else:
                c = faulted_command(kind, value, c)
        target[i] = c


@numba.njit(**JIT)
def innovation(x, pos, g, target, frozen, tau, lo, hi, Cg, a, imu, wind, seen, yhat, e) -> bool:
    """The innovation ``e`` of one IMU sample ``imu`` against the filter's prediction (the
    servos ``seen`` one physics step towards ``target`` when the IMU samples); False when it
    says the filter lost the aircraft (non-finite, or beyond :data:`DIVERGED`)."""
    _wind(Cg, g, wind)
    for i in range(4):
        seen[i] = pos[i]
        rate = a.throttle_rate_ps if i == THROTTLE else a.servo_rate_radps
        if not frozen[i]:
            seen[i] = servo_step(pos[i], target[i], tau[i], rate, lo[i], hi[i], SEEN_AFTER_S)
    _measure(x, seen, wind, a, yhat)
    for j in range(6):
        e[j] = imu[j] - yhat[j]
    return np.isfinite(e).all() and np.abs(e).max() < DIVERGED


@numba.njit(**JIT)
def covariance_step(
    k, x, pos, seen, g, rigid, Cg, Ag, tau, frozen, a, A, H, F, Pm, Qd, Rn, dt_s, K, Si
) -> bool:
    """The extended filter's update and propagation of its covariance ``Pm`` at sample
    ``k`` (Jacobians ``A``, ``H`` and transition ``F`` renewed every
    :data:`RELINEARISE_EVERY` samples), its gain written to ``K`` and inverse innovation
    covariance to ``Si``; False when the covariance blew up (the filter lost the aircraft)."""
    if k % RELINEARISE_EVERY == 0:
        _jacobians(x, pos, seen, g, rigid, Cg, Ag, tau, frozen, a, A, H)
        Ad = A * dt_s
        Ad2 = Ad @ Ad
        F[:, :] = np.eye(A.shape[0]) + Ad + Ad2 / 2.0 + Ad2 @ Ad / 6.0
    PHt = Pm @ H.T
    S = H @ PHt + Rn
    if not (np.isfinite(S).all() and np.abs(S).max() < DIVERGED_COVARIANCE):
        return False
    Si[:, :] = np.linalg.inv(S)
    K[:, :] = PHt @ Si
    Pn = Pm - K @ PHt.T
    Pn = F @ Pn @ F.T + Qd
    Pm[:, :] = 0.5 * (Pn + Pn.T)
    return True


@numba.njit(**JIT)
def correct_predict(
    x, pos, g, dz, rigid, target, frozen, value, tau, lo, hi, Cg, Fg, a, h, n_sub, wind, work
) -> None:
    """Correct the state by ``dz`` (gain times innovation), then predict one sample ahead:
    ``n_sub`` physics steps of ``h`` s of the servos (a frozen one held at ``value``), the
    aircraft (RK4) and the gust filters."""
    nr = rigid.shape[0]
    ng = g.shape[0]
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
        gn = Fg @ g
        g[:] = gn


@numba.njit(**JIT)
def servo_taus(a: Airframe) -> np.ndarray:
    """The first-order lag of each of the four actuators (s)."""
    tau = np.empty(4)
    for i in range(4):
        tau[i] = a.throttle_tau_s if i == THROTTLE else a.servo_tau_s
    return tau


@numba.njit(**JIT)
def run_filter(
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
    """Innovations (n, 6) of one filter over a flight, the surface ``surface`` behaving as
    fault ``kind`` (``value``) says from the start (``kind`` 0: no fault).

    ``adapt``: the extended Kalman filter, its gain and inverse innovation covariance of every
    sample written to ``gains`` (n, nz, 6) and ``s_inv`` (n, 6, 6); otherwise the filter
    corrects with those (a hypothesis' filter with the no-fault filter's gains). Rows after
    the filter lost the aircraft are NaN."""
    n = command.shape[0]
    ng = Fg.shape[0]
    nr = rigid.shape[0]
    nz = nr + 4 + ng
    x = x0.copy()
    pos = u0.copy()
    g = np.zeros(ng)
    wind = np.zeros(3)
    target = np.zeros(4)
    tau = servo_taus(a)
    frozen = np.zeros(4, dtype=np.bool_)
    for i in range(4):
        frozen[i] = i == surface and kind == STUCK
    work = np.empty((5, x.shape[0]))
    out = np.empty((n, 6))
    yhat = np.empty(6)
    seen = np.empty(4)
    Pm = P0.copy()
    A = np.zeros((nz, nz))
    H = np.zeros((6, nz))
    F = np.eye(nz)
    K = np.empty((nz, 6))
    Si = np.empty((6, 6))
    h = dt_s / n_sub
    for k in range(n):
        fault_targets(command[k], kind, surface, value, lo, hi, target)
        e = out[k]
        if not innovation(
            x, pos, g, target, frozen, tau, lo, hi, Cg, a, imu[k], wind, seen, yhat, e
        ):
            out[k:] = np.nan  # the model no longer describes the flight: no evidence after
            return out
        if adapt:
            ok = covariance_step(
                k, x, pos, seen, g, rigid, Cg, Ag, tau, frozen, a, A, H, F, Pm, Qd, Rn, dt_s, K, Si
            )
            if not ok:
                out[k:] = np.nan  # the filter's covariance blew up: it lost the aircraft
                return out
            gains[k] = K
            s_inv[k] = Si
        dz = gains[k] @ e
        correct_predict(
            x,
            pos,
            g,
            dz,
            rigid,
            target,
            frozen,
            value,
            tau,
            lo,
            hi,
            Cg,
            Fg,
            a,
            h,
            n_sub,
            wind,
            work,
        )
    return out
