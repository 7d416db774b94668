"""Scenario files: YAML parsed once, at the edge, into typed frozen models (pydantic, unknown keys forbidden).

The keys ``name, seed, duration_s, rates_hz, car, camera, quad`` are a contract (other tools write these
files); ``estimator, predictor, mpc, limits`` are quadtrack's own. Every section but ``seed`` and
``duration_s`` has defaults. Errors become one ``ConfigError`` naming the file and the dotted field.

One statement per setting: every field declares its unit and meaning (a ``Setting``, ``quadtrack.settings``). The
simulated parts' sections are their configs (``CameraConfig``, ``CarConfig``); the sections of the pure packages
are derived from those packages' dataclasses (``quadtrack.section.derived``: the key, default, bounds, unit and
meaning of each field as the dataclass declares it), which also builds the dataclasses back from a section and
checks their cross-field rules as its validation. Which scenario key is which dataclass field is stated below,
once, by ``take``.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
import typing
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, ClassVar, Literal, TypeVar

import yaml
from pydantic import BaseModel, Field, PrivateAttr, ValidationError, create_model, model_validator

import quadtrack.world.vehicles as vehicles
from quadtrack import plugins
from quadtrack.components.shim import CameraConfig
from quadtrack.components.state import SensingConfig
from quadtrack.components.unicycle import CarConfig
from quadtrack.control.autopilot import AutopilotConfig
from quadtrack.control.landing import LandingConfig
from quadtrack.control.missions import KIND_MEANING, SECTION_DOC, MissionStart
from quadtrack.control.mpc import MPCConfig, OSQPSettings
from quadtrack.errors import ConfigError
from quadtrack.estimation.estimator import EstimatorConfig
from quadtrack.estimation.predictor import PredictorConfig
from quadtrack.keys import UNIT_WORDS, describe_schema, section_of, unit_of
from quadtrack.presets import PRESETS, merged
from quadtrack.section import Derived, Finite, Positive, Section, _hints, derived, take, take_all_but
from quadtrack.settings import MAX_DURATION_S, Setting
from quadtrack.world.aero import WorldConfig
from quadtrack.world.limits import Limits
from quadtrack.world.timing import Rates

T = TypeVar("T")

if TYPE_CHECKING:  # quadtrack.world.scene imports MuJoCo, which loading a scenario does not need
    from quadtrack.world.scene import AirframeChanges

# Bounds that catch absurd values (a year-long run, a 10 MHz physics rate) with a stated limit.
MAX_PHYSICS_HZ = 10_000


class RatesSection(Section):
    """Loop rates (Hz, integers): physics = k * control, control = j * camera."""

    physics: Annotated[
        int,
        Field(gt=0, le=MAX_PHYSICS_HZ, strict=True),
        Setting("Hz", "MuJoCo step rate (at most 10000); a multiple of the control rate"),
    ] = 500
    control: Annotated[
        int,
        Field(gt=0, le=1000, strict=True),
        Setting("Hz", "estimator and MPC rate; a multiple of the camera rate"),
    ] = 50
    camera: Annotated[int, Field(gt=0, le=1000, strict=True), Setting("Hz", "camera frame rate")] = 10

    @model_validator(mode="after")
    def _divide(self) -> RatesSection:
        try:
            self.to_config()  # Rates holds the divisibility rule
        except ConfigError as exc:
            raise ValueError(exc.detail) from None
        return self

    def to_config(self) -> Rates:
        return Rates(self.physics, self.control, self.camera)


class QuadStart(Section):
    x_m: Annotated[Finite, Setting("m", "quad start position, x (at rest)")] = -1.0
    y_m: Annotated[Finite, Setting("m", "quad start position, y")] = 0.5
    z_m: Annotated[float, Field(gt=0.0, le=100.0), Setting("m", "quad start altitude")] = 1.5
    yaw_deg: Annotated[Finite, Setting("deg", "quad start heading")] = 0.0


class ModelError(Section):
    """How far the plant's airframe is from what the autopilot was told: value = nominal x (1 + error)."""

    mass: Annotated[
        float,
        Field(gt=-0.5, le=1.0),
        Setting("", "the plant's mass is nominal x (1 + error); the autopilot keeps nominal"),
    ] = 0.0
    inertia: Annotated[
        float,
        Field(gt=-0.5, le=1.0),
        Setting("", "the plant's inertia is nominal x (1 + error)"),
    ] = 0.0


Params = Annotated[
    dict[str, Any],
    Setting("", "the plugin's own parameters, as its `Params` model declares them (the built-ins take none)"),
]


def _kind_setting(role: str, builtins: str) -> Setting:
    return Setting(
        "",
        f"the {role}: a registered name (`quadtrack plugins`; built-in: {builtins}) or an import path `module:Class`",
    )


Kind = Annotated[str, Field(min_length=1, max_length=200)]


@derived(take(MissionStart, "start_s"))
class MissionSection(Derived):
    __doc__ = SECTION_DOC  # what the flight is for, as quadtrack.control.missions states it

    kind: Annotated[Kind, Setting("", KIND_MEANING)] = "track"
    params: Params = Field(default_factory=dict)


@derived(
    take(
        AutopilotConfig,
        "offset_m",
        "yaw",
        "view_hold_s",
        "lost_after_s",
        "search_climb_m",
        "search_rate_mps",
        "acquire_prior",
    )
)
class QuadSection(Derived):
    """The quadrotor: its start, mission and tracking offset, and how far the simulated one is from the
    autopilot's model of it."""

    start: QuadStart = QuadStart()
    mission: MissionSection = MissionSection()
    rotor_time_constant_s: Annotated[
        float,
        Field(ge=0.0, le=1.0),
        Setting("s", "first-order thrust lag per rotor (MuJoCo actuator dynamics); the MPC models it"),
    ] = 0.0
    model_error: ModelError = ModelError()
    sensing: Annotated[
        SensingConfig | None,
        Setting("", "the quad's own state estimate as the autopilot receives it; none: the exact state"),
    ] = None  # None: the autopilot knows its exact state (the paper's setting)

    def airframe_changes(self) -> AirframeChanges:
        from quadtrack.world.scene import AirframeChanges

        return AirframeChanges(self.rotor_time_constant_s, self.model_error.mass, self.model_error.inertia)


class PartSection(Derived):
    """A replaceable part's section: ``kind`` picks the plugin (``quadtrack.plugins``), ``params`` are its own.
    The section's other keys configure quadtrack's built-in parts of this role; a built-in is built with its
    own kind (``build``), the rules of the dataclass checked for it."""

    configures: ClassVar[type | None] = None  # the dataclass whose ``kind`` names the built-in variants

    def build(self, source: type[T], **given: Any) -> T:
        if source is self.configures and "kind" not in given:
            hint: Any = _hints(typing.cast(type, self.configures))["kind"]
            choices = typing.get_args(hint.__origin__)
            given["kind"] = self.kind if self.kind in choices else _default_kind(self.configures)
        return super().build(source, **given)


def _default_kind(source: type) -> Any:
    return next(f.default for f in dataclasses.fields(source) if f.name == "kind")


@derived(take_all_but(EstimatorConfig, "kind"))
class EstimatorSection(PartSection):
    """How the car is estimated: the plugin, and the built-ins' settings (``EstimatorConfig``); its noises are
    the car's and the camera's."""

    configures = EstimatorConfig
    kind: Annotated[
        Kind,
        _kind_setting(
            "car estimator",
            "`imm` (an IMM of the `imm_modes`), `paper` (5-state, eqs. 1-11), `ctra` (7-state)",
        ),
    ] = "imm"
    params: Params = Field(default_factory=dict)


@derived(take_all_but(PredictorConfig, "kind"))
class PredictorSection(PartSection):
    """Which predictor makes the controller's reference: the plugin, and the built-ins' settings
    (``PredictorConfig``)."""

    configures = PredictorConfig
    kind: Annotated[
        Kind,
        _kind_setting("predictor", "`model` (the estimator's own extrapolation), `polynomial` (eq. 12)"),
    ] = "model"
    params: Params = Field(default_factory=dict)


class ControllerSection(Section):
    """What turns the reference into rotor commands; the built-in `lmpc` is configured by the `mpc` section."""

    kind: Annotated[Kind, _kind_setting("controller", "`lmpc`, the linear MPC on OSQP (the `mpc` keys)")] = "lmpc"
    params: Params = Field(default_factory=dict)


class AutopilotSection(Section):
    """The whole flight software; the built-in `quadtrack` flies the `estimator`, `predictor` and `controller`."""

    kind: Annotated[
        Kind,
        _kind_setting("flight software", "`quadtrack`: the estimator, predictor and controller plugins, wired"),
    ] = "quadtrack"
    params: Params = Field(default_factory=dict)


class SensorSection(Section):
    """One more sensor of the quad (the scenario's ``sensors.NAME``): a plugin of ``quadtrack.sensors``."""

    kind: Annotated[Kind, _kind_setting("sensor", "`state`, `shim`, `rendered`")]
    params: Params = Field(default_factory=dict)


SensorName = Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*$", max_length=64)]
RESERVED_SENSORS = ("state", "camera")  # the typed two: quad.sensing and the camera section


@derived(
    take(MPCConfig),
    take(OSQPSettings, solver_max_iter="max_iter"),
    take(AutopilotConfig, "floor_margin_m", "offset_free"),
)
class MPCSection(Derived):
    """The MPC (``MPCConfig``, its solver's iteration limit) and the autopilot's floor and offset-free tracking."""

    # to_config() is the MPCConfig, its osqp built from solver_max_iter (Derived.build)


@derived(take(Limits))
class LimitsSection(Derived):
    """When a run is declared diverged."""

    max_steady_error_m: Annotated[
        Positive,
        Setting("m", "a run whose steady RMSE is above it did not track: status `not_tracking`"),
    ] = 1.0


def _fitted_car() -> type[CarConfig]:
    """The ``car`` section: the car model's keys (``CarConfig``) and those the world's fixtures declare
    (``Fixture.car_keys``), one model of the same name."""
    keys = {name: spec for cls in plugins.fixtures() for name, spec in getattr(cls, "car_keys", {}).items()}
    if not keys:
        return CarConfig
    return create_model(
        "CarConfig", __base__=CarConfig, __doc__=CarConfig.__doc__, __module__=CarConfig.__module__, **keys
    )


if TYPE_CHECKING:
    FittedCar = CarConfig
else:
    FittedCar = _fitted_car()


class Scenario(Section):
    name: Annotated[
        Annotated[str, Field(min_length=1, max_length=200)] | None,
        Setting("", "scenario name in outputs (default: the file's stem)"),
    ] = None
    algorithm_label: Annotated[
        Annotated[str, Field(min_length=1, max_length=80, pattern=r"^[A-Za-z0-9][A-Za-z0-9_.+-]*$")] | None,
        Setting(
            "",
            "the algorithm combination's name in metrics and output names (default: `default` when every part is "
            "quadtrack's default, else the other kinds joined by +)",
        ),
    ] = None
    preset: Annotated[
        Literal["realistic"] | None,
        Setting("", "`realistic`: start from the realistic world (docs: a realistic world); the file's own keys win"),
    ] = None
    seed: Annotated[
        int,
        Field(ge=0, le=2**63 - 1, strict=True),
        Setting("", "seed of the run's random generator (car noise, camera, random driver, wind, sensors); required"),
    ]
    duration_s: Annotated[
        float,
        Field(gt=0.0, le=MAX_DURATION_S),
        Setting("s", "simulated time, at most 3600; required"),
    ]
    rates_hz: RatesSection = RatesSection()
    world: WorldConfig = WorldConfig()
    car: FittedCar = FittedCar()
    camera: CameraConfig = CameraConfig()
    sensors: Annotated[
        dict[SensorName, SensorSection],
        Setting(
            "",
            "more sensors of the quad, by name: each `{kind, params}`, a plugin of `quadtrack.sensors` "
            "(`quadtrack plugins`); what each delivers reaches the autopilot in `Observation.messages[NAME]`",
        ),
    ] = Field(default_factory=dict)
    quad: QuadSection = QuadSection()
    estimator: EstimatorSection = EstimatorSection()
    predictor: PredictorSection = PredictorSection()
    controller: ControllerSection = ControllerSection()
    autopilot: AutopilotSection = AutopilotSection()
    mpc: MPCSection = MPCSection()
    limits: LimitsSection = LimitsSection()
    _base_dir: str | None = PrivateAttr(default=None)  # the file's folder (``validate``), not a key

    @property
    def base_dir(self) -> str | None:
        """The scenario file's folder, from which components read the files their params name (``None``: the
        scenario was not read from a file; relative paths are the working directory's)."""
        return self._base_dir

    @model_validator(mode="after")
    def _sensor_names(self) -> Scenario:
        prior = self.quad.acquire_prior
        if prior is not None and prior not in self.sensors:
            named = ", ".join(self.sensors) or "none"
            raise ValueError(f"quad.acquire_prior: {prior!r} is not a sensor of the scenario's `sensors` ({named})")
        for name in self.sensors:
            if name in RESERVED_SENSORS:
                raise ValueError(
                    f"sensors.{name}: the name is the built-in {name} sensor's (configured by "
                    f"{'quad.sensing' if name == 'state' else 'the camera section'}); give another"
                )
        return self

    @model_validator(mode="after")
    def _landing_in_time(self) -> Scenario:
        mission = self.quad.mission
        timed = ("land", *(cls.mission for cls in plugins.fixtures()))  # the missions with a start of their own
        if mission.kind in timed and mission.start_s >= self.duration_s:
            raise ValueError(
                f"quad.mission.start_s ({mission.start_s:g} s) must be before the run ends (duration_s "
                f"{self.duration_s:g} s)"
            )
        for cls in plugins.fixtures():  # what a fixture needs of the scenario (a mission's object to pick up)
            problem = cls.problem(self)
            if problem is not None:
                raise ValueError(problem)
        return self

    @model_validator(mode="after")
    def _view_timing(self) -> Scenario:
        """The car is held in view while frames come and searched for when they stop: both longer than the
        camera's period (else an ordinary gap between frames lets go of the view, or starts a search)."""
        period = 1.0 / self.rates_hz.camera
        q = self.quad
        if q.view_hold_s < period:
            raise ValueError(
                f"quad.view_hold_s ({q.view_hold_s:g} s) must be at least the camera's period ({period:g} s at "
                f"{self.rates_hz.camera} Hz)"
            )
        if q.lost_after_s < 2.0 * period:
            raise ValueError(
                f"quad.lost_after_s ({q.lost_after_s:g} s) must be at least two camera periods ({2 * period:g} s "
                f"at {self.rates_hz.camera} Hz)"
            )
        return self

    @model_validator(mode="after")
    def _offset_reachable(self) -> Scenario:
        """A tracking offset the quad can fly at: its feet above the car's roof wherever it can be over the car,
        above the MPC's floor and below its ceiling, and, with a view cone, with the car in view."""
        ox, oy, oz = self.quad.offset_m
        reach = math.hypot(ox, oy)
        feet = oz - vehicles.GEAR_HEIGHT_M
        if vehicles.over_the_car(reach) and feet <= vehicles.CAR_ROOF_M:
            raise ValueError(
                f"quad.offset_m: puts the quad's feet {feet:.3f} m above the car's origin, at or below its roof "
                f"({vehicles.CAR_ROOF_M:g} m): the quad would be inside the car; give a height above "
                f"{vehicles.CAR_ROOF_M + vehicles.GEAR_HEIGHT_M:.3f} m"
            )
        floor = vehicles.CAR_ROOF_M + self.mpc.floor_margin_m
        if oz < floor:
            raise ValueError(
                f"quad.offset_m: its height ({oz:g} m) is below the MPC's floor ({floor:g} m: the car's roof "
                f"{vehicles.CAR_ROOF_M:g} m plus mpc.floor_margin_m): the quad could never reach it"
            )
        if oz >= self.mpc.ceiling_m:
            raise ValueError(
                f"quad.offset_m: its height ({oz:g} m) is at or above mpc.ceiling_m ({self.mpc.ceiling_m:g} m)"
            )
        fov = self.camera.fov_half_angle_deg
        if fov is not None:
            angle = math.degrees(math.atan2(reach, oz - vehicles.CAMERA_BELOW_CENTRE_M))
            if angle >= fov:
                raise ValueError(
                    f"camera.fov_half_angle_deg: {fov:g} deg cannot see the car from quad.offset_m, "
                    f"{angle:.0f} deg off the camera's axis there"
                )
        return self

    @model_validator(mode="after")
    def _landing_car_not_too_fast(self) -> Scenario:
        """A landing on a car that drives faster than the quad can fly under its tilt limit against its drag can
        only fail."""
        mission = self.quad.mission
        drag = self.world.drag
        if mission.kind != "land" or not (drag.linear_nspm[0] or drag.quadratic_nspm2[0]):
            return self
        mass = vehicles.QUAD_MASS_KG * (1.0 + self.quad.model_error.mass)
        tilt = vehicles.max_tilt_rad(mass, self.mpc.tilt_limit_deg)
        top = vehicles.top_airspeed_mps(mass, tilt, drag.linear_nspm[0], drag.quadratic_nspm2[0])
        car = _top_speed_from(self.car, mission.start_s, self.duration_s)
        headwind = 0.0  # known only for a car that keeps its heading: the winds against it from start_s on
        if self.car.random is None and not any(step.yaw_rate_dps for step in self.car.program):
            heading = math.radians(self.car.start.yaw_deg)
            wind = self.world.wind
            in_force = wind.mean_mps
            for change in wind.changes:
                if change.from_s <= mission.start_s:
                    in_force = change.mean_mps
            blowing = [in_force, *(c.mean_mps for c in wind.changes if c.from_s > mission.start_s)]
            headwind = max(0.0, *(-(m[0] * math.cos(heading) + m[1] * math.sin(heading)) for m in blowing))
        if car + headwind > top:
            raise ValueError(
                f"quad.mission: the car drives at up to {car:.1f} m/s from start_s on, faster than the quad can "
                f"fly under mpc.tilt_limit_deg ({math.degrees(tilt):.0f} deg usable) against its drag"
                + (f" and a {headwind:.1f} m/s headwind" if headwind else "")
                + f": about {max(0.0, top - headwind):.1f} m/s"
            )
        return self

    @model_validator(mode="after")
    def _sensing_rate(self) -> Scenario:
        sensing = self.quad.sensing
        if sensing is not None and self.rates_hz.physics % sensing.rate_hz:
            raise ValueError(
                f"quad.sensing.rate_hz ({sensing.rate_hz} Hz) must divide the physics rate ({self.rates_hz.physics} Hz)"
            )
        return self

    @property
    def label(self) -> str:
        return self.name or "scenario"

    @property
    def world_kind(self) -> Literal["ideal", "realistic", "custom"]:
        """Which world a run of this scenario flies in, for the outputs: the paper's ideal one, the ``realistic``
        preset, or another mix of effects."""
        q = self.quad
        ideal = (
            self.world.still
            and self.world.unobstructed
            and q.rotor_time_constant_s == 0.0
            and q.model_error == ModelError()
            and q.sensing is None
            and self.camera.frame == "world"
        )
        if ideal:
            return "ideal"
        return "realistic" if self.preset == "realistic" else "custom"

    def autopilot_config(
        self,
        car_roof_m: float,
        camera_position_body_m: tuple[float, float, float],
        camera_rotation_body: Any,
        gear_height_m: float = 0.0,
        camera_fov_deg: tuple[float, float] | None = None,
    ) -> AutopilotConfig:
        """The autopilot's settings; ``camera_fov_deg`` the camera's field of view as the mounting states it (the
        search for a car not seen yet uses it with a camera that has one: a rendered camera, a shim's view cone)."""
        mission, sensing = self.quad.mission, self.quad.sensing
        landing = None
        if mission.kind == "land":
            landing = LandingConfig(start_s=mission.start_s, pad_height_m=car_roof_m, gear_height_m=gear_height_m)
        return AutopilotConfig(
            **self.quad.values(AutopilotConfig),
            **self.mpc.values(AutopilotConfig),
            car_roof_m=car_roof_m,
            camera_position_body_m=camera_position_body_m,
            camera_rotation_body=camera_rotation_body,
            landing=landing,
            # a body-frame frame's own noise (estimator_config's fixed one is made for the offset's range)
            camera_noise=self.camera.noise,
            own_position_sd_m=0.0 if sensing is None else sensing.position_sd_m,
            own_attitude_sd_rad=0.0 if sensing is None else sensing.attitude_sd_rad,
            acquire_fov_deg=camera_fov_deg if self._camera_has_view else None,
        )

    @property
    def _camera_has_view(self) -> bool:
        """Whether the camera sees the car only inside a field of view (rendered, or a shim with a view cone)."""
        return self.camera.kind == "rendered" or self.camera.fov_half_angle_deg is not None

    def parts(self) -> dict[str, PartSection | ControllerSection | AutopilotSection]:
        """The replaceable parts' sections, by role (``quadtrack.plugins.ROLES``)."""
        return {"estimator": self.estimator, "predictor": self.predictor, "controller": self.controller,
                "autopilot": self.autopilot}  # fmt: skip

    def algorithm(self) -> str:
        """The algorithm combination's name: ``algorithm_label``, else ``default`` when every part is the default
        kind, else the other kinds joined by + (an import path by its attribute: ``mytrackers.ukf:UKFTracker`` is
        ``UKFTracker``)."""
        if self.algorithm_label is not None:
            return self.algorithm_label
        changed = [
            section.kind
            for section in self.parts().values()
            if section.kind != type(section).model_fields["kind"].default
        ]
        names = [re.sub(r"[^A-Za-z0-9_.+-]", "-", kind.rpartition(":")[2]) for kind in changed]
        return "+".join(names) or "default"

    def estimator_config(self, kind: str | None = None) -> EstimatorConfig:
        """The estimator models the scenario's own car process noise and camera noise. A camera in the body frame
        also carries the quad's own white position noise and its attitude noise over the range to the car into
        the world pose it is turned into, and places the car in the quad's own drifting frame: the car it sees
        moves with the drift, a Gauss-Markov process whose increments over a control period dt have the
        variance sd^2 (1 - exp(-2 dt / tau)) per axis, which the process noise (per control period) carries on x, y and
        z (the car's own process noise drives x, y, yaw and v: it drives on flat ground)."""
        noise, process, drift = self.camera.noise, self.car.process_noise, 0.0
        sensing = self.quad.sensing
        if self.camera.frame == "body" and sensing is not None:
            reach = math.hypot(*self.quad.offset_m)
            noise += sensing.position_sd_m**2 + (reach * sensing.attitude_sd_rad) ** 2
            dt = 1.0 / self.rates_hz.control
            drift = sensing.position_drift_sd_m**2 * -math.expm1(-2.0 * dt / sensing.drift_correlation_s)
        chosen = {} if kind is None else {"kind": kind}
        return self.estimator.build(
            EstimatorConfig, process_noise=process, frame_drift_noise=drift, measurement_noise=noise, **chosen
        )


def _top_speed_from(car: CarConfig, start_s: float, end_s: float) -> float:
    """The car's highest speed between ``start_s`` and ``end_s``: its program's speed, held at >= 0, or a random
    driver's top speed."""
    if car.random is not None:
        return car.random.max_speed_mps
    v, t, top = car.start.speed_mps, 0.0, 0.0
    if start_s <= 0.0:
        top = v
    for step in car.program:
        until = min(step.until_s, end_s)
        if until > t:
            v_end = max(0.0, v + step.accel_mps2 * (until - t))
            if until > start_s:  # the step reaches into the landing: its speeds there (linear, so at an end)
                v_from = v if t >= start_s else max(0.0, v + step.accel_mps2 * (start_s - t))
                top = max(top, v_from, v_end)
            v, t = v_end, until
    return max(top, v)


class _UniqueKeyLoader(yaml.SafeLoader):
    """A safe loader that refuses duplicate keys (a silent overwrite is a user mistake)."""


def _construct_mapping(loader: _UniqueKeyLoader, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
    seen: set[Any] = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r}", key_node.start_mark)
        seen.add(key)
    return loader.construct_mapping(node, deep=deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def read_yaml(path: Path) -> Any:
    """The parsed YAML document of ``path``; ``ConfigError`` if unreadable, empty or not YAML."""
    return parse_yaml(read_text(path), str(path))


def read_text(path: Path) -> str:
    """The text of a scenario (or other input) file; ``ConfigError`` if it cannot be read."""
    source = str(path)
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError("no such file", source=source) from None
    except IsADirectoryError:
        raise ConfigError("is a directory, not a scenario file", source=source) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"cannot read: {exc}", source=source) from None


def parse_yaml(text: str, source: str) -> Any:
    """The parsed YAML document ``text`` read from ``source``; ``ConfigError`` if empty or not YAML."""
    if not text.strip():
        raise ConfigError("the file is empty", source=source)
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        context, opened = getattr(exc, "context", None) or "", getattr(exc, "context_mark", None)
        unclosed = re.fullmatch(r"while (?:parsing|scanning) an? (flow sequence|flow mapping|quoted scalar)", context)
        if unclosed and opened is not None and mark is not None and opened.line != mark.line:
            # a bracket or a quote left open: where it opened, not where the parser gave up (the file's end)
            raise ConfigError(
                f"not valid YAML at line {opened.line + 1}, column {opened.column + 1}: the {unclosed.group(1)} "
                f"begun there is not closed ({problem}{where})",
                source=source,
            ) from None
        raise ConfigError(f"not valid YAML{where}: {problem}", source=source) from None


def _field_path(loc: tuple[int | str, ...]) -> str:
    """``car.program.2.speed_mps``: keys joined by dots, list positions as numbers, odd keys ('', 'a b') quoted."""
    parts = [str(p) if isinstance(p, int) or re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", p) else repr(p) for p in loc]
    return ".".join(parts) or "(top level)"


def _section_at(loc: tuple[int | str, ...]) -> type[BaseModel] | None:
    """The section model a key path leads into (list indices skipped), or None."""
    model: type[BaseModel] | None = Scenario
    for part in loc:
        if isinstance(part, int) or model is None:
            continue
        info = model.model_fields.get(str(part))
        if info is None:
            return None
        model = section_of(info.annotation)[0]
    return model


def _default_example(loc: tuple[int | str, ...], given: Any = None) -> str:
    """An example value for an error message: the number the user wrote, if any ('10 m/s'), else the default."""
    written = re.match(r"\s*([-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?)", given) if isinstance(given, str) else None
    if written:
        return written.group(1)
    parent = _section_at(loc[:-1]) if loc else None
    name = next((p for p in reversed(loc) if isinstance(p, str)), "")
    info = parent.model_fields.get(name) if parent is not None else None
    value = getattr(info, "default", None)
    if isinstance(value, tuple) and value and isinstance(value[0], int | float):
        value = value[0]
    return f"{value:g}" if isinstance(value, int | float) and not isinstance(value, bool) and value else "1"


def _describe(error: Any) -> str:
    """One problem in words a user reads: what is wrong, and with units what to give instead."""
    kind, loc, ctx = error["type"], tuple(error["loc"]), error.get("ctx") or {}
    field = _field_path(loc)
    unit = unit_of(Scenario, field)
    given = error.get("input")
    if kind == "extra_forbidden":
        parent = _section_at(loc[:-1])
        close = difflib.get_close_matches(str(loc[-1]), list(parent.model_fields) if parent else [], n=1, cutoff=0.6)
        return "unknown key" + (f" (did you mean {close[0]}?)" if close else "")
    if kind == "missing":
        if loc and isinstance(loc[-1], int):
            return f"value {loc[-1] + 1} of the list is missing"
        return "required key is missing"
    if kind == "finite_number":
        return f"must be a finite number, got {given!r}"
    if kind in ("float_parsing", "float_type", "int_parsing", "int_type", "int_from_float"):
        whole = kind.startswith("int")
        words = UNIT_WORDS.get(unit, "a whole number" if whole else "a number")
        return (
            f"{given!r} is not a {'whole ' if whole else ''}number; give {words}, e.g. {_default_example(loc, given)}"
        )
    bounds = {"greater_than": "greater than {gt}", "greater_than_equal": "at least {ge}", "less_than": "less than {lt}",
              "less_than_equal": "at most {le}"}  # fmt: skip
    if kind in bounds:
        limits = {k: f"{v:g}" if isinstance(v, float) else v for k, v in ctx.items()}
        return "must be " + bounds[kind].format(**limits) + (f" {unit}" if unit else "") + f", got {given!r}"
    if kind in ("tuple_type", "list_type", "too_short", "too_long"):
        return f"must be a list like [{_default_example(loc)}, ...], got {given!r}"
    if kind == "literal_error":
        return "must be one of " + str(ctx.get("expected", "")).replace("'", "") + f", got {given!r}"
    if kind in ("bool_type", "bool_parsing"):
        return f"must be true or false, got {given!r}"
    if kind in ("model_type", "dict_type", "model_attributes_type"):
        return f"must be a section of keys (key: value lines), got {given!r}"
    if kind in ("string_type", "string_too_short", "string_too_long"):
        return str(error["msg"]).replace("Input should be", "must be").replace("String should", "must")
    return str(error["msg"]).removeprefix("Value error, ").replace("Input should be", "must be")


def json_schema() -> dict[str, Any]:
    """The scenario files' JSON Schema, every key with its meaning and unit (for editors: docs/scenarios.md)."""
    schema = Scenario.model_json_schema()
    schema["title"] = "quadtrack scenario"
    return describe_schema(schema, Scenario)


def validate(data: Any, source: str, default_name: str | None = None, base_dir: str | None = None) -> Scenario:
    """A ``Scenario`` from parsed YAML; every problem is reported, each with its dotted field. ``base_dir`` is the
    scenario file's folder, from which components read the files their params name (``scenario.base_dir``)."""
    if not isinstance(data, dict):
        raise ConfigError(f"a scenario must be a mapping of keys, got {type(data).__name__}", source=source)
    preset = data.get("preset")
    if isinstance(preset, str) and preset in PRESETS:
        data = merged(PRESETS[preset], data)
    try:
        _reject_nonfinite(data, ())
    except ConfigError as exc:
        raise ConfigError(exc.detail, source=source, field=exc.field) from None
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as exc:
        problems: list[tuple[str | None, str]] = []
        for error in exc.errors():
            problem = _located(_field_path(tuple(error["loc"])), _describe(error))
            if problem not in problems:
                problems.append(problem)
        field, message = problems[0]
        raise ConfigError(message, source=source, field=field, problems=problems) from None
    problems = _plugin_problems(scenario, base_dir)
    if problems:
        field, message = problems[0]
        raise ConfigError(message, source=source, field=field, problems=problems)
    if scenario.name is None and default_name is not None:
        scenario = scenario.model_copy(update={"name": default_name})
    scenario._base_dir = base_dir
    return scenario


def _plugin_problems(scenario: Scenario, base_dir: str | None = None) -> list[tuple[str | None, str]]:
    """Each part's ``kind`` must name a plugin and its ``params`` be ones it declares (``quadtrack.plugins``)."""
    from quadtrack import plugins

    problems: list[tuple[str | None, str]] = []
    for role, section in scenario.parts().items():
        problems += plugins.params_problems(role, section.kind, section.params)  # type: ignore[arg-type]
    # the world's components: their params may name files, read from the scenario's folder, that must last the run
    context = {"base_dir": base_dir, "duration_s": scenario.duration_s}
    problems += plugins.params_problems("car", scenario.car.kind, scenario.car.params, context)
    for name, sensor in scenario.sensors.items():
        problems += plugins.params_problems("sensor", sensor.kind, sensor.params, context, at=f"sensors.{name}")
    mission = scenario.quad.mission
    problems += plugins.params_problems("mission", mission.kind, mission.params, context, at="quad.mission")
    return problems


def _located(field: str, message: str) -> tuple[str, str]:
    """A rule of the whole scenario (a model validator, reported at the top level) that names its field first
    (``"quad.offset_m: ..."``) is reported at that field."""
    named = re.match(r"([A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z_][A-Za-z0-9_]*)+): (.+)", message, re.DOTALL)
    if field == _field_path(()) and named:
        return named.group(1), named.group(2)
    return field, message


def _reject_nonfinite(data: Any, loc: tuple[int | str, ...]) -> None:
    """NaN or infinity anywhere is refused with its path, whatever field it is in."""
    if isinstance(data, float) and not math.isfinite(data):
        raise ConfigError(f"must be a finite number, got {data!r}", field=_field_path(loc))
    if isinstance(data, dict):
        for k, v in data.items():
            _reject_nonfinite(v, (*loc, k))
    elif isinstance(data, list | tuple):
        for i, v in enumerate(data):
            _reject_nonfinite(v, (*loc, i))


def _default_at(data: dict[str, Any], parts: list[str]) -> Any:
    """The value a scenario has at a key path its data does not write: its preset's, else the schema's default
    (JSON-like: sections as dicts, tuples as lists; None where there is none)."""
    from pydantic_core import to_jsonable_python

    preset = PRESETS.get(data["preset"]) if isinstance(data.get("preset"), str) else None
    node: Any = preset
    for part in parts:
        node = node.get(part) if isinstance(node, dict) else None
    if node is not None:
        return to_jsonable_python(node)
    value: Any = None  # inside a default section or list: its value at the path so far
    inside = False
    for i, part in enumerate(parts):
        if inside:
            if isinstance(value, dict):
                value = value.get(part)
            elif isinstance(value, list) and part.isdigit() and int(part) < len(value):
                value = value[int(part)]
            else:
                value = None
            if value is not None:
                continue
        # outside a default (or in one that is None: an optional section left out), the schema's field
        holder = _section_at(tuple(int(q) if q.isdigit() else q for q in parts[:i]))
        info = holder.model_fields.get(part) if holder is not None and not part.isdigit() else None
        if info is None or info.is_required():
            return None
        value, inside = to_jsonable_python(info.get_default(call_default_factory=True)), True
    return value


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Apply ``dotted.key=value`` overrides (values parsed as YAML) to parsed scenario data. A list position
    (``mpc.position_weight.0``) in a list the data does not write starts from the list the scenario would have
    (its preset's or the schema's default) and changes that item; past the list's end is an error."""
    for item in overrides:
        if "=" not in item:
            raise ConfigError(f"expected dotted.key=value, got {item!r}", source="--set")
        key, raw = item.split("=", 1)
        parts = key.strip().split(".")
        if not all(parts):
            raise ConfigError(f"empty key in {item!r}", source="--set")
        try:
            value = yaml.safe_load(raw) if raw.strip() else None
        except yaml.YAMLError:
            raise ConfigError(f"cannot parse the value {raw!r}", source="--set", field=key) from None
        node: Any = data
        for i, part in enumerate(parts[:-1]):
            if isinstance(node, list):
                if not part.isdigit() or int(part) >= len(node):
                    raise ConfigError(_no_item(part, parts[:i], node), source="--set", field=".".join(parts[: i + 1]))
                node = node[int(part)]
            elif isinstance(node, dict):
                if part not in node and parts[i + 1].isdigit():  # a list the data does not write: its default
                    default = _default_at(data, parts[: i + 1])
                    if isinstance(default, list):
                        node[part] = default
                    elif default is not None and not isinstance(default, dict):
                        raise ConfigError(
                            f"is not a list (it is {default!r}), so {parts[i + 1]!r} indexes nothing",
                            source="--set",
                            field=".".join(parts[: i + 1]),
                        )
                node = node.setdefault(part, {})
            else:
                raise ConfigError("is not a section", source="--set", field=".".join(parts[:i]))
        last = parts[-1]
        if isinstance(node, list):
            if not last.isdigit() or int(last) >= len(node):
                raise ConfigError(_no_item(last, parts[:-1], node), source="--set", field=key)
            node[int(last)] = value
        elif isinstance(node, dict):
            node[last] = value
        else:
            raise ConfigError("is not a section", source="--set", field=".".join(parts[:-1]))
    return data


def _no_item(part: str, at: list[str], items: list[Any]) -> str:
    count = f"{len(items)} item" + ("" if len(items) == 1 else "s")
    return (
        f"no list item {part!r}: {'.'.join(at)} has {count} (positions 0 to {len(items) - 1})"
        if items
        else (f"no list item {part!r}: {'.'.join(at)} is empty")
    )


def load_scenario(
    path: str | Path, overrides: list[str] | None = None, seed: int | None = None, text: str | None = None
) -> Scenario:
    """Read, override and validate a scenario file. Raises ``ConfigError``. With ``text``, that is the file's
    content (already read, e.g. on another machine) and ``path`` only names it."""
    path = Path(path)
    data = read_yaml(path) if text is None else parse_yaml(text, str(path))
    if overrides or seed is not None:
        if not isinstance(data, dict):
            raise ConfigError(f"a scenario must be a mapping of keys, got {type(data).__name__}", source=str(path))
        data = apply_overrides(data, list(overrides or []))
        if seed is not None:
            data["seed"] = seed
    source = str(path) if not overrides else f"{path} (with --set)"
    return validate(data, source, default_name=path.stem, base_dir=str(path.resolve().parent))
