"""What the missions that come down onto the car share (a landing's planner, ``control.landing``, and another's):
the planned descent to a contact height and the climb back, and the planner's common state (``MissionPlanner``).
Heights are of the quad's centre of mass above the car's origin, the frame of the tracking offset.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from quadtrack.contracts import Phase
from quadtrack.geometry import FloatArray


def descent(
    h0: float, contact_m: float, end_m: float, slow_from_m: float, speed_mps: float, final_mps: float, t: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Heights (and their rates) of a descent from ``h0`` at the times ``t`` from now: down at ``speed_mps`` to
    ``slow_from_m`` above the contact height, then at ``final_mps`` to the end height ``end_m``, held there (a
    landing's, and any mission's that comes down onto the car)."""
    slow = contact_m + slow_from_m
    t_fast = max(0.0, (h0 - slow) / speed_mps)
    fast = t <= t_fast
    heights = np.where(fast, h0 - speed_mps * t, min(h0, slow) - final_mps * (t - t_fast))
    heights = np.maximum(heights, end_m)
    rates = np.where(fast, -speed_mps, -final_mps)
    return heights, np.where(heights <= end_m, 0.0, rates)


def rise(h0: float, top_m: float, speed_mps: float, t: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Heights (and their rates) of a climb from ``h0`` at ``speed_mps`` to ``top_m`` at the times ``t`` from now,
    held there (an aborted descent's climb back, a lift)."""
    heights = np.minimum(top_m, h0 + speed_mps * t)
    return heights, np.where(heights < top_m, speed_mps, 0.0)


class DescentConfig(Protocol):
    """What a mission's descent is made of (``LandingConfig``, and another mission's config)."""

    @property
    def slow_from_m(self) -> float: ...
    @property
    def descent_speed_mps(self) -> float: ...
    @property
    def final_speed_mps(self) -> float: ...
    @property
    def probe_m(self) -> float: ...


class MissionPlanner:
    """What the planners of missions that come down onto the car share: the tracking and floor heights above the
    car's origin, the horizon's instants, the phase, the attempts, the planned height now and the descent to the
    contact height (``contact_height_m``: the feet on the pad, or what else meets the car's roof first) and
    ``probe_m`` below it."""

    def __init__(
        self, config: DescentConfig, contact_height_m: float, track_height_m: float, floor_height_m: float, dt: float,
        horizon: int,
    ) -> None:  # fmt: skip
        self._descent_config = config
        self._contact_m = contact_height_m
        self.track_height = track_height_m
        self.floor_height = floor_height_m  # the tracking floor above the car's origin
        self.dt = dt
        self._k: FloatArray = np.arange(1, horizon + 1, dtype=float) * dt
        self.phase: Phase = "track"
        self.attempts = 0
        self._height = track_height_m  # the planned height now
        self._aligned_since: float | None = None
        self._at_end_since: float | None = None
        self._open_since: float | None = None
        self._hold = False

    def _end_height(self) -> float:
        return self._contact_m - self._descent_config.probe_m

    def _descent(self, t_ahead: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Heights (and their rates) along the descent from the planned height now, ``t_ahead`` later (``descent``)."""
        c = self._descent_config
        h = self._height, self._contact_m, self._end_height(), c.slow_from_m
        return descent(*h, c.descent_speed_mps, c.final_speed_mps, t_ahead)
