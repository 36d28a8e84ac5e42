"""The ``swift-fdi`` command line: argument parsing and dispatch (the work is in
:mod:`swift_fdi.commands`). Subcommands:

* ``simulate``: fly one scenario, save it (.npz) with plots
* ``figures``: the paper's flights and their figures
* ``train``: the three models the monitor nodes load (``make models``)
* ``tune``: Bayesian optimisation of sigma and C on one flight
* ``reproduce``: the paper's five tests, side by side with its tables
* ``calibrate-response``: the control_response node's thresholds (``make models``)
* ``calibrate-alarm``: the SVM detectors' alarm rule, from the false-alarm budget
* ``demo``: the SIL graph over DDS, a fault injected through the service, a summary
* ``inject``: inject (or clear) a fault in a running graph through the service
* ``reset``: release the monitors' latched alarms in a running graph
* ``recover-bag``: the piece a killed recorder left open, rebuilt from its journal
* ``record``: the graph's topics to a split rosbag2 (the bag_recorder node)
* ``replay``: a recorded bag through the monitors, offline
* ``play``: a bag back into a running graph
* ``import-alfa``: ALFA flights (CSV folders) to rosbag2
* ``alfa-eval``: the monitors on real ALFA flights, leave one flight out
* ``sample-bags``: the sample bags under ``bags/`` (``make bags``)
* ``scorecard``: the Monte Carlo campaign that scores every monitor against the oracle
* ``diagnostics``: the running graph's ``/diagnostics_agg`` tree, once, as text

Errors in the input end the command with one readable line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
import os
import sys

from swift_msgs_py.discovery import discovery_defaults
from swift_msgs_py.faults import FAULT_KINDS
from swift_msgs_py.names import FAULTABLE_SURFACES, FEATURE_SETS
from swift_sim.airframe import SURFACES
from swift_sim.scenario import PAPER_DURATION_S, PAPER_FAULT_TIME_S
from swift_sim.turbulence import TURBULENCE_LEVELS

from swift_fdi import commands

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
    sim.add_argument('--kind', default='loe', choices=FAULT_KINDS)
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
    demo.add_argument(
        '--bag', default=None, help='rosbag2 folder to record (default: bags/demo_<time>)'
    )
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
    inject.add_argument(
        '--namespace', default='/', help="the aircraft's namespace (its launch's namespace:=)"
    )

    figures = sub.add_parser('figures', help="simulate the paper's flights and plot them")
    figures.add_argument('--out', default='figures_out', help='output folder')

    train = sub.add_parser(
        'train', help="train the monitors' models (elevator, aileron, isolator) + manifest"
    )
    train.add_argument('--out', required=True, help='model folder (replaced whole)')
    train.add_argument('--quick', action='store_true', help='60 s flights, 4 BO evaluations')
    train.add_argument(
        '--features',
        choices=tuple(FEATURE_SETS),
        default='imu',
        help="what the models classify: imu, the paper's (the filtered IMU), or innovation "
        "(the effectiveness estimator's normalised innovations: the residual SVMs)",
    )
    train.add_argument(
        '--budget',
        type=float,
        default=None,
        help='residual models: false alarms per flight-hour their alarm rule is set for (0.1)',
    )
    _common(train)

    cal = sub.add_parser(
        'calibrate-alarm',
        help="set the SVM detectors' alarm rule (threshold, persistence) per turbulence level "
        'from a false-alarm budget on calibration flights, in their manifest',
    )
    cal.add_argument(
        '--model-dir', required=True, help="model folder (the residual models' or the paper's)"
    )
    _calibration_args(cal)

    tune = sub.add_parser('tune', help='Bayesian optimisation of sigma and C on one flight')
    tune.add_argument('--flight', required=True, help='flight .npz (swift-fdi simulate)')
    tune.add_argument('--out', required=True, help='output folder')
    tune.add_argument('--filter', choices=('none', 'centred', 'causal'), default='none')
    tune.add_argument(
        '--window', type=int, default=None, help="moving-mean window, samples (the paper's 10)"
    )
    _common(tune)

    reset = sub.add_parser(
        'reset', help="release the monitors' latched alarms in a running graph (~/reset)"
    )
    reset.add_argument(
        '--namespace', default='/', help="the graph's namespace (default /: the root)"
    )
    reset.add_argument(
        '--timeout', type=float, default=10.0, help='wall seconds to find and call the services'
    )

    replay = sub.add_parser(
        'replay', help="a recorded bag's Imu stream through the monitors, offline (no DDS)"
    )
    replay.add_argument('bag', help='rosbag2 folder (MCAP or sqlite3) or ROS 1 .bag file')
    replay.add_argument(
        '--topic', help='the sensor_msgs/Imu topic (default: the only one, or /swift/imu)'
    )
    replay.add_argument('--models', help='model folder (default: the shipped models)')
    replay.add_argument('--out', help='write replay.csv, replay.png and a diagnostics bag here')
    replay.add_argument(
        '--frame',
        choices=('flu', 'frd'),
        help='the axes of an Imu frame_id other than '
        'base_link (FLU) or base_link_frd (FRD), e.g. imu_link',
    )
    replay.add_argument('--resample', action='store_true', help="interpolate to the models' rate")
    replay.add_argument(
        '--turbulence',
        choices=('none', 'light', 'moderate'),
        default='light',
        help='what the effectiveness estimator expects (it runs when the bag has '
        '/swift/actuators/demand; default light)',
    )
    replay.add_argument(
        '--airspeed',
        type=float,
        default=15.0,
        help='trim airspeed the estimator linearises its covariance about, m/s (default 15)',
    )
    replay.add_argument(
        '--no-latch',
        dest='latch',
        action='store_false',
        help="monitors whose alarms clear with the evidence (the nodes' latch:=false; "
        'default: a confirmed fault holds, as the nodes do)',
    )

    recover = sub.add_parser(
        'recover-bag',
        help='rebuild the piece a killed recorder left open from its journal',
    )
    recover.add_argument('bag', help='the bag folder `swift-fdi record` was writing')

    play = sub.add_parser(
        'play', help='publish a rosbag2 into a running graph with its timing and /clock'
    )
    play.add_argument('bag', help='rosbag2 folder (MCAP or sqlite3)')
    play.add_argument('--rate', type=float, default=1.0, help='playback speed (default 1)')
    play.add_argument('--topics', nargs='+', help='topics to play (default: all)')
    play.add_argument(
        '--remap',
        nargs='+',
        default=[],
        metavar='FROM:=TO',
        help='publish a recorded topic under another name',
    )
    play.add_argument('--no-clock', action='store_true', help='do not publish /clock')
    play.add_argument(
        '--wait-for-subscribers',
        nargs='+',
        default=[],
        metavar='TOPIC',
        help='start once these recorded topics have a subscriber',
    )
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
    ae.add_argument(
        'path', nargs='?', help='ALFA flights: CSV folders or converted bags (leave one out)'
    )
    ae.add_argument('--train', help='fit on the flights here ... (with --test, no path)')
    ae.add_argument('--test', help='... and score the flights here, without refitting')
    ae.add_argument(
        '--learning-curve',
        action='store_true',
        help='fit on random sets of --sizes of the flights in path, score the rest',
    )
    ae.add_argument(
        '--sizes', type=int, nargs='+', default=[5, 10, 15, 19], help='training-set sizes'
    )
    ae.add_argument('--draws', type=int, help='random training sets per size (seed 0; 10)')
    ae.add_argument('--out', default='alfa_eval_out', help='report, JSON and plots')
    ae.add_argument('--no-baseline', action='store_true', help="skip the paper's SVM row")

    cal = sub.add_parser(
        'calibrate-response',
        help="the control_response node's thresholds per turbulence level, from a false-alarm "
        'budget on calibration flights',
    )
    cal.add_argument('--out', required=True, help='the JSON file (in a model folder)')
    _calibration_args(cal)

    samples = sub.add_parser(
        'sample-bags', help='record the SIL sample bags (and convert ALFA flights) into a folder'
    )
    samples.add_argument(
        '--out', default='bags', help='folder (default bags/); existing bags are kept'
    )
    samples.add_argument('--alfa', help='the ALFA data folder, to convert the shipped flights')

    record = sub.add_parser(
        'record', help="record the graph's topics to a crash-safe split rosbag2 (Ctrl-C stops)"
    )
    record.add_argument('bag', help='rosbag2 folder to create')
    record.add_argument('--topics', nargs='+', help='graph topics (default: all but /clock)')
    record.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap')
    record.add_argument(
        '--split-duration',
        type=float,
        default=10.0,
        help='close a piece every this many seconds (default 10)',
    )
    record.add_argument(
        '--split-size', type=float, default=0.0, help='... or every this many MB (default: none)'
    )
    record.add_argument('--use-sim-time', action='store_true', help='stamp with /clock')

    rep = sub.add_parser('reproduce', help="rerun the paper's five tests, report side by side")
    rep.add_argument('--out', required=True, help='output folder')
    rep.add_argument('--quick', action='store_true', help='short flights, 5 BO evaluations')
    rep.add_argument('--jobs', type=int, default=2, help='parallel workers')

    card = sub.add_parser(
        'scorecard',
        help='Monte Carlo campaign: every monitor against the oracle (docs/scorecard.md)',
    )
    card.add_argument('--out', required=True, help='output folder (new or empty)')
    card.add_argument('--quick', action='store_true', help='the small campaign of the tests')
    card.add_argument('--workers', type=int, default=2, help='parallel workers (joblib)')
    card.add_argument(
        '--dask',
        default=None,
        metavar='ADDRESS',
        help="run on the Dask scheduler at ADDRESS ('local': a LocalCluster of --workers)",
    )
    card.add_argument('--hours', type=float, default=None, help='nominal flight-hours (21)')
    card.add_argument('--seed', type=int, default=None, help='seed base (1000000 and up)')
    card.add_argument('--model-dir', default='', help='model folder (default: the shipped models)')
    card.add_argument(
        '--residual-model-dir',
        default='',
        help='the residual models, features innovation (default: the shipped ones)',
    )
    card.add_argument('--turbulence', nargs='+', default=None, help='none light moderate')
    card.add_argument(
        '--excitation',
        nargs='+',
        default=None,
        help='none pilot (the standard run), active (the pilot flights again with the '
        "active mode's multisine; needs pilot)",
    )
    card.add_argument('--kinds', nargs='+', default=None, help='loe stuck hard_over bias')
    card.add_argument('--surfaces', nargs='+', default=None, help='elevator aileron')
    card.add_argument(
        '--loe', nargs='+', type=float, default=None, help='LOE levels (0.1 0.2 ... 0.9)'
    )
    card.add_argument('--airspeeds', nargs='+', type=float, default=None, help='m/s (15 17)')
    card.add_argument(
        '--speed-feedback',
        default=None,
        help="the forward speed the flights' LQR feeds back: inertial (the standard run) or "
        'airspeed (a pitot)',
    )

    diag = sub.add_parser('diagnostics', help="the running graph's /diagnostics_agg tree, as text")
    diag.add_argument('--timeout', type=float, default=10.0, help='wait this long (s) for it')
    return parser


def _calibration_args(p: argparse.ArgumentParser) -> None:
    """The options of the commands that calibrate on flights from a false-alarm budget."""
    p.add_argument(
        '--hours',
        type=float,
        default=None,
        help='calibration flight-hours per turbulence level (36)',
    )
    p.add_argument('--budget', type=float, default=None, help='false alarms per hour (0.1)')
    p.add_argument('--jobs', type=int, default=2, help='parallel workers')


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument('--evaluations', type=int, default=None, help='BO evaluations (30)')
    p.add_argument('--seed', type=int, default=0)
    p.add_argument('--jobs', type=int, default=2, help='parallel workers')


#: Subcommand -> the function in :mod:`swift_fdi.commands` that does its work.
COMMANDS: dict[str, Callable[[argparse.Namespace], int]] = {
    'simulate': commands.do_simulate,
    'demo': commands.do_demo,
    'inject': commands.do_inject,
    'reset': commands.do_reset,
    'figures': commands.do_figures,
    'train': commands.do_train,
    'tune': commands.do_tune,
    'reproduce': commands.do_reproduce,
    'replay': commands.do_replay,
    'record': commands.do_record,
    'play': commands.do_play,
    'recover-bag': commands.do_recover_bag,
    'import-alfa': commands.do_import_alfa,
    'sample-bags': commands.do_sample_bags,
    'alfa-eval': commands.do_alfa_eval,
    'calibrate-response': commands.do_calibrate_response,
    'calibrate-alarm': commands.do_calibrate_alarm,
    'scorecard': commands.do_scorecard,
    'diagnostics': commands.do_diagnostics,
}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``swift-fdi``."""
    args = _build_parser().parse_args(argv)
    # record, inject, play and demo talk DDS: on this machine only unless the user says
    discovery_defaults(os.environ)
    try:
        return COMMANDS[args.command](args)
    except (ValueError, RuntimeError, OSError) as exc:
        print(f'swift-fdi {args.command}: error: {exc}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
