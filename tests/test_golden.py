"""Every suite's metrics and trace, bit for bit as stored in ``tests/data/golden.json``.

The record was made by ``benchmarks/make_golden.py`` (one trial of each scenario of the paper, hard, traffic,
real, landing, grasp and vision suites, on its own seed). A refactor or a faster path must reproduce it: every
metric but the timings exactly, and every trace column's bytes (metrics and columns added later are not judged).
A change that means to alter results remakes the record in the same commit and says why.
"""

from __future__ import annotations

import importlib.util
import json
import os
import sys
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parent.parent
GOLDEN = json.loads((ROOT / "tests" / "data" / "golden.json").read_text())


def _make_golden() -> Any:
    spec = importlib.util.spec_from_file_location("make_golden", ROOT / "benchmarks" / "make_golden.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["make_golden"] = module
    spec.loader.exec_module(module)
    return module


make_golden = _make_golden()
VISION = importlib.util.find_spec("cv2") is not None


def test_the_record_covers_every_scenario_of_its_suites() -> None:
    files = {str(p.relative_to(ROOT)) for p in make_golden.scenario_files()}
    assert files == set(GOLDEN), "remake tests/data/golden.json: the suites' files changed"


# CI runs the first gate's bench beside the tests and compares its first trials with the record's metrics
# (``benchmarks/make_golden.py --check-results``, after it): these runs would be the same runs again
FROM_BENCH = os.environ.get("QUADTRACK_GOLDEN") == "bench"


@pytest.mark.slow
@pytest.mark.skipif(FROM_BENCH, reason="QUADTRACK_GOLDEN=bench: the CI gate's first trials are compared instead")
@pytest.mark.parametrize("name", sorted(GOLDEN))
def test_run_equals_its_record(name: str) -> None:
    if "/vision/" in name and not VISION:
        pytest.skip("the rendered camera needs the [vision] extra")
    got = make_golden.record(ROOT / name)
    want = GOLDEN[name]
    # every stored metric exactly; metrics added since (the contract is extended, never renamed) are not judged
    changed = {k: (v, got["metrics"].get(k, "missing")) for k, v in want["metrics"].items()}
    changed = {k: v for k, v in changed.items() if v[0] != v[1]}
    assert not changed, f"{name}: metrics differ (stored, now): {changed}"
    columns = [c for c, d in want["trace"].items() if d != got["trace"].get(c)]
    assert not columns, f"{name}: trace columns differ: {columns}"
