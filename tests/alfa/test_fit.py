"""The ALFA fit's threshold rule against its definition."""

from __future__ import annotations

import numpy as np
from swift_fdi.alfa.fit import MARGINS, margin_thresholds


def _by_definition(peaks: np.ndarray) -> np.ndarray:
    """The margin rule as written: the smallest margin at which no training flight's peak
    exceeds that margin times the largest of the others' (+1)."""
    margin = MARGINS[-1]
    for m in MARGINS if len(peaks) > 1 else ():
        others = [np.delete(peaks, j, axis=0).max(axis=0) for j in range(len(peaks))]
        if all((peaks[j] <= m * others[j] + 1.0).all() for j in range(len(peaks))):
            margin = m
            break
    return margin * peaks.max(axis=0) + 1.0


def test_margin_thresholds_follow_their_definition_with_ties_and_one_flight():
    rng = np.random.default_rng(7)
    for n in (1, 2, 3, 8, 19):
        for _ in range(50):
            peaks = rng.gamma(2.0, 5.0, (n, 3))
            if n > 2:
                peaks[1] = peaks[0]  # a tie for every channel's place
            np.testing.assert_array_equal(margin_thresholds(peaks), _by_definition(peaks))
    # one flight far above the rest needs the largest margin, or more
    peaks = np.array([[1.0, 1.0, 1.0], [1.2, 1.0, 1.1], [40.0, 1.0, 1.0]])
    assert margin_thresholds(peaks)[0] == MARGINS[-1] * 40.0 + 1.0
