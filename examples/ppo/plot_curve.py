"""The learning curve of ``train.py``'s run: ``python examples/ppo/plot_curve.py learning_curve.csv OUT.png``.

Two panels over the environment steps: the mean tracking error of the last 200 episodes (their whole length,
the approach included) and the fraction of them that ended at the time limit rather than in a crash or too far
behind."""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def main() -> None:
    if len(sys.argv) != 3:
        sys.exit("usage: plot_curve.py LEARNING_CURVE.csv OUT.png")
    source, out = Path(sys.argv[1]), Path(sys.argv[2])
    with source.open() as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"{source}: no rows")
    steps = [int(r["env_steps"]) / 1e6 for r in rows]
    wall = float(rows[-1]["wall_s"]) / 60.0
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    top.plot(steps, [100.0 * float(r["mean_error_m"]) for r in rows], color="tab:blue")
    top.set_yscale("log")
    top.yaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
    top.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    top.set_yticks([20, 30, 50, 100, 200, 300])
    top.set_ylabel("episode's mean error (cm),\nthe approach included")
    top.grid(True, which="both", alpha=0.3)
    top.set_title(f"PPO on quadtrack's vector env: {steps[-1]:.1f} M steps in {wall:.0f} min (2 cores)")
    bottom.plot(steps, [100.0 * float(r["ok_fraction"]) for r in rows], color="tab:green")
    bottom.set_ylabel("episodes ended ok (%)")
    bottom.set_xlabel("environment steps (millions)")
    bottom.set_ylim(0, 102)
    bottom.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main()
