"""The swarm of a hybrid run: every drone's supervisor stack and the nominal patrol.

:class:`SwarmRun` holds what the whole run shares (the backend, the geometry, the
setpoints, the event log and the violations) and flies the swarm's patrol
A -> B -> C -> D; :class:`DroneAgent` is one drone, its plant part (the true state of
its inner layer) and its supervisor part (a
:class:`~swarmdes.recovery.switching.SwitchingSupervisor` owning the stack). The lost
drone's behaviour in the buffer zone is :mod:`.lost`; the loop that steps them all
is :func:`swarmdes.sim.hybrid.simulate`.
"""

from __future__ import annotations

import math
import random
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from ..des.automaton import Automaton
from ..foundation.extras import missing_extra
from ..mission.compass import (
    DIRECTIONS,
    inner_move_name,
    inner_return_name,
    inner_search_name,
    observe_name,
    signal_name,
    subzone_direction,
)
from ..mission.grid import MapSpec
from ..mission.inner import inner_plant
from ..mission.primary import MissionRecoveryResult, recover_estimate
from ..mission.relaxed import MissionRelaxedResult, relaxed_recover_estimate
from ..mission.stack import mission_events
from ..mission.supervisors import PATROL_ORDER, nominal_supervisor, regroup_supervisor
from ..recovery import AutomatonExecutor, DesynchronizationError, SwitchingSupervisor
from ..recovery.cengine import CSolverError

# Every run builds a backend: the backend layer's shared modules (and the controller
# modules they import) come with this module, before a run's clock starts; the backend
# and the controller a run chooses are imported by make_backend.
from .backends import make_backend
from .backends.base import Backend
from .crazyflie import FlightLimits
from .geometry import Geometry
from .record import EventRecord, Violation
from .scenario import ScenarioSpec

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover
    raise missing_extra("numpy", "sim") from _exc

__all__ = [
    "InnerNames",
    "DroneAgent",
    "SwarmRun",
    "slot_offsets",
    "supervisor_stack_of",
    "choose_lost_drones",
    "HOVER_QUANTUM_S",
]

#: The hover a lost drone is charged for computing its supervisor is its CPU time
#: rounded up to a multiple of this (s), so that a run is reproducible to the
#: millisecond on any machine while never charging less than the computation took.
HOVER_QUANTUM_S = 0.1


def choose_lost_drones(spec: ScenarioSpec) -> list[int]:
    """The drone index of every loss: the named one, else drawn with the seed from the
    drones not yet lost (the first draw is ``randrange(drones)``, as with one loss)."""
    rng = random.Random(spec.seed)
    losses = spec.loss_list()
    taken = {x.drone for x in losses if x.drone is not None}
    out: list[int] = []
    for x in losses:
        if x.drone is not None:
            out.append(x.drone)
            continue
        if not out and not taken:
            pick = rng.randrange(spec.drones)
        else:
            free = [i for i in range(spec.drones) if i not in taken and i not in out]
            pick = free[rng.randrange(len(free))]
        out.append(pick)
    return out


@dataclass(frozen=True)
class InnerNames:
    """The inner-layer event names of one map (named after its OR zone).

    ``move[d]``: ``m13_d``; ``look[d]``: ``o_d``; ``search``: ``s13``; ``back``: ``r13``.
    """

    move: dict[str, str]
    look: dict[str, str]
    search: str
    back: str

    @classmethod
    def of(cls, spec: MapSpec) -> InnerNames:
        return cls(
            {d: inner_move_name(spec.or_zone, d) for d in DIRECTIONS},
            {d: observe_name(d) for d in DIRECTIONS},
            inner_search_name(spec.or_zone),
            inner_return_name(spec.or_zone),
        )


def slot_offsets(n: int, spacing: float) -> list[tuple[float, float]]:
    """Formation slots (a centred square lattice) around a sub-zone centre."""
    side = math.ceil(math.sqrt(n))
    half = (side - 1) / 2
    out = []
    for k in range(n):
        r, c = divmod(k, side)
        out.append(((c - half) * spacing, (half - r) * spacing))
    return out


class DroneAgent:
    """One drone: its plant part (low-level behaviour and the true discrete plant
    state) and its supervisor part (a :class:`SwitchingSupervisor` owning the stack).

    Every event the plant produces goes through :meth:`emit`: the monitor first checks
    it against what the supervisor enables, then the controller observes it.
    """

    def __init__(self, run: SwarmRun, index: int, controller: SwitchingSupervisor) -> None:
        self.run = run
        self.i = index
        self.ctrl = controller
        self.inner = AutomatonExecutor(run.inner_plant)  # the inner layer's true state
        self.outer: tuple[str, ...] = ()  # (G_M, G_E, G_D) true state while lost
        self.subzone = run.spec.map.base_subzone
        self.pending_move: str | None = None  # an inner move the plant is flying
        self.looks = 0  # border observations made while regrouping

    @property
    def mode(self) -> str:
        return self.ctrl.mode

    def emit(self, t: float, event: str) -> bool:
        """The plant produced ``event``. Returns False if the supervisor rejected it."""
        run = self.run
        mode = self.ctrl.mode
        enabled = self.ctrl.enabled()
        if event not in enabled:
            run.violation(
                t,
                self.i,
                "disabled-event",
                f"{event} in {mode} while the supervisor enabled {{{', '.join(sorted(enabled))}}}",
            )
        run.log(t, self.i, event, mode)
        ok = True
        try:
            self.ctrl.observe(event, t)
        except DesynchronizationError as err:
            run.violation(t, self.i, "desync", str(err))
            ok = False
        if mode == "PRIMARY" and self.ctrl.mode == "STALL":
            # A relaxed primary gave up on this drone (its start was abandoned).
            run.log(t, self.i, "stall", "PRIMARY")
        if run.inner_plant.has_event(event) and mode != "PRIMARY":
            if event not in self.inner.enabled():
                run.violation(
                    t,
                    self.i,
                    "desync",
                    f"{event} impossible in the inner plant state {self.inner.estimate}",
                )
            else:
                self.inner.observe(event)
        return ok

    def prepare_inner_move(self, t: float, d: str) -> bool:
        """Plant part: search, observe border ``d``, until ``m13_d`` may be performed.

        Returns True once ``m13_d`` is feasible in the inner plant and enabled; the
        crossing itself is sensed later and emitted then.
        """
        names = self.run.inner_names
        move, look = names.move[d], names.look[d]
        search, back = names.search, names.back
        for _ in range(8):
            feasible = self.inner.enabled()
            allowed = self.ctrl.enabled()
            if move in feasible and move in allowed:
                return True
            if look in feasible:
                self.emit(t, look)
            elif back in feasible and back in allowed:
                self.emit(t, back)
            elif search in feasible and search in allowed:
                self.emit(t, search)
            else:
                return False
        return False


class SwarmRun:
    """The shared state of one hybrid run and the swarm's nominal patrol."""

    def __init__(self, spec: ScenarioSpec) -> None:
        self.spec = spec
        self.geo = Geometry(spec.map, spec.zone_size_m, spec.altitude_m)
        #: The lost drones, in the order of the spec's losses.
        self.lost_ids = choose_lost_drones(spec)
        self.lost = self.lost_ids[0]
        #: Per lost drone: the primary recovery it computed at its fault, the CPU time
        #: that took (s) and the hover charged for it (s).
        self.recoveries: dict[int, MissionRecoveryResult] = {}
        #: Per lost drone whose estimate is not strictly recoverable, with ``relaxed``
        #: set: the relaxed answer its supervisor flies (docs/relaxed.md, "Flown").
        self.relaxed_results: dict[int, MissionRelaxedResult] = {}
        #: Lost drones whose true start the relaxed supervisor abandoned, and those of
        #: them that have entered an unsafe zone (what follows is its consequence).
        self.abandoned: set[int] = set()
        self.drifting: set[int] = set()
        #: Unsafe entries (and their consequences) of abandoned drones: the expected
        #: result of abandoning their start, kept apart from the violations.
        self.expected: list[Violation] = []
        self.compute_s: dict[int, float] = {}
        self.hover_s: dict[int, float] = {}
        #: Why a lost drone could not compute its supervisor (the c engine's arena).
        self.plan_failures: dict[int, str] = {}
        limits = FlightLimits(max_speed_xy=spec.cruise_speed_mps)
        options: dict[str, Any] = {"limits": limits}
        if spec.controller == "mpc":
            # only an MPC run needs the MPC's module (a PID run never imports it here)
            from .controllers.mpc import MPCConfig

            options["mpc"] = MPCConfig(rate=spec.mpc_rate_hz)
        if spec.backend == "pybullet":
            options["gui"] = spec.gui
        self.backend: Backend = make_backend(spec.backend, spec.drones, spec.controller, **options)
        self.offsets = slot_offsets(spec.drones, spec.swarm_spacing_m)
        self._slot_table: dict[str, list[tuple[float, float]]] = {}
        self.events: list[EventRecord] = []
        self._violations: list[Violation] = []
        #: What the separation monitor has yet to measure (it measures sensing instants
        #: in batches, :mod:`.monitor`): called before any other violation is recorded
        #: and before :attr:`violations` is read, so that every record is in order.
        self.pending_checks: Callable[[], None] | None = None
        self.done = False
        self.waypoint = PATROL_ORDER.index(spec.map.base_subzone)
        self.dwell_until: float | None = None
        self.moving = False
        self.members = list(range(spec.drones))
        self.setpoints = np.zeros((spec.drones, 3))
        self.setpoints[:, 2] = spec.altitude_m
        #: Drones coming down into their slots, and those back in them.
        self.joining: set[int] = set()
        self.joined: set[int] = set()
        #: The lost drone transits above the swarm until it is back in its slot.
        self.transit_altitude = spec.altitude_m + spec.transit_climb_m
        nominal, secondary, self.inner_plant = supervisor_stack_of(spec.map, spec.regroup)
        self.inner_names = InnerNames.of(spec.map)
        self.inner_uncontrollable = self.inner_plant.uncontrollable()
        events = mission_events(spec.map)
        self.drones = [
            DroneAgent(
                self,
                i,
                SwitchingSupervisor(
                    nominal,
                    secondary,
                    self._planner(i),
                    self.inner_plant,
                    estimator=self._estimator(i),
                    events=events,
                    name=f"drone{i}",
                    relaxed=spec.relaxed is not None,
                ),
            )
            for i in range(spec.drones)
        ]

    def _estimator(self, i: int) -> Any:
        """What drone ``i``'s supervisor believes after a desynchronization it detects
        in its own event stream: its loss's estimate (the scenario's for the others)."""
        losses = dict(zip(self.lost_ids, self.spec.loss_list(), strict=True))
        estimate = losses[i].estimate if i in losses else self.spec.estimate
        return lambda _cause: estimate

    def _planner(self, i: int) -> Any:
        """Drone ``i``'s plan: at its fault it solves the RBTS of its own estimate alone
        (decentralized, docs/multi.md), and the run times it. With ``relaxed`` set and an
        estimate that is not strictly recoverable, it then answers the relaxed question
        and flies that supervisor (a strictly recoverable estimate keeps the strict one)."""
        spec = self.spec

        def plan(estimate: Any) -> Any:
            # With the c engine the drone solves in the on-board arena (docs/onboard.md):
            # when it is exhausted the drone stalls, and the run says why.
            arena = spec.onboard_arena_bytes if spec.engine == "c" else None
            cpu0 = time.process_time()
            try:
                rec = recover_estimate(
                    spec.map,
                    tuple(estimate),
                    engine=spec.engine,
                    select=spec.select,
                    seed=spec.seed,
                    record=False,
                    arena_bytes=arena,
                )
            except CSolverError as err:
                # The arena is exhausted, or too small for the solver's own tables (a
                # missing compiler is another error and propagates).
                rec = None
                self.plan_failures[i] = f"out of memory on board: {err}"
            sup: Any = None if rec is None else rec.result.supervisor
            if rec is not None and sup is None and spec.relaxed is not None:
                rel = relaxed_recover_estimate(
                    spec.map, tuple(estimate), spec.relaxed, spec.prior_map()
                )
                self.relaxed_results[i] = rel
                sup = rel.result.supervisor
            took = time.process_time() - cpu0
            self.compute_s[i] = took
            self.hover_s[i] = math.ceil(took / HOVER_QUANTUM_S - 1e-9) * HOVER_QUANTUM_S
            if rec is None:
                return None
            self.recoveries[i] = rec
            return sup

        return plan

    # -- bookkeeping ---------------------------------------------------------------------

    def log(self, t: float, drone: int, event: str, mode: str) -> None:
        self.events.append(EventRecord(round(t, 6), drone, event, mode))

    @property
    def violations(self) -> list[Violation]:
        """Every violation recorded so far, in order (the pending separation checks
        measured first)."""
        if self.pending_checks is not None:
            self.pending_checks()
        return self._violations

    def violation(self, t: float, drone: int, kind: str, detail: str) -> None:
        """Record a violation, or, for a drone whose start the relaxed supervisor
        abandoned, its unsafe entry (and what the drift does to it afterwards) as the
        expected consequence, kind ``<kind>-expected``."""
        if kind != "separation" and self.pending_checks is not None:
            self.pending_checks()  # the earlier instants' separation records come first
        if drone in self.abandoned and kind != "separation":
            if kind == "unsafe-zone":
                self.drifting.add(drone)
            if kind in ("unsafe-zone", "nfz") or drone in self.drifting:
                self.expected.append(Violation(round(t, 6), drone, f"{kind}-expected", detail))
                return
        self._violations.append(Violation(round(t, 6), drone, kind, detail))

    def slot_position(self, i: int, sub: str) -> tuple[float, float]:
        return self._slots(sub)[i]

    def _slots(self, sub: str) -> list[tuple[float, float]]:
        """Every drone's slot in sub-zone ``sub`` (computed once per sub-zone)."""
        slots = self._slot_table.get(sub)
        if slots is None:
            cx, cy = self.geo.subzone_centre(sub)
            slots = [(cx + ox, cy + oy) for ox, oy in self.offsets]
            self._slot_table[sub] = slots
        return slots

    def set_target(self, i: int, xy: tuple[float, float]) -> None:
        self.setpoints[i, 0], self.setpoints[i, 1] = xy

    def set_altitude(self, i: int, z: float) -> None:
        self.setpoints[i, 2] = z

    def swarm_centroid(self) -> tuple[float, float]:
        pos = self.backend.state().positions[self.members]
        c = pos.mean(axis=0)
        return float(c[0]), float(c[1])

    def swarm_here(self, sub: str, xy: tuple[float, float]) -> bool:
        """The swarm dwells in sub-zone ``sub`` and its centroid is within range."""
        if PATROL_ORDER[self.waypoint] != sub or self.moving:
            return False
        return Geometry.distance(xy, self.swarm_centroid()) <= self.spec.swarm_range_m

    def lost_rejoined(self, i: int) -> None:
        """Drone ``i`` met the swarm: it comes down into its own slot."""
        self.members.append(i)
        self.members.sort()
        self.joining.add(i)
        self.set_target(i, self.slot_position(i, PATROL_ORDER[self.waypoint]))

    # -- the swarm's nominal patrol ------------------------------------------------------

    def start_patrol(self, t: float) -> None:
        for i in self.members:
            self.drones[i].emit(t, signal_name(PATROL_ORDER[self.waypoint]))

    def patrol(self, t: float, pos: Any) -> None:
        spec = self.spec
        sub = PATROL_ORDER[self.waypoint]
        if self.moving:
            # Each member's crossing into the next sub-zone is its observed inner move.
            rows = pos.tolist()  # one conversion, then plain floats
            subzone_at = self.geo.subzone_at
            pending = False
            for i in self.members:
                drone = self.drones[i]
                if drone.pending_move is None:
                    continue
                x, y = rows[i][0], rows[i][1]
                now = subzone_at(x, y)
                if now == sub:
                    drone.emit(t, self.inner_names.move[drone.pending_move])
                    drone.pending_move = None
                    drone.subzone = now
                else:
                    pending = True
            if not pending:
                self.moving = False
        elif self.dwell_until is None:
            rows = pos.tolist()
            slots = self._slots(sub)
            err = max(
                math.hypot(rows[i][0] - slots[i][0], rows[i][1] - slots[i][1]) for i in self.members
            )
            if err <= 3 * spec.arrive_tol_m:
                self.dwell_until = t + spec.patrol_dwell_s
        elif t >= self.dwell_until and not self.joining:
            nxt = PATROL_ORDER[(self.waypoint + 1) % len(PATROL_ORDER)]
            d = subzone_direction(sub, nxt)
            assert d is not None, f"the patrol route moves {sub} -> {nxt}"
            ready = [i for i in self.members if self.drones[i].prepare_inner_move(t, d)]
            if len(ready) < len(self.members):
                for i in set(self.members) - set(ready):
                    self.violation(
                        t,
                        i,
                        "disabled-event",
                        "the nominal supervisor does not allow "
                        f"{self.inner_names.move[d]} from {sub}",
                    )
                self.done = True
                return
            self.waypoint = PATROL_ORDER.index(nxt)
            self.dwell_until = None
            self.moving = True
            for i in self.members:
                self.drones[i].pending_move = d
                self.set_target(i, self.slot_position(i, nxt))
        if self.joining:
            self._come_down(pos)

    def _come_down(self, pos: Any) -> None:
        spec = self.spec
        for i in sorted(self.joining):
            # A rejoining drone comes down into its own (empty) slot only from above it.
            slot = self.slot_position(i, PATROL_ORDER[self.waypoint])
            self.set_target(i, slot)
            above = Geometry.distance((pos[i, 0], pos[i, 1]), slot) <= spec.arrive_tol_m
            # Only while the swarm dwells (nobody else moves) is the way down clear.
            if above and not self.moving:
                self.set_altitude(i, spec.altitude_m)
                if abs(pos[i, 2] - spec.altitude_m) <= spec.arrive_tol_m:
                    self.joining.discard(i)
                    self.joined.add(i)
            else:
                self.set_altitude(i, self.transit_altitude)


@lru_cache(maxsize=8)
def supervisor_stack_of(spec: MapSpec, regroup: str) -> tuple[Automaton, Automaton, Automaton]:
    """Nominal (synthesized), secondary and inner plant per map: immutable, shared."""
    return nominal_supervisor(spec), regroup_supervisor(spec, regroup), inner_plant(spec)
