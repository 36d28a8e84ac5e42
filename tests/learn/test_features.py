"""Datasets from flights: MATLAB's movmean, the causal mean, labels, refused data."""

import dataclasses

import numpy as np
import pytest
from swift_fdi.learn.features import FEATURES, check_features, flight_dataset, moving_mean
from swift_fdi.paper.scenarios import paper_flight_scenario
from swift_sim.flight import simulate


@pytest.fixture(scope='module')
def elevator_flight():
    """A short open-loop 50% elevator LOE flight at the paper's sample rate."""
    return simulate(paper_flight_scenario('elevator', 0.5, duration_s=40.0, fault_time_s=25.0))


def test_centred_moving_mean_is_matlab_movmean():
    # MATLAB documentation example: movmean(A, 3)
    A = np.array([4, 8, 6, -1, -2, -3, -1, 3, 4, 5], float)
    expected = [6.0, 6.0, 4.3333, 1.0, -2.0, -2.0, -0.3333, 2.0, 4.0, 4.5]
    np.testing.assert_allclose(moving_mean(A[:, None], 3)[:, 0], expected, atol=1e-4)
    # even window: window/2 before, window/2 - 1 after, shrinking at the ends
    x = np.arange(1.0, 6.0)[:, None]
    np.testing.assert_allclose(moving_mean(x, 4)[:, 0], [1.5, 2.0, 2.5, 3.5, 4.0])


def test_causal_moving_mean_never_uses_the_future():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(200, 6))
    Y = X.copy()
    Y[120:] += 100.0
    a, b = moving_mean(X, 10, 'causal'), moving_mean(Y, 10, 'causal')
    np.testing.assert_array_equal(a[:120], b[:120])
    assert not np.allclose(a[120:], b[120:])
    # the centred filter does look ahead
    assert not np.allclose(moving_mean(X, 10)[:120], moving_mean(Y, 10)[:120])
    np.testing.assert_allclose(a[15], X[6:16].mean(axis=0))


def test_check_features_names_the_problem():
    X = np.zeros((10, 6))
    X[4, 2] = np.inf
    with pytest.raises(ValueError, match=r'1 rows \(first row 4, columns az_mps2\)'):
        check_features(X)
    with pytest.raises(ValueError, match=r'shape \(n, 6\)'):
        check_features(np.zeros((10, 5)))


def test_flight_dataset_labels_by_fault_time(elevator_flight):
    d = flight_dataset(elevator_flight)
    assert d.X.shape == (len(elevator_flight), len(FEATURES))
    np.testing.assert_array_equal(d.y, (d.t_s >= 25.0).astype(int))
    faulty = flight_dataset(elevator_flight, segment='faulty')
    assert (faulty.t_s >= 25.0).all() and len(faulty) == d.y.sum()


def test_a_crashed_flight_is_not_training_data(elevator_flight):
    crashed = dataclasses.replace(elevator_flight, status='ground_contact', end_time_s=30.0)
    with pytest.raises(ValueError, match='ended early'):
        flight_dataset(crashed)
