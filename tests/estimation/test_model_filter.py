"""The estimator's model without scipy.signal: its canonical form and zero-order hold equal
scipy.signal's on the Dryden filters and the filter model's own matrices, and the onboard
model builds without importing scipy.signal at all."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from scipy import signal
from swift_fdi.estimation.model_filter import _tf2ss, _zoh, filter_model
from swift_sim.turbulence import DRYDEN, dryden_filters


@pytest.mark.parametrize('level', ['light', 'moderate'])
@pytest.mark.parametrize('airspeed_mps', [14.0, 17.0])
def test_canonical_form_equals_scipy_on_the_dryden_filters(level, airspeed_mps):
    for num, den in dryden_filters(airspeed_mps, DRYDEN[level]):
        ours = _tf2ss(num, den)
        a, b, c, d = signal.tf2ss(num, den)
        for got, want in zip(ours, (a, b, c), strict=True):
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-15)
        assert not d.any()


def test_a_transfer_function_that_is_not_strictly_proper_is_refused():
    with pytest.raises(ValueError, match='strictly proper'):
        _tf2ss([1.0, 2.0], [1.0, 3.0])


def test_zero_order_hold_equals_scipy_on_the_filter_model():
    m = filter_model(17.0, 'light', (0.05,) * 3 + (0.005,) * 3, 50.0)
    rng = np.random.default_rng(3)
    n = m.F.shape[0]
    A = rng.normal(0.0, 1.0, (n, n)) - 3.0 * np.eye(n)
    B = rng.normal(0.0, 1.0, (n, 4))
    F, G = _zoh(A, B, m.dt_s)
    Fs, Gs, *_ = signal.cont2discrete((A, B, np.eye(n), np.zeros((n, 4))), m.dt_s, 'zoh')
    np.testing.assert_allclose(F, Fs, rtol=0, atol=1e-14)
    np.testing.assert_allclose(G, Gs, rtol=0, atol=1e-14)


def test_the_onboard_model_does_not_import_scipy_signal():
    code = (
        'import sys\n'
        'from swift_fdi.estimation.bank import EffectivenessEstimator\n'
        "EffectivenessEstimator.for_flight(17.0, 'light', (0.05,) * 3 + (0.005,) * 3, 50.0)\n"
        "print('scipy.signal' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == 'False', out.stderr
