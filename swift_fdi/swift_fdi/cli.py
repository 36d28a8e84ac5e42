"""The ``swift-fdi`` command line: ``demo`` the node graph with a fault injected, ``inject`` a
fault into a running graph, ``simulate`` one flight, ``figures`` of the paper's flights,
``train`` the monitors' models, ``tune`` an SVM on one flight, ``reproduce`` the paper.

Errors in the input end the command with one readable line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
import json
from pathlib import Path
import sys
import time

import numpy as np
from swift_msgs_py.names import FAULTABLE_SURFACES
from swift_sim.actuators import FAULT_KINDS, Fault
from swift_sim.airframe import SURFACES
from swift_sim.imu import ImuModel
from swift_sim.scenario import PAPER_DURATION_S, PAPER_FAULT_TIME_S, Scenario
from swift_sim.turbulence import TURBULENCE_LEVELS

CONTROLLERS = ('none', 'lqr', 'elevator', 'lateral')


def _build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='swift-fdi', description='SWIFT UAV actuator fault detection and isolation.'
    )
    sub = parser.add_subparsers(dest='command', required=True)

    sim = sub.add_parser('simulate', help='fly one scenario and save it (.npz) with plots')
    sim.add_argument('--out', required=True, help='output .npz file')
    sim.add_argument('--duration', type=float, default=PAPER_DURATION_S, help='s')
    sim.add_argument('--surface', choices=SURFACES, help='surface to fail (default: no fault)')
    sim.add_argument('--kind', default='loe', choices=[k for k in FAULT_KINDS if k != 'none'])
    sim.add_argument(
        '--value', type=float, default=0.5, help='LOE 0..1, stuck/bias rad, hard-over +-1'
    )
    sim.add_argument('--at', type=float, default=PAPER_FAULT_TIME_S, help='fault time, s')
    sim.add_argument('--controller', choices=CONTROLLERS, default='none')
    sim.add_argument('--airspeed', type=float, default=None, help='trim airspeed, m/s')
    sim.add_argument('--turbulence', choices=TURBULENCE_LEVELS, default='none')
    sim.add_argument('--snr-db', type=float, default=None, help='IMU noise SNR, dB')
    sim.add_argument('--output-rate', type=float, default=50.0, help='recorded rate, Hz')
    sim.add_argument('--no-maneuvers', action='store_true', help='hold trim, no pilot inputs')
    sim.add_argument('--seed', type=int, default=0)
    sim.add_argument('--plot', action='store_true', help='write PNG plots beside the file')

    demo = sub.add_parser(
        'demo', help='the SIL graph over DDS, a fault injected through the service, a summary'
    )
    demo.add_argument('--out', default='demo_out', help='folder for the plot and summary')
    demo.add_argument('--bag', default=None, help='rosbag2 folder to record (default: '
                      'bags/demo_<time>)')  # fmt: skip
    demo.add_argument('--surface', choices=FAULTABLE_SURFACES, help='default elevator')
    demo.add_argument('--loe', type=float, help='loss of effectiveness, 0..1 (default 0.5)')
    demo.add_argument('--at', type=float, help='fault time, sim s (default 120)')
    demo.add_argument('--until', type=float, help='fly until this sim time, s (default 150)')
    demo.add_argument('--rtf', type=float, help='real-time factor, an upper bound (default 10)')
    demo.add_argument('--turbulence', choices=TURBULENCE_LEVELS)
    demo.add_argument('--seed', type=int)
    demo.add_argument('--models', help='model folder (default: the shipped models)')

    inject = sub.add_parser(
        'inject', help='inject (or clear, --loe 0) a fault in a running graph via the service'
    )
    inject.add_argument('--surface', required=True, help=f'one of {list(FAULTABLE_SURFACES)}')
    inject.add_argument('--loe', type=float, default=None, help='loss of effectiveness, 0..1')
    inject.add_argument('--at', type=float, default=None, help='start time, sim s (default now)')
    inject.add_argument('--kind', default=None, help='loe (default), stuck, bias, hard_over')
    inject.add_argument('--value', type=float, default=None, help='for stuck/bias/hard_over')
    inject.add_argument('--timeout', type=float, default=10.0, help='wait for the service, s')

    figures = sub.add_parser('figures', help="simulate the paper's flights and plot them")
    figures.add_argument('--out', default='figures_out', help='output folder')

    train = sub.add_parser(
        'train', help="train the monitors' models (elevator, aileron, isolator) + manifest"
    )
    train.add_argument('--out', required=True, help='model folder (replaced whole)')
    train.add_argument('--quick', action='store_true', help='60 s flights, 4 BO evaluations')
    _common(train)

    tune = sub.add_parser('tune', help='Bayesian optimisation of sigma and C on one flight')
    tune.add_argument('--flight', required=True, help='flight .npz (swift-fdi simulate)')
    tune.add_argument('--out', required=True, help='output folder')
    tune.add_argument('--filter', choices=('none', 'centred', 'causal'), default='none')
    tune.add_argument(
        '--window', type=int, default=None, help="moving-mean window, samples (the paper's 10)"
    )
    _common(tune)

    replay = sub.add_parser(
        'replay', help="a recorded bag's Imu stream through the monitors, offline (no DDS)"
    )
    replay.add_argument('bag', help='rosbag2 folder (MCAP or sqlite3) or ROS 1 .bag file')
    replay.add_argument('--topic', help='the sensor_msgs/Imu topic (default: the only one, '
                        'or /swift/imu)')  # fmt: skip
    replay.add_argument('--models', help='model folder (default: the shipped models)')
    replay.add_argument('--out', help='write replay.csv, replay.png and a diagnostics bag here')
    replay.add_argument(
        '--frame', choices=('flu', 'frd'), help='the axes of an Imu frame_id other than '
        'base_link (FLU) or base_link_frd (FRD), e.g. imu_link'
    )  # fmt: skip
    replay.add_argument('--resample', action='store_true', help="interpolate to the models' rate")

    play = sub.add_parser(
        'play', help='publish a rosbag2 into a running graph with its timing and /clock'
    )
    play.add_argument('bag', help='rosbag2 folder (MCAP or sqlite3)')
    play.add_argument('--rate', type=float, default=1.0, help='playback speed (default 1)')
    play.add_argument('--topics', nargs='+', help='topics to play (default: all)')
    play.add_argument('--remap', nargs='+', default=[], metavar='FROM:=TO',
                      help='publish a recorded topic under another name')  # fmt: skip
    play.add_argument('--no-clock', action='store_true', help='do not publish /clock')
    play.add_argument('--wait-for-subscribers', nargs='+', default=[], metavar='TOPIC',
                      help='start once these recorded topics have a subscriber')  # fmt: skip
    play.add_argument('--wait-timeout', type=float, default=30.0, help='s (default 30)')

    imp = sub.add_parser(
        'import-alfa', help='convert ALFA flights (CSV folders) into rosbag2 folders'
    )
    imp.add_argument('path', help='one ALFA flight folder, or a folder of them')
    imp.add_argument('--out', required=True, help='folder for the bags (one per flight)')
    imp.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap')

    ae = sub.add_parser(
        'alfa-eval', help='the health monitors on ALFA flights, leave one flight out'
    )
    ae.add_argument('path', help='ALFA flights: CSV folders or converted bags (or one flight)')
    ae.add_argument('--out', default='alfa_eval_out', help='report, JSON and plots')
    ae.add_argument('--no-baseline', action='store_true', help="skip the paper's SVM row")

    cal = sub.add_parser(
        'calibrate-response', help="the control_response node's thresholds, from simulated "
        'fault-free flights'
    )  # fmt: skip
    cal.add_argument('--out', required=True, help='the JSON file (in a model folder)')

    samples = sub.add_parser(
        'sample-bags', help='record the SIL sample bags (and convert ALFA flights) into a folder'
    )
    samples.add_argument('--out', default='bags', help='folder (default bags/); existing '
                         'bags are kept')  # fmt: skip
    samples.add_argument('--alfa', help='the ALFA data folder, to convert the shipped flights')

    record = sub.add_parser(
        'record', help="record the graph's topics to a crash-safe split rosbag2 (Ctrl-C stops)"
    )
    record.add_argument('bag', help='rosbag2 folder to create')
    record.add_argument('--topics', nargs='+', help='graph topics (default: all but /clock)')
    record.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap')
    record.add_argument('--split-duration', type=float, default=10.0,
                        help='close a piece every this many seconds (default 10)')  # fmt: skip
    record.add_argument(
        '--split-size', type=float, default=0.0, help='... or every this many MB (default: none)'
    )
    record.add_argument('--use-sim-time', action='store_true', help='stamp with /clock')

    rep = sub.add_parser('reproduce', help="rerun the paper's five tests, report side by side")
    rep.add_argument('--out', required=True, help='output folder')
    rep.add_argument('--quick', action='store_true', help='short flights, 5 BO evaluations')
    rep.add_argument('--jobs', type=int, default=2, help='parallel workers')
    return parser


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument('--evaluations', type=int, default=None, help='BO evaluations (30)')
    p.add_argument('--seed', type=int, default=0)
    p.add_argument('--jobs', type=int, default=2, help='parallel workers')


def _simulate(args: argparse.Namespace) -> int:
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


def _figures(args: argparse.Namespace) -> int:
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


def _train(args: argparse.Namespace) -> int:
    from swift_fdi.learn.artifacts import save_models
    from swift_fdi.learn.evaluation import run_flight_level
    from swift_fdi.paper.reproduce import ReproduceConfig

    config = ReproduceConfig.quick() if args.quick else ReproduceConfig()
    n_eval = args.evaluations or (4 if args.quick else config.n_evaluations)
    trained, ev = run_flight_level(config.duration_s, n_eval, args.seed, args.jobs)
    info = {
        **trained.settings,
        'training': {'flights': trained.flights, 'command': ' '.join(sys.argv[1:])},
        'tuning': {k: {'sigma': r.sigma, 'C': r.C, 'cv_loss': r.loss, 'grouped': r.grouped}
                   for k, r in trained.tuning.items()},
        'evaluation': ev,
    }  # fmt: skip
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


def _tune(args: argparse.Namespace) -> int:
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
    result = tune(d.X, d.y, n_evaluations=args.evaluations or 30, seed=args.seed,
                  n_jobs=args.jobs)  # fmt: skip
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / 'tuning.json').write_text(json.dumps(result.to_dict(), indent=1, default=float))
    plot = plot_tuning(
        result, out / 'tuning.png', f'Bayesian optimisation, {flight.scenario.name}'
    )
    print(f'sigma {result.sigma:.4g}, C {result.C:.4g}, 10-fold CV loss {result.loss:.4g}')
    print(f'wrote {out / "tuning.json"}, {plot}')
    return 0


def _reproduce(args: argparse.Namespace) -> int:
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
    print(f'wrote {out / "results.json"}, {out / "report.md"} and {len(figures)} figures '
          f'in {results["elapsed_s"]:.0f} s')  # fmt: skip
    return 0


def _demo(args: argparse.Namespace) -> int:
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


def _inject(args: argparse.Namespace) -> int:
    import rclpy
    from swift_msgs_py.inject_fault import refusal_reason

    from swift_fdi.live.graph import GraphObserver

    rclpy.init()
    node = GraphObserver(name='swift_fdi_inject')
    try:
        results = node.inject(args.surface, args.loe, args.at, args.kind, args.value,
                              timeout_s=args.timeout)  # fmt: skip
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


def _replay(args: argparse.Namespace) -> int:
    from swift_fdi.offline.replay import replay_bag, write_outputs

    t0 = time.perf_counter()
    replay = replay_bag(args.bag, args.topic, args.models, args.frame, args.resample)
    wall = time.perf_counter() - t0
    for line in replay.summary_lines():
        print(line)
    print(f'  replayed in {wall:.2f} s ({len(replay.t_s) / wall:,.0f} samples/s)')
    if args.out:
        for kind, path in write_outputs(replay, Path(args.out)).items():
            print(f'{kind}: {path}')
    return 0


def _play(args: argparse.Namespace) -> int:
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


def _import_alfa(args: argparse.Namespace) -> int:
    from swift_fdi.alfa.flights import CITATION, import_flights

    import_flights(args.path, args.out, args.storage)
    print(f'data: the ALFA dataset; cite {CITATION}')
    return 0


def _alfa_eval(args: argparse.Namespace) -> int:
    from swift_fdi.alfa.baseline import svm_baseline
    from swift_fdi.alfa.flights import flight_folders, load_flight
    from swift_fdi.alfa.report import write_report
    from swift_fdi.alfa.score import evaluate

    report, results = evaluate(args.path)
    baseline = None
    if not args.no_baseline:
        flights = [load_flight(p) for p in flight_folders(args.path, alfa_only=True)]
        baseline = svm_baseline(flights)
    paths = write_report(report, results, baseline, Path(args.out))
    print(paths['markdown'].read_text().split('\n\nHeadline')[0])
    for kind, path in paths.items():
        print(f'{kind}: {path}')
    return 0


def _calibrate_response(args: argparse.Namespace) -> int:
    from swift_fdi.core.control_response import save_params
    from swift_fdi.learn.calibrate_response import CALIBRATION_SEEDS, calibrate, simulated_flights

    print(f'flying {len(CALIBRATION_SEEDS)} fault-free flights (seeds {CALIBRATION_SEEDS})')
    params = calibrate(simulated_flights(CALIBRATION_SEEDS))
    note = f'swift-fdi calibrate-response: fault-free LQR flights, seeds {CALIBRATION_SEEDS}'
    print(f'thresholds {params.threshold}: {save_params(params, args.out, note)}')
    return 0


def _sample_bags(args: argparse.Namespace) -> int:
    from swift_fdi.live.sample_bags import make_sample_bags

    make_sample_bags(Path(args.out), Path(args.alfa) if args.alfa else None)
    return 0


def _record(args: argparse.Namespace) -> int:
    from swift_fdi.nodes.bag_recorder_node import DEFAULT_TOPICS
    from swift_fdi.nodes.bag_recorder_node import main as recorder_main

    topics = args.topics or DEFAULT_TOPICS
    ros_args = [
        '--ros-args',
        '-p', f'path:={args.bag}',
        '-p', f'topics:={json.dumps(topics)}',
        '-p', f'storage:={args.storage}',
        '-p', f'split_duration_s:={float(args.split_duration)}',
        '-p', f'split_size_mb:={float(args.split_size)}',
        '-p', f'use_sim_time:={str(args.use_sim_time).lower()}',
    ]  # fmt: skip
    return recorder_main(ros_args)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``swift-fdi``."""
    args = _build_parser().parse_args(argv)
    try:
        if args.command == 'simulate':
            return _simulate(args)
        if args.command == 'demo':
            return _demo(args)
        if args.command == 'inject':
            return _inject(args)
        if args.command == 'figures':
            return _figures(args)
        if args.command == 'train':
            return _train(args)
        if args.command == 'tune':
            return _tune(args)
        if args.command == 'reproduce':
            return _reproduce(args)
        if args.command == 'replay':
            return _replay(args)
        if args.command == 'record':
            return _record(args)
        if args.command == 'play':
            return _play(args)
        if args.command == 'import-alfa':
            return _import_alfa(args)
        if args.command == 'sample-bags':
            return _sample_bags(args)
        if args.command == 'alfa-eval':
            return _alfa_eval(args)
        if args.command == 'calibrate-response':
            return _calibrate_response(args)
    except (ValueError, RuntimeError, OSError) as exc:
        print(f'swift-fdi {args.command}: error: {exc}', file=sys.stderr)
        return 2
    return 2


if __name__ == '__main__':
    sys.exit(main())
