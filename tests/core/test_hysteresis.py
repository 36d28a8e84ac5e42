"""The one persistence rule: set and clear after ``persistence`` samples; its whole-record
forms agree with it sample by sample; the stale rule."""

from __future__ import annotations

import numpy as np
import pytest
from swift_fdi.core.hysteresis import Hysteresis, first_set, held_peak
from swift_fdi.core.status import StaleWatch, fmt_number, status_due


def test_sets_and_clears_only_after_persistence_samples():
    h = Hysteresis(3)
    assert [h.update(c) for c in (1, 1, 0, 1, 1)] == [False] * 5 and not h.state
    assert h.update(1) and h.state  # the third in a row
    assert not h.update(0) and not h.update(0) and h.state
    assert h.update(0) and not h.state


def test_restart_forgets_the_count_and_reset_sets_at_once():
    h = Hysteresis(2)
    h.update(True)
    h.restart()
    assert not h.update(True) and not h.state
    assert h.update(True) and h.state
    h.reset(False)
    assert not h.state and not h.update(True)


def test_held_in_time_it_changes_where_the_count_does_and_lost_samples_do_not_delay_it():
    rng = np.random.default_rng(4)
    period = 0.02
    for _ in range(30):
        cond = rng.random(300) < 0.8
        t = np.arange(300) * period + rng.uniform(-0.2, 0.2, 300) * period  # jitter
        counted, timed = Hysteresis(5), Hysteresis(5, period)
        for c, ts in zip(cond, t, strict=True):
            assert counted.update(c) == timed.update(c, ts)
    # lost samples: the condition holds from 1.00 s, but only every other sample arrives
    h = Hysteresis(25, period)
    stamps = 1.0 + np.arange(0, 40, 2) * period
    changed = [h.update(True, ts) for ts in stamps]
    # set at the first sample 24 periods (0.48 s) after the first, the 13th that came
    assert changed.index(True) == 12 and h.state
    with pytest.raises(ValueError, match='stamp'):
        Hysteresis(3, period).update(True)
    with pytest.raises(ValueError, match='period'):
        Hysteresis(3, 0.0)


@pytest.mark.parametrize('bad', [0, -3, 2.5, True])
def test_persistence_must_be_a_whole_number_of_samples(bad):
    with pytest.raises(ValueError, match='persistence'):
        Hysteresis(bad)


def test_the_record_forms_equal_the_sample_rule():
    rng = np.random.default_rng(0)
    for persistence in (1, 2, 5):
        for _ in range(50):
            score = rng.normal(size=40).cumsum()
            cond = score > 1.0
            h, expected = Hysteresis(persistence), None
            for k, c in enumerate(cond):
                if h.update(c) and h.state:
                    expected = k
                    break
            assert first_set(cond, persistence) == expected
            # a threshold at held_peak never sets; just below it does
            peak = held_peak(score, persistence)
            assert first_set(score > peak, persistence) is None
            assert first_set(score > peak - 1e-9, persistence) is not None


def test_stale_after_silence_once_and_input_ends_it():
    w = StaleWatch(1.0)
    assert not w.check(5.0)  # nothing seen yet: not stale, nothing to claim
    w.seen(1.0)
    assert not w.check(1.9) and w.check(2.1) and w.stale
    assert not w.check(3.0)  # already stale: no second change
    w.seen(3.1)
    assert not w.stale and 'no input for more than 1 s' == w.message()
    with pytest.raises(ValueError, match='stale_after'):
        StaleWatch(0.0)


def test_status_due_and_number_format():
    assert status_due(10.0, 9.0, 1.0) and not status_due(10.0, 9.5, 1.0)
    assert status_due(5.0, 9.5, 1.0)  # time went back: a new flight
    assert fmt_number(None) == fmt_number(float('nan')) == fmt_number(float('inf')) == ''
    assert fmt_number(0.123456789) == '0.123457' and fmt_number(None, '.2f', '-') == '-'


def test_set_indices_are_the_onsets_of_the_sample_rule():
    from swift_fdi.core.hysteresis import set_indices

    rng = np.random.default_rng(1)
    for persistence in (1, 3, 25):
        for _ in range(40):
            condition = rng.random(400) < rng.uniform(0.2, 0.95)
            h, onsets = Hysteresis(persistence), []
            for k, c in enumerate(condition):
                if h.update(c) and h.state:
                    onsets.append(k)
            assert set_indices(condition, persistence).tolist() == onsets
    assert set_indices(np.zeros(0, dtype=bool), 3).tolist() == []


def test_the_stale_rule_runs_on_receipt_times_when_the_node_gives_them():
    """Samples stamped 5 s in the past keep arriving: no STALE (before: STALE and back at
    every check); one stamped 1e6 s ahead does not switch the rule off."""
    w = StaleWatch(1.0)
    for k in range(50):
        now = 10.0 + 0.1 * k
        w.seen(now - 5.0)
        w.received(now)
        assert not w.check(now + 0.05)
    w.seen(1e6)
    w.received(15.0)
    assert not w.check(15.5) and w.check(16.1) and w.stale
