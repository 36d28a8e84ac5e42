"""The effectiveness estimator as a monitor: one (demand, IMU) pair at a time -> a health level.

What the ``effectiveness_estimator`` node runs per sample (and the offline replay on a
record): :class:`~swift_fdi.estimation.bank.EffectivenessEstimator` over pairs of the surface
demand and the raw IMU sample stamped alike, with the rules every monitor shares
(:class:`~swift_fdi.core.status.StreamMonitor`): STALE without input, WARN for what it cannot
use (no demand to pair with, a sample spacing the model does not step at, a gap, the model no
longer describing the flight), ERROR while the bank is over its threshold. A gap or time going
back starts the bank again from trim (a new flight, a looped bag): never an alarm.
"""

from __future__ import annotations

from collections.abc import Iterator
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
#: Two stamps this close are the same sample time (s): a sample and its demand pair.
SAME_STAMP_S = 1e-6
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
            f'glr-bank: {len(estimator.hyps)} hypotheses, threshold '
            f'{estimator.threshold:.1f} nats ({estimator.fa_budget_per_hour:g} false alarms/h)'
        )
        self.reading: Estimate | None = None
        self.samples = 0
        self.alarms = 0
        self.rejected = 0
        self.restarts = 0
        self.fault_detected_at_s: float | None = None
        self._last_t: float | None = None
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

    def _classify(self, t_s: float, demand: np.ndarray, imu: np.ndarray) -> tuple[str, str]:
        """What a pair stamped ``t_s`` does, from its stamp and values alone: (why the bank
        restarts first or '', why the pair is refused or '')."""
        last, self._last_t = self._last_t, t_s
        restart = ''
        if last is not None:
            step = t_s - last
            if step <= 0.0 or step > RESTART_GAP_S:
                restart = 'time went back' if step <= 0.0 else f'a {step:.2f} s gap'
            elif abs(step / self.dt_s - 1.0) > SPACING_TOLERANCE:
                return '', f'sample spacing {step:.4f} s, the model steps {self.dt_s:.4f} s'
        if np.isnan(demand).all():
            return restart, NO_DEMAND
        if not (np.isfinite(demand).all() and np.isfinite(imu).all()):
            return restart, 'a demand or IMU value is not finite'
        return restart, ''

    def update(self, t_s: float, demand: np.ndarray, imu: np.ndarray) -> bool:
        """One pair: the four surface demands (rad, throttle 0-1) and the IMU sample (FRD, SI)
        stamped ``t_s``; True when the level changed."""
        demand, imu = np.asarray(demand, dtype=float), np.asarray(imu, dtype=float)
        restart, why = self._classify(t_s, demand, imu)
        if restart:
            self.restart(t_s, restart)
        if why:
            return self.reject(t_s, why)
        g, _ = self.est.update(demand[None, :], imu[None, :])
        return self._take(t_s, self.est.assess(g[-1]), self.est.state.lost)

    def run(
        self, t_s: np.ndarray, demand: np.ndarray, imu: np.ndarray, record: bool = False
    ) -> Iterator[tuple[bool, Estimate | None, int]]:
        """:meth:`update` over a record (``demand`` (n, 4), ``imu`` (n, 6)), the bank
        stepped in one call per stretch between restarts (the same decisions, faster).
        Yields after each sample, the monitor then in that sample's state: (level changed,
        the stretch's reading or None for a refused sample, the sample's row in it).
        ``record``: keep each stretch's no-fault filter run in ``recorded`` (innovations,
        gains, inverse innovation covariances of its samples: what the oracle needs)."""
        self.recorded: list[tuple[np.ndarray, ...]] = []
        t_s = np.asarray(t_s, dtype=float)
        plan = [self._classify(float(t), d, y) for t, d, y in zip(t_s, demand, imu, strict=True)]
        self._last_t = None  # the replay below classifies nothing again
        starts = [0] + [k for k, (r, _) in enumerate(plan) if r]
        readings: dict[int, tuple[Estimate, int]] = {}
        for a, b in zip(starts, starts[1:] + [len(plan)], strict=True):
            use = [k for k in range(a, b) if not plan[k][1]]
            if a > 0:
                self.restart(float(t_s[a]), plan[a][0])
            done = 0
            if use:
                before = self.est.state.samples
                g, rec = self.est.update(demand[use], imu[use], record=record)
                if rec is not None:
                    self.recorded.append(rec)
                done = self.est.state.samples - before
                r = self.est.assess(g)
                readings = {k: (r, m) for m, k in enumerate(use)}
            for k in range(a, b):
                t = float(t_s[k])
                if plan[k][1]:
                    yield self.reject(t, plan[k][1]), None, -1
                    continue
                r, m = readings[k]
                yield self._take(t, _row(r, m), m >= done), r, m
        self._last_t = float(t_s[-1]) if len(t_s) else None

    def _take(self, t_s: float, reading: Estimate, lost: bool) -> bool:
        """The bank's reading after an accepted pair (``lost``: its no-fault filter had lost
        the aircraft by then): the alarm and the level."""
        self._watch.seen(t_s)
        self.reading = reading
        self._lost = lost
        self.samples += 1
        self._since_restart += 1
        self._rejected_why = ''
        if self._alarm.update(bool(reading.alarm[0])) and self._alarm.state:
            if not self._latch.held:
                self._finding = self._current_finding()
            self.alarms += self._confirm(t_s)
            if self.fault_detected_at_s is None:
                self.fault_detected_at_s = t_s
        return self._set_level()

    def reject(self, t_s: float, why: str) -> bool:
        """A sample that cannot be used: WARN, the bank untouched; True on a level change."""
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
                'restarts': str(self.restarts),
            }
        )
        return Status(self.level, self.message, values)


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
