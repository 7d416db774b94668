"""Regenerate the figures the README shows: ``python docs/make_figures.py [NAME ...]`` (default: all of them).

- ``demo.png``: ``quadtrack render scenarios/demo.yaml --time 8.5 --out docs/demo.png`` (MuJoCo offscreen; runs
  anywhere quadtrack does).
- ``recording_*.png``: the scenario's default recording (``quadtrack run SCENARIO --rrd ...``) as rerun's web viewer
  shows it at the end of the run, screenshot by ``rrd_shot.sh VENV FILE.rrd OUT.png WAIT_MS`` in headless Chromium.
  That tool is not part of this repository: give its path in ``RRD_SHOT`` (default
  ``../shared/tools/viewer/rrd_shot.sh`` from the repository's root); it needs Chromium, set up once with
  ``apt-get update && apt-get install -y --no-install-recommends chromium fonts-dejavu-core``. Without either the
  script says so and skips the screenshots (the exit code stays 0: a CI machine without them is not an error).

``--list`` prints each figure's commands without running them. Run from anywhere; paths are the repository's.
Exit codes: 0 every figure asked for was made or skipped for a missing tool, 1 a command failed, 2 an unknown NAME.
"""

from __future__ import annotations

import argparse
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
DEFAULT_RRD_SHOT = ROOT.parent / "shared" / "tools" / "viewer" / "rrd_shot.sh"  # the shared material beside it
SETUP = "apt-get update && apt-get install -y --no-install-recommends chromium fonts-dejavu-core"
WAIT_MS = 40000  # the viewer's plots fill within this on a busy 2-core machine (rrd_shot.sh's README)


@dataclass(frozen=True)
class Render:
    """A MuJoCo picture of a scenario at a time (``quadtrack render``)."""

    scenario: str
    time_s: float

    def commands(self, out: Path, _tmp: Path) -> list[list[str]]:
        return [["quadtrack", "render", self.scenario, "--time", f"{self.time_s:g}", "--out", str(out)]]


@dataclass(frozen=True)
class Recording:
    """A screenshot of a scenario's default recording in rerun's web viewer, at the end of the run."""

    scenario: str

    def commands(self, out: Path, tmp: Path) -> list[list[str]]:
        rrd = tmp / (Path(self.scenario).stem + ".rrd")
        return [
            ["quadtrack", "run", self.scenario, "--rrd", str(rrd), "--quiet"],
            ["bash", str(rrd_shot()), sys.prefix, str(rrd), str(out), str(WAIT_MS)],
        ]


FIGURES: dict[str, Render | Recording] = {
    "demo.png": Render("scenarios/demo.yaml", 8.5),
    "recording_paper_straight_1.25.png": Recording("scenarios/paper/straight_1.25.yaml"),
    "recording_hard_circle_2.5.png": Recording("scenarios/hard/circle_2.5.yaml"),
    "recording_landing_14.png": Recording("scenarios/landing/straight_14.yaml"),
    "recording_grasp_8.png": Recording("scenarios/grasp/straight_8.yaml"),
    "recording_vision_camera.png": Recording("scenarios/vision/straight_1.25.yaml"),
}


def rrd_shot() -> Path:
    return Path(os.environ.get("RRD_SHOT", str(DEFAULT_RRD_SHOT)))


def screenshots_missing() -> str | None:
    """Why the recording screenshots cannot be taken here, or None."""
    tool = rrd_shot()
    if not tool.is_file():
        return f"no screenshot tool at {tool} (set RRD_SHOT to rrd_shot.sh's path)"
    if shutil.which("chromium") is None:
        return f"Chromium is not installed (set it up once: {SETUP})"
    return None


def quadtrack_command(command: list[str]) -> list[str]:
    """``quadtrack ...`` as this interpreter's module, so the script needs no activated venv."""
    return [sys.executable, "-m", "quadtrack", *command[1:]] if command[0] == "quadtrack" else command


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python docs/make_figures.py", description="Regenerate the README's figures under docs/."
    )
    parser.add_argument("names", nargs="*", metavar="NAME", help=f"figures to make (default all: {', '.join(FIGURES)})")
    parser.add_argument("--list", action="store_true", help="print each figure's commands, run nothing")
    args = parser.parse_args(argv)
    unknown = [n for n in args.names if n not in FIGURES]
    if unknown:
        print(f"make_figures: no figure {', '.join(unknown)} (known: {', '.join(FIGURES)})", file=sys.stderr)
        return 2
    names = args.names or list(FIGURES)
    missing = screenshots_missing()
    failed = 0
    with tempfile.TemporaryDirectory(prefix="quadtrack-figures-") as tmp:
        for name in names:
            figure = FIGURES[name]
            out = (DOCS / name).relative_to(ROOT)
            commands = figure.commands(out, Path(tmp))
            if args.list:
                print(f"{name}:")
                for command in commands:
                    print("  " + shlex.join(command))
                continue
            if isinstance(figure, Recording) and missing is not None:
                print(f"{name}: skipped: {missing}")
                continue
            print(f"{name}: {' && '.join(shlex.join(c) for c in commands)}", flush=True)
            for command in commands:
                if subprocess.run(quadtrack_command(command), cwd=ROOT).returncode != 0:
                    print(f"{name}: FAILED: {shlex.join(command)}", file=sys.stderr)
                    failed += 1
                    break
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
