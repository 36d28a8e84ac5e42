"""The control-response monitor: RLS, the residual statistics, the decision, its file."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from support import arx_record
from swift_fdi.core.control_response import PARAMS_FILE, SIL_CHANNELS, load_params
from swift_fdi.core.posterior import SHIPPED_MODEL_DIR
from swift_fdi.core.residual import (
    ResponseChannel,
    ResponseMonitor,
    ResponseParams,
    cusum,
    first_alarm,
    residual_series,
    statistic,
)
from swift_fdi.core.rls import RecursiveLeastSquares
from swift_msgs_py.levels import ERROR, OK, WARN


def test_rls_identifies_and_tracks():
    u, y = arx_record(2000, gain_after=0.3, change_at=1000)
    rls = RecursiveLeastSquares(3, forgetting=0.98)
    for k in range(1, 1000):
        rls.update(np.array([y[k - 1], u[k - 1], 1.0]), y[k])
    assert np.allclose(rls.theta, [0.8, 0.2, 0.05], atol=0.02)
    for k in range(1000, 2000):
        rls.update(np.array([y[k - 1], u[k - 1], 1.0]), y[k])
    assert rls.theta[1] == pytest.approx(0.06, abs=0.02)  # follows the new gain


def test_rls_refuses_nan_and_bounds_the_covariance():
    rls = RecursiveLeastSquares(2, forgetting=0.9, max_trace=50.0)
    for _ in range(500):  # no excitation: plain forgetting would blow P up
        rls.update(np.array([0.0, 1.0]), 1.0)
    assert np.trace(rls.P) <= 50.0 + 1e-9
    before = rls.theta.copy()
    with pytest.raises(ValueError, match='NaN'):
        rls.update(np.array([math.nan, 1.0]), 1.0)
    assert np.array_equal(rls.theta, before)
    with pytest.raises(ValueError, match='forgetting'):
        RecursiveLeastSquares(2, forgetting=1.5)


def test_a_gain_change_shows_in_both_statistics():
    ch = ResponseChannel('y', na=1, nb=1)
    u, y = arx_record(3000, gain_after=0.4, change_at=2000)
    ze, zg = residual_series(ch, u, y, 0.99, 10, 500)
    before, after = slice(800, 2000), slice(2000, 2200)
    assert np.nanmax(np.abs(zg[after])) > 3 * np.nanmax(np.abs(zg[before]))
    assert np.nanmax(np.abs(ze[after])) > 2 * np.nanpercentile(np.abs(ze[before]), 99)
    unchanged = residual_series(ch, *arx_record(3000), 0.99, 10, 500)[1]
    assert np.nanmax(np.abs(unchanged[2000:2200])) < np.nanmax(np.abs(zg[after])) / 3


def test_monitor_equals_the_vectorised_rule_and_one_outlier_raises_nothing():
    ch = ResponseChannel('y', na=1, nb=1)
    u, y = arx_record(3000, gain_after=0.4, change_at=2000)
    params = ResponseParams(
        {'y': 5.0},
        drift=3.0,
        persistence=3,
        warmup=500,
        forgetting=0.99,
        horizon=10,
        scale_window=500,
        statistic='both',
    )
    mon = ResponseMonitor([ch], params)
    levels = []
    for k in range(len(y)):
        mon.update(k * 0.02, {'y': (u[k], y[k])})
        levels.append(mon.level)
    ze, zg = residual_series(ch, u, y, 0.99, 10, 500)
    z = statistic(ze, zg, 'both')
    z[:500] = np.nan
    k = first_alarm({'y': cusum(z, 3.0)}, params.threshold, 3)
    assert k is not None and 2000 <= k < 2100
    assert mon.fault_detected_at_s == pytest.approx(k * 0.02)
    assert levels[1999] == OK and ERROR in levels[2000:2100]
    # a lone spike in an unchanged record: the CUSUM drifts it away before persistence
    u2, y2 = arx_record(3000)
    y2[1500] += 0.01
    quiet = ResponseMonitor([ch], params)
    for k in range(len(y2)):
        quiet.update(k * 0.02, {'y': (u2[k], y2[k])})
    assert quiet.fault_detected_at_s is None


def test_monitor_input_problems():
    ch = ResponseChannel('y', na=1, nb=1)
    params = ResponseParams({'y': 5.0}, warmup=10, horizon=2, scale_window=20)
    mon = ResponseMonitor([ch], params, stale_after_s=1.0, latch=False)
    u, y = arx_record(100)
    for k in range(50):
        mon.update(k * 0.02, {'y': (u[k], y[k])})
    assert mon.level == OK
    assert mon.reject(1.0, 'no demand') and mon.level == WARN
    assert mon.update(1.02, {'y': (u[50], y[50])}) and mon.level == OK
    assert mon.check_stale(3.0) and mon.level == 3  # STALE
    with pytest.raises(ValueError, match='no threshold'):
        ResponseMonitor([ch], ResponseParams({}))


def test_shipped_parameters_and_refused_files(tmp_path):
    params = load_params(SHIPPED_MODEL_DIR / PARAMS_FILE)
    assert set(params.threshold) == {c.name for c in SIL_CHANNELS}
    bad = tmp_path / 'p.json'
    header = json.dumps({'format': 'swift_fdi control response 1'})
    for text, pattern in [('{', 'cannot read'), ('[]', 'not a control'), (header, 'missing')]:
        bad.write_text(text)
        with pytest.raises(ValueError, match=pattern):
            load_params(bad)


def test_a_rate_limited_channel_follows_large_steps_and_still_finds_a_lost_gain():
    """A bank angle commanded in steps up to its limit and flown at a roll rate limit: the
    linear model's simulation error grows with the step; through the learned rate limit it
    does not, and a halved response rate after a change still shows."""
    rng = np.random.default_rng(4)
    n, change = 3000, 2000
    u = np.repeat(rng.choice([-0.78, -0.3, 0.0, 0.3, 0.78], size=n // 40 + 1), 40)[:n]
    y = np.zeros(n)
    for k in range(1, n):
        rate = 0.06 if k < change else 0.03  # rad per sample; halved: a weaker surface
        target = 0.8 * y[k - 1] + 0.2 * u[k - 1]
        y[k] = y[k - 1] + np.clip(target - y[k - 1], -rate, rate)
        y[k] += 0.002 * rng.standard_normal()
    stats = {}
    for limited in (False, True):
        ch = ResponseChannel('roll', rate_limited=limited)
        ze, _ = residual_series(ch, u, y, 0.99, 10, 300)
        stats[limited] = (np.nanmax(np.abs(ze[500:change])), np.nanmax(np.abs(ze[change:])))
    healthy_raw, healthy_limited = stats[False][0], stats[True][0]
    assert healthy_limited < 0.6 * healthy_raw, stats
    # with the limit learned before the change, the slower roll stands out of the healthy part
    assert stats[True][1] > 2.0 * healthy_limited, stats
    from swift_fdi.offline.residual_batch import gain_statistic

    with pytest.raises(ValueError, match='roll: the compiled kernel has no rate limit'):
        gain_statistic(ResponseChannel('roll', rate_limited=True), u, y, 0.99, 300)


def test_the_spacing_rule_breaks_on_a_gap_or_a_sustained_change_not_on_one_lost_sample():
    from swift_fdi.core.residual import SPACING_SAMPLES, SpacingRule, spacing_breaks

    t = np.arange(200) * 0.02
    one_lost = np.delete(t, 50)
    assert not spacing_breaks(one_lost).any()
    gap = np.concatenate([t[:100], t[100:] + 1.0])
    assert np.flatnonzero(spacing_breaks(gap)).tolist() == [100]
    every_other = np.concatenate([t[:100], t[100:160:2], t[160:]])
    brk = np.flatnonzero(spacing_breaks(every_other)).tolist()
    assert brk == [101 + SPACING_SAMPLES - 1, 131 + SPACING_SAMPLES - 1]  # in, and back out
    rule = SpacingRule()
    assert [rule.check(x) for x in every_other] == spacing_breaks(every_other).tolist()


def test_a_broken_spacing_restarts_the_monitor_the_same_online_and_offline():
    """Every other sample of 10 s refused upstream: the node's monitor (sample by sample) and
    the offline replay restart at the same samples, say WARN while they learn again, and
    raise no alarm; their levels are equal sample for sample."""
    from swift_fdi.core.control_response import PAIRS, PARAMS_FILE, SIL_CHANNELS, load_params
    from swift_fdi.core.posterior import SHIPPED_MODEL_DIR, load_posterior
    from swift_fdi.learn.calibrate_response import simulated_flights
    from swift_fdi.offline.pipeline import run_offline
    from swift_msgs_py.levels import ERROR

    f = simulated_flights([622], duration_s=90.0)[0]
    t = f.t_s.copy()
    seg = np.flatnonzero((t >= 40.0) & (t < 50.0))
    t[seg[1::2]] = t[seg[0::2]][: len(seg[1::2])]  # stamped twice: refused by the filter
    params = load_params(SHIPPED_MODEL_DIR / PARAMS_FILE)
    detectors = {s: load_posterior(SHIPPED_MODEL_DIR, s) for s in ('elevator', 'aileron')}
    r = run_offline(
        t,
        f.imu,
        detectors,
        load_posterior(SHIPPED_MODEL_DIR, 'isolator'),
        demand=(f.t_s, f.command),
        response_params=params,
    )
    mon = ResponseMonitor(SIL_CHANNELS, params)
    online = []
    for i in np.flatnonzero(r.kept):
        pairs = {n: (f.command[i, a], r.filtered[i, b]) for n, (a, b) in PAIRS.items()}
        mon.update(float(t[i]), pairs)
        online.append(mon.level)
    offline = r.level['control_response'][r.kept]
    assert online == offline.tolist()
    assert r.response.restarts == mon.restarts == 2
    assert not (offline == ERROR).any()


def test_whole_record_scores_are_the_monitors():
    from swift_fdi.core.residual import cusum_scores

    rng = np.random.default_rng(4)
    n = 700
    stats = {'a': np.abs(rng.normal(size=n)) * 3, 'b': rng.normal(size=n) * 4}
    stats['b'][100:120] = np.nan
    restarts = np.zeros(n, dtype=bool)
    restarts[[250, 480]] = True
    params = ResponseParams(threshold={'a': 50.0, 'b': 50.0}, warmup=60, drift=2.0)
    mon = ResponseMonitor([ResponseChannel('a'), ResponseChannel('b')], params)
    online = {'a': [], 'b': []}
    for k in range(n):
        if restarts[k]:
            mon.restart(float(k))
        mon.update_statistics(float(k), {'a': stats['a'][k], 'b': stats['b'][k]})
        for name in online:
            online[name].append(mon.score[name])
    batch = cusum_scores(stats, restarts, params)
    for name in online:
        assert batch[name].tolist() == online[name]


def test_the_whole_record_cusum_is_the_recursion():
    """cusum's running-sum form equals S_k = max(0, S_{k-1} + |z_k| - drift) sample by
    sample, NaN samples leaving S as it was, over long records at several drifts."""
    from swift_fdi.core.residual import cusum

    rng = np.random.default_rng(3)
    z = rng.standard_t(3, 20_000) * 2.0
    z[rng.random(len(z)) < 0.05] = np.nan
    z[:300] = np.nan
    for drift in (0.5, 2.0, 4.0):
        s, want = 0.0, np.empty(len(z))
        for k, v in enumerate(np.abs(z)):
            if not np.isnan(v):
                s = max(0.0, s + v - drift)
            want[k] = s
        got = cusum(z, drift)
        assert np.allclose(got, want, rtol=0.0, atol=1e-9 * max(1.0, np.abs(want).max()))
        assert (got >= 0.0).all() and (got[:300] == 0.0).all()


def test_the_signed_cusum_is_the_recursion_and_leaves_its_input():
    """lindley (the one-sided form the ALFA energy study runs on a signed statistic) equals
    S_k = max(0, S_{k-1} + x_k) sample by sample, NaN samples leaving S as it was, and does not
    write into the array it is given."""
    from swift_fdi.core.residual import lindley

    rng = np.random.default_rng(4)
    x = rng.standard_t(3, 20_000) - 0.3
    x[rng.random(len(x)) < 0.05] = np.nan
    before = x.copy()
    s, want = 0.0, np.empty(len(x))
    for k, v in enumerate(x):
        if not np.isnan(v):
            s = max(0.0, s + v)
        want[k] = s
    got = lindley(x)
    assert np.allclose(got, want, rtol=0.0, atol=1e-9 * max(1.0, np.abs(want).max()))
    assert np.array_equal(x, before, equal_nan=True)
    # a negative drift of the input is what only the signed form sees: |x| would climb
    assert got.max() < lindley(np.abs(x)).max()
