"""The car's truth (``truth_motion``, its own integrator of eq. 3) against what it judges and against MuJoCo:
the estimator's motion models agree with it where they are exact and differ by their known truncation
elsewhere, quadrature of eq. 3 agrees to rounding, and MuJoCo's car body follows it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from quadtrack.components.unicycle import CarProgram, ProgramSegment, UnicycleCar
from quadtrack.contracts import CarLimits
from quadtrack.estimation.motion_models import limited_inputs, unicycle_arc, unicycle_f
from quadtrack.loop.build import build
from quadtrack.paths import SCENARIOS
from quadtrack.scenario import load_scenario
from quadtrack.world.car_motion import drive_inputs, eq3_step

DT = 0.002  # the physics step


def _by_quadrature(
    yaw: float, v: float, rate: float, accel: float, dt: float, top: float
) -> tuple[float, float, float]:
    """Displacement (x, y) and end speed of eq. 3 by adaptive quadrature of v(t) (cos, sin)(yaw + rate t)."""

    def speed(t: float) -> float:
        return min(max(v + accel * t, 0.0), top)

    kinks = [t for t in (-v / accel if accel else -1.0, (top - v) / accel if accel else -1.0) if 0.0 < t < dt]
    opts = {"points": kinks or None, "epsabs": 1e-12, "epsrel": 1e-13, "limit": 200}
    dx = quad(lambda t: speed(t) * math.cos(yaw + rate * t), 0.0, dt, **opts)[0]
    dy = quad(lambda t: speed(t) * math.sin(yaw + rate * t), 0.0, dt, **opts)[0]
    return dx, dy, speed(dt)


def test_the_truth_is_eq3_solved_by_quadrature() -> None:
    """Any step length, turn, acceleration, stop or top speed inside the step: rounding-level agreement."""
    rng = np.random.default_rng(11)
    for _ in range(400):
        yaw, v = rng.uniform(-4.0, 4.0), rng.uniform(0.0, 15.0)
        rate = rng.uniform(-2.0, 2.0) * rng.choice([1.0, 1e-3, 1e-7, 0.0])
        accel = rng.uniform(-6.0, 6.0) * rng.choice([1.0, 1.0, 0.0])
        dt = float(rng.choice([DT, 0.02, 0.7, 3.0]))
        top = float(rng.choice([math.inf, 15.5, v + 0.004]))
        x, y, yaw_end, v_end = eq3_step(0.5, -0.25, yaw, v, rate, accel, dt, top)
        dx, dy, speed = _by_quadrature(yaw, v, rate, accel, dt, top)
        scale = max(1.0, math.hypot(dx, dy))
        assert math.hypot(x - 0.5 - dx, y + 0.25 - dy) < 1e-13 * scale
        assert yaw_end == pytest.approx(yaw + rate * dt, rel=1e-15, abs=1e-15)
        assert v_end == pytest.approx(speed, rel=1e-15, abs=1e-15)


@pytest.mark.slow
def test_the_truth_is_the_estimators_arc_where_that_is_exact() -> None:
    """The estimator's ``unicycle_arc`` is exact at a constant speed (any turn) and on a straight line (any
    acceleration, with a stop or the top speed inside the step): there the two agree to rounding."""
    rng = np.random.default_rng(12)
    for i in range(3000):
        x, y, yaw, v = rng.uniform(-100.0, 100.0), rng.uniform(-100.0, 100.0), rng.uniform(-4, 4), rng.uniform(0, 15)
        dt, top = float(rng.choice([DT, 0.02, 0.5])), float(rng.choice([math.inf, 16.0, v + 0.003]))
        if i % 2:
            rate, accel = rng.uniform(-3.0, 3.0), 0.0
        else:
            rate, accel = 0.0, rng.uniform(-8.0, 8.0)
        got = eq3_step(x, y, yaw, v, rate, accel, dt, top)
        ax, ay, az, ayaw, av = unicycle_arc(x, y, 1.5, yaw, v, rate, accel, dt, top)
        assert az == 1.5
        np.testing.assert_allclose(got, (ax, ay, ayaw, av), rtol=0.0, atol=1e-12)


def test_the_truth_and_the_estimators_arc_differ_by_the_arcs_third_order_term() -> None:
    """Turning while accelerating the mean-speed arc is third order: it leaves out a w dt^3 / 12 to the left of
    the mid heading. Over a physics step the two agree to a few nm, and the difference is exactly that term."""
    rng = np.random.default_rng(13)
    for _ in range(3000):
        yaw, v, rate, accel = rng.uniform(-4, 4), rng.uniform(0.01, 15), rng.uniform(-1.5, 1.5), rng.uniform(-3, 3)
        x, y, yaw_end, v_end = eq3_step(0.0, 0.0, yaw, v, rate, accel, DT)
        ax, ay, _, ayaw, av = unicycle_arc(0.0, 0.0, 0.0, yaw, v, rate, accel, DT)
        assert yaw_end == ayaw and v_end == av
        mid = yaw + 0.5 * rate * DT
        term = accel * rate * DT**3 / 12.0
        assert math.hypot(x - ax, y - ay) < 3e-9
        assert x - ax == pytest.approx(-term * math.sin(mid), abs=1e-16 + 1e-5 * abs(term))
        assert y - ay == pytest.approx(term * math.cos(mid), abs=1e-16 + 1e-5 * abs(term))


def test_the_papers_euler_step_converges_to_the_truth() -> None:
    """``unicycle_f`` (eq. 3 as the paper discretizes it) is first order: one physics step is within its
    truncation of the truth, and over a long step the Richardson limit of many Euler steps is the truth."""
    rng = np.random.default_rng(14)
    for _ in range(500):
        yaw, v, rate, accel = rng.uniform(-4, 4), rng.uniform(0.01, 15), rng.uniform(-1.5, 1.5), rng.uniform(-3, 3)
        state = np.array([0.0, 0.0, 0.0, yaw, v])
        u = np.array([rate, accel])
        x, y, yaw_end, v_end = eq3_step(0.0, 0.0, yaw, v, rate, accel, DT)
        euler = unicycle_f(state, DT, u)
        assert euler[3] == pytest.approx(yaw_end, abs=1e-15) and euler[4] == pytest.approx(v_end, abs=1e-15)
        bound = (v * abs(rate) + abs(accel)) * DT**2 / 2 + abs(accel * rate) * DT**3 / 3
        assert math.hypot(x - euler[0], y - euler[1]) <= bound * (1 + 1e-9) + 1e-15
    for _ in range(10):  # one second, no stop inside it
        yaw, v, rate, accel = rng.uniform(-4, 4), rng.uniform(3.5, 15), rng.uniform(-1.5, 1.5), rng.uniform(-3, 3)
        x, y, _, _ = eq3_step(0.0, 0.0, yaw, v, rate, accel, 1.0)
        ends = []
        for n in (400, 800):
            state = np.array([0.0, 0.0, 0.0, yaw, v])
            for _ in range(n):
                state = unicycle_f(state, 1.0 / n, np.array([rate, accel]))
            ends.append(state[:2])
        limit = 2.0 * ends[1] - ends[0]
        assert math.hypot(x - limit[0], y - limit[1]) < 2e-5


def test_the_truths_drive_rule_is_the_estimators() -> None:
    """The limits the random driver puts on the inputs, written for the truth, do what ``CarLimits.inputs`` does."""
    rng = np.random.default_rng(15)
    for lateral in (None, 4.0, 0.5):
        limits = CarLimits(10.0, lateral)
        for speed in (*rng.uniform(0.0, 12.0, 300), 0.0, 10.0, 1e-12):
            for _ in range(5):
                rate, accel = rng.normal(0.0, 1.0), rng.choice([rng.normal(0.0, 2.0), 0.0])
                got = drive_inputs(float(speed), rate, accel, 10.0, lateral)
                assert got == limited_inputs(limits, float(speed), rate, accel)


def test_a_limited_drive_is_the_estimators_arc_to_micrometres() -> None:
    """A minute of a random drive with stops and the top speed: the truth and the estimator's arc, each with its
    own limits rule, stay within the arc's accumulated third-order error (micrometres)."""
    rng = np.random.default_rng(16)
    segments = tuple(ProgramSegment(0.5 * (k + 1), rng.normal(0.0, 0.6), rng.normal(0.0, 2.5)) for k in range(120))
    limits = CarLimits(6.0, 3.0)
    car = UnicycleCar(np.array([1.0, -2.0, 0.0, 0.3, 2.0]), CarProgram(segments), 0.0, DT, 10, rng, limits)
    x, y, z, yaw, v = car.state
    stopped = topped = 0
    for k in range(round(60.0 / DT)):
        car.advance()
        rate, accel = limited_inputs(limits, v, *car.program.inputs_at(k * DT))
        x, y, z, yaw, v = unicycle_arc(x, y, z, yaw, v, rate, accel, DT, limits.max_speed_mps)
        stopped += v == 0.0
        topped += v == limits.max_speed_mps
        if k % 500 == 0:
            assert math.hypot(car.state[0] - x, car.state[1] - y) < 1e-5
    assert stopped > 0 and topped > 0
    np.testing.assert_allclose(car.state, [x, y, z, yaw, v], atol=1e-5)


@pytest.mark.slow
@pytest.mark.parametrize(("name", "periods"), [("traffic/random_city.yaml", 300), ("hard/stop_and_go.yaml", 900)])
def test_mujocos_car_body_follows_the_truth(name: str, periods: int) -> None:
    """The car's body as MuJoCo moves it, read at every physics step of hundreds of control periods (a random
    drive; a stop, a wait and a turn), stays within 1 mm and 1 mrad of eq. 3 integrated by the estimator's code
    (independent of the truth's), and the plant's truth stays within micrometres of that."""
    scenario = load_scenario(SCENARIOS / name, ["car.process_noise=0.0", f"duration_s={periods * 0.02 + 1.0}"])
    plant = build(scenario).plant
    car, world = plant.car, plant.world
    rates = scenario.rates_hz.to_config()
    limits, dt = car.limits, rates.physics_dt
    limited = limits != CarLimits()
    ref = [float(c) for c in car.state]
    steps = 0
    seen: list[tuple[np.ndarray, float]] = []
    step = world.step

    def one_at_a_time(n: int = 1) -> None:
        for _ in range(n):
            step(1)
            seen.append(world.car_pose())

    world.step = one_at_a_time  # type: ignore[method-assign]
    worst_position = worst_yaw = 0.0
    for k in range(periods):
        seen.clear()
        plant.advance()
        for position, yaw in seen:
            x, y, z, heading, v = ref
            rate, accel = car.program.inputs_at(steps * dt)
            if limited:
                rate, accel = limited_inputs(limits, v, rate, accel)
            ref = list(unicycle_arc(x, y, z, heading, v, rate, accel, dt, limits.max_speed_mps))
            steps += 1
            worst_position = max(worst_position, math.hypot(position[0] - ref[0], position[1] - ref[1]))
            worst_yaw = max(worst_yaw, abs(math.remainder(yaw - ref[3], 2 * math.pi)))
        assert steps == (k + 1) * rates.physics_per_control  # MuJoCo took every physics step of the period
        np.testing.assert_allclose(car.state, ref, atol=1e-5)
    assert worst_position < 1e-3 and worst_yaw < 1e-3
    assert car.speed > 0.0 and abs(car.state[3] - scenario.car.start_state()[3]) > 0.1  # it drove and turned
