"""The SVM baselines on the same ALFA flights, leave one flight out: the paper's pipeline on
the IMU (:func:`svm_baseline`), and the same SVM and alarm rule on the response monitor's
residuals (:func:`residual_svm_baseline`), the ALFA counterpart of the simulator's SVMs on
the estimator's innovations."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from swift_fdi.alfa.fit import Design
from swift_fdi.alfa.flights import AlfaFlight
from swift_fdi.alfa.score import FlightResult
from swift_fdi.alfa.signals import (
    HEADLINE_KINDS,
    RATE_HZ,
    SCALE_WINDOW_S,
    FlightSignals,
    is_unlabelled,
)
from swift_fdi.core.residual import residual_series

#: The baseline's moving mean (the paper's 10 samples) and its alarm rule (the nodes' 0.5 s).
BASELINE_WINDOW = 10
BASELINE_PERSISTENCE = 5
BASELINE_MAX_TRAIN = 6000


class _Flight:
    """One flight as the baselines see it: grid times from 0, features (samples x
    features, NaN where there are none yet), the faulty label of each sample."""

    def __init__(self, name: str, kind: str, onset_s: float | None, t_s, X) -> None:
        self.name, self.kind, self.onset_s = name, kind, onset_s
        self.t_s = np.asarray(t_s, float)
        self.X = np.asarray(X, float)
        self.y = np.zeros(len(self.t_s), int) if onset_s is None else self.t_s >= onset_s

    def smoothed(self) -> tuple[np.ndarray, np.ndarray]:
        """The causal moving mean of the features and where it is defined (all finite)."""
        from swift_fdi.learn.features import moving_mean

        ok = np.isfinite(self.X).all(axis=1)
        X = moving_mean(np.where(ok[:, None], self.X, 0.0), BASELINE_WINDOW, 'causal')
        # defined where the whole window is
        whole = moving_mean(ok[:, None].astype(float), BASELINE_WINDOW, 'causal')[:, 0]
        return X, whole > 1.0 - 1e-9


def _fit_flag(train: list[_Flight], held: _Flight, rng: np.random.Generator) -> np.ndarray:
    """An RBF SVM (scaled features, balanced classes) fitted on ``train``'s defined samples
    (at most :data:`BASELINE_MAX_TRAIN`, drawn at random): which of ``held``'s samples it
    calls faulty (never one whose features are not defined)."""
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC

    parts = [(f.smoothed(), f.y) for f in train]
    Xt = np.concatenate([X[ok] for (X, ok), _ in parts])
    yt = np.concatenate([y[ok] for (_, ok), y in parts]).astype(int)
    if len(Xt) > BASELINE_MAX_TRAIN:
        keep = rng.choice(len(Xt), BASELINE_MAX_TRAIN, replace=False)
        Xt, yt = Xt[keep], yt[keep]
    X, ok = held.smoothed()
    if len(np.unique(yt)) < 2:  # one class to learn (few flights): it says that class
        return ok & bool(yt[0]) if len(yt) else np.zeros(len(X), bool)
    model = make_pipeline(StandardScaler(), SVC(kernel='rbf', class_weight='balanced'))
    model.fit(Xt, yt)
    flagged = np.zeros(len(X), bool)
    if ok.any():
        flagged[ok] = model.predict(X[ok]) == 1
    return flagged


def _result(f: _Flight, flagged: np.ndarray) -> FlightResult:
    """The alarm rule (:data:`BASELINE_PERSISTENCE` consecutive faulty samples) scored as
    the monitors are."""
    run, first, episodes, was = 0, None, 0, False
    for k, on in enumerate(flagged.tolist()):
        run = run + 1 if on else 0
        alarm = run >= BASELINE_PERSISTENCE
        if alarm and first is None:
            first = float(f.t_s[k])
        if alarm and not was and (f.onset_s is None or f.t_s[k] < f.onset_s):
            episodes += 1
        was = alarm if alarm or run == 0 else was
    onset = f.onset_s
    correct = first is None if onset is None else first is not None and first >= onset
    free = float(f.t_s[-1]) if onset is None else float(onset)
    return FlightResult(f.name, f.kind, onset, first, episodes, free, correct, {}, f.t_s, None)


def _leave_one_out(
    flights: Callable[[int], list[_Flight]], n: int, seed: int
) -> list[FlightResult]:
    """For each flight ``i``, fit on the headline flights (surface failures, fault-free) of
    ``flights(i)`` but ``i`` and score ``i``; ``flights(i)`` gives every flight's features
    as fold ``i`` sees them."""
    rng = np.random.default_rng(seed)
    results = []
    for i in range(n):
        fold = flights(i)
        train = [f for j, f in enumerate(fold) if j != i and f.kind in HEADLINE_KINDS]
        results.append(_result(fold[i], _fit_flag(train, fold[i], rng)))
    return results


def svm_baseline(flights: list[AlfaFlight], seed: int = 0) -> list[FlightResult]:
    """The paper's method on the same flights, leave one flight out: an RBF SVM (scaled
    features, balanced classes) on the six raw IMU signals (10 Hz, FRD) after a causal
    moving mean, labelled faulty from a surface failure's onset on; an alarm is the SVM
    saying fault for :data:`BASELINE_PERSISTENCE` consecutive samples. A flight without
    ground truth is neither fitted on nor scored."""
    data = []
    for f in flights:
        if is_unlabelled(f.name):
            continue
        t, X = f.imu()
        fails = f.failures
        onset = fails[next(iter(fails))] - t[0] if fails else None
        data.append(_Flight(f.name, next(iter(fails), 'none'), onset, t - t[0], X))
    return _leave_one_out(lambda _: data, len(data), seed)


def residual_features(signals: FlightSignals, design: Design, forgetting: float, horizon: int):
    """The response monitor's normalised residuals of a flight, (grid samples x 6): each
    channel's simulation error and gain change (:func:`residual_series`, normalised by the
    flight's running scale), for the design's rate limits, NaN through its warm-up."""
    cols = []
    for ch in design.channels():
        u, y = signals.pairs[ch.name]
        cols += residual_series(ch, u, y, forgetting, horizon, int(SCALE_WINDOW_S * RATE_HZ))
    X = np.column_stack(cols)
    X[: int(design.warmup_s * RATE_HZ)] = np.nan
    return X


def residual_svm_baseline(headline: list[FlightResult], seed: int = 0) -> list[FlightResult]:
    """The same SVM and alarm rule as :func:`svm_baseline`, on the response monitor's
    residuals instead of the IMU, leave one flight out over the headline's flights (its
    leave-one-out results, in order): in each fold, every flight's residuals at the design,
    forgetting and horizon that fold's fit chose on its training flights
    (``headline[i].params``), so nothing is chosen on the scored flight."""
    memo: dict[tuple, list[_Flight]] = {}

    def fold(i: int) -> list[_Flight]:
        p = headline[i].params
        key = (p.design, p.response.forgetting, p.response.horizon)
        if key not in memo:
            memo[key] = [
                _Flight(s.name, s.kind, s.onset_s, s.t_s, residual_features(s, *key))
                for s in (r.signals for r in headline)
            ]
        return memo[key]

    return _leave_one_out(fold, len(headline), seed)


def baselines(path, headline: list[FlightResult]) -> dict[str, list[FlightResult]]:
    """Both baselines of a leave-one-out evaluation of the flights in ``path`` (the
    headline's results ``headline``), by their key in ``report.json``."""
    from swift_fdi.alfa.flights import flight_folders, load_flight

    flights = [load_flight(p) for p in flight_folders(path, alfa_only=True)]
    return {
        'baseline_svm': svm_baseline(flights),
        'baseline_residual_svm': residual_svm_baseline(headline),
    }
