"""The MuJoCo world: load the scene, drive the rotors, step, and read the quad and car state by name.

``describe`` turns the compiled model into a ``SceneDescription``: the small fixed facts (shapes, rotor names,
thrust limits, the car's roof height) that the recorder and the autopilot's configuration need, read by name.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from quadtrack import plugins
from quadtrack.contracts import Airframe, Fixture, QuadTruth, SensedTruth
from quadtrack.geometry import FloatArray, quat_to_matrix, quat_to_rpy, wrap_angle
from quadtrack.paths import SCENE_XML

if TYPE_CHECKING:
    from quadtrack.world.aero import Occluder

# MuJoCo's free joint: qpos = [position (3), quaternion wxyz (4)], qvel = [linear velocity in the world
# frame (3), angular velocity in the body frame (3)].
FREE_POS, FREE_QUAT = slice(0, 3), slice(3, 7)
FREE_LINVEL, FREE_ANGVEL = slice(0, 3), slice(3, 6)

QUAD_BODY = "quad"
QUAD_JOINT = "quad_root"
CAR_BODY = "car"
CAR_JOINTS = ("car_x", "car_y", "car_yaw")
CAR_PAD = "car_pad"  # the landing pad's collision geom on the roof
QUAD_GEAR = ("quad_foot_fl", "quad_foot_fr", "quad_foot_rr", "quad_foot_rl")  # geoms (and sites of the same name)
GEAR_TOUCH = ("quad_touch_fl", "quad_touch_fr", "quad_touch_rr", "quad_touch_rl")  # the feet's touch sensors
CAR_ROOF_SITE = "car_roof"  # on top of the car's roof: the height the MPC's floor is measured from
CAMERA = "quad_down"
CAR_MARKER = "car_marker"  # the visual geom on the car's roof that carries its fiducial (quadtrack.components.rendered)
MARKER_BLACK_FRACTION = 0.8  # the fiducial's black square spans 8 of the geom's 10 cells (a white cell around)
ROTOR_ACTUATORS = ("thrust_front_left", "thrust_front_right", "thrust_rear_right", "thrust_rear_left")


@dataclass(frozen=True, eq=False)
class GeomShape:
    """A visual geom of a body, in the body frame: kind (box, cylinder, capsule, sphere, ellipsoid),
    MuJoCo ``size`` (half sizes / radius, half length), position (3,), orientation wxyz (4,), rgba (4,)."""

    name: str
    kind: str
    size: FloatArray
    pos: FloatArray
    quat_wxyz: FloatArray
    rgba: FloatArray


_GEOM_KINDS = {
    mujoco.mjtGeom.mjGEOM_BOX: "box",
    mujoco.mjtGeom.mjGEOM_CYLINDER: "cylinder",
    mujoco.mjtGeom.mjGEOM_CAPSULE: "capsule",
    mujoco.mjtGeom.mjGEOM_SPHERE: "sphere",
    mujoco.mjtGeom.mjGEOM_ELLIPSOID: "ellipsoid",
}
VISUAL_GROUP = 2
# MuJoCo resets the data (silently teleporting the quad) when the state blows up; these counters say so.
_INSTABILITY_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
)


def body_shapes(model: mujoco.MjModel, body: str) -> list[GeomShape]:
    """The visual geoms (group 2) of ``body``, read from the compiled model."""
    body_id = model.body(body).id
    shapes = []
    for g in range(model.ngeom):
        if model.geom_bodyid[g] != body_id or model.geom_group[g] != VISUAL_GROUP:
            continue
        kind = _GEOM_KINDS.get(mujoco.mjtGeom(model.geom_type[g]))
        if kind is None:
            continue
        mat = model.geom_matid[g]
        rgba = model.mat_rgba[mat] if mat >= 0 else model.geom_rgba[g]
        shapes.append(
            GeomShape(
                name=model.geom(g).name or f"geom{g}",
                kind=kind,
                size=model.geom_size[g].copy(),
                pos=model.geom_pos[g].copy(),
                quat_wxyz=model.geom_quat[g].copy(),
                rgba=np.array(rgba, dtype=float),
            )
        )
    return shapes


@dataclass(frozen=True, eq=False)
class SceneDescription:
    """What the recorder, the renderer and the autopilot's set-up need to know of the world, read from the
    compiled model: each body's visual shapes, the rotor names and thrust limits (N), the car's roof height
    above its origin (m), the scene file it came from, and the down camera's mount on the quad: its position
    (3,) and orientation (3, 3, camera to body) in the body frame."""

    quad_shapes: tuple[GeomShape, ...]
    car_shapes: tuple[GeomShape, ...]
    rotor_names: tuple[str, ...]
    thrust_min_n: FloatArray
    thrust_max_n: FloatArray
    car_roof_m: float
    scene_xml: Path
    camera_position_body_m: FloatArray
    camera_rotation_body: FloatArray
    allocation: FloatArray  # (4, 4): wrench [Fz, tau] = allocation @ rotor thrusts
    gear_height_m: float = 0.0  # the centre of mass above the surface the quad stands on (its feet's bottom)
    pad_half_size_m: tuple[float, float] = (0.0, 0.0)  # the landing pad's half length and half width
    world_shapes: tuple[GeomShape, ...] = ()  # the world body's visual geoms in the world frame (occluders)

    @property
    def rotor_labels(self) -> tuple[str, ...]:
        """Rotor names without the actuator prefix (``front_left``...)."""
        return tuple(n.removeprefix("thrust_") for n in self.rotor_names)


def describe(model: mujoco.MjModel, scene_xml: Path = SCENE_XML) -> SceneDescription:
    """The ``SceneDescription`` of a compiled scene."""
    ids = [model.actuator(n).id for n in ROTOR_ACTUATORS]
    return SceneDescription(
        quad_shapes=tuple(body_shapes(model, QUAD_BODY)),
        car_shapes=tuple(body_shapes(model, CAR_BODY)),
        rotor_names=ROTOR_ACTUATORS,
        thrust_min_n=model.actuator_ctrlrange[ids, 0].copy(),
        thrust_max_n=model.actuator_ctrlrange[ids, 1].copy(),
        car_roof_m=float(model.site(CAR_ROOF_SITE).pos[2]),
        scene_xml=scene_xml,
        camera_position_body_m=model.camera(CAMERA).pos.copy(),
        camera_rotation_body=quat_to_matrix(model.camera(CAMERA).quat),
        allocation=read_airframe(model).allocation,
        gear_height_m=gear_height(model),
        pad_half_size_m=(float(model.geom(CAR_PAD).size[0]), float(model.geom(CAR_PAD).size[1])),
        world_shapes=tuple(body_shapes(model, "world")),
    )


def car_marker(model: mujoco.MjModel) -> tuple[float, float]:
    """The car's fiducial: the height of its surface above the car's origin and the side of its black square (m),
    from the geom ``CAR_MARKER``."""
    geom = model.geom(CAR_MARKER)
    return float(geom.pos[2] + geom.size[2]), 2.0 * float(geom.size[0]) * MARKER_BLACK_FRACTION


def camera_fov_deg(
    model: mujoco.MjModel, width: int, height: int, fovy_deg: float | None = None
) -> tuple[float, float]:
    """The down camera's full horizontal and vertical field of view (deg) for a ``width`` x ``height`` picture,
    its vertical one ``fovy_deg`` (``None``: the MJCF's ``fovy``; square pixels)."""
    fovy = float(model.cam_fovy[model.camera(CAMERA).id]) if fovy_deg is None else fovy_deg
    half = math.tan(math.radians(fovy) / 2.0)
    return 2.0 * math.degrees(math.atan(half * width / height)), fovy


def gear_height(model: mujoco.MjModel) -> float:
    """How high the quad's centre of mass stands above a flat surface its feet rest on (m)."""
    return max(-(float(model.geom(n).pos[2]) - float(model.geom(n).size[0])) for n in QUAD_GEAR)


@dataclass(frozen=True)
class AirframeChanges:
    """How the simulated quadrotor differs from the MJCF's nominal one (which the autopilot is told about).

    Attributes:
        rotor_time_constant_s: first-order thrust lag of each rotor; 0 is instant thrust (MJCF as written).
        mass_error, inertia_error: the plant's mass and principal inertia are nominal x (1 + error).
    """

    rotor_time_constant_s: float = 0.0
    mass_error: float = 0.0
    inertia_error: float = 0.0


def inert_fixtures() -> tuple[Fixture, ...]:
    """One inert fixture of each registered class (``quadtrack.plugins.fixtures``): the world as if it had none."""
    return tuple(cls(None) for cls in plugins.fixtures())


def load_model(
    physics_hz: int,
    scene: Path = SCENE_XML,
    changes: AirframeChanges | None = None,
    occluders: tuple[Occluder, ...] = (),
    fixtures: Sequence[Fixture] | None = None,
) -> mujoco.MjModel:
    """Compile the scene with ``timestep = 1 / physics_hz``, with the airframe ``changes`` applied and each of the
    ``fixtures`` assembled into it (``Fixture.assemble``; ``None``: inert ones, ``inert_fixtures``, which take
    their parts out of the scene). The ``occluders`` (the scenario's ``world.occluders``) are drawn boxes of the
    world (``add_occluders``); without any the model is the scene's as written.

    A rotor lag becomes MuJoCo's own actuator dynamics: ``dyntype="filterexact"`` (exact integration of
    act' = (ctrl - act) / tau, stable for any step) with ``actearly`` so the thrust of a step is the one its
    activation reaches within it (no extra step of delay).
    """
    spec = mujoco.MjSpec.from_file(str(scene))
    spec.option.timestep = 1.0 / physics_hz
    changes = changes or AirframeChanges()
    if changes.rotor_time_constant_s > 0.0:
        for name in ROTOR_ACTUATORS:
            act = spec.actuator(name)
            act.dyntype = mujoco.mjtDyn.mjDYN_FILTEREXACT
            act.dynprm[0] = changes.rotor_time_constant_s
            act.actearly = True
    if changes.mass_error or changes.inertia_error:
        body = spec.body(QUAD_BODY)
        body.mass = body.mass * (1.0 + changes.mass_error)
        body.inertia = np.asarray(body.inertia) * (1.0 + changes.inertia_error)
    for fixture in inert_fixtures() if fixtures is None else fixtures:
        fixture.assemble(spec)
    add_occluders(spec, occluders)
    return spec.compile()


def add_occluders(spec: mujoco.MjSpec, occluders: tuple[Occluder, ...]) -> None:
    """Each occluder a box geom of the world body, ``occluder_<i>`` in the order given, concrete grey, in the
    visual group the cameras draw (``VISUAL_GROUP``): it hides the car (and its marker) from the down camera when
    it is between them. It has ``contype = conaffinity = 0``: drawn only, nothing collides with it (the car drives
    through it; a quad whose path crosses it flies through it). Nothing is added (not even its material) without
    occluders, so the model compiles as before to the last bit."""
    if not occluders:
        return
    material = spec.add_material(name="occluder", rgba=[0.36, 0.36, 0.35, 1.0], specular=0.1, shininess=0.1)
    for i, occluder in enumerate(occluders):
        half_yaw = 0.5 * math.radians(occluder.yaw_deg)
        spec.worldbody.add_geom(
            name=f"occluder_{i}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.5 * s for s in occluder.size_m],
            pos=list(occluder.centre_m),
            quat=[math.cos(half_yaw), 0.0, 0.0, math.sin(half_yaw)],
            contype=0,
            conaffinity=0,
            group=VISUAL_GROUP,
            material=material.name,
        )


def read_airframe(model: mujoco.MjModel) -> Airframe:
    """The controller's view of the quadrotor, read from the compiled model by name."""
    body = model.body(QUAD_BODY)
    positions, yaw_coeffs, lows, highs = [], [], [], []
    for name in ROTOR_ACTUATORS:
        act = model.actuator(name)
        site = model.site(int(act.trnid[0]))
        if site.bodyid[0] != body.id:
            raise ValueError(f"actuator {name} is not on body {QUAD_BODY}")
        gear = act.gear
        if not np.allclose(gear[:3], [0.0, 0.0, 1.0]) or not np.allclose(site.quat, [1, 0, 0, 0]):
            raise ValueError(f"actuator {name}: expected unit thrust along an unrotated site z axis")
        positions.append(site.pos - body.ipos)
        yaw_coeffs.append(gear[5])
        lows.append(act.ctrlrange[0])
        highs.append(act.ctrlrange[1])
    return Airframe(
        mass_kg=float(model.body_subtreemass[body.id]),
        inertia_kgm2=np.array(body.inertia, dtype=float),
        rotor_positions_m=np.array(positions, dtype=float),
        rotor_yaw_coeffs_m=np.array(yaw_coeffs, dtype=float),
        thrust_min_n=np.array(lows, dtype=float),
        thrust_max_n=np.array(highs, dtype=float),
        gravity_mps2=float(-model.opt.gravity[2]),
        rotor_names=ROTOR_ACTUATORS,
        rotor_time_constant_s=_rotor_lag(model),
        rotor_thrust_coeff=_thrust_coeff(model),
    )


def _thrust_coeff(model: mujoco.MjModel) -> float | None:
    """k_f, the rotors' thrust per rotor speed squared, from the MJCF's ``rotor_thrust_coeff`` numeric (``None``:
    a model that states none)."""
    try:
        return float(model.numeric("rotor_thrust_coeff").data[0])
    except KeyError:
        return None


def _rotor_lag(model: mujoco.MjModel) -> float:
    """The rotors' thrust time constant from their actuator dynamics (``load_model``): 0 without dynamics."""
    taus = set()
    for name in ROTOR_ACTUATORS:
        act = model.actuator(name)
        if int(act.dyntype[0]) == int(mujoco.mjtDyn.mjDYN_NONE):
            taus.add(0.0)
        elif int(act.dyntype[0]) in (int(mujoco.mjtDyn.mjDYN_FILTER), int(mujoco.mjtDyn.mjDYN_FILTEREXACT)):
            taus.add(float(act.dynprm[0]))
        else:
            raise ValueError(f"actuator {name}: only first-order filter dynamics model a rotor lag")
    if len(taus) != 1:
        raise ValueError(f"the rotors lag differently ({sorted(taus)}); the controller models one time constant")
    return taus.pop()


class _Indexed:
    """``array[index]`` written through, where the indices are not a slice."""

    def __init__(self, array: np.ndarray, index: np.ndarray) -> None:
        self._array, self._index = array, index

    def __setitem__(self, key: slice, value: FloatArray) -> None:
        self._array[self._index[key]] = value


class World:
    """One MuJoCo model and data: the quadrotor (free body, four rotor motors), the car (joints x, y, yaw) and the
    fixtures fitted to it (``Fixture.attach``; ``None``: inert ones of each registered class, which find what the
    model holds of theirs)."""

    def __init__(self, model: mujoco.MjModel, fixtures: Sequence[Fixture] | None = None) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        qpos_adr, dof_adr = model.joint(QUAD_JOINT).qposadr[0], model.joint(QUAD_JOINT).dofadr[0]
        self._joint_qpos = self.data.qpos[qpos_adr : qpos_adr + 7]  # views into MuJoCo's arrays
        self._joint_qvel = self.data.qvel[dof_adr : dof_adr + 6]
        self._actuators = np.array([model.actuator(n).id for n in ROTOR_ACTUATORS])
        self._ctrl_low = model.actuator_ctrlrange[self._actuators, 0].copy()
        self._ctrl_high = model.actuator_ctrlrange[self._actuators, 1].copy()
        first = int(self._actuators[0])
        contiguous = np.array_equal(self._actuators, np.arange(first, first + len(self._actuators)))
        # a view of the rotors' controls when they are consecutive actuators (as in assets/quadrotor.xml)
        self._ctrl = self.data.ctrl[first : first + 4] if contiguous else _Indexed(self.data.ctrl, self._actuators)
        # the car's joints x, y, yaw: consecutive in qpos and qvel (views into MuJoCo's arrays)
        car_q = [model.joint(n).qposadr[0] for n in CAR_JOINTS]
        car_v = [model.joint(n).dofadr[0] for n in CAR_JOINTS]
        if car_q != list(range(car_q[0], car_q[0] + 3)) or car_v != list(range(car_v[0], car_v[0] + 3)):
            raise ValueError(f"the car's joints {CAR_JOINTS} must follow each other in the model")
        self._car_qpos = self.data.qpos[car_q[0] : car_q[0] + 3]
        self._car_qvel = self.data.qvel[car_v[0] : car_v[0] + 3]
        self._car_dofs = np.arange(car_v[0], car_v[0] + 3)
        self._car_height = 0.0
        self._camera = model.camera(CAMERA).id
        if int(model.cam_mode[self._camera]) != int(mujoco.mjtCamLight.mjCAMLIGHT_FIXED) or int(
            model.cam_bodyid[self._camera]
        ) != int(model.body(QUAD_BODY).id):
            raise ValueError(f"camera {CAMERA} must be fixed to body {QUAD_BODY}")
        # its mount in the quad's body frame, which is the free joint's frame (qpos: position, quaternion)
        self._camera_mount_pos = model.cam_pos[self._camera].copy()
        self._camera_mount_quat = model.cam_quat[self._camera].copy()
        self._quad_body = model.body(QUAD_BODY).id
        self._pad = model.geom(CAR_PAD).id
        self._feet = {model.geom(n).id for n in QUAD_GEAR}
        self._foot_radius = float(model.geom(QUAD_GEAR[0]).size[0])
        self._pad_half_height = float(model.geom(CAR_PAD).size[2])
        self._geom_body = model.geom_bodyid.copy()
        self._touch_adr = np.array([model.sensor(n).adr[0] for n in GEAR_TOUCH])
        self._instability = [self.data.warning[int(w)] for w in _INSTABILITY_WARNINGS]
        self.fixtures: tuple[Fixture, ...] = inert_fixtures() if fixtures is None else tuple(fixtures)
        for fixture in self.fixtures:
            fixture.attach(self)
        self.reset_to_keyframe("hover")
        full = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, self.data, full)  # the car's joints' block: constant (see set_car_acceleration)
        self._car_mass = full[np.ix_(self._car_dofs, self._car_dofs)].copy()

    def reset_to_keyframe(self, name: str) -> None:
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key(name).id)
        # rotors with a lag start spun up to the keyframe's thrust, not at rest
        for i in self._actuators:
            adr = self.model.actuator_actadr[i]
            if adr >= 0:
                self.data.act[adr] = self.data.ctrl[i]
        mujoco.mj_forward(self.model, self.data)

    def set_quad_pose(self, position_m: FloatArray, quat_wxyz: FloatArray) -> None:
        """Place the quad at rest at a pose (used at the start of a run)."""
        self._joint_qpos[FREE_POS] = position_m
        self._joint_qpos[FREE_QUAT] = quat_wxyz
        self._joint_qvel[:] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def set_rotor_thrusts(self, thrusts_n: FloatArray) -> FloatArray:
        """Apply rotor thrusts (N), clipped to each actuator's ctrlrange; returns what was applied.

        A non-finite thrust is never sent: it raises ``ValueError``.
        """
        thrusts = np.asarray(thrusts_n, dtype=float)
        if thrusts.shape != (4,) or not math.isfinite(float(thrusts.sum())):
            raise ValueError(f"rotor thrusts must be 4 finite numbers, got {thrusts!r}")
        applied = np.minimum(np.maximum(thrusts, self._ctrl_low), self._ctrl_high)
        self._ctrl[:] = applied
        return applied

    def set_car_pose(self, position_m: FloatArray | tuple[float, float, float], yaw_rad: float) -> None:
        """Place the car (its origin, heading in rad); its velocity is kept. The body drives on flat ground: the
        height of the unicycle truth (eq. 3 has no vertical dynamics; its process noise walks z by a millimetre
        a period, which would shake anything on the roof) is kept for ``car_pose`` only."""
        self._car_qpos[0] = position_m[0]
        self._car_qpos[1] = position_m[1]
        self._car_qpos[2] = yaw_rad
        self._car_height = float(position_m[2])

    def set_car_velocity(self, velocity_mps: FloatArray | tuple[float, float, float], yaw_rate_rps: float) -> None:
        """The car's horizontal world velocity (of (3,), z unused) and yaw rate, which MuJoCo integrates until
        they are set again."""
        self._car_qvel[0] = velocity_mps[0]
        self._car_qvel[1] = velocity_mps[1]
        self._car_qvel[2] = yaw_rate_rps

    def car_velocity(self) -> FloatArray:
        """The car body's joint velocities now: x, y (m/s, world) and yaw rate (rad/s)."""
        return self._car_qvel.copy()

    def set_car_acceleration(self, accel: FloatArray) -> None:
        """Accelerate the car's body by ``accel`` (x, y in m/s^2, yaw in rad/s^2) until changed: the generalized
        force on its joints that gives it that acceleration (its joints' mass matrix, constant: the yaw axis runs
        through its centre of mass), which MuJoCo integrates at each physics step."""
        self.data.qfrc_applied[self._car_dofs] = self._car_mass @ np.asarray(accel, dtype=float)

    def gear_touch(self) -> FloatArray:
        """The feet's contact switches: the normal force each foot's touch sensor reads (N, (4,))."""
        return self.data.sensordata[self._touch_adr].copy()

    def gear_above_pad(self) -> float:
        """The truth: how high the quad's lowest foot is above the landing pad's surface (m)."""
        data = self.data
        feet = min(float(data.geom_xpos[g, 2]) - self._foot_radius for g in self._feet)
        pad_top = float(data.geom_xpos[self._pad, 2]) + self._pad_half_height
        return feet - pad_top

    def contacts(self) -> tuple[int, bool]:
        """The truth about what the quad touches: how many of its feet are on the landing pad, and whether any
        part of it touches anything else (the floor, the car off the pad, the pad with anything but a foot)."""
        data = self.data
        feet_on_pad: set[int] = set()
        other = False
        for i in range(data.ncon):
            c = data.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            if self._geom_body[g1] != self._quad_body and self._geom_body[g2] != self._quad_body:
                continue
            quad_geom, thing = (g1, g2) if self._geom_body[g1] == self._quad_body else (g2, g1)
            if thing == self._pad and quad_geom in self._feet:
                feet_on_pad.add(quad_geom)
            else:
                other = True
        return len(feet_on_pad), other

    def rotor_thrusts(self) -> FloatArray:
        """The thrusts the rotors deliver now (N): the commands, or with a rotor lag the lagged values."""
        return self.data.actuator_force[self._actuators].copy()

    def apply_force(self, force_world_n: FloatArray) -> None:
        """A force (N) on the quad's centre of mass in the world frame, held until changed (drag, wind)."""
        self.data.xfrc_applied[self._quad_body, 0:3] = force_world_n

    def step(self, steps: int = 1) -> None:
        """``steps`` physics steps in one call into MuJoCo."""
        mujoco.mj_step(self.model, self.data, steps)

    def set_contacts(self, on: bool) -> None:
        """Turn MuJoCo's collision detection on or off (off while nothing can touch: a third of a step's cost)."""
        flags = self.model.opt.disableflags
        off = int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        self.model.opt.disableflags = (flags & ~off) if on else (flags | off)

    def unstable(self) -> bool:
        """True once MuJoCo has met a NaN, infinite or huge state and reset the simulation."""
        return any(w.number > 0 for w in self._instability)

    def quad_state(self) -> QuadTruth:
        qpos, qvel = self._joint_qpos, self._joint_qvel
        quat = qpos[FREE_QUAT].copy()
        return QuadTruth(
            position_m=qpos[FREE_POS].copy(),
            velocity_mps=qvel[FREE_LINVEL].copy(),
            quat_wxyz=quat,
            rpy_rad=quat_to_rpy(quat),
            body_rates_rps=qvel[FREE_ANGVEL].copy(),
        )

    def car_pose(self) -> tuple[FloatArray, float]:
        """The car's pose: its body's place and heading (rad, wrapped) from MuJoCo's joints, and the truth's
        height (see ``set_car_pose``): origin position (3,)."""
        q = self._car_qpos
        return np.array([q[0], q[1], self._car_height]), wrap_angle(float(q[2]))

    def camera_frame(self) -> tuple[FloatArray, FloatArray]:
        """The camera's world position (3,) and orientation (3, 3), camera to world (MuJoCo's camera frame:
        x right in the image, y up in the image, looking along -z), now: from the quad's pose in qpos and the
        camera's fixed mount on it, as MuJoCo's ``mj_camlight`` computes it. MuJoCo's own ``cam_xpos`` and
        ``cam_xmat`` come from the forward pass that ``mj_step`` runs before it integrates: after a step they
        are the pose one physics step before the quad's state (at 6 rad/s of yaw and 500 Hz, 12 mrad)."""
        qpos = self._joint_qpos
        body = qpos[FREE_QUAT].copy()
        mujoco.mju_normalize4(body)
        position = np.empty(3)
        mujoco.mju_rotVecQuat(position, self._camera_mount_pos, body)
        position += qpos[FREE_POS]
        quat = np.empty(4)
        mujoco.mju_mulQuat(quat, body, self._camera_mount_quat)
        rotation = np.empty(9)
        mujoco.mju_quat2Mat(rotation, quat)
        return position, rotation.reshape(3, 3)

    def sensed(self, t: float, quad: QuadTruth | None = None) -> SensedTruth:
        """What a sensor may look at now (time ``t``): the quad's state (``quad`` if already read now), the car
        body's pose, the down camera's pose."""
        quad = self.quad_state() if quad is None else quad
        return SensedTruth(t, quad, self.car_pose, self.camera_frame)
