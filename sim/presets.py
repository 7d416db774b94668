"""Named presets a scenario can start from (``preset: realistic``); the file's own keys win over the preset's.

``realistic``: the world a 1.2 kg quadrotor flies in outdoors, each number from a simulator or a vehicle that uses
it (the realistic-world page's provenance table gives the file each comes from):

- rotor lag 0.03 s: MRS UAV simulator's F450 (1/80 s up, 1/40 s down in its Gazebo model), PX4 SITL's iris 12.5
  ms up / 25 ms down;
- drag 0.12 / 0.12 / 0.24 N per m/s: MRS's F450 body drag F = -c m v with c = 0.1 (xy) and 0.2 (z) per second at
  1.2 kg; quadratic 0.01 / 0.01 / 0.02 N per (m/s)^2 (RotorPy's parasitic coefficients are of this size);
- wind 3 m/s mean (PX4's windy world blows 4 m/s), Dryden gusts sigma_u / sigma_v / sigma_w 1 / 1 / 0.5 m/s in
  the mean wind's axes (RotorPy's Dryden default is 1 m/s per axis at 2 m altitude; vertical turbulence is weaker
  near the ground: MIL-F-8785C's sigma_u / sigma_w is 1.98 at 2 m, 1.02 / 1.02 / 0.51 m/s for a 10 kn W20);
- the quad's state estimate: 100 Hz, 10 ms late, 5 mm white noise and a 5 cm drift (10 s correlation) in position,
  3 cm/s in velocity, 0.01 rad in attitude, 0.005 rad/s in rates (RotorS' noisy odometry: 1 cm, ~1 deg, delayed);
- mass and inertia 20 % off what the autopilot was told (a load carried, a bigger battery);
- the camera sees the car relative to itself (``camera.frame: body``); offset-free MPC on.
"""

from __future__ import annotations

from typing import Any

PRESETS: dict[str, dict[str, Any]] = {
    "realistic": {
        "world": {
            "wind": {"mean_mps": [3.0, 0.0, 0.0], "gust_sd_mps": [1.0, 1.0, 0.5]},
            "drag": {"linear_nspm": [0.12, 0.12, 0.24], "quadratic_nspm2": [0.01, 0.01, 0.02]},
        },
        "quad": {
            "rotor_time_constant_s": 0.03,
            "model_error": {"mass": 0.2, "inertia": 0.2},
            "sensing": {
                "rate_hz": 100,
                "latency_s": 0.01,
                "position_sd_m": 0.005,
                "position_drift_sd_m": 0.05,
                "drift_correlation_s": 10.0,
                "velocity_sd_mps": 0.03,
                "attitude_sd_rad": 0.01,
                "rate_sd_rps": 0.005,
            },
        },
        "camera": {"frame": "body"},
        "mpc": {"offset_free": True},
    },
}


def merged(preset: dict[str, Any], data: dict[str, Any]) -> dict[str, Any]:
    """``preset`` with ``data`` laid over it, section by section (data wins)."""
    out = dict(preset)
    for key, value in data.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merged(out[key], value)
        else:
            out[key] = value
    return out
