"""What a working IMU cannot produce is refused before any monitor sees it, each check for
its own reason, and the record form passes exactly what the sample rule passes."""

from __future__ import annotations

import numpy as np
import pytest
from swift_fdi.core.plausibility import FROZEN_SAMPLES, ImuPlausibility, plausible_mask
from swift_fdi.core.stream_filter import StreamFilter

LIVE = np.array([0.3, 0.0, -9.8, 0.01, 0.0, 0.0])


@pytest.mark.parametrize(
    'x, why',
    [
        (LIVE * [1e6, 1, 1, 1, 1, 1], 'out of range: channel 0'),
        (LIVE + [0, 0, 0, 0, 0, 1e3], 'out of range: channel 5'),
        (np.zeros(6), 'dead sensor'),
        (np.full(6, np.nan), 'NaN/Inf'),
        (np.zeros(4), 'shape'),
    ],
)
def test_values_no_working_sensor_reads_are_refused(x, why):
    check = ImuPlausibility()
    assert check.check(0.0, LIVE) == ''
    assert why in check.check(0.02, x)
    assert check.check(0.02, LIVE + 1e-3) == ''  # the refusal changed nothing


def test_stamps_that_do_not_move_forward_are_refused_but_a_new_stream_restarts():
    check = ImuPlausibility()
    assert check.check(10.0, LIVE) == ''
    assert check.check(10.0, LIVE + 1e-3) == 'duplicate stamp'
    assert 'out of order: 0.5 s back' in check.check(9.5, LIVE + 2e-3)
    assert check.check(10.02, LIVE + 3e-3) == ''
    assert check.check(0.0, LIVE + 4e-3) == ''  # 10 s back: a new flight, a looped bag
    assert 'future stamp' in check.check(1e6, LIVE + 5e-3, now_s=0.1)
    assert check.refused == {'duplicate stamp': 1, 'out of order': 1, 'future stamp': 1}


def test_a_frozen_sensor_is_refused_after_its_repeats():
    check = ImuPlausibility()
    verdicts = [check.check(0.02 * k, LIVE) for k in range(FROZEN_SAMPLES + 5)]
    assert all(v == '' for v in verdicts[:FROZEN_SAMPLES])
    assert all(v.startswith('frozen') for v in verdicts[FROZEN_SAMPLES:])
    assert check.check(10.0, LIVE + 1e-3) == ''  # it moves again


def test_the_record_form_is_the_sample_rule_and_the_filter_refuses_the_same():
    rng = np.random.default_rng(2)
    t = np.arange(600) * 0.02
    t[100] = t[99]  # a duplicate
    t[200] = t[199] - 0.3  # out of order
    X = LIVE + 0.05 * rng.standard_normal((600, 6))
    X[300] = 1e6
    X[400:460] = X[399]  # frozen for 1.2 s
    X[500] = 0.0
    keep, refused = plausible_mask(t, X)
    f, kept_by_filter = StreamFilter(), []
    for ti, x in zip(t, X, strict=True):
        try:
            f.update(ti, x)
            kept_by_filter.append(True)
        except ValueError:
            kept_by_filter.append(False)
    assert keep.tolist() == kept_by_filter
    assert refused == {
        'duplicate stamp': 1,
        'out of order': 1,
        'out of range': 1,
        'frozen': 60 - FROZEN_SAMPLES + 1,
        'dead sensor': 1,
    }
