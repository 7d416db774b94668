"""Ground truth of the car: the paper's unicycle (eq. 3) driven by a piecewise-constant program, written by
hand or drawn by a random driver.

State ``[x, y, z, yaw, v]`` in the world frame (z up; the paper writes NED, but eq. 3 has no vertical
dynamics, so only the axis convention of z changes). The ground is flat: z is the start's (0) for ever, and the
process noise of eq. 3 drives x, y, yaw and v only. Inputs: yaw rate u1 (rad/s), acceleration u2 (m/s^2).

The truth integrates eq. 3 exactly with its own code (``truth_motion``), never the estimator's motion models, so
that an error in either shows in the benchmark; it shares only the ``CarLimits`` record (``quadtrack.contracts``:
the limits' numbers, which the estimator is told too), not their rule nor the integrator.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field
from typing import Annotated, Any

import numpy as np
from pydantic import Field, field_validator, model_validator

from quadtrack.contracts import UNLIMITED, CarLimits
from quadtrack.geometry import FloatArray, wrap_angle
from quadtrack.section import Finite, Positive, Section
from quadtrack.settings import Setting
from quadtrack.world.car_motion import drive_inputs, eq3_step
from quadtrack.world.noise import GaussMarkov

CAR_POS = slice(0, 3)
CAR_YAW = 3
CAR_SPEED = 4
CAR_DIM = 5
NOISY = (0, 1, CAR_YAW, CAR_SPEED)  # the components eq. 3's process noise drives: x, y, yaw, v (never z)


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
    _ends: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for i in range(1, len(self.segments)):
            end, previous = self.segments[i].until_s, self.segments[i - 1].until_s
            if end <= previous:
                raise ValueError(
                    f"until_s must increase: step {i} ends at {end} s, not after step {i - 1} ({previous} s)"
                )
        object.__setattr__(self, "_ends", tuple(s.until_s for s in self.segments))

    def inputs_at(self, t: float) -> tuple[float, float]:
        """(yaw rate, acceleration) in force at time ``t`` (a segment covers [previous end, until_s))."""
        i = bisect.bisect_right(self._ends, t)
        if i == len(self.segments):
            return 0.0, 0.0
        seg = self.segments[i]
        return seg.yaw_rate_rps, seg.accel_mps2


MAX_SPEED_MPS = 60.0


class CarStart(Section):
    x_m: Annotated[Finite, Setting("m", "car start position, x")] = 0.0
    y_m: Annotated[Finite, Setting("m", "car start position, y")] = 0.0
    yaw_deg: Annotated[Finite, Setting("deg", "car start heading")] = 0.0
    speed_mps: Annotated[float, Field(ge=0.0, le=MAX_SPEED_MPS), Setting("m/s", "car start speed (0 to 60)")] = 0.0


class ProgramStep(Section):
    """Inputs held until ``until_s`` (from the previous step's end)."""

    until_s: Annotated[Positive, Setting("s", "end of the step (strictly increasing); required")]
    yaw_rate_dps: Annotated[float, Field(ge=-720.0, le=720.0), Setting("deg/s", "yaw rate u1")] = 0.0
    accel_mps2: Annotated[
        float,
        Field(ge=-20.0, le=20.0),
        Setting("m/s^2", "acceleration u2 (speed is held at >= 0)"),
    ] = 0.0


class RandomDriver(Section):
    """A random drive: yaw rate u1 and acceleration u2 are independent Ornstein-Uhlenbeck processes with the
    given stationary standard deviations and correlation time, drawn from the run's seed. The car holds its
    speed in [0, ``max_speed_mps``] (at 0 it waits until u2 > 0) and its lateral acceleration at most
    ``max_lateral_accel_mps2`` (everyday driving stays under 0.4 g; a car's tyres hold about 0.8 g)."""

    yaw_rate_sd_dps: Annotated[
        float,
        Field(ge=0.0, le=180.0),
        Setting("deg/s", "stationary standard deviation of the yaw rate u1"),
    ] = 15.0
    accel_sd_mps2: Annotated[
        float,
        Field(ge=0.0, le=10.0),
        Setting("m/s^2", "stationary standard deviation of the acceleration u2"),
    ] = 1.0
    correlation_s: Annotated[float, Field(gt=0.0, le=600.0), Setting("s", "correlation time of both")] = 2.0
    max_speed_mps: Annotated[
        float,
        Field(gt=0.0, le=MAX_SPEED_MPS),
        Setting("m/s", "speed held in [0, max]; at 0 the car waits until u2 > 0"),
    ] = 15.0
    max_lateral_accel_mps2: Annotated[
        float,
        Field(gt=0.0, le=30.0),
        Setting("m/s^2", "lateral acceleration v |u1| at most this (everyday driving stays under 0.4 g)"),
    ] = 4.0

    def limits(self) -> CarLimits:
        return CarLimits(self.max_speed_mps, self.max_lateral_accel_mps2)

    def draw(self, duration_s: float, dt: float, rng: np.random.Generator) -> CarProgram:
        """Inputs held for ``dt`` each, for ``duration_s`` (exact discretization of the OU processes)."""
        n = math.ceil(duration_s / dt) + 1
        process = GaussMarkov(np.array([math.radians(self.yaw_rate_sd_dps), self.accel_sd_mps2]), 2, rng)
        a = math.exp(-dt / self.correlation_s)
        u = np.empty((n, 2))
        u[0] = process.value  # from the stationary distribution
        for k in range(1, n):
            u[k] = process.step(a)
        return CarProgram(tuple(ProgramSegment((k + 1) * dt, float(u[k, 0]), float(u[k, 1])) for k in range(n)))


UNICYCLE = "unicycle"


class CarConfig(Section):
    """The car model (``kind``, a plugin of ``quadtrack.cars``, with its ``params``), its start, and the built-in
    unicycle's inputs (eq. 3's u1, u2: a hand-written piecewise-constant ``program``, or a ``random`` driver) and
    process noise q (the scenario's ``car`` section)."""

    kind: Annotated[
        str,
        Field(min_length=1, max_length=200),
        Setting(
            "",
            "the car model: a registered name (`quadtrack plugins`; built-in: `unicycle`, eq. 3 driven by "
            "`car.program` or `car.random`; `replay`, a recorded track, `params.path`) or an import path "
            "`module:Class`",
        ),
    ] = UNICYCLE
    params: Annotated[
        dict[str, Any],
        Setting("", "the car model's own parameters, as its `Params` model declares them (the unicycle takes none)"),
    ] = Field(default_factory=dict)
    start: CarStart = CarStart()
    program: Annotated[
        tuple[ProgramStep, ...],
        Setting("", "piecewise-constant inputs of eq. 3 in time order; zero after the last"),
    ] = ()
    random: Annotated[
        RandomDriver | None,
        Setting(
            "",
            "a random driver instead of `car.program` (give one or the other): u1 and u2 are Ornstein-Uhlenbeck "
            "processes drawn from the run's seed, so each trial is a different drive",
        ),
    ] = None
    process_noise: Annotated[
        float,
        Field(ge=0.0, le=1.0),
        Setting("SI^2", "Q = q I on `[x y yaw v]` per control period (flat ground: z stays 0)"),
    ] = 1.0e-6

    @field_validator("program")
    @classmethod
    def _valid_program(cls, program: tuple[ProgramStep, ...]) -> tuple[ProgramStep, ...]:
        _program(program)  # CarProgram holds the rule (a ValueError names the step)
        return program

    @model_validator(mode="after")
    def _one_source(self) -> CarConfig:
        if self.random is not None and self.program:
            raise ValueError("give car.program or car.random, not both")
        if self.kind != UNICYCLE and (self.random is not None or self.program):
            given = "car.random" if self.random is not None else "car.program"
            raise ValueError(
                f"{given} drives the unicycle; the {self.kind!r} car model takes its motion from car.params"
            )
        return self

    def to_program(self, duration_s: float, dt: float, rng: np.random.Generator) -> CarProgram:
        """The inputs of the run: the written program, or a drive drawn from ``rng`` in steps of ``dt``."""
        if self.random is not None:
            return self.random.draw(duration_s, dt, rng)
        return _program(self.program)

    def limits(self) -> CarLimits:
        return self.random.limits() if self.random is not None else UNLIMITED

    def start_state(self) -> FloatArray:
        """``[x y z yaw v]`` at t = 0."""
        s = self.start
        return np.array([s.x_m, s.y_m, 0.0, math.radians(s.yaw_deg), s.speed_mps])


def _program(steps: tuple[ProgramStep, ...]) -> CarProgram:
    return CarProgram(tuple(ProgramSegment(s.until_s, math.radians(s.yaw_rate_dps), s.accel_mps2) for s in steps))


def unicycle_step(state: FloatArray, yaw_rate: float, accel: float, dt: float) -> FloatArray:
    """Advance ``[x y z yaw v]`` by ``dt`` with constant inputs (the truth's exact ``eq3_step``)."""
    x, y, z, yaw, v = (float(c) for c in state)
    x, y, yaw, v = eq3_step(x, y, yaw, v, yaw_rate, accel, dt)
    return np.array([x, y, z, yaw, v], dtype=float)


class UnicycleCar:
    """The car's true state, integrated at the physics rate with process noise.

    Noise: w ~ N(0, q I) on ``[x y yaw v]`` per control period, applied as N(0, q/n I) at each of the n
    physics steps of a control period; z keeps its start (the ground is flat). ``state`` keeps yaw continuous;
    ``pose`` reports it wrapped.
    """

    def __init__(
        self,
        start: FloatArray,
        program: CarProgram,
        process_noise: float,
        physics_dt: float,
        physics_per_control: int,
        rng: np.random.Generator,
        limits: CarLimits = UNLIMITED,
    ) -> None:
        start = np.asarray(start, dtype=float)
        if start.shape != (CAR_DIM,):
            raise ValueError("car start state must be [x y z yaw v]")
        self._x, self._y, self._z, self._yaw, self._v = (float(c) for c in start)
        self.program = program
        self.limits = limits
        self._limited = limits != UNLIMITED
        self._dt = physics_dt
        self._n = physics_per_control
        self._sigma = math.sqrt(process_noise / physics_per_control) if process_noise > 0 else 0.0
        self._rng = rng
        self._noise = np.zeros((0, len(NOISY)))  # the current period's noise on x, y, yaw, v, a row per physics step
        self._noise_rows: list[list[float]] = []
        self._k = 0
        self._steps = 0
        self.time = 0.0

    @property
    def state(self) -> FloatArray:
        """``[x y z yaw v]`` with yaw continuous (not wrapped)."""
        return np.array([self._x, self._y, self._z, self._yaw, self._v])

    @property
    def position(self) -> FloatArray:
        return np.array([self._x, self._y, self._z])

    @property
    def yaw(self) -> float:
        return wrap_angle(self._yaw)

    @property
    def speed(self) -> float:
        return self._v

    @property
    def velocity(self) -> FloatArray:
        """True world velocity vector (m/s)."""
        return np.array([self._v * math.cos(self._yaw), self._v * math.sin(self._yaw), 0.0])

    @property
    def yaw_rate(self) -> float:
        """The yaw rate it drives with now (its program's, held to its limits)."""
        yaw_rate, accel = self.program.inputs_at(self._steps * self._dt)
        if self._limited:
            yaw_rate, accel = drive_inputs(
                self._v, yaw_rate, accel, self.limits.max_speed_mps, self.limits.max_lateral_accel_mps2
            )
        return yaw_rate

    def pose(self) -> tuple[float, float, float, float]:
        """(x, y, z, yaw) as floats (yaw continuous), for placing the car's body."""
        return self._x, self._y, self._z, self._yaw

    def inputs_at(self, t: float) -> tuple[float, float]:
        """Its program's (yaw rate, acceleration) at ``t`` (eq. 3's u1, u2)."""
        return self.program.inputs_at(t)

    def advance(self, steps: int = 1) -> None:
        """``steps`` physics steps (the plant advances a control period in one call)."""
        x, y, yaw, v = self._x, self._y, self._yaw, self._v
        dt, n_done, limited, limits, program = self._dt, self._steps, self._limited, self.limits, self.program
        v_max = limits.max_speed_mps if limited else math.inf
        lateral = limits.max_lateral_accel_mps2
        for _ in range(steps):
            yaw_rate, accel = program.inputs_at(n_done * dt)
            if limited:
                yaw_rate, accel = drive_inputs(v, yaw_rate, accel, v_max, lateral)
            x, y, yaw, v = eq3_step(x, y, yaw, v, yaw_rate, accel, dt, v_max)
            if self._sigma > 0.0:
                if self._k >= len(self._noise):  # one draw per control period, a row per physics step
                    self._noise = self._rng.normal(0.0, self._sigma, (self._n, len(NOISY)))
                    self._noise_rows = self._noise.tolist()
                    self._k = 0
                w = self._noise_rows[self._k]
                self._k += 1
                x, y, yaw, v = x + w[0], y + w[1], yaw + w[2], min(v_max, max(0.0, v + w[3]))
            n_done += 1
        self._x, self._y, self._yaw, self._v = x, y, yaw, v
        self._steps = n_done
        self.time = n_done * dt
