"""The estimator as a monitor: the record path (one bank call per stretch) decides as the
sample-by-sample path the node runs; gaps restart it, a wrong spacing and a missing demand
are refused with a WARN, never an alarm; the offline graph runs it and its isolator names
what it found. Development seeds (600-699), never scored."""

from __future__ import annotations

import numpy as np
import pytest
from swift_fdi.core.posterior import SHIPPED_MODEL_DIR
from swift_fdi.estimation.bank import EffectivenessEstimator
from swift_fdi.estimation.monitor import NO_DEMAND, EstimatorMonitor
from swift_fdi.estimation.residuals import innovation_variances
from swift_fdi.offline.pipeline import run_offline
from swift_fdi.scorecard.campaign import _models
from swift_fdi.scorecard.oracle import Oracle
from swift_fdi.scorecard.protocol import Condition, FaultCell, FlightSpec
from swift_msgs_py.levels import ERROR, OK, WARN
from swift_msgs_py.names import DIAG_EFFECTIVENESS, DIAG_ISOLATION
from swift_sim.airframe import SWIFT
from swift_sim.flight import simulate
from swift_sim.imu import SMALL_UAV_NOISE_STD


def _flight(cell=None, seed=660, t_f=30.0, duration_s=50.0):
    spec = FlightSpec(0, Condition('light', 'pilot', 15.0), cell, seed, t_f, 1.0, duration_s)
    return simulate(spec.scenario())


def _estimator():
    return EffectivenessEstimator.for_flight(15.0, 'light', SMALL_UAV_NOISE_STD, 50.0)


def _monitor():
    return EstimatorMonitor(_estimator())


def test_the_record_path_decides_as_the_sample_path():
    f = _flight(FaultCell('elevator', 'loe', 0.5))
    t, d, y = f.t_s.copy(), f.command.copy(), f.imu.copy()
    t[1000:] += 2.0  # a gap: the bank starts again
    t[600] = t[599] + 0.03  # a spacing the model does not step at
    d[700] = np.nan  # a sample without its demand
    keep = np.ones(len(t), dtype=bool)
    keep[[800, 900, 901, 902]] = False  # samples that never came
    t, d, y = t[keep], d[keep], y[keep]
    live, rec = _monitor(), _monitor()
    a, live_innovations = [], []
    for tk, dk, yk in zip(t, d, y, strict=True):
        a.append((live.update(tk, dk, yk), live.level, live.message))
        live_innovations.append(live.innovation)
    b, rec_innovations = [], []
    for c, _, m in rec.run(t, d, y, record=True):
        b.append((c, rec.level, rec.message))
        e0, _, s_inv = rec.recorded[-1] if m >= 0 else (None, None, None)
        rec_innovations.append(
            None if m < 0 else (e0[m], innovation_variances(s_inv[m : m + 1])[0])
        )
    assert a == b
    # the innovation the node publishes is the record's, to the bit, wherever it has one
    published = [k for k, inn in enumerate(live_innovations) if inn is not None]
    assert len(published) > 0.9 * len(t)
    for k in published:
        assert np.array_equal(live_innovations[k][0], rec_innovations[k][0])
        assert np.array_equal(live_innovations[k][1], rec_innovations[k][1])
    # 600 is off the spacing (refused: 601 comes after a hole of one sample), 700 has no
    # demand (a hole), 800 and 900-902 never came
    assert live.restarts == rec.restarts == 1 and live.rejected == rec.rejected == 2
    assert live.missing == rec.missing == 1 + 1 + 3
    levels = [lv for _, lv, _ in a]
    assert levels[600] == WARN and 'spacing' in a[600][2]
    assert levels[601] == WARN and '1 sample(s) missing' in a[601][2]
    assert levels[700] == WARN and NO_DEMAND in a[700][2]
    assert levels[800] == WARN and '1 sample(s) missing' in a[800][2]
    assert levels[899] == WARN and '3 sample(s) missing' in a[899][2]
    assert levels[1000] == WARN and 'gap' in a[1000][2]  # restarted: says so, no alarm
    assert ERROR not in levels[:1500] and ERROR in levels[1500:]  # the fault at 30 s + 2 s


def _holed(f, burst: int, seed: int):
    """The flight's samples with 40 holes of ``burst`` samples (what a loaded machine's
    transport loses): the kept rows."""
    rng = np.random.default_rng(seed)
    keep = np.ones(len(f.t_s), dtype=bool)
    for s in rng.choice(np.arange(200, len(f.t_s) - 20), 40, replace=False):
        keep[s : s + burst] = False
    return keep


def test_holes_in_the_stream_are_no_evidence_and_lose_none():
    """Samples that never came or came without their demand: the bank is predicted through
    them. Stepping from the older state instead raised 2 false alarms in this nominal flight
    (development seed 601, 40 holes of 5 samples); evidence of a real fault carries across
    the holes, the alarm as soon as without them (seed 604: 0.30 s after the fault)."""
    f = _flight(None, seed=601, t_f=30.0, duration_s=120.0)
    keep = _holed(f, 5, 601)
    no_demand = f.command.copy()
    no_demand[~keep] = np.nan
    for t, d, y in ((f.t_s[keep], f.command[keep], f.imu[keep]), (f.t_s, no_demand, f.imu)):
        mon = EstimatorMonitor(_estimator(), latch=False)
        levels = [lv for _ in mon.run(t, d, y) for lv in (mon.level,)]
        assert mon.alarms == 0 and ERROR not in levels, mon.status()
        assert mon.missing + mon.rejected == (~keep).sum() and mon.restarts == 0
    f = _flight(FaultCell('aileron', 'loe', 0.3), seed=604, t_f=30.0, duration_s=40.0)
    keep = _holed(f, 5, 604)
    delays = []
    for k in (np.ones(len(f.t_s), dtype=bool), keep):
        mon = EstimatorMonitor(_estimator(), latch=False)
        for _ in mon.run(f.t_s[k], f.command[k], f.imu[k]):
            pass
        delays.append(mon.fault_detected_at_s - 30.0)
    assert 0.0 < delays[1] <= delays[0] + 0.1, delays


def test_near_the_stall_it_says_so_and_raises_nothing():
    """Development seed 602,027 (moderate turbulence, 15 m/s): where the angle of attack is
    near the stall (the lift curve off its linear part) the monitor says WARN and why, counts
    those samples, and raises no alarm (tests/estimation/test_bank.py has the alarm it raised
    before)."""
    spec = FlightSpec(0, Condition('moderate', 'pilot', 15.0), None, 602027, 60.0, 1.0, 50.0)
    f = simulate(spec.scenario())
    est = EffectivenessEstimator.for_flight(15.0, 'moderate', SMALL_UAV_NOISE_STD, 50.0)
    mon = EstimatorMonitor(est, latch=False)
    seen = [(mon.level, mon.message) for _ in mon.run(f.t_s, f.command, f.imu)]
    stall = [m for lv, m in seen if lv == WARN and 'stall' in m]
    assert ERROR not in {lv for lv, _ in seen} and mon.alarms == 0
    assert len(stall) == mon.stall_samples == int(mon.status().values['stall_samples']) > 0


def test_offline_graph_runs_it_and_the_isolator_names_its_finding():
    f = _flight(FaultCell('aileron', 'loe', 0.5), seed=661)
    det, iso, params = _models(str(SHIPPED_MODEL_DIR))
    est = _estimator()
    r = run_offline(
        f.t_s,
        f.imu,
        det,
        iso,
        demand=(f.t_s, f.command),
        response_params=params,
        estimator=est,
        record_no_fault_run=True,
    )
    # one stretch over the whole flight: its no-fault filter run is the oracle's, kept
    e0, gains, _ = r.estimator_trace['no_fault_run']
    o_e0, o_gains, _ = Oracle(est.model, SWIFT.limits()).run(f.command, f.imu)
    np.testing.assert_array_equal(e0, o_e0)
    np.testing.assert_array_equal(gains, o_gains)
    ev = [e for e in r.events if e.task == DIAG_EFFECTIVENESS]
    first = next(e for e in ev if e.status.level == ERROR)
    assert 30.0 <= first.t_s <= 45.0 and first.status.values['isolated_surface'] == 'aileron'
    assert all(e.status.level == OK for e in ev if e.t_s < 29.0)
    named = [
        e.status.values for e in r.events if e.task == DIAG_ISOLATION and e.status.level == ERROR
    ]
    assert named and named[-1]['isolated_by'] == 'estimator'
    assert named[-1]['isolated_surface'] == 'aileron' and named[-1]['fault_kind'] == 'loe'
    assert abs(float(named[-1]['loe_estimate']) - 0.5) <= 0.1
    assert 'estimator' in named[-1]['reported_by']


def test_it_needs_the_demands():
    f = _flight()
    det, iso, _ = _models(str(SHIPPED_MODEL_DIR))
    est = _estimator()
    with pytest.raises(ValueError, match='demands'):
        run_offline(f.t_s, f.imu, det, iso, estimator=est)
