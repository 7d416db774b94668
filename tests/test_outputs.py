"""Outputs a user can trust: paths checked first, files honouring the umask, runs named by what was run, runs that
never tracked not passed off as successes, a bench that owns its directory, signals, the viewer, the streamed
recording. Each test is one of the promises of the README."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest
from rerun.chunk import RrdReader

from quadtrack.paths import SCENARIOS
from quadtrack.tools.cli import main, run_name

PAPER = SCENARIOS / "paper" / "straight_1.25.yaml"


@pytest.mark.slow
def test_an_unwritable_metrics_path_stops_the_run_before_it_starts(tmp_path: Path, capsys) -> None:
    t0 = time.perf_counter()
    assert main(["run", str(PAPER), "--no-rrd", "--metrics", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{tmp_path}: is a directory" in err and "Traceback" not in err
    assert time.perf_counter() - t0 < 5.0  # refused before simulating 20 s
    blocked = tmp_path / "file"
    blocked.write_text("x")
    assert main(["run", str(PAPER), "--no-rrd", "--metrics", str(blocked / "m.json")]) == 2
    assert "cannot write the metrics here" in capsys.readouterr().err
    assert main(["run", str(PAPER), "--rrd", str(tmp_path / "x.png")]) == 2
    assert "must end in .rrd" in capsys.readouterr().err


@pytest.mark.slow
def test_outputs_honour_the_umask(tmp_path: Path) -> None:
    previous = os.umask(0o027)
    try:
        assert main(["run", str(PAPER), "--quiet", "--set", "duration_s=3", "--rrd", str(tmp_path / "r.rrd"),
                     "--metrics", str(tmp_path / "m.json")]) == 0  # fmt: skip
        out = tmp_path / "bench"
        assert (
            main(["bench", str(PAPER), "--trials", "1", "--jobs", "1", "--out", str(out), "--set", "duration_s=3"]) == 0
        )
    finally:
        os.umask(previous)
    for f in (tmp_path / "m.json", tmp_path / "r.rrd", out / "summary.md", out / "results.jsonl"):
        assert f.stat().st_mode & 0o777 == 0o640, f


@pytest.mark.slow
def test_a_modified_scenario_gets_its_own_name_and_records_its_overrides(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(PAPER), "--quiet", "--set", "duration_s=3", "--metrics", "a.json"]) == 0
    assert main(["run", str(PAPER), "--quiet", "--set", "duration_s=3", "--set", "car.start.speed_mps=2",
                 "--metrics", "b.json"]) == 0  # fmt: skip
    names = sorted(p.name for p in (tmp_path / "runs").iterdir())
    assert len(names) == 2 and names[0] != names[1]
    assert run_name("paper-straight-1.25", 0, []) == "paper-straight-1.25-seed0"
    assert json.loads((tmp_path / "b.json").read_text())["overrides"] == ["duration_s=3", "car.start.speed_mps=2"]


@pytest.mark.slow
def test_a_run_that_never_tracks_is_not_a_success(tmp_path: Path, capsys) -> None:
    """A 5 deg tilt limit cannot keep up with a 10 m/s car: the quad falls behind, the run ends, it never
    tracked (and it did not crash)."""
    metrics = tmp_path / "m.json"
    code = main(["run", str(PAPER), "--no-rrd", "--metrics", str(metrics), "--set", "mpc.tilt_limit_deg=5",
                 "--set", "car.start.speed_mps=10", "--set", "duration_s=8"])  # fmt: skip
    m = json.loads(metrics.read_text())
    assert code == 1 and m["status"] == "not_tracking" and m["reason"].startswith("fell behind: 50")
    assert "not_tracking" in capsys.readouterr().out


@pytest.mark.slow
def test_a_bench_clears_what_it_owns_and_refuses_a_foreign_directory(tmp_path: Path, capsys) -> None:
    out = tmp_path / "bench"
    args = ["bench", "--trials", "1", "--jobs", "1", "--out", str(out), "--set", "duration_s=3"]
    assert main([*args[:1], str(PAPER), *args[1:]]) == 0
    assert (out / "fig2_top_view_paper-straight-1.25.png").exists()
    other = SCENARIOS / "paper" / "straight_0.25.yaml"
    assert main([*args[:1], str(other), *args[1:]]) == 0
    figures = sorted(p.name for p in out.glob("fig2_*.png"))
    assert figures == ["fig2_top_view_paper-straight-0.25.png"]  # the previous run's figure is gone
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("keep me")
    assert main(["bench", str(PAPER), "--trials", "1", "--jobs", "1", "--out", str(foreign)]) == 2
    assert "is not empty and no bench wrote it" in capsys.readouterr().err
    assert main(["bench", str(PAPER), "--trials", "1", "--jobs", "1", "--out", str(foreign), "--force",
                 "--set", "duration_s=3"]) == 0  # fmt: skip
    assert (foreign / "notes.txt").read_text() == "keep me"


@pytest.mark.slow
def test_render_renders_the_time_asked_for(tmp_path: Path, capsys) -> None:
    out = tmp_path / "f.png"
    assert main(["render", str(PAPER), "--time", "8.5", "--out", str(out)]) == 0
    assert "at t = 8.50 s" in capsys.readouterr().out
    assert main(["render", str(PAPER), "--time", "0", "--out", str(out), "--set", "rates_hz.control=10"]) == 0
    assert "at t = 0.00 s" in capsys.readouterr().out
    assert matplotlib.image.imread(out).std() > 0.01


def test_errors_list_every_problem_in_words(tmp_path: Path, capsys) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        "seed: 0\nduration_s: 5\ncar:\n  start: {speed_mps: '10 m/s', yaw: 3}\nquad: {offset_m: [0, 1], yaw: up}\n"
    )
    assert main(["check", str(bad)]) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 4 and all(line.startswith(f"quadtrack: error: {bad}: ") for line in lines)
    assert "car.start.speed_mps: '10 m/s' is not a number; give metres per second, e.g. 10" in err
    assert "car.start.yaw: unknown key (did you mean yaw_deg?)" in err
    assert "quad.yaw: must be one of follow or hold" in err and "quad.offset_m.2: value 3 of the list is missing" in err
    assert "and 1 more" not in err and "valid tuple" not in err and "Input should" not in err
    assert main(["check", str(SCENARIOS / "paper")]) == 0  # directories too, as bench takes them


@pytest.mark.slow
def test_sigterm_stops_a_run_like_ctrl_c(tmp_path: Path) -> None:
    """SIGTERM (``timeout``, CI cancellation, ``kill``) keeps the outputs, also in a process that ignores SIGINT
    (a shell's background job)."""
    for ignore_sigint in (False, True):
        rrd, metrics = tmp_path / f"t{ignore_sigint}.rrd", tmp_path / f"t{ignore_sigint}.json"
        started = tmp_path / f"started{ignore_sigint}"
        preexec = (lambda: signal.signal(signal.SIGINT, signal.SIG_IGN)) if ignore_sigint else None
        with started.open("w") as stdout:
            proc = subprocess.Popen(
                [sys.executable, "-m", "quadtrack", "run", str(PAPER), "--set", "duration_s=600", "--rrd", str(rrd),
                 "--metrics", str(metrics)],
                stdout=stdout, stderr=subprocess.PIPE, preexec_fn=preexec,
            )  # fmt: skip
        deadline = time.monotonic() + 60
        while "running" not in started.read_text() and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(1.5)
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=60) == 1
        m = json.loads(metrics.read_text())
        assert m["status"] == "interrupted" and 0 < m["sim_time_s"] < 600
        assert subprocess.run(["rerun", "rrd", "verify", str(rrd)], capture_output=True).returncode == 0


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:RRD file has no footer")  # a killed writer never wrote one: expected
def test_a_killed_run_keeps_what_it_streamed(tmp_path: Path) -> None:
    """SIGKILL gives no chance to finish: the recording streamed so far is there, under its partial name."""
    rrd = tmp_path / "k.rrd"
    proc = subprocess.Popen(
        [sys.executable, "-m", "quadtrack", "run", str(PAPER), "--set", "duration_s=600", "--rrd", str(rrd), "--quiet"]
    )
    partial = tmp_path / "k.partial.rrd"
    deadline = time.monotonic() + 60
    while (not partial.exists() or partial.stat().st_size < 2_000_000) and time.monotonic() < deadline:
        time.sleep(0.2)
    proc.kill()
    proc.wait(timeout=30)
    assert not rrd.exists() and partial.exists()  # never passed off as a finished recording
    rows = sum(
        c.num_rows
        for c in RrdReader(partial).stream().to_chunks()
        if c.entity_path == "/world/quad" and not c.is_static
    )
    assert rows >= 1024  # at least one streamed block of the run


@pytest.mark.slow
def test_view_without_a_display_and_the_web_viewer(tmp_path: Path, capsys, monkeypatch) -> None:
    rrd = tmp_path / "v.rrd"
    assert main(["run", str(PAPER), "--quiet", "--set", "duration_s=3", "--rrd", str(rrd)]) == 0
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["view", str(rrd)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no display here" in err and f"quadtrack view --web {rrd}" in err
    assert main(["view", str(PAPER)]) == 2
    assert "is not a Rerun recording" in capsys.readouterr().err
    proc = subprocess.Popen(
        [sys.executable, "-m", "quadtrack", "view", "--web", str(rrd)], stdout=subprocess.PIPE, text=True
    )
    try:
        line = proc.stdout.readline() if proc.stdout else ""
        assert "open http://127.0.0.1:" in line and "rerun%2Bhttp%3A%2F%2F127.0.0.1" in line
        time.sleep(2.0)
        listening = subprocess.run(["ss", "-ltnp"], capture_output=True, text=True).stdout
        ours = [row for row in listening.splitlines() if "rerun" in row]
        assert ours and all("127.0.0.1:" in row for row in ours)
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=20)
    time.sleep(0.5)
    assert "rerun" not in subprocess.run(["ss", "-ltnp"], capture_output=True, text=True).stdout


@pytest.mark.slow
def test_no_figures_leaves_the_summary_results_and_leaderboard_and_draws_nothing(tmp_path: Path) -> None:
    """``--no-figures`` (CI's gates): a bench and a compare write what they always do but no PNG."""
    combos = tmp_path / "combos.yaml"
    combos.write_text("combinations:\n  default: []\n  short: [mpc.horizon=20]\n")
    scenario = [str(SCENARIOS / "paper" / "straight_0.25.yaml"), "--trials", "1", "--jobs", "1"]
    scenario += ["--set", "duration_s=1"]
    bench, compare = tmp_path / "bench", tmp_path / "compare"
    assert main(["bench", *scenario, "--out", str(bench), "--no-figures"]) == 0
    assert main(["bench", *scenario, "--out", str(compare), "--compare", str(combos), "--no-figures"]) == 0
    assert (bench / "summary.md").is_file() and (bench / "results.jsonl").read_text().count("\n") == 1
    assert (compare / "leaderboard.md").is_file() and (compare / "short" / "results.jsonl").is_file()
    assert not list(tmp_path.rglob("*.png"))
    assert main(["bench", "--results", str(bench), "--no-figures"]) == 2  # nothing runs, so nothing to leave out


@pytest.mark.slow
def test_figures_small_multiples_and_the_worst_trial(tmp_path: Path) -> None:
    from quadtrack.tools.figures import ErrorCurves, tracking_error_figure

    t = np.arange(100) * 0.1

    def errors(i: int) -> np.ndarray:
        return np.abs(np.random.default_rng(i).normal(0.05, 0.01, (3, 100)))

    curves = [ErrorCurves(f"s{i}" + ("[v]" if j else ""), t, errors(i)) for i in range(6) for j in range(2)]
    few, many = tmp_path / "few.png", tmp_path / "many.png"
    tracking_error_figure(curves[:4], few, "t")
    tracking_error_figure(curves, many, "t")
    assert matplotlib.image.imread(many).shape[0] > matplotlib.image.imread(few).shape[0]  # panels in rows
    out = tmp_path / "bench"
    assert main(["bench", str(SCENARIOS / "hard" / "dropouts_30.yaml"), "--trials", "4", "--jobs", "2", "--out",
                 str(out), "--set", "duration_s=6", "--set", "seed=1"]) == 0  # fmt: skip
    rows = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    worst = max(rows, key=lambda m: m["tracking"]["pos_rmse_steady_m"])
    first = min(rows, key=lambda m: m["seed"])
    assert (out / "fig2_top_view_hard-dropouts-30.png").exists()
    # the worst trial gets its own panel only when it is not the first trial already drawn
    assert (out / "fig2_top_view_hard-dropouts-30_worst.png").exists() == (worst["seed"] != first["seed"])
    assert worst["seed"] != first["seed"]  # seeds 1-4: the worst is seed 2 (1.37 cm), so the panel is drawn
