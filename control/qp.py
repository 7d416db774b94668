"""One interface to the sparse QP solvers a receding-horizon controller can use: OSQP, DAQP and ProxQP.

The problem, set up once with a fixed sparsity and then solved once per control step:

    minimize    1/2 x' P x + q' x
    subject to  l <= A x <= u

``P`` is given as its upper triangle (CSC), ``A`` as CSC; a bound beyond +-``INFINITY`` (1e30) is none. Use:

    solver = make_solver("osqp", p, q, a, lo, up, settings)   # settings: OSQPSettings, DAQPSettings,
    solver.update_vectors(q, lo, up)                         #   ProxQPSettings, or None for the defaults
    solver.update_matrices(px, ax)     # new values of P's and A's entries, in the CSC order of set-up
    solver.warm_start(x, y)            # a primal (and optionally dual) guess for the next solve
    res = solver.solve()               # QPResult: x, y, status, status_val, iterations, solved
    solver.set_budget(max_iter=..., time_limit_s=...)

``QPResult.status_val`` is in OSQP's vocabulary (``SOLVED`` 1, ``MAX_ITER_REACHED`` 7, ``INTERRUPTED`` 10, ...:
the constants below) for every backend, its ``status`` text the backend's own (``"daqp: iteration limit"``).
``y`` is the constraints' dual in OSQP's sign (positive at an active upper bound, negative at a lower one).

The backends (``SOLVERS``):
- ``osqp`` (the default): ADMM, sparse; warm started from x (and y); a solve stopped at its iteration limit
  carries on for ``OSQPSettings.retry_factor`` times as many more before it counts as not solved.
- ``daqp``: a dual active-set solver on the dense problem (``daqp.Model``, set up once). A row of A with one
  entry becomes a simple bound of its variable (cheaper in DAQP). It warm starts from its last working set;
  a dual ``y`` given to ``warm_start`` sets the working set instead (the constraints whose dual is nonzero).
- ``proxqp``: ProxQP's proximal augmented Lagrangian (proxsuite), dense with its primal-dual factorization by
  default: its sparse backend is faster per median solve on the MPC's problem but left some of the paper
  transient's QPs unsolved (``benchmarks/mpc_solve.py``); warm started from x and
  z (the last solve's z when no y is given).

Only ``osqp`` is a dependency; ``daqp`` and ``proxsuite`` are the ``solvers`` extra, imported when chosen
(``require``; ``SolverNotInstalled``, an ``ImportError``, names the extra). Each solver's package, osqp's too,
and scipy.sparse are imported when a solver is made, not with this module: the settings below are a scenario's
(``quadtrack check`` and ``schema`` read them and solve nothing). Nothing here reads a clock: a caller times its
solves itself.
"""

from __future__ import annotations

import importlib
import importlib.util
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from types import ModuleType
from typing import TYPE_CHECKING, Annotated, Any, Literal

import numpy as np

from quadtrack.geometry import FloatArray
from quadtrack.settings import Setting

if TYPE_CHECKING:
    import scipy.sparse as sp

INFINITY = 1e30  # OSQP_INFTY: a bound beyond it counts as none (DAQP's DAQP_INF alike)

# status_val: OSQP's codes, which every backend's statuses are mapped onto
SOLVED = 1
SOLVED_INACCURATE = 2
PRIMAL_INFEASIBLE = 3
DUAL_INFEASIBLE = 5
MAX_ITER_REACHED = 7
TIME_LIMIT_REACHED = 8
NON_CONVEX = 9
INTERRUPTED = 10  # Ctrl-C caught inside the solver (OSQP)
UNSOLVED = 11

SOLVERS = ("osqp", "daqp", "proxqp")
_PACKAGES = {"osqp": "osqp", "daqp": "daqp", "proxqp": "proxsuite"}
EXTRA_HINT = 'pip install "quadtrack[solvers]"'

if TYPE_CHECKING:
    SolverName = Literal["osqp", "daqp", "proxqp"]
else:

    class SolverName(str):
        """A solver's name, one of ``SOLVERS``. For a type checker the ``Literal``; at run time this class, whose
        pydantic schema (a scenario's ``mpc.solver``) is that choice and also refuses a solver that is not
        installed, at that key: ``mpc.solver: daqp is not installed; pip install "quadtrack[solvers]"``. Pydantic
        calls the hook only when it builds a section; nothing here imports it."""

        @classmethod
        def __get_pydantic_core_schema__(cls, source: Any, handler: Any) -> Any:
            from pydantic_core import core_schema

            def installed_only(name: str) -> str:
                if not installed(name):
                    raise ValueError(missing_message(name))
                return name

            return core_schema.no_info_after_validator_function(
                installed_only, core_schema.literal_schema(list(SOLVERS))
            )


def installed(name: str) -> bool:
    """Whether solver ``name``'s package can be imported (without importing it)."""
    return importlib.util.find_spec(_PACKAGES[name]) is not None


def missing_message(name: str) -> str:
    return f"{name} is not installed; {EXTRA_HINT}"


class SolverNotInstalled(ImportError):
    """A solver was chosen whose package is not installed; the message says how to install it."""


def require(name: str) -> ModuleType:
    """Import the package of solver ``name`` (``SolverNotInstalled`` when it is missing)."""
    if name not in _PACKAGES:
        raise ValueError(f"unknown QP solver {name!r}: one of {', '.join(SOLVERS)}")
    try:
        return importlib.import_module(_PACKAGES[name])
    except ImportError:
        raise SolverNotInstalled(missing_message(name)) from None


@dataclass(frozen=True)
class OSQPSettings:
    """The solver settings that matter here, measured with ``benchmarks/mpc_solve.py``.

    The problem OSQP sees is normalized (cost) and Jacobi-scaled (variables), so 1e-3 tolerances are tight
    in physical terms; termination is checked every 5 iterations (OSQP's default of 25 makes 25 the minimum);
    rho adapts every 25 iterations; each solve is warm-started from the previous plan shifted by one step
    (inputs and slacks; ``shift_duals`` shifts the constraints' duals too, which measured no better). A solve
    that stops at ``max_iter`` (maximum iterations, or only ``solved inaccurate`` there) carries on from its last
    iterate for up to ``retry_factor`` times ``max_iter`` more iterations (0: never) before it falls back: ADMM is
    converging on such a problem (rotors, tilt and the floor near their limits together in a realistic world's
    start), only slowly; the first limit stays the bound of the common case.
    """

    eps_abs: float = 1e-3
    eps_rel: float = 1e-3
    max_iter: Annotated[
        int,
        Setting(
            "",
            "OSQP iteration limit; a solve that reaches it carries on for retry_factor (4) times as many more, then "
            "falls back to the previous plan",
            ge=1,
            le=100_000,
        ),
    ] = 1000
    check_termination: int = 5
    adaptive_rho: bool = True
    adaptive_rho_interval: int = 25
    rho: float = 0.1
    scaling: int = 10
    alpha: float = 1.6
    sigma: float = 1e-6
    polishing: bool = False
    warm_starting: bool = True
    shift_warm_start: bool = True
    shift_duals: bool = False
    time_limit_s: float | None = None  # None: no limit
    retry_factor: int = 4  # a solve stopped at max_iter carries on for this times max_iter more; 0: never


@dataclass(frozen=True)
class DAQPSettings:
    """DAQP's settings (its defaults but the iteration limit: an active-set iteration adds or drops one
    constraint, and the MPC's cold start from hover adds some 100)."""

    primal_tol: float = 1e-6
    dual_tol: float = 1e-12
    iter_limit: int = 2000
    time_limit_s: float | None = None  # None: no limit


@dataclass(frozen=True)
class ProxQPSettings:
    """ProxQP's settings. ``eps_abs`` (proxsuite's default) is on the residuals of the problem as given (OSQP's
    1e-3 is on its own scaled ones): on the paper transient's 200 QPs its first inputs are within 0.03 N of the
    exact solution; 1e-4 left 2 of them unsolved and was off by up to 1.1 N. ``eps_primal_inf``: proxsuite's 1e-4
    declared 2 of the paper run's (feasible) QPs primal infeasible in their transient; at 1e-8 none."""

    eps_abs: float = 1e-5
    eps_rel: float = 0.0
    eps_primal_inf: float = 1e-8
    max_iter: int = 1000
    dense: bool = True  # ``proxqp.dense`` (False: ``proxqp.sparse``)


@dataclass(frozen=True, eq=False)
class QPResult:
    """One solve: the primal (n,) and dual (rows,) solutions, the status text, its code in OSQP's vocabulary
    (``status_val``), the iterations."""

    x: FloatArray
    y: FloatArray
    status: str
    status_val: int
    iterations: int

    @property
    def solved(self) -> bool:
        return self.status_val == SOLVED


class QPSolver(ABC):
    """A QP ``min 1/2 x'Px + q'x s.t. l <= Ax <= u`` set up once (``make_solver``), then updated and solved."""

    INFINITY = INFINITY
    name: str

    @abstractmethod
    def update_vectors(self, q: FloatArray, lo: FloatArray, up: FloatArray) -> None:
        """New q, l and u (bounds within +-``INFINITY``)."""

    @abstractmethod
    def update_matrices(self, px: FloatArray, ax: FloatArray) -> None:
        """New values of P's (upper triangle) and A's entries, in the CSC order of their set-up patterns."""

    @abstractmethod
    def warm_start(self, x: FloatArray, y: FloatArray | None = None) -> None:
        """A guess for the next solve: the primal x, and the constraints' duals y if known."""

    @abstractmethod
    def solve(self) -> QPResult:
        """Solve the current problem within the budget."""

    @abstractmethod
    def set_budget(self, max_iter: int | None = None, time_limit_s: float | None = None) -> None:
        """The iteration limit and time limit of the next solves (``None``: keep the current one)."""


def make_solver(
    name: str,
    p: sp.csc_matrix,
    q: FloatArray,
    a: sp.csc_matrix,
    lo: FloatArray,
    up: FloatArray,
    settings: OSQPSettings | DAQPSettings | ProxQPSettings | None = None,
) -> QPSolver:
    """Solver ``name`` (one of ``SOLVERS``) set up on the QP; ``settings`` its own (``None``: the defaults).
    ``SolverNotInstalled`` if its package is missing."""
    require(name)
    if name == "osqp":
        return OSQPSolver(p, q, a, lo, up, settings if isinstance(settings, OSQPSettings) else OSQPSettings())
    if name == "daqp":
        return DAQPSolver(p, q, a, lo, up, settings if isinstance(settings, DAQPSettings) else DAQPSettings())
    return ProxQPSolver(p, q, a, lo, up, settings if isinstance(settings, ProxQPSettings) else ProxQPSettings())


def _clip(v: FloatArray) -> FloatArray:
    return np.clip(np.asarray(v, dtype=float), -INFINITY, INFINITY)


def _full(p_upper: sp.csc_matrix) -> FloatArray:
    """The dense symmetric matrix of an upper triangle."""
    upper = p_upper.toarray()
    return np.asarray(upper + np.triu(upper, 1).T)


# -- OSQP -------------------------------------------------------------------------------------------------
_UNFINISHED = (MAX_ITER_REACHED, SOLVED_INACCURATE)  # osqp.SolverStatus' codes of a solve stopped unfinished


class OSQPSolver(QPSolver):
    """OSQP set up once, then driven through its solver object directly.

    ``osqp.OSQP`` wraps each call in Python (bounds clipped to OSQP's infinity, a cache kept for derivatives,
    a namespace of every info field built after each solve): a large share of the solve's own time on the MPC's
    problem. Here the caller keeps its bounds within +-``INFINITY`` and only what is read is taken
    back. ``osqp.OSQP._solver`` is the 1.x interface's own handle (pinned ``osqp<2``); without it the public
    methods are used.
    """

    name = "osqp"

    def __init__(
        self, p: sp.csc_matrix, q: FloatArray, a: sp.csc_matrix, lo: FloatArray, up: FloatArray, s: OSQPSettings
    ) -> None:
        self.osqp = require("osqp").OSQP()
        self.osqp.setup(
            p,
            q,
            a,
            np.maximum(lo, -self.INFINITY),
            np.minimum(up, self.INFINITY),
            verbose=False,
            eps_abs=s.eps_abs,
            eps_rel=s.eps_rel,
            max_iter=s.max_iter,
            check_termination=s.check_termination,
            adaptive_rho=s.adaptive_rho,
            adaptive_rho_interval=s.adaptive_rho_interval,
            rho=s.rho,
            scaling=s.scaling,
            alpha=s.alpha,
            sigma=s.sigma,
            polishing=s.polishing,
            warm_starting=s.warm_starting,
            **({"time_limit": s.time_limit_s} if s.time_limit_s else {}),
        )
        self._ext = getattr(self.osqp, "_solver", None)
        self.max_iter = s.max_iter
        self.retry_max_iter = s.retry_factor * s.max_iter

    def update_settings(self, **settings: object) -> None:
        """OSQP's own settings (``osqp.OSQP.update_settings``)."""
        self.osqp.update_settings(**settings)
        if "max_iter" in settings:
            self.max_iter = int(settings["max_iter"])  # type: ignore[call-overload]

    def set_budget(self, max_iter: int | None = None, time_limit_s: float | None = None) -> None:
        given: dict[str, object] = {}
        if max_iter is not None:
            given["max_iter"] = max_iter
        if time_limit_s is not None:
            given["time_limit"] = time_limit_s
        if given:
            self.update_settings(**given)

    def update_vectors(self, q: FloatArray, lo: FloatArray, up: FloatArray) -> None:
        if self._ext is None:
            self.osqp.update(q=q, l=lo, u=up)
        else:
            self._ext.update_data_vec(q, lo, up)

    def update_matrices(self, px: FloatArray, ax: FloatArray) -> None:
        self.osqp.update(Px=px, Ax=ax)

    def warm_start(self, x: FloatArray, y: FloatArray | None = None) -> None:
        if self._ext is None:
            self.osqp.warm_start(x=x, y=y)
        else:
            self._ext.warm_start(x, y)

    def _solve_once(self) -> QPResult:
        if self._ext is None:
            res = self.osqp.solve(raise_error=False)
            info = res.info
            return QPResult(res.x, res.y, str(info.status), int(info.status_val), int(info.iter))
        ext = self._ext
        ext.solve()
        info, solution = ext.info, ext.solution
        return QPResult(solution.x, solution.y, str(info.status), int(info.status_val), int(info.iter))

    def solve(self) -> QPResult:
        """One solve; stopped at the iteration limit, it carries on from its last iterate (warm starting keeps
        it) for up to ``retry_max_iter`` more iterations, reported as one solve with the iterations of both."""
        res = self._solve_once()
        if res.status_val not in _UNFINISHED or self.retry_max_iter <= 0:
            return res
        self.osqp.update_settings(max_iter=self.retry_max_iter)
        try:
            more = self._solve_once()
        finally:
            self.osqp.update_settings(max_iter=self.max_iter)
        return QPResult(more.x, more.y, more.status, more.status_val, res.iterations + more.iterations)


# -- DAQP -------------------------------------------------------------------------------------------------
_DAQP_STATUS = {
    1: (SOLVED, "solved"),
    2: (SOLVED, "solved (soft constraints violated)"),
    -1: (PRIMAL_INFEASIBLE, "primal infeasible"),
    -2: (UNSOLVED, "cycling"),
    -3: (DUAL_INFEASIBLE, "unbounded"),
    -4: (MAX_ITER_REACHED, "iteration limit"),
    -5: (NON_CONVEX, "nonconvex"),
    -6: (UNSOLVED, "initial working set overdetermined"),
}
_DAQP_ACTIVE, _DAQP_LOWER = 1, 2  # DAQP's sense bits


class DAQPSolver(QPSolver):
    """DAQP (``daqp.Model``) on the dense problem. Each variable's first one-entry row of A is a simple bound
    of it (DAQP's first n constraints, +-``INFINITY`` for a variable without one); the other rows are DAQP's
    general constraints. ``y`` is put back in the order and scale of A's rows."""

    name = "daqp"

    def __init__(
        self, p: sp.csc_matrix, q: FloatArray, a: sp.csc_matrix, lo: FloatArray, up: FloatArray, s: DAQPSettings
    ) -> None:
        daqp = require("daqp")
        import scipy.sparse as sp

        self._p_pattern = sp.csc_matrix(p, copy=True)
        self._a_pattern = sp.csc_matrix(a, copy=True)
        n, m = p.shape[0], a.shape[0]
        self.n, self.m = n, m
        csr = self._a_pattern.tocsr()
        bound_row = np.full(n, -1)
        for r in np.flatnonzero(np.diff(csr.indptr) == 1):
            j = csr.indices[csr.indptr[r]]
            if bound_row[j] < 0 and csr.data[csr.indptr[r]] != 0.0:
                bound_row[j] = r
        self._bvar = np.flatnonzero(bound_row >= 0)  # variables with a simple bound ...
        self._brow = bound_row[self._bvar]  # ... from these rows of A
        self._grow = np.setdiff1d(np.arange(m), self._brow)  # the general rows
        self._bu = np.full(n + self._grow.size, INFINITY)
        self._bl = np.full(n + self._grow.size, -INFINITY)
        self._sense = np.zeros(n + self._grow.size, dtype=np.int32)
        self._dense()
        self._q = np.asarray(q, dtype=float).copy()
        self._bounds(lo, up)
        self.model = daqp.Model()
        flag = self.model.setup(self._h, self._q, self._a, self._bu, self._bl, self._sense)
        flag = flag[0] if isinstance(flag, tuple) else flag
        if flag < 0:
            raise ValueError(f"daqp: set-up failed ({flag})")
        self._limits: dict[str, float] = {
            "primal_tol": s.primal_tol,
            "dual_tol": s.dual_tol,
            "iter_limit": s.iter_limit,
        }
        if s.time_limit_s is not None:
            self._limits["time_limit"] = s.time_limit_s
        self.model.settings = self._limits
        self._pending_sense = False
        self._x = np.zeros(n)
        self._y = np.zeros(m)

    def _dense(self) -> None:
        """H, the general rows of A (C order, as DAQP keeps them) and each bound row's coefficient."""
        self._h = np.ascontiguousarray(_full(self._p_pattern))
        dense_a = self._a_pattern.toarray()
        self._a = np.ascontiguousarray(dense_a[self._grow])
        self._coef = dense_a[self._brow, self._bvar]

    def _bounds(self, lo: FloatArray, up: FloatArray) -> None:
        lo, up = np.asarray(lo, dtype=float), np.asarray(up, dtype=float)
        c = self._coef
        pos = c > 0
        lo_b, up_b = lo[self._brow], up[self._brow]
        self._bu[self._bvar] = _clip(np.where(pos, up_b, lo_b) / c)
        self._bl[self._bvar] = _clip(np.where(pos, lo_b, up_b) / c)
        n = self.n
        self._bu[n:] = _clip(up[self._grow])
        self._bl[n:] = _clip(lo[self._grow])

    def update_vectors(self, q: FloatArray, lo: FloatArray, up: FloatArray) -> None:
        self._q[:] = q
        self._bounds(lo, up)
        if self._pending_sense:
            self.model.update(f=self._q, bupper=self._bu, blower=self._bl, sense=self._sense)
            self._pending_sense = False
        else:  # DAQP starts from its last working set
            self.model.update(f=self._q, bupper=self._bu, blower=self._bl)

    def update_matrices(self, px: FloatArray, ax: FloatArray) -> None:
        self._p_pattern.data[:] = px
        self._a_pattern.data[:] = ax
        self._dense()
        # the last working set kept: on the MPC's relinearizations (a 2.5 m/s circle with unequal x and y weights)
        # it halved the solves' p99 and cut the most active-set changes from 149 to 52 against a cold start
        self.model.update(H=self._h, A=self._a)

    def warm_start(self, x: FloatArray, y: FloatArray | None = None) -> None:
        """With ``y``: the working set of the constraints whose dual is nonzero (lower or upper by its sign),
        used by the next ``update_vectors`` or ``solve``; without it DAQP keeps its last working set."""
        if y is None:
            return
        y = np.asarray(y, dtype=float)
        lam = np.zeros(self._sense.size)
        lam[self._bvar] = y[self._brow] * self._coef
        lam[self.n :] = y[self._grow]
        self._sense[:] = np.where(lam != 0.0, _DAQP_ACTIVE, 0) | np.where(lam < 0.0, _DAQP_LOWER, 0)
        self._pending_sense = True

    def set_budget(self, max_iter: int | None = None, time_limit_s: float | None = None) -> None:
        if max_iter is not None:
            self._limits["iter_limit"] = max_iter
        if time_limit_s is not None:
            self._limits["time_limit"] = time_limit_s
        self.model.settings = self._limits

    def solve(self) -> QPResult:
        if self._pending_sense:
            self.model.update(sense=self._sense)
            self._pending_sense = False
        x, _, flag, info = self.model.solve()
        val, text = _DAQP_STATUS.get(int(flag), (SOLVED if flag > 0 else UNSOLVED, f"exit flag {flag}"))
        lam = info.get("lam")
        y = self._y
        if lam is not None and len(lam) == self._sense.size:
            y[self._brow] = lam[self._bvar] / self._coef
            y[self._grow] = lam[self.n :]
        return QPResult(np.asarray(x, dtype=float), y.copy(), f"daqp: {text}", val, int(info["iterations"]))


# -- ProxQP -----------------------------------------------------------------------------------------------
class ProxQPSolver(QPSolver):
    """ProxQP (proxsuite), dense or sparse backend; every row of A an inequality (C, l, u in its terms)."""

    name = "proxqp"

    def __init__(
        self, p: sp.csc_matrix, q: FloatArray, a: sp.csc_matrix, lo: FloatArray, up: FloatArray, s: ProxQPSettings
    ) -> None:
        proxqp = require("proxqp").proxqp
        self._proxqp = proxqp
        self._status = {
            proxqp.PROXQP_SOLVED: (SOLVED, "solved"),
            proxqp.PROXQP_MAX_ITER_REACHED: (MAX_ITER_REACHED, "iteration limit"),
            proxqp.PROXQP_PRIMAL_INFEASIBLE: (PRIMAL_INFEASIBLE, "primal infeasible"),
            proxqp.PROXQP_DUAL_INFEASIBLE: (DUAL_INFEASIBLE, "dual infeasible"),
            proxqp.PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE: (UNSOLVED, "closest primal feasible"),
            proxqp.PROXQP_NOT_RUN: (UNSOLVED, "not run"),
        }
        n, m = p.shape[0], a.shape[0]
        self.dense = s.dense
        import scipy.sparse as sp

        self._p_pattern = sp.csc_matrix(p, copy=True)
        self._a_pattern = sp.csc_matrix(a, copy=True)
        if s.dense:
            # its primal-dual factorization: with 3 times as many rows as variables, the automatic choice (primal,
            # H + C' C / mu) is several times slower per solve on the MPC's problem
            dense = proxqp.dense
            self.qp = dense.QP(n, 0, m, False, dense.HessianType.Dense, dense.DenseBackend.PrimalDualLDLT)
        else:
            self.qp = proxqp.sparse.QP(n, 0, m)
        st = self.qp.settings
        st.eps_abs, st.eps_rel, st.max_iter, st.verbose = s.eps_abs, s.eps_rel, s.max_iter, False
        st.compute_timings, st.eps_primal_inf = False, s.eps_primal_inf
        # always an explicit guess: WARM_START_WITH_PREVIOUS_RESULT after an update crashed proxsuite 0.8.0 (dense)
        st.initial_guess = proxqp.InitialGuess.WARM_START
        h, c = self._matrices()
        self.qp.init(h, np.asarray(q, dtype=float), None, None, c, _clip(lo), _clip(up))
        self._x, self._z = np.zeros(n), np.zeros(m)  # the next solve's guess
        self._no_eq = np.zeros(0)
        self._time_limit_s: float | None = None

    def _matrices(self) -> tuple[Any, Any]:
        if self.dense:
            return _full(self._p_pattern), self._a_pattern.toarray()
        import scipy.sparse as sp

        upper = self._p_pattern
        return sp.csc_matrix(upper + sp.triu(upper, 1).T), self._a_pattern

    def update_vectors(self, q: FloatArray, lo: FloatArray, up: FloatArray) -> None:
        self.qp.update(g=np.asarray(q, dtype=float), l=_clip(lo), u=_clip(up))

    def update_matrices(self, px: FloatArray, ax: FloatArray) -> None:
        self._p_pattern.data[:] = px
        self._a_pattern.data[:] = ax
        h, c = self._matrices()
        self.qp.update(H=h, C=c)

    def warm_start(self, x: FloatArray, y: FloatArray | None = None) -> None:
        """x (and the inequalities' duals y; without them the last solve's) for the next solve."""
        self._x = np.array(x, dtype=float)
        if y is not None:
            self._z = np.array(y, dtype=float)

    def set_budget(self, max_iter: int | None = None, time_limit_s: float | None = None) -> None:
        if max_iter is not None:
            self.qp.settings.max_iter = max_iter
        if time_limit_s is not None:  # ProxQP has no time limit: recorded, not enforced
            self._time_limit_s = time_limit_s

    def solve(self) -> QPResult:
        qp = self.qp
        qp.solve(self._x, self._no_eq, self._z)
        res = qp.results
        val, text = self._status.get(res.info.status, (UNSOLVED, str(res.info.status)))
        x_out, z_out = np.array(res.x, dtype=float), np.array(res.z, dtype=float)
        if val == SOLVED and not math.isfinite(float(x_out.sum())):
            val, text = UNSOLVED, "not finite"
        self._x, self._z = x_out.copy(), z_out.copy()  # the next solve starts here unless warm_start says otherwise
        return QPResult(x_out, z_out, f"proxqp: {text}", val, int(res.info.iter))
