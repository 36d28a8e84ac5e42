"""QoS profiles of the graph's topics (docs/design.md): the one place they are defined.

Sensor streams are published reliable with a deep history (keep last
:data:`SENSOR_HISTORY_DEPTH`) and read best effort by the monitors: a best-effort reader
matches a reliable writer and is never sent a retransmission (a late sample is worth less to a
monitor than the next one), while a reliable reader, the recorder, is sent again what a process
the machine held back missed, for as long as the writer's history holds it. Commands and
diagnostics are reliable. ``/clock`` is published best effort, keep last 1, as rclpy's time source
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


#: Samples a sensor stream's writer keeps for a reliable reader that is behind: 100 s of a
#: 50 Hz stream (5 s at 1 kHz). The recorder of ``make demo`` on a machine loaded by a second
#: graph was up to 22 s of sim time behind (bench/robustness.py); about 0.4 kB a sample.
SENSOR_HISTORY_DEPTH = 5000
#: What the graph's sensor-stream publishers offer, and what the recorder asks for (see the
#: module docstring).
SENSOR_QOS = _volatile_keep_last(SENSOR_HISTORY_DEPTH, ReliabilityPolicy.RELIABLE)
#: What the graph's monitors ask of sensor streams: best effort (so they match any
#: sensor-data publisher, a driver's best-effort one too) with a queue of 200, so that a
#: process the OS holds back for a moment (200 samples are 0.4 s of a 50 Hz stream at 10x
#: real time) catches up instead of losing them.
SENSOR_SUBSCRIBER_QOS = _volatile_keep_last(200, ReliabilityPolicy.BEST_EFFORT)
COMMAND_QOS = _volatile_keep_last(10, ReliabilityPolicy.RELIABLE)
DIAGNOSTICS_QOS = _volatile_keep_last(100, ReliabilityPolicy.RELIABLE)
CLOCK_QOS = _volatile_keep_last(1, ReliabilityPolicy.BEST_EFFORT)
#: rclpy's default for a publisher of depth 10: topics with no profile of their own (in bags
#: converted from ROS 1 logs, or played back when the bag names none).
DEFAULT_QOS = _volatile_keep_last(10, ReliabilityPolicy.RELIABLE)
