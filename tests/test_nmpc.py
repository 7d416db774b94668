"""The nonlinear MPC (``quadtrack.control.nmpc``): its prediction model against MuJoCo's rollouts at 0, 30 and 45
deg of tilt, its Jacobians against finite differences, the paper's run within the LMPC's accuracy, its params
(a frozen dataclass; the plugin's section derived from it) refused in one line, and no non-finite thrust ever (a
failed QP falls back as the LMPC's does)."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from quadtrack.builtins import NMPCSection
from quadtrack.contracts import FlightState, Reference
from quadtrack.control.linear_model import HoverModel
from quadtrack.control.mpc import MPCConfig
from quadtrack.control.nmpc import NMPCController, NMPCParams, RigidBodyModel
from quadtrack.control.qp import OSQPSettings
from quadtrack.geometry import rpy_to_quat
from quadtrack.loop.build import build
from quadtrack.loop.metrics import compute
from quadtrack.paths import SCENARIOS
from quadtrack.scenario import load_scenario
from quadtrack.tools.cli import main
from quadtrack.world.scene import AirframeChanges, World, load_model, read_airframe

DT = 0.02
PAPER = SCENARIOS / "paper" / "straight_1.25.yaml"
TURN = SCENARIOS / "aggressive" / "turn_0.9g.yaml"


def _state(world: World, lagged: bool) -> np.ndarray:
    s = world.quad_state()
    x = np.r_[s.position_m, s.velocity_mps, s.rpy_rad, s.body_rates_rps]
    return np.r_[x, world.rotor_thrusts()] if lagged else x


@pytest.mark.parametrize("lag", [0.0, 0.03])
@pytest.mark.parametrize("tilt_deg", [0.0, 30.0, 45.0])
def test_the_prediction_model_is_mujocos_rollout(tilt_deg: float, lag: float) -> None:
    """0.6 s (the horizon) from a banked, moving, turning state under varying rotor thrusts: the NMPC's model
    stays within MuJoCo's own integration error (its semi-implicit Euler at 500 Hz moves a body accelerating at
    1 g by h a T / 2 = 0.6 cm over 0.6 s), where the LMPC's hover model is 30-90 cm off at 30-45 deg."""
    model = load_model(500, changes=AirframeChanges(rotor_time_constant_s=lag))
    airframe = read_airframe(model)
    world = World(model)
    tilt = math.radians(tilt_deg)
    world.set_quad_pose(np.array([0.0, 0.0, 3.0]), rpy_to_quat(tilt, 0.0, 0.6))
    world.data.qvel[0:6] = [4.0, -2.0, 0.3, 0.3, -0.2, 0.5]  # world velocity, body rates
    mujoco.mj_forward(world.model, world.data)
    lagged = lag > 0.0
    x0 = _state(world, lagged)
    base = airframe.weight_n / 4.0 / math.cos(tilt)
    k = np.arange(30)[:, None]
    thrusts = base + 0.15 * np.hstack([np.sin(0.3 * k), -np.sin(0.3 * k), np.cos(0.2 * k), -np.cos(0.2 * k)])
    for u in thrusts:
        world.set_rotor_thrusts(u)
        world.step(10)
    truth = _state(world, lagged)
    rigid = RigidBodyModel(airframe, DT)
    x = x0.copy()
    for u in thrusts:
        x = rigid.step(x[None], u[None], np.zeros(3), jacobians=False)[0][0]
    err = x - truth
    assert np.abs(err[0:3]).max() < 0.01  # m
    assert np.abs(err[3:6]).max() < 0.01  # m/s
    assert np.abs(err[6:9]).max() < math.radians(0.2)
    assert np.abs(err[9:12]).max() < 0.005  # rad/s
    if lagged:
        assert np.abs(err[12:16]).max() < 1e-3  # N: the rotor lag as MuJoCo's filterexact actuators
    hover = HoverModel.at(airframe, 0.6, DT, lag)
    dev = hover.deviation(x0[:12])
    if lagged:
        dev = np.r_[dev, airframe.allocation @ x0[12:] - airframe.hover_wrench]
    for u in thrusts:
        dev = hover.a @ dev + hover.b @ (airframe.allocation @ u - airframe.hover_wrench)
    if tilt_deg >= 30.0:
        assert np.abs(dev[0:3] - truth[0:3]).max() > 0.3  # what the NMPC is for


@pytest.mark.parametrize("lag", [0.0, 0.03])
def test_the_jacobians_are_the_models(lag: float) -> None:
    """The Jacobians, of the continuous-time model and of its RK4 step over a shooting interval, are exact:
    central differences agree to 1e-6, at 34 deg of roll and 3 rad/s."""
    airframe = read_airframe(load_model(500, changes=AirframeChanges(rotor_time_constant_s=lag)))
    rigid = RigidBodyModel(airframe, 2 * DT)
    x = np.r_[0.0, 0.0, 2.0, 3.0, -1.0, 0.5, 0.6, -0.5, 1.0, 3.0, -2.5, 1.3, [3.0, 2.5, 3.2, 2.8][: rigid.n - 12]]
    u, d = np.array([4.0, 2.0, 3.5, 3.0]), np.array([0.1, -0.2, 0.3])
    _, fx, fu = rigid.derivatives(x[None], u[None], d)
    _, a, b = rigid.step(x[None], u[None], d)
    assert fx is not None and fu is not None and a is not None and b is not None
    eps = 1e-6

    def central(fn, at: np.ndarray) -> np.ndarray:
        return np.array([(fn(at + eps * e) - fn(at - eps * e)) / (2 * eps) for e in np.eye(at.size)]).T

    np.testing.assert_allclose(
        fx[0], central(lambda v: rigid.derivatives(v[None], u[None], d, False)[0][0], x), atol=1e-6
    )
    np.testing.assert_allclose(
        fu[0], central(lambda v: rigid.derivatives(x[None], v[None], d, False)[0][0], u), atol=1e-6
    )
    a_fd = central(lambda v: rigid.step(v[None], u[None], d, False)[0][0], x)
    b_fd = central(lambda v: rigid.step(x[None], v[None], d, False)[0][0], u)
    np.testing.assert_allclose(a[0], a_fd, atol=1e-6)
    np.testing.assert_allclose(b[0], b_fd, atol=1e-6)


def _steady(*overrides: str, path=PAPER):
    trace, outcome = build(load_scenario(path, list(overrides))).run()
    return compute(trace, outcome, "run", 0)


@pytest.mark.slow
def test_it_flies_the_paper_run_within_the_lmpcs_accuracy() -> None:
    lmpc, nmpc = _steady(), _steady("controller.kind=nmpc")
    assert nmpc.status == "ok" and nmpc.solver.not_solved == 0
    assert lmpc.tracking.pos_rmse_steady_m is not None and nmpc.tracking.pos_rmse_steady_m is not None
    assert nmpc.tracking.pos_rmse_steady_m < 1.1 * lmpc.tracking.pos_rmse_steady_m + 0.001


@pytest.mark.slow
def test_it_tracks_the_09g_turn_with_half_the_lmpcs_error() -> None:
    """10 m/s at 50 deg/s, 42 deg of bank, with the perfect prediction (only the controller tested): the LMPC's
    hover model leaves 4.5 cm of steady error (it banks to its 50 deg limit), the NMPC 2.2 cm (5 trials each,
    README); here seed 0, within 3 cm and at most 0.6 of the LMPC's."""
    perfect = ("estimator.kind=paper", "estimator.inputs=known")
    lmpc = _steady(*perfect, path=TURN)
    nmpc = _steady(*perfect, "controller.kind=nmpc", path=TURN)
    assert lmpc.status == "ok" and nmpc.status == "ok" and nmpc.solver.not_solved == 0
    assert lmpc.tracking.pos_rmse_steady_m is not None and nmpc.tracking.pos_rmse_steady_m is not None
    assert nmpc.tracking.pos_rmse_steady_m < min(0.03, 0.6 * lmpc.tracking.pos_rmse_steady_m)


@pytest.mark.parametrize(
    ("override", "words"),
    [
        ("controller.params.node_periods=0", ("controller.params.node_periods", "greater than or equal to 1", "0")),
        ("controller.params.substep=2", ("controller.params.substep", "did you mean substeps?")),
        ("controller.params.disturbance=hover", ("controller.params.disturbance", "'hover'")),
    ],
)
def test_bad_params_are_refused_in_one_line(
    override: str, words: tuple[str, ...], capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["run", str(PAPER), "--no-rrd", "--set", "controller.kind=nmpc", "--set", override]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and all(w in err for w in words), err


def test_the_params_are_a_frozen_dataclass_and_the_plugins_section_is_derived_from_it() -> None:
    assert dataclasses.is_dataclass(NMPCParams) and not hasattr(NMPCParams, "model_validate")
    with pytest.raises(dataclasses.FrozenInstanceError):
        NMPCParams().node_periods = 3  # type: ignore[misc]
    fields = {f.name: f.default for f in dataclasses.fields(NMPCParams)}
    assert {k: v.default for k, v in NMPCSection.model_fields.items()} == fields  # the same keys and defaults
    given = {"node_periods": 3, "substeps": 2, "disturbance": "autopilot", "eps": 1e-4, "polish": False}
    assert NMPCSection.model_validate(given).build(NMPCParams) == NMPCParams(**given)  # type: ignore[arg-type]


def test_the_pure_packages_import_no_pydantic(tmp_path: Path) -> None:
    """NMPCParams was the last pydantic model in quadtrack.control and quadtrack.estimation: every module of both,
    imported in a fresh interpreter, leaves pydantic unimported (a scenario's section is derived from their
    dataclasses on the simulator's side)."""
    root = Path(__file__).resolve().parent.parent
    modules = [f"quadtrack.{d}.{p.stem}" for d in ("control", "estimation") for p in sorted((root / d).glob("*.py"))]
    code = "".join(f"import {m}\n" for m in modules if not m.endswith("__init__"))
    code += "import sys\nprint(sorted(m for m in sys.modules if m.split('.')[0] in ('pydantic', 'pydantic_core')))\n"
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=True)
    assert "quadtrack.control.nmpc" in code and out.stdout.strip() == "[]"


def test_a_horizon_its_intervals_do_not_divide_is_refused_in_one_line() -> None:
    airframe = read_airframe(load_model(500))
    with pytest.raises(ValueError, match=r"^controller.params.node_periods \(4\) must divide mpc.horizon \(30\)$"):
        NMPCController(airframe, MPCConfig(), DT, NMPCParams(node_periods=4))


def test_no_non_finite_thrust_ever_and_a_failed_qp_falls_back_to_the_plan() -> None:
    airframe = read_airframe(load_model(500))
    starved = MPCConfig(osqp=OSQPSettings(max_iter=1, retry_factor=0))  # every QP stops unsolved
    hover_x = np.r_[0.0, 0.0, 1.0, np.zeros(9)]
    far = Reference.hold(np.array([2.0, -1.0, 2.0]), 0.3, 30)
    nmpc = NMPCController(airframe, MPCConfig(), DT)
    command, report = nmpc.control(FlightState(0.0, hover_x, np.zeros(4)), far, np.zeros(3))
    assert report.solved and report.planned_positions is not None and report.planned_positions.shape == (30, 3)
    nan_state = hover_x.copy()
    nan_state[4] = np.nan
    command, report = nmpc.control(FlightState(DT, nan_state, np.zeros(4)), far, np.zeros(3))
    assert not report.solved and report.fallback == "plan" and np.all(np.isfinite(command.value))
    assert command.problem() is None
    nmpc.reset()
    command, report = nmpc.control(FlightState(0.0, nan_state, np.zeros(4)), far, None)
    assert report.fallback == "hover" and np.allclose(command.value, airframe.weight_n / 4)
    failing = NMPCController(airframe, starved, DT)
    command, report = failing.control(FlightState(0.0, hover_x, np.zeros(4)), far, None)
    assert not report.solved and report.fallback == "hover" and command.problem() is None
    low, high = airframe.thrust_min_n, airframe.thrust_max_n
    for step in range(1, 4):  # a plan from a solved step, then unsolved steps fly its next inputs
        solver = nmpc if step == 1 else failing
        if step == 2:
            failing._xs, failing._us, failing._planned = nmpc._xs, nmpc._us, True
        command, report = solver.control(FlightState(step * DT, hover_x, np.zeros(4)), far, None)
        assert command.problem() is None and np.all(command.value >= low) and np.all(command.value <= high)
        assert report.solved == (step == 1) and (step == 1 or report.fallback == "plan")
