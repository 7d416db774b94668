"""The learned policy as a ``quadtrack.contracts.Controller``: ``controller.kind: ppo``.

Each control step it takes the point to track now from the autopilot's reference (``Reference.now``: the car's
predicted position plus the tracking offset, its velocity and heading), forms the policy's observation
(``quadtrack_ppo.policy.features``) from it and the state measurement, runs the network (numpy) and turns its
``ctbr`` action into a body wrench as ``quadtrack/Track-v0`` does (the collective over the rotors' summed range, the
body rates through ``quadtrack.control.body_rates.ctbr_wrench``). It solves no problem and keeps no state.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from quadtrack.contracts import (
    ATT,
    POS,
    RATE,
    VEL,
    Command,
    ControllerReport,
    FlightState,
    FloatArray,
    PartContext,
    Reference,
)
from quadtrack.control.body_rates import ctbr_wrench

from .policy import MAX_RATES_RPS, WEIGHTS, Policy, features


class PPOParams(BaseModel):
    """The ``ppo`` controller's settings."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    weights: str | None = Field(
        default=None, description="a weights file (.npz) to fly instead of the committed one (train.py --out)"
    )


class PPOController:
    """Flies the policy of ``weights.npz`` (or ``weights``) on the autopilot's reference."""

    Params = PPOParams

    def __init__(self, context: PartContext, params: PPOParams | None = None) -> None:
        self.params = p = params if params is not None else PPOParams()
        self.policy = Policy.load(WEIGHTS if p.weights is None else Path(p.weights))
        af = context.airframe
        self.inertia = np.asarray(af.inertia_kgm2, dtype=float)
        self.lo, self.hi = float(np.sum(af.thrust_min_n)), float(np.sum(af.thrust_max_n))
        self.max_rates = np.asarray(MAX_RATES_RPS, dtype=float)
        self._times = np.array([context.control_dt, 2.0 * context.control_dt])

    @property
    def horizon_times(self) -> FloatArray:
        return self._times

    def reset(self) -> None:
        return None

    def _target(self, reference: Reference) -> tuple[FloatArray, FloatArray, float]:
        now = reference.now
        if now is not None:
            return now.position, now.velocity, float(now.yaw)
        t0, t1 = float(self._times[0]), float(self._times[1])  # extrapolated back from the first two instants
        v0 = reference.velocities[0]
        accel = (reference.velocities[1] - v0) / (t1 - t0)
        velocity = v0 - accel * t0
        position = reference.positions[0] - 0.5 * (v0 + velocity) * t0
        yaw_rate = float(reference.yaw[1] - reference.yaw[0]) / (t1 - t0)
        return position, velocity, float(reference.yaw[0]) - yaw_rate * t0

    def control(
        self, state: FlightState, reference: Reference, disturbance: FloatArray | None = None
    ) -> tuple[Command, ControllerReport]:
        x = state.x
        position, velocity, yaw = self._target(reference)
        obs = features(x[POS], x[VEL], x[ATT], x[RATE], position, velocity, np.asarray(yaw))
        action = self.policy(obs)
        collective = self.lo + 0.5 * (float(action[0]) + 1.0) * (self.hi - self.lo)
        rates = np.clip(action[1:4], -self.max_rates, self.max_rates)
        wrench = ctbr_wrench(collective, rates, x[RATE], self.inertia)
        return Command.wrench(wrench), ControllerReport(status="policy", optimizes=False)


__all__ = ["PPOController", "PPOParams"]
