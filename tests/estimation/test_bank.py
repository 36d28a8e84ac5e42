"""The effectiveness estimator's bank: its no-fault filter is the oracle's, it runs the same
sample by sample as over a whole flight, it finds, isolates and sizes faults it was not told
of, and it stays quiet without one. Development seeds (600-699), never scored."""

from __future__ import annotations

import math

import numpy as np
import pytest
from swift_fdi.estimation.bank import (
    TOTAL_LOSS_LOE,
    EffectivenessEstimator,
    alarm_threshold,
    hypotheses,
)
from swift_fdi.scorecard.oracle import Oracle
from swift_fdi.scorecard.protocol import Condition, FaultCell, FlightSpec
from swift_sim.airframe import SWIFT
from swift_sim.flight import simulate
from swift_sim.imu import SMALL_UAV_NOISE_STD

T_F = 50.0


def _flight(turbulence='light', cell=None, seed=640, airspeed_mps=15.0):
    spec = FlightSpec(0, Condition(turbulence, 'pilot', airspeed_mps), cell, seed, T_F, 1.0, 90.0)
    return simulate(spec.scenario())


def _estimator(turbulence='light', airspeed_mps=15.0, **choices):
    return EffectivenessEstimator.for_flight(
        airspeed_mps, turbulence, SMALL_UAV_NOISE_STD, 50.0, **choices
    )


def _first_alarm(est, f):
    g, _ = est.update(f.command, f.imu)
    a = est.assess(g, est.parameters, est.parameter_var)
    k = int(np.argmax(a.alarm)) if a.alarm.any() else None
    return g, a, k


def test_its_no_fault_filter_is_the_oracles():
    f = _flight()
    est = _estimator()
    _, (e0, gains, s_inv) = est.update(f.command, f.imu, record=True)
    o_e0, o_gains, o_s_inv = Oracle(est.model, SWIFT.limits()).run(f.command, f.imu)
    np.testing.assert_array_equal(e0, o_e0)
    np.testing.assert_array_equal(gains, o_gains)
    np.testing.assert_array_equal(s_inv, o_s_inv)


def test_sample_by_sample_is_the_whole_flight():
    f = _flight(cell=FaultCell('aileron', 'loe', 0.5))
    est = _estimator()
    whole, _ = est.update(f.command, f.imu)
    par, var = est.parameters, est.parameter_var
    est = _estimator()
    rows, par_rows, var_rows = [], [], []
    for k in range(len(f.imu)):
        rows.append(est.update(f.command[k], f.imu[k])[0][0])
        par_rows.append(est.parameters[0])
        var_rows.append(est.parameter_var[0])
    np.testing.assert_allclose(np.array(rows), whole, rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.array(par_rows), par, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.array(var_rows), var, rtol=0, atol=1e-15)


@pytest.mark.parametrize(
    ('turbulence', 'cell', 'within_s'),
    [
        ('moderate', FaultCell('elevator', 'loe', 0.35), 2.0),
        ('light', FaultCell('aileron', 'loe', 0.5), 15.0),
    ],
)
def test_finds_isolates_and_sizes_an_loe(turbulence, cell, within_s):
    f = _flight(turbulence, cell)
    est = _estimator(turbulence)
    g, a, k = _first_alarm(est, f)
    assert k is not None and T_F <= f.t_s[k] <= T_F + within_s
    lead = est.hyps[a.leader[k]]
    assert (lead.surface, lead.kind) == (cell.surface, 'loe')
    later = min(k + 250, len(g) - 1)  # 5 s after the detection
    assert abs(a.loe[later] - cell.level) <= 0.1
    eff = a.effectiveness[cell.surface][later]
    assert abs(eff - (1 - cell.level)) <= 0.1 and a.effectiveness_std[cell.surface][later] < 0.1
    other = 'aileron' if cell.surface == 'elevator' else 'elevator'
    assert a.effectiveness[other][later] > 0.99 and a.p_surface[cell.surface][later] > 0.99


@pytest.mark.parametrize(
    ('turbulence', 'level', 'seed', 'before'),
    [('none', 0.2, 660, 'bias'), ('light', 0.75, 661, 'loe')],
)
def test_sizes_an_loe_between_the_grid_points(turbulence, level, seed, before):
    """An elevator LOE of 20 % (between the grid's 10 and 30 %) or 75 % at 17 m/s, named and
    sized 5 s after the alarm by the naming set. Without it (the detecting set, each
    hypothesis at its grid value and re-started whenever its CUSUM reaches 0, names the kind)
    these are named a bias, or an LOE at a grid value at least 0.2 off (30 % or 50 % in our
    runs)."""
    from swift_fdi.estimation.bank import LOE_GRID

    cell = FaultCell('elevator', 'loe', level)
    f = _flight(turbulence, cell, seed=seed, airspeed_mps=17.0)
    page = {'free_floor': False, 'stuck_grace_s': None}  # the detecting set as it was then
    for choices in ({'identify': False, **page}, {}):
        est = _estimator(turbulence, 17.0, **choices)
        g, a, k = _first_alarm(est, f)
        assert k is not None and T_F <= f.t_s[k] <= T_F + 0.5
        later = min(k + 250, len(g) - 1)
        kind, loe = est.hyps[a.leader[later]].kind, float(a.loe[later])
        if choices:  # the detecting set: the kind wrong, or the size a grid value, far off
            assert kind == before
            assert (
                math.isnan(loe)
                if kind == 'bias'
                else (min(abs(loe - v) for v in LOE_GRID) < 0.01 and abs(loe - level) >= 0.2)
            ), loe
        else:
            assert kind == 'loe' and abs(loe - level) <= 0.05, (kind, loe)
    assert abs(a.effectiveness['elevator'][later] - (1 - level)) < 0.05


def test_names_a_stuck_surface_stuck():
    f = _flight(cell=FaultCell('elevator', 'stuck'))
    est = _estimator()
    _, a, k = _first_alarm(est, f)
    assert k is not None and T_F <= f.t_s[k] <= T_F + 1.0
    assert (est.hyps[a.leader[k]].surface, est.hyps[a.leader[k]].kind) == ('elevator', 'stuck')
    assert math.isnan(a.loe[k])


def test_finds_a_stuck_elevator_by_its_small_offset():
    """In calm air a stuck elevator stops a little off the command the controller then drives.
    Re-started at 0 (Page's CUSUM) the stuck hypothesis never learned that offset and waited
    for the next 3-2-1-1, at 65 s; kept 1 s at or below 0 it finds it seconds after the fault
    and names it stuck (development seed 643, 17 m/s; studies/estimator_stuck_offset.py)."""
    f = _flight('none', cell=FaultCell('elevator', 'stuck'), seed=643, airspeed_mps=17.0)
    found = {}
    for name, choices in (('shipped', {}), ('page', {'free_floor': False, 'stuck_grace_s': None})):
        est = _estimator('none', 17.0, **choices)
        _, a, k = _first_alarm(est, f)
        assert k is not None
        lead = est.hyps[a.leader[min(k + 250, len(f.t_s) - 1)]]  # 5 s after, as scored
        found[name] = (float(f.t_s[k]), lead.surface, lead.kind)
    t_alarm, surface, kind = found['shipped']
    assert T_F <= t_alarm <= T_F + 5.0 and (surface, kind) == ('elevator', 'stuck'), found
    assert found['page'][0] >= 65.0, found


def test_names_a_surface_left_without_authority_stuck():
    """A stuck aileron in calm air stops where it trims, at neutral: to the aircraft a total
    loss. The naming set's LOE then reaches the total loss and the estimator names it stuck;
    without that rule it named an LOE of 0.99-1.00 (every seed 640-651, the fault at 50 s, the
    alarm at the doublet 5 s later)."""
    f = _flight('none', cell=FaultCell('aileron', 'stuck'))
    named = {}
    for total_loss in (TOTAL_LOSS_LOE, math.inf):
        est = _estimator('none', total_loss_loe=total_loss)
        _, a, k = _first_alarm(est, f)
        assert k is not None and f.t_s[k] >= T_F
        later = min(k + 250, len(f.t_s) - 1)  # 5 s after the alarm, as the scorecard reads
        lead = est.hyps[a.leader[later]]
        named[total_loss] = (lead.surface, lead.kind, a.loe[later])
    assert named[TOTAL_LOSS_LOE][:2] == ('aileron', 'stuck'), named
    surface, kind, loe = named[math.inf]
    assert (surface, kind) == ('aileron', 'loe') and loe >= TOTAL_LOSS_LOE, named


@pytest.mark.parametrize('turbulence', ['none', 'moderate'])
def test_quiet_without_a_fault(turbulence):
    f = _flight(turbulence, seed=650)
    est = _estimator(turbulence)
    g, a, _ = _first_alarm(est, f)
    assert not a.alarm.any() and a.p_fault.max() < 0.5
    assert min(a.effectiveness['elevator'].min(), a.effectiveness['aileron'].min()) > 0.95


def test_threshold_is_the_budget_shared_by_the_hypotheses():
    n = len(hypotheses())
    assert alarm_threshold(n, 0.1, 50.0) == pytest.approx(math.log(n * 3600 * 50 / 0.1))
    # moderate turbulence has no checked threshold: Lorden's
    assert _estimator('moderate').threshold == pytest.approx(alarm_threshold(n, 0.1, 50.0))


def test_the_threshold_per_turbulence_level_is_the_checked_one_for_the_default_budget():
    """Calm and light air take the threshold their calibration flights checked (never above
    Lorden's); another budget, or a threshold asked for, is not overridden."""
    from swift_fdi.estimation.bank import CHECKED_THRESHOLD_NATS

    n = len(hypotheses())
    lorden = alarm_threshold(n, 0.1, 50.0)
    for level, h in CHECKED_THRESHOLD_NATS.items():
        assert _estimator(level).threshold == pytest.approx(min(h, lorden))
        assert _estimator(level).threshold < lorden
    assert _estimator('none', fa_budget_per_hour=0.01).threshold == pytest.approx(
        alarm_threshold(n, 0.01, 50.0)
    )
    assert _estimator('none', threshold_nats=30.0).threshold == 30.0


def test_the_compiled_assessment_is_the_numpy_one():
    """The node's per-sample reading (a numba kernel) against the posterior algebra written
    with numpy, on CUSUMs of every shape the bank meets and estimated parameters: the alarm
    and the posteriors from the detecting set, the kind and the LOE from the naming set."""
    est = _estimator()
    rng = np.random.default_rng(0)
    nh, nd = len(est.hyps), est.n_detect
    assert nh == 2 * nd and est.hyps[:nd] == est.hyps[nd:] == hypotheses()
    g = np.maximum(0.0, rng.normal(5.0, 15.0, (400, nh)))
    g[:50] = 0.0
    g[50:100] *= 30.0  # far past the threshold
    par = rng.uniform(0.0, 1.0, g.shape)
    pvar = rng.uniform(0.0, 0.01, g.shape)
    a = est.assess(g, par, pvar)
    log_odds = g[:, :nd] - est.threshold
    np.testing.assert_array_equal(a.margin_nats, log_odds.max(axis=1))
    top0 = np.maximum(log_odds.max(axis=1), 0.0)
    w = np.exp(log_odds - top0[:, None])
    total = np.exp(-top0) + w.sum(axis=1)
    np.testing.assert_allclose(a.p_fault, 1 - np.exp(-top0) / total, atol=1e-12)
    hs = est.hyps
    lead_surface = [hs[j].surface for j in log_odds.argmax(axis=1)]
    for s in est.surfaces:
        on = np.array([hs[j].surface == s for j in range(nd)])
        p_s = w[:, on].sum(axis=1) / total
        np.testing.assert_allclose(a.p_surface[s], p_s, atol=1e-12)
        # given a fault on the surface: its kinds' shares and its LOE from the naming set
        named = [j for j in range(nd, nh) if hs[j].surface == s]
        loe_n = [j for j in named if hs[j].kind == 'loe']
        stuck_n = [j for j in named if hs[j].kind == 'stuck']
        u = np.zeros(g.shape)
        u[:, named] = np.exp(g[:, named] - g[:, named].max(axis=1, keepdims=True))
        v = np.exp(g[:, loe_n] - g[:, loe_n].max(axis=1, keepdims=True))
        k = (v * par[:, loe_n]).sum(axis=1) / v.sum(axis=1)
        k2 = (v * (par[:, loe_n] ** 2 + pvar[:, loe_n])).sum(axis=1) / v.sum(axis=1)
        q_loe = u[:, loe_n].sum(axis=1) / u[:, named].sum(axis=1)
        q_stuck = u[:, stuck_n].sum(axis=1) / u[:, named].sum(axis=1)
        mean = 1 - p_s + p_s * (1 - q_stuck - q_loe * k)
        second = 1 - p_s + p_s * (1 - q_loe - q_stuck + q_loe * (1 - 2 * k + k2))
        np.testing.assert_allclose(a.effectiveness[s], mean, atol=1e-12)
        np.testing.assert_allclose(
            a.effectiveness_std[s] ** 2, np.maximum(second - mean**2, 0), atol=1e-12
        )
        # the leader: the naming set's best on the surface the detecting set leads on, its
        # best stuck one where that is an LOE estimated at the total loss or more
        here = np.array([ls == s for ls in lead_surface])
        best = np.array(named)[g[here][:, named].argmax(axis=1)]
        lost = np.array([hs[j].kind == 'loe' for j in best]) & (k[here] >= est.total_loss_loe)
        assert lost.any() and (~lost).any()
        best[lost] = np.array(stuck_n)[g[here][:, stuck_n].argmax(axis=1)][lost]
        np.testing.assert_array_equal(a.leader[here], best)
        lead_loe = here & np.array([hs[j].kind == 'loe' for j in a.leader])
        assert lead_loe.any()
        np.testing.assert_allclose(a.loe[lead_loe], k[lead_loe], atol=1e-12)
    assert np.isnan(a.loe[~np.array([hs[j].kind == 'loe' for j in a.leader])]).all()
    with pytest.raises(ValueError, match='parameters'):
        est.assess(g, par[:10], pvar[:10])


@pytest.mark.parametrize('cell', [FaultCell('elevator', 'stuck'), None])
def test_the_naming_set_never_moves_the_alarm(cell):
    """The naming set's sizes and re-starts do not reach the detecting set: its CUSUMs, and
    so every alarm and posterior, are those of the bank without a naming set, bit for bit."""
    f = _flight('moderate', cell, seed=662)
    named, alone = _estimator('moderate'), _estimator('moderate', identify=False)
    g, _ = named.update(f.command, f.imu)
    g_alone, _ = alone.update(f.command, f.imu)
    np.testing.assert_array_equal(g[:, : named.n_detect], g_alone)
    a = named.assess(g, named.parameters, named.parameter_var)
    b = alone.assess(g_alone, alone.parameters, alone.parameter_var)
    np.testing.assert_array_equal(a.alarm, b.alarm)
    np.testing.assert_array_equal(a.p_fault, b.p_fault)
    assert a.alarm.any() == (cell is not None)


def test_refuses_an_unknown_surface_and_bad_shapes():
    with pytest.raises(ValueError, match='flap'):
        hypotheses(('elevator', 'flap'))
    with pytest.raises(ValueError, match=r'\(n, 4\)'):
        _estimator().update(np.zeros((3, 3)), np.zeros((3, 6)))


def test_no_evidence_near_the_stall():
    """A development flight in moderate turbulence at 15 m/s (seed 602,027 of
    studies/estimator_choices.py) whose angle of attack reaches 14.7 degrees: evidence
    gathered where the lift curve has left its linear part, up to and past its peak, raises a
    false alarm; held there, none, and held only around those moments."""
    from swift_fdi.estimation.bank import lift_linear_limit_alpha_rad, lift_peak_alpha_rad
    from swift_sim.aerodynamics import lift_coefficient
    from swift_sim.airframe import SWIFT

    spec = FlightSpec(0, Condition('moderate', 'pilot', 15.0), None, 602027, 60.0, 1.0, 50.0)
    f = simulate(spec.scenario())
    alpha = np.arctan2(f.state[:, 5] - f.wind[:, 2], f.state[:, 3] - f.wind[:, 0])
    _, a, _ = _first_alarm(_estimator('moderate', stall_alpha_rad=math.inf), f)
    rises = np.flatnonzero(a.alarm & ~np.r_[False, a.alarm[:-1]])
    assert len(rises)  # each within 2 s after the aircraft was past the linear lift
    for k in rises:
        assert np.abs(alpha[max(k - 100, 0) : k + 1]).max() > lift_linear_limit_alpha_rad()
    est = _estimator('moderate')
    # where the lift is 1 % short of the linear lift: 9.7 degrees, the peak at 11.9
    x = est.stall_alpha_rad
    assert x == lift_linear_limit_alpha_rad() and math.degrees(lift_peak_alpha_rad()) > 11.8
    linear = SWIFT.C_L_0 + SWIFT.C_L_alpha * x
    assert lift_coefficient(x, SWIFT) == pytest.approx(0.99 * linear, rel=1e-6)
    assert math.degrees(x) == pytest.approx(9.7, abs=0.05)
    _, a, _ = _first_alarm(est, f)
    assert not a.alarm.any()
    # held (by the filter's own estimate of the angle of attack) where the aircraft was past
    # it (89 % of those samples here), and for 13 % of this flight in all
    past = np.abs(alpha) > est.stall_alpha_rad
    assert past.any() and est.stalled[past].mean() > 0.7
    assert est.stalled.mean() < 0.2
    with pytest.raises(ValueError, match='lift loss'):
        lift_linear_limit_alpha_rad(loss=0.0)
