"""Where the project's data files live (the repository root: assets/ and scenarios/)."""

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
ASSETS = ROOT / "assets"
SCENE_XML = ASSETS / "scene.xml"
SCENARIOS = ROOT / "scenarios"
