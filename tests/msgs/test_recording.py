"""Recording that keeps up (swift_msgs_py/recording.py): what a recorder counts of a stream it
could not have received whole (gaps in the header stamps, read from the serialized message in
place), and a writer that fails: it says why, counts what it could not write, and leaves the
pieces it closed readable."""

from __future__ import annotations

import shutil
import time

import numpy as np
from support import imu_cdr
from swift_msgs_py.bags import BagWriter, read_metadata
from swift_msgs_py.recording import GapCounter, QueuedWriter, header_stamp_ns

IMU = '/swift/imu'


def test_header_stamps_are_read_in_place():
    assert header_stamp_ns(imu_cdr(123_456_789_012, np.zeros(6))) == 123_456_789_012
    assert header_stamp_ns(b'\x00\x00') is None
    assert header_stamp_ns(b'\x00\x00\x00\x00' + b'\x00' * 8) is None  # big-endian CDR


def test_gaps_are_counted_with_the_samples_they_miss():
    c = GapCounter()
    t = [i * 20_000_000 for i in range(100)]
    kept = t[:60] + t[70:80] + t[81:]  # 10 samples lost, then one
    for s in kept:
        c.take(s)
    assert c.summary() == [2, 11, 0.22]
    quiet = GapCounter()
    for s in t:
        quiet.take(s)
    quiet.take(t[-1])  # a duplicate is not a gap
    assert quiet.summary() == [0, 0, 0.0]


def _wait(condition, timeout_s: float = 10.0) -> bool:
    end = time.monotonic() + timeout_s
    while not condition() and time.monotonic() < end:
        time.sleep(0.01)
    return condition()


def test_the_writer_thread_writes_what_was_queued_and_counts_the_gaps(tmp_path):
    errors, firsts = [], []
    q = QueuedWriter(BagWriter(tmp_path / 'bag', [IMU]), [IMU], errors.append, firsts.append)
    stamps = [i * 20_000_000 for i in range(200) if not 100 <= i < 110]
    for t in stamps:
        q.put(IMU, t, imu_cdr(t, np.zeros(6)))
    q.close()
    assert not errors and not q.failed and q.dropped == 0
    assert firsts == [IMU]  # said once, when the topic's first message was written
    assert q.writer.count == len(stamps) and q.gap_summary() == {IMU: [1, 10, 0.22]}
    meta = read_metadata(tmp_path / 'bag')
    assert meta['custom_data']['swift.gaps'] == '{"/swift/imu": [1, 10, 0.22]}'
    assert 'gaps: /swift/imu 1 (10 samples, longest 0.22 s)' in q.report()


def test_a_failed_write_stops_the_writer_says_why_and_keeps_the_closed_pieces(tmp_path):
    bag = tmp_path / 'bag'
    errors = []
    q = QueuedWriter(BagWriter(bag, [IMU], split_duration_s=1.0), [IMU], errors.append)
    t = 0
    for _ in range(120):  # two pieces closed (1 s each at 50 Hz), the third open
        q.put(IMU, t, imu_cdr(t, np.zeros(6)))
        t += 20_000_000
    assert _wait(lambda: not q.queue)
    kept = tmp_path / 'kept'
    shutil.copytree(bag, kept)
    shutil.rmtree(bag)  # the folder goes: the next piece cannot be opened
    for _ in range(100):
        q.put(IMU, t, imu_cdr(t, np.zeros(6)))
        t += 20_000_000
    assert _wait(lambda: bool(q.failed)), 'the writer never noticed'
    assert errors == [q.failed] and str(bag) in q.failed
    q.put(IMU, t, imu_cdr(t, np.zeros(6)))  # after the failure: counted, not queued
    assert not q.queue and q.dropped >= 2
    q.close()  # no exception: the recorder's process goes on
    assert f'{q.dropped} messages not written' in q.report()
    # what it had closed before the failure is a readable bag
    from rosbags.highlevel import AnyReader

    with AnyReader([kept]) as reader:
        assert sum(1 for _ in reader.messages()) >= 100
