"""The leaderboard (``bench --compare``): the table from results files (exact numbers), a tiny real compare and its
table made again from its results, the CSV and Parquet export read back, the baseline's per-combination
thresholds, and one-line errors for bad compare files."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from quadtrack.loop.metrics import Metrics
from quadtrack.paths import ROOT, SCENARIOS
from quadtrack.tools.bench import load_baseline, prepare_out
from quadtrack.tools.cli import main
from quadtrack.tools.leaderboard import COMPARE_MARKER, export_table, flatten, load_compare, run_label

PAPER = SCENARIOS / "paper" / "straight_1.25.yaml"


def record(
    scenario: str,
    seed: int,
    rmse: float | None,
    peak: float | None,
    p99: float | None = None,
    status: str = "ok",
    label: str | None = None,
    step_p99: float | None = None,
) -> dict[str, Any]:
    """A metrics line as a bench writes it, with these figures (``label``: its algorithm block's)."""
    m = Metrics.failed(scenario, seed, "synthetic" if status != "ok" else "", 1.0).to_dict()
    m["status"], m["reason"] = status, (None if status == "ok" else "synthetic")
    m["tracking"]["pos_rmse_steady_m"], m["tracking"]["pos_err_max_steady_m"] = rmse, peak
    m["solver"]["solve_ms_p99"] = p99
    m["compute"]["step_ms_p99"] = step_p99
    m["tracking"]["settle_time_s"], m["estimation"]["pos_rmse_m"] = 1.0, 0.01
    m["stages_s"] = {"physics": 0.5, "control": 0.25}
    m["overrides"] = ["duration_s=2"]
    if label is not None:
        m["algorithm"] = {"label": label, "parts": {"controller": {"kind": label, "version": "1.0"}}}
    return m


def write_results(path: Path, lines: list[dict[str, Any]]) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("".join(json.dumps(m) + "\n" for m in lines))
    return path


def compare_file(path: Path, text: str = "combinations:\n  mpc: []\n  pd: [estimator.kind=paper]\n") -> Path:
    path.write_text(text)
    return path


def read_csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


# -- the table, from results files ---------------------------------------------------------------------------
MPC = [
    record("paper-straight-1.25", 0, 0.010, 0.030, 0.40, label="mpc"),
    record("paper-straight-1.25", 1, 0.020, 0.050, 0.60, label="mpc"),
    record("hard-accel-14", 0, 0.040, 0.100, 0.80, label="mpc"),
]
PD = [  # no algorithm block: the compare's directory names the combination
    record("paper-straight-1.25", 0, 0.030, 0.070, step_p99=0.2),
    record("paper-straight-1.25", 1, 0.050, 0.200, status="diverged", step_p99=0.4),
    record("hard-accel-14", 0, None, None, status="error"),
]


@pytest.mark.slow
def test_the_table_from_a_compares_results_has_these_exact_numbers(tmp_path: Path, capsys) -> None:
    out = tmp_path / "board"
    write_results(out / "mpc" / "results.jsonl", MPC)
    write_results(out / "pd" / "results.jsonl", PD)
    (out / COMPARE_MARKER).write_text("mpc\npd\n")
    cmp = compare_file(tmp_path / "cmp.yaml")
    assert main(["bench", "--compare", str(cmp), "--results", str(out)]) == 0
    printed = capsys.readouterr().out
    rows = read_csv(out / "leaderboard.csv")
    assert [(r["suite"], r["combination"], r["runs"], r["not_ok"]) for r in rows] == [
        ("paper", "mpc", "2", "0"),
        ("paper", "pd", "2", "1"),
        ("hard", "mpc", "1", "0"),
        ("hard", "pd", "1", "1"),
    ]
    paper_mpc, paper_pd, hard_mpc, hard_pd = rows
    assert float(paper_mpc["steady_rmse_cm_mean"]) == pytest.approx(1.5, abs=1e-12)
    assert float(paper_mpc["steady_rmse_cm_std"]) == pytest.approx(0.5, abs=1e-12)  # population std
    assert float(paper_mpc["steady_max_cm_worst"]) == pytest.approx(5.0, abs=1e-12)
    assert float(paper_mpc["solve_p99_ms_mean"]) == pytest.approx(0.5, abs=1e-12)
    assert float(paper_mpc["solve_p99_ms_std"]) == pytest.approx(0.1, abs=1e-12)
    # a run not ok still counts with the figures it has (the diverged one's 20 cm is the worst)
    assert float(paper_pd["steady_rmse_cm_mean"]) == pytest.approx(4.0, abs=1e-12)
    assert float(paper_pd["steady_max_cm_worst"]) == pytest.approx(20.0, abs=1e-12)
    assert paper_pd["solve_p99_ms_mean"] == "" and hard_pd["steady_rmse_cm_mean"] == ""
    assert float(hard_mpc["steady_rmse_cm_std"]) == 0.0
    # a controller that solves nothing has its whole step's p99 instead
    assert float(paper_pd["step_p99_ms_mean"]) == pytest.approx(0.3, abs=1e-12) and paper_mpc["step_p99_ms_mean"] == ""
    md = (out / "leaderboard.md").read_text()
    assert md in printed
    assert "| paper | mpc | 2 | 0/2 | 1.50 ± 0.50 | 5.00 | 0.50 ± 0.10 | - |" in md
    assert "| paper | pd | 2 | 1/2 | 4.00 ± 1.00 | 20.00 | - | 0.30 ± 0.10 |" in md
    assert "| hard | pd | 1 | 1/1 | n/a | n/a | - |" in md
    # the same runs as loose files: labels from the metrics, or from the overrides that set them
    loose_pd = [dict(m, overrides=["algorithm_label=pd"]) for m in PD]
    files = [write_results(tmp_path / "a.jsonl", MPC), write_results(tmp_path / "b.jsonl", loose_pd)]
    again = tmp_path / "again"
    assert main(["bench", "--compare", str(cmp), "--results", *map(str, files), "--out", str(again)]) == 0
    assert (again / "leaderboard.csv").read_text() == (out / "leaderboard.csv").read_text()
    # runs of a combination the file does not name are said to be left out, not dropped in silence
    capsys.readouterr()
    extra = write_results(tmp_path / "c.jsonl", [record("paper-straight-1.25", 0, 0.01, 0.02, label="mypd")])
    assert main(["bench", "--compare", str(cmp), "--results", *map(str, files), str(extra), "--out", str(again)]) == 0
    err = capsys.readouterr().err
    assert "left out 1 runs of combination mypd, which it does not name (add mypd: [...]" in err
    assert (again / "leaderboard.csv").read_text() == (out / "leaderboard.csv").read_text()


def test_a_combination_without_runs_and_results_options_are_refused(tmp_path: Path, capsys) -> None:
    out = tmp_path / "board"
    write_results(out / "mpc" / "results.jsonl", MPC)
    (out / COMPARE_MARKER).write_text("mpc\n")
    cmp = compare_file(tmp_path / "cmp.yaml")
    assert main(["bench", "--compare", str(cmp), "--results", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{cmp}: no runs of combination pd in {out}" in err
    assert main(["bench", "--results", str(out), "--trials", "2", "--export", str(tmp_path / "x.csv")]) == 2
    assert "--results: runs nothing, so it takes no --trials" in capsys.readouterr().err
    assert main(["bench", "--results", str(tmp_path / "empty")]) == 2


# -- a tiny real compare ---------------------------------------------------------------------------------------
@pytest.mark.slow
def test_a_compare_runs_each_combination_into_its_own_directory_and_the_table_again_from_them(
    tmp_path: Path, capsys
) -> None:
    cmp = compare_file(tmp_path / "cmp.yaml", "combinations:\n  default: []\n  paper: [estimator.kind=paper]\n")
    base = tmp_path / "baseline.yaml"
    base.write_text(
        "scenarios:\n  paper-straight-1.25: {tracking.pos_rmse_steady_m: {max: 5.0}}\n"
        "combinations:\n  paper:\n    paper-straight-1.25: {tracking.pos_rmse_steady_m: {max: 0.0001}}\n"
    )
    out = tmp_path / "board"
    run = ["bench", str(PAPER), "--compare", str(cmp), "--set", "duration_s=2", "--trials", "1", "--jobs", "2"]
    code = main([*run, "--out", str(out), "--check", str(base), "--export", str(tmp_path / "runs.parquet")])
    captured = capsys.readouterr()
    assert code == 1  # the paper combination misses its own (impossible) bound; the default meets scenarios
    assert "CHECK FAILED: paper: paper-straight-1.25: tracking.pos_rmse_steady_m = " in captured.err
    assert "check: default: every scenario that ran meets" in captured.out
    for label in ("default", "paper"):
        lines = [json.loads(s) for s in (out / label / "results.jsonl").read_text().splitlines()]
        assert len(lines) == 1 and lines[0]["status"] == "ok"
        assert run_label(lines[0], label) == label
        assert (out / label / "summary.md").is_file() and (out / label / "fig3_tracking_error.png").is_file()
        assert f"Combination {label}: 1 run, " in (out / label / "summary.md").read_text()
        assert lines[0]["suite"] == "paper"
    paper_line = json.loads((out / "paper" / "results.jsonl").read_text())
    assert "estimator.kind=paper" in paper_line["overrides"]
    rows = read_csv(out / "leaderboard.csv")
    assert [(r["suite"], r["combination"], r["runs"], r["not_ok"]) for r in rows] == [
        ("paper", "default", "1", "0"),
        ("paper", "paper", "1", "0"),
    ]
    assert float(rows[0]["steady_rmse_cm_mean"]) == pytest.approx(
        100 * json.loads((out / "default" / "results.jsonl").read_text())["tracking"]["pos_rmse_steady_m"]
    )
    assert (out / "leaderboard.md").read_text() in captured.out and (out / "leaderboard.png").is_file()
    # the table again from the results, nothing run: the same numbers; the gate the same verdict
    before = (out / "leaderboard.csv").read_text()
    (out / "leaderboard.csv").unlink()
    assert main(["bench", "--compare", str(cmp), "--results", str(out), "--check", str(base)]) == 1
    assert (out / "leaderboard.csv").read_text() == before
    # a second compare into the same place replaces the first one's combinations, not other folders
    (out / "mine").mkdir()
    solo = compare_file(tmp_path / "solo.yaml", "combinations:\n  solo: []\n")
    assert main(["bench", str(PAPER), "--compare", str(solo), *run[4:], "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == ["mine", "solo"]


# -- export ----------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_the_export_reads_back_one_row_per_run_with_dotted_columns(tmp_path: Path, suffix: str, capsys) -> None:
    landing = record("landing-straight-5", 0, 0.02, 0.05, 0.3, label="mpc")
    landing["landing"] = {"success": True, "attempts": 1, "reason": None}
    results = write_results(tmp_path / "r.jsonl", [*MPC, landing, record("paper-x", 3, None, None, status="error")])
    path = tmp_path / f"runs{suffix}"
    assert main(["bench", "--results", str(results), "--export", str(path)]) == 0
    assert f"export: {path} (5 runs," in capsys.readouterr().out
    lines = [json.loads(s) for s in results.read_text().splitlines()]
    columns, rows = export_table([(run_label(m), m) for m in lines])
    assert columns[:4] == ["combination", "suite", "schema_version", "scenario"]
    inner = {"tracking.pos_rmse_steady_m", "stages_s.control", "landing.success", "algorithm.parts.controller.kind"}
    assert inner <= set(columns) and "landing" not in columns and "algorithm" not in columns
    assert rows[0]["overrides"] == '["duration_s=2"]' and rows[4]["combination"] == "default"
    if suffix == ".csv":
        back = read_csv(path)
        assert list(back[0]) == columns
        assert back == [{c: "" if r[c] is None else str(r[c]) for c in columns} for r in rows]
        assert float(back[1]["tracking.pos_rmse_steady_m"]) == 0.020  # repr: exact
    else:
        import pyarrow.parquet as pq

        table = pq.read_table(path)
        assert table.column_names == columns
        assert table.to_pylist() == rows
    assert flatten({"a": {"b": 1, "c": [1, 2]}, "d": None}) == {"a.b": 1, "a.c": "[1, 2]", "d": None}


def test_an_export_path_is_checked_before_anything_runs(tmp_path: Path, capsys) -> None:
    results = write_results(tmp_path / "r.jsonl", MPC)
    assert main(["bench", "--results", str(results), "--export", str(tmp_path / "runs.xlsx")]) == 2
    assert "runs.xlsx: the export's suffix picks its format: .csv or .parquet" in capsys.readouterr().err
    assert main(["bench", str(PAPER), "--out", str(tmp_path / "b"), "--export", str(tmp_path / "r.json")]) == 2
    assert not (tmp_path / "b").exists()


# -- the gate: each combination by its own thresholds --------------------------------------------------------------
@pytest.mark.slow
def test_the_baseline_holds_each_combinations_row_and_keeps_scenarios_for_the_default(tmp_path: Path, capsys) -> None:
    out = tmp_path / "board"
    write_results(out / "mpc" / "results.jsonl", MPC)
    write_results(out / "pd" / "results.jsonl", [m for m in PD if m["status"] == "ok"])
    (out / COMPARE_MARKER).write_text("mpc\npd\n")
    cmp = compare_file(tmp_path / "cmp.yaml")
    base = tmp_path / "b.yaml"
    base.write_text(
        "scenarios:\n  paper-straight-1.25: {tracking.pos_rmse_steady_m: {max: 0.001}}\n"
        "combinations:\n"
        "  mpc:\n    paper-straight-1.25: {tracking.pos_rmse_steady_m: {max: 0.025}}\n"
        "    hard-accel-14: {tracking.pos_rmse_steady_m: {max: 0.05}}\n"
    )
    gate = ["bench", "--compare", str(cmp), "--results", str(out), "--check", str(base)]
    assert main(gate) == 0  # pd has no thresholds: not judged, and not against the default's scenarios
    assert f"check: pd: {base} has no thresholds for it (combinations.pd), not judged" in capsys.readouterr().out
    assert main([*gate, "--require-all"]) == 1
    assert f"CHECK FAILED: pd: {base} has no thresholds for it (combinations.pd)" in capsys.readouterr().err
    base.write_text(base.read_text() + "  pd:\n    paper-straight-1.25: {tracking.pos_rmse_steady_m: {max: 0.02}}\n")
    assert main(gate) == 1
    err = capsys.readouterr().err
    assert "CHECK FAILED: pd: paper-straight-1.25: tracking.pos_rmse_steady_m = 0.03 > max 0.02" in err
    assert "mpc:" not in err
    # without --compare: runs of a label with a section by that section; unlabelled ones by scenarios, as before
    assert main(["bench", "--results", str(out / "pd"), "--check", str(base)]) == 1
    assert "CHECK FAILED: pd: paper-straight-1.25" in capsys.readouterr().err
    plain = write_results(tmp_path / "plain.jsonl", [record("paper-straight-1.25", 0, 0.01, 0.03)])
    assert main(["bench", "--results", str(plain), "--check", str(base)]) == 1
    assert "CHECK FAILED: paper-straight-1.25: tracking.pos_rmse_steady_m = 0.01 > max 0.001" in (
        capsys.readouterr().err
    )
    bad = tmp_path / "bad.yaml"
    bad.write_text("combinations:\n  mpc:\n    paper-straight-1.25: {tracking.pos_rmse_steady_m: {}}\n")
    with pytest.raises(Exception, match=r"combinations\.mpc\.paper-straight-1\.25\.tracking\.pos_rmse_steady_m"):
        load_baseline(bad)


@pytest.mark.slow
def test_make_baseline_writes_each_combinations_section_and_the_default_as_before(tmp_path: Path) -> None:
    out = tmp_path / "board"
    write_results(out / "default" / "results.jsonl", [record("paper-straight-1.25", 0, 0.01, 0.03)])
    write_results(out / "pd" / "results.jsonl", [record("paper-straight-1.25", 0, 0.03, 0.07)])
    (out / COMPARE_MARKER).write_text("default\npd\n")
    script = [sys.executable, str(ROOT / "benchmarks" / "make_baseline.py")]
    full = subprocess.run([*script, str(out)], capture_output=True, text=True, check=True).stdout
    path = tmp_path / "baseline.yaml"
    path.write_text(full)
    baseline = load_baseline(path)
    assert baseline.scenarios["paper-straight-1.25"]["tracking.pos_rmse_steady_m"].max == 0.015
    assert baseline.combinations["pd"]["paper-straight-1.25"]["tracking.pos_rmse_steady_m"].max == 0.04
    only = subprocess.run([*script, str(out), "--combinations-only"], capture_output=True, text=True, check=True)
    assert only.stdout.startswith("# Each combination") and "scenarios:" not in only.stdout
    # one bench's results: the file as before (scenarios only)
    alone = subprocess.run([*script, str(out / "default" / "results.jsonl")], capture_output=True, text=True)
    assert alone.returncode == 0 and "combinations" not in alone.stdout


# -- bad compare files -----------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("text", "where"),
    [
        (None, "no such file"),
        ("combinations: [a\n", "not valid YAML at line"),
        ("combinations: {}\n", "combinations: lists no combinations"),
        ("combinations:\n  a: []\n  a: [estimator.kind=paper]\n", "duplicate key 'a'"),
        ("combinations:\n  pd: []\n  PD: [estimator.kind=paper]\n", "combinations.PD: the label is also given as 'pd'"),
        ("combinations:\n  a b: []\n", "combinations.a b: a label is"),
        ("combinations:\n  a:\n", "combinations.a: must be a list of dotted.key=value overrides ([] for none)"),
        ("combinations:\n  a: [estimator.kind]\n", "combinations.a.0: expected dotted.key=value"),
        ("combinations:\n  a: [label=x]\n", "combinations.a.0: the combination's name is its label"),
        ("combinations:\n  a: [x=1, x=2]\n", "combinations.a.1: x is set twice"),
        ("combinations:\n  a: []\n  b: []\n", "combinations.b: the same overrides as combination 'a'"),
        ("combos:\n  a: []\n", "combos: unknown key"),
        ("combinations:\n  a: [estimator.kind=nonsense]\n", "combinations.a: estimator.kind"),
    ],
)
def test_a_bad_compare_file_is_one_line_naming_the_file_and_field(
    tmp_path: Path, capsys, text: str | None, where: str
) -> None:
    path = tmp_path / "cmp.yaml"
    if text is not None:
        path.write_text(text)
    out = tmp_path / "out"
    assert main(["bench", str(PAPER), "--compare", str(path), "--trials", "1", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"quadtrack: error: {path}: ") and where in err, err
    assert not out.exists()  # nothing written


def test_a_compare_refuses_its_own_label_on_the_command_line_and_variants(tmp_path: Path, capsys) -> None:
    cmp = compare_file(tmp_path / "cmp.yaml")
    base = ["bench", str(PAPER), "--compare", str(cmp), "--out", str(tmp_path / "o")]
    assert main([*base, "--set", "label=x"]) == 2
    assert "--set: each combination's runs are labelled by its name" in capsys.readouterr().err
    assert main([*base, "--variants"]) == 2
    assert main([*base, "--require-all"]) == 2
    assert load_compare(ROOT / "benchmarks" / "leaderboard.yaml")[0].overrides == (
        "estimator.kind=paper",
        "predictor.kind=polynomial",
    )


def test_a_bench_clears_only_the_combination_directories_its_compare_wrote(tmp_path: Path) -> None:
    out = tmp_path / "board"
    prepare_out(out, force=False)
    (out / COMPARE_MARKER).write_text("a\n")
    for name in ("a", "b"):  # a: the compare's; b: a bench of its own inside (bench/hard in bench/)
        prepare_out(out / name, force=False)
        write_results(out / name / "results.jsonl", MPC)
    (out / "leaderboard.md").write_text("old")
    prepare_out(out, force=False)
    assert sorted(p.name for p in out.iterdir()) == [".quadtrack-bench", "b"]


@pytest.mark.slow
def test_a_bench_of_another_combination_writes_to_its_own_default_directory(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    short = ["--set", "duration_s=1", "--trials", "1", "--jobs", "1"]
    assert main(["bench", str(PAPER), *short, "--set", "estimator.kind=paper"]) == 0
    assert (tmp_path / "bench" / "paper" / "results.jsonl").is_file()
    assert not (tmp_path / "bench" / "results.jsonl").exists()
    assert main(["bench", str(PAPER), *short]) == 0  # the default's bench, beside it: neither overwrites the other
    assert (tmp_path / "bench" / "results.jsonl").is_file() and (tmp_path / "bench" / "paper" / "summary.md").is_file()


# -- issue 33: suites are folders, overlapping results count once, figures name their combination -----------------
@pytest.mark.slow
def test_a_bench_writes_each_runs_suite_as_its_folder_and_the_table_keeps_folders_apart(tmp_path: Path, capsys) -> None:
    """Two folders of scenarios named alike (``hidden-*``) are two suites: each line carries its folder; a line
    without ``suite`` (an older bench's) falls back to the name's prefix."""
    text = PAPER.read_text()
    for folder in ("north", "south"):
        (tmp_path / "suites" / folder).mkdir(parents=True)
        (tmp_path / "suites" / folder / "s.yaml").write_text(text.replace("paper-straight-1.25", f"hidden-{folder}"))
    out = tmp_path / "b"
    short = ["--set", "duration_s=0.5", "--trials", "1", "--jobs", "1", "--out", str(out)]
    assert main(["bench", str(tmp_path / "suites"), *short]) == 0
    lines = [json.loads(s) for s in (out / "results.jsonl").read_text().splitlines()]
    assert [(m["scenario"], m["suite"]) for m in lines] == [("hidden-north", "north"), ("hidden-south", "south")]
    assert list(lines[0])[:4] == ["schema_version", "scenario", "seed", "suite"]
    cmp = compare_file(tmp_path / "cmp.yaml", "combinations:\n  default: []\n")
    capsys.readouterr()
    assert main(["bench", "--compare", str(cmp), "--results", str(out)]) == 0
    rows = read_csv(out / "leaderboard.csv")
    assert [(r["suite"], r["runs"]) for r in rows] == [("north", "1"), ("south", "1")]
    old = write_results(tmp_path / "old.jsonl", [{k: v for k, v in m.items() if k != "suite"} for m in lines])
    assert main(["bench", "--compare", str(cmp), "--results", str(old), "--out", str(tmp_path / "o")]) == 0
    assert [(r["suite"], r["runs"]) for r in read_csv(tmp_path / "o" / "leaderboard.csv")] == [("hidden", "2")]
    columns, rows_ = export_table([(run_label(m), m) for m in lines])
    assert columns[:4] == ["combination", "suite", "schema_version", "scenario"] and columns.count("suite") == 1
    assert [r["suite"] for r in rows_] == ["north", "south"]


@pytest.mark.slow
def test_overlapping_results_count_each_run_once_and_say_so(tmp_path: Path, capsys) -> None:
    """The same combination's runs in two directories (seeds 0-1 in both, 2 in one): 3 runs, not 5, and a note
    naming the file they were first read from."""
    a = write_results(tmp_path / "a" / "results.jsonl", [record("paper-x", s, 0.01 * (s + 1), 0.05) for s in (0, 1)])
    b = write_results(tmp_path / "b" / "results.jsonl", [record("paper-x", s, 0.5, 0.9) for s in (0, 1, 2)])
    cmp = compare_file(tmp_path / "cmp.yaml", "combinations:\n  default: []\n")
    assert main(["bench", "--compare", str(cmp), "--results", str(a), str(b), "--out", str(tmp_path / "o")]) == 0
    captured = capsys.readouterr()
    assert f"{b}: 2 runs (combination, scenario and seed) already read from {a}, counted once" in captured.err
    assert f"{b}: 1 run of 1 scenario" in captured.out
    (row,) = read_csv(tmp_path / "o" / "leaderboard.csv")
    assert row["runs"] == "3"  # seeds 0 and 1 from a (the first read), 2 from b
    assert float(row["steady_rmse_cm_mean"]) == pytest.approx((1.0 + 2.0 + 50.0) / 3)
    # another combination's runs of the same scenario and seed are other runs
    other = write_results(tmp_path / "c.jsonl", [record("paper-x", 0, 0.01, 0.05, label="pd")])
    cmp2 = compare_file(tmp_path / "cmp2.yaml", "combinations:\n  default: []\n  pd: [estimator.kind=paper]\n")
    assert main(["bench", "--compare", str(cmp2), "--results", str(a), str(other), "--out", str(tmp_path / "p")]) == 0
    assert [r["runs"] for r in read_csv(tmp_path / "p" / "leaderboard.csv")] == ["2", "1"]


def test_the_leaderboard_figure_draws_each_cells_runs_side_by_side(tmp_path: Path, monkeypatch, capsys) -> None:
    """``OUT/leaderboard.png`` beside the table, drawn from each (suite, combination)'s steady RMSEs in cm, in the
    table's order, and linked from the markdown; none when no run has a steady RMSE."""
    import quadtrack.tools.figures as figures

    drawn: list[tuple] = []
    real = figures.leaderboard_figure

    def spy(path: Path, suites, combinations, rmse_cm) -> None:
        drawn.append((list(suites), list(combinations), {k: list(v) for k, v in rmse_cm.items()}))
        real(path, suites, combinations, rmse_cm)

    monkeypatch.setattr(figures, "leaderboard_figure", spy)
    out = tmp_path / "board"
    write_results(out / "mpc" / "results.jsonl", MPC)
    write_results(out / "pd" / "results.jsonl", PD)
    (out / COMPARE_MARKER).write_text("mpc\npd\n")
    assert main(["bench", "--compare", str(compare_file(tmp_path / "cmp.yaml")), "--results", str(out)]) == 0
    assert (out / "leaderboard.png").stat().st_size > 10_000
    assert "![Steady RMSE per suite and combination](leaderboard.png)" in (out / "leaderboard.md").read_text()
    ((suites, labels, values),) = drawn
    assert suites == ["paper", "hard"] and labels == ["mpc", "pd"]
    assert values[("paper", "mpc")] == pytest.approx([1.0, 2.0]) and values[("hard", "mpc")] == pytest.approx([4.0])
    assert values[("paper", "pd")] == pytest.approx([3.0, 5.0]) and values[("hard", "pd")] == []
    nothing = [record("paper-x", 0, None, None, label="mpc")]
    write_results(out / "mpc" / "results.jsonl", nothing)
    write_results(out / "pd" / "results.jsonl", [dict(m, algorithm={"label": "pd"}) for m in nothing])
    assert main(["bench", "--compare", str(tmp_path / "cmp.yaml"), "--results", str(out)]) == 0
    assert not (out / "leaderboard.png").exists() and len(drawn) == 1


def saved_texts(monkeypatch) -> list[list[str]]:
    """Every figure saved from now on: its titles, legend entries and suptitle."""
    import matplotlib.figure

    texts: list[list[str]] = []

    def savefig(fig, path, *args, **kwargs) -> None:
        found = [fig._suptitle.get_text()] if fig._suptitle is not None else []
        for ax in fig.axes:
            found.append(ax.get_title())
            legend = ax.get_legend()
            found += [t.get_text() for t in legend.get_texts()] if legend is not None else []
        texts.append(found)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", savefig)
    return texts


@pytest.mark.slow
def test_each_combinations_figures_name_it(tmp_path: Path, monkeypatch) -> None:
    """Fig. 3's title and (with five scenarios or more, one panel each) its legend name the combination, not
    "default"; the top views' titles too; without a name given, the runs' labels."""
    import numpy as np

    from quadtrack.tools.bench import write_figures
    from quadtrack.tools.report import Collected

    texts = saved_texts(monkeypatch)
    t = np.linspace(0.0, 2.0, 11)
    collected = {}
    for i in range(5):
        c = Collected()
        c.metrics = [record(f"paper-s{i}", s, 0.01, 0.02, label="pd") for s in (0, 1)]
        c.t, c.norms = t, [np.full(11, 0.01), np.full(11, 0.02)]
        collected[f"paper-s{i}"] = c
    write_figures(list(collected), collected, tmp_path, 1, "pd")
    ((*fig3,),) = texts
    assert fig3[0].startswith("pd: position tracking error") and "pd (2 trials)" in fig3
    assert not any("default" in text for text in fig3)
    texts.clear()
    write_figures(list(collected), collected, tmp_path, 1)  # the runs' own label
    assert texts[0][0].startswith("pd: position tracking error")


@pytest.mark.slow
def test_a_combinations_summary_states_its_own_run_time_and_what_the_prediction_column_depends_on() -> None:
    from quadtrack.tools.report import PREDICTION_NOTE, Collected, summary_markdown

    c = Collected()
    c.metrics = [record("paper-x", s, 0.01, 0.02) for s in (0, 1)]
    text = summary_markdown(["paper-x"], {"paper-x": c}, 60.0, 2, False, own=7.25, combination="pd")
    assert "Combination pd: 2 runs, 7.2 s of run time (its runs' seconds added up); the whole compare took 60.0 s" in (
        text
    )
    assert PREDICTION_NOTE in text and "horizon" in PREDICTION_NOTE
    plain = summary_markdown(["paper-x"], {"paper-x": c}, 60.0, 2, False)
    assert "2 runs in 60.0 s wall with 2 jobs" in plain and PREDICTION_NOTE in plain
