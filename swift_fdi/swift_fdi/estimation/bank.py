"""The effectiveness estimator: a bank of model filters under fault hypotheses.

What an onboard computer knows: its surface demands, its IMU and its aircraft. The no-fault
filter (:mod:`swift_fdi.estimation.model_filter`) runs beside one filter per hypothesis, all
correcting with the no-fault filter's gains, in two sets over the same grid (each surface at
several losses of effectiveness, stuck, biased): one raises the alarm, the other names the
kind and the size. Each hypothesis keeps a CUSUM ``g_j`` of its log-likelihood ratio against
no fault since its filter was last (re)started from the no-fault filter's state (the fault
would start then; a stuck hypothesis takes the surface position of that moment), and
``max(g_j, 0)`` is the statistic: the generalised likelihood ratio of "hypothesis j since some
onset" (a multiple-model, GLR bank).

- **The detecting set** is Page's CUSUM: a hypothesis re-starts whenever its sum reaches 0,
  each LOE and bias at its grid value; only a stuck surface's position is estimated (a
  two-stage filter: the sensitivity of its state to the position rides along), its
  likelihood the marginal one over a prior of :data:`STUCK_PRIOR_STD_RAD`. That hypothesis
  re-starts as the naming set's do, :data:`CUSUM_FLOOR_NATS` below 0 or after
  :data:`STUCK_GRACE_S` at or below 0: its marginal likelihood pays a few nats while the data
  pin the position down, and re-started at 0 it never learned a small offset between a stuck
  surface and its command. Each re-start still begins a test at 0, so Lorden's bound holds as
  for Page's CUSUM (docs/estimator.md).
- **The naming set** estimates each hypothesis' parameter within it: a stuck position as
  above, an LOE's size (:data:`LOE_PRIOR_STD` about its grid value), a bias
  (:data:`BIAS_PRIOR_STD_RAD`), and re-starts only :data:`CUSUM_FLOOR_NATS` below 0. That
  names the kind and the LOE far better (a 20 % LOE is not out-fitted by a bias, a 75 % one by
  the stuck position), but its sums are not Page's: a free bias hovering at the threshold in
  moderate turbulence raised seven times the false alarms. So it never raises an alarm; it
  reads the evidence the detecting set alarms on (``identify=False`` leaves it out).
- **Likelihoods**: the innovations' density is a Student-t (:data:`INNOVATION_DOF`) with the
  no-fault filter's covariance, so one burst of model error buys bounded evidence. No evidence
  is gathered for :data:`WARMUP_S` after a (re)start, nor near the stall (the no-fault filter's
  angle of attack where the lift curve has left its linear part by :data:`STALL_LIFT_LOSS`,
  :func:`lift_linear_limit_alpha_rad`, 9.7 degrees for the SWIFT, whose peak is at 11.9) and
  for :data:`STALL_SETTLE_S` after: the model's stall is a blend fitted to no data.
- **Detection**: ``max_j g_j >= h`` over the detecting set, with ``h`` from the false-alarm
  budget: Lorden's bound per CUSUM and a union bound over its hypotheses
  (:func:`alarm_threshold`), not from data.
- **Posteriors**: a detecting hypothesis' posterior odds against no fault are
  ``exp(g_j - h)`` (a prior that makes the alarm the point where a fault becomes as likely as
  none), which give P(fault) and P(fault on each surface); given a fault on a surface, the
  naming set's sums share it among the kinds, and each surface's effectiveness (mean and
  standard deviation) follows.
- **Isolation, kind, magnitude**: the detecting set's leading hypothesis names the surface,
  the naming set's best hypothesis on that surface the kind; the LOE is the mixture of that
  surface's naming LOE hypotheses' estimates, weighted by their likelihoods, its variance the
  mixture's.

The grid is fixed here, before any campaign was scored (docs/estimator.md): LOE 10-90 % in
steps of 20 %, stuck, and a bias of +-1.5 degrees, on the elevator and the aileron.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
import math

import numba
import numpy as np
from scipy import optimize
from swift_sim.actuators import BIAS, LOE, NO_FAULT, STUCK
from swift_sim.aerodynamics import lift_coefficient
from swift_sim.airframe import SURFACES, SWIFT, Airframe
from swift_sim.dynamics import U as U_MPS  # (U: a hypothesis' sensitivity)
from swift_sim.dynamics import W as W_MPS
from swift_sim.jit import JIT

from swift_fdi.core.budget import FA_BUDGET_PER_HOUR
from swift_fdi.estimation.model_filter import (
    FAULT_CODES,
    RELINEARISE_EVERY,
    RIGID_STATES,
    SEEN_AFTER_S,
    SUBSTEPS,
    FilterModel,
    Hypothesis,
    correct_predict,
    covariance_step,
    fault_targets,
    filter_model,
    innovation,
    servo_taus,
    threshold_for,
)

#: The surfaces the bank tests, and its grid of faults on each (fixed a priori).
BANK_SURFACES: tuple[str, ...] = ('elevator', 'aileron')
LOE_GRID: tuple[float, ...] = (0.1, 0.3, 0.5, 0.7, 0.9)
BIAS_GRID_RAD: tuple[float, ...] = (math.radians(1.5), -math.radians(1.5))
#: The prior spread of where a stuck surface stopped, about the no-fault filter's estimate
#: of its position at the candidate onset (rad).
STUCK_PRIOR_STD_RAD = math.radians(3.0)
#: In the naming set, the prior spread of an LOE hypothesis' size about its grid value, and of
#: a bias hypothesis' about its own: each is estimated within its hypothesis as a stuck
#: position is (the detecting set holds them at their grid values).
LOE_PRIOR_STD = 0.1
BIAS_PRIOR_STD_RAD = math.radians(1.0)
#: After a (re)start from trim the no-fault filter settles (its first innovations carry the
#: gusts and the state it did not know): no evidence is gathered for this long (s).
WARMUP_S = 2.0
#: Near the stall (from :data:`STALL_LIFT_LOSS` short of linear lift, up to and past the
#: peak) the model's lift is a sigmoid blend into flat-plate lift, fitted to no data, and the
#: filters' linearisation fails: where the no-fault filter's angle of attack is there, and for
#: this long after (s), the filters correct but gather no evidence (the CUSUMs held). On
#: development flights (studies/estimator_choices.py, moderate turbulence at 15 m/s) every
#: false alarm came within 1 s after the flight's largest angle of attack, 13.5-16 degrees: 12
#: in 2.1 h; held from the peak with 0.5 s or 1 s of settling, 7; with none, 23 (the filters
#: come out of the stall apart).
STALL_SETTLE_S = 0.5
#: Degrees of freedom of the innovations' Student-t likelihood (inf: Gaussian). Chosen on
#: development flights (studies/estimator_choices.py, never scored seeds): with Gaussian
#: innovations a 0.06 s burst of model error near the stall (moderate turbulence, 15 m/s,
#: NIS 36-58) let the stuck hypothesis' free position buy 20-40 nats, 3 false alarms in 46
#: flights; with 10, 1; with 5, none, the 30 % aileron LOE delays unchanged (median 0.43 s).
INNOVATION_DOF = 5.0
#: How far below 0 (nats) a naming hypothesis' running log-likelihood ratio may fall before
#: its filter is re-started from the no-fault filter (a negative number; the detecting set
#: re-starts at 0, Page's CUSUM, whose false-alarm bound it keeps). Page's CUSUM re-starts
#: at 0; with a filter per hypothesis that discards a fault hypothesis whose first steps
#: after the onset say little (its servo starts where the no-fault filter has it), and once
#: the no-fault filter has drifted with the fault a hypothesis re-started from it never gets
#: going: a 75 % elevator LOE was then named stuck, its LOE hypotheses at 0 nats. The CUSUMs
#: reported stay ``max(g, 0)``. Chosen with the priors above
#: on development flights (studies/estimator_kinds.py, studies/estimator_choices.py).
CUSUM_FLOOR_NATS = -5.0
#: ... and how long (s) it may stay at or below 0 before it is (inf: as long as it stays above
#: the floor). Without a limit a naming hypothesis lingers below 0 through the fault-free
#: flight and its parameter's variance shrinks about a fault-free fit, so once a fault comes
#: its size cannot follow: on development flights (studies/estimator_kinds.py) a 2 degree
#: bias was named a bias in 5 of 24 flights; with 0.2 s, in 23 (1 s: 16), the targeted kinds
#: 0.98 against 0.99 (one more stuck aileron named an LOE), the LOE error unchanged. The
#: detecting set (floor 0) re-starts at 0 whatever this is.
RESTART_GRACE_S = 0.2
#: How long (s) a stuck hypothesis' sum may stay at or below 0 before it re-starts, in either
#: set (the detecting set's stuck hypotheses re-start at :data:`CUSUM_FLOOR_NATS` too, not at
#: 0). In calm air a stuck elevator often stops a fraction of a degree off the command; on
#: development flights (studies/estimator_stuck_offset.py, 60 flights) its hypothesis
#: re-started at 0 was more than 1 s behind the oracle in 7 of them, with 0.2 s (the naming
#: set's :data:`RESTART_GRACE_S`) in 4, with 1 s in 3, with 2 s in 3; no false alarm more on
#: the 36 calibration hours per level (docs/estimator.md, "A stuck surface's small offset").
STUCK_GRACE_S = 1.0
#: An LOE the naming set estimates at this or more is named stuck: a surface left without
#: authority is, to the aircraft, one stuck at neutral (where an aileron trims in calm air), and
#: "stuck" tells what to do about it (docs/estimator.md). Half-way between the grid's largest
#: LOE (0.9) and a total loss. On development flights (studies/estimator_kinds.py --seeds 4
#: --variants naming naming_no_total_stuck, 332 flights) it named 3 of 3 stuck ailerons and 1
#: of 2 stuck elevators that were named an LOE stuck, and no LOE flight otherwise (the kind
#: of the targeted detections 0.973 -> 0.988).
#: The idea came from the scorecard's misses (a stuck aileron in calm air named an LOE); the
#: level was set before that study and no scored flight.
TOTAL_LOSS_LOE = 0.95


def hypotheses(surfaces: tuple[str, ...] = BANK_SURFACES) -> tuple[Hypothesis, ...]:
    """The bank's grid: per surface, each LOE of :data:`LOE_GRID`, stuck, each bias."""
    unknown = [s for s in surfaces if s not in SURFACES[:3]]
    if unknown or not surfaces:
        raise ValueError(f'estimator surfaces {unknown or "none"}: not in {list(SURFACES[:3])}')
    out = []
    for s in surfaces:
        out += [Hypothesis(s, 'loe', k) for k in LOE_GRID]
        out.append(Hypothesis(s, 'stuck', math.nan))  # its position: where it stopped
        out += [Hypothesis(s, 'bias', b) for b in BIAS_GRID_RAD]
    return tuple(out)


@lru_cache
def lift_peak_alpha_rad(a: Airframe = SWIFT) -> float:
    """The angle of attack (rad) at the peak of the airframe's lift curve: beyond it the
    model is in its stall blend."""
    res = optimize.minimize_scalar(
        lambda x: -lift_coefficient(x, a), bounds=(0.0, 2.0 * a.stall_alpha0_rad), method='bounded'
    )
    return float(res.x)


#: The evidence is held where the lift curve has left its linear part by this fraction: the
#: filters' model is the linear lift plus the stall blend, the blend is fitted to no data, and
#: near the peak the curve bends faster than the filters, relinearised every 0.1 s, follow.
#: Development flights (studies/estimator_choices.py, moderate turbulence at 15 m/s, 2.1 h):
#: held from the peak, 7 false alarms; from 2 % below the linear lift, 2; from 1 %, 1, the
#: evidence then held over 7.8 % of those flights, and a 30 % elevator or aileron LOE there
#: found as fast (12 of 12, median 0.35 s).
STALL_LIFT_LOSS = 0.01


@lru_cache
def lift_linear_limit_alpha_rad(a: Airframe = SWIFT, loss: float = STALL_LIFT_LOSS) -> float:
    """The angle of attack (rad) below the lift curve's peak at which the lift has fallen
    ``loss`` (a fraction) below the linear lift ``C_L_0 + C_L_alpha * alpha``: where the
    model's stall begins to show."""
    if not 0.0 < loss < 1.0:
        raise ValueError(f'lift loss must be in (0, 1), got {loss}')
    peak = lift_peak_alpha_rad(a)

    def short(x: float) -> float:
        return lift_coefficient(x, a) - (1.0 - loss) * (a.C_L_0 + a.C_L_alpha * x)

    if short(peak) > 0.0:  # the curve is within ``loss`` of linear up to its peak
        return peak
    return float(optimize.brentq(short, 0.0, peak, xtol=1e-9))


#: The threshold per turbulence level the flight expects, from the check on the calibration
#: flights (studies/estimator_threshold_check.py, 36 h a level, development seeds): the
#: smallest of its grid with no false alarm there, never above Lorden's; moderate turbulence
#: has none (the model near the stall) and keeps Lorden's. For the default budget only.
CHECKED_THRESHOLD_NATS = {'none': 12.0, 'light': 16.0}


def budget_unchecked(turbulence: str, fa_per_hour: float) -> bool:
    """Whether a bank for this turbulence level and budget runs on Lorden's threshold where
    the calibration flights found that no threshold meets the budget (moderate turbulence)."""
    return fa_per_hour == FA_BUDGET_PER_HOUR and turbulence not in CHECKED_THRESHOLD_NATS


def alarm_threshold(n_hypotheses: int, fa_per_hour: float, sample_rate_hz: float) -> float:
    """The bank's threshold (nats): each of its ``n_hypotheses`` CUSUMs gets an equal share
    of the false-alarm budget (the union bound), each share through Lorden's bound."""
    return threshold_for(fa_per_hour / n_hypotheses, sample_rate_hz)


@numba.njit(**JIT)
def _log_density_ratio(q1: float, q0: float, nu: float) -> float:
    """log p1 - log p0 of two six-dimensional innovations with squared Mahalanobis lengths
    ``q1``, ``q0`` under one covariance: Student-t with ``nu`` degrees of freedom (heavy
    tails: one burst of model error buys a bounded amount of evidence), Gaussian when ``nu``
    is infinite."""
    if not np.isfinite(nu):
        return -0.5 * (q1 - q0)
    return -0.5 * (nu + 6.0) * (np.log1p(q1 / nu) - np.log1p(q0 / nu))


@numba.njit(**JIT)
def _shift(x, pos, g, rigid, u, dv) -> None:
    """Move a filter's state by ``u * dv`` (``u`` over [rigid body, servos, gusts])."""
    nr = rigid.shape[0]
    for j in range(nr):
        x[rigid[j]] += u[j] * dv
    for i in range(4):
        pos[i] += u[nr + i] * dv
    for m in range(g.shape[0]):
        g[m] += u[nr + 4 + m] * dv


@numba.njit(**JIT)
def _bank(
    command, imu, measured, evidence, k0, X, POS, G, values, U, PV, kinds, surfaces, frozen,
    cus, Pm, A, H, F, K, Si, e0, B, Qd, Rn, rigid, Ag, Fg, Cg, lo, hi, a, dt_s, n_sub, warmup, nu,
    pv0, values0, alpha_max, stall_settle, floor, grace, below, stall_hold, g_out, par_out, pv_out,
    stalled_out, rec_e0, rec_gains, rec_sinv,
):  # fmt: skip
    """Step the bank over ``n`` samples from sample ``k0``; row 0 of ``X``, ``POS``, ``G`` is
    the no-fault filter, row ``j + 1`` hypothesis ``j``. Writes each sample's CUSUMs to
    ``g_out``, the no-fault filter's innovation of the last measured sample to ``e0`` and its
    inverse innovation covariance to ``Si`` (and, when their first dimension is ``n``, the
    no-fault filter's innovations, gains and inverse innovation covariances of every sample
    to ``rec_*``). A sample with ``measured`` False
    is a hole (no IMU to use): every filter is predicted through it under its ``command``,
    uncorrected, its covariance grows, and no evidence is gathered; one with ``evidence``
    False corrects the filters but holds the CUSUMs, and so does one where the no-fault
    filter's angle of attack is beyond ``alpha_max`` (rad, either sign) or was within the
    last ``stall_settle`` samples (``stall_hold[0]``: samples left; ``stalled_out[k]``: the
    sample was held so). Returns the number of samples stepped: fewer than ``n`` when the
    no-fault filter lost the aircraft."""
    n = command.shape[0]
    nh = kinds.shape[0]
    tau = servo_taus(a)
    wind = np.zeros(3)
    seen0 = np.empty(4)
    seen = np.empty(4)
    yhat = np.empty(6)
    e = np.empty((nh, 6))
    ok = np.empty(nh, dtype=np.bool_)
    targets = np.empty((nh + 1, 4))
    work = np.empty((5, X.shape[1]))
    nr = rigid.shape[0]
    M = np.zeros((nh, 6))
    dv = np.zeros(nh)
    h = dt_s / n_sub
    record = rec_gains.shape[0] == n
    no_dz = np.zeros(Pm.shape[0])
    seen_in = np.empty(4)  # what the IMU sees of a change of a servo's target at once
    for i in range(4):
        seen_in[i] = 1.0 - math.exp(-SEEN_AFTER_S / tau[i])
    dT = np.zeros(nh)  # each hypothesis' servo target's sensitivity to its parameter
    free = pv0 > 0.0
    for k in range(n):
        fault_targets(command[k], NO_FAULT, -1, 0.0, lo, hi, targets[0])
        for j in range(nh):
            dT[j] = _target_sensitivity(kinds[j], command[k, surfaces[j]])
        stalled_out[k] = stall_hold[0] > 0
        if not measured[k]:
            _predict_through(
                k, command, X, POS, G, values, U, PV, kinds, surfaces, frozen, cus, Pm, F, Qd,
                rigid, Fg, Cg, lo, hi, a, tau, h, n_sub, wind, work, targets, no_dz, g_out, pv0,
                values0, B, dT, below,
            )  # fmt: skip
            par_out[k] = values
            pv_out[k] = PV
            continue
        ok0 = innovation(
            X[0], POS[0], G[0], targets[0], frozen[0], tau, lo, hi, Cg, a, imu[k], wind, seen0,
            yhat, e0,
        )  # fmt: skip
        if not ok0:
            return k
        if abs(math.atan2(X[0, W_MPS] - wind[2], X[0, U_MPS] - wind[0])) > alpha_max:
            stall_hold[0] = stall_settle + 1
        stalled = stall_hold[0] > 0
        stalled_out[k] = stalled
        stall_hold[0] = max(stall_hold[0] - 1, 0)
        if not covariance_step(
            k0 + k, X[0], POS[0], seen0, G[0], rigid, Cg, Ag, tau, frozen[0], a, A, H, F, Pm, Qd,
            Rn, dt_s, K, Si,
        ):  # fmt: skip
            return k
        if (k0 + k) % RELINEARISE_EVERY == 0:  # the Jacobians were renewed
            _input_response(A, tau, dt_s, nr, B)
        q0 = e0 @ Si @ e0
        for j in range(nh):
            fault_targets(command[k], kinds[j], surfaces[j], values[j], lo, hi, targets[j + 1])
            ok[j] = innovation(
                X[j + 1], POS[j + 1], G[j + 1], targets[j + 1], frozen[j + 1], tau, lo, hi, Cg,
                a, imu[k], wind, seen, yhat, e[j],
            )  # fmt: skip
            if not ok[j]:
                llr = -np.inf
            elif free[j]:
                # its parameter (where a stuck surface stopped, an LOE's size, a bias) is
                # estimated with the innovations (a two-stage filter: an error dv of the
                # parameter moves the innovation by -M dv), and the likelihood is the
                # marginal one over the parameter's prior
                col = nr + surfaces[j]
                direct = seen_in[surfaces[j]] * dT[j]
                for r in range(6):
                    acc = H[r, col] * direct
                    for q in range(U.shape[1]):
                        acc += H[r, q] * U[j, q]
                    M[j, r] = acc
                c = 0.0
                ae = 0.0
                for r in range(6):
                    acc = 0.0
                    for q in range(6):
                        acc += Si[r, q] * M[j, q]
                    c += M[j, r] * acc
                    ae += acc * e[j, r]
                d = 1.0 + PV[j] * c
                q = e[j] @ Si @ e[j] - PV[j] * ae * ae / d
                llr = _log_density_ratio(q, q0, nu) - 0.5 * np.log(d)
                dv[j] = PV[j] * ae / d
                PV[j] = PV[j] / d
            else:
                llr = _log_density_ratio(e[j] @ Si @ e[j], q0, nu)
            if k0 + k < warmup:
                cus[j] = floor[j]
            elif (evidence[k] and not stalled) or not ok[j]:
                cus[j] = max(floor[j], cus[j] + llr)
            elif cus[j] <= 0.0:
                cus[j] = floor[j]  # no evidence for it, none to be had now: it starts again
            g_out[k, j] = max(cus[j], 0.0)
        if record:
            rec_e0[k] = e0
            rec_gains[k] = K
            rec_sinv[k] = Si
        correct_predict(
            X[0], POS[0], G[0], K @ e0, rigid, targets[0], frozen[0], 0.0, tau, lo, hi, Cg, Fg,
            a, h, n_sub, wind, work,
        )  # fmt: skip
        for j in range(nh):
            i = surfaces[j]
            # kept while its sum is above 0, or has been for less than ``grace[j]`` samples
            # and is above the floor
            below[j] = 0 if cus[j] > 0.0 else below[j] + 1
            if ok[j] and cus[j] > floor[j] and below[j] <= grace[j]:
                if free[j]:
                    values[j] = _clamp_parameter(kinds[j], values[j] + dv[j], lo[i], hi[i])
                    _shift(X[j + 1], POS[j + 1], G[j + 1], rigid, U[j], dv[j])
                    e[j] -= M[j] * dv[j]
                    for q in range(U.shape[1]):
                        acc = 0.0
                        for r in range(6):
                            acc += K[q, r] * M[j, r]
                        U[j, q] -= acc
                    fault_targets(
                        command[k], kinds[j], surfaces[j], values[j], lo, hi, targets[j + 1]
                    )
                correct_predict(
                    X[j + 1], POS[j + 1], G[j + 1], K @ e[j], rigid, targets[j + 1],
                    frozen[j + 1], values[j], tau, lo, hi, Cg, Fg, a, h, n_sub, wind, work,
                )  # fmt: skip
                if free[j]:
                    _propagate_sensitivity(j, kinds, U, F, B, i, nr, dT)
            else:  # no evidence for this fault yet: were it to start now, it starts here
                _start_here(j, X, POS, G, values, U, PV, kinds, surfaces, nr, pv0, values0)
                cus[j] = 0.0
                below[j] = 0
        par_out[k] = values
        pv_out[k] = PV
    return n


@numba.njit(**JIT)
def _target_sensitivity(kind: int, command: float) -> float:
    """d(servo target)/d(parameter) of a fault hypothesis at this command: an LOE ``k``
    drives the servo to ``(1 - k) command``, a bias ``b`` to ``command + b``; a stuck
    surface has no target (its position is the parameter)."""
    if kind == LOE:
        return -command
    if kind == BIAS:
        return 1.0
    return 0.0


@numba.njit(**JIT)
def _clamp_parameter(kind: int, value: float, lo: float, hi: float) -> float:
    """A hypothesis' parameter kept physical: a stuck position within the travel, an LOE
    within [0, 1], a bias within the travel's span."""
    if kind == STUCK:
        return min(max(value, lo), hi)
    if kind == LOE:
        return min(max(value, 0.0), 1.0)
    return min(max(value, lo - hi), hi - lo)


@numba.njit(**JIT)
def _input_response(A, tau, dt_s, nr, B) -> None:
    """``B[:, i]``: the change of the state over one sample for a unit change of servo
    ``i``'s target held over it, ``integral_0^dt exp(A s) ds b_i`` with the continuous input
    ``b_i = e_servo_i / tau_i``, to the same third order as the filter's transition."""
    nz = A.shape[0]
    Ad = A * dt_s
    for i in range(4):
        v = np.zeros(nz)
        v[nr + i] = 1.0 / tau[i]
        av = Ad @ v
        B[:, i] = dt_s * (v + av / 2.0 + (Ad @ av) / 6.0)


@numba.njit(**JIT)
def _propagate_sensitivity(j, kinds, U, F, B, i, nr, dT) -> None:
    """Hypothesis ``j``'s state sensitivity to its parameter one sample on: through the
    transition, plus the parameter's effect on its servo's target (a stuck surface's
    position is the parameter itself)."""
    nz = U.shape[1]
    un = np.empty(nz)
    for q in range(nz):
        acc = 0.0
        for r in range(nz):
            acc += F[q, r] * U[j, r]
        un[q] = acc
    U[j] = un
    if kinds[j] == STUCK:
        U[j, nr + i] = 1.0
    else:
        U[j] += B[:, i] * dT[j]


@numba.njit(**JIT)
def _start_here(j, X, POS, G, values, U, PV, kinds, surfaces, nr, pv0, values0) -> None:
    """Hypothesis ``j`` re-started from the no-fault filter (its fault would start now; a
    stuck surface where the no-fault filter has it), its parameter at its prior (``values0``,
    variance ``pv0``)."""
    X[j + 1] = X[0]
    POS[j + 1] = POS[0]
    G[j + 1] = G[0]
    U[j] = 0.0
    PV[j] = pv0[j]
    values[j] = values0[j]
    if kinds[j] == STUCK:
        i = surfaces[j]
        values[j] = POS[0, i]
        U[j, nr + i] = 1.0


@numba.njit(**JIT)
def _predict_through(
    k, command, X, POS, G, values, U, PV, kinds, surfaces, frozen, cus, Pm, F, Qd, rigid, Fg,
    Cg, lo, hi, a, tau, h, n_sub, wind, work, targets, no_dz, g_out, pv0, values0, B, dT, below,
):  # fmt: skip
    """:func:`_bank` over a hole at row ``k``: the Kalman filter's time update alone (a
    missing measurement), the CUSUMs held."""
    Pn = F @ Pm @ F.T + Qd
    Pm[:, :] = 0.5 * (Pn + Pn.T)
    correct_predict(
        X[0], POS[0], G[0], no_dz, rigid, targets[0], frozen[0], 0.0, tau, lo, hi, Cg, Fg, a, h,
        n_sub, wind, work,
    )  # fmt: skip
    nr = rigid.shape[0]
    for j in range(kinds.shape[0]):
        g_out[k, j] = max(cus[j], 0.0)
        i = surfaces[j]
        if cus[j] > 0.0:
            fault_targets(command[k], kinds[j], surfaces[j], values[j], lo, hi, targets[j + 1])
            correct_predict(
                X[j + 1], POS[j + 1], G[j + 1], no_dz, rigid, targets[j + 1], frozen[j + 1],
                values[j], tau, lo, hi, Cg, Fg, a, h, n_sub, wind, work,
            )  # fmt: skip
            if pv0[j] > 0.0:
                _propagate_sensitivity(j, kinds, U, F, B, i, nr, dT)
        else:
            _start_here(j, X, POS, G, values, U, PV, kinds, surfaces, nr, pv0, values0)
            cus[j] = 0.0
            below[j] = 0


@numba.njit(**JIT)
def _assess(
    g, par, pvar, threshold, total_loss, nd, on, loe_i, named, is_loe, is_stuck, surface_of
):
    """:meth:`EffectivenessEstimator.assess` over the rows of ``g`` (n, hypotheses) and the
    hypotheses' parameters ``par`` and their variances ``pvar``. The first ``nd`` columns
    are the detecting set: per row its margin over the threshold, P(fault) and per surface
    P(fault on it) (``on``: its hypotheses). The naming set (``named[s]``: the hypotheses
    that name surface ``s``'s kind; ``loe_i[s]``: its LOE ones) gives, given a fault on the
    surface, how likely each kind is and the LOE (the mixture of its LOE estimates), hence
    the effectiveness and its standard deviation, and the leader: its best hypothesis on the
    detecting set's leading surface (see the module docstring), its best stuck one where that
    is an LOE estimated at ``total_loss`` or more (:data:`TOTAL_LOSS_LOE`)."""
    n = g.shape[0]
    ns = on.shape[0]
    margin = np.empty(n)
    p_fault = np.empty(n)
    p_surf = np.empty((n, ns))
    eff = np.empty((n, ns))
    eff_sd = np.empty((n, ns))
    leader = np.empty(n, dtype=np.int64)
    loe = np.full(n, np.nan)
    w = np.empty(nd)
    k_of = np.empty(ns)
    nl = loe_i.shape[1]
    for r in range(n):
        top = -np.inf
        lead = 0
        for j in range(nd):
            if g[r, j] - threshold > top:
                top = g[r, j] - threshold
                lead = j
        top0 = max(top, 0.0)
        total = np.exp(-top0)
        w0 = total
        for j in range(nd):
            w[j] = np.exp(g[r, j] - threshold - top0)
            total += w[j]
        for s in range(ns):
            ws = 0.0
            for j in range(nd):
                if on[s, j]:
                    ws += w[j]
            p_s = ws / total
            p_surf[r, s] = p_s
            # given a fault on this surface, its kinds' shares by the naming set's sums,
            # weighted among themselves (no underflow when all are unlikely)
            g_top = -np.inf
            for m in range(named.shape[1]):
                g_top = max(g_top, g[r, named[s, m]])
            u_all = 0.0
            u_loe = 0.0
            u_stuck = 0.0
            for m in range(named.shape[1]):
                j = named[s, m]
                v = np.exp(g[r, j] - g_top)
                u_all += v
                if is_loe[j]:
                    u_loe += v
                elif is_stuck[j]:
                    u_stuck += v
            # the LOE given "an LOE of this surface": the mixture of its LOE estimates,
            # weighted among themselves
            l_top = -np.inf
            for m in range(nl):
                l_top = max(l_top, g[r, loe_i[s, m]])
            v_all = 0.0
            k1 = 0.0
            k2 = 0.0
            for m in range(nl):
                j = loe_i[s, m]
                v = np.exp(g[r, j] - l_top)
                v_all += v
                k1 += v * par[r, j]
                k2 += v * (par[r, j] * par[r, j] + pvar[r, j])
            k_mean = k1 / v_all
            k_second = k2 / v_all
            k_of[s] = k_mean
            q_loe = u_loe / u_all
            q_one = 1.0 - q_loe - u_stuck / u_all  # a bias leaves the surface effective
            mean = 1.0 - p_s + p_s * (q_one + q_loe * (1.0 - k_mean))
            second = 1.0 - p_s + p_s * (q_one + q_loe * (1.0 - 2.0 * k_mean + k_second))
            eff[r, s] = mean
            eff_sd[r, s] = np.sqrt(max(second - mean * mean, 0.0))
        margin[r] = top
        p_fault[r] = 1.0 - w0 / total
        s = surface_of[lead]
        best = named[s, 0]
        for m in range(1, named.shape[1]):
            if g[r, named[s, m]] > g[r, best]:
                best = named[s, m]
        if is_loe[best] and k_of[s] >= total_loss:
            stuck = -1
            for m in range(named.shape[1]):
                j = named[s, m]
                if is_stuck[j] and (stuck < 0 or g[r, j] > g[r, stuck]):
                    stuck = j
            if stuck >= 0:
                best = stuck
        leader[r] = best
        if is_loe[best]:
            loe[r] = k_of[s]
    return margin, p_fault, p_surf, eff, eff_sd, leader, loe


@dataclass
class BankState:
    """What the bank carries from one sample to the next (every filter's state, the
    no-fault filter's covariance and Jacobians, the CUSUMs)."""

    X: np.ndarray
    POS: np.ndarray
    G: np.ndarray
    values: np.ndarray
    U: np.ndarray  # a hypothesis' state sensitivity to its parameter (a stuck position, a size)
    PV: np.ndarray  # ... and its parameter's variance (0: fixed at its grid value)
    cusum: np.ndarray
    Pm: np.ndarray
    A: np.ndarray
    H: np.ndarray
    F: np.ndarray
    K: np.ndarray
    Si: np.ndarray  # the no-fault filter's inverse innovation covariance at the last sample
    e0: np.ndarray  # ... and its innovation (6,)
    B: np.ndarray  # a sample's response of the state to each servo's target (nz, 4)
    stall_hold: np.ndarray  # samples left without evidence after the stall (1,)
    below: np.ndarray  # per hypothesis: samples its sum has not been above 0
    samples: int = 0
    lost: bool = False


@dataclass(frozen=True)
class Estimate:
    """The bank's reading after a sample (or, from :meth:`EffectivenessEstimator.assess` on
    many samples, arrays of them): see the module docstring."""

    alarm: np.ndarray  # bool: some hypothesis at or above the threshold
    p_fault: np.ndarray  # P(any fault)
    p_surface: dict[str, np.ndarray]  # P(fault on the surface)
    effectiveness: dict[str, np.ndarray]  # posterior mean of 1 - LOE (stuck: 0)
    effectiveness_std: dict[str, np.ndarray]
    leader: np.ndarray  # index of the leading hypothesis
    loe: np.ndarray  # posterior-mean LOE of the leader's surface (NaN if it is no LOE)
    margin_nats: np.ndarray  # max_j g_j - threshold: >= 0 is the alarm


@dataclass
class EffectivenessEstimator:
    """The bank over one flight condition's :class:`FilterModel` (``model``)."""

    model: FilterModel
    limits: tuple[np.ndarray, np.ndarray]
    surfaces: tuple[str, ...] = BANK_SURFACES
    fa_budget_per_hour: float = FA_BUDGET_PER_HOUR
    airframe: Airframe = SWIFT
    #: the design choices (docs/estimator.md), here so that a study can vary them
    innovation_dof: float = INNOVATION_DOF
    warmup_s: float = WARMUP_S
    stuck_prior_std_rad: float = STUCK_PRIOR_STD_RAD
    #: the naming set (False: the detecting set names the kind, its LOE the mixture of
    #: its grid values)
    identify: bool = True
    #: in the naming set, the prior spread of an LOE hypothesis' size about its grid value,
    #: and of a bias hypothesis' about its own (0: the grid value itself)
    loe_prior_std: float = LOE_PRIOR_STD
    bias_prior_std_rad: float = BIAS_PRIOR_STD_RAD
    #: evidence is held beyond this angle of attack (rad; None: where the airframe's lift
    #: leaves its linear part, :func:`lift_linear_limit_alpha_rad`; inf: never) and for
    #: ``stall_settle_s`` after
    stall_alpha_rad: float | None = None
    stall_settle_s: float = STALL_SETTLE_S
    cusum_floor_nats: float = CUSUM_FLOOR_NATS
    restart_grace_s: float = RESTART_GRACE_S
    #: in the detecting set, a hypothesis whose parameter is estimated (a stuck position)
    #: re-starts as the naming set's do, ``cusum_floor_nats`` below 0 or after its grace at
    #: or below 0 (False: every detecting hypothesis re-starts at 0, Page's CUSUM, the design
    #: before 2026-12-22)
    free_floor: bool = True
    #: how long (s) a stuck hypothesis' sum may stay at or below 0 before it re-starts,
    #: where it has a floor (None: ``restart_grace_s``, as every other hypothesis)
    stuck_grace_s: float | None = STUCK_GRACE_S
    #: the naming set's LOE at or above which it names the surface stuck (inf: never)
    total_loss_loe: float = TOTAL_LOSS_LOE
    #: the alarm threshold (nats); None: Lorden's for the budget (:func:`alarm_threshold`)
    threshold_nats: float | None = None
    hyps: tuple[Hypothesis, ...] = field(init=False)
    threshold: float = field(init=False)
    state: BankState = field(init=False)

    def __post_init__(self) -> None:
        grid = hypotheses(tuple(self.surfaces))
        #: every hypothesis: the detecting set (its first :attr:`n_detect`), then the naming
        #: set (the same grid again, when :attr:`identify`)
        self.hyps = grid + (grid if self.identify else ())
        self.n_detect = len(grid)
        nh, nd = len(self.hyps), self.n_detect
        if self.stall_alpha_rad is None:
            self.stall_alpha_rad = lift_linear_limit_alpha_rad(self.airframe)
        #: per row of the last :meth:`update`: its evidence held for the stall, and each
        #: hypothesis' parameter (a stuck position, an LOE, a bias) and its variance after it
        self.stalled = np.zeros(0, dtype=np.bool_)
        self.parameters = np.zeros((0, nh))
        self.parameter_var = np.zeros((0, nh))
        self.lo, self.hi = (np.asarray(v, dtype=float) for v in self.limits)
        self._kinds = np.array([FAULT_CODES[h.kind] for h in self.hyps], dtype=np.int64)
        self._surf = np.array([SURFACES.index(h.surface) for h in self.hyps], dtype=np.int64)
        self._frozen = np.zeros((nh + 1, 4), dtype=np.bool_)
        for j, h in enumerate(self.hyps):
            self._frozen[j + 1, self._surf[j]] = h.kind == 'stuck'
        # each hypothesis' parameter at a (re)start, the variance of its prior (0: fixed at
        # its grid value) and the floor its sum may fall to before its filter re-starts:
        # the detecting set as Page's CUSUM (floor 0), only its stuck position free
        detect_std = {'loe': 0.0, 'stuck': self.stuck_prior_std_rad, 'bias': 0.0}
        name_std = {
            'loe': self.loe_prior_std,
            'stuck': self.stuck_prior_std_rad,
            'bias': self.bias_prior_std_rad,
        }
        self._values0 = np.array([h.value for h in self.hyps])
        self._pv0 = np.array(
            [(detect_std if j < nd else name_std)[h.kind] ** 2 for j, h in enumerate(self.hyps)]
        )
        self._floor = np.array(
            [
                self.cusum_floor_nats if j >= nd or (self.free_floor and self._pv0[j] > 0) else 0.0
                for j in range(nh)
            ]
        )
        grace_s = [
            self.restart_grace_s
            if h.kind != 'stuck' or self.stuck_grace_s is None
            else self.stuck_grace_s
            for h in self.hyps
        ]
        self._grace = np.array(
            [round(min(g / self.model.dt_s, 2.0**62)) for g in grace_s], dtype=np.int64
        )
        lorden = alarm_threshold(nd, self.fa_budget_per_hour, 1.0 / self.model.dt_s)
        self.threshold = lorden if self.threshold_nats is None else float(self.threshold_nats)
        nz = self.model.P0.shape[0]
        self._rigid = np.array(RIGID_STATES)
        self._no_record = (np.zeros((0, 6)), np.zeros((0, nz, 6)), np.zeros((0, 6, 6)))
        naming = range(nd, nh) if self.identify else range(nd)

        def of(s: str, kind: str | None, among) -> list[int]:
            hs = self.hyps
            return [j for j in among if hs[j].surface == s and kind in (None, hs[j].kind)]

        surfaces = self.surfaces
        self._groups = (
            nd,
            np.array([[self.hyps[j].surface == s for j in range(nd)] for s in surfaces]),
            np.array([of(s, 'loe', naming) for s in surfaces], dtype=np.int64),
            np.array([of(s, None, naming) for s in surfaces], dtype=np.int64),
            np.array([h.kind == 'loe' for h in self.hyps]),
            np.array([h.kind == 'stuck' for h in self.hyps]),
            np.array([surfaces.index(h.surface) for h in self.hyps], dtype=np.int64),
        )
        self.reset()

    @classmethod
    def for_flight(
        cls,
        airspeed_mps: float,
        turbulence: str,
        noise_std,
        sample_rate_hz: float,
        **choices,
    ) -> EffectivenessEstimator:
        """The bank for flights of the SWIFT at this trim airspeed, turbulence level, IMU
        noise (six standard deviations, SI) and rate; ``choices`` as the fields."""
        model = filter_model(airspeed_mps, turbulence, tuple(noise_std), sample_rate_hz)
        est = cls(model, SWIFT.limits(), **choices)
        checked = CHECKED_THRESHOLD_NATS.get(turbulence)
        if (
            checked is not None
            and 'threshold_nats' not in choices
            and est.fa_budget_per_hour == FA_BUDGET_PER_HOUR
        ):  # the checked threshold, never above Lorden's (``est.threshold`` until now)
            est.threshold_nats = est.threshold = min(checked, est.threshold)
        return est

    def reset(self) -> None:
        """Start over from trim, no evidence (a new flight)."""
        m, nh = self.model, len(self.hyps)
        nz = m.P0.shape[0]
        ng = m.Fg.shape[0]
        values = self._values0.copy()
        stuck = self._kinds == STUCK
        values[stuck] = m.u0[self._surf[stuck]]
        U = np.zeros((nh, nz))
        U[np.flatnonzero(stuck), len(RIGID_STATES) + self._surf[stuck]] = 1.0
        self.state = BankState(
            X=np.tile(m.x0, (nh + 1, 1)),
            POS=np.tile(m.u0, (nh + 1, 1)),
            G=np.zeros((nh + 1, ng)),
            values=values,
            U=U,
            PV=self._pv0.copy(),
            cusum=np.zeros(nh),
            Pm=m.P0.copy(),
            A=np.zeros((nz, nz)),
            H=np.zeros((6, nz)),
            F=np.eye(nz),
            K=np.zeros((nz, 6)),
            Si=np.zeros((6, 6)),
            e0=np.full(6, np.nan),
            B=np.zeros((nz, 4)),
            stall_hold=np.zeros(1, dtype=np.int64),
            below=np.zeros(nh, dtype=np.int64),
        )

    def update(
        self,
        command: np.ndarray,
        imu: np.ndarray,
        record: bool = False,
        measured: np.ndarray | None = None,
        evidence: np.ndarray | None = None,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """Feed samples (``command`` (n, 4) surface demands, ``imu`` (n, 6), FRD, SI) and
        return their CUSUMs (n, hypotheses); rows after the no-fault filter lost the
        aircraft (``state.lost``) repeat the last CUSUMs (no evidence). ``measured`` (n,)
        False marks a hole: a sample time without an IMU sample to use, which the filters
        are predicted through (their time update alone) and which adds no evidence; its
        ``imu`` row is not read; ``evidence`` (n,) False: a measured sample that corrects
        the filters but adds no evidence (the CUSUMs held). ``record``: also the no-fault
        filter's innovations, gains and inverse innovation covariances (what the oracle's
        hypotheses need; NaN innovations and zero gains in a hole)."""
        command = np.ascontiguousarray(np.atleast_2d(command), dtype=float)
        imu = np.ascontiguousarray(np.atleast_2d(imu), dtype=float)
        if command.shape[1:] != (4,) or imu.shape[1:] != (6,) or len(command) != len(imu):
            raise ValueError(
                f'estimator: want commands (n, 4) and IMU (n, 6), got {command.shape} and '
                f'{imu.shape}'
            )
        if measured is None:
            measured = np.ones(len(command), dtype=np.bool_)
        if evidence is None:
            evidence = np.ones(len(command), dtype=np.bool_)
        measured = np.ascontiguousarray(measured, dtype=np.bool_)
        evidence = np.ascontiguousarray(evidence, dtype=np.bool_)
        if measured.shape != (len(command),) or evidence.shape != measured.shape:
            raise ValueError(
                f'estimator: want measured and evidence ({len(command)},), got '
                f'{measured.shape} and {evidence.shape}'
            )
        st, m = self.state, self.model
        n, nh, nz = len(command), len(self.hyps), m.P0.shape[0]
        g = np.empty((n, nh))
        self.stalled = np.zeros(n, dtype=np.bool_)
        self.parameters = np.empty((n, nh))
        self.parameter_var = np.empty((n, nh))
        if record:
            rec = (np.full((n, 6), np.nan), np.zeros((n, nz, 6)), np.zeros((n, 6, 6)))
        else:
            rec = self._no_record
        done = 0
        if not st.lost:
            done = _bank(
                command, imu, measured, evidence, st.samples, st.X, st.POS, st.G, st.values,
                st.U, st.PV, self._kinds, self._surf, self._frozen, st.cusum, st.Pm, st.A, st.H,
                st.F, st.K, st.Si, st.e0, st.B,
                m.Qd, m.Rn, self._rigid, m.Ag, m.Fg, m.Cg, self.lo, self.hi,
                self.airframe, m.dt_s, SUBSTEPS, round(self.warmup_s / m.dt_s),
                self.innovation_dof, self._pv0, self._values0, self.stall_alpha_rad,
                round(self.stall_settle_s / m.dt_s), self._floor,
                self._grace, st.below, st.stall_hold, g,
                self.parameters, self.parameter_var, self.stalled, *rec,
            )  # fmt: skip
            st.samples += done
            st.lost = done < n
        g[done:] = np.maximum(st.cusum, 0.0)
        self.parameters[done:] = st.values
        self.parameter_var[done:] = st.PV
        return g, (rec if record else None)

    def assess(self, g: np.ndarray, parameters: np.ndarray, parameter_var: np.ndarray) -> Estimate:
        """The bank's reading from CUSUMs ``g`` (hypotheses,) or (n, hypotheses) and the
        hypotheses' parameters and their variances of the same rows (:attr:`parameters`,
        :attr:`parameter_var` after :meth:`update`: the naming set's LOE is read from them)."""
        g = np.ascontiguousarray(np.atleast_2d(g), dtype=float)
        par = np.ascontiguousarray(np.atleast_2d(parameters), dtype=float)
        pvar = np.ascontiguousarray(np.atleast_2d(parameter_var), dtype=float)
        if par.shape != g.shape or pvar.shape != g.shape:
            raise ValueError(
                f'estimator: parameters {par.shape} and variances {pvar.shape} are not the '
                f"CUSUMs' {g.shape}"
            )
        margin, p_fault, p_surf, eff, sd, leader, loe = _assess(
            g, par, pvar, self.threshold, self.total_loss_loe, *self._groups
        )
        names = self.surfaces
        return Estimate(
            alarm=margin >= 0.0,
            p_fault=p_fault,
            p_surface={s: p_surf[:, i] for i, s in enumerate(names)},
            effectiveness={s: eff[:, i] for i, s in enumerate(names)},
            effectiveness_std={s: sd[:, i] for i, s in enumerate(names)},
            leader=leader,
            loe=loe,
            margin_nats=margin,
        )
