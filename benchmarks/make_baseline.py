"""Write the CI gate's baseline (``benchmarks/baseline.yaml``) from a bench's ``results.jsonl``.

    quadtrack bench scenarios/paper scenarios/hard scenarios/traffic scenarios/real scenarios/landing --trials 5 \\
        --out bench/ci
    python benchmarks/make_baseline.py bench/ci/results.jsonl > benchmarks/baseline.yaml

A leaderboard's combinations get their own thresholds, under ``combinations: {LABEL: {scenario: {...}}}`` (what
``bench --compare FILE --check`` judges each combination by; the default combination keeps ``scenarios``)::

    quadtrack bench scenarios/paper scenarios/hard scenarios/traffic scenarios/real --trials 5 \\
        --compare benchmarks/leaderboard.yaml --out bench/leaderboard
    python benchmarks/make_baseline.py bench/leaderboard --combinations-only >> benchmarks/baseline.yaml

Each RESULTS is a results.jsonl or a directory: a bench's ``--out`` (its results.jsonl) or a compare's (each
``LABEL/results.jsonl``). A run belongs to its metrics' ``algorithm.label`` (a compare's directory name for a run
without one); the ``default`` combination's runs make ``scenarios``, every other label a section of
``combinations``. ``--combinations-only`` prints that section alone, to append to a baseline whose ``scenarios``
stay as they are (a baseline that has a ``combinations`` section already takes the new labels under it by hand).

Each bound sits about 30 % above the worst of the trials (the figure in its comment), so that a real regression
fails and run-to-run noise does not; the paper's settle time and the landing's figures are held to the issues'
targets instead. Runs are deterministic for a seed, so a bound of 0 unsolved QPs is exact, not lucky.
"""

from __future__ import annotations

import argparse
import json
import math
from collections import defaultdict
from pathlib import Path
from typing import Any

HEADER = """\
# Regression gate for `.ci/run`: `quadtrack bench scenarios/paper scenarios/hard scenarios/traffic scenarios/real
# scenarios/landing --trials 5 --check benchmarks/baseline.yaml --require-all`. Every trial must end ok and meet
# every bound. Made by `python benchmarks/make_baseline.py RESULTS.jsonl` from such a bench: the bounds sit about
# 30 % above the worst of five trials (the figure in each comment), so that a real regression fails and run-to-run
# noise does not; the issue targets (5 cm, 10 cm for the poor camera, 2 cm for the paper) are in the README.
scenarios:
"""
COMBINATIONS_HEADER = """\
# Each combination of a leaderboard by its own thresholds (`quadtrack bench SUITES --compare
# benchmarks/leaderboard.yaml --check benchmarks/baseline.yaml`), made as above from its runs.
combinations:
"""
MARGIN = 1.3
LANDING_TARGETS = (  # the landing issue's targets: key, bound, which way, unit
    ("landing.position_error_m", 0.10, "max", "m"),
    ("landing.vertical_speed_mps", 0.5, "max", "m/s"),
    ("landing.horizontal_speed_mps", 0.3, "max", "m/s"),
    ("landing.stayed_s", 2.0, "min", "s"),
)


def _get(row: dict[str, Any], key: str) -> Any:
    node: Any = row
    for part in key.split("."):
        node = node.get(part) if isinstance(node, dict) else None
    return node


def _up(value: float, step: float) -> float:
    return round(math.ceil(value * MARGIN / step - 1e-9) * step, 6)


def _entries(name: str, rows: list[dict[str, Any]]) -> list[str]:
    def worst(key: str) -> float:
        values = [float(v) for v in (_get(r, key) for r in rows) if v is not None]
        return max(values) if values else math.nan

    lines = []
    rmse, peak = worst("tracking.pos_rmse_steady_m"), worst("tracking.pos_err_max_steady_m")
    if not math.isnan(rmse):
        lines.append(f"tracking.pos_rmse_steady_m: {{max: {_up(rmse, 0.005):.3f}}}    # worst {rmse:.4f} m")
        lines.append(f"tracking.pos_err_max_steady_m: {{max: {_up(peak, 0.01):.2f}}}    # worst {peak:.3f} m")
    if name.startswith("paper-"):
        settle, est = worst("tracking.settle_time_s"), worst("estimation.pos_rmse_m")
        lines.append(f"tracking.settle_time_s: {{max: 4.0}}    # worst {settle:.2f} s; the paper's target is 4 s")
        lines.append(f"estimation.pos_rmse_m: {{max: {_up(est, 0.002):.3f}}}    # worst {est:.4f} m")
    rejected = int(worst("camera.rejected"))
    lines.append(f"camera.rejected: {{max: {max(2, math.ceil(rejected * MARGIN))}}}    # worst {rejected}")
    unsolved = int(worst("solver.not_solved"))
    bound = math.ceil(unsolved * MARGIN)
    lines.append(f"solver.not_solved: {{max: {bound}}}" + (f"    # worst {unsolved}" if unsolved else ""))
    if any(r.get("landing") for r in rows):
        landed = sum(bool(_get(r, "landing.success")) for r in rows)
        lines.append(f"landing.success: {{min: 1}}    # {landed}/{len(rows)}; the bounds below are the issue's targets")
        for key, target, way, unit in LANDING_TARGETS:
            values = [float(v) for v in (_get(r, key) for r in rows) if v is not None]
            seen = (max if way == "max" else min)(values) if values else math.nan
            word = "worst" if way == "max" else "least"
            lines.append(f"{key}: {{{way}: {target:g}}}    # {word} {seen:.3f} {unit}")
    return lines


def main() -> None:
    from quadtrack.errors import ConfigError
    from quadtrack.tools.leaderboard import DEFAULT_LABEL, fallback_label, results_files, run_label

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument(
        "results", type=Path, nargs="+", help="results.jsonl files, a bench's --out or a compare's --out directory"
    )
    parser.add_argument(
        "--combinations-only",
        action="store_true",
        help="print only the combinations: section (the labels other than default), to append to a baseline",
    )
    args = parser.parse_args()
    try:
        files = results_files(args.results)
    except ConfigError as exc:
        raise SystemExit(f"make_baseline.py: {exc}") from None
    runs: dict[str, dict[str, list[dict[str, Any]]]] = defaultdict(lambda: defaultdict(list))
    for path in files:
        fallback = fallback_label(path)
        for line in path.read_text().splitlines():
            if line.strip():
                row = json.loads(line)
                runs[run_label(row, fallback)][row["scenario"]].append(row)
    bad = [
        f"{label + ': ' if label != DEFAULT_LABEL else ''}{n} seed {r['seed']}: {r['status']}"
        for label, by in runs.items()
        for n, rows in by.items()
        for r in rows
        if r["status"] != "ok"
    ]
    if bad:
        raise SystemExit("make_baseline.py: runs that did not end ok cannot set a bound: " + "; ".join(bad))
    out: list[str] = []
    if not args.combinations_only:
        default = runs.get(DEFAULT_LABEL, {})
        out.append(HEADER.rstrip("\n") + ("" if default else " {}"))
        out += _section(default, "  ")
    others = [label for label in runs if label != DEFAULT_LABEL]
    if others:
        out.append(COMBINATIONS_HEADER.rstrip("\n"))
        for label in others:
            out.append(f"  {label}:")
            out += _section(runs[label], "    ")
    elif args.combinations_only:
        raise SystemExit("make_baseline.py: no runs of a combination other than default")
    print("\n".join(out))


def _section(runs: dict[str, list[dict[str, Any]]], indent: str) -> list[str]:
    out = []
    order = sorted(runs, key=lambda n: (n.startswith("landing-"), n))
    for name in order:
        out.append(f"{indent}{name}:")
        out += [f"{indent}  {line}" for line in _entries(name, runs[name])]
    return out


if __name__ == "__main__":
    main()
