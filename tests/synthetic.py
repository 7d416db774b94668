"""A car and a camera without MuJoCo, for estimator tests: truth at 500 Hz, frames at 10 Hz."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from quadtrack.components.unicycle import CarProgram, ProgramSegment, UnicycleCar
from quadtrack.contracts import CarEstimate, Predictor
from quadtrack.estimation.estimator import EstimatorConfig, QuadtrackEstimator
from quadtrack.estimation.predictor import PredictorConfig, make_predictor
from quadtrack.geometry import wrap_angle

CONTROL_DT = 0.02
PHYS_PER_CONTROL = 10
CONTROL_PER_CAMERA = 5


@dataclass
class SyntheticRun:
    truth: np.ndarray  # (K, 5) true state at each control step
    estimates: list[CarEstimate | None]
    predictions: list[np.ndarray | None]  # predicted position at t + horizon, made at step k
    estimator: QuadtrackEstimator


def straight(speed: float = 1.25) -> tuple[np.ndarray, CarProgram]:
    return np.array([0.0, 0.0, 0.0, 0.0, speed]), CarProgram()


def circle(speed: float = 2.0, radius: float = 4.0, yaw0: float = 3.0) -> tuple[np.ndarray, CarProgram]:
    return np.array([0.0, 0.0, 0.0, yaw0, speed]), CarProgram((ProgramSegment(1e6, speed / radius, 0.0),))


def run(
    start: np.ndarray,
    program: CarProgram,
    config: EstimatorConfig,
    seconds: float = 20.0,
    seed: int = 0,
    predictor: str = "model",
    horizon_s: float = 0.6,
    q: float = 1e-6,
    r: float = 1e-4,
    measurement_filter=None,
) -> SyntheticRun:
    rng = np.random.default_rng(seed)
    car_rng, cam_rng = rng.spawn(2)
    car = UnicycleCar(start, program, q, CONTROL_DT / PHYS_PER_CONTROL, PHYS_PER_CONTROL, car_rng)
    est = QuadtrackEstimator(config, CONTROL_DT, inputs=program.inputs_at)
    pred: Predictor = make_predictor(PredictorConfig(kind=predictor), CONTROL_DT)
    truth, estimates, predictions = [], [], []
    steps = round(seconds / CONTROL_DT)
    for k in range(steps):
        t = k * CONTROL_DT
        z = None
        if k % CONTROL_PER_CAMERA == 0:
            s = car.state
            z = np.array([s[0], s[1], s[2], wrap_angle(s[3])]) + cam_rng.normal(0, np.sqrt(r), 4)
            z[3] = wrap_angle(z[3])
            if measurement_filter is not None:
                z = measurement_filter(k, t, z)
        e = est.step(t, z).estimate
        truth.append(car.state)
        estimates.append(e)
        if e is not None:
            pred.observe(e)
            predictions.append(pred.predict(np.array([horizon_s])).positions[0])
        else:
            predictions.append(None)
        for _ in range(PHYS_PER_CONTROL):
            car.advance()
    return SyntheticRun(np.array(truth), estimates, predictions, est)


def position_rmse(run: SyntheticRun, after_s: float = 2.0) -> float:
    k0 = round(after_s / CONTROL_DT)
    err = [e.position - run.truth[k, :3] for k, e in enumerate(run.estimates) if e is not None and k >= k0]
    return float(np.sqrt(np.mean(np.sum(np.square(err), axis=1))))


def prediction_rmse(run: SyntheticRun, horizon_s: float = 0.6, after_s: float = 2.0) -> float:
    h = round(horizon_s / CONTROL_DT)
    k0 = round(after_s / CONTROL_DT)
    err = [
        p - run.truth[k + h, :3]
        for k, p in enumerate(run.predictions)
        if p is not None and k >= k0 and k + h < len(run.truth)
    ]
    return float(np.sqrt(np.mean(np.sum(np.square(err), axis=1))))
