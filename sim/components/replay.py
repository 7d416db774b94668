"""A car that drives a recorded track (``car: {kind: replay, params: {path: FILE.csv}}``).

The file is a CSV with a header naming at least the columns ``t_s, x_m, y_m, yaw_rad`` (others are ignored), one
row per sample, time strictly increasing. The run's t = 0 is the track's first row; the track must last the run.
Between the rows the car moves along cubic splines through them (x, y and the unwrapped heading, each C2), so its
velocity, speed, yaw rate and acceleration are the splines' derivatives: smooth, with no step at a row. The car
stays on the flat ground (z = 0). A relative path is read from the scenario file's folder.

The replay is the truth: the MuJoCo body follows it and the metrics judge the flight against it. It shares no
code with an estimator's motion model.
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, ValidationInfo, field_validator

from quadtrack.contracts import CarContext, FloatArray
from quadtrack.geometry import wrap_angle

COLUMNS = ("t_s", "x_m", "y_m", "yaw_rad")
MIN_ROWS = 4  # a cubic spline through fewer is no spline


class TrackError(ValueError):
    """A track file that cannot be replayed; the message names the file and the line."""


@dataclass(frozen=True, eq=False)
class Track:
    """A recorded track: times from its first row (N,), positions x, y (N,), and the unwrapped heading (N,)."""

    t: FloatArray
    x: FloatArray
    y: FloatArray
    yaw: FloatArray

    @property
    def duration_s(self) -> float:
        return float(self.t[-1])


def read_track(path: str) -> Track:
    """The track in the CSV at ``path``; a ``TrackError`` naming the file and the line for anything wrong."""
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except OSError as exc:
        raise TrackError(f"{path}: cannot read the track ({exc.strerror or exc})") from None
    except (UnicodeDecodeError, csv.Error) as exc:
        raise TrackError(f"{path}: not a CSV file ({exc})") from None
    if not rows:
        raise TrackError(f"{path}: empty; a header naming {', '.join(COLUMNS)} and rows are needed")
    header = [h.strip() for h in rows[0]]
    missing = [c for c in COLUMNS if c not in header]
    if missing:
        raise TrackError(f"{path} line 1: no column {', '.join(missing)} (the header has {', '.join(header)})")
    where = [header.index(c) for c in COLUMNS]
    values = np.empty((len(rows) - 1, len(COLUMNS)))
    n = 0
    for line, row in enumerate(rows[1:], start=2):
        if not any(cell.strip() for cell in row):
            continue  # a blank line
        for j, (column, i) in enumerate(zip(COLUMNS, where, strict=True)):
            cell = row[i].strip() if i < len(row) else ""
            try:
                value = float(cell)
            except ValueError:
                raise TrackError(f"{path} line {line}: {column} {cell!r} is not a number") from None
            if not math.isfinite(value):
                raise TrackError(f"{path} line {line}: {column} must be finite, got {cell}")
            values[n, j] = value
        if n and values[n, 0] <= values[n - 1, 0]:
            raise TrackError(f"{path} line {line}: t_s must increase, got {values[n, 0]:g} after {values[n - 1, 0]:g}")
        n += 1
    if n < MIN_ROWS:
        raise TrackError(f"{path}: {n} rows; a track needs at least {MIN_ROWS}")
    values = values[:n]
    return Track(values[:, 0] - values[0, 0], values[:, 1].copy(), values[:, 2].copy(), np.unwrap(values[:, 3]))


def write_track(path: str, t: FloatArray, x: FloatArray, y: FloatArray, yaw: FloatArray) -> None:
    """Write a track file (``t_s, x_m, y_m, yaw_rad``) that ``read_track`` reads back exactly (repr floats)."""
    with open(path, "w", newline="") as f:
        out = csv.writer(f)
        out.writerow(COLUMNS)
        for row in zip(t, x, y, yaw, strict=True):
            out.writerow([repr(float(v)) for v in row])


def resolve(path: str, base_dir: str | None) -> str:
    """A params path as the replay reads it: relative paths from the scenario file's folder."""
    path = os.path.expanduser(path)
    return path if os.path.isabs(path) or base_dir is None else os.path.join(base_dir, path)


def lasts(track: Track, path: str, duration_s: float) -> None:
    """A ``TrackError`` unless the track lasts the run."""
    if track.duration_s < duration_s - 1e-9:
        raise TrackError(
            f"the track {path} lasts {track.duration_s:g} s, shorter than the run (duration_s {duration_s:g} s)"
        )


class ReplayParams(BaseModel):
    """The replay's parameters: the track file. Checked when the scenario loads (the file read, its columns,
    its time, and that it lasts the run)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    path: str

    @field_validator("path")
    @classmethod
    def _readable(cls, path: str, info: ValidationInfo) -> str:
        context: dict[str, Any] = info.context or {}
        if "duration_s" not in context:  # built, not loaded: the car checks it itself
            return path
        lasts(read_track(resolve(path, context.get("base_dir"))), path, float(context["duration_s"]))
        return path


class ReplayCar:
    """The car along a recorded track (a ``quadtrack.contracts.CarModel``), advanced at the physics rate."""

    def __init__(self, track: Track, physics_dt: float) -> None:
        from scipy.interpolate import CubicSpline  # only a replay needs it

        self.track = track
        self._spline = CubicSpline(track.t, np.column_stack([track.x, track.y, track.yaw]))
        self._d1 = self._spline.derivative(1)
        self._d2 = self._spline.derivative(2)
        self._dt = physics_dt
        self._steps = 0
        self._at(0.0)

    def _at(self, t: float) -> None:
        t = min(t, self.track.duration_s)
        p, v, a = self._spline(t), self._d1(t), self._d2(t)
        self._pose = (float(p[0]), float(p[1]), 0.0, float(p[2]))
        self._velocity = np.array([float(v[0]), float(v[1]), 0.0])
        self._speed = math.hypot(float(v[0]), float(v[1]))
        self._yaw_rate = float(v[2])
        self._accel = (float(v[0]) * float(a[0]) + float(v[1]) * float(a[1])) / self._speed if self._speed else 0.0

    @property
    def time(self) -> float:
        return self._steps * self._dt

    @property
    def position(self) -> FloatArray:
        return np.array(self._pose[0:3])

    @property
    def velocity(self) -> FloatArray:
        return self._velocity.copy()

    @property
    def yaw(self) -> float:
        return wrap_angle(self._pose[3])

    @property
    def speed(self) -> float:
        return self._speed

    @property
    def yaw_rate(self) -> float:
        return self._yaw_rate

    def pose(self) -> tuple[float, float, float, float]:
        return self._pose

    def advance(self, steps: int = 1) -> None:
        self._steps += steps
        self._at(self.time)

    def inputs_at(self, t: float) -> tuple[float, float]:
        """The track's yaw rate and acceleration at ``t`` (held at the track's end)."""
        t = min(max(t, 0.0), self.track.duration_s)
        v, a = self._d1(t), self._d2(t)
        speed = math.hypot(float(v[0]), float(v[1]))
        accel = (float(v[0]) * float(a[0]) + float(v[1]) * float(a[1])) / speed if speed else 0.0
        return float(v[2]), accel


def replay(context: CarContext, params: ReplayParams) -> ReplayCar:
    """The ``replay`` car model (entry point ``quadtrack.cars``)."""
    track = read_track(resolve(params.path, context.base_dir))
    if context.scenario is not None:
        lasts(track, params.path, float(context.scenario.duration_s))
    return ReplayCar(track, context.physics_dt)


replay.Params = ReplayParams  # type: ignore[attr-defined]
