"""The immutable deterministic finite automaton of supervisory control theory.

A generator G = (Q, Σ, δ, q0, Qm) in the sense of Cassandras & Lafortune,
*Introduction to Discrete Event Systems* (2nd ed., 2008), Sec. 2.2, with a partial
transition function δ. Product states stay tuples until :meth:`Automaton.relabel`.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from .errors import ModelError
from .events import Event

__all__ = ["Automaton", "State", "Transition"]

State = Hashable
Transition = tuple[State, str, State]


def _state_text(state: State) -> str:
    return repr(state) if not isinstance(state, str) else state


@dataclass(frozen=True, eq=False)
class Automaton:
    """A deterministic automaton, validated when built.

    Parameters
    ----------
    name:
        A label for messages and file formats.
    states:
        The state set, in a fixed order (the order is kept by every file format).
    events:
        The alphabet; names are unique.
    transitions:
        Triples ``(source, event_name, target)``. At most one per ``(source, event)``.
    initial:
        The initial state, or ``None`` for the empty automaton (no states).
    marked:
        The marked (accepting) states.
    attributes:
        What a file said beyond this model, as raw text by kind: ``"state"`` (by
        state), ``"event"`` (by event name), ``"transition"`` and ``"probability"``
        (by triple). Examples are libFAUDES flags such as ``+QYp+`` and the
        probability column of a stochastic ``.fsm``. Kept by ``replace``,
        ``relabel`` and the formats that can hold them (docs/formats.md; writing
        to one that cannot warns, naming them); algorithms drop them. Not part of
        equality.

    Raises
    ------
    ModelError
        Naming the offending state or event when a transition uses an unknown state
        or event, when a ``(state, event)`` pair has two transitions, or when the
        initial or a marked state is unknown.
    """

    name: str
    states: tuple[State, ...]
    events: tuple[Event, ...]
    transitions: tuple[Transition, ...]
    initial: State | None
    marked: frozenset[State] = frozenset()
    attributes: Mapping[str, Mapping[Any, str]] = field(
        default_factory=dict, repr=False, compare=False
    )
    _delta: Mapping[State, Mapping[str, State]] = field(init=False, repr=False, compare=False)
    _events: Mapping[str, Event] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        states = tuple(self.states)
        object.__setattr__(self, "states", states)
        object.__setattr__(self, "events", tuple(self.events))
        object.__setattr__(self, "transitions", tuple(self.transitions))
        object.__setattr__(self, "marked", frozenset(self.marked))
        state_set = set(states)
        if len(state_set) != len(states):
            seen: set[State] = set()
            for s in states:
                if s in seen:
                    raise ModelError(f"{self.name}: state {_state_text(s)} is listed twice")
                seen.add(s)
        by_name: dict[str, Event] = {}
        for e in self.events:
            if not isinstance(e, Event):
                raise ModelError(f"{self.name}: alphabet entry {e!r} is not an Event")
            if e.name in by_name:
                raise ModelError(f"{self.name}: event {e.name!r} is listed twice")
            by_name[e.name] = e
        delta: dict[State, dict[str, State]] = {s: {} for s in states}
        for src, ev, dst in self.transitions:
            if src not in state_set:
                raise ModelError(
                    f"{self.name}: transition ({_state_text(src)}, {ev}, {_state_text(dst)}) "
                    f"has unknown source state {_state_text(src)}"
                )
            if dst not in state_set:
                raise ModelError(
                    f"{self.name}: transition ({_state_text(src)}, {ev}, {_state_text(dst)}) "
                    f"has unknown target state {_state_text(dst)}"
                )
            if ev not in by_name:
                raise ModelError(
                    f"{self.name}: transition ({_state_text(src)}, {ev}, {_state_text(dst)}) "
                    f"uses event {ev!r} that is not in the alphabet"
                )
            row = delta[src]
            if ev in row:
                if row[ev] == dst:
                    raise ModelError(
                        f"{self.name}: transition ({_state_text(src)}, {ev}, {_state_text(dst)}) "
                        "is listed twice"
                    )
                raise ModelError(
                    f"{self.name}: nondeterministic: state {_state_text(src)} has two "
                    f"transitions on {ev!r} (to {_state_text(row[ev])} and {_state_text(dst)})"
                )
            row[ev] = dst
        if self.initial is None:
            if states:
                raise ModelError(f"{self.name}: no initial state")
        elif self.initial not in state_set:
            raise ModelError(f"{self.name}: initial state {_state_text(self.initial)} is unknown")
        for m in self.marked:
            if m not in state_set:
                raise ModelError(f"{self.name}: marked state {_state_text(m)} is unknown")
        object.__setattr__(
            self, "_delta", MappingProxyType({s: MappingProxyType(r) for s, r in delta.items()})
        )
        object.__setattr__(self, "_events", MappingProxyType(by_name))

    # -- construction helpers -------------------------------------------------

    @classmethod
    def from_delta(
        cls,
        name: str,
        events: Iterable[Event],
        delta: Mapping[State, Mapping[str, State]],
        initial: State | None,
        marked: Iterable[State] = (),
        states: Iterable[State] | None = None,
    ) -> Automaton:
        """Build from a mapping ``state -> {event_name: target}``.

        ``states`` defaults to the keys of ``delta`` in their order, followed by any
        target not already listed.
        """
        if states is None:
            ordered: dict[State, None] = dict.fromkeys(delta)
            for row in delta.values():
                for t in row.values():
                    ordered.setdefault(t, None)
            if initial is not None:
                ordered.setdefault(initial, None)
            states = tuple(ordered)
        trans = tuple((s, e, t) for s, row in delta.items() for e, t in row.items())
        return cls(name, tuple(states), tuple(events), trans, initial, frozenset(marked))

    @classmethod
    def _from_indexed(
        cls,
        name: str,
        labels: Sequence[State],
        events: tuple[Event, ...],
        arcs: Iterable[tuple[int, str, int]],
        marked: Iterable[int],
    ) -> Automaton:
        """The automaton over ``labels`` (initial ``labels[0]``) with the transitions
        ``(source index, event name, target index)`` in order and the ``marked`` indices,
        *without* :meth:`__post_init__`'s checks: for the package's own algorithms, whose
        output is valid by construction (distinct labels, every index in range, at most
        one target per state and event, distinct event names). The checks hash every
        state four times a transition, and product states are nested tuples, whose hash
        Python does not cache: most of the time of building a supervisor.
        ``tests/des/test_automaton.py`` checks the result equals the checked constructor's.
        """
        rows: list[dict[str, State]] = [{} for _ in labels]
        trans: list[Transition] = []
        for s, ev, d in arcs:
            target = labels[d]
            rows[s][ev] = target
            trans.append((labels[s], ev, target))
        self = object.__new__(cls)
        put = object.__setattr__
        put(self, "name", name)
        put(self, "states", tuple(labels))
        put(self, "events", events)
        put(self, "transitions", tuple(trans))
        put(self, "initial", labels[0] if labels else None)
        put(self, "marked", frozenset(labels[i] for i in marked))
        put(self, "attributes", {})
        put(
            self,
            "_delta",
            MappingProxyType(
                {lab: MappingProxyType(row) for lab, row in zip(labels, rows, strict=True)}
            ),
        )
        put(self, "_events", MappingProxyType({e.name: e for e in events}))
        return self

    @classmethod
    def empty(cls, name: str, events: Iterable[Event]) -> Automaton:
        """The automaton with no states (empty language)."""
        return cls(name, (), tuple(events), (), None, frozenset())

    # -- data operations --------------------------------------------------------

    @property
    def is_empty(self) -> bool:
        return not self.states

    @property
    def num_states(self) -> int:
        return len(self.states)

    @property
    def num_transitions(self) -> int:
        return len(self.transitions)

    @property
    def event_names(self) -> tuple[str, ...]:
        return tuple(e.name for e in self.events)

    def event(self, name: str) -> Event:
        try:
            return self._events[name]
        except KeyError:
            raise ModelError(f"{self.name}: unknown event {name!r}") from None

    def has_event(self, name: str) -> bool:
        return name in self._events

    def has_state(self, state: State) -> bool:
        return state in self._delta

    def step(self, state: State, event: str) -> State | None:
        """δ(state, event), or ``None`` when undefined."""
        return self._delta[state].get(event)

    def enabled(self, state: State) -> Mapping[str, State]:
        """The outgoing transitions of ``state`` as ``{event_name: target}``."""
        return self._delta[state]

    @property
    def delta(self) -> Mapping[State, Mapping[str, State]]:
        return self._delta

    def controllable(self) -> frozenset[str]:
        return frozenset(e.name for e in self.events if e.controllable)

    def uncontrollable(self) -> frozenset[str]:
        return frozenset(e.name for e in self.events if not e.controllable)

    def observable(self) -> frozenset[str]:
        return frozenset(e.name for e in self.events if e.observable)

    def unobservable(self) -> frozenset[str]:
        return frozenset(e.name for e in self.events if not e.observable)

    def events_by_kind(self) -> dict[str, list[str]]:
        """Event names grouped as ``controllable``/``uncontrollable``/``unobservable``."""
        out: dict[str, list[str]] = {"controllable": [], "uncontrollable": [], "unobservable": []}
        for e in self.events:
            out["controllable" if e.controllable else "uncontrollable"].append(e.name)
            if not e.observable:
                out["unobservable"].append(e.name)
        return out

    def is_marked(self, state: State) -> bool:
        return state in self.marked

    def __iter__(self) -> Iterator[State]:
        return iter(self.states)

    def __len__(self) -> int:
        return len(self.states)

    def __repr__(self) -> str:
        return (
            f"Automaton({self.name!r}, states={self.num_states}, "
            f"events={len(self.events)}, transitions={self.num_transitions})"
        )

    def replace(self, **changes: Any) -> Automaton:
        """A copy with some fields changed (validated again)."""
        fields: dict[str, Any] = {
            "name": self.name,
            "states": self.states,
            "events": self.events,
            "transitions": self.transitions,
            "initial": self.initial,
            "marked": self.marked,
            "attributes": self.attributes,
        }
        fields.update(changes)
        return Automaton(**fields)

    def renamed(self, name: str) -> Automaton:
        return self.replace(name=name)

    def relabel(self, label: Callable[[State], State] | None = None) -> Automaton:
        """Rename the states.

        Without ``label``, states become strings: a tuple ``(a, b)`` becomes ``"a.b"``
        (nested tuples flattened) and other states ``str(state)``; if two states would
        collide they are numbered ``"0" .. "n-1"`` in state order instead.
        """
        if label is None:
            names = {s: _flat_name(s) for s in self.states}
            if len(set(names.values())) != len(names):
                names = {s: str(i) for i, s in enumerate(self.states)}
            mapping: Mapping[State, State] = names
        else:
            mapping = {s: label(s) for s in self.states}
            if len(set(mapping.values())) != len(mapping):
                raise ModelError(f"{self.name}: relabelling merges two states")
        return Automaton(
            self.name,
            tuple(mapping[s] for s in self.states),
            self.events,
            tuple((mapping[s], e, mapping[t]) for s, e, t in self.transitions),
            None if self.initial is None else mapping[self.initial],
            frozenset(mapping[m] for m in self.marked),
            _relabel_attributes(self.attributes, mapping),
        )

    def with_events(self, events: Iterable[Event]) -> Automaton:
        """The same automaton over a larger alphabet (events must cover the used ones)."""
        return self.replace(events=tuple(events))


#: The attribute kinds keyed by a ``(source, event, target)`` triple.
_BY_TRIPLE = ("transition", "probability")


def _relabel_attributes(
    attributes: Mapping[str, Mapping[Any, str]], mapping: Mapping[State, State]
) -> dict[str, Mapping[Any, str]]:
    """``attributes`` with their states renamed by ``mapping``: ``"state"`` by state,
    ``"transition"`` and ``"probability"`` by triple (entries of states not in
    ``mapping`` dropped); other kinds (by event name, or unknown) as they are."""
    out: dict[str, Mapping[Any, str]] = dict(attributes)
    if "state" in out:
        out["state"] = {mapping[s]: v for s, v in out["state"].items() if s in mapping}
    for kind in _BY_TRIPLE:
        if kind in out:
            out[kind] = {
                (mapping[s], e, mapping[t]): v
                for (s, e, t), v in out[kind].items()
                if s in mapping and t in mapping
            }
    return out


def _flat_name(state: State) -> str:
    if isinstance(state, tuple):
        return ".".join(_flat_name(s) for s in state)
    if isinstance(state, frozenset):
        return "{" + ",".join(sorted(_flat_name(s) for s in state)) + "}"
    return str(state)
