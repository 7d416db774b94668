import math

import numpy as np
import pytest

from quadtrack.components.shim import Camera, CameraConfig
from quadtrack.world.scene import World
from quadtrack.world.timing import Rates


def run_camera(world: World, config: CameraConfig, steps: int, every: int = 5, seed: int = 3):
    """The camera as the plant drives it (a Sensor): sampled from the world's truth at the instants it names,
    read at every control step of 20 ms."""
    rates = Rates(500, 50, 50 // every)
    cam = Camera(config, rates, np.random.default_rng(seed))
    out = []
    for k in range(steps):
        t = k * rates.control_dt
        if cam.next_sample_s <= t + 1e-9:
            cam.sample(world.sensed(t))
        m = cam.read(t)
        if m is not None:
            out.append((k, m))
    return cam, out


def test_delivers_at_exactly_the_camera_rate(world: World) -> None:
    _, out = run_camera(world, CameraConfig(noise=1e-4), 100)
    assert [k for k, _ in out] == list(range(0, 100, 5))
    assert all(m.t_capture == m.t_delivered == pytest.approx(k * 0.02) for k, m in out)


def test_noise_covariance_matches_r(world: World) -> None:
    world.set_car_pose(np.array([1.0, -2.0, 0.0]), 0.5)
    r = 4e-4
    _, out = run_camera(world, CameraConfig(noise=r, range_noise=(0.0, 0.0, 0.0)), 5 * 5000)  # the paper's R
    z = np.array([m.z for _, m in out])
    err = z - np.array([1.0, -2.0, 0.0, 0.5])
    np.testing.assert_allclose(err.mean(axis=0), 0.0, atol=5 * math.sqrt(r / len(z)))
    np.testing.assert_allclose(np.var(err, axis=0), r, rtol=5 * math.sqrt(2 / len(z)))


def test_yaw_wraps(world: World) -> None:
    world.set_car_pose(np.zeros(3), math.pi - 1e-3)
    _, out = run_camera(world, CameraConfig(noise=1e-2), 5 * 400)
    yaws = np.array([m.z[3] for _, m in out])
    assert np.all(yaws <= math.pi) and np.all(yaws > -math.pi)
    assert np.any(yaws < 0) and np.any(yaws > 0)  # noise pushes some across +pi, which wrap to near -pi


def test_dropout(world: World) -> None:
    cam, out = run_camera(world, CameraConfig(dropout_prob=0.3), 5 * 2000)
    assert cam.stats.frames == 2000
    assert cam.stats.dropped + len(out) == 2000
    assert cam.stats.dropped / 2000 == pytest.approx(0.3, abs=0.05)


def test_field_of_view(world: World) -> None:
    # quad hovers at (0, 0, 1) looking down; 30 deg half-angle sees ~0.577 m around the point below it
    world.set_car_pose(np.array([0.3, 0.0, 0.0]), 0.0)
    _, seen = run_camera(world, CameraConfig(fov_half_angle_deg=30.0), 50)
    assert len(seen) == 10
    world.set_car_pose(np.array([1.5, 0.0, 0.0]), 0.0)
    cam, unseen = run_camera(world, CameraConfig(fov_half_angle_deg=30.0), 50)
    assert unseen == [] and cam.stats.out_of_view == 10


def test_latency_stamps_capture_time(world: World) -> None:
    _, out = run_camera(world, CameraConfig(latency_s=0.1), 100)
    assert [k for k, _ in out] == list(range(5, 100, 5))
    for k, m in out:
        assert m.t_capture == pytest.approx((k - 5) * 0.02)
        assert m.t_delivered == pytest.approx(m.t_capture + 0.1)


def test_outliers_are_injected(world: World) -> None:
    cam, out = run_camera(world, CameraConfig(noise=1e-6, outlier_prob=0.5, outlier_m=1.0), 5 * 200)
    flagged = [m for _, m in out if m.outlier]
    assert cam.stats.outliers_injected == len(flagged) > 50
    assert all(np.hypot(*m.z[:2]) == pytest.approx(1.0, abs=0.01) for m in flagged)


def test_same_seed_same_measurements(world: World) -> None:
    _, a = run_camera(world, CameraConfig(dropout_prob=0.2), 200, seed=9)
    _, b = run_camera(world, CameraConfig(dropout_prob=0.2), 200, seed=9)
    assert [m.z.tolist() for _, m in a] == [m.z.tolist() for _, m in b]
