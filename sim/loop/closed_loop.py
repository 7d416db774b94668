"""The closed loop: the plant and the autopilot, alternated once per control period.

Each step the plant gives its truth (kept for the metrics) and an observation; the autopilot (any
``quadtrack.contracts.Autopilot``) answers with a command and a step log; the loop allocates the command to the
rotors, the plant applies the thrusts and advances. The loop appends everything to a ``Trace`` of numpy arrays
at the control rate, one per declared ``Column``, and streams it to a ``Recorder``, whatever the status. It
knows nothing of YAML or Rerun.
"""

from __future__ import annotations

import contextlib
import signal
import threading
import time
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal, Protocol

import numpy as np

from quadtrack.contracts import PHASES, Autopilot, Command, FloatArray, Observation, StepLog, TraceColumn
from quadtrack.control.allocation import Allocator
from quadtrack.plugins import PluginFault, fixtures
from quadtrack.world.limits import Limits
from quadtrack.world.timing import Rates

if TYPE_CHECKING:  # the loop only passes these along; importing them would pull in MuJoCo for the metrics
    from quadtrack.world.plant import Plant, Truth
    from quadtrack.world.scene import SceneDescription

# behind: it fell too far behind (quadtrack.world.limits); error: the autopilot raised or commanded something no rotor
# can be sent (its step is not applied, the run ends and keeps its outputs)
Status = Literal["ok", "diverged", "behind", "interrupted", "error"]
# Wall time of each part of a control step: the plant's physics and sensors ("camera": the observation), the
# autopilot's stages, "actuation" (the command allocated to the rotors and applied to MuJoCo) and "recording"
# (the trace logging in the loop plus the recorder's work after it).
STAGES = ("physics", "camera", "estimation", "prediction", "control", "actuation", "recording")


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
    true car position plus it), the divergence limits, the rotor allocation that turns a command into thrusts,
    and whether the flight's mission is to land on the car."""

    rates: Rates
    duration_s: float
    offset_m: FloatArray
    limits: Limits
    allocator: Allocator
    landing: bool = False

    @property
    def steps(self) -> int:
        return round(self.duration_s * self.rates.control_hz)


PHASE_CODES = {name: i for i, name in enumerate(PHASES)}
TRACKING = PHASE_CODES["track"]  # the phase code of a flight that has not begun to land
BLOCK_ROWS = 1024  # rows per recorded block: the trace's heavy rows live this long; one Rerun chunk each
WRITE_EVERY_S = 1.0  # wall time: rows go to the recorder at least this often (a killed run loses at most this)
CLIP_TOLERANCE_N = 1e-6  # a rotor thrust this far outside its range counts as clipped (a QP meets its bounds to ~1e-9)


@dataclass(frozen=True, eq=False)
class Step:
    """Everything one control step produced, from which each trace column takes its value."""

    t: float
    truth: Truth
    target: FloatArray
    obs: Observation
    log: StepLog
    wrench: FloatArray  # the commanded wrench [Fz, tau]
    applied: FloatArray  # the rotor thrusts applied (clipped)
    components: Mapping[str, object] = field(default_factory=dict)  # the world components' columns, by full name
    fixtures: Mapping[str, object] = field(default_factory=dict)  # the fixtures' columns, by name


MODES = "modes"  # a column dimension: one per estimator mode


@dataclass(frozen=True)
class Column:
    """One per-step array of the trace: its name, the shape of a row (``MODES``: the estimator's number of
    modes), unit, meaning, element type, and where a step's value comes from (``None``: leave the row unset,
    NaN / False / 0)."""

    name: str
    shape: tuple[int | str, ...]
    unit: str
    meaning: str
    source: Callable[[Step], object]
    dtype: type = float


def _estimate(attr: str) -> Callable[[Step], object]:
    def get(step: Step) -> object:
        e = step.log.estimate
        return None if e is None else getattr(e, attr)

    return get


def _modes(step: Step) -> object:
    e = step.log.estimate
    return None if e is None or not e.mode_probabilities.size else e.mode_probabilities


def _pred_end(step: Step) -> object:
    p = step.log.predicted_car
    return None if p is None else p[-1]


# The trace's columns, in one declaration: the loop fills them, the metrics and the recorder read them by name.
COLUMNS: tuple[Column, ...] = (
    Column("t", (), "s", "control instant", lambda s: s.t),
    Column("quad_pos", (3,), "m", "the quad's true position", lambda s: s.truth.quad.position_m),
    Column("quad_vel", (3,), "m/s", "its true velocity", lambda s: s.truth.quad.velocity_mps),
    Column("quad_quat", (4,), "", "its true orientation (wxyz)", lambda s: s.truth.quad.quat_wxyz),
    Column("quad_rpy", (3,), "rad", "its true roll, pitch, yaw", lambda s: s.truth.quad.rpy_rad),
    Column("quad_rates", (3,), "rad/s", "its true body rates", lambda s: s.truth.quad.body_rates_rps),
    Column("car_pos", (3,), "m", "the car's true position", lambda s: s.truth.car_position),
    Column("car_vel", (3,), "m/s", "the car's true velocity", lambda s: s.truth.car_velocity),
    Column("car_yaw", (), "rad", "the car's true heading", lambda s: s.truth.car_yaw),
    Column("car_speed", (), "m/s", "the car's true speed", lambda s: s.truth.car_speed),
    Column(
        "car_in_view",
        (),
        "",
        "the car's fiducial whole in the down camera's picture",
        lambda s: s.truth.car_in_view,
        bool,
    ),
    Column("target", (3,), "m", "where the quad should be: the true car position plus the offset", lambda s: s.target),
    Column("wind", (3,), "m/s", "the true wind", lambda s: s.truth.wind),
    Column("delivered", (4,), "N", "the thrusts the rotors delivered (truth)", lambda s: s.truth.rotor_thrusts),
    Column("est_valid", (), "", "the autopilot had a car estimate", lambda s: s.log.estimate is not None, bool),
    Column("est_pos", (3,), "m", "the car estimate's position", _estimate("position")),
    Column("est_yaw", (), "rad", "its heading", _estimate("yaw")),
    Column("est_speed", (), "m/s", "its speed", _estimate("speed")),
    Column("est_cov", (3, 3), "m^2", "its position covariance", _estimate("position_cov")),
    Column("est_modes", (MODES,), "", "its mode probabilities", _modes),
    Column("pred_end", (3,), "m", "the car position predicted for the end of the horizon", _pred_end),
    Column(
        "own_pos",
        (3,),
        "m",
        "the position the autopilot flew on (its measurement, carried to now)",
        lambda s: s.log.state[0:3],
    ),
    Column("disturbance", (3,), "m/s^2", "the autopilot's disturbance estimate", lambda s: s.log.disturbance),
    Column("wrench", (4,), "N, N m", "the commanded wrench [Fz, tau]", lambda s: s.wrench),
    Column("thrusts", (4,), "N", "the rotor thrusts commanded, as applied (clipped)", lambda s: s.applied),
    Column("solved", (), "", "the controller solved its problem", lambda s: s.log.report.solved, bool),
    Column("optimized", (), "", "the controller solved a problem this step", lambda s: s.log.report.optimizes, bool),
    Column("iterations", (), "", "the controller's solver iterations", lambda s: s.log.report.iterations, np.int64),
    Column("solve_ms", (), "ms", "the controller's CPU time", lambda s: s.log.report.solve_time_s * 1e3),
    Column("phase", (), "", "the mission phase, an index into PHASES", lambda s: PHASE_CODES[s.log.phase], np.int8),
    Column(
        "feet_on_pad",
        (),
        "",
        "the truth: how many feet stand on the car's landing pad",
        lambda s: s.truth.feet_on_pad,
        np.int8,
    ),
    Column(
        "gear_above_pad",
        (),
        "m",
        "the truth: the lowest foot's height above the pad",
        lambda s: s.truth.gear_above_pad_m,
    ),
    Column(
        "other_contact",
        (),
        "",
        "the truth: any other part of the quad touching anything",
        lambda s: s.truth.other_contact,
        bool,
    ),
)


def _fixture_column(declared: TraceColumn) -> Column:
    """A fixture's declared column as the trace keeps it, under its own name, in every run's trace."""
    name = declared.name
    return Column(name, declared.shape, declared.unit, declared.meaning, lambda s: s.fixtures.get(name), declared.dtype)


# the fixtures' columns (``quadtrack.contracts.Fixture``: every registered one's, in every run) after the core's
COLUMNS += tuple(_fixture_column(c) for cls in fixtures() for c in cls.columns)
COLUMN = {c.name: c for c in COLUMNS}


def component_column(name: str, declared: TraceColumn) -> Column:
    """A world component's declared column as the trace keeps it, under its full name (``sensors.gps.fix_m``)."""
    return Column(
        name, declared.shape, declared.unit, declared.meaning, lambda s: s.components.get(name), declared.dtype
    )


@dataclass(eq=False)
class Trace:
    """Everything logged at the K control steps (rows beyond ``steps`` are unused), world frame, SI units: one
    array per ``Column`` of ``COLUMNS`` (``trace.column(name)``, the filled rows ``trace.view(name)``).

    The per-step arrays cover the whole run (about 60 numbers a step: 100 MB for an hour at 50 Hz). The paths
    made at each step, the car's predicted path and the controller's planned quad path ((P, 3) each), are kept
    for the last ``BLOCK_ROWS`` steps only (``block``): the recorder streams them out block by block. Frames are
    kept per frame: their capture time, the world pose the estimator was given, what became of them, and the
    truth about whether the camera injected a gross error.
    """

    horizon: int  # P: the instants of the predicted and planned paths
    capacity: int
    dt: float
    mode_names: tuple[str, ...] = ()
    landing: bool = False  # the flight's mission is to land on the car
    horizon_steps: int = 0  # the horizon's end in control steps (default: P)
    steps: int = 0
    meas_t: list[float] = field(default_factory=list)
    meas_z: list[FloatArray] = field(default_factory=list)
    meas_outcome: list[str | None] = field(default_factory=list)  # a FrameOutcome, or "reaccepted"
    meas_outlier: list[bool] = field(default_factory=list)  # the truth: the camera injected a gross error
    extra: tuple[Column, ...] = ()  # the world components' columns (``component_column``), after ``COLUMNS``

    def __post_init__(self) -> None:
        k, p = self.capacity, self.horizon
        if not self.horizon_steps:
            self.horizon_steps = p
        self._columns: dict[str, np.ndarray] = {}
        self.columns = COLUMNS + self.extra
        self.names = frozenset(c.name for c in self.columns)
        for c in self.columns:
            shape = tuple(len(self.mode_names) if d == MODES else int(d) for d in c.shape)
            fill = np.nan if c.dtype is float else 0
            self._columns[c.name] = np.full((k, *shape), fill, dtype=c.dtype)
        self._fills = [(c.source, self._columns[c.name], c.name) for c in self.columns]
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

    def column(self, name: str) -> np.ndarray:
        """The whole array of one column (rows beyond ``steps`` unused)."""
        return self._columns[name]

    def view(self, name: str) -> np.ndarray:
        """The filled rows of one column."""
        return self._columns[name][: self.steps]

    def rows(self, name: str, start: int, stop: int) -> np.ndarray:
        """Rows [start, stop) of one column."""
        return self._columns[name][start:stop]

    def block(self, name: str, start: int, stop: int) -> np.ndarray:
        """Rows [start, stop) of a path kept per block (``pred_car`` or ``plan``); they must be of the current
        block, which starts at a multiple of ``BLOCK_ROWS``."""
        rows = getattr(self, f"{name}_block")
        first = start % len(rows)
        if stop - start > len(rows) - first or start < self.steps - len(rows):
            raise ValueError(f"rows {start}..{stop} of {name} are not in the current block")
        return np.asarray(rows[first : first + (stop - start)])

    def append(self, step: Step, frame_outlier: bool = False) -> None:
        """Log control step ``steps`` (then the next row); ``frame_outlier`` is the truth about this step's
        camera frame (a gross error the camera injected)."""
        k = self.steps
        b = k % len(self.plan_block)
        for source, array, _ in self._fills:
            value = source(step)
            if value is not None:
                array[k] = value
        log = step.log
        self.pred_car_block[b] = np.nan if log.predicted_car is None else log.predicted_car
        planned = log.report.planned_positions
        self.plan_block[b] = np.nan if planned is None else planned
        for t_capture in log.reaccepted:  # earlier frames shown to be a maneuver, applied after all
            i = len(self.meas_t) - 1 - self.meas_t[::-1].index(t_capture)
            self.meas_outcome[i] = "reaccepted"
        frame = step.obs.frame
        if frame is not None:
            self.meas_t.append(frame.t_capture)
            self.meas_z.append(log.frame_world if log.frame_world is not None else frame.z)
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
    clipped: int = 0  # steps whose command asked a rotor for a thrust outside its range (clipped to it)
    # wall time (s) from each step's observation to its command: the autopilot's estimation, prediction, control
    step_s: FloatArray = field(default_factory=lambda: np.zeros(0))
    components: Mapping[str, object] = field(default_factory=dict)  # the world components' summaries, by name


class Recorder(Protocol):
    """Streams a run as it goes: ``begin`` before the first step, ``write`` for each block of finished rows
    [start, stop) (at most ``BLOCK_ROWS``, each block's rows still in the trace), ``end`` once, whatever the
    status. ``quadtrack.loop.recording`` writes Rerun files."""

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


class Stepper:
    """The closed loop one control step at a time, driven from outside: ``run`` drives it with an autopilot,
    ``quadtrack.envs.track`` with a policy. Each step ``observe`` checks the truth against the limits and returns
    the autopilot's observation (``None``: the run is over, ``status`` says why), then ``apply`` sends a command
    and logs the step; ``finish`` once at the end (whatever the status) writes the rest to the recorder and
    returns the ``Outcome``. ``stop`` ends the run early (``error``, ``interrupted``). The recorder's ``begin``
    is called on construction and the wall clock starts then.

    ``lap`` is the stage clock: time spent outside the stepper between ``observe`` and ``apply`` (an autopilot's
    step) should be charged with it (``run`` passes it to the autopilot), else it goes to the next stage the
    stepper laps."""

    def __init__(
        self,
        plant: Plant,
        config: LoopConfig,
        horizon_times: FloatArray,
        mode_names: tuple[str, ...],
        recorder: Recorder | None = None,
    ) -> None:
        self.plant = plant
        self.config = config
        self.recorder = recorder or NullRecorder()
        self.dt = dt = config.rates.control_dt
        times = np.asarray(horizon_times, dtype=float)
        columns = getattr(plant, "component_columns", None)  # the world components' own columns, if any
        declared: list[tuple[str, TraceColumn]] = columns() if columns is not None else []
        self.trace = Trace(
            horizon=times.size,
            capacity=config.steps,
            dt=dt,
            mode_names=tuple(mode_names),
            landing=config.landing,
            horizon_steps=max(1, round(float(times[-1]) / dt)) if times.size else 1,
            extra=tuple(component_column(name, c) for name, c in declared),
        )
        self._component_rows: Mapping[str, object] = {}
        self.status: Status = "ok"
        self.reason: str | None = None
        self.clipped = 0
        self.done = False
        self.outcome: Outcome | None = None
        self.t = 0.0
        self.truth: Truth | None = None  # the truth read by the last ``observe``, and its target
        self.target: FloatArray | None = None
        self.applied: FloatArray | None = None  # the thrusts the last ``apply`` applied
        self._obs: Observation | None = None
        self._written = 0
        self.recorder.begin(self.trace, plant.scene, config.duration_s)
        self._wall0 = self._written_at = time.perf_counter()
        self.lap = StageClock()
        self._observed_at = self._wall0
        self.step_s: list[float] = []  # wall time from each observation to its command

    def observe(self) -> Observation | None:
        """The next step's observation, or ``None`` if the run is over: the scenario's end, a limit violated
        (``diverged``, ``behind``), or an earlier ``stop``."""
        if self.done:
            return None
        k = self.trace.steps
        if k >= self.config.steps:
            self.done = True
            return None
        plant, clock = self.plant, self.lap
        self.t = t = k * self.dt
        self.truth = truth = plant.truth()
        self.target = target = truth.car_position + self.config.offset_m
        why = self.config.limits.violated(truth, target, plant.unstable())
        clock("physics")
        if why is not None:
            self.stop("diverged" if why.kind == "lost" else "behind", f"{why.reason} at t = {t:.2f} s")
            return None
        self._obs = obs = plant.observe()
        if self.trace.extra:  # the components' values at this step (their sensors sampled now)
            self._component_rows = plant.component_rows()
        if plant.camera_sampled and self.recorder.wants_images:
            self.recorder.image(t)  # each picture when it is taken, whether or not it delivers a frame
        clock("camera")
        self._observed_at = time.perf_counter()
        return obs

    def apply(self, command: Command, log: StepLog) -> bool:
        """Send the command for the observed step, log the step with ``log`` and advance the plant one control
        period. A command no rotor can take ends the run with status ``error`` (nothing is sent); False then."""
        obs, truth, target = self._obs, self.truth, self.target
        if self.done or obs is None or truth is None or target is None:
            raise RuntimeError("apply() needs an observe() that returned an observation first")
        self._obs = None
        self.step_s.append(time.perf_counter() - self._observed_at)  # what the autopilot took to answer
        t, plant, clock, allocator = self.t, self.plant, self.lap, self.config.allocator
        bad = command.problem() if isinstance(command, Command) else f"is not a Command: {command!r}"
        if bad is not None:
            self.stop("error", f"the autopilot's command at t = {t:.2f} s {bad}; nothing was sent")
            return False
        requested = allocator.requested_thrusts(command)
        thrusts = allocator.clip(requested)
        if np.any(np.abs(thrusts - requested) > CLIP_TOLERANCE_N):
            self.clipped += 1
        self.applied = applied = plant.actuate(thrusts, command)
        wrench = allocator.command_wrench(command)
        clock("actuation")
        trace = self.trace
        rows = self._component_rows
        step = Step(t, truth, target, obs, log, wrench, applied, rows, plant.fixture_rows())
        trace.append(step, plant.last_frame_outlier)
        # a block's end (its paths are overwritten next), or WRITE_EVERY_S since the last write (a slow run)
        now = time.perf_counter()
        if trace.steps % BLOCK_ROWS == 0 or now - self._written_at >= WRITE_EVERY_S:
            self.recorder.write(trace, self._written, trace.steps)
            self._written, self._written_at = trace.steps, now
        clock("recording")
        plant.advance()
        clock("physics")
        return True

    def _summaries(self, trace: Trace) -> Mapping[str, object]:
        """The world components' sections of the metrics (a plant that has none: none)."""
        summaries = getattr(self.plant, "component_summaries", None)
        return summaries(trace) if summaries is not None else {}

    def stop(self, status: Status, reason: str) -> None:
        """End the run now with this status and reason (the step observed last is not applied)."""
        self.status, self.reason, self.done = status, reason, True

    def interrupt(self) -> None:
        """End the run as Ctrl-C does: ``interrupted`` at the time of the steps done."""
        self.stop("interrupted", f"interrupted at t = {self.trace.steps * self.dt:.2f} s")

    def finish(self) -> Outcome:
        """The run's outcome, once its last block of rows and its end are written to the recorder (Ctrl-C and
        SIGTERM held off meanwhile). A run not over yet ends here as it stands (status as it is)."""
        if self.outcome is not None:
            return self.outcome
        self.done = True
        trace, dt, clock = self.trace, self.dt, self.lap
        wall = time.perf_counter() - self._wall0
        cam = self.plant.camera_stats
        outcome = self.outcome = Outcome(
            status=self.status,
            reason=self.reason,
            sim_time_s=trace.steps * dt,
            wall_time_s=wall,
            stage_s=clock.seconds,
            measurements=cam.delivered,
            dropped=cam.dropped + cam.out_of_view,
            rejected=trace.meas_outcome.count("rejected"),
            not_solved=int(np.count_nonzero(~trace.view("solved"))),
            # steps on which the controller solved a problem (a PD controller solves none; idle on the pad: none)
            solves=int(np.count_nonzero(trace.view("optimized") & (trace.view("phase") != PHASE_CODES["landed"]))),
            clipped=self.clipped,
            step_s=np.array(self.step_s),
            components=self._summaries(trace),
        )
        t_rec = time.perf_counter()
        with finishing():
            if trace.steps > self._written:
                self.recorder.write(trace, self._written, trace.steps)
            self.recorder.end(trace, outcome)
        clock.seconds["recording"] += time.perf_counter() - t_rec  # the same dict as outcome.stage_s
        return outcome


def run(
    plant: Plant, autopilot: Autopilot, config: LoopConfig, recorder: Recorder | None = None
) -> tuple[Trace, Outcome]:
    """Run the closed loop to the scenario's end, a divergence, or Ctrl-C; always records the trace."""
    with held() as signals:  # a Ctrl-C while the recording starts: the run ends at once, its outputs written
        loop = Stepper(plant, config, autopilot.horizon_times, tuple(autopilot.mode_names), recorder)
    if signals:
        loop.interrupt()
    clock = loop.lap
    try:
        while (obs := loop.observe()) is not None:
            try:
                command, log = autopilot.step(obs, clock)
            except PluginFault as exc:  # a guarded part failed (quadtrack.plugins): it names itself
                loop.stop("error", f"at t = {loop.t:.2f} s, {exc}")
                break
            except (Exception, SystemExit) as exc:  # a part of the autopilot failed: the run ends, nothing is sent
                loop.stop("error", f"the autopilot raised at t = {loop.t:.2f} s: {type(exc).__name__}: {exc}")
                break
            loop.apply(command, log)
    except KeyboardInterrupt:
        loop.interrupt()
    return loop.trace, loop.finish()


class Terminated(KeyboardInterrupt):
    """SIGTERM (``timeout``, CI cancellation, ``kill``), handled like Ctrl-C: the run stops and keeps its outputs."""


def _terminate(signum: int, frame: object) -> None:
    raise Terminated


@contextlib.contextmanager
def stoppable() -> Iterator[None]:
    """SIGTERM stops the work inside like Ctrl-C does (as ``Terminated``, a ``KeyboardInterrupt``), and SIGINT
    does also in a process started with SIGINT ignored (a shell's background job). Only the main thread handles
    signals; elsewhere this does nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _terminate)
    # a background job inherits SIGINT ignored, and Python then installs no handler: Ctrl-C's, explicitly
    previous_int = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
        signal.signal(signal.SIGINT, previous_int)


@contextlib.contextmanager
def held() -> Iterator[list[int]]:
    """Note SIGINT and SIGTERM instead of acting on them (the list: those that came) while a run starts, where an
    interrupt would leave no run to end with its outputs. Only signals handled in Python (``stoppable``), only in
    the main thread: a signal ignored, or left to the system (a bench's worker), stays so."""
    came: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield came
        return
    handled = [s for s in (signal.SIGINT, signal.SIGTERM) if callable(signal.getsignal(s))]
    previous = {s: signal.signal(s, lambda signum, _: came.append(signum)) for s in handled}
    try:
        yield came
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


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
