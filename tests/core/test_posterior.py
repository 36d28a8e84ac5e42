"""The posterior from plain arrays equals scikit-learn's."""

import numpy as np
import pytest
from swift_fdi.learn.features import flight_dataset
from swift_fdi.learn.svm import SVMClassifier
from swift_fdi.paper.scenarios import paper_flight_scenario
from swift_sim.flight import simulate


@pytest.fixture(scope='module')
def elevator_flight():
    """A short open-loop 50% elevator LOE flight at the paper's sample rate."""
    return simulate(paper_flight_scenario('elevator', 0.5, duration_s=40.0, fault_time_s=25.0))


@pytest.fixture(scope='module')
def noisy_dataset():
    """Two overlapping Gaussian classes in 6-D: not separable, so posteriors are graded."""
    rng = np.random.default_rng(3)
    X = np.vstack([rng.normal(0, 1, (150, 6)), rng.normal(0.8, 1, (150, 6))])
    return X, np.repeat([0, 1], 150)


def test_fast_posterior_equals_scikit_learn(elevator_flight, noisy_dataset):
    for X, y in (
        noisy_dataset,
        (flight_dataset(elevator_flight, 'causal', 10).X, flight_dataset(elevator_flight).y),
    ):
        m = SVMClassifier(sigma=1.5, C=10.0).fit(X, y)
        fast = m.fast_posterior()
        want = m.predict_proba(X)[:, 1]
        got = np.array([fast.p1(x) for x in X])
        assert np.max(np.abs(got - want)) < 1e-9
    with pytest.raises(ValueError, match='shape'):
        fast.p1(np.zeros(5))
