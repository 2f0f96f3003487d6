"""Collision avoidance in the hybrid loop: the CBF safety filter, fed by the run.

Every control step the position controller's acceleration commands for all drones go
through one :class:`~swarmdes.sim.separation.SafetyFilter` QP (docs/multi.md, the
separation constraint): the commands change as little as possible so that every pair
keeps its ellipsoid separation. The filter must never push a drone across a border
its supervisor has not enabled, since an unmodelled crossing would void the discrete
proof. So each drone also gets hard half-space constraints, refreshed at every
sensing instant:

* a lost drone in PRIMARY stays inside its zone, short of its border, except across
  the one border its supervisor let it cross;
* a drone in the OR (patrolling, regrouping or coming down into its slot) stays in
  its sub-zone unless it is flying an inner move, and never leaves the OR.

Where the pair constraints and the half-spaces cannot both hold, the half-spaces win
(the pair constraints have slack): the drone waits at the border instead.

The filter reasons with the accelerations the plant will realize. Each step's command
box is narrowed to what keeps every velocity inside the controller's speed box over
one control period (``(±v_max - v) / dt``); on a plant that clips the speed itself
(the kinematic one) the nominal commands are also checked as clipped. Without this a
drone flying at its speed limit counts, for the filter, on an acceleration it cannot
have: a drone following it at the same limit then closes in (a breach to 0.98 of the
ellipsoid was found so, docs/multi.md).
"""

from __future__ import annotations

import operator
from typing import TYPE_CHECKING, Any

from ..foundation.extras import missing_extra
from ..mission.compass import DIRECTION_VECTORS, DIRECTIONS
from .avoidance_kernel import SafeCheck, safe_check
from .separation import Ellipsoid, Halfspace, SafetyFilter

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover
    raise missing_extra("numpy", "sim") from _exc

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from .controllers.state import SwarmState
    from .lost import LostDroneAgent
    from .swarm import DroneAgent, SwarmRun

__all__ = ["Avoidance"]

#: How far short of a border (a zone's or a sub-zone's) the filter keeps a drone (m).
_MARGIN = 0.02

#: The sides of the boxes built so far, by ``(drone, centre, reach)``, for every run of
#: the process (a campaign builds the same ones run after run); cleared past the bound.
_SQUARES: dict[tuple[Any, ...], dict[str, Halfspace]] = {}
_SQUARES_MAX = 4096

#: A drone's sub-zone state (what its box in the OR depends on).
_SUB_STATE = operator.attrgetter("subzone", "pending_move")


class Avoidance:
    """The acceleration filter of one run (a callable the controller applies)."""

    # refresh's own state, set on its first call: the drones never lost and the lost
    # ones, and the discrete state their boxes were last built from.
    _refresh_plan: tuple[list[DroneAgent], list[DroneAgent]] | None = None
    _refresh_state: tuple[Any, ...] | None = None

    def __init__(self, run: SwarmRun, agents: list[LostDroneAgent]) -> None:
        spec = run.spec
        controller = run.backend.controller
        self.run = run
        self.agents = {a.i: a for a in agents}
        self.filter = SafetyFilter(
            spec.drones,
            Ellipsoid(spec.separation_horizontal_m, spec.separation_vertical_m),
            "acceleration",
            lower=controller.accel_lower,
            upper=controller.accel_upper,
        )
        self.halfspaces: list[Halfspace] = []
        self.waits = 0  # control steps on which the filter changed the commands
        self.checks = 0
        # The exact feasibility test of the nominal commands, vectorized over
        # precomputed pair indices: the QP is built only when a constraint is violated.
        n = spec.drones
        i_idx, j_idx = np.triu_indices(n, 1)
        self._i, self._j = i_idx, j_idx
        self._w = self.filter.ellipsoid.inverse_squares
        self._alpha = self.filter.alpha
        self._h0 = (1.0 + self.filter.margin) ** 2
        self._lo = np.tile(np.asarray(controller.accel_lower, float), (n, 1))
        self._hi = np.tile(np.asarray(controller.accel_upper, float), (n, 1))
        self._v_max = np.tile(np.asarray(controller.speed_limit, float), (n, 1))
        self._period = float(controller.dt)
        self._clips_speed = bool(run.backend.clips_speed)
        self._hs_drone = np.zeros(0, dtype=np.int64)
        self._hs_normal = np.zeros((0, 3))
        self._hs_offset = np.zeros(0)
        self._kernel = safe_check(
            self._lo, self._hi, self._v_max, self._period, self._clips_speed,
            self._w, self._alpha, self._h0,
        )  # fmt: skip
        # the half-space arrays the compiled check points at (refresh replaces them)
        self._kernel_offsets: Any = None
        self._boxes: dict[tuple[Any, ...], list[Halfspace]] = {}
        self._refresh_key: tuple[Any, ...] | None = None

    # -- the half-spaces -----------------------------------------------------------------

    @staticmethod
    def _square(
        i: int, centre: tuple[float, float], reach: float, open_side: str | None
    ) -> list[Halfspace]:
        """Drone ``i`` within ``reach`` of ``centre`` on every side but ``open_side``.

        The four sides are a pure function of ``(i, centre, reach)``, and a
        :class:`Halfspace` is immutable: they are built once per process
        (``_SQUARES``) and shared by the boxes that leave different sides open and by
        every run."""
        key = (i, centre, reach)
        sides = _SQUARES.get(key)
        if sides is None:
            cx, cy = centre
            sides = {}
            for d in DIRECTIONS:
                ux, uy = DIRECTION_VECTORS[d]
                sides[d] = Halfspace(i, (ux, uy, 0.0), ux * cx + uy * cy + reach)
            if len(_SQUARES) >= _SQUARES_MAX:
                _SQUARES.clear()
            _SQUARES[key] = sides
        return [sides[d] for d in DIRECTIONS if d != open_side]

    def _zone_box(self, i: int, zone: int, open_side: str | None) -> list[Halfspace]:
        # Short of the border itself, not of the sensed crossing (which lies a
        # hysteresis beyond it): the run monitor counts an entry into an unsafe zone
        # where the drone is, and the filter must never push a drone into one.
        reach = self.run.spec.zone_size_m / 2 - _MARGIN
        return self._square(i, self.run.geo.centre(zone), reach, open_side)

    def _subzone_box(self, i: int, sub: str, moving: str | None) -> list[Halfspace]:
        # Short of the line toward another sub-zone (a crossing is an inner move) and
        # short of the OR's own border (as a zone's box, above).
        reach = self.run.spec.zone_size_m / 4 - _MARGIN
        return self._square(i, self.run.geo.subzone_centre(sub), reach, moving)

    def _box_key(self, drone: DroneAgent) -> tuple[Any, ...] | None:
        """What drone ``drone``'s box depends on (``None``: no box)."""
        agent = self.agents.get(drone.i)
        if agent is not None and agent.faulted and drone.ctrl.mode in ("PRIMARY", "STALL"):
            gm = drone.outer[0] if drone.outer else ""
            if gm in (agent.b_or, agent.the_or):
                return None  # re-entering the OR: the next mode's box takes over
            return ("zone", drone.i, agent.zone, agent.crossing())
        return ("sub", drone.i, drone.subzone, drone.pending_move)

    def refresh(self) -> None:
        """Recompute every drone's half-spaces from the run's current discrete state.

        A box depends only on the drone, its zone or sub-zone and the side left open
        (the geometry is fixed), so boxes are cached by that key, and nothing is
        rebuilt while no drone's key changes (most sensing instants). The drones that
        are never lost have the key ``(sub-zone, inner move)`` read in one pass; the
        lost drones' keys are computed in full.
        """
        plan = self._refresh_plan
        if plan is None:
            drones = self.run.drones
            plain = [d for d in drones if d.i not in self.agents]
            lost = [d for d in drones if d.i in self.agents]
            plan = self._refresh_plan = (plain, lost)
        plain, lost = plan
        state = (tuple(map(_SUB_STATE, plain)), [self._box_key(d) for d in lost])
        if state == self._refresh_state:
            return
        self._refresh_state = state
        keys = [k for k in map(self._box_key, self.run.drones) if k is not None]
        key = tuple(keys)
        if key == self._refresh_key:
            return
        self._refresh_key = key
        out: list[Halfspace] = []
        for k in keys:
            boxes = self._boxes.get(k)
            if boxes is None:
                kind, i, where, side = k
                if kind == "zone":
                    boxes = self._zone_box(i, where, side)
                else:
                    boxes = self._subzone_box(i, where, side)
                self._boxes[k] = boxes
            out += boxes
        self.halfspaces = out
        self._hs_drone = np.array([h.drone for h in out], dtype=np.int64)
        self._hs_normal = np.array([h.normal for h in out], dtype=float).reshape(-1, 3)
        self._hs_offset = np.array([h.offset for h in out], dtype=float)

    def nominal_is_safe(self, p: Any, v: Any, u: Any) -> bool:
        """Whether the nominal commands ``u`` already satisfy every constraint of the
        filter's QP (the same inequalities, evaluated without building the QP)."""
        a, w = self._alpha, self._w
        d = p[self._i] - p[self._j]
        dv = v[self._i] - v[self._j]
        h = (d * d) @ w - self._h0
        grad = 2.0 * d * w
        hdot = (grad * dv).sum(axis=1)
        lb = -2.0 * ((dv * dv) @ w) - 2.0 * a * hdot - a * a * h
        du = u[self._i] - u[self._j]
        if np.any((grad * du).sum(axis=1) < lb - 1e-9):
            return False
        if len(self._hs_offset):
            k = self._hs_drone
            nrm = self._hs_normal
            g = self._hs_offset - (nrm * p[k]).sum(axis=1)
            bound = 2.0 * a * (nrm * v[k]).sum(axis=1) - a * a * g
            if np.any(-(nrm * u[k]).sum(axis=1) < bound - 1e-9):
                return False
        return True

    # -- the filter ----------------------------------------------------------------------

    def command_box(self, v: Any) -> tuple[Any, Any]:
        """This step's ``(lower, upper)`` accelerations (N, 3): the controller's box,
        narrowed so that one control period at that acceleration keeps every velocity
        inside the speed box (a velocity already outside it may only come back)."""
        t = self._period
        lo = np.minimum(np.maximum((-self._v_max - v) / t, self._lo), self._hi)
        hi = np.maximum(np.minimum((self._v_max - v) / t, self._hi), self._lo)
        return lo, hi

    def sync_kernel_halfspaces(self) -> None:
        """Point the compiled check at the current half-spaces (after a refresh)."""
        kernel = self._kernel
        if kernel is not None and self._kernel_offsets is not self._hs_offset:
            kernel.set_halfspaces(self._hs_drone, self._hs_normal, self._hs_offset)
            self._kernel_offsets = self._hs_offset

    @property
    def compiled_check(self) -> SafeCheck | None:
        """The compiled feasibility test (None without gcc), its half-spaces current."""
        self.sync_kernel_halfspaces()
        return self._kernel

    def nominal_commands_are_safe(self, p: Any, v: Any, u: Any) -> bool:
        """Whether the commands ``u`` need no filtering: the test of
        :meth:`nominal_is_safe` on the accelerations the plant will realize (clipped
        to this step's :meth:`command_box` where the plant clips the speed), compiled
        in C where gcc is on the PATH (:mod:`.avoidance_kernel`)."""
        kernel = self._kernel
        if kernel is not None:
            self.sync_kernel_halfspaces()
            return kernel(p, v, u)
        realized = u
        if self._clips_speed:
            lo, hi = self.command_box(v)
            realized = np.minimum(np.maximum(u, lo), hi)
        return self.nominal_is_safe(p, v, realized)

    def __call__(self, t: float, states: SwarmState, acceleration: NDArray[np.float64]) -> Any:
        self.checks += 1
        p, v = states.positions, states.velocities
        if self.nominal_commands_are_safe(p, v, acceleration):
            return acceleration
        lo, hi = self.command_box(v)
        res = self.filter.filter(p, v, acceleration, self.halfspaces, lower=lo, upper=hi)
        if res.solved:
            self.waits += 1
        return res.commands

    def stats(self) -> dict[str, Any]:
        return {**self.filter.stats(), "checked_steps": self.checks, "filtered_steps": self.waits}
