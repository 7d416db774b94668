"""A rendered camera's pictures in the recording (quadtrack.loop.recording, via ``quadtrack run``): each picture once,
with the marker found, its pose's axes projected with the camera's intrinsics, and the car the autopilot predicted
projected with the camera's pose; the stored layout shows them in a 2D view."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import RrdReader

cv2 = pytest.importorskip("cv2")  # the [vision] extra

from quadtrack.components.rendered import CameraPicture, intrinsics  # noqa: E402
from quadtrack.geometry import quat_to_matrix  # noqa: E402
from quadtrack.loop.build import build  # noqa: E402
from quadtrack.loop.closed_loop import Outcome, Trace  # noqa: E402
from quadtrack.loop.recording import AXIS_COLORS, CAMERA_VIEW, RerunRecorder  # noqa: E402
from quadtrack.scenario import load_scenario  # noqa: E402
from quadtrack.tools import cli  # noqa: E402

PAPER = Path(__file__).resolve().parents[1] / "scenarios" / "paper" / "straight_1.25.yaml"
CAMERA = "/world/quad/camera"


def _centre(corners: np.ndarray) -> np.ndarray:
    """Where a pictured square's diagonals cross: its centre's projection (perspective keeps lines)."""
    a, c = corners[0], corners[2]
    b, d = corners[1], corners[3]
    s, _ = np.linalg.solve(np.column_stack([c - a, b - d]), b - a)
    return a + s * (c - a)


def _rgba(packed: int) -> list[int]:
    return [(packed >> s) & 0xFF for s in (24, 16, 8, 0)]


@pytest.fixture(scope="module")
def rendered_rrd(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``quadtrack run`` of the paper's straight run with the rendered camera for 5 s (no --camera-images: a
    rendered camera records its own pictures)."""
    rrd = tmp_path_factory.mktemp("vision") / "vision.rrd"
    args = ["run", str(PAPER), "--set", "camera.kind=rendered", "--set", "duration_s=5", "--rrd", str(rrd)]
    assert cli.main([*args, "--quiet"]) == 0
    return rrd


def _static_pinhole(rrd: Path) -> dict[str, list]:
    for chunk in RrdReader(rrd).store().stream().to_chunks():
        batch = chunk.to_record_batch()
        if chunk.is_static and chunk.entity_path == CAMERA and "Pinhole:image_from_camera" in batch.schema.names:
            return {n: batch.column(n).to_pylist()[0] for n in batch.schema.names if n.startswith("Pinhole:")}
    raise AssertionError("no pinhole")


def _per_time(rrd: Path) -> dict[str, dict[float, dict[str, list]]]:
    """For each camera entity: its rows by sim_time (s), each component's value (a row's list)."""
    out: dict[str, dict[float, dict[str, list]]] = {}
    for chunk in RrdReader(rrd).store().stream().to_chunks():
        if chunk.is_static or not chunk.entity_path.startswith(CAMERA):
            continue
        batch = chunk.to_record_batch()
        times = [t.total_seconds() for t in batch.column("sim_time").to_pylist()]
        names = [n for n in batch.schema.names if ":" in n]
        columns = {n: batch.column(n).to_pylist() for n in names}
        rows = out.setdefault(chunk.entity_path, {})
        for i, t in enumerate(times):
            assert round(t, 6) not in rows, f"{chunk.entity_path} logged twice at t = {t}"
            rows[round(t, 6)] = {n: columns[n][i] for n in names}
    return out


@pytest.mark.slow
def test_a_rendered_run_records_each_picture_with_the_marker_its_axes_and_the_predicted_car(rendered_rrd) -> None:
    logged = _per_time(rendered_rrd)
    pictures = logged[CAMERA]
    assert len(pictures) >= 25  # 10 Hz for 5 s, less the frames the marker was out of the picture
    assert all("EncodedImage:blob" in row for row in pictures.values())
    corners = {t: np.array(r["Points2D:positions"]) for t, r in logged[f"{CAMERA}/marker/corners"].items()}
    axes = {t: r for t, r in logged[f"{CAMERA}/pose_axes"].items() if "LineStrips2D:strips" in r}
    cars = {t: r for t, r in logged[f"{CAMERA}/predicted_car"].items() if "Points2D:positions" in r}
    paths = {t: r for t, r in logged[f"{CAMERA}/predicted_car/path"].items() if "LineStrips2D:strips" in r}
    assert set(corners) <= set(pictures) and set(axes) == set(corners)  # a pose with every marker found
    pinhole = _static_pinhole(rendered_rrd)  # the camera's own: 640 x 480, a 90 degree vertical field of view
    np.testing.assert_allclose(np.reshape(pinhole["Pinhole:image_from_camera"], (3, 3)).T, intrinsics(90.0, 640, 480))
    assert pinhole["Pinhole:resolution"] == [[640.0, 480.0]]
    assert set(cars) == set(paths) and len(cars) >= 0.8 * len(pictures)
    for t, row in axes.items():
        strips = np.array(row["LineStrips2D:strips"])
        assert strips.shape == (3, 2, 2)  # x, y, z: from the marker's centre to each tip
        assert [_rgba(c)[:3] for c in row["LineStrips2D:colors"]] == AXIS_COLORS.tolist()
        np.testing.assert_allclose(strips[:, 0], np.repeat(strips[:1, 0], 3, axis=0))
        # the marker's centre projected with K is where its corners' diagonals cross
        assert np.linalg.norm(strips[0, 0] - _centre(corners[t])) < 1.0, t
        side = np.mean(np.linalg.norm(corners[t] - np.roll(corners[t], -1, axis=0), axis=1))
        for tip in strips[:2, 1]:  # x and y lie in the marker's plane: half a side long in the picture
            assert 0.35 * side < np.linalg.norm(tip - strips[0, 0]) < 0.65 * side, t
        c = corners[t]  # cv2's order: the marker's top left, top right, bottom right, bottom left
        assert np.linalg.norm(strips[0, 1] - (c[1] + c[2]) / 2) < 0.15 * side, t  # x: to the right side's middle
        assert np.linalg.norm(strips[1, 1] - (c[0] + c[1]) / 2) < 0.15 * side, t  # y: to the top side's middle
    near = []
    for t, row in cars.items():
        point = np.array(row["Points2D:positions"])
        path = np.array(paths[t]["LineStrips2D:strips"])
        assert point.shape == (1, 2) and path.ndim == 3 and path.shape[0] == 1 and path.shape[2] == 2
        np.testing.assert_allclose(path[0, 0], point[0])  # the path starts at the first predicted point
        if t in corners:
            near.append(float(np.linalg.norm(point[0] - _centre(corners[t]))))
    assert len(near) >= 20
    assert np.mean(np.array(near) < 40.0) >= 0.8, near  # the prediction for now falls on the marker seen
    assert np.median(near) < 10.0, near


@pytest.mark.slow
def test_a_rendered_runs_layout_shows_the_camera_in_2d(rendered_rrd) -> None:
    reader = RrdReader(rendered_rrd)
    views = []
    for chunk in reader.store(store=reader.blueprints()[0]).stream().to_chunks():
        batch = chunk.to_record_batch()
        if "ViewBlueprint:space_origin" in batch.schema.names:
            views.append(
                tuple(
                    batch.column(n).to_pylist()[0][0]
                    for n in (
                        "ViewBlueprint:class_identifier",
                        "ViewBlueprint:space_origin",
                        "ViewBlueprint:display_name",
                    )
                )
            )
    assert ("2D", CAMERA, CAMERA_VIEW) in views


def _rotation(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    return quat_to_matrix(q / np.linalg.norm(q))


def test_the_overlays_are_the_projections_of_the_pose_and_the_prediction(tmp_path: Path) -> None:
    """With poses far from the symmetric ones of level flight: the pose's axes are cv2.projectPoints' of the
    marker's origin and axis tips, the predicted car is the world path seen through the camera's true pose (the
    points behind it left out), the pinhole is the picture's, and a picture seen again is not logged again."""
    rng = np.random.default_rng(3)
    K = np.array([[300.0, 0.0, 330.0], [0.0, 310.0, 250.0], [0.0, 0.0, 1.0]])
    marker_rotation = cv2.Rodrigues(np.array([0.5, -0.3, 2.0]))[0]
    marker_translation = np.array([0.1, -0.05, 0.8])
    camera_rotation, camera_position = _rotation(rng), np.array([1.0, -2.0, 1.5])
    P = 6
    in_mujoco = np.column_stack([rng.uniform(-0.4, 0.4, (P, 2)), -rng.uniform(0.5, 2.0, P)])  # in front: -z
    in_mujoco[3, 2] = 0.7  # behind the camera
    path = camera_position + in_mujoco @ camera_rotation.T
    cv = in_mujoco * np.array([1.0, -1.0, -1.0])
    expected = (cv @ K.T)[:, :2] / cv[:, 2:3]
    expected = expected[[0, 1, 2, 4, 5]]
    corners = np.array([[300.0, 200.0], [360.0, 200.0], [360.0, 260.0], [300.0, 260.0]])

    def picture(t: float) -> CameraPicture:
        image = np.zeros((500, 660, 3), np.uint8)
        return CameraPicture(
            image, corners, 0, t, marker_rotation, marker_translation, K, 0.2, camera_position, camera_rotation
        )

    shown: list[CameraPicture] = [picture(0.1)]
    scene = build(load_scenario(PAPER, ["duration_s=1"])).plant.scene
    trace = Trace(horizon=P, capacity=10, dt=0.02)
    recorder = RerunRecorder(tmp_path / "overlays.rrd", "overlays", image_source=lambda: shown[0])
    recorder.begin(trace, scene, 0.2)
    recorder.image(0.1)  # no step logged yet: no prediction
    trace.pred_car_block[0], trace.steps = path, 1
    recorder.image(0.12)  # the same picture again: nothing logged
    shown[0] = picture(0.14)
    recorder.image(0.14)
    trace.steps = trace.capacity
    trace.column("t")[:] = trace.dt * np.arange(trace.capacity)
    recorder.end(trace, Outcome("ok", None, 0.2, 0.0, {}, 0, 0, 0, 0, 0))
    logged = _per_time(tmp_path / "overlays.rrd")
    assert sorted(logged[CAMERA]) == [0.1, 0.14]
    pinhole = _static_pinhole(tmp_path / "overlays.rrd")
    np.testing.assert_allclose(np.reshape(pinhole["Pinhole:image_from_camera"], (3, 3)).T, K)
    assert pinhole["Pinhole:resolution"] == [[660.0, 500.0]]
    tips = np.vstack([np.zeros(3), 0.1 * np.eye(3)])
    oracle, _ = cv2.projectPoints(tips, cv2.Rodrigues(marker_rotation)[0], marker_translation, K, np.zeros(5))
    oracle = oracle.reshape(4, 2)
    for t in (0.1, 0.14):
        strips = np.array(logged[f"{CAMERA}/pose_axes"][t]["LineStrips2D:strips"])
        np.testing.assert_allclose(strips[:, 0], np.repeat(oracle[:1], 3, axis=0), atol=1e-3)
        np.testing.assert_allclose(strips[:, 1], oracle[1:], atol=1e-3)
    assert "Clear:is_recursive" in logged[f"{CAMERA}/predicted_car"][0.1]
    np.testing.assert_allclose(logged[f"{CAMERA}/predicted_car"][0.14]["Points2D:positions"], expected[:1], atol=1e-3)
    strip = np.array(logged[f"{CAMERA}/predicted_car/path"][0.14]["LineStrips2D:strips"])
    np.testing.assert_allclose(strip[0], expected, atol=1e-3)
