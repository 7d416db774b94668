"""The two noise pieces every simulated part shares: a first-order Gauss-Markov process and a latency queue.

- ``GaussMarkov``: x <- a x + sigma sqrt(1 - a^2) n with a = exp(-dt / tau) (the exact discretization of a
  first-order Gauss-Markov, or Ornstein-Uhlenbeck, process with stationary standard deviation sigma and
  correlation time tau), started from its stationary distribution. The quad's odometry drift, the random
  driver's inputs and the first-order gust model are this process (Dryden's gusts are second order across the
  wind, ``quadtrack.world.aero``).
- ``LatencyQueue``: messages stamped with their capture time, handed out once their delivery time has come.

Nothing here knows MuJoCo or the autopilot.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from typing import Generic, TypeVar

import numpy as np

from quadtrack.geometry import FloatArray

_EPS = 1e-9
T = TypeVar("T")


def gauss_markov_step(x: FloatArray, a: float | FloatArray, sd: float | FloatArray, n: FloatArray) -> FloatArray:
    """One step of a stationary first-order Gauss-Markov process: ``a x + sd sqrt(1 - a^2) n``, with ``a`` the
    step's decay exp(-dt / tau) (a scalar or one per axis), ``sd`` the stationary standard deviation and ``n``
    standard normal draws of ``x``'s shape."""
    if isinstance(a, float):
        return a * x + sd * math.sqrt(1.0 - a * a) * n
    return a * x + sd * np.sqrt(1.0 - a * a) * n


class GaussMarkov:
    """A first-order Gauss-Markov process of ``size`` axes with stationary standard deviation ``sd`` (scalar or
    per axis), drawn from ``rng`` and started from its stationary distribution."""

    def __init__(self, sd: float | FloatArray, size: int, rng: np.random.Generator) -> None:
        self.sd = sd if isinstance(sd, float) else np.asarray(sd, dtype=float)
        self._rng = rng
        self.value: FloatArray = self.sd * rng.standard_normal(size)

    def step(self, a: float | FloatArray) -> FloatArray:
        """Advance by one step whose decay is ``a`` = exp(-dt / tau); returns the new value."""
        self.value = gauss_markov_step(self.value, a, self.sd, self._rng.standard_normal(self.value.shape))
        return self.value


class LatencyQueue(Generic[T]):
    """Messages in capture order, each handed out once ``now >= its delivery time`` (to 1e-9 s)."""

    def __init__(self, delivery_time: Callable[[T], float]) -> None:
        self._due = delivery_time
        self._pending: deque[T] = deque()

    def __len__(self) -> int:
        return len(self._pending)

    def push(self, message: T) -> None:
        self._pending.append(message)

    def pop(self, now: float) -> T | None:
        """The oldest message due by ``now`` (``None`` if none is)."""
        if self._pending and self._due(self._pending[0]) <= now + _EPS:
            return self._pending.popleft()
        return None

    def newest(self, now: float) -> T | None:
        """Every message due by ``now`` taken off; the newest of them (``None`` if none was due)."""
        latest = None
        while self._pending and self._due(self._pending[0]) <= now + _EPS:
            latest = self._pending.popleft()
        return latest
