"""Faults and bad input: each is injected and the promised behaviour asserted (issue: robustness)."""

from __future__ import annotations

import copy
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from stopping import stop_with

from quadtrack.control.mpc import QPResult
from quadtrack.errors import ConfigError
from quadtrack.geometry import rpy_to_quat
from quadtrack.loop.build import build
from quadtrack.loop.metrics import compute, scenario_metrics, tracking_error, write_atomic
from quadtrack.paths import SCENARIOS
from quadtrack.scenario import load_scenario, validate
from quadtrack.tools.cli import main

PAPER = SCENARIOS / "paper" / "straight_1.25.yaml"
BASE = yaml.safe_load(PAPER.read_text())


def rrd_verify(path: Path) -> bool:
    out = subprocess.run(["rerun", "rrd", "verify", str(path)], capture_output=True, text=True)
    return out.returncode == 0


# -- bad input ---------------------------------------------------------------------------------------------
def _with(**changes):
    data = json.loads(json.dumps(BASE))
    for dotted, value in changes.items():
        node = data
        parts = dotted.split("__")
        for p in parts[:-1]:
            node = node.setdefault(p, {})
        if value is _DELETE:
            node.pop(parts[-1])
        else:
            node[parts[-1]] = value
    return yaml.safe_dump(data)


_DELETE = object()
BAD = {
    "empty file": ("", "empty"),
    "not yaml": ("seed: [1, 2\nduration_s: 3", "not valid YAML"),
    "not a mapping": ("- 1\n- 2\n", "mapping"),
    "duplicate key": ("seed: 1\nseed: 2\nduration_s: 5\n", "duplicate key"),
    "unknown key": (_with(colour="red"), "colour: unknown key"),
    "nested unknown key": (_with(car__start__speed=3), "car.start.speed: unknown key"),
    "missing seed": (_with(seed=_DELETE), "seed: required key is missing"),
    "missing duration": (_with(duration_s=_DELETE), "duration_s: required key is missing"),
    "wrong type": (_with(duration_s="long"), "duration_s:"),
    "rate as float": (_with(rates_hz={"physics": 500.5, "control": 50, "camera": 10}), "rates_hz.physics"),
    "nan": (_with(camera__noise=float("nan")), "camera.noise: must be a finite number"),
    "infinite": (_with(car__start__x_m=float("inf")), "car.start.x_m: must be a finite number"),
    "zero duration": (_with(duration_s=0.0), "duration_s:"),
    "negative duration": (_with(duration_s=-5.0), "duration_s:"),
    "zero rate": (_with(rates_hz={"physics": 0, "control": 50, "camera": 10}), "rates_hz.physics"),
    "negative noise": (_with(camera__noise=-1e-4), "camera.noise"),
    "zero noise": (_with(camera__noise=0.0), "camera.noise"),
    "negative process noise": (_with(car__process_noise=-1.0), "car.process_noise"),
    "rates do not divide": (_with(rates_hz={"physics": 500, "control": 60, "camera": 10}), "rates_hz"),
    "camera does not divide": (_with(rates_hz={"physics": 500, "control": 50, "camera": 20}), "rates_hz"),
    "program backwards": (
        _with(car__program=[{"until_s": 5.0}, {"until_s": 3.0}]),
        "car.program: until_s must increase",
    ),
    "offset of two numbers": (_with(quad__offset_m=[0.0, 1.0]), "quad.offset_m"),
    "offset not numbers": (_with(quad__offset_m=["a", 0, 1]), "quad.offset_m.0"),
    "a year": (_with(duration_s=3.15e7), "duration_s: must be at most 3600 s, got 31500000.0"),
    "10 MHz physics": (
        _with(rates_hz={"physics": 10_000_000, "control": 50, "camera": 10}),
        "rates_hz.physics: must be at most 10000 Hz, got 10000000",
    ),
    "negative seed": (_with(seed=-1), "seed:"),
    "unknown plugin": (_with(estimator={"kind": "ukff"}), "estimator.kind: no estimator named 'ukff'"),
    "known inputs on imm": (_with(estimator={"kind": "imm", "inputs": "known"}), "estimator"),
    "outage backwards": (_with(camera__outages=[[5.0, 2.0]]), "camera.outages"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_scenario_gives_one_clean_line_and_exit_2(case: str, tmp_path: Path, capsys) -> None:
    text, expected = BAD[case]
    path = tmp_path / f"{case.replace(' ', '_')}.yaml"
    path.write_text(text)
    assert main(["run", str(path), "--no-rrd"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    assert str(path) in err and expected in err, err
    assert "Traceback" not in err
    assert not (tmp_path / "runs").exists()


def test_missing_file_and_directory(tmp_path: Path, capsys) -> None:
    assert main(["run", str(tmp_path / "nope.yaml"), "--no-rrd"]) == 2
    assert "nope.yaml: no such file" in capsys.readouterr().err
    assert main(["check", str(tmp_path)]) == 2
    assert "no scenario files (*.yaml) in this directory" in capsys.readouterr().err
    assert main(["run", str(tmp_path), "--no-rrd"]) == 2
    assert "is a directory" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("override", "expected"),
    [
        ("car.start.speed_mps=-3", "car.start.speed_mps"),
        ("nonsense", "expected dotted.key=value"),
        ("car.program.5.until_s=3", "--set: car.program.5: no list item"),
        ("seed.x=3", "--set: seed: is not a section"),
        ("duration_s=.nan", "duration_s: must be a finite number"),
    ],
)
def test_bad_set_values(override: str, expected: str, capsys) -> None:
    assert main(["run", str(PAPER), "--no-rrd", "--set", override]) == 2
    err = capsys.readouterr().err
    assert expected in err and err.count("\n") == 1


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("scenarios: {paper-straight-1.25: {tracking.pos_rmse_steady_m: {maximum: 1}}}", "maximum"),
        ("scenarios: {paper-straight-1.25: {tracking.pos_rmse_steady_m: {}}}", "a bound needs max or min"),
        ("scenarios: {paper-straight-1.25: {tracking.pos_rmse_steady_m: {max: .nan}}}", "max"),
        ("thresholds: {}", "thresholds"),
        ("", "empty"),
    ],
)
def test_bad_baseline(text: str, expected: str, tmp_path: Path, capsys) -> None:
    path = tmp_path / "baseline.yaml"
    path.write_text(text)
    out = tmp_path / "bench"
    assert main(["bench", str(PAPER), "--trials", "1", "--jobs", "1", "--out", str(out), "--check", str(path)]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and expected in err and err.count("\n") == 1
    assert not (out / "results.jsonl").exists()  # nothing ran


def test_refuses_to_overwrite_the_input(tmp_path: Path, capsys) -> None:
    scenario = tmp_path / "s.yaml"
    scenario.write_text(PAPER.read_text())
    before = scenario.read_text()
    assert main(["run", str(scenario), "--no-rrd", "--metrics", str(scenario)]) == 2
    assert "refusing to overwrite the input" in capsys.readouterr().err
    assert scenario.read_text() == before


# -- property-based: the loader never fails in any other way ------------------------------------------------
finite = st.floats(min_value=-50, max_value=50, allow_nan=False)
valid_scenarios = st.fixed_dictionaries(
    {
        "seed": st.integers(0, 2**31),
        "duration_s": st.floats(0.1, 3600),
        "rates_hz": st.sampled_from(
            [
                {"physics": 500, "control": 50, "camera": 10},
                {"physics": 1000, "control": 100, "camera": 20},
                {"physics": 200, "control": 20, "camera": 5},
            ]
        ),
        "car": st.fixed_dictionaries(
            {
                "start": st.fixed_dictionaries(
                    {"x_m": finite, "y_m": finite, "yaw_deg": finite, "speed_mps": st.floats(0, 60)}
                ),
                "program": st.lists(st.floats(0.1, 100), max_size=4, unique=True).map(
                    lambda ends: [{"until_s": e, "yaw_rate_dps": 10.0} for e in sorted(ends)]
                ),
                "process_noise": st.floats(0, 1e-3),
            }
        ),
        "camera": st.fixed_dictionaries({"noise": st.floats(1e-8, 1.0), "dropout_prob": st.floats(0, 0.99)}),
        "quad": st.fixed_dictionaries(
            {
                "start": st.fixed_dictionaries({"z_m": st.floats(0.1, 100)}),
                # a height the quad can fly at: above the MPC's floor over the car (0.5 m), below its ceiling
                "offset_m": st.tuples(finite, finite, st.floats(0.5, 19.9)).map(list),
            }
        ),
    }
)
junk = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**12), 10**12),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=5),
    st.lists(st.integers(), max_size=3),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
)


@pytest.mark.slow
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(valid_scenarios)
def test_valid_scenarios_always_load(data: dict) -> None:
    scenario = validate(data, "generated.yaml", default_name="generated")
    assert scenario.seed == data["seed"] and scenario.name == "generated"


@pytest.mark.slow
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(valid_scenarios, st.data())
def test_broken_scenarios_always_give_the_clean_error(data: dict, draw) -> None:
    data = copy.deepcopy(data)  # the strategies share their sampled dicts between examples: never mutate those
    # break it: replace, delete or add one value somewhere in the tree
    node, path = data, []
    while isinstance(node, dict) and node and draw.draw(st.booleans()):
        key = draw.draw(st.sampled_from(sorted(node)))
        if not isinstance(node[key], dict):
            break
        path.append(key)
        node = node[key]
    action = draw.draw(st.sampled_from(["replace", "delete", "add"]))
    keys = sorted(node)
    must_fail = False  # mutations that can never leave a valid scenario
    if action == "add" or not keys:
        node["no_such_key"] = 1
        must_fail = True
    elif action == "delete":
        key = draw.draw(st.sampled_from(keys))
        del node[key]
        must_fail = not path and key in ("seed", "duration_s")
    else:
        key = draw.draw(st.sampled_from(keys))
        value = draw.draw(junk)
        node[key] = value
        must_fail = isinstance(value, float) and not math.isfinite(value)
    try:
        validate(data, "broken.yaml")
    except ConfigError as exc:
        # one line per problem, each naming the file and the field
        lines = str(exc).splitlines()
        assert lines and all(line.startswith("broken.yaml: ") for line in lines) and exc.field
        assert len(lines) == len(exc.problems) and all(field for field, _ in exc.problems)
    else:
        # other mutations may leave a valid scenario (an optional key deleted, a junk value that fits)
        assert not must_fail, f"accepted a scenario broken at {'.'.join(path) or 'top level'} ({action})"


# -- faults in the loop --------------------------------------------------------------------------------------
def short(overrides: list[str]):
    return build(load_scenario(PAPER, overrides))


def assert_thrusts_sane(trace, parts) -> None:
    thrusts = trace.view("thrusts")
    af = parts.autopilot.airframe
    assert np.all(np.isfinite(thrusts))
    assert np.all(thrusts >= af.thrust_min_n) and np.all(thrusts <= af.thrust_max_n)


def test_solver_that_never_converges_keeps_hovering() -> None:
    parts = short(["duration_s=3.0", "mpc.solver_max_iter=1"])
    trace, outcome = parts.run()
    assert outcome.status == "ok"
    assert outcome.not_solved == outcome.solves == 150
    assert_thrusts_sane(trace, parts)
    assert np.linalg.norm(trace.view("quad_pos")[-1] - trace.view("quad_pos")[0]) < 0.05  # hover fallback


@pytest.mark.slow
def test_intermittent_solver_failures_fall_back_to_the_plan() -> None:
    parts = short(["duration_s=8.0"])
    solver = parts.autopilot.controller.mpc._solver  # the LMPC plugin's OSQP, faults injected
    real_solve = solver.solve
    calls = {"n": 0}

    def flaky():
        calls["n"] += 1
        result = real_solve()
        failed = QPResult(np.full(result.x.shape, np.nan), result.y, "maximum iterations reached", 7, 1000)
        return failed if calls["n"] % 4 == 0 else result

    solver.solve = flaky
    trace, outcome = parts.run()
    assert outcome.not_solved == 100 and outcome.status == "ok"
    assert_thrusts_sane(trace, parts)
    m = compute(trace, outcome, "x", 0).to_dict()
    assert m["tracking"]["pos_err_final_m"] < 0.05


@pytest.mark.slow
def test_solver_returning_nan_is_never_applied() -> None:
    parts = short(["duration_s=2.0"])
    solver = parts.autopilot.controller.mpc._solver  # the LMPC plugin's OSQP, faults injected
    real_solve = solver.solve

    def poisoned():
        result = real_solve()
        result.x[:] = np.nan  # "solved", but garbage
        return result

    solver.solve = poisoned
    trace, outcome = parts.run()
    assert outcome.not_solved == outcome.solves
    assert_thrusts_sane(trace, parts)


@pytest.mark.slow
def test_camera_outage_coasts_and_recovers() -> None:
    parts = short(["duration_s=16.0", "camera.outages=[[8.0, 10.0]]"])
    trace, outcome = parts.run()
    assert outcome.status == "ok" and outcome.dropped == 20
    cov = np.trace(trace.view("est_cov"), axis1=1, axis2=2)
    assert cov[round(9.98 * 50)] > 20 * cov[round(7.98 * 50)]
    err = np.linalg.norm(tracking_error(trace), axis=1)
    assert err[round(9.98 * 50)] < 0.5  # the quad followed the coasting prediction
    assert err[(12 * 50) :].max() < 0.07  # and is back on the car once frames return
    assert parts.autopilot.estimator.stats.resets == 0


@pytest.mark.slow
def test_car_entering_the_field_of_view() -> None:
    """The car starts outside the camera's cone, drives under the quad, and is tracked from then on. The quad holds
    its start until the car comes (``quad.lost_after_s`` 5 s: the search for a car not seen yet begins then; by
    default, after 1 s, it would fly off along its heading ahead of this car, ``tests/test_acquisition.py``)."""
    parts = short(
        [
            "duration_s=12.0",
            "quad.lost_after_s=5.0",
            "camera.fov_half_angle_deg=30",
            "car.start.x_m=-4.0",
            "car.start.speed_mps=1.0",
            "quad.start.x_m=0.0",
            "quad.start.y_m=0.0",
        ]
    )
    trace, outcome = parts.run()
    assert outcome.status == "ok"
    assert parts.plant.camera.stats.out_of_view > 10
    valid = trace.view("est_valid")
    first = int(np.argmax(valid))
    assert 1.0 < trace.column("t")[first] < 4.0  # acquired when the car came into view
    err = np.linalg.norm(tracking_error(trace), axis=1)
    assert err[-50:].max() < 0.05


@pytest.mark.slow
def test_outliers_are_gated_and_counted() -> None:
    parts = short(["duration_s=12.0", "camera.outlier_prob=0.1", "camera.outlier_m=1.0"])
    trace, outcome = parts.run()
    injected = parts.plant.camera.stats.outliers_injected
    assert injected > 5 and outcome.rejected >= injected - 1  # an outlier as the very first frame initializes
    m = compute(trace, outcome, "x", 0).to_dict()
    assert m["tracking"]["pos_rmse_steady_m"] < 0.03


@pytest.mark.slow
def test_latency_is_applied_at_capture_time() -> None:
    parts = short(["duration_s=10.0", "camera.latency_s=0.1"])
    trace, outcome = parts.run()
    assert (
        parts.autopilot.estimator.stats.late == outcome.measurements and parts.autopilot.estimator.stats.too_late == 0
    )
    m = compute(trace, outcome, "x", 0).to_dict()
    assert m["tracking"]["pos_rmse_steady_m"] < 0.03


# -- divergence ---------------------------------------------------------------------------------------------
def test_flipped_quad_is_diverged() -> None:
    parts = short(["duration_s=3.0"])
    parts.plant.world.set_quad_pose(np.array([-1.0, 0.5, 1.5]), rpy_to_quat(math.radians(100), 0.0, 0.0))
    trace, outcome = parts.run()
    assert outcome.status == "diverged" and outcome.reason.startswith("flipped")
    assert trace.steps == 0


def test_nan_state_is_diverged() -> None:
    parts = short(["duration_s=3.0"])
    parts.plant.world.data.qvel[:] = np.nan
    _, outcome = parts.run()
    assert outcome.status == "diverged" and outcome.reason.startswith("non-finite quad state")


@pytest.mark.slow
def test_falling_behind_ends_the_run_not_tracking_not_diverged(tmp_path: Path) -> None:
    """Farther than limits.max_distance_m from the target the run ends: the quad fell behind, it did not crash."""
    scenario = tmp_path / "far.yaml"
    scenario.write_text(_with(limits={"max_distance_m": 1.0}, duration_s=3.0))
    rrd, metrics = tmp_path / "far.rrd", tmp_path / "far.json"
    assert main(["run", str(scenario), "--rrd", str(rrd), "--metrics", str(metrics), "--quiet"]) == 1
    m = json.loads(metrics.read_text())
    assert m["status"] == "not_tracking" and m["reason"].startswith("fell behind: 1.")
    assert m["sim_time_s"] < 0.1  # it starts 1.1 m from the target
    assert rrd_verify(rrd)


# -- interruption -------------------------------------------------------------------------------------------


def _interrupt(args: list[str], ready, timeout: float = 60.0, sig: int = signal.SIGINT) -> subprocess.CompletedProcess:
    """Start quadtrack, wait until ``ready(proc)`` says the work is under way, then press Ctrl-C (or send ``sig``)."""
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(
        [sys.executable, "-m", "quadtrack", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
    )
    t0 = time.monotonic()
    while not ready(proc) and time.monotonic() - t0 < timeout:
        time.sleep(0.05)
    time.sleep(0.5)
    out, err = stop_with(proc, sig, timeout)
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


@pytest.mark.slow
def test_ctrl_c_during_run_leaves_a_valid_recording(tmp_path: Path) -> None:
    scenario = tmp_path / "long.yaml"
    scenario.write_text(_with(duration_s=600.0))
    rrd, metrics = tmp_path / "long.rrd", tmp_path / "long.json"
    # the run announces its start on stdout; once its recording has grown (rows go out at least every second of
    # wall time) the loop is stepping, and 600 s of simulation leave the signal landing inside it
    # (the first size is the first the file has: it appears a moment after the announcement)
    partial = tmp_path / "long.partial.rrd"
    announced: list[bool] = []
    sizes: list[int] = []

    def stepping(proc: subprocess.Popen) -> bool:
        if not announced:
            announced.append(proc.stdout.readline().startswith("running"))
            return False
        size = partial.stat().st_size if partial.exists() else 0
        if size > 0:
            sizes.append(size)
        return announced[0] and len(sizes) > 1 and size > sizes[0]

    done = _interrupt(["run", str(scenario), "--rrd", str(rrd), "--metrics", str(metrics)], stepping)
    assert done.returncode == 1, done.stderr
    m = json.loads(metrics.read_text())
    assert m["status"] == "interrupted" and 0 < m["sim_time_s"] < 600
    assert "Traceback" not in done.stderr
    assert rrd_verify(rrd)
    assert not list(tmp_path.glob(".*.tmp"))


@pytest.mark.slow
@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 1)], ids=["ctrl-c", "sigterm"])
def test_a_stopped_bench_keeps_every_finished_result(sig: int, code: int, tmp_path: Path) -> None:
    out = tmp_path / "bench"
    results = out / "results.jsonl"
    done = _interrupt(
        ["bench", str(SCENARIOS / "paper"), "--trials", "5", "--jobs", "2", "--out", str(out)],
        lambda _: results.exists() and results.read_text().count("\n") >= 2,
        sig=sig,
    )
    assert done.returncode == code, done.stderr
    assert "Traceback" not in done.stderr
    lines = results.read_text().splitlines()
    assert 2 <= len(lines) < 15
    for line in lines:
        assert json.loads(line)["status"] == "ok"
    summary = (out / "summary.md").read_text()
    assert "interrupted: partial" in summary and f"{len(lines)} runs" in summary


# -- outputs ------------------------------------------------------------------------------------------------
def test_atomic_write_never_leaves_a_truncated_file(tmp_path: Path, monkeypatch) -> None:
    target = tmp_path / "metrics.json"
    write_atomic(target, '{"ok": true}\n')

    def crash(*_args):
        raise OSError("disk vanished")

    monkeypatch.setattr(os, "replace", crash)
    with pytest.raises(OSError):
        write_atomic(target, '{"half": ')
    assert target.read_text() == '{"ok": true}\n'
    assert sorted(p.name for p in tmp_path.iterdir()) == ["metrics.json"]


# -- determinism --------------------------------------------------------------------------------------------
TIMING = {"wall_time_s", "realtime_factor", "stages_s", "compute"}


def _strip(m: dict) -> dict:
    m = {k: v for k, v in m.items() if k not in TIMING}
    m["solver"] = {k: v for k, v in m["solver"].items() if not k.startswith("solve_ms")}
    return m


@pytest.mark.slow
def test_same_seed_same_metrics_in_process_across_workers_and_with_recording(tmp_path: Path) -> None:
    files = [SCENARIOS / "paper" / "straight_0.25.yaml", SCENARIOS / "hard" / "dropouts_30.yaml"]
    overrides = ["duration_s=3.0"]
    local = {}
    for f in files:
        for seed in (0, 1):
            sc = load_scenario(f, overrides, seed)
            parts = build(sc)
            trace, outcome = parts.run()
            m = scenario_metrics(sc, trace, outcome, sc.label, seed, overrides, parts.algorithm)
            local[(sc.label, seed)] = _strip(m.to_dict())
    out = tmp_path / "bench"
    code = main(
        [
            "bench",
            *map(str, files),
            "--trials",
            "2",
            "--jobs",
            "2",
            "--out",
            str(out),
            "--rrd",
            "--set",
            "duration_s=3.0",
        ]
    )
    assert code == 0
    remote = {}
    for line in (out / "results.jsonl").read_text().splitlines():
        m = json.loads(line)
        m.pop("suite")  # the folder it was read from: the bench's, not the run's
        remote[(m["scenario"], m["seed"])] = _strip(m)
    assert remote == local
    assert len(list((out / "rrd").glob("*.rrd"))) == 4


@pytest.mark.slow
def test_a_run_that_crashes_is_recorded_and_the_suite_goes_on(tmp_path: Path, monkeypatch, capsys) -> None:
    import quadtrack.loop.flight as flight_module  # the one pipeline every run goes through

    real_build = flight_module.build

    def build_or_crash(scenario, rng=None, **given):
        if scenario.seed == 1:
            raise RuntimeError("injected failure")
        return real_build(scenario, rng, **given)

    monkeypatch.setattr(flight_module, "build", build_or_crash)
    out = tmp_path / "bench"
    code = main(["bench", str(PAPER), "--trials", "3", "--jobs", "1", "--out", str(out), "--set", "duration_s=3.0"])
    assert code == 1
    rows = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    assert [r["status"] for r in rows] == ["ok", "error", "ok"]
    assert rows[1]["reason"] == "RuntimeError: injected failure" and rows[1]["tracking"]["pos_rmse_m"] is None
    assert "RUN FAILED: paper-straight-1.25 seed 1" in capsys.readouterr().err
    assert "seed 1: error (RuntimeError: injected failure)" in (out / "summary.md").read_text()


@pytest.mark.slow
def test_bench_check_names_every_scenario_and_metric_that_falls_short(tmp_path: Path, capsys) -> None:
    baseline = tmp_path / "baseline.yaml"
    baseline.write_text(
        "scenarios:\n"
        "  paper-straight-1.25:\n"
        "    tracking.pos_rmse_steady_m: {max: 0.0001}\n"
        "    camera.measurements: {min: 1000}\n"
        "    solver.not_solved: {max: 0}\n"
        "  no-such-scenario:\n"
        "    tracking.pos_rmse_m: {max: 1.0}\n"
    )
    out = tmp_path / "bench"
    code = main(
        [
            "bench",
            str(PAPER),
            "--trials",
            "2",
            "--jobs",
            "1",
            "--out",
            str(out),
            "--check",
            str(baseline),
            "--set",
            "duration_s=3.0",
        ]
    )
    assert code == 1
    err = capsys.readouterr().err
    assert "CHECK FAILED: paper-straight-1.25: tracking.pos_rmse_steady_m = " in err and "> max 0.0001" in err
    assert "CHECK FAILED: paper-straight-1.25: camera.measurements = 30 < min 1000" in err
    assert "no-such-scenario" not in err  # only the scenarios that ran are judged: the others are counted
    assert "1 of its 2 entries did not run, not judged" in err
    assert "solver.not_solved" not in err  # that bound is met


def test_bench_refuses_two_scenarios_with_one_name(tmp_path: Path, capsys) -> None:
    a, b = tmp_path / "a.yaml", tmp_path / "b.yaml"
    a.write_text(PAPER.read_text())
    b.write_text(PAPER.read_text())
    out = tmp_path / "bench"
    assert main(["bench", str(a), str(b), "--trials", "1", "--jobs", "1", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{b}: name: scenario name 'paper-straight-1.25' is also used by {a}" in err
    assert not out.exists()
