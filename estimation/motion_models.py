"""Motion models of the car, passed to the filters as functions.

World frame z up (the paper's eq. 3 is written in NED, but it has no vertical dynamics: z is carried
unchanged, so the conversion is only the sign convention of z and leaves every equation as written).

Two state layouts, both 1-D numpy arrays, read through the named indices below:

- the paper's 5-state unicycle ``[x, y, z, yaw, v]`` (eqs. 2-3), inputs ``u = [yaw_rate, accel]``;
- the 7-state layout ``[x, y, z, yaw, v, yaw_rate, accel]``, which carries the inputs as states; its family of
  models (``MODELS``: constant velocity, constant turn, constant acceleration, both) holds the ones a model
  lacks at zero, so that an IMM can mix them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from quadtrack.contracts import CarLimits
from quadtrack.geometry import FloatArray

POS = slice(0, 3)
X, Y, Z, YAW, SPEED, YAW_RATE, ACCEL = range(7)
PAPER_DIM = 5
CTRA_DIM = 7
MEAS_DIM = 4  # [x, y, z, yaw]: position and heading, not speed (eqs. 7-8)
MEASURED = slice(X, YAW + 1)  # the state components the camera measures, in measurement order
MEAS_YAW = 3  # heading's place in the measurement [x, y, z, yaw]
U_YAW_RATE, U_ACCEL = 0, 1  # the inputs u = [u1, u2] of eq. 3


def limited_inputs(limits: CarLimits, speed: float, yaw_rate: float, accel: float) -> tuple[float, float]:
    """The inputs a car with these limits can carry out at ``speed``: at 0 it waits (it does not reverse nor
    turn on the spot), at its top speed it does not accelerate, and its lateral acceleration v |yaw rate| is at
    most the limit."""
    if speed <= 0.0 and accel <= 0.0:
        return 0.0, 0.0
    if speed >= limits.max_speed_mps and accel > 0.0:
        accel = 0.0
    if limits.max_lateral_accel_mps2 is not None and speed > 0.0:
        bound = limits.max_lateral_accel_mps2 / speed
        yaw_rate = min(bound, max(-bound, yaw_rate))
    return yaw_rate, accel


def unicycle_arc(
    x: float,
    y: float,
    z: float,
    yaw: float,
    v: float,
    yaw_rate: float,
    accel: float,
    dt: float,
    max_speed: float = math.inf,
) -> tuple[float, float, float, float, float]:
    """One step of eq. 3 with constant inputs, on plain floats (the ground truth runs it at the physics rate).

    Exact for constant speed (an arc, or a line when the yaw rate is 0); with acceleration the arc uses the
    mean speed over the step, which is exact to third order in ``dt``. Speed is held in [0, ``max_speed``] (the
    car stops, it does not reverse; a negative speed, as an estimate may have, counts as standing still).
    """
    v = max(0.0, v)
    v_end = v + accel * dt
    if v_end < 0.0:  # it stops inside the step
        distance = 0.5 * v * (v / -accel) if accel < 0.0 else 0.0
        v_end = 0.0
    elif v_end > max_speed:  # it reaches its top speed inside the step
        t_top = (max_speed - v) / accel if accel > 0.0 else 0.0
        distance = 0.5 * (v + max_speed) * t_top + max_speed * (dt - t_top)
        v_end = max_speed
    else:
        distance = 0.5 * (v + v_end) * dt
    dyaw = yaw_rate * dt
    chord = distance * math.sin(0.5 * dyaw) / (0.5 * dyaw) if abs(dyaw) > 1e-9 else distance
    mid = yaw + 0.5 * dyaw
    return x + chord * math.cos(mid), y + chord * math.sin(mid), z, yaw + dyaw, v_end


def measurement_matrix(dim: int) -> FloatArray:
    """H of eq. 8, extended with zero columns for the 7-state layout."""
    h = np.zeros((MEAS_DIM, dim))
    h[0, X] = h[1, Y] = h[2, Z] = h[3, YAW] = 1.0
    return h


def unicycle_f(x: FloatArray, dt: float, u: FloatArray | None = None) -> FloatArray:
    """Eq. 3: the paper's discrete unicycle on ``[x y z yaw v]``; ``u = [yaw_rate, accel]`` or zero."""
    out = x.copy()
    c, s = math.cos(x[YAW]), math.sin(x[YAW])
    out[X] += x[SPEED] * c * dt
    out[Y] += x[SPEED] * s * dt
    if u is not None:
        out[YAW] += u[U_YAW_RATE] * dt
        out[SPEED] += u[U_ACCEL] * dt
    return out


def unicycle_jacobian(x: FloatArray, dt: float) -> FloatArray:
    """Eq. 6: the Jacobian of eq. 3 with respect to the state."""
    f = np.eye(PAPER_DIM)
    c, s = math.cos(x[YAW]), math.sin(x[YAW])
    f[X, YAW] = -x[SPEED] * s * dt
    f[X, SPEED] = c * dt
    f[Y, YAW] = x[SPEED] * c * dt
    f[Y, SPEED] = s * dt
    return f


@dataclass(frozen=True)
class TurnAccelModel:
    """One motion model of the 7-state family: the turn rate and the acceleration are either states (held
    constant over a step, driven by their process noise) or held at zero.

    ``cv``: neither (constant velocity and heading); ``ct``: a constant turn; ``ca``: a constant acceleration
    along the heading; ``ctra``: both. Discretized at the step's midpoint (heading and speed at ``dt / 2``),
    which is second order in ``dt``, so a step may span a whole camera interval.
    """

    name: str
    turn: bool
    accel: bool

    def f(self, x: FloatArray, dt: float, u: FloatArray | None = None) -> FloatArray:
        """The state ``dt`` later (``u`` is ignored: the inputs are states or zero)."""
        out = x.copy()
        rate = float(x[YAW_RATE]) if self.turn else 0.0
        acc = float(x[ACCEL]) if self.accel else 0.0
        heading = float(x[YAW]) + 0.5 * rate * dt
        speed = float(x[SPEED]) + 0.5 * acc * dt
        out[X] += speed * dt * math.cos(heading)
        out[Y] += speed * dt * math.sin(heading)
        out[YAW] += rate * dt
        out[SPEED] += acc * dt
        out[YAW_RATE] = rate
        out[ACCEL] = acc
        return out

    def jacobian(self, x: FloatArray, dt: float) -> FloatArray:
        rate = float(x[YAW_RATE]) if self.turn else 0.0
        acc = float(x[ACCEL]) if self.accel else 0.0
        heading = float(x[YAW]) + 0.5 * rate * dt
        speed = float(x[SPEED]) + 0.5 * acc * dt
        c, s = math.cos(heading), math.sin(heading)
        f = np.eye(CTRA_DIM)
        f[X, YAW], f[Y, YAW] = -speed * dt * s, speed * dt * c
        f[X, SPEED], f[Y, SPEED] = dt * c, dt * s
        if self.turn:
            f[X, YAW_RATE], f[Y, YAW_RATE] = -0.5 * dt * speed * dt * s, 0.5 * dt * speed * dt * c
            f[YAW, YAW_RATE] = dt
        else:
            f[YAW_RATE, YAW_RATE] = 0.0
        if self.accel:
            f[X, ACCEL], f[Y, ACCEL] = 0.5 * dt * dt * c, 0.5 * dt * dt * s
            f[SPEED, ACCEL] = dt
        else:
            f[ACCEL, ACCEL] = 0.0
        return f


MODELS = {
    "cv": TurnAccelModel("cv", turn=False, accel=False),
    "ct": TurnAccelModel("ct", turn=True, accel=False),
    "ca": TurnAccelModel("ca", turn=False, accel=True),
    "ctra": TurnAccelModel("ctra", turn=True, accel=True),
}


@dataclass(frozen=True)
class ManeuverNoise:
    """Process noise for what the model does not know, as continuous-time spectral densities.

    Attributes:
        yaw_rad2_per_s: unknown yaw rate (paper model) or yaw-rate noise (rad^2/s per s of time).
        speed_m2_per_s3: unknown acceleration (paper model) as a random walk of speed (m^2/s^3).
        yaw_rate_rad2_per_s3: random walk of the turn rate (7-state model).
        accel_m2_per_s5: random walk of the acceleration (7-state model).
    """

    yaw_rad2_per_s: float = 0.0
    speed_m2_per_s3: float = 0.0
    yaw_rate_rad2_per_s3: float = 0.0
    accel_m2_per_s5: float = 0.0


# the components eq. 3's process noise q drives: the car drives on flat ground, so not its height z
DRIVEN = np.array([X, Y, YAW, SPEED])


def process_noise(dim: int, base: float, maneuver: ManeuverNoise, dt: float, frame_drift: float = 0.0) -> FloatArray:
    """Discrete Q for one step: ``base * I`` on ``[x y yaw v]``, ``frame_drift * I`` on ``[x y z]``, plus the
    maneuver densities times ``dt``.

    ``base`` is the scenario's car process noise (the paper's Q = q I per control period, on eq. 3's states: the
    car drives on flat ground, its height has no process noise and is known from the frames, which measure it
    with their noise, eq. 8); ``frame_drift`` the increments of the frame the car is seen in (the quad's own
    drifting state moves the car it sees in x, y and z alike).
    """
    q = np.zeros((dim, dim))
    q[DRIVEN, DRIVEN] = base
    q[X, X] += frame_drift
    q[Y, Y] += frame_drift
    q[Z, Z] += frame_drift
    q[YAW, YAW] += maneuver.yaw_rad2_per_s * dt
    q[SPEED, SPEED] += maneuver.speed_m2_per_s3 * dt
    if dim == CTRA_DIM:
        q[YAW_RATE, YAW_RATE] += maneuver.yaw_rate_rad2_per_s3 * dt
        q[ACCEL, ACCEL] += maneuver.accel_m2_per_s5 * dt
    return q


def extrapolate(
    x: FloatArray, times: FloatArray, decay_s: float | None = None
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Noise-free extrapolation of a 5- or 7-state at ``times`` (s from now, increasing, >= 0).

    Returns positions (N, 3), velocities (N, 3) and headings (N,). With the 7-state layout the turn rate and
    acceleration are held (a constant-turn arc), or, with ``decay_s``, decay to zero with that time constant
    (the Singer model of a maneuver: a driver's inputs return to zero, so their expected value decays);
    speed never goes below zero. Each interval between successive times is an arc of the mean speed (exact
    at constant speed and turn, third order otherwise); intervals longer than 0.05 s are subdivided.
    """
    times = np.asarray(times, dtype=float)
    n = times.size
    yaw_rate = float(x[YAW_RATE]) if x.shape[0] == CTRA_DIM else 0.0
    accel = float(x[ACCEL]) if x.shape[0] == CTRA_DIM else 0.0
    yaw0, v0 = float(x[YAW]), float(x[SPEED])
    grid = np.empty(n + 1)
    grid[0] = 0.0
    grid[1:] = times
    h = grid[1:] - grid[:-1]
    coarse = bool(n) and float(h.max()) > 0.05
    if coarse:  # subdivide long intervals so the mean-speed arc stays accurate
        steps = math.ceil(float(times[-1]) / 0.02)
        grid = np.union1d(np.arange(steps + 1) * (float(times[-1]) / steps), grid)
        h = np.diff(grid)
    # the integral of the inputs' profile from 0 to t: t (held) or T (1 - exp(-t / T)) (decaying)
    held = grid if decay_s is None else decay_s * -np.expm1(-grid / decay_s)
    speed = np.maximum(0.0, v0 + accel * held)
    heading = yaw0 + yaw_rate * held
    chord = 0.5 * (speed[1:] + speed[:-1]) * h
    mid_heading = 0.5 * (heading[1:] + heading[:-1])
    if yaw_rate != 0.0:  # the arc's chord: sin(dyaw / 2) / (dyaw / 2) of its length
        half = 0.5 * (heading[1:] - heading[:-1])
        chord *= np.divide(np.sin(half), half, out=np.ones_like(half), where=half != 0.0)
    px = np.cumsum(chord * np.cos(mid_heading))
    py = np.cumsum(chord * np.sin(mid_heading))
    if coarse:
        keep = np.searchsorted(grid, times)
        px, py = px[keep - 1], py[keep - 1]
        yaw, v = heading[keep], speed[keep]
    else:
        yaw, v = heading[1:], speed[1:]
    pos = np.empty((n, 3))
    pos[:, 0] = x[X] + px
    pos[:, 1] = x[Y] + py
    pos[:, 2] = x[Z]
    vel = np.zeros((n, 3))
    vel[:, 0] = v * np.cos(yaw)
    vel[:, 1] = v * np.sin(yaw)
    return pos, vel, yaw
