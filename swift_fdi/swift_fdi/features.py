"""Feature vectors from a flight: the paper's ax, ay, az, p, q, r, labelled and filtered.

One sample is one IMU reading in body FRD, SI units (m/s^2, rad/s). The time only labels:
samples at or after the fault time are faulty. The moving mean is the paper's MATLAB
``movmean`` (centred, it uses future samples: fine offline, impossible onboard) or a causal
trailing window (what an onboard node computes, :class:`CausalMovingMean`).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from swift_sim.imu import IMU_CHANNELS

if TYPE_CHECKING:  # the online filter (a node) must not pull in the simulator
    from swift_sim.flight import Flight

#: The monitors' causal moving-mean window, samples (0.5 s at 50 Hz): the filter node's
#: default and what the models are trained on.
MONITOR_WINDOW = 25

#: Feature order, the order of columns in every X and of the manifest's ``features``.
FEATURES: tuple[str, ...] = IMU_CHANNELS
FEATURE_FRAME = 'body FRD (x forward, y right, z down)'
FEATURE_UNITS: dict[str, str] = {
    name: ('m/s^2' if name.endswith('mps2') else 'rad/s') for name in FEATURES
}
FILTERS: tuple[str, ...] = ('none', 'centred', 'causal')


@dataclass(frozen=True)
class Dataset:
    """Features ``X`` (n, 6), labels ``y`` (n,), times ``t_s`` (n,) and the flight index of
    each sample ``groups`` (n,) for grouped cross-validation."""

    X: np.ndarray
    y: np.ndarray
    t_s: np.ndarray
    groups: np.ndarray

    def __len__(self) -> int:
        return len(self.y)

    def subset(self, mask: np.ndarray) -> Dataset:
        """The samples where ``mask`` is true (or at the given indices)."""
        return Dataset(self.X[mask], self.y[mask], self.t_s[mask], self.groups[mask])

    def relabelled(self, y: np.ndarray) -> Dataset:
        """The same samples with labels ``y``."""
        return Dataset(self.X, np.asarray(y), self.t_s, self.groups)


def check_features(X: np.ndarray, what: str = 'features') -> np.ndarray:
    """``X`` as a float array (n, 6), or a ValueError naming what is wrong."""
    X = np.asarray(X, dtype=float)
    if X.ndim != 2 or X.shape[1] != len(FEATURES):
        raise ValueError(
            f'{what} must have shape (n, {len(FEATURES)}) ({", ".join(FEATURES)}), got {X.shape}'
        )
    bad = ~np.isfinite(X)
    if bad.any():
        rows = np.flatnonzero(bad.any(axis=1))
        cols = sorted({FEATURES[c] for c in np.flatnonzero(bad.any(axis=0))})
        raise ValueError(
            f'{what} contain NaN/Inf in {len(rows)} rows (first row {rows[0]}, '
            f'columns {", ".join(cols)})'
        )
    return X


def moving_mean(X: np.ndarray, window: int, kind: str = 'centred') -> np.ndarray:
    """Moving mean of each column over ``window`` samples.

    ``centred`` is MATLAB ``movmean(X, window)``: for odd windows ``(window-1)/2`` samples each
    side; for even ones ``window/2`` before and ``window/2 - 1`` after; the window shrinks at the
    ends. ``causal`` averages the current and ``window - 1`` previous samples (fewer at the
    start), so a sample never depends on the future. ``none`` returns a copy.
    """
    X = np.asarray(X, dtype=float)
    if kind not in FILTERS:
        raise ValueError(f'filter kind must be one of {list(FILTERS)}, got {kind!r}')
    if kind == 'none':
        return X.copy()
    if int(window) != window or window < 1:
        raise ValueError(
            f'moving-mean window must be a whole number of samples >= 1, got {window}'
        )
    window = int(window)
    n = len(X)
    if kind == 'centred':
        before, after = window // 2, (window - 1) // 2
    else:
        before, after = window - 1, 0
    idx = np.arange(n)
    lo = np.clip(idx - before, 0, n)
    hi = np.clip(idx + after + 1, 0, n)
    csum = np.vstack([np.zeros((1,) + X.shape[1:]), np.cumsum(X, axis=0)])
    return (csum[hi] - csum[lo]) / (hi - lo).reshape((-1,) + (1,) * (X.ndim - 1))


class CausalMovingMean:
    """Online causal moving mean, one sample at a time, equal to
    ``moving_mean(X, window, 'causal')`` row by row. Holds the last ``window`` samples and a
    running sum recomputed from them every ``window`` updates, so rounding does not drift."""

    def __init__(self, window: int, n_channels: int = len(FEATURES)) -> None:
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


#: A step between IMU samples longer than this (s), or time going back, restarts the filter.
RESET_AFTER_S = 0.5


class StreamFilter:
    """The imu_filter stage on a stream: the causal moving mean, restarted after a gap longer
    than ``reset_after_s`` or when time goes back (a new flight, a looped bag), so samples
    from before are not mixed with those after. The node and the offline replay share it."""

    def __init__(self, window: int = MONITOR_WINDOW, reset_after_s: float = RESET_AFTER_S):
        if not reset_after_s > 0.0:
            raise ValueError(f'reset_after must be > 0 s, got {reset_after_s}')
        self.mean = CausalMovingMean(window)
        self.reset_after_s = float(reset_after_s)
        self.last_t_s: float | None = None
        self.samples = 0
        self.resets = 0

    def update(self, t_s: float, sample: np.ndarray) -> np.ndarray:
        """The filtered sample at ``t_s``; ValueError for a NaN/Inf or mis-shaped one, which
        changes nothing."""
        mean = self.mean.update(sample)
        last = self.last_t_s
        if last is not None and not 0.0 < t_s - last <= self.reset_after_s:
            self.resets += 1
            self.mean.reset()
            mean = self.mean.update(sample)
        self.last_t_s = t_s
        self.samples += 1
        return mean


def stream_filter_batch(
    t_s: np.ndarray,
    X: np.ndarray,
    window: int = MONITOR_WINDOW,
    reset_after_s: float = RESET_AFTER_S,
) -> tuple[np.ndarray, int]:
    """:class:`StreamFilter` over a whole stream of finite samples at once (the offline
    replay): (filtered rows, restarts). Each window's sum is taken over its own samples, as
    the online filter's, so the two agree to rounding (about 1e-15)."""
    X = np.asarray(X, dtype=float)
    dt = np.diff(np.asarray(t_s, dtype=float))
    starts = np.flatnonzero(~((dt > 0.0) & (dt <= reset_after_s))) + 1
    out = np.empty_like(X)
    for lo, hi in zip(np.r_[0, starts], np.r_[starts, len(X)], strict=True):
        seg = X[lo:hi]
        head = min(window - 1, len(seg))
        out[lo : lo + head] = np.cumsum(seg[:head], axis=0) / np.arange(1, head + 1)[:, None]
        if len(seg) >= window:
            sums = np.lib.stride_tricks.sliding_window_view(seg, window, axis=0).sum(axis=-1)
            out[lo + window - 1 : hi] = sums / window
    return out, len(starts)


def flight_dataset(
    flight: Flight,
    filter_kind: str = 'none',
    window: int = 10,
    group: int = 0,
    segment: str = 'all',
) -> Dataset:
    """The labelled samples of one flight: its (noisy) IMU, filtered, label = any fault active.

    ``segment`` ``'all'``, ``'nominal'`` (before the fault) or ``'faulty'`` (at and after it);
    a flight that stopped early (``flight.ok`` false) is refused, its last samples are a crash.
    """
    if not flight.ok:
        raise ValueError(
            f'flight {flight.scenario.name!r} ended early ({flight.status} at '
            f'{flight.end_time_s:.1f} s): its samples are not a flight to learn from'
        )
    X = moving_mean(
        check_features(flight.imu, f'flight {flight.scenario.name!r} IMU'), window, filter_kind
    )
    y = flight.label.astype(int)
    data = Dataset(X, y, np.asarray(flight.t_s, dtype=float), np.full(len(y), group))
    if segment == 'all':
        return data
    if segment not in ('nominal', 'faulty'):
        raise ValueError(f"segment must be 'all', 'nominal' or 'faulty', got {segment!r}")
    return data.subset(y == (segment == 'faulty'))


_FIELDS = ('X', 'y', 't_s', 'groups')


def concatenate(datasets: list[Dataset]) -> Dataset:
    """One dataset from several (their groups kept)."""
    if not datasets:
        raise ValueError('no datasets to concatenate')
    return Dataset(*(np.concatenate([getattr(d, f) for d in datasets]) for f in _FIELDS))
