"""The no-fault model filter's normalised innovations: the residual features of the SVMs.

After every IMU sample the estimator's no-fault filter (:mod:`swift_fdi.estimation.bank`, the
aircraft model driven by the surface demands) has an innovation ``nu`` (the sample less its
prediction, m/s^2 and rad/s, body FRD) and its covariance ``S``. Each channel divided by its
standard deviation, ``z_i = nu_i / sqrt(S_ii)``, is what a healthy aircraft makes white noise
of unit variance, whatever the manoeuvre, the trim or the turbulence the model expects; a
weakened, jammed or biased surface leaves a lasting pattern in it (the model's prediction of
what the surface does is wrong). The residual SVMs classify the causal moving mean of ``z``,
as the paper's SVMs classify the moving mean of the IMU.

A row without an innovation (a hole in the stream, a refused sample, the filter lost) is NaN.
"""

from __future__ import annotations

import numpy as np

from swift_fdi.core.stream_filter import normalised_innovation


def normalised_innovations(nu: np.ndarray, s_inv: np.ndarray) -> np.ndarray:
    """``z`` (n, 6) from innovations ``nu`` (n, 6) and inverse innovation covariances
    ``s_inv`` (n, 6, 6) (what :meth:`EffectivenessEstimator.update` records); NaN rows where
    there is no innovation (NaN) or no covariance (a zero matrix)."""
    nu = np.asarray(nu, dtype=float).reshape(-1, 6)
    s_inv = np.asarray(s_inv, dtype=float).reshape(-1, 6, 6)
    if len(nu) != len(s_inv):
        raise ValueError(f'{len(nu)} innovations but {len(s_inv)} covariances')
    z = normalised_innovation(nu, innovation_variances(s_inv))
    z[~np.isfinite(z).all(axis=1)] = np.nan
    return z


def evidence_innovations(nu: np.ndarray, s_inv: np.ndarray, stalled: np.ndarray) -> np.ndarray:
    """:func:`normalised_innovations`, NaN where the estimator was near the stall
    (``stalled`` (n,)): there the model is no evidence, and the estimator node publishes no
    innovation (:attr:`EstimatorMonitor.innovation`). The replay's and the training's rule."""
    z = normalised_innovations(nu, s_inv)
    z[np.asarray(stalled, dtype=bool)] = np.nan
    return z


def innovation_variances(s_inv: np.ndarray) -> np.ndarray:
    """The diagonal of ``S`` (n, 6) from inverse innovation covariances (n, 6, 6); NaN rows
    where there is none (a zero matrix)."""
    s_inv = np.asarray(s_inv, dtype=float).reshape(-1, 6, 6)
    var = np.full((len(s_inv), 6), np.nan)
    ok = np.isfinite(s_inv).all(axis=(1, 2)) & (np.abs(s_inv).max(axis=(1, 2), initial=0.0) > 0)
    if ok.any():
        var[ok] = np.diagonal(np.linalg.inv(s_inv[ok]), axis1=1, axis2=2)
    return var
