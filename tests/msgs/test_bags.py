"""The split rosbag2 writer: every closed piece listed and readable; bags/ stays small."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from support import imu_cdr, write_imu_bag
from swift_fdi.offline.bag_reader import read_imu
from swift_msgs_py.bags import TYPESTORE, BagWriter
from swift_msgs_py.names import IMU_TOPIC

BAGS = Path(__file__).resolve().parents[2] / 'bags'


T = TYPESTORE.types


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
    assert np.allclose(stream.imu_frd.mean(axis=0), [0.5, 0, -9.8, 0, 0, 0], atol=0.02)  # FLU->FRD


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


def test_bags_folder_stays_small():
    size = sum(p.stat().st_size for p in BAGS.rglob('*') if p.is_file())
    assert size < 15e6, f'bags/ holds {size / 1e6:.1f} MB'


def test_the_pitot_is_recorded_as_a_graph_topic(tmp_path):
    """/swift/pitot is among the topics a recorder takes by default, and what the simulator
    publishes on it reads back from the bag as the same airspeed."""
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import FluidPressure
    from swift_fdi.nodes.bag_recorder_node import DEFAULT_TOPICS
    from swift_msgs_py.bags import graph_topics
    from swift_msgs_py.names import PITOT_TOPIC

    from swift_msgs_py import conversions as cv

    assert PITOT_TOPIC in DEFAULT_TOPICS
    speeds_mps = [15.0, 16.5, -0.5]  # the last: the air from behind
    with BagWriter(tmp_path / 'b', graph_topics([PITOT_TOPIC])) as w:
        for i, u in enumerate(speeds_mps):
            msg = cv.pitot(0.02 * i, u, 1.225)
            w.write(PITOT_TOPIC, 20_000_000 * i, serialize_message(msg))
    with AnyReader([tmp_path / 'b'], default_typestore=TYPESTORE) as r:
        (conn,) = r.connections
        assert conn.msgtype == 'sensor_msgs/msg/FluidPressure'
        raw = [data for _, _, data in r.messages()]
    back = [cv.pitot_to_airspeed(deserialize_message(d, FluidPressure), 1.225) for d in raw]
    assert [t for t, _ in back] == pytest.approx([0.0, 0.02, 0.04])
    assert [u for _, u in back] == pytest.approx(speeds_mps)
