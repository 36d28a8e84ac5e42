"""Servo-output monitor: a surface output that stops moving while the loop is flying.

A working autopilot moves every surface output a little almost every cycle (PWM steps of
1 us); a surface held in place does not move at all. For each output channel, each
sample at which the value is exactly unchanged is evidence ``-log p`` that it is held,
where ``p`` is how often this channel stayed unchanged earlier in the same flight (with
a Beta(1, 1) prior), so a busy aileron builds evidence fast and a quiet rudder slowly.
Channels driven as a pair (the two ailerons on one function) are compared: a sample at
which a channel stayed unchanged while its partner moved is counted against how often
that happened before, which in healthy flight is almost never. The score is the evidence
summed over the current run of unchanged samples; any change resets it. The monitor
raises a fault when a channel's score passes its threshold and clears it when that channel
moves again.

What it can and cannot see: it reads the outputs the flight computer sends to the servos,
so it finds a surface held by the flight computer or a servo driver (and ALFA's emulated
failures, which override the outputs there), not a surface jammed mechanically downstream
of a servo that is still commanded (that needs the control-response monitor,
:mod:`swift_fdi.residual`, or servo position feedback).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
import math

import numpy as np


@dataclass(frozen=True)
class ServoChannel:
    """One surface output: its name, its index in the output message and, when it is
    driven as a pair with another channel, that channel's name."""

    name: str
    index: int
    partner: str | None = None


class _History:
    """How often a channel stayed unchanged: over all samples, and over the samples at
    which its partner moved."""

    def __init__(self) -> None:
        self.same = [0, 0]  # [all samples, partner moved]
        self.total = [0, 0]

    def p_same(self, partner_moved: bool) -> float:
        """With the partner still too, its stillness says nothing about this channel
        alone, so the evidence is this channel's own rate of staying unchanged."""
        i = int(partner_moved)
        return (self.same[i] + 1.0) / (self.total[i] + 2.0)

    def add(self, partner_moved: bool, same: bool) -> None:
        for i in (0, 1) if partner_moved else (0,):
            self.total[i] += 1
            self.same[i] += int(same)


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
        unknown = [c.partner for c in channels if c.partner and c.partner not in names]
        if unknown:
            raise ValueError(f'partner channels {unknown} are not monitored')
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
        self._history = {n: _History() for n in names}
        self._run: dict[str, list[bool]] = {n: [] for n in names}  # contexts of the run

    def update(self, t_s: float, values: Mapping[str, float]) -> bool:
        """One output message (value per channel); True when the alarm changed. A message
        with a channel missing or not finite is refused (ValueError naming it) and changes
        nothing."""
        bad = [
            c.name
            for c in self.channels
            if c.name not in values or not math.isfinite(float(values[c.name]))
        ]
        if bad:
            raise ValueError(f'servo output sample at t={t_s:.3f} s: no finite value for {bad}')
        now = {c.name: float(values[c.name]) for c in self.channels}
        self.samples += 1
        if self._t0_s is None:
            self._t0_s = t_s
        was = self.alarm
        if self._last is not None:
            moved = {n: now[n] != self._last[n] for n in now}
            for c in self.channels:
                context = c.partner is not None and moved[c.partner]
                hist, run = self._history[c.name], self._run[c.name]
                if moved[c.name]:
                    for ctx in run:  # a run that ended was healthy behaviour: learn it
                        hist.add(ctx, True)
                    hist.add(context, False)
                    run.clear()
                    self.score[c.name] = 0.0
                    continue
                run.append(context)
                self.score[c.name] += -math.log(hist.p_same(context))
        self._last = now
        if t_s - self._t0_s >= self.warmup_s:
            self.alarm_channels = [n for n, s in self.score.items() if s > self.threshold[n]]
        self.alarm = bool(self.alarm_channels)
        if self.alarm and self.fault_detected_at_s is None:
            self.fault_detected_at_s = t_s
        return self.alarm != was


def servo_scores(
    channels: list[ServoChannel], values: Mapping[str, np.ndarray]
) -> dict[str, np.ndarray]:
    """Each channel's score at every sample of a whole record (the monitor itself, run with
    thresholds it never reaches), for choosing thresholds on training flights."""
    mon = ServoOutputMonitor(channels, dict.fromkeys([c.name for c in channels], math.inf))
    n = len(next(iter(values.values())))
    out = {c.name: np.zeros(n) for c in channels}
    for k in range(n):
        mon.update(0.0, {c.name: values[c.name][k] for c in channels})
        for c in channels:
            out[c.name][k] = mon.score[c.name]
    return out
