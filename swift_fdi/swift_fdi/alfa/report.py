"""``report.md``, ``report.json`` and one plot per flight of the ALFA evaluation."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from swift_fdi.alfa.score import (
    ANCHOR,
    HEADLINE,
    FlightResult,
    flight_rows,
    response_evidence,
    summarise,
)
from swift_fdi.alfa.signals import MONITORS, watched_kinds
from swift_fdi.core.status import fmt_number


def _clean(x):
    """JSON-safe: NaN -> None, numpy scalars -> float."""
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_clean(v) for v in x]
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _fmt(x, spec: str = '.2f') -> str:
    """A table cell: the shared number rule, empty when not known."""
    return fmt_number(x, spec)


#: How the report names each monitor.
MONITOR_LABELS = {
    'response': 'RLS response monitor, command/response pairs (what the anchor reads)',
    'output_hold': (
        "output-channel integrity check: a surface's rc/out held (sees ALFA's emulation, "
        'not the aircraft; not the headline)'
    ),
    'throttle_hold': (
        "output-channel integrity check: the throttle's rc/out held (engine failures, "
        "fault-free; sees ALFA's emulation; not the headline)"
    ),
}


def _row(label: str, t: dict) -> str:
    flights = f'{t["flights"]}' + (
        f' (+{t["unmonitored"]} no input)' if t.get('unmonitored') else ''
    )
    return (
        f'| {label} | {flights} | {_fmt(t["accuracy"])} | {_fmt(t["precision"])} | '
        f'{_fmt(t["recall"])} | {_fmt(t["mean_delay_s"])} | {_fmt(t["max_delay_s"])} | '
        f'{t["false_alarm_flights"]} | {_fmt(t["false_alarms_per_hour"], ".1f")} |'
    )


#: The baselines' rows: key in ``report.json`` -> label (both leave one flight out, the
#: same SVM and alarm rule, :mod:`swift_fdi.alfa.baseline`).
BASELINE_LABELS = {
    'baseline_svm': "the paper's SVM on the IMU (baseline)",
    'baseline_residual_svm': "the paper's SVM on the response monitor's residuals (baseline)",
}


def write_report(
    report: dict,
    results: dict[str, list[FlightResult]],
    baselines: dict[str, list[FlightResult]] | None,
    out: Path,
) -> dict[str, Path]:
    """``report.json``, ``report.md`` and a plot per flight in ``out``; their paths.
    ``baselines``: the baselines' results by their key (:data:`BASELINE_LABELS`)."""
    import json

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for key, results_of in (baselines or {}).items():
        report[key] = summarise(results_of) | {'flights': flight_rows(results_of)}
    (out / 'report.json').write_text(json.dumps(_clean(report), indent=1) + '\n')
    lines = [
        f'# Health monitors on ALFA flights, {report.get("protocol", "leave one flight out")}',
        '',
        f'Data: {report["dataset"]}, `{report["path"]}`. Command: `swift-fdi alfa-eval`.'
        + (
            f' Not scored (no ground truth): {", ".join(report["unscored"])}.'
            if report.get('unscored')
            else ''
        ),
        '',
        '| method | flights | accuracy | precision | recall | mean delay (s) | max delay (s) '
        '| fault-free flights with a false alarm | false alarms per flight-hour |',
        '|---|---|---|---|---|---|---|---|---|',
    ]
    for m, label in MONITOR_LABELS.items():
        lines.append(_row(label, report['monitors'][m]['totals']))
    for key, label in BASELINE_LABELS.items():
        if key in report:
            lines.append(_row(label, report[key]['totals']))
    a = ANCHOR
    lines += [
        f'| Keipour et al. 2019 (anchor, 22 flights) | 22 | {a["accuracy"]} | {a["precision"]} '
        f'| {a["recall"]} | {a["mean_delay_s"]} | {a["max_delay_s"]} | | |',
        '',
        f'Headline: {HEADLINE}. Rows over surface failures (elevator, aileron, rudder) and '
        'fault-free flights (the throttle check: engine failures and fault-free flights). A '
        'fault flight is correct when the first alarm follows the onset; a fault-free one when '
        'it raises none. ALFA emulates a failure by holding the failed channel in the '
        "autopilot's output, so rc/out of that channel stops moving: the output-channel "
        'checks read that emulation, not the aircraft (rc/out is the command sent to the servo, '
        'not the surface position), and cannot see a jammed surface whose servo is still '
        'commanded or a loss of effectiveness. The response monitor reads what the anchor '
        'reads (commanded and measured attitude and rates).',
        '',
        '| group | flights | '
        + ' | '.join(f'{m}: accuracy, mean delay (s)' for m in MONITORS)
        + ' |',
        '|---|---|' + '---|' * len(MONITORS),
    ]
    for kind in report['monitors'][HEADLINE]['by_kind']:
        cells = []
        for m in MONITORS:
            g = report['monitors'][m]['by_kind'][kind]
            watched = kind in watched_kinds(m)
            cells.append(f'{_fmt(g["accuracy"])}, {_fmt(g["mean_delay_s"])}' if watched else '-')
        n = report['monitors'][HEADLINE]['by_kind'][kind]['flights']
        lines.append(f'| {kind} | {n} | ' + ' | '.join(cells) + ' |')
    runs = report.get('servo_quiet_runs', {})
    if runs:
        lines += [
            '',
            'How long a healthy output (the surfaces, the throttle) stays exactly unchanged '
            '(fault-free parts of all the flights, after the warm-up), whatever its drive: a '
            'held output cannot be told from it sooner unless it is driven hard.',
            '',
            '| output | longest unchanged (s) | in flight | output rate (Hz) |',
            '|---|---|---|---|',
        ]
        for name, r in runs.items():
            lines.append(
                f'| {name} | {r["longest_unchanged_s"]:.2f} | {r["flight"]} | {r["rate_hz"]:.1f} |'
            )
    lines += [
        '',
        '| flight | failure | onset (s) | '
        + ' | '.join(f'{m}: first alarm (s), false alarms' for m in MONITORS)
        + ' | response monitor chosen on the other flights | topics not recorded '
        "| why (the response monitor's scores over their thresholds) |",
        '|---|---|---|' + '---|' * (len(MONITORS) + 3),
    ]
    for i, r in enumerate(results[HEADLINE]):
        p = r.params.response
        cells = []
        for m in MONITORS:
            x = results[m][i]
            if not x.monitored:
                cells.append('no input')
                continue
            # an alarm before the onset is wrong for any monitor; a miss only where it watches
            wrong = x.false_alarms > 0 or (not x.correct and x.kind in watched_kinds(m))
            cells.append(
                f'{_fmt(x.first_alarm_s, ".1f")}, {x.false_alarms}{" (wrong)" if wrong else ""}'
            )
        lines.append(
            f'| {r.name} | {r.kind} | {_fmt(r.onset_s, ".1f")} | ' + ' | '.join(cells) + ' | '
            f'drift {p.drift:g}, forgetting {p.forgetting:g}, horizon {p.horizon}, '
            f'persistence {p.persistence}, statistic {p.statistic}, '
            f'rate-limited {"/".join(r.params.design.rate_limited) or "none"}, '
            f'warm-up {r.params.design.warmup_s:g} s | '
            f'{", ".join(r.signals.missing) if r.signals else ""} | '
            f'{response_evidence(r)["why"] if r.monitored else "no input"} |'
        )
    (out / 'report.md').write_text('\n'.join(lines) + '\n')
    plots = out / 'flights'
    plots.mkdir(exist_ok=True)
    return {
        'json': out / 'report.json',
        'markdown': out / 'report.md',
        'plots': plot_flights(results[HEADLINE], plots),
    }


def plot_flights(results: list[FlightResult], folder: Path) -> Path:
    """One PNG per flight: commanded vs measured attitude, each response channel's score
    over its threshold, each servo output's score over its threshold, the onset and the
    first alarm."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    for r in results:
        fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
        sig = r.signals
        for name, (u, y) in sig.pairs.items():
            (line,) = axes[0].plot(sig.t_s, y, lw=0.8, label=f'{name} measured')
            axes[0].plot(sig.t_s, u, lw=0.6, ls='--', color=line.get_color())
        axes[0].set_ylabel('rad (dashed: commanded)')
        for name, score in r.scores.items():
            axes[1].plot(r.t_s, score, lw=0.8, label=f'{name} score / threshold')
        axes[1].set_ylabel('response CUSUM / thr.')
        for name, score in r.servo_scores.items():
            axes[2].plot(sig.servo_t_s, score, lw=0.8, label=f'{name} output')
        axes[2].set_ylabel('servo held evidence / thr.')
        axes[2].set_xlabel('time since the first message, s')
        for ax in axes[1:]:
            ax.axhline(1.0, color='k', ls=':', lw=0.8, label='threshold')
        for ax in axes:
            ax.legend(loc='upper left', fontsize=7)
            if r.onset_s is not None:
                ax.axvline(r.onset_s, color='r', lw=1.0)
            if r.first_alarm_s is not None:
                ax.axvline(r.first_alarm_s, color='m', ls='--', lw=1.0)
        axes[0].set_title(
            f'{r.name}: {r.kind} (red onset, magenta first alarm of {r.monitor})', fontsize=9
        )
        fig.tight_layout()
        fig.savefig(folder / f'{r.name}.png', dpi=90)
        plt.close(fig)
    return folder


def plot_learning_curve(curve: dict, path: Path) -> Path:
    """Accuracy, recall and false-alarm flights of the headline monitor against the number
    of training flights (each draw a dot, the mean a line)."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    for ax, key, label in zip(
        axes,
        ('accuracy', 'recall', 'false_alarm_flights'),
        ('accuracy', 'recall', 'fault-free flights with an alarm'),
        strict=True,
    ):
        xs = [r['train_flights'] for r in curve['rows']]
        ys = [r[key] for r in curve['rows']]
        ax.plot(xs, ys, 'o', alpha=0.4)
        means = [(s['train_flights'], s.get(f'{key}_mean')) for s in curve['summary']]
        ax.plot(
            [m[0] for m in means if m[1] is not None],
            [m[1] for m in means if m[1] is not None],
            '-',
        )
        ax.set_xlabel('training flights')
        ax.set_title(label)
    fig.suptitle(f'{curve["headline"]} monitor, the flights left out scored ({curve["path"]})')
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
