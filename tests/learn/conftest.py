"""Fixtures of the learning tests."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture(scope='module')
def noisy_dataset():
    """Two overlapping Gaussian classes in 6-D: not separable, so posteriors are graded."""
    rng = np.random.default_rng(3)
    X = np.vstack([rng.normal(0, 1, (150, 6)), rng.normal(0.8, 1, (150, 6))])
    return X, np.repeat([0, 1], 150)
