"""Benchmark figures (matplotlib, headless): the paper's Fig. 3 and Fig. 2."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from sim.transforms import FloatArray


@dataclass(frozen=True, eq=False)
class ErrorCurves:
    """Tracking-error norms (trials, K) of one scenario at times t (K,)."""

    label: str
    t: FloatArray
    norms: FloatArray


@dataclass(frozen=True, eq=False)
class TopView:
    """One run seen from above: car truth (K, 3), camera frames (N, 4), estimate (K', 3), quad path (K, 3)."""

    label: str
    car: FloatArray
    measurements: FloatArray
    estimate: FloatArray
    quad: FloatArray


def tracking_error_figure(curves: Sequence[ErrorCurves], path: Path, title: str) -> None:
    """Fig. 3: mean |e(t)| with a +-1 std band over the trials, one curve per scenario."""
    fig, ax = plt.subplots(figsize=(8, 4.5), dpi=120)
    for c in curves:
        mean, std = c.norms.mean(axis=0), c.norms.std(axis=0)
        (line,) = ax.plot(c.t, mean, label=f"{c.label} ({c.norms.shape[0]} trials)", lw=1.6)
        ax.fill_between(c.t, np.maximum(mean - std, 1e-4), mean + std, color=line.get_color(), alpha=0.25, lw=0)
    ax.set_yscale("log")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("position tracking error |e| (m)")
    ax.set_title(title)
    ax.axhline(0.10, color="0.5", ls="--", lw=0.8)
    ax.text(ax.get_xlim()[1], 0.10, " settle band 0.10 m", va="bottom", ha="right", fontsize=8, color="0.4")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


def top_view_figure(view: TopView, path: Path) -> None:
    """Fig. 2: car truth, camera measurements, the estimate and the quad's path, from above."""
    fig, ax = plt.subplots(figsize=(8, 6), dpi=120)
    if len(view.measurements):
        ax.scatter(view.measurements[:, 0], view.measurements[:, 1], s=6, color="0.55", label="camera frames", zorder=2)
    ax.plot(view.car[:, 0], view.car[:, 1], color="tab:green", lw=2.0, label="car (truth)", zorder=3)
    if len(view.estimate):
        ax.plot(view.estimate[:, 0], view.estimate[:, 1], color="tab:pink", lw=1.2, label="estimate", zorder=4)
    ax.plot(view.quad[:, 0], view.quad[:, 1], color="tab:red", lw=1.2, ls="--", label="quadrotor", zorder=5)
    ax.plot(*view.quad[0, :2], "o", color="tab:red", ms=5)
    ax.plot(*view.car[0, :2], "o", color="tab:green", ms=5)
    span = np.ptp(view.car[:, :2], axis=0)
    thin = min(span) < 0.15 * max(span)
    if not thin:
        ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)" + ("  (axes not to scale)" if thin else ""))
    ax.set_title(f"{view.label}: top view")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
