"""Synchronous product (parallel composition) of automata.

Definition: Cassandras & Lafortune (2008), Sec. 2.3.2. A shared event occurs only
when every component that has it in its alphabet can take it; a private event moves
its component alone. Only the reachable part is built, on the fly, and product
states are tuples with one entry per component.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import Any

from .automaton import Automaton, State
from .errors import ConstructionTooLarge, ModelError
from .events import Event, merge_alphabets
from .exploration import explore

__all__ = ["product", "product_successors", "lift"]

_UNBOUNDED = sys.maxsize  # no limit: a compare that never fires


def product_successors(
    automata: Sequence[Automaton], events: Sequence[Event] | None = None
) -> tuple[tuple[Event, ...], object]:
    """The merged alphabet and a successor function over product tuples.

    The successor function yields ``(event_name, next_tuple)`` in alphabet order.
    """
    alphabet = merge_alphabets((a.events for a in automata), where="product")
    if events is not None:
        alphabet = tuple(events)
    users: list[tuple[str, tuple[int, ...]]] = []
    for e in alphabet:
        idx = tuple(i for i, a in enumerate(automata) if a.has_event(e.name))
        users.append((e.name, idx))
    deltas = [a.delta for a in automata]

    def successors(state: tuple[State, ...]) -> Iterator[tuple[str, tuple[State, ...]]]:
        rows = [deltas[i][s] for i, s in enumerate(state)]
        for name, idx in users:
            # the next tuple is built only once the event is known enabled (most are
            # not: a product state enables a few of the alphabet's events)
            for i in idx:
                if name not in rows[i]:
                    break
            else:
                nxt = list(state)
                for i in idx:
                    nxt[i] = rows[i][name]
                yield name, tuple(nxt)

    return alphabet, successors


def product(
    *automata: Automaton,
    name: str | None = None,
    max_states: int | None = None,
    max_transitions: int | None = None,
) -> Automaton:
    """The reachable synchronous product ``G1 || G2 || ... || Gn``.

    A single automaton is returned as a one-component product (states become
    1-tuples) so that product states are uniformly tuples. Raises
    :class:`ModelError` if an event is controllable in one component and
    uncontrollable in another. If any component is empty the product is empty.
    A product of ``k`` automata of ``n`` states can have ``n^k`` (Sec. 2.3.2): past
    ``max_states`` states or ``max_transitions`` transitions (counted as the product
    is explored, after each state) it stops with :class:`ConstructionTooLarge`
    (``None``, the default: no limit).
    """
    if not automata:
        raise ModelError("product of no automata")
    if len(automata) == 1 and isinstance(automata[0], (list, tuple)):
        automata = tuple(automata[0])
    label = name or "||".join(a.name for a in automata)
    alphabet, successors = product_successors(automata)
    if any(a.is_empty for a in automata):
        return Automaton.empty(label, alphabet)
    init = tuple(a.initial for a in automata)
    if max_states is None and max_transitions is None:
        ex: Any = explore(init, successors)  # type: ignore[arg-type]
        order, edges = ex.order, ex.edges
    else:
        order, edges = _bounded(init, successors, label, max_states, max_transitions)  # type: ignore[arg-type]
    marked = frozenset(
        s for s in order if all(a.is_marked(c) for a, c in zip(automata, s, strict=True))
    )
    transitions = tuple((s, e, t) for s in order for e, t in edges[s])
    return Automaton(label, order, alphabet, transitions, init, marked)


def _bounded(
    init: tuple[State, ...],
    successors: Callable[[tuple[State, ...]], Iterable[tuple[str, tuple[State, ...]]]],
    label: str,
    max_states: int | None,
    max_transitions: int | None,
) -> tuple[tuple[tuple[State, ...], ...], dict[tuple[State, ...], list[tuple[str, Any]]]]:
    """:func:`~.exploration.explore` (the same breadth-first order) held to the limits."""
    cap_states = _UNBOUNDED if max_states is None else max_states
    cap_transitions = _UNBOUNDED if max_transitions is None else max_transitions
    edges: dict[tuple[State, ...], list[tuple[str, Any]]] = {init: []}
    order = [init]
    count = 0
    for state in order:  # the list grows as states are found: breadth first
        out = edges[state]
        for ev, nxt in successors(state):
            out.append((ev, nxt))
            if nxt not in edges:
                edges[nxt] = []
                order.append(nxt)
        count += len(out)
        if len(order) > cap_states:
            raise ConstructionTooLarge("product", label, "states", cap_states)
        if count > cap_transitions:
            raise ConstructionTooLarge("product", label, "transitions", cap_transitions)
    return tuple(order), edges


def lift(automaton: Automaton, events: Iterable[Event]) -> Automaton:
    """Inverse projection: extend the alphabet with ``events`` as self-loops everywhere.

    This is libFAUDES's ``InvProject``: the new events may occur in every state
    without changing it, so the lifted language is P^{-1}(L).
    """
    extra = [e for e in events if not automaton.has_event(e.name)]
    alphabet = merge_alphabets([automaton.events, extra], where=automaton.name)
    loops = tuple((s, e.name, s) for s in automaton.states for e in extra)
    return automaton.replace(events=alphabet, transitions=automaton.transitions + loops)
