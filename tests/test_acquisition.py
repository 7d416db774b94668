"""The search for a car not seen yet (``control.acquisition``): the expanding square and its climb, the autopilot
holding its start until ``lost_after_s`` and searching after it only with a camera that has a field of view, and a
closed-loop run of the hidden circle on the shim with a view cone, acquired and tracked; ``tracking.acquire_s`` and
``tracking.acquired``."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_autopilot import AIRFRAME  # the MJCF airframe's numbers, written out (no MuJoCo)

from quadtrack.contracts import CameraFrame, Observation, StateMeasurement
from quadtrack.control.acquisition import OVERLAP, SearchPattern
from quadtrack.control.autopilot import AutopilotConfig, QuadtrackAutopilot
from quadtrack.control.lmpc import LMPCController
from quadtrack.control.mpc import LinearMPC, MPCConfig
from quadtrack.estimation.estimator import EstimatorConfig, QuadtrackEstimator
from quadtrack.estimation.predictor import ModelPredictor
from quadtrack.loop.build import build
from quadtrack.loop.metrics import scenario_metrics
from quadtrack.paths import SCENARIOS
from quadtrack.scenario import load_scenario

DT = 0.02
HIDDEN = SCENARIOS / "vision" / "hidden_circle.yaml"
# the hidden circle on the shim with a view cone of the rendered camera's narrower half-angle: from its start 1 m up
# it sees 0.95 m around the point under it, the car 1.8 m ahead
SHIM_CONE = ["camera.kind=shim", "camera.fov_half_angle_deg=45"]


def test_the_square_expands_from_the_start_along_the_heading_and_climbs() -> None:
    """Legs of one, one, two, two ... spacings, the first along the start heading, turning left, at the pattern's
    speed; the height climbs at its rate to the climb and stays; the spacing is a share of the picture's narrower
    width on the ground at the climbed height."""
    start = np.array([-1.8, 0.0, 1.0])
    p = SearchPattern.of_camera(start, math.pi / 2, 1.0, (106.0, 90.0), 0.05, 0.25, 2.0, 1.0, 2.0)
    height = 1.0 + 2.0 - 0.05 - 0.25
    assert p.spacing_m == pytest.approx(2 * OVERLAP * height * math.tan(math.radians(45.0)))
    d = p.spacing_m
    corners = np.cumsum([0.0, d, d, 2 * d, 2 * d, 3 * d]) / p.speed_mps + 1.0  # the times it reaches each corner
    pos, vel = p.points(corners)
    # heading +y first, then -x, -y, +x ... (a left turn each time)
    want = np.array([[0, 0], [0, d], [-d, d], [-d, -d], [d, -d], [d, 2 * d]]) + start[:2]
    np.testing.assert_allclose(pos[:, 0:2], want, atol=1e-9)
    np.testing.assert_allclose(pos[:, 2], 1.0 + np.minimum(corners - 1.0, 2.0))
    halfway, v = p.points(np.array([1.0 + 0.5 * d / 2.0, 1.0 + 1.5 * d / 2.0]))
    np.testing.assert_allclose(halfway[:, 0:2], [[-1.8, 0.5 * d], [-1.8 - 0.5 * d, d]], atol=1e-9)
    np.testing.assert_allclose(v[:, 0:2], [[0.0, 2.0], [-2.0, 0.0]], atol=1e-12)
    assert v[0, 2] == 1.0 and vel[-1, 2] == 0.0  # climbing at first, level once up
    before, _ = p.points(np.array([0.0, 1.0]))
    np.testing.assert_allclose(before, [start, start])  # nothing before its start
    assert p.climbed(0.5) == 0.0 and p.climbed(2.0) == 1.0 and p.climbed(9.0) == 2.0


def autopilot(**config: object) -> QuadtrackAutopilot:
    controller = LMPCController(LinearMPC(AIRFRAME, MPCConfig(), DT))
    return QuadtrackAutopilot(
        AutopilotConfig(**config),  # type: ignore[arg-type]
        QuadtrackEstimator(EstimatorConfig(), DT),
        ModelPredictor(),
        controller,
        AIRFRAME,
        DT,
    )


def measured(t: float) -> StateMeasurement:
    return StateMeasurement(t, np.array([0.0, 0.0, 1.0]), np.zeros(3), np.zeros(3), np.zeros(3))


def fly(ap: QuadtrackAutopilot, steps: int, frames_from: float = math.inf) -> tuple[np.ndarray, list[bool]]:
    """The reference's first point at each step (a frame of the car at (3, 0) every 5th step from
    ``frames_from`` on) and whether the autopilot was searching."""
    points, searching = [], []
    for k in range(steps):
        t = k * DT
        frame = CameraFrame(t, np.array([3.0, 0.0, 0.0, 0.0])) if t >= frames_from and k % 5 == 0 else None
        _, log = ap.step(Observation(t, measured(t), frame))
        assert log.reference is not None
        points.append(log.reference.positions[0].copy())
        searching.append(ap.searching)
    return np.array(points), searching


@pytest.mark.slow
def test_without_a_frame_the_autopilot_holds_then_searches_only_with_a_field_of_view() -> None:
    """A camera that sees everywhere: the start held for ever. One with a field of view: held until
    ``lost_after_s``, then the climb and the first leg along the heading; from the first frame on it tracks the
    car, coming down from the climbed height at ``search_rate_mps``."""
    steps = 150  # 3 s
    held, searching = fly(autopilot(lost_after_s=1.0), steps)
    np.testing.assert_allclose(held, np.tile([0.0, 0.0, 1.0], (steps, 1)))
    assert not any(searching)
    ap = autopilot(lost_after_s=1.0, acquire_fov_deg=(106.0, 90.0))
    points, searching = fly(ap, steps)
    t = np.arange(steps) * DT
    np.testing.assert_allclose(points[t <= 1.0], np.tile([0.0, 0.0, 1.0], (int(np.sum(t <= 1.0)), 1)), atol=1e-12)
    assert not any(searching[k] for k in range(50)) and all(searching[k] for k in range(51, steps))
    late = t > 1.5
    assert np.all(np.diff(points[late, 0]) > 0) and np.allclose(points[late, 1], 0.0)  # along the heading (+x)
    assert np.all(points[late, 2] > 1.4) and points[-1, 2] == pytest.approx(3.0, abs=0.05)  # climbed 2 m by 3 s
    # found at 3 s: tracking the car (3, 0) from there, coming down from the search height at 0.5 m/s
    ap = autopilot(lost_after_s=1.0, acquire_fov_deg=(106.0, 90.0))
    points, searching = fly(ap, 300, frames_from=3.0)
    assert not searching[-1]
    assert points[200, 0:2] == pytest.approx([3.0, 0.0], abs=0.05)
    heights = points[160:260, 2]
    assert np.all(np.diff(heights) <= 1e-9) and heights[0] > 2.5
    assert points[-1, 2] == pytest.approx(1.0 + 2.0 - 0.5 * (299 - 150) * DT, abs=0.05)


@pytest.mark.slow
def test_a_frame_in_the_first_pictures_flies_as_before() -> None:
    """With frames from the start the search never begins: every reference as without a field of view."""
    with_view, searching = fly(autopilot(acquire_fov_deg=(106.0, 90.0)), 100, frames_from=0.0)
    without, _ = fly(autopilot(), 100, frames_from=0.0)
    np.testing.assert_array_equal(with_view, without)
    assert not any(searching)


@pytest.fixture(scope="module")
def shim_run() -> dict:
    scenario = load_scenario(HIDDEN, [*SHIM_CONE, "duration_s=20"])
    parts = build(scenario)
    trace, outcome = parts.run()
    return scenario_metrics(scenario, trace, outcome, scenario.label, scenario.seed).to_dict()


@pytest.mark.slow
def test_the_hidden_circle_on_a_shim_with_a_view_cone_is_found_and_tracked(shim_run: dict) -> None:
    """The car starts 1.8 m ahead of the quad, outside the cone: found within 5 s (after the 1 s wait, so that the
    wait shows in acquire_s) and tracked within 6 cm steady (from 10 s on)."""
    tr = shim_run["tracking"]
    assert shim_run["status"] == "ok"
    assert tr["acquired"] is True and 1.0 < tr["acquire_s"] <= 5.0
    assert tr["pos_rmse_steady_m"] <= 0.06


def test_a_run_without_a_frame_is_not_acquired() -> None:
    """No frame in the whole run (an outage over it): acquired false, acquire_s null; a frame at once: 0."""
    scenario = load_scenario(HIDDEN, [*SHIM_CONE, "duration_s=1.5", "camera.outages=[[0, 2]]"])
    trace, outcome = build(scenario).run()
    tr = scenario_metrics(scenario, trace, outcome, scenario.label, 0).to_dict()["tracking"]
    assert tr["acquired"] is False and tr["acquire_s"] is None and tr["losses"] == 0
    scenario = load_scenario(SCENARIOS / "paper" / "straight_1.25.yaml", ["duration_s=0.5"])
    trace, outcome = build(scenario).run()
    tr = scenario_metrics(scenario, trace, outcome, scenario.label, 0).to_dict()["tracking"]
    assert tr["acquired"] is True and tr["acquire_s"] == 0.0


# a narrower cone than the square can search (the car, found at the cone's edge, drives out of it again), with a
# coarse fix of the car's position at 1 Hz, 2 m off (the built-in car_fix sensor) as the search's prior
NARROW = ["camera.kind=shim", "camera.fov_half_angle_deg=40", "duration_s=20"]
PRIOR = ["sensors={fix: {kind: car_fix, params: {rate_hz: 1, noise_m: 2}}}", "quad.acquire_prior=fix"]


@pytest.mark.slow
def test_a_coarse_prior_of_the_car_finds_it_where_the_square_does_not() -> None:
    def fly(*overrides: str) -> dict:
        scenario = load_scenario(HIDDEN, list(overrides))
        trace, outcome = build(scenario).run()
        return scenario_metrics(scenario, trace, outcome, scenario.label, scenario.seed).to_dict()

    without, with_prior = fly(*NARROW), fly(*NARROW, *PRIOR)
    assert without["status"] == "not_tracking"  # the square alone: found, then lost for good
    tr = with_prior["tracking"]
    assert with_prior["status"] == "ok" and tr["acquire_s"] <= 5.0 and tr["pos_rmse_steady_m"] <= 0.06
    assert with_prior["components"] is None  # car_fix keeps columns, no summary


def test_the_prior_must_name_a_sensor_of_the_scenario() -> None:
    with pytest.raises(Exception, match=r"quad.acquire_prior: 'fix' is not a sensor"):
        load_scenario(HIDDEN, ["quad.acquire_prior=fix"])
