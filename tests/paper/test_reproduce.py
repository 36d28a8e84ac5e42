"""swift-fdi reproduce --quick: every paper row, the report and the figures."""

import json
from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest
from swift_fdi.paper.report import paper_cases

BIN = Path(sys.executable).parent


def _run(*args, timeout=300):
    return subprocess.run(
        [str(BIN / 'swift-fdi'), *args], capture_output=True, text=True, timeout=timeout
    )


@pytest.fixture(scope='module')
def reproduction(tmp_path_factory):
    out = tmp_path_factory.mktemp('reproduce')
    r = _run('reproduce', '--out', str(out), '--quick')
    assert r.returncode == 0, r.stderr[-2000:]
    return out


def test_reproduce_quick_writes_every_paper_row(reproduction):
    results = json.loads((reproduction / 'results.json').read_text())
    got = [(r['table'], r['case']) for r in results['rows']]
    assert sorted(got) == sorted(paper_cases())
    for r in results['rows']:
        assert {
            'table',
            'case',
            'cm',
            'f1',
            'cv_error',
            'sigma',
            'C',
            'detection_delay_s',
            'n_test',
            'f1_trivial',
            'f1_blocked',
            'conditions',
        } <= r.keys()
        # the trivial predictor says the positive class for every test sample
        n_pos = r['cm'][0][0] + r['cm'][1][0]
        assert r['f1_trivial'] == pytest.approx(2 * n_pos / (n_pos + r['n_test']))
        cm = np.array(r['cm'])
        assert cm.shape == (2, 2) and cm.sum() == r['n_test']
        assert 0.0 <= r['f1'] <= 1.0
    rows = {(r['table'], r['case']): r for r in results['rows']}
    # the paper's headline result holds on our simulator: open-loop elevator LOE is separable
    assert rows[('table3_elevator_untuned', 'loe_50')]['f1'] > 0.99
    # tuning starts from the defaults, so it never ends worse in CV loss
    for loe in ('loe_10', 'loe_15', 'loe_20'):
        tuned = rows[('table5_aileron_tuned', loe)]['cv_error']
        assert tuned <= rows[('table4_aileron_untuned', loe)]['cv_error'] + 1e-12
    extra = {(r['table'], r['case']): r for r in results['extra_rows']}
    assert {'untuned_causal_moving_mean', 'tuned_causal_moving_mean'} <= {c for _, c in extra}
    # the variants our setup forces: turbulent cross test, noise variants, 14 m/s Table 10
    t6 = 'table6_cross_correlation'
    assert (
        extra[(t6, 'elevator_model_loe50_on_aileron_loe15_data_light_turbulence')]['conditions'][
            'turbulence'
        ]
        == 'light'
    )
    assert (
        rows[(t6, 'elevator_model_loe50_on_aileron_loe15_data')]['conditions']['turbulence']
        == 'none'
    )
    t10 = 'table10_open_loop_model_on_closed_loop_data'
    assert rows[(t10, '')]['conditions']['airspeed_mps'] == 15.0
    assert extra[(t10, 'at_14_mps')]['conditions']['airspeed_mps'] == 14.0
    t8 = 'table8_noise_snr20_elevator_loe50'
    assert 'floor' in rows[(t8, 'untuned_no_filter')]['conditions']['noise']
    assert (t8, 'untuned_no_filter_snr_of_all_channels') in extra
    still = results['measurements']['aileron_still_open_loop']
    assert still['max_abs_p_radps_after_fault_loe15'] < 1e-6  # a still aileron's LOE: nothing
    ev = results['flight_level']
    assert {'elevator', 'aileron', 'isolator', 'paper_protocol'} <= ev.keys()
    assert ev['elevator']['nominal_hours'] > 0


def test_reproduce_quick_writes_report_and_figures(reproduction):
    report = (reproduction / 'report.md').read_text()
    for table, _ in paper_cases():
        assert f'## {table}' in report
    assert '## Honest evaluation: unseen flights' in report
    figures = sorted(p.name for p in (reproduction / 'figures').glob('*.png'))
    for name in (
        'fig06_elevator_actual.png',
        'fig10_posterior.png',
        'fig14_bo_aileron15.png',
        'fig17_q_noise.png',
        'fig19_posterior.png',
    ):
        assert name in figures
    assert all((reproduction / 'figures' / f).stat().st_size > 10_000 for f in figures)
