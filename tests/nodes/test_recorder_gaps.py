"""What the recorder counts of a stream it could not have received whole: gaps in the
header stamps, read from the serialized message in place."""

from __future__ import annotations

import numpy as np
from support import imu_cdr
from swift_fdi.nodes.bag_recorder_node import GapCounter, header_stamp_ns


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
