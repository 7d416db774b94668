"""What each effect of a realistic world costs in tracking error, with the offset-free MPC on and off.

Starting from the ideal paper 1.25 m/s run, the effects of ``preset: realistic`` are added one at a time (rotor
lag, drag, mean wind, gusts, the quad's own noisy state, the camera in the body frame, model error), and each row
is run for ``--trials`` seeds. Then two checks of the offset-free MPC: the steady bias with a 20 % heavier airframe
in a 3 m/s wind, and the recovery from a 5 m/s wind step at t = 10 s (time until the error stays under 10 cm).

    python benchmarks/realism_cost.py [--trials 5] [--jobs 2]
"""

from __future__ import annotations

import argparse
import math
import os
from typing import Any

import numpy as np

from quadtrack.paths import SCENARIOS
from quadtrack.tools.runner import Job, JobResult, execute

PAPER = SCENARIOS / "paper" / "straight_1.25.yaml"
DRAG = "world.drag={linear_nspm: [0.12, 0.12, 0.24], quadratic_nspm2: [0.01, 0.01, 0.02]}"
SENSING = (
    "quad.sensing={rate_hz: 100, latency_s: 0.01, position_sd_m: 0.005, position_drift_sd_m: 0.05, "
    "drift_correlation_s: 10, velocity_sd_mps: 0.03, attitude_sd_rad: 0.01, rate_sd_rps: 0.005}"
)
STEPS = [
    ("ideal (the paper's world)", []),
    ("+ rotor lag 0.03 s", ["quad.rotor_time_constant_s=0.03"]),
    ("+ drag", [DRAG]),
    ("+ mean wind 3 m/s", ["world.wind.mean_mps=[3, 0, 0]"]),
    ("+ gusts 1/1/0.5 m/s", ["world.wind.gust_sd_mps=[1, 1, 0.5]"]),
    ("+ the quad's own noisy state", [SENSING]),
    ("+ camera in the body frame", ["camera.frame=body"]),
    ("+ model error 20 % (= preset: realistic)", ["quad.model_error={mass: 0.2, inertia: 0.2}"]),
]
BIAS = ["quad.model_error={mass: 0.2}", "world.wind.mean_mps=[3, 0, 0]", DRAG]
WIND_STEP = [
    "preset=realistic",
    "world.wind.mean_mps=[0, 0, 0]",
    "world.wind.changes=[{from_s: 10, mean_mps: [5, 0, 0]}]",
]


def _runs(label: str, overrides: list[str], trials: int) -> list[Job]:
    return [Job(str(PAPER), tuple(overrides), seed, seed, label, None) for seed in range(trials)]


def _cm(ms: list[dict[str, Any]], key: str) -> str:
    values = [100 * m["tracking"][key] for m in ms if m["tracking"][key] is not None]
    return f"{np.mean(values):5.2f} ± {np.std(values):4.2f}" if values else "n/a"


def step_response(result: JobResult, at_s: float = 10.0, window_s: float = 2.0) -> tuple[float, float]:
    """The largest error (m) in the ``window_s`` after the step at ``at_s``, and the error at its end."""
    if result.traces is None:  # the run crashed
        return math.nan, math.nan
    t, norm = result.traces.t, result.traces.norm
    window = (t >= at_s) & (t < at_s + window_s)
    end = int(np.searchsorted(t, at_s + window_s))
    return float(norm[window].max()), float(norm[min(end, len(t) - 1)])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--trials", type=int, default=5)
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    jobs: list[Job] = []
    cumulative: list[str] = []
    for name, extra in STEPS:
        cumulative = cumulative + extra
        for of in ("true", "false"):
            jobs += _runs(f"{name}|{of}", [*cumulative, f"mpc.offset_free={of}"], args.trials)
    for of in ("true", "false"):
        jobs += _runs(f"bias|{of}", [*BIAS, f"mpc.offset_free={of}"], args.trials)
        jobs += _runs(f"step|{of}", [*WIND_STEP, "duration_s=20", f"mpc.offset_free={of}"], args.trials)
    results: dict[str, list[JobResult]] = {}
    for r in execute(jobs, args.jobs):
        results.setdefault(r.job.label, []).append(r)
    metrics = {label: [r.metrics for r in rs] for label, rs in results.items()}
    bad = sorted(
        {
            f"{m['scenario']} seed {m['seed']}: {m['status']}"
            for ms in metrics.values()
            for m in ms
            if m["status"] != "ok"
        }
    )
    print(f"cost of realism on the paper's 1.25 m/s run ({args.trials} trials; steady RMSE and steady bias, cm)")
    print(f"| {'effects (cumulative)':42s} | RMSE offset-free | RMSE without | bias offset-free | bias without |")
    print("|---|---|---|---|---|")
    for name, _ in STEPS:
        on, off = metrics[f"{name}|true"], metrics[f"{name}|false"]
        print(
            f"| {name:42s} | {_cm(on, 'pos_rmse_steady_m')} | {_cm(off, 'pos_rmse_steady_m')} "
            f"| {_cm(on, 'pos_bias_steady_m')} | {_cm(off, 'pos_bias_steady_m')} |"
        )
    for of in ("true", "false"):
        runs = metrics[f"bias|{of}"]
        print(
            f"mass +20 % in a 3 m/s wind (with drag), offset-free {of}: steady bias "
            f"{_cm(runs, 'pos_bias_steady_m')} cm, RMSE {_cm(runs, 'pos_rmse_steady_m')} cm"
        )
    for of in ("true", "false"):
        responses = [step_response(r) for r in results[f"step|{of}"]]
        peaks = ", ".join(f"{100 * p:.1f}" for p, _ in responses)
        ends = ", ".join(f"{100 * e:.1f}" for _, e in responses)
        print(
            f"5 m/s wind step at t = 10 s (realistic world, still air before), offset-free {of}: "
            f"largest error in the 2 s after it {peaks} cm; error 2 s after it {ends} cm (target: within 10 cm)"
        )
    if bad:
        print("runs that did not end ok: " + "; ".join(bad))


if __name__ == "__main__":
    main()
