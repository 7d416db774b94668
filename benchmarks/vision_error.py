"""The rendered camera's errors against the truth (``camera.kind: rendered``, the ``[vision]`` extra), from static
renders of the quad above the car: over the camera's height above the marker (0.5-4 m) and the car's angle off the
optical axis, and over the relative speed with a shutter open for ``--exposure`` seconds (motion blur; an instant
shutter sees no speed). Each cell is ``--trials`` renders at random headings of quad and car and random tilts
(sd 3 degrees); the errors are those of the ``body`` frame delivered (the car's origin in the camera's frame, its
heading relative to the quad's). It fits the noise models sigma = a + b * range and a + b * range^2 (per axis,
position and yaw) by least squares over the cells, and prints the tables and the shim's noise for comparison.

    python benchmarks/vision_error.py [--trials 8] [--exposure 0.005]
"""

from __future__ import annotations

import argparse
import math
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import scipy.optimize

import quadtrack.components.rendered as vision
from quadtrack.components.shim import CameraConfig
from quadtrack.geometry import rpy_to_quat, wrap_angle
from quadtrack.paths import SCENARIOS
from quadtrack.scenario import load_scenario
from quadtrack.world.scene import World, load_model

HEIGHTS_M = (0.5, 1.0, 1.5, 2.0, 3.0, 4.0)  # the camera above the marker's surface
ANGLES_DEG = (0.0, 15.0, 30.0, 40.0)  # the marker's centre off the optical axis
SPEEDS_MPS = (0.0, 1.0, 2.0, 3.0)  # the car's speed relative to the quad, at the paper's height
SPEED_HEIGHT_M = 0.7  # the paper's: the quad 1 m above the car's origin, the camera 0.7 m above its roof
FIT_MIN_DETECTED = 0.75  # the noise models are fitted over the cells detected at least this often
TILT_SD_RAD = math.radians(3.0)


def camera(world: World, **keys: object) -> vision.RenderedCamera:
    config = CameraConfig(kind="rendered", **keys)  # type: ignore[arg-type]
    rates = load_scenario(SCENARIOS / "paper" / "straight_1.25.yaml").rates_hz.to_config()
    return vision.RenderedCamera(config, rates, np.random.default_rng(0), world)


def shot(
    world: World, cam: vision.RenderedCamera, rng: np.random.Generator, height: float, angle_deg: float, speed: float
) -> tuple[np.ndarray, float] | None:
    """One render: the errors [x y z yaw] of the frame (None: no frame), and the range to the marker."""
    mount = cam.mount
    quad_z = mount.height_m + height + 0.05  # the camera hangs 5 cm below the quad's centre
    yaw_q, yaw_c = rng.uniform(-math.pi, math.pi, 2)
    bearing = rng.uniform(-math.pi, math.pi)
    off = height * math.tan(math.radians(angle_deg))
    car = np.array([off * math.cos(bearing), off * math.sin(bearing), 0.0])
    roll, pitch = rng.normal(0.0, TILT_SD_RAD, 2)
    world.set_quad_pose(np.array([0.0, 0.0, quad_z]), rpy_to_quat(float(roll), float(pitch), float(yaw_q)))
    world.set_car_pose(car, yaw_c)
    world.set_car_velocity((speed * math.cos(yaw_c), speed * math.sin(yaw_c), 0.0), 0.0)
    cam._queue = type(cam._queue)(lambda m: m.t_delivered)  # a fresh queue: one frame per shot
    cam.detector._last = None  # no help from the previous shot
    sensed = world.sensed(cam.next_sample_s)
    cam.sample(sensed)
    m = cam.read(math.inf)
    ray = sensed.camera_rotation.T @ (sensed.car_position - sensed.camera_position)
    marker = sensed.car_position + np.array([0.0, 0.0, mount.height_m]) - sensed.camera_position
    if m is None:
        return None
    err = np.empty(4)
    err[0:3] = m.z[0:3] - ray
    err[3] = wrap_angle(float(m.z[3]) - (sensed.car_yaw - float(sensed.quad.rpy_rad[2])))
    return err, float(np.linalg.norm(marker))


def cell(world, cam, rng, trials, height, angle, speed=0.0):
    errs, ranges = [], []
    for _ in range(trials):
        got = shot(world, cam, rng, height, angle, speed)
        if got is not None:
            errs.append(got[0])
            ranges.append(got[1])
    e = np.array(errs).reshape(-1, 4)
    rms = np.sqrt(np.mean(e**2, axis=0)) if len(e) else np.full(4, np.nan)
    bias = np.mean(e, axis=0) if len(e) else np.full(4, np.nan)
    return len(e) / trials, rms, bias, float(np.mean(ranges)) if ranges else math.nan


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--trials", type=int, default=8)
    parser.add_argument("--exposure", type=float, default=0.005, help="shutter time (s) of the speed table")
    args = parser.parse_args()
    rng = np.random.default_rng(0)

    world = World(load_model(500))
    cam = camera(world)
    print(f"rendered camera 640x480, fovy 90 deg, marker {cam.mount.side_m:.2f} m; {args.trials} renders a cell")
    print("errors in mm (position, camera frame) and mrad (heading), RMS; detected: the fraction of frames found\n")
    print("| height m | off-axis deg | range m | detected | x | y | z (depth) | yaw mrad | bias z mm |")
    print("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    fit_rows = []
    for height in HEIGHTS_M:
        for angle in ANGLES_DEG:
            found, rms, bias, rng_m = cell(world, cam, rng, args.trials, height, angle)
            r = rms * [1e3, 1e3, 1e3, 1e3]
            print(
                f"| {height:g} | {angle:g} | {rng_m:.2f} | {found:.0%} | {r[0]:.1f} | {r[1]:.1f} | {r[2]:.1f} | "
                f"{r[3]:.1f} | {bias[2] * 1e3:+.1f} |"
            )
            if found >= FIT_MIN_DETECTED:
                fit_rows.append((rng_m, rms))
    ranges = np.array([row[0] for row in fit_rows])
    sigmas = np.array([row[1] for row in fit_rows])
    print(
        f"\nnoise models sigma = a + b r^p, a, b >= 0 by non-negative least squares over the cells detected "
        f"{FIT_MIN_DETECTED:.0%} of the time or more (r: the range to the marker, m; residual: RMS):\n"
    )
    print("| axis | p = 1 | residual | p = 2 | residual | p = 2 at 0.7 m (the paper's) | p = 2 at 2 m | p = 2 at 3 m |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for i, name in enumerate(("x mm", "y mm", "z (depth) mm", "yaw mrad")):
        row = []
        for power in (1, 2):
            design = np.column_stack([np.ones_like(ranges), ranges**power])
            (a, b), residual = scipy.optimize.nnls(design, sigmas[:, i] * 1e3)
            row.append((a, b, residual / math.sqrt(len(ranges))))
        (a1, b1, r1), (a2, b2, r2) = row
        print(
            f"| {name} | {a1:.1f} + {b1:.1f} r | {r1:.1f} | {a2:.1f} + {b2:.1f} r^2 | {r2:.1f} | "
            f"{a2 + b2 * 0.49:.1f} | {a2 + b2 * 4:.1f} | {a2 + b2 * 9:.1f} |"
        )
    shim = CameraConfig().noise
    print(
        f"\nthe shim (camera.noise {shim:g}): sd {math.sqrt(shim) * 1e3:.0f} mm on every axis and "
        f"{math.sqrt(shim) * 1e3:.0f} mrad of heading, at any range"
    )

    cam.close()
    world = World(load_model(500))
    blurred = camera(world, exposure_s=args.exposure)
    print(
        f"\nrelative speed, camera {SPEED_HEIGHT_M:g} m above the marker, on the axis, shutter "
        f"{args.exposure * 1e3:g} ms (the frame is stamped at the shutter's close):\n"
    )
    print("| speed m/s | detected | x | y | z | yaw mrad | |bias| mm |")
    print("| ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for speed in SPEEDS_MPS:
        found, rms, bias, _ = cell(world, blurred, rng, args.trials, SPEED_HEIGHT_M, 0.0, speed)
        r = rms * 1e3
        print(
            f"| {speed:g} | {found:.0%} | {r[0]:.1f} | {r[1]:.1f} | {r[2]:.1f} | {r[3]:.1f} | "
            f"{np.linalg.norm(bias[0:3]) * 1e3:.1f} |"
        )
    blurred.close()


if __name__ == "__main__":
    main()
