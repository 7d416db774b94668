"""quadtrack as a Gymnasium environment: ``quadtrack/Track-v0`` (``pip install -e ".[gym]"``).

    import gymnasium as gym
    env = gym.make("quadtrack.envs.track:quadtrack/Track-v0", scenario="scenarios/paper/straight_1.25.yaml")

(the ``module:`` prefix imports this module, which registers the id; after ``import quadtrack.envs.track`` the bare
``"quadtrack/Track-v0"`` works too. Gymnasium 1.x has no plugin entry points, so an id registers on import.)

One episode is one run of the scenario, stepped by the policy through the same loop ``quadtrack run`` uses
(``quadtrack.loop.closed_loop.Stepper``): a step is one control period. ``TrackEnv``'s arguments:

- ``scenario``: a scenario file (or a loaded ``quadtrack.scenario.Scenario``), ``overrides`` its ``--set``-style
  ``dotted.key=value`` changes.
- ``observation``: ``"sensors"``, what the autopilot sees: the state measurement, the latest camera frame and
  whether it arrived this step; ``"estimate"``, quadtrack's car estimate and predicted path besides the state
  (the scenario's estimator and predictor, built as ``quadtrack.loop.build.build`` builds the autopilot's, fed the
  frames). Both are flat float64 ``Box``es; ``env.unwrapped.fields`` names their slices (``FIELDS``).
  ``info["observation"]`` is the typed ``quadtrack.contracts.Observation`` of the step either way.
- ``action``: ``"thrusts"``, four rotor thrusts normalized to [-1, 1] over each rotor's [thrust_min_n,
  thrust_max_n]; ``"ctbr"``, collective thrust normalized the same way over the rotors' summed range and body
  rates (rad/s, within +-``max_rates_rps``) that ``quadtrack.control.body_rates`` turns into torques (gains
  ``rate_gains``, measured rates fed back); ``"command"``, a ``quadtrack.contracts.Command`` sent unchanged, or
  the ``(Command, StepLog)`` pair an ``Autopilot.step`` returns, whose log then goes into the trace, the metrics
  and the recording as ``quadtrack run`` records its autopilot's (flown with quadtrack's own autopilot, the
  metrics are exactly ``quadtrack run``'s).
- the reward of a step: ``-(error_weight * |e| + effort_weight * effort)``, ``e`` the quad's true position less
  the target (the true car position plus the scenario's offset) after the step, ``effort`` the mean over the
  rotors of ((applied thrust - hover thrust) / the rotor's range)^2; minus ``crash_penalty`` on the step that
  terminates the episode.
- the episode terminates when the loop's limits end the run (``scenario.limits``: flipped, on the ground, a
  non-finite state, too far behind) or a command no rotor can take (NaN, wrong shape), and is truncated at the
  scenario's duration.
- ``reset(seed=s)`` runs seed ``s`` (the same seed, the same episode); without a seed, the first episode runs the
  scenario's seed and each next one the seed after the last (as ``quadtrack bench --trials`` numbers trials).
- ``rrd``: record each episode to this Rerun file (``{seed}`` and ``{episode}`` in it are filled in; without
  them the next episode's recording replaces it). ``env.unwrapped.metrics()`` is the last finished episode's
  metrics (the JSON record ``quadtrack run --metrics`` writes), also ``info["metrics"]`` at its last step. An
  episode reset or closed before its end finishes as ``interrupted``.

``TrackVecEnv`` is the id's vector env (``gym.make_vec(ENV_ID, num_envs=N, vectorization_mode=
"vector_entry_point", scenario=...)``): N worlds in one process, stepped by ``quadtrack.envs.vector.Worlds`` (the
``sensors`` observation, the ``thrusts`` and ``ctbr`` actions; world i of seed s is ``TrackEnv``'s episode of seed s,
bit for bit), with ``randomize`` to draw scenario keys per world at each reset.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from dataclasses import fields as dataclass_fields
from dataclasses import is_dataclass
from pathlib import Path
from typing import Any, Literal, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from quadtrack.contracts import (
    CarEstimator,
    Command,
    ControllerReport,
    FloatArray,
    Observation,
    PartContext,
    Predictor,
    StepLog,
    no_lap,
)
from quadtrack.control.autopilot import frame_in_world
from quadtrack.control.body_rates import RateGains, ctbr_wrench
from quadtrack.control.linear_model import state_vector
from quadtrack.geometry import pose_covariance_turned
from quadtrack.loop.closed_loop import Stepper, Trace
from quadtrack.loop.flight import Flight, Recording
from quadtrack.scenario import Scenario, load_scenario

ENV_ID = "quadtrack/Track-v0"
ObservationMode = Literal["sensors", "estimate"]
ActionMode = Literal["thrusts", "ctbr", "command"]

# The observation vectors, in order: (name, size); "path" is the horizon's P predicted car positions (P*3).
FIELDS: dict[str, tuple[tuple[str, int], ...]] = {
    "sensors": (
        ("position_m", 3),  # the state measurement (world frame)
        ("velocity_mps", 3),
        ("rpy_rad", 3),
        ("body_rates_rps", 3),
        ("state_age_s", 1),  # now less the measurement's time (a late measurement)
        ("frame_new", 1),  # 1: a camera frame arrived this step
        ("frame_seen", 1),  # 1: one has arrived so far (else the frame fields are 0)
        ("frame", 4),  # the latest frame's z as the camera delivers it: [x, y, z, yaw] (world or camera frame)
        ("frame_age_s", 1),  # now less its capture time
        ("gear_contact", 1),  # 1: the landing gear's contact switch is closed
    ),
    "estimate": (
        ("position_m", 3),
        ("velocity_mps", 3),
        ("rpy_rad", 3),
        ("body_rates_rps", 3),
        ("state_age_s", 1),
        ("estimate_valid", 1),  # 1: the estimator has an estimate (after the first frame; else the rest is 0)
        ("car_position_m", 3),
        ("car_velocity_mps", 3),
        ("car_yaw_rad", 1),
        ("car_speed_mps", 1),
        ("path", -1),  # the predicted car positions (P, 3) at the autopilot's horizon times, flattened
    ),
}
FLAGS = ("frame_new", "frame_seen", "gear_contact", "estimate_valid")  # in [0, 1]; every other field unbounded


def layout(mode: ObservationMode, horizon: int) -> dict[str, slice]:
    """Each field's slice of the observation vector of ``mode`` with a horizon of ``horizon`` instants."""
    out, start = {}, 0
    for name, size in FIELDS[mode]:
        n = 3 * horizon if size < 0 else size
        out[name] = slice(start, start + n)
        start += n
    return out


def observation_box(fields: dict[str, slice]) -> spaces.Box:
    """The observation vector's space: the flags (``FLAGS``) in [0, 1], every other field unbounded."""
    size = max(s.stop for s in fields.values())
    low, high = np.full(size, -np.inf), np.full(size, np.inf)
    for name in FLAGS:
        if name in fields:
            low[fields[name]], high[fields[name]] = 0.0, 1.0
    return spaces.Box(low, high, dtype=np.float64)


def action_box(action: str, max_rates_rps: FloatArray) -> spaces.Box:
    """The ``thrusts`` action's space (four normalized thrusts) or the ``ctbr`` one's (a normalized collective
    thrust and body rates within +-``max_rates_rps``)."""
    if action == "thrusts":
        return spaces.Box(-1.0, 1.0, (4,), dtype=np.float32)
    bound = np.concatenate([[1.0], max_rates_rps]).astype(np.float32)
    return spaces.Box(-bound, bound, dtype=np.float32)


def _same(a: Any, b: Any) -> bool:
    """Value equality of messages: dataclass fields, arrays and plain values compared in turn."""
    if is_dataclass(a) and not isinstance(a, type):
        return type(a) is type(b) and all(_same(getattr(a, f.name), getattr(b, f.name)) for f in dataclass_fields(a))
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return bool(np.array_equal(a, b, equal_nan=True))
    return bool(a == b)


class Message(Observation):
    """The step's ``Observation`` (the same state and frame objects) that compares by value: two identical
    steps' infos compare equal, as Gymnasium's checker wants of a deterministic environment."""

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Observation) and all(
            _same(getattr(self, f.name), getattr(other, f.name)) for f in dataclass_fields(Observation)
        )


class CommandSpace(spaces.Space[Any]):
    """The ``command`` action mode's actions: a ``Command``, or an ``Autopilot.step``'s ``(Command, StepLog)``.
    ``sample`` is a hover command."""

    def __init__(self, hover_thrusts_n: FloatArray) -> None:
        super().__init__(None, None)
        self._hover = np.asarray(hover_thrusts_n, dtype=float)

    def contains(self, x: Any) -> bool:
        if isinstance(x, tuple) and len(x) == 2 and isinstance(x[1], StepLog):
            x = x[0]
        return isinstance(x, Command) and x.problem() is None

    def sample(self, mask: Any = None, probability: Any = None) -> Command:
        return Command.thrusts(self._hover.copy())

    @property
    def is_np_flattenable(self) -> bool:
        return False


class _Policy:
    """What stands in for the autopilot in a run the policy flies: it flies nothing (the env's ``step`` sends the
    policy's commands) and, for the ``estimate`` observation, takes the scenario's car estimator and predictor
    from the run's own build (``PartContext.part``), as quadtrack's own autopilot does."""

    def __init__(self, horizon_times: FloatArray, mode_names: tuple[str, ...], track: bool) -> None:
        self.horizon_times = np.asarray(horizon_times, dtype=float)
        self.mode_names = mode_names
        self._track = track
        self.estimator: CarEstimator | None = None
        self.predictor: Predictor | None = None

    def build(self, ctx: PartContext) -> Any:
        if self._track:
            if ctx.part is None:
                raise RuntimeError("the context offers no parts")
            self.estimator, self.predictor = ctx.part("estimator"), ctx.part("predictor")
        return self

    def step(self, obs: Observation, lap: Any = no_lap) -> Any:
        raise RuntimeError("the policy flies: nothing steps this stand-in")


class TrackEnv(gym.Env[np.ndarray, Any]):
    """quadtrack's tracking task as a Gymnasium environment (the module's docstring describes it all)."""

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012 (gymnasium declares it so)

    def __init__(
        self,
        scenario: str | os.PathLike[str] | Scenario,
        overrides: Sequence[str] = (),
        observation: ObservationMode = "sensors",
        action: ActionMode = "thrusts",
        rrd: str | os.PathLike[str] | None = None,
        error_weight: float = 1.0,
        effort_weight: float = 0.1,
        crash_penalty: float = 100.0,
        max_rates_rps: tuple[float, float, float] = (3.0, 3.0, 1.5),
        rate_gains: RateGains | None = None,
    ) -> None:
        if observation not in FIELDS:
            raise ValueError(f"observation must be one of {sorted(FIELDS)}, got {observation!r}")
        if action not in ("thrusts", "ctbr", "command"):
            raise ValueError(f"action must be 'thrusts', 'ctbr' or 'command', got {action!r}")
        if isinstance(scenario, Scenario):
            if overrides:
                raise ValueError("overrides apply to a scenario file, not to a loaded Scenario")
            self.scenario = scenario
        else:
            self.scenario = load_scenario(Path(scenario), list(overrides))
        self.overrides = tuple(overrides)
        self.observation_mode: ObservationMode = observation
        self.action_mode: ActionMode = action
        self.rrd = None if rrd is None else str(rrd)
        self.error_weight, self.effort_weight, self.crash_penalty = error_weight, effort_weight, crash_penalty
        self.rate_gains = rate_gains or RateGains()
        self._max_rates = np.asarray(max_rates_rps, dtype=float)
        parts = Flight(self.scenario).parts  # the spaces' sizes, the autopilot's horizon and what flies
        self.airframe = af = parts.config.allocator.airframe
        self._horizon_times = np.asarray(parts.autopilot.horizon_times, dtype=float)
        self._mode_names = tuple(parts.autopilot.mode_names)
        self._scenario_algorithm: dict[str, Any] = parts.algorithm
        self.fields = layout(observation, self._horizon_times.size)
        self.observation_space = observation_box(self.fields)
        size = self.observation_space.shape[0]
        self._hover_n = np.full(4, af.weight_n / 4)
        self.action_space: spaces.Space[Any]
        if action == "command":
            self.action_space = CommandSpace(self._hover_n)
        else:
            self.action_space = action_box(action, self._max_rates)
        self._next_seed = self.scenario.seed
        self._episode = -1
        self._loop: Stepper | None = None
        self._metrics: dict[str, Any] | None = None
        self._pending: Callable[[], dict[str, Any]] | None = None  # an interrupted episode's metrics, made when asked
        self._algorithm: dict[str, Any] | None = None
        self._tracker: _Policy | None = None
        self._flight: Flight | None = None
        self._obs: Observation | None = None
        self._vector: np.ndarray = np.zeros(size)
        self._frame: tuple[float, FloatArray] | None = None  # the latest frame's capture time and z
        self._seed = self._next_seed
        self._error = 0.0  # the tracking error after the last step (m)
        # the tracker's output at the last observation: estimate, the frame's world pose, its outcome, reaccepted
        self._tracked: tuple[Any, FloatArray | None, Any, tuple[float, ...]] = (None, None, None, ())
        self._prediction: FloatArray | None = None

    # -- the episode -------------------------------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._end("interrupted", "the episode was reset before its end")
        self._seed = self._next_seed if seed is None else int(seed)
        self._next_seed = self._seed + 1
        self._episode += 1
        self._frame, self._obs = None, None
        self._tracked, self._prediction = (None, None, None, ()), None
        # the run the policy flies: its plant built as ``quadtrack run`` builds it, the autopilot a stand-in
        policy = _Policy(self._horizon_times, self._mode_names, self.observation_mode == "estimate")
        recording = None
        if self.rrd is not None:
            path = Path(self.rrd.format(seed=self._seed, episode=self._episode))
            recording = Recording(path, f"{self.scenario.label}-seed{self._seed}")
        flight = Flight(self.scenario, np.random.default_rng(self._seed), recording=recording, autopilot=policy.build)
        self._flight = flight
        self._algorithm = self._record(self._scenario_algorithm)
        self._tracker = policy if policy.estimator is not None else None
        self._loop = loop = flight.stepper(self._horizon_times, self._mode_names)
        obs = loop.observe()
        self._error = self._target_error(loop.truth)
        if obs is None:  # limits violated at the start, or a run of no steps
            self._end()
            return np.zeros(self._vector.shape), self._info(True)
        return self._see(obs), self._info(False)

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        loop, obs = self._loop, self._obs
        if loop is None or obs is None or loop.done:
            raise RuntimeError("the episode is over: call reset()")
        loop.lap("control")  # the policy's time, since the last observation
        command, log = self._command(action, obs)
        sent = loop.apply(command, log)
        effort = self._effort(loop.applied) if sent and loop.applied is not None else 0.0
        nxt = loop.observe() if sent else None
        terminated = loop.status != "ok"
        truncated = nxt is None and not terminated
        truth = loop.truth
        if nxt is None:
            self._end()
            if truncated:  # what the scenario's last period reached, seen after the outcome was made
                truth, nxt = loop.plant.truth(), loop.plant.observe()
        self._error = self._target_error(truth)
        vector = self._see(nxt) if nxt is not None else self._vector.copy()
        penalty = self.crash_penalty if terminated else 0.0
        reward = -(self.error_weight * self._error + self.effort_weight * effort) - penalty
        return vector, float(reward), terminated, truncated, self._info(terminated or truncated)

    @property
    def trace(self) -> Trace | None:
        """The episode's trace (``quadtrack.loop.closed_loop.Trace``: what ``quadtrack run`` records), ``None``
        before one."""
        return None if self._loop is None else self._loop.trace

    def metrics(self) -> dict[str, Any] | None:
        """The last finished episode's metrics (``quadtrack run --metrics``'s record), ``None`` before one ends."""
        if self._pending is not None:
            self._metrics, self._pending = self._pending(), None
        return self._metrics

    def close(self) -> None:
        self._end("interrupted", "the environment was closed before the episode's end")
        super().close()

    # -- the parts of a step -----------------------------------------------------------------------------------
    def _command(self, action: Any, obs: Observation) -> tuple[Command, StepLog]:
        """The command of an action, and the step's log (the policy's own, or the env's)."""
        af = self.airframe
        if self.action_mode == "command":
            if isinstance(action, tuple) and len(action) == 2 and isinstance(action[1], StepLog):
                return action[0], action[1]
            return action, self._log(obs)
        a = np.asarray(action, dtype=float)
        if a.shape != (4,):  # the loop ends the run with status error
            return Command.thrusts(a), self._log(obs)
        if self.action_mode == "thrusts":
            command = Command.thrusts(af.thrust_min_n + 0.5 * (a + 1.0) * (af.thrust_max_n - af.thrust_min_n))
        else:
            lo, hi = float(np.sum(af.thrust_min_n)), float(np.sum(af.thrust_max_n))
            rates = np.clip(a[1:4], -self._max_rates, self._max_rates)
            collective = lo + 0.5 * (a[0] + 1.0) * (hi - lo)
            command = Command.wrench(
                ctbr_wrench(collective, rates, obs.state.body_rates_rps, af.inertia_kgm2, self.rate_gains)
            )
        return command, self._log(obs)

    def _log(self, obs: Observation) -> StepLog:
        """The env's own log of a policy's step: its car estimate and prediction (``estimate`` mode), the state
        measurement it flew on, no solve."""
        s = obs.state
        estimate, world, outcome, again = self._tracked
        x = state_vector(s.position_m, s.velocity_mps, s.rpy_rad, s.body_rates_rps)
        report = ControllerReport(status="policy", optimizes=False)
        return StepLog(estimate, world, outcome, again, self._prediction, None, report, x, np.zeros(3))

    def _see(self, obs: Observation) -> np.ndarray:
        """The observation vector of ``obs`` (the estimator and predictor stepped on it in ``estimate`` mode)."""
        self._obs = obs
        f, v, s = self.fields, np.zeros(self.observation_space.shape or ()), obs.state
        v[f["position_m"]], v[f["velocity_mps"]] = s.position_m, s.velocity_mps
        v[f["rpy_rad"]], v[f["body_rates_rps"]] = s.rpy_rad, s.body_rates_rps
        v[f["state_age_s"]] = obs.t - s.t
        if obs.frame is not None:
            self._frame = (obs.frame.t_capture, np.asarray(obs.frame.z, dtype=float))
        if self._tracker is None:
            v[f["frame_new"]] = obs.frame is not None
            if self._frame is not None:
                v[f["frame_seen"]] = 1.0
                v[f["frame"]] = self._frame[1]
                v[f["frame_age_s"]] = obs.t - self._frame[0]
            v[f["gear_contact"]] = obs.gear_contact
        else:
            self._track(obs, v)
        self._vector = v
        return v.copy()

    def _track(self, obs: Observation, v: np.ndarray) -> None:
        """Step the estimator on this step's frame (a camera-frame one turned into a world pose with this step's
        state measurement) and predict the car's path at the horizon's times."""
        tracker = self._tracker
        assert tracker is not None and tracker.estimator is not None and tracker.predictor is not None
        estimator, predictor = tracker.estimator, tracker.predictor
        frame, world = obs.frame, None
        if frame is None:
            update = estimator.step(obs.t)
        else:
            world = np.asarray(frame.z, dtype=float)
            noise = None if frame.covariance is None else np.array(frame.covariance, dtype=float)
            if frame.frame == "body":
                world, noise = self._in_world(obs, world, noise)
            if noise is None:
                update = estimator.step(obs.t, world, frame.t_capture)
            else:  # the camera's own covariance of the frame, as quadtrack's autopilot gives it
                update = estimator.step(obs.t, world, frame.t_capture, noise=noise)
        lap = self._loop.lap if self._loop is not None and not self._loop.done else no_lap  # none after the end
        lap("estimation")
        e = update.estimate
        self._tracked = (e, world, update.frame, update.reaccepted)
        self._prediction = None
        if e is None:
            return
        predictor.observe(e)
        self._prediction = predictor.predict(self._horizon_times).positions
        lap("prediction")
        f = self.fields
        v[f["estimate_valid"]] = 1.0
        v[f["car_position_m"]], v[f["car_velocity_mps"]] = e.position, e.velocity
        v[f["car_yaw_rad"]], v[f["car_speed_mps"]] = e.yaw, e.speed
        v[f["path"]] = self._prediction.ravel()

    def _in_world(
        self, obs: Observation, z: FloatArray, noise: FloatArray | None
    ) -> tuple[FloatArray, FloatArray | None]:
        """A frame seen in the camera's frame as a world pose, by the state measurement and the camera's mount, and
        its covariance (if it has one) turned into the world's axes."""
        loop = self._loop
        assert loop is not None
        scene, s = loop.plant.scene, obs.state
        mount = (
            np.asarray(scene.camera_position_body_m, dtype=float),
            np.asarray(scene.camera_rotation_body, dtype=float),
        )
        out, to_world = frame_in_world(s.position_m, s.rpy_rad, *mount, z)
        return out, None if noise is None else pose_covariance_turned(noise, to_world)

    def _effort(self, thrusts_n: FloatArray) -> float:
        """The mean over the rotors of ((thrust - hover thrust) / the rotor's range)^2."""
        af = self.airframe
        return float(np.mean(((thrusts_n - self._hover_n) / (af.thrust_max_n - af.thrust_min_n)) ** 2))

    def _target_error(self, truth: Any) -> float:
        """The tracking error |quad - (car + offset)| of a truth (the limit's distance if not finite)."""
        config = self._loop.config if self._loop is not None else None
        if truth is None or config is None:
            return 0.0
        e = float(np.linalg.norm(truth.quad.position_m - truth.car_position - config.offset_m))
        return e if math.isfinite(e) else float(config.limits.max_distance_m)

    def _info(self, final: bool) -> dict[str, Any]:
        loop = self._loop
        assert loop is not None
        info: dict[str, Any] = {
            "t": loop.t,
            "seed": self._seed,
            "tracking_error_m": self._error,
            "status": loop.status,
            "reason": loop.reason,
        }
        if self._obs is not None:
            o = self._obs  # every field of it, the same objects
            info["observation"] = Message(**{f.name: getattr(o, f.name) for f in dataclass_fields(o)})
        if final and self._metrics is not None:
            info["metrics"] = self._metrics
        return info

    def _record(self, algorithm: dict[str, Any] | None) -> dict[str, Any] | None:
        """The metrics' record of what flew: the scenario's combination when the policy passes its logs
        (``command`` mode, e.g. quadtrack's autopilot), else a policy of this env's action mode with the parts
        the env itself ran."""
        if algorithm is None or self.action_mode == "command":
            return algorithm
        own = ("estimator", "predictor") if self.observation_mode == "estimate" else ()
        record = dict(algorithm)
        record["label"] = f"gym-{self.action_mode}"
        record["parts"] = {r: p for r, p in dict(algorithm.get("parts", {})).items() if r in own}
        return record

    def _end(self, status: Literal["interrupted"] | None = None, reason: str | None = None) -> None:
        """Finish the episode in flight (``status``: end it so, if it is not over yet) and compute its metrics."""
        loop = self._loop
        if loop is None or loop.outcome is not None:
            return
        if status is not None and reason is not None and not loop.done:
            loop.stop(status, f"{reason} (t = {loop.trace.steps * loop.dt:.2f} s)")
        outcome = loop.finish()
        flight, algorithm, seed, overrides = self._flight, self._algorithm, self._seed, self.overrides
        assert flight is not None and algorithm is not None

        def metrics() -> dict[str, Any]:
            return flight.metrics(loop.trace, outcome, seed=seed, overrides=overrides, algorithm=algorithm)

        # an episode a reset or close cuts short: its metrics when asked (most never are; a reset stays cheap)
        self._metrics, self._pending = (None, metrics) if status == "interrupted" else (metrics(), None)


class TrackVecEnv(gym.vector.VectorEnv[np.ndarray, np.ndarray, np.ndarray]):
    """N worlds of ``quadtrack/Track-v0`` in one process (``quadtrack.envs.vector.Worlds`` steps them), made by
    ``gym.make_vec(ENV_ID, num_envs=N, vectorization_mode="vector_entry_point", scenario=...)``: the ``sensors``
    observation, the ``thrusts`` or ``ctbr`` action, ``TrackEnv``'s reward and ends. World i of ``reset(seed=s)``
    runs seed s + i, and its k-th next episode seed s + i + k N (without a seed: the scenario's seed for s).
    ``randomize`` draws scenario keys per world at each reset (``quadtrack.envs.vector``). Autoreset: ``NEXT_STEP``
    (Gymnasium's default: the step after a world's episode ends returns its next episode's first observation,
    reward 0, neither terminated nor truncated) or ``SAME_STEP`` (reset at once; the last observation in
    ``info["final_obs"]``, its info in ``info["final_info"]``). ``info`` holds per world ``t``, ``seed``,
    ``tracking_error_m`` and ``status`` (with their ``_`` masks). ``nthread``: MuJoCo's threads (default
    ``min(2, N)``); ``max_episode_steps`` is taken for ``make_vec``'s sake and unused (``duration_s`` truncates)."""

    def __init__(
        self,
        num_envs: int,
        scenario: str | os.PathLike[str] | Scenario,
        overrides: Sequence[str] = (),
        observation: ObservationMode = "sensors",
        action: ActionMode = "thrusts",
        randomize: dict[str, Any] | None = None,
        error_weight: float = 1.0,
        effort_weight: float = 0.1,
        crash_penalty: float = 100.0,
        max_rates_rps: tuple[float, float, float] = (3.0, 3.0, 1.5),
        rate_gains: RateGains | None = None,
        autoreset_mode: gym.vector.AutoresetMode | str = gym.vector.AutoresetMode.NEXT_STEP,
        nthread: int | None = None,
        max_episode_steps: int | None = None,
    ) -> None:
        from quadtrack.envs.vector import Worlds

        if observation != "sensors":
            raise ValueError(f"the vector env's observation is 'sensors', got {observation!r}")
        mode = gym.vector.AutoresetMode(autoreset_mode)
        if mode == gym.vector.AutoresetMode.DISABLED:
            raise ValueError("autoreset_mode: NEXT_STEP or SAME_STEP")
        self.metadata = {"autoreset_mode": mode}
        self.worlds = Worlds(
            num_envs,
            Path(scenario) if not isinstance(scenario, Scenario) else scenario,
            overrides,
            str(action),
            randomize,
            error_weight,
            effort_weight,
            crash_penalty,
            max_rates_rps,
            rate_gains,
            nthread,
        )
        self.num_envs = num_envs
        self.scenario = self.worlds.scenarios.base
        self.airframe = self.worlds.airframe
        self.fields = layout("sensors", 0)
        self.single_observation_space = observation_box(self.fields)
        self.single_action_space = action_box(action, np.asarray(max_rates_rps, dtype=float))
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, num_envs)
        self._next_seed = np.arange(num_envs, dtype=np.int64) + self.scenario.seed
        self._done = np.zeros(num_envs, dtype=bool)  # NEXT_STEP: reset at the next step
        self._all = np.arange(num_envs)

    def reset(
        self, *, seed: int | Sequence[int] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        n = self.num_envs
        if seed is not None:
            first = np.asarray([seed + i for i in range(n)] if isinstance(seed, int) else list(seed), dtype=np.int64)
            if first.shape != (n,):
                raise ValueError(f"seed: an int or {n} ints, got {seed!r}")
            self._next_seed = first
        ids = self._all
        if options is not None and "reset_mask" in options:
            ids = self._all[np.asarray(options["reset_mask"], dtype=bool)]
        self._begin(ids)
        return self.worlds.obs.copy(), self._info()

    def _begin(self, ids: np.ndarray) -> None:
        seeds = self._next_seed[ids].copy()
        self._next_seed[ids] += self.num_envs
        self.worlds.reset(ids, seeds.tolist())
        self._done[ids] = False

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        n, worlds = self.num_envs, self.worlds
        actions = np.asarray(actions)
        obs = np.empty((n, worlds.obs.shape[1]))
        reward = np.zeros(n)
        terminated = np.zeros(n, dtype=bool)
        truncated = np.zeros(n, dtype=bool)
        restart = self._all[self._done]
        go = self._all[~self._done]
        if restart.size:
            self._begin(restart)
            obs[restart] = worlds.obs[restart]
        o, r, te, tr = worlds.step(go, actions[go])
        obs[go], reward[go], terminated[go], truncated[go] = o, r, te, tr
        done = terminated | truncated
        info = self._info()
        if self.metadata["autoreset_mode"] == gym.vector.AutoresetMode.SAME_STEP and done.any():
            final = self._all[done]
            info["final_obs"] = np.array([obs[i] if done[i] else None for i in range(n)], dtype=object)
            info["_final_obs"] = done.copy()
            info["final_info"] = self._info()
            info["_final_info"] = done.copy()
            self._begin(final)
            obs[final] = worlds.obs[final]
            for key in ("t", "seed", "tracking_error_m", "status"):
                info[key] = self._info()[key]
        else:
            self._done = done
        return obs, reward, terminated, truncated, info

    def _info(self) -> dict[str, Any]:
        w, n = self.worlds, self.num_envs
        mask = np.ones(n, dtype=bool)
        return {
            "t": w.k * w.dt,
            "_t": mask,
            "seed": w.seed.copy(),
            "_seed": mask,
            "tracking_error_m": w.error.copy(),
            "_tracking_error_m": mask,
            "status": w.status.copy(),
            "_status": mask,
        }

    def close(self, **kwargs: Any) -> None:
        super().close(**kwargs)


gym.register(
    id=ENV_ID, entry_point="quadtrack.envs.track:TrackEnv", vector_entry_point="quadtrack.envs.track:TrackVecEnv"
)
