import mujoco
import numpy as np
import pytest

from quadtrack.control.allocation import Allocator
from quadtrack.errors import ConfigError
from quadtrack.paths import ASSETS
from quadtrack.world.scene import ROTOR_ACTUATORS, World, describe, load_model, read_airframe
from quadtrack.world.timing import Rates
from tests.conftest import mujoco_warnings


@pytest.mark.parametrize("name", ["scene.xml", "quadrotor.xml", "car.xml"])
def test_models_load_and_step_without_warnings(name: str) -> None:
    model = mujoco.MjModel.from_xml_path(str(ASSETS / name))
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    lo, hi = model.actuator_ctrlrange.T
    for _ in range(int(1.0 / model.opt.timestep)):
        data.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(model, data)
    assert mujoco_warnings(data) == {}
    assert np.all(np.isfinite(data.qpos))


@pytest.mark.parametrize(("name", "body"), [("quadrotor.xml", "quad"), ("car.xml", "car")])
def test_each_model_alone_means_what_it_means_in_the_scene(name: str, body: str) -> None:
    """A file loaded on its own compiles to the same geoms, sites and inertia as inside scene.xml (angles in
    radians in both: the car's wheels are turned 90 deg, not 1.57 deg)."""
    alone = mujoco.MjModel.from_xml_path(str(ASSETS / name))
    scene = mujoco.MjModel.from_xml_path(str(ASSETS / "scene.xml"))
    a, s = alone.body(body).id, scene.body(body).id
    geoms = lambda m, b: [m.geom(g) for g in range(m.ngeom) if m.geom_bodyid[g] == b]  # noqa: E731
    ga, gs = geoms(alone, a), geoms(scene, s)
    assert [g.name for g in ga] == [g.name for g in gs] and ga
    for x, y in zip(ga, gs, strict=True):
        np.testing.assert_allclose(x.quat, y.quat, atol=1e-12, err_msg=x.name)
        np.testing.assert_allclose(x.pos, y.pos, atol=1e-12, err_msg=x.name)
        np.testing.assert_allclose(x.size, y.size, atol=1e-12, err_msg=x.name)
    np.testing.assert_allclose(alone.body(body).inertia, scene.body(body).inertia)
    if body == "car":
        wheel = alone.geom("car_wheel_fl")
        axis = np.zeros(9)
        mujoco.mju_quat2Mat(axis, wheel.quat)
        np.testing.assert_allclose(abs(axis.reshape(3, 3)[1, 2]), 1.0, atol=1e-4)  # cylinder axis along y


def test_scene_description_reads_the_roof_and_rotors_by_name(world: World) -> None:
    scene = describe(world.model)
    assert scene.car_roof_m == pytest.approx(0.25)
    assert scene.rotor_names == ROTOR_ACTUATORS
    np.testing.assert_allclose(scene.thrust_max_n, 6.0)
    assert {s.name for s in scene.car_shapes} >= {"car_chassis", "car_cabin"}
    # the roof is the top of the cabin, the car's highest visual geom
    cabin = next(s for s in scene.car_shapes if s.name == "car_cabin")
    assert cabin.pos[2] + cabin.size[2] == pytest.approx(scene.car_roof_m)


def test_timestep_follows_physics_rate() -> None:
    assert load_model(1000).opt.timestep == pytest.approx(1e-3)
    assert load_model(250).opt.timestep == pytest.approx(4e-3)


def test_hover_keyframe_holds_still_for_two_seconds(world: World) -> None:
    start = world.quad_state().position_m
    for _ in range(1000):
        world.step()
    state = world.quad_state()
    assert np.linalg.norm(state.position_m - start) < 1e-3
    assert mujoco_warnings(world.data) == {}


def test_airframe_is_read_from_mjcf(world: World) -> None:
    af = read_airframe(world.model)
    assert af.mass_kg == pytest.approx(1.2)
    assert af.rotor_names == ROTOR_ACTUATORS
    assert 1.9 < af.thrust_to_weight < 2.2
    np.testing.assert_allclose(world.model.key("hover").ctrl, af.weight_n / 4, rtol=1e-12)
    # alternating yaw signs that cancel at equal thrust
    assert np.sum(af.rotor_yaw_coeffs_m) == pytest.approx(0.0)
    assert np.all(af.rotor_yaw_coeffs_m[[0, 2]] < 0) and np.all(af.rotor_yaw_coeffs_m[[1, 3]] > 0)


@pytest.mark.parametrize("rotor", range(4))
def test_one_rotor_unit_thrust_gives_geometric_wrench(world: World, rotor: int) -> None:
    """Apply 1 N on one rotor with the quad at identity: MuJoCo's generalized force equals geometry."""
    world.set_quad_pose(np.array([0.0, 0.0, 1.0]), np.array([1.0, 0, 0, 0]))
    ctrl = np.zeros(4)
    ctrl[rotor] = 1.0
    world.set_rotor_thrusts(ctrl)
    mujoco.mj_forward(world.model, world.data)
    dof = world.model.joint("quad_root").dofadr[0]
    generalized = world.data.qfrc_actuator[dof : dof + 6]
    af = read_airframe(world.model)
    x, y, _ = af.rotor_positions_m[rotor]
    k = af.rotor_yaw_coeffs_m[rotor]
    np.testing.assert_allclose(generalized[:3], [0.0, 0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(generalized[3:], [y, -x, k], atol=1e-12)
    np.testing.assert_allclose(Allocator(af).thrusts_to_wrench(ctrl), [1.0, y, -x, k], atol=1e-12)


def test_thrusts_are_clipped_and_nan_refused(world: World) -> None:
    applied = world.set_rotor_thrusts(np.array([-1.0, 3.0, 100.0, 2.0]))
    np.testing.assert_allclose(applied, [0.0, 3.0, 6.0, 2.0])
    with pytest.raises(ValueError):
        world.set_rotor_thrusts(np.array([1.0, np.nan, 1.0, 1.0]))
    np.testing.assert_allclose(world.data.ctrl, [0.0, 3.0, 6.0, 2.0])


def test_quad_state_reads_pose_and_rates(world: World) -> None:
    from quadtrack.geometry import rpy_to_quat

    world.set_quad_pose(np.array([1.0, 2.0, 3.0]), rpy_to_quat(0.1, -0.2, 2.5))
    state = world.quad_state()
    np.testing.assert_allclose(state.position_m, [1, 2, 3])
    np.testing.assert_allclose(state.rpy_rad, [0.1, -0.2, 2.5], atol=1e-12)
    np.testing.assert_allclose(state.body_rates_rps, 0.0)


def test_car_pose_is_read_from_mujoco(world: World) -> None:
    world.set_car_pose(np.array([3.0, -1.0, 0.0]), 3.0)
    position, yaw = world.car_pose()
    np.testing.assert_allclose(position, [3, -1, 0])
    assert yaw == pytest.approx(3.0)


def test_rates_must_divide_exactly() -> None:
    assert Rates(500, 50, 10).physics_per_control == 10
    with pytest.raises(ConfigError, match="physics"):
        Rates(500, 60, 10)
    with pytest.raises(ConfigError, match="control"):
        Rates(500, 50, 20)
    with pytest.raises(ConfigError):
        Rates(0, 50, 10)
