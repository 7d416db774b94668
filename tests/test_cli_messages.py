"""What the command line says (issue 33's smaller items): ``check`` reports every file's problem, a bracket left
open is pointed at where it opened, a run that failed prints only what it has (with its seed), counts agree with
their nouns, and ``render``, ``check`` and ``schema`` explain their arguments."""

from __future__ import annotations

from pathlib import Path

import pytest

from quadtrack.errors import ConfigError
from quadtrack.loop.metrics import Metrics
from quadtrack.paths import SCENARIOS
from quadtrack.scenario import parse_yaml
from quadtrack.tools.cli import build_parser, main, summary

PAPER = SCENARIOS / "paper" / "straight_1.25.yaml"


def test_check_reports_every_files_problem_a_missing_one_too(tmp_path: Path, capsys) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nseed: 0\nduration_s: -1\n")
    missing = tmp_path / "missing.yaml"
    assert main(["check", str(missing), str(bad), str(PAPER), str(tmp_path / "nothing")]) == 2
    captured = capsys.readouterr()
    errors = captured.err.splitlines()
    assert len(errors) == 3
    assert f"quadtrack: error: {missing}: no such file or directory" in errors
    assert any(line.startswith(f"quadtrack: error: {bad}: duration_s") for line in errors)
    assert f"{PAPER}: ok (paper-straight-1.25, 20 s)" in captured.out
    assert main(["check", str(PAPER), str(PAPER.parent)]) == 0  # a file reached twice is checked once
    assert capsys.readouterr().out.count("paper-straight-1.25") == 1


@pytest.mark.parametrize(
    ("text", "where", "what"),
    [
        ("name: x\ncar: {start: [1, 2\nseed: 0\nduration_s: 1\n", "line 2, column 14", "flow sequence"),
        ("name: x\ncar: {start: 1\nseed: 0\n", "line 2, column 6", "flow mapping"),
        ("name: 'x\nseed: 0\n", "line 1, column 7", "quoted scalar"),
    ],
)
def test_a_bracket_left_open_is_pointed_at_where_it_opened(text: str, where: str, what: str) -> None:
    with pytest.raises(ConfigError) as info:
        parse_yaml(text, "s.yaml")
    message = str(info.value)
    assert message.startswith(f"s.yaml: not valid YAML at {where}: the {what} begun there is not closed (")
    assert "\n" not in message


def test_other_yaml_errors_point_where_the_parser_stopped() -> None:
    with pytest.raises(ConfigError, match=r"s\.yaml: not valid YAML at line 2, column 3: mapping values"):
        parse_yaml("a: 1\n b: 2\n", "s.yaml")


def test_a_failed_run_prints_its_seed_and_only_what_it_has() -> None:
    m = Metrics.failed("paper-x", 3, "ValueError: the controller's command is NaN at 0.20 s", 0.5).to_dict()
    m["sim_time_s"], m["camera"]["measurements"] = 0.2, 1
    m["tracking"]["pos_rmse_steady_m"], m["camera"]["in_view_fraction"] = 0.5, 1.0  # a few steps' figures
    text = summary(m, None, Path("m.json"))
    lines = text.splitlines()
    assert lines[0] == "paper-x seed 3: error (ValueError: the controller's command is NaN at 0.20 s)"
    assert lines[1] == "  ended       after 0.20 s simulated, 1 frame in"
    assert "steady" not in text and "picture" not in text and "solver" not in text
    assert lines[-1] == "  metrics     m.json"


def test_counts_agree_with_their_nouns_and_the_wait_for_the_car_is_said() -> None:
    m = Metrics.failed("paper-x", 0, "", 1.0).to_dict()
    m.update(status="ok", reason=None, sim_time_s=2.0, wall_time_s=1.0, realtime_factor=2.0)
    m["camera"].update(measurements=1, dropped=4)
    m["solver"].update(solves=1, solve_ms_median=0.5, solve_ms_p99=0.5)
    m["tracking"].update(acquired=True, acquire_s=1.5)
    text = summary(m, None, None)
    assert "  camera      1 frame, 4 dropped" in text and "1 solve, 0 not solved" in text
    assert "  acquired    the first frame taken at 1.50 s" in text
    m["tracking"].update(acquired=False, acquire_s=None)
    m["camera"].update(measurements=0)
    text = summary(m, None, None)
    assert "0 frames" in text and "  acquired    never: no frame of the car" in text
    m["tracking"].update(acquired=True, acquire_s=0.0)
    assert "acquired" not in summary(m, None, None)  # the car in the first picture: nothing to say


@pytest.mark.parametrize(
    ("command", "expected"),
    [
        ("render", ["scenario YAML file", "override a scenario value", "PNG file to write"]),
        ("check", ["scenario YAMLs", "every file"]),
        ("schema", ["JSON Schema", "no arguments"]),
    ],
)
def test_render_check_and_schema_explain_their_arguments(command: str, expected: list[str]) -> None:
    sub = build_parser()._subparsers._group_actions[0].choices[command]  # type: ignore[union-attr]
    text = " ".join(sub.format_help().split())
    for words in expected:
        assert words in text
    for action in sub._actions:
        assert action.help, f"{command} {action.dest} has no help"
