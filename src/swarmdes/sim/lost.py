"""The lost drone's low-level behaviour in the buffer zone (docs/design.md, the
continuous layer).

While PRIMARY, the plant part roams to a zone's centre, searches toward the border
G_D asks for next, waits at the border for the recovery supervisor, and crosses or
returns; every event is sensed from positions (:mod:`.geometry`). On ``b<OR>`` it
lands in a sub-zone and, while SECONDARY, runs the regroup cycle until the swarm is
in range. The true state of G_M, G_E and G_D is advanced with the mission's own
automata, so the continuous layer cannot drift away from the DES model.
"""

from __future__ import annotations

from functools import lru_cache

from ..mission.compass import (
    DIRECTIONS,
    signal_name,
    subzone_neighbour,
)
from ..mission.navigation import navigation_plant
from ..mission.primary import MissionRecoveryResult, start_state
from ..mission.relaxed import MissionRelaxedResult
from ..mission.stack import REGROUP_EVENT
from .losses import LossSpec
from .sensing import MOVE_NAMES, PrimarySensing
from .swarm import DroneAgent, SwarmRun

__all__ = ["LostDroneAgent"]

#: (G_M, G_E, G_D) per map: immutable automata, built once per process rather than per
#: lost drone.
_navigation_plant = lru_cache(maxsize=8)(navigation_plant)


class LostDroneAgent:
    """A lost drone: its behaviour in the BZ, then its regroup cycle in the OR.

    ``loss`` says where it really starts and what its supervisor will believe; its
    primary supervisor is computed when :meth:`fault` happens (decentralized: from its
    own estimate alone), and the drone hovers until ``active_from`` meanwhile.

    With a relaxed supervisor (``relaxed`` is its answer) whose saved zones leave out
    the drone's true start, the drone is *abandoned*: its unsafe entries are recorded
    as expected, and once it leaves the grid it is ``gone`` (it hovers where it is and
    the run goes on for the others) instead of ending the run.
    """

    def __init__(self, run: SwarmRun, drone: DroneAgent, loss: LossSpec) -> None:
        self.run = run
        self.drone = drone
        self.i = drone.i
        self.loss = loss
        spec = run.spec
        self.plant = _navigation_plant(spec.map)
        #: What the flight senses in primary recovery (the rules' one home).
        self.sensing = PrimarySensing(
            run.geo, spec.map, spec, loss.start, lambda target: run.set_target(self.i, target)
        )
        self.b_or = self.sensing.b_or
        self.the_or = self.sensing.the_or
        self.reentry = self.sensing.reentry
        self.regroup_due = 0.0
        self.in_unsafe = False
        self.moves: list[str] = []
        self.recovery: MissionRecoveryResult | None = None
        self.relaxed: MissionRelaxedResult | None = None
        self.abandoned = False
        self.gone = False
        self.faulted = False
        self.active_from = 0.0
        self.t_leave: float | None = None
        self.t_reentry: float | None = None
        self.t_rejoin: float | None = None
        # What every tick reads: the map's unsafe zones as a set.
        self._unsafe = frozenset(spec.map.unsafe_zones)

    def fault(self, t: float) -> None:
        """The fault: the drone's supervisor learns its estimate and computes its primary
        supervisor (through the switching supervisor's plan), timed by the run."""
        self.faulted = True
        self.drone.outer = start_state(self.loss.start)
        self.drone.ctrl.desynchronize(t, self.loss.estimate)
        self.recovery = self.run.recoveries.get(self.i)
        self.relaxed = self.run.relaxed_results.get(self.i)
        if self.relaxed is not None and self.loss.start not in self.relaxed.saved_zones:
            self.abandoned = True
            self.run.abandoned.add(self.i)
        self.active_from = t + self.run.hover_s[self.i]
        self.run.log(t, self.i, "desync", "NOMINAL")
        if self.drone.mode == "STALL":
            self.run.log(t, self.i, "stall", "PRIMARY")

    # The sensing state, read by the safety filter and the loop.
    @property
    def zone(self) -> int:
        return self.sensing.zone

    @property
    def phase(self) -> str:
        return self.sensing.phase

    @property
    def direction(self) -> str | None:
        return self.sensing.direction

    @property
    def target(self) -> tuple[float, float]:
        return self.sensing.target

    @target.setter
    def target(self, value: tuple[float, float]) -> None:
        self.sensing.target = value

    def crossing(self) -> str | None:
        """The direction of the zone border the drone is crossing with its supervisor's
        leave (the one border the safety filter may let it pass), if any."""
        if self.drone.mode == "PRIMARY" and self.phase == "cross":
            return self.direction
        return None

    def emit_outer(self, t: float, event: str) -> None:
        """An event of the OR-navigation layer: advance G_M, G_E, G_D, then observe."""
        new: list[str] = list(self.drone.outer)
        for k, comp in enumerate(self.plant):
            if comp.has_event(event):
                nxt = comp.step(self.drone.outer[k], event)
                if nxt is None:
                    self.run.violation(
                        t,
                        self.i,
                        "desync",
                        f"{event} impossible in {comp.name} state {self.drone.outer[k]}",
                    )
                    nxt = self.drone.outer[k]
                new[k] = str(nxt)
        self.drone.outer = tuple(new)
        self.drone.emit(t, event)

    def tick(self, t: float, x: float, y: float) -> None:
        if self.gone:
            return
        run = self.run
        geo, spec = run.geo, run.spec
        here = geo.zone_at(x, y)
        if here is None:
            run.violation(t, self.i, "nfz", f"left the grid at ({x:.2f}, {y:.2f})")
            if self.abandoned:
                # The expected end of an abandoned start: the drone is lost to the NFZ;
                # it holds where it is and the others fly on.
                self.gone = True
                run.backend.set_disturbance(self.i, (0.0, 0.0, 0.0))
                run.set_target(self.i, (x, y))
            else:
                run.done = True
            return
        unsafe_now = here in self._unsafe
        if unsafe_now and not self.in_unsafe:
            run.violation(t, self.i, "unsafe-zone", f"entered unsafe zone {here}")
            ux, uy = geo.nfz_direction(x, y)
            drift = spec.unsafe_drift_mps2
            run.backend.set_disturbance(self.i, (ux * drift, uy * drift, 0.0))
        elif not unsafe_now and self.in_unsafe:
            run.backend.set_disturbance(self.i, (0.0, 0.0, 0.0))
        self.in_unsafe = unsafe_now
        if t < self.active_from:
            return  # still computing its supervisor: it hovers
        mode = self.drone.ctrl.mode
        if mode == "PRIMARY":
            self._primary(t, x, y)
        elif mode == "SECONDARY":
            self._secondary(t, x, y)

    def _primary(self, t: float, x: float, y: float) -> None:
        event = self.sensing.sense(x, y, self.drone.outer, self.drone.ctrl.enabled)
        if event is None:
            return
        if event in MOVE_NAMES:
            if self.t_leave is None:
                self.t_leave = t
            self.moves.append(event)
        self.emit_outer(t, event)
        if event == self.reentry:
            self.t_reentry = t
            self._enter_secondary(t, x, y)

    def _enter_secondary(self, t: float, x: float, y: float) -> None:
        run, geo = self.run, self.run.geo
        drone = self.drone
        drone.inner.reset()
        drone.subzone = geo.subzone_at(x, y)
        drone.emit(t, signal_name(drone.subzone))
        self.target = run.slot_position(self.i, drone.subzone)
        run.set_target(self.i, self.target)
        self.regroup_due = t

    def _secondary(self, t: float, x: float, y: float) -> None:
        run, spec, drone = self.run, self.run.spec, self.drone
        if drone.pending_move is not None:
            d = drone.pending_move
            now = run.geo.subzone_at(x, y)
            if now != drone.subzone:
                drone.pending_move = None
                drone.subzone = now
                drone.emit(t, run.inner_names.move[d])
                self.regroup_due = t + spec.patrol_dwell_s
            return
        if t >= self.regroup_due:
            # The plant part's search-for-the-swarm cycle under the regroup supervisor.
            names = run.inner_names
            # It looks at the sub-zone borders in turn ("it may freely select a new
            # scanning direction"), so a reverse patrol finds its way out too.
            # Preference: a reverse-patrol supervisor enables inner moves, which then
            # come first; else search, look at a border (starting with the next one in
            # turn), return.
            turn = drone.looks % len(DIRECTIONS)
            looks = [names.look[d] for d in (*DIRECTIONS[turn:], *DIRECTIONS[:turn])]
            order = [*(names.move[d] for d in DIRECTIONS), names.search, *looks, names.back]
            rank = {e: n for n, e in enumerate(order)}
            allowed = drone.ctrl.enabled()
            uncontrollable = run.inner_uncontrollable
            options = [
                e
                for e in sorted(drone.inner.enabled(), key=lambda e: rank.get(e, 99))
                if e in allowed or e in uncontrollable
            ]
            moves = [d for d in DIRECTIONS if names.move[d] in options]
            if moves:
                d = moves[0]
                nxt = subzone_neighbour(drone.subzone, d)
                if nxt is not None:
                    drone.pending_move = d
                    self.target = run.slot_position(self.i, nxt)
                    run.set_target(self.i, self.target)
            elif options:
                if options[0] in looks:
                    drone.looks += 1
                drone.emit(t, options[0])
            self.regroup_due = t + spec.regroup_period_s / 2
        if drone.pending_move is None and run.swarm_here(drone.subzone, (x, y)):
            drone.emit(t, REGROUP_EVENT)
            self.t_rejoin = t
            run.lost_rejoined(self.i)
