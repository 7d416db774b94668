"""Predictors of the car's future trajectory for the MPC's reference.

- ``PolynomialPredictor``: the paper's regularized polynomial fit (eq. 12) to the last EKF positions,
  solved in closed form per axis.
- ``ModelPredictor``: the estimator's own noise-free extrapolation (constant velocity, turn or acceleration);
  with the car's future inputs known (``estimator.inputs: known``, the paper's setting) it integrates those.

Both return a ``Prediction`` for an array of future times; the polynomial one falls back to the model
extrapolation when its window cannot support a fit, and says so in ``Prediction.source``.

What each reads of an estimate (``CarEstimate.layout``, declared in ``needs``): the model predictor the state's
``x y z yaw v`` and, when the layout has them, ``w`` (heading rate) and ``a`` (acceleration), whatever their
order; the known-inputs one ``yaw v`` (and the position); the polynomial one the position alone (before its window
fills it extrapolates with the model, or at the estimate's constant velocity when the state has no ``yaw v``).
An estimate that lacks what a predictor reads is refused at its first step (``IncompatibleEstimate``), never read
by position as another layout.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Annotated, Literal

import numpy as np

from quadtrack.contracts import (
    CTRA_LAYOUT,
    PAPER_LAYOUT,
    UNLIMITED,
    CarEstimate,
    CarLimits,
    IncompatibleEstimate,
    Prediction,
    Predictor,
)
from quadtrack.estimation.estimator import InputsFn
from quadtrack.estimation.motion_models import SPEED, YAW, extrapolate, limited_inputs, unicycle_arc
from quadtrack.geometry import FloatArray
from quadtrack.settings import Setting

Source = Literal["polynomial", "model"]


@dataclass(frozen=True)
class PredictorConfig:
    """Which predictor makes the MPC's reference, and the polynomial's parameters (eq. 12); each setting states
    its unit, meaning and bounds on its field (``quadtrack.settings``). ``r`` 2 penalizes the acceleration, the
    paper's choice."""

    kind: Annotated[
        Source,
        Setting("", "`model` (the estimator's own extrapolation) or `polynomial` (eq. 12)"),
    ] = "model"
    order: Annotated[int, Setting("", "polynomial order n", ge=0, le=8)] = 2
    window_s: Annotated[float, Setting("s", "fitted history L", gt=0, le=10)] = 1.0
    lam: Annotated[float, Setting("", "regularization lambda (physical time units)", ge=0, le=1e6)] = 1.0e-4
    r: Annotated[int, Setting("", "penalized derivative", ge=0, le=4)] = 2
    maneuver_decay_s: Annotated[
        float | None,
        Setting(
            "s",
            "the model predictor lets the turn rate and acceleration fade with this time constant (Singer); none "
            "holds them",
            gt=0,
            le=100,
        ),
    ] = None

    def __post_init__(self) -> None:
        if self.order < 0 or self.r < 0 or self.lam < 0 or self.window_s <= 0:
            raise ValueError("order, r and lam must be >= 0 and window_s > 0")


class _Reader:
    """Reads an estimate's state by its layout's names as the motion models' ``[x y z yaw v]`` or ``[x y z yaw v
    w a]`` (``estimation.models.extrapolate``): a state of either layout as it is, another one reordered (a
    missing ``w`` or ``a`` is 0, a state with neither is read as the 5-state)."""

    def __init__(self, layout: tuple[str, ...]) -> None:
        self.layout = layout
        self.same = layout in (PAPER_LAYOUT, CTRA_LAYOUT)
        extra = [name for name in ("w", "a") if name in layout]
        names = CTRA_LAYOUT if extra else PAPER_LAYOUT
        self._take = np.array([layout.index(n) for n in names if n in layout], dtype=np.intp)
        self._put = np.array([i for i, n in enumerate(names) if n in layout], dtype=np.intp)
        self._dim = len(names)
        self._src: FloatArray | None = None
        self._out: FloatArray | None = None

    def read(self, x: FloatArray) -> FloatArray:
        """``x`` in the models' layout (the same array for a model layout; the last conversion reused)."""
        if self.same:
            return x
        if x is self._src and self._out is not None:
            return self._out
        out = np.zeros(self._dim)
        out[self._put] = np.asarray(x, dtype=float)[self._take]
        self._src, self._out = x, out
        return out


class ModelPredictor:
    """Extrapolates the latest estimate with its own motion model (its state layout says which), the turn rate
    and acceleration fading with ``decay_s`` if given.

    It reads the state's ``x y z yaw v`` (``needs``) and its ``w`` and ``a`` when the layout has them; an estimate
    without them is refused at the first step it is observed (``IncompatibleEstimate``), or, when the polynomial
    predictor falls back on it (``strict=False``), extrapolated at its constant velocity.

    Between frames every estimate is the same posterior carried forward, so the path is extrapolated from that
    posterior once, over a grid of the horizon's step reaching a few camera periods ahead, and each step reads
    its horizon off the grid (the model's motion composes: carrying the posterior to now and then over the
    horizon is the same path, exactly at constant speed, to third order in the step with acceleration). A fading
    maneuver (``decay_s``) fades from now, so it is extrapolated from the estimate at every step.
    """

    GRID_STEPS = 64  # grid points beyond the horizon made at once (a camera period is 5 control steps)
    needs: tuple[str, ...] = PAPER_LAYOUT  # what it reads of an estimate's state (CarEstimate.layout)

    def __init__(self, decay_s: float | None = None, strict: bool = True) -> None:
        self._decay = decay_s
        self._strict = strict
        self._last: CarEstimate | None = None
        self._grid: tuple[FloatArray, float, FloatArray, FloatArray, FloatArray] | None = None  # x, h, pos, vel, yaw
        self._reader: _Reader | None = None  # None: the state has no [x y z yaw v] (strict=False: constant velocity)
        self._seen: tuple[object, int] | None = None  # the (layout, state size) the reader was made for

    def observe(self, estimate: CarEstimate) -> None:
        seen = (estimate.layout, int(np.shape(estimate.x)[0]) if np.ndim(estimate.x) == 1 else -1)
        if self._seen is None or seen != self._seen:  # a new layout (tuples: by identity first, then equal)
            problem = estimate.layout_problem(self.needs)
            if problem is not None and self._strict:
                raise IncompatibleEstimate(f"the model predictor cannot use the estimate: {problem}")
            layout = estimate.state_layout()
            self._reader = None if problem is not None or layout is None else _Reader(layout)
            self._seen = seen
        self._last = estimate

    def predict(self, times: FloatArray) -> Prediction:
        if self._last is None:
            raise RuntimeError("no estimate observed yet")
        times = np.asarray(times, dtype=float)
        e = self._last
        reader = self._reader
        if reader is None:  # no [x y z yaw v] to extrapolate (a fallback's): the estimate's constant velocity
            velocity = np.asarray(e.velocity, dtype=float)
            pos = np.asarray(e.position, dtype=float) + times[:, None] * velocity
            return Prediction(times, pos, np.tile(velocity, (times.size, 1)), np.full(times.size, e.yaw), "model")
        # the grid holds the maneuver's fade from the frame's time, not from now: only without a fade
        if e.x_posterior is not None and self._decay is None and times.size and times[0] > 0.0:
            rows = self._from_grid(reader.read(e.x_posterior), e.t - e.t_posterior, times)
            if rows is not None:
                pos, vel, yaw = rows
                return Prediction(times, pos, vel, yaw, "model")
        pos, vel, yaw = extrapolate(reader.read(e.x), times, self._decay)
        return Prediction(times, pos, vel, yaw, "model")

    def _from_grid(
        self, posterior: FloatArray, since: float, times: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray] | None:
        """The rows of the posterior's grid at ``since + times``, or ``None`` if they are not grid points."""
        h = float(times[0])
        index = (since + times) / h
        k = np.rint(index)
        if float(np.max(np.abs(index - k))) > 1e-6:
            return None
        last = int(k[-1])
        grid = self._grid
        if grid is None or grid[0] is not posterior or grid[1] != h or last >= len(grid[2]):
            n = last + self.GRID_STEPS
            pos, vel, yaw = extrapolate(posterior, np.arange(1, n + 1, dtype=float) * h, self._decay)
            grid = (posterior, h, pos, vel, yaw)
            self._grid = grid
        rows = k.astype(np.intp) - 1
        return grid[2][rows], grid[3][rows], grid[4][rows]


class KnownInputsPredictor:
    """Carries the latest estimate along the car's known future inputs (the paper's "known inputs" case):
    exact unicycle arcs, one per control period ``dt``, the inputs shaped by the car's limits as the car
    itself shapes them."""

    needs: tuple[str, ...] = ("yaw", "v")  # what it reads of an estimate's state, with its position

    def __init__(self, inputs: InputsFn, dt: float, limits: CarLimits = UNLIMITED) -> None:
        self._inputs = inputs
        self._dt = dt
        self._limits = limits
        self._last: CarEstimate | None = None
        self._index: tuple[int, int] = (YAW, SPEED)  # where the state holds yaw and v
        self._seen: tuple[object, int] | None = None

    def observe(self, estimate: CarEstimate) -> None:
        seen = (estimate.layout, int(np.shape(estimate.x)[0]) if np.ndim(estimate.x) == 1 else -1)
        if self._seen is None or seen != self._seen:  # a new layout (tuples: by identity first, then equal)
            problem = estimate.layout_problem(self.needs)
            if problem is not None:
                raise IncompatibleEstimate(f"the known-inputs predictor cannot use the estimate: {problem}")
            layout = estimate.state_layout()
            assert layout is not None
            self._index = (layout.index("yaw"), layout.index("v"))
            self._seen = seen
        self._last = estimate

    def predict(self, times: FloatArray) -> Prediction:
        if self._last is None:
            raise RuntimeError("no estimate observed yet")
        times = np.asarray(times, dtype=float)
        e = self._last
        x, y, z = (float(c) for c in e.position)
        yaw, v = float(e.x[self._index[0]]), float(e.x[self._index[1]])
        pos = np.empty((times.size, 3))
        vel = np.zeros((times.size, 3))
        heading = np.empty(times.size)
        now = 0.0
        for i, target in enumerate(times):
            while now < target - 1e-9:
                h = min(self._dt, target - now)
                rate, acc = limited_inputs(self._limits, v, *self._inputs(e.t + now))
                x, y, z, yaw, v = unicycle_arc(x, y, z, yaw, v, rate, acc, h, self._limits.max_speed_mps)
                now += h
            pos[i] = x, y, z
            vel[i, 0], vel[i, 1] = v * math.cos(yaw), v * math.sin(yaw)
            heading[i] = yaw
        return Prediction(times, pos, vel, heading, "model")


def regularization_gram(order: int, r: int, t0: float, t1: float) -> FloatArray:
    """Omega with Omega[i, j] = integral over [t0, t1] of (d^r t^i / dt^r)(d^r t^j / dt^r) dt, exactly."""
    omega = np.zeros((order + 1, order + 1))
    for i in range(r, order + 1):
        ci = math.perm(i, r)
        for j in range(r, order + 1):
            cj = math.perm(j, r)
            p = i + j - 2 * r + 1
            omega[i, j] = ci * cj * (t1**p - t0**p) / p
    return omega


def fit_regularized_polynomial(
    t: FloatArray, p: FloatArray, order: int, lam: float, r: int = 2, weight: float | None = None
) -> FloatArray:
    """Closed-form solution of eq. 12 for data ``p`` of shape (L,) or (L, k) at times ``t`` (L,).

    Minimizes ``sum_i |P(t_i) - p_i|^2 + weight * lam * integral_{t_0}^{t_L} |P^(r)(t)|^2 dt`` with
    ``weight = L`` (the number of samples, as in the paper) unless given. The polynomial is in the time
    variable as given: callers shift and scale time (see ``PolynomialPredictor``). Returns coefficients
    ``c`` (order + 1,) or (order + 1, k), lowest power first.
    """
    t = np.asarray(t, dtype=float)
    vander = np.vander(t, order + 1, increasing=True)
    w = float(len(t)) if weight is None else weight
    gram = vander.T @ vander + w * lam * regularization_gram(order, r, float(t.min()), float(t.max()))
    return np.linalg.solve(gram, vander.T @ np.asarray(p, dtype=float))


class PolynomialPredictor:
    """The paper's eq. 12 fitted to the estimator's positions of the last ``window_s`` seconds, one estimate per
    control period ``dt``.

    Time is shifted to "now" and scaled by the window length, so the normal equations stay well
    conditioned for any window; the penalty is transformed with the scaling so ``lam`` keeps its meaning in
    physical time (``integral |P^(r)(t)|^2 dt = T^(1-2r) integral |d^r P / d tau^r|^2 d tau``).
    """

    needs: tuple[str, ...] = ()  # the estimate's position only

    def __init__(self, config: PredictorConfig, dt: float) -> None:
        self.config = config
        self.order, self.window_s, self.lam, self.r = config.order, config.window_s, config.lam, config.r
        self._fallback = ModelPredictor(strict=False)
        n = max(self.order + 2, math.ceil(self.window_s / dt) + 1)
        self._t: deque[float] = deque(maxlen=n)
        self._p: deque[FloatArray] = deque(maxlen=n)
        self._yaw_now = 0.0
        # The fit and its evaluation are linear in the positions: for one set of sample times (relative to
        # now) and prediction times, positions and velocities at the horizon are fixed matrices times the
        # window's positions. The estimator delivers at every control step, so the set repeats every step.
        # tau, times, the position and velocity maps, span
        self._maps: tuple[FloatArray, FloatArray, FloatArray, FloatArray, float] | None = None

    def observe(self, estimate: CarEstimate) -> None:
        self._fallback.observe(estimate)
        self._t.append(estimate.t)
        self._p.append(estimate.position)
        self._yaw_now = estimate.yaw

    def _window(self) -> tuple[FloatArray, float, float] | None:
        """(tau = (t - t_now) / T, T, lambda scaled to tau), or ``None`` if too few samples or no span."""
        if len(self._t) < self.order + 1:
            return None
        t = np.fromiter(self._t, dtype=float, count=len(self._t))
        span = t[-1] - t[0]
        if span <= 1e-9:
            return None
        return (t - t[-1]) / span, span, self.lam * span ** (1 - 2 * self.r)

    def coefficients(self) -> tuple[FloatArray, float] | None:
        """(coefficients (n+1, 3) in scaled time tau = (t - t_now) / T, T), or ``None`` if degenerate."""
        window = self._window()
        if window is None:
            return None
        tau, span, lam_scaled = window
        return fit_regularized_polynomial(tau, np.array(self._p), self.order, lam_scaled, self.r), span

    def _linear_maps(
        self, tau: FloatArray, span: float, lam: float, times: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """(positions, velocities) at ``times`` as matrices (N, L) acting on the window's positions (L, 3)."""
        cached = self._maps
        if (
            cached is not None
            and times.size
            and cached[0].shape == tau.shape
            and cached[1].shape == times.shape
            and abs(cached[4] - span) < 1e-12
            and float(np.max(np.abs(cached[0] - tau))) < 1e-12
            and float(np.max(np.abs(cached[1] - times))) < 1e-12
        ):
            return cached[2], cached[3]
        fit = fit_regularized_polynomial(tau, np.eye(tau.size), self.order, lam, self.r)  # (n + 1, L)
        vander = np.vander(times / span, self.order + 1, increasing=True)
        dvander = np.zeros_like(vander)
        dvander[:, 1:] = vander[:, :-1] * np.arange(1, self.order + 1)
        pos_map, vel_map = vander @ fit, dvander @ fit / span
        self._maps = (tau.copy(), times.copy(), pos_map, vel_map, span)
        return pos_map, vel_map

    def predict(self, times: FloatArray) -> Prediction:
        times = np.asarray(times, dtype=float)
        window = self._window()
        if window is None:
            return self._fallback.predict(times)
        pos_map, vel_map = self._linear_maps(*window, times)
        samples = np.array(self._p)
        pos = pos_map @ samples
        vel = vel_map @ samples
        speed = np.hypot(vel[:, 0], vel[:, 1])
        heading = np.where(speed > 0.05, np.arctan2(vel[:, 1], vel[:, 0]), self._yaw_now)
        yaw = np.unwrap(heading)  # continuous along the horizon, starting nearest the current heading
        yaw += 2 * math.pi * round((self._yaw_now - yaw[0]) / (2 * math.pi)) if yaw.size else 0.0
        return Prediction(times, pos, vel, yaw, "polynomial")


def make_predictor(
    config: PredictorConfig, dt: float, inputs: InputsFn | None = None, limits: CarLimits = UNLIMITED
) -> Predictor:
    """The predictor ``config`` names, for estimates arriving every ``dt`` seconds; ``inputs`` are the car's
    future inputs when they are known (the model predictor then integrates them)."""
    if config.kind == "polynomial":
        return PolynomialPredictor(config, dt)
    return ModelPredictor(config.maneuver_decay_s) if inputs is None else KnownInputsPredictor(inputs, dt, limits)
