"""The rendered camera (``camera.kind: rendered``, the ``[vision]`` extra): MuJoCo renders the quad's ``quad_down``
camera offscreen at the camera rate, OpenCV's aruco module finds the AprilTag 36h11 marker on the car's roof, and
a PnP solve of its four corners (``cv2.SOLVEPNP_IPPE_SQUARE``) gives its pose in the camera's frame, which becomes
a ``body`` camera frame: the car's origin in MuJoCo's camera frame (x right, y up, looking along -z) and the car's
heading relative to the quad's.

The marker is OpenCV's own: ``install_marker`` writes ``cv2.aruco.generateImageMarker``'s picture of id
``MARKER_ID`` (a white cell of margin around it) into the roof's placeholder texture ``car_marker``
(``assets/car.xml``) when the camera is built; its size and height are read from the geom ``car_marker``. The
intrinsics are a pinhole's from the camera's ``fovy`` and the resolution (square pixels, principal point at the
image centre), the ones MuJoCo renders with.

A marker out of the image (any corner), too small (a side under ``MIN_MARKER_PX``), too blurred to decode, or
whose pose does not reproject onto its corners (``MAX_REPROJECTION_PX``) gives no frame. Nothing here reads the
truth: a frame is what the picture shows, with the camera's own calibration (its intrinsics and its mount on the
quad). Each frame carries the covariance of the noise model ``benchmarks/vision_error.py`` fitted (sd growing with
the square of the range the camera measured: ``quadtrack.components.shim.frame_variance``).

The heading relative to the quad's is ``yaw_car - yaw_quad`` (ZYX yaw) from the marker's full orientation: the
car drives flat, so the quad's rotation is ``Rz(yaw_car)`` times the inverse of the car's rotation seen from the
quad, whatever the quad's tilt.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import cv2
import mujoco
import numpy as np

from quadtrack.components.shim import MEAS_DIM, MEAS_POS, MEAS_YAW, Camera, CameraConfig, Measurement, frame_variance
from quadtrack.contracts import FloatArray, SensedTruth
from quadtrack.geometry import quat_to_matrix
from quadtrack.world.scene import CAMERA, CAR_MARKER, MARKER_BLACK_FRACTION, World, car_marker
from quadtrack.world.timing import Rates

DICTIONARY = cv2.aruco.DICT_APRILTAG_36h11
MARKER_ID = 0
MARKER_GEOM = CAR_MARKER  # the visual geom on the roof that carries it
MARKER_TEXTURE = "car_marker"  # its placeholder texture in assets/car.xml
MARGIN_CELLS = 1  # white cells around the marker's black border, inside the geom
MIN_MARKER_PX = 8.0  # a marker whose mean side is shorter in the image gives no frame
MAX_REPROJECTION_PX = 2.0  # nor one whose solved pose reprojects its corners worse than this (RMS)
EXPOSURE_SUBFRAMES = 4  # renders averaged over a non-zero exposure
# A lens spreads an edge over a pixel or two; MuJoCo renders it sharp and aliased (no multisampling, for speed),
# which leaves the edges along the pixel grid nothing to interpolate: the picture is blurred by a Gaussian of
# this sd (px), and the corners are the intersections of the edges fitted to it (``edge_corners``).
LENS_BLUR_PX = 0.7
# cv2's camera frame is x right, y down, looking along +z; MuJoCo's x right, y up, looking along -z
CV_TO_MUJOCO = np.diag([1.0, -1.0, -1.0])


def dictionary() -> cv2.aruco.Dictionary:
    return cv2.aruco.getPredefinedDictionary(DICTIONARY)


def marker_image(size_px: int, marker_id: int = MARKER_ID) -> np.ndarray:
    """The marker as a grey (size_px, size_px) uint8 picture from OpenCV's dictionary, its black border inside
    ``MARGIN_CELLS`` white cells; ``size_px`` is a multiple of the cells across (36h11: 8 + 2 margin)."""
    d = dictionary()
    cells = d.markerSize + 2 + 2 * MARGIN_CELLS
    if size_px % cells:
        raise ValueError(f"the marker texture's side ({size_px} px) must be a multiple of {cells} cells")
    cell = size_px // cells
    inner = cv2.aruco.generateImageMarker(d, marker_id, (d.markerSize + 2) * cell)
    picture = np.full((size_px, size_px), 255, np.uint8)
    m = MARGIN_CELLS * cell
    picture[m : size_px - m, m : size_px - m] = inner
    return picture


@dataclass(frozen=True)
class MarkerMount:
    """Where the marker is on the car: its black square's side (m) and its surface's height above the car's
    origin (m), centred on the car's origin, axes along the car's (x forward, y left, z up)."""

    side_m: float
    height_m: float


def install_marker(model: mujoco.MjModel) -> MarkerMount:
    """Fill the roof's placeholder texture with OpenCV's marker (a visual property only) and read its mount."""
    tex = model.texture(MARKER_TEXTURE).id
    height, width, channels = (int(model.tex_height[tex]), int(model.tex_width[tex]), int(model.tex_nchannel[tex]))
    if height != width:
        raise ValueError(f"texture {MARKER_TEXTURE} must be square, is {width} x {height}")
    picture = marker_image(width)
    start = int(model.tex_adr[tex])
    model.tex_data[start : start + height * width * channels] = np.repeat(picture[:, :, None], channels, 2).ravel()
    cells = dictionary().markerSize + 2
    if not math.isclose(cells / (cells + 2 * MARGIN_CELLS), MARKER_BLACK_FRACTION):
        raise ValueError(f"{DICTIONARY}'s marker does not fill {MARKER_BLACK_FRACTION} of the geom {MARKER_GEOM}")
    height_m, side_m = car_marker(model)
    return MarkerMount(side_m=side_m, height_m=height_m)


def intrinsics(fovy_deg: float, width: int, height: int) -> FloatArray:
    """The pinhole matrix K of a camera with MuJoCo's vertical field of view ``fovy_deg`` (square pixels,
    the principal point at the image's centre; pixel centres at integer coordinates, cv2's convention)."""
    f = 0.5 * height / math.tan(math.radians(fovy_deg) / 2.0)
    return np.array([[f, 0.0, (width - 1) / 2.0], [0.0, f, (height - 1) / 2.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True, eq=False)
class Detection:
    """The marker found in one picture: its corners (4, 2) px (cv2's order: the marker's top left, top right,
    bottom right, bottom left), its id, its pose in cv2's camera frame (rotation (3, 3), translation (3,) m) and
    the pose's RMS reprojection error (px)."""

    corners: FloatArray
    marker_id: int
    rotation: FloatArray
    translation: FloatArray
    reprojection_px: float

    @property
    def side_px(self) -> float:
        return float(np.mean(np.linalg.norm(self.corners - np.roll(self.corners, -1, axis=0), axis=1)))


class MarkerDetector:
    """Finds the marker in an RGB picture and solves its pose with the camera's intrinsics ``K``."""

    def __init__(self, K: FloatArray, side_m: float, marker_id: int = MARKER_ID) -> None:
        self.K = K
        self.marker_id = marker_id
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        self._detector = cv2.aruco.ArucoDetector(dictionary(), params)
        self._last: FloatArray | None = None  # the corners found in the previous picture
        h = side_m / 2.0  # IPPE_SQUARE's corners: the marker's frame, x right, y up, z out of it
        self._object = np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])
        self._no_distortion = np.zeros(5)

    def _ours(self, grey: np.ndarray) -> FloatArray | None:
        corners, ids, _ = self._detector.detectMarkers(grey)
        if ids is None:
            return None
        for c, i in zip(corners, ids.ravel(), strict=True):
            if int(i) == self.marker_id:
                return np.asarray(c, dtype=float).reshape(4, 2)
        return None

    def find(self, image: np.ndarray) -> FloatArray | None:
        """The marker's corners (4, 2) in the picture, if it is there whole and decodes: searched first in a crop
        around where it was in the previous picture (its size again on each side), then in the whole picture
        (the floor's checker squares make a search of the whole three to five times slower)."""
        grey = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY) if image.ndim == 3 else image
        corners = None
        if self._last is not None:
            size = np.ptp(self._last, axis=0)
            low = np.maximum(np.floor(self._last.min(axis=0) - size - 8), 0).astype(int)
            high = np.minimum(np.ceil(self._last.max(axis=0) + size + 8), [grey.shape[1], grey.shape[0]]).astype(int)
            found = self._ours(np.ascontiguousarray(grey[low[1] : high[1], low[0] : high[0]]))
            corners = None if found is None else found + low
        if corners is None:
            corners = self._ours(grey)
        self._last = corners
        return None if corners is None else edge_corners(grey, corners)

    def detect(self, image: np.ndarray) -> Detection | None:
        """The marker's pose in the picture, or ``None``: not found, too small, or a pose that does not fit."""
        corners = self.find(image)
        return None if corners is None else self.pose(corners)

    def pose(self, corners: FloatArray) -> Detection | None:
        """The marker's pose from its corners, or ``None``: too small, or a pose that does not fit them."""
        square = cv2.SOLVEPNP_IPPE_SQUARE
        ok, rvec, tvec = cv2.solvePnP(self._object, corners, self.K, self._no_distortion, flags=square)
        if not ok:
            return None
        projected, _ = cv2.projectPoints(self._object, rvec, tvec, self.K, self._no_distortion)
        error = float(np.sqrt(np.mean(np.sum((projected.reshape(4, 2) - corners) ** 2, axis=1))))
        rotation = np.asarray(cv2.Rodrigues(rvec)[0], dtype=float)
        d = Detection(corners, self.marker_id, rotation, tvec.ravel().astype(float), error)
        if d.side_px < MIN_MARKER_PX or error > MAX_REPROJECTION_PX or d.translation[2] <= 0.0:
            return None
        return d


EDGE_SAMPLES = 24  # points sampled along each side of the marker to fit its edge line
EDGE_SPAN = (0.15, 0.85)  # of each side's length: clear of the corners, where the blurred edges bend


def edge_corners(grey: np.ndarray, corners: FloatArray) -> FloatArray:
    """The marker's corners as the intersections of its four outer edges, each a line fitted to where the
    intensity across it crosses halfway from the black border to the white margin (``EDGE_SAMPLES`` profiles).

    A blurred edge keeps its place (its profile is symmetric about it), while a blurred corner's refined point
    drifts into the black square (cv2's sub-pixel corner refinement fits a corner of two edges meeting): a
    third of a pixel a side at 3 m, which made the marker look 4 % smaller and the depth as much longer.
    ``corners`` (the detector's) are returned unchanged if an edge shows too little contrast or its fit fails."""
    centre = corners.mean(axis=0)
    side = float(np.mean(np.linalg.norm(corners - np.roll(corners, -1, axis=0), axis=1)))
    half = float(np.clip(0.6 * side / (dictionary().markerSize + 2), 1.0, 3.0))  # within the border's cell
    offsets = np.linspace(-half, half, 4 * math.ceil(half) + 1, dtype=np.float32)
    ts = np.linspace(*EDGE_SPAN, EDGE_SAMPLES)
    lines = []
    for i in range(4):
        a, b = corners[i], corners[(i + 1) % 4]
        along = (b - a) / np.linalg.norm(b - a)
        normal = np.array([-along[1], along[0]])
        if float(((a + b) / 2.0 - centre) @ normal) < 0.0:
            normal = -normal  # outward, to the white margin
        points = a + ts[:, None] * (b - a)
        grid = points[:, None, :] + offsets[None, :, None] * normal
        values = cv2.remap(
            grey, grid[..., 0].astype(np.float32), grid[..., 1].astype(np.float32), cv2.INTER_LINEAR
        ).astype(float)
        inside, outside = values[:, 0], values[:, -1]
        if float(np.median(outside - inside)) < 40.0:
            return corners
        level = (inside + outside)[:, None] / 2.0
        above = values >= level
        k = np.argmax(above, axis=1)  # the first sample past halfway
        ok = (k > 0) & above[np.arange(len(k)), k]
        if np.count_nonzero(ok) < EDGE_SAMPLES // 2:
            return corners
        k, rows = k[ok], np.flatnonzero(ok)
        v0, v1 = values[rows, k - 1], values[rows, k]
        frac = (level[rows, 0] - v0) / np.maximum(v1 - v0, 1e-9)
        cross = offsets[k - 1] + frac * (offsets[k] - offsets[k - 1])
        edge = points[rows] + cross[:, None] * normal
        mean = edge.mean(axis=0)
        direction = np.linalg.svd(edge - mean)[2][0]
        lines.append((mean, direction))
    refined = np.empty_like(corners)
    for i in range(4):  # corner i: where the side into it (i - 1 -> i) meets the side out of it (i -> i + 1)
        (p, u), (q, v) = lines[i - 1], lines[i]
        m = np.column_stack([u, -v])
        if abs(float(np.linalg.det(m))) < 1e-6:
            return corners
        s_, _ = np.linalg.solve(m, q - p)
        refined[i] = p + s_ * u
    if float(np.max(np.linalg.norm(refined - corners, axis=1))) > 2.0:
        return corners  # not the edges the detector found
    return refined


def car_in_camera(d: Detection, mount: MarkerMount, camera_to_body: FloatArray) -> FloatArray:
    """A ``body`` frame ``[x y z yaw]`` from a detection: the car's origin (the marker's centre, ``height_m``
    down the car's z) in MuJoCo's camera frame, and the heading of the car's forward axis in the quad's body
    frame (``camera_to_body``: the camera's mount)."""
    rotation = CV_TO_MUJOCO @ d.rotation  # marker (= car axes) to MuJoCo's camera frame
    z = np.empty(MEAS_DIM)
    z[MEAS_POS] = CV_TO_MUJOCO @ d.translation - rotation[:, 2] * mount.height_m
    relative = camera_to_body @ rotation  # the car's axes in the quad's body frame: R_quad^T R_car
    # the car drives flat (R_car = Rz(yaw_car)), so R_quad = Rz(yaw_car) relative^T, whose ZYX yaw is
    # yaw_car + yaw(relative^T): the heading relative to the quad's, exact at any tilt
    z[MEAS_YAW] = math.atan2(-float(relative[0, 1]), float(relative[0, 0]))
    return z


@dataclass
class VisionStats:
    """What the rendered camera spent and found: frames rendered and detected, and the seconds in each stage."""

    rendered: int = 0
    detected: int = 0
    seconds: dict[str, float] = field(default_factory=lambda: {"render": 0.0, "detect": 0.0, "pose": 0.0})


@dataclass(frozen=True, eq=False)
class CameraPicture:
    """The last rendered frame and what was found in it, for a recording: the picture, taken at ``t``; the marker's
    corners (4, 2) px (``None``: not found), its id, and its solved pose in cv2's camera frame (x right, y down,
    looking along +z: ``rotation`` (3, 3) of the marker's axes, ``translation`` (3,) m of its centre; ``None``
    without a detection); the camera's pinhole matrix ``K`` (3, 3) and the side of the marker's square (m); and
    the camera's true pose when it was taken (world position (3,), MuJoCo camera-to-world rotation (3, 3)), with
    which a recording draws world points (the predicted car) into the picture."""

    image: np.ndarray
    corners: FloatArray | None
    marker_id: int
    t: float = 0.0
    rotation: FloatArray | None = None
    translation: FloatArray | None = None
    K: FloatArray | None = None
    side_m: float = 0.0
    camera_position: FloatArray | None = None
    camera_rotation: FloatArray | None = None


class Renderer:
    """MuJoCo's offscreen picture of the down camera of ``world``, now, as fast as it comes: no shadows,
    reflections, skybox or multisampling. ``exposure_s`` > 0 averages ``EXPOSURE_SUBFRAMES`` renders of the
    world moved back along its velocities over the exposure (the last one now)."""

    def __init__(self, world: World, width: int, height: int, fovy_deg: float, exposure_s: float = 0.0) -> None:
        model = world.model
        self._model, self._data = model, world.data
        camera = model.camera(CAMERA).id
        model.cam_fovy[camera] = fovy_deg  # what MuJoCo renders with (a visual property)
        width_before, height_before = model.vis.global_.offwidth, model.vis.global_.offheight
        samples = model.vis.quality.offsamples
        model.vis.quality.offsamples = 0  # the offscreen buffer is made without multisampling, then put back
        model.vis.global_.offwidth = max(width, width_before)
        model.vis.global_.offheight = max(height, height_before)
        try:
            self._renderer = mujoco.Renderer(model, height, width)
        finally:
            model.vis.quality.offsamples = samples
        flags = mujoco.mjtRndFlag
        for flag in (flags.mjRND_SHADOW, flags.mjRND_REFLECTION, flags.mjRND_SKYBOX):
            self._renderer.scene.flags[flag] = 0
        self._exposure_s = exposure_s
        self._image = np.empty((height, width, 3), np.uint8)

    def _render_now(self, out: np.ndarray) -> np.ndarray:
        # the positions MuJoCo renders from: mj_step leaves them one physics step behind the state
        mujoco.mj_kinematics(self._model, self._data)
        mujoco.mj_camlight(self._model, self._data)
        self._renderer.update_scene(self._data, camera=CAMERA)
        return self._renderer.render(out=out)

    def __call__(self) -> np.ndarray:
        """The picture now, through the lens (``LENS_BLUR_PX``)."""
        picture = self._expose()
        cv2.GaussianBlur(picture, (0, 0), LENS_BLUR_PX, dst=picture)
        return picture

    def _expose(self) -> np.ndarray:
        if self._exposure_s <= 0.0:
            return self._render_now(self._image)
        data = self._data
        qpos = data.qpos.copy()
        total = np.zeros(self._image.shape)
        for k in range(EXPOSURE_SUBFRAMES):
            back = self._exposure_s * (EXPOSURE_SUBFRAMES - 1 - k) / (EXPOSURE_SUBFRAMES - 1)
            data.qpos[:] = qpos
            mujoco.mj_integratePos(self._model, data.qpos, data.qvel, -back)
            total += self._render_now(self._image)
        data.qpos[:] = qpos
        mujoco.mj_kinematics(self._model, data)
        mujoco.mj_camlight(self._model, data)
        np.divide(total, EXPOSURE_SUBFRAMES, out=total)
        self._image[:] = np.rint(total).astype(np.uint8)
        return self._image

    def close(self) -> None:
        self._renderer.close()


class RenderedCamera(Camera):
    """The camera as a camera, a ``quadtrack.contracts.Sensor`` with the shim's timing, latency, dropouts and
    outages: each frame not lost renders the down camera, finds the marker and delivers its pose as a ``body``
    frame; a frame in which no marker is found is counted ``out_of_view`` and delivers nothing."""

    def __init__(self, config: CameraConfig, rates: Rates, rng: np.random.Generator, world: World) -> None:
        super().__init__(config, rates, rng)
        model = world.model
        self.mount = install_marker(model)
        fovy = config.fov_deg if config.fov_deg is not None else float(model.cam_fovy[model.camera(CAMERA).id])
        width, height = config.resolution_px
        self.renderer = Renderer(world, width, height, fovy, config.exposure_s)
        self.K = intrinsics(fovy, width, height)
        self.detector = MarkerDetector(self.K, self.mount.side_m)
        self._camera_to_body = quat_to_matrix(model.cam_quat[model.camera(CAMERA).id])
        self.vision = VisionStats()
        self.picture: CameraPicture | None = None  # the last frame rendered

    def sample(self, truth: SensedTruth) -> None:
        t = truth.t
        self.stats.frames += 1
        _, dropped, _, _ = self._draw()  # the shim's random stream (its noise and outliers unused)
        if self._lost(t, dropped):
            return
        seconds, clock = self.vision.seconds, time.perf_counter()
        image = self.renderer()
        self.vision.rendered += 1
        now = time.perf_counter()
        seconds["render"] += now - clock
        corners = self.detector.find(image)
        clock, now = now, time.perf_counter()
        seconds["detect"] += now - clock
        d = None if corners is None else self.detector.pose(corners)
        seconds["pose"] += time.perf_counter() - now
        self.picture = CameraPicture(
            image,
            None if d is None else d.corners,
            MARKER_ID,
            t,
            None if d is None else d.rotation,
            None if d is None else d.translation,
            self.K,
            self.mount.side_m,
            truth.camera_position,
            truth.camera_rotation,
        )
        if d is None:
            self.stats.out_of_view += 1
            return
        self.vision.detected += 1
        z = car_in_camera(d, self.mount, self._camera_to_body)
        c = self.config  # the frame's covariance: the fitted noise model at the range the camera measured
        variance = frame_variance(c.noise, c.range_noise, float(np.linalg.norm(d.translation)))
        self._queue.push(Measurement(t, t + c.latency_s, z, covariance=np.diag(variance)))

    def last_picture(self) -> CameraPicture | None:
        """The last frame rendered and the marker found in it: an ``image_source`` of
        ``quadtrack.loop.recording.RerunRecorder``, which draws the marker's outline, corners and id over it."""
        return self.picture

    def close(self) -> None:
        self.renderer.close()
