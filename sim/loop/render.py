"""Offscreen pictures of a run with MuJoCo's renderer (``MUJOCO_GL=egl`` on a machine without a display)."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from quadtrack.geometry import FloatArray
from quadtrack.loop.closed_loop import Trace
from quadtrack.world.scene import CAMERA, SceneDescription, World, load_model


def render_frame(scene: SceneDescription, trace: Trace, step: int, size: tuple[int, int] = (540, 960)) -> FloatArray:
    """An RGB image (H, W, 3) of the world at ``step``: quad and car placed from the trace in a fresh copy of
    the scene, seen from behind and above the pair."""
    world = World(load_model(500, scene.scene_xml))
    model, data = world.model, world.data
    world.set_car_pose(trace.column("car_pos")[step], float(trace.column("car_yaw")[step]))
    world.set_quad_pose(trace.column("quad_pos")[step], trace.column("quad_quat")[step])
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.lookat[:] = 0.5 * (trace.column("quad_pos")[step] + trace.column("car_pos")[step])
    camera.distance = 2.6
    camera.azimuth = float(np.degrees(trace.column("car_yaw")[step])) + 150.0
    camera.elevation = -6.0
    height, width = size
    with mujoco.Renderer(model, height, width) as renderer:
        renderer.update_scene(data, camera)
        return np.asarray(renderer.render())


def save_png(image: FloatArray, path: Path) -> None:
    import matplotlib.image

    path.parent.mkdir(parents=True, exist_ok=True)
    matplotlib.image.imsave(path, image)


class DownCamera:
    """The quad's down camera as MuJoCo renders it, offscreen: ``grab()`` gives an RGB image (H, W, 3) of the
    world as it is now (for ``quadtrack run --camera-images``)."""

    def __init__(self, world: World, size: tuple[int, int] = (240, 320)) -> None:
        self._world = world
        self._renderer = mujoco.Renderer(world.model, size[0], size[1])

    def __call__(self) -> np.ndarray:
        self._renderer.update_scene(self._world.data, camera=CAMERA)
        return np.asarray(self._renderer.render())

    def close(self) -> None:
        self._renderer.close()
