"""Type-check the quadtrack package with mypy.

mypy cannot follow setuptools' editable-install finder, and the import names (``quadtrack``, ``quadtrack.control``,
...) are mapped onto the folders (``sim/``, ``control/``, ...) by pyproject's ``package-dir``. This script builds
that mapping as a tree of symlinks under ``build/typecheck/`` and runs mypy on it (plus ``benchmarks/``).
Usage: ``python .ci/typecheck.py`` from anywhere (the package, benchmarks/ and the examples/ plugin packages); extra
arguments go to mypy.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def link_tree() -> Path:
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    mapping: dict[str, str] = config["package-dir"]
    tree = ROOT / "build" / "typecheck"
    shutil.rmtree(tree, ignore_errors=True)
    for package, folder in sorted(mapping.items()):
        target = tree.joinpath(*package.split("."))
        target.mkdir(parents=True, exist_ok=True)
        for source in (ROOT / folder).rglob("*.py"):  # the folder's subpackages too (sim/world/, sim/tools/, ...)
            link = target / source.relative_to(ROOT / folder)
            link.parent.mkdir(parents=True, exist_ok=True)
            os.symlink(source, link)
    return tree


def main() -> int:
    tree = link_tree()
    env = dict(os.environ, MYPYPATH=str(tree))
    benchmarks = sorted(str(p) for p in (ROOT / "benchmarks").glob("*.py"))
    # the example plugin packages, each a folder with a pyproject.toml (checked against the same quadtrack tree)
    examples = sorted(str(p.parent) for p in (ROOT / "examples").glob("*/pyproject.toml"))
    command = [sys.executable, "-m", "mypy", str(tree / "quadtrack"), *benchmarks, *examples, *sys.argv[1:]]
    return subprocess.call(command, env=env, cwd=ROOT)


if __name__ == "__main__":
    sys.exit(main())
