"""What may import what: the pure packages and the autopilot never pull in MuJoCo or Rerun, one module imports
Rerun, and the installed distribution claims no top-level name but ``quadtrack``."""

import ast
import importlib.metadata
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
EVERYTHING = ("quadtrack", "mujoco", "rerun")


def _imports_in_a_fresh_interpreter(modules: list[str], roots: tuple[str, ...] = ("mujoco", "rerun")) -> set[str]:
    """The modules under ``roots`` that importing ``modules`` loads, in a fresh interpreter."""
    code = (
        "import sys\n"
        + "".join(f"import {m}\n" for m in modules)
        + f"print(','.join(sorted(m for m in sys.modules if m.split('.')[0] in {roots!r})))\n"
    )
    # run outside the checkout so that only the installed quadtrack.* names can be found
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT.parent, check=True)
    return {m for m in out.stdout.strip().split(",") if m}


@pytest.mark.slow
@pytest.mark.parametrize("folder", ["estimation", "control"])
def test_pure_packages_and_the_autopilot_never_import_mujoco_or_rerun(folder: str) -> None:
    modules = sorted(f"quadtrack.{folder}.{p.stem}" for p in (ROOT / folder).glob("*.py") if p.stem != "__init__")
    assert f"quadtrack.{folder}.{'autopilot' if folder == 'control' else 'estimator'}" in modules
    assert _imports_in_a_fresh_interpreter(["quadtrack", *modules]) == set()


def test_the_contracts_import_nothing_of_quadtrack_nor_mujoco_nor_rerun() -> None:
    assert _imports_in_a_fresh_interpreter(["quadtrack.contracts"], EVERYTHING) == {"quadtrack", "quadtrack.contracts"}


@pytest.mark.slow
@pytest.mark.parametrize(
    "module",
    [
        "world.plant",
        "world.scene",
        "world.aero",
        "world.noise",
        "components.shim",
        "components.state",
        "components.unicycle",
        "components.replay",
    ],
)
def test_the_plant_and_its_sensors_import_nothing_of_the_autopilot_s_packages(module: str) -> None:
    """The plant owns the truth; what the autopilot's parts compute (quadtrack.control, quadtrack.estimation)
    is judged by it and shares no code with it."""
    loaded = _imports_in_a_fresh_interpreter([f"quadtrack.{module}"], EVERYTHING)
    assert f"quadtrack.{module}" in loaded
    assert not {m for m in loaded if m.startswith(("quadtrack.control", "quadtrack.estimation"))}


@pytest.mark.slow
def test_loading_a_scenario_does_not_import_mujoco() -> None:
    assert _imports_in_a_fresh_interpreter(["quadtrack.scenario", "quadtrack.loop.metrics"]) == set()


def test_only_one_module_imports_rerun() -> None:
    importers = [
        p.relative_to(ROOT).as_posix()
        for folder in ("sim", "estimation", "control")
        for p in (ROOT / folder).rglob("*.py")
        if re.search(r"^\s*(import rerun|from rerun)(\s|\.|$)", p.read_text(), re.MULTILINE)
    ]
    assert importers == ["sim/loop/recording.py"]


def test_the_distribution_installs_only_the_quadtrack_name() -> None:
    """``control`` is python-control's import name and ``sim`` a common one: neither may be installed."""
    dist = importlib.metadata.distribution("quadtrack")
    assert (dist.read_text("top_level.txt") or "").split() == ["quadtrack"]
    owners = importlib.metadata.packages_distributions()
    assert "quadtrack" in owners.get("quadtrack", [])
    for name in ("sim", "control", "estimation"):
        assert "quadtrack" not in owners.get(name, []), name


@pytest.mark.parametrize("name", ["control", "sim", "estimation"])
def test_a_checkout_folder_never_answers_to_its_bare_name(name: str) -> None:
    """From the repository's root (on sys.path for ``python -c``), ``import control`` must reach python-control if
    it is installed and fail otherwise, never this checkout's folder."""
    code = f"try:\n    import {name}\n    print({name}.__file__)\nexcept ModuleNotFoundError:\n    print('absent')\n"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    where = out.stdout.strip()
    assert where == "absent" or not Path(where).resolve().is_relative_to(ROOT), where


FOLDERS = {"sim": "quadtrack", "control": "quadtrack.control", "estimation": "quadtrack.estimation"}


def _modules() -> dict[str, Path]:
    """Every module of the package by its import name (a subpackage's ``__init__`` by the subpackage's name)."""
    found = {}
    for folder, package in FOLDERS.items():
        for p in (ROOT / folder).rglob("*.py"):
            parts = list(p.relative_to(ROOT / folder).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            found[".".join([package, *parts])] = p
    return found


def _import_graph() -> dict[str, set[str]]:
    """Which of the package's modules each one imports: every import statement, at the top or inside a function (a
    lazy import is an arrow too), the package's own ``__init__`` aside (it imports nothing of the package)."""
    modules = _modules()
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for name, path in modules.items():
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                targets = [node.module, *(f"{node.module}.{a.name}" for a in node.names)]
            for target in targets:
                while target and target not in modules:
                    target = target.rpartition(".")[0]
                if target and target not in (name, "quadtrack"):
                    graph[name].add(target)
    return graph


def _circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The graph's strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_package_has_no_import_circle() -> None:
    """Drawn with each module on a floor above everything it imports, no arrow runs back up: the import graph,
    lazy imports included, has no circle."""
    graph = _import_graph()
    assert "quadtrack.tools.compare" in graph["quadtrack.tools.cli"]  # the walk sees lazy imports
    assert _circles(graph) == []


def test_a_circle_would_be_found() -> None:
    assert _circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_the_tools_sit_above_the_run_and_the_run_above_the_world() -> None:
    """The subpackages stack: the world imports no component, run or tool; the components no run or tool; the run
    no tool; the pure algorithms nothing of the simulator but the contracts and the shared foundations."""
    graph = _import_graph()
    below = {
        "quadtrack.world": ("quadtrack.loop", "quadtrack.tools", "quadtrack.envs"),
        "quadtrack.components": ("quadtrack.loop", "quadtrack.tools", "quadtrack.envs"),
        "quadtrack.loop": ("quadtrack.tools", "quadtrack.envs"),
        "quadtrack.control": ("quadtrack.world", "quadtrack.components", "quadtrack.loop", "quadtrack.tools"),
        "quadtrack.estimation": ("quadtrack.world", "quadtrack.components", "quadtrack.loop", "quadtrack.tools"),
    }
    wrong = [
        f"{m} -> {t}"
        for m, targets in graph.items()
        for t in targets
        for package, above in below.items()
        if m.startswith(package + ".") and t.startswith(above)
    ]
    assert wrong == []


def test_no_two_modules_share_a_name() -> None:
    stems = [p.stem for p in _modules().values() if p.stem != "__init__"]
    assert sorted({s for s in stems if stems.count(s) > 1}) == []


def test_no_protocol_shares_its_implementation_s_name() -> None:
    """A class of ``quadtrack.contracts`` (a Protocol, a message) and a class defined anywhere else in the package
    never have one name: ``Autopilot`` is the contract, the built-in one is ``QuadtrackAutopilot``."""
    classes: dict[str, list[str]] = {}
    for name, path in _modules().items():
        for node in ast.parse(path.read_text()).body:
            if isinstance(node, ast.ClassDef):
                classes.setdefault(node.name, []).append(name)
    assert {c: m for c, m in classes.items() if len(m) > 1} == {}


@pytest.mark.parametrize("module", ["quadtrack.tools.cli", "quadtrack.tools.runner", "quadtrack.envs.track"])
def test_one_pipeline_from_a_scenario_to_its_metrics(module: str) -> None:
    """``quadtrack run``, the bench and sweep workers (the runner) and the Gym env each go through
    ``quadtrack.loop.flight.Flight``: none builds the parts, the recorder or the metrics itself."""
    graph = _import_graph()
    assert "quadtrack.loop.flight" in graph[module]
    names = {
        a.name
        for node in ast.walk(ast.parse(_modules()[module].read_text()))
        if isinstance(node, ast.ImportFrom)
        for a in node.names
    }
    assert not names & {"build", "scenario_metrics", "RerunRecorder", "DownCamera"}, names
    assert "quadtrack.loop.build" not in graph[module]


TIMING = re.compile(
    r"\b\d+(\.\d+)? ?(us|µs)\b|\b(took|costs?|takes) (about |up to )?\d+(\.\d+)? ?(s|ms|us|µs|%)\b"
    r"|\d+(\.\d+)?x (faster|slower)|\d+(\.\d+)? times (as long|faster|slower)"
)


def test_no_docstring_or_comment_quotes_a_measured_speed() -> None:
    """Measured speeds go stale: they belong in the speed tables of the documentation (``benchmarks/``), not in
    the code's docstrings and comments."""
    found = [
        f"{path.relative_to(ROOT)}:{n}: {line.strip()}"
        for path in _modules().values()
        for n, line in enumerate(path.read_text().splitlines(), 1)
        if TIMING.search(line)
    ]
    assert found == []
    assert TIMING.search("costs about 25 us a call") and TIMING.search("4 times faster per solve")
