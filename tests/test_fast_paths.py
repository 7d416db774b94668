"""The per-step shortcuts taken for speed give what the plain constructions they replace give."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from quadtrack.components.unicycle import CarProgram, ProgramSegment, UnicycleCar
from quadtrack.contracts import CarEstimate, CarLimits, Reference
from quadtrack.control.disturbance import CommandLog
from quadtrack.control.linear_model import POS, STATE_DIM
from quadtrack.control.mpc import LinearMPC, MPCConfig, QPSolver
from quadtrack.estimation.motion_models import limited_inputs
from quadtrack.estimation.predictor import PolynomialPredictor, PredictorConfig
from quadtrack.loop.build import build
from quadtrack.paths import SCENARIOS
from quadtrack.scenario import load_scenario
from quadtrack.world.car_motion import eq3_step
from quadtrack.world.scene import load_model, read_airframe


@pytest.fixture(scope="module")
def airframe():
    return read_airframe(load_model(500))


@pytest.mark.parametrize("speed_limit", [None, 1.5])
@pytest.mark.parametrize("lag", [0.0, 0.03])
def test_the_affine_maps_give_the_mpcs_q_l_u(airframe, speed_limit, lag) -> None:
    """OSQP's vectors from the precomputed maps equal the ones built term by term, at several headings (the
    maps are rebuilt on relinearization), with and without a disturbance and an altitude floor."""
    lagged = dataclasses.replace(airframe, rotor_time_constant_s=lag)
    mpc = LinearMPC(lagged, MPCConfig(speed_limit_mps=speed_limit), 0.02)
    assert mpc.models_rotor_lag == (lag > 0.0) and mpc.state_dim == mpc.n == (16 if lag else 12)
    rng = np.random.default_rng(3)
    for yaw in (0.0, 0.4, -2.5):
        x = np.zeros(mpc.n)
        x[:STATE_DIM] = rng.normal(0.0, 0.3, STATE_DIM)
        x[8] = yaw
        P = mpc.P
        ref = Reference(
            rng.normal(0.0, 1.0, (P, 3)),
            rng.normal(0.0, 1.0, (P, 3)),
            yaw + rng.normal(0.0, 0.1, P),
            np.full(P, -np.inf) if yaw == 0.0 else rng.normal(0.5, 0.1, P),
        )
        for disturbance in (None, np.array([0.3, -0.2, 0.5])):
            x_dev, r, d = mpc._prepare(x, ref, disturbance)
            q, lo, up = (a.copy() for a in mpc._vectors(x_dev, r, d))
            q_s, lo_s, up_s = (a.copy() for a in mpc._step_vectors(x_dev, r, d))
            np.testing.assert_allclose(q_s, q * mpc._d, rtol=1e-9, atol=1e-9)
            inf = QPSolver.INFINITY
            np.testing.assert_allclose(lo_s, np.maximum(lo, -inf), rtol=1e-9, atol=1e-9)
            np.testing.assert_allclose(up_s, np.minimum(up, inf), rtol=1e-9, atol=1e-9)


def test_the_predicted_path_is_the_condensed_prediction(airframe) -> None:
    mpc = LinearMPC(airframe, MPCConfig(), 0.02)
    x = np.zeros(STATE_DIM)
    x[POS] = (0.5, -0.3, 1.2)
    ref = Reference(np.tile([1.0, 0.0, 1.0], (mpc.P, 1)), np.zeros((mpc.P, 3)), np.zeros(mpc.P), np.zeros(mpc.P))
    d = np.array([0.2, 0.1, -0.4])
    res = mpc.solve(x, ref, d)
    assert res.solved
    x_dev = mpc.model.deviation(x)
    u_ss = mpc.steady_input(d)
    m = mpc._m
    free = m.phi @ x_dev + m.gamma_d @ d + m.gamma_tail @ u_ss
    expected = (free + m.gamma @ mpc._plan).reshape(mpc.P, mpc.n)
    expected[:, 8] += mpc.model.yaw
    np.testing.assert_allclose(res.predicted, expected, atol=1e-9)


def test_the_polynomial_predictors_cached_maps_are_its_fit() -> None:
    dt = 0.02
    predictor = PolynomialPredictor(PredictorConfig(kind="polynomial", window_s=0.5), dt)
    times = np.arange(1, 31) * dt
    rng = np.random.default_rng(0)
    for k in range(80):
        t = k * dt + rng.uniform(0.0, 0.3 * dt)  # estimates need not be evenly spaced
        position = np.array([1.3 * t, 0.2 * t * t, 0.0]) + rng.normal(0.0, 0.01, 3)
        predictor.observe(CarEstimate(t, position, 0.1, 1.3, np.zeros(3), np.zeros(5), np.eye(5), np.zeros(0)))
        if k < 3:
            continue
        pred = predictor.predict(times)
        fit = predictor.coefficients()
        assert fit is not None
        coef, span = fit
        vander = np.vander(times / span, 3, increasing=True)
        np.testing.assert_allclose(pred.positions, vander @ coef, atol=1e-9)
        velocity = (vander[:, :2] * [1.0, 2.0]) @ coef[1:] / span
        np.testing.assert_allclose(pred.velocities, velocity, atol=1e-9)


def _pieces_by_definition(log: CommandLog, t_from: float, t_to: float) -> list[tuple[float, np.ndarray]]:
    """The intervals of [t_from, t_to] between commands, walking the whole log (no lag)."""
    entries = list(log._log)
    out = []
    for i, (start, u, _) in enumerate(entries):
        end = entries[i + 1][0] if i + 1 < len(entries) else np.inf
        lo, hi = max(start, t_from), min(end, t_to)
        if hi > lo + 1e-12:
            out.append((hi - lo, u))
    covered = sum(h for h, _ in out)
    if covered < (t_to - t_from) - 1e-12:
        out.insert(0, ((t_to - t_from) - covered, np.zeros(4)))
    return out


def test_command_pieces_are_the_commands_in_force() -> None:
    log = CommandLog()
    rng = np.random.default_rng(1)
    for k in range(100):
        log.add(0.5 + 0.02 * k, rng.normal(size=4))
    for t_from, t_to in ((0.0, 0.3), (0.2, 0.61), (1.0, 1.0), (1.013, 1.077), (1.5, 2.6), (2.47, 2.51)):
        got, want = log.pieces(t_from, t_to), _pieces_by_definition(log, t_from, t_to)
        assert len(got) == len(want)
        for (h1, u1), (h2, u2) in zip(got, want, strict=True):
            assert h1 == pytest.approx(h2) and np.array_equal(u1, u2)


def test_a_car_advanced_a_period_at_once_is_the_car_stepped() -> None:
    program = CarProgram(tuple(ProgramSegment(0.1 * (i + 1), 0.3 * np.sin(i), 2.0 * np.cos(i)) for i in range(40)))
    limits = CarLimits(3.0, 4.0)
    start = np.array([0.0, 0.0, 0.0, 0.2, 1.0])
    noisy = [UnicycleCar(start, program, 1e-4, 0.002, 10, np.random.default_rng(5), limits) for _ in range(2)]
    exact = UnicycleCar(start, program, 0.0, 0.002, 10, np.random.default_rng(5), limits)
    x, y, z, yaw, v = start
    for k in range(200):
        noisy[0].advance(10)
        for _ in range(10):
            noisy[1].advance()
        exact.advance(10)
        for i in range(10):  # eq. 3 by definition, one physics step at a time
            rate, accel = limited_inputs(limits, v, *program.inputs_at((10 * k + i) * 0.002))
            x, y, yaw, v = eq3_step(x, y, yaw, v, rate, accel, 0.002, limits.max_speed_mps)
    np.testing.assert_array_equal(noisy[0].state, noisy[1].state)
    assert noisy[0].time == noisy[1].time == pytest.approx(4.0)
    np.testing.assert_allclose(exact.state, [x, y, z, yaw, v], rtol=1e-12)


def _advance_step_by_step(plant) -> None:
    """A control period as the plant took it before: the car's body moved and MuJoCo called at every physics
    step, every sensor asked at each whether it is due (within the period; at its end, the next step's
    ``observe`` asks)."""
    car, world, rates = plant.car, plant.world, plant.rates
    t0 = plant.time
    if plant.air is not None:
        quad = world.quad_state()
        plant.air.advance(t0, rates.control_dt, quad.position_m, quad.velocity_mps)
        world.apply_force(plant.air.drag_force(quad.velocity_mps, quad.quat_wxyz))
    for i in range(rates.physics_per_control):
        car.advance()
        x, y, z, yaw = car.pose()
        world.set_car_pose((x, y, z), yaw)
        world.step()
        t = t0 + (i + 1) * rates.physics_dt
        if i + 1 < rates.physics_per_control:
            for sensor in (plant.state_sensor, plant.camera):
                if sensor.next_sample_s <= t + 1e-9:
                    sensor.sample(world.sensed(t))
    plant._k += 1
    plant._quad = None


@pytest.mark.slow
@pytest.mark.parametrize("suite", ["paper", "real"])
def test_physics_in_blocks_is_the_physics_step_by_step(suite: str) -> None:
    """MuJoCo called once per control period (once per state sample in a realistic world) and the car's body
    placed once per period fly the quad bit for bit as one call and one placement per physics step."""
    scenario = load_scenario(SCENARIOS / suite / "straight_1.25.yaml", ["duration_s=2.0"])
    fast, slow = build(scenario), build(scenario)
    slow.plant.advance = lambda: _advance_step_by_step(slow.plant)  # type: ignore[method-assign]
    a, _ = fast.run()
    b, _ = slow.run()
    for name in ("quad_pos", "quad_quat", "thrusts", "car_pos", "own_pos"):
        np.testing.assert_array_equal(a.view(name), b.view(name))


def test_the_model_predictors_grid_is_the_estimates_own_extrapolation() -> None:
    """Read off the posterior's grid, the horizon is the carried estimate's extrapolation (a fading maneuver is
    extrapolated from the estimate itself)."""
    from quadtrack.estimation.motion_models import extrapolate
    from quadtrack.estimation.predictor import ModelPredictor

    posterior = np.array([1.0, 2.0, 0.0, 0.3, 5.0, 0.5, 1.0])  # x y z yaw v, turn rate, acceleration
    times = np.arange(1, 31) * 0.02
    for decay in (None, 0.5):
        predictor = ModelPredictor(decay)
        for k in range(5):  # the estimate carried k control periods past the frame
            since = 0.02 * k
            pos, _, yaw = extrapolate(posterior, np.array([since]), None) if k else (posterior[None, :3], 0, [0.3])
            carried = posterior.copy()
            carried[0:3], carried[3] = pos[0], yaw[0]
            carried[4] = posterior[4] + posterior[6] * since
            predictor.observe(
                CarEstimate(
                    1.0 + since,
                    carried[:3],
                    float(carried[3]),
                    float(carried[4]),
                    np.zeros(3),
                    carried,
                    np.eye(7),
                    np.zeros(0),
                    1.0,
                    posterior,
                )
            )
            pred = predictor.predict(times)
            direct = extrapolate(carried, times, decay)
            np.testing.assert_allclose(pred.positions, direct[0], atol=2e-4)
            np.testing.assert_allclose(pred.yaw, direct[2], atol=1e-9)


def test_the_mpc_in_turned_axes_is_the_mpc_linearized_at_the_heading(airframe) -> None:
    """Relinearizing by turning the axes gives the problem a rebuild of the matrices at that heading gives."""
    yaw = 0.9
    turned = LinearMPC(airframe, MPCConfig(), 0.02)
    rebuilt = LinearMPC(airframe, MPCConfig(), 0.02)
    rebuilt._turnable = False  # the general path: condense at the heading and refactor OSQP
    x = np.zeros(STATE_DIM)
    x[POS] = (0.4, -0.2, 1.1)
    x[8] = yaw
    direction = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    P = turned.P
    ref = Reference(
        np.array([1.0, 0.5, 1.0]) + np.outer(np.arange(1, P + 1) * 0.02, 2.0 * direction),
        np.tile(2.0 * direction, (P, 1)),
        np.full(P, yaw + 0.05),
        np.full(P, 0.4),
    )
    np.testing.assert_allclose(turned.unconstrained(x, ref), rebuilt.unconstrained(x, ref), rtol=1e-9, atol=1e-9)
    a, b = turned.solve(x, ref, np.array([0.2, -0.1, 0.3])), rebuilt.solve(x, ref, np.array([0.2, -0.1, 0.3]))
    assert a.solved and b.solved and turned._axes_yaw == 0.0 and rebuilt._axes_yaw == pytest.approx(yaw)
    np.testing.assert_allclose(a.wrench, b.wrench, atol=2e-3)
    np.testing.assert_allclose(a.predicted[:, 0:6], b.predicted[:, 0:6], atol=2e-3)
