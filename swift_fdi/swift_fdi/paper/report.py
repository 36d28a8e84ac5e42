"""``report.md``: every paper table side by side with ours, a sentence on each difference, and
the flight-level evaluation beside the paper's protocol."""

from __future__ import annotations

import json
from pathlib import Path

from swift_fdi.core.status import fmt_number

#: Why our figures can differ from the paper's, per table: mechanisms of our simulator and
#: data, not results (the numbers beside each sentence are measured in the run).
REASONS: dict[str, str] = {
    'table3_elevator_untuned': (
        'In calm air without inputs every nominal sample is the same trim point, so any '
        'departure after the fault separates cleanly, as in the paper.'
    ),
    'table4_aileron_untuned': (
        'Our aileron trims at 0 deg and the spiral mode diverges open loop, so our aileron '
        'flights close a lateral loop and fly doublets in light turbulence (paper.py); a '
        '10-20% LOE then only scales the roll response, which single samples barely show, '
        "while the paper's aircraft diverged in roll after the fault."
    ),
    'table5_aileron_tuned': (
        'Tuning cannot create a separation the samples lack; the paper reached its figures '
        'with kernel scales near 5e-4, which on a diverging flight separate by memorising '
        'neighbouring samples.'
    ),
    'table6_cross_correlation': (
        'Each model learnt "nominal" from its own flights: the elevator model one calm trim '
        "point, the aileron model a lateral loop in turbulence, so the other surface's flights "
        'are off their nominal and a cross test measures that domain shift.'
    ),
    'table7_isolator': (
        'The faulty segments of the two flights differ in kind (a pitch departure in calm air '
        'against roll doublets in turbulence), so they separate easily.'
    ),
    'table8_noise_snr20_elevator_loe50': (
        "Noise at 20 dB SNR scales with each channel's power; our flight's nominal part "
        "is one trim point, so the fault's departure stays visible above the noise, and a "
        '10-sample moving mean almost removes the noise; the causal filter (extra rows) lags '
        'by half a window.'
    ),
    'table9_closed_loop_elevator_loe50_tuned': (
        'Our LQR leaves a small steady-state offset after the fault in calm air, so nominal '
        'and faulty samples stay apart, as in the paper.'
    ),
    'table10_open_loop_model_on_closed_loop_data': (
        "The closed-loop flight trims at 14 m/s, another point than the open-loop model's "
        'only nominal point at 15 m/s, so our open-loop model calls every sample faulty.'
    ),
}


def paper_results() -> dict:
    """The paper's tables (``paper_results.json``, shipped with the package)."""
    return json.loads((Path(__file__).parent / 'data' / 'paper_results.json').read_text())


def paper_cases() -> list[tuple[str, str]]:
    """Every ``(table, case)`` of the paper (case ``''`` for single-row tables)."""
    out = []
    for table, body in paper_results()['tables'].items():
        if 'cm' in body:
            out.append((table, ''))
        else:
            out.extend((table, case) for case in body)
    return out


def _paper_row(table: str, case: str) -> dict:
    body = paper_results()['tables'][table]
    return body if case == '' else body[case]


def _fmt(x, spec: str = '.4f') -> str:
    """A table cell: the shared number rule, '-' when not known."""
    return fmt_number(x, spec, '-')


def _difference(ours: dict, paper: dict) -> str:
    d = ours['f1'] - paper['f1']
    if abs(d) <= 0.01:
        return f'F1 within 0.01 of the paper ({ours["f1"]:.4f} vs {paper["f1"]:.4f}).'
    side = 'higher' if d > 0 else 'lower'
    return f'F1 {abs(d):.3f} {side} than the paper ({ours["f1"]:.4f} vs {paper["f1"]:.4f}).'


def render(results: dict) -> str:
    """The whole report as Markdown."""
    rows = {(r['table'], r['case']): r for r in results['rows']}
    lines = [
        "# The paper's tests on our simulator",
        '',
        'Paper: "Fault Detection in Aircraft Flight Control Actuators Using Support Vector '
        'Machines". Confusion matrices in the paper\'s layout `[[TP, FP], [FN, TN]]`, positive '
        '= nominal (isolator: positive = elevator fault); FP = missed fault, FN = false alarm. '
        'CV = 10-fold cross-validation loss on the training part; delay = time from the fault '
        'to the first sample with P(fault) > 0.5 on the time-ordered flight; alarms = separate '
        'alarms before the fault on that flight (a delay of 0 with many alarms before it is '
        'no detection).',
        '',
        f'Run: `{json.dumps(results.get("config", {}))}`',
        '',
    ]
    current = None
    for table, case in paper_cases():
        if table != current:
            current = table
            lines += [
                f'## {table}',
                '',
                '| case | paper cm | ours cm | paper F1 | ours F1 | paper CV | ours CV | '
                'ours sigma, C | delay s | alarms before fault | n test |',
                '|---|---|---|---|---|---|---|---|---|---|---|',
            ]
            notes = []
        paper = _paper_row(table, case)
        ours = rows.get((table, case))
        if ours is None:
            lines.append(f'| {case or "-"} | {paper["cm"]} | not run | | | | | | | | |')
            continue
        lines.append(
            f'| {case or "-"} | {paper["cm"]} | {ours["cm"]} | {paper["f1"]:.4f} | '
            f'{ours["f1"]:.4f} | {_fmt(paper.get("cv_error"), ".4g")} | '
            f'{_fmt(ours["cv_error"], ".4g")} | {ours["sigma"]:.3g}, {ours["C"]:.3g} | '
            f'{_fmt(ours["detection_delay_s"], ".2f")} | '
            f'{_fmt(ours.get("false_alarms_before_fault"), "d")} | {ours["n_test"]} |'
        )
        notes.append(f'- {case or table}: {_difference(ours, paper)}')
        last = (table, case) == [tc for tc in paper_cases() if tc[0] == table][-1]
        if last:
            lines += [''] + notes + ['', REASONS[table], '']
    extra = results.get('extra_rows', [])
    if extra:
        lines += [
            '## Beyond the paper: the causal moving mean (what a node can compute)',
            '',
            '| table | case | cm | F1 | CV | sigma, C | delay s |',
            '|---|---|---|---|---|---|---|',
        ]
        for r in extra:
            lines.append(
                f'| {r["table"]} | {r["case"]} | {r["cm"]} | {r["f1"]:.4f} | '
                f'{_fmt(r["cv_error"], ".4g")} | {r["sigma"]:.3g}, {r["C"]:.3g} | '
                f'{_fmt(r["detection_delay_s"], ".2f")} |'
            )
        lines.append('')
    if 'flight_level' in results:
        lines += render_flight_level(results['flight_level'])
    return '\n'.join(lines) + '\n'


def render_flight_level(ev: dict) -> list[str]:
    """The honest evaluation section."""
    k = ev['persistence_samples']
    lines = [
        '## Honest evaluation: unseen flights',
        '',
        "The monitors' conditions (both LQR loops, manoeuvres, small-UAV IMU noise, causal "
        'moving mean at 50 Hz), trained on the flights listed in the manifest and tuned by '
        'grouped CV (whole flights held out), then tested on '
        f'{len(ev["flights"])} flights they never saw: other seeds and fault times, LOE levels '
        'not trained on, calm and light turbulence, nominal flights with manoeuvres. '
        f'Alarms: P(fault) > {ev["threshold"]}, on one sample (k1) or {k} consecutive ones '
        f'(k{k}).',
        '',
        f'| model | paper protocol F1 (random split) | unseen-flight F1 | missed detection '
        f'rate | false alarm rate | delay median / p95 s (k{k}) | missed flights (k{k}) | '
        f'false alarms per flight-hour k1 / k{k} |',
        '|---|---|---|---|---|---|---|---|',
    ]
    for name in ('elevator', 'aileron'):
        e = ev[name]
        pp = ev['paper_protocol'][name]
        lines.append(
            f'| {name} | {pp["f1"]:.4f} | {e["f1"]:.4f} | {_fmt(e["missed_detection_rate"])} | '
            f'{_fmt(e["false_alarm_rate"])} | {_fmt(e[f"delay_median_s_k{k}"], ".2f")} / '
            f'{_fmt(e[f"delay_p95_s_k{k}"], ".2f")} | {e[f"missed_flights_k{k}"]} of '
            f'{len(e["fault_flights"])} | {_fmt(e["false_alarms_per_hour_k1"], ".1f")} / '
            f'{_fmt(e[f"false_alarms_per_hour_k{k}"], ".1f")} |'
        )
    iso, pp = ev['isolator'], ev['paper_protocol']['isolator']
    lines += [
        f'| isolator | {pp["f1"]:.4f} | {iso["f1"]:.4f} (accuracy {iso["accuracy"]:.3f}) | | | '
        '| | |',
        '',
    ]
    for name in ('elevator', 'aileron'):
        levels = ev[name].get(f'false_alarms_per_hour_k{k}_by_turbulence', {})
        text = ', '.join(f'{lvl} air {rate:.1f}' for lvl, rate in sorted(levels.items()))
        lines.append(f'- {name} false alarms per flight-hour (k{k}) by turbulence: {text}')
    lines.append('')
    gap = max(ev['paper_protocol'][n]['f1'] - ev[n]['f1'] for n in ('elevator', 'aileron'))
    lines += [
        'What the difference means: the random split tests a model on the neighbours of its '
        'training samples, so it measures how well the model remembers its flights. The '
        'unseen flights measure what a monitor would do on the next flight. Per-sample F1 '
        'is dominated by the nominal class and hides the safety figures: a detector that '
        'calls everything nominal scores F1 near 0.9 here. Read the missed-detection rate, '
        'the missed flights and the false alarms per hour instead. '
        f"The largest F1 drop from the paper's protocol to unseen flights is {gap:+.3f}.",
        '',
        'Physically, with both loops closed the LQR compensates an LOE within seconds and '
        'the IMU returns close to its nominal values; a classifier of single IMU samples can '
        'only see the transient and a small steady-state offset, which turbulence masks. '
        "The paper's near-perfect figures come from calm, open-loop or memorised data.",
        '',
    ]
    for name in ('elevator', 'aileron'):
        lines.append(f'{name} fault flights (delay with k{k} confirmation):')
        lines.append('')
        for f in ev[name]['fault_flights']:
            lines.append(f'- {f["flight"]}: {_fmt(f["delay_s"], ".2f")} s')
        lines.append('')
    return lines
