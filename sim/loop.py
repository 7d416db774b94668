"""The closed loop: physics, camera, estimator, predictor, MPC and rotors, wired in one plain loop.

The loop knows nothing of YAML or Rerun: it takes built parts (``sim.factory``), fills a ``Trace`` of numpy
arrays at the control rate, and hands it to a ``Recorder`` when it ends, whatever the status.
"""

from __future__ import annotations

import contextlib
import math
import signal
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Literal, Protocol

import numpy as np

from control.model import state_vector
from control.mpc import MPCResult, Reference
from estimation.estimator import CarEstimate
from sim.factory import Parts
from sim.transforms import FloatArray
from sim.world import QuadState

Status = Literal["ok", "diverged", "interrupted"]
# Wall time of each part of a control step. "allocation" is applying the rotor commands to MuJoCo (the 4x4
# wrench-to-thrust map itself is inside the MPC's solve, which returns thrusts); "recording" is the trace
# logging in the loop plus the recorder's work after it.
STAGES = ("physics", "camera", "estimation", "prediction", "mpc", "allocation", "recording")


@dataclass(eq=False)
class Trace:
    """Everything logged at the K control steps (rows beyond ``steps`` are unused).

    World frame, SI units. ``pred_car`` (K, P, 3) is the car's predicted path made at step k for the P
    instants after it; ``plan`` (K, P, 3) the MPC's predicted quad path; measurements are kept per frame.
    """

    horizon: int
    capacity: int
    dt: float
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
    est_valid: np.ndarray = field(init=False)
    est_pos: FloatArray = field(init=False)
    est_yaw: FloatArray = field(init=False)
    est_speed: FloatArray = field(init=False)
    est_cov: FloatArray = field(init=False)
    pred_car: FloatArray = field(init=False)
    plan: FloatArray = field(init=False)
    wrench: FloatArray = field(init=False)
    thrusts: FloatArray = field(init=False)
    solved: np.ndarray = field(init=False)
    iterations: np.ndarray = field(init=False)
    solve_ms: FloatArray = field(init=False)
    meas_t: list[float] = field(default_factory=list)
    meas_z: list[FloatArray] = field(default_factory=list)
    meas_accepted: list[bool] = field(default_factory=list)

    def __post_init__(self) -> None:
        k, p = self.capacity, self.horizon
        nan3 = lambda: np.full((k, 3), np.nan)  # noqa: E731
        self.t = np.full(k, np.nan)
        self.quad_pos, self.quad_vel, self.quad_rpy, self.quad_rates = nan3(), nan3(), nan3(), nan3()
        self.quad_quat = np.full((k, 4), np.nan)
        self.car_pos, self.car_vel, self.target, self.est_pos = nan3(), nan3(), nan3(), nan3()
        self.car_yaw, self.car_speed = np.full(k, np.nan), np.full(k, np.nan)
        self.est_valid = np.zeros(k, dtype=bool)
        self.est_yaw, self.est_speed = np.full(k, np.nan), np.full(k, np.nan)
        self.est_cov = np.full((k, 3, 3), np.nan)
        self.pred_car = np.full((k, p, 3), np.nan)
        self.plan = np.full((k, p, 3), np.nan)
        self.wrench, self.thrusts = np.full((k, 4), np.nan), np.full((k, 4), np.nan)
        self.solved = np.zeros(k, dtype=bool)
        self.iterations = np.zeros(k, dtype=np.int64)
        self.solve_ms = np.full(k, np.nan)

    def view(self, name: str) -> np.ndarray:
        """The filled rows of one array."""
        return np.asarray(getattr(self, name))[: self.steps]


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
    """Receives the finished trace (any status). ``sim.recording`` writes Rerun files."""

    def record(self, trace: Trace, outcome: Outcome, parts: Parts) -> None: ...


class NullRecorder:
    def record(self, trace: Trace, outcome: Outcome, parts: Parts) -> None:
        return None


def divergence(parts: Parts, position: FloatArray, quat: FloatArray, target: FloatArray) -> str | None:
    """Why the quad counts as lost, or ``None``."""
    cfg = parts.config
    if not math.isfinite(float(position.sum()) + float(quat.sum())):
        return "non-finite quad state"
    if parts.world.unstable():
        return "non-finite quad state: MuJoCo met NaN/Inf and reset the simulation"
    _, x, y, _ = quat
    cos_tilt = 1.0 - 2.0 * (x * x + y * y)  # body z . world z
    if cos_tilt < math.cos(cfg.max_tilt_rad):
        return f"flipped: tilt {math.degrees(math.acos(max(-1.0, min(1.0, cos_tilt)))):.0f} deg"
    if position[2] < cfg.min_altitude_m:
        return f"hit the ground: altitude {position[2]:.2f} m"
    distance = float(np.linalg.norm(position - target))
    if distance > cfg.max_distance_m:
        return f"left the bounding box: {distance:.1f} m from the target"
    return None


def run(parts: Parts, recorder: Recorder | None = None) -> tuple[Trace, Outcome]:
    """Run the closed loop to the scenario's end, a divergence, or Ctrl-C; always records the trace."""
    recorder = recorder or NullRecorder()
    cfg = parts.config
    world, car, camera, estimator, predictor, mpc = (
        parts.world,
        parts.car,
        parts.camera,
        parts.estimator,
        parts.predictor,
        parts.mpc,
    )
    dt = cfg.rates.control_dt
    n_phys = cfg.rates.physics_per_control
    horizon_times = np.arange(1, mpc.P + 1, dtype=float) * dt
    trace = Trace(horizon=mpc.P, capacity=cfg.steps, dt=dt)
    stage = dict.fromkeys(STAGES, 0.0)
    status: Status = "ok"
    reason: str | None = None
    start_state = world.quad_state()
    hold = Reference(
        np.tile(start_state.position_m, (mpc.P, 1)),
        np.zeros((mpc.P, 3)),
        np.full(mpc.P, start_state.rpy_rad[2]),
        np.full(mpc.P, -np.inf),
    )
    hold_yaw = float(start_state.rpy_rad[2])
    clock = time.perf_counter
    wall0 = clock()
    try:
        for k in range(cfg.steps):
            t = k * dt
            t0 = clock()
            quad = world.quad_state()
            car_pos, car_vel = car.position, car.velocity
            target = car_pos + cfg.offset_m
            why = divergence(parts, quad.position_m, quad.quat_wxyz, target)
            if why is not None:
                status, reason = "diverged", why
                break
            t1 = clock()
            frame = camera.measure(k, t)
            t2 = clock()
            updates_before = estimator.stats.updates
            if frame is not None:
                estimate = estimator.step(t, frame.z, frame.t_capture)
                trace.meas_t.append(frame.t_capture)
                trace.meas_z.append(frame.z)
                trace.meas_accepted.append(estimator.stats.updates > updates_before)
            else:
                estimate = estimator.step(t)
            t3 = clock()
            if estimate is not None:
                predictor.observe(estimate)
                pred = predictor.predict(horizon_times)
                ref_yaw = pred.yaw if cfg.follow_yaw else np.full(mpc.P, hold_yaw)
                reference = Reference(
                    pred.positions + cfg.offset_m,
                    pred.velocities,
                    ref_yaw,
                    pred.positions[:, 2] + cfg.floor_above_car_m,
                )
                trace.pred_car[k] = pred.positions
            else:
                reference = hold
            t4 = clock()
            x = state_vector(quad.position_m, quad.velocity_mps, quad.rpy_rad, quad.body_rates_rps)
            result = mpc.solve(x, reference)
            t5 = clock()
            applied = world.set_rotor_thrusts(result.thrusts)
            t6 = clock()
            _log(trace, k, t, quad, car_pos, car_vel, car.yaw, car.speed, target, estimate, result, applied)
            trace.steps = k + 1
            t7 = clock()
            for _ in range(n_phys):
                car.advance()
                x_c, y_c, z_c, yaw_c = car.pose()
                world.set_car_pose((x_c, y_c, z_c), yaw_c)
                world.step()
            t8 = clock()
            stage["physics"] += (t1 - t0) + (t8 - t7)
            stage["camera"] += t2 - t1
            stage["estimation"] += t3 - t2
            stage["prediction"] += t4 - t3
            stage["mpc"] += t5 - t4
            stage["allocation"] += t6 - t5
            stage["recording"] += t7 - t6
    except KeyboardInterrupt:
        status, reason = "interrupted", f"interrupted at t = {trace.steps * dt:.2f} s"
    wall = clock() - wall0
    outcome = Outcome(
        status=status,
        reason=reason,
        sim_time_s=trace.steps * dt,
        wall_time_s=wall,
        stage_s=stage,
        measurements=camera.stats.delivered,
        dropped=camera.stats.dropped + camera.stats.out_of_view,
        rejected=estimator.stats.rejected,
        not_solved=mpc.not_solved,
        solves=mpc.solves,
    )
    t_rec = clock()
    with finishing():
        recorder.record(trace, outcome, parts)
    stage["recording"] += clock() - t_rec  # the same dict as outcome.stage_s: the metrics include it
    return trace, outcome


@contextlib.contextmanager
def finishing() -> Iterator[None]:
    """Hold off Ctrl-C while a run's outputs are written: the run is over, and its files are what the user
    wants to keep. (Only the main thread can handle signals; elsewhere this does nothing.)"""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _log(
    trace: Trace,
    k: int,
    t: float,
    quad: QuadState,
    car_pos: FloatArray,
    car_vel: FloatArray,
    car_yaw: float,
    car_speed: float,
    target: FloatArray,
    estimate: CarEstimate | None,
    result: MPCResult,
    applied: FloatArray,
) -> None:
    trace.t[k] = t
    trace.quad_pos[k] = quad.position_m
    trace.quad_vel[k] = quad.velocity_mps
    trace.quad_quat[k] = quad.quat_wxyz
    trace.quad_rpy[k] = quad.rpy_rad
    trace.quad_rates[k] = quad.body_rates_rps
    trace.car_pos[k] = car_pos
    trace.car_vel[k] = car_vel
    trace.car_yaw[k] = car_yaw
    trace.car_speed[k] = car_speed
    trace.target[k] = target
    if estimate is not None:
        trace.est_valid[k] = True
        trace.est_pos[k] = estimate.position
        trace.est_yaw[k] = estimate.yaw
        trace.est_speed[k] = estimate.speed
        trace.est_cov[k] = estimate.position_cov
    trace.plan[k] = result.predicted[:, 0:3]
    trace.wrench[k] = result.wrench
    trace.thrusts[k] = applied
    trace.solved[k] = result.solved
    trace.iterations[k] = result.iterations
    trace.solve_ms[k] = result.solve_time_s * 1e3
