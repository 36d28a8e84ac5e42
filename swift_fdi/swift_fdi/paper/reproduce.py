"""The paper's five tests (Section 2.3, results in Section 4) rerun on our simulator.

Each test flies its flights (seeded), builds the paper's dataset (one sample = ax, ay, az, p, q,
r), splits it 80/20 at random as the paper, fits the SVM (untuned sigma = C = 1, or tuned by
Bayesian optimisation on the training part), and reports one row per table case with the keys
of ``paper_results.json``: the test confusion matrix in the paper's layout, F1, the 10-fold CV
loss on the training part, sigma, C, the detection delay on the time-ordered flight and the
test-set size. Extra rows (the causal filter beside MATLAB's centred ``movmean``) go to
``extra_rows``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass
import math

import numpy as np
from sklearn.model_selection import train_test_split
from swift_sim.flight import Flight, simulate
from swift_sim.scenario import PAPER_DURATION_S, PAPER_FAULT_TIME_S

from swift_fdi.learn.features import Dataset, concatenate, flight_dataset
from swift_fdi.learn.metrics import (
    alarm_onsets,
    detection_delay_s,
    f1_score,
    false_alarm_rate,
    missed_detection_rate,
    paper_confusion,
)
from swift_fdi.learn.svm import SVMClassifier, kfold_loss
from swift_fdi.learn.tuning import N_EVALUATIONS, TuneResult, tune
from swift_fdi.paper.scenarios import PAPER_SNR_DB, paper_flight_scenario

#: The paper's movmean window is not stated; 10 samples = 0.48 s at 21 Hz smooths 20 dB
#: noise while keeping the 1-2 s fault transient.
PAPER_WINDOW = 10


@dataclass(frozen=True)
class ReproduceConfig:
    """Flight length, fault time, BO budget, filter window, seed and worker count."""

    duration_s: float = PAPER_DURATION_S
    fault_time_s: float = PAPER_FAULT_TIME_S
    n_evaluations: int = N_EVALUATIONS
    window: int = PAPER_WINDOW
    seed: int = 0
    n_jobs: int = 2
    test_size: float = 0.2

    @classmethod
    def quick(cls, **kw) -> ReproduceConfig:
        """60 s flights with the fault at 40 s and 5 BO evaluations (the tests' run)."""
        return cls(**{'duration_s': 60.0, 'fault_time_s': 40.0, 'n_evaluations': 5, **kw})


@dataclass
class Case:
    """One fitted case: its row, model, data and (if tuned) the BO result."""

    row: dict
    model: SVMClassifier
    data: Dataset
    tuning: TuneResult | None = None


class Reproduction:
    """Runs the tests in order, keeping flights, models and rows for the report and plots."""

    def __init__(self, config: ReproduceConfig, progress: Callable[[str], None] = print):
        self.config = config
        self.progress = progress
        self.flights: dict[str, Flight] = {}
        self.cases: dict[tuple[str, str], Case] = {}
        self.extra: dict[tuple[str, str], Case] = {}

    # -- data ---------------------------------------------------------------------------
    def flight(self, key: str, surface: str, loe: float, **kw) -> Flight:
        """Fly (once) the paper flight ``key``; a flight that ends early is an error."""
        if key not in self.flights:
            c = self.config
            sc = paper_flight_scenario(
                surface,
                loe,
                fault_time_s=c.fault_time_s,
                duration_s=c.duration_s,
                seed=c.seed,
                name=key,
                **kw,
            )
            f = simulate(sc)
            if not f.ok:
                raise RuntimeError(f'flight {key} ended early: {f.status} at {f.end_time_s:.1f} s')
            self.flights[key] = f
        return self.flights[key]

    def split(self, data: Dataset) -> tuple[Dataset, Dataset]:
        """The paper's random 80/20 split (seeded)."""
        idx = np.arange(len(data))
        tr, te = train_test_split(
            idx, test_size=self.config.test_size, random_state=self.config.seed
        )
        return data.subset(np.sort(tr)), data.subset(np.sort(te))

    # -- one case -----------------------------------------------------------------------
    def fit_case(
        self,
        table: str,
        case: str,
        data: Dataset,
        tuned: bool = False,
        full: Dataset | None = None,
        positive: int = 0,
        extra: bool = False,
    ) -> Case:
        """Split, (tune,) fit, score one case; ``full`` is the time-ordered flight for the
        detection delay (None for the isolator)."""
        c = self.config
        train, test = self.split(data)
        result = None
        sigma, C = 1.0, 1.0
        if tuned:
            result = tune(
                train.X,
                train.y,
                n_evaluations=c.n_evaluations,
                seed=c.seed,
                n_jobs=c.n_jobs,
                label=f'{table} {case}',
            )
            sigma, C = result.sigma, result.C
        model = SVMClassifier(sigma, C, random_state=c.seed).fit(train.X, train.y)
        # the tuned optimum's loss is the same 10-fold CV loss (same folds), already computed
        cv = (
            result.loss
            if result
            else kfold_loss(train.X, train.y, 1.0, 1.0, None, 10, c.seed, c.n_jobs)
        )
        row = self.score(table, case, model, test, full, positive)
        row['cv_error'] = cv
        found = Case(row, model, data, result)
        (self.extra if extra else self.cases)[(table, case)] = found
        self.progress(_row_line(row))
        return found

    def score(
        self,
        table: str,
        case: str,
        model: SVMClassifier,
        test: Dataset,
        full: Dataset | None,
        positive: int = 0,
    ) -> dict:
        """The row of ``model`` on ``test`` (no cv_error)."""
        cm = paper_confusion(test.y, model.predict(test.X), positive)
        delay = alarms_before = None
        if full is not None:
            p = model.predict_proba(full.X)[:, 1]
            d = detection_delay_s(full.t_s, p, self.config.fault_time_s)
            delay = None if math.isnan(d) else round(d, 6)
            alarms_before = alarm_onsets(full.t_s, p, before_s=self.config.fault_time_s)
        return {
            'table': table,
            'case': case,
            'cm': cm,
            'f1': f1_score(cm),
            'cv_error': None,
            'sigma': float(model.sigma),
            'C': float(model.C),
            'detection_delay_s': delay,
            'false_alarms_before_fault': alarms_before,
            'n_test': len(test),
            'missed_detection_rate': missed_detection_rate(cm),
            'false_alarm_rate': false_alarm_rate(cm),
            'converged': bool(model.converged_),
        }

    # -- the five tests -----------------------------------------------------------------
    def test1_elevator(self) -> None:
        """Table 3: open-loop elevator LOE 25/50/75%, untuned."""
        for loe in (0.25, 0.50, 0.75):
            d = flight_dataset(self.flight(f'elevator_loe{loe * 100:.0f}', 'elevator', loe))
            self.fit_case('table3_elevator_untuned', f'loe_{loe * 100:.0f}', d, full=d)

    def test2_aileron(self) -> None:
        """Tables 4 and 5: aileron LOE 10/15/20%, untuned and tuned."""
        for loe in (0.10, 0.15, 0.20):
            d = flight_dataset(self.flight(f'aileron_loe{loe * 100:.0f}', 'aileron', loe))
            self.fit_case('table4_aileron_untuned', f'loe_{loe * 100:.0f}', d, full=d)
            self.fit_case('table5_aileron_tuned', f'loe_{loe * 100:.0f}', d, True, full=d)

    def test3_cross_and_isolator(self) -> None:
        """Table 6 (each detector on the other surface's data) and Table 7 (the isolator on
        the faulty segments of elevator 50% and aileron 15%; label 0 = elevator)."""
        elev = self.cases[('table3_elevator_untuned', 'loe_50')]
        ail = self.cases[('table5_aileron_tuned', 'loe_15')]
        for case, model, other in (
            ('elevator_model_loe50_on_aileron_loe15_data', elev.model, ail.data),
            ('aileron_model_loe15_on_elevator_loe50_data', ail.model, elev.data),
        ):
            _, test = self.split(other)
            row = self.score('table6_cross_correlation', case, model, test, other)
            self.cases[('table6_cross_correlation', case)] = Case(row, model, other)
            self.progress(_row_line(row))
        e = flight_dataset(self.flights['elevator_loe50'], segment='faulty')
        a = flight_dataset(self.flights['aileron_loe15'], segment='faulty', group=1)
        iso = concatenate(
            [e.relabelled(np.zeros(len(e), int)), a.relabelled(np.ones(len(a), int))]
        )
        self.fit_case('table7_isolator', 'untuned', iso)
        self.fit_case('table7_isolator', 'tuned', iso, tuned=True)

    def test4_noise(self) -> None:
        """Table 8: elevator 50% with 20 dB SNR noise: raw, moving mean, moving mean tuned;
        the causal moving mean beside MATLAB's centred one (extra rows)."""
        f = self.flight('elevator_loe50_snr20', 'elevator', 0.5, snr_db=PAPER_SNR_DB)
        w = self.config.window
        raw = flight_dataset(f)
        centred = flight_dataset(f, 'centred', w)
        causal = flight_dataset(f, 'causal', w)
        table = 'table8_noise_snr20_elevator_loe50'
        self.fit_case(table, 'untuned_no_filter', raw, full=raw)
        self.fit_case(table, 'untuned_moving_mean', centred, full=centred)
        self.fit_case(table, 'tuned_moving_mean', centred, True, full=centred)
        self.fit_case(table, 'untuned_causal_moving_mean', causal, full=causal, extra=True)
        self.fit_case(table, 'tuned_causal_moving_mean', causal, True, full=causal, extra=True)

    def test5_closed_loop(self) -> None:
        """Tables 9 and 10: the tuned closed-loop model, and the open-loop model (Table 3,
        50%) on the closed-loop flight."""
        d = flight_dataset(self.flight('elevator_loe50_closed', 'elevator', 0.5, closed_loop=True))
        self.fit_case('table9_closed_loop_elevator_loe50_tuned', '', d, True, full=d)
        open_model = self.cases[('table3_elevator_untuned', 'loe_50')].model
        _, test = self.split(d)
        table = 'table10_open_loop_model_on_closed_loop_data'
        row = self.score(table, '', open_model, test, d)
        self.cases[(table, '')] = Case(row, open_model, d)
        self.progress(_row_line(row))

    def run(self) -> Reproduction:
        """All five tests."""
        self.test1_elevator()
        self.test2_aileron()
        self.test3_cross_and_isolator()
        self.test4_noise()
        self.test5_closed_loop()
        return self

    def results(self) -> dict:
        """``{"config", "rows", "extra_rows"}``, JSON-ready."""
        return {
            'config': asdict(self.config),
            'rows': [c.row for c in self.cases.values()],
            'extra_rows': [c.row for c in self.extra.values()],
        }


def _row_line(row: dict) -> str:
    delay = row['detection_delay_s']
    cv = row['cv_error']
    return (
        f'{row["table"]} {row["case"] or "-"}: cm {row["cm"]} F1 {row["f1"]:.4f} '
        f'cv {"-" if cv is None else f"{cv:.4g}"} sigma {row["sigma"]:.3g} C {row["C"]:.3g} '
        f'delay {"-" if delay is None else f"{delay:.2f} s"}'
    )


def write_figures(rep: Reproduction, out) -> list:
    """The paper's Figures 6-14 and 17-19 from this run's flights and models."""
    from pathlib import Path

    from swift_fdi.paper.plots import (
        plot_dynamics,
        plot_imu,
        plot_noise,
        plot_posterior,
        plot_surface,
        plot_tuning,
    )

    out = Path(out)
    fl = rep.flights
    t_f = rep.config.fault_time_s
    written = [
        plot_surface(
            [fl[f'elevator_loe{k}'] for k in (25, 50, 75)],
            ['25% LOE', '50% LOE', '75% LOE'],
            out / 'fig06_elevator_actual.png',
            title='Actual elevator, open loop (Fig. 6)',
        ),
        plot_imu(
            fl['elevator_loe50'],
            out / 'fig07_08_features_elevator50.png',
            'Features, elevator 50% LOE (Figs. 7-8)',
        ),
        plot_dynamics(
            fl['elevator_loe50'],
            out / 'fig09_dynamics_elevator50.png',
            'Dynamics, elevator 50% LOE (Fig. 9)',
        ),
        plot_imu(
            fl['aileron_loe15'],
            out / 'fig11_12_features_aileron15.png',
            'Features, aileron 15% LOE (Figs. 11-12)',
        ),
        plot_dynamics(
            fl['aileron_loe15'],
            out / 'fig13_dynamics_aileron15.png',
            'Dynamics, aileron 15% LOE (Fig. 13)',
        ),
        plot_surface(
            [fl['elevator_loe50_closed']],
            ['50% LOE, LQR'],
            out / 'fig18_elevator_actual_closed_loop.png',
            title='Actual elevator, closed loop (Fig. 18)',
        ),
    ]
    noisy = fl['elevator_loe50_snr20']
    from swift_fdi.learn.features import moving_mean

    written.append(
        plot_noise(
            noisy.t_s,
            {
                'no noise': noisy.imu_clean[:, 4],
                '20 dB SNR': noisy.imu[:, 4],
                f'moving mean {rep.config.window}': moving_mean(noisy.imu, rep.config.window)[
                    :, 4
                ],
            },
            t_f,
            out / 'fig17_q_noise.png',
            'q with and without noise (Fig. 17)',
        )
    )
    for fig, key, title in (
        ('fig10', ('table3_elevator_untuned', 'loe_50'), 'elevator 50% LOE, open loop (Fig. 10)'),
        ('fig19', ('table9_closed_loop_elevator_loe50_tuned', ''), 'closed loop (Fig. 19)'),
        ('posterior_aileron15', ('table5_aileron_tuned', 'loe_15'), 'aileron 15% LOE, tuned'),
    ):
        case = rep.cases.get(key)
        if case is None:
            continue
        order = np.argsort(case.data.t_s)
        p_nom = case.model.predict_proba(case.data.X[order])[:, 0]
        written.append(
            plot_posterior(
                case.data.t_s[order],
                {'P(nominal)': p_nom},
                t_f,
                out / f'{fig}_posterior.png',
                f'Posterior, {title}',
            )
        )
    for key, name in (
        (('table5_aileron_tuned', 'loe_15'), 'fig14_bo_aileron15'),
        (('table7_isolator', 'tuned'), 'bo_isolator'),
        (('table8_noise_snr20_elevator_loe50', 'tuned_moving_mean'), 'bo_noise'),
        (('table9_closed_loop_elevator_loe50_tuned', ''), 'bo_closed_loop'),
    ):
        case = rep.cases.get(key)
        if case is not None and case.tuning is not None:
            written.append(
                plot_tuning(
                    case.tuning, out / f'{name}.png', f'Bayesian optimisation, {key[0]} {key[1]}'
                )
            )
    return written
