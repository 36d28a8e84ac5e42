"""The offline batch filter and posteriors equal the online ones sample by sample."""

from __future__ import annotations

import numpy as np


def test_batch_filter_and_posterior_equal_the_online_ones():
    from swift_fdi.core.plausibility import plausible_mask
    from swift_fdi.core.posterior import SHIPPED_MODEL_DIR, load_posterior
    from swift_fdi.core.stream_filter import StreamFilter
    from swift_fdi.offline.batch import stream_filter_batch

    rng = np.random.default_rng(3)
    t = np.cumsum(
        rng.choice(
            [0.02, 0.02, 0.02, 0.7, -0.1, -5.0], size=600, p=[0.5, 0.3, 0.17, 0.01, 0.01, 0.01]
        )
    )
    X = rng.normal(size=(600, 6)) * [1, 1, 2, 0.1, 0.1, 0.1] + [0, 0, -9.8, 0, 0, 0]
    online, one = StreamFilter(), []
    for a, b in zip(t, X, strict=True):
        try:
            one.append(online.update(a, b))
        except ValueError:  # out of order: what the record form refuses too
            pass
    keep, refused = plausible_mask(t, X)
    assert refused.get('out of order', 0) > 0 and keep.sum() == len(one)
    one = np.array(one)
    batch, resets = stream_filter_batch(t[keep], X[keep])
    assert np.allclose(batch, one, rtol=0, atol=1e-12) and resets == online.resets > 0
    for name in ('elevator', 'aileron', 'isolator'):
        post = load_posterior(SHIPPED_MODEL_DIR, name).posterior
        assert np.allclose(post.p1_batch(one), [post.p1(x) for x in one], rtol=0, atol=1e-10)
