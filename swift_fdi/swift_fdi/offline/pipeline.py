"""The monitor graph offline: filter, detectors and isolator over a recorded IMU stream.

The same classes the nodes run (:class:`~swift_fdi.core.stream_filter.StreamFilter`,
:class:`~swift_fdi.core.monitor.DetectorMonitor`, :class:`~swift_fdi.core.monitor.IsolatorMonitor`)
in the order the graph applies them, with the posteriors of the whole stream computed at
once (:meth:`~swift_fdi.core.posterior.FastPosterior.p1_batch`), so a bag replays as fast as it
reads. What the nodes would have published on ``/diagnostics`` comes out as
:class:`StatusEvent` records: on every level change and every ``status_period_s``.

Ordering: a detector's alarm reaches the live isolator through its status topic after the
isolator has usually taken the same sample, so here the isolator starts with the sample after
the alarm. Its episode mean can differ from the live node's by a sample at the episode's
ends; the detectors' decisions are the same sample for sample.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math

import numpy as np
from swift_msgs_py.conversions import SAME_STAMP_S
from swift_msgs_py.levels import ERROR, HEARTBEAT_S
from swift_msgs_py.names import (
    DEFAULT_NODE,
    DETECTOR_DIAG,
    DIAG_CONTROL_RESPONSE,
    DIAG_EFFECTIVENESS,
    DIAG_ISOLATION,
    HARDWARE_PARTS,
    hardware_id,
    status_name,
    status_task,
)

from swift_fdi.core.control_response import DEMAND_MAX_AGE_S, PAIRS, SIL_CHANNELS
from swift_fdi.core.hysteresis import LATCH
from swift_fdi.core.monitor import (
    STALE_AFTER_S,
    DetectorMonitor,
    IsolatorMonitor,
)
from swift_fdi.core.plausibility import plausible_mask
from swift_fdi.core.posterior import LoadedPosterior
from swift_fdi.core.residual import (
    ResponseMonitor,
    ResponseParams,
    residual_series,
    spacing_breaks,
    statistic,
)
from swift_fdi.core.status import Status, status_due
from swift_fdi.core.stream_filter import MONITOR_WINDOW, RESET_AFTER_S
from swift_fdi.estimation.bank import EffectivenessEstimator
from swift_fdi.estimation.monitor import EstimatorMonitor
from swift_fdi.estimation.residuals import evidence_innovations
from swift_fdi.offline.batch import stream_filter_batch


@dataclass
class StatusEvent:
    """One status as a node of the shipped launch would publish it in the root namespace:
    sim time, name (``elevator_detector: elevator actuator``), hardware id and the status."""

    t_s: float
    name: str
    hardware_id: str
    status: Status

    @property
    def task(self) -> str:
        """What the status is about (``elevator actuator``), its name without the node."""
        return status_task(self.name)


@dataclass
class OfflineResult:
    """Per-sample traces (NaN/-1 where a sample was dropped) and the final monitors."""

    t_s: np.ndarray  # (n,) s, every input sample
    kept: np.ndarray  # (n,) bool, the samples the filter passed (plausible, in a known frame)
    filtered: np.ndarray  # (n, 6) the filter's output, FRD
    p_fault: dict[str, np.ndarray]  # surface -> (n,) P(fault)
    level: dict[str, np.ndarray]  # surface or 'isolation' -> (n,) level after the sample
    p_aileron: np.ndarray  # (n,) the isolator's episode-mean P(aileron), NaN outside one
    detectors: dict[str, DetectorMonitor]
    isolator: IsolatorMonitor
    filter_resets: int
    events: list[StatusEvent] = field(default_factory=list)
    response: ResponseMonitor | None = None  # the control-response monitor, given demands
    #: its per-sample inputs: ``index`` (the samples it used), ``stats`` (channel -> the
    #: statistic of each), ``breaks`` (where it restarted); for threshold sweeps
    response_stats: dict | None = None
    estimator: EstimatorMonitor | None = None  # the effectiveness estimator, given one
    #: its per-sample trace (NaN / '' where it had no reading): ``surface``, ``kind``,
    #: ``loe`` (of the leading hypothesis), ``margin_nats``, ``p_<surface>``,
    #: ``effectiveness_<surface>``, ``effectiveness_std_<surface>``
    estimator_trace: dict | None = None

    @property
    def dropped(self) -> int:
        """Samples the filter dropped (not plausible, unknown frame)."""
        return int((~self.kept).sum())


class _Publisher:
    """A node's publication rule: on a change, and every ``period_s`` in any case. Its
    statuses are named as the launch's node of ``task`` names them, vehicle part ``part``."""

    def __init__(self, task: str, part: str, period_s: float, events: list) -> None:
        self.name = status_name(DEFAULT_NODE[task], task)
        self.hardware_id = hardware_id('/', HARDWARE_PARTS[part])
        self.period_s = period_s
        self.last_s = -math.inf
        self.events = events

    def due(self, t_s: float) -> bool:
        return status_due(t_s, self.last_s, self.period_s)

    def __call__(self, t_s: float, status: Status) -> None:
        self.events.append(StatusEvent(t_s, self.name, self.hardware_id, status))
        self.last_s = t_s


def run_offline(
    t_s: np.ndarray,
    imu_frd: np.ndarray,
    detectors: dict[str, LoadedPosterior],
    isolator: LoadedPosterior,
    window: int = MONITOR_WINDOW,
    reset_after_s: float = RESET_AFTER_S,
    threshold: float | None = None,
    persistence: int | None = None,
    stale_after_s: float = STALE_AFTER_S,
    status_period_s: float = HEARTBEAT_S,
    demand: tuple[np.ndarray, np.ndarray] | None = None,
    response_params: ResponseParams | None = None,
    estimator: EffectivenessEstimator | None = None,
    record_no_fault_run: bool = False,
    latch: bool = LATCH,
    estimator_innovations: bool = False,
    estimator_of: OfflineResult | None = None,
    turbulence: str = 'light',
) -> OfflineResult:
    """Replay samples ``imu_frd`` (n, 6; a NaN row is a sample the filter drops) stamped
    ``t_s`` (n,) through the monitor graph; ``detectors`` maps surface -> its posterior.
    With ``demand`` (stamps, (m, 4) surface demands) and ``response_params``, the
    control-response monitor runs too, pairing each sample with the demand in force; with
    ``demand`` and ``estimator``, the effectiveness estimator runs on the raw samples, each
    paired with the demand stamped alike, and the isolator hears it as the node does
    (``record_no_fault_run``: its trace keeps the no-fault filter's run, ``no_fault_run``,
    when that covered every sample in one stretch). ``latch``: the monitors hold a
    confirmed alarm, as the nodes do by default (off: every confirmation is an alarm onset
    of its own, what the evaluations count). ``threshold`` and ``persistence``: every
    detector's alarm rule; None, each model's own for the ``turbulence`` the flight expects
    (as the nodes' default 0 with their ``turbulence``:
    :meth:`~swift_fdi.core.posterior.LoadedPosterior.alarm_rule`), and the control-response
    monitor the thresholds of that level (:meth:`ResponseParams.for_turbulence`).
    ``estimator_innovations``: the estimator's trace keeps its innovations (``innovation_z``)
    even without residual models, so that ``estimator_of`` can reuse it: the estimator of an
    earlier replay of the same samples (same stamps, IMU and demands, same ``latch`` and
    periods) instead of stepping a new one. The estimator is deterministic, so a second
    graph over the same flight hears the same estimator (the scorecard's residual graph;
    tested equal to a fresh one)."""
    t_s = np.asarray(t_s, dtype=float)
    imu_frd = np.asarray(imu_frd, dtype=float)
    n = len(t_s)
    if imu_frd.shape != (n, 6):
        raise ValueError(f'IMU samples must have shape ({n}, 6), got {imu_frd.shape}')
    unknown = [s for s in detectors if s not in DETECTOR_DIAG]
    if unknown:
        raise ValueError(f'no detector for {unknown}; surfaces are {list(DETECTOR_DIAG)}')

    # the imu_filter node: drop what is not plausible (NaN/Inf, range, dead or frozen sensor,
    # stamps that do not move forward), restart after gaps
    kept, refused = plausible_mask(t_s, imu_frd)
    idx = np.flatnonzero(kept)
    if not len(idx):
        if not np.isfinite(imu_frd).all(axis=1).any():
            raise ValueError(f'none of the {n} IMU samples is finite: nothing to replay')
        raise ValueError(
            f'none of the {n} IMU samples is plausible ({refused}): nothing to replay'
        )
    filtered = np.full((n, 6), np.nan)
    filtered[idx], resets = stream_filter_batch(t_s[idx], imu_frd[idx], window, reset_after_s)
    times = t_s[idx].tolist()

    events: list[StatusEvent] = []
    p_fault, level, mons = {}, {}, {}
    residual = [d.feature_set == 'innovation' for d in (*detectors.values(), isolator)]
    est_mon = est_trace = None
    est_events: list[StatusEvent] = []  # after the detectors', as before they fed them
    if estimator_of is not None:
        if estimator is not None or estimator_of.estimator is None:
            raise ValueError(
                "estimator_of reuses an earlier replay's estimator: give a replay that ran "
                'one, and no estimator'
            )
        if not np.array_equal(estimator_of.t_s, t_s):
            raise ValueError('estimator_of is a replay of other samples (its stamps differ)')
        tr = estimator_of.estimator_trace
        if any(residual) and 'innovation_z' not in tr:
            raise ValueError('estimator_of kept no innovations (estimator_innovations=True)')
        est_mon, est_trace = estimator_of.estimator, tr
        level['estimator'] = estimator_of.level['estimator']
        est_events = [e for e in estimator_of.events if e.task == DIAG_EFFECTIVENESS]
    elif any(residual) and (estimator is None or demand is None):
        raise ValueError(
            "the residual models classify the effectiveness estimator's innovations: "
            'give the estimator and the surface demands'
        )
    if estimator is not None:
        if demand is None:
            raise ValueError('the effectiveness estimator needs the surface demands')
        est_mon, level['estimator'], est_trace = _estimator(
            t_s, idx, imu_frd, demand, estimator, stale_after_s, status_period_s, est_events,
            record_no_fault_run, latch, innovations=any(residual) or estimator_innovations,
        )  # fmt: skip
    # what each model classifies: the filtered IMU, or the filtered normalised innovations
    # (what a residual node computes: swift_fdi.core.stream_filter.InnovationFilter)
    features = {'imu': (idx, filtered)}
    if any(residual):
        z = est_trace['innovation_z']
        rows_z = np.flatnonzero(np.isfinite(z).all(axis=1))
        innovation = np.full((n, 6), np.nan)
        if len(rows_z):
            innovation[rows_z], _ = stream_filter_batch(
                t_s[rows_z], z[rows_z], window, reset_after_s
            )
        features['innovation'] = (rows_z, innovation)
    for s, loaded in detectors.items():  # each detector node on its own
        rows, X = features[loaded.feature_set]
        own_threshold, own_persistence = loaded.alarm_rule(turbulence)
        mon = DetectorMonitor(
            loaded.posterior.p1,
            loaded.artifact_id,
            float(loaded.manifest['sample_rate_hz']),
            own_threshold if threshold is None else threshold,
            own_persistence if persistence is None else persistence,
            stale_after_s,
            latch=latch,
            window=int(loaded.manifest['filter']['window']),
        )
        pub = _Publisher(DETECTOR_DIAG[s], s, status_period_s, events)
        p_fault[s] = np.full(n, np.nan)
        p_fault[s][rows] = loaded.posterior.p1_batch(X[rows])
        levels, last_t = [], None
        for t, p in zip(t_s[rows].tolist(), p_fault[s][rows].tolist(), strict=True):
            if last_t is not None and t - last_t > stale_after_s and mon.check_stale(t):
                pub(last_t + stale_after_s, mon.status())
            if mon.update_posterior(t, p) or pub.due(t):
                pub(t, mon.status())
            levels.append(mon.level)
            last_t = t
        level[s] = np.full(n, -1, dtype=int)
        level[s][rows] = levels
        mons[s] = mon
    events.extend(est_events)

    # the isolator, with the detectors' levels before each sample (see the module docstring)
    iso = IsolatorMonitor(isolator.posterior.p1, isolator.artifact_id, latch)
    iso_pub = _Publisher(DIAG_ISOLATION, 'isolator', status_period_s, events)
    names = sorted(mons)
    alarm = np.column_stack([_held(level[s])[idx] == ERROR for s in names])
    before = np.vstack([np.zeros((1, len(names)), dtype=bool), alarm[:-1]])
    iso_X = features[isolator.feature_set][1][idx]
    has_x = np.isfinite(iso_X).all(axis=1)
    p_iso = np.full(len(idx), np.nan)
    if before.any():
        rows = before.any(axis=1) & has_x
        p_iso[rows] = isolator.posterior.p1_batch(iso_X[rows])
    est_on = np.zeros(len(idx), dtype=bool)
    if est_trace is not None:
        est_on = level['estimator'][idx] == ERROR
        before = before | np.r_[False, est_on[:-1]][:, None]
        rows = before.any(axis=1) & np.isnan(p_iso) & has_x
        if rows.any():
            p_iso[rows] = isolator.posterior.p1_batch(iso_X[rows])
    iso_level, p_aileron = [], []
    for j, t in enumerate(times):
        if iso.update_posterior(t, p_iso[j]) or iso_pub.due(t):
            iso_pub(t, iso.status())
        changed = False
        if est_trace is not None:
            i = idx[j]
            if est_on[j]:
                changed |= iso.set_estimate(
                    t, est_trace['surface'][i], est_trace['kind'][i], est_trace['loe'][i]
                )
            elif iso.estimate is not None:
                changed |= iso.set_estimate(t)
        in_alarm = tuple(s for s, on in zip(names, alarm[j], strict=True) if on)
        in_alarm += ('estimator',) if est_on[j] else ()
        if in_alarm != iso.active:
            changed |= iso.set_detectors(in_alarm)
        if changed:
            iso_pub(t, iso.status())
        iso_level.append(iso.level)
        p_aileron.append(iso.p_aileron if iso.active else math.nan)
    level['isolation'] = np.full(n, -1, dtype=int)
    level['isolation'][idx] = iso_level
    p_ail = np.full(n, np.nan)
    p_ail[idx] = p_aileron
    response = response_stats = None
    if demand is not None and response_params is not None:
        # the thresholds of the level the flight expects, as the node's ``turbulence`` picks
        response_params = response_params.for_turbulence(turbulence)
        response, level['control_response'], response_stats = _response(
            t_s, idx, filtered, demand, response_params, status_period_s, events, latch
        )
    events.sort(key=lambda e: e.t_s)  # stable: at one time, detectors before the isolator
    return OfflineResult(
        t_s,
        kept,
        filtered,
        p_fault,
        level,
        p_ail,
        mons,
        iso,
        resets,
        events,
        response,
        response_stats,
        est_mon,
        est_trace,
    )


def _held(level: np.ndarray) -> np.ndarray:
    """A level trace (-1 where the monitor had no sample) with each level held until the
    monitor's next sample (-1 before its first)."""
    k = np.maximum.accumulate(np.where(level >= 0, np.arange(len(level)), -1))
    return np.where(k >= 0, level[np.maximum(k, 0)], -1)


def _estimator(
    t_s, idx, imu_frd, demand, estimator, stale_after_s, status_period_s, events, record=False,
    latch=LATCH, innovations=False,
):  # fmt: skip
    """The effectiveness_estimator node over the plausible raw samples, each with the demand
    stamped alike (a sample without one is refused, as the node refuses it). ``innovations``:
    its trace keeps each sample's normalised no-fault innovation, ``innovation_z`` (n, 6; NaN
    where the node publishes none), what the residual models classify."""
    t_d, d = np.asarray(demand[0], dtype=float), np.asarray(demand[1], dtype=float)
    t = t_s[idx]
    dem = np.full((len(t), 4), np.nan)  # no demand stamped alike: the monitor refuses it
    if len(t_d):
        j = np.clip(np.searchsorted(t_d, t - SAME_STAMP_S), 0, len(t_d) - 1)
        paired = np.abs(t_d[j] - t) <= SAME_STAMP_S
        dem[paired] = d[j[paired]]
    mon = EstimatorMonitor(estimator, stale_after_s, latch)
    pub = _Publisher(DIAG_EFFECTIVENESS, 'estimator', status_period_s, events)
    n = len(t_s)
    level = np.full(n, -1, dtype=int)
    trace: dict = {'surface': np.full(n, '', dtype=object), 'kind': np.full(n, '', dtype=object)}
    trace['loe'] = np.full(n, np.nan)
    trace['margin_nats'] = np.full(n, np.nan)
    for s in estimator.surfaces:
        for key in ('p', 'effectiveness', 'effectiveness_std'):
            trace[f'{key}_{s}'] = np.full(n, np.nan)
    hyps = estimator.hyps
    nu, s_inv = np.full((n, 6), np.nan), np.zeros((n, 6, 6))
    stalled = np.zeros(n, dtype=bool)
    steps = mon.run(t, dem, imu_frd[idx], record=record or innovations)
    for i, tk, (changed, r, m) in zip(idx, t.tolist(), steps, strict=True):
        if changed or pub.due(tk):
            pub(tk, mon.status())
        level[i] = mon.level
        if r is None:
            continue
        if innovations:
            rec = mon.recorded[-1]  # this stretch's no-fault run
            nu[i], s_inv[i], stalled[i] = rec[0][m], rec[2][m], estimator.stalled[m]
        lead = hyps[int(r.leader[m])]
        trace['surface'][i], trace['kind'][i], trace['loe'][i] = lead.surface, lead.kind, r.loe[m]
        trace['margin_nats'][i] = r.margin_nats[m]
        for s in estimator.surfaces:
            trace[f'p_{s}'][i] = r.p_surface[s][m]
            trace[f'effectiveness_{s}'][i] = r.effectiveness[s][m]
            trace[f'effectiveness_std_{s}'][i] = r.effectiveness_std[s][m]
    if innovations:
        trace['innovation_z'] = evidence_innovations(nu, s_inv, stalled)
    if record and len(mon.recorded) == 1 and len(mon.recorded[0][0]) == n:
        trace['no_fault_run'] = mon.recorded[0]  # one stretch over every sample
    return mon, level, trace


def _response(t_s, idx, filtered, demand, params, status_period_s, events, latch=LATCH):
    """The control_response node over the filtered samples (see control_response_node): each
    paired with the demand stamped at or before it, the channels' statistics over the whole
    record at once, then the node's decision sample by sample."""
    from swift_fdi.offline.residual_batch import gain_statistic

    t_d, d = np.asarray(demand[0], dtype=float), np.asarray(demand[1], dtype=float)
    j = np.searchsorted(t_d, t_s[idx] + SAME_STAMP_S, side='right') - 1
    ok = (j >= 0) & (t_s[idx] - t_d[np.clip(j, 0, None)] <= DEMAND_MAX_AGE_S)
    used = idx[ok]
    # the node restarts where the sample spacing breaks: the statistics start afresh there
    breaks = spacing_breaks(t_s[used])
    cuts = np.flatnonzero(breaks)
    stats = {}
    for ch in SIL_CHANNELS:
        a, b = PAIRS[ch.name]
        pieces = []
        for u, y in zip(
            np.split(d[j[ok], a], cuts), np.split(filtered[used, b], cuts), strict=True
        ):
            if params.statistic == 'gain':
                pieces.append(gain_statistic(ch, u, y, params.forgetting, params.scale_window))
            else:
                ze, zg = residual_series(
                    ch, u, y, params.forgetting, params.horizon, params.scale_window
                )
                pieces.append(statistic(ze, zg, params.statistic))
        stats[ch.name] = np.concatenate(pieces) if pieces else np.zeros(0)
    mon = ResponseMonitor(SIL_CHANNELS, params, latch=latch)
    pub = _Publisher(DIAG_CONTROL_RESPONSE, 'response', status_period_s, events)
    level = np.full(len(t_s), -1, dtype=int)
    columns = {n: v.tolist() for n, v in stats.items()}
    m = 0
    for i, good in zip(idx.tolist(), ok.tolist(), strict=True):
        t = float(t_s[i])
        if good:
            if breaks[m]:
                mon.restart(t)
            changed = mon.update_statistics(t, {n: c[m] for n, c in columns.items()})
            m += 1
        else:
            changed = mon.reject(t, 'no surface demand')
        if changed or pub.due(t):
            pub(t, mon.status())
        level[i] = mon.level
    return mon, level, {'index': used, 'stats': stats, 'breaks': breaks}
