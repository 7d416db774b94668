"""The learned policy's observation and its network, in numpy: what the training script trains and what the
``ppo`` controller flies are these same functions.

The observation (``FEATURES``, 13 numbers) is the quad's error from the point it should be at, in the frame of the
quad's heading (so one policy serves every direction of travel), its attitude and body rates:

- ``error_m`` (3): the quad's position less the target's (the car's estimated position plus the tracking offset),
  turned by the quad's heading into its level frame (x forward, y left, z up), clipped to 3 m;
- ``velocity_error_mps`` (3): the same for the velocities, clipped to 3 m/s;
- ``roll``, ``pitch`` (rad), ``sin`` and ``cos`` of the heading error (the quad's heading less the target's);
- ``body_rates`` (3): rad/s, over 3.

The action (4, in [-1, 1]) is the ``ctbr`` action of ``quadtrack/Track-v0``: the collective thrust normalized over
the rotors' summed range, and the body rates in rad/s, so within 1 rad/s (the network's output is clipped to
[-1, 1], in training as in flight; the env's own limits, ``MAX_RATES_RPS``, are wider).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

FEATURES = 13
MAX_RATES_RPS = (3.0, 3.0, 1.5)  # the env's default ctbr rate limits, which the policy was trained with
WEIGHTS = Path(__file__).with_name("weights.npz")


def features(
    position: np.ndarray,
    velocity: np.ndarray,
    rpy: np.ndarray,
    rates: np.ndarray,
    target_position: np.ndarray,
    target_velocity: np.ndarray,
    target_yaw: np.ndarray,
) -> np.ndarray:
    """The observation (..., 13) of quads (arrays of shape (..., 3), the target's yaw (...,)): see the module."""
    yaw = rpy[..., 2]
    c, s = np.cos(yaw), np.sin(yaw)
    e = position - target_position
    ev = velocity - target_velocity
    out = np.empty((*yaw.shape, FEATURES))
    out[..., 0] = c * e[..., 0] + s * e[..., 1]
    out[..., 1] = -s * e[..., 0] + c * e[..., 1]
    out[..., 2] = e[..., 2]
    out[..., 3] = c * ev[..., 0] + s * ev[..., 1]
    out[..., 4] = -s * ev[..., 0] + c * ev[..., 1]
    out[..., 5] = ev[..., 2]
    np.clip(out[..., 0:3], -3.0, 3.0, out=out[..., 0:3])
    np.clip(out[..., 3:6], -3.0, 3.0, out=out[..., 3:6])
    out[..., 6] = rpy[..., 0]
    out[..., 7] = rpy[..., 1]
    heading = yaw - target_yaw
    out[..., 8] = np.sin(heading)
    out[..., 9] = np.cos(heading)
    out[..., 10:13] = rates / 3.0
    return out


@dataclass(frozen=True)
class Policy:
    """A multilayer perceptron with tanh hidden layers and a linear output, clipped to [-1, 1] (the mean action of
    stable-baselines3's ``MlpPolicy``): ``weights[k]`` (out, in) and ``biases[k]`` (out,) of each layer."""

    weights: tuple[np.ndarray, ...]
    biases: tuple[np.ndarray, ...]

    @classmethod
    def load(cls, path: str | Path = WEIGHTS) -> Policy:
        """The layers saved in ``path`` (``w0, b0, w1, b1, ...``)."""
        with np.load(path) as data:
            count = sum(1 for key in data.files if key.startswith("w"))
            if count == 0:
                raise ValueError(f"{path}: no layers (w0, b0, ...) in the file")
            weights = tuple(np.asarray(data[f"w{k}"], dtype=float) for k in range(count))
            biases = tuple(np.asarray(data[f"b{k}"], dtype=float) for k in range(count))
        if weights[0].shape[1] != FEATURES or weights[-1].shape[0] != 4:
            raise ValueError(f"{path}: the network takes {weights[0].shape[1]} inputs and gives {weights[-1].shape[0]}")
        return cls(weights, biases)

    def save(self, path: str | Path) -> None:
        arrays: dict[str, Any] = {}
        for k, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            arrays[f"w{k}"], arrays[f"b{k}"] = w.astype(np.float32), b.astype(np.float32)
        np.savez_compressed(path, **arrays)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """The action (..., 4) of observations (..., 13)."""
        h = np.asarray(obs, dtype=float)
        last = len(self.weights) - 1
        for k, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            h = h @ w.T + b
            if k < last:
                h = np.tanh(h)
        return np.clip(h, -1.0, 1.0)
