"""Reading Waters modules (``.wmod``): plain automata and extended finite automata.

The reader works in two steps. First it *expands* the module: constants
(``<ConstantAlias>``), indexed event declarations (``<EventDecl>`` with a
``<RangeList>``: ``start[0]``, ``start[1]``, ...), event aliases (``<EventAlias>``),
``<ForeachComponent>`` blocks around components and ``<ForeachEvent>`` blocks in label
lists, indexed names (``machine[i]``, ``start[i+1]``) and instances of other modules
(``<InstanceComponent>``, :mod:`.wmod_instance`) are all resolved, which leaves plain
components, variables (``<VariableComponent>``) and edges with guards and actions
(``<GuardActionBlock>``); the graphs themselves are read by :mod:`.wmod_graph`. Then a
component that touches no variable and carries no guard or action becomes an
:class:`~swarmdes.des.Automaton` node for node (every node, reachable or not), and the
components that use variables are unfolded (:mod:`.wmod_kinds`, :mod:`.wmod_efa`;
docs/formats.md, "Waters .wmod").

One :class:`ModuleReader` reads one module file. An instance is read by a reader of
its own over the instantiated file, writing into the same :class:`ModuleState`: its
local names (components, variables, events that are not bound parameters) are
prefixed with the instance name and a dot, as Waters names them (``inst.comp``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from ..errors import FormatError
from ..events import Event
from .limits import ReadLimits, default_limits
from .wmod_expr import (
    EnumSet,
    Expr,
    ExprError,
    Ident,
    Value,
    VarSlot,
    evaluate,
    expr_from_xml,
    identifier_name,
)
from .wmod_xml import XmlNode

if TYPE_CHECKING:
    from ..automaton import Automaton
    from ..nondeterministic import NondeterministicAutomaton

__all__ = [
    "COMPONENT_KINDS",
    "ACCEPTING",
    "SCOPES",
    "Edge",
    "Component",
    "Variable",
    "VarNames",
    "ModuleState",
    "ModuleReader",
    "FOREACH_TAGS",
]

COMPONENT_KINDS = ("PLANT", "SPEC", "SUPERVISOR", "PROPERTY")
ACCEPTING = ":accepting"
SCOPES = ("LOCAL", "OPTIONAL_PARAMETER", "REQUIRED_PARAMETER")
"""Waters' ``Scope`` attribute of ``<EventDecl>`` and ``<ConstantAlias>``: a name of
the module itself, or a parameter an instance may or must bind."""
FOREACH_TAGS = ("ForeachComponent", "ForeachEvent", "ForeachEventAlias", "Foreach")


@dataclass
class Edge:
    """One edge after expansion: its events (global names), guards and
    ``(variable, op, rhs, line)`` actions (the variable as written in the module until
    :func:`.wmod_graph.resolve_component` names it globally)."""

    src: str
    dst: str
    events: list[tuple[str, XmlNode]]
    guards: list[Expr]
    actions: list[tuple[str, str, Expr, int]]
    line: int


class VarNames:
    """The variables one module (or instance) can name: ``resolve`` gives the global
    name of a variable as written there, or ``None``. The top module sees every
    variable under its own name; an instance sees only its own, prefixed ones."""

    def __init__(self, variables: dict[str, Variable], local: dict[str, str] | None) -> None:
        self.variables = variables
        self.local = local

    def resolve(self, name: str) -> str | None:
        if self.local is None:
            return name if name in self.variables else None
        return self.local.get(name)


@dataclass
class Component:
    name: str
    kind: str
    line: int
    scope: dict[str, Value]
    names: VarNames
    where: str | None
    nodes: list[str] = field(default_factory=list)
    node_line: dict[str, int] = field(default_factory=dict)
    initial: list[tuple[str, int]] = field(default_factory=list)
    marked: set[str] = field(default_factory=set)
    accepting_in_alphabet: bool = False
    alphabet: set[str] = field(default_factory=set)
    edges: list[Edge] = field(default_factory=list)
    extended: bool = False  # has a guard/action block
    variables: list[str] = field(default_factory=list)  # used, in order of first use
    writes: set[str] = field(default_factory=set)  # assigned by an action


@dataclass
class Variable:
    name: str  # global (prefixed inside an instance)
    local_name: str  # as its module writes it
    line: int
    values: tuple[Value, ...]
    initial: Expr | None
    marking: Expr | None  # the :accepting predicate, if any
    scope: dict[str, Value]
    names: VarNames
    where: str | None


@dataclass
class ModuleState:
    """What every reader of one top module and its instances writes into."""

    limits: ReadLimits
    events: dict[str, Event] = field(default_factory=dict)
    order: dict[str, int] = field(default_factory=dict)
    propositions: set[str] = field(default_factory=set)
    variables: dict[str, Variable] = field(default_factory=dict)
    components: list[Component] = field(default_factory=list)
    atoms: dict[str, str] = field(default_factory=dict)  # enumeration atom -> its variable
    variable_values: int = 0  # the values of every variable's range, together
    elements: int = 0  # elements the foreach blocks and instances expand to, together
    trees: dict[str, XmlNode] = field(default_factory=dict)  # parsed instantiated files
    sizes: dict[str, int] = field(default_factory=dict)  # measured module files (wmod_count)
    nondeterministic: bool = False  # read_wmod_nd: several initial nodes and targets kept


@dataclass
class Site:
    """Where an instance is written: the including file and line, for the errors
    that belong there (an unbound required parameter)."""

    name: str
    module: str
    where: str | None
    line: int


class ModuleReader:
    """Expands one module (see the module docstring); :meth:`read` gives the
    components as ``(kind, automaton)``, keeping several initial nodes and targets
    with ``nondeterministic`` (:func:`.wmod.parse_wmod_nd`)."""

    def __init__(
        self,
        root: XmlNode,
        where: str | None,
        limits: ReadLimits | None,
        *,
        state: ModuleState | None = None,
        prefix: str = "",
        chain: tuple[str, ...] = (),
        site: Site | None = None,
        event_bindings: dict[str, list[str]] | None = None,
        constant_bindings: dict[str, Value] | None = None,
        nondeterministic: bool = False,
        charged: int = 0,
    ) -> None:
        self.root = root
        self.where = where
        if state is None:
            limits = default_limits() if limits is None else limits
            state = ModuleState(limits, nondeterministic=nondeterministic)
        self.state = state
        self.limits = self.state.limits
        self.events = self.state.events
        self.order = self.state.order
        self.propositions = self.state.propositions
        self.variables = self.state.variables
        self.components = self.state.components
        self.atoms = self.state.atoms
        self.prefix = prefix  # '' for the top module, 'inst.' inside an instance
        self.chain = chain  # the resolved files of the instances around this module
        self.site = site
        self.charged = charged  # the measure of this module its instance counted
        self.instances: dict[str, int] = {}  # instance name -> its line in this file
        self.event_bindings = event_bindings or {}
        self.constant_bindings = constant_bindings or {}
        self.constants: dict[str, Value] = {}
        self.aliases: dict[str, list[str]] = {}
        # the event and proposition names this module declares -> their global names
        self.names: dict[str, list[str]] = {}
        self.var_names = VarNames(self.variables, {} if prefix else None)

    def err(self, message: str, node: XmlNode | int | None) -> FormatError:
        line = node if isinstance(node, int) or node is None else node.line
        return FormatError(message, self.where, line)

    def unsupported(self, node: XmlNode, context: str) -> FormatError:
        return self.err(f"<{node.tag}> in {context} is not supported", node)

    def lookup_in(self, scope: dict[str, Value]) -> Callable[[str, int], Value | VarSlot]:
        def lookup(name: str, line: int) -> Value | VarSlot:
            if name in scope:
                return scope[name]
            if self.var_names.resolve(name) is not None:
                raise ExprError(f"variable {name!r} where a constant is needed", line)
            if name in self.names or name in self.aliases or name == ACCEPTING:
                what = "event alias" if name in self.aliases else "event"
                if any(n in self.propositions for n in self.event_names(name)):
                    what = "proposition"
                raise ExprError(f"{what} {name!r} where a constant is needed", line)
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
        """The (possibly indexed) name of a component, instance or variable element,
        as the module writes it (no instance prefix)."""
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

    def read(self) -> tuple[str, list[tuple[str, Automaton | NondeterministicAutomaton]]]:
        """The top module: its name and its components as ``(kind, automaton)``
        (nondeterministic ones only when the state says ``nondeterministic``)."""
        from .wmod_kinds import unfold_module

        self.expand()
        names: dict[str, Component] = {}
        for comp in self.components:
            if comp.name in names:
                first = names[comp.name]
                raise FormatError(
                    f"component {comp.name!r} is defined twice (first at "
                    f"{_place(first.where, first.line, comp.where)})",
                    comp.where,
                    comp.line,
                )
            names[comp.name] = comp
        return self.root.attrs.get("Name", ""), unfold_module(self)

    def expand(self) -> None:
        """Read the declarations and the components of this module (and of the
        instances in it) into the shared :class:`ModuleState`."""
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

    def check_expansion(self, root: XmlNode) -> None:
        """Count what ``root`` expands to before anything is built, instances as their
        modules' measured sizes (:func:`.wmod_count.check_expansion`)."""
        from .wmod_count import check_expansion

        check_expansion(self, root)

    def scope_of(self, decl: XmlNode, what: str) -> str:
        scope = decl.attrs.get("Scope", "LOCAL")
        if scope not in SCOPES:
            raise self.err(
                f"{what}: Scope must be one of {', '.join(SCOPES)}, not {scope[:40]!r}", decl
            )
        return scope

    def unbound(self, what: str, name: str) -> FormatError:
        """An instance leaves a required parameter of its module unbound."""
        assert self.site is not None
        return FormatError(
            f"instance {self.site.name!r} of module {self.site.module!r}: required "
            f"{what} parameter {name!r} is not bound (no <ParameterBinding Name={name!r}>)",
            self.site.where,
            self.site.line,
        )

    def read_constants(self, node: XmlNode) -> None:
        for alias in node.parts():
            if alias.tag != "ConstantAlias":
                raise self.unsupported(alias, "<ConstantAliasList>")
            name = alias.attrs.get("Name")
            if not name:
                raise self.err("<ConstantAlias> needs a Name and one expression", alias)
            if name in self.constants:
                raise self.err(f"constant {name!r} is defined twice", alias)
            scope = self.scope_of(alias, f"constant {name!r}")
            if self.site is not None and scope != "LOCAL":
                if name in self.constant_bindings:
                    self.constants[name] = self.constant_bindings[name]
                    continue
                if scope == "REQUIRED_PARAMETER":
                    raise self.unbound("constant", name)
            body = [
                c for p in alias.parts() if p.tag == "ConstantAliasExpression" for c in p.parts()
            ]
            if len(body) != 1:
                raise self.err("<ConstantAlias> needs a Name and one expression", alias)
            self.constants[name] = self.value(body[0], self.constants)

    def read_events(self, decl_list: XmlNode) -> None:
        for decl in decl_list.parts():
            if decl.tag != "EventDecl":
                raise self.unsupported(decl, "<EventDeclList>")
            name = decl.attrs.get("Name")
            if not name:
                raise self.err("<EventDecl> without a Name", decl)
            kind = decl.attrs.get("Kind")
            scope = self.scope_of(decl, f"event {name!r}")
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
            if any(n in self.names for n in names):
                raise self.err(f"event {name!r} is declared twice", decl)
            if self.site is not None and scope != "LOCAL":
                if name in self.event_bindings:
                    if len(names) > 1:
                        raise self.err(
                            f"event parameter {name!r} with a <RangeList> cannot be bound "
                            "(indexed event parameters are not supported)",
                            decl,
                        )
                    self.bind_event(name, kind, decl)
                    continue
                if scope == "REQUIRED_PARAMETER":
                    raise self.unbound("event", name)
                # an optional parameter left unbound is an event of the instance's own
            for n in names:
                if n == ACCEPTING and kind == "PROPOSITION":
                    # the marking proposition is one for every module (Waters' :accepting)
                    self.names[n] = [n]
                    self.propositions.add(n)
                    continue
                full = self.prefix + n
                if full in self.events or full in self.propositions:
                    raise self.err(f"event {full!r} is declared twice", decl)
                self.names[n] = [full]
                if kind == "PROPOSITION":
                    self.propositions.add(full)
                else:
                    self.events[full] = Event(
                        full, kind == "CONTROLLABLE", obs_text in ("true", "1")
                    )
                    self.order[full] = len(self.order)
            self.limits.check("events", len(self.events), self.where, decl.line)

    def bind_event(self, name: str, kind: str, decl: XmlNode) -> None:
        """Bind the event parameter ``name`` to the events the instance gives it."""
        bound = self.event_bindings[name]
        for full in bound:
            if kind == "PROPOSITION":
                ok = full in self.propositions
                wanted = "a proposition"
            else:
                event = self.events.get(full)
                ok = event is not None and event.controllable == (kind == "CONTROLLABLE")
                wanted = f"an event of kind {kind}"
            if not ok:
                assert self.site is not None
                if full in self.propositions:
                    got = "a proposition"
                elif full in self.events:
                    got = f"an event of kind {_kind(self.events[full])}"
                else:
                    got = "not declared"
                raise FormatError(
                    f"instance {self.site.name!r}: parameter {name!r} of module "
                    f"{self.site.module!r} is {wanted}, but {full!r} is {got}",
                    self.site.where,
                    self.site.line,
                )
        self.names[name] = list(bound)

    def read_aliases(self, node: XmlNode) -> None:
        for alias in node.parts():
            if alias.tag != "EventAlias":
                raise self.unsupported(alias, "<EventAliasList>")
            name = alias.attrs.get("Name")
            bodies = [p for p in alias.parts() if p.tag == "EventListExpression"]
            if not name or len(bodies) != 1:
                raise self.err("<EventAlias> needs a Name and an <EventListExpression>", alias)
            if name in self.aliases or name in self.names or name == ACCEPTING:
                raise self.err(f"event alias {name!r} clashes with an earlier name", alias)
            items = [
                c for p in bodies[0].parts() for c in (p.parts() if p.tag == "EventList" else [p])
            ]
            self.aliases[name] = [
                n for n, _ in self.labels(items, self.constants, f"alias {name!r}")
            ]

    def event_names(self, name: str) -> list[str]:
        """The global events (or propositions) a label ``name`` of this module means."""
        if name in self.aliases:
            return self.aliases[name]
        if name in self.names:
            return self.names[name]
        if name == ACCEPTING:
            return [name]
        # undeclared: reported where it is used, under the name it would have
        return [self.prefix + name]

    def labels(
        self, items: list[XmlNode], scope: dict[str, Value], context: str
    ) -> list[tuple[str, XmlNode]]:
        """Event (and proposition) names of a label list, global (an instance's own
        events prefixed, its parameters bound), aliases and foreach expanded."""
        out: list[tuple[str, XmlNode]] = []
        for item in items:
            if item.tag in FOREACH_TAGS:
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
            out += [(n, item) for n in self.event_names(name)]
            # a label list names each event at most once: nested foreach blocks or
            # aliases doubling each other stop here, not after billions of labels
            self.limits.check("events", len(out), self.where, item.line)
        return out

    # --- components ---------------------------------------------------------------

    def read_component_list(self, items: list[XmlNode], scope: dict[str, Value]) -> None:
        from .wmod_graph import read_component, read_variable
        from .wmod_instance import read_instance

        for comp in items:
            if comp.tag == "SimpleComponent":
                read_component(self, comp, scope)
            elif comp.tag == "VariableComponent":
                read_variable(self, comp, scope)
            elif comp.tag == "InstanceComponent":
                read_instance(self, comp, scope)
            elif comp.tag in FOREACH_TAGS:
                for inner, body in self.foreach(comp, scope):
                    self.read_component_list(body, inner)
            else:
                raise self.unsupported(comp, "<ComponentList>")


def _kind(event: Event) -> str:
    return "CONTROLLABLE" if event.controllable else "UNCONTROLLABLE"


def _place(where: str | None, line: int, here: str | None) -> str:
    """``line 12`` in the same file, ``f.wmod:12`` in another."""
    return f"line {line}" if where == here else f"{where}:{line}"
