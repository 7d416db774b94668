"""The example plugins under ``examples/`` (issue 22's baselines), installed as their own packages (the README's
test command installs them): each implements its Protocol, refuses an unknown parameter, is found by its entry
point, and flies the paper's 1.25 m/s scenario within its target when a scenario names it.
"""

from __future__ import annotations

import ast
import functools
import importlib
import json
import math
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
from pydantic import ValidationError
from quadtrack_pid import PX4Cascade
from quadtrack_ppo import PPOController
from quadtrack_se3 import SE3Controller
from quadtrack_ukf import UKFTracker
from quadtrack_ukf.tracker import YAW_RATE, ctra

from quadtrack import plugins
from quadtrack.contracts import PUBLIC_MODULES, CarEstimator, Controller, PartContext
from quadtrack.control.saturation import WrenchLimiter
from quadtrack.loop.build import build
from quadtrack.paths import SCENARIOS
from quadtrack.scenario import load_scenario
from quadtrack.tools.cli import main

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
PAPER = SCENARIOS / "paper" / "straight_1.25.yaml"


@functools.cache
def _context() -> PartContext:
    """The context ``factory.build`` hands the parts of the paper scenario (built once)."""
    seen: list[PartContext] = []

    def capture(ctx: PartContext) -> Controller:
        seen.append(ctx)
        return SE3Controller(ctx)

    build(load_scenario(PAPER, ["duration_s=0.2"]), controller=capture)
    return seen[0]


def _typed(ctx: PartContext) -> tuple[Controller, Controller, Controller, CarEstimator]:
    """The plugins as their Protocols (mypy checks that they implement them)."""
    return SE3Controller(ctx), PX4Cascade(ctx), PPOController(ctx), UKFTracker(ctx)


@pytest.mark.parametrize(
    ("folder", "group", "name", "cls"),
    [
        ("se3", "quadtrack.controllers", "se3", SE3Controller),
        ("pid", "quadtrack.controllers", "pid", PX4Cascade),
        ("ppo", "quadtrack.controllers", "ppo", PPOController),
        ("ukf", "quadtrack.estimators", "ukf", UKFTracker),
    ],
)
def test_each_package_declares_its_entry_point(folder: str, group: str, name: str, cls: type) -> None:
    project = tomllib.loads((EXAMPLES / folder / "pyproject.toml").read_text())["project"]
    assert project["name"] == f"quadtrack-{folder}"
    value = project["entry-points"][group][name]
    module, attribute = value.split(":")
    assert getattr(importlib.import_module(module), attribute) is cls
    # installed, quadtrack's registry finds it by that name, from that package
    role = next(r for r, g in plugins.GROUPS.items() if g == group)
    spec = plugins.installed(role)[name]
    assert (spec.target, spec.package, spec.version) == (value, project["name"], project["version"])
    assert plugins.load(spec) is cls


@pytest.mark.parametrize(
    ("cls", "override"),
    [
        (SE3Controller, {"kp_pos": [6.5, 6.5, 15]}),
        (PX4Cascade, {"MPC_XY_P": 1.2}),
        (PPOController, {"weights": str(EXAMPLES / "ppo" / "quadtrack_ppo" / "weights.npz")}),
        (UKFTracker, {"alpha": 0.1}),
    ],
)
def test_the_params_take_the_issues_overrides_and_refuse_unknown_keys(cls: type, override: dict[str, object]) -> None:
    params = cls.Params.model_validate(override)  # type: ignore[attr-defined]
    key = next(iter(override))
    value = getattr(params, key)
    assert (list(value) if isinstance(value, tuple) else value) == override[key]
    with pytest.raises(ValidationError):
        cls.Params.model_validate({"no_such_gain": 1.0})  # type: ignore[attr-defined]
    part = cls(_context(), params)
    assert part.params == params


def test_the_plugins_implement_their_protocols_at_run_time() -> None:
    ctx = _context()
    se3, pid, ppo, ukf = _typed(ctx)
    for controller in (se3, pid, ppo):
        times = controller.horizon_times
        assert times.ndim == 1 and times.size >= 2 and math.isclose(float(times[0]), ctx.control_dt)
        controller.reset()
    assert ukf.mode_names == ()
    assert ukf.step(0.0).estimate is None


def _quadtrack_imports(path: Path) -> set[str]:
    """The quadtrack modules a source file imports (``import quadtrack.x``, ``from quadtrack.x import y``; a name
    imported from the package itself, ``from quadtrack import x``, as ``quadtrack.x``)."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.split(".")[0] == "quadtrack"}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module is not None:
            if node.module == "quadtrack":
                found |= {f"quadtrack.{a.name}" for a in node.names}
            elif node.module.startswith("quadtrack."):
                found.add(node.module)
    return found


def test_the_examples_import_only_documented_modules() -> None:
    sources = sorted(p for p in EXAMPLES.glob("*/**/*.py") if ".egg-info" not in str(p))
    assert {p.relative_to(EXAMPLES).parts[0] for p in sources} >= {"se3", "pid", "ppo", "ukf"}  # every example folder
    used = {str(p.relative_to(EXAMPLES)): _quadtrack_imports(p) for p in sources}
    undocumented = {name: sorted(m - set(PUBLIC_MODULES)) for name, m in used.items() if m - set(PUBLIC_MODULES)}
    assert not undocumented, f"the examples import modules outside quadtrack.contracts.PUBLIC_MODULES: {undocumented}"
    assert {"quadtrack.contracts", "quadtrack.control.saturation"} <= set().union(*used.values())  # the walk saw them
    # and the README's API table lists exactly those modules
    readme = (EXAMPLES.parent / "README.md").read_text().split("### The documented API")[1].split("\n#")[0]
    assert set(re.findall(r"^\| `(quadtrack[.\w]*)` \|", readme, re.MULTILINE)) == set(PUBLIC_MODULES)


def test_the_documented_modules_import_numpy_and_the_contracts_only() -> None:
    code = (
        "import sys; import " + ", ".join(PUBLIC_MODULES) + "; "
        "print(' '.join(sorted(m for m in sys.modules if m.split('.')[0] in ('quadtrack', 'scipy', 'mujoco', "
        "'pydantic', 'filterpy', 'osqp', 'rerun'))))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=EXAMPLES)
    assert set(done.stdout.split()) == {"quadtrack", "quadtrack.control", *PUBLIC_MODULES}


def test_the_wrench_limiter_keeps_every_rotor_within_its_limits() -> None:
    af = _context().airframe
    limiter = WrenchLimiter(af)
    rng = np.random.default_rng(0)
    for _ in range(200):
        wanted = np.r_[rng.uniform(-5.0, 40.0), rng.normal(0.0, 1.5, 2), rng.normal(0.0, 0.3)]
        wrench = limiter.limit(wanted)
        thrusts = limiter.inverse @ wrench
        assert np.all(thrusts >= af.thrust_min_n - 1e-9) and np.all(thrusts <= af.thrust_max_n + 1e-9)
        # roll and pitch keep their direction, and are whole whenever the collective allows
        assert np.all(wrench[1:3] * wanted[1:3] >= 0.0)
    hover = af.hover_wrench + np.array([0.0, 0.1, -0.1, 0.01])
    np.testing.assert_allclose(limiter.limit(hover), hover)


def test_the_ukf_applies_late_and_out_of_order_frames_and_gates_outliers() -> None:
    ukf = UKFTracker(_context())
    speed = 2.0

    def frame(t: float, k: int) -> np.ndarray:
        """The car driving along -x, its heading on either side of the wrap (the residuals must wrap)."""
        return np.array([-speed * t, 0.0, 0.0, math.pi - 1e-3 if k % 2 else -math.pi + 1e-3])

    outcomes = []
    for k in range(20):
        tc = 0.1 * k
        outcomes.append(ukf.step(tc + 0.05, frame(tc, k), tc).frame)  # each frame 50 ms late
    assert outcomes[0] == "initialized" and set(outcomes[1:]) == {"accepted"}
    late = ukf.step(2.0, frame(1.85, 0), 1.85)  # older than the last frame applied
    assert late.frame == "accepted"
    assert ukf.step(2.0, np.zeros(4), 0.5).frame == "too_late"  # older than the history
    outlier = ukf.step(2.02, frame(2.0, 1) + np.array([0.0, 1.0, 0.0, 0.0]), 2.0)
    assert outlier.frame == "rejected"
    estimate = ukf.step(2.1).estimate
    assert estimate is not None
    np.testing.assert_allclose(estimate.position, [-speed * 2.1, 0.0, 0.0], atol=0.03)
    assert abs(estimate.speed - speed) < 0.1 and abs(abs(estimate.yaw) - math.pi) < 0.01
    assert estimate.P.shape == (7, 7) and np.all(np.linalg.eigvalsh(estimate.position_cov) > 0.0)


def test_the_ukf_takes_a_run_of_refused_frames_for_a_maneuver() -> None:
    """A car turning at 2 rad/s from one frame to the next: the first frame of the turn is refused, the second
    shows the maneuver, and both are applied."""
    ukf = UKFTracker(_context())
    car = np.array([0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0])
    steps = []
    for k in range(26):
        if k == 20:
            car[YAW_RATE] = 2.0
        steps.append(ukf.step(0.1 * k, car[0:4].copy(), 0.1 * k))
        car = ctra(car, 0.1)
    assert {s.frame for s in steps[1:20]} == {"accepted"}
    assert [s.frame for s in steps[21:23]] == ["rejected", "accepted"]
    assert steps[22].reaccepted == pytest.approx((2.1,))
    estimate = steps[-1].estimate
    assert estimate is not None and abs(float(estimate.x[YAW_RATE]) - 2.0) < 0.3


@pytest.mark.slow
@pytest.mark.parametrize(
    ("override", "target_m"),
    [
        ("controller.kind=se3", 0.05),
        ("controller.kind=pid", 0.10),
        ("controller.kind=ppo", 0.05),
        ("estimator.kind=ukf", 0.05),
    ],
)
def test_each_plugin_flies_the_paper_scenario_within_its_target(override: str, target_m: float, tmp_path: Path) -> None:
    """As a user flies it: ``quadtrack run scenarios/paper/straight_1.25.yaml --set controller.kind=se3``."""
    out = tmp_path / "m.json"
    code = main(["run", str(PAPER), "--set", override, "--no-rrd", "--quiet", "--metrics", str(out)])
    m = json.loads(out.read_text())
    assert code == 0 and m["status"] == "ok", m["reason"]
    assert m["tracking"]["pos_rmse_steady_m"] < target_m
    key, kind = override.split("=")
    role = key.split(".")[0]
    assert m["algorithm"]["label"] == kind and m["algorithm"]["parts"][role]["kind"] == kind
    assert m["algorithm"]["parts"][role]["package"] == f"quadtrack-{kind}"
    if role == "controller":
        assert m["solver"]["solves"] == 0 and m["solver"]["solve_ms_p99"] is None  # no MPC ran
    else:
        assert m["estimation"]["pos_rmse_m"] < 0.05
