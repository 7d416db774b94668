"""The autopilot on its own: synthetic observations in, thrusts and step logs out, no MuJoCo and no truth."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadtrack.contracts import Airframe, CameraFrame, Observation, StateMeasurement
from quadtrack.control.allocation import Allocator
from quadtrack.control.autopilot import AutopilotConfig, QuadtrackAutopilot
from quadtrack.control.lmpc import LMPCController
from quadtrack.control.mpc import LinearMPC, MPCConfig
from quadtrack.estimation.estimator import EstimatorConfig, QuadtrackEstimator
from quadtrack.estimation.predictor import ModelPredictor

DT = 0.02
# the MJCF airframe's numbers (assets/README.md), written out so that this test needs no MuJoCo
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


P = MPCConfig().horizon
ALLOCATOR = Allocator(AIRFRAME)


def autopilot(**config) -> QuadtrackAutopilot:
    controller = LMPCController(LinearMPC(AIRFRAME, MPCConfig(), DT))
    return QuadtrackAutopilot(
        AutopilotConfig(**config), QuadtrackEstimator(EstimatorConfig(), DT), ModelPredictor(), controller, AIRFRAME, DT
    )


def state(t: float, position=(0.0, 0.0, 1.5), yaw: float = 0.3) -> StateMeasurement:
    return StateMeasurement(t, np.array(position, dtype=float), np.zeros(3), np.array([0.0, 0.0, yaw]), np.zeros(3))


def test_holds_its_first_position_and_heading_until_the_car_is_seen() -> None:
    ap = autopilot()
    for k in range(5):
        command, log = ap.step(Observation(k * DT, state(k * DT), None))
        thrusts = ALLOCATOR.command_thrusts(command)
        assert log.estimate is None and log.frame is None and log.predicted_car is None
        assert log.reference is not None
        np.testing.assert_allclose(log.reference.positions, np.tile([0.0, 0.0, 1.5], (P, 1)))
        np.testing.assert_allclose(log.reference.yaw, 0.3)
        assert np.all(log.reference.floor_m == -np.inf)
        np.testing.assert_allclose(thrusts, AIRFRAME.weight_n / 4, atol=1e-3)  # at the hold point: hover


def test_tracks_the_predicted_car_path_plus_the_offset_above_the_floor() -> None:
    ap = autopilot(offset_m=(0.5, -0.2, 1.0), floor_margin_m=0.3, car_roof_m=0.25)
    car = np.array([2.0, 1.0, 0.0, 1.0])  # x, y, z, heading
    _, log = ap.step(Observation(0.0, state(0.0), CameraFrame(0.0, car)))
    assert log.frame == "initialized" and log.estimate is not None and log.predicted_car is not None
    assert log.reference is not None
    np.testing.assert_allclose(log.reference.positions, log.predicted_car + np.array([0.5, -0.2, 1.0]))
    np.testing.assert_allclose(log.reference.floor_m, log.predicted_car[:, 2] + 0.55)
    np.testing.assert_allclose(log.reference.yaw, 1.0, atol=1e-9)  # follows the car's heading
    np.testing.assert_allclose(log.predicted_car[:, :2], np.tile(car[:2], (P, 1)), atol=1e-9)  # speed 0


@pytest.mark.parametrize("mode", ["follow", "hold"])
def test_heading_follows_the_car_or_holds_the_start(mode: str) -> None:
    ap = autopilot(yaw=mode)
    ap.step(Observation(0.0, state(0.0, yaw=0.3), None))
    _, log = ap.step(Observation(DT, state(DT, yaw=0.3), CameraFrame(DT, np.array([1.0, 0.0, 0.0, -2.0]))))
    expected = -2.0 if mode == "follow" else 0.3
    assert log.reference is not None
    np.testing.assert_allclose(log.reference.yaw, expected, atol=1e-9)
    assert log.report.solved


def test_a_rejected_frame_is_reported_in_the_log() -> None:
    ap = autopilot()
    frames = [np.array([0.01 * k, 0.0, 0.0, 0.0]) for k in range(4)]
    outcomes = []
    for k, z in enumerate(frames):
        _, log = ap.step(Observation(k * DT, state(k * DT), CameraFrame(k * DT, z)))
        outcomes.append(log.frame)
    _, log = ap.step(Observation(4 * DT, state(4 * DT), CameraFrame(4 * DT, np.array([5.0, 5.0, 0.0, 0.0]))))
    assert outcomes == ["initialized", "accepted", "accepted", "accepted"] and log.frame == "rejected"


def test_climbs_to_the_offset_above_a_parked_car_on_its_own_model() -> None:
    """Closed loop on the MPC's own linear model (the autopilot's view of physics): from 1 m beside and below
    the target, it ends within a centimetre of it."""
    ap = autopilot()
    mpc = LinearMPC(AIRFRAME, MPCConfig(), DT)  # its model, the physics here
    x = np.zeros(12)
    x[0:3] = (-1.0, 0.5, 1.5)
    car = np.array([0.0, 0.0, 0.0, 0.0])
    for k in range(250):
        t = k * DT
        obs = Observation(t, StateMeasurement(t, x[0:3].copy(), x[3:6].copy(), x[6:9].copy(), x[9:12].copy()), None)
        if k % 5 == 0:
            obs = Observation(t, obs.state, CameraFrame(t, car))
        command, _ = ap.step(obs)
        wrench = ALLOCATOR.thrusts_to_wrench(ALLOCATOR.command_thrusts(command))
        x = mpc.model.a @ mpc.model.deviation(x) + mpc.model.b @ (wrench - mpc.allocator.hover_wrench)
        x[8] += mpc.model.yaw  # the model at heading 0: the car, and so the quad, keeps heading 0
    assert np.linalg.norm(x[0:3] - [0.0, 0.0, 1.0]) < 0.01
    assert math.isfinite(float(x.sum()))
