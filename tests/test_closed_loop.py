"""Closed-loop behaviour on a curve, where heading, relinearization and unequal weights matter."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadtrack.geometry import wrap_angles
from quadtrack.loop.build import build
from quadtrack.loop.metrics import compute
from quadtrack.paths import SCENARIOS
from quadtrack.scenario import load_scenario

pytestmark = pytest.mark.slow  # every test flies a 12 s circle

CIRCLE = SCENARIOS / "hard" / "circle_2.5.yaml"  # 28.6 deg/s: the heading turns through 360 deg in 12.6 s


def circle_run(*overrides: str):
    parts = build(load_scenario(CIRCLE, ["duration_s=12.0", *overrides]))
    trace, outcome = parts.run()
    return trace, compute(trace, outcome, "circle", 0)


def test_unequal_position_weights_on_a_circle() -> None:
    """Across a full turn the MPC is relinearized about new headings, where Hessian entries that are zero at
    heading 0 become nonzero; with weights that differ per axis they matter (a solver pattern missing them
    was measured at 36 cm here, against 2 cm)."""
    _, m = circle_run("mpc.position_weight=[500, 50, 500]")
    assert m.status == "ok" and m.solver.not_solved == 0
    assert m.tracking.pos_rmse_steady_m is not None and m.tracking.pos_rmse_steady_m < 0.04


@pytest.mark.parametrize("mode", ["follow", "hold"])
def test_quad_heading_follows_the_car_or_holds(mode: str) -> None:
    trace, m = circle_run(f"quad.yaw={mode}")
    assert m.status == "ok" and m.tracking.pos_rmse_steady_m is not None and m.tracking.pos_rmse_steady_m < 0.04
    quad_yaw, car_yaw = trace.view("quad_rpy")[:, 2], trace.view("car_yaw")
    half = trace.steps // 2
    if mode == "follow":
        lag = np.abs(wrap_angles(quad_yaw[half:] - car_yaw[half:]))
        assert lag.max() < math.radians(10)
    else:
        settled = round(2.0 / trace.dt)  # the first second's acquisition swings the heading by ~10 deg
        assert np.abs(wrap_angles(quad_yaw[settled:] - quad_yaw[0])).max() < math.radians(5)
        assert np.abs(wrap_angles(car_yaw - quad_yaw[0])).max() > math.radians(170)  # the car did turn around
