"""QoS profiles of the graph's topics (docs/design.md): the one place they are defined.

Sensor streams are best effort, keep last 5 (a late sample is worth less than the next one,
and a reliable subscriber would not match a best-effort publisher). Commands and diagnostics
are reliable. ``/clock`` is published best effort, keep last 1, as rclpy's time source
subscribes to it.
"""

from __future__ import annotations

from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
)


def _volatile_keep_last(depth: int, reliability: ReliabilityPolicy) -> QoSProfile:
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=reliability,
        durability=DurabilityPolicy.VOLATILE,
    )


SENSOR_QOS = _volatile_keep_last(5, ReliabilityPolicy.BEST_EFFORT)
#: What the graph's subscribers to sensor streams ask for: the same policies (so they match
#: any sensor-data publisher) with a deeper queue, so that a process the OS holds back for a
#: few milliseconds (at 10x real time, 5 samples are 10 ms) catches up instead of losing them.
SENSOR_SUBSCRIBER_QOS = _volatile_keep_last(200, ReliabilityPolicy.BEST_EFFORT)
COMMAND_QOS = _volatile_keep_last(10, ReliabilityPolicy.RELIABLE)
DIAGNOSTICS_QOS = _volatile_keep_last(100, ReliabilityPolicy.RELIABLE)
CLOCK_QOS = _volatile_keep_last(1, ReliabilityPolicy.BEST_EFFORT)
#: rclpy's default for a publisher of depth 10: topics with no profile of their own (in bags
#: converted from ROS 1 logs, or played back when the bag names none).
DEFAULT_QOS = _volatile_keep_last(10, ReliabilityPolicy.RELIABLE)
