"""quadtrack's own missions behind the ``quadtrack.contracts.Mission`` seam: ``track`` (the offset throughout),
``land`` (``control.landing``) and ``grasp`` (``control.grasp``). The autopilot asks its mission once per control
step and knows nothing of which it is; a third party's mission is asked the same way.

What the scenario's ``quad.mission`` section says of them is stated here too (``SECTION_DOC``, ``KIND_MEANING``,
``MissionStart``), and the missions built from the context alone (``FROM_CONTEXT``: the grasp, whose config is the
payload's and the gripper's, which ``quadtrack.builtins`` registers as plugins).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Annotated

import numpy as np

from quadtrack.contracts import ATT, POS, VEL, Mission, MissionContext, MissionInput, MissionPlan, Phase
from quadtrack.control.grasp import GraspConfig, GraspPlanner
from quadtrack.control.landing import LandingPlanner
from quadtrack.settings import MAX_DURATION_S, Setting

SECTION_DOC = (  # the scenario's ``quad.mission`` section, as its schema describes it
    "What the flight is for: ``track`` the car throughout, ``land`` on it from ``start_s`` on, or ``grasp`` the\n"
    "payload on its roof (``car.payload``) then and fly on with it."
)
KIND_MEANING = (
    "the mission, a plugin of `quadtrack.missions`: `track` the car for the whole run, `land` on its roof, "
    "`grasp` the `car.payload` off it, or another's registered name or import path `module:Class`"
)


@dataclass(frozen=True)
class MissionStart:
    """When a mission with phases of its own (a landing, a grasp) begins: the scenario's ``quad.mission.start_s``."""

    start_s: Annotated[
        float,
        Setting("s", "the mission (a landing, a grasp) begins then (tracking until then)", ge=0, le=MAX_DURATION_S),
    ] = 8.0


class TrackMission:
    """Track the car at the offset for the whole flight."""

    phase: Phase = "track"

    def step(self, now: MissionInput) -> MissionPlan | None:
        return None


def _relative_speed(now: MissionInput) -> float:
    """The quad's horizontal speed relative to the car's estimate."""
    assert now.car is not None
    return float(np.hypot(*(now.state[VEL][0:2] - now.car.velocity[0:2])))


class LandMission:
    """Land on the car's roof pad (``LandingPlanner``); planned once the car is estimated."""

    def __init__(self, planner: LandingPlanner) -> None:
        self.planner = planner

    @property
    def phase(self) -> Phase:
        return self.planner.phase

    def step(self, now: MissionInput) -> MissionPlan | None:
        if now.car is None:  # before the first frame: holding
            return None
        x = now.state
        tilt = math.acos(max(-1.0, min(1.0, math.cos(float(x[ATT][0])) * math.cos(float(x[ATT][1])))))
        plan = self.planner.step(
            now.t,
            x[POS],
            now.car.position,
            now.frame_age_s,
            now.observation.gear_contact,
            tilt,
            _relative_speed(now),
        )
        return MissionPlan(
            plan.phase, plan.heights, plan.rates, plan.floors, centred=plan.phase != "track", idle=plan.idle
        )


class GraspMission:
    """Pick the payload off the car's roof and fly on with it (``GraspPlanner``); planned once the car is
    estimated."""

    def __init__(self, planner: GraspPlanner) -> None:
        self.planner = planner

    @property
    def phase(self) -> Phase:
        return self.planner.phase

    def step(self, now: MissionInput) -> MissionPlan | None:
        if now.car is None:
            return None
        obs = now.observation
        plan = self.planner.step(
            now.t,
            now.state[POS],
            now.car.position,
            now.frame_age_s,
            obs.gear_contact,
            obs.gripper_contact,
            _relative_speed(now),
        )
        return MissionPlan(plan.phase, plan.heights, plan.rates, plan.floors, centred=plan.centred, grip=plan.grip)


def grasp(context: MissionContext, track_height_m: float, floor_height_m: float) -> Mission:
    """Pick ``car.payload`` off the car's roof from ``quad.mission.start_s`` on and fly on with it
    (``quadtrack.control.grasp``): the payload's height from the scenario, the car's roof and the gripper's place
    from the context's mounting; tracking at ``track_height_m`` above the car, its floor ``floor_height_m``."""
    s, m = context.scenario, context.mounting
    if m is None or not math.isfinite(m.gripper_below_m):
        raise ValueError("a grasp needs the context's mounting with a gripper (the car's roof, the gripper's face)")
    config = GraspConfig(
        start_s=s.quad.mission.start_s,
        pad_height_m=m.car_roof_m,
        object_height_m=s.car.payload.size_m,
        gripper_below_m=m.gripper_below_m,
    )
    planner = GraspPlanner(config, track_height_m, floor_height_m, context.control_dt, context.horizon_times.size)
    return GraspMission(planner)


# the missions built from their context (and the tracking heights the autopilot's config states), by kind
FROM_CONTEXT: dict[str, Callable[[MissionContext, float, float], Mission]] = {"grasp": grasp}
