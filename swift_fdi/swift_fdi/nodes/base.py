"""The shell every monitor node shares: its status on ``/diagnostics``, at once when the
level changes (the node calls :meth:`MonitorNode.publish`) and every ``status_period_s`` in
any case, with the monitor's stale check on a timer (the ros2/diagnostics updater's rule,
docs/design.md "Diagnostics")."""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from swift_msgs_py.names import DIAGNOSTICS_TOPIC
from swift_msgs_py.params import Param
from swift_msgs_py.qos import DIAGNOSTICS_QOS

from swift_fdi.core.status import Status, status_due
from swift_msgs_py import conversions as cv

#: How often (node time, s) the timer checks for a stale input and a periodic status due.
CHECK_PERIOD_S = 0.1
#: The parameter every monitor node has (its own tables add it).
STATUS_PERIOD = Param(
    'status_period_s',
    1.0,
    'seconds between periodic statuses (a level change is published at once)',
    read_only=False,
    minimum=0.0,
    exclusive_minimum=True,
)


class MonitorNode(Node):
    """A node publishing one monitor's status. Subclasses set ``self.monitor`` (with
    ``status()`` and, for monitors of a stream, ``check_stale(now_s)``), ``status_name`` and
    ``hardware_id``, then call :meth:`start_status`."""

    def set_status_period(self, period_s: float) -> None:
        """The ``status_period_s`` parameter changed."""
        self.status_period_s = float(period_s)

    monitor: object
    status_name: str
    hardware_id: str

    def start_status(self, status_period_s: float) -> None:
        """Create the publisher and the timer; ``status_period_s`` from the node's
        parameters (:data:`STATUS_PERIOD`, changeable at run time)."""
        self.status_period_s = float(status_period_s)
        self.last_published_s = -1e9
        self.status_pub = self.create_publisher(
            DiagnosticArray, DIAGNOSTICS_TOPIC, DIAGNOSTICS_QOS
        )
        self.create_timer(CHECK_PERIOD_S, self.timer_callback)

    def now_s(self) -> float:
        """The node's time (sim time under ``use_sim_time``), s."""
        return self.get_clock().now().nanoseconds * 1e-9

    def timer_callback(self) -> None:
        """The stale check, and the periodic status."""
        now = self.now_s()
        check = getattr(self.monitor, 'check_stale', None)
        went_stale = check(now) if check is not None else False
        if went_stale or status_due(now, self.last_published_s, self.status_period_s):
            self.publish(now)

    def publish(self, t_s: float) -> None:
        """The monitor's status, stamped ``t_s``, as a one-status DiagnosticArray."""
        s: Status = self.monitor.status()
        self.status_pub.publish(
            cv.status_array(t_s, self.status_name, self.hardware_id, s.level, s.message, s.values)
        )
        self.last_published_s = t_s
