"""swift-fdi train --quick: deterministic files that load back."""

from pathlib import Path
import subprocess
import sys

from swift_fdi.learn.artifacts import (
    load_manifest,
    load_model,
)

BIN = Path(sys.executable).parent


def _run(*args, timeout=300):
    return subprocess.run(
        [str(BIN / 'swift-fdi'), *args], capture_output=True, text=True, timeout=timeout
    )


def test_train_quick_is_deterministic_and_loadable(tmp_path):
    for d in ('a', 'b'):
        r = _run('train', '--out', str(tmp_path / d), '--quick', '--evaluations', '3')
        assert r.returncode == 0, r.stderr[-2000:]
    a, b = load_manifest(tmp_path / 'a'), load_manifest(tmp_path / 'b')
    for name in ('elevator', 'aileron', 'isolator'):
        assert a['models'][name]['sha256'] == b['models'][name]['sha256']
        m = load_model(tmp_path / 'a', name).model
        assert m.n_features_in_ == 6
    assert a['filter'] == {'kind': 'causal', 'window': 25}
    assert a['sample_rate_hz'] == 50.0
    assert len(a['training']['flights']) == 8
    assert a['evaluation']['elevator']['cm']


def test_train_the_residual_models_quick(tmp_path):
    """``--features innovation``: the residual models, their manifest naming the feature set
    and the channels and each detector's alarm rule from the budget, that rule evaluated on
    unseen flights, every flight recorded."""
    from swift_fdi.core.posterior import load_posterior
    from swift_msgs_py.names import INNOVATION_CHANNELS

    out = tmp_path / 'r'
    r = _run('train', '--features', 'innovation', '--quick', '--evaluations', '3', '--out', out)
    assert r.returncode == 0, r.stderr[-2000:]
    m = load_manifest(out)
    assert m['feature_set'] == 'innovation' and m['features'] == list(INNOVATION_CHANNELS)
    assert m['filter'] == {'kind': 'causal', 'window': 25, 'of': 'innovation'}
    assert {f['seed'] for f in m['training']['flights']} <= set(range(606000, 606500))
    for name in ('elevator', 'aileron'):
        e = m['evaluation'][name]
        assert e['faults'] >= 1 and 0 <= e['found'] <= e['faults'] and e['nominal_hours'] > 0
        assert f'{e["found"]} of {e["faults"]} unseen {name}' in r.stdout
        # the alarm rule from the budget on calibration flights, and evaluated with it
        alarm = m['models'][name]['alarm']
        assert alarm['seed_first'] == 607000
        assert set(alarm['by_turbulence']) == {'none', 'light', 'moderate'}
        assert alarm['by_turbulence']['light']['calibration']['hours'] > 0
        assert e['alarm_rule'] == {'light': list(load_posterior(out, name).alarm_rule('light'))}
    assert load_posterior(out, 'isolator').feature_set == 'innovation'
