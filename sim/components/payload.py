"""The payload on the car's roof and the gripper under the quad: one world fixture (``quadtrack.contracts.Fixture``),
everything a grasp needs of the simulated side in one place.

- its scenario key: ``car.payload`` (``PayloadConfig``: a cube's mass, edge and friction; none: the roof is bare);
- its model: the cube on a free joint on the car pad's centre (``add_payload``); without a payload the gripper's pad,
  its adhesion actuator and its switch are taken out of the scene (``remove_gripper``), so that the run's model is
  the quadrotor's as it was before it had a gripper, to the last bit of every result;
- each step: the gripper as commanded (``Command.gripper``), its contact switch (``Observation.gripper_contact``)
  and the truth: the payload's centre, velocity, height above the pad and its contacts with the gripper and the pad
  (the trace's columns ``gripper``, ``gripper_contact``, ``payload_pos``, ``payload_vel``, ``payload_above_pad``,
  ``gripped``, ``payload_on_pad``, in every run's trace: NaN and false without a payload);
- its outcome: the metrics' ``grasp`` section (``Grasp``, ``grasp_outcome``), judged from the trace, of a run with
  ``quad.mission.kind: grasp``; its line in the run's summary and its table in the bench's;
- its recording panel: the payload drawn and a "Grasp" tab (``GraspPanel``), handed Rerun by the recorder.

Importing it imports no MuJoCo (a scenario loads without it): the model's parts are read when it is fitted.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Annotated, Any, ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from quadtrack.contracts import CHATTER_S, PHASE_NOTES, PHASES, CarModel, Command, OutcomeTable, TraceColumn
from quadtrack.section import Section
from quadtrack.settings import Setting

if TYPE_CHECKING:
    import mujoco

GRIPPER_BODY = "quad_gripper"  # the gripper's pad (a massless body welded under the quad), its geom and switch site
GRIPPER_ACTUATOR = "gripper"  # its adhesion actuator: ctrl 0 off, 1 on
GRIPPER_TOUCH = "quad_gripper_touch"  # its contact switch (a touch sensor)
GRIPPER_SWITCH_N = 0.3  # the gripper's contact switch closes above this normal force on its pad
PAYLOAD = "payload"  # the body, free joint (payload_root) and geom a car.payload adds at load time
PAYLOAD_JOINT = "payload_root"
PAYLOAD_CONTACT_BITS = 3  # contype and conaffinity: it touches the car's pad and the quad (bit 1) and the gripper (2)
MISSION = "grasp"


class PayloadConfig(Section):
    """An object resting on the centre of the car's roof pad (the scenario's ``car.payload``): a cube that MuJoCo
    simulates as a free body, carried by friction and contact alone, for the quad to pick up."""

    mass_kg: Annotated[float, Field(gt=0.0, le=0.5), Setting("kg", "its mass (at most 0.5)")] = 0.2
    size_m: Annotated[
        float,
        Field(ge=0.06, le=0.1),
        Setting("m", "the cube's edge (0.06 to 0.1: it stands between the quad's feet, taller than they reach)"),
    ] = 0.06
    friction: Annotated[
        float,
        Field(gt=0.0, le=2.0),
        Setting("", "its sliding friction coefficient against the roof pad and the gripper"),
    ] = 0.8


CAR_KEYS: dict[str, tuple[Any, Any]] = {
    "payload": (
        Annotated[
            PayloadConfig | None,
            Setting("", "an object on the roof pad for `quad.mission.kind: grasp` to pick up; none: the roof is bare"),
        ],
        None,
    ),
}


# -- the model ---------------------------------------------------------------------------------------------------
def remove_gripper(spec: mujoco.MjSpec) -> None:
    """Take the gripper out of a scene (its pad's body, adhesion actuator and contact switch; its drawn cup stays).
    It is massless and off, but a body welded to the quad changes the order of MuJoCo's composite-inertia sums:
    a flight's state would differ in its 13th digit (1e-13 m over 40 s), and a run's metrics with it."""
    names = [a.name for a in spec.actuators]
    if GRIPPER_ACTUATOR not in names:
        return
    index = names.index(GRIPPER_ACTUATOR)
    for key in spec.keys:
        ctrl = list(key.ctrl)
        if len(ctrl) == len(names):
            key.ctrl = ctrl[:index] + ctrl[index + 1 :]
    spec.delete(spec.actuator(GRIPPER_ACTUATOR))
    spec.delete(spec.sensor(GRIPPER_TOUCH))
    spec.delete(spec.body(GRIPPER_BODY))


def add_payload(spec: mujoco.MjSpec, payload: PayloadConfig) -> None:
    """A cube of ``payload.size_m`` and ``payload.mass_kg`` on a free joint, resting on the car pad's centre
    (``Payload.start`` puts it there at the start of a run). Its geom has contact priority over the pad's and the
    gripper's, so its own ``friction`` is the coefficient of both contacts; the pad's stiff contact (``solref``
    0.004 s) is its too, so that friction holds it under a steady sideways load."""
    import mujoco

    from quadtrack.world.scene import CAR_ROOF_SITE, VISUAL_GROUP

    roof = next(s for s in spec.sites if s.name == CAR_ROOF_SITE)
    half = 0.5 * payload.size_m
    body = spec.worldbody.add_body(name=PAYLOAD, pos=[0.0, 0.0, float(roof.pos[2]) + half])
    body.mass = payload.mass_kg
    body.inertia = [payload.mass_kg * payload.size_m**2 / 6.0] * 3  # a solid cube: m a^2 / 6 about each axis
    body.ipos = [0.0, 0.0, 0.0]  # its centre of mass at its centre (MjSpec's add_body leaves ipos at pos)
    body.iquat = [1.0, 0.0, 0.0, 0.0]
    body.explicitinertial = True
    body.add_freejoint(name=PAYLOAD_JOINT)
    body.add_geom(
        name=PAYLOAD,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[half, half, half],
        density=0.0,
        contype=PAYLOAD_CONTACT_BITS,
        conaffinity=PAYLOAD_CONTACT_BITS,
        condim=3,
        priority=1,
        friction=[payload.friction, 0.01, 0.001],
        solref=[0.004, 1.0],
        rgba=[0.85, 0.3, 0.6, 1.0],
        group=VISUAL_GROUP,
    )


# -- the outcome ---------------------------------------------------------------------------------------------------
def _f(unit: str, meaning: str, **default: Any) -> Any:
    return Field(description=meaning, json_schema_extra={"unit": unit}, **default)


class Grasp(BaseModel):
    """How a grasp went (runs with ``quad.mission.kind: grasp``), from the truth: MuJoCo's payload body and its
    contacts with the gripper and the car's pad."""

    model_config = ConfigDict(extra="forbid")

    success: bool = _f(
        "",
        "the payload was held (the gripper on and touching it, the payload off the car's pad) for at least 3 s "
        "without a break and lifted at least 0.5 m above the pad meanwhile",
    )
    attempts: int = _f("", "descents the autopilot began (a miss climbs back and tries again)")
    grasp_time_s: float | None = _f(
        "s", "when the gripper, on, closed on the payload it then held longest (null: it never closed on it)"
    )
    relative_speed_mps: float | None = _f("m/s", "the quad's speed relative to the payload at that instant")
    position_error_m: float | None = _f("m", "the quad's centre (over the gripper) to the payload's, horizontal, then")
    lifted_m: float | None = _f("m", "the payload's lowest point's greatest height above the pad while held")
    held_s: float | None = _f("s", "how long it was held (gaps under 0.1 s are contact chatter)")
    reason: str | None = _f(
        "",
        "why it failed: missed (the gripper never held it), slipped (it slid off the car, or out of the gripper "
        "before it was lifted 5 cm), dropped (it fell from the gripper later), timed out (still held at the end, "
        "not yet long or high enough; or never reached) (null on success)",
    )


HOLD_S = 3.0  # a grasp succeeds when the payload is held this long ...
LIFT_M = 0.5  # ... and lifted this high above the car's pad meanwhile
SLIPPED_BELOW_M = 0.05  # a payload that left the gripper before it was lifted this high slipped out of it
OFF_THE_CAR_M = -0.02  # a payload this far below the pad's surface has left the car


def _stretches(mask: np.ndarray, gap: int) -> list[tuple[int, int]]:
    """The runs of True in ``mask`` as (first, last) steps, gaps shorter than ``gap`` steps bridged."""
    stretches: list[tuple[int, int]] = []
    for k in np.flatnonzero(mask):
        if stretches and k - stretches[-1][1] <= gap:
            stretches[-1] = (stretches[-1][0], int(k))
        else:
            stretches.append((int(k), int(k)))
    return stretches


def grasp_outcome(trace: Any) -> Grasp:
    """How a grasp went, from the truth the trace (``quadtrack.loop.closed_loop.Trace``) kept: when the gripper
    closed on the payload, how fast and how far off, how long it was held off the car's pad and how high, and why it
    failed."""
    t, phase = trace.view("t"), trace.view("phase")
    descend = PHASES.index("descend")
    attempts = int(np.count_nonzero((phase == descend) & (np.r_[-1, phase[:-1]] != descend)))
    closed = trace.view("gripper") & trace.view("gripped")  # the gripper on, touching the payload
    above = trace.view("payload_above_pad")
    held = closed & ~trace.view("payload_on_pad")
    gap = max(1, math.ceil(CHATTER_S / trace.dt))
    stretches = _stretches(held, gap)
    off_car = bool(np.any(above < OFF_THE_CAR_M))

    def closing(before: int) -> int:
        """The first step of the closed stretch that holds step ``before``."""
        k = before
        while k > 0 and closed[k - 1]:
            k -= 1
        return k

    if stretches:
        first, last = max(stretches, key=lambda s: t[s[1]] - t[s[0]])
        held_s = float(t[last] - t[first]) + trace.dt
        lifted = float(np.nanmax(above[first : last + 1]))
        k0 = closing(first)
        if held_s >= HOLD_S - 1e-9 and lifted >= LIFT_M:
            reason = None
        elif last >= trace.steps - 1 - gap:
            reason = "timed out"
        else:
            reason = "dropped" if lifted >= SLIPPED_BELOW_M else "slipped"
    else:
        held_s, lifted = None, None
        touched = np.flatnonzero(closed)
        k0 = int(touched[0]) if touched.size else -1
        if k0 >= 0 and closed[-1]:
            reason = "timed out"
        elif k0 >= 0 or off_car:
            reason = "slipped"
        else:
            reason = "missed" if attempts else "timed out"
    if k0 < 0:
        return Grasp(
            success=False,
            attempts=attempts,
            grasp_time_s=None,
            relative_speed_mps=None,
            position_error_m=None,
            lifted_m=lifted,
            held_s=held_s,
            reason=reason,
        )
    rel_v = trace.view("quad_vel")[k0] - trace.view("payload_vel")[k0]
    offset = trace.view("quad_pos")[k0, 0:2] - trace.view("payload_pos")[k0, 0:2]
    return Grasp(
        success=reason is None,
        attempts=attempts,
        grasp_time_s=float(t[k0]),
        relative_speed_mps=float(np.linalg.norm(rel_v)),
        position_error_m=float(np.hypot(*offset)),
        lifted_m=lifted,
        held_s=held_s,
        reason=reason,
    )


def _cm(x: float | None) -> str:
    return "n/a" if x is None else f"{100 * x:.1f} cm"


# -- the fixture ---------------------------------------------------------------------------------------------------
class Payload:
    """The payload and the gripper of one run (``quadtrack.contracts.Fixture``): built from the scenario (its
    ``car.payload``; ``None``: inert), assembled into the scene, fitted to the compiled world (``attach``: what the
    model holds decides, so a world compiled with a payload has one), placed at the run's start (``start``)."""

    columns: ClassVar[tuple[TraceColumn, ...]] = (
        TraceColumn("gripper", (), "", "the gripper commanded on", bool),
        TraceColumn("gripper_contact", (), "", "the gripper's contact switch (what the autopilot senses)", bool),
        TraceColumn("payload_pos", (3,), "m", "the truth: the payload's centre (NaN: no payload)"),
        TraceColumn("payload_vel", (3,), "m/s", "the truth: its velocity"),
        TraceColumn("payload_above_pad", (), "m", "the truth: the payload's lowest point above the car pad's surface"),
        TraceColumn("gripped", (), "", "the truth: the gripper's pad touches the payload", bool),
        TraceColumn("payload_on_pad", (), "", "the truth: the payload touches the car's pad", bool),
    )
    mission: ClassVar[str] = MISSION
    section: ClassVar[str] = "grasp"
    section_model: ClassVar[type[BaseModel]] = Grasp
    section_meaning: ClassVar[str] = "a grasp run's outcome (null for other missions)"
    car_keys: ClassVar[dict[str, tuple[Any, Any]]] = CAR_KEYS
    panel: ClassVar[Any] = None  # its recording panel (``GraspPanel``, below)
    table: ClassVar[OutcomeTable] = OutcomeTable(
        "grasp",
        "Grasp (from the truth: MuJoCo's payload body; held: the gripper on and touching it, off the car's pad; "
        "lifted: its lowest point above the pad; closing: the quad's centre to the payload's and their relative "
        "speed when the gripper closed on it):",
        "held",
        (
            ("lifted (m)", "grasp.lifted_m", 1.0),
            ("held (s)", "grasp.held_s", 1.0),
            ("closing error (cm)", "grasp.position_error_m", 100.0),
            ("closing speed (m/s)", "grasp.relative_speed_mps", 1.0),
            ("grasp (s)", "grasp.grasp_time_s", 1.0),
        ),
        least=("grasp.lifted_m", "grasp.held_s"),
    )

    def __init__(self, scenario: Any = None) -> None:
        car = getattr(scenario, "car", None)
        self.config: PayloadConfig | None = getattr(car, "payload", None)
        self.has_gripper = False
        self.has_payload = False
        self._commanded = False
        self._switch = False
        self._world: Any = None

    @classmethod
    def of(cls, config: PayloadConfig | None) -> Payload:
        """The fixture of ``config`` (``None``: inert) without a scenario."""
        fixture = cls()
        fixture.config = config
        return fixture

    def __repr__(self) -> str:  # what it assembles (a compiled scene is known by it)
        return f"Payload({self.config!r})"

    @property
    def active(self) -> bool:
        return self.config is not None

    @property
    def rides_car(self) -> bool:
        return self.has_payload

    @staticmethod
    def problem(scenario: Any) -> str | None:
        """A grasp needs a payload to pick up."""
        if scenario.quad.mission.kind == MISSION and scenario.car.payload is None:
            return "quad.mission.kind: `grasp` needs a car.payload to pick up (mass_kg, size_m, friction)"
        return None

    @staticmethod
    def outcome(trace: Any) -> Grasp:
        return grasp_outcome(trace)

    @staticmethod
    def summary_line(section: Mapping[str, Any]) -> str:
        """The run summary's line of a ``grasp`` section."""
        tries = f"{section['attempts']} attempt" + ("s" if section["attempts"] != 1 else "")
        if section["success"]:
            return (
                f"held; closed at {section['grasp_time_s']:.2f} s, {_cm(section['position_error_m'])} off centre, "
                f"{section['relative_speed_mps']:.2f} m/s relative, lifted {section['lifted_m']:.2f} m above the "
                f"roof, held {section['held_s']:.1f} s ({tries})"
            )
        return f"failed: {section['reason']} ({tries})"

    # -- the world ----------------------------------------------------------------------------------------------
    def assemble(self, spec: Any) -> None:
        if self.config is not None:
            add_payload(spec, self.config)
        else:
            remove_gripper(spec)

    def attach(self, world: Any) -> None:
        from quadtrack.world.scene import CAR_JOINTS, CAR_PAD, CAR_ROOF_SITE

        model, data = world.model, world.data
        self._world = world
        names = {model.actuator(i).name for i in range(model.nu)}
        self.has_gripper = GRIPPER_ACTUATOR in names
        self.has_payload = self.has_gripper and any(model.body(i).name == PAYLOAD for i in range(model.nbody))
        if self.has_gripper:
            self._gripper_ctrl = int(model.actuator(GRIPPER_ACTUATOR).id)
            self._gripper_touch_adr = int(model.sensor(GRIPPER_TOUCH).adr[0])
            self._gripper_geom = int(model.geom(GRIPPER_BODY).id)
            geom = model.geom(GRIPPER_BODY)
            self._below_m = -(float(geom.pos[2]) - float(geom.size[2]))  # its face below the centre of mass
        if self.has_payload:
            q, v = model.joint(PAYLOAD_JOINT).qposadr[0], model.joint(PAYLOAD_JOINT).dofadr[0]
            self._payload_qpos = data.qpos[q : q + 7]
            self._payload_qvel = data.qvel[v : v + 6]
            self._payload_geom = int(model.geom(PAYLOAD).id)
            self._payload_half = float(model.geom(PAYLOAD).size[2])
            self._roof_local_m = float(model.site(CAR_ROOF_SITE).pos[2])
            self._pad = int(model.geom(CAR_PAD).id)
            self._pad_half_height = float(model.geom(CAR_PAD).size[2])
            car_q = int(model.joint(CAR_JOINTS[0]).qposadr[0])
            self._car_qpos = data.qpos[car_q : car_q + 3]

    def start(self, car: CarModel) -> None:
        """With a payload: the car's body moving with the truth from the start, the payload on the pad's centre."""
        if not self.has_payload:
            return
        yaw_rate = car.yaw_rate
        self._world.set_car_velocity(car.velocity, yaw_rate)
        self.place(car.velocity, yaw_rate)

    def mounting(self) -> Mapping[str, float]:
        return {"gripper_below_m": self._below_m} if self.has_gripper else {}

    def place(self, velocity_mps: Any, yaw_rate_rps: float) -> None:
        """Put the payload at rest on the pad's centre, turned with the car and moving with it (its world velocity
        (3,) and yaw rate): the start of a run."""
        if not self.has_payload:
            return
        import mujoco

        world = self._world
        x, y, yaw = (float(c) for c in self._car_qpos)
        self._payload_qpos[0:3] = (x, y, self._roof_local_m + self._payload_half)
        self._payload_qpos[3:7] = (math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw))
        self._payload_qvel[0:3] = (float(velocity_mps[0]), float(velocity_mps[1]), 0.0)
        self._payload_qvel[3:6] = (0.0, 0.0, yaw_rate_rps)  # body frame: z is the world's for an upright cube
        mujoco.mj_forward(world.model, world.data)

    def set_gripper(self, on: bool) -> None:
        """Switch the gripper on (its adhesion pulls what its pad touches) or off; without a gripper, nothing."""
        if self.has_gripper:
            self._world.data.ctrl[self._gripper_ctrl] = 1.0 if on else 0.0

    def gripper_touch(self) -> float:
        """The gripper's contact switch: the normal force its touch sensor reads (N; 0 without a gripper)."""
        return float(self._world.data.sensordata[self._gripper_touch_adr]) if self.has_gripper else 0.0

    def switch(self) -> bool:
        self._switch = self.has_gripper and self.gripper_touch() > GRIPPER_SWITCH_N
        return self._switch

    def actuate(self, command: Command) -> None:
        self._commanded = command.gripper
        self.set_gripper(command.gripper)

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """The truth: the payload's centre (3,) and velocity (3,) in the world frame (NaN without a payload)."""
        if not self.has_payload:
            return np.full(3, np.nan), np.full(3, np.nan)
        return self._payload_qpos[0:3].copy(), self._payload_qvel[0:3].copy()

    def above_pad(self) -> float:
        """The truth: how high the payload's lowest point is above the pad's surface (m; NaN without one)."""
        if not self.has_payload:
            return math.nan
        data = self._world.data
        corners = data.geom_xmat[self._payload_geom].reshape(3, 3)
        reach = self._payload_half * float(np.abs(corners[2]).sum())  # the cube's lowest corner below its centre
        pad_top = float(data.geom_xpos[self._pad, 2]) + self._pad_half_height
        return float(data.geom_xpos[self._payload_geom, 2]) - reach - pad_top

    def contacts(self) -> tuple[bool, bool]:
        """The truth about the payload: whether the gripper's pad touches it, and whether it touches the pad."""
        if not self.has_payload:
            return False, False
        data, payload = self._world.data, self._payload_geom
        gripped = on_pad = False
        for i in range(data.ncon):
            c = data.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            if payload not in (g1, g2):
                continue
            other = g2 if g1 == payload else g1
            gripped |= other == self._gripper_geom
            on_pad |= other == self._pad
        return gripped, on_pad

    def row(self) -> Mapping[str, object]:
        if not self.has_payload:
            return {"gripper": self._commanded, "gripper_contact": self._switch}
        position, velocity = self.state()
        gripped, on_pad = self.contacts()
        return {
            "gripper": self._commanded,
            "gripper_contact": self._switch,
            "payload_pos": position,
            "payload_vel": velocity,
            "payload_above_pad": self.above_pad(),
            "gripped": gripped,
            "payload_on_pad": on_pad,
        }


# -- the recording -------------------------------------------------------------------------------------------------
CM = 100.0
TRACKING = PHASES.index("track")


class GraspPanel:
    """A run with a payload on the car: the payload drawn and a "Grasp" tab (the payload's height above the pad, the
    gripper on, its switch and the payload held, and the load: the disturbance estimate's d_z); the events give the
    grasp's phases, the gripper's closing and the outcome. The recorder hands it Rerun (``rr``, ``rrb``): the one
    module that imports Rerun stays the recorder."""

    @staticmethod
    def wanted(trace: Any, start: int) -> bool:
        """Whether the run has a payload (its first rows show one)."""
        return bool(np.isfinite(trace.column("payload_pos")[start, 0]))

    @staticmethod
    def tab(rrb: Any) -> Any:
        return rrb.Vertical(  # a grasp run's (a payload on the car): its truth, the gripper, the load
            rrb.TimeSeriesView(name="Grasp: payload above the pad (cm)", origin="/plots/grasp/cm"),
            rrb.TimeSeriesView(
                name="Gripper on, its switch, the payload held (truth): 0 / 1",
                origin="/plots/grasp/state",
                axis_y=rrb.ScalarAxis(range=(-0.1, 3.4), zoom_lock=True),
            ),
            rrb.TimeSeriesView(name="Load: the disturbance estimate's d_z (m/s^2)", origin="/plots/grasp/load"),
            row_shares=[1, 1, 1],
            name="Grasp",
        )

    @staticmethod
    def write(rec: Any, rr: Any, trace: Any, roof_m: float, start: int, stop: int) -> None:
        """A grasp run's rows: the payload's height above the pad (cm, the truth), the gripper commanded on, its
        switch (what the autopilot senses), the payload held (the truth: touching the gripper, off the pad), the
        disturbance estimate's d_z (the payload's weight once lifted), the payload drawn, and the phases as
        events."""
        sl = slice(start, stop)
        t = trace.column("t")[sl]
        times = [rr.TimeColumn("sim_time", duration=t), rr.TimeColumn("step", sequence=np.arange(start, stop))]
        if start == 0:
            rec.log(
                "plots/grasp/cm/above_pad",
                rr.SeriesLines(names="payload above the pad", colors=[230, 80, 180]),
                static=True,
            )
            names = ["gripper on (+2)", "gripper's switch (+1)", "held (truth)"]
            colors = [[90, 160, 255], [255, 200, 0], [120, 220, 120]]
            rec.log("plots/grasp/state", rr.SeriesLines(names=names, colors=colors), static=True)
            rec.log("plots/grasp/load", rr.SeriesLines(names="d_z", colors=[255, 255, 255]), static=True)
            half = max(0.005, float(trace.column("payload_pos")[0, 2]) - roof_m)  # it starts resting on the roof
            box = rr.Boxes3D(half_sizes=[[half] * 3], colors=[[255, 150, 0]], fill_mode="solid")
            rec.log("world/payload", box, static=True)
        above = CM * trace.column("payload_above_pad")[sl]
        rec.send_columns("plots/grasp/cm/above_pad", indexes=times, columns=rr.Scalars.columns(scalars=above))
        held = trace.column("gripped")[sl] & ~trace.column("payload_on_pad")[sl]
        state = np.column_stack(
            [2.0 + trace.column("gripper")[sl], 1.0 + trace.column("gripper_contact")[sl], held.astype(float)]
        )
        rec.send_columns("plots/grasp/state", indexes=times, columns=rr.Scalars.columns(scalars=state))
        load = trace.column("disturbance")[sl, 2]
        rec.send_columns("plots/grasp/load", indexes=times, columns=rr.Scalars.columns(scalars=load))
        rec.send_columns(
            "world/payload", indexes=times, columns=rr.Transform3D.columns(translation=trace.column("payload_pos")[sl])
        )
        before = int(trace.column("phase")[start - 1]) if start > 0 else TRACKING
        phases = np.r_[before, trace.column("phase")[sl].astype(int)]
        steps = start + np.flatnonzero(phases[1:] != phases[:-1])
        if steps.size:
            at = [rr.TimeColumn("sim_time", duration=trace.column("t")[steps]), rr.TimeColumn("step", sequence=steps)]
            names = [PHASES[int(trace.column("phase")[k])] for k in steps]
            text = [f"grasp: {name}{PHASE_NOTES.get(name, '')}" for name in names]
            level = ["WARN" if name == "climb" else "INFO" for name in names]
            rec.send_columns("events", indexes=at, columns=rr.TextLog.columns(text=text, level=level))

    @staticmethod
    def end(rec: Any, rr: Any, trace: Any) -> None:
        """The grasp's closing and outcome, as the metrics judge them from the truth."""
        if not trace.steps:
            return
        g = grasp_outcome(trace)
        t = trace.column("t")
        events: list[tuple[float, int, str, str]] = []
        if g.grasp_time_s is not None:
            k = int(np.argmin(np.abs(t[: trace.steps] - g.grasp_time_s)))
            text = (
                f"gripper closed on the payload (truth): {CM * (g.position_error_m or 0.0):.1f} cm off its centre, "
                f"{g.relative_speed_mps or 0.0:.2f} m/s relative to it"
            )
            events.append((g.grasp_time_s, k, text, "INFO"))
        end = trace.steps - 1
        if g.success:
            text = (
                f"grasped (truth): held {g.held_s:.1f} s, lifted {g.lifted_m:.2f} m above the pad, "
                f"{g.attempts} attempt(s)"
            )
        else:
            text = f"grasp failed (truth): {g.reason} after {g.attempts} attempt(s)"
        events.append((float(t[end]), end, text, "INFO" if g.success else "WARN"))
        at = [
            rr.TimeColumn("sim_time", duration=[e[0] for e in events]),
            rr.TimeColumn("step", sequence=[e[1] for e in events]),
        ]
        rec.send_columns(
            "events", indexes=at, columns=rr.TextLog.columns(text=[e[2] for e in events], level=[e[3] for e in events])
        )


Payload.panel = GraspPanel
