"""Faults a user will cause (issue 32), each injected, each asserting what survives: a plugin that calls sys.exit,
calls os._exit, segfaults or hangs makes its run an ``error`` with the reason and the bench goes on (every other
run in results.jsonl, the summary written); SIGTERM and SIGINT end a bench whose plugin hangs; SIGKILL of a
recording run leaves a recording that reads back with every step up to 2 s before the kill; SIGINT stops a run
in the foreground and in the background (SIGINT inherited ignored); an output that cannot be written is refused
before anything runs, and the metrics file is whole or absent. The faulty plugins are ``tests/faulty.py``'s."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rerun.chunk import RrdReader
from stopping import stop_with

from quadtrack.paths import SCENARIOS
from quadtrack.tools.cli import main

PAPER = SCENARIOS / "paper" / "straight_1.25.yaml"
TESTS = Path(__file__).resolve().parent
FAULTY = "controller.kind=faulty:Controller"
FLEW = ("ok", "not_tracking")  # a run that flew to its end (2 s: not always settled within 10 cm yet)


@pytest.fixture(autouse=True)
def faulty_importable(monkeypatch: pytest.MonkeyPatch) -> None:
    """``faulty`` importable here and in the processes a test starts."""
    monkeypatch.syspath_prepend(str(TESTS))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(filter(None, [str(TESTS), os.environ.get("PYTHONPATH")])))


def scenario(path: Path, name: str, by_seed: dict[int, str], duration_s: float = 2.0, **params: Any) -> Path:
    """A small scenario flown by the faulty controller, a fault per seed."""
    text = {
        "name": name,
        "seed": 0,
        "duration_s": duration_s,
        "car": {"start": {"speed_mps": 1.0}},
        "controller": {"kind": "faulty:Controller", "params": {"by_seed": by_seed, **params}},
    }
    path.write_text(json.dumps(text))  # JSON is YAML
    return path


def rows(out: Path) -> dict[tuple[str, int], dict[str, Any]]:
    lines = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    found = {(m["scenario"], m["seed"]): m for m in lines}
    assert len(found) == len(lines)  # one line per run
    return found


def children(pid: int) -> list[int]:
    """The child processes of ``pid`` (Linux)."""
    found = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        found += [int(c) for c in (task / "children").read_text().split()]
    return found


def gone(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split()[2]
    except (FileNotFoundError, ProcessLookupError):
        return True
    return state == "Z"


# -- a plugin that exits: its run is an error, with metrics --------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize(
    ("fault", "reason"), [("exit", "failed to build: SystemExit: 3"), ("exit_step", "SystemExit: 4")]
)
def test_a_run_whose_plugin_calls_sys_exit_writes_error_metrics(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], fault: str, reason: str
) -> None:
    metrics, rrd = tmp_path / "m.json", tmp_path / "r.rrd"
    code = main(["run", str(PAPER), "--quiet", "--set", "duration_s=1", "--set", FAULTY, "--set",
                 f"controller.params.fault={fault}", "--metrics", str(metrics), "--rrd", str(rrd)])  # fmt: skip
    m = json.loads(metrics.read_text())
    assert code == 1 and m["status"] == "error" and reason in m["reason"] and "faulty:Controller" in m["reason"]
    assert rrd.is_file() and RrdReader(rrd).recordings()  # the recording is whole too
    assert "Traceback" not in capsys.readouterr().err


# -- a bench goes on: one error row per faulty run, with its reason ------------------------------------------
REASONS = {
    "exit": "failed to build: SystemExit: 3",
    "os_exit": "its worker process exited with code 5",
    "segv": "its worker process was killed by SIGSEGV",
    "hang": "no progress for 10 s (--run-timeout)",
}


@pytest.mark.slow
def test_a_bench_survives_plugins_that_exit_crash_and_hang(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The issue's "done when": a 2-worker bench over two scenarios whose plugin exits, segfaults and hangs
    (and calls os._exit) ends by itself, one error row per faulty run with its reason, every other run kept."""
    faults = {1: "exit", 2: "segv", 3: "hang", 4: "os_exit"}
    a = scenario(tmp_path / "a.yaml", "fault-a", faults)
    b = scenario(tmp_path / "b.yaml", "fault-b", {seed: faults[(seed + 1) % 4 + 1] for seed in faults})
    out = tmp_path / "bench"
    code = main(["bench", str(a), str(b), "--trials", "5", "--jobs", "2", "--out", str(out), "--run-timeout", "10"])
    assert code == 1
    found = rows(out)
    assert len(found) == 10
    for name, by_seed in (("fault-a", faults), ("fault-b", {s: faults[(s + 1) % 4 + 1] for s in faults})):
        assert found[(name, 0)]["status"] in FLEW  # the healthy trial of each scenario flew
        for seed, fault in by_seed.items():
            m = found[(name, seed)]
            assert m["status"] == "error" and REASONS[fault] in m["reason"], (name, seed, m["reason"])
    summary = (out / "summary.md").read_text()
    assert "fault-a" in summary and "fault-b" in summary
    err = capsys.readouterr().err
    assert err.count("RUN FAILED") == 8 and "Traceback" not in err


@pytest.mark.slow
def test_a_bench_with_one_job_survives_a_plugin_that_kills_its_process(tmp_path: Path) -> None:
    """``--jobs 1`` runs each job in a child process too: os._exit and SIGSEGV in a plugin end that run only."""
    path = scenario(tmp_path / "a.yaml", "one-job", {0: "os_exit", 1: "segv"})
    out = tmp_path / "bench"
    assert main(["bench", str(path), "--trials", "3", "--jobs", "1", "--out", str(out)]) == 1
    found = rows(out)
    assert REASONS["os_exit"] in found[("one-job", 0)]["reason"]
    assert REASONS["segv"] in found[("one-job", 1)]["reason"]
    assert found[("one-job", 2)]["status"] in FLEW
    assert (out / "summary.md").is_file()


# -- signals end a bench whatever its workers do -------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize(("signum", "code"), [(signal.SIGTERM, 1), (signal.SIGINT, 130)])
def test_a_signal_ends_a_bench_whose_plugin_hangs(tmp_path: Path, signum: int, code: int) -> None:
    """SIGTERM (exit 1) and Ctrl-C (130) end a bench whose plugin hangs and ignores SIGTERM (its workers are
    killed after a grace), within 10 s; what finished is kept, the summary written, no worker left behind."""
    log = tmp_path / "steps.log"
    path = scenario(tmp_path / "a.yaml", "hangs", {1: "ignore_term", 2: "ignore_term"}, log=str(log))
    out = tmp_path / "bench"
    proc = subprocess.Popen(
        [sys.executable, "-m", "quadtrack", "bench", str(path), "--trials", "3", "--jobs", "2", "--out", str(out)],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 120  # seed 0 flies 2 s, seeds 1 and 2 hang at 0.2 s
        while time.monotonic() < deadline and not (
            (out / "results.jsonl").is_file() and (out / "results.jsonl").read_text().count("\n") == 1
        ):
            time.sleep(0.2)
        time.sleep(1.0)
        workers = children(proc.pid)
        assert workers and proc.poll() is None
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=10)
        assert proc.returncode == code, err
    finally:
        if proc.poll() is None:
            proc.kill()
    assert "Traceback" not in err
    assert list(rows(out)) == [("hangs", 0)] and (out / "summary.md").is_file()
    assert all(gone(pid) for pid in workers)


# -- recordings survive SIGKILL ------------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:RRD file has no footer")  # a killed writer never wrote one: expected
def test_a_killed_recording_holds_every_step_up_to_two_seconds_before_the_kill(tmp_path: Path) -> None:
    """SIGKILL of a recording run (slowed down to 5 ms a step: a block of 1024 rows would take 5 s) leaves a
    partial recording that reads back with every step up to at most 2 s of wall time before the kill."""
    rrd, log = tmp_path / "k.rrd", tmp_path / "steps.log"
    proc = subprocess.Popen(
        [sys.executable, "-m", "quadtrack", "run", str(PAPER), "--quiet", "--set", "duration_s=600", "--rrd",
         str(rrd), "--set", FAULTY, "--set", "controller.params.slow_ms=5", "--set", f"controller.params.log={log}"]
    )  # fmt: skip
    deadline = time.monotonic() + 60
    while (not log.is_file() or log.stat().st_size == 0) and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(4.0)
    proc.kill()
    killed = time.time()
    proc.wait(timeout=30)
    steps = np.loadtxt(log, ndmin=2)  # sim time, wall time of every step the run took
    due = steps[steps[:, 1] <= killed - 2.0, 0]
    assert due.size and due.max() < steps[-1, 0]  # the run got there more than 2 s before the kill
    partial = tmp_path / "k.partial.rrd"
    assert not rrd.exists() and partial.is_file()
    recorded: list[int] = []
    for chunk in RrdReader(partial).stream().to_chunks():
        if chunk.entity_path == "/plots/tracking_error/norm" and not chunk.is_static:
            recorded += chunk.to_record_batch().column("step").to_pylist()
    assert recorded == list(range(len(recorded)))  # every step from the first, once
    assert (len(recorded) - 1) * 0.02 >= due.max() - 1e-9


# -- SIGINT, in the foreground and the background ------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("background", [False, True])
def test_sigint_stops_a_run_in_the_foreground_and_the_background(tmp_path: Path, background: bool) -> None:
    """``kill -INT`` stops a run like Ctrl-C also when it was started as a shell's background job (SIGINT
    inherited ignored): status interrupted, exit 1, the metrics and the recording kept."""
    rrd, metrics, log = tmp_path / "i.rrd", tmp_path / "i.json", tmp_path / "steps.log"

    def as_background() -> None:
        signal.signal(signal.SIGINT, signal.SIG_IGN)

    proc = subprocess.Popen(
        [sys.executable, "-m", "quadtrack", "run", str(PAPER), "--quiet", "--set", "duration_s=600", "--rrd",
         str(rrd), "--metrics", str(metrics), "--set", FAULTY, "--set", f"controller.params.log={log}"],
        stderr=subprocess.PIPE, text=True, preexec_fn=as_background if background else None,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while (not log.is_file() or log.stat().st_size == 0) and time.monotonic() < deadline:
            time.sleep(0.05)  # the loop is stepping
        time.sleep(0.5)
        _, err = stop_with(proc, signal.SIGINT, 60)
        assert proc.returncode == 1, err
    finally:
        if proc.poll() is None:
            proc.kill()
    m = json.loads(metrics.read_text())
    assert m["status"] == "interrupted" and 0 < m["sim_time_s"] < 600
    assert rrd.is_file() and RrdReader(rrd).recordings()


# -- outputs that cannot be written --------------------------------------------------------------------------
@pytest.mark.parametrize(
    "args",
    [
        ["run", str(PAPER), "--rrd", "/proc/x.rrd"],
        ["run", str(PAPER), "--no-rrd", "--metrics", "/proc/x.json"],
        ["run", str(PAPER), "--no-rrd", "--metrics", "/proc/self/x/m.json"],
        ["bench", str(PAPER), "--trials", "1", "--out", "/proc/bench"],
        ["bench", str(PAPER), "--trials", "1", "--rrd", "--out", "/proc/bench"],
    ],
    ids=["rrd", "metrics", "metrics-deep", "bench-out", "bench-rrd"],
)
def test_an_output_that_cannot_be_written_is_refused_before_anything_runs(
    args: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    """/proc passes a permission check (as root); a file made and removed there does not."""
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "/proc" in err and "cannot write" in err and "Traceback" not in err


def test_a_sweep_out_that_cannot_be_written_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = tmp_path / "s.yaml"
    spec.write_text(f"name: s\nscenarios: [{PAPER}]\ngrid: {{mpc.horizon: [20]}}\n")
    assert main(["sweep", str(spec), "--out", "/proc/sweep"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "/proc/sweep: cannot write the sweep's outputs here" in err
    blocked = tmp_path / "file"
    blocked.write_text("x")
    assert main(["sweep", str(spec), "--out", str(blocked)]) == 2
    assert f"{blocked}: is not a directory" in capsys.readouterr().err


def test_the_metrics_file_is_whole_or_absent(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """A write that fails at the end (the disk full) leaves no metrics file, no temporary file, one line."""
    import quadtrack.loop.metrics

    def full(*_: Any) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(quadtrack.loop.metrics.os, "replace", full)
    metrics = tmp_path / "m.json"
    assert main(["run", str(PAPER), "--quiet", "--no-rrd", "--set", "duration_s=0.5", "--metrics", str(metrics)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot write the metrics: No space left on device" in err
    assert list(tmp_path.iterdir()) == []
