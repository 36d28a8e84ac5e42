"""Figures of merit: the paper's confusion matrix and F1, and the ones a safety engineer reads.

The paper's layout is ``[[TP, FP], [FN, TN]]`` with NOMINAL as the positive class (its
``conventions.confusion_matrix``): FP = a faulty sample called nominal (a missed detection, the
worst error) and FN = a nominal sample called faulty (a false alarm). Its F1 is the F1 of the
nominal class. For the isolator the positive class is the elevator fault.

Labels: detectors use 0 = nominal, 1 = fault; the isolator 0 = elevator, 1 = aileron, so in
both cases the paper's positive class is label 0.
"""

from __future__ import annotations

import math

import numpy as np


def paper_confusion(y_true: np.ndarray, y_pred: np.ndarray, positive: int = 0) -> list[list[int]]:
    """``[[TP, FP], [FN, TN]]`` with ``positive`` as the positive class."""
    t = np.asarray(y_true) == positive
    p = np.asarray(y_pred) == positive
    if t.shape != p.shape:
        raise ValueError(f'y_true {t.shape} and y_pred {p.shape} differ in shape')
    return [
        [int(np.sum(t & p)), int(np.sum(~t & p))],
        [int(np.sum(t & ~p)), int(np.sum(~t & ~p))],
    ]


def f1_score(cm: list[list[int]]) -> float:
    """F1 of the positive class, 2PR/(P+R), from a paper-layout matrix (NaN if undefined)."""
    (tp, fp), (fn, _) = cm
    if tp == 0:
        return 0.0 if (fp + fn) else math.nan
    precision, recall = tp / (tp + fp), tp / (tp + fn)
    return 2 * precision * recall / (precision + recall)


def missed_detection_rate(cm: list[list[int]]) -> float:
    """Share of faulty samples called nominal, FP / (FP + TN) (NaN without faulty samples)."""
    (_, fp), (_, tn) = cm
    return fp / (fp + tn) if fp + tn else math.nan


def false_alarm_rate(cm: list[list[int]]) -> float:
    """Share of nominal samples called faulty, FN / (TP + FN) (NaN without nominal samples)."""
    (tp, _), (fn, _) = cm
    return fn / (tp + fn) if tp + fn else math.nan


def alarms(p_fault: np.ndarray, threshold: float = 0.5, persistence: int = 1) -> np.ndarray:
    """Boolean alarm per sample: the posterior exceeded ``threshold`` on this and the
    ``persistence - 1`` samples before it (a k-out-of-k confirmation)."""
    if persistence < 1:
        raise ValueError(f'persistence must be >= 1 sample, got {persistence}')
    above = np.asarray(p_fault, dtype=float) > threshold
    if persistence == 1:
        return above
    run = np.zeros(len(above), dtype=int)
    count = 0
    for i, a in enumerate(above):
        count = count + 1 if a else 0
        run[i] = count
    return run >= persistence


def detection_delay_s(
    t_s: np.ndarray,
    p_fault: np.ndarray,
    fault_time_s: float,
    threshold: float = 0.5,
    persistence: int = 1,
) -> float:
    """Time from the fault to the first confirmed alarm that *begins* at or after it (NaN if
    none). An alarm episode that began before the fault and runs across it is a false alarm,
    not a detection at 0 s: the detection is the next alarm that starts after the fault."""
    t_s = np.asarray(t_s, dtype=float)
    a = alarms(p_fault, threshold, persistence)
    onsets = a & ~np.r_[False, a[:-1]]
    hits = np.flatnonzero(onsets & (t_s >= fault_time_s))
    return float(t_s[hits[0]] - fault_time_s) if len(hits) else math.nan


def alarm_onsets(
    t_s: np.ndarray,
    p_fault: np.ndarray,
    threshold: float = 0.5,
    persistence: int = 1,
    before_s: float = math.inf,
) -> int:
    """Number of separate alarms (rising edges of the confirmed alarm) before ``before_s``:
    the false alarms of a flight when ``before_s`` is its fault time (or inf if nominal)."""
    a = alarms(p_fault, threshold, persistence) & (np.asarray(t_s) < before_s)
    return int(np.sum(a[1:] & ~a[:-1]) + (1 if len(a) and a[0] else 0))
