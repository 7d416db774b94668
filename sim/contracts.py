"""The seams of quadtrack: the messages its parts exchange and a Protocol for each part a user may replace.

Everything that crosses from one part to another is defined here, and nothing else: the plant's sensors deliver
a ``StateMeasurement`` and ``CameraFrame``s in an ``Observation``; the autopilot answers with a ``Command`` and a
``StepLog``. Inside the autopilot a car estimator turns camera frames into a ``CarEstimate``, a predictor turns
the estimates into a ``Prediction`` of the car's path, the autopilot makes a ``Reference`` of it and a
controller turns the quad's ``FlightState`` and the reference into a ``Command`` and a ``ControllerReport``.

This module imports numpy and the standard library only: ``quadtrack.estimation``, ``quadtrack.control`` and the
simulation all import it, and it imports none of them (nor MuJoCo, nor Rerun). World frame z up, body x forward,
y left, z up, SI units, angles in rad, quaternions wxyz.

The parts, each a ``typing.Protocol`` (structural: implement the members, no base class to inherit):

- ``CarEstimator``: camera frames (world poses) in, the car estimate at a requested time out;
- ``Predictor``: the estimates in (it keeps what history it needs), the car's predicted path at given times out;
- ``Controller``: the quad's state, the reference and the time in; four rotor thrusts or a body wrench out, with
  what it reports (solved, iterations, time);
- ``Autopilot``: an observation in, a command and a step log out (the whole flight software);
- ``Sensor`` (the plant's side): the truth in, a timestamped message or nothing out.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal, Protocol, TypeVar

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

# -- the quad's state vector: named slices --------------------------------------------------------------------
STATE_DIM = 12
POS = slice(0, 3)  # world position (m)
VEL = slice(3, 6)  # world velocity (m/s)
ATT = slice(6, 9)  # roll, pitch, yaw (ZYX Euler angles, rad)
RATE = slice(9, 12)  # body angular rates (rad/s)
ROTORS = 4

# -- the mission's phases (``quadtrack.control.landing``, ``quadtrack.control.grasp``); a tracking flight is
# ``track`` throughout. A grasp closes the gripper on the payload (``grip``), lifts it to the tracking offset
# (``lift``) and flies on with it (``carry``).
Phase = Literal["track", "approach", "descend", "landed", "climb", "grip", "lift", "carry"]
PHASES: tuple[Phase, ...] = (  # codes 0..7 in the trace
    "track", "approach", "descend", "landed", "climb", "grip", "lift", "carry",
)  # fmt: skip

# What became of a frame handed to a car estimator: it started (or restarted) the track, was applied, was gated
# out (for now: a later frame may show it was a maneuver and re-apply it), or was older than the estimator's
# history (dropped).
FrameOutcome = Literal["initialized", "accepted", "rejected", "too_late"]


# == the airframe ==========================================================================================
@dataclass(frozen=True, eq=False)
class Airframe:
    """A rigid quadrotor with four fixed rotors.

    Attributes:
        mass_kg: total mass.
        inertia_kgm2: (3,) principal moments of inertia about body x, y, z (body axes are principal).
        rotor_positions_m: (4, 3) rotor thrust points in the body frame (x forward, y left, z up).
        rotor_yaw_coeffs_m: (4,) reaction yaw moment about body z per newton of thrust, signed.
        thrust_min_n: (4,) lower thrust limit of each rotor (its actuator ``ctrlrange``).
        thrust_max_n: (4,) upper thrust limit of each rotor.
        gravity_mps2: magnitude of gravity (acts along world -z).
        rotor_names: the actuator names, in the order of the arrays above.
        rotor_time_constant_s: the rotors' first-order thrust lag (a known property of the motors; 0 is instant
            thrust). The one statement of it: the plant's actuators, the controller's model and the autopilot's
            command log all read it here.
    """

    mass_kg: float
    inertia_kgm2: FloatArray
    rotor_positions_m: FloatArray
    rotor_yaw_coeffs_m: FloatArray
    thrust_min_n: FloatArray
    thrust_max_n: FloatArray
    gravity_mps2: float = 9.81
    rotor_names: tuple[str, ...] = ("rotor_0", "rotor_1", "rotor_2", "rotor_3")
    rotor_time_constant_s: float = 0.0

    def __post_init__(self) -> None:
        shapes = {
            "inertia_kgm2": (self.inertia_kgm2, (3,)),
            "rotor_positions_m": (self.rotor_positions_m, (4, 3)),
            "rotor_yaw_coeffs_m": (self.rotor_yaw_coeffs_m, (4,)),
            "thrust_min_n": (self.thrust_min_n, (4,)),
            "thrust_max_n": (self.thrust_max_n, (4,)),
        }
        for name, (value, shape) in shapes.items():
            if np.shape(value) != shape:
                raise ValueError(f"Airframe.{name} must have shape {shape}, got {np.shape(value)}")
            if not np.all(np.isfinite(value)):
                raise ValueError(f"Airframe.{name} must be finite")
        if not (self.mass_kg > 0 and np.all(self.inertia_kgm2 > 0)):
            raise ValueError("Airframe mass and inertia must be positive")
        if not (math.isfinite(self.rotor_time_constant_s) and self.rotor_time_constant_s >= 0.0):
            raise ValueError("Airframe rotor_time_constant_s must be finite and >= 0")
        if np.any(self.thrust_max_n <= self.thrust_min_n):
            raise ValueError("Airframe thrust_max_n must exceed thrust_min_n")

    @property
    def weight_n(self) -> float:
        return self.mass_kg * self.gravity_mps2

    @property
    def hover_wrench(self) -> FloatArray:
        """[Fz, tau_x, tau_y, tau_z] that holds the quad still: its weight, no torque."""
        return np.array([self.weight_n, 0.0, 0.0, 0.0])

    @property
    def thrust_to_weight(self) -> float:
        return float(np.sum(self.thrust_max_n)) / self.weight_n

    @property
    def allocation(self) -> FloatArray:
        """W (4, 4) with wrench [Fz, tau_x, tau_y, tau_z] = W @ thrusts: a rotor at body position (x, y, z) with
        thrust T along body +z and yaw coefficient k gives the force T e_z and the torque r x (T e_z) + k T e_z
        = T (y, -x, k)."""
        pos = self.rotor_positions_m
        return np.vstack([np.ones(ROTORS), pos[:, 1], -pos[:, 0], self.rotor_yaw_coeffs_m])


# == the car ================================================================================================
@dataclass(frozen=True)
class CarLimits:
    """Physical limits of the car, known to the truth and told to the estimator alike (each applies them with
    code of its own): speed in [0, ``max_speed_mps``] (at 0 it waits, it does not reverse, and does not turn on
    the spot) and a lateral acceleration v * |yaw rate| of at most ``max_lateral_accel_mps2`` (``None``:
    unbounded, the paper's unicycle)."""

    max_speed_mps: float = math.inf
    max_lateral_accel_mps2: float | None = None


UNLIMITED = CarLimits()


# == messages of the sensors ==================================================================================
@dataclass(frozen=True, eq=False)
class StateMeasurement:
    """The quad's own state as its state estimator delivers it (world frame, SI units): position (3,),
    velocity (3,), roll/pitch/yaw (3,) and body rates (3,), valid at time ``t``."""

    t: float
    position_m: FloatArray
    velocity_mps: FloatArray
    rpy_rad: FloatArray
    body_rates_rps: FloatArray


@dataclass(frozen=True, eq=False)
class CameraFrame:
    """One camera frame of the car taken at ``t_capture``: ``z = [x, y, z, yaw]`` in the world frame, or in
    ``body`` mode the car's position in the camera's frame (MuJoCo's: x right in the image, y up, looking along
    -z) and its heading relative to the quad's. ``covariance`` (4, 4) is the camera's own statement of the
    frame's error on ``z`` in the frame's axes (its noise model: the errors grow with the range to the car);
    ``None``: the camera states none (the estimator's configured measurement noise applies)."""

    t_capture: float
    z: FloatArray
    frame: Literal["world", "body"] = "world"
    covariance: FloatArray | None = None


@dataclass(frozen=True, eq=False)
class Observation:
    """Everything the autopilot receives at control time ``t``: its state measurement, a camera frame if one
    arrived, whether a contact switch in its landing gear is closed, and whether its gripper's contact switch is
    (something presses on the gripper's pad: an object it touches, or holds)."""

    t: float
    state: StateMeasurement
    frame: CameraFrame | None
    gear_contact: bool = False
    gripper_contact: bool = False


# == the car estimator ========================================================================================
@dataclass(frozen=True, eq=False)
class CarEstimate:
    """The car estimate at time ``t``: world-frame position (3,), heading (rad, wrapped), speed (m/s), velocity
    (3,), the estimator's full state ``x`` and its covariance ``P`` (``x[0:3]`` is the position, ``P[0:3, 0:3]``
    its covariance, whatever else the state holds; quadtrack's model predictor extrapolates ``x`` read as
    ``[x y z yaw v]`` or ``[x y z yaw v yaw_rate accel]``, so an estimator of another layout pairs with a predictor
    of its own or the polynomial one), and mode probabilities (empty for a single model). An
    estimator that carries its last posterior forward between frames may say which (``t_posterior``,
    ``x_posterior``): a predictor extrapolating the same posterior at every step may then do so once."""

    t: float
    position: FloatArray
    yaw: float
    speed: float
    velocity: FloatArray
    x: FloatArray
    P: FloatArray
    mode_probabilities: FloatArray
    t_posterior: float = math.nan
    x_posterior: FloatArray | None = None

    @property
    def position_cov(self) -> FloatArray:
        return self.P[0:3, 0:3]


@dataclass(frozen=True, eq=False)
class EstimatorStep:
    """What one ``CarEstimator.step`` produced: the estimate now (``None`` before the first frame), what became
    of the frame it was given (``None`` if none), and the capture times of earlier, gated-out frames that this
    step showed to be a maneuver and applied after all."""

    estimate: CarEstimate | None
    frame: FrameOutcome | None
    reaccepted: tuple[float, ...] = ()


class CarEstimator(Protocol):
    """Estimates the car from camera frames; ``step`` once per control step."""

    @property
    def mode_names(self) -> tuple[str, ...]:
        """The names of the modes whose probabilities the estimates carry (empty: a single model)."""
        ...

    def step(
        self,
        t: float,
        z: FloatArray | None = None,
        t_capture: float | None = None,
        noise: FloatArray | None = None,
    ) -> EstimatorStep:
        """The estimate at control time ``t``, after applying the frame ``z = [x, y, z, yaw]`` (world frame)
        captured at ``t_capture`` (default ``t``; an earlier time: the frame arrived late), if one came.
        ``noise`` is that frame's own measurement covariance (4, 4) on ``[x y z yaw]`` when the autopilot knows
        it better than a fixed one (a body-frame frame turned into a world pose: its error grows with the range
        to the car); ``None``: the estimator's configured measurement noise. An estimator may ignore it."""
        ...


# == the predictor ============================================================================================
@dataclass(frozen=True, eq=False)
class Prediction:
    """The car's predicted path at ``times`` (N,) seconds from now: positions (N, 3) and velocities (N, 3) in the
    world frame, headings (N,) in rad (continuous, not wrapped), and which method produced it."""

    times: FloatArray
    positions: FloatArray
    velocities: FloatArray
    yaw: FloatArray
    source: str


class Predictor(Protocol):
    """The car's future path from its estimates: ``observe`` each estimate, then ``predict``."""

    def observe(self, estimate: CarEstimate) -> None: ...

    def predict(self, times: FloatArray) -> Prediction: ...


# == the controller ===========================================================================================
@dataclass(frozen=True, eq=False)
class Reference:
    """What the quad should track at the future instants of the controller's ``horizon_times``: world positions
    (P, 3), velocities (P, 3), headings (P,) in rad (any branch), the altitude floor (P,) below which the
    quad must not go (-inf: none), and the point its down camera should keep in view at each instant (P, 3; the
    car's predicted position; ``None``: nothing to keep in view). A controller may ignore ``look_at``."""

    positions: FloatArray
    velocities: FloatArray
    yaw: FloatArray
    floor_m: FloatArray
    look_at: FloatArray | None = None

    @classmethod
    def hold(cls, position: FloatArray, yaw: float, steps: int) -> Reference:
        """Hover at ``position`` with heading ``yaw`` for ``steps`` instants, no floor."""
        return cls(np.tile(position, (steps, 1)), np.zeros((steps, 3)), np.full(steps, yaw), np.full(steps, -np.inf))


@dataclass(frozen=True, eq=False)
class FlightState:
    """The state the autopilot flies on at time ``t``: ``x`` (12,) laid out by the slices ``POS, VEL, ATT,
    RATE`` (world position, velocity, roll/pitch/yaw, body rates), and the wrench deviation from hover that the
    rotors deliver now (4,; the commands seen through the rotors' lag, equal to the last command without one)."""

    t: float
    x: FloatArray
    delivered: FloatArray

    @property
    def position(self) -> FloatArray:
        return self.x[POS]

    @property
    def velocity(self) -> FloatArray:
        return self.x[VEL]

    @property
    def rpy(self) -> FloatArray:
        return self.x[ATT]

    @property
    def body_rates(self) -> FloatArray:
        return self.x[RATE]


@dataclass(frozen=True, eq=False)
class Command:
    """What goes to the rotors: four rotor thrusts in N (``kind="thrusts"``, in the airframe's rotor order), or a
    body wrench ``[Fz (N), tau_x, tau_y, tau_z (N m)]`` (``kind="wrench"``) that quadtrack allocates to the rotors
    (``quadtrack.control.allocation``). Either is clipped to the rotors' limits. ``gripper``: the gripper on (it
    holds what its pad touches) or off (the default; a quad without one ignores it)."""

    kind: Literal["thrusts", "wrench"]
    value: FloatArray
    gripper: bool = False

    @classmethod
    def thrusts(cls, thrusts_n: FloatArray) -> Command:
        return cls("thrusts", np.asarray(thrusts_n, dtype=float))

    @classmethod
    def wrench(cls, wrench: FloatArray) -> Command:
        return cls("wrench", np.asarray(wrench, dtype=float))

    def problem(self) -> str | None:
        """Why this command cannot go to the rotors (an unknown kind, not 4 numbers, not finite), or ``None``."""
        if self.kind not in ("thrusts", "wrench"):
            return f"is of an unknown kind {self.kind!r}"
        value = np.asarray(self.value)
        if value.shape != (ROTORS,):
            return f"has shape {value.shape}, not ({ROTORS},)"
        try:
            finite = bool(np.isfinite(value).all())
        except TypeError:
            return f"is not numbers: {value.tolist()}"
        return None if finite else f"is not finite: {value.tolist()}"


@dataclass(frozen=True, eq=False)
class ControllerReport:
    """What a controller says about one step: whether it solved its problem (a controller that solves none
    says ``optimizes=False``, and its solve figures are not reported), its iterations and CPU time, a status
    word, which fallback it used when it did not solve (``None``: none), and the quad's planned path over the
    horizon (P, 3) if it plans one."""

    solved: bool = True
    iterations: int = 0
    solve_time_s: float = 0.0
    status: str = "ok"
    fallback: str | None = None
    planned_positions: FloatArray | None = None
    optimizes: bool = True


class Controller(Protocol):
    """Flies the quad along a reference: ``control`` once per control step."""

    @property
    def horizon_times(self) -> FloatArray:
        """The instants (P,) in s from now at which it wants the reference (the first one period ahead)."""
        ...

    def control(
        self, state: FlightState, reference: Reference, disturbance: FloatArray | None = None
    ) -> tuple[Command, ControllerReport]:
        """The command for the control period starting at ``state.t``; ``disturbance`` is the autopilot's
        estimate of a constant acceleration pushing the quad (m/s^2, world frame; ``None``: none estimated)."""
        ...

    def reset(self) -> None:
        """Forget what was carried from step to step (a warm start): the quad stood still on the ground."""
        ...


# == the autopilot ============================================================================================
Lap = Callable[[str], None]  # charges the wall time since the previous lap to a named stage (quadtrack.loop)


def no_lap(stage: str) -> None:
    return None


@dataclass(frozen=True, eq=False)
class StepLog:
    """What an autopilot did in one step, for the trace, the metrics and the recording: the car estimate
    (``None`` before the first frame, or if it keeps none), the frame it received as the world pose it gave its
    estimator, what became of it, the capture times of earlier gated-out frames it applied after all, the car's
    predicted positions (P, 3) at its horizon's times (``None``: none), the reference it tracked, its
    controller's report, the state (12,) it flew on, its disturbance estimate (3,) and its mission phase."""

    estimate: CarEstimate | None
    frame_world: FloatArray | None
    frame: FrameOutcome | None
    reaccepted: tuple[float, ...]
    predicted_car: FloatArray | None
    reference: Reference | None
    report: ControllerReport
    state: FloatArray
    disturbance: FloatArray
    phase: Phase = "track"


class Autopilot(Protocol):
    """The quad's flight software: what its sensors deliver in, what its rotors get out. It never sees the
    simulator or the truth."""

    @property
    def horizon_times(self) -> FloatArray:
        """The instants (P,) in s from now of the predicted car path and planned quad path its logs carry."""
        ...

    @property
    def mode_names(self) -> tuple[str, ...]:
        """The names of the estimator modes whose probabilities its estimates carry (empty: none)."""
        ...

    def step(self, obs: Observation, lap: Lap = no_lap) -> tuple[Command, StepLog]:
        """The command for this control period and the log of the step; ``lap(stage)`` may time its stages
        (``estimation``, ``prediction``, ``control``)."""
        ...


# == building a part ==========================================================================================
@dataclass(frozen=True)
class Mounting:
    """What flight software knows of its vehicle and its target beyond the airframe: the camera's mount in the
    body frame (position (3,) m, camera-to-body rotation (3, 3) as rows), the landing gear's height below the
    body origin and the car's roof height above its origin (m); the camera's field of view (its picture's full
    horizontal and vertical angles, deg, about its optical axis, its -z) and the car's fiducial (the height of
    its centre above the car's origin and the side of its square, m)."""

    camera_position_body_m: tuple[float, float, float]
    camera_rotation_body: tuple[tuple[float, float, float], ...]
    gear_height_m: float
    car_roof_m: float
    camera_fov_deg: tuple[float, float] = (106.26, 90.0)  # assets/quadrotor.xml's quad_down at 640 x 480
    car_marker_height_m: float = 0.251
    car_marker_side_m: float = 0.24


@dataclass(frozen=True, eq=False)
class PartContext:
    """What a replaceable part is told when it is built (``quadtrack.factory.build`` calls its factory with it):
    the control period (s), the airframe the autopilot is told (nominal, with the rotors' lag), the car's true
    inputs (yaw rate rad/s, acceleration m/s^2) at a time, which only a part of the paper's known-inputs case may
    use, and the validated scenario (``quadtrack.scenario.Scenario``), from which quadtrack's own parts read their
    sections."""

    control_dt: float
    airframe: Airframe
    car_inputs: Callable[[float], tuple[float, float]]
    scenario: Any
    mounting: Mounting | None = None  # the camera's mount and the heights a whole autopilot needs
    # the scenario's part of a role ("estimator", "predictor", "controller"), built and guarded: flight
    # software (an ``autopilot`` plugin) may fly quadtrack's or any plugin's parts through it
    part: Callable[[str], Any] | None = None


# == the plant's sensors ======================================================================================
@dataclass(frozen=True, eq=False)
class QuadTruth:
    """The quadrotor's true rigid-body state: world position (3,), velocity (3,), orientation (wxyz) and its
    roll/pitch/yaw (3,), body angular rates (3,)."""

    position_m: FloatArray
    velocity_mps: FloatArray
    quat_wxyz: FloatArray
    rpy_rad: FloatArray
    body_rates_rps: FloatArray


class SensedTruth:
    """What a sensor may look at, at time ``t``: the quad's true state, the car's true pose (position (3,),
    heading in rad, wrapped), and the down camera's world position (3,) and orientation (3, 3; camera to world,
    MuJoCo's camera frame). The plant makes one at each instant a sensor samples; the car's and the camera's
    poses are read from the world only if a sensor asks for them."""

    __slots__ = ("_camera", "_camera_pose", "_car", "_car_pose", "quad", "t")

    def __init__(
        self,
        t: float,
        quad: QuadTruth,
        car_pose: Callable[[], tuple[FloatArray, float]],
        camera_pose: Callable[[], tuple[FloatArray, FloatArray]],
    ) -> None:
        self.t = t
        self.quad = quad
        self._car = car_pose
        self._camera = camera_pose
        self._car_pose: tuple[FloatArray, float] | None = None
        self._camera_pose: tuple[FloatArray, FloatArray] | None = None

    def _car_now(self) -> tuple[FloatArray, float]:
        if self._car_pose is None:
            self._car_pose = self._car()
        return self._car_pose

    def _camera_now(self) -> tuple[FloatArray, FloatArray]:
        if self._camera_pose is None:
            self._camera_pose = self._camera()
        return self._camera_pose

    @property
    def car_position(self) -> FloatArray:
        return self._car_now()[0]

    @property
    def car_yaw(self) -> float:
        return self._car_now()[1]

    @property
    def camera_position(self) -> FloatArray:
        return self._camera_now()[0]

    @property
    def camera_rotation(self) -> FloatArray:
        return self._camera_now()[1]


MessageT_co = TypeVar("MessageT_co", covariant=True)


class Sensor(Protocol[MessageT_co]):
    """A sensor of the plant: samples the truth at its own instants and delivers timestamped messages, possibly
    late. The plant calls ``sample`` at each instant ``next_sample_s`` names and ``read`` at each control step."""

    @property
    def next_sample_s(self) -> float:
        """When it takes its next sample (s)."""
        ...

    def sample(self, truth: SensedTruth) -> None:
        """Take the sample due at ``truth.t``."""
        ...

    def read(self, t: float) -> MessageT_co | None:
        """A message delivered by ``t`` and not read before (``None``: nothing new): the newest of them (the state
        sensor), or the oldest, one per read (the camera)."""
        ...
