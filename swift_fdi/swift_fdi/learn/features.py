"""Feature vectors from a flight: the paper's ax, ay, az, p, q, r, labelled and filtered.

One sample is one IMU reading in body FRD, SI units (m/s^2, rad/s). The time only labels:
samples at or after the fault time are faulty. The moving mean is the paper's MATLAB
``movmean`` (centred, it uses future samples: fine offline, impossible onboard) or a causal
trailing window (what an onboard node computes,
:class:`swift_fdi.core.stream_filter.CausalMovingMean`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from swift_msgs_py.names import IMU_CHANNELS, IMU_FEATURE_FRAME, IMU_FEATURE_UNITS

if TYPE_CHECKING:  # datasets take flights; importing them must not start the simulator
    from swift_sim.flight import Flight

#: Feature order, the order of columns in every X and of the manifest's ``features``.
FEATURES: tuple[str, ...] = IMU_CHANNELS
FEATURE_FRAME = IMU_FEATURE_FRAME
FEATURE_UNITS: dict[str, str] = IMU_FEATURE_UNITS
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
