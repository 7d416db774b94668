"""Maneuvering cars: the random driver, the known-inputs predictor, and an estimator that keeps real frames."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadtrack.components.unicycle import CarConfig, CarProgram, ProgramSegment, RandomDriver, UnicycleCar
from quadtrack.contracts import CarEstimate, CarLimits
from quadtrack.errors import ConfigError
from quadtrack.estimation.estimator import EstimatorConfig
from quadtrack.estimation.predictor import KnownInputsPredictor
from quadtrack.scenario import validate
from tests import synthetic as syn

DT = 0.02


@pytest.mark.slow
def test_random_driver_draws_ornstein_uhlenbeck_inputs() -> None:
    """Stationary standard deviations and the correlation time as configured (long drive, 5 sigma bounds)."""
    driver = RandomDriver(yaw_rate_sd_dps=15.0, accel_sd_mps2=1.0, correlation_s=2.0)
    program = driver.draw(4000.0, DT, np.random.default_rng(0))
    u = np.array([(s.yaw_rate_rps, s.accel_mps2) for s in program.segments])
    n_eff = 4000.0 / (2 * 2.0)  # roughly independent samples: one per two correlation times
    np.testing.assert_allclose(u.std(axis=0), [math.radians(15.0), 1.0], rtol=5 / math.sqrt(2 * n_eff))
    lag = round(2.0 / DT)  # at one correlation time the autocorrelation is 1/e
    for i in range(2):
        rho = np.corrcoef(u[:-lag, i], u[lag:, i])[0, 1]
        assert rho == pytest.approx(math.exp(-1.0), abs=0.06)


def test_random_drives_differ_by_seed_and_repeat_with_it() -> None:
    driver = RandomDriver()
    a, b, c = (driver.draw(10.0, DT, np.random.default_rng(s)) for s in (1, 1, 2))
    assert a == b and a != c


@pytest.mark.slow
def test_random_car_keeps_its_limits() -> None:
    """Speed in [0, max], lateral acceleration within its bound, no turning on the spot while waiting."""
    driver = RandomDriver(yaw_rate_sd_dps=40.0, accel_sd_mps2=3.0, correlation_s=1.0, max_speed_mps=8.0)
    program = driver.draw(120.0, DT, np.random.default_rng(3))
    car = UnicycleCar(np.zeros(5), program, 0.0, 0.002, 10, np.random.default_rng(0), driver.limits())
    speeds, yaws, waited = [], [], 0
    for _ in range(round(120.0 / 0.002)):
        before = car.state
        car.advance()
        if before[4] == 0.0 and car.speed == 0.0:
            waited += 1
            assert car.state[3] == before[3]  # a waiting car does not turn
        speeds.append(car.speed)
        yaws.append(car.state[3])
    speeds_a, yaws_a = np.array(speeds), np.array(yaws)
    assert speeds_a.min() >= 0.0 and speeds_a.max() <= 8.0 + 1e-9 and speeds_a.max() > 7.0
    lateral = np.abs(np.diff(yaws_a)) / 0.002 * speeds_a[:-1]  # the bound holds at the speed a step starts from
    assert lateral.max() <= driver.max_lateral_accel_mps2 + 1e-6
    assert waited > 0  # the drive did stop and wait at least once


def test_program_or_random_not_both() -> None:
    base = {"seed": 0, "duration_s": 5.0}
    validate({**base, "car": {"random": {"max_speed_mps": 10.0}}}, "x.yaml")
    with pytest.raises(ConfigError, match=r"car: give car\.program or car\.random, not both"):
        validate({**base, "car": {"random": {}, "program": [{"until_s": 1.0}]}}, "x.yaml")
    assert CarConfig(random=RandomDriver()).limits() == CarLimits(15.0, 4.0)


def test_known_inputs_predictor_follows_the_future_program() -> None:
    """From the true state, the predictor integrates the car's own future inputs: it is where the car will be."""
    program = CarProgram(
        (ProgramSegment(1.0, 0.0, 2.0), ProgramSegment(1.3, 0.6, -1.0), ProgramSegment(5.0, -0.4, 0.0))
    )
    car = UnicycleCar(np.array([1.0, 2.0, 0.0, 0.3, 3.0]), program, 0.0, 0.002, 10, np.random.default_rng(0))
    for _ in range(round(0.8 / 0.002)):  # drive to t = 0.8 s, just before the inputs change
        car.advance()
    s = car.state
    estimate = CarEstimate(0.8, s[:3], s[3], s[4], car.velocity, s.copy(), np.eye(5), np.zeros(0))
    predictor = KnownInputsPredictor(program.inputs_at, DT)
    predictor.observe(estimate)
    times = np.arange(1, 31) * DT
    predicted = predictor.predict(times).positions
    for i in range(30):
        for _ in range(10):
            car.advance()
        np.testing.assert_allclose(predicted[i], car.position, atol=2e-3)


def _weaving() -> CarProgram:
    """Turn-rate reversals of 60 deg/s every 2 s at 3 m/s, the hardest steps of the traffic suite."""
    return CarProgram(tuple(ProgramSegment(1.0 + 2.0 * i, math.radians(30.0 * (-1) ** i), 0.0) for i in range(10)))


def _stop_and_go() -> CarProgram:
    return CarProgram(
        (
            ProgramSegment(3.0, 0.0, 1.5),
            ProgramSegment(6.0, 0.0, 0.0),
            ProgramSegment(8.0, 0.0, -2.25),
            ProgramSegment(10.0, 0.0, 0.0),
            ProgramSegment(12.0, math.radians(-10.0), 1.5),
        )
    )


@pytest.mark.slow
@pytest.mark.parametrize("drive", ["weaving", "stop-and-go"])
def test_the_default_keeps_real_frames_through_maneuvers(drive: str) -> None:
    """Steps in turn rate and acceleration, no outliers: not one frame lost, the estimate within a few cm."""
    start = np.array([0.0, 0.0, 0.0, 0.0, 3.0 if drive == "weaving" else 0.0])
    program = _weaving() if drive == "weaving" else _stop_and_go()
    run = syn.run(start, program, EstimatorConfig(), seconds=16.0, seed=2)
    stats = run.estimator.stats
    assert stats.rejected == 0 and stats.resets == 0
    assert syn.position_rmse(run) < 0.03


@pytest.mark.slow
def test_reacceptance_keeps_the_frames_a_single_model_would_lose() -> None:
    """One constant-turn-and-acceleration EKF on the weaving drive: each reversal is outside its gate. Without
    re-acceptance the frames are lost and the track restarts again and again; with it the next frame shows the
    maneuver and the held frame is applied."""
    start = np.array([0.0, 0.0, 0.0, 0.0, 3.0])
    kept = syn.run(start, _weaving(), EstimatorConfig(kind="ctra", reaccept=True), seconds=16.0, seed=2)
    lost = syn.run(start, _weaving(), EstimatorConfig(kind="ctra", reaccept=False), seconds=16.0, seed=2)
    assert kept.estimator.stats.reaccepted > 0 and kept.estimator.stats.resets == 0
    assert lost.estimator.stats.resets > 0 and lost.estimator.stats.rejected > 4 * kept.estimator.stats.rejected
    assert syn.position_rmse(kept) < 0.5 * syn.position_rmse(lost)


@pytest.mark.slow
def test_outliers_are_refused_and_maneuvers_are_not() -> None:
    """10 % of frames 1 m off on the weaving drive: at least 90 % of them refused, no real frame refused."""
    rng = np.random.default_rng(8)
    injected: set[int] = set()

    def outliers(k: int, t: float, z: np.ndarray) -> np.ndarray:
        if t > 0.5 and rng.random() < 0.1:
            injected.add(k)
            a = rng.uniform(-math.pi, math.pi)
            return z + np.array([math.cos(a), math.sin(a), 0.0, 0.0])
        return z

    run = syn.run(np.array([0.0, 0.0, 0.0, 0.0, 3.0]), _weaving(), EstimatorConfig(), seconds=20.0, seed=4,
                  measurement_filter=outliers)  # fmt: skip
    stats = run.estimator.stats
    assert len(injected) >= 10
    assert stats.rejected >= 0.9 * len(injected) and stats.rejected <= len(injected)
    assert syn.position_rmse(run) < 0.03
