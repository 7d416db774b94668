"""Estimator and predictor figures: cost per filter step and per predictor fit (median microseconds), and the
position prediction error 0.6 s ahead on a straight run and on a circle for every estimator/predictor
combination. Synthetic car and camera (the paper's noise: Q = 1e-6 I, R = 1e-4 I, camera 10 Hz, control
50 Hz), no MuJoCo, so the numbers are the estimator's own.

    python benchmarks/estimator.py [--seconds 20] [--seeds 3]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

from quadtrack.components.unicycle import CarProgram, ProgramSegment, UnicycleCar
from quadtrack.contracts import Predictor
from quadtrack.estimation.estimator import EstimatorConfig, QuadtrackEstimator
from quadtrack.estimation.predictor import PredictorConfig, Source, make_predictor
from quadtrack.geometry import wrap_angle

DT, N_PHYS, EVERY, HORIZON = 0.02, 10, 5, 0.6
COMBOS: dict[str, tuple[EstimatorConfig, Source]] = {
    "paper (unknown u) + polynomial": (EstimatorConfig(kind="paper"), "polynomial"),
    "paper (known u) + polynomial": (EstimatorConfig(kind="paper", inputs="known"), "polynomial"),
    "paper (unknown u) + model": (EstimatorConfig(kind="paper"), "model"),
    "ctra + model": (EstimatorConfig(kind="ctra"), "model"),
    "ctra + polynomial": (EstimatorConfig(kind="ctra"), "polynomial"),
    "imm + model (default)": (EstimatorConfig(kind="imm"), "model"),
    "imm + polynomial": (EstimatorConfig(kind="imm"), "polynomial"),
}
CARS = {
    "straight 1.25 m/s": (np.array([0.0, 0.0, 0.0, 0.0, 1.25]), CarProgram()),
    "circle 2 m/s, r = 4 m": (np.array([0.0, 0.0, 0.0, 3.0, 2.0]), CarProgram((ProgramSegment(1e6, 0.5, 0.0),))),
}


def trial(
    config: EstimatorConfig, kind: Source, start: np.ndarray, program: CarProgram, seconds: float, seed: int
) -> tuple[float, list[float], list[float]]:
    rng = np.random.default_rng(seed)
    car_rng, cam_rng = rng.spawn(2)
    car = UnicycleCar(start, program, 1e-6, DT / N_PHYS, N_PHYS, car_rng)
    est = QuadtrackEstimator(config, DT, inputs=program.inputs_at)
    pred: Predictor = make_predictor(PredictorConfig(kind=kind), DT)
    steps = round(seconds / DT)
    h = round(HORIZON / DT)
    truth, made, step_us, fit_us = [], [], [], []
    horizon = np.array([HORIZON])
    for k in range(steps):
        z = None
        if k % EVERY == 0:
            s = car.state
            z = np.array([s[0], s[1], s[2], wrap_angle(s[3])]) + cam_rng.normal(0, 0.01, 4)
            z[3] = wrap_angle(z[3])
        t0 = time.perf_counter()
        e = est.step(k * DT, z).estimate
        t1 = time.perf_counter()
        assert e is not None
        pred.observe(e)
        t2 = time.perf_counter()
        made.append(pred.predict(horizon).positions[0])
        t3 = time.perf_counter()
        step_us.append((t1 - t0) * 1e6)
        fit_us.append((t3 - t2) * 1e6)
        truth.append(car.position)
        for _ in range(N_PHYS):
            car.advance()
    k0 = round(2.0 / DT)
    err = [np.linalg.norm(made[k] - truth[k + h]) for k in range(k0, steps - h)]
    return math.sqrt(float(np.mean(np.square(err)))), step_us, fit_us


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--seeds", type=int, default=3)
    args = parser.parse_args()
    print(f"prediction RMSE {HORIZON} s ahead (cm, mean over {args.seeds} seeds) and cost (median us)")
    header = "".join(f"{name:>24s}" for name in CARS)
    print(f"{'estimator + predictor':34s}{header}{'filter step':>14s}{'predictor':>12s}")
    for label, (config, kind) in COMBOS.items():
        cells, steps, fits = [], [], []
        for start, program in CARS.values():
            rmse = []
            for seed in range(args.seeds):
                r, s, f = trial(config, kind, start, program, args.seconds, seed)
                rmse.append(r)
                steps += s
                fits += f
            cells.append(f"{100 * statistics.mean(rmse):24.2f}")
        print(f"{label:34s}{''.join(cells)}{statistics.median(steps):14.0f}{statistics.median(fits):12.0f}")


if __name__ == "__main__":
    main()
