"""``NMPCController``: a nonlinear MPC on the quadrotor's full rigid-body dynamics, solved by real-time iteration.

The linear MPC (``control.mpc``) predicts with the hover linearization, which is far from a flight at 40 deg of
tilt: there the collective no longer acts along world z alone and the tilt no longer maps linearly to the
horizontal acceleration (over the 0.6 s horizon the hover model is 35 cm off at 30 deg and 85 cm at 45 deg,
tests/test_nmpc.py). This controller predicts with the nonlinear model instead and, as real-time iteration
(RTI, Diehl, Bock and Schloeder 2005) does, takes one Gauss-Newton SQP step per control period: the dynamics
linearized along the previous solution shifted by one period, one QP, solved warm started from the previous
primal (zero: the linearization is the previous solution) and duals.

Model (the state is the ``FlightState``'s ``x``: position, velocity, ZYX Euler angles, body rates; with a rotor
lag the four delivered rotor thrusts follow as states, read from ``FlightState.delivered``), with the rotor
thrusts T (4,) as the inputs:

    p' = v
    v' = (sum T / m) R(roll, pitch, yaw) e_z - g e_z + d                       (d: a constant disturbance)
    [roll pitch yaw]' = E(roll, pitch)^-1 w                                     (the ZYX Euler rates)
    w' = J^-1 (tau(T) - w x J w),  [sum T, tau] = Alloc T                       (the airframe's allocation)
    T_delivered' = (T - T_delivered) / tau_r                                    (only with a rotor lag)

discretized by ``substeps`` classical Runge-Kutta steps per shooting interval, with the exact Jacobians of that
map propagated through the stages from the model's analytic ones (``RigidBodyModel``; tests/test_nmpc.py checks
them against finite differences and the model against MuJoCo's rollouts).

The QP (multiple shooting, sparse; the variables are deviations from the linearization trajectory x_bar, u_bar
at the N = P / ``node_periods`` nodes, every ``node_periods`` control periods over the LMPC's horizon of P):

    z = [ du(0) ... du(N-1) | dx(1) ... dx(N) | slacks s(family, j), j = 1..N ]
    dynamics  dx(j+1) = A_j dx(j) + B_j du(j) + (f(x_bar_j, u_bar_j) - x_bar_(j+1))   dx(0) = x - x_bar_0
    rotors    T_min <= u_bar_j + du(j) <= T_max                                     hard
    soft      the LMPC's families (``control.mpc.SOFT_FAMILIES``: tilt as an octagon on roll and pitch, the
              reference's floor, the ceiling, the optional speed box) on the predicted states, the same slacks
              and penalties
    cost      the LMPC's weights (``MPCConfig``) on position, velocity and heading errors at the nodes and on
              the wrench Alloc T (Fz, torques) against the wrench the reference's motion needs (its collective
              m |a_ref + g e_z - d|, no torque; ``thrust_feedforward`` off: m |g e_z - d|, the LMPC's hover
              wrench plus its steady input), normalized as the LMPC's, each node standing for its intervals

Every input of the horizon is free (``mpc.control_horizon`` is the linear MPC's, whose inputs after it are held
at hover: in a sustained turn hover is no input to hold). The cost Hessian is constant; the dynamics' entries of
the constraint matrix (their structural nonzeros), q, l and u change per step. The variables are scaled to a unit
Hessian diagonal where the cost weighs them (as the LMPC's), OSQP's solution is polished (an exact active set:
without it the 1e-3 tolerance left the torques chattering on the paper's straight runs) and its retry at the
iteration limit is the LMPC's. ``mpc.solver`` chooses the QP solver (``control.qp``).

With offset-free tracking (the autopilot passes a disturbance) d is this model's own estimate by default: the
autopilot's is made with the hover model, whose error in a 40 deg bank is most of it (with it the quad flew
12 cm above the car in the 0.9 g turn, 2.7 cm with its own). A QP not solved (or a non-finite state) falls back
as the LMPC's does: the next input of the previous plan, else hover; the next step relinearizes along that plan
shifted.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import Annotated, Literal

import numpy as np

from quadtrack.contracts import (
    POS,
    VEL,
    Airframe,
    Command,
    ControllerReport,
    FlightState,
    FloatArray,
    Reference,
)
from quadtrack.control.disturbance import OBSERVER_TIME_CONSTANT_S
from quadtrack.control.mpc import SOFT_FAMILIES, MPCConfig, within_reach
from quadtrack.control.qp import INFINITY, INTERRUPTED, OSQPSettings, QPSolver, make_solver
from quadtrack.settings import Setting

_clock = time.thread_time  # the thread's CPU time, as the LMPC reports it

STATE_DIM = 12
LAGGED_STATE_DIM = 16
ROTORS = 4
YAW = 8
OUTPUTS = np.r_[POS.start : POS.stop, VEL.start : VEL.stop, YAW]  # tracked components of the state
_UNWEIGHTED_SCALE = 0.65  # the scale of roll, pitch, rates and the lag states in the QP's variables
_D_LIMIT = 8.0  # m/s^2: the own disturbance estimate's bound per axis (the autopilot observer's)
DisturbanceSource = Literal["own", "autopilot"]


@dataclass(frozen=True)
class NMPCParams:
    """The nonlinear MPC's own settings (``controller.params``: the plugin's section is derived from these
    declarations, ``quadtrack.builtins``); horizon, period, weights and limits are the ``mpc`` section's."""

    node_periods: Annotated[
        int,
        Setting(
            "steps",
            "control periods per shooting interval of the prediction (it must divide mpc.horizon)",
            ge=1,
            le=10,
        ),
    ] = 2
    substeps: Annotated[
        int, Setting("", "Runge-Kutta (RK4) steps per shooting interval in the prediction model", ge=1, le=8)
    ] = 1
    thrust_feedforward: Annotated[
        bool,
        Setting("", "weigh the collective against what the reference's acceleration needs (else against hover)"),
    ] = True
    eps: Annotated[float, Setting("", "OSQP's absolute and relative tolerances", gt=0.0, le=0.1)] = 1e-3
    polish: Annotated[
        bool, Setting("", "OSQP's solution polishing (an extra factorization for an exact active set)")
    ] = True
    disturbance: Annotated[
        DisturbanceSource,
        Setting(
            "",
            "with offset-free tracking (the autopilot passes a disturbance): `own` estimates it from this model's "
            "own one-step prediction errors, `autopilot` takes the autopilot's (made with the hover model)",
        ),
    ] = "own"
    observer_time_constant_s: Annotated[
        float, Setting("s", "time constant of the `own` disturbance estimate", gt=0.0, le=10.0)
    ] = OBSERVER_TIME_CONSTANT_S

    def __post_init__(self) -> None:
        if self.disturbance not in ("own", "autopilot"):
            raise ValueError(f"disturbance must be own or autopilot, got {self.disturbance!r}")


# == the model =================================================================================================
class RigidBodyModel:
    """The quadrotor's rigid-body dynamics with rotor thrusts as inputs, and its discretization with Jacobians.

    States (N, n) and inputs (N, 4) are batches: one row per stage of a horizon."""

    def __init__(self, airframe: Airframe, dt: float, substeps: int = 1) -> None:
        self.mass = float(airframe.mass_kg)
        self.gravity = float(airframe.gravity_mps2)
        self.inertia = np.asarray(airframe.inertia_kgm2, dtype=float)
        self.torque_map = np.asarray(airframe.allocation, dtype=float)[1:4]  # (3, 4): tau = torque_map T
        self.rotor_tau = float(airframe.rotor_time_constant_s)
        self.lagged = self.rotor_tau > 0.0
        self.n = LAGGED_STATE_DIM if self.lagged else STATE_DIM
        self.dt = float(dt)
        self.substeps = int(substeps)
        jx, jy, jz = self.inertia
        self._gyro = np.array([(jz - jy) / jx, (jx - jz) / jy, (jy - jx) / jz])
        self._torque_per_inertia = self.torque_map / self.inertia[:, None]  # (3, 4)
        self._diag = np.arange(self.n)

    def derivatives(
        self, x: FloatArray, u: FloatArray, d: FloatArray, jacobians: bool = True
    ) -> tuple[FloatArray, FloatArray | None, FloatArray | None]:
        """x' = f(x, u) (N, n) and, with ``jacobians``, df/dx (N, n, n) and df/du (N, n, 4)."""
        n_b, n = x.shape[0], self.n
        phi, th, psi = x[:, 6], x[:, 7], x[:, 8]
        p, q, r = x[:, 9], x[:, 10], x[:, 11]
        thrusts = x[:, 12:16] if self.lagged else u
        force = thrusts.sum(axis=1)
        cf, sf, ct, st, cp, sp_ = np.cos(phi), np.sin(phi), np.cos(th), np.sin(th), np.cos(psi), np.sin(psi)
        ct = np.where(np.abs(ct) < 1e-6, np.copysign(1e-6, ct), ct)  # pitch at +-90 deg: no Euler rates
        r3 = np.empty((n_b, 3))  # R e_z
        r3[:, 0] = cp * st * cf + sp_ * sf
        r3[:, 1] = sp_ * st * cf - cp * sf
        r3[:, 2] = ct * cf
        k = force / self.mass
        f = np.empty((n_b, n))
        f[:, 0:3] = x[:, 3:6]
        f[:, 3:6] = k[:, None] * r3 + d
        f[:, 5] -= self.gravity
        tt = st / ct
        a_ = q * sf + r * cf
        b_ = q * cf - r * sf
        f[:, 6] = p + a_ * tt
        f[:, 7] = b_
        f[:, 8] = a_ / ct
        tau = thrusts @ self._torque_per_inertia.T  # (N, 3): tau / J
        gy = self._gyro
        f[:, 9] = tau[:, 0] - gy[0] * q * r
        f[:, 10] = tau[:, 1] - gy[1] * p * r
        f[:, 11] = tau[:, 2] - gy[2] * p * q
        if self.lagged:
            f[:, 12:16] = (u - thrusts) / self.rotor_tau
        if not jacobians:
            return f, None, None
        fx = np.zeros((n_b, n, n))
        fu = np.zeros((n_b, n, ROTORS))
        idx = np.arange(3)
        fx[:, idx, 3 + idx] = 1.0
        kk = force / self.mass
        fx[:, 3, 6] = kk * (-cp * st * sf + sp_ * cf)  # d(k R e_z) / d roll, pitch, yaw
        fx[:, 4, 6] = kk * (-sp_ * st * sf - cp * cf)
        fx[:, 5, 6] = kk * (-ct * sf)
        fx[:, 3, 7] = kk * (cp * ct * cf)
        fx[:, 4, 7] = kk * (sp_ * ct * cf)
        fx[:, 5, 7] = kk * (-st * cf)
        fx[:, 3, 8] = kk * (-sp_ * st * cf + cp * sf)
        fx[:, 4, 8] = kk * (cp * st * cf + sp_ * sf)
        sec2 = 1.0 / (ct * ct)
        fx[:, 6, 6] = b_ * tt
        fx[:, 6, 7] = a_ * sec2
        fx[:, 6, 9] = 1.0
        fx[:, 6, 10] = sf * tt
        fx[:, 6, 11] = cf * tt
        fx[:, 7, 6] = -a_
        fx[:, 7, 10] = cf
        fx[:, 7, 11] = -sf
        fx[:, 8, 6] = b_ / ct
        fx[:, 8, 7] = a_ * st * sec2
        fx[:, 8, 10] = sf / ct
        fx[:, 8, 11] = cf / ct
        fx[:, 9, 10] = -gy[0] * r
        fx[:, 9, 11] = -gy[0] * q
        fx[:, 10, 9] = -gy[1] * r
        fx[:, 10, 11] = -gy[1] * p
        fx[:, 11, 9] = -gy[2] * q
        fx[:, 11, 10] = -gy[2] * p
        thrust_jac = fx[:, :, 12:16] if self.lagged else fu
        thrust_jac[:, 3:6, :] = (r3 / self.mass)[:, :, None]
        thrust_jac[:, 9:12, :] = self._torque_per_inertia
        if self.lagged:
            lag = np.arange(12, 16)
            fx[:, lag, lag] = -1.0 / self.rotor_tau
            fu[:, lag, np.arange(ROTORS)] = 1.0 / self.rotor_tau
        return f, fx, fu

    def thrust_acceleration(self, x: FloatArray, u: FloatArray) -> FloatArray:
        """(sum T / m) R e_z (N, 3): the rotors' acceleration of the body, world frame (T: the delivered thrusts,
        the lag states, or the inputs without a lag)."""
        phi, th, psi = x[:, 6], x[:, 7], x[:, 8]
        thrusts = x[:, 12:16] if self.lagged else u
        k = thrusts.sum(axis=1) / self.mass
        cf, sf, ct, st, cp, sp_ = np.cos(phi), np.sin(phi), np.cos(th), np.sin(th), np.cos(psi), np.sin(psi)
        return np.stack([k * (cp * st * cf + sp_ * sf), k * (sp_ * st * cf - cp * sf), k * ct * cf], axis=1)

    def step(
        self, x: FloatArray, u: FloatArray, d: FloatArray, jacobians: bool = True
    ) -> tuple[FloatArray, FloatArray | None, FloatArray | None]:
        """x(k+1) (N, n) over one interval with u held (``substeps`` classical RK4 steps), and the exact
        Jacobians of that map, A (N, n, n) and B (N, n, 4), propagated through the four stages (the stages'
        derivatives are evaluated in one batch after the step: their states do not depend on them)."""
        h = self.dt / self.substeps
        x = np.asarray(x, dtype=float)
        n_b = x.shape[0]
        a_total: FloatArray | None = None
        b_total: FloatArray | None = None
        u4 = np.concatenate([u, u, u, u]) if jacobians else u
        d = np.asarray(d, dtype=float)
        for _ in range(self.substeps):
            k1 = self.derivatives(x, u, d, False)[0]
            x2 = x + 0.5 * h * k1
            k2 = self.derivatives(x2, u, d, False)[0]
            x3 = x + 0.5 * h * k2
            k3 = self.derivatives(x3, u, d, False)[0]
            x4 = x + h * k3
            k4 = self.derivatives(x4, u, d, False)[0]
            if jacobians:
                _, fx, fu = self.derivatives(np.concatenate([x, x2, x3, x4]), u4, d)
                assert fx is not None and fu is not None
                f1x, f2x, f3x, f4x = (fx[i * n_b : (i + 1) * n_b] for i in range(4))
                f1u, f2u, f3u, f4u = (fu[i * n_b : (i + 1) * n_b] for i in range(4))
                # each stage's derivative with respect to the step's start state and its input
                d2x, d2u = f2x + 0.5 * h * (f2x @ f1x), 0.5 * h * (f2x @ f1u) + f2u
                d3x, d3u = f3x + 0.5 * h * (f3x @ d2x), 0.5 * h * (f3x @ d2u) + f3u
                d4x, d4u = f4x + h * (f4x @ d3x), h * (f4x @ d3u) + f4u
                sx = (h / 6.0) * (f1x + 2.0 * d2x + 2.0 * d3x + d4x)
                sx[:, self._diag, self._diag] += 1.0
                su = (h / 6.0) * (f1u + 2.0 * d2u + 2.0 * d3u + d4u)
                if a_total is None or b_total is None:
                    a_total, b_total = sx, su
                else:
                    a_total, b_total = sx @ a_total, sx @ b_total + su
            x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return x, a_total, b_total

    def simulate(self, x0: FloatArray, inputs: FloatArray, d: FloatArray) -> FloatArray:
        """The states (K + 1, n) from ``x0`` under inputs (K, 4), each held for a period."""
        out = np.empty((inputs.shape[0] + 1, self.n))
        out[0] = x0
        for k in range(inputs.shape[0]):
            out[k + 1] = self.step(out[k : k + 1], inputs[k : k + 1], d, jacobians=False)[0][0]
        return out


# == the controller ============================================================================================
@dataclass(frozen=True, eq=False)
class _Rows:
    """One bounded side of a soft family in the QP: its rows of A, l and u, the weights on the states at each
    row's step (``weights`` (rows, n)), its step k - 1 per row, its slack column per row, its limit (a constant,
    or a ``Reference`` field) and the limit's factor per row (1, or a combination's norm)."""

    upper: bool
    rows: slice
    weights: FloatArray
    steps: np.ndarray
    slack_cols: np.ndarray
    limit: float | str
    scale: FloatArray


class NMPCController:
    """The real-time-iteration nonlinear MPC behind the ``Controller`` Protocol: rotor thrusts out."""

    Params = NMPCParams

    def __init__(self, airframe: Airframe, config: MPCConfig, dt: float, params: NMPCParams | None = None) -> None:
        self.params = params if params is not None else NMPCParams()
        self.airframe = airframe
        self.config = config
        self.dt = float(dt)
        self.P = config.horizon
        self.stride = self.params.node_periods
        if self.P % self.stride:
            raise ValueError(f"controller.params.node_periods ({self.stride}) must divide mpc.horizon ({self.P})")
        self.N = self.P // self.stride  # shooting intervals over the horizon
        self.h = self.stride * self.dt
        self.model = RigidBodyModel(airframe, self.h, self.params.substeps)
        self.n = self.model.n
        self._ref_idx = self.stride * np.arange(1, self.N + 1) - 1  # the horizon instants at the nodes 1..N
        j = np.arange(self.N + 1)
        self._shift_i = (1 + j * self.stride) // self.stride  # a node one period later: between these nodes ...
        self._shift_w = ((1 + j * self.stride) % self.stride) / self.stride  # ... at this fraction
        # the reference's acceleration inside each interval j: its velocities' difference about the instant
        # (stride j + 1) dt, central (one-sided at the horizon's ends)
        mid = self.stride * np.arange(self.N)
        self._acc_lo, self._acc_hi = np.maximum(mid - 1, 0), np.minimum(mid + 1, self.P - 1)
        self._acc_gain = 1.0 / ((self._acc_hi - self._acc_lo) * self.dt)
        k = np.arange(1, self.P + 1)
        self._plan_i, self._plan_w = k // self.stride, (k % self.stride) / self.stride  # the P instants
        self._horizon_times = np.arange(1, self.P + 1, dtype=float) * dt
        self._horizon_times.flags.writeable = False
        self.alloc = np.asarray(airframe.allocation, dtype=float)
        self.t_min = np.asarray(airframe.thrust_min_n, dtype=float)
        self.t_max = np.asarray(airframe.thrust_max_n, dtype=float)
        self.hover_thrusts = np.linalg.solve(self.alloc, airframe.hover_wrench)
        self.solves = 0
        self.not_solved = 0
        self._cost_scale = 1.0 / (self.P * max(config.position_weight)) if config.normalize_cost else 1.0
        self._layout()
        self.reset()

    @property
    def horizon_times(self) -> FloatArray:
        return self._horizon_times

    # -- the QP's layout (once) -----------------------------------------------------------------------------
    def _layout(self) -> None:
        import scipy.sparse as sp  # here, not at the top: the params above are a scenario's, which check reads

        P, n, cfg = self.N, self.n, self.config  # here P counts the shooting nodes 1..N
        self.n_u = ROTORS * P
        self.n_x = n * P
        families = [  # not the families that state their own rows (the LMPC's view of the car): not modelled here
            (i, f, sides)
            for i, f in enumerate(SOFT_FAMILIES)
            if f.rows is None and (sides := f.limits(cfg)) is not None
        ]
        self.n_s = len(families) * P
        self.n_z = self.n_u + self.n_x + self.n_s
        ux0, xx0, sx0 = 0, self.n_u, self.n_u + self.n_x
        rows: list[np.ndarray] = []
        cols: list[np.ndarray] = []
        vals: list[np.ndarray] = []
        # dynamics: rows n k .. n (k+1) for x(k+1); B_k at u(k), A_k at x(k) (k >= 1), -I at x(k+1). Only the
        # structural nonzeros of A_k and B_k are entries (those of the model's step at generic states: position
        # drives nothing, the rates do not see the attitude, ...)
        rng = np.random.default_rng(0)
        generic_x = 0.5 * rng.standard_normal((3, n))
        generic_u = self.hover_thrusts + rng.standard_normal((3, ROTORS))
        _, a_gen, b_gen = self.model.step(generic_x, generic_u, np.zeros(3))
        assert a_gen is not None and b_gen is not None
        a_mask = (a_gen != 0.0).any(axis=0) | np.eye(n, dtype=bool)
        b_mask = (b_gen != 0.0).any(axis=0)
        self._a_nz, self._b_nz = np.nonzero(a_mask), np.nonzero(b_mask)
        br, bc = self._b_nz
        ar, ac = self._a_nz
        steps_b, steps_a = np.arange(P)[:, None], np.arange(1, P)[:, None]
        b_rows, b_cols = steps_b * n + br, ux0 + steps_b * ROTORS + bc
        a_rows, a_cols = steps_a * n + ar, xx0 + (steps_a - 1) * n + ac
        self._n_b = b_rows.size
        self._n_var = b_rows.size + a_rows.size  # the entries that change per step, first in our data order
        rows += [b_rows.ravel(), a_rows.ravel()]
        cols += [b_cols.ravel(), a_cols.ravel()]
        vals += [np.zeros(b_rows.size), np.zeros(a_rows.size)]
        rows.append(np.arange(P * n))
        cols.append(xx0 + np.arange(P * n))
        vals.append(-np.ones(P * n))
        row = P * n
        self._rotor_rows = slice(row, row + self.n_u)
        rows.append(row + np.arange(self.n_u))
        cols.append(ux0 + np.arange(self.n_u))
        vals.append(np.ones(self.n_u))
        row += self.n_u
        # row metadata for shifting duals: a kind id and a step per row
        kinds = [np.repeat(np.arange(n), 1)[None, :].repeat(P, 0).ravel(), 1000 + np.tile(np.arange(ROTORS), P)]
        steps = [np.repeat(np.arange(P), n), np.repeat(np.arange(P), ROTORS)]
        self._bounds: list[_Rows] = []
        penalties = []
        kind_id = 2000
        for slot, (i, family, sides) in enumerate(families):
            if i >= len(cfg.slack_penalty):
                raise ValueError(f"MPCConfig.slack_penalty has no entry for the soft family {family.name!r}")
            penalties.append(float(cfg.slack_penalty[i]))
            weights = [np.eye(len(family.states))[j] for j in range(len(family.states))]
            weights += [np.asarray(c, dtype=float) for c in family.combinations]
            for upper, limit in sides:
                w_rows, w_steps, w_scale = [], [], []
                for w in weights:
                    full = np.zeros(n)
                    full[list(family.states)] = w
                    w_rows.append(np.tile(full, (P, 1)))
                    w_steps.append(np.arange(P))
                    w_scale.append(np.full(P, float(np.linalg.norm(w))))
                    kinds.append(np.full(P, kind_id))
                    steps.append(np.arange(P))
                    kind_id += 1
                weight_rows = np.vstack(w_rows)
                step_rows = np.concatenate(w_steps)
                size = step_rows.size
                slack_cols = sx0 + slot * P + step_rows
                b = _Rows(
                    upper, slice(row, row + size), weight_rows, step_rows, slack_cols, limit, np.concatenate(w_scale)
                )
                self._bounds.append(b)
                for j in range(size):
                    nz = np.flatnonzero(weight_rows[j])
                    rows.append(np.full(nz.size + 1, row + j))
                    cols.append(np.r_[xx0 + step_rows[j] * n + nz, slack_cols[j]])
                    vals.append(np.r_[weight_rows[j, nz], -1.0 if upper else 1.0])
                row += size
        self._slack_rows = slice(row, row + self.n_s)
        rows.append(row + np.arange(self.n_s))
        cols.append(sx0 + np.arange(self.n_s))
        vals.append(np.ones(self.n_s))
        kinds.append(3000 + np.repeat(np.arange(len(families)), P))
        steps.append(np.tile(np.arange(P), len(families)))
        row += self.n_s
        self.n_rows = row
        r_all, c_all, v_all = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
        ids = np.arange(1, r_all.size + 1, dtype=float)
        pattern = sp.csc_matrix((ids, (r_all, c_all)), shape=(self.n_rows, self.n_z))
        if pattern.nnz != r_all.size:
            raise AssertionError("the NMPC's constraint pattern has duplicate entries")
        self._a_perm = (pattern.data - 1).astype(np.int64)  # CSC position -> our data order
        self._a_indices, self._a_indptr = pattern.indices.copy(), pattern.indptr.copy()
        self._a_data = v_all.astype(float)  # our data order; the first _n_var entries are B_k, A_k
        # duals shifted by one step: each row takes its kind's row at the next step (itself at the horizon's end)
        kind_all, step_all = np.concatenate(kinds), np.concatenate(steps)
        where = {(int(kd), int(st)): i for i, (kd, st) in enumerate(zip(kind_all, step_all, strict=True))}
        ahead = 1 if self.stride == 1 else 0  # a node one period later is the next node, or (strided) about the same
        self._y_shift = np.array(
            [
                where.get((int(kd), int(st) + ahead), i)
                for i, (kd, st) in enumerate(zip(kind_all, step_all, strict=True))
            ]
        )
        # the cost: constant Hessian (upper triangle)
        cs = self._cost_scale * self.stride  # a node stands for stride instants of the horizon
        r_w = np.diag(np.asarray(cfg.input_weight, dtype=float))
        self._h_u = 2.0 * cs * self.alloc.T @ r_w @ self.alloc  # (4, 4) per step on the thrusts
        self._r_alloc = 2.0 * cs * self.alloc.T @ r_w  # q_u = r_alloc (Alloc u_bar - w_ref)
        q_out = np.r_[cfg.position_weight, cfg.velocity_weight, cfg.yaw_weight]
        self._q_out = 2.0 * cs * q_out  # (7,)
        h = np.zeros((self.n_z, self.n_z))
        for k in range(P):
            h[k * ROTORS : (k + 1) * ROTORS, k * ROTORS : (k + 1) * ROTORS] = self._h_u
            idx = xx0 + k * n + OUTPUTS
            h[idx, idx] = self._q_out
        h[sx0:, sx0:] = 2.0 * cfg.slack_quadratic * self.stride * np.eye(self.n_s)
        # variables scaled to a unit Hessian diagonal where the cost weighs them (the LMPC's Jacobi scaling: ADMM
        # converges far faster on the equilibrated problem); the states the cost does not weigh (roll, pitch,
        # rates, the rotors' lag) by a fixed 0.65 (rad, rad/s, N: OSQP's p99 iterations on recorded paper and
        # aggressive steps were far lower with it than unscaled, over a broad range around it)
        diag = np.diag(h).copy()
        scale = np.ones(self.n_z)
        weighted = diag > 0.0
        scale[weighted] = 1.0 / np.sqrt(diag[weighted])
        states = np.zeros(self.n_z, dtype=bool)
        states[xx0:sx0] = True
        scale[states & ~weighted] = _UNWEIGHTED_SCALE
        self._d = scale
        self._p_csc = sp.csc_matrix(np.triu(h * np.outer(scale, scale)))
        self._slack_linear = np.repeat(np.asarray(penalties), P) * self.stride
        self._l = np.full(self.n_rows, -INFINITY)
        self._u = np.full(self.n_rows, INFINITY)
        self._l[self._slack_rows] = 0.0
        self._y_cold = np.zeros(self.n_rows)
        self._y_cold[self._slack_rows] = -self._slack_linear
        self._q = np.zeros(self.n_z)
        self._q[sx0:] = self._slack_linear
        self._solver: QPSolver | None = None
        csc_cols = np.repeat(np.arange(self.n_z), np.diff(self._a_indptr))
        self._a_scale = self._d[csc_cols]  # A D's entries, CSC order

    def _setup(self, a_data: FloatArray, q: FloatArray, lo: FloatArray, up: FloatArray) -> QPSolver:
        """The scenario's QP solver (``mpc.solver``, ``control.qp``) on this problem; OSQP with the ``mpc``
        section's settings at this controller's tolerance ``eps``."""
        import scipy.sparse as sp

        a = sp.csc_matrix(
            (a_data[self._a_perm] * self._a_scale, self._a_indices, self._a_indptr), shape=(self.n_rows, self.n_z)
        )
        cfg = self.config
        settings = getattr(cfg, cfg.solver, None)
        if isinstance(settings, OSQPSettings):
            settings = replace(settings, eps_abs=self.params.eps, eps_rel=self.params.eps, polishing=self.params.polish)
        return make_solver(cfg.solver, self._p_csc, q, a, lo, up, settings)

    # -- per step -------------------------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget the linearization trajectory and the warm start: the next step starts from hover."""
        self._xs: FloatArray | None = None  # (N + 1, n): the linearization trajectory x_bar_0..x_bar_N
        self._us: FloatArray | None = None  # (N, 4)
        self._slacks: FloatArray | None = None
        self._y: FloatArray | None = None
        self._planned = False  # whether _us is a solved plan (the fallback's "plan") or hover
        self._d_own = np.zeros(3)  # the own disturbance estimate (m/s^2, world frame)
        self._last: tuple[float, FloatArray, FloatArray] | None = None  # (t, state, thrusts sent) of the last step

    def _state(self, state: FlightState) -> FloatArray:
        x = np.asarray(state.x, dtype=float)
        if not self.model.lagged:
            return x.copy()
        delivered = np.linalg.solve(self.alloc, self.airframe.hover_wrench + np.asarray(state.delivered, float))
        return np.concatenate([x, delivered])

    def _cold_trajectory(self, x0: FloatArray, d: FloatArray) -> None:
        self._us = np.tile(self.hover_thrusts, (self.N, 1))
        self._xs = self.model.simulate(x0, self._us, d)
        self._slacks = np.zeros(self.n_s)
        self._y = None
        self._planned = False

    def control(
        self, state: FlightState, reference: Reference, disturbance: FloatArray | None = None
    ) -> tuple[Command, ControllerReport]:
        t0 = _clock()
        self.solves += 1
        x0 = self._state(state)
        if not (_finite(x0) and _finite(reference.positions) and _finite(reference.velocities)):
            self._last = None
            return self._fallback("non-finite input", 0, t0, x0)
        d = self._disturbance(state.t, x0, disturbance)
        if self._xs is None or self._us is None or not _finite(self._xs):
            self._cold_trajectory(x0, d)
        assert self._xs is not None and self._us is not None and self._slacks is not None
        xs, us = self._xs, self._us
        # keep the trajectory's heading on the current heading's branch (the dynamics do not see 2 pi)
        turns = round((float(xs[0, YAW]) - float(x0[YAW])) / (2.0 * math.pi))
        if turns:
            xs[:, YAW] -= 2.0 * math.pi * turns
        dx0 = x0 - xs[0]
        dx0[YAW] = _wrap(float(dx0[YAW]))
        f, a_k, b_k = self.model.step(xs[:-1], us, d)
        assert a_k is not None and b_k is not None
        gaps = f - xs[1:]  # (P, n)
        gaps[0] += a_k[0] @ dx0
        # A's changing entries (our order: B_0..B_(P-1), then A_1..A_(P-1))
        a_data = self._a_data
        a_data[: self._n_b] = b_k[:, self._b_nz[0], self._b_nz[1]].ravel()
        a_data[self._n_b : self._n_var] = a_k[1:, self._a_nz[0], self._a_nz[1]].ravel()
        lo, up, q = self._l, self._u, self._q
        dyn = slice(0, self.n_x)
        lo[dyn] = up[dyn] = -gaps.ravel()
        lo[self._rotor_rows] = (self.t_min - us).ravel()
        up[self._rotor_rows] = (self.t_max - us).ravel()
        x_pred = xs[1:]  # x_bar_1..x_bar_P
        for b in self._bounds:
            if isinstance(b.limit, str):
                limit = np.asarray(getattr(reference, b.limit), dtype=float)[self._ref_idx[b.steps]]
            else:
                limit = b.limit * b.scale
            level = np.einsum("rn,rn->r", b.weights, x_pred[b.steps])
            side = up if b.upper else lo
            side[b.rows] = np.clip(limit - level, -INFINITY, INFINITY)
        q[: self.n_u] = self._input_linear(reference, d, us).ravel()
        q[self.n_u : self.n_u + self.n_x] = self._state_linear(x0, reference, x_pred).ravel()
        q_scaled = q * self._d
        if self._solver is None:
            self._solver = self._setup(a_data, q_scaled, lo, up)
        else:
            self._solver.update_vectors(q_scaled, lo, up)
            self._solver.update_matrices(self._p_csc.data, a_data[self._a_perm] * self._a_scale)
        warm = np.zeros(self.n_z)
        warm[self.n_u + self.n_x :] = self._slacks / self._d[self.n_u + self.n_x :]
        y = self._y_cold if self._y is None else self._y[self._y_shift]
        self._solver.warm_start(warm, y)
        res = self._solver.solve()
        if res.status_val == INTERRUPTED:  # Ctrl-C caught inside the solver: hand it back as Python's
            raise KeyboardInterrupt
        iters = int(res.iterations)
        if not res.solved or res.x is None or not _finite(res.x):
            return self._fallback(str(res.status), iters, t0, x0)
        z = np.asarray(res.x, dtype=float) * self._d
        u_plan = us + z[: self.n_u].reshape(self.N, ROTORS)
        x_plan = np.vstack([x0, x_pred + z[self.n_u : self.n_u + self.n_x].reshape(self.N, self.n)])
        u_plan = np.clip(u_plan, self.t_min, self.t_max)
        command = u_plan[0].copy()
        self._last = (float(state.t), x0, command)
        self._shift(x_plan, u_plan, d, z[self.n_u + self.n_x :])
        self._y = np.asarray(res.y, dtype=float)
        self._planned = True
        report = ControllerReport(
            solved=True,
            iterations=iters,
            solve_time_s=_clock() - t0,
            status=str(res.status),
            planned_positions=self._at_instants(x_plan[:, 0:3]),
        )
        return Command.thrusts(command), report

    def _shift(self, xs: FloatArray, us: FloatArray, d: FloatArray, slacks: FloatArray | None) -> None:
        """The next step's linearization trajectory: ``xs`` (N + 1, n) and ``us`` (N, 4) one control period later
        (nodes between two of these interpolated linearly; past the last, a step along its derivative), and the
        slacks' warm start alike."""
        i, w = self._shift_i, self._shift_w
        inside = i < self.N
        new = np.empty_like(xs)
        ii = i[inside]
        new[inside] = (1.0 - w[inside, None]) * xs[ii] + w[inside, None] * xs[ii + 1]
        if not inside.all():
            rate = self.model.derivatives(xs[-1:], us[-1:], d, False)[0][0]
            ahead = (i[~inside] - self.N + w[~inside]) * self.h  # how far past the last node (s)
            new[~inside] = xs[-1] + ahead[:, None] * rate
        self._xs = new
        self._us = us[np.minimum(i[:-1], self.N - 1)]
        if slacks is not None:
            blocks = slacks.reshape(-1, self.N)
            self._slacks = blocks[:, np.minimum(i[1:], self.N) - 1].ravel()

    def _at_instants(self, nodes: FloatArray) -> FloatArray:
        """Values at the nodes 0..N (N + 1, m) at the horizon's P instants (linear between nodes)."""
        i, w = self._plan_i, self._plan_w
        upper = np.minimum(i + 1, self.N)
        return np.asarray((1.0 - w[:, None]) * nodes[i] + w[:, None] * nodes[upper])

    def _disturbance(self, t: float, x0: FloatArray, given: FloatArray | None) -> FloatArray:
        """The acceleration disturbance (3,) to predict with: none without offset-free tracking (``given`` is
        ``None``), the autopilot's, or this model's own estimate. The autopilot's is made with the hover model: in
        a 40 deg bank that model's error (the collective's vertical share, the tilt's horizontal one) is most of
        it, which this model does not make. The own estimate pulls by each new state's velocity against this
        model's prediction of it from the last state, the thrusts and the attitude, as the autopilot's observer does
        (``control.disturbance.DisturbanceObserver``, its time constant and limit)."""
        if given is None:
            return np.zeros(3)
        if self.params.disturbance == "autopilot":
            d = np.asarray(given, dtype=float)
            return d if _finite(d) else np.zeros(3)
        last = self._last
        if last is not None and abs(t - last[0] - self.dt) < 1e-6:
            # the velocity this model predicts now from the last state: its acceleration at both ends of the
            # period (the measured attitudes, the thrusts then and now), trapezoidal
            ends = self.model.thrust_acceleration(np.vstack([last[1], x0]), np.vstack([last[2], last[2]]))
            accel = 0.5 * (ends[0] + ends[1]) + self._d_own
            accel[2] -= self.model.gravity
            error = x0[VEL] - (last[1][VEL] + self.dt * accel)
            gain = self.dt / self.params.observer_time_constant_s
            self._d_own = np.clip(self._d_own + gain * error / self.dt, -_D_LIMIT, _D_LIMIT)
        return self._d_own

    def _input_linear(self, ref: Reference, d: FloatArray, us: FloatArray) -> FloatArray:
        """q over the inputs (N, 4): the wrench Alloc u against the wrench the reference's motion needs."""
        m, g = self.model.mass, self.model.gravity
        if self.params.thrust_feedforward:  # the reference's acceleration inside each interval
            accel = np.gradient(np.asarray(ref.velocities, dtype=float), self.dt, axis=0)[
                self._ref_idx - self.stride + 1
            ]
        else:
            accel = np.zeros((self.N, 3))
        need = accel - d
        need[:, 2] += g
        force = m * np.sqrt(np.einsum("kj,kj->k", need, need))
        force = np.clip(force, float(self.t_min.sum()), float(self.t_max.sum()))
        wrench = us @ self.alloc.T
        wrench[:, 0] -= force
        return np.asarray(wrench @ self._r_alloc.T)

    def _state_linear(self, x0: FloatArray, ref: Reference, x_pred: FloatArray) -> FloatArray:
        """q over the states (N, n): the tracked outputs of x_bar at the nodes against the reference."""
        positions = np.asarray(ref.positions, dtype=float)[self._ref_idx]
        positions = within_reach(positions, x0[POS], self.config.max_position_error_m)
        out = np.zeros((self.N, self.n))
        out[:, 0:3] = x_pred[:, 0:3] - positions
        out[:, 3:6] = x_pred[:, 3:6] - np.asarray(ref.velocities, dtype=float)[self._ref_idx]
        yaw_ref = np.asarray(ref.yaw, dtype=float)[self._ref_idx]
        out[:, YAW] = np.remainder(x_pred[:, YAW] - yaw_ref + math.pi, 2.0 * math.pi) - math.pi
        out[:, OUTPUTS] *= self._q_out
        return out

    def _fallback(self, status: str, iters: int, t0: float, x0: FloatArray) -> tuple[Command, ControllerReport]:
        """Not solved: the next input of the previous plan if there is one, else hover; the trajectory shifts."""
        self.not_solved += 1
        self._y = None
        self._last = None
        if self._planned and self._us is not None and self._xs is not None and _finite(self._us):
            thrusts = np.clip(self._us[0], self.t_min, self.t_max)
            kind = "plan"
            planned = self._at_instants(self._xs[:, 0:3])
            self._shift(self._xs, self._us, np.zeros(3), None)
        else:
            thrusts = self.hover_thrusts.copy()
            kind = "hover"
            self._xs = self._us = None
            held = x0[0:3] if _finite(x0[0:3]) else np.zeros(3)
            planned = np.tile(held, (self.P, 1))
        report = ControllerReport(
            solved=False,
            iterations=iters,
            solve_time_s=_clock() - t0,
            status=status,
            fallback=kind,
            planned_positions=planned,
        )
        return Command.thrusts(thrusts), report


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _finite(a: FloatArray) -> bool:
    return math.isfinite(float(np.asarray(a, dtype=float).sum()))


__all__ = ["NMPCController", "NMPCParams", "RigidBodyModel"]
