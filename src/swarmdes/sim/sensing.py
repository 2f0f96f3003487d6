"""The lost drone's plant part in primary recovery: what its flight senses, and where
it flies next (docs/simulation.md, the loop).

One home for the rules, used by the hybrid loop's lost drone
(:class:`swarmdes.sim.lost.LostDroneAgent`) and by the environments' kinematic backend
(:mod:`swarmdes.envs.kinematic`), so that both sense the same events at the same
places. In order: a crossing of the current zone's border (sensed a hysteresis past
it, in every phase: a drift across a border is an event too); in the OR's border
state, the re-entry at its depth; then the phase's own event: at the roaming marker
the next search the scan state asks for, if enabled; at ``border_detect_m`` from the
searched border its border event; at the border the enabled move (fly to the
neighbour's centre), else the enabled return.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Collection
from typing import TYPE_CHECKING

from ..mission.compass import (
    DIRECTION_VECTORS,
    DIRECTIONS,
    NFZ_STATE,
    RETURN_NAME,
    border_name,
    border_state,
    move_name,
    next_scan_direction,
    opposite,
    or_state,
    reentry_name,
    search_name,
)
from .geometry import Geometry

if TYPE_CHECKING:
    from ..mission.grid import MapSpec
    from .scenario import ScenarioSpec

__all__ = ["PrimarySensing", "MOVE_NAMES"]

#: The outer moves ``m_n``, ``m_e``, ... (a sensed crossing).
MOVE_NAMES: frozenset[str] = frozenset(move_name(d) for d in DIRECTIONS)

Point = tuple[float, float]


class PrimarySensing:
    """The sensing state of one lost drone: its zone, phase, searched direction and
    target. ``settings`` supplies the distances (``hysteresis_m``, ``reentry_depth_m``,
    ``arrive_tol_m``, ``border_detect_m``, ``zone_size_m``); ``on_target`` is told every
    new target (the flight's setpoint)."""

    def __init__(
        self,
        geo: Geometry,
        map_spec: MapSpec,
        settings: ScenarioSpec,
        start: int,
        on_target: Callable[[Point], None] | None = None,
    ) -> None:
        self.geo = geo
        self.map = map_spec
        self.settings = settings
        self.on_target = on_target
        self.zone = start
        self.phase = "roam"
        self.direction: str | None = None
        self.target: Point = geo.centre(start)
        self.b_or = border_state(map_spec.or_zone)
        self.the_or = or_state(map_spec.or_zone)
        self.reentry = reentry_name(map_spec.or_zone)
        # The G_M states in which no zone crossing is sensed (asked at every instant).
        self._no_crossing = frozenset((self.b_or, self.the_or, NFZ_STATE))

    def go(self, target: Point, phase: str) -> None:
        self.target = target
        self.phase = phase
        if self.on_target is not None:
            self.on_target(target)

    def sense(
        self,
        x: float,
        y: float,
        outer: tuple[str, ...],
        enabled: Callable[[], Collection[str]],
    ) -> str | None:
        """The event the flight senses at (x, y), if any, after updating the next
        target. ``outer`` is the plant's (G_M, G_E, G_D) state; ``enabled()`` the events
        the drone's supervisor enables (asked only when a phase needs it)."""
        geo, fs = self.geo, self.settings
        gm, ge, gd = outer
        if gm not in self._no_crossing:
            d = geo.crossed(self.zone, x, y, fs.hysteresis_m)
            if d is not None:
                nb = self.map.neighbour(self.zone, d)
                if nb is not None:
                    self.zone = nb
                    if nb == self.map.or_zone:
                        # Head for the OR interior; b<OR> fires at the re-entry depth.
                        self.go(geo.border_point(nb, opposite(d), fs.reentry_depth_m * 2), "enter")
                    else:
                        self.go(geo.centre(nb), "enter")
                return move_name(d)
        if gm == self.b_or:
            if geo.depth_inside(self.map.or_zone, x, y) >= fs.reentry_depth_m:
                return self.reentry
            return None
        if self.phase in ("roam", "enter", "return"):
            tx, ty = self.target  # Geometry.distance((x, y), target), inlined
            if math.hypot(x - tx, y - ty) > fs.arrive_tol_m:
                return None
            self.phase = "roam"
            d = next_scan_direction(gd) if ge == "R" else None
            if d is not None and search_name(d) in enabled():
                self.direction = d
                self.go(geo.border_point(self.zone, d, fs.border_detect_m * 0.5), "search")
                return search_name(d)
            return None
        d = self.direction
        assert d is not None
        if self.phase == "search":
            if geo.border_distance(self.zone, d, x, y) <= fs.border_detect_m:
                self.phase = "border"
                return border_name(d)
            return None
        if self.phase == "border":
            gamma = enabled()
            if move_name(d) in gamma:
                cx, cy = geo.centre(self.zone)
                ux, uy = DIRECTION_VECTORS[d]
                size = fs.zone_size_m
                # The neighbour's centre (also off the grid: the supervisor allowed it).
                self.go((cx + ux * size, cy + uy * size), "cross")
            elif RETURN_NAME in gamma:
                self.go(geo.centre(self.zone), "return")
                return RETURN_NAME
            # otherwise: nothing enabled, hover at the border (stall)
        return None  # crossing: the crossing check above senses it
