"""Bags, both ways: the split writer, offline replay (and its refusals), ALFA import."""

from __future__ import annotations

import json
from pathlib import Path
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from swift_fdi.alfa import flights as alfa
from swift_fdi.offline.bag_reader import BagError, read_imu
from swift_fdi.offline.replay import replay_bag, write_outputs
from swift_msgs_py.bags import TYPESTORE, BagWriter
from swift_msgs_py.levels import ERROR, STALE
from swift_msgs_py.names import DETECTOR_DIAG, DIAG_CONTROL_RESPONSE, DIAGNOSTICS_TOPIC, IMU_TOPIC

from swift_msgs_py import conversions as cv

BAGS = Path(__file__).resolve().parents[1] / 'bags'
SIL_ELEVATOR = BAGS / 'sil_elevator_loe50_closed_loop'
SIL_NOMINAL = BAGS / 'sil_nominal'
ALFA_ELEVATOR = BAGS / 'carbonZ_2018-09-11-14-41-51_elevator_failure'
BIN = Path(sys.executable).parent
T = TYPESTORE.types


def imu_cdr(t_ns: int, row_flu, frame: str = 'base_link') -> bytes:
    """A serialized Kilted Imu (FLU values as given)."""
    V3, z = T['geometry_msgs/msg/Vector3'], np.zeros(9)
    header = T['std_msgs/msg/Header'](
        T['builtin_interfaces/msg/Time'](t_ns // 10**9, t_ns % 10**9), frame
    )
    msg = T['sensor_msgs/msg/Imu'](
        header,
        T['geometry_msgs/msg/Quaternion'](0, 0, 0, 1),
        z,
        V3(*row_flu[3:]),
        z,
        V3(*row_flu[:3]),
        z,
    )
    return TYPESTORE.serialize_cdr(msg, 'sensor_msgs/msg/Imu')


def write_imu_bag(path: Path, t_s, rows=None, frame='base_link', storage='mcap', **kw) -> Path:
    rows = np.tile([0.5, 0.0, 9.8, 0.0, 0.0, 0.0], (len(t_s), 1)) if rows is None else rows
    with BagWriter(path, [IMU_TOPIC], storage, **kw) as w:
        for t, r in zip(t_s, rows, strict=True):
            w.write(IMU_TOPIC, int(round(t * 1e9)), imu_cdr(int(round(t * 1e9)), r, frame))
    return path


def swift_fdi(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(BIN / 'swift-fdi'), *map(str, args)], capture_output=True, text=True, timeout=120
    )


# --- the split writer ----------------------------------------------------------------------
@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_split_bag_lists_every_closed_piece_and_reads_as_one(tmp_path, storage):
    t = np.arange(250) * 0.02
    bag = write_imu_bag(tmp_path / 'b', t, storage=storage, split_duration_s=1.0)
    meta = (bag / 'metadata.yaml').read_text()
    ext = {'mcap': 'mcap', 'sqlite3': 'db3'}[storage]
    pieces = sorted(p.name for p in bag.glob(f'*.{ext}'))
    assert pieces == [f'b_{i}.{ext}' for i in range(5)]
    assert all(p in meta for p in pieces) and not (bag / '.open').exists()
    with AnyReader([bag], default_typestore=TYPESTORE) as r:
        stamps = [ts for _, ts, _ in r.messages()]
    assert stamps == [int(round(x * 1e9)) for x in t]
    stream = read_imu(bag)
    assert np.allclose(stream.t_s, t) and stream.rate_hz == pytest.approx(50.0)
    assert np.allclose(stream.imu_frd[0], [0.5, 0.0, -9.8, 0, 0, 0])  # FLU -> FRD


def test_split_by_size(tmp_path):
    bag = write_imu_bag(tmp_path / 'b', np.arange(100) * 0.02, split_size_bytes=10_000)
    assert len(list(bag.glob('*.mcap'))) > 2
    assert len(read_imu(bag)) == 100


def test_an_unfinished_piece_is_not_in_the_bag(tmp_path):
    """What a SIGKILL leaves: the closed pieces, listed; the open one outside the listing."""
    w = BagWriter(tmp_path / 'b', [IMU_TOPIC], split_duration_s=1.0)
    for i in range(120):  # pieces 0 and 1 closed, piece 2 open
        w.write(IMU_TOPIC, i * 20_000_000, imu_cdr(i * 20_000_000, np.zeros(6)))
    assert len(w.pieces) == 2
    assert len(read_imu(tmp_path / 'b')) == 100  # the writer was never closed


# --- replay --------------------------------------------------------------------------------
def live_transitions(bag: Path) -> dict[str, list[tuple[float, int]]]:
    """(stamp s, new level) of each monitor's level changes, from the recorded /diagnostics."""
    out: dict[str, list[tuple[float, int]]] = {}
    with AnyReader([bag], default_typestore=TYPESTORE) as r:
        conns = [c for c in r.connections if c.topic == DIAGNOSTICS_TOPIC]
        for c, _, raw in r.messages(connections=conns):
            msg = r.deserialize(raw, c.msgtype)
            t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            for st in msg.status:
                seen = out.setdefault(st.name, [])
                if not seen or seen[-1][1] != st.level:
                    seen.append((round(t, 6), int(st.level)))
    return out


def test_replay_reaches_the_live_nodes_decisions_on_the_recorded_flight():
    """The bag holds the SIL graph's /swift/imu and the /diagnostics its live nodes sent: the
    offline replay changes level at the same sample times as the live detectors."""
    rp = replay_bag(SIL_ELEVATOR, IMU_TOPIC)
    live = live_transitions(SIL_ELEVATOR)
    for surface in rp.result.detectors:
        changes = live[DETECTOR_DIAG[surface]]
        # the detector processes subscribed a few seconds into the flight (the simulator waits
        # for the filter and the recorder only) and worked off a backlog at first (a status
        # stamped by the clock said STALE while older samples were still queued): compare
        # from a second after the last start-up STALE on
        last_stale = max(i for i, (t, level) in enumerate(changes) if level == STALE and t < 60)
        start = changes[last_stale + 1][0] + 1.0
        lv = rp.result.level[surface]
        idx = np.flatnonzero(np.diff(lv)) + 1
        offline = [(round(rp.t_s[i], 6), int(lv[i])) for i in idx if rp.t_s[i] > start]
        assert [c for c in changes[last_stale + 1 :] if c[0] > start] == offline, surface
    assert len(live[DETECTOR_DIAG['elevator']]) > 5  # the fault raised (and the episode flickers)
    # the control-response monitor (its RLS models start when the node does, a few seconds
    # into the flight, so its state differs a little from the replay's): the same alarm
    first_live = next(t for t, level in live[DIAG_CONTROL_RESPONSE] if level == ERROR)
    assert rp.result.response.fault_detected_at_s == pytest.approx(first_live, abs=0.2)
    assert 120.0 < first_live < 121.0
    assert rp.result.detectors['elevator'].fault_detected_at_s == pytest.approx(122.86)
    assert rp.result.isolator.surface == 'elevator'


def test_replay_of_a_nominal_flight_raises_nothing():
    rp = replay_bag(SIL_NOMINAL)
    assert all(m.fault_detected_at_s is None for m in rp.result.detectors.values())


def test_replay_outputs(tmp_path):
    rp = replay_bag(SIL_ELEVATOR)
    paths = write_outputs(rp, tmp_path / 'out')
    header = paths['csv'].read_text().splitlines()[0].split(',')
    assert 'elevator_p_fault' in header and 'isolation_level' in header
    assert len(paths['csv'].read_text().splitlines()) == len(rp.t_s) + 1
    assert paths['plot'].stat().st_size > 10_000
    with AnyReader([paths['diagnostics_bag']], default_typestore=TYPESTORE) as r:
        levels = [
            s.level
            for c, _, raw in r.messages()
            for s in r.deserialize(raw, c.msgtype).status
            if s.name == DETECTOR_DIAG['elevator']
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
    flu = write_imu_bag(tmp_path / 'flu', t)
    frd = write_imu_bag(
        tmp_path / 'frd', t, np.tile([0.5, 0, -9.8, 0, 0, 0], (200, 1)), frame='base_link_frd'
    )
    assert np.allclose(read_imu(flu).imu_frd, read_imu(frd).imu_frd)
    other = write_imu_bag(tmp_path / 'imu_link', t, frame='imu_link')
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


def test_bad_bags_are_refused_in_one_line(tmp_path):
    for case, (path, extra, pattern) in _bad_bags(tmp_path).items():
        out = tmp_path / f'out_{case.replace(" ", "_")}'
        res = swift_fdi('replay', path, *extra, '--out', out)
        assert res.returncode == 2, (case, res.stdout, res.stderr)
        lines = res.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith('swift-fdi replay: error:'), (case, lines)
        assert re.search(pattern, lines[0]), (case, lines[0])
        assert not out.exists(), case  # nothing written that looks like a result


# --- ALFA ----------------------------------------------------------------------------------
def _alfa_folder(tmp: Path, name: str = 'carbonZ_test_elevator_failure') -> Path:
    """A three-topic ALFA flight in the dataset's CSV format (values from a real flight)."""
    d = tmp / name
    d.mkdir()
    imu_cols = ['%time', 'field.header.seq', 'field.header.stamp', 'field.header.frame_id']
    imu_cols += [f'field.{c}' for c in alfa._IMU_FIELDS]
    rows = []
    for i in range(30):
        t = 1536691595309188248 + i * 100_000_000
        vals = {c: 0.0 for c in alfa._IMU_FIELDS}
        vals.update(
            {
                'orientation_covariance0': -1.0,
                'angular_velocity.x': 0.49,
                'angular_velocity.y': 0.02,
                'linear_acceleration.z': 9.59,
            }
        )
        rows.append(
            [str(t + 2_000_000), str(3396 + i), str(t), 'base_link']
            + [repr(vals[c]) for c in alfa._IMU_FIELDS]
        )
    (d / f'{name}-mavros-imu-data_raw.csv').write_text(
        '\n'.join(','.join(r) for r in [imu_cols, *rows]) + '\n'
    )
    roll = [
        '%time,field.header.seq,field.header.stamp,field.header.frame_id,field.commanded,'
        'field.measured'
    ]
    for i in range(60):
        t = 1536691595360097048 + i * 50_000_000
        roll.append(f'{t + 700_000},{5170 + i},{t},NED,35.27,{6.19 + 0.1 * i:.2f}')
    (d / f'{name}-mavros-nav_info-roll.csv').write_text('\n'.join(roll) + '\n')
    (d / f'{name}-failure_status-elevator.csv').write_text(
        '%time,field.data\n1536691597309188248,1\n1536691597809188248,1\n'
    )
    (d / f'{name}-mavros-wind_estimation.csv').write_text('%time,field.x\n1,2\n')
    return d


def test_alfa_csv_to_bag_and_back(tmp_path):
    folder = _alfa_folder(tmp_path)
    flight = alfa.read_csv_flight(folder)
    assert flight.failures == {'elevator': pytest.approx(1536691597.309188248)}
    assert flight.skipped == [f'{folder.name}-mavros-wind_estimation.csv']
    roll = flight.topics['/mavros/nav_info/roll']
    assert roll.columns['commanded_rad'][0] == pytest.approx(np.radians(35.27))
    res = swift_fdi('import-alfa', folder, '--out', tmp_path / 'bags')
    assert res.returncode == 0, res.stderr
    assert 'Keipour' in res.stdout
    bag = tmp_path / 'bags' / folder.name
    back = alfa.load_flight(bag)
    for name, topic in flight.topics.items():
        other = back.topics[name]
        assert np.array_equal(topic.t_ns, other.t_ns) and np.array_equal(
            topic.stamp_ns, other.stamp_ns
        )
        for col, values in topic.columns.items():
            assert np.array_equal(values, other.columns[col]), (name, col)
    t, X = back.imu()
    assert np.allclose(X[0], [0, 0, -9.59, 0.49, -0.02, 0])  # FLU -> FRD
    stream = read_imu(bag, '/mavros/imu/data_raw')
    assert stream.rate_hz == pytest.approx(10.0) and stream.t_s[0] == pytest.approx(t[0])
    again = swift_fdi('import-alfa', folder, '--out', tmp_path / 'bags')
    assert again.returncode == 2 and 'exists' in again.stderr


@pytest.mark.parametrize(
    'damage, pattern',
    [
        (lambda p: p.write_text(p.read_text()[:-40]), r'imu-data_raw.csv:31: \d+ fields'),
        (
            lambda p: p.write_text(p.read_text().replace(',0.49,', ',abc,', 1)),
            r"imu-data_raw.csv:2: field.angular_velocity.x = 'abc' is not a number",
        ),
        (
            lambda p: p.write_text(p.read_text().replace('field.angular_velocity.x', 'w', 1)),
            r'imu-data_raw.csv:1: missing columns',
        ),
        (lambda p: p.unlink(), 'no .*mavros-imu-data_raw.csv'),
        (lambda p: p.write_text(p.read_text().splitlines()[0] + '\n'), 'no data rows'),
    ],
)
def test_alfa_bad_csv_is_refused_naming_file_and_line(tmp_path, damage, pattern):
    folder = _alfa_folder(tmp_path)
    damage(folder / f'{folder.name}-mavros-imu-data_raw.csv')
    res = swift_fdi('import-alfa', folder, '--out', tmp_path / 'bags')
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and re.search(pattern, lines[0]), lines
    assert not (tmp_path / 'bags' / folder.name).exists()


def test_shipped_alfa_flight():
    """The converted real flight in bags/: the elevator locks 117.88 s into the log."""
    flight = alfa.load_flight(ALFA_ELEVATOR)
    assert flight.failures['elevator'] - flight.start_s == pytest.approx(117.88, abs=0.01)
    assert len(flight.topics[alfa.IMU_RAW_TOPIC]) > 1200
    index = json.loads((BAGS / 'sample_bags.json').read_text())
    assert 'Keipour' in index[ALFA_ELEVATOR.name]['citation']


def test_bags_folder_stays_small():
    size = sum(p.stat().st_size for p in BAGS.rglob('*') if p.is_file())
    assert size < 15e6, f'bags/ holds {size / 1e6:.1f} MB'


# --- the offline path's batch kernels equal the nodes' one-sample ones -----------------------
def test_batch_filter_and_posterior_equal_the_online_ones():
    from swift_fdi.core.posterior import SHIPPED_MODEL_DIR, load_posterior
    from swift_fdi.core.stream_filter import StreamFilter
    from swift_fdi.offline.batch import stream_filter_batch

    rng = np.random.default_rng(3)
    t = np.cumsum(
        rng.choice([0.02, 0.02, 0.02, 0.7, -0.1], size=600, p=[0.5, 0.3, 0.18, 0.01, 0.01])
    )
    X = rng.normal(size=(600, 6)) * [1, 1, 2, 0.1, 0.1, 0.1] + [0, 0, -9.8, 0, 0, 0]
    online = StreamFilter()
    one = np.array([online.update(a, b) for a, b in zip(t, X, strict=True)])
    batch, resets = stream_filter_batch(t, X)
    assert np.allclose(batch, one, rtol=0, atol=1e-12) and resets == online.resets > 0
    for name in ('elevator', 'aileron', 'isolator'):
        post = load_posterior(SHIPPED_MODEL_DIR, name).posterior
        assert np.allclose(post.p1_batch(one), [post.p1(x) for x in one], rtol=0, atol=1e-10)
