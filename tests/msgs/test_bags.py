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
