"""The plant: everything the simulator knows and the autopilot does not.

It owns the truth (MuJoCo's world with the quadrotor, the car's unicycle ground truth, the air) and the sensors
that turn it into what a real quad would receive. Every sensor is a ``quadtrack.contracts.Sensor``: the plant
samples it at the instants it names, from the truth at that instant, and reads what it delivers at each control
step. Per control step the loop asks the plant for the ``truth()`` (for the metrics), an ``Observation`` (for the
autopilot), has it ``actuate`` the rotor thrusts and ``advance`` the physics by one control period.

Nothing here knows the autopilot's parts: the plant imports neither ``quadtrack.control`` nor
``quadtrack.estimation``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from quadtrack.components.shim import Camera, CameraStats
from quadtrack.contracts import (
    CameraFrame,
    CarModel,
    Command,
    FloatArray,
    Observation,
    PictureSource,
    QuadTruth,
    Sensor,
    StateMeasurement,
    TraceColumn,
)
from quadtrack.world.aero import Air
from quadtrack.world.scene import SceneDescription, World, camera_fov_deg, car_marker, describe
from quadtrack.world.timing import Rates

GEAR_SWITCH_N = 0.3  # a foot's contact switch closes above this normal force (a quarter of the weight is ~3 N)
# While something can touch the car, its body eases onto the truth's position with this time constant instead of
# jumping onto it each control period: the truth's process noise (1 mm a period at the default q) is a random walk,
# whose chord velocity jumps by ~5 cm/s every period; the stiff rubber contact passes that jolt to a quad standing
# on the pad and rocks it onto one or two feet. Eased, the body stays within ~2.5 mm (RMS) of the truth.
CAR_EASE_S = 0.2
_EPS = 1e-9


@dataclass(frozen=True)
class Picture:
    """The down camera's picture as the truth sees it, to judge whether the car is in it: the full horizontal and
    vertical field of view (deg) and the car's fiducial (its height above the car's origin and its side, m)."""

    fov_deg: tuple[float, float]
    marker_height_m: float
    marker_side_m: float
    cone_deg: float | None = None  # a shim's view cone (half-angle) instead: the car's origin inside it

    def sees(
        self, car_position: FloatArray, car_yaw: float, camera_position: FloatArray, camera_rotation: FloatArray
    ) -> bool:
        """Whether all four corners of the fiducial are in front of the camera and inside its picture (with a
        shim's view cone: whether the car's origin is inside the cone)."""
        if self.cone_deg is not None:
            ray = (car_position - camera_position) @ camera_rotation
            distance = float(np.linalg.norm(ray))
            return distance > 0.0 and -float(ray[2]) >= distance * math.cos(math.radians(self.cone_deg))
        c, s = math.cos(car_yaw), math.sin(car_yaw)
        seen = np.empty((4, 3))  # the corners relative to the camera, world axes ...
        seen[:, 0:2] = self._corners @ np.array([[c, s], [-s, c]]) + (car_position[0:2] - camera_position[0:2])
        seen[:, 2] = car_position[2] + self.marker_height_m - camera_position[2]
        seen = seen @ camera_rotation  # ... in the camera's frame (x right, y up, looking along -z)
        depth = -seen[:, 2]
        return bool((depth > 0.0).all() and (np.abs(seen[:, 0:2]) <= self._tans * depth[:, None]).all())

    @functools.cached_property
    def _corners(self) -> FloatArray:
        """The fiducial's corners (4, 2) in the car's x-y."""
        h = self.marker_side_m / 2.0
        return np.array([[h, h], [h, -h], [-h, -h], [-h, h]])

    @functools.cached_property
    def _tans(self) -> FloatArray:
        """The tangents of the picture's horizontal and vertical half-angles."""
        return np.array([math.tan(math.radians(f) / 2.0) for f in self.fov_deg])


@dataclass(frozen=True, eq=False)
class Truth:
    """The true state at one instant: the quadrotor's rigid body, the car's position (3,), velocity (3,),
    heading (rad, wrapped) and speed (m/s), the thrusts the rotors deliver (4,), the wind (3,), and what the
    quad touches."""

    quad: QuadTruth
    car_position: FloatArray
    car_velocity: FloatArray
    car_yaw: float
    car_speed: float
    rotor_thrusts: FloatArray
    wind: FloatArray
    feet_on_pad: int = 0  # how many of the quad's feet stand on the car's landing pad
    gear_above_pad_m: float = math.inf  # the lowest foot's height above the pad's surface
    other_contact: bool = False  # any other part of the quad touching anything (the floor, the car's edge)
    car_in_view: bool = False  # the car's fiducial lies whole inside the down camera's picture (not: unoccluded)


class Plant:
    """MuJoCo's world (with the fixtures fitted to it, ``World.fixtures``), the car, the air and the sensors of one
    run: the camera and the quad's state sensor."""

    def __init__(
        self,
        world: World,
        car: CarModel,
        camera: Camera,
        state_sensor: Sensor[StateMeasurement],
        rates: Rates,
        air: Air | None = None,
        sensors: Mapping[str, Sensor[object]] | None = None,
        scene: SceneDescription | None = None,
    ) -> None:
        """``scene``: the world model's description (``quadtrack.world.scene.describe``), if it is known already."""
        self.world = world
        self.car = car
        self.camera = camera
        self.state_sensor = state_sensor
        self.rates = rates
        self.air = air
        self.sensors: dict[str, Sensor[object]] = dict(sensors or {})  # the scenario's other sensors, by name
        self._sensors: tuple[Sensor[object], ...] = (state_sensor, camera, *self.sensors.values())
        self.scene: SceneDescription = describe(world.model) if scene is None else scene
        self.last_frame_outlier = False  # the truth about the frame delivered last step (a gross error injected)
        self.camera_sampled = False  # the camera took a picture at the last observe (delivered or not)
        self._k = 0  # control steps done
        self._quad: QuadTruth | None = None  # the quad's state now, read once per control step
        self._state: StateMeasurement | None = None  # the state sensor's newest delivered measurement
        # above this altitude nothing can touch the quad within a control period: 0.35 m above the car's roof
        # (the quad's lowest part is 0.11 m below its centre; 0.24 m is a fall at 12 m/s for 20 ms)
        self._contact_height_m = self.scene.car_roof_m + 0.35
        width, height = camera.config.resolution_px
        fov = camera_fov_deg(world.model, width, height, camera.config.fov_deg)
        cone = camera.config.fov_half_angle_deg if camera.config.kind == "shim" else None
        self._picture = Picture(fov, *car_marker(world.model), cone)
        self.fixtures = world.fixtures
        # something rests on the car's roof: contacts always on, the car's body accelerated smoothly (_smooth_car)
        self._riding = any(f.rides_car for f in self.fixtures)
        self._place_car()
        for fixture in self.fixtures:  # set at the run's start, the car at its truth
            fixture.start(car)

    def components(self) -> dict[str, object]:
        """The world's components by the name their trace columns and metrics go under: ``car``, ``sensors.NAME``."""
        return {
            "car": self.car,
            "sensors.state": self.state_sensor,
            "sensors.camera": self.camera,
            **{f"sensors.{name}": sensor for name, sensor in self.sensors.items()},
        }

    def component_columns(self) -> list[tuple[str, TraceColumn]]:
        """The trace columns the components declare (their optional ``columns``), each with its full name."""
        return [
            (f"{prefix}.{c.name}", c)
            for prefix, part in self.components().items()
            for c in getattr(part, "columns", ())
        ]

    def component_rows(self) -> dict[str, object]:
        """This step's values of the components' columns, by full name (a component's ``row()``)."""
        rows: dict[str, object] = {}
        for prefix, part in self.components().items():
            if getattr(part, "columns", ()):
                rows.update({f"{prefix}.{name}": value for name, value in part.row().items()})  # type: ignore[attr-defined]
        return rows

    def component_summaries(self, trace: object) -> dict[str, object]:
        """The components' sections of the metrics (their optional ``summary``, given their columns' filled rows by
        name), by the name they go under."""
        out: dict[str, object] = {}
        view = trace.view  # type: ignore[attr-defined]
        for prefix, part in self.components().items():
            summary = getattr(part, "summary", None)
            if callable(summary):
                own = {c.name: view(f"{prefix}.{c.name}") for c in getattr(part, "columns", ())}
                out[prefix] = summary(own)
        return out

    @property
    def time(self) -> float:
        """The plant's clock: control step times the control period (the loop's own clock, the same float)."""
        return self._k * self.rates.control_dt

    def _place_car(self, xy: FloatArray | None = None) -> None:
        """The car's body at its truth now (its heading and height always; its position unless ``xy``, where an
        eased body is, is given)."""
        x, y, z, yaw = self.car.pose()
        if xy is not None:
            x, y = float(xy[0]), float(xy[1])
        self.world.set_car_pose((x, y, z), yaw)

    def _quad_now(self) -> QuadTruth:
        if self._quad is None:
            self._quad = self.world.quad_state()
        return self._quad

    @property
    def camera_stats(self) -> CameraStats:
        return self.camera.stats

    def pictures(self) -> PictureSource | None:
        """The camera, if it renders pictures (``quadtrack.contracts.PictureSource``), for the recording."""
        return self.camera if isinstance(self.camera, PictureSource) else None

    def truth(self) -> Truth:
        car, world = self.car, self.world
        wind = self.air.wind.copy() if self.air is not None else np.zeros(3)
        feet, other = world.contacts()
        thrusts, above = world.rotor_thrusts(), world.gear_above_pad()
        in_view = self._picture.sees(car.position, car.yaw, *world.camera_frame())
        return Truth(
            self._quad_now(),
            car.position,
            car.velocity,
            car.yaw,
            car.speed,
            thrusts,
            wind,
            feet,
            above,
            other,
            car_in_view=in_view,
        )

    def unstable(self) -> bool:
        """True once MuJoCo has met a non-finite state and reset itself."""
        return self.world.unstable()

    def observe(self) -> Observation:
        """What the quad's sensors deliver now: the sensors due now sample the truth, then the camera frame that
        arrives now (if any), the newest state measurement, the gear's contact switches and the fixtures' (any one
        closed), and the other sensors' messages."""
        t = self.time
        due = [s for s in self._sensors if s.next_sample_s <= t + _EPS]
        self.camera_sampled = self.camera in due
        if due:
            sensed = self.world.sensed(t, self._quad_now())
            for sensor in due:
                sensor.sample(sensed)
        state = self.state_sensor.read(t)
        if state is not None:
            self._state = state
        assert self._state is not None, "the state sensor has delivered by the first step"
        m = self.camera.read(t)
        self.last_frame_outlier = m is not None and m.outlier
        frame = None if m is None else CameraFrame(m.t_capture, m.z, self.camera.config.frame, m.covariance)
        touching = bool(np.any(self.world.gear_touch() > GEAR_SWITCH_N))
        holding = False
        for fixture in self.fixtures:
            holding = fixture.switch() or holding
        messages = {}
        for name, sensor in self.sensors.items():
            message = sensor.read(t)
            if message is not None:
                messages[name] = message
        return Observation(t, self._state, frame, touching, holding, messages)

    def actuate(self, thrusts_n: FloatArray, command: Command | None = None) -> FloatArray:
        """Command the rotors (N) and hand the fixtures the ``command`` (what of it is theirs);
        returns the thrusts applied (clipped to each rotor's range)."""
        if command is not None:
            for fixture in self.fixtures:
                fixture.actuate(command)
        return self.world.set_rotor_thrusts(thrusts_n)

    def fixture_rows(self) -> dict[str, object]:
        """This step's values of the fixtures' columns, by name (``Fixture.row``), after the command was applied."""
        rows: dict[str, object] = {}
        for fixture in self.fixtures:
            rows.update(fixture.row())
        return rows

    def advance(self) -> None:
        """One control period of physics: the air pushes (held over the period), the car moves along its truth,
        MuJoCo steps, and each sensor due inside the period samples at its instant.

        Nothing between the sensors' samples needs Python, so MuJoCo takes those physics steps in one call. The
        car's truth is integrated at the physics rate; its body, which MuJoCo moves over the period with the
        truth's velocity, is put back on the truth at the period's end. A sample due at the period's end is the
        next control step's (``observe``), taken with the car's body back on its truth.

        While the quad is low enough to touch the car (collision detection on), the body's position instead
        eases onto the truth's (``CAR_EASE_S``): it moves with the truth's mean velocity over the period plus a
        correction of its offset from the truth, so it carries no jump of the truth's random walk to the quad on
        its roof; its heading still ends each period on the truth's.
        """
        car, world, rates = self.car, self.world, self.rates
        n = rates.physics_per_control
        t0 = self.time
        if self.air is not None:
            quad = self._quad_now()
            self.air.advance(t0, rates.control_dt, quad.position_m, quad.velocity_mps)
            world.apply_force(self.air.drag_force(quad.velocity_mps, quad.quat_wxyz))
        # no collision detection while the quad is too high to touch the car or the floor within the period
        # (something rests on the car's roof: always)
        near = self._riding or float(self._quad_now().position_m[2]) < self._contact_height_m
        world.set_contacts(near)
        # the truth over the period first; MuJoCo then moves the car's body along the chord from its pose now
        # to the truth's at the period's end (and anything standing on its roof with it)
        start = np.array(car.pose())
        velocity_before = car.velocity if near else None
        car.advance(n)
        end = np.array(car.pose())
        rate = (end - start) / rates.control_dt
        eased: FloatArray | None = None
        if self._riding:  # smooth: MuJoCo accelerates the body over the period (see _smooth_car)
            self._smooth_car(end, rate)
        else:
            if velocity_before is not None:  # eased: the truth's mean velocity, the offset taken out over CAR_EASE_S
                mean_velocity = 0.5 * (velocity_before + car.velocity)
                body = world.car_pose()[0]
                offset = end[0:2] - body[0:2] - mean_velocity[0:2] * rates.control_dt
                rate[0:2] = mean_velocity[0:2] + offset / max(CAR_EASE_S, rates.control_dt)
                eased = body[0:2] + rate[0:2] * rates.control_dt
            world.set_car_velocity(rate[0:3], float(rate[3]))
        done, dt = 0, rates.physics_dt
        while True:  # the sensors' instants inside the period, earliest first
            due_s = min(s.next_sample_s for s in self._sensors)
            i = max(done + 1, math.ceil((due_s - t0) / dt - 1e-6))  # the first physics step at or after it
            if i >= n:
                break
            t = t0 + i * dt
            due = [s for s in self._sensors if s.next_sample_s <= t + _EPS]
            world.step(i - done)
            done = i
            if due:
                sensed = world.sensed(t)
                for sensor in due:
                    sensor.sample(sensed)
        world.step(n - done)
        self._k += 1
        self._quad = None
        if self._riding:
            eased = world.car_pose()[0][0:2]  # where MuJoCo's acceleration took it (within mm of the truth)
        self._place_car(eased)

    def _smooth_car(self, end: FloatArray, rate: FloatArray) -> None:
        """With something on the roof, the car's body is accelerated by MuJoCo over the period (a generalized
        force on its joints, ``World.set_car_acceleration``) from its velocity now to the truth's at the period's
        end plus the correction of its offset from the truth (``CAR_EASE_S``), instead of being given a velocity
        at once. A velocity step at each period (a car accelerating at 2 m/s^2 changes speed by 4 cm/s a period)
        is an impulse through the pad's friction at the base of what stands on it: a cube of friction 0.8, which
        holds it, crept 5 mm along the pad in 2 s at 2 m/s^2 and 53 mm braking at 6 m/s^2; accelerated, under 0.5
        mm. Its heading still ends each period on the truth's."""
        world, dt = self.world, self.rates.control_dt
        car = self.car
        velocity = world.car_velocity()
        body = world.car_pose()[0]
        truth_end = np.array([car.velocity[0], car.velocity[1], float(rate[3])])
        predicted = body[0:2] + 0.5 * (velocity[0:2] + truth_end[0:2]) * dt
        target = truth_end.copy()
        target[0:2] += (end[0:2] - predicted) / max(CAR_EASE_S, dt)
        world.set_car_acceleration((target - velocity) / dt)
