"""A body-frame frame carries its own measurement covariance: the quad's attitude error acts over the range to the
car, so a far frame is noisier than the fixed noise made for the tracking offset's range, and the estimator gates
and updates each frame with its own."""

from __future__ import annotations

import numpy as np
import pytest

from quadtrack.contracts import CameraFrame
from quadtrack.estimation.estimator import EstimatorConfig, QuadtrackEstimator
from quadtrack.geometry import FloatArray
from quadtrack.loop.build import build
from quadtrack.paths import SCENARIOS
from quadtrack.scenario import load_scenario

REAL = SCENARIOS / "real" / "straight_1.25.yaml"
CAMERA, POSITION_SD, ATTITUDE_SD = 1.0e-4, 0.005, 0.01  # the realistic preset's
FIXED = CAMERA + POSITION_SD**2 + (1.0 * ATTITUDE_SD) ** 2  # estimator_config's: made for a 1 m offset
DT, FRAME_DT, SPEED = 0.02, 0.04, 10.0


def _far_noise(lever: FloatArray) -> FloatArray:
    """A frame's covariance at ``lever`` (quad to car): the attitude error across the line of sight."""
    r = np.eye(4) * CAMERA
    r[0:3, 0:3] += np.eye(3) * POSITION_SD**2
    r[0:3, 0:3] += ATTITUDE_SD**2 * (float(lever @ lever) * np.eye(3) - np.outer(lever, lever))
    r[3, 3] += ATTITUDE_SD**2
    return r


def _tracked(kind: str) -> tuple[QuadtrackEstimator, float]:
    """An estimator that has followed a car driving straight along x for 4 s on frames of the fixed noise."""
    est = QuadtrackEstimator(EstimatorConfig(kind=kind, measurement_noise=FIXED), DT)  # type: ignore[arg-type]
    rng = np.random.default_rng(0)
    t = 0.0
    for _ in range(100):
        z = np.array([SPEED * t, 0.0, 0.0, 0.0]) + rng.normal(0.0, np.sqrt(FIXED), 4)
        est.step(t, z, t)
        t += FRAME_DT
    return est, t


@pytest.mark.parametrize("kind", ["paper", "ctra", "imm"])
def test_a_far_frame_is_gated_with_its_own_range_dependent_noise(kind: str) -> None:
    """The quad 12 m behind the car: a frame off by 2 sd of the attitude error across the line of sight (a
    rotation of 0.02 rad, 24 cm) is consistent with its own covariance and accepted; with the fixed noise the
    gate refuses it."""
    lever = np.array([12.0, 0.0, -1.0])  # quad to car, world frame: the quad 12 m behind it and 1 m above
    across = np.array([0.0, 1.0, 0.0])  # perpendicular to the line of sight
    r = _far_noise(lever)
    sd_across = float(np.sqrt(across @ r[0:3, 0:3] @ across))
    assert sd_across == pytest.approx(np.hypot(12.0, 1.0) * ATTITUDE_SD, rel=0.05)
    for noise, expected in ((r, "accepted"), (None, "rejected")):
        est, t = _tracked(kind)
        z = np.array([SPEED * t, 0.0, 0.0, 0.0])
        z[0:3] += 2.0 * sd_across * across
        step = est.step(t, z, t, noise=noise)
        assert step.frame == expected, (kind, noise is None, est.stats.last_mahalanobis2)
        if expected == "accepted":  # a noisy frame moves the estimate a little, not onto itself
            assert step.estimate is not None
            assert abs(float(step.estimate.position[1])) < 0.5 * abs(float(z[1]))


def test_a_frame_with_the_configured_noise_is_the_same_as_none() -> None:
    """Handing the configured R as a frame's noise changes nothing (world frames go without one)."""
    a, t = _tracked("imm")
    b, _ = _tracked("imm")
    z = np.array([SPEED * t, 0.05, 0.0, 0.01])
    sa = a.step(t, z, t)
    sb = b.step(t, z, t, noise=np.eye(4) * FIXED)
    assert sa.frame == sb.frame == "accepted"
    assert sa.estimate is not None and sb.estimate is not None
    np.testing.assert_array_equal(sa.estimate.x, sb.estimate.x)
    np.testing.assert_array_equal(sa.estimate.P, sb.estimate.P)
    with pytest.raises(ValueError, match="4, 4"):
        a.step(t + FRAME_DT, z, t + FRAME_DT, noise=np.ones(4))


def test_the_autopilot_gives_a_body_frame_frame_its_range_dependent_noise() -> None:
    """The autopilot, told its own state estimate's noise by the scenario, gives a body-frame frame the
    covariance of its range: the camera's and its own position noise on every axis, the attitude error over the
    range across the line of sight (none along it); a world frame goes without one."""
    parts = build(load_scenario(REAL, ["duration_s=1"]))
    config = parts.autopilot.config
    assert (config.camera_noise, config.own_position_sd_m, config.own_attitude_sd_rad) == (
        CAMERA,
        POSITION_SD,
        ATTITUDE_SD,
    )
    x = np.zeros(12)
    x[2] = 1.5
    parts.autopilot._states.append((0.0, x))
    camera_z = np.array([0.0, -2.0, -12.0, 0.3])  # 12 m ahead along the camera's axis (it looks along -z)
    z, r = parts.autopilot._in_world(CameraFrame(0.0, camera_z, "body"))
    assert r is not None
    lever = z[0:3] - x[0:3]
    assert float(np.linalg.norm(lever)) == pytest.approx(float(np.linalg.norm(camera_z[0:3])), abs=0.06)
    np.testing.assert_allclose(r, _far_noise(lever), rtol=1e-12, atol=1e-15)
    along = lever / np.linalg.norm(lever)
    assert float(along @ r[0:3, 0:3] @ along) == pytest.approx(CAMERA + POSITION_SD**2)
    world_z, world_r = parts.autopilot._in_world(CameraFrame(0.0, camera_z, "world"))
    assert world_r is None and world_z is camera_z
    ideal = build(load_scenario(REAL, ["duration_s=1", "camera.frame=world"])).autopilot
    assert ideal.config.own_attitude_sd_rad == ATTITUDE_SD  # told, but world frames never use it
