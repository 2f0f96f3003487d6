"""The graphs and variables of a Waters module (``.wmod``), after expansion.

:func:`read_component` reads a ``<SimpleComponent>`` (its ``<Graph>``: blocked events,
nodes with ``:accepting``, edges with label blocks and guard/action blocks) and
:func:`read_variable` a ``<VariableComponent>`` into the reader's
:class:`~.wmod_read.ModuleState`. :func:`plain_automaton` turns a component without
variables, guards or actions into an :class:`~swarmdes.des.Automaton` node for node
(:func:`plain_nd` into a :class:`~swarmdes.des.NondeterministicAutomaton`, keeping
several initial nodes and several targets of one node and event);
:func:`resolve_component` names the variables a component reads and writes globally,
for the unfolding (:mod:`.wmod_kinds`, :mod:`.wmod_efa`). Inside an instance the
component and variable names carry the instance prefix (``inst.G``, ``inst.x``) and a
guard can name only the instance's own variables (docs/formats.md, "Waters .wmod").
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from ..automaton import Automaton, State
from ..errors import FormatError, ModelError
from ..nondeterministic import NondeterministicAutomaton
from .wmod_expr import ASSIGNMENTS, Binary, Expr, ExprError, Ident, Unary, identifier_name
from .wmod_read import ACCEPTING, COMPONENT_KINDS, Component, Edge, Variable

if TYPE_CHECKING:
    from ..events import Event
    from .wmod_expr import Value
    from .wmod_read import ModuleReader
    from .wmod_xml import XmlNode

__all__ = [
    "read_variable",
    "read_component",
    "plain_automaton",
    "plain_nd",
    "resolve_component",
    "expr_variables",
]


def read_variable(reader: ModuleReader, node: XmlNode, scope: dict[str, Value]) -> None:
    local = reader.name_of(node, scope, "variable")
    name = reader.prefix + local
    if (
        name in reader.variables
        or reader.var_names.resolve(local) is not None
        or local in reader.names
        or local in reader.constants
    ):
        raise reader.err(f"variable {local!r} clashes with an earlier name", node)
    ranges = [c.parts() for c in node.parts() if c.tag == "VariableRange"]
    if len(ranges) != 1 or len(ranges[0]) != 1:
        raise reader.err(f"variable {local!r} needs one <VariableRange>", node)
    if local in reader.atoms:
        raise reader.err(f"variable {local!r} clashes with an earlier name", node)
    values = reader.span(ranges[0][0], scope, f"the range of variable {local!r}")
    # every value is evaluated (initial predicate, domain): 30 variables of
    # 0..999999 are counted together, not read one million at a time
    reader.state.variable_values += len(values)
    reader.limits.check("states", reader.state.variable_values, reader.where, node.line)
    for atom in values:
        if isinstance(atom, str):
            # an atom named like a constant, index, variable or event would be read
            # as that name in guards: a silently different model
            if atom in scope or reader.var_names.resolve(atom) is not None or atom == local:
                raise reader.err(
                    f"variable {local!r}: enumeration atom {atom!r} is also the name of "
                    "a constant, foreach index or variable",
                    node,
                )
            reader.atoms.setdefault(atom, name)
    initial: Expr | None = None
    marking: Expr | None = None
    for part in node.parts():
        if part.tag == "VariableInitial":
            body = part.parts()
            if len(body) != 1:
                raise reader.err(f"variable {local!r}: <VariableInitial> needs one predicate", part)
            initial = reader.expr(body[0])
        elif part.tag == "VariableMarking":
            body = part.parts()
            if len(body) != 2 or body[0].tag != "SimpleIdentifier":
                raise reader.err(
                    f"variable {local!r}: <VariableMarking> needs a proposition and a predicate",
                    part,
                )
            if body[0].attrs.get("Name") == ACCEPTING:
                pred = reader.expr(body[1])
                marking = pred if marking is None else Binary("|", marking, pred, part.line)
        elif part.tag not in ("VariableRange", "SimpleIdentifier", "IndexedIdentifier"):
            raise reader.unsupported(part, f"variable {local!r}")
    reader.variables[name] = Variable(
        name,
        local,
        node.line,
        values,
        initial,
        marking,
        dict(scope),
        reader.var_names,
        reader.where,
    )
    if reader.var_names.local is not None:
        reader.var_names.local[local] = name


def read_component(reader: ModuleReader, comp: XmlNode, scope: dict[str, Value]) -> None:
    cname = reader.prefix + reader.name_of(comp, scope, "component")
    kind = comp.attrs.get("Kind", "")
    if kind not in COMPONENT_KINDS:
        raise reader.err(
            f"component {cname!r}: Kind must be one of {', '.join(COMPONENT_KINDS)}, not {kind!r}",
            comp,
        )
    graphs = [c for c in comp.parts() if c.tag == "Graph"]
    others = [
        c for c in comp.parts() if c.tag not in ("Graph", "SimpleIdentifier", "IndexedIdentifier")
    ]
    if others:
        raise reader.unsupported(others[0], f"component {cname!r}")
    if len(graphs) != 1:
        raise reader.err(f"component {cname!r} needs exactly one <Graph>", comp)
    c = Component(cname, kind, comp.line, scope, reader.var_names, reader.where)
    ctx = f"component {cname!r}"
    # Waters' flag for a graph that may be nondeterministic (ESCET's cif2supremica
    # writes Deterministic="false"); both readers take either value
    if graphs[0].attrs.get("Deterministic", "true") not in ("true", "false", "1", "0"):
        raise reader.err(f"{ctx}: <Graph> Deterministic must be true or false", graphs[0])
    for part in graphs[0].parts():
        if part.tag == "LabelBlock":  # blocked events
            for name, ident in reader.labels(part.parts(), scope, f"{ctx} blocked events"):
                if name == ACCEPTING:
                    c.accepting_in_alphabet = True
                elif name not in reader.propositions:
                    _use_event(reader, c, name, ident, "its blocked-events block")
        elif part.tag == "NodeList":
            _read_nodes(reader, c, part)
        elif part.tag == "EdgeList":
            for edge in part.parts():
                _read_edge(reader, c, edge)
        else:
            raise reader.unsupported(part, f"{ctx} <Graph>")
    nondeterministic = reader.state.nondeterministic
    if c.nodes and not c.initial:
        # what Waters makes of a graph without an initial node was not established
        # from a source at hand, so both readers refuse it (docs/formats.md)
        hint = (
            "; read_wmod_nd reads several initial nodes, but not none" if nondeterministic else ""
        )
        raise reader.err(f'{ctx}: no initial state (no node has Initial="true"){hint}', graphs[0])
    if len(c.initial) > 1 and not nondeterministic:
        raise reader.err(
            f"{ctx}: {len(c.initial)} initial states "
            f"({', '.join(repr(s) for s, _ in c.initial)}); a swarmdes Automaton is "
            "deterministic with exactly one initial state (read_wmod_nd reads it as a "
            "NondeterministicAutomaton)",
            c.initial[1][1],
        )
    reader.components.append(c)


def _use_event(reader: ModuleReader, c: Component, name: str, node: XmlNode, where: str) -> None:
    if name in reader.propositions or name == ACCEPTING:
        raise reader.err(f"component {c.name!r}: proposition {name!r} cannot label {where}", node)
    if name not in reader.events:
        raise reader.err(
            f"component {c.name!r}: unknown event {name!r} on {where} "
            "(not declared in <EventDeclList>)",
            node,
        )
    c.alphabet.add(name)


def _read_nodes(reader: ModuleReader, c: Component, part: XmlNode) -> None:
    ctx = f"component {c.name!r}"
    for node in part.parts():
        if node.tag != "SimpleNode":
            raise reader.unsupported(node, f"{ctx} <NodeList>")
        sname = node.attrs.get("Name")
        if not sname:
            raise reader.err(f"{ctx}: <SimpleNode> without a Name", node)
        if sname in c.node_line:
            raise reader.err(
                f"{ctx}: state {sname!r} is listed twice (first at line {c.node_line[sname]})",
                node,
            )
        c.node_line[sname] = node.line
        c.nodes.append(sname)
        init_text = node.attrs.get("Initial", "false")
        if init_text not in ("true", "false", "1", "0"):
            raise reader.err(f"{ctx}: state {sname!r}: Initial must be true or false", node)
        if init_text in ("true", "1"):
            c.initial.append((sname, node.line))
        for child in node.parts():
            if child.tag != "EventList":
                raise reader.unsupported(child, f"{ctx} node {sname!r}")
            for prop, ident in reader.labels(child.parts(), c.scope, f"{ctx} node {sname!r}"):
                if prop == ACCEPTING:
                    c.accepting_in_alphabet = True
                    c.marked.add(sname)
                elif prop not in reader.propositions:
                    raise reader.err(
                        f"{ctx}: state {sname!r} carries {prop!r}, which is not a "
                        "declared proposition",
                        ident,
                    )


def _read_edge(reader: ModuleReader, c: Component, edge: XmlNode) -> None:
    ctx = f"component {c.name!r}"
    if edge.tag != "Edge":
        raise reader.unsupported(edge, f"{ctx} <EdgeList>")
    src, dst = edge.attrs.get("Source"), edge.attrs.get("Target")
    for end_name, end in (("Source", src), ("Target", dst)):
        if end is None:
            raise reader.err(f"{ctx}: <Edge> without {end_name}", edge)
        if end not in c.node_line:
            raise reader.err(f"{ctx}: edge {end_name} {end!r} is not a node", edge)
    assert src is not None and dst is not None
    e = Edge(src, dst, [], [], [], edge.line)
    for child in edge.parts():
        if child.tag == "LabelBlock":
            e.events += reader.labels(child.parts(), c.scope, f"{ctx} edge {src}->{dst}")
        elif child.tag == "GuardActionBlock":
            c.extended = True
            _read_guard_actions(reader, c, e, child)
        else:
            raise reader.unsupported(child, f"{ctx} edge {src}->{dst}")
    if not e.events:
        raise reader.err(f"{ctx}: edge {src}->{dst} has no event", edge)
    for ev, ident in e.events:
        _use_event(reader, c, ev, ident, f"edge {src}->{dst}")
    c.edges.append(e)


def _read_guard_actions(reader: ModuleReader, c: Component, e: Edge, block: XmlNode) -> None:
    ctx = f"component {c.name!r} edge {e.src}->{e.dst}"
    assigned: set[str] = set()
    for part in block.parts():
        if part.tag == "Guards":
            for g in part.parts():
                e.guards.append(reader.expr(g))
        elif part.tag == "Actions":
            for a in part.parts():
                action = reader.expr(a)
                if not (
                    isinstance(action, Binary)
                    and action.op in ASSIGNMENTS
                    and isinstance(action.left, Ident)
                ):
                    raise reader.err(
                        f"{ctx}: an action must be an assignment (x = e, x += e, x -= e)", a
                    )
                try:
                    var = identifier_name(action.left, reader.lookup_in(c.scope))
                except ExprError as err:
                    raise reader.err(err.message, err.line) from None
                if var in assigned:
                    raise reader.err(f"{ctx}: variable {var!r} is assigned twice", a)
                assigned.add(var)
                e.actions.append((var, action.op, action.right, a.line))
        else:
            raise reader.unsupported(part, ctx)


# --- after reading ---------------------------------------------------------------------


def plain_automaton(reader: ModuleReader, c: Component) -> Automaton:
    """A component without variables, guards or actions, node for node; two edges of
    one node on one event to different nodes are refused, pointing to
    :func:`.wmod.read_wmod_nd`."""
    transitions, events, marked = _plain_parts(reader, c, nondeterministic=False)
    init: State | None = c.initial[0][0] if c.initial else None
    try:
        return Automaton(
            c.name, tuple(c.nodes), events, tuple(transitions), init, frozenset(marked)
        )
    except ModelError as err:  # defensive
        raise FormatError(str(err), c.where, c.line) from None


def plain_nd(reader: ModuleReader, c: Component) -> NondeterministicAutomaton:
    """:func:`plain_automaton` keeping every initial node and every target."""
    transitions, events, marked = _plain_parts(reader, c, nondeterministic=True)
    try:
        return NondeterministicAutomaton(
            c.name,
            tuple(c.nodes),
            events,
            tuple(transitions),
            frozenset(n for n, _ in c.initial),
            frozenset(marked),
        )
    except ModelError as err:  # defensive
        raise FormatError(str(err), c.where, c.line) from None


def _plain_parts(
    reader: ModuleReader, c: Component, nondeterministic: bool
) -> tuple[list[tuple[str, str, str]], tuple[Event, ...], set[str]]:
    """The transitions (an edge listed twice refused), the events in declaration order
    and the marked nodes (all of them without ``:accepting``, Waters' rule)."""
    ctx = f"component {c.name!r}"
    transitions: list[tuple[str, str, str]] = []
    delta: dict[tuple[str, str], tuple[str, int]] = {}
    seen: set[tuple[str, str, str]] = set()
    for e in c.edges:
        for ev, ident in e.events:
            if (e.src, ev, e.dst) in seen:
                raise FormatError(
                    f"{ctx}: transition ({e.src}, {ev}, {e.dst}) is listed twice",
                    c.where,
                    ident.line,
                )
            prior = delta.setdefault((e.src, ev), (e.dst, ident.line))
            if prior[0] != e.dst and not nondeterministic:
                raise FormatError(
                    f"{ctx}: nondeterministic: state {e.src!r} has two transitions "
                    f"on {ev!r} (to {prior[0]!r} at line {prior[1]} and to {e.dst!r}); "
                    "read it with read_wmod_nd (a NondeterministicAutomaton)",
                    c.where,
                    ident.line,
                )
            seen.add((e.src, ev, e.dst))
            transitions.append((e.src, ev, e.dst))
    marked = c.marked if c.accepting_in_alphabet else set(c.nodes)
    events = sorted((reader.events[n] for n in c.alphabet), key=lambda ev: reader.order[ev.name])
    return transitions, tuple(events), marked


def expr_variables(c: Component, expr: Expr) -> list[str]:
    """The (global) variables ``expr`` reads, written in ``c``'s module, in order."""
    seen: dict[str, None] = {}

    def walk(node: Expr) -> None:
        if isinstance(node, Ident):
            for index in node.indices:
                walk(index)
            try:
                name = identifier_name(node, _constants(c))
            except ExprError:
                return  # reported when compiled
            if name in c.scope:
                return  # a constant or foreach index shadows a variable
            full = c.names.resolve(name)
            if full is not None:
                seen.setdefault(full)
        elif isinstance(node, Unary):
            walk(node.arg)
        elif isinstance(node, Binary):
            walk(node.left)
            walk(node.right)

    walk(expr)
    return list(seen)


def _constants(c: Component) -> Callable[[str, int], Value]:
    def lookup(name: str, line: int) -> Value:
        if name in c.scope:
            return c.scope[name]
        raise ExprError(f"unknown name {name!r}", line)

    return lookup


def resolve_component(c: Component) -> None:
    """Name the variables of ``c``'s actions globally and set ``c.variables`` (read
    or written, in order of first use) and ``c.writes``; once per component."""
    seen: dict[str, None] = {}
    for e in c.edges:
        for g in e.guards:
            seen.update(dict.fromkeys(expr_variables(c, g)))
        actions = []
        for var, op, rhs, line in e.actions:
            full = c.names.resolve(var) if var not in c.scope else None
            if full is None:
                raise FormatError(f"component {c.name!r}: {var!r} is not a variable", c.where, line)
            seen.setdefault(full)
            c.writes.add(full)
            seen.update(dict.fromkeys(expr_variables(c, rhs)))
            actions.append((full, op, rhs, line))
        e.actions = actions
    c.variables = list(seen)
