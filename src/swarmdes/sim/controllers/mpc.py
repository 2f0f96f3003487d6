"""Linear MPC on the translational dynamics: one batch of small condensed QPs per period.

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

Solvers (:attr:`MPCConfig.solver`):

* ``"auto"`` (default): ``"daqp"`` when the ``daqp`` package is installed (it is part
  of the ``sim`` extra), else CasADi's ``"qpoases"``; both give the same optimum (to
  1e-6, tests/sim/test_qp_daqp.py). :meth:`MPCController.stats` names the one used.
* ``"daqp"``: the DAQP package called directly, NOT through CasADi: one hot-started
  workspace per drone and axis, through its C functions (:mod:`.daqp_native`) or its
  Python wrapper (:mod:`.qp_daqp`). CasADi is not imported. (``swarmdes bench sim``
  prints the CPU of a period for the swarm: 0.013 ms for 10 drones against 0.31 ms
  with ``--solver qpoases``, docs/simulation.md.)
* any other name goes through CasADi's :func:`casadi.conic` (:mod:`.qp_casadi`):
  ``"qpoases"``, ``"osqp"``, ``"qrqp"``, ...; ``"casadi:NAME"`` names CasADi's plugin
  NAME explicitly, e.g. ``"casadi:daqp"`` for CasADi's own DAQP interface. CasADi is
  imported only then. :attr:`MPCConfig.batch` applies to these plugins only.

Before calling a solver the unconstrained optimum u* = -H^-1 g is checked against all
constraints, instance by instance; where it is feasible it *is* that instance's QP
optimum (the instances are independent convex QPs). When every instance passes, the
solver is skipped (the common case while hovering or holding a position); otherwise
only the failing instances are solved (DAQP: one by one; CasADi: at most half of them
in one call padded to a power of two, more as one call over all). This pays in the
hybrid loop, where the swarm mostly holds while one drone flies
(``swarmdes simulate ... --controller mpc --json`` prints ``cpu_seconds``).

With DAQP, a period's glue runs compiled (:mod:`.mpc_native`: the states, the test,
the bounds, the violation check and the clip in one C call, the same operations as the
NumPy path here), and the solves too where the installed DAQP's C layout is vouched
for (:mod:`.daqp_native`); without gcc or with ``SWARMDES_NATIVE=0`` everything runs in
NumPy and through DAQP's Python wrapper.

Between solves (default 48 Hz, any divisor of the 240 Hz control rate) the first
planned acceleration is held.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any, Literal

from ...foundation.extras import missing_extra
from ..crazyflie import CrazyflieParams, Effects, FlightLimits, ParameterError, check_positive
from .base import COMMAND_HELD, Controller, Output
from .catalogue import CONTROL_RATE
from .daqp_native import daqp_c_api
from .inner_model import PlantResponse, hover_drag, identify_inner_loop
from .mpc_native import MpcKernel, mpc_library
from .mpc_native_c import MAX_HORIZON
from .qp import CondensedQP, build_condensed_qp
from .qp_casadi import CasadiInstances, casadi_conic
from .qp_daqp import DEFAULT_SETTINGS, DaqpInstances, daqp_available
from .qp_group import InstanceGroup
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


@dataclass(frozen=True)
class MPCConfig:
    """Settings of the translational MPC (a scenario parameter).

    horizon: steps N; rate: solve rate in Hz (must divide the control rate); q_position,
    q_velocity, r_acceleration: stage weights on (m)^2, (m/s)^2 and (m/s^2)^2 -- only
    their ratios matter; the defaults were tuned on a 1 m step (under 10 cm after 1.5 s
    in both backends, overshoot below 5 mm);
    solver: ``auto`` (DAQP if installed, else CasADi qpOASES), ``daqp`` (the DAQP
    package directly, not CasADi), or a CasADi conic plugin (``qpoases``, ``osqp``, ...;
    ``casadi:NAME`` for plugin NAME, e.g. ``casadi:daqp``); see the module docstring;
    batch (CasADi plugins only): ``instances`` (one solver memory per drone and axis:
    per-instance hot start), ``map`` (one solver mapped over the instances) or ``block``
    (one block-diagonal QP); shortcut: skip the solver when the unconstrained optimum is
    feasible; solver_options: DAQP's settings (merged over
    :data:`.qp_daqp.DEFAULT_SETTINGS`) or the options of :func:`casadi.conic` (merged
    over the plugin's defaults, :data:`.qp_casadi.DEFAULT_OPTIONS`); inner_model:
    ``identified`` (default: on a rigid-body plant, ``output="rpm"``, predict the
    horizontal axes behind the attitude loop's lag identified by
    :func:`.inner_model.identify_inner_loop`) or ``none`` (the plain double integrator
    everywhere, as on the kinematic twin).
    """

    horizon: int = 20
    rate: float = 48.0
    q_position: float = 64.0
    q_velocity: float = 8.0
    r_acceleration: float = 1.0
    solver: str = "auto"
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


def resolve_solver(name: str) -> str:
    """What :attr:`MPCConfig.solver` ``name`` means: ``daqp`` (the package directly) or
    ``casadi:PLUGIN`` (a CasADi conic plugin). ``auto`` is ``daqp`` when the package can
    be imported, else ``casadi:qpoases``; ``daqp`` without the package raises the
    missing-extra error; any other name without the prefix is a CasADi plugin."""
    if name == "auto":
        return "daqp" if daqp_available() else "casadi:qpoases"
    if name == "daqp":
        if not daqp_available():
            raise missing_extra("daqp", "sim")
        return name
    return name if name.startswith("casadi:") else f"casadi:{name}"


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
        #: The solver used: ``daqp`` (the package directly) or ``casadi:PLUGIN``.
        self.solver = resolve_solver(self.config.solver)
        if self.solver != "daqp":
            casadi_conic(self.solver.removeprefix("casadi:"))  # a bad name fails here, early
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
        self._groups: list[InstanceGroup] = []
        #: The compiled period (DAQP only; None: the NumPy path).
        self._native: MpcKernel | None = None
        self._tick = 0
        self._held = np.zeros((0, 3))
        self._a_hat = np.zeros((0, 3))
        self._lag_weight = 0.0
        if self.qp_lagged is not None and self.qp_lagged.lagged:
            self._lag_weight = float(-np.expm1(-self.dt / self.qp_lagged.lag_time_constant))
        # The CasADi solvers per group tag (none for DAQP); their functions depend on
        # the batch size only, so they are built once and kept over resets.
        self._casadi: dict[str, CasadiInstances] = {}
        if self.solver != "daqp":
            plugin = self.solver.removeprefix("casadi:")
            qps = (
                {"": self.qp} if self.qp_lagged is None else {"_lag": self.qp_lagged, "_z": self.qp}
            )
            for tag, qp in qps.items():
                self._casadi[tag] = CasadiInstances(
                    qp, tag, plugin, self.config.batch, self.config.solver_options
                )
        self.solve_times: list[float] = []
        self.n_qp_solves = 0
        self.n_shortcuts = 0
        self.n_qp_instances = 0  # instances (drone, axis) handed to the solver
        self.max_violation = 0.0
        self._last: tuple[float, Any, Any, float, bool, float] | None = None
        self._last_result: MPCSolveResult | None = None

    def _reset(self, n_drones: int) -> None:
        m = 3 * n_drones
        lower = np.tile(self.accel_lower, n_drones)
        upper = np.tile(self.accel_upper, n_drones)
        vmax = np.tile(self.speed_limit, n_drones)
        if self.qp_lagged is None:
            self._groups = [InstanceGroup("", self.qp, None, lower, upper, vmax)]
        else:
            axis = np.arange(m) % 3
            xy, z = np.flatnonzero(axis < 2), np.flatnonzero(axis == 2)
            self._groups = [
                InstanceGroup("_lag", self.qp_lagged, xy, lower[xy], upper[xy], vmax[xy]),
                InstanceGroup("_z", self.qp, z, lower[z], upper[z], vmax[z]),
            ]
        if self._native is not None:
            self._native.close()
            self._native = None
        # the kernel's buffers hold MAX_HORIZON steps: a longer horizon runs in NumPy
        compiled = self.solver == "daqp" and self.qp.horizon <= MAX_HORIZON
        lib = mpc_library() if compiled else None
        api = daqp_c_api(lib) if lib is not None else None
        for group in self._groups:
            if self.solver != "daqp":
                self._casadi[group.tag].function(group.m)  # built now, not mid-run
            elif api is None:
                # Fresh workspaces: a run does not hot-start from the previous run's.
                group.daqp = DaqpInstances(
                    group.qp,
                    group.rows_g,
                    group.rows_upper,
                    group.rows_lower,
                    self.config.solver_options,
                )
        if lib is not None:
            settings = {**DEFAULT_SETTINGS, **self.config.solver_options}
            self._native = MpcKernel(
                lib, self._groups, n_drones, self.config.shortcut, api, settings
            )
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
            self._held = self._period(t, states, setpoints)
        self._tick += 1
        return self._held

    def native_steps(self, loop: Any, setpoints: Setpoints, steps: int) -> int:
        # Between two solves the command is the held plan's first acceleration, and the
        # lag estimate follows the commands sent: what the compiled point-mass loop does
        # with COMMAND_HELD (and mpc_lag), in the same operations (then, for rotor
        # speeds, the inner loop, where the loop runs it: native_output). A solve step,
        # a subclass or a fresh swarm size stay in Python.
        phase = self._tick % self.steps_per_solve
        if (
            phase == 0
            or self.n_drones != loop.n
            or type(self) is not MPCController
            or not self.native_output(loop)
        ):
            return 0
        lagged = self._lag_weight > 0.0
        if loop.configured_by is not self:
            s = loop.struct
            s.command = COMMAND_HELD
            s.mpc_lag, s.mpc_lag_w = int(lagged), self._lag_weight
            loop.configured_by = self
        loop.held[: self.n_drones] = self._held
        if lagged:  # (the loop reads the estimate and the last command only for it)
            loop.a_hat[...] = self._a_hat
            loop.last[...] = self.last_acceleration
        return min(steps, self.steps_per_solve - phase)

    def native_taken(self, loop: Any, taken: int) -> None:
        super().native_taken(loop, taken)
        self._tick += taken
        if self._lag_weight:
            self._a_hat = loop.a_hat.copy()

    def solve(self, t: float, states: SwarmState, setpoints: Setpoints) -> MPCSolveResult:
        """Solve the MPC for all drones now; returns the plan and records its CPU time."""
        self._period(t, states, setpoints)
        result = self.last_result
        assert result is not None
        return result

    def _period(self, t: float, states: SwarmState, setpoints: Setpoints) -> NDArray[np.float64]:
        """One solve: the accelerations (N, 3) to hold; :attr:`last_result` describes it."""
        t0 = time.process_time()
        k = self._native
        if k is not None:  # the compiled period (its inputs copied into its buffers)
            k.pos[...] = states.positions
            k.sp[...] = setpoints.positions
            k.vel[...] = states.velocities
            if setpoints.velocities is not None:
                k.vref[...] = setpoints.velocities
                k.struct.has_vref = 1
            else:
                k.struct.has_vref = 0
            if self.qp_lagged is not None:
                k.a_hat[...] = self._a_hat
            count, violation = k.run()
            used_qp = count > 0
            self.n_qp_instances += count
            self.max_violation = max(self.max_violation, violation)
            u = k.plan  # the kernel's buffer, copied if last_result is asked for
            acc = k.held.copy()
        else:
            u, used_qp, violation = self._solve_numpy(states, setpoints)
            acc = u[0].reshape(-1, 3).copy()  # held for several steps: not a view
        if used_qp:
            self.n_qp_solves += 1
        else:
            self.n_shortcuts += 1
        cpu = time.process_time() - t0
        self.solve_times.append(cpu)
        self._last = (t, acc, u, cpu, used_qp, violation)
        self._last_result = None
        return acc

    @property
    def last_result(self) -> MPCSolveResult | None:
        """The last solve (None before the first), built when first asked for: the
        control loop itself only needs the command."""
        if self._last_result is None and self._last is not None:
            t, acc, u, cpu, used_qp, violation = self._last
            self._last_result = MPCSolveResult(
                t=t,
                accelerations=acc,
                plan=u.reshape(self.qp.horizon, -1, 3).copy(),
                cpu_time=cpu,
                method="qp" if used_qp else "unconstrained",
                max_violation=violation,
            )
        return self._last_result

    def _solve_numpy(
        self, states: SwarmState, setpoints: Setpoints
    ) -> tuple[NDArray[np.float64], bool, float]:
        """The plans (horizon, 3N) in NumPy (any solver), whether a QP was solved, the
        largest violation."""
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
        return u, used_qp, violation

    def _solve_group(
        self, group: InstanceGroup, x: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], bool, float]:
        """The plans (horizon, m) of one group's instances for the states ``x`` (rows e, v,
        v_ref[, a]); whether the solver ran; the largest constraint violation."""
        qp = group.qp
        n, m = qp.horizon, group.m
        v = x[1]
        if self.config.shortcut:
            # The unconstrained optimum is the QP optimum of every instance (drone and
            # axis) whose whole plan satisfies the acceleration box and the (unrelaxed)
            # speed box; the instances are independent, so only the others need the
            # solver -- while the swarm holds position and one drone flies, that is two
            # or three of 3N.
            y = group.free @ x
            u_free = y[:n]
            cols = np.flatnonzero((np.abs(y - group.centre) > group.radius).any(axis=0))
            if not cols.size:
                group.plan = u_free
                return u_free, False, 0.0
        else:
            u_free, cols = None, group.all_cols
        g, lba, uba = group.g, group.lba, group.uba
        np.matmul(qp.gradient_gain, x, out=g)
        # Speed box, relaxed to the fastest reachable velocity so that the QP stays
        # feasible when a disturbance has pushed a drone beyond the limit.
        if not qp.plain:
            off = qp.velocity_offset @ x
            np.subtract(np.minimum(group.neg_vmax - v, group.reach_hi + off), off, out=lba)
            np.subtract(np.maximum(group.vmax - v, group.reach_lo + off), off, out=uba)
        else:
            np.subtract(np.minimum(group.neg_vmax, v + group.dv_hi), v, out=lba)
            np.subtract(np.maximum(group.vmax, v + group.dv_lo), v, out=uba)
        if group.daqp is not None:
            sol = group.daqp.solve(cols)
        else:
            casadi = self._casadi[group.tag]
            warm = np.vstack([group.plan[1:], group.plan[-1:]])
            if u_free is None or cols.size > m // 2:
                sol = casadi.solve_all(g, lba, uba, group.lbx, group.ubx, warm)[:, cols]
            else:
                sol = casadi.solve_columns(cols, g, lba, uba, group.lbx, group.ubx, warm)
        self.n_qp_instances += int(cols.size)
        if not np.isfinite(sol).all():  # a failed solve: fall back to the clipped LQR
            u_free, cols = qp.gain @ x, group.all_cols
            sol = u_free
        # The largest violation of the solver's plans (the instances solved) before the
        # clip to the acceleration box: |clip(u) - u| is the box's, exactly.
        clipped = np.minimum(np.maximum(sol, group.lower[cols]), group.upper[cols])
        dv = qp.constraint @ sol
        violation = max(
            float(np.abs(clipped - sol).max()),
            float(np.maximum(lba[:, cols] - dv, dv - uba[:, cols]).max()),
            0.0,
        )
        self.max_violation = max(self.max_violation, violation)
        sol = clipped
        if cols.size == m:
            u = sol
        else:
            assert u_free is not None
            u = u_free.copy()
            u[:, cols] = sol
        group.plan = u
        return u, True, violation

    @property
    def period_path(self) -> str:
        """How a period runs: ``compiled+daqp-c`` (C kernel, DAQP's C functions),
        ``compiled`` (C kernel, DAQP's Python wrapper) or ``numpy``."""
        if self._native is None:
            return "numpy"
        return "compiled+daqp-c" if self._native.api is not None else "compiled"

    def stats(self) -> dict[str, Any]:
        """Solve counts and CPU time per MPC solve (s): mean, max, and per drone; the
        solver used (``daqp`` or ``casadi:PLUGIN``), how a period runs (``period``,
        :attr:`period_path`) and, for DAQP, its iterations and failed solves since the
        last reset (None for CasADi)."""
        out = super().stats()
        daqp = [g.daqp for g in self._groups if g.daqp is not None]
        counts = self._native.daqp_counts() if self._native is not None else None
        if counts is None and daqp:
            counts = sum(d.iterations for d in daqp), sum(d.failures for d in daqp)
        times = self.solve_times
        n = len(times)
        out.update(
            {
                "config": self.config.to_dict(),
                "solver": self.solver,
                "period": self.period_path,
                "qp_iterations": None if counts is None else counts[0],
                "qp_failures": None if counts is None else counts[1],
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
