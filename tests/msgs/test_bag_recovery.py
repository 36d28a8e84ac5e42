"""The open piece's journal: what a killed writer left open is rebuilt by recover_bag, once,
and nothing else in the bag changes."""

from __future__ import annotations

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from support import imu_cdr
from swift_fdi.offline.bag_reader import read_imu
from swift_msgs_py.bags import OPEN_DIR, TYPESTORE, BagWriter, recover_bag
from swift_msgs_py.journal import SUFFIX, read_journal
from swift_msgs_py.names import DIAGNOSTICS_TOPIC, IMU_TOPIC

NS = 20_000_000  # 50 Hz


def _killed_writer(path, n: int, storage: str = 'mcap') -> BagWriter:
    """A writer given ``n`` IMU samples and never closed (what SIGKILL leaves)."""
    w = BagWriter(path, [IMU_TOPIC, DIAGNOSTICS_TOPIC], storage, split_duration_s=1.0)
    for i in range(n):
        w.write(IMU_TOPIC, i * NS, imu_cdr(i * NS, np.full(6, 0.01 * i)))
    w.flush()
    return w


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_recover_rebuilds_the_open_piece_from_its_journal(tmp_path, storage):
    bag = tmp_path / 'b'
    _killed_writer(bag, 130, storage)  # pieces 0, 1 closed; 2 open with 30 samples
    assert len(read_imu(bag)) == 100
    (journal,) = (bag / OPEN_DIR).glob(f'*{SUFFIX}')  # the closed pieces' journals are gone
    header, records, cut = read_journal(journal)
    assert header['piece'] == 'b_2' and len(records) == 30 and not cut
    (got,) = recover_bag(bag)
    assert got.messages == 30 and got.span_s == pytest.approx(29 * 0.02) and not got.cut_short
    assert not (bag / OPEN_DIR).exists()
    stream = read_imu(bag)
    assert np.allclose(stream.t_s, np.arange(130) * 0.02)
    with AnyReader([bag], default_typestore=TYPESTORE) as r:
        assert r.message_count == 130 == sum(1 for _ in r.messages())
        assert {c.topic for c in r.connections} == {IMU_TOPIC, DIAGNOSTICS_TOPIC}
    assert recover_bag(bag) == []  # nothing left to recover


def test_replay_says_what_the_recording_says_of_itself(tmp_path):
    """A killed recorder's bag: its open piece named with the command that adds it; the gaps
    the recorder counted, named with what the monitors do there."""
    bag = tmp_path / 'b'
    w = _killed_writer(bag, 130)
    w.custom_data['swift.gaps'] = '{"/swift/imu": [2, 11, 0.22]}'
    w._close_piece()  # (the listing with the recorder's count, as at a split)
    w._open_piece()
    notes = read_imu(bag).notes
    assert any('swift-fdi recover-bag' in n for n in notes), notes
    assert any('missed 11 samples of /swift/imu in 2 gaps' in n for n in notes), notes
    recover_bag(bag)
    assert not any('recover-bag' in n for n in read_imu(bag).notes)


def test_a_record_cut_short_is_left_out_and_said(tmp_path):
    bag = tmp_path / 'b'
    _killed_writer(bag, 60)
    (journal,) = (bag / OPEN_DIR).glob(f'*{SUFFIX}')
    blob = journal.read_bytes()
    journal.write_bytes(blob[:-7])  # the kill came in the middle of the last record
    (got,) = recover_bag(bag)
    assert got.messages == 9 and got.cut_short
    assert len(read_imu(bag)) == 59


def test_a_kill_before_any_piece_closed_still_recovers(tmp_path):
    bag = tmp_path / 'b'
    _killed_writer(bag, 20)
    assert not (bag / 'metadata.yaml').exists()
    (got,) = recover_bag(bag)
    assert got.messages == 20 and len(read_imu(bag)) == 20


def test_a_closed_bag_and_bad_input(tmp_path):
    bag = tmp_path / 'b'
    w = _killed_writer(bag, 60)
    w.close()
    before = sorted((p.name, p.stat().st_size) for p in bag.iterdir())
    assert recover_bag(bag) == []
    assert sorted((p.name, p.stat().st_size) for p in bag.iterdir()) == before
    with pytest.raises(ValueError, match='not a bag folder'):
        recover_bag(tmp_path / 'nothing')
    (tmp_path / 'empty').mkdir()
    with pytest.raises(ValueError, match='not a bag folder'):
        recover_bag(tmp_path / 'empty')
    # a corrupt journal: refused by name, the bag unchanged
    bag2 = tmp_path / 'c'
    _killed_writer(bag2, 60)
    (journal,) = (bag2 / OPEN_DIR).glob(f'*{SUFFIX}')
    journal.write_bytes(b'garbage')
    meta = (bag2 / 'metadata.yaml').read_text()
    with pytest.raises(ValueError, match='not a bag journal'):
        recover_bag(bag2)
    assert (bag2 / 'metadata.yaml').read_text() == meta and journal.exists()
