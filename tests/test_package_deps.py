"""Each package's package.xml declares, with its rosdep key, every module its code imports
(what `rosdep install --from-paths` reads), and its setup.py the same third-party
distributions for pip; nothing declared goes unused."""

from __future__ import annotations

import ast
from pathlib import Path
import sys
import xml.etree.ElementTree as ET

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ('swift_msgs_py', 'swift_sim', 'swift_control', 'swift_fdi')
#: The rosdep key of each imported top-level module that is not a ROS package of its own name.
#: Keys ending in -pip name PyPI-only libraries (no Debian package); docs/ros2.md says which
#: keys were not checked against rosdistro.
ROSDEP_KEY = {
    'numpy': 'python3-numpy',
    'scipy': 'python3-scipy',
    'numba': 'python3-numba',
    'sklearn': 'python3-sklearn',
    'joblib': 'python3-joblib',
    'matplotlib': 'python3-matplotlib',
    'tqdm': 'python3-tqdm',
    'threadpoolctl': 'python3-threadpoolctl',
    'control': 'python3-control',
    'ruamel': 'python3-ruamel.yaml',
    'distributed': 'python3-distributed',
    'rosbags': 'python3-rosbags-pip',
    'bayes_opt': 'python3-bayesian-optimization-pip',
}
#: The pip distribution of each of those modules (setup.py's install_requires).
PIP_NAME = {
    'sklearn': 'scikit-learn',
    'ruamel': 'ruamel.yaml',
    'bayes_opt': 'bayesian-optimization',
}
#: ROS packages imported under their own name.
ROS_PACKAGES = {
    'rclpy',
    'rcl_interfaces',
    'sensor_msgs',
    'nav_msgs',
    'diagnostic_msgs',
    'std_msgs',
    'lifecycle_msgs',
    'std_srvs',
    'rosgraph_msgs',
    'builtin_interfaces',
    'ament_index_python',
}


def imported_modules(package: str) -> set[str]:
    """Top-level modules the package's code imports (its own excluded, stdlib excluded)."""
    found: set[str] = set()
    for path in (ROOT / package / package).rglob('*.py'):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                found |= {a.name.split('.')[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                found.add(node.module.split('.')[0])
    return {m for m in found if m not in sys.stdlib_module_names and m != package}


def declared(package: str) -> set[str]:
    """The keys of package.xml's depend, exec_depend and build_export_depend tags."""
    root = ET.parse(ROOT / package / 'package.xml').getroot()
    tags = ('depend', 'exec_depend', 'build_export_depend')
    return {el.text.strip() for t in tags for el in root.iter(t)}


def install_requires(package: str) -> set[str]:
    """setup.py's install_requires, read without running it."""
    tree = ast.parse((ROOT / package / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.keyword) and node.arg == 'install_requires':
            return set(ast.literal_eval(node.value))
    return set()


@pytest.mark.parametrize('package', PACKAGES)
def test_package_xml_declares_what_the_code_imports(package):
    modules = imported_modules(package)
    unknown = modules - set(ROSDEP_KEY) - ROS_PACKAGES - set(PACKAGES)
    assert not unknown, f'{package} imports {sorted(unknown)}: give each its rosdep key here'
    want = {ROSDEP_KEY.get(m, m) for m in modules}
    have = declared(package)
    assert not want - have, f'{package}/package.xml does not declare {sorted(want - have)}'
    assert not have - want, f'{package}/package.xml declares unused {sorted(have - want)}'


@pytest.mark.parametrize('package', PACKAGES)
def test_setup_py_requires_what_the_code_imports(package):
    modules = imported_modules(package) - ROS_PACKAGES
    want = {PIP_NAME.get(m, m) for m in modules}
    assert install_requires(package) == want, (package, sorted(want))
