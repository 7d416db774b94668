"""Start-up: a run imports nothing it does not use (no scipy.stats, scipy.spatial or scipy.ndimage), filterpy's
stats and discrete_bayes still work when asked for, and the numpy rotations the recording uses equal scipy's."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from quadtrack.geometry import matrices_to_quats, yaws_to_quats
from quadtrack.paths import SCENARIOS

UNUSED = ("scipy.stats", "scipy.spatial", "scipy.ndimage")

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
def test_a_run_imports_no_scipy_stats_spatial_or_ndimage(tmp_path: Path) -> None:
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
