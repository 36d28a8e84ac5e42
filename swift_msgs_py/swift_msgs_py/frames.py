"""Frames: the simulator works in aerospace body axes (FRD), messages follow REP-103 (FLU).

FRD -> FLU is a rotation of pi about x: (x, y, z) -> (x, -y, -z), for vectors and for body
rates alike; it is its own inverse. This is the one place where the conversion lives.
"""

from __future__ import annotations

import numpy as np

BODY_FRAME_FLU = 'base_link'
BODY_FRAME_FRD = 'base_link_frd'
_FLIP = np.array([1.0, -1.0, -1.0])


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
