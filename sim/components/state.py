"""The quad's own state as its state estimator delivers it to the autopilot: sampled at a rate, late, noisy.

A real autopilot flies on an estimate (visual-inertial odometry, GNSS-INS), not on the truth. This sensor
samples MuJoCo's state at ``rate_hz``, adds white noise to position, velocity, attitude and body rates, a slowly
varying position error (a first-order Gauss-Markov drift, like an odometry's), and delivers each sample
``latency_s`` after it was taken. Without a ``quad.sensing`` section the autopilot receives the exact state at
the control step (the paper's setting).
"""

from __future__ import annotations

import math
from typing import Annotated

import numpy as np
from pydantic import Field

from quadtrack.contracts import QuadTruth, SensedTruth, StateMeasurement, TraceColumn
from quadtrack.geometry import wrap_angle
from quadtrack.section import NonNegative, Section
from quadtrack.settings import Setting
from quadtrack.world.noise import GaussMarkov, LatencyQueue


class SensingConfig(Section):
    """The quad's state estimate (the scenario's ``quad.sensing`` section): rate, delay and errors."""

    rate_hz: Annotated[
        int,
        Field(gt=0, le=1000, strict=True),
        Setting("Hz", "sample rate (divides the physics rate)"),
    ] = 100
    latency_s: Annotated[float, Field(ge=0.0, le=0.5), Setting("s", "delay of each sample")] = 0.01
    position_sd_m: Annotated[NonNegative, Setting("m", "white position noise")] = 0.005
    position_drift_sd_m: Annotated[
        NonNegative,
        Setting("m", "slowly varying position error (Gauss-Markov), stationary std"),
    ] = 0.05
    drift_correlation_s: Annotated[float, Field(gt=0.0, le=3600.0), Setting("s", "its correlation time")] = 10.0
    velocity_sd_mps: Annotated[NonNegative, Setting("m/s", "white velocity noise")] = 0.03
    attitude_sd_rad: Annotated[NonNegative, Setting("rad", "white attitude noise")] = 0.01
    rate_sd_rps: Annotated[NonNegative, Setting("rad/s", "white body-rate noise")] = 0.005


class StateSensor:
    """Samples the quad's state every ``1 / rate_hz`` and delivers the samples ``latency_s`` late (a
    ``quadtrack.contracts.Sensor``). Its trace column ``drift_m`` is the truth of its slowly varying position error
    (``sensors.state.drift_m``): the frame the autopilot places the car in drifts by it."""

    columns = (TraceColumn("drift_m", (3,), "m", "the truth: the state estimate's slowly varying position error now"),)

    def __init__(self, config: SensingConfig, rng: np.random.Generator) -> None:
        self.config = config
        self._rng = rng
        self._period = 1.0 / config.rate_hz
        self._decay = math.exp(-self._period / config.drift_correlation_s)
        self._next = 0.0
        self._drift = GaussMarkov(config.position_drift_sd_m, 3, rng)  # stationary from the start
        self._queue: LatencyQueue[StateMeasurement] = LatencyQueue(lambda m: m.t + config.latency_s)
        self._started = False

    @property
    def drift_m(self) -> np.ndarray:
        """The position estimate's slowly varying error now (the truth, for tests and the metrics)."""
        return self._drift.value.copy()

    def row(self) -> dict[str, object]:
        return {"drift_m": self.drift_m}

    @property
    def next_sample_s(self) -> float:
        return self._next

    def sample(self, truth: SensedTruth) -> None:
        """Take a sample of the true state at ``truth.t``. Before the run starts the quad sits at its start: at
        the first sample, one taken a latency earlier is there to be delivered at once."""
        if not self._started:
            self._started = True
            self._capture(truth.t - self.config.latency_s, truth.quad)
            self._next = truth.t
        self._capture(truth.t, truth.quad)

    def _capture(self, t: float, quad: QuadTruth) -> None:
        c = self.config
        self._drift.step(self._decay)
        noise = self._rng.standard_normal(12)
        rpy = quad.rpy_rad + c.attitude_sd_rad * noise[6:9]
        rpy[2] = wrap_angle(float(rpy[2]))
        self._queue.push(
            StateMeasurement(
                t,
                quad.position_m + self._drift.value + c.position_sd_m * noise[0:3],
                quad.velocity_mps + c.velocity_sd_mps * noise[3:6],
                rpy,
                quad.body_rates_rps + c.rate_sd_rps * noise[9:12],
            )
        )
        self._next += self._period

    def read(self, t: float) -> StateMeasurement | None:
        """The newest sample delivered by time ``t`` and not read before (``None``: none new)."""
        return self._queue.newest(t)


class ExactStateSensor:
    """The quad's exact state at every control step, at once (no ``quad.sensing``: the paper's setting)."""

    def __init__(self, control_dt: float) -> None:
        self._dt = control_dt
        self._k = 0
        self._latest: StateMeasurement | None = None

    @property
    def next_sample_s(self) -> float:
        return self._k * self._dt  # the loop's own clock, the same float

    def sample(self, truth: SensedTruth) -> None:
        quad = truth.quad
        self._latest = StateMeasurement(truth.t, quad.position_m, quad.velocity_mps, quad.rpy_rad, quad.body_rates_rps)
        self._k += 1

    def read(self, t: float) -> StateMeasurement | None:
        latest, self._latest = self._latest, None
        return latest
