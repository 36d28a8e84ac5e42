"""The main job (``make demo``): the whole graph over DDS, a fault injected through the service.

Starts ``sil.launch.xml`` faster than real time, records the graph's topics to a rosbag2 as
they arrive, asks ``/swift/inject_fault`` for a 50% elevator LOE at t = 120 s sim time, flies
on, then stops the graph and says when each monitor raised its fault, what the isolator said
and what the posteriors were. The plot draws, from the recorded filtered IMU, the posterior
of each model sample by sample (the same core the nodes run), with the nodes' own decisions.
"""

from __future__ import annotations

from dataclasses import dataclass
import json
import math
from pathlib import Path
import time

import numpy as np
import rclpy
from swift_msgs_py.bags import GRAPH_TOPICS, BagWriter
from swift_msgs_py.levels import ERROR, LEVEL_NAMES, OK, STALE, WARN
from swift_msgs_py.names import (
    DETECTOR_DIAG,
    DIAG_CONTROL_RESPONSE,
    DIAG_EFFECTIVENESS,
    DIAG_ISOLATION,
    DIAG_SIMULATOR,
    IMU_TOPIC,
    KEY_FAULT_DETECTED_AT,
    KEY_ISOLATED_SURFACE,
    KEY_P_AILERON,
    KEY_P_ELEVATOR,
    KEY_P_FAULT,
)
from swift_sim.scenario import PAPER_FAULT_TIME_S

from swift_fdi.live.graph import GraphObserver, LaunchedGraph, StatusRecord, sil_launch_file

#: What the demo records (every graph topic but the 50 Hz odometry and clock).
DEMO_TOPICS = [t for t in GRAPH_TOPICS if t not in ('/swift/odom', '/clock')]
#: The bag closes a piece every this many sim seconds: a crash loses at most that much.
DEMO_SPLIT_S = 30.0
#: The demo stops recording once every sensor stream has reached the flight's end less this
#: (two 50 Hz samples: the last sample before the end may be stamped that early).
DEMO_DRAIN_MARGIN_S = 0.04


@dataclass
class DemoConfig:
    """The demo's flight: fault, its time, how long and how fast to fly (the real-time
    factor is an upper bound: the graph shares the machine's cores)."""

    surface: str = 'elevator'
    loss_of_effectiveness: float = 0.5
    fault_time_s: float = PAPER_FAULT_TIME_S
    until_s: float = 150.0
    real_time_factor: float = 10.0
    turbulence: str = 'none'
    seed: int = 0
    model_dir: str = ''
    startup_timeout_s: float = 180.0  # nine processes starting on a loaded 2-core machine: > 60 s
    open_loop: bool = False  # no controller: trim plus the pilot's inputs
    excitation: str = 'default'  # the simulator's pilot inputs (elevator for open loop)


def first_error(records: list[StatusRecord], after_s: float = -math.inf) -> StatusRecord | None:
    """The first status at ERROR at or after ``after_s``."""
    return next((r for r in records if r.level == ERROR and r.t_s >= after_s), None)


def run_demo(
    cfg: DemoConfig, out: Path, bag: Path, log=print, topics: list[str] = DEMO_TOPICS
) -> dict:
    """Fly the demo; write the summary, the plot and the bag (of ``topics``); return the
    summary."""
    out.mkdir(parents=True, exist_ok=True)
    if bag.exists():
        raise ValueError(f'{bag} exists: remove it or give another --bag')
    bag.parent.mkdir(parents=True, exist_ok=True)
    wall0 = time.monotonic()
    rclpy.init()
    writer = BagWriter(bag, topics, split_duration_s=DEMO_SPLIT_S)
    graph = LaunchedGraph(
        sil_launch_file(),
        {
            'real_time_factor': cfg.real_time_factor,
            'turbulence': cfg.turbulence,
            'seed': cfg.seed,
            'wait_for_imu_subscribers': 3,  # the filter, the estimator and the recorder
            'open_loop': str(cfg.open_loop).lower(),
            'excitation': cfg.excitation,
            **({'model_dir': cfg.model_dir} if cfg.model_dir else {}),
        },
        log_path=out / 'graph.log',
    )
    observer = GraphObserver(record=writer, name='swift_demo', follow_clock=True)
    try:
        graph.start()
        names = [
            *DETECTOR_DIAG.values(),
            DIAG_ISOLATION,
            DIAG_SIMULATOR,
            DIAG_CONTROL_RESPONSE,
            DIAG_EFFECTIVENESS,
        ]
        log(f'starting the graph ({sil_launch_file()}), real-time factor {cfg.real_time_factor:g}')
        ready = observer.spin_until(
            lambda: all(observer.latest(n) for n in names) or not graph.alive(),
            cfg.startup_timeout_s,
        )
        if not ready or not graph.alive():
            raise RuntimeError(f'the graph did not come up; see {out / "graph.log"}')
        results = observer.inject(cfg.surface, cfg.loss_of_effectiveness, cfg.fault_time_s)
        for ok, why in results:
            if not ok:
                raise RuntimeError(f'inject_fault refused: {why}')
        log(f'at sim t = {observer.sim_time_s:.1f} s: inject_fault -> {results[0][1]}')
        # a loaded machine flies slower than the real-time factor asks: fail on a stall only
        done = observer.fly_until(cfg.until_s, alive=graph.alive)
        if not done or not graph.alive():
            raise RuntimeError(
                f'the flight stopped at sim t = {observer.sim_time_s:.1f} s; '
                f'see {out / "graph.log"}'
            )
        short = observer.drain_recording(cfg.until_s - DEMO_DRAIN_MARGIN_S)
        if short:
            log(f'the recording lacks the end of {", ".join(short)} (it did not arrive in time)')
    finally:
        observer.destroy_node()
        rclpy.try_shutdown()
        code = graph.stop()
        observer.recording.close()
    wall = time.monotonic() - wall0
    summary = _summary(observer, cfg, wall, code, bag, writer.count)
    summary['plot'] = str(plot_demo(bag, observer, cfg, out / 'demo.png'))
    (out / 'summary.json').write_text(json.dumps(summary, indent=1) + '\n')
    for line in summary['lines']:
        log(line)
    log(
        f'plot: {summary["plot"]}; summary: {out / "summary.json"}; bag: {bag} '
        f'({writer.count} messages)'
    )
    return summary


def _summary(
    obs: GraphObserver, cfg: DemoConfig, wall_s: float, code: int | None, bag: Path, n: int
) -> dict:
    t0 = cfg.fault_time_s
    lines = [f'fault: {cfg.surface} LOE {cfg.loss_of_effectiveness:g} at t = {t0:g} s (sim)']
    monitors = {}
    for surface, name in {
        **DETECTOR_DIAG,
        'control_response': DIAG_CONTROL_RESPONSE,
        'estimator': DIAG_EFFECTIVENESS,
    }.items():
        recs = obs.statuses.get(name, [])
        early = first_error(recs)
        hit = first_error(recs, t0)
        last = recs[-1] if recs else None
        entry = {
            'first_error_s': hit.t_s if hit else None,
            'fault_detected_at_s': _float(last.values.get(KEY_FAULT_DETECTED_AT))
            if last
            else None,
            'false_alarm_before_fault': bool(early and early.t_s < t0),
            'p_fault_at_detection': _float(hit.values.get(KEY_P_FAULT)) if hit else None,
            'last_level': LEVEL_NAMES[last.level] if last else None,
            'statuses': len(recs),
        }
        monitors[surface] = entry
        if hit:
            p = entry['p_fault_at_detection']
            lines.append(
                f'{name}: ERROR at t = {hit.t_s:.2f} s ({hit.t_s - t0:.2f} s after the fault)'
                + (f', p_fault {p:.3f}' if p is not None else f' ({hit.message})')
            )
        else:
            lines.append(f'{name}: no fault raised (last level {entry["last_level"]})')
        if entry['false_alarm_before_fault']:
            lines.append(f'  (it also raised before the fault, at t = {early.t_s:.2f} s)')
    iso = [r for r in obs.statuses.get(DIAG_ISOLATION, []) if r.values.get(KEY_ISOLATED_SURFACE)]
    iso_last = iso[-1] if iso else None
    isolation = {
        'surface': iso_last.values[KEY_ISOLATED_SURFACE] if iso_last else None,
        'p_elevator': _float(iso_last.values.get(KEY_P_ELEVATOR)) if iso_last else None,
        'p_aileron': _float(iso_last.values.get(KEY_P_AILERON)) if iso_last else None,
        'first_isolated_s': iso[0].t_s if iso else None,
    }
    if iso_last:
        lines.append(
            f'{DIAG_ISOLATION}: {isolation["surface"]} (p_elevator {isolation["p_elevator"]:.3f},'
            f' p_aileron {isolation["p_aileron"]:.3f}), first said at t = {iso[0].t_s:.2f} s'
        )
    else:
        lines.append(f'{DIAG_ISOLATION}: nothing isolated')
    lines.append(
        f'{cfg.until_s:g} s of flight in {wall_s:.1f} s of wall time (including start-up), '
        f'graph exit status {code}'
    )
    rec = obs.recording
    gaps = rec.gap_summary()
    recorder = {
        'gaps': gaps,
        'imu_lost_samples': gaps.get(IMU_TOPIC, [0, 0, 0.0])[1],
        'failed': rec.failed or None,
        'not_written': rec.dropped,
    }
    lines.append(f'recorder: {rec.report()}')
    return {
        'config': cfg.__dict__,
        'monitors': monitors,
        'isolation': isolation,
        'wall_s': wall_s,
        'graph_exit_status': code,
        'bag': str(bag),
        'bag_messages': n,
        'recorder': recorder,
        'lines': lines,
    }


def _float(text: str | None) -> float | None:
    try:
        return float(text) if text not in (None, '') else None
    except ValueError:
        return None


def plot_demo(bag: Path, obs: GraphObserver, cfg: DemoConfig, path: Path) -> Path:
    """Posteriors per sample (the recorded IMU replayed offline through the same models) and
    the nodes' decisions, around the fault."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    from swift_fdi.offline.replay import break_at_gaps, replay_bag, shade_gaps

    offline = replay_bag(bag, IMU_TOPIC, cfg.model_dir or None, turbulence=cfg.turbulence).result
    tr = offline.estimator_trace
    keys = [
        f'{kind}_{surface}'
        for surface in DETECTOR_DIAG
        for kind in ('effectiveness', 'effectiveness_std')
    ]
    # the recording's gaps as gaps: the lines break there, a grey band says so
    t, X, *columns, gaps = break_at_gaps(
        offline.t_s,
        offline.filtered,
        *(offline.p_fault[s] for s in DETECTOR_DIAG),
        *((tr[k] for k in keys) if tr is not None else ()),
    )
    p_fault = dict(zip(DETECTOR_DIAG, columns, strict=False))
    if tr is not None:
        tr = dict(zip(keys, columns[len(DETECTOR_DIAG) :], strict=True))
    fig, axes = plt.subplots(
        4, 1, figsize=(10, 10), sharex=True, gridspec_kw={'height_ratios': [2, 2, 2, 1.4]}
    )
    shade_gaps(axes[:3], gaps)
    axes[0].plot(t, X[:, 4], lw=0.8, label='q (filtered)')
    axes[0].plot(t, X[:, 3], lw=0.8, label='p (filtered)')
    axes[0].set_ylabel('rad/s')
    axes[0].legend(loc='upper left')
    for surface in DETECTOR_DIAG:
        axes[1].plot(t, p_fault[surface], lw=0.8, label=f'P({surface} fault), SVM')
    for thr in sorted({offline.detectors[s].threshold for s in DETECTOR_DIAG}):  # the models'
        axes[1].axhline(thr, ls='--', color='grey', lw=0.8, label=f'SVM threshold {thr:g}')
    axes[1].set_ylabel('posterior')
    axes[1].legend(loc='upper left')
    # each surface's effectiveness as the estimator saw it (the same bag, offline), its 2-sigma
    # band, and the truth the simulator was told
    if tr is not None:
        for surface in DETECTOR_DIAG:
            e, sd = tr[f'effectiveness_{surface}'], tr[f'effectiveness_std_{surface}']
            (line,) = axes[2].plot(t, e, lw=1.0, label=f'{surface}, estimated')
            axes[2].fill_between(t, e - 2 * sd, e + 2 * sd, color=line.get_color(), alpha=0.25)
            truth = np.where(
                (t >= cfg.fault_time_s) & (surface == cfg.surface),
                1.0 - cfg.loss_of_effectiveness,
                1.0,
            )
            axes[2].plot(
                t, truth, ls='--', lw=0.9, color=line.get_color(), label=f'{surface}, injected'
            )
        axes[2].legend(loc='lower left', fontsize=8)
    axes[2].set_ylim(-0.05, 1.1)
    axes[2].set_ylabel('effectiveness (+-2 sd)')
    # every monitor's level over time, as the live nodes published it
    strips = [
        (DIAG_EFFECTIVENESS, 'estimator'),
        (DIAG_CONTROL_RESPONSE, 'control response'),
        *((name, f'{surface} SVM') for surface, name in DETECTOR_DIAG.items()),
        (DIAG_ISOLATION, 'isolator'),
    ]
    colours = {OK: '#4caf50', WARN: '#ffb300', ERROR: '#e53935', STALE: '#9e9e9e'}
    end = float(t[-1]) if len(t) else cfg.until_s
    for row, (name, _) in enumerate(strips):
        recs = obs.statuses.get(name, [])
        for r, nxt in zip(recs, [*recs[1:], None][: len(recs)], strict=True):
            stop = nxt.t_s if nxt is not None else end
            if stop > r.t_s:
                axes[3].broken_barh(
                    [(r.t_s, stop - r.t_s)], (row - 0.4, 0.8), color=colours.get(r.level, 'k')
                )
        hit = first_error(recs, cfg.fault_time_s)
        if hit:
            axes[3].annotate(
                f'+{hit.t_s - cfg.fault_time_s:.2f} s',
                (hit.t_s, row),
                xytext=(3, -3),
                textcoords='offset points',
                fontsize=7,
            )
    axes[3].set_yticks(range(len(strips)), [label for _, label in strips], fontsize=8)
    axes[3].set_ylim(-0.6, len(strips) - 0.4)
    axes[3].set_xlabel('sim time, s')
    axes[3].set_title(
        'levels as published: OK green, WARN amber, ERROR red, STALE grey', fontsize=8
    )
    for ax in axes:
        ax.axvline(cfg.fault_time_s, color='r', lw=1.0)
        ax.grid(alpha=0.3)
    axes[0].set_title(
        f'SIL graph: {cfg.surface} LOE {cfg.loss_of_effectiveness:g} injected at '
        f'{cfg.fault_time_s:g} s (red) through /swift/inject_fault'
    )
    axes[0].annotate(
        'fault injected',
        (cfg.fault_time_s, 0.0),
        xycoords=('data', 'axes fraction'),
        xytext=(4, 4),
        textcoords='offset points',
        color='r',
        fontsize=8,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
