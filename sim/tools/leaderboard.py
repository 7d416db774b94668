"""``quadtrack bench SUITES --compare FILE.yaml``: a leaderboard of named algorithm combinations.

A compare file names each combination by its label and gives the dotted overrides that make it::

    combinations:
      paper: [estimator.kind=paper, predictor.kind=polynomial]
      default: []
      se3: [controller.kind=se3]

Every scenario of the suites runs for every combination (its overrides after the command line's ``--set``, and
``algorithm_label=LABEL``, the scenario key that names the combination in each run's metrics). Each
combination's runs go to ``OUT/LABEL/`` with what a bench writes there (``results.jsonl``, ``summary.md``, the
figures), so two combinations never overwrite each other; ``OUT/leaderboard.md`` (also printed) and
``OUT/leaderboard.csv`` hold the table: a row per suite and combination with the runs, the runs not ok, the
steady RMSE (mean ± std over the runs), the worst steady maximum and the solver's p99; ``OUT/leaderboard.png``
draws each suite's steady RMSE per combination side by side (a box over the runs). A run's suite is the folder
its scenario file was read from (``scenarios/paper/straight_1.25.yaml``: ``paper``), which the bench writes into
each result line (``suite``); a line without one (an older bench's) falls back to its scenario name up to the
first ``-``. ``--results`` makes the same table from earlier results files, each run counted once (a combination,
scenario and seed read twice, from overlapping files, is kept the first time and said); ``--export`` writes the
runs as CSV or Parquet, one row per run with flattened dotted columns.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import re
import sys
from collections import defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from quadtrack.errors import ConfigError
from quadtrack.tools.report import Collected, Stat, lookup, stat, table

if TYPE_CHECKING:  # the runner's result type: not for --help
    from quadtrack.tools.runner import JobResult

__all__ = [
    "COMPARE_MARKER",
    "Cell",
    "Combination",
    "cells",
    "export_runs",
    "flatten",
    "leaderboard_csv",
    "leaderboard_markdown",
    "load_compare",
    "read_runs",
    "run_label",
    "run_suite",
    "suite_of",
    "suite_of_path",
]

DEFAULT_LABEL = "default"
COMPARE_MARKER = ".quadtrack-compare"  # in a compare's --out: the combination directories it wrote, one a line
FIGURE = "leaderboard.png"  # in a compare's --out, beside leaderboard.md: the combinations side by side per suite
LABEL = re.compile(r"[A-Za-z0-9][A-Za-z0-9_+-]{0,63}")
LABEL_KEYS = ("label", "algorithm_label")  # the scenario key that names the combination (the lead's name first)
DOTTED_KEY = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z0-9_]+)*")
EXPORT_SUFFIXES = (".csv", ".parquet")


# -- the compare file ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Combination:
    """A named algorithm combination: the dotted overrides applied to every scenario."""

    label: str
    overrides: tuple[str, ...]


def load_compare(path: Path) -> list[Combination]:
    """The combinations of a compare file, in its order; a ``ConfigError`` naming the file and the field of its
    first problem."""
    from quadtrack.scenario import read_yaml

    source = str(path)
    data = read_yaml(path)  # no such file, not YAML, a label given twice (a duplicate key)
    if not isinstance(data, dict):
        raise ConfigError(
            f"a compare file is a mapping with one key, combinations, got {type(data).__name__}", source=source
        )
    for key in data:
        if key != "combinations":
            raise ConfigError("unknown key (a compare file has one key, combinations)", source=source, field=str(key))
    if "combinations" not in data:
        raise ConfigError("required key is missing", source=source, field="combinations")
    given = data["combinations"]
    if not isinstance(given, dict):
        raise ConfigError(
            "must be a mapping of label: [dotted.key=value, ...], got " + type(given).__name__,
            source=source,
            field="combinations",
        )
    if not given:
        raise ConfigError("lists no combinations", source=source, field="combinations")
    combos: list[Combination] = []
    folded: dict[str, str] = {}
    same: dict[tuple[str, ...], str] = {}
    for label, items in given.items():
        where = f"combinations.{label}"
        if not isinstance(label, str) or not LABEL.fullmatch(label):
            raise ConfigError(
                "a label is 1-64 letters, digits, '_', '+' or '-', starting with a letter or digit (it names the "
                "combination's output directory)",
                source=source,
                field=where,
            )
        if label.lower() in folded:
            raise ConfigError(
                f"the label is also given as {folded[label.lower()]!r} (labels name directories: case is not "
                "enough to tell them apart)",
                source=source,
                field=where,
            )
        folded[label.lower()] = label
        if not isinstance(items, list):
            raise ConfigError(
                "must be a list of dotted.key=value overrides ([] for none), got "
                + ("nothing" if items is None else type(items).__name__),
                source=source,
                field=where,
            )
        keys: set[str] = set()
        for i, item in enumerate(items):
            if not isinstance(item, str) or "=" not in item:
                raise ConfigError(f"expected dotted.key=value, got {item!r}", source=source, field=f"{where}.{i}")
            key = item.split("=", 1)[0].strip()
            if not DOTTED_KEY.fullmatch(key):
                raise ConfigError(f"not a dotted key: {key!r}", source=source, field=f"{where}.{i}")
            if key in LABEL_KEYS:
                raise ConfigError(
                    "the combination's name is its label: drop label= here", source=source, field=f"{where}.{i}"
                )
            if key in keys:
                raise ConfigError(f"{key} is set twice", source=source, field=f"{where}.{i}")
            keys.add(key)
        overrides = tuple(item.strip() for item in items)
        if overrides in same:
            raise ConfigError(f"the same overrides as combination {same[overrides]!r}", source=source, field=where)
        same[overrides] = label
        combos.append(Combination(label, overrides))
    return combos


def attributed(exc: ConfigError, source: Path, combo: Combination) -> ConfigError:
    """A scenario's refusal of a combination's overrides, as an error of the compare file's field (the scenario
    file named at the end)."""
    where = f" ({exc.source})" if exc.source else ""
    problems: list[tuple[str | None, str]] = [
        (f"combinations.{combo.label}" + (f": {field}" if field else ""), text + where) for field, text in exc.problems
    ]
    return ConfigError(exc.detail, source=str(source), problems=problems)


def label_key() -> str | None:
    """The scenario's top-level key that names the algorithm combination in every run's metrics (``label``;
    None while the schema has none)."""
    from quadtrack.scenario import Scenario

    return next((key for key in LABEL_KEYS if key in Scenario.model_fields), None)


# -- reading runs --------------------------------------------------------------------------------------------
def run_label(record: dict[str, Any], fallback: str = DEFAULT_LABEL) -> str:
    """The combination a run belongs to: its metrics' ``algorithm.label``; else (a run that failed before its
    parts were built, or older metrics) the label its overrides set; else ``fallback``."""
    algorithm = record.get("algorithm")
    label = algorithm.get("label") if isinstance(algorithm, dict) else None
    if isinstance(label, str) and label:
        return label
    overrides = record.get("overrides")
    for item in reversed(overrides if isinstance(overrides, list) else []):
        key, _, value = str(item).partition("=")
        if key.strip() in LABEL_KEYS and value.strip():
            return value.strip()
    return fallback


def suite_of(scenario: str) -> str:
    """The suite of a result line without one (an older bench's): its scenario name up to the first ``-``
    (``hard-accel-14``: ``hard``)."""
    return scenario.split("-", 1)[0]


def combination_name(collected: dict[str, Collected]) -> str:
    """The algorithm combination a bench's runs flew (``run_label``; several joined by ``, ``)."""
    labels = {run_label(m) for c in collected.values() for m in c.metrics}
    return ", ".join(sorted(labels)) or DEFAULT_LABEL


def suite_of_path(path: str | Path) -> str:
    """A scenario file's suite: the name of the folder it is read from (``scenarios/hard/accel_14.yaml``:
    ``hard``, however the bench was given it)."""
    return Path(path).absolute().parent.name or "scenarios"


def run_suite(line: dict[str, Any]) -> str:
    """A result line's suite: its ``suite`` (the bench writes the folder its scenario was read from), else its
    scenario name's prefix (``suite_of``)."""
    suite = line.get("suite")
    return suite if isinstance(suite, str) and suite else suite_of(line["scenario"])


def with_suite(result: JobResult) -> dict[str, Any]:
    """A finished job's result line with its suite (``suite_of_path`` of its scenario file), after its scenario
    name and seed; the line itself, for the results file, the summary and the gate alike."""
    metrics: dict[str, Any] = result.metrics
    if "suite" not in metrics:
        items = list(metrics.items())
        at = next((i + 1 for i, (key, _) in enumerate(items) if key == "seed"), len(items))
        items.insert(at, ("suite", suite_of_path(result.job.path)))
        metrics.clear()
        metrics.update(items)
    return metrics


def compare_labels(out: Path) -> list[str]:
    """The combination directories a compare wrote into ``out`` (none if no compare did)."""
    try:
        return [line for line in (out / COMPARE_MARKER).read_text().splitlines() if line]
    except OSError:
        return []


def fallback_label(results: Path) -> str:
    """The label of a run without one: the directory name of a compare's ``OUT/LABEL/results.jsonl``, else
    ``default``."""
    folder = results.parent
    return folder.name if folder.name in compare_labels(folder.parent) else DEFAULT_LABEL


def results_files(paths: Sequence[Path]) -> list[Path]:
    """The results files ``--results`` names: a file as given; a directory's ``results.jsonl``, or, without one,
    those of its subfolders (a compare's ``OUT``)."""
    files: list[Path] = []
    for p in paths:
        if p.is_file():
            files.append(p)
        elif p.is_dir() and (p / "results.jsonl").is_file():
            files.append(p / "results.jsonl")
        elif p.is_dir():
            found = sorted(p.glob("*/results.jsonl"))
            if not found:
                raise ConfigError(
                    "holds no results.jsonl (a bench's --out directory, or a compare's with one per combination)",
                    source=str(p),
                )
            files += found
        else:
            raise ConfigError("no such file (a bench's results.jsonl, or its --out directory)", source=str(p))
    return list(dict.fromkeys(files))


def read_runs(paths: Sequence[Path]) -> list[tuple[str, dict[str, Any]]]:
    """Every complete result line of the files ``paths`` name, with its combination's label (``run_label``, a
    compare's directory name for a run without one). Prints how many runs each file holds."""
    from quadtrack.tools.runner import read_results

    runs: list[tuple[str, dict[str, Any]]] = []
    first: dict[tuple[str, str, Any], Path] = {}  # (combination, scenario, seed): the file that gave it first
    for path in results_files(paths):
        lines = read_results(path, _result_line)
        for number, line in enumerate(lines, 1):
            if "cell" in line:
                raise ConfigError(f"line {number} is a sweep's (it has a cell), not a bench's", source=str(path))
        if not lines:
            raise ConfigError("holds no complete result lines", source=str(path))
        fallback = fallback_label(path)
        again: dict[Path, int] = defaultdict(int)
        kept = []
        for line in lines:
            label = run_label(line, fallback)
            key = (label, line["scenario"], json.dumps(line["seed"]))
            if key in first:  # the same run read before (overlapping --results): counted once
                again[first[key]] += 1
                continue
            first[key] = path
            kept.append((label, line))
        runs += kept
        scenarios = len({line["scenario"] for _, line in kept})
        print(f"{path}: {_count(len(kept), 'run')} of {_count(scenarios, 'scenario')}")
        for where, n in again.items():
            print(
                f"{path}: {_count(n, 'run')} (combination, scenario and seed) already read from {where}, "
                "counted once (the first read kept)",
                file=sys.stderr,
            )
    return runs


def _result_line(line: dict[str, Any]) -> None:
    """A metrics line as ``quadtrack run --metrics`` writes it (what the gate reads of it), else a KeyError."""
    if not isinstance(line["scenario"], str) or not isinstance(line["status"], str) or "seed" not in line:
        raise KeyError("not a result line")


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" + ("" if n == 1 else "s")


def grouped(runs: Iterable[tuple[str, dict[str, Any]]]) -> dict[str, dict[str, Collected]]:
    """Runs by combination, then by scenario (what the gate reads), in the order they come."""
    groups: dict[str, dict[str, Collected]] = defaultdict(lambda: defaultdict(Collected))
    for label, line in runs:
        groups[label][line["scenario"]].metrics.append(line)
    return {label: dict(by) for label, by in groups.items()}


# -- the table -----------------------------------------------------------------------------------------------
RMSE_KEY = "tracking.pos_rmse_steady_m"
MAX_KEY = "tracking.pos_err_max_steady_m"
TIME_KEY = "solver.solve_ms_p99"
STEP_KEY = "compute.step_ms_p99"
HEAD = (
    "suite",
    "combination",
    "runs",
    "not ok",
    "steady RMSE (cm)",
    "worst steady max (cm)",
    "solve p99 (ms)",
    "step p99 (ms)",
)
CSV_HEAD = (
    "suite",
    "combination",
    "runs",
    "not_ok",
    "steady_rmse_cm_mean",
    "steady_rmse_cm_std",
    "steady_max_cm_worst",
    "solve_p99_ms_mean",
    "solve_p99_ms_std",
    "step_p99_ms_mean",
    "step_p99_ms_std",
)


@dataclass(frozen=True)
class Cell:
    """One combination on one suite: its runs, those not ok (status other than ok), the steady RMSE (mean ± std
    over the runs that have one, in cm), the worst steady maximum (cm), the solver's p99 (mean ± std, ms;
    None where no run solved a problem) and the p99 of the autopilot's whole step (observation to command: any
    controller's, ms; None for runs older than that metric)."""

    suite: str
    combination: str
    runs: int
    not_ok: int
    rmse_cm: Stat | None
    worst_max_cm: float | None
    solve_p99_ms: Stat | None
    step_p99_ms: Stat | None = None

    def row(self) -> list[str]:
        return [
            self.suite,
            self.combination,
            str(self.runs),
            f"{self.not_ok}/{self.runs}",
            self.rmse_cm.text() if self.rmse_cm is not None else "n/a",
            f"{self.worst_max_cm:.2f}" if self.worst_max_cm is not None else "n/a",
            self.solve_p99_ms.text() if self.solve_p99_ms is not None else "-",
            self.step_p99_ms.text() if self.step_p99_ms is not None else "-",
        ]

    def csv_row(self) -> list[Any]:
        def num(x: float | None) -> Any:
            return "" if x is None else repr(x)

        rmse, p99, step = self.rmse_cm, self.solve_p99_ms, self.step_p99_ms
        return [
            self.suite,
            self.combination,
            self.runs,
            self.not_ok,
            num(rmse.mean if rmse else None),
            num(rmse.std if rmse else None),
            num(self.worst_max_cm),
            num(p99.mean if p99 else None),
            num(p99.std if p99 else None),
            num(step.mean if step else None),
            num(step.std if step else None),
        ]


def _finite(values: Iterable[Any], scale: float = 1.0) -> list[float]:
    return [float(v) * scale for v in values if isinstance(v, int | float) and math.isfinite(v)]


def cells(runs: Sequence[tuple[str, dict[str, Any]]], order: Sequence[str] | None = None) -> list[Cell]:
    """The table's cells: suites in the order their runs come, each with the combinations of ``order`` (default:
    the order they come) that ran on it."""
    by: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    suites: dict[str, None] = {}
    labels: dict[str, None] = dict.fromkeys(order) if order is not None else {}
    for label, line in runs:
        suite = run_suite(line)
        suites.setdefault(suite)
        if order is None:
            labels.setdefault(label)
        by[(suite, label)].append(line)
    out = []
    for suite in suites:
        for label in labels:
            ms = by.get((suite, label))
            if not ms:
                continue
            worst = _finite((lookup(m, MAX_KEY) for m in ms), 100.0)
            out.append(
                Cell(
                    suite=suite,
                    combination=label,
                    runs=len(ms),
                    not_ok=sum(m["status"] != "ok" for m in ms),
                    rmse_cm=stat(_finite((lookup(m, RMSE_KEY) for m in ms), 100.0)),
                    worst_max_cm=max(worst) if worst else None,
                    solve_p99_ms=stat(_finite(lookup(m, TIME_KEY) for m in ms)),
                    step_p99_ms=stat(_finite(lookup(m, STEP_KEY) for m in ms)),
                )
            )
    return out


def leaderboard_markdown(board: Sequence[Cell]) -> str:
    """``leaderboard.md``: a row per suite and combination."""
    lines = [
        "# quadtrack leaderboard",
        "",
        "Per suite and combination: the runs (every scenario of the suite x trials), those not ok (status other "
        "than ok), the steady RMSE (mean ± std over the runs that have one), the worst steady maximum error, "
        "the solver's p99 (mean ± std over the runs; - where the controller solves no problem) and the p99 of the "
        "autopilot's whole step, observation to command, for any controller (wall time: a loaded machine inflates "
        "it).",
        "",
        *table(HEAD, (c.row() for c in board)),
    ]
    return "\n".join(lines) + "\n"


def leaderboard_csv(board: Sequence[Cell]) -> str:
    """``leaderboard.csv``: the table's numbers, unrounded (empty: none)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(CSV_HEAD)
    writer.writerows(c.csv_row() for c in board)
    return buf.getvalue()


def write_board(out: Path, board: Sequence[Cell], runs: Sequence[tuple[str, dict[str, Any]]] = ()) -> str:
    """Write ``out/leaderboard.md`` and ``out/leaderboard.csv`` and, from the ``runs`` tabulated, the figure
    ``out/leaderboard.png`` (none without a steady RMSE to draw); the markdown."""
    from quadtrack.loop.metrics import write_atomic

    text = leaderboard_markdown(board)
    out.mkdir(parents=True, exist_ok=True)
    write_atomic(out / "leaderboard.md", text)
    write_atomic(out / "leaderboard.csv", leaderboard_csv(board))
    figure = write_figure(out / FIGURE, board, runs)
    if figure is not None:
        text += f"\n![Steady RMSE per suite and combination]({FIGURE})\n"
        write_atomic(out / "leaderboard.md", text)
    return text


def rmse_by_cell(runs: Sequence[tuple[str, dict[str, Any]]]) -> dict[tuple[str, str], list[float]]:
    """Each (suite, combination)'s steady RMSEs (cm) over its runs that have one."""
    by: dict[tuple[str, str], list[float]] = defaultdict(list)
    for label, line in runs:
        by[(run_suite(line), label)] += _finite([lookup(line, RMSE_KEY)], 100.0)
    return dict(by)


def write_figure(path: Path, board: Sequence[Cell], runs: Sequence[tuple[str, dict[str, Any]]]) -> Path | None:
    """The leaderboard's figure (``figures.leaderboard_figure``) of the board's suites and combinations, in its
    order; ``None`` (and no file: an older one removed) when no run has a steady RMSE."""
    values = rmse_by_cell(runs)
    if not any(values.values()):
        path.unlink(missing_ok=True)
        return None
    from quadtrack.tools.figures import leaderboard_figure

    suites = list(dict.fromkeys(c.suite for c in board))
    labels = list(dict.fromkeys(c.combination for c in board))
    leaderboard_figure(path, suites, labels, values)
    return path


# -- export --------------------------------------------------------------------------------------------------
def flatten(node: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """A metrics object as flat dotted columns (``tracking.pos_rmse_steady_m``); a list becomes its JSON text."""
    flat: dict[str, Any] = {}
    for key, value in node.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(flatten(value, f"{name}."))
        elif isinstance(value, list):
            flat[name] = json.dumps(value)
        else:
            flat[name] = value
    return flat


def export_table(runs: Sequence[tuple[str, dict[str, Any]]]) -> tuple[list[str], list[dict[str, Any]]]:
    """The columns and rows of an export: ``combination`` and ``suite``, then every run's flattened metrics (a
    column missing from a run is null in its row; a null section, e.g. ``landing`` of a tracking run, gives way
    to the columns other runs have inside it)."""
    rows = [{"combination": label, "suite": run_suite(line), **flatten(line)} for label, line in runs]
    columns = list(dict.fromkeys(key for row in rows for key in row))
    inner = {c.rsplit(".", 1)[0] for c in columns if "." in c}
    prefixes = {p for c in inner for p in _prefixes(c)}
    columns = [c for c in columns if c not in prefixes]
    return columns, [{c: row.get(c) for c in columns} for row in rows]


def _prefixes(dotted: str) -> list[str]:
    parts = dotted.split(".")
    return [".".join(parts[: i + 1]) for i in range(len(parts))]


def check_export(path: Path, inputs: Sequence[Path] = ()) -> None:
    """Refuse an export path before anything runs."""
    from quadtrack.paths import check_output

    if path.suffix not in EXPORT_SUFFIXES:
        raise ConfigError("the export's suffix picks its format: .csv or .parquet", source=str(path))
    check_output(path, "export", list(inputs))


def export_runs(path: Path, runs: Sequence[tuple[str, dict[str, Any]]]) -> None:
    """Write the runs to ``path``: CSV (``.csv``, empty for null) or Parquet (``.parquet``, pyarrow), one row per
    run."""
    columns, rows = export_table(runs)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        if path.suffix == ".csv":
            with open(tmp, "w", newline="", encoding="utf-8") as f:
                writer = csv.DictWriter(f, columns, lineterminator="\n")
                writer.writeheader()
                writer.writerows({c: ("" if v is None else v) for c, v in row.items()} for row in rows)
        else:
            try:
                import pyarrow as pa  # type: ignore[import-untyped]
                import pyarrow.parquet as pq  # type: ignore[import-untyped]
            except ImportError:
                raise ConfigError(
                    "a Parquet export needs pyarrow (pip install pyarrow; rerun-sdk installs it)", source=str(path)
                ) from None
            arrays = []
            for c in columns:
                values = [row[c] for row in rows]
                try:
                    arrays.append(pa.array(values))
                except (pa.ArrowInvalid, pa.ArrowTypeError):  # mixed types: as text
                    arrays.append(pa.array([None if v is None else str(v) for v in values], type=pa.string()))
            pq.write_table(pa.Table.from_arrays(arrays, names=columns), tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    print(f"export: {path} ({_count(len(rows), 'run')}, {len(columns)} columns)")


def _written(out: Path) -> str:
    """The leaderboard's files in ``out``, for the closing line."""
    names = ["leaderboard.md", "leaderboard.csv"] + ([FIGURE] if (out / FIGURE).is_file() else [])
    return ", ".join(str(out / name) for name in names)


def safe_stem(path: Path) -> str:
    """A compare file's name as the default output directory's (``leaderboard.yaml``: ``bench/leaderboard``)."""
    return "".join(c if c.isalnum() or c in "-_.+" else "_" for c in path.stem) or "compare"


def tabulate_results(
    args: argparse.Namespace, runs: list[tuple[str, dict[str, Any]]]
) -> list[tuple[str, dict[str, Any]]]:
    """``--compare FILE --results ...``: the leaderboard of the file's combinations from earlier runs (written to
    ``--out``, else to the one directory given), printed; the runs of those combinations, in the file's order."""
    combos = load_compare(args.compare)
    labels = [c.label for c in combos]
    present = {label for label, _ in runs}
    missing = [label for label in labels if label not in present]
    if missing:
        where = ", ".join(str(p) for p in args.results)
        raise ConfigError(f"no runs of combination {', '.join(missing)} in {where}", source=str(args.compare))
    others = sorted(present - set(labels))
    if others:  # results of a combination the file does not name: said, not tabulated
        n = sum(1 for label, _ in runs if label in others)
        print(
            f"{args.compare}: left out {n} runs of combination{'s' if len(others) > 1 else ''} "
            f"{', '.join(others)}, which it does not name (add {others[0]}: [...] to tabulate them)",
            file=sys.stderr,
        )
    mine = [(label, m) for label in labels for lbl, m in runs if lbl == label]
    board = cells(mine, labels)
    out: Path | None = args.out
    if out is None and len(args.results) == 1 and args.results[0].is_dir():
        out = args.results[0]
    if out is not None:
        text = write_board(out, board, mine)
        print(text)
        print(f"leaderboard: {_written(out)}")
    else:
        print(leaderboard_markdown(board))
    return mine
