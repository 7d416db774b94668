"""``QuadtrackEstimator``: the car's state at the control rate from sparse, noisy, possibly late camera frames.

The filter runs at the frames: when one arrives it predicts from its last posterior to the frame's capture
time (one step, whatever the interval: dropouts and latency included), gates the frame and updates. The
estimate wanted at a control step between frames is the last posterior carried forward in closed form (the
model's mean motion, the covariance by its linearization), so nothing runs per control step but that.

Frames that disagree with the track are not thrown away at once. A frame outside the chi-square gate (on the
IMM's mixture prior, not on one mode) is held back; if the next frame disagrees with the track as well but
agrees with a track through the held-back one, the car has done something new: the held-back frame is
applied with the prior widened just enough to take it (covariance scaling), and then the new one. A true
outlier is refused when the next frame agrees with the old track again. Frames that keep disagreeing mean the
track is lost: it restarts from the newest frame. A frame captured before the last one applied (out of order)
is applied at its capture time and the later frames are re-applied after it.
"""

from __future__ import annotations

import importlib.util
import math
import sys
import types
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Annotated, Literal

import numpy as np

from quadtrack.contracts import (
    CTRA_LAYOUT,
    PAPER_LAYOUT,
    UNLIMITED,
    CarEstimate,
    CarLimits,
    EstimatorStep,
    FrameOutcome,
)
from quadtrack.estimation.motion_models import (
    ACCEL,
    CTRA_DIM,
    MEASURED,
    MODELS,
    PAPER_DIM,
    POS,
    SPEED,
    YAW,
    YAW_RATE,
    ManeuverNoise,
    limited_inputs,
    measurement_matrix,
    process_noise,
    unicycle_arc,
    unicycle_f,
    unicycle_jacobian,
)
from quadtrack.geometry import FloatArray, wrap_angle
from quadtrack.settings import Setting


def _lazy_module(name: str) -> types.ModuleType:
    """Module ``name``, loaded at the first use of one of its attributes (``importlib.util.LazyLoader``), or
    itself if it is imported already."""
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.find_spec(name)
    if spec is None or spec.loader is None:
        raise ModuleNotFoundError(f"no module named {name!r}", name=name)
    spec.loader = importlib.util.LazyLoader(spec.loader)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    parent, _, child = name.rpartition(".")
    setattr(sys.modules[parent], child, module)
    return module


# The gate's chi-square quantiles (4 dof) as ``scipy.special.chdtri`` gives them, bit for bit, by probability: the
# default's, so that a run need not import scipy.special (tests/test_startup.py holds each equal to chdtri's).
_CHI2_4DOF = {0.99999: 28.473255424015775}


def chi2_quantile_4dof(probability: float | None) -> float:
    """The chi-square (4 dof) quantile of ``probability``: the gate on a frame's squared Mahalanobis distance
    (``None``: no gate, infinity). A probability of ``_CHI2_4DOF`` is looked up, any other computed by
    ``scipy.special.chdtri``, imported then (scipy.stats would cost most of a second to import)."""
    if probability is None:
        return math.inf
    known = _CHI2_4DOF.get(probability)
    if known is not None:
        return known
    from scipy.special import chdtri

    return float(chdtri(4, 1.0 - probability))


# The filters (filterpy, and with it scipy.linalg) load when an estimator first makes one: the config below is a
# scenario's, which `quadtrack check` and `schema` read without filtering anything.
if TYPE_CHECKING:
    from quadtrack.estimation import filters
    from quadtrack.estimation.filters import FilterState, HeadingIMM, ModelEKF
else:
    filters = _lazy_module("quadtrack.estimation.filters")

EstimatorKind = Literal["paper", "ctra", "imm"]
InputsFn = Callable[[float], tuple[float, float]]
_EPS = 1e-9


@dataclass(frozen=True)
class Mode:
    """One IMM mode: a model of the 7-state family (``cv``, ``ct``, ``ca``, ``ctra``) and its maneuver noise."""

    model: str
    noise: ManeuverNoise


# The modes' noise densities (ManeuverNoise: heading rad^2/s, speed m^2/s^3, turn rate rad^2/s^3, acceleration
# m^2/s^5), chosen with the switching probability and the gate by a search of about 60 closed-loop evaluations
# over the hard and traffic suites (README, estimator section). The heading and speed walks are small, so a
# straight drive averages its frames; the turn and acceleration modes take a step of 60 deg/s in turn rate or
# 3 m/s^2 in acceleration within two frames; the combined mode is smoother, for a driver's continuous inputs.
MODE_LIBRARY = {
    "cv": Mode("cv", ManeuverNoise(1e-5, 1e-4)),
    "ct": Mode("ct", ManeuverNoise(1e-5, 1e-4, 1.0, 0.0)),
    "ca": Mode("ca", ManeuverNoise(1e-5, 1e-4, 0.0, 25.0)),
    "ctra": Mode("ctra", ManeuverNoise(1e-5, 1e-4, 0.3, 5.0)),
}


@dataclass(frozen=True)
class EstimatorConfig:
    """How the car is estimated. The settings a scenario gives (its ``estimator`` section) state their unit,
    meaning and bounds on their fields (``quadtrack.settings``).

    Attributes:
        kind: ``paper``: the 5-state unicycle; ``ctra``: one 7-state EKF with turn rate and acceleration as
            states; ``imm``: an IMM of 7-state models.
        inputs: ``unknown``: u = 0, the unknown inputs covered by ``paper_noise``.
        process_noise: base Q = q I on ``[x y yaw v]`` per control period (the scenario's car process noise;
            none on z: the car drives on flat ground, its height is what the frames measure).
        frame_drift_noise: Q on ``[x y z]`` per control period for the frame the car is seen in (the quad's own
            drifting state, with a camera in the body frame).
        measurement_noise: R = r I on ``[x y z yaw]`` (the camera's noise), for a frame that comes without a
            covariance of its own (``step``'s ``noise``).
        imm_modes: names from ``mode_library``.
        mode_library: each mode's model (``cv`` constant velocity, ``ct`` constant turn, ``ca`` constant
            acceleration, ``ctra`` both) and its own maneuver noise (mode-matched: a steady turn and the onset
            of one are two modes of one model with different noise).
        paper_noise: the paper model's maneuver noise (unknown yaw rate and acceleration).
        ctra_noise: the single 7-state EKF's (``kind: ctra``).
        reaccept: a gated-out frame that the next one confirms is re-applied as a maneuver (else it is lost).
        initial_speed_std_mps, initial_yaw_rate_std_rps, initial_accel_std_mps2: initial standard deviations
            of the states the camera does not measure.
        history_s: older frames are dropped and counted.
        reset_after_rejections: this many frames in a row that neither the track nor a maneuver explains mean
            the track is lost (the filter, not the camera, is wrong): it restarts from the next frame.
        confirm_frames: a track is young until it has accepted this many frames; a young track that gates
            out a frame restarts at the next one (its first frame may itself have been an outlier).
    """

    kind: Annotated[
        EstimatorKind,
        Setting("", "`imm` (an IMM of the `imm_modes`), `paper` (5-state, eqs. 1-11) or `ctra` (7-state)"),
    ] = "imm"
    inputs: Annotated[
        Literal["unknown", "known"],
        Setting(
            "",
            "`known` hands the car's true program to the `paper` filter and the model predictor (the paper's setting)",
        ),
    ] = "unknown"
    process_noise: float = 1.0e-6
    frame_drift_noise: float = 0.0
    measurement_noise: float = 1.0e-4
    imm_modes: Annotated[
        tuple[str, ...],
        Setting(
            "", "the IMM's modes: `cv` constant velocity, `ct` constant turn, `ca` constant acceleration, `ctra` both"
        ),
    ] = ("cv", "ct", "ca", "ctra")
    mode_library: Mapping[str, Mode] = field(default_factory=lambda: dict(MODE_LIBRARY))
    paper_noise: ManeuverNoise = field(default_factory=lambda: ManeuverNoise(0.05, 0.5))
    ctra_noise: ManeuverNoise = field(default_factory=lambda: ManeuverNoise(0.0, 0.0, 0.02, 0.1))
    gate_probability: Annotated[
        float | None,
        Setting(
            "",
            "chi-square gate on the innovation against the (mixture) prior (4 dof); null disables it",
            gt=0.5,
            lt=1.0,
        ),
    ] = 0.99999
    reaccept: bool = True
    initial_speed_std_mps: float = 5.0
    initial_yaw_rate_std_rps: float = 0.5
    initial_accel_std_mps2: float = 1.0
    imm_switch_prob: Annotated[
        float,
        Setting("", "per-control-period model switching probability of the IMM", gt=0, lt=0.5),
    ] = 0.01
    history_s: Annotated[float, Setting("s", "how far back an out-of-order frame is applied", gt=0, le=10)] = 1.0
    reset_after_rejections: int = 5
    confirm_frames: int = 3

    def __post_init__(self) -> None:
        if self.inputs == "known" and self.kind != "paper":
            raise ValueError("inputs: known is defined for kind: paper only")
        unknown = sorted(set(self.imm_modes) - set(self.mode_library))
        if unknown:
            raise ValueError(
                f"imm_modes: unknown mode(s) {', '.join(unknown)}; choose from {', '.join(self.mode_library)}"
            )
        if self.kind == "imm" and len(set(self.imm_modes)) < 2:
            raise ValueError("imm_modes: an IMM needs at least two different modes")


@dataclass
class EstimatorStats:
    """Counters kept for the run, and the last frame's squared Mahalanobis distance against the prior."""

    updates: int = 0
    rejected: int = 0
    reaccepted: int = 0
    resets: int = 0
    consecutive_rejections: int = 0
    late: int = 0
    too_late: int = 0
    last_mahalanobis2: float = float("nan")


@dataclass(frozen=True, eq=False)
class _Applied:
    """A frame the filter applied: its capture time, the frame, the filter's posterior after it, and the frame's
    measurement covariance."""

    t: float
    z: FloatArray
    state: FilterState
    r: FloatArray


@dataclass(frozen=True, eq=False)
class _Held:
    """A gated-out frame kept until the next one says whether it was an outlier or a maneuver: the frame, its
    squared distance from the prior, the filter's posterior (at ``t_before``) it was compared against, and the
    frame's measurement covariance."""

    t: float
    z: FloatArray
    d2: float
    t_before: float
    state_before: FilterState
    r: FloatArray


class QuadtrackEstimator:
    """Estimates the car from camera frames (a ``quadtrack.contracts.CarEstimator``). ``step`` once per control
    step."""

    def __init__(
        self, config: EstimatorConfig, dt: float, inputs: InputsFn | None = None, limits: CarLimits = UNLIMITED
    ) -> None:
        if config.inputs == "known" and inputs is None:
            raise ValueError("inputs: known needs the car's program (an inputs function)")
        self.config = config
        self.dt = dt
        self._inputs = inputs if config.inputs == "known" else None
        self._limits = limits  # with known inputs: the car's limits shape them, as the car itself does
        self._r = np.eye(4) * config.measurement_noise
        self._gate = chi2_quantile_4dof(config.gate_probability)
        self.dim = PAPER_DIM if config.kind == "paper" else CTRA_DIM
        self._h = measurement_matrix(self.dim)
        self._filter: ModelEKF | HeadingIMM | None = None
        self._t_post = 0.0  # the time of the filter's posterior (its last frame)
        self._history: deque[_Applied] = deque()
        self._held: _Held | None = None
        self._track_frames = 0  # frames accepted since the filter was (re-)initialized
        self.stats = EstimatorStats()
        # (time, mean, the filter's own mean array) of the posterior the estimates are carried from
        self._posterior: tuple[float, FloatArray, FloatArray] | None = None
        self._carry_q: dict[float, FloatArray] = {}

    @property
    def mode_names(self) -> tuple[str, ...]:
        """The modes whose probabilities an estimate carries (the IMM's; none for a single filter)."""
        return tuple(self.config.imm_modes) if self.config.kind == "imm" else ()

    # -- the filters ---------------------------------------------------------------------------------------
    def _make_filter(self) -> ModelEKF | HeadingIMM:
        c, dt = self.config, self.dt
        if c.kind == "paper":
            # with the true program handed in, nothing is unknown beyond the car's own process noise
            maneuver = c.paper_noise if c.inputs == "unknown" else ManeuverNoise()
            return filters.ModelEKF(unicycle_f, unicycle_jacobian, PAPER_DIM, dt, self._q(maneuver), self._r)
        modes = [Mode("ctra", c.ctra_noise)] if c.kind == "ctra" else [c.mode_library[n] for n in c.imm_modes]
        members = [
            filters.ModelEKF(MODELS[m.model].f, MODELS[m.model].jacobian, CTRA_DIM, dt, self._q(m.noise), self._r)
            for m in modes
        ]
        if len(members) == 1:
            return members[0]
        n = len(members)
        p = c.imm_switch_prob
        switch = np.full((n, n), p / (n - 1))
        np.fill_diagonal(switch, 1.0 - p)
        return filters.HeadingIMM(members, np.full(n, 1.0 / n), switch, dt)

    def _q(self, maneuver: ManeuverNoise) -> Callable[[float], FloatArray]:
        """Process noise over an interval: the base q per control period, scaled to the interval. Intervals
        are multiples of the control period, so each Q is made once (read-only) and looked up after."""
        base, drift = self.config.process_noise, self.config.frame_drift_noise
        cache: dict[float, FloatArray] = {}

        def q_of(interval: float) -> FloatArray:
            key = round(interval, 9)
            q = cache.get(key)
            if q is None:
                periods = interval / self.dt
                q = process_noise(self.dim, base * periods, maneuver, interval, drift * periods)
                q.setflags(write=False)
                if len(cache) < 4096:
                    cache[key] = q
            return q

        return q_of

    def _initialize(self, z: FloatArray, t: float, r: FloatArray) -> None:
        c = self.config
        x0 = np.zeros(self.dim)
        x0[MEASURED] = z
        x0[YAW] = wrap_angle(float(x0[YAW]))
        p0 = np.zeros((self.dim, self.dim))
        p0[MEASURED, MEASURED] = r
        p0[SPEED, SPEED] = c.initial_speed_std_mps**2
        if self.dim == CTRA_DIM:
            p0[YAW_RATE, YAW_RATE] = c.initial_yaw_rate_std_rps**2
            p0[ACCEL, ACCEL] = c.initial_accel_std_mps2**2
        filt = self._make_filter()
        filt.reset(x0, p0)
        self._filter = filt
        self._t_post = t
        self._history.clear()
        self._history.append(_Applied(t, z, filt.get_state(), r))
        self._held = None
        self._track_frames = 1
        self.stats.updates += 1
        self.stats.consecutive_rejections = 0

    def _predict(self, filt: ModelEKF | HeadingIMM, t_from: float, t_to: float) -> None:
        """Carry ``filt`` from its posterior at ``t_from`` to the prior at ``t_to``: one step, or with known
        inputs one step per control period with the inputs in force then."""
        interval = t_to - t_from
        if interval <= _EPS:
            return
        if self._inputs is None:
            filt.predict_over(interval)
            return
        steps = max(1, round(interval / self.dt))
        h = interval / steps
        for i in range(steps):
            filt.predict_over(h, self._known_u(float(filt.x[SPEED]), t_from + i * h))

    def _known_u(self, speed: float, t: float) -> FloatArray:
        assert self._inputs is not None
        return np.array(limited_inputs(self._limits, speed, *self._inputs(t)))

    def _distance2(self, filt: ModelEKF | HeadingIMM, z: FloatArray, r: FloatArray) -> float:
        """Squared Mahalanobis distance of ``z``, of measurement covariance ``r``, from the filter's prior (the
        IMM's moment-matched mixture)."""
        x, p = filt.prior() if isinstance(filt, filters.HeadingIMM) else (filt.x, filt.P)
        y = filters.heading_residual(z, self._h @ x)
        s = self._h @ p @ self._h.T + r
        return float(y @ np.linalg.solve(s, y))

    # -- the step ------------------------------------------------------------------------------------------
    def step(
        self,
        t: float,
        z: FloatArray | None = None,
        t_capture: float | None = None,
        noise: FloatArray | None = None,
    ) -> EstimatorStep:
        """The estimate at control time ``t``, after applying frame ``z`` captured at ``t_capture`` (default
        ``t``; an earlier time means the frame arrived late). ``noise`` is the frame's own measurement covariance
        (4, 4), which gates and updates it (and stays with it, should it be re-applied); ``None``: the
        configured ``measurement_noise``."""
        outcome: FrameOutcome | None = None
        reaccepted: tuple[float, ...] = ()
        if z is not None:
            tc = t if t_capture is None else t_capture
            if tc < t - 0.5 * self.dt:
                self.stats.late += 1
            if noise is None:
                r = self._r
            else:
                r = np.asarray(noise, dtype=float)
                if r.shape != (4, 4) or not np.all(np.isfinite(r)):
                    raise ValueError(f"a frame's noise must be a finite (4, 4) covariance, got shape {r.shape}")
            outcome, reaccepted = self._frame(np.asarray(z, dtype=float), tc, r)
        return EstimatorStep(self.estimate_at(t), outcome, reaccepted)

    def _frame(self, z: FloatArray, tc: float, r: FloatArray) -> tuple[FrameOutcome, tuple[float, ...]]:
        filt = self._filter
        young = self._track_frames < self.config.confirm_frames
        limit = 1 if young else self.config.reset_after_rejections
        if filt is None or self.stats.consecutive_rejections >= limit:
            if filt is not None:  # the track is lost: start again from this frame
                self.stats.resets += 1
            self._initialize(z, tc, r)
            return "initialized", ()
        if tc < self._t_post - _EPS:
            return self._out_of_order(z, tc, r), ()
        before, t_before = filt.get_state(), self._t_post
        self._predict(filt, t_before, tc)
        self._t_post = tc
        d2 = self._distance2(filt, z, r)
        self.stats.last_mahalanobis2 = d2
        if d2 <= self._gate:
            self._apply(filt, z, tc, r)
            self._held = None
            return "accepted", ()
        held = self._held
        if held is not None and self.config.reaccept:
            trial = self._maneuver(held, z, tc, r)
            if trial is not None:
                self._filter = trial
                self._history.append(_Applied(held.t, held.z, None, held.r))  # its state is superseded by the next
                self._apply(trial, z, tc, r)
                self._held = None
                self.stats.rejected -= 1
                self.stats.reaccepted += 1
                return "accepted", (held.t,)
        filt.set_state(before)  # a refused frame leaves no trace: as if it had never arrived
        self._t_post = t_before
        self._held = _Held(tc, z, d2, t_before, before, r)
        self.stats.rejected += 1
        self.stats.consecutive_rejections += 1
        return "rejected", ()

    def _apply(self, filt: ModelEKF | HeadingIMM, z: FloatArray, tc: float, r: FloatArray) -> None:
        filt.update(z, r)
        self._history.append(_Applied(tc, z, filt.get_state(), r))
        while self._history and self._history[0].t < tc - self.config.history_s:
            self._history.popleft()
        self.stats.updates += 1
        self.stats.consecutive_rejections = 0
        self._track_frames += 1

    def _maneuver(self, held: _Held, z: FloatArray, tc: float, r: FloatArray) -> ModelEKF | HeadingIMM | None:
        """A track through the held-back frame, its prior widened just enough to take it (scaled by
        d2 / gate); returned if it explains the new frame ``z`` (of covariance ``r``), else ``None``."""
        trial = self._make_filter()
        trial.set_state(held.state_before)
        self._predict(trial, held.t_before, held.t)
        trial.scale_covariance(held.d2 / self._gate)
        trial.update(held.z, held.r)
        self._predict(trial, held.t, tc)
        return trial if self._distance2(trial, z, r) <= self._gate else None

    def _out_of_order(self, z: FloatArray, tc: float, r: FloatArray) -> FrameOutcome:
        """Apply a frame captured before the last applied one, then re-apply the frames after it."""
        entries = [e for e in self._history if e.state is not None]
        earlier = [i for i, e in enumerate(entries) if e.t < tc - _EPS]
        if not earlier:
            self.stats.too_late += 1
            return "too_late"
        assert self._filter is not None
        base = entries[earlier[-1]]
        later = [e for e in entries if e.t > base.t + _EPS]
        filt = self._filter
        filt.set_state(base.state)
        self._history = deque(e for e in self._history if e.t <= base.t + _EPS)
        before = filt.get_state()
        self._predict(filt, base.t, tc)
        accepted = self._distance2(filt, z, r) <= self._gate
        if accepted:
            self._apply(filt, z, tc, r)
            t_last = tc
        else:
            filt.set_state(before)
            self.stats.rejected += 1
            t_last = base.t
        for e in later:  # their decisions stand: re-apply them in order
            self._predict(filt, t_last, e.t)
            filt.update(e.z, e.r)
            self._history.append(_Applied(e.t, e.z, filt.get_state(), e.r))
            t_last = e.t
        self._t_post = t_last
        self._held = None
        return "accepted" if accepted else "rejected"

    # -- the estimate between frames -----------------------------------------------------------------------
    def estimate_at(self, t: float) -> CarEstimate | None:
        """The last posterior carried forward to ``t``: the model's mean motion, the covariance through its
        linearization (the IMM's combined estimate, with its modes' process noise weighted by probability)."""
        filt = self._filter
        if filt is None:
            return None
        posterior = self._posterior
        if posterior is None or posterior[0] != self._t_post or posterior[2] is not filt.x:
            # a new posterior (a frame applied, refused and restored, or a restart: each gives the filter a new
            # mean array): its copy, shared by the estimates until the next frame, and a fresh cache of the
            # process noise per interval
            posterior = (self._t_post, filt.x.copy(), filt.x)
            self._posterior = posterior
            self._carry_q.clear()
        x, p = posterior[1].copy(), filt.P.copy()
        interval = t - self._t_post
        if interval > _EPS:
            x, p = self._carry(filt, x, p, interval)
        x[YAW] = wrap_angle(float(x[YAW]))
        v = float(x[SPEED])
        mu = filt.mu.copy() if isinstance(filt, filters.HeadingIMM) else np.zeros(0)
        return CarEstimate(
            t=t,
            position=x[POS].copy(),
            yaw=float(x[YAW]),
            speed=v,
            velocity=np.array([v * math.cos(x[YAW]), v * math.sin(x[YAW]), 0.0]),
            x=x,
            P=p,
            mode_probabilities=mu,
            t_posterior=self._t_post,
            x_posterior=posterior[1],
            layout=PAPER_LAYOUT if x.shape[0] == len(PAPER_LAYOUT) else CTRA_LAYOUT,
        )

    def _carry(
        self, filt: ModelEKF | HeadingIMM, x: FloatArray, p: FloatArray, interval: float
    ) -> tuple[FloatArray, FloatArray]:
        if self._inputs is not None:  # the paper's model with the known inputs: integrate them
            steps = max(1, round(interval / self.dt))
            h = interval / steps
            f = np.eye(self.dim)
            for i in range(steps):
                u = self._known_u(float(x[SPEED]), self._t_post + i * h)
                f = unicycle_jacobian(x, h) @ f
                x = unicycle_f(x, h, u)
            q = self._filter_q(filt, interval)
            return x, f @ p @ f.T + q
        if self.dim == CTRA_DIM:
            rate, acc = float(x[YAW_RATE]), float(x[ACCEL])
        else:
            rate, acc = 0.0, 0.0
        f = MODELS["ctra"].jacobian(x, interval) if self.dim == CTRA_DIM else unicycle_jacobian(x, interval)
        px, py, pz, heading, speed = (float(c) for c in x[:PAPER_DIM])
        ex, ey, ez, eyaw, ev = unicycle_arc(px, py, pz, heading, speed, rate, acc, interval)
        out = x.copy()
        out[:PAPER_DIM] = (ex, ey, ez, eyaw, ev)
        return out, f @ p @ f.T + self._filter_q(filt, interval)

    def _filter_q(self, filt: ModelEKF | HeadingIMM, interval: float) -> FloatArray:
        """The process noise over ``interval`` (the IMM's, weighted by its mode probabilities), made once per
        posterior and interval."""
        key = round(interval, 9)
        q = self._carry_q.get(key)
        if q is None:
            if isinstance(filt, filters.HeadingIMM):
                q = sum(
                    (mu * f.q_of(interval) for f, mu in zip(filt.filters, filt.mu, strict=True)),
                    np.zeros_like(filt.P),
                )
            else:
                q = filt.q_of(interval)
            self._carry_q[key] = q
        return q
