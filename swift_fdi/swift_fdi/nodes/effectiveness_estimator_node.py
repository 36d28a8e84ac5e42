"""The ``effectiveness_estimator`` node: each surface's effectiveness from its demands and the IMU.

Pairs every raw IMU sample (``/swift/imu``) with the surface demand stamped alike
(``/swift/actuators/demand``; a sample waits for its demand up to
:data:`~swift_fdi.nodes.base.PAIR_WAIT_S`) and
runs :class:`swift_fdi.estimation.monitor.EstimatorMonitor`: a bank of model filters under
fault hypotheses (:mod:`swift_fdi.estimation.bank`). Publishes ``swift_fdi: control
effectiveness`` on ``/diagnostics`` (at once on a level change, every 0.5 s otherwise) and
every estimate on ``/swift/fdi/effectiveness`` (std_msgs/Float64MultiArray: per surface, in
the order of the ``surfaces`` parameter, its effectiveness and standard deviation; layout in
docs/design.md). Implausible IMU samples (:mod:`swift_fdi.core.plausibility`) are refused with
a WARN, never taken for a fault; without demands it says WARN and estimates nothing.

Unlike the other monitor nodes it needs the aircraft's model (swift_sim, numba): the flight
condition it expects (trim airspeed, turbulence level, the IMU's noise, the rate) are
parameters read at configure.
"""

from __future__ import annotations

import numpy as np
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from swift_msgs_py.in_process import InProcessBus, publisher
from swift_msgs_py.names import (
    ACTUATOR_DEMAND_TOPIC,
    DETECTOR_STATUS_TOPIC,
    DIAG_EFFECTIVENESS,
    EFFECTIVENESS_TOPIC,
    IMU_TOPIC,
    INNOVATION_TOPIC,
)
from swift_msgs_py.node import relative, spin_node, status_identity
from swift_msgs_py.params import Param
from swift_msgs_py.qos import SENSOR_QOS, SENSOR_SUBSCRIBER_QOS
from swift_sim.imu import SMALL_UAV_NOISE_STD
from swift_sim.turbulence import DRYDEN

from swift_fdi.core.budget import FA_BUDGET_PER_HOUR
from swift_fdi.core.plausibility import ImuPlausibility
from swift_fdi.estimation.bank import BANK_SURFACES, EffectivenessEstimator, budget_unchecked
from swift_fdi.estimation.monitor import EstimatorMonitor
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
        'airspeed_mps',
        15.0,
        'trim airspeed the model is linearised about for its covariance (m/s)',
        minimum=12.0,
        maximum=25.0,
        at_configure=True,
    ),
    Param(
        'turbulence',
        'light',
        'turbulence level the model expects (Dryden, MIL-F-8785C)',
        choices=('none', *DRYDEN),
        at_configure=True,
    ),
    Param(
        'accel_noise_std_mps2',
        float(SMALL_UAV_NOISE_STD[0]),
        'white-noise standard deviation of each accelerometer axis (m/s^2)',
        minimum=0.0,
        exclusive_minimum=True,
        at_configure=True,
    ),
    Param(
        'gyro_noise_std_radps',
        float(SMALL_UAV_NOISE_STD[3]),
        'white-noise standard deviation of each gyro axis (rad/s)',
        minimum=0.0,
        exclusive_minimum=True,
        at_configure=True,
    ),
    Param(
        'sample_rate_hz',
        50.0,
        'IMU rate the model steps at (Hz)',
        minimum=10.0,
        maximum=1000.0,
        at_configure=True,
    ),
    Param(
        'surfaces',
        ','.join(BANK_SURFACES),
        'surfaces tested, comma-separated (elevator, aileron, rudder)',
        at_configure=True,
    ),
    Param(
        'fa_budget_per_hour',
        FA_BUDGET_PER_HOUR,
        'false alarms per flight-hour the threshold is set from (Lorden + union bound)',
        minimum=0.0,
        exclusive_minimum=True,
        at_configure=True,
    ),
    STALE_AFTER,
    LATCH_PARAM,
    STATUS_PERIOD,
    AUTOSTART,
)


def surfaces_param(text: str) -> tuple[str, ...]:
    """The ``surfaces`` parameter as a tuple; ValueError for an empty or unknown one."""
    names = tuple(s.strip() for s in text.split(',') if s.strip())
    allowed = ('elevator', 'aileron', 'rudder')
    bad = [s for s in names if s not in allowed]
    if bad or not names or len(set(names)) != len(names):
        raise ValueError(
            f'parameter surfaces {text!r}: want distinct names from {", ".join(allowed)}'
        )
    return names


class EffectivenessEstimatorNode(MonitorNode):
    """Estimates the surfaces' effectiveness; see the module docstring."""

    def __init__(self, bus: InProcessBus | None = None, **node_kwargs) -> None:
        super().__init__('effectiveness_estimator', PARAMS, bus, **node_kwargs)

    def appliers(self) -> dict:
        return {
            **super().appliers(),
            'stale_after': lambda x: self.on_monitor(lambda m: m.configure(stale_after_s=x)),
        }

    def configure(self) -> None:
        """Build the model and the bank for the configured flight condition, subscribe."""
        surfaces = surfaces_param(self.param('surfaces'))
        accel, gyro = self.param('accel_noise_std_mps2'), self.param('gyro_noise_std_radps')
        est = EffectivenessEstimator.for_flight(
            self.param('airspeed_mps'),
            self.param('turbulence'),
            (accel, accel, accel, gyro, gyro, gyro),
            self.param('sample_rate_hz'),
            surfaces=surfaces,
            fa_budget_per_hour=self.param('fa_budget_per_hour'),
        )
        self.monitor = EstimatorMonitor(est, self.param('stale_after'), self.param('latch'))
        self.plausibility = ImuPlausibility()
        self.demands = DemandHistory()
        self.pairing = DemandPairing(self.demands)
        self.status_name, self.hardware_id = status_identity(self, DIAG_EFFECTIVENESS, 'estimator')
        self.also_publish_on = relative(DETECTOR_STATUS_TOPIC)  # the isolator's feed
        self.estimate_pub = self.create_publisher(
            Float64MultiArray, relative(EFFECTIVENESS_TOPIC), SENSOR_QOS
        )
        # the no-fault filter's innovation of every sample it took: the residual SVMs' input
        self.innovation_pub = publisher(
            self, self.bus, Imu, relative(INNOVATION_TOPIC), SENSOR_QOS
        )
        self.subscribe(
            JointState,
            relative(ACTUATOR_DEMAND_TOPIC),
            self.demand_callback,
            SENSOR_SUBSCRIBER_QOS,
        )
        self.subscribe(Imu, relative(IMU_TOPIC), self.imu_callback, SENSOR_SUBSCRIBER_QOS)
        self.get_logger().info(
            f'{self.monitor.model_id}; surfaces {", ".join(surfaces)}, '
            f'{self.param("airspeed_mps"):g} m/s, {self.param("turbulence")} turbulence'
        )
        if budget_unchecked(self.param('turbulence'), self.param('fa_budget_per_hour')):
            self.get_logger().warning(
                f'its false-alarm budget is not met in {self.param("turbulence")} turbulence: '
                'the calibration flights saw false alarms at every threshold checked, where '
                "the model leaves the aircraft near the stall (docs/estimator.md); Lorden's "
                'threshold is kept'
            )

    def _release(self) -> None:
        super()._release()
        if getattr(self, 'estimate_pub', None) is not None:
            self.destroy_publisher(self.estimate_pub)
            self.estimate_pub = None
        if getattr(self, 'innovation_pub', None) is not None:
            self.destroy_publisher(getattr(self.innovation_pub, 'publisher', self.innovation_pub))
            self.innovation_pub = None

    def demand_callback(self, msg: JointState) -> None:
        """A surface demand; a malformed one is ignored (and logged)."""
        if self.demands.take(msg, self._warn_demand):
            self.drain()

    def imu_callback(self, msg: Imu) -> None:
        """A raw IMU sample: checked, then queued for its demand."""
        now = self.now_s()
        self.monitor.received(now)
        try:
            t, row = cv.imu_to_array(msg)
        except ValueError as exc:
            if self.monitor.reject(now, f'IMU sample: {exc}'):
                self.publish(now)
            return
        why = self.plausibility.check(t, row, now)
        if why:
            if self.monitor.reject(t, f'IMU implausible: {why}'):
                self.publish(t)
            return
        self.pairing.push(t, row)
        self.drain()

    def drain(self) -> None:
        """Pair the waiting samples with their demands; refuse those that waited too long."""
        for t, row in self.pairing.ready():
            demand = self.demand_at(t)
            if demand is None:  # a hole the bank is predicted through
                demand = np.full(4, np.nan)
            changed = self.monitor.update(t, demand, row)
            self.publish_estimate()
            self.publish_innovation(t)
            if changed:
                self.publish(t)

    def demand_at(self, t_s: float) -> np.ndarray | None:
        """The demand stamped ``t_s`` (the one the sample was measured under), or None."""
        for t, demand in reversed(self.demands.items):
            if abs(t - t_s) <= cv.SAME_STAMP_S:
                return demand
            if t < t_s:
                return None
        return None

    def publish_innovation(self, t_s: float) -> None:
        """The no-fault filter's innovation of the sample stamped ``t_s`` with its variances
        (sensor_msgs/Imu, base_link_frd), when it took the sample as evidence."""
        inn = self.monitor.innovation
        if inn is None or not self.active or self.innovation_pub is None:
            return
        self.innovation_pub.publish(cv.innovation_msg(t_s, *inn))

    def publish_estimate(self) -> None:
        """Each surface's effectiveness and standard deviation (Float64MultiArray)."""
        r = self.monitor.reading
        if r is None or not self.active or self.estimate_pub is None:
            return
        names = self.monitor.est.surfaces
        msg = Float64MultiArray()
        msg.layout.dim = [
            MultiArrayDimension(
                label=f'surface ({",".join(names)})', size=len(names), stride=2 * len(names)
            ),
            MultiArrayDimension(label='effectiveness,std', size=2, stride=2),
        ]
        msg.data = [
            float(v) for s in names for v in (r.effectiveness[s][0], r.effectiveness_std[s][0])
        ]
        self.estimate_pub.publish(msg)


def main(args: list[str] | None = None) -> int:
    """``ros2 run swift_fdi effectiveness_estimator --ros-args -p use_sim_time:=true``."""
    return spin_node(EffectivenessEstimatorNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
