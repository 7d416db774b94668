"""Keeping the car in view (issue 24): the MPC's view family, the autopilot's recovery of a lost car, the shim's
calibrated noise and the metrics of view and losses."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from test_autopilot import AIRFRAME  # the MJCF airframe's numbers, written out (no MuJoCo)

from quadtrack.builtins import view_geometry
from quadtrack.components.shim import Camera, CameraConfig, frame_variance
from quadtrack.contracts import (
    CameraFrame,
    Mounting,
    Observation,
    QuadTruth,
    Reference,
    SensedTruth,
    StateMeasurement,
)
from quadtrack.control.autopilot import AutopilotConfig, QuadtrackAutopilot
from quadtrack.control.linear_model import PITCH, POS, ROLL, STATE_DIM, VEL, YAW
from quadtrack.control.lmpc import LMPCController
from quadtrack.control.mpc import LinearMPC, MPCConfig
from quadtrack.estimation.estimator import EstimatorConfig, QuadtrackEstimator
from quadtrack.estimation.predictor import ModelPredictor
from quadtrack.geometry import quat_to_matrix, rpy_to_quat
from quadtrack.loop.build import build
from quadtrack.loop.metrics import scenario_metrics
from quadtrack.paths import SCENARIOS
from quadtrack.scenario import load_scenario
from quadtrack.world.plant import Picture
from quadtrack.world.timing import Rates

DT = 0.02
DOWN = ((0.0, 1.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 0.0, 1.0))  # assets/quadrotor.xml's quad_down: camera to body
MOUNT = Mounting((0.0, 0.0, -0.05), DOWN, 0.1, 0.25)  # the default picture (106 x 90 deg) and fiducial


@pytest.mark.slow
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


def braking_run(view: bool, **config: object) -> float:
    """The MPC on its own model: the quad at 3 m/s over a car that brakes at 4 m/s^2 to a stop; the largest
    linear view excess over the run (m, > 0: the car out of the picture)."""
    config = MPCConfig(**config)  # type: ignore[arg-type]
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


@pytest.mark.slow
@pytest.mark.parametrize("config", [{"speed_limit_mps": 100.0}, {"position_weight": (500.0, 400.0, 500.0)}])
def test_the_view_family_holds_when_each_heading_makes_the_matrices_again(config: dict[str, object]) -> None:
    """With a speed limit or unequal x and y weights a new heading is not only turned axes: the matrices, and the
    view's rows with them, are made again at it. The braking car stays in the picture the same way."""
    assert braking_run(view=True, **config) < 0.03
    assert braking_run(view=False, **config) > 0.08


def test_the_view_is_let_go_once_the_car_is_at_the_pictures_edge() -> None:
    """The family lets go of a car the rows read more than ``release_m`` outside the picture (a level quad 1 m
    above the car: the fiducial's centre 0.6 m ahead, at the real picture's edge) and holds one 0.35 m ahead."""
    view = view_geometry(MOUNT, 1.0)
    x = np.zeros(STATE_DIM)
    x[POS] = (0.0, 0.0, 1.0)
    assert (
        view.outside(x, 0.0, np.array([0.6, 0.0, 0.0])) > view.release_m > view.outside(x, 0.0, np.array([0.35, 0, 0]))
    )
    on = LinearMPC(AIRFRAME, dataclasses.replace(MPCConfig(), view=view), DT)
    off = LinearMPC(AIRFRAME, MPCConfig(), DT)
    ref = Reference(
        np.tile([0.6, 0.0, 1.0], (on.P, 1)),
        np.zeros((on.P, 3)),
        np.zeros(on.P),
        np.full(on.P, 0.3),
        np.tile([0.6, 0.0, 0.0], (on.P, 1)),
    )
    np.testing.assert_allclose(on.solve(x, ref).wrench, off.solve(x, ref).wrench, atol=1e-3)
    near = dataclasses.replace(ref, look_at=np.tile([0.35, 0.0, 0.0], (on.P, 1)))
    assert not np.allclose(on.solve(x, near).wrench, off.solve(x, near).wrench, atol=1e-3)


@pytest.mark.slow
def test_keep_in_view_is_on_by_default_for_a_rendered_camera_only() -> None:
    def view_of(*overrides: str) -> object:
        controller = build(load_scenario(SCENARIOS / "paper" / "straight_1.25.yaml", list(overrides))).autopilot
        return controller.controller.mpc.config.view  # type: ignore[attr-defined]

    assert view_of() is None
    assert view_of("camera.kind=rendered") is not None
    assert view_of("mpc.keep_in_view=true") is not None
    assert view_of("camera.kind=rendered", "mpc.keep_in_view=false") is None


def test_a_view_hold_or_search_shorter_than_the_camera_period_is_refused() -> None:
    from quadtrack.errors import ConfigError

    paper = SCENARIOS / "paper" / "straight_1.25.yaml"
    with pytest.raises(ConfigError, match=r"quad.view_hold_s \(0.35 s\) must be at least the camera's period"):
        load_scenario(paper, ["rates_hz.camera=2"])
    with pytest.raises(ConfigError, match=r"quad.lost_after_s"):
        load_scenario(paper, ["quad.lost_after_s=0.15"])


def test_the_view_family_is_off_without_a_point_to_keep_in_view() -> None:
    """Without ``look_at`` the family bounds nothing: the same solve as with the family off."""
    on = LinearMPC(AIRFRAME, dataclasses.replace(MPCConfig(), view=view_geometry(MOUNT, 1.0)), DT)
    off = LinearMPC(AIRFRAME, MPCConfig(), DT)
    x = np.zeros(STATE_DIM)
    x[POS] = (0.3, -0.2, 1.2)
    ref = Reference(np.tile([1.0, 0.5, 1.0], (on.P, 1)), np.zeros((on.P, 3)), np.zeros(on.P), np.full(on.P, 0.3))
    np.testing.assert_allclose(on.solve(x, ref).wrench, off.solve(x, ref).wrench, atol=1e-3)


def autopilot(**config: object) -> QuadtrackAutopilot:
    controller = LMPCController(LinearMPC(AIRFRAME, MPCConfig(), DT))
    return QuadtrackAutopilot(
        AutopilotConfig(**config),  # type: ignore[arg-type]
        QuadtrackEstimator(EstimatorConfig(), DT),
        ModelPredictor(),
        controller,
        AIRFRAME,
        DT,
    )


def measured(t: float) -> StateMeasurement:
    return StateMeasurement(t, np.array([0.0, 0.0, 1.0]), np.zeros(3), np.zeros(3), np.zeros(3))


@pytest.mark.slow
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


@pytest.mark.slow
def test_a_car_under_a_bridge_is_lost_once_and_reacquired() -> None:
    """The vision suite's bridge: the rendered camera loses the car under the deck; the metrics count one loss,
    reacquired after about the 1.5 s it was hidden, and the car stayed inside the picture's geometry."""
    scenario = load_scenario(SCENARIOS / "vision" / "bridge.yaml", ["duration_s=10"])
    trace, outcome = build(scenario).run()
    m = scenario_metrics(scenario, trace, outcome, scenario.label, scenario.seed).to_dict()
    assert m["status"] == "ok"
    assert m["tracking"]["losses"] == 1 and not m["tracking"]["lost_at_end"]
    assert 1.4 <= m["tracking"]["reacquire_s"] <= 2.2
    assert m["camera"]["in_view_fraction"] >= 0.99


def test_a_body_frames_covariance_is_turned_into_the_worlds_axes() -> None:
    """The camera's covariance of a body frame (its own axes) reaches the estimator in the world's: R C R^T with R
    the camera's orientation in the world, at the frame's capture time."""
    ap = autopilot()
    yaw = 0.6
    state = StateMeasurement(0.0, np.array([0.0, 0.0, 1.0]), np.zeros(3), np.array([0.0, 0.0, yaw]), np.zeros(3))
    ap.step(Observation(0.0, state, None))
    own = np.diag([1.0, 4.0, 9.0, 16.0]) * 1e-4
    _, r = ap._in_world(CameraFrame(0.0, np.array([0.1, 0.2, -0.7, 0.0]), "body", own))
    assert r is not None
    turn = quat_to_matrix(rpy_to_quat(0.0, 0.0, yaw)) @ np.array(DOWN)
    np.testing.assert_allclose(r[0:3, 0:3], turn @ own[0:3, 0:3] @ turn.T, atol=1e-15)
    assert r[3, 3] == own[3, 3] and not np.allclose(r[0:3, 0:3], own[0:3, 0:3])


class _Frames:
    """A trace's frames and clock, for the loss metrics."""

    def __init__(self, taken: list[float], end: float) -> None:
        self.meas_t = taken
        self._t = np.arange(0.0, end + 1e-9, DT)

    def view(self, name: str) -> np.ndarray:
        assert name == "t"
        return self._t


def test_losses_are_gaps_of_more_than_a_second_between_frames() -> None:
    from quadtrack.loop.metrics import losses

    every = [round(0.1 * k, 3) for k in range(11)]  # 0 .. 1 s
    steady = _Frames(every + [round(1.0 + 0.1 * k, 3) for k in range(1, 40)], 4.9)
    assert losses(steady, 246, 1.0) == {"losses": 0, "reacquire_s": None, "lost_at_end": False}
    gap = _Frames([*every, 2.0, 2.1, 3.6, 3.7], 3.7)  # exactly 1 s: not lost; 1.5 s: lost, reacquired
    assert losses(gap, 186, 1.0) == {"losses": 1, "reacquire_s": pytest.approx(1.5), "lost_at_end": False}
    end = _Frames(every, 3.0)  # the last frame 2 s before the end
    assert losses(end, 151, 1.0) == {"losses": 1, "reacquire_s": None, "lost_at_end": True}
