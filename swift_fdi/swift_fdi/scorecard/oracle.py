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
from swift_sim.airframe import SURFACES, SWIFT, THROTTLE, Airframe
from swift_sim.dynamics import PHI, THETA, P, Q, R, U, V, W, specific_force, state_derivative
from swift_sim.jit import JIT
from swift_sim.trim import trim
from swift_sim.turbulence import DRYDEN, dryden_filters

#: The rigid-body states the IMU can see (position and heading change nothing it reads).
RIGID_STATES: tuple[int, ...] = (U, V, W, PHI, THETA, P, Q, R)
#: Model-error noise of the rigid-body states (per sqrt(s)): what the linear model misses of
#: the nonlinear aircraft near trim. Fixed before any campaign was run (docs/scorecard.md).
MODEL_NOISE_STD = {U: 0.05, V: 0.05, W: 0.05, PHI: 0.002, THETA: 0.002, P: 0.01, Q: 0.01, R: 0.01}


def threshold_for(fa_per_hour: float, sample_rate_hz: float) -> float:
    """CUSUM threshold ``h`` (nats) whose Lorden bound gives at most ``fa_per_hour``."""
    if not fa_per_hour > 0:
        raise ValueError(f'false-alarm budget must be > 0 per hour, got {fa_per_hour}')
    return math.log(3600.0 * sample_rate_hz / fa_per_hour)


@dataclass(frozen=True)
class OracleModel:
    """The discrete linear model of one flight condition and its steady-state filter.

    ``z[k+1] = F z[k] + G c[k]``, ``y[k] = H z[k] + J c[k]`` (deviations from trim; ``c``
    the four commands, ``y`` the six IMU channels); ``K`` the Kalman gain, ``S_inv`` the
    inverse innovation covariance, ``u0`` and ``y0`` the trim inputs and outputs."""

    F: np.ndarray
    G: np.ndarray
    H: np.ndarray
    J: np.ndarray
    K: np.ndarray
    S_inv: np.ndarray
    u0: np.ndarray
    y0: np.ndarray
    dt_s: float

    @property
    def filter_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """``F - K H`` and ``G - K J``: the predictor's own dynamics and input."""
        return self.F - self.K @ self.H, self.G - self.K @ self.J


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
    for (num, den), sigma in zip(dryden_filters(airspeed_mps, DRYDEN[turbulence]), sigmas):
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
    K = F @ Pp @ Hc.T @ np.linalg.inv(S)
    return OracleModel(F, G, Hc, J, K, np.linalg.inv(S), u0, y0, dt)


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
def lti_response(
    A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, u: np.ndarray
) -> np.ndarray:
    """Output of ``x[k+1] = A x[k] + B u[k]``, ``y[k] = C x[k] + D u[k]`` from ``x[0] = 0``
    (what :func:`scipy.signal.dlsim` computes, in compiled code; a test holds them equal)."""
    n, m = u.shape[0], C.shape[0]
    x = np.zeros(A.shape[0])
    y = np.empty((n, m))
    for k in range(n):
        y[k] = C @ x + D @ u[k]
        x = A @ x + B @ u[k]
    return y


@numba.njit(**JIT)
def cusum(llr: np.ndarray) -> np.ndarray:
    """Page's statistic ``g_k = max(0, g_k-1 + llr_k)`` of a log-likelihood-ratio series."""
    g = np.empty(llr.shape[0])
    s = 0.0
    for k in range(llr.shape[0]):
        s = max(0.0, s + llr[k])
        g[k] = s
    return g


@dataclass(frozen=True)
class Hypothesis:
    """The fault the oracle tests for: ``surface``, ``kind`` and ``value`` as in a
    :class:`~swift_msgs_py.faults.Fault` (a stuck surface: its position, rad)."""

    surface: str
    kind: str
    value: float


class Oracle:
    """The optimal test of one flight's IMU and commands, for any fault hypothesis."""

    def __init__(self, model: OracleModel, limits: tuple[np.ndarray, np.ndarray]) -> None:
        self.model = model
        self.lo, self.hi = limits
        Af, Bf = model.filter_matrices
        self._A, self._B = np.ascontiguousarray(Af), np.ascontiguousarray(Bf)

    def innovations(self, command: np.ndarray, imu: np.ndarray) -> np.ndarray:
        """H0's innovations (n, 6) for commands (n, 4) and IMU samples (n, 6)."""
        m = self.model
        c = np.asarray(command, dtype=float) - m.u0
        y = np.asarray(imu, dtype=float) - m.y0
        B = np.hstack([self._B, m.K])
        D = np.hstack([-m.J, np.eye(6)])
        return lti_response(self._A, B, -m.H, D, np.ascontiguousarray(np.hstack([c, y])))

    def input_response(self, surface: str, du: np.ndarray) -> np.ndarray:
        """The change (n, 6) in the innovations when ``surface`` receives ``du`` (n,) more."""
        i = SURFACES.index(surface)
        B = np.ascontiguousarray(self._B[:, i : i + 1])
        D = np.ascontiguousarray(-self.model.J[:, i : i + 1])
        return lti_response(self._A, B, -self.model.H, D, np.ascontiguousarray(du[:, None]))

    def input_change(self, h: Hypothesis, command: np.ndarray) -> np.ndarray:
        """What H1 adds to the surface's command, sample by sample (rad)."""
        i = SURFACES.index(h.surface)
        c = np.asarray(command, dtype=float)[:, i]
        if h.kind == 'loe':
            return -h.value * c
        if h.kind == 'bias':
            return np.full(len(c), h.value)
        if h.kind == 'hard_over':
            return (self.hi[i] if h.value > 0 else self.lo[i]) - c
        if h.kind == 'stuck':
            return h.value - c
        raise ValueError(f'oracle: no model of a {h.kind!r} fault')

    def llr(self, h: Hypothesis, command: np.ndarray, e0: np.ndarray) -> np.ndarray:
        """Per-sample log-likelihood ratio of H1 (``h``) against H0."""
        de = self.input_response(h.surface, self.input_change(h, command))
        Si = self.model.S_inv
        return -np.einsum('ki,ij,kj->k', e0, Si, de) - 0.5 * np.einsum('ki,ij,kj->k', de, Si, de)

    def statistic(self, h: Hypothesis, command: np.ndarray, imu: np.ndarray) -> np.ndarray:
        """The CUSUM ``g`` (nats) of the flight under hypothesis ``h``."""
        return cusum(self.llr(h, command, self.innovations(command, imu)))
