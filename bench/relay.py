"""The floor of bench/graph_latency.py: a bare rclpy relay, Imu in, Imu (or a one-status
DiagnosticArray with the same stamp) out, with the graph's QoS and executor.

Run: ``relay.py IN_TOPIC OUT_TOPIC imu|diagnostics``.
"""

from __future__ import annotations

import sys

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.node import Node
from sensor_msgs.msg import Imu
from swift_msgs_py.node import spin_node
from swift_msgs_py.qos import DIAGNOSTICS_QOS, SENSOR_QOS, SENSOR_SUBSCRIBER_QOS


class Relay(Node):
    def __init__(self, src: str, dst: str, kind: str) -> None:
        super().__init__('relay_' + dst.strip('/').replace('/', '_'))
        self.kind = kind
        if kind == 'imu':
            self.pub = self.create_publisher(Imu, dst, SENSOR_QOS)
        else:
            self.pub = self.create_publisher(DiagnosticArray, dst, DIAGNOSTICS_QOS)
        self.create_subscription(Imu, src, self.callback, SENSOR_SUBSCRIBER_QOS)

    def callback(self, msg: Imu) -> None:
        if self.kind == 'imu':
            self.pub.publish(msg)
            return
        out = DiagnosticArray(status=[DiagnosticStatus(name='relay', hardware_id='relay')])
        out.header.stamp = msg.header.stamp
        self.pub.publish(out)


if __name__ == '__main__':
    src, dst, kind = sys.argv[1:4]
    raise SystemExit(spin_node(lambda: Relay(src, dst, kind), sys.argv[:1]))
