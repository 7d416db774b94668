"""The kinematic bicycle model (Rajamani, *Vehicle Dynamics and Control*, 2nd ed., sec. 2.2), referenced at the
rear axle, as a car model for quadtrack (``quadtrack.contracts.CarModel``):

    x' = v cos(psi),  y' = v sin(psi),  psi' = v tan(delta) / L,  v' = a,
    delta' = clip((delta_cmd - delta) / dt, -rate_max, rate_max),  |delta| <= delta_max

A program of steps holds a commanded steering angle and an acceleration until each step's end; the wheel turns
towards the command at most ``max_steer_rate_dps`` and never past ``max_steer_deg``, so the car's yaw rate has
no step, unlike the unicycle's. Its start (position, heading, speed) is the scenario's ``car.start``. Written
against ``quadtrack.contracts`` alone.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

from quadtrack.contracts import CarContext


class SteerStep(BaseModel):
    """A commanded steering angle and an acceleration, held until ``until_s``."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    until_s: float = Field(gt=0)
    steer_deg: float = Field(default=0.0, ge=-90, le=90)
    accel_mps2: float = Field(default=0.0, ge=-15, le=15)


class BicycleParams(BaseModel):
    """The bicycle's geometry, its steering's limits and its program."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    wheelbase_m: float = Field(default=2.7, gt=0, le=10)
    max_steer_deg: float = Field(default=35.0, gt=0, le=80)
    max_steer_rate_dps: float = Field(default=60.0, gt=0, le=1000)
    max_speed_mps: float = Field(default=40.0, gt=0, le=60)
    program: tuple[SteerStep, ...] = ()

    @field_validator("program")
    @classmethod
    def _in_order(cls, program: tuple[SteerStep, ...]) -> tuple[SteerStep, ...]:
        for i in range(1, len(program)):
            if program[i].until_s <= program[i - 1].until_s:
                raise ValueError(f"until_s must increase: step {i} ends at {program[i].until_s} s")
        return program


class BicycleCar:
    """A kinematic bicycle advanced at the physics rate (midpoint rule), its steering rate- and angle-limited."""

    Params = BicycleParams

    def __init__(self, context: CarContext, params: BicycleParams | None = None) -> None:
        p = params or BicycleParams()
        start = context.scenario.car.start
        self._x, self._y, self._psi = float(start.x_m), float(start.y_m), math.radians(start.yaw_deg)
        self._v = float(start.speed_mps)
        self._delta = 0.0
        self._p = p
        self._ends = [s.until_s for s in p.program]
        self._max = math.radians(p.max_steer_deg)
        self._rate = math.radians(p.max_steer_rate_dps)
        self._dt = context.physics_dt
        self._steps = 0

    def _command(self, t: float) -> tuple[float, float]:
        """(steering angle, acceleration) commanded at ``t`` (zero after the program)."""
        for end, step in zip(self._ends, self._p.program, strict=True):
            if t < end:
                return math.radians(step.steer_deg), step.accel_mps2
        return 0.0, 0.0

    @property
    def time(self) -> float:
        return self._steps * self._dt

    @property
    def position(self) -> np.ndarray:
        return np.array([self._x, self._y, 0.0])

    @property
    def velocity(self) -> np.ndarray:
        return np.array([self._v * math.cos(self._psi), self._v * math.sin(self._psi), 0.0])

    @property
    def yaw(self) -> float:
        return (self._psi + math.pi) % (2.0 * math.pi) - math.pi

    @property
    def speed(self) -> float:
        return self._v

    @property
    def steering(self) -> float:
        """The front wheel's angle now (rad)."""
        return self._delta

    @property
    def yaw_rate(self) -> float:
        return self._v * math.tan(self._delta) / self._p.wheelbase_m

    def pose(self) -> tuple[float, float, float, float]:
        return self._x, self._y, 0.0, self._psi

    def advance(self, steps: int = 1) -> None:
        dt, L = self._dt, self._p.wheelbase_m
        for _ in range(steps):
            steer, accel = self._command(self.time)
            turn = max(-self._rate * dt, min(self._rate * dt, steer - self._delta))
            delta = max(-self._max, min(self._max, self._delta + turn))
            v = max(0.0, min(self._p.max_speed_mps, self._v + accel * dt))
            v_mid, delta_mid = 0.5 * (self._v + v), 0.5 * (self._delta + delta)
            psi_mid = self._psi + 0.5 * dt * v_mid * math.tan(delta_mid) / L
            self._x += dt * v_mid * math.cos(psi_mid)
            self._y += dt * v_mid * math.sin(psi_mid)
            self._psi += dt * v_mid * math.tan(delta_mid) / L
            self._v, self._delta = v, delta
            self._steps += 1

    def inputs_at(self, t: float) -> tuple[float, float]:
        """The yaw rate its commanded steering would give at today's speed, and its commanded acceleration: the
        best statement of its inputs ahead (the wheel's lag is not predicted)."""
        steer, accel = self._command(t)
        steer = max(-self._max, min(self._max, steer))
        return self._v * math.tan(steer) / self._p.wheelbase_m, accel
