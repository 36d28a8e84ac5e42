"""Message <-> numpy conversion for the graph's topics: the one place it is done.

Stamps are sim seconds (float) in the cores and builtin_interfaces/Time in messages. Imu
messages are FLU (``base_link``) by default; the cores' features are FRD (the paper's ax, ay,
az, p, q, r), so :func:`imu_to_array` converts by the frame_id it finds.
"""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry
import numpy as np
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import FluidPressure, Imu, JointState

from swift_msgs_py.frames import (
    BODY_FRAME_FLU,
    BODY_FRAME_FRD,
    IMU_FRAMES,
    euler_frd_ned_to_quaternion_flu_enu,
    flu_to_frd,
    frd_to_flu,
    imu_flu_to_frd,
    imu_frd_to_flu,
    ned_to_enu,
    quaternion_flu_enu_to_euler_frd_ned,
)
from swift_msgs_py.names import ACTUATOR_NAMES, ODOM_FRAME

#: Two stamps this close (s) are the same sample time: a sample and its demand, a state and
#: its pitot reading. A stamp travels as whole nanoseconds (:func:`to_stamp` rounds to one),
#: so the same time read back from two messages differs by far less; sample periods are ms.
SAME_STAMP_S = 1e-6


def to_stamp(t_s: float) -> Time:
    """builtin_interfaces/Time from seconds >= 0."""
    sec = math.floor(t_s)
    nanosec = int(round((t_s - sec) * 1e9))
    if nanosec >= 1_000_000_000:
        sec, nanosec = sec + 1, nanosec - 1_000_000_000
    return Time(sec=int(sec), nanosec=nanosec)


def from_stamp(stamp: Time) -> float:
    """Seconds from builtin_interfaces/Time."""
    return stamp.sec + stamp.nanosec * 1e-9


def clock(t_s: float) -> Clock:
    """rosgraph_msgs/Clock at sim time ``t_s``."""
    return Clock(clock=to_stamp(t_s))


def imu_msg(t_s: float, imu_frd: np.ndarray, frame_id: str = BODY_FRAME_FLU) -> Imu:
    """sensor_msgs/Imu from one row (ax, ay, az m/s^2, p, q, r rad/s) in body FRD.

    Orientation unknown (``orientation_covariance[0] = -1``, REP-145); the measurement
    covariances are unknown too (all zero).
    """
    if frame_id not in IMU_FRAMES:
        raise ValueError(f'imu frame_id must be one of {list(IMU_FRAMES)}, got {frame_id!r}')
    v = imu_frd_to_flu(imu_frd) if IMU_FRAMES[frame_id] else np.asarray(imu_frd, dtype=float)
    msg = Imu()
    msg.header.stamp = to_stamp(t_s)
    msg.header.frame_id = frame_id
    msg.orientation_covariance[0] = -1.0
    msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z = (
        float(v[0]),
        float(v[1]),
        float(v[2]),
    )
    msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = (
        float(v[3]),
        float(v[4]),
        float(v[5]),
    )
    return msg


def imu_to_array(msg: Imu) -> tuple[float, np.ndarray]:
    """(stamp s, row (ax, ay, az, p, q, r) in body FRD) from sensor_msgs/Imu.

    ValueError naming the frame when frame_id is neither FLU nor FRD. The values are not
    checked for NaN here: that is the consumer's decision (count, report, drop).
    """
    frame = msg.header.frame_id
    if frame not in IMU_FRAMES:
        raise ValueError(f'imu frame_id {frame!r} is not one of {list(IMU_FRAMES)}')
    a, w = msg.linear_acceleration, msg.angular_velocity
    row = np.array([a.x, a.y, a.z, w.x, w.y, w.z], dtype=float)
    return from_stamp(msg.header.stamp), imu_flu_to_frd(row) if IMU_FRAMES[frame] else row


def innovation_msg(t_s: float, nu_frd: np.ndarray, var_frd: np.ndarray) -> Imu:
    """The estimator's innovation as sensor_msgs/Imu in ``base_link_frd``: the IMU sample less
    the model's prediction (m/s^2, rad/s) with its variances on the diagonals of
    ``linear_acceleration_covariance`` and ``angular_velocity_covariance`` (the rest 0)."""
    msg = imu_msg(t_s, nu_frd, BODY_FRAME_FRD)
    var = np.asarray(var_frd, dtype=float)
    for k in range(3):
        msg.linear_acceleration_covariance[4 * k] = float(var[k])
        msg.angular_velocity_covariance[4 * k] = float(var[3 + k])
    return msg


def innovation_to_arrays(msg: Imu) -> tuple[float, np.ndarray, np.ndarray]:
    """(stamp s, innovation (6,) in body FRD, its variances (6,)) from :func:`innovation_msg`
    (or an Imu in FLU: the diagonal of a covariance is the same in both frames)."""
    t, nu = imu_to_array(msg)
    c_a, c_w = msg.linear_acceleration_covariance, msg.angular_velocity_covariance
    var = np.array([c_a[0], c_a[4], c_a[8], c_w[0], c_w[4], c_w[8]], dtype=float)
    return t, nu, var


def imu_like(template: Imu, imu_frd: np.ndarray) -> Imu:
    """An Imu with ``template``'s header (its exact stamp and frame) but other values (the
    filtered stream)."""
    msg = imu_msg(0.0, imu_frd, template.header.frame_id)
    msg.header.stamp = template.header.stamp
    return msg


def odometry(
    t_s: float,
    position_ned_m: np.ndarray,
    euler_rad: np.ndarray,
    velocity_frd_mps: np.ndarray,
    rates_frd_radps: np.ndarray,
) -> Odometry:
    """nav_msgs/Odometry (REP-103: pose of ``base_link`` (FLU) in ``odom`` (ENU), twist in
    ``base_link``) from the simulator's NED position, 3-2-1 Euler angles and FRD body
    velocity and rates."""
    msg = Odometry()
    msg.header.stamp = to_stamp(t_s)
    msg.header.frame_id = ODOM_FRAME
    msg.child_frame_id = BODY_FRAME_FLU
    p = ned_to_enu(position_ned_m)
    msg.pose.pose.position.x, msg.pose.pose.position.y, msg.pose.pose.position.z = map(float, p)
    q = euler_frd_ned_to_quaternion_flu_enu(*euler_rad)
    o = msg.pose.pose.orientation
    o.x, o.y, o.z, o.w = map(float, q)
    v, w = frd_to_flu(velocity_frd_mps), frd_to_flu(rates_frd_radps)
    tl, ta = msg.twist.twist.linear, msg.twist.twist.angular
    tl.x, tl.y, tl.z = map(float, v)
    ta.x, ta.y, ta.z = map(float, w)
    return msg


def odometry_to_arrays(
    msg: Odometry,
) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Inverse of :func:`odometry`: (stamp s, position NED m, Euler rad, velocity FRD m/s,
    rates FRD rad/s). ValueError for other frames or a bad quaternion."""
    if msg.header.frame_id != ODOM_FRAME or msg.child_frame_id != BODY_FRAME_FLU:
        raise ValueError(
            f'odometry must be {BODY_FRAME_FLU!r} in {ODOM_FRAME!r}, got '
            f'{msg.child_frame_id!r} in {msg.header.frame_id!r}'
        )
    pp, o = msg.pose.pose.position, msg.pose.pose.orientation
    tl, ta = msg.twist.twist.linear, msg.twist.twist.angular
    euler = np.array(quaternion_flu_enu_to_euler_frd_ned(np.array([o.x, o.y, o.z, o.w])))
    return (
        from_stamp(msg.header.stamp),
        ned_to_enu(np.array([pp.x, pp.y, pp.z])),
        euler,
        flu_to_frd(np.array([tl.x, tl.y, tl.z])),
        flu_to_frd(np.array([ta.x, ta.y, ta.z])),
    )


def pitot(t_s: float, airspeed_mps: float, rho_kgpm3: float) -> FluidPressure:
    """sensor_msgs/FluidPressure of a pitot tube along the body x axis reading the forward
    airspeed ``airspeed_mps`` in air of density ``rho_kgpm3``: its differential pressure
    ``1/2 rho v |v|`` (Pa; negative with the air from behind), frame ``base_link``."""
    msg = FluidPressure()
    msg.header.stamp = to_stamp(t_s)
    msg.header.frame_id = BODY_FRAME_FLU
    msg.fluid_pressure = 0.5 * rho_kgpm3 * airspeed_mps * abs(airspeed_mps)
    msg.variance = 0.0
    return msg


def pitot_to_airspeed(msg: FluidPressure, rho_kgpm3: float) -> tuple[float, float]:
    """Inverse of :func:`pitot`: (stamp s, forward airspeed m/s); ValueError for a pressure
    that is not finite."""
    q = float(msg.fluid_pressure)
    if not math.isfinite(q):
        raise ValueError(f'pitot pressure {q} is not finite')
    return from_stamp(msg.header.stamp), math.copysign(math.sqrt(2.0 * abs(q) / rho_kgpm3), q)


def joint_state(t_s: float, positions: np.ndarray) -> JointState:
    """sensor_msgs/JointState of the four actuators (surfaces rad, throttle 0..1)."""
    msg = JointState()
    msg.header.stamp = to_stamp(t_s)
    msg.name = list(ACTUATOR_NAMES)
    msg.position = [float(x) for x in positions]
    return msg


def joint_state_to_array(msg: JointState) -> tuple[float, np.ndarray]:
    """(stamp s, positions in ACTUATOR_NAMES order) from a JointState naming all four
    actuators in any order; ValueError naming what is missing or not finite."""
    names = list(msg.name)
    if len(names) != len(msg.position):
        raise ValueError(f'joint state has {len(names)} names but {len(msg.position)} positions')
    missing = [n for n in ACTUATOR_NAMES if n not in names]
    if missing:
        raise ValueError(f'joint state lacks {missing}')
    out = np.array([msg.position[names.index(n)] for n in ACTUATOR_NAMES], dtype=float)
    bad = [n for n, x in zip(ACTUATOR_NAMES, out, strict=True) if not math.isfinite(x)]
    if bad:
        raise ValueError(f'joint state position of {bad} is not finite')
    return from_stamp(msg.header.stamp), out


def diagnostic_status(
    name: str, hardware_id: str, level: int, message: str, values: dict[str, str]
) -> DiagnosticStatus:
    """diagnostic_msgs/DiagnosticStatus (level as the message's byte)."""
    return DiagnosticStatus(
        level=bytes([level]),
        name=name,
        message=message,
        hardware_id=hardware_id,
        values=[KeyValue(key=k, value=str(v)) for k, v in values.items()],
    )


def status_array(
    t_s: float, name: str, hardware_id: str, level: int, message: str, values: dict[str, str]
) -> DiagnosticArray:
    """A one-status diagnostic_msgs/DiagnosticArray stamped at ``t_s``: what every node of the
    graph publishes on /diagnostics."""
    msg = DiagnosticArray(status=[diagnostic_status(name, hardware_id, level, message, values)])
    msg.header.stamp = to_stamp(t_s)
    return msg


def status_level(status: DiagnosticStatus) -> int:
    """A DiagnosticStatus's level as an int (rclpy gives a byte)."""
    lv = status.level
    return lv[0] if isinstance(lv, bytes | bytearray) else int(lv)


def status_values(status: DiagnosticStatus) -> dict[str, str]:
    """A DiagnosticStatus's key-value pairs as a dict."""
    return {kv.key: kv.value for kv in status.values}
