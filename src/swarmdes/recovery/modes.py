"""The switching FSM: the modes of one drone and the events that switch supervisors.

The paper switches between three supervisors with "a finite-state machine in which
events explicitly trigger the switching mechanism": NOMINAL --desync--> PRIMARY
(--stall--> STALL when the RBTS is empty) --b13--> SECONDARY --regroup--> NOMINAL
(docs/design.md, the switching FSM). :func:`resync_map` says where the nominal
supervisor resumes after the regroup.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..des.automaton import Automaton, State
from ..des.compose import product
from ..des.errors import ModelError
from ..des.events import Event

__all__ = [
    "NOMINAL",
    "PRIMARY",
    "STALL",
    "SECONDARY",
    "MODES",
    "SwitchingEvents",
    "switching_fsm",
    "resync_map",
]

NOMINAL = "NOMINAL"
PRIMARY = "PRIMARY"
STALL = "STALL"
SECONDARY = "SECONDARY"
MODES: tuple[str, ...] = (NOMINAL, PRIMARY, STALL, SECONDARY)


@dataclass(frozen=True)
class SwitchingEvents:
    """Names of the events that switch supervisors (all observable).

    ``desync``: a desynchronization was detected (uncontrollable); ``stall``: the
    command to hover because the RBTS is empty (controllable: the supervisor issues
    it); ``reentry``: re-entry into the OR (the paper's ``b13``, uncontrollable);
    ``regroup``: the swarm is within range (uncontrollable).
    """

    desync: str = "desync"
    stall: str = "stall"
    reentry: str = "b13"
    regroup: str = "swarm_near"

    def __post_init__(self) -> None:
        names = self.names()
        if len(set(names)) != len(names):
            raise ModelError(f"switching events must be distinct, got {', '.join(names)}")

    def names(self) -> tuple[str, str, str, str]:
        return (self.desync, self.stall, self.reentry, self.regroup)

    def events(self) -> tuple[Event, ...]:
        return (
            Event(self.desync, controllable=False, observable=True),
            Event(self.stall, controllable=True, observable=True),
            Event(self.reentry, controllable=False, observable=True),
            Event(self.regroup, controllable=False, observable=True),
        )


def switching_fsm(events: SwitchingEvents | None = None, name: str = "switching") -> Automaton:
    """The switching FSM: 4 modes, 4 transitions; NOMINAL is initial and marked.

    NOMINAL --desync--> PRIMARY --stall--> STALL, PRIMARY --reentry--> SECONDARY
    --regroup--> NOMINAL. STALL has no exit: an empty RBTS leaves the drone hovering.
    """
    ev = events or SwitchingEvents()
    trans = (
        (NOMINAL, ev.desync, PRIMARY),
        (PRIMARY, ev.stall, STALL),
        (PRIMARY, ev.reentry, SECONDARY),
        (SECONDARY, ev.regroup, NOMINAL),
    )
    return Automaton(name, MODES, ev.events(), trans, NOMINAL, frozenset({NOMINAL}))


def resync_map(plant: Automaton, supervisor: Automaton) -> dict[State, State]:
    """Plant state -> the supervisor state to resume in, for every reachable pair.

    From the reachable part of ``plant || supervisor``, each plant state is mapped to
    the supervisor state of the first pair (breadth-first order) that holds it: the
    nominal supervisor resumes where it would be had it watched the plant get there.
    """
    key = (id(plant), id(supervisor))
    hit = _RESYNC.get(key)
    if hit is not None and hit[0] is plant and hit[1] is supervisor:
        return dict(hit[2])
    closed = product(plant, supervisor)
    out: dict[State, State] = {}
    for pair in closed.states:
        assert isinstance(pair, tuple)
        out.setdefault(pair[0], pair[1])
    # Automata are immutable: a swarm's drones share one plant and one supervisor, so
    # the map is built once per pair (the entry holds both, so their ids stay theirs).
    if len(_RESYNC) >= _RESYNC_SIZE:
        _RESYNC.pop(next(iter(_RESYNC)))
    _RESYNC[key] = (plant, supervisor, out)
    return dict(out)


_RESYNC: dict[tuple[int, int], tuple[Automaton, Automaton, dict[State, State]]] = {}
_RESYNC_SIZE = 16
