"""Message conversion: FLU/FRD Imu, orientation against scipy, odometry, joint states."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from swift_msgs_py.frames import (
    BODY_FRAME_FRD,
    euler_frd_ned_to_quaternion_flu_enu,
    quaternion_flu_enu_to_euler_frd_ned,
)

from swift_msgs_py import conversions as cv


def test_imu_message_is_flu_with_unknown_orientation_and_converts_back():
    frd = np.array([0.1, 0.2, -9.8, 0.01, 0.02, 0.03])
    msg = cv.imu_msg(12.34, frd)
    assert msg.header.frame_id == 'base_link' and msg.orientation_covariance[0] == -1.0
    assert msg.linear_acceleration.z == pytest.approx(9.8)  # REP-145: +g up at rest
    assert msg.angular_velocity.y == pytest.approx(-0.02)
    t, back = cv.imu_to_array(msg)
    assert t == pytest.approx(12.34) and np.allclose(back, frd)
    t, back = cv.imu_to_array(cv.imu_msg(1.0, frd, BODY_FRAME_FRD))
    assert np.allclose(back, frd)


def test_imu_in_an_unknown_frame_is_refused_by_name():
    msg = cv.imu_msg(0.0, np.zeros(6))
    msg.header.frame_id = 'imu_link'
    with pytest.raises(ValueError, match='imu_link'):
        cv.imu_to_array(msg)


def test_orientation_matches_scipy_and_round_trips():
    rng = np.random.default_rng(1)
    T = np.array([[0.0, 1, 0], [1, 0, 0], [0, 0, -1]])
    F = np.diag([1.0, -1, -1])
    for _ in range(200):
        phi, theta, psi = rng.uniform(-3, 3), rng.uniform(-1.5, 1.5), rng.uniform(-3, 3)
        q = np.array(euler_frd_ned_to_quaternion_flu_enu(phi, theta, psi))
        r = Rotation.from_euler('ZYX', [psi, theta, phi]).as_matrix()
        ref = Rotation.from_matrix(T @ r @ F).as_quat()
        assert min(abs(q - ref).max(), abs(q + ref).max()) < 1e-12
        back = np.array(quaternion_flu_enu_to_euler_frd_ned(q))
        assert np.allclose(np.angle(np.exp(1j * (back - [phi, theta, psi]))), 0, atol=1e-9)
    with pytest.raises(ValueError, match='quaternion'):
        quaternion_flu_enu_to_euler_frd_ned([0, 0, 0, 0])


def test_odometry_round_trips_the_simulator_state():
    pos, eul = np.array([10.0, -20.0, -300.0]), np.array([0.1, -0.05, 2.0])
    vel, rates = np.array([15.0, 0.4, 1.1]), np.array([0.01, -0.02, 0.03])
    msg = cv.odometry(3.0, pos, eul, vel, rates)
    assert msg.pose.pose.position.z == pytest.approx(300.0)  # ENU: up is +z
    t, p2, e2, v2, r2 = cv.odometry_to_arrays(msg)
    for a, b in ((pos, p2), (eul, e2), (vel, v2), (rates, r2)):
        assert np.allclose(a, b)


def test_joint_state_needs_all_four_actuators_finite():
    msg = cv.joint_state(1.0, [0.1, 0.0, 0.0, 0.5])
    msg.name = list(reversed(msg.name))
    msg.position = list(reversed(msg.position))
    assert np.allclose(cv.joint_state_to_array(msg)[1], [0.1, 0.0, 0.0, 0.5])
    msg.position[0] = math.nan
    with pytest.raises(ValueError, match='throttle'):
        cv.joint_state_to_array(msg)
    msg.name = ['elevator']
    with pytest.raises(ValueError):
        cv.joint_state_to_array(msg)


def test_an_innovation_round_trips_with_its_variances_in_body_frd():
    nu = np.array([0.5, -0.2, 1.5, 0.01, -0.03, 0.02])
    var = np.array([0.04, 0.05, 0.06, 1e-4, 2e-4, 3e-4])
    msg = cv.innovation_msg(3.5, nu, var)
    assert msg.header.frame_id == BODY_FRAME_FRD
    assert msg.linear_acceleration_covariance[1] == 0.0  # only the diagonal
    t, nu_back, var_back = cv.innovation_to_arrays(msg)
    assert t == pytest.approx(3.5)
    np.testing.assert_allclose(nu_back, nu, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(var_back, var)


def test_a_pitot_reading_round_trips_the_forward_airspeed_and_refuses_nan():
    from sensor_msgs.msg import FluidPressure

    rho = 1.2
    for v in (15.0, 0.0, -3.0):  # -3: the air from behind reads a negative pressure
        msg = cv.pitot(12.5, v, rho)
        assert msg.fluid_pressure == pytest.approx(0.5 * rho * v * abs(v))
        t, back = cv.pitot_to_airspeed(msg, rho)
        assert t == pytest.approx(12.5) and back == pytest.approx(v, abs=1e-12)
    bad = FluidPressure()
    bad.fluid_pressure = float('nan')
    with pytest.raises(ValueError, match='pitot pressure nan is not finite'):
        cv.pitot_to_airspeed(bad, rho)
