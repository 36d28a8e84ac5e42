"""Frames: the simulator works in aerospace body axes (FRD), messages follow REP-103 (FLU).

FRD -> FLU is a rotation of pi about x: (x, y, z) -> (x, -y, -z), for vectors and for body
rates alike; it is its own inverse. This is the one place where the conversion lives.
"""

from __future__ import annotations

import math

import numpy as np

BODY_FRAME_FLU = 'base_link'
BODY_FRAME_FRD = 'base_link_frd'
_FLIP = np.array([1.0, -1.0, -1.0])

#: Frames an Imu message may come in, and whether it is FLU.
IMU_FRAMES = {BODY_FRAME_FLU: True, BODY_FRAME_FRD: False}


def frd_to_flu(vec: np.ndarray) -> np.ndarray:
    """Body vector(s) (..., 3) from FRD to FLU."""
    return np.asarray(vec, dtype=float) * _FLIP


def flu_to_frd(vec: np.ndarray) -> np.ndarray:
    """Body vector(s) (..., 3) from FLU to FRD."""
    return np.asarray(vec, dtype=float) * _FLIP


def imu_frd_to_flu(imu6: np.ndarray) -> np.ndarray:
    """Rows (ax, ay, az, p, q, r) from FRD to FLU."""
    imu6 = np.asarray(imu6, dtype=float)
    return np.concatenate([frd_to_flu(imu6[..., :3]), frd_to_flu(imu6[..., 3:6])], axis=-1)


def imu_flu_to_frd(imu6: np.ndarray) -> np.ndarray:
    """Rows (ax, ay, az, p, q, r) from FLU to FRD: the detectors' feature frame."""
    return imu_frd_to_flu(imu6)


#: ENU <- NED (a permutation with a sign: x_e = y_n, y_e = x_n, z_e = -z_n), its own inverse.
_ENU_FROM_NED = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


def ned_to_enu(vec: np.ndarray) -> np.ndarray:
    """World vector(s) (..., 3) from NED to ENU (also ENU to NED: the map is an involution)."""
    return np.asarray(vec, dtype=float) @ _ENU_FROM_NED.T


# Orientation. R_ned_frd is the aerospace 3-2-1 (yaw psi, pitch theta, roll phi) matrix; the
# FLU body in ENU is R_enu_flu = T R_ned_frd F with T = ENU <- NED and F = FRD <- FLU =
# diag(1, -1, -1). Written out in plain floats: the odometry of every sample goes through
# here, and scipy's Rotation costs 50 us a call.


def _r_enu_flu(phi: float, theta: float, psi: float) -> tuple[tuple[float, ...], ...]:
    sf, cf = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    sp, cp = math.sin(psi), math.cos(psi)
    # rows of R_ned_frd
    n0 = (ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp)
    n1 = (ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp)
    n2 = (-st, sf * ct, cf * ct)
    # T swaps rows 0, 1 and negates row 2; F negates columns 1, 2
    return (
        (n1[0], -n1[1], -n1[2]),
        (n0[0], -n0[1], -n0[2]),
        (-n2[0], n2[1], n2[2]),
    )


def euler_frd_ned_to_quaternion_flu_enu(
    phi_rad: float, theta_rad: float, psi_rad: float
) -> tuple[float, float, float, float]:
    """Quaternion (x, y, z, w) of the FLU body in ENU from aerospace Euler angles (3-2-1
    roll, pitch, yaw of the FRD body in NED): what nav_msgs/Odometry carries (REP-103)."""
    m = _r_enu_flu(float(phi_rad), float(theta_rad), float(psi_rad))
    trace = m[0][0] + m[1][1] + m[2][2]
    if trace > 0.0:
        k = 2.0 * math.sqrt(1.0 + trace)
        q = ((m[2][1] - m[1][2]) / k, (m[0][2] - m[2][0]) / k, (m[1][0] - m[0][1]) / k, k / 4)
    elif m[0][0] >= m[1][1] and m[0][0] >= m[2][2]:
        k = 2.0 * math.sqrt(1.0 + m[0][0] - m[1][1] - m[2][2])
        q = (k / 4, (m[0][1] + m[1][0]) / k, (m[0][2] + m[2][0]) / k, (m[2][1] - m[1][2]) / k)
    elif m[1][1] >= m[2][2]:
        k = 2.0 * math.sqrt(1.0 + m[1][1] - m[0][0] - m[2][2])
        q = ((m[0][1] + m[1][0]) / k, k / 4, (m[1][2] + m[2][1]) / k, (m[0][2] - m[2][0]) / k)
    else:
        k = 2.0 * math.sqrt(1.0 + m[2][2] - m[0][0] - m[1][1])
        q = ((m[0][2] + m[2][0]) / k, (m[1][2] + m[2][1]) / k, k / 4, (m[1][0] - m[0][1]) / k)
    return q if q[3] >= 0.0 else (-q[0], -q[1], -q[2], -q[3])


def quaternion_flu_enu_to_euler_frd_ned(q_xyzw) -> tuple[float, float, float]:
    """Inverse of :func:`euler_frd_ned_to_quaternion_flu_enu`: (phi, theta, psi) in rad.
    ValueError for a quaternion that is not finite or is zero."""
    x, y, z, w = (float(v) for v in q_xyzw)
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if not math.isfinite(norm) or norm < 1e-9:
        raise ValueError(f'orientation must be a finite, non-zero quaternion, got {q_xyzw}')
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    # the entries of R_enu_flu the angles need, then those of R_ned_frd = T R F (as above)
    e00, e10 = 1 - 2 * (y * y + z * z), 2 * (x * y + z * w)
    e20, e21, e22 = 2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)
    n00, n10 = e10, e00
    n20, n21, n22 = -e20, e21, e22
    phi = math.atan2(n21, n22)
    theta = -math.asin(max(-1.0, min(1.0, n20)))
    psi = math.atan2(n10, n00)
    return phi, theta, psi
