"""The work of each ``swift-fdi`` subcommand, one ``do_<command>(args)`` each: the parsed
arguments in, an exit status out. :mod:`swift_fdi.cli` parses and dispatches; errors in the
input are raised as ValueError (or OSError, RuntimeError) and become one line there.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
import sys
import time

import numpy as np
from swift_msgs_py.faults import Fault
from swift_sim.imu import ImuModel
from swift_sim.scenario import Scenario


def do_simulate(args: argparse.Namespace) -> int:
    from swift_control.lqr import design_controller
    from swift_sim.flight import simulate
    from swift_sim.scenario import CLOSED_LOOP_SPEED_MPS, CRUISE_SPEED_MPS

    closed = args.controller != 'none'
    airspeed = args.airspeed or (CLOSED_LOOP_SPEED_MPS if closed else CRUISE_SPEED_MPS)
    faults = (Fault(args.surface, args.kind, args.at, args.value),) if args.surface else ()
    controller = design_controller(args.controller, airspeed) if closed else None
    scenario = Scenario(
        duration_s=args.duration,
        output_rate_hz=args.output_rate,
        airspeed_mps=airspeed,
        faults=faults,
        maneuvers=() if args.no_maneuvers else None,
        turbulence=args.turbulence,
        imu=ImuModel(snr_db=args.snr_db),
        seed=args.seed,
        controller=controller,
        name=Path(args.out).stem,
    )
    flight = simulate(scenario)
    path = flight.save(args.out)
    print(f'{path}: {len(flight)} samples, status {flight.status}, ends {flight.end_time_s:.2f} s')
    if args.plot:
        from swift_fdi.paper.plots import plot_dynamics, plot_imu, plot_surface

        stem = path.with_suffix('')
        for p in (
            plot_imu(flight, f'{stem}_imu.png'),
            plot_dynamics(flight, f'{stem}_dynamics.png'),
            plot_surface([flight], ['actual'], f'{stem}_elevator.png', title='elevator'),
        ):
            print(f'plot: {p}')
    return 0 if flight.ok else 1


def do_figures(args: argparse.Namespace) -> int:
    from swift_sim.flight import simulate
    from swift_sim.scenario import CLOSED_LOOP_SPEED_MPS, CRUISE_SPEED_MPS
    from swift_sim.trim import trim

    from swift_fdi.paper.plots import plot_dynamics, plot_imu, plot_surface
    from swift_fdi.paper.scenarios import paper_scenario

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t_open = trim(CRUISE_SPEED_MPS)
    t_closed = trim(CLOSED_LOOP_SPEED_MPS)
    print(
        f'trim elevator at {CRUISE_SPEED_MPS:g} m/s: {t_open.elevator_deg:+.3f} deg '
        f'(paper, open loop: +1.476 deg)'
    )
    print(
        f'trim elevator at {CLOSED_LOOP_SPEED_MPS:g} m/s: {t_closed.elevator_deg:+.3f} deg '
        f'(paper, closed-loop trim point: -10.824 deg)'
    )
    from swift_control.linearisation import lateral_modes, linearise, longitudinal_modes

    for mode in longitudinal_modes(linearise(t_open)) + lateral_modes(linearise(t_open)):
        kind = 'unstable' if mode.eigenvalue.real > 0 else 'stable'
        osc = f', period {mode.period_s:.2f} s' if mode.eigenvalue.imag else ''
        print(
            f'open-loop mode at {CRUISE_SPEED_MPS:g} m/s: {mode.name:12s} '
            f'wn {mode.wn_radps:.3f} rad/s, zeta {mode.zeta:+.3f}{osc}, {kind}, '
            f'time to half/double {mode.time_to_half_or_double_s:.2f} s'
        )
    open_loop = {loe: simulate(paper_scenario('elevator', loe)) for loe in (0.25, 0.5, 0.75)}
    closed = simulate(paper_scenario('elevator', 0.5, closed_loop=True))
    written = [
        plot_surface(
            list(open_loop.values()),
            [f'{round(k * 100)}% LOE' for k in open_loop],
            out / 'fig06_elevator_actual_open_loop.png',
            title='Actual elevator, open loop (paper Fig. 6)',
        ),
        plot_imu(open_loop[0.5], out / 'fig07_08_imu_elevator50_open_loop.png'),
        plot_dynamics(open_loop[0.5], out / 'fig09_dynamics_elevator50_open_loop.png'),
        plot_surface(
            [closed],
            ['50% LOE, LQR'],
            out / 'fig18_elevator_actual_closed_loop.png',
            title='Actual elevator, closed loop (paper Fig. 18)',
        ),
        plot_dynamics(closed, out / 'dynamics_elevator50_closed_loop.png'),
    ]
    flights = {f'open_loop_loe{round(k * 100)}': v for k, v in open_loop.items()}
    flights['closed_loop_loe50'] = closed
    summary = {n: {'status': f.status, 'end_time_s': f.end_time_s} for n, f in flights.items()}
    for name in ('open_loop_loe50', 'closed_loop_loe50'):
        written.append(flights[name].save(out / f'{name}.npz'))
    (out / 'summary.json').write_text(json.dumps(summary, indent=1))
    for name, s in summary.items():
        print(f'{name}: {s["status"]}, {s["end_time_s"]:.1f} s')
    for p in written:
        print(f'wrote {p}')
    return 0


def do_train(args: argparse.Namespace) -> int:
    from swift_fdi.learn.artifacts import save_models

    if getattr(args, 'features', 'imu') == 'innovation':
        return _train_residual(args, save_models)
    from swift_fdi.learn.evaluation import run_flight_level
    from swift_fdi.paper.reproduce import ReproduceConfig

    config = ReproduceConfig.quick() if args.quick else ReproduceConfig()
    n_eval = args.evaluations or (4 if args.quick else config.n_evaluations)
    trained, ev = run_flight_level(config.duration_s, n_eval, args.seed, args.jobs)
    info = _manifest_info(trained, ev)
    path = save_models(trained.models, args.out, info)
    k = ev['persistence_samples']
    for name in ('elevator', 'aileron'):
        e = ev[name]
        print(
            f'{name}: unseen-flight F1 {e["f1"]:.4f}, missed detections '
            f'{e["missed_detection_rate"]:.3f}, missed flights {e[f"missed_flights_k{k}"]}, '
            f'false alarms {e[f"false_alarms_per_hour_k{k}"]:.1f}/h, delay median '
            f'{e[f"delay_median_s_k{k}"] or float("nan"):.2f} s'
        )
    print(f'isolator: unseen-flight accuracy {ev["isolator"]["accuracy"]:.3f}')
    print(f'wrote {path}/manifest.json')
    return 0


def _manifest_info(trained, ev: dict) -> dict:
    """What a trained set's manifest records beside its models: settings, training flights
    and command, tuning results, the evaluation ``ev``."""
    return {
        **trained.settings,
        'training': {'flights': trained.flights, 'command': ' '.join(sys.argv[1:])},
        'tuning': {
            k: {'sigma': r.sigma, 'C': r.C, 'cv_loss': r.loss, 'grouped': r.grouped}
            for k, r in trained.tuning.items()
        },
        'evaluation': ev,
    }


def _train_residual(args: argparse.Namespace, save_models) -> int:
    """``swift-fdi train --features innovation``: the residual SVMs
    (:mod:`swift_fdi.learn.residual_training`), evaluated on unseen development flights."""
    from swift_fdi.learn import residual_training as rt

    _check_budget(args.budget)  # before hours of work, not after
    n_eval = args.evaluations or (4 if args.quick else rt.N_EVALUATIONS)
    specs = rt.residual_plan(rt.TRAINING_SEED)
    tests = rt.residual_plan(rt.EVALUATION_SEED)
    if args.quick:  # one condition's flights each
        specs, tests = specs[: len(rt.CELLS)], tests[len(rt.CELLS) * 3 : len(rt.CELLS) * 4]
    print(f'flying {len(specs)} training and {len(tests)} evaluation flights', flush=True)
    flights = rt.fly_features(specs, 'innovation', args.jobs)
    unseen = rt.fly_features(tests, 'innovation', args.jobs)
    trained = rt.train_residual_monitors(flights, n_eval, args.seed, args.jobs)
    p1 = {s: trained.models[s].fast_posterior().p1_batch for s in ('elevator', 'aileron')}
    hours = 0.2 if args.quick else None
    rules = _calibrate_alarm(p1, unseen, hours, args.budget, args.jobs)
    ev = rt.evaluate_residual(trained.models, unseen, rules)
    info = _manifest_info(trained, ev)
    path = save_models(trained.models, args.out, info, 'innovation', rules)
    for name in ('elevator', 'aileron'):
        e = ev[name]
        delay = e['delay_median_s']
        print(
            f'{e["found"]} of {e["faults"]} unseen {name} faults found, median delay '
            f'{float("nan") if delay is None else delay:.2f} s, {e["false_alarms"]} false '
            f'alarms in {e["nominal_hours"]:.2f} h, alarms on {e["other_surface_alarms"]} '
            f'other-surface faults (threshold, persistence by turbulence: {e["alarm_rule"]})'
        )
    print(f'isolator: unseen-flight accuracy {ev["isolator"]["accuracy"]:.3f}')
    print(f'wrote {path}/manifest.json')
    return 0


def _calibrate_alarm(
    p1: dict,
    evaluation: list[dict],
    hours: float | None,
    budget: float | None,
    jobs: int,
    features: str = 'innovation',
) -> dict[str, dict]:
    """Each detector's alarm rule from the false-alarm budget
    (:mod:`swift_fdi.learn.alarm_rule`): calibration flights flown here with the ``features``
    the models classify, the delays judged on ``evaluation`` (unseen development flights)."""
    from swift_fdi.learn import alarm_rule as ar
    from swift_fdi.learn import residual_training as rt

    hours = _calibration_hours(hours)
    budget = _check_budget(budget)
    specs = ar.calibration_plan(hours)
    print(f'flying {len(specs)} nominal calibration flights ({hours:g} h a turbulence level)',
          flush=True)  # fmt: skip
    calibration = rt.fly_features(specs, features, jobs)
    return ar.calibrate_detectors(p1, calibration, evaluation, budget)


def _calibration_hours(hours: float | None) -> float:
    """The calibration flight-hours a level asked for (None: the alarm rule's 36), or a
    ValueError naming them before any flight is flown."""
    from swift_fdi.learn.alarm_rule import CALIBRATION_HOURS_PER_LEVEL

    hours = CALIBRATION_HOURS_PER_LEVEL if hours is None else hours
    if not (math.isfinite(hours) and hours > 0):
        raise ValueError(f'--hours must be > 0, got {hours}')
    return hours


def _check_budget(budget: float | None) -> float:
    """The false-alarm budget asked for (None: the project's 0.1 per flight-hour), or a
    ValueError naming it before any flight is flown."""
    from swift_fdi.core.budget import FA_BUDGET_PER_HOUR

    budget = FA_BUDGET_PER_HOUR if budget is None else budget
    if not (math.isfinite(budget) and budget > 0):
        raise ValueError(f'--budget must be > 0 false alarms per flight-hour, got {budget}')
    return budget


def do_calibrate_alarm(args: argparse.Namespace) -> int:
    """``swift-fdi calibrate-alarm``: the SVM detectors' alarm rule from the false-alarm
    budget, written into their manifest (the models unchanged): the residual models' or the
    paper's, on the features their manifest names."""
    from swift_fdi.core.posterior import load_posterior
    from swift_fdi.learn import residual_training as rt
    from swift_fdi.learn.artifacts import write_alarm_rules

    _calibration_hours(args.hours)
    _check_budget(args.budget)
    loaded = {s: load_posterior(args.model_dir, s) for s in ('elevator', 'aileron')}
    features = loaded['elevator'].feature_set  # the manifest's, both models'
    # the residual training's evaluation flights: development seeds neither the residual nor
    # the paper's models were trained on
    tests = rt.residual_plan(rt.EVALUATION_SEED)
    print(f'flying {len(tests)} evaluation flights ({features} features)', flush=True)
    unseen = rt.fly_features(tests, features, args.jobs)
    p1 = {s: d.posterior.p1_batch for s, d in loaded.items()}
    rules = _calibrate_alarm(p1, unseen, args.hours, args.budget, args.jobs, features)
    print(f'wrote {write_alarm_rules(args.model_dir, rules)}')
    return 0


def _alarm_rules(model_dir: str | None, residual_dir: str | None, levels) -> dict:
    """Each SVM detector's (threshold, persistence) by turbulence level, as scored."""
    from swift_fdi.core.posterior import SHIPPED_MODEL_DIRS, load_posterior
    from swift_fdi.scorecard.campaign import SVM_MONITORS

    out = {}
    for features, folder in (('imu', model_dir), ('innovation', residual_dir)):
        for surface, mon in SVM_MONITORS[features].items():
            d = load_posterior(folder or SHIPPED_MODEL_DIRS[features], surface)
            out[mon] = {t: list(d.alarm_rule(t)) for t in levels}
    return out


def do_tune(args: argparse.Namespace) -> int:
    from sklearn.model_selection import train_test_split
    from swift_sim.flight import Flight

    from swift_fdi.learn.features import flight_dataset
    from swift_fdi.learn.tuning import tune
    from swift_fdi.paper.plots import plot_tuning

    flight = Flight.load(args.flight)
    from swift_fdi.paper.reproduce import PAPER_WINDOW

    data = flight_dataset(flight, args.filter, args.window or PAPER_WINDOW)
    train, _ = train_test_split(np.arange(len(data)), test_size=0.2, random_state=args.seed)
    d = data.subset(np.sort(train))
    result = tune(d.X, d.y, n_evaluations=args.evaluations or 30, seed=args.seed, n_jobs=args.jobs)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / 'tuning.json').write_text(json.dumps(result.to_dict(), indent=1, default=float))
    plot = plot_tuning(
        result, out / 'tuning.png', f'Bayesian optimisation, {flight.scenario.name}'
    )
    print(f'sigma {result.sigma:.4g}, C {result.C:.4g}, 10-fold CV loss {result.loss:.4g}')
    print(f'wrote {out / "tuning.json"}, {plot}')
    return 0


def do_reproduce(args: argparse.Namespace) -> int:
    import time

    from swift_fdi.learn.evaluation import run_flight_level
    from swift_fdi.paper.report import render
    from swift_fdi.paper.reproduce import ReproduceConfig, Reproduction, write_figures

    start = time.perf_counter()
    config = (
        ReproduceConfig.quick(n_jobs=args.jobs)
        if args.quick
        else ReproduceConfig(n_jobs=args.jobs)
    )
    rep = Reproduction(config).run()
    out = Path(args.out)
    figures = write_figures(rep, out / 'figures')
    print('flight-level evaluation: training the monitors on their flights')
    _, ev = run_flight_level(config.duration_s, config.n_evaluations, config.seed, config.n_jobs)
    results = {**rep.results(), 'flight_level': ev, 'elapsed_s': time.perf_counter() - start}
    tmp = out / 'results.json.tmp'
    tmp.write_text(json.dumps(results, indent=1, default=float) + '\n')
    tmp.replace(out / 'results.json')
    (out / 'report.md').write_text(render(results))
    print(
        f'wrote {out / "results.json"}, {out / "report.md"} and {len(figures)} figures '
        f'in {results["elapsed_s"]:.0f} s'
    )
    return 0


def do_demo(args: argparse.Namespace) -> int:
    from swift_fdi.live.demo import DemoConfig, run_demo

    given = {
        'surface': args.surface,
        'loss_of_effectiveness': args.loe,
        'fault_time_s': args.at,
        'until_s': args.until,
        'real_time_factor': args.rtf,
        'turbulence': args.turbulence,
        'seed': args.seed,
        'model_dir': args.models,
    }
    cfg = DemoConfig(**{k: v for k, v in given.items() if v is not None})
    bag = Path(args.bag or f'bags/demo_{time.strftime("%Y%m%d_%H%M%S")}')
    summary = run_demo(cfg, Path(args.out), bag)
    return 0 if summary['monitors'][cfg.surface]['first_error_s'] is not None else 1


def _namespace(text: str) -> str:
    """``--namespace`` as an absolute ROS namespace; ValueError in one line if ROS cannot
    name it."""
    from rclpy.exceptions import InvalidNamespaceException
    from rclpy.validate_namespace import validate_namespace

    ns = text if text.startswith('/') else f'/{text}'
    try:
        validate_namespace(ns)
    except InvalidNamespaceException as exc:
        why = str(exc).splitlines()[0].rstrip(':')
        raise ValueError(f'--namespace {text!r}: {why}') from None
    return ns


def do_inject(args: argparse.Namespace) -> int:
    import rclpy
    from swift_msgs_py.inject_fault import refusal_reason

    from swift_fdi.live.graph import GraphObserver

    ns = _namespace(args.namespace)
    rclpy.init()
    node = GraphObserver(name='swift_fdi_inject', namespace=ns)
    try:
        results = node.inject(
            args.surface, args.loe, args.at, args.kind, args.value, timeout_s=args.timeout
        )
    except TimeoutError as exc:
        raise RuntimeError(str(exc)) from None
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    refused = [why for ok, why in results if not ok]
    if refused:
        print(f'swift-fdi inject: refused: {refusal_reason(refused)}', file=sys.stderr)
        return 2
    print(results[0][1])
    return 0


def do_reset(args: argparse.Namespace) -> int:
    import rclpy

    from swift_fdi.live.graph import GraphObserver

    ns = _namespace(args.namespace)
    rclpy.init()
    node = GraphObserver(name='swift_fdi_reset', namespace=ns)
    try:
        results = node.reset_monitors(timeout_s=args.timeout)
    except TimeoutError as exc:
        raise RuntimeError(str(exc)) from None
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    if not results:
        raise RuntimeError(f'no monitor in namespace {ns} offers ~/reset ({args.timeout:g} s)')
    for name, ok, message in results:
        print(f'{name.lstrip("/")}: {message if ok else "refused: " + message}')
    return 0 if all(ok for _, ok, _ in results) else 1


def do_replay(args: argparse.Namespace) -> int:
    from swift_fdi.offline.replay import replay_bag, write_outputs

    t0 = time.perf_counter()
    replay = replay_bag(
        args.bag,
        args.topic,
        args.models,
        args.frame,
        args.resample,
        turbulence=args.turbulence,
        airspeed_mps=args.airspeed,
        latch=args.latch,
    )
    wall = time.perf_counter() - t0
    for line in replay.summary_lines():
        print(line)
    print(f'  replayed in {wall:.2f} s ({len(replay.t_s) / wall:,.0f} samples/s)')
    if args.out:
        for kind, path in write_outputs(replay, Path(args.out)).items():
            print(f'{kind}: {path}')
    return 0


def do_recover_bag(args: argparse.Namespace) -> int:
    from swift_msgs_py.bags import recover_bag

    got = recover_bag(args.bag)
    if not got:
        print(f'{args.bag}: nothing to recover (the bag was closed)')
    for r in got:
        cut = ' (its last record was cut by the kill: left out)' if r.cut_short else ''
        print(f'{args.bag}: recovered {r.file}: {r.messages} messages, {r.span_s:.2f} s{cut}')
    return 0


def do_play(args: argparse.Namespace) -> int:
    import rclpy
    from rclpy.executors import ExternalShutdownException

    from swift_fdi.nodes.bag_player_node import BagPlayer, parse_remaps

    remap = parse_remaps(args.remap)
    rclpy.init()
    player = None
    try:
        player = BagPlayer(args.bag, args.rate, args.topics, remap, not args.no_clock)
        player.wait_for_subscribers(args.wait_for_subscribers, args.wait_timeout)
        t0 = time.monotonic()
        n = player.play(should_stop=lambda: not rclpy.ok())
        print(f'{args.bag}: {n} messages in {time.monotonic() - t0:.1f} s')
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if player is not None:
            player.destroy_node()
        rclpy.try_shutdown()
    return 0


def do_import_alfa(args: argparse.Namespace) -> int:
    from swift_fdi.alfa.flights import CITATION, import_flights

    import_flights(args.path, args.out, args.storage)
    print(f'data: the ALFA dataset; cite {CITATION}')
    return 0


def do_alfa_eval(args: argparse.Namespace) -> int:
    from swift_fdi.alfa.baseline import baselines
    from swift_fdi.alfa.report import write_report
    from swift_fdi.alfa.score import HEADLINE, evaluate, evaluate_split

    if args.learning_curve:
        return _learning_curve(args)
    split = args.train is not None or args.test is not None
    if split and (args.train is None or args.test is None or args.path is not None):
        raise ValueError('give a flights folder (leave one out), or --train and --test')
    if not split and args.path is None:
        raise ValueError('give a flights folder (leave one out), or --train and --test')
    if split:
        report, results = evaluate_split(args.train, args.test)
    else:
        report, results = evaluate(args.path)
    rows = None
    if not args.no_baseline and not split:  # the SVM baselines are leave-one-out rows
        rows = baselines(args.path, results[HEADLINE])
    paths = write_report(report, results, rows, Path(args.out))
    print(paths['markdown'].read_text().split('\n\nHeadline')[0])
    for kind, path in paths.items():
        print(f'{kind}: {path}')
    return 0


def _learning_curve(args: argparse.Namespace) -> int:
    from swift_fdi.alfa.report import _clean, plot_learning_curve
    from swift_fdi.alfa.score import learning_curve

    if args.path is None or args.train is not None or args.test is not None:
        raise ValueError('--learning-curve takes a flights folder, not --train/--test')
    draws = {} if args.draws is None else {'draws': args.draws}
    if args.draws is not None and args.draws < 1:
        raise ValueError(f'--draws {args.draws}: want at least 1 training set per size')
    curve = learning_curve(args.path, tuple(args.sizes), **draws)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / 'learning_curve.json.part'
    tmp.write_text(json.dumps(_clean(curve), indent=1) + '\n')
    tmp.replace(out / 'learning_curve.json')
    plot = plot_learning_curve(curve, out / 'learning_curve.png')
    print('| training flights | draws | scored flights (mean) | accuracy | recall |', end='')
    print(' false-alarm flights |')
    print('|---|---|---|---|---|---|')
    for r in curve['summary']:
        acc, rec = r['accuracy_mean'], r['recall_mean']
        print(
            f'| {r["train_flights"]} | {r["draws"]} | {r["scored_flights_mean"]:.1f} | '
            f'{"-" if acc is None else f"{acc:.2f}"} | {"-" if rec is None else f"{rec:.2f}"} | '
            f'{r["false_alarm_flights_mean"]:.1f} |'
        )
    print(f'wrote {out / "learning_curve.json"} and {plot}')
    return 0


def do_calibrate_response(args: argparse.Namespace) -> int:
    """``swift-fdi calibrate-response``: the control-response thresholds per turbulence
    level from the false-alarm budget (swift_fdi.learn.calibrate_response)."""
    from swift_fdi.core.control_response import save_params
    from swift_fdi.core.residual import ResponseParams
    from swift_fdi.learn import calibrate_response as cr
    from swift_fdi.learn import residual_training as rt
    from swift_fdi.learn.alarm_rule import CALIBRATION_SEED, calibration_plan

    hours = _calibration_hours(args.hours)
    budget = _check_budget(args.budget)
    if args.jobs < 1:
        raise ValueError(f'--jobs must be >= 1, got {args.jobs}')
    out = Path(args.out)
    if not out.parent.is_dir():
        raise ValueError(f'--out {out}: no folder {out.parent}')
    params = ResponseParams(threshold={c.name: 1.0 for c in cr.SIL_CHANNELS}, **cr.DEFAULTS)
    plan = calibration_plan(hours)
    tests = rt.residual_plan(rt.EVALUATION_SEED)
    print(f'flying {len(plan)} calibration flights ({hours:g} h a turbulence level, seeds '
          f'from {CALIBRATION_SEED}) and {len(tests)} evaluation flights (seeds from '
          f'{rt.EVALUATION_SEED})', flush=True)  # fmt: skip
    calibration = cr.fly_scores(plan, params, args.jobs, 'calibration flights')
    evaluation = cr.fly_scores(tests, params, args.jobs, 'evaluation flights')
    params, record = cr.calibrate_budget(calibration, evaluation, budget)
    record.update(seed_first=CALIBRATION_SEED, evaluation_seed_first=rt.EVALUATION_SEED)
    note = (
        'swift-fdi calibrate-response: thresholds per turbulence level from a false-alarm '
        f'budget of {budget:g} per flight-hour on {hours:g} calibration hours a level'
    )
    path = save_params(params, out, note, calibration=record)
    print(f'thresholds {params.threshold_by_turbulence}: {path}')
    return 0


def do_sample_bags(args: argparse.Namespace) -> int:
    from swift_fdi.live.sample_bags import make_sample_bags

    make_sample_bags(Path(args.out), Path(args.alfa) if args.alfa else None)
    return 0


def do_record(args: argparse.Namespace) -> int:
    from swift_fdi.nodes.bag_recorder_node import DEFAULT_TOPICS
    from swift_fdi.nodes.bag_recorder_node import main as recorder_main

    topics = args.topics or DEFAULT_TOPICS
    ros_args = [
        '--ros-args',
        '-p',
        f'path:={args.bag}',
        '-p',
        f'topics:={json.dumps(topics)}',
        '-p',
        f'storage:={args.storage}',
        '-p',
        f'split_duration_s:={float(args.split_duration)}',
        '-p',
        f'split_size_mb:={float(args.split_size)}',
        '-p',
        f'use_sim_time:={str(args.use_sim_time).lower()}',
    ]
    return recorder_main(ros_args)


def do_scorecard(args: argparse.Namespace) -> int:
    import time

    from swift_fdi.scorecard.campaign import run_campaign
    from swift_fdi.scorecard.protocol import QUICK, STANDARD
    from swift_fdi.scorecard.report import check_out_folder, summary_table, write_scorecard
    from swift_fdi.scorecard.scoring import scorecard

    if args.workers < 1:
        raise ValueError(f'--workers must be >= 1, got {args.workers}')
    changes = {
        k: v
        for k, v in {
            'nominal_hours': args.hours,
            'seed_base': args.seed,
            'turbulence': args.turbulence and tuple(args.turbulence),
            'excitation': args.excitation and tuple(args.excitation),
            'kinds': args.kinds and tuple(args.kinds),
            'surfaces': args.surfaces and tuple(args.surfaces),
            'loe_levels': args.loe and tuple(args.loe),
            'airspeeds_mps': args.airspeeds and tuple(args.airspeeds),
            'speed_feedback': args.speed_feedback,
        }.items()
        if v is not None
    }
    protocol = (QUICK if args.quick else STANDARD).with_(**changes)
    out = check_out_folder(args.out)  # before the campaign, not after it
    start = time.perf_counter()
    results = run_campaign(
        protocol,
        args.model_dir or None,
        args.workers,
        args.dask,
        residual_dir=args.residual_model_dir or None,
    )
    card = scorecard(protocol, results)
    card['protocol']['campaign_s'] = time.perf_counter() - start
    card['protocol']['detector_alarm_rules'] = _alarm_rules(
        args.model_dir, args.residual_model_dir, protocol.turbulence
    )
    write_scorecard(card, out)
    print('\n'.join(summary_table(card)))
    took_s = card['protocol']['campaign_s']
    plots = sorted(p.name for p in out.glob('*.png'))
    print(f'wrote {out}/scorecard.json, report.md and {", ".join(plots)} in {took_s:.0f} s')
    return 0


def do_diagnostics(args: argparse.Namespace) -> int:
    from diagnostic_msgs.msg import DiagnosticArray
    import rclpy
    from rclpy.node import Node
    from swift_msgs_py.names import DIAGNOSTICS_AGG_TOPIC
    from swift_msgs_py.qos import DIAGNOSTICS_QOS

    from swift_fdi.core.aggregate import LEVEL_WORDS
    from swift_msgs_py import conversions as cv

    if not args.timeout > 0:
        raise ValueError(f'--timeout must be > 0 s, got {args.timeout}')
    rclpy.init()
    node = Node('swift_fdi_diagnostics')
    got: list = []
    node.create_subscription(DiagnosticArray, DIAGNOSTICS_AGG_TOPIC, got.append, DIAGNOSTICS_QOS)
    try:
        deadline = time.monotonic() + args.timeout
        while not got and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    if not got:
        raise RuntimeError(
            f'no {DIAGNOSTICS_AGG_TOPIC} in {args.timeout:g} s: is a diagnostic_aggregator '
            'running (fdi.launch.xml starts one), in this ROS_DOMAIN_ID?'
        )
    for s in got[-1].status:
        depth = s.name.count('/') - 1
        level = LEVEL_WORDS.get(cv.status_level(s), '?')
        print(
            f'{"  " * depth}{s.name.rsplit("/", 1)[-1]:<{28 - 2 * depth}} {level:<8} {s.message}'
        )
    return 0
