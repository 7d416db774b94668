"""``quadtrack bench``: suites of scenarios, N trials each, in worker processes or on Ray (``--address``).

Each finished run is appended to ``OUT/results.jsonl`` at once (one metrics object per line, the contract
of ``quadtrack run --metrics``), so a stopped bench keeps everything it finished. At the end come
``summary.md`` (also printed), the figures, and the ``--check`` gate against a baseline of thresholds. With
``--compare FILE.yaml`` the suites run once per algorithm combination of the file (``quadtrack.tools.compare``),
each into its own ``OUT/LABEL/``, and a leaderboard compares them.
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import sys
import time
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

from quadtrack.errors import ConfigError
from quadtrack.loop.metrics import write_atomic
from quadtrack.paths import suite_files, unwritable
from quadtrack.scenario import load_scenario, read_text
from quadtrack.tools.figures import ErrorCurves, Figure, draw
from quadtrack.tools.report import Collected, consistency, load_model, lookup, summary_markdown
from quadtrack.tools.runner import (
    Executor,
    Job,
    JobResult,
    LocalPool,
    RayExecutor,
    StopFlag,
    close_results,
    open_results,
    parallel_map,
    ray_address,
    run_all,
    write_line,
)

__all__ = [
    "VARIANTS",
    "Baseline",
    "Bound",
    "check",
    "consistency",
    "gate",
    "judge_results",
    "plan",
    "prepare_out",
    "run_bench",
]

DEFAULT_TRIALS = 5
DEFAULT_OUT = Path("bench")

# Estimator/predictor variants compared by ``--variants`` (the default configuration is the plain run).
VARIANTS: dict[str, list[str]] = {
    "paper+polynomial": ["estimator.kind=paper", "predictor.kind=polynomial"],
    "paper-known+polynomial": ["estimator.kind=paper", "estimator.inputs=known", "predictor.kind=polynomial"],
    "paper-known+model": ["estimator.kind=paper", "estimator.inputs=known", "predictor.kind=model"],
    "paper+model": ["estimator.kind=paper", "predictor.kind=model"],
    "ctra+model": ["estimator.kind=ctra", "predictor.kind=model"],
    "imm-cv-ct+model": ["estimator.kind=imm", "estimator.imm_modes=[cv, ct]"],
    "imm+polynomial": ["estimator.kind=imm", "predictor.kind=polynomial"],
}


def plan(args: argparse.Namespace, combination: Sequence[str] = (), out: Path | None = None) -> list[Job]:
    """Validate every scenario first (a bad file stops the bench before anything runs). ``combination``: overrides
    after ``--set`` (a compare's combination), ``out`` where its recordings go (default ``args.out``)."""
    jobs: list[Job] = []
    variants: list[tuple[str, list[str]]] = [("", [])]
    if args.variants:
        variants += [(f"[{name}]", extra) for name, extra in VARIANTS.items()]
    out = args.out if out is None else out
    seen: dict[str, Path] = {}
    for path in suite_files(args.suites):
        text = read_text(path)  # carried by each job: a Ray node needs no copy of the file
        for suffix, extra in variants:
            overrides = tuple([*args.overrides, *combination, *extra])
            scenario = load_scenario(path, list(overrides), text=text)
            label = scenario.label + suffix
            if label in seen and seen[label] != path:
                # results are grouped by name: two files of one name would mix their trials
                raise ConfigError(
                    f"scenario name {scenario.label!r} is also used by {seen[label]}", source=str(path), field="name"
                )
            seen[label] = path
            for trial in range(args.trials):
                seed = scenario.seed + trial
                # absolute: a Ray worker's working directory is not this one
                rrd = str((out / "rrd" / f"{safe_name(label)}-seed{seed}.rrd").absolute()) if args.rrd else None
                jobs.append(Job(str(path), overrides, seed, trial, label, rrd, text=text))
    return jobs


def safe_name(label: str) -> str:
    """A label as a file name: other characters than letters, digits and ``-_.+`` become ``_``."""
    return "".join(c if c.isalnum() or c in "-_.+" else "_" for c in label)


MARKER = ".quadtrack-bench"  # in an --out directory: a bench wrote it, so a later bench may clear what it owns


def owned(out: Path) -> list[Path]:
    """The files and folders a bench writes into ``out``: a compare's too (its leaderboard and the combination
    directories it lists in its marker, those a bench wrote)."""
    from quadtrack.tools.leaderboard import COMPARE_MARKER, FIGURE, compare_labels

    patterns = ["results.jsonl", "summary.md", "fig2_top_view_*.png", "fig3_tracking_error.png", "rrd", MARKER]
    patterns += ["leaderboard.md", "leaderboard.csv", FIGURE, COMPARE_MARKER]
    combos = [out / label for label in compare_labels(out) if (out / label / MARKER).is_file()]
    return sorted({p for pattern in patterns for p in out.glob(pattern)} | set(combos))


def prepare_out(out: Path, force: bool) -> None:
    """Make ``out`` ready for a bench: clear a previous bench's outputs (its figures would otherwise sit beside
    the new ones); refuse a directory that no bench wrote and that holds anything but other benches' directories
    (``bench/paper`` of another combination in ``bench/``), unless ``force``."""
    if out.exists() and not out.is_dir():
        raise ConfigError("is not a directory", source=str(out))
    why = unwritable(out)
    if why is not None:
        raise ConfigError(f"cannot write the bench's outputs here ({why})", source=str(out))
    if out.is_dir() and any(out.iterdir()):
        others = [p for p in out.iterdir() if not (p / MARKER).is_file()]  # not a bench's directory
        if others and not (out / MARKER).exists() and not force:
            raise ConfigError(
                "is not empty and no bench wrote it: choose another --out, or pass --force to write into it",
                source=str(out),
            )
        for p in owned(out):
            if p.is_dir():
                shutil.rmtree(p)
            else:
                p.unlink()
    out.mkdir(parents=True, exist_ok=True)
    (out / MARKER).write_text("quadtrack bench output: a later bench with this --out replaces what it wrote here\n")


def run_bench(args: argparse.Namespace) -> int:
    """The bench: plan, run (worker processes here, or Ray tasks with ``--address``), write the summary and
    figures, check the baseline. The exit code. With ``--results``, only the check (the leaderboard, the export)
    of an earlier bench; with ``--compare``, the leaderboard's bench."""
    if args.results is not None:
        return judge_results(args)
    if not args.suites:
        raise ConfigError(
            "give the suites to run (directories or files), or --results DIR with --check to judge an earlier bench",
            source="bench",
        )
    if args.require_all and args.check is None:
        raise ConfigError("needs --check BASELINE.yaml", source="--require-all")
    args.trials = DEFAULT_TRIALS if args.trials is None else args.trials
    args.out = default_out(args) if args.out is None else args.out
    if args.export is not None:
        from quadtrack.tools.leaderboard import check_export

        check_export(args.export)
    jobs = plan(args)
    baseline = load_baseline(args.check) if args.check is not None else None
    executor = start_executor(args)
    out: Path = args.out
    try:
        prepare_out(out, args.force)
    except BaseException:
        executor.close()
        raise
    results_path = out / "results.jsonl"
    collected: dict[str, Collected] = defaultdict(Collected)
    order = list(dict.fromkeys(j.label for j in jobs))
    stop = StopFlag()
    t0 = time.perf_counter()
    fd = open_results(results_path, resume=False)

    from quadtrack.tools.leaderboard import with_suite

    def record(result: JobResult) -> str:
        write_line(fd, with_suite(result))  # the line with its suite: the folder its scenario was read from
        collected[result.metrics["scenario"]].add(result)
        return f"{result.metrics['scenario']} seed {result.metrics['seed']}: {result.status}"

    try:
        run_all(executor, jobs, stop, record)
    finally:
        close_results(fd)
        executor.close()
    if stop.signum is not None:
        how = "stopped by SIGTERM" if stop.signum == signal.SIGTERM else "interrupted"
        print(
            f"\nquadtrack: bench {how}; {sum(len(c.metrics) for c in collected.values())} finished runs kept in "
            f"{results_path}",
            file=sys.stderr,
        )
    wall = time.perf_counter() - t0
    text = summary_markdown(order, collected, wall, executor.workers, stop.signum is not None)
    write_atomic(out / "summary.md", text)
    print(text)
    # a stopped bench ends now: its summary, not its figures (drawing takes seconds on a loaded machine)
    drawn = stop.signum is None and not args.no_figures
    figures = write_figures(order, collected, out, min(executor.workers, os.cpu_count() or 1)) if drawn else []
    for f in figures:
        print(f"figure: {f}")
    if stop.signum is not None:
        return 130 if stop.signum == signal.SIGINT else 1
    errors = [m for c in collected.values() for m in c.metrics if m["status"] == "error"]
    for m in errors:
        print(f"RUN FAILED: {m['scenario']} seed {m['seed']}: {m['reason']}", file=sys.stderr)
    code = 1 if errors else 0  # a crash inside a run is a bug; a diverged run is a benchmark result
    if args.export is not None or baseline is not None:
        from quadtrack.tools.leaderboard import export_runs, grouped, run_label

        labelled = [(run_label(m), m) for name in order if name in collected for m in collected[name].metrics]
        if args.export is not None:
            export_runs(args.export, labelled)
        if baseline is not None:
            code = max(code, gate(baseline, grouped(labelled), args.check, args.require_all))
    return code


def default_out(args: argparse.Namespace) -> Path:
    """A bench's output directory without ``--out``: ``bench/`` for quadtrack's default parts, ``bench/LABEL`` for
    another algorithm combination (the first scenario's, with the ``--set`` overrides), so that two algorithms'
    benches never overwrite each other's files."""
    first = suite_files(args.suites)[0]
    scenario = load_scenario(first, list(args.overrides))
    label = scenario.algorithm() if callable(getattr(scenario, "algorithm", None)) else "default"
    return DEFAULT_OUT if label == "default" else DEFAULT_OUT / safe_name(label)


def start_executor(args: argparse.Namespace) -> Executor:
    """Ray (``--address``, ``RAY_ADDRESS``) or local worker processes, found and started before any output:
    without Ray, or without a cluster, nothing is touched."""
    address = ray_address(args.address)
    if address is not None:
        return RayExecutor.start(
            address, args.jobs, what="quadtrack bench --address", run_timeout_s=getattr(args, "run_timeout", None)
        )
    return LocalPool(args.jobs or os.cpu_count() or 1, run_timeout_s=getattr(args, "run_timeout", None))


def sections(
    baseline: Baseline, labels: Sequence[str], compare: bool
) -> dict[str, tuple[str, dict[str, dict[str, Bound]]] | None]:
    """The thresholds each combination's runs are judged by (None: not judged), and where in the baseline they
    are: its own ``combinations.LABEL``; else ``scenarios`` for ``default``, and in a plain bench for the runs of
    its one other label (a bench with ``--set`` overrides, judged as before there were labels)."""
    rest = [label for label in labels if label not in baseline.combinations]
    found: dict[str, tuple[str, dict[str, dict[str, Bound]]] | None] = {}
    for label in labels:
        if label in baseline.combinations:
            found[label] = (f"combinations.{label}", baseline.combinations[label])
        elif label == "default" or (not compare and len(rest) == 1):
            found[label] = ("scenarios", baseline.scenarios)
        else:
            found[label] = None
    return found


def gate(
    baseline: Baseline,
    groups: dict[str, dict[str, Collected]],
    source: Path,
    require_all: bool,
    compare: bool = False,
) -> int:
    """Judge each combination's runs (``groups``: label, then scenario) against its thresholds (``sections``):
    each failure on a ``CHECK FAILED`` line (stderr), the entries that did not run counted on one line (failures
    with ``require_all``). A combination of a compare without thresholds is not judged (a failure with
    ``require_all``). 1 if anything failed."""
    found = sections(baseline, list(groups), compare)
    named = compare or len(groups) > 1 or any(s is not None and s[0] != "scenarios" for s in found.values())
    code = 0
    for label, collected in groups.items():
        section = found[label]
        if section is None:
            missing = f"{source} has no thresholds for it (combinations.{label})"
            if require_all:
                print(f"CHECK FAILED: {label}: {missing}", file=sys.stderr)
                code = 1
            else:
                print(f"check: {label}: {missing}, not judged")
            continue
        where, bounds = section
        ran = list(collected)
        prefix = f"{label}: " if named else ""
        of = f"{source}" if where == "scenarios" else f"{source} {where}"
        failures = check_bounds(bounds, collected, of, ran=None if require_all else ran)
        for line in failures:
            print(f"CHECK FAILED: {prefix}{line}", file=sys.stderr)
        judged = [name for name in bounds if name in ran]
        if not judged and not require_all:
            print(f"CHECK FAILED: {prefix}none of the {len(bounds)} scenarios {of} lists ran", file=sys.stderr)
            code = 1
            continue
        skipped = 0 if require_all else len(bounds) - len(judged)
        not_run = f"; {skipped} of its {len(bounds)} entries did not run, not judged" if skipped else ""
        if failures:
            print(f"check: {prefix}{_count(len(judged), 'scenario')} judged against {of}{not_run}", file=sys.stderr)
            code = 1
            continue
        print(f"check: {prefix}every scenario that ran meets {of} ({len(judged)} judged{not_run})")
    return code


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" + ("" if n == 1 else "s")


def judge_results(args: argparse.Namespace) -> int:
    """``bench --results DIR|FILE...``, nothing run: the gate (``--check``) over earlier runs, the leaderboard of a
    compare file's combinations (``--compare``), the runs as CSV or Parquet (``--export``). The runs judged are
    those the files hold, each by its combination's thresholds."""
    from quadtrack.tools.leaderboard import check_export, export_runs, grouped, read_runs, tabulate_results

    if args.check is None and args.compare is None and args.export is None:
        raise ConfigError(
            "runs nothing: give --check BASELINE.yaml (judge), --compare FILE.yaml (the leaderboard) or "
            "--export FILE.csv|.parquet",
            source="--results",
        )
    given = [
        flag
        for flag, value in (
            ("suites", args.suites),
            ("--trials", args.trials),
            ("--jobs", args.jobs),
            ("--out", args.out if args.compare is None else None),
            ("--rrd", args.rrd),
            ("--no-figures", args.no_figures),
            ("--force", args.force),
            ("--variants", args.variants),
            ("--set", args.overrides),
            ("--address", args.address),
            ("--run-timeout", getattr(args, "run_timeout", None)),
        )
        if value
    ]
    if given:
        raise ConfigError(f"runs nothing, so it takes no {', '.join(given)}", source="--results")
    if args.require_all and args.check is None:
        raise ConfigError("needs --check BASELINE.yaml", source="--require-all")
    baseline = load_baseline(args.check) if args.check is not None else None
    if args.export is not None:
        check_export(args.export, args.results)
    runs = read_runs(args.results)
    if args.compare is not None:
        runs = tabulate_results(args, runs)
    if args.export is not None:
        export_runs(args.export, runs)
    if baseline is None:
        return 0
    assert args.check is not None
    return gate(baseline, grouped(runs), args.check, args.require_all, compare=args.compare is not None)


def write_figures(
    order: list[str], collected: dict[str, Collected], out: Path, workers: int = 1, combination: str | None = None
) -> list[Path]:
    """Fig. 3 (error curves of every scenario) and each scenario's Fig. 2 (first and worst trial), drawn by
    ``workers`` local processes, each naming the algorithm combination (``combination``, else the runs' labels)."""
    import numpy as np

    from quadtrack.tools.leaderboard import combination_name

    name = combination if combination is not None else combination_name(collected)

    curves = []
    for label in order:
        c = collected.get(label)
        if c is None or not c.norms or c.t is None:
            continue
        k = min(len(n) for n in c.norms)
        curves.append(ErrorCurves(label, c.t[:k], np.array([n[:k] for n in c.norms]), name))
    figures: list[Figure] = []
    if curves:
        title = f"{name}: position tracking error over trials (mean ± 1 std)"
        figures.append(Figure(out / "fig3_tracking_error.png", title, curves=tuple(curves)))
    for label in order:
        c = collected.get(label)
        if c is None or c.top is None:
            continue
        figures.append(Figure(out / f"fig2_top_view_{safe_name(label)}.png", f"{name}, first trial", top=c.top))
        if c.worst is not None and c.worst.top.seed != c.top.seed:
            title = f"{name}, worst trial: steady RMSE {100 * c.worst.rmse:.1f} cm"
            figures.append(Figure(out / f"fig2_top_view_{safe_name(label)}_worst.png", title, top=c.worst.top))
    return parallel_map(draw, figures, workers if sys.platform != "darwin" else 1)


# -- the regression gate -------------------------------------------------------------------------------------
class Bound(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    max: float | None = None
    min: float | None = None


Bounds = dict[Annotated[str, Field(min_length=1)], dict[str, Bound]]  # scenario name: dotted metric: bound


class Baseline(BaseModel):
    """``scenarios: {name: {dotted.metric: {max: x} | {min: y}}}``, the default combination's (and a plain
    bench's) thresholds; ``combinations: {label: {name: {...}}}``, those of the combination of that label. Every
    trial must meet every bound and end ok."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    scenarios: Bounds = Field(default_factory=dict)
    combinations: dict[Annotated[str, Field(min_length=1)], Bounds] = Field(default_factory=dict)


def load_baseline(path: Path) -> Baseline:
    baseline = load_model(path, Baseline, "baseline")
    every = [("scenarios", baseline.scenarios)]
    every += [(f"combinations.{label}", bounds) for label, bounds in baseline.combinations.items()]
    for where, section in every:
        for name, bounds in section.items():
            for metric, bound in bounds.items():
                if bound.max is None and bound.min is None:
                    raise ConfigError("a bound needs max or min", source=str(path), field=f"{where}.{name}.{metric}")
    return baseline


def check(baseline: Baseline, collected: dict[str, Collected], source: str, ran: list[str] | None = None) -> list[str]:
    """``check_bounds`` of the baseline's ``scenarios`` (the default combination's)."""
    return check_bounds(baseline.scenarios, collected, source, ran)


def check_bounds(
    section: Bounds, collected: dict[str, Collected], source: str, ran: list[str] | None = None
) -> list[str]:
    """Every bound missed, one line each. With ``ran``, only the section's scenarios among those are judged (a
    scenario of ``ran`` without runs still fails); without it every scenario the section lists must have run."""
    failures = []
    for name, bounds in section.items():
        if ran is not None and name not in ran:
            continue
        c = collected.get(name)
        if c is None or not c.metrics:
            failures.append(f"{name}: no runs (listed in {source})")
            continue
        for m in c.metrics:
            if m["status"] != "ok":
                failures.append(f"{name} seed {m['seed']}: status {m['status']} ({m['reason']})")
        for metric, bound in bounds.items():
            values = [lookup(m, metric) for m in c.metrics]
            if any(v is None for v in values):
                failures.append(f"{name}: {metric} is missing or null in some trial")
                continue
            worst_hi, worst_lo = max(values), min(values)
            if bound.max is not None and worst_hi > bound.max:
                failures.append(f"{name}: {metric} = {worst_hi:.4g} > max {bound.max:g}")
            if bound.min is not None and worst_lo < bound.min:
                failures.append(f"{name}: {metric} = {worst_lo:.4g} < min {bound.min:g}")
    return failures
