"""The ``lqr_controller`` node: the LQR state feedback of :mod:`swift_control.lqr` in the loop.

Subscribes to ``/swift/odom`` (the simulator's state), publishes
``/swift/actuators/command`` at ``control_rate_hz`` in sim time: the command for a tick is
computed from the first state at or after it, as soon as that state arrives (a timer would
only add latency). ``design``: ``lqr`` (elevator loop as the paper, plus the lateral loop),
``elevator`` (the paper's loop alone) or ``lateral``. ``speed_feedback``: the forward speed
the law feeds back, the odometry's inertial one (the default, the paper's) or the airspeed of
``/swift/pitot`` (:mod:`swift_sim.feedback`). On the airspeed, a state's command uses the
reading stamped alike (the simulator publishes it just before the state; a state that comes
first waits for it while the pitot is alive, so the SIL flies the offline flight), else the
newest at most :data:`PITOT_MAX_AGE_S` older; without one the law falls back to the inertial
speed for that command and says so (an autopilot whose pitot fails flies on its
groundspeed): the count is ``pitot_fallbacks``.
"""

from __future__ import annotations

import math
import time

from nav_msgs.msg import Odometry
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import FluidPressure, JointState
from swift_msgs_py.in_process import InProcessBus, publisher, subscription
from swift_msgs_py.names import ACTUATOR_COMMAND_TOPIC, ODOM_TOPIC, PITOT_TOPIC
from swift_msgs_py.node import ThrottledLog, relative, spin_node
from swift_msgs_py.params import Param, declare_params, on_set_params
from swift_msgs_py.qos import COMMAND_QOS, SENSOR_SUBSCRIBER_QOS
from swift_sim.airframe import SWIFT
from swift_sim.dynamics import N_STATES, PD, PHI, PN, PSI, P, R, U, W
from swift_sim.feedback import CONTROL_RATE_HZ, SPEED_FEEDBACK
from swift_sim.scenario import ALTITUDE_M, CRUISE_SPEED_MPS

from swift_control.lqr import LOOPS, design_controller
from swift_msgs_py import conversions as cv

#: The node's parameters (docs/design.md "Parameters"), all set at start-up.
PARAMS = (
    Param(
        'design',
        'lqr',
        'lqr (elevator + lateral loops), elevator or lateral',
        choices=tuple(LOOPS),
    ),
    Param(
        'airspeed_mps',
        CRUISE_SPEED_MPS,
        'trim airspeed the gains are designed at, m/s',
        minimum=0.0,
        exclusive_minimum=True,
    ),
    Param('altitude_m', ALTITUDE_M, 'trim altitude the gains are designed at, m', minimum=0.0),
    Param(
        'control_rate_hz',
        CONTROL_RATE_HZ,
        'rate of the commands, Hz (sim time)',
        minimum=0.0,
        exclusive_minimum=True,
    ),
    Param(
        'speed_feedback',
        'inertial',
        'the forward speed fed back: inertial (odometry) or airspeed (/swift/pitot)',
        choices=SPEED_FEEDBACK,
    ),
)
#: A pitot reading older than this (s of sim time) before the state is not used.
PITOT_MAX_AGE_S = 0.1
#: A state waits at most this long (wall s) for its pitot reading (one lost on the way): then
#: its command uses the newest reading there is.
PITOT_WAIT_S = 0.05


class LqrController(Node):
    """State feedback u = sat(u_ref - K (x - x_ref)) from odometry to actuator commands."""

    def __init__(self, bus: InProcessBus | None = None, **node_kwargs) -> None:
        """``bus``: the SIL container's local topics; None: every topic over DDS."""
        super().__init__('lqr_controller', **node_kwargs)
        self._warn_odometry = ThrottledLog(self.get_logger().warning)
        v = declare_params(self, PARAMS)
        on_set_params(self, PARAMS)
        design, airspeed, altitude = v['design'], v['airspeed_mps'], v['altitude_m']
        rate_hz, speed = v['control_rate_hz'], v['speed_feedback']
        self.law = design_controller(
            design, float(airspeed), float(altitude), rate_hz=rate_hz, speed=speed
        )
        self.lo, self.hi = SWIFT.limits()
        self.period_s = 1.0 / rate_hz
        self.next_tick_s = -math.inf
        self.last_t_s = -math.inf
        self.rejected = 0
        self.pitot_fallbacks = 0
        self._pitot: tuple[float, float] | None = None  # (stamp s, forward airspeed m/s)
        #: a state whose pitot reading has not come yet: (stamp s, state, repeated), and
        #: since when (wall s)
        self._pending: tuple[float, np.ndarray, bool] | None = None
        self._pending_since = 0.0
        self._warn_pitot = ThrottledLog(self.get_logger().warning)
        topic = relative(ACTUATOR_COMMAND_TOPIC)
        self.pub = publisher(self, bus, JointState, topic, COMMAND_QOS)
        if self.law.feeds_back_airspeed:
            steady = Clock(clock_type=ClockType.STEADY_TIME)
            self.create_timer(PITOT_WAIT_S / 5.0, self._pitot_overdue, clock=steady)
            subscription(
                self,
                bus,
                FluidPressure,
                relative(PITOT_TOPIC),
                self.pitot_callback,
                SENSOR_SUBSCRIBER_QOS,
            )
        subscription(
            self, bus, Odometry, relative(ODOM_TOPIC), self.odom_callback, SENSOR_SUBSCRIBER_QOS
        )
        self.get_logger().info(
            f'{design} design at {airspeed:g} m/s, {rate_hz:g} Hz, loops {LOOPS[design]}, '
            f'{speed} speed feedback'
        )

    def pitot_callback(self, msg: FluidPressure) -> None:
        """The newest airspeed, and the command of the state waiting for it; a reading that
        is not finite is ignored, and said."""
        try:
            self._pitot = cv.pitot_to_airspeed(msg, SWIFT.rho_kgpm3)
        except ValueError as exc:
            self._warn_pitot(f'pitot reading ignored: {exc}')
            return
        if self._pending is not None and abs(self._pitot[0] - self._pending[0]) <= cv.SAME_STAMP_S:
            self._release(self._pitot[1])

    def _pitot_overdue(self) -> None:
        """A waiting state whose reading has not come in :data:`PITOT_WAIT_S` (lost on the
        way): command it with the newest reading there is."""
        if self._pending is not None and time.monotonic() - self._pending_since > PITOT_WAIT_S:
            self._release(self.airspeed_at(self._pending[0]))

    def _release(self, airspeed: float | None) -> None:
        """Command the waiting state with ``airspeed`` (None: the fallback)."""
        pending, self._pending = self._pending, None
        self._command(*pending, airspeed)

    def airspeed_at(self, t_s: float) -> float | None:
        """The forward airspeed to feed back for the state stamped ``t_s`` (None: no reading
        stamped within :data:`PITOT_MAX_AGE_S` before it)."""
        if self._pitot is None:
            return None
        stamp, airspeed = self._pitot
        return airspeed if t_s - PITOT_MAX_AGE_S <= stamp <= t_s + cv.SAME_STAMP_S else None

    def odom_callback(self, msg: Odometry) -> None:
        """Command for the first state at or after each control tick."""
        try:
            t, pos, euler, vel, rates = cv.odometry_to_arrays(msg)
        except ValueError as exc:
            self.rejected += 1
            self._warn_odometry(f'odometry ignored: {exc}')
            return
        if self._pending is not None:  # a newer state came before the waiting one's pitot
            self._release(self.airspeed_at(self._pending[0]))
        if t < self.last_t_s:  # time went back (a new flight, a bag loop): start again
            self.next_tick_s = -math.inf
        # the same state again: the simulator is waiting (its first command was lost before
        # discovery matched us, say), so answer it again
        repeated = t == self.last_t_s
        self.last_t_s = t
        if t + 1e-9 < self.next_tick_s and not repeated:
            return
        x = np.empty(N_STATES)
        x[PN : PD + 1], x[PHI : PSI + 1], x[U : W + 1], x[P : R + 1] = pos, euler, vel, rates
        if not np.isfinite(x).all():
            self.rejected += 1
            self._warn_odometry('odometry with NaN/Inf ignored')
            return
        airspeed = None
        if self.law.feeds_back_airspeed and self._pitot is not None:
            stamp = self._pitot[0]
            if abs(stamp - t) <= cv.SAME_STAMP_S:
                airspeed = self._pitot[1]
            elif t - PITOT_MAX_AGE_S <= stamp < t:
                # the pitot is alive and its reading of this state, published just before
                # it, is on its way (another topic): the command waits for it (a lockstep
                # simulator waits for the command), as the offline flight has it
                self._pending, self._pending_since = (t, x, repeated), time.monotonic()
                return
        self._command(t, x, repeated, airspeed)

    def _command(self, t_s: float, x: np.ndarray, repeated: bool, airspeed: float | None) -> None:
        """Publish the law's command for the state ``x`` stamped ``t_s``; a law on the
        airspeed without a reading for it flies on the inertial speed (counted, warned)."""
        if self.law.feeds_back_airspeed and airspeed is None:
            airspeed = float(x[U])
            self.pitot_fallbacks += 1
            self._warn_pitot(
                f'no pitot reading within {PITOT_MAX_AGE_S:g} s before the state at '
                f'{t_s:.3f} s: inertial speed fed back ({self.pitot_fallbacks} so far)'
            )
        self.pub.publish(cv.joint_state(t_s, self.law.command(x, self.lo, self.hi, airspeed)))
        if not repeated:
            self.next_tick_s = max(self.next_tick_s + self.period_s, t_s + 0.5 * self.period_s)


def main(args: list[str] | None = None) -> int:
    """``ros2 run swift_control lqr_controller``."""
    return spin_node(LqrController, args)


if __name__ == '__main__':
    raise SystemExit(main())
