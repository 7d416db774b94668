"""The search for a car not seen yet: an expanding square at a climbed height, centred on where the quad started.

A camera with a field of view (a rendered one, a shim with a view cone) may start with the car outside its picture.
Then, once no frame has come for the autopilot's ``lost_after_s``, the reference climbs at ``climb_rate_mps`` by
``climb_m`` above the start (a wider view) and runs along an expanding square at ``speed_mps``: legs of one, one,
two, two, three, three ... spacings, the first along the start heading, each turning left. The spacing is a share
(``OVERLAP``) of the picture's narrower width on the ground at the climbed height, so that the strips the camera
sweeps overlap. The pattern knows nothing of the car but the height of its fiducial (its roof).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from quadtrack.contracts import FloatArray, Reference

OVERLAP = 0.75  # the legs' spacing: this share of the picture's narrower width on the ground at the search height


@dataclass(frozen=True)
class SearchPattern:
    """An expanding square from ``start`` (3,) at heading ``yaw`` (rad), begun at time ``t0``: the reference's
    horizontal point moves at ``speed_mps`` along legs ``spacing_m`` apart, its height climbs at
    ``climb_rate_mps`` by ``climb_m``."""

    start: FloatArray
    yaw: float
    t0: float
    spacing_m: float
    climb_m: float
    climb_rate_mps: float
    speed_mps: float

    @classmethod
    def of_camera(
        cls,
        start: FloatArray,
        yaw: float,
        t0: float,
        fov_deg: tuple[float, float],
        camera_below_m: float,
        fiducial_m: float,
        climb_m: float,
        climb_rate_mps: float,
        speed_mps: float,
    ) -> SearchPattern:
        """The pattern of a camera of full field of view ``fov_deg`` (horizontal, vertical), mounted
        ``camera_below_m`` below the quad's centre, looking for a fiducial ``fiducial_m`` above the ground."""
        height = max(float(start[2]) + climb_m - camera_below_m - fiducial_m, 0.1)
        half = math.radians(min(fov_deg)) / 2.0
        spacing = 2.0 * OVERLAP * height * math.tan(half)
        return cls(np.array(start, dtype=float), yaw, t0, spacing, climb_m, climb_rate_mps, speed_mps)

    def points(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Positions (P, 3) and velocities (P, 3) of the reference at times ``t`` (P,)."""
        elapsed = np.maximum(np.asarray(t, dtype=float) - self.t0, 0.0)
        s = self.speed_mps * elapsed
        positions = np.tile(self.start, (elapsed.size, 1))
        velocities = np.zeros((elapsed.size, 3))
        corner = np.zeros(2)
        done = 0.0
        leg = 0
        todo = np.ones(elapsed.size, dtype=bool)
        while todo.any():
            length = self.spacing_m * (leg // 2 + 1)
            heading = self.yaw + leg * math.pi / 2.0
            direction = np.array([math.cos(heading), math.sin(heading)])
            here = todo & (s <= done + length)
            positions[here, 0:2] += corner + np.outer(s[here] - done, direction)
            velocities[here, 0:2] = self.speed_mps * direction
            todo &= ~here
            corner = corner + length * direction
            done += length
            leg += 1
        rise = self.climb_rate_mps * elapsed
        climbing = rise < self.climb_m
        positions[:, 2] += np.minimum(rise, self.climb_m)
        velocities[climbing, 2] = self.climb_rate_mps
        return positions, velocities

    def climbed(self, t: float) -> float:
        """How far above the start the reference is at time ``t``."""
        return min(self.climb_rate_mps * max(t - self.t0, 0.0), self.climb_m)

    def reference(self, t: float, horizon_times: FloatArray) -> Reference:
        """The reference over the horizon from ``t`` (``horizon_times`` ahead of it): the pattern's points, the
        start heading, no floor and nothing to keep in view."""
        positions, velocities = self.points(t + horizon_times)
        steps = horizon_times.size
        return Reference(positions, velocities, np.full(steps, self.yaw), np.full(steps, -np.inf))
