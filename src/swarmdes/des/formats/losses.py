"""What a file format cannot hold of a model: the one home of the "lost" cells of
the construct table in docs/formats.md.

:func:`losses` lists, for a model and a target format, each kind of content the
model has and the format drops, as a short phrase naming what and how many
(``"2 state attributes"``, ``"1 event's extra flags (+Yp+)"``, ``"the automaton's
name 'g'"``); it is computed from the model's content, so a kind the model does not
have gives no phrase. :func:`warn_losses` turns the phrases of one written file into
one :class:`~swarmdes.des.errors.FormatWarning`; :func:`~swarmdes.des.formats.write_model`
and :func:`~swarmdes.des.formats.write_module` (and so ``swarmdes convert``) emit it
after the file is written. The per-format writers (``write_fsm``, ``write_wmod``,
...) write silently; what they drop is what :func:`losses` says.

What counts as lost (:data:`LOST_IN` is the table the docs' construct table must
agree with, tested in ``tests/des/test_format_losses.py``):

* attributes (``Automaton.attributes``: libFAUDES state, event and transition
  attributes kept verbatim, the extra flag letters of an event, the probabilities
  of a stochastic ``.fsm``) in the formats with nowhere to put them; attribute kinds
  that no format knows are lost everywhere, ``.json`` included;
* the observability of unobservable events in ``.cif`` (they read back observable);
* events without transitions in ``.fsm`` (its alphabet is the events on transitions);
* the automaton's name in ``.fsm`` (read back as the file's name), unless the file is
  named after it;
* the names of states where the writer numbers them: in ``.cif`` when a name is not
  a CIF identifier (``q0, q1, ...``), and in every format but ``.json`` when states
  that are not strings would get the same name (``0 .. n-1``).

Our choice on states that are not strings (product tuples, observer sets, integers):
where their flat names (``('q0', 'idle')`` -> ``q0.idle``, ``frozenset`` ->
``{a,b}``, ``3`` -> ``3``) are all different, nothing is reported. The renaming is
one to one and documented (docs/formats.md, "State names"): the automaton read back
is the one written, its states named by the rule; only the Python type of a state
is not kept (``.json`` keeps it). Where two flat names collide the states are
numbered, their names are lost, and that is reported.
"""

from __future__ import annotations

import warnings
from collections.abc import Collection, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any, TypeAlias

from ..automaton import Automaton, _flat_name
from ..errors import FormatWarning
from ..nondeterministic import NondeterministicAutomaton
from ._io import PathLike

__all__ = ["LOST_IN", "ATTRIBUTE_KINDS", "losses", "module_losses", "warn_losses"]

Model: TypeAlias = Automaton | NondeterministicAutomaton

_ALL = frozenset({".gen", ".fsm", ".json", ".wmod", ".cif"})
_NOT_JSON = _ALL - {".json"}

#: The attribute kinds the formats know (``Automaton.attributes``); any other kind is
#: held by none of them.
ATTRIBUTE_KINDS = ("state", "event", "transition", "probability")

#: Each kind of content and the formats that cannot hold it (``.dot``, a picture, is
#: in none: it claims to hold nothing). The keys name the rows of the construct table
#: in docs/formats.md.
LOST_IN: Mapping[str, frozenset[str]] = {
    "state attributes": frozenset({".fsm", ".wmod", ".cif"}),
    "event attributes": frozenset({".fsm", ".wmod", ".cif"}),
    "transition attributes": frozenset({".fsm", ".wmod", ".cif"}),
    "extra event flags": frozenset({".fsm", ".wmod", ".cif"}),
    "transition probabilities": frozenset({".gen", ".wmod", ".cif"}),
    "other attribute kinds": _ALL,
    "observability": frozenset({".cif"}),
    "events without transitions": frozenset({".fsm"}),
    "automaton name": frozenset({".fsm"}),
    "colliding state names": _NOT_JSON,
    "state names that are not CIF identifiers": frozenset({".cif"}),
}

#: How many names a phrase lists before ``...``.
_NAMED = 3


def _count(n: int, one: str, many: str) -> str:
    return f"{n} {one if n == 1 else many}"


def _names(names: Sequence[str], quoted: bool = True) -> str:
    shown = ", ".join(repr(n) if quoted else n for n in names[:_NAMED])
    return shown + (", ..." if len(names) > _NAMED else "")


def _split_event_attribute(raw: str) -> tuple[str, str]:
    """``(extra flags, rest)`` of an event attribute as the ``.gen`` reader keeps it:
    the flag letters beyond C/c/O/o as a leading ``+..+``, then any other text (the
    ``.gen`` writer splits it the same way)."""
    if raw.startswith("+"):
        extra, _, rest = raw[1:].partition("+")
        return extra, rest.strip()
    return "", raw.strip()


def _attribute_losses(model: Model, ext: str) -> list[str]:
    """The phrases for ``model.attributes``: only entries with text whose state, event
    or transition the model has count (those are what a writer could write)."""
    attrs = model.attributes
    out: list[str] = []
    if not any(attrs.values()):  # the common case: nothing to count, no sets built
        return out

    def lost(kind: str) -> bool:
        return ext in LOST_IN[kind]

    states = attrs.get("state", {})
    if states and lost("state attributes"):
        present = set(model.states)
        n = sum(1 for s, v in states.items() if v and s in present)
        if n:
            out.append(_count(n, "state attribute", "state attributes"))
    by_event = attrs.get("event", {})
    if by_event and (lost("event attributes") or lost("extra event flags")):
        flags: list[str] = []
        rest = 0
        for e in model.event_names:  # in alphabet order, so that the message is stable
            extra, other = _split_event_attribute(by_event.get(e, ""))
            if extra:
                flags.append(f"+{extra}+")
            rest += bool(other)
        if rest and lost("event attributes"):
            out.append(_count(rest, "event attribute", "event attributes"))
        if flags and lost("extra event flags"):
            distinct = list(dict.fromkeys(flags))
            whose = "1 event's" if len(flags) == 1 else f"{len(flags)} events'"
            out.append(f"{whose} extra flags ({_names(distinct, quoted=False)})")
    triples: set[Any] | None = None
    for kind, one, many in (  # ``many`` is also the kind's key in LOST_IN
        ("transition", "transition attribute", "transition attributes"),
        ("probability", "transition probability", "transition probabilities"),
    ):
        values = attrs.get(kind, {})
        if values and lost(many):
            triples = set(model.transitions) if triples is None else triples
            n = sum(1 for tr, v in values.items() if v and tr in triples)
            if n:
                out.append(_count(n, one, many))
    if lost("other attribute kinds"):
        for kind, values in attrs.items():
            if kind not in ATTRIBUTE_KINDS and values:
                out.append(f"{_count(len(values), 'attribute', 'attributes')} of kind {kind!r}")
    return out


def _string_names(model: Model) -> list[str] | None:
    """The state names a writer other than ``.json`` uses, in state order, or ``None``
    when they are numbered ``0 .. n-1`` because two flat names collide
    (:meth:`Automaton.relabel`)."""
    if all(isinstance(s, str) for s in model.states):
        return [str(s) for s in model.states]
    names = [_flat_name(s) for s in model.states]
    return names if len(set(names)) == len(names) else None


def _state_losses(model: Model, ext: str) -> list[str]:
    if ext not in LOST_IN["colliding state names"] or not model.states:
        return []
    n = len(model.states)
    names = _string_names(model)
    if names is None:
        return [
            f"the names of {_count(n, 'state', 'states')} (two would be named "
            f"alike, so they are numbered 0..{n - 1})"
        ]
    if ext in LOST_IN["state names that are not CIF identifiers"]:
        from .cif import _IDENT, _KEYWORDS  # the writer's own test of a location name

        bad = [q for q in names if not _IDENT.fullmatch(q) or q in _KEYWORDS]
        if bad:
            verb = "is not a CIF identifier" if len(bad) == 1 else "are not CIF identifiers"
            return [
                f"the names of {_count(n, 'state', 'states')} (written q0..q{n - 1}: "
                f"{_names(bad)} {verb})"
            ]
    return []


def losses(model: Model, ext: str, path: PathLike | None = None) -> list[str]:
    """What writing ``model`` in the format ``ext`` (``".gen"``, ``".fsm"``,
    ``".json"``, ``".wmod"``, ``".cif"``; ``".dot"`` and any other: nothing) drops,
    one short phrase per kind of content (:data:`LOST_IN`), empty when the format
    holds all of it.

    ``path`` is the file to be written: ``.fsm`` names the automaton after the file,
    so its name is lost unless the file is named after it (without ``path``, it is
    reported whenever the format is ``.fsm``).
    """
    ext = ext.lower()
    if ext not in _ALL:
        return []
    out = _attribute_losses(model, ext)
    if ext in LOST_IN["observability"]:
        hidden = [e.name for e in model.events if not e.observable]
        if hidden:
            out.append(
                f"the observability of {_count(len(hidden), 'event', 'events')} "
                f"({_names(hidden)}: read back observable)"
            )
    if ext in LOST_IN["events without transitions"]:
        used = {e for _, e, _ in model.transitions}
        idle = [e for e in model.event_names if e not in used]
        if idle:
            out.append(
                f"{_count(len(idle), 'event', 'events')} without transitions ({_names(idle)})"
            )
    if ext in LOST_IN["automaton name"] and (path is None or Path(path).stem != model.name):
        out.append(f"the automaton's name {model.name!r}")
    out += _state_losses(model, ext)
    return out


def module_losses(components: Iterable[tuple[Any, Model]], ext: str) -> list[str]:
    """:func:`losses` of the components of a module file (``.wmod``, ``.cif``; the
    kinds are not looked at): each phrase ends with ``of NAME`` when there are several
    components, so that the one warning of the file says whose content it is."""
    models = [m for _, m in components]
    if len(models) == 1:
        return losses(models[0], ext)
    return [f"{found} of {m.name}" for m in models for found in losses(m, ext)]


def warn_losses(found: Collection[str], path: PathLike, stacklevel: int = 2) -> None:
    """One :class:`FormatWarning` for the file ``path`` listing ``found`` (phrases of
    :func:`losses`), nothing when ``found`` is empty: ``out.fsm: the .fsm format
    cannot hold 2 state attributes, 1 event's extra flags (+Yp+); they are not
    written``. ``stacklevel`` counts as :func:`warnings.warn` does, from the caller
    of this function: 2 (the default) points at whoever called the writer that calls
    it."""
    if not found:
        return
    ext = Path(path).suffix.lower()
    warnings.warn(
        FormatWarning(
            f"the {ext} format cannot hold {', '.join(found)}; they are not written", str(path)
        ),
        stacklevel=stacklevel + 1,
    )
