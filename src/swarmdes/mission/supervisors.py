"""The nominal and secondary (regroup) supervisors of the inner layer.

The seed paper (Sec. II-A and II-B) states the nominal behaviour as a cyclic patrol
A -> B -> C -> D -> A and the secondary supervisor as "a two-state finite-state
machine ... alternating between searching for the swarm (s13) and returning (r)"
(here ``r13``, see :mod:`swarmdes.mission.inner`). It also names a second regroup
strategy it does not use: patrolling in reverse order D -> C -> B -> A.

The nominal supervisor is synthesized, not hand-written: the patrol requirement is a
specification automaton over the signals and inner moves, and the supervisor is
``supcon(G_O || G_OE, E_patrol)`` (Ramadge & Wonham 1987), so it is controllable and
nonblocking by construction and maximally permissive (it still lets the drone search
and return as often as it likes; it only forbids moves off the patrol route). The
reverse-patrol regroup supervisor is synthesized the same way.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from ..des.automaton import Automaton
from ..des.compose import product
from ..des.errors import ModelError
from ..des.reach import accessible_states
from ..des.synthesis import is_controllable, is_nonblocking, supcon
from .compass import DIRECTIONS, SUBZONES, subzone_direction
from .grid import MapSpec
from .inner import (
    inner_events,
    inner_move,
    inner_plant,
    inner_return,
    inner_search,
    observe_border,
    signal,
)

__all__ = [
    "PATROL_ORDER",
    "REVERSE_PATROL_ORDER",
    "REGROUP_STRATEGIES",
    "patrol_spec",
    "NominalSynthesisResult",
    "synthesize_patrol",
    "nominal_supervisor",
    "wait_supervisor",
    "regroup_supervisor",
    "check_alphabet",
]

#: The paper's nominal patrol route.
PATROL_ORDER: tuple[str, ...] = ("A", "B", "C", "D")
#: The paper's second regroup strategy: the route in reverse.
REVERSE_PATROL_ORDER: tuple[str, ...] = ("D", "C", "B", "A")
#: ``wait``: the paper's strategy (stay in the entry sub-zone); ``reverse``: patrol D->C->B->A.
REGROUP_STRATEGIES: tuple[str, ...] = ("wait", "reverse")


def patrol_spec(
    spec: MapSpec | None = None, order: Sequence[str] = PATROL_ORDER, name: str | None = None
) -> Automaton:
    """The patrol requirement as a specification automaton ``E_patrol``.

    States U (initial) and the sub-zones. From U every signal ``g_x`` is allowed
    (a drone may resume anywhere: signals are uncontrollable, so forbidding one would
    leave no controllable supervisor). From sub-zone x the only inner move allowed is
    the one to the next sub-zone of ``order`` (cyclically). The base sub-zone
    (``spec.base_subzone``, A by default) is marked: a patrol round is complete when
    the drone is back at the base. Alphabet: the signals and inner moves only; the
    search, observations and return are not restricted (supcon lifts the spec).

    Raises :class:`ModelError` if ``order`` is not a cycle through the four sub-zones
    along adjacent sub-zones.
    """
    spec = spec or MapSpec()
    order = tuple(order)
    if sorted(order) != sorted(SUBZONES):
        raise ModelError(f"patrol order {'->'.join(order)} must visit each of A, B, C, D once")
    trans: list[tuple[str, str, str]] = [("U", signal(x).name, x) for x in SUBZONES]
    for i, x in enumerate(order):
        nxt = order[(i + 1) % len(order)]
        d = subzone_direction(x, nxt)
        if d is None:
            raise ModelError(f"patrol order: sub-zones {x} and {nxt} are not adjacent")
        trans.append((x, inner_move(d, spec).name, nxt))
    events = (*(signal(x) for x in SUBZONES), *(inner_move(d, spec) for d in DIRECTIONS))
    label = name or ("E_patrol" if order == PATROL_ORDER else "E_patrol_" + "".join(order))
    return Automaton(
        label, ("U", *SUBZONES), events, tuple(trans), "U", frozenset({spec.base_subzone})
    )


@dataclass(frozen=True, eq=False)
class NominalSynthesisResult:
    """A synthesized inner-layer supervisor with its figures.

    ``controllable`` and ``nonblocking`` are checked independently of the synthesis
    (``is_controllable`` against the plant, ``is_nonblocking`` of the closed loop
    ``plant || supervisor``).
    """

    plant: Automaton
    spec: Automaton
    supervisor: Automaton
    controllable: bool
    nonblocking: bool
    seconds: float

    @property
    def states(self) -> int:
        return self.supervisor.num_states

    @property
    def transitions(self) -> int:
        return self.supervisor.num_transitions

    def to_dict(self) -> dict[str, Any]:
        return {
            "plant": {
                "name": self.plant.name,
                "states": self.plant.num_states,
                "transitions": self.plant.num_transitions,
            },
            "spec": {
                "name": self.spec.name,
                "states": self.spec.num_states,
                "transitions": self.spec.num_transitions,
            },
            "supervisor": {
                "name": self.supervisor.name,
                "states": self.states,
                "transitions": self.transitions,
            },
            "controllable": self.controllable,
            "nonblocking": self.nonblocking,
            "seconds": round(self.seconds, 6),
        }


def synthesize_patrol(
    spec: MapSpec | None = None, order: Sequence[str] = PATROL_ORDER, name: str = "S_nominal"
) -> NominalSynthesisResult:
    """``supcon(G_O || G_OE, patrol_spec(order))`` and its two checks.

    The supervisor's states are ``((subzone, exploration), spec_state)``. For the
    paper's map and route it has 30 states and 73 transitions (see ``docs/stack.md``).
    """
    spec = spec or MapSpec()
    plant = inner_plant(spec)
    requirement = patrol_spec(spec, order)
    t0 = time.perf_counter()
    sup = _patrol_supcon(plant, requirement, name)
    seconds = time.perf_counter() - t0
    closed = product(plant, sup, name=f"{plant.name}||{name}")
    return NominalSynthesisResult(
        plant, requirement, sup, is_controllable(plant, sup), is_nonblocking(closed), seconds
    )


def _patrol_supcon(plant: Automaton, requirement: Automaton, name: str) -> Automaton:
    sup = supcon(plant, requirement, name=name)
    if sup.is_empty:
        raise ModelError(f"{name}: the patrol specification admits no supervisor")
    return sup


def nominal_supervisor(spec: MapSpec | None = None) -> Automaton:
    """The nominal supervisor: the synthesized A -> B -> C -> D -> A patrol.

    The supervisor of :func:`synthesize_patrol`, without its two checks (``supcon``'s
    answer is controllable and nonblocking by construction; the checks are for the
    reports, and a run starts sooner without them).
    """
    spec = spec or MapSpec()
    return _patrol_supcon(inner_plant(spec), patrol_spec(spec, PATROL_ORDER), "S_nominal")


def wait_supervisor(spec: MapSpec | None = None, name: str = "S_regroup") -> Automaton:
    """The paper's secondary supervisor: wait in the entry sub-zone.

    Two states, ``searching`` (initial, marked) ``--s13--> returning --r13--> searching``. The
    signals and border observations (uncontrollable) are self-loops in both, so the
    supervisor is complete over the inner alphabet; no inner move is ever enabled, so
    the drone stays in the sub-zone it entered until the swarm is within range (the
    switching FSM's regroup event, not part of this automaton).
    """
    s, r = inner_search(spec), inner_return(spec)
    loops = [signal(x).name for x in SUBZONES] + [observe_border(d).name for d in DIRECTIONS]
    trans: list[tuple[str, str, str]] = [
        ("searching", s.name, "returning"),
        ("returning", r.name, "searching"),
    ]
    for state in ("searching", "returning"):
        trans += [(state, e, state) for e in loops]
    return Automaton(
        name,
        ("searching", "returning"),
        inner_events(spec),
        tuple(trans),
        "searching",
        frozenset({"searching"}),
    )


def regroup_supervisor(spec: MapSpec | None = None, strategy: str = "wait") -> Automaton:
    """The secondary supervisor for a regroup ``strategy`` (:data:`REGROUP_STRATEGIES`).

    ``wait`` is :func:`wait_supervisor`; ``reverse`` is the synthesized patrol in
    reverse order D -> C -> B -> A.
    """
    if strategy == "wait":
        return wait_supervisor(spec)
    if strategy == "reverse":
        spec = spec or MapSpec()
        requirement = patrol_spec(spec, REVERSE_PATROL_ORDER)
        return _patrol_supcon(inner_plant(spec), requirement, "S_regroup_reverse")
    raise ModelError(
        f"unknown regroup strategy {strategy!r} (choose from {', '.join(REGROUP_STRATEGIES)})"
    )


def check_alphabet(
    supervisor: Automaton, plant: Automaton, role: str = "supervisor", exact: bool = True
) -> None:
    """Raise :class:`ModelError` unless ``supervisor``'s events match ``plant``'s.

    Every supervisor event must be a plant event with the same controllability and
    observability. With ``exact`` the supervisor must also have every plant event
    (the run-time executors treat a supervisor as complete: an event it does not
    know is a desynchronization). The message names the first offending event.
    """
    plant_events = {e.name: e for e in plant.events}
    for e in supervisor.events:
        known = plant_events.get(e.name)
        if known is None:
            raise ModelError(
                f"{role} {supervisor.name}: event {e.name!r} is not an event of plant {plant.name}"
            )
        if known != e:
            raise ModelError(
                f"{role} {supervisor.name}: event {e.name!r} is {_kind(e)} but {_kind(known)} "
                f"in plant {plant.name}"
            )
    if exact:
        mine = {e.name for e in supervisor.events}
        for e in plant.events:
            if e.name not in mine:
                raise ModelError(
                    f"{role} {supervisor.name}: plant {plant.name} event {e.name!r} is missing "
                    "from its alphabet"
                )
    if supervisor.is_empty:
        raise ModelError(f"{role} {supervisor.name} has no states")
    # A supervisor whose initial state is the only reachable one is still valid; the
    # reachable part is what the executors use.
    accessible_states(supervisor)


def _kind(e: Any) -> str:
    c = "controllable" if e.controllable else "uncontrollable"
    o = "observable" if e.observable else "unobservable"
    return f"{c}/{o}"
