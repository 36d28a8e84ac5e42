"""The imu_filter stage: the causal moving mean of the IMU stream, one sample at a time.

What the ``imu_filter`` node computes onboard and the monitors' models are trained on: the
mean of the current and ``window - 1`` previous samples (never a future one), restarted after
a gap or when time goes back. The offline replay uses the same rule on whole records
(:func:`swift_fdi.offline.batch.stream_filter_batch`, equal to it to rounding).

Onboard the window is the samples of the last ``window`` sample periods at the models' rate
(:class:`TimeWindowMean`), not the last ``window`` samples that arrived: at the nominal rate
the two are the same samples, but on a stream that loses samples a count window stretches
over more of the flight than the models were trained on, and the aileron SVM took nominal
doublets for faults (``studies/sample_loss.py``; docs/ros2.md "A stream that loses samples").
"""

from __future__ import annotations

from collections import deque

import numpy as np
from swift_msgs_py.names import IMU_CHANNELS

from swift_fdi.core.plausibility import ImuPlausibility

#: The monitors' causal moving-mean window, samples (0.5 s at 50 Hz): the filter node's
#: default and what the models are trained on.
MONITOR_WINDOW = 25
#: The IMU rate the models are trained for (Hz): the window's samples are its periods.
MONITOR_RATE_HZ = 50.0


class CausalMovingMean:
    """Online causal moving mean, one sample at a time, equal to
    ``moving_mean(X, window, 'causal')`` row by row. Holds the last ``window`` samples and a
    running sum recomputed from them every ``window`` updates, so rounding does not drift."""

    def __init__(self, window: int, n_channels: int = len(IMU_CHANNELS)) -> None:
        if int(window) != window or window < 1:
            raise ValueError(f'moving-mean window must be a whole number >= 1, got {window}')
        self.window = int(window)
        self.n_channels = n_channels
        self.reset()

    def reset(self) -> None:
        """Forget every sample (after a gap in the stream)."""
        self._buffer: deque[np.ndarray] = deque(maxlen=self.window)
        self._sum = np.zeros(self.n_channels)
        self._since_resum = 0

    def __len__(self) -> int:
        return len(self._buffer)

    @property
    def value(self) -> np.ndarray:
        """The current mean (NaN before the first sample)."""
        return self._sum / len(self._buffer) if self._buffer else np.full(self.n_channels, np.nan)

    def update(self, sample: np.ndarray) -> np.ndarray:
        """Add one finite sample (n_channels,) and return the current mean.
        Raises ValueError for a wrong shape or a NaN/Inf value and keeps its state."""
        x = np.asarray(sample, dtype=float)
        if x.shape != (self.n_channels,):
            raise ValueError(f'sample must have shape ({self.n_channels},), got {x.shape}')
        if not np.isfinite(x).all():
            raise ValueError('sample contains NaN/Inf')
        if len(self._buffer) == self.window:
            self._sum -= self._buffer[0]
        self._buffer.append(x)
        self._sum += x
        self._since_resum += 1
        if self._since_resum >= self.window:
            self._sum = np.sum(self._buffer, axis=0)
            self._since_resum = 0
        return self._sum / len(self._buffer)


class TimeWindowMean:
    """Online causal mean of the samples stamped within the last ``window`` periods of
    ``sample_rate_hz``: a sample stays while it is less than ``window - 0.5`` periods older
    than the newest, so at the nominal rate (stamps a period apart to within half a period)
    it is :class:`CausalMovingMean` of ``window``, and when samples are lost it is the mean
    of those that came, over the same span of flight. Stamps must increase (the caller restarts
    it when they do not). A running sum, recomputed from the samples every ``window``
    updates, so rounding does not drift."""

    def __init__(
        self, window: int, sample_rate_hz: float, n_channels: int = len(IMU_CHANNELS)
    ) -> None:
        if int(window) != window or window < 1:
            raise ValueError(f'moving-mean window must be a whole number >= 1, got {window}')
        if not (np.isfinite(sample_rate_hz) and sample_rate_hz > 0.0):
            raise ValueError(f'sample rate must be > 0 Hz, got {sample_rate_hz}')
        self.window = int(window)
        self.n_channels = n_channels
        #: how much older than the newest sample one may be and still count (s)
        self.horizon_s = (self.window - 0.5) / float(sample_rate_hz)
        self.reset()

    def reset(self) -> None:
        """Forget every sample (after a gap in the stream)."""
        self._t: deque[float] = deque()
        self._x: deque[np.ndarray] = deque()
        self._sum = np.zeros(self.n_channels)
        self._since_resum = 0

    def __len__(self) -> int:
        return len(self._x)

    def update(self, t_s: float, sample: np.ndarray) -> np.ndarray:
        """Add one sample (n_channels,) stamped ``t_s`` and return the current mean."""
        x = np.asarray(sample, dtype=float)
        self._t.append(float(t_s))
        self._x.append(x)
        self._sum += x
        while t_s - self._t[0] >= self.horizon_s:
            self._t.popleft()
            self._sum -= self._x.popleft()
        self._since_resum += 1
        if self._since_resum >= self.window:
            self._sum = np.sum(self._x, axis=0)
            self._since_resum = 0
        return self._sum / len(self._x)


#: A step between IMU samples longer than this (s), or time going back, restarts the filter.
RESET_AFTER_S = 0.5


class _RestartingMean:
    """The causal mean over the last ``window`` periods of ``sample_rate_hz``, restarted after
    a step longer than ``reset_after_s`` or when time goes back: the one restart rule of
    :class:`StreamFilter` and :class:`InnovationFilter`."""

    def __init__(self, window: int, reset_after_s: float, sample_rate_hz: float) -> None:
        if not reset_after_s > 0.0:
            raise ValueError(f'reset_after must be > 0 s, got {reset_after_s}')
        self.mean = TimeWindowMean(window, sample_rate_hz)
        self.reset_after_s = float(reset_after_s)
        self.sample_rate_hz = float(sample_rate_hz)
        self.last_t_s: float | None = None
        self.samples = 0
        self.resets = 0

    def _advance(self, t_s: float, x: np.ndarray) -> np.ndarray:
        """Take the checked sample ``x`` stamped ``t_s``: restart after a gap, then the mean."""
        last = self.last_t_s
        if last is not None and not 0.0 < t_s - last <= self.reset_after_s:
            self.resets += 1
            self.mean.reset()
        mean = self.mean.update(t_s, x)
        self.last_t_s = t_s
        self.samples += 1
        return mean


class StreamFilter(_RestartingMean):
    """The imu_filter stage on a stream: the causal moving mean, restarted after a gap longer
    than ``reset_after_s`` or when time goes back (a new flight, a looped bag), so samples
    from before are not mixed with those after. The node and the offline replay share it.
    The mean is over the last ``window`` periods of ``sample_rate_hz``
    (:class:`TimeWindowMean`). ``missing`` counts the sample periods that passed without a
    sample (a step of ``m`` periods, to the nearest, is ``m - 1``): a stream that loses
    samples says so, however it is filtered."""

    def __init__(
        self,
        window: int = MONITOR_WINDOW,
        reset_after_s: float = RESET_AFTER_S,
        sample_rate_hz: float = MONITOR_RATE_HZ,
    ):
        super().__init__(window, reset_after_s, sample_rate_hz)
        self.plausibility = ImuPlausibility()
        self.missing = 0

    def update(self, t_s: float, sample: np.ndarray, now_s: float | None = None) -> np.ndarray:
        """The filtered sample at ``t_s``; ValueError (saying why) for a sample that is not
        plausible (:mod:`swift_fdi.core.plausibility`: NaN/Inf, shape, range, dead or frozen
        sensor, duplicate, out-of-order or future stamp; ``now_s`` the receiver's clock),
        which changes nothing."""
        why = self.plausibility.check(t_s, sample, now_s)
        if why:
            raise ValueError(why)
        last = self.last_t_s
        if last is not None and t_s > last:
            self.missing += max(round((t_s - last) * self.sample_rate_hz) - 1, 0)
        return self._advance(t_s, sample)


def normalised_innovation(nu: np.ndarray, var: np.ndarray) -> np.ndarray:
    """Each innovation over its standard deviation, ``nu / sqrt(var)`` (the residual models'
    sample before filtering; :mod:`swift_fdi.estimation.residuals`); NaN where the variance
    is not positive."""
    nu, var = np.asarray(nu, dtype=float), np.asarray(var, dtype=float)
    with np.errstate(invalid='ignore', divide='ignore'):
        return np.where(var > 0.0, nu / np.sqrt(np.where(var > 0.0, var, 1.0)), np.nan)


class InnovationFilter(_RestartingMean):
    """The residual models' input stage, what :class:`StreamFilter` is to the IMU models:
    the effectiveness estimator's innovation (six channels, body FRD) over its standard
    deviation (:func:`normalised_innovation`), then the causal mean over the last ``window``
    periods, restarted after a gap longer than ``reset_after_s`` or when time goes back.
    The offline replay filters alike (``stream_filter_batch`` of the same values)."""

    def __init__(
        self,
        window: int = MONITOR_WINDOW,
        reset_after_s: float = RESET_AFTER_S,
        sample_rate_hz: float = MONITOR_RATE_HZ,
    ) -> None:
        super().__init__(window, reset_after_s, sample_rate_hz)

    def update(self, t_s: float, nu: np.ndarray, var: np.ndarray) -> np.ndarray:
        """The filtered normalised innovation at ``t_s``; ValueError (saying why) for an
        innovation that cannot be used (not finite, no positive variance, a stamp not after
        the last one), which changes nothing."""
        z = normalised_innovation(nu, var)
        if z.shape != (len(IMU_CHANNELS),):
            raise ValueError(f'innovation must have {len(IMU_CHANNELS)} channels, got {z.shape}')
        if not np.isfinite(t_s):
            raise ValueError(f'innovation stamped {t_s}')
        if not np.isfinite(z).all():
            raise ValueError('innovation or its variance is not finite and positive')
        if t_s == self.last_t_s:
            raise ValueError(f'innovation stamped {t_s:.3f} s twice')
        return self._advance(t_s, z)
