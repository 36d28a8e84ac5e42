"""The onboard causal moving mean equals the batch one and refuses bad samples."""

import numpy as np
import pytest
from swift_fdi.core.stream_filter import CausalMovingMean
from swift_fdi.learn.features import moving_mean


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
