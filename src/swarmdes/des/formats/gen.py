"""libFAUDES generator files (``.gen``): the token format of ``faudes.System``.

Facts used here are those of libFAUDES 2.34.5 (``cfl_token.cpp``,
``cfl_generator.cpp``, ``cfl_cgenerator.cpp``) and were checked against the
``faudes`` Python package (see tests/des/test_formats.py):

* Tokens: ``%`` starts a comment to the end of the line; ``"..."`` and ``'...'`` are
  quoted strings with the entities ``&amp; &quot; &apos; &lt; &gt;``; ``+...+`` is an
  option string (event flags); ``<Tag a="v">``, ``</Tag>``, ``<Tag/>`` are markup;
  anything else up to white space or ``<``/``>`` is a bare string, which counts as an
  integer when it reads as one (``12``, ``0x0b``, ``true``/``false``, ``inf``).
* ``<Generator name=".." ftype="System">`` holds ``<Alphabet>`` (``<A>``), ``<States>``
  (``<S>``), ``<TransRel>`` (``<T>``, required), ``<InitStates>`` (``<I>``) and
  ``<MarkedStates>`` (``<M>``). The older form puts the name as a string right after
  ``<Generator>``.
* Event flags: ``C``/``c`` set/clear controllable, ``O``/``o`` set/clear observable
  (later letters win in the order C, c, O, o, as libFAUDES checks them); ``F``/``f``
  and the abstraction flags are read and ignored. The default is uncontrollable and
  observable. Flags may also be a hex integer (bit 0x01 controllable, 0x02
  observable) or XML tags ``<Controllable/>``, ``<Observable value="false"/>``.
* States are named, or anonymous by index (an integer token); ``<Consecutive> a b
  </Consecutive>`` lists the anonymous states ``a..b``. A named state gets the next
  index in order of the ``<States>`` section, or an explicit one as ``name#idx``.
  libFAUDES writes large generators' ``<TransRel>`` by index. An anonymous state is
  read as the state named by its index, e.g. ``"3"``.
* The XML variant written by ``XWrite`` (``<StateSet>``, ``<TransitionRelation>``) is
  read too.

Our :class:`~swarmdes.des.Automaton` is deterministic with one initial state, so a
file with several initial states, none (while it has states) or two transitions on
one event from one state is rejected with a :class:`FormatError` naming the line.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

from ..automaton import Automaton, State
from ..errors import FormatError, FormatWarning, ModelError
from ..events import Event
from ..nondeterministic import NondeterministicAutomaton
from ._gentokens import (
    _DEC_RE,
    _Lexer,
    _symbol_problem,
    _Tok,
    is_valid_symbol,
    read_event_flags,
)
from ._genwrite import gen_text, write_gen
from ._genxml import read_xml_states, read_xml_transitions, xml_state_ref
from ._io import PathLike, read_text
from .limits import ReadLimits, default_limits

__all__ = [
    "GENERATOR_TAGS",
    "read_gen",
    "parse_gen",
    "read_gen_nd",
    "parse_gen_nd",
    "write_gen",
    "gen_text",
    "is_valid_symbol",
]


# --- reading ----------------------------------------------------------------------

_SECTION_ALIASES = {
    "Alphabet": "Alphabet",
    "A": "Alphabet",
    "States": "States",
    "S": "States",
    "TransRel": "TransRel",
    "T": "TransRel",
    "InitStates": "InitStates",
    "I": "InitStates",
    "MarkedStates": "MarkedStates",
    "M": "MarkedStates",
}
GENERATOR_TAGS = ("Generator", "cGenerator", "aGenerator", "vGenerator", "System")
"""Root sections read as a generator: libFAUDES reads each when given the label, and
its tutorials hold files of every one (``cGenerator::Write`` and friends)."""


class _GenReader:
    def __init__(
        self, text: str, path: str | None, default_name: str, limits: ReadLimits | None = None
    ) -> None:
        self.lx = _Lexer(text, path)
        self.limits = default_limits() if limits is None else limits
        self.nondeterministic = False  # read several initial states and targets
        self.path = path
        self.default_name = default_name
        self.events: dict[str, Event] = {}
        self.states: list[str] = []
        self.by_index: dict[int, str] = {}
        self.by_name: dict[str, int] = {}
        self.next_index = 1
        self.transitions: list[tuple[str, str, str]] = []
        self.delta: dict[tuple[str, str], tuple[str, int]] = {}
        self.trans_line: dict[tuple[str, str, str], int] = {}
        self.initial: list[tuple[str, int]] = []
        self.marked: list[str] = []
        self.attributes: dict[str, dict[object, str]] = {}
        self.extra_flags = ""  # event flags of the last +...+ beyond C/c/O/o

    def err(self, message: str, line: int | None = None) -> FormatError:
        return self.lx.error(message, line)

    # helpers over the lexer

    def expect_begin(self, *names: str) -> _Tok:
        tok = self.lx.next()
        if tok.kind != "begin" or tok.value not in names:
            raise self.err(f"expected <{names[0]}>, found {tok.describe()}", tok.line)
        return tok

    def expect_end(self, name: str) -> _Tok:
        tok = self.lx.next()
        if tok.kind != "end" or tok.value != name:
            raise self.err(f"expected </{name}>, found {tok.describe()}", tok.line)
        return tok

    def at_end(self, name: str) -> bool:
        tok = self.lx.peek()
        if tok.kind == "eof":
            raise self.err(f"file ends inside <{name}> (missing </{name}>)", tok.line)
        if tok.kind == "end" and tok.value != name:
            raise self.err(f"</{tok.value}> does not close <{name}>", tok.line)
        return tok.kind == "end"

    def skip_section(self) -> None:
        """Skip one ``<Tag> ... </Tag>`` including nested sections."""
        first = self.lx.next()
        assert first.kind == "begin"
        depth = [first.value]
        while depth:
            tok = self.lx.next()
            if tok.kind == "eof":
                raise self.err(f"file ends inside <{depth[-1]}>", tok.line)
            if tok.kind == "begin":
                depth.append(tok.value)
            elif tok.kind == "end":
                if tok.value != depth[-1]:
                    raise self.err(f"</{tok.value}> does not close <{depth[-1]}>", tok.line)
                depth.pop()

    def read_attributes(self) -> str | None:
        """The attribute after a state, event or transition, as its raw text.

        As libFAUDES's attribute readers skip them: option strings ``+...+``, hex
        integers ``0x..`` and whole sections, but not ``<Consecutive>``, which lists
        further states."""
        start: int | None = None
        while True:
            tok = self.lx.peek()
            if tok.kind == "begin" and tok.value != "Consecutive":
                start = tok.start if start is None else start
                self.skip_section()
            elif tok.kind == "opt" or (tok.kind == "str" and tok.hex and not tok.quoted):
                start = tok.start if start is None else start
                self.lx.next()
            else:
                break
        return None if start is None else self.lx.text[start : self.lx.last_end].strip()

    def keep(self, kind: str, key: object, raw: str | None) -> None:
        if raw:
            self.attributes.setdefault(kind, {})[key] = raw

    def warn(self, message: str, line: int) -> None:
        """A construct libFAUDES tolerates: read on, with a :class:`FormatWarning`."""
        warnings.warn(FormatWarning(message, self.path, line), stacklevel=4)

    # states

    def reserve_states(self, count: int, line: int) -> None:
        """Refuse before building if ``count`` more states pass the limit."""
        self.limits.check("states", len(self.states) + count, self.path, line)

    def add_state(self, name: str, index: int, line: int) -> None:
        if len(self.states) >= self.limits.states:
            self.reserve_states(1, line)
        if index in self.by_index:
            raise self.err(
                f"state {name!r} (index {index}) clashes with state "
                f"{self.by_index[index]!r} listed before",
                line,
            )
        if name in self.by_name:
            raise self.err(f"state {name!r} is listed twice", line)
        self.by_index[index] = name
        self.by_name[name] = index
        self.states.append(name)

    def state_ref(self, tok: _Tok, where: str, create: bool = False) -> str:
        """The state a token in <TransRel>/<InitStates>/<MarkedStates> refers to."""
        if tok.kind != "str":
            raise self.err(f"expected a state in <{where}>, found {tok.describe()}", tok.line)
        if tok.integer is not None and not tok.quoted:
            name = self.by_index.get(tok.integer)
            if name is None:
                if create:
                    name = str(tok.integer)
                    self.add_state(name, tok.integer, tok.line)
                    self.next_index = max(self.next_index, tok.integer + 1)
                    return name
                raise self.err(f"unknown state index {tok.value} in <{where}>", tok.line)
            return name
        if tok.value not in self.by_name:
            if create:
                if not is_valid_symbol(tok.value):
                    raise self.err(_symbol_problem(tok.value), tok.line)
                while self.next_index in self.by_index:
                    self.next_index += 1
                self.add_state(tok.value, self.next_index, tok.line)
                self.next_index += 1
                return tok.value
            raise self.err(f"unknown state {tok.value!r} in <{where}>", tok.line)
        return tok.value

    # sections

    def read(self) -> Any:
        lx = self.lx
        btag = self.expect_begin(*GENERATOR_TAGS)
        root = btag.value
        name = btag.attrs.get("name")
        first = lx.peek()
        if first.kind == "str":  # the pre-2.24e form: <Generator> "name" ...
            name = lx.next().value
        self.name = name if name is not None else self.default_name
        self.seen: set[str] = set()
        tok = lx.peek()
        if tok.kind == "begin" and _SECTION_ALIASES.get(tok.value) == "Alphabet":
            self.read_alphabet()
            tok = lx.peek()
        if tok.kind == "begin" and tok.value == "StateSet":
            read_xml_states(self)
            read_xml_transitions(self)
        else:
            if tok.kind == "begin" and _SECTION_ALIASES.get(tok.value) == "States":
                self.read_states()
                tok = lx.peek()
            if not (tok.kind == "begin" and _SECTION_ALIASES.get(tok.value) == "TransRel"):
                raise self.err(f"missing <TransRel> section (found {tok.describe()})", tok.line)
            self.read_transrel()
            for _ in range(2):
                tok = lx.peek()
                label = _SECTION_ALIASES.get(tok.value) if tok.kind == "begin" else None
                if label in ("InitStates", "MarkedStates"):
                    if label in self.seen:
                        raise self.err(f"<{tok.value}> appears twice", tok.line)
                    self.seen.add(label)
                    self.read_state_set(label)
        # global attributes (ignored), then the end of the generator
        while True:
            tok = lx.peek()
            if tok.kind == "begin":
                label = _SECTION_ALIASES.get(tok.value)
                if label is not None:
                    raise self.err(
                        f"<{tok.value}> is out of place (order: Alphabet, States, TransRel, "
                        "InitStates, MarkedStates)",
                        tok.line,
                    )
                self.skip_section()
                continue
            break
        end = lx.next()
        if end.kind == "eof":
            raise self.err(f"missing </{root}>", end.line)
        if end.kind != "end" or end.value != root:
            raise self.err(f"unexpected {end.describe()} in <{root}>", end.line)
        automaton = self.build_nd() if self.nondeterministic else self.build(end.line)
        trailing = lx.next()
        if trailing.kind != "eof":  # libFAUDES stops reading at the end of the root
            self.warn(f"content after </{root}> ignored ({trailing.describe()})", trailing.line)
        return automaton

    def read_event_flags(self, controllable: bool, observable: bool) -> tuple[bool, bool]:
        controllable, observable, self.extra_flags = read_event_flags(
            self.lx, controllable, observable, self.expect_end
        )
        return controllable, observable

    def add_event(self, name: str, controllable: bool, observable: bool, line: int) -> None:
        if not is_valid_symbol(name):
            raise self.err(_symbol_problem(name), line)
        if name in self.events:
            raise self.err(f"event {name!r} is listed twice in <Alphabet>", line)
        if len(self.events) >= self.limits.events:
            self.limits.check("events", len(self.events) + 1, self.path, line)
        self.events[name] = Event(name, controllable, observable)

    def event_attributes(self, name: str) -> None:
        raw = self.read_attributes()
        extra = f"+{self.extra_flags}+" if self.extra_flags else ""
        self.keep("event", name, " ".join(p for p in (extra, raw) if p))

    def read_alphabet(self) -> None:
        btag = self.lx.next()
        label = btag.value
        while not self.at_end(label):
            tok = self.lx.peek()
            self.extra_flags = ""
            if tok.kind == "str":
                self.lx.next()
                c, o = self.read_event_flags(False, True)
                self.add_event(tok.value, c, o, tok.line)
                while self.lx.peek().kind == "opt":  # libFAUDES ignores a second +..+
                    stray = self.lx.next()
                    self.warn(f"second event flags {stray.describe()} ignored", stray.line)
                self.event_attributes(tok.value)
            elif tok.kind == "begin" and tok.value == "Event":
                self.lx.next()
                if "name" not in tok.attrs:
                    raise self.err("<Event> without a name attribute", tok.line)
                c, o = self.read_event_flags(False, True)
                raw = self.read_attributes()
                self.expect_end("Event")
                self.add_event(tok.attrs["name"], c, o, tok.line)
                self.keep("event", tok.attrs["name"], raw)
            elif tok.kind == "opt":  # libFAUDES takes the option's text as the event name
                self.lx.next()
                self.warn(
                    f"event flags {tok.describe()} without an event: read as event "
                    f"{tok.value!r}, as libFAUDES reads it",
                    tok.line,
                )
                c, o = self.read_event_flags(False, True)
                self.add_event(tok.value, c, o, tok.line)
                self.event_attributes(tok.value)
            else:
                raise self.err(f"unexpected {tok.describe()} in <{label}>", tok.line)
        self.lx.next()

    def read_states(self) -> None:
        btag = self.lx.next()
        label = btag.value
        implicit = explicit = False
        while not self.at_end(label):
            tok = self.lx.next()
            if tok.kind == "str" and tok.integer is not None and not tok.quoted:
                if tok.integer <= 0:
                    raise self.err(f"state index {tok.value} must be positive", tok.line)
                if tok.integer in self.by_index:
                    hint = (
                        ""
                        if _DEC_RE.fullmatch(tok.value)
                        else (
                            "; libFAUDES reads a bare true/false/inf as an index, quote such names"
                        )
                    )
                    raise self.err(
                        f"state index {tok.value} is already state "
                        f"{self.by_index[tok.integer]!r}{hint}",
                        tok.line,
                    )
                if str(tok.integer) in self.by_name:
                    raise self.err(
                        f"anonymous state {tok.integer} clashes with the state "
                        f"named '{tok.integer}'",
                        tok.line,
                    )
                self.add_state(str(tok.integer), tok.integer, tok.line)
                self.next_index += 1
            elif tok.kind == "str":
                name, index = tok.value, self.next_index
                hash_at = name.find("#")
                if hash_at < 0:
                    implicit = True
                else:
                    explicit = True
                    if hash_at < len(name) - 1:
                        suffix = name[hash_at + 1 :]
                        if not _DEC_RE.fullmatch(suffix) or int(suffix) == 0:
                            raise self.err(f"bad explicit state index in {name!r}", tok.line)
                        index, name = int(suffix), name[:hash_at]
                if not is_valid_symbol(name):
                    raise self.err(_symbol_problem(name), tok.line)
                self.add_state(name, index, tok.line)
                self.next_index += 1
            elif tok.kind == "begin" and tok.value == "Consecutive":
                lo, hi = self.lx.next(), self.lx.next()
                if lo.integer is None or hi.integer is None or lo.quoted or hi.quoted:
                    raise self.err("invalid range of consecutive states", tok.line)
                if lo.integer <= 0 or hi.integer < lo.integer:
                    raise self.err(
                        f"invalid range of consecutive states {lo.value}..{hi.value}", tok.line
                    )
                self.reserve_states(hi.integer - lo.integer + 1, tok.line)
                for index in range(lo.integer, hi.integer + 1):
                    self.add_state(str(index), index, tok.line)
                    self.next_index += 1
                self.expect_end("Consecutive")
                continue
            else:
                raise self.err(f"unexpected {tok.describe()} in <{label}>", tok.line)
            self.keep("state", self.states[-1], self.read_attributes())
        self.lx.next()
        if implicit and explicit:
            raise self.err(f"<{label}> mixes names with and without '#index'", btag.line)

    def add_transition(self, src: str, ev: str, dst: str, line: int) -> None:
        if ev not in self.events:
            if self.create_events:
                self.add_event(ev, False, True, line)
            else:
                raise self.err(
                    f"unknown event {ev!r} in transition ({src}, {ev}, {dst}); "
                    "it is not in <Alphabet>",
                    line,
                )
        known = self.delta.get((src, ev))
        if known is not None:
            if known[0] == dst:
                raise self.err(
                    f"transition ({src}, {ev}, {dst}) is listed twice (first at line {known[1]})",
                    line,
                )
            if (src, ev, dst) in self.trans_line:
                raise self.err(
                    f"transition ({src}, {ev}, {dst}) is listed twice "
                    f"(first at line {self.trans_line[(src, ev, dst)]})",
                    line,
                )
            if not self.nondeterministic:
                raise self.err(
                    f"nondeterministic: state {src!r} has two transitions on {ev!r} "
                    f"(to {known[0]!r} at line {known[1]} and to {dst!r}); read it with "
                    "read_gen_nd (a NondeterministicAutomaton)",
                    line,
                )
        else:
            self.delta[(src, ev)] = (dst, line)
        if len(self.transitions) >= self.limits.transitions:
            self.limits.check("transitions", len(self.transitions) + 1, self.path, line)
        self.transitions.append((src, ev, dst))
        self.trans_line[(src, ev, dst)] = line

    def read_transrel(self) -> None:
        btag = self.lx.next()
        label = btag.value
        create_states = not self.states
        self.create_events = not self.events
        while not self.at_end(label):
            t1 = self.lx.next()
            src = self.state_ref(t1, label, create_states)
            t2 = self.lx.next()
            if t2.kind != "str":
                raise self.err(
                    f"expected an event after state {src!r} in <{label}>, found {t2.describe()}",
                    t2.line,
                )
            t3 = self.lx.next()
            if t3.kind != "str":
                raise self.err(
                    f"transition ({src}, {t2.value}, ...) lacks its target state "
                    f"(found {t3.describe()})",
                    t3.line,
                )
            dst = self.state_ref(t3, label, create_states)
            self.add_transition(src, t2.value, dst, t1.line)
            self.keep("transition", (src, t2.value, dst), self.read_attributes())
        self.lx.next()

    def read_state_set(self, label: str) -> None:
        btag = self.lx.next()
        tag = btag.value
        members: list[tuple[str, int]] = []
        while not self.at_end(tag):
            tok = self.lx.peek()
            if tok.kind == "str":
                self.lx.next()
                if "#" in tok.value and not (tok.integer is not None and not tok.quoted):
                    raise self.err(
                        f"{tok.value!r}: no '#index' suffix allowed in <{tag}>", tok.line
                    )
                members.append((self.state_ref(tok, tag), tok.line))
                self.read_attributes()  # attributes of set members are not kept
            elif tok.kind == "begin" and tok.value == "Consecutive":
                self.lx.next()
                if self.lx.peek().kind == "end":
                    lo_s, hi_s = tok.attrs.get("from", ""), tok.attrs.get("to", "")
                else:
                    lo_t, hi_t = self.lx.next(), self.lx.next()
                    lo_s, hi_s = lo_t.value, hi_t.value
                if (
                    not (_DEC_RE.fullmatch(lo_s) and _DEC_RE.fullmatch(hi_s))
                    or int(lo_s) == 0
                    or int(hi_s) < int(lo_s)
                ):
                    raise self.err("invalid range of consecutive states", tok.line)
                self.limits.check("states", int(hi_s) - int(lo_s) + 1, self.path, tok.line)
                for index in range(int(lo_s), int(hi_s) + 1):
                    name = self.by_index.get(index)
                    if name is None:
                        raise self.err(
                            f"consecutive range {lo_s}..{hi_s} names unknown state index {index}",
                            tok.line,
                        )
                    members.append((name, tok.line))
                self.expect_end("Consecutive")
            elif tok.kind == "begin" and tok.value == "State":
                self.lx.next()
                members.append((xml_state_ref(self, tok, tag), tok.line))
                self.read_attributes()
                self.expect_end("State")
            elif tok.kind == "begin":
                self.skip_section()
            else:
                raise self.err(f"unexpected {tok.describe()} in <{tag}>", tok.line)
        self.lx.next()
        seen: set[str] = set()
        for name, line in members:
            if name in seen:
                raise self.err(f"state {name!r} is listed twice in <{tag}>", line)
            seen.add(name)
        if label == "InitStates":
            self.initial = members
        else:
            self.marked = [m for m, _ in members]

    # result

    def build_nd(self) -> NondeterministicAutomaton:
        try:
            return NondeterministicAutomaton(
                self.name,
                tuple(self.states),
                tuple(self.events.values()),
                tuple(self.transitions),
                frozenset(n for n, _ in self.initial),
                frozenset(self.marked),
                self.attributes,
            )
        except ModelError as err:  # defensive: the checks above should catch all
            raise FormatError(str(err), self.path, None) from None

    def build(self, end_line: int) -> Automaton:
        if len(self.initial) > 1:
            names = ", ".join(repr(n) for n, _ in self.initial)
            raise self.err(
                f"{len(self.initial)} initial states ({names}); a swarmdes Automaton is "
                "deterministic with exactly one initial state (read_gen_nd reads it as a "
                "NondeterministicAutomaton)",
                self.initial[1][1],
            )
        if not self.initial and self.states:
            raise self.err("no initial state (<InitStates> is missing or empty)", end_line)
        initial: State | None = self.initial[0][0] if self.initial else None
        try:
            return Automaton(
                self.name,
                tuple(self.states),
                tuple(self.events.values()),
                tuple(self.transitions),
                initial,
                frozenset(self.marked),
                self.attributes,
            )
        except ModelError as err:  # defensive: the checks above should catch all
            raise FormatError(str(err), self.path, None) from None


def parse_gen(
    text: str,
    path: PathLike | None = None,
    default_name: str = "Generator",
    limits: ReadLimits | None = None,
) -> Automaton:
    """Parse the text of a libFAUDES ``.gen`` file (``path`` is used in messages).

    ``limits`` bounds what the text may expand to (default: :func:`default_limits`)."""
    where = None if path is None else str(path)
    automaton: Automaton = _GenReader(text, where, default_name, limits).read()
    return automaton


def parse_gen_nd(
    text: str,
    path: PathLike | None = None,
    default_name: str = "Generator",
    limits: ReadLimits | None = None,
) -> NondeterministicAutomaton:
    """:func:`parse_gen` for any generator libFAUDES reads, nondeterministic ones
    included: several (or no) initial states, several targets per event."""
    reader = _GenReader(text, None if path is None else str(path), default_name, limits)
    reader.nondeterministic = True
    automaton: NondeterministicAutomaton = reader.read()
    return automaton


def read_gen_nd(path: PathLike, limits: ReadLimits | None = None) -> NondeterministicAutomaton:
    """Read a ``.gen`` file as a :class:`NondeterministicAutomaton`."""
    return parse_gen_nd(read_text(path), path, Path(path).stem, limits)


def read_gen(path: PathLike, limits: ReadLimits | None = None) -> Automaton:
    """Read a libFAUDES ``.gen`` file. A file without a generator name is named after
    the file (libFAUDES would call it ``Generator``)."""
    return parse_gen(read_text(path), path, Path(path).stem, limits)
