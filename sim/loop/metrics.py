"""The metrics of a run: a contract (``quadtrack run --metrics`` and every line of a bench's ``results.jsonl``).

The contract is the typed ``Metrics`` model below: ``compute`` fills it from a trace, ``Metrics.failed`` is the
record of a run that crashed, and the site's metrics reference is ``contract_table()`` (a test keeps them equal). Fields
are only ever added, never renamed.

Tracking error e(t) = p_quad(t) - (p_car(t) + offset), true positions, per control step. "Steady" is the part
of the run after ``STEADY_FROM`` of it (the second half); ``settle_time_s`` is the first time after which |e|
stays below ``SETTLE_M`` to the end (null if never).
"""

from __future__ import annotations

import json
import math
import os
import tempfile
import typing
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, Self

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, create_model

from quadtrack.contracts import CHATTER_S, PHASES
from quadtrack.geometry import wrap_angles
from quadtrack.loop.closed_loop import TRACKING, Outcome, Trace
from quadtrack.plugins import fixtures

if TYPE_CHECKING:  # the metrics read a scenario's settings, not its schema
    from quadtrack.scenario import Scenario

SETTLE_M = 0.10  # the settle band: |e| below it from the settle time to the end
STEADY_FROM = 0.5  # "steady" is the run from this fraction of its steps on (the second half)
# 2: ``stages_s`` names its stages ``control`` and ``actuation`` (1: ``mpc`` and ``allocation``); every other field
# is as in 1
SCHEMA_VERSION = 2

RunStatus = Literal["ok", "not_tracking", "diverged", "interrupted", "error"]
WorldKind = Literal["ideal", "realistic", "custom"]


def _f(unit: str, meaning: str, **default: Any) -> Any:
    return Field(description=meaning, json_schema_extra={"unit": unit}, **default)


class _Part(BaseModel):
    model_config = ConfigDict(extra="forbid")


class Tracking(_Part):
    pos_rmse_m: float | None = _f("m", "RMS of |e| over the whole run")
    pos_rmse_steady_m: float | None = _f("m", "RMS of |e| over the steady part")
    pos_err_max_steady_m: float | None = _f("m", "largest |e| in the steady part")
    vel_rmse_steady_mps: float | None = _f("m/s", "RMS of the quad's velocity error against the car's, steady part")
    pos_err_final_m: float | None = _f("m", "|e| at the last step")
    pos_bias_steady_m: float | None = _f("m", "norm of the mean error vector over the steady part (a steady offset)")
    settle_time_s: float | None = _f("s", f"first time after which |e| stays below {SETTLE_M:g} m (null: never)")
    losses: int | None = _f(
        "",
        "times the car was lost: no camera frame taken for more than `quad.lost_after_s` (the autopilot's own "
        "rule) after one (from the first frame on, over the tracking part; null: no run)",
        default=None,
    )
    reacquire_s: float | None = _f(
        "s",
        "the longest time between the last frame before a loss and the first after it (null: none ended)",
        default=None,
    )
    lost_at_end: bool | None = _f(
        "", "the car was lost when the tracking part ended (a loss not reacquired; null: no run)", default=None
    )
    acquire_s: float | None = _f(
        "s",
        "the first frame's capture time, from the run's start: the wait for the car before tracking began, which "
        "losses do not count (null: no frame, or no run)",
        default=None,
    )
    acquired: bool | None = _f("", "a frame of the car came at all (null: no run)", default=None)


class Estimation(_Part):
    pos_rmse_m: float | None = _f("m", "RMS of the car estimate's position error, from its first frame")
    yaw_rmse_rad: float | None = _f("rad", "RMS of the car estimate's heading error")
    speed_rmse_mps: float | None = _f("m/s", "RMS of the car estimate's speed error")
    pos_nees_steady: float | None = _f(
        "",
        "mean NEES of the estimate's position (error' P^-1 error, 3 dof) over the steady part (a landing run's: "
        "from the middle of its tracking part on), at the steps where it tracks a car it can see (a camera frame "
        "in the last 1 s, the quad's feet more than 0.25 m above the car's pad); consistent: 3",
    )
    pos_nees_steady_own: float | None = _f(
        "",
        "the same NEES against the car's position in the quad's own drifting frame (the truth plus the state "
        "estimate's slowly varying error, `sensors.state.drift_m`), what the estimator can know of; null without "
        "`quad.sensing`",
        default=None,
    )


class PredictionScores(_Part):
    pos_rmse_horizon_m: float | None = _f(
        "m", "RMS error of the car position predicted for the end of the horizon, against where the car was then"
    )


class Solver(_Part):
    solves: int = _f("", "the controller's solves (one per control step for an MPC; 0 for one that solves nothing)")
    not_solved: int = _f("", "solves that did not reach OSQP's tolerance (the previous plan or hover was applied)")
    solve_ms_median: float | None = _f(
        "ms", "median solve time (thread CPU time, building the QP included; null without solves)"
    )
    solve_ms_p99: float | None = _f("ms", "99th percentile of the solve time")
    iters_max: int = _f("", "most OSQP iterations in one solve")


class PartRecord(_Part):
    kind: str = _f("", "the part's kind as the scenario names it (a registered name or an import path)")
    target: str = _f("", "the object it resolved to, module:attribute")
    package: str | None = _f("", "the installed distribution that provides it (null: none)")
    version: str | None = _f("", "that distribution's version")
    sha256: str | None = _f(
        "",
        "an import path's module file: the first 16 hex digits of its sha256 (null: a registered plugin)",
        default=None,
    )
    params: dict[str, Any] | None = _f(
        "", "its params as the scenario gives them (null: a part handed to the factory in code)", default=None
    )


class Provenance(_Part):
    version: str = _f("", "quadtrack's version")
    commit: str | None = _f("", "the git commit of quadtrack's source (+: uncommitted changes; null: not a checkout)")


class Algorithm(_Part):
    label: str = _f("", "the algorithm combination's name (scenario key algorithm_label, else derived from the kinds)")
    parts: dict[str, PartRecord] = _f(
        "",
        "each part the run built, by role (estimator, predictor, controller, autopilot): its kind, target "
        "(module:attribute), package and version (null: not from an installed distribution), an import path's "
        "file hash (sha256) and the params the scenario gives it",
    )
    quadtrack: Provenance


class Compute(_Part):
    step_ms_median: float | None = _f(
        "ms", "median wall time of the autopilot's step (estimation, prediction, control), observation to command"
    )
    step_ms_p99: float | None = _f("ms", "its 99th percentile (null: no step)")


class Actuation(_Part):
    clipped_steps: int = _f(
        "", "control steps whose command asked a rotor for a thrust outside its range (clipped to the range)"
    )


class CameraCounts(_Part):
    measurements: int = _f("", "camera frames delivered to the autopilot")
    dropped: int = _f("", "frames lost (dropouts, outages, car out of view)")
    rejected: int = _f("", "delivered frames the estimator refused (gated out and not re-accepted as a maneuver)")
    reaccepted: int = _f("", "frames first gated out, then applied when the next frame showed a maneuver")
    outliers: int = _f("", "delivered frames with an injected gross error (camera.outlier_prob)")
    outliers_rejected: int = _f("", "of those, the ones the estimator refused")
    in_view_fraction: float | None = _f(
        "",
        "fraction of the control steps from the first frame on (the tracking part) at which the car's fiducial was "
        "whole inside the down camera's picture (the truth's geometry: whether or not it was hidden or detected; a "
        "shim's view cone: the car's origin inside it)",
        default=None,
    )


class Landing(_Part):
    """How a landing went (runs with ``quad.mission.kind: land``), from the truth: the feet on the pad."""

    success: bool = _f(
        "",
        "the quad came to stand on the pad, upright, for at least 2 s (touchdowns that bounced off before it, if "
        "any, do not count against it: the touchdown figures are of the one that held)",
    )
    attempts: int = _f("", "descents the autopilot began (an aborted one climbs back and tries again)")
    touchdown_time_s: float | None = _f("s", "when a foot first touched the pad (null: never)")
    position_error_m: float | None = _f("m", "gear centre to pad centre at touchdown, horizontal")
    vertical_speed_mps: float | None = _f("m/s", "the quad's sink speed relative to the car just before touchdown")
    horizontal_speed_mps: float | None = _f("m/s", "its horizontal speed relative to the car just before touchdown")
    stayed_s: float | None = _f("s", "time on the pad from that touchdown (gaps under 0.1 s are contact chatter)")
    reason: str | None = _f("", "why it failed: timed out, missed, bounced, slid off, tipped (null on success)")


class RunMetrics(_Part):
    """One run's metrics (``Metrics``: these and, after ``landing``, each fixture's section and ``components``)."""

    schema_version: int = _f(
        "", "version of this contract (fields are only added; 2 renamed two keys of stages_s, see there)"
    )
    scenario: str = _f("", "scenario name")
    seed: int = _f("", "the run's seed")
    world: WorldKind = _f("", "ideal (the paper's world), realistic (preset: realistic) or custom (other effects)")
    status: RunStatus = _f(
        "",
        "ok; not_tracking (the run ended but never tracked: steady error above limits.max_steady_error_m, or "
        "never within the settle band, or it fell more than limits.max_distance_m behind its target, which ends "
        "the run); diverged (the quad was lost: flipped, on the ground, a non-finite state); interrupted "
        "(Ctrl-C, SIGTERM); error (a crash inside a bench run, or the autopilot raised or commanded what no rotor "
        "can take: the reason names the step; nothing of it was sent)",
    )
    reason: str | None = _f("", "why the run did not end ok (null if it did)")
    sim_time_s: float = _f("s", "simulated time")
    wall_time_s: float = _f("s", "wall-clock time of the loop")
    realtime_factor: float | None = _f("", "simulated time over wall time")
    tracking: Tracking
    estimation: Estimation
    prediction: PredictionScores
    solver: Solver
    camera: CameraCounts
    actuation: Actuation = Field(default_factory=lambda: Actuation(clipped_steps=0))
    compute: Compute = Field(default_factory=lambda: Compute(step_ms_median=None, step_ms_p99=None))
    stages_s: dict[str, float] = _f(
        "s",
        "wall time of each loop stage: physics, camera, estimation, prediction, control (the controller), "
        "actuation (allocating the command and applying it), recording (schema 1 called control mpc and "
        "actuation allocation)",
    )
    overrides: list[str] = _f("", "the --set overrides the run was made with (its scenario file is the rest)")
    algorithm: Algorithm | None = Field(
        default=None,
        description="what flew the run: the combination's label, each part's plugin and quadtrack's version "
        "(null: a run that failed before its parts were built)",
    )
    landing: Landing | None = Field(
        default=None, description="a landing run's outcome (null for tracking runs, whose metrics cover the run)"
    )

    @classmethod
    def failed(cls, scenario: str, seed: int, reason: str, wall_time_s: float, world: WorldKind = "ideal") -> Self:
        """The record of a run that could not produce any metrics (an error inside it): status ``error``."""
        nulls: dict[str, Any] = {name: None for name in Tracking.model_fields}
        return cls(
            schema_version=SCHEMA_VERSION,
            scenario=scenario,
            seed=seed,
            world=world,
            status="error",
            reason=reason,
            sim_time_s=0.0,
            wall_time_s=wall_time_s,
            realtime_factor=None,
            tracking=Tracking(**nulls),
            estimation=Estimation(pos_rmse_m=None, yaw_rmse_rad=None, speed_rmse_mps=None, pos_nees_steady=None),
            prediction=PredictionScores(pos_rmse_horizon_m=None),
            solver=Solver(solves=0, not_solved=0, solve_ms_median=None, solve_ms_p99=None, iters_max=0),
            camera=CameraCounts(measurements=0, dropped=0, rejected=0, reaccepted=0, outliers=0, outliers_rejected=0),
            stages_s={},
            overrides=[],
        )

    def to_dict(self) -> dict[str, Any]:
        """The JSON object (plain dicts, lists and numbers)."""
        return self.model_dump(mode="json")


COMPONENTS_MEANING = (
    "the world components' own sections (a car model's or a sensor's `summary`), by `car` and `sensors.NAME` (null: "
    "none gives one)"
)


def _with_sections() -> type[RunMetrics]:
    """``Metrics``: ``RunMetrics``, then each fixture's section (``Fixture.section``, its ``section_model``; null but
    for its mission's runs), then ``components``."""
    sections: dict[str, Any] = {
        cls.section: (cls.section_model | None, Field(default=None, description=cls.section_meaning))
        for cls in fixtures()
    }
    sections["components"] = (dict[str, Any] | None, Field(default=None, description=COMPONENTS_MEANING))
    return create_model("Metrics", __base__=RunMetrics, __doc__="One run's metrics.", __module__=__name__, **sections)


if TYPE_CHECKING:

    class Metrics(RunMetrics):
        components: dict[str, Any] | None = None

else:
    Metrics = _with_sections()


def dotted_keys(metrics: dict[str, Any], prefix: str = "") -> set[str]:
    """The dotted keys of a metrics object's leaves (``tracking.pos_rmse_m``...); ``stages_s`` counts as one."""
    keys: set[str] = set()
    for name, value in metrics.items():
        if isinstance(value, dict) and name != "stages_s":
            keys |= dotted_keys(value, f"{prefix}{name}.")
        else:
            keys.add(prefix + name)
    return keys


def contract_table() -> str:
    """The site's table of the metrics contract (docs/reference/metrics.md), made from the models above."""
    rows = ["| key | unit | meaning |", "| --- | --- | --- |"]

    def walk(model: type[BaseModel], prefix: str) -> None:
        for name, info in model.model_fields.items():
            sub = info.annotation
            parts = [a for a in typing.get_args(sub) if a is not type(None)]
            if len(parts) == 1 and isinstance(parts[0], type) and issubclass(parts[0], BaseModel):
                sub = parts[0]  # an optional section
            if isinstance(sub, type) and issubclass(sub, BaseModel):
                walk(sub, f"{prefix}{name}.")
                continue
            extra = info.json_schema_extra if isinstance(info.json_schema_extra, dict) else {}
            rows.append(f"| `{prefix}{name}` | {extra.get('unit', '')} | {info.description} |")

    walk(Metrics, "")
    return "\n".join(rows)


def _rms(x: np.ndarray) -> float | None:
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else None


def _num(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def tracking_error(trace: Trace) -> np.ndarray:
    """(K, 3) tracking error at every control step."""
    return trace.view("quad_pos") - trace.view("target")


def tracking_steps(trace: Trace, landing: bool) -> int:
    """How many steps the run tracked the car from its start: all of them, or a landing run's until the landing
    began (its first step in another phase than ``track``)."""
    if not landing:
        return trace.steps
    began = np.flatnonzero(trace.view("phase") != TRACKING)
    return int(began[0]) if began.size else trace.steps


def steady_start(steps: int) -> int:
    """The first step of the steady part of a run of ``steps`` steps."""
    return int(steps * STEADY_FROM)


def settle_time(t: np.ndarray, norm: np.ndarray) -> float | None:
    """The first time after which ``norm`` stays below ``SETTLE_M`` to the end; ``None`` if it never does."""
    if not norm.size:
        return None
    above = np.nonzero(norm >= SETTLE_M)[0]
    if above.size == 0:
        return 0.0
    if above[-1] < norm.size - 1:
        return float(t[above[-1] + 1])
    return None


SEEN_WITHIN_S = 1.0  # the estimator sees the car while its newest camera frame is at most this old
SEES_ABOVE_PAD_M = 0.25  # ... and the quad's feet are this high above the car's pad


def sees_car(trace: Trace) -> np.ndarray:
    """(K,) the steps at which the estimator tracks a car it can see: it has an estimate, a camera frame was
    taken in the last ``SEEN_WITHIN_S`` (not a coast through an outage), and the quad's feet are more than
    ``SEES_ABOVE_PAD_M`` above the car's pad. Lower, its down camera (6 cm above the feet, a 90 degree view) takes
    in less than the car's length, and standing on the pad it could not see the car under it at all, whatever
    the camera model delivers."""
    t = trace.view("t")
    seen = trace.view("est_valid").copy()
    taken = np.maximum.accumulate(np.asarray(trace.meas_t, dtype=float)) if trace.meas_t else np.zeros(0)
    last = np.searchsorted(taken, t + 1e-9, side="right") - 1  # the newest frame taken by each step
    seen &= last >= 0
    seen[seen] &= t[seen] - taken[last[seen]] <= SEEN_WITHIN_S + 1e-9
    return seen & ~(trace.view("gear_above_pad") <= SEES_ABOVE_PAD_M)  # NaN (not simulated): high enough


def in_view_fraction(trace: Trace, k: int) -> float | None:
    """The fraction of the first ``k`` steps, from the first frame's capture on, at which the car was in the
    camera's picture (``car_in_view``); ``None`` without a frame."""
    if not trace.meas_t or not k:
        return None
    t = trace.view("t")[:k]
    seen = trace.view("car_in_view")[:k][t >= min(trace.meas_t) - 1e-9]
    return _num(float(np.mean(seen))) if seen.size else None


def _lost_after(lost_after_s: float | None) -> float:
    """The time without a frame after which the car is lost: the scenario's ``quad.lost_after_s``, by default the
    autopilot's."""
    if lost_after_s is not None:
        return lost_after_s
    from quadtrack.control.autopilot import AutopilotConfig

    return AutopilotConfig.lost_after_s


def losses(trace: Trace, k: int, lost_after_s: float) -> dict[str, Any]:
    """``tracking.losses``, ``reacquire_s`` and ``lost_at_end`` over the first ``k`` steps: each gap of more than
    ``lost_after_s`` (the scenario's ``quad.lost_after_s``) between the capture times of successive frames is a
    loss, ended by the frame after it (its length the time to reacquire); so is a last frame more than that before
    the tracking part's end."""
    if not trace.meas_t or not k:
        return {"losses": 0, "reacquire_s": None, "lost_at_end": False}
    end = float(trace.view("t")[k - 1])
    taken = np.unique(np.asarray(trace.meas_t, dtype=float))
    taken = taken[taken <= end + 1e-9]
    gaps = np.diff(taken)
    ended = gaps[gaps > lost_after_s + 1e-9]
    at_end = end - float(taken[-1]) > lost_after_s + 1e-9
    return {
        "losses": int(ended.size + at_end),
        "reacquire_s": _num(float(ended.max())) if ended.size else None,
        "lost_at_end": bool(at_end),
    }


def acquisition(trace: Trace) -> dict[str, Any]:
    """``tracking.acquire_s`` (the first frame's capture time, ``None`` without one) and ``acquired``."""
    if not trace.meas_t:
        return {"acquire_s": None, "acquired": False}
    return {"acquire_s": float(min(trace.meas_t)), "acquired": True}


DRIFT = "sensors.state.drift_m"  # the quad's own position error, the truth (a state sensor with drift)


def position_nees(trace: Trace, own_frame: bool = False) -> np.ndarray:
    """(K,) NEES of the estimate's position at every step where it tracks a car it can see (``sees_car``; NaN
    elsewhere); ``own_frame``: against the car in the quad's own drifting frame (the truth moved by the state
    estimate's drift, ``DRIFT``)."""
    nees = np.full(trace.steps, np.nan)
    valid = sees_car(trace)
    if valid.any():
        err = trace.view("est_pos")[valid] - trace.view("car_pos")[valid]
        if own_frame:
            err = err - trace.view(DRIFT)[valid]
        nees[valid] = np.einsum(
            "ki,ki->k", err, np.linalg.solve(trace.view("est_cov")[valid], err[:, :, None])[:, :, 0]
        )
    return nees


def compute(
    trace: Trace,
    outcome: Outcome,
    scenario: str,
    seed: int,
    world: WorldKind = "ideal",
    max_steady_error_m: float | None = None,
    overrides: Sequence[str] = (),
    mission: str = "track",
    algorithm: dict[str, Any] | None = None,
    lost_after_s: float | None = None,
) -> Metrics:
    """The metrics of a finished run. A run that ended ``ok`` but never tracked (steady RMSE above
    ``max_steady_error_m``, or never within ``SETTLE_M`` of its target) gets the status ``not_tracking``. A
    landing run's tracking figures cover its tracking part (before the landing began); ``landing`` says how
    the landing went."""
    # each fixture's outcome of a run of its mission (null for the others)
    sections = {cls.section: cls.outcome(trace) if mission == cls.mission else None for cls in fixtures()}
    k = tracking_steps(trace, mission == "land" or any(v is not None for v in sections.values()))
    err = tracking_error(trace)[:k]
    norm = np.linalg.norm(err, axis=1) if k else np.zeros(0)
    half = steady_start(k)
    steady = norm[half:]
    vel_err = (trace.view("quad_vel") - trace.view("car_vel"))[:k]
    valid = trace.view("est_valid")
    est_err = trace.view("est_pos")[valid] - trace.view("car_pos")[valid]
    yaw_err = wrap_angles(trace.view("est_yaw")[valid] - trace.view("car_yaw")[valid])
    speed_err = trace.view("est_speed")[valid] - trace.view("car_speed")[valid]
    p = trace.horizon_steps
    pred_idx = np.nonzero(valid[: max(0, k - p)])[0]
    pred_err = trace.column("pred_end")[pred_idx] - trace.column("car_pos")[pred_idx + p]
    solve_ms = trace.view("solve_ms")[trace.view("optimized")]  # the steps the controller solved a problem on
    nees = position_nees(trace)[half:]
    nees = nees[np.isfinite(nees)]
    own = position_nees(trace, own_frame=True)[half:] if DRIFT in trace.names else np.zeros(0)
    own = own[np.isfinite(own)]
    outcomes = trace.meas_outcome
    outliers = [o for o, bad in zip(outcomes, trace.meas_outlier, strict=True) if bad]
    status: RunStatus = "not_tracking" if outcome.status == "behind" else outcome.status
    reason = outcome.reason
    steady_rms = _rms(steady)
    if status == "ok" and max_steady_error_m is not None and k:
        if steady_rms is not None and steady_rms > max_steady_error_m:
            status, reason = "not_tracking", f"steady RMSE {steady_rms:.2f} m above {max_steady_error_m:g} m"
        elif float(norm.min()) >= SETTLE_M:
            status, reason = "not_tracking", f"never within {100 * SETTLE_M:.0f} cm of the target"
    return Metrics(
        schema_version=SCHEMA_VERSION,
        scenario=scenario,
        seed=seed,
        world=world,
        status=status,
        reason=reason,
        sim_time_s=float(outcome.sim_time_s),
        wall_time_s=float(outcome.wall_time_s),
        realtime_factor=float(outcome.sim_time_s / outcome.wall_time_s) if outcome.wall_time_s > 0 else None,
        tracking=Tracking(
            pos_rmse_m=_num(_rms(norm)),
            pos_rmse_steady_m=_num(_rms(steady)),
            pos_err_max_steady_m=_num(float(steady.max())) if steady.size else None,
            vel_rmse_steady_mps=_num(_rms(np.linalg.norm(vel_err[half:], axis=1))),
            pos_err_final_m=_num(float(norm[-1])) if k else None,
            pos_bias_steady_m=_num(float(np.linalg.norm(err[half:].mean(axis=0)))) if k > half else None,
            settle_time_s=settle_time(trace.view("t")[:k], norm),
            **losses(trace, k, _lost_after(lost_after_s)),
            **acquisition(trace),
        ),
        estimation=Estimation(
            pos_rmse_m=_num(_rms(np.linalg.norm(est_err, axis=1))),
            yaw_rmse_rad=_num(_rms(yaw_err)),
            speed_rmse_mps=_num(_rms(speed_err)),
            pos_nees_steady=_num(float(np.mean(nees))) if nees.size else None,
            pos_nees_steady_own=_num(float(np.mean(own))) if own.size else None,
        ),
        prediction=PredictionScores(pos_rmse_horizon_m=_num(_rms(np.linalg.norm(pred_err, axis=1)))),
        solver=Solver(
            solves=int(outcome.solves),
            not_solved=int(outcome.not_solved),
            solve_ms_median=_num(float(np.median(solve_ms))) if solve_ms.size else None,
            solve_ms_p99=_num(float(np.percentile(solve_ms, 99))) if solve_ms.size else None,
            iters_max=int(trace.view("iterations").max()) if k else 0,
        ),
        camera=CameraCounts(
            in_view_fraction=in_view_fraction(trace, k),
            measurements=int(outcome.measurements),
            dropped=int(outcome.dropped),
            rejected=int(outcome.rejected),
            reaccepted=outcomes.count("reaccepted"),
            outliers=len(outliers),
            outliers_rejected=outliers.count("rejected"),
        ),
        actuation=Actuation(clipped_steps=int(outcome.clipped)),
        compute=Compute(
            step_ms_median=_num(1e3 * float(np.median(outcome.step_s))) if outcome.step_s.size else None,
            step_ms_p99=_num(1e3 * float(np.percentile(outcome.step_s, 99))) if outcome.step_s.size else None,
        ),
        stages_s={name: float(v) for name, v in outcome.stage_s.items()},
        overrides=list(overrides),
        algorithm=Algorithm.model_validate(algorithm) if algorithm is not None else None,
        landing=landing_outcome(trace) if mission == "land" else None,
        **sections,
        components=dict(outcome.components) or None,
    )


def with_params(algorithm: dict[str, Any], scenario: Scenario) -> dict[str, Any]:
    """The algorithm record with each part's ``params`` as the scenario gives them, for a part the scenario's kind
    built (not one handed to the factory in code, which names another kind)."""
    parts = dict(algorithm.get("parts", {}))
    sections = scenario.parts()
    for role, record in parts.items():
        section = sections.get(role)
        if section is not None and record.get("kind") == section.kind:
            parts[role] = {**record, "params": dict(section.params)}
    return {**algorithm, "parts": parts}


def scenario_metrics(
    scenario: Scenario,
    trace: Trace,
    outcome: Outcome,
    label: str,
    seed: int,
    overrides: Sequence[str] = (),
    algorithm: dict[str, Any] | None = None,
) -> Metrics:
    """``compute`` with what the scenario says of its run: its world, its tracking limit, its mission and each part's
    params."""
    if algorithm is not None:
        algorithm = with_params(algorithm, scenario)
    return compute(
        trace,
        outcome,
        label,
        seed,
        scenario.world_kind,
        scenario.limits.max_steady_error_m,
        overrides,
        scenario.quad.mission.kind,
        algorithm,
        scenario.quad.lost_after_s,
    )


STAY_S = 2.0  # a landing succeeds when the quad stands on the pad this long after touchdown
TIPPED_DEG = 30.0


def landing_outcome(trace: Trace) -> Landing:
    """How a landing went, from the truth the trace kept: when the feet first touched the pad, the relative
    speeds just before, where on the pad, and whether the quad stayed on it upright."""
    t, phase, on = trace.view("t"), trace.view("phase"), trace.view("feet_on_pad") > 0
    descend = PHASES.index("descend")
    attempts = int(np.count_nonzero((phase == descend) & (np.r_[-1, phase[:-1]] != descend)))
    touched = np.flatnonzero(on)
    if not touched.size:
        began = phase != TRACKING
        missed = bool(np.any(trace.view("other_contact")[began]))
        return Landing(
            success=False,
            attempts=attempts,
            touchdown_time_s=None,
            position_error_m=None,
            vertical_speed_mps=None,
            horizontal_speed_mps=None,
            stayed_s=None,
            reason="missed" if missed else "timed out",
        )
    gap = max(1, math.ceil(CHATTER_S / trace.dt))
    stretches = []  # (first step on the pad, last step of the stretch, whether it ended by leaving the pad)
    i = int(touched[0])
    while i < trace.steps:
        end, off, j = i, 0, i + 1
        while j < trace.steps:
            if on[j]:
                end, off = j, 0
            else:
                off += 1
                if off >= gap:
                    break
            j += 1
        stretches.append((i, end, off >= gap))
        later = touched[touched > j]
        if not later.size:
            break
        i = int(later[0])
    rpy = trace.view("quad_rpy")

    def judged(stretch: tuple[int, int, bool]) -> tuple[float, str | None]:
        first, last, left = stretch
        stayed = float(t[last] - t[first]) + trace.dt
        if float(np.degrees(np.max(np.abs(rpy[first : last + 1, 0:2])))) > TIPPED_DEG:
            return stayed, "tipped"
        if left:  # where it went in the half second after leaving: off the pad's edge, or up
            after = slice(last + 1, last + 1 + math.ceil(0.5 / trace.dt))
            rel = trace.view("quad_pos")[after] - trace.view("car_pos")[after]
            slid = rel.size and float(np.max(np.hypot(rel[:, 0], rel[:, 1]))) > 0.2
            return stayed, "slid off" if slid else "bounced"
        return stayed, None if stayed >= STAY_S else "timed out"

    # the landing is the first touchdown the quad stayed on; without one, the first touchdown says what failed
    verdicts = [(s, *judged(s)) for s in stretches]
    held = [v for v in verdicts if v[2] is None]
    (i0, _, _), stayed, reason = held[0] if held else verdicts[0]
    before = max(i0 - 1, 0)
    rel_v = trace.view("quad_vel")[before] - trace.view("car_vel")[before]
    offset = trace.view("quad_pos")[i0, 0:2] - trace.view("car_pos")[i0, 0:2]
    return Landing(
        success=reason is None,
        attempts=attempts,
        touchdown_time_s=float(t[i0]),
        position_error_m=float(np.hypot(*offset)),
        vertical_speed_mps=float(abs(rel_v[2])),
        horizontal_speed_mps=float(np.hypot(rel_v[0], rel_v[1])),
        stayed_s=stayed,
        reason=reason,
    )


def umask_mode() -> int:
    """The mode a new file gets under the user's umask (0644 under the usual 022)."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename: never a truncated file. The file gets
    the mode the user's umask gives (not the temporary file's 0600)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, umask_mode())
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
