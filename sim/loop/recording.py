"""Rerun recording of a run: the only module that imports rerun.

The recording is streamed while the run goes: the loop hands over each block of ``BLOCK_ROWS`` finished rows,
which becomes one chunk per entity (``send_columns``; line strips, whose cost to read grows with the square of a
chunk's size, in chunks of at most ``STRIP_CHUNK_POINTS`` points), so memory stays flat with duration and a run
that is killed keeps what it streamed. The file is written as ``NAME.partial.rrd`` and renamed to ``NAME.rrd`` when the
run ends, whatever its status: a ``.rrd`` at the final path is complete.

The stored blueprint is the layout a user opens: a 3D view whose eye follows the quad from a few metres back
(quad, car and the offset between them in view), a 1 m grid on the ground and 3 s trails; the tracking error in
centimetres over the whole run and over its steady half; estimation and prediction errors, the commanded wrench
against what the rotors delivered, the estimator's mode probabilities and gate decisions, the solver, and the
disturbance estimate against the wind.

With the down camera's pictures (``image_source``), a 2D view of them takes the larger part of the 3D view's column. A
rendered camera's picture (``quadtrack.components.rendered.CameraPicture``) is logged once, at its capture time,
its pinhole the camera's own (``K``), with what it shows drawn over it: the marker found (its outline, corners and
id, and the axes of the pose solved from them, ``side_m / 2`` long, projected with ``K``), and the car's path the
autopilot predicted at the last step (its first point and the path over the horizon), projected with the camera's
true pose.

A landing run's tracking error is plotted while it tracks, as its metrics' ``tracking`` section counts it: up to
the landing's start (an event says so), with its steady half the second half of that part (the blueprint is
sent again once the landing began). From then on the quad's target is the pad: the "Landing" tab plots its feet's
height above the pad and its distance from the pad's centre (cm), and on an axis of its own how many feet stand
on the pad; the events give the phases, the touchdown and the landing's outcome as the metrics judge it.

A fixture's panel (``Fixture.panel``, quadtrack's own fixture's among them) adds what it draws and a tab of its own once
its rows show it is there (the blueprint is sent again then), handed Rerun by the recorder.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from quadtrack.contracts import PHASE_NOTES, PHASES
from quadtrack.geometry import matrices_to_quats, quat_to_matrix, yaws_to_quats
from quadtrack.loop.closed_loop import TRACKING, Outcome, Trace
from quadtrack.loop.metrics import (
    landing_outcome,
    steady_start,
    tracking_error,
    tracking_steps,
    umask_mode,
)
from quadtrack.plugins import fixtures
from quadtrack.world.scene import GeomShape, SceneDescription

APP_ID = "quadtrack"
TRAIL_S = 3.0
STRIP_CHUNK_POINTS = 2048  # `rerun rrd verify` of a 600 s run: 31.5 s with 1024-row strip chunks, 3.2 s with these
EYE_DISTANCE_M = 4.5  # the 3D view starts this far from the quad: quad, car and a 1-2 m offset fit
EYE_DIRECTION = np.array([-1.0, -0.8, 0.9]) / math.sqrt(1.0 + 0.64 + 0.81)  # behind, to the right, above
CM = 100.0
ERROR_PLOT_CM = 40.0  # y range of the estimation/prediction plot (scroll to see more)
DOWN_CAMERA_FOVY_DEG = 90.0  # the MJCF's quad_down: the pinhole of a picture that brings no intrinsics
MUJOCO_TO_CV = np.array([1.0, -1.0, -1.0])  # MuJoCo's camera frame (x right, y up, back) to cv2's (right, down, on)
AXIS_COLORS = np.array([[255, 50, 50], [50, 220, 50], [60, 120, 255]], dtype=np.uint8)  # the marker's x, y, z
PREDICTED_COLOR = [255, 160, 0]  # the car's predicted path, as in the 3D view
DRAW_PREDICTED, DRAW_AXES = 25.0, 40.0  # over the picture: the predicted car under the marker's axes
CAMERA_VIEW = "Down camera: the marker found (outline, its axes x y z: red green blue), the predicted car (orange)"
GATE = {"initialized": 1.0, "accepted": 1.0, "reaccepted": 0.5, "rejected": 0.0, "too_late": 0.0}
ENTITY_PATHS = (
    "world/quad",
    "world/car",
    "world/trail/quad",
    "world/trail/car",
    "world/offset",
    "world/camera/measurements",
    "world/estimate",
    "world/estimate/covariance",
    "world/prediction/car",
    "world/plan/quad",
    "plots/tracking_error/norm",
    "plots/tracking_error/xyz",
    "plots/estimation_error/norm",
    "plots/prediction_error/horizon",
    "plots/wrench/Fz",
    "plots/thrust/front_left",
    "plots/estimator/modes",
    "plots/camera/accepted",
    "plots/solver/solve_ms",
    "plots/disturbance/estimate",
)


def _xyzw(wxyz: np.ndarray) -> np.ndarray:
    return np.asarray(wxyz)[..., [1, 2, 3, 0]]


def _rgba8(rgba: np.ndarray) -> np.ndarray:
    return np.clip(np.round(np.asarray(rgba) * 255), 0, 255).astype(np.uint8)


def blueprint(
    duration_s: float,
    camera_images: bool = False,
    landing: bool = False,
    steady_s: tuple[float, float] | None = None,
    tabs: tuple[Any, ...] = (),
) -> rrb.Blueprint:
    """The default layout: the world (eye on the quad), the error plots in cm, the rest in tabs (with a landing,
    its first tab the feet's height above the pad and distance from its centre, and the feet on it; then the
    fixtures' panels' ``tabs``). The steady half's panel shows ``steady_s`` (from, to; a landing run's, once
    known), else the run's second half."""
    eye = rrb.EyeControls3D(
        kind=rrb.Eye3DKind.Orbital,
        tracking_entity="world/quad/eye",
        position=tuple(EYE_DISTANCE_M * EYE_DIRECTION),
        look_target=(0.0, 0.0, 0.0),
        eye_up=(0.0, 0.0, 1.0),
    )
    trail = rrb.VisibleTimeRanges(
        timeline="sim_time",
        start=rrb.TimeRangeBoundary.cursor_relative(seconds=-TRAIL_S),
        end=rrb.TimeRangeBoundary.cursor_relative(),
    )
    world = rrb.Spatial3DView(
        name="World (follows the quad; trails: last 3 s)",
        origin="/world",
        eye_controls=eye,
        line_grid=rrb.LineGrid3D(visible=True, spacing=1.0, plane=rr.encodings.Plane3D.XY, color=[160, 170, 190, 110]),
        overrides={"world/trail/quad": trail, "world/trail/car": trail},
    )
    left: list[Any] = [world]
    if camera_images:  # the picture, and what a rendered camera found in it (CAMERA_VIEW)
        left.append(rrb.Spatial2DView(name=CAMERA_VIEW, origin="/world/quad/camera"))
    steady = rrb.VisibleTimeRange(
        "sim_time",
        start=rrb.TimeRangeBoundary.absolute(seconds=steady_s[0] if steady_s else duration_s * 0.5),
        end=rrb.TimeRangeBoundary.absolute(seconds=steady_s[1]) if steady_s else rrb.TimeRangeBoundary.infinite(),
    )
    landing_tab = rrb.Vertical(
        rrb.TimeSeriesView(
            name="Landing: feet above the pad, off its centre (cm)",
            origin="/plots/landing/cm",
            plot_legend=rrb.PlotLegend(corner=rrb.components.Corner2D.RightTop),
        ),
        rrb.TimeSeriesView(
            name="Feet on the pad (of 4)",
            origin="/plots/landing/feet",
            axis_y=rrb.ScalarAxis(range=(-0.2, 4.2), zoom_lock=True),  # a count: its own axis, 0 to 4
            plot_legend=rrb.PlotLegend(visible=False),
        ),
        row_shares=[1, 1],
        name="Landing",
    )
    plots = rrb.Vertical(
        rrb.TimeSeriesView(
            name="Tracking error (cm), whole run",
            origin="/plots/tracking_error",
            plot_legend=rrb.PlotLegend(corner=rrb.components.Corner2D.RightTop),  # clear of the first transient
        ),
        rrb.TimeSeriesView(
            name="Tracking error (cm), steady half",
            origin="/plots/tracking_error",
            time_ranges=steady,
            plot_legend=rrb.PlotLegend(corner=rrb.components.Corner2D.RightTop),  # clear of the axis' ticks
        ),
        rrb.Tabs(
            *([landing_tab] if landing else []),
            *tabs,
            rrb.TimeSeriesView(
                name="Estimation and prediction error (cm)",
                contents=["/plots/estimation_error/**", "/plots/prediction_error/**"],
                axis_y=rrb.ScalarAxis(range=(0.0, ERROR_PLOT_CM)),  # the first frames' metres would flatten the rest
            ),
            rrb.TimeSeriesView(name="Wrench: commanded vs delivered", origin="/plots/wrench"),
            rrb.TimeSeriesView(name="Rotor thrusts (N)", origin="/plots/thrust"),
            rrb.TimeSeriesView(
                name="Estimator modes, frames accepted (1) / refused (0)",
                contents=["/plots/estimator/**", "/plots/camera/**"],
            ),
            rrb.TimeSeriesView(name="Solver", origin="/plots/solver"),
            rrb.TimeSeriesView(
                name="Disturbance estimate (m/s^2), wind (m/s)", contents=["/plots/disturbance/**", "/plots/wind/**"]
            ),
            rrb.TextLogView(name="Events", origin="/events"),
        ),
        row_shares=[2, 2, 3],
    )
    return rrb.Blueprint(
        rrb.Horizontal(rrb.Vertical(*left, row_shares=[2, 3][: len(left)]), plots, column_shares=[3, 2]),
        rrb.TimePanel(state="collapsed"),
        collapse_panels=True,
    )


class RerunRecorder:
    """Streams one run to ``path`` (``.rrd``); ``camera_images`` adds the down camera's view at each frame, given
    by ``image_source`` (a callable returning an RGB uint8 image, or None)."""

    def __init__(self, path: Path, recording_name: str, image_source: Any = None) -> None:
        self.path = Path(path)
        self.partial = self.path.with_name(self.path.stem + ".partial.rrd")
        self.name = recording_name
        self.image_source = image_source
        self.written: Path | None = None
        self._rec: rr.RecordingStream | None = None
        self._frames = 0  # frames already streamed
        self._scene: SceneDescription | None = None
        self._duration_s = 0.0
        self._landing_began = False  # the blueprint has been sent again with the landing run's steady half
        self._panels: list[Any] = []  # the fixtures' panels shown (their tabs in the blueprint)
        self._trace: Trace | None = None  # the run's trace: the predicted car drawn over a picture
        self._picture_t: float | None = None  # the capture time of the last picture logged
        self._pinhole = False  # the camera's pinhole is logged (from the first picture's size)

    @property
    def wants_images(self) -> bool:
        return self.image_source is not None

    # -- the Recorder protocol -----------------------------------------------------------------------------
    def begin(self, trace: Trace, scene: SceneDescription, duration_s: float) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.partial.unlink(missing_ok=True)
        rec = rr.RecordingStream(APP_ID, recording_id=self.name)
        rec.save(self.partial, default_blueprint=blueprint(duration_s, self.wants_images, trace.landing))
        rec.send_recording_name(self.name)
        self._rec, self._scene, self._duration_s, self._trace = rec, scene, duration_s, trace
        self._landing_began = False
        self._panels = []
        self._picture_t, self._pinhole = None, False
        _static(rec, scene, trace, self.wants_images)
        rec.flush()
        self.partial.chmod(umask_mode())

    def image(self, t: float) -> None:
        """Log the down camera's view now, JPEG-compressed (called at camera frames when images are wanted). A
        rendered camera's picture (``quadtrack.components.rendered.CameraPicture``) is logged once, at its capture time,
        with what was found in it: the marker's outline, corners and id, its pose's axes, and the car's position the
        autopilot predicted at the last step (its path over the horizon) drawn with the camera's pose."""
        rec = self._rec
        if self.image_source is None or rec is None:
            return
        picture = self.image_source()
        if picture is None:
            return
        found = getattr(picture, "image", None) is not None  # a CameraPicture, else a plain RGB image
        if found:
            if self._picture_t is not None and picture.t == self._picture_t:
                return  # no new picture since the last frame
            self._picture_t = float(picture.t)
        image = np.asarray(picture.image if found else picture)
        if not self._pinhole:  # the picture's own intrinsics and size (static: for the whole run)
            self._pinhole = True
            rec.log("world/quad/camera", _pinhole(image.shape, getattr(picture, "K", None)), static=True)
        rec.set_time("sim_time", duration=float(picture.t) if found else t)
        rec.log("world/quad/camera", rr.Image(image).compress(jpeg_quality=75))
        if not found:
            return
        if picture.corners is None:
            rec.log("world/quad/camera/marker", rr.Clear(recursive=True))
        else:
            corners = np.asarray(picture.corners)
            label = f"id {picture.marker_id}"
            outline = rr.LineStrips2D([np.vstack([corners, corners[:1]])], colors=[[255, 60, 60]], labels=[label])
            rec.log("world/quad/camera/marker/outline", outline)
            rec.log("world/quad/camera/marker/corners", rr.Points2D(corners, radii=3.0, colors=[[255, 220, 0]]))
        axes = pose_axes(picture)
        if axes is None:
            rec.log("world/quad/camera/pose_axes", rr.Clear(recursive=False))
        else:
            strips = rr.LineStrips2D(axes, colors=AXIS_COLORS, radii=2.5, draw_order=DRAW_AXES)
            rec.log("world/quad/camera/pose_axes", strips)
        path = self._predicted_car()
        uv = None if path is None else project_world(picture, path)
        if uv is None or not len(uv):
            rec.log("world/quad/camera/predicted_car", rr.Clear(recursive=True))
        else:
            first = rr.Points2D(uv[:1], radii=9.0, colors=[PREDICTED_COLOR], draw_order=DRAW_PREDICTED)
            rec.log("world/quad/camera/predicted_car", first)
            path_strip = rr.LineStrips2D([uv], colors=[PREDICTED_COLOR], radii=1.5, draw_order=DRAW_PREDICTED)
            rec.log("world/quad/camera/predicted_car/path", path_strip)

    def _predicted_car(self) -> np.ndarray | None:
        """The car's path (P, 3) the autopilot predicted at the last step logged, or None (none yet, or none made)."""
        trace = self._trace
        if trace is None or not trace.steps:
            return None
        path = trace.block("pred_car", trace.steps - 1, trace.steps)[0]
        return path if bool(np.isfinite(path).all()) else None

    def write(self, trace: Trace, start: int, stop: int) -> None:
        rec, scene = self._rec, self._scene
        if rec is None or scene is None or stop <= start:
            return
        _rows(rec, trace, scene, start, stop)
        self._frames = _frames(rec, trace, self._frames, everything=False)
        self._steady_of_landing(rec, trace)
        shown = [panel for panel in _panels() if panel not in self._panels and panel.wanted(trace, start)]
        if shown:  # the blueprint again, with their tabs
            self._panels += shown
            rec.send_blueprint(blueprint(self._duration_s, self.wants_images, trace.landing, tabs=self._tabs()))
        for panel in self._panels:
            panel.write(rec, rr, trace, self._scene_roof(), start, stop)
        rec.flush()  # into the file now: a killed run keeps every row written (the loop writes at least every 1 s)

    def _tabs(self) -> tuple[Any, ...]:
        return tuple(panel.tab(rrb) for panel in self._panels)

    def _scene_roof(self) -> float:
        return float(self._scene.car_roof_m) if self._scene is not None else 0.25

    def _steady_of_landing(self, rec: rr.RecordingStream, trace: Trace) -> None:
        """Once a landing run's landing began, its steady half is known: the blueprint again, with it."""
        if not trace.landing or self._landing_began:
            return
        k = tracking_steps(trace, landing=True)
        if k == trace.steps:
            return
        self._landing_began = True
        t = trace.column("t")
        steady_s = (float(t[steady_start(k)]), float(t[max(k - 1, 0)]))
        rec.send_blueprint(blueprint(self._duration_s, self.wants_images, True, steady_s, self._tabs()))

    def end(self, trace: Trace, outcome: Outcome) -> None:
        rec = self._rec
        if rec is None:
            return
        try:
            self._frames = _frames(rec, trace, self._frames, everything=True)
            _status(rec, trace, outcome)
            if trace.landing:
                _landing_events(rec, trace)
            for panel in self._panels:
                panel.end(rec, rr, trace)
            rec.flush()
            rec.disconnect()
            os.replace(self.partial, self.path)
            self.written = self.path
        finally:
            self._rec = None


# -- what is logged ---------------------------------------------------------------------------------------------
def _shapes(rec: rr.RecordingStream, root: str, shapes: tuple[GeomShape, ...]) -> None:
    for s in shapes:
        path = f"{root}/geoms/{s.name}"
        color = _rgba8(s.rgba)
        q = rr.Quaternion(xyzw=_xyzw(s.quat_wxyz))
        if s.kind == "box":
            rec.log(
                path,
                rr.Boxes3D(half_sizes=[s.size], centers=[s.pos], quaternions=[q], colors=[color], fill_mode="solid"),
                static=True,
            )
        elif s.kind == "cylinder":
            rec.log(
                path,
                rr.Cylinders3D(
                    lengths=[2 * s.size[1]],
                    radii=[s.size[0]],
                    centers=[s.pos],
                    quaternions=[q],
                    colors=[color],
                    fill_mode="solid",
                ),
                static=True,
            )
        elif s.kind == "capsule":
            # MuJoCo's capsule is centred on its frame along z; Rerun's starts at its translation
            start = s.pos + quat_to_matrix(s.quat_wxyz) @ np.array([0.0, 0.0, -s.size[1]])
            rec.log(
                path,
                rr.Capsules3D(
                    lengths=[2 * s.size[1]], radii=[s.size[0]], translations=[start], quaternions=[q], colors=[color]
                ),
                static=True,
            )
        else:  # sphere or ellipsoid
            half = [s.size[0]] * 3 if s.kind == "sphere" else s.size
            rec.log(
                path,
                rr.Ellipsoids3D(half_sizes=[half], centers=[s.pos], quaternions=[q], colors=[color], fill_mode="solid"),
                static=True,
            )


def _static(rec: rr.RecordingStream, scene: SceneDescription, trace: Trace, images: bool) -> None:
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    _shapes(rec, "world/quad", scene.quad_shapes)
    _shapes(rec, "world/car", scene.car_shapes)
    _shapes(rec, "world/scene", scene.world_shapes)  # the occluders (world.occluders), if any
    # what the 3D view's eye follows: invisible, its bounding sphere sized so the eye starts EYE_DISTANCE_M away
    r = EYE_DISTANCE_M / 1.5
    rec.log("world/quad/eye", rr.Points3D([[-r, 0, 0], [r, 0, 0]], radii=0.0, colors=[[0, 0, 0, 0]]), static=True)
    rec.log("world/trail/car", rr.Points3D.from_fields(colors=[[40, 200, 80]], radii=[0.015]), static=True)
    rec.log("world/trail/quad", rr.Points3D.from_fields(colors=[[230, 60, 50]], radii=[0.015]), static=True)
    rec.log("world/offset", rr.LineStrips3D.from_fields(colors=[[255, 255, 255, 160]], radii=[0.006]), static=True)
    rec.log("world/prediction/car", rr.LineStrips3D.from_fields(colors=[[255, 160, 0]], radii=[0.012]), static=True)
    rec.log("world/plan/quad", rr.LineStrips3D.from_fields(colors=[[90, 160, 255]], radii=[0.012]), static=True)
    rec.log("world/estimate", rr.Points3D.from_fields(colors=[[255, 80, 200]], radii=[0.03]), static=True)
    if images:  # the camera's mount; its pinhole comes with the first picture (its size, its intrinsics)
        rotation = scene.camera_rotation_body
        rec.log(
            "world/quad/camera", rr.Transform3D(translation=scene.camera_position_body_m, mat3x3=rotation), static=True
        )
    series = {
        "plots/tracking_error/norm": rr.SeriesLines(names="|e|", colors=[255, 255, 255], widths=2),
        "plots/tracking_error/xyz": rr.SeriesLines(
            names=["e_x", "e_y", "e_z"], colors=[[230, 80, 80], [80, 200, 80], [80, 140, 255]]
        ),
        "plots/estimation_error/norm": rr.SeriesLines(names="estimate - car", colors=[255, 80, 200]),
        "plots/prediction_error/horizon": rr.SeriesLines(
            names=f"predicted {trace.horizon * trace.dt:.1f} s ahead - car", colors=[255, 160, 0]
        ),
        "plots/solver/solve_ms": rr.SeriesLines(names="solve (ms)"),
        "plots/solver/iterations": rr.SeriesLines(names="iterations"),
        "plots/disturbance/estimate": rr.SeriesLines(names=["d_x", "d_y", "d_z"]),
        "plots/wind/truth": rr.SeriesLines(names=["wind_x", "wind_y", "wind_z"]),
        "plots/camera/accepted": rr.SeriesPoints(
            names="frame applied", colors=[200, 200, 200], markers="circle", marker_sizes=3.0
        ),
        "plots/camera/reaccepted": rr.SeriesPoints(
            names="frame re-accepted (a maneuver)", colors=[255, 200, 0], markers="diamond", marker_sizes=5.0
        ),
        "plots/camera/rejected": rr.SeriesPoints(
            names="frame refused", colors=[255, 40, 40], markers="cross", marker_sizes=6.0
        ),
    }
    if trace.landing:
        series["plots/landing/cm/feet_above_pad"] = rr.SeriesLines(names="feet above the pad", colors=[80, 200, 220])
        series["plots/landing/cm/off_centre"] = rr.SeriesLines(names="off the pad's centre", colors=[230, 160, 60])
        series["plots/landing/feet/feet_on_pad"] = rr.SeriesLines(names="feet on the pad", colors=[120, 220, 120])
    for name in ("Fz", "tau_x", "tau_y", "tau_z"):
        unit = "N" if name == "Fz" else "N m"
        series[f"plots/wrench/{name}"] = rr.SeriesLines(
            names=[f"{name} commanded ({unit})", f"{name} delivered ({unit})"], colors=[[90, 160, 255], [255, 255, 255]]
        )
    for rotor in scene.rotor_labels:
        series[f"plots/thrust/{rotor}"] = rr.SeriesLines(names=[f"{rotor} commanded", f"{rotor} delivered"])
    if trace.n_modes:
        series["plots/estimator/modes"] = rr.SeriesLines(names=[f"P({m})" for m in trace.mode_names])
    for path, style in series.items():
        rec.log(path, style, static=True)


def _pinhole(shape: tuple[int, ...], K: np.ndarray | None) -> rr.Pinhole:
    """The down camera's pinhole for pictures of ``shape`` (H, W, ...): a rendered camera's own ``K``, else a
    90 degree vertical field of view (the MJCF's). Its axes are MuJoCo's camera frame's (x right, y up, back)."""
    height, width = int(shape[0]), int(shape[1])
    if K is None:
        f = 0.5 * height / math.tan(math.radians(DOWN_CAMERA_FOVY_DEG) / 2.0)
        K = np.array([[f, 0.0, (width - 1) / 2.0], [0.0, f, (height - 1) / 2.0], [0.0, 0.0, 1.0]])
    return rr.Pinhole(
        image_from_camera=np.asarray(K, dtype=float),
        resolution=[width, height],
        camera_xyz=rr.ViewCoordinates.RUB,
        image_plane_distance=0.3,
    )


def project(K: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Pixels (N, 2) of points (N, 3) in cv2's camera frame (x right, y down, along +z; all in front)."""
    p = np.asarray(points, dtype=float) @ np.asarray(K, dtype=float).T
    return p[:, :2] / p[:, 2:3]


def pose_axes(picture: Any) -> np.ndarray | None:
    """The marker's pose drawn in its picture: three strips (3, 2, 2) px from its centre to the tips of its x, y
    and z axes (``side_m / 2`` long), or None (no pose, or a tip behind the camera)."""
    rotation, translation, K = picture.rotation, picture.translation, picture.K
    if rotation is None or translation is None or K is None:
        return None
    length = 0.5 * float(picture.side_m)
    points = np.asarray(translation, dtype=float) + np.vstack([np.zeros(3), length * np.asarray(rotation).T])
    if not bool(np.all(points[:, 2] > 0.0)):
        return None
    uv = project(K, points)
    return np.stack([np.repeat(uv[:1], 3, axis=0), uv[1:]], axis=1)


def project_world(picture: Any, points: np.ndarray) -> np.ndarray | None:
    """Pixels (M, 2) of world points (N, 3) in a picture, from the camera's pose when it was taken (those in
    front of the camera, in order), or None (the picture carries no pose or intrinsics)."""
    position, rotation, K = picture.camera_position, picture.camera_rotation, picture.K
    if position is None or rotation is None or K is None:
        return None
    # world -> MuJoCo's camera frame: R^T (p - c), as rows; then cv2's frame: y and z flipped
    camera = (np.asarray(points, dtype=float) - np.asarray(position, dtype=float)) @ np.asarray(rotation, dtype=float)
    camera *= MUJOCO_TO_CV
    return project(K, camera[camera[:, 2] > 0.0])


def _rows(rec: rr.RecordingStream, trace: Trace, scene: SceneDescription, start: int, stop: int) -> None:
    sl = slice(start, stop)
    t = trace.column("t")[sl]
    times = [rr.TimeColumn("sim_time", duration=t), rr.TimeColumn("step", sequence=np.arange(start, stop))]

    def send(path: str, columns: Any, index: list[rr.TimeColumn] = times) -> None:
        rec.send_columns(path, indexes=index, columns=columns)

    def scalars(path: str, values: np.ndarray, index: list[rr.TimeColumn] = times) -> None:
        send(path, rr.Scalars.columns(scalars=np.asarray(values, dtype=float)), index)

    def strips(path: str, paths: np.ndarray, rows: np.ndarray) -> None:
        """One line strip per row (``paths``: rows x points x 3, at block rows ``rows``), in chunks of at most
        ``STRIP_CHUNK_POINTS`` points: reading a chunk of lists costs the square of its size."""
        per_chunk = max(1, STRIP_CHUNK_POINTS // max(paths.shape[1], 1))
        for a in range(0, len(rows), per_chunk):
            r = rows[a : a + per_chunk]
            index = [rr.TimeColumn("sim_time", duration=t[r]), rr.TimeColumn("step", sequence=start + r)]
            chunk = np.ascontiguousarray(paths[a : a + per_chunk])  # (rows, points, 3): rerun's numpy fast path
            send(path, rr.LineStrips3D.columns(strips=chunk).partition([1] * len(r)), index)

    quad, car = trace.column("quad_pos")[sl], trace.column("car_pos")[sl]
    send("world/quad", rr.Transform3D.columns(translation=quad, quaternion=_xyzw(trace.column("quad_quat")[sl])))
    send(
        "world/car",
        rr.Transform3D.columns(translation=car, quaternion=_xyzw(yaws_to_quats(trace.column("car_yaw")[sl]))),
    )
    send("world/trail/quad", rr.Points3D.columns(positions=quad))
    send("world/trail/car", rr.Points3D.columns(positions=car))
    offset = np.stack([car + np.array([0.0, 0.0, scene.car_roof_m]), trace.column("target")[sl]], axis=1)
    send("world/offset", rr.LineStrips3D.columns(strips=offset).partition([1] * len(t)))
    strips("world/plan/quad", trace.block("plan", start, stop), np.arange(stop - start))
    valid = trace.column("est_valid")[sl]
    if valid.any():
        vt = [
            rr.TimeColumn("sim_time", duration=t[valid]),
            rr.TimeColumn("step", sequence=np.arange(start, stop)[valid]),
        ]
        est = trace.column("est_pos")[sl][valid]
        send("world/estimate", rr.Points3D.columns(positions=est), vt)
        half, quats = ellipsoid_axes(trace.column("est_cov")[sl][valid])
        colors = np.tile([255, 80, 200, 70], (len(half), 1))
        ellipsoids = rr.Ellipsoids3D.columns(centers=est, half_sizes=half, quaternions=quats, colors=colors)
        send("world/estimate/covariance", ellipsoids.partition([1] * len(half)), vt)
        strips("world/prediction/car", trace.block("pred_car", start, stop)[valid], np.flatnonzero(valid))
        scalars("plots/estimation_error/norm", CM * np.linalg.norm(est - car[valid], axis=1), vt)
        if trace.n_modes:
            scalars("plots/estimator/modes", trace.column("est_modes")[sl][valid], vt)
    # the prediction made P steps ago for now, against where the car is
    made = np.arange(start, stop) - trace.horizon
    ok = made >= 0
    ok[ok] &= trace.column("est_valid")[made[ok]]
    if ok.any():
        pt = [rr.TimeColumn("sim_time", duration=t[ok]), rr.TimeColumn("step", sequence=np.arange(start, stop)[ok])]
        scalars(
            "plots/prediction_error/horizon",
            CM * np.linalg.norm(trace.column("pred_end")[made[ok]] - car[ok], axis=1),
            pt,
        )
    # a landing run's tracking error while it tracks (its metrics' tracking part): then its target is the pad
    tracking = trace.column("phase")[sl] == TRACKING if trace.landing else np.ones(len(t), dtype=bool)
    if tracking.any():
        tt = [
            rr.TimeColumn("sim_time", duration=t[tracking]),
            rr.TimeColumn("step", sequence=start + np.flatnonzero(tracking)),
        ]
        err = (quad - trace.column("target")[sl])[tracking]
        scalars("plots/tracking_error/norm", CM * np.linalg.norm(err, axis=1), tt)
        scalars("plots/tracking_error/xyz", CM * err, tt)
    delivered_wrench = trace.column("delivered")[sl] @ scene.allocation.T
    for i, name in enumerate(("Fz", "tau_x", "tau_y", "tau_z")):
        scalars(f"plots/wrench/{name}", np.column_stack([trace.column("wrench")[sl][:, i], delivered_wrench[:, i]]))
    for i, rotor in enumerate(scene.rotor_labels):
        scalars(
            f"plots/thrust/{rotor}",
            np.column_stack([trace.column("thrusts")[sl][:, i], trace.column("delivered")[sl][:, i]]),
        )
    scalars("plots/solver/solve_ms", trace.column("solve_ms")[sl])
    scalars("plots/solver/iterations", trace.column("iterations")[sl])
    scalars("plots/disturbance/estimate", trace.column("disturbance")[sl])
    scalars("plots/wind/truth", trace.column("wind")[sl])
    if trace.landing:
        _landing(rec, trace, scene, start, stop, times)


def _landing(
    rec: rr.RecordingStream, trace: Trace, scene: SceneDescription, start: int, stop: int, times: list[rr.TimeColumn]
) -> None:
    """The landing's truth (the feet's height above the pad and distance from its centre in cm, how many feet
    stand on it) and its phases as events."""
    sl = slice(start, stop)
    above = CM * trace.column("gear_above_pad")[sl]
    rec.send_columns("plots/landing/cm/feet_above_pad", indexes=times, columns=rr.Scalars.columns(scalars=above))
    rel = trace.column("quad_pos")[sl, 0:2] - trace.column("car_pos")[sl, 0:2]
    off = CM * np.hypot(rel[:, 0], rel[:, 1])
    rec.send_columns("plots/landing/cm/off_centre", indexes=times, columns=rr.Scalars.columns(scalars=off))
    feet = trace.column("feet_on_pad")[sl].astype(float)
    rec.send_columns("plots/landing/feet/feet_on_pad", indexes=times, columns=rr.Scalars.columns(scalars=feet))
    before = int(trace.column("phase")[start - 1]) if start > 0 else TRACKING  # a run begins tracking
    phases = np.r_[before, trace.column("phase")[sl].astype(int)]
    steps = start + np.flatnonzero(phases[1:] != phases[:-1])  # where a new phase begins
    if steps.size:
        at = [rr.TimeColumn("sim_time", duration=trace.column("t")[steps]), rr.TimeColumn("step", sequence=steps)]
        phase = trace.column("phase")
        text, level = [], []
        for k, was in zip(steps, phases[steps - start], strict=True):
            name = PHASES[int(phase[k])]
            note = PHASE_NOTES.get(name, "")
            if was == TRACKING:
                note += "; the landing began: the tracking error plots end here (the metrics' tracking part)"
            text.append(f"landing: {name}{note}")
            level.append("WARN" if name == "climb" else "INFO")
        rec.send_columns("events", indexes=at, columns=rr.TextLog.columns(text=text, level=level))


def _landing_events(rec: rr.RecordingStream, trace: Trace) -> None:
    """The touchdown and the landing's outcome, as the metrics judge them from the truth."""
    if not trace.steps:
        return
    la = landing_outcome(trace)
    t = trace.column("t")
    events: list[tuple[float, int, str, str]] = []
    if la.touchdown_time_s is not None:
        k = int(np.argmin(np.abs(t[: trace.steps] - la.touchdown_time_s)))
        events.append(
            (
                la.touchdown_time_s,
                k,
                f"touchdown (truth: a foot on the pad): {CM * (la.position_error_m or 0.0):.1f} cm off its centre, "
                f"sinking at {la.vertical_speed_mps or 0.0:.2f} m/s, {la.horizontal_speed_mps or 0.0:.2f} m/s across",
                "INFO",
            )
        )
    end = trace.steps - 1
    if la.success:
        text = f"landed (truth): on the pad for {la.stayed_s:.1f} s after {la.attempts} descent(s)"
    else:
        text = f"landing failed (truth): {la.reason} after {la.attempts} descent(s)"
    events.append((float(t[end]), end, text, "INFO" if la.success else "WARN"))
    at = [
        rr.TimeColumn("sim_time", duration=[e[0] for e in events]),
        rr.TimeColumn("step", sequence=[e[1] for e in events]),
    ]
    rec.send_columns(
        "events", indexes=at, columns=rr.TextLog.columns(text=[e[2] for e in events], level=[e[3] for e in events])
    )


def _frames(rec: rr.RecordingStream, trace: Trace, done: int, everything: bool) -> int:
    """Stream the camera frames not yet streamed; returns how many are streamed now. A frame's outcome can change
    until the next one arrives (a held frame is re-accepted then), so until ``everything`` the newest waits."""
    final = len(trace.meas_t) if everything else len(trace.meas_t) - 1
    if final <= done:
        return done
    mt = np.array(trace.meas_t[done:final])
    mz = np.array(trace.meas_z[done:final])
    outcome = trace.meas_outcome[done:final]
    color = {"rejected": [255, 40, 40, 255], "too_late": [255, 40, 40, 255], "reaccepted": [255, 200, 0, 255]}
    colors = np.array([color.get(str(o), [200, 200, 200, 255]) for o in outcome], dtype=np.uint8)
    index = [rr.TimeColumn("sim_time", duration=mt)]
    points = rr.Points3D.columns(positions=mz[:, :3], colors=colors, radii=np.full(len(mt), 0.02))
    rec.send_columns("world/camera/measurements", indexes=index, columns=points.partition([1] * len(mt)))
    gate = np.array([GATE.get(str(o), 0.0) for o in outcome])
    for name, value in (("accepted", 1.0), ("reaccepted", 0.5), ("rejected", 0.0)):
        sel = gate == value
        if sel.any():
            rec.send_columns(
                f"plots/camera/{name}",
                indexes=[rr.TimeColumn("sim_time", duration=mt[sel])],
                columns=rr.Scalars.columns(scalars=gate[sel]),
            )
    return final


def _status(rec: rr.RecordingStream, trace: Trace, outcome: Outcome) -> None:
    k = max(trace.steps - 1, 0)
    t_end = float(trace.column("t")[k]) if trace.steps else 0.0
    at = [rr.TimeColumn("sim_time", duration=[t_end]), rr.TimeColumn("step", sequence=[k])]
    k = tracking_steps(trace, trace.landing)  # a landing run's tracking part, as its metrics count it
    err = np.linalg.norm(tracking_error(trace)[:k], axis=1)
    steady = err[steady_start(k) :]
    summary = f"steady RMSE {CM * float(np.sqrt(np.mean(steady**2))):.1f} cm" if steady.size else "no steady part"
    text = f"run ended: {outcome.status}" + (f" ({outcome.reason})" if outcome.reason else "") + f"; {summary}"
    level = "INFO" if outcome.status == "ok" else "WARN"
    rec.send_columns("events", indexes=at, columns=rr.TextLog.columns(text=[text], level=[level]))


def ellipsoid_axes(cov: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """2-sigma half sizes and orientations (xyzw) of position covariances (N, 3, 3)."""
    vals, vecs = np.linalg.eigh(cov)
    vecs = np.where(np.linalg.det(vecs)[:, None, None] < 0, vecs * np.array([1, 1, -1]), vecs)
    half = 2.0 * np.sqrt(np.maximum(vals, 1e-12))
    return half, _xyzw(matrices_to_quats(vecs))


def _panels() -> tuple[Any, ...]:
    """The registered fixtures' recording panels (``Fixture.panel``)."""
    return tuple(panel for cls in fixtures() if (panel := getattr(cls, "panel", None)) is not None)
