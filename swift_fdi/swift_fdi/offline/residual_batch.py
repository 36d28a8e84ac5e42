"""The control-response statistics of a whole record, compiled: for the offline replay.

:func:`gain_statistic` is :class:`swift_fdi.core.residual.ChannelModel` with the ``gain``
statistic over a record in one numba kernel, the same arithmetic in the same order (it agrees
with the node's class to rounding, tested): RLS with forgetting and capped covariance, the
control gain, its deviation from the slow running mean over the running RMS, and a restart
at every non-finite sample. Kept apart from :mod:`swift_fdi.core.residual` so the node never
imports numba (its compiler costs a process about 120 MB).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from swift_fdi.core.residual import ChannelModel, ResponseChannel


@numba.njit(cache=True)
def _gain_kernel(u, y, na, nb, delay, forgetting, p0, max_trace, alpha):  # pragma: no cover
    n = na + nb + 1
    hist = max(na, delay + nb - 1)
    out = np.full(len(y), np.nan)
    theta = np.zeros(n)
    P = np.eye(n) * p0
    seg = 0  # index where the current stretch began
    ref = np.nan
    ms = np.nan
    phi = np.zeros(n)
    for k in range(len(y)):
        if not (math.isfinite(u[k]) and math.isfinite(y[k])):
            theta[:] = 0.0
            P = np.eye(n) * p0
            ref = np.nan
            ms = np.nan
            seg = k + 1
            continue
        if k - seg < hist:
            continue
        for i in range(na):
            phi[i] = y[k - 1 - i]
        for j in range(nb):
            phi[na + j] = u[k - delay - j]
        phi[n - 1] = 1.0
        Pphi = P @ phi
        s = phi @ Pphi
        innovation = y[k] - phi @ theta
        gain = Pphi / (forgetting + s)
        theta = theta + gain * innovation
        P = (P - np.outer(gain, Pphi)) / forgetting
        P = 0.5 * (P + P.T)
        trace = np.trace(P)
        if trace > max_trace:
            P = P * (max_trace / trace)
        g = 0.0
        for j in range(nb):
            g += theta[na + j]
        if ref == ref:
            d = g - ref
            if ms == ms and ms > 0.0:
                out[k] = d / math.sqrt(ms)
            if ms != ms:
                ms = d * d
            else:
                ms = (1.0 - alpha) * ms + alpha * d * d
            ref += alpha * (g - ref)
        else:
            ref = g
    return out


def gain_statistic(
    channel: ResponseChannel, u: np.ndarray, y: np.ndarray, forgetting: float, scale_window: int
) -> np.ndarray:
    """|z_gain| of :class:`ChannelModel` over a whole record (not for a ``rate_limited``
    channel: the kernel drives the model with the raw command)."""
    if channel.rate_limited:
        raise ValueError(f'channel {channel.name}: the compiled kernel has no rate limit')
    model = ChannelModel(channel, forgetting, 1, scale_window, 'gain')
    rls = model.rls
    z = _gain_kernel(
        np.ascontiguousarray(u, dtype=float),
        np.ascontiguousarray(y, dtype=float),
        channel.na,
        channel.nb,
        channel.delay,
        rls.forgetting,
        rls.initial_covariance,
        rls.max_trace,
        1.0 / scale_window,
    )
    return np.abs(z)
