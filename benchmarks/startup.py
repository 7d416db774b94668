"""Start-up: the wall and CPU time of the command-line verbs a newcomer types first, each in a fresh interpreter.

Prints, per command, the median over ``--repeats`` runs of the wall time and of the CPU time (user + system of
the child process). The commands: importing ``quadtrack.loop.build`` (what building a scenario imports),
``quadtrack run`` of a 1 s paper scenario without recording, the same with its Rerun recording, ``quadtrack
check scenarios/paper``, ``quadtrack schema`` and ``quadtrack --help``. Each runs in a fresh temporary folder
(the run's outputs land there). ``--python`` names the interpreters to compare (each with quadtrack installed;
default: this one); their runs are interleaved, so a shared machine's load falls on each alike. Wall times on a
shared machine move with the load; CPU times and the ratios between interpreters much less.

    python benchmarks/startup.py [--repeats 5] [--python PATH ...] [--only run,check]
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

# name -> arguments after `python`
COMMANDS: dict[str, list[str]] = {
    "import": ["-c", "import quadtrack.loop.build"],
    "run": ["-m", "quadtrack", "run", str(SCENARIO), "--set", "duration_s=1", "--no-rrd", "--quiet"],
    "run+rrd": ["-m", "quadtrack", "run", str(SCENARIO), "--set", "duration_s=1", "--quiet"],
    "check": ["-m", "quadtrack", "check", str(PAPER)],
    "schema": ["-m", "quadtrack", "schema"],
    "help": ["-m", "quadtrack", "--help"],
}


def timed(python: str, args: list[str], cwd: str) -> tuple[float, float]:
    """(wall, CPU) seconds of one run of ``python args`` in ``cwd``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run([python, *args], cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode not in (0, 1):  # 1: a run that ended but did not track (a 1 s run never settles)
        raise SystemExit(f"{python} {' '.join(args)} failed ({done.returncode}):\n{done.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--python", action="append", help="an interpreter to time (repeatable; default: this one)")
    parser.add_argument("--only", help="comma-separated names among " + ", ".join(COMMANDS))
    args = parser.parse_args()
    pythons = args.python or [sys.executable]
    names = args.only.split(",") if args.only else list(COMMANDS)
    unknown = sorted(set(names) - set(COMMANDS))
    if unknown:
        parser.error(f"--only: unknown {', '.join(unknown)}")
    env_note = f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}"
    print(f"start-up, medians of {args.repeats} ({env_note}); wall / CPU seconds")
    times: dict[tuple[str, str], list[tuple[float, float]]] = {(n, p): [] for n in names for p in pythons}
    with tempfile.TemporaryDirectory() as cwd:
        for _ in range(args.repeats):
            for name in names:
                for python in pythons:  # interleaved: the same load on each interpreter
                    times[name, python].append(timed(python, COMMANDS[name], cwd))
    width = max(len(n) for n in names)
    for name in names:
        cells = []
        for python in pythons:
            wall = statistics.median(w for w, _ in times[name, python])
            cpu = statistics.median(c for _, c in times[name, python])
            cells.append(f"{wall:6.2f} / {cpu:5.2f}")
        print(f"  {name:<{width}}  " + "   ".join(cells))
    if len(pythons) > 1:
        print("columns: " + "; ".join(pythons))


if __name__ == "__main__":
    main()
