"""Servo-output monitor: a surface output that stops moving while the loop is flying.

A working autopilot moves every surface output a little almost every cycle (PWM steps of
1 us); a surface held in place does not move at all. For each output channel, each
sample at which the value is exactly unchanged is evidence ``-log p`` that it is held,
where ``p`` is how often this channel stayed unchanged earlier in the same flight when
driven as hard as it is now. How hard it is driven since the previous sample is measured
two ways:

* the largest move of the channels it moves with (the other aileron, driven by the same
  demand; the ailerons, for a rudder mixed from them): a healthy rudder whose ailerons
  moved by 4 us or more almost never stays still;
* the change of the loop's demand when one is given (the pitch error for the elevator):
  the harder the loop pushes, the rarer a healthy output that does not follow.

``p`` is read off the drive's level (log2 steps, so no bin edge is tuned): assuming a
harder drive makes a healthy output staying still rarer, the rate among earlier samples
driven anywhere between some lower level and this one is at least the rate at this level,
so ``p`` is the smallest such rate (each with a Beta(1, 1) prior): a narrow window where
this level has been seen often, a wider one where it is rare. Of the two drives the
smaller ``p`` counts; with no drive it is the channel's own rate, so a busy aileron builds
evidence fast and a quiet rudder slowly. The score is the evidence summed over the current
run of unchanged samples (a run is learned from only once it ends, so a held output does
not teach the monitor that holding is normal); any change resets it. The monitor raises a
fault when a channel's score passes its threshold and clears it when that channel moves.

What it can and cannot see: it reads the outputs the flight computer sends to the servos,
so it finds a surface held by the flight computer or a servo driver (and ALFA's emulated
failures, which override the outputs there), not a surface jammed mechanically downstream
of a servo that is still commanded (that needs the control-response monitor,
:mod:`swift_fdi.core.residual`, or servo position feedback).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
import math

import numpy as np

#: Drive levels kept per channel: level 0 is no drive (below one step), level k >= 1 a
#: drive of 2**(k-1) to 2**k steps; the last level holds everything above.
LEVELS = 24


@dataclass(frozen=True)
class ServoChannel:
    """One surface output: its name, its index in the output message, the channels it
    moves with (driven from the same demand, or mixed from theirs), its output step (the
    resolution of a move, 1 us for PWM), and optionally the name of the loop demand that
    drives it with that demand's resolution (its units, e.g. rad)."""

    name: str
    index: int
    moves_with: tuple[str, ...] = ()
    output_step: float = 1.0
    demand: str | None = None
    demand_step: float = 1.0e-3


def drive_level(drive: float, step: float) -> int:
    """The log2 level of a drive (0 when below one ``step`` or unknown)."""
    if not drive >= step:  # also NaN
        return 0
    return min(LEVELS - 1, 1 + int(math.floor(math.log2(drive / step))))


class _History:
    """How often a channel stayed unchanged, counted by drive level for each kind of
    drive (0: the channels it moves with, 1: its demand)."""

    def __init__(self) -> None:
        self.same = np.zeros((2, LEVELS))
        self.total = np.zeros((2, LEVELS))

    def p_same(self, levels: tuple[int, int]) -> float:
        """The rate of staying unchanged at these drive levels (see the module docstring):
        per drive, the smallest rate over the level windows ``[j, level]``, j >= 1; the
        smaller over the two drives; the channel's own rate at level 0."""
        p = (self.same[0].sum() + 1.0) / (self.total[0].sum() + 2.0)
        for kind, level in enumerate(levels):
            if level == 0:
                continue
            same = self.same[kind, level:0:-1].cumsum()
            total = self.total[kind, level:0:-1].cumsum()
            p = min(p, float(((same + 1.0) / (total + 2.0)).min()))
        return p

    def add(self, levels: tuple[int, int], same: bool) -> None:
        for kind, level in enumerate(levels):
            self.total[kind, level] += 1
            self.same[kind, level] += int(same)


class ServoOutputMonitor:
    """The held-output test over the channels of one output message; see the module
    docstring. ``threshold`` per channel (evidence, nats); for the first ``warmup_s`` of
    the record the monitor only learns how often each channel stays unchanged."""

    def __init__(
        self, channels: list[ServoChannel], threshold: Mapping[str, float], warmup_s: float = 0.0
    ) -> None:
        names = [c.name for c in channels]
        missing = [n for n in names if n not in threshold]
        if missing:
            raise ValueError(f'no threshold for channels {missing}')
        bad = [n for n in names if not threshold[n] > 0]
        if bad:
            raise ValueError(f'thresholds must be > 0 (channels {bad})')
        unknown = sorted({m for c in channels for m in c.moves_with if m not in names})
        if unknown:
            raise ValueError(f'moves_with channels {unknown} are not monitored')
        steps = [c.name for c in channels if not (c.output_step > 0 and c.demand_step > 0)]
        if steps:
            raise ValueError(f'output_step and demand_step must be > 0 (channels {steps})')
        self.channels = channels
        self.threshold = dict(threshold)
        self.warmup_s = warmup_s
        self.samples = 0
        self._t0_s: float | None = None
        self.score = dict.fromkeys(names, 0.0)
        self.alarm = False
        self.alarm_channels: list[str] = []
        self.fault_detected_at_s: float | None = None
        self._last: dict[str, float] | None = None
        self._last_demand: dict[str, float] = {}
        self._history = {n: _History() for n in names}
        self._run: dict[str, list[tuple[int, int]]] = {n: [] for n in names}  # drive levels

    def update(
        self, t_s: float, values: Mapping[str, float], demand: Mapping[str, float] | None = None
    ) -> bool:
        """One output message (value per channel) and, for channels driven by a loop
        demand, that demand's latest value (by demand name); True when the alarm changed.
        A message with a channel missing or not finite is refused (ValueError naming it)
        and changes nothing. A demand missing or not finite is unknown: that sample is
        judged without it."""
        bad = [
            c.name
            for c in self.channels
            if c.name not in values or not math.isfinite(float(values[c.name]))
        ]
        if bad:
            raise ValueError(f'servo output sample at t={t_s:.3f} s: no finite value for {bad}')
        now = {c.name: float(values[c.name]) for c in self.channels}
        dem_now = {k: float(v) for k, v in (demand or {}).items() if math.isfinite(float(v))}
        self.samples += 1
        if self._t0_s is None:
            self._t0_s = t_s
        was = self.alarm
        if self._last is not None:
            delta = {n: abs(now[n] - self._last[n]) for n in now}
            for c in self.channels:
                levels = (
                    drive_level(max((delta[m] for m in c.moves_with), default=0.0), c.output_step),
                    drive_level(self._demand_change(c.demand, dem_now), c.demand_step),
                )
                hist, run = self._history[c.name], self._run[c.name]
                if delta[c.name] > 0:
                    for lv in run:  # a run that ended was healthy behaviour: learn it
                        hist.add(lv, True)
                    hist.add(levels, False)
                    run.clear()
                    self.score[c.name] = 0.0
                    continue
                run.append(levels)
                self.score[c.name] += -math.log(hist.p_same(levels))
        self._last = now
        self._last_demand = dem_now
        if t_s - self._t0_s >= self.warmup_s:
            self.alarm_channels = [n for n, s in self.score.items() if s > self.threshold[n]]
        self.alarm = bool(self.alarm_channels)
        if self.alarm and self.fault_detected_at_s is None:
            self.fault_detected_at_s = t_s
        return self.alarm != was

    def _demand_change(self, name: str | None, now: Mapping[str, float]) -> float:
        """How much demand ``name`` changed since the previous message (NaN if unknown)."""
        if name is None or name not in now or name not in self._last_demand:
            return math.nan
        return abs(now[name] - self._last_demand[name])


def servo_scores(
    channels: list[ServoChannel],
    values: Mapping[str, np.ndarray],
    demand: Mapping[str, np.ndarray] | None = None,
) -> dict[str, np.ndarray]:
    """Each channel's score at every sample of a whole record (the monitor itself, run with
    thresholds it never reaches), for choosing thresholds on training flights."""
    mon = ServoOutputMonitor(channels, dict.fromkeys([c.name for c in channels], math.inf))
    n = len(next(iter(values.values())))
    out = {c.name: np.zeros(n) for c in channels}
    demand = demand or {}
    for k in range(n):
        mon.update(
            0.0,
            {c.name: values[c.name][k] for c in channels},
            {d: v[k] for d, v in demand.items()},
        )
        for c in channels:
            out[c.name][k] = mon.score[c.name]
    return out
