"""The seams of quadtrack: the messages its parts exchange and a Protocol for each part a user may replace.

Everything that crosses from one part to another is defined here, and nothing else: the plant's sensors deliver
a ``StateMeasurement`` and ``CameraFrame``s in an ``Observation``; the autopilot answers with a ``Command`` and a
``StepLog``. Inside the autopilot a car estimator turns camera frames into a ``CarEstimate``, a predictor turns
the estimates into a ``Prediction`` of the car's path, the autopilot makes a ``Reference`` of it and a
controller turns the quad's ``FlightState`` and the reference into a ``Command`` and a ``ControllerReport``.

This module imports numpy and the standard library only: ``quadtrack.estimation``, ``quadtrack.control`` and the
simulation all import it, and it imports none of them (nor MuJoCo, nor Rerun). World frame z up, body x forward,
y left, z up, SI units, angles in rad, quaternions wxyz. The attitude conversions a part needs (roll/pitch/yaw
to a quaternion or a rotation matrix) are here too, in numpy (``rpy_to_quat``, ``rpy_to_matrix``).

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
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any, ClassVar, Literal, Protocol, TypeVar, runtime_checkable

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

# -- the documented API: what a plugin may import of quadtrack (each numpy and the standard library only); the
# examples import nothing else of it (tests/test_examples.py checks)
PUBLIC_MODULES: tuple[str, ...] = (
    "quadtrack.contracts",  # the messages and Protocols
    "quadtrack.control.allocation",  # mixing: wrench <-> rotor thrusts (``Allocator``)
    "quadtrack.control.saturation",  # saturation: the commanded acceleration, a deliverable wrench
    "quadtrack.control.body_rates",  # the body-rate loop: a CTBR command as a body wrench (the Gym env's ``ctbr``)
)


# -- attitude: ZYX Euler angles (R = Rz(yaw) Ry(pitch) Rx(roll), body to world) -------------------------------
def rpy_to_quat(roll: float, pitch: float, yaw: float) -> FloatArray:
    """The unit quaternion wxyz of R = Rz(yaw) Ry(pitch) Rx(roll) (body to world)."""
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    return np.array(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ]
    )


def rpy_to_matrix(roll: float, pitch: float, yaw: float) -> FloatArray:
    """The rotation matrix (3, 3) R = Rz(yaw) Ry(pitch) Rx(roll), body to world: its columns are the body axes."""
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


# -- the mission's phases (``quadtrack.control.landing``, ``quadtrack.control.grasp``); a tracking flight is
# ``track`` throughout. A grasp closes the gripper on the payload (``grip``), lifts it to the tracking offset
# (``lift``) and flies on with it (``carry``).
Phase = Literal["track", "approach", "descend", "landed", "climb", "grip", "lift", "carry"]
PHASES: tuple[Phase, ...] = (  # codes 0..7 in the trace
    "track", "approach", "descend", "landed", "climb", "grip", "lift", "carry",
)  # fmt: skip
PHASE_NOTES: dict[str, str] = {  # what each phase but ``track`` means, as the recording's events say it
    "grip": " (the gripper's switch closed: the gripper on)",
    "lift": " (rising with the payload to the offset, the switch checked)",
    "carry": " (tracking with the payload)",
    "approach": " (holding the offset over the car's centre)",
    "descend": " (a descent begins)",
    "landed": " (the gear's switches closed, level: rotors idle)",
    "climb": " (the descent aborted: back up to the offset)",
}
# a contact switch open (or a contact of the truth broken) for less than this is chatter, not a release: how the
# outcomes judged from the truth read a trace (a landing's feet on the pad, a grasp's payload held)
CHATTER_S = 0.1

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
        rotor_thrust_coeff: k_f, each rotor's thrust per rotor speed squared, N / (rad/s)^2 (T = k_f w^2), for a
            mixer that speaks rotor speeds; its reaction torque per speed squared is ``rotor_torque_coeffs``
            (k_f times the yaw coefficient) and its speed range ``rotor_speed_min_radps``/``_max_radps``.
            ``None``: not stated (quadtrack's MJCF states it: assets/README.md).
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
    rotor_thrust_coeff: float | None = None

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
        k = self.rotor_thrust_coeff
        if k is not None and not (math.isfinite(k) and k > 0.0):
            raise ValueError("Airframe rotor_thrust_coeff must be finite and > 0 (or None: not stated)")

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

    @property
    def arm_lengths_m(self) -> FloatArray:
        """(4,) each rotor's distance from the body z axis (its lever for roll and pitch)."""
        return np.hypot(self.rotor_positions_m[:, 0], self.rotor_positions_m[:, 1])

    def _thrust_coeff(self) -> float:
        if self.rotor_thrust_coeff is None:
            raise ValueError("this Airframe states no rotor_thrust_coeff (thrust per rotor speed squared)")
        return self.rotor_thrust_coeff

    @property
    def rotor_torque_coeffs(self) -> FloatArray:
        """(4,) each rotor's reaction yaw moment per rotor speed squared, N m / (rad/s)^2, signed as
        ``rotor_yaw_coeffs_m`` (k_m = k k_f)."""
        return self.rotor_yaw_coeffs_m * self._thrust_coeff()

    @property
    def rotor_speed_min_radps(self) -> FloatArray:
        """(4,) the rotor speeds (rad/s) of ``thrust_min_n``."""
        return self.rotor_speeds(self.thrust_min_n)

    @property
    def rotor_speed_max_radps(self) -> FloatArray:
        """(4,) the rotor speeds (rad/s) of ``thrust_max_n``."""
        return self.rotor_speeds(self.thrust_max_n)

    def rotor_speeds(self, thrusts_n: FloatArray) -> FloatArray:
        """Rotor speeds (rad/s) of rotor thrusts (N): sqrt(T / k_f), a negative thrust read as none."""
        return np.sqrt(np.maximum(np.asarray(thrusts_n, dtype=float), 0.0) / self._thrust_coeff())

    def rotor_thrusts(self, speeds_radps: FloatArray) -> FloatArray:
        """Rotor thrusts (N) of rotor speeds (rad/s): k_f w^2, what ``Command.thrusts`` takes."""
        w = np.asarray(speeds_radps, dtype=float)
        return self._thrust_coeff() * w * w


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
    arrived, whether a contact switch in its landing gear is closed, whether its gripper's contact switch is
    (something presses on the gripper's pad: an object it touches, or holds), and the message each of the
    scenario's other sensors (``sensors``) delivered now, by the sensor's name (a sensor with nothing new is
    absent)."""

    t: float
    state: StateMeasurement
    frame: CameraFrame | None
    gear_contact: bool = False
    gripper_contact: bool = False
    messages: Mapping[str, Any] = field(default_factory=dict)


# == the car estimator ========================================================================================
# The names of a car state's entries (``CarEstimate.layout``) that quadtrack's predictors read; a layout may hold
# other names too (an estimator's own quantities), which they ignore.
STATE_NAMES: dict[str, str] = {
    "x": "world position x (m)",
    "y": "world position y (m)",
    "z": "world position z (m)",
    "yaw": "heading (rad)",
    "v": "speed along the heading (m/s)",
    "w": "heading rate (rad/s)",
    "a": "acceleration along the heading (m/s^2)",
    "vx": "world velocity x (m/s)",
    "vy": "world velocity y (m/s)",
    "vz": "world velocity z (m/s)",
}
PAPER_LAYOUT: tuple[str, ...] = ("x", "y", "z", "yaw", "v")  # the paper's unicycle
CTRA_LAYOUT: tuple[str, ...] = ("x", "y", "z", "yaw", "v", "w", "a")  # constant turn rate and acceleration


class IncompatibleEstimate(ValueError):
    """A predictor cannot use an estimate: its state lacks what the predictor reads (``CarEstimate.layout``)."""


@dataclass(frozen=True, eq=False)
class CarEstimate:
    """The car estimate at time ``t``: world-frame position (3,), heading (rad, wrapped), speed (m/s), velocity
    (3,), the estimator's full state ``x`` and its covariance ``P`` (``P[0:3, 0:3]`` the position's covariance),
    and mode probabilities (empty for a single model).

    ``layout`` names each entry of ``x`` (``STATE_NAMES``: ``"x", "y", "z", "yaw", "v", "w", "a"`` ..., e.g.
    ``PAPER_LAYOUT``, ``CTRA_LAYOUT``, or ``("x", "y", "vx", "vy")``): a predictor that reads ``x`` reads it by
    these names and refuses, naming what is missing, an estimate that lacks what it needs. An estimate without a
    layout (``None``) is read as ``PAPER_LAYOUT`` or ``CTRA_LAYOUT`` by its length; of any other length it states
    nothing a predictor could read. An estimator that carries its last posterior forward between frames may say
    which (``t_posterior``, ``x_posterior``, of the same layout): a predictor extrapolating the same posterior at
    every step may then do so once."""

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
    layout: tuple[str, ...] | None = None

    @property
    def position_cov(self) -> FloatArray:
        return self.P[0:3, 0:3]

    def state_layout(self) -> tuple[str, ...] | None:
        """The names of ``x``'s entries: ``layout``, else the one its length implies (5: ``PAPER_LAYOUT``, 7:
        ``CTRA_LAYOUT``), else ``None`` (not stated)."""
        if self.layout is not None:
            return tuple(self.layout)
        return {len(PAPER_LAYOUT): PAPER_LAYOUT, len(CTRA_LAYOUT): CTRA_LAYOUT}.get(int(np.shape(self.x)[0]))

    def layout_problem(self, needs: tuple[str, ...] = ()) -> str | None:
        """Why a part that reads ``needs`` of ``x`` by name cannot use this estimate (one sentence), or ``None``."""
        n = int(np.shape(self.x)[0]) if np.ndim(self.x) == 1 else -1
        if n < 0:
            return f"its state x has shape {np.shape(self.x)}, not (n,)"
        layout = self.state_layout()
        if layout is None:
            return (
                f"its state x has {n} entries and no layout (CarEstimate.layout): an undeclared state is read as "
                f"[{' '.join(PAPER_LAYOUT)}] or [{' '.join(CTRA_LAYOUT)}]"
            )
        if len(layout) != n:
            return f"its layout names {len(layout)} entries ({', '.join(layout)}) for a state x of {n}"
        if len(set(layout)) != len(layout):
            return f"its layout ({', '.join(layout)}) names an entry twice"
        missing = [name for name in needs if name not in layout]
        if missing:
            return f"its state ({', '.join(layout)}) has no {', '.join(missing)}"
        return None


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
    world frame, headings (N,) in rad (continuous, not wrapped), and which method produced it; a predictor that
    knows them exactly may add the accelerations (N, 3) and heading rates (N,) (``None``: the autopilot takes
    them from the velocities and headings by finite differences over the times)."""

    times: FloatArray
    positions: FloatArray
    velocities: FloatArray
    yaw: FloatArray
    source: str
    accelerations: FloatArray | None = None
    yaw_rates: FloatArray | None = None


class Predictor(Protocol):
    """The car's future path from its estimates: ``observe`` each estimate, then ``predict``."""

    def observe(self, estimate: CarEstimate) -> None: ...

    def predict(self, times: FloatArray) -> Prediction: ...


# == the controller ===========================================================================================
@dataclass(frozen=True, eq=False)
class ReferencePoint:
    """The point to track at one instant: world position (3,), velocity (3,), acceleration (3,), heading (rad)
    and heading rate (rad/s): what a geometric or flatness-based controller feeds forward."""

    position: FloatArray
    velocity: FloatArray
    acceleration: FloatArray
    yaw: float
    yaw_rate: float


@dataclass(frozen=True, eq=False)
class Reference:
    """What the quad should track at the future instants of the controller's ``horizon_times``: world positions
    (P, 3), velocities (P, 3), headings (P,) in rad (any branch), the altitude floor (P,) below which the
    quad must not go (-inf: none), and the point its down camera should keep in view at each instant (P, 3; the
    car's predicted position; ``None``: nothing to keep in view). A controller may ignore ``look_at``.

    With them, the accelerations (P, 3) and heading rates (P,) at those instants, and ``now``: the point to track
    at the state's time (position, velocity, acceleration, heading and heading rate). quadtrack's autopilot always
    gives them (``None``: the autopilot that made the reference gives none)."""

    positions: FloatArray
    velocities: FloatArray
    yaw: FloatArray
    floor_m: FloatArray
    look_at: FloatArray | None = None
    accelerations: FloatArray | None = None
    yaw_rates: FloatArray | None = None
    now: ReferencePoint | None = None

    @classmethod
    def hold(cls, position: FloatArray, yaw: float, steps: int) -> Reference:
        """Hover at ``position`` with heading ``yaw`` for ``steps`` instants, no floor."""
        position = np.asarray(position, dtype=float)
        still = ReferencePoint(position.copy(), np.zeros(3), np.zeros(3), float(yaw), 0.0)
        return cls(
            np.tile(position, (steps, 1)),
            np.zeros((steps, 3)),
            np.full(steps, yaw),
            np.full(steps, -np.inf),
            accelerations=np.zeros((steps, 3)),
            yaw_rates=np.zeros(steps),
            now=still,
        )


@dataclass(frozen=True, eq=False)
class FlightState:
    """The state the autopilot flies on at time ``t``: ``x`` (12,) laid out by the slices ``POS, VEL, ATT,
    RATE`` (world position, velocity, roll/pitch/yaw, body rates), and the wrench deviation from hover that the
    rotors deliver now (4,; the commands seen through the rotors' lag, equal to the last command without one).
    The attitude is also given as a unit quaternion wxyz (``quat_wxyz``) and a rotation matrix, body to world
    (``rotation``), both of the ZYX angles."""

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

    @property
    def quat_wxyz(self) -> FloatArray:
        """The attitude as a unit quaternion wxyz (body to world)."""
        roll, pitch, yaw = (float(a) for a in self.x[ATT])
        return rpy_to_quat(roll, pitch, yaw)

    @property
    def rotation(self) -> FloatArray:
        """The attitude as a rotation matrix (3, 3), body to world (its columns: the body's axes in the world)."""
        roll, pitch, yaw = (float(a) for a in self.x[ATT])
        return rpy_to_matrix(roll, pitch, yaw)


@dataclass(frozen=True, eq=False)
class Command:
    """What goes to the rotors: four rotor thrusts in N (``kind="thrusts"``, in the airframe's rotor order), or a
    body wrench ``[Fz (N), tau_x, tau_y, tau_z (N m)]`` (``kind="wrench"``) that quadtrack allocates to the rotors
    (``quadtrack.control.allocation``). Either is clipped to the rotors' limits. ``gripper``: the gripper on (it
    holds what its pad touches) or off (the default; a quad without one ignores it)."""

    kind: Literal["thrusts", "wrench"]
    value: FloatArray
    gripper: bool = False

    def gripping(self) -> Command:
        """This command with the gripper on."""
        return replace(self, gripper=True)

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
Lap = Callable[
    [str], None
]  # charges the wall time since the previous lap to a named stage (quadtrack.loop.closed_loop)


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
# quadtrack's vehicles as assets/ builds them, each stated once here: the defaults of the configs that need them (a
# run's factory passes the compiled MJCF's own through ``Mounting``) and what a scenario's checks know without
# compiling the MJCF (``quadtrack.world.vehicles``; tests/test_scenario_rules.py reads them back from the model)
CAR_ROOF_M = 0.25  # the car's roof (its landing pad's surface, site car_roof) above the car's origin on the ground
GEAR_HEIGHT_M = 0.112  # the quad's centre of mass above its feet's bottom
GRIPPER_BELOW_M = 0.09  # the gripper's face (geom quad_gripper's bottom) below the quad's centre of mass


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
    # what the world's fixtures state of the vehicle, by name (``Fixture.mounting``): quadtrack's own payload fixture
    # states ``gripper_below_m``, the gripper's face below the centre of mass, in a world that has a gripper
    fitted: tuple[tuple[str, float], ...] = ()

    @property
    def gripper_below_m(self) -> float:
        """The gripper's face below the quad's centre of mass (m; NaN: the vehicle has no gripper)."""
        return dict(self.fitted).get("gripper_below_m", math.nan)


@dataclass(frozen=True, eq=False)
class PartContext:
    """What a replaceable part is told when it is built (``quadtrack.loop.build.build`` calls its factory with it):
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


@runtime_checkable
class PictureSource(Protocol):
    """A camera sensor that renders pictures (quadtrack's ``rendered`` camera): the recording draws its last
    picture, and what was found in it, at each frame instead of rendering one of its own. The picture is a
    ``quadtrack.components.rendered.CameraPicture`` or an RGB image (H, W, 3) of uint8; ``None`` before the first."""

    def last_picture(self) -> Any:
        """The newest picture taken (``None``: none yet)."""
        ...


# == the simulated side's components ==========================================================================
# The world a flight is judged in is made of components as the flight software is made of parts: a car model (the
# target's ground truth), sensors (what the quad receives) and, later, missions. Each is a plugin of its group
# (``quadtrack.cars``, ``quadtrack.sensors``), named by a scenario's ``kind`` with its ``params``, built by calling
# ``plugin(context, params)`` as a flight part is. quadtrack's own (the unicycle, the replay, the state sensor, the
# camera shim and the rendered camera) are registered the same way.
class CarModel(Protocol):
    """The car's ground truth: a planar vehicle on flat ground, advanced by the plant at the physics rate.

    Its poses are the truth the metrics judge the flight against and the plant puts the car's MuJoCo body on; the
    sensors see it through ``SensedTruth``. It shares no code with any estimator's motion model."""

    @property
    def time(self) -> float:
        """The truth's clock (s): the physics steps advanced times the physics period."""
        ...

    @property
    def position(self) -> FloatArray:
        """World position (3,) of the car's origin (on the ground)."""
        ...

    @property
    def velocity(self) -> FloatArray:
        """World velocity (3,) (m/s)."""
        ...

    @property
    def yaw(self) -> float:
        """Heading (rad, wrapped to [-pi, pi))."""
        ...

    @property
    def speed(self) -> float:
        """Speed along its heading (m/s, >= 0)."""
        ...

    @property
    def yaw_rate(self) -> float:
        """Heading rate now (rad/s)."""
        ...

    def pose(self) -> tuple[float, float, float, float]:
        """``(x, y, z, yaw)`` now, yaw continuous (not wrapped), for placing the car's body."""
        ...

    def advance(self, steps: int = 1) -> None:
        """Advance the truth by ``steps`` physics periods."""
        ...

    def inputs_at(self, t: float) -> tuple[float, float]:
        """The (yaw rate rad/s, acceleration m/s^2) the car drives with at time ``t``: what a predictor told the
        car's inputs (``estimator.inputs: known``) gets. A model that cannot know them ahead returns its best
        statement of them (the replay: its track's)."""
        ...


@dataclass(frozen=True)
class TraceColumn:
    """A column a world component adds to the run's trace (optional: a component with a ``columns`` tuple of these
    gives its values each control step from ``row()``, a mapping by column name; ``summary(columns)``, given its
    columns' filled rows by name, may return its section of the metrics JSON, under ``components``). The trace
    names it after the component: ``car.NAME``, ``sensors.GPS.NAME``. ``shape`` is a row's, ``dtype`` float, bool
    or int."""

    name: str
    shape: tuple[int, ...]
    unit: str
    meaning: str
    dtype: type = float


@dataclass(frozen=True, eq=False)
class CarContext:
    """What a car model is built from: the physics period and steps per control period, how long it must be able to
    drive (the run and a margin: a predictor told the inputs looks a horizon past the end), two random streams of
    its own (``rng`` for its noise, ``driver_rng`` for inputs drawn apart from it), the scenario (its ``car``
    section: ``start``, ``program``, ``process_noise`` ...) and the folder of the scenario file (relative paths in
    params are read from there; ``None``: the working directory)."""

    physics_dt: float
    physics_per_control: int
    control_dt: float
    drive_s: float
    rng: np.random.Generator
    driver_rng: np.random.Generator
    scenario: Any
    base_dir: str | None = None


@dataclass(frozen=True, eq=False)
class SensorContext:
    """What a sensor is built from: the loop's periods, its own random stream, the scenario, the simulated world
    (``quadtrack.world.scene.World``, for a sensor that renders; most need nothing of it) and the car fiducial's height
    above the car's origin (m)."""

    control_dt: float
    physics_dt: float
    camera_dt: float
    rng: np.random.Generator
    scenario: Any
    world: Any = None
    marker_height_m: float = 0.0


# == missions: what a flight is for ============================================================================
# A mission turns the car's estimate into what the flight does besides tracking it: quadtrack's own are ``track``
# (the offset, throughout), ``land`` (on the car's roof pad) and ``grasp`` (the payload off it); a plugin of the
# ``quadtrack.missions`` group, named by ``quad.mission.kind`` with its ``quad.mission.params``, is built as
# ``plugin(context: MissionContext, params)``. quadtrack's autopilot asks its mission each control step.
@dataclass(frozen=True, eq=False)
class MissionInput:
    """What a mission sees at a control step: the time, the quad's own state (the 12-vector the autopilot flies
    on: ``POS``, ``VEL``, ``ATT``, ``RATE``), the car's estimate now (``None`` before its first frame), how long ago
    the last camera frame came (s; inf before the first) and the step's observation (contact switches, the
    other sensors' messages)."""

    t: float
    state: FloatArray
    car: CarEstimate | None
    frame_age_s: float
    observation: Observation


@dataclass(frozen=True, eq=False)
class MissionPlan:
    """What a mission asks of one step. Either heights over the car: the quad's height above the car's origin at the
    horizon's instants (P,), its rate (P,) and the altitude floor above the car's origin (P,), at the tracking
    offset or over the car's centre (``centred``); or a ``reference`` of its own that replaces the car's (a point to
    hover over, a path to fly). ``idle``: the rotors at their least thrust (standing on the pad); ``grip``: the
    gripper on. ``phase`` is one of ``PHASES``."""

    phase: Phase = "track"
    heights: FloatArray | None = None
    rates: FloatArray | None = None
    floors: FloatArray | None = None
    centred: bool = False
    idle: bool = False
    grip: bool = False
    reference: Reference | None = None


class Mission(Protocol):
    """What the flight is for, asked once per control step (``None``: track the car at the offset, as usual)."""

    @property
    def phase(self) -> Phase:
        """The phase now (one of ``PHASES``)."""
        ...

    def step(self, now: MissionInput) -> MissionPlan | None: ...


@dataclass(frozen=True, eq=False)
class MissionContext:
    """What a mission is built from: the control period, the controller's horizon times (P,), the tracking offset
    (3,), the altitude floor above the car's origin while tracking, the airframe, the mounting (camera, gear and the
    car's roof) and the scenario."""

    control_dt: float
    horizon_times: FloatArray
    offset_m: tuple[float, float, float]
    floor_above_car_m: float
    airframe: Airframe
    mounting: Mounting | None
    scenario: Any


# == fixtures: what is fitted to every world ===================================================================
# Beside the car and the sensors, a world may hold fixtures: quadtrack's own is the payload on the car's roof with the
# gripper under the quad (``quadtrack.components.payload``, for the ``grasp`` mission). A fixture's class is a plugin
# of the ``quadtrack.fixtures`` group; every run fits one of each registered class to its world (``cls(scenario)``;
# ``cls(None)``: inert, the world as if it had none), and the fixture says in one place what it adds: the scenario
# keys it reads (``car_keys``: further keys of the ``car`` section), the MJCF it assembles, what it does to the world
# each step, its trace columns (in every run's trace, by their own names), its metrics section and the outcome it
# judges from the trace, its lines in the run's summary and the bench's, and its recording panel.
@dataclass(frozen=True)
class OutcomeTable:
    """How the bench's summary tabulates a fixture's metrics section over a scenario's trials: the section, the
    table's heading, the header of its success count (its ``success`` key), then the attempts (``attempts``) and
    the most attempts if ``most_attempts``, each column (title, dotted metrics key, scale: mean and spread over the
    trials) and, for the keys in ``least``, the least value of every trial too; the failures' ``reason`` last."""

    section: str
    heading: str
    success: str
    columns: tuple[tuple[str, str, float], ...]
    least: tuple[str, ...] = ()
    most_attempts: bool = True


class Fixture(Protocol):
    """Something fitted to the world of every run (see above): inert unless its scenario keys ask for it.

    Declared by the class (no run needed): ``columns`` (the trace's, each step's values from ``row()``), ``mission``
    (the mission kind whose outcome it judges; its metrics section is ``section``, null for other missions),
    ``car_keys`` (name: (type, default) of further ``car`` keys), ``problem(scenario)`` (why a scenario cannot fly,
    one sentence, or ``None``), ``outcome(trace)`` (its metrics section, a pydantic model of class
    ``section_model``, described by ``section_meaning``), ``summary_line(section)`` (the run summary's line),
    ``table`` (an ``OutcomeTable``) and ``panel`` (its recording panel's class, or ``None``)."""

    columns: ClassVar[tuple[TraceColumn, ...]]
    mission: ClassVar[str]
    section: ClassVar[str]

    @property
    def active(self) -> bool:
        """Whether the scenario asked for it (an inert fixture leaves the world as it is)."""
        ...

    @property
    def rides_car(self) -> bool:
        """Whether something rests on the car's roof: the plant keeps contacts on and accelerates the car's body
        smoothly (a velocity step each period would jolt what stands on it)."""
        ...

    def assemble(self, spec: Any) -> None:
        """Add its bodies to (or take its parts out of) the scene's ``mujoco.MjSpec`` before it is compiled."""
        ...

    def attach(self, world: Any) -> None:
        """Find its parts in the compiled world (``quadtrack.world.scene.World`` calls it): what the model holds
        decides (a world compiled with its parts has them)."""
        ...

    def start(self, car: CarModel) -> None:
        """Set its parts at the run's start, with the car at its truth (the plant calls it)."""
        ...

    def mounting(self) -> Mapping[str, float]:
        """What it states of the vehicle for its flight software (``Mounting.fitted``), read from the compiled
        world."""
        ...

    def switch(self) -> bool:
        """Its contact switch now, as the autopilot senses it (``Observation.gripper_contact``)."""
        ...

    def actuate(self, command: Command) -> None:
        """Apply what of the command is its (a gripper on or off)."""
        ...

    def row(self) -> Mapping[str, object]:
        """This step's values of its columns, by name, after the command was applied."""
        ...
