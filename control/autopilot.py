"""The autopilot: the quad's flight software, from what its sensors deliver to what its rotors get.

It sees what a real quadrotor sees, an ``Observation`` per control step: the camera frame of the car (if one
arrived) and its own state measurement. It never sees the simulator or the truth. Each step it

1. carries its state measurement, which may be late, forward to now with the commands in force since
   (``control.disturbance.Propagator``), and with offset-free tracking updates its disturbance estimate;
2. turns a camera frame seen in its camera's frame into a world pose with its own state estimate at the
   frame's capture time (``camera.frame: body``);
3. runs car estimator -> predictor -> reference (the car's predicted path + the tracking offset) -> controller;
   the reference carries, beside the positions, velocities and headings at the controller's horizon times, the
   accelerations and heading rates there (the predictor's own when its ``Prediction`` has them, else finite
   differences of the velocities and headings over the horizon times) and the point to track now
   (``Reference.now``: the first instant carried back to now by its velocity, acceleration and heading rate)

and returns the controller's command with a typed ``StepLog`` of what it decided. Before the car's first frame it
holds the position and heading of its first state measurement; with a camera that has a field of view it searches
for the car once none has come for ``lost_after_s`` (``control.acquisition``).

Its parts are any ``CarEstimator``, ``Predictor`` and ``Controller`` (``quadtrack.contracts``): it uses nothing of
them but those Protocols. What it needs to know of the quad itself (its mass, the hover wrench, the rotors'
lag) is the ``Airframe``.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from dataclasses import dataclass, field
from typing import Annotated, Literal

import numpy as np

from quadtrack.contracts import (
    ATT,
    CAR_ROOF_M,
    POS,
    VEL,
    Airframe,
    CameraFrame,
    CarEstimate,
    CarEstimator,
    Command,
    Controller,
    ControllerReport,
    FlightState,
    FloatArray,
    IncompatibleEstimate,
    Lap,
    Mission,
    MissionInput,
    Observation,
    Phase,
    Prediction,
    Predictor,
    Reference,
    ReferencePoint,
    StateMeasurement,
    StepLog,
    no_lap,
)
from quadtrack.control.acquisition import SearchPattern
from quadtrack.control.allocation import Allocator
from quadtrack.control.disturbance import OBSERVER_TIME_CONSTANT_S, CommandLog, DisturbanceObserver, Propagator
from quadtrack.control.landing import LandingConfig, LandingPlanner
from quadtrack.control.linear_model import RELINEARIZE_DEG, YAW, state_vector
from quadtrack.control.missions import LandMission, TrackMission
from quadtrack.geometry import pose_covariance_turned, quat_to_matrix, rpy_to_quat, wrap_angle
from quadtrack.settings import Setting

YawMode = Literal["follow", "hold"]


@dataclass(frozen=True)
class AutopilotConfig:
    """The tracking task. The settings a scenario gives (``quad.offset_m``, ``quad.yaw``, ``mpc.floor_margin_m``,
    ``mpc.offset_free``) state their unit and meaning on their fields (``quadtrack.settings``); ``follow`` follows
    the car's predicted heading, ``hold`` the heading of the first state measurement.

    Attributes:
        car_roof_m: the car's roof height above its origin (a known property of the target vehicle).
        observer_time_constant_s: how fast the offset-free disturbance estimate follows (``control.disturbance``).
        camera_position_body_m, camera_rotation_body: the camera's mount in the body frame (position (3,),
            camera-to-body rotation (3, 3)), for frames seen in the camera's frame.
        landing: land on the car (``control.landing``); ``None`` tracks it for the whole flight.
        relinearize_deg: the state is carried forward (a late measurement to now) with the hover model at a
            heading within this of the quad's (the same rule as the linear MPC's own relinearization).
        camera_noise, own_position_sd_m, own_attitude_sd_rad: what the autopilot knows of the errors a frame seen
            in the camera's frame carries into the world pose it is turned into (the camera's variance on
            ``[x y z yaw]``, its own state estimate's white position and attitude noise): each such frame goes to
            the estimator with its own covariance, the attitude error acting over that frame's range. With no
            own-state noise (0, 0) the frames go without one (the estimator's configured noise); world frames
            always do. A frame that carries its own covariance (the camera's noise model) goes with it instead of
            ``camera_noise``, turned into the world's axes.
        view_hold_s: the reference asks the controller to keep the car's predicted position in view
            (``Reference.look_at``) while the newest frame is at most this old; once the car has left the picture
            the quad chases it without that (a view held on a prediction that has left the picture pulls the
            camera towards it by tilting away from the chase).
        lost_after_s, search_climb_m, search_rate_mps: the recovery of a lost car: after ``lost_after_s`` without
            a frame the reference climbs by up to ``search_climb_m`` at ``search_rate_mps`` (a wider view) and
            follows the car's prediction; from the next frame on it comes back down at the same rate. Not during a
            mission's planned phases (its planner has its own rule for a car not seen).
        acquire_fov_deg, acquire_climb_m, acquire_rate_mps, acquire_speed_mps: the search for a car not seen yet
            (``control.acquisition``), for a camera with a field of view (its full angles, horizontal and
            vertical; ``None``: a camera that sees the car anywhere, and the quad holds its start until the first
            frame): with no frame ``lost_after_s`` after the start, the reference climbs by ``acquire_climb_m`` at
            ``acquire_rate_mps`` and flies an expanding square centred on the start at ``acquire_speed_mps``; from
            the first frame on it tracks the car and comes down from the climbed height at ``search_rate_mps``.
        acquire_prior: the name of a sensor whose messages (``Observation.messages``) carry a coarse position of the
            car, ``position_m`` (3,): before the first frame the quad climbs as it would to search, at once, and flies
            over the newest such position instead of the square (``None``: no prior).
    """

    offset_m: Annotated[
        tuple[float, float, float],
        Setting("m", "where the quad should be relative to the car, world frame"),
    ] = (0.0, 0.0, 1.0)
    yaw: Annotated[YawMode, Setting("", "`follow` the car's heading or `hold` the start heading")] = "follow"
    floor_margin_m: Annotated[float, Setting("m", "soft floor above the car's roof", ge=0)] = 0.25
    car_roof_m: float = CAR_ROOF_M
    offset_free: Annotated[
        bool,
        Setting("", "estimate a constant force disturbance and shift the MPC's target to cancel it"),
    ] = True
    observer_time_constant_s: float = OBSERVER_TIME_CONSTANT_S
    camera_position_body_m: tuple[float, float, float] = (0.0, 0.0, -0.05)
    camera_rotation_body: tuple[tuple[float, float, float], ...] = field(
        default=((0.0, 1.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 0.0, 1.0))  # assets/quadrotor.xml's quad_down
    )
    landing: LandingConfig | None = None
    relinearize_deg: float = RELINEARIZE_DEG
    camera_noise: float = 1.0e-4
    own_position_sd_m: float = 0.0
    own_attitude_sd_rad: float = 0.0
    view_hold_s: Annotated[
        float,
        Setting(
            "s", "the controller is asked to keep the car in view while its newest frame is at most this old", gt=0
        ),
    ] = 0.35
    lost_after_s: Annotated[
        float,
        Setting("s", "no camera frame for this long: the car is lost, and the quad climbs to find it", gt=0),
    ] = 1.0
    search_climb_m: Annotated[
        float,
        Setting("m", "how far above its tracking height the quad climbs while the car is lost (0: it does not)", ge=0),
    ] = 1.0
    search_rate_mps: Annotated[
        float,
        Setting("m/s", "how fast it climbs while the car is lost, and comes back down once a frame is in", gt=0),
    ] = 0.5
    acquire_fov_deg: tuple[float, float] | None = None
    acquire_climb_m: float = 2.0
    acquire_rate_mps: float = 1.0
    acquire_speed_mps: float = 2.0
    acquire_prior: Annotated[
        str | None,
        Setting(
            "",
            "a sensor of `sensors` whose messages carry the car's coarse position `position_m` (a GPS-like tracker): "
            "before the first frame the quad climbs and flies over its newest one (none: no prior)",
        ),
    ] = None

    @property
    def floor_above_car_m(self) -> float:
        return self.car_roof_m + self.floor_margin_m


class QuadtrackAutopilot:
    """A car estimator, a predictor and a controller wired for one flight (``quadtrack.contracts.Autopilot``).
    ``step`` once per control period of ``control_dt``."""

    def __init__(
        self,
        config: AutopilotConfig,
        estimator: CarEstimator,
        predictor: Predictor,
        controller: Controller,
        airframe: Airframe,
        control_dt: float,
        mission: Mission | None = None,
    ) -> None:
        self.config = config
        self.estimator = estimator
        self.predictor = predictor
        self.controller = controller
        self.airframe = airframe
        self._allocator = Allocator(airframe)
        self._offset = np.array(config.offset_m, dtype=float)
        self._horizon_times = np.array(controller.horizon_times, dtype=float)
        self._steps = self._horizon_times.size
        self._rate = rate_matrix(self._horizon_times)  # d/dt over the horizon's instants, as a matrix
        self._needs = tuple(getattr(predictor, "needs", ()) or ())  # what the predictor reads of an estimate
        self._layout_seen: object = _UNSEEN  # the estimate layout last checked against the predictor's needs
        self._hold: Reference | None = None
        self._hold_yaw = 0.0
        self._propagator = Propagator(airframe)
        self._lin_yaw = 0.0  # the heading the propagation's hover model is linearized at
        self._relinearize = math.radians(config.relinearize_deg)
        self._commands = CommandLog(airframe.rotor_time_constant_s)
        self._observer = DisturbanceObserver(config.observer_time_constant_s) if config.offset_free else None
        self._last_measured: tuple[StateMeasurement, FloatArray] | None = None  # and its state vector
        self._states: deque[tuple[float, FloatArray]] = deque(maxlen=64)  # (t, the state flown on)
        self._camera_position = np.array(config.camera_position_body_m, dtype=float)
        self._camera_rotation = np.array(config.camera_rotation_body, dtype=float)
        self.mission: Mission = mission if mission is not None else default_mission(config, control_dt, self._steps)
        self._last_frame_t = -np.inf
        self._control_dt = control_dt
        self._search_m = 0.0  # how far above its tracking height the quad looks for a lost car now
        self._lost = False
        self._t0 = 0.0  # the first step's time
        self._pattern: SearchPattern | None = None  # the search for a car not seen yet, once begun
        self._prior: FloatArray | None = None  # the newest coarse position of the car before its first frame

    @property
    def horizon_times(self) -> FloatArray:
        return self._horizon_times

    @property
    def mode_names(self) -> tuple[str, ...]:
        return self.estimator.mode_names

    @property
    def disturbance(self) -> FloatArray:
        """The current disturbance estimate (m/s^2, world frame; zero without offset-free tracking)."""
        return self._observer.estimate.copy() if self._observer is not None else np.zeros(3)

    def _state_now(self, t: float, measured: StateMeasurement) -> FloatArray:
        """The measurement carried from its time to ``t``; with offset-free tracking, the disturbance estimate
        updated from this measurement's velocity against the previous one's prediction."""
        last = self._last_measured
        if last is not None and measured is last[0]:
            x = last[1].copy()
        else:
            x = state_vector(measured.position_m, measured.velocity_mps, measured.rpy_rad, measured.body_rates_rps)
        yaw = self._lin_yaw
        standing = self.mission.phase == "landed"  # the pad holds it: no push
        if self._observer is not None and last is not None and measured.t > last[0].t and not standing:
            pieces = self._commands.pieces(last[0].t, measured.t)
            predicted = self._propagator.propagate(last[1], yaw, pieces, self._observer.estimate)
            self._observer.update(measured.velocity_mps, predicted[VEL])
        self._last_measured = (measured, x.copy())
        if t > measured.t + 1e-9:
            x = self._propagator.propagate(x, yaw, self._commands.pieces(measured.t, t), self.disturbance)
        return x

    def _in_world(self, frame: CameraFrame) -> tuple[FloatArray, FloatArray | None]:
        """A frame seen in the camera's frame as a world pose, with the state flown on at its capture time, and
        its measurement covariance (``None`` for a world frame, or without own-state noise: the estimator's
        own). The quad's attitude error dtheta (sd ``own_attitude_sd_rad`` per axis) moves the pose by
        dtheta x l, l the lever from the quad to the car: l's range times the attitude error, across the line
        of sight (att^2 (|l|^2 I - l l^T)); its position error and the camera's noise add to every axis, the
        yaw error to the heading."""
        own = frame.covariance
        if frame.frame == "world":
            return frame.z, None if own is None else np.array(own, dtype=float)
        x = min(self._states, key=lambda s: abs(s[0] - frame.t_capture))[1]
        z, to_world = frame_in_world(x[POS], x[ATT], self._camera_position, self._camera_rotation, frame.z)
        c = self.config
        if own is None:
            if c.own_position_sd_m == 0.0 and c.own_attitude_sd_rad == 0.0:
                return z, None
            r = np.eye(4) * c.camera_noise
        else:  # the camera's own, in the world's axes
            r = pose_covariance_turned(own, to_world)
        lever = z[0:3] - x[POS]
        att2 = c.own_attitude_sd_rad**2
        across = float(lever @ lever) * np.eye(3) - np.outer(lever, lever)  # [l]x [l]x^T
        r[0:3, 0:3] += np.eye(3) * c.own_position_sd_m**2 + att2 * across
        r[3, 3] += att2
        return z, r

    @property
    def searching(self) -> bool:
        """Whether the car is lost now: the quad has had no frame for ``lost_after_s`` (before the first: holding,
        or with a camera that has a field of view searching from ``lost_after_s`` after the start)."""
        return self._lost

    def _before_first_frame(self, t: float) -> Reference:
        """The reference before the car's first frame: the start held; with a camera that has a field of view
        (``acquire_fov_deg``) and no frame ``lost_after_s`` after the start, the search (``control.acquisition``)."""
        c, hold = self.config, self._hold
        assert hold is not None
        if self._prior is not None:  # over the car's coarse position, climbing from the first of them
            below = -float(self._camera_position[2])
            fov = c.acquire_fov_deg or (90.0, 90.0)
            start = np.array([self._prior[0], self._prior[1], hold.positions[0][2]])
            t0 = self._pattern.t0 if self._pattern is not None else t
            self._pattern = SearchPattern.of_camera(
                start, self._hold_yaw, t0, fov, below, c.car_roof_m, c.acquire_climb_m, c.acquire_rate_mps, 0.0
            )
            self._lost = True
            return self._pattern.reference(t, self._horizon_times)
        if c.acquire_fov_deg is None or t - self._t0 <= c.lost_after_s + 1e-9:
            return hold
        if self._pattern is None:
            below = -float(self._camera_position[2])  # the camera below the quad's centre, level
            self._pattern = SearchPattern.of_camera(
                hold.positions[0], self._hold_yaw, t, c.acquire_fov_deg, below, c.car_roof_m,
                c.acquire_climb_m, c.acquire_rate_mps, c.acquire_speed_mps,
            )  # fmt: skip
        self._lost = True
        return self._pattern.reference(t, self._horizon_times)

    def _check_layout(self, estimate: CarEstimate) -> None:
        """The first estimate (and any of a new layout) against what the predictor reads of it (``needs``): an
        estimate it cannot use ends the run in one line naming the estimator (``quadtrack.plugins``' guard)."""
        problem = estimate.layout_problem(self._needs) if self._needs else None
        if problem is not None:
            spec = getattr(self.predictor, "spec", None)
            who = spec.describe() if spec is not None and hasattr(spec, "describe") else "the predictor"
            message = f"its estimates cannot be used by {who}: {problem}"
            refuse = getattr(self.estimator, "refuse", None)  # a guarded estimator names itself
            if callable(refuse):
                refuse(message)
            raise IncompatibleEstimate(f"the car estimator: {message}")
        self._layout_seen = estimate.layout

    def _reference(
        self,
        pred: Prediction,
        positions: FloatArray,
        velocities: FloatArray,
        yaw: FloatArray,
        floor: FloatArray,
        t: float,
    ) -> Reference:
        """The reference on the prediction, with its accelerations and heading rates (the prediction's, else by
        finite differences; a mission's vertical rates' by finite differences) and its point now."""
        if pred.accelerations is None:
            accelerations = self._rate @ velocities
        elif velocities is pred.velocities:
            accelerations = np.asarray(pred.accelerations, dtype=float)
        else:
            accelerations = pred.accelerations + self._rate @ (velocities - pred.velocities)
        follow = self.config.yaw == "follow"
        rates = np.asarray(pred.yaw_rates, dtype=float) if follow and pred.yaw_rates is not None else self._rate @ yaw
        now = self._now(positions, velocities, accelerations, yaw, rates)
        return Reference(positions, velocities, yaw, floor, self._look_at(t, pred), accelerations, rates, now)

    def _completed(self, ref: Reference) -> Reference:
        """A reference without feedforward given its accelerations, heading rates (finite differences) and point
        now."""
        velocities, yaw = np.asarray(ref.velocities, dtype=float), np.asarray(ref.yaw, dtype=float)
        accelerations = self._rate @ velocities if ref.accelerations is None else ref.accelerations
        rates = self._rate @ yaw if ref.yaw_rates is None else ref.yaw_rates
        now = self._now(np.asarray(ref.positions, dtype=float), velocities, accelerations, yaw, rates)
        return dataclasses.replace(ref, accelerations=accelerations, yaw_rates=rates, now=now)

    def _now(
        self,
        positions: FloatArray,
        velocities: FloatArray,
        accelerations: FloatArray,
        yaw: FloatArray,
        rates: FloatArray,
    ) -> ReferencePoint | None:
        """The point to track now: the first horizon instant carried back to now (``h`` before it) by its velocity,
        acceleration and heading rate, the acceleration and heading rate themselves extrapolated along the first two
        instants (``None`` for an empty horizon)."""
        if not self._steps:
            return None
        times = self._horizon_times
        h = float(times[0])
        a1, r1 = accelerations[0], float(rates[0])
        if self._steps >= 2 and times[1] > times[0]:
            back = h / float(times[1] - times[0])
            a0 = a1 - (accelerations[1] - a1) * back
            r0 = r1 - (float(rates[1]) - r1) * back
        else:
            a0, r0 = a1.copy(), r1
        v = velocities[0] - 0.5 * (a0 + a1) * h
        p = positions[0] - velocities[0] * h + 0.5 * a1 * (h * h)
        return ReferencePoint(p, v, a0, float(yaw[0]) - 0.5 * (r0 + r1) * h, r0)

    def _look_at(self, t: float, prediction: Prediction) -> FloatArray | None:
        """The car's predicted positions, for the controller to keep in view, while the car is in view."""
        return prediction.positions if t - self._last_frame_t <= self.config.view_hold_s + 1e-9 else None

    def _search(self, t: float) -> float:
        """How far above its tracking height the quad flies now: climbing by ``search_rate_mps`` while the car is
        lost, up to ``search_climb_m``; coming back down at that rate once a frame is in."""
        c = self.config
        self._lost = t - self._last_frame_t > c.lost_after_s + 1e-9
        goal = c.search_climb_m if self._lost else 0.0
        step = c.search_rate_mps * self._control_dt
        self._search_m = min(goal, self._search_m + step) if goal > self._search_m else max(goal, self._search_m - step)
        return self._search_m

    def step(self, obs: Observation, lap: Lap = no_lap) -> tuple[Command, StepLog]:
        """The command for this control period and the log of the step. ``lap`` times the stages
        ``estimation``, ``prediction`` and ``control``."""
        x = self._state_now(obs.t, obs.state)
        self._states.append((obs.t, x))
        if self._hold is None:
            self._hold_yaw = float(x[YAW])
            self._hold = Reference.hold(x[POS], self._hold_yaw, self._steps)
            self._t0 = obs.t
        frame = obs.frame
        prior = obs.messages.get(self.config.acquire_prior) if self.config.acquire_prior is not None else None
        if prior is not None and self._last_frame_t == -np.inf:
            self._prior = np.asarray(prior.position_m, dtype=float)
        if frame is not None:
            if self._pattern is not None and self._last_frame_t == -np.inf:  # found: down from the search height
                self._search_m = self._pattern.climbed(obs.t)
            self._last_frame_t = obs.t
        frame_world: FloatArray | None = None
        if frame is None:
            update = self.estimator.step(obs.t)
        else:
            frame_world, noise = self._in_world(frame)
            if noise is None:  # an estimator that predates a frame's own noise still works with world frames
                update = self.estimator.step(obs.t, frame_world, frame.t_capture)
            else:
                update = self.estimator.step(obs.t, frame_world, frame.t_capture, noise=noise)
        lap("estimation")
        estimate = update.estimate
        predicted: FloatArray | None = None
        plan = self.mission.step(MissionInput(obs.t, x, estimate, obs.t - self._last_frame_t, obs))
        if estimate is None:
            reference = self._before_first_frame(obs.t)
            if reference.now is None:  # a search pattern's: its feedforward from its own path
                reference = self._completed(reference)
        else:
            if estimate.layout is not self._layout_seen and estimate.layout != self._layout_seen:
                self._check_layout(estimate)
            self.predictor.observe(estimate)
            pred = self.predictor.predict(self._horizon_times)
            predicted = pred.positions
            yaw = pred.yaw if self.config.yaw == "follow" else np.full(self._steps, self._hold_yaw)
            car_z = pred.positions[:, 2]
            if plan is None or plan.heights is None:
                positions = pred.positions + self._offset
                positions[:, 2] += self._search(obs.t)
                reference = self._reference(
                    pred, positions, pred.velocities, yaw, car_z + self.config.floor_above_car_m, obs.t
                )
            else:  # the mission's heights above the car, over the car's centre once the mission has begun
                positions = pred.positions + self._offset
                if plan.centred:
                    positions[:, 0:2] = pred.positions[:, 0:2]
                positions[:, 2] = car_z + plan.heights
                velocities = pred.velocities.copy()
                velocities[:, 2] += np.zeros(self._steps) if plan.rates is None else plan.rates
                floors = np.full(self._steps, self.config.floor_above_car_m) if plan.floors is None else plan.floors
                reference = self._reference(pred, positions, velocities, yaw, car_z + floors, obs.t)
        if plan is not None and plan.reference is not None:  # the mission flies a reference of its own
            reference = plan.reference if plan.reference.now is not None else self._completed(plan.reference)
        lap("prediction")
        disturbance = self.disturbance
        if plan is not None and plan.idle:  # standing on the pad: the rotors at their least thrust
            self.controller.reset()
            command = Command.thrusts(self.airframe.thrust_min_n.copy())
            held = np.where(np.isfinite(x[POS]), x[POS], 0.0)
            report = ControllerReport(status="idle", planned_positions=np.tile(held, (self._steps, 1)), optimizes=False)
        else:
            if abs(wrap_angle(float(x[YAW]) - self._lin_yaw)) > self._relinearize:  # never for a NaN heading
                self._lin_yaw = float(x[YAW])  # the linear MPC's own rule
            state = FlightState(obs.t, x, self._commands.delivered(obs.t))
            command, report = self.controller.control(
                state, reference, disturbance if self._observer is not None else None
            )
            bad = command.problem()
            if bad is not None:  # nothing of it is sent: the loop ends the run with this as the reason
                raise ValueError(f"the controller {type(self.controller).__name__}'s command {bad}")
        if plan is not None and plan.grip:
            command = command.gripping()
        self._commands.add(obs.t, self._allocator.command_wrench(command) - self.airframe.hover_wrench)
        lap("control")
        phase: Phase = self.mission.phase
        log = StepLog(
            estimate, frame_world, update.frame, update.reaccepted, predicted, reference, report, x, disturbance, phase
        )
        return command, log


_UNSEEN = object()  # no estimate's layout checked yet


def frame_in_world(
    position: FloatArray,
    rpy: FloatArray,
    camera_position_body: FloatArray,
    camera_rotation_body: FloatArray,
    z: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """A pose ``z`` = [x, y, z, yaw] seen in the frame of a camera mounted on the quad (its position (3,) and
    rotation (3, 3) in the body frame), as a world pose, the quad at ``position`` with attitude ``rpy``; and the
    rotation from the camera's axes to the world's (to turn the frame's covariance with)."""
    body = quat_to_matrix(rpy_to_quat(*(float(c) for c in rpy)))
    to_world = body @ camera_rotation_body
    out = np.empty(4)
    out[0:3] = position + body @ camera_position_body + to_world @ np.asarray(z[0:3], dtype=float)
    out[3] = wrap_angle(float(rpy[2]) + float(z[3]))
    return out, to_world


def default_mission(config: AutopilotConfig, control_dt: float, steps: int) -> Mission:
    """The mission the config states: a landing (``config.landing``), else tracking (another mission is a plugin
    of its own, ``quadtrack.control.missions``)."""
    track_m, floor_m = config.offset_m[2], config.floor_above_car_m
    if config.landing is not None:
        return LandMission(LandingPlanner(config.landing, track_m, floor_m, control_dt, steps))
    return TrackMission()


def rate_matrix(times: FloatArray) -> FloatArray:
    """D (P, P) with D @ f the time derivative of samples f at ``times`` (P,) (s, increasing): second-order finite
    differences (``numpy.gradient``; one-sided at the ends), zero for fewer than two times or times that do not
    increase."""
    times = np.asarray(times, dtype=float)
    n = times.size
    if n < 2 or not bool(np.all(np.diff(times) > 0.0)):
        return np.zeros((n, n))
    return np.asarray(np.gradient(np.eye(n), times, axis=0, edge_order=2 if n >= 3 else 1), dtype=float)
