"""The paper's SVM pipeline on the same ALFA flights, leave one flight out: the baseline."""

from __future__ import annotations

import numpy as np

from swift_fdi.alfa.flights import AlfaFlight
from swift_fdi.alfa.score import FlightResult
from swift_fdi.alfa.signals import HEADLINE_KINDS

#: The baseline's moving mean (the paper's 10 samples) and its alarm rule (the nodes' 0.5 s).
BASELINE_WINDOW = 10
BASELINE_PERSISTENCE = 5
BASELINE_MAX_TRAIN = 6000


def svm_baseline(flights: list[AlfaFlight], seed: int = 0) -> list[FlightResult]:
    """The paper's method on the same flights, leave one flight out: an RBF SVM (scaled
    features, balanced classes) on the six raw IMU signals (10 Hz, FRD) after a causal
    moving mean, labelled faulty from a surface failure's onset on; an alarm is the SVM
    saying fault for :data:`BASELINE_PERSISTENCE` consecutive samples."""
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC

    from swift_fdi.learn.features import moving_mean

    data = []
    for f in flights:
        t, X = f.imu()
        t = t - t[0]
        X = moving_mean(X, BASELINE_WINDOW, 'causal')
        fails = f.failures
        kind = next(iter(fails), 'none')
        onset = fails[kind] - f.imu()[0][0] if fails else None
        y = np.zeros(len(t), int) if onset is None else (t >= onset).astype(int)
        data.append((f.name, kind, onset, t, X, y))
    rng = np.random.default_rng(seed)
    results = []
    for i, (name, kind, onset, t, X, _) in enumerate(data):
        train = [d for j, d in enumerate(data) if j != i and d[1] in HEADLINE_KINDS]
        Xt = np.concatenate([d[4] for d in train])
        yt = np.concatenate([d[5] for d in train])
        if len(Xt) > BASELINE_MAX_TRAIN:
            keep = rng.choice(len(Xt), BASELINE_MAX_TRAIN, replace=False)
            Xt, yt = Xt[keep], yt[keep]
        if len(np.unique(yt)) < 2:  # one class to learn (few flights): it says that class
            flagged = np.full(len(X), bool(yt[0]))
        else:
            model = make_pipeline(StandardScaler(), SVC(kernel='rbf', class_weight='balanced'))
            model.fit(Xt, yt)
            flagged = model.predict(X) == 1
        run, first, episodes, was = 0, None, 0, False
        for k, on in enumerate(flagged.tolist()):
            run = run + 1 if on else 0
            alarm = run >= BASELINE_PERSISTENCE
            if alarm and first is None:
                first = float(t[k])
            if alarm and not was and (onset is None or t[k] < onset):
                episodes += 1
            was = alarm if alarm or run == 0 else was
        correct = first is None if onset is None else first is not None and first >= onset
        free = float(t[-1]) if onset is None else float(onset)
        results.append(
            FlightResult(name, kind, onset, first, episodes, free, correct, {}, t, None)
        )
    return results
