"""The MPC's condensed QPs solved through a CasADi conic plugin (qpOASES, OSQP, ...).

:func:`casadi.conic` is built once per group and batch size. The instances of a call
are batched into one CasADi function: with ``batch="instances"`` (default) each
instance keeps its own solver memory, so qpOASES hot-starts from the previous active
set of *that* drone and axis and OSQP is warm-started from the shifted previous plan;
``map`` maps one solver over the instances, ``block`` solves one block-diagonal QP.
A call solving only some instances pads them to a power of two with trivial QPs, so
that few functions are ever built. CasADi is imported by :func:`casadi_conic` only,
i.e. only when a CasADi plugin is chosen.
"""

from __future__ import annotations

import contextlib
from typing import TYPE_CHECKING, Any

from ...foundation.extras import missing_extra, require
from ...foundation.native_output import silenced_stdout
from ..crazyflie import ParameterError
from .qp import CondensedQP

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover - exercised by monkeypatched imports
    raise missing_extra("numpy", "sim") from _exc

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = ["DEFAULT_OPTIONS", "CasadiInstances", "casadi_conic"]

#: Options of the plugins unless ``MPCConfig.solver_options`` says otherwise: quiet,
#: no exception on a failed solve (the controller falls back to the clipped LQR), and
#: OSQP's tolerances tightened to 1e-6 so that its plans agree with the active-set ones.
DEFAULT_OPTIONS: dict[str, dict[str, Any]] = {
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


def casadi_conic(plugin: str) -> Any:
    """The ``casadi`` module (imported now), after checking that ``plugin`` is one of its
    conic plugins (else :class:`ParameterError` naming it)."""
    ca = require("casadi", "sim")
    if not ca.has_conic(plugin):
        raise ParameterError(f"mpc solver={plugin!r} is not a CasADi conic plugin")
    return ca


class CasadiInstances:
    """The QPs of one group (``qp``, named ``tag``) through CasADi conic ``plugin``,
    batched as ``batch`` says; ``options`` are merged over :data:`DEFAULT_OPTIONS`.

    Its functions depend on the batch size only, so one object serves every reset.
    """

    def __init__(
        self, qp: CondensedQP, tag: str, plugin: str, batch: str, options: dict[str, Any]
    ) -> None:
        self._ca = casadi_conic(plugin)
        self.qp = qp
        self.tag = tag
        self.plugin = plugin
        self.batch = batch
        self.options = {**DEFAULT_OPTIONS.get(plugin, {"error_on_fail": False}), **options}
        self.functions: dict[int, Any] = {}

    def function(self, m: int) -> Any:
        """CasADi function of the stacked (g, lba, uba, lbx, ubx, x0) -> U: one (6 horizon,
        m) input, U (horizon, m); built once per m. One input rather than six: each NumPy
        argument costs CasADi a conversion of its own, most of a small solve's call."""
        if m in self.functions:
            return self.functions[m]
        ca = self._ca
        n = self.qp.horizon
        h_dm = ca.DM(self.qp.hessian)
        a_dm = ca.sparsify(ca.DM(self.qp.constraint))
        opts = self.options
        quiet = silenced_stdout if self.plugin == "qpoases" else contextlib.nullcontext
        stacked = ca.MX.sym("qp", 6 * n, m)
        args = [stacked[k * n : (k + 1) * n, :] for k in range(6)]
        g, lba, uba, lbx, ubx, x0 = args
        tag = self.tag
        with quiet():
            if self.batch == "block":
                hb = ca.diagcat(*([ca.sparsify(h_dm)] * m))
                ab = ca.diagcat(*([a_dm] * m))
                solver = ca.conic(
                    f"mpc{tag}_block", self.plugin, {"h": hb.sparsity(), "a": ab.sparsity()}, opts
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
                if self.batch == "map":
                    solver = ca.conic(f"mpc{tag}_axis", self.plugin, struct, opts)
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
                        solver = ca.conic(f"mpc{tag}_{i}", self.plugin, struct, opts)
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
        self.functions[m] = fn
        return fn

    def solve_all(
        self,
        g: NDArray[np.float64],
        lba: NDArray[np.float64],
        uba: NDArray[np.float64],
        lbx: NDArray[np.float64],
        ubx: NDArray[np.float64],
        warm: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """The plans (horizon, m) of every instance (the columns of the arguments)."""
        fn = self.function(int(g.shape[1]))
        return np.asarray(fn(np.vstack([g, lba, uba, lbx, ubx, warm])))

    def solve_columns(
        self,
        cols: NDArray[np.intp],
        g: NDArray[np.float64],
        lba: NDArray[np.float64],
        uba: NDArray[np.float64],
        lbx: NDArray[np.float64],
        ubx: NDArray[np.float64],
        warm: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """The plans (horizon, len(cols)) of the instances ``cols`` only, padded to a
        power of two with trivial QPs: log2(3N) functions (each about a millisecond of
        set-up) instead of 3N."""
        k = int(cols.size)
        size = 1 << (k - 1).bit_length()
        fn = self.function(size)
        n = self.qp.horizon
        pad = size - k

        def take(a: NDArray[np.float64], fill: float) -> NDArray[np.float64]:
            part = a[:, cols]
            return part if not pad else np.hstack([part, np.full((n, pad), fill)])

        stacked = np.vstack(
            [
                take(g, 0.0),
                take(lba, -1.0),
                take(uba, 1.0),
                take(lbx, -1.0),
                take(ubx, 1.0),
                take(warm, 0.0),
            ]
        )
        out = np.asarray(fn(stacked))
        return out[:, :k]
