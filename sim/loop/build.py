"""Build the parts of a run from a ``Scenario``: the one place that knows both the scenario and the parts."""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, TypeVar

import mujoco
import numpy as np

from quadtrack import plugins
from quadtrack.components.shim import Camera
from quadtrack.contracts import (
    Airframe,
    Autopilot,
    CarContext,
    CarEstimator,
    CarModel,
    Controller,
    Mounting,
    PartContext,
    Predictor,
    Sensor,
    SensorContext,
    StateMeasurement,
)
from quadtrack.control.allocation import Allocator
from quadtrack.geometry import yaw_to_quat
from quadtrack.loop.closed_loop import LoopConfig, Outcome, Recorder, Trace, run
from quadtrack.scenario import Scenario
from quadtrack.world.aero import Air
from quadtrack.world.plant import Plant
from quadtrack.world.scene import (
    AirframeChanges,
    SceneDescription,
    World,
    camera_fov_deg,
    car_marker,
    describe,
    load_model,
    read_airframe,
)

# A random drive is drawn this far past the run's end, so that a predictor given the car's future inputs
# (estimator.inputs: known) has them over its whole horizon at the last step.
HORIZON_MARGIN_S = 10.0


@dataclass(eq=False)
class Parts:
    """What a run wires together: the plant (truth and sensors), the autopilot (what flies the quad), the
    loop's own settings, and what produced the autopilot (``algorithm``: the metrics' record of it)."""

    plant: Plant
    autopilot: Autopilot
    config: LoopConfig
    algorithm: dict[str, Any]

    def run(self, recorder: Recorder | None = None) -> tuple[Trace, Outcome]:
        """The closed loop on these parts (``quadtrack.loop.closed_loop.run``)."""
        return run(self.plant, self.autopilot, self.config, recorder)


T = TypeVar("T")
PartFactory = Callable[[PartContext], T]  # builds a part from the context


def _given_spec(role: plugins.Role, factory: Callable[..., Any]) -> plugins.PluginSpec:
    """How a factory handed to ``build`` in code is named in errors and metrics."""
    module = getattr(factory, "__module__", None) or "?"
    name = getattr(factory, "__qualname__", None) or type(factory).__name__
    package, version = plugins.distribution_of(module)
    return plugins.PluginSpec(role, name, f"{module}:{name}", package, version)


def build(
    scenario: Scenario,
    rng: np.random.Generator | None = None,
    *,
    estimator: PartFactory[CarEstimator] | None = None,
    predictor: PartFactory[Predictor] | None = None,
    controller: PartFactory[Controller] | None = None,
    autopilot: PartFactory[Autopilot] | None = None,
) -> Parts:
    """The parts of one run. ``rng`` defaults to one seeded from ``scenario.seed``; the car's noise, the camera
    and the random driver each get an independent stream spawned from it. The autopilot is the plugin the
    scenario's ``autopilot.kind`` names (quadtrack's own: the ``estimator``, ``predictor`` and ``controller``
    plugins, wired); a factory given here for a role replaces the scenario's plugin of it (any implementation
    of its ``quadtrack.contracts`` Protocol). Every part is guarded (``quadtrack.plugins.guard``); one that
    fails to import or build makes an autopilot that ends the run with status ``error`` at its first step."""
    rates = scenario.rates_hz.to_config()
    rng = np.random.default_rng(scenario.seed) if rng is None else rng
    car_rng, camera_rng, driver_rng, air_rng, sensor_rng = rng.spawn(5)
    fitted = tuple(cls(scenario) for cls in plugins.fixtures())  # what the scenario puts in the world
    model, scene = compiled(
        rates.physics_hz,
        changes=scenario.quad.airframe_changes(),
        occluders=scenario.world.occluders,
        fixtures=fitted,
    )
    world = World(model, fitted)

    car_context = CarContext(
        rates.physics_dt,
        rates.physics_per_control,
        rates.control_dt,
        scenario.duration_s + HORIZON_MARGIN_S,
        car_rng,
        driver_rng,
        scenario,
        scenario.base_dir,
    )
    car: CarModel = component("car", scenario.car.kind, scenario.car.params, car_context)
    marker_height, marker_side = car_marker(world.model)

    def sensor_context(stream: np.random.Generator) -> SensorContext:
        return SensorContext(
            rates.control_dt, rates.physics_dt, 1.0 / rates.camera_hz, stream, scenario, world, marker_height
        )

    camera: Camera = component("sensor", scenario.camera.kind, {}, sensor_context(camera_rng))
    air = None if scenario.world.still else Air(scenario.world, air_rng)
    sensor: Sensor[StateMeasurement] = component("sensor", "state", {}, sensor_context(sensor_rng))
    # each further sensor its own stream, spawned after the five above (which stay what they were)
    streams = rng.spawn(len(scenario.sensors))
    others: dict[str, Sensor[object]] = {
        name: component("sensor", section.kind, section.params, sensor_context(stream))
        for (name, section), stream in zip(scenario.sensors.items(), streams, strict=True)
    }
    plant = Plant(world, car, camera, sensor, rates, air, others, scene)
    q = scenario.quad.start
    world.set_quad_pose(np.array([q.x_m, q.y_m, q.z_m]), yaw_to_quat(math.radians(q.yaw_deg)))

    # the autopilot is told the nominal airframe (the MJCF as written, with its motors' lag), whatever the
    # plant's model error
    nominal = AirframeChanges(rotor_time_constant_s=scenario.quad.rotor_time_constant_s)
    airframe = nominal_airframe(rates.physics_hz, nominal)
    scene = plant.scene
    mounting = Mounting(
        camera_position_body_m=tuple(float(c) for c in scene.camera_position_body_m),  # type: ignore[arg-type]
        camera_rotation_body=tuple(tuple(float(c) for c in row) for row in scene.camera_rotation_body),  # type: ignore[misc]
        gear_height_m=float(scene.gear_height_m),
        car_roof_m=float(scene.car_roof_m),
        camera_fov_deg=_camera_fov(scenario, world),
        car_marker_height_m=marker_height,
        car_marker_side_m=marker_side,
        fitted=tuple((name, float(value)) for f in fitted for name, value in f.mounting().items()),
    )
    given: dict[str, Callable[..., Any] | None] = {
        "estimator": estimator, "predictor": predictor, "controller": controller, "autopilot": autopilot,
    }  # fmt: skip
    used: dict[str, plugins.PluginSpec] = {}

    def part(role: plugins.Role) -> Any:
        """The scenario's part of ``role`` (or the factory given for it), built and guarded."""
        factory = given[role]
        if factory is not None:
            spec = used[role] = _given_spec(role, factory)
            try:
                made = factory(ctx)
            except plugins.PluginFault:
                raise
            except Exception as exc:
                raise plugins.PluginFault(f"{spec.describe()} failed to build: {type(exc).__name__}: {exc}") from exc
        else:
            section = scenario.parts()[role]
            spec = used[role] = plugins.resolve(role, section.kind)
            made = plugins.make(spec, ctx, section.params)
        return plugins.guard(role, made, spec)

    ctx = PartContext(rates.control_dt, airframe, car.inputs_at, scenario, mounting, part)  # type: ignore[arg-type]
    try:
        flight: Any = part("autopilot")
    except plugins.PluginFault as fault:
        flight = plugins.FailedAutopilot(fault, rates.control_dt)
    config = LoopConfig(
        rates=rates,
        duration_s=scenario.duration_s,
        offset_m=np.array(scenario.quad.offset_m, dtype=float),
        limits=scenario.limits.to_config(),
        allocator=Allocator(airframe),
        landing=scenario.quad.mission.kind == "land",
    )
    return Parts(plant, flight, config, plugins.algorithm_record(scenario.algorithm(), used))


_COMPILED: dict[str, tuple[mujoco.MjModel, SceneDescription]] = {}  # the scenes compiled, by what from
_KEEP = 8  # how many


def compiled(physics_hz: int, **options: Any) -> tuple[mujoco.MjModel, SceneDescription]:
    """The scene compiled as ``load_model(physics_hz, **options)`` compiles it, and its description, once a
    process: the compile is most of a build's time, and runs of one shape (bench and sweep workers, the Gym env's
    resets) share it. Each call returns a copy of the model: a run's world changes its model (collision flags, the
    rendered camera's texture)."""
    key = repr((physics_hz, sorted(options.items())))  # the options' reprs state every field
    if key not in _COMPILED:
        while len(_COMPILED) >= _KEEP:
            _COMPILED.pop(next(iter(_COMPILED)))
        model = load_model(physics_hz, **options)
        _COMPILED[key] = model, describe(model)
    model, scene = _COMPILED[key]
    return copy.copy(model), scene


@functools.cache
def nominal_airframe(physics_hz: int, changes: AirframeChanges) -> Airframe:
    """The airframe the autopilot is told (the MJCF as written, with ``changes``), read once a process; its
    arrays are read-only (one object serves every run)."""
    airframe = read_airframe(load_model(physics_hz, changes=changes))
    for f in dataclasses.fields(airframe):
        value = getattr(airframe, f.name)
        if isinstance(value, np.ndarray):
            value.flags.writeable = False
    return airframe


def component(role: plugins.Role, kind: str, params: Mapping[str, Any], context: object) -> Any:
    """A world component (a car model, a sensor) built from its plugin; a ``PluginFault`` if it cannot be."""
    return plugins.make(plugins.resolve(role, kind), context, params)


def _camera_fov(scenario: Scenario, world: World) -> tuple[float, float]:
    """The down camera's full field of view (horizontal, vertical; deg) as its flight software knows it: the
    rendered camera's (its resolution and ``fov_deg``), a shim's view cone (the square inside it), else the
    MJCF camera's at the scenario's resolution."""
    c = scenario.camera
    if c.kind == "shim" and c.fov_half_angle_deg is not None:
        side = 2.0 * math.degrees(math.atan(math.tan(math.radians(c.fov_half_angle_deg)) / math.sqrt(2.0)))
        return side, side
    width, height = c.resolution_px
    return camera_fov_deg(world.model, width, height, c.fov_deg)
