"""The metrics JSON of a run (a contract: ``quadtrack run --metrics`` and every line of a bench's
``results.jsonl``). Tracking error e(t) = p_quad(t) - (p_car(t) + offset), true positions, per control step;
"steady" is the second half of the run; ``settle_time_s`` is the first time after which |e| stays below
``SETTLE_M`` to the end (null if never)."""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from sim.loop import Outcome, Trace

SETTLE_M = 0.10
SCHEMA_VERSION = 1


TRACKING_KEYS = (
    "pos_rmse_m",
    "pos_rmse_steady_m",
    "pos_err_max_steady_m",
    "vel_rmse_steady_mps",
    "pos_err_final_m",
    "settle_time_s",
)
ESTIMATION_KEYS = ("pos_rmse_m", "yaw_rmse_rad", "speed_rmse_mps")


def failed(scenario: str, seed: int, reason: str, wall_time_s: float) -> dict[str, Any]:
    """The metrics of a run that could not produce any (an error inside it): status ``error``, nulls."""
    return {
        "schema_version": SCHEMA_VERSION,
        "scenario": scenario,
        "seed": seed,
        "status": "error",
        "reason": reason,
        "sim_time_s": 0.0,
        "wall_time_s": wall_time_s,
        "realtime_factor": None,
        "tracking": dict.fromkeys(TRACKING_KEYS),
        "estimation": dict.fromkeys(ESTIMATION_KEYS),
        "prediction": {"pos_rmse_horizon_m": None},
        "solver": {"solves": 0, "not_solved": 0, "solve_ms_median": None, "solve_ms_p99": None, "iters_max": 0},
        "camera": {"measurements": 0, "dropped": 0, "rejected": 0},
    }


def _rms(x: np.ndarray) -> float | None:
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else None


def _num(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def tracking_error(trace: Trace) -> np.ndarray:
    """(K, 3) tracking error at every control step."""
    return trace.view("quad_pos") - trace.view("target")


def compute(trace: Trace, outcome: Outcome, scenario: str, seed: int) -> dict[str, Any]:
    k = trace.steps
    err = tracking_error(trace)
    norm = np.linalg.norm(err, axis=1) if k else np.zeros(0)
    half = k // 2
    steady = norm[half:]
    vel_err = trace.view("quad_vel") - trace.view("car_vel")
    settle: float | None = None
    if k:
        above = np.nonzero(norm >= SETTLE_M)[0]
        if above.size == 0:
            settle = 0.0
        elif above[-1] < k - 1:
            settle = float(trace.t[above[-1] + 1])
    valid = trace.view("est_valid")
    est_err = trace.view("est_pos")[valid] - trace.view("car_pos")[valid]
    yaw_err = np.remainder(trace.view("est_yaw")[valid] - trace.view("car_yaw")[valid] + np.pi, 2 * np.pi) - np.pi
    speed_err = trace.view("est_speed")[valid] - trace.view("car_speed")[valid]
    p = trace.horizon
    pred_idx = np.nonzero(valid[: max(0, k - p)])[0]
    pred_err = trace.pred_car[pred_idx, p - 1] - trace.car_pos[pred_idx + p]
    solve_ms = trace.view("solve_ms")
    return {
        "schema_version": SCHEMA_VERSION,
        "scenario": scenario,
        "seed": seed,
        "status": outcome.status,
        "reason": outcome.reason,
        "sim_time_s": float(outcome.sim_time_s),
        "wall_time_s": float(outcome.wall_time_s),
        "realtime_factor": float(outcome.sim_time_s / outcome.wall_time_s) if outcome.wall_time_s > 0 else None,
        "tracking": {
            "pos_rmse_m": _num(_rms(norm)),
            "pos_rmse_steady_m": _num(_rms(steady)),
            "pos_err_max_steady_m": _num(float(steady.max())) if steady.size else None,
            "vel_rmse_steady_mps": _num(_rms(np.linalg.norm(vel_err[half:], axis=1))),
            "pos_err_final_m": _num(float(norm[-1])) if k else None,
            "settle_time_s": settle,
        },
        "estimation": {
            "pos_rmse_m": _num(_rms(np.linalg.norm(est_err, axis=1))),
            "yaw_rmse_rad": _num(_rms(yaw_err)),
            "speed_rmse_mps": _num(_rms(speed_err)),
        },
        "prediction": {"pos_rmse_horizon_m": _num(_rms(np.linalg.norm(pred_err, axis=1)))},
        "solver": {
            "solves": int(outcome.solves),
            "not_solved": int(outcome.not_solved),
            "solve_ms_median": _num(float(np.median(solve_ms))) if solve_ms.size else None,
            "solve_ms_p99": _num(float(np.percentile(solve_ms, 99))) if solve_ms.size else None,
            "iters_max": int(trace.view("iterations").max()) if k else 0,
        },
        "camera": {
            "measurements": int(outcome.measurements),
            "dropped": int(outcome.dropped),
            "rejected": int(outcome.rejected),
        },
        "stages_s": {name: float(v) for name, v in outcome.stage_s.items()},
    }


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename: never a truncated file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_json(path: Path, metrics: dict[str, Any]) -> None:
    write_atomic(path, json.dumps(metrics, indent=2) + "\n")
