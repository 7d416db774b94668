"""quadtrack's own world components as plugins: the car models and sensors its pyproject.toml registers
(``quadtrack plugins``), built as a third party's are, ``plugin(context, params)``.

The built-ins read their settings from their scenario sections (``car``, ``camera``, ``quad.sensing``) and take
no ``params``; the ``replay`` car (``quadtrack.components.replay``) takes its track's path.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from quadtrack.components.shim import Camera
from quadtrack.components.state import ExactStateSensor, StateSensor
from quadtrack.components.unicycle import UnicycleCar
from quadtrack.contracts import CarContext, FloatArray, SensedTruth, SensorContext, TraceColumn
from quadtrack.plugins import NoParams
from quadtrack.world.noise import LatencyQueue


def unicycle(context: CarContext, params: Any = None) -> UnicycleCar:
    """The paper's unicycle (eq. 3, ``quadtrack.components.unicycle``), driven by ``car.program`` or ``car.random``,
    with ``car.process_noise``; its random driver draws from the context's second stream."""
    car = context.scenario.car
    program = car.to_program(context.drive_s, context.control_dt, context.driver_rng)
    return UnicycleCar(
        car.start_state(),
        program,
        car.process_noise,
        context.physics_dt,
        context.physics_per_control,
        context.rng,
        car.limits(),
    )


def state(context: SensorContext, params: Any = None) -> StateSensor | ExactStateSensor:
    """The quad's own state measurement: ``quad.sensing`` (rate, latency, noise, drift), or without it the exact
    state at every control step (the paper's setting)."""
    sensing = context.scenario.quad.sensing
    return ExactStateSensor(context.control_dt) if sensing is None else StateSensor(sensing, context.rng)


def shim(context: SensorContext, params: Any = None) -> Camera:
    """The camera shim (``quadtrack.components.shim``): the car's pose at the camera rate with the ``camera`` section's
    noise, latency, dropouts, outliers and view cone."""
    return Camera(context.scenario.camera, context.scenario.rates_hz.to_config(), context.rng, context.marker_height_m)


def rendered(context: SensorContext, params: Any = None) -> Camera:
    """The rendered down camera (``quadtrack.components.rendered``): MuJoCo renders the picture, OpenCV finds the marker
    (the ``[vision]`` extra)."""
    from quadtrack.components.rendered import RenderedCamera

    if context.world is None:
        raise ValueError("the rendered camera needs the simulated world (SensorContext.world)")
    return RenderedCamera(context.scenario.camera, context.scenario.rates_hz.to_config(), context.rng, context.world)


@dataclass(frozen=True, eq=False)
class CarFix:
    """A coarse fix of the car's position: its capture time (s) and the world position (3,), its height the
    ground's."""

    t: float
    position_m: FloatArray


class CarFixParams(BaseModel):
    """The ``car_fix`` sensor's rate, noise and delay."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    rate_hz: float = Field(default=1.0, gt=0.0, le=100.0, description="fixes per second")
    noise_m: float = Field(default=2.0, ge=0.0, le=100.0, description="white noise per horizontal axis (m)")
    latency_s: float = Field(default=0.0, ge=0.0, le=5.0, description="delay of each fix (s)")


class CarFixSensor:
    """``car_fix``: the car's position as a tracker on it radios it (a GPS-like fix), at ``rate_hz`` with white
    horizontal noise of ``noise_m`` and ``latency_s`` late; what ``quad.acquire_prior`` can fly to before the
    camera's first frame. Its trace columns: ``fix_m`` (the newest fix delivered) and ``fresh``."""

    Params = CarFixParams
    columns = (
        TraceColumn("fix_m", (3,), "m", "the newest fix of the car's position delivered"),
        TraceColumn("fresh", (), "", "a fix was delivered at this step", bool),
    )

    def __init__(self, context: SensorContext, params: CarFixParams | None = None) -> None:
        p = params or CarFixParams()
        self._period, self._noise, self._rng = 1.0 / p.rate_hz, p.noise_m, context.rng
        self._next = 0.0
        self._queue: LatencyQueue[CarFix] = LatencyQueue(lambda fix: fix.t + p.latency_s)
        self._last: CarFix | None = None
        self._fresh = False

    @property
    def next_sample_s(self) -> float:
        return self._next

    def sample(self, truth: SensedTruth) -> None:
        position = np.array(truth.car_position, dtype=float)
        position[0:2] += self._noise * self._rng.standard_normal(2)
        self._queue.push(CarFix(truth.t, position))
        self._next += self._period

    def read(self, t: float) -> CarFix | None:
        fix = self._queue.newest(t)
        self._fresh = fix is not None
        self._last = fix or self._last
        return fix

    def row(self) -> dict[str, object]:
        return {"fix_m": None if self._last is None else self._last.position_m, "fresh": self._fresh}


unicycle.Params = NoParams  # type: ignore[attr-defined]
state.Params = NoParams  # type: ignore[attr-defined]
shim.Params = NoParams  # type: ignore[attr-defined]
rendered.Params = NoParams  # type: ignore[attr-defined]
