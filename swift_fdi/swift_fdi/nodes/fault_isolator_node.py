"""The ``fault_isolator`` node: elevator or aileron, while a detector reports a fault.

Reads the detectors' levels from their own topic (``swift/fdi/detector_status`` in the
graph's namespace, not the shared ``/diagnostics``: a status there with a detector's name,
from another graph or any other node, is no detection), classifies every
filtered IMU sample while one of them is in ERROR, and publishes ``swift_fdi: fault
isolation`` with ``p_elevator``, ``p_aileron`` (means over the fault episode) and the
isolated surface. The decision logic is :class:`swift_fdi.core.monitor.IsolatorMonitor`.
"""

from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import Imu
from swift_msgs_py.in_process import InProcessBus
from swift_msgs_py.levels import ERROR
from swift_msgs_py.names import (
    DETECTOR_DIAG,
    DETECTOR_STATUS_TOPIC,
    DIAG_EFFECTIVENESS,
    DIAG_ISOLATION,
    KEY_ISOLATED_SURFACE,
    status_task,
)
from swift_msgs_py.node import relative, spin_node, status_identity
from swift_msgs_py.params import Param
from swift_msgs_py.qos import DIAGNOSTICS_QOS, SENSOR_SUBSCRIBER_QOS

from swift_fdi.core.monitor import IsolatorMonitor
from swift_fdi.nodes.base import (
    AUTOSTART,
    FEATURES,
    LATCH_PARAM,
    MODEL_DIR,
    STATUS_PERIOD,
    MonitorNode,
)
from swift_msgs_py import conversions as cv

#: The node's parameters (docs/design.md "Parameters"; config/fdi.yaml holds each default).
PARAMS = (
    MODEL_DIR,
    FEATURES,
    Param('model', 'isolator', "the isolator model's name in the manifest", at_configure=True),
    Param(
        'reporter_timeout',
        1.5,
        'wall seconds without a status from a reporter in ERROR before its alarm lapses '
        '(a dead detector: the isolator then says STALE; reporters publish twice a second)',
        read_only=False,
        minimum=0.0,
        exclusive_minimum=True,
    ),
    LATCH_PARAM,
    STATUS_PERIOD,
    AUTOSTART,
)


#: How the effectiveness estimator appears among the reporters of a fault.
ESTIMATOR_REPORTER = 'estimator'


class FaultIsolator(MonitorNode):
    """Isolates the failed surface; see the module docstring."""

    def __init__(self, bus: InProcessBus | None = None, **node_kwargs) -> None:
        super().__init__('fault_isolator', PARAMS, bus, **node_kwargs)

    def configure(self) -> None:
        """Load the isolator model (digest checked), build the monitor, subscribe."""
        loaded = self.load_model(self.param('model'))
        self.monitor = IsolatorMonitor(
            loaded.posterior.p1, loaded.artifact_id, self.param('latch')
        )
        self.detector_names = {name: surface for surface, name in DETECTOR_DIAG.items()}
        self.in_alarm: set[str] = set()
        self.heard: dict[str, float] = {}  # reporter -> steady-clock time of its last status
        self.silent: set[str] = set()
        self.status_name, self.hardware_id = status_identity(self, DIAG_ISOLATION, 'isolator')
        self.subscribe(
            DiagnosticArray,
            relative(DETECTOR_STATUS_TOPIC),
            self.diagnostics_callback,
            DIAGNOSTICS_QOS,
        )
        self.subscribe(Imu, relative(self.input.topic), self.imu_callback, SENSOR_SUBSCRIBER_QOS)
        self.get_logger().info(f'model {loaded.artifact_id}, reading {self.input.topic}')

    def appliers(self) -> dict:
        return {**super().appliers(), 'reporter_timeout': lambda x: None}  # read each check

    def timer_callback(self) -> None:
        """Besides the periodic status: a reporter in ERROR that stopped reporting (its node
        died) no longer holds the alarm; the isolator says so (STALE), on the steady clock,
        since a dead simulator also stops sim time."""
        if self.monitor is not None:
            timeout = self.param('reporter_timeout')
            now = time.monotonic()
            gone = {r for r in self.in_alarm if now - self.heard.get(r, now) > timeout}
            if gone:
                self.in_alarm -= gone
                self.silent |= gone
                changed = self.monitor.set_silent(tuple(self.silent), timeout)
                if ESTIMATOR_REPORTER in gone and self.monitor.estimate is not None:
                    changed |= self.monitor.set_estimate(self.now_s())
                changed |= self.monitor.set_detectors(tuple(sorted(self.in_alarm)))
                if changed:
                    self.publish(self.now_s())
        super().timer_callback()

    def diagnostics_callback(self, msg: DiagnosticArray) -> None:
        """Track which detectors are in ERROR, and what the effectiveness estimator found."""
        before = set(self.in_alarm)
        changed = False
        now = time.monotonic()
        for status in msg.status:
            task = status_task(status.name)  # the feed is this graph's own topic
            reporter = (
                ESTIMATOR_REPORTER if task == DIAG_EFFECTIVENESS else self.detector_names.get(task)
            )
            if reporter is not None:
                self.heard[reporter] = now
                if reporter in self.silent:  # it is back
                    self.silent.discard(reporter)
                    changed |= self.monitor.set_silent(
                        tuple(self.silent), self.param('reporter_timeout')
                    )
            if task == DIAG_EFFECTIVENESS:
                changed |= self.estimator_status(status)
                continue
            surface = self.detector_names.get(task)
            if surface is None:
                continue
            if cv.status_level(status) == ERROR:
                self.in_alarm.add(surface)
            else:
                self.in_alarm.discard(surface)
        if self.in_alarm != before:
            changed |= self.monitor.set_detectors(tuple(sorted(self.in_alarm)))
        if changed:
            self.publish(self.now_s())

    def estimator_status(self, status) -> bool:
        """The estimator in ERROR reports a fault and names it; True on a level change."""
        values = {kv.key: kv.value for kv in status.values}
        if cv.status_level(status) == ERROR and values.get(KEY_ISOLATED_SURFACE):
            self.in_alarm.add(ESTIMATOR_REPORTER)
            try:
                loe = float(values.get('loe_estimate') or 'nan')
            except ValueError:
                loe = float('nan')
            return self.monitor.set_estimate(
                self.now_s(), values[KEY_ISOLATED_SURFACE], values.get('fault_kind', ''), loe
            )
        self.in_alarm.discard(ESTIMATOR_REPORTER)
        return self.monitor.set_estimate(self.now_s()) if self.monitor.estimate else False

    def imu_callback(self, msg: Imu) -> None:
        """Classify one filtered sample while a fault is reported."""
        try:
            t, row = self.input.row(msg)
        except ValueError as exc:
            self._warn_sample(f'sample ignored: {exc}')
            return
        if self.monitor.update(t, row):
            self.publish(t)


def main(args: list[str] | None = None) -> int:
    """``ros2 run swift_fdi fault_isolator``."""
    return spin_node(FaultIsolator, args)


if __name__ == '__main__':
    raise SystemExit(main())
