"""Saturation for a controller plugin (``quadtrack.contracts.Controller``): part of quadtrack's documented API
(``quadtrack.contracts.PUBLIC_MODULES``; numpy and ``quadtrack.contracts`` only).

What a practitioner adds to a geometric or cascaded controller: limits on the commanded acceleration (a tilt
limit, the collective thrust the rotors can give; ``limit_acceleration``) and a wrench the rotors can actually
deliver (roll and pitch torque first, then collective thrust, then yaw torque; ``WrenchLimiter``), so that a large
error never asks for more than the airframe has and the plain inverse allocation never clips away the torque that
keeps the quad upright. quadtrack's own MPC holds these limits in its constraints; the example plugins
(``examples/se3``, ``examples/pid``) use these. The mixing itself (wrench <-> rotor thrusts) is
``quadtrack.control.allocation``; rotor speeds are the ``Airframe``'s (``rotor_speeds``, ``rotor_thrusts``).
"""

from __future__ import annotations

import math

import numpy as np

from quadtrack.contracts import Airframe, FloatArray

__all__ = ["WrenchLimiter", "limit_acceleration"]


def limit_acceleration(
    accel: FloatArray, gravity: float, max_tilt_rad: float, az_range: tuple[float, float], max_total: float
) -> FloatArray:
    """The commanded acceleration (3,; world, z up, gravity not included) limited with the vertical first: its
    z to ``az_range``, then its horizontal part so that the thrust direction tilts at most ``max_tilt_rad`` and
    the specific thrust ``|a + g e3|`` stays within ``max_total``."""
    a = np.array(accel, dtype=float)
    a[2] = min(max(a[2], az_range[0]), az_range[1])
    up = gravity + a[2]
    horizontal = math.hypot(a[0], a[1])
    bound = up * math.tan(max_tilt_rad)
    room = max_total * max_total - up * up
    bound = min(bound, math.sqrt(room) if room > 0.0 else 0.0)
    if horizontal > bound:
        a[0:2] *= bound / horizontal
    return a


class WrenchLimiter:
    """A wrench [Fz, tau_x, tau_y, tau_z] made deliverable by the airframe's rotors: roll and pitch torque are
    kept whole if any collective allows it (scaled down otherwise), the collective is moved into the range that
    leaves room for them, and the yaw torque gets what is left."""

    def __init__(self, airframe: Airframe) -> None:
        self.inverse = np.linalg.inv(airframe.allocation)
        self.low = np.asarray(airframe.thrust_min_n, dtype=float)
        self.high = np.asarray(airframe.thrust_max_n, dtype=float)
        self.per_newton = self.inverse[:, 0]  # each rotor's share of a newton of collective (> 0)
        if np.any(self.per_newton <= 0.0):
            raise ValueError("every rotor must lift: the allocation gives a rotor no share of the collective")

    def collective_range(self, roll_pitch: FloatArray) -> tuple[float, float]:
        """The collectives for which rotor thrusts ``c F + roll_pitch`` stay within the limits."""
        c = self.per_newton
        return float(np.max((self.low - roll_pitch) / c)), float(np.min((self.high - roll_pitch) / c))

    def limit(self, wrench: FloatArray) -> FloatArray:
        force, tx, ty, tz = (float(v) for v in wrench)
        c = self.per_newton
        d = self.inverse[:, 1] * tx + self.inverse[:, 2] * ty
        # the largest scale s of the roll/pitch torque for which some collective fits every rotor:
        # (low_i - s d_i) / c_i <= (high_j - s d_j) / c_j for all i, j
        scale = 1.0
        for i in range(d.size):
            for j in range(d.size):
                coef = d[j] / c[j] - d[i] / c[i]
                room = self.high[j] / c[j] - self.low[i] / c[i]
                if coef > 0.0:
                    scale = min(scale, max(0.0, room / coef))
        d = d * scale
        low, high = self.collective_range(d)
        force = min(max(force, low), high)
        thrusts = c * force + d
        yaw = self.inverse[:, 3] * tz
        share = 1.0
        for k in range(yaw.size):
            if yaw[k] > 0.0:
                share = min(share, max(0.0, (self.high[k] - thrusts[k]) / yaw[k]))
            elif yaw[k] < 0.0:
                share = min(share, max(0.0, (self.low[k] - thrusts[k]) / yaw[k]))
        return np.array([force, tx * scale, ty * scale, tz * share])
