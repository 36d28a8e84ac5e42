"""The shipped parameter file holds every monitor-node parameter at its default, and every
parameter is in the contract (docs/design.md)."""

from __future__ import annotations

from pathlib import Path

import pytest
from swift_fdi.nodes import (
    bag_recorder_node,
    control_response_node,
    diagnostic_aggregator_node,
    effectiveness_estimator_node,
    fault_isolator_node,
    imu_filter_node,
    monitor_container_node,
    svm_detector_node,
)
import yaml

from swift_control import lqr_controller_node
from swift_sim import simulator_node

ROOT = Path(__file__).resolve().parents[2]
FILE_NODES = {
    'imu_filter': imu_filter_node.PARAMS,
    'elevator_detector': svm_detector_node.PARAMS,
    'aileron_detector': svm_detector_node.PARAMS,
    'control_response': control_response_node.PARAMS,
    'fault_isolator': fault_isolator_node.PARAMS,
    'diagnostic_aggregator': diagnostic_aggregator_node.PARAMS,
    'effectiveness_estimator': effectiveness_estimator_node.PARAMS,
}
ALL = {
    **{k: v for k, v in FILE_NODES.items() if k != 'aileron_detector'},
    'bag_recorder': bag_recorder_node.PARAMS,
    'simulator': simulator_node.PARAMS,
    'lqr_controller': lqr_controller_node.PARAMS,
    'monitor_container': monitor_container_node.PARAMS,
}


def test_the_shipped_file_holds_every_parameter_at_its_default():
    body = yaml.safe_load((ROOT / 'swift_fdi' / 'config' / 'fdi.yaml').read_text())
    for node, params in FILE_NODES.items():
        values = body[f'/**/{node}']['ros__parameters']
        assert set(values) == {p.name for p in params}, node
        for p in params:
            want = node.split('_')[0] if p.name == 'surface' else p.default
            assert values[p.name] == want, (node, p.name)


@pytest.mark.parametrize('node', sorted(ALL))
def test_every_parameter_has_a_description_and_is_in_the_contract(node):
    design = (ROOT / 'docs' / 'design.md').read_text()
    for p in ALL[node]:
        assert p.description and p.error(p.default) == '', (node, p.name)
        assert f'`{p.name}`' in design, f'{node}.{p.name} is not in docs/design.md'
