"""``report.md``: every paper table side by side with ours, a sentence on each difference, and
the flight-level evaluation beside the paper's protocol."""

from __future__ import annotations

import json
from pathlib import Path

from swift_fdi.core.status import fmt_number

#: The paper's setup per table (Sections 2.3 and 4; facts about its flights, not results),
#: in the terms each row's ``conditions`` use. A key missing here is not compared.
_OPEN_CALM = {'airspeed_mps': 15.0, 'turbulence': 'none', 'loop': 'open', 'excitation': 'none'}
PAPER_SETUP: dict[str, dict] = {
    'table3_elevator_untuned': _OPEN_CALM,
    'table4_aileron_untuned': _OPEN_CALM,
    'table5_aileron_tuned': _OPEN_CALM,
    'table6_cross_correlation': _OPEN_CALM,
    'table7_isolator': _OPEN_CALM,
    'table8_noise_snr20_elevator_loe50': _OPEN_CALM,
    # the paper's closed loop trims at another point (elevator -10.8 deg), airspeed not given
    'table9_closed_loop_elevator_loe50_tuned': {
        'turbulence': 'none',
        'loop': 'closed (elevator LQR)',
        'excitation': 'none',
    },
    'table10_open_loop_model_on_closed_loop_data': {
        'turbulence': 'none',
        'loop': 'closed (elevator LQR)',
        'excitation': 'none',
    },
}
#: A row reproduces the paper's when its F1 is within this of the paper's.
F1_TOLERANCE = 0.05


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


def setup_differences(table: str, conditions: dict) -> list[str]:
    """How a row's conditions differ from the paper's setup of ``table``, one phrase each."""
    paper = PAPER_SETUP.get(table, {})
    out = []
    for key, want in paper.items():
        have = conditions.get(key)
        if have is not None and have != want:
            out.append(f'{key.replace("_", " ")} {have} (paper: {want})')
    return out


def row_sentence(row: dict, paper: dict | None) -> str:
    """What a row says, computed from its numbers: how far from the paper's F1, how far above
    the trivial predictor, what a time-blocked split leaves, and where our setup differs."""
    f1, parts = row['f1'], []
    if paper is not None:
        d = f1 - paper['f1']
        if abs(d) <= F1_TOLERANCE:
            parts.append(f"F1 {f1:.3f}, within {F1_TOLERANCE} of the paper's {paper['f1']:.3f}.")
        else:
            side = 'below' if d < 0 else 'above'
            parts.append(f"F1 {f1:.3f}, {abs(d):.3f} {side} the paper's {paper['f1']:.3f}.")
    else:
        parts.append(f'F1 {f1:.3f}.')
    trivial = row.get('f1_trivial')
    if trivial is not None and paper is not None and paper['f1'] < trivial:
        parts.append(
            f"The paper's F1 is below always saying the positive class ({trivial:.3f} at our "
            "test set's class balance): its classifier called many nominal samples faulty."
        )
    if trivial is not None:
        if f1 <= trivial + 0.01:
            parts.append(f'No better than always saying the positive class ({trivial:.3f}).')
        else:
            parts.append(
                f'{f1 - trivial:.3f} above always saying the positive class ({trivial:.3f}).'
            )
    blocked = row.get('f1_blocked')
    if blocked is not None:
        if f1 - blocked > F1_TOLERANCE:
            parts.append(
                f'On a time-blocked split {blocked:.3f}: {f1 - blocked:.3f} of the random '
                "split's F1 comes from test samples whose neighbours were trained on."
            )
        else:
            parts.append(f'On a time-blocked split {blocked:.3f}.')
    diff = setup_differences(row['table'], row.get('conditions', {}))
    if diff:
        parts.append('Flown unlike the paper in ' + '; '.join(diff) + '.')
    elif row.get('conditions'):
        parts.append("Flown in the paper's conditions (airspeed, turbulence, loop, excitation).")
    return ' '.join(parts)


def aileron_still_sentence(measurements: dict) -> str:
    """The measured reason the paper's open-loop aileron test cannot be flown here."""
    m = measurements.get('aileron_still_open_loop')
    if not m:
        return ''
    with_fault = m.get('max_abs_p_radps_after_fault_loe15')
    without = m.get('max_abs_p_radps_after_fault_loe0')
    if with_fault is None or without is None:
        return ''
    effect = 'changes nothing' if abs(with_fault - without) < 1e-6 else 'changes the roll rate'
    return (
        'An aileron LOE on a still aileron: in calm open-loop flight with the aileron at its '
        f'0 deg trim, a 15 % LOE leaves the largest roll rate after the fault at '
        f'{with_fault:.3g} rad/s against {without:.3g} rad/s without it, so it {effect}; the '
        "paper's aileron experiment needs an aileron in motion (our doublets and lateral loop)."
    )


def summary_lines(results: dict) -> list[str]:
    """Which rows reproduce the paper's F1, and for the others the first measured difference."""
    rows = {(r['table'], r['case']): r for r in results['rows']}
    ok, off = [], []
    for table, case in paper_cases():
        r = rows.get((table, case))
        if r is None:
            continue
        name = f'{table} {case}'.strip()
        if abs(r['f1'] - _paper_row(table, case)['f1']) <= F1_TOLERANCE:
            ok.append(name)
        else:
            why = setup_differences(table, r.get('conditions', {}))
            off.append(
                f'- {name}: {row_sentence(r, _paper_row(table, case))}' if why or True else ''
            )
    lines = [
        f"{len(ok)} of {len(ok) + len(off)} rows are within {F1_TOLERANCE} of the paper's F1.",
        '',
    ]
    if off:
        lines += ['The others:', ''] + off + ['']
    return lines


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
        'Trivial F1: always saying the positive class on the same test set. Blocked F1: the '
        "same sigma and C refitted with each class's last 20 % in time held out. Every "
        'sentence below is computed from the row it follows.',
        '',
        *summary_lines(results),
    ]
    current = None
    for table, case in paper_cases():
        if table != current:
            current = table
            lines += [
                f'## {table}',
                '',
                '| case | paper cm | ours cm | paper F1 | ours F1 | trivial F1 | blocked F1 | '
                'paper CV | ours CV | ours sigma, C | delay s | alarms before fault | n test |',
                '|---|---|---|---|---|---|---|---|---|---|---|---|---|',
            ]
            notes = []
        paper = _paper_row(table, case)
        ours = rows.get((table, case))
        if ours is None:
            lines.append(f'| {case or "-"} | {paper["cm"]} | not run | | | | | | | | | | |')
            continue
        lines.append(
            f'| {case or "-"} | {paper["cm"]} | {ours["cm"]} | {paper["f1"]:.4f} | '
            f'{ours["f1"]:.4f} | {_fmt(ours.get("f1_trivial"))} | '
            f'{_fmt(ours.get("f1_blocked"))} | '
            f'{_fmt(paper.get("cv_error"), ".4g")} | '
            f'{_fmt(ours["cv_error"], ".4g")} | {ours["sigma"]:.3g}, {ours["C"]:.3g} | '
            f'{_fmt(ours["detection_delay_s"], ".2f")} | '
            f'{_fmt(ours.get("false_alarms_before_fault"), "d")} | {ours["n_test"]} |'
        )
        notes.append(f'- {case or table}: {row_sentence(ours, paper)}')
        last = (table, case) == [tc for tc in paper_cases() if tc[0] == table][-1]
        if last:
            lines += [''] + notes + ['']
            if table in ('table4_aileron_untuned', 'table5_aileron_tuned'):
                still = aileron_still_sentence(results.get('measurements', {}))
                lines += [still, ''] if still else []
    extra = results.get('extra_rows', [])
    if extra:
        lines += [
            "## Extra rows: our setup's other variants, and the causal moving mean",
            '',
            '| table | case | cm | F1 | trivial F1 | blocked F1 | CV | sigma, C | delay s |',
            '|---|---|---|---|---|---|---|---|---|',
        ]
        for r in extra:
            lines.append(
                f'| {r["table"]} | {r["case"]} | {r["cm"]} | {r["f1"]:.4f} | '
                f'{_fmt(r.get("f1_trivial"))} | {_fmt(r.get("f1_blocked"))} | '
                f'{_fmt(r["cv_error"], ".4g")} | {r["sigma"]:.3g}, {r["C"]:.3g} | '
                f'{_fmt(r["detection_delay_s"], ".2f")} |'
            )
        lines.append('')
        for r in extra:
            lines.append(f'- {r["table"]} {r["case"]}: {row_sentence(r, None)}')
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
        'is dominated by the nominal class and hides the safety figures: read the '
        'missed-detection rate, the missed flights and the false alarms per hour instead. '
        f"The largest F1 drop from the paper's protocol to unseen flights is {gap:+.3f}.",
        '',
    ]
    for name in ('elevator', 'aileron'):
        lines.append(f'{name} fault flights (delay with k{k} confirmation):')
        lines.append('')
        for f in ev[name]['fault_flights']:
            lines.append(f'- {f["flight"]}: {_fmt(f["delay_s"], ".2f")} s')
        lines.append('')
    return lines
