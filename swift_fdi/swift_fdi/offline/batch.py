"""Batch kernels of the offline replay: a whole record at once, equal to the onboard rules.

:func:`stream_filter_batch` is :class:`swift_fdi.core.stream_filter.StreamFilter` over a
whole stream; the tests hold the two equal to rounding.
"""

from __future__ import annotations

import numpy as np

from swift_fdi.core.stream_filter import (
    MONITOR_RATE_HZ,
    MONITOR_WINDOW,
    RESET_AFTER_S,
    TimeWindowMean,
)


def stream_filter_batch(
    t_s: np.ndarray,
    X: np.ndarray,
    window: int = MONITOR_WINDOW,
    reset_after_s: float = RESET_AFTER_S,
    sample_rate_hz: float = MONITOR_RATE_HZ,
) -> tuple[np.ndarray, int]:
    """:class:`StreamFilter` over a whole stream of finite samples at once (the offline
    replay): (filtered rows, restarts). Each window's sum is taken over its own samples, as
    the online filter's, so the two agree to rounding (about 1e-15)."""
    t_s = np.asarray(t_s, dtype=float)
    X = np.asarray(X, dtype=float)
    horizon_s = TimeWindowMean(window, sample_rate_hz).horizon_s
    dt = np.diff(t_s)
    starts = np.flatnonzero(~((dt > 0.0) & (dt <= reset_after_s))) + 1
    out = np.empty_like(X)
    for lo, hi in zip(np.r_[0, starts], np.r_[starts, len(X)], strict=True):
        t, seg = t_s[lo:hi], X[lo:hi]
        i = np.arange(len(seg))
        # the oldest sample of each window: less than horizon_s older than the newest
        count = i + 1 - np.searchsorted(t, t - horizon_s, side='right')
        sums = np.zeros_like(seg)
        for k in range(int(count.max())):
            back = count > k
            sums[back] += seg[i[back] - k]
        out[lo:hi] = sums / count[:, None]
    return out, len(starts)
