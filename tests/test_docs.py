"""The site's scenario reference documents every scenario key, the README its two set-up commands; the shipped
JSON Schema is current."""

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import pytest

from quadtrack.keys import declarations, leaf_keys, table, unit_of
from quadtrack.scenario import Scenario, json_schema
from quadtrack.section import Derived, Section, derived, take
from quadtrack.settings import Setting

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()
KEYS_PAGE = ROOT / "docs" / "reference" / "scenario-keys.md"
SCENARIOS_PAGE = ROOT / "docs" / "scenarios.md"


def test_every_scenario_key_has_a_unit_and_meaning() -> None:
    keys = leaf_keys(Scenario)
    declared = declarations(Scenario)  # raises for a key without a Setting
    assert list(declared) == keys and all(s.meaning.strip() for s in declared.values())
    assert {
        "car.program[].until_s",
        "car.random.max_speed_mps",
        "quad.sensing.rate_hz",
        "world.wind.changes[].from_s",
        "mpc.solver_max_iter",
        "mpc.floor_margin_m",
        "quad.mission.start_s",
    } <= set(keys)
    assert declared["mpc.horizon"].unit == "steps" and declared["estimator.history_s"].unit == "s"
    assert unit_of(Scenario, "car.program.2.until_s") == "s" and unit_of(Scenario, "mpc.position_weight.0") == "1/m^2"


def test_a_key_without_a_setting_has_no_table() -> None:
    class Bare(Section):
        declared: Annotated[float, Setting("m", "a key with a unit and meaning")] = 1.0
        bare: float = 0.0

    with pytest.raises(TypeError, match="bare declares no Setting"):
        table(Bare)

    @dataclass(frozen=True)
    class Config:
        gain: float = 1.0

    with pytest.raises(TypeError, match=r"Config\.gain declares no Setting"):
        derived(take(Config, "gain"))(type("GainSection", (Derived,), {}))

    with pytest.raises(TypeError, match="states its bounds with Field"):  # a pydantic section would not apply them

        class Bounded(Section):
            x: Annotated[float, Setting("m", "a bounded key", gt=0.0)] = 1.0


def test_derived_sections_keep_the_dataclasses_settings() -> None:
    """The mpc section's keys are MPCConfig's, OSQPSettings.max_iter and two AutopilotConfig fields, each with its
    declared default and bounds; a dataclass's cross-field rule is the section's error."""
    from quadtrack.control.autopilot import AutopilotConfig
    from quadtrack.control.mpc import MPCConfig
    from quadtrack.scenario import MPCSection

    mpc = MPCSection(horizon=12, control_horizon=4, solver_max_iter=50, offset_free=False)
    config = mpc.to_config()
    assert (config.horizon, config.control_horizon, config.osqp.max_iter) == (12, 4, 50)
    assert config.slack_penalty == MPCConfig().slack_penalty  # not a scenario key: the dataclass's default
    assert mpc.values(AutopilotConfig) == {"floor_margin_m": AutopilotConfig().floor_margin_m, "offset_free": False}
    assert "slack_penalty" not in MPCSection.model_fields
    with pytest.raises(ValueError, match=r"must be in 1\.\.horizon"):
        MPCSection(horizon=5, control_horizon=6)
    with pytest.raises(ValueError, match="greater than or equal to 2"):
        MPCSection(horizon=1)


def test_the_key_page_is_the_models() -> None:
    """The page's table is ``table(Scenario)``, its cells' pipes escaped; regenerate with
    ``python docs/gen_reference.py``."""
    page = KEYS_PAGE.read_text()
    head, rule, *rows = table(Scenario).splitlines()
    cells = (row[2:-2].split(" | ", 3) for row in rows)  # key, unit, default, meaning: a meaning may hold a pipe
    escaped = ["| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in cells]
    assert "\n".join([head, rule, *escaped]) in page
    assert page.count("\n| `") == len(leaf_keys(Scenario)) and "v \\|u1\\| at most" in page


def test_shipped_schema_is_current_and_describes_every_key() -> None:
    shipped = json.loads((ROOT / "docs" / "scenario.schema.json").read_text())
    assert shipped == json_schema(), "regenerate: quadtrack schema > docs/scenario.schema.json"
    assert shipped["properties"]["duration_s"]["unit"] == "s"
    speed = shipped["$defs"]["CarStart"]["properties"]["speed_mps"]
    assert speed["unit"] == "m/s" and "start speed" in speed["description"]
    assert "yaml-language-server: $schema=../../docs/scenario.schema.json" in SCENARIOS_PAGE.read_text()


def test_readme_has_the_two_setup_commands() -> None:
    for marker in ("<!-- main-command -->", "<!-- test-command -->"):
        block = README.split(marker, 1)[1].split("```")[1].strip()
        assert block.count("\n") == 0 and block.startswith("python -m pip install")
