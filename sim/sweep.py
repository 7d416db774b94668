"""``quadtrack sweep SPEC.yaml``: a grid or random search over scenario settings, run on Ray.

A SPEC (YAML, validated like scenarios) names scenario files, a number of trials and the settings to vary
(dotted scenario keys): every combination of listed values (``grid``) or N random samples (``random``). One
combination is a *cell*. Each cell runs every scenario for every trial through ``quadtrack.bench.run_job``, one
Ray task per run that carries the scenario's text and its overrides (no shared filesystem needed). A cell the
scenario schema refuses on a scenario is recorded as skipped, once, with the reason.

``OUT/results.jsonl`` gets one complete line per finished run as it finishes (the metrics contract plus
``params`` and ``cell``); ``--resume`` skips the runs it already holds. At the end come ``summary.md`` (cells
ranked by steady RMSE), a heat map of a two-key grid and a Pareto plot of steady RMSE against solver time.

Ray is an optional extra, imported only when a sweep has runs to do. A local Ray listens on 127.0.0.1 only, keeps
token authentication on (a fresh token per sweep) and opens no dashboard; ``--address`` (or ``RAY_ADDRESS``)
joins a running cluster instead.
"""

from __future__ import annotations

import argparse
import importlib.util
import itertools
import json
import math
import os
import random
import secrets
import shutil
import signal
import statistics
import sys
import tempfile
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

from pydantic import Field, JsonValue, ValidationError, model_validator

from quadtrack.errors import ConfigError
from quadtrack.section import Finite, Positive, Section

if TYPE_CHECKING:  # the bench and the scenario schema import numpy, scipy and pydantic models: not for --help
    from quadtrack.bench import Job
    from quadtrack.scenario import Scenario

INSTALL_HINT = "quadtrack sweep needs Ray, an optional extra: pip install -e '.[sweep]' (or pip install 'ray>=2.61,<3')"
THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")  # one run per CPU: no BLAS threads
OBJECT_STORE_BYTES = 256 * 2**20  # results are small dicts; Ray's default would claim 30 % of the free memory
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
    from quadtrack.scenario import read_yaml

    data = read_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(f"a sweep SPEC must be a mapping of keys, got {type(data).__name__}", source=str(path))
    bad = _nonfinite(data, ())
    if bad is not None:
        raise ConfigError("must be a finite number", source=str(path), field=bad)
    try:
        return SweepSpec.model_validate(data)
    except ValidationError as exc:
        errors = exc.errors()
        first = errors[0]
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        where = ".".join(str(p) for p in first["loc"]) or None
        raise ConfigError(_describe(first) + more, source=str(path), field=where) from None


def _describe(error: Any) -> str:
    kind = error["type"]
    if kind == "extra_forbidden":
        return "unknown key"
    if kind == "missing":
        return "required key is missing"
    if kind == "string_pattern_mismatch":
        return f"not a dotted key or name: {error.get('input')!r}"
    return str(error["msg"]).removeprefix("Value error, ")


def _nonfinite(data: Any, loc: tuple[str, ...]) -> str | None:
    """The dotted path of the first NaN or infinity in parsed YAML, or None."""
    if isinstance(data, float) and not math.isfinite(data):
        return ".".join(loc) or "(top level)"
    items: Iterable[tuple[Any, Any]] = ()
    if isinstance(data, dict):
        items = data.items()
    elif isinstance(data, list):
        items = enumerate(data)
    for key, value in items:
        found = _nonfinite(value, (*loc, str(key)))
        if found is not None:
            return found
    return None


def yaml_text(value: Any) -> str:
    """``value`` as the YAML text of a ``--set`` override (parsed back to the same value)."""
    import yaml

    text: str = yaml.safe_dump(value, default_flow_style=True, width=1_000_000)
    return text.removesuffix("\n").removesuffix("\n...")


# -- cells and the plan ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Cell:
    """One combination of values: ``(dotted key, value)`` pairs in the SPEC's order."""

    params: tuple[tuple[str, JsonValue], ...]

    @property
    def id(self) -> str:
        """A stable string id, e.g. ``mpc.horizon=20,mpc.control_horizon=5``."""
        return ",".join(f"{key}={yaml_text(value)}" for key, value in self.params)

    def as_dict(self) -> dict[str, JsonValue]:
        return dict(self.params)


def cells(spec: SweepSpec) -> list[Cell]:
    """Every combination of a grid, or the random search's samples (a repeated draw counts once)."""
    if spec.grid is not None:
        keys = list(spec.grid)
        return [Cell(tuple(zip(keys, combo, strict=True))) for combo in itertools.product(*spec.grid.values())]
    assert spec.random is not None
    rng = random.Random(spec.random.seed)
    drawn = [
        Cell(tuple((key, dist.sample(rng)) for key, dist in spec.random.params.items()))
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

    cell: Cell
    label: str
    jobs: tuple[Job, ...]
    skipped: str | None = None


def read_sources(spec: SweepSpec, spec_path: str) -> list[Source]:
    """Every scenario the SPEC names, read and validated; two files of one scenario name are refused."""
    from quadtrack.bench import suite_files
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
    current: Cell | None


def plan(spec: SweepSpec, spec_path: str) -> Plan:
    """Every cell on every scenario, validated before anything runs: a key the schema does not know is an error
    of the SPEC; a value (or combination) it refuses makes that cell skipped on that scenario."""
    sources = read_sources(spec, spec_path)
    entries = [_entry(cell, source, spec, spec_path) for cell in cells(spec) for source in sources]
    return Plan(entries, current_cell(sources, spec.keys))


def current_cell(sources: list[Source], keys: list[str]) -> Cell | None:
    """The values the scenarios fly without the sweep, as a cell, if every scenario has the same."""
    params = []
    for key in keys:
        values = [_lookup(s.base.model_dump(mode="json"), key.split(".")) for s in sources]
        if values[0] is None or len({yaml_text(v) for v in values}) > 1:
            return None
        params.append((key, values[0]))
    return Cell(tuple(params))


def _entry(cell: Cell, source: Source, spec: SweepSpec, spec_path: str) -> Entry:
    from quadtrack.bench import Job
    from quadtrack.scenario import load_scenario

    overrides = _list_fills(source, [k for k, _ in cell.params])
    overrides += [f"{key}={yaml_text(value)}" for key, value in cell.params]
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


def _blamed_key(cell: Cell, field: str | None) -> str:
    """The SPEC key a scenario error's field points into (the first key if none matches)."""
    keys = [k for k, _ in cell.params]
    for key in keys:
        if field is not None and (field == key or key.startswith(field + ".") or field.startswith(key + ".")):
            return key
    return keys[0]


def _list_fills(source: Source, keys: list[str]) -> list[str]:
    """Overrides that give, from the scenario's validated values, each list a key indexes into
    (``mpc.position_weight.0``) when the file itself does not list it (it takes the default)."""
    fills: dict[str, str] = {}
    full = source.base.model_dump(mode="json")
    for key in keys:
        parts = key.split(".")
        index = next((i for i, p in enumerate(parts) if i > 0 and p.isdigit()), None)
        if index is None:
            continue
        prefix = parts[:index]
        value = _lookup(full, prefix)
        if _lookup(source.data, prefix) is None and isinstance(value, list):
            fills[".".join(prefix)] = yaml_text(value)
    return [f"{k}={v}" for k, v in fills.items()]


def _lookup(node: Any, parts: list[str]) -> Any:
    for part in parts:
        if isinstance(node, dict):
            node = node.get(part)
        elif isinstance(node, list) and part.isdigit() and int(part) < len(node):
            node = node[int(part)]
        else:
            return None
    return node


# -- results.jsonl ---------------------------------------------------------------------------------------------
Key = tuple[str, str, int | None]


def line_key(line: dict[str, Any]) -> Key:
    """What identifies a result line: cell, scenario and seed (no seed for a skipped cell)."""
    return (line["cell"], line["scenario"], None if line["status"] == "skipped" else line["seed"])


def run_line(metrics: dict[str, Any], cell: Cell) -> dict[str, Any]:
    """A finished run's line: the metrics contract plus the cell's parameters and id."""
    return {**metrics, "params": cell.as_dict(), "cell": cell.id}


def skip_line(entry: Entry) -> dict[str, Any]:
    """A skipped cell's line on one scenario: the reason, no metrics."""
    from quadtrack.metrics import SCHEMA_VERSION

    return {
        "schema_version": SCHEMA_VERSION,
        "scenario": entry.label,
        "status": "skipped",
        "reason": entry.skipped,
        "params": entry.cell.as_dict(),
        "cell": entry.cell.id,
    }


def read_results(path: Path) -> list[dict[str, Any]]:
    """The complete result lines of an earlier sweep (a line cut short by a crash is not one)."""
    if not path.is_file():
        return []
    lines = []
    for raw in path.read_bytes().split(b"\n")[:-1]:
        try:
            line = json.loads(raw)
            line_key(line)
        except (ValueError, KeyError, TypeError):
            continue
        lines.append(line)
    return lines


def open_results(path: Path, resume: bool) -> int:
    """``results.jsonl`` opened for appending (``resume``: after its last complete line; else emptied)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if resume and path.is_file():
        data = path.read_bytes()
        os.truncate(path, data.rfind(b"\n") + 1)  # drop a half line left by a crash
        return os.open(path, os.O_WRONLY | os.O_APPEND)
    return os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_APPEND, 0o666)


def write_line(fd: int, line: dict[str, Any]) -> None:
    os.write(fd, (json.dumps(line) + "\n").encode())  # one complete line per write


# -- Ray -------------------------------------------------------------------------------------------------------
def run_task(job: Job) -> tuple[dict[str, Any], float]:
    """Ray task: one run's metrics and the seconds the run took (the worker's one-time imports not counted)."""
    import quadtrack.factory  # noqa: F401  (MuJoCo and the rest, once per worker)
    from quadtrack.bench import run_job, single_threaded_math

    single_threaded_math()
    t0 = time.perf_counter()
    metrics: dict[str, Any] = run_job(job)["metrics"]
    return metrics, time.perf_counter() - t0


@dataclass(frozen=True)
class RaySession:
    """A connected Ray: the module, how many runs go at once, where it runs, and a local Ray's temp dir."""

    ray: Any
    workers: int
    in_flight: int
    where: str
    temp_dir: Path | None


def import_ray(address: str | None) -> Any:
    """Ray, imported with the environment its start needs: a local Ray (``address`` None) binds 127.0.0.1 only and
    gets a fresh auth token; joining a cluster takes the environment as it is (its token, and
    ``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0`` for a cluster that listens on loopback only). A one-line error if
    Ray is not installed."""
    if importlib.util.find_spec("ray") is None:
        raise ConfigError(INSTALL_HINT)
    if address is None:
        os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"  # node IP 127.0.0.1: every server binds loopback
        os.environ["RAY_AUTH_MODE"] = "token"
        os.environ["RAY_AUTH_TOKEN"] = secrets.token_hex(32)  # a fresh one per sweep; nothing written to ~/.ray
        os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    for var in THREAD_VARS:
        os.environ.setdefault(var, "1")
    try:
        import ray
    except ImportError as exc:
        raise ConfigError(f"{INSTALL_HINT} ({exc})") from None
    return ray


def start_ray(ray: Any, address: str | None, jobs: int | None) -> RaySession:
    """A local Ray with ``jobs`` CPUs (default: all), or the cluster at ``address`` (at most ``jobs`` at once)."""
    if address is None:
        workers = jobs or os.cpu_count() or 1
        base = Path(tempfile.gettempdir())
        temp_dir = Path(tempfile.mkdtemp(prefix="qtray-", dir=base if len(str(base)) <= 40 else "/tmp"))
        try:
            ray.init(
                address="local",
                num_cpus=workers,
                include_dashboard=False,
                log_to_driver=False,
                logging_level="warning",
                object_store_memory=OBJECT_STORE_BYTES,
                _temp_dir=str(temp_dir),
            )
        except BaseException as exc:  # Ctrl-C during the start too: no temp dir left behind
            shutil.rmtree(temp_dir, ignore_errors=True)
            if not isinstance(exc, Exception):
                raise
            raise ConfigError(f"cannot start a local Ray: {_first_line(exc)}") from None
        return RaySession(ray, workers, 2 * workers, f"a local Ray on 127.0.0.1 ({workers} CPUs)", temp_dir)
    try:
        ray.init(
            address=address,
            log_to_driver=False,
            logging_level="warning",
            runtime_env={"env_vars": {var: "1" for var in THREAD_VARS}},
        )
    except Exception as exc:
        raise ConfigError(f"cannot join the Ray cluster: {_first_line(exc)}", source=f"--address {address}") from None
    cpus = max(1, int(ray.cluster_resources().get("CPU", 1)))
    workers = min(cpus, jobs) if jobs else cpus
    return RaySession(ray, workers, workers if jobs else 2 * workers, f"the Ray cluster at {address}", None)


def _first_line(exc: BaseException) -> str:
    lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
    return f"{type(exc).__name__}: {lines[0] if lines else ''}".rstrip(": ")


class StopFlag:
    """A signal handler that records the first SIGINT or SIGTERM; the sweep loop stops when it is set."""

    def __init__(self) -> None:
        self.signum: int | None = None

    def __call__(self, signum: int, _frame: Any) -> None:
        if self.signum is None:
            self.signum = signum

    def install(self) -> dict[int, Any]:
        """Handle both signals (after ``ray.init``, which replaces SIGTERM's handler); the previous handlers."""
        return {s: signal.signal(s, self) for s in (signal.SIGINT, signal.SIGTERM)}


Record = Callable[["Entry", "Job", dict[str, Any], float, bool], None]


def execute(session: RaySession, work: list[tuple[Entry, Job]], record: Record, stop: StopFlag) -> None:
    """Run the work on Ray, ``session.in_flight`` tasks at a time, recording each as it finishes; on a stop, keep
    what already finished and cancel the rest (forced: a run inside MuJoCo would not see a soft cancel)."""
    ray = session.ray
    remote = ray.remote(num_cpus=1, max_retries=1)(run_task)
    queue: Iterator[tuple[Entry, Job]] = iter(work)
    pending: dict[Any, tuple[Entry, Job]] = {}

    def fill() -> None:
        while stop.signum is None and len(pending) < session.in_flight and (item := next(queue, None)) is not None:
            pending[remote.remote(item[1])] = item

    fill()
    while pending and stop.signum is None:
        done, _ = ray.wait(list(pending), num_returns=1, timeout=0.5)
        for ref in done:
            _collect(ray, ref, pending.pop(ref), record)
        fill()
    if pending:
        done, rest = ray.wait(list(pending), num_returns=len(pending), timeout=0)
        for ref in done:
            _collect(ray, ref, pending.pop(ref), record)
        for ref in rest:
            ray.cancel(ref, force=True)


def _collect(ray: Any, ref: Any, item: tuple[Entry, Job], record: Record) -> None:
    from quadtrack.metrics import Metrics

    entry, job = item
    try:
        metrics, seconds = ray.get(ref)
    except ray.exceptions.RayError as exc:  # the worker died (a crash, out of memory): an error, and go on
        failed = Metrics.failed(job.label, job.seed, _first_line(exc), 0.0)
        record(entry, job, failed.to_dict(), 0.0, True)
        return
    record(entry, job, metrics, seconds, False)


# -- summary and figures ---------------------------------------------------------------------------------------
CELL_METRICS = (
    ("steady RMSE (cm)", "tracking.pos_rmse_steady_m", 100.0),
    ("steady max (cm)", "tracking.pos_err_max_steady_m", 100.0),
    ("solver p99 (ms)", "solver.solve_ms_p99", 1.0),
    ("not solved", "solver.not_solved", 1.0),
)


@dataclass(frozen=True)
class Stat:
    mean: float
    std: float

    def text(self) -> str:
        return f"{self.mean:.2f} ± {self.std:.2f}"


def stat(values: Iterable[Any]) -> Stat | None:
    """Mean and (population) standard deviation of the finite numbers among ``values``."""
    nums = [float(v) for v in values if isinstance(v, int | float) and math.isfinite(v)]
    return Stat(statistics.fmean(nums), statistics.pstdev(nums)) if nums else None


def _get(line: dict[str, Any], dotted: str) -> Any:
    node: Any = line
    for part in dotted.split("."):
        if not isinstance(node, dict):
            return None
        node = node.get(part)
    return node


@dataclass(frozen=True)
class CellStats:
    """A cell over all its scenarios and trials: run counts, ``CELL_METRICS`` (scaled) and skipped scenarios."""

    cell: Cell
    planned: int
    runs: int
    ok: int
    stats: tuple[Stat | None, ...]
    per_scenario: dict[str, Stat | None]
    skipped: tuple[tuple[str, str], ...]

    @property
    def rank_key(self) -> tuple[bool, float]:
        """Cells whose every planned run ended ok first, then by mean steady RMSE."""
        rmse = self.stats[0]
        return (self.ok < self.planned or self.planned == 0, rmse.mean if rmse else math.inf)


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
                stats=tuple(stat(_scaled(ms, key, scale)) for _, key, scale in CELL_METRICS),
                per_scenario={
                    e.label: stat(_scaled([m for m in ms if m["scenario"] == e.label], *CELL_METRICS[0][1:]))
                    for e in es
                    if e.skipped is None
                },
                skipped=tuple((e.label, e.skipped) for e in es if e.skipped is not None),
            )
        )
    return sorted(result, key=lambda c: c.rank_key)


def _scaled(lines: list[dict[str, Any]], key: str, scale: float) -> list[float | None]:
    values = [_get(m, key) for m in lines]
    return [v * scale if isinstance(v, int | float) else None for v in values]


def summary_markdown(
    name: str, ranked: list[CellStats], labels: list[str], note: str, lines: list[dict], current: str | None
) -> str:
    """The sweep's report: cells best first (the scenarios' own values marked), steady RMSE per scenario,
    skipped cells and runs not ok."""
    head = ["rank", "cell", "runs", "ok", *(title for title, _, _ in CELL_METRICS)]
    out = [
        f"# quadtrack sweep: {name}",
        "",
        note,
        "",
        "Per cell, mean ± std over all its scenarios and trials; best first (every run ok, then lowest mean "
        "steady RMSE)." + (f" **current**: the scenarios' own values (`{current}`)." if current else ""),
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    for rank, c in enumerate(ranked, 1):
        cols = [s.text() if s else "n/a" for s in c.stats]
        runs = f"{c.runs}/{c.planned}" if c.planned else "skipped"
        mark = " **current**" if c.cell.id == current else ""
        out.append(f"| {rank} | `{c.cell.id}`{mark} | {runs} | {c.ok} | " + " | ".join(cols) + " |")
    out += ["", "Steady RMSE per scenario (cm, mean ± std over trials):", ""]
    out += ["| cell | " + " | ".join(labels) + " |", "|" + "---|" * (len(labels) + 1)]
    for c in ranked:
        out.append(f"| `{c.cell.id}` | " + " | ".join(_scenario_cell(c, label) for label in labels) + " |")
    skipped = [(c.cell.id, label, reason) for c in ranked for label, reason in c.skipped]
    if skipped:
        out += ["", "Skipped (the scenario schema refuses the cell):", ""]
        out += [f"- `{cid}` on {label}: {reason}" for cid, label, reason in skipped]
    bad = [m for m in lines if m["status"] not in ("ok", "skipped")]
    if bad:
        out += ["", "Runs that did not end ok:", ""]
        out += [f"- `{m['cell']}` {m['scenario']} seed {m['seed']}: {m['status']} ({m['reason']})" for m in bad]
    return "\n".join(out) + "\n"


def _scenario_cell(c: CellStats, label: str) -> str:
    if label not in c.per_scenario:
        return "skipped"
    s = c.per_scenario[label]
    return s.text() if s is not None else "-"


def _pyplot() -> Any:
    """matplotlib's pyplot on the headless Agg backend, as ``quadtrack.figures`` uses it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def heatmap_figure(spec: SweepSpec, ranked: list[CellStats], path: Path, current: str | None) -> None:
    """Mean steady RMSE over a two-key grid, each square annotated; skipped cells grey, the best one framed red,
    the scenarios' own values dashed."""
    import numpy as np

    plt = _pyplot()
    from matplotlib.colors import LogNorm

    assert spec.grid is not None and len(spec.grid) == 2
    (kx, xs), (ky, ys) = spec.grid.items()
    by_id = {c.cell.id: c for c in ranked}
    grid = np.full((len(ys), len(xs)), np.nan)
    for i, y in enumerate(ys):
        for j, x in enumerate(xs):
            c = by_id.get(Cell(((kx, x), (ky, y))).id)
            if c is not None and c.stats[0] is not None:
                grid[i, j] = c.stats[0].mean
    fig, ax = plt.subplots(figsize=(1.3 * len(xs) + 2.5, 0.9 * len(ys) + 1.8), constrained_layout=True)
    cmap = plt.get_cmap("viridis_r").with_extremes(bad="0.85")
    finite = grid[np.isfinite(grid)]  # not empty: the caller draws the map only when a cell has a figure
    norm = None  # a log scale when one bad cell would wash out the rest
    if finite.min() > 0 and finite.max() > 3 * finite.min():
        norm = LogNorm(finite.min(), finite.max())
    image = ax.imshow(np.ma.masked_invalid(grid), cmap=cmap, norm=norm, origin="lower", aspect="auto")
    best = np.unravel_index(np.nanargmin(grid), grid.shape)
    for i, j in itertools.product(range(len(ys)), range(len(xs))):
        value = grid[i, j]
        text = "skipped" if np.isnan(value) else f"{value:.2f}"
        dark = not np.isnan(value) and image.norm(value) > 0.6  # the dark end of viridis_r
        ax.text(
            j,
            i,
            text,
            ha="center",
            va="center",
            fontsize=9,
            color="white" if dark else "black",
            weight="bold" if (i, j) == best else "normal",
        )
    if np.isfinite(grid[best]):
        ax.add_patch(plt.Rectangle((best[1] - 0.5, best[0] - 0.5), 1, 1, fill=False, edgecolor="red", lw=2))
    for i, j in itertools.product(range(len(ys)), range(len(xs))):
        if Cell(((kx, xs[j]), (ky, ys[i]))).id == current:
            frame = plt.Rectangle((j - 0.45, i - 0.45), 0.9, 0.9, fill=False, edgecolor="black", ls="--", lw=1.5)
            ax.add_patch(frame)
    ax.set_xticks(range(len(xs)), [yaml_text(x) for x in xs])
    ax.set_yticks(range(len(ys)), [yaml_text(y) for y in ys])
    ax.set_xlabel(kx)
    ax.set_ylabel(ky)
    ax.set_title(
        f"{spec.name}: mean steady RMSE (cm) over scenarios and trials\n(red: best; dashed: the scenarios' own values)",
        fontsize=10,
    )
    fig.colorbar(image, ax=ax, label="steady RMSE (cm), lower is better")
    fig.savefig(path, dpi=120)
    plt.close(fig)


def pareto_front(points: list[tuple[float, float]]) -> list[int]:
    """Indices of the points no other point beats on both coordinates (both minimized), by the first one."""
    order = sorted(range(len(points)), key=lambda i: points[i])
    front, best = [], math.inf
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def pareto_figure(name: str, ranked: list[CellStats], path: Path, current: str | None) -> None:
    """Steady RMSE against solver p99 for every cell, the Pareto front drawn and its cells named, the scenarios'
    own values starred."""
    plt = _pyplot()
    shown, points = [], []
    for c in ranked:
        rmse, p99 = c.stats[0], c.stats[2]
        if rmse is not None and p99 is not None:
            shown.append(c)
            points.append((p99.mean, rmse.mean))
    front = pareto_front(points)
    fig, ax = plt.subplots(figsize=(8, 5.5), constrained_layout=True)
    ax.scatter([p[0] for p in points], [p[1] for p in points], color="0.6", label="cells")
    ax.plot([points[i][0] for i in front], [points[i][1] for i in front], "o-", color="C3", label="Pareto front")
    named = [(i, 6 if n % 2 == 0 else -13) for n, i in enumerate(front)]  # labels alternate above and below
    for i, c in enumerate(shown):
        if c.cell.id == current:
            ax.scatter(*points[i], marker="*", s=220, color="C0", zorder=3, label="the scenarios' own values")
            if i not in front:
                named.append((i, 8))
    middle = (min(p[0] for p in points) + max(p[0] for p in points)) / 2
    for i, dy in named:
        label = ", ".join(f"{k.rsplit('.', 1)[-1]}={yaml_text(v)}" for k, v in shown[i].cell.params)
        right = points[i][0] > middle  # labels of the right half go to the left of their point
        offset = (-6 if right else 6, dy)
        ha = "right" if right else "left"
        ax.annotate(label, points[i], textcoords="offset points", xytext=offset, ha=ha, fontsize=8)
    ys = [p[1] for p in points]
    if min(ys) > 0 and max(ys) > 10 * min(ys):
        ax.set_yscale("log")
    ax.set_xlabel("solver p99 (ms), mean over runs")
    ax.set_ylabel("steady RMSE (cm), mean over runs")
    ax.set_title(f"{name}: tracking error against solver time")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_figures(spec: SweepSpec, ranked: list[CellStats], out: Path, current: str | None) -> list[Path]:
    """The heat map (a two-key grid) and the Pareto plot, for the cells that have numbers."""
    paths: list[Path] = []
    if spec.grid is not None and len(spec.grid) == 2 and any(c.stats[0] is not None for c in ranked):
        paths.append(out / "heatmap.png")
        heatmap_figure(spec, ranked, paths[-1], current)
    if any(c.stats[0] is not None and c.stats[2] is not None for c in ranked):
        paths.append(out / "pareto.png")
        pareto_figure(spec.name, ranked, paths[-1], current)
    return paths


# -- the command -----------------------------------------------------------------------------------------------
@dataclass
class Tally:
    """What a sweep holds so far: every result line of the plan and their keys, and what this invocation ran."""

    lines: list[dict[str, Any]]
    keys: set[Key] = field(default_factory=set)
    busy_s: float = 0.0
    new_runs: int = 0
    lost_workers: int = 0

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
    results = out / "results.jsonl"
    planned = planned_keys(the_plan.entries)
    earlier = [m for m in read_results(results) if line_key(m) in planned] if args.resume else []
    tally = Tally(lines=list(earlier), keys={line_key(m) for m in earlier})
    work = [(e, j) for e in the_plan.entries for j in e.jobs if (e.cell.id, e.label, j.seed) not in tally.keys]
    address = args.address or os.environ.get("RAY_ADDRESS") or None
    # Ray is found and started before any output: without it, or without a cluster, nothing is touched
    session = start_ray(import_ray(address), address, args.jobs) if work else None
    stop = StopFlag()
    try:
        fd = open_results(results, args.resume)
        try:
            for e in the_plan.entries:
                if e.skipped is not None and (e.cell.id, e.label, None) not in tally.keys:
                    tally.keep(fd, skip_line(e))
            if session is not None:
                _announce(spec, the_plan, work, session, done=len(earlier))
                _run(session, work, fd, tally, stop)
        finally:
            os.fsync(fd)
            os.close(fd)
    finally:
        if session is not None:
            stop_ray(session, keep_logs=tally.lost_workers > 0)
    return _finish(spec, the_plan, tally, out, time.perf_counter() - t0, stop, session)


def _announce(spec: SweepSpec, the_plan: Plan, work: list[tuple[Entry, Job]], session: RaySession, done: int) -> None:
    skipped = sum(e.skipped is not None for e in the_plan.entries)
    n_cells = len({e.cell.id for e in the_plan.entries})
    print(
        f"sweep {spec.name}: {n_cells} cells x {len(the_plan.entries) // n_cells} scenarios ({skipped} cell x "
        f"scenario pairs skipped), {len(work)} runs to do ({done} lines already there) on {session.where}",
        file=sys.stderr,
    )


def _run(session: RaySession, work: list[tuple[Entry, Job]], fd: int, tally: Tally, stop: StopFlag) -> None:
    """Run the work on the started Ray with a progress bar, each line written as it finishes; SIGINT and SIGTERM
    stop it (what finished is kept)."""
    from tqdm import tqdm

    previous = stop.install()
    progress = tqdm(total=len(work), unit="run", dynamic_ncols=True, file=sys.stderr, disable=None)

    def record(entry: Entry, job: Job, metrics: dict[str, Any], seconds: float, lost: bool) -> None:
        tally.keep(fd, run_line(metrics, entry.cell))
        tally.busy_s += seconds
        tally.new_runs += 1
        tally.lost_workers += lost
        progress.set_postfix_str(f"{entry.cell.id} {job.label} seed {job.seed}: {metrics['status']}", refresh=False)
        progress.update()

    try:
        execute(session, work, record, stop)
    finally:
        progress.close()
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def stop_ray(session: RaySession, keep_logs: bool) -> None:
    """Disconnect (a local Ray stops); its temp dir goes too, unless a worker died and its logs tell why."""
    session.ray.shutdown()
    if session.temp_dir is not None and keep_logs:
        print(f"quadtrack: Ray's logs are kept in {session.temp_dir}", file=sys.stderr)
    elif session.temp_dir is not None:
        shutil.rmtree(session.temp_dir, ignore_errors=True)


def _finish(
    spec: SweepSpec,
    the_plan: Plan,
    tally: Tally,
    out: Path,
    wall: float,
    stop: StopFlag,
    session: RaySession | None,
) -> int:
    """Summary, figures and the timing line; the exit code (130 SIGINT, 1 SIGTERM or a failed run, else 0)."""
    from quadtrack.metrics import write_atomic

    if stop.signum is not None:
        name = signal.Signals(stop.signum).name
        print(f"\nquadtrack: sweep stopped by {name}; {tally.new_runs} runs finished, kept in {out}", file=sys.stderr)
    current = the_plan.current.id if the_plan.current is not None else None
    ranked = cell_stats(the_plan.entries, tally.lines)
    figures = write_figures(spec, ranked, out, current)
    timing = timing_line(wall, tally, session.workers if session is not None else 1)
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


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError("must be a positive integer")
    return value


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """The ``sweep`` subcommand on the CLI's subparsers."""
    sweep = subparsers.add_parser(
        "sweep",
        help="run a grid or random search over scenario settings on Ray",
        description="Run every cell of a sweep SPEC (a grid or random search over dotted scenario keys) on every "
        "scenario and trial it names, as Ray tasks; needs the optional extra: pip install -e '.[sweep]'.",
    )
    sweep.add_argument("spec", type=Path, metavar="SPEC.yaml", help="the sweep: scenarios, trials, grid or random")
    sweep.add_argument("--out", type=Path, default=None, help="output directory (default: bench/sweeps/NAME)")
    sweep.add_argument(
        "--address", default=None, help="join this Ray cluster (default: $RAY_ADDRESS, else start a local Ray)"
    )
    sweep.add_argument("--resume", action="store_true", help="keep OUT/results.jsonl and skip the runs it holds")
    sweep.add_argument(
        "--jobs", type=_positive_int, default=None, help="runs at once (default: all cores / the cluster's CPUs)"
    )
    return sweep


def cmd_sweep(args: argparse.Namespace) -> int:
    """``quadtrack sweep``: 0 every run finished without error, 1 a run failed or SIGTERM, 130 Ctrl-C."""
    return run_sweep(args)
