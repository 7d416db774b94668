import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from quadtrack import __version__
from quadtrack.loop.build import build
from quadtrack.loop.closed_loop import STAGES
from quadtrack.loop.metrics import Metrics, compute, dotted_keys
from quadtrack.paths import SCENARIOS
from quadtrack.scenario import load_scenario
from quadtrack.tools.cli import main

PAPER = SCENARIOS / "paper" / "straight_1.25.yaml"


def write_scenario(tmp_path: Path, **changes) -> Path:
    data = yaml.safe_load(PAPER.read_text())
    data.update(changes)
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture(scope="module")
def five_second_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    scenario = write_scenario(out, duration_s=5.0)
    rrd, metrics = out / "run.rrd", out / "metrics.json"
    code = main(["run", str(scenario), "--rrd", str(rrd), "--metrics", str(metrics), "--quiet"])
    return code, rrd, json.loads(metrics.read_text())


@pytest.mark.slow
def test_five_second_run_converges(five_second_run) -> None:
    code, _, metrics = five_second_run
    assert code == 0 and metrics["status"] == "ok" and metrics["reason"] is None
    assert metrics["tracking"]["pos_err_final_m"] < 0.05
    assert metrics["tracking"]["settle_time_s"] is not None and metrics["tracking"]["settle_time_s"] < 4.0
    assert metrics["tracking"]["pos_rmse_m"] > metrics["tracking"]["pos_rmse_steady_m"]  # it started 1.2 m off


@pytest.mark.slow
def test_metrics_json_is_exactly_the_contract(five_second_run) -> None:
    _, _, m = five_second_run
    Metrics.model_validate(m)  # every field of the right type, no unknown key
    # and none missing (a run that failed before its parts were built names no algorithm)
    assert {k for k in dotted_keys(m) if not k.startswith("algorithm.")} | {"algorithm"} == dotted_keys(
        Metrics.failed("x", 0, "r", 0.0).to_dict()
    )
    assert m["algorithm"]["label"] == "default" and set(m["algorithm"]["parts"]) == {
        "estimator", "predictor", "controller", "autopilot"
    }  # fmt: skip
    assert m["algorithm"]["parts"]["controller"] == {
        "kind": "lmpc", "target": "quadtrack.builtins:lmpc", "package": "quadtrack", "version": __version__,
        "sha256": None, "params": {},  # a registered plugin: no file hash; the scenario's params, as given
    }  # fmt: skip
    assert set(m["stages_s"]) == set(STAGES)
    assert m["scenario"] == "paper-straight-1.25" and m["seed"] == 0
    assert m["sim_time_s"] == pytest.approx(5.0)
    assert m["realtime_factor"] == pytest.approx(m["sim_time_s"] / m["wall_time_s"])
    assert m["solver"]["solves"] == 250 and m["solver"]["not_solved"] == 0
    assert 0 < m["solver"]["solve_ms_median"] <= m["solver"]["solve_ms_p99"]
    assert m["camera"]["measurements"] == 50 and m["camera"]["dropped"] == 0
    assert 0 < m["compute"]["step_ms_median"] <= m["compute"]["step_ms_p99"]  # every step's observation to command
    assert 0 < m["estimation"]["pos_rmse_m"] < 0.05
    assert 0 < m["prediction"]["pos_rmse_horizon_m"] < 0.3


@pytest.mark.slow
def test_recording_reads_back(five_second_run) -> None:
    """The streamed recording holds the scene, the layout, and every entity the blueprint shows, in chunks of at
    most BLOCK_ROWS rows."""
    from rerun.chunk import RrdReader

    from quadtrack.loop.closed_loop import BLOCK_ROWS
    from quadtrack.loop.recording import ENTITY_PATHS, STRIP_CHUNK_POINTS

    _, rrd, _ = five_second_run
    assert not rrd.with_name(rrd.stem + ".partial.rrd").exists()  # renamed into place when the run ended
    reader = RrdReader(rrd)
    assert [r.application_id for r in reader.recordings()] == ["quadtrack"]
    assert len(reader.blueprints()) == 1  # the default layout is stored in the file
    store = reader.store()
    paths = set(store.schema().entity_paths())
    for entity in (*ENTITY_PATHS, "world/quad/geoms/quad_core", "world/car/geoms/car_chassis", "world/quad/eye"):
        assert "/" + entity in paths, entity
    rows: dict[str, int] = {}
    chunks: dict[str, int] = {}
    timelines: dict[str, set[str]] = {}
    for chunk in store.stream().to_chunks():
        if chunk.is_static:
            continue
        assert chunk.num_rows <= BLOCK_ROWS
        if chunk.entity_path in ("/world/plan/quad", "/world/prediction/car"):  # paths of P = 30 points
            assert chunk.num_rows * 30 <= STRIP_CHUNK_POINTS  # small chunks: reading one costs its size squared
        rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
        chunks[chunk.entity_path] = chunks.get(chunk.entity_path, 0) + 1
        timelines.setdefault(chunk.entity_path, set()).update(chunk.timeline_names)
    assert rows["/world/quad"] == 250 and rows["/plots/tracking_error/norm"] == 250
    assert rows["/world/trail/quad"] == 250  # one point per step: the trail is a time range of points
    # 68 paths a chunk; more chunks when the run took over a second (rows go out at least every second)
    assert rows["/world/plan/quad"] == 250 and chunks["/world/plan/quad"] >= 4
    assert timelines["/world/quad"] == {"sim_time", "step"}
    assert rows["/world/camera/measurements"] == 50
    assert rows["/world/estimate"] == 250  # the first frame arrives at t = 0
    assert rows["/plots/prediction_error/horizon"] == 250 - 30  # from the first prediction's horizon on


@pytest.mark.slow
def test_set_overrides_a_value(tmp_path: Path) -> None:
    scenario = load_scenario(PAPER, ["car.start.speed_mps=2.5", "camera.noise=4e-4", "car.program.0.until_s=7"])
    assert scenario.car.start.speed_mps == 2.5 and scenario.camera.noise == 4e-4
    assert scenario.car.program[0].until_s == 7.0
    metrics = tmp_path / "m.json"
    code = main(
        ["run", str(PAPER), "--no-rrd", "--quiet", "--metrics", str(metrics), "--set", "duration_s=3.0", "--seed", "3"]
    )
    m = json.loads(metrics.read_text())
    assert code == 0 and m["sim_time_s"] == pytest.approx(3.0) and m["seed"] == 3
    assert m["overrides"] == ["duration_s=3.0"]


def test_invalid_scenario_exits_2_naming_the_field(tmp_path: Path, capsys) -> None:
    bad = write_scenario(tmp_path, rates_hz={"physics": 500, "control": 60, "camera": 10})
    assert main(["run", str(bad), "--no-rrd"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(bad) in err and "rates_hz" in err and "Traceback" not in err
    assert main(["run", str(PAPER), "--no-rrd", "--set", "car.start.speed=1"]) == 2
    assert "car.start.speed: unknown key" in capsys.readouterr().err


def test_run_records_even_when_it_diverges(tmp_path: Path) -> None:
    """A minimum altitude above the start altitude: the quad is declared lost at once, outputs still written."""
    scenario = write_scenario(tmp_path, duration_s=3.0, limits={"min_altitude_m": 2.0})
    rrd, metrics = tmp_path / "d.rrd", tmp_path / "d.json"
    assert main(["run", str(scenario), "--rrd", str(rrd), "--metrics", str(metrics), "--quiet"]) == 1
    m = json.loads(metrics.read_text())
    assert m["status"] == "diverged" and "hit the ground" in m["reason"]
    assert rrd.is_file()


@pytest.mark.slow
def test_loop_deterministic_with_and_without_recording(tmp_path: Path) -> None:
    scenario = load_scenario(PAPER, ["duration_s=2.0"])
    from quadtrack.loop.recording import RerunRecorder

    a, oa = build(scenario).run()
    b, ob = build(scenario).run(RerunRecorder(tmp_path / "x.rrd", "x"))
    ma, mb = compute(a, oa, "x", 0).to_dict(), compute(b, ob, "x", 0).to_dict()
    for key in ("tracking", "estimation", "prediction", "camera"):
        assert ma[key] == mb[key]
    np.testing.assert_array_equal(a.view("quad_pos"), b.view("quad_pos"))


@pytest.mark.slow
def test_render_writes_a_picture(tmp_path: Path) -> None:
    import matplotlib.image

    out = tmp_path / "frame.png"
    assert main(["render", str(PAPER), "--time", "0.5", "--out", str(out)]) == 0
    image = matplotlib.image.imread(out)
    assert image.shape[:2] == (540, 960) and image.std() > 0.01  # a picture, not a blank frame
    assert main(["render", str(PAPER), "--time", "99", "--out", str(out)]) == 2


def test_schema_check_and_view_verbs(tmp_path: Path, capsys) -> None:
    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert set(schema["required"]) == {"seed", "duration_s"}
    assert {"rates_hz", "car", "camera", "quad"} <= set(schema["properties"])
    files = sorted(SCENARIOS.rglob("*.yaml"))
    assert len(files) >= 13
    assert main(["check", *map(str, files)]) == 0
    assert capsys.readouterr().out.count(": ok (") == len(files)
    assert main(["view", str(tmp_path / "missing.rrd")]) == 2
    assert "missing.rrd: no such recording" in capsys.readouterr().err


def test_version_and_help(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0 and capsys.readouterr().out.startswith("quadtrack 0.")
    assert main([]) == 2
    help_text = capsys.readouterr().out
    for verb in ("run", "view", "render", "schema", "check", "bench"):
        assert verb in help_text


def test_covariance_ellipsoids_point_along_the_principal_axes() -> None:
    from quadtrack.loop.recording import ellipsoid_axes

    angle = np.radians(30.0)
    rot = np.array([[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]])
    cov = rot @ np.diag([0.04, 0.01, 0.0025]) @ rot.T
    half, quats = ellipsoid_axes(cov[None])
    x, y, z, w = quats[0]
    # rotate each local axis by the quaternion: the axis with the largest half size is the 0.2 m direction
    r = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
    major = r[:, int(np.argmax(half[0]))]
    assert sorted(half[0]) == pytest.approx([0.1, 0.2, 0.4])  # 2 sigma
    assert abs(major @ rot[:, 0]) == pytest.approx(1.0)
