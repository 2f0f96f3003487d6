"""Reading Waters modules (``.wmod``): plain automata and extended finite automata.

The reader works in two steps. First it *expands* the module: constants
(``<ConstantAlias>``), indexed event declarations (``<EventDecl>`` with a
``<RangeList>``: ``start[0]``, ``start[1]``, ...), event aliases (``<EventAlias>``),
``<ForeachComponent>`` blocks around components and ``<ForeachEvent>`` blocks in label
lists, and indexed names (``machine[i]``, ``start[i+1]``) are all resolved, which leaves
plain components, variables (``<VariableComponent>``) and edges with guards and actions
(``<GuardActionBlock>``). Then a component that touches no variable and carries no
guard or action becomes an :class:`~swarmdes.des.Automaton` node for node (every
node, reachable or not), and the components that use variables are unfolded by
:func:`.wmod_efa.unfold` (docs/formats.md, "Waters .wmod").
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from ..automaton import Automaton, State
from ..errors import FormatError, ModelError
from ..events import Event
from .limits import ReadLimits, default_limits
from .wmod_expr import (
    ASSIGNMENTS,
    Binary,
    EnumSet,
    Expr,
    ExprError,
    Ident,
    Unary,
    Value,
    VarSlot,
    evaluate,
    expr_from_xml,
    identifier_name,
)
from .wmod_xml import XmlNode

__all__ = ["COMPONENT_KINDS", "ACCEPTING", "Edge", "Component", "Variable", "ModuleReader"]

COMPONENT_KINDS = ("PLANT", "SPEC", "SUPERVISOR", "PROPERTY")
ACCEPTING = ":accepting"
_FOREACH = ("ForeachComponent", "ForeachEvent", "ForeachEventAlias", "Foreach")


@dataclass
class Edge:
    """One edge after expansion: its events, guards and ``(variable, op, rhs, line)``
    actions, with the constants of its scope."""

    src: str
    dst: str
    events: list[tuple[str, XmlNode]]
    guards: list[Expr]
    actions: list[tuple[str, str, Expr, int]]
    line: int


@dataclass
class Component:
    name: str
    kind: str
    line: int
    scope: dict[str, Value]
    nodes: list[str] = field(default_factory=list)
    node_line: dict[str, int] = field(default_factory=dict)
    initial: list[tuple[str, int]] = field(default_factory=list)
    marked: set[str] = field(default_factory=set)
    accepting_in_alphabet: bool = False
    alphabet: set[str] = field(default_factory=set)
    edges: list[Edge] = field(default_factory=list)
    extended: bool = False  # has a guard/action block
    variables: list[str] = field(default_factory=list)  # used, in order of first use


@dataclass
class Variable:
    name: str
    line: int
    values: tuple[Value, ...]
    initial: Expr | None
    marking: Expr | None  # the :accepting predicate, if any
    scope: dict[str, Value]


class ModuleReader:
    """Expands one module (see the module docstring); :meth:`read` gives the
    components as ``(kind, automaton)``."""

    def __init__(self, root: XmlNode, where: str | None, limits: ReadLimits | None) -> None:
        self.root = root
        self.where = where
        self.limits = default_limits() if limits is None else limits
        self.events: dict[str, Event] = {}
        self.propositions: set[str] = set()
        self.order: dict[str, int] = {}
        self.constants: dict[str, Value] = {}
        self.aliases: dict[str, list[str]] = {}
        self.variables: dict[str, Variable] = {}
        self.components: list[Component] = []
        self.atoms: dict[str, str] = {}  # enumeration atom -> the variable declaring it
        self.variable_values = 0  # the values of every variable's range, together

    def err(self, message: str, node: XmlNode | int | None) -> FormatError:
        line = node if isinstance(node, int) or node is None else node.line
        return FormatError(message, self.where, line)

    def unsupported(self, node: XmlNode, context: str) -> FormatError:
        return self.err(f"<{node.tag}> in {context} is not supported", node)

    def lookup_in(self, scope: dict[str, Value]) -> Callable[[str, int], Value | VarSlot]:
        def lookup(name: str, line: int) -> Value | VarSlot:
            if name in scope:
                return scope[name]
            if name in self.variables:
                raise ExprError(f"variable {name!r} where a constant is needed", line)
            raise ExprError(f"unknown name {name!r}", line)

        return lookup

    def value(self, node: XmlNode, scope: dict[str, Value]) -> Value:
        try:
            return evaluate(expr_from_xml(node), self.lookup_in(scope))
        except ExprError as e:
            raise self.err(e.message, e.line) from None

    def expr(self, node: XmlNode) -> Expr:
        try:
            return expr_from_xml(node)
        except ExprError as e:
            raise self.err(e.message, e.line) from None

    def name_of(self, node: XmlNode, scope: dict[str, Value], what: str) -> str:
        """The (possibly indexed) name of a component or variable element."""
        name = node.attrs.get("Name")
        idents = [c for c in node.parts() if c.tag in ("SimpleIdentifier", "IndexedIdentifier")]
        if idents and not name:
            try:
                ident = expr_from_xml(idents[0])
                assert isinstance(ident, Ident)
                return identifier_name(ident, self.lookup_in(scope))
            except ExprError as e:
                raise self.err(e.message, e.line) from None
        if not name:
            raise self.err(f"<{node.tag}> without a Name", node)
        return name

    def span(self, node: XmlNode, scope: dict[str, Value], what: str) -> tuple[Value, ...]:
        """The values of a range element: ``a..b``, an enumeration, a constant range."""
        try:
            expr = expr_from_xml(node)
            if isinstance(expr, EnumSet):
                values: tuple[Value, ...] = expr.atoms
            else:
                v = evaluate(expr, self.lookup_in(scope))
                if not isinstance(v, range):
                    raise ExprError(f"{what} must be a range such as 0..3, got {v!r}", node.line)
                # counted before it is built: 0..1000000000 must not fill the memory first
                self.limits.check("states", max(0, v.stop - v.start), self.where, node.line)
                values = tuple(v)
        except ExprError as e:
            raise self.err(e.message, e.line) from None
        self.limits.check("states", len(values), self.where, node.line)
        return values

    def foreach(
        self, node: XmlNode, scope: dict[str, Value]
    ) -> list[tuple[dict[str, Value], list[XmlNode]]]:
        """``(scope, body elements)`` once per value of a foreach block."""
        index = node.attrs.get("Name")
        parts = node.parts()
        if not index or not parts:
            raise self.err(f"<{node.tag}> needs a Name and a range", node)
        values = self.span(parts[0], scope, f"the range of foreach {index!r}")
        body: list[XmlNode] = []
        for part in parts[1:]:
            if part.tag in ("ComponentList", "EventList", "EventIdentList"):
                body += part.parts()
            elif part.tag == "Guard":
                raise self.unsupported(part, f"foreach {index!r}")
            else:
                body.append(part)
        return [({**scope, index: v}, body) for v in values]

    # --- the module ---------------------------------------------------------------

    def read(self) -> tuple[str, list[tuple[str, Automaton]]]:
        from .wmod_efa import unfold_module

        root = self.root
        if root.tag != "Module":
            raise self.err(f"expected a Waters <Module>, found <{root.tag}>", root)
        known = ("EventDeclList", "ComponentList", "ConstantAliasList", "EventAliasList")
        for child in root.parts():
            if child.tag not in known:
                raise self.unsupported(child, "<Module>")
        for tag, reader in (
            ("ConstantAliasList", self.read_constants),
            ("EventDeclList", self.read_events),
            ("EventAliasList", self.read_aliases),
        ):
            for child in root.parts():
                if child.tag == tag:
                    reader(child)
        self.check_expansion(root)
        comp_lists = [c for c in root.parts() if c.tag == "ComponentList"]
        if not comp_lists:
            raise self.err("missing <ComponentList>", root)
        for comp_list in comp_lists:
            self.read_component_list(comp_list.parts(), dict(self.constants))
        names: dict[str, int] = {}
        for comp in self.components:
            if comp.name in names:
                raise self.err(
                    f"component {comp.name!r} is defined twice (first at line {names[comp.name]})",
                    comp.line,
                )
            names[comp.name] = comp.line
        return root.attrs.get("Name", ""), unfold_module(self)

    def check_expansion(self, root: XmlNode) -> None:
        """Count the elements the foreach blocks expand to, before anything is built,
        stopping past the states and transitions limits together (every node or edge
        label is a few elements): nested blocks multiply (``0..1999`` inside ``0..1999``
        is four million components), and even empty bodies cost an iteration each."""
        limit = self.limits.states + self.limits.transitions
        static: dict[int, tuple[int, bool]] = {}  # id -> (elements, holds a foreach)
        total = 0

        def measure(node: XmlNode) -> tuple[int, bool]:
            key = id(node)
            if key not in static:
                size, loops = 1, node.tag in _FOREACH
                for child in node.parts():
                    n, f = measure(child)
                    size, loops = size + n, loops or f
                static[key] = (size, loops)
            return static[key]

        def walk(node: XmlNode, scope: dict[str, Value]) -> None:
            nonlocal total
            size, loops = measure(node)
            if not loops:
                total += size
            elif node.tag in _FOREACH:
                index, parts = node.attrs.get("Name"), node.parts()
                if not index or not parts:
                    raise self.err(f"<{node.tag}> needs a Name and a range", node)
                values = self.span(parts[0], scope, f"the range of foreach {index!r}")
                total += 1 + len(values)
                body = [measure(part) for part in parts[1:]]
                if not any(loops for _, loops in body):  # the same body every time
                    total += len(values) * sum(size for size, _ in body)
                else:
                    for v in values:
                        inner = {**scope, index: v}
                        for part in parts[1:]:
                            walk(part, inner)
                        if total > limit:
                            break
            else:
                total += 1
                for child in node.parts():
                    walk(child, scope)
            if total > limit:
                raise self.err(
                    f"the foreach blocks expand to more than {limit:,} elements (limits "
                    "'states' + 'transitions'; raise them with SWARMDES_MAX_STATES=N, "
                    "SWARMDES_MAX_TRANSITIONS=N or limits=ReadLimits(...))",
                    node,
                )

        for child in root.parts():
            if child.tag != "ConstantAliasList":
                walk(child, dict(self.constants))

    def read_constants(self, node: XmlNode) -> None:
        for alias in node.parts():
            if alias.tag != "ConstantAlias":
                raise self.unsupported(alias, "<ConstantAliasList>")
            name = alias.attrs.get("Name")
            body = [
                c for p in alias.parts() if p.tag == "ConstantAliasExpression" for c in p.parts()
            ]
            if not name or len(body) != 1:
                raise self.err("<ConstantAlias> needs a Name and one expression", alias)
            if name in self.constants:
                raise self.err(f"constant {name!r} is defined twice", alias)
            self.constants[name] = self.value(body[0], self.constants)

    def read_events(self, decl_list: XmlNode) -> None:
        for decl in decl_list.parts():
            if decl.tag != "EventDecl":
                raise self.unsupported(decl, "<EventDeclList>")
            name = decl.attrs.get("Name")
            if not name:
                raise self.err("<EventDecl> without a Name", decl)
            kind = decl.attrs.get("Kind")
            names = [name]
            for child in decl.parts():
                if child.tag != "RangeList":
                    raise self.unsupported(child, f"event {name!r}")
                for rng in child.parts():
                    values = self.span(rng, self.constants, f"an index range of event {name!r}")
                    self.limits.check("events", len(names) * len(values), self.where, rng.line)
                    names = [f"{n}[{v}]" for n in names for v in values]
            obs_text = decl.attrs.get("Observable", "true")
            if obs_text not in ("true", "false", "1", "0"):
                raise self.err(
                    f"event {name!r}: Observable must be true or false, not {obs_text!r}", decl
                )
            if kind not in ("PROPOSITION", "CONTROLLABLE", "UNCONTROLLABLE"):
                raise self.err(
                    f"event {name!r}: Kind must be CONTROLLABLE, UNCONTROLLABLE or "
                    f"PROPOSITION, not {kind!r}",
                    decl,
                )
            for n in names:
                if n in self.events or n in self.propositions:
                    raise self.err(f"event {n!r} is declared twice", decl)
                if kind == "PROPOSITION":
                    self.propositions.add(n)
                else:
                    self.events[n] = Event(n, kind == "CONTROLLABLE", obs_text in ("true", "1"))
                    self.order[n] = len(self.order)
            self.limits.check("events", len(self.events), self.where, decl.line)

    def read_aliases(self, node: XmlNode) -> None:
        for alias in node.parts():
            if alias.tag != "EventAlias":
                raise self.unsupported(alias, "<EventAliasList>")
            name = alias.attrs.get("Name")
            bodies = [p for p in alias.parts() if p.tag == "EventListExpression"]
            if not name or len(bodies) != 1:
                raise self.err("<EventAlias> needs a Name and an <EventListExpression>", alias)
            if name in self.aliases or name in self.events or name in self.propositions:
                raise self.err(f"event alias {name!r} clashes with an earlier name", alias)
            items = [
                c for p in bodies[0].parts() for c in (p.parts() if p.tag == "EventList" else [p])
            ]
            self.aliases[name] = [
                n for n, _ in self.labels(items, self.constants, f"alias {name!r}")
            ]

    def labels(
        self, items: list[XmlNode], scope: dict[str, Value], context: str
    ) -> list[tuple[str, XmlNode]]:
        """Event (and proposition) names of a label list, aliases and foreach expanded."""
        out: list[tuple[str, XmlNode]] = []
        for item in items:
            if item.tag in _FOREACH:
                for inner, body in self.foreach(item, scope):
                    out += self.labels(body, inner, context)
                continue
            if item.tag not in ("SimpleIdentifier", "IndexedIdentifier"):
                raise self.unsupported(item, context)
            try:
                ident = expr_from_xml(item)
                assert isinstance(ident, Ident)
                name = identifier_name(ident, self.lookup_in(scope))
            except ExprError as e:
                raise self.err(f"{context}: {e.message}", e.line) from None
            if name in self.aliases:
                out += [(n, item) for n in self.aliases[name]]
            else:
                out.append((name, item))
            # a label list names each event at most once: nested foreach blocks or
            # aliases doubling each other stop here, not after billions of labels
            self.limits.check("events", len(out), self.where, item.line)
        return out

    # --- components ---------------------------------------------------------------

    def read_component_list(self, items: list[XmlNode], scope: dict[str, Value]) -> None:
        for comp in items:
            if comp.tag == "SimpleComponent":
                self.read_component(comp, scope)
            elif comp.tag == "VariableComponent":
                self.read_variable(comp, scope)
            elif comp.tag in _FOREACH:
                for inner, body in self.foreach(comp, scope):
                    self.read_component_list(body, inner)
            else:
                raise self.unsupported(comp, "<ComponentList>")

    def read_variable(self, node: XmlNode, scope: dict[str, Value]) -> None:
        name = self.name_of(node, scope, "variable")
        if name in self.variables or name in self.events or name in self.constants:
            raise self.err(f"variable {name!r} clashes with an earlier name", node)
        ranges = [c.parts() for c in node.parts() if c.tag == "VariableRange"]
        if len(ranges) != 1 or len(ranges[0]) != 1:
            raise self.err(f"variable {name!r} needs one <VariableRange>", node)
        if name in self.atoms:
            raise self.err(f"variable {name!r} clashes with an earlier name", node)
        values = self.span(ranges[0][0], scope, f"the range of variable {name!r}")
        # every value is evaluated (initial predicate, domain): 30 variables of
        # 0..999999 are counted together, not read one million at a time
        self.variable_values += len(values)
        self.limits.check("states", self.variable_values, self.where, node.line)
        for atom in values:
            if isinstance(atom, str):
                # an atom named like a constant, index, variable or event would be read
                # as that name in guards: a silently different model
                if atom in scope or atom in self.variables or atom == name:
                    raise self.err(
                        f"variable {name!r}: enumeration atom {atom!r} is also the name of "
                        "a constant, foreach index or variable",
                        node,
                    )
                self.atoms.setdefault(atom, name)
        initial: Expr | None = None
        marking: Expr | None = None
        for part in node.parts():
            if part.tag == "VariableInitial":
                body = part.parts()
                if len(body) != 1:
                    raise self.err(
                        f"variable {name!r}: <VariableInitial> needs one predicate", part
                    )
                initial = self.expr(body[0])
            elif part.tag == "VariableMarking":
                body = part.parts()
                if len(body) != 2 or body[0].tag != "SimpleIdentifier":
                    raise self.err(
                        f"variable {name!r}: <VariableMarking> needs a proposition and a predicate",
                        part,
                    )
                if body[0].attrs.get("Name") == ACCEPTING:
                    pred = self.expr(body[1])
                    marking = pred if marking is None else Binary("|", marking, pred, part.line)
            elif part.tag not in ("VariableRange", "SimpleIdentifier", "IndexedIdentifier"):
                raise self.unsupported(part, f"variable {name!r}")
        self.variables[name] = Variable(name, node.line, values, initial, marking, dict(scope))

    def read_component(self, comp: XmlNode, scope: dict[str, Value]) -> None:
        cname = self.name_of(comp, scope, "component")
        kind = comp.attrs.get("Kind", "")
        if kind not in COMPONENT_KINDS:
            raise self.err(
                f"component {cname!r}: Kind must be one of "
                f"{', '.join(COMPONENT_KINDS)}, not {kind!r}",
                comp,
            )
        graphs = [c for c in comp.parts() if c.tag == "Graph"]
        others = [
            c
            for c in comp.parts()
            if c.tag not in ("Graph", "SimpleIdentifier", "IndexedIdentifier")
        ]
        if others:
            raise self.unsupported(others[0], f"component {cname!r}")
        if len(graphs) != 1:
            raise self.err(f"component {cname!r} needs exactly one <Graph>", comp)
        c = Component(cname, kind, comp.line, scope)
        ctx = f"component {cname!r}"
        for part in graphs[0].parts():
            if part.tag == "LabelBlock":  # blocked events
                for name, ident in self.labels(part.parts(), scope, f"{ctx} blocked events"):
                    if name == ACCEPTING:
                        c.accepting_in_alphabet = True
                    elif name not in self.propositions:
                        self.use_event(c, name, ident, "its blocked-events block")
            elif part.tag == "NodeList":
                self.read_nodes(c, part)
            elif part.tag == "EdgeList":
                for edge in part.parts():
                    self.read_edge(c, edge)
            else:
                raise self.unsupported(part, f"{ctx} <Graph>")
        if not c.nodes:
            pass
        elif not c.initial:
            raise self.err(f'{ctx}: no initial state (no node has Initial="true")', graphs[0])
        if len(c.initial) > 1:
            raise self.err(
                f"{ctx}: {len(c.initial)} initial states "
                f"({', '.join(repr(s) for s, _ in c.initial)}); a swarmdes Automaton "
                "has exactly one",
                c.initial[1][1],
            )
        self.components.append(c)

    def use_event(self, c: Component, name: str, node: XmlNode, where: str) -> None:
        if name in self.propositions or name == ACCEPTING:
            raise self.err(f"component {c.name!r}: proposition {name!r} cannot label {where}", node)
        if name not in self.events:
            raise self.err(
                f"component {c.name!r}: unknown event {name!r} on {where} "
                "(not declared in <EventDeclList>)",
                node,
            )
        c.alphabet.add(name)

    def read_nodes(self, c: Component, part: XmlNode) -> None:
        ctx = f"component {c.name!r}"
        for node in part.parts():
            if node.tag != "SimpleNode":
                raise self.unsupported(node, f"{ctx} <NodeList>")
            sname = node.attrs.get("Name")
            if not sname:
                raise self.err(f"{ctx}: <SimpleNode> without a Name", node)
            if sname in c.node_line:
                raise self.err(
                    f"{ctx}: state {sname!r} is listed twice (first at line {c.node_line[sname]})",
                    node,
                )
            c.node_line[sname] = node.line
            c.nodes.append(sname)
            init_text = node.attrs.get("Initial", "false")
            if init_text not in ("true", "false", "1", "0"):
                raise self.err(f"{ctx}: state {sname!r}: Initial must be true or false", node)
            if init_text in ("true", "1"):
                c.initial.append((sname, node.line))
            for child in node.parts():
                if child.tag != "EventList":
                    raise self.unsupported(child, f"{ctx} node {sname!r}")
                for prop, ident in self.labels(child.parts(), c.scope, f"{ctx} node {sname!r}"):
                    if prop == ACCEPTING:
                        c.accepting_in_alphabet = True
                        c.marked.add(sname)
                    elif prop not in self.propositions:
                        raise self.err(
                            f"{ctx}: state {sname!r} carries {prop!r}, which is not a "
                            "declared proposition",
                            ident,
                        )

    def read_edge(self, c: Component, edge: XmlNode) -> None:
        ctx = f"component {c.name!r}"
        if edge.tag != "Edge":
            raise self.unsupported(edge, f"{ctx} <EdgeList>")
        src, dst = edge.attrs.get("Source"), edge.attrs.get("Target")
        for end_name, end in (("Source", src), ("Target", dst)):
            if end is None:
                raise self.err(f"{ctx}: <Edge> without {end_name}", edge)
            if end not in c.node_line:
                raise self.err(f"{ctx}: edge {end_name} {end!r} is not a node", edge)
        assert src is not None and dst is not None
        e = Edge(src, dst, [], [], [], edge.line)
        for child in edge.parts():
            if child.tag == "LabelBlock":
                e.events += self.labels(child.parts(), c.scope, f"{ctx} edge {src}->{dst}")
            elif child.tag == "GuardActionBlock":
                c.extended = True
                self.read_guard_actions(c, e, child)
            else:
                raise self.unsupported(child, f"{ctx} edge {src}->{dst}")
        if not e.events:
            raise self.err(f"{ctx}: edge {src}->{dst} has no event", edge)
        for ev, ident in e.events:
            self.use_event(c, ev, ident, f"edge {src}->{dst}")
        c.edges.append(e)

    def read_guard_actions(self, c: Component, e: Edge, block: XmlNode) -> None:
        ctx = f"component {c.name!r} edge {e.src}->{e.dst}"
        assigned: set[str] = set()
        for part in block.parts():
            if part.tag == "Guards":
                for g in part.parts():
                    e.guards.append(self.expr(g))
            elif part.tag == "Actions":
                for a in part.parts():
                    action = self.expr(a)
                    if not (
                        isinstance(action, Binary)
                        and action.op in ASSIGNMENTS
                        and isinstance(action.left, Ident)
                    ):
                        raise self.err(
                            f"{ctx}: an action must be an assignment (x = e, x += e, x -= e)",
                            a,
                        )
                    try:
                        var = identifier_name(action.left, self.lookup_in(c.scope))
                    except ExprError as err:
                        raise self.err(err.message, err.line) from None
                    if var in assigned:
                        raise self.err(f"{ctx}: variable {var!r} is assigned twice", a)
                    assigned.add(var)
                    e.actions.append((var, action.op, action.right, a.line))
            else:
                raise self.unsupported(part, ctx)

    # --- plain components ----------------------------------------------------------

    def plain_automaton(self, c: Component) -> Automaton:
        """A component without variables, guards or actions, node for node."""
        ctx = f"component {c.name!r}"
        transitions: list[tuple[str, str, str]] = []
        delta: dict[tuple[str, str], tuple[str, int]] = {}
        for e in c.edges:
            for ev, ident in e.events:
                prior = delta.get((e.src, ev))
                if prior is not None:
                    if prior[0] == e.dst:
                        raise self.err(
                            f"{ctx}: transition ({e.src}, {ev}, {e.dst}) is listed twice", ident
                        )
                    raise self.err(
                        f"{ctx}: nondeterministic: state {e.src!r} has two transitions "
                        f"on {ev!r} (to {prior[0]!r} at line {prior[1]} and to {e.dst!r})",
                        ident,
                    )
                delta[(e.src, ev)] = (e.dst, ident.line)
                transitions.append((e.src, ev, e.dst))
        marked = c.marked if c.accepting_in_alphabet else set(c.nodes)
        events = sorted((self.events[n] for n in c.alphabet), key=lambda ev: self.order[ev.name])
        init: State | None = c.initial[0][0] if c.initial else None
        try:
            return Automaton(
                c.name, tuple(c.nodes), tuple(events), tuple(transitions), init, frozenset(marked)
            )
        except ModelError as err:  # defensive
            raise self.err(str(err), c.line) from None

    def variables_used(self, c: Component) -> list[str]:
        """The variables ``c`` reads or writes, in order of first use."""
        seen: dict[str, None] = {}

        def walk(expr: Expr) -> None:
            if isinstance(expr, Ident):
                for index in expr.indices:
                    walk(index)
                try:
                    name = identifier_name(expr, self.lookup_in(c.scope))
                except ExprError:
                    return  # reported when compiled
                if name in self.variables and name not in c.scope:
                    seen.setdefault(name)
            elif isinstance(expr, Unary):
                walk(expr.arg)
            elif isinstance(expr, Binary):
                walk(expr.left)
                walk(expr.right)

        for e in c.edges:
            for g in e.guards:
                walk(g)
            for var, _, rhs, line in e.actions:
                if var not in self.variables:
                    raise self.err(f"component {c.name!r}: {var!r} is not a variable", line)
                seen.setdefault(var)
                walk(rhs)
        return list(seen)
