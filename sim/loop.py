"""The closed loop: the plant and the autopilot, alternated once per control period.

Each step the plant gives its truth (kept for the metrics) and an observation; the autopilot answers with rotor
thrusts and a step log; the plant applies the thrusts and advances. The loop appends everything to a ``Trace``
of numpy arrays at the control rate and hands it to a ``Recorder`` when it ends, whatever the status. It knows
nothing of YAML or Rerun.
"""

from __future__ import annotations

import contextlib
import signal
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal, Protocol

import numpy as np

from quadtrack.control.landing import PHASES
from quadtrack.geometry import FloatArray
from quadtrack.limits import Limits
from quadtrack.rates import Rates

if TYPE_CHECKING:  # the loop only passes these along; importing them would pull in MuJoCo for the metrics
    from quadtrack.control.autopilot import Autopilot, Observation, StepLog
    from quadtrack.plant import Plant, Truth
    from quadtrack.world import SceneDescription

Status = Literal["ok", "diverged", "interrupted"]
# Wall time of each part of a control step. "allocation" is applying the rotor commands to MuJoCo (the 4x4
# wrench-to-thrust map itself is inside the MPC's solve, which returns thrusts); "recording" is the trace
# logging in the loop plus the recorder's work after it.
STAGES = ("physics", "camera", "estimation", "prediction", "mpc", "allocation", "recording")


class StageClock:
    """Wall time per stage, by laps: ``clock(name)`` charges the time since the previous lap to ``name``."""

    def __init__(self, stages: tuple[str, ...] = STAGES) -> None:
        self.seconds = dict.fromkeys(stages, 0.0)
        self._last = time.perf_counter()

    def __call__(self, stage: str) -> None:
        now = time.perf_counter()
        self.seconds[stage] += now - self._last
        self._last = now


@dataclass(frozen=True, eq=False)
class LoopConfig:
    """What the loop itself needs: rates, duration, the tracking offset (3,) in the world frame (the target is the
    true car position plus it), and the divergence limits."""

    rates: Rates
    duration_s: float
    offset_m: FloatArray
    limits: Limits

    @property
    def steps(self) -> int:
        return round(self.duration_s * self.rates.control_hz)


PHASE_CODES = {name: i for i, name in enumerate(PHASES)}
BLOCK_ROWS = 1024  # rows per recorded block: the trace's heavy rows live this long; one Rerun chunk each


@dataclass(eq=False)
class Trace:
    """Everything logged at the K control steps (rows beyond ``steps`` are unused), world frame, SI units.

    The per-step arrays cover the whole run (about 60 numbers a step: 100 MB for an hour at 50 Hz). The paths
    made at each step, the car's predicted path and the MPC's planned quad path ((P, 3) each), are kept for the
    last ``BLOCK_ROWS`` steps only (``block``): the recorder streams them out block by block. Frames are kept
    per frame: their capture time, the world pose the estimator was given, what became of them, and the truth
    about whether the camera injected a gross error.
    """

    horizon: int
    capacity: int
    dt: float
    mode_names: tuple[str, ...] = ()
    landing: bool = False  # the flight's mission is to land on the car
    steps: int = 0
    t: FloatArray = field(init=False)
    quad_pos: FloatArray = field(init=False)
    quad_vel: FloatArray = field(init=False)
    quad_quat: FloatArray = field(init=False)
    quad_rpy: FloatArray = field(init=False)
    quad_rates: FloatArray = field(init=False)
    car_pos: FloatArray = field(init=False)
    car_vel: FloatArray = field(init=False)
    car_yaw: FloatArray = field(init=False)
    car_speed: FloatArray = field(init=False)
    target: FloatArray = field(init=False)
    wind: FloatArray = field(init=False)
    delivered: FloatArray = field(init=False)  # the thrusts the rotors delivered (truth)
    est_valid: np.ndarray = field(init=False)
    est_pos: FloatArray = field(init=False)
    est_yaw: FloatArray = field(init=False)
    est_speed: FloatArray = field(init=False)
    est_cov: FloatArray = field(init=False)
    est_modes: FloatArray = field(init=False)
    pred_end: FloatArray = field(init=False)  # the car position predicted for the end of the horizon
    own_pos: FloatArray = field(init=False)  # the position the autopilot flew on (its measurement, carried to now)
    disturbance: FloatArray = field(init=False)
    wrench: FloatArray = field(init=False)  # commanded
    thrusts: FloatArray = field(init=False)  # commanded per rotor, as applied (clipped)
    solved: np.ndarray = field(init=False)
    iterations: np.ndarray = field(init=False)
    solve_ms: FloatArray = field(init=False)
    phase: np.ndarray = field(init=False)  # the autopilot's mission phase, an index into control.landing.PHASES
    feet_on_pad: np.ndarray = field(init=False)  # the truth: how many feet stand on the car's landing pad
    gear_above_pad: FloatArray = field(init=False)  # the truth: the lowest foot's height above the pad (m)
    other_contact: np.ndarray = field(init=False)  # the truth: any other part of the quad touching anything
    pred_car_block: FloatArray = field(init=False)
    plan_block: FloatArray = field(init=False)
    meas_t: list[float] = field(default_factory=list)
    meas_z: list[FloatArray] = field(default_factory=list)
    meas_outcome: list[str | None] = field(default_factory=list)  # a FrameOutcome, or "reaccepted"
    meas_outlier: list[bool] = field(default_factory=list)  # the truth: the camera injected a gross error

    def __post_init__(self) -> None:
        k, p = self.capacity, self.horizon
        nan = lambda *shape: np.full((k, *shape), np.nan)  # noqa: E731
        self.t = nan()
        self.quad_pos, self.quad_vel, self.quad_rpy, self.quad_rates = nan(3), nan(3), nan(3), nan(3)
        self.quad_quat = nan(4)
        self.car_pos, self.car_vel, self.target, self.est_pos = nan(3), nan(3), nan(3), nan(3)
        self.car_yaw, self.car_speed = nan(), nan()
        self.wind, self.delivered = nan(3), nan(4)
        self.est_valid = np.zeros(k, dtype=bool)
        self.est_yaw, self.est_speed = nan(), nan()
        self.est_cov = nan(3, 3)
        self.est_modes = nan(len(self.mode_names))
        self.pred_end, self.own_pos, self.disturbance = nan(3), nan(3), nan(3)
        self.wrench, self.thrusts = nan(4), nan(4)
        self.solved = np.zeros(k, dtype=bool)
        self.iterations = np.zeros(k, dtype=np.int64)
        self.solve_ms = nan()
        self.phase = np.zeros(k, dtype=np.int8)
        self.feet_on_pad = np.zeros(k, dtype=np.int8)
        self.gear_above_pad = nan()
        self.other_contact = np.zeros(k, dtype=bool)
        rows = min(BLOCK_ROWS, max(k, 1))
        self.pred_car_block = np.full((rows, p, 3), np.nan)
        self.plan_block = np.full((rows, p, 3), np.nan)

    @property
    def n_modes(self) -> int:
        return len(self.mode_names)

    @property
    def meas_accepted(self) -> list[bool]:
        """Per frame: did it start the track or update it (at once, or re-accepted as a maneuver)."""
        return [o in ("initialized", "accepted", "reaccepted") for o in self.meas_outcome]

    def view(self, name: str) -> np.ndarray:
        """The filled rows of one per-step array."""
        return np.asarray(getattr(self, name))[: self.steps]

    def block(self, name: str, start: int, stop: int) -> np.ndarray:
        """Rows [start, stop) of a path kept per block (``pred_car`` or ``plan``); they must be of the current
        block, which starts at a multiple of ``BLOCK_ROWS``."""
        rows = getattr(self, f"{name}_block")
        first = start % len(rows)
        if stop - start > len(rows) - first or start < self.steps - len(rows):
            raise ValueError(f"rows {start}..{stop} of {name} are not in the current block")
        return np.asarray(rows[first : first + (stop - start)])

    def append(
        self,
        t: float,
        truth: Truth,
        target: FloatArray,
        obs: Observation,
        log: StepLog,
        applied: FloatArray,
        frame_outlier: bool = False,
    ) -> None:
        """Log control step ``steps`` (then the next row); ``frame_outlier`` is the truth about this step's
        camera frame (a gross error the camera injected)."""
        k = self.steps
        b = k % len(self.plan_block)
        quad = truth.quad
        self.t[k] = t
        self.quad_pos[k] = quad.position_m
        self.quad_vel[k] = quad.velocity_mps
        self.quad_quat[k] = quad.quat_wxyz
        self.quad_rpy[k] = quad.rpy_rad
        self.quad_rates[k] = quad.body_rates_rps
        self.car_pos[k] = truth.car_position
        self.car_vel[k] = truth.car_velocity
        self.car_yaw[k] = truth.car_yaw
        self.car_speed[k] = truth.car_speed
        self.target[k] = target
        self.wind[k] = truth.wind
        self.delivered[k] = truth.rotor_thrusts
        estimate = log.estimate
        if estimate is not None:
            self.est_valid[k] = True
            self.est_pos[k] = estimate.position
            self.est_yaw[k] = estimate.yaw
            self.est_speed[k] = estimate.speed
            self.est_cov[k] = estimate.position_cov
            modes = estimate.mode_probabilities
            if modes.size == self.n_modes:
                self.est_modes[k] = modes
        if log.predicted_car is not None:
            self.pred_car_block[b] = log.predicted_car
            self.pred_end[k] = log.predicted_car[-1]
        else:
            self.pred_car_block[b] = np.nan
        result = log.mpc
        self.plan_block[b] = result.predicted[:, 0:3]
        self.own_pos[k] = log.state[0:3]
        self.disturbance[k] = log.disturbance
        self.wrench[k] = result.wrench
        self.thrusts[k] = applied
        self.solved[k] = result.solved
        self.iterations[k] = result.iterations
        self.solve_ms[k] = result.solve_time_s * 1e3
        self.phase[k] = PHASE_CODES[log.phase]
        self.feet_on_pad[k] = truth.feet_on_pad
        self.gear_above_pad[k] = truth.gear_above_pad_m
        self.other_contact[k] = truth.other_contact
        for t_capture in log.reaccepted:  # earlier frames shown to be a maneuver, applied after all
            i = len(self.meas_t) - 1 - self.meas_t[::-1].index(t_capture)
            self.meas_outcome[i] = "reaccepted"
        if obs.frame is not None:
            self.meas_t.append(obs.frame.t_capture)
            self.meas_z.append(log.frame_world if log.frame_world is not None else obs.frame.z)
            self.meas_outcome.append(log.frame)
            self.meas_outlier.append(frame_outlier)
        self.steps = k + 1


@dataclass(frozen=True, eq=False)
class Outcome:
    """How a run ended, what it cost, and the counters kept by its parts."""

    status: Status
    reason: str | None
    sim_time_s: float
    wall_time_s: float
    stage_s: dict[str, float]
    measurements: int
    dropped: int
    rejected: int
    not_solved: int
    solves: int


class Recorder(Protocol):
    """Streams a run as it goes: ``begin`` before the first step, ``write`` for each block of finished rows
    [start, stop) (at most ``BLOCK_ROWS``, each block's rows still in the trace), ``end`` once, whatever the
    status. ``quadtrack.recording`` writes Rerun files."""

    @property
    def wants_images(self) -> bool:
        """Whether to call ``image`` at each camera frame (the down camera's picture)."""
        ...

    def begin(self, trace: Trace, scene: SceneDescription, duration_s: float) -> None: ...

    def image(self, t: float) -> None: ...

    def write(self, trace: Trace, start: int, stop: int) -> None: ...

    def end(self, trace: Trace, outcome: Outcome) -> None: ...


class NullRecorder:
    wants_images = False

    def begin(self, trace: Trace, scene: SceneDescription, duration_s: float) -> None:
        return None

    def image(self, t: float) -> None:
        return None

    def write(self, trace: Trace, start: int, stop: int) -> None:
        return None

    def end(self, trace: Trace, outcome: Outcome) -> None:
        return None


def run(
    plant: Plant, autopilot: Autopilot, config: LoopConfig, recorder: Recorder | None = None
) -> tuple[Trace, Outcome]:
    """Run the closed loop to the scenario's end, a divergence, or Ctrl-C; always records the trace."""
    recorder = recorder or NullRecorder()
    dt = config.rates.control_dt
    offset = config.offset_m
    trace = Trace(
        horizon=autopilot.mpc.P,
        capacity=config.steps,
        dt=dt,
        mode_names=autopilot.estimator.mode_names,
        landing=autopilot.landing is not None,
    )
    status: Status = "ok"
    reason: str | None = None
    recorder.begin(trace, plant.scene, config.duration_s)
    written = 0
    wall0 = time.perf_counter()
    clock = StageClock()
    try:
        for k in range(config.steps):
            t = k * dt
            truth = plant.truth()
            target = truth.car_position + offset
            why = config.limits.violated(truth, target, plant.unstable())
            clock("physics")
            if why is not None:
                status, reason = "diverged", why
                break
            obs = plant.observe(k, t)
            if obs.frame is not None and recorder.wants_images:
                recorder.image(t)
            clock("camera")
            thrusts, log = autopilot.step(obs, clock)
            applied = plant.actuate(thrusts)
            clock("allocation")
            m = plant.last_measurement
            trace.append(t, truth, target, obs, log, applied, m is not None and m.outlier)
            if trace.steps - written == BLOCK_ROWS:
                recorder.write(trace, written, trace.steps)
                written = trace.steps
            clock("recording")
            plant.advance()
            clock("physics")
    except KeyboardInterrupt:
        status, reason = "interrupted", f"interrupted at t = {trace.steps * dt:.2f} s"
    wall = time.perf_counter() - wall0
    cam = plant.camera_stats
    outcome = Outcome(
        status=status,
        reason=reason,
        sim_time_s=trace.steps * dt,
        wall_time_s=wall,
        stage_s=clock.seconds,
        measurements=cam.delivered,
        dropped=cam.dropped + cam.out_of_view,
        rejected=trace.meas_outcome.count("rejected"),
        not_solved=int(np.count_nonzero(~trace.view("solved"))),
        solves=trace.steps - int(np.count_nonzero(trace.view("phase") == PHASE_CODES["landed"])),  # idle: none
    )
    t_rec = time.perf_counter()
    with finishing():
        if trace.steps > written:
            recorder.write(trace, written, trace.steps)
        recorder.end(trace, outcome)
    clock.seconds["recording"] += time.perf_counter() - t_rec  # the same dict as outcome.stage_s
    return trace, outcome


class Terminated(KeyboardInterrupt):
    """SIGTERM (``timeout``, CI cancellation, ``kill``), handled like Ctrl-C: the run stops and keeps its outputs."""


def _terminate(signum: int, frame: object) -> None:
    raise Terminated


@contextlib.contextmanager
def stoppable() -> Iterator[None]:
    """SIGTERM stops the work inside like Ctrl-C does (as ``Terminated``, a ``KeyboardInterrupt``), also in a
    process started with SIGINT ignored (a shell's background job). Only the main thread handles signals;
    elsewhere this does nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextlib.contextmanager
def finishing() -> Iterator[None]:
    """Hold off Ctrl-C and SIGTERM while a run's outputs are written: the run is over, and its files are what
    the user wants to keep. (Only the main thread can handle signals; elsewhere this does nothing.)"""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, signal.SIG_IGN) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
