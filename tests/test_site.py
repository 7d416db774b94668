"""The documentation site (issue 34): the README stays short, the generated pages are in step with the code and
the committed results, every example the pages show flies, every figure is current, the site builds strictly."""

from __future__ import annotations

import importlib.util
import json
import re
import subprocess
import sys
import textwrap
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
README = ROOT / "README.md"
EXAMPLE = re.compile(r"<!-- example: (\w+) -->\n```python\n(.*?)\n```", re.S)


def _script(name: str) -> ModuleType:
    """One of docs/'s scripts as a module (they are not part of the package)."""
    spec = importlib.util.spec_from_file_location(f"docs_{name}", DOCS / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


gen = _script("gen_reference")
figures = _script("make_figures")


# -- the README ----------------------------------------------------------------------------------------------
def test_the_readme_is_short_and_its_links_lead_somewhere() -> None:
    text = README.read_text()
    assert len(text.splitlines()) <= 200
    for marker in ("<!-- main-command -->", "<!-- test-command -->", "<!-- plugin-example -->"):
        assert text.count(marker) == 1, marker
    links = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", text)
    assert len(links) > 15
    missing = [link for link in links if not link.startswith("http") and not (ROOT / link).exists()]
    assert not missing, missing


def test_the_pages_give_the_readme_s_set_up_commands() -> None:
    text = README.read_text()
    main, test = (text.split(marker, 1)[1].split("```")[1].strip() for marker in ("main-command", "test-command"))
    assert "docs" in test.split('"')[1]  # the [docs] extra: the site's build test runs in CI
    assert main in (DOCS / "getting-started.md").read_text() and test in (DOCS / "getting-started.md").read_text()
    assert test in (DOCS / "contributing.md").read_text()


def test_the_readme_plugin_is_the_plugin_page_s() -> None:
    readme = re.search(r"<!-- plugin-example -->\n```python\n(.*?)\n```", README.read_text(), re.S)
    page = dict(EXAMPLE.findall((DOCS / "plugins.md").read_text()))
    assert readme is not None and readme.group(1) == page["mypd"]


# -- generated parts -----------------------------------------------------------------------------------------
def test_the_generated_parts_are_in_step() -> None:
    """Regenerate with ``python docs/gen_reference.py``."""
    assert gen.stale() == []
    keys = (DOCS / "reference" / "scenario-keys.md").read_text()
    metrics = (DOCS / "reference" / "metrics.md").read_text()
    assert "| `car.program[].until_s` | s | required |" in keys and "| `tracking.pos_rmse_m` | m |" in metrics


def test_a_part_out_of_step_is_found_and_made_again(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    page = tmp_path / "page.md"
    fresh = gen.metrics()
    page.write_text(f"# x\n\n<!-- generated: metrics -->\n{fresh.replace('RMS of', 'RMS off')}\n<!-- /generated -->\n")
    monkeypatch.setattr(gen, "pages", lambda: [page])
    assert gen.stale() == [str(page)]
    assert (
        gen.regenerated(page.read_text(), {}) == f"# x\n\n<!-- generated: metrics -->\n{fresh}\n<!-- /generated -->\n"
    )


def test_every_key_and_metric_is_on_its_page_with_its_pipes_escaped() -> None:
    from quadtrack.keys import leaf_keys
    from quadtrack.loop.metrics import contract_table
    from quadtrack.scenario import Scenario

    keys = (DOCS / "reference" / "scenario-keys.md").read_text()
    assert all(f"| `{key}` |" in keys for key in leaf_keys(Scenario))
    metrics = (DOCS / "reference" / "metrics.md").read_text()
    fields = re.findall(r"^\| `([a-z_.0-9]+)` \|", contract_table(), re.M)
    assert len(fields) > 50 and all(f"| `{field}` |" in metrics for field in fields)
    # |e| in a cell would split it: every row of the page has as many cells as its header
    for page, width in ((keys, 4), (metrics, 3)):
        rows = [r for r in page.splitlines() if r.startswith("| `")]
        assert rows and all(len(re.split(r"(?<!\\)\|", r)) == width + 2 for r in rows)
    assert "RMS of \\|e\\| over the whole run" in metrics


def test_the_leaderboard_is_made_from_the_committed_results() -> None:
    lines = [json.loads(t) for t in gen.RESULTS.read_text().splitlines()]
    assert {line["algorithm"]["label"] for line in lines} == {"paper", "default", "se3", "pid", "ukf", "nmpc", "ppo"}
    assert {line["suite"] for line in lines} == {"paper", "hard", "traffic", "real", "aggressive"}
    assert set(lines[0]) == set(gen.KEPT)  # only what the table reads
    page = (DOCS / "leaderboard.md").read_text()
    runs = sum(1 for line in lines if line["suite"] == "paper" and line["algorithm"]["label"] == "default")
    assert runs >= 6 and f"| paper | default | {runs} | " in page  # the paper suite's 3 scenarios, 2 seeds or more
    assert "![Steady RMSE per suite and combination" in page and (DOCS / "leaderboard.png").is_file()
    headline = gen.leaderboard_headline().splitlines()
    assert headline[0].startswith("| combination | paper (cm, not ok) |") and len(headline) == 2 + 7
    assert gen.leaderboard_headline() in README.read_text()


def test_compact_keeps_what_the_leaderboard_reads() -> None:
    line = {
        "scenario": "paper-straight-1.25",
        "seed": 0,
        "suite": "paper",
        "status": "ok",
        "algorithm": {"label": "default", "parts": {}},
        "tracking": {"pos_rmse_steady_m": 0.01, "pos_err_max_steady_m": 0.03, "pos_rmse_m": 0.2},
        "solver": {"solve_ms_p99": 1.5, "solves": 1000},
        "compute": {"step_ms_p99": 2.0},
        "camera": {"measurements": 200},
    }
    out = gen.compact(line)
    assert "camera" not in out and out["tracking"] == {"pos_rmse_steady_m": 0.01, "pos_err_max_steady_m": 0.03}
    assert out["algorithm"] == {"label": "default"} and out["solver"] == {"solve_ms_p99": 1.5}


# -- the examples the pages show -----------------------------------------------------------------------------
FLIGHTS: dict[str, tuple[str, ...]] = {  # each example of docs/plugins.md, flown by its import path
    "mypd": ("controller.kind=mypd:PDController",),
    "myabf": ("estimator.kind=myabf:AlphaBeta",),
    "mycv": ("predictor.kind=mycv:ConstantVelocity",),
    "mypilot": ("autopilot.kind=mypilot:Pilot",),
    "mycircle": ("car.kind=mycircle:CircleCar", "car.program=[]", "car.params.speed_mps=2"),
    "mygps": ("sensors.gps.kind=mygps:CarGPS", "sensors.gps.params.rate_hz=2"),
    "myhold": ("quad.mission.kind=myhold:HoldWhenBlind", "camera.outages=[[2.0, 2.6]]"),
}


def test_the_plugin_page_shows_one_example_per_role() -> None:
    assert list(dict(EXAMPLE.findall((DOCS / "plugins.md").read_text()))) == list(FLIGHTS)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(FLIGHTS))
def test_each_plugin_example_flies(name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from quadtrack.loop.build import build
    from quadtrack.loop.metrics import scenario_metrics
    from quadtrack.paths import SCENARIOS
    from quadtrack.scenario import load_scenario

    code = dict(EXAMPLE.findall((DOCS / "plugins.md").read_text()))[name]
    (tmp_path / f"{name}.py").write_text(textwrap.dedent(code) + "\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, name, raising=False)
    overrides = ["duration_s=8", *FLIGHTS[name]]
    try:
        scenario = load_scenario(SCENARIOS / "paper" / "straight_1.25.yaml", overrides)
        parts = build(scenario)
        trace, outcome = parts.run()
        m: dict[str, Any] = scenario_metrics(
            scenario, trace, outcome, scenario.label, scenario.seed, overrides, parts.algorithm
        ).to_dict()
    finally:
        sys.modules.pop(name, None)
    assert m["status"] == "ok", m["reason"]
    assert m["tracking"]["pos_rmse_steady_m"] < (0.2 if name == "myhold" else 0.06), m["tracking"]
    role = FLIGHTS[name][0].split(".")[0]
    if role in ("estimator", "predictor", "controller", "autopilot"):  # a part: it is in the algorithm's record
        assert m["algorithm"]["parts"][role]["target"] == FLIGHTS[name][0].split("=")[1]
    if name == "mygps":
        assert m["components"]["sensors.gps"] == {"fixes": 16}  # 2 Hz over 8 s
    if name == "mycircle":  # the car went round: its truth ends on the circle, 2 m/s for 8 s of a 5 m radius
        assert trace.steps == 400


@pytest.mark.slow
def test_the_gym_page_s_example_runs(capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("gymnasium")
    page = (DOCS / "gym.md").read_text()
    code = re.search(r"<!-- gym-example -->\n```python\n(.*?)```", page, re.S)
    assert code is not None
    monkeypatch.chdir(ROOT)
    exec(compile(code.group(1), "docs/gym.md", "exec"), {"__name__": "gym_page"})
    status, final = capsys.readouterr().out.split()
    assert status == "not_tracking" and float(final) > 1.0  # it held still while the car drove away
    readme = re.search(r"## Gymnasium environment\n.*?```python\n(.*?)```", README.read_text(), re.S)
    assert readme is not None and readme.group(1) == code.group(1)  # the README shows the same episode


# -- figures -------------------------------------------------------------------------------------------------
def test_every_figure_is_current() -> None:
    """Each figure's commands and inputs are those it was made with, and the files are what they wrote
    (``python docs/make_figures.py NAME`` makes one again and records it in docs/figures.json)."""
    manifest = figures.read_manifest()
    for name in figures.FIGURES:
        assert name in manifest, f"{name} was never made by docs/make_figures.py"
        made, now = manifest[name], figures.record(name)
        assert made["commands"] == now["commands"], f"{name}: its commands changed; make it again"
        assert made["inputs"] == now["inputs"], f"{name}: a file it reads changed; make it again"
        assert made["outputs"] == now["outputs"], f"{name}: a file it wrote was changed by hand; make it again"


def test_a_changed_command_makes_its_figure_stale(monkeypatch: pytest.MonkeyPatch) -> None:
    manifest = figures.read_manifest()
    assert manifest["demo.png"]["commands"] == figures.record("demo.png")["commands"]
    monkeypatch.setitem(figures.FIGURES, "demo.png", figures.Render("scenarios/demo.yaml", 9.0))
    assert manifest["demo.png"]["commands"] != figures.record("demo.png")["commands"]


def test_the_pages_show_only_figures_that_are_made() -> None:
    made = {o for name in figures.FIGURES for o in figures.outputs(name)}
    shown = set()
    for page in [README, *DOCS.rglob("*.md")]:
        shown |= {Path(p).name for p in re.findall(r"\]\(((?:docs/)?[\w.\-/]+\.png)\)", page.read_text())}
    assert shown and shown <= made, shown - made


def test_the_screenshot_tool_is_found_relative_to_the_repository(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("RRD_SHOT", raising=False)
    assert not figures.rrd_shot().is_absolute()
    assert figures.rrd_shot() == Path("..") / "shared" / "tools" / "viewer" / "rrd_shot.sh"
    monkeypatch.setenv("RRD_SHOT", "/opt/viewer/rrd_shot.sh")
    assert figures.rrd_shot() == Path("/opt/viewer/rrd_shot.sh")
    listed = subprocess.run(
        [sys.executable, str(DOCS / "make_figures.py"), "--list"], capture_output=True, text=True, check=True
    ).stdout
    assert "{rrd_shot}: /opt/viewer/rrd_shot.sh" in listed and "  bash '{rrd_shot}' '{venv}' " in listed


def test_no_absolute_machine_path_in_the_repository() -> None:
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    machine = re.compile(r"(?<![\w.])/(?:work|root|home|Users|mnt)/\w")
    found = []
    for name in files:
        path = ROOT / name
        if not path.is_file() or path.suffix in (".png", ".jpg", ".rrd"):
            continue
        try:
            text = path.read_text()
        except UnicodeDecodeError:
            continue
        found += [f"{name}: {m.group(0)}" for m in machine.finditer(text)]
    assert not found, found


# -- the site ------------------------------------------------------------------------------------------------
def _nav_pages(node: Any) -> list[str]:
    if isinstance(node, str):
        return [node]
    if isinstance(node, dict):
        return [p for v in node.values() for p in _nav_pages(v)]
    return [p for v in node for p in _nav_pages(v)]


def test_every_page_of_the_navigation_exists() -> None:
    import yaml

    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text())
    nav = _nav_pages(config["nav"])
    assert len(nav) >= 20 and all((DOCS / page).is_file() for page in nav)
    for needed in ("plugins.md", "gym.md", "leaderboard.md", "realistic.md", "landing-grasping.md", "vision.md"):
        assert needed in nav
    for needed in ("sweeps.md", "speed.md", "architecture.md", "contributing.md", "getting-started.md"):
        assert needed in nav


@pytest.mark.slow
def test_the_site_builds_strictly_with_every_page(tmp_path: Path) -> None:
    pytest.importorskip("mkdocs")
    pytest.importorskip("mkdocstrings")
    import yaml

    site = tmp_path / "site"
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--quiet", "-d", str(site)],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    for page in _nav_pages(yaml.safe_load((ROOT / "mkdocs.yml").read_text())["nav"]):
        html = site / ("index.html" if page == "index.md" else page.removesuffix(".md") + "/index.html")
        assert html.is_file(), page
    api = (site / "api" / "contracts" / "index.html").read_text()
    assert "CarEstimator" in api and "PartContext" in api  # mkdocstrings read the module
    assert "TrackVecEnv" in (site / "api" / "envs" / "index.html").read_text()
