"""The limit of detection: a sequential test that knows the model, the noise and the fault.

For a change from a known model H0 to a known model H1 at an unknown time, Page's CUSUM on
the exact log-likelihood ratio has the least worst-case mean delay for a given mean time
between false alarms (Lorden 1971); no monitor can be faster on average at the same false
alarm rate. Here H0 is the extended Kalman filter of :mod:`swift_fdi.estimation.model_filter`
(the nonlinear aircraft, its servos and gust filters, the IMU's noise, the surface commands as
known inputs) and H1 the same filter with the flight's own fault (:mod:`swift_msgs_py.faults`),
sharing H0's gains, so that the log-likelihood ratio of a sample is
``-(e1' S^-1 e1 - e0' S^-1 e0) / 2`` and the CUSUM ``g_k = max(0, g_k-1 + llr_k)`` alarms at
``h`` (:func:`~swift_fdi.estimation.model_filter.threshold_for`, from a false-alarm budget).
The oracle knows what no monitor does: the fault's kind, size and a stuck surface's position.
"""

from __future__ import annotations

import numpy as np
from swift_sim.actuators import NO_FAULT
from swift_sim.airframe import SURFACES, SWIFT, Airframe

from swift_fdi.estimation.model_filter import (
    FAULT_CODES,
    RIGID_STATES,
    SUBSTEPS,
    FilterModel,
    Hypothesis,
    cusum,
    run_filter,
)


class Oracle:
    """The optimal test of one flight's IMU and commands, for any fault hypothesis.

    The filter of each hypothesis predicts with the nonlinear aircraft (so that a gust's
    change of airspeed, which scales every surface's effect as an LOE would, is no evidence
    of one) and corrects with the linear model's steady-state gain."""

    def __init__(
        self, model: FilterModel, limits: tuple[np.ndarray, np.ndarray], airframe: Airframe = SWIFT
    ) -> None:
        self.model = model
        self.lo, self.hi = (np.asarray(v, dtype=float) for v in limits)
        self.airframe = airframe

    def run(
        self, command: np.ndarray, imu: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The no-fault extended Kalman filter over a flight: its innovations (n, 6), and
        the gains and inverse innovation covariances every hypothesis' filter then uses."""
        n = len(command)
        nz = self.model.P0.shape[0]
        gains, s_inv = np.zeros((n, nz, 6)), np.zeros((n, 6, 6))
        e0 = self._run(command, imu, gains, s_inv, True, None)
        return e0, gains, s_inv

    def innovations(
        self, command: np.ndarray, imu: np.ndarray, gains: np.ndarray, hypothesis: Hypothesis
    ) -> np.ndarray:
        """The innovations (n, 6) of the filter of ``hypothesis`` with the no-fault
        filter's ``gains`` (from :meth:`run`)."""
        return self._run(command, imu, gains, np.zeros((0, 6, 6)), False, hypothesis)

    def _run(self, command, imu, gains, s_inv, adapt, hypothesis) -> np.ndarray:
        m = self.model
        if hypothesis is None:
            kind, surface, value = NO_FAULT, -1, 0.0
        else:
            if hypothesis.kind not in FAULT_CODES:
                raise ValueError(f'oracle: no model of a {hypothesis.kind!r} fault')
            kind = FAULT_CODES[hypothesis.kind]
            surface, value = SURFACES.index(hypothesis.surface), float(hypothesis.value)
        return run_filter(
            m.x0,
            m.u0,
            np.ascontiguousarray(command, dtype=float),
            np.ascontiguousarray(imu, dtype=float),
            gains,
            s_inv,
            adapt,
            m.P0,
            m.Qd,
            m.Rn,
            np.array(RIGID_STATES),
            m.Ag,
            m.Fg,
            m.Cg,
            kind,
            surface,
            value,
            self.lo,
            self.hi,
            self.airframe,
            m.dt_s,
            SUBSTEPS,
        )

    def statistic(
        self,
        h: Hypothesis,
        command: np.ndarray,
        imu: np.ndarray,
        run: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
    ) -> np.ndarray:
        """The CUSUM ``g`` (nats) of the flight under hypothesis ``h`` (``run``: the no-fault
        filter's :meth:`run`, when several hypotheses test one flight). Samples after a
        filter lost the aircraft (:func:`lost_at`) add no evidence."""
        e0, gains, s_inv = self.run(command, imu) if run is None else run
        e1 = self.innovations(command, imu, gains, h)
        llr = log_likelihood_ratio(e0, e1, s_inv)
        return cusum(np.where(np.isfinite(llr), llr, 0.0))


def lost_at(e: np.ndarray) -> int | None:
    """The first sample at which a filter lost the aircraft (its innovations NaN), or None."""
    bad = np.flatnonzero(~np.isfinite(e).all(axis=1))
    return int(bad[0]) if len(bad) else None


def log_likelihood_ratio(e0: np.ndarray, e1: np.ndarray, s_inv: np.ndarray) -> np.ndarray:
    """Per-sample ``log p(y | H1) - log p(y | H0)`` of two filters' innovations that share
    their covariance (``s_inv`` its inverse, one (6, 6) or one per sample)."""
    spec = 'ki,ij,kj->k' if s_inv.ndim == 2 else 'ki,kij,kj->k'
    return -0.5 * (np.einsum(spec, e1, s_inv, e1) - np.einsum(spec, e0, s_inv, e0))
