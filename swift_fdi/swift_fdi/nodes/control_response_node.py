"""The ``control_response`` node: the fourth monitor, how the aircraft answers its surfaces.

Pairs every filtered IMU sample with the latest surface demand stamped at or before it
(``/swift/actuators/demand``: the controller's command plus the pilot's inputs; a sample waits
for it up to :data:`~swift_fdi.nodes.base.PAIR_WAIT_S`, as the estimator does) and runs
:class:`swift_fdi.core.residual.ResponseMonitor` on elevator -> pitch rate and aileron -> roll
rate (:mod:`swift_fdi.core.control_response`), publishing ``swift_fdi: control response`` on
``/diagnostics``: at once when the level changes, every 0.5 s otherwise. Without demands
(a stream with no simulator behind it) it says WARN and classifies nothing.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from sensor_msgs.msg import Imu, JointState
from swift_msgs_py.in_process import InProcessBus
from swift_msgs_py.names import (
    ACTUATOR_DEMAND_TOPIC,
    DIAG_CONTROL_RESPONSE,
    IMU_FILTERED_TOPIC,
    TURBULENCE_LEVELS,
)
from swift_msgs_py.node import relative, spin_node, status_identity
from swift_msgs_py.params import Param
from swift_msgs_py.qos import SENSOR_SUBSCRIBER_QOS

from swift_fdi.core.control_response import (
    DEMAND_MAX_AGE_S,
    PAIRS,
    PARAMS_FILE,
    SIL_CHANNELS,
    load_params,
)
from swift_fdi.core.residual import ResponseMonitor
from swift_fdi.nodes.base import (
    AUTOSTART,
    LATCH_PARAM,
    STALE_AFTER,
    STATUS_PERIOD,
    DemandHistory,
    DemandPairing,
    MonitorNode,
)
from swift_msgs_py import conversions as cv

#: The node's parameters (docs/design.md "Parameters"; config/fdi.yaml holds each default).
PARAMS = (
    Param(
        'model_dir', '', f'folder of {PARAMS_FILE}; empty = the shipped models', at_configure=True
    ),
    Param(
        'turbulence',
        'light',
        "turbulence level the flight expects (the effectiveness estimator's): which of the "
        "file's thresholds run (they are set per level from the false-alarm budget)",
        choices=TURBULENCE_LEVELS,
        at_configure=True,
    ),
    STALE_AFTER,
    LATCH_PARAM,
    STATUS_PERIOD,
    AUTOSTART,
)


class ControlResponse(MonitorNode):
    """Monitors the response to the surface demands; see the module docstring."""

    def __init__(self, bus: InProcessBus | None = None, **node_kwargs) -> None:
        super().__init__('control_response', PARAMS, bus, **node_kwargs)

    def appliers(self) -> dict:
        return {
            **super().appliers(),
            'stale_after': lambda x: self.on_monitor(lambda m: m.configure(stale_after_s=x)),
        }

    def configure(self) -> None:
        """Read the calibrated parameters, build the monitor, subscribe."""
        path = Path(self.model_dir()) / PARAMS_FILE
        params = load_params(path).for_turbulence(self.param('turbulence'))
        self.monitor = ResponseMonitor(
            SIL_CHANNELS,
            params,
            f'rls-arx@{path.name}',
            self.param('stale_after'),
            self.param('latch'),
        )
        # recent demands: the filtered sample comes through one more node than its demand,
        # so the demand for the next sample may already be here; one that trails its sample
        # (a loaded machine, the composed process's in-process filtered stream) is waited for
        self.demands = DemandHistory()
        self.pairing = DemandPairing(self.demands)
        self.status_name, self.hardware_id = status_identity(
            self, DIAG_CONTROL_RESPONSE, 'response'
        )
        self.subscribe(
            JointState,
            relative(ACTUATOR_DEMAND_TOPIC),
            self.demand_callback,
            SENSOR_SUBSCRIBER_QOS,
        )
        self.subscribe(Imu, relative(IMU_FILTERED_TOPIC), self.imu_callback, SENSOR_SUBSCRIBER_QOS)
        self.get_logger().info(
            f'thresholds {params.threshold} (turbulence {self.param("turbulence")}), '
            f'statistic {params.statistic}, drift '
            f'{params.drift:g}, persistence {params.persistence}, warm-up {params.warmup} samples'
        )

    def demand_callback(self, msg: JointState) -> None:
        """The latest surface demand; a malformed one is ignored (and logged)."""
        if self.demands.take(msg, self._warn_demand):
            self.drain()

    def demand_at(self, t_s: float) -> np.ndarray | None:
        """The latest demand stamped at or before ``t_s``, if recent enough."""
        for t, demand in reversed(self.demands.items):
            if t <= t_s + cv.SAME_STAMP_S:
                return demand if t_s - t <= DEMAND_MAX_AGE_S else None
        return None

    def imu_callback(self, msg: Imu) -> None:
        """A filtered sample, queued for the demand in force when it was measured."""
        self.monitor.received(self.now_s())  # the stale rule runs on receipt times
        try:
            t, row = cv.imu_to_array(msg)
        except ValueError as exc:
            self._warn_sample(f'sample ignored: {exc}')
            return
        self.pairing.push(t, row)
        self.drain()

    def drain(self) -> None:
        """Each sample whose demand came (or will not) against the demand in force."""
        for t, row in self.pairing.ready():
            demand = self.demand_at(t)
            if demand is None:
                if self.monitor.reject(t, f'no surface demand on {ACTUATOR_DEMAND_TOPIC}'):
                    self.publish(t)
                continue
            pairs = {n: (demand[d], row[i]) for n, (d, i) in PAIRS.items()}
            if self.monitor.update(t, pairs):
                self.publish(t)


def main(args: list[str] | None = None) -> int:
    """``ros2 run swift_fdi control_response --ros-args -p use_sim_time:=true``."""
    return spin_node(ControlResponse, args)


if __name__ == '__main__':
    raise SystemExit(main())
