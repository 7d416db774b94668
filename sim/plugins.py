"""The plugin registry: a scenario names each replaceable part (``estimator``, ``predictor``, ``controller``,
``autopilot``) by ``kind``, a registered name or an import path ``module:attribute``, with its ``params``.

Registered names are Python entry points in the groups of ``GROUPS``; quadtrack's own parts register themselves
there the same way (its pyproject.toml, ``quadtrack.builtins``). A plugin is a callable, usually a class,
called as ``plugin(context, params)`` with the ``quadtrack.contracts.PartContext`` and its parameters: an
instance of its ``Params`` pydantic model if it declares one (validated when the scenario loads, each problem
reported with its key), else the ``params`` mapping as written.

Every plugin a scenario names is imported when the scenario loads (``params_problems``): a name that resolves to
nothing (no such registered name, module or attribute: a did-you-mean names the closest) and a plugin whose
import fails (its module raises) are load errors, one line each. A plugin is untrusted at run time (``guard``):
its exceptions and its non-finite or misshapen outputs end the run with status ``error``, the plugin and the step
named; one that fails to build does too, at the run's first step (a bench goes on with its next run).
"""

from __future__ import annotations

import difflib
import functools
import hashlib
import importlib
import importlib.metadata as metadata
import math
import pkgutil
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Literal, NoReturn

import numpy as np
from pydantic import BaseModel, ConfigDict, ValidationError

from quadtrack.contracts import (
    PHASES,
    Autopilot,
    CarEstimator,
    Command,
    Controller,
    ControllerReport,
    EstimatorStep,
    FlightState,
    FloatArray,
    Lap,
    Mission,
    MissionInput,
    MissionPlan,
    Observation,
    Phase,
    Prediction,
    Predictor,
    Reference,
    StepLog,
    no_lap,
)

Role = Literal["estimator", "predictor", "controller", "autopilot", "car", "sensor", "mission"]
ROLES: tuple[Role, ...] = ("estimator", "predictor", "controller", "autopilot")  # the flight software's parts
# the simulated world's components and the missions (``quadtrack.contracts``): not part of an algorithm's name
COMPONENTS: tuple[Role, ...] = ("car", "sensor", "mission")
GROUPS: dict[Role, str] = {
    "estimator": "quadtrack.estimators",
    "predictor": "quadtrack.predictors",
    "controller": "quadtrack.controllers",
    "autopilot": "quadtrack.autopilots",
    "car": "quadtrack.cars",
    "sensor": "quadtrack.sensors",
    "mission": "quadtrack.missions",
}
# where a scenario names one (a flight part: ROLE.kind)
KIND_KEY: dict[Role, str] = {"car": "car.kind", "sensor": "sensors.NAME.kind", "mission": "quad.mission.kind"}
BUILTIN_PACKAGE = "quadtrack"


class UnknownPlugin(ValueError):
    """A ``kind`` that names no installed plugin and is no import path (a load error)."""


class PluginFault(Exception):
    """A plugin failed: it did not import or build, raised, or returned what its Protocol does not allow."""


class UnresolvedPath(UnknownPlugin, PluginFault):
    """An import path whose module or attribute is not there: a load error like an unknown name, and, should the
    path stop resolving between the load and the build (a worker's environment), a plugin that did not import."""


class NoParams(BaseModel):
    """A plugin's parameters when it takes none (a built-in's settings are its scenario section's keys)."""

    model_config = ConfigDict(extra="forbid", frozen=True)


@dataclass(frozen=True)
class PluginSpec:
    """One plugin as a scenario names it: its role, the ``kind`` written, the object it resolves to
    (``module:attribute``), the distribution that provides it with its version (``None`` for an import path
    outside any installed distribution) and, for an import path, the sha256 of its module's file (its first 16
    hex digits; ``None``: a registered plugin, or a module without a file)."""

    role: Role
    kind: str
    target: str
    package: str | None
    version: str | None
    sha256: str | None = None

    @property
    def builtin(self) -> bool:
        return self.package == BUILTIN_PACKAGE and self.target.startswith("quadtrack.builtins:")

    def describe(self) -> str:
        """``the controller plugin 'se3' (quadtrack-se3 0.1.0)``: how errors name it."""
        where = f"{self.package} {self.version}" if self.package else self.target
        return f"the {self.role} plugin {self.kind!r} ({where})"

    def record(self) -> dict[str, str | None]:
        """What the metrics say of it (``algorithm.parts``)."""
        return {
            "kind": self.kind,
            "target": self.target,
            "package": self.package,
            "version": self.version,
            "sha256": self.sha256,
        }


@functools.cache
def _entry_points() -> Any:
    """Every installed entry point, read once a process (each read scans every distribution)."""
    return metadata.entry_points()


def group(name: str) -> list[metadata.EntryPoint]:
    """The entry points of a group, sorted by name."""
    return sorted(_entry_points().select(group=name), key=lambda e: e.name)


@functools.cache
def _origin(dist: Any) -> tuple[str | None, str | None]:
    """A distribution's name and version, its metadata parsed once."""
    if dist is None:
        return None, None
    meta = dist.metadata
    return meta["Name"], meta["Version"]


def origin(ep: metadata.EntryPoint) -> tuple[str | None, str | None]:
    """The name and version of the distribution an entry point comes from (``None``: none)."""
    return _origin(ep.dist)


@functools.cache
def installed(role: Role) -> dict[str, PluginSpec]:
    """The registered plugins of a role, by name (the entry points of its group), sorted by name."""
    found: dict[str, PluginSpec] = {}
    for ep in group(GROUPS[role]):
        found.setdefault(ep.name, PluginSpec(role, ep.name, ep.value, *origin(ep)))
    return found


def refresh() -> None:
    """Forget what was found installed (after installing a plugin in this process)."""
    installed.cache_clear()
    _entry_points.cache_clear()
    _distribution.cache_clear()
    importlib.invalidate_caches()


def distribution_of(module: str) -> tuple[str | None, str | None]:
    """The installed distribution that provides a top-level module, and its version (``None``: none)."""
    return _distribution(module.split(".")[0])


@functools.cache
def _distribution(top: str) -> tuple[str | None, str | None]:
    """``distribution_of`` a top-level name, looked up once a process (the lookup reads every installed
    distribution's file list)."""
    names = metadata.packages_distributions().get(top, [])
    if not names:
        return None, None
    return names[0], metadata.version(names[0])


FIXTURES = "quadtrack.fixtures"  # what is fitted to every world (``quadtrack.contracts.Fixture``), by entry point


@functools.cache
def fixtures() -> tuple[Any, ...]:
    """The registered fixtures' classes (the entry points of ``FIXTURES``), sorted by name: each is fitted to every
    run's world, inert unless its scenario keys ask for it."""
    return tuple(ep.load() for ep in group(FIXTURES))


def resolve(role: Role, kind: str) -> PluginSpec:
    """The plugin a scenario's ``kind`` names: a registered name, else an import path ``module:attribute``."""
    registered = installed(role)
    if kind in registered:
        return registered[kind]
    module, sep, attr = kind.partition(":")
    if sep and module and attr and all(p.isidentifier() for p in module.split(".") + attr.split(".")):
        found = _import_path(role, kind, module, attr)
        package, version = distribution_of(module)
        return PluginSpec(role, kind, kind, package, version, file_sha256(found))
    names = ", ".join(registered) or "none"
    close = difflib.get_close_matches(kind, list(registered), n=1, cutoff=0.6)
    hint = f"did you mean {close[0]}? " if close else ""
    raise UnknownPlugin(
        f"no {role} named {kind!r} is installed ({hint}installed: {names}; or give an import path module:Class)"
    )


def _import_path(role: Role, kind: str, module: str, attr: str) -> Any:
    """The module of an import path, imported, with ``attr`` in it. Raises ``UnknownPlugin`` if the module or the
    attribute is not there (``UnresolvedPath``, with the closest name), ``PluginFault`` if the module raises when
    imported."""
    try:
        found: Any = importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name is not None and (module == exc.name or module.startswith(exc.name + ".")):
            missing = exc.name
            close = difflib.get_close_matches(missing, _modules_beside(missing), n=1, cutoff=0.6)
            hint = f" (did you mean {close[0]}?)" if close else ""
            raise UnresolvedPath(
                f"{kind!r}: no module named {missing!r} on the Python path{hint}; the current directory and "
                "PYTHONPATH are searched"
            ) from None
        raise PluginFault(f"the {role} plugin {kind!r} failed to import: {_first_line(exc)}") from exc
    except (Exception, SystemExit) as exc:  # its module raised: the plugin's fault, named, at load all the same
        raise PluginFault(f"the {role} plugin {kind!r} failed to import: {_first_line(exc)}") from exc
    obj = found
    for i, part in enumerate(attr.split(".")):
        if not hasattr(obj, part):
            where = ".".join([module, *attr.split(".")[:i]])
            names = sorted(n for n, v in vars(obj).items() if not n.startswith("_") and isinstance(v, type))
            close = difflib.get_close_matches(part, names, n=1, cutoff=0.6)
            hint = f"did you mean {close[0]}? " if close else ""
            listed = ", ".join(names[:12]) + (", ..." if len(names) > 12 else "") if names else "none"
            raise UnresolvedPath(f"{kind!r}: {where} has no {part!r} ({hint}its classes: {listed})")
        obj = getattr(obj, part)
    return found


def _modules_beside(name: str) -> list[str]:
    """The names of the modules beside ``name``: the top-level ones on the path, or its package's."""
    parent, _, _ = name.rpartition(".")
    try:
        path = importlib.import_module(parent).__path__ if parent else None
    except (Exception, SystemExit):
        return []
    prefix = f"{parent}." if parent else ""
    return [prefix + m.name for m in pkgutil.iter_modules(path)]


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__


def file_sha256(module: Any) -> str | None:
    """The sha256 of a module's source file, its first 16 hex digits (``None``: no file)."""
    path = getattr(module, "__file__", None)
    if not path:
        return None
    try:
        with open(path, "rb") as f:
            return hashlib.sha256(f.read()).hexdigest()[:16]
    except OSError:
        return None


def load(spec: PluginSpec) -> Any:
    """The plugin object (imported). Raises ``PluginFault`` if it does not import."""
    module, _, attr = spec.target.partition(":")
    try:
        obj: Any = importlib.import_module(module)
        for part in attr.split("."):
            obj = getattr(obj, part)
    except (Exception, SystemExit) as exc:  # sys.exit in a plugin's module is its failure, not quadtrack's exit
        raise PluginFault(f"{spec.describe()} failed to import: {type(exc).__name__}: {exc}") from exc
    if not callable(obj):
        raise PluginFault(f"{spec.describe()} is not callable: {spec.target} is a {type(obj).__name__}")
    return obj


def params_model(plugin: Any) -> type[BaseModel] | None:
    """The plugin's declared parameters (its ``Params`` pydantic model), if any."""
    model = getattr(plugin, "Params", None)
    return model if isinstance(model, type) and issubclass(model, BaseModel) else None


def params_problems(
    role: Role,
    kind: str,
    params: Mapping[str, Any],
    context: Mapping[str, Any] | None = None,
    at: str | None = None,
) -> list[tuple[str, str]]:
    """The problems of a part's ``kind`` and ``params`` as ``(dotted field, message)`` pairs: a kind that
    resolves to nothing (with the closest name), a plugin that fails to import (the first line of its error), or
    parameters the plugin's ``Params`` refuses (with the closest key). ``context`` goes to the ``Params``
    model's validators (pydantic's validation context: the scenario file's folder ``base_dir`` and the run's
    ``duration_s``, for a model that checks a file it names); ``at`` is the scenario's section (default: the
    role)."""
    at = at or role
    try:
        spec = resolve(role, kind)
        plugin = load(spec)
    except (UnknownPlugin, PluginFault) as exc:  # a name that resolves to nothing, or a plugin that cannot import
        return [(f"{at}.kind", str(exc).splitlines()[0])]
    model = params_model(plugin)
    if model is None:
        return []
    try:
        model.model_validate(dict(params), context=context)
    except ValidationError as exc:
        problems = []
        for error in exc.errors():
            loc = [str(p) for p in error["loc"]]
            field = ".".join([at, "params", *loc])
            if error["type"] == "extra_forbidden":
                keys = list(model.model_fields)
                if not keys:
                    message = f"unknown key: the {kind!r} {role} takes no params"
                    if spec.builtin:
                        message += f" (its settings are the {role} section's own keys)"
                else:
                    close = difflib.get_close_matches(loc[-1], keys, n=1, cutoff=0.6)
                    message = "unknown key" + (
                        f" (did you mean {close[0]}?)" if close else f"; keys: {', '.join(keys)}"
                    )
            else:
                message = str(error["msg"]).removeprefix("Value error, ").replace("Input should be", "must be")
                message += f", got {error.get('input')!r}"
            problems.append((field, message))
        return problems
    return []


def make(spec: PluginSpec, context: Any, params: Mapping[str, Any]) -> Any:
    """The part: the plugin imported and called with the context and its parameters. Raises ``PluginFault``
    if it fails to import or to build."""
    plugin = load(spec)
    model = params_model(plugin)
    try:
        given: Any = model.model_validate(dict(params)) if model is not None else dict(params)
        return plugin(context, given)
    except PluginFault:  # a part it builds failed (quadtrack's autopilot builds the scenario's other parts)
        raise
    except (Exception, SystemExit) as exc:  # sys.exit in a constructor too: the run ends with status error
        raise PluginFault(f"{spec.describe()} failed to build: {type(exc).__name__}: {exc}") from exc


# == run-time guards ==========================================================================================
class _Guard:
    """A part behind checks of what it returns; what the guard does not define is the part's own."""

    part: Any
    spec: PluginSpec

    def __getattr__(self, name: str) -> Any:
        if name in ("part", "spec"):  # not set yet (copying, unpickling)
            raise AttributeError(name)
        return getattr(self.part, name)


def _call(spec: PluginSpec, what: str, fn: Callable[..., Any], *args: Any) -> Any:
    try:
        return fn(*args)
    except PluginFault:
        raise
    except (Exception, SystemExit) as exc:  # sys.exit in a plugin ends its run (status error), not the process
        raise PluginFault(f"{spec.describe()} raised in {what}: {type(exc).__name__}: {exc}") from exc


class GuardedEstimator(_Guard):
    """A ``CarEstimator`` plugin whose failures name it (``PluginFault``)."""

    def __init__(self, part: CarEstimator, spec: PluginSpec) -> None:
        self.part, self.spec = part, spec
        self.mode_names = tuple(part.mode_names)

    def step(
        self,
        t: float,
        z: FloatArray | None = None,
        t_capture: float | None = None,
        noise: FloatArray | None = None,
    ) -> EstimatorStep:
        out = _call(self.spec, "step()", self.part.step, t, z, t_capture, noise)
        if not isinstance(out, EstimatorStep):
            raise PluginFault(f"{self.spec.describe()} returned {type(out).__name__} from step(), not EstimatorStep")
        e = out.estimate
        if e is not None:
            try:  # cheap enough for every step
                shaped = e.position.shape == (3,) and e.velocity.shape == (3,)
                finite = bool(
                    np.isfinite(e.position).all()
                    and np.isfinite(e.velocity).all()
                    and math.isfinite(e.yaw)
                    and math.isfinite(e.speed)
                    and np.isfinite(e.P.diagonal()).all()
                )
            except (AttributeError, TypeError, ValueError) as exc:
                raise PluginFault(f"{self.spec.describe()} returned an estimate that is not numbers: {exc}") from exc
            if not shaped:
                raise PluginFault(f"{self.spec.describe()} returned an estimate whose position or velocity is not (3,)")
            if not finite:
                raise PluginFault(f"{self.spec.describe()} returned a non-finite estimate: {e.position}, yaw {e.yaw}")
        return out

    def refuse(self, problem: str) -> NoReturn:
        """End the run naming this estimator: what flight software found it cannot use of its estimates (quadtrack's
        autopilot: a layout that lacks what the predictor reads, ``CarEstimate.layout_problem``)."""
        raise PluginFault(f"{self.spec.describe()}: {problem}")


class GuardedPredictor(_Guard):
    """A ``Predictor`` plugin whose failures name it."""

    def __init__(self, part: Predictor, spec: PluginSpec) -> None:
        self.part, self.spec = part, spec

    def observe(self, estimate: Any) -> None:
        _call(self.spec, "observe()", self.part.observe, estimate)

    def predict(self, times: FloatArray) -> Prediction:
        out = _call(self.spec, "predict()", self.part.predict, times)
        if not isinstance(out, Prediction):
            raise PluginFault(f"{self.spec.describe()} returned {type(out).__name__} from predict(), not Prediction")
        n = len(times)
        try:
            shapes = (out.positions.shape, out.velocities.shape, out.yaw.shape)
            finite = bool(np.isfinite(out.positions).all() and np.isfinite(out.velocities).all())
            finite = finite and bool(np.isfinite(out.yaw).all())
        except (AttributeError, TypeError, ValueError) as exc:
            raise PluginFault(f"{self.spec.describe()} predicted a path that is not arrays of numbers: {exc}") from exc
        if shapes != ((n, 3), (n, 3), (n,)):
            raise PluginFault(
                f"{self.spec.describe()} predicted positions, velocities and headings of shapes {shapes[0]}, "
                f"{shapes[1]}, {shapes[2]} for {n} times (want ({n}, 3), ({n}, 3), ({n},))"
            )
        if not finite:
            raise PluginFault(f"{self.spec.describe()} predicted a non-finite path")
        return out


class GuardedController(_Guard):
    """A ``Controller`` plugin whose failures name it: it raised, or its command is not 4 finite numbers."""

    def __init__(self, part: Controller, spec: PluginSpec) -> None:
        self.part, self.spec = part, spec
        self.horizon_times = np.asarray(part.horizon_times, dtype=float)

    def control(
        self, state: FlightState, reference: Reference, disturbance: FloatArray | None = None
    ) -> tuple[Command, ControllerReport]:
        out = _call(self.spec, "control()", self.part.control, state, reference, disturbance)
        if not (isinstance(out, tuple) and len(out) == 2 and isinstance(out[1], ControllerReport)):
            raise PluginFault(
                f"{self.spec.describe()} returned {type(out).__name__} from control(), not (Command, ControllerReport)"
            )
        command = out[0]
        bad = command.problem() if isinstance(command, Command) else f"is not a Command: {command!r}"
        if bad is not None:
            raise PluginFault(f"{self.spec.describe()}: its command {bad}")
        return out

    def reset(self) -> None:
        _call(self.spec, "reset()", self.part.reset)


class GuardedAutopilot(_Guard):
    """An ``Autopilot`` plugin whose failures name it (quadtrack's own: the loop checks its command, and its
    controller's guard the controller's)."""

    def __init__(self, part: Autopilot, spec: PluginSpec) -> None:
        self.part, self.spec = part, spec
        self.horizon_times = np.asarray(part.horizon_times, dtype=float)
        self.mode_names = tuple(part.mode_names)
        self.check_command = not spec.builtin

    def step(self, obs: Observation, lap: Lap = no_lap) -> tuple[Command, StepLog]:
        out = _call(self.spec, "step()", self.part.step, obs, lap)
        if not (isinstance(out, tuple) and len(out) == 2 and isinstance(out[1], StepLog)):
            raise PluginFault(
                f"{self.spec.describe()} returned {type(out).__name__} from step(), not (Command, StepLog)"
            )
        if self.check_command:  # a plugin's command: named as its own (the loop would say "the autopilot's")
            command = out[0]
            bad = command.problem() if isinstance(command, Command) else f"is not a Command: {command!r}"
            if bad is not None:
                raise PluginFault(f"{self.spec.describe()}: its command {bad}")
        return out


class FailedAutopilot:
    """Stands in for flight software a plugin of which failed to import or build: the run ends with status
    ``error`` at its first step, the failure its reason, and nothing is sent."""

    def __init__(self, fault: PluginFault, control_dt: float) -> None:
        self.fault = fault
        self.horizon_times = np.array([control_dt])
        self.mode_names: tuple[str, ...] = ()

    def step(self, obs: Observation, lap: Lap = no_lap) -> tuple[Command, StepLog]:
        raise self.fault


class GuardedMission(_Guard):
    """A ``Mission`` plugin whose failures name it: it raised, or returned what is not a ``MissionPlan`` (or a plan
    whose phase is not one of ``PHASES``)."""

    def __init__(self, part: Mission, spec: PluginSpec) -> None:
        self.part, self.spec = part, spec

    @property
    def phase(self) -> Phase:
        return self.part.phase

    def step(self, now: MissionInput) -> MissionPlan | None:
        plan = _call(self.spec, "step()", self.part.step, now)
        if plan is not None and not isinstance(plan, MissionPlan):
            raise PluginFault(f"{self.spec.describe()} returned {type(plan).__name__} from step(), not MissionPlan")
        phase = self.part.phase
        if phase not in PHASES or (plan is not None and plan.phase not in PHASES):
            raise PluginFault(f"{self.spec.describe()}'s phase is not one of {', '.join(PHASES)}")
        return plan


GUARDS: dict[Role, type] = {
    "estimator": GuardedEstimator,
    "predictor": GuardedPredictor,
    "controller": GuardedController,
    "autopilot": GuardedAutopilot,
    "mission": GuardedMission,
}


def guard(role: Role, part: Any, spec: PluginSpec) -> Any:
    """The part behind its role's guard."""
    return GUARDS[role](part, spec)


@functools.cache
def provenance() -> dict[str, str | None]:
    """quadtrack's version, and the git commit of its source when it runs from a checkout (``+`` marks
    uncommitted changes; ``None``: not a checkout)."""
    import subprocess
    from pathlib import Path

    from quadtrack import __version__

    commit = None
    here = Path(__file__).resolve().parent
    try:
        head = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "--show-toplevel", "--short=12", "HEAD"],
            capture_output=True,
            text=True,
            timeout=5,
        )
        lines = head.stdout.split()
        # quadtrack's own checkout (sim/ is this package), not some repository an installed copy lies in
        if (
            head.returncode == 0
            and len(lines) == 2
            and (Path(lines[0]) / "sim" / "plugins.py").resolve() == Path(__file__).resolve()
        ):
            dirty = subprocess.run(
                ["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
                capture_output=True,
                text=True,
                timeout=5,
            )
            commit = lines[1] + ("+" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        pass
    return {"version": __version__, "commit": commit}


def algorithm_record(label: str, used: Mapping[str, PluginSpec]) -> dict[str, Any]:
    """What produced a run (the metrics' ``algorithm``): the combination's label, each part it built (kind,
    target, package and version, an import path's file hash; ``quadtrack.loop.metrics.with_params`` adds the params the
    scenario gives it), and quadtrack's version and commit."""
    return {
        "label": label,
        "parts": {role: used[role].record() for role in ROLES if role in used},
        "quadtrack": dict(provenance()),
    }


def listing() -> str:
    """What ``quadtrack plugins`` prints: every installed plugin by group, with the package it comes from."""
    lines = []
    for role in (*ROLES, *COMPONENTS):
        lines.append(f"{GROUPS[role]} ({KIND_KEY.get(role, f'{role}.kind')}):")
        found = installed(role)
        if not found:
            lines.append("  (none)")
        width = max((len(n) for n in found), default=0)
        for name, spec in found.items():
            where = f"{spec.package} {spec.version}" if spec.package else "?"
            lines.append(f"  {name:<{width}}  {where:<24} {spec.target}")
    lines.append(f"{FIXTURES} (fitted to every world, inert unless their scenario keys ask):")
    eps = group(FIXTURES)
    if not eps:
        lines.append("  (none)")
    width = max((len(ep.name) for ep in eps), default=0)
    for ep in eps:
        package, version = origin(ep)
        where = f"{package} {version}" if package else "?"
        lines.append(f"  {ep.name:<{width}}  {where:<24} {ep.value}")
    return "\n".join(lines)
