"""``LinearMPC``: the paper's condensed linear MPC (eqs. 23-29) on OSQP (or DAQP or ProxQP: ``MPCConfig.solver``,
through ``quadtrack.control.qp``).

Decision vector (one OSQP variable vector, the layout used everywhere below):

    z = [ u~(0) ... u~(M-1) | s_tilt(1..P)  s_floor(1..P)  s_ceiling(1..P)  (s_speed(1..P)) ]
         4 M input deviations from hover   one slack per softened constraint family and step (>= 0)

Inputs after the control horizon M are held at the hover input (u~ = 0). Predictions over P steps are
condensed (eq. 24): X~ = Phi x~(0) + Gamma U. The cost (eq. 28) weighs position, velocity and yaw errors
against the reference and the input deviations; the slacks carry an exact (linear) penalty and a small
quadratic term. Constraints (eq. 29), one row each, in this order in OSQP's A, l and u:

    rotor thrusts  T_min <= Alloc^-1 (u_bar + u~(k)) <= T_max        k < M         hard
    tilt           |roll(k)|, |pitch(k)| <= limit + s_tilt(k)       k = 1..P       soft
                   |roll(k) +- pitch(k)| <= sqrt(2) limit + s_tilt(k)   k = 1..P       (an octagon: the tilt)
    floor          z(k) + s_floor(k) >= floor(k)                    k = 1..P       soft
    ceiling        z(k) - s_ceiling(k) <= ceiling                   k = 1..P       soft
    speed          |v_i(k)| <= limit + s_speed(k)                   k = 1..P       soft, optional
    slacks         s >= 0

The soft families are the table ``SOFT_FAMILIES`` (one entry each: the states bounded, an upper and/or a lower
limit from the config or the reference, combinations of the states bounded alike); their rows, slices, slacks
and bound maps are all made from it.

A task beyond the airframe (a reference the rotors and the tilt limit cannot follow) stays a well-posed problem:
the reference is brought to within ``MPCConfig.max_position_error_m`` of the quad, so the tracking cost never
outweighs the soft constraints' penalties, and the quad flies at its limits and falls behind. A solve that stops
at OSQP's iteration limit carries on from its last iterate (``OSQPSettings.retry_factor``) before it counts as
not solved.

The QP solver is set up once with a fixed sparsity (OSQP's terms below; ``control.qp`` gives DAQP and ProxQP the
same problem, in the same scaled variables); each solve updates q, l, u from maps made once per linearization.
A new heading is the same problem in turned axes when nothing in it sees the turn (equal x and y weights, no
soft family on a horizontal position or velocity, as the speed box is): only the per-step vectors are turned.
Otherwise Px/Ax are updated at the new heading.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Annotated

import numpy as np

from quadtrack.contracts import Airframe, Reference
from quadtrack.control.allocation import Allocator
from quadtrack.control.linear_model import (
    INPUT_DIM,
    LAGGED_STATE_DIM,
    PITCH,
    POS,
    RELINEARIZE_DEG,
    ROLL,
    VEL,
    VX,
    VY,
    VZ,
    YAW,
    HoverModel,
    X,
    Y,
    Z,
    state_dim,
)
from quadtrack.control.qp import (
    INTERRUPTED,
    DAQPSettings,
    OSQPSettings,
    ProxQPSettings,
    QPSolver,
    SolverName,
    make_solver,
)
from quadtrack.control.qp import QPResult as QPResult
from quadtrack.geometry import FloatArray, add_wrapped, wrap_angle
from quadtrack.settings import Setting

if TYPE_CHECKING:
    import scipy.sparse as sp

# Solve times are the thread's CPU time: the figure of the solver itself, not of whatever else the machine
# (or a bench's other workers) does meanwhile, which only adds wall-clock preemption to the tail.
_clock = time.thread_time

OUTPUTS = np.r_[POS.start : POS.stop, VEL.start : VEL.stop, YAW]  # tracked components of the state
NOUT = OUTPUTS.size


VIEW_PENALTY = 0.0  # the view family's exact penalty per metre of slack (the others': 1 per unit) ...
VIEW_QUADRATIC = 1.0  # ... and its quadratic one (the others': MPCConfig.slack_quadratic)
VIEW_RELEASE_M = 0.1  # a car this far outside the picture now is chased, not held in view (ViewGeometry.release_m)


@dataclass(frozen=True)
class ViewGeometry:
    """What keeping the car in the down camera's picture takes: the picture's faces and the car's fiducial.

    The camera looks along the body's -z from ``camera_z_m`` (the body frame; negative: below the centre); each
    face of its picture is a unit normal n (2,) in the body's x-y and its half-angle a (rad, see below), and the
    fiducial's centre (``marker_height_m`` above the car's origin) is in the picture, whole, while
    ``n . b <= a * h - margin_m`` for every face: b the fiducial's centre in the body frame (x-y), h the
    camera's height above it, ``margin_m`` the fiducial's half diagonal and a quiet zone.

    Linearized (small tilt, ``LinearMPC``'s hover model), with R = Rz(yaw) R_tilt: b = Rz(yaw)^T (c - p) +
    ``height_m`` (pitch, -roll), c the car, p the quad: a nose-down pitch swings the camera backwards and the car
    forwards in the picture by the tilt times the height (``height_m``: the camera's nominal height above the
    fiducial, at the tracking offset); h = p_z + ``camera_z_m`` - c_z - ``marker_height_m`` widens the view.

    A face's "tangent" is its half-angle in radians: the picture's edge is an angle from the optical axis, to which
    the tilt adds its own (atan(b / h) + tilt <= half-angle, the tilt's part exact), and atan(b / h) <= b / h
    makes the fiducial's part conservative. With the tangent itself the family let the car out of the picture at
    26 degrees of pitch while it read 6 cm inside: the camera's depth to the car shrinks with the tilt (h cos(tilt)
    - b sin(tilt)), which the linear rows do not see.

    The rows are made at the model's heading and held over the horizon (as the hover model holds its heading):
    a quad turning with the car at 1 rad/s sees its picture's faces turned by 0.6 rad at the horizon's end,
    which matters only for a car far from the picture's centre.

    The family holds a car in the picture; it does not bring one back: with the fiducial more than ``release_m``
    outside the picture at the current state, as the rows read it (for a level quad that is about 5 cm before the
    fiducial leaves the real picture: the rows are conservative), the solve drops it (the reference's
    ``look_at``). Released later, at the real picture's edge, the paper's start delivered fewer frames and its solves
    took many times the iterations. Bringing a car back is no job for it: the
    fastest way to swing the camera to a car ahead is to tilt back, away from it, and over a horizon of 0.3 s
    the MPC would rather do that than chase (on the paper's start, with the car out of the picture, it flipped
    the quad)."""

    faces: tuple[tuple[float, float, float], ...]  # (n_x, n_y, half-angle in rad) per face, body frame
    margin_m: float
    camera_z_m: float
    marker_height_m: float
    height_m: float
    release_m: float = VIEW_RELEASE_M

    @classmethod
    def of_camera(
        cls,
        fov_deg: tuple[float, float],
        camera_rotation_body: FloatArray,
        camera_z_m: float,
        marker_height_m: float,
        marker_side_m: float,
        height_m: float,
    ) -> ViewGeometry:
        """The picture of a camera with full horizontal and vertical fields of view ``fov_deg`` (its x and y) and
        mount ``camera_rotation_body`` (camera to body), which must look along the body's -z."""
        rot = np.asarray(camera_rotation_body, dtype=float)
        if not np.allclose(rot[:, 2], (0.0, 0.0, 1.0), atol=1e-6):
            raise ValueError("the view constraint needs a camera looking straight down the body's -z")
        faces = []
        for axis, fov in ((0, fov_deg[0]), (1, fov_deg[1])):
            half = math.radians(fov) / 2.0  # the half-angle itself, not its tangent: see the class's docstring
            for sign in (1.0, -1.0):
                n = sign * rot[0:2, axis]
                n = n / np.linalg.norm(n)
                faces.append((float(n[0]), float(n[1]), half))
        margin = marker_side_m / math.sqrt(2.0) + 0.03  # the fiducial's half diagonal and a 3 cm quiet zone
        return cls(tuple(faces), margin, camera_z_m, marker_height_m, height_m)

    def outside(self, x: FloatArray, yaw: float, point: FloatArray) -> float:
        """How far (m, the largest face's) ``point`` is outside the picture of a quad in state ``x`` (heading
        ``yaw``), linearized as the rows are; negative: inside."""
        weights, constants = self.rows(yaw)
        state = np.array([x[X], x[Y], x[Z], x[ROLL], x[PITCH]])
        return float(np.max(weights @ state - weights[:, 0:3] @ point - constants))

    def rows(self, yaw: float) -> tuple[FloatArray, FloatArray]:
        """Each face's weights on ``(x, y, z, roll, pitch)`` at heading ``yaw`` (faces, 5) and the constant of its
        limit (faces,): weights . state <= weights[0:3] . car + constant."""
        c, s = math.cos(yaw), math.sin(yaw)
        weights, constants = [], []
        for nx, ny, half in self.faces:
            wx, wy = c * nx - s * ny, s * nx + c * ny  # the face's normal in the world's x-y
            weights.append((-wx, -wy, -half, -self.height_m * ny, self.height_m * nx))
            constants.append(half * (self.camera_z_m - self.marker_height_m) - self.margin_m)
        return np.array(weights), np.array(constants)


@dataclass(frozen=True)
class MPCConfig:
    """Horizons, weights and limits of the MPC. The settings a scenario gives (its ``mpc`` section) state their
    unit, meaning and bounds on their fields (``quadtrack.settings``); the weights are on the world-frame errors
    and on the inputs' deviations from hover, and the bounds on tilt, altitude and speed are soft.

    Attributes:
        keep_in_view: whether the scenario asks for the view family (``view``; the builder resolves ``None``).
        slack_penalty: linear (exact-penalty) cost per unit of slack, per family [tilt, floor, ceiling,
            speed, view], in units of the normalized cost. With ``slack_quadratic`` it holds the limits to within
            0.5 deg of tilt and 1 cm of altitude on the aggressive tests (tests/test_control.py); larger
            values make ADMM converge far more slowly.
        slack_quadratic: the quadratic term on the slacks (strict convexity, and it stiffens the limits).
        view_slack_quadratic: the view family's own (a limit the quad often cannot meet at once: a quadratic cost
            of leaving the picture, not an exact penalty, so that a small excursion asks for a small correction).
        relinearize_deg: relinearize about the current heading when it drifts this far from the model's.
        max_position_error_m: a reference farther than this from the quad is moved towards it (all its steps
            alike) to this distance: the quad then flies at its limits towards the target and falls behind
            gracefully. Without it the tracking cost, quadratic in the error, outweighs every soft constraint's
            penalty when the quad has fallen metres behind (a task beyond its tilt limit or thrust): the tilt
            slack opens and ADMM stalls at its iteration limit. ``None``: the reference as given.
        normalize_cost: divide the cost by P * max(position_weight) so that the duals are O(1).
        solver: the QP solver (``quadtrack.control.qp.SOLVERS``), with its settings ``osqp``, ``daqp`` or
            ``proxqp``; the warm start (``OSQPSettings.shift_warm_start``, ``shift_duals``) is the same for each.
        view: the camera's picture and the car's fiducial, for the soft family that keeps the car in view
            (``ViewGeometry``); ``None``: the family is off.
    """

    horizon: Annotated[int, Setting("steps", "prediction horizon P", ge=2, le=200)] = 30
    control_horizon: Annotated[int, Setting("steps", "control horizon M (inputs after it are held)", ge=1, le=200)] = 10
    position_weight: Annotated[
        tuple[float, float, float],
        Setting("1/m^2", "weights on position error", gt=0),
    ] = (500.0, 500.0, 500.0)
    velocity_weight: Annotated[
        tuple[float, float, float],
        Setting("s^2/m^2", "weights on velocity error", ge=0),
    ] = (8.0, 8.0, 8.0)
    yaw_weight: Annotated[float, Setting("1/rad^2", "weight on heading error", ge=0)] = 2.0
    input_weight: Annotated[
        tuple[float, float, float, float],
        Setting("1/N^2, 1/(N m)^2", "weights on `[dFz, tau_x, tau_y, tau_z]`", gt=0),
    ] = (0.02, 2.0, 2.0, 2.0)
    tilt_limit_deg: Annotated[
        float,
        Setting("deg", "soft bound on the tilt (roll, pitch and their diagonals: within 1.08 x this)", gt=0, lt=90),
    ] = 35.0
    ceiling_m: Annotated[float, Setting("m", "soft altitude ceiling", gt=0, le=1000)] = 20.0
    speed_limit_mps: Annotated[
        float | None,
        Setting("m/s", "optional soft bound on each velocity component", gt=0),
    ] = None
    keep_in_view: Annotated[
        bool | None,
        Setting(
            "",
            "keep the car in the down camera's picture over the horizon (a soft constraint on the predicted car "
            "relative to the quad, for the predicted tilt); none: on for a rendered camera",
        ),
    ] = None
    slack_penalty: tuple[float, float, float, float, float] = (1.0, 1.0, 1.0, 1.0, VIEW_PENALTY)
    view: ViewGeometry | None = None
    slack_quadratic: float = 10.0
    view_slack_quadratic: float = VIEW_QUADRATIC
    relinearize_deg: float = RELINEARIZE_DEG
    max_position_error_m: float | None = 3.0
    normalize_cost: bool = True
    solver: Annotated[
        SolverName,
        Setting(
            "",
            "the QP solver: `osqp` (ADMM), `daqp` (dual active set) or `proxqp` (proximal augmented Lagrangian); "
            'the latter two are the `solvers` extra (`pip install "quadtrack[solvers]"`, docs: speed, which QP solver)',
        ),
    ] = "osqp"
    osqp: OSQPSettings = field(default_factory=OSQPSettings)
    daqp: DAQPSettings = field(default_factory=DAQPSettings)
    proxqp: ProxQPSettings = field(default_factory=ProxQPSettings)

    def __post_init__(self) -> None:
        if not 0 < self.control_horizon <= self.horizon:
            raise ValueError(f"control_horizon ({self.control_horizon}) must be in 1..horizon ({self.horizon})")
        if self.tilt_limit_deg <= 0 or self.tilt_limit_deg >= 90:
            raise ValueError("tilt_limit_deg must be in (0, 90)")
        if self.solver not in ("osqp", "daqp", "proxqp"):
            raise ValueError(f"solver must be one of osqp, daqp, proxqp, got {self.solver!r}")


@dataclass(frozen=True)
class SoftFamily:
    """One softened constraint family, one entry of ``SOFT_FAMILIES``: each of ``states`` at every step k = 1..P
    kept at most ``upper`` + s(k) and/or at least ``lower`` - s(k), all its rows sharing the family's slack
    s(k) >= 0, whose exact penalty is ``MPCConfig.slack_penalty[i]`` for the table's i-th family.

    A limit is a constant from the config (``None``: the family is off for that config) or the name of a
    per-step (P,) field of ``Reference``. Everything else (A's rows, OSQP's slices, the bounds' affine maps,
    l and u per step, whether a new heading is only turned axes) is made from the table.

    ``combinations`` bound the norm of the family's states, not only each state: each is a row c of weights on
    ``states``, kept within ``|c| limit`` (a face of the polygon around the circle of radius ``limit``, on the
    same slack); a constant limit only. The tilt's two diagonals make its box an octagon: with the box alone a
    roll and a pitch each at the limit tilt the quad by far more (65 deg at a 50 deg limit, where four rotors at
    full thrust no longer hold it up). They cost half as many ADMM iterations again over
    ``benchmarks/mpc_solve.py``'s transient; on every third step only, a fifth, but then the steps between are
    free and some solves need 5000 iterations (hard-poor-camera, hard-accel-14).

    ``rows`` instead states the family's rows itself, relative to a point of the reference: ``rows(config, yaw)``
    gives the weights (R, len(states)) of R rows (each at every step) at the model's heading ``yaw`` and their
    constants (R,), or ``None`` (off); the first three states are x, y, z and the ``upper`` limit names a (P, 3)
    field of ``Reference``: each row keeps ``weights . state <= weights[0:3] . point(k) + constant`` (``None``
    point: no bound). Such a family turns with the axes (the point is turned with them) and its rows are made
    again at each new heading the matrices are."""

    name: str
    states: tuple[int, ...]
    upper: Callable[[MPCConfig], float | None] | str | None = None
    lower: Callable[[MPCConfig], float | None] | str | None = None
    combinations: tuple[tuple[float, ...], ...] = ()
    rows: Callable[[MPCConfig, float], tuple[FloatArray, FloatArray] | None] | None = None
    quadratic: Callable[[MPCConfig], float] | None = None  # its slacks' quadratic term (None: slack_quadratic)

    def limits(self, config: MPCConfig) -> list[tuple[bool, float | str]] | None:
        """(upper?, limit) of each bounded side, upper first, for ``config``; ``None`` if the family is off."""
        if self.rows is not None and self.rows(config, 0.0) is None:
            return None
        sides: list[tuple[bool, float | str]] = []
        for upper, limit in ((True, self.upper), (False, self.lower)):
            if limit is None:
                continue
            value = limit if isinstance(limit, str) else limit(config)
            if value is None:
                return None
            sides.append((upper, value))
        return sides


def _minus(value: float | None) -> float | None:
    return None if value is None else -value


def _view_rows(config: MPCConfig, yaw: float) -> tuple[FloatArray, FloatArray] | None:
    return None if config.view is None else config.view.rows(yaw)


SOFT_FAMILIES = (
    SoftFamily(
        "tilt",
        (ROLL, PITCH),
        upper=lambda c: math.radians(c.tilt_limit_deg),
        lower=lambda c: -math.radians(c.tilt_limit_deg),
        combinations=((1.0, 1.0), (1.0, -1.0)),
    ),
    SoftFamily("floor", (Z,), lower="floor_m"),
    SoftFamily("ceiling", (Z,), upper=lambda c: c.ceiling_m),
    SoftFamily("speed", (VX, VY, VZ), upper=lambda c: c.speed_limit_mps, lower=lambda c: _minus(c.speed_limit_mps)),
    SoftFamily(
        "view", (X, Y, Z, ROLL, PITCH), upper="look_at", rows=_view_rows, quadratic=lambda c: c.view_slack_quadratic
    ),
)

_TURNED = frozenset((X, Y, VX, VY))  # the states a turn of the world's x-y axes changes


@dataclass(frozen=True, eq=False)
class _Bound:
    """One bounded side of a family in the QP: its rows of A, l and u (``qp``), the map from the stacked
    prediction (n P) to the quantities it bounds (``select``, one row each, in blocks of P steps), its slack
    block, its limit (a constant, or a ``Reference`` field), the limit's factor per row (``scale``: 1, or a
    combination's norm) and its rows in the bounds' affine map (``moving``: the constant limits first, in table
    order, then the reference's)."""

    upper: bool
    qp: slice
    select: np.ndarray
    slack: int
    limit: float | str
    scale: np.ndarray
    steps: np.ndarray  # the step index k - 1 of each row (0..P-1)
    moving: slice
    family: SoftFamily | None = None  # a family stating its own rows (SoftFamily.rows): made again per heading
    faces: np.ndarray | None = None  # then each row's row of the family (0..R-1)
    relative: np.ndarray | None = None  # ... its weights (rows, 3) on the reference's point
    constant: np.ndarray | None = None  # ... and its limit's constant (rows,)

    @property
    def size(self) -> int:
        return int(self.select.shape[0])

    def at_heading(self, config: MPCConfig, yaw: float, n: int) -> _Bound:
        """This bound at the model's heading ``yaw`` (itself unless its family states its own rows)."""
        if self.family is None or self.family.rows is None or self.faces is None:
            return self
        made = self.family.rows(config, yaw)
        assert made is not None
        weights, constants = made
        select = np.zeros_like(self.select)
        for idx, w in zip(self.family.states, weights.T, strict=True):
            select[np.arange(self.size), self.steps * n + idx] = w[self.faces]
        return dataclasses.replace(
            self, select=select, relative=weights[self.faces, 0:3], constant=constants[self.faces]
        )

    def reference_limit(self, ref: Reference) -> FloatArray:
        """The limit (rows,) of a bound whose limit is a ``Reference`` field, for ``ref``."""
        assert isinstance(self.limit, str)
        value = getattr(ref, self.limit)
        if self.relative is None:
            return np.asarray(value, dtype=float)
        if value is None:
            return np.full(self.size, np.inf)
        assert self.constant is not None
        point = np.asarray(value, dtype=float)[self.steps]
        return np.asarray(np.einsum("ri,ri->r", point, self.relative) + self.constant)

    @functools.cached_property
    def _gather(self) -> tuple[np.ndarray, np.ndarray]:
        """(columns, weights) of each row's entries of ``select``, padded with weight 0 to the widest row."""
        width = max(1, int((self.select != 0).sum(axis=1).max()))
        cols = np.zeros((self.size, width), dtype=np.int64)
        weights = np.zeros((self.size, width))
        for i, row in enumerate(self.select):
            nz = np.flatnonzero(row)
            cols[i, : nz.size], weights[i, : nz.size] = nz, row[nz]
        return cols, weights

    def of(self, stacked: FloatArray) -> FloatArray:
        """``select @ stacked`` for a stacked prediction (n P,) or its matrices (n P, m), from the few entries."""
        cols, weights = self._gather
        picked = stacked[cols]
        if picked.ndim == 2:
            return np.asarray((picked * weights).sum(axis=1))
        return np.asarray(np.einsum("rw...,rw->r...", picked, weights))

    def offset(self) -> np.ndarray:
        """The constant part of the bound per row (0 for a reference's limit, added per step)."""
        return np.zeros(self.size) if isinstance(self.limit, str) else self.limit * self.scale


@dataclass(frozen=True, eq=False)
class MPCResult:
    """One solve: the wrench [Fz, tau] (4,) and rotor thrusts (4,) to apply, the predicted states (P, n),
    OSQP's status, whether it solved, the iterations, the CPU time (including building q/l/u) and, when
    the solve failed, which fallback was used (``plan`` or ``hover``)."""

    wrench: FloatArray
    thrusts: FloatArray
    predicted: FloatArray
    status: str
    solved: bool
    iterations: int
    solve_time_s: float
    fallback: str | None = None


@dataclass(frozen=True, eq=False)
class _Condensed:
    """The condensed matrices of one linearization (shapes for P steps, M inputs, z = [U | s])."""

    phi: FloatArray  # (12 P, 12)
    gamma: FloatArray  # (12 P, 4 M)
    gamma_d: FloatArray  # (12 P, 3): the response to a constant acceleration disturbance
    gamma_tail: FloatArray  # (12 P, 4): the response to an input deviation held after the control horizon
    hessian: FloatArray  # (n_z, n_z), OSQP's P
    q_gain_x: FloatArray  # (4 M, 12)
    q_gain_r: FloatArray  # (4 M, 7 P)
    q_gain_d: FloatArray  # (4 M, 3)
    q_gain_tail: FloatArray  # (4 M, 4)
    constraints: FloatArray  # (rows, n_z), OSQP's A
    q_map: FloatArray  # (4 M, n + 7 P + 3): q_u from [x~ | r | d]
    bound_map: FloatArray  # (moving bound rows, n + 3): the state bounds from [x~ | d] ...
    bound_offset: FloatArray  # ... plus these
    path: FloatArray  # (n P, n + 4 M + 3): the predicted states from [x~ | U | d]
    bounds: list[_Bound]  # the soft families' bounds at this linearization's heading


@dataclass(frozen=True, eq=False)
class _Setup:
    """What a ``LinearMPC``'s set-up makes from its airframe, config, period and the table of soft families
    alone (read-only, ``_setup_key``): the families' rows, the condensed matrices at heading 0, OSQP's variable
    scaling and sparsity patterns, and the warm start's shift maps. Controllers of the same four in one process (a
    bench worker's runs, a sweep's cell) share it; each still sets up its own solver."""

    bounds: tuple[_Bound, ...]
    moving_order: tuple[int, ...]
    penalties: FloatArray
    quadratics: FloatArray
    turned: bool
    model: HoverModel
    condensed: _Condensed
    d: FloatArray
    a_mask: np.ndarray
    p_mask: np.ndarray
    a_idx: tuple[np.ndarray, np.ndarray]
    p_idx: tuple[np.ndarray, np.ndarray]
    x_shift: np.ndarray
    y_shift: np.ndarray

    def frozen(self) -> _Setup:
        """This set-up with every array read-only (a shared one is never written)."""
        arrays = [self.penalties, self.quadratics, self.d, self.a_mask, self.p_mask, self.x_shift, self.y_shift]
        arrays += [*self.a_idx, *self.p_idx, self.model.a, self.model.b, self.model.bd]
        arrays += [v for v in vars(self.condensed).values() if isinstance(v, np.ndarray)]
        for array in arrays:
            array.flags.writeable = False
        return self


_SETUPS: OrderedDict[tuple[object, ...], _Setup] = OrderedDict()  # the newest few, by _setup_key
_SETUPS_KEPT = 8


def _frozen_value(value: object) -> object:
    """A hashable stand-in equal for equal values: arrays by their bytes, dataclasses field by field."""
    if isinstance(value, np.ndarray):
        return ("array", value.shape, value.dtype.str, value.tobytes())
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        fields = tuple((f.name, _frozen_value(getattr(value, f.name))) for f in dataclasses.fields(value))
        return (type(value).__qualname__, fields)
    if isinstance(value, tuple | list):
        return tuple(_frozen_value(v) for v in value)
    if hasattr(value, "model_dump_json"):  # a solver's settings (pydantic)
        return (type(value).__qualname__, value.model_dump_json())
    hash(value)
    return value


def _setup_key(airframe: Airframe, config: MPCConfig, dt: float) -> tuple[object, ...]:
    """What a set-up is made from: the airframe, the config, the period and the table of soft families."""
    return (_frozen_value(airframe), _frozen_value(config), float(dt), _frozen_value(SOFT_FAMILIES))


class LinearMPC:
    """The receding-horizon controller. ``solve(x, reference)`` once per control step."""

    def __init__(self, airframe: Airframe, config: MPCConfig, dt: float) -> None:
        self.airframe = airframe
        self.config = config
        self.dt = dt
        self.allocator = Allocator(airframe)
        self.P, self.M = config.horizon, config.control_horizon
        self.n_u = INPUT_DIM * self.M
        self.n = state_dim(airframe.rotor_time_constant_s)  # state dimension: 12, or 16 with the rotor lag
        self._horizon_times = np.arange(1, self.P + 1, dtype=float) * dt
        self._horizon_times.flags.writeable = False
        key = _setup_key(airframe, config, dt)
        shared = _SETUPS.get(key)
        if shared is None:
            penalties, quadratics, turned = self._lay_out_bounds()
        else:
            _SETUPS.move_to_end(key)
            self._bounds, self._moving_order = list(shared.bounds), list(shared.moving_order)
            penalties, quadratics, turned = shared.penalties, shared.quadratics, shared.turned
        self._sees = config.view is not None  # the view family is on: the reference's look_at is used
        self.n_families = penalties.size  # the config's families of SOFT_FAMILIES
        self.n_slack = self.n_families * self.P  # one slack per family and step k = 1..P
        self.n_z = self.n_u + self.n_slack
        self._q_out = np.tile(
            np.r_[config.position_weight, config.velocity_weight, config.yaw_weight], self.P
        )  # (NOUT P,)
        self._r_in = np.tile(np.asarray(config.input_weight, dtype=float), self.M)
        self._slack_linear = np.repeat(penalties, self.P)
        self._slack_quadratic = np.repeat(quadratics, self.P)
        # The tracking cost is normalized so a 1 m position error held over the horizon costs about 1: the
        # constraint duals are then O(1)-O(100) and an exact slack penalty of modest size is exact, which is
        # what ADMM converges on quickly (a penalty of 1e4 in raw units needs hundreds of iterations).
        self._cost_scale = 1.0 / (self.P * max(config.position_weight)) if config.normalize_cost else 1.0
        self._hover_thrusts = self.allocator.wrench_to_thrusts(self.allocator.hover_wrench)
        # steady_input as a matrix (4, 3): the extra collective thrust m (-d_z) holds a vertical push
        self._steady = np.zeros((INPUT_DIM, 3))
        self._steady[0, 2] = -airframe.mass_kg
        self.not_solved = 0
        self.solves = 0
        self._plan: FloatArray | None = None  # last solved U (4M,), for warm start and fallback
        self._z_prev: FloatArray | None = None
        w_p, w_v = config.position_weight, config.velocity_weight
        # a new heading is the same problem in turned axes when the cost and the constraints do not see the turn
        self._turnable = not turned and w_p[0] == w_p[1] and w_v[0] == w_v[1]
        self._axes_yaw = 0.0  # the heading the condensed matrices were made at
        if shared is None:
            shared = _SETUPS[key] = self._make_setup(penalties, quadratics, turned)
            while len(_SETUPS) > _SETUPS_KEPT:
                _SETUPS.popitem(last=False)
        self.model, self._m = shared.model, shared.condensed
        self._setup_osqp(shared)

    @property
    def horizon_times(self) -> FloatArray:
        """(P,) the horizon's instants k dt, k = 1..P, in s from now (read-only)."""
        return self._horizon_times

    @property
    def models_rotor_lag(self) -> bool:
        """Whether the model has the rotor lag's 4 states (the airframe's time constant > 0): the state given to
        ``solve`` then has 16 entries."""
        return self.n == LAGGED_STATE_DIM

    @property
    def state_dim(self) -> int:
        """The length of the state ``solve`` takes: 12, or 16 with the rotor lag."""
        return self.n

    def _linearized(self, yaw: float) -> HoverModel:
        """The hover model at heading ``yaw``, with the airframe's rotor lag."""
        return HoverModel.at(self.airframe, yaw, self.dt, self.airframe.rotor_time_constant_s)

    def _lay_out_bounds(self) -> tuple[FloatArray, FloatArray, bool]:
        """The rows of the config's soft families (``SOFT_FAMILIES``, in table order) in OSQP's A, l and u after
        the rotor rows, each family's slack block in its order, and the bounds' affine map's rows. Returns the
        families' slack penalties, their quadratic terms and whether any family bounds a state a turn of the x-y axes
        changes."""
        P, n = self.P, self.n
        bounds: list[tuple[bool, np.ndarray, int, float | str, np.ndarray, np.ndarray, SoftFamily | None]] = []
        faces: dict[int, np.ndarray] = {}
        penalties: list[float] = []
        quadratics: list[float] = []
        turned = False
        for i, family in enumerate(SOFT_FAMILIES):
            sides = family.limits(self.config)
            if sides is None:
                continue
            if i >= len(self.config.slack_penalty):
                raise ValueError(f"MPCConfig.slack_penalty has no entry for the soft family {family.name!r}")
            if family.rows is not None:  # rows of its own, relative to a point: made at each heading
                made = family.rows(self.config, 0.0)
                assert made is not None
                weights = list(made[0])
            else:
                # one row per state and per combination of the states at every step k = 1..P (a block of P each)
                weights = [np.eye(len(family.states))[j] for j in range(len(family.states))]
                weights += [np.asarray(c, dtype=float) for c in family.combinations]
            blocks = [np.arange(P)] * len(weights)
            steps = np.concatenate(blocks)
            norms = [1.0 if family.rows is not None else float(np.linalg.norm(w)) for w in weights]
            scale = np.concatenate([np.full(k.size, norm) for norm, k in zip(norms, blocks, strict=True)])
            select = np.zeros((steps.size, n * P))
            first = 0
            for w, k in zip(weights, blocks, strict=True):
                for idx, weight in zip(family.states, w, strict=True):
                    select[first + np.arange(k.size), k * n + idx] = weight
                first += k.size
            if family.combinations and any(isinstance(limit, str) for _, limit in sides):
                raise ValueError(f"soft family {family.name!r}: combinations need a constant limit")
            own = family if family.rows is not None else None
            for upper, limit in sides:
                if own is not None:
                    faces[len(bounds)] = np.repeat(np.arange(len(weights)), P)
                bounds.append((upper, select, len(penalties), limit, scale, steps, own))
            penalties.append(float(self.config.slack_penalty[i]))
            quadratics.append(
                self.config.slack_quadratic if family.quadratic is None else family.quadratic(self.config)
            )
            turned = turned or (own is None and not _TURNED.isdisjoint(family.states))
        # the bounds' map: the constant limits' rows first, then the ones the reference's limits are added to
        moving = sorted(range(len(bounds)), key=lambda j: isinstance(bounds[j][3], str))
        moving_rows, row = {}, 0
        for j in moving:
            moving_rows[j] = slice(row, row + bounds[j][1].shape[0])
            row = moving_rows[j].stop
        row = self.n_u
        self._bounds = []
        for j, (upper, select, slack, limit, scale, steps, own) in enumerate(bounds):
            qp = slice(row, row + select.shape[0])
            bound = _Bound(upper, qp, select, slack, limit, scale, steps, moving_rows[j], own, faces.get(j))
            self._bounds.append(bound.at_heading(self.config, 0.0, n))
            row = qp.stop
        self._moving_order = moving  # the bounds' map's order
        return np.asarray(penalties, dtype=float), np.asarray(quadratics, dtype=float), turned

    def _bounds_at(self, yaw: float) -> list[_Bound]:
        """The bounds with the rows of the families that state their own made at heading ``yaw``."""
        return [b.at_heading(self.config, yaw, self.n) for b in self._bounds]

    # -- matrices ---------------------------------------------------------------------------------------
    def _build(self, model: HoverModel) -> None:
        self.model = model
        self._m = self._condense(model)
        self._q_map = self._m.q_map * self._d[: self.n_u, None]  # q_u in OSQP's scaled variables

    def _condense(self, model: HoverModel) -> _Condensed:
        """Condensed prediction matrices and everything derived from them, for one linearization."""
        P, M, n = self.P, self.M, self.n
        powers = [np.eye(n)]
        for _ in range(P):
            powers.append(model.a @ powers[-1])
        phi = np.vstack(powers[1:])  # (12 P, 12): rows of A^k, k = 1..P
        gamma = np.zeros((n * P, self.n_u))  # (12 P, 4 M): block (k, j) = A^(k-1-j) B for j < min(k, M)
        response = (np.array(powers[:P]) @ model.b).reshape(n * P, INPUT_DIM)  # A^i B stacked, i = 0..P-1
        for j in range(M):  # column block j is the response shifted down by j steps
            gamma[j * n :, j * INPUT_DIM : (j + 1) * INPUT_DIM] = response[: (P - j) * n]
        gamma_d = np.zeros((n * P, 3))  # block k = sum_{i<k} A^i B_d
        gamma_tail = np.zeros((n * P, INPUT_DIM))  # block k = sum_{M<=j<k} A^(k-1-j) B
        gd, gt = np.zeros((n, 3)), np.zeros((n, INPUT_DIM))
        for k in range(1, P + 1):
            gd = model.a @ gd + model.bd
            gt = model.a @ gt + (model.b if k > M else 0.0)
            gamma_d[(k - 1) * n : k * n] = gd
            gamma_tail[(k - 1) * n : k * n] = gt
        out_rows = (np.arange(P)[:, None] * n + OUTPUTS[None, :]).ravel()
        gamma_y = gamma[out_rows]
        qg = gamma_y.T * (self._q_out * self._cost_scale)  # Gamma_y^T Q, normalized
        hessian = np.zeros((self.n_z, self.n_z))
        hessian[: self.n_u, : self.n_u] = 2.0 * (qg @ gamma_y + np.diag(self._r_in * self._cost_scale))
        hessian[self.n_u :, self.n_u :] = 2.0 * np.diag(self._slack_quadratic)
        q_gain_x = 2.0 * qg @ phi[out_rows]  # q_u = q_gain_x x~ - q_gain_r r (+ the disturbance terms)
        q_gain_d = 2.0 * qg @ gamma_d[out_rows]
        q_gain_tail = 2.0 * qg @ gamma_tail[out_rows]
        bounds = self._bounds_at(model.yaw)
        q_map, bound_map, bound_offset, path = self._affine_maps(
            bounds, phi, gamma, gamma_d, gamma_tail, 2.0 * qg, q_gain_x, q_gain_d, q_gain_tail
        )
        return _Condensed(
            phi=phi,
            gamma=gamma,
            gamma_d=gamma_d,
            gamma_tail=gamma_tail,
            hessian=hessian,
            q_gain_x=q_gain_x,
            q_gain_r=2.0 * qg,
            q_gain_d=q_gain_d,
            q_gain_tail=q_gain_tail,
            constraints=self._assemble_constraints(bounds, gamma),
            q_map=q_map,
            bound_map=bound_map,
            bound_offset=bound_offset,
            path=path,
            bounds=bounds,
        )

    def _affine_maps(
        self,
        bounds: list[_Bound],
        phi: FloatArray,
        gamma: FloatArray,
        gamma_d: FloatArray,
        gamma_tail: FloatArray,
        q_gain_r: FloatArray,
        q_gain_x: FloatArray,
        q_gain_d: FloatArray,
        q_gain_tail: FloatArray,
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """What changes per step is affine in the deviation state x~ (n), the reference outputs r (7 P) and the
        disturbance d (3): q_u is a matrix times ``[x~ | r | d]``; every state bound moves with the unforced
        prediction ``free = Phi x~ + (Gamma_d + Gamma_tail S) d`` (S the steady input of ``steady_input``), a
        matrix times ``[x~ | d]`` plus a constant; the predicted states are a matrix times ``[x~ | U | d]``.

        Rows of the bounds' map (``_lay_out_bounds``): -free at each bounded side's rows, plus its limit when it
        is a constant (tilt's upper and lower, the ceiling, the speed's upper and lower); then the sides whose
        limit comes from the reference per step and is added to them (the floor: it may be -inf).
        Returns (q map, bounds' map, bounds' constant, path map).
        """
        steady = self._steady  # u_ss = steady @ d
        free_d = gamma_d + gamma_tail @ steady  # (n P, 3)
        q_d = (
            q_gain_d
            + q_gain_tail @ steady
            - 2.0 * self._cost_scale * (self._r_in[:, None] * np.tile(steady, (self.M, 1)))
        )
        q_map = np.hstack([q_gain_x, -q_gain_r, q_d])  # (n_u, n + 7 P + 3)
        free = np.hstack([phi, free_d])  # (n P, n + 3): the free states from [x~ | d]
        moving = [bounds[j] for j in self._moving_order]
        rows = [-b.of(free) for b in moving]
        offset = [b.offset() for b in moving]
        path = np.hstack([phi, gamma, free_d])
        return q_map, np.vstack(rows), np.concatenate(offset), path

    def _assemble_constraints(self, bounds: list[_Bound], gamma: FloatArray) -> FloatArray:
        blocks = []
        # rotor thrusts: Alloc^-1 applied to each of the M inputs
        rotor = np.kron(np.eye(self.M), self.allocator.inverse)
        blocks.append(np.hstack([rotor, np.zeros((self.n_u, self.n_slack))]))

        for b in bounds:  # state - s <= limit (upper), state + s >= limit (lower)
            # each row uses the slack of its family at its step
            size = b.size
            s = np.zeros((size, self.n_slack))
            s[np.arange(size), b.slack * self.P + b.steps] = -1.0 if b.upper else 1.0
            blocks.append(np.hstack([b.of(gamma), s]))
        blocks.append(np.hstack([np.zeros((self.n_slack, self.n_u)), np.eye(self.n_slack)]))  # s >= 0
        return np.vstack(blocks)

    # -- OSQP -------------------------------------------------------------------------------------------
    def _scaled(self, m: _Condensed) -> tuple[FloatArray, FloatArray]:
        """OSQP's P and A for the scaled variable v = z / d (Jacobi scaling of the Hessian's diagonal)."""
        d = self._d
        return m.hessian * np.outer(d, d), m.constraints * d

    def _make_setup(self, penalties: FloatArray, quadratics: FloatArray, turned: bool) -> _Setup:
        """The shared part of the set-up (``_Setup``), once the bounds are laid out (``_lay_out_bounds``)."""
        model = self._linearized(0.0)
        m = self._condense(model)
        # Variables are scaled so the Hessian has a unit diagonal: thrust and torque deviations differ by
        # orders of magnitude in their effect, and ADMM converges far faster on the equilibrated problem.
        d = 1.0 / np.sqrt(np.diag(m.hessian))
        # A fixed sparsity pattern: the union of the structural nonzeros at this and a generic heading, so a
        # relinearization never needs an entry the pattern lacks.
        generic = self._condense(self._linearized(0.7))
        a_mask = (m.constraints != 0) | (generic.constraints != 0)
        p_mask = np.triu((m.hessian != 0) | (generic.hessian != 0))
        return _Setup(
            bounds=tuple(self._bounds),
            moving_order=tuple(self._moving_order),
            penalties=penalties,
            quadratics=quadratics,
            turned=turned,
            model=model,
            condensed=m,
            d=d,
            a_mask=a_mask,
            p_mask=p_mask,
            a_idx=self._pattern(a_mask),
            p_idx=self._pattern(p_mask),
            x_shift=self._shift_map(self.n_u, self.n_slack),
            y_shift=self._dual_shift_map(self._n_rows),
        ).frozen()

    @property
    def _n_rows(self) -> int:
        """OSQP's constraint rows: the rotors', the soft families', then the slacks' s >= 0."""
        return (self._bounds[-1].qp.stop if self._bounds else self.n_u) + self.n_slack

    def _setup_osqp(self, shared: _Setup) -> None:
        """Set up this controller's own solver on the shared scaling and patterns."""
        self._d, a_mask, p_mask = shared.d, shared.a_mask, shared.p_mask
        self._a_idx, self._p_idx = shared.a_idx, shared.p_idx
        p_scaled, a_scaled = self._scaled(self._m)
        a_csc = self._csc(a_scaled, a_mask, self._a_idx)
        p_csc = self._csc(p_scaled, p_mask, self._p_idx)
        n_rows = self._n_rows
        end = n_rows - self.n_slack  # the slacks' rows s >= 0 follow
        self._l = np.full(n_rows, -np.inf)
        self._u = np.full(n_rows, np.inf)
        hover_t = self._hover_thrusts
        self._l[: self.n_u] = np.tile(self.airframe.thrust_min_n - hover_t, self.M)
        self._u[: self.n_u] = np.tile(self.airframe.thrust_max_n - hover_t, self.M)
        self._l[end:] = 0.0
        self._inv_d = 1.0 / self._d
        self._x_shift, self._y_shift = shared.x_shift, shared.y_shift
        self._y_prev: FloatArray | None = None
        self._y_cold = np.zeros(n_rows)
        self._y_cold[end:] = -self._slack_linear
        x_rep = np.zeros(self.n)
        x_rep[POS] = (-1.0, -1.0, -1.0)  # a representative 1 m error, so OSQP scales the cost sensibly
        q0, lo0, up0 = self._vectors(x_rep, Reference.hold(np.zeros(3), 0.0, self.P))
        config = self.config
        self._solver: QPSolver = make_solver(
            config.solver, p_csc, q0 * self._d, a_csc, lo0, up0, getattr(config, config.solver)
        )
        # the per-step path: q (scaled), l and u kept here and only their moving rows rewritten
        self._q_map = self._m.q_map * self._d[: self.n_u, None]
        self._q_in = np.zeros(self._m.q_map.shape[1])  # [x~ | r | d]
        self._bound_in = np.zeros(self.n + 3)  # [x~ | d]
        self._q_s = np.empty(self.n_z)
        self._q_s[self.n_u :] = self._slack_linear * self._d[self.n_u :]
        self._lo = np.maximum(self._l, -QPSolver.INFINITY)
        self._up = np.minimum(self._u, QPSolver.INFINITY)
        # the bounds that move per step: (l or u, its rows, the bounds' map's rows), and those with a reference's
        # limit with the clip to OSQP's infinity
        moving = [(j, self._bounds[j]) for j in self._moving_order]
        self._constant_moves = [
            (self._up if b.upper else self._lo, b.qp, b.moving) for _, b in moving if not isinstance(b.limit, str)
        ]
        self._reference_moves = [
            (np.minimum, QPSolver.INFINITY, self._up, b.qp, b.moving, j)
            if b.upper
            else (np.maximum, -QPSolver.INFINITY, self._lo, b.qp, b.moving, j)
            for j, b in moving
            if isinstance(b.limit, str)
        ]
        self._path_in = np.zeros(self._m.path.shape[1])

    def _shift_map(self, n_inputs: int, n_per_step: int) -> np.ndarray:
        """Source index of each entry of a vector laid out as [M input blocks | blocks of P per-step rows] one
        receding step later: input block j takes block j + 1 (the last becomes hover, index -1), per-step row k
        takes row k + 1 of its block (the last repeats)."""
        src = np.empty(n_inputs + n_per_step, dtype=np.int64)
        src[: n_inputs - INPUT_DIM] = np.arange(INPUT_DIM, n_inputs)
        src[n_inputs - INPUT_DIM : n_inputs] = -1
        k = np.arange(n_per_step)
        src[n_inputs:] = n_inputs + np.where(k % self.P == self.P - 1, k, k + 1)
        return src

    def _dual_shift_map(self, n_rows: int) -> np.ndarray:
        """``_shift_map`` for the constraints' duals: the rotor rows as inputs, each bound's row at step k takes
        its row at step k + 1 (itself where there is none, as at the horizon's end or between strided steps), the
        slacks' rows as slacks."""
        src = self._shift_map(self.n_u, n_rows - self.n_u)
        for b in self._bounds:
            cols = [np.flatnonzero(row) for row in b.select]  # a row: the weights on states at its step
            kinds = [(tuple(c % self.n), tuple(b.select[i, c])) for i, c in enumerate(cols)]
            row_at = {
                (kind, int(step)): b.qp.start + i for i, (kind, step) in enumerate(zip(kinds, b.steps, strict=True))
            }
            for i, (kind, step) in enumerate(zip(kinds, b.steps, strict=True)):
                src[b.qp.start + i] = row_at.get((kind, int(step) + 1), b.qp.start + i)
        return src

    @staticmethod
    def _shifted(prev: FloatArray, src: np.ndarray) -> FloatArray:
        """``prev`` rearranged by a ``_shift_map`` (its -1 entries read a zero appended to ``prev``)."""
        ext = np.empty(prev.size + 1)
        ext[:-1] = prev
        ext[-1] = 0.0
        return ext[src]

    @staticmethod
    def _pattern(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(rows, cols) of the pattern's entries in CSC order (column-major)."""
        cols, rows = np.nonzero(mask.T)
        return rows, cols

    @staticmethod
    def _csc(dense: FloatArray, mask: np.ndarray, idx: tuple[np.ndarray, np.ndarray]) -> sp.csc_matrix:
        import scipy.sparse as sp  # here, not at the top: the config above is a scenario's, which check reads

        rows, cols = idx
        indptr = np.r_[0, np.cumsum(mask.sum(axis=0))]
        return sp.csc_matrix((dense[rows, cols], rows, indptr), shape=dense.shape)

    def _relinearize(self, yaw: float) -> None:
        """Linearize about heading ``yaw``. The hover model at a heading is the model at heading 0 seen in axes
        turned by it (A(yaw) = S A(0) S^T, B(yaw) = S B(0), S turning the world x-y of position and velocity);
        when the cost and every constraint are unchanged by that turn (equal x and y weights, no soft family on
        a horizontal position or velocity such as the speed box),
        the condensed problem is the same problem in those axes: only the per-step vectors are turned
        (``_to_model_axes``), and neither the matrices nor OSQP's factorization change."""
        model = self._linearized(yaw)
        if self._turnable:
            self.model = model
            return
        self._build(model)
        self._axes_yaw = yaw
        p_scaled, a_scaled = self._scaled(self._m)
        self._solver.update_matrices(p_scaled[self._p_idx], a_scaled[self._a_idx])

    def _to_model_axes(
        self, x_dev: FloatArray, ref: Reference, disturbance: FloatArray | None
    ) -> tuple[FloatArray, Reference, FloatArray | None]:
        """The deviation state, reference and disturbance in the axes the condensed matrices were made in."""
        turn = self._turn()
        if turn is None:
            return x_dev, ref, disturbance
        x_m = self._turned_state(x_dev, turn)
        positions, velocities = ref.positions.copy(), ref.velocities.copy()
        positions[:, 0:2] = ref.positions[:, 0:2] @ turn
        velocities[:, 0:2] = ref.velocities[:, 0:2] @ turn
        d_m = None
        if disturbance is not None:
            d_m = np.array(disturbance, dtype=float)
            d_m[0:2] = d_m[0:2] @ turn
        look_at = ref.look_at
        if look_at is not None:
            look_at = np.array(look_at, dtype=float)
            look_at[:, 0:2] = ref.look_at[:, 0:2] @ turn  # type: ignore[index]
        return x_m, Reference(positions, velocities, ref.yaw, ref.floor_m, look_at), d_m

    def _turn(self) -> FloatArray | None:
        """World x-y to the model's x-y for row vectors (``v @ turn``); ``None`` when the axes are the same."""
        angle = self.model.yaw - self._axes_yaw
        if angle == 0.0:
            return None
        c, s = math.cos(angle), math.sin(angle)
        return np.array([[c, -s], [s, c]])

    @staticmethod
    def _turned_state(x_dev: FloatArray, turn: FloatArray | None) -> FloatArray:
        """A deviation state with its horizontal position and velocity turned by ``turn`` (``_turn``)."""
        if turn is None:
            return x_dev
        x_m = x_dev.copy()
        x_m[0:2] = x_dev[0:2] @ turn
        x_m[3:5] = x_dev[3:5] @ turn
        return x_m

    def _to_world_axes(self, predicted: FloatArray) -> FloatArray:
        """Predicted states (P, n) from the model's axes back to the world's (in place)."""
        turn = self._turn()
        if turn is not None:  # a rotation's inverse is its transpose
            predicted[:, 0:2] = predicted[:, 0:2] @ turn.T
            predicted[:, 3:5] = predicted[:, 3:5] @ turn.T
        return predicted

    # -- per step ---------------------------------------------------------------------------------------
    def _vectors(
        self, x_dev: FloatArray, ref: Reference, disturbance: FloatArray | None = None
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """q, l, u for deviation state ``x_dev`` and ``ref`` (already relative to the model's heading), and an
        estimated acceleration disturbance (offset-free: predicted with, and the thrust target shifted to cancel
        it, also after the control horizon)."""
        r = np.empty((self.P, NOUT))
        r[:, 0:3] = ref.positions
        r[:, 3:6] = ref.velocities
        r[:, 6] = ref.yaw
        q = np.empty(self.n_z)
        q[: self.n_u] = self._m.q_gain_x @ x_dev - self._m.q_gain_r @ r.ravel()
        q[self.n_u :] = self._slack_linear
        free = self._m.phi @ x_dev  # the unforced prediction (12 P,)
        if disturbance is not None:
            u_ss = self.steady_input(disturbance)
            q[: self.n_u] += self._m.q_gain_d @ disturbance + self._m.q_gain_tail @ u_ss
            q[: self.n_u] -= 2.0 * self._cost_scale * self._r_in * np.tile(u_ss, self.M)  # (u - u_ss)' R (u - u_ss)
            free = free + self._m.gamma_d @ disturbance + self._m.gamma_tail @ u_ss
        lower, upper = self._l, self._u
        for b in self._m.bounds:
            limit = b.reference_limit(ref) if isinstance(b.limit, str) else b.limit * b.scale
            (upper if b.upper else lower)[b.qp] = limit - b.of(free)
        return q, lower, upper

    def _step_vectors(
        self, x_dev: FloatArray, ref: Reference, disturbance: FloatArray | None
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """What ``_vectors`` gives, with q in OSQP's scaled variables, from the precomputed affine maps: two
        matrix-vector products and a few slice copies (the same numbers to rounding; tests compare the two)."""
        n, nr = self.n, NOUT * self.P
        v = self._q_in
        v[:n] = x_dev
        r = v[n : n + nr].reshape(self.P, NOUT)
        r[:, 0:3] = ref.positions
        r[:, 3:6] = ref.velocities
        r[:, 6] = ref.yaw
        b = self._bound_in
        b[:n] = x_dev
        if disturbance is None:
            v[n + nr :] = b[n:] = 0.0
        else:
            v[n + nr :] = b[n:] = disturbance
        y = self._m.bound_map @ b + self._m.bound_offset
        q, lo, up = self._q_s, self._lo, self._up
        np.matmul(self._q_map, v, out=q[: self.n_u])
        for target, rows, moving in self._constant_moves:
            target[rows] = y[moving]
        bounds = self._m.bounds
        for clip, bound, target, rows, moving, j in self._reference_moves:  # a reference's limit may be inf
            clip(bounds[j].reference_limit(ref) + y[moving], bound, out=target[rows])
        return q, lo, up

    def steady_input(self, disturbance: FloatArray) -> FloatArray:
        """The wrench deviation that holds the quad against a constant acceleration disturbance: the extra
        collective thrust m (-d_z); a horizontal push is held by a tilt, a state, with no steady torque."""
        return np.asarray(self._steady @ np.asarray(disturbance, dtype=float), dtype=float)

    def _prepare(
        self, x: FloatArray, reference: Reference, disturbance: FloatArray | None = None
    ) -> tuple[FloatArray, Reference, FloatArray | None]:
        """Relinearize if needed; the deviation state, a reference with headings next to the current one, and
        the disturbance, in the condensed matrices' axes."""
        yaw = float(x[YAW])
        if abs(wrap_angle(yaw - self.model.yaw)) > math.radians(self.config.relinearize_deg):
            self._relinearize(yaw)
        x_dev = self.model.deviation(x)
        # each reference heading on the branch nearest the current heading (a horizon never turns by pi),
        # then relative to the model's heading
        ref_yaw = add_wrapped(x_dev[YAW], np.asarray(reference.yaw, dtype=float) - yaw)
        positions = within_reach(reference.positions, x[POS], self.config.max_position_error_m)
        look_at = reference.look_at if self._sees else None  # where the car is: never pulled towards the quad
        view = self.config.view
        if look_at is not None and view is not None and view.outside(x, yaw, look_at[0]) > view.release_m:
            look_at = None  # the car is out of the picture now: chase it (bringing it back in needs no view held)
        ref = Reference(positions, reference.velocities, ref_yaw, np.asarray(reference.floor_m, float), look_at)
        return self._to_model_axes(x_dev, ref, disturbance)

    def solve(self, x: FloatArray, reference: Reference, disturbance: FloatArray | None = None) -> MPCResult:
        """One receding-horizon step from state ``x`` (``state_dim``,), with an estimated acceleration
        disturbance (3,) for offset-free tracking (``None``: none modelled)."""
        t0 = _clock()
        self.solves += 1
        x = np.asarray(x, dtype=float)
        if disturbance is not None and not _finite(disturbance):
            disturbance = None
        look_at = reference.look_at if self._sees else None
        if look_at is not None and np.shape(look_at) != (self.P, 3):
            raise ValueError(f"the reference's look_at has shape {np.shape(look_at)}, not ({self.P}, 3)")
        if not (_finite(x) and _reference_finite(reference) and (look_at is None or _finite(look_at))):
            return self._fallback(x, "non-finite input", 0, t0)
        x_dev, ref, disturbance = self._prepare(x, reference, disturbance)
        q, lower, upper = self._step_vectors(x_dev, ref, disturbance)
        solver = self._solver
        solver.update_vectors(q, lower, upper)
        if self._z_prev is not None and self.config.osqp.shift_warm_start:
            x_warm = self._shifted(self._z_prev, self._x_shift) * self._inv_d
            y_warm = None
            if self.config.osqp.shift_duals and self._y_prev is not None:
                y_warm = self._shifted(self._y_prev, self._y_shift)
            solver.warm_start(x_warm, y_warm)
        elif self._z_prev is None:
            # Cold start: begin from hover with the slack rows' duals at their penalty (every soft constraint
            # inactive). ADMM otherwise needs hundreds of iterations to grow a dual of the penalty's size.
            solver.warm_start(np.zeros(self.n_z), self._y_cold)
        res = solver.solve()
        if res.status_val == INTERRUPTED:
            # OSQP catches Ctrl-C inside its iterations and returns; hand it back to the caller as Python's
            raise KeyboardInterrupt
        if not res.solved or not _finite(res.x):
            return self._fallback(x, res.status, res.iterations, t0)
        z = res.x * self._d
        self._z_prev = z
        if self.config.osqp.shift_duals:
            self._y_prev = np.array(res.y, dtype=float)
        self._plan = z[: self.n_u].copy()
        return self._result(x_dev, self._plan, res.status, True, res.iterations, t0, None, disturbance)

    def reset(self) -> None:
        """Forget the previous plan and warm start: the next solve starts cold (the quad stood on its gear)."""
        self._z_prev = self._y_prev = self._plan = None

    def idle(self, x: FloatArray) -> MPCResult:
        """The rotors at their least thrust (a quad standing on its gear), without a solve; the next solve
        starts cold. The predicted states are ``x`` held."""
        self.reset()
        thrusts = self.airframe.thrust_min_n.copy()
        x = np.asarray(x, dtype=float)
        predicted = np.tile(np.where(np.isfinite(x), x, 0.0), (self.P, 1))
        return MPCResult(self.allocator.thrusts_to_wrench(thrusts), thrusts, predicted, "idle", True, 0, 0.0, None)

    def _fallback(self, x: FloatArray, status: str, iters: int, t0: float) -> MPCResult:
        """Not solved: the next input of the previous plan if there is one, else hover."""
        self.not_solved += 1
        self._z_prev = self._y_prev = None
        if self._plan is not None:
            plan = np.r_[self._plan[INPUT_DIM:], np.zeros(INPUT_DIM)]
            self._plan = plan if np.any(plan) else None
            kind = "plan"
        else:
            plan = np.zeros(self.n_u)
            kind = "hover"
        x_dev = np.zeros(self.n)
        if _finite(x):
            x_dev = self._turned_state(self.model.deviation(x), self._turn())
        return self._result(x_dev, plan, status, False, iters, t0, kind, None)

    def _result(
        self,
        x_dev: FloatArray,
        plan: FloatArray,
        status: str,
        solved: bool,
        iters: int,
        t0: float,
        fb: str | None,
        disturbance: FloatArray | None,
    ) -> MPCResult:
        wrench = self.allocator.hover_wrench + plan[:INPUT_DIM]
        thrusts = np.clip(
            self.allocator.wrench_to_thrusts(wrench), self.airframe.thrust_min_n, self.airframe.thrust_max_n
        )
        v = self._path_in
        n, n_u = self.n, self.n_u
        v[:n] = x_dev
        v[n : n + n_u] = plan
        v[n + n_u :] = 0.0 if disturbance is None else disturbance
        predicted = self._to_world_axes((self._m.path @ v).reshape(self.P, self.n))
        predicted[:, YAW] += self.model.yaw
        return MPCResult(wrench, thrusts, predicted, status, solved, iters, _clock() - t0, fb)

    # -- reference solutions ----------------------------------------------------------------------------
    def unconstrained(self, x: FloatArray, reference: Reference) -> FloatArray:
        """The closed-form minimizer U (4M,) of the same cost without any constraint (H U = -q)."""
        x_dev, ref, _ = self._prepare(np.asarray(x, dtype=float), reference)
        q, _, _ = self._vectors(x_dev, ref)
        h = self._m.hessian[: self.n_u, : self.n_u]
        return np.asarray(np.linalg.solve(h, -q[: self.n_u]), dtype=float)


def within_reach(positions: FloatArray, position: FloatArray, reach: float | None) -> FloatArray:
    """A reference's positions (P, 3) moved towards the quad at ``position``, all steps alike, so that its first
    is at most ``reach`` from it (``MPCConfig.max_position_error_m``; ``None``: as given)."""
    if reach is None:
        return positions
    error = positions[0] - position
    distance = math.sqrt(float(error @ error))
    return positions - (1.0 - reach / distance) * error if distance > reach else positions


def _finite(a: FloatArray) -> bool:
    """No NaN or infinity in ``a`` (its sum is finite: one reduction, where ``all(isfinite)`` takes two; a sum
    of numbers near 1e308 overflows and counts as not finite, which no state or plan comes near)."""
    return math.isfinite(float((a if isinstance(a, np.ndarray) else np.asarray(a, dtype=float)).sum()))


def _reference_finite(ref: Reference) -> bool:
    return _finite(ref.positions) and _finite(ref.velocities) and _finite(ref.yaw)
