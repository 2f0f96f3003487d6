"""Linear MPC on the translational dynamics, solved as one batch of QPs with CasADi.

The paper's continuous layer is an MPC written with CasADi (Burns et al., "A Case
Study in Recovery of Drones using Discrete-Event Systems", arXiv 2604.21740, Sec. IV-A,
citing Andersson et al. 2019). Here each drone and axis is a double integrator

    p+ = p + h v + h^2/2 u,   v+ = v + h u,   h = 1 / rate

with input u the commanded acceleration (gravity excluded). Over a horizon of N steps
the plan u_0..u_{N-1} minimises

    sum_k q_p (p_k - p_ref)^2 + q_v (v_k - v_ref)^2 + r u_k^2  + terminal LQR cost

subject to the acceleration box (bounds on u) and the speed box (linear rows on u).
The problem is *condensed* (states eliminated), so each QP has N variables and N rows,
and -- since all drones and axes share the model -- every instance has the same
Hessian H and constraint matrix A; only the gradient g and the bounds change. The
terminal weight is the solution of the discrete algebraic Riccati equation, so the
finite horizon approximates the infinite-horizon LQR cost-to-go.

Solving: :func:`casadi.conic` is built ONCE per swarm size (default plugin qpOASES,
``osqp`` and any other CasADi conic plugin can be chosen). The 3N instances are batched
into one CasADi function call; by default each instance keeps its own solver memory,
so qpOASES hot-starts from the previous active set of *that* drone and axis, and OSQP
is warm-started from the shifted previous plan. Before calling the solver the
unconstrained optimum u* = -H^-1 g is checked against all constraints, instance by
instance; where it is feasible it *is* that instance's QP optimum (the instances are
independent convex QPs). When every instance passes, the solver call is skipped (the
common case while hovering or holding a position); when at most half fail, only those
are solved, padded to a power of two with trivial QPs so that few CasADi functions are
ever built. This pays in the hybrid loop, where the swarm mostly holds while one drone
flies (``swarmdes simulate ... --controller mpc --json`` prints ``cpu_seconds``).

Between solves (default 48 Hz, any divisor of the 240 Hz control rate) the first
planned acceleration is held.
"""

from __future__ import annotations

import contextlib
import math
import time
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any, Literal

from ...foundation.extras import missing_extra, require
from ...foundation.native_output import silenced_stdout
from ..crazyflie import CrazyflieParams, Effects, FlightLimits, ParameterError, check_positive
from .base import Controller, Output
from .catalogue import CONTROL_RATE
from .inner_model import PlantResponse, hover_drag, identify_inner_loop
from .qp import CondensedQP, build_condensed_qp
from .state import Setpoints, SwarmState

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover - exercised by monkeypatched imports
    raise missing_extra("numpy", "sim") from _exc

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from .attitude import AttitudeGains

__all__ = [
    "MPCConfig",
    "CondensedQP",
    "MPCSolveResult",
    "MPCController",
    "INNER_MODELS",
    "build_condensed_qp",
]

Batch = Literal["instances", "map", "block"]

#: Prediction models of the inner loop (:attr:`MPCConfig.inner_model`).
INNER_MODELS = ("identified", "none")

_DEFAULT_OPTIONS: dict[str, dict[str, Any]] = {
    "qpoases": {"printLevel": "none", "error_on_fail": False},
    "qrqp": {
        "print_iter": False,
        "print_header": False,
        "print_info": False,
        "error_on_fail": False,
    },
    "osqp": {
        "osqp": {"verbose": False, "eps_abs": 1e-6, "eps_rel": 1e-6, "polish": False},
        "warm_start_primal": True,
        "error_on_fail": False,
    },
}


@dataclass(frozen=True)
class MPCConfig:
    """Settings of the translational MPC (a scenario parameter).

    horizon: steps N; rate: solve rate in Hz (must divide the control rate); q_position,
    q_velocity, r_acceleration: stage weights on (m)^2, (m/s)^2 and (m/s^2)^2 -- only
    their ratios matter; the defaults were tuned on a 1 m step (under 10 cm after 1.5 s
    in both backends, overshoot below 5 mm);
    solver: a CasADi conic plugin; batch: ``instances`` (one solver memory per drone and
    axis: per-instance hot start), ``map`` (one solver mapped over the instances) or
    ``block`` (one block-diagonal QP); shortcut: skip the solver when the unconstrained
    optimum is feasible; solver_options: passed to :func:`casadi.conic` (merged over
    the defaults of the plugin); inner_model: ``identified`` (default: on a rigid-body
    plant, ``output="rpm"``, predict the horizontal axes behind the attitude loop's lag
    identified by :func:`.inner_model.identify_inner_loop`) or ``none`` (the plain
    double integrator everywhere, as on the kinematic twin).
    """

    horizon: int = 20
    rate: float = 48.0
    q_position: float = 64.0
    q_velocity: float = 8.0
    r_acceleration: float = 1.0
    solver: str = "qpoases"
    batch: Batch = "instances"
    shortcut: bool = True
    solver_options: dict[str, Any] = field(default_factory=dict)
    inner_model: str = "identified"

    def __post_init__(self) -> None:
        if isinstance(self.horizon, bool) or not isinstance(self.horizon, int) or self.horizon < 1:
            raise ParameterError(f"mpc horizon={self.horizon!r} must be a positive integer")
        for name in ("rate", "q_position", "r_acceleration"):
            object.__setattr__(self, name, check_positive(f"mpc {name}", getattr(self, name)))
        if not float(self.q_velocity) >= 0.0:
            raise ParameterError(f"mpc q_velocity={self.q_velocity!r} must be non-negative")
        object.__setattr__(self, "q_velocity", float(self.q_velocity))
        if self.batch not in ("instances", "map", "block"):
            raise ParameterError(f"mpc batch={self.batch!r} must be 'instances', 'map' or 'block'")
        if self.inner_model not in INNER_MODELS:
            raise ParameterError(
                f"mpc inner_model={self.inner_model!r} must be one of {', '.join(INNER_MODELS)}"
            )

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> MPCConfig:
        unknown = sorted(set(data) - set(cls.__dataclass_fields__))
        if unknown:
            raise ParameterError(f"unknown MPC setting {unknown[0]!r}")
        return cls(**data)


@dataclass(frozen=True)
class MPCSolveResult:
    """One MPC solve for the whole swarm.

    accelerations: (N, 3) first planned inputs, m/s^2; plan: (horizon, N, 3) all
    planned inputs; cpu_time: process CPU seconds of the solve (all drones); method:
    ``qp`` or ``unconstrained`` (shortcut taken: the unconstrained optimum satisfied
    every constraint); max_violation: largest constraint violation of the solver's plan
    before the final clip to the acceleration box (m/s^2 or m/s; 0 for the shortcut).
    """

    t: float
    accelerations: NDArray[np.float64]
    plan: NDArray[np.float64]
    cpu_time: float
    method: str
    max_violation: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "t": self.t,
            "accelerations": self.accelerations.tolist(),
            "cpu_time": self.cpu_time,
            "method": self.method,
            "max_violation": self.max_violation,
        }


class _Group:
    """The instances (drone, axis) that share one condensed QP, with their bounds.

    ``cols`` are the group's columns among the 3N instances (None: all of them);
    bounds are broadcast to (horizon, m) once, as the checks run at the solve rate.
    """

    def __init__(
        self,
        tag: str,
        qp: CondensedQP,
        cols: NDArray[np.intp] | None,
        lower: NDArray[np.float64],
        upper: NDArray[np.float64],
        vmax: NDArray[np.float64],
    ) -> None:
        n = qp.horizon
        self.tag = tag
        self.qp = qp
        self.cols = cols
        self.m = int(lower.shape[0])
        self.functions: dict[int, Any] = {}
        self.plan = np.zeros((n, self.m))
        self.lbx = np.tile(lower, (n, 1))
        self.ubx = np.tile(upper, (n, 1))
        self.vmax = vmax
        steps = np.arange(1, n + 1, dtype=float)[:, None] * qp.dt
        self.dv_lo = steps * self.lbx[0]  # fastest possible velocity change after k steps
        self.dv_hi = steps * self.ubx[0]
        self.reach_lo = qp.constraint @ self.lbx  # the same through the lag
        self.reach_hi = qp.constraint @ self.ubx
        # Box tests of the shortcut as |u - mid| <= half, bounds broadcast to (horizon, m).
        self.mid = 0.5 * (self.lbx + self.ubx)
        self.half = 0.5 * (self.ubx - self.lbx)
        self.vmax_b = np.tile(vmax, (n, 1))


class MPCController(Controller):
    """Linear MPC for N drones (see the module docstring); one batched QP solve per period."""

    name = "mpc"
    bounded_output = True

    def __init__(
        self,
        config: MPCConfig | None = None,
        *,
        output: Output = "acceleration",
        params: CrazyflieParams | None = None,
        limits: FlightLimits | None = None,
        attitude_gains: AttitudeGains | None = None,
        dt: float = 1.0 / CONTROL_RATE,
        plant_effects: Effects | None = None,
        plant_response: PlantResponse | None = None,
    ) -> None:
        super().__init__(
            output=output, params=params, limits=limits, attitude_gains=attitude_gains, dt=dt
        )
        self.config = config or MPCConfig()
        ratio = 1.0 / (self.dt * self.config.rate)
        if ratio < 1.0 - 1e-9 or abs(ratio - round(ratio)) > 1e-6:
            raise ParameterError(
                f"mpc rate={self.config.rate!r} Hz must divide the control rate "
                f"{1.0 / self.dt:g} Hz (e.g. 48, 80, 120 or 240)"
            )
        self.steps_per_solve = int(round(ratio))
        self._casadi = require("casadi", "sim")
        if not self._casadi.has_conic(self.config.solver):
            raise ParameterError(f"mpc solver={self.config.solver!r} is not a CasADi conic plugin")
        self.qp = build_condensed_qp(self.config)
        #: The inner loop's identified lags (None: predicting the plain double integrator).
        self.inner: Any = None
        self.qp_lagged: CondensedQP | None = None
        #: What the prediction model includes of the plant's response (None: nothing).
        self.response: PlantResponse | None = None
        if self.config.inner_model == "identified":
            if output == "rpm":
                gains = self.attitude.gains if self.attitude is not None else None
                self.inner = identify_inner_loop(self.params, self.limits, gains, self.dt)
                drag_xy, drag_z = hover_drag(self.params, plant_effects)
                self.response = PlantResponse(self.inner.tau_xy, drag_xy, drag_z)
            else:  # an acceleration plant that says how it responds (the twin)
                self.response = plant_response
        r = self.response
        if r is not None and (r.lag_s > 0.0 or r.drag_xy > 0.0 or r.drag_z > 0.0):
            self.qp_lagged = build_condensed_qp(self.config, r.lag_s, r.drag_xy)
            if r.drag_z > 0.0:
                self.qp = build_condensed_qp(self.config, 0.0, r.drag_z)
        self._groups: list[_Group] = []
        self._tick = 0
        self._held = np.zeros((0, 3))
        self._a_hat = np.zeros((0, 3))
        self._lag_weight = 0.0
        if self.qp_lagged is not None and self.qp_lagged.lagged:
            self._lag_weight = float(-np.expm1(-self.dt / self.qp_lagged.lag_time_constant))
        self.solve_times: list[float] = []
        self.n_qp_solves = 0
        self.n_shortcuts = 0
        self.n_qp_instances = 0  # instances (drone, axis) handed to the solver
        self.max_violation = 0.0
        self.last_result: MPCSolveResult | None = None

    # --- solver construction --------------------------------------------------------------
    def _options(self) -> dict[str, Any]:
        opts = dict(_DEFAULT_OPTIONS.get(self.config.solver, {"error_on_fail": False}))
        opts.update(self.config.solver_options)
        return opts

    def _batch_function(self, group: _Group, m: int) -> Any:
        """CasADi function of the stacked (g, lba, uba, lbx, ubx, x0) -> U: one (6 horizon,
        m) input, U (horizon, m); built once per m. One input rather than six: each NumPy
        argument costs CasADi a conversion of its own, most of a small solve's call."""
        if m in group.functions:
            return group.functions[m]
        ca = self._casadi
        n = group.qp.horizon
        h_dm = ca.DM(group.qp.hessian)
        a_dm = ca.sparsify(ca.DM(group.qp.constraint))
        opts = self._options()
        quiet = silenced_stdout if self.config.solver == "qpoases" else contextlib.nullcontext
        stacked = ca.MX.sym("qp", 6 * n, m)
        args = [stacked[k * n : (k + 1) * n, :] for k in range(6)]
        g, lba, uba, lbx, ubx, x0 = args
        tag = group.tag
        with quiet():
            if self.config.batch == "block":
                hb = ca.diagcat(*([ca.sparsify(h_dm)] * m))
                ab = ca.diagcat(*([a_dm] * m))
                solver = ca.conic(
                    f"mpc{tag}_block",
                    self.config.solver,
                    {"h": hb.sparsity(), "a": ab.sparsity()},
                    opts,
                )
                res = solver(
                    h=hb,
                    a=ab,
                    g=ca.vec(g),
                    lba=ca.vec(lba),
                    uba=ca.vec(uba),
                    lbx=ca.vec(lbx),
                    ubx=ca.vec(ubx),
                    x0=ca.vec(x0),
                )
                out = ca.reshape(res["x"], n, m)
            else:
                struct = {"h": h_dm.sparsity(), "a": a_dm.sparsity()}
                if self.config.batch == "map":
                    solver = ca.conic(f"mpc{tag}_axis", self.config.solver, struct, opts)
                    cols = [ca.MX.sym(s, n) for s in ("g", "lba", "uba", "lbx", "ubx", "x0")]
                    r1 = solver(
                        h=h_dm,
                        a=a_dm,
                        g=cols[0],
                        lba=cols[1],
                        uba=cols[2],
                        lbx=cols[3],
                        ubx=cols[4],
                        x0=cols[5],
                    )
                    single = ca.Function(f"mpc{tag}_axis_fn", cols, [r1["x"]])
                    out = single.map(m, "serial")(*args)
                else:
                    # One solver object per instance: separate memories, so each keeps
                    # its own active set between calls (qpOASES hot start).
                    outs = []
                    for i in range(m):
                        solver = ca.conic(f"mpc{tag}_{i}", self.config.solver, struct, opts)
                        r = solver(
                            h=h_dm,
                            a=a_dm,
                            g=g[:, i],
                            lba=lba[:, i],
                            uba=uba[:, i],
                            lbx=lbx[:, i],
                            ubx=ubx[:, i],
                            x0=x0[:, i],
                        )
                        outs.append(r["x"])
                    out = ca.horzcat(*outs)
            fn = ca.Function(f"mpc{tag}_batch_{m}", [stacked], [out])
            # Solver memories (and qpOASES' banner) are created on the first call: make
            # it here, on a trivially feasible problem, while stdout is silenced.
            zero = np.zeros((n, m))
            fn(np.vstack([zero, zero - 1.0, zero + 1.0, zero - 1.0, zero + 1.0, zero]))
        group.functions[m] = fn
        return fn

    def _reset(self, n_drones: int) -> None:
        m = 3 * n_drones
        old = {g.tag: g.functions for g in self._groups}
        lower = np.tile(self.accel_lower, n_drones)
        upper = np.tile(self.accel_upper, n_drones)
        vmax = np.tile(self.speed_limit, n_drones)
        if self.qp_lagged is None:
            self._groups = [_Group("", self.qp, None, lower, upper, vmax)]
        else:
            axis = np.arange(m) % 3
            xy, z = np.flatnonzero(axis < 2), np.flatnonzero(axis == 2)
            self._groups = [
                _Group("_lag", self.qp_lagged, xy, lower[xy], upper[xy], vmax[xy]),
                _Group("_z", self.qp, z, lower[z], upper[z], vmax[z]),
            ]
        for group in self._groups:
            group.functions = old.get(group.tag, {})
            self._batch_function(group, group.m)
        self._tick = 0
        self._held = np.zeros((n_drones, 3))
        self._a_hat = np.zeros((n_drones, 3))
        self._x = np.zeros((3, m))
        self._has_vref = False

    # --- control --------------------------------------------------------------------------
    def acceleration(
        self, t: float, states: SwarmState, setpoints: Setpoints
    ) -> NDArray[np.float64]:
        if self._lag_weight and self._tick:
            # The realised acceleration, predicted by the identified lag from the
            # commands actually sent (after any safety filter).
            self._a_hat += (self.last_acceleration - self._a_hat) * self._lag_weight
        if self._tick % self.steps_per_solve == 0:
            self._held = self.solve(t, states, setpoints).accelerations
        self._tick += 1
        return self._held

    def solve(self, t: float, states: SwarmState, setpoints: Setpoints) -> MPCSolveResult:
        """Solve the MPC for all drones now; returns the plan and records its CPU time."""
        t0 = time.process_time()
        x = self._x  # rows: position error, velocity, velocity reference
        x[0] = (states.positions - setpoints.positions).reshape(-1)
        x[1] = states.velocities.reshape(-1)
        if setpoints.velocities is not None:
            x[2] = setpoints.velocities.reshape(-1)
        elif self._has_vref:
            x[2] = 0.0
        self._has_vref = setpoints.velocities is not None
        if len(self._groups) == 1:
            u, used_qp, violation = self._solve_group(self._groups[0], x)
        else:
            a_hat = self._a_hat.reshape(-1)
            u = np.empty((self.qp.horizon, x.shape[1]))
            used_qp, violation = False, 0.0
            for group in self._groups:
                cols = group.cols
                assert cols is not None
                xg = x[:, cols]
                if group.qp.lagged:
                    xg = np.vstack([xg, a_hat[cols]])
                ug, q, v = self._solve_group(group, xg)
                u[:, cols] = ug
                used_qp, violation = used_qp or q, max(violation, v)
        if used_qp:
            self.n_qp_solves += 1
        else:
            self.n_shortcuts += 1
        acc = u[0].reshape(-1, 3).copy()  # held for several steps: not a view of the plan
        cpu = time.process_time() - t0
        self.solve_times.append(cpu)
        result = MPCSolveResult(
            t=t,
            accelerations=acc,
            plan=u.reshape(self.qp.horizon, -1, 3),
            cpu_time=cpu,
            method="qp" if used_qp else "unconstrained",
            max_violation=violation,
        )
        self.last_result = result
        return result

    def _solve_group(
        self, group: _Group, x: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], bool, float]:
        """The plans (horizon, m) of one group's instances for the states ``x`` (rows e, v,
        v_ref[, a]); whether the solver ran; the largest constraint violation."""
        qp = group.qp
        m = group.m
        v = x[1]
        violation = 0.0
        u_free = None
        solve_cols: NDArray[np.intp] | None = None  # None: every instance
        if self.config.shortcut:
            # The unconstrained optimum is the QP optimum of every instance (drone and
            # axis) whose whole plan satisfies the acceleration box and the (unrelaxed)
            # speed box; the instances are independent, so only the others need the
            # solver -- while the swarm holds position and one drone flies, that is two
            # or three of 3N.
            u_free = qp.gain @ x
            speed = np.abs(qp.velocity_gain @ x + v)
            infeasible = ((np.abs(u_free - group.mid) - group.half).max(axis=0) > 1e-9) | (
                (speed - group.vmax_b).max(axis=0) > 1e-9
            )
            solve_cols = np.flatnonzero(infeasible)
        if solve_cols is not None and not solve_cols.size:
            assert u_free is not None
            group.plan = u_free
            return u_free, False, 0.0
        g = qp.gradient_gain @ x
        # Speed box, relaxed to the fastest reachable velocity so that the QP stays
        # feasible when a disturbance has pushed a drone beyond the limit.
        if not qp.plain:
            off = qp.velocity_offset @ x
            lba = np.minimum(-group.vmax - v, group.reach_hi + off) - off
            uba = np.maximum(group.vmax - v, group.reach_lo + off) - off
        else:
            lba = np.minimum(-group.vmax, v + group.dv_hi) - v
            uba = np.maximum(group.vmax, v + group.dv_lo) - v
        warm = np.vstack([group.plan[1:], group.plan[-1:]])
        if solve_cols is None or solve_cols.size > m // 2:
            fn = self._batch_function(group, m)
            u = np.asarray(fn(np.vstack([g, lba, uba, group.lbx, group.ubx, warm])))
            self.n_qp_instances += m
        else:
            assert u_free is not None
            u = u_free.copy()
            u[:, solve_cols] = self._solve_columns(group, solve_cols, g, lba, uba, warm)
            self.n_qp_instances += int(solve_cols.size)
        if not np.all(np.isfinite(u)):  # a failed solve: fall back to the clipped LQR
            u = qp.gain @ x
        violation = self._violation(group, u, lba, uba)
        self.max_violation = max(self.max_violation, violation)
        u = np.minimum(np.maximum(u, group.lbx), group.ubx)
        group.plan = u
        return u, True, violation

    def _solve_columns(
        self,
        group: _Group,
        cols: NDArray[np.intp],
        g: NDArray[np.float64],
        lba: NDArray[np.float64],
        uba: NDArray[np.float64],
        warm: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """Solve only the instances ``cols``, padded to a power of two with trivial QPs.

        Padding keeps the number of distinct CasADi functions (each built once, about
        a millisecond of set-up) at log2(3N) instead of 3N.
        """
        k = int(cols.size)
        size = 1 << (k - 1).bit_length()
        fn = self._batch_function(group, size)
        n = group.qp.horizon
        pad = size - k

        def take(a: NDArray[np.float64], fill: float) -> NDArray[np.float64]:
            part = a[:, cols]
            return part if not pad else np.hstack([part, np.full((n, pad), fill)])

        stacked = np.vstack(
            [
                take(g, 0.0),
                take(lba, -1.0),
                take(uba, 1.0),
                take(group.lbx, -1.0),
                take(group.ubx, 1.0),
                take(warm, 0.0),
            ]
        )
        out = np.asarray(fn(stacked))
        return out[:, :k]

    def _violation(
        self,
        group: _Group,
        u: NDArray[np.float64],
        lba: NDArray[np.float64],
        uba: NDArray[np.float64],
    ) -> float:
        dv = group.qp.constraint @ u
        worst = max(
            float(np.max(group.lbx - u)),
            float(np.max(u - group.ubx)),
            float(np.max(lba - dv)),
            float(np.max(dv - uba)),
        )
        return max(worst, 0.0)

    def stats(self) -> dict[str, Any]:
        """Solve counts and CPU time per MPC solve (s): mean, max, and per drone."""
        out = super().stats()
        times = self.solve_times
        n = len(times)
        out.update(
            {
                "config": self.config.to_dict(),
                "n_solves": n,
                "n_qp_solves": self.n_qp_solves,
                "n_shortcuts": self.n_shortcuts,
                "n_qp_instances": self.n_qp_instances,
                "cpu_time_total": float(sum(times)),
                "cpu_time_mean": float(sum(times) / n) if n else math.nan,
                "cpu_time_max": float(max(times)) if n else math.nan,
                "cpu_time_mean_per_drone": float(sum(times) / n / max(self.n_drones, 1))
                if n
                else math.nan,
                "max_violation": self.max_violation,
                "inner_model": None if self.inner is None else self.inner.to_dict(),
                "plant_response": None if self.response is None else self.response.to_dict(),
            }
        )
        return out
