"""swift-fdi replay: the live decisions reached offline, its outputs, its refusals."""

from __future__ import annotations

from pathlib import Path
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from support import imu_cdr, live_transitions, write_imu_bag
from swift_fdi.offline.bag_reader import BagError, read_imu
from swift_fdi.offline.replay import replay_bag, write_outputs
from swift_msgs_py.bags import TYPESTORE, BagWriter
from swift_msgs_py.levels import ERROR, STALE
from swift_msgs_py.names import (
    DETECTOR_DIAG,
    DIAG_CONTROL_RESPONSE,
    DIAGNOSTICS_TOPIC,
    IMU_TOPIC,
    status_task,
)

from swift_msgs_py import conversions as cv

BAGS = Path(__file__).resolve().parents[2] / 'bags'


SIL_ELEVATOR = BAGS / 'sil_elevator_loe50_closed_loop'


SIL_NOMINAL = BAGS / 'sil_nominal'


BIN = Path(sys.executable).parent


T = TYPESTORE.types


def swift_fdi(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(BIN / 'swift-fdi'), *map(str, args)], capture_output=True, text=True, timeout=120
    )


def _bad_bags(tmp: Path) -> dict[str, tuple[Path, list[str], str]]:
    t = np.arange(100) * 0.02
    good = write_imu_bag(tmp / 'good', t)
    truncated = tmp / 'truncated'
    shutil.copytree(good, truncated)
    (piece,) = truncated.glob('*.mcap')
    piece.write_bytes(piece.read_bytes()[: piece.stat().st_size // 2])
    empty = tmp / 'empty'
    BagWriter(empty, [IMU_TOPIC]).close()
    diag = tmp / 'diag'
    with BagWriter(diag, [DIAGNOSTICS_TOPIC]) as w:
        from rclpy.serialization import serialize_message

        w.write(DIAGNOSTICS_TOPIC, 0, serialize_message(cv.status_array(0, 'x', 'y', 0, '', {})))
    back = tmp / 'back'
    with BagWriter(back, [IMU_TOPIC]) as w:  # received in order, stamped out of order
        for i, stamp_ms in enumerate([0, 20, 40, 30, 60]):
            w.write(IMU_TOPIC, i * 20_000_000, imu_cdr(stamp_ms * 1_000_000, np.zeros(6)))
    no_meta = tmp / 'no_meta'
    shutil.copytree(good, no_meta)
    (no_meta / 'metadata.yaml').unlink()
    garbage = tmp / 'garbage.bag'
    garbage.write_bytes(b'not a bag at all')
    return {
        'missing': (tmp / 'nope', [], 'no such bag'),
        'truncated': (truncated, [], 'truncated|damaged|not a readable'),
        'empty': (empty, [], 'has no messages'),
        'no imu topic': (diag, [], 'no sensor_msgs/msg/Imu topic; topics: /diagnostics'),
        'wrong type': (diag, ['--topic', DIAGNOSTICS_TOPIC], 'is a diagnostic_msgs'),
        'unknown topic': (good, ['--topic', '/nope'], 'no topic /nope'),
        'stamps back': (back, [], 'stamps do not increase at message 3'),
        'no metadata': (no_meta, [], 'no metadata.yaml'),
        'garbage': (garbage, [], 'not a readable bag'),
    }


def test_replay_reaches_the_live_nodes_decisions_on_the_recorded_flight():
    """The bag holds the SIL graph's /swift/imu and the /diagnostics its live nodes sent: the
    offline replay changes level at the same sample times as the live detectors. (The bag's
    nodes latch their alarms, the nodes' default: the replay runs with the latch on too; the
    flight was calm, which the SIL tells its monitors, so the replay expects calm air too.)"""
    rp = replay_bag(SIL_ELEVATOR, IMU_TOPIC, latch=True, turbulence='none')
    live = live_transitions(SIL_ELEVATOR)
    for surface in rp.result.detectors:
        changes = live[DETECTOR_DIAG[surface]]
        # the detector processes subscribed a few seconds into the flight (the simulator waits
        # for the filter and the recorder only) and may work off a backlog at first (a status
        # stamped by the clock said STALE while older samples were still queued): compare
        # from a second after the last start-up STALE, if any, on
        stale = [i for i, (t, level) in enumerate(changes) if level == STALE and t < 60]
        first = stale[-1] + 1 if stale else 0
        start = changes[first][0] + 1.0
        lv = rp.result.level[surface]
        idx = np.flatnonzero(np.diff(lv)) + 1
        offline = [(round(rp.t_s[i], 6), int(lv[i])) for i in idx if rp.t_s[i] > start]
        assert [c for c in changes[first:] if c[0] > start] == offline, surface
    assert ERROR in {level for _, level in live[DETECTOR_DIAG['elevator']]}  # the fault raised
    # the control-response monitor (its RLS models start when the node does, a few seconds
    # into the flight, so its state differs a little from the replay's): the same alarm
    first_live = next(t for t, level in live[DIAG_CONTROL_RESPONSE] if level == ERROR)
    assert rp.result.response.fault_detected_at_s == pytest.approx(first_live, abs=0.2)
    assert 120.0 < first_live < 122.0  # its calm-air thresholds are the budget's (2026-12-21)
    # the elevator SVM: its first alarm where the live detector's was, after the fault at 120 s
    # (10.72 s after it with its calm-air rule from the budget, 0.7 for 35 samples, since
    # 2026-12-22; 7.82 s with the paper's 25)
    first_svm = next(t for t, level in live[DETECTOR_DIAG['elevator']] if level == ERROR)
    assert 120.0 < first_svm < 132.0
    assert rp.result.detectors['elevator'].fault_detected_at_s == pytest.approx(first_svm)
    assert rp.result.isolator.surface == 'elevator'
    # the bag has the demands, so the effectiveness estimator ran: the elevator, an LOE near
    # the injected 50 %, within a second of the fault at 120 s
    est = rp.result.estimator
    assert est is not None and 120.0 <= est.fault_detected_at_s <= 121.0
    assert est.leader()[:2] == ('elevator', 'loe') and abs(est.leader()[2] - 0.5) <= 0.1
    assert any('effectiveness' in line and 'fault detected' in line for line in rp.summary_lines())


def test_with_the_latch_a_fault_is_one_alarm_to_the_end_of_the_flight():
    """The recorded elevator LOE flickers in an unlatched detector; with the nodes' default
    latch, every monitor that confirms it stays ERROR from then on."""
    rp = replay_bag(SIL_ELEVATOR, turbulence='none')  # a calm flight, as the SIL told its nodes
    live = live_transitions(SIL_ELEVATOR)
    unlatched = replay_bag(SIL_ELEVATOR, latch=False, turbulence='none').result.detectors[
        'elevator'
    ]
    assert unlatched.alarms > 1
    r = rp.result
    monitors = [*r.detectors.items(), ('control_response', r.response), ('estimator', r.estimator)]
    for name, mon in monitors:
        if mon.fault_detected_at_s is None:
            continue
        lv = r.level[name]
        after = lv[(rp.t_s >= mon.fault_detected_at_s) & (lv >= 0)]
        assert (after == ERROR).all() and mon.alarms == 1, name
    # the latch keeps the alarm, it does not move it: the unlatched detector's first, and the
    # live (latched) node's
    first_svm = next(t for t, level in live[DETECTOR_DIAG['elevator']] if level == ERROR)
    assert unlatched.fault_detected_at_s == pytest.approx(first_svm)
    assert r.detectors['elevator'].fault_detected_at_s == pytest.approx(first_svm)


def test_replay_of_a_nominal_flight_raises_nothing():
    rp = replay_bag(SIL_NOMINAL)
    assert all(m.fault_detected_at_s is None for m in rp.result.detectors.values())
    if rp.result.estimator is not None:
        assert rp.result.estimator.fault_detected_at_s is None


def test_replay_outputs(tmp_path):
    rp = replay_bag(SIL_ELEVATOR, turbulence='none')
    paths = write_outputs(rp, tmp_path / 'out')
    header = paths['csv'].read_text().splitlines()[0].split(',')
    assert 'elevator_p_fault' in header and 'isolation_level' in header
    assert {'estimator_level', 'effectiveness_elevator', 'effectiveness_std_aileron'} <= set(
        header
    )
    assert len(paths['csv'].read_text().splitlines()) == len(rp.t_s) + 1
    assert paths['plot'].stat().st_size > 10_000
    with AnyReader([paths['diagnostics_bag']], default_typestore=TYPESTORE) as r:
        levels = [
            s.level
            for c, _, raw in r.messages()
            for s in r.deserialize(raw, c.msgtype).status
            if status_task(s.name) == DETECTOR_DIAG['elevator']
        ]
    assert ERROR in levels and levels[0] != ERROR
    with pytest.raises(ValueError, match='not empty'):
        write_outputs(rp, tmp_path / 'out')


def test_replay_marks_a_gap_longer_than_stale_after(tmp_path):
    t = np.concatenate([np.arange(100) * 0.02, 5.0 + np.arange(100) * 0.02])
    rp = replay_bag(write_imu_bag(tmp_path / 'b', t))
    stale = [e for e in rp.result.events if e.status.level == STALE]
    assert stale and stale[0].t_s == pytest.approx(1.98 + 1.0)


def test_a_stream_of_nan_samples_is_refused_in_one_line(tmp_path):
    bag = write_imu_bag(tmp_path / 'nan', np.arange(100) * 0.02, np.full((100, 6), np.nan))
    res = swift_fdi('replay', bag)
    assert res.returncode == 2 and 'none of the 100 IMU samples is finite' in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1


def test_frames_and_rates(tmp_path):
    t = np.arange(200) * 0.02
    still = np.tile([0.5, 0, 9.8, 0, 0, 0], (200, 1))
    flu = write_imu_bag(tmp_path / 'flu', t, still)
    frd = write_imu_bag(
        tmp_path / 'frd', t, np.tile([0.5, 0, -9.8, 0, 0, 0], (200, 1)), frame='base_link_frd'
    )
    assert np.allclose(read_imu(flu).imu_frd, read_imu(frd).imu_frd)
    other = write_imu_bag(tmp_path / 'imu_link', t, still, frame='imu_link')
    with pytest.raises(BagError, match="frame_id 'imu_link'.*--frame"):
        read_imu(other)
    assert np.allclose(read_imu(other, frame='flu').imu_frd, read_imu(flu).imu_frd)
    slow = write_imu_bag(tmp_path / 'slow', np.arange(50) * 0.1)
    with pytest.raises(BagError, match='10 Hz.*50 Hz.*--resample'):
        replay_bag(slow)
    rp = replay_bag(slow, resample=True)
    assert rp.resampled_from_hz == pytest.approx(10.0)
    assert np.allclose(np.diff(rp.t_s), 0.02) and len(rp.t_s) == 246


def test_ros1_bag(tmp_path):
    from rosbags.rosbag1 import Writer

    ts = get_typestore(Stores.ROS1_NOETIC)
    R, V3 = ts.types, ts.types['geometry_msgs/msg/Vector3']
    path = tmp_path / 'flight.bag'
    with Writer(path) as w:
        conn = w.add_connection('/imu/data', 'sensor_msgs/msg/Imu', typestore=ts)
        for i in range(100):
            t_ns = 10**9 + i * 20_000_000
            stamp = R['builtin_interfaces/msg/Time'](t_ns // 10**9, t_ns % 10**9)
            msg = R['sensor_msgs/msg/Imu'](
                R['std_msgs/msg/Header'](i, stamp, 'base_link'),
                R['geometry_msgs/msg/Quaternion'](0, 0, 0, 1),
                np.zeros(9),
                V3(0.1, 0, 0),
                np.zeros(9),
                V3(0, 0, 9.8),
                np.zeros(9),
            )
            w.write(conn, t_ns, ts.serialize_ros1(msg, 'sensor_msgs/msg/Imu'))
    stream = read_imu(path)
    assert stream.topic == '/imu/data' and len(stream) == 100
    assert np.allclose(stream.imu_frd[0], [0, 0, -9.8, 0.1, 0, 0])
    assert len(replay_bag(path).t_s) == 100


def test_bad_bags_are_refused_in_one_line(tmp_path, capsys):
    """Each bad bag through the command's entry point, in this process (a process each cost
    2-3 s of imports per case); the installed executable once, for its exit code."""
    from swift_fdi.cli import main

    cases = _bad_bags(tmp_path)
    for case, (path, extra, pattern) in cases.items():
        out = tmp_path / f'out_{case.replace(" ", "_")}'
        rc = main(['replay', str(path), *extra, '--out', str(out)])
        res = capsys.readouterr()
        assert rc == 2, (case, res.out, res.err)
        lines = res.err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith('swift-fdi replay: error:'), (case, lines)
        assert re.search(pattern, lines[0]), (case, lines[0])
        assert not out.exists(), case  # nothing written that looks like a result
    path, extra, pattern = cases['truncated']
    res = swift_fdi('replay', path, *extra, '--out', tmp_path / 'out_process')
    assert res.returncode == 2 and re.search(pattern, res.stderr), res.stderr
    assert len(res.stderr.strip().splitlines()) == 1


def test_plots_break_their_lines_at_the_recordings_gaps(tmp_path):
    from swift_fdi.offline.replay import break_at_gaps, plot_replay

    t = np.r_[np.arange(100) * 0.02, 5.0 + np.arange(100) * 0.02]  # 3 s without samples
    y = np.arange(200.0)
    tt, yy, gaps = break_at_gaps(t, y)
    assert gaps == [(pytest.approx(1.98), 5.0)] and len(tt) == len(yy) == 201
    assert np.isnan(yy[100]) and 1.98 < tt[100] < 5.0 and np.array_equal(yy[101:], y[100:])
    assert break_at_gaps(t[:100], y[:100])[2] == []  # no gap, nothing inserted
    rp = replay_bag(write_imu_bag(tmp_path / 'b', t))
    assert plot_replay(rp, tmp_path / 'r.png').stat().st_size > 10_000
