"""Rotation helpers. Quaternions are wxyz as in MuJoCo; Euler angles are ZYX (yaw, pitch, roll)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from estimation.models import wrap as wrap_angle  # one angle wrap for the whole project: (-pi, pi]

FloatArray = NDArray[np.float64]

__all__ = ["FloatArray", "quat_to_rpy", "rpy_to_quat", "wrap_angle", "yaw_to_quat"]


def quat_to_rpy(quat_wxyz: FloatArray) -> FloatArray:
    """Roll, pitch, yaw (ZYX) of a unit quaternion wxyz."""
    w, x, y, z = (float(c) for c in quat_wxyz)
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return np.array([roll, pitch, yaw])


def yaw_to_quat(yaw: float) -> FloatArray:
    """Quaternion wxyz of a rotation by ``yaw`` about world z."""
    return np.array([math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw)])


def rpy_to_quat(roll: float, pitch: float, yaw: float) -> FloatArray:
    """Quaternion wxyz of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    return np.array(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ]
    )
