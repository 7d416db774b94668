"""The command line as a new user meets it (issue 21, item 9): a closed stdout, directories of suites, a list item
of a default list, the bench gate on what ran and on earlier results, the README's figures."""

from __future__ import annotations

import json
import os
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from quadtrack.paths import ROOT, SCENARIOS
from quadtrack.scenario import load_scenario
from quadtrack.tools.bench import load_baseline
from quadtrack.tools.cli import main
from quadtrack.tools.sweep import load_spec, plan

PAPER = SCENARIOS / "paper" / "straight_1.25.yaml"
SHORT = ["--trials", "1", "--jobs", "1", "--set", "duration_s=2"]


# -- 1. a reader that closes stdout early ----------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize(
    "argv",
    [["schema"], ["check", str(SCENARIOS)], ["run", str(PAPER), "--no-rrd", "--set", "duration_s=0.2"]],
    ids=["schema", "check", "run"],
)
def test_a_closed_stdout_ends_the_command_quietly_with_141(argv: list[str]) -> None:
    read, write = os.pipe()
    os.close(read)  # the reader is gone before the first write: every write fails (as after `| head` exits)
    try:
        proc = subprocess.run(
            [sys.executable, "-m", "quadtrack", *argv], stdout=write, stderr=subprocess.PIPE, text=True, timeout=120
        )
    finally:
        os.close(write)
    assert proc.returncode == 141, proc.stderr
    assert proc.stderr == ""  # no BrokenPipeError traceback, no "Exception ignored" at exit


@pytest.mark.slow
def test_a_pipe_into_head_gets_its_lines_and_no_traceback() -> None:
    proc = subprocess.run(
        f"{shlex.quote(sys.executable)} -m quadtrack schema | head -n 2",
        shell=True,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.stdout.splitlines() == ["{", '  "$defs": {'] and proc.stderr == ""


# -- 2. directories are read with their subfolders -------------------------------------------------------------
@pytest.mark.slow
def test_check_and_bench_read_a_directorys_subfolders(tmp_path: Path, capsys) -> None:
    assert main(["check", str(SCENARIOS)]) == 0
    out = capsys.readouterr().out
    assert out.count(": ok (") == len(list(SCENARIOS.rglob("*.yaml"))) >= 30
    assert f"{SCENARIOS / 'landing' / 'straight_14.yaml'}: ok" in out

    suites = tmp_path / "suites"
    for folder, name in (("b", "second"), ("a", "first"), ("a/deeper", "third")):
        (suites / folder).mkdir(parents=True, exist_ok=True)
        (suites / folder / f"{name}.yaml").write_text(PAPER.read_text().replace("paper-straight-1.25", name))
    bench = tmp_path / "bench"
    # the same file reached twice (its directory and itself) runs once
    assert main(["bench", str(suites), str(suites / "b" / "second.yaml"), "--out", str(bench), *SHORT]) == 0
    rows = [json.loads(line)["scenario"] for line in (bench / "results.jsonl").read_text().splitlines()]
    assert sorted(rows) == ["first", "second", "third"]
    summary = (bench / "summary.md").read_text()
    positions = [summary.index(f"| {name} |") for name in ("first", "third", "second")]
    assert positions == sorted(positions)  # grouped by folder: a/, a/deeper/, b/


def test_two_files_of_one_name_in_subfolders_are_still_refused(tmp_path: Path, capsys) -> None:
    for folder in ("a", "b"):
        (tmp_path / "suites" / folder).mkdir(parents=True)
        (tmp_path / "suites" / folder / "run.yaml").write_text(PAPER.read_text())
    first, second = (tmp_path / "suites" / f / "run.yaml" for f in ("a", "b"))
    out = tmp_path / "bench"
    assert main(["bench", str(tmp_path / "suites"), *SHORT, "--out", str(out)]) == 2
    assert f"{second}: name: scenario name 'paper-straight-1.25' is also used by {first}" in capsys.readouterr().err
    assert not out.exists()
    assert main(["check", str(tmp_path / "suites")]) == 2
    captured = capsys.readouterr()
    assert f"{first}: ok" in captured.out and f"{second}: name: scenario name" in captured.err


# -- 3. an item of a list the file does not write ---------------------------------------------------------------
def test_a_list_item_of_a_default_list_starts_from_the_default(tmp_path: Path, capsys) -> None:
    assert "position_weight" not in PAPER.read_text()
    assert load_scenario(PAPER, ["mpc.position_weight.0=100"]).mpc.position_weight == (100.0, 500.0, 500.0)
    # a preset's list is the one the scenario would have
    real = SCENARIOS / "real" / "straight_1.25.yaml"
    assert load_scenario(real, ["world.wind.gust_sd_mps.2=0.7"]).world.wind.gust_sd_mps == (1.0, 1.0, 0.7)
    # an optional section left out: its keys' defaults
    sensing = load_scenario(PAPER, ["quad.sensing.latency_s=0.02"]).quad.sensing
    assert sensing is not None and sensing.latency_s == 0.02
    metrics = tmp_path / "m.json"
    run = ["run", str(PAPER), "--no-rrd", "--quiet", "--metrics", str(metrics), "--set", "duration_s=0.5"]
    assert main([*run, "--set", "mpc.position_weight.0=100"]) in (0, 1)  # it ran (0.5 s may not settle)
    assert json.loads(metrics.read_text())["overrides"] == ["duration_s=0.5", "mpc.position_weight.0=100"]
    # past the default's end, or into a number: one line naming the field
    assert main(["run", str(PAPER), "--no-rrd", "--set", "mpc.position_weight.3=1"]) == 2
    err = capsys.readouterr().err
    assert "--set: mpc.position_weight.3: no list item '3': mpc.position_weight has 3 items" in err
    assert main(["run", str(PAPER), "--no-rrd", "--set", "mpc.horizon.0=1"]) == 2
    assert "--set: mpc.horizon: is not a list (it is 30)" in capsys.readouterr().err


def test_a_sweep_indexes_a_default_list_and_refuses_a_position_past_it(tmp_path: Path) -> None:
    spec = tmp_path / "spec.yaml"
    spec.write_text(yaml.safe_dump({"name": "w", "scenarios": [str(PAPER)], "grid": {"mpc.position_weight.1": [7]}}))
    (entry,) = plan(load_spec(spec), str(spec)).entries
    job = entry.jobs[0]
    assert job.overrides == ("mpc.position_weight.1=7",)
    assert load_scenario(job.path, list(job.overrides), text=job.text).mpc.position_weight == (500.0, 7.0, 500.0)
    spec.write_text(yaml.safe_dump({"name": "w", "scenarios": [str(PAPER)], "grid": {"mpc.position_weight.3": [7]}}))
    with pytest.raises(Exception, match=r"grid\.mpc\.position_weight\.3.*no list item '3'"):
        plan(load_spec(spec), str(spec))


# -- 4. the gate judges what ran, and earlier results ------------------------------------------------------------
def _baseline(path: Path, steady_max: float) -> Path:
    path.write_text(
        "scenarios:\n"
        f"  paper-straight-1.25:\n    tracking.pos_rmse_steady_m: {{max: {steady_max}}}\n"
        "  paper-straight-0.25:\n    tracking.pos_rmse_steady_m: {max: 1.0}\n"
        "  hard-accel-14:\n    tracking.pos_rmse_steady_m: {max: 1.0}\n"
    )
    return path


@pytest.mark.slow
def test_check_judges_only_what_ran_and_rejudges_results_without_running(tmp_path: Path, capsys) -> None:
    lax, tight = _baseline(tmp_path / "lax.yaml", 1.0), _baseline(tmp_path / "tight.yaml", 0.0001)
    out = tmp_path / "bench"
    assert main(["bench", str(PAPER), *SHORT, "--out", str(out), "--check", str(lax)]) == 0
    captured = capsys.readouterr()
    assert "CHECK FAILED" not in captured.err
    assert f"check: every scenario that ran meets {lax} (1 judged; 2 of its 3 entries did not run, not judged)" in (
        captured.out
    )
    before = (out / "results.jsonl").read_text()
    # the same results judged again, nothing run: against the tight bound, by directory and by file
    for results in (out, out / "results.jsonl"):
        assert main(["bench", "--check", str(tight), "--results", str(results)]) == 1
        err = capsys.readouterr().err
        assert "CHECK FAILED: paper-straight-1.25: tracking.pos_rmse_steady_m = " in err
        assert "paper-straight-0.25" not in err and "2 of its 3 entries did not run, not judged" in err
    assert main(["bench", "--check", str(lax), "--results", str(out)]) == 0
    assert (out / "results.jsonl").read_text() == before
    # --require-all: an entry that did not run fails
    assert main(["bench", "--check", str(lax), "--results", str(out), "--require-all"]) == 1
    assert "CHECK FAILED: hard-accel-14: no runs" in capsys.readouterr().err
    # nothing the baseline lists ran: a check that judges nothing fails
    other = tmp_path / "other.yaml"
    other.write_text("scenarios:\n  demo:\n    tracking.pos_rmse_steady_m: {max: 1.0}\n")
    assert main(["bench", "--check", str(other), "--results", str(out)]) == 1
    assert "none of the 1 scenarios" in capsys.readouterr().err
    # --results runs nothing: no suites or run options, and it needs --check
    assert main(["bench", str(PAPER), "--check", str(lax), "--results", str(out)]) == 2
    assert main(["bench", "--check", str(lax), "--results", str(out), "--trials", "3"]) == 2
    assert "--results: runs nothing, so it takes no --trials" in capsys.readouterr().err
    assert main(["bench", "--results", str(out)]) == 2
    assert main(["bench", "--check", str(lax), "--results", str(tmp_path / "none")]) == 2
    assert main(["bench"]) == 2
    assert "give the suites to run" in capsys.readouterr().err


def _ci_gates() -> list[list[str]]:
    """The benchmark gates' commands in .ci/run: the default combination's, then the other combinations'."""
    text = (ROOT / ".ci" / "run").read_text().replace("\\\n", " ")  # continued lines joined
    lines = [line.strip() for line in text.splitlines() if line.strip().startswith("quadtrack bench ")]
    assert len(lines) == 2
    commands = [shlex.split(line) for line in lines]
    return [c[: c.index(">")] if ">" in c else c for c in commands]  # its output's redirection is not the gate's


def _ci_gate() -> list[str]:
    """The default combination's gate in .ci/run."""
    command = _ci_gates()[0]
    assert "--compare" not in command
    return command


def test_the_ci_gate_holds_every_other_combination_by_its_own_section() -> None:
    command = _ci_gates()[1]
    assert "--require-all" in command and "--check" in command
    baseline = load_baseline(ROOT / command[command.index("--check") + 1])
    combinations = yaml.safe_load((ROOT / command[command.index("--compare") + 1]).read_text())["combinations"]
    leaderboard = yaml.safe_load((ROOT / "benchmarks" / "leaderboard.yaml").read_text())["combinations"]
    assert set(combinations) == set(leaderboard) - {"default"}  # the leaderboard's rows, the default gated above
    assert all(combinations[label] == leaderboard[label] for label in combinations)
    for label in combinations:
        assert baseline.combinations[label], label  # a section of its own, with scenarios


@pytest.mark.slow
def test_the_ci_gate_passes_results_within_every_bound_and_fails_a_missed_one(tmp_path: Path, capsys) -> None:
    """The gate's own flags (its baseline, --require-all) on results.jsonl made at each bound of the baseline."""
    command = _ci_gate()
    baseline_path = ROOT / command[command.index("--check") + 1]
    assert "--require-all" in command
    baseline = load_baseline(baseline_path)

    def line(name: str, bounds: dict) -> dict:
        m: dict = {"scenario": name, "seed": 0, "status": "ok", "reason": None}
        for metric, bound in bounds.items():
            *sections, leaf = metric.split(".")
            node = m
            for s in sections:
                node = node.setdefault(s, {})
            node[leaf] = bound.max if bound.max is not None else bound.min
        return m

    lines = [line(name, bounds) for name, bounds in baseline.scenarios.items()]
    results = tmp_path / "results.jsonl"
    gate = ["bench", "--check", str(baseline_path), "--require-all", "--results", str(results)]
    results.write_text("".join(json.dumps(m) + "\n" for m in lines))
    assert main(gate) == 0
    assert f"({len(lines)} judged)" in capsys.readouterr().out
    missed = json.loads(json.dumps(lines))
    name, bounds = next(iter(baseline.scenarios.items()))
    metric, bound = next((k, b) for k, b in bounds.items() if b.max is not None)
    node = missed[0]
    for part in metric.split(".")[:-1]:
        node = node[part]
    node[metric.split(".")[-1]] = bound.max * 1.5 + 1
    results.write_text("".join(json.dumps(m) + "\n" for m in missed))
    assert main(gate) == 1
    assert f"CHECK FAILED: {name}: {metric} = " in capsys.readouterr().err
    results.write_text("".join(json.dumps(m) + "\n" for m in lines[1:]))  # a scenario of the baseline did not run
    assert main(gate) == 1
    assert f"CHECK FAILED: {name}: no runs" in capsys.readouterr().err


# -- 5. the README's figures ------------------------------------------------------------------------------------
def test_the_readme_names_the_command_that_makes_its_figures() -> None:
    readme = (ROOT / "README.md").read_text()
    assert "python docs/make_figures.py" in readme
    shown = {name for name in os.listdir(ROOT / "docs") if name.endswith(".png") and f"docs/{name}" in readme}
    listed = subprocess.run(
        [sys.executable, str(ROOT / "docs" / "make_figures.py"), "--list"], capture_output=True, text=True, check=True
    ).stdout
    made = {line[:-1] for line in listed.splitlines() if line.endswith(".png:")}
    assert shown - {n for n in shown if n.startswith("sweep_")} <= made  # the sweep's figures come from the sweep
    assert "  quadtrack render scenarios/demo.yaml --time 8.5 --out docs/demo.png" in listed
    assert "`quadtrack render scenarios/demo.yaml --time 8.5 --out docs/demo.png`" in readme


def test_without_the_screenshot_tool_the_recordings_are_skipped_with_a_reason(tmp_path: Path) -> None:
    env = {**os.environ, "RRD_SHOT": str(tmp_path / "missing.sh")}
    proc = subprocess.run(
        [sys.executable, str(ROOT / "docs" / "make_figures.py"), "recording_paper_straight_1.25.png"],
        capture_output=True,
        text=True,
        env=env,
        timeout=60,
    )
    assert proc.returncode == 0
    assert proc.stdout.strip() == (
        f"recording_paper_straight_1.25.png: skipped: no screenshot tool at {tmp_path / 'missing.sh'} "
        "(set RRD_SHOT to rrd_shot.sh's path)"
    )
