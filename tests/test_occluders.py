"""Scripted occlusions (``world.occluders``): boxes of the world that hide the car from the rendered down camera,
drawn only (nothing collides with them). A bridge over the car's path: the marker is found with the car in the
open and not under the deck; without occluders the model is the scene's as before."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from quadtrack.components.payload import remove_gripper
from quadtrack.errors import ConfigError
from quadtrack.loop.build import build
from quadtrack.paths import SCENARIOS, SCENE_XML
from quadtrack.scenario import load_scenario
from quadtrack.world.scene import VISUAL_GROUP, World, load_model

PAPER = Path(__file__).resolve().parents[1] / "scenarios" / "paper" / "straight_1.25.yaml"
# a deck 1 m long (along the road, world x), 3 m wide, 10 cm thick, 0.70-0.80 m up: between the car's roof
# (0.25 m) and the down camera of a quad 1.3 m up (1.25 m), 3 m down the paper car's road
BRIDGE = "world.occluders=[{centre_m: [3.0, 0.0, 0.75], size_m: [1.0, 3.0, 0.1]}]"
QUAD_HEIGHT_M = 1.3  # the paper's: 1 m above the car's origin (plus the few cm of the start)


def _geoms(model: mujoco.MjModel, prefix: str) -> list[str]:
    return [model.geom(g).name for g in range(model.ngeom) if model.geom(g).name.startswith(prefix)]


def test_a_bridge_is_a_drawn_box_of_the_world_that_nothing_touches() -> None:
    scenario = load_scenario(PAPER, [BRIDGE.replace("}]", ", yaw_deg: 90}]")])
    (bridge,) = scenario.world.occluders
    assert bridge.size_m == (1.0, 3.0, 0.1) and bridge.yaw_deg == 90.0
    model = load_model(500, occluders=scenario.world.occluders)
    geom = model.geom("occluder_0")
    assert int(geom.bodyid[0]) == 0 and int(geom.type[0]) == mujoco.mjtGeom.mjGEOM_BOX
    assert np.allclose(geom.size, [0.5, 1.5, 0.05]) and np.allclose(geom.pos, [3.0, 0.0, 0.75])
    assert np.allclose(geom.quat, [math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5)])
    assert (int(geom.contype[0]), int(geom.conaffinity[0]), int(geom.group[0])) == (0, 0, VISUAL_GROUP)
    assert np.allclose(model.mat_rgba[int(geom.matid[0])][:3], 0.36, atol=0.01)  # concrete grey (lit, ~150 of 255)
    # the quad inside the deck and the car under it: no contact with it
    world = World(model)
    world.set_car_pose((3.0, 0.0, 0.0), 0.0)
    world.set_quad_pose(np.array([3.0, 0.0, 0.75]), np.array([1.0, 0.0, 0.0, 0.0]))
    mujoco.mj_step(world.model, world.data)
    contacts = world.data.contact[: world.data.ncon]
    assert not any(geom.id in (int(c.geom1), int(c.geom2)) for c in contacts)


def test_without_occluders_the_model_is_the_scenes() -> None:
    """Bit for bit the scene as compiled without the occluders' step (the timestep set, the gripper out)."""
    spec = mujoco.MjSpec.from_file(str(SCENE_XML))
    spec.option.timestep = 1.0 / 500
    remove_gripper(spec)
    before, after = spec.compile(), load_model(500, occluders=load_scenario(PAPER).world.occluders)
    assert not _geoms(after, "occluder") and after.ngeom == before.ngeom and after.nmat == before.nmat
    saved = []
    for model in (before, after):
        buffer = np.zeros(mujoco.mj_sizeModel(model), np.uint8)
        mujoco.mj_saveModel(model, None, buffer)
        saved.append(buffer)
    assert np.array_equal(*saved)


@pytest.mark.slow
def test_the_rendered_camera_loses_the_marker_under_the_bridge() -> None:
    pytest.importorskip("cv2")
    from quadtrack.components.rendered import RenderedCamera
    from quadtrack.loop.build import build

    def seen(camera: RenderedCamera, world: World, x_m: float) -> bool:
        """The quad right above the car at ``x_m`` on the road: does a frame find the marker?"""
        world.set_car_pose((x_m, 0.0, 0.0), 0.0)
        world.set_quad_pose(np.array([x_m, 0.0, QUAD_HEIGHT_M]), np.array([1.0, 0.0, 0.0, 0.0]))
        camera.sample(world.sensed(camera.next_sample_s))
        return camera.read(math.inf) is not None

    parts = build(load_scenario(PAPER, ["camera.kind=rendered", BRIDGE]))  # the factory passes the occluders on
    world, camera = parts.plant.world, parts.plant.camera
    assert isinstance(camera, RenderedCamera) and _geoms(world.model, "occluder") == ["occluder_0"]
    open_road = World(load_model(500))
    plain = RenderedCamera(
        camera.config, load_scenario(PAPER).rates_hz.to_config(), np.random.default_rng(0), open_road
    )
    try:
        assert seen(camera, world, 0.0) and seen(camera, world, 5.0)  # in the open, before and after the bridge
        assert not seen(camera, world, 3.0)  # under the deck
        picture = camera.last_picture()
        assert picture is not None and picture.corners is None
        centre = picture.image[picture.image.shape[0] // 2, picture.image.shape[1] // 2].astype(float)
        assert np.ptp(centre) < 12 and 120 < centre.mean() < 190  # the deck's grey fills the view (155)
        assert seen(plain, open_road, 3.0)  # the same place without the bridge: found
        assert camera.stats.out_of_view == 1
    finally:
        plain.close()
        camera.close()


def test_a_bad_occluder_is_one_line_naming_its_key() -> None:
    for bad, says in (
        ("world.occluders=[{centre_m: [3.0, 0.0, 0.75], size_m: [1.0, -3.0, 0.1]}]", "greater than 0"),
        ("world.occluders=[{centre_m: [3.0, 0.0, 0.75]}]", "missing"),
        ("world.occluders=[{centre_m: [3.0, 0.0, 0.75], size_m: [1.0, 3.0, 0.1], pitch_deg: 5}]", "pitch_deg"),
    ):
        with pytest.raises(ConfigError) as err:
            load_scenario(PAPER, [bad])
        message = str(err.value).strip()
        assert err.value.field is not None and err.value.field.startswith("world.occluders.0")
        assert "world.occluders" in message and says in message and "\n" not in message


@pytest.mark.slow
def test_the_recording_draws_the_occluders(tmp_path: Path, monkeypatch) -> None:
    """A bridge is in the recording's 3D scene (``world/scene``) where it is in MuJoCo's, drawn as a box of its
    size; a scene without one draws nothing there."""
    import rerun as rr

    from quadtrack.loop.recording import RerunRecorder

    logged: list[tuple[str, object]] = []
    log = rr.RecordingStream.log

    def spy(self, path, *entities, **kwargs):  # type: ignore[no-untyped-def]
        logged.extend((path, e) for e in entities)
        return log(self, path, *entities, **kwargs)

    monkeypatch.setattr(rr.RecordingStream, "log", spy)
    for name, expected in (("bridge.yaml", 1), ("straight_1.25.yaml", 0)):
        logged.clear()
        scenario = load_scenario(SCENARIOS / "vision" / name, ["duration_s=0.1", "camera.kind=shim"])
        build(scenario).run(RerunRecorder(tmp_path / f"{name}.rrd", name))
        boxes = [e for path, e in logged if path.startswith("world/scene/geoms/")]
        assert len(boxes) == expected
        if expected:
            box = boxes[0]
            assert isinstance(box, rr.Boxes3D)
            arrays = {c.component_descriptor().component: c.as_arrow_array() for c in box.as_component_batches()}
            half = next(v for k, v in arrays.items() if "half_sizes" in str(k)).to_pylist()[0]
            centre = next(v for k, v in arrays.items() if "centers" in str(k)).to_pylist()[0]
            np.testing.assert_allclose(half, [1.5, 2.0, 0.05], rtol=1e-6)
            np.testing.assert_allclose(centre, [11.5, 0.0, 0.75], rtol=1e-6)
