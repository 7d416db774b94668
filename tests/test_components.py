"""The simulated world's components: car models and sensors behind their seams (``quadtrack.contracts``), named
by a scenario's ``kind`` as the flight parts are."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from quadtrack import plugins
from quadtrack.components.replay import read_track, write_track
from quadtrack.loop.build import build
from quadtrack.loop.closed_loop import NullRecorder, Stepper
from quadtrack.loop.metrics import scenario_metrics
from quadtrack.scenario import load_scenario
from quadtrack.tools.cli import main

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "scenarios" / "paper" / "straight_1.25.yaml"
WEAVE = ROOT / "scenarios" / "traffic" / "weaving_3.yaml"


def fly(path: Path, *overrides: str) -> tuple[Any, dict[str, Any]]:
    scenario = load_scenario(path, list(overrides))
    parts = build(scenario)
    trace, outcome = parts.run(NullRecorder())
    metrics = scenario_metrics(scenario, trace, outcome, scenario.label, scenario.seed, (), parts.algorithm)
    return trace, metrics.to_dict()


def record_track(path: Path, into: Path, extra_s: float = 1.0) -> Path:
    """The car's truth of a unicycle run, a control step a row, written as a track that outlasts the run."""
    scenario = load_scenario(path)
    trace, _ = fly(path, f"duration_s={scenario.duration_s + extra_s}")
    p = trace.view("car_pos")
    write_track(str(into), trace.view("t"), p[:, 0], p[:, 1], trace.view("car_yaw"))
    return into


def replayed(scenario: Path, track: Path, tmp_path: Path) -> Path:
    """The scenario with its car replaced by the replay of ``track`` (given by a path relative to the file)."""
    data = yaml.safe_load(scenario.read_text())
    data["car"] = {"kind": "replay", "params": {"path": track.name}}
    out = tmp_path / f"replay-{scenario.stem}.yaml"
    out.write_text(yaml.safe_dump(data))
    return out


def test_the_built_in_components_are_registered_and_listed() -> None:
    assert {"unicycle", "replay"} <= set(plugins.installed("car"))
    assert {"state", "shim", "rendered"} <= set(plugins.installed("sensor"))
    assert {"track", "land", "grasp"} <= set(plugins.installed("mission"))
    listing = plugins.listing()
    assert "quadtrack.cars (car.kind):" in listing and "quadtrack.sensors (sensors.NAME.kind):" in listing
    assert "quadtrack.missions (quad.mission.kind):" in listing
    fixtures = listing.split("quadtrack.fixtures", 1)[1]  # the world's fixtures, last
    assert "payload" in fixtures and "quadtrack.components.payload:Payload" in fixtures


def test_a_track_is_read_back_exactly(tmp_path: Path) -> None:
    t = np.arange(6) * 0.1 + 5.0
    write_track(str(tmp_path / "t.csv"), t, t * 2, -t, np.array([3.0, 3.1, -3.1, -3.0, 3.1, 3.0]))
    track = read_track(str(tmp_path / "t.csv"))
    assert np.array_equal(track.t, t - 5.0) and np.array_equal(track.x, t * 2)
    assert np.all(np.abs(np.diff(track.yaw)) < 0.3)  # unwrapped across +-pi


@pytest.mark.slow
def test_a_replay_of_the_unicycles_own_truth_tracks_as_the_unicycle(tmp_path: Path) -> None:
    track = record_track(PAPER, tmp_path / "paper.csv")
    trace_u, unicycle = fly(PAPER)
    trace_r, replay = fly(replayed(PAPER, track, tmp_path))
    assert replay["status"] == "ok"
    # the car's body and truth follow the replay: its truth is the recording's, to the spline's interpolation
    assert np.max(np.abs(trace_r.view("car_pos") - trace_u.view("car_pos"))) < 1e-9
    assert replay["tracking"]["pos_rmse_steady_m"] == pytest.approx(unicycle["tracking"]["pos_rmse_steady_m"], abs=2e-3)
    assert replay["algorithm"] == unicycle["algorithm"]  # the car is the world, not the algorithm


@pytest.mark.slow
def test_a_replay_of_a_recorded_weave_is_tracked(tmp_path: Path) -> None:
    track = record_track(WEAVE, tmp_path / "weave.csv")
    trace, metrics = fly(replayed(WEAVE, track, tmp_path))
    assert metrics["status"] == "ok"
    assert metrics["tracking"]["pos_rmse_steady_m"] < 0.05
    speed = trace.view("car_speed")
    assert speed.max() > 2.5 and np.ptp(trace.view("car_yaw")) > 0.3  # it weaves, at speed


def one_line_error(capsys: pytest.CaptureFixture[str], args: list[str]) -> str:
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0], err
    return err[0]


@pytest.mark.parametrize(
    ("text", "says"),
    [
        ("t_s,x_m,y_m\n0,0,0\n1,1,0\n2,2,0\n3,3,0\n", "line 1: no column yaw_rad"),
        ("t_s,x_m,y_m,yaw_rad\n0,0,0,0\n1,1,0,0\n0.5,2,0,0\n3,3,0,0\n", "line 4: t_s must increase, got 0.5 after 1"),
        ("t_s,x_m,y_m,yaw_rad\n0,0,0,0\n1,1,0,0\n2,x,0,0\n3,3,0,0\n", "line 4: x_m 'x' is not a number"),
        ("t_s,x_m,y_m,yaw_rad\n0,0,0,0\n1,1,0,0\n2,2,0,0\n3,3,0,0\n", "lasts 3 s, shorter than the run"),
    ],
)
def test_a_bad_track_is_a_one_line_load_error_naming_the_file_and_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, says: str
) -> None:
    (tmp_path / "track.csv").write_text(text)
    scenario = tmp_path / "s.yaml"
    scenario.write_text(
        yaml.safe_dump({"seed": 0, "duration_s": 5, "car": {"kind": "replay", "params": {"path": "track.csv"}}})
    )
    for verb in ("check", "run"):
        line = one_line_error(capsys, [verb, str(scenario)])
        assert "car.params.path" in line and says in line, line
        if "line" in says:
            assert "track.csv" in line


def test_the_unicycles_keys_are_refused_for_another_car_model(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scenario = tmp_path / "s.yaml"
    car = {"kind": "replay", "params": {"path": "t.csv"}, "program": [{"until_s": 1, "accel_mps2": 1}]}
    scenario.write_text(yaml.safe_dump({"seed": 0, "duration_s": 5, "car": car}))
    assert "car.program drives the unicycle" in one_line_error(capsys, ["check", str(scenario)])


GPS = ["sensors={gps: {kind: 'plugin_gps:CarGPS', params: {rate_hz: 1, noise_m: 2}}}", "duration_s=8"]


@pytest.mark.slow
def test_a_sensor_from_outside_the_package_delivers_its_messages_by_name() -> None:
    scenario = load_scenario(PAPER, GPS)
    parts = build(scenario)
    loop = Stepper(parts.plant, parts.config, parts.autopilot.horizon_times, parts.autopilot.mode_names)
    fixes = []
    while (obs := loop.observe()) is not None:
        if "gps" in obs.messages:
            fixes.append((obs.t, obs.messages["gps"], loop.truth.car_position.copy()))
        loop.apply(*parts.autopilot.step(obs))
    outcome = loop.finish()
    assert outcome.status == "ok"
    assert [round(t, 6) for t, _, _ in fixes] == [float(k) for k in range(8)]  # 1 Hz, from t = 0
    errors = np.array([fix.position_m[0:2] - car[0:2] for _, fix, car in fixes])
    assert 0.5 < np.sqrt(np.mean(errors**2)) < 5.0  # metres of noise, as asked
    # its own columns are in the trace, under its name
    fresh = loop.trace.view("sensors.gps.fresh")
    assert fresh.sum() == 8 and np.array_equal(
        loop.trace.view("sensors.gps.fix_m")[fresh][:, 0:2], [f.position_m[0:2] for _, f, _ in fixes]
    )
    # the sensor draws from a stream of its own: the rest of the run is the run without it, bit for bit
    trace_without, _ = fly(PAPER, "duration_s=8")
    assert np.array_equal(loop.trace.view("quad_pos"), trace_without.view("quad_pos"))
    _, metrics = fly(PAPER, *GPS)
    assert metrics["components"] == {"sensors.gps": {"fixes": 8}}  # its summary, in the metrics


def test_a_sensors_params_and_name_are_checked_at_load(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    def check(sensors: dict[str, Any]) -> str:
        path = tmp_path / "s.yaml"
        path.write_text(yaml.safe_dump({"seed": 0, "duration_s": 2, "sensors": sensors}))
        return one_line_error(capsys, ["check", str(path)])

    line = check({"gps": {"kind": "plugin_gps:CarGPS", "params": {"rate": 1}}})
    assert "sensors.gps.params.rate" in line and "did you mean rate_hz" in line
    assert "sensors.camera" in check({"camera": {"kind": "shim"}})
    line = check({"gps": {"kind": "nope"}})
    assert "sensors.gps.kind" in line and "no sensor named 'nope'" in line


BICYCLE = [
    "car.kind=bicycle",
    "car.program=[]",
    "car.params={program: [{until_s: 2, accel_mps2: 1}, {until_s: 8}, {until_s: 14, steer_deg: 8}, {until_s: 20}]}",
]


@pytest.mark.slow
def test_a_third_party_car_model_flies_by_its_entry_point() -> None:
    pytest.importorskip("quadtrack_bicycle")  # the test command installs examples/bicycle (CI checks it is there)
    trace, metrics = fly(PAPER, *BICYCLE)
    assert metrics["status"] == "ok" and metrics["tracking"]["pos_rmse_steady_m"] < 0.03
    yaw = trace.view("car_yaw")
    rate = np.diff(yaw) / trace.dt
    assert yaw[-1] - yaw[0] > 0.5  # it turned
    assert np.max(np.abs(np.diff(rate))) < 0.05  # its steering is rate-limited: no step in the yaw rate
    top = np.max(trace.view("car_speed")) * np.tan(np.radians(8.0)) / 2.7  # v tan(delta) / L at the commanded angle
    assert top - 1e-3 < np.max(rate) < top + 1e-3


HOVER = "quad.mission={kind: 'plugin_hover:Hover', params: {point_m: [3.0, -2.0, 1.5], yaw_deg: 30}}"


@pytest.mark.slow
def test_a_mission_from_outside_the_package_flies_through_the_mission_seam() -> None:
    trace, metrics = fly(PAPER, HOVER, "duration_s=8")
    # the run is judged by how it tracked the car, which this mission leaves: honestly not_tracking, not an error
    assert metrics["status"] == "not_tracking"
    end = trace.view("quad_pos")[-1]
    assert np.linalg.norm(end - [3.0, -2.0, 1.5]) < 0.05  # it hovers where its mission says, not over the car
    assert abs(trace.view("quad_rpy")[-1, 2] - np.radians(30)) < 0.02
    assert metrics["algorithm"]["label"] == "default"  # a mission is what the flight is for, not the algorithm


def test_a_missions_params_are_checked_at_load(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "s.yaml"
    mission = {"kind": "plugin_hover:Hover", "params": {"point": [0, 0, 1]}}
    path.write_text(yaml.safe_dump({"seed": 0, "duration_s": 2, "quad": {"mission": mission}}))
    line = one_line_error(capsys, ["check", str(path)])
    assert "quad.mission.params.point" in line and "did you mean point_m" in line
