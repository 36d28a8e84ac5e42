"""The FDI core: features and filters, the paper's metrics, the SVM and its fast path, tuning."""

import dataclasses
import json
import math

import numpy as np
import pytest
from sklearn.base import clone
from swift_fdi.core.stream_filter import CausalMovingMean
from swift_fdi.learn.features import FEATURES, check_features, flight_dataset, moving_mean
from swift_fdi.learn.metrics import (
    alarm_onsets,
    alarms,
    detection_delay_s,
    f1_score,
    false_alarm_rate,
    missed_detection_rate,
    paper_confusion,
)
from swift_fdi.learn.svm import SVMClassifier, kfold_loss
from swift_fdi.learn.tuning import tune
from swift_fdi.paper.report import paper_cases, paper_results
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


# -- features --------------------------------------------------------------------------------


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


def test_online_filter_equals_the_batch_filter_and_refuses_bad_samples():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(1000, 6)) * 50 + 1e3
    f = CausalMovingMean(25)
    online = np.array([f.update(x) for x in X])
    np.testing.assert_allclose(online, moving_mean(X, 25, 'causal'), rtol=0, atol=1e-9)
    before = f.value.copy()
    for bad, msg in ((np.full(6, np.nan), 'NaN'), (np.zeros(5), 'shape')):
        with pytest.raises(ValueError, match=msg):
            f.update(bad)
    np.testing.assert_array_equal(f.value, before)  # state untouched by the refusals
    assert len(f) == 25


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


# -- metrics ---------------------------------------------------------------------------------


def test_confusion_matrix_in_the_paper_layout():
    # nominal (0) is positive: TP 0->0, FP 1->0 (missed fault), FN 0->1 (false alarm), TN 1->1
    y_true = [0, 0, 0, 1, 1, 1]
    y_pred = [0, 1, 1, 0, 1, 1]
    cm = paper_confusion(y_true, y_pred)
    assert cm == [[1, 1], [2, 2]]
    assert missed_detection_rate(cm) == pytest.approx(1 / 3)
    assert false_alarm_rate(cm) == pytest.approx(2 / 3)


#: Rows whose printed F1 does not follow from their printed matrix (digit slips in the paper):
#: from the matrix, 0.9449, 0.9990 and 0.9981 (printed 0.9439, 0.9983, 0.9989).
PAPER_MISPRINTS = {
    ('table4_aileron_untuned', 'loe_10'),
    ('table5_aileron_tuned', 'loe_10'),
    ('table7_isolator', 'tuned'),
}


def test_f1_reproduces_every_row_of_the_paper():
    tables = paper_results()['tables']
    checked = 0
    for table, case in paper_cases():
        row = tables[table] if case == '' else tables[table][case]
        decimals = len(repr(row['f1']).split('.')[1]) if '.' in repr(row['f1']) else 0
        tolerance = max(6e-4, 0.5 * 10.0**-decimals)  # the paper rounds loosely
        agrees = abs(f1_score(row['cm']) - row['f1']) <= tolerance
        assert agrees != ((table, case) in PAPER_MISPRINTS), (table, case, f1_score(row['cm']))
        checked += 1
    assert checked == 18
    # by hand, Table 3 row 1 and Table 8 row 1: P = TP/(TP+FP), R = TP/(TP+FN)
    assert f1_score([[501, 0], [0, 265]]) == 1.0
    p, r = 75 / 78, 75 / 252
    assert f1_score([[75, 3], [177, 513]]) == pytest.approx(2 * p * r / (p + r))
    assert round(2 * p * r / (p + r), 4) == 0.4545


def test_detection_delay_false_alarms_and_persistence():
    t = np.arange(0, 10, 0.1)
    p = np.zeros_like(t)
    p[[20, 21]] = 0.9  # a two-sample blip before the fault at 5 s
    p[52:] = 0.8  # detection 0.2 s after the fault
    assert detection_delay_s(t, p, 5.0) == pytest.approx(0.2)
    assert alarm_onsets(t, p, before_s=5.0) == 1
    assert alarm_onsets(t, p, persistence=3, before_s=5.0) == 0
    assert detection_delay_s(t, p, 5.0, persistence=3) == pytest.approx(0.4)
    assert math.isnan(detection_delay_s(t, np.zeros_like(t), 5.0))
    assert alarms(p, persistence=3).sum() == len(t) - 54
    with pytest.raises(ValueError, match='persistence'):
        alarms(p, persistence=0)


# -- models ----------------------------------------------------------------------------------


def test_svm_uses_the_matlab_kernel_scale_and_is_a_sklearn_estimator(noisy_dataset):
    X, y = noisy_dataset
    m = SVMClassifier(sigma=2.0, C=3.0).fit(X, y)
    assert m._svc.gamma == pytest.approx(0.25) and m._svc.C == 3.0
    p = m.predict_proba(X)
    np.testing.assert_allclose(p.sum(axis=1), 1.0)
    assert 0.0 < p[:, 1].min() < 0.5 < p[:, 1].max() < 1.0
    assert (m.predict(X) == (p[:, 1] > 0.5)).mean() > 0.99
    assert (m.predict(X) == y).mean() > 0.75
    c = clone(m)
    assert c.get_params() == m.get_params() and not hasattr(c, 'pipeline_')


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


@pytest.mark.parametrize(
    ('X', 'y', 'msg'),
    [
        (np.zeros((20, 6)), np.zeros(20), 'exactly two classes'),
        (np.zeros((20, 6)), np.r_[np.zeros(18), np.ones(2)], 'too few samples'),
        (np.full((20, 6), np.nan), np.r_[np.zeros(10), np.ones(10)], 'NaN/Inf'),
        (np.zeros((20, 6)), np.zeros(19), 'shape'),
    ],
)
def test_training_refuses_bad_data(X, y, msg):
    with pytest.raises(ValueError, match=msg):
        SVMClassifier().fit(X, y)


def test_a_model_refuses_data_with_other_features(noisy_dataset):
    m = SVMClassifier().fit(*noisy_dataset)
    with pytest.raises(ValueError, match='expects samples of 6 features'):
        m.predict_proba(np.zeros((3, 5)))
    with pytest.raises(ValueError, match='not fitted'):
        SVMClassifier().predict(np.zeros((3, 6)))


def test_grouped_cv_exposes_memorisation():
    """Each 'flight' sits at its own offset and its label is its flight's: a random split
    scores by recognising the flight, flight-level folds cannot."""
    rng = np.random.default_rng(2)
    groups = np.repeat(np.arange(6), 60)
    offsets = rng.normal(0, 3, (6, 6))
    X = offsets[groups] + rng.normal(0, 0.1, (360, 6))
    y = groups % 2
    assert kfold_loss(X, y, 1.0, 1.0) < 0.02
    assert kfold_loss(X, y, 1.0, 1.0, groups=groups) > 0.2
    with pytest.raises(ValueError, match='two flights'):
        kfold_loss(X, y, 1.0, 1.0, groups=np.zeros(360))


# -- tuning ----------------------------------------------------------------------------------


def test_tuning_starts_at_the_defaults_and_is_deterministic(noisy_dataset):
    X, y = noisy_dataset
    a = tune(X, y, n_evaluations=6, progress=False)
    b = tune(X, y, n_evaluations=6, progress=False)
    assert json.dumps(a.to_dict()) == json.dumps(b.to_dict())
    assert len(a.history) == 6
    assert (a.history[0]['log10_sigma'], a.history[0]['log10_C']) == (0.0, 0.0)
    assert a.loss == min(h['loss'] for h in a.history) <= a.history[0]['loss']
    for h in a.history:
        assert -3 <= h['log10_sigma'] <= 3 and -3 <= h['log10_C'] <= 3
    assert a.loss == pytest.approx(kfold_loss(X, y, a.sigma, a.C))
