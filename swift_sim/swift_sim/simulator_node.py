"""The ``simulator`` node: the SWIFT flying in sim time, the graph's time source.

Steps :class:`swift_sim.stepper.FlightStepper` at ``real_time_factor`` x wall-clock speed
and publishes, per IMU sample, ``/clock``, ``/swift/imu``, ``/swift/pitot`` (the pitot's
differential pressure, for a controller that holds airspeed), ``/swift/odom`` and
``/swift/actuators/state``. Applies the latest ``/swift/actuators/command`` (zero-order
hold); without one for ``command_timeout_s`` it holds trim and says so in its status. The
flight starts when the first command arrives (``wait_for_command``), so a controller that
takes a second to start does not leave the aircraft flying open loop. Serves
``/swift/inject_fault`` and publishes ``swift_sim: simulator`` with the injected faults as
ground truth.

``lockstep`` (default): at each control tick the simulator publishes the state the next
sample starts from and waits for the command computed from it (the command carries the
odometry's stamp) before flying that sample, as the offline simulation does; so the loop
sees no transport delay at any real-time factor, which is then an upper bound. (Free
running, a 2 ms hiccup at 10x real time is a sample of delay; the loop diverged at 10x in
13 s.) A controller silent for ``lockstep_timeout_s`` of wall time in lockstep (5 s: waiting
costs no sim time, and a loaded machine can hold a process back for half a second), or
``command_timeout_s`` of sim time free running, is given up on: trim is held and the status
says so until commands come back.
"""

from __future__ import annotations

import math
import time

from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
import numpy as np
from rcl_interfaces.srv import SetParameters
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import FluidPressure, Imu, JointState
from swift_msgs_py.frames import BODY_FRAME_FLU
from swift_msgs_py.in_process import InProcessBus, publisher, subscription
from swift_msgs_py.levels import ERROR, HEARTBEAT_S, OK, WARN
from swift_msgs_py.names import (
    ACTUATOR_COMMAND_TOPIC,
    ACTUATOR_DEMAND_TOPIC,
    ACTUATOR_STATE_TOPIC,
    CLOCK_TOPIC,
    DIAG_SIMULATOR,
    DIAGNOSTICS_TOPIC,
    IMU_TOPIC,
    INJECT_FAULT_SERVICE,
    ODOM_TOPIC,
    PITOT_TOPIC,
)
from swift_msgs_py.node import ThrottledLog, relative, spin_node, status_identity
from swift_msgs_py.params import Param, declare_params, on_set_params
from swift_msgs_py.qos import CLOCK_QOS, COMMAND_QOS, DIAGNOSTICS_QOS, SENSOR_QOS

from swift_msgs_py import conversions as cv
from swift_msgs_py import inject_fault as inj
from swift_sim.airframe import SURFACES
from swift_sim.dynamics import PD, PHI, PN, PSI, P, R, U, W
from swift_sim.excitation import active_maneuvers, default_maneuvers
from swift_sim.feedback import CONTROL_RATE_HZ
from swift_sim.imu import SMALL_UAV_NOISE_STD, ImuModel
from swift_sim.scenario import (
    ALTITUDE_M,
    CRUISE_SPEED_MPS,
    OUTPUT_RATE_HZ,
    PHYSICS_RATE_HZ,
    Scenario,
)
from swift_sim.stepper import FlightStepper
from swift_sim.turbulence import TURBULENCE_LEVELS

#: Wall-clock period of the stepping loop (s): each tick flies the samples that are due.
TICK_S = 0.002
#: At most this many samples per tick, so service calls and commands are never starved.
MAX_SAMPLES_PER_TICK = 50
#: Pilot excitation: both surfaces (the graph's controller closes both loops), the elevator
#: alone (the paper's elevator-only loop; an aileron input would let the spiral diverge), none;
#: or both surfaces and the active mode's multisine on elevator and aileron
#: (:func:`swift_sim.excitation.active_maneuvers`).
EXCITATIONS = {
    'default': lambda d: default_maneuvers(d, lateral=True),
    'elevator': lambda d: default_maneuvers(d, lateral=False),
    'none': lambda d: (),
    'active': active_maneuvers,
}
#: Before the flight starts, the initial state is published this often (wall s).
REST_PERIOD_S = 0.1


def _positive(name: str, default: float, description: str) -> Param:
    return Param(name, default, description, minimum=0.0, exclusive_minimum=True)


#: The node's parameters (docs/design.md "Parameters"), all set at start-up.
PARAMS = (
    _positive('real_time_factor', 1.0, 'sim seconds per wall second, an upper bound'),
    _positive('physics_rate_hz', PHYSICS_RATE_HZ, 'integration rate of the 6-DOF model, Hz'),
    _positive('imu_rate_hz', OUTPUT_RATE_HZ, 'IMU rate, Hz (the shipped models: 50 Hz)'),
    _positive('control_rate_hz', CONTROL_RATE_HZ, "the controller's command rate, Hz"),
    _positive('duration_s', 3600.0, 'the flight ends after this many sim seconds'),
    _positive('airspeed_mps', CRUISE_SPEED_MPS, 'trim airspeed, m/s'),
    Param('altitude_m', ALTITUDE_M, 'trim altitude, m', minimum=0.0),
    Param('turbulence', 'none', 'Dryden turbulence', choices=tuple(TURBULENCE_LEVELS)),
    Param('excitation', 'default', "the pilot's inputs", choices=tuple(EXCITATIONS)),
    Param('imu_noise_std', list(SMALL_UAV_NOISE_STD), 'IMU noise std per channel, SI units'),
    Param('seed', 0, 'seed of turbulence and IMU noise', minimum=0),
    _positive('command_timeout_s', 0.5, 'without lockstep: hold trim after this long silence'),
    Param('open_loop', False, 'no controller: the surfaces hold trim plus the excitation'),
    Param('wait_for_command', True, 'start the flight at the first actuator command'),
    Param('lockstep', True, 'wait at each control tick for the command computed from it'),
    _positive('lockstep_timeout_s', 5.0, 'wall seconds before a silent controller is given up'),
    Param(
        'wait_for_imu_subscribers', 0, 'start the flight when this many nodes subscribe', minimum=0
    ),
    Param('imu_frame_id', BODY_FRAME_FLU, "the Imu's frame_id", choices=tuple(cv.IMU_FRAMES)),
    Param(
        'keep_running',
        False,
        'after the flight ends, keep publishing the last state and status instead of exiting',
    ),
)


class Simulator(Node):
    """Flies the SWIFT and publishes its sensors; see the module docstring."""

    def __init__(self, bus: InProcessBus | None = None, **node_kwargs) -> None:
        """``bus``: the SIL container's local topics (the odometry to the controller, its
        commands back); None: every topic over DDS."""
        super().__init__('simulator', **node_kwargs)
        self._warn_command = ThrottledLog(self.get_logger().warning)
        v = declare_params(self, PARAMS)
        on_set_params(self, PARAMS)
        self.rtf = v['real_time_factor']
        physics_hz, imu_hz = v['physics_rate_hz'], v['imu_rate_hz']
        duration_s, airspeed, altitude = v['duration_s'], v['airspeed_mps'], v['altitude_m']
        turbulence, excitation = v['turbulence'], v['excitation']
        noise_std, seed = list(v['imu_noise_std']), v['seed']
        self.command_timeout_s = v['command_timeout_s']
        # open loop: no controller; the surfaces hold trim plus the pilot's excitation
        self.open_loop = v['open_loop']
        self.wait_for_command = v['wait_for_command'] and not self.open_loop
        self.lockstep = v['lockstep'] and not self.open_loop
        self.lockstep_timeout_s = v['lockstep_timeout_s']
        self.min_imu_subscribers = v['wait_for_imu_subscribers']
        control_rate_hz = v['control_rate_hz']
        self.frame_id = v['imu_frame_id']
        self.keep_running = v['keep_running']
        self.done = False  # spin_node ends the node when set: the flight is over
        scenario = Scenario(
            duration_s=float(duration_s),
            physics_rate_hz=float(physics_hz),
            output_rate_hz=float(imu_hz),
            airspeed_mps=float(airspeed),
            altitude_m=float(altitude),
            maneuvers=EXCITATIONS[excitation](float(duration_s)),
            turbulence=turbulence,
            imu=ImuModel(noise_std=tuple(float(x) for x in noise_std)),
            seed=int(seed),
            name='sil',
        )
        self.flight = FlightStepper(scenario)
        lo, hi = self.flight.airframe.limits()
        #: each surface's position limits (rad): what a stuck position or a bias may be
        self.travel = {name: (float(lo[i]), float(hi[i])) for i, name in enumerate(SURFACES)}

        self.clock_pub = self.create_publisher(Clock, CLOCK_TOPIC, CLOCK_QOS)
        self.imu_pub = self.create_publisher(Imu, relative(IMU_TOPIC), SENSOR_QOS)
        self.odom_pub = publisher(self, bus, Odometry, relative(ODOM_TOPIC), SENSOR_QOS)
        self.pitot_pub = publisher(self, bus, FluidPressure, relative(PITOT_TOPIC), SENSOR_QOS)
        self.state_pub = self.create_publisher(
            JointState, relative(ACTUATOR_STATE_TOPIC), SENSOR_QOS
        )
        self.demand_pub = self.create_publisher(
            JointState, relative(ACTUATOR_DEMAND_TOPIC), SENSOR_QOS
        )
        self.diag_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, DIAGNOSTICS_QOS)
        topic = relative(ACTUATOR_COMMAND_TOPIC)
        subscription(self, bus, JointState, topic, self.command_callback, COMMAND_QOS)
        self.create_service(SetParameters, relative(INJECT_FAULT_SERVICE), self.inject_callback)

        self.command: np.ndarray | None = None
        self.command_t_s = -math.inf  # sim time the latest command arrived
        self.command_stamp_s = -math.inf  # the state time it was computed for
        self.control_period_s = 1.0 / control_rate_hz
        self.awaiting_s: float | None = None  # lockstep: the tick whose command is due
        self._wait_wall = 0.0
        self._rest_wall = 0.0
        self.bad_commands = 0
        self.injections = 0
        self.holding_trim = False
        self.running = not self.wait_for_command
        self._wall0 = time.monotonic()
        self._sim0 = 0.0
        self._rtf_window = (time.monotonic(), 0.0)
        self.achieved_rtf = math.nan
        self.create_timer(TICK_S, self.tick_callback)
        self.create_timer(HEARTBEAT_S, self.status_callback)
        self._publish_state_at_rest()
        self.get_logger().info(
            f'SWIFT at {airspeed:g} m/s, IMU {imu_hz:g} Hz, physics {physics_hz:g} Hz, '
            f'real-time factor {self.rtf:g}, turbulence {turbulence}, seed {seed}'
            + ('; waiting for the first command' if self.wait_for_command else '')
            + ('; open loop (trim and the excitation, no commands)' if self.open_loop else '')
        )

    # --- inputs -----------------------------------------------------------------------
    def command_callback(self, msg: JointState) -> None:
        """Latest actuator command; a malformed one is counted and ignored."""
        try:
            stamp, u = cv.joint_state_to_array(msg)
        except ValueError as exc:
            self.bad_commands += 1
            self._warn_command(f'actuator command ignored: {exc}')
            return
        self.command = u
        self.command_t_s = self.flight.t_s
        self.command_stamp_s = stamp
        if self.lockstep and self.holding_trim:
            self._set_holding(False)  # commands are back
        if self.awaiting_s is not None and stamp >= self.awaiting_s - 1e-6:
            self.tick_callback()  # lockstep: fly on now, not at the next tick
        if not self.running:
            self.running = True
            self._wall0, self._sim0 = time.monotonic(), self.flight.t_s
            self.get_logger().info('first command received: flying')

    def inject_callback(
        self, request: SetParameters.Request, response: SetParameters.Response
    ) -> SetParameters.Response:
        """Validate the request field by field; apply it only when every field is valid."""
        params = [(p.name, inj.parameter_value(p.value)) for p in request.parameters]
        req, results = inj.validate(
            params,
            now_s=self.flight.t_s,
            travel=self.travel,
            end_s=self.flight.scenario.duration_s,
        )
        response.results = inj.results_to_msgs(results)
        if req is None:
            why = inj.refusal_reason([r for _, r in results])
            self.get_logger().warning(f'inject_fault refused: {why}')
            return response
        self.flight.set_fault(req)
        self.injections += 1
        self.get_logger().info(f'inject_fault: {results[0][1]}')
        self.publish_status()
        return response

    # --- stepping -----------------------------------------------------------------------
    def tick_callback(self) -> None:
        """Fly the samples that are due at the real-time factor."""
        if not self.running or not self._subscribers_ready():
            if time.monotonic() - self._rest_wall > REST_PERIOD_S:
                self._rest_wall = time.monotonic()
                self._publish_state_at_rest()
            return
        if self.flight.finished:
            return
        due = self._sim0 + self.rtf * (time.monotonic() - self._wall0)
        n = 0
        while self.flight.t_s <= due and n < MAX_SAMPLES_PER_TICK and not self.flight.finished:
            if not self._command_ready():
                return
            self._step()
            n += 1
        if self.flight.t_s < due - 1.0:
            # more than a second of sim time behind: fly on from here rather than race
            self._wall0, self._sim0 = time.monotonic(), self.flight.t_s
        if self.flight.finished:
            self.get_logger().info(
                f'flight over at t = {self.flight.t_s:.2f} s: {self.flight.status}'
                + ('' if self.keep_running else '; the simulator exits (keep_running:=true stays)')
            )
            self.publish_status()
            self.done = not self.keep_running

    def _subscribers_ready(self) -> bool:
        """Hold the start until ``wait_for_imu_subscribers`` subscribers listen (a recorder,
        say, that must not miss the first seconds)."""
        if self.min_imu_subscribers <= 0:
            return True
        if self.imu_pub.get_subscription_count() < self.min_imu_subscribers:
            return False
        self.get_logger().info(f'{self.min_imu_subscribers} IMU subscribers: flying')
        self.min_imu_subscribers = 0
        self._wall0, self._sim0 = time.monotonic(), self.flight.t_s
        return True

    def _command_ready(self) -> bool:
        """Lockstep: has the command for the awaited tick come (or been given up on)?"""
        if self.awaiting_s is None:
            return True
        if self.command_stamp_s >= self.awaiting_s - 1e-6:
            self.awaiting_s = None
            return True
        if time.monotonic() - self._wait_wall > self.lockstep_timeout_s:
            self.awaiting_s = None
            self._set_holding(True)
            return True
        return False

    def _set_holding(self, holding: bool) -> None:
        if holding != self.holding_trim:
            self.holding_trim = holding
            if holding:
                self.get_logger().warning(
                    f'no actuator command for {self._timeout_text()}: holding trim'
                )
            else:
                self.get_logger().info('actuator commands are back')
            self.publish_status()

    def _timeout_text(self) -> str:
        if self.lockstep:
            return f'{self.lockstep_timeout_s:g} s (wall, lockstep)'
        return f'{self.command_timeout_s:g} s'

    def _step(self) -> None:
        fl = self.flight
        if not self.lockstep and not self.open_loop:
            self._set_holding(fl.t_s - self.command_t_s > self.command_timeout_s)
        hold = self.open_loop or self.holding_trim or self.command is None
        s = fl.step(None if hold else self.command)
        self.clock_pub.publish(cv.clock(s.t_s))
        self.imu_pub.publish(cv.imu_msg(s.t_s, s.imu, self.frame_id))
        self.state_pub.publish(cv.joint_state(s.t_s, s.actual))
        self.demand_pub.publish(cv.joint_state(s.t_s, s.command))
        # the state the next sample starts from: the controller's input for it (the pitot
        # first, so that a controller on the airspeed has it when the state comes)
        t_next = fl.t_s
        self._publish_pitot(t_next)
        self.odom_pub.publish(self._odometry(t_next, fl.x))
        tick_due = t_next >= self.command_stamp_s + self.control_period_s - 1e-6
        if self.lockstep and tick_due and not self.holding_trim:
            self.awaiting_s, self._wait_wall = t_next, time.monotonic()

    def _odometry(self, t_s: float, x: np.ndarray) -> Odometry:
        return cv.odometry(t_s, x[PN : PD + 1], x[PHI : PSI + 1], x[U : W + 1], x[P : R + 1])

    def _publish_pitot(self, t_s: float) -> None:
        rho = self.flight.airframe.rho_kgpm3
        self.pitot_pub.publish(cv.pitot(t_s, self.flight.airspeed_mps, rho))

    def _publish_state_at_rest(self) -> None:
        t = self.flight.t_s
        self.clock_pub.publish(cv.clock(t))
        self._publish_pitot(t)
        self.odom_pub.publish(self._odometry(t, self.flight.x))

    # --- status -------------------------------------------------------------------------
    def status_callback(self) -> None:
        """Every heartbeat (0.5 s): the simulator's status and the real-time factor achieved."""
        wall, sim = time.monotonic(), self.flight.t_s
        w0, s0 = self._rtf_window
        self.achieved_rtf = (sim - s0) / (wall - w0) if wall > w0 else math.nan
        self._rtf_window = (wall, sim)
        self.publish_status()

    def publish_status(self) -> None:
        """``swift_sim: simulator`` with the faults as ground truth."""
        fl = self.flight
        if fl.status != 'ok':
            level, msg = ERROR, f'flight ended at t = {fl.t_s:.2f} s: {fl.status}'
        elif not self.running:
            level, msg = WARN, 'waiting for the first actuator command'
        elif fl.finished:
            level, msg = OK, f'flight complete at t = {fl.t_s:.2f} s'
        elif self.holding_trim:
            level, msg = (
                WARN,
                f'no actuator command for > {self._timeout_text()}: holding trim',
            )
        else:
            level, msg = OK, 'flying'
        faults = fl.faults()
        active = [f for f in faults if fl.t_s >= f.start_s]
        values = {
            'sim_time': f'{fl.t_s:.3f}',
            'real_time_factor': f'{self.rtf:g}',
            'achieved_real_time_factor': f'{self.achieved_rtf:.3g}',
            'faults': ';'.join(f'{f.surface}:{f.kind}:{f.value:g}@{f.start_s:g}' for f in faults),
            'active_faults': ','.join(f.surface for f in active),
            'injections': str(self.injections),
            'bad_commands': str(self.bad_commands),
        }
        name, hw = status_identity(self, DIAG_SIMULATOR, 'simulator')
        self.diag_pub.publish(cv.status_array(fl.t_s, name, hw, level, msg, values))


def main(args: list[str] | None = None) -> int:
    """``ros2 run swift_sim simulator``."""
    return spin_node(Simulator, args)


if __name__ == '__main__':
    raise SystemExit(main())
