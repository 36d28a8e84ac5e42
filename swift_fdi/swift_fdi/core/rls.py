"""Recursive least squares with exponential forgetting: a linear model adapted online.

``y_k = phi_k . theta + e_k``. Each update first predicts ``y_k`` with the parameters so far
(the *innovation* ``y_k - phi_k . theta_{k-1}`` is what a fault shows in), then corrects
``theta`` with the gain ``P phi / (lambda + phi' P phi)`` and forgets old data by
``lambda`` (memory about ``1 / (1 - lambda)`` samples). When the input does not excite the
model, plain forgetting blows ``P`` up (windup) and the next manoeuvre throws the parameters
about; the covariance is therefore capped at ``max_trace`` (a standard remedy; cf. Ljung,
*System Identification*, 1999, sec. 11.2).
"""

from __future__ import annotations

import numpy as np


class RecursiveLeastSquares:
    """RLS of ``n`` parameters with forgetting factor ``forgetting`` in (0, 1]."""

    def __init__(
        self,
        n: int,
        forgetting: float = 0.99,
        initial_covariance: float = 100.0,
        max_trace: float = 1e4,
    ) -> None:
        if int(n) != n or n < 1:
            raise ValueError(f'the model needs at least one parameter, got n = {n}')
        if not 0.0 < forgetting <= 1.0:
            raise ValueError(f'forgetting factor must be in (0, 1], got {forgetting}')
        if not initial_covariance > 0.0 or not max_trace > 0.0:
            raise ValueError('initial_covariance and max_trace must be > 0')
        self.n = int(n)
        self.forgetting = float(forgetting)
        self.initial_covariance = float(initial_covariance)
        self.max_trace = float(max_trace)
        self.reset()

    def reset(self) -> None:
        """Forget everything: theta = 0, P = initial_covariance * I."""
        self.theta = np.zeros(self.n)
        self.P = np.eye(self.n) * self.initial_covariance
        self.updates = 0

    def predict(self, phi: np.ndarray) -> float:
        """The model's output for regressor ``phi`` with the current parameters."""
        return float(np.dot(phi, self.theta))

    def update(self, phi: np.ndarray, y: float) -> tuple[float, float]:
        """Take one sample; (innovation, its predicted variance factor ``1 + phi' P phi``).
        A non-finite sample changes nothing and raises ValueError."""
        phi = np.asarray(phi, dtype=float)
        if phi.shape != (self.n,):
            raise ValueError(f'regressor must have shape ({self.n},), got {phi.shape}')
        if not (np.isfinite(phi).all() and np.isfinite(y)):
            raise ValueError('regressor or output is NaN/Inf')
        Pphi = self.P @ phi
        s = float(phi @ Pphi)
        innovation = float(y - phi @ self.theta)
        gain = Pphi / (self.forgetting + s)
        self.theta = self.theta + gain * innovation
        P = (self.P - np.outer(gain, Pphi)) / self.forgetting
        P = 0.5 * (P + P.T)  # keep it symmetric against rounding
        trace = float(np.trace(P))
        if trace > self.max_trace:
            P *= self.max_trace / trace
        self.P = P
        self.updates += 1
        return innovation, 1.0 + s
