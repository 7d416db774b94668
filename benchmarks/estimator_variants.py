"""Every estimator variant on each class of drive, closed loop: steady RMSE, worst steady max, frames refused and
the position ANEES against its 95 % interval. The table behind the README's choice of the default estimator.

Classes: straight (the paper's 1.25 m/s), circle (2.5 m/s), S-curve, stop-and-go (scenarios/hard), traffic (every
scenario in scenarios/traffic, pooled) and the poor camera (5 Hz, 10 cm). RMSE is the mean over the class's runs,
the max the worst run's steady max; ANEES is per scenario, and the class shows the range over its scenarios.

    python benchmarks/estimator_variants.py [--trials 5] [--jobs 2]
"""

from __future__ import annotations

import argparse
import os
from collections import defaultdict

import numpy as np

from quadtrack.paths import SCENARIOS, suite_files
from quadtrack.scenario import load_scenario
from quadtrack.tools.bench import VARIANTS
from quadtrack.tools.report import consistency
from quadtrack.tools.runner import Job, JobResult, execute

CLASSES = {
    "straight": [SCENARIOS / "paper" / "straight_1.25.yaml"],
    "circle": [SCENARIOS / "hard" / "circle_2.5.yaml"],
    "S-curve": [SCENARIOS / "hard" / "s_curve_2.5.yaml"],
    "stop-and-go": [SCENARIOS / "hard" / "stop_and_go.yaml"],
    "traffic": suite_files([SCENARIOS / "traffic"]),
    "poor camera": [SCENARIOS / "hard" / "poor_camera.yaml"],
}
DEFAULT = "imm+model (default)"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--trials", type=int, default=5)
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    variants = {DEFAULT: [], **VARIANTS}
    jobs = []
    for variant, overrides in variants.items():
        for cls, files in CLASSES.items():
            for path in files:
                scenario = load_scenario(path, overrides)
                for trial in range(args.trials):
                    label = f"{variant}|{cls}|{scenario.label}"
                    jobs.append(Job(str(path), tuple(overrides), scenario.seed + trial, trial, label, None))
    runs: dict[str, list[JobResult]] = defaultdict(list)
    for result in execute(jobs, args.jobs):
        runs[result.job.label].append(result)
    print(f"estimator variants, {args.trials} trials per scenario, closed loop (ideal world)")
    print("| variant | " + " | ".join(CLASSES) + " |")
    print("|---|" + "---|" * len(CLASSES))
    for variant in variants:
        cells = []
        for cls in CLASSES:
            labels = [k for k in runs if k.startswith(f"{variant}|{cls}|")]
            ms = [r.metrics for k in labels for r in runs[k]]
            rmse = [m["tracking"]["pos_rmse_steady_m"] for m in ms if m["tracking"]["pos_rmse_steady_m"] is not None]
            worst = [m["tracking"]["pos_err_max_steady_m"] for m in ms if m["tracking"]["pos_err_max_steady_m"]]
            frames = sum(m["camera"]["measurements"] for m in ms)
            refused = sum(m["camera"]["rejected"] for m in ms)
            anees = [c.anees for k in labels if (c := consistency([r.traces.nees for r in runs[k] if r.traces]))]
            bad = sum(m["status"] != "ok" for m in ms)
            nees = (f"{min(anees):.1f}" if len(anees) == 1 else f"{min(anees):.1f}-{max(anees):.1f}") if anees else "-"
            cells.append(
                f"{100 * np.mean(rmse):.1f} / {100 * max(worst):.0f} cm, {100 * refused / max(frames, 1):.1f} %, "
                f"ANEES {nees}" + (f", {bad} not ok" if bad else "")
            )
        print(f"| {variant} | " + " | ".join(cells) + " |")
    trials = max(args.trials, 1)
    print(
        "cells: mean steady RMSE / worst steady max, frames refused, position ANEES (3 dof; a consistent filter's "
        f"trial average lies in [{_interval(trials)}] 95 % of the time)"
    )


def _interval(n: int) -> str:
    from scipy.stats import chi2

    low, high = chi2.ppf([0.025, 0.975], 3 * n) / n
    return f"{low:.2f}, {high:.2f}"


if __name__ == "__main__":
    main()
