"""Regenerate the figures of the README and the documentation site: ``python docs/make_figures.py [NAME ...]``.

Without a NAME it makes all of them. Each figure is one or more commands run from the repository's root:

- ``demo.png``: ``quadtrack render`` of ``scenarios/demo.yaml`` (MuJoCo offscreen; runs anywhere quadtrack does).
- ``recording_*.png``: a scenario's default recording (``quadtrack run SCENARIO --rrd ...``) as rerun's web viewer
  shows it at the end of the run. The screenshot tool ``rrd_shot.sh`` takes it in headless Chromium.
- ``leaderboard.png``: the leaderboard's figure, made from the committed results ``docs/data/leaderboard.jsonl``.
- ``ppo_learning_curve.png``: the learned baseline's learning curve (``examples/ppo/plot_curve.py``), from the
  committed log of its training, ``examples/ppo/learning_curve.csv``.
- ``sweep_horizons``: the horizons sweep (``benchmarks/sweeps/horizons.yaml``): its summary, heat map and Pareto
  plot. It needs the ``[sweep]`` extra (Ray).
- ``site_home.png``: the documentation site's home page in headless Chromium (``docs/site_check.py``, which also
  opens every page and fails on a console error). It needs mkdocs (the ``[docs]`` extra).

The screenshot tool is not part of this repository. ``RRD_SHOT`` gives its path; the default is
``../shared/tools/viewer/rrd_shot.sh`` from the repository's root. It needs Chromium, set up once with
``apt-get update && apt-get install -y --no-install-recommends chromium fonts-dejavu-core``. Without either, the
script says so and skips the screenshots. A missing tool is no error: the exit code stays 0.

Each figure made is recorded in ``docs/figures.json``: its commands, the hashes of the repository's files they
read, the hashes of what they wrote and the commit they were made at. ``tests/test_site.py`` fails when a
figure's commands or inputs changed but the figure was not made again.

``--list`` prints each figure's commands without running them. Run it from anywhere: paths are the repository's.
Exit codes: 0 every figure asked for was made or skipped for a missing tool, 1 a command failed, 2 an unknown NAME.
"""

from __future__ import annotations

import argparse
import hashlib
import json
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
MANIFEST = DOCS / "figures.json"
DEFAULT_RRD_SHOT = Path("..") / "shared" / "tools" / "viewer" / "rrd_shot.sh"  # from the repository's root
SETUP = "apt-get update && apt-get install -y --no-install-recommends chromium fonts-dejavu-core"
WAIT_MS = 150000  # the viewer ingests the recording within this on a 2-core machine busy with other jobs
TMP = Path("{tmp}")  # the temporary directory's place in a recorded command


@dataclass(frozen=True)
class Render:
    """A MuJoCo picture of a scenario at a time (``quadtrack render``)."""

    scenario: str
    time_s: float
    needs_browser = False

    def commands(self, out: Path, _tmp: Path) -> list[list[str]]:
        return [["quadtrack", "render", self.scenario, "--time", f"{self.time_s:g}", "--out", str(out)]]


@dataclass(frozen=True)
class Recording:
    """A screenshot of a scenario's default recording in rerun's web viewer, at the end of the run."""

    scenario: str
    wait_ms: int = WAIT_MS  # a recording with more to draw (the landing's, the grasp's tabs) takes longer
    needs_browser = True

    def commands(self, out: Path, tmp: Path) -> list[list[str]]:
        rrd = tmp / (Path(self.scenario).stem + ".rrd")
        return [
            ["quadtrack", "run", self.scenario, "--rrd", str(rrd), "--quiet"],
            ["bash", "{rrd_shot}", "{venv}", str(rrd), str(out), str(self.wait_ms)],
        ]


@dataclass(frozen=True)
class Board:
    """The leaderboard's figure, from committed results (``quadtrack bench --compare ... --results``)."""

    compare: str
    results: str
    needs_browser = False

    def commands(self, out: Path, tmp: Path) -> list[list[str]]:
        board = tmp / "board"
        return [
            ["quadtrack", "bench", "--compare", self.compare, "--results", self.results, "--out", str(board)],
            ["cp", str(board / "leaderboard.png"), str(out)],
        ]


@dataclass(frozen=True)
class Sweep:
    """A sweep's summary and figures (``quadtrack sweep``), copied under docs/ with the sweep's name."""

    spec: str
    name: str
    needs_browser = False

    @property
    def outputs(self) -> tuple[str, ...]:
        return tuple(f"sweep_{self.name}_{part}" for part in ("summary.md", "heatmap.png", "pareto.png"))

    def commands(self, out: Path, tmp: Path) -> list[list[str]]:
        sweep = tmp / "sweep"
        where = out.parent
        return [
            ["quadtrack", "sweep", self.spec, "--out", str(sweep)],
            *(["cp", str(sweep / name.split("_", 2)[2]), str(where / name)] for name in self.outputs),
        ]


@dataclass(frozen=True)
class Script:
    """A figure a script of the repository draws from committed data: ``python SCRIPT DATA OUT``."""

    script: str
    data: str
    needs_browser = False

    def commands(self, out: Path, _tmp: Path) -> list[list[str]]:
        return [["python", self.script, self.data, str(out)]]


@dataclass(frozen=True)
class SiteShot:
    """The built documentation site: every page opened in headless Chromium, the home page's screenshot."""

    needs_browser = True
    reads = ("docs/index.md", "mkdocs.yml")  # what the home page is made of, beside the commands' own files

    def commands(self, out: Path, _tmp: Path) -> list[list[str]]:
        return [["python", "docs/site_check.py", "--shot", str(out)]]


Figure = Render | Recording | Board | Sweep | Script | SiteShot

FIGURES: dict[str, Figure] = {
    "demo.png": Render("scenarios/demo.yaml", 8.5),
    "recording_paper_straight_1.25.png": Recording("scenarios/paper/straight_1.25.yaml"),
    "recording_hard_circle_2.5.png": Recording("scenarios/hard/circle_2.5.yaml"),
    "recording_landing_14.png": Recording("scenarios/landing/straight_14.yaml", 300000),
    "recording_grasp_8.png": Recording("scenarios/grasp/straight_8.yaml", 300000),
    "recording_vision_camera.png": Recording("scenarios/vision/straight_1.25.yaml", 300000),
    "leaderboard.png": Board("benchmarks/leaderboard.yaml", "docs/data/leaderboard.jsonl"),
    "ppo_learning_curve.png": Script("examples/ppo/plot_curve.py", "examples/ppo/learning_curve.csv"),
    "sweep_horizons": Sweep("benchmarks/sweeps/horizons.yaml", "horizons"),
    "site_home.png": SiteShot(),
}


def outputs(name: str) -> tuple[str, ...]:
    """The files under docs/ that figure ``name`` writes."""
    figure = FIGURES[name]
    return figure.outputs if isinstance(figure, Sweep) else (name,)


def rrd_shot() -> Path:
    """The screenshot tool: ``RRD_SHOT``, else ``../shared/tools/viewer/rrd_shot.sh`` from the repository."""
    return Path(os.environ.get("RRD_SHOT", str(DEFAULT_RRD_SHOT)))


def screenshots_missing() -> str | None:
    """Why the screenshots cannot be taken here, or None."""
    tool = rrd_shot()
    if not (tool if tool.is_absolute() else ROOT / tool).is_file():
        return f"no screenshot tool at {tool} (set RRD_SHOT to rrd_shot.sh's path)"
    if shutil.which("chromium") is None:
        return f"Chromium is not installed (set it up once: {SETUP})"
    return None


def planned(name: str, tmp: Path = TMP) -> list[list[str]]:
    """Figure ``name``'s commands, its output under docs/ relative to the repository."""
    return FIGURES[name].commands(Path("docs") / name, tmp)


def runnable(command: list[str], tmp: Path) -> list[str]:
    """A planned command as this machine runs it: ``quadtrack`` and ``python`` as this interpreter, the
    temporary directory and this environment filled in (so the script needs no activated venv)."""
    filled = [
        a.replace(str(TMP), str(tmp)).replace("{venv}", sys.prefix).replace("{rrd_shot}", str(rrd_shot()))
        for a in command
    ]
    if filled[0] == "quadtrack":
        return [sys.executable, "-m", "quadtrack", *filled[1:]]
    if filled[0] == "python":
        return [sys.executable, *filled[1:]]
    return filled


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def inputs(name: str) -> dict[str, str]:
    """The repository's files figure ``name``'s commands read (arguments naming a file), by path: their hashes."""
    made = {f"docs/{o}" for o in outputs(name)}
    found: dict[str, str] = {}
    for command in [["", *getattr(FIGURES[name], "reads", ())], *planned(name)]:
        for arg in command[1:]:
            path = ROOT / arg
            if arg not in made and not arg.startswith(("{", "-")) and path.is_file():
                found[arg] = sha256(path)
    return found


def commit() -> str | None:
    """The repository's commit now, ``+`` when the tree has changes (None: not a checkout)."""
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True, check=True)
        dirty = subprocess.run(["git", "status", "--porcelain"], cwd=ROOT, capture_output=True, text=True, check=True)
    except (OSError, subprocess.CalledProcessError):
        return None
    return head.stdout.strip() + ("+" if dirty.stdout.strip() else "")


def record(name: str) -> dict[str, object]:
    """The manifest's entry for figure ``name`` as the repository holds it now."""
    return {
        "commands": [shlex.join(c) for c in planned(name)],
        "inputs": inputs(name),
        "outputs": {o: sha256(DOCS / o) for o in outputs(name)},
        "commit": commit(),
    }


def read_manifest() -> dict[str, dict[str, object]]:
    return json.loads(MANIFEST.read_text()) if MANIFEST.is_file() else {}


def write_manifest(manifest: dict[str, dict[str, object]]) -> None:
    ordered = {name: manifest[name] for name in FIGURES if name in manifest}
    MANIFEST.write_text(json.dumps(ordered, indent=2) + "\n")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python docs/make_figures.py", description="Regenerate the README's and the site's figures under docs/."
    )
    parser.add_argument("names", nargs="*", metavar="NAME", help=f"figures to make (default all: {', '.join(FIGURES)})")
    parser.add_argument("--list", action="store_true", help="print each figure's commands, run nothing")
    args = parser.parse_args(argv)
    unknown = [n for n in args.names if n not in FIGURES]
    if unknown:
        print(f"make_figures: no figure {', '.join(unknown)} (known: {', '.join(FIGURES)})", file=sys.stderr)
        return 2
    names = args.names or list(FIGURES)
    if args.list:
        print(f"{{tmp}}: a temporary directory; {{venv}}: {sys.prefix}; {{rrd_shot}}: {rrd_shot()}")
        for name in names:
            print(f"{name}:")
            for command in planned(name):
                print("  " + shlex.join(command))
        return 0
    missing = screenshots_missing()
    failed = 0
    with tempfile.TemporaryDirectory(prefix="quadtrack-figures-") as tmp:
        for name in names:
            if FIGURES[name].needs_browser and missing is not None:
                print(f"{name}: skipped: {missing}")
                continue
            commands = planned(name)
            print(f"{name}: {' && '.join(shlex.join(c) for c in commands)}", flush=True)
            for command in commands:
                if subprocess.run(runnable(command, Path(tmp)), cwd=ROOT).returncode != 0:
                    print(f"{name}: FAILED: {shlex.join(command)}", file=sys.stderr)
                    failed += 1
                    break
            else:  # read again: another run of this script may have recorded a figure meanwhile
                write_manifest({**read_manifest(), name: record(name)})
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
