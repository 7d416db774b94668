"""Regenerate the generated parts of the README and the site's pages: ``python docs/gen_reference.py [--check]``.

A page marks each generated part with two comments, ``<!-- generated: NAME -->`` and ``<!-- /generated -->``.
The text between them is made from the code or from committed results:

- ``scenario-keys``: every scenario key with its unit, default and meaning (``quadtrack.keys.table``).
- ``metrics``: every field of the metrics JSON (``quadtrack.loop.metrics.contract_table``).
- ``leaderboard``: the leaderboard's table, from the committed results ``docs/data/leaderboard.jsonl``.
- ``leaderboard-headline``: the same results as one row per combination, for the README.
- ``sweep-horizons``: the horizons sweep's findings, from its committed summary ``docs/sweep_horizons_summary.md``
  (``docs/make_figures.py sweep_horizons`` makes it with the sweep's figures).

The script also writes ``docs/scenario.schema.json`` (``quadtrack schema``). ``--check`` changes nothing: it lists
each part that is out of step and exits 1. ``tests/test_site.py`` runs the check.

``--results DIR`` first rewrites ``docs/data/leaderboard.jsonl`` from a compare's output directory (``quadtrack
bench ... --compare benchmarks/leaderboard.yaml --out DIR``), keeping only the fields the leaderboard reads.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
SCHEMA = DOCS / "scenario.schema.json"
RESULTS = DOCS / "data" / "leaderboard.jsonl"
COMPARE = ROOT / "benchmarks" / "leaderboard.yaml"
SUITES = ("paper", "hard", "traffic", "real", "aggressive")  # the leaderboard's suites, in the table's order
REGION = re.compile(r"(<!-- generated: ([a-z-]+) -->\n)(.*?)(<!-- /generated -->)", re.S)
# what the leaderboard reads of a result line (quadtrack.tools.leaderboard): the rest is left out of the data file
KEPT = {
    "scenario": None,
    "seed": None,
    "suite": None,
    "status": None,
    "algorithm": ("label",),
    "tracking": ("pos_rmse_steady_m", "pos_err_max_steady_m"),
    "solver": ("solve_ms_p99",),
    "compute": ("step_ms_p99",),
}


def escaped(markdown_table: str) -> str:
    """A table whose cells may hold ``|`` (``|e|``), with those pipes escaped: the cell boundaries are ``" | "``
    after the first ``"| "``, as the tables of ``quadtrack.keys`` and ``quadtrack.loop.metrics`` write them."""
    lines = markdown_table.splitlines()
    width = lines[0].count(" | ") + 1
    out = lines[:2]
    for line in lines[2:]:
        cells = line[2:-2].split(" | ", width - 1)
        out.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(out)


def scenario_keys() -> str:
    from quadtrack.keys import table
    from quadtrack.scenario import Scenario

    return escaped(table(Scenario))


def metrics() -> str:
    from quadtrack.loop.metrics import contract_table

    return escaped(contract_table())


def _board() -> list[Any]:
    import contextlib
    import io

    from quadtrack.tools.leaderboard import cells, load_compare, read_runs

    order = [c.label for c in load_compare(COMPARE)]
    with contextlib.redirect_stdout(io.StringIO()):  # read_runs says how many runs it read
        runs = read_runs([RESULTS])
    return cells(runs, order)


def leaderboard() -> str:
    from quadtrack.tools.leaderboard import HEAD
    from quadtrack.tools.report import table

    return "\n".join(table(HEAD, (c.row() for c in _board())))


def leaderboard_headline() -> str:
    """One row per combination, a column per suite: the steady RMSE's mean (cm) and the runs not ok."""
    board = _board()
    suites = list(dict.fromkeys(c.suite for c in board))
    labels = list(dict.fromkeys(c.combination for c in board))
    by = {(c.suite, c.combination): c for c in board}
    head = ["combination", *(f"{s} (cm, not ok)" for s in suites)]
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for label in labels:
        cells = []
        for suite in suites:
            c = by.get((suite, label))
            rmse = "n/a" if c is None or c.rmse_cm is None else f"{c.rmse_cm.mean:.2f}"
            cells.append("-" if c is None else f"{rmse}, {c.not_ok}/{c.runs}")
        rows.append(f"| `{label}` | " + " | ".join(cells) + " |")
    return "\n".join(rows)


def sweep_horizons() -> str:
    """The horizons sweep's cells that say most: the best, the scenarios' own, the cheapest and the dearest solver,
    and the range of the steady RMSE over the cells that ran, from the sweep's ranking table."""
    text = (DOCS / "sweep_horizons_summary.md").read_text()
    rows = [line.split(" | ") for line in text.splitlines() if re.match(r"\| \d+ \| `", line)]
    ran = [r for r in rows if r[2] != "skipped"]
    rmse = [float(r[4].split(" ")[0]) for r in ran]
    p99 = [float(r[6].split(" ")[0]) for r in ran]
    picks = {
        "best": ran[0],
        "the scenarios' own": next(r for r in ran if "**current**" in r[1]),
        "cheapest solver": ran[p99.index(min(p99))],
        "dearest solver": ran[p99.index(max(p99))],
    }
    out = ["| cell | which | runs ok | steady RMSE (cm) | solver p99 (ms) |", "|---|---|---|---|---|"]
    for which, r in picks.items():
        out.append(
            f"| {r[1].replace(' **current**', '')} | {which} | {r[3]} of {r[2].split('/')[0]} | {r[4]} | {r[6]} |"
        )
    spans = f"{min(rmse):.2f} to {max(rmse):.2f} | {min(p99):.2f} to {max(p99):.2f}"
    out.append(f"| every cell that ran | {len(ran)} cells | | {spans} |")
    return "\n".join(out)


PARTS: dict[str, Callable[[], str]] = {
    "scenario-keys": scenario_keys,
    "metrics": metrics,
    "leaderboard": leaderboard,
    "leaderboard-headline": leaderboard_headline,
    "sweep-horizons": sweep_horizons,
}


def pages() -> list[Path]:
    """The files that may hold generated parts: the README and every page of the site."""
    return [ROOT / "README.md", *sorted(DOCS.rglob("*.md"))]


def regenerated(text: str, made: dict[str, str]) -> str:
    """``text`` with each generated part made again (``made`` caches each part's text)."""

    def one(m: re.Match[str]) -> str:
        name = m.group(2)
        if name not in PARTS:
            raise SystemExit(f"gen_reference: no generated part {name!r} (known: {', '.join(PARTS)})")
        if name not in made:
            made[name] = PARTS[name]().rstrip("\n") + "\n"
        return m.group(1) + made[name] + m.group(4)

    return REGION.sub(one, text)


def schema_text() -> str:
    from quadtrack.scenario import json_schema

    return json.dumps(json_schema(), indent=2) + "\n"


def _name(path: Path) -> str:
    """A path as the repository names it (as given, outside it)."""
    return str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path)


def stale() -> list[str]:
    """The files whose generated parts (or the schema) are out of step with the code and the results."""
    made: dict[str, str] = {}
    out = [_name(p) for p in pages() if regenerated(p.read_text(), made) != p.read_text()]
    if not SCHEMA.is_file() or SCHEMA.read_text() != schema_text():
        out.append(str(SCHEMA.relative_to(ROOT)))
    return out


def compact(line: dict[str, Any]) -> dict[str, Any]:
    """A result line cut to what the leaderboard reads (``KEPT``)."""
    out: dict[str, Any] = {}
    for key, fields in KEPT.items():
        value = line.get(key)
        if fields is None or not isinstance(value, dict):
            out[key] = value
        else:
            out[key] = {f: value.get(f) for f in fields}
    return out


def write_results(board: Path) -> int:
    """``docs/data/leaderboard.jsonl`` from a compare's ``--out``: its combinations' results in the compare file's
    order, each line compacted. The number of lines written."""
    from quadtrack.tools.leaderboard import load_compare

    labels = [c.label for c in load_compare(COMPARE)]
    runs = []
    for label in labels:
        path = board / label / "results.jsonl"
        runs += [compact(json.loads(text)) for text in path.read_text().splitlines() if text.strip()]

    def order(run: dict[str, Any]) -> tuple[int, int, str, int]:
        suite = SUITES.index(run["suite"]) if run["suite"] in SUITES else len(SUITES)
        return labels.index(run["algorithm"]["label"]), suite, run["scenario"], run["seed"]

    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text("".join(json.dumps(r, separators=(",", ":")) + "\n" for r in sorted(runs, key=order)))
    return len(runs)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python docs/gen_reference.py", description=__doc__.split("\n")[0])
    parser.add_argument("--check", action="store_true", help="change nothing; list what is out of step, exit 1")
    parser.add_argument("--results", type=Path, help="first rewrite docs/data/leaderboard.jsonl from this compare")
    args = parser.parse_args(argv)
    if args.check:
        out = stale()
        for name in out:
            print(f"out of step: {name} (run python docs/gen_reference.py)")
        return 1 if out else 0
    if args.results is not None:
        print(f"{RESULTS.relative_to(ROOT)}: {write_results(args.results)} runs")
    made: dict[str, str] = {}
    for page in pages():
        text = page.read_text()
        new = regenerated(text, made)
        if new != text:
            page.write_text(new)
            print(f"regenerated {_name(page)}")
    if not SCHEMA.is_file() or SCHEMA.read_text() != schema_text():
        SCHEMA.write_text(schema_text())
        print(f"regenerated {SCHEMA.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
