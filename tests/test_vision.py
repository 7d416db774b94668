"""The rendered camera (``camera.kind: rendered``, quadtrack.components.rendered): the marker on the roof is OpenCV's, a
rendered frame at a known pose gives the car's true relative pose, a car out of view gives no frame, and a paper
run flown on rendered frames tracks. Renders are few: a 640x480 frame costs ~40 ms here."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

cv2 = pytest.importorskip("cv2")

from quadtrack.components import rendered as vision  # noqa: E402
from quadtrack.errors import ConfigError  # noqa: E402
from quadtrack.geometry import rpy_to_quat, wrap_angle  # noqa: E402
from quadtrack.loop.build import build  # noqa: E402
from quadtrack.loop.metrics import scenario_metrics  # noqa: E402
from quadtrack.scenario import load_scenario  # noqa: E402
from quadtrack.world.scene import World, load_model  # noqa: E402

PAPER = Path(__file__).resolve().parents[1] / "scenarios" / "paper" / "straight_1.25.yaml"


@pytest.fixture(scope="module")
def rendered() -> tuple[World, vision.RenderedCamera]:
    world = World(load_model(500))
    scenario = load_scenario(PAPER, ["camera.kind=rendered"])
    camera = vision.RenderedCamera(scenario.camera, scenario.rates_hz.to_config(), np.random.default_rng(0), world)
    return world, camera


def frame_at(world: World, camera: vision.RenderedCamera, quad: tuple[float, ...], car: tuple[float, ...]):
    """Place the quad (x, y, z, roll, pitch, yaw) and the car (x, y, yaw), take a frame: the measurement (or
    None) and the truth it should show (the car in the camera's frame, its heading relative to the quad's)."""
    x, y, z, roll, pitch, yaw = quad
    world.set_car_pose((car[0], car[1], 0.0), car[2])
    world.set_quad_pose(np.array([x, y, z]), rpy_to_quat(roll, pitch, yaw))
    sensed = world.sensed(camera.next_sample_s)
    camera.sample(sensed)
    truth = sensed.camera_rotation.T @ (sensed.car_position - sensed.camera_position)
    return camera.read(math.inf), truth, wrap_angle(sensed.car_yaw - float(sensed.quad.rpy_rad[2]))


def test_the_roof_texture_is_the_dictionarys_marker() -> None:
    model = load_model(500)
    mount = vision.install_marker(model)
    tex = model.texture(vision.MARKER_TEXTURE).id
    h, w, c = int(model.tex_height[tex]), int(model.tex_width[tex]), int(model.tex_nchannel[tex])
    start = int(model.tex_adr[tex])
    texture = np.asarray(model.tex_data[start : start + h * w * c]).reshape(h, w, c)[:, :, 0]
    # decoded back by OpenCV's detector: id 0 of AprilTag 36h11, and bit for bit the dictionary's own picture
    detector = cv2.aruco.ArucoDetector(vision.dictionary())
    _, ids, _ = detector.detectMarkers(np.pad(texture, 20, constant_values=255))
    assert ids is not None and ids.ravel().tolist() == [vision.MARKER_ID]
    cell = w // 10
    inner = texture[cell : w - cell, cell : w - cell]
    assert np.array_equal(inner, cv2.aruco.generateImageMarker(vision.dictionary(), vision.MARKER_ID, 8 * cell))
    # the black square is 8 of the geom's 10 cells; its surface is the geom's top
    assert mount.side_m == pytest.approx(0.24) and mount.height_m == pytest.approx(0.251)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("quad", "car"),
    [
        ((0.0, 0.0, 1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),  # straight above, headings aligned with the pixels
        ((0.3, -0.2, 1.3, 0.08, -0.05, 0.5), (0.1, 0.2, 2.0)),  # tilted, off centre, turned
    ],
)
def test_a_rendered_frame_shows_the_true_relative_pose(rendered, quad, car) -> None:
    world, camera = rendered
    m, truth, heading = frame_at(world, camera, quad, car)
    assert m is not None
    assert np.linalg.norm(m.z[0:3] - truth) < 0.01  # m
    assert abs(wrap_angle(float(m.z[3]) - heading)) < 0.005  # rad
    assert camera.picture is not None and camera.picture.corners is not None


def test_a_car_out_of_view_gives_no_frame(rendered) -> None:
    world, camera = rendered
    missed = camera.stats.out_of_view
    m, _, _ = frame_at(world, camera, (0.0, 0.0, 1.0, 0.0, 0.0, 0.0), (3.0, 0.0, 0.0))
    assert m is None and camera.stats.out_of_view == missed + 1
    assert camera.picture is not None and camera.picture.corners is None


def test_a_rendered_camera_is_a_body_camera_and_needs_no_shim_options() -> None:
    assert load_scenario(PAPER, ["camera.kind=rendered"]).camera.frame == "body"
    with pytest.raises(ConfigError, match="frame"):
        load_scenario(PAPER, ["camera.kind=rendered", "camera.frame=world"])
    with pytest.raises(ConfigError, match="fov_half_angle_deg"):
        load_scenario(PAPER, ["camera.kind=rendered", "camera.fov_half_angle_deg=40"])


def test_without_opencv_a_rendered_camera_is_refused_in_one_line(monkeypatch) -> None:
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "cv2" else real(name, *a))
    with pytest.raises(ConfigError, match=r"\[vision\]") as err:
        load_scenario(PAPER, ["camera.kind=rendered"])
    assert "camera.kind" in str(err.value) and "\n" not in str(err.value).strip()


@pytest.mark.slow
def test_a_paper_run_on_rendered_frames_tracks() -> None:
    """The paper's 1.25 m/s run, 12 s, on rendered frames and on the shim's (measured here: steady RMSE 1.2 cm
    rendered, 1.2 cm shim; 111 of the shim's 120 frames, the first second's lost while the quad pitches the car
    out of view)."""
    runs = {}
    for kind in ("shim", "rendered"):
        scenario = load_scenario(PAPER, [f"camera.kind={kind}", "duration_s=12"])
        parts = build(scenario)
        trace, outcome = parts.run()
        runs[kind] = scenario_metrics(scenario, trace, outcome, scenario.label, scenario.seed).to_dict()
    shim, seen = runs["shim"], runs["rendered"]
    assert seen["status"] == "ok"
    assert seen["tracking"]["pos_rmse_steady_m"] < 0.03
    assert seen["tracking"]["pos_rmse_steady_m"] < 2.0 * shim["tracking"]["pos_rmse_steady_m"] + 0.005
    assert seen["camera"]["measurements"] >= 0.9 * shim["camera"]["measurements"]


@pytest.mark.slow
def test_the_recording_shows_the_marker_found(tmp_path: Path, monkeypatch) -> None:
    import rerun as rr

    from quadtrack.loop.recording import RerunRecorder

    logged: list[tuple[str, str]] = []
    log = rr.RecordingStream.log

    def spy(self, path, *entities, **kwargs):
        logged.extend((path, type(e).__name__) for e in entities)
        return log(self, path, *entities, **kwargs)

    monkeypatch.setattr(rr.RecordingStream, "log", spy)
    scenario = load_scenario(PAPER, ["camera.kind=rendered", "duration_s=1.5"])
    parts = build(scenario)
    camera = parts.plant.camera
    assert isinstance(camera, vision.RenderedCamera)
    path = tmp_path / "seen.rrd"
    parts.run(RerunRecorder(path, "seen", image_source=camera.last_picture))
    assert path.stat().st_size > 0
    kinds = set(logged)
    assert ("world/quad/camera", "EncodedImage") in kinds  # the picture, JPEG-compressed
    assert ("world/quad/camera/marker/outline", "LineStrips2D") in kinds
    assert ("world/quad/camera/marker/corners", "Points2D") in kinds
