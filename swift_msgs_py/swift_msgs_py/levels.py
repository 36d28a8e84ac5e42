"""Status levels: diagnostic_msgs/DiagnosticStatus's own constants, as ints; and how often a
status comes, which is what lets a consumer call a silent one STALE.

rclpy gives a DiagnosticStatus level as a one-byte ``bytes``; the monitors compare and order
levels, so they hold ints. This is the one place they are declared.
"""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticStatus

OK = int.from_bytes(DiagnosticStatus.OK, 'little')
WARN = int.from_bytes(DiagnosticStatus.WARN, 'little')
ERROR = int.from_bytes(DiagnosticStatus.ERROR, 'little')
STALE = int.from_bytes(DiagnosticStatus.STALE, 'little')
LEVEL_NAMES: dict[int, str] = {OK: 'OK', WARN: 'WARN', ERROR: 'ERROR', STALE: 'STALE'}

#: Every node publishes its status at least this often (s; wall time for the simulator and
#: the IMU filter, node time for the monitors' ``status_period_s`` default), and at once on
#: a level change. Twice a second, so that a consumer can call a status unheard for three
#: of these STALE (the aggregator's default), within 2 s of a node's death.
HEARTBEAT_S = 0.5
#: Heartbeats a status may go unheard before the aggregator publishes it STALE.
STALE_AFTER_HEARTBEATS = 3
