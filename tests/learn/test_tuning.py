"""Bayesian tuning starts at the defaults and is deterministic."""

import json

import pytest
from swift_fdi.learn.svm import kfold_loss
from swift_fdi.learn.tuning import tune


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
