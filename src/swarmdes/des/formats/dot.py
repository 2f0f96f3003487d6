"""Graphviz DOT export (write-only).

Conventions (the same as the pure-Python drawing in :mod:`.draw`): marked states
are double circles, each initial state has an arrow from an invisible point,
uncontrollable events are dashed edges, unobservable events are grey. Transitions
between the same two states with the same style share one edge whose label lists
the events. A :class:`~swarmdes.des.NondeterministicAutomaton` is drawn the same
way: one arrow per initial state, one edge per target.
"""

from __future__ import annotations

from typing import TypeAlias

from ..automaton import Automaton, State
from ..nondeterministic import NondeterministicAutomaton
from ._io import PathLike, atomic_write_text, string_states

__all__ = ["dot_text", "write_dot", "edge_groups", "initial_states", "drawn_states", "GREY"]

GREY = "#8c8c8c"

#: What the DOT export and the drawings take.
Drawable: TypeAlias = Automaton | NondeterministicAutomaton


def _q(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def drawn_states(automaton: Drawable) -> Drawable:
    """``automaton`` with string states (relabelled where they are not)."""
    if isinstance(automaton, Automaton):
        return string_states(automaton)
    if all(isinstance(s, str) for s in automaton.states):
        return automaton
    return automaton.relabel()


def initial_states(a: Drawable) -> list[State]:
    """The initial states of ``a`` in state order (none, one, or several)."""
    if isinstance(a, Automaton):
        return [] if a.initial is None else [a.initial]
    return [s for s in a.states if s in a.initials]


def edge_groups(a: Drawable) -> dict[tuple[State, State, bool, bool], list[str]]:
    """Transitions grouped by ``(source, target, controllable, observable)``."""
    kinds = {e.name: e for e in a.events}
    groups: dict[tuple[State, State, bool, bool], list[str]] = {}
    for src, ev, dst in a.transitions:
        e = kinds[ev]
        groups.setdefault((src, dst, e.controllable, e.observable), []).append(ev)
    return groups


def dot_text(automaton: Drawable) -> str:
    """The DOT source of ``automaton`` (non-string states relabelled)."""
    a = drawn_states(automaton)
    out = [
        f"digraph {_q(a.name)} {{",
        "  rankdir=LR;",
        '  node [shape=circle, fontname="Helvetica", fontsize=12];',
        '  edge [fontname="Helvetica", fontsize=11];',
    ]
    for i, s in enumerate(initial_states(a)):
        point = _q("__initial__" if i == 0 else f"__initial__{i}")
        out.append(f'  {point} [shape=point, style=invis, width=0.05, label=""];')
        out.append(f"  {point} -> {_q(str(s))};")
    for s in a.states:
        shape = "doublecircle" if s in a.marked else "circle"
        out.append(f"  {_q(str(s))} [shape={shape}];")
    for (src, dst, controllable, observable), events in edge_groups(a).items():
        attrs = [f"label={_q(', '.join(events))}"]
        if not controllable:
            attrs.append("style=dashed")
        if not observable:
            attrs.append(f'color="{GREY}", fontcolor="{GREY}"')
        out.append(f"  {_q(str(src))} -> {_q(str(dst))} [{', '.join(attrs)}];")
    out.append("}")
    return "\n".join(out) + "\n"


def write_dot(automaton: Drawable, path: PathLike) -> None:
    """Write the DOT source of ``automaton`` to ``path`` (atomically)."""
    atomic_write_text(path, dot_text(automaton))
