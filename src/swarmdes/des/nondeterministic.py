"""Nondeterministic automata: several initial states, several targets per event.

libFAUDES generators and DESops automata may be nondeterministic (Cassandras &
Lafortune, *Introduction to Discrete Event Systems*, 2nd ed., 2008, Sec. 2.2.4:
``G_nd = (X, E ∪ {ε}, f_nd, x0, Xm)`` with ``f_nd: X × E → 2^X`` and a set of initial
states). :class:`NondeterministicAutomaton` holds such a model, validated when built.
The operations defined for it are here: :func:`nd_product` (synchronous product,
Sec. 2.3.2, which needs no determinism), :func:`nd_projection` (natural projection,
the erased events folded into their targets' unobservable reach, Sec. 2.5.1),
:func:`determinize` (the subset construction / observer, Sec. 2.3.4 and 2.5.2),
:func:`nd_accessible`, :func:`nd_coaccessible`, :func:`nd_trim` (Sec. 2.3.1) and
:func:`nd_is_included` (language inclusion, through the determinized automata).

Everything that needs determinism (supervisor synthesis, controllability checks,
code generation, the RBTS game) takes an :class:`~swarmdes.des.Automaton`;
:func:`require_deterministic` converts a model that is in fact deterministic and
refuses one that is not with a :class:`ModelError` naming the operation and the
first state where determinism fails.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from .automaton import Automaton, State, Transition, _flat_name, _relabel_attributes
from .errors import ConstructionTooLarge, ModelError
from .events import Event, merge_alphabets
from .reach import trim

__all__ = [
    "NondeterministicAutomaton",
    "ConstructionTooLarge",
    "as_nondeterministic",
    "require_deterministic",
    "determinize",
    "nd_product",
    "nd_projection",
    "nd_accessible",
    "nd_coaccessible",
    "nd_trim",
    "nd_is_included",
]


def _text(state: State) -> str:
    return state if isinstance(state, str) else repr(state)


#: How many states a reason of :meth:`NondeterministicAutomaton.nondeterminism` names:
#: a file with 100 000 initial states must not give a 100 000-name error line.
_NAMED = 5


def _listed(states: Iterable[State]) -> str:
    """Up to :data:`_NAMED` state names, then ``...`` and the count."""
    names = [_text(s) for s in states]
    if len(names) <= _NAMED:
        return ", ".join(names)
    return f"{', '.join(names[:_NAMED])}, ... ({len(names)} in all)"


class _Budget:
    """Counts what a construction builds against its limits (``None``: unbounded)."""

    def __init__(
        self, operation: str, model: str, max_states: int | None, max_transitions: int | None
    ) -> None:
        self.operation, self.model = operation, model
        self.max_states, self.max_transitions = max_states, max_transitions

    def check(self, states: int, transitions: int) -> None:
        for what, count, limit in (
            ("states", states, self.max_states),
            ("transitions", transitions, self.max_transitions),
        ):
            if limit is not None and count > limit:
                raise ConstructionTooLarge(self.operation, self.model, what, limit)


@dataclass(frozen=True, eq=False)
class NondeterministicAutomaton:
    """An automaton with a set of initial states and a transition *relation*.

    Parameters are those of :class:`~swarmdes.des.Automaton` except ``initials``
    (a set of states, possibly empty) and ``transitions``, where a ``(state, event)``
    pair may have several targets. A triple listed twice, an unknown state or event
    is a :class:`ModelError` naming it.
    """

    name: str
    states: tuple[State, ...]
    events: tuple[Event, ...]
    transitions: tuple[Transition, ...]
    initials: frozenset[State]
    marked: frozenset[State] = frozenset()
    attributes: Mapping[str, Mapping[Any, str]] = field(
        default_factory=dict, repr=False, compare=False
    )
    _succ: Mapping[State, Mapping[str, tuple[State, ...]]] = field(
        init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        states = tuple(self.states)
        object.__setattr__(self, "states", states)
        object.__setattr__(self, "events", tuple(self.events))
        object.__setattr__(self, "transitions", tuple(self.transitions))
        object.__setattr__(self, "initials", frozenset(self.initials))
        object.__setattr__(self, "marked", frozenset(self.marked))
        succ: dict[State, dict[str, list[State]]] = {}
        for s in states:
            if s in succ:
                raise ModelError(f"{self.name}: state {_text(s)} is listed twice")
            succ[s] = {}
        names = set()
        for e in self.events:
            if e.name in names:
                raise ModelError(f"{self.name}: event {e.name!r} is listed twice")
            names.add(e.name)
        seen: set[Transition] = set()
        for t in self.transitions:
            src, ev, dst = t
            if src not in succ or dst not in succ:
                bad = src if src not in succ else dst
                raise ModelError(
                    f"{self.name}: transition ({_text(src)}, {ev}, {_text(dst)}) "
                    f"has unknown state {_text(bad)}"
                )
            if ev not in names:
                raise ModelError(
                    f"{self.name}: transition ({_text(src)}, {ev}, {_text(dst)}) uses "
                    f"event {ev!r} that is not in the alphabet"
                )
            if t in seen:
                raise ModelError(
                    f"{self.name}: transition ({_text(src)}, {ev}, {_text(dst)}) is listed twice"
                )
            seen.add(t)
            succ[src].setdefault(ev, []).append(dst)
        for what, group in (("initial", self.initials), ("marked", self.marked)):
            for s in group:
                if s not in succ:
                    raise ModelError(f"{self.name}: {what} state {_text(s)} is unknown")
        frozen = {s: MappingProxyType({e: tuple(v) for e, v in r.items()}) for s, r in succ.items()}
        object.__setattr__(self, "_succ", MappingProxyType(frozen))

    @property
    def num_states(self) -> int:
        return len(self.states)

    @property
    def num_transitions(self) -> int:
        return len(self.transitions)

    @property
    def event_names(self) -> tuple[str, ...]:
        return tuple(e.name for e in self.events)

    def successors(self, state: State, event: str) -> tuple[State, ...]:
        """The targets of ``state`` on ``event`` (empty when none)."""
        return self._succ[state].get(event, ())

    def enabled(self, state: State) -> Mapping[str, tuple[State, ...]]:
        """The outgoing transitions of ``state`` as ``{event: targets}``."""
        return self._succ[state]

    def nondeterminism(self) -> str | None:
        """Why this is not deterministic, or ``None`` if it is: the initial states
        (several, or none while there are states) and the first state, in state
        order, with several targets on one event, whichever of the two fail,
        joined by ``"; "``."""
        reasons = []
        if len(self.initials) > 1:
            names = _listed(sorted(self.initials, key=_text))
            reasons.append(f"{len(self.initials)} initial states ({names})")
        elif not self.initials and self.states:
            reasons.append("no initial state")
        reasons += self._first_branching()
        return "; ".join(reasons) if reasons else None

    def _first_branching(self) -> list[str]:
        for s in self.states:
            for ev, targets in self._succ[s].items():
                if len(targets) > 1:
                    return [
                        f"state {_text(s)} has {len(targets)} transitions on {ev!r} "
                        f"(to {_listed(targets)})"
                    ]
        return []

    @property
    def is_deterministic(self) -> bool:
        return self.nondeterminism() is None

    def to_automaton(self, operation: str = "this operation") -> Automaton:
        """The same model as an :class:`Automaton`; :class:`ModelError` naming
        ``operation`` if it is nondeterministic."""
        return require_deterministic(self, operation)

    def events_by_kind(self) -> dict[str, list[str]]:
        out: dict[str, list[str]] = {"controllable": [], "uncontrollable": [], "unobservable": []}
        for e in self.events:
            out["controllable" if e.controllable else "uncontrollable"].append(e.name)
            if not e.observable:
                out["unobservable"].append(e.name)
        return out

    def relabel(self) -> NondeterministicAutomaton:
        """States renamed to strings as :meth:`Automaton.relabel` names them: a pair
        ``(a, b)`` becomes ``"a.b"`` (the nested pairs of repeated :func:`nd_product`
        flattened), a frozenset ``{a, b}`` becomes ``"{a,b}"``; numbered ``"0".."n-1"``
        if two would collide. The attributes follow their states, as
        :meth:`Automaton.relabel` keeps them."""
        names = {s: _flat_name(s) for s in self.states}
        if len(set(names.values())) != len(names):
            names = {s: str(i) for i, s in enumerate(self.states)}
        return NondeterministicAutomaton(
            self.name,
            tuple(names[s] for s in self.states),
            self.events,
            tuple((names[a], e, names[b]) for a, e, b in self.transitions),
            frozenset(names[s] for s in self.initials),
            frozenset(names[s] for s in self.marked),
            _relabel_attributes(self.attributes, names),
        )

    def __repr__(self) -> str:
        return (
            f"NondeterministicAutomaton({self.name!r}, states={self.num_states}, "
            f"initials={len(self.initials)}, transitions={self.num_transitions})"
        )


def as_nondeterministic(model: Automaton | NondeterministicAutomaton) -> NondeterministicAutomaton:
    """``model`` as a :class:`NondeterministicAutomaton` (an Automaton is one)."""
    if isinstance(model, NondeterministicAutomaton):
        return model
    initials = frozenset() if model.initial is None else frozenset({model.initial})
    return NondeterministicAutomaton(
        model.name,
        model.states,
        model.events,
        model.transitions,
        initials,
        model.marked,
        model.attributes,
    )


def require_deterministic(
    model: Automaton | NondeterministicAutomaton, operation: str
) -> Automaton:
    """``model`` as an :class:`Automaton` for ``operation`` (e.g. ``"supcon"``).

    Raises :class:`ModelError` naming the operation, the model and why it is not
    deterministic; :func:`determinize` gives a deterministic automaton of the same
    languages."""
    if isinstance(model, Automaton):
        return model
    why = model.nondeterminism()
    if why is not None:
        raise ModelError(
            f"{operation} needs a deterministic automaton; {model.name} is nondeterministic: "
            f"{why} (determinize it first: 'swarmdes convert --determinize IN OUT' or "
            "swarmdes.des.determinize)"
        )
    (initial,) = model.initials or (None,)
    return Automaton(
        model.name,
        model.states,
        model.events,
        model.transitions,
        initial,
        model.marked,
        model.attributes,
    )


def _closure(
    model: NondeterministicAutomaton, start: Iterable[State], hidden: frozenset[str]
) -> frozenset[State]:
    seen = set(start)
    stack = list(seen)
    while stack:
        s = stack.pop()
        for ev, targets in model.enabled(s).items():
            if ev in hidden:
                for t in targets:
                    if t not in seen:
                        seen.add(t)
                        stack.append(t)
    return frozenset(seen)


def determinize(
    model: Automaton | NondeterministicAutomaton,
    hidden: Iterable[str] = (),
    name: str | None = None,
    *,
    max_states: int | None = None,
    max_transitions: int | None = None,
) -> Automaton:
    """The subset construction: a deterministic automaton with ``L`` and ``L_m`` of
    ``model`` (projected onto the events not in ``hidden``, which are erased).

    States are frozensets of ``model``'s states (relabel for files); a state is
    marked when it holds a marked state. Cassandras & Lafortune 2008, Sec. 2.3.4.
    The construction can have ``2^n`` states for ``n`` (the same section): past
    ``max_states`` states or ``max_transitions`` transitions it stops with
    :class:`ConstructionTooLarge` (``None``: no limit)."""
    nd = as_nondeterministic(model)
    erased = frozenset(hidden)
    kept = tuple(e for e in nd.events if e.name not in erased)
    label = name or f"det({nd.name})"
    if not nd.initials:
        return Automaton.empty(label, kept)
    budget = _Budget("determinize", nd.name, max_states, max_transitions)
    rank = {e.name: k for k, e in enumerate(kept)}
    start = _closure(nd, nd.initials, erased)
    order: list[frozenset[State]] = [start]
    seen = {start}
    queue = deque(order)
    trans: list[Transition] = []
    while queue:
        block = queue.popleft()
        # the events enabled in the block, from its states' own transitions: a
        # block costs what leaves it, not the whole alphabet
        targets: dict[str, set[State]] = {}
        for s in block:
            for ev, dsts in nd.enabled(s).items():
                if ev in rank:
                    targets.setdefault(ev, set()).update(dsts)
        for ev in sorted(targets, key=rank.__getitem__):
            nxt = _closure(nd, targets[ev], erased) if erased else frozenset(targets[ev])
            trans.append((block, ev, nxt))
            if nxt not in seen:
                seen.add(nxt)
                order.append(nxt)
                queue.append(nxt)
        budget.check(len(order), len(trans))
    marked = frozenset(b for b in order if b & nd.marked)
    return Automaton(label, tuple(order), kept, tuple(trans), start, marked)


def nd_projection(
    model: Automaton | NondeterministicAutomaton, keep: Iterable[str]
) -> NondeterministicAutomaton:
    """The natural projection onto the events ``keep`` without determinizing: the
    same states, erased events folded into the unobservable reach (Sec. 2.5.1)."""
    nd = as_nondeterministic(model)
    kept_names = frozenset(keep)
    erased = frozenset(e.name for e in nd.events if e.name not in kept_names)
    closure = {s: _closure(nd, (s,), erased) for s in nd.states}
    trans: list[Transition] = []
    for s in nd.states:
        for ev in sorted(kept_names & set(nd.event_names)):
            targets: set[State] = set()
            for p in closure[s]:
                for t in nd.successors(p, ev):
                    targets |= closure[t]
            trans.extend((s, ev, t) for t in nd.states if t in targets)
    initials = frozenset(t for s in nd.initials for t in closure[s])
    marked = frozenset(s for s in nd.states if closure[s] & nd.marked)
    events = tuple(e for e in nd.events if e.name in kept_names)
    return NondeterministicAutomaton(
        f"P({nd.name})", nd.states, events, tuple(trans), initials, marked
    )


def nd_product(
    a: Automaton | NondeterministicAutomaton,
    b: Automaton | NondeterministicAutomaton,
    *,
    max_states: int | None = None,
    max_transitions: int | None = None,
) -> NondeterministicAutomaton:
    """The synchronous product (shared events together, the others interleaved),
    reachable part, states as pairs. Sec. 2.3.2. Past ``max_states`` states or
    ``max_transitions`` transitions it stops with :class:`ConstructionTooLarge`
    (``None``: no limit)."""
    x, y = as_nondeterministic(a), as_nondeterministic(b)
    events = merge_alphabets([x.events, y.events])
    rank = {e.name: k for k, e in enumerate(events)}
    in_x, in_y = set(x.event_names), set(y.event_names)
    budget = _Budget("nd_product", f"{x.name}||{y.name}", max_states, max_transitions)
    starts = [(p, q) for p in x.states if p in x.initials for q in y.states if q in y.initials]
    seen: dict[tuple[State, State], None] = dict.fromkeys(starts)
    budget.check(len(seen), 0)
    stack = list(starts)
    trans: list[Transition] = []
    while stack:
        p, q = stack.pop()
        px, qy = x.enabled(p), y.enabled(q)
        # the events that can occur here: enabled in p (and in q when shared), or
        # private to y and enabled in q; in alphabet order, as the whole alphabet
        # would give them, at the cost of what is enabled
        names = [ev for ev in px if ev not in in_y or ev in qy]
        names += [ev for ev in qy if ev not in in_x]
        for ev in sorted(names, key=rank.__getitem__):
            left = px[ev] if ev in in_x else (p,)
            right = qy[ev] if ev in in_y else (q,)
            for p2 in left:
                for q2 in right:
                    nxt = (p2, q2)
                    trans.append(((p, q), ev, nxt))
                    if nxt not in seen:
                        seen[nxt] = None
                        stack.append(nxt)
        budget.check(len(seen), len(trans))
    states = tuple(seen)
    marked = frozenset(s for s in states if s[0] in x.marked and s[1] in y.marked)
    return NondeterministicAutomaton(
        f"{x.name}||{y.name}", states, events, tuple(trans), frozenset(starts), marked
    )


def _restrict(
    nd: NondeterministicAutomaton, keep: set[State], label: str
) -> NondeterministicAutomaton:
    states = tuple(s for s in nd.states if s in keep)
    trans = tuple(t for t in nd.transitions if t[0] in keep and t[2] in keep)
    return NondeterministicAutomaton(
        label, states, nd.events, trans, nd.initials & keep, nd.marked & keep
    )


def nd_accessible(model: NondeterministicAutomaton) -> NondeterministicAutomaton:
    """The part reachable from the initial states."""
    seen = set(model.initials)
    stack = list(seen)
    while stack:
        s = stack.pop()
        for targets in model.enabled(s).values():
            for t in targets:
                if t not in seen:
                    seen.add(t)
                    stack.append(t)
    return _restrict(model, seen, model.name)


def nd_coaccessible(model: NondeterministicAutomaton) -> NondeterministicAutomaton:
    """The part from which a marked state can be reached."""
    back: dict[State, list[State]] = {s: [] for s in model.states}
    for s, _ev, t in model.transitions:
        back[t].append(s)
    seen = set(model.marked)
    stack = list(seen)
    while stack:
        t = stack.pop()
        for s in back[t]:
            if s not in seen:
                seen.add(s)
                stack.append(s)
    return _restrict(model, seen, model.name)


def nd_trim(model: NondeterministicAutomaton) -> NondeterministicAutomaton:
    """Accessible and coaccessible part."""
    return nd_coaccessible(nd_accessible(model))


def nd_is_included(
    a: Automaton | NondeterministicAutomaton,
    b: Automaton | NondeterministicAutomaton,
    marked: bool = True,
) -> bool:
    """``L_m(a) ⊆ L_m(b)`` (``marked``) or ``L(a) ⊆ L(b)``, over ``a``'s events."""
    da, db = determinize(a), determinize(b)
    if da.initial is None:
        return True
    if marked:
        da = _trim_det(da)
        if da.initial is None:
            return True
    if db.initial is None:
        return False
    seen = {(da.initial, db.initial)}
    stack = list(seen)
    while stack:
        p, q = stack.pop()
        if marked and p in da.marked and q not in db.marked:
            return False
        for ev, p2 in da.enabled(p).items():
            q2 = db.step(q, ev) if db.has_event(ev) else q
            if q2 is None:
                return False
            if (p2, q2) not in seen:
                seen.add((p2, q2))
                stack.append((p2, q2))
    return True


def _trim_det(a: Automaton) -> Automaton:
    return trim(a)
