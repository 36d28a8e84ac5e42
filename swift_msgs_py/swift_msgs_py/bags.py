"""rosbag2 files of the graph's topics, with rosbags: the typestore, the topics and their types.

:class:`BagWriter` writes serialized CDR messages as they come from a raw rclpy
subscription, with the message definitions and the offered QoS profiles, so ``ros2 bag
info`` and ``ros2 bag play`` read the bag. rosbags finalises a bag only at ``close()``; the
crash-safe, split recorder builds on this (issue 5).
"""

from __future__ import annotations

import importlib
from pathlib import Path

from rclpy.qos import QoSProfile
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from swift_msgs_py.names import (
    ACTUATOR_COMMAND_TOPIC,
    ACTUATOR_STATE_TOPIC,
    CLOCK_TOPIC,
    DIAGNOSTICS_TOPIC,
    IMU_FILTERED_TOPIC,
    IMU_TOPIC,
    ODOM_TOPIC,
)
from swift_msgs_py.qos import CLOCK_QOS, COMMAND_QOS, DIAGNOSTICS_QOS, SENSOR_QOS

#: The message definitions of ROS 2 Kilted, what the graph runs.
TYPESTORE = get_typestore(Stores.ROS2_KILTED)
#: The graph's topics: type and the QoS their publishers offer.
GRAPH_TOPICS: dict[str, tuple[str, QoSProfile]] = {
    IMU_TOPIC: ('sensor_msgs/msg/Imu', SENSOR_QOS),
    IMU_FILTERED_TOPIC: ('sensor_msgs/msg/Imu', SENSOR_QOS),
    ODOM_TOPIC: ('nav_msgs/msg/Odometry', SENSOR_QOS),
    ACTUATOR_COMMAND_TOPIC: ('sensor_msgs/msg/JointState', COMMAND_QOS),
    ACTUATOR_STATE_TOPIC: ('sensor_msgs/msg/JointState', SENSOR_QOS),
    DIAGNOSTICS_TOPIC: ('diagnostic_msgs/msg/DiagnosticArray', DIAGNOSTICS_QOS),
    CLOCK_TOPIC: ('rosgraph_msgs/msg/Clock', CLOCK_QOS),
}
STORAGE = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}


def message_class(msgtype: str) -> type:
    """The rclpy class of ``pkg/msg/Name`` (what rosidl_runtime_py's get_message does; that
    package is not among the wheels)."""
    try:
        pkg, kind, name = msgtype.split('/')
        return getattr(importlib.import_module(f'{pkg}.{kind}'), name)
    except (ValueError, ImportError, AttributeError):
        raise ValueError(f'unknown message type {msgtype!r}') from None


def bag_qos(profile: QoSProfile) -> Qos:
    """An rclpy QoS profile as rosbags' offered-QoS record (the enums share their numbers)."""
    never = QosTime(sec=0, nsec=0)
    return Qos(
        history=QosHistory(int(profile.history)),
        depth=profile.depth,
        reliability=QosReliability(int(profile.reliability)),
        durability=QosDurability(int(profile.durability)),
        deadline=never,
        lifespan=never,
        liveliness=QosLiveliness(int(profile.liveliness)),
        liveliness_lease_duration=never,
        avoid_ros_namespace_conventions=False,
    )


class BagWriter:
    """A rosbag2 (version 9) of some of :data:`GRAPH_TOPICS`; write serialized messages."""

    def __init__(self, path: str | Path, topics: list[str], storage: str = 'mcap') -> None:
        if storage not in STORAGE:
            raise ValueError(f'storage must be one of {list(STORAGE)}, got {storage!r}')
        unknown = [t for t in topics if t not in GRAPH_TOPICS]
        if unknown:
            raise ValueError(f'not graph topics: {unknown}')
        self.path = Path(path)
        if self.path.exists():
            raise ValueError(f'{self.path} exists; rosbag2 writes a new folder')
        self._writer = Writer(self.path, version=9, storage_plugin=STORAGE[storage])
        self._writer.open()
        self._connections = {}
        for topic in topics:
            msgtype, qos = GRAPH_TOPICS[topic]
            self._connections[topic] = self._writer.add_connection(
                topic, msgtype, typestore=TYPESTORE, offered_qos_profiles=[bag_qos(qos)]
            )
        self.topics = list(topics)
        self.count = 0

    def write(self, topic: str, t_ns: int, data: bytes) -> None:
        """One serialized message received at ``t_ns`` (the bag's log time, ns)."""
        self._writer.write(self._connections[topic], t_ns, data)
        self.count += 1

    def close(self) -> None:
        """Finalise the bag (metadata.yaml, the storage's index)."""
        self._writer.close()
