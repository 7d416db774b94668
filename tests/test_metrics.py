"""The metrics on synthetic traces whose answers are known exactly, and the contract they are written in."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from quadtrack.components.payload import Grasp
from quadtrack.loop.closed_loop import Outcome, Trace
from quadtrack.loop.metrics import (
    SETTLE_M,
    Algorithm,
    Landing,
    Metrics,
    PartRecord,
    Provenance,
    compute,
    contract_table,
    dotted_keys,
    sees_car,
    settle_time,
    steady_start,
)

METRICS_PAGE = (Path(__file__).resolve().parent.parent / "docs" / "reference" / "metrics.md").read_text()
DT, P, K = 0.02, 5, 100


def synthetic_trace(error_norm: np.ndarray, car_speed: float = 2.0) -> Trace:
    """A car driving along x at ``car_speed``; the quad off its target by ``error_norm`` along y; a perfect
    estimate, and a prediction that is exactly where the car will be P steps later."""
    k = len(error_norm)
    trace = Trace(horizon=P, capacity=k, dt=DT)
    t = np.arange(k) * DT
    car = np.column_stack([car_speed * t, np.zeros(k), np.zeros(k)])
    target = car + np.array([0.0, 0.0, 1.0])
    trace.column("t")[:] = t
    trace.column("car_pos")[:] = car
    trace.column("car_vel")[:] = [car_speed, 0.0, 0.0]
    trace.column("car_yaw")[:] = 0.0
    trace.column("car_speed")[:] = car_speed
    trace.column("target")[:] = target
    trace.column("quad_pos")[:] = target + np.column_stack([np.zeros(k), error_norm, np.zeros(k)])
    trace.column("quad_vel")[:] = [car_speed, 0.0, 0.0]
    trace.column("est_valid")[:] = True
    trace.column("est_pos")[:] = car
    trace.column("est_yaw")[:] = 0.0
    trace.column("est_speed")[:] = car_speed
    for i in range(k):  # the position predicted at step i for the end of the horizon, step i + P
        trace.column("pred_end")[i] = car_speed * (t[i] + P * DT) * np.array([1.0, 0.0, 0.0])
    trace.column("solved")[:] = True
    trace.column("solve_ms")[:] = 0.1
    trace.meas_t = list(t[::5])  # a camera frame every 0.1 s
    trace.meas_z = [car[i] for i in range(0, k, 5)]
    trace.meas_outcome = ["accepted"] * len(trace.meas_t)
    trace.meas_outlier = [False] * len(trace.meas_t)
    trace.steps = k
    return trace


def outcome(k: int) -> Outcome:
    return Outcome("ok", None, k * DT, 1.0, {}, 0, 0, 0, 0, k)


def metrics(trace: Trace) -> Metrics:
    return compute(trace, outcome(trace.steps), "synthetic", 0)


def test_a_perfect_prediction_has_zero_error_at_the_horizon() -> None:
    """The prediction made at step k for P steps ahead is compared with the car at step k + P, not k + P - 1:
    a car moving 4 cm per step makes any off-by-one visible."""
    m = metrics(synthetic_trace(np.full(K, 0.01)))
    assert m.prediction.pos_rmse_horizon_m == pytest.approx(0.0, abs=1e-12)
    assert m.estimation.pos_rmse_m == pytest.approx(0.0, abs=1e-12)


def test_settle_time_is_the_first_step_of_the_band_that_lasts() -> None:
    err = np.full(K, 0.05)
    err[:30] = 1.0  # out of the band up to step 29
    err[40] = SETTLE_M  # touching the band's edge counts as out
    m = metrics(synthetic_trace(err))
    assert m.tracking.settle_time_s == pytest.approx(41 * DT)
    assert settle_time(np.arange(5) * DT, np.full(5, 0.01)) == 0.0  # in the band from the start
    assert settle_time(np.arange(5) * DT, np.array([0.0, 0.0, 0.0, 0.0, 0.5])) is None  # out at the end


def test_steady_is_the_second_half_and_errors_are_norms() -> None:
    err = np.full(K, 0.02)
    err[: steady_start(K)] = 1.0
    m = metrics(synthetic_trace(err))
    assert steady_start(K) == K // 2
    assert m.tracking.pos_rmse_steady_m == pytest.approx(0.02)
    assert m.tracking.pos_err_max_steady_m == pytest.approx(0.02)
    assert m.tracking.pos_rmse_m == pytest.approx(np.sqrt(0.5 * 1.0 + 0.5 * 0.02**2))
    assert m.tracking.pos_err_final_m == pytest.approx(0.02)
    assert m.tracking.vel_rmse_steady_mps == pytest.approx(0.0)


def test_failed_record_has_every_contract_key_and_nulls() -> None:
    ok = metrics(synthetic_trace(np.full(K, 0.01))).to_dict()
    failed = Metrics.failed("x", 3, "RuntimeError: boom", 0.5).to_dict()
    assert dotted_keys(ok) == dotted_keys(failed)
    assert failed["status"] == "error" and failed["tracking"]["pos_rmse_m"] is None


def test_the_metrics_page_is_the_contract() -> None:
    """The site's metrics reference is made from the typed contract (regenerate it with
    ``python docs/gen_reference.py``): every field of the contract's table is on it."""
    fields = re.findall(r"^\| `([a-z_.0-9]+)` \|", contract_table(), re.MULTILINE)
    assert fields and all(f"| `{field}` |" in METRICS_PAGE for field in fields)
    documented = set(re.findall(r"^\| `([a-z_.0-9]+)` \|", contract_table(), re.MULTILINE))
    landing = Landing(
        success=False,
        attempts=0,
        touchdown_time_s=None,
        position_error_m=None,
        vertical_speed_mps=None,
        horizontal_speed_mps=None,
        stayed_s=None,
        reason="timed out",
    )
    part = PartRecord(kind="imm", target="quadtrack.builtins:imm", package="quadtrack", version="0")
    algorithm = Algorithm(label="x", parts={"estimator": part}, quadtrack=Provenance(version="0", commit=None))
    grasp = Grasp(
        success=False,
        attempts=0,
        grasp_time_s=None,
        relative_speed_mps=None,
        position_error_m=None,
        lifted_m=None,
        held_s=None,
        reason="missed",
    )
    # a landing run's and a grasp run's sections, and a built run's algorithm
    record = Metrics.failed("x", 0, "r", 0.0).model_copy(
        update={"landing": landing, "grasp": grasp, "algorithm": algorithm}
    )
    # the parts by role: one row documents what each holds
    keys = {re.sub(r"^algorithm\.parts\..*", "algorithm.parts", k) for k in dotted_keys(record.to_dict())}
    assert documented == keys


def test_anees_of_a_consistent_filter_and_of_an_overconfident_one() -> None:
    """NEES drawn as chi-square with 3 dof (a consistent filter) average to 3 with about 95 % of the steps inside
    the interval; a filter whose covariance is 4 times too small is caught."""
    from quadtrack.tools.bench import consistency

    rng = np.random.default_rng(0)
    runs = [rng.chisquare(3, 4000) for _ in range(5)]
    good = consistency(runs)
    assert good is not None and good.anees == pytest.approx(3.0, abs=0.1)
    assert good.low < 3.0 < good.high and good.inside == pytest.approx(0.95, abs=0.02)
    bad = consistency([4.0 * r for r in runs])
    assert bad is not None and bad.anees == pytest.approx(12.0, abs=0.4) and bad.inside < 0.2
    assert consistency([np.full(10, np.nan)]) is None


def test_position_nees_of_the_trace() -> None:
    trace = synthetic_trace(np.full(K, 0.01))
    trace.column("est_pos")[:] = trace.column("car_pos") + np.array([0.02, 0.0, 0.0])
    trace.column("est_cov")[:] = np.diag([1e-4, 1e-4, 1e-4])
    m = metrics(trace)
    assert m.estimation.pos_nees_steady == pytest.approx(4.0)  # (2 cm / 1 cm)^2


def test_anees_counts_only_the_steps_where_the_estimator_sees_the_car() -> None:
    """A consistent estimate (NEES 4) while frames come and the quad is high above the car; an outage of 2 s and
    a quad standing on the pad (its camera cannot see the car under it) are left out, however wrong the estimate
    is then; a landing run's steady part runs on after its landing began."""
    k = 400
    trace = synthetic_trace(np.full(k, 0.01))
    trace.column("est_pos")[:] = trace.column("car_pos") + np.array([0.02, 0.0, 0.0])
    trace.column("est_cov")[:] = np.diag([1e-4, 1e-4, 1e-4])
    trace.column("gear_above_pad")[:] = 0.64  # the quad 1 m above the car's origin
    t = trace.column("t")
    outage = (t >= 4.0) & (t < 6.0)
    keep = [i for i, tc in enumerate(trace.meas_t) if not 4.0 <= tc < 6.0]
    for name in ("meas_t", "meas_z", "meas_outcome", "meas_outlier"):
        setattr(trace, name, [getattr(trace, name)[i] for i in keep])
    on_pad = t >= 7.0
    trace.column("gear_above_pad")[on_pad] = 0.0
    low = (t >= 6.6) & (t < 7.0)  # coming down: the camera close above the roof
    trace.column("gear_above_pad")[low] = 0.1
    wrong = (outage & (t > 4.9 + 1e-9)) | on_pad | low  # over 1 s since the last frame (3.9 s), or too close to see
    trace.column("est_pos")[wrong] += np.array([0.0, 0.5, 0.0])
    trace.column("phase")[:] = 0
    trace.column("phase")[t >= 6.0] = 1  # the landing began at 6 s
    seen = sees_car(trace)
    assert not seen[wrong].any() and seen[~wrong].all()
    assert seen[(t >= 4.0) & (t <= 4.9)].all()  # a second without frames is still a track of a seen car
    m = compute(trace, outcome(k), "synthetic", 0, mission="land")
    assert m.estimation.pos_nees_steady == pytest.approx(4.0)
    assert m.tracking.pos_rmse_steady_m == pytest.approx(0.01)  # the tracking part: before the landing
