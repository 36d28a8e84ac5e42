"""One hysteresis primitive for every alarm: a state that follows its condition only after
the condition has held for ``persistence`` consecutive samples, set and clear alike.

PX4's failure detector keeps one ``systemlib::Hysteresis`` per check. Here the persistence
is a count of samples and, given the stream's nominal ``period_s``, is held in the samples'
own stamps (never the wall clock, so a bag replays at any speed): the condition must hold
over ``persistence`` sample periods of flight, however many of its samples were lost on the
way. At the nominal rate the two rules change state at the same sample; on a stream that
loses samples a count would need more flight than it was tuned for, and miss faults that
show for a limited time (``studies/sample_loss.py``). :func:`first_set` and
:func:`held_peak` are the rule over a whole record at the nominal rate, for the evaluations
and the calibrations.

A :class:`Latch` holds what the hysteresis confirmed: an actuator fault, once confirmed, stays
reported until someone resets it (the nodes' ``~/reset`` service), not until the evidence
fades (a fault the controller compensates keeps fading in and out of the samples).
"""

from __future__ import annotations

import numpy as np


def check_persistence(persistence: int) -> int:
    """``persistence`` as an int, or a ValueError naming it."""
    if isinstance(persistence, bool) or int(persistence) != persistence or persistence < 1:
        raise ValueError(f'persistence must be a whole number >= 1, got {persistence}')
    return int(persistence)


class Hysteresis:
    """``state`` becomes the condition once it has differed from ``state`` for
    ``persistence`` consecutive samples; with ``period_s``, for ``persistence`` periods of
    the samples' stamps (the samples that came all differing, none lost for longer than the
    caller's gap rule allows: :meth:`restart` on a gap)."""

    def __init__(self, persistence: int, period_s: float | None = None) -> None:
        self.persistence = check_persistence(persistence)
        if period_s is not None and not (np.isfinite(period_s) and period_s > 0.0):
            raise ValueError(f'sample period must be > 0 s, got {period_s}')
        self.period_s = period_s
        self.state = False
        self._run = 0
        self._since_s: float | None = None  # stamp of the first differing sample

    def update(self, condition: bool, t_s: float | None = None) -> bool:
        """One sample's condition (stamped ``t_s``, needed with ``period_s``); True when
        ``state`` changed."""
        if bool(condition) == self.state:
            self._run, self._since_s = 0, None
            return False
        self._run += 1
        if self.period_s is None:
            held = self._run >= self.persistence
        else:
            if t_s is None:
                raise ValueError("a hysteresis held in time needs each sample's stamp")
            if self._since_s is None:
                self._since_s = float(t_s)
            # the persistence-th sample at the nominal rate is persistence - 1 periods after
            # the first; half a period of slack for jittered stamps
            held = t_s - self._since_s >= (self.persistence - 1.5) * self.period_s
        if not held:
            return False
        self.state, self._run, self._since_s = bool(condition), 0, None
        return True

    def restart(self) -> None:
        """Forget the samples counted towards a change (a gap in the stream)."""
        self._run, self._since_s = 0, None

    def reset(self, state: bool = False) -> None:
        """Set ``state`` at once and forget the count (no input: no claim either way)."""
        self.state, self._run, self._since_s = bool(state), 0, None


#: Whether the monitors latch a confirmed alarm by default (the nodes' ``latch`` parameter;
#: the evaluations turn it off to count every confirmation, as an operator resetting after
#: each alarm would see them).
LATCH = True


class Latch:
    """A confirmed alarm held until :meth:`reset`: ``since_s`` is when it was first confirmed
    (None: nothing held). Disabled, it holds nothing and the alarm follows the hysteresis."""

    def __init__(self, enabled: bool = LATCH) -> None:
        self.enabled = bool(enabled)
        self.since_s: float | None = None

    @property
    def held(self) -> bool:
        return self.since_s is not None

    def confirm(self, t_s: float) -> None:
        """The hysteresis confirmed an alarm at ``t_s``: hold it (the first time counts)."""
        if self.enabled and self.since_s is None:
            self.since_s = float(t_s)

    def reset(self) -> float | None:
        """Release it; returns when it had been confirmed (None: nothing was held)."""
        since, self.since_s = self.since_s, None
        return since


def first_set(condition: np.ndarray, persistence: int) -> int | None:
    """Index of the sample at which a :class:`Hysteresis` starting clear would first set
    over the record ``condition``, or None."""
    persistence = check_persistence(persistence)
    hits = np.flatnonzero(np.asarray(condition, dtype=bool))
    if len(hits) < persistence:
        return None
    # ``persistence`` true samples in a row end at hits[i + persistence - 1] exactly when
    # they span persistence - 1 steps (the indices increase strictly)
    run = hits[persistence - 1 :] - hits[: len(hits) - persistence + 1] == persistence - 1
    i = int(np.argmax(run))
    return int(hits[i + persistence - 1]) if run[i] else None


def held_peak(score: np.ndarray, persistence: int) -> float:
    """The largest value ``score`` holds for ``persistence`` consecutive samples: what a
    threshold must exceed for the rule not to set on it; 0 for a shorter record."""
    persistence = check_persistence(persistence)
    score = np.asarray(score, dtype=float)
    if len(score) < persistence:
        return 0.0
    held = score[persistence - 1 :].copy()  # the least of each window, ending at each sample
    for lag in range(1, persistence):
        np.minimum(held, score[persistence - 1 - lag : len(score) - lag], out=held)
    return float(held.max())


def set_indices(condition: np.ndarray, persistence: int) -> np.ndarray:
    """Indices of every sample at which a :class:`Hysteresis` starting clear sets over the
    record ``condition`` (its alarm onsets), walking the record's runs rather than its
    samples; tested equal to the sample-by-sample rule."""
    persistence = check_persistence(persistence)
    c = np.asarray(condition, dtype=bool)
    if not len(c):
        return np.zeros(0, dtype=int)
    starts = np.flatnonzero(np.r_[True, c[1:] != c[:-1]])
    lengths = np.diff(np.r_[starts, len(c)])
    state, out = False, []
    runs = zip(starts.tolist(), lengths.tolist(), c[starts].tolist(), strict=True)
    for start, length, value in runs:
        if value != state and length >= persistence:
            state = value
            if state:
                out.append(start + persistence - 1)
    return np.asarray(out, dtype=int)
