"""Throughput of the vector environment: env-steps per second of ``quadtrack/Track-v0``'s native vector env (the
paper's straight scenario, ``sensors`` observation, random ``ctbr`` actions, autoresets included) at N worlds, and
the CPU time of an env-step; with RotorPy installed (the ``[peers]`` extra), RotorPy's ``QuadrotorEnv`` (a vector
env of ``cmd_ctbr``, the same random actions) at the same N, side by side, and the ratio.

    python benchmarks/vec_speed.py                 # N = 1, 16, 64
    python benchmarks/vec_speed.py --envs 64 --seconds 10 --nthread 2

Each measurement runs for about ``--seconds`` of wall time after a warm-up; the rounds of quadtrack and RotorPy are
interleaved. env-steps/s is wall time (what a trainer sees, the machine's load included); the CPU time per env-step
counts every thread of the process (MuJoCo's pool too), "main thread" the calling thread's alone (Python and its
share of the physics), "physics" the process's CPU time inside MuJoCo's batch step. With the cores to itself the
wall time of a step is the calling thread's CPU time (the pool's other threads step their worlds alongside it):
"idle est." is 1e6 / that, an estimate for an idle machine.
"""

from __future__ import annotations

import argparse
import importlib.util
import resource
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "paper" / "straight_1.25.yaml"


def _cpu() -> float:
    """CPU time of the process, every thread (user + system)."""
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def measure(
    step: Callable[[], None], n: int, seconds: float, start: Callable[[], None] | None = None
) -> tuple[float, float, float, int]:
    """Steps ``step`` (one vector step of ``n`` envs) for ``seconds`` after a warm-up (``start`` called between
    them): env-steps/s (wall), the CPU us per env-step of the process (every thread) and of the calling thread, and
    the env-steps measured."""
    for _ in range(20):  # warm up
        step()
    if start is not None:
        start()
    wall0, cpu0, thread0, done = time.perf_counter(), _cpu(), time.thread_time(), 0
    while True:
        for _ in range(10):
            step()
        done += 10
        wall = time.perf_counter() - wall0
        if wall >= seconds:
            break
    cpu, thread = _cpu() - cpu0, time.thread_time() - thread0
    return done * n / wall, cpu / (done * n) * 1e6, thread / (done * n) * 1e6, done * n


def quadtrack_step(n: int, nthread: int | None, seed: int) -> tuple[Callable[[], None], Callable[[], None]]:
    import gymnasium as gym

    import quadtrack.envs.track  # noqa: F401 (registers the id)

    env = gym.make_vec(
        "quadtrack/Track-v0",
        num_envs=n,
        vectorization_mode="vector_entry_point",
        scenario=str(SCENARIO),
        action="ctbr",
        nthread=nthread,
    )
    env.reset(seed=seed)
    env.action_space.seed(seed)
    resets, physics = [0], [0.0]
    batch = env.unwrapped.worlds.batch  # type: ignore[attr-defined]
    physics_step = batch.step

    def timed(*args: object, **kwargs: object) -> None:  # MuJoCo's share: the process's CPU time in the call
        start = _cpu()
        physics_step(*args, **kwargs)
        physics[0] += _cpu() - start

    batch.step = timed

    def step() -> None:
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        resets[0] += int(np.count_nonzero(terminated | truncated))

    step.resets = resets  # type: ignore[attr-defined]
    step.physics = physics  # type: ignore[attr-defined]
    return step, env.close


def rotorpy_step(n: int, seed: int) -> tuple[Callable[[], None], Callable[[], None]]:
    import torch
    from rotorpy.learning.quadrotor_environments import make_default_vec_env  # type: ignore[import-untyped,import-not-found,unused-ignore]
    from rotorpy.vehicles.crazyflie_params import quad_params  # type: ignore[import-untyped,import-not-found,unused-ignore]

    torch.set_num_threads(2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        env = make_default_vec_env(n, quad_params, "cmd_ctbr", torch.device("cpu"))
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)

    def step() -> None:
        env.step(rng.uniform(-1.0, 1.0, (n, 4)).astype(np.float32))

    return step, env.close


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--envs", type=int, nargs="+", default=[1, 16, 64], help="the numbers of worlds N")
    parser.add_argument("--seconds", type=float, default=5.0, help="wall time of each measurement")
    parser.add_argument("--rounds", type=int, default=1, help="interleaved rounds (the median is printed)")
    parser.add_argument("--nthread", type=int, default=None, help="MuJoCo's threads (default: min(2, N))")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-peer", action="store_true", help="quadtrack only")
    args = parser.parse_args()
    peer = not args.no_peer and importlib.util.find_spec("rotorpy") is not None
    if not args.no_peer and not peer:
        print("RotorPy is not installed (pip install rotorpy torch stable_baselines3): the peer is skipped")
    elif peer:
        try:
            import stable_baselines3  # noqa: F401
            import torch  # noqa: F401
        except ImportError as exc:
            print(f"RotorPy's QuadrotorEnv needs torch and stable_baselines3 ({exc}): the peer is skipped")
            peer = False
    print(
        f"{'env':<34} {'N':>4} {'env-steps/s':>12} {'CPU us/env-step':>16} {'main thread':>12} {'physics':>8} "
        f"{'idle est.':>10} {'resets':>7}"
    )
    print(f"{'':<34} {'':>4} {'(wall)':>12} {'(all threads)':>16} {'(us)':>12} {'(us)':>8} {'(steps/s)':>10}")
    for n in args.envs:
        ours: list[tuple[float, ...]] = []
        theirs: list[tuple[float, ...]] = []
        resets = 0
        for r in range(args.rounds):
            step, close = quadtrack_step(n, args.nthread, args.seed + r)
            counters = step.physics, step.resets  # type: ignore[attr-defined]

            def zero(counters: tuple[list[float], list[int]] = counters) -> None:
                counters[0][0], counters[1][0] = 0.0, 0

            rate, cpu, thread, measured = measure(step, n, args.seconds, zero)
            resets += counters[1][0]
            close()
            ours.append((rate, cpu, thread, counters[0][0] / measured * 1e6))
            if peer:
                step, close = rotorpy_step(n, args.seed + r)
                theirs.append(measure(step, n, args.seconds)[:3])
                close()
        rate, cpu, thread, physics = (float(np.median([x[i] for x in ours])) for i in (0, 1, 2, 3))
        # idle: the calling thread's CPU time is the wall time when nothing else wants the cores (MuJoCo's other
        # threads step their worlds alongside it)
        print(
            f"{'quadtrack Track-v0 (vector, ctbr)':<34} {n:>4} {rate:>12.0f} {cpu:>16.1f} {thread:>12.1f} "
            f"{physics:>8.1f} {1e6 / thread:>10.0f} {resets:>7}"
        )
        if theirs:
            peer_rate, peer_cpu, peer_thread = (float(np.median([x[i] for x in theirs])) for i in (0, 1, 2))
            print(
                f"{'RotorPy QuadrotorEnv (cmd_ctbr)':<34} {n:>4} {peer_rate:>12.0f} {peer_cpu:>16.1f} "
                f"{peer_thread:>12.1f} {'':>8} {1e6 / peer_thread:>10.0f}"
            )
            print(
                f"{'ratio quadtrack / RotorPy':<34} {n:>4} {rate / peer_rate:>11.1f}x {peer_cpu / cpu:>15.1f}x "
                f"{peer_thread / thread:>11.1f}x {'':>8} {peer_thread / thread:>9.1f}x"
            )


if __name__ == "__main__":
    main()
