import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("package", ["estimation", "control"])
def test_pure_packages_never_import_mujoco_or_rerun(package: str) -> None:
    modules = sorted(p.stem for p in (ROOT / package).glob("*.py") if p.stem != "__init__")
    code = (
        "import sys\n"
        + "".join(f"import {package}.{m}\n" for m in modules)
        + "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('mujoco', 'rerun'))\n"
        + "print(','.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert out.stdout.strip() == "", f"{package} pulled in {out.stdout.strip()}"


def test_only_one_module_imports_rerun() -> None:
    importers = [
        p.relative_to(ROOT).as_posix()
        for folder in ("sim", "estimation", "control")
        for p in (ROOT / folder).glob("*.py")
        if "import rerun" in p.read_text()
    ]
    assert importers == ["sim/recording.py"]
