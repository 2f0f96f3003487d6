"""Metric geometry of the grid map and the event sensing shared by every backend.

Every event of the continuous layer is a function of positions, computed here once
for both backends (docs/design.md, the continuous layer): zone membership, border
found (``b_*``), zone crossing (the observed ``m_*``), re-entry into the OR
(``b<OR>``), sub-zone signals (``g_*``) and swarm in range. Crossings use hysteresis
so that a drone hovering on a border does not chatter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..mission.compass import DIRECTION_VECTORS, DIRECTIONS, SUBZONE_QUADRANTS
from ..mission.grid import MapSpec

__all__ = ["Geometry"]

_QUADRANT_SUBZONE = {q: sub for sub, q in SUBZONE_QUADRANTS.items()}

#: (direction, u_x, u_y) in the order :meth:`Geometry.crossed` tries them.
_DIRECTION_ROWS = tuple((d, *DIRECTION_VECTORS[d]) for d in DIRECTIONS)


@dataclass(frozen=True)
class Geometry:
    """Zone (row, col) spans x in [col*S, (col+1)*S], y in [(rows-1-row)*S, (rows-row)*S]."""

    map: MapSpec
    zone_size: float
    altitude: float
    # Every zone's centre, computed once: sensing asks for them thousands of times a run.
    _centres: dict[int, tuple[float, float]] = field(
        init=False, repr=False, compare=False, default_factory=dict
    )
    # The grid's extent, half a zone and the OR's centre, likewise (the sensing of every
    # drone at every instant reads them; each is the expression its method computed).
    _extent: tuple[float, float, float, int, int] = field(
        init=False, repr=False, compare=False, default=(0.0, 0.0, 0.0, 0, 0)
    )
    _or_centre: tuple[float, float] = field(
        init=False, repr=False, compare=False, default=(0.0, 0.0)
    )

    def __post_init__(self) -> None:
        for zone in self.map.zones:
            self._centres[zone] = self._centre(zone)
        m, s = self.map, self.zone_size
        object.__setattr__(self, "_extent", (m.cols * s, m.rows * s, s / 2, m.rows, m.cols))
        object.__setattr__(self, "_or_centre", self.centre(m.or_zone))

    @property
    def width(self) -> float:
        return self._extent[0]

    @property
    def height(self) -> float:
        return self._extent[1]

    def centre(self, zone: int) -> tuple[float, float]:
        """The centre of ``zone``; a number that is no zone of the map is a ModelError."""
        if type(zone) is int:  # not a bool: True would find zone 1
            known = self._centres.get(zone)
            if known is not None:
                return known
        return self._centre(zone)

    def _centre(self, zone: int) -> tuple[float, float]:
        row, col = self.map.cell(zone)
        s = self.zone_size
        return (col + 0.5) * s, (self.map.rows - row - 0.5) * s

    def zone_at(self, x: float, y: float) -> int | None:
        """The zone holding (x, y), ``None`` outside the grid (the NFZ)."""
        width, height, _, rows, cols = self._extent
        if not (0.0 <= x < width and 0.0 < y <= height):
            return None
        col = int(x // self.zone_size)
        row = int((height - y) // self.zone_size)
        # MapSpec.zone_at, inlined (a rounding at the far edges may still land off it)
        if 0 <= row < rows and 0 <= col < cols:
            return cols * row + col + 1
        return None

    def border_distance(self, zone: int, d: str, x: float, y: float) -> float:
        """Signed distance from (x, y) to border ``d`` of ``zone`` (positive inside)."""
        cx, cy = self.centre(zone)
        ux, uy = DIRECTION_VECTORS[d]
        return self._extent[2] - ((x - cx) * ux + (y - cy) * uy)

    def border_point(self, zone: int, d: str, inset: float) -> tuple[float, float]:
        cx, cy = self.centre(zone)
        ux, uy = DIRECTION_VECTORS[d]
        k = self.zone_size / 2 - inset
        return cx + k * ux, cy + k * uy

    def crossed(self, zone: int, x: float, y: float, hysteresis: float) -> str | None:
        """The border of ``zone`` the point is past by more than ``hysteresis``, if any."""
        # border_distance for each direction in turn, its expression unchanged
        cx, cy = self.centre(zone)
        dx, dy = x - cx, y - cy
        half = self._extent[2]
        for d, ux, uy in _DIRECTION_ROWS:
            if half - (dx * ux + dy * uy) < -hysteresis:
                return d
        return None

    def depth_inside(self, zone: int, x: float, y: float) -> float:
        """Distance to the nearest border of ``zone`` (negative if outside)."""
        cx, cy = self.centre(zone)
        dx, dy = x - cx, y - cy
        half = self._extent[2]
        return min(half - (dx * ux + dy * uy) for _, ux, uy in _DIRECTION_ROWS)

    def subzone_centre(self, sub: str) -> tuple[float, float]:
        cx, cy = self._or_centre
        q = self.zone_size / 4
        ox, oy = SUBZONE_QUADRANTS[sub]
        return cx + ox * q, cy + oy * q

    def subzone_at(self, x: float, y: float) -> str:
        cx, cy = self._or_centre
        quadrant = (1 if x >= cx else -1, 1 if y >= cy else -1)
        return _QUADRANT_SUBZONE[quadrant]

    def nfz_direction(self, x: float, y: float) -> tuple[float, float]:
        """Unit vector toward the nearest edge of the grid (where the NFZ begins)."""
        gaps = {"w": x, "e": self.width - x, "s": y, "n": self.height - y}
        d = min(gaps, key=gaps.__getitem__)
        return DIRECTION_VECTORS[d]

    @staticmethod
    def distance(a: tuple[float, float], b: tuple[float, float]) -> float:
        return math.hypot(a[0] - b[0], a[1] - b[1])
