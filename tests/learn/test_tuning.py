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
        assert -3 <= h['log10_sigma'] <= 3 and -3 <= h['log10_C'] <= 3  # the default range
    assert a.loss == pytest.approx(kfold_loss(X, y, a.sigma, a.C))


def test_the_paper_range_holds_the_paper_optima(noisy_dataset):
    from swift_fdi.learn.tuning import PAPER_BOUNDS

    (s_lo, s_hi), (c_lo, c_hi) = PAPER_BOUNDS
    # Table 9's sigma 2.5e-5, Table 5's 4.5e-4; C up to about 1400
    for sigma, C in ((2.5e-5, 895.0), (4.5e-4, 1400.0)):
        assert 10**s_lo <= sigma <= 10**s_hi and 10**c_lo <= C <= 10**c_hi
    X, y = noisy_dataset
    r = tune(X, y, n_evaluations=6, progress=False, bounds=PAPER_BOUNDS)
    assert all(
        s_lo <= h['log10_sigma'] <= s_hi and c_lo <= h['log10_C'] <= c_hi for h in r.history
    )
    assert any(h['log10_sigma'] < -3 or h['log10_C'] > 3 for h in r.history)  # it goes there
