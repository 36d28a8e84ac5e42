"""``monitor_container``: the monitor nodes as one process on one executor (the ROS 2
composition pattern, in rclpy).

The IMU filter, both SVM detectors, the control-response monitor, the effectiveness estimator
and the isolator run as the same node classes as their own executables, with the same names,
parameters, lifecycle, topics, QoS and statuses; what changes is the hand-off inside the
process (:mod:`swift_msgs_py.in_process`): each filtered sample and each detector status
reaches the other monitors by a function call instead of a DDS round trip per subscriber,
and the raw IMU and the demands are received once for the process. Everything is still
published over DDS for whoever listens outside (a recorder, a second isolator, the tests).

Each node gets the process's ROS arguments (namespace, remaps, parameter files, ``-p``
values) with its own name: a parameter file's ``/**/elevator_detector`` section reaches the
elevator detector as it would in its own process. ``monitors`` chooses the nodes.
"""

from __future__ import annotations

from collections.abc import Callable
import importlib
import sys

from rclpy.node import Node
from rclpy.parameter import Parameter
from swift_msgs_py.in_process import InProcessBus, component_options
from swift_msgs_py.names import DETECTOR_STATUS_TOPIC, IMU_FILTERED_TOPIC, INNOVATION_TOPIC
from swift_msgs_py.node import relative, spin_node
from swift_msgs_py.params import Param, declare_params

#: The monitors a container can hold, in the order it builds them (producers of a local topic
#: before its subscribers): the node class (module, name; imported only when the container
#: runs it, so a container without the estimator does not load numba and the model) and the
#: parameters only the container sets.
MONITORS: dict[str, tuple[str, str, list[Parameter]]] = {
    'imu_filter': ('imu_filter_node', 'ImuFilter', []),
    'elevator_detector': (
        'svm_detector_node',
        'SvmDetector',
        [Parameter('surface', value='elevator')],
    ),
    'aileron_detector': (
        'svm_detector_node',
        'SvmDetector',
        [Parameter('surface', value='aileron')],
    ),
    'control_response': ('control_response_node', 'ControlResponse', []),
    'effectiveness_estimator': ('effectiveness_estimator_node', 'EffectivenessEstimatorNode', []),
    'fault_isolator': ('fault_isolator_node', 'FaultIsolator', []),
}
#: Who publishes each topic that can stay inside the process (all of them, in the graph).
LOCAL_TOPIC_PRODUCERS = {
    IMU_FILTERED_TOPIC: ('imu_filter',),
    INNOVATION_TOPIC: ('effectiveness_estimator',),
    DETECTOR_STATUS_TOPIC: ('elevator_detector', 'aileron_detector', 'effectiveness_estimator'),
}

PARAMS = (
    Param(
        'monitors',
        list(MONITORS),
        f'the monitor nodes this process runs, any of {", ".join(MONITORS)}',
    ),
)


def check_monitors(names: list[str]) -> list[str]:
    """The monitors in build order; ValueError naming an unknown or repeated one."""
    unknown = [n for n in names if n not in MONITORS]
    if unknown:
        raise ValueError(f'monitors: unknown {unknown}; known are {list(MONITORS)}')
    if len(set(names)) != len(names) or not names:
        raise ValueError(f'monitors: {names} must name each monitor once, at least one')
    return [n for n in MONITORS if n in names]


class MonitorContainer(Node):
    """The container's own node: holds the process's DDS subscriptions to outside topics
    and builds the monitors (:attr:`children`, spun by ``spin_node`` on its executor)."""

    def __init__(self, argv: list[str] | None = None) -> None:
        super().__init__('monitor_container')
        names = check_monitors(list(declare_params(self, PARAMS)['monitors']))
        # a topic stays inside only when every node that publishes it is here: one publisher
        # outside (the estimator in its own process) must still be heard over DDS
        local = {
            self.resolve_topic_name(relative(topic))
            for topic, producers in LOCAL_TOPIC_PRODUCERS.items()
            if all(p in names for p in producers)
        }
        self.bus = InProcessBus(self, local)
        self.children: list[Node] = []
        for name in names:
            module, cls_name, overrides = MONITORS[name]
            cls: Callable[..., Node] = getattr(
                importlib.import_module(f'swift_fdi.nodes.{module}'), cls_name
            )
            self.children.append(cls(bus=self.bus, **component_options(name, overrides, argv)))
        self.get_logger().info(f'{len(names)} monitors in one process: {", ".join(names)}')


def main(args: list[str] | None = None) -> int:
    """Entry point of ``monitor_container``."""
    return spin_node(lambda: MonitorContainer(args), args)


if __name__ == '__main__':
    sys.exit(main())
