"""Start-up: a run imports nothing it does not use (no scipy.stats, scipy.spatial, scipy.ndimage or scipy.special),
filterpy's stats and discrete_bayes still work when asked for, and the numpy rotations the recording uses equal
scipy's; `check` and `schema` import no solver, filter, simulator or recorder (they read the configs only), `--help`
not even numpy, and the lazy parts load when a run first uses them."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from quadtrack.estimation.estimator import _CHI2_4DOF, EstimatorConfig, chi2_quantile_4dof
from quadtrack.geometry import matrices_to_quats, yaws_to_quats
from quadtrack.paths import SCENARIOS

UNUSED = ("scipy.stats", "scipy.spatial", "scipy.ndimage", "scipy.special")  # the gate looks its quantile up

# a fresh interpreter runs the CLI's `run` (recorded: the recording's path too), then reports what was imported,
# then asks for filterpy's stats and discrete_bayes as a plugin might
_RUN_THEN_REPORT = """
import json, sys
import numpy as np
from quadtrack.tools.cli import main
code = main(sys.argv[1:])
imported = sorted(sys.modules)
import filterpy
import filterpy.kalman.EKF as ekf
from filterpy.stats import logpdf
z, cov = np.array([0.3, -0.2]), np.array([[2.0, 0.3], [0.3, 1.0]])
print(json.dumps({
    "code": code,
    "imported": imported,
    "logpdf": [float(logpdf(z, cov=cov)), float(ekf.logpdf(z, cov=cov))],
    "stats_loaded": "scipy.stats" in sys.modules,
    "normalize": filterpy.discrete_bayes.normalize(np.array([1.0, 3.0])).tolist(),
}))
"""


@pytest.mark.slow
def test_a_run_imports_no_scipy_stats_spatial_ndimage_or_special(tmp_path: Path) -> None:
    scenario = SCENARIOS / "paper" / "straight_1.25.yaml"
    argv = ["run", str(scenario), "--set", "duration_s=0.2", "--rrd", str(tmp_path / "r.rrd"), "--quiet"]
    proc = subprocess.run(
        [sys.executable, "-c", _RUN_THEN_REPORT, *argv],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    )
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    assert report["code"] in (0, 1)  # 1: the run ended without settling, as a 0.2 s run does
    assert (tmp_path / "r.rrd").stat().st_size > 0
    imported = set(report["imported"])
    assert {"quadtrack.estimation.filters", "filterpy.kalman", "quadtrack.loop.recording"} <= imported
    assert not {m for m in imported for u in UNUSED if m == u or m.startswith(u + ".")}
    # filterpy whole, once asked for: its stats (the real logpdf, also behind the filters' own name) and
    # discrete_bayes
    assert report["stats_loaded"]
    want = -0.5 * (np.array([0.3, -0.2]) @ np.linalg.solve([[2.0, 0.3], [0.3, 1.0]], [0.3, -0.2]))
    want -= 0.5 * (np.log(np.linalg.det([[2.0, 0.3], [0.3, 1.0]])) + 2 * np.log(2 * np.pi))
    assert report["logpdf"] == pytest.approx([want, want], abs=1e-12)
    assert report["normalize"] == [0.25, 0.75]


def test_the_recordings_rotations_equal_scipys_bit_for_bit() -> None:
    rng = np.random.default_rng(5)
    a = rng.normal(size=(2000, 3, 3))
    _, vecs = np.linalg.eigh(a @ a.transpose(0, 2, 1))  # as the recording turns covariances into ellipsoids
    vecs = np.where(np.linalg.det(vecs)[:, None, None] < 0, vecs * np.array([1, 1, -1]), vecs)
    turns = np.stack([np.eye(3), np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1.0, 1.0])])
    mats = np.concatenate([vecs, Rotation.random(2000, rng=rng).as_matrix(), turns])  # every branch
    np.testing.assert_array_equal(matrices_to_quats(mats), Rotation.from_matrix(mats).as_quat(scalar_first=True))
    yaws = rng.uniform(-10.0, 10.0, 2000)
    ref = Rotation.from_euler("z", yaws.reshape(-1, 1)).as_quat(scalar_first=True)
    np.testing.assert_array_equal(yaws_to_quats(yaws), ref)


# a fresh interpreter runs the CLI's verb, then reports which of these top-level packages were imported
_VERB_THEN_REPORT = """
import contextlib, io, json, sys
from quadtrack.tools.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    try:
        code = main(sys.argv[1:])
    except SystemExit as exc:  # --help
        code = exc.code
roots = {"numpy", "pydantic", "scipy", "osqp", "filterpy", "mujoco", "rerun", "matplotlib", "daqp", "proxsuite"}
print(json.dumps({"code": code, "imported": sorted({m.split(".")[0] for m in sys.modules} & roots)}))
"""
HEAVY = ["daqp", "filterpy", "matplotlib", "mujoco", "osqp", "proxsuite", "rerun", "scipy"]


def _verb_imports(argv: list[str], cwd: Path) -> tuple[int, set[str]]:
    proc = subprocess.run(
        [sys.executable, "-c", _VERB_THEN_REPORT, *argv], cwd=cwd, capture_output=True, text=True, timeout=300
    )
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    return report["code"], set(report["imported"])


@pytest.mark.parametrize(
    ("argv", "loaded"),
    [
        (["check", str(SCENARIOS / "paper")], {"numpy", "pydantic"}),
        (["schema"], {"numpy", "pydantic"}),
        (["--help"], set()),
    ],
    ids=["check", "schema", "help"],
)
def test_check_schema_and_help_import_no_solver_filter_simulator_or_recorder(
    argv: list[str], loaded: set[str], tmp_path: Path
) -> None:
    code, imported = _verb_imports(argv, tmp_path)
    assert code == 0
    assert imported == loaded, f"{argv[0]} imports {sorted(imported - loaded)}"


_LAZY_PARTS = """
import json, sys
import quadtrack.builtins  # every built-in plugin's module: the MPC, the NMPC, the estimator, the autopilot
from quadtrack.estimation.estimator import EstimatorConfig, QuadtrackEstimator
def loaded():
    return sorted({m.split(".")[0] for m in sys.modules} & {"scipy", "osqp", "filterpy"})
report = {"configs": loaded()}
estimator = QuadtrackEstimator(EstimatorConfig(), 0.02)
report["filter"] = type(estimator._make_filter()).__mro__[1].__module__
report["filters_loaded"] = loaded()
print(json.dumps(report))
"""


def test_the_configs_load_without_the_solvers_and_filters_which_load_when_used(tmp_path: Path) -> None:
    proc = subprocess.run(
        [sys.executable, "-c", _LAZY_PARTS], cwd=tmp_path, capture_output=True, text=True, timeout=300, check=True
    )
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    assert report["configs"] == []  # the built-ins' modules imported: no scipy, osqp or filterpy yet
    assert report["filter"] == "filterpy.kalman.IMM"  # the estimator's filter is filterpy's, loaded on its first use
    assert {"scipy", "filterpy"} <= set(report["filters_loaded"])


def test_the_gates_quantiles_are_scipys_bit_for_bit() -> None:
    """The default gate's quantile is looked up (a run need not import scipy.special), the others computed: each
    equal to ``scipy.special.chdtri``'s, the lookup's too."""
    from scipy.special import chdtri

    assert EstimatorConfig().gate_probability in _CHI2_4DOF
    for p in [*_CHI2_4DOF, 0.999, 0.95, 0.6]:
        assert chi2_quantile_4dof(p) == float(chdtri(4, 1.0 - p)), p
    assert chi2_quantile_4dof(None) == float("inf")
