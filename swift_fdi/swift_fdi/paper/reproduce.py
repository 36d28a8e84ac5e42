"""The paper's five tests (Section 2.3, results in Section 4) rerun on our simulator.

Each test flies its flights (seeded), builds the paper's dataset (one sample = ax, ay, az, p, q,
r), splits it 80/20 at random as the paper, fits the SVM (untuned sigma = C = 1, or tuned by
Bayesian optimisation on the training part), and reports one row per table case with the keys
of ``paper_results.json``: the test confusion matrix in the paper's layout, F1, the 10-fold CV
loss on the training part, sigma, C, the detection delay on the time-ordered flight and the
test-set size. Beside each row's F1: the F1 of the trivial predictor that always says the
positive class (nominal; for the isolator, elevator) on the same test set, and the F1 on a
time-blocked split (each class's last 20 % in time held out, so no test sample has its
neighbours in training), with the same sigma and C. Each row records the conditions it was
flown in, which the report compares with the paper's.

Where our setup cannot be the paper's, the main row is flown as close to the paper's as our
simulator allows and the other variant is an extra row (``extra_rows``): Table 6 in calm air
(extra: light turbulence), Table 8 with a noise floor on channels the SNR rule leaves
noiseless (extra: no floor; the SNR of all six channels together), Table 10 at the open-loop
model's 15 m/s (extra: 14 m/s), and the causal filter beside MATLAB's centred ``movmean``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass
import math
import time

import numpy as np
from sklearn.model_selection import train_test_split
from swift_sim.flight import Flight, simulate
from swift_sim.imu import SMALL_UAV_NOISE_STD, ImuModel
from swift_sim.scenario import (
    CLOSED_LOOP_SPEED_MPS,
    CRUISE_SPEED_MPS,
    PAPER_DURATION_S,
    PAPER_FAULT_TIME_S,
)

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
from swift_fdi.learn.tuning import N_EVALUATIONS, PAPER_BOUNDS, TuneResult, tune
from swift_fdi.paper.scenarios import PAPER_SNR_DB, paper_flight_scenario, paper_scenario

#: The paper's movmean window is not stated; 10 samples = 0.48 s at 21 Hz smooths 20 dB
#: noise while keeping the 1-2 s fault transient.
PAPER_WINDOW = 10
#: The 20 dB SNR noise of Table 8 as the main row: each channel's own power, and at least the
#: small-UAV IMU's noise on every channel, so a channel with no signal is not noiseless.
PAPER_NOISE = ImuModel(snr_db=PAPER_SNR_DB, noise_floor_std=SMALL_UAV_NOISE_STD)
#: Its variants, extra rows: the SNR rule alone, and the SNR of all six channels together.
NOISE_VARIANTS = {
    'no_floor': ImuModel(snr_db=PAPER_SNR_DB),
    'snr_of_all_channels': ImuModel(snr_db=PAPER_SNR_DB, snr_reference='all'),
}
#: Share of each class held out, last in time, by the time-blocked split.
BLOCKED_TEST_SHARE = 0.2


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
        self.measurements: dict[str, dict] = {}
        self._fits: dict[tuple, SVMClassifier] = {}
        self._start_s = time.perf_counter()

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

    def _fit(self, data: Dataset, split: str, train: Dataset, sigma: float, C: float):
        """The SVM on ``train`` (the ``split`` part of ``data``), fitted once per data, split
        and hyperparameters: a tuned case whose optimum is the untuned point reuses its fit."""
        key = (id(data), split, float(sigma), float(C))
        if key not in self._fits:
            self._fits[key] = SVMClassifier(sigma, C, random_state=self.config.seed).fit(
                train.X, train.y
            )
        return self._fits[key]

    def split_blocked(self, data: Dataset) -> tuple[Dataset, Dataset]:
        """Each class's last :data:`BLOCKED_TEST_SHARE` in time as the test set: the test
        samples' neighbours are test samples too (bar one boundary per class and flight)."""
        test = np.zeros(len(data), dtype=bool)
        for g in np.unique(data.groups):
            for label in np.unique(data.y):
                idx = np.flatnonzero((data.groups == g) & (data.y == label))
                idx = idx[np.argsort(data.t_s[idx], kind='stable')]
                test[idx[len(idx) - round(BLOCKED_TEST_SHARE * len(idx)) :]] = True
        return data.subset(~test), data.subset(test)

    def conditions(self, key: str, filter_kind: str = 'none') -> dict:
        """What flight ``key`` was flown in, in the report's terms (compared with the
        paper's conditions there)."""
        sc = self.flights[key].scenario
        imu = sc.imu
        if imu.snr_db is None:
            noise = 'none' if imu.noise_std is None else 'fixed std'
        else:
            noise = f'{imu.snr_db:g} dB SNR ({imu.snr_reference}'
            noise += ', floor)' if imu.noise_floor_std is not None else ')'
        loop = 'open'
        if sc.controller is not None:
            loop = 'closed (lateral LQR)' if 'aileron' in key else 'closed (elevator LQR)'
        return {
            'airspeed_mps': sc.airspeed_mps,
            'turbulence': sc.turbulence,
            'loop': loop,
            'excitation': 'aileron doublets' if sc.maneuvers else 'none',
            'noise': noise,
            'filter': filter_kind,
        }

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
        conditions: dict | None = None,
        hyper: tuple[float, float] | None = None,
    ) -> Case:
        """Split, (tune,) fit, score one case; ``full`` is the time-ordered flight for the
        detection delay (None for the isolator); ``hyper`` fixes (sigma, C) instead of the
        defaults. The time-blocked F1 refits the same sigma and C on the blocked training
        part."""
        c = self.config
        train, test = self.split(data)
        result = None
        sigma, C = (1.0, 1.0) if hyper is None else hyper
        if tuned:
            result = tune(
                train.X,
                train.y,
                n_evaluations=c.n_evaluations,
                seed=c.seed,
                n_jobs=c.n_jobs,
                label=f'{table} {case}',
                bounds=PAPER_BOUNDS,
            )
            sigma, C = result.sigma, result.C
        model = self._fit(data, 'random', train, sigma, C)
        # the tuned optimum's loss is the same 10-fold CV loss (same folds), already computed
        cv = (
            result.loss
            if result
            else kfold_loss(train.X, train.y, sigma, C, None, 10, c.seed, c.n_jobs)
        )
        row = self.score(table, case, model, test, full, positive, conditions)
        row['cv_error'] = cv
        b_train, b_test = self.split_blocked(data)
        blocked = self._fit(data, 'blocked', b_train, sigma, C)
        row['f1_blocked'] = f1_score(
            paper_confusion(b_test.y, blocked.predict(b_test.X), positive)
        )
        found = Case(row, model, data, result)
        (self.extra if extra else self.cases)[(table, case)] = found
        self.progress(f'[{time.perf_counter() - self._start_s:6.1f} s] ' + _row_line(row))
        return found

    def score(
        self,
        table: str,
        case: str,
        model: SVMClassifier,
        test: Dataset,
        full: Dataset | None,
        positive: int = 0,
        conditions: dict | None = None,
        blocked_test: Dataset | None = None,
    ) -> dict:
        """The row of ``model`` on ``test`` (no cv_error; ``f1_blocked`` on ``blocked_test``
        when given, the fitted cases set their own)."""
        cm = paper_confusion(test.y, model.predict(test.X), positive)
        trivial = paper_confusion(test.y, np.full(len(test), positive), positive)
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
            'f1_trivial': f1_score(trivial),
            'f1_blocked': None
            if blocked_test is None
            else f1_score(
                paper_confusion(blocked_test.y, model.predict(blocked_test.X), positive)
            ),
            'conditions': conditions or {},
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
            key = f'elevator_loe{loe * 100:.0f}'
            d = flight_dataset(self.flight(key, 'elevator', loe))
            cond = self.conditions(key)
            self.fit_case(
                'table3_elevator_untuned', f'loe_{loe * 100:.0f}', d, full=d, conditions=cond
            )

    def test2_aileron(self) -> None:
        """Tables 4 and 5: aileron LOE 10/15/20%, untuned and tuned."""
        for loe in (0.10, 0.15, 0.20):
            key = f'aileron_loe{loe * 100:.0f}'
            d = flight_dataset(self.flight(key, 'aileron', loe))
            cond = self.conditions(key)
            case = f'loe_{loe * 100:.0f}'
            self.fit_case('table4_aileron_untuned', case, d, full=d, conditions=cond)
            self.fit_case('table5_aileron_tuned', case, d, True, full=d, conditions=cond)

    def test3_cross_and_isolator(self) -> None:
        """Table 6 (each detector on the other surface's data) and Table 7 (the isolator on
        the faulty segments of elevator 50% and aileron 15%; label 0 = elevator).

        Table 6 runs in calm air as the paper's flights: an aileron 15% flight without
        turbulence and its model, with Table 5's tuned sigma and C for the same LOE (a
        Bayesian search of its own costs 90 s of the run's 300 s budget); the Table 5 (light
        turbulence) pair is the extra row."""
        elev = self.cases[('table3_elevator_untuned', 'loe_50')]
        ail_turb = self.cases[('table5_aileron_tuned', 'loe_15')]
        key = 'aileron_loe15_calm'
        calm = flight_dataset(self.flight(key, 'aileron', 0.15, turbulence='none'))
        ail_calm = self.fit_case(
            'table6_cross_correlation',
            'aileron_model_loe15_calm',
            calm,
            full=calm,
            extra=True,
            conditions=self.conditions(key),
            hyper=(ail_turb.row['sigma'], ail_turb.row['C']),
        )
        table = 'table6_cross_correlation'
        for suffix, ail, ail_key, extra in (
            ('', ail_calm, key, False),
            ('_light_turbulence', ail_turb, 'aileron_loe15', True),
        ):
            for case, model, other, other_key in (
                ('elevator_model_loe50_on_aileron_loe15_data', elev.model, ail.data, ail_key),
                (
                    'aileron_model_loe15_on_elevator_loe50_data',
                    ail.model,
                    elev.data,
                    'elevator_loe50',
                ),
            ):
                _, test = self.split(other)
                _, blocked = self.split_blocked(other)
                cond = {**self.conditions(ail_key), 'applied_to': other_key}
                row = self.score(table, case + suffix, model, test, other, 0, cond, blocked)
                row['case'] = case + suffix
                (self.extra if extra else self.cases)[(table, case + suffix)] = Case(
                    row, model, other
                )
                self.progress(f'[{time.perf_counter() - self._start_s:6.1f} s] ' + _row_line(row))
        self.extra.pop((table, 'aileron_model_loe15_calm'), None)  # a step, not a row
        e = flight_dataset(self.flights['elevator_loe50'], segment='faulty')
        a = flight_dataset(self.flights['aileron_loe15'], segment='faulty', group=1)
        iso = concatenate(
            [e.relabelled(np.zeros(len(e), int)), a.relabelled(np.ones(len(a), int))]
        )
        cond = self.conditions('aileron_loe15')
        self.fit_case('table7_isolator', 'untuned', iso, conditions=cond)
        self.fit_case('table7_isolator', 'tuned', iso, tuned=True, conditions=cond)

    def test4_noise(self) -> None:
        """Table 8: elevator 50% with 20 dB SNR noise: raw, moving mean, moving mean tuned,
        with :data:`PAPER_NOISE`; the noise variants and the causal moving mean beside
        MATLAB's centred one (extra rows)."""
        w = self.config.window
        table = 'table8_noise_snr20_elevator_loe50'
        key = 'elevator_loe50_snr20'
        f = self.flight(key, 'elevator', 0.5, imu=PAPER_NOISE)
        raw, centred = flight_dataset(f), flight_dataset(f, 'centred', w)
        causal = flight_dataset(f, 'causal', w)
        cond = self.conditions(key)
        mm = {**cond, 'filter': f'centred moving mean, {w} samples'}
        cm = {**cond, 'filter': f'causal moving mean, {w} samples'}
        self.fit_case(table, 'untuned_no_filter', raw, full=raw, conditions=cond)
        self.fit_case(table, 'untuned_moving_mean', centred, full=centred, conditions=mm)
        self.fit_case(table, 'tuned_moving_mean', centred, True, full=centred, conditions=mm)
        self.fit_case(
            table, 'untuned_causal_moving_mean', causal, full=causal, extra=True, conditions=cm
        )
        self.fit_case(
            table, 'tuned_causal_moving_mean', causal, True, full=causal, extra=True, conditions=cm
        )
        for name, imu in NOISE_VARIANTS.items():
            vkey = f'{key}_{name}'
            fv = self.flight(vkey, 'elevator', 0.5, imu=imu)
            vraw, vmm = flight_dataset(fv), flight_dataset(fv, 'centred', w)
            vcond = self.conditions(vkey)
            self.fit_case(
                table, f'untuned_no_filter_{name}', vraw, full=vraw, extra=True, conditions=vcond
            )
            self.fit_case(
                table,
                f'untuned_moving_mean_{name}',
                vmm,
                full=vmm,
                extra=True,
                conditions={**vcond, 'filter': mm['filter']},
            )

    def test5_closed_loop(self) -> None:
        """Tables 9 and 10: the tuned closed-loop model, and the open-loop model (Table 3,
        50%) on a closed-loop flight. Table 10's flight is at the open-loop model's 15 m/s
        (the paper's models share their nominal point); at 14 m/s (Table 9's) an extra row."""
        key = 'elevator_loe50_closed'
        d = flight_dataset(self.flight(key, 'elevator', 0.5, closed_loop=True))
        self.fit_case(
            'table9_closed_loop_elevator_loe50_tuned',
            '',
            d,
            True,
            full=d,
            conditions=self.conditions(key),
        )
        open_model = self.cases[('table3_elevator_untuned', 'loe_50')].model
        table = 'table10_open_loop_model_on_closed_loop_data'
        key15 = 'elevator_loe50_closed_15mps'
        d15 = flight_dataset(
            self.flight(key15, 'elevator', 0.5, closed_loop=True, airspeed_mps=CRUISE_SPEED_MPS)
        )
        for case, data, k, extra in (
            ('', d15, key15, False),
            (f'at_{CLOSED_LOOP_SPEED_MPS:g}_mps', d, key, True),
        ):
            _, test = self.split(data)
            _, blocked = self.split_blocked(data)
            row = self.score(table, case, open_model, test, data, 0, self.conditions(k), blocked)
            (self.extra if extra else self.cases)[(table, case)] = Case(row, open_model, data)
            self.progress(f'[{time.perf_counter() - self._start_s:6.1f} s] ' + _row_line(row))

    def aileron_still(self) -> dict:
        """What an aileron LOE does to a calm open-loop flight with the aileron still at its
        0 deg trim (the paper's aileron test): the largest |p| after the fault, with and
        without it."""
        c = self.config
        out = {}
        for loe in (0.0, 0.15):
            sc = paper_scenario(
                'aileron',
                loe,
                fault_time_s=c.fault_time_s,
                duration_s=c.duration_s,
                controller=None,
                maneuvers=(),
                turbulence='none',
                seed=c.seed,
            )
            f = simulate(sc)
            after = f.t_s >= c.fault_time_s
            out[f'max_abs_p_radps_after_fault_loe{loe * 100:.0f}'] = float(
                np.abs(f.imu_clean[after, 3]).max()
            )
        return out

    def run(self) -> Reproduction:
        """All five tests."""
        self.test1_elevator()
        self.test2_aileron()
        self.test3_cross_and_isolator()
        self.test4_noise()
        self.test5_closed_loop()
        self.measurements = {'aileron_still_open_loop': self.aileron_still()}
        return self

    def results(self) -> dict:
        """``{"config", "rows", "extra_rows"}``, JSON-ready."""
        return {
            'config': asdict(self.config),
            'rows': [c.row for c in self.cases.values()],
            'extra_rows': [c.row for c in self.extra.values()],
            'measurements': self.measurements,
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
