"""Landing on the moving car: the autopilot's phases (without MuJoCo), the contact physics, the closed loop and
the landing metrics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadtrack.contracts import PHASES
from quadtrack.control.landing import LandingConfig, LandingPlanner
from quadtrack.loop.build import build
from quadtrack.loop.closed_loop import Trace
from quadtrack.loop.metrics import compute, landing_outcome
from quadtrack.paths import SCENARIOS
from quadtrack.scenario import load_scenario
from quadtrack.tools.cli import main
from quadtrack.world.scene import World, load_model

DT, P = 0.02, 30
TRACK = 1.0  # the tracking height above the car's origin
CONFIG = LandingConfig(start_s=1.0)
TOUCH = CONFIG.touchdown_height_m


def _fly(planner: LandingPlanner, t0: float, t1: float, offset_xy=(0.0, 0.0), contact_below: float = -1.0, **kw):
    """Step the planner from t0 to t1 with the quad exactly at its planned height over the car plus an offset;
    the gear's switches close once the planned height is below ``contact_below``."""
    plans = []
    height = TRACK
    for t in np.arange(t0, t1, DT):
        own = np.array([offset_xy[0], offset_xy[1], height])
        plan = planner.step(float(t), own, np.zeros(3), 0.0, height < contact_below, **kw)
        plans.append((float(t), plan))
        height = float(plan.heights[0])
    return plans


def test_the_phases_of_a_landing_and_its_descent_profile() -> None:
    planner = LandingPlanner(CONFIG, TRACK, 0.5, DT, P)
    plans = _fly(planner, 0.0, 6.0, contact_below=TOUCH + 0.001)
    phases = [p.phase for _, p in plans]
    first = {name: next(t for t, p in plans if p.phase == name) for name in ("approach", "descend", "landed")}
    assert phases[0] == "track" and first["approach"] == pytest.approx(1.0)
    assert first["descend"] == pytest.approx(1.0 + CONFIG.settle_s, abs=DT)  # aligned from the start
    assert phases[-1] == "landed" and planner.attempts == 1
    descent = [p for _, p in plans if p.phase == "descend"]
    rates = np.array([p.rates[0] for p in descent])
    assert set(np.round(rates, 3)) <= {-CONFIG.descent_speed_mps, -CONFIG.final_speed_mps, 0.0}
    # fast while high, slow over the last slow_from_m: the touchdown speed is the final one
    for p in descent:
        assert np.all(np.diff(p.heights) <= 1e-12) and np.all(p.floors < p.heights)
        slow = p.heights < TOUCH + CONFIG.slow_from_m - 1e-9
        assert np.all(p.rates[slow & (p.heights > TOUCH - CONFIG.probe_m + 1e-9)] == -CONFIG.final_speed_mps)
    landed = [p for _, p in plans if p.phase == "landed"]
    assert all(p.idle for p in landed) and not any(p.idle for _, p in plans if p.phase != "landed")


def test_a_descent_off_the_centre_pauses_then_aborts_climbs_and_tries_again() -> None:
    planner = LandingPlanner(CONFIG, TRACK, 0.5, DT, P)
    _fly(planner, 0.0, 2.2)  # descending over the centre
    assert planner.phase == "descend"
    low = TOUCH + 0.1
    own = np.array([CONFIG.hold_m + 0.01, 0.0, low])  # off the centre close above the pad: the descent holds
    plan = planner.step(2.3, own, np.zeros(3), 0.0, False)
    assert plan.phase == "descend" and np.allclose(plan.rates, 0.0) and np.ptp(plan.heights) == 0.0
    own[0] = CONFIG.abort_m + 0.01  # further off: abort
    assert planner.step(2.32, own, np.zeros(3), 0.0, False).phase == "climb"
    plans = _fly(planner, 2.34, 6.0)  # back over the centre: climb to the offset, approach, descend again
    phases = [p.phase for _, p in plans]
    assert "approach" in phases and phases.index("approach") < phases.index("descend")
    climb = [p for _, p in plans if p.phase == "climb"]
    assert climb and all(r >= 0.0 for p in climb for r in p.rates)
    assert planner.attempts == 2


def test_no_frames_or_a_tilted_touchdown_climb_instead_of_landing() -> None:
    planner = LandingPlanner(CONFIG, TRACK, 0.5, DT, P)
    _fly(planner, 0.0, 2.0)
    assert planner.step(2.0, np.array([0.0, 0.0, 0.8]), np.zeros(3), 0.6, False).phase == "climb"  # car unseen
    planner = LandingPlanner(CONFIG, TRACK, 0.5, DT, P)
    _fly(planner, 0.0, 3.5)
    own = np.array([0.0, 0.0, TOUCH])
    tilted = math.radians(CONFIG.hold_tilt_deg + 5.0)
    assert planner.step(3.5, own, np.zeros(3), 0.0, True, tilted).phase == "climb"  # idling would tip it over


def test_a_quad_standing_on_a_turning_braking_car_stays_put() -> None:
    """Friction holds a quad with idle rotors on the pad of a car that turns (1 m/s^2 sideways) and brakes (1.5
    m/s^2), the car's body following a noisy truth as the plant moves it."""
    world = World(load_model(500))
    rng = np.random.default_rng(0)
    world.set_car_pose((0.0, 0.0, 0.0), 0.0)
    world.set_quad_pose(np.array([0.0, 0.0, TOUCH + 0.003]), np.array([1.0, 0.0, 0.0, 0.0]))
    world.set_rotor_thrusts(np.zeros(4))
    pose, v = np.zeros(4), 2.0
    quad_velocity = world.data.qvel[world.model.joint("quad_root").dofadr[0] :][:6]
    quad_velocity[0], quad_velocity[5] = v, 0.5  # moving with the car, as after a touchdown
    for k in range(300):
        t = k * DT
        rate = 0.5 if t < 3.0 else 0.0
        accel = -1.5 if t >= 4.0 else 0.0
        start = pose.copy()
        dyaw = rate * DT
        pose[0] += v * DT * math.cos(pose[3] + dyaw / 2) + rng.normal(0.0, 1e-3)
        pose[1] += v * DT * math.sin(pose[3] + dyaw / 2) + rng.normal(0.0, 1e-3)
        pose[3] += dyaw + rng.normal(0.0, 1e-3)
        v = max(0.0, v + accel * DT)
        velocity = (pose - start) / DT
        world.set_car_velocity(velocity[0:3], float(velocity[3]))
        world.step(10)
        world.set_car_pose((pose[0], pose[1], 0.0), float(pose[3]))
    quad = world.quad_state()
    feet, other = world.contacts()
    assert feet >= 1 and not other and abs(world.gear_above_pad()) < 0.003  # standing on its feet, on the pad
    assert float(np.hypot(*(quad.position_m[0:2] - pose[0:2]))) < 0.009  # 6.6 mm; 11 mm without elliptic cones
    assert abs(float(quad.position_m[2]) - TOUCH) < 0.005


@pytest.mark.slow
def test_a_landing_on_the_car_at_14_mps() -> None:
    scenario = load_scenario(SCENARIOS / "landing" / "straight_14.yaml")
    trace, outcome = build(scenario).run()
    m = compute(trace, outcome, scenario.label, scenario.seed, mission="land").to_dict()
    la = m["landing"]
    assert outcome.status == "ok" and la["success"] and la["attempts"] == 1, la
    assert la["position_error_m"] < 0.10 and la["vertical_speed_mps"] <= 0.5 and la["horizontal_speed_mps"] <= 0.3
    assert la["stayed_s"] >= 2.0 and la["touchdown_time_s"] > scenario.quad.mission.start_s
    landed = trace.view("phase") == PHASES.index("landed")
    assert landed[-1] and np.all(trace.view("thrusts")[landed] == 0.0)  # rotors idle on the pad
    assert np.all(trace.view("feet_on_pad")[-10:] > 0) and abs(trace.view("car_speed")[-1] - 14.0) < 0.1
    assert m["solver"]["solves"] == trace.steps - int(np.count_nonzero(landed))  # idle steps are no solves
    # the tracking figures cover the tracking part only (before the landing began)
    assert m["tracking"]["pos_rmse_steady_m"] < 0.10 and m["tracking"]["pos_err_final_m"] < 0.10


@pytest.mark.slow
def test_tracking_runs_have_no_landing_section_and_keep_their_phase() -> None:
    scenario = load_scenario(SCENARIOS / "paper" / "straight_1.25.yaml", ["duration_s=3.0"])
    trace, outcome = build(scenario).run()
    assert not np.any(trace.view("phase")) and not trace.landing
    assert compute(trace, outcome, "x", 0).landing is None


def _trace(on: list[int], dt: float = DT) -> Trace:
    trace = Trace(horizon=P, capacity=len(on), dt=dt)
    k = len(on)
    trace.steps = k
    trace.column("t")[:k] = np.arange(k) * dt
    trace.column("phase")[:k] = PHASES.index("descend")
    trace.column("feet_on_pad")[:k] = on
    trace.column("quad_pos")[:k] = [0.02, 0.0, TOUCH]
    trace.column("car_pos")[:k] = 0.0
    trace.column("quad_vel")[:k] = [0.1, 0.0, -0.3]
    trace.column("car_vel")[:k] = 0.0
    trace.column("quad_rpy")[:k] = 0.0
    trace.column("other_contact")[:k] = False
    return trace


def test_landing_metrics_tell_chatter_from_a_bounce() -> None:
    settled = [0] * 10 + [4] * 150
    chatter = [0] * 10 + [4, 0] * 75  # one step off at a time: contact chatter
    bounced = [0] * 10 + [4] * 5 + [0] * 20 + [4] * 125  # off for 0.4 s after touching
    la = landing_outcome(_trace(settled))
    assert la.success and la.touchdown_time_s == pytest.approx(0.2) and la.position_error_m == pytest.approx(0.02)
    assert la.vertical_speed_mps == pytest.approx(0.3) and la.horizontal_speed_mps == pytest.approx(0.1)
    assert landing_outcome(_trace(chatter)).success
    first = landing_outcome(_trace(bounced))  # the second touchdown held: it counts, from its own time
    assert first.success and first.touchdown_time_s == pytest.approx(0.7)
    short = landing_outcome(_trace([0] * 10 + [4] * 5 + [0] * 20))
    assert not short.success and short.reason == "bounced"
    assert landing_outcome(_trace([0] * 50)).reason == "timed out"
    tipped = _trace(settled)
    tipped.column("quad_rpy")[100:, 0] = math.radians(40.0)
    assert landing_outcome(tipped).reason == "tipped"


def test_a_bad_mission_is_one_line_naming_the_field(tmp_path, capsys) -> None:
    code = main(
        ["run", str(SCENARIOS / "landing" / "straight_1.25.yaml"), "--no-rrd", "--set", "quad.mission.kind=fly"]
    )
    err = capsys.readouterr().err
    assert code == 2 and "quad.mission.kind" in err and len(err.strip().splitlines()) == 1


def test_a_tilt_on_a_later_contact_step_still_climbs() -> None:
    planner = LandingPlanner(CONFIG, TRACK, 0.5, DT, P)
    _fly(planner, 0.0, 3.5)
    own = np.array([0.0, 0.0, TOUCH])
    assert planner.step(3.50, own, np.zeros(3), 0.0, True).phase == "descend"  # first contact, level
    tilted = math.radians(CONFIG.hold_tilt_deg + 5.0)
    assert planner.step(3.52, own, np.zeros(3), 0.0, True, tilted).phase == "climb"  # tipping as it settles


def test_no_pad_where_the_estimate_puts_it_climbs_after_probing() -> None:
    """The car's estimated height is off: the quad goes on down past where it expected the pad, then gives up."""
    planner = LandingPlanner(CONFIG, TRACK, 0.5, DT, P)
    plans = _fly(planner, 0.0, 8.0)  # the switches never close
    phases = [p.phase for _, p in plans]
    lowest = min(p.heights[0] for _, p in plans)
    assert lowest == pytest.approx(TOUCH - CONFIG.probe_m)
    assert "climb" in phases and phases.index("climb") > phases.index("descend")


def test_no_descent_starts_on_an_old_view_of_the_car() -> None:
    planner = LandingPlanner(CONFIG, TRACK, 0.5, DT, P)
    for t in np.arange(0.0, 4.0, DT):
        plan = planner.step(float(t), np.array([0.0, 0.0, TRACK]), np.zeros(3), CONFIG.frame_timeout_s + 0.1, False)
        assert plan.phase in ("track", "approach")
    assert planner.attempts == 0


def test_the_car_body_follows_the_truth() -> None:
    """Each control period MuJoCo moves the car's body along the truth's chord and ends on the truth's pose."""
    scenario = load_scenario(SCENARIOS / "landing" / "circle_2.yaml", ["duration_s=1.0", "quad.mission.start_s=0.5"])
    plant = build(scenario).plant
    for _ in range(20):
        start = np.array(plant.car.pose())
        plant.advance()
        end = np.array(plant.car.pose())
        position, yaw = plant.world.car_pose()
        assert np.allclose(position[0:2], end[0:2], atol=1e-12) and position[2] == end[2]
        assert math.isclose(yaw, math.remainder(end[3], 2 * math.pi), abs_tol=1e-12)
        chord = (end - start) / scenario.rates_hz.to_config().control_dt
        assert np.allclose(plant.world._car_qvel, chord[[0, 1, 3]], atol=1e-12)


@pytest.fixture(scope="module")
def short_landing(tmp_path_factory):
    """The 5 m/s landing, begun at 4 s and recorded, to 9 s: about 3 s standing on the pad."""
    from quadtrack.loop.recording import RerunRecorder

    scenario = load_scenario(SCENARIOS / "landing" / "straight_5.yaml", ["duration_s=9.0", "quad.mission.start_s=4.0"])
    rrd = tmp_path_factory.mktemp("landing") / "landing.rrd"
    simulation = build(scenario)
    trace, outcome = simulation.run(RerunRecorder(rrd, "landing"))
    plant = simulation.plant
    body_off_truth = float(np.hypot(*(plant.world.car_pose()[0][0:2] - plant.car.position[0:2])))
    return scenario, trace, outcome, rrd, body_off_truth


@pytest.mark.slow
def test_a_landed_quad_stands_on_its_feet(short_landing) -> None:
    """On the pad it rests on at least three feet, not rocking from one to two: the car's body carries no jump of
    the truth's random walk to it (1-2 feet for 90 % of the landed time when it did)."""
    scenario, trace, outcome, _, body_off_truth = short_landing
    m = compute(trace, outcome, scenario.label, scenario.seed, mission="land")
    assert outcome.status == "ok" and m.landing is not None and m.landing.success, m.landing
    landed = trace.view("phase") == PHASES.index("landed")
    assert landed.sum() * DT > 2.0
    feet = trace.view("feet_on_pad")[landed]
    assert np.mean(feet >= 3) >= 0.9, np.bincount(feet, minlength=5)
    assert body_off_truth < 0.01  # the car's body, eased onto the truth, is within millimetres of it


def _views(container) -> list:
    found = []
    for item in getattr(container, "contents", None) or []:
        if isinstance(item, str):
            continue
        found.append(item)
        found += _views(item)
    return found


@pytest.mark.slow
def test_a_landing_recording_plots_tracking_while_it_tracks_and_the_pad_after(short_landing) -> None:
    """The tracking error is plotted up to the landing's start (the metrics' tracking part), the steady-half
    panel shows that part's second half, the feet on the pad have an axis of their own, and the events give the
    phases, the touchdown and the landing's outcome."""
    import rerun.blueprint as rrb
    from rerun.chunk import RrdReader

    from quadtrack.loop.metrics import steady_start, tracking_steps
    from quadtrack.loop.recording import blueprint

    _, trace, _, rrd, _ = short_landing
    k = tracking_steps(trace, landing=True)
    assert 0 < k < trace.steps and trace.view("phase")[k] == PHASES.index("approach")
    reader = RrdReader(rrd)
    assert len(reader.blueprints()) == 2  # the default, and again with the landing run's steady half
    rows: dict[str, int] = {}
    events: list[str] = []
    last_tracked = 0
    for chunk in reader.store().stream().to_chunks():
        if chunk.is_static:
            continue
        rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
        batch = chunk.to_record_batch()
        if chunk.entity_path == "/events":
            events += [t[0] for t in batch.column("TextLog:text").to_pylist()]
        if chunk.entity_path == "/plots/tracking_error/norm":
            last_tracked = max(last_tracked, max(batch.column("step").to_pylist()))
    assert rows["/plots/tracking_error/norm"] == k and last_tracked == k - 1
    for entity in (
        "/plots/landing/cm/feet_above_pad",
        "/plots/landing/cm/off_centre",
        "/plots/landing/feet/feet_on_pad",
    ):
        assert rows[entity] == trace.steps, entity
    text = "\n".join(events)
    for phase in ("approach", "descend", "landed"):
        assert f"landing: {phase}" in text, phase
    assert "the tracking error plots end here" in text
    assert "touchdown (truth" in text and "landed (truth): on the pad" in text and "run ended: ok" in text

    t = trace.view("t")
    layout = blueprint(9.0, landing=True, steady_s=(float(t[steady_start(k)]), float(t[k - 1])))
    views = {v.name: v for v in _views(layout.root_container) if isinstance(v, rrb.TimeSeriesView)}
    feet = [v for v in views.values() if "/plots/landing/feet" in str(v.origin)]
    assert len(feet) == 1 and "(cm)" not in feet[0].name  # a count, on an axis of its own
    assert not [v for v in views.values() if str(v.origin) in ("/plots/landing", "/plots")]  # no shared axis


@pytest.mark.slow
def test_the_bench_s_error_curve_of_a_landing_run_stops_where_the_landing_begins() -> None:
    """Fig. 3 shows what the metrics count: the tracking part. After start_s the quad heads for the pad, 1 m
    below the tracking offset, which is no tracking error (the curve climbed to 64 cm)."""
    from quadtrack.tools.runner import Job, run_job

    path = str(SCENARIOS / "landing" / "straight_5.yaml")
    result = run_job(Job(path, ("duration_s=6", "quad.mission.start_s=3"), 0, 0, "landing-straight-5", None))
    assert result.status in ("ok", "not_tracking") and result.traces is not None
    assert result.traces.norm.size == round(3.0 / 0.02)  # the steps before the landing began
    assert float(result.traces.norm.max()) < 1.5  # the start's 1.1 m approach, not the 2 m to the pad and beyond
    assert result.traces.top.error.size == result.traces.t.size == round(6.0 / 0.02)  # the top view: whole run
