import math

import numpy as np
import pytest

from quadtrack.components.unicycle import CAR_DIM, CarProgram, ProgramSegment, RandomDriver, UnicycleCar


def drive(car: UnicycleCar, seconds: float, dt: float) -> None:
    for _ in range(round(seconds / dt)):
        car.advance()


def test_straight_line_matches_closed_form(rng: np.random.Generator) -> None:
    car = UnicycleCar(np.array([1.0, 2.0, 0.0, 0.3, 1.25]), CarProgram(), 0.0, 0.002, 10, rng)
    drive(car, 4.0, 0.002)
    expected = np.array([1.0 + 5.0 * math.cos(0.3), 2.0 + 5.0 * math.sin(0.3), 0.0])
    np.testing.assert_allclose(car.position, expected, atol=1e-9)
    np.testing.assert_allclose(car.velocity, [1.25 * math.cos(0.3), 1.25 * math.sin(0.3), 0], atol=1e-12)


def test_circle_matches_closed_form(rng: np.random.Generator) -> None:
    omega, v = 0.5, 2.0  # radius 4 m
    program = CarProgram((ProgramSegment(100.0, omega, 0.0),))
    car = UnicycleCar(np.array([0.0, 0.0, 0.0, 0.0, v]), program, 0.0, 0.002, 10, rng)
    drive(car, 7.0, 0.002)
    radius = v / omega
    expected = np.array([radius * math.sin(omega * 7.0), radius * (1 - math.cos(omega * 7.0)), 0.0])
    np.testing.assert_allclose(car.position, expected, atol=1e-9)
    assert car.yaw == pytest.approx(math.remainder(omega * 7.0, 2 * math.pi))


def test_acceleration_and_stop(rng: np.random.Generator) -> None:
    program = CarProgram((ProgramSegment(2.0, 0.0, 1.5), ProgramSegment(10.0, 0.0, -1.0)))
    car = UnicycleCar(np.zeros(CAR_DIM), program, 0.0, 0.002, 10, rng)
    drive(car, 2.0, 0.002)
    assert car.speed == pytest.approx(3.0)
    assert car.position[0] == pytest.approx(0.5 * 1.5 * 4.0, abs=1e-9)
    drive(car, 6.0, 0.002)  # decelerates to zero after 3 s and stays stopped, never reverses
    assert car.speed == 0.0
    assert car.position[0] == pytest.approx(3.0 + 4.5, abs=1e-6)


def test_process_noise_increments_match_q() -> None:
    """Per control period (10 physics steps) the increment minus the deterministic motion has covariance q I on
    yaw and v; z never moves (flat ground)."""
    q, n = 1e-4, 10
    rng = np.random.default_rng(7)
    car = UnicycleCar(np.array([0, 0, 0, 0, 5.0]), CarProgram(), q, 0.002, n, rng)
    samples = []
    for _ in range(4000):
        before = car.state
        for _ in range(n):
            car.advance()
        samples.append(car.state - before)
    inc = np.array(samples)
    assert np.all(inc[:, 2] == 0.0)  # z: no process noise on flat ground
    cov = np.cov(inc[:, 3:].T)  # yaw, v have no deterministic motion, only the injected noise
    # sample variance of N=4000 draws: relative std sqrt(2/N) ~ 2.2 %; 5 sigma bound
    np.testing.assert_allclose(np.diag(cov), q, rtol=5 * math.sqrt(2 / 4000))
    assert np.max(np.abs(cov - np.diag(np.diag(cov)))) < 5 * q / math.sqrt(4000)


def test_program_rejects_backwards_segments() -> None:
    with pytest.raises(ValueError):
        CarProgram((ProgramSegment(5.0, 0, 0), ProgramSegment(3.0, 0, 0)))
    program = CarProgram((ProgramSegment(1.0, 0.1, 0.0), ProgramSegment(2.0, 0.0, 0.5)))
    assert program.inputs_at(0.5) == (0.1, 0.0)
    assert program.inputs_at(1.5) == (0.0, 0.5)
    assert program.inputs_at(3.0) == (0.0, 0.0)


def test_random_driver_inputs_are_the_gauss_markov_process_of_its_draws() -> None:
    """u0 from the stationary distribution, then u <- a u + sd sqrt(1 - a^2) n, two standard normals a step."""
    driver = RandomDriver(yaw_rate_sd_dps=20.0, accel_sd_mps2=1.5, correlation_s=1.5)
    program = driver.draw(3.0, 0.02, np.random.default_rng(4))
    n = np.random.default_rng(4).standard_normal((len(program.segments), 2))
    sd, a = np.array([math.radians(20.0), 1.5]), math.exp(-0.02 / 1.5)
    u = sd * n[0]
    for k, segment in enumerate(program.segments):
        if k:
            u = a * u + sd * math.sqrt(1.0 - a * a) * n[k]
        assert (segment.yaw_rate_rps, segment.accel_mps2) == (u[0], u[1])
        assert segment.until_s == pytest.approx(0.02 * (k + 1))
