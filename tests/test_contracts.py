"""The seams: parts written against ``quadtrack.contracts`` alone fly in quadtrack without touching the package.

The fakes below subclass nothing of quadtrack's: each implements one Protocol (a car estimator, a predictor, a
controller) with a few lines of numpy, as a user's own part would, and is handed to ``factory.build``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadtrack.contracts import (
    ATT,
    POS,
    RATE,
    VEL,
    CarEstimate,
    CarEstimator,
    Command,
    Controller,
    ControllerReport,
    EstimatorStep,
    FlightState,
    FloatArray,
    PartContext,
    Prediction,
    Predictor,
    Reference,
)
from quadtrack.loop.build import build
from quadtrack.loop.metrics import scenario_metrics
from quadtrack.paths import SCENARIOS
from quadtrack.scenario import load_scenario

PAPER = SCENARIOS / "paper" / "straight_1.25.yaml"


class AlphaBetaEstimator:
    """The car from its frames by an alpha-beta filter on position; heading from the frames."""

    mode_names: tuple[str, ...] = ()

    def __init__(self, ctx: PartContext) -> None:
        self._x: FloatArray | None = None
        self._v = np.zeros(3)
        self._yaw = 0.0
        self._t = 0.0
        self.frames = 0

    def step(
        self,
        t: float,
        z: FloatArray | None = None,
        t_capture: float | None = None,
        noise: FloatArray | None = None,  # a frame's own covariance: this toy ignores it
    ) -> EstimatorStep:
        outcome = None
        if z is not None:
            tc = t if t_capture is None else t_capture
            self.frames += 1
            if self._x is None:
                self._x, outcome = np.array(z[0:3], dtype=float), "initialized"
            else:
                h = tc - self._t
                predicted = self._x + self._v * h
                residual = z[0:3] - predicted
                self._x = predicted + 0.5 * residual
                self._v = self._v + (0.3 / h) * residual
                outcome = "accepted"
            self._yaw, self._t = float(z[3]), tc
        if self._x is None:
            return EstimatorStep(None, None)
        position = self._x + self._v * (t - self._t)
        estimate = CarEstimate(
            t, position, self._yaw, float(np.hypot(*self._v[0:2])), self._v.copy(), position, np.eye(3) * 1e-4,
            np.zeros(0),
        )  # fmt: skip
        return EstimatorStep(estimate, outcome)  # type: ignore[arg-type]


class ConstantVelocityPredictor:
    """The last estimate carried at its velocity."""

    def __init__(self, ctx: PartContext) -> None:
        self._last: CarEstimate | None = None

    def observe(self, estimate: CarEstimate) -> None:
        self._last = estimate

    def predict(self, times: FloatArray) -> Prediction:
        assert self._last is not None
        e = self._last
        positions = e.position + np.outer(times, e.velocity)
        return Prediction(times, positions, np.tile(e.velocity, (times.size, 1)), np.full(times.size, e.yaw), "cv")


class CascadedPD:
    """Position PD to a wanted acceleration, a tilt and a collective thrust, attitude PD to torques: a body
    wrench, which quadtrack allocates to the rotors. It reports no solves."""

    def __init__(self, ctx: PartContext) -> None:
        self.airframe = ctx.airframe
        self._times = np.arange(1, 11, dtype=float) * ctx.control_dt
        self.calls = 0

    @property
    def horizon_times(self) -> FloatArray:
        return self._times

    def control(
        self, state: FlightState, reference: Reference, disturbance: FloatArray | None = None
    ) -> tuple[Command, ControllerReport]:
        self.calls += 1
        af, x = self.airframe, state.x
        g = af.gravity_mps2
        a = 4.0 * (reference.positions[0] - x[POS]) + 3.5 * (reference.velocities[0] - x[VEL])
        a = np.clip(a, -4.0, 4.0)
        roll, pitch, yaw = x[ATT]
        psi = float(reference.yaw[0])
        c, s = math.cos(yaw), math.sin(yaw)
        pitch_d = (a[0] * c + a[1] * s) / g  # the hover model: a_x = g (pitch cos yaw + roll sin yaw), ...
        roll_d = (a[0] * s - a[1] * c) / g
        thrust = af.mass_kg * (g + a[2]) / max(0.5, math.cos(roll) * math.cos(pitch))
        yaw_error = math.atan2(math.sin(psi - yaw), math.cos(psi - yaw))
        att_error = np.array([roll_d - roll, pitch_d - pitch, yaw_error])
        torque = af.inertia_kgm2 * (np.array([120.0, 120.0, 16.0]) * att_error - np.array([22.0, 22.0, 8.0]) * x[RATE])
        wrench = np.r_[thrust, torque]
        return Command.wrench(wrench), ControllerReport(optimizes=False)

    def reset(self) -> None:
        return None


def _typed(ctx: PartContext) -> tuple[CarEstimator, Predictor, Controller]:
    """The fakes as their Protocols (mypy checks they implement them)."""
    return AlphaBetaEstimator(ctx), ConstantVelocityPredictor(ctx), CascadedPD(ctx)


@pytest.mark.slow
def test_the_autopilot_flies_the_paper_scenario_on_parts_that_only_implement_the_protocols() -> None:
    scenario = load_scenario(PAPER)
    made: dict[str, object] = {}

    def part(kind):
        def make(ctx: PartContext):
            made[kind.__name__] = kind(ctx)
            return made[kind.__name__]

        return make

    parts = build(
        scenario,
        estimator=part(AlphaBetaEstimator),
        predictor=part(ConstantVelocityPredictor),
        controller=part(CascadedPD),
    )
    trace, outcome = parts.run()
    metrics = scenario_metrics(scenario, trace, outcome, scenario.label, scenario.seed).to_dict()
    assert metrics["status"] == "ok", metrics["reason"]
    assert metrics["tracking"]["pos_rmse_steady_m"] < 0.05
    estimator, controller = made["AlphaBetaEstimator"], made["CascadedPD"]
    assert isinstance(estimator, AlphaBetaEstimator) and estimator.frames == outcome.measurements == 200
    assert isinstance(controller, CascadedPD) and controller.calls == trace.steps == 1000
    assert trace.horizon == 10  # the controller's horizon, not the MPC's
    assert metrics["estimation"]["pos_rmse_m"] < 0.05


@pytest.mark.slow
def test_a_trivial_controller_replaces_the_mpc_without_touching_the_package() -> None:
    scenario = load_scenario(PAPER)
    trace, outcome = build(scenario, controller=CascadedPD).run()
    m = scenario_metrics(scenario, trace, outcome, scenario.label, scenario.seed).to_dict()
    assert m["status"] == "ok" and m["tracking"]["pos_rmse_steady_m"] < 0.05
    assert np.all(trace.view("iterations") == 0)  # it solved nothing: the MPC never ran
    # a controller that solves no problem reports no solves and no solve times (not "1000 solves")
    assert m["solver"]["solves"] == 0 and m["solver"]["solve_ms_median"] is None and m["solver"]["not_solved"] == 0


def test_the_built_in_parts_implement_the_protocols() -> None:
    """The factory's defaults are typed as the Protocols (mypy), and behave as such at run time."""
    parts = build(load_scenario(PAPER, ["duration_s=0.2"]))
    ap = parts.autopilot
    assert ap.mode_names == ("cv", "ct", "ca", "ctra")
    np.testing.assert_allclose(ap.horizon_times, np.arange(1, 31) * 0.02)
    trace, outcome = parts.run()
    assert outcome.status == "ok" and trace.steps == 10


class FailingPD(CascadedPD):
    """A plugin gone wrong after half a second: a non-finite wrench, or an exception (``how``)."""

    how = "nan"

    def control(
        self, state: FlightState, reference: Reference, disturbance: FloatArray | None = None
    ) -> tuple[Command, ControllerReport]:
        command, report = super().control(state, reference, disturbance)
        if state.t < 0.5:
            return command, report
        if self.how == "raise":
            raise RuntimeError("diverging gains")
        if self.how == "shape":
            return Command.wrench(np.zeros(3)), report
        return Command.wrench(np.full(4, np.nan)), report


@pytest.mark.slow
def test_a_command_no_rotor_can_take_ends_the_run_as_an_error_and_sends_nothing() -> None:
    scenario = load_scenario(PAPER, ["duration_s=2"])
    for how, words in (
        ("nan", "controller plugin 'Failing_nan' (test_contracts:Failing_nan): its command is not finite"),
        ("shape", "controller plugin 'Failing_shape' (test_contracts:Failing_shape): its command has shape (3,)"),
        ("raise", "controller plugin 'Failing_raise' (test_contracts:Failing_raise) raised in control(): RuntimeError"),
    ):
        kind = type(f"Failing_{how}", (FailingPD,), {"how": how})
        parts = build(scenario, controller=kind)
        trace, outcome = parts.run()
        assert outcome.status == "error" and "t = 0.50 s" in (outcome.reason or "") and words in (outcome.reason or "")
        assert trace.steps == 25 and np.all(np.isfinite(trace.view("thrusts")))  # the bad step was never applied
        m = scenario_metrics(scenario, trace, outcome, scenario.label, scenario.seed).to_dict()
        assert m["status"] == "error" and m["reason"] == outcome.reason
