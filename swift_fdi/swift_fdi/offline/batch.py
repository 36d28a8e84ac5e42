"""Batch kernels of the offline replay: a whole record at once, equal to the onboard rules.

:func:`stream_filter_batch` is :class:`swift_fdi.core.stream_filter.StreamFilter` over a
whole stream; the tests hold the two equal to rounding.
"""

from __future__ import annotations

import numpy as np

from swift_fdi.core.stream_filter import MONITOR_WINDOW, RESET_AFTER_S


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
