"""Unfolding the extended finite automata of a Waters module into plain automata.

A component with variables (a Waters EFA) becomes an :class:`~swarmdes.des.Automaton`
whose states are the pairs (location, valuation of its variables) *reachable* from
the initial location and the variables' initial values. From such a state an edge
``src -> dst`` on event ``e`` fires where its guards all hold; its actions then
update the variables, every right-hand side read in the old valuation (``x = e``,
``x += e``, ``x -= e``, ``x *= e``); a variable no action names keeps its value.

Semantics chosen (docs/formats.md, "Waters .wmod"):

* **Updates that leave the range disable the transition.** Waters reads an action
  as a constraint on the next-state value, and a next-state value outside the
  variable's range makes it false, so the transition "cannot be executed" (Waters'
  author on the Supremica tracker, Chalmers-Control-Automation-Mechatronics/Supremica
  issue 151). The same holds for two synchronised edges that assign one variable
  different values.
* **Shared variables compose.** Components that share a variable (directly or through
  a chain of variables) are unfolded *together*, as their synchronous product over
  the shared valuation: an event in several of their alphabets needs an enabled edge
  in each. Of one kind, the result is one automaton named ``A||B`` standing where
  ``A`` stood; of different kinds, :mod:`.wmod_kinds` decides which components and
  variables each automaton covers, and which variables it leaves to another
  (``untracked``).
* **Marking.** A state is marked when every location in it is marked (a component
  without ``:accepting`` in its alphabet has all locations marked) and every variable
  with a ``<VariableMarking>`` for ``:accepting`` satisfies it.
* Each variable needs exactly one initial value (``<VariableInitial>``), each
  component exactly one initial location. Two edges of one state on one event that
  lead to different (location, valuation) pairs are refused as nondeterministic,
  naming the state and event. :func:`unfold_nd` (for :func:`.wmod.read_wmod_nd`)
  keeps them instead: several initial locations and initial values give an initial
  state per combination (Waters' variable automata have several initial states,
  Supremica issue 90), and such an event a transition to each pair. A variable no
  component uses is ignored, unless it has a marking predicate (refused: it would
  constrain every state).

The unfolding counts states and transitions against the reader's limits
(:class:`~swarmdes.des.formats.limits.ReadLimits`, ``SWARMDES_MAX_STATES``) and stops
with an error naming the limit before it runs away.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, NamedTuple

from ..automaton import Automaton
from ..errors import FormatError, ModelError
from ..nondeterministic import NondeterministicAutomaton
from .wmod_expr import Expr, ExprError, Value, VarSlot, compile_expr
from .wmod_graph import expr_variables

if TYPE_CHECKING:
    from ..events import Event
    from .wmod_read import Component, ModuleReader, VarNames

__all__ = ["unfold", "unfold_nd"]

Valuation = tuple[Value, ...]
Where = str | None
_Fn = Callable[[Sequence[Value]], Value]


def _state_name(locs: Sequence[str], names: Sequence[str], vals: Valuation) -> str:
    base = ".".join(locs)
    if not names:
        return base
    return base + "{" + ",".join(f"{n}={v}" for n, v in zip(names, vals, strict=True)) + "}"


class _Unfolded(NamedTuple):
    name: str
    states: tuple[str, ...]
    events: tuple[Event, ...]
    transitions: tuple[tuple[str, str, str], ...]
    initials: tuple[str, ...]
    marked: frozenset[str]


def unfold(
    reader: ModuleReader,
    members: list[Component],
    var_names: list[str],
    *,
    name: str | None = None,
    untracked: frozenset[str] = frozenset(),
    marking_members: frozenset[int] | None = None,
    marking_vars: frozenset[str] | None = None,
    note: str = "",
    nd_hint: bool = False,
) -> Automaton:
    """The reachable plain automaton of ``members`` over the variables ``var_names``.

    ``untracked`` variables are left to other automata (:mod:`.wmod_kinds`): a guard
    that reads one is dropped (the automaton allows more, the one tracking the
    variable restricts) and an action that assigns one is dropped. A state is marked
    when the locations of the members numbered in ``marking_members`` (default: all)
    are marked and the predicates of the ``marking_vars`` (default: all of
    ``var_names``) hold. ``name`` defaults to the members' names joined by ``||``;
    ``note`` is added to a nondeterminism error, and with ``nd_hint`` that error and
    one on several initial values point to :func:`.wmod.read_wmod_nd`."""
    u = _unfold(
        reader,
        members,
        var_names,
        name=name,
        untracked=untracked,
        marking_members=marking_members,
        marking_vars=marking_vars,
        note=note,
        nd_hint=nd_hint,
        nondeterministic=False,
    )
    where0, line0 = members[0].where, members[0].line
    try:
        return Automaton(
            u.name, u.states, u.events, u.transitions, next(iter(u.initials), None), u.marked
        )
    except ModelError as err:  # defensive
        raise FormatError(str(err), where0, line0) from None


def unfold_nd(
    reader: ModuleReader, members: list[Component], var_names: list[str]
) -> NondeterministicAutomaton:
    """:func:`unfold` keeping nondeterminism: every combination of the members' initial
    locations and the variables' initial values is an initial state, and an event
    whose enabled edges lead to several (location, valuation) pairs gets a
    transition to each."""
    u = _unfold(reader, members, var_names, nondeterministic=True)
    try:
        return NondeterministicAutomaton(
            u.name, u.states, u.events, u.transitions, frozenset(u.initials), u.marked
        )
    except ModelError as err:  # defensive
        raise FormatError(str(err), members[0].where, members[0].line) from None


def _unfold(
    reader: ModuleReader,
    members: list[Component],
    var_names: list[str],
    *,
    nondeterministic: bool,
    name: str | None = None,
    untracked: frozenset[str] = frozenset(),
    marking_members: frozenset[int] | None = None,
    marking_vars: frozenset[str] | None = None,
    note: str = "",
    nd_hint: bool = False,
) -> _Unfolded:
    slots = {n: k for k, n in enumerate(var_names)}
    atoms: dict[str, Value] = {}
    for var in reader.variables.values():
        for v in var.values:
            if isinstance(v, str):
                atoms[v] = v
    domains = [frozenset(reader.variables[n].values) for n in var_names]

    def lookup_for(
        scope: dict[str, Value], names: VarNames, local: dict[str, int]
    ) -> Callable[[str, int], Value | VarSlot]:
        def lookup(ident: str, line: int) -> Value | VarSlot:
            if ident in scope:
                return scope[ident]
            full = names.resolve(ident)
            if full is not None:
                if full in local:
                    return VarSlot(local[full], ident)
                raise ExprError(f"variable {ident!r} is not in scope here", line)
            if ident in atoms:
                return atoms[ident]
            raise ExprError(f"unknown name {ident!r}", line)

        return lookup

    def compile_at(
        expr: Expr, scope: dict[str, Value], names: VarNames, local: dict[str, int], where: Where
    ) -> _Fn:
        try:
            fn = compile_expr(expr, lookup_for(scope, names, local))
        except ExprError as e:
            raise FormatError(e.message, where, e.line) from None

        def located(vals: Sequence[Value]) -> Value:
            try:
                return fn(vals)
            except ExprError as e:  # division by zero, an atom compared with an integer
                raise FormatError(e.message, where, e.line) from None

        return located

    def predicate_at(
        expr: Expr, scope: dict[str, Value], names: VarNames, local: dict[str, int], where: Where
    ) -> _Fn:
        """A guard, initial or marking predicate: its value must be an integer (a
        boolean), or an atom or a range would count as true, silently."""
        fn = compile_at(expr, scope, names, local, where)
        line = expr.line

        def truth(vals: Sequence[Value]) -> Value:
            value = fn(vals)
            if isinstance(value, bool) or not isinstance(value, int):
                raise FormatError(
                    f"a predicate has the value {value!r}, not true or false", where, line
                )
            return value

        return truth

    # initial values and marking predicates of the variables
    initial: list[list[Value]] = []
    markings: list[tuple[int, _Fn]] = []
    for k, vname in enumerate(var_names):
        var = reader.variables[vname]
        if var.initial is None:
            raise FormatError(f"variable {vname!r} has no <VariableInitial>", var.where, var.line)
        pred = predicate_at(var.initial, var.scope, var.names, {vname: 0}, var.where)
        starts = [v for v in var.values if pred((v,))]
        if not starts or (len(starts) > 1 and not nondeterministic):
            shown = ", ".join(map(str, starts[:5])) + (", ..." if len(starts) > 5 else "")
            # several initial values are several initial states (Waters' variable
            # automata have them, Supremica issue 90): the nondeterministic reading
            need = "at least one" if nondeterministic else "exactly one"
            hint = "; read_wmod_nd reads them as several initial states" if nd_hint else ""
            raise FormatError(
                f"variable {vname!r} has {len(starts)} initial values ({shown}); "
                f"the unfolding needs {need}{hint}",
                var.where,
                var.line,
            )
        initial.append(starts)
        if var.marking is not None and (marking_vars is None or vname in marking_vars):
            markings.append(
                (k, predicate_at(var.marking, var.scope, var.names, {vname: 0}, var.where))
            )

    # the edges of each member, compiled (without what reads or assigns `untracked`)
    Action = tuple[int, str, _Fn, int, Where]
    Compiled = tuple[str, list[_Fn], list[Action], int]
    edges: list[dict[tuple[str, str], list[Compiled]]] = []
    for m in members:
        table: dict[tuple[str, str], list[Compiled]] = {}
        for e in m.edges:
            guards = [
                predicate_at(g, m.scope, m.names, slots, m.where)
                for g in e.guards
                if not untracked.intersection(expr_variables(m, g))
            ]
            actions: list[Action] = []
            for var_name, op, rhs, line in e.actions:
                if var_name in untracked:
                    continue
                if untracked.intersection(expr_variables(m, rhs)):  # defensive: wmod_kinds
                    raise FormatError(
                        f"component {m.name!r}: {var_name!r} is assigned from a variable "
                        "tracked elsewhere",
                        m.where,
                        line,
                    )
                fn = compile_at(rhs, m.scope, m.names, slots, m.where)
                actions.append((slots[var_name], op, fn, line, m.where))
            for ev, _ in e.events:
                table.setdefault((e.src, ev), []).append((e.dst, guards, actions, e.line))
        edges.append(table)
    alphabet = sorted({ev for m in members for ev in m.alphabet}, key=lambda n: reader.order[n])
    users = {ev: [k for k, m in enumerate(members) if ev in m.alphabet] for ev in alphabet}
    marked_locs = [m.marked if m.accepting_in_alphabet else set(m.nodes) for m in members]
    counted = range(len(members)) if marking_members is None else sorted(marking_members)
    name = "||".join(m.name for m in members) if name is None else name
    events = tuple(reader.events[ev] for ev in alphabet)
    if any(not m.nodes for m in members):
        return _Unfolded(name, (), events, (), (), frozenset())
    line0, where0 = members[0].line, members[0].where
    # the initial states: one unless read nondeterministically, where every member's
    # initial location and every variable's initial value combine (counted first)
    choices = [[n for n, _ in m.initial] for m in members]
    count = math.prod(len(c) for c in choices) * math.prod(len(v) for v in initial)
    reader.limits.check("states", count, where0, line0)
    order = [
        (locs, vals) for locs in itertools.product(*choices) for vals in itertools.product(*initial)
    ]
    index = {start: k for k, start in enumerate(order)}
    transitions: list[tuple[int, str, int]] = []

    def step(
        locs: tuple[str, ...], vals: Valuation, ev: str
    ) -> list[tuple[tuple[str, ...], Valuation]]:
        options = []
        for k in users[ev]:
            enabled = []
            for dst, guards, actions, _ in edges[k].get((locs[k], ev), ()):
                if all(g(vals) for g in guards):
                    enabled.append((k, dst, actions))
            if not enabled:
                return []
            options.append(enabled)
        targets: dict[tuple[tuple[str, ...], Valuation], None] = {}  # in edge order
        for combo in itertools.product(*options):
            new_locs = list(locs)
            assigned: dict[int, Value] = {}
            ok = True
            for k, dst, actions in combo:
                new_locs[k] = dst
                for slot, op, fn, aline, awhere in actions:
                    try:
                        value = _apply(op, vals[slot], fn(vals), aline)
                    except ExprError as e:
                        raise FormatError(e.message, awhere, e.line) from None
                    if assigned.get(slot, value) != value:
                        ok = False  # two edges assign different values: no next state
                    assigned[slot] = value
            if not ok or any(v not in domains[s] for s, v in assigned.items()):
                continue  # out of range: the transition is disabled (Supremica #151)
            new_vals = list(vals)
            for s, v in assigned.items():
                new_vals[s] = v
            targets[(tuple(new_locs), tuple(new_vals))] = None
        return list(targets)

    pos = 0
    while pos < len(order):
        locs, vals = order[pos]
        for ev in alphabet:
            targets = step(locs, vals, ev)
            if len(targets) > 1 and not nondeterministic:
                shown = " and ".join(
                    sorted(_state_name(t[0], var_names, t[1]) for t in targets)[:2]
                )
                raise FormatError(
                    f"component {name!r}: nondeterministic: state "
                    f"{_state_name(locs, var_names, vals)!r} has several transitions on "
                    f"{ev!r} (to {shown}){note}"
                    + (
                        "; read it with read_wmod_nd (a NondeterministicAutomaton)"
                        if nd_hint
                        else ""
                    ),
                    where0,
                    line0,
                )
            for target in targets:
                j = index.get(target)
                if j is None:
                    j = index[target] = len(order)
                    order.append(target)
                    reader.limits.check("states", len(order), where0, line0)
                transitions.append((pos, ev, j))
                reader.limits.check("transitions", len(transitions), where0, line0)
        pos += 1
    names = [_state_name(locs, var_names, vals) for locs, vals in order]
    if len(set(names)) != len(names):
        raise FormatError(f"component {name!r}: unfolded state names collide", where0, line0)
    marked = set()
    for (locs, vals), sname in zip(order, names, strict=True):
        if all(locs[k] in marked_locs[k] for k in counted) and all(
            fn((vals[k],)) for k, fn in markings
        ):
            marked.add(sname)
    return _Unfolded(
        name,
        tuple(names),
        events,
        tuple((names[s], ev, names[d]) for s, ev, d in transitions),
        tuple(names[:count]),
        frozenset(marked),
    )


def _apply(op: str, old: Value, rhs: Value, line: int) -> Value:
    if isinstance(rhs, range):  # x = 0..3 would disable the edge silently (out of range)
        raise ExprError(f"{op!r} assigns the range {rhs.start}..{rhs.stop - 1}", line)
    if op == "=":
        return rhs
    if isinstance(old, int) and isinstance(rhs, int) and not isinstance(rhs, bool):
        if op == "+=":
            return old + rhs
        if op == "-=":
            return old - rhs
        return old * rhs
    raise ExprError(f"{op!r} needs integers, got {old!r} and {rhs!r}", line)
