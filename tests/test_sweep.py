"""``quadtrack sweep``: the SPEC contract, the plan, the results file, and sweeps on a local Ray and on a
``ray start`` head (those skip without the optional extra: pip install -e ".[sweep]")."""

from __future__ import annotations

import contextlib
import json
import os
import re
import secrets
import shutil
import signal
import socket
import stat
import subprocess
import sys
import tempfile
import time
import types
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml

from quadtrack.loop.metrics import Metrics, write_atomic
from quadtrack.scenario import apply_overrides, load_scenario
from quadtrack.tools.cli import main
from quadtrack.tools.figures import pareto_front
from quadtrack.tools.report import Stat
from quadtrack.tools.runner import Job, JobResult, RayExecutor, StopFlag, open_results, read_results, run_job
from quadtrack.tools.sweep import (
    CellStats,
    Entry,
    SweepCell,
    Tally,
    cell_stats,
    cells,
    line_key,
    load_spec,
    plan,
    timing_line,
    yaml_text,
)

SHORT = """name: short
seed: 0
duration_s: {duration}
car:
  start: {{speed_mps: 1.25}}
  program:
    - {{until_s: {duration}}}
"""
TIMING = re.compile(r"^wall [\d.]+ s; runs [\d.]+ s of worker time over (\d+) workers; overhead \d+ %$", re.M)


def _scenario(tmp_path: Path, duration: float = 2.0, name: str = "short") -> Path:
    path = tmp_path / f"{name}.yaml"
    path.write_text(SHORT.format(duration=duration).replace("name: short", f"name: {name}"))
    return path


def _spec(tmp_path: Path, scenarios: list[Path], **fields) -> Path:
    data = {"name": "t", "scenarios": [str(p) for p in scenarios], "trials": 1, **fields}
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


# -- the SPEC and the plan (no Ray needed) ---------------------------------------------------------------------
def test_a_grid_is_every_combination_in_the_specs_order(tmp_path: Path) -> None:
    spec = load_spec(
        _spec(tmp_path, [_scenario(tmp_path)], grid={"mpc.horizon": [10, 20], "mpc.control_horizon": [2, 5, 9]})
    )
    ids = [c.id for c in cells(spec)]
    assert len(ids) == 6 and len(set(ids)) == 6
    assert ids[:3] == [
        "mpc.horizon=10,mpc.control_horizon=2",
        "mpc.horizon=10,mpc.control_horizon=5",
        "mpc.horizon=10,mpc.control_horizon=9",
    ]


def test_a_random_search_is_seeded_and_draws_within_its_bounds(tmp_path: Path) -> None:
    params = {
        "mpc.position_weight.0": {"log_uniform": [50, 5000]},
        "estimator.imm_switch_prob": {"uniform": [0.001, 0.1]},
        "estimator.kind": {"choice": ["imm", "ctra"]},
    }
    scenario = _scenario(tmp_path)
    spec = load_spec(_spec(tmp_path, [scenario], random={"samples": 40, "params": params}))
    drawn = cells(spec)
    assert [c.id for c in drawn] == [c.id for c in cells(load_spec(tmp_path / "spec.yaml"))]  # a rerun draws the same
    weights = [c.as_dict()["mpc.position_weight.0"] for c in drawn]
    switches = [c.as_dict()["estimator.imm_switch_prob"] for c in drawn]
    assert all(50 <= w <= 5000 for w in weights) and all(0.001 <= p <= 0.1 for p in switches)
    assert min(weights) < 500 < max(weights)  # log-uniform: a decade each side of the middle is reached
    assert {c.as_dict()["estimator.kind"] for c in drawn} == {"imm", "ctra"}
    other = load_spec(_spec(tmp_path, [scenario], random={"samples": 40, "seed": 1, "params": params}))
    assert [c.id for c in cells(other)] != [c.id for c in drawn]


@pytest.mark.parametrize("value", [1e-05, 0.001, 2500.0, 20, True, "imm", "1.0", [500, 500.5, 1e-7], None])
def test_a_value_reaches_the_scenario_as_itself(value) -> None:
    assert apply_overrides({}, [f"k={yaml_text(value)}"]) == {"k": value}


def test_an_index_into_a_list_the_file_does_not_give_starts_from_the_default(tmp_path: Path) -> None:
    """The scenario has no mpc section: ``mpc.position_weight.0`` changes that item of the default list."""
    spec = load_spec(
        _spec(
            tmp_path,
            [_scenario(tmp_path)],
            random={"samples": 2, "params": {"mpc.position_weight.0": {"uniform": [50, 60]}}},
        )
    )
    for entry in plan(spec, "spec.yaml").entries:
        job = entry.jobs[0]
        weight = load_scenario(job.path, list(job.overrides), job.seed, text=job.text).mpc.position_weight
        assert 50 <= weight[0] <= 60 and weight[1:] == (500.0, 500.0)


def test_a_combination_the_schema_refuses_is_skipped_with_the_reason(tmp_path: Path) -> None:
    a, b = _scenario(tmp_path, name="a"), _scenario(tmp_path, name="b")
    spec = load_spec(_spec(tmp_path, [a, b], trials=2, grid={"mpc.horizon": [4, 8], "mpc.control_horizon": [6]}))
    the_plan = plan(spec, "spec.yaml")
    by_cell = {(e.cell.id, e.label): e for e in the_plan.entries}
    refused = by_cell[("mpc.horizon=4,mpc.control_horizon=6", "a")]
    assert refused.jobs == () and "control_horizon (6) must be in 1..horizon (4)" in (refused.skipped or "")
    ran = by_cell[("mpc.horizon=8,mpc.control_horizon=6", "b")]
    assert ran.skipped is None and [j.seed for j in ran.jobs] == [0, 1]
    assert all(j.text == b.read_text() for j in ran.jobs)  # a task carries the scenario, not a path to it
    assert the_plan.current is not None and the_plan.current.id == "mpc.horizon=30,mpc.control_horizon=10"


@pytest.mark.slow
def test_a_job_runs_from_the_scenario_text_alone(tmp_path: Path) -> None:
    scenario = _scenario(tmp_path, duration=2.0)
    spec = load_spec(_spec(tmp_path, [scenario], grid={"mpc.horizon": [12]}))
    job = plan(spec, "spec.yaml").entries[0].jobs[0]
    scenario.unlink()  # as on a cluster node without the file
    metrics = run_job(job, traces=False).metrics
    assert metrics["status"] == "ok" and metrics["scenario"] == "short" and metrics["sim_time_s"] == pytest.approx(2.0)


BAD_SPECS = [
    ({"trails": 3}, "spec.yaml: trails: unknown key"),
    ({"random": {"samples": 2, "params": {"mpc.horizon": {"uniform": [10, 20]}}}}, "give either grid or random"),
    ({"grid": {"mpc.horizon": []}}, "spec.yaml: grid.mpc.horizon: List should have at least 1 item"),
    ({"grid": {"mpc.horizon": [10, 10]}}, "grid.mpc.horizon lists a value twice"),
    ({"grid": {"mpc.horizn": [10]}}, "spec.yaml: grid.mpc.horizn: unknown key"),
    ({"grid": {"mpc.position_weight.7": [10]}}, "spec.yaml: grid.mpc.position_weight.7: no list item '7'"),
    ({"grid": {"mpc horizon": [10]}}, "not a dotted key or name: 'mpc horizon'"),
    ({"grid": {"mpc.horizon": [float("nan")]}}, "spec.yaml: grid.mpc.horizon.0: must be a finite number"),
    ({"trials": 0}, "spec.yaml: trials: Input should be greater than or equal to 1"),
    ({"scenarios": ["nowhere/"]}, "spec.yaml: scenarios: nowhere: no such file or directory"),
    (
        {"random": {"samples": 2, "params": {"mpc.yaw_weight": {"log_uniform": [0, 10]}}}, "grid": None},
        "random.params.mpc.yaw_weight.log_uniform.0: Input should be greater than 0",
    ),
    (
        {"random": {"samples": 2, "params": {"mpc.yaw_weight": {"uniform": [5, 1]}}}, "grid": None},
        "uniform needs [low, high] with low < high",
    ),
]


@pytest.mark.parametrize(("change", "message"), BAD_SPECS)
def test_a_bad_spec_is_one_line_naming_the_file_and_field_without_ray(
    tmp_path: Path, capsys, monkeypatch, change: dict, message: str
) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # validation never needs Ray
    data = {"name": "t", "scenarios": [str(_scenario(tmp_path))], "grid": {"mpc.horizon": [10]}, **change}
    data = {k: v for k, v in data.items() if v is not None}
    spec = tmp_path / "spec.yaml"
    spec.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("quadtrack: error: ") and "Traceback" not in err
    assert message in err
    assert not out.exists()


@pytest.mark.slow
def test_a_spec_that_is_not_yaml_is_one_line(tmp_path: Path, capsys) -> None:
    spec = tmp_path / "spec.yaml"
    spec.write_text("name: [unclosed\n")
    assert main(["sweep", str(spec)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "spec.yaml: not valid YAML at line 1" in err  # where the bracket was opened


def test_without_ray_the_sweep_says_in_one_line_how_to_install_it(tmp_path: Path, capsys, monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` now fails as if it were not installed
    spec = _spec(tmp_path, [_scenario(tmp_path)], grid={"mpc.horizon": [10]})
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "needs Ray" in err and "pip install -e '.[sweep]'" in err
    assert not out.exists()  # nothing written before Ray was found


def test_a_bench_on_ray_without_ray_says_so_in_one_line(tmp_path: Path, capsys, monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)
    out = tmp_path / "out"
    args = ["bench", str(_scenario(tmp_path)), "--trials", "1", "--out", str(out), "--address", "127.0.0.1:1"]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "quadtrack bench --address needs Ray" in err
    assert not out.exists()  # nothing written before Ray was found


def test_the_cli_builds_without_ray_and_never_imports_it() -> None:
    code = (
        "import sys\nsys.modules['ray'] = None\nfrom quadtrack.tools.cli import build_parser\n"
        "build_parser().parse_args(['sweep', 'x.yaml', '--jobs', '2'])\n"
        "print('ray' in sys.modules and sys.modules['ray'])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "None"
    help_text = subprocess.run([sys.executable, "-m", "quadtrack", "--help"], capture_output=True, text=True)
    assert help_text.returncode == 0 and "sweep" in help_text.stdout


# -- results, summary, outputs ---------------------------------------------------------------------------------
def test_resume_reads_only_complete_lines_and_appends_after_them(tmp_path: Path) -> None:
    results = tmp_path / "results.jsonl"
    good = {"cell": "a=1", "scenario": "s", "status": "ok", "seed": 0}
    results.write_text(json.dumps(good) + "\n" + '{"cell": "a=1", "scen')  # a crash cut the last line short
    assert read_results(results, line_key) == [good]
    fd = open_results(results, resume=True)
    os.write(fd, b'{"next": 1}\n')
    os.close(fd)
    assert results.read_text().splitlines() == [json.dumps(good), '{"next": 1}']


def test_files_honour_the_umask(tmp_path: Path) -> None:
    old = os.umask(0o027)
    try:
        write_atomic(tmp_path / "summary.md", "x\n")
        os.close(open_results(tmp_path / "results.jsonl", resume=False))
    finally:
        os.umask(old)
    for name in ("summary.md", "results.jsonl"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o640, name


def _line(cell: str, scenario: str, seed: int, rmse: float | None, status: str = "ok") -> dict:
    m = Metrics.failed(scenario, seed, "x", 0.0).to_dict()
    m.update(status=status, cell=cell)
    m["tracking"]["pos_rmse_steady_m"] = rmse
    m["solver"]["solve_ms_p99"] = 1.0
    return m


def test_cells_rank_by_steady_rmse_with_failing_cells_last() -> None:
    a, b, c = (SweepCell((("p", v),)) for v in (1, 2, 3))
    jobs = tuple(Job("s.yaml", (), seed, seed, "s", None) for seed in (0, 1))
    entries = [Entry(a, "s", jobs), Entry(b, "s", jobs), Entry(c, "s", jobs)]
    lines = [
        _line("p=1", "s", 0, 0.03),
        _line("p=1", "s", 1, 0.05),
        _line("p=2", "s", 0, 0.01),
        _line("p=2", "s", 1, None, status="diverged"),
        _line("p=3", "s", 0, 0.02),
        _line("p=3", "s", 1, 0.02),
    ]
    ranked = cell_stats(entries, lines)
    assert [r.cell.id for r in ranked] == ["p=3", "p=1", "p=2"]
    first: CellStats = ranked[1]
    assert first.rmse == Stat(4.0, 1.0) and (first.runs, first.ok, first.planned) == (2, 2, 2)


def test_the_pareto_front_keeps_only_cells_nothing_beats_on_both() -> None:
    points = [(1.0, 5.0), (2.0, 3.0), (2.5, 4.0), (3.0, 1.0), (4.0, 1.0), (0.5, 9.0)]
    assert pareto_front(points) == [5, 0, 1, 3]


def test_the_timing_line_counts_the_overhead_against_every_worker() -> None:
    tally = Tally(lines=[], busy_s=180.0, new_runs=10)
    assert timing_line(100.0, tally, 2) == "wall 100.0 s; runs 180.0 s of worker time over 2 workers; overhead 10 %"


class FakeRay:
    """Ray's task API as ``execute`` uses it: each ``wait`` finishes the oldest task; the job of seed 3 dies."""

    exceptions = types.SimpleNamespace(RayError=RuntimeError)

    def __init__(self) -> None:
        self.running: list[Job] = []
        self.finished: set[int] = set()
        self.most_at_once = 0
        self.cancelled: list[tuple[int, bool]] = []

    def remote(self, **options):
        assert options["num_cpus"] == 1
        fake = self

        class Remote:
            def remote(self, job: Job, traces: bool, run_timeout_s: float | None) -> int:
                assert not traces and run_timeout_s is None
                fake.running.append(job)
                fake.most_at_once = max(fake.most_at_once, len(fake.running) - len(fake.finished))
                return job.seed

        return lambda _function: Remote()

    def wait(self, refs: list[int], num_returns: int, timeout: float):
        ready = [r for r in refs if r in self.finished]
        if not ready and timeout > 0:
            self.finished.add(min(refs))
            ready = [min(refs)]
        return ready[:num_returns], [r for r in refs if r not in ready[:num_returns]]

    def get(self, ref: int) -> JobResult:
        if ref == 3:
            raise RuntimeError("WorkerCrashedError: the worker died\nmore lines")
        job = Job("s.yaml", (), ref, ref, "s", None)
        return JobResult(job, Metrics.failed("s", ref, "fake", 0.0).to_dict() | {"status": "ok"}, 2.0)

    def cancel(self, ref: int, force: bool) -> None:
        self.cancelled.append((ref, force))


def test_ray_keeps_tasks_in_flight_records_a_dead_worker_and_force_cancels_on_a_stop() -> None:
    fake = FakeRay()
    jobs = [Job("s.yaml", (), seed, seed, "s", None) for seed in range(20)]
    executor = RayExecutor(fake, workers=2, in_flight=4, where="fake", temp_dir=None, traces=False)
    stop = StopFlag()
    recorded: list[tuple[int, str, float, bool]] = []
    for result in executor.run(jobs, stop):
        recorded.append((result.job.seed, result.status, result.seconds, result.lost))
        if len(recorded) == 6:
            stop(signal.SIGTERM, None)  # as the signal handler would
            fake.finished.add(6)  # one more finishes while the loop notices the stop

    assert fake.most_at_once == 4
    assert recorded[3] == (3, "error", 0.0, True) and recorded[2] == (2, "ok", 2.0, False)
    assert [r[0] for r in recorded] == [0, 1, 2, 3, 4, 5, 6]  # the one finished at the stop is kept
    assert fake.cancelled == [(7, True), (8, True)]  # the rest in flight, forced
    assert len(fake.running) == 9  # nothing more was sent after the stop
    assert executor.lost_workers == 1


# -- on Ray -----------------------------------------------------------------------------------------------------
def _sweep(args: list[str], env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "quadtrack", "sweep", *args],
        capture_output=True,
        text=True,
        env=dict(os.environ, **(env or {})),
        timeout=300,
    )


def _lines(path: Path) -> list[dict]:
    text = path.read_text()
    assert text.endswith("\n")
    return [json.loads(line) for line in text.splitlines()]


@pytest.mark.slow
def test_a_small_sweep_on_a_local_ray(tmp_path: Path) -> None:
    pytest.importorskip("ray")
    grid = {"mpc.horizon": [8, 12], "mpc.control_horizon": [2, 10]}  # 8 x 10: M > P, skipped
    spec = _spec(tmp_path, [_scenario(tmp_path)], grid=grid)
    out = tmp_path / "out"
    done = _sweep([str(spec), "--out", str(out), "--jobs", "2"])
    assert done.returncode == 0, done.stderr
    lines = _lines(out / "results.jsonl")
    assert sorted(line["status"] for line in lines) == ["ok", "ok", "ok", "skipped"]
    for line in lines:
        assert line["cell"] == ",".join(f"{k}={v}" for k, v in line["params"].items())
        if line["status"] == "ok":  # the metrics contract, plus params and cell
            Metrics.model_validate({k: v for k, v in line.items() if k not in ("params", "cell")})
    skipped = next(line for line in lines if line["status"] == "skipped")
    assert skipped["params"] == {"mpc.horizon": 8, "mpc.control_horizon": 10} and "horizon (8)" in skipped["reason"]
    summary = (out / "summary.md").read_text()
    assert summary.count("| 1/1 | 1 |") == 3 and "| skipped |" in summary
    ran = sorted((line["tracking"]["pos_rmse_steady_m"], line["cell"]) for line in lines if line["status"] == "ok")
    positions = [summary.index(cell) for _, cell in ran]
    assert positions == sorted(positions)  # best cells first
    for name in ("heatmap.png", "pareto.png", "summary.md", "results.jsonl"):
        assert stat.S_IMODE((out / name).stat().st_mode) == 0o666 & ~_umask(), name
    assert (out / "heatmap.png").read_bytes()[:4] == b"\x89PNG"
    match = TIMING.search(done.stdout)
    assert match and match.group(1) == "2" and done.stdout.rstrip().endswith(match.group(0))
    noise = [ln for ln in done.stderr.splitlines() if not ln.startswith("sweep t: 4 cells x 1 scenarios")]
    assert noise == []  # Ray quiet: no INFO, no token line, no bar in a log


@pytest.mark.slow
def test_a_sweep_ends_a_run_that_hangs_and_goes_on_after_one_that_crashes(tmp_path: Path) -> None:
    """On Ray too: a plugin that stops making progress is ended after --run-timeout (an error row with that
    reason), one that segfaults costs its run only (Ray reports its worker lost), the healthy run is kept."""
    pytest.importorskip("ray")
    tests = Path(__file__).resolve().parent
    scenario = tmp_path / "faults.yaml"
    controller = {"kind": "faulty:Controller", "params": {"by_seed": {1: "hang", 2: "segv"}}}
    scenario.write_text(json.dumps({"name": "faults", "seed": 0, "duration_s": 2.0, "controller": controller}))
    spec = _spec(tmp_path, [scenario], grid={"mpc.horizon": [20]}, trials=3)
    out = tmp_path / "out"
    path = os.pathsep.join(filter(None, [str(tests), os.environ.get("PYTHONPATH")]))
    done = _sweep([str(spec), "--out", str(out), "--jobs", "2", "--run-timeout", "10"], env={"PYTHONPATH": path})
    assert done.returncode == 1, done.stderr
    lines = {line["seed"]: line for line in _lines(out / "results.jsonl")}
    assert sorted(lines) == [0, 1, 2] and lines[0]["status"] in ("ok", "not_tracking")
    assert lines[1]["status"] == "error" and "no progress for 10 s (--run-timeout)" in lines[1]["reason"]
    assert lines[2]["status"] == "error" and "died" in lines[2]["reason"]
    assert "Traceback" not in done.stderr


def _umask() -> int:
    old = os.umask(0)
    os.umask(old)
    return old


def _start(args: list[str]) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "quadtrack", "sweep", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=dict(os.environ, PYTHONUNBUFFERED="1"),
    )


def _stop_when(proc: subprocess.Popen, ready: Callable[[], bool], signum: int) -> subprocess.CompletedProcess:
    t0 = time.monotonic()
    while not ready() and proc.poll() is None and time.monotonic() - t0 < 120:
        time.sleep(0.02)
    assert proc.poll() is None, "the sweep finished before it could be stopped"
    proc.send_signal(signum)
    t1 = time.monotonic()
    out, err = proc.communicate(timeout=60)
    assert time.monotonic() - t1 < 20  # cancelled, not run to the end
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


@pytest.mark.slow
def test_a_stopped_sweep_keeps_its_lines_and_resumes_without_repeating_a_run(tmp_path: Path) -> None:
    pytest.importorskip("ray")
    spec = _spec(tmp_path, [_scenario(tmp_path, duration=6.0)], trials=8, grid={"mpc.horizon": [12, 16]})
    out = tmp_path / "out"
    results = out / "results.jsonl"

    def count() -> int:
        return results.read_text().count("\n") if results.exists() else 0

    args = [str(spec), "--out", str(out), "--jobs", "2"]
    first = _stop_when(_start(args), lambda: count() >= 2, signal.SIGTERM)
    assert first.returncode == 1, first.stderr
    assert "stopped by SIGTERM" in first.stderr and "Traceback" not in first.stderr
    kept = results.read_text()
    n1 = len(_lines(results))
    assert 2 <= n1 < 16
    assert "(interrupted: partial)" in (out / "summary.md").read_text()

    second = _stop_when(_start([*args, "--resume"]), lambda: count() >= n1 + 1, signal.SIGINT)
    assert second.returncode == 130, second.stderr
    assert results.read_text().startswith(kept) and f"({n1} lines already there)" in second.stderr

    third = _sweep([*args, "--resume"])
    assert third.returncode == 0, third.stderr
    lines = _lines(results)
    keys = [(line["cell"], line["seed"]) for line in lines]
    assert len(keys) == 16 and len(set(keys)) == 16  # every run once, none repeated
    assert results.read_text().startswith(kept)
    assert "| 8/8 | 8 |" in (out / "summary.md").read_text()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _started(pid: int) -> str | None:
    """When a process started (clock ticks since boot), to tell it from a later process of the same PID; None
    once it is gone (or a zombie)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None
    return None if fields[0] == "Z" else fields[19]


def _processes_of(temp_dir: str) -> dict[int, str | None]:
    """The processes whose command line names ``temp_dir`` (a ``ray start`` head's daemons) and their
    descendants (its workers), each with its start time."""
    table: dict[int, tuple[int, str]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                cmd = Path(f"/proc/{entry}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
                ppid = int(Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, ValueError, IndexError):
                continue
            table[int(entry)] = (ppid, cmd)
    found = {pid for pid, (_, cmd) in table.items() if temp_dir in cmd and pid != os.getpid()}
    frontier = set(found)
    while frontier:
        frontier = {pid for pid, (ppid, _) in table.items() if ppid in frontier and pid not in found}
        found |= frontier
    return {pid: _started(pid) for pid in found}


def _signal_own(pids: dict[int, str | None], signum: int) -> None:
    for pid, started in pids.items():
        if started is not None and _started(pid) == started:  # still that process, not a reused PID
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signum)


def _stop_pids(pids: dict[int, str | None]) -> None:
    """SIGTERM these processes, and SIGKILL whichever is left after 15 s."""
    _signal_own(pids, signal.SIGTERM)
    deadline = time.monotonic() + 15
    while time.monotonic() < deadline and any(_started(p) == t for p, t in pids.items()):
        time.sleep(0.2)
    _signal_own(pids, signal.SIGKILL)


@dataclass(frozen=True)
class Head:
    """A ``ray start --head`` on 127.0.0.1 with its own token: its address and the environment that joins it."""

    address: str
    env: dict[str, str]


@pytest.fixture(scope="module")
def ray_head(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Head]:
    """One head for this module's cluster tests, stopped by the PIDs of its own processes afterwards (never
    ``ray stop``, which would stop every Ray on the machine)."""
    pytest.importorskip("ray")
    ray_cli = Path(sys.executable).parent / "ray"
    if not ray_cli.exists():
        pytest.skip("no ray command beside this Python")
    port, token = _free_port(), secrets.token_hex(32)
    temp_dir = tempfile.mkdtemp(prefix="qth-", dir="/tmp")  # short: Ray's socket paths must fit 107 bytes
    home = tmp_path_factory.mktemp("home")  # nothing goes to the real ~/.ray
    env = {
        "HOME": str(home),
        "RAY_AUTH_TOKEN": token,
        "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0",  # the head listens on 127.0.0.1 only
        "RAY_USAGE_STATS_ENABLED": "0",
    }
    head = [
        str(ray_cli), "start", "--head", f"--port={port}", "--node-ip-address=127.0.0.1", "--num-cpus=2",
        "--include-dashboard=false", f"--temp-dir={temp_dir}", "--disable-usage-stats",
    ]  # fmt: skip
    try:
        started = subprocess.run(head, capture_output=True, text=True, env=dict(os.environ, **env), timeout=120)
        assert started.returncode == 0, started.stderr
        yield Head(f"127.0.0.1:{port}", env)
    finally:
        _stop_pids(_processes_of(temp_dir))
        shutil.rmtree(temp_dir, ignore_errors=True)
    assert _processes_of(temp_dir) == {}


@pytest.mark.slow
def test_address_joins_a_ray_start_head_with_its_own_token(tmp_path: Path, ray_head: Head) -> None:
    env, address = ray_head.env, ray_head.address
    spec = _spec(tmp_path, [_scenario(tmp_path, duration=2.0)], grid={"mpc.horizon": [12]})
    out = tmp_path / "out"
    done = _sweep([str(spec), "--out", str(out), "--address", address], env=env)
    assert done.returncode == 0, done.stderr
    assert f"on the Ray cluster at {address}" in done.stderr
    [line] = _lines(out / "results.jsonl")
    assert line["status"] == "ok" and line["params"] == {"mpc.horizon": 12}
    assert TIMING.search(done.stdout)
    from_env = _sweep([str(spec), "--out", str(tmp_path / "env")], env={**env, "RAY_ADDRESS": address})
    assert from_env.returncode == 0 and f"on the Ray cluster at {address}" in from_env.stderr

    wrong = _sweep([str(spec), "--out", str(out), "--address", address], env={**env, "RAY_AUTH_TOKEN": "0" * 64})
    assert wrong.returncode == 2
    assert wrong.stderr.splitlines()[-1].startswith(f"quadtrack: error: --address {address}: cannot join")


TIMING_FIELDS = {"wall_time_s", "realtime_factor", "stages_s", "compute", "solve_ms_median", "solve_ms_p99"}


def _untimed(row: dict) -> dict:
    return {k: _untimed(v) if isinstance(v, dict) else v for k, v in row.items() if k not in TIMING_FIELDS}


@pytest.mark.slow
def test_a_bench_on_a_ray_cluster_writes_the_rows_of_a_local_bench(tmp_path: Path, ray_head: Head) -> None:
    """``bench --address`` (and ``RAY_ADDRESS``) runs the suite as Ray tasks: the same rows as worker processes
    here, on the same seeds, and the same outputs."""
    from quadtrack.paths import SCENARIOS

    args = [str(SCENARIOS / "paper"), "--trials", "2", "--set", "duration_s=3"]
    bench = [sys.executable, "-m", "quadtrack", "bench", *args]
    local = subprocess.run([*bench, "--out", str(tmp_path / "local"), "--jobs", "2"], capture_output=True, text=True)
    assert local.returncode == 0, local.stderr
    env = dict(os.environ, **ray_head.env)
    on_ray = subprocess.run(
        [*bench, "--out", str(tmp_path / "ray"), "--address", ray_head.address], capture_output=True, text=True, env=env
    )
    assert on_ray.returncode == 0, on_ray.stderr
    from_env = subprocess.run(
        [*bench, "--out", str(tmp_path / "env")],
        capture_output=True,
        text=True,
        env={**env, "RAY_ADDRESS": ray_head.address},
    )
    assert from_env.returncode == 0, from_env.stderr

    def rows(name: str) -> dict:
        lines = _lines(tmp_path / name / "results.jsonl")
        return {(m["scenario"], m["seed"]): _untimed(m) for m in lines}

    assert len(rows("local")) == 6 and all(m["status"] == "ok" for m in rows("local").values())
    assert rows("ray") == rows("local") and rows("env") == rows("local")
    for name in ("ray", "env"):
        made = sorted(p.name for p in (tmp_path / name).iterdir())
        assert made == sorted(p.name for p in (tmp_path / "local").iterdir()), name
    assert "6 runs in" in (tmp_path / "ray" / "summary.md").read_text()
