"""Benchmark and sweep figures (matplotlib, headless): the paper's Fig. 3 and Fig. 2 (each naming the algorithm
combination it shows), a leaderboard's combinations side by side per suite, a sweep's heat map and Pareto plot.
matplotlib is imported when a figure is drawn (the data types here are what the runner's workers send)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from quadtrack.geometry import FloatArray
from quadtrack.loop.metrics import SETTLE_M, steady_start


@dataclass(frozen=True, eq=False)
class ErrorCurves:
    """Tracking-error norms (trials, K) of one scenario at times t (K,), flown by the algorithm combination
    ``combination``."""

    label: str
    t: FloatArray
    norms: FloatArray
    combination: str = "default"


@dataclass(frozen=True, eq=False)
class TopView:
    """One run seen from above: car truth (K, 3), the frames applied (N, 4) and refused (N', 4), the car where
    frames were lost (dropouts, outages, out of view; M, 3), the estimate (K', 3), the quad's path (K, 3) and its
    tracking error (K,), and the run's seed."""

    label: str
    car: FloatArray
    measurements: FloatArray
    refused: FloatArray
    lost: FloatArray
    estimate: FloatArray
    quad: FloatArray
    error: FloatArray
    seed: int


def pyplot() -> Any:
    """matplotlib's pyplot on the headless Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


SMALL_MULTIPLES_FROM = 5  # with this many scenarios or more, Fig. 3 gets one panel per scenario
BAND_LABEL = f"settle band ({100 * SETTLE_M:.0f} cm): settled once |e| stays below it"


def _base(label: str) -> str:
    return label.split("[", 1)[0]


def _band(c: ErrorCurves, ax: Any, sl: slice, scale: float = 100.0) -> None:
    mean, std = c.norms.mean(axis=0) * scale, c.norms.std(axis=0) * scale
    variant = c.label[len(_base(c.label)) :] or c.combination
    (line,) = ax.plot(c.t[sl], mean[sl], lw=1.3, label=f"{variant} ({c.norms.shape[0]} trials)")
    ax.fill_between(
        c.t[sl], np.maximum(mean[sl] - std[sl], 0.0), mean[sl] + std[sl], color=line.get_color(), alpha=0.2, lw=0
    )


def tracking_error_figure(curves: Sequence[ErrorCurves], path: Path, title: str) -> None:
    """Fig. 3: mean |e(t)| with a +-1 std band over the trials. A few scenarios share two panels (the whole run,
    and its second half, the "steady" part of the metrics, at a readable scale); more get one panel each over
    the whole run, the variants of a scenario overlaid, the y axis scaled to the steady part."""
    plt = pyplot()
    scenarios = list(dict.fromkeys(_base(c.label) for c in curves))
    if len(scenarios) < SMALL_MULTIPLES_FROM:
        _two_panels(curves, path, title)
        return
    cols = 3 if len(scenarios) > 4 else 2
    rows = math.ceil(len(scenarios) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 3.1 * rows), dpi=100, squeeze=False)
    for ax, name in zip(axes.flat, scenarios, strict=False):
        top = 0.0
        for c in curves:
            if _base(c.label) != name:
                continue
            _band(c, ax, slice(None))
            half = steady_start(len(c.t))
            top = max(top, float(np.max(100 * (c.norms.mean(axis=0) + c.norms.std(axis=0))[half:])))
        ax.axhline(100 * SETTLE_M, color="0.5", ls="--", lw=0.8)
        ax.set_ylim(0.0, max(2.0 * top, 100 * SETTLE_M * 1.2))
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("time (s)", fontsize=8)
        ax.set_ylabel("|e| (cm)", fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=6, loc="upper right")
    for ax in list(axes.flat)[len(scenarios) :]:
        ax.axis("off")
    fig.suptitle(
        f"{title}; dashed: {BAND_LABEL}; y scaled to the steady half (the start's transient runs off)", fontsize=9
    )
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


def _two_panels(curves: Sequence[ErrorCurves], path: Path, title: str) -> None:
    plt = pyplot()
    fig, (full, steady) = plt.subplots(1, 2, figsize=(12, 4.5), dpi=110)
    top = 0.0
    for c in curves:
        half = steady_start(len(c.t))
        top = max(top, float(np.max(100 * (c.norms.mean(axis=0) + c.norms.std(axis=0))[half:])))
        for ax, sl in ((full, slice(None)), (steady, slice(half, None))):
            mean, std = 100 * c.norms.mean(axis=0), 100 * c.norms.std(axis=0)
            (line,) = ax.plot(c.t[sl], mean[sl], lw=1.4, label=f"{c.label} ({c.norms.shape[0]} trials)")
            ax.fill_between(
                c.t[sl],
                np.maximum(mean[sl] - std[sl], 0.0),
                mean[sl] + std[sl],
                color=line.get_color(),
                alpha=0.2,
                lw=0,
            )
    for ax in (full, steady):
        ax.set_xlabel("time (s)")
        ax.axhline(100 * SETTLE_M, color="0.5", ls="--", lw=0.8, label=BAND_LABEL if ax is full else None)
        ax.grid(True, alpha=0.3)
        ax.set_ylim(bottom=0.0)
    full.set_ylabel("position tracking error |e| (cm)")
    full.set_title("whole run")
    steady.set_title("second half (steady)")
    steady.set_ylim(0.0, max(5.0, 1.1 * top))
    steady.legend(fontsize=7, loc="upper right")
    full.legend(fontsize=7, loc="upper right")
    fig.suptitle(title)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


def top_view_figure(view: TopView, path: Path, which: str = "first trial") -> None:
    """Fig. 2: car truth, the frames (applied, refused, lost), the estimate and the quad's path coloured by its
    tracking error, from above."""
    plt = pyplot()
    from matplotlib.collections import LineCollection

    fig, ax = plt.subplots(figsize=(8, 6.2), dpi=120)
    if len(view.measurements):
        ax.scatter(view.measurements[:, 0], view.measurements[:, 1], s=5, color="0.6", label="camera frames", zorder=2)
    if len(view.refused):
        ax.scatter(
            view.refused[:, 0], view.refused[:, 1], s=28, marker="x", color="tab:red", label="frames refused", zorder=6
        )
    if len(view.lost):
        ax.scatter(
            view.lost[:, 0],
            view.lost[:, 1],
            s=18,
            marker="o",
            facecolors="none",
            edgecolors="tab:orange",
            label="frames lost (car there)",
            zorder=5,
        )
    ax.plot(view.car[:, 0], view.car[:, 1], color="tab:green", lw=2.0, label="car (truth)", zorder=3)
    if len(view.estimate):
        ax.plot(view.estimate[:, 0], view.estimate[:, 1], color="tab:pink", lw=1.0, label="estimate", zorder=4)
    points = view.quad[:, :2].reshape(-1, 1, 2)
    segments: list[Any] = list(np.concatenate([points[:-1], points[1:]], axis=1))
    error_cm = 100.0 * view.error[: len(segments)]
    lines = LineCollection(
        segments,
        cmap="plasma",
        # scaled to the steady half, where the story is; the start's transient saturates (the bar's arrow)
        norm=plt.Normalize(0.0, max(5.0, float(np.max(error_cm[steady_start(len(error_cm)) :], initial=0.0)))),
        lw=1.8,
        zorder=7,
    )
    lines.set_array(error_cm)
    ax.add_collection(lines)
    fig.colorbar(lines, ax=ax, label="quad: tracking error |e| (cm)", shrink=0.8, extend="max")
    ax.plot(*view.quad[0, :2], "o", color="black", ms=4, label="quad start")
    ax.plot(*view.car[0, :2], "o", color="tab:green", ms=5)
    span = np.ptp(view.car[:, :2], axis=0)
    thin = min(span) < 0.15 * max(span)
    if not thin:
        ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)" + ("  (axes not to scale)" if thin else ""))
    ax.set_title(f"{view.label}, seed {view.seed} ({which}): top view")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


@dataclass(frozen=True, eq=False)
class Figure:
    """One benchmark figure to draw to ``path``: Fig. 3 of ``curves``, or Fig. 2 of ``top``."""

    path: Path
    title: str
    curves: tuple[ErrorCurves, ...] = ()
    top: TopView | None = None


def draw(figure: Figure) -> Path:
    """Draw one ``Figure`` (in whichever process); its path."""
    if figure.top is not None:
        top_view_figure(figure.top, figure.path, figure.title)
    else:
        tracking_error_figure(figure.curves, figure.path, figure.title)
    return figure.path


# -- a leaderboard's figure ----------------------------------------------------------------------------------
def leaderboard_figure(
    path: Path, suites: Sequence[str], combinations: Sequence[str], rmse_cm: Mapping[tuple[str, str], Sequence[float]]
) -> None:
    """Each suite's steady RMSE (cm) per combination side by side: a box over the runs (``rmse_cm[suite, label]``:
    median and quartiles, whiskers to the least and the largest), each run a dot, the mean a diamond; a log scale
    when the values span more than a decade. A combination without runs on a suite leaves its place empty."""
    plt = pyplot()
    from matplotlib.patches import Patch

    n = max(len(combinations), 1)
    width = 0.8 / n
    fig, ax = plt.subplots(figsize=(max(6.0, 1.0 + len(suites) * (0.6 + 0.45 * n)), 4.8), dpi=110)
    colors = [f"C{i % 10}" for i in range(len(combinations))]
    every: list[float] = []
    for j, label in enumerate(combinations):
        for i, suite in enumerate(suites):
            values = [v for v in rmse_cm.get((suite, label), ()) if math.isfinite(v)]
            if not values:
                continue
            every += values
            x = i + (j - (n - 1) / 2.0) * width
            box = ax.boxplot(
                [values], positions=[x], widths=0.8 * width, whis=(0, 100), patch_artist=True, showfliers=False
            )
            for patch in box["boxes"]:
                patch.set(facecolor=colors[j], alpha=0.35, edgecolor=colors[j])
            for part in ("whiskers", "caps", "medians"):
                for line in box[part]:
                    line.set(color=colors[j])
            ax.scatter(np.full(len(values), x), values, s=10, color=colors[j], zorder=3)
            ax.scatter([x], [float(np.mean(values))], marker="D", s=22, color="black", zorder=4)
    if every and min(every) > 0 and max(every) > 10 * min(every):
        ax.set_yscale("log")
    else:
        ax.set_ylim(bottom=0.0)
    ax.set_xticks(range(len(suites)), list(suites))
    ax.set_xlim(-0.6, len(suites) - 0.4)
    ax.set_xlabel("suite")
    ax.set_ylabel("steady RMSE (cm), lower is better")
    ax.set_title("Steady RMSE per suite and combination (box: quartiles, whiskers: range, dots: runs, diamond: mean)")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(handles=[Patch(facecolor=c, alpha=0.5, label=lbl) for c, lbl in zip(colors, combinations, strict=True)])
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


# -- a sweep's figures ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Axis:
    """One key of a two-key grid: its dotted name and the tick labels of its values."""

    key: str
    ticks: tuple[str, ...]


def heatmap_figure(
    path: Path, title: str, x: Axis, y: Axis, grid: FloatArray, current: tuple[int, int] | None = None
) -> None:
    """A value per square of a two-key grid (``grid[i, j]`` at ``y.ticks[i]``, ``x.ticks[j]``; NaN: skipped,
    grey), each square annotated, the lowest framed red, ``current`` dashed. ``grid`` has a finite value."""
    plt = pyplot()
    from matplotlib.colors import LogNorm

    fig, ax = plt.subplots(figsize=(1.3 * len(x.ticks) + 2.5, 0.9 * len(y.ticks) + 1.8), constrained_layout=True)
    cmap = plt.get_cmap("viridis_r").with_extremes(bad="0.85")
    finite = grid[np.isfinite(grid)]
    norm = None  # a log scale when one bad cell would wash out the rest
    if finite.min() > 0 and finite.max() > 3 * finite.min():
        norm = LogNorm(finite.min(), finite.max())
    image = ax.imshow(np.ma.masked_invalid(grid), cmap=cmap, norm=norm, origin="lower", aspect="auto")
    best = np.unravel_index(np.nanargmin(grid), grid.shape)
    for i, j in np.ndindex(grid.shape):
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
    if current is not None:
        i, j = current
        ax.add_patch(plt.Rectangle((j - 0.45, i - 0.45), 0.9, 0.9, fill=False, edgecolor="black", ls="--", lw=1.5))
    ax.set_xticks(range(len(x.ticks)), list(x.ticks))
    ax.set_yticks(range(len(y.ticks)), list(y.ticks))
    ax.set_xlabel(x.key)
    ax.set_ylabel(y.key)
    ax.set_title(title, fontsize=10)
    fig.colorbar(image, ax=ax, label="steady RMSE (cm), lower is better")
    fig.savefig(path, dpi=120)
    plt.close(fig)


def pareto_front(points: Sequence[tuple[float, float]]) -> list[int]:
    """Indices of the points no other point beats on both coordinates (both minimized), by the first one."""
    order = sorted(range(len(points)), key=lambda i: points[i])
    front, best = [], math.inf
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def pareto_figure(
    path: Path, title: str, points: Sequence[tuple[float, float]], labels: Sequence[str], current: int | None
) -> None:
    """Steady RMSE (y) against solver p99 (x) for every cell, the Pareto front drawn and its cells named
    (``labels``), the point ``current`` (the scenarios' own values) starred."""
    plt = pyplot()
    front = pareto_front(points)
    fig, ax = plt.subplots(figsize=(8, 5.5), constrained_layout=True)
    ax.scatter([p[0] for p in points], [p[1] for p in points], color="0.6", label="cells")
    ax.plot([points[i][0] for i in front], [points[i][1] for i in front], "o-", color="C3", label="Pareto front")
    named = [(i, 6 if n % 2 == 0 else -13) for n, i in enumerate(front)]  # labels alternate above and below
    if current is not None:
        ax.scatter(*points[current], marker="*", s=220, color="C0", zorder=3, label="the scenarios' own values")
        if current not in front:
            named.append((current, 8))
    middle = (min(p[0] for p in points) + max(p[0] for p in points)) / 2
    for i, dy in named:
        right = points[i][0] > middle  # labels of the right half go to the left of their point
        offset = (-6 if right else 6, dy)
        ha = "right" if right else "left"
        ax.annotate(labels[i], points[i], textcoords="offset points", xytext=offset, ha=ha, fontsize=8)
    ys = [p[1] for p in points]
    if min(ys) > 0 and max(ys) > 10 * min(ys):
        ax.set_yscale("log")
    ax.set_xlabel("solver p99 (ms), mean over runs")
    ax.set_ylabel("steady RMSE (cm), mean over runs")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.savefig(path, dpi=120)
    plt.close(fig)
