"""Statistics and reports of result lines (the metrics contract), for ``quadtrack bench`` and ``quadtrack sweep``.

``lookup`` reads a dotted key of a line; a ``TableColumn`` is one metric of a table (title, dotted key, scale) and
``stat`` its mean and standard deviation over runs. ``Collected`` is what a bench keeps per scenario, and
``summary_markdown`` its ``summary.md``; ``consistency`` is the position ANEES of a scenario's trials. YAML inputs
other than scenarios (a bench baseline, a sweep SPEC) are validated by ``load_model``.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

from quadtrack.contracts import OutcomeTable
from quadtrack.errors import ConfigError
from quadtrack.plugins import fixtures

if TYPE_CHECKING:  # numpy, pydantic and the runner's result types: not for --help
    from pydantic import BaseModel

    from quadtrack.geometry import FloatArray
    from quadtrack.tools.figures import TopView
    from quadtrack.tools.runner import JobResult

M = TypeVar("M", bound="BaseModel")


# -- reading lines -------------------------------------------------------------------------------------------
def lookup(node: Any, key: str | Sequence[str]) -> Any:
    """The value at a dotted key (``tracking.pos_rmse_steady_m``, ``mpc.position_weight.0``: a number indexes a
    list), or None where the path does not exist."""
    for part in key.split(".") if isinstance(key, str) else key:
        if isinstance(node, dict):
            node = node.get(part)
        elif isinstance(node, list) and part.isdigit() and int(part) < len(node):
            node = node[int(part)]
        else:
            return None
    return node


@dataclass(frozen=True)
class TableColumn:
    """A metric of a table: its title, its dotted key in a result line and the scale to its unit."""

    title: str
    key: str
    scale: float = 1.0

    def values(self, lines: Iterable[dict[str, Any]]) -> list[float | None]:
        """The scaled value of every line (None where it has none)."""
        raw = [lookup(m, self.key) for m in lines]
        return [v * self.scale if isinstance(v, int | float) else None for v in raw]


@dataclass(frozen=True)
class Stat:
    mean: float
    std: float

    def text(self) -> str:
        return f"{self.mean:.2f} ± {self.std:.2f}"


def stat(values: Iterable[Any]) -> Stat | None:
    """Mean and (population) standard deviation of the finite numbers among ``values`` (None: there are none)."""
    nums = [float(v) for v in values if isinstance(v, int | float) and math.isfinite(v)]
    return Stat(statistics.fmean(nums), statistics.pstdev(nums)) if nums else None


def stat_text(values: Iterable[Any]) -> str:
    """``mean ± std`` of the finite numbers among ``values``, or ``n/a``."""
    s = stat(values)
    return s.text() if s is not None else "n/a"


def table(head: Sequence[str], rows: Iterable[Sequence[str]]) -> list[str]:
    """A markdown table's lines."""
    return ["| " + " | ".join(head) + " |", "|" + "---|" * len(head), *("| " + " | ".join(r) + " |" for r in rows)]


def not_ok(lines: Iterable[dict[str, Any]], name: Any = lambda m: "") -> list[str]:
    """The summary's closing list of runs that did not end ok (skipped cells aside), or nothing."""
    bad = [m for m in lines if m["status"] not in ("ok", "skipped")]
    if not bad:
        return []
    return ["", "Runs that did not end ok:", ""] + [
        f"- {name(m)}{m['scenario']} seed {m['seed']}: {m['status']} ({m['reason']})" for m in bad
    ]


# -- YAML inputs ---------------------------------------------------------------------------------------------
def nonfinite(data: Any, loc: tuple[str, ...] = ()) -> str | None:
    """The dotted path of the first NaN or infinity in parsed YAML, or None."""
    if isinstance(data, float) and not math.isfinite(data):
        return ".".join(loc) or "(top level)"
    items: Iterable[tuple[Any, Any]] = ()
    if isinstance(data, dict):
        items = data.items()
    elif isinstance(data, list):
        items = enumerate(data)
    for key, value in items:
        found = nonfinite(value, (*loc, str(key)))
        if found is not None:
            return found
    return None


def describe(error: Any) -> str:
    """One pydantic error in words."""
    kind = error["type"]
    if kind == "extra_forbidden":
        return "unknown key"
    if kind == "missing":
        return "required key is missing"
    if kind == "string_pattern_mismatch":
        return f"not a dotted key or name: {error.get('input')!r}"
    return str(error["msg"]).removeprefix("Value error, ")


def load_model(path: Path, model: type[M], what: str) -> M:
    """Read ``path`` (YAML) and validate it as ``model``; its first problem becomes a one-line ``ConfigError``
    naming the file and the dotted field (a NaN or infinity anywhere is one)."""
    from pydantic import ValidationError

    from quadtrack.scenario import read_yaml

    data = read_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(f"a {what} must be a mapping of keys, got {type(data).__name__}", source=str(path))
    bad = nonfinite(data)
    if bad is not None:
        raise ConfigError("must be a finite number", source=str(path), field=bad)
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        errors = exc.errors()
        first = errors[0]
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        where = ".".join(str(p) for p in first["loc"]) or None
        raise ConfigError(describe(first) + more, source=str(path), field=where) from None


# -- the bench's summary -------------------------------------------------------------------------------------
SUMMARY_METRICS = (
    TableColumn("steady RMSE (cm)", "tracking.pos_rmse_steady_m", 100.0),
    TableColumn("steady max (cm)", "tracking.pos_err_max_steady_m", 100.0),
    TableColumn("settle (s)", "tracking.settle_time_s"),
    TableColumn("est. RMSE (cm)", "estimation.pos_rmse_m", 100.0),
    TableColumn("pred. RMSE (cm)", "prediction.pos_rmse_horizon_m", 100.0),
    TableColumn("solver p99 (ms)", "solver.solve_ms_p99"),
)
LANDING_METRICS = (
    TableColumn("touchdown error (cm)", "landing.position_error_m", 100.0),
    TableColumn("sink speed (m/s)", "landing.vertical_speed_mps"),
    TableColumn("sideways speed (m/s)", "landing.horizontal_speed_mps"),
    TableColumn("touchdown (s)", "landing.touchdown_time_s"),
    TableColumn("stayed (s)", "landing.stayed_s"),
)


@dataclass
class Worst:
    """The trial of a scenario with the largest steady RMSE, and its top view."""

    rmse: float
    top: TopView


@dataclass
class Collected:
    """What a bench keeps per scenario label for the summary and the figures: every run's metrics, error curve
    and NEES, and the top view of the first and of the worst trial."""

    metrics: list[dict[str, Any]] = field(default_factory=list)
    t: FloatArray | None = None
    norms: list[FloatArray] = field(default_factory=list)
    nees: list[FloatArray] = field(default_factory=list)
    top: TopView | None = None
    worst: Worst | None = None

    def add(self, result: JobResult) -> None:
        self.metrics.append(result.metrics)
        traces = result.traces
        if traces is None:
            return
        self.norms.append(traces.norm)
        self.nees.append(traces.nees)
        self.t = traces.t if self.t is None or len(traces.t) > len(self.t) else self.t
        if result.job.trial == 0:
            self.top = traces.top
        rmse = lookup(result.metrics, "tracking.pos_rmse_steady_m")
        if rmse is not None and (self.worst is None or rmse > self.worst.rmse):
            self.worst = Worst(rmse, traces.top)


@dataclass(frozen=True)
class Consistency:
    """ANEES of the position estimate over N trials: per steady step, the NEES averaged over the trials; ``anees``
    is its mean over the steady steps; ``low``/``high`` the two-sided 95 % interval of a per-step trial average
    of a consistent filter (chi-square with 3N dof, over N); ``inside`` the share of steady steps in it."""

    anees: float
    low: float
    high: float
    inside: float

    def cell(self) -> str:
        return f"{self.anees:.2f} [{self.low:.2f}, {self.high:.2f}] {100 * self.inside:.0f} %"


def consistency(nees_runs: list[FloatArray]) -> Consistency | None:
    """The position ANEES of a scenario's trials (None without estimates)."""
    import numpy as np
    from scipy.special import chdtri

    from quadtrack.loop.metrics import steady_start

    if not nees_runs:
        return None
    k = min(len(n) for n in nees_runs)
    steady = np.array([n[:k] for n in nees_runs])[:, steady_start(k) :]
    steady = steady[:, np.all(np.isfinite(steady), axis=0)]
    if steady.size == 0:
        return None
    n = steady.shape[0]
    per_step = steady.mean(axis=0)
    low, high = (float(chdtri(3 * n, 1.0 - p)) / n for p in (0.025, 0.975))
    inside = float(np.mean((per_step >= low) & (per_step <= high)))
    return Consistency(float(per_step.mean()), low, high, inside)


def _int_sum(ms: list[dict[str, Any]], key: str) -> int:
    return sum(int(lookup(m, key) or 0) for m in ms)


def scenario_row(label: str, c: Collected) -> list[str]:
    """A scenario's row of the bench summary."""
    ms = c.metrics
    worlds = sorted({str(m.get("world", "ideal")) for m in ms if m["status"] != "error"}) or ["-"]
    row = [label, "/".join(worlds), str(len(ms)), str(sum(m["status"] == "ok" for m in ms))]
    row += [stat_text(column.values(ms)) for column in SUMMARY_METRICS]
    frames, rejected = _int_sum(ms, "camera.measurements"), _int_sum(ms, "camera.rejected")
    row.append(f"{rejected} ({100 * rejected / frames:.1f} %)" if frames else "0")
    outliers, refused = _int_sum(ms, "camera.outliers"), _int_sum(ms, "camera.outliers_rejected")
    row.append(f"{refused}/{outliers}" if outliers else "-")
    nees = consistency(c.nees)
    row.append(nees.cell() if nees is not None else "n/a")
    row.append(str(_int_sum(ms, "solver.not_solved")))
    row.append(str(sum(lookup(m, "tracking.settle_time_s") is None for m in ms)))
    return row


PREDICTION_NOTE = (
    "pred. RMSE: the car's position predicted for the end of the controller's horizon, against where the car was "
    "then; it grows with the horizon (a longer one predicts further ahead), so it compares runs of one horizon only."
)


def summary_markdown(
    order: list[str],
    collected: dict[str, Collected],
    wall: float,
    workers: int,
    interrupted: bool,
    own: float | None = None,
    combination: str | None = None,
) -> str:
    """The bench's ``summary.md``: a row per scenario (mean ± std over trials), the landing table, runs not ok.
    A compare's combination (``combination``) states its own run time (``own``: the sum of its runs' seconds), the
    whole board's wall time beside it."""
    head = [
        "scenario",
        "world",
        "trials",
        "ok",
        *(column.title for column in SUMMARY_METRICS),
        "rejected frames",
        "outliers refused",
        "ANEES [95 %] in",
        "not solved",
        "never settled",
    ]
    rows = [scenario_row(label, collected[label]) for label in order if label in collected and collected[label].metrics]
    n = sum(len(c.metrics) for c in collected.values())
    runs = f"{n} run" + ("" if n == 1 else "s")
    jobs = f"{workers} job" + ("" if workers == 1 else "s")
    if combination is None:
        took = f"{runs} in {wall:.1f} s wall with {jobs}"
    else:  # one combination of a compare, whose runs shared the workers with the others'
        spent = "" if own is None else f", {own:.1f} s of run time (its runs' seconds added up)"
        took = f"Combination {combination}: {runs}{spent}; the whole compare took {wall:.1f} s wall"
        took += f" with {jobs}"
    lines = [
        "# quadtrack bench summary",
        "",
        took + (" (interrupted: partial)" if interrupted else "") + "; mean ± std over trials.",
        "",
        *table(head, rows),
        "",
        PREDICTION_NOTE,
    ]
    lines += landing_table(order, collected)
    for cls in fixtures():  # each fixture's outcome (its mission's scenarios)
        lines += outcome_table(cls.table, order, collected)
    lines += not_ok(m for c in collected.values() for m in c.metrics)
    return "\n".join(lines) + "\n"


def outcome_table(spec: OutcomeTable, order: list[str], collected: dict[str, Collected]) -> list[str]:
    """A fixture's outcome table (``quadtrack.contracts.OutcomeTable``; none without a scenario that has its section):
    success rate, attempts, its columns (mean ± std over trials; the least of every trial too for ``spec.least``),
    and what failed."""
    section = spec.section
    columns = [TableColumn(title, key, scale) for title, key, scale in spec.columns]
    rows = []
    for label in order:
        c = collected.get(label)
        ms = [m for m in (c.metrics if c is not None else []) if m.get(section)]
        if not ms:
            continue
        done = sum(bool(m[section]["success"]) for m in ms)
        row = [label, f"{done}/{len(ms)}", stat_text(float(m[section]["attempts"]) for m in ms)]
        if spec.most_attempts:
            row.append(str(max(int(m[section]["attempts"]) for m in ms)))
        for column in columns:
            row.append(stat_text(column.values(ms)))
            if column.key in spec.least:  # the target is every trial's: the least too
                known = [v for v in column.values(ms) if v is not None]
                row.append(f"{min(known):.2f}" if len(known) == len(ms) else "n/a")
        reasons = [m[section]["reason"] for m in ms if m[section]["reason"]]
        row.append(", ".join(f"{r} x{reasons.count(r)}" for r in sorted(set(reasons))) or "-")
        rows.append(row)
    if not rows:
        return []
    titles = []
    for column in columns:
        titles += [column.title, f"least {column.title}"] if column.key in spec.least else [column.title]
    most = ["most attempts"] if spec.most_attempts else []
    head = ["scenario", spec.success, "attempts", *most, *titles, "failures"]
    return ["", spec.heading, "", *table(head, rows)]


def landing_table(order: list[str], collected: dict[str, Collected]) -> list[str]:
    """The landing scenarios' table (none without one): success rate, attempts and the touchdown figures
    (mean ± std over trials), and what failed."""
    rows = []
    for label in order:
        c = collected.get(label)
        ms = [m for m in (c.metrics if c is not None else []) if m.get("landing")]
        if not ms:
            continue
        landed = sum(bool(m["landing"]["success"]) for m in ms)
        row = [label, f"{landed}/{len(ms)}", stat_text(float(m["landing"]["attempts"]) for m in ms)]
        row += [stat_text(column.values(ms)) for column in LANDING_METRICS]
        reasons = [m["landing"]["reason"] for m in ms if m["landing"]["reason"]]
        row.append(", ".join(f"{r} x{reasons.count(r)}" for r in sorted(set(reasons))) or "-")
        rows.append(row)
    if not rows:
        return []
    head = ["scenario", "landed", "attempts", *(column.title for column in LANDING_METRICS), "failures"]
    return [
        "",
        "Landing (from the truth: the feet on the car's pad; speeds relative to the car just before touchdown):",
        "",
        *table(head, rows),
    ]
