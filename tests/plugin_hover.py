"""A mission from outside quadtrack, in one file: hover over a fixed point, whatever the car does. Flown by
import path (``quad.mission: {kind: "plugin_hover:Hover", params: {point_m: [...], yaw_deg: ...}}``); it knows
nothing of quadtrack but the contract's ``MissionContext``, ``MissionInput``, ``MissionPlan`` and ``Reference``."""

from __future__ import annotations

import math

import numpy as np
from pydantic import BaseModel, ConfigDict

from quadtrack.contracts import MissionContext, MissionInput, MissionPlan, Phase, Reference


class HoverParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    point_m: tuple[float, float, float] = (0.0, 0.0, 1.5)
    yaw_deg: float = 0.0


class Hover:
    Params = HoverParams
    phase: Phase = "track"

    def __init__(self, context: MissionContext, params: HoverParams) -> None:
        steps = len(context.horizon_times)
        self._plan = MissionPlan(
            reference=Reference.hold(np.array(params.point_m), math.radians(params.yaw_deg), steps)
        )

    def step(self, now: MissionInput) -> MissionPlan:
        return self._plan
