"""The separation monitor of a hybrid run.

At every sensing instant it measures every pair of drones: the Euclidean distance and
the separation ratio of the axis-aligned ellipsoid metric (semi-axes
``separation_horizontal_m`` and ``separation_vertical_m``; ratio >= 1 means neither
drone is inside the other's ellipsoid, docs/multi.md). A pair whose ratio falls below
one is recorded as a ``separation`` violation, naming the pair, the time and the
distance, once per breach (a pair that separates and closes in again is a new one).
"""

from __future__ import annotations

import math
from typing import Any

from ..foundation.extras import missing_extra
from .scenario import ScenarioSpec
from .swarm import SwarmRun

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover
    raise missing_extra("numpy", "sim") from _exc

__all__ = ["SeparationMonitor"]


class SeparationMonitor:
    """Least distance and least ratio seen so far, and breach violations."""

    def __init__(self, run: SwarmRun, spec: ScenarioSpec) -> None:
        self.run = run
        self.min_distance = math.inf
        self.min_ratio = math.inf
        self._scale = np.array(
            [spec.separation_horizontal_m, spec.separation_horizontal_m, spec.separation_vertical_m]
        )
        self._breached: set[tuple[int, int]] = set()
        # The pairs i < j as index arrays: one row per pair rather than the full N x N
        # matrices (a 240 Hz run checks at every sensing instant).
        self._i, self._j = np.triu_indices(spec.drones, 1)

    def check(self, t: float, pos: Any) -> None:
        if len(pos) < 2:
            return
        diff = pos[self._i] - pos[self._j]
        dist2 = (diff**2).sum(axis=1)
        ratio2 = ((diff / self._scale) ** 2).sum(axis=1)
        # sqrt is monotonic and correctly rounded: sqrt of the least square is the least
        # of the square roots.
        self.min_distance = min(self.min_distance, math.sqrt(float(dist2.min())))
        least = float(ratio2.min())
        self.min_ratio = min(self.min_ratio, math.sqrt(least))
        if least >= 1.0 and not self._breached:
            return  # no pair inside, none was: nothing to record or forget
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
