"""Supremica / Waters module files (``.wmod``), plain-automaton subset.

A module (namespace ``http://waters.sourceforge.net/xsd/module``) holds::

    <Module Name="M">
      <EventDeclList>
        <EventDecl Kind="CONTROLLABLE" Name="a"/>
        <EventDecl Kind="UNCONTROLLABLE" Name="u" Observable="false"/>
        <EventDecl Kind="PROPOSITION" Name=":accepting"/>
      </EventDeclList>
      <ComponentList>
        <SimpleComponent Kind="PLANT" Name="G">      (PLANT|SPEC|SUPERVISOR|PROPERTY)
          <Graph>
            <LabelBlock> ... </LabelBlock>          blocked events (alphabet, no edge)
            <NodeList>
              <SimpleNode Initial="true" Name="s0">
                <EventList><SimpleIdentifier Name=":accepting"/></EventList>
              </SimpleNode> ...
            </NodeList>
            <EdgeList>
              <Edge Source="s0" Target="s1">
                <LabelBlock><SimpleIdentifier Name="a"/><SimpleIdentifier Name="b"/></LabelBlock>
              </Edge> ...
            </EdgeList>
          </Graph>
        </SimpleComponent>
      </ComponentList>
    </Module>

Waters semantics used: a component's alphabet is the set of events on its edges
plus its blocked events; one edge may carry several events; a state is marked when
its node carries the proposition ``:accepting``, and a component whose alphabet does
not contain ``:accepting`` at all has every state marked (so we write ``:accepting``
as a blocked event for an automaton without marked states).

Waters' automata may be nondeterministic: a graph may have several ``Initial="true"``
nodes and several edges of one node with the same event to different nodes (the
variable automata Supremica's analyser builds have several initial states, Supremica
issue 90; ESCET's cif2supremica writes every graph ``Deterministic="false"`` because
CIF automata may be nondeterministic). :func:`read_wmod_nd` reads such components as
:class:`~swarmdes.des.NondeterministicAutomaton` s and the writer takes them;
:func:`read_wmod` keeps returning deterministic automata and refuses them with the
line and a pointer to :func:`read_wmod_nd`. A graph with nodes but no initial node
is refused by both (docs/formats.md says why).

Extended finite automata, parametrised modules and instances are read by expanding
and unfolding them (:mod:`.wmod_read`, :mod:`.wmod_graph`, :mod:`.wmod_instance`,
:mod:`.wmod_kinds`, :mod:`.wmod_efa`): variables with finite ranges, guards and
actions (also shared by components of different kinds, which keep their kinds),
``foreach`` blocks, constants, event aliases, indexed names, and
``<InstanceComponent>`` with ``<ParameterBinding>`` (the instantiated module read from
the file next to the including one). Group nodes and primed variables in guards are
rejected with a :class:`FormatError` naming the file, line and construct.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TypeAlias

from ..automaton import Automaton
from ..errors import FormatError, ModelError
from ..events import merge_alphabets
from ..nondeterministic import NondeterministicAutomaton, as_nondeterministic
from ._io import PathLike, atomic_write_text, string_states
from .limits import ReadLimits
from .wmod_read import ACCEPTING, COMPONENT_KINDS, ModuleReader
from .wmod_xml import parse_xml

__all__ = [
    "COMPONENT_KINDS",
    "read_wmod",
    "parse_wmod",
    "read_wmod_nd",
    "parse_wmod_nd",
    "write_wmod",
    "wmod_text",
]

#: What the writer takes: a deterministic or a nondeterministic automaton.
Model: TypeAlias = Automaton | NondeterministicAutomaton

_NS_MODULE = "http://waters.sourceforge.net/xsd/module"
_NS_BASE = "http://waters.sourceforge.net/xsd/base"


def parse_wmod(
    data: bytes | str, path: PathLike | None = None, limits: ReadLimits | None = None
) -> tuple[str, list[tuple[str, Automaton]]]:
    """Parse a module: its name and its components as ``(kind, automaton)``.

    Extended finite automata (variables, guards and actions), ``foreach`` blocks,
    constants, event aliases and indexed names are expanded and unfolded into plain
    automata (:mod:`.wmod_read`, :mod:`.wmod_kinds`, :mod:`.wmod_efa`); ``limits``
    bounds what the unfolding may build (default: :func:`~.limits.default_limits`).
    Instances (``<InstanceComponent>``) are resolved relative to ``path``, so a
    module with instances needs it (:mod:`.wmod_instance`). A nondeterministic
    component (several initial nodes, two edges of a node with one event to different
    nodes) is a :class:`FormatError` naming the line and :func:`parse_wmod_nd`.
    """
    where = None if path is None else str(path)
    name, comps = ModuleReader(parse_xml(data, where), where, limits).read()
    # read deterministically, every component is an Automaton already
    return name, [(k, a if isinstance(a, Automaton) else a.to_automaton()) for k, a in comps]


def parse_wmod_nd(
    data: bytes | str, path: PathLike | None = None, limits: ReadLimits | None = None
) -> tuple[str, list[tuple[str, NondeterministicAutomaton]]]:
    """:func:`parse_wmod` keeping nondeterminism: every component as a
    :class:`~swarmdes.des.NondeterministicAutomaton`, with all its ``Initial="true"``
    nodes and an edge per target; an EFA whose components sharing variables are of one
    kind is unfolded with several initial values and targets kept (docs/formats.md,
    "Waters .wmod"). A node-holding graph without an initial node is still refused."""
    where = None if path is None else str(path)
    reader = ModuleReader(parse_xml(data, where), where, limits, nondeterministic=True)
    name, comps = reader.read()
    return name, [(k, as_nondeterministic(a)) for k, a in comps]


def read_wmod(path: PathLike, limits: ReadLimits | None = None) -> list[tuple[str, Automaton]]:
    """Read a Waters module: every component as ``(kind, automaton)``, in file order.

    ``kind`` is one of :data:`COMPONENT_KINDS`. Components of one kind that share
    variables come out as one unfolded automaton named ``A||B``; components of
    different kinds sharing variables as a PLANT part and a specification part of
    their own kinds (docs/formats.md, "Variables shared by components of different
    kinds"); the components of an instance ``I`` named ``I.comp``.
    """
    return parse_wmod(Path(path).read_bytes(), path, limits)[1]


def read_wmod_nd(
    path: PathLike, limits: ReadLimits | None = None
) -> list[tuple[str, NondeterministicAutomaton]]:
    """:func:`read_wmod` through :func:`parse_wmod_nd`: every component as a
    ``(kind, NondeterministicAutomaton)``."""
    return parse_wmod_nd(Path(path).read_bytes(), path, limits)[1]


# --- writing ------------------------------------------------------------------------


def _xml_attr(value: str, where: str | None) -> str:
    for ch in value:
        if (ord(ch) < 0x20 and ch not in "\t\n\r") or ch in "\ufffe\uffff":
            raise FormatError(
                f"cannot write {value!r} to XML: control character U+{ord(ch):04X}", where
            )
    return (
        value.replace("&", "&amp;")
        .replace("<", "&lt;")
        .replace(">", "&gt;")
        .replace('"', "&quot;")
        .replace("\t", "&#9;")
        .replace("\n", "&#10;")
        .replace("\r", "&#13;")
    )


def _string_model(model: Model, where: str | None) -> Model:
    """``model`` with string states, an :class:`Automaton` when it is deterministic;
    an automaton with states but no initial one is refused (the readers refuse such
    a graph, so it would not read back)."""
    if isinstance(model, Automaton):
        return string_states(model)
    if model.is_deterministic:
        return string_states(model.to_automaton())
    if model.states and not model.initials:
        raise FormatError(
            f"cannot write {model.name}: a .wmod component with states needs an initial "
            'node (swarmdes reads none without Initial="true"); write .gen, .json or .cif',
            where,
        )
    return model if all(isinstance(s, str) for s in model.states) else model.relabel()


def wmod_text(
    components: Sequence[tuple[str, Model]], module_name: str, path: PathLike | None = None
) -> str:
    """The ``.wmod`` text of ``components`` (``(kind, automaton)`` pairs).

    A nondeterministic automaton is written with an ``Initial="true"`` node per initial
    state and an edge per target, in a ``<Graph Deterministic="false">`` (Waters' flag
    for such a graph, as ESCET's cif2supremica writes it); a deterministic one exactly
    as before."""
    where = None if path is None else str(path)

    def q(value: str) -> str:
        return '"' + _xml_attr(value, where) + '"'

    comps: list[tuple[str, Model]] = []
    seen: set[str] = set()
    for kind, automaton in components:
        k = kind.upper()
        if k not in COMPONENT_KINDS:
            raise FormatError(
                f"component kind {kind!r} is not one of {', '.join(COMPONENT_KINDS)}", where
            )
        if automaton.name in seen:
            raise FormatError(
                f"two components are named {automaton.name!r}; Waters "
                "component names must be unique",
                where,
            )
        seen.add(automaton.name)
        a = _string_model(automaton, where)
        if ACCEPTING in a.event_names:
            raise FormatError(f"event name {ACCEPTING!r} is reserved for marking in .wmod", where)
        comps.append((k, a))
    try:
        alphabet = merge_alphabets((a.events for _, a in comps), where="module")
    except ModelError as err:
        raise FormatError(str(err), where) from None
    out = [
        '<?xml version="1.0" encoding="UTF-8" standalone="yes"?>',
        f'<Module Name={q(module_name)} xmlns="{_NS_MODULE}" xmlns:B="{_NS_BASE}">',
        "<EventDeclList>",
        f'<EventDecl Kind="PROPOSITION" Name="{ACCEPTING}"/>',
    ]
    for e in alphabet:
        kind = "CONTROLLABLE" if e.controllable else "UNCONTROLLABLE"
        obs = "" if e.observable else ' Observable="false"'
        out.append(f'<EventDecl Kind="{kind}" Name={q(e.name)}{obs}/>')
    out += ["</EventDeclList>", "<ComponentList>"]
    for kind, a in comps:
        out.append(f'<SimpleComponent Kind="{kind}" Name={q(a.name)}>')
        if isinstance(a, Automaton):
            initials = frozenset() if a.initial is None else frozenset({a.initial})
            out.append("<Graph>")
        else:
            initials = a.initials
            out.append('<Graph Deterministic="false">')
        used = {e for _, e, _ in a.transitions}
        blocked = [e.name for e in a.events if e.name not in used]
        if not a.marked:
            blocked.insert(0, ACCEPTING)
        if blocked:
            out.append("<LabelBlock>")
            out += [f"<SimpleIdentifier Name={q(n)}/>" for n in blocked]
            out.append("</LabelBlock>")
        if a.states:
            out.append("<NodeList>")
            for s in a.states:
                assert isinstance(s, str)
                init = ' Initial="true"' if s in initials else ""
                if s in a.marked:
                    out.append(f"<SimpleNode{init} Name={q(s)}>")
                    out.append(f'<EventList><SimpleIdentifier Name="{ACCEPTING}"/></EventList>')
                    out.append("</SimpleNode>")
                else:
                    out.append(f"<SimpleNode{init} Name={q(s)}/>")
            out.append("</NodeList>")
        edges: dict[tuple[str, str], list[str]] = {}
        for src, ev, dst in a.transitions:
            edges.setdefault((str(src), str(dst)), []).append(ev)
        if edges:
            out.append("<EdgeList>")
            for (src, dst), evs in edges.items():
                out.append(f"<Edge Source={q(src)} Target={q(dst)}>")
                out.append("<LabelBlock>")
                out += [f"<SimpleIdentifier Name={q(ev)}/>" for ev in evs]
                out.append("</LabelBlock>")
                out.append("</Edge>")
            out.append("</EdgeList>")
        out += ["</Graph>", "</SimpleComponent>"]
    out += ["</ComponentList>", "</Module>", ""]
    return "\n".join(out)


def write_wmod(
    path: PathLike, components: Iterable[tuple[str, Model]], module_name: str | None = None
) -> None:
    """Write ``components`` (``(kind, automaton)`` pairs) as one Waters module.

    ``module_name`` defaults to the file name without extension. Events shared by
    several components must carry the same controllability and observability. An
    automaton may be nondeterministic (:func:`wmod_text`), but not without an initial
    state while it has states.
    """
    name = Path(path).stem if module_name is None else module_name
    atomic_write_text(path, wmod_text(list(components), name, path))
