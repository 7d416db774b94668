"""A car estimator (``quadtrack.contracts.CarEstimator``) on filterpy's unscented Kalman filter.

The model is constant turn rate and acceleration (CTRA) on the state ``[x, y, z, yaw, v, yaw_rate, accel]``
(quadtrack's 7-state layout, declared as the estimates' ``layout``, so quadtrack's model predictor extrapolates
its estimates as it does its own): the car
moves at speed ``v`` along its heading, the heading turns at ``yaw_rate``, the speed grows at ``accel``; white
jerk and white yaw acceleration drive the last two (noise densities ``q_jerk``, ``q_yaw_accel``), a small white
velocity noise the position (``q_position``). The camera measures ``[x, y, z, yaw]`` (``r_position``,
``r_yaw``; by default what the scenario states of its camera, ``camera_noise``).

Headings: the state's heading is continuous (the sigma points' mean is taken on the circle about the first point,
residuals are wrapped), the estimate's ``yaw`` is wrapped. Frames: a late frame (``t_capture < t``) is applied
at its capture time and the estimate carried to ``t``; one older than the last applied frame is applied in its
place among the frames of the last ``history_s`` (the filter is rewound to the posterior before it and the later
frames are applied again), older than that it is dropped (``too_late``). Gate: a frame whose innovation's
squared Mahalanobis distance exceeds the chi-square quantile of ``gate_probability`` (4 dof) is refused; after
``max_rejections`` refused frames in a row the car is taken to maneuver: the filter is rewound to before them,
its turn rate and acceleration made uncertain again and the frames applied anew (re-accepted); if the newest is
still refused the track restarts from it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter, unscented_transform
from pydantic import BaseModel, ConfigDict, Field
from scipy.stats import chi2

from quadtrack.contracts import CTRA_LAYOUT, CarEstimate, EstimatorStep, FloatArray, FrameOutcome, PartContext

DIM_X, DIM_Z = 7, 4
X, Y, Z, YAW, SPEED, YAW_RATE, ACCEL = range(DIM_X)
MAX_SUBSTEP_S = 0.05


class UKFParams(BaseModel):
    """The sigma points (Van der Merwe's scaled set), the noise densities and the gate."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    alpha: float = Field(default=0.5, gt=0.0, le=1.0, description="spread of the sigma points")
    beta: float = Field(default=2.0, ge=0.0, description="prior knowledge of the distribution (2: Gaussian)")
    kappa: float = Field(default=0.0, description="secondary scaling (3 - n is a common choice)")
    q_jerk: float = Field(default=1.0, gt=0.0, description="white jerk driving the acceleration (m^2/s^5)")
    q_yaw_accel: float = Field(
        default=0.3, gt=0.0, description="white yaw acceleration driving the turn rate (rad^2/s^3)"
    )
    q_position: float | None = Field(
        default=None,
        ge=0.0,
        description="white velocity noise on the position (m^2/s); none: 1e-4 plus the quad's own drift (body frames)",
    )
    r_position: float | None = Field(
        default=None, gt=0.0, description="camera position variance (m^2); none: the scenario's (see camera_noise)"
    )
    r_yaw: float | None = Field(
        default=None, gt=0.0, description="camera heading variance (rad^2); none: the scenario's camera.noise"
    )
    initial_speed_sd: float = Field(default=10.0, gt=0.0, description="speed uncertainty of a new track (m/s)")
    initial_yaw_rate_sd: float = Field(default=0.5, gt=0.0, description="turn rate uncertainty of a new track (rad/s)")
    initial_accel_sd: float = Field(default=2.0, gt=0.0, description="acceleration uncertainty of a new track (m/s^2)")
    gate_probability: float | None = Field(
        default=0.9999, gt=0.0, lt=1.0, description="chi-square gate on the innovation (4 dof); none: no gate"
    )
    max_rejections: int = Field(
        default=2, ge=1, description="refused frames in a row taken for a maneuver (applied again, widened)"
    )
    history_s: float = Field(default=1.0, ge=0.0, description="how far back an out-of-order frame is applied (s)")


def camera_noise(context: PartContext) -> tuple[float, float, float]:
    """What the scenario says of the frames (its ``camera`` and ``quad`` sections, keys of the scenario contract):
    the position and heading variances (``camera.noise``) and a white velocity noise density on the position.
    Frames seen in the camera's frame (``camera.frame: body``) are turned into world poses with the quad's own
    state estimate, so they also carry its white position noise and its attitude noise over the range to the car,
    and its slowly drifting position error (a Gauss-Markov process: density 2 sd^2 / tau). Without a camera
    section: 1e-4, 1e-4, 1e-4."""
    scenario = context.scenario
    camera = getattr(scenario, "camera", None)
    quad = getattr(scenario, "quad", None)
    noise = float(getattr(camera, "noise", 1e-4))
    position, density = noise, 1e-4
    sensing = getattr(quad, "sensing", None)
    if getattr(camera, "frame", "world") == "body" and sensing is not None:
        reach = math.hypot(*getattr(quad, "offset_m", (0.0, 0.0, 1.0)))
        position += sensing.position_sd_m**2 + (reach * sensing.attitude_sd_rad) ** 2
        density += 2.0 * sensing.position_drift_sd_m**2 / sensing.drift_correlation_s
    return position, noise, density


def _wrap(angle: float) -> float:
    return math.atan2(math.sin(angle), math.cos(angle))


def ctra(x: FloatArray, dt: float) -> FloatArray:
    """The state (7,), or states (n, 7), carried ``dt`` seconds along the CTRA model (midpoint steps of at most
    50 ms)."""
    out = np.array(x, dtype=float)
    steps = max(1, math.ceil(dt / MAX_SUBSTEP_S))
    h = dt / steps
    for _ in range(steps):
        v_mid = out[..., SPEED] + 0.5 * out[..., ACCEL] * h
        yaw_mid = out[..., YAW] + 0.5 * out[..., YAW_RATE] * h
        out[..., X] += v_mid * np.cos(yaw_mid) * h
        out[..., Y] += v_mid * np.sin(yaw_mid) * h
        out[..., YAW] += out[..., YAW_RATE] * h
        out[..., SPEED] += out[..., ACCEL] * h
    return out


def measure(x: FloatArray) -> FloatArray:
    return np.array([x[X], x[Y], x[Z], x[YAW]])


def _circular_mean(sigmas: FloatArray, weights: FloatArray, column: int) -> float:
    ref = float(sigmas[0, column])
    d = sigmas[:, column] - ref
    return ref + math.atan2(float(weights @ np.sin(d)), float(weights @ np.cos(d)))


def state_mean(sigmas: FloatArray, weights: FloatArray) -> FloatArray:
    mean = weights @ sigmas
    mean[YAW] = _circular_mean(sigmas, weights, YAW)
    return mean


def measurement_mean(sigmas: FloatArray, weights: FloatArray) -> FloatArray:
    mean = weights @ sigmas
    mean[3] = _circular_mean(sigmas, weights, 3)
    return mean


def state_residual(a: FloatArray, b: FloatArray) -> FloatArray:
    d = np.subtract(a, b)
    d[YAW] = _wrap(float(d[YAW]))
    return d


def measurement_residual(a: FloatArray, b: FloatArray) -> FloatArray:
    d = np.subtract(a, b)
    d[3] = _wrap(float(d[3]))
    return d


def _pair(q: float, dt: float) -> FloatArray:
    """The discrete covariance of (integral, rate) driven by white noise of density ``q`` on the rate."""
    return q * np.array([[dt**3 / 3.0, dt**2 / 2.0], [dt**2 / 2.0, dt]])


@dataclass
class _Applied:
    """A frame the filter has seen, with the posterior after it (the track's state from then on)."""

    t: float
    z: FloatArray
    x: FloatArray
    P: FloatArray
    outcome: FrameOutcome
    rejections: int


class UKFTracker:
    """The car by an unscented Kalman filter on a CTRA model, with a chi-square gate and late frames."""

    Params = UKFParams
    mode_names: tuple[str, ...] = ()

    def __init__(self, context: PartContext, params: UKFParams | None = None) -> None:
        self.params = p = params if params is not None else UKFParams()
        self.points = MerweScaledSigmaPoints(DIM_X, alpha=p.alpha, beta=p.beta, kappa=p.kappa, subtract=state_residual)
        self.ukf = UnscentedKalmanFilter(
            DIM_X,
            DIM_Z,
            context.control_dt,
            hx=measure,
            fx=ctra,
            points=self.points,
            x_mean_fn=state_mean,
            z_mean_fn=measurement_mean,
            residual_x=state_residual,
            residual_z=measurement_residual,
        )
        r_position, r_yaw, q_position = camera_noise(context)
        r_position = r_position if p.r_position is None else p.r_position
        r_yaw = r_yaw if p.r_yaw is None else p.r_yaw
        self._q_position = q_position if p.q_position is None else p.q_position
        self._r_start = (r_position, r_yaw)
        self.ukf.R = np.diag([r_position, r_position, r_position, r_yaw])
        self._gate = math.inf if p.gate_probability is None else float(chi2.ppf(p.gate_probability, DIM_Z))
        self._history: list[_Applied] = []
        self._t_post = math.nan
        self._x_post: FloatArray | None = None  # one array per posterior: the model predictor caches on it
        self._cache: tuple[float, FloatArray, FloatArray] | None = None
        self._rejections = 0

    # -- the filter --------------------------------------------------------------------------------------
    def Q(self, dt: float) -> FloatArray:
        p = self.params
        q = np.zeros((DIM_X, DIM_X))
        q[np.ix_([SPEED, ACCEL], [SPEED, ACCEL])] = _pair(p.q_jerk, dt)
        q[np.ix_([YAW, YAW_RATE], [YAW, YAW_RATE])] = _pair(p.q_yaw_accel, dt)
        q[X, X] = q[Y, Y] = q[Z, Z] = self._q_position * dt
        return q

    def _start(self, z: FloatArray, speed: float = 0.0) -> None:
        p = self.params
        r, r_yaw = self._r_start
        self.ukf.x = np.array([z[0], z[1], z[2], z[3], speed, 0.0, 0.0])
        self.ukf.P = np.diag(
            [r, r, r, r_yaw, p.initial_speed_sd**2, p.initial_yaw_rate_sd**2,
             p.initial_accel_sd**2]
        )  # fmt: skip

    def _predict_to(self, t: float) -> None:
        dt = t - self._t_post
        if dt > 1e-9:
            self.ukf.Q = self.Q(dt)
            self.ukf.predict(dt=dt)

    def _apply(self, tc: float, z: FloatArray, last_chance: bool) -> FrameOutcome:
        """One frame at its capture time on the posterior of ``self._t_post``; the posterior moves to ``tc``.
        Refused on its ``last_chance``, the frame restarts the track."""
        outcome: FrameOutcome
        if self._x_post is None:
            self._start(z)
            outcome, self._rejections = "initialized", 0
        else:
            self._predict_to(tc)
            if self._gate < math.inf:
                sigmas_h = np.array([measure(s) for s in self.ukf.sigmas_f])
                zp, s = unscented_transform(
                    sigmas_h, self.ukf.Wm, self.ukf.Wc, self.ukf.R, measurement_mean, measurement_residual
                )
                y = measurement_residual(z, zp)
                distance = float(y @ np.linalg.solve(s, y))
            else:
                distance = 0.0
            if distance <= self._gate:
                self.ukf.update(z)
                outcome, self._rejections = "accepted", 0
            elif last_chance:
                self._start(z, max(0.0, float(self.ukf.x[SPEED])))
                outcome, self._rejections = "initialized", 0
            else:
                outcome, self._rejections = "rejected", self._rejections + 1
        self.ukf.P = 0.5 * (self.ukf.P + self.ukf.P.T)
        self._t_post = tc
        self._x_post = self.ukf.x.copy()
        return outcome

    def _restore(self, entry: _Applied) -> None:
        self.ukf.x, self.ukf.P = entry.x.copy(), entry.P.copy()
        self._t_post, self._x_post, self._rejections = entry.t, entry.x.copy(), entry.rejections

    def _frame(self, tc: float, z: FloatArray) -> tuple[FrameOutcome, tuple[float, ...]]:
        """Apply a frame in its place among the recent ones; the outcome and the capture times of frames refused
        before that are applied now."""
        z = np.asarray(z, dtype=float)
        history = self._history
        if self._x_post is not None and tc < self._t_post - 1e-9:  # out of order: rewind
            before = [k for k, e in enumerate(history) if e.t <= tc]
            if not before:
                return "too_late", ()
            k = before[-1]
            later = history[k + 1 :]
            del history[k + 1 :]
            self._restore(history[k])
            outcome = self._record(tc, z)
            reaccepted = []
            for e in later:
                again = self._record(e.t, e.z)
                if e.outcome == "rejected" and again == "accepted":
                    reaccepted.append(e.t)
            return outcome, tuple(reaccepted)
        outcome = self._record(tc, z)
        if outcome == "rejected" and self._rejections >= self.params.max_rejections:
            return self._maneuver()
        return outcome, ()

    def _maneuver(self) -> tuple[FrameOutcome, tuple[float, ...]]:
        """The last ``max_rejections`` frames were refused: the car did what the model found unlikely (a turn or
        a braking begun). The filter is rewound to the posterior before them, its turn rate and acceleration made
        as uncertain as a new track's, and the frames applied again; if the newest is refused still, the track
        restarts from it. The newest frame's outcome and the earlier ones accepted now."""
        history = self._history
        streak = history[-self.params.max_rejections :]
        k = len(history) - len(streak) - 1
        if k < 0:  # no posterior before the streak is kept: restart from the newest frame
            newest = history.pop()
            self._x_post = None
            return self._record(newest.t, newest.z), ()
        del history[k + 1 :]
        self._restore(history[k])
        p = self.params
        self.ukf.P[YAW_RATE, YAW_RATE] += p.initial_yaw_rate_sd**2
        self.ukf.P[ACCEL, ACCEL] += p.initial_accel_sd**2
        reaccepted = []
        outcome: FrameOutcome = "rejected"
        for i, e in enumerate(streak):
            last = i == len(streak) - 1
            outcome = self._record(e.t, e.z, last_chance=last)
            if not last and outcome == "accepted":
                reaccepted.append(e.t)
        return outcome, tuple(reaccepted)

    def _record(self, tc: float, z: FloatArray, last_chance: bool = False) -> FrameOutcome:
        outcome = self._apply(tc, z, last_chance)
        assert self._x_post is not None
        self._history.append(_Applied(tc, z, self._x_post, self.ukf.P.copy(), outcome, self._rejections))
        horizon = tc - self.params.history_s
        while len(self._history) > 1 and self._history[1].t <= horizon:
            self._history.pop(0)
        self._cache = None
        return outcome

    def _carried(self, t: float) -> tuple[FloatArray, FloatArray]:
        """The posterior carried to ``t`` (unscented), without touching the filter."""
        assert self._x_post is not None
        dt = t - self._t_post
        if dt <= 1e-9:
            return self.ukf.x.copy(), self.ukf.P.copy()
        if self._cache is not None and self._cache[0] == t:
            return self._cache[1], self._cache[2]
        sigmas = self.points.sigma_points(self.ukf.x, self.ukf.P)
        moved = ctra(sigmas, dt)
        x, P = unscented_transform(moved, self.points.Wm, self.points.Wc, self.Q(dt), state_mean, state_residual)
        self._cache = (t, x, P)
        return x, P

    # -- the Protocol --------------------------------------------------------------------------------------
    def step(
        self,
        t: float,
        z: FloatArray | None = None,
        t_capture: float | None = None,
        noise: FloatArray | None = None,  # a frame's own covariance (quadtrack.contracts): not used here
    ) -> EstimatorStep:
        outcome: FrameOutcome | None = None
        reaccepted: tuple[float, ...] = ()
        if z is not None:
            outcome, reaccepted = self._frame(t if t_capture is None else float(t_capture), z)
        if self._x_post is None:
            return EstimatorStep(None, outcome)
        x, P = self._carried(t)
        yaw, speed = float(x[YAW]), float(x[SPEED])
        velocity = np.array([speed * math.cos(yaw), speed * math.sin(yaw), 0.0])
        estimate = CarEstimate(
            t=t,
            position=x[0:3].copy(),
            yaw=_wrap(yaw),
            speed=speed,
            velocity=velocity,
            x=x,
            P=P,
            mode_probabilities=np.zeros(0),
            t_posterior=self._t_post,
            x_posterior=self._x_post,
            layout=CTRA_LAYOUT,  # [x y z yaw v w a]: what quadtrack's model predictor reads by name
        )
        return EstimatorStep(estimate, outcome, reaccepted)
