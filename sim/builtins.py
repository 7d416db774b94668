"""quadtrack's own parts as plugins: the entry points quadtrack's pyproject.toml registers (``quadtrack plugins``).

Each is called like any plugin, ``plugin(context, params)``, and reads its settings from its scenario section
(``estimator``, ``predictor``, ``mpc``, ``quad``): the built-ins take no ``params``. The flight software
``quadtrack`` gets its estimator, predictor and controller from ``context.part``: the scenario's kinds of them,
whichever plugins those are.
"""

from __future__ import annotations

import dataclasses
import types
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np

from quadtrack import plugins
from quadtrack.contracts import (
    Autopilot,
    CarEstimator,
    Controller,
    Mission,
    MissionContext,
    Mounting,
    PartContext,
    Predictor,
)
from quadtrack.control.autopilot import AutopilotConfig, QuadtrackAutopilot, default_mission
from quadtrack.control.lmpc import LMPCController
from quadtrack.control.missions import FROM_CONTEXT, TrackMission
from quadtrack.control.mpc import LinearMPC, ViewGeometry
from quadtrack.estimation.estimator import QuadtrackEstimator
from quadtrack.estimation.predictor import make_predictor

if TYPE_CHECKING:
    from quadtrack.scenario import Scenario


F = TypeVar("F", bound=Callable[..., Any])


def _builtin(fn: F) -> F:
    """A built-in plugin: it takes no params (``NoParams`` refuses any)."""
    fn.Params = plugins.NoParams  # type: ignore[attr-defined]
    return fn


def _scenario(context: PartContext) -> Scenario:
    return context.scenario


def _estimator(context: PartContext, kind: str) -> CarEstimator:
    s = _scenario(context)
    return QuadtrackEstimator(s.estimator_config(kind=kind), context.control_dt, context.car_inputs, s.car.limits())


def _predictor(context: PartContext, kind: str) -> Predictor:
    s = _scenario(context)
    known = context.car_inputs if s.estimator.inputs == "known" else None
    return make_predictor(s.predictor.to_config(kind=kind), context.control_dt, known, s.car.limits())


@_builtin
def imm(context: PartContext, params: Any = None) -> CarEstimator:
    """quadtrack's car estimator (``quadtrack.estimation.estimator``): an IMM of the ``estimator.imm_modes``."""
    return _estimator(context, "imm")


@_builtin
def paper(context: PartContext, params: Any = None) -> CarEstimator:
    """The paper's 5-state unicycle EKF (eqs. 1-11), configured by the ``estimator`` section."""
    return _estimator(context, "paper")


@_builtin
def ctra(context: PartContext, params: Any = None) -> CarEstimator:
    """One 7-state EKF with turn rate and acceleration, configured by the ``estimator`` section."""
    return _estimator(context, "ctra")


@_builtin
def model(context: PartContext, params: Any = None) -> Predictor:
    """The estimator's own extrapolation (``quadtrack.estimation.predictor``), by the ``predictor`` section."""
    return _predictor(context, "model")


@_builtin
def polynomial(context: PartContext, params: Any = None) -> Predictor:
    """The paper's regularized polynomial (eq. 12), configured by the ``predictor`` section."""
    return _predictor(context, "polynomial")


@_builtin
def lmpc(context: PartContext, params: Any = None) -> Controller:
    """The linear MPC on OSQP (``quadtrack.control.mpc``), configured by the ``mpc`` section; it keeps the car in
    the camera's picture (``mpc.keep_in_view``; by default with a rendered camera) as the mounting states it."""
    s = _scenario(context)
    config = s.mpc.to_config()
    keep = config.keep_in_view if config.keep_in_view is not None else s.camera.kind == "rendered"
    if keep:
        config = dataclasses.replace(config, view=view_geometry(context.mounting, s.quad.offset_m[2]))
    return LMPCController(LinearMPC(context.airframe, config, context.control_dt))


def view_geometry(mounting: Mounting | None, offset_z_m: float) -> ViewGeometry:
    """The down camera's picture and the car's fiducial as the mounting states them, linearized at the camera's
    height above the fiducial when the quad is at its tracking height ``offset_z_m`` above the car."""
    if mounting is None:
        raise ValueError("keeping the car in view needs the context's mounting (the camera and the fiducial)")
    camera_z = float(mounting.camera_position_body_m[2])
    height = max(offset_z_m + camera_z - mounting.car_marker_height_m, 0.1)
    return ViewGeometry.of_camera(
        mounting.camera_fov_deg,
        np.asarray(mounting.camera_rotation_body, dtype=float),
        camera_z,
        mounting.car_marker_height_m,
        mounting.car_marker_side_m,
        height,
    )


@_builtin
def quadtrack(context: PartContext, params: Any = None) -> Autopilot:
    """quadtrack's flight software (``quadtrack.control.autopilot``): the scenario's estimator, predictor and
    controller plugins (``context.part``), wired by the ``quad`` and ``mpc`` sections."""
    s, m = _scenario(context), context.mounting
    if m is None or context.part is None:
        raise ValueError("quadtrack's autopilot needs the context's mounting and parts")
    config = _autopilot_config(s, m)
    estimator, predictor, controller = context.part("estimator"), context.part("predictor"), context.part("controller")
    mission_context = MissionContext(
        context.control_dt,
        np.array(controller.horizon_times, dtype=float),
        config.offset_m,
        config.floor_above_car_m,
        context.airframe,
        m,
        s,
    )
    kind, params = s.quad.mission.kind, s.quad.mission.params
    spec = plugins.resolve("mission", kind)
    mission = plugins.guard("mission", plugins.make(spec, mission_context, params), spec)
    return QuadtrackAutopilot(config, estimator, predictor, controller, context.airframe, context.control_dt, mission)


def _autopilot_config(s: Scenario, m: Mounting) -> AutopilotConfig:
    return s.autopilot_config(
        m.car_roof_m, m.camera_position_body_m, m.camera_rotation_body, m.gear_height_m, m.camera_fov_deg
    )


# -- missions (``quadtrack.missions``): what the flight is for, asked by quadtrack's autopilot each step
def _mission_config(context: MissionContext) -> AutopilotConfig:
    if context.mounting is None:
        raise ValueError("a mission with phases needs the context's mounting (the gear and the car's roof)")
    return _autopilot_config(context.scenario, context.mounting)


@_builtin
def track(context: MissionContext, params: Any = None) -> Mission:
    """Track the car at ``quad.offset_m`` for the whole flight."""
    return TrackMission()


@_builtin
def land(context: MissionContext, params: Any = None) -> Mission:
    """Land on the car's roof pad from ``quad.mission.start_s`` on (``quadtrack.control.landing``)."""
    return default_mission(_mission_config(context), context.control_dt, context.horizon_times.size)


def _from_context(kind: str) -> Callable[..., Mission]:
    """The built-in plugin of a mission that ``quadtrack.control.missions`` builds from its context (``FROM_CONTEXT``)
    at the tracking heights the autopilot's config states."""
    make = FROM_CONTEXT[kind]

    def plugin(context: MissionContext, params: Any = None) -> Mission:
        config = _mission_config(context)
        return make(context, config.offset_m[2], config.floor_above_car_m)

    plugin.__doc__, plugin.__name__, plugin.__qualname__ = make.__doc__, kind, f"missions.{kind}"
    return _builtin(plugin)


# the rest of the missions (the entry points name them ``quadtrack.builtins:missions.KIND``)
missions = types.SimpleNamespace(**{kind: _from_context(kind) for kind in FROM_CONTEXT})


from quadtrack.control.nmpc import NMPCController, NMPCParams  # noqa: E402  (the nonlinear MPC's own settings)
from quadtrack.section import Derived, derived, take  # noqa: E402


@derived(take(NMPCParams))
class NMPCSection(Derived):
    """The ``nmpc`` controller's ``params``: ``NMPCParams``' declared settings (their keys, bounds and meanings),
    validated when the scenario loads."""


def nmpc(context: PartContext, params: NMPCSection | None = None) -> Controller:
    """The nonlinear MPC (``quadtrack.control.nmpc``): real-time iteration on the full rigid-body dynamics, OSQP,
    configured by the ``mpc`` section (horizon, period, weights, limits) and its own ``params``."""
    own = (params if params is not None else NMPCSection()).build(NMPCParams)
    return NMPCController(context.airframe, _scenario(context).mpc.to_config(), context.control_dt, own)


nmpc.Params = NMPCSection  # type: ignore[attr-defined]
