"""Offset-free flight: the quad's state carried over short intervals, and a disturbance observer.

The autopilot's state measurement is late and the world pushes on the quad with forces its model lacks (a heavier
airframe than it was told, drag, wind). Two small pieces deal with that:

- ``Propagator``: the hover model (``control.model``) integrated exactly (zero-order hold) over any interval with
  the wrench commands that were in force in it and a constant acceleration disturbance d. It carries a late
  measurement forward to now, and predicts what the next measurement should be.
- ``DisturbanceObserver``: each new measurement's velocity against that prediction; the error pulls the estimate
  of d (world frame, m/s^2) with a time constant. The MPC then predicts with d and shifts its thrust target to
  cancel it (the offset-free construction of Pannocchia and Rawlings, Maeder and Morari; ETH's mav_control_rw
  does the same for multirotors), so a constant push leaves no steady error.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from quadtrack.contracts import Airframe
from quadtrack.control.linear_model import INPUT_DIM, STATE_DIM, VEL, YAW, discretize, hover_continuous
from quadtrack.geometry import FloatArray, wrap_angle

DIST_DIM = 3


def disturbance_input() -> FloatArray:
    """B_d (12, 3): a constant acceleration disturbance acts on the velocity."""
    bd = np.zeros((STATE_DIM, DIST_DIM))
    bd[VEL, :] = np.eye(DIST_DIM)
    return bd


class CommandLog:
    """The wrench deviations from hover the autopilot commanded, each from the time it took effect, and what the
    rotors delivered: with a rotor lag tau the delivered wrench follows the command as w' = (u - w) / tau."""

    def __init__(self, rotor_tau: float = 0.0, keep_s: float = 1.0) -> None:
        self._tau = rotor_tau
        self._keep = keep_s
        self._log: deque[tuple[float, FloatArray, FloatArray]] = deque()  # (from, command, delivered then)

    def _delivered(self, entry: tuple[float, FloatArray, FloatArray], t: float) -> FloatArray:
        start, u, w0 = entry
        if self._tau <= 0.0:
            return u
        return u + (w0 - u) * np.exp(-(t - start) / self._tau)

    def delivered(self, t: float) -> FloatArray:
        """The wrench deviation the rotors deliver at ``t`` (the lag states of the model)."""
        entry = next((e for e in reversed(self._log) if e[0] <= t + 1e-12), None)
        return np.zeros(INPUT_DIM) if entry is None else self._delivered(entry, t)

    def add(self, t: float, wrench_deviation: FloatArray) -> None:
        self._log.append((t, np.asarray(wrench_deviation, dtype=float).copy(), self.delivered(t)))
        while len(self._log) > 1 and self._log[1][0] < t - self._keep:
            self._log.popleft()

    def pieces(self, t_from: float, t_to: float) -> list[tuple[float, FloatArray]]:
        """(duration, delivered wrench deviation averaged over it) of each piece of [t_from, t_to] between
        commands."""
        out: list[tuple[float, FloatArray]] = []
        log = self._log
        end = np.inf
        for i in range(len(log) - 1, -1, -1):  # newest first: only the last few commands cover the interval
            entry = log[i]
            start, u, _ = entry
            lo, hi = max(start, t_from), min(end, t_to)
            end = start
            if hi <= lo + 1e-12:
                if start <= t_from:
                    break
                continue
            h = hi - lo
            if self._tau <= 0.0:
                out.append((h, u))
            else:  # the mean of u + (w(lo) - u) exp(-s / tau) over s in [0, h]
                w_lo = self._delivered(entry, lo)
                out.append((h, u + (w_lo - u) * (self._tau / h) * -np.expm1(-h / self._tau)))
            if start <= t_from:
                break
        out.reverse()
        covered = sum(h for h, _ in out)
        if covered < (t_to - t_from) - 1e-12:  # before the first command: hover
            out.insert(0, ((t_to - t_from) - covered, np.zeros(INPUT_DIM)))
        return out


@dataclass(frozen=True, eq=False)
class _Step:
    a: FloatArray
    b: FloatArray
    bd: FloatArray


class Propagator:
    """The hover model at a heading, integrated exactly over intervals of any length (cached per length)."""

    def __init__(self, airframe: Airframe) -> None:
        self.airframe = airframe
        self._cache: dict[tuple[float, float], _Step] = {}

    def _step(self, yaw: float, h: float) -> _Step:
        key = (round(yaw, 9), round(h, 9))
        step = self._cache.get(key)
        if step is None:
            a_c, b_c = hover_continuous(self.airframe, yaw)
            a, b_all = discretize(a_c, np.hstack([b_c, disturbance_input()]), h)
            step = _Step(a, b_all[:, :INPUT_DIM], b_all[:, INPUT_DIM:])
            if len(self._cache) > 256:
                self._cache.clear()
            self._cache[key] = step
        return step

    def propagate(
        self, x: FloatArray, yaw: float, pieces: list[tuple[float, FloatArray]], disturbance: FloatArray
    ) -> FloatArray:
        """State ``x`` (12,) carried through ``pieces`` of constant input, linearized at heading ``yaw``."""
        out = np.array(x, dtype=float)
        for h, u in pieces:
            s = self._step(yaw, h)
            dev = out.copy()
            dev[YAW] = wrap_angle(float(dev[YAW]) - yaw)
            out = s.a @ dev + s.b @ u + s.bd @ disturbance
            out[YAW] += yaw
        return out


OBSERVER_TIME_CONSTANT_S = 0.5  # how fast an offset-free disturbance estimate follows (the autopilot's, the NMPC's)


class DisturbanceObserver:
    """A constant acceleration disturbance (3,), world frame, from velocity prediction errors.

    Attributes:
        time_constant_s: how fast the estimate follows a change of the disturbance (it filters the velocity
            measurement's noise over about this time).
        limit_mps2: the estimate is held within +- this per axis.
    """

    def __init__(self, time_constant_s: float = OBSERVER_TIME_CONSTANT_S, limit_mps2: float = 8.0) -> None:
        self.time_constant_s = time_constant_s
        self.limit_mps2 = limit_mps2
        self.estimate = np.zeros(DIST_DIM)

    def update(self, measured_velocity: FloatArray, predicted_velocity: FloatArray) -> FloatArray:
        """One new measurement against its prediction (made with the current estimate); returns the estimate."""
        error = np.asarray(measured_velocity, dtype=float) - predicted_velocity
        limit = self.limit_mps2
        self.estimate = np.minimum(np.maximum(self.estimate + error / self.time_constant_s, -limit), limit)
        return self.estimate
