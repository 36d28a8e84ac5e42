"""The health monitors on real ALFA flights against the published detector.

Leave one flight out over the flights in ``--path`` (CSV folders or converted bags), scored as
Keipour, Mousaei, Scherer (ICRA 2019) scored theirs: see ``swift_fdi/swift_fdi/alfa/``. Prints
the report's table, then, as its last line, one JSON object:

* ``accuracy``, ``precision``, ``recall``, ``mean_delay_s``, ``max_delay_s``,
  ``false_alarm_flights`` over the surface-failure and fault-free flights, of the headline:
  the command/response monitor (what the anchor reads; issue 17's targets: accuracy,
  precision, recall >= 0.90, mean delay <= 2.0 s, worst <= 5 s, no fault-free flight with an
  alarm);
* ``output_hold_...``: the output-channel integrity check (a surface's rc/out held), which
  sees ALFA's emulation of a failure rather than the aircraft, reported beside it;
* ``throttle_hold_...``: the same check on the throttle over the engine-failure and
  fault-free flights (no target; the anchor reports no engine figures);
* ``anchor_accuracy`` (0.8636) and ``anchor_mean_delay_s`` (2.02): the published figures;
* ``baseline_accuracy``: the paper's SVM pipeline on the same flights, and
  ``residual_baseline_accuracy``: the same SVM on the response monitor's residuals
  (``--no-baseline`` skips both); ``engines_accuracy``: the headline on the engine
  failures, scored apart; ``flights``; ``wall_s``;
* ``nested_s``: the wall time of the leave-one-flight-out itself, which is nested (each
  fold chooses the response monitor's design, the rate-limited channels and the warm-up, by
  a leave-one-flight-out within its training flights; issue 17's target <= 300 s), and
  ``designs_chosen``: how many folds chose each design.

Run: ``.venv/bin/python bench/alfa_eval.py [--path ../shared/data/alfa] [--out DIR]``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import tempfile
import time

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--path', type=Path, default=ROOT.parent / 'shared/data/alfa')
    parser.add_argument('--out', type=Path, default=None, help='keep the report here')
    parser.add_argument('--no-baseline', action='store_true')
    args = parser.parse_args()

    from swift_fdi.alfa.baseline import baselines
    from swift_fdi.alfa.report import write_report
    from swift_fdi.alfa.score import ANCHOR, HEADLINE, evaluate

    t0 = time.perf_counter()
    report, results = evaluate(args.path)
    nested = time.perf_counter() - t0
    rows = None if args.no_baseline else baselines(args.path, results[HEADLINE])
    wall = time.perf_counter() - t0
    out = args.out or Path(tempfile.mkdtemp(prefix='alfa_eval_'))
    paths = write_report(report, results, rows, out)
    print(paths['markdown'].read_text())
    t = json.loads(paths['json'].read_text())
    tot = t['totals']
    figures = {
        k: tot[k]
        for k in (
            'accuracy',
            'precision',
            'recall',
            'mean_delay_s',
            'max_delay_s',
            'false_alarm_flights',
        )
    }
    for m in ('response', 'output_hold', 'throttle_hold'):
        sub = t['monitors'][m]['totals']
        for k in ('accuracy', 'mean_delay_s', 'max_delay_s', 'false_alarm_flights'):
            figures[f'{m}_{k}'] = sub[k]
    figures['anchor_accuracy'] = ANCHOR['accuracy']
    figures['anchor_mean_delay_s'] = ANCHOR['mean_delay_s']
    if 'baseline_svm' in t:
        figures['baseline_accuracy'] = t['baseline_svm']['totals']['accuracy']
        figures['residual_baseline_accuracy'] = t['baseline_residual_svm']['totals']['accuracy']
    if 'engines' in t['by_kind']:
        figures['engines_accuracy'] = t['by_kind']['engines']['accuracy']
    figures['flights'] = tot['flights']
    figures['wall_s'] = round(wall, 1)
    figures['nested_s'] = round(nested, 1)
    chosen: dict[str, int] = {}
    for fold in t['params'].values():
        d = fold['design']
        name = f'{"/".join(d["rate_limited"]) or "none"}, {d["warmup_s"]:g} s'
        chosen[name] = chosen.get(name, 0) + 1
    figures['designs_chosen'] = chosen
    print(json.dumps({k: round(v, 4) if isinstance(v, float) else v for k, v in figures.items()}))


if __name__ == '__main__':
    main()
