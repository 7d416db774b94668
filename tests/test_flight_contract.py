"""The flight contract a third-party controller reads: the attitude as a quaternion and a rotation matrix, a
reference with accelerations, heading rates and a point now, an airframe a mixer can be built from, and the
estimate's layout named, so that a predictor refuses what it cannot read instead of misreading it.

The adapter at the end has the shape of RotorPy's ``SE3Control`` (``update(t, state, flat_output)``, its state's
quaternion in xyzw order, its flat outputs up to snap, motor speeds out): it flies quadtrack with a reorder of the
quaternion and nothing fitted of its own.
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from quadtrack.contracts import (
    CTRA_LAYOUT,
    PAPER_LAYOUT,
    Airframe,
    CameraFrame,
    CarEstimate,
    Command,
    ControllerReport,
    EstimatorStep,
    FlightState,
    FloatArray,
    IncompatibleEstimate,
    Observation,
    PartContext,
    Reference,
    StateMeasurement,
)
from quadtrack.control.autopilot import AutopilotConfig, QuadtrackAutopilot, rate_matrix
from quadtrack.estimation.predictor import KnownInputsPredictor, ModelPredictor, PolynomialPredictor, PredictorConfig
from quadtrack.geometry import quat_to_matrix
from quadtrack.geometry import rpy_to_quat as geometry_rpy_to_quat
from quadtrack.loop.build import build
from quadtrack.loop.metrics import scenario_metrics
from quadtrack.paths import SCENARIOS
from quadtrack.scenario import load_scenario
from quadtrack.world.scene import load_model, read_airframe

DT = 0.02
PAPER = SCENARIOS / "paper" / "straight_1.25.yaml"


# -- the attitude ------------------------------------------------------------------------------------------------
def test_the_attitude_as_a_quaternion_and_a_rotation_is_the_geometrys() -> None:
    rng = np.random.default_rng(3)
    for _ in range(50):
        rpy = rng.uniform([-1.2, -1.2, -math.pi], [1.2, 1.2, math.pi])
        state = FlightState(0.0, np.r_[np.zeros(6), rpy, np.zeros(3)], np.zeros(4))
        q = state.quat_wxyz
        np.testing.assert_allclose(q, geometry_rpy_to_quat(*rpy), atol=1e-15)
        np.testing.assert_allclose(state.rotation, quat_to_matrix(q), atol=1e-12)
        np.testing.assert_allclose(state.rotation, Rotation.from_euler("ZYX", rpy[::-1]).as_matrix(), atol=1e-12)
        assert abs(float(np.linalg.norm(q)) - 1.0) < 1e-12


# -- the airframe a mixer needs ------------------------------------------------------------------------------------
def test_the_airframe_states_its_rotor_speed_constants() -> None:
    af = read_airframe(load_model(500))
    assert af.rotor_thrust_coeff == pytest.approx(1.42e-5)  # assets/quadrotor.xml, assets/README.md
    np.testing.assert_allclose(af.rotor_torque_coeffs, af.rotor_yaw_coeffs_m * 1.42e-5)
    np.testing.assert_allclose(af.rotor_speed_max_radps, math.sqrt(6.0 / 1.42e-5))
    np.testing.assert_allclose(af.rotor_speed_min_radps, 0.0)
    np.testing.assert_allclose(af.arm_lengths_m, math.hypot(0.159, 0.159))
    speeds = np.array([300.0, 400.0, 500.0, 600.0])
    np.testing.assert_allclose(af.rotor_speeds(af.rotor_thrusts(speeds)), speeds)
    # without the constant an airframe says so rather than guess
    bare = Airframe(af.mass_kg, af.inertia_kgm2, af.rotor_positions_m, af.rotor_yaw_coeffs_m,
                    af.thrust_min_n, af.thrust_max_n)  # fmt: skip
    with pytest.raises(ValueError, match="no rotor_thrust_coeff"):
        bare.rotor_speeds(np.ones(4))
    with pytest.raises(ValueError, match="rotor_thrust_coeff"):
        Airframe(af.mass_kg, af.inertia_kgm2, af.rotor_positions_m, af.rotor_yaw_coeffs_m, af.thrust_min_n,
                 af.thrust_max_n, rotor_thrust_coeff=-1.0)  # fmt: skip


# -- the reference's feedforward ---------------------------------------------------------------------------------
R_CIRCLE, V_CAR = 5.0, 2.0
W_CAR = V_CAR / R_CIRCLE


def car_on_circle(t: float) -> tuple[FloatArray, FloatArray, FloatArray, float]:
    """The car's position, velocity and acceleration on a 5 m circle at 2 m/s (counter-clockwise), its heading."""
    a = W_CAR * t
    position = np.array([R_CIRCLE * math.sin(a), R_CIRCLE * (1.0 - math.cos(a)), 0.0])
    velocity = V_CAR * np.array([math.cos(a), math.sin(a), 0.0])
    acceleration = V_CAR * W_CAR * np.array([-math.sin(a), math.cos(a), 0.0])
    return position, velocity, acceleration, a


class ExactEstimator:
    """The car's true state on the circle, in a layout of the test's choosing (the truth: no filter)."""

    mode_names: tuple[str, ...] = ()

    def __init__(self, layout: tuple[str, ...] | None = CTRA_LAYOUT) -> None:
        self.layout = layout

    def step(self, t: float, z: Any = None, t_capture: Any = None, noise: Any = None) -> EstimatorStep:
        p, v, _, yaw = car_on_circle(t)
        values = {"x": p[0], "y": p[1], "z": p[2], "yaw": yaw, "v": V_CAR, "w": W_CAR, "a": 0.0,
                  "vx": v[0], "vy": v[1], "vz": 0.0}  # fmt: skip
        names = self.layout if self.layout is not None else CTRA_LAYOUT
        x = np.array([values[n] for n in names])
        e = CarEstimate(t, p, yaw, V_CAR, v, x, np.eye(x.size) * 1e-4, np.zeros(0), layout=self.layout)
        return EstimatorStep(e, "accepted" if z is not None else None)


class Recorder:
    """A controller that hovers and keeps what it was given."""

    def __init__(self, airframe: Airframe, steps: int = 10) -> None:
        self.airframe = airframe
        self.horizon_times = np.arange(1, steps + 1) * DT
        self.seen: list[tuple[FlightState, Reference]] = []

    def control(self, state: FlightState, reference: Reference, disturbance: Any = None) -> Any:
        self.seen.append((state, reference))
        return Command.wrench(self.airframe.hover_wrench), ControllerReport(optimizes=False)

    def reset(self) -> None:
        pass


def fly_circle(estimator: Any, predictor: Any, steps: int = 20, yaw: str = "follow") -> list[Reference]:
    af = read_airframe(load_model(500))
    controller = Recorder(af)
    ap = QuadtrackAutopilot(AutopilotConfig(yaw=yaw), estimator, predictor, controller, af, DT)  # type: ignore[arg-type]
    for k in range(steps):
        t = 1.0 + k * DT
        measured = StateMeasurement(t, np.array([0.0, 0.0, 1.0]), np.zeros(3), np.zeros(3), np.zeros(3))
        frame = CameraFrame(t, np.zeros(4)) if k % 5 == 0 else None
        ap.step(Observation(t, measured, frame))
    return [ref for _, ref in controller.seen]


@pytest.mark.parametrize("predictor", ["model", "polynomial"])
def test_the_reference_holds_the_car_now_with_its_acceleration_and_heading_rate(predictor: str) -> None:
    made = ModelPredictor() if predictor == "model" else PolynomialPredictor(PredictorConfig(kind="polynomial"), DT)
    references = fly_circle(ExactEstimator(), made, steps=80)
    ref, t = references[-1], 1.0 + 79 * DT
    assert ref.now is not None and ref.accelerations is not None and ref.yaw_rates is not None
    p, v, a, yaw = car_on_circle(t)
    offset = np.array(AutopilotConfig().offset_m)
    # (position m, velocity m/s, acceleration m/s^2, heading rad, heading rate rad/s): the model extrapolates the
    # circle exactly (its finite differences and the carrying back to now are what is left); the polynomial fits a
    # parabola to a circle (a centripetal 0.8 m/s^2 is a quarter off)
    tol = (1e-5, 1e-4, 1e-3, 1e-6, 1e-6) if predictor == "model" else (1e-2, 0.08, 0.35, 0.03, 0.08)
    np.testing.assert_allclose(ref.now.position, p + offset, atol=tol[0])
    np.testing.assert_allclose(ref.now.velocity, v, atol=tol[1])
    np.testing.assert_allclose(ref.now.acceleration, a, atol=tol[2])
    assert ref.now.yaw == pytest.approx(yaw, abs=tol[3])
    assert ref.now.yaw_rate == pytest.approx(W_CAR, abs=tol[4])
    for i, h in enumerate(np.arange(1, 11) * DT):  # and along the horizon
        _, _, a_h, _ = car_on_circle(t + h)
        np.testing.assert_allclose(ref.accelerations[i], a_h, atol=tol[2])
    np.testing.assert_allclose(ref.yaw_rates, W_CAR, atol=tol[4])
    # the positions, velocities and headings are the prediction's, as before
    np.testing.assert_allclose(ref.positions[0], car_on_circle(t + DT)[0] + offset, atol=tol[0])


def test_a_held_heading_has_no_heading_rate_and_a_hold_is_still() -> None:
    ref = fly_circle(ExactEstimator(), ModelPredictor(), yaw="hold")[-1]
    assert ref.yaw_rates is not None and ref.now is not None
    np.testing.assert_allclose(ref.yaw_rates, 0.0, atol=1e-12)
    assert ref.now.yaw_rate == 0.0
    hold = Reference.hold(np.array([1.0, 2.0, 3.0]), 0.5, 4)
    assert hold.now is not None and hold.accelerations is not None and hold.yaw_rates is not None
    np.testing.assert_array_equal(hold.now.position, [1.0, 2.0, 3.0])
    assert hold.now.yaw == 0.5 and hold.now.yaw_rate == 0.0 and not hold.accelerations.any()


def test_the_rate_matrix_differentiates_a_quadratic_exactly() -> None:
    times = np.array([0.02, 0.04, 0.06, 0.1, 0.2, 0.3])
    f = 3.0 + 2.0 * times - 4.0 * times**2
    np.testing.assert_allclose(rate_matrix(times) @ f, 2.0 - 8.0 * times, atol=1e-9)
    assert not rate_matrix(np.array([0.02])).any()
    assert not rate_matrix(np.array([0.02, 0.02])).any()  # times that do not increase: no rates, no warning


# -- the estimate's layout ---------------------------------------------------------------------------------------
def test_a_six_state_with_its_yaw_rate_is_read_by_name_not_as_the_five_state() -> None:
    six = ("x", "y", "z", "yaw", "v", "w")
    t = 1.0 + 19 * DT
    got = fly_circle(ExactEstimator(six), ModelPredictor())[-1]
    want = fly_circle(ExactEstimator(CTRA_LAYOUT), ModelPredictor())[-1]
    np.testing.assert_allclose(got.positions, want.positions, atol=1e-12)  # its w is read (a = 0 either way)
    assert float(np.linalg.norm(got.positions[-1] - car_on_circle(t + 0.2)[0] - [0, 0, 1])) < 1e-3
    reordered = ("yaw", "v", "x", "w", "y", "z")
    np.testing.assert_allclose(fly_circle(ExactEstimator(reordered), ModelPredictor())[-1].positions, want.positions)


@pytest.mark.parametrize(
    ("layout", "says"),
    [
        (("x", "y", "vx", "vy"), "its state (x, y, vx, vy) has no z, yaw, v"),
        (("x", "y", "z", "vx", "vy", "vz"), "its state (x, y, z, vx, vy, vz) has no yaw, v"),
        (None, "its state x has 6 entries and no layout"),
    ],
)
def test_a_predictor_refuses_an_estimate_it_cannot_read(layout: tuple[str, ...] | None, says: str) -> None:
    names = layout if layout is not None else ("x", "y", "z", "vx", "vy", "vz")
    x = np.arange(len(names), dtype=float)
    e = CarEstimate(0.0, np.zeros(3), 0.0, 1.0, np.zeros(3), x, np.eye(x.size), np.zeros(0), layout=layout)
    with pytest.raises(IncompatibleEstimate, match=re.escape(f"the model predictor cannot use the estimate: {says}")):
        ModelPredictor().observe(e)
    if layout is not None and "z" in layout:  # the known-inputs one reads yaw and v
        with pytest.raises(IncompatibleEstimate, match="has no yaw, v"):
            KnownInputsPredictor(lambda t: (0.0, 0.0), DT).observe(e)
    polynomial = PolynomialPredictor(PredictorConfig(kind="polynomial"), DT)  # the position alone
    polynomial.observe(e)
    assert polynomial.predict(np.array([0.02, 0.04])).positions.shape == (2, 3)
    assert CarEstimate(0.0, np.zeros(3), 0.0, 1.0, np.zeros(3), np.zeros(5), np.eye(5), np.zeros(0)).state_layout() == (
        PAPER_LAYOUT
    )  # an undeclared 5-state: the paper's


def four_state_estimator(context: PartContext) -> Any:
    """A car estimator whose state is [x y vx vy], undeclared: a third party's, as issue 32 met it."""

    class FourState:
        mode_names: tuple[str, ...] = ()

        def step(self, t: float, z: Any = None, t_capture: Any = None, noise: Any = None) -> EstimatorStep:
            if z is None:
                return EstimatorStep(None, None)
            x = np.array([z[0], z[1], 0.0, 0.0])
            e = CarEstimate(t, np.array(z[0:3]), float(z[3]), 0.0, np.zeros(3), x, np.eye(4), np.zeros(0))
            return EstimatorStep(e, "accepted")

    return FourState()


@pytest.mark.slow
def test_a_four_number_estimate_is_a_one_line_error_naming_the_estimator() -> None:
    scenario = load_scenario(PAPER, ["duration_s=1"])
    trace, outcome = build(scenario, estimator=four_state_estimator).run()
    m = scenario_metrics(scenario, trace, outcome, scenario.label, scenario.seed).to_dict()
    assert m["status"] == "error"
    reason = m["reason"]
    assert "\n" not in reason and "IndexError" not in reason, reason
    assert "the estimator plugin 'four_state_estimator" in reason  # the estimator is named, not quadtrack's predictor
    assert "cannot be used by the predictor plugin 'model'" in reason and "4 entries and no layout" in reason
    assert np.isfinite(trace.view("thrusts")).all()


# -- a RotorPy-SE3Control-shaped controller ------------------------------------------------------------------------
class SE3ControlShaped:
    """A geometric tracking controller (Lee, Leok and McClamroch 2010) in the shape of RotorPy's ``SE3Control``:
    built from a ``quad_params`` dict (mass, inertia, rotor positions and directions, k_eta, k_m, rotor speed
    limits), ``update(t, state, flat_output)`` with the state's ``x, v, q (xyzw), w`` and the flat outputs ``x,
    x_dot, x_ddot, x_dddot, x_ddddot, yaw, yaw_dot``, motor speeds out. Written for this test (gains for a 50 Hz
    loop); it converts nothing of quadtrack's own."""

    def __init__(self, quad_params: dict[str, Any]) -> None:
        self.mass = quad_params["mass"]
        self.inertia = np.diag([quad_params["Ixx"], quad_params["Iyy"], quad_params["Izz"]])
        self.k_eta, self.k_m = quad_params["k_eta"], quad_params["k_m"]
        self.speed_max = quad_params["rotor_speed_max"]
        self.g = 9.81
        self.kp_pos, self.kd_pos = np.array([6.5, 6.5, 15.0]), np.array([4.5, 4.5, 7.5])
        self.kp_att, self.kd_att = 110.0, 21.0
        arms = np.array([quad_params["rotor_pos"][k] for k in quad_params["rotor_pos"]])
        k = self.k_m / self.k_eta
        forces_to_wrench = np.vstack([np.ones(4), arms[:, 1], -arms[:, 0], k * quad_params["rotor_directions"]])
        self.wrench_to_forces = np.linalg.inv(forces_to_wrench)
        self.seen: list[tuple[dict[str, Any], dict[str, Any]]] = []

    def update(self, t: float, state: dict[str, Any], flat_output: dict[str, Any]) -> dict[str, Any]:
        self.seen.append((state, flat_output))
        e_x, e_v = state["x"] - flat_output["x"], state["v"] - flat_output["x_dot"]
        accel = np.clip(-self.kp_pos * e_x - self.kd_pos * e_v, -4.0, 4.0) + flat_output["x_ddot"]
        force = self.mass * (accel + np.array([0.0, 0.0, self.g]))
        rot = Rotation.from_quat(state["q"]).as_matrix()  # scipy's order, xyzw, as RotorPy's
        thrust = float(force @ rot[:, 2])
        b3 = force / np.linalg.norm(force)
        c1 = np.array([math.cos(flat_output["yaw"]), math.sin(flat_output["yaw"]), 0.0])
        b2 = np.cross(b3, c1)
        b2 /= np.linalg.norm(b2)
        rot_des = np.column_stack([np.cross(b2, b3), b2, b3])
        s = 0.5 * (rot_des.T @ rot - rot.T @ rot_des)
        e_r = np.array([s[2, 1], s[0, 2], s[1, 0]])
        e_w = state["w"] - np.array([0.0, 0.0, flat_output["yaw_dot"]])
        w = state["w"]
        moment = self.inertia @ (-self.kp_att * e_r - self.kd_att * e_w) + np.cross(w, self.inertia @ w)
        forces = self.wrench_to_forces @ np.r_[thrust, moment]
        speeds = np.sqrt(np.clip(forces, 0.0, None) / self.k_eta)
        return {"cmd_motor_speeds": np.minimum(speeds, self.speed_max), "cmd_thrust": thrust, "cmd_moment": moment}


class RotorPyAdapter:
    """quadtrack's ``Controller`` around an ``SE3Control``-shaped controller: the quaternion reordered (wxyz to
    xyzw), the reference's point now as the flat outputs, the motor speeds as rotor thrusts. Nothing else."""

    def __init__(self, context: PartContext) -> None:
        af = context.airframe
        self.airframe = af
        self.horizon_times = np.array([context.control_dt])  # only the point now is used
        quad_params = {
            "mass": af.mass_kg,
            "Ixx": af.inertia_kgm2[0],
            "Iyy": af.inertia_kgm2[1],
            "Izz": af.inertia_kgm2[2],
            "rotor_pos": {name: af.rotor_positions_m[i] for i, name in enumerate(af.rotor_names)},
            "rotor_directions": np.sign(af.rotor_yaw_coeffs_m),
            "k_eta": af.rotor_thrust_coeff,
            "k_m": float(abs(af.rotor_torque_coeffs[0])),
            "rotor_speed_min": float(af.rotor_speed_min_radps.min()),
            "rotor_speed_max": float(af.rotor_speed_max_radps.max()),
        }
        self.inner = SE3ControlShaped(quad_params)
        self.given: list[tuple[FlightState, Reference]] = []

    def control(
        self, state: FlightState, reference: Reference, disturbance: FloatArray | None = None
    ) -> tuple[Command, ControllerReport]:
        self.given.append((state, reference))
        now = reference.now
        assert now is not None
        q = state.quat_wxyz
        rotorpy_state = {"x": state.position, "v": state.velocity, "q": np.r_[q[1:], q[0]], "w": state.body_rates}
        flat_output = {"x": now.position, "x_dot": now.velocity, "x_ddot": now.acceleration, "x_dddot": np.zeros(3),
                       "x_ddddot": np.zeros(3), "yaw": now.yaw, "yaw_dot": now.yaw_rate}  # fmt: skip
        out = self.inner.update(state.t, rotorpy_state, flat_output)
        thrusts = self.airframe.rotor_thrusts(out["cmd_motor_speeds"])
        return Command.thrusts(thrusts), ControllerReport(optimizes=False)

    def reset(self) -> None:
        pass


@pytest.mark.slow
def test_a_rotorpy_se3control_shaped_adapter_flies_on_the_contract_alone() -> None:
    made: list[RotorPyAdapter] = []

    def adapter(context: PartContext) -> RotorPyAdapter:
        made.append(RotorPyAdapter(context))
        return made[-1]

    scenario = load_scenario(PAPER, ["duration_s=10"])
    trace, outcome = build(scenario, controller=adapter).run()
    m = scenario_metrics(scenario, trace, outcome, scenario.label, scenario.seed).to_dict()
    assert m["status"] == "ok", m["reason"]
    assert m["tracking"]["pos_rmse_steady_m"] < 0.05, m["tracking"]
    # what it was given is the contract's, reordered: the attitude of the state flown on, the reference's point now
    adapted, inner = made[0], made[0].inner
    for given, (state, flat) in zip(adapted.given[::97], inner.seen[::97], strict=True):
        np.testing.assert_allclose(Rotation.from_quat(state["q"]).as_matrix(), given[0].rotation, atol=1e-12)
        now = given[1].now
        assert now is not None and flat["x_ddot"] is now.acceleration and flat["yaw_dot"] == now.yaw_rate
    assert set(inner.seen[-1][1]) == {"x", "x_dot", "x_ddot", "x_dddot", "x_ddddot", "yaw", "yaw_dot"}
    # the car drives straight at 1.25 m/s: the point now moves with it, without turning
    speeds = [float(np.linalg.norm(f["x_dot"])) for _, f in inner.seen[250:]]
    np.testing.assert_allclose(speeds, 1.25, atol=0.15)  # the estimate's speed, filtered from noisy frames
    assert max(abs(f["yaw_dot"]) for _, f in inner.seen[250:]) < 0.05
