"""The avoidance filter's QP in DAQP's dense form (:class:`~.separation.SafetyFilter`).

The problem the filter solves (docs/multi.md, the separation constraint) written as the
arrays ``daqp.solve`` takes (DAQP: Arnström, Bemporad & Axehill, IEEE TAC 67(8), 2022;
its Python interface's ``H, f, A, bupper, blower, sense``), kept between solves.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..foundation.extras import missing_extra

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover
    raise missing_extra("numpy", "sim") from _exc

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = ["FilterQP"]


#: DAQP's flags for a constraint of its initial active set, at its lower bound
#: (``DAQP_ACTIVE | DAQP_LOWER`` in DAQP's ``constants.h``).
_DAQP_ACTIVE_AT_LOWER = 3


class FilterQP:
    """The filter's QP in DAQP's dense form, in arrays reused from one solve to the next.

    The variables are ``x = (u (3N), s (P))``; DAQP minimizes ``½ xᵀHx + fᵀx`` with the
    simple bounds first (the command box, ``s >= 0``), then the rows of ``A`` (``P`` pair
    rows, then one row per half-space), every row bounded below only. ``H = 2 I``: DAQP
    sees that it is diagonal and skips its Cholesky factorization. Only what changes is
    written per solve: the pair gradients, ``-2 u_nom``, the box and the row bounds; the
    half-space rows only when the half-spaces change.
    """

    def __init__(self, n_drones: int, i_idx: NDArray[np.intp], j_idx: NDArray[np.intp]) -> None:
        nu, m = 3 * n_drones, len(i_idx)
        self.nu, self.m, self.nx = nu, m, nu + m
        self.hess = 2.0 * np.eye(self.nx)
        self.cost = np.zeros(self.nx)
        xyz = np.arange(3)
        row0 = np.arange(m)[:, None] * self.nx
        self._at_i = (row0 + 3 * i_idx[:, None] + xyz).ravel()
        self._at_j = (row0 + 3 * j_idx[:, None] + xyz).ravel()
        self._capacity = -1
        self._hs_filled: object = None
        self._grow(0)

    def _grow(self, k: int) -> None:
        """Buffers for ``k`` half-space rows (the old ones when they are large enough)."""
        if k <= self._capacity:
            return
        cap = max(k, 2 * self._capacity, 8)
        nu, m, nx = self.nu, self.m, self.nx
        self.a = np.zeros((m + cap, nx))
        self.a[np.arange(m), nu + np.arange(m)] = 1.0  # + s_ij in pair row ij
        self.lower = np.zeros(nx + m + cap)  # s >= 0 stays in place
        self.upper = np.full(nx + m + cap, np.inf)  # every row is bounded below only
        # The slacks start on their bound: DAQP's active set then begins where the
        # optimum almost always is (every slack 0) instead of adding the P bounds one
        # iteration at a time (tens of iterations instead of a handful); only the path
        # of the dual active-set method changes, not the optimum.
        self.sense = np.zeros(nx + m + cap, dtype=np.intc)
        self.sense[nu:nx] = _DAQP_ACTIVE_AT_LOWER
        self._capacity = cap
        self._hs_filled = None

    def load(
        self,
        u_nom: NDArray[np.float64],
        lo: NDArray[np.float64],
        hi: NDArray[np.float64],
        grad: NDArray[np.float64],
        lb: NDArray[np.float64],
        hs: tuple[NDArray[np.intp], NDArray[np.float64], NDArray[np.float64]],
        hs_bound: NDArray[np.float64],
        slack_weight: float,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.intc]]:
        """Write one QP; returns the ``(A, upper, lower, sense)`` views to solve with."""
        drones, normals, _offsets = hs
        k = len(drones)
        self._grow(k)
        nu, m, nx = self.nu, self.m, self.nx
        a = self.a
        np.put(a, self._at_i, grad)
        np.put(a, self._at_j, -grad)
        if self._hs_filled is not hs:  # the rows depend on the half-spaces only
            a[m : m + k, :nu] = 0.0
            row0 = (m + np.arange(k))[:, None] * nx
            np.put(a, (row0 + 3 * drones[:, None] + np.arange(3)).ravel(), -normals)
            self._hs_filled = hs
        self.cost[:nu] = -2.0 * u_nom.ravel()
        self.cost[nu:] = slack_weight
        self.lower[:nu] = lo.ravel()
        self.upper[:nu] = hi.ravel()
        self.lower[nx : nx + m] = lb
        self.lower[nx + m : nx + m + k] = hs_bound
        end = nx + m + k
        return a[: m + k], self.upper[:end], self.lower[:end], self.sense[:end]
