"""Separation between drones: the ellipsoid metric and a CBF safety filter.

**Metric.** Every drone carries an axis-aligned ellipsoid with semi-axes ``a``
horizontally and ``c`` vertically (defaults 0.15 m and 0.3 m: the downwash of a
Crazyflie reaches further below it than beside it; the trajectory planners of Crazyflie
swarms, Hönig et al., "Trajectory planning for quadrotor swarms", IEEE T-RO 34(4), 2018,
model a robot the same way). For two drones at ``p_i``, ``p_j`` the separation ratio
is ``r_ij = ||Λ⁻¹(p_i - p_j)||`` with ``Λ = diag(a, a, c)``: ``r_ij >= 1`` means neither
centre is inside the other's ellipsoid; ``r_ij < 1`` is a breach.

**Safety filter.** A control barrier function filter (Ames et al., "Control barrier
functions: theory and applications", ECC 2019; Wang, Ames & Egerstedt, "Safety
barrier certificates for collisions-free multirobot systems", IEEE T-RO 33(3), 2017)
changes the nominal commands ``u_nom`` of all N drones as little as possible::

    min_u,s  ||u - u_nom||^2 + w sum(s) + ||s||^2
    s.t.     every pair i < j:   ḣ_ij-condition(u_i - u_j) + s_ij >= 0,  s_ij >= 0
             every half-space k: (n_k, b_k) stays respected by drone d_k
             lower <= u_d <= upper (the per-drone box)

with ``h_ij = r_ij^2 - (1 + margin)^2`` (quadratic in the positions, so its time
derivatives are exact and affine in the commands: no further linearization).

* ``velocity`` dynamics (``u`` = velocity): ``ḣ + α h >= 0``;
* ``acceleration`` dynamics (``u`` = acceleration, what the MPC and PID output for the
  point mass and feed to the attitude loop): the exponential CBF of relative degree
  two (Nguyen & Sreenath, ACC 2016), ``ḧ + (α1 + α2) ḣ + α1 α2 h >= 0``.

The slacks ``s`` keep the QP feasible when the box makes a pair constraint
unsatisfiable; their linear weight ``w`` makes the penalty exact (a slack stays 0
whenever the hard constraints can be met with multipliers below ``w``); a positive
slack is reported. Half-space constraints
``n · p_d <= b`` (a zone border the drone's supervisor has not enabled) are CBFs of
the same order without slack: the filter never moves a drone across them. It is ONE
QP per control step; when the nominal commands satisfy every constraint the QP is
skipped and they are returned unchanged.

**Solvers.** By default the QP goes straight to DAQP (Arnström, Bemporad & Axehill,
"A dual active-set solver for embedded quadratic programming using recursive LDLᵀ
updates", IEEE TAC 67(8), 2022; PyPI ``daqp``, part of the ``sim`` extra): a dense
dual active-set solver called directly, without CasADi's ``conic`` call machinery
(most of a small solve's cost; the avoidance statistics' ``mean_solve_ms`` of a run
with ``SafetyFilter(solver="qpoases")`` against the default show it). Any CasADi
conic plugin (qpOASES, the solver the MPC uses, OSQP, ...) stays selectable and is
the fallback when ``daqp`` is not installed; both give the same optimum (the QP is
strictly convex).
"""

from __future__ import annotations

import contextlib
import importlib.util
import math
import operator
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from itertools import combinations
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from ..foundation.errors import ModelError
from ..foundation.extras import missing_extra, require
from .filter_qp import FilterQP

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover - exercised by monkeypatched imports
    raise missing_extra("numpy", "sim") from _exc

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "Ellipsoid",
    "separation_ratios",
    "min_separation",
    "Halfspace",
    "FilterResult",
    "SafetyFilter",
]

Dynamics = Literal["acceleration", "velocity"]


@dataclass(frozen=True)
class Ellipsoid:
    """The axis-aligned separation ellipsoid: semi-axes in m (horizontal, vertical)."""

    horizontal: float = 0.15
    vertical: float = 0.3

    def __post_init__(self) -> None:
        for name in ("horizontal", "vertical"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise ModelError(f"separation ellipsoid: {name}={v!r} must be a positive number")

    @property
    def inverse_squares(self) -> NDArray[np.float64]:
        """``diag(Λ⁻²)``: the weights of the squared ratio."""
        return np.array([self.horizontal**-2] * 2 + [self.vertical**-2])


def _positions(positions: ArrayLike) -> NDArray[np.float64]:
    p = np.asarray(positions, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ModelError(f"positions have shape {p.shape}, expected (N, 3)")
    if not np.all(np.isfinite(p)):
        raise ModelError("positions hold a non-finite value")
    return p


def separation_ratios(
    positions: ArrayLike, ellipsoid: Ellipsoid | None = None
) -> NDArray[np.float64]:
    """The (N, N) matrix of ratios ``r_ij`` (``inf`` on the diagonal)."""
    p = _positions(positions)
    w = (ellipsoid or Ellipsoid()).inverse_squares
    d = p[:, None, :] - p[None, :, :]
    r: NDArray[np.float64] = np.sqrt(np.einsum("ijk,k,ijk->ij", d, w, d))
    np.fill_diagonal(r, np.inf)
    return r


def min_separation(
    positions: ArrayLike, ellipsoid: Ellipsoid | None = None
) -> tuple[float, float, tuple[int, int] | None]:
    """``(distance_m, ratio, pair)`` of one snapshot of N drones.

    ``distance_m``: the smallest Euclidean distance between two drones; ``ratio``: the
    smallest ellipsoid ratio (``>= 1``: no breach); ``pair``: the drones ``(i, j)``,
    ``i < j``, of that smallest ratio. Fewer than two drones: ``(inf, inf, None)``.
    """
    p = _positions(positions)
    if p.shape[0] < 2:
        return float("inf"), float("inf"), None
    r = separation_ratios(p, ellipsoid)
    i, j = np.unravel_index(int(np.argmin(r)), r.shape)
    d = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=2)
    np.fill_diagonal(d, np.inf)
    a, b = sorted((int(i), int(j)))
    return float(d.min()), float(r[a, b]), (a, b)


@dataclass(frozen=True)
class Halfspace:
    """Drone ``drone`` must keep ``normal · p <= offset`` (p its position, m)."""

    drone: int
    normal: tuple[float, float, float]
    offset: float

    def __post_init__(self) -> None:
        # plain floats, not NumPy: boxes are built by the dozen at a run's start
        try:
            n = () if isinstance(self.normal, str) else tuple(float(x) for x in self.normal)
        except (TypeError, ValueError):
            n = ()
        if len(n) != 3 or not all(map(math.isfinite, n)) or not any(n):
            raise ModelError(f"half-space of drone {self.drone}: normal {self.normal!r} invalid")
        try:
            offset_ok = math.isfinite(self.offset)
        except TypeError:
            offset_ok = False
        if not offset_ok:
            raise ModelError(f"half-space of drone {self.drone}: offset must be finite")
        # a tuple of floats, whatever sequence was given: a half-space never changes
        # (the filter keeps the arrays of the last half-spaces it was given)
        object.__setattr__(self, "normal", n)


@dataclass(frozen=True)
class FilterResult:
    """One filter step: the commands (N, 3) and how they were found.

    ``solved``: the QP ran (``False``: the nominal commands were already safe and are
    returned unchanged); ``success``: the solver converged; ``max_slack``: the largest
    relaxation of a pair constraint (``0``: every constraint holds); ``solve_s``: the
    wall time of the solve.
    """

    commands: NDArray[np.float64]
    solved: bool
    success: bool
    max_slack: float
    solve_s: float


@dataclass(eq=False)
class SafetyFilter:
    """The CBF safety filter for ``n_drones`` drones (see the module docstring).

    ``lower``/``upper``: the command box, (3,) or (N, 3) (default: unbounded); ``alpha``:
    the class-K gains (α for velocity dynamics, α1 = α2 = α for acceleration);
    ``margin``: the ellipsoid is inflated by this fraction inside the filter, so that
    the discrete-time flight keeps ``r >= 1``; ``slack_weight``: ``w``; ``tolerance``:
    a constraint counts as satisfied by the nominal commands when violated by less.

    ``solver``: ``"auto"`` (the default) means ``"daqp"`` when the ``daqp`` package can
    be imported and ``"qpoases"`` otherwise; ``"daqp"`` calls DAQP directly (CasADi is
    then never imported, and CasADi's own DAQP plugin, the same solver behind CasADi's
    call machinery, is not reachable by this name); any other name is a CasADi
    ``conic`` plugin (``"qpoases"``, ``"osqp"``, ...), refused at construction when
    CasADi ships no plugin of that name. ``solver_options``: DAQP's settings
    (``primal_tol``, ``iter_limit``, ...; keyword arguments of ``daqp.solve``) or the
    CasADi plugin's options. :attr:`qp_solver` names the solver in use.
    """

    n_drones: int
    ellipsoid: Ellipsoid = field(default_factory=Ellipsoid)
    dynamics: Dynamics = "acceleration"
    lower: ArrayLike | None = None
    upper: ArrayLike | None = None
    alpha: float = 4.0
    margin: float = 0.05
    slack_weight: float = 1e4
    tolerance: float = 1e-9
    solver: str = "auto"
    solver_options: dict[str, Any] = field(default_factory=dict)
    solve_times: list[float] = field(default_factory=list, init=False)
    n_skipped: int = field(default=0, init=False)
    _solvers: dict[tuple[int, ...], Any] = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self) -> None:
        if not (isinstance(self.n_drones, int) and self.n_drones >= 1):
            raise ModelError(f"safety filter: n_drones={self.n_drones!r} must be at least 1")
        if self.dynamics not in ("acceleration", "velocity"):
            raise ModelError(f"safety filter: dynamics={self.dynamics!r} unknown")
        for name in ("alpha", "slack_weight"):
            if not getattr(self, name) > 0:
                raise ModelError(f"safety filter: {name} must be positive")
        if not self.margin >= 0:
            raise ModelError("safety filter: margin must be >= 0")
        n = self.n_drones
        self._lo = np.broadcast_to(
            -np.inf if self.lower is None else np.asarray(self.lower, float), (n, 3)
        ).copy()
        self._hi = np.broadcast_to(
            np.inf if self.upper is None else np.asarray(self.upper, float), (n, 3)
        ).copy()
        if np.any(self._lo > self._hi):
            raise ModelError("safety filter: lower bound above upper bound")
        self._w = self.ellipsoid.inverse_squares
        self._pairs = list(combinations(range(n), 2))
        i_idx, j_idx = np.triu_indices(n, 1)  # the order of self._pairs
        self._pi: NDArray[np.intp] = i_idx
        self._pj: NDArray[np.intp] = j_idx
        self._hs_key: tuple[Halfspace, ...] = ()
        self._hs: tuple[NDArray[np.intp], NDArray[np.float64], NDArray[np.float64]] = (
            np.zeros(0, dtype=np.intp),
            np.zeros((0, 3)),
            np.zeros(0),
        )
        self._casadi: Any = None
        self._daqp: Any = None
        name = self.solver
        if name == "auto":
            name = "daqp" if importlib.util.find_spec("daqp") is not None else "qpoases"
        self._qp_solver = name
        if name == "daqp":
            # imported at the first QP (most runs never need one), or now to check the
            # settings given
            if importlib.util.find_spec("daqp") is None:
                raise missing_extra("daqp", "sim")
            self._qp = FilterQP(n, i_idx, j_idx)
            if self.solver_options:
                self._check_daqp_options()
            return
        # CasADi is imported when the first QP is built (most runs never need one):
        # only whether it is installed is checked here.
        found = importlib.util.find_spec("casadi")
        if found is None:
            raise missing_extra("casadi", "sim")
        # a name CasADi ships no plugin library for is refused now, not at the first QP
        where = [Path(d) for d in (found.submodule_search_locations or ())]
        if where and not any(any(d.glob(f"*casadi_conic_{name}.*")) for d in where):
            raise ModelError(f"safety filter: solver={name!r} is not a CasADi conic plugin")

    @property
    def qp_solver(self) -> str:
        """The solver in use: ``"daqp"`` (direct) or the name of a CasADi conic plugin."""
        return self._qp_solver

    def _daqp_module(self) -> Any:
        if self._daqp is None:
            self._daqp = require("daqp", "sim")
        return self._daqp

    def _check_daqp_options(self) -> None:
        """Refuse a setting ``daqp.solve`` does not know now, not at the first QP."""
        try:
            self._daqp_module().solve(
                np.eye(1), np.zeros(1), np.zeros((0, 1)), np.ones(1), -np.ones(1),
                **self.solver_options,
            )  # fmt: skip
        except TypeError:
            names = ", ".join(sorted(map(str, self.solver_options)))
            raise ModelError(
                f"safety filter: solver_options {names} not all DAQP settings"
            ) from None

    @property
    def _ca(self) -> Any:
        if self._casadi is None:
            ca = require("casadi", "sim")
            if not ca.has_conic(self._qp_solver):
                raise ModelError(
                    f"safety filter: solver={self._qp_solver!r} is not a CasADi conic plugin"
                )
            self._casadi = ca
        return self._casadi

    # --- constraints ------------------------------------------------------------------
    def _halfspaces(
        self, halfspaces: Sequence[Halfspace]
    ) -> tuple[NDArray[np.intp], NDArray[np.float64], NDArray[np.float64]]:
        """``(drones, normals (K, 3), offsets)`` of ``halfspaces``.

        A caller passes the same half-spaces on step after step (they change with the
        discrete state only), so the arrays of the last ones are kept: a
        :class:`Halfspace` is immutable, hence the same objects mean the same arrays.
        """
        last = self._hs_key
        if len(halfspaces) == len(last) and all(map(operator.is_, halfspaces, last)):
            return self._hs
        key = tuple(halfspaces)
        for half in key:
            if not 0 <= half.drone < self.n_drones:
                raise ModelError(f"half-space for drone {half.drone} of {self.n_drones}")
        self._hs = (
            np.array([h.drone for h in key], dtype=np.intp),
            np.array([h.normal for h in key], dtype=float).reshape(-1, 3),
            np.array([h.offset for h in key], dtype=float),
        )
        self._hs_key = key
        return self._hs

    def _rows(
        self,
        p: NDArray[np.float64],
        v: NDArray[np.float64],
        u: NDArray[np.float64],
        halfspaces: Sequence[Halfspace],
    ) -> tuple[NDArray[np.float64], ...]:
        """The constraints at ``(p, v)`` and what ``u`` makes of them.

        Returns the pair gradients ``G`` (P, 3) on ``u_i - u_j``, the pair bounds (P,),
        ``G · (u_i - u_j)`` (P,), the bounds on ``-n_k · u_(d_k)`` of the half-spaces
        (K,) and ``-n_k · u_(d_k)`` (K,) (their arrays: :meth:`_halfspaces`).
        """
        w = self._w
        # one gather for positions, velocities and commands (N, 9): small NumPy calls
        # cost microseconds each, whatever their size
        state = np.concatenate((p, v, u), axis=1)
        diff = state[self._pi] - state[self._pj]
        d, dv, du = diff[:, :3], diff[:, 3:6], diff[:, 6:]
        h = (d * d) @ w - (1.0 + self.margin) ** 2
        grad = 2.0 * d * w  # dh/dd
        a = self.alpha
        if self.dynamics == "velocity":
            lb = -a * h  # grad·(u_i - u_j) >= -α h
        else:
            hdot = (grad * dv).sum(axis=1)
            lb = -2.0 * ((dv * dv) @ w) - 2.0 * a * hdot - a * a * h
        pair_val = (grad * du).sum(axis=1)
        drones, normals, offsets = self._halfspaces(halfspaces)
        own = state[drones]
        g = offsets - (normals * own[:, :3]).sum(axis=1)
        if self.dynamics == "velocity":
            bound = -a * g
        else:
            bound = 2.0 * a * (normals * own[:, 3:6]).sum(axis=1) - a * a * g
        return grad, lb, pair_val, bound, -(normals * own[:, 6:]).sum(axis=1)

    def _solver(self, key: tuple[int, ...]) -> Any:
        if key in self._solvers:
            return self._solvers[key]
        ca = self._ca
        solver = self._qp_solver
        n, m = 3 * self.n_drones, len(self._pairs)
        rows: list[int] = []
        cols: list[int] = []
        for r, (i, j) in enumerate(self._pairs):
            rows += [r] * 7
            cols += [3 * i, 3 * i + 1, 3 * i + 2, 3 * j, 3 * j + 1, 3 * j + 2, n + r]
        for k, drone in enumerate(key):
            rows += [m + k] * 3
            cols += [3 * drone, 3 * drone + 1, 3 * drone + 2]
        n_rows = m + len(key)
        sp = ca.Sparsity.triplet(n_rows, n + m, rows, cols)
        # the nonzeros of a CasADi matrix are in column-major order
        order = np.lexsort((np.array(rows), np.array(cols)))
        hess = ca.DM(ca.Sparsity.diag(n + m), np.full(n + m, 2.0))
        opts = {"printLevel": "none", "error_on_fail": False} if solver == "qpoases" else {}
        opts.update(self.solver_options)
        with _quiet(solver == "qpoases"):
            conic = ca.conic(
                f"cbf_{len(self._solvers)}", solver, {"h": hess.sparsity(), "a": sp}, opts
            )
        entry = (conic, sp, order, hess, n_rows)
        self._solvers[key] = entry
        return entry

    # --- the filter -------------------------------------------------------------------
    def filter(
        self,
        positions: ArrayLike,
        velocities: ArrayLike,
        nominal: ArrayLike,
        halfspaces: Sequence[Halfspace] = (),
        lower: ArrayLike | None = None,
        upper: ArrayLike | None = None,
    ) -> FilterResult:
        """Safe commands (N, 3) closest to ``nominal`` for drones at ``positions`` with
        ``velocities`` (both (N, 3); velocities are ignored for velocity dynamics).

        ``lower``/``upper`` (N, 3) replace the command box for this step only (the
        caller's state-dependent box, e.g. what keeps each velocity inside its speed
        limit); each must lie inside the filter's own box. When the solver fails
        (``success`` False: e.g. a half-space that the box does not let a drone keep)
        the commands are whatever the solver left, not a safe answer."""
        n = self.n_drones
        p = np.asarray(positions, dtype=float).reshape(n, 3)
        v = np.asarray(velocities, dtype=float).reshape(n, 3)
        u_nom = np.asarray(nominal, dtype=float).reshape(n, 3)
        lo = self._lo if lower is None else np.asarray(lower, dtype=float).reshape(n, 3)
        hi = self._hi if upper is None else np.asarray(upper, dtype=float).reshape(n, 3)
        if (lo > hi).any():
            raise ModelError("safety filter: this step's lower bound is above its upper bound")
        grad, lb, pair_val, hs_bound, hs_val = self._rows(p, v, u_nom, halfspaces)
        tol = self.tolerance
        if (
            (u_nom >= lo - tol).all()
            and (u_nom <= hi + tol).all()
            and (pair_val >= lb - tol).all()
            and (hs_val >= hs_bound - tol).all()
        ):
            self.n_skipped += 1
            return FilterResult(u_nom.copy(), False, True, 0.0, 0.0)
        if self._qp_solver == "daqp":
            x, success, elapsed = self._solve_daqp(u_nom, lo, hi, grad, lb, hs_bound)
        else:
            x, success, elapsed = self._solve_casadi(u_nom, lo, hi, grad, lb, hs_bound)
        self.solve_times.append(elapsed)
        slack = float(x[3 * n :].max()) if self._pairs else 0.0
        return FilterResult(x[: 3 * n].reshape(n, 3), True, success, max(slack, 0.0), elapsed)

    def _solve_daqp(
        self,
        u_nom: NDArray[np.float64],
        lo: NDArray[np.float64],
        hi: NDArray[np.float64],
        grad: NDArray[np.float64],
        lb: NDArray[np.float64],
        hs_bound: NDArray[np.float64],
    ) -> tuple[NDArray[np.float64], bool, float]:
        qp = self._qp
        a, upper, lower, sense = qp.load(
            u_nom, lo, hi, grad, lb, self._hs, hs_bound, self.slack_weight
        )
        start = time.perf_counter()
        x, _fval, exitflag, _info = self._daqp_module().solve(
            qp.hess, qp.cost, a, upper, lower, sense, **self.solver_options
        )
        elapsed = time.perf_counter() - start
        # DAQP's exit flags: > 0 an optimum, < 0 a failure (infeasible, cycling,
        # iteration limit, ...: DAQP's constants.h)
        return np.asarray(x, dtype=float), int(exitflag) > 0, elapsed

    def _solve_casadi(
        self,
        u_nom: NDArray[np.float64],
        lo: NDArray[np.float64],
        hi: NDArray[np.float64],
        grad: NDArray[np.float64],
        lb: NDArray[np.float64],
        hs_bound: NDArray[np.float64],
    ) -> tuple[NDArray[np.float64], bool, float]:
        hs_drones, hs_normals, _ = self._hs
        conic, sp, order, hess, _n_rows = self._solver(tuple(int(d) for d in hs_drones))
        n, m = self.n_drones, len(self._pairs)
        vals = np.concatenate(
            [np.hstack([grad, -grad, np.ones((m, 1))]).ravel(), -hs_normals.ravel()]
        )
        ca = self._ca
        a_dm = ca.DM(sp, vals[order])
        big = 1e20
        lba = np.r_[lb, hs_bound]
        lbx = np.r_[np.maximum(lo.ravel(), -big), np.zeros(m)]
        ubx = np.r_[np.minimum(hi.ravel(), big), np.full(m, big)]
        start = time.perf_counter()
        res = conic(
            h=hess,
            g=np.r_[-2.0 * u_nom.ravel(), np.full(m, self.slack_weight)],
            a=a_dm,
            lba=lba,
            uba=np.full(lba.shape, big),
            lbx=lbx,
            ubx=ubx,
            x0=np.r_[np.clip(u_nom.ravel(), lbx[: 3 * n], ubx[: 3 * n]), np.zeros(m)],
        )
        elapsed = time.perf_counter() - start
        x = np.asarray(res["x"]).ravel()
        return x, bool(conic.stats().get("success", False)), elapsed

    def stats(self) -> dict[str, Any]:
        t = self.solve_times
        return {
            "solves": len(t),
            "skipped": self.n_skipped,
            "mean_solve_ms": 1e3 * float(np.mean(t)) if t else 0.0,
            "max_solve_ms": 1e3 * float(np.max(t)) if t else 0.0,
        }


@contextlib.contextmanager
def _quiet(enabled: bool) -> Iterator[None]:
    """qpOASES prints a banner when a solver is built: silence it as the MPC does."""
    if not enabled:
        yield
        return
    from ..foundation.native_output import silenced_stdout

    with silenced_stdout():
        yield
