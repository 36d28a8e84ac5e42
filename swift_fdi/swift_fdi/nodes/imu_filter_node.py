"""The ``imu_filter`` node: the causal moving mean from ``/swift/imu`` to ``/swift/imu/filtered``.

The detectors were trained on this filter (window in their manifest). A NaN/Inf sample is
dropped, counted and reported (status ``swift_fdi: imu filter``, WARN), never averaged in. A
gap longer than ``reset_after_s`` or time going back (a new flight, a looped bag) restarts the
mean, so samples from before the gap are not mixed with those after it.
"""

from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import Imu
from swift_msgs_py.levels import OK, STALE, WARN
from swift_msgs_py.names import (
    DIAG_IMU_FILTER,
    DIAGNOSTICS_TOPIC,
    HARDWARE_IDS,
    IMU_FILTERED_TOPIC,
    IMU_TOPIC,
)
from swift_msgs_py.node import relative, spin_node
from swift_msgs_py.params import Param, declare_params, on_set_params
from swift_msgs_py.qos import DIAGNOSTICS_QOS, SENSOR_QOS, SENSOR_SUBSCRIBER_QOS

from swift_fdi.core.stream_filter import MONITOR_WINDOW, RESET_AFTER_S, StreamFilter
from swift_msgs_py import conversions as cv

#: The node's parameters (docs/design.md "Parameters"; config/fdi.yaml holds each default).
PARAMS = (
    Param(
        'window',
        MONITOR_WINDOW,
        'causal moving-mean window, samples (what the models were trained on)',
        minimum=1,
        maximum=10000,
    ),
    Param(
        'reset_after_s',
        RESET_AFTER_S,
        'a gap longer than this (s), or time going back, restarts the mean',
        minimum=0.0,
        exclusive_minimum=True,
    ),
    Param(
        'stale_after',
        1.0,
        'wall seconds without an input sample before the status says STALE (a dead IMU, a '
        'dead simulator: a steady clock, since sim time stops with the simulator)',
        read_only=False,
        minimum=0.0,
        exclusive_minimum=True,
    ),
)


class ImuFilter(Node):
    """Moving mean of the last ``window`` IMU samples, republished per sample."""

    def __init__(self) -> None:
        super().__init__('imu_filter')
        v = declare_params(self, PARAMS)
        window = v['window']
        self.filter = StreamFilter(window, v['reset_after_s'])
        on_set_params(self, PARAMS, {'stale_after': lambda x: setattr(self, 'stale_after_s', x)})
        self.stale_after_s = v['stale_after']
        self.last_input_s: float | None = None  # monotonic receipt time of the last sample
        self.dropped = 0
        self.last_problem = ''
        self.pub = self.create_publisher(Imu, relative(IMU_FILTERED_TOPIC), SENSOR_QOS)
        self.diag_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, DIAGNOSTICS_QOS)
        self.create_subscription(
            Imu, relative(IMU_TOPIC), self.imu_callback, SENSOR_SUBSCRIBER_QOS
        )
        # the status runs on the steady clock, so it still says STALE when sim time stops
        self.create_timer(1.0, self.status_callback, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f'causal moving mean over {window} samples')

    def imu_callback(self, msg: Imu) -> None:
        """Filter one sample; drop and count a bad one."""
        self.last_input_s = time.monotonic()
        try:
            t, row = cv.imu_to_array(msg)
            filtered = self.filter.update(t, row)  # ValueError for NaN/Inf, state unchanged
        except ValueError as exc:
            self.dropped += 1
            first = not self.last_problem
            self.last_problem = f'sample dropped: {exc}'
            self.get_logger().warning(
                f'{self.last_problem} ({self.dropped} so far)', throttle_duration_sec=1.0
            )
            if first:
                self.status_callback()
            return
        self.pub.publish(cv.imu_like(msg, filtered))

    def status_callback(self) -> None:
        """Once a second (wall): samples filtered, dropped, restarts; STALE without input."""
        f = self.filter
        silent = self.last_input_s is None or (
            time.monotonic() - self.last_input_s > self.stale_after_s
        )
        if silent:
            level = STALE
            message = (
                'no input yet'
                if self.last_input_s is None
                else f'no input for more than {self.stale_after_s:g} s'
            )
        else:
            level = WARN if self.last_problem else OK
            message = self.last_problem or f'moving mean over {f.mean.window} samples'
        t = self.get_clock().now().nanoseconds * 1e-9
        self.diag_pub.publish(
            cv.status_array(
                t,
                DIAG_IMU_FILTER,
                HARDWARE_IDS['imu'],
                level,
                message,
                {
                    'samples': str(f.samples),
                    'dropped_samples': str(self.dropped),
                    'restarts': str(f.resets),
                    'window': str(f.mean.window),
                },
            )
        )
        self.last_problem = ''


def main(args: list[str] | None = None) -> int:
    """``ros2 run swift_fdi imu_filter``."""
    return spin_node(ImuFilter, args)


if __name__ == '__main__':
    raise SystemExit(main())
