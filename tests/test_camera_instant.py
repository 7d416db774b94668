"""A body-frame camera frame is taken from the camera's pose at its capture instant, not a physics step earlier."""

from __future__ import annotations

import numpy as np

from quadtrack.geometry import quat_to_matrix, rpy_to_quat
from quadtrack.loop.build import build
from quadtrack.paths import SCENARIOS
from quadtrack.scenario import load_scenario

PAPER = SCENARIOS / "paper" / "straight_1.25.yaml"


def test_a_fast_yawing_quads_frames_use_the_camera_pose_of_its_state_at_capture() -> None:
    """A quad spinning at 6 rad/s and flying at 2 m/s, the car a metre to its side: each frame, mapped back to
    the world with the camera pose computed from the quad's true state at the capture instant (its qpos and the
    camera's mount in the body frame), lands on the car to under 1 mm. MuJoCo's ``cam_xpos/cam_xmat`` after
    ``mj_step`` are one physics step old (2 ms: 12 mrad of yaw and 4 mm of flight, about 15 mm at the car)."""
    overrides = [
        "camera.frame=body",
        "camera.noise=1e-12",
        "camera.range_noise=[0,0,0]",
        "rates_hz.camera=50",
        "duration_s=1",
    ]
    parts = build(load_scenario(PAPER, overrides))
    plant, world = parts.plant, parts.plant.world
    scene = plant.scene
    world.set_quad_pose(np.array([-1.0, 0.5, 1.5]), rpy_to_quat(0.05, -0.08, 0.3))
    world._joint_qvel[0:3] = [2.0, -1.0, 0.0]
    world._joint_qvel[3:6] = [0.4, -0.3, 6.0]  # body rates: a fast yaw
    hover = world.model.key("hover").ctrl.copy()
    errors = []
    for _ in range(10):
        frame = plant.observe().frame  # captured now, delivered at once
        assert frame is not None and frame.frame == "body" and frame.t_capture == plant.time
        quad = world.quad_state()  # the quad's state at the capture instant
        body = quat_to_matrix(quad.quat_wxyz)
        camera_position = quad.position_m + body @ scene.camera_position_body_m
        camera_rotation = body @ scene.camera_rotation_body
        car, _ = world.car_pose()
        errors.append(float(np.linalg.norm(camera_position + camera_rotation @ frame.z[0:3] - car)))
        plant.actuate(hover)
        plant.advance()
    assert max(errors[1:]) < 1e-3, errors  # frame 0 follows set_quad_pose's mj_forward: fresh either way
    position, rotation = world.camera_frame()
    quad = world.quad_state()
    body = quat_to_matrix(quad.quat_wxyz)
    np.testing.assert_allclose(position, quad.position_m + body @ scene.camera_position_body_m, atol=1e-9)
    np.testing.assert_allclose(rotation, body @ scene.camera_rotation_body, atol=1e-9)
