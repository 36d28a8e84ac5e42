"""The ``imu_filter`` node: the causal moving mean from ``/swift/imu`` to ``/swift/imu/filtered``.

The detectors were trained on this filter (window in their manifest). A sample that is not
plausible (:mod:`swift_fdi.core.plausibility`: NaN/Inf, beyond the sensor's range, a dead or
frozen sensor, a duplicate, out-of-order or future stamp) is dropped, counted and reported
(status ``swift_fdi: imu filter``: WARN, or ERROR "IMU implausible" when no sample of the last
second was usable), never averaged in: the monitors downstream see no sample and say STALE, a
sensor fault is never an actuator alarm. A gap longer than ``reset_after_s`` or time going
back by more than a restart (a new flight, a looped bag) restarts the mean, so samples from
before the gap are not mixed with those after it.
"""

from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import Imu
from swift_msgs_py.in_process import InProcessBus, publisher, subscription
from swift_msgs_py.levels import ERROR, HEARTBEAT_S, OK, STALE, WARN
from swift_msgs_py.names import (
    DIAG_IMU_FILTER,
    DIAGNOSTICS_TOPIC,
    IMU_FILTERED_TOPIC,
    IMU_TOPIC,
)
from swift_msgs_py.node import ThrottledLog, relative, spin_node, status_identity
from swift_msgs_py.params import Param, declare_params, on_set_params
from swift_msgs_py.qos import DIAGNOSTICS_QOS, SENSOR_QOS, SENSOR_SUBSCRIBER_QOS

from swift_fdi.core.stream_filter import (
    MONITOR_RATE_HZ,
    MONITOR_WINDOW,
    RESET_AFTER_S,
    StreamFilter,
)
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
        'sample_rate_hz',
        MONITOR_RATE_HZ,
        'the IMU rate the models were trained for (Hz): the mean is over the samples of the '
        'last window periods of it, however many of them arrived',
        minimum=0.0,
        exclusive_minimum=True,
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
    """Moving mean of the IMU samples of the last ``window`` periods, republished per sample."""

    def __init__(self, bus: InProcessBus | None = None, **node_kwargs) -> None:
        """``bus``: the composed process's local topics (None: every topic over DDS)."""
        super().__init__('imu_filter', **node_kwargs)
        self._warn_sample = ThrottledLog(self.get_logger().warning)
        v = declare_params(self, PARAMS)
        window = v['window']
        rate_hz = v['sample_rate_hz']
        self.filter = StreamFilter(window, v['reset_after_s'], rate_hz)
        on_set_params(self, PARAMS, {'stale_after': lambda x: setattr(self, 'stale_after_s', x)})
        self.stale_after_s = v['stale_after']
        self.last_input_s: float | None = None  # monotonic receipt time of the last sample
        self.dropped = 0
        self.last_problem = ''  # why the last sample of this status period was refused
        self.used_in_period = 0  # samples passed on in this status period
        self.diag_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, DIAGNOSTICS_QOS)
        # composed: the monitors of this process hear the filtered sample by a call
        self.pub = publisher(self, bus, Imu, relative(IMU_FILTERED_TOPIC), SENSOR_QOS)
        subscription(self, bus, Imu, relative(IMU_TOPIC), self.imu_callback, SENSOR_SUBSCRIBER_QOS)
        # the status runs on the steady clock, so it still says STALE when sim time stops
        self.create_timer(
            HEARTBEAT_S, self.status_callback, clock=Clock(clock_type=ClockType.STEADY_TIME)
        )
        self.get_logger().info(
            f'causal moving mean over {window} samples at {rate_hz:g} Hz ({window / rate_hz:g} s)'
        )

    def imu_callback(self, msg: Imu) -> None:
        """Filter one sample; drop and count a bad one."""
        self.last_input_s = time.monotonic()
        now_ns = self.get_clock().now().nanoseconds
        try:
            t, row = cv.imu_to_array(msg)
            # ValueError for an implausible sample, state unchanged; a clock that has not
            # started yet (sim time before the first /clock) cannot judge stamps
            filtered = self.filter.update(t, row, now_ns * 1e-9 if now_ns > 0 else None)
        except ValueError as exc:
            self.dropped += 1
            first = not self.last_problem
            self.last_problem = f'sample dropped: {exc}'
            self._warn_sample(f'{self.last_problem} ({self.dropped} so far)')
            if first:
                self.publish_status(whole_period=False)
            return
        self.used_in_period += 1
        self.pub.publish(cv.imu_like(msg, filtered))

    def status_callback(self) -> None:
        """Every heartbeat (0.5 s wall): samples, drops, restarts; STALE without input."""
        self.publish_status(whole_period=True)

    def publish_status(self, whole_period: bool) -> None:
        """The status now; ERROR only when a whole period had refused samples and none used."""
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
        elif whole_period and self.last_problem and not self.used_in_period:
            level, message = ERROR, f'IMU implausible: {self.last_problem}'
        else:
            level = WARN if self.last_problem else OK
            message = self.last_problem or f'moving mean over {f.mean.window} samples'
        t = self.get_clock().now().nanoseconds * 1e-9
        self.diag_pub.publish(
            cv.status_array(
                t,
                *status_identity(self, DIAG_IMU_FILTER, 'imu'),
                level,
                message,
                {
                    'samples': str(f.samples),
                    'dropped_samples': str(self.dropped),
                    'missing_samples': str(f.missing),
                    'restarts': str(f.resets),
                    'window': str(f.mean.window),
                    'refused': ', '.join(f'{k}: {v}' for k, v in f.plausibility.refused.items()),
                },
            )
        )
        if whole_period:
            self.last_problem = ''
            self.used_in_period = 0


def main(args: list[str] | None = None) -> int:
    """``ros2 run swift_fdi imu_filter``."""
    return spin_node(ImuFilter, args)


if __name__ == '__main__':
    raise SystemExit(main())
