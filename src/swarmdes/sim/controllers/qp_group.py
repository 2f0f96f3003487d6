"""The instances (drone, axis) of the MPC that share one condensed QP, with their bounds.

:class:`InstanceGroup` holds what a period needs beyond the condensed QP of
:mod:`.qp`: the acceleration box and speed limit of each instance broadcast over the
horizon, the shortcut's test in one product (the unconstrained plan and the
velocities it leads to, against a box), the reachable velocity changes that relax
the speed rows, and the rows DAQP reads. Both the NumPy path of
:class:`~swarmdes.sim.controllers.mpc.MPCController` and its compiled period
(:mod:`.mpc_native`) read them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ...foundation.extras import missing_extra
from .qp import CondensedQP

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover - exercised by monkeypatched imports
    raise missing_extra("numpy", "sim") from _exc

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from .qp_daqp import DaqpInstances

__all__ = ["InstanceGroup"]


class InstanceGroup:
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
        self.all_cols = np.arange(self.m)
        self.daqp: DaqpInstances | None = None  # the direct DAQP solver, per reset
        self.plan = np.zeros((n, self.m))
        self.lower, self.upper = lower, upper
        self.lbx = np.tile(lower, (n, 1))
        self.ubx = np.tile(upper, (n, 1))
        self.vmax = vmax
        steps = np.arange(1, n + 1, dtype=float)[:, None] * qp.dt
        self.dv_lo = steps * self.lbx[0]  # fastest possible velocity change after k steps
        self.dv_hi = steps * self.ubx[0]
        self.reach_lo = qp.constraint @ self.lbx  # the same through the lag
        self.reach_hi = qp.constraint @ self.ubx
        # The shortcut's test in one product: y = free @ x stacks the unconstrained plan
        # u* = K x and the velocities v_k = (A u* + D x)_k + v_0 it leads to, and the
        # constraints are |y - centre| <= radius (acceleration box, unrelaxed speed box).
        speed = qp.velocity_gain.copy()
        speed[:, 1] += 1.0  # + v_0 (x row 1)
        self.free = np.vstack([qp.gain, speed])
        self.centre = np.vstack([0.5 * (self.lbx + self.ubx), np.zeros((n, self.m))])
        self.radius = np.vstack([0.5 * (self.ubx - self.lbx), np.tile(vmax, (n, 1))]) + 1e-9
        self.neg_vmax = -vmax
        # The QP data of each instance as one contiguous row, as DAQP reads it (bounds:
        # the box, set here once, then the speed rows); g, lba, uba are (horizon, m)
        # views into them, written in place at each solve.
        self.rows_g = np.zeros((self.m, n))
        self.rows_upper = np.hstack([self.ubx.T, np.zeros((self.m, n))])
        self.rows_lower = np.hstack([self.lbx.T, np.zeros((self.m, n))])
        self.g = self.rows_g.T
        self.uba = self.rows_upper[:, n:].T
        self.lba = self.rows_lower[:, n:].T
