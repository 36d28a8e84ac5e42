"""The layout's import rules (docs/architecture.md): what runs onboard pulls in nothing it
does not need, and no pure core pulls in rclpy."""

from __future__ import annotations

import json
from pathlib import Path
import subprocess
import sys

ROOT = Path(__file__).resolve().parents[1]


def _modules(folder: str) -> list[str]:
    """The modules under ``folder`` (a package directory relative to the repository)."""
    base = ROOT / folder
    package = folder.split('/', 1)[1].replace('/', '.')
    return sorted(
        package + ('' if p.stem == '__init__' else '.' + p.stem) for p in base.glob('*.py')
    )


def _pulled_in(modules: list[str], watched: tuple[str, ...]) -> dict[str, list[str]]:
    """Import ``modules`` one after another in a fresh interpreter; for each, the ``watched``
    top-level packages that its import added to sys.modules."""
    code = (
        'import importlib, json, sys\n'
        f'watched = set({watched!r})\n'
        'out = {}\n'
        f'for m in {modules!r}:\n'
        '    importlib.import_module(m)\n'
        "    found = sorted({k.split('.')[0] for k in sys.modules} & watched)\n"
        '    if found:\n'
        '        out[m] = found\n'
        '        break\n'
        'print(json.dumps(out))\n'
    )
    r = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, cwd='/')
    assert r.returncode == 0, r.stderr[-1500:]
    return json.loads(r.stdout.strip().splitlines()[-1])


#: The model-based monitor needs the aircraft's model (swift_sim, numba) onboard: it is the
#: one node allowed them (and the container that can host it), and like the others it needs
#: no scikit-learn or joblib.
MODEL_BASED = [
    'swift_fdi.nodes.effectiveness_estimator_node',
    'swift_fdi.nodes.monitor_container_node',
] + _modules('swift_fdi/swift_fdi/estimation')
ONBOARD = [
    m
    for m in _modules('swift_fdi/swift_fdi/core') + _modules('swift_fdi/swift_fdi/nodes')
    if m not in MODEL_BASED
]
PURE = [
    m
    for m in _modules('swift_sim/swift_sim')
    + _modules('swift_control/swift_control')
    + _modules('swift_fdi/swift_fdi/core')
    + _modules('swift_fdi/swift_fdi/learn')
    + _modules('swift_fdi/swift_fdi/paper')
    + _modules('swift_fdi/swift_fdi/alfa')
    + _modules('swift_fdi/swift_fdi/scorecard')
    + _modules('swift_fdi/swift_fdi/estimation')
    + ['swift_fdi.offline.pipeline', 'swift_fdi.offline.batch', 'swift_fdi.cli']
    + ['swift_msgs_py.frames', 'swift_msgs_py.names', 'swift_msgs_py.faults']
    if not m.endswith('_node')
]


def test_the_rules_cover_the_modules_they_name():
    assert {'swift_fdi.core.monitor', 'swift_fdi.nodes.svm_detector_node'} <= set(ONBOARD)
    assert {'swift_fdi.learn.svm', 'swift_sim.stepper', 'swift_fdi.alfa.score'} <= set(PURE)
    assert 'swift_fdi.estimation.bank' in PURE


def test_onboard_code_imports_no_numba_sklearn_joblib_or_the_simulator():
    assert _pulled_in(ONBOARD, ('numba', 'sklearn', 'joblib', 'swift_sim')) == {}


def test_the_model_based_monitor_imports_no_sklearn_or_joblib():
    assert _pulled_in(MODEL_BASED, ('sklearn', 'joblib')) == {}


def test_pure_cores_do_not_import_rclpy():
    assert _pulled_in(PURE, ('rclpy',)) == {}


def test_the_check_itself_sees_an_import():
    # the rule would pass vacuously if the check could not see a package being imported
    assert _pulled_in(['swift_fdi.learn.svm'], ('sklearn',)) == {
        'swift_fdi.learn.svm': ['sklearn']
    }
