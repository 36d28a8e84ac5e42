"""The reproduction report says what its rows say: change a row, the sentence changes."""

from __future__ import annotations

import copy

from swift_fdi.paper.report import (
    PAPER_SETUP,
    aileron_still_sentence,
    render,
    row_sentence,
    summary_lines,
)


def _row(**changes) -> dict:
    row = {
        'table': 'table3_elevator_untuned',
        'case': 'loe_25',
        'cm': [[500, 0], [0, 260]],
        'f1': 1.0,
        'f1_trivial': 0.79,
        'f1_blocked': 0.99,
        'cv_error': 0.001,
        'sigma': 1.0,
        'C': 1.0,
        'detection_delay_s': 0.05,
        'false_alarms_before_fault': 0,
        'n_test': 760,
        'conditions': dict(PAPER_SETUP['table3_elevator_untuned'], noise='none', filter='none'),
    }
    row.update(changes)
    return row


PAPER = {'f1': 1.0}


def test_the_f1_sentence_follows_the_number():
    assert 'within 0.05' in row_sentence(_row(), PAPER)
    low = row_sentence(_row(f1=0.8), PAPER)
    assert 'within' not in low and '0.200 below' in low
    assert 'No better than always saying' in row_sentence(_row(f1=0.79), PAPER)
    assert "paper's F1 is below" in row_sentence(_row(), {'f1': 0.455})
    assert "paper's F1 is below" not in row_sentence(_row(), PAPER)


def test_the_blocked_split_and_the_setup_are_reported_when_they_differ():
    assert 'neighbours' not in row_sentence(_row(), PAPER)
    assert '0.300 of the random' in row_sentence(_row(f1_blocked=0.7), PAPER)
    calm = row_sentence(_row(), PAPER)
    assert "paper's conditions" in calm
    windy = _row()
    windy['conditions'] = dict(windy['conditions'], turbulence='light')
    assert 'turbulence light (paper: none)' in row_sentence(windy, PAPER)


def test_the_summary_and_the_report_change_with_a_row():
    results = {'rows': [_row()], 'extra_rows': [], 'config': {}}
    assert summary_lines(results)[0].startswith('1 of 1 rows')
    changed = copy.deepcopy(results)
    changed['rows'][0]['f1'] = 0.5
    assert summary_lines(changed)[0].startswith('0 of 1 rows')
    assert render(results) != render(changed)
    assert '0.500 below' in render(changed)


def test_the_still_aileron_sentence_is_measured():
    m = {
        'aileron_still_open_loop': {
            'max_abs_p_radps_after_fault_loe15': 0.0,
            'max_abs_p_radps_after_fault_loe0': 0.0,
        }
    }
    assert 'changes nothing' in aileron_still_sentence(m)
    m['aileron_still_open_loop']['max_abs_p_radps_after_fault_loe15'] = 0.2
    assert 'changes the roll rate' in aileron_still_sentence(m)
    assert aileron_still_sentence({}) == ''
