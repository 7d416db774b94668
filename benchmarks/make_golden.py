"""Store every suite's metrics and trace digests as they are now: the record that a refactor or a faster path
must reproduce (``tests/test_golden.py`` runs the same scenarios and compares).

    python benchmarks/make_golden.py                 # writes tests/data/golden.json
    python benchmarks/make_golden.py --out FILE      # elsewhere (to compare two trees by hand)
    python benchmarks/make_golden.py --check-results bench/ci/results.jsonl   # a bench's first trials, metrics only

One trial (the scenario's own seed) of each scenario of the suites in ``SUITES``, no recording. The metrics that
time the run (wall time, CPU time, the commit) are left out; every other number is kept exactly, and each trace
column is kept as a digest of its bytes, so a test names the column that changed.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
SUITES = ("paper", "hard", "traffic", "real", "landing", "grasp", "vision")
OUT = ROOT / "tests" / "data" / "golden.json"
# metrics that time the run or name the code it ran on: not part of the record
TIMING = ("wall_time_s", "realtime_factor", "solver.solve_ms_median", "solver.solve_ms_p99", "compute.", "stages_s.")
TIMING_EXACT = ("algorithm.quadtrack.commit", "algorithm.quadtrack.version")
# identity fields of a part, added after the record was made (an import path's file hash, the scenario's params):
# they say what flew, not what it did
IDENTITY = (".sha256", ".params")
TIMING_COLUMNS = ("solve_ms",)  # the controller's CPU time per step


def scenario_files(suites: tuple[str, ...] = SUITES) -> list[Path]:
    """The scenario files of the suites, in a fixed order."""
    return [p for s in suites for p in sorted((ROOT / "scenarios" / s).rglob("*.yaml"))]


def _flat(d: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def kept(key: str) -> bool:
    """Whether a metric is part of the record (not a timing)."""
    if key.startswith("algorithm.parts.") and any(key.endswith(i) or f"{i}." in key for i in IDENTITY):
        return False
    return not (key in TIMING_EXACT or any(key == t or key.startswith(t) for t in TIMING))


def digest(array: Any) -> str:
    import numpy as np

    a = np.ascontiguousarray(array)
    return hashlib.sha256(a.dtype.str.encode() + str(a.shape).encode() + a.tobytes()).hexdigest()[:16]


def record(path: Path) -> dict[str, Any]:
    """One run of the scenario at ``path`` (its own seed): its metrics, less timings, and its trace's digests."""
    import numpy as np

    from quadtrack.loop.closed_loop import COLUMNS
    from quadtrack.loop.flight import Flight
    from quadtrack.scenario import load_scenario

    flight = Flight(load_scenario(path, [], None))
    trace, outcome = flight.run()
    flat = {k: v for k, v in _flat(flight.metrics(trace, outcome)).items() if kept(k)}
    columns = {c.name: digest(trace.view(c.name)) for c in COLUMNS if c.name not in TIMING_COLUMNS}
    columns["meas_t"] = digest(np.array(trace.meas_t, dtype=float))
    columns["meas_z"] = digest(np.array(trace.meas_z, dtype=float).reshape(-1, 4))
    columns["meas_outcome"] = hashlib.sha256(json.dumps(trace.meas_outcome).encode()).hexdigest()[:16]
    return {"metrics": flat, "trace": columns}


def check_results(path: Path, golden_path: Path = OUT) -> list[str]:
    """The differences between the record's metrics and a bench's ``results.jsonl`` rows of the same scenario and
    seed (the bench's first trial; a bench runs each scenario on its own seed first): one line per scenario that
    differs or did not run. The trace digests need the runs themselves (``tests/test_golden.py``)."""
    golden = json.loads(golden_path.read_text())
    rows = {}
    for line in path.read_text().splitlines():
        if line.strip():
            row = json.loads(line)
            rows[(row["scenario"], row["seed"])] = _flat(row)
    problems = []
    for name, want in sorted(golden.items()):
        key = (want["metrics"]["scenario"], want["metrics"]["seed"])
        got = rows.get(key)
        if got is None:
            problems.append(f"{name}: no run of {key[0]} seed {key[1]} in {path}")
            continue
        changed = {k: (v, got.get(k, "missing")) for k, v in want["metrics"].items() if v != got.get(k, "missing")}
        if changed:
            problems.append(f"{name}: metrics differ (stored, now): {changed}")
    return problems


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=OUT)
    parser.add_argument("--suite", action="append", help="only these suites (default: all of SUITES)")
    parser.add_argument(
        "--check-results",
        type=Path,
        metavar="RESULTS.jsonl",
        help="compare a bench's runs of the record's scenarios and seeds with the record's metrics (no runs); exit 1 "
        "if any differs",
    )
    args = parser.parse_args(argv)
    if args.check_results is not None:
        problems = check_results(args.check_results)
        for problem in problems:
            print(problem)
        print(f"golden: {len(problems)} of {len(json.loads(OUT.read_text()))} scenarios differ from the record")
        return 1 if problems else 0
    suites = tuple(args.suite) if args.suite else SUITES
    golden: dict[str, Any] = {}
    for path in scenario_files(suites):
        name = str(path.relative_to(ROOT))
        golden[name] = record(path)
        print(name, golden[name]["metrics"]["status"], file=sys.stderr)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(golden, indent=1, sort_keys=True) + "\n")
    print(f"{len(golden)} runs -> {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
