"""The paper's confusion matrix and F1, detection delay and false alarms."""

import math

import numpy as np
import pytest
from swift_fdi.learn.metrics import (
    alarm_onsets,
    alarms,
    detection_delay_s,
    f1_score,
    false_alarm_rate,
    missed_detection_rate,
    paper_confusion,
)
from swift_fdi.paper.report import paper_cases, paper_results

#: Rows whose printed F1 does not follow from their printed matrix (digit slips in the paper):
#: from the matrix, 0.9449, 0.9990 and 0.9981 (printed 0.9439, 0.9983, 0.9989).
PAPER_MISPRINTS = {
    ('table4_aileron_untuned', 'loe_10'),
    ('table5_aileron_tuned', 'loe_10'),
    ('table7_isolator', 'tuned'),
}


def test_confusion_matrix_in_the_paper_layout():
    # nominal (0) is positive: TP 0->0, FP 1->0 (missed fault), FN 0->1 (false alarm), TN 1->1
    y_true = [0, 0, 0, 1, 1, 1]
    y_pred = [0, 1, 1, 0, 1, 1]
    cm = paper_confusion(y_true, y_pred)
    assert cm == [[1, 1], [2, 2]]
    assert missed_detection_rate(cm) == pytest.approx(1 / 3)
    assert false_alarm_rate(cm) == pytest.approx(2 / 3)


def test_f1_reproduces_every_row_of_the_paper():
    tables = paper_results()['tables']
    checked = 0
    for table, case in paper_cases():
        row = tables[table] if case == '' else tables[table][case]
        decimals = len(repr(row['f1']).split('.')[1]) if '.' in repr(row['f1']) else 0
        tolerance = max(6e-4, 0.5 * 10.0**-decimals)  # the paper rounds loosely
        agrees = abs(f1_score(row['cm']) - row['f1']) <= tolerance
        assert agrees != ((table, case) in PAPER_MISPRINTS), (table, case, f1_score(row['cm']))
        checked += 1
    assert checked == 18
    # by hand, Table 3 row 1 and Table 8 row 1: P = TP/(TP+FP), R = TP/(TP+FN)
    assert f1_score([[501, 0], [0, 265]]) == 1.0
    p, r = 75 / 78, 75 / 252
    assert f1_score([[75, 3], [177, 513]]) == pytest.approx(2 * p * r / (p + r))
    assert round(2 * p * r / (p + r), 4) == 0.4545


def test_detection_delay_false_alarms_and_persistence():
    t = np.arange(0, 10, 0.1)
    p = np.zeros_like(t)
    p[[20, 21]] = 0.9  # a two-sample blip before the fault at 5 s
    p[52:] = 0.8  # detection 0.2 s after the fault
    assert detection_delay_s(t, p, 5.0) == pytest.approx(0.2)
    assert alarm_onsets(t, p, before_s=5.0) == 1
    assert alarm_onsets(t, p, persistence=3, before_s=5.0) == 0
    assert detection_delay_s(t, p, 5.0, persistence=3) == pytest.approx(0.4)
    assert math.isnan(detection_delay_s(t, np.zeros_like(t), 5.0))
    # an alarm that began before the fault and runs across it is no detection at 0 s
    across = np.zeros_like(t)
    across[45:] = 0.9
    assert math.isnan(detection_delay_s(t, across, 5.0))
    across[60:62] = 0.1  # it drops, then a new alarm starts 1.2 s after the fault
    assert detection_delay_s(t, across, 5.0) == pytest.approx(1.2)
    assert alarms(p, persistence=3).sum() == len(t) - 54
    with pytest.raises(ValueError, match='persistence'):
        alarms(p, persistence=0)
