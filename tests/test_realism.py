"""A realistic world: each effect switched on alone changes the run the way physics says it should."""

from __future__ import annotations

import itertools
import math

import mujoco
import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from quadtrack.components.state import SensingConfig, StateSensor
from quadtrack.control.allocation import Allocator
from quadtrack.control.linear_model import LAG, POS, RATE, VEL, discretize, hover_continuous
from quadtrack.geometry import FloatArray, rpy_to_quat, yaw_to_quat
from quadtrack.loop.build import build
from quadtrack.loop.metrics import compute
from quadtrack.paths import SCENARIOS
from quadtrack.scenario import load_scenario
from quadtrack.world.aero import (
    DRYDEN_STATIONARY,
    FIRST_ORDER_OUT,
    SECOND_ORDER_OUT,
    Air,
    WorldConfig,
    dryden_length_scales,
    dryden_psd,
    dryden_step_matrices,
)
from quadtrack.world.scene import AirframeChanges, World, load_model, read_airframe

PAPER = SCENARIOS / "paper" / "straight_1.25.yaml"


def test_rotor_thrust_lags_by_its_time_constant() -> None:
    """A thrust step: the delivered thrust reaches 1 - 1/e of it one time constant later."""
    tau = 0.03
    world = World(load_model(1000, changes=AirframeChanges(rotor_time_constant_s=tau)))
    start = world.rotor_thrusts()
    np.testing.assert_allclose(start, world.model.key("hover").ctrl)  # spun up at the start
    world.set_rotor_thrusts(start + 2.0)
    rise = []
    for _ in range(100):
        world.step()
        rise.append(float(world.rotor_thrusts()[0] - start[0]) / 2.0)
    t63 = (int(np.argmax(np.array(rise) >= 1.0 - math.exp(-1.0))) + 1) * 1e-3
    assert t63 == pytest.approx(tau, abs=1.5e-3)
    instant = World(load_model(1000))
    instant.set_rotor_thrusts(start + 2.0)
    instant.step()
    np.testing.assert_allclose(instant.rotor_thrusts(), start + 2.0)  # without a lag: at once


def test_model_error_scales_the_plants_airframe_only() -> None:
    heavy = load_model(500, changes=AirframeChanges(mass_error=0.2, inertia_error=-0.1))
    nominal = read_airframe(load_model(500))
    assert read_airframe(heavy).mass_kg == pytest.approx(1.2 * nominal.mass_kg)
    np.testing.assert_allclose(read_airframe(heavy).inertia_kgm2, 0.9 * nominal.inertia_kgm2)


def test_drag_decelerates_a_coasting_quad() -> None:
    """Level flight at 2 m/s with thrust = weight and linear drag c: v(t) = v0 exp(-c t / m)."""
    c = 0.6
    parts = build(load_scenario(PAPER, [f"world.drag.linear_nspm=[{c}, {c}, {c}]", "duration_s=2"]))
    plant = parts.plant
    world = plant.world
    world.set_quad_pose(np.array([0.0, 0.0, 2.0]), yaw_to_quat(0.0))
    world._joint_qvel[0] = 2.0
    hover = world.model.key("hover").ctrl.copy()
    for _ in range(50):  # one second at 50 Hz
        plant.actuate(hover)
        plant.advance()
    v = world.quad_state().velocity_mps[0]
    assert v == pytest.approx(2.0 * math.exp(-c * 1.0 / 1.2), rel=0.01)
    still = build(load_scenario(PAPER, ["duration_s=2"])).plant  # no drag: it coasts on
    still.world.set_quad_pose(np.array([0.0, 0.0, 2.0]), yaw_to_quat(0.0))
    still.world._joint_qvel[0] = 2.0
    for _ in range(50):
        still.actuate(hover)
        still.advance()
    assert still.world.quad_state().velocity_mps[0] == pytest.approx(2.0, abs=1e-6)


def test_drag_acts_on_airspeed_in_body_axes() -> None:
    config = WorldConfig.model_validate(
        {
            "wind": {"mean_mps": [3.0, 0.0, 0.0]},
            "drag": {"linear_nspm": [0.1, 0.2, 0.4], "quadratic_nspm2": [0.01, 0, 0]},
        }
    )
    air = Air(config, np.random.default_rng(0))
    # a quad still in the air, turned 90 deg: the 3 m/s wind along world x is along its body -y
    force = air.drag_force(np.zeros(3), yaw_to_quat(math.pi / 2))
    np.testing.assert_allclose(force, [0.2 * 3.0, 0.0, 0.0], atol=1e-12)
    # flying into the wind at 1 m/s with heading 0: airspeed -4 m/s along body x
    force = air.drag_force(np.array([-1.0, 0.0, 0.0]), yaw_to_quat(0.0))
    np.testing.assert_allclose(force, [0.1 * 4.0 + 0.01 * 16.0, 0.0, 0.0], atol=1e-12)


def _gust_series(sd: list[float], mean: list[float], model: str, n: int, seed: int) -> FloatArray:
    """``n`` control periods of gusts (wind minus its mean, world frame) for a quad at rest 2 m up."""
    config = WorldConfig.model_validate({"wind": {"mean_mps": mean, "gust_sd_mps": sd, "gust_model": model}})
    air = Air(config, np.random.default_rng(seed))
    dt, position, still = 0.02, np.array([0.0, 0.0, 2.0]), np.zeros(3)
    samples = np.empty((n, 3))
    for k in range(n):
        samples[k] = air.advance(k * dt, dt, position, still)
    return samples - np.array(mean)


def test_gust_steps_are_the_exact_discretization_of_the_forming_filters() -> None:
    """The closed-form step is Van Loan's e^{A dt} and noise covariance of the cascade (scipy.linalg.expm), and
    keeps the stationary covariance stationary; u's and v's readings have unit variance."""
    a_cont = np.array([[-1.0, 0.0], [1.0, -1.0]])  # time in units of T, noise of unit intensity into x1
    b = np.array([[1.0], [0.0]])
    for a in (1e-4, 0.02, 0.3, 2.5):
        block = np.zeros((4, 4))
        block[:2, :2], block[:2, 2:], block[2:, 2:] = -a_cont, b @ b.T, a_cont.T
        e = scipy.linalg.expm(block * a)
        transition = e[2:, 2:].T
        noise = transition @ e[:2, 2:]
        got_transition, got_noise = dryden_step_matrices(a)
        np.testing.assert_allclose(got_transition, transition, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(got_noise, noise, rtol=1e-9, atol=1e-18)
        p = DRYDEN_STATIONARY
        np.testing.assert_allclose(got_transition @ p @ got_transition.T + got_noise, p, atol=1e-15)
    for out in (FIRST_ORDER_OUT, SECOND_ORDER_OUT):
        assert out @ DRYDEN_STATIONARY @ out == pytest.approx(1.0)


@pytest.mark.slow
def test_gusts_have_dryden_spectra_in_the_mean_wind_axes() -> None:
    """A long seeded series at V = 3 m/s (a 3 m/s mean wind along world y, the quad at rest) and h = 2 m: each
    axis's Welch PSD, averaged over ten log bands of 0.1-1 Hz, within 20 % of the analytic Dryden spectrum of
    MIL-F-8785C (u first order, v and w second order); the longitudinal spectrum is on world y, the lateral on
    world x (the bands are within 13 %). The first-order model's lateral spectrum is a third under there, its
    vertical one 54 % over to 30 % under (sampled: 29-40 % under, 62 % over to 29 % under: the test fails)."""
    sd, mean = [1.0, 0.6, 0.4], [0.0, 3.0, 0.0]
    samples = _gust_series(sd, mean, "dryden", 2**17, seed=7)
    np.testing.assert_allclose(samples.std(axis=0), [sd[1], sd[0], sd[2]], rtol=0.1)  # world x, y, z: v, u, w
    lengths = dryden_length_scales(2.0)  # at 2 m: about 15 m horizontally, 2 m vertically (MIL-F-8785C)
    assert lengths[0] == pytest.approx(15.4, abs=0.3) and lengths[1] == lengths[0] and lengths[2] == pytest.approx(2.0)
    freq, psd = scipy.signal.welch(samples, fs=50.0, nperseg=4096, axis=0)
    edges = np.geomspace(0.1, 1.0, 11)
    bands = [(freq >= lo) & (freq < hi) for lo, hi in itertools.pairwise(edges)]
    for world, axis, i in ((1, "u", 0), (0, "v", 1), (2, "w", 2)):
        analytic = dryden_psd(freq, sd[i], float(lengths[i]), 3.0, axis)
        ratio = np.array([psd[band, world].mean() / analytic[band].mean() for band in bands])
        assert np.all(np.abs(ratio - 1.0) < 0.2), (axis, ratio.round(3))
        if axis != "u":  # the first-order spectrum with the same length scale is not Dryden's here
            first_order = dryden_psd(freq, sd[i], float(lengths[i]), 3.0, "u")
            off = np.array([first_order[band].mean() / analytic[band].mean() for band in bands])
            assert np.max(np.abs(off - 1.0)) > 0.3


@pytest.mark.slow
def test_first_order_gusts_keep_their_name_and_spread() -> None:
    """``gust_model: first_order``: a first-order Gauss-Markov process per axis, the configured spread, and the
    vertical correlation exp(-tau V / L_w) at 1 m/s (the floor of V) in still air."""
    sd = [1.0, 1.0, 0.5]
    samples = _gust_series(sd, [0.0, 0.0, 0.0], "first_order", 100_000, seed=2)
    np.testing.assert_allclose(samples.std(axis=0), sd, rtol=0.1)
    lag = 25  # 0.5 s at 1 m/s: the vertical correlation exp(-0.5 / 2)
    rho = np.corrcoef(samples[:-lag, 2], samples[lag:, 2])[0, 1]
    assert rho == pytest.approx(math.exp(-0.5 / dryden_length_scales(2.0)[2]), abs=0.05)


@pytest.mark.slow
def test_the_state_estimate_has_the_configured_errors_and_delay() -> None:
    config = SensingConfig(latency_s=0.01, position_sd_m=0.005, position_drift_sd_m=0.05, drift_correlation_s=10.0)
    sensor = StateSensor(config, np.random.default_rng(4))
    world = World(load_model(500))
    quad = world.quad_state()
    white, drifts, vel, att, delays = [], [], [], [], []
    for k in range(200_000):
        t = k * 0.01
        assert sensor.next_sample_s == pytest.approx(t)
        sensor.sample(world.sensed(t, quad))
        m = sensor.read(t + 0.01)
        assert m is not None
        delays.append(t + 0.01 - m.t)
        white.append(m.position_m - quad.position_m - sensor.drift_m)
        drifts.append(sensor.drift_m)
        vel.append(m.velocity_mps - quad.velocity_mps)
        att.append(m.rpy_rad - quad.rpy_rad)
    np.testing.assert_allclose(delays, 0.01, atol=1e-9)
    np.testing.assert_allclose(np.std(white, axis=0), 0.005, rtol=0.05)
    np.testing.assert_allclose(np.std(vel, axis=0), config.velocity_sd_mps, rtol=0.05)
    np.testing.assert_allclose(np.std(att, axis=0), config.attitude_sd_rad, rtol=0.05)
    d = np.array(drifts)[:, 0]
    assert np.std(d) == pytest.approx(0.05, rel=0.2)  # 2000 s is 200 correlation times
    rho = np.corrcoef(d[:-1000], d[1000:])[0, 1]  # 10 s apart
    assert rho == pytest.approx(math.exp(-1.0), abs=0.12)


def test_body_frame_frames_are_the_car_seen_from_the_camera() -> None:
    """With a tilted, turned quad the body-frame measurement, mapped back with the true pose, is the car."""
    parts = build(
        load_scenario(PAPER, ["camera.frame=body", "camera.noise=1e-12", "camera.range_noise=[0,0,0]", "duration_s=1"])
    )
    plant, world = parts.plant, parts.plant.world
    world.set_quad_pose(np.array([0.3, -0.2, 1.4]), rpy_to_quat(0.1, -0.15, 0.7))
    world.set_car_pose(np.array([0.5, 0.1, 0.0]), 1.2)
    mujoco.mj_forward(world.model, world.data)
    frame = plant.observe().frame
    assert frame is not None and frame.frame == "body"
    cam_pos, cam_rot = world.camera_frame()
    np.testing.assert_allclose(cam_pos + cam_rot @ frame.z[:3], [0.5, 0.1, 0.0], atol=1e-5)
    assert frame.z[3] == pytest.approx(1.2 - 0.7, abs=1e-5)
    parts.autopilot._states.append((0.0, _state_of(world)))
    np.testing.assert_allclose(parts.autopilot._in_world(frame)[0], [0.5, 0.1, 0.0, 1.2], atol=1e-5)


def _state_of(world: World) -> np.ndarray:
    q = world.quad_state()
    return np.concatenate([q.position_m, q.velocity_mps, q.rpy_rad, q.body_rates_rps])


DRAG = "world.drag={linear_nspm: [0.12, 0.12, 0.24], quadratic_nspm2: [0.01, 0.01, 0.02]}"
PUSHES = [
    (["quad.model_error={mass: 0.2}"], [0.0, 0.0, -0.2 * 9.81]),  # hover needs 20 % more than the model thinks
    (["world.wind.mean_mps=[5, 0, 0]", DRAG], [(0.12 * 5 + 0.01 * 25) / 1.2, 0.0, 0.0]),  # drag of a 5 m/s wind
]


@pytest.mark.slow
@pytest.mark.parametrize(("overrides", "expected"), PUSHES)
def test_observer_finds_the_applied_push(overrides: list[str], expected: list[float]) -> None:
    """The quad holds position over a parked car; the disturbance estimate converges to the push, within 10 %."""
    hold = ["car.start.speed_mps=0", "quad.start={x_m: 0, y_m: 0, z_m: 1.0}", "duration_s=8"]
    parts = build(load_scenario(PAPER, [*overrides, *hold]))
    parts.run()
    d = parts.autopilot.disturbance
    np.testing.assert_allclose(d, expected, atol=0.1 * np.max(np.abs(expected)))


@pytest.mark.slow
@pytest.mark.parametrize("offset_free", [True, False])
def test_offset_free_cancels_a_heavier_airframe(offset_free: bool) -> None:
    overrides = ["quad.model_error={mass: 0.2}", f"mpc.offset_free={str(offset_free).lower()}", "duration_s=10"]
    parts = build(load_scenario(PAPER, overrides))
    trace, outcome = parts.run()
    bias = compute(trace, outcome, "x", 0).tracking.pos_bias_steady_m
    assert bias is not None
    if offset_free:
        assert bias < 0.005
    else:
        assert bias > 0.015  # the heavier quad hangs low


def test_lagged_model_matches_mujoco_transition_fd() -> None:
    """With a rotor lag, the MPC's 16-state model is MuJoCo's: the lag block and the wrench coupling of
    mjd_transitionFD (actuator activations as states) against the ZOH model of one physics step."""
    tau, h = 0.03, 0.002
    model = load_model(500, changes=AirframeChanges(rotor_time_constant_s=tau))
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
    world = World(model)
    data = world.data
    nv, na = model.nv, model.na
    a_mj = np.zeros((2 * nv + na, 2 * nv + na))
    b_mj = np.zeros((2 * nv + na, model.nu))
    mujoco.mjd_transitionFD(model, data, 1e-6, True, a_mj, b_mj, None, None)
    airframe = read_airframe(load_model(500))
    alloc = Allocator(airframe).matrix  # wrench = W thrusts; MuJoCo's activations are rotor thrusts
    ac, bc = hover_continuous(airframe, 0.0, tau)
    ad, bd = discretize(ac, bc, h)
    act = slice(2 * nv, 2 * nv + na)
    dof = model.joint("quad_root").dofadr[0]  # MuJoCo [dpos, drot, (car), vel, angvel, (car)] -> ours
    order = np.r_[dof : dof + 3, nv + dof : nv + dof + 3, dof + 3 : dof + 6, nv + dof + 3 : nv + dof + 6]
    # the lag: act(k+1) = e^(-h/tau) act + (1 - e^(-h/tau)) ctrl, per rotor = per wrench component
    np.testing.assert_allclose(np.diag(a_mj[act, act]), ad[LAG, LAG][0, 0], rtol=1e-6)
    np.testing.assert_allclose(np.diag(b_mj[act]), bd[LAG][0, 0], rtol=1e-6)
    # the delivered thrusts drive the body: MuJoCo's d(state)/d(act) against ours d(state)/d(wrench) W
    coupling = a_mj[np.ix_(order, np.arange(2 * nv, 2 * nv + na))]
    ours = ad[:12, LAG] @ alloc
    # MuJoCo's Euler step (actearly) and the exact ZOH model agree to first order: they differ by h / (2 tau)
    first_order = h / tau
    np.testing.assert_allclose(coupling[VEL][2], ours[VEL][2], rtol=first_order)
    np.testing.assert_allclose(coupling[RATE], ours[RATE], rtol=first_order, atol=1e-6)
    assert np.abs(coupling[VEL][:2]).max() < 1e-6 and np.abs(coupling[POS]).max() < 1e-5


REAL = SCENARIOS / "real" / "straight_1.25.yaml"


def test_estimator_is_told_the_quads_drift_moves_the_car_it_sees() -> None:
    """A body-frame camera places the car in the quad's own drifting frame: the estimator's process noise per
    control period carries the drift's increments, sd^2 (1 - exp(-2 dt / tau)), on x, y and z apart from the
    car's own (x, y, yaw, v); a world-frame camera does not see the drift."""
    body = load_scenario(REAL)
    sensing = body.quad.sensing
    assert sensing is not None and body.camera.frame == "body"
    dt = 1.0 / body.rates_hz.control
    drift = sensing.position_drift_sd_m**2 * (1.0 - math.exp(-2.0 * dt / sensing.drift_correlation_s))
    config = body.estimator_config()
    assert config.process_noise == body.car.process_noise  # on x, y, yaw, v: the car's own
    assert config.frame_drift_noise == pytest.approx(drift, rel=1e-12)  # on x, y, z: the frame's
    assert config.measurement_noise == pytest.approx(1e-4 + 0.005**2 + (1.0 * 0.01) ** 2)
    world = load_scenario(REAL, ["camera.frame=world"])
    assert world.estimator_config().process_noise == world.car.process_noise
    assert world.estimator_config().frame_drift_noise == 0.0
    assert world.estimator_config().measurement_noise == world.camera.noise


@pytest.mark.slow
def test_the_car_estimate_is_consistent_in_the_quads_own_frame() -> None:
    """In the realistic world the estimate is the car where the quad's own drifting state places it: against
    that (the true car plus the quad's own position error) its steady NEES is near the 3 of a consistent
    3-d position estimate; against the world truth its error is the drift's size."""
    trace, _ = build(load_scenario(REAL, seed=0)).run()
    valid = trace.view("est_valid")
    own_error = (trace.view("own_pos") - trace.view("quad_pos"))[valid]
    car = trace.view("car_pos")[valid]
    est, cov = trace.view("est_pos")[valid], trace.view("est_cov")[valid]
    steady = np.flatnonzero(valid) >= trace.steps // 2
    e = (est - (car + own_error))[steady]
    nees = np.einsum("ki,ki->k", e, np.linalg.solve(cov[steady], e[:, :, None])[:, :, 0])
    assert float(np.mean(nees)) < 6.0  # 13 when the drift's motion is not in the process noise
    error = np.linalg.norm(est - car, axis=1)
    assert np.sqrt(np.mean(error**2)) == pytest.approx(np.sqrt(np.mean(np.sum(own_error**2, axis=1))), rel=0.2)


@pytest.mark.slow
def test_the_estimate_is_consistent_in_the_quads_own_frame_not_the_worlds() -> None:
    """In the realistic world the car is estimated where the quad's drifting state places it: its NEES against the
    world truth counts the quad's drift, its NEES in the quad's own frame (``pos_nees_steady_own``, the truth moved
    by the state sensor's drift, a trace column) is about the 3 of a consistent 3-dof estimate."""
    from quadtrack.loop.metrics import scenario_metrics

    scenario = load_scenario(SCENARIOS / "real" / "straight_1.25.yaml")
    trace, outcome = build(scenario).run()
    drift = trace.view("sensors.state.drift_m")
    assert np.all(np.isfinite(drift)) and 0.01 < float(np.sqrt(np.mean(drift**2))) < 0.2  # 5 cm per axis stated
    est = scenario_metrics(scenario, trace, outcome, scenario.label, scenario.seed).to_dict()["estimation"]
    assert est["pos_nees_steady"] > 20.0
    assert 1.5 < est["pos_nees_steady_own"] < 5.0
    ideal = load_scenario(PAPER, ["duration_s=2"])
    trace, outcome = build(ideal).run()
    assert scenario_metrics(ideal, trace, outcome, "x", 0).to_dict()["estimation"]["pos_nees_steady_own"] is None
