"""Build the parts of a run from a ``Scenario``: the one place that knows both the YAML and the parts."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from control.mpc import LinearMPC, MPCConfig, OSQPSettings
from estimation.estimator import CarEstimator, EstimatorConfig
from estimation.predictor import ModelPredictor, PolynomialPredictor, Predictor
from sim.camera import Camera, CameraConfig
from sim.car import CarProgram, ProgramSegment, UnicycleCar
from sim.rates import Rates
from sim.scenario import Scenario
from sim.transforms import FloatArray, yaw_to_quat
from sim.world import World, load_model, read_airframe

CAR_ROOF_M = 0.25  # height of the car's roof above its origin (assets/car.xml)


@dataclass(frozen=True, eq=False)
class LoopConfig:
    """What the loop itself needs: rates, duration, the tracking offset (3,) in the world frame, the quad's
    heading mode, the altitude floor above the car's origin, and the divergence limits."""

    rates: Rates
    duration_s: float
    offset_m: FloatArray
    follow_yaw: bool
    floor_above_car_m: float
    max_tilt_rad: float
    min_altitude_m: float
    max_distance_m: float

    @property
    def steps(self) -> int:
        return round(self.duration_s * self.rates.control_hz)


@dataclass(eq=False)
class Parts:
    """Everything a run wires together; each part is built here and injected into the loop."""

    world: World
    car: UnicycleCar
    camera: Camera
    estimator: CarEstimator
    predictor: Predictor
    mpc: LinearMPC
    config: LoopConfig


def car_program(scenario: Scenario) -> CarProgram:
    return CarProgram(
        tuple(ProgramSegment(s.until_s, math.radians(s.yaw_rate_dps), s.accel_mps2) for s in scenario.car.program)
    )


def build(scenario: Scenario, rng: np.random.Generator | None = None) -> Parts:
    """The parts of one run. ``rng`` defaults to one seeded from ``scenario.seed``; the car and the camera
    each get an independent stream spawned from it."""
    rates = Rates(scenario.rates_hz.physics, scenario.rates_hz.control, scenario.rates_hz.camera)
    rng = np.random.default_rng(scenario.seed) if rng is None else rng
    car_rng, camera_rng = rng.spawn(2)
    world = World(load_model(rates.physics_hz))
    airframe = read_airframe(world.model)

    start = scenario.car.start
    program = car_program(scenario)
    car = UnicycleCar(
        np.array([start.x_m, start.y_m, 0.0, math.radians(start.yaw_deg), start.speed_mps]),
        program,
        scenario.car.process_noise,
        rates.physics_dt,
        rates.physics_per_control,
        car_rng,
    )
    world.set_car_pose(car.position, car.yaw)
    q = scenario.quad.start
    world.set_quad_pose(np.array([q.x_m, q.y_m, q.z_m]), yaw_to_quat(math.radians(q.yaw_deg)))

    cam = scenario.camera
    camera = Camera(
        CameraConfig(
            noise=cam.noise,
            latency_s=cam.latency_s,
            dropout_prob=cam.dropout_prob,
            fov_half_angle_deg=cam.fov_half_angle_deg,
            outlier_prob=cam.outlier_prob,
            outlier_m=cam.outlier_m,
            outages=tuple((o[0], o[1]) for o in cam.outages),
        ),
        rates.control_per_camera,
        world,
        camera_rng,
    )
    est = scenario.estimator
    estimator = CarEstimator(
        EstimatorConfig(
            kind=est.kind,
            inputs=est.inputs,
            process_noise=scenario.car.process_noise,
            measurement_noise=cam.noise,
            gate_probability=est.gate_probability,
            imm_switch_prob=est.imm_switch_prob,
            history_s=est.history_s,
        ),
        rates.control_dt,
        inputs=program.inputs_at,
    )
    pr = scenario.predictor
    predictor: Predictor = (
        PolynomialPredictor(estimator, pr.order, pr.window_s, pr.lam, pr.r)
        if pr.kind == "polynomial"
        else ModelPredictor()
    )
    m = scenario.mpc
    mpc = LinearMPC(
        airframe,
        MPCConfig(
            horizon=m.horizon,
            control_horizon=m.control_horizon,
            position_weight=m.position_weight,
            velocity_weight=m.velocity_weight,
            yaw_weight=m.yaw_weight,
            input_weight=m.input_weight,
            tilt_limit_deg=m.tilt_limit_deg,
            ceiling_m=m.ceiling_m,
            speed_limit_mps=m.speed_limit_mps,
            osqp=OSQPSettings(max_iter=m.solver_max_iter),
        ),
        rates.control_dt,
    )
    lim = scenario.limits
    config = LoopConfig(
        rates=rates,
        duration_s=scenario.duration_s,
        offset_m=np.array(scenario.quad.offset_m, dtype=float),
        follow_yaw=scenario.quad.yaw == "follow",
        floor_above_car_m=CAR_ROOF_M + m.floor_margin_m,
        max_tilt_rad=math.radians(lim.max_tilt_deg),
        min_altitude_m=lim.min_altitude_m,
        max_distance_m=lim.max_distance_m,
    )
    return Parts(world, car, camera, estimator, predictor, mpc, config)
