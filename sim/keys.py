"""Every scenario key's unit and meaning, in one table: the JSON schema's descriptions (``quadtrack schema``, for
editors), the README's table of keys and the units in error messages all come from it. Defaults are the
models' own (``quadtrack.scenario``); a test keeps this table and the models' keys equal.
"""

from __future__ import annotations

import types
import typing
from typing import Any

from pydantic import BaseModel

# a unit's words, for error messages ("give metres per second, e.g. 10")
UNIT_WORDS = {
    "m": "metres",
    "m/s": "metres per second",
    "m/s^2": "metres per second squared",
    "s": "seconds",
    "deg": "degrees",
    "deg/s": "degrees per second",
    "rad": "radians",
    "rad/s": "radians per second",
    "Hz": "hertz (a whole number)",
    "N/(m/s)": "newtons per metre per second",
    "N/(m/s)^2": "newtons per (metre per second) squared",
    "steps": "control steps (a whole number)",
}

KEYS: dict[str, tuple[str, str]] = {
    "name": ("", "scenario name in outputs (default: the file's stem)"),
    "preset": ("", "`realistic`: start from the realistic world (README); the file's own keys win"),
    "seed": ("", "seed of the run's random generator (car noise, camera, random driver, wind, sensors); required"),
    "duration_s": ("s", "simulated time, at most 3600; required"),
    "rates_hz.physics": ("Hz", "MuJoCo step rate (at most 10000); a multiple of the control rate"),
    "rates_hz.control": ("Hz", "estimator and MPC rate; a multiple of the camera rate"),
    "rates_hz.camera": ("Hz", "camera frame rate"),
    "world.wind.mean_mps": ("m/s", "steady wind, world frame"),
    "world.wind.gust_sd_mps": ("m/s", "turbulence standard deviation per axis (Dryden low-altitude length scales, "
                                      "seeded)"),
    "world.wind.changes": ("", "steps of the mean wind, in time order"),
    "world.wind.changes[].from_s": ("s", "from this time on the mean wind is `mean_mps`"),
    "world.wind.changes[].mean_mps": ("m/s", "the new mean wind, world frame"),
    "world.drag.linear_nspm": ("N/(m/s)", "drag per body axis, linear in airspeed (v - wind)"),
    "world.drag.quadratic_nspm2": ("N/(m/s)^2", "drag per body axis, quadratic in airspeed"),
    "car.start.x_m": ("m", "car start position, x"),
    "car.start.y_m": ("m", "car start position, y"),
    "car.start.yaw_deg": ("deg", "car start heading"),
    "car.start.speed_mps": ("m/s", "car start speed (0 to 60)"),
    "car.program": ("", "piecewise-constant inputs of eq. 3 in time order; zero after the last"),
    "car.program[].until_s": ("s", "end of the step (strictly increasing); required"),
    "car.program[].yaw_rate_dps": ("deg/s", "yaw rate u1"),
    "car.program[].accel_mps2": ("m/s^2", "acceleration u2 (speed is held at >= 0)"),
    "car.random": ("", "a random driver instead of `car.program` (give one or the other): u1 and u2 are "
                   "Ornstein-Uhlenbeck processes drawn from the run's seed, so each trial is a different drive"),
    "car.random.yaw_rate_sd_dps": ("deg/s", "stationary standard deviation of the yaw rate u1"),
    "car.random.accel_sd_mps2": ("m/s^2", "stationary standard deviation of the acceleration u2"),
    "car.random.correlation_s": ("s", "correlation time of both"),
    "car.random.max_speed_mps": ("m/s", "speed held in [0, max]; at 0 the car waits until u2 > 0"),
    "car.random.max_lateral_accel_mps2": ("m/s^2", "lateral acceleration v |u1| at most this (everyday driving "
                                                   "stays under 0.4 g)"),
    "car.process_noise": ("SI^2", "Q = q I on `[x y z yaw v]` per control period"),
    "camera.noise": ("m^2, rad^2", "R = r I on `[x y z yaw]`"),
    "camera.latency_s": ("s", "frames arrive this late, stamped with their capture time"),
    "camera.dropout_prob": ("", "probability that a frame is lost"),
    "camera.fov_half_angle_deg": ("deg", "half-angle of the downward camera's view cone; none sees everywhere"),
    "camera.outlier_prob": ("", "probability that a frame carries a gross error"),
    "camera.outlier_m": ("m", "size of that error (random horizontal direction)"),
    "camera.outages": ("s", "`[from_s, until_s]` intervals in which every frame is lost"),
    "camera.frame": ("", "`world`: the paper's shim (the car's absolute pose + noise); `body`: the car's pose "
                     "relative to the quad's camera, turned into a world pose by the autopilot with its own state "
                     "estimate"),
    "quad.start.x_m": ("m", "quad start position, x (at rest)"),
    "quad.start.y_m": ("m", "quad start position, y"),
    "quad.start.z_m": ("m", "quad start altitude"),
    "quad.start.yaw_deg": ("deg", "quad start heading"),
    "quad.mission.kind": ("", "`track` the car for the whole run, or `land` on its roof"),
    "quad.mission.start_s": ("s", "a landing begins then (tracking until then)"),
    "quad.offset_m": ("m", "where the quad should be relative to the car, world frame"),
    "quad.yaw": ("", "`follow` the car's heading or `hold` the start heading"),
    "quad.rotor_time_constant_s": ("s", "first-order thrust lag per rotor (MuJoCo actuator dynamics); the MPC "
                                        "models it"),
    "quad.model_error.mass": ("", "the plant's mass is nominal x (1 + error); the autopilot keeps nominal"),
    "quad.model_error.inertia": ("", "the plant's inertia is nominal x (1 + error)"),
    "quad.sensing": ("", "the quad's own state estimate as the autopilot receives it; none: the exact state"),
    "quad.sensing.rate_hz": ("Hz", "sample rate (divides the physics rate)"),
    "quad.sensing.latency_s": ("s", "delay of each sample"),
    "quad.sensing.position_sd_m": ("m", "white position noise"),
    "quad.sensing.position_drift_sd_m": ("m", "slowly varying position error (Gauss-Markov), stationary std"),
    "quad.sensing.drift_correlation_s": ("s", "its correlation time"),
    "quad.sensing.velocity_sd_mps": ("m/s", "white velocity noise"),
    "quad.sensing.attitude_sd_rad": ("rad", "white attitude noise"),
    "quad.sensing.rate_sd_rps": ("rad/s", "white body-rate noise"),
    "estimator.kind": ("", "`imm` (an IMM of the `imm_modes`), `paper` (5-state, eqs. 1-11) or `ctra` (7-state)"),
    "estimator.inputs": ("", "`known` hands the car's true program to the `paper` filter and the model predictor "
                             "(the paper's setting)"),
    "estimator.gate_probability": ("", "chi-square gate on the innovation against the (mixture) prior (4 dof); null "
                                       "disables it"),
    "estimator.imm_switch_prob": ("", "per-control-period model switching probability of the IMM"),
    "estimator.history_s": ("s", "how far back an out-of-order frame is applied"),
    "estimator.imm_modes": ("", "the IMM's modes: `cv` constant velocity, `ct` constant turn, `ca` constant "
                                "acceleration, `ctra` both"),
    "predictor.kind": ("", "`model` (the estimator's own extrapolation) or `polynomial` (eq. 12)"),
    "predictor.order": ("", "polynomial order n"),
    "predictor.window_s": ("s", "fitted history L"),
    "predictor.lam": ("", "regularization lambda (physical time units)"),
    "predictor.r": ("", "penalized derivative"),
    "predictor.maneuver_decay_s": ("s", "the model predictor lets the turn rate and acceleration fade with this "
                                        "time constant (Singer); none holds them"),
    "mpc.horizon": ("steps", "prediction horizon P"),
    "mpc.control_horizon": ("steps", "control horizon M (inputs after it are held)"),
    "mpc.position_weight": ("1/m^2", "weights on position error"),
    "mpc.velocity_weight": ("s^2/m^2", "weights on velocity error"),
    "mpc.yaw_weight": ("1/rad^2", "weight on heading error"),
    "mpc.input_weight": ("1/N^2, 1/(N m)^2", "weights on `[dFz, tau_x, tau_y, tau_z]`"),
    "mpc.tilt_limit_deg": ("deg", "soft bound on roll and pitch"),
    "mpc.ceiling_m": ("m", "soft altitude ceiling"),
    "mpc.floor_margin_m": ("m", "soft floor above the car's roof"),
    "mpc.speed_limit_mps": ("m/s", "optional soft bound on each velocity component"),
    "mpc.solver_max_iter": ("", "OSQP iteration limit; a solve that reaches it falls back to the previous plan"),
    "mpc.offset_free": ("", "estimate a constant force disturbance and shift the MPC's target to cancel it"),
    "limits.max_tilt_deg": ("deg", "beyond it the run is `diverged` (flipped)"),
    "limits.min_altitude_m": ("m", "below it the run is `diverged` (hit the ground)"),
    "limits.max_distance_m": ("m", "farther from the target the run is `diverged`"),
    "limits.max_steady_error_m": ("m", "a run whose steady RMSE is above it did not track: status `not_tracking`"),
}  # fmt: skip


def _section(annotation: Any) -> tuple[type[BaseModel] | None, bool]:
    """The section model inside a field's annotation (a section, an optional one, or a tuple of them), and whether
    it is a list of them."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation, False
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if origin in (typing.Union, types.UnionType):
        for a in args:
            model, listed = _section(a)
            if model is not None:
                return model, listed
    if origin is tuple and len(args) == 2 and args[1] is Ellipsis:
        model, _ = _section(args[0])
        return model, model is not None
    return None, False


def leaf_keys(model: type[BaseModel], prefix: str = "") -> list[str]:
    """Every key of ``model`` a scenario file can write, dotted; a section that may be left out (or a list of
    sections) is a key of its own as well as its keys' parent (``car.random``, ``car.program[].until_s``)."""
    keys = []
    for name, info in model.model_fields.items():
        sub, listed = _section(info.annotation)
        if sub is None:
            keys.append(prefix + name)
            continue
        if listed or typing.get_origin(info.annotation) in (typing.Union, types.UnionType):
            keys.append(prefix + name)
        keys += leaf_keys(sub, f"{prefix}{name}{'[]' if listed else ''}.")
    return keys


def unit_of(field: str) -> str:
    """The unit of a dotted field as errors name it (list indices dropped): '' if it has none."""
    parts = [p for p in field.split(".") if not p.isdigit()]
    for i in range(len(parts), 0, -1):  # a list item's key: car.program.2.until_s -> car.program[].until_s
        for key in (".".join(parts[:i]), ".".join(parts[: i - 1]) + "[]." + ".".join(parts[i - 1 :])):
            if key in KEYS:
                return KEYS[key][0]
    return ""


def describe_schema(schema: dict[str, Any]) -> dict[str, Any]:
    """A scenario's JSON schema with every key's meaning and unit (``description``, ``unit``), for editors."""
    defs = schema.get("$defs", {})

    def child(prop: dict[str, Any]) -> tuple[dict[str, Any] | None, bool]:
        """The section schema a property holds, and whether it holds a list of them."""
        if "$ref" in prop:
            return defs.get(prop["$ref"].rsplit("/", 1)[-1]), False
        if prop.get("type") == "array" and isinstance(prop.get("items"), dict):
            section, _ = child(prop["items"])
            return section, section is not None
        for option in prop.get("anyOf", []):
            section, listed = child(option)
            if section is not None:
                return section, listed
        return None, False

    def walk(node: dict[str, Any], prefix: str) -> None:
        for name, prop in node.get("properties", {}).items():
            key = prefix + name
            if key in KEYS:
                unit, meaning = KEYS[key]
                prop["description"] = meaning.replace("`", "") + (f" ({unit})" if unit else "")
                if unit:
                    prop["unit"] = unit
            section, listed = child(prop)
            if section is not None:
                walk(section, key + ("[]." if listed else "."))

    walk(schema, "")
    return schema


def _default(model: type[BaseModel], key: str) -> str:
    """The default of a dotted key as the README shows it."""
    from pydantic_core import PydanticUndefined

    node: Any = model
    info = None
    for part in key.replace("[]", "").split("."):
        info = node.model_fields[part]
        sub, _ = _section(info.annotation)
        node = sub
    assert info is not None
    value = info.default
    if value is PydanticUndefined:
        return "required"
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, BaseModel):
        return ""
    if isinstance(value, tuple):
        return "`[" + ", ".join(_number(v) for v in value) + "]`"
    if isinstance(value, str):
        return f"`{value}`"
    return _number(value)


def _number(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def table(model: type[BaseModel]) -> str:
    """The README's table of scenario keys: key, unit, default and meaning of each."""
    rows = ["| key | unit | default | meaning |", "| --- | --- | --- | --- |"]
    for key in leaf_keys(model):
        unit, meaning = KEYS[key]
        rows.append(f"| `{key}` | {unit} | {_default(model, key)} | {meaning} |")
    return "\n".join(rows)
