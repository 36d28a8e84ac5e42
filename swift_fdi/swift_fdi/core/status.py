"""What a monitor reports, and the rules every monitor shares about reporting it: the
:class:`Status` itself, when a periodic one is due, when an input went stale, and how a
figure is written into a status value."""

from __future__ import annotations

from dataclasses import dataclass, field
import math

from swift_msgs_py.levels import ERROR, STALE, WARN

from swift_fdi.core.hysteresis import Hysteresis, Latch


@dataclass
class Status:
    """What a monitor reports: level (swift_msgs_py.levels), message and the key-value pairs
    of docs/design.md "Diagnostics"."""

    level: int
    message: str
    values: dict[str, str] = field(default_factory=dict)


def status_due(now_s: float, last_s: float, period_s: float) -> bool:
    """A monitor's periodic status is due: ``period_s`` since the last, or at once when time
    went back (a new flight, a looped bag). The nodes' rule, and the offline replay's."""
    return not 0.0 <= now_s - last_s < period_s


def fmt_number(x: float | int | None, spec: str = '.6g', missing: str = '') -> str:
    """``x`` formatted with ``spec``; ``missing`` for None, NaN or Inf (a figure not known
    yet). Status values and the reports' tables all write numbers this way."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return missing
    return f'{x:{spec}}'


def check_stale_after(stale_after_s: float) -> float:
    """A stale timeout as a float; ValueError naming it unless it is > 0 s."""
    if not stale_after_s > 0.0:
        raise ValueError(f'stale_after must be > 0 s, got {stale_after_s}')
    return float(stale_after_s)


class StaleWatch:
    """The stale rule of a monitor's input: STALE when no sample came for ``stale_after_s``.
    The monitor tells it of every sample (:meth:`seen`) and asks it on a timer
    (:meth:`check`). Online, the node also tells it when a sample was received
    (:meth:`received`): the rule then runs on receipt times, so samples stamped in the past
    (a lagging clock) do not flip it to STALE and back, and one stamped far in the future does
    not switch it off."""

    def __init__(self, stale_after_s: float) -> None:
        self.stale_after_s = check_stale_after(stale_after_s)
        self.last_t_s: float | None = None
        self.received_s: float | None = None
        self.stale = False

    def received(self, now_s: float) -> None:
        """A sample was received at ``now_s`` on the receiver's clock."""
        self.received_s = float(now_s)

    def seen(self, t_s: float | None = None) -> None:
        """Input came (stamped ``t_s``; None: input that carries no usable time)."""
        self.stale = False
        if t_s is not None:
            self.last_t_s = t_s

    def check(self, now_s: float) -> bool:
        """True when the input has just gone stale at ``now_s``."""
        last = self.last_t_s if self.received_s is None else self.received_s
        if last is not None and now_s - last > self.stale_after_s and not self.stale:
            self.stale = True
            return True
        return False

    def message(self) -> str:
        """What a STALE status says."""
        return f'no input for more than {self.stale_after_s:g} s'


class StreamMonitor:
    """What the monitors of a sample stream share: an alarm kept by one
    :class:`~swift_fdi.core.hysteresis.Hysteresis`, held by a
    :class:`~swift_fdi.core.hysteresis.Latch` once confirmed, and a :class:`StaleWatch` on
    the input. Subclasses create ``_alarm``, ``_latch`` and ``_watch``, call :meth:`_confirm`
    when the hysteresis sets, and implement ``_set_level``."""

    _alarm: Hysteresis
    _latch: Latch
    _watch: StaleWatch
    level: int
    message: str

    @property
    def alarm(self) -> bool:
        """The alarm: as the hysteresis confirmed it, or held by the latch since."""
        return self._alarm.state or self._latch.held

    @property
    def latched_since_s(self) -> float | None:
        """When the alarm the latch holds was confirmed (None: nothing held)."""
        return self._latch.since_s

    def latch_note(self) -> str:
        """What an ERROR message adds while only the latch holds the alarm ('' otherwise)."""
        if self._alarm.state or not self._latch.held:
            return ''
        return f'; latched since {self._latch.since_s:.2f} s, the evidence has cleared'

    def _ranked(self, error: str | None, warn: str) -> tuple[int, str] | None:
        """The rank every monitor's level follows, STALE over ERROR over WARN: no input is
        STALE; a confirmed fault (``error``, its message; None without one) outranks degraded
        input (``warn``, '' without), which its message then names. None when neither holds
        (the monitor's own OK and WARN rules follow)."""
        if self._watch.stale:
            return STALE, self._watch.message()
        if error is not None:
            return ERROR, f'{error}; {warn}' if warn else error
        return (WARN, warn) if warn else None

    def _confirm(self, t_s: float) -> bool:
        """The hysteresis set at ``t_s``: latch it; True when it is a new alarm (not one the
        latch already held, whose evidence came back)."""
        new = not self._latch.held
        self._latch.confirm(t_s)
        return new

    def reset_alarm(self) -> tuple[bool, str]:
        """Release the latched alarm and the hysteresis (a fault that is still there is
        confirmed again from new samples): (whether the level changed, what was done)."""
        since = self._latch.reset()
        self._alarm.reset(False)
        what = 'nothing was latched' if since is None else f'released the alarm of {since:.2f} s'
        return self._set_level(), what

    @property
    def persistence(self) -> int:
        return self._alarm.persistence

    @property
    def stale_after_s(self) -> float:
        return self._watch.stale_after_s

    def configure(self, stale_after_s: float | None = None) -> None:
        """Change the stale rule in flight; ValueError (and no change) for a bad value."""
        if stale_after_s is not None:
            self._watch.stale_after_s = check_stale_after(stale_after_s)

    def received(self, now_s: float) -> None:
        """The node received the last sample at ``now_s`` (its clock): see :class:`StaleWatch`."""
        self._watch.received(now_s)

    def check_stale(self, now_s: float) -> bool:
        """Mark the monitor STALE when no sample came for ``stale_after_s``; True on a
        change. No input: no new claim either way, so the hysteresis clears (an alarm
        already latched stays held)."""
        if not self._watch.check(now_s):
            return False
        self._alarm.reset(False)
        return self._set_level()

    def _set_level(self) -> bool:
        raise NotImplementedError

    def _change_level(self, level: int, message: str) -> bool:
        """Take ``level`` and ``message``; True when the level changed (what is published
        at once)."""
        changed = level != self.level
        self.level, self.message = level, message
        return changed
