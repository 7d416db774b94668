"""A sensor from outside quadtrack, in one file: a GPS-like fix of the car's position (a tracker on the car,
radioed to the quad), at ``rate_hz`` with white noise of ``noise_m`` per horizontal axis. Flown by import path
(``sensors: {gps: {kind: "plugin_gps:CarGPS", params: {...}}}``); it knows nothing of quadtrack but the contract's
``SensorContext``, ``SensedTruth`` and ``TraceColumn``. Its columns go into the run's trace
(``sensors.gps.fix_m``, ``sensors.gps.fresh``) and its summary into the metrics (``components``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from quadtrack.contracts import SensedTruth, SensorContext, TraceColumn


@dataclass(frozen=True)
class Fix:
    t: float
    position_m: np.ndarray  # (3,): x, y noisy; z as the ground's


class GPSParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    rate_hz: float = Field(1.0, gt=0)
    noise_m: float = Field(2.0, ge=0)


class CarGPS:
    Params = GPSParams
    columns = (
        TraceColumn("fix_m", (3,), "m", "the newest fix of the car's position"),
        TraceColumn("fresh", (), "", "a fix arrived at this step", bool),
    )

    def __init__(self, context: SensorContext, params: GPSParams) -> None:
        self._period = 1.0 / params.rate_hz
        self._noise = params.noise_m
        self._rng = context.rng
        self._next = 0.0
        self._fix: Fix | None = None
        self._last: Fix | None = None
        self._fresh = False

    @property
    def next_sample_s(self) -> float:
        return self._next

    def sample(self, truth: SensedTruth) -> None:
        position = np.array(truth.car_position, dtype=float)
        position[0:2] += self._noise * self._rng.standard_normal(2)
        self._fix = Fix(truth.t, position)
        self._next += self._period

    def read(self, t: float) -> Fix | None:
        fix, self._fix = self._fix, None
        self._fresh = fix is not None
        self._last = fix or self._last
        return fix

    def row(self) -> dict[str, object]:
        return {"fix_m": None if self._last is None else self._last.position_m, "fresh": self._fresh}

    def summary(self, columns: dict[str, np.ndarray]) -> dict[str, object]:
        return {"fixes": int(columns["fresh"].sum())}
