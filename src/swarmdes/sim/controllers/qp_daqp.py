"""The MPC's condensed QPs solved directly by DAQP, one workspace per instance.

DAQP (Arnström, Bemporad and Axehill, "A dual active-set solver for embedded quadratic
programming using recursive LDL' updates", IEEE TAC 67(8), 2022; the ``daqp`` package,
MIT) is a dual active-set solver for small dense QPs. Called through its own Python
module, not through CasADi's ``conic``, whose call machinery is most of a small
solve's cost (``swarmdes bench sim --solver qpoases`` against the default).

Each instance (drone, axis) of a group keeps its own :class:`daqp.Model`: ``setup``
factors the shared Hessian H and constraint matrix A once per instance (the API has no
way to share a factorisation between models), and every later solve only updates the
gradient and the bounds, so the model starts from that instance's previous active set
(DAQP's hot start: tests/sim/test_daqp_native.py checks that it takes fewer
iterations than a solve from scratch). A solve that does not end optimal is retried
from the empty active set; a second failure gives NaN, on which the controller falls
back to the clipped LQR.

Where the MPC's compiled period is available, it calls DAQP's C functions directly
instead (:mod:`.daqp_native`: the same calls in the same order on the same rows, so
the same plans, tests/sim/test_daqp_native.py); this class stays the path for any other
DAQP release and without gcc.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ...foundation.extras import missing_extra, require
from .qp import CondensedQP

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover - exercised by monkeypatched imports
    raise missing_extra("numpy", "sim") from _exc

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = ["DEFAULT_SETTINGS", "DaqpInstances", "daqp_available"]

#: Settings of the models (:attr:`daqp.Model.settings`) unless
#: :attr:`~swarmdes.sim.controllers.mpc.MPCConfig.solver_options` says otherwise: a primal
#: tolerance of 1e-9 m/s^2 rather than DAQP's 1e-6, so that a constraint violated by less
#: than a micro-unit is still activated and the plan matches qpOASES's to 1e-6.
DEFAULT_SETTINGS: dict[str, Any] = {"primal_tol": 1e-9}


def daqp_available() -> bool:
    """True if the ``daqp`` package can be imported."""
    try:
        require("daqp", "sim")
    except ImportError:
        return False
    return True


class DaqpInstances:
    """The QPs ``min 1/2 u'Hu + g'u, lbx <= u <= ubx, lba <= A u <= uba`` of ``m``
    instances sharing H and A (of ``qp``). Instance j's data are row j of ``gradients``
    (m, horizon) and of ``upper``, ``lower`` (m, 2 horizon: the box bounds, then the
    speed rows); the caller writes them in place before :meth:`solve`, which hands the
    rows to DAQP without a copy. Each workspace is set up on its instance's first solve.
    """

    def __init__(
        self,
        qp: CondensedQP,
        gradients: NDArray[np.float64],
        upper: NDArray[np.float64],
        lower: NDArray[np.float64],
        settings: dict[str, Any] | None = None,
    ) -> None:
        self._daqp = require("daqp", "sim")
        self.horizon = n = qp.horizon
        m = int(gradients.shape[0])
        if gradients.shape != (m, n) or upper.shape != (m, 2 * n) or lower.shape != (m, 2 * n):
            raise ValueError(
                f"daqp instances: rows {gradients.shape}, {upper.shape}, {lower.shape} "
                f"must be (m, {n}), (m, {2 * n}), (m, {2 * n})"
            )
        for rows in (gradients, upper, lower):
            if not rows.flags.c_contiguous or rows.dtype != np.float64:
                raise ValueError("daqp instances: the rows must be C-contiguous float64")
        self.hessian = np.ascontiguousarray(qp.hessian, dtype=np.float64)
        self.constraint = np.ascontiguousarray(qp.constraint, dtype=np.float64)
        self.gradients, self.upper, self.lower = gradients, upper, lower
        self.settings = {**DEFAULT_SETTINGS, **(settings or {})}
        self.models: list[Any] = [None] * m
        self.iterations = 0  # DAQP iterations over all solves (a measure of the hot start)
        self.failures = 0  # solves that did not end optimal, even from scratch

    def _setup(self, j: int) -> Any:
        model = self._daqp.Model()
        model.settings = self.settings
        flag, _ = model.setup(
            self.hessian, self.gradients[j], self.constraint, self.upper[j], self.lower[j]
        )
        if flag < 0:
            raise ValueError(f"daqp setup of instance {j} failed with exit flag {flag}")
        self.models[j] = model
        return model

    def solve(self, cols: NDArray[np.intp]) -> NDArray[np.float64]:
        """The optimal plans (horizon, len(cols)) of the instances ``cols`` for their
        current rows; a column is NaN where DAQP found no optimum."""
        out = np.empty((self.horizon, len(cols)))
        for i, j in enumerate(cols.tolist()):
            model = self.models[j]
            if model is None:
                model = self._setup(j)
            else:
                model.update(f=self.gradients[j], bupper=self.upper[j], blower=self.lower[j])
            x, _, flag, info = model.solve()
            self.iterations += info["iterations"]
            if flag < 1:  # hot start gone wrong (cycling, iteration limit): from scratch
                model = self._setup(j)
                x, _, flag, info = model.solve()
                self.iterations += info["iterations"]
            if flag < 1:
                self.failures += 1
                out[:, i] = np.nan
            else:
                out[:, i] = x
        return out
