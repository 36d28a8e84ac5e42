"""The effectiveness estimator as a monitor: one (demand, IMU) pair at a time -> a health level.

What the ``effectiveness_estimator`` node runs per sample (and the offline replay on a
record): :class:`~swift_fdi.estimation.bank.EffectivenessEstimator` over pairs of the surface
demand and the raw IMU sample stamped alike, with the rules every monitor shares
(:class:`~swift_fdi.core.status.StreamMonitor`): STALE without input, WARN for what it cannot
use (no demand to pair with, a sample spacing the model does not step at, a gap, the model no
longer describing the flight), ERROR while the bank is over its threshold. A gap or time going
back starts the bank again from trim (a new flight, a looped bag): never an alarm.

A sample it refuses (no demand, a value not finite) or one that never came leaves a hole in a
stream that goes on: the bank is predicted through it under the last demand (a Kalman filter's
time update for a missing measurement), gathers no evidence there, and goes on with the
evidence it had. Stepping the next sample from an older state instead (what it did before)
read the hole as model error: 4 false alarms in 12 light-turbulence development flights of
120 s with 40 holes of 5 samples each (docs/estimator.md).

Near the stall (the no-fault filter's angle of attack where the lift curve has left its linear
part, short of its peak) the model is outside what it describes well: the bank gathers no
evidence there (WARN), and keeps what it had.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
import math

import numpy as np
from swift_msgs_py.levels import OK, STALE, WARN
from swift_msgs_py.names import (
    KEY_FAULT_DETECTED_AT,
    KEY_ISOLATED_SURFACE,
    KEY_LATCHED_SINCE,
    KEY_MODEL,
    KEY_P_FAULT,
    KEY_SAMPLES,
)

from swift_fdi.core.hysteresis import LATCH, Hysteresis, Latch
from swift_fdi.core.status import StaleWatch, Status, StreamMonitor, fmt_number
from swift_fdi.estimation.bank import EffectivenessEstimator, Estimate

#: A step between samples this far from the model's (relative) is refused: the filters step
#: the aircraft at a fixed rate.
SPACING_TOLERANCE = 0.2
#: A step longer than this (s), or time going back, starts the bank again.
RESTART_GAP_S = 0.5
#: After a hole of n sample times the filters settle for this many times n samples (their
#: correction large, their states apart) before evidence counts again (the CUSUMs held).
HOLE_SETTLE = 2.0
#: Why a sample without its demand is refused.
NO_DEMAND = 'no surface demand stamped alike'
#: Kind names in the status.
KIND_WORDS = {'loe': 'loss of effectiveness', 'stuck': 'stuck', 'bias': 'bias'}


class EstimatorMonitor(StreamMonitor):
    """The estimator's decision and status; see the module docstring. With ``latch`` a
    confirmed fault stays ERROR, with the finding (surface, kind, LOE) it was confirmed with,
    until :meth:`reset_alarm`."""

    def __init__(
        self, estimator: EffectivenessEstimator, stale_after_s: float = 1.0, latch: bool = LATCH
    ) -> None:
        self.est = estimator
        self.dt_s = estimator.model.dt_s
        self._alarm = Hysteresis(1)  # the bank's threshold is the decision: no persistence
        self._latch = Latch(latch)
        #: the finding the alarm was confirmed with: surface, kind, LOE, effectiveness, sd
        self._finding: tuple[str, str, float, float, float] | None = None
        self._watch = StaleWatch(stale_after_s)
        self.model_id = (
            f'glr-bank: {estimator.n_detect} hypotheses detect, threshold '
            f'{estimator.threshold:.1f} nats ({estimator.fa_budget_per_hour:g} false alarms/h)'
            + (
                f'; {len(estimator.hyps) - estimator.n_detect} name the kind'
                if estimator.identify
                else ''
            )
        )
        self.reading: Estimate | None = None
        #: the no-fault filter's innovation at the last sample :meth:`update` took (six
        #: channels, body FRD, SI) and its variances (the diagonal of its covariance); None
        #: after a sample it refused, near the stall (where the bank holds its evidence: the
        #: model is no evidence there) and once the filter lost the aircraft
        self.innovation: tuple[np.ndarray, np.ndarray] | None = None
        self.samples = 0
        self.alarms = 0
        self.rejected = 0
        self.restarts = 0
        self.fault_detected_at_s: float | None = None
        self.missing = 0
        self.stall_samples = 0  # samples whose evidence was held for the stall
        self._stalled = False
        self._bank_t: float | None = None  # the stamp of the bank's last step
        self._held: np.ndarray | None = None  # the demand it stepped with
        self._missing_before = 0
        self._hole = 0  # the rows of the hole the bank is in
        self._settle = 0  # rows left before evidence counts again
        self._rejected_why = ''
        self._restart_why = ''
        self._lost = False
        self._since_restart = 0
        self._warmup = round(estimator.warmup_s / self.dt_s)
        self.level = STALE
        self.message = 'waiting for the first sample'

    def restart(self, t_s: float, why: str) -> None:
        """Start the bank again from trim (no evidence), the alarm cleared."""
        self.est.reset()
        self._since_restart = 0
        self._lost = False
        self._alarm.reset(False)
        self.reading = None
        self.restarts += 1
        self._restart_why = f'restarted at {t_s:.2f} s: {why}'

    def _classify(self, t_s: float, demand: np.ndarray, imu: np.ndarray) -> _Plan:
        """What a pair stamped ``t_s`` does, from its stamp and values alone (the spacing is
        taken from the bank's last step, so a refused sample leaves a hole, not a shift)."""
        restart, missing = '', 0
        if self._bank_t is not None:
            step = t_s - self._bank_t
            if step <= 0.0 or step > RESTART_GAP_S:
                restart = 'time went back' if step <= 0.0 else f'a {step:.2f} s gap'
            else:
                m = round(step / self.dt_s)
                if m < 1 or abs(step / self.dt_s - m) > SPACING_TOLERANCE:
                    why = f'sample spacing {step:.4f} s, the model steps {self.dt_s:.4f} s'
                    return _Plan('', why)
                missing = m - 1
        if restart:
            self._bank_t = self._held = None
            self._hole = self._settle = 0
        why = ''
        demand_finite = bool(np.isfinite(demand).all())
        if not demand_finite and np.isnan(demand).all():
            why = NO_DEMAND
        elif not (demand_finite and np.isfinite(imu).all()):
            why = 'a demand or IMU value is not finite'
        gap_demand = self._held
        held = demand if demand_finite else gap_demand
        if held is None:  # nothing yet to predict the aircraft with
            return _Plan(restart, why)
        self._bank_t, self._held = t_s, held
        self._hole += missing
        evidence = False
        if why:
            self._hole += 1
        else:
            if self._hole:  # the filters settle after a hole before evidence counts again
                self._settle = math.ceil(HOLE_SETTLE * self._hole)
                self._hole = 0
            evidence = self._settle == 0
            self._settle = max(self._settle - 1, 0)
        return _Plan(restart, why, missing, True, held, gap_demand, evidence)

    def update(self, t_s: float, demand: np.ndarray, imu: np.ndarray) -> bool:
        """One pair: the four surface demands (rad, throttle 0-1; all NaN: none came) and
        the IMU sample (FRD, SI) stamped ``t_s``; True when the level changed."""
        demand, imu = np.asarray(demand, dtype=float), np.asarray(imu, dtype=float)
        plan = self._classify(t_s, demand, imu)
        if plan.restart:
            self.restart(t_s, plan.restart)
        if not plan.steps:
            return self.reject(t_s, plan.why)
        rows = _bank_rows(plan.missing + 1)
        plan.fill(imu, rows, 0)
        d, y, measured, evidence = rows
        est = self.est
        g, _ = est.update(d, y, False, measured, evidence)
        self.missing += plan.missing
        self.innovation = None
        if plan.why:
            return self.reject(t_s, plan.why)
        st = est.state
        if not (st.lost or est.stalled[-1]):  # near the stall: no evidence
            # the last sample's, as residuals.innovation_variances reads a record's row
            self.innovation = (st.e0.copy(), np.linalg.inv(st.Si).diagonal().copy())
        reading = est.assess(g[-1], est.parameters[-1], est.parameter_var[-1])
        stalled = bool(est.stalled[-1])
        return self._take(t_s, reading, self.est.state.lost, plan.missing, stalled)

    def run(
        self, t_s: np.ndarray, demand: np.ndarray, imu: np.ndarray, record: bool = False
    ) -> Iterator[tuple[bool, Estimate | None, int]]:
        """:meth:`update` over a record (``demand`` (n, 4), ``imu`` (n, 6)), the bank
        stepped in one call per stretch between restarts (the same decisions, faster).
        Yields after each sample, the monitor then in that sample's state: (level changed,
        the stretch's reading or None for a refused sample, the sample's row in it).
        ``record``: keep each stretch's no-fault filter run in ``recorded`` (innovations,
        gains, inverse innovation covariances of its rows: what the oracle needs)."""
        self.recorded: list[tuple[np.ndarray, ...]] = []
        t_s = np.asarray(t_s, dtype=float)
        demand, imu = np.asarray(demand, dtype=float), np.asarray(imu, dtype=float)
        plan = [self._classify(float(t), d, y) for t, d, y in zip(t_s, demand, imu, strict=True)]
        starts = sorted({0, *(k for k, p in enumerate(plan) if p.restart)})
        for a, b in zip(starts, starts[1:] + [len(plan)], strict=True):
            if plan[a].restart:
                self.restart(float(t_s[a]), plan[a].restart)
            rows = _bank_rows(sum(p.missing + 1 for p in plan[a:b] if p.steps))
            row_of: dict[int, int] = {}
            r = 0
            for k in range(a, b):
                if plan[k].steps:
                    row_of[k] = plan[k].fill(imu[k], rows, r)
                    r = row_of[k] + 1
            readings, stalled = None, np.zeros(0, dtype=np.bool_)
            if r:
                d, y, measured, evidence = rows
                before = self.est.state.samples
                g, rec = self.est.update(d, y, record, measured, evidence)
                if rec is not None:
                    self.recorded.append(rec)
                done = self.est.state.samples - before
                est = self.est
                readings = est.assess(g, est.parameters, est.parameter_var)
                stalled = est.stalled
            for k in range(a, b):
                t, p = float(t_s[k]), plan[k]
                self.missing += p.missing
                if not p.steps or p.why:
                    yield self.reject(t, p.why), None, -1
                    continue
                m = row_of[k]
                change = self._take(t, _row(readings, m), m >= done, p.missing, bool(stalled[m]))
                yield change, readings, m

    def _take(
        self, t_s: float, reading: Estimate, lost: bool, missing: int = 0, stalled: bool = False
    ) -> bool:
        """The bank's reading after an accepted pair (``lost``: its no-fault filter had lost
        the aircraft by then; ``missing``: sample times before it without a sample, which
        the bank was predicted through; ``stalled``: its evidence held, the angle of attack
        near the stall): the alarm and the level."""
        self._watch.seen(t_s)
        self.reading = reading
        self._lost = lost
        self._stalled = stalled
        self.stall_samples += stalled
        self.samples += 1
        self._since_restart += 1
        self._rejected_why = ''
        self._missing_before = missing
        if self._alarm.update(bool(reading.alarm[0])) and self._alarm.state:
            if not self._latch.held:
                self._finding = self._current_finding()
            self.alarms += self._confirm(t_s)
            if self.fault_detected_at_s is None:
                self.fault_detected_at_s = t_s
        return self._set_level()

    def reject(self, t_s: float, why: str) -> bool:
        """A sample that cannot be used: WARN, the bank untouched; True on a level change."""
        self.innovation = None
        self._watch.seen(t_s)
        self.rejected += 1
        self._rejected_why = why
        return self._set_level()

    def leader(self) -> tuple[str, str, float]:
        """(surface, kind, LOE estimate or NaN) of the leading hypothesis."""
        if self.reading is None:
            return '', '', math.nan
        h = self.est.hyps[int(self.reading.leader[0])]
        return h.surface, h.kind, float(self.reading.loe[0])

    def _current_finding(self) -> tuple[str, str, float, float, float]:
        """The leading hypothesis now: surface, kind, LOE, its effectiveness and sd."""
        surface, kind, loe = self.leader()
        e = float(self.reading.effectiveness[surface][0])
        return surface, kind, loe, e, float(self.reading.effectiveness_std[surface][0])

    def finding(self) -> tuple[str, str, float, float, float] | None:
        """What the ERROR status reports: the bank's leader while it is over its threshold,
        the finding the latch holds after (None without an alarm)."""
        if self._alarm.state and self.reading is not None:
            return self._current_finding()
        return self._finding if self._latch.held else None

    def reset_alarm(self) -> tuple[bool, str]:
        self._finding = None
        return super().reset_alarm()

    def _set_level(self) -> bool:
        finding = self.finding()
        rejected = ''
        if self._rejected_why:
            rejected = f'sample rejected: {self._rejected_why} ({self.rejected} so far)'
        elif self._missing_before:
            rejected = (
                f'{self._missing_before} sample(s) missing before this one, the model '
                f'predicted through them ({self.missing} so far)'
            )
        elif self._stalled:
            rejected = (
                'angle of attack near the stall (the lift curve off its linear part) now or '
                f'in the last {self.est.stall_settle_s:g} s: beyond the model, no evidence '
                f'({self.stall_samples} samples so far)'
            )
        error = None
        if finding is not None:
            surface, kind, loe, e, sd = finding
            error = f'{surface} {KIND_WORDS[kind]}'
            if kind == 'loe':
                error += f' {loe * 100:.0f} %'
            error = f'{error}: effectiveness {e:.2f} +- {sd:.2f}{self.latch_note()}'
        ranked = self._ranked(error, rejected)
        if ranked is not None:
            level, msg = ranked
        elif self._lost:
            level, msg = WARN, 'the model no longer describes the flight: no evidence'
        elif self._since_restart < self._warmup:
            level, msg = OK, f'settling ({self._since_restart}/{self._warmup} samples)'
            if self._restart_why:
                level, msg = WARN, f'{self._restart_why}; {msg}'
        else:
            level, msg = OK, 'nominal'
        return self._change_level(level, msg)

    def status(self) -> Status:
        """Level, message and the figures: per surface its effectiveness, its standard
        deviation and P(fault on it); the leading fault, its kind and LOE estimate."""
        values: dict[str, str] = {}
        r = self.reading
        for s in self.est.surfaces:
            values[f'effectiveness_{s}'] = fmt_number(r.effectiveness[s][0] if r else None)
            values[f'effectiveness_std_{s}'] = fmt_number(r.effectiveness_std[s][0] if r else None)
            values[f'p_{s}'] = fmt_number(r.p_surface[s][0] if r else None)
        surface, kind, loe, *_ = self.finding() or ('', '', None)
        values.update(
            {
                KEY_P_FAULT: fmt_number(r.p_fault[0] if r else None),
                KEY_ISOLATED_SURFACE: surface,
                'fault_kind': kind,
                'loe_estimate': fmt_number(loe) if kind == 'loe' else '',
                KEY_FAULT_DETECTED_AT: fmt_number(self.fault_detected_at_s),
                KEY_LATCHED_SINCE: fmt_number(self.latched_since_s),
                KEY_SAMPLES: str(self.samples),
                KEY_MODEL: self.model_id,
                'alarms': str(self.alarms),
                'rejected_samples': str(self.rejected),
                'missing_samples': str(self.missing),
                'stall_samples': str(self.stall_samples),
                'restarts': str(self.restarts),
            }
        )
        return Status(self.level, self.message, values)


@dataclass(frozen=True)
class _Plan:
    """What :meth:`EstimatorMonitor._classify` makes of a pair: restart the bank first
    (why, or ''), refuse it as evidence (why, or ''), the sample times missing before it,
    and whether the bank steps at it (with ``demand``; the missing ones with
    ``gap_demand``, the last demand it had: a surface holds its last command)."""

    restart: str
    why: str
    missing: int = 0
    steps: bool = False
    demand: np.ndarray | None = None
    gap_demand: np.ndarray | None = None
    evidence: bool = False

    def fill(self, imu: np.ndarray, rows: tuple[np.ndarray, ...], r: int) -> int:
        """Write this pair's bank rows (the holes first, then its own) into ``rows``
        (demands, IMU filled with NaN, measured, evidence) from row ``r``; returns its own."""
        d, y, measured, evidence = rows
        n = self.missing
        d[r : r + n] = self.gap_demand
        r += n
        d[r], y[r], measured[r], evidence[r] = self.demand, imu, not self.why, self.evidence
        return r


def _bank_rows(n: int) -> tuple[np.ndarray, ...]:
    """Room for ``n`` bank rows: demands, IMU (NaN: a hole's), measured, evidence."""
    return (
        np.empty((n, 4)),
        np.full((n, 6), np.nan),
        np.zeros(n, dtype=np.bool_),
        np.zeros(n, dtype=np.bool_),
    )


def _row(r: Estimate, m: int) -> Estimate:
    """Row ``m`` of a many-sample reading, as a one-sample reading."""
    return Estimate(
        alarm=r.alarm[m : m + 1],
        p_fault=r.p_fault[m : m + 1],
        p_surface={s: v[m : m + 1] for s, v in r.p_surface.items()},
        effectiveness={s: v[m : m + 1] for s, v in r.effectiveness.items()},
        effectiveness_std={s: v[m : m + 1] for s, v in r.effectiveness_std.items()},
        leader=r.leader[m : m + 1],
        loe=r.loe[m : m + 1],
        margin_nats=r.margin_nats[m : m + 1],
    )
