"""quadtrack's own missions behind the ``quadtrack.contracts.Mission`` seam: ``track`` (the offset throughout),
``land`` (``control.landing``) and ``grasp`` (``control.grasp``). The autopilot asks its mission once per control
step and knows nothing of which it is; a third party's mission is asked the same way.
"""

from __future__ import annotations

import math

import numpy as np

from quadtrack.contracts import ATT, POS, VEL, MissionInput, MissionPlan, Phase
from quadtrack.control.grasp import GraspPlanner
from quadtrack.control.landing import LandingPlanner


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
