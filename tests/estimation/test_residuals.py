"""The residual features: the no-fault filter's normalised innovations, the same on the node's
path (EstimatorMonitor sample by sample, then InnovationFilter) as in the offline replay, and
the shipped residual models find a fault from them. Development seeds (600-699), never
scored."""

from __future__ import annotations

import numpy as np
import pytest
from swift_fdi.core.posterior import SHIPPED_MODEL_DIRS
from swift_fdi.core.stream_filter import InnovationFilter, normalised_innovation
from swift_fdi.estimation.bank import EffectivenessEstimator
from swift_fdi.estimation.monitor import EstimatorMonitor
from swift_fdi.estimation.residuals import innovation_variances, normalised_innovations
from swift_fdi.offline.pipeline import run_offline
from swift_fdi.scorecard.campaign import _models
from swift_fdi.scorecard.protocol import Condition, FaultCell, FlightSpec
from swift_msgs_py.levels import ERROR
from swift_msgs_py.names import DIAG_EFFECTIVENESS
from swift_sim.flight import simulate
from swift_sim.imu import SMALL_UAV_NOISE_STD

T_F = 30.0


def _estimator():
    return EffectivenessEstimator.for_flight(15.0, 'light', SMALL_UAV_NOISE_STD, 50.0)


def test_normalised_innovations_are_each_channel_over_its_sd():
    rng = np.random.default_rng(7)
    a = rng.normal(size=(5, 6, 6))
    s = a @ a.transpose(0, 2, 1) + 6 * np.eye(6)  # innovation covariances
    nu = rng.normal(size=(5, 6))
    s_inv = np.linalg.inv(s)
    s_inv[3] = 0.0  # a row without a covariance
    nu[4, 2] = np.nan  # a row without an innovation
    z = normalised_innovations(nu, s_inv)
    want = nu / np.sqrt(np.diagonal(s, axis1=1, axis2=2))
    np.testing.assert_allclose(z[:3], want[:3], rtol=1e-12)
    assert np.isnan(z[3:]).all()
    np.testing.assert_allclose(innovation_variances(s_inv[:1])[0], np.diag(s[0]), rtol=1e-12)
    with pytest.raises(ValueError, match='5 innovations but 4 covariances'):
        normalised_innovations(nu, s_inv[:4])


def test_the_node_path_gives_the_replays_innovations_and_posteriors():
    spec = FlightSpec(
        0, Condition('light', 'pilot', 15.0), FaultCell('elevator', 'loe', 0.5), 662, T_F, 1.0,
        50.0,
    )  # fmt: skip
    f = simulate(spec.scenario())
    det, iso, _ = _models(str(SHIPPED_MODEL_DIRS['innovation']))
    assert det['elevator'].feature_set == iso.feature_set == 'innovation'
    # the effectiveness_estimator node, sample by sample, then the residual detector node's
    # input stage on what it publishes
    live, filt = EstimatorMonitor(_estimator()), InnovationFilter()
    n = len(f.t_s)
    z_live, p_live = np.full((n, 6), np.nan), np.full(n, np.nan)
    for k in range(n):
        live.update(float(f.t_s[k]), f.command[k], f.imu[k])
        if live.innovation is not None:
            z_live[k] = normalised_innovation(*live.innovation)
            row = filt.update(float(f.t_s[k]), *live.innovation)
            p_live[k] = det['elevator'].posterior.p1(row)
    r = run_offline(f.t_s, f.imu, det, iso, demand=(f.t_s, f.command), estimator=_estimator())
    z_off = r.estimator_trace['innovation_z']
    assert np.isfinite(z_live).all(axis=1).mean() > 0.9
    np.testing.assert_array_equal(np.isnan(z_live), np.isnan(z_off))
    np.testing.assert_allclose(z_live, z_off, rtol=0, atol=1e-9, equal_nan=True)
    np.testing.assert_allclose(r.p_fault['elevator'], p_live, rtol=0, atol=1e-9, equal_nan=True)
    # and the residual detector finds the fault, never before it
    alarm = r.level['elevator'] == ERROR
    assert alarm.any() and not alarm[f.t_s < T_F].any()
    assert f.t_s[np.argmax(alarm)] <= T_F + 3.0


def test_residual_models_need_the_estimator():
    spec = FlightSpec(0, Condition('none', 'pilot', 15.0), None, 663, T_F, 1.0, 20.0)
    f = simulate(spec.scenario())
    det, iso, _ = _models(str(SHIPPED_MODEL_DIRS['innovation']))
    with pytest.raises(ValueError, match="estimator's innovations"):
        run_offline(f.t_s, f.imu, det, iso)
    with pytest.raises(ValueError, match="estimator's innovations"):
        run_offline(f.t_s, f.imu, det, iso, demand=(f.t_s, f.command))


def test_a_second_graph_reusing_the_estimator_hears_what_a_fresh_one_would():
    """The scorecard's residual graph reuses the first graph's estimator (estimator_of):
    the same statuses, levels and posteriors as with an estimator of its own."""
    spec = FlightSpec(0, Condition('light', 'pilot', 15.0), FaultCell('aileron', 'loe', 0.5),
                      664, T_F, 1.0, T_F + 8.0)  # fmt: skip
    f = simulate(spec.scenario())
    imu_det, imu_iso, _ = _models(str(SHIPPED_MODEL_DIRS['imu']))
    det, iso, _ = _models(str(SHIPPED_MODEL_DIRS['innovation']))
    demand = (f.t_s, f.command)
    first = run_offline(
        f.t_s, f.imu, imu_det, imu_iso, demand=demand, estimator=_estimator(), latch=False,
        estimator_innovations=True,
    )  # fmt: skip
    fresh = run_offline(f.t_s, f.imu, det, iso, demand=demand, estimator=_estimator(), latch=False)
    reused = run_offline(f.t_s, f.imu, det, iso, demand=demand, latch=False, estimator_of=first)

    def key(r):
        return [
            (e.t_s, e.name, e.status.level, e.status.message, e.status.values) for e in r.events
        ]

    assert key(reused) == key(fresh)
    assert any(e.task == DIAG_EFFECTIVENESS for e in reused.events)
    for s in ('elevator', 'aileron'):
        np.testing.assert_array_equal(reused.p_fault[s], fresh.p_fault[s])
    for k in ('isolation', 'estimator', 'aileron'):
        np.testing.assert_array_equal(reused.level[k], fresh.level[k])
    # a replay of other samples, or one without the innovations, cannot lend its estimator
    with pytest.raises(ValueError, match='other samples'):
        run_offline(f.t_s[:-1], f.imu[:-1], det, iso, demand=demand, estimator_of=first)
    bare = run_offline(f.t_s, f.imu, imu_det, imu_iso, demand=demand, estimator=_estimator())
    with pytest.raises(ValueError, match='no innovations'):
        run_offline(f.t_s, f.imu, det, iso, demand=demand, estimator_of=bare)
