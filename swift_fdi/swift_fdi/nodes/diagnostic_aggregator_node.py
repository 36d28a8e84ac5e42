"""The ``diagnostic_aggregator`` node: ``/diagnostics`` in, the grouped tree on
``/diagnostics_agg`` out (:mod:`swift_fdi.core.aggregate`), what rqt_robot_monitor and
ros2-diag-monitor read by default.

Every status heard is filed under ``/<vehicle>/<subsystem>/<item>`` and republished once a
``period`` (wall seconds, on the steady clock) with its group summaries; one that has not come
for ``stale_after`` wall seconds is published STALE, so a node that died shows, up to the
vehicle's own line. The node publishes no status of its own on ``/diagnostics``: its
output is the tree.
"""

from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from swift_msgs_py.levels import HEARTBEAT_S
from swift_msgs_py.names import DIAGNOSTICS_AGG_TOPIC, DIAGNOSTICS_TOPIC
from swift_msgs_py.node import spin_node
from swift_msgs_py.params import Param, declare_params, on_set_params
from swift_msgs_py.qos import DIAGNOSTICS_QOS

from swift_fdi.core.aggregate import STALE_AFTER_S, Aggregator
from swift_msgs_py import conversions as cv

#: The node's parameters (docs/design.md "Parameters"; config/fdi.yaml holds each default).
PARAMS = (
    Param(
        'stale_after',
        STALE_AFTER_S,
        'wall seconds without a status before it is published STALE (a dead node)',
        read_only=False,
        minimum=0.0,
        exclusive_minimum=True,
    ),
    Param(
        'period',
        HEARTBEAT_S / 2,
        'wall seconds between two publications of the tree',
        minimum=0.01,
        maximum=60.0,
    ),
)


class DiagnosticAggregator(Node):
    """Subscribes ``/diagnostics``, publishes the tree on ``/diagnostics_agg``."""

    def __init__(self) -> None:
        super().__init__('diagnostic_aggregator')
        v = declare_params(self, PARAMS)
        self.aggregator = Aggregator(v['stale_after'])
        on_set_params(
            self, PARAMS, {'stale_after': lambda x: setattr(self.aggregator, 'stale_after_s', x)}
        )
        self.pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_AGG_TOPIC, DIAGNOSTICS_QOS)
        self.create_subscription(
            DiagnosticArray, DIAGNOSTICS_TOPIC, self.diagnostics_callback, DIAGNOSTICS_QOS
        )
        # on the steady clock: a status that stops must turn STALE even when sim time stops
        self.create_timer(
            v['period'], self.publish_tree, clock=Clock(clock_type=ClockType.STEADY_TIME)
        )

    def diagnostics_callback(self, msg: DiagnosticArray) -> None:
        """File every status of one array, stamped with its receipt time."""
        now = time.monotonic()
        for s in msg.status:
            self.aggregator.heard(
                s.name, s.hardware_id, cv.status_level(s), s.message, cv.status_values(s), now
            )

    def publish_tree(self) -> None:
        """The whole tree, one DiagnosticArray."""
        tree = self.aggregator.tree(time.monotonic())
        msg = DiagnosticArray(
            status=[
                cv.diagnostic_status(n.path, n.hardware_id, n.level, n.message, n.values)
                for n in tree
            ]
        )
        msg.header.stamp = self.get_clock().now().to_msg()
        self.pub.publish(msg)


def main(args: list[str] | None = None) -> int:
    """``ros2 run swift_fdi diagnostic_aggregator``."""
    return spin_node(DiagnosticAggregator, args)


if __name__ == '__main__':
    raise SystemExit(main())
