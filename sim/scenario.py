"""Scenario files: YAML parsed once, at the edge, into typed frozen models (pydantic, unknown keys forbidden).

The keys ``name, seed, duration_s, rates_hz, car, camera, quad`` are a contract (other tools write these
files); ``estimator, predictor, mpc, limits`` are quadtrack's own sections. Every section but ``seed`` and
``duration_s`` has defaults. Errors become one ``ConfigError`` naming the file and the dotted field.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from control.mpc import MPCConfig
from estimation.estimator import EstimatorConfig
from sim.errors import ConfigError
from sim.rates import Rates

# Section defaults come from the parts' own configs, so the two cannot drift apart.
_MPC = MPCConfig()
_EST = EstimatorConfig()

# Bounds that catch absurd values (a year-long run, a 10 MHz physics rate) with a stated limit.
MAX_DURATION_S = 3600.0
MAX_PHYSICS_HZ = 10_000
MAX_SPEED_MPS = 60.0

Finite = Annotated[float, Field(allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]
Probability = Annotated[float, Field(ge=0.0, lt=1.0, allow_inf_nan=False)]


class Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, strict=False)


class RatesSection(Section):
    """Loop rates (Hz, integers): physics = k * control, control = j * camera."""

    physics: Annotated[int, Field(gt=0, le=MAX_PHYSICS_HZ, strict=True)] = 500
    control: Annotated[int, Field(gt=0, le=1000, strict=True)] = 50
    camera: Annotated[int, Field(gt=0, le=1000, strict=True)] = 10

    @model_validator(mode="after")
    def _divide(self) -> RatesSection:
        try:
            Rates(self.physics, self.control, self.camera)  # the one place the divisibility rule lives
        except ConfigError as exc:
            raise ValueError(exc.detail) from None
        return self


class CarStart(Section):
    x_m: Finite = 0.0
    y_m: Finite = 0.0
    yaw_deg: Finite = 0.0
    speed_mps: Annotated[float, Field(ge=0.0, le=MAX_SPEED_MPS, allow_inf_nan=False)] = 0.0


class ProgramStep(Section):
    """Inputs held until ``until_s`` (from the previous step's end)."""

    until_s: Positive
    yaw_rate_dps: Annotated[float, Field(ge=-720.0, le=720.0, allow_inf_nan=False)] = 0.0
    accel_mps2: Annotated[float, Field(ge=-20.0, le=20.0, allow_inf_nan=False)] = 0.0


class CarSection(Section):
    start: CarStart = CarStart()
    program: tuple[ProgramStep, ...] = ()
    process_noise: Annotated[float, Field(ge=0.0, le=1.0, allow_inf_nan=False)] = 1.0e-6

    @field_validator("program")
    @classmethod
    def _increasing(cls, program: tuple[ProgramStep, ...]) -> tuple[ProgramStep, ...]:
        for i in range(1, len(program)):
            if program[i].until_s <= program[i - 1].until_s:
                raise ValueError(
                    f"until_s must increase: step {i} ends at {program[i].until_s} s, "
                    f"not after step {i - 1} ({program[i - 1].until_s} s)"
                )
        return program


class CameraSection(Section):
    noise: Annotated[float, Field(gt=0.0, le=100.0, allow_inf_nan=False)] = 1.0e-4
    latency_s: Annotated[float, Field(ge=0.0, le=1.0, allow_inf_nan=False)] = 0.0
    dropout_prob: Probability = 0.0
    fov_half_angle_deg: Annotated[float, Field(gt=0.0, lt=90.0, allow_inf_nan=False)] | None = None
    outlier_prob: Probability = 0.0
    outlier_m: NonNegative = 1.0
    outages: tuple[tuple[NonNegative, NonNegative], ...] = ()

    @field_validator("outages")
    @classmethod
    def _ordered(cls, outages: tuple[tuple[float, float], ...]) -> tuple[tuple[float, float], ...]:
        for i, (start, end) in enumerate(outages):
            if end <= start:
                raise ValueError(f"outage {i} must end after it starts: [{start}, {end}]")
        return outages


class QuadStart(Section):
    x_m: Finite = -1.0
    y_m: Finite = 0.5
    z_m: Annotated[float, Field(gt=0.0, le=100.0, allow_inf_nan=False)] = 1.5
    yaw_deg: Finite = 0.0


class QuadSection(Section):
    start: QuadStart = QuadStart()
    offset_m: tuple[Finite, Finite, Finite] = (0.0, 0.0, 1.0)
    yaw: Literal["follow", "hold"] = "follow"  # follow the car's heading, or hold the start heading


class EstimatorSection(Section):
    kind: Literal["imm", "paper", "ctra"] = "imm"
    inputs: Literal["unknown", "known"] = "unknown"
    gate_probability: Annotated[float, Field(gt=0.5, lt=1.0)] | None = _EST.gate_probability
    imm_switch_prob: Annotated[float, Field(gt=0.0, lt=0.5)] = _EST.imm_switch_prob
    history_s: Annotated[float, Field(gt=0.0, le=10.0)] = _EST.history_s

    @model_validator(mode="after")
    def _known_needs_paper(self) -> EstimatorSection:
        if self.inputs == "known" and self.kind != "paper":
            raise ValueError("inputs: known is defined for kind: paper only")
        return self


class PredictorSection(Section):
    kind: Literal["model", "polynomial"] = "model"
    order: Annotated[int, Field(ge=0, le=8)] = 2
    window_s: Annotated[float, Field(gt=0.0, le=10.0)] = 1.0
    lam: Annotated[float, Field(ge=0.0, le=1e6)] = 1.0e-4
    r: Annotated[int, Field(ge=0, le=4)] = 2


class MPCSection(Section):
    horizon: Annotated[int, Field(ge=2, le=200)] = _MPC.horizon
    control_horizon: Annotated[int, Field(ge=1, le=200)] = _MPC.control_horizon
    position_weight: tuple[Positive, Positive, Positive] = _MPC.position_weight
    velocity_weight: tuple[NonNegative, NonNegative, NonNegative] = _MPC.velocity_weight
    yaw_weight: NonNegative = _MPC.yaw_weight
    input_weight: tuple[Positive, Positive, Positive, Positive] = _MPC.input_weight
    tilt_limit_deg: Annotated[float, Field(gt=0.0, lt=90.0)] = _MPC.tilt_limit_deg
    ceiling_m: Annotated[float, Field(gt=0.0, le=1000.0)] = _MPC.ceiling_m
    floor_margin_m: NonNegative = 0.25  # above the car's roof
    speed_limit_mps: Positive | None = None
    solver_max_iter: Annotated[int, Field(ge=1, le=100_000)] = _MPC.osqp.max_iter

    @model_validator(mode="after")
    def _horizons(self) -> MPCSection:
        if self.control_horizon > self.horizon:
            raise ValueError(f"control_horizon ({self.control_horizon}) must not exceed horizon ({self.horizon})")
        return self


class LimitsSection(Section):
    """When a run is declared diverged."""

    max_tilt_deg: Annotated[float, Field(gt=0.0, le=180.0)] = 80.0
    min_altitude_m: Finite = 0.05
    max_distance_m: Positive = 50.0  # from the car's target point


class Scenario(Section):
    name: Annotated[str, Field(min_length=1, max_length=200)] | None = None
    seed: Annotated[int, Field(ge=0, le=2**63 - 1, strict=True)]
    duration_s: Annotated[float, Field(gt=0.0, le=MAX_DURATION_S, allow_inf_nan=False)]
    rates_hz: RatesSection = RatesSection()
    car: CarSection = CarSection()
    camera: CameraSection = CameraSection()
    quad: QuadSection = QuadSection()
    estimator: EstimatorSection = EstimatorSection()
    predictor: PredictorSection = PredictorSection()
    mpc: MPCSection = MPCSection()
    limits: LimitsSection = LimitsSection()

    @property
    def label(self) -> str:
        return self.name or "scenario"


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
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError("no such file", source=source) from None
    except IsADirectoryError:
        raise ConfigError("is a directory, not a scenario file", source=source) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"cannot read: {exc}", source=source) from None
    if not text.strip():
        raise ConfigError("the file is empty", source=source)
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"not valid YAML{where}: {problem}", source=source) from None


def _field_path(loc: tuple[int | str, ...]) -> str:
    return ".".join(str(part) for part in loc) or "(top level)"


def _describe(error: Any) -> str:
    kind = error["type"]
    if kind == "extra_forbidden":
        return "unknown key"
    if kind == "missing":
        return "required key is missing"
    if kind == "finite_number":
        return f"must be a finite number, got {error.get('input')!r}"
    msg = str(error["msg"])
    return msg.removeprefix("Value error, ")


def validate(data: Any, source: str, default_name: str | None = None) -> Scenario:
    """A ``Scenario`` from parsed YAML; the first problem becomes a ``ConfigError`` with its dotted field."""
    if not isinstance(data, dict):
        raise ConfigError(f"a scenario must be a mapping of keys, got {type(data).__name__}", source=source)
    try:
        _reject_nonfinite(data, ())
    except ConfigError as exc:
        raise ConfigError(exc.detail, source=source, field=exc.field) from None
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as exc:
        errors = exc.errors()
        first = errors[0]
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        raise ConfigError(_describe(first) + more, source=source, field=_field_path(first["loc"])) from None
    if scenario.name is None and default_name is not None:
        scenario = scenario.model_copy(update={"name": default_name})
    return scenario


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


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Apply ``dotted.key=value`` overrides (values parsed as YAML) to parsed scenario data."""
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
                    raise ConfigError(f"no list item {part!r}", source="--set", field=".".join(parts[: i + 1]))
                node = node[int(part)]
            elif isinstance(node, dict):
                node = node.setdefault(part, {})
            else:
                raise ConfigError("is not a section", source="--set", field=".".join(parts[:i]))
        last = parts[-1]
        if isinstance(node, list):
            if not last.isdigit() or int(last) >= len(node):
                raise ConfigError(f"no list item {last!r}", source="--set", field=key)
            node[int(last)] = value
        elif isinstance(node, dict):
            node[last] = value
        else:
            raise ConfigError("is not a section", source="--set", field=".".join(parts[:-1]))
    return data


def load_scenario(path: str | Path, overrides: list[str] | None = None, seed: int | None = None) -> Scenario:
    """Read, override and validate a scenario file. Raises ``ConfigError``."""
    path = Path(path)
    data = read_yaml(path)
    if overrides or seed is not None:
        if not isinstance(data, dict):
            raise ConfigError(f"a scenario must be a mapping of keys, got {type(data).__name__}", source=str(path))
        data = apply_overrides(data, list(overrides or []))
        if seed is not None:
            data["seed"] = seed
    source = str(path) if not overrides else f"{path} (with --set)"
    return validate(data, source, default_name=path.stem)
