"""Start-up: the CPU and wall time of the command-line verbs a newcomer types first, each in a fresh interpreter.

Prints, per command, the median over ``--repeats`` runs of the CPU time (user + system of the child process) and
of the wall time, beside the command's target (wall seconds on an idle 2-core machine), as the rows of the
README's speed table. The commands: importing ``quadtrack.loop.build`` (what building a scenario imports),
``quadtrack run`` of a 1 s paper scenario without recording, the same with its Rerun recording, ``quadtrack
check scenarios/paper``, ``quadtrack schema`` and ``quadtrack --help``. Each runs in a fresh temporary folder
(the run's outputs land there).

Python's bytecode cache is warm, as in an installed package: each interpreter writes its cache into a temporary
folder (``PYTHONPYCACHEPREFIX``) in one untimed run of each command first. ``--no-bytecode-cache`` keeps the
environment as it is (with ``PYTHONDONTWRITEBYTECODE`` set, every run compiles every module it imports).

``--python`` names the interpreters to compare (each with quadtrack installed; default: this one), ``--label``
their columns' names; their runs are interleaved, so a shared machine's load falls on each alike. Wall times on a
shared machine move with the load; CPU times and the ratios between interpreters much less.

    python benchmarks/startup.py [--repeats 5] [--python PATH --label NAME ...] [--only run,check]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "scenarios" / "paper"
SCENARIO = PAPER / "straight_1.25.yaml"

# name -> (arguments after `python`, the target wall time in seconds on an idle 2-core machine or None)
COMMANDS: dict[str, tuple[list[str], float | None]] = {
    "import": (["-c", "import quadtrack.loop.build"], None),
    "run": (["-m", "quadtrack", "run", str(SCENARIO), "--set", "duration_s=1", "--no-rrd", "--quiet"], 1.0),
    "run+rrd": (["-m", "quadtrack", "run", str(SCENARIO), "--set", "duration_s=1", "--quiet"], None),
    "check": (["-m", "quadtrack", "check", str(PAPER)], 0.5),
    "schema": (["-m", "quadtrack", "schema"], 0.5),
    "help": (["-m", "quadtrack", "--help"], 0.5),
}
DESCRIBED = {
    "import": "`import quadtrack.loop.build`",
    "run": "`quadtrack run` (1 s paper scenario, `--no-rrd`)",
    "run+rrd": "`quadtrack run` (1 s, recorded)",
    "check": "`quadtrack check scenarios/paper`",
    "schema": "`quadtrack schema`",
    "help": "`quadtrack --help`",
}


def timed(python: str, args: list[str], cwd: str, env: dict[str, str]) -> tuple[float, float]:
    """(CPU, wall) seconds of one run of ``python args`` in ``cwd``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run(
        [python, *args], cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
    )
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode not in (0, 1):  # 1: a run that ended but did not track (a 1 s run never settles)
        raise SystemExit(f"{python} {' '.join(args)} failed ({done.returncode}):\n{done.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, wall


def environments(pythons: list[str], cache_root: str | None) -> dict[str, dict[str, str]]:
    """Each interpreter's environment: this one's, with its own bytecode cache folder under ``cache_root``."""
    envs = {}
    for i, python in enumerate(pythons):
        env = dict(os.environ)
        if cache_root is not None:
            env.pop("PYTHONDONTWRITEBYTECODE", None)
            env["PYTHONPYCACHEPREFIX"] = str(Path(cache_root) / f"python{i}")
        envs[python] = env
    return envs


def table(names: list[str], pythons: list[str], labels: list[str], times: dict[tuple[str, str], list]) -> str:
    """The README's rows: command, target, and per interpreter the median CPU and wall seconds."""
    head = ["command", "target (wall, idle)"]
    for label in labels:
        head += [f"CPU s ({label})", f"wall s ({label})"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name in names:
        target = COMMANDS[name][1]
        cells = [DESCRIBED[name], "-" if target is None else f"<= {target:.1f} s"]
        for python in pythons:
            cells.append(f"{statistics.median(c for c, _ in times[name, python]):.2f}")
            cells.append(f"{statistics.median(w for _, w in times[name, python]):.2f}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--python", action="append", help="an interpreter to time (repeatable; default: this one)")
    parser.add_argument("--label", action="append", help="the column name of each --python, in order")
    parser.add_argument("--only", help="comma-separated names among " + ", ".join(COMMANDS))
    parser.add_argument(
        "--no-bytecode-cache", action="store_true", help="keep the environment's bytecode setting (no warm cache)"
    )
    args = parser.parse_args()
    pythons = args.python or [sys.executable]
    labels = args.label or [Path(p).parent.parent.name or p for p in pythons]
    if len(labels) != len(pythons):
        parser.error("--label: one per --python")
    names = args.only.split(",") if args.only else list(COMMANDS)
    unknown = sorted(set(names) - set(COMMANDS))
    if unknown:
        parser.error(f"--only: unknown {', '.join(unknown)}")
    cache = "environment's bytecode setting" if args.no_bytecode_cache else "warm bytecode cache"
    print(
        f"start-up, medians of {args.repeats} ({os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}, "
        f"{cache}); CPU and wall seconds"
    )
    times: dict[tuple[str, str], list[tuple[float, float]]] = {(n, p): [] for n in names for p in pythons}
    with tempfile.TemporaryDirectory() as cwd, tempfile.TemporaryDirectory() as cache_root:
        envs = environments(pythons, None if args.no_bytecode_cache else cache_root)
        if not args.no_bytecode_cache:
            for name in names:  # untimed: write each interpreter's bytecode cache
                for python in pythons:
                    timed(python, COMMANDS[name][0], cwd, envs[python])
        for _ in range(args.repeats):
            for name in names:
                for python in pythons:  # interleaved: the same load on each interpreter
                    times[name, python].append(timed(python, COMMANDS[name][0], cwd, envs[python]))
    print(table(names, pythons, labels, times))
    if len(pythons) > 1:
        print("columns: " + "; ".join(f"{label} = {python}" for label, python in zip(labels, pythons, strict=True)))
    print(f"load average after: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
