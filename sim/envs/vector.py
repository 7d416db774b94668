"""Many worlds of one scenario stepped together: the engine of the vector environment ``quadtrack/Track-v0``
(``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``, ``quadtrack.envs.track.TrackVecEnv``). It
imports no Gymnasium: the env class there wraps it.

Each world is what ``quadtrack.envs.track.TrackEnv`` steps in its ``sensors`` observation and ``thrusts`` / ``ctbr``
action modes, computed over N worlds at once instead of by ``quadtrack.world.plant.Plant``:

- the physics of all N worlds is one ``mujoco.batch.Batch`` (one MjModel, a state row per world with its warm
  start, controls and applied forces: MuJoCo steps the rows in C on its thread pool, the GIL released, bit for bit
  as one MjData per world); collision detection is on in a world only while its quad is low enough to touch
  (``Plant.advance``'s rule), per world (``opt.disableflags`` expanded);
- the car's truth (eq. 3, ``quadtrack.world.car_motion.eq3_step``, with its limits and process noise) is numpy over N;
  its body is placed, and eased onto the truth near the quad, as ``Plant.advance`` does;
- the camera shim (``quadtrack.components.shim.Camera``: its rate, noise growing with the range, latency, dropouts,
  outliers, outages, view cone and frame) is ``Cameras``, numpy over N but for each world's random draws, taken
  from its own stream in ``Camera``'s order; the air (``quadtrack.world.aero.Air``) is each world's own;
- the observation vector, the reward, the limits (terminations) and the truncation at ``duration_s`` are numpy
  over N.

Each world draws its random streams from its own seed as ``quadtrack.loop.build.build`` does (car, camera, driver,
air), and every array operation is the one the single env's code does, in its order, so world i with seed s is
``TrackEnv``'s episode of seed s to the last bit: the same observations, rewards, terminations and truncations
(``tests/test_vec_env.py`` holds it). ``randomize`` maps dotted scenario keys to ranges
(``[lo, hi]``, uniform) or choices (``{choice: [...]}``), drawn per world at each reset from a stream of its seed
apart from the world's own and applied as ``--set`` overrides.

What it cannot step (the scenario is checked when the worlds are made): the rendered camera, the quad's own state
estimate (``quad.sensing``) and other sensors (they sample inside a control period), a car model other than the
unicycle, a fixture the scenario fits (``quadtrack.fixtures``), and a randomized key that changes the compiled model
(the airframe, occluders) or the rates.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from mujoco import batch as mjbatch

from quadtrack.components.shim import FIT_RANGE_M
from quadtrack.contracts import UNLIMITED, QuadTruth
from quadtrack.control.allocation import Allocator
from quadtrack.control.body_rates import RateGains
from quadtrack.errors import ConfigError
from quadtrack.geometry import quat_to_rpy
from quadtrack.loop.build import HORIZON_MARGIN_S
from quadtrack.plugins import fixtures
from quadtrack.scenario import Scenario, apply_overrides, read_yaml, validate
from quadtrack.world.aero import Air
from quadtrack.world.plant import CAR_EASE_S, GEAR_SWITCH_N
from quadtrack.world.scene import (
    CAMERA,
    CAR_JOINTS,
    CAR_ROOF_SITE,
    GEAR_TOUCH,
    QUAD_BODY,
    QUAD_JOINT,
    ROTOR_ACTUATORS,
    car_marker,
    load_model,
    read_airframe,
)

_SERIES_BELOW_SQ = 1e-4  # quadtrack.world.car_motion's switch between sinc's and g's series and closed forms
_CONTACT = int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
_INSTABILITY = (
    int(mujoco.mjtWarning.mjWARN_BADQPOS),
    int(mujoco.mjtWarning.mjWARN_BADQVEL),
    int(mujoco.mjtWarning.mjWARN_BADQACC),
)
NOISE_PERIODS = 64  # the car's process noise is drawn this many control periods at a time (the same stream)
SENSORS_SIZE = 21  # the ``sensors`` observation (quadtrack.envs.track.FIELDS)


@dataclass(frozen=True)
class Draw:
    """One randomized scenario key: a uniform range ``[lo, hi]`` or a choice among ``choices``."""

    key: str
    lo: float = 0.0
    hi: float = 0.0
    choices: tuple[Any, ...] | None = None

    def sample(self, rng: np.random.Generator) -> Any:
        if self.choices is not None:
            return self.choices[int(rng.integers(len(self.choices)))]
        return float(rng.uniform(self.lo, self.hi))

    def extremes(self) -> tuple[Any, ...]:
        return self.choices if self.choices is not None else (self.lo, self.hi)


def parse_randomize(randomize: Mapping[str, Any] | None) -> tuple[Draw, ...]:
    """The ``randomize`` mapping as draws; a malformed entry is a ``ConfigError`` naming its key."""
    draws = []
    for key, spec in dict(randomize or {}).items():
        if isinstance(spec, Mapping) and set(spec) == {"choice"} and isinstance(spec["choice"], (list, tuple)):
            if not spec["choice"]:
                raise ConfigError("choice needs at least one value", source="randomize", field=str(key))
            draws.append(Draw(str(key), choices=tuple(spec["choice"])))
            continue
        ok = isinstance(spec, (list, tuple)) and len(spec) == 2
        ok = ok and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in spec)
        if not ok or not (math.isfinite(spec[0]) and math.isfinite(spec[1])) or spec[0] > spec[1]:
            raise ConfigError(
                f"expected a range [lo, hi] (lo <= hi, finite) or {{choice: [...]}}, got {spec!r}",
                source="randomize",
                field=str(key),
            )
        draws.append(Draw(str(key), float(spec[0]), float(spec[1])))
    return tuple(draws)


def _override(key: str, value: Any) -> str:
    """``key=value`` with the value written as YAML reads it back (a flow-style scalar or list)."""
    import yaml

    return f"{key}={yaml.safe_dump(value, default_flow_style=True).strip().removesuffix('...').strip()}"


class Scenarios:
    """The scenario of each world's episode: the base one, or with the randomized keys drawn for it."""

    def __init__(
        self, scenario: str | Path | Scenario, overrides: Sequence[str], randomize: Mapping[str, Any] | None
    ) -> None:
        self.draws = parse_randomize(randomize)
        if isinstance(scenario, Scenario):
            if overrides or self.draws:
                raise ValueError("overrides and randomize apply to a scenario file, not to a loaded Scenario")
            self.base, self._data, self._path = scenario, None, None
        else:
            self._path = Path(scenario)
            self._data = read_yaml(self._path)
            if not isinstance(self._data, dict):
                raise ConfigError("a scenario must be a mapping of keys", source=str(self._path))
            self.overrides = list(overrides)
            self.base = self._make(())
        for draw in self.draws:  # each end of each range, each choice: valid, and steppable by the worlds
            for value in draw.extremes():
                try:
                    check(self._make((_override(draw.key, value),)), self.base)
                except ConfigError as exc:
                    raise ConfigError(f"{value!r}: {exc.detail}", source="randomize", field=draw.key) from None

    def _make(self, drawn: Sequence[str]) -> Scenario:
        assert self._path is not None and self._data is not None
        data = apply_overrides(copy.deepcopy(self._data), [*self.overrides, *drawn])
        source = str(self._path) if not self.overrides and not drawn else f"{self._path} (with --set)"
        return validate(data, source, default_name=self._path.stem, base_dir=str(self._path.resolve().parent))

    def draw(self, seed: int) -> tuple[Scenario, tuple[str, ...]]:
        """The scenario of an episode of ``seed`` and the overrides drawn for it (none without ``randomize``)."""
        if not self.draws:
            return self.base, ()
        rng = np.random.default_rng([seed, 0x52414E44])  # apart from the world's own streams (factory.build's)
        drawn = tuple(_override(d.key, d.sample(rng)) for d in self.draws)
        return self._make(drawn), drawn


def check(scenario: Scenario, base: Scenario | None = None) -> None:
    """A ``ConfigError`` naming what the worlds cannot step in ``scenario`` (or what differs from ``base`` that
    they must share)."""
    problems: list[tuple[str | None, str]] = []
    if scenario.camera.kind != "shim":
        problems.append(("camera.kind", "the vector env steps the camera shim only"))
    if scenario.quad.sensing is not None:
        problems.append(("quad.sensing", "the vector env steps the exact state measurement only"))
    if getattr(scenario, "sensors", None):  # (a scenario section newer than some trees)
        problems.append(("sensors", "the vector env steps no further sensors"))
    if getattr(scenario.car, "kind", "unicycle") != "unicycle":
        problems.append(("car.kind", "the vector env steps the unicycle only"))
    for cls in fixtures():  # an object the scenario puts in the world, by the car key that asks for it
        asked = [key for key in getattr(cls, "car_keys", {}) if getattr(scenario.car, key, None) is not None]
        if asked:
            problems.append((f"car.{asked[0]}", f"the vector env steps no fixture ({cls.__name__})"))
    if base is not None:
        if scenario.rates_hz != base.rates_hz:
            problems.append(("rates_hz", "every world must run the same rates"))
        if scenario.quad.airframe_changes() != base.quad.airframe_changes():
            problems.append(("quad", "every world must fly the same airframe (its compiled model)"))
        if scenario.world.occluders != base.world.occluders:
            problems.append(("world.occluders", "every world must have the same occluders (its compiled model)"))
    if problems:
        raise ConfigError(problems[0][1], field=problems[0][0], problems=problems)


def _weights(h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``truth_motion._weights`` over an array: sinc(h) and g(h), by their series below the switch."""
    h2 = h * h
    sinc = 1.0 - h2 / 6.0 * (1.0 - h2 / 20.0)
    lateral = h / 3.0 * (1.0 - h2 / 10.0 * (1.0 - h2 / 28.0))
    far = h2 >= _SERIES_BELOW_SQ
    if far.any():
        hf, h2f = h[far], h2[far]
        sin = np.sin(hf)
        sinc[far] = sin / hf
        lateral[far] = (sin - hf * np.cos(hf)) / h2f
    return sinc, lateral


def eq3_steps(
    x: np.ndarray,
    y: np.ndarray,
    yaw: np.ndarray,
    v: np.ndarray,
    yaw_rate: np.ndarray,
    accel: np.ndarray,
    dt: float,
    max_speed: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``truth_motion.eq3_step`` over arrays (the same operations, element by element)."""
    v = np.where(v < 0.0, 0.0, np.where(v > max_speed, max_speed, v))
    v_end = v + accel * dt
    ramp = np.full(v.shape, dt)
    held = np.zeros(v.shape)
    stop = v_end < 0.0
    top = ~stop & (v_end > max_speed)
    if stop.any():
        ramp[stop] = v[stop] / -accel[stop]
        v_end[stop] = 0.0
    if top.any():
        ramp[top] = (max_speed[top] - v[top]) / accel[top]
        held[top] = v_end[top] = max_speed[top]
    h = 0.5 * yaw_rate * ramp
    sinc, lateral = _weights(h)
    mid = yaw + h
    along = (v + 0.5 * accel * ramp) * ramp * sinc
    c, s = np.cos(mid), np.sin(mid)
    if not accel.any():
        dx, dy = along * c, along * s
    else:
        across = 0.5 * accel * ramp * ramp * lateral
        plain = accel == 0.0
        dx = np.where(plain, along * c, along * c - across * s)
        dy = np.where(plain, along * s, along * s + across * c)
    rest = dt - ramp
    cruise = (held > 0.0) & (rest > 0.0)
    if cruise.any():
        hc = 0.5 * yaw_rate[cruise] * rest[cruise]
        mid_c = yaw[cruise] + yaw_rate[cruise] * ramp[cruise] + hc
        length = held[cruise] * rest[cruise] * _weights(hc)[0]
        dx[cruise] += length * np.cos(mid_c)
        dy[cruise] += length * np.sin(mid_c)
    return x + dx, y + dy, yaw + yaw_rate * dt, v_end


def drive_inputs_n(
    speed: np.ndarray, yaw_rate: np.ndarray, accel: np.ndarray, max_speed: np.ndarray, lateral: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``truth_motion.drive_inputs`` over arrays (``lateral`` inf: unbounded)."""
    standing = (speed <= 0.0) & (accel <= 0.0)
    accel = np.where((speed >= max_speed) & (accel > 0.0), 0.0, accel)
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = lateral / speed
    moving = speed > 0.0
    yaw_rate = np.where(moving & (yaw_rate > bound), bound, np.where(moving & (yaw_rate < -bound), -bound, yaw_rate))
    return np.where(standing, 0.0, yaw_rate), np.where(standing, 0.0, accel)


def wrap_angles_exact(angle: np.ndarray) -> np.ndarray:
    """``geometry.wrap_angle`` (IEEE remainder by 2 pi, -pi as pi) over an array, to the bit: one subtraction of
    2 pi is exact within 3 pi (Sterbenz), the rest by ``math.remainder``."""
    two_pi = 2.0 * math.pi
    a = np.where(angle > math.pi, angle - two_pi, np.where(angle < -math.pi, angle + two_pi, angle))
    far = np.abs(angle) >= 3.0 * math.pi
    if far.any():
        a[far] = [math.remainder(float(x), two_pi) for x in angle[far]]
    return np.where(a == -math.pi, math.pi, a)


class Cameras:
    """The camera shim (``quadtrack.components.shim.Camera``) of N worlds: its rate, random draws (each world's own
    stream, in the order ``Camera._draw`` draws them), view cone, dropouts, outages, noise growing with the range,
    frame, outliers and latency queue, as arrays."""

    def __init__(self, n: int, rates: Any, marker_height_m: float) -> None:
        self.n = n
        self.every, self.control_dt = rates.control_per_camera, rates.control_dt
        self.period = rates.control_per_camera * rates.control_dt
        self.target = np.array([0.0, 0.0, marker_height_m])
        self.rng: list[np.random.Generator | None] = [None] * n
        self.frames = np.zeros(n, dtype=np.int64)
        self.noise = np.zeros(n)
        self.range_noise = np.zeros((n, 4))  # [across, across, depth, yaw]
        self.latency = np.zeros(n)
        self.dropout = np.zeros(n)
        self.outlier_prob = np.zeros(n)
        self.outlier_m = np.zeros(n)
        self.cos_fov = np.full(n, np.nan)  # nan: no view cone
        self.body = np.zeros(n, dtype=bool)  # frames in the camera's frame
        self.outages: list[tuple[tuple[float, float], ...]] = [()] * n
        self.size = 2  # the queue's room per world
        self.queue_z = np.zeros((n, self.size, 4))
        self.queue_capture = np.zeros((n, self.size))
        self.queue_due = np.zeros((n, self.size))
        self.head = np.zeros(n, dtype=np.int64)
        self.count = np.zeros(n, dtype=np.int64)

    def reset(self, i: int, config: Any, rng: np.random.Generator) -> None:
        self.rng[i] = rng
        self.frames[i] = 0
        self.noise[i] = config.noise
        across, depth, yaw = config.range_noise
        self.range_noise[i] = (across, across, depth, yaw)
        self.latency[i] = config.latency_s
        self.dropout[i], self.outlier_prob[i], self.outlier_m[i] = (
            config.dropout_prob,
            config.outlier_prob,
            config.outlier_m,
        )
        half = config.fov_half_angle_deg
        self.cos_fov[i] = math.nan if half is None else math.cos(math.radians(half))
        self.body[i] = config.frame == "body"
        self.outages[i] = tuple(config.outages)
        need = math.ceil(config.latency_s / self.period) + 2
        if need > self.size:  # more room: each world's queue laid out from its head, then extended
            grow = need - self.size
            order = (self.head[:, None] + np.arange(self.size)) % self.size
            self.queue_z = np.pad(np.take_along_axis(self.queue_z, order[:, :, None], 1), ((0, 0), (0, grow), (0, 0)))
            self.queue_capture = np.pad(np.take_along_axis(self.queue_capture, order, 1), ((0, 0), (0, grow)))
            self.queue_due = np.pad(np.take_along_axis(self.queue_due, order, 1), ((0, 0), (0, grow)))
            self.head[:] = 0
            self.size = need
        self.head[i] = self.count[i] = 0

    def needs_rotation(self, ids: np.ndarray) -> np.ndarray:
        """Which worlds' frames need the camera's orientation: a view cone, or frames in the camera's frame."""
        return np.asarray(~np.isnan(self.cos_fov[ids]) | self.body[ids])

    def due(self, ids: np.ndarray, t: np.ndarray) -> np.ndarray:
        """Which of the worlds take a picture at ``t`` (``Camera.next_sample_s``)."""
        return np.asarray((self.frames[ids] * self.every) * self.control_dt <= t + 1e-9)

    def sample(
        self,
        ids: np.ndarray,
        t: np.ndarray,
        car_position: np.ndarray,
        car_yaw: np.ndarray,
        camera_position: np.ndarray,
        camera_rotation: np.ndarray,
        quad_yaw: np.ndarray,
    ) -> None:
        """``Camera.sample`` of the worlds ``ids`` at their times ``t``, from the car's pose and the camera's."""
        m = ids.size
        self.frames[ids] += 1
        unit = np.empty((m, 4))
        draws = np.empty((m, 3))
        streams = self.rng
        for j, i in enumerate(ids.tolist()):
            rng = streams[i]
            assert rng is not None
            rng.standard_normal(out=unit[j])  # Camera._draw's normal(0, 1, 4): 0 + 1 z is z
            rng.random(out=draws[j])  # dropped, outlier, and the outlier's direction: Camera._draw's order
        dropped = draws[:, 0] < self.dropout[ids]
        outlier = draws[:, 1] < self.outlier_prob[ids]
        direction = -math.pi + (math.pi - -math.pi) * draws[:, 2]  # Generator.uniform(-pi, pi)
        ray = car_position - camera_position
        dist = np.sqrt(ray[:, 0] * ray[:, 0] + ray[:, 1] * ray[:, 1] + ray[:, 2] * ray[:, 2])
        axis = -camera_rotation[:, :, 2]
        cos_fov = self.cos_fov[ids]
        with np.errstate(invalid="ignore", divide="ignore"):
            along = (axis[:, 0] * ray[:, 0] + axis[:, 1] * ray[:, 1] + axis[:, 2] * ray[:, 2]) / dist
            visible = np.isnan(cos_fov) | ((dist > 0) & (along >= cos_fov))
        lost = dropped.copy()
        for j, i in enumerate(ids.tolist()):
            if self.outages[i]:
                lost[j] |= any(start <= t[j] < end for start, end in self.outages[i])
        keep = visible & ~lost
        if not keep.any():
            return
        k = np.flatnonzero(keep)
        ids, t = ids[k], t[k]
        car, cam, rot = car_position[k], camera_position[k], camera_rotation[k]
        seen = car + self.target - cam
        r = np.sqrt(seen[:, 0] * seen[:, 0] + seen[:, 1] * seen[:, 1] + seen[:, 2] * seen[:, 2])
        grow = self.range_noise[ids] * (np.minimum(r, FIT_RANGE_M) ** 2)[:, None]
        variance = self.noise[ids][:, None] + grow * grow
        noise = unit[k] * np.sqrt(variance)
        z = np.empty((k.size, 4))
        z[:, 0:3] = car + noise[:, 0:3]
        yaw = car_yaw[k] + noise[:, 3]
        body = self.body[ids]
        if body.any():
            d = car - cam  # R^T d, as numpy's 3 x 3 product sums it
            relative = rot[:, 0, :] * d[:, [0]] + rot[:, 1, :] * d[:, [1]] + rot[:, 2, :] * d[:, [2]]
            z[body, 0:3] = relative[body] + noise[body, 0:3]
            yaw = np.where(body, car_yaw[k] - quad_yaw[k] + noise[:, 3], yaw)
        z[:, 3] = wrap_angles_exact(yaw)
        gross = outlier[k]
        if gross.any():
            size, angle = self.outlier_m[ids][gross], direction[k][gross]
            z[gross, 0] += size * np.cos(angle)
            z[gross, 1] += size * np.sin(angle)
            z[gross, 2] += size * 0.0
        slot = (self.head[ids] + self.count[ids]) % self.size
        self.queue_z[ids, slot] = z
        self.queue_capture[ids, slot] = t
        self.queue_due[ids, slot] = t + self.latency[ids]
        self.count[ids] += 1

    def read(self, ids: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``Camera.read``: which worlds get a frame now (the oldest due), its z and its capture time."""
        head = self.head[ids]
        ready = (self.count[ids] > 0) & (self.queue_due[ids, head] <= t + 1e-9)
        z, capture = self.queue_z[ids, head], self.queue_capture[ids, head]
        got = ids[ready]
        self.head[got] = (self.head[got] + 1) % self.size
        self.count[got] -= 1
        return ready, z, capture


def _stream(seed: int, k: int) -> np.random.Generator:
    """The k-th stream ``factory.build`` spawns from ``default_rng(seed)`` (car 0, camera 1, driver 2, air 3),
    made alone."""
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(k,))))


def _segments(segments: Sequence[Any]) -> np.ndarray:
    """A program's segments as (3, S): their ends, yaw rates and accelerations."""
    return np.array(
        [[g.until_s for g in segments], [g.yaw_rate_rps for g in segments], [g.accel_mps2 for g in segments]]
    )


@dataclass(frozen=True, eq=False)
class _Fixed:
    """What a world takes from its scenario whatever its seed: the written program (None: a random drive), the
    car's limits, start and noise, still air, the run's limits (cos of the tilt, altitude, distance), the offset,
    the control steps and the quad's start pose."""

    program: np.ndarray | None
    limited: bool
    vmax: float
    lateral: float
    car_start: np.ndarray
    sigma: float
    still: bool
    limits: tuple[float, float, float]
    offset: np.ndarray
    steps: int
    quad_pose: np.ndarray


class Worlds:
    """N worlds of a scenario (the module's docstring says what each is). ``reset(ids, seeds)`` starts episodes,
    ``step(actions)`` steps every world not done; each returns what ``TrackEnv`` would, per world."""

    def __init__(
        self,
        num_envs: int,
        scenario: str | Path | Scenario,
        overrides: Sequence[str] = (),
        action: str = "thrusts",
        randomize: Mapping[str, Any] | None = None,
        error_weight: float = 1.0,
        effort_weight: float = 0.1,
        crash_penalty: float = 100.0,
        max_rates_rps: tuple[float, float, float] = (3.0, 3.0, 1.5),
        rate_gains: RateGains | None = None,
        nthread: int | None = None,
    ) -> None:
        if num_envs < 1:
            raise ValueError(f"num_envs must be at least 1, got {num_envs}")
        if action not in ("thrusts", "ctbr"):
            raise ValueError(f"the vector env's action must be 'thrusts' or 'ctbr', got {action!r}")
        self.n = n = int(num_envs)
        self.action = action
        self.scenarios = Scenarios(scenario, overrides, randomize)
        base = self.scenarios.base
        check(base)
        self.error_weight, self.effort_weight, self.crash_penalty = error_weight, effort_weight, crash_penalty
        self.rate_gains = rate_gains or RateGains()
        self.max_rates = np.asarray(max_rates_rps, dtype=float)
        self.rates = rates = base.rates_hz.to_config()
        self.dt, self.substeps = rates.control_dt, rates.physics_per_control
        self.model = model = load_model(
            rates.physics_hz, changes=base.quad.airframe_changes(), occluders=base.world.occluders
        )
        nominal = base.quad.airframe_changes().__class__(rotor_time_constant_s=base.quad.rotor_time_constant_s)
        self.airframe = af = read_airframe(load_model(rates.physics_hz, changes=nominal))
        self.allocator = Allocator(af)
        self._inverse = np.ascontiguousarray(np.broadcast_to(self.allocator.inverse, (n, 4, 4)))
        self._hover = np.full(4, af.weight_n / 4)
        self._range = af.thrust_max_n - af.thrust_min_n
        self._sum_lo, self._sum_hi = float(np.sum(af.thrust_min_n)), float(np.sum(af.thrust_max_n))
        self._inertia = np.asarray(af.inertia_kgm2, dtype=float)
        self._gains = self.rate_gains.vector
        threads = 0 if nthread is None else int(nthread)
        self.batch = b = mjbatch.Batch(model, n, nthread=threads if threads > 0 else min(2, n))
        self._hover_key = int(model.key("hover").id)
        quad_q = int(model.joint(QUAD_JOINT).qposadr[0])
        quad_v = int(model.joint(QUAD_JOINT).dofadr[0])
        car_q = int(model.joint(CAR_JOINTS[0]).qposadr[0])
        car_v = int(model.joint(CAR_JOINTS[0]).dofadr[0])
        self._qpos, self._qvel = b.bind("qpos"), b.bind("qvel")
        self._quad_q, self._quad_v, self._car_q, self._car_v = quad_q, quad_v, car_q, car_v
        self._ctrl = b.bind("ctrl")
        self._rotors = np.array([model.actuator(a).id for a in ROTOR_ACTUATORS])
        self._lagged = [int(model.actuator_actadr[i]) for i in self._rotors if model.actuator_actadr[i] >= 0]
        self._act = b.bind("act") if model.na else None
        self._xfrc = b.bind("xfrc_applied")
        self._quad_body = int(model.body(QUAD_BODY).id)
        self._touch = np.array([model.sensor(s).adr[0] for s in GEAR_TOUCH])
        self._flags = b.expand("opt.disableflags")
        self._base_flags = int(model.opt.disableflags)
        self._contact_height = float(model.site(CAR_ROOF_SITE).pos[2]) + 0.35  # Plant._contact_height_m
        self.marker_height = car_marker(model)[0]
        cam = model.camera(CAMERA).id
        self._mount_pos, self._mount_quat = model.cam_pos[cam].copy(), model.cam_quat[cam].copy()
        # per world: the episode's scenario, seed, clock, limits, car truth and body, camera, air, latest frame
        self.scenario: list[Scenario] = [base] * n
        self.drawn: list[tuple[str, ...]] = [()] * n
        self.seed = np.zeros(n, dtype=np.int64)
        self.k = np.zeros(n, dtype=np.int64)  # control steps done
        self.steps = np.zeros(n, dtype=np.int64)  # the episode's control steps (duration)
        self.offset = np.zeros((n, 3))
        self.cos_tilt = np.zeros(n)
        self.min_alt = np.zeros(n)
        self.max_dist = np.zeros(n)
        self.car = np.zeros((5, n))  # x, y, z, yaw (continuous), v
        self.car_steps = np.zeros(n, dtype=np.int64)  # physics steps the car has driven
        self.body_xy = np.zeros((n, 2))  # the car body's place (MuJoCo's joints)
        self.vmax = np.full(n, math.inf)
        self.lateral = np.full(n, math.inf)
        self.limited = np.zeros(n, dtype=bool)
        self.sigma = np.zeros(n)
        self._noise = np.zeros((n, NOISE_PERIODS, self.substeps, 4))
        self._noise_at = np.zeros(n, dtype=np.int64)
        self._car_rng: list[np.random.Generator | None] = [None] * n
        self._ends = np.full((n, 1), math.inf)  # the program's segment ends, padded with inf
        self._inputs = np.zeros((2, n, 1))  # its yaw rates and accelerations
        self._segment = np.zeros(n, dtype=np.int64)
        self.cameras = Cameras(n, rates, self.marker_height)
        self.air: list[Air | None] = [None] * n
        self.windy = np.zeros(n, dtype=bool)
        self._cache: dict[int, tuple[Scenario, _Fixed]] = {}
        self.frame_seen = np.zeros(n, dtype=bool)
        self.frame_z = np.zeros((n, 4))
        self.frame_t = np.zeros(n)
        self.obs = np.zeros((n, SENSORS_SIZE))
        self.error = np.zeros(n)
        self.status = np.array(["ok"] * n, dtype=object)
        self._all = np.arange(n)

    # -- episodes ----------------------------------------------------------------------------------------------
    def reset(self, ids: np.ndarray, seeds: Sequence[int]) -> None:
        """Start an episode of seed ``seeds[j]`` in world ``ids[j]``; its first observation is in ``obs``."""
        ids = np.asarray(ids, dtype=np.int64)
        if not ids.size:
            return
        rates = self.rates
        self.batch.reset(ids.astype(np.int32), keyframe=self._hover_key)
        if self._act is not None and self._lagged:  # rotors with a lag start spun up (World.reset_to_keyframe)
            for adr, rotor in zip(self._lagged, self._rotors, strict=False):
                self._act[ids, adr] = self._ctrl[ids, rotor]
        for i, seed in zip(ids.tolist(), seeds, strict=True):
            scenario, drawn = self.scenarios.draw(int(seed))
            self.scenario[i], self.drawn[i], self.seed[i] = scenario, drawn, int(seed)
            fixed = self._fixed(scenario)
            car_rng, camera_rng = _stream(int(seed), 0), _stream(int(seed), 1)
            c = scenario.car
            if fixed.program is None:  # a random drive: drawn from the world's driver stream
                driver_rng = _stream(int(seed), 2)
                program = c.to_program(scenario.duration_s + HORIZON_MARGIN_S, rates.control_dt, driver_rng)
                self._set_program(i, _segments(program.segments))
            else:
                self._set_program(i, fixed.program)
            self.limited[i], self.vmax[i], self.lateral[i] = fixed.limited, fixed.vmax, fixed.lateral
            self.car[:, i] = fixed.car_start
            self.car_steps[i] = 0
            self.sigma[i] = fixed.sigma
            self._car_rng[i] = car_rng
            self._noise_at[i] = NOISE_PERIODS  # drawn at the first period
            self.cameras.reset(i, scenario.camera, camera_rng)
            self.air[i] = None if fixed.still else Air(scenario.world, _stream(int(seed), 3))
            self.windy[i] = not fixed.still
            self.cos_tilt[i], self.min_alt[i], self.max_dist[i] = fixed.limits
            self.offset[i] = fixed.offset
            self.steps[i] = fixed.steps
            self._qpos[i, self._quad_q : self._quad_q + 7] = fixed.quad_pose
            self._qvel[i, self._quad_v : self._quad_v + 6] = 0.0
        self.k[ids] = 0
        self._place_car(ids, None)
        self.frame_seen[ids] = False
        self.frame_z[ids] = 0.0
        self.frame_t[ids] = 0.0
        self.status[ids] = "ok"
        self._xfrc[ids] = 0.0
        self.batch.forward(ids.astype(np.int32))  # World.set_quad_pose's mj_forward
        quad = self._quad(ids)
        self.error[ids] = self._target_error(ids, quad)
        self.obs[ids] = self._observe(ids, quad)

    def _set_program(self, i: int, program: np.ndarray) -> None:
        """World ``i``'s program: its segments' ends, yaw rates and accelerations, (3, S)."""
        size = max(1, program.shape[1])
        if size > self._ends.shape[1]:  # room for the longest program so far
            grow = size - self._ends.shape[1]
            self._ends = np.pad(self._ends, ((0, 0), (0, grow)), constant_values=math.inf)
            self._inputs = np.pad(self._inputs, ((0, 0), (0, 0), (0, grow)))
        count = program.shape[1]
        self._ends[i, count:] = math.inf
        self._inputs[:, i, count:] = 0.0
        self._ends[i, :count] = program[0]
        self._inputs[:, i, :count] = program[1:3]
        self._segment[i] = 0

    def _fixed(self, scenario: Scenario) -> _Fixed:
        """What a world takes from its scenario whatever its seed (kept for the base scenario)."""
        cached = self._cache.get(id(scenario))
        if cached is not None and cached[0] is scenario:
            return cached[1]
        c = scenario.car
        limits = c.limits()
        limited = limits != UNLIMITED
        lateral = limits.max_lateral_accel_mps2
        config = scenario.limits.to_config()
        q = scenario.quad.start
        half = 0.5 * math.radians(q.yaw_deg)
        fixed = _Fixed(
            program=None
            if c.random is not None
            else _segments(c.to_program(0.0, 1.0, np.random.default_rng(0)).segments),
            limited=limited,
            vmax=limits.max_speed_mps if limited else math.inf,
            lateral=math.inf if lateral is None else lateral,
            car_start=c.start_state(),
            sigma=math.sqrt(c.process_noise / self.substeps) if c.process_noise > 0 else 0.0,
            still=scenario.world.still,
            limits=(math.cos(math.radians(config.max_tilt_deg)), config.min_altitude_m, config.max_distance_m),
            offset=np.array(scenario.quad.offset_m, dtype=float),
            steps=round(scenario.duration_s * self.rates.control_hz),
            quad_pose=np.array([q.x_m, q.y_m, q.z_m, math.cos(half), 0.0, 0.0, math.sin(half)]),
        )
        if scenario is self.scenarios.base:
            self._cache[id(scenario)] = (scenario, fixed)
        return fixed

    # -- a control step ----------------------------------------------------------------------------------------
    def thrusts(self, ids: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """The rotor thrusts (unclipped) each world's action asks for (``TrackEnv._command``)."""
        af = self.airframe
        a = actions.astype(float)
        if self.action == "thrusts":
            return af.thrust_min_n + 0.5 * (a + 1.0) * (af.thrust_max_n - af.thrust_min_n)
        lo, hi = self._sum_lo, self._sum_hi
        rates = np.clip(a[:, 1:4], -self.max_rates, self.max_rates)
        omega = self.obs[ids, 9:12]  # the measured body rates the policy flew on
        wrench = np.empty((ids.size, 4))
        wrench[:, 0] = lo + 0.5 * (a[:, 0] + 1.0) * (hi - lo)
        inertia = self._inertia
        j_omega = inertia * omega
        gyro = np.empty((ids.size, 3))  # omega x J omega, as np.cross computes it
        gyro[:, 0] = omega[:, 1] * j_omega[:, 2] - omega[:, 2] * j_omega[:, 1]
        gyro[:, 1] = omega[:, 2] * j_omega[:, 0] - omega[:, 0] * j_omega[:, 2]
        gyro[:, 2] = omega[:, 0] * j_omega[:, 1] - omega[:, 1] * j_omega[:, 0]
        wrench[:, 1:4] = inertia * (self._gains * (rates - omega)) + gyro
        return np.matmul(self._inverse[: ids.size], wrench[:, :, None])[:, :, 0]

    def step(self, ids: np.ndarray, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """One control period of the worlds ``ids`` under ``actions`` (one row each): their observations, rewards,
        terminations and truncations (``TrackEnv.step``'s)."""
        n_ids = ids.size
        obs = np.zeros((n_ids, SENSORS_SIZE))
        reward = np.zeros(n_ids)
        terminated = np.zeros(n_ids, dtype=bool)
        truncated = np.zeros(n_ids, dtype=bool)
        if not n_ids:
            return obs, reward, terminated, truncated
        actions = np.asarray(actions)
        if actions.shape != (n_ids, 4):
            raise ValueError(f"actions must be ({n_ids}, 4), got {actions.shape}")
        requested = self.thrusts(ids, actions)
        good = np.isfinite(requested.sum(axis=1))
        bad = ids[~good]
        if bad.size:  # a command no rotor can take: nothing is sent, the episode ends in error
            self.status[bad] = "error"
            terminated[~good] = True
            obs[~good] = self.obs[bad]
            reward[~good] = -(self.error_weight * self.error[bad]) - self.crash_penalty
        go = ids[good]
        if go.size:
            applied = np.clip(requested[good], self.airframe.thrust_min_n, self.airframe.thrust_max_n)
            effort = np.mean(((applied - self._hover) / self._range) ** 2, axis=1)
            self._advance(go, applied)
            quad = self._quad(go)
            error = self._target_error(go, quad)
            ended = self.k[go] >= self.steps[go]
            lost = np.zeros(go.size, dtype=bool)
            live = ~ended
            if live.any():
                lost[live] = self._violated(go[live], quad, live)
            seen = ~lost
            vectors = self.obs[go].copy()
            if seen.any():
                vectors[seen] = self._observe(go[seen], {k: v[seen] for k, v in quad.items()})
            self.obs[go] = vectors
            self.error[go] = error
            self.status[go[ended]] = "ok"
            obs[good] = vectors
            terminated[good] = lost
            truncated[good] = ended
            reward[good] = -(self.error_weight * error + self.effort_weight * effort) - np.where(
                lost, self.crash_penalty, 0.0
            )
        return obs, reward, terminated, truncated

    def _advance(self, ids: np.ndarray, applied: np.ndarray) -> None:
        """``Plant.actuate`` and ``Plant.advance`` of the worlds ``ids``: the air, the contacts' switch, the car's
        truth over the period and its body's velocity, MuJoCo's physics steps, the body placed."""
        self._ctrl[ids[:, None], self._rotors] = applied
        z = self._qpos[ids, self._quad_q + 2]
        for i in ids[self.windy[ids]].tolist():
            air = self.air[i]
            if air is not None:
                quad = self._quad_truth(i)
                air.advance(int(self.k[i]) * self.dt, self.dt, quad.position_m, quad.velocity_mps)
                self._xfrc[i, self._quad_body, 0:3] = air.drag_force(quad.velocity_mps, quad.quat_wxyz)
        near = z < self._contact_height
        self._flags[ids] = np.where(near, self._base_flags & ~_CONTACT, self._base_flags | _CONTACT)
        car = self.car
        start = car[[0, 1, 2, 3]][:, ids].copy()
        v_before = car[4, ids].copy()
        yaw_before = car[3, ids].copy()
        self._drive(ids)
        end = car[[0, 1, 2, 3]][:, ids]
        rate = (end - start) / self.dt
        eased: np.ndarray | None = None
        if near.any():
            vb = np.stack([v_before * np.cos(yaw_before), v_before * np.sin(yaw_before)])
            va = np.stack([car[4, ids] * np.cos(car[3, ids]), car[4, ids] * np.sin(car[3, ids])])
            mean = 0.5 * (vb + va)
            body = self.body_xy[ids].T
            offset = end[0:2] - body - mean * self.dt
            rate_near = mean + offset / max(CAR_EASE_S, self.dt)
            rate[0:2] = np.where(near, rate_near, rate[0:2])
            eased = np.where(near, body + rate[0:2] * self.dt, end[0:2]).T
        self._qvel[ids, self._car_v] = rate[0]
        self._qvel[ids, self._car_v + 1] = rate[1]
        self._qvel[ids, self._car_v + 2] = rate[3]
        ids32 = ids.astype(np.int32)
        if ids.size == self.n:
            self.batch.step(nstep=self.substeps)
        else:
            self.batch.step(ids32, nstep=self.substeps)
        self.k[ids] += 1
        self._place_car(ids, eased)

    def _drive(self, ids: np.ndarray) -> None:
        """The car's truth over one control period (``UnicycleCar.advance``), physics step by physics step. A world
        without process noise adds zeros (the same numbers: its speed is in its bounds already).

        A world whose inputs hold over the period (no segment ends inside it), without limits and not braking
        (its speed can reach neither 0 nor a top speed) takes the same operations with the terms that do not
        change over the period computed once; the others take ``eq3_steps`` at each physics step."""
        car, dt, n = self.car, self.rates.physics_dt, self.substeps
        steps = self.car_steps[ids]
        segment = self._segment[ids]
        ends = self._ends[ids]
        rows = np.arange(ids.size)
        t0 = steps * dt
        while True:  # the segment in force at the period's start (CarProgram.inputs_at's bisect)
            passed = ends[rows, segment] <= t0
            if not passed.any():
                break
            segment = segment + passed
        yaw_rate, accel = self._inputs[0, ids, segment], self._inputs[1, ids, segment]
        noise = self._period_noise(ids).transpose(1, 2, 0).copy()  # (substeps, 4, worlds)
        fast = ~self.limited[ids] & (accel >= 0.0) & (ends[rows, segment] > (steps + (n - 1)) * dt)
        x, y, yaw, v = car[0, ids], car[1, ids], car[3, ids], car[4, ids]
        if fast.all():
            x, y, yaw, v = self._drive_held(x, y, yaw, v, yaw_rate, accel, noise)
        else:
            f = np.flatnonzero(fast)
            if f.size:
                x[f], y[f], yaw[f], v[f] = self._drive_held(
                    x[f], y[f], yaw[f], v[f], yaw_rate[f], accel[f], noise[:, :, f]
                )
            s = np.flatnonzero(~fast)
            x[s], y[s], yaw[s], v[s], segment[s] = self._drive_general(
                ids[s], x[s], y[s], yaw[s], v[s], steps[s], segment[s], noise[:, :, s]
            )
        car[0, ids], car[1, ids], car[3, ids], car[4, ids] = x, y, yaw, v
        self.car_steps[ids] = steps + n
        self._segment[ids] = segment

    def _drive_held(
        self,
        x: np.ndarray,
        y: np.ndarray,
        yaw: np.ndarray,
        v: np.ndarray,
        yaw_rate: np.ndarray,
        accel: np.ndarray,
        noise: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``eq3_step`` over the period with inputs held, no limits and no braking (so the speed ramps over every
        physics step), all physics steps at once: the heading, the speed and the position are running sums of
        their increments and noise, added one after the other in the scalar code's order (``np.cumsum`` adds in
        sequence), and each step's displacement comes from the heading and speed at its start. A world whose
        speed the noise takes below 0 (where the speed is held at 0) is stepped one physics step at a time."""
        dt, n = self.rates.physics_dt, self.substeps
        h = 0.5 * yaw_rate * dt
        sinc, lateral = _weights(h)
        seq = np.empty((2 * n + 1, x.size))
        yaws = _running(seq, yaw, yaw_rate * dt, noise[:, 2])[0::2]  # the heading after 0, 1, ... n physics steps
        speeds = _running(seq, v, accel * dt, noise[:, 3])[0::2]
        mid = yaws[:-1] + h
        along = (speeds[:-1] + 0.5 * accel * dt) * dt * sinc
        c, s = np.cos(mid), np.sin(mid)
        if accel.any():  # across is 0 where accel is: along * c less 0 is along * c
            across = 0.5 * accel * dt * dt * lateral
            dx, dy = along * c - across * s, along * s + across * c
        else:
            dx, dy = along * c, along * s
        x_end = _running(seq, x, dx, noise[:, 0])[-1]
        y_end = _running(seq, y, dy, noise[:, 1])[-1]
        out = x_end, y_end, yaws[-1], speeds[-1]
        stopped = (speeds[1:] < 0.0).any(axis=0)
        if stopped.any():
            k = np.flatnonzero(stopped)
            again = self._drive_held_loop(x[k], y[k], yaw[k], v[k], yaw_rate[k], accel[k], noise[:, :, k])
            for part, value in zip(out, again, strict=True):
                part[k] = value
        return out

    def _drive_held_loop(
        self,
        x: np.ndarray,
        y: np.ndarray,
        yaw: np.ndarray,
        v: np.ndarray,
        yaw_rate: np.ndarray,
        accel: np.ndarray,
        noise: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``_drive_held`` step by step (for worlds whose speed the noise takes below 0 within the period)."""
        dt = self.rates.physics_dt
        h = 0.5 * yaw_rate * dt
        sinc, lateral = _weights(h)
        ramp_v = 0.5 * accel * dt
        turn = yaw_rate * dt
        across = 0.5 * accel * dt * dt * lateral
        accelerating = bool(accel.any())
        accel_dt = accel * dt
        for m in range(self.substeps):
            mid = yaw + h
            along = (v + ramp_v) * dt * sinc
            c, s = np.cos(mid), np.sin(mid)
            if accelerating:  # across is 0 where accel is: along * c less 0 is along * c
                dx, dy = along * c - across * s, along * s + across * c
            else:
                dx, dy = along * c, along * s
            w = noise[m]
            x = x + dx + w[0]
            y = y + dy + w[1]
            yaw = yaw + turn + w[2]
            v = (
                np.minimum(math.inf, np.maximum(0.0, v + accel_dt + w[3]))
                if accelerating
                else np.maximum(0.0, v + w[3])
            )
        return x, y, yaw, v

    def _drive_general(
        self,
        ids: np.ndarray,
        x: np.ndarray,
        y: np.ndarray,
        yaw: np.ndarray,
        v: np.ndarray,
        steps: np.ndarray,
        segment: np.ndarray,
        noise: np.ndarray,
    ) -> tuple[np.ndarray, ...]:
        """``UnicycleCar.advance`` step by step: the segment in force, the limits, ``eq3_steps``, the noise."""
        dt = self.rates.physics_dt
        ends, yaw_rates, accels = self._ends[ids], self._inputs[0, ids], self._inputs[1, ids]
        rows = np.arange(ids.size)
        vmax, lateral, limited = self.vmax[ids], self.lateral[ids], self.limited[ids]
        any_limited = bool(limited.any())
        for m in range(self.substeps):
            t = (steps + m) * dt
            while True:
                passed = ends[rows, segment] <= t
                if not passed.any():
                    break
                segment = segment + passed
            yaw_rate, accel = yaw_rates[rows, segment], accels[rows, segment]
            if any_limited:
                lim_rate, lim_accel = drive_inputs_n(v, yaw_rate, accel, vmax, lateral)
                yaw_rate, accel = np.where(limited, lim_rate, yaw_rate), np.where(limited, lim_accel, accel)
            x, y, yaw, v = eq3_steps(x, y, yaw, v, yaw_rate, accel, dt, vmax)
            w = noise[m]
            x, y, yaw = x + w[0], y + w[1], yaw + w[2]
            v = np.minimum(vmax, np.maximum(0.0, v + w[3]))
        return x, y, yaw, v, segment

    def _period_noise(self, ids: np.ndarray) -> np.ndarray:
        """This period's process noise of each world (n, substeps, 4): its car stream's draws, a block of
        ``NOISE_PERIODS`` periods at a time (the same numbers as one draw a period)."""
        at = self._noise_at
        for i in ids[at[ids] >= NOISE_PERIODS].tolist():
            rng = self._car_rng[i]
            if rng is not None and self.sigma[i] > 0.0:
                self._noise[i] = rng.normal(0.0, self.sigma[i], (NOISE_PERIODS, self.substeps, 4))
            else:
                self._noise[i] = 0.0
            at[i] = 0
        out = self._noise[ids, at[ids]]
        at[ids] += 1
        return out

    def _place_car(self, ids: np.ndarray, eased: np.ndarray | None) -> None:
        """The car's body on its truth (``Plant._place_car``): heading always, position unless eased."""
        xy = self.car[0:2, ids].T if eased is None else eased
        self._qpos[ids, self._car_q] = xy[:, 0]
        self._qpos[ids, self._car_q + 1] = xy[:, 1]
        self._qpos[ids, self._car_q + 2] = self.car[3, ids]
        self.body_xy[ids] = xy

    # -- what the worlds show ----------------------------------------------------------------------------------
    def _quad(self, ids: np.ndarray) -> dict[str, np.ndarray]:
        q = self._qpos[ids, self._quad_q : self._quad_q + 7]
        v = self._qvel[ids, self._quad_v : self._quad_v + 6]
        w, x, y, z = q[:, 3], q[:, 4], q[:, 5], q[:, 6]
        rpy = np.empty((ids.size, 3))  # geometry.quat_to_rpy
        rpy[:, 0] = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
        rpy[:, 1] = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
        rpy[:, 2] = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        return {"position": q[:, 0:3], "quat": q[:, 3:7], "velocity": v[:, 0:3], "rates": v[:, 3:6], "rpy": rpy}

    def _quad_truth(self, i: int) -> QuadTruth:
        q = self._qpos[i, self._quad_q : self._quad_q + 7]
        v = self._qvel[i, self._quad_v : self._quad_v + 6]
        quat = q[3:7].copy()
        return QuadTruth(q[0:3].copy(), v[0:3].copy(), quat, quat_to_rpy(quat), v[3:6].copy())

    def _target_error(self, ids: np.ndarray, quad: dict[str, np.ndarray]) -> np.ndarray:
        """|quad - (car + offset)| of each world (the limit's distance where not finite)."""
        e = quad["position"] - self.car[0:3, ids].T - self.offset[ids]
        error = np.sqrt(e[:, 0] * e[:, 0] + e[:, 1] * e[:, 1] + e[:, 2] * e[:, 2])  # as np.linalg.norm sums
        return np.where(np.isfinite(error), error, self.max_dist[ids])

    def _violated(self, ids: np.ndarray, quad: dict[str, np.ndarray], rows: np.ndarray) -> np.ndarray:
        """Whether each world's truth breaks its limits (``Limits.violated``); the reason goes to ``status``."""
        position, quat = quad["position"][rows], quad["quat"][rows]
        lost = ~np.isfinite(position.sum(axis=1) + quat.sum(axis=1))
        warnings = self.batch.warning[ids][:, _INSTABILITY, 1]
        lost |= (warnings > 0).any(axis=1)
        x, y = quat[:, 1], quat[:, 2]
        with np.errstate(invalid="ignore"):
            lost |= 1.0 - 2.0 * (x * x + y * y) < self.cos_tilt[ids]
            lost |= position[:, 2] < self.min_alt[ids]
        self.status[ids[lost]] = "diverged"
        target = self.car[0:3, ids].T + self.offset[ids]
        d = position - target
        distance = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2])
        behind = ~lost & (distance > self.max_dist[ids])
        self.status[ids[behind]] = "behind"
        return np.asarray(lost | behind)

    def _observe(self, ids: np.ndarray, quad: dict[str, np.ndarray]) -> np.ndarray:
        """The ``sensors`` observation of each world now (``Plant.observe`` and ``TrackEnv._see``): the exact
        state, the camera sampled at its instants (its frame delivered when due), the gear's switches."""
        t = self.k[ids] * self.dt
        v = np.zeros((ids.size, SENSORS_SIZE))
        v[:, 0:3], v[:, 3:6] = quad["position"], quad["velocity"]
        v[:, 6:9], v[:, 9:12] = quad["rpy"], quad["rates"]
        # v[:, 12]: the state's age, 0 (the exact measurement is taken now)
        cameras = self.cameras
        due = cameras.due(ids, t)
        if due.any():
            sample = ids[due]
            position, rotation = self.camera_poses(sample, cameras.needs_rotation(sample))
            car = np.empty((sample.size, 3))
            car[:, 0:2] = self._qpos[sample, self._car_q : self._car_q + 2]  # the body's place (World.car_pose)
            car[:, 2] = self.car[2, sample]
            car_yaw = wrap_angles_exact(self._qpos[sample, self._car_q + 2])
            cameras.sample(sample, t[due], car, car_yaw, position, rotation, quad["rpy"][due, 2])
        ready, z, capture = cameras.read(ids, t)
        if ready.any():
            got = ids[ready]
            v[ready, 13] = 1.0
            self.frame_seen[got] = True
            self.frame_z[got] = z[ready]
            self.frame_t[got] = capture[ready]
        seen = self.frame_seen[ids]
        v[:, 14] = seen
        v[:, 15:19] = np.where(seen[:, None], self.frame_z[ids], 0.0)
        v[:, 19] = np.where(seen, t - self.frame_t[ids], 0.0)
        touch = self.batch.bind("sensordata")[ids][:, self._touch]
        v[:, 20] = (touch > GEAR_SWITCH_N).any(axis=1)
        return v

    def camera_poses(self, ids: np.ndarray, rotated: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The worlds' camera positions (n, 3) and, where ``rotated``, orientations (n, 3, 3; else NaN), as
        ``World.camera_frame`` computes them: the position by MuJoCo's own arithmetic (``mju_normalize4``,
        ``mju_rotVecQuat``) over the worlds, the orientation by MuJoCo's calls world by world."""
        qpos = self._qpos[ids, self._quad_q : self._quad_q + 7]
        q = qpos[:, 3:7]
        norm = np.sqrt((q[:, 0] * q[:, 0] + q[:, 1] * q[:, 1]) + (q[:, 2] * q[:, 2] + q[:, 3] * q[:, 3]))
        scale = np.where(np.abs(norm - 1.0) > 1e-15, 1.0 / norm, 1.0)
        unit = np.where((np.abs(norm - 1.0) > 1e-15)[:, None], q * scale[:, None], q)
        w, x, y, z = unit[:, 0], unit[:, 1], unit[:, 2], unit[:, 3]
        v0, v1, v2 = self._mount_pos
        t0 = w * v0 + y * v2 - z * v1
        t1 = w * v1 + z * v0 - x * v2
        t2 = w * v2 + x * v1 - y * v0
        position = np.empty((ids.size, 3))
        position[:, 0] = v0 + 2 * (y * t2 - z * t1)
        position[:, 1] = v1 + 2 * (z * t0 - x * t2)
        position[:, 2] = v2 + 2 * (x * t1 - y * t0)
        position += qpos[:, 0:3]
        rotation = np.full((ids.size, 3, 3), np.nan)
        for j in np.flatnonzero(rotated).tolist():
            body = unit[j].copy()
            quat = np.empty(4)
            mujoco.mju_mulQuat(quat, body, self._mount_quat)
            flat = np.empty(9)
            mujoco.mju_quat2Mat(flat, quat)
            rotation[j] = flat.reshape(3, 3)
        return position, rotation


def _running(seq: np.ndarray, start: np.ndarray, steps: np.ndarray, noise: np.ndarray) -> np.ndarray:
    """The running sums of ``start``, then each physics step's increment and its noise in turn (``seq``, of
    2 n + 1 rows, is the scratch they are laid out in): row 2 k is the value after k steps."""
    seq[0], seq[1::2], seq[2::2] = start, steps, noise
    return np.cumsum(seq, axis=0)
