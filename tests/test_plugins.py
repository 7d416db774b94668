"""Plugins (``quadtrack.plugins``, issue 22 items 1, 2 and 7): a plugin built in a temporary package is found by
entry point and by import path, its params are validated, it flies and its run says what produced it; each way a
plugin can fail ends its run with status ``error`` naming it and the step, nothing non-finite reaches a rotor and
a bench goes on; plugins are honoured in bench worker processes and Ray workers; the README's example flies."""

from __future__ import annotations

import hashlib
import json
import os
import re
import subprocess
import sys
import textwrap
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from quadtrack import plugins
from quadtrack.errors import ConfigError
from quadtrack.loop.build import build
from quadtrack.loop.metrics import scenario_metrics
from quadtrack.scenario import load_scenario
from quadtrack.tools.cli import main, run_name
from quadtrack.world.scene import load_model, read_airframe

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper" / "straight_1.25.yaml"
DIST = "tmp-plugins"  # the temporary package's distribution
MODULE = "qt_tmpplugins"  # its module (one name, unlike any installed one)
BROKEN = "qt_tmpbroken"  # a module that raises ImportError when imported
FLEW = ("ok", "not_tracking")  # a run that flew to its end (1-2 s: not always settled within 10 cm yet)

# The temporary plugin module: a PD controller (a fault chosen by its params: it raises at build or in control(),
# returns NaN, Inf, a wrong shape, or asks for 1e3 N), an estimator and a predictor wrapping quadtrack's own with a
# fault, and a small autopilot that flies the scenario's parts through context.part. A fault happens from ``at_s``
# on, and only in the run of seed ``seed`` if given (a bench's other trial flies).
PLUGIN_SOURCE = '''
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from quadtrack import builtins
from quadtrack.contracts import (
    ATT, POS, RATE, VEL, Command, ControllerReport, EstimatorStep, FlightState, Prediction, Reference, StepLog,
)


class Fault(BaseModel):
    model_config = ConfigDict(extra="forbid")
    fault: Literal["none", "build", "raise", "nan", "inf", "shape", "huge"] = "none"
    at_s: float = Field(0.3, ge=0.0)
    seed: int | None = None


class PDParams(Fault):
    kp: float = Field(4.0, gt=0.0)
    kd: float = Field(3.0, gt=0.0)


def _armed(context, params):
    return params.fault != "none" and (params.seed is None or params.seed == context.scenario.seed)


class PD:
    """A PD on position and attitude, a wrench out."""

    Params = PDParams

    def __init__(self, context, params):
        self.p, self.af, self.armed = params, context.airframe, _armed(context, params)
        if self.armed and params.fault == "build":
            raise RuntimeError("no gains for this airframe")
        self.horizon_times = np.array([1.0, 2.0]) * context.control_dt

    def control(self, state, ref, disturbance=None):
        p, af, x, g = self.p, self.af, state.x, self.af.gravity_mps2
        a = np.clip(p.kp * (ref.positions[0] - x[POS]) + p.kd * (ref.velocities[0] - x[VEL]), -4.0, 4.0)
        c, s = np.cos(x[ATT][2]), np.sin(x[ATT][2])
        want = np.array([(s * a[0] - c * a[1]) / g, (c * a[0] + s * a[1]) / g, ref.yaw[0]])
        err = np.angle(np.exp(1j * (want - x[ATT])))
        torque = af.inertia_kgm2 * (60.0 * err - 12.0 * x[RATE])
        wrench = np.r_[af.mass_kg * (g + a[2]), torque]
        if self.armed and state.t >= p.at_s:
            if p.fault == "raise":
                raise ZeroDivisionError("gain schedule")
            wrench = {"nan": np.full(4, np.nan), "inf": np.r_[np.inf, 0, 0, 0], "shape": wrench[:3],
                      "huge": np.r_[1e3, 0.0, 0.0, 0.0]}[p.fault]
        return Command.wrench(wrench), ControllerReport(optimizes=False)

    def reset(self):
        pass


SEEN = []  # what Echo and loose were given


class Echo(PD):
    """A PD that records the params it was given."""

    def __init__(self, context, params):
        SEEN.append(params)
        super().__init__(context, params)


def loose(context, params):
    """A plugin without a Params model: it gets the mapping as written."""
    SEEN.append(params)
    return PD(context, PDParams())


class FaultyEstimator:
    """quadtrack's IMM, with a fault."""

    Params = Fault

    def __init__(self, context, params):
        self.p, self.armed = params, _armed(context, params)
        if self.armed and params.fault == "build":
            raise RuntimeError("no filter for this car")
        self.inner = builtins.imm(context)
        self.mode_names = self.inner.mode_names

    def step(self, t, z=None, t_capture=None, noise=None):
        out = self.inner.step(t, z, t_capture, noise)
        if self.armed and t >= self.p.at_s and out.estimate is not None:
            if self.p.fault == "raise":
                raise np.linalg.LinAlgError("singular covariance")
            bad = np.full(3, np.nan if self.p.fault == "nan" else np.inf)
            e = out.estimate
            estimate = type(e)(e.t, bad, e.yaw, e.speed, e.velocity, e.x, e.P, e.mode_probabilities)
            out = EstimatorStep(estimate, out.frame, out.reaccepted)
        return out


class FaultyPredictor:
    """quadtrack's model predictor, with a fault."""

    Params = Fault

    def __init__(self, context, params):
        self.p, self.armed, self.t = params, _armed(context, params), 0.0
        self.inner = builtins.model(context)

    def observe(self, estimate):
        self.t = estimate.t
        self.inner.observe(estimate)

    def predict(self, times):
        out = self.inner.predict(times)
        if self.armed and self.t >= self.p.at_s:
            if self.p.fault == "raise":
                raise ValueError("no history")
            if self.p.fault == "shape":
                return Prediction(out.times, out.positions[:, :2], out.velocities, out.yaw, "broken")
            return Prediction(out.times, out.positions * np.nan, out.velocities, out.yaw, "broken")
        return out


class Pilot:
    """Flight software of its own: the scenario's estimator, predictor and controller (context.part), wired
    without quadtrack's autopilot: it hovers until the first estimate, then flies the offset above the car."""

    def __init__(self, context, params):
        self.est, self.pred, self.ctl = (context.part(r) for r in ("estimator", "predictor", "controller"))
        self.offset = np.array(context.scenario.quad.offset_m, dtype=float)
        self.horizon_times = np.asarray(self.ctl.horizon_times, dtype=float)
        self.mode_names = tuple(self.est.mode_names)
        self.steps, self.params = 0, params  # no Params model: the mapping as written

    def step(self, obs, lap=None):
        self.steps += 1
        fault = self.params.get("fault") if obs.t >= self.params.get("at_s", 0.3) else None
        if fault == "raise":
            raise KeyError("no such mode")
        s = obs.state
        x = np.r_[s.position_m, s.velocity_mps, s.rpy_rad, s.body_rates_rps]
        frame = obs.frame
        out = self.est.step(obs.t, None if frame is None else frame.z, None if frame is None else frame.t_capture)
        n = len(self.horizon_times)
        if out.estimate is None:
            ref = Reference.hold(s.position_m, float(s.rpy_rad[2]), n)
            predicted = None
        else:
            self.pred.observe(out.estimate)
            p = self.pred.predict(self.horizon_times)
            ref = Reference(p.positions + self.offset, p.velocities, p.yaw, np.full(n, -np.inf))
            predicted = p.positions
        command, report = self.ctl.control(FlightState(obs.t, x, np.zeros(4)), ref, None)
        log = StepLog(out.estimate, None if frame is None else frame.z, out.frame, out.reaccepted, predicted, ref,
                      report, x, np.zeros(3))
        if fault == "nan":
            command = Command.thrusts(np.full(4, np.nan))
        return command, log
'''

ENTRY_POINTS = f"""[quadtrack.controllers]
tmp-pd = {MODULE}:PD
tmp-missing = qt_no_such_module:Thing

[quadtrack.estimators]
tmp-est = {MODULE}:FaultyEstimator
"""


@dataclass
class TmpPackage:
    """The temporary plugin package on sys.path: its directory and an environment that finds it (PYTHONPATH)
    in other processes."""

    root: Path
    env: dict[str, str]


@pytest.fixture
def tmp_package(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[TmpPackage]:
    """A package installed the way pip would leave it (a module beside a ``.dist-info`` naming its entry points),
    on sys.path for this process and on PYTHONPATH for the workers; forgotten again afterwards."""
    root = tmp_path / "site"
    root.mkdir()
    (root / f"{MODULE}.py").write_text(PLUGIN_SOURCE)
    (root / f"{BROKEN}.py").write_text('raise ImportError("qt_tmpbroken needs libfoo, which is not installed")\n')
    info = root / "tmp_plugins-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {DIST}\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(ENTRY_POINTS)
    (info / "top_level.txt").write_text(f"{MODULE}\n{BROKEN}\n")
    monkeypatch.syspath_prepend(str(root))
    for name in (MODULE, BROKEN):
        monkeypatch.delitem(sys.modules, name, raising=False)
    plugins.refresh()
    path = os.pathsep.join([str(root), *filter(None, [os.environ.get("PYTHONPATH")])])
    yield TmpPackage(root, dict(os.environ, PYTHONPATH=path))
    for name in (MODULE, BROKEN):
        sys.modules.pop(name, None)
    monkeypatch.undo()  # sys.path as it was, before forgetting what was found on it
    plugins.refresh()


def fly(*overrides: str, duration: float = 2.0) -> tuple[Any, dict[str, Any]]:
    """A run of the paper's 1.25 m/s scenario with these overrides: its trace and its metrics."""
    scenario = load_scenario(PAPER, [f"duration_s={duration}", *overrides])
    parts = build(scenario)
    trace, outcome = parts.run()
    metrics = scenario_metrics(scenario, trace, outcome, scenario.label, scenario.seed, overrides, parts.algorithm)
    return trace, metrics.to_dict()


def one_line_error(capsys: pytest.CaptureFixture[str], args: list[str]) -> str:
    """``quadtrack ARGS`` exits 2 with one line on stderr and no traceback: that line."""
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


# -- found by entry point and by import path ---------------------------------------------------------------------
def test_an_entry_point_is_installed_and_listed_with_its_package(
    tmp_package: TmpPackage, capsys: pytest.CaptureFixture[str]
) -> None:
    controllers = plugins.installed("controller")
    spec = controllers["tmp-pd"]
    assert (spec.kind, spec.target, spec.package, spec.version) == ("tmp-pd", f"{MODULE}:PD", DIST, "0.1")
    assert "lmpc" in controllers  # quadtrack's own, registered the same way
    assert plugins.installed("estimator")["tmp-est"].package == DIST
    assert "tmp-pd" not in plugins.installed("estimator")

    assert main(["plugins"]) == 0
    out = capsys.readouterr().out
    rows = {line.split()[0]: line.split()[1:] for line in out.splitlines() if line.startswith("  ")}
    assert rows["tmp-pd"] == [DIST, "0.1", f"{MODULE}:PD"]
    assert rows["tmp-est"] == [DIST, "0.1", f"{MODULE}:FaultyEstimator"]
    groups = [line for line in out.splitlines() if not line.startswith(" ")]
    assert groups[2] == "quadtrack.controllers (controller.kind):"
    # the controller is listed under its group, the estimator under its own
    controllers_block = out.split("quadtrack.controllers")[1].split("quadtrack.autopilots")[0]
    assert "tmp-pd" in controllers_block and "tmp-est" not in controllers_block


def test_refresh_forgets_what_was_installed(tmp_package: TmpPackage, monkeypatch: pytest.MonkeyPatch) -> None:
    assert "tmp-pd" in plugins.installed("controller")
    monkeypatch.syspath_prepend(str(tmp_package.root.parent))  # sys.path changes: refresh is what looks again
    (tmp_package.root / "tmp_plugins-0.1.dist-info" / "entry_points.txt").write_text("")
    assert "tmp-pd" in plugins.installed("controller")  # cached
    plugins.refresh()
    assert "tmp-pd" not in plugins.installed("controller")


def test_an_entry_point_flies_and_its_run_says_what_produced_it(tmp_package: TmpPackage) -> None:
    trace, m = fly("controller.kind=tmp-pd", "estimator.kind=tmp-est")
    assert m["status"] in FLEW, m["reason"]
    algorithm = m["algorithm"]
    assert algorithm["label"] == "tmp-est+tmp-pd"
    assert algorithm["parts"]["controller"] == {"kind": "tmp-pd", "target": f"{MODULE}:PD", "package": DIST,
                                                "version": "0.1", "sha256": None, "params": {}}  # fmt: skip
    assert algorithm["parts"]["estimator"]["package"] == DIST
    version = algorithm["quadtrack"]["version"]
    builtin = {"kind": "model", "target": "quadtrack.builtins:model", "package": "quadtrack", "version": version,
               "sha256": None, "params": {}}  # fmt: skip
    assert algorithm["parts"]["predictor"] == builtin
    # a controller that says it optimizes nothing reports no solves (not one per step)
    assert m["solver"] == {"solves": 0, "not_solved": 0, "solve_ms_median": None, "solve_ms_p99": None, "iters_max": 0}
    assert trace.steps == 100 and not trace.view("optimized").any()


@pytest.mark.slow
def test_an_import_path_flies_with_its_params_and_names_its_distribution(tmp_package: TmpPackage) -> None:
    _, m = fly(f"controller.kind={MODULE}:PD", "controller.params.kp=5")
    assert m["status"] in FLEW, m["reason"]
    assert m["algorithm"]["label"] == "PD"  # an import path is labelled by its attribute
    sha = hashlib.sha256((tmp_package.root / f"{MODULE}.py").read_bytes()).hexdigest()[:16]
    assert m["algorithm"]["parts"]["controller"] == {"kind": f"{MODULE}:PD", "target": f"{MODULE}:PD",
                                                     "package": DIST, "version": "0.1", "sha256": sha,
                                                     "params": {"kp": 5}}  # fmt: skip
    assert m["overrides"] == [f"controller.kind={MODULE}:PD", "controller.params.kp=5"]


@pytest.mark.slow
def test_a_plugin_is_given_its_validated_params_or_the_mapping_as_written(tmp_package: TmpPackage) -> None:
    build(load_scenario(PAPER, [f"controller.kind={MODULE}:Echo", "controller.params.kp='5'"]))
    module = sys.modules[MODULE]
    given = module.SEEN.pop()
    assert type(given) is module.PDParams and given.kp == 5.0 and isinstance(given.kp, float)  # coerced
    assert (given.kd, given.fault) == (3.0, "none")  # the defaults filled in
    build(load_scenario(PAPER, [f"controller.kind={MODULE}:loose", "controller.params.anything=[1, 2]"]))
    assert module.SEEN.pop() == {"anything": [1, 2]}


@pytest.mark.slow
def test_an_import_path_outside_any_distribution_has_no_package(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "qt_loose.py").write_text(PLUGIN_SOURCE)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "qt_loose", raising=False)
    try:
        _, m = fly("controller.kind=qt_loose:PD", duration=1.0)
    finally:
        sys.modules.pop("qt_loose", None)
    assert m["status"] in FLEW, m["reason"]
    sha = hashlib.sha256((tmp_path / "qt_loose.py").read_bytes()).hexdigest()[:16]
    assert m["algorithm"]["parts"]["controller"] == {"kind": "qt_loose:PD", "target": "qt_loose:PD",
                                                     "package": None, "version": None, "sha256": sha,
                                                     "params": {}}  # fmt: skip


def test_a_changed_plugin_file_changes_its_hash(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    module = tmp_path / "qt_hashed.py"
    module.write_text(PLUGIN_SOURCE)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "qt_hashed", raising=False)
    try:
        first = plugins.resolve("controller", "qt_hashed:PD").sha256
        module.write_text(PLUGIN_SOURCE + "\n# tuned\n")
        second = plugins.resolve("controller", "qt_hashed:PD").sha256
    finally:
        sys.modules.pop("qt_hashed", None)
    assert first is not None and second is not None and first != second
    assert plugins.resolve("controller", "lmpc").sha256 is None  # a registered plugin: its version says it


def test_default_output_names_differ_per_combination(tmp_package: TmpPackage) -> None:
    names = {
        run_name(s.label, s.seed, overrides, s.algorithm())
        for overrides in ([], ["controller.kind=tmp-pd"], ["estimator.kind=tmp-est"], [f"controller.kind={MODULE}:PD"])
        for s in [load_scenario(PAPER, overrides)]
    }
    assert len(names) == 4
    assert run_name("straight_1.25", 0, [], "default") == "straight_1.25-seed0"  # the default keeps its old name
    assert "tmp-pd" in run_name("straight_1.25", 0, ["controller.kind=tmp-pd"], "tmp-pd")


# -- params are validated at load -------------------------------------------------------------------------------
def test_an_unknown_param_is_one_line_naming_the_closest_key(
    tmp_package: TmpPackage, capsys: pytest.CaptureFixture[str]
) -> None:
    err = one_line_error(
        capsys, ["run", str(PAPER), "--set", "controller.kind=tmp-pd", "--set", "controller.params.kdd=1"]
    )
    assert "controller.params.kdd" in err and "unknown key" in err and "did you mean kd?" in err
    # the import path form is validated the same way
    err = one_line_error(
        capsys, ["run", str(PAPER), "--set", f"controller.kind={MODULE}:PD", "--set", "controller.params.kpp=1"]
    )
    assert "controller.params.kpp" in err and "did you mean kp?" in err


def test_a_bad_param_value_is_one_line_naming_the_key_and_the_value(
    tmp_package: TmpPackage, capsys: pytest.CaptureFixture[str]
) -> None:
    err = one_line_error(
        capsys, ["run", str(PAPER), "--set", "controller.kind=tmp-pd", "--set", "controller.params.kp=-1"]
    )
    assert "controller.params.kp" in err and "greater than 0" in err and "-1" in err
    err = one_line_error(
        capsys, ["run", str(PAPER), "--set", "estimator.kind=tmp-est", "--set", "estimator.params.fault=boom"]
    )
    assert "estimator.params.fault" in err and "'boom'" in err


def test_an_unknown_kind_is_one_line_listing_the_installed_names(
    tmp_package: TmpPackage, capsys: pytest.CaptureFixture[str]
) -> None:
    err = one_line_error(capsys, ["run", str(PAPER), "--set", "controller.kind=tmp-pdd"])
    assert "controller.kind" in err and "did you mean tmp-pd?" in err
    listed = re.search(r"installed: ([^;]*);", err)
    assert listed, err
    assert listed.group(1).split(", ") == sorted(plugins.installed("controller"))
    assert {"lmpc", "tmp-pd", "tmp-missing"} <= set(listed.group(1).split(", "))
    err = one_line_error(capsys, ["run", str(PAPER), "--set", "estimator.kind=nope"])
    assert "no estimator named 'nope'" in err and "imm" in err and "tmp-est" in err


def test_params_of_a_builtin_are_refused(capsys: pytest.CaptureFixture[str]) -> None:
    err = one_line_error(capsys, ["run", str(PAPER), "--set", "controller.params.horizon=5"])
    assert "controller.params.horizon" in err and "takes no params" in err and "section's own keys" in err


# -- every plugin is imported at load ------------------------------------------------------------------------------
# (role, kind, what the one line says besides the field): a name that resolves to nothing, or a plugin that does
# not import, whatever raises in its module
LOAD_FAILURES: dict[str, tuple[str, str, str]] = {
    "missing-module": ("controller", "qt_no_such_modulee:PD", "no module named 'qt_no_such_modulee' on the Python"),
    "misspelt-module": ("controller", "qt_tmpplugin:PD", f"no module named 'qt_tmpplugin' on the Python path (did you "
                        f"mean {MODULE}?)"),
    "missing-attribute": ("controller", f"{MODULE}:Nope", f"{MODULE} has no 'Nope' (its classes: "),
    "misspelt-attribute": ("controller", f"{MODULE}:PDD", f"{MODULE} has no 'PDD' (did you mean PD? its classes: "),
    "entry-point-missing-module": ("controller", "tmp-missing", "failed to import: ModuleNotFoundError: No module"),
    "import-error": ("controller", f"{BROKEN}:PD", "failed to import: ImportError: qt_tmpbroken needs libfoo"),
    "estimator-import-error": ("estimator", f"{BROKEN}:E", "failed to import: ImportError"),
}  # fmt: skip


@pytest.mark.parametrize("case", list(LOAD_FAILURES))
def test_a_plugin_that_does_not_resolve_or_import_is_one_line_at_load(
    tmp_package: TmpPackage, tmp_path: Path, capsys: pytest.CaptureFixture[str], case: str
) -> None:
    role, kind, says = LOAD_FAILURES[case]
    err = one_line_error(capsys, ["run", str(PAPER), "--set", f"{role}.kind={kind}", "--no-rrd"])
    assert f"{role}.kind: " in err and says in err, err
    assert not list(tmp_path.rglob("*.rrd")) and not (ROOT / "runs" / f"straight_1.25-{kind}").exists()
    scenario = yaml.safe_load(PAPER.read_text())
    scenario[role] = {**scenario.get(role, {}), "kind": kind}
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump(scenario))
    err = one_line_error(capsys, ["check", str(tmp_path / "bad.yaml")])
    assert "bad.yaml" in err and f"{role}.kind: " in err and says in err, err


def test_a_bench_with_a_plugin_that_does_not_import_writes_nothing(
    tmp_package: TmpPackage, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "bench"
    args = ["bench", str(PAPER), "--trials", "2", "--out", str(out), "--set", f"controller.kind={BROKEN}:PD"]
    err = one_line_error(capsys, args)
    assert "failed to import: ImportError" in err and not out.exists()


@pytest.mark.slow
def test_the_quadtrack_command_imports_a_plugin_from_the_current_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "qt_here.py").write_text(PLUGIN_SOURCE)
    scenario = yaml.safe_load(PAPER.read_text())
    scenario["controller"] = {"kind": "qt_here:PD"}
    (tmp_path / "here.yaml").write_text(yaml.safe_dump(scenario))
    here = str(tmp_path.resolve())
    monkeypatch.setattr(sys, "path", [p for p in sys.path if os.path.abspath(p or os.curdir) != here])
    monkeypatch.delitem(sys.modules, "qt_here", raising=False)
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError, match="no module named 'qt_here'"):  # the API searches only sys.path
        load_scenario(tmp_path / "here.yaml")
    try:
        assert main(["check", "here.yaml"]) == 0, capsys.readouterr().err
    finally:
        sys.modules.pop("qt_here", None)
    assert sys.path[0] == here


# -- a plugin is untrusted at run time ---------------------------------------------------------------------------
# (role, kind, params, what the reason says besides the plugin's name)
FAILURES: dict[str, tuple[str, str, dict[str, Any], str]] = {
    "controller-build": ("controller", "tmp-pd", {"fault": "build"}, "failed to build: RuntimeError: no gains"),
    "controller-raise": ("controller", "tmp-pd", {"fault": "raise"}, "raised in control(): ZeroDivisionError"),
    "controller-nan": ("controller", "tmp-pd", {"fault": "nan"}, "its command is not finite: [nan"),
    "controller-inf": ("controller", "tmp-pd", {"fault": "inf"}, "its command is not finite: [inf"),
    "controller-shape": ("controller", "tmp-pd", {"fault": "shape"}, "its command has shape (3,), not (4,)"),
    "estimator-build": ("estimator", "tmp-est", {"fault": "build"}, "failed to build: RuntimeError: no filter"),
    "estimator-raise": ("estimator", "tmp-est", {"fault": "raise"}, "raised in step(): LinAlgError"),
    "estimator-nan": ("estimator", "tmp-est", {"fault": "nan"}, "returned a non-finite estimate"),
    "estimator-inf": ("estimator", "tmp-est", {"fault": "inf"}, "returned a non-finite estimate"),
    "predictor-raise": (
        "predictor",
        f"{MODULE}:FaultyPredictor",
        {"fault": "raise"},
        "raised in predict(): ValueError",
    ),
    "predictor-nan": ("predictor", f"{MODULE}:FaultyPredictor", {"fault": "nan"}, "predicted a non-finite path"),
    "autopilot-raise": ("autopilot", f"{MODULE}:Pilot", {"fault": "raise"}, "raised in step(): KeyError"),
    "autopilot-nan": ("autopilot", f"{MODULE}:Pilot", {"fault": "nan"}, "its command is not finite: [nan"),
    "predictor-shape": ("predictor", f"{MODULE}:FaultyPredictor", {"fault": "shape"}, "(30, 2)"),
}


def _sets(role: str, kind: str, params: dict[str, Any]) -> list[str]:
    return [f"{role}.kind={kind}", *(f"{role}.params.{k}={v}" for k, v in params.items())]


@pytest.mark.slow
@pytest.mark.parametrize("case", list(FAILURES))
def test_a_failing_plugin_ends_its_run_with_an_error_naming_it_and_the_step(tmp_package: TmpPackage, case: str) -> None:
    role, kind, params, says = FAILURES[case]
    trace, m = fly(*_sets(role, kind, params), duration=0.6)
    assert m["status"] == "error"
    reason = m["reason"]
    assert f"the {role} plugin {kind!r}" in reason and says in reason, reason
    t = float(re.search(r"at t = ([\d.]+) s", reason).group(1))  # type: ignore[union-attr]
    if "fault" in params and params["fault"] != "build":
        assert 0.3 <= t < 0.5  # the step it failed at (its fault starts at 0.3 s)
    else:
        assert t == 0.0 and trace.steps == 0  # it never flew: it ended at the first step
    assert np.isfinite(trace.view("thrusts")).all()  # nothing non-finite was sent
    assert m["algorithm"]["parts"][role]["kind"] == kind


def test_a_plugin_is_named_by_its_package_and_version(tmp_package: TmpPackage) -> None:
    _, m = fly("controller.kind=tmp-pd", "controller.params.fault=nan", duration=1.0)
    assert f"the controller plugin 'tmp-pd' ({DIST} 0.1)" in m["reason"]


def test_a_thrust_outside_the_rotors_range_is_clipped_and_counted(tmp_package: TmpPackage) -> None:
    trace, m = fly("controller.kind=tmp-pd", "controller.params.fault=huge", "controller.params.at_s=0.5", duration=1.0)
    assert m["status"] != "error", m["reason"]
    assert m["actuation"]["clipped_steps"] >= 20  # every step from 0.5 s on asked for 1e3 N
    thrusts = trace.view("thrusts")
    airframe = read_airframe(load_model(500))
    assert np.isfinite(thrusts).all()
    assert (thrusts >= airframe.thrust_min_n - 1e-9).all() and (thrusts <= airframe.thrust_max_n + 1e-9).all()
    assert np.allclose(thrusts[-1], airframe.thrust_max_n)  # 1e3 N: every rotor at its top


def _bench(tmp_path: Path, name: str, *overrides: str, jobs: int = 1) -> list[dict[str, Any]]:
    """``quadtrack bench`` of the paper's 1.25 m/s scenario, two trials of 1 s: its results.jsonl rows."""
    out = tmp_path / name
    sets = [a for o in ["duration_s=1", *overrides] for a in ("--set", o)]
    code = main(["bench", str(PAPER), "--trials", "2", "--jobs", str(jobs), "--out", str(out), *sets])
    rows = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    assert code in (0, 1) and len(rows) == 2  # the bench went on: both runs are there
    return sorted(rows, key=lambda r: r["seed"])


@pytest.mark.slow
@pytest.mark.parametrize(
    "case",
    ["controller-build", "controller-raise", "controller-nan", "estimator-nan", "predictor-shape"],
)  # fmt: skip
def test_a_bench_goes_on_after_a_failing_plugin(
    tmp_package: TmpPackage, tmp_path: Path, capsys: pytest.CaptureFixture[str], case: str
) -> None:
    role, kind, params, says = FAILURES[case]
    seed = load_scenario(PAPER).seed
    if params:  # the fault in the first trial only: the second one flies
        params = {**params, "seed": seed}
    first, second = _bench(tmp_path, case, *_sets(role, kind, params))
    assert first["seed"] == seed and first["status"] == "error" and says in first["reason"]
    assert f"the {role} plugin {kind!r}" in first["reason"] and "t = " in first["reason"]
    if params:
        assert second["status"] in FLEW, second["reason"]
    else:
        assert second["status"] == "error" and says in second["reason"]
    assert "Traceback" not in capsys.readouterr().err


# -- flight software of one's own --------------------------------------------------------------------------------
@pytest.mark.slow
def test_an_autopilot_plugin_flies_the_scenarios_parts(tmp_package: TmpPackage) -> None:
    _, m = fly(f"autopilot.kind={MODULE}:Pilot", "controller.kind=tmp-pd")
    assert m["status"] in FLEW, m["reason"]
    parts = m["algorithm"]["parts"]
    assert parts["autopilot"]["target"] == f"{MODULE}:Pilot"
    assert parts["controller"]["kind"] == "tmp-pd"  # built through context.part, reported all the same
    assert parts["estimator"]["kind"] == "imm" and parts["predictor"]["kind"] == "model"
    assert m["tracking"]["pos_rmse_steady_m"] < 0.6  # closing in on the car (2 s: not yet settled)
    # the parts it is handed are guarded: a fault in one names that part, not the autopilot
    _, m = fly(f"autopilot.kind={MODULE}:Pilot", "controller.kind=tmp-pd", "controller.params.fault=nan", duration=1.0)
    assert m["status"] == "error" and "the controller plugin 'tmp-pd'" in m["reason"]
    with pytest.raises(ConfigError, match=f"autopilot.kind: the autopilot plugin '{BROKEN}:Pilot' failed to import"):
        load_scenario(PAPER, [f"autopilot.kind={BROKEN}:Pilot"])  # at load, before anything flies


# -- in other processes ----------------------------------------------------------------------------------------------
@pytest.mark.slow
def test_a_bench_honours_plugins_in_worker_processes(
    tmp_package: TmpPackage, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rows = _bench(tmp_path, "jobs", "controller.kind=tmp-pd", f"estimator.kind={MODULE}:FaultyEstimator", jobs=2)
    for row in rows:
        assert row["status"] in FLEW, row["reason"]
        assert row["algorithm"]["parts"]["controller"]["target"] == f"{MODULE}:PD"  # not the built-in MPC
        assert row["algorithm"]["parts"]["estimator"]["target"] == f"{MODULE}:FaultyEstimator"
        assert row["solver"]["solves"] == 0


@pytest.mark.slow
def test_a_sweep_honours_plugins_in_ray_workers(tmp_package: TmpPackage, tmp_path: Path) -> None:
    pytest.importorskip("ray")
    spec = tmp_path / "spec.yaml"
    grid = {"controller.kind": ["tmp-pd", f"{MODULE}:PD"], "duration_s": [1.0]}
    spec.write_text(yaml.safe_dump({"name": "plug", "scenarios": [str(PAPER)], "trials": 1, "grid": grid}))
    out = tmp_path / "sweep"
    done = subprocess.run(
        [sys.executable, "-m", "quadtrack", "sweep", str(spec), "--out", str(out), "--jobs", "2"],
        capture_output=True,
        text=True,
        env=tmp_package.env,  # the workers find the package as an installed one would be found
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    rows = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    assert len(rows) == 2
    for row in rows:
        assert row["status"] in FLEW, row["reason"]
        assert row["algorithm"]["parts"]["controller"]["target"] == f"{MODULE}:PD"
        assert row["algorithm"]["parts"]["controller"]["package"] == DIST
        assert row["solver"]["solves"] == 0


# -- the README's example ----------------------------------------------------------------------------------------
README_MARK = "<!-- plugin-example -->"


def readme_plugin() -> str:
    """The README's example plugin: the Python block after its mark."""
    text = (ROOT / "README.md").read_text()
    assert text.count(README_MARK) == 1, "the README marks its plugin example once"
    block = re.match(r"\s*```python\n(.*?)\n```", text.split(README_MARK)[1], re.S)
    assert block, "a ```python block follows the mark"
    return block.group(1)


@pytest.mark.slow
def test_the_readme_plugin_is_short_and_flies_the_paper_scenario(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    code = readme_plugin()
    assert len(code.splitlines()) < 40
    kind = re.search(r'mypd = "mypd:(\w+)"', (ROOT / "README.md").read_text())
    assert kind, "the README's entry point line"
    (tmp_path / "mypd.py").write_text(textwrap.dedent(code))
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "mypd", raising=False)
    try:
        _, m = fly(f"controller.kind=mypd:{kind.group(1)}", duration=10.0)
    finally:
        sys.modules.pop("mypd", None)
    assert m["status"] == "ok", m["reason"]
    assert m["tracking"]["pos_rmse_steady_m"] < 0.10, m["tracking"]
    assert m["solver"]["solves"] == 0
