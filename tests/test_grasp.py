"""Picking a payload off the moving car: the gripper's physics (no grasp from a distance), the payload on the roof
(carried by friction alone: it slides off under hard braking when its friction is low), the autopilot's grasp
phases (without MuJoCo), a short grasp in closed loop, and the metrics judging a dropped payload."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest

import quadtrack.world.vehicles as vehicles
from quadtrack.components.payload import GRIPPER_BODY, HOLD_S, LIFT_M, Payload, PayloadConfig
from quadtrack.contracts import GRIPPER_BELOW_M, Command, Observation, StepLog
from quadtrack.control.grasp import GraspConfig, GraspPlanner
from quadtrack.errors import ConfigError
from quadtrack.loop.build import build
from quadtrack.loop.metrics import compute
from quadtrack.paths import SCENARIOS
from quadtrack.scenario import load_scenario
from quadtrack.world.scene import ROTOR_ACTUATORS, World, load_model

ROOT = Path(__file__).resolve().parent.parent
GRASP = SCENARIOS / "grasp"
HOVER = np.full(4, 2.943)
# the modules that may name the grasp, the payload or the gripper: the mission, its planner, the payload's
# component and the contract; everything else reaches them through the seams (issue 29)
GRASP_MODULES = ["control/grasp.py", "control/missions.py", "sim/components/payload.py", "sim/contracts.py"]


def naming_the_grasp(root: Path = ROOT) -> list[str]:
    """The modules of sim/, control/ and estimation/ whose text names the grasp, the payload or the gripper."""
    word = re.compile("grasp|payload|gripper", re.IGNORECASE)
    files = [p for folder in ("sim", "control", "estimation") for p in sorted((root / folder).rglob("*.py"))]
    return sorted(p.relative_to(root).as_posix() for p in files if word.search(p.read_text()))


def test_the_grasp_is_named_in_four_modules_only() -> None:
    assert naming_the_grasp() == sorted(GRASP_MODULES)


def test_a_module_that_names_the_grasp_is_found(tmp_path: Path) -> None:
    (tmp_path / "sim" / "loop").mkdir(parents=True)
    (tmp_path / "control").mkdir()
    (tmp_path / "sim" / "loop" / "plain.py").write_text("x = 1\n")
    (tmp_path / "sim" / "loop" / "loop.py").write_text("# the Gripper on\n")
    assert naming_the_grasp(tmp_path) == ["sim/loop/loop.py"]


def _fitted(payload: PayloadConfig | None) -> tuple[World, Payload]:
    fixture = Payload.of(payload)
    return World(load_model(500, fixtures=[fixture]), [fixture]), fixture


def _held_quad(world: World, target: np.ndarray) -> None:
    """Hold the quad at ``target`` with a stiff force on its body (a test rig, not the autopilot): hover thrust on
    the rotors plus a PD force and a torque that keeps it level."""
    qpos, qvel = world.data.qpos[0:7], world.data.qvel[0:6]
    body = world.model.body("quad").id
    force = 600.0 * (target - qpos[0:3]) - 60.0 * qvel[0:3]
    world.data.xfrc_applied[body, 0:3] = force
    world.data.xfrc_applied[body, 3:6] = -0.5 * qvel[3:6] - 5.0 * qpos[4:7]  # small-angle: quaternion's vector part
    world.set_rotor_thrusts(HOVER)


def _rig(payload: PayloadConfig) -> tuple[World, Payload]:
    world, fixture = _fitted(payload)
    world.set_car_velocity((0.0, 0.0, 0.0), 0.0)
    fixture.place(np.zeros(3), 0.0)
    return world, fixture


def test_a_run_without_a_payload_has_no_gripper_and_the_gripper_sits_where_the_autopilot_is_told() -> None:
    bare = load_model(500)
    assert [bare.actuator(i).name for i in range(bare.nu)] == list(ROTOR_ACTUATORS)
    assert all(bare.body(i).name != GRIPPER_BODY for i in range(bare.nbody))
    world, fixture = _fitted(PayloadConfig())
    loaded = world.model
    assert fixture.mounting() == {"gripper_below_m": GRIPPER_BELOW_M}  # read from the MJCF: what the mission is told
    assert float(loaded.body(GRIPPER_BODY).mass[0]) == 0.0  # massless: the airframe's mass is the MJCF's
    assert float(loaded.body_subtreemass[loaded.body("quad").id]) == pytest.approx(vehicles.QUAD_MASS_KG)
    assert World(bare).fixtures[0].mounting() == {}  # no gripper: nothing stated
    parts = build(load_scenario(GRASP / "straight_2.yaml"))
    assert parts.plant.world.fixtures[0].has_payload
    assert parts.autopilot.mission.planner.config.gripper_below_m == GRIPPER_BELOW_M


def test_the_gripper_cannot_grasp_from_a_distance_and_lifts_what_it_touches() -> None:
    payload = PayloadConfig(mass_kg=0.3, size_m=0.08, friction=0.8)
    world, gripper = _rig(payload)
    top = vehicles.CAR_ROOF_M + payload.size_m
    gripper.set_gripper(True)
    above = np.array([0.0, 0.0, top + GRIPPER_BELOW_M + 0.01])  # the cup 1 cm above the payload's top
    for _ in range(500):
        _held_quad(world, above)
        world.step()
    gripped, on_pad = gripper.contacts()
    assert not gripped and on_pad and gripper.gripper_touch() == 0.0
    assert abs(gripper.above_pad()) < 1e-3
    for k in range(1500):  # down onto it (1 mm into it), then up by 0.5 m
        z = top + GRIPPER_BELOW_M - 0.001 + min(0.5, max(0.0, (k - 300) * 0.002 * 0.4))
        _held_quad(world, np.array([0.0, 0.0, z]))
        world.step()
    gripped, on_pad = gripper.contacts()
    assert gripped and not on_pad and gripper.gripper_touch() > 20.0  # the cup's 30 N less the payload's weight
    assert gripper.above_pad() > 0.45
    gripper.set_gripper(False)  # let go: it falls
    for _ in range(150):
        _held_quad(world, np.array([0.0, 0.0, top + GRIPPER_BELOW_M + 0.5]))
        world.step()
    assert not gripper.contacts()[0] and gripper.above_pad() < 0.3


def _braking(friction: float) -> tuple[float, float]:
    """A car at 8 m/s braking at 6 m/s^2 to a stop with the payload on its roof: how far the payload moved along
    the car and how far below the pad it ended (the quad hovers away)."""
    scenario = load_scenario(
        GRASP / "straight_2.yaml",
        [
            "car.start.speed_mps=8.0",
            "car.program=[{until_s: 1.4, accel_mps2: -6.0}]",
            f"car.payload.friction={friction}",
            "duration_s=2.0",
            "quad.mission.start_s=1.9",
        ],
    )
    plant = build(scenario).plant
    world = plant.world
    payload = world.fixtures[0]
    for _ in range(100):
        plant.actuate(HOVER)
        plant.advance()
    position, _ = payload.state()
    body, yaw = world.car_pose()
    along = float((position[0:2] - body[0:2]) @ np.array([np.cos(yaw), np.sin(yaw)]))
    return along, payload.above_pad()


@pytest.mark.slow
def test_the_payload_rides_on_friction_and_slides_off_under_hard_braking_when_it_is_low() -> None:
    along, below = _braking(0.2)  # 6 m/s^2 needs a friction of 0.61: it slides forward, off the pad's front edge
    assert along > 0.25 and below < -0.05
    along, below = _braking(0.8)
    assert abs(along) < 0.01 and abs(below) < 1e-3


def test_a_grasp_without_a_payload_is_refused_with_its_field() -> None:
    with pytest.raises(ConfigError) as err:
        load_scenario(GRASP / "straight_2.yaml", ["car.payload=null"])
    assert err.value.field == "quad.mission.kind" and "car.payload" in str(err.value)


def _plan(planner: GraspPlanner, t: float, height: float, switch: bool, gear: bool = False):
    return planner.step(t, np.array([0.0, 0.0, height]), np.zeros(3), 0.0, gear, switch)


def test_a_descent_that_finds_no_payload_climbs_away_and_tries_again() -> None:
    config = GraspConfig(start_s=0.0)
    planner = GraspPlanner(config, 1.0, 0.5, 0.02, 30)
    height, t, phases = 1.0, 0.0, []
    while t < 12.0:
        plan = _plan(planner, t, height, switch=False)  # nothing there: the switch never closes
        phases.append(plan.phase)
        assert not plan.grip
        height = float(plan.heights[0])
        t += 0.02
    assert planner.attempts >= 2 and "climb" in phases
    assert min(phases.index("climb"), len(phases)) > phases.index("descend")
    # a contact closes the switch: grip (the gripper on), then the lift, then carry; an open switch in the lift
    # is a miss
    planner = GraspPlanner(config, 1.0, 0.5, 0.02, 30)
    height, t = 1.0, 0.0
    while planner.phase != "grip":
        contact = height <= config.contact_height_m
        height = float(_plan(planner, t, height, switch=contact).heights[0])
        t += 0.02
    plan = _plan(planner, t, height, switch=True)
    assert plan.grip and plan.phase == "grip"
    for _ in range(20):
        t += 0.02
        plan = _plan(planner, t, float(plan.heights[0]), switch=True)
    assert plan.phase == "lift" and plan.grip and plan.rates[0] > 0.0
    for _ in range(6):  # the switch opens: the payload did not come along
        t += 0.02
        plan = _plan(planner, t, float(plan.heights[0]), switch=False)
    assert plan.phase == "climb" and not plan.grip


SHORT = [
    "duration_s=10.0",
    "quad.mission.start_s=3.0",
]


@pytest.mark.slow
def test_a_short_grasp_succeeds_and_the_disturbance_estimate_takes_the_payload_weight(tmp_path: Path) -> None:
    from quadtrack.loop.recording import RerunRecorder

    scenario = load_scenario(GRASP / "straight_2.yaml", SHORT)
    recorder = RerunRecorder(tmp_path / "grasp.rrd", "grasp")
    trace, outcome = build(scenario).run(recorder)
    assert recorder.written is not None and recorder.written.stat().st_size > 0  # its grasp tab and events too
    m = compute(trace, outcome, scenario.label, scenario.seed, mission="grasp").to_dict()
    g = m["grasp"]
    assert outcome.status == "ok" and g["success"] and g["attempts"] <= 2, g
    assert g["lifted_m"] >= LIFT_M and g["held_s"] >= HOLD_S and g["reason"] is None
    assert g["position_error_m"] < 0.04 and g["relative_speed_mps"] < 0.2
    assert g["grasp_time_s"] > scenario.quad.mission.start_s
    # the payload's weight on the quad: the offset-free estimate moves by m g / M downwards, and the quad holds
    # its tracking height
    payload = scenario.car.payload
    assert payload is not None
    carry = trace.view("phase") == 7
    assert carry[-1] and np.all(trace.view("gripper")[carry])
    expected = payload.mass_kg * 9.81 / vehicles.QUAD_MASS_KG
    assert float(trace.view("disturbance")[-1, 2]) == pytest.approx(-expected, rel=0.1)
    error = trace.view("quad_pos")[-50:] - trace.view("target")[-50:]
    assert float(np.max(np.abs(error[:, 2]))) < 0.03


class _LetsGo:
    """The autopilot, its gripper switched off ``after_s`` into the carry (a failing gripper)."""

    def __init__(self, autopilot, after_s: float) -> None:
        self.autopilot, self.after_s = autopilot, after_s
        self._carry_since: float | None = None
        self.horizon_times, self.mode_names = autopilot.horizon_times, autopilot.mode_names

    def step(self, obs: Observation, lap) -> tuple[Command, StepLog]:
        command, log = self.autopilot.step(obs, lap)
        if log.phase == "carry" and self._carry_since is None:
            self._carry_since = obs.t
        if self._carry_since is not None and obs.t - self._carry_since >= self.after_s:
            command = dataclasses.replace(command, gripper=False)
        return command, log


@pytest.mark.slow
def test_the_metrics_judge_a_payload_let_go_in_flight_as_dropped() -> None:
    from quadtrack.loop.closed_loop import run

    scenario = load_scenario(GRASP / "straight_2.yaml", ["duration_s=8.5", "quad.mission.start_s=3.0"])
    parts = build(scenario)
    trace, outcome = run(parts.plant, _LetsGo(parts.autopilot, 0.5), parts.config)
    g = compute(trace, outcome, scenario.label, scenario.seed, mission="grasp").to_dict()["grasp"]
    assert not g["success"] and g["reason"] == "dropped", g
    assert g["lifted_m"] >= LIFT_M and g["held_s"] < HOLD_S
    assert float(trace.view("payload_above_pad")[-1]) < 0.05  # it fell (back onto the roof, under the quad)
    assert not trace.view("gripped")[-1]


@pytest.mark.slow
def test_the_run_summary_says_how_the_grasp_went() -> None:
    from quadtrack.loop.metrics import Metrics
    from quadtrack.tools.cli import summary

    m = Metrics.failed("grasp-x", 0, "r", 1.0).to_dict() | {"status": "ok", "reason": None}  # a run that ended
    m["grasp"] = {"success": True, "attempts": 2, "grasp_time_s": 10.12, "relative_speed_mps": 0.12,
                  "position_error_m": 0.0103, "lifted_m": 0.6, "held_s": 9.56, "reason": None}  # fmt: skip
    assert "  grasp       held; closed at 10.12 s, 1.0 cm off centre, 0.12 m/s relative, lifted 0.60 m above the " \
        "roof, held 9.6 s (2 attempts)" in summary(m, None, None)  # fmt: skip
    m["grasp"] = dict(m["grasp"], success=False, attempts=1, reason="slipped")
    assert "  grasp       failed: slipped (1 attempt)" in summary(m, None, None)


def test_the_bench_summary_tabulates_the_grasp_from_the_fixture_s_table() -> None:
    from quadtrack.loop.metrics import Metrics
    from quadtrack.tools.report import Collected, summary_markdown

    def trial(success: bool, attempts: int, lifted: float | None, held: float | None, reason: str | None) -> dict:
        m = Metrics.failed("a", 0, "r", 1.0).to_dict() | {"status": "ok", "reason": None}
        m["grasp"] = {"success": success, "attempts": attempts, "grasp_time_s": 10.1, "relative_speed_mps": 0.1,
                      "position_error_m": 0.01, "lifted_m": lifted, "held_s": held, "reason": reason}  # fmt: skip
        return m

    collected = {"a": Collected([trial(True, 1, 0.6, 9.5, None), trial(False, 3, 0.2, 1.0, "dropped")])}
    text = summary_markdown(["a"], collected, 3.0, 1, False)
    assert "\nGrasp (from the truth: MuJoCo's payload body; held: the gripper on and touching it" in text
    assert (
        "| scenario | held | attempts | most attempts | lifted (m) | least lifted (m) | held (s) | least held (s) | "
        "closing error (cm) | closing speed (m/s) | grasp (s) | failures |"
    ) in text
    row = next(line for line in text.splitlines() if line.startswith("| a | 1/2 |"))
    assert row.endswith("| dropped x1 |") and "| 0.20 |" in row  # the least lifted of the two trials
    tracking_only = {"a": Collected([Metrics.failed("a", 0, "r", 1.0).to_dict()])}
    assert "Grasp (" not in summary_markdown(["a"], tracking_only, 3.0, 1, False)
