"""Status levels: diagnostic_msgs/DiagnosticStatus's own constants, as ints.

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
