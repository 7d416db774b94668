"""Air: the wind (mean, scheduled changes, seeded gusts) and the quadrotor's drag on its airspeed.

Drag acts on the airspeed v_a = R^T (v - w) in body axes, F_body = -(c1 * v_a + c2 * |v_a| * v_a) per axis
(linear and quadratic coefficients given per body axis), and is applied to the quad's centre of mass through
MuJoCo's ``xfrc_applied``, as RotorPy applies its drag (MuJoCo's own ``opt.wind`` feeds only its fluid model).
It is held over a control period (20 ms), against drag time constants m / c of 5-10 s.

Gusts are Dryden turbulence as MIL-F-8785C (and MIL-HDBK-1797) define it at low altitude: white noise through
the forming filters of the Dryden spectra, in the mean-wind axes (u along the mean wind's horizontal direction,
v across it to the left, w up; world x and y when the mean wind has no horizontal part), turned into the world
frame. With T = L / V per axis,

    H_u(s) = sigma_u sqrt(2 L_u / (pi V)) / (1 + T_u s)                        (first order)
    H_v(s) = sigma_v sqrt(L_v / (pi V)) (1 + sqrt(3) T_v s) / (1 + T_v s)^2      (second order; H_w alike)

whose one-sided spectra (rad/s) are Phi_u = sigma_u^2 (2 T_u / pi) / (1 + (T_u w)^2) and
Phi_v = sigma_v^2 (T_v / pi) (1 + 3 (T_v w)^2) / (1 + (T_v w)^2)^2, each integrating to sigma^2. The length
scales are the low-altitude ones (L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2, h in feet, at least 0.5 m);
V is the airspeed through the mean wind, at least 1 m/s (Dryden's time scale L / V has no meaning in hover). The
intensities sigma_u, sigma_v, sigma_w are the scenario's ``gust_sd_mps``.

Each axis is the cascade x1 = n / (1 + T s), x2 = x1 / (1 + T s), white noise n of intensity T (unit variance out,
whatever T), read as u = sqrt(2) x1 (H_u's shape) or v = sqrt(3) x1 + (1 - sqrt(3)) x2 (= (1 + sqrt(3) T s) x2,
H_v's shape), times sigma. It is discretized exactly over a control period (``dryden_step_matrices``: the
transition e^{A dt} and the covariance of the noise it integrates, in closed form, functions of dt / T only), so
the samples have the continuous process's statistics whatever the period, and started from its stationary
distribution, which does not depend on T: a change of airspeed or altitude changes the correlation, never the
spread. ``gust_model: first_order`` reads every axis as u (a first-order Gauss-Markov process per axis with its
axis's length scale: Dryden's longitudinal spectrum on all three, what the gusts were before).
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, field_validator

from quadtrack.geometry import FloatArray, quat_to_matrix
from quadtrack.section import Finite, NonNegative, Positive, Section
from quadtrack.settings import Setting

FEET_PER_M = 1.0 / 0.3048
MIN_GUST_SPEED_MPS = 1.0
MIN_GUST_ALTITUDE_M = 0.5
SQRT2, SQRT3 = math.sqrt(2.0), math.sqrt(3.0)
# the stationary covariance of the cascade (x1, x2) driven by noise of intensity T: T-free
DRYDEN_STATIONARY = np.array([[0.5, 0.25], [0.25, 0.25]])
# the outputs as rows on (x1, x2): u (first order), v and w (second order); each has unit stationary variance
FIRST_ORDER_OUT = np.array([SQRT2, 0.0])
SECOND_ORDER_OUT = np.array([SQRT3, 1.0 - SQRT3])
GustModel = Literal["dryden", "first_order"]
Vector = tuple[Finite, Finite, Finite]
NonNegativeVector = tuple[NonNegative, NonNegative, NonNegative]
PositiveVector = tuple[Positive, Positive, Positive]


class WindChange(Section):
    """From ``from_s`` on, the mean wind is ``mean_mps`` (a step: a gust front, leaving a building's lee)."""

    from_s: Annotated[float, Field(ge=0.0), Setting("s", "from this time on the mean wind is `mean_mps`")]
    mean_mps: Annotated[Vector, Setting("m/s", "the new mean wind, world frame")]


class WindConfig(Section):
    """The wind in the world frame: a steady mean, scheduled changes of it, and turbulence."""

    mean_mps: Annotated[Vector, Setting("m/s", "steady wind, world frame")] = (0.0, 0.0, 0.0)
    gust_sd_mps: Annotated[
        NonNegativeVector,
        Setting(
            "m/s",
            "turbulence standard deviations sigma_u, sigma_v, sigma_w in the mean-wind axes: u along the mean "
            "wind's horizontal direction (world x without one), v across it, w vertical (seeded)",
        ),
    ] = (0.0, 0.0, 0.0)
    gust_model: Annotated[
        GustModel,
        Setting(
            "",
            "`dryden`: MIL-F-8785C's low-altitude forming filters, u first order, v and w second order; "
            "`first_order`: a first-order Gauss-Markov process on each axis (Dryden's u spectrum on all three)",
        ),
    ] = "dryden"
    changes: Annotated[tuple[WindChange, ...], Setting("", "steps of the mean wind, in time order")] = ()

    @field_validator("changes")
    @classmethod
    def _in_order(cls, changes: tuple[WindChange, ...]) -> tuple[WindChange, ...]:
        for i in range(1, len(changes)):
            if changes[i].from_s <= changes[i - 1].from_s:
                raise ValueError(f"from_s must increase: change {i} starts at {changes[i].from_s} s")
        return changes


class DragConfig(Section):
    """Drag coefficients per body axis (x, y, z): linear in airspeed (N per m/s) and quadratic (N per (m/s)^2)."""

    linear_nspm: Annotated[
        NonNegativeVector,
        Setting("N/(m/s)", "drag per body axis, linear in airspeed (v - wind)"),
    ] = (0.0, 0.0, 0.0)
    quadratic_nspm2: Annotated[
        NonNegativeVector,
        Setting("N/(m/s)^2", "drag per body axis, quadratic in airspeed"),
    ] = (0.0, 0.0, 0.0)


class Occluder(Section):
    """A box that hides what is behind it from the rendered down camera (a bridge, a gantry, a tree's crown): a
    static visual geom of the world, added at load time (``quadtrack.world.scene.add_occluders``). It is drawn only:
    nothing collides with it, so the car drives through it and a quad whose path crosses it flies through it."""

    centre_m: Annotated[Vector, Setting("m", "the box's centre, world frame")]
    size_m: Annotated[
        PositiveVector,
        Setting("m", "the box's full length (along its own x, `yaw_deg` from world x), width and height"),
    ]
    yaw_deg: Annotated[Finite, Setting("deg", "the box's heading: its x axis from world x, about world z")] = 0.0


class WorldConfig(Section):
    """The world the quad flies in (the scenario's ``world`` section): its air, and boxes that hide the car from
    the rendered camera; the default is still air, no drag and nothing in the way."""

    wind: WindConfig = WindConfig()
    drag: DragConfig = DragConfig()
    occluders: Annotated[
        tuple[Occluder, ...],
        Setting(
            "",
            "boxes that hide the car from the rendered down camera (`camera.kind: rendered`; the shim sees through "
            "them), drawn only: nothing collides with them, the quad flies through one in its way",
        ),
    ] = ()

    @property
    def still(self) -> bool:
        """Still air and no drag (no ``Air`` is made for the run); the occluders are not air."""
        w, d = self.wind, self.drag
        return not (any(w.mean_mps) or any(w.gust_sd_mps) or w.changes or any(d.linear_nspm) or any(d.quadratic_nspm2))

    @property
    def unobstructed(self) -> bool:
        """Nothing hides the car: no occluders (the paper's world has none)."""
        return not self.occluders


def dryden_length_scales(altitude_m: float) -> FloatArray:
    """Dryden's low-altitude turbulence length scales (m) for the u, v and w axes (MIL-F-8785C: L_w = h,
    L_u = L_v = h / (0.177 + 0.000823 h)^1.2 with h in feet), at an altitude of at least 0.5 m."""
    h = max(altitude_m, MIN_GUST_ALTITUDE_M) * FEET_PER_M
    horizontal = h / (0.177 + 0.000823 * h) ** 1.2 / FEET_PER_M
    return np.array([horizontal, horizontal, h / FEET_PER_M])


def dryden_psd(frequency_hz: FloatArray, sd: float, length_m: float, airspeed_mps: float, axis: str) -> FloatArray:
    """The Dryden spectrum of one axis (``axis`` "u" longitudinal, "v" or "w" lateral/vertical) in the time
    domain, one-sided per Hz (what ``scipy.signal.welch`` estimates): 2 pi Phi(2 pi f), Phi per rad/s."""
    t = length_m / airspeed_mps
    tw2 = (2.0 * math.pi * np.asarray(frequency_hz, dtype=float) * t) ** 2
    if axis == "u":
        per_rad: FloatArray = sd * sd * 2.0 * t / math.pi / (1.0 + tw2)
    else:
        per_rad = sd * sd * t / math.pi * (1.0 + 3.0 * tw2) / (1.0 + tw2) ** 2
    return 2.0 * math.pi * per_rad


def _exp_tail(x: FloatArray, first: int) -> FloatArray:
    """sum_{k >= first} x^k / k! = e^x - (1 + x + ... + x^(first-1) / (first-1)!), without the cancellation of the
    difference for small x (a series to 22 terms below x = 1, the difference above)."""
    term = x**first / math.factorial(first)
    series = term.copy()
    for k in range(first + 1, first + 22):
        term = term * x / k
        series = series + term
    head = sum(x**k / math.factorial(k) for k in range(first))
    result: FloatArray = np.where(x < 1.0, series, np.exp(x) - head)
    return result


def dryden_step_matrices(a: float | FloatArray) -> tuple[FloatArray, FloatArray]:
    """The exact discretization over a step of ``a`` = dt / T (scalar or one per axis) of the cascade
    x1' = (n - x1) / T, x2' = (x1 - x2) / T with n white of intensity T: the transition e^{A dt} =
    e^{-a} [[1, 0], [a, 1]] and the covariance of the noise a step integrates, int_0^a e^{-2s} [[1, s], [s, s^2]] ds,
    in closed form (shapes (..., 2, 2))."""
    a = np.asarray(a, dtype=float)[..., None, None]
    e = np.exp(-a)
    e2 = e * e
    one = np.ones_like(a)
    transition = e * np.concatenate([np.concatenate([one, 0.0 * one], -1), np.concatenate([a, one], -1)], -2)
    q11 = -0.5 * np.expm1(-2.0 * a)
    q12 = 0.25 * e2 * _exp_tail(2.0 * a, 2)
    q22 = 0.25 * e2 * _exp_tail(2.0 * a, 3)
    noise = np.concatenate([np.concatenate([q11, q12], -1), np.concatenate([q12, q22], -1)], -2)
    return transition, noise


def mean_wind_axes(mean_mps: FloatArray) -> FloatArray:
    """Columns u, v, w of the mean-wind axes in the world frame: u along the mean wind's horizontal direction
    (world x when it has none), v across it to the left, w up."""
    horizontal = math.hypot(float(mean_mps[0]), float(mean_mps[1]))
    if horizontal < 1e-9:
        return np.eye(3)
    c, s = float(mean_mps[0]) / horizontal, float(mean_mps[1]) / horizontal
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _cholesky_2x2(cov: FloatArray) -> FloatArray:
    """Lower Cholesky factors of 2x2 covariances (..., 2, 2), the second pivot floored at zero (a step so short
    that its noise is rounded to rank one)."""
    out = np.zeros_like(cov)
    l11 = np.sqrt(cov[..., 0, 0])
    l21 = np.divide(cov[..., 1, 0], l11, out=np.zeros_like(l11), where=l11 > 0.0)
    out[..., 0, 0], out[..., 1, 0] = l11, l21
    out[..., 1, 1] = np.sqrt(np.maximum(cov[..., 1, 1] - l21 * l21, 0.0))
    return out


class Gusts:
    """Turbulence on the u, v, w axes with standard deviations ``sd`` (m/s), drawn from ``rng``: per axis the
    cascade of two first-order lags, advanced by ``dryden_step_matrices``, read through ``outputs`` (rows on
    (x1, x2): Dryden's u, v, w shapes, or u's on every axis for the first-order model); started from its
    stationary distribution."""

    def __init__(self, sd: FloatArray, model: GustModel, rng: np.random.Generator) -> None:
        self.sd = np.asarray(sd, dtype=float)
        self._rng = rng
        second = FIRST_ORDER_OUT if model == "first_order" else SECOND_ORDER_OUT
        self.outputs = np.array([FIRST_ORDER_OUT, second, second])
        self._out1, self._out2 = self.sd * self.outputs[:, 0], self.sd * self.outputs[:, 1]
        start = rng.standard_normal((2, 3))
        chol = np.linalg.cholesky(DRYDEN_STATIONARY)
        self._x1 = chol[0, 0] * start[0]  # (u, v, w)
        self._x2 = chol[1, 0] * start[0] + chol[1, 1] * start[1]
        self._key: tuple[float, ...] = ()
        self._decay = self._ramp = self._l11 = self._l21 = self._l22 = np.zeros(3)

    @property
    def state(self) -> FloatArray:
        """(x1, x2) of each axis, (3, 2)."""
        return np.stack([self._x1, self._x2], axis=1)

    @property
    def value(self) -> FloatArray:
        """u, v, w (m/s)."""
        result: FloatArray = self._out1 * self._x1 + self._out2 * self._x2
        return result

    def step(self, dt: float, airspeed_mps: float, lengths_m: FloatArray) -> FloatArray:
        """Advance by ``dt`` at airspeed ``airspeed_mps`` through length scales ``lengths_m`` (u, v, w)."""
        a = dt * airspeed_mps / np.asarray(lengths_m, dtype=float)
        key = tuple(a.tolist())
        if key != self._key:  # the same airspeed and altitude (hover at the floor): the same matrices
            transition, noise = dryden_step_matrices(a)
            chol = _cholesky_2x2(noise)
            self._decay, self._ramp = transition[:, 0, 0], transition[:, 1, 0]
            self._l11, self._l21, self._l22 = chol[:, 0, 0], chol[:, 1, 0], chol[:, 1, 1]
            self._key = key
        n = self._rng.standard_normal((2, 3))
        x1 = self._x1
        self._x1 = self._decay * x1 + self._l11 * n[0]
        self._x2 = self._ramp * x1 + self._decay * self._x2 + self._l21 * n[0] + self._l22 * n[1]
        return self.value


class Air:
    """The wind and the drag of one run, gusts drawn from ``rng``."""

    def __init__(self, config: WorldConfig, rng: np.random.Generator) -> None:
        self.config = config
        self._sd = np.array(config.wind.gust_sd_mps, dtype=float)
        self._gusty = bool(self._sd.any())
        self._gusts = Gusts(self._sd, config.wind.gust_model, rng)  # from the stationary distribution
        self._c1 = np.array(config.drag.linear_nspm, dtype=float)
        self._c2 = np.array(config.drag.quadratic_nspm2, dtype=float)
        # the mean wind from each start time on, with its axes (u, v, w as columns, world frame)
        means = [(0.0, np.array(config.wind.mean_mps, dtype=float))]
        means += [(c.from_s, np.array(c.mean_mps, dtype=float)) for c in config.wind.changes]
        self._means = [(start, mean, mean_wind_axes(mean)) for start, mean in means]
        mean, axes = self._mean_and_axes(0.0)
        self.wind = mean + axes @ self._gusts.value

    def _mean_and_axes(self, t: float) -> tuple[FloatArray, FloatArray]:
        _, mean, axes = self._means[0]
        for start, value, value_axes in self._means[1:]:
            if t >= start:
                mean, axes = value, value_axes
        return mean, axes

    def mean_at(self, t: float) -> FloatArray:
        return self._mean_and_axes(t)[0].copy()

    def advance(self, t: float, dt: float, position_m: FloatArray, velocity_mps: FloatArray) -> FloatArray:
        """Move the gusts on by ``dt`` and return the wind (3,) at time ``t``, world frame: the mean, plus the
        gusts (u, v, w) turned from the mean wind's axes."""
        mean, axes = self._mean_and_axes(t)
        if self._gusty:
            va = velocity_mps - mean
            speed = max(math.sqrt(float(va @ va)), MIN_GUST_SPEED_MPS)
            gusts = self._gusts.step(dt, speed, dryden_length_scales(float(position_m[2])))
            self.wind = mean + axes @ gusts
        else:
            self.wind = mean.copy()
        return self.wind

    def drag_force(self, velocity_mps: FloatArray, quat_wxyz: FloatArray) -> FloatArray:
        """The drag (N, world frame) on a quad moving at ``velocity_mps`` through the current wind."""
        rot = quat_to_matrix(quat_wxyz)
        airspeed = rot.T @ (velocity_mps - self.wind)
        force_body = -(self._c1 * airspeed + self._c2 * np.abs(airspeed) * airspeed)
        result: FloatArray = rot @ force_body
        return result
