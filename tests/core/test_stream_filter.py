"""The onboard causal moving mean equals the batch one and refuses bad samples."""

import numpy as np
import pytest
from swift_fdi.core.stream_filter import (
    MONITOR_RATE_HZ,
    CausalMovingMean,
    InnovationFilter,
    StreamFilter,
    TimeWindowMean,
)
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


def test_the_time_window_is_the_count_window_at_the_rate_and_spans_the_same_time_when_lossy():
    from swift_sim.scenario import OUTPUT_RATE_HZ

    assert MONITOR_RATE_HZ == OUTPUT_RATE_HZ  # the models' rate is what the simulator flies
    rng = np.random.default_rng(2)
    X = rng.normal(size=(600, 6)) * 5 + 10
    # jitter: successive stamps a period apart to within 0.4 of one
    t = np.arange(600) / 50.0 + rng.uniform(-0.2, 0.2, 600) / 50.0
    by_count, by_time = CausalMovingMean(25), TimeWindowMean(25, 50.0)
    for ti, x in zip(t, X, strict=True):
        np.testing.assert_allclose(by_time.update(ti, x), by_count.update(x), rtol=0, atol=1e-9)
    # a third of the samples lost: the mean of those of the last 24.5 periods, not the last 25
    keep = rng.random(600) > 1 / 3
    tk, Xk = np.arange(600)[keep] / 50.0, X[keep]
    f = TimeWindowMean(25, 50.0)
    for i, (ti, x) in enumerate(zip(tk, Xk, strict=True)):
        got = f.update(ti, x)
        inside = tk[: i + 1] > ti - 24.5 / 50.0
        np.testing.assert_allclose(got, Xk[: i + 1][inside].mean(axis=0), rtol=0, atol=1e-9)
    assert len(f) < 25


def test_the_stream_filter_restarts_after_a_gap_and_refuses_a_bad_rate():
    f = StreamFilter()
    f.update(0.0, np.array([0.0, 0, -9.8, 0, 0, 0]))
    out = f.update(0.8, np.array([1.0, 0, -9.8, 0, 0, 0]))  # after a 0.8 s gap: itself alone
    assert out[0] == 1.0 and f.resets == 1
    with pytest.raises(ValueError, match='sample rate'):
        StreamFilter(sample_rate_hz=0.0)


def test_lost_samples_are_counted_from_the_stamps():
    """Steps of one period count nothing; a step of m periods (to the nearest) m - 1, also
    across a gap that restarts the mean; a refused out-of-order sample none."""
    from swift_fdi.core.stream_filter import StreamFilter

    f = StreamFilter(window=5, reset_after_s=0.5, sample_rate_hz=50.0)
    rng = np.random.default_rng(0)
    stamps = [0.0, 0.02, 0.04, 0.1, 0.119, 0.2, 1.2]  # 2 lost, 0, 3, then a 1 s gap: 49
    for t in stamps:
        f.update(t, rng.normal(0.0, 0.1, 6))
    assert f.missing == 2 + 3 + 49 and f.resets == 1 and f.samples == len(stamps)
    with pytest.raises(ValueError, match='out of order'):
        f.update(0.3, rng.normal(0.0, 0.1, 6))
    assert f.missing == 54 and f.samples == len(stamps)


def test_the_innovation_filter_is_the_batch_mean_of_the_normalised_innovations():
    """Online (the residual SVM node) equals offline (stream_filter_batch of nu / sd, the
    replay), across a gap; an innovation it cannot use is refused by reason, state kept."""
    from swift_fdi.core.stream_filter import normalised_innovation
    from swift_fdi.offline.batch import stream_filter_batch

    rng = np.random.default_rng(4)
    n = 800
    t = np.arange(n) / 50.0
    t[500:] += 1.0  # a gap: both restart
    var = rng.uniform(0.01, 4.0, (n, 6))
    nu = rng.normal(size=(n, 6)) * np.sqrt(var) + 0.3
    f = InnovationFilter()
    online = np.array([f.update(tk, a, b) for tk, a, b in zip(t, nu, var, strict=True)])
    batch, resets = stream_filter_batch(t, normalised_innovation(nu, var))
    np.testing.assert_allclose(online, batch, rtol=0, atol=1e-12)
    assert f.resets == resets == 1
    before = (f.samples, f.last_t_s, len(f.mean))
    bad_var = var[0].copy()
    bad_var[2] = 0.0
    for args, why in (
        ((t[-1] + 0.02, np.full(6, np.nan), var[0]), 'not finite'),
        ((t[-1] + 0.02, nu[0], bad_var), 'positive'),
        ((t[-1], nu[0], var[0]), 'twice'),
        ((t[-1] + 0.02, nu[0, :5], var[0, :5]), 'channels'),
    ):
        with pytest.raises(ValueError, match=why):
            f.update(*args)
    assert (f.samples, f.last_t_s, len(f.mean)) == before
    assert np.isnan(normalised_innovation(np.ones(2), np.array([0.0, -1.0]))).all()
