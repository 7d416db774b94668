"""The QP solvers behind ``mpc.solver`` (``quadtrack.control.qp``): each backend solves known QPs to the same
solution, through updates of the vectors and the matrices and warm starts; the MPC tracks alike on any of them;
a solver that is not installed is one clear line at load. A backend whose package is missing is skipped (CI
installs the ``solvers`` extra)."""

from __future__ import annotations

import dataclasses
import importlib.util
import subprocess
import sys

import numpy as np
import pytest
import scipy.sparse as sp

from quadtrack.contracts import Reference
from quadtrack.control import qp
from quadtrack.control.linear_model import POS, STATE_DIM, YAW
from quadtrack.control.mpc import LinearMPC, MPCConfig
from quadtrack.errors import ConfigError
from quadtrack.loop.build import build
from quadtrack.loop.metrics import compute
from quadtrack.paths import SCENARIOS
from quadtrack.scenario import load_scenario
from quadtrack.world.scene import load_model, read_airframe

BACKENDS = [
    pytest.param(name, marks=pytest.mark.skipif(not qp.installed(name), reason=f"{name} is not installed"))
    for name in qp.SOLVERS
]
TIGHT = {
    "osqp": qp.OSQPSettings(eps_abs=1e-9, eps_rel=1e-9, max_iter=100_000, polishing=True),
    "daqp": qp.DAQPSettings(),
    "proxqp": qp.ProxQPSettings(eps_abs=1e-9),
}
PAPER = SCENARIOS / "paper" / "straight_1.25.yaml"


def tiny() -> tuple[sp.csc_matrix, np.ndarray, sp.csc_matrix, np.ndarray, np.ndarray]:
    """min 2 x1^2 + x1 x2 + x2^2 + x1 + x2 s.t. x1 + x2 = 1, 0 <= x1, x2 <= 0.7: x = (0.3, 0.7), y = (-2.9, 0, 0.2)."""
    p = sp.csc_matrix(np.array([[4.0, 1.0], [0.0, 2.0]]))
    a = sp.csc_matrix(np.array([[1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]))
    return p, np.array([1.0, 1.0]), a, np.array([1.0, 0.0, 0.0]), np.array([1.0, 0.7, 0.7])


def random_qp(rng: np.random.Generator, n: int = 12, m: int = 20):
    """A strictly convex QP with general rows, one-entry rows (negative ones too: DAQP's simple bounds), two rows on
    one variable and rows without one bound; its P upper triangular, A in CSC."""
    g = rng.normal(size=(n, n))
    p = sp.csc_matrix(np.triu(g @ g.T + np.eye(n)))
    dense = rng.normal(size=(m, n)) * (rng.random((m, n)) < 0.4)
    dense[m - 4 :] = 0.0
    dense[m - 4, 0], dense[m - 3, 3], dense[m - 2, 3], dense[m - 1, n - 1] = 1.0, -2.0, 0.5, 3.0
    lo, up = -rng.random(m) - 0.1, rng.random(m) + 0.1
    lo[2], up[5] = -qp.INFINITY, qp.INFINITY
    return p, rng.normal(size=n) * 3.0, sp.csc_matrix(dense), lo, up


def reference_solution(p, q, a, lo, up) -> np.ndarray:
    res = qp.make_solver("osqp", p, q, a, lo, up, TIGHT["osqp"]).solve()
    assert res.solved
    return np.asarray(res.x)


@pytest.mark.parametrize("name", BACKENDS)
def test_each_backend_solves_a_known_qp(name: str) -> None:
    solver = qp.make_solver(name, *tiny(), TIGHT[name])
    res = solver.solve()
    assert res.solved and res.status_val == qp.SOLVED and res.iterations >= 1
    np.testing.assert_allclose(res.x, [0.3, 0.7], atol=1e-6)
    np.testing.assert_allclose(res.y, [-2.9, 0.0, 0.2], atol=1e-5)  # OSQP's sign: upper active > 0


@pytest.mark.parametrize("name", BACKENDS)
def test_each_backend_follows_updates_and_warm_starts(name: str) -> None:
    """Updated vectors, updated matrix values (same pattern) and warm starts all give the fresh problem's solution."""
    rng = np.random.default_rng(7)
    p, q, a, lo, up = random_qp(rng)
    solver = qp.make_solver(name, p, q, a, lo, up, TIGHT[name])
    first = solver.solve()
    assert first.solved
    np.testing.assert_allclose(first.x, reference_solution(p, q, a, lo, up), atol=1e-5)
    for _ in range(3):
        q2 = q + rng.normal(size=q.size)
        lo2, up2 = lo - 0.2 * rng.random(lo.size), up + 0.2 * rng.random(up.size)
        lo2[2], up2[5] = -qp.INFINITY, qp.INFINITY
        solver.update_vectors(q2, lo2, up2)
        solver.warm_start(first.x)
        res = solver.solve()
        assert res.solved
        np.testing.assert_allclose(res.x, reference_solution(p, q2, a, lo2, up2), atol=1e-5)
    p3, a3 = p.copy(), a.copy()
    p3.data = p.data * (1.0 + 0.3 * rng.random(p.data.size))
    p3 = sp.csc_matrix(p3 + sp.diags(np.full(p.shape[0], 2.0)))  # still positive definite, same pattern (diagonal)
    assert np.array_equal(p3.indices, p.indices)
    a3.data = a.data * (1.0 + 0.5 * rng.normal(size=a.data.size))
    solver.update_matrices(p3.data, a3.data)
    solver.update_vectors(q2, lo2, up2)
    solver.warm_start(np.zeros(q.size), res.y)  # a dual guess (DAQP: its working set)
    res3 = solver.solve()
    assert res3.solved
    np.testing.assert_allclose(res3.x, reference_solution(p3, q2, a3, lo2, up2), atol=1e-5)


@pytest.mark.parametrize("name", BACKENDS)
def test_an_iteration_budget_stops_a_solve(name: str) -> None:
    p, q, a, lo, up = random_qp(np.random.default_rng(3), n=30, m=60)
    settings = dataclasses.replace(TIGHT["osqp"], retry_factor=0) if name == "osqp" else TIGHT[name]
    solver = qp.make_solver(name, p, q, a, lo, up, settings)
    solver.set_budget(max_iter=1)
    res = solver.solve()
    assert not res.solved and res.status_val == qp.MAX_ITER_REACHED
    solver.set_budget(max_iter=100_000)
    assert solver.solve().solved


def _airframe():
    return read_airframe(load_model(500))


@pytest.mark.parametrize("name", BACKENDS)
def test_the_mpc_plans_the_same_on_each_solver_also_when_relinearized(name: str) -> None:
    """The MPC's QP (unequal x and y weights, so a new heading updates P's and A's values) solved by each backend:
    the first input is the exact solution's, at heading 0 and after a relinearization at 1 rad."""
    airframe = _airframe()
    config = MPCConfig(position_weight=(500.0, 50.0, 200.0), tilt_limit_deg=20.0)
    exact = LinearMPC(airframe, dataclasses.replace(config, osqp=TIGHT["osqp"]), 0.02)
    mpc = LinearMPC(airframe, dataclasses.replace(config, solver=name), 0.02)
    assert mpc._solver.name == name
    x = np.zeros(STATE_DIM)
    for yaw, target in ((0.0, (2.0, -1.0, 1.5)), (1.0, (4.0, 1.0, 1.0)), (1.0, (3.5, 1.2, 1.1))):
        x[POS], x[YAW] = (0.0, 0.0, 1.0), yaw
        ref = Reference(np.tile(target, (mpc.P, 1)), np.zeros((mpc.P, 3)), np.full(mpc.P, yaw), np.zeros(mpc.P))
        want, got = exact.solve(x, ref), mpc.solve(x, ref)
        assert want.solved and got.solved
        np.testing.assert_allclose(got.wrench, want.wrench, atol=0.05 if name == "osqp" else 1e-3)


def _paper_run(solver: str):
    parts = build(load_scenario(PAPER, ["duration_s=10", f"mpc.solver={solver}"]))
    trace, outcome = parts.run()
    return compute(trace, outcome, "paper", 0)


@pytest.mark.slow
def test_the_three_solvers_track_the_paper_run_alike() -> None:
    """``mpc.solver`` changes the solver, not the tracking: the paper's 1.25 m/s run (its first 10 s) has the same
    steady RMSE within 1 mm for every installed solver, every solve solved."""
    names = [n for n in qp.SOLVERS if qp.installed(n)]
    rmse = {}
    for name in names:
        m = _paper_run(name)
        assert m.status == "ok" and m.solver.not_solved == 0, name
        rmse[name] = m.tracking.pos_rmse_steady_m
    assert all(abs(r - rmse["osqp"]) < 1e-3 for r in rmse.values()), rmse
    if len(names) < len(qp.SOLVERS):
        pytest.skip(f"compared only {', '.join(names)}: {qp.EXTRA_HINT}")


def _hide(monkeypatch: pytest.MonkeyPatch, package: str) -> None:
    """Make ``package`` look not installed: not found, and not importable."""
    find_spec = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda n, *a: None if n == package else find_spec(n, *a))
    monkeypatch.setitem(sys.modules, package, None)  # import raises ImportError


@pytest.mark.parametrize(("name", "package"), [("daqp", "daqp"), ("proxqp", "proxsuite")])
def test_a_solver_not_installed_is_one_clear_line_at_load(
    name: str, package: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _hide(monkeypatch, package)
    message = f'{name} is not installed; pip install "quadtrack[solvers]"'
    with pytest.raises(ConfigError) as err:
        load_scenario(PAPER, [f"mpc.solver={name}"])
    assert err.value.problems == [("mpc.solver", message)]
    from quadtrack.tools.cli import main

    assert main(["run", str(PAPER), "--no-rrd", "--set", f"mpc.solver={name}"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].endswith(f"mpc.solver: {message}"), lines
    with pytest.raises(qp.SolverNotInstalled, match=r"not installed; pip install \"quadtrack\[solvers\]\""):
        LinearMPC(_airframe(), MPCConfig(solver=name), 0.02)  # built in Python, not from a scenario


def test_an_unknown_solver_names_the_choices() -> None:
    with pytest.raises(ConfigError) as err:
        load_scenario(PAPER, ["mpc.solver=cvxpy"])
    assert err.value.problems == [("mpc.solver", "must be one of osqp, daqp or proxqp, got 'cvxpy'")]


@pytest.mark.slow
def test_the_optional_solvers_are_imported_only_when_chosen() -> None:
    code = (
        "import sys\n"
        "from quadtrack.control.mpc import LinearMPC, MPCConfig\n"
        "from quadtrack.scenario import load_scenario\n"
        "from quadtrack.world.scene import load_model, read_airframe\n"
        f"load_scenario({str(PAPER)!r})\n"
        "LinearMPC(read_airframe(load_model(500)), MPCConfig(), 0.02)\n"
        "print(sorted(m for m in ('daqp', 'proxsuite') if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
