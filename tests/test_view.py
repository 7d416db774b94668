"""Keeping the car in view (issue 24): the MPC's view family, the autopilot's recovery of a lost car, the shim's
calibrated noise and the metrics of view and losses."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from quadtrack.builtins import view_geometry
from quadtrack.camera import Camera, CameraConfig, frame_variance
from quadtrack.contracts import (
    Airframe,
    CameraFrame,
    Mounting,
    Observation,
    QuadTruth,
    Reference,
    SensedTruth,
    StateMeasurement,
)
from quadtrack.control.autopilot import Autopilot, AutopilotConfig
from quadtrack.control.lmpc import LMPCController
from quadtrack.control.model import PITCH, POS, ROLL, STATE_DIM, VEL, YAW
from quadtrack.control.mpc import LinearMPC, MPCConfig
from quadtrack.estimation.estimator import CarEstimator, EstimatorConfig
from quadtrack.estimation.predictor import ModelPredictor
from quadtrack.factory import build
from quadtrack.geometry import quat_to_matrix, rpy_to_quat
from quadtrack.metrics import scenario_metrics
from quadtrack.paths import SCENARIOS
from quadtrack.plant import Picture
from quadtrack.rates import Rates
from quadtrack.scenario import load_scenario

DT = 0.02
DOWN = ((0.0, 1.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 0.0, 1.0))  # assets/quadrotor.xml's quad_down: camera to body
MOUNT = Mounting((0.0, 0.0, -0.05), DOWN, 0.1, 0.25)  # the default picture (106 x 90 deg) and fiducial
AIRFRAME = Airframe(
    mass_kg=1.2,
    inertia_kgm2=np.array([0.00976, 0.00991, 0.01945]),
    rotor_positions_m=np.array(
        [[0.159, 0.159, 0.0], [0.159, -0.159, 0.0], [-0.159, -0.159, 0.0], [-0.159, 0.159, 0.0]]
    ),
    rotor_yaw_coeffs_m=np.array([-0.016, 0.016, -0.016, 0.016]),
    thrust_min_n=np.zeros(4),
    thrust_max_n=np.full(4, 6.0),
)


def test_the_linear_view_agrees_with_the_picture_where_it_is_sure() -> None:
    """The MPC's rows (``ViewGeometry.outside``) against the truth's own projection (``plant.Picture``, other
    code), at random tilts up to 30 degrees, headings and offsets: wherever the rows put the car 3 cm or more
    inside, the fiducial is whole in the picture (the rows are conservative: up to 0.5 m at the largest tilts and
    offsets, where the half-angle stands for its tangent)."""
    view = view_geometry(MOUNT, 1.0)
    picture = Picture(MOUNT.camera_fov_deg, MOUNT.car_marker_height_m, MOUNT.car_marker_side_m)
    camera_body = np.array(MOUNT.camera_position_body_m)
    rng = np.random.default_rng(3)
    inside = outside = 0
    for _ in range(3000):
        roll, pitch = rng.uniform(-0.5, 0.5, 2)
        yaw, car_yaw = rng.uniform(-math.pi, math.pi, 2)
        x = np.zeros(STATE_DIM)
        x[POS] = (*rng.uniform(-0.8, 0.8, 2), 1.0)
        x[ROLL], x[PITCH], x[YAW] = roll, pitch, yaw
        car = np.zeros(3)
        margin = view.outside(x, yaw, car)
        body = quat_to_matrix(rpy_to_quat(roll, pitch, yaw))
        cam_rot = body @ np.array(DOWN)
        seen = picture.sees(car, float(car_yaw), x[POS] + body @ camera_body, cam_rot)
        if margin <= -0.03:
            inside += 1
            assert seen, (x, margin)
        outside += not seen
    assert inside > 300 and outside > 300


def braking_run(view: bool) -> float:
    """The MPC on its own model: the quad at 3 m/s over a car that brakes at 4 m/s^2 to a stop; the largest
    linear view excess over the run (m, > 0: the car out of the picture)."""
    config = MPCConfig()
    geometry = view_geometry(MOUNT, 1.0)
    if view:
        config = dataclasses.replace(config, view=geometry)
    mpc = LinearMPC(AIRFRAME, config, DT)
    x = np.zeros(STATE_DIM)
    x[POS] = (0.0, 0.0, 1.0)
    x[VEL.start] = 3.0
    car, speed = np.zeros(3), 3.0
    worst = -math.inf
    times = mpc.horizon_times
    for _ in range(150):
        future = np.maximum(speed - 4.0 * times, 0.0)
        path = car + np.c_[np.cumsum(future) * DT, np.zeros((mpc.P, 2))]
        ref = Reference(
            path + np.array([0.0, 0.0, 1.0]),
            np.c_[future, np.zeros((mpc.P, 2))],
            np.zeros(mpc.P),
            path[:, 2] + 0.5,
            path,
        )
        res = mpc.solve(x, ref)
        assert res.solved
        x = mpc.model.a @ mpc.model.deviation(x) + mpc.model.b @ (res.wrench - mpc.allocator.hover_wrench)
        x[YAW] += mpc.model.yaw
        speed = max(speed - 4.0 * DT, 0.0)
        car = car + np.array([speed * DT, 0.0, 0.0])
        worst = max(worst, geometry.outside(x, float(x[YAW]), car))
    return worst


def test_the_view_family_keeps_a_braking_car_in_the_picture() -> None:
    """Braking hard, the quad pitches back and its camera swings forward, away from the car: without the family
    the car leaves the picture by 10 cm and more (the linear rows' measure); with it, by 1 cm at most (soft)."""
    assert braking_run(view=False) > 0.08
    assert braking_run(view=True) < 0.03


def test_the_view_family_is_off_without_a_point_to_keep_in_view() -> None:
    """Without ``look_at`` the family bounds nothing: the same solve as with the family off."""
    on = LinearMPC(AIRFRAME, dataclasses.replace(MPCConfig(), view=view_geometry(MOUNT, 1.0)), DT)
    off = LinearMPC(AIRFRAME, MPCConfig(), DT)
    x = np.zeros(STATE_DIM)
    x[POS] = (0.3, -0.2, 1.2)
    ref = Reference(np.tile([1.0, 0.5, 1.0], (on.P, 1)), np.zeros((on.P, 3)), np.zeros(on.P), np.full(on.P, 0.3))
    np.testing.assert_allclose(on.solve(x, ref).wrench, off.solve(x, ref).wrench, atol=1e-3)


def autopilot(**config: object) -> Autopilot:
    controller = LMPCController(LinearMPC(AIRFRAME, MPCConfig(), DT))
    return Autopilot(
        AutopilotConfig(**config),  # type: ignore[arg-type]
        CarEstimator(EstimatorConfig(), DT),
        ModelPredictor(),
        controller,
        AIRFRAME,
        DT,
    )


def measured(t: float) -> StateMeasurement:
    return StateMeasurement(t, np.array([0.0, 0.0, 1.0]), np.zeros(3), np.zeros(3), np.zeros(3))


def test_a_lost_car_is_searched_for_by_climbing_and_found_again() -> None:
    """No frame for ``lost_after_s``: the reference climbs at ``search_rate_mps`` to ``search_climb_m`` above the
    tracking height, along the prediction, and the view is no longer asked for; from the next frame on it comes
    back down at that rate."""
    ap = autopilot(lost_after_s=0.5, search_climb_m=0.6, search_rate_mps=0.5)
    car = np.zeros(4)
    heights, looks, lost = [], [], []
    for k in range(230):
        t = k * DT
        frame = CameraFrame(t, car) if (k % 5 == 0 and (t < 1.0 or t >= 3.0)) else None
        _, log = ap.step(Observation(t, measured(t), frame))
        assert log.reference is not None
        heights.append(float(log.reference.positions[0, 2]))
        looks.append(log.reference.look_at is not None)
        lost.append(ap.searching)
    h = np.array(heights)
    t = np.arange(230) * DT
    np.testing.assert_allclose(h[t < 1.4], 1.0, atol=0.02)  # the last frame at 0.9 s: lost from 1.4 s on
    assert not any(lost[k] for k in range(70)) and all(lost[k] for k in range(72, 150))
    np.testing.assert_allclose(
        h[(t > 1.5) & (t < 2.5)] - 1.0, np.clip(0.5 * (t[(t > 1.5) & (t < 2.5)] - 1.4), 0, 0.6), atol=0.02
    )
    np.testing.assert_allclose(h[(t > 2.7) & (t < 3.0)], 1.6, atol=0.02)
    assert h[-1] == pytest.approx(1.0, abs=0.02) and h[160] < 1.6  # found at 3 s: down again by 4.2 s
    assert all(looks[k] for k in range(46, 62)) and not any(looks[k] for k in range(64, 150)) and looks[150]


def sensed(distance: float) -> SensedTruth:
    quad = QuadTruth(np.array([0.0, 0.0, distance]), np.zeros(3), np.array([1.0, 0, 0, 0]), np.zeros(3), np.zeros(3))
    return SensedTruth(
        0.0, quad, lambda: (np.zeros(3), 0.0), lambda: (np.array([0.0, 0.0, distance]), np.diag([1.0, -1.0, -1.0]))
    )


def test_the_shims_frames_carry_the_calibrated_noise_that_grows_with_range() -> None:
    """A shim frame's covariance is ``noise`` plus (b r^2)^2 at its range r, and its draws have that spread;
    ``range_noise: [0, 0, 0]`` is the paper's constant R."""
    rates = Rates(500, 50, 10)
    for distance in (0.7, 3.0):
        camera = Camera(CameraConfig(), rates, np.random.default_rng(0))
        errors = []
        for _ in range(2000):
            camera.sample(sensed(distance))
            m = camera.read(math.inf)
            assert m is not None and m.covariance is not None
            errors.append(m.z - [0.0, 0.0, 0.0, 0.0])
        expected = frame_variance(1e-4, (1.3e-3, 0.9e-3, 1.0e-3), distance)
        np.testing.assert_allclose(np.diag(m.covariance), expected)
        np.testing.assert_allclose(np.var(errors, axis=0), expected, rtol=0.1)
    assert frame_variance(1e-4, (1.3e-3, 0.9e-3, 1.0e-3), 3.0)[0] > 2.0 * 1e-4
    paper = Camera(CameraConfig(range_noise=(0.0, 0.0, 0.0)), rates, np.random.default_rng(0))
    paper.sample(sensed(3.0))
    m = paper.read(math.inf)
    assert m is not None and m.covariance is not None
    np.testing.assert_array_equal(m.covariance, np.eye(4) * 1e-4)


def test_a_car_under_a_bridge_is_lost_once_and_reacquired() -> None:
    """The vision suite's bridge: the rendered camera loses the car under the deck; the metrics count one loss,
    reacquired after about the 1.5 s it was hidden, and the car stayed inside the picture's geometry."""
    scenario = load_scenario(SCENARIOS / "vision" / "bridge.yaml", ["duration_s=10"])
    trace, outcome = build(scenario).run()
    m = scenario_metrics(scenario, trace, outcome, scenario.label, scenario.seed).to_dict()
    assert m["status"] == "ok"
    assert m["tracking"]["losses"] == 1 and not m["tracking"]["lost_at_end"]
    assert 1.4 <= m["tracking"]["reacquire_s"] <= 2.5
    assert m["camera"]["in_view_fraction"] >= 0.99
