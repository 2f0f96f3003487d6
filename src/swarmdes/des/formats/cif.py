"""Eclipse ESCET CIF text (``.cif``), the plain-automaton subset.

The subset of the CIF 3 language (Eclipse ESCET, "CIF language reference manual":
automata, locations, edges, events) that is a plain automaton::

    controllable a;                 // events at the top level: shared by the automata
    uncontrollable u;
    plant automaton G:              // plant | requirement | supervisor automaton
      location s0:
        initial;
        marked;
        edge a goto s1;
      location s1:
        edge u goto s0;
        edge a;                     // an edge without goto stays in the location
    end
    requirement automaton H: ... end

Events are written at the top level so that the automata synchronize on them (an
event declared inside an automaton would be local to it); an automaton's alphabet
is the set of events on its edges plus those in its ``alphabet a, b;`` declaration,
which we write. CIF has no observability: it is lost (every event reads back
observable). Names must be CIF identifiers (``[A-Za-z_][A-Za-z0-9_]*``, not a
keyword): an automaton whose location names are not all identifiers is written
with its locations numbered ``q0, q1, ...`` in state order; an event or automaton
name that is not one is a :class:`FormatError` on writing. On reading, any other
construct (variables, guards ``when``, updates ``do``, invariants, groups, imports)
is refused with a :class:`FormatError` naming it and the line.

CIF automata may be nondeterministic, and :func:`read_cif_nd` reads them as
:class:`~swarmdes.des.NondeterministicAutomaton` s (writing takes either kind):

* Several ``initial;`` locations: "Initialization predicates" in the CIF language
  tutorial (eclipse.dev/escet/cif/language-tutorial/data/init-preds.html) calls
  them the *potential* initial locations, one of which is chosen at the start.
* Several edges of one location with the same event to different locations: the
  tutorial's "Non-determinism" lesson (language-tutorial/basics/non-determinism.html,
  "non-determinism for single event"); the ESCET event-based NFA to DFA conversion
  (cif/tools/eventbased/nfa-to-dfa.html) takes such automata as input.
* No ``initial;`` location at all: a location without ``initial`` "can never be the
  initial location" (init-preds.html), and the ESCET type checker accepts such an
  automaton with a semantic *warning* ("Automaton ... has no initial location.",
  as in the expected outputs of ESCET's own tool tests), so it is a legal, empty
  automaton: it reads as one with no initial state.

:func:`read_cif` returns deterministic :class:`~swarmdes.des.Automaton` s, as the
other formats' plain readers do, and refuses each of the three with a one-line
:class:`FormatError` naming the line and pointing to :func:`read_cif_nd`. An edge
listed twice (same location, event and target) is refused by both readers, and so is
an automaton name declared twice. As in CIF, an event may be declared after the
automata that use it. The file is held to the readers' limits (its states, edges and
events: :mod:`.limits`; ``limits=``).

Component kinds map to those of ``.wmod``: ``plant`` = PLANT, ``requirement`` = SPEC,
``supervisor`` = SUPERVISOR.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TypeAlias

from ..automaton import Automaton
from ..errors import FormatError, ModelError
from ..events import Event
from ..nondeterministic import NondeterministicAutomaton, as_nondeterministic
from ._io import PathLike, atomic_write_text, read_text, string_states
from .limits import ReadLimits, default_limits

__all__ = [
    "CIF_KINDS",
    "cif_text",
    "write_cif",
    "parse_cif",
    "read_cif",
    "parse_cif_nd",
    "read_cif_nd",
]

#: What the writer takes: a deterministic or a nondeterministic automaton.
Model: TypeAlias = Automaton | NondeterministicAutomaton

#: swarmdes component kind -> CIF automaton kind.
CIF_KINDS = {"PLANT": "plant", "SPEC": "requirement", "SUPERVISOR": "supervisor"}
_FROM_CIF = {v: k for k, v in CIF_KINDS.items()}
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_KEYWORDS = frozenset(
    [
        "alg",
        "alphabet",
        "automaton",
        "cont",
        "controllable",
        "disc",
        "do",
        "edge",
        "else",
        "elif",
        "end",
        "enum",
        "event",
        "false",
        "func",
        "goto",
        "group",
        "if",
        "import",
        "initial",
        "input",
        "invariant",
        "location",
        "marked",
        "monitor",
        "now",
        "plant",
        "requirement",
        "supervisor",
        "true",
        "type",
        "uncontrollable",
        "urgent",
        "when",
    ]
)
_TOKEN = re.compile(
    r"(?P<space>[ \t\r]+)|(?P<nl>\n)|(?P<comment>//[^\n]*|/\*.*?\*/)"
    r"|(?P<ident>\$?[A-Za-z_][A-Za-z0-9_]*)|(?P<punct>[:;,])|(?P<other>.)",
    re.DOTALL,
)


def _name(text: str, what: str, where: str | None) -> str:
    if not _IDENT.fullmatch(text) or text in _KEYWORDS:
        raise FormatError(f"cannot write {what} {text!r} to CIF: not a CIF identifier", where)
    return text


def _locations(model: Model) -> NondeterministicAutomaton:
    """``model`` with string states that are CIF identifiers: as they are when they
    all are, else numbered ``q0, q1, ...`` in state order."""
    if isinstance(model, Automaton):
        nd = as_nondeterministic(string_states(model))
    else:
        nd = model if all(isinstance(s, str) for s in model.states) else model.relabel()
    if all(_IDENT.fullmatch(str(q)) and q not in _KEYWORDS for q in nd.states):
        return nd
    num = {q: f"q{i}" for i, q in enumerate(nd.states)}
    return NondeterministicAutomaton(
        nd.name,
        tuple(num.values()),
        nd.events,
        tuple((num[s], e, num[t]) for s, e, t in nd.transitions),
        frozenset(num[s] for s in nd.initials),
        frozenset(num[s] for s in nd.marked),
    )


def cif_text(components: Sequence[tuple[str, Model]], path: PathLike | None = None) -> str:
    """The CIF text of ``components`` (``(kind, automaton)``, kind PLANT/SPEC/SUPERVISOR).

    An automaton may be nondeterministic: each of its initial states is an
    ``initial;`` location (none: no ``initial;`` at all), each target of a state and
    event an edge of its own."""
    where = None if path is None else str(path)
    events: dict[str, Event] = {}
    for _kind, a in components:
        for e in a.events:
            known = events.setdefault(e.name, e)
            if known.controllable != e.controllable:
                raise FormatError(f"event {e.name!r} is controllable in one component only", where)
    out = ["// written by swarmdes: the plain-automaton subset of CIF"]
    for e in events.values():
        kind = "controllable" if e.controllable else "uncontrollable"
        out.append(f"{kind} {_name(e.name, 'event', where)};")
    for kind, automaton in components:
        if kind not in CIF_KINDS:
            raise FormatError(f"CIF has no {kind} automata (PLANT, SPEC, SUPERVISOR)", where)
        a = _locations(automaton)
        out += ["", f"{CIF_KINDS[kind]} automaton {_name(a.name, 'automaton', where)}:"]
        if a.events:
            out.append(f"  alphabet {', '.join(a.event_names)};")
        for s in a.states:
            out.append(f"  location {_name(str(s), 'location', where)}:")
            if s in a.initials:
                out.append("    initial;")
            if s in a.marked:
                out.append("    marked;")
            for ev, targets in a.enabled(s).items():
                out += [f"    edge {ev}" + (";" if t == s else f" goto {t};") for t in targets]
        out.append("end")
    return "\n".join(out) + "\n"


def write_cif(path: PathLike, components: Sequence[tuple[str, Model]]) -> None:
    """Write ``components`` as CIF text (atomically); automata may be nondeterministic."""
    atomic_write_text(path, cif_text(components, path))


@dataclass
class _Parsed:
    """An automaton as read, before its events are resolved (they may be declared
    further down the file)."""

    name: str
    states: list[str] = field(default_factory=list)
    alphabet: list[tuple[str, int]] = field(default_factory=list)
    pending: list[tuple[str, str, str | None, int]] = field(default_factory=list)
    initial: dict[str, int] = field(default_factory=dict)  # location -> its 'initial;' line
    marked: set[str] = field(default_factory=set)
    end_line: int = 1


class _Reader:
    """Tokens of CIF text and the automata they declare. With ``nondeterministic``
    false, several initial locations, none, or two targets for one location and
    event are refused, naming the line and :func:`read_cif_nd`."""

    def __init__(
        self, text: str, where: str | None, nondeterministic: bool, limits: ReadLimits | None
    ) -> None:
        self.where = where
        self.nondeterministic = nondeterministic
        self.limits = default_limits() if limits is None else limits
        self.states = self.transitions = 0
        self.tokens: list[tuple[str, int]] = []
        line = 1
        for m in _TOKEN.finditer(text):
            kind = m.lastgroup
            value = m.group(0)
            if kind == "nl":
                line += 1
            elif kind == "comment":
                line += value.count("\n")
            elif kind in ("ident", "punct", "other"):
                self.tokens.append((value, line))
        self.pos = 0

    def peek(self) -> tuple[str, int]:
        return self.tokens[self.pos] if self.pos < len(self.tokens) else ("", self.last_line())

    def last_line(self) -> int:
        return self.tokens[-1][1] if self.tokens else 1

    def next(self) -> tuple[str, int]:
        tok = self.peek()
        self.pos += 1
        return tok

    def expect(self, value: str) -> int:
        tok, line = self.next()
        if tok != value:
            raise FormatError(
                f"expected {value!r}, found {tok or 'end of file'!r}", self.where, line
            )
        return line

    def ident(self, what: str) -> str:
        tok, line = self.next()
        if not _IDENT.fullmatch(tok.lstrip("$")) or tok in _KEYWORDS:
            raise FormatError(f"expected {what}, found {tok or 'end of file'!r}", self.where, line)
        return tok.lstrip("$")

    def names(self, what: str) -> list[str]:
        out = [self.ident(what)]
        while self.peek()[0] == ",":
            self.next()
            out.append(self.ident(what))
        self.expect(";")
        return out

    def unsupported(self, tok: str, line: int) -> FormatError:
        return FormatError(
            f"CIF construct {tok!r} is not in the plain-automaton subset "
            "(variables, guards, updates and the like are not read)",
            self.where,
            line,
        )

    def read(self) -> list[tuple[str, NondeterministicAutomaton]]:
        events: dict[str, Event] = {}
        parsed: list[tuple[str, _Parsed]] = []
        names: dict[str, int] = {}  # automaton name -> line of its declaration
        while self.peek()[0]:
            tok, line = self.next()
            if tok in ("controllable", "uncontrollable", "event"):
                for name in self.names("an event name"):
                    if name in events:
                        raise FormatError(f"event {name!r} is declared twice", self.where, line)
                    events[name] = Event(name, tok == "controllable")
                self.limits.check("events", len(events), self.where, line)
            elif tok in _FROM_CIF:
                self.expect("automaton")
                automaton = self.automaton()
                if automaton.name in names:
                    raise FormatError(
                        f"automaton {automaton.name!r} is declared twice (first at line "
                        f"{names[automaton.name]})",
                        self.where,
                        line,
                    )
                names[automaton.name] = line
                parsed.append((_FROM_CIF[tok], automaton))
            else:
                raise self.unsupported(tok, line)
        # CIF declarations may come in any order: an automaton may use an event
        # declared further down, so the edges are resolved once the file is read
        return [(kind, self.finish(p, events)) for kind, p in parsed]

    def automaton(self) -> _Parsed:
        name = self.ident("an automaton name")
        self.expect(":")
        p = _Parsed(name)
        current: str | None = None
        while True:
            tok, line = self.next()
            if tok == "end":
                break
            if tok == "alphabet":
                p.alphabet += [(ev, line) for ev in self.names("an event name")]
            elif tok == "location":
                current = self.ident("a location name") if self.peek()[0] not in (":", ";") else "l"
                if current in p.states:
                    raise FormatError(f"location {current!r} is listed twice", self.where, line)
                p.states.append(current)
                if self.next()[0] == ";":
                    continue
            elif current is None:
                raise self.unsupported(tok, line)
            elif tok in ("initial", "marked"):
                self.expect(";")
                if tok == "marked":
                    p.marked.add(current)
                else:  # 'initial;' twice in a location says it once
                    p.initial.setdefault(current, line)
            elif tok == "edge":
                labels = [self.ident("an event name")]
                while self.peek()[0] == ",":
                    self.next()
                    labels.append(self.ident("an event name"))
                target: str | None = None
                nxt, nline = self.next()
                if nxt == "goto":
                    target = self.ident("a location name")
                    nxt, nline = self.next()
                if nxt != ";":
                    raise self.unsupported(nxt, nline)
                p.pending += [(current, ev, target, line) for ev in labels]
            else:
                raise self.unsupported(tok or "end of file", line)
        p.end_line = line
        return p

    def finish(self, p: _Parsed, events: dict[str, Event]) -> NondeterministicAutomaton:
        """The automaton ``p`` read, its edges and alphabet resolved against ``events``
        (every event of the file)."""
        # the file's automata together, as the other readers count a file
        self.states += len(p.states)
        self.transitions += len(p.pending)
        self.limits.check("states", self.states, self.where, p.end_line)
        self.limits.check("transitions", self.transitions, self.where, p.end_line)
        trans = self.edges(p.name, p.states, events, p.pending)
        for ev, aline in p.alphabet:
            if ev not in events:
                raise FormatError(f"alphabet event {ev!r} is not declared", self.where, aline)
        if not self.nondeterministic:
            self.check_initial(p.name, p.states, p.initial, p.end_line)
        names = list(dict.fromkeys([ev for ev, _ in p.alphabet] + [ev for _, ev, _ in trans]))
        try:
            return NondeterministicAutomaton(
                p.name,
                tuple(p.states),
                tuple(events[e] for e in names),
                tuple(trans),
                frozenset(p.initial),
                frozenset(p.marked),
            )
        except ModelError as err:  # defensive: the checks above should catch all
            raise FormatError(str(err), self.where, None) from None

    def edges(
        self,
        name: str,
        states: list[str],
        events: dict[str, Event],
        pending: list[tuple[str, str, str | None, int]],
    ) -> list[tuple[str, str, str]]:
        """The transitions of the edges, once every location is known (an edge may go
        to a location declared further down)."""
        trans: list[tuple[str, str, str]] = []
        first: dict[tuple[str, str], tuple[str, int]] = {}  # (src, ev) -> first edge
        seen: dict[tuple[str, str, str], int] = {}
        for src, ev, target, line in pending:
            if ev not in events:
                raise FormatError(f"edge event {ev!r} is not declared", self.where, line)
            dst = src if target is None else target
            if dst not in states:
                raise FormatError(f"edge goes to unknown location {dst!r}", self.where, line)
            if (src, ev, dst) in seen:
                raise FormatError(
                    f"edge ({src}, {ev}, {dst}) is listed twice (first at line "
                    f"{seen[(src, ev, dst)]})",
                    self.where,
                    line,
                )
            known = first.setdefault((src, ev), (dst, line))
            if known[0] != dst and not self.nondeterministic:
                raise FormatError(
                    f"nondeterministic: location {src!r} of automaton {name} has two edges "
                    f"on {ev!r} (to {known[0]!r} at line {known[1]} and to {dst!r}); read it "
                    "with read_cif_nd (a NondeterministicAutomaton)",
                    self.where,
                    line,
                )
            seen[(src, ev, dst)] = line
            trans.append((src, ev, dst))
        return trans

    def check_initial(
        self, name: str, states: list[str], initial: dict[str, int], end_line: int
    ) -> None:
        if len(initial) > 1:
            listed = ", ".join(initial)
            raise FormatError(
                f"automaton {name}: {len(initial)} initial locations ({listed}); a swarmdes "
                "Automaton is deterministic with exactly one initial state (read_cif_nd "
                "reads it as a NondeterministicAutomaton)",
                self.where,
                list(initial.values())[1],
            )
        if states and not initial:
            raise FormatError(
                f"automaton {name}: no initial location (read_cif_nd reads it as a "
                "NondeterministicAutomaton with no initial state)",
                self.where,
                end_line,
            )


def parse_cif(
    text: str, path: PathLike | None = None, limits: ReadLimits | None = None
) -> list[tuple[str, Automaton]]:
    """The automata of CIF ``text`` as ``(kind, automaton)``; a nondeterministic one
    is a :class:`FormatError` naming the line (:func:`parse_cif_nd` reads it)."""
    where = None if path is None else str(path)
    reader = _Reader(text, where, nondeterministic=False, limits=limits)
    return [(kind, nd.to_automaton("read_cif")) for kind, nd in reader.read()]


def parse_cif_nd(
    text: str, path: PathLike | None = None, limits: ReadLimits | None = None
) -> list[tuple[str, NondeterministicAutomaton]]:
    """The automata of CIF ``text`` as ``(kind, automaton)``, nondeterministic ones
    included: several or no ``initial;`` locations, several edges of a location with
    one event to different locations."""
    where = None if path is None else str(path)
    return _Reader(text, where, nondeterministic=True, limits=limits).read()


def read_cif(path: PathLike, limits: ReadLimits | None = None) -> list[tuple[str, Automaton]]:
    """Read the automata of a ``.cif`` file (each deterministic)."""
    return parse_cif(read_text(path), Path(path), limits)


def read_cif_nd(
    path: PathLike, limits: ReadLimits | None = None
) -> list[tuple[str, NondeterministicAutomaton]]:
    """Read the automata of a ``.cif`` file as :class:`NondeterministicAutomaton` s."""
    return parse_cif_nd(read_text(path), Path(path), limits)
