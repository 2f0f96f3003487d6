"""UMDES / DESUMA ``.fsm`` files (University of Michigan DES tools).

Layout, as read and written by UMDES-LIB and DESUMA (Lafortune's group, U. Michigan)::

    3                       <- number of states

    s0  1  2                <- state, marked (1/0), number of outgoing transitions
    a   s1  c   o           <- event, target state, c|uc (un)controllable, o|uo (un)observable
    b   s2  uc  1   0.25    <- DESops: 1|0 for o|uo, and a probability column

    s1  0  0
    ...

The first state listed is the initial state. Fields are separated by tabs (we read
any white space). The format has no automaton name (we use the file name) and no
alphabet section: the alphabet is the set of events that label a transition, so an
event without transitions is lost, and an event's flags are repeated on every one
of its transitions (they must agree).

As DESops reads it (``DESops.file.fsm``): the observability column may be ``1``/``0``
as well as ``o``/``uo``, and stochastic models carry a fifth column, the transition
probability, which is kept (``attributes["probability"]`` by transition triple, the
number's text) and written back. :func:`parse_fsm_nd` reads nondeterministic files
(several targets per event) into a
:class:`~swarmdes.des.NondeterministicAutomaton`; the first state is the only
initial state the format can express.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..automaton import Automaton
from ..errors import FormatError, ModelError
from ..events import Event
from ..nondeterministic import NondeterministicAutomaton
from ._io import PathLike, atomic_write_text, read_text, string_states
from .limits import MAX_NUMBER_DIGITS, ReadLimits, default_limits

__all__ = ["read_fsm", "parse_fsm", "read_fsm_nd", "parse_fsm_nd", "write_fsm", "fsm_text"]


def _is_count(word: str) -> bool:
    """A non-negative decimal integer in ASCII digits (``str.isdigit`` also accepts '³'),
    short enough to convert (:data:`~swarmdes.des.formats.limits.MAX_NUMBER_DIGITS`)."""
    return word.isascii() and word.isdigit() and len(word) <= MAX_NUMBER_DIGITS


_OBSERVABLE = {"o": True, "1": True, "uo": False, "0": False}


def _probability(word: str) -> bool:
    try:
        value = float(word) if len(word) <= 40 else -1.0
    except ValueError:
        return False
    return 0.0 <= value <= 1.0


def parse_fsm(
    text: str,
    path: PathLike | None = None,
    name: str = "fsm",
    limits: ReadLimits | None = None,
) -> Automaton:
    """Parse the text of a UMDES ``.fsm`` file; ``limits`` bounds the declared counts
    (default :func:`~swarmdes.des.formats.limits.default_limits`)."""
    automaton: Automaton = _parse(text, path, name, limits, False)
    return automaton


def parse_fsm_nd(
    text: str,
    path: PathLike | None = None,
    name: str = "fsm",
    limits: ReadLimits | None = None,
) -> NondeterministicAutomaton:
    """:func:`parse_fsm` allowing several targets per ``(state, event)``."""
    automaton: NondeterministicAutomaton = _parse(text, path, name, limits, True)
    return automaton


def _parse(
    text: str,
    path: PathLike | None,
    name: str,
    limits: ReadLimits | None,
    nondeterministic: bool,
) -> Any:
    where = None if path is None else str(path)
    limits = default_limits() if limits is None else limits

    def err(message: str, line: int | None) -> FormatError:
        return FormatError(message, where, line)

    lines = [(i, ln.split()) for i, ln in enumerate(text.split("\n"), 1) if ln.strip()]
    if not lines:
        raise err("empty file (expected the number of states on the first line)", 1)
    first_line, first = lines[0]
    if len(first) != 1 or not _is_count(first[0]):
        raise err(f"expected the number of states, found {' '.join(first)!r}", first_line)
    count = int(first[0])
    limits.check("states", count, where, first_line)
    states: list[str] = []
    state_line: dict[str, int] = {}
    marked: set[str] = set()
    events: dict[str, Event] = {}
    event_line: dict[str, int] = {}
    transitions: list[tuple[str, str, str]] = []
    targets: list[tuple[str, int]] = []
    delta: dict[tuple[str, str], tuple[str, int]] = {}
    listed: set[tuple[str, str, str]] = set()
    probability: dict[object, str] = {}
    k = 1
    for _ in range(count):
        if k >= len(lines):
            last = lines[-1][0] if lines else 1
            raise err(f"file ends after {len(states)} of {count} states", last)
        line, fields = lines[k]
        k += 1
        if len(fields) != 3:
            raise err(
                f"expected a state line 'name marked transitions', found {' '.join(fields)!r}", line
            )
        sname, flag, ntrans = fields
        if flag not in ("0", "1"):
            raise err(f"state {sname!r}: marked flag must be 0 or 1, not {flag!r}", line)
        if not _is_count(ntrans):
            raise err(
                f"state {sname!r}: number of transitions {ntrans!r} is not a non-negative integer",
                line,
            )
        if sname in state_line:
            raise err(f"state {sname!r} is listed twice (first at line {state_line[sname]})", line)
        state_line[sname] = line
        states.append(sname)
        if flag == "1":
            marked.add(sname)
        for j in range(int(ntrans)):
            if k >= len(lines):
                raise err(
                    f"state {sname!r} declares {ntrans} transitions but the file ends after {j}",
                    lines[-1][0],
                )
            tline, tf = lines[k]
            k += 1
            if len(tf) not in (4, 5):
                raise err(
                    f"state {sname!r} declares {ntrans} transitions; expected a "
                    f"transition line 'event target c|uc o|uo [probability]', found "
                    f"{' '.join(tf)!r}",
                    tline,
                )
            ev, dst, c, o = tf[:4]
            if len(tf) == 5:
                if not _probability(tf[4]):
                    raise err(
                        f"transition ({sname}, {ev}, {dst}): probability {tf[4][:40]!r} "
                        "is not a number from 0 to 1",
                        tline,
                    )
                probability[(sname, ev, dst)] = tf[4]
            if c not in ("c", "uc"):
                raise err(
                    f"transition ({sname}, {ev}, {dst}): controllability must be c or "
                    f"uc, not {c!r}",
                    tline,
                )
            if o not in _OBSERVABLE:
                raise err(
                    f"transition ({sname}, {ev}, {dst}): observability must be o, uo, 1 or 0, "
                    f"not {o!r}",
                    tline,
                )
            event = Event(ev, c == "c", _OBSERVABLE[o])
            known = events.get(ev)
            if known is None:
                events[ev] = event
                event_line[ev] = tline
            elif known != event:
                raise err(
                    f"event {ev!r} is {c}/{o} here but "
                    f"{'c' if known.controllable else 'uc'}/"
                    f"{'o' if known.observable else 'uo'} at line {event_line[ev]}",
                    tline,
                )
            prior = delta.get((sname, ev))
            if prior is not None:
                if prior[0] == dst or (sname, ev, dst) in listed:
                    raise err(f"transition ({sname}, {ev}, {dst}) is listed twice", tline)
                if not nondeterministic:
                    raise err(
                        f"nondeterministic: state {sname!r} has two transitions on {ev!r} "
                        f"(to {prior[0]!r} at line {prior[1]} and to {dst!r}); read it with "
                        "read_fsm_nd (a NondeterministicAutomaton)",
                        tline,
                    )
            else:
                delta[(sname, ev)] = (dst, tline)
            listed.add((sname, ev, dst))
            transitions.append((sname, ev, dst))
            targets.append((dst, tline))
    if k < len(lines):
        line, fields = lines[k]
        raise err(f"more lines than the {count} declared states: {' '.join(fields)!r}", line)
    for dst, tline in targets:
        if dst not in state_line:
            raise err(f"transition target {dst!r} is not a listed state", tline)
    attributes: dict[str, dict[object, str]] = {"probability": probability} if probability else {}
    try:
        if nondeterministic:
            return NondeterministicAutomaton(
                name,
                tuple(states),
                tuple(events.values()),
                tuple(transitions),
                frozenset(states[:1]),
                frozenset(marked),
                attributes,
            )
        return Automaton(
            name,
            tuple(states),
            tuple(events.values()),
            tuple(transitions),
            states[0] if states else None,
            frozenset(marked),
            attributes,
        )
    except ModelError as e:  # defensive: the checks above cover Automaton's
        raise FormatError(str(e), where) from None


def read_fsm(path: PathLike, limits: ReadLimits | None = None) -> Automaton:
    """Read a UMDES ``.fsm`` file; the automaton is named after the file."""
    return parse_fsm(read_text(path), path, Path(path).stem, limits)


def read_fsm_nd(path: PathLike, limits: ReadLimits | None = None) -> NondeterministicAutomaton:
    """Read a UMDES ``.fsm`` file as a :class:`NondeterministicAutomaton`."""
    return parse_fsm_nd(read_text(path), path, Path(path).stem, limits)


def fsm_text(automaton: Automaton | NondeterministicAutomaton, path: PathLike | None = None) -> str:
    """The UMDES text of ``automaton``: initial state first, tab separated, the
    probability column where the model has one.

    Raises :class:`FormatError` if a name contains white space (the format has no
    quoting) or the automaton has several initial states or none while it has states
    (the format has one: the first state). Events without transitions are not written
    (the format cannot).
    """
    where = None if path is None else str(path)
    a: Automaton | NondeterministicAutomaton
    if isinstance(automaton, NondeterministicAutomaton):
        if len(automaton.initials) > 1:
            raise FormatError(
                f"cannot write {automaton.name}: .fsm holds one initial state (the first "
                f"listed), not {len(automaton.initials)}; write .gen, .json or .cif",
                where,
            )
        if not automaton.initials and automaton.states:
            # the first state listed would read back as initial: a different language
            raise FormatError(
                f"cannot write {automaton.name}: .fsm cannot hold an automaton without "
                "an initial state (its first state is the initial one); write .gen, "
                ".json or .cif",
                where,
            )
        a = automaton if all(isinstance(s, str) for s in automaton.states) else automaton.relabel()
        initial = next(iter(a.initials), None)
        rows = {s: [(e, t) for e, ts in a.enabled(s).items() for t in ts] for s in a.states}
    else:
        a = string_states(automaton)
        initial = a.initial
        rows = {s: list(a.enabled(s).items()) for s in a.states}
    kinds = {e.name: e for e in a.events}
    probability = a.attributes.get("probability", {})
    for name in [str(s) for s in a.states] + list(a.event_names):
        if not name or any(ch.isspace() for ch in name):
            raise FormatError(
                f"cannot write {name!r} to .fsm: names may not contain white space", where
            )
    order = list(a.states)
    if initial is not None:
        order.remove(initial)
        order.insert(0, initial)
    out = [str(a.num_states), ""]
    for s in order:
        row = rows[s]
        out.append(f"{s}\t{1 if s in a.marked else 0}\t{len(row)}")
        for ev, t in row:
            e = kinds[ev]
            line = f"{ev}\t{t}\t{'c' if e.controllable else 'uc'}\t{'o' if e.observable else 'uo'}"
            p = probability.get((s, ev, t))
            out.append(line if p is None else f"{line}\t{p}")
        out.append("")
    return "\n".join(out) + "\n"


def write_fsm(automaton: Automaton | NondeterministicAutomaton, path: PathLike) -> None:
    """Write ``automaton`` as a UMDES ``.fsm`` file (atomically)."""
    atomic_write_text(path, fsm_text(automaton, path))
