"""The paper's SVM as a scikit-learn estimator, refused data, grouped cross-validation."""

import numpy as np
import pytest
from sklearn.base import clone
from swift_fdi.learn.svm import SVMClassifier, kfold_loss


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
