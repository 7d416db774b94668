import dataclasses
import math

import mujoco
import numpy as np
import pytest

from quadtrack.contracts import Reference
from quadtrack.control.allocation import Allocator
from quadtrack.control.linear_model import (
    ATT,
    PITCH,
    POS,
    RATE,
    ROLL,
    STATE_DIM,
    VEL,
    YAW,
    HoverModel,
    discretize,
    hover_continuous,
)
from quadtrack.control.mpc import LinearMPC, MPCConfig, OSQPSettings
from quadtrack.world.scene import World, load_model, read_airframe

DT = 0.02


@pytest.fixture(scope="module")
def airframe():
    return read_airframe(load_model(500))


def hover_state(position=(0.0, 0.0, 1.0), yaw: float = 0.0) -> np.ndarray:
    x = np.zeros(STATE_DIM)
    x[POS] = position
    x[YAW] = yaw
    return x


def still_reference(mpc: LinearMPC, position, yaw: float = 0.0, floor: float = 0.3) -> Reference:
    P = mpc.P
    return Reference(np.tile(position, (P, 1)), np.zeros((P, 3)), np.full(P, yaw), np.full(P, floor))


def test_allocation_round_trip(airframe) -> None:
    alloc = Allocator(airframe)
    rng = np.random.default_rng(0)
    for _ in range(10):
        thrusts = rng.uniform(0, 6, 4)
        np.testing.assert_allclose(alloc.wrench_to_thrusts(alloc.thrusts_to_wrench(thrusts)), thrusts)
    np.testing.assert_allclose(alloc.wrench_to_thrusts(alloc.hover_wrench), airframe.weight_n / 4)


def test_zoh_discretization_matches_integration(airframe) -> None:
    a, b = hover_continuous(airframe, 0.3)
    ad, bd = discretize(a, b, DT)
    # integrate x' = A x + B u with a fine RK4 and constant u from x0
    rng = np.random.default_rng(1)
    x0, u = rng.normal(size=12), rng.normal(size=4)
    x = x0.copy()
    h = DT / 200
    for _ in range(200):
        k1 = a @ x + b @ u
        k2 = a @ (x + h / 2 * k1) + b @ u
        k3 = a @ (x + h / 2 * k2) + b @ u
        k4 = a @ (x + h * k3) + b @ u
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    np.testing.assert_allclose(ad @ x0 + bd @ u, x, atol=1e-10)


@pytest.mark.parametrize("yaw", [0.0, math.pi / 2, 2.5])
def test_linear_model_matches_mujoco_transition_fd(airframe, yaw: float) -> None:
    """The MPC's model is the plant's: compare with mjd_transitionFD at the hover keyframe.

    MuJoCo's tangent state is [pos, rotation vector (body frame), linear velocity (world), angular velocity
    (body)], its inputs the four rotor thrusts; ours is [pos, vel, roll pitch yaw, p q r] and the wrench. At
    hover the body-frame rotation vector is (roll, pitch, yaw) to first order, whatever the heading.
    """
    from quadtrack.geometry import yaw_to_quat

    world = World(load_model(500))
    model, data = world.model, world.data
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
    world.set_quad_pose(np.array([0.0, 0.0, 1.0]), yaw_to_quat(yaw))
    data.ctrl[:] = model.key("hover").ctrl
    nv = model.nv
    a_mj = np.zeros((2 * nv, 2 * nv))
    b_mj = np.zeros((2 * nv, model.nu))
    mujoco.mjd_transitionFD(model, data, 1e-6, True, a_mj, b_mj, None, None)
    # reorder MuJoCo's [dpos, drot, (car dofs), vel, angvel, (car dofs)] into ours [pos, vel, att, rate]
    dof = model.joint("quad_root").dofadr[0]
    order = np.r_[dof : dof + 3, nv + dof : nv + dof + 3, dof + 3 : dof + 6, nv + dof + 3 : nv + dof + 6]
    a_mj = a_mj[np.ix_(order, order)]
    b_mj = b_mj[order] @ np.linalg.inv(Allocator(airframe).matrix)  # per unit wrench
    h = model.opt.timestep
    ac, bc = hover_continuous(airframe, yaw)
    # the first-order blocks, entry by entry: MuJoCo's step is I + A h and B h to first order in h
    np.testing.assert_allclose(a_mj[VEL, ATT] / h, ac[VEL, ATT], atol=1e-3 * 9.81)  # tilt -> acceleration
    np.testing.assert_allclose(a_mj[POS, VEL] / h, ac[POS, VEL], atol=1e-6)
    np.testing.assert_allclose(a_mj[ATT, RATE] / h, ac[ATT, RATE], atol=1e-6)
    np.testing.assert_allclose(b_mj[VEL] / h, bc[VEL], rtol=1e-4, atol=1e-6)  # thrust -> acceleration
    np.testing.assert_allclose(b_mj[RATE] / h, bc[RATE], rtol=1e-4, atol=1e-4)  # torque -> angular accel
    # and everywhere the exact ZOH model of one physics step agrees with MuJoCo's to second order in h
    ad, bd = discretize(ac, bc, h)
    np.testing.assert_allclose(a_mj, ad, atol=9.81 * h * h)
    np.testing.assert_allclose(b_mj, bd, atol=np.abs(bc).max() * h * h)


def test_relinearization_rotates_tilt_coupling(airframe) -> None:
    a0, _ = hover_continuous(airframe, 0.0)
    a90, _ = hover_continuous(airframe, math.pi / 2)
    g = airframe.gravity_mps2
    # at yaw 0: pitch accelerates +x, roll accelerates -y
    assert a0[VEL.start, PITCH] == pytest.approx(g) and a0[VEL.start + 1, ROLL] == pytest.approx(-g)
    # at yaw 90: the body x axis points to world +y: pitch accelerates +y, roll accelerates +x
    assert a90[VEL.start + 1, PITCH] == pytest.approx(g) and a90[VEL.start, ROLL] == pytest.approx(g)
    assert abs(a90[VEL.start, PITCH]) < 1e-12 and abs(a90[VEL.start + 1, ROLL]) < 1e-12
    mpc = LinearMPC(airframe, MPCConfig(), DT)
    mpc.solve(hover_state(yaw=math.pi / 2), still_reference(mpc, (0.0, 1.0, 1.0), yaw=math.pi / 2))
    assert mpc.model.yaw == pytest.approx(math.pi / 2)
    np.testing.assert_allclose(mpc.model.a, HoverModel.at(airframe, math.pi / 2, DT).a)


def test_zero_error_gives_hover(airframe) -> None:
    mpc = LinearMPC(airframe, MPCConfig(), DT)
    res = mpc.solve(hover_state(), still_reference(mpc, (0.0, 0.0, 1.0)))
    assert res.solved
    np.testing.assert_allclose(res.wrench, [airframe.weight_n, 0, 0, 0], atol=1e-3)
    np.testing.assert_allclose(res.thrusts, airframe.weight_n / 4, atol=1e-3)


def test_unconstrained_solution_matches_closed_form(airframe) -> None:
    tight = OSQPSettings(eps_abs=1e-9, eps_rel=1e-9, max_iter=20000, polishing=True)
    mpc = LinearMPC(airframe, MPCConfig(osqp=tight), DT)
    x = hover_state((0.05, -0.03, 0.98), yaw=0.02)
    x[VEL] = (0.05, 0.0, -0.02)
    ref = still_reference(mpc, (0.0, 0.0, 1.0))
    res = mpc.solve(x, ref)
    assert res.solved
    # no constraint is active: tilt stays well inside the 25 deg limit over the whole horizon
    assert np.max(np.abs(res.predicted[:, ATT][:, :2])) < math.radians(18)
    u_closed = mpc.unconstrained(x, ref)
    np.testing.assert_allclose(res.wrench - mpc.allocator.hover_wrench, u_closed[:4], rtol=1e-5, atol=1e-7)


@pytest.mark.parametrize("yaw", [0.6, 1.9, -2.7])
def test_relinearized_solution_matches_closed_form_with_unequal_weights(airframe, yaw: float) -> None:
    """After relinearizing about a new heading, OSQP solves the same problem as the dense closed form: its fixed
    sparsity pattern holds every Hessian entry that appears at any heading (weights that differ per axis make
    the heading-dependent entries matter)."""
    tight = OSQPSettings(eps_abs=1e-9, eps_rel=1e-9, max_iter=20000, polishing=True)
    mpc = LinearMPC(airframe, MPCConfig(position_weight=(500.0, 50.0, 200.0), osqp=tight), DT)
    x = hover_state((0.04, -0.05, 0.97), yaw=yaw)
    x[VEL] = (0.05, -0.04, 0.01)
    ref = still_reference(mpc, (0.0, 0.0, 1.0), yaw=yaw)
    res = mpc.solve(x, ref)
    assert res.solved and mpc.model.yaw == pytest.approx(yaw)  # relinearized at this heading
    assert np.max(np.abs(res.predicted[:, ATT][:, :2])) < math.radians(18)  # no constraint active
    np.testing.assert_allclose(
        res.wrench - mpc.allocator.hover_wrench, mpc.unconstrained(x, ref)[:4], rtol=1e-5, atol=1e-7
    )


def simulate_linear(mpc: LinearMPC, x: np.ndarray, ref: Reference, steps: int):
    """Closed loop on the MPC's own model; returns states (steps+1, 12) and results."""
    xs, results = [x.copy()], []
    for _ in range(steps):
        res = mpc.solve(x, ref)
        results.append(res)
        x = mpc.model.a @ mpc.model.deviation(x) + mpc.model.b @ (res.wrench - mpc.allocator.hover_wrench)
        x[YAW] += mpc.model.yaw
        xs.append(x.copy())
    return np.array(xs), results


def test_aggressive_step_respects_rotor_limits_and_soft_constraints(airframe) -> None:
    config = MPCConfig(tilt_limit_deg=20.0)
    mpc = LinearMPC(airframe, config, DT)
    xs, results = simulate_linear(mpc, hover_state((0.0, 0.0, 1.0)), still_reference(mpc, (5.0, 0.0, 1.0)), 300)
    thrusts = np.array([r.thrusts for r in results])
    raw = np.array([mpc.allocator.wrench_to_thrusts(r.wrench) for r in results])
    assert all(r.solved for r in results)
    assert np.all(thrusts >= airframe.thrust_min_n) and np.all(thrusts <= airframe.thrust_max_n)
    assert np.all(raw >= airframe.thrust_min_n - 1e-2) and np.all(raw <= airframe.thrust_max_n + 1e-2)
    tilt = np.degrees(np.abs(xs[:, ATT][:, :2]).max())
    assert 15.0 < tilt < 20.5  # the limit is reached and held, within a small tolerance
    assert np.linalg.norm(xs[-1, POS] - [5.0, 0.0, 1.0]) < 0.02


def combined_tilt_deg(xs: np.ndarray) -> float:
    """The largest angle between the body's z axis and the vertical (ZYX Euler angles: cos = cos roll cos pitch)."""
    return float(np.degrees(np.arccos(np.cos(xs[:, ROLL]) * np.cos(xs[:, PITCH]))).max())


def test_tilt_limit_bounds_the_tilt_not_only_roll_and_pitch(airframe) -> None:
    """A diagonal step wants a roll and a pitch at once: with a box on each the quad tilted by 28 deg at a 20 deg
    limit (at 50 deg, 65 deg, where four rotors at full thrust no longer hold it up). The octagon's diagonals
    hold the tilt itself within its vertices (1.08 times the limit) and the limit is still reached."""
    mpc = LinearMPC(airframe, MPCConfig(tilt_limit_deg=20.0), DT)
    xs, results = simulate_linear(mpc, hover_state((0.0, 0.0, 1.0)), still_reference(mpc, (5.0, 5.0, 1.0)), 300)
    assert all(r.solved for r in results)
    assert 18.0 < combined_tilt_deg(xs) < 20.0 * 1.083 + 0.5
    assert np.linalg.norm(xs[-1, POS] - [5.0, 5.0, 1.0]) < 0.3


def test_a_reference_far_away_keeps_the_soft_limits(airframe) -> None:
    """A target 40 m away: the tracking cost of the whole error would outweigh the tilt's slack penalty (the quad
    tilted by 30 deg at a 20 deg limit, ADMM needing 2000 iterations). The reference brought to within
    max_position_error_m keeps the limit and the problem easy; the quad flies at the limit towards the target."""
    mpc = LinearMPC(airframe, MPCConfig(tilt_limit_deg=20.0), DT)
    xs, results = simulate_linear(mpc, hover_state((0.0, 0.0, 1.0)), still_reference(mpc, (40.0, 0.0, 1.0)), 400)
    assert all(r.solved for r in results) and max(r.iterations for r in results) <= mpc.config.osqp.max_iter
    assert combined_tilt_deg(xs) < 20.5
    assert combined_tilt_deg(xs[:60]) > 19.0  # at the limit while far away
    assert np.linalg.norm(xs[-1, POS] - [40.0, 0.0, 1.0]) < 5.0


def test_a_solve_stopped_at_the_iteration_limit_carries_on(airframe) -> None:
    """A solve that reaches max_iter continues from its iterate (retry_factor times max_iter more) instead of falling
    back, and the next solve has the first limit again."""
    ref = still_reference(LinearMPC(airframe, MPCConfig(), DT), (3.0, -2.0, 2.0))
    x = hover_state((0.0, 0.0, 1.0))
    short = MPCConfig(tilt_limit_deg=20.0, osqp=OSQPSettings(max_iter=10, retry_factor=0))
    assert not LinearMPC(airframe, short, DT).solve(x, ref).solved
    retried = dataclasses.replace(short, osqp=OSQPSettings(max_iter=10, retry_factor=400))
    mpc = LinearMPC(airframe, retried, DT)
    res = mpc.solve(x, ref)
    assert res.solved and res.iterations > 10 and mpc.not_solved == 0
    assert mpc._solver.max_iter == 10 and mpc.solve(x, ref).solved  # the next solve, warm started


def test_altitude_floor_holds(airframe) -> None:
    mpc = LinearMPC(airframe, MPCConfig(), DT)
    ref = still_reference(mpc, (0.0, 0.0, 0.0), floor=0.8)
    xs, results = simulate_linear(mpc, hover_state((0.0, 0.0, 1.5)), ref, 200)
    assert all(r.solved for r in results)
    assert xs[:, 2].min() > 0.8 - 0.01
    assert xs[-1, 2] == pytest.approx(0.8, abs=0.02)


def test_speed_limit_holds(airframe) -> None:
    mpc = LinearMPC(airframe, MPCConfig(speed_limit_mps=1.0), DT)
    xs, results = simulate_linear(mpc, hover_state(), still_reference(mpc, (6.0, 0.0, 1.0)), 400)
    # ADMM's tail where the speed limit releases on arrival: a solve that stops at the iteration limit carries on
    assert all(r.solved for r in results)
    assert np.abs(xs[:, VEL]).max() < 1.05
    assert np.linalg.norm(xs[-1, POS] - [6.0, 0.0, 1.0]) < 0.05


def test_linear_closed_loop_converges_from_two_meters(airframe) -> None:
    mpc = LinearMPC(airframe, MPCConfig(), DT)
    start = hover_state((-2.0 / math.sqrt(3), 2.0 / math.sqrt(3), 1.0 + 2.0 / math.sqrt(3)))
    xs, _ = simulate_linear(mpc, start, still_reference(mpc, (0.0, 0.0, 1.0)), 250)
    err = np.linalg.norm(xs[:, POS] - [0.0, 0.0, 1.0], axis=1)
    assert err[0] == pytest.approx(2.0)
    assert err[-1] < 0.01 and np.abs(xs[-1, VEL]).max() < 0.01
    assert mpc.not_solved == 0


def test_failed_solve_falls_back_never_nan(airframe) -> None:
    config = MPCConfig(osqp=OSQPSettings(retry_factor=0))  # a solve at the iteration limit is not solved
    mpc = LinearMPC(airframe, config, DT)
    ref = still_reference(mpc, (1.0, 0.0, 1.0))
    first = mpc.solve(hover_state(), ref)
    assert first.solved
    # poison the next solve: a single ADMM iteration cannot converge
    mpc._solver.update_settings(max_iter=1)
    res = mpc.solve(hover_state((0.01, 0, 1)), ref)
    assert not res.solved and res.fallback == "plan" and mpc.not_solved == 1
    assert np.all(np.isfinite(res.thrusts))
    assert np.all(res.thrusts >= airframe.thrust_min_n) and np.all(res.thrusts <= airframe.thrust_max_n)
    nan_state = hover_state()
    nan_state[RATE] = np.nan
    res = mpc.solve(nan_state, ref)
    assert not res.solved and np.all(np.isfinite(res.thrusts))
    fresh = LinearMPC(airframe, dataclasses.replace(config), DT)
    fresh._solver.update_settings(max_iter=1)
    res = fresh.solve(hover_state((3.0, 0, 1)), ref)
    assert res.fallback == "hover"
    np.testing.assert_allclose(res.thrusts, airframe.weight_n / 4)


def test_ctrl_c_caught_by_osqp_is_raised(airframe) -> None:
    """OSQP handles SIGINT inside its C loop and returns status 'interrupted'; the MPC must not swallow it."""
    mpc = LinearMPC(airframe, MPCConfig(), DT)
    real_solve = mpc._solver.solve

    def interrupted():
        return dataclasses.replace(real_solve(), status_val=10)  # osqp.SolverStatus.OSQP_SIGINT

    mpc._solver.solve = interrupted
    with pytest.raises(KeyboardInterrupt):
        mpc.solve(hover_state(), still_reference(mpc, (0.0, 0.0, 1.0)))


def test_rotor_lag_comes_from_the_airframe(airframe) -> None:
    """The rotor time constant is the airframe's: with one, the model has the lag's 4 states."""
    plain = LinearMPC(airframe, MPCConfig(), DT)
    assert plain.state_dim == plain.n == STATE_DIM and not plain.models_rotor_lag
    lagged = LinearMPC(dataclasses.replace(airframe, rotor_time_constant_s=0.03), MPCConfig(), DT)
    assert lagged.state_dim == lagged.n == 16 and lagged.models_rotor_lag
    np.testing.assert_array_equal(lagged.model.a, HoverModel.at(airframe, 0.0, DT, 0.03).a)
    x = np.zeros(16)
    x[POS] = (0.2, 0.0, 1.0)
    assert lagged.solve(x, still_reference(lagged, (0.0, 0.0, 1.0))).predicted.shape == (lagged.P, 16)


def test_horizon_times_are_the_control_instants(airframe) -> None:
    mpc = LinearMPC(airframe, MPCConfig(horizon=12, control_horizon=4), DT)
    np.testing.assert_array_equal(mpc.horizon_times, np.arange(1, 13, dtype=float) * DT)
    with pytest.raises(ValueError):
        mpc.horizon_times[0] = 0.0  # read-only


def test_a_soft_family_is_one_table_entry(airframe, monkeypatch) -> None:
    """A family added to SOFT_FAMILIES (here |vz| <= 0.5 m/s) gets its rows, slack, bounds and per-step vectors
    from the table alone, and holds."""
    from quadtrack.control import mpc as mpc_module

    climb = mpc_module.SoftFamily("climb", (VEL.start + 2,), upper=lambda c: 0.5, lower=lambda c: -0.5)
    monkeypatch.setattr(mpc_module, "SOFT_FAMILIES", (*mpc_module.SOFT_FAMILIES, climb))
    mpc = LinearMPC(airframe, MPCConfig(slack_penalty=(1.0, 1.0, 1.0, 1.0, 1.0, 1.0)), DT)
    assert mpc.n_families == 4 and mpc.n_slack == 4 * mpc.P and mpc._turnable  # vz does not see a turn
    x = hover_state((0.0, 0.0, 1.0), yaw=0.7)
    ref = still_reference(mpc, (0.0, 0.0, 3.0), yaw=0.7)
    x_dev, r, d = mpc._prepare(x, ref, np.array([0.1, 0.0, -0.2]))
    q, lo, up = (a.copy() for a in mpc._vectors(x_dev, r, d))
    q_s, lo_s, up_s = mpc._step_vectors(x_dev, r, d)
    np.testing.assert_allclose(q_s, q * mpc._d, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(lo_s, np.maximum(lo, -1e30), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(up_s, np.minimum(up, 1e30), rtol=1e-9, atol=1e-9)
    xs, results = simulate_linear(mpc, x, ref, 300)
    assert all(r.solved for r in results)
    assert np.abs(xs[:, VEL.start + 2]).max() < 0.52
    assert np.linalg.norm(xs[-1, POS] - [0.0, 0.0, 3.0]) < 0.02
    with pytest.raises(ValueError, match="climb"):
        LinearMPC(airframe, MPCConfig(), DT)  # five penalties for six families


@pytest.mark.slow
def test_controllers_of_one_airframe_config_and_period_share_their_set_up_and_solve_alike(airframe, monkeypatch):
    """A bench worker's runs build the MPC's matrices once: a second LinearMPC of the same airframe, config and
    period reuses the first's set-up (read-only) and solves exactly as one set up afresh; another config does not."""
    from quadtrack.control import mpc as mpc_module

    monkeypatch.setattr(mpc_module, "_SETUPS", type(mpc_module._SETUPS)())
    config = MPCConfig(speed_limit_mps=2.0)  # not turnable: the turn below relinearizes the matrices too
    x = hover_state((0.3, -0.2, 1.0), yaw=0.4)
    ref = still_reference(LinearMPC(airframe, config, DT), (1.0, 0.5, 1.5), yaw=1.2)

    def flown(mpc: LinearMPC) -> np.ndarray:
        return np.array([r.thrusts for r in simulate_linear(mpc, x, ref, 40)[1]])

    first = LinearMPC(airframe, config, DT)
    second = LinearMPC(airframe, config, DT)
    assert len(mpc_module._SETUPS) == 1 and second._m is first._m and second._y_shift is first._y_shift
    assert not second._m.hessian.flags.writeable and not second._d.flags.writeable
    assert second._solver is not first._solver
    assert LinearMPC(airframe, dataclasses.replace(config, horizon=20), DT)._m is not first._m
    assert len(mpc_module._SETUPS) == 2
    reference = flown(first)
    monkeypatch.setattr(mpc_module, "_SETUPS", type(mpc_module._SETUPS)())  # afresh: nothing to share
    np.testing.assert_array_equal(flown(second), reference)
    np.testing.assert_array_equal(flown(LinearMPC(airframe, config, DT)), reference)
