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

import math

import numpy as np
from swift_msgs_py.levels import ERROR, OK, STALE, WARN
from swift_msgs_py.names import (
    KEY_FAULT_DETECTED_AT,
    KEY_ISOLATED_SURFACE,
    KEY_MODEL,
    KEY_P_FAULT,
    KEY_SAMPLES,
)

from swift_fdi.core.hysteresis import Hysteresis
from swift_fdi.core.status import StaleWatch, Status, StreamMonitor, fmt_number
from swift_fdi.estimation.bank import EffectivenessEstimator, Estimate

#: A step between samples this far from the model's (relative) is refused: the filters step
#: the aircraft at a fixed rate.
SPACING_TOLERANCE = 0.2
#: A step longer than this (s), or time going back, starts the bank again.
RESTART_GAP_S = 0.5
#: Kind names in the status.
KIND_WORDS = {'loe': 'loss of effectiveness', 'stuck': 'stuck', 'bias': 'bias'}


class EstimatorMonitor(StreamMonitor):
    """The estimator's decision and status; see the module docstring."""

    def __init__(self, estimator: EffectivenessEstimator, stale_after_s: float = 1.0) -> None:
        self.est = estimator
        self.dt_s = estimator.model.dt_s
        self._alarm = Hysteresis(1)  # the bank's threshold is the decision: no persistence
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
        self.level = STALE
        self.message = 'waiting for the first sample'

    def configure(self, stale_after_s: float | None = None) -> None:
        """Change the stale rule in flight; ValueError (and no change) for a bad value."""
        if stale_after_s is not None:
            if not stale_after_s > 0.0:
                raise ValueError(f'stale_after must be > 0 s, got {stale_after_s}')
            self._watch.stale_after_s = float(stale_after_s)

    def restart(self, t_s: float, why: str) -> None:
        """Start the bank again from trim (no evidence), the alarm cleared."""
        self.est.reset()
        self._alarm.reset(False)
        self.reading = None
        self.restarts += 1
        self._restart_why = f'restarted at {t_s:.2f} s: {why}'

    def update(self, t_s: float, demand: np.ndarray, imu: np.ndarray) -> bool:
        """One pair: the four surface demands (rad, throttle 0-1) and the IMU sample (FRD, SI)
        stamped ``t_s``; True when the level changed."""
        self._watch.seen(t_s)
        last, self._last_t = self._last_t, t_s
        if last is not None:
            step = t_s - last
            if step <= 0.0 or step > RESTART_GAP_S:
                self.restart(t_s, 'time went back' if step <= 0.0 else f'a {step:.2f} s gap')
            elif abs(step / self.dt_s - 1.0) > SPACING_TOLERANCE:
                return self.reject(
                    t_s, f'sample spacing {step:.4f} s, the model steps {self.dt_s:.4f} s'
                )
        demand, imu = np.asarray(demand, dtype=float), np.asarray(imu, dtype=float)
        if not (np.isfinite(demand).all() and np.isfinite(imu).all()):
            return self.reject(t_s, 'a demand or IMU value is not finite')
        g, _ = self.est.update(demand[None, :], imu[None, :])
        self.reading = self.est.assess(g[-1])
        self.samples += 1
        self._rejected_why = ''
        if self._alarm.update(bool(self.reading.alarm[0])) and self.alarm:
            self.alarms += 1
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

    def _set_level(self) -> bool:
        if self._watch.stale:
            level, msg = STALE, self._watch.message()
        elif self._rejected_why:
            level, msg = WARN, f'sample rejected: {self._rejected_why} ({self.rejected} so far)'
        elif self.alarm:
            surface, kind, loe = self.leader()
            e = self.reading.effectiveness[surface][0]
            sd = self.reading.effectiveness_std[surface][0]
            msg = f'{surface} {KIND_WORDS[kind]}'
            if kind == 'loe':
                msg += f' {loe * 100:.0f} %'
            level, msg = ERROR, f'{msg}: effectiveness {e:.2f} +- {sd:.2f}'
        elif self.est.state.lost:
            level, msg = WARN, 'the model no longer describes the flight: no evidence'
        elif self._restart_why and self.samples < 50:
            level, msg = WARN, self._restart_why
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
        surface, kind, loe = self.leader()
        values.update(
            {
                KEY_P_FAULT: fmt_number(r.p_fault[0] if r else None),
                KEY_ISOLATED_SURFACE: surface if self.alarm else '',
                'fault_kind': kind if self.alarm else '',
                'loe_estimate': fmt_number(loe) if self.alarm and kind == 'loe' else '',
                KEY_FAULT_DETECTED_AT: fmt_number(self.fault_detected_at_s),
                KEY_SAMPLES: str(self.samples),
                KEY_MODEL: self.model_id,
                'alarms': str(self.alarms),
                'rejected_samples': str(self.rejected),
                'restarts': str(self.restarts),
            }
        )
        return Status(self.level, self.message, values)
