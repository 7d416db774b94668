"""CPU time of ``quadtrack/Track-v0``'s ``reset()``, with the ``sensors`` and the ``estimate`` observation: the
median over ``--repeats`` batches of ``--resets`` resets each (a fresh seed each reset, one short step between
them), after one warm-up reset. The targets (issue 30): 5 ms with ``sensors``, 10 ms with ``estimate``.

    python benchmarks/reset_speed.py [SCENARIO.yaml] [--repeats 5] [--resets 20]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import quadtrack.envs.track  # noqa: F401  (registers the id)
from quadtrack.paths import SCENARIOS

TARGETS_MS = {"sensors": 5.0, "estimate": 10.0}


def reset_ms(env: gym.Env, resets: int, seed0: int) -> float:
    """The mean CPU time of one reset (ms) over ``resets`` resets."""
    action = np.zeros(env.action_space.shape or (4,), dtype=np.float32)
    spent = 0.0
    for i in range(resets):
        t0 = time.process_time()
        env.reset(seed=seed0 + i)
        spent += time.process_time() - t0
        env.step(action)
    return 1e3 * spent / resets


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scenario", nargs="?", type=Path, default=SCENARIOS / "paper" / "straight_1.25.yaml")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--resets", type=int, default=20)
    args = parser.parse_args()
    envs = {
        mode: gym.make("quadtrack/Track-v0", scenario=args.scenario, observation=mode, action="ctbr")
        for mode in TARGETS_MS
    }
    for env in envs.values():
        env.reset(seed=0)
    samples: dict[str, list[float]] = {mode: [] for mode in envs}
    for r in range(args.repeats):  # the two modes interleaved
        for mode, env in envs.items():
            samples[mode].append(reset_ms(env, args.resets, 1000 * (r + 1)))
    print(f"Track-v0 reset(), CPU time, median of {args.repeats} x {args.resets} resets ({args.scenario.name})")
    print("| observation | reset (ms) | target (ms) |")
    print("| --- | --- | --- |")
    for mode, values in samples.items():
        print(f"| {mode} | {statistics.median(values):.2f} | {TARGETS_MS[mode]:g} |")


if __name__ == "__main__":
    main()
