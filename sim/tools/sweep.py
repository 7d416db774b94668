"""``quadtrack sweep SPEC.yaml``: a grid or random search over scenario settings, run on Ray.

A SPEC (YAML, validated like scenarios) names scenario files, a number of trials and the settings to vary
(dotted scenario keys): every combination of listed values (``grid``) or N random samples (``random``). One
combination is a *cell*. Each cell runs every scenario for every trial as a ``quadtrack.tools.runner.Job``, one Ray task
per run (``quadtrack.tools.runner.RayExecutor``) that carries the scenario's text and its overrides (no shared
filesystem needed). A cell the scenario schema refuses on a scenario is recorded as skipped, once, with the reason.

``OUT/results.jsonl`` gets one complete line per finished run as it finishes (the metrics contract plus
``params`` and ``cell``); ``--resume`` skips the runs it already holds. At the end come ``summary.md`` (cells
ranked by steady RMSE), a heat map of a two-key grid and a Pareto plot of steady RMSE against solver time.

Ray is an optional extra, imported only when a sweep has runs to do. A local Ray listens on 127.0.0.1 only, keeps
token authentication on (a fresh token per sweep) and opens no dashboard; ``--address`` (or ``RAY_ADDRESS``)
joins a running cluster instead.
"""

from __future__ import annotations

import argparse
import itertools
import math
import random
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

from pydantic import Field, JsonValue, model_validator

from quadtrack.errors import ConfigError
from quadtrack.paths import unwritable
from quadtrack.section import Finite, Positive, Section
from quadtrack.tools.report import Stat, TableColumn, load_model, lookup, not_ok, stat, table
from quadtrack.tools.runner import (
    Job,
    JobResult,
    RayExecutor,
    StopFlag,
    close_results,
    open_results,
    ray_address,
    read_results,
    run_all,
    write_line,
)

if TYPE_CHECKING:  # the scenario schema imports numpy, scipy and pydantic models: not for --help
    from quadtrack.scenario import Scenario

SIGNIFICANT_DIGITS = 6  # random samples are rounded to this, so cell ids stay readable


DottedKey = Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z0-9_]+)*$")]
Values = Annotated[list[JsonValue], Field(min_length=1)]


# -- the SPEC --------------------------------------------------------------------------------------------------
class Distribution(Section):
    """One parameter of a random search: exactly one of ``uniform: [low, high]``, ``log_uniform: [low, high]``
    (low > 0) or ``choice: [values]``."""

    uniform: tuple[Finite, Finite] | None = None
    log_uniform: tuple[Positive, Positive] | None = None
    choice: Values | None = None

    @model_validator(mode="after")
    def _one(self) -> Distribution:
        given = [name for name in ("uniform", "log_uniform", "choice") if getattr(self, name) is not None]
        if len(given) != 1:
            raise ValueError("give exactly one of uniform, log_uniform, choice")
        bounds = self.uniform or self.log_uniform
        if bounds is not None and not bounds[0] < bounds[1]:
            raise ValueError(f"{given[0]} needs [low, high] with low < high, got {list(bounds)}")
        return self

    def sample(self, rng: random.Random) -> JsonValue:
        """One value drawn with ``rng``; numbers rounded to ``SIGNIFICANT_DIGITS``."""
        if self.choice is not None:
            return self.choice[rng.randrange(len(self.choice))]
        if self.uniform is not None:
            low, high = self.uniform
            value = low + (high - low) * rng.random()
        else:
            assert self.log_uniform is not None
            low, high = (math.log(b) for b in self.log_uniform)
            value = math.exp(low + (high - low) * rng.random())
        return float(f"{value:.{SIGNIFICANT_DIGITS}g}")


class RandomSearch(Section):
    """``samples`` cells, each drawing every parameter from its distribution (seeded: a rerun draws the same)."""

    samples: Annotated[int, Field(ge=1, le=100_000, strict=True)]
    seed: Annotated[int, Field(ge=0, strict=True)] = 0
    params: Annotated[dict[DottedKey, Distribution], Field(min_length=1)]


class SweepSpec(Section):
    """A sweep: scenario files or directories (relative to the working directory, as for ``bench``), the trials
    of each (seeds seed..seed+trials-1) and either a ``grid`` of values per dotted key or a ``random`` search."""

    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.+-]*$", max_length=100)]
    scenarios: Annotated[list[Annotated[str, Field(min_length=1)]], Field(min_length=1)]
    trials: Annotated[int, Field(ge=1, le=1000, strict=True)] = 1
    grid: Annotated[dict[DottedKey, Values], Field(min_length=1)] | None = None
    random: RandomSearch | None = None

    @model_validator(mode="after")
    def _one_search(self) -> SweepSpec:
        if (self.grid is None) == (self.random is None):
            raise ValueError("give either grid or random")
        for key, values in (self.grid or {}).items():
            texts = [yaml_text(v) for v in values]
            if len(set(texts)) < len(texts):
                raise ValueError(f"grid.{key} lists a value twice")
        return self

    @property
    def keys(self) -> list[str]:
        """The dotted keys it varies, in the SPEC's order."""
        return list(self.grid) if self.grid is not None else list(self.random.params if self.random else {})


def load_spec(path: Path) -> SweepSpec:
    """Read and validate a SPEC; its first problem becomes a one-line ``ConfigError`` naming the dotted field."""
    return load_model(path, SweepSpec, "sweep SPEC")


def yaml_text(value: Any) -> str:
    """``value`` as the YAML text of a ``--set`` override (parsed back to the same value)."""
    import yaml

    text: str = yaml.safe_dump(value, default_flow_style=True, width=1_000_000)
    return text.removesuffix("\n").removesuffix("\n...")


# -- cells and the plan ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SweepCell:
    """One combination of values: ``(dotted key, value)`` pairs in the SPEC's order."""

    params: tuple[tuple[str, JsonValue], ...]

    @property
    def id(self) -> str:
        """A stable string id, e.g. ``mpc.horizon=20,mpc.control_horizon=5``."""
        return ",".join(f"{key}={yaml_text(value)}" for key, value in self.params)

    def as_dict(self) -> dict[str, JsonValue]:
        return dict(self.params)


def cells(spec: SweepSpec) -> list[SweepCell]:
    """Every combination of a grid, or the random search's samples (a repeated draw counts once)."""
    if spec.grid is not None:
        keys = list(spec.grid)
        return [SweepCell(tuple(zip(keys, combo, strict=True))) for combo in itertools.product(*spec.grid.values())]
    assert spec.random is not None
    rng = random.Random(spec.random.seed)
    drawn = [
        SweepCell(tuple((key, dist.sample(rng)) for key, dist in spec.random.params.items()))
        for _ in range(spec.random.samples)
    ]
    return list({c.id: c for c in drawn}.values())


@dataclass(frozen=True)
class Source:
    """A scenario file as the tasks carry it: its name, its text, the parsed data and the validated scenario."""

    path: str
    text: str
    data: dict[str, Any]
    base: Scenario


@dataclass(frozen=True)
class Entry:
    """One cell on one scenario: its runs, or why the scenario schema refused the cell there."""

    cell: SweepCell
    label: str
    jobs: tuple[Job, ...]
    skipped: str | None = None


def read_sources(spec: SweepSpec, spec_path: str) -> list[Source]:
    """Every scenario the SPEC names, read and validated; two files of one scenario name are refused."""
    from quadtrack.paths import suite_files
    from quadtrack.scenario import load_scenario, parse_yaml, read_text

    sources: list[Source] = []
    seen: dict[str, str] = {}
    try:
        files = suite_files([Path(s) for s in spec.scenarios])
    except ConfigError as exc:
        raise ConfigError(f"{exc.source}: {exc.detail}", source=spec_path, field="scenarios") from None
    for file in files:
        text = read_text(file)
        base = load_scenario(file, text=text)
        if base.label in seen and seen[base.label] != str(file):
            raise ConfigError(f"scenario name {base.label!r} is also used by {seen[base.label]}", source=str(file))
        seen[base.label] = str(file)
        sources.append(Source(str(file), text, parse_yaml(text, str(file)), base))
    return sources


@dataclass(frozen=True)
class Plan:
    """Every cell on every scenario, and the cell of the scenarios' own values (None unless they all agree)."""

    entries: list[Entry]
    current: SweepCell | None


def plan(spec: SweepSpec, spec_path: str) -> Plan:
    """Every cell on every scenario, validated before anything runs: a key the schema does not know is an error
    of the SPEC; a value (or combination) it refuses makes that cell skipped on that scenario."""
    sources = read_sources(spec, spec_path)
    entries = [_entry(cell, source, spec, spec_path) for cell in cells(spec) for source in sources]
    return Plan(entries, current_cell(sources, spec.keys))


def current_cell(sources: list[Source], keys: list[str]) -> SweepCell | None:
    """The values the scenarios fly without the sweep, as a cell, if every scenario has the same."""
    params = []
    for key in keys:
        values = [lookup(s.base.model_dump(mode="json"), key) for s in sources]
        if values[0] is None or len({yaml_text(v) for v in values}) > 1:
            return None
        params.append((key, values[0]))
    return SweepCell(tuple(params))


def _entry(cell: SweepCell, source: Source, spec: SweepSpec, spec_path: str) -> Entry:
    from quadtrack.scenario import load_scenario

    # a list item (mpc.position_weight.0) of a list the file does not write starts from the default (apply_overrides)
    overrides = [f"{key}={yaml_text(value)}" for key, value in cell.params]
    try:
        scenario = load_scenario(source.path, overrides, text=source.text)
    except ConfigError as exc:
        if exc.source == "--set" or exc.detail.startswith("unknown key"):
            key = _blamed_key(cell, exc.field)
            section = "grid" if spec.grid is not None else "random.params"
            raise ConfigError(
                f"{exc.detail} (at {exc.field} in {source.path})", source=spec_path, field=f"{section}.{key}"
            ) from None
        return Entry(cell, source.base.label, (), skipped=f"{exc.field}: {exc.detail}" if exc.field else exc.detail)
    jobs = tuple(
        Job(source.path, tuple(overrides), scenario.seed + trial, trial, scenario.label, None, text=source.text)
        for trial in range(spec.trials)
    )
    return Entry(cell, scenario.label, jobs)


def _blamed_key(cell: SweepCell, field: str | None) -> str:
    """The SPEC key a scenario error's field points into (the first key if none matches)."""
    keys = [k for k, _ in cell.params]
    for key in keys:
        if field is not None and (field == key or key.startswith(field + ".") or field.startswith(key + ".")):
            return key
    return keys[0]


# -- results.jsonl ---------------------------------------------------------------------------------------------
Key = tuple[str, str, int | None]


def line_key(line: dict[str, Any]) -> Key:
    """What identifies a result line: cell, scenario and seed (no seed for a skipped cell)."""
    return (line["cell"], line["scenario"], None if line["status"] == "skipped" else line["seed"])


def run_line(metrics: dict[str, Any], cell: SweepCell) -> dict[str, Any]:
    """A finished run's line: the metrics contract plus the cell's parameters and id."""
    return {**metrics, "params": cell.as_dict(), "cell": cell.id}


def skip_line(entry: Entry) -> dict[str, Any]:
    """A skipped cell's line on one scenario: the reason, no metrics."""
    from quadtrack.loop.metrics import SCHEMA_VERSION

    return {
        "schema_version": SCHEMA_VERSION,
        "scenario": entry.label,
        "status": "skipped",
        "reason": entry.skipped,
        "params": entry.cell.as_dict(),
        "cell": entry.cell.id,
    }


# -- summary and figures ---------------------------------------------------------------------------------------
RMSE = TableColumn("steady RMSE (cm)", "tracking.pos_rmse_steady_m", 100.0)
STEADY_MAX = TableColumn("steady max (cm)", "tracking.pos_err_max_steady_m", 100.0)
P99 = TableColumn("solver p99 (ms)", "solver.solve_ms_p99")
NOT_SOLVED = TableColumn("not solved", "solver.not_solved")
COLUMNS = (RMSE, STEADY_MAX, P99, NOT_SOLVED)


@dataclass(frozen=True)
class CellStats:
    """A cell over all its scenarios and trials: run counts, the mean ± std of each of ``COLUMNS`` (scaled) and
    of steady RMSE per scenario, and the scenarios that skipped it."""

    cell: SweepCell
    planned: int
    runs: int
    ok: int
    rmse: Stat | None
    steady_max: Stat | None
    p99: Stat | None
    not_solved: Stat | None
    per_scenario: dict[str, Stat | None]
    skipped: tuple[tuple[str, str], ...]

    @property
    def columns(self) -> tuple[Stat | None, ...]:
        """The summary's columns, in the order of ``COLUMNS``."""
        return (self.rmse, self.steady_max, self.p99, self.not_solved)

    @property
    def rank_key(self) -> tuple[bool, float]:
        """Cells whose every planned run ended ok first, then by mean steady RMSE."""
        return (self.ok < self.planned or self.planned == 0, self.rmse.mean if self.rmse else math.inf)


def cell_stats(entries: list[Entry], lines: list[dict[str, Any]]) -> list[CellStats]:
    """Every cell of the plan with the result lines that belong to it, best first."""
    by_cell: dict[str, list[Entry]] = {}
    for e in entries:
        by_cell.setdefault(e.cell.id, []).append(e)
    runs: dict[str, list[dict[str, Any]]] = {}
    for line in lines:
        if line["status"] != "skipped":
            runs.setdefault(line["cell"], []).append(line)
    result = []
    for cell_id, es in by_cell.items():
        ms = runs.get(cell_id, [])
        result.append(
            CellStats(
                cell=es[0].cell,
                planned=sum(len(e.jobs) for e in es),
                runs=len(ms),
                ok=sum(m["status"] == "ok" for m in ms),
                rmse=stat(RMSE.values(ms)),
                steady_max=stat(STEADY_MAX.values(ms)),
                p99=stat(P99.values(ms)),
                not_solved=stat(NOT_SOLVED.values(ms)),
                per_scenario={
                    e.label: stat(RMSE.values(m for m in ms if m["scenario"] == e.label))
                    for e in es
                    if e.skipped is None
                },
                skipped=tuple((e.label, e.skipped) for e in es if e.skipped is not None),
            )
        )
    return sorted(result, key=lambda c: c.rank_key)


def summary_markdown(
    name: str, ranked: list[CellStats], labels: list[str], note: str, lines: list[dict], current: str | None
) -> str:
    """The sweep's report: cells best first (the scenarios' own values marked), steady RMSE per scenario,
    skipped cells and runs not ok."""
    head = ["rank", "cell", "runs", "ok", *(column.title for column in COLUMNS)]
    rows = [
        [
            str(rank),
            f"`{c.cell.id}`" + (" **current**" if c.cell.id == current else ""),
            f"{c.runs}/{c.planned}" if c.planned else "skipped",
            str(c.ok),
            *(s.text() if s else "n/a" for s in c.columns),
        ]
        for rank, c in enumerate(ranked, 1)
    ]
    out = [
        f"# quadtrack sweep: {name}",
        "",
        note,
        "",
        "Per cell, mean ± std over all its scenarios and trials; best first (every run ok, then lowest mean "
        "steady RMSE)." + (f" **current**: the scenarios' own values (`{current}`)." if current else ""),
        "",
        *table(head, rows),
    ]
    out += ["", "Steady RMSE per scenario (cm, mean ± std over trials):", ""]
    per_scenario = ([f"`{c.cell.id}`", *(_scenario_cell(c, label) for label in labels)] for c in ranked)
    out += table(["cell", *labels], per_scenario)
    skipped = [(c.cell.id, label, reason) for c in ranked for label, reason in c.skipped]
    if skipped:
        out += ["", "Skipped (the scenario schema refuses the cell):", ""]
        out += [f"- `{cid}` on {label}: {reason}" for cid, label, reason in skipped]
    out += not_ok(lines, lambda m: f"`{m['cell']}` ")
    return "\n".join(out) + "\n"


def _scenario_cell(c: CellStats, label: str) -> str:
    if label not in c.per_scenario:
        return "skipped"
    s = c.per_scenario[label]
    return s.text() if s is not None else "-"


def write_figures(spec: SweepSpec, ranked: list[CellStats], out: Path, current: str | None) -> list[Path]:
    """The heat map of mean steady RMSE (a two-key grid: skipped cells grey, the best framed red, the scenarios'
    own values dashed) and the Pareto plot of steady RMSE against solver p99, for the cells that have numbers."""
    from quadtrack.tools.figures import Axis, heatmap_figure, pareto_figure

    paths: list[Path] = []
    if spec.grid is not None and len(spec.grid) == 2 and any(c.rmse is not None for c in ranked):
        import numpy as np

        (kx, xs), (ky, ys) = spec.grid.items()
        by_id = {c.cell.id: c for c in ranked}
        grid = np.full((len(ys), len(xs)), np.nan)
        spot = None
        for i, j in itertools.product(range(len(ys)), range(len(xs))):
            cell_id = SweepCell(((kx, xs[j]), (ky, ys[i]))).id
            c = by_id.get(cell_id)
            if c is not None and c.rmse is not None:
                grid[i, j] = c.rmse.mean
            if cell_id == current:
                spot = (i, j)
        title = (
            f"{spec.name}: mean steady RMSE (cm) over scenarios and trials\n"
            "(red: best; dashed: the scenarios' own values)"
        )
        x, y = Axis(kx, tuple(yaml_text(v) for v in xs)), Axis(ky, tuple(yaml_text(v) for v in ys))
        paths.append(out / "heatmap.png")
        heatmap_figure(paths[-1], title, x, y, grid, spot)
    shown = [(c, c.p99, c.rmse) for c in ranked]
    drawn = [(c, (p99.mean, rmse.mean)) for c, p99, rmse in shown if p99 is not None and rmse is not None]
    if drawn:
        labels = [", ".join(f"{k.rsplit('.', 1)[-1]}={yaml_text(v)}" for k, v in c.cell.params) for c, _ in drawn]
        mine = next((i for i, (c, _) in enumerate(drawn) if c.cell.id == current), None)
        paths.append(out / "pareto.png")
        title = f"{spec.name}: tracking error against solver time"
        pareto_figure(paths[-1], title, [point for _, point in drawn], labels, mine)
    return paths


# -- the command -----------------------------------------------------------------------------------------------
@dataclass
class Tally:
    """What a sweep holds so far: every result line of the plan and their keys, and what this invocation ran."""

    lines: list[dict[str, Any]]
    keys: set[Key] = field(default_factory=set)
    busy_s: float = 0.0
    new_runs: int = 0

    def keep(self, fd: int, line: dict[str, Any]) -> None:
        """Write a line to ``results.jsonl`` and count it."""
        write_line(fd, line)
        self.lines.append(line)
        self.keys.add(line_key(line))


def timing_line(wall: float, tally: Tally, workers: int) -> str:
    """``wall 412 s; runs 395 s of worker time over 2 workers; overhead 4 %``: the overhead is the share of
    the workers' wall time (workers x wall) not spent inside runs (Ray's start, scheduling, writing, idling)."""
    if tally.new_runs == 0:
        return f"wall {wall:.1f} s; no runs to do"
    overhead = max(0.0, 1.0 - tally.busy_s / (workers * wall)) if wall > 0 else 0.0
    return (
        f"wall {wall:.1f} s; runs {tally.busy_s:.1f} s of worker time over {workers} workers; "
        f"overhead {100 * overhead:.0f} %"
    )


def planned_keys(entries: list[Entry]) -> set[Key]:
    """The keys of every line the plan produces: one per run, one per skipped cell x scenario."""
    return {(e.cell.id, e.label, j.seed) for e in entries for j in e.jobs} | {
        (e.cell.id, e.label, None) for e in entries if e.skipped is not None
    }


def run_sweep(args: argparse.Namespace) -> int:
    """The sweep: plan, run what is not done yet, write the summary and figures. The exit code."""
    t0 = time.perf_counter()
    spec = load_spec(args.spec)
    the_plan = plan(spec, str(args.spec))
    out: Path = args.out if args.out is not None else Path("bench") / "sweeps" / spec.name
    if out.exists() and not out.is_dir():
        raise ConfigError("is not a directory", source=str(out))
    why = unwritable(out)
    if why is not None:  # before Ray starts and anything runs
        raise ConfigError(f"cannot write the sweep's outputs here ({why})", source=str(out))
    results = out / "results.jsonl"
    planned = planned_keys(the_plan.entries)
    earlier = [m for m in read_results(results, line_key) if line_key(m) in planned] if args.resume else []
    tally = Tally(lines=list(earlier), keys={line_key(m) for m in earlier})
    entry_of = {j: e for e in the_plan.entries for j in e.jobs if (e.cell.id, e.label, j.seed) not in tally.keys}
    # Ray is found and started before any output: without it, or without a cluster, nothing is touched
    timeout = getattr(args, "run_timeout", None)
    executor = (
        RayExecutor.start(ray_address(args.address), args.jobs, traces=False, run_timeout_s=timeout)
        if entry_of
        else None
    )
    stop = StopFlag()
    fd = -1

    def record(result: JobResult) -> str:
        entry = entry_of[result.job]
        tally.keep(fd, run_line(result.metrics, entry.cell))
        tally.busy_s += result.seconds
        tally.new_runs += 1
        return f"{entry.cell.id} {result.job.label} seed {result.job.seed}: {result.status}"

    try:
        fd = open_results(results, args.resume)
        try:
            for e in the_plan.entries:
                if e.skipped is not None and (e.cell.id, e.label, None) not in tally.keys:
                    tally.keep(fd, skip_line(e))
            if executor is not None:
                _announce(spec, the_plan, len(entry_of), executor.where, done=len(earlier))
                run_all(executor, list(entry_of), stop, record)
        finally:
            close_results(fd)
    finally:
        if executor is not None:
            executor.close()
    workers = executor.workers if executor is not None else 1
    return _finish(spec, the_plan, tally, out, time.perf_counter() - t0, stop, workers)


def _announce(spec: SweepSpec, the_plan: Plan, work: int, where: str, done: int) -> None:
    skipped = sum(e.skipped is not None for e in the_plan.entries)
    n_cells = len({e.cell.id for e in the_plan.entries})
    print(
        f"sweep {spec.name}: {n_cells} cells x {len(the_plan.entries) // n_cells} scenarios ({skipped} cell x "
        f"scenario pairs skipped), {work} runs to do ({done} lines already there) on {where}",
        file=sys.stderr,
    )


def _finish(spec: SweepSpec, the_plan: Plan, tally: Tally, out: Path, wall: float, stop: StopFlag, workers: int) -> int:
    """Summary, figures and the timing line; the exit code (130 SIGINT, 1 SIGTERM or a failed run, else 0)."""
    from quadtrack.loop.metrics import write_atomic

    if stop.signum is not None:
        name = signal.Signals(stop.signum).name
        print(f"\nquadtrack: sweep stopped by {name}; {tally.new_runs} runs finished, kept in {out}", file=sys.stderr)
    current = the_plan.current.id if the_plan.current is not None else None
    ranked = cell_stats(the_plan.entries, tally.lines)
    figures = write_figures(spec, ranked, out, current)
    timing = timing_line(wall, tally, workers)
    labels = list(dict.fromkeys(e.label for e in the_plan.entries))
    runs = sum(len(e.jobs) for e in the_plan.entries)
    done = sum(m["status"] != "skipped" for m in tally.lines)
    note = f"{done}/{runs} runs of {len(ranked)} cells x {len(labels)} scenarios x {spec.trials} trials; {timing}"
    if stop.signum is not None:
        note += " (interrupted: partial)"
    text = summary_markdown(spec.name, ranked, labels, note, tally.lines, current)
    write_atomic(out / "summary.md", text)
    print(text)
    for f in figures:
        print(f"figure: {f}")
    print(timing)
    if stop.signum is not None:
        return 130 if stop.signum == signal.SIGINT else 1
    errors = [m for m in tally.lines if m["status"] == "error"]
    for m in errors:
        print(f"RUN FAILED: {m['cell']} {m['scenario']} seed {m['seed']}: {m['reason']}", file=sys.stderr)
    return 1 if errors else 0
