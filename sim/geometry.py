"""Geometry for every part of quadtrack: the float array type, angle wraps and rotations, in one place.

Conventions: world frame z up; quaternions wxyz (MuJoCo's order); Euler angles ZYX, R = Rz(yaw) Ry(pitch)
Rx(roll), returned as (roll, pitch, yaw); angles wrapped to (-pi, pi].

The scalar functions run on the per-step path (a quaternion to Euler angles once per control step): a single
conversion through scipy's ``Rotation`` costs far more than these few lines of ``math``, so they are written out
once, here, and ``tests/test_geometry.py`` checks them against scipy. The array functions the recording uses are
numpy, the same operations as scipy's ``Rotation`` (``tests/test_startup.py`` checks them equal to it bit for
bit): importing ``scipy.spatial`` would slow every run's start. ``quats_to_rpy``, which no run calls, imports
scipy's ``Rotation`` when called. Pure numpy/scipy: estimation and control import
this module.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from quadtrack.contracts import rpy_to_quat as rpy_to_quat  # the one implementation (the contracts are numpy only)

FloatArray = NDArray[np.float64]

__all__ = [
    "FloatArray",
    "add_wrapped",
    "matrices_to_quats",
    "quat_to_matrix",
    "quat_to_rpy",
    "quats_to_rpy",
    "rpy_to_quat",
    "tilt_cos",
    "wrap_angle",
    "wrap_angles",
    "yaw_to_quat",
    "yaws_to_quats",
]


def wrap_angle(angle: float) -> float:
    """``angle`` wrapped to (-pi, pi]."""
    a = math.remainder(angle, 2.0 * math.pi)
    return math.pi if a == -math.pi else a


def wrap_angles(angles: np.ndarray) -> FloatArray:
    """Each angle wrapped to (-pi, pi]."""
    a = np.remainder(np.asarray(angles, dtype=float) + np.pi, 2.0 * np.pi) - np.pi
    return np.where(a == -np.pi, np.pi, a)


def add_wrapped(base: float, deltas: np.ndarray) -> FloatArray:
    """``base + deltas``, each delta wrapped to [-pi, pi): the branch of each angle nearest ``base``."""
    return np.asarray(base + np.remainder(np.asarray(deltas, dtype=float) + np.pi, 2.0 * np.pi) - np.pi)


def quat_to_rpy(quat_wxyz: FloatArray) -> FloatArray:
    """(roll, pitch, yaw) of a unit quaternion wxyz."""
    w, x, y, z = (float(c) for c in quat_wxyz)
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return np.array([roll, pitch, yaw])


def yaw_to_quat(yaw: float) -> FloatArray:
    """Quaternion wxyz of a rotation by ``yaw`` about world z."""
    return np.array([math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw)])


def quat_to_matrix(quat_wxyz: FloatArray) -> FloatArray:
    """Rotation matrix (3, 3), body to world, of a unit quaternion wxyz."""
    w, x, y, z = (float(c) for c in quat_wxyz)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def tilt_cos(quat_wxyz: FloatArray) -> float:
    """Cosine of the tilt: the body z axis dotted with world z."""
    _, x, y, _ = (float(c) for c in quat_wxyz)
    return 1.0 - 2.0 * (x * x + y * y)


# -- arrays ---------------------------------------------------------------------------------------------------
def quats_to_rpy(quats_wxyz: np.ndarray) -> FloatArray:
    """(N, 3) roll, pitch, yaw of (N, 4) quaternions wxyz."""
    from scipy.spatial.transform import Rotation  # here, not at the top: no run calls this (see the docstring)

    zyx = Rotation.from_quat(np.asarray(quats_wxyz, dtype=float), scalar_first=True).as_euler("ZYX")
    return np.asarray(zyx[..., ::-1], dtype=float)


def yaws_to_quats(yaws: np.ndarray) -> FloatArray:
    """(N, 4) quaternions wxyz of rotations by ``yaws`` (N,) about world z."""
    half = 0.5 * np.asarray(yaws, dtype=float).reshape(-1)
    zero = np.zeros_like(half)
    return np.stack([np.cos(half), zero, zero, np.sin(half)], axis=-1)


def matrices_to_quats(matrices: np.ndarray) -> FloatArray:
    """(N, 4) quaternions wxyz of (N, 3, 3) rotation matrices (orthonormal, determinant +1).

    The branch of the largest of the diagonal and the trace (Shepperd's method), normalized: scipy's
    ``Rotation.from_matrix`` for rotation matrices, operation for operation. Unlike scipy it does not check the
    determinant nor orthonormalize a matrix that is not a rotation.
    """
    m = np.asarray(matrices, dtype=float)
    trace = m[..., 0, 0] + m[..., 1, 1] + m[..., 2, 2]
    choice = np.argmax(np.stack([m[..., 0, 0], m[..., 1, 1], m[..., 2, 2], trace], axis=-1), axis=-1)
    m10, m01, m20, m02, m21, m12 = m[..., 1, 0], m[..., 0, 1], m[..., 2, 0], m[..., 0, 2], m[..., 2, 1], m[..., 1, 2]
    branches = np.stack(  # (..., 4 branches, xyzw)
        [
            np.stack([1 - trace + 2 * m[..., 0, 0], m10 + m01, m20 + m02, m21 - m12], axis=-1),
            np.stack([m10 + m01, 1 - trace + 2 * m[..., 1, 1], m21 + m12, m02 - m20], axis=-1),
            np.stack([m20 + m02, m21 + m12, 1 - trace + 2 * m[..., 2, 2], m10 - m01], axis=-1),
            np.stack([m21 - m12, m02 - m20, m10 - m01, 1 + trace], axis=-1),
        ],
        axis=-2,
    )
    xyzw = np.take_along_axis(branches, choice[..., None, None], axis=-2)[..., 0, :]
    xyzw = xyzw / np.linalg.norm(xyzw, axis=-1, keepdims=True)
    return np.asarray(xyzw[..., [3, 0, 1, 2]])


def pose_covariance_turned(covariance: FloatArray, rotation: FloatArray) -> FloatArray:
    """A pose's covariance (4, 4) on ``[x y z yaw]`` with its position turned by ``rotation`` (3, 3): R C R^T on
    the position, R c on its cross terms with the heading, the heading's own as it is (a new array)."""
    out = np.array(covariance, dtype=float)
    out[0:3, 0:3] = rotation @ out[0:3, 0:3] @ rotation.T
    out[0:3, 3] = rotation @ out[0:3, 3]
    out[3, 0:3] = out[0:3, 3]
    return out
