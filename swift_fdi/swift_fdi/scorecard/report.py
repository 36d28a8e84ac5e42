"""``report.md`` and the plots of a scorecard, written into a new folder atomically."""

from __future__ import annotations

import json
import math
from pathlib import Path
import shutil
import tempfile

import numpy as np

from swift_fdi.scorecard.campaign import MAGNITUDE_AFTER_S, MONITORS, ORACLE
from swift_fdi.scorecard.protocol import TARGETS
from swift_fdi.scorecard.scoring import cell_label, condition_label


def _f(v, digits: int = 2, unit: str = '') -> str:
    if v is None:
        return '-'
    if isinstance(v, float) and math.isinf(v):
        return 'inf'
    return f'{v:.{digits}f}{unit}'


def monitor_summary(card: dict) -> list[dict]:
    """Per monitor, over the targeted cells: how many meet every target, and the figures
    that decide it (the README's table)."""
    out = []
    nominal = {r['monitor']: r for r in card['nominal'] if r['turbulence'] == 'all'}
    for mon in MONITORS:
        rows = [r for r in card['rows'] if r['monitor'] == mon and r['targeted'] and r['flights']]
        det = [r['detection_rate'] for r in rows]
        odet = [r['oracle_detection_rate'] for r in rows]
        ratio = [r['delay_vs_oracle'] for r in rows if r['delay_vs_oracle'] is not None]
        iso = [r['isolation_accuracy'] for r in rows if r['isolation_accuracy'] is not None]
        kind = [r['kind_accuracy'] for r in rows if r['kind_accuracy'] is not None]
        mag = [r['magnitude_error_p95'] for r in rows if r['magnitude_error_p95'] is not None]
        out.append(
            {
                'monitor': mon,
                'targeted_cells': len(rows),
                'cells_meeting_targets': sum(not r['misses'] for r in rows),
                'detection_rate_mean': float(np.mean(det)) if det else None,
                'oracle_detection_rate_mean': float(np.mean(odet)) if odet else None,
                'delay_vs_oracle_median': float(np.median(ratio)) if ratio else None,
                'isolation_accuracy_mean': float(np.mean(iso)) if iso else None,
                'kind_accuracy_mean': float(np.mean(kind)) if kind else None,
                'magnitude_error_p95_worst': float(np.max(mag)) if mag else None,
                'fa_per_hour': nominal.get(mon, {}).get('fa_per_hour'),
                'fa_per_hour_upper95': nominal.get(mon, {}).get('fa_per_hour_upper95'),
            }
        )
    return out


def summary_table(card: dict) -> list[str]:
    """The per-monitor summary as markdown lines."""
    o = next(
        (r for r in card['nominal'] if r['monitor'] == ORACLE and r['turbulence'] == 'all'), {}
    )
    lines = [
        '| monitor | targeted cells meeting all targets | detection (oracle) '
        '| median delay / oracle | isolation | kind | worst LOE error p95 '
        '| false alarms / h (95 % upper) |',
        '|---|---|---|---|---|---|---|---|',
    ]
    for s in monitor_summary(card):
        lines.append(
            f'| {s["monitor"]} | {s["cells_meeting_targets"]} of {s["targeted_cells"]} | '
            f'{_f(s["detection_rate_mean"])} ({_f(s["oracle_detection_rate_mean"])}) | '
            f'{_f(s["delay_vs_oracle_median"], 1)} | {_f(s["isolation_accuracy_mean"])} | '
            f'{_f(s["kind_accuracy_mean"])} | {_f(s["magnitude_error_p95_worst"])} | '
            f'{_f(s["fa_per_hour"], 1)} ({_f(s["fa_per_hour_upper95"], 1)}) |'
        )
    if o:
        lines.append(
            f'| oracle (worst of its tests) | - | - | 1 | - | - | - | '
            f'{_f(o["fa_per_hour"], 2)} ({_f(o["fa_per_hour_upper95"], 2)}) |'
        )
    return lines


def miss_sentence(row: dict) -> str:
    """One computed sentence for a targeted row that misses a target."""
    head = f'{row["monitor"]}, {cell_label(row)}, {condition_label(row)}: '
    if row['detection_rate'] == 0:
        return head + (
            f'detects none of its {row["flights"]} flights, of which the oracle detects '
            f'{row["oracle_detection_rate"] * 100:.0f} %.'
        )
    parts = []
    if 'detection' in row['misses']:
        parts.append(
            f'detects {row["detection_rate"] * 100:.0f} % of the flights where the oracle '
            f'detects {row["oracle_detection_rate"] * 100:.0f} %'
        )
    if 'delay' in row['misses']:
        od = row['oracle_delay_median_s']
        limit = max(TARGETS['delay_s_floor'], TARGETS['delay_vs_oracle'] * od)
        parts.append(
            f'its median delay is {row["delay_median_s"]:.1f} s against a limit of '
            f'{limit:.1f} s (oracle {od:.2f} s)'
        )
    if 'isolation' in row['misses']:
        parts.append(
            f'it names the right surface in {row["isolation_accuracy"] * 100:.0f} % of its '
            'detections'
        )
    if 'kind' in row['misses']:
        parts.append(f'it names the fault kind in {_f(row["kind_accuracy"])} of its detections')
    if 'magnitude' in row['misses']:
        parts.append(
            f'its LOE estimate is off by up to {_f(row["magnitude_error_p95"])} (p95) '
            f'{MAGNITUDE_AFTER_S:g} s after the detection'
        )
    return head + '; '.join(parts) + '.'


def _left_lines(card: dict) -> list[str]:
    """A sentence on the cells whose every flight left the envelope (nothing scored)."""
    gone = sorted(
        {
            f'{cell_label(r)} ({condition_label(r)})'
            for r in card['rows']
            if not r['flights'] and r['monitor'] == next(iter(MONITORS))
        }
    )
    if not gone:
        return []
    return [
        f'{len(gone)} cells had every flight leave the envelope (ground contact, stall) and '
        f'are not scored: {"; ".join(gone)}.'
    ]


#: The costs of the active mode as the report shows them: (key, label, scale, unit).
COST_COLUMNS = (
    ('pitch_rms_rad', 'pitch RMS', 180 / math.pi, 'deg'),
    ('roll_rms_rad', 'roll RMS', 180 / math.pi, 'deg'),
    ('altitude_rms_m', 'altitude RMS', 1.0, 'm'),
    ('cross_track_rms_m', 'cross-track RMS', 1.0, 'm'),
    ('elevator_rate_rms_radps', 'elevator rate RMS', 180 / math.pi, 'deg/s'),
    ('aileron_rate_rms_radps', 'aileron rate RMS', 180 / math.pi, 'deg/s'),
)


def active_lines(card: dict) -> list[str]:
    """The active mode against the pilot's inputs alone on the same seeds: delays per
    monitor and fault cell, and the costs on the nominal flights ([] without it)."""
    act = card.get('active') or []
    if not act:
        return []
    lines = [
        '',
        '## Active mode (multisine on elevator and aileron) against the pilot inputs alone',
        '',
        'The same seeds flown twice: the pilot inputs, then the pilot inputs and the '
        'multisine. Median delay in s (detected share), pilot -> active; no targets.',
        '',
    ]
    mons = [m for m in (*MONITORS, ORACLE) if any(m in c for a in act for c in a['cells'])]
    lines += [
        '| condition | fault | ' + ' | '.join(mons) + ' |',
        '|---|---|' + '---|' * len(mons),
    ]

    def cell_text(got: dict) -> str:
        p, a = got.get('pilot'), got.get('active')
        if not p or not a:
            return '-'
        return (
            f'{_f(p["delay_median_s"], 1)} ({_f(p["detection_rate"])}) -> '
            f'{_f(a["delay_median_s"], 1)} ({_f(a["detection_rate"])})'
        )

    for a in act:
        cond = f'{a["turbulence"]}, {a["airspeed_mps"]:g} m/s'
        for c in a['cells']:
            lines.append(
                f'| {cond} | {cell_label(c)} | '
                + ' | '.join(cell_text(c.get(m, {})) for m in mons)
                + ' |'
            )
    lines += [
        '',
        'What it costs, nominal flights (median over the flight pairs: pilot -> active, and '
        'the median ratio):',
        '',
        '| condition | pairs | '
        + ' | '.join(f'{lab} ({u})' for _, lab, _, u in COST_COLUMNS)
        + ' |',
        '|---|---|' + '---|' * len(COST_COLUMNS),
    ]
    for a in act:
        cells = []
        for key, _, scale, _ in COST_COLUMNS:
            c = a['cost'][key]
            p = None if c['pilot'] is None else c['pilot'] * scale
            q = None if c['active'] is None else c['active'] * scale
            cells.append(f'{_f(p)} -> {_f(q)} (x{_f(c["ratio"])})')
        lines.append(
            f'| {a["turbulence"]}, {a["airspeed_mps"]:g} m/s | {a["nominal_pairs"]} | '
            + ' | '.join(cells)
            + ' |'
        )
    return lines


def report_lines(card: dict) -> list[str]:
    p = card['protocol']
    lines = [
        '# Detection scorecard',
        '',
        f'{p["flights"]} flights ({p["left_envelope_total"]} left the envelope and are left out: '
        f'{p["left_envelope"]}); seeds from {p["seed_base"]}; oracle threshold '
        f'{p["oracle_threshold_nats"]:.1f} nats (false-alarm budget '
        f'{p["fa_budget_per_hour"]} per hour).',
        '',
        '## Per monitor (targeted cells: LOE >= 20 %, stuck, hard-over, pilot excitation on)',
        '',
        *summary_table(card),
        '',
        *_left_lines(card),
        '',
        '## False alarms on nominal flights',
        '',
        '| monitor | condition | flight-hours | false alarms | per hour | 95 % upper '
        '| flights with one (most in one) |',
        '|---|---|---|---|---|---|---|',
    ]
    for r in card['nominal']:
        cond = 'all' if r['turbulence'] == 'all' else condition_label(r)
        spread = (
            f'{r["flights_with_alarms"]} ({r["most_alarms_in_a_flight"]})'
            if 'flights_with_alarms' in r
            else '-'
        )
        lines.append(
            f'| {r["monitor"]} | {cond} | {r["flight_hours"]:.2f} | {r["false_alarms"]} | '
            f'{r["fa_per_hour"]:.2f} | {r["fa_per_hour_upper95"]:.2f} | {spread} |'
        )
    lines += ['', '## Posterior calibration', '', '| posterior | ECE | samples |', '|---|---|---|']
    lines += [
        f'| {c["monitor"]} | {_f(c["ece"], 3)} | {c["samples"]} |' for c in card['calibration']
    ]
    lines += [
        '',
        '## Every cell',
        '',
        '| monitor | condition | fault | flights | detected | median / p95 delay s '
        '| oracle detected | oracle median / p95 s | isolation | kind | LOE error p95 |',
        '|---|---|---|---|---|---|---|---|---|---|---|',
    ]
    for r in card['rows']:
        lines.append(
            f'| {r["monitor"]} | {condition_label(r)} | {cell_label(r)} | {r["flights"]} | '
            f'{_f(r["detection_rate"])} | {_f(r["delay_median_s"], 1)} / '
            f'{_f(r["delay_p95_s"], 1)} | '
            f'{_f(r["oracle_detection_rate"])} | {_f(r["oracle_delay_median_s"], 2)} / '
            f'{_f(r["oracle_delay_p95_s"], 2)} | {_f(r["isolation_accuracy"])} | '
            f'{_f(r["kind_accuracy"])} | {_f(r["magnitude_error_p95"])} |'
        )
    missing = [r for r in card['rows'] if r['misses']]
    lines += [
        '',
        f'## Targets missed ({len(missing)} of '
        f'{sum(r["targeted"] for r in card["rows"])} targeted rows)',
        '',
    ]
    lines += [f'- {miss_sentence(r)}' for r in missing]
    lines += active_lines(card)
    lines += [
        '',
        'Plots: `curves.png` (delay against false-alarm rate), `heatmap.png` (detection per '
        'condition and fault), `reliability.png` (posterior calibration)'
        + (
            '; `active.png` (the active mode against the pilot inputs)'
            if card.get('active')
            else ''
        )
        + '.',
    ]
    return lines


def plot_curves(card: dict, path: Path) -> None:
    import matplotlib.pyplot as plt

    surfaces = sorted({c['surface'] for c in card['curves']})
    fig, axes = plt.subplots(
        1, max(1, len(surfaces)), figsize=(6 * max(1, len(surfaces)), 4.5), squeeze=False
    )
    for ax, surface in zip(axes[0], surfaces, strict=False):
        for c in (c for c in card['curves'] if c['surface'] == surface):
            pts = [p for p in c['points'] if p['delay_median_s'] is not None]
            x = [max(p['fa_per_hour'], 1e-3) for p in pts]
            ax.plot(x, [p['delay_median_s'] for p in pts], 'o-', label=c['monitor'])
        for r in card['nominal']:
            if r['turbulence'] != 'all' or r['monitor'] == ORACLE:
                continue
            rows = [
                x
                for x in card['rows']
                if x['monitor'] == r['monitor'] and x['surface'] == surface and x['targeted']
            ]
            d = [x['delay_median_s'] for x in rows if x['delay_median_s'] is not None]
            if d:
                ax.plot(
                    [max(r['fa_per_hour'], 1e-3)],
                    [np.median(d)],
                    's',
                    label=f'{r["monitor"]} as shipped (median of detected)',
                )
        ax.axvline(TARGETS['fa_per_hour_upper95'], color='k', ls='--', lw=0.8, label='target FA/h')
        ax.axhline(TARGETS['delay_s_floor'], color='grey', ls=':', lw=0.8, label='delay floor 1 s')
        ax.set_xscale('log')
        ax.set_yscale('log')
        ax.set_xlabel('false alarms per flight-hour, nominal flights (none: drawn at 0.001)')
        ax.set_ylabel('median delay, targeted faults (s)')
        ax.set_title(f'{surface} faults')
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_heatmap(card: dict, path: Path) -> None:
    import matplotlib.pyplot as plt

    rows = card['rows']
    conds = sorted({condition_label(r) for r in rows})
    cells = list(dict.fromkeys(cell_label(r) for r in rows))
    panels = [*MONITORS, ORACLE]
    fig, axes = plt.subplots(
        1, len(panels), figsize=(3.2 * len(panels), 0.3 * len(cells) + 2), squeeze=False
    )
    for ax, mon in zip(axes[0], panels, strict=True):
        grid = np.full((len(cells), len(conds)), np.nan)
        for r in rows:
            if r['monitor'] == (mon if mon != ORACLE else 'elevator_svm'):
                key = 'oracle_detection_rate' if mon == ORACLE else 'detection_rate'
                value = r[key]
                grid[cells.index(cell_label(r)), conds.index(condition_label(r))] = (
                    np.nan if value is None else value
                )
        im = ax.imshow(grid, vmin=0, vmax=1, cmap='viridis', aspect='auto')
        ax.set_title(mon, fontsize=9)
        ax.set_xticks(range(len(conds)), conds, rotation=90, fontsize=6)
        ax.set_yticks(
            range(len(cells)), cells if mon == panels[0] else [''] * len(cells), fontsize=6
        )
    fig.colorbar(im, ax=axes[0].tolist(), shrink=0.6, label='detection rate')
    fig.savefig(path, dpi=110, bbox_inches='tight')
    plt.close(fig)


def plot_reliability(card: dict, path: Path) -> None:
    import matplotlib.pyplot as plt

    cal = card['calibration']
    fig, axes = plt.subplots(1, max(1, len(cal)), figsize=(4 * max(1, len(cal)), 4), squeeze=False)
    for ax, c in zip(axes[0], cal, strict=False):
        pts = [
            (p, f)
            for p, f in zip(c['bin_mean_posterior'], c['bin_fault_frequency'], strict=True)
            if p is not None
        ]
        ax.plot([0, 1], [0, 1], 'k:', lw=0.8)
        if pts:
            ax.plot(*zip(*pts, strict=True), 'o-')
        ax.set_title(f'{c["monitor"]} (ECE {_f(c["ece"], 3)})', fontsize=9)
        ax.set_xlabel('published posterior')
        ax.set_ylabel('observed fault frequency')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_active(card: dict, path: Path) -> None:
    """Median delay, pilot inputs alone against the active mode, per condition, for each
    LOE cell of the comparison (a panel each): the oracle, the estimator and the residual SVM
    of the cell's surface (the SVMs on the raw IMU read the multisine itself as a fault: the
    nominal rows); a monitor that detected under half a cell's flights has no bar there."""
    import matplotlib.pyplot as plt

    act = card['active']
    cells = [c for c in act[0]['cells'] if c['kind'] == 'loe']
    if not cells:
        return
    conds = [f'{a["turbulence"]}\n{a["airspeed_mps"]:g} m/s' for a in act]
    ncol = min(2, len(cells))
    nrow = math.ceil(len(cells) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(6.5 * ncol, 3.4 * nrow + 0.6), squeeze=False)
    x = np.arange(len(act))
    for ax, cell in zip(axes.flat, cells, strict=False):
        mons = (ORACLE, 'estimator', f'{cell["surface"]}_residual_svm')
        width = 0.8 / (2 * len(mons))
        for j, mon in enumerate(mons):
            for k, e in enumerate(('pilot', 'active')):
                vals = []
                for a in act:
                    c = next(c for c in a['cells'] if cell_label(c) == cell_label(cell))
                    got = c.get(mon, {}).get(e) or {}
                    d = got.get('delay_median_s')
                    few = (got.get('detection_rate') or 0.0) < 0.5
                    vals.append(np.nan if d is None or few else d)
                ax.bar(
                    x + (2 * j + k - len(mons) + 0.5) * width,
                    vals,
                    width,
                    color=f'C{j}',
                    alpha=0.4 if e == 'pilot' else 1.0,
                    label=f'{mon.replace(cell["surface"] + "_", "")}, {e}',
                )
        ax.set_xticks(x, conds, fontsize=7)
        ax.set_yscale('log')
        ax.set_ylim(bottom=0.1)
        ax.set_ylabel('median delay after the fault (s)', fontsize=8)
        ax.set_title(f'{cell_label(cell)}: pilot inputs (pale), active mode (full)', fontsize=9)
        ax.legend(fontsize=6, ncol=3)
    for ax in list(axes.flat)[len(cells) :]:
        ax.set_visible(False)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def check_out_folder(out: str | Path) -> Path:
    """``out`` as a Path; ValueError when it exists and is not an empty folder (checked
    before a campaign, and again before writing)."""
    out = Path(out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ValueError(f'{out} exists and is not an empty folder: give a new --out folder')
    return out


def write_scorecard(card: dict, out: str | Path) -> Path:
    """Write scorecard.json, report.md and the plots into ``out`` (new or empty), through a
    temporary folder renamed at the end: nothing half-written is ever left."""
    out = check_out_folder(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f'.{out.name}.', dir=out.parent))
    try:
        (tmp / 'scorecard.json').write_text(
            json.dumps(card, indent=1, allow_nan=False, default=_json)
        )
        (tmp / 'report.md').write_text('\n'.join(report_lines(card)) + '\n')
        plot_curves(card, tmp / 'curves.png')
        plot_heatmap(card, tmp / 'heatmap.png')
        plot_reliability(card, tmp / 'reliability.png')
        if card.get('active'):
            plot_active(card, tmp / 'active.png')
        if out.exists():
            out.rmdir()
        tmp.replace(out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out


def _json(v):
    raise TypeError(f'not JSON: {v!r}')
