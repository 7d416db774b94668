"""``quadtrack bench``: suites of scenarios, N trials each, in worker processes.

Each finished run is appended to ``OUT/results.jsonl`` at once (one metrics object per line, the contract
of ``quadtrack run --metrics``), so a stopped bench keeps everything it finished. At the end come
``summary.md`` (also printed), the figures, and the ``--check`` gate against a baseline of thresholds.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import os
import shutil
import signal
import sys
import time
from collections import defaultdict
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError
from threadpoolctl import threadpool_limits
from tqdm import tqdm

from quadtrack.errors import ConfigError
from quadtrack.metrics import Metrics, write_atomic
from quadtrack.scenario import load_scenario, read_yaml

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
SUMMARY_METRICS = (
    ("steady RMSE (cm)", "tracking.pos_rmse_steady_m", 100.0),
    ("steady max (cm)", "tracking.pos_err_max_steady_m", 100.0),
    ("settle (s)", "tracking.settle_time_s", 1.0),
    ("est. RMSE (cm)", "estimation.pos_rmse_m", 100.0),
    ("pred. RMSE (cm)", "prediction.pos_rmse_horizon_m", 100.0),
    ("solver p99 (ms)", "solver.solve_ms_p99", 1.0),
)


@dataclass(frozen=True)
class Job:
    """One run: a scenario file, its overrides, the trial's seed, and labels for the outputs. With ``text``, the
    run reads the scenario from that text (the file's content, carried to a machine without the file) and
    ``path`` only names it."""

    path: str
    overrides: tuple[str, ...]
    seed: int
    trial: int
    label: str
    rrd: str | None
    text: str | None = None


@dataclass
class Collected:
    """What the parent keeps per scenario label for the summary and the figures."""

    metrics: list[dict[str, Any]] = field(default_factory=list)
    t: np.ndarray | None = None
    norms: list[np.ndarray] = field(default_factory=list)
    nees: list[np.ndarray] = field(default_factory=list)
    top: dict[str, Any] | None = None  # the first trial's top view
    worst: tuple[float, dict[str, Any]] | None = None  # the worst trial's steady RMSE and top view


def suite_files(suites: list[Path]) -> list[Path]:
    files: list[Path] = []
    for s in suites:
        if s.is_dir():
            found = sorted(s.glob("*.yaml")) + sorted(s.glob("*.yml"))
            if not found:
                raise ConfigError("no scenario files (*.yaml) in this directory", source=str(s))
            files += found
        elif s.is_file():
            files.append(s)
        else:
            raise ConfigError("no such file or directory", source=str(s))
    return files


def plan(args: argparse.Namespace) -> list[Job]:
    """Validate every scenario first (a bad file stops the bench before anything runs)."""
    jobs: list[Job] = []
    variants: list[tuple[str, list[str]]] = [("", [])]
    if args.variants:
        variants += [(f"[{name}]", extra) for name, extra in VARIANTS.items()]
    out: Path = args.out
    seen: dict[str, Path] = {}
    for path in suite_files(args.suites):
        for suffix, extra in variants:
            overrides = tuple(list(args.overrides) + extra)
            scenario = load_scenario(path, list(overrides))
            label = scenario.label + suffix
            if label in seen and seen[label] != path:
                # results are grouped by name: two files of one name would mix their trials
                raise ConfigError(
                    f"scenario name {scenario.label!r} is also used by {seen[label]}", source=str(path), field="name"
                )
            seen[label] = path
            for trial in range(args.trials):
                seed = scenario.seed + trial
                rrd = str(out / "rrd" / f"{_safe(label)}-seed{seed}.rrd") if args.rrd else None
                jobs.append(Job(str(path), overrides, seed, trial, label, rrd))
    return jobs


def _safe(label: str) -> str:
    return "".join(c if c.isalnum() or c in "-_.+" else "_" for c in label)


def run_job(job: Job) -> dict[str, Any]:
    """Worker: one run, its metrics and what the figures need. Never raises: failures become results."""
    from quadtrack import factory
    from quadtrack.loop import NullRecorder, Recorder
    from quadtrack.metrics import position_nees, scenario_metrics, tracking_error

    t0 = time.perf_counter()
    try:
        scenario = load_scenario(job.path, list(job.overrides), job.seed, text=job.text)
        parts = factory.build(scenario)
        recorder: Recorder = NullRecorder()
        if job.rrd is not None:
            from quadtrack.recording import RerunRecorder

            recorder = RerunRecorder(Path(job.rrd), f"{job.label}-seed{job.seed}")
        trace, outcome = parts.run(recorder)
        metrics = scenario_metrics(scenario, trace, outcome, job.label, job.seed, job.overrides).to_dict()
    except Exception as exc:  # a bug in a run must not stop the suite: record it and go on
        reason = f"{type(exc).__name__}: {exc}"
        return {"job": job, "metrics": Metrics.failed(job.label, job.seed, reason, time.perf_counter() - t0).to_dict()}
    err = tracking_error(trace)
    result: dict[str, Any] = {
        "job": job,
        "metrics": metrics,
        "t": trace.view("t").copy(),
        "norm": np.linalg.norm(err, axis=1),
        "nees": position_nees(trace),
    }
    valid = trace.view("est_valid")
    accepted = np.array(trace.meas_accepted, dtype=bool)
    frames = np.array(trace.meas_z).reshape(-1, 4)
    camera_dt = 1.0 / scenario.rates_hz.camera
    expected = np.arange(0.0, trace.steps * trace.dt - 1e-9, camera_dt)
    got = np.round(np.array(trace.meas_t) / camera_dt).astype(int) if trace.meas_t else np.zeros(0, dtype=int)
    lost = np.setdiff1d(np.arange(expected.size), got)
    lost_steps = np.minimum(np.round(lost * camera_dt / trace.dt).astype(int), max(trace.steps - 1, 0))
    result["top"] = {
        "car": trace.view("car_pos").copy(),
        "measurements": frames[accepted] if frames.size else frames,
        "refused": frames[~accepted] if frames.size else frames,
        "lost": trace.view("car_pos")[lost_steps].copy() if trace.steps else np.zeros((0, 3)),
        "estimate": trace.view("est_pos")[valid].copy(),
        "quad": trace.view("quad_pos").copy(),
        "error": result["norm"],
        "seed": job.seed,
    }
    return result


def _worker_init() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C and keeps what finished
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # the parent's handler is inherited: the pool ends workers by it
    single_threaded_math()


def single_threaded_math() -> None:
    """One BLAS thread in this process. The loop's matrices are small: a BLAS that spreads a product over every
    core only makes the workers of a pool fight over the cores (on 2 cores, 0.9 s a run instead of 0.57)."""
    threadpool_limits(1)


def _execute(jobs: list[Job], workers: int) -> Iterator[dict[str, Any]]:
    if workers <= 1:
        for job in jobs:
            yield run_job(job)
        return
    ctx = mp.get_context("spawn" if sys.platform == "darwin" else "fork")
    pool = ctx.Pool(workers, initializer=_worker_init)
    try:
        yield from pool.imap_unordered(run_job, jobs)
        pool.close()
    except BaseException:
        pool.terminate()
        raise
    finally:
        pool.join()


MARKER = ".quadtrack-bench"  # in an --out directory: a bench wrote it, so a later bench may clear what it owns


def owned(out: Path) -> list[Path]:
    """The files and folders a bench writes into ``out``."""
    patterns = ("results.jsonl", "summary.md", "fig2_top_view_*.png", "fig3_tracking_error.png", "rrd", MARKER)
    return sorted({p for pattern in patterns for p in out.glob(pattern)})


def prepare_out(out: Path, force: bool) -> None:
    """Make ``out`` ready for a bench: clear a previous bench's outputs (its figures would otherwise sit beside
    the new ones); refuse a non-empty directory that no bench wrote, unless ``force``."""
    if out.exists() and not out.is_dir():
        raise ConfigError("is not a directory", source=str(out))
    if out.is_dir() and any(out.iterdir()):
        if not (out / MARKER).exists() and not force:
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


def _collect(jobs: list[Job], workers: int, fd: int, collected: dict[str, Collected], progress: Any) -> None:
    """Run the jobs, appending each result to the results file as it finishes, and keep what the summary and
    the figures need: every run's error curve, and the top view of each scenario's first and worst trial."""
    for result in _execute(jobs, workers):
        m = result["metrics"]
        os.write(fd, (json.dumps(m) + "\n").encode())  # one complete line per write
        c = collected[m["scenario"]]
        c.metrics.append(m)
        if "norm" in result:
            c.norms.append(result["norm"])
            c.nees.append(result["nees"])
            c.t = result["t"] if c.t is None or len(result["t"]) > len(c.t) else c.t
        if "top" in result:
            top = result["top"]
            if result["job"].trial == 0:
                c.top = top
            rmse = _get(m, "tracking.pos_rmse_steady_m")
            if rmse is not None and (c.worst is None or rmse > c.worst[0]):
                c.worst = (rmse, top)
        progress.set_postfix_str(f"{m['scenario']} seed {m['seed']}: {m['status']}", refresh=False)
        progress.update()


def run_bench(args: argparse.Namespace) -> int:
    from quadtrack.loop import Terminated, stoppable

    jobs = plan(args)
    baseline = load_baseline(args.check) if args.check is not None else None
    out: Path = args.out
    prepare_out(out, args.force)
    results_path = out / "results.jsonl"
    workers = args.jobs or os.cpu_count() or 1
    collected: dict[str, Collected] = defaultdict(Collected)
    order = list(dict.fromkeys(j.label for j in jobs))
    # a bar with the ETA on a terminal; nothing in a log (CI), where the summary says it all
    progress = tqdm(total=len(jobs), unit="run", dynamic_ncols=True, file=sys.stderr, disable=None)
    interrupted: KeyboardInterrupt | None = None
    t0 = time.perf_counter()
    fd = os.open(results_path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o666)  # the umask decides
    try:
        with stoppable():
            _collect(jobs, min(workers, len(jobs)), fd, collected, progress)
    except KeyboardInterrupt as stop:
        interrupted = stop
        print(
            f"\nquadtrack: bench {'stopped by SIGTERM' if isinstance(stop, Terminated) else 'interrupted'}; "
            f"{sum(len(c.metrics) for c in collected.values())} finished runs kept in {results_path}",
            file=sys.stderr,
        )
    finally:
        progress.close()
        os.fsync(fd)
        os.close(fd)
    wall = time.perf_counter() - t0
    text = summary_markdown(order, collected, wall, workers, interrupted is not None)
    write_atomic(out / "summary.md", text)
    print(text)
    figures = write_figures(order, collected, out, workers)
    for f in figures:
        print(f"figure: {f}")
    if interrupted is not None:
        return 1 if isinstance(interrupted, Terminated) else 130
    errors = [m for c in collected.values() for m in c.metrics if m["status"] == "error"]
    for m in errors:
        print(f"RUN FAILED: {m['scenario']} seed {m['seed']}: {m['reason']}", file=sys.stderr)
    code = 1 if errors else 0  # a crash inside a run is a bug; a diverged run is a benchmark result
    if baseline is not None:
        failures = check(baseline, collected, str(args.check))
        for line in failures:
            print(f"CHECK FAILED: {line}", file=sys.stderr)
        if failures:
            code = 1
        else:
            print(f"check: every scenario meets {args.check}")
    return code


def _get(m: dict[str, Any], dotted: str) -> Any:
    node: Any = m
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def _mean_std(values: list[Any]) -> str:
    nums = [v for v in values if isinstance(v, int | float) and math.isfinite(v)]
    if not nums:
        return "n/a"
    return f"{np.mean(nums):.2f} ± {np.std(nums):.2f}"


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


def consistency(nees_runs: list[np.ndarray]) -> Consistency | None:
    """The position ANEES of a scenario's trials (None without estimates)."""
    from scipy.special import chdtri

    from quadtrack.metrics import steady_start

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


def summary_markdown(
    order: list[str], collected: dict[str, Collected], wall: float, workers: int, interrupted: bool
) -> str:
    head = (
        ["scenario", "world", "trials", "ok"]
        + [name for name, _, _ in SUMMARY_METRICS]
        + ["rejected frames", "outliers refused", "ANEES [95 %] in", "not solved", "never settled"]
    )
    lines = [
        "# quadtrack bench summary",
        "",
        f"{sum(len(c.metrics) for c in collected.values())} runs in {wall:.1f} s wall with {workers} jobs"
        + (" (interrupted: partial)" if interrupted else "")
        + "; mean ± std over trials.",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    for label in order:
        c = collected.get(label)
        if c is None or not c.metrics:
            continue
        ms = c.metrics
        worlds = sorted({str(m.get("world", "ideal")) for m in ms if m["status"] != "error"}) or ["-"]
        row = [label, "/".join(worlds), str(len(ms)), str(sum(m["status"] == "ok" for m in ms))]
        for _, key, scale in SUMMARY_METRICS:
            vals = [_get(m, key) for m in ms]
            row.append(_mean_std([v * scale if isinstance(v, int | float) else None for v in vals]))
        frames = sum(int(_get(m, "camera.measurements") or 0) for m in ms)
        rejected = sum(int(_get(m, "camera.rejected") or 0) for m in ms)
        row.append(f"{rejected} ({100 * rejected / frames:.1f} %)" if frames else "0")
        outliers = sum(int(_get(m, "camera.outliers") or 0) for m in ms)
        refused = sum(int(_get(m, "camera.outliers_rejected") or 0) for m in ms)
        row.append(f"{refused}/{outliers}" if outliers else "-")
        nees = consistency(c.nees)
        row.append(nees.cell() if nees is not None else "n/a")
        row.append(str(sum(int(_get(m, "solver.not_solved") or 0) for m in ms)))
        row.append(str(sum(_get(m, "tracking.settle_time_s") is None for m in ms)))
        lines.append("| " + " | ".join(row) + " |")
    lines += landing_table(order, collected)
    bad = [m for c in collected.values() for m in c.metrics if m["status"] != "ok"]
    if bad:
        lines += ["", "Runs that did not end ok:", ""]
        lines += [f"- {m['scenario']} seed {m['seed']}: {m['status']} ({m['reason']})" for m in bad]
    return "\n".join(lines) + "\n"


LANDING_METRICS = (
    ("touchdown error (cm)", "landing.position_error_m", 100.0),
    ("sink speed (m/s)", "landing.vertical_speed_mps", 1.0),
    ("sideways speed (m/s)", "landing.horizontal_speed_mps", 1.0),
    ("touchdown (s)", "landing.touchdown_time_s", 1.0),
    ("stayed (s)", "landing.stayed_s", 1.0),
)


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
        row = [label, f"{landed}/{len(ms)}", _mean_std([float(m["landing"]["attempts"]) for m in ms])]
        for _, key, scale in LANDING_METRICS:
            vals = [_get(m, key) for m in ms]
            row.append(_mean_std([v * scale if isinstance(v, int | float) else None for v in vals]))
        reasons = [m["landing"]["reason"] for m in ms if m["landing"]["reason"]]
        row.append(", ".join(f"{r} x{reasons.count(r)}" for r in sorted(set(reasons))) or "-")
        rows.append("| " + " | ".join(row) + " |")
    if not rows:
        return []
    head = ["scenario", "landed", "attempts", *(name for name, _, _ in LANDING_METRICS), "failures"]
    return [
        "",
        "Landing (from the truth: the feet on the car's pad; speeds relative to the car just before touchdown):",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
        *rows,
    ]


def _draw(task: tuple[str, Any, Path, str]) -> Path:
    from quadtrack.figures import top_view_figure, tracking_error_figure

    kind, data, path, title = task
    (tracking_error_figure if kind == "fig3" else top_view_figure)(data, path, title)
    return path


def write_figures(order: list[str], collected: dict[str, Collected], out: Path, workers: int = 1) -> list[Path]:
    """Fig. 3 (error curves of every scenario) and each scenario's Fig. 2 (first and worst trial), drawn by
    ``workers`` processes."""
    from quadtrack.figures import ErrorCurves, TopView

    curves = []
    for label in order:
        c = collected.get(label)
        if c is None or not c.norms or c.t is None:
            continue
        k = min(len(n) for n in c.norms)
        curves.append(ErrorCurves(label, c.t[:k], np.array([n[:k] for n in c.norms])))
    tasks: list[tuple[str, Any, Path, str]] = []
    if curves:
        tasks.append(
            ("fig3", curves, out / "fig3_tracking_error.png", "Position tracking error over trials (mean ± 1 std)")
        )
    for label in order:
        c = collected.get(label)
        if c is None or c.top is None:
            continue
        tasks.append(("fig2", TopView(label, **c.top), out / f"fig2_top_view_{_safe(label)}.png", "first trial"))
        if c.worst is not None and c.worst[1]["seed"] != c.top["seed"]:
            title = f"worst trial: steady RMSE {100 * c.worst[0]:.1f} cm"
            tasks.append(("fig2", TopView(label, **c.worst[1]), out / f"fig2_top_view_{_safe(label)}_worst.png", title))
    if workers <= 1 or len(tasks) <= 1 or sys.platform == "darwin":
        return [_draw(t) for t in tasks]
    with mp.get_context("fork").Pool(min(workers, len(tasks)), initializer=_worker_init) as pool:
        return pool.map(_draw, tasks)


# -- the regression gate -------------------------------------------------------------------------------------
class Bound(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    max: float | None = None
    min: float | None = None


class Baseline(BaseModel):
    """``scenarios: {name: {dotted.metric: {max: x} | {min: y}}}``; every trial must meet every bound and
    end ok."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    scenarios: dict[Annotated[str, Field(min_length=1)], dict[str, Bound]]


def load_baseline(path: Path) -> Baseline:
    data = read_yaml(path)
    try:
        baseline = Baseline.model_validate(data)
    except ValidationError as exc:
        e = exc.errors()[0]
        raise ConfigError(str(e["msg"]), source=str(path), field=".".join(map(str, e["loc"]))) from None
    for name, bounds in baseline.scenarios.items():
        for metric, bound in bounds.items():
            if bound.max is None and bound.min is None:
                raise ConfigError("a bound needs max or min", source=str(path), field=f"scenarios.{name}.{metric}")
    return baseline


def check(baseline: Baseline, collected: dict[str, Collected], source: str) -> list[str]:
    failures = []
    for name, bounds in baseline.scenarios.items():
        c = collected.get(name)
        if c is None or not c.metrics:
            failures.append(f"{name}: no runs (listed in {source})")
            continue
        for m in c.metrics:
            if m["status"] != "ok":
                failures.append(f"{name} seed {m['seed']}: status {m['status']} ({m['reason']})")
        for metric, bound in bounds.items():
            values = [_get(m, metric) for m in c.metrics]
            if any(v is None for v in values):
                failures.append(f"{name}: {metric} is missing or null in some trial")
                continue
            worst_hi, worst_lo = max(values), min(values)
            if bound.max is not None and worst_hi > bound.max:
                failures.append(f"{name}: {metric} = {worst_hi:.4g} > max {bound.max:g}")
            if bound.min is not None and worst_lo < bound.min:
                failures.append(f"{name}: {metric} = {worst_lo:.4g} < min {bound.min:g}")
    return failures
