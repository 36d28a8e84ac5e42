"""Online monitors: the decision logic of the detector and isolator nodes, without ROS.

A :class:`DetectorMonitor` turns one filtered IMU sample at a time into a health level: the
posterior of a fault, an alarm after the samples of :data:`PERSISTENCE` sample periods in a
row above :data:`THRESHOLD` (one outlier raises nothing), cleared after as long below it. It says
WARN for degraded input (a NaN/Inf sample, a gap in the stream) and STALE when no sample
came for ``stale_after_s``. ``fault_detected_at_s`` keeps the first alarm of the flight.

An :class:`IsolatorMonitor` classifies elevator vs aileron while a detector reports a fault,
and decides on the mean posterior over the fault episode (a single sample is noisy).

The node modules only translate messages to and from these classes; bag replay (offline)
uses the same classes, so both reach the same decisions on the same samples.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
import math

import numpy as np
from swift_msgs_py.levels import ERROR, OK, STALE, WARN
from swift_msgs_py.names import (
    KEY_FAULT_DETECTED_AT,
    KEY_ISOLATED_SURFACE,
    KEY_LATCHED_SINCE,
    KEY_MODEL,
    KEY_P_AILERON,
    KEY_P_ELEVATOR,
    KEY_P_FAULT,
    KEY_P_NOMINAL,
    KEY_SAMPLES,
)

from swift_fdi.core.hysteresis import LATCH, Hysteresis, Latch, check_persistence
from swift_fdi.core.status import (
    StaleWatch,
    Status,
    StreamMonitor,
    check_stale_after,
    fmt_number,
)
from swift_fdi.core.stream_filter import MONITOR_WINDOW

#: Alarm threshold on P(fault) and confirmation length (samples; 0.5 s at 50 Hz). Chosen on
#: validation flights (seeds 300-333, calm air, 50% LOE) that neither training nor the honest
#: evaluation use: with 0.5 and 10 samples the elevator detector raised 9 to 49 false alarm
#: samples per nominal flight; with 0.7 and 25, none, and it still found every elevator LOE.
THRESHOLD = 0.7
PERSISTENCE = 25
#: No sample for this long (s) -> STALE.
STALE_AFTER_S = 1.0
#: A step between samples longer than this many nominal sample periods is a gap (WARN).
GAP_PERIODS = 5.0
#: A filtered sample whose moving mean is over fewer than this share of its window's samples
#: (the input lost, or refused by the filter for bad stamps) gives no verdict: WARN, and the
#: persistence starts over. The models know means over a full window; over half of it (every
#: other sample stamped twice: a 25 Hz stream) the mean is noisier than anything they were
#: trained on, and in calm air the elevator SVM confirmed a fault on it (bench/robustness.py,
#: flight 622). 0.6 leaves random losses of up to 20 % (20 +- 2 of 25 samples) deciding.
MIN_WINDOW_FILL = 0.6


#: Actuator commands silent this long (s, the node's clock), once heard, suspend a detector's
#: verdict (a dead controller); 0 turns the rule off.
COMMANDS_TIMEOUT_S = 0.5


def _commands_watch(timeout_s: float) -> StaleWatch | None:
    """The watch on the actuator commands (None when the rule is off); ValueError for a
    negative or non-finite timeout."""
    if not (math.isfinite(timeout_s) and timeout_s >= 0.0):
        raise ValueError(f'commands_timeout must be >= 0 s, got {timeout_s}')
    return StaleWatch(timeout_s) if timeout_s > 0.0 else None


class DetectorMonitor(StreamMonitor):
    """One actuator's fault detector.

    ``p_fault`` maps one feature row (ax, ay, az m/s^2, p, q, r rad/s, body FRD) to
    P(fault); ``sample_rate_hz`` is the rate the model was trained for (gap detection, and
    the period the persistence is held in: ``persistence`` periods of the samples' stamps,
    so a stream that loses samples confirms after the same flight time, not later), and
    ``window`` the moving mean's samples it was trained on: once the stream has run for a
    window, a sample with fewer than ``min_window_fill`` of them in the window before it
    (counted from the stamps that came; :data:`MIN_WINDOW_FILL`) is a thin one, WARN and no
    verdict.

    The models learnt a closed loop: the aircraft under its controller. Once actuator commands
    have been heard (:meth:`commands_heard`), commands that stop for ``commands_timeout_s``
    (a dead controller: the surfaces then hold whatever the servos last had) make it WARN
    ``no actuator commands`` and withhold its verdict, since what it sees is no longer the
    aircraft it knows; the persistence starts over when they return. ``commands_timeout_s``
    0, or commands never heard (an IMU-only graph): the rule is off.

    With ``latch`` a confirmed alarm stays ERROR until :meth:`reset_alarm`, whatever the
    posterior does after; without, it clears after ``persistence`` samples below.
    """

    def __init__(
        self,
        p_fault: Callable[[np.ndarray], float],
        model_id: str,
        sample_rate_hz: float,
        threshold: float = THRESHOLD,
        persistence: int = PERSISTENCE,
        stale_after_s: float = STALE_AFTER_S,
        commands_timeout_s: float = COMMANDS_TIMEOUT_S,
        latch: bool = LATCH,
        window: int = MONITOR_WINDOW,
        min_window_fill: float = MIN_WINDOW_FILL,
    ) -> None:
        if not 0.0 < threshold < 1.0:
            raise ValueError(f'threshold must be in (0, 1), got {threshold}')
        if not sample_rate_hz > 0.0:
            raise ValueError(f'sample_rate_hz must be > 0, got {sample_rate_hz}')
        if int(window) != window or window < 1:
            raise ValueError(f'window must be a whole number of samples >= 1, got {window}')
        if not 0.0 <= min_window_fill <= 1.0:
            raise ValueError(f'min_window_fill must be in [0, 1], got {min_window_fill}')
        self._p_fault = p_fault
        p_fault(np.zeros(6))  # a posterior that cannot take a sample fails here, not in flight
        self.model_id = model_id
        self.threshold = float(threshold)
        self._alarm = Hysteresis(persistence, 1.0 / sample_rate_hz)
        self._latch = Latch(latch)
        self._watch = StaleWatch(stale_after_s)
        self._commands = _commands_watch(commands_timeout_s)
        self.gap_s = GAP_PERIODS / sample_rate_hz
        self.window = int(window)
        self.min_window_fill = float(min_window_fill)
        # stamps within (t - window + half a period, t]: a full window holds ``window``
        self._window_s = (self.window - 0.5) / sample_rate_hz
        self._recent: deque[float] = deque()
        self._first_t_s: float | None = None
        self.samples = 0
        self.rejected = 0
        self.gaps = 0
        self.thin = 0
        self.alarms = 0
        self.p_fault = math.nan
        self.fault_detected_at_s: float | None = None
        self._degraded = ''
        self.level = STALE
        self.message = 'waiting for the first sample'

    def configure(
        self,
        threshold: float | None = None,
        persistence: int | None = None,
        stale_after_s: float | None = None,
        commands_timeout_s: float | None = None,
    ) -> None:
        """Change the alarm rule in flight (a node's parameters); ValueError naming what is
        wrong, and then nothing changes. The alarm state and the samples counted stay."""
        commands = None if commands_timeout_s is None else _commands_watch(commands_timeout_s)
        if threshold is not None and not 0.0 < threshold < 1.0:
            raise ValueError(f'threshold must be in (0, 1), got {threshold}')
        if persistence is not None:
            persistence = check_persistence(persistence)
        if stale_after_s is not None:
            stale_after_s = check_stale_after(stale_after_s)
        if threshold is not None:
            self.threshold = float(threshold)
        if persistence is not None:
            self._alarm.persistence = persistence
        if stale_after_s is not None:
            self._watch.stale_after_s = stale_after_s
        if commands_timeout_s is not None:
            self._commands = commands

    def commands_heard(self, now_s: float) -> bool:
        """An actuator command was received at ``now_s`` (the node's clock); True when the
        level changed (commands that were lost are back)."""
        if self._commands is None:
            return False
        was_lost = self._commands.stale
        self._commands.received(now_s)
        self._commands.seen()
        return self._set_level() if was_lost else False

    def check_stale(self, now_s: float) -> bool:
        """The stale rule of the input, and of the commands once heard; True on a change."""
        changed = super().check_stale(now_s)
        if self._commands is not None and self._commands.check(now_s):
            self._alarm.reset(False)  # no verdict without the loop; counted anew after it
            changed |= self._set_level()
        return changed

    def update(self, t_s: float, x: np.ndarray) -> bool:
        """Classify one sample at sim time ``t_s``; True when the level changed.

        A NaN/Inf sample or a wrong shape is not classified: it is counted and makes the
        level WARN until the next good sample.
        """
        x = np.asarray(x, dtype=float)
        if x.shape != (6,) or not np.isfinite(x).all():
            return self.reject('NaN/Inf' if x.shape == (6,) else f'shape {x.shape}')
        return self.update_posterior(t_s, self._p_fault(x))

    def update_posterior(self, t_s: float, p_fault: float) -> bool:
        """:meth:`update` with the sample's posterior already computed (the offline replay
        evaluates a whole bag's posteriors at once); the decision is the same."""
        last = self._watch.last_t_s
        held = self._window_fill(t_s)
        if last is not None and t_s - last > self.gap_s:
            self.gaps += 1
            self._degraded = f'gap of {t_s - last:.3f} s in the input'
            self._alarm.restart()
        elif held is not None:
            self.thin += 1
            self._degraded = (
                f'the filtered mean holds {held} of its {self.window} samples (input lost '
                'or refused): no verdict'
            )
            self._alarm.restart()
        else:
            self._degraded = ''
        self._watch.seen(t_s)
        self.samples += 1
        self.p_fault = float(p_fault)
        lost = self._commands is not None and self._commands.stale
        deciding = not lost and held is None
        changed = deciding and self._alarm.update(self.p_fault > self.threshold, t_s)
        if changed and self._alarm.state:
            self.alarms += self._confirm(t_s)
            if self.fault_detected_at_s is None:
                self.fault_detected_at_s = t_s
        return self._set_level()

    def _window_fill(self, t_s: float) -> int | None:
        """Take the stamp ``t_s``; the samples in its window when that is a thin one (below
        ``min_window_fill``, once the stream has run for a window), else None."""
        recent = self._recent
        if recent and not 0.0 < t_s - recent[-1] <= self._window_s:
            recent.clear()  # time went back (a looped bag), or the filter restarted: warm-up
        if not recent:
            self._first_t_s = t_s
        recent.append(t_s)
        while t_s - recent[0] > self._window_s:
            recent.popleft()
        if t_s - self._first_t_s < self._window_s:
            return None  # the filter's warm-up, as the models were trained on
        return len(recent) if len(recent) < self.min_window_fill * self.window else None

    def reject(self, why: str) -> bool:
        """Count a sample that cannot be classified (NaN/Inf, a wrong shape or frame): WARN
        until the next good sample. True when the level changed."""
        self._watch.seen()
        self.rejected += 1
        self._degraded = f'input sample rejected ({why}), {self.rejected} so far'
        return self._set_level()

    def _set_level(self) -> bool:
        warn = ''
        if self._commands is not None and self._commands.stale:
            timeout = self._commands.stale_after_s
            warn = f'no actuator commands for more than {timeout:g} s: no verdict without the loop'
        elif self._degraded:
            warn = self._degraded
        error = f'fault detected (p_fault {self.p_fault:.3f}{self.latch_note()})'
        level, msg = self._ranked(error if self.alarm else None, warn) or (OK, 'nominal')
        return self._change_level(level, msg)

    def status(self) -> Status:
        """The current status with the values of docs/design.md "Diagnostics"."""
        p = self.p_fault
        return Status(
            self.level,
            self.message,
            {
                KEY_P_FAULT: fmt_number(p),
                KEY_P_NOMINAL: fmt_number(1.0 - p),
                KEY_FAULT_DETECTED_AT: fmt_number(self.fault_detected_at_s),
                KEY_LATCHED_SINCE: fmt_number(self.latched_since_s),
                KEY_MODEL: self.model_id,
                KEY_SAMPLES: str(self.samples),
                'threshold': fmt_number(self.threshold),
                'persistence': str(self.persistence),
                'alarms': str(self.alarms),
                'rejected_samples': str(self.rejected),
                'gaps': str(self.gaps),
                'thin_samples': str(self.thin),
            },
        )


class IsolatorMonitor:
    """Elevator vs aileron while a detector reports a fault.

    ``p_aileron`` maps one feature row to P(aileron). :meth:`set_detectors` tells it which
    detectors are in alarm; while any is, every sample is classified and the decision is the
    mean posterior since the episode began. With ``latch`` an isolated fault stays ERROR
    after every detector has cleared, and the episode goes on when one raises again (its
    mean keeps the earlier samples), until :meth:`reset_alarm`.
    """

    def __init__(
        self, p_aileron: Callable[[np.ndarray], float], model_id: str, latch: bool = LATCH
    ) -> None:
        self._p_aileron = p_aileron
        p_aileron(np.zeros(6))  # the same check at start-up, not at the first fault
        self.model_id = model_id
        self.active: tuple[str, ...] = ()
        self.samples = 0
        self.rejected = 0
        self._sum = 0.0
        self.p_aileron_now = math.nan
        self.level = OK
        self.message = 'no fault to isolate'
        self.surface = ''
        self.isolated_at_s: float | None = None
        #: the effectiveness estimator's finding while it is in ERROR: (surface, kind, LOE)
        self.estimate: tuple[str, str, float] | None = None
        #: reporters whose alarm lapsed because they stopped reporting (set_silent)
        self.silent: tuple[str, ...] = ()
        self.silent_after_s = 0.0
        self._latch = Latch(latch)

    @property
    def latched_since_s(self) -> float | None:
        """When the isolated fault the latch holds was first isolated (None: nothing held)."""
        return self._latch.since_s

    @property
    def p_aileron(self) -> float:
        """Mean P(aileron) over the current (or last) episode."""
        return self._sum / self.samples if self.samples else math.nan

    def set_detectors(self, in_alarm: tuple[str, ...]) -> bool:
        """The detectors (names) now in alarm; a new episode starts when the first raises.
        True when the level changed."""
        in_alarm = tuple(sorted(in_alarm))
        if in_alarm and not self.active and not self._latch.held:
            self.samples, self._sum = 0, 0.0
            if self.estimate is None:  # (the estimator's finding, when there is one, stands)
                self.surface, self.isolated_at_s = '', None
        self.active = in_alarm
        return self._set_level()

    def set_estimate(
        self, t_s: float, surface: str = '', kind: str = '', loe: float = math.nan
    ) -> bool:
        """The effectiveness estimator's finding while it reports a fault (``surface`` ''
        when it does not): its model-based isolation, kind and LOE outrank the SVM's
        posterior, which the status still gives. True when the level changed."""
        self.estimate = (surface, kind, float(loe)) if surface else None
        if surface and surface != self.surface:
            self.surface, self.isolated_at_s = surface, t_s
        return self._set_level()

    def update(self, t_s: float, x: np.ndarray) -> bool:
        """Classify one sample while a fault is reported; True when the level changed."""
        if not self.active:
            return False
        x = np.asarray(x, dtype=float)
        if x.shape != (6,) or not np.isfinite(x).all():
            self.rejected += 1
            return False
        return self.update_posterior(t_s, self._p_aileron(x))

    def update_posterior(self, t_s: float, p_aileron: float) -> bool:
        """:meth:`update` with the sample's P(aileron) already computed (offline replay)."""
        if not self.active:
            return False
        self.p_aileron_now = float(p_aileron)
        self._sum += self.p_aileron_now
        self.samples += 1
        surface = 'aileron' if self.p_aileron >= 0.5 else 'elevator'
        if self.estimate is not None:
            surface = self.estimate[0]
        if surface != self.surface:
            self.surface = surface
            self.isolated_at_s = t_s
        return self._set_level()

    def set_silent(self, silent: tuple[str, ...], after_s: float) -> bool:
        """The reporters that were in alarm and then stopped reporting for ``after_s``
        (dead nodes): their alarm no longer stands, and with no other reporter the isolator
        says STALE, not OK or ERROR. True when the level changed."""
        self.silent, self.silent_after_s = tuple(sorted(silent)), after_s
        return self._set_level()

    def reset_alarm(self) -> tuple[bool, str]:
        """Release the latched isolation: with no detector in alarm the isolator says OK,
        with one a new episode starts from the next sample. (whether the level changed, what
        was done)."""
        since = self._latch.reset()
        self.samples, self._sum = 0, 0.0
        if not self.active or self.estimate is None:  # (the estimator's finding stands)
            self.surface, self.isolated_at_s = '', None
        what = 'nothing was latched' if since is None else f'released the fault of {since:.2f} s'
        return self._set_level(), what

    def _set_level(self) -> bool:
        if self.silent and not self.active:
            level = STALE
            msg = (
                f'no status from {", ".join(self.silent)} for more than '
                f'{self.silent_after_s:g} s (it was reporting a fault)'
            )
        elif not self.active and self._latch.held:
            level = ERROR
            msg = (
                f'{self.surface} fault (latched since {self._latch.since_s:.2f} s; no '
                'detector reports it now)'
            )
        elif not self.active:
            level = OK
            msg = 'no fault to isolate' if not self.surface else f'last fault: {self.surface}'
        elif not self.surface:
            level, msg = WARN, f'fault reported by {", ".join(self.active)}: isolating'
        else:
            level = ERROR
            what = f'{self.estimate[1].replace("_", " ")} ' if self.estimate else ''
            msg = f'{self.surface} {what}fault (reported by {", ".join(self.active)})'
            self._latch.confirm(self.isolated_at_s if self.isolated_at_s is not None else 0.0)
        changed = level != self.level or msg != self.message
        self.level, self.message = level, msg
        return changed

    def status(self) -> Status:
        """The current status: ``p_elevator``, ``p_aileron``, the isolated surface."""
        p = self.p_aileron
        return Status(
            self.level,
            self.message,
            {
                KEY_P_ELEVATOR: fmt_number(1.0 - p),
                KEY_P_AILERON: fmt_number(p),
                KEY_ISOLATED_SURFACE: self.surface,
                'isolated_by': ('estimator' if self.estimate else 'svm') if self.surface else '',
                'fault_kind': self.estimate[1] if self.estimate else '',
                'loe_estimate': fmt_number(self.estimate[2]) if self.estimate else '',
                'isolated_at': fmt_number(self.isolated_at_s),
                KEY_LATCHED_SINCE: fmt_number(self.latched_since_s),
                'reported_by': ','.join(self.active),
                KEY_MODEL: self.model_id,
                KEY_SAMPLES: str(self.samples),
            },
        )
