"""lqr_controller with speed_feedback:=airspeed, its node on the SIL container's bus (real
rclpy nodes, the messages handed on by call): a state's command waits for its own pitot
reading, a reading lost on the way is replaced by the newest one after PITOT_WAIT_S, and
without a fresh reading the law flies on the inertial speed and counts it."""

from __future__ import annotations

import os
import time

import numpy as np
import rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import FluidPressure, JointState
from swift_control.lqr_controller_node import PITOT_WAIT_S, LqrController
from swift_msgs_py.in_process import InProcessBus
from swift_msgs_py.names import ACTUATOR_COMMAND_TOPIC, ODOM_TOPIC, PITOT_TOPIC
from swift_msgs_py.qos import COMMAND_QOS, SENSOR_QOS
from swift_sim.airframe import SWIFT
from swift_sim.dynamics import PD, PHI, PN, PSI, P, R, U, W

from swift_msgs_py import conversions as cv


def test_a_state_waits_for_its_pitot_reading_and_falls_back_without_one():
    from nav_msgs.msg import Odometry

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=210 + os.getpid() % 10)
    try:
        owner = Node('sil_container', context=ctx)
        bus = InProcessBus(owner, {ODOM_TOPIC, PITOT_TOPIC, ACTUATOR_COMMAND_TOPIC})
        ctl = LqrController(
            bus=bus,
            context=ctx,
            parameter_overrides=[Parameter('speed_feedback', value='airspeed')],
        )
        sim = Node('simulator', context=ctx)
        odom = bus.publisher(sim, Odometry, ODOM_TOPIC, SENSOR_QOS)
        pitot = bus.publisher(sim, FluidPressure, PITOT_TOPIC, SENSOR_QOS)
        commands: list[tuple[float, np.ndarray]] = []
        bus.subscribe(
            sim, JointState, ACTUATOR_COMMAND_TOPIC,
            lambda m: commands.append(cv.joint_state_to_array(m)), COMMAND_QOS,
        )  # fmt: skip
        ex = rclpy.executors.SingleThreadedExecutor(context=ctx)
        for n in (owner, ctl, sim):
            ex.add_node(n)
        lo, hi = SWIFT.limits()
        x = ctl.law.x_ref.copy()
        rho = SWIFT.rho_kgpm3

        def state(t_s: float) -> None:
            odom.publish(
                cv.odometry(t_s, x[PN : PD + 1], x[PHI : PSI + 1], x[U : W + 1], x[P : R + 1])
            )

        def law(v: float) -> np.ndarray:
            return ctl.law.command(x, lo, hi, v)

        # the state before its reading: no command until the reading comes, then its own
        pitot.publish(cv.pitot(0.00, x[U] - 2.0, rho))
        state(0.00)
        assert len(commands) == 1
        state(0.02)
        assert len(commands) == 1  # waits
        pitot.publish(cv.pitot(0.02, x[U] - 1.0, rho))
        assert len(commands) == 2 and commands[1][0] == 0.02
        np.testing.assert_allclose(commands[1][1], law(x[U] - 1.0), rtol=0, atol=1e-12)
        assert not np.allclose(commands[1][1], law(x[U]), rtol=0, atol=1e-6)
        # its reading lost: after PITOT_WAIT_S the newest one (0.02 s older) serves
        state(0.04)
        assert len(commands) == 2
        deadline = time.monotonic() + 5.0
        while len(commands) < 3 and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=PITOT_WAIT_S / 5.0)
        assert len(commands) == 3 and commands[2][0] == 0.04
        np.testing.assert_allclose(commands[2][1], law(x[U] - 1.0), rtol=0, atol=1e-12)
        assert ctl.pitot_fallbacks == 0
        # no reading within 0.1 s before the state: the inertial speed, counted
        state(0.50)
        assert len(commands) == 4 and ctl.pitot_fallbacks == 1
        np.testing.assert_allclose(commands[3][1], law(x[U]), rtol=0, atol=1e-12)
        ex.shutdown()
    finally:
        rclpy.try_shutdown(context=ctx)
