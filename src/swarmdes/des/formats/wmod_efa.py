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
  in each. The result is one automaton named ``A||B`` standing where ``A`` stood.
  They must be of one kind (all PLANT, or all SPEC, ...); otherwise the module is
  refused with an error naming the variable, because a plant/spec mixture has no
  kind of its own.
* **Marking.** A state is marked when every location in it is marked (a component
  without ``:accepting`` in its alphabet has all locations marked) and every variable
  with a ``<VariableMarking>`` for ``:accepting`` satisfies it.
* Each variable needs exactly one initial value (``<VariableInitial>``), each
  component exactly one initial location. Two edges of one state on one event that
  lead to different (location, valuation) pairs are refused as nondeterministic,
  naming the state and event. A variable no component uses is ignored, unless it
  has a marking predicate (refused: it would constrain every state).

The unfolding counts states and transitions against the reader's limits
(:class:`~swarmdes.des.formats.limits.ReadLimits`, ``SWARMDES_MAX_STATES``) and stops
with an error naming the limit before it runs away.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

from ..automaton import Automaton
from ..errors import FormatError, ModelError
from .wmod_expr import Expr, ExprError, Value, VarSlot, compile_expr

if TYPE_CHECKING:
    from .wmod_read import Component, ModuleReader

__all__ = ["unfold_module", "unfold"]

Valuation = tuple[Value, ...]
_Fn = Callable[[Sequence[Value]], Value]


def unfold_module(reader: ModuleReader) -> list[tuple[str, Automaton]]:
    """Every component of the expanded module as ``(kind, automaton)``, in file order;
    components sharing variables are unfolded together (the module docstring)."""
    comps = reader.components
    for c in comps:
        c.variables = reader.variables_used(c)
    group_of: dict[int, int] = {}  # component index -> group leader
    owner: dict[str, int] = {}  # variable -> first component using it
    parent = list(range(len(comps)))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i, c in enumerate(comps):
        for var in c.variables:
            if var in owner:
                parent[find(i)] = find(owner[var])
            else:
                owner[var] = i
    for vname, variable in reader.variables.items():
        if vname not in owner and variable.marking is not None:
            raise reader.err(
                f"variable {vname!r} has a marking predicate but no component uses it",
                variable.line,
            )
    for i in range(len(comps)):
        group_of[i] = find(i)
    out: list[tuple[str, Automaton]] = []
    done: set[int] = set()
    for i, c in enumerate(comps):
        leader = group_of[i]
        if not c.extended and not c.variables:  # a plain automaton, node for node
            out.append((c.kind, reader.plain_automaton(c)))
            continue
        if leader in done:
            continue
        done.add(leader)
        members = [comps[j] for j in range(len(comps)) if group_of[j] == leader]
        variables: dict[str, None] = {}
        for m in members:
            variables.update(dict.fromkeys(m.variables))
        kinds = {m.kind for m in members}
        if len(kinds) > 1:
            mixed = [v for v in variables if len({m.kind for m in members if v in m.variables}) > 1]
            shared = (mixed or list(variables))[0]
            users = ", ".join(f"{m.name!r} ({m.kind})" for m in members if shared in m.variables)
            raise reader.err(
                f"variable {shared!r} is shared by components of different kinds ({users}); "
                "swarmdes unfolds components that share variables into one automaton, "
                "which needs one kind",
                reader.variables[shared].line,
            )
        out.append((c.kind, unfold(reader, members, list(variables))))
    seen: dict[str, str] = {}
    for kind, automaton in out:
        # components sharing variables come out as one automaton 'A||B', which a
        # component of that very name would otherwise silently duplicate
        if automaton.name in seen:
            raise reader.err(
                f"component {automaton.name!r} is defined twice after unfolding "
                "(components sharing variables are named after all of them, joined by '||')",
                next(c.line for c in comps if c.name == automaton.name.split("||")[0]),
            )
        seen[automaton.name] = kind
    return out


def _state_name(locs: Sequence[str], names: Sequence[str], vals: Valuation) -> str:
    base = ".".join(locs)
    if not names:
        return base
    return base + "{" + ",".join(f"{n}={v}" for n, v in zip(names, vals, strict=True)) + "}"


def unfold(reader: ModuleReader, members: list[Component], var_names: list[str]) -> Automaton:
    """The reachable plain automaton of ``members`` over the variables ``var_names``."""
    where = reader.where
    slots = {name: i for i, name in enumerate(var_names)}
    atoms: dict[str, Value] = {}
    for var in reader.variables.values():
        for v in var.values:
            if isinstance(v, str):
                atoms[v] = v
    domains = [frozenset(reader.variables[n].values) for n in var_names]

    def lookup_for(
        scope: dict[str, Value], local: dict[str, int]
    ) -> Callable[[str, int], Value | VarSlot]:
        def lookup(name: str, line: int) -> Value | VarSlot:
            if name in scope:
                return scope[name]
            if name in local:
                return VarSlot(local[name], name)
            if name in reader.variables:
                raise ExprError(f"variable {name!r} is not in scope here", line)
            if name in atoms:
                return atoms[name]
            raise ExprError(f"unknown name {name!r}", line)

        return lookup

    def compile_at(expr: Expr, scope: dict[str, Value], local: dict[str, int]) -> _Fn:
        try:
            return compile_expr(expr, lookup_for(scope, local))
        except ExprError as e:
            raise FormatError(e.message, where, e.line) from None

    def predicate_at(expr: Expr, scope: dict[str, Value], local: dict[str, int]) -> _Fn:
        """A guard, initial or marking predicate: its value must be an integer (a
        boolean), or an atom or a range would count as true, silently."""
        fn = compile_at(expr, scope, local)
        line = expr.line

        def truth(vals: Sequence[Value]) -> Value:
            value = fn(vals)
            if isinstance(value, bool) or not isinstance(value, int):
                raise ExprError(f"a predicate has the value {value!r}, not true or false", line)
            return value

        return truth

    # initial values and marking predicates of the variables
    initial: list[Value] = []
    markings: list[tuple[int, _Fn]] = []
    for i, name in enumerate(var_names):
        var = reader.variables[name]
        if var.initial is None:
            raise reader.err(f"variable {name!r} has no <VariableInitial>", var.line)
        pred = predicate_at(var.initial, var.scope, {name: 0})
        try:
            starts = [v for v in var.values if pred((v,))]
        except ExprError as bad:
            raise FormatError(bad.message, where, bad.line) from None
        if len(starts) != 1:
            shown = ", ".join(map(str, starts[:5])) + (", ..." if len(starts) > 5 else "")
            raise reader.err(
                f"variable {name!r} has {len(starts)} initial values ({shown}); "
                "the unfolding needs exactly one",
                var.line,
            )
        initial.append(starts[0])
        if var.marking is not None:
            markings.append((i, predicate_at(var.marking, var.scope, {name: 0})))

    # the edges of each member, compiled
    Compiled = tuple[str, list[_Fn], list[tuple[int, str, _Fn, int]], int]
    edges: list[dict[tuple[str, str], list[Compiled]]] = []
    for m in members:
        table: dict[tuple[str, str], list[Compiled]] = {}
        for e in m.edges:
            guards = [predicate_at(g, m.scope, slots) for g in e.guards]
            actions = [
                (slots[var], op, compile_at(rhs, m.scope, slots), line)
                for var, op, rhs, line in e.actions
            ]
            for ev, _ in e.events:
                table.setdefault((e.src, ev), []).append((e.dst, guards, actions, e.line))
        edges.append(table)
    alphabet = sorted({ev for m in members for ev in m.alphabet}, key=lambda n: reader.order[n])
    users = {ev: [k for k, m in enumerate(members) if ev in m.alphabet] for ev in alphabet}
    marked_locs = [m.marked if m.accepting_in_alphabet else set(m.nodes) for m in members]
    name = "||".join(m.name for m in members)
    events = tuple(reader.events[ev] for ev in alphabet)
    if any(not m.nodes for m in members):
        return Automaton(name, (), events, (), None, frozenset())
    start = (tuple(m.initial[0][0] for m in members), tuple(initial))
    index = {start: 0}
    order = [start]
    transitions: list[tuple[int, str, int]] = []
    line0 = members[0].line

    def step(
        locs: tuple[str, ...], vals: Valuation, ev: str
    ) -> set[tuple[tuple[str, ...], Valuation]]:
        options = []
        for k in users[ev]:
            enabled = []
            for dst, guards, actions, _ in edges[k].get((locs[k], ev), ()):
                if all(g(vals) for g in guards):
                    enabled.append((k, dst, actions))
            if not enabled:
                return set()
            options.append(enabled)
        targets = set()
        for combo in itertools.product(*options):
            new_locs = list(locs)
            assigned: dict[int, Value] = {}
            ok = True
            for k, dst, actions in combo:
                new_locs[k] = dst
                for slot, op, fn, aline in actions:
                    value = _apply(op, vals[slot], fn(vals), aline)
                    if assigned.get(slot, value) != value:
                        ok = False  # two edges assign different values: no next state
                    assigned[slot] = value
            if not ok or any(v not in domains[s] for s, v in assigned.items()):
                continue  # out of range: the transition is disabled (Supremica #151)
            new_vals = list(vals)
            for s, v in assigned.items():
                new_vals[s] = v
            targets.add((tuple(new_locs), tuple(new_vals)))
        return targets

    pos = 0
    try:
        while pos < len(order):
            locs, vals = order[pos]
            for ev in alphabet:
                targets = step(locs, vals, ev)
                if len(targets) > 1:
                    shown = " and ".join(
                        sorted(_state_name(t[0], var_names, t[1]) for t in targets)[:2]
                    )
                    raise FormatError(
                        f"component {name!r}: nondeterministic: state "
                        f"{_state_name(locs, var_names, vals)!r} has several transitions on "
                        f"{ev!r} (to {shown})",
                        where,
                        line0,
                    )
                for target in targets:
                    j = index.get(target)
                    if j is None:
                        j = index[target] = len(order)
                        order.append(target)
                        reader.limits.check("states", len(order), where, line0)
                    transitions.append((pos, ev, j))
                    reader.limits.check("transitions", len(transitions), where, line0)
            pos += 1
    except ExprError as e:
        raise FormatError(e.message, where, e.line) from None
    names = [_state_name(locs, var_names, vals) for locs, vals in order]
    if len(set(names)) != len(names):
        raise reader.err(f"component {name!r}: unfolded state names collide", line0)
    marked = set()
    try:
        for (locs, vals), sname in zip(order, names, strict=True):
            if all(loc in marked_locs[k] for k, loc in enumerate(locs)) and all(
                fn((vals[i],)) for i, fn in markings
            ):
                marked.add(sname)
    except ExprError as e:  # a marking predicate that divides by zero, compares atoms...
        raise FormatError(e.message, where, e.line) from None
    try:
        return Automaton(
            name,
            tuple(names),
            events,
            tuple((names[s], ev, names[d]) for s, ev, d in transitions),
            names[0],
            frozenset(marked),
        )
    except ModelError as err:  # defensive
        raise reader.err(str(err), line0) from None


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
