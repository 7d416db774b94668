"""The plant: everything the simulator knows and the autopilot does not.

It owns the truth (MuJoCo's world with the quadrotor, the car's unicycle ground truth, the air) and the sensors
that turn it into what a real quad would receive (the camera shim, the quad's own state measurement). Per control
step the loop asks it for the ``truth()`` (for the metrics), an ``Observation`` (for the autopilot), applies the
autopilot's rotor command and ``advance``s the physics by one control period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from quadtrack.aero import Air
from quadtrack.camera import Camera, CameraStats, Measurement
from quadtrack.car import UnicycleCar
from quadtrack.control.autopilot import CameraFrame, Observation, StateMeasurement
from quadtrack.geometry import FloatArray
from quadtrack.rates import Rates
from quadtrack.sensing import StateSensor
from quadtrack.world import QuadState, SceneDescription, World, describe

GEAR_SWITCH_N = 0.3  # a foot's contact switch closes above this normal force (a quarter of the weight is ~3 N)


@dataclass(frozen=True, eq=False)
class Truth:
    """The true state at one instant: the quadrotor's rigid body, the car's position (3,), velocity (3,),
    heading (rad, wrapped) and speed (m/s), the thrusts the rotors deliver (4,), the wind (3,), and what the
    quad touches."""

    quad: QuadState
    car_position: FloatArray
    car_velocity: FloatArray
    car_yaw: float
    car_speed: float
    rotor_thrusts: FloatArray
    wind: FloatArray
    feet_on_pad: int = 0  # how many of the quad's feet stand on the car's landing pad
    gear_above_pad_m: float = math.inf  # the lowest foot's height above the pad's surface
    other_contact: bool = False  # any other part of the quad touching anything (the floor, the car's edge)


class Plant:
    """MuJoCo's world, the car and the sensors of one run."""

    def __init__(
        self,
        world: World,
        car: UnicycleCar,
        camera: Camera,
        rates: Rates,
        air: Air | None = None,
        sensor: StateSensor | None = None,
    ) -> None:
        self.world = world
        self.car = car
        self.camera = camera
        self.rates = rates
        self.air = air
        self.sensor = sensor
        self.scene: SceneDescription = describe(world.model)
        self.last_measurement: Measurement | None = None  # the camera's last delivered frame, with its truth flags
        self._time = 0.0
        self._quad: QuadState | None = None  # the quad's state now, read once per control step
        # above this altitude nothing can touch the quad within a control period: 0.35 m above the car's roof
        # (the quad's lowest part is 0.11 m below its centre; 0.24 m is a fall at 12 m/s for 20 ms)
        self._contact_height_m = self.scene.car_roof_m + 0.35
        self._place_car()

    def _place_car(self) -> None:
        """The car's body at its truth now."""
        x, y, z, yaw = self.car.pose()
        self.world.set_car_pose((x, y, z), yaw)

    def _quad_now(self) -> QuadState:
        if self._quad is None:
            self._quad = self.world.quad_state()
        return self._quad

    @property
    def camera_stats(self) -> CameraStats:
        return self.camera.stats

    def truth(self) -> Truth:
        car, world = self.car, self.world
        wind = self.air.wind.copy() if self.air is not None else np.zeros(3)
        feet, other = world.contacts()
        thrusts, above = world.rotor_thrusts(), world.gear_above_pad()
        return Truth(
            self._quad_now(), car.position, car.velocity, car.yaw, car.speed, thrusts, wind, feet, above, other
        )

    def unstable(self) -> bool:
        """True once MuJoCo has met a non-finite state and reset itself."""
        return self.world.unstable()

    def observe(self, k: int, t: float) -> Observation:
        """What the quad's sensors deliver at control step ``k`` (time ``t``): a camera frame if one arrives now,
        and the quad's state measurement (exact: the quad knows its own state)."""
        m = self.camera.measure(k, t)
        self.last_measurement = m
        frame = None if m is None else CameraFrame(m.t_capture, m.z, self.camera.config.frame)
        quad = self._quad_now()
        sensor = self.sensor
        if sensor is None:
            state = StateMeasurement(t, quad.position_m, quad.velocity_mps, quad.rpy_rad, quad.body_rates_rps)
        else:
            sensor.prime(t, quad)
            if sensor.due(t):
                sensor.capture(t, quad)
            latest = sensor.latest(t)
            assert latest is not None, "a primed sensor has delivered by its first step"
            state = latest
        touching = bool(np.any(self.world.gear_touch() > GEAR_SWITCH_N))
        return Observation(t, state, frame, touching)

    def actuate(self, thrusts_n: FloatArray) -> FloatArray:
        """Command the rotors (N); returns the thrusts applied (clipped to each rotor's range)."""
        return self.world.set_rotor_thrusts(thrusts_n)

    def advance(self) -> None:
        """One control period of physics: the air pushes (held over the period), the car moves along its truth,
        MuJoCo steps, and the state sensor samples when it is due.

        Nothing between the sensor's samples needs Python, so MuJoCo takes those physics steps in one call. The
        car's truth is integrated at the physics rate; its body, which MuJoCo moves over the period with the
        truth's velocity, is put back on the truth at the period's end.
        """
        car, world, sensor, rates = self.car, self.world, self.sensor, self.rates
        n = rates.physics_per_control
        if self.air is not None:
            quad = self._quad_now()
            self.air.advance(self._time, rates.control_dt, quad.position_m, quad.velocity_mps)
            world.apply_force(self.air.drag_force(quad.velocity_mps, quad.quat_wxyz))
        # no collision detection while the quad is too high to touch the car or the floor within the period
        world.set_contacts(float(self._quad_now().position_m[2]) < self._contact_height_m)
        # the truth over the period first; MuJoCo then moves the car's body along the chord from its pose now
        # to the truth's at the period's end (and anything standing on its roof with it)
        start = np.array(car.pose())
        car.advance(n)
        rate = (np.array(car.pose()) - start) / rates.control_dt
        world.set_car_velocity(rate[0:3], float(rate[3]))
        if sensor is None:
            world.step(n)
        else:
            done = 0
            for i in range(1, n + 1):
                t = self._time + i * rates.physics_dt
                if sensor.due(t):
                    world.step(i - done)
                    done = i
                    sensor.capture(t, world.quad_state())
            if done < n:
                world.step(n - done)
        self._time += rates.control_dt
        self._quad = None
        self._place_car()
