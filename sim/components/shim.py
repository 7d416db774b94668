"""The camera-rate sensor: the shim, noisy, sparse, optionally late, dropped or out of view (a ``Sensor`` of the
plant, ``quadtrack.contracts``); ``kind: rendered`` is MuJoCo's picture of the down camera and a fiducial
detector (``quadtrack.components.rendered``, the ``[vision]`` extra), with the same timing, dropouts and outages."""

from __future__ import annotations

import importlib.util
import math
from dataclasses import dataclass
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from quadtrack.contracts import FloatArray, SensedTruth
from quadtrack.geometry import wrap_angle
from quadtrack.section import NonNegative, Probability, Section
from quadtrack.settings import Setting
from quadtrack.world.noise import LatencyQueue
from quadtrack.world.timing import Rates

MEAS_POS = slice(0, 3)
MEAS_YAW = 3
MEAS_DIM = 4
# The rendered camera's errors fitted by benchmarks/vision_error.py: sd = b r^2 (r the range to the marker, m)
# across the optical axis (the mean of x and y), along it (depth) and in yaw; the shim's default.
RANGE_NOISE = (1.3e-3, 0.9e-3, 1.0e-3)
FIT_RANGE_M = 4.0  # the fit's farthest range (detected 62 % of the time there): beyond it the noise is held


def frame_variance(noise: float, range_noise: tuple[float, float, float], range_m: float) -> FloatArray:
    """The variance (4,) of a frame's ``[across, across, depth, yaw]`` at ``range_m``: ``noise`` plus (b r^2)^2,
    r at most ``FIT_RANGE_M``."""
    across, depth, yaw = range_noise
    grow = np.array([across, across, depth, yaw]) * min(range_m, FIT_RANGE_M) ** 2
    return np.asarray(noise + grow * grow, dtype=float)


class CameraConfig(Section):
    """Camera shim options (the scenario's ``camera`` section).

    Attributes:
        noise: variance r of v ~ N(0, r I) on ``[x y z yaw]`` (m^2 and rad^2).
        range_noise: b of a standard deviation that grows by b r^2 with the range r (m) from the camera to the
            car, across the optical axis, along it and in yaw (added to ``noise`` in variance): the rendered
            camera's fit (``RANGE_NOISE``). Each frame carries its variance as its covariance.
        latency_s: delay between capture and delivery (the measurement keeps its capture time).
        dropout_prob: probability that a frame is lost.
        fov_half_angle_deg: half-angle of the downward camera's view cone; ``None`` sees everywhere.
        outlier_prob: probability that a frame carries a gross position error of ``outlier_m``.
        outlier_m: size of that error, in a random horizontal direction.
        outages: (from_s, until_s) intervals in which every frame is lost (a scripted blackout).
        frame: ``world``: the paper's shim, the car's absolute pose plus noise; ``body``: the car's position in the
            quad camera's frame and its heading relative to the quad's, plus noise, which the autopilot turns into
            a world pose with its own state estimate (a real camera sees the car relative to itself).
        kind: ``shim``: the truth plus noise (the options above); ``rendered``: MuJoCo renders the ``quad_down``
            camera at the camera rate and ``quadtrack.components.rendered`` finds the AprilTag on the car's roof and
            solves its pose (``frame`` is then ``body``; ``noise`` is only the estimator's assumed R, the image is
            the noise).
        resolution_px: the rendered image's width and height.
        fov_deg: the rendered camera's vertical field of view; ``None``: the MJCF camera's ``fovy``.
        exposure_s: the rendered camera's shutter time; above 0 the frame averages sub-frame renders over it
            (motion blur), the last at the capture time.
    """

    noise: Annotated[float, Field(gt=0.0, le=100.0), Setting("m^2, rad^2", "R = r I on `[x y z yaw]`")] = 1.0e-4
    range_noise: Annotated[
        tuple[NonNegative, NonNegative, NonNegative],
        Setting(
            "m/m^2, m/m^2, rad/m^2",
            "`[across, depth, yaw]`: the sd grows by b r^2 with the range r to the car (added in variance to "
            "`noise`), fitted to the rendered camera (docs: the rendered camera); `[0, 0, 0]`: the paper's constant R",
        ),
    ] = RANGE_NOISE
    latency_s: Annotated[
        float,
        Field(ge=0.0, le=1.0),
        Setting("s", "frames arrive this late, stamped with their capture time"),
    ] = 0.0
    dropout_prob: Annotated[Probability, Setting("", "probability that a frame is lost")] = 0.0
    fov_half_angle_deg: Annotated[
        Annotated[float, Field(gt=0.0, lt=90.0)] | None,
        Setting("deg", "half-angle of the downward camera's view cone; none sees everywhere"),
    ] = None
    outlier_prob: Annotated[Probability, Setting("", "probability that a frame carries a gross error")] = 0.0
    outlier_m: Annotated[NonNegative, Setting("m", "size of that error (random horizontal direction)")] = 1.0
    outages: Annotated[
        tuple[tuple[NonNegative, NonNegative], ...],
        Setting("s", "`[from_s, until_s]` intervals in which every frame is lost"),
    ] = ()
    frame: Annotated[
        Literal["world", "body"],
        Setting(
            "",
            "`world`: the paper's shim (the car's absolute pose + noise); `body`: the car's pose relative to the "
            "quad's camera, turned into a world pose by the autopilot with its own state estimate",
        ),
    ] = "world"

    kind: Annotated[
        Literal["shim", "rendered"],
        Setting(
            "",
            "`shim`: the car's true pose plus noise; `rendered`: MuJoCo renders the down camera and OpenCV finds the "
            "AprilTag on the car's roof (the `[vision]` extra; `frame` is `body`)",
        ),
    ] = "shim"
    resolution_px: Annotated[
        tuple[Annotated[int, Field(ge=64, le=1920)], Annotated[int, Field(ge=48, le=1080)]],
        Setting("px", "`[width, height]` of a rendered frame"),
    ] = (640, 480)
    fov_deg: Annotated[
        Annotated[float, Field(gt=10.0, lt=170.0)] | None,
        Setting("deg", "a rendered frame's vertical field of view; none: the MJCF camera's `fovy` (90)"),
    ] = None
    exposure_s: Annotated[
        float,
        Field(ge=0.0, le=0.1),
        Setting("s", "a rendered frame's shutter time: above 0, sub-frame renders averaged over it (motion blur)"),
    ] = 0.0

    @model_validator(mode="before")
    @classmethod
    def _rendered_sees_relative(cls, data: Any) -> Any:
        """A rendered camera sees the car relative to itself: its frames are ``body`` frames."""
        if isinstance(data, dict) and data.get("kind") == "rendered":
            if data.get("frame", "body") != "body":
                raise ValueError("frame: a rendered camera sees the car relative to itself: use `body` (or leave it)")
            for key in ("fov_half_angle_deg", "outlier_prob"):
                if data.get(key) not in (None, 0, 0.0):
                    raise ValueError(f"{key}: a shim option; a rendered camera's view and errors are its image's")
            data = {**data, "frame": "body"}
        return data

    @field_validator("kind")
    @classmethod
    def _vision_installed(cls, kind: str) -> str:
        if kind == "rendered" and importlib.util.find_spec("cv2") is None:
            raise ValueError('`rendered` needs OpenCV, the [vision] extra: pip install -e ".[vision]"')
        return kind

    @field_validator("outages")
    @classmethod
    def _ordered(cls, outages: tuple[tuple[float, float], ...]) -> tuple[tuple[float, float], ...]:
        for i, (start, end) in enumerate(outages):
            if end <= start:
                raise ValueError(f"outage {i} must end after it starts: [{start}, {end}]")
        return outages


@dataclass(frozen=True, eq=False)
class Measurement:
    """One camera frame: ``z = [x, y, z, yaw]`` (world frame, or camera frame and relative heading in ``body``
    mode; yaw in (-pi, pi]) captured at ``t_capture``, and the truth about it (``outlier``: the camera injected
    a gross error), which stays on the plant's side."""

    t_capture: float
    t_delivered: float
    z: FloatArray
    outlier: bool = False
    covariance: FloatArray | None = None  # (4, 4) the camera's noise model's, in the frame's axes


@dataclass
class CameraStats:
    frames: int = 0
    delivered: int = 0
    dropped: int = 0
    out_of_view: int = 0  # the shim: outside the view cone; rendered: no marker found in the image
    outliers_injected: int = 0


class Camera:
    """The camera shim, a ``quadtrack.contracts.Sensor``: a frame of the car's pose every ``control_per_camera``
    control periods, from the truth at that instant."""

    def __init__(self, config: CameraConfig, rates: Rates, rng: np.random.Generator, target_height_m: float = 0.0):
        self.config = config
        self._target = np.array([0.0, 0.0, target_height_m])  # what it sees of the car: its fiducial, above it
        self._period = rates.control_per_camera * rates.control_dt
        self._every = rates.control_per_camera
        self._control_dt = rates.control_dt
        self._rng = rng
        self._cos_fov = (
            math.cos(math.radians(config.fov_half_angle_deg)) if config.fov_half_angle_deg is not None else None
        )
        self._queue: LatencyQueue[Measurement] = LatencyQueue(lambda m: m.t_delivered)
        self.stats = CameraStats()

    @property
    def next_sample_s(self) -> float:
        # the frame's control step times the control period: the same float as the loop's own clock
        return (self.stats.frames * self._every) * self._control_dt

    def in_view(self, truth: SensedTruth) -> bool:
        if self._cos_fov is None:
            return True
        ray = truth.car_position - truth.camera_position
        dist = float(np.linalg.norm(ray))
        axis = -truth.camera_rotation[:, 2]  # the camera looks along its -z
        return dist > 0 and float(axis @ ray) / dist >= self._cos_fov

    def read(self, t: float) -> Measurement | None:
        m = self._queue.pop(t)
        if m is not None:
            self.stats.delivered += 1
        return m

    def _draw(self) -> tuple[FloatArray, bool, bool, float]:
        """This frame's random numbers: the noise, whether it is dropped, whether it is an outlier and that
        outlier's direction. All are drawn for every frame, so that options do not shift the random stream."""
        noise = self._rng.normal(0.0, 1.0, MEAS_DIM)
        dropped = self._rng.random() < self.config.dropout_prob
        is_outlier = self._rng.random() < self.config.outlier_prob
        direction = self._rng.uniform(-math.pi, math.pi)
        return noise, dropped, is_outlier, direction

    def _lost(self, t: float, dropped: bool) -> bool:
        """Whether the frame at ``t`` is lost (dropped, or in a scripted outage), counted."""
        if dropped or any(start <= t < end for start, end in self.config.outages):
            self.stats.dropped += 1
            return True
        return False

    def sample(self, truth: SensedTruth) -> None:
        t = truth.t
        self.stats.frames += 1
        car_position, car_yaw = truth.car_position, truth.car_yaw
        unit_noise, dropped, is_outlier, direction = self._draw()
        if not self.in_view(truth):
            self.stats.out_of_view += 1
            return
        if self._lost(t, dropped):
            return
        c = self.config
        seen = car_position + self._target - truth.camera_position
        variance = frame_variance(c.noise, c.range_noise, float(np.linalg.norm(seen)))
        noise = unit_noise * np.sqrt(variance)
        z = np.empty(MEAS_DIM)
        if self.config.frame == "body":
            cam_pos, cam_rot = truth.camera_position, truth.camera_rotation
            z[MEAS_POS] = cam_rot.T @ (car_position - cam_pos) + noise[MEAS_POS]
            z[MEAS_YAW] = wrap_angle(car_yaw - float(truth.quad.rpy_rad[2]) + noise[MEAS_YAW])
        else:
            z[MEAS_POS] = car_position + noise[MEAS_POS]
            z[MEAS_YAW] = wrap_angle(car_yaw + noise[MEAS_YAW])
        if is_outlier:
            self.stats.outliers_injected += 1
            z[MEAS_POS] += self.config.outlier_m * np.array([math.cos(direction), math.sin(direction), 0.0])
        self._queue.push(Measurement(t, t + self.config.latency_s, z, is_outlier, np.diag(variance)))
