"""The separation monitor of a hybrid run.

At every sensing instant it measures every pair of drones: the Euclidean distance and
the separation ratio of the axis-aligned ellipsoid metric (semi-axes
``separation_horizontal_m`` and ``separation_vertical_m``; ratio >= 1 means neither
drone is inside the other's ellipsoid, docs/multi.md). A pair whose ratio falls below
one is recorded as a ``separation`` violation, naming the pair, the time and the
distance, once per breach (a pair that separates and closes in again is a new one).

The instants are measured in batches: :meth:`SeparationMonitor.check` keeps a copy of
the positions, and up to :data:`BATCH` instants are measured together, in a few NumPy
calls on arrays of (instants, pairs, 3), where measuring each instant alone costs its
dozen calls' dispatch. Nothing is lost by waiting: the measurement changes no flight,
only what is recorded, and every record is made in order. The run
(:class:`~swarmdes.sim.swarm.SwarmRun`) measures the pending instants before it
records any other violation and before its list of violations is read, and
:attr:`SeparationMonitor.min_distance` and :attr:`~SeparationMonitor.min_ratio` do so
before they answer; so the violations, their order and the least values are those of
measuring each instant at once (tests/sim/test_monitor.py).
"""

from __future__ import annotations

import math
from typing import Any

from ..foundation.errors import ModelError
from ..foundation.extras import missing_extra
from .scenario import ScenarioSpec
from .swarm import SwarmRun

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover
    raise missing_extra("numpy", "sim") from _exc

__all__ = ["SeparationMonitor", "BATCH"]

#: Sensing instants measured together at most (128: 2.7 s at the default 48 Hz; the
#: per-call cost of NumPy is then a fraction of a microsecond per instant).
BATCH = 128
#: The batch is cut so that one flush's arrays hold at most this many pair distances
#: (a large swarm has many pairs per instant; its batches are shorter).
BATCH_PAIRS = 1 << 14


class SeparationMonitor:
    """Least distance and least ratio seen so far, and breach violations.

    ``batch``: how many instants are measured together at most (1: each at once).
    """

    def __init__(self, run: SwarmRun, spec: ScenarioSpec, batch: int = BATCH) -> None:
        if isinstance(batch, bool) or not isinstance(batch, int) or batch < 1:
            raise ModelError(f"separation monitor: batch={batch!r} must be a positive integer")
        self.run = run
        self._min_distance = math.inf
        self._min_ratio = math.inf
        h, v = float(spec.separation_horizontal_m), float(spec.separation_vertical_m)
        self._axes = (h, h, v)
        self._breached: set[tuple[int, int]] = set()
        # The pairs i < j as index arrays: one row per pair rather than the full N x N
        # matrices.
        self._i, self._j = np.triu_indices(spec.drones, 1)
        batch = max(1, min(batch, BATCH_PAIRS // max(1, len(self._i))))
        self._positions = np.empty((batch, spec.drones, 3))
        self._times: list[float] = []
        self._batch = batch
        run.pending_checks = self.flush

    @property
    def min_distance(self) -> float:
        """The least distance between two drones over the instants checked (m)."""
        self.flush()
        return self._min_distance

    @property
    def min_ratio(self) -> float:
        """The least separation ratio over the instants checked."""
        self.flush()
        return self._min_ratio

    def check(self, t: float, pos: Any) -> None:
        """Measure the positions ``pos`` (N, 3) of instant ``t`` (by the next
        :meth:`flush` at the latest)."""
        if len(pos) < 2:
            return
        times = self._times
        self._positions[len(times)] = pos
        times.append(t)
        if len(times) == self._batch:
            self.flush()

    def flush(self) -> None:
        """Measure every pending instant, in order."""
        times = self._times
        if not times:
            return
        k = len(times)
        self._times = []
        # (3, N, k): one row of k instants per drone and axis, so that each step below
        # is one call on (pairs, k) arrays. The squares are summed x, y, then z, the
        # order in which NumPy sums a row of three (bitwise the per-instant sums).
        x, y, z = np.ascontiguousarray(self._positions[:k].transpose(2, 1, 0))
        i, j = self._i, self._j
        dx, dy, dz = x[i] - x[j], y[i] - y[j], z[i] - z[j]
        dist2 = (dx * dx + dy * dy) + dz * dz
        sx, sy, sz = self._axes
        qx, qy, qz = dx / sx, dy / sy, dz / sz
        ratio2 = (qx * qx + qy * qy) + qz * qz
        least_dist2 = dist2.min(axis=0)
        least_ratio2 = ratio2.min(axis=0)
        # sqrt is monotonic and correctly rounded: sqrt of the least square is the least
        # of the square roots. An instant with a NaN is passed over, as min() passed
        # over its NaN when each instant was measured alone (fmin skips NaNs).
        self._min_distance = min(self._min_distance, math.sqrt(np.fmin.reduce(least_dist2)))
        self._min_ratio = min(self._min_ratio, math.sqrt(np.fmin.reduce(least_ratio2)))
        if not self._breached and not bool(np.any(least_ratio2 < 1.0)):
            return  # no pair inside, none was: nothing to record or forget
        for b in range(k):
            if least_ratio2[b] >= 1.0 and not self._breached:
                continue
            self._record(times[b], dist2[:, b], ratio2[:, b])

    def _record(self, t: float, dist2: Any, ratio2: Any) -> None:
        # (the ratio itself against 1, as a pair whose square lies 1 ulp under 1 has
        # the ratio 1.0 and is not inside)
        inside = np.flatnonzero(np.sqrt(ratio2) < 1.0)
        now = {(int(self._i[k]), int(self._j[k])) for k in inside}
        for i, j in sorted(now - self._breached):
            k = int(np.flatnonzero((self._i == i) & (self._j == j))[0])
            self.run.violation(
                t,
                i,
                "separation",
                f"drones {i} and {j} at {math.sqrt(float(dist2[k])):.3f} m "
                f"(ellipsoid ratio {math.sqrt(float(ratio2[k])):.3f})",
            )
        self._breached = now
