"""One MPC period compiled: the glue around the QP solver for all instances in one C call.

:meth:`MPCController.solve <swarmdes.sim.controllers.mpc.MPCController.solve>` spends
most of a period on small NumPy operations between the solver calls (the states, the
unconstrained optimum and its feasibility test, the bounds, the violation check and
the clip: about 65 us a period in NumPy against a few in C). :class:`MpcKernel` does
them from buffers bound once, per group of instances (drone, axis) sharing a condensed
QP, with the same floating-point operations in the same order as the NumPy path:

* the states x = (e, v, v_ref[, a]) of every instance, and y = [K; V] x (the
  unconstrained plan u* = K x and the velocities it leads to);
* the shortcut's test |y - centre| > radius (acceleration box, unrelaxed speed box);
* for the failing instances only, the gradient g = G x and the relaxed speed bounds,
  written into the rows DAQP reads;
* after the solves, the violation of each plan before the clip, the clip to the
  acceleration box, the plan of the whole swarm and so the held command.

Matrix products: NumPy hands them to BLAS, whose kernels here (OpenBLAS on an FMA
machine) accumulate over the inner dimension with fused multiply-adds; the kernel does
the same (``fused``) or plain multiply-then-add, whichever a probe at bind time finds
to reproduce ``np.matmul`` bit for bit on the group's own matrices (both differ by
round-off only, where neither does). Elementwise operations are IEEE-exact (the
library is built without fast-math or contraction, :mod:`swarmdes.foundation.native_build`).
With fused products on an AVX2 machine the shortcut's test runs four rows at a time
(the same fused chain in each lane: the same bits, tests/sim/test_mpc_period_native.py).

The failing instances are solved by DAQP either through its Python wrapper
(:class:`.qp_daqp.DaqpInstances`, between two C calls) or, where
:func:`.daqp_native.daqp_c_api` vouches for the installed DAQP's C layout, by DAQP's C
functions called from the kernel, each instance keeping its own hot-started workspace
as the wrapper's models do (same calls, same data: the same solutions).

Without gcc, or with ``SWARMDES_NATIVE=0``, :func:`mpc_library` is None and the
controller stays on the NumPy path (tests/sim/test_mpc_period_native.py checks that the
two agree).
"""

from __future__ import annotations

import ctypes
import weakref
from typing import TYPE_CHECKING, Any

from ...foundation.native_build import array_address, load_optional
from .daqp_native import DaqpApi, DaqpProblemStruct, DaqpSettingsStruct, generic_values
from .mpc_native_c import GROUP_FIELDS, MAX_HORIZON, PERIOD_C, PERIOD_FIELDS, ctypes_fields

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover
    from ...foundation.extras import missing_extra

    raise missing_extra("numpy", "sim") from _exc

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from .qp_daqp import DaqpInstances
    from .qp_group import InstanceGroup

__all__ = ["MpcKernel", "mpc_library"]


class _GroupStruct(ctypes.Structure):
    _fields_ = ctypes_fields(GROUP_FIELDS, {"DqSettings": DaqpSettingsStruct})


class _PeriodStruct(ctypes.Structure):
    _fields_ = ctypes_fields(PERIOD_FIELDS, {"DqApi": DaqpApi.Struct, "MpcGroup": _GroupStruct})


def mpc_library() -> ctypes.CDLL | None:
    """The compiled period's library, or None (no gcc, ``SWARMDES_NATIVE=0``)."""
    return load_optional("swarmdes-mpc-period", PERIOD_C)


def _release(fn: Any, struct: _PeriodStruct, keep: list[Any]) -> None:
    """Free the DAQP workspaces (``keep``: the buffers the structure points at)."""
    fn(ctypes.byref(struct))
    keep.clear()


class MpcKernel:
    """The compiled periods of one controller's groups (bound at its reset).

    ``groups`` are the controller's :class:`~swarmdes.sim.controllers.qp_group.InstanceGroup`;
    ``api``: DAQP's C functions (solved from C), or None: the failing instances go to
    each group's :class:`.qp_daqp.DaqpInstances` (``group.daqp``) from Python.
    :meth:`run` returns whether a QP was solved and the largest violation; the plans
    are in :attr:`plan` (horizon, 3N).
    """

    def __init__(
        self,
        lib: ctypes.CDLL,
        groups: list[InstanceGroup],
        n_drones: int,
        shortcut: bool,
        api: DaqpApi | None = None,
        settings: dict[str, Any] | None = None,
    ) -> None:
        n = groups[0].qp.horizon
        if n > MAX_HORIZON or len(groups) > 2:
            raise ValueError(f"mpc kernel: horizon {n} above {MAX_HORIZON} or {len(groups)} groups")
        self._prepare = lib.swarmdes_mpc_prepare
        self._finish = lib.swarmdes_mpc_finish
        self._period = lib.swarmdes_mpc_period
        for fn in (self._prepare, self._finish, self._period):
            fn.argtypes = [ctypes.POINTER(_PeriodStruct)]
        self._prepare.restype = self._period.restype = ctypes.c_int
        self._finish.restype = None
        self.groups = groups
        self.n_drones = n_drones
        z = np.zeros
        self.pos, self.sp, self.vel = z((n_drones, 3)), z((n_drones, 3)), z((n_drones, 3))
        self.vref, self.a_hat = z((n_drones, 3)), z((n_drones, 3))
        self.plan = z((n, 3 * n_drones))
        #: The command to hold: row 0 of :attr:`plan`, per drone (a view).
        self.held: NDArray[np.float64] = self.plan[0].reshape(n_drones, 3)
        s = _PeriodStruct()
        s.n_drones, s.horizon, s.n_groups, s.shortcut = n_drones, n, len(groups), int(shortcut)
        for name in ("pos", "sp", "vel", "vref", "a_hat", "plan"):
            setattr(s, name, array_address(getattr(self, name)))
        keep: list[Any] = []
        self._fails: list[NDArray[np.int32]] = []
        self._sols: list[NDArray[np.float64]] = []
        for q, group in enumerate(groups):
            keep.extend(self._bind_group(s.groups[q], group, api is not None))
        self.fused = _choose_fused(lib, groups)
        s.fused = int(self.fused)
        has_avx2 = lib.swarmdes_mpc_has_avx2
        has_avx2.restype = ctypes.c_int
        s.simd = int(self.fused and bool(has_avx2()))
        self.api = api
        if api is not None:
            s.use_daqp = 1
            s.api = api.struct
            base = api.settings(settings or {})
            for q in range(len(groups)):
                ctypes.pointer(s.groups[q].settings)[0] = base
        self.struct = s
        self._ref = ctypes.byref(s)
        self._keep = keep
        release = lib.swarmdes_mpc_release
        release.argtypes = [ctypes.POINTER(_PeriodStruct)]
        release.restype = None
        self._finalizer = weakref.finalize(self, _release, release, s, keep)

    def _bind_group(self, gs: _GroupStruct, group: InstanceGroup, with_daqp: bool) -> list[Any]:
        qp, n, m = group.qp, group.qp.horizon, group.m
        nx = qp.gradient_gain.shape[1]
        centre, radius = group.centre, group.radius
        # the kernel reads the shortcut's box per instance: constant along each block
        if nx not in (3, 4) or not (
            np.array_equal(centre[:n], np.broadcast_to(centre[0], (n, m)))
            and not centre[n:].any()
            and np.array_equal(radius[:n], np.broadcast_to(radius[0], (n, m)))
            and np.array_equal(radius[n:], np.broadcast_to(radius[n], (n, m)))
        ):
            raise ValueError("mpc kernel: the shortcut's box must be constant per instance")
        cols = np.arange(m, dtype=np.int32) if group.cols is None else group.cols.astype(np.int32)
        c = np.ascontiguousarray
        arrays: dict[str, NDArray[Any]] = {
            "cols": cols,
            "free_": c(group.free),
            "free_t": c(group.free.T),
            "ggain": c(qp.gradient_gain),
            "voff": c(qp.velocity_offset),
            "cons": c(qp.constraint),
            "c_acc": c(group.centre[0]),
            "r_acc": c(group.radius[0]),
            "r_speed": c(group.radius[n]),
            "vmax": c(group.vmax),
            "neg_vmax": c(group.neg_vmax),
            "b_lo": c(group.dv_lo if qp.plain else group.reach_lo),
            "b_hi": c(group.dv_hi if qp.plain else group.reach_hi),
            "lower": c(group.lower),
            "upper": c(group.upper),
            "hess": c(qp.hessian),
            "x": np.zeros((nx, m)),
            "rows_g": group.rows_g,
            "rows_upper": group.rows_upper,
            "rows_lower": group.rows_lower,
            "sol": np.zeros((m, n)),
            "fail": np.zeros(m, dtype=np.int32),
        }
        for name, a in arrays.items():
            setattr(gs, name, array_address(a))
        gs.m, gs.nx, gs.plain, gs.lagged = m, nx, int(qp.plain), int(qp.lagged)
        self._fails.append(arrays["fail"])
        self._sols.append(arrays["sol"])
        keep: list[Any] = list(arrays.values())
        if with_daqp:
            problems = (DaqpProblemStruct * m)()
            sense = np.zeros((m, 2 * n), dtype=np.intc)
            stride_g, stride_b = n * 8, 2 * n * 8
            for j in range(m):
                p = problems[j]
                p.n, p.m, p.ms = n, 2 * n, n
                p.H, p.A = gs.hess, gs.cons
                p.f = gs.rows_g + j * stride_g
                p.bupper = gs.rows_upper + j * stride_b
                p.blower = gs.rows_lower + j * stride_b
                p.sense = array_address(sense) + j * 2 * n * ctypes.sizeof(ctypes.c_int)
            works = (ctypes.c_void_p * m)()
            gs.problems = ctypes.addressof(problems)
            gs.works = ctypes.addressof(works)
            keep += [problems, sense, works]
        return keep

    def run(self) -> tuple[int, float]:
        """One period from the inputs in :attr:`pos`, :attr:`sp`, :attr:`vel`,
        :attr:`vref` (if ``struct.has_vref``) and :attr:`a_hat`: how many instances
        went to the solver (0: the shortcut for all, no QP), and the largest
        constraint violation of the solved plans before the clip."""
        if self.api is not None:
            count = self._period(self._ref)
            if count < 0:
                self._raise_setup_error()
            return count, self.struct.violation if count else 0.0
        s = self.struct
        count = self._prepare(self._ref)
        if count:
            for q, group in enumerate(self.groups):
                nfail = s.groups[q].nfail
                if nfail:
                    daqp: DaqpInstances | None = group.daqp
                    assert daqp is not None
                    cols = self._fails[q][:nfail].astype(np.intp)
                    self._sols[q][:nfail] = daqp.solve(cols).T
        self._finish(self._ref)
        return count, s.violation if count else 0.0

    def _raise_setup_error(self) -> None:
        for q in range(self.struct.n_groups):
            g = self.struct.groups[q]
            if g.error_flag:
                flag, j = int(g.error_flag), int(g.error_instance)
                g.error_flag = 0
                raise ValueError(f"daqp setup of instance {j} failed with exit flag {flag}")
        raise RuntimeError("mpc kernel: a DAQP setup failed")  # pragma: no cover

    def failing(self, q: int) -> NDArray[np.int32]:
        """The instances of group ``q`` the last period handed to the solver."""
        return self._fails[q][: self.struct.groups[q].nfail].copy()

    def daqp_counts(self) -> tuple[int, int] | None:
        """DAQP iterations and failed solves since the bind (None: DAQP from Python)."""
        if self.api is None:
            return None
        gs = [self.struct.groups[q] for q in range(self.struct.n_groups)]
        return sum(int(g.iterations) for g in gs), sum(int(g.failures) for g in gs)

    def close(self) -> None:
        """Free the DAQP workspaces now (also done when the kernel is collected)."""
        self._finalizer()


def _choose_fused(lib: ctypes.CDLL, groups: list[InstanceGroup]) -> bool:
    """Whether fused multiply-adds reproduce ``np.matmul`` on the groups' products (the
    probe: generic states through each group's matrices, in the shapes of a period)."""
    fn = lib.swarmdes_mpc_product
    ptr = ctypes.c_void_p
    fn.argtypes = [ctypes.c_int, ptr, ctypes.c_int, ctypes.c_int, ptr, ctypes.c_int, ptr]
    fn.restype = None
    has_fma = lib.swarmdes_mpc_has_fma
    has_fma.restype = ctypes.c_int
    modes = [True, False] if has_fma() else [False]
    cases = []
    for group in groups:
        qp = group.qp
        nx = qp.gradient_gain.shape[1]
        x = generic_values((nx, group.m), 0.3) * np.array([3.0, 1.0, 0.3, 1.0][:nx])[:, None]
        g_rows = np.empty((group.m, qp.horizon))
        np.matmul(qp.gradient_gain, x, out=g_rows.T)  # as the NumPy path writes them
        cases += [(np.ascontiguousarray(group.free), x, group.free @ x)]
        cases += [(np.ascontiguousarray(qp.gradient_gain), x, g_rows.T.copy())]
        if not qp.plain:
            cases += [(np.ascontiguousarray(qp.velocity_offset), x, qp.velocity_offset @ x)]
    for fused in modes:
        same = True
        for a, b, want in cases:
            out = np.empty_like(want)
            b = np.ascontiguousarray(b)
            fn(int(fused), array_address(a), a.shape[0], a.shape[1], array_address(b), b.shape[1],
               array_address(out))  # fmt: skip
            same = same and bool(np.array_equal(out, want))
        if same:
            return fused
    return False
