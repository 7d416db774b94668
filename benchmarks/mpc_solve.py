"""The MPC's QP solvers side by side (``mpc.solver``: OSQP, DAQP, ProxQP) on the same problem sequences.

Each sequence is recorded once from a closed-loop run flown with the default solver (OSQP): every
``LinearMPC.solve`` call's state, reference and disturbance. The same calls are then replayed through a fresh
``LinearMPC`` for each solver, which builds the same QP (q, l, u, relinearizations) and warm starts from its own
previous solution, as in a run. The sequences: the paper bench's transient (the first ``--paper-seconds`` of
scenarios/paper/straight_1.25.yaml, where the rotors sit at their limits), and the aggressive suite
(scenarios/aggressive/, or ``--aggressive`` files; with the perfect prediction, ``estimator.kind: paper``,
``inputs: known``, so that the states are the controller's own; without the suite, scenarios/hard/accel_14.yaml
and a car turning at 0.9 g).

Printed per solver and sequence: median, p99 and max of the solve time (the QP solver's call alone; ``ms all``
adds building q/l/u and the plan, the MPC's whole solve), not-solved count, iterations (median, max: ADMM
iterations, DAQP's active-set changes, ProxQP's inner iterations), and the largest difference of the first input
from the exact solution's (``du exact``, N or N m: OSQP at 1e-8 with polishing). Times are the thread's CPU time,
medians of ``--repeats`` replays, the solvers interleaved (their order turned each repeat); one BLAS/OpenMP
thread. ``--synthetic`` runs the older OSQP-only study instead (a synthetic transient on the MPC's own model, its
iteration histogram and two variants).

    python benchmarks/mpc_solve.py [--repeats 5] [--paper-seconds 4] [--aggressive FILE ...] [--synthetic]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS"):
    os.environ[_var] = "1"  # before numpy (and proxsuite's OpenMP) load

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import itertools  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402

from quadtrack.contracts import Airframe, Reference  # noqa: E402
from quadtrack.control import qp  # noqa: E402
from quadtrack.control.linear_model import ATT, POS, STATE_DIM  # noqa: E402
from quadtrack.control.mpc import LinearMPC, MPCConfig  # noqa: E402
from quadtrack.paths import SCENARIOS  # noqa: E402

PERFECT = ["estimator.kind=paper", "estimator.inputs=known"]
_clock = time.thread_time  # CPU time, as the MPC's own figures: another process's preemption is not the solver's


@dataclasses.dataclass
class Sequence:
    """The MPC calls of one run: its airframe, config and control period, and per call the state, the reference
    and the disturbance (``None`` for a reset: the next solve starts cold)."""

    name: str
    airframe: Airframe
    config: MPCConfig
    dt: float
    calls: list[tuple[np.ndarray, Reference, np.ndarray | None] | None]


def record(path: Path, overrides: list[str], name: str) -> Sequence:
    """Fly the scenario with its own (OSQP) MPC and keep every call of ``LinearMPC.solve``."""
    from quadtrack.loop.build import build
    from quadtrack.scenario import load_scenario

    calls: list[tuple[np.ndarray, Reference, np.ndarray | None] | None] = []
    seen: list[LinearMPC] = []
    solve, reset = LinearMPC.solve, LinearMPC.reset

    def recording_solve(self: LinearMPC, x: Any, reference: Reference, disturbance: Any = None) -> Any:
        if not seen:
            seen.append(self)
        ref = Reference(
            np.array(reference.positions, dtype=float),
            np.array(reference.velocities, dtype=float),
            np.array(reference.yaw, dtype=float),
            np.array(reference.floor_m, dtype=float),
        )
        d = None if disturbance is None else np.array(disturbance, dtype=float)
        calls.append((np.array(x, dtype=float), ref, d))
        return solve(self, x, reference, disturbance)

    def recording_reset(self: LinearMPC) -> None:
        calls.append(None)
        reset(self)

    LinearMPC.solve, LinearMPC.reset = recording_solve, recording_reset  # type: ignore[method-assign]
    try:
        build(load_scenario(path, overrides)).run()
    finally:
        LinearMPC.solve, LinearMPC.reset = solve, reset  # type: ignore[method-assign]
    mpc = seen[0]
    return Sequence(name, mpc.airframe, mpc.config, mpc.dt, calls)


@dataclasses.dataclass
class Replay:
    qp_s: np.ndarray  # the QP solver's call per solve
    all_s: np.ndarray  # the MPC's whole solve
    iterations: np.ndarray
    not_solved: int
    first_inputs: np.ndarray  # (solves, 4): the wrench deviation applied


def replay(seq: Sequence, solver: qp.SolverName, settings: dict[str, Any] | None = None) -> Replay:
    config = dataclasses.replace(seq.config, solver=solver, **(settings or {}))
    mpc = LinearMPC(seq.airframe, config, seq.dt)
    backend = mpc._solver
    inner = backend.solve
    qp_times: list[float] = []

    def timed() -> qp.QPResult:
        t0 = _clock()
        res = inner()
        qp_times.append(_clock() - t0)
        return res

    backend.solve = timed  # type: ignore[method-assign]
    all_times, iters, inputs = [], [], []
    for call in seq.calls:
        if call is None:
            mpc.reset()
            continue
        t0 = _clock()
        res = mpc.solve(*call)
        all_times.append(_clock() - t0)
        iters.append(res.iterations)
        inputs.append(res.wrench - mpc.allocator.hover_wrench)
    return Replay(np.array(qp_times), np.array(all_times), np.array(iters), mpc.not_solved, np.array(inputs))


EXACT = qp.OSQPSettings(eps_abs=1e-8, eps_rel=1e-8, max_iter=100_000, polishing=True)  # the reference solutions

# solvers and variants measured: (label, mpc.solver, MPCConfig fields replaced)
VARIANTS: list[tuple[str, qp.SolverName, dict[str, Any]]] = [
    ("osqp", "osqp", {}),
    ("daqp", "daqp", {}),
    ("proxqp", "proxqp", {}),
    ("proxqp sparse", "proxqp", {"proxqp": qp.ProxQPSettings(dense=False)}),
]


def _row(name: str, label: str, rs: list[Replay], exact: np.ndarray) -> str:
    """One line of the table: ``rs`` the repeats of one solver on one sequence (or on sequences pooled)."""
    ms = lambda a, q: float(np.percentile(a, q) * 1e3) if a.size else float("nan")  # noqa: E731
    med = statistics.median
    stats = [med(ms(x.qp_s, q) for x in rs) for q in (50, 99, 100)]
    every = [med(ms(x.all_s, q) for x in rs) for q in (50, 99)]
    it = rs[0].iterations
    du = float(np.abs(rs[0].first_inputs - exact).max())
    return (
        f"{name:30s}{label:15s}{it.size:7d}{stats[0]:10.3f}{stats[1]:8.3f}{stats[2]:8.2f}"
        f"{every[0]:7.3f}/{every[1]:7.3f}{max(x.not_solved for x in rs):7d}"
        f"{np.median(it):5.0f}/{it.max():4d}{du:10.2g}"
    )


def _pooled(parts: list[list[Replay]]) -> list[Replay]:
    """Each repeat's replays of several sequences as one replay (their solves together)."""
    cat = np.concatenate
    return [
        Replay(
            cat([p.qp_s for p in rep]),
            cat([p.all_s for p in rep]),
            cat([p.iterations for p in rep]),
            sum(p.not_solved for p in rep),
            cat([p.first_inputs for p in rep]),
        )
        for rep in zip(*parts, strict=True)
    ]


def compare(sequences: list[Sequence], repeats: int, variants: list[tuple[str, qp.SolverName, dict[str, Any]]]) -> None:
    """The table: each sequence, then the sequences after the first pooled (the aggressive suite)."""
    print(
        f"{'sequence':30s}{'solver':15s}{'solves':>7s}{'median ms':>10s}{'p99 ms':>8s}{'max ms':>8s}{'ms all':>15s}"
        f"{'failed':>7s}{'iters':>10s}{'du exact':>10s}"
    )
    every: dict[str, list[list[Replay]]] = {label: [] for label, _, _ in variants}
    exacts = []
    for seq in sequences:
        runs: dict[str, list[Replay]] = {label: [] for label, _, _ in variants}
        for r in range(repeats):
            turn = r % len(variants)
            for label, solver, settings in variants[turn:] + variants[:turn]:
                runs[label].append(replay(seq, solver, settings))
        exacts.append(replay(seq, "osqp", {"osqp": EXACT}).first_inputs)
        for label, _, _ in variants:
            every[label].append(runs[label])
            print(_row(seq.name, label, runs[label], exacts[-1]))
    if len(sequences) > 2:
        name = f"aggressive, {len(sequences) - 1} pooled"  # every sequence but the paper's
        for label, _, _ in variants:
            print(_row(name, label, _pooled(every[label][1:]), np.concatenate(exacts[1:])))


def sequences(args: argparse.Namespace) -> list[Sequence]:
    paper = SCENARIOS / "paper" / "straight_1.25.yaml"
    out = [record(paper, [f"duration_s={args.paper_seconds}"], f"paper-1.25 first {args.paper_seconds:g} s")]
    files = args.aggressive or sorted((SCENARIOS / "aggressive").glob("*.yaml"))
    if files:
        for f in files:
            out.append(record(Path(f), PERFECT, f"{Path(f).parent.name}/{Path(f).stem}"))
    else:  # the aggressive suite's stand-ins: 14 m/s, and a 10 m/s car turning at 50 deg/s (0.9 g)
        hard = SCENARIOS / "hard" / "accel_14.yaml"
        out.append(record(hard, PERFECT, "hard/accel_14"))
        turn = ["car.program=[{until_s: 5, accel_mps2: 2}, {until_s: 12, yaw_rate_dps: 50}]", "mpc.tilt_limit_deg=50"]
        out.append(record(hard, [*PERFECT, "duration_s=12", *turn], "turn 10 m/s at 0.9 g"))
    return out


# -- the older OSQP-only study on a synthetic transient (--synthetic) ------------------------------------------
def transient(mpc: LinearMPC, solves: int, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, float]:
    """A car at 2 m/s starting 4 m ahead of the quad, turning after 8 s; the quad starts at rest."""
    P = mpc.P
    x = np.zeros(STATE_DIM)
    x[POS] = (-1.0, 0.5, 1.5)
    car = np.array([3.0, 0.0, 0.0])
    yaw, speed = 0.0, 2.0
    times, iters, floor_times = [], [], []
    max_tilt = 0.0
    offsets = np.arange(1, P + 1) * dt
    for k in range(solves):
        t = k * dt
        yaw_rate = 0.4 if t > 8.0 else 0.0
        heading = yaw + yaw_rate * offsets
        ref_pos = np.stack(
            [
                car[0] + speed * np.cumsum(np.cos(heading)) * dt,
                car[1] + speed * np.cumsum(np.sin(heading)) * dt,
                np.full(P, 1.0),
            ],
            axis=1,
        )
        ref_vel = np.stack([speed * np.cos(heading), speed * np.sin(heading), np.zeros(P)], axis=1)
        ref = Reference(ref_pos, ref_vel, np.zeros(P), np.full(P, 0.35))
        t0 = _clock()
        res = mpc.solve(x, ref)
        times.append(_clock() - t0)
        iters.append(res.iterations)
        t0 = _clock()
        mpc.unconstrained(x, ref)
        floor_times.append(_clock() - t0)
        x = mpc.model.a @ mpc.model.deviation(x) + mpc.model.b @ (res.wrench - mpc.allocator.hover_wrench)
        max_tilt = max(max_tilt, float(np.max(np.abs(x[ATT][:2]))))
        car += speed * np.array([np.cos(yaw), np.sin(yaw), 0.0]) * dt
        yaw += yaw_rate * dt
    return np.array(times), np.array(iters), np.array(floor_times), mpc.not_solved, max_tilt


EDGES = (0, 5, 10, 25, 50, 100, 200, 500, 1000, 5000)  # past 1000: a solve carried on past max_iter


def measure(config: MPCConfig, airframe: Airframe, solves: int, repeats: int, dt: float) -> dict[str, Any]:
    runs = [transient(LinearMPC(airframe, config, dt), solves, dt) for _ in range(repeats)]
    pct = lambda a, q: float(np.percentile(a, q) * 1e3)  # noqa: E731
    med = statistics.median
    iters = runs[0][1]
    return {
        "osqp": [med(pct(r[0], q) for r in runs) for q in (50, 99, 100)],
        "floor": [med(pct(r[2], q) for r in runs) for q in (50, 99, 100)],
        "iters": iters,
        "not_solved": max(r[3] for r in runs),
        "tilt": runs[0][4],
    }


def synthetic(args: argparse.Namespace) -> None:
    from quadtrack.world.scene import load_model, read_airframe

    airframe = read_airframe(load_model(500))
    dt = 0.02
    config = MPCConfig()
    m = measure(config, airframe, args.solves, args.repeats, dt)
    print(
        f"MPC solve benchmark: P={config.horizon} M={config.control_horizon}, {args.solves} solves, median of "
        f"{args.repeats} runs, tilt limit {config.tilt_limit_deg} deg (max reached {np.degrees(m['tilt']):.1f} deg)"
    )
    iters = m["iters"]
    print(f"{'':28s}{'median ms':>10s}{'p99 ms':>10s}{'max ms':>10s}{'iters med':>10s}{'iters max':>10s}")
    print(
        f"{'OSQP (q/l/u + solve)':28s}"
        + "".join(f"{v:10.3f}" for v in m["osqp"])
        + f"{np.median(iters):10.0f}{iters.max():10d}"
    )
    print(f"{'unconstrained closed form':28s}" + "".join(f"{v:10.3f}" for v in m["floor"]) + f"{'-':>10s}{'-':>10s}")
    print(f"not solved: {m['not_solved']} of {args.solves}")
    variants = {
        "default": m,
        "no shifted warm start": measure(
            dataclasses.replace(config, osqp=dataclasses.replace(config.osqp, shift_warm_start=False)),
            airframe,
            args.solves,
            1,
            dt,
        ),
        "control horizon 5": measure(dataclasses.replace(config, control_horizon=5), airframe, args.solves, 1, dt),
    }
    bins = [f"{lo + 1}-{hi}" for lo, hi in itertools.pairwise(EDGES)]
    print("iterations per solve (count of solves):")
    print(f"{'':24s}" + "".join(f"{b:>10s}" for b in bins) + f"{'p99 ms':>9s}{'unsolved':>9s}")
    for name, v in variants.items():
        counts, _ = np.histogram(v["iters"], bins=np.array(EDGES) + 0.5)
        print(f"{name:24s}" + "".join(f"{c:10d}" for c in counts) + f"{v['osqp'][1]:9.3f}{v['not_solved']:9d}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--paper-seconds", type=float, default=4.0, help="the paper run's transient (s)")
    parser.add_argument("--aggressive", nargs="*", type=Path, help="scenario files (default: scenarios/aggressive)")
    parser.add_argument("--solvers", default=",".join(label for label, _, _ in VARIANTS), help="labels to run")
    parser.add_argument("--synthetic", action="store_true", help="the older OSQP-only study")
    parser.add_argument("--solves", type=int, default=1000, help="--synthetic: solves of the transient")
    args = parser.parse_args()
    if args.synthetic:
        synthetic(args)
        return
    wanted = args.solvers.split(",")
    variants = [v for v in VARIANTS if v[0] in wanted and qp.installed(v[1])]
    missing = [v[0] for v in VARIANTS if v[0] in wanted and not qp.installed(v[1])]
    if missing:
        print(f"not installed (skipped): {', '.join(missing)}; {qp.EXTRA_HINT}")
    seqs = sequences(args)
    print(
        f"QP solvers on recorded MPC sequences: P={seqs[0].config.horizon} M={seqs[0].config.control_horizon}, "
        f"median of {args.repeats} replays, solvers interleaved, one thread"
    )
    compare(seqs, args.repeats, variants)


if __name__ == "__main__":
    main()
