"""The leaderboard's bench (``quadtrack bench SUITES --compare FILE.yaml``): every combination of a file on every
scenario and trial, through one executor; each combination's results in its own folder, then the leaderboard and
the gate per combination."""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time
from collections import defaultdict
from pathlib import Path
from typing import TYPE_CHECKING, Any

from quadtrack.errors import ConfigError
from quadtrack.tools.leaderboard import (
    COMPARE_MARKER,
    LABEL_KEYS,
    _count,
    _written,
    attributed,
    cells,
    check_export,
    export_runs,
    label_key,
    load_compare,
    safe_stem,
    with_suite,
    write_board,
)
from quadtrack.tools.report import Collected, summary_markdown

if TYPE_CHECKING:
    from quadtrack.tools.runner import JobResult


# -- the compare ---------------------------------------------------------------------------------------------
def run_compare(args: argparse.Namespace) -> int:
    """``bench SUITES --compare FILE.yaml``: every combination on every scenario and trial, one executor for all
    of them; each combination's results, summary and figures in ``OUT/LABEL/``, the leaderboard in ``OUT``, and
    the gate per combination. The exit code."""
    from quadtrack.loop.metrics import write_atomic
    from quadtrack.tools.bench import (
        DEFAULT_OUT,
        DEFAULT_TRIALS,
        gate,
        load_baseline,
        plan,
        prepare_out,
        start_executor,
        write_figures,
    )
    from quadtrack.tools.runner import StopFlag, close_results, open_results, run_all, write_line

    source: Path = args.compare
    if args.variants:
        raise ConfigError(
            "compares the combinations of its file: put variants there, not --variants", source=str(source)
        )
    for item in args.overrides:
        if item.split("=", 1)[0].strip() in LABEL_KEYS:
            raise ConfigError("each combination's runs are labelled by its name: no --set label= here", source="--set")
    if not args.suites:
        raise ConfigError("give the suites to run, or --results DIR to tabulate an earlier compare", source="--compare")
    if args.require_all and args.check is None:
        raise ConfigError("needs --check BASELINE.yaml", source="--require-all")
    combos = load_compare(source)
    args.trials = DEFAULT_TRIALS if args.trials is None else args.trials
    out: Path = (DEFAULT_OUT / safe_stem(source)) if args.out is None else args.out
    args.out = out
    if args.export is not None:
        check_export(args.export)
    plan(args)  # the scenarios and --set as given: their own errors are theirs, not a combination's
    key = label_key()
    owner: dict[Any, int] = {}
    jobs = []
    for i, combo in enumerate(combos):
        extra = [*combo.overrides, *([f"{key}={combo.label}"] if key else [])]
        try:
            mine = plan(args, extra, out / combo.label)
        except ConfigError as exc:
            raise attributed(exc, source, combo) from None
        for job in mine:
            owner[job] = i
        jobs += mine
    baseline = load_baseline(args.check) if args.check is not None else None
    executor = start_executor(args)
    try:
        prepare_out(out, args.force)
        write_atomic(out / COMPARE_MARKER, "".join(f"{c.label}\n" for c in combos))
        for combo in combos:
            prepare_out(out / combo.label, args.force)
    except BaseException:
        executor.close()
        raise
    collected: list[dict[str, Collected]] = [defaultdict(Collected) for _ in combos]
    busy = [0.0 for _ in combos]  # each combination's own run time (its runs' seconds)
    order = list(dict.fromkeys(j.label for j in jobs))
    fds = [open_results(out / c.label / "results.jsonl", resume=False) for c in combos]
    stop = StopFlag()
    t0 = time.perf_counter()

    def record(result: JobResult) -> str:
        i = owner[result.job]
        write_line(fds[i], with_suite(result))
        collected[i][result.metrics["scenario"]].add(result)
        busy[i] += result.seconds
        return f"{combos[i].label}: {result.metrics['scenario']} seed {result.metrics['seed']}: {result.status}"

    try:
        run_all(executor, jobs, stop, record)
    finally:
        for fd in fds:
            close_results(fd)
        executor.close()
    wall = time.perf_counter() - t0
    interrupted = stop.signum is not None
    runs: list[tuple[str, dict[str, Any]]] = []
    for combo, theirs, own in zip(combos, collected, busy, strict=True):
        where = out / combo.label
        text = summary_markdown(order, theirs, wall, executor.workers, interrupted, own=own, combination=combo.label)
        write_atomic(where / "summary.md", text)
        workers = min(executor.workers, os.cpu_count() or 1)
        figures = [] if args.no_figures else write_figures(order, theirs, where, workers, combo.label)
        count = sum(len(c.metrics) for c in theirs.values())
        print(f"{combo.label}: {_count(count, 'run')}, {where / 'summary.md'}, {_count(len(figures), 'figure')}")
        runs += [(combo.label, m) for scenario in order if scenario in theirs for m in theirs[scenario].metrics]
    text = write_board(out, cells(runs, [c.label for c in combos]), () if args.no_figures else runs)  # (): no figure
    print(text)
    print(f"leaderboard: {_written(out)} ({len(runs)} runs in {wall:.1f} s)")
    if args.export is not None:
        export_runs(args.export, runs)
    if interrupted:
        how = "stopped by SIGTERM" if stop.signum == signal.SIGTERM else "interrupted"
        print(f"\nquadtrack: bench {how}; {len(runs)} finished runs kept in {out}/*/results.jsonl", file=sys.stderr)
        return 130 if stop.signum == signal.SIGINT else 1
    errors = [(label, m) for label, m in runs if m["status"] == "error"]
    for label, m in errors:
        print(f"RUN FAILED: {label}: {m['scenario']} seed {m['seed']}: {m['reason']}", file=sys.stderr)
    code = 1 if errors else 0
    if baseline is not None:
        groups = {c.label: dict(theirs) for c, theirs in zip(combos, collected, strict=True)}
        code = max(code, gate(baseline, groups, args.check, args.require_all, compare=True))
    return code
