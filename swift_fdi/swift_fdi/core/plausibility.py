"""Is an IMU sample something a working IMU could have produced? Checked before any monitor
sees it, so that a sensor or timing fault is reported as such and never becomes an actuator
alarm (the monitors downstream see no sample, and say STALE, not "fault").

One rule per check, as PX4's sensor checks keep one: a value beyond the sensor's full scale
(no real sensor reads beyond its range); all six channels exactly zero (a dead sensor or
driver: a real IMU in flight always reads noise and gravity); a sample bit-identical to the
previous one for :data:`FROZEN_SAMPLES` in a row (a frozen driver); a stamp that does not move
forward (duplicate, or out of order by less than a restart); and, when the receiver knows its
own clock, a stamp far in the future (a bad clock). Time going
back by more than :data:`RESTART_BACK_S` and staying there is a new stream (a new flight, a
looped bag), which the filter restarts on, as before.
"""

from __future__ import annotations

import math

import numpy as np

#: Full scale of a small UAV's MEMS IMU: 16 g and 2000 deg/s (m/s^2, rad/s).
ACCEL_LIMIT_MPS2 = 16 * 9.80665
GYRO_LIMIT_RADPS = math.radians(2000.0)
#: Bit-identical samples in a row that make a frozen sensor (0.5 s at 50 Hz).
FROZEN_SAMPLES = 25
#: A stamp further back than this (s) is a new stream, not an out-of-order sample.
RESTART_BACK_S = 2.0
#: With a receiver clock: stamps more than this ahead of it are refused (s). Generous: in the
#: SIL at 10x real time a /clock message may trail the sample it stamps by some samples.
FUTURE_TOLERANCE_S = 2.0


class ImuPlausibility:
    """The checks above over a stream, one sample at a time. :meth:`check` gives '' for a
    sample to use, else why it is refused (and then changes nothing but its counts)."""

    def __init__(
        self,
        accel_limit_mps2: float = ACCEL_LIMIT_MPS2,
        gyro_limit_radps: float = GYRO_LIMIT_RADPS,
        frozen_samples: int = FROZEN_SAMPLES,
    ) -> None:
        self.limits = np.array([accel_limit_mps2] * 3 + [gyro_limit_radps] * 3)
        self.frozen_samples = int(frozen_samples)
        self.last_t_s: float | None = None
        self._last_x: np.ndarray | None = None
        self._repeats = 0
        self.refused: dict[str, int] = {}

    def check(self, t_s: float, x: np.ndarray, now_s: float | None = None) -> str:
        """'' if sample ``x`` (6, FRD, SI) stamped ``t_s`` is plausible, else the reason;
        ``now_s``: the receiver's clock, for the future and age checks."""
        why = self._why(float(t_s), np.asarray(x, dtype=float), now_s)
        if why:
            kind = why.split(':')[0]
            self.refused[kind] = self.refused.get(kind, 0) + 1
        return why

    def _why(self, t: float, x: np.ndarray, now_s: float | None) -> str:
        if x.shape != (6,):
            return f'shape: sample has shape {x.shape}, not (6,)'
        if not np.isfinite(x).all():
            return 'NaN/Inf: sample contains NaN/Inf'
        if not math.isfinite(t):
            return f'bad stamp: {t}'
        over = np.flatnonzero(np.abs(x) > self.limits)
        if len(over):
            i = int(over[0])
            unit = 'm/s^2' if i < 3 else 'rad/s'
            return (
                f'out of range: channel {i} reads {x[i]:.4g} {unit}, beyond the sensor '
                f'full scale {self.limits[i]:.4g}'
            )
        if not x.any():
            return 'dead sensor: all six channels read exactly 0'
        if now_s is not None and t > now_s + FUTURE_TOLERANCE_S:
            return f'future stamp: {t - now_s:.3g} s ahead of the clock'
        last = self.last_t_s
        if last is not None and t <= last and last - t <= RESTART_BACK_S:
            return 'duplicate stamp' if t == last else f'out of order: {last - t:.3g} s back'
        if self._last_x is not None and np.array_equal(x, self._last_x):
            if self._repeats + 1 >= self.frozen_samples:
                return f'frozen: {self._repeats + 1} bit-identical samples in a row'
            self._repeats += 1
        else:
            self._repeats = 0
        self.last_t_s, self._last_x = t, x
        return ''

    @property
    def total_refused(self) -> int:
        return sum(self.refused.values())


def plausible_mask(t_s: np.ndarray, imu: np.ndarray) -> tuple[np.ndarray, dict[str, int]]:
    """The samples of a record that :class:`ImuPlausibility` lets through (bool (n,)), and
    the refusals by kind: what the imu_filter node would have passed (no receiver clock)."""
    check = ImuPlausibility()
    keep = np.array([not check.check(t, x) for t, x in zip(t_s.tolist(), imu, strict=True)])
    return keep.astype(bool).reshape(len(t_s)), check.refused
