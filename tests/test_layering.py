"""What may import what: the pure packages and the autopilot never pull in MuJoCo or Rerun, one module imports
Rerun, and the installed distribution claims no top-level name but ``quadtrack``."""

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
@pytest.mark.parametrize("module", ["plant", "camera", "sensing", "world", "car", "aero", "noise"])
def test_the_plant_and_its_sensors_import_nothing_of_the_autopilot_s_packages(module: str) -> None:
    """The plant owns the truth; what the autopilot's parts compute (quadtrack.control, quadtrack.estimation)
    is judged by it and shares no code with it."""
    loaded = _imports_in_a_fresh_interpreter([f"quadtrack.{module}"], EVERYTHING)
    assert f"quadtrack.{module}" in loaded
    assert not {m for m in loaded if m.startswith(("quadtrack.control", "quadtrack.estimation"))}


@pytest.mark.slow
def test_loading_a_scenario_does_not_import_mujoco() -> None:
    assert _imports_in_a_fresh_interpreter(["quadtrack.scenario", "quadtrack.metrics"]) == set()


def test_only_one_module_imports_rerun() -> None:
    importers = [
        p.relative_to(ROOT).as_posix()
        for folder in ("sim", "estimation", "control")
        for p in (ROOT / folder).glob("*.py")
        if re.search(r"^\s*(import rerun|from rerun)(\s|\.|$)", p.read_text(), re.MULTILINE)
    ]
    assert importers == ["sim/recording.py"]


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
