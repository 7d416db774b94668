"""The few quaternion operations PX4's attitude controller uses (wxyz, Hamilton product, body to world); the
Euler-angle matrix is ``quadtrack.contracts.rpy_to_matrix``."""

from __future__ import annotations

import math

import numpy as np

from quadtrack.contracts import FloatArray


def quat_multiply(a: FloatArray, b: FloatArray) -> FloatArray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


def quat_inverse(q: FloatArray) -> FloatArray:
    return np.array([q[0], -q[1], -q[2], -q[3]]) / float(q @ q)


def canonical(q: FloatArray) -> FloatArray:
    """The same rotation with a non-negative scalar part."""
    return -q if q[0] < 0.0 else q


def shortest_rotation(src: FloatArray, dst: FloatArray) -> FloatArray:
    """The quaternion of the shortest rotation taking direction ``src`` to ``dst`` (PX4's Quatf(src, dst))."""
    src = src / np.linalg.norm(src)
    dst = dst / np.linalg.norm(dst)
    dot = float(src @ dst)
    axis = np.cross(src, dst)
    if dot < -1.0 + 1e-9:  # opposite: half a turn about any axis normal to src
        normal = np.cross(src, [1.0, 0.0, 0.0])
        if float(np.linalg.norm(normal)) < 1e-6:
            normal = np.cross(src, [0.0, 1.0, 0.0])
        normal /= np.linalg.norm(normal)
        return np.array([0.0, *normal])
    q = np.array([1.0 + dot, *axis])
    return q / np.linalg.norm(q)


def quat_to_matrix(q: FloatArray) -> FloatArray:
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_to_quat(m: FloatArray) -> FloatArray:
    """A rotation matrix as a unit quaternion (Shepperd's method)."""
    trace = float(m[0, 0] + m[1, 1] + m[2, 2])
    if trace > 0.0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = np.array([0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s])
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = np.array([(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s])
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = np.array([(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s])
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = np.array([(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s])
    return q / np.linalg.norm(q)
