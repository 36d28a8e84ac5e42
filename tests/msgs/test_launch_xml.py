"""swift-launch's XML subset: the SIL file's nodes and arguments, errors by name."""

from __future__ import annotations

from pathlib import Path
import xml.etree.ElementTree as ET

import pytest
from swift_msgs_py.launch_xml import LaunchError, LaunchFile, package_share

ROOT = Path(__file__).resolve().parents[2]


def test_sil_launch_file_starts_the_graph_with_its_arguments():
    lf = LaunchFile(
        ROOT / 'swift_sim/launch/sil.launch.xml', {'real_time_factor': '5', 'namespace': 'uav1'}
    )
    names = [n.name for n in lf.nodes]
    assert names == [
        'simulator',
        'lqr_controller',
        'imu_filter',
        'elevator_detector',
        'aileron_detector',
        'control_response',
        'effectiveness_estimator',
        'fault_isolator',
        'diagnostic_aggregator',
    ]
    est = lf.nodes[names.index('effectiveness_estimator')]
    assert est.params['turbulence'] == 'none'  # the flight's own: what the model expects
    sim = lf.nodes[0]
    assert sim.params['real_time_factor'] == '5'
    assert '__ns:=/uav1' in sim.cmd
    surfaces = [n.params.get('surface') for n in lf.nodes[3:5]]
    assert surfaces == ['elevator', 'aileron']
    assert all(n.params.get('use_sim_time') == 'true' for n in lf.nodes[1:])
    without = LaunchFile(ROOT / 'swift_sim/launch/sil.launch.xml', {'aggregate': 'false'})
    assert [n.name for n in without.nodes] == names[:-1]
    no_fdi = LaunchFile(ROOT / 'swift_sim/launch/sil.launch.xml', {'fdi': 'false'})
    assert [n.name for n in no_fdi.nodes] == ['simulator', 'lqr_controller']
    open_loop = LaunchFile(ROOT / 'swift_sim/launch/sil.launch.xml', {'open_loop': 'true'})
    assert 'lqr_controller' not in [n.name for n in open_loop.nodes]
    assert open_loop.nodes[0].params['open_loop'] == 'true'


def test_launch_defaults_are_the_code_defaults():
    """The XML argument defaults repeat three numbers of the code; they must not drift."""
    from swift_sim.feedback import CONTROL_RATE_HZ
    from swift_sim.scenario import OUTPUT_RATE_HZ, PHYSICS_RATE_HZ

    root = ET.parse(ROOT / 'swift_sim/launch/sil.launch.xml').getroot()
    defaults = {a.get('name'): a.get('default') for a in root.iter('arg')}
    assert float(defaults['imu_rate_hz']) == OUTPUT_RATE_HZ
    assert float(defaults['physics_rate_hz']) == PHYSICS_RATE_HZ
    assert float(defaults['control_rate_hz']) == CONTROL_RATE_HZ


@pytest.mark.parametrize(
    ('xml', 'args', 'message'),
    [
        ('<launch><timer period="1"/></launch>', {}, '<timer>'),
        ('<launch><arg name="x"/></launch>', {}, "'x' is required"),
        ('<launch><let name="a" value="$(var nope)"/></launch>', {}, 'nope'),
        ('<launch><arg name="x" default="1"/></launch>', {'y': '2'}, "'y'"),
        ('<launch><node pkg="swift_fdi" exec="nothing"/></launch>', {}, "'nothing'"),
        ('<launch><node pkg="no_such_pkg" exec="x"/></launch>', {}, 'no_such_pkg'),
        ('<launch><let name="a" value="$(eval 1+1)"/></launch>', {}, 'eval'),
        ('<launch', {}, 'not valid XML'),
    ],
)
def test_launch_file_errors_name_the_problem(tmp_path, xml, args, message):
    f = tmp_path / 'bad.launch.xml'
    f.write_text(xml)
    with pytest.raises(LaunchError, match=message.replace('(', r'\(').replace('+', r'\+')):
        LaunchFile(f, args)


def test_find_pkg_share_finds_the_source_tree_of_an_editable_install():
    assert (package_share('swift_fdi') / 'launch' / 'fdi.launch.xml').is_file()
