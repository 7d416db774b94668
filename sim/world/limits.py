"""When a run ends early, judged on the truth, never by the autopilot: the quad is lost (``diverged``: flipped, on
the ground, a non-finite state), or it fell too far behind its target to be tracking it (the metrics' status
``not_tracking``: a task the airframe cannot do, such as a car faster than it can fly, ends with the quad behind,
never as a crash)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Annotated, Literal

import numpy as np

from quadtrack.geometry import FloatArray, tilt_cos
from quadtrack.settings import Setting

if TYPE_CHECKING:
    from quadtrack.world.plant import Truth


@dataclass(frozen=True)
class Violation:
    """Why a run ends early: ``lost`` (the quad flipped, hit the ground, or its state is not finite) or ``behind``
    (it is farther than the limit from its target), and the reason in words."""

    kind: Literal["lost", "behind"]
    reason: str


@dataclass(frozen=True)
class Limits:
    """The quad is lost when tilted past ``max_tilt_deg`` or below ``min_altitude_m``; it is behind when farther
    than ``max_distance_m`` from its target (the true car position plus the offset)."""

    max_tilt_deg: Annotated[float, Setting("deg", "beyond it the run is `diverged` (flipped)", gt=0, le=180)] = 80.0
    min_altitude_m: Annotated[float, Setting("m", "below it the run is `diverged` (hit the ground)")] = 0.05
    max_distance_m: Annotated[
        float, Setting("m", "farther from the target the run ends `not_tracking` (it fell behind)", gt=0)
    ] = 50.0
    _cos_max_tilt: float = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_cos_max_tilt", math.cos(math.radians(self.max_tilt_deg)))

    def violated(self, truth: Truth, target: FloatArray, unstable: bool) -> Violation | None:
        """Why the run ends now, or ``None``."""
        position, quat = truth.quad.position_m, truth.quad.quat_wxyz
        if not math.isfinite(float(position.sum()) + float(quat.sum())):
            return Violation("lost", "non-finite quad state")
        if unstable:
            return Violation("lost", "non-finite quad state: MuJoCo met NaN/Inf and reset the simulation")
        cos_tilt = tilt_cos(quat)
        if cos_tilt < self._cos_max_tilt:
            return Violation("lost", f"flipped: tilt {math.degrees(math.acos(max(-1.0, min(1.0, cos_tilt)))):.0f} deg")
        if position[2] < self.min_altitude_m:
            return Violation("lost", f"hit the ground: altitude {position[2]:.2f} m")
        distance = float(np.linalg.norm(position - target))
        if distance > self.max_distance_m:
            return Violation("behind", f"fell behind: {distance:.1f} m from the target")
        return None
