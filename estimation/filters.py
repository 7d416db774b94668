"""The car filters on filterpy: an EKF per motion model, and an IMM of several of them.

filterpy does the covariance algebra, the update, the likelihood and the mode probabilities; this module
supplies the models (eqs. 3, 6, 8 and the 7-state family), predictions over any interval (the filter runs at
the camera's frames, whose spacing varies with dropouts), and the angle handling of the heading.
"""

from __future__ import annotations

import importlib
import importlib.util
import math
import sys
import types
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from quadtrack.estimation.motion_models import MEAS_YAW, SPEED, YAW, measurement_matrix
from quadtrack.geometry import FloatArray, wrap_angle

# filterpy subpackages that import scipy modules no run uses: stats (scipy.stats) and discrete_bayes (scipy.ndimage)
_UNUSED_FILTERPY = ("stats", "discrete_bayes")


def _logpdf(*args: Any, **kwargs: Any) -> Any:
    """filterpy.stats.logpdf, imported at its first call."""
    from filterpy.stats import logpdf

    return logpdf(*args, **kwargs)


def _import_filterpy_kalman() -> types.ModuleType:
    """``filterpy.kalman``, without importing ``filterpy.stats`` or ``filterpy.discrete_bayes`` until used.

    filterpy's ``__init__`` imports all of its subpackages, and its filter modules take ``logpdf`` from
    ``filterpy.stats``, which imports scipy.stats (most of a second; scipy.ndimage for discrete_bayes). The
    filters here never call ``logpdf`` (``ModelEKF.update`` sets the log-likelihood itself). So, when filterpy
    is not imported yet, those two subpackages are stand-ins while filterpy imports (``filterpy.stats`` holding
    ``_logpdf``, which imports the real one at its first call), and are then replaced by the real subpackages
    loaded lazily (``importlib.util.LazyLoader``, in ``sys.modules`` and as filterpy's attributes): the first use
    of either, by anyone, imports it as usual. The filters are filterpy's own classes.
    """
    if "filterpy" in sys.modules:
        return importlib.import_module("filterpy.kalman")
    names = [f"filterpy.{sub}" for sub in _UNUSED_FILTERPY]
    stand_ins = {name: types.ModuleType(name) for name in names}
    stand_ins["filterpy.stats"].logpdf = _logpdf  # type: ignore[attr-defined]
    sys.modules.update(stand_ins)
    try:
        kalman = importlib.import_module("filterpy.kalman")
    finally:
        for name, module in stand_ins.items():
            if sys.modules.get(name) is module:
                del sys.modules[name]
    package = sys.modules["filterpy"]
    for sub, name in zip(_UNUSED_FILTERPY, names, strict=True):
        spec = importlib.util.find_spec(name)
        if spec is None or spec.loader is None:  # not there: filterpy without it, as if never imported
            if getattr(package, sub, None) is stand_ins[name]:
                delattr(package, sub)
            continue
        spec.loader = importlib.util.LazyLoader(spec.loader)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
        setattr(package, sub, module)
    return kalman


if TYPE_CHECKING:
    from filterpy.kalman import ExtendedKalmanFilter, IMMEstimator
else:
    _kalman = _import_filterpy_kalman()
    ExtendedKalmanFilter, IMMEstimator = _kalman.ExtendedKalmanFilter, _kalman.IMMEstimator

_LOG_2PI = math.log(2.0 * math.pi)

TransitionFn = Callable[[FloatArray, float], FloatArray]
InputTransitionFn = Callable[[FloatArray, float, FloatArray | None], FloatArray]
NoiseFn = Callable[[float], FloatArray]  # the process noise Q over an interval (s)
FilterState = Any  # what a filter's ``get_state`` returns, handed back to its ``set_state``


def heading_residual(z: FloatArray, hx: FloatArray) -> FloatArray:
    """Eq. 9 with the heading difference wrapped to (-pi, pi]."""
    y = z - hx
    y[MEAS_YAW] = wrap_angle(float(y[MEAS_YAW]))
    return y


class ModelEKF(ExtendedKalmanFilter):
    """filterpy's EKF with a nonlinear motion model.

    ``f(x, dt, u)`` and ``jacobian(x, dt)`` are the model; ``q_of(interval)`` its process noise over an
    interval. State and measurement are 1-D arrays. The posterior heading is wrapped to (-pi, pi].
    """

    def __init__(
        self,
        f: InputTransitionFn,
        jacobian: TransitionFn,
        dim: int,
        dt: float,
        q_of: NoiseFn,
        r: FloatArray,
    ) -> None:
        super().__init__(dim_x=dim, dim_z=4)
        self._f = f
        self._jacobian = jacobian
        self.q_of = q_of
        self.dt = dt
        self.Q = q_of(dt)
        self.R = r
        self._H = measurement_matrix(dim)
        self.x = np.zeros(dim)

    def reset(self, x: FloatArray, p: FloatArray) -> None:
        self.x, self.P = x.copy(), p.copy()

    def predict_x(self, u: FloatArray | None = None) -> None:
        self.x = self._f(self.x, self.dt, u)

    def predict(self, u: FloatArray | None = None) -> None:
        self.F = self._jacobian(self.x, self.dt)  # linearize at the prior mean, before it moves
        super().predict(u)

    def predict_over(self, interval: float, u: FloatArray | None = None) -> None:
        """The prior ``interval`` seconds after the posterior."""
        self.dt = interval
        self.Q = self.q_of(interval)
        self.predict(u)

    def update(self, z: FloatArray, r: FloatArray | None = None) -> None:
        """Apply frame ``z`` with its measurement covariance ``r`` (``None``: the filter's ``R``)."""
        super().update(z, self._hjacobian, self._hx, R=r, residual=heading_residual)
        self.x[YAW] = wrap_angle(float(self.x[YAW]))
        self.x[SPEED] = max(0.0, float(self.x[SPEED]))  # the car never reverses: project onto v >= 0
        # filterpy computes the log-likelihood lazily through scipy's multivariate_normal (slow); the IMM
        # asks for it on every update, so set it here from the S and S^-1 filterpy already computed.
        _, logdet = np.linalg.slogdet(self.S)
        self._log_likelihood = -0.5 * (float(self.y @ self.SI @ self.y) + logdet + len(self.y) * _LOG_2PI)

    def scale_covariance(self, factor: float) -> None:
        self.P = self.P * factor

    def _hjacobian(self, x: FloatArray) -> FloatArray:
        return self._H

    def _hx(self, x: FloatArray) -> FloatArray:
        return self._H @ x

    def get_state(self) -> FilterState:
        return self.x.copy(), self.P.copy()

    def set_state(self, state: FilterState) -> None:
        self.x, self.P = state[0].copy(), state[1].copy()


class HeadingIMM(IMMEstimator):
    """filterpy's IMM over intervals of any length, with the filters' headings brought to one branch before
    they are mixed.

    ``switch`` is the Markov matrix of one control period ``dt``; over an interval of n periods the chain's
    matrix is its n-th power. After a prediction ``x``/``P`` are the prior mixture (weighted by the predicted
    mode probabilities), which is what a frame is gated against; after an update, the posterior mixture.
    Mixing averages states: two filters at yaw +3.14 and -3.14 are 0.003 rad apart, not 6.28, so each heading
    is moved to the equivalent nearest the first filter's before any weighted sum.
    """

    def __init__(self, filters: list[ModelEKF], mu: FloatArray, switch: FloatArray, dt: float) -> None:
        super().__init__(filters, mu, switch)
        self.members: list[ModelEKF] = filters
        self._switch = switch
        self._dt = dt
        self._powers: dict[int, FloatArray] = {}

    def reset(self, x: FloatArray, p: FloatArray) -> None:
        for f in self.members:
            f.reset(x, p)
        self.mu = np.full(self.N, 1.0 / self.N)
        self._compute_mixing_probabilities()
        self._combine(self.mu)

    def _chain(self, periods: int) -> FloatArray:
        """The Markov matrix over ``periods`` control periods (made once per length)."""
        m = self._powers.get(periods)
        if m is None:
            m = np.linalg.matrix_power(self._switch, periods)
            if len(self._powers) < 1024:
                self._powers[periods] = m
        return m

    def _align_headings(self) -> None:
        ref = float(self.members[0].x[YAW])
        for f in self.members[1:]:
            f.x[YAW] = ref + wrap_angle(float(f.x[YAW]) - ref)

    def _mixture(self, weights: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The moment-matched mixture (mean, covariance) of the filters with ``weights``."""
        xs = np.array([f.x for f in self.members])  # (N, dim)
        ps = np.array([f.P for f in self.members])  # (N, dim, dim)
        x = weights @ xs
        d = xs - x
        p = (d.T * weights) @ d + (weights @ ps.reshape(len(weights), -1)).reshape(ps.shape[1:])
        return x, p

    def _combine(self, weights: FloatArray) -> None:
        """The mixture of the filters with ``weights`` into ``x``, ``P``."""
        self._align_headings()
        self.x, self.P = self._mixture(weights)
        self.x[YAW] = wrap_angle(float(self.x[YAW]))

    def predict_over(self, interval: float, u: FloatArray | None = None) -> None:
        """Mix and predict every model ``interval`` seconds ahead; ``x``/``P`` become the prior mixture."""
        self.M = self._chain(max(1, round(interval / self._dt)))
        self._compute_mixing_probabilities()
        self._align_headings()
        mixed = [self._mixture(w) for w in self.omega.T]
        for f, (x, p) in zip(self.members, mixed, strict=True):
            f.x, f.P = x, p
            f.predict_over(interval, u)
        self._combine(self.cbar)

    def prior(self) -> tuple[FloatArray, FloatArray]:
        """The prior mixture (after ``predict_over``)."""
        return self.x, self.P

    def update(self, z: FloatArray, r: FloatArray | None = None) -> None:
        for i, f in enumerate(self.members):
            f.update(z, r)
            self.likelihood[i] = f.likelihood
        mu = self.cbar * self.likelihood
        total = float(np.sum(mu))
        # every likelihood can underflow for a frame far from every model (a maneuver taken on, see
        # CarEstimator): keep the predicted probabilities then
        self.mu = mu / total if total > 0.0 and math.isfinite(total) else self.cbar.copy()
        self._combine(self.mu)

    def scale_covariance(self, factor: float) -> None:
        for f in self.members:
            f.scale_covariance(factor)
        self._combine(self.cbar)

    def get_state(self) -> FilterState:
        return [f.get_state() for f in self.members], self.mu.copy()

    def set_state(self, state: FilterState) -> None:
        for f, s in zip(self.members, state[0], strict=True):
            f.set_state(s)
        self.mu = state[1].copy()
        self._combine(self.mu)
