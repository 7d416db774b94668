"""The car drives on flat ground (issue 21, item 5): eq. 3's process noise drives x, y, yaw and v, never z, so
the truth's height stays 0; the estimator has no process noise on z either, so its height is the frames'
average, its error the camera's noise over the square root of the frames it has averaged."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadtrack.components.unicycle import CAR_DIM, RandomDriver, UnicycleCar
from quadtrack.estimation.estimator import EstimatorConfig
from quadtrack.estimation.motion_models import YAW, ManeuverNoise, Z, process_noise
from quadtrack.loop.build import build
from quadtrack.paths import SCENARIOS
from quadtrack.scenario import load_scenario
from tests.synthetic import CONTROL_DT, CONTROL_PER_CAMERA, circle, run


@pytest.mark.slow
def test_the_truths_height_stays_zero_on_a_long_noisy_drive() -> None:
    """A random drive of 10 min at a process noise 100 times the default: x, y, yaw and v take its noise, z
    never leaves 0 (at every control period)."""
    driver = RandomDriver(max_speed_mps=10.0)
    rng = np.random.default_rng(3)
    car = UnicycleCar(np.zeros(CAR_DIM), driver.draw(600.0, 0.02, rng), 1e-4, 0.002, 10, rng, driver.limits())
    heights, yaws = [], []
    for _ in range(30_000):
        car.advance(10)
        heights.append(car.state[2])
        yaws.append(car.state[YAW])
    assert np.all(np.array(heights) == 0.0)
    assert car.speed > 0.0 and np.ptp(yaws) > 1.0  # it drove and turned


def test_the_plants_car_stays_on_the_ground() -> None:
    """The plant's truth in the realistic world with a large process noise: the car's height is 0 throughout."""
    scenario = load_scenario(SCENARIOS / "real" / "circle_2.yaml", ["car.process_noise=1e-4", "duration_s=5"])
    plant = build(scenario).plant
    for _ in range(200):
        plant.advance()
        assert plant.car.position[2] == 0.0


def test_process_noise_leaves_the_cars_height_alone() -> None:
    """Q: q on x, y, yaw, v; the frame's drift on x, y, z; nothing else on z."""
    q = process_noise(7, 1e-6, ManeuverNoise(0.1, 0.2, 0.3, 0.4), 0.02)
    assert q[Z, Z] == 0.0 and q[0, 0] == q[1, 1] == 1e-6
    drifting = process_noise(5, 1e-6, ManeuverNoise(), 0.02, frame_drift=1e-5)
    np.testing.assert_allclose(np.diag(drifting), [1.1e-5, 1.1e-5, 1e-5, 1e-6, 1e-6])


@pytest.mark.slow
@pytest.mark.parametrize(("kind", "seeds"), [("paper", 8), ("imm", 3)])
def test_the_estimated_height_is_the_frames_average(kind: str, seeds: int) -> None:
    """A 2 m/s circle seen at 10 Hz with 1 cm of camera noise: after k frames the estimator's height variance is
    r / k (as the mean of k frames), and its error, divided by sqrt(r / k), has unit RMS over seeds and time
    (with a random walk on z, as before, the variance stalled near sqrt(q r) per frame, ten times r / k here)."""
    r = 1e-4
    normalized, ratios = [], []
    for seed in range(seeds):
        start, program = circle()
        result = run(start, program, EstimatorConfig(kind=kind), seconds=30.0, seed=seed, r=r)
        for k, e in enumerate(result.estimates):
            if e is None or k * CONTROL_DT < 5.0:
                continue
            frames = k // CONTROL_PER_CAMERA + 1
            assert result.truth[k, 2] == 0.0
            normalized.append(e.position[2] / math.sqrt(r / frames))
            ratios.append(e.P[Z, Z] / (r / frames))
    np.testing.assert_allclose(ratios, 1.0, rtol=0.02)
    assert 0.6 < math.sqrt(np.mean(np.square(normalized))) < 1.4
