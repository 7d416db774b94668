"""Speed of the whole loop on one process: prints, in one run, the wall time of the full loop with Rerun
recording (the file written), the same loop without recording, and MuJoCo physics alone for the same
simulated time (stepped as the loop steps it, one call per control period), the ratio of the loop to MuJoCo,
and the per-stage breakdown. Medians over ``--repeats`` runs. This is a shared 2-core virtual machine:
figures move by +-30 % between runs minutes apart, the ratios much less.

    python benchmarks/loop_speed.py [SCENARIO.yaml] [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import mujoco

from quadtrack.loop.build import build
from quadtrack.loop.closed_loop import STAGES
from quadtrack.loop.recording import RerunRecorder
from quadtrack.paths import SCENARIOS
from quadtrack.scenario import load_scenario
from quadtrack.world.scene import World, load_model


def physics_only(physics_hz: int, control_hz: int, seconds: float) -> float:
    world = World(load_model(physics_hz))
    world.set_contacts(False)  # as the plant steps a quad flying clear of the car and the floor
    per_control = physics_hz // control_hz
    periods = round(seconds * control_hz)
    t0 = time.perf_counter()
    for _ in range(periods):
        mujoco.mj_step(world.model, world.data, per_control)
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scenario", nargs="?", type=Path, default=SCENARIOS / "paper" / "straight_1.25.yaml")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    scenario = load_scenario(args.scenario)
    full, bare, phys, builds = [], [], [], []
    stages: dict[str, list[float]] = {s: [] for s in STAGES}
    med = statistics.median
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeats):
            recorder = RerunRecorder(Path(tmp) / f"run{i}.rrd", "speed")
            t0 = time.perf_counter()
            parts = build(scenario)
            t1 = time.perf_counter()
            _, outcome = parts.run(recorder)
            full.append(time.perf_counter() - t1)
            builds.append(t1 - t0)
            for s in STAGES:
                stages[s].append(outcome.stage_s[s])
            parts = build(scenario)
            t0 = time.perf_counter()
            parts.run()
            bare.append(time.perf_counter() - t0)
            phys.append(physics_only(scenario.rates_hz.physics, scenario.rates_hz.control, scenario.duration_s))
    sim_s = scenario.duration_s
    print(
        f"loop speed: {scenario.label}, {sim_s:g} s simulated, median of {args.repeats} runs; building the "
        f"parts (model, MPC matrices, OSQP setup) takes {med(builds):.3f} s more and is not included"
    )
    print(f"{'':34s}{'wall s':>9s}{'x real time':>13s}")
    for label, values in (
        ("full loop with recording", full),
        ("full loop, no recording", bare),
        ("MuJoCo physics alone", phys),
    ):
        print(f"{label:34s}{med(values):9.3f}{sim_s / med(values):13.1f}")
    print(f"the loop with recording takes {med(full) / med(phys):.0f}x the time of MuJoCo alone")
    print("per-stage wall time of the recorded run (s):")
    total = sum(med(v) for v in stages.values())
    for s in STAGES:
        print(f"  {s:14s}{med(stages[s]):8.3f}  {100 * med(stages[s]) / total:5.1f} %")


if __name__ == "__main__":
    main()
