"""Ground truth of the car: the paper's unicycle (eq. 3) driven by a piecewise-constant program.

State ``[x, y, z, yaw, v]`` in the world frame (z up; the paper writes NED, but eq. 3 has no vertical
dynamics, so only the axis convention of z changes). Inputs: yaw rate u1 (rad/s), acceleration u2 (m/s^2).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from sim.transforms import FloatArray, wrap_angle

CAR_POS = slice(0, 3)
CAR_YAW = 3
CAR_SPEED = 4
CAR_DIM = 5


@dataclass(frozen=True)
class ProgramSegment:
    """Inputs held from the previous segment's end until ``until_s``."""

    until_s: float
    yaw_rate_rps: float
    accel_mps2: float


@dataclass(frozen=True)
class CarProgram:
    """Piecewise-constant inputs in time order; zero after the last segment."""

    segments: tuple[ProgramSegment, ...] = ()

    def __post_init__(self) -> None:
        ends = [s.until_s for s in self.segments]
        if any(b <= a for a, b in itertools.pairwise(ends)):
            raise ValueError("program segments must have strictly increasing until_s")

    def inputs_at(self, t: float) -> tuple[float, float]:
        """(yaw rate, acceleration) in force at time ``t`` (a segment covers [previous end, until_s))."""
        for seg in self.segments:
            if t < seg.until_s:
                return seg.yaw_rate_rps, seg.accel_mps2
        return 0.0, 0.0


def unicycle_step(state: FloatArray, yaw_rate: float, accel: float, dt: float) -> FloatArray:
    """Advance ``[x y z yaw v]`` by ``dt`` with constant inputs.

    Exact for constant speed (an arc, or a line when the yaw rate is 0); with acceleration the arc uses the
    mid-step speed, which is exact to third order in ``dt``. Speed is held at >= 0 (the car stops, it does
    not reverse).
    """
    x, y, z, yaw, v = state
    v_end = max(0.0, v + accel * dt)
    # average speed over the step, accounting for a stop inside it
    if accel < 0.0 and v + accel * dt < 0.0:
        t_stop = v / -accel
        distance = 0.5 * v * t_stop
    else:
        distance = 0.5 * (v + v_end) * dt
    dyaw = yaw_rate * dt
    if abs(dyaw) > 1e-9:
        chord = distance * math.sin(0.5 * dyaw) / (0.5 * dyaw)
    else:
        chord = distance
    mid = yaw + 0.5 * dyaw
    return np.array([x + chord * math.cos(mid), y + chord * math.sin(mid), z, yaw + dyaw, v_end])


class UnicycleCar:
    """The car's true state, integrated at the physics rate with process noise.

    Noise: w ~ N(0, q I) on ``[x y z yaw v]`` per control period, applied as N(0, q/n I) at each of the n
    physics steps of a control period. ``state`` keeps yaw continuous; ``pose`` reports it wrapped.
    """

    def __init__(
        self,
        start: FloatArray,
        program: CarProgram,
        process_noise: float,
        physics_dt: float,
        physics_per_control: int,
        rng: np.random.Generator,
    ) -> None:
        self._state = np.asarray(start, dtype=float).copy()
        if self._state.shape != (CAR_DIM,):
            raise ValueError("car start state must be [x y z yaw v]")
        self.program = program
        self._dt = physics_dt
        self._sigma = math.sqrt(process_noise / physics_per_control) if process_noise > 0 else 0.0
        self._rng = rng
        self.time = 0.0

    @property
    def state(self) -> FloatArray:
        return self._state.copy()

    @property
    def position(self) -> FloatArray:
        return self._state[CAR_POS].copy()

    @property
    def yaw(self) -> float:
        return wrap_angle(float(self._state[CAR_YAW]))

    @property
    def speed(self) -> float:
        return float(self._state[CAR_SPEED])

    @property
    def velocity(self) -> FloatArray:
        """True world velocity vector (m/s)."""
        yaw, v = self._state[CAR_YAW], self._state[CAR_SPEED]
        return np.array([v * math.cos(yaw), v * math.sin(yaw), 0.0])

    def advance(self) -> None:
        """One physics step."""
        yaw_rate, accel = self.program.inputs_at(self.time)
        self._state = unicycle_step(self._state, yaw_rate, accel, self._dt)
        if self._sigma > 0.0:
            self._state += self._rng.normal(0.0, self._sigma, CAR_DIM)
            self._state[CAR_SPEED] = max(0.0, self._state[CAR_SPEED])
        self.time += self._dt
