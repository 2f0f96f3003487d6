"""Writing libFAUDES ``.gen`` files (private to :mod:`.gen`, which re-exports it)."""

from __future__ import annotations

from ..automaton import Automaton
from ..errors import FormatError
from ..nondeterministic import NondeterministicAutomaton
from ._gentokens import _symbol_problem, is_valid_symbol
from ._io import PathLike, atomic_write_text, string_states

__all__ = ["gen_text", "write_gen"]

_NUMBER_WORDS = frozenset({"true", "True", "false", "False", "inf"})


def _token(name: str) -> str:
    """``name`` as a token libFAUDES reads back as that string.

    libFAUDES quotes names that do not start with a letter; we also quote the words
    it would read as numbers (``true``, ``inf`` ...) and names with markup
    characters, which its own writer leaves bare and so misreads.
    """
    if (
        name[:1].isascii()
        and name[:1].isalpha()
        and name not in _NUMBER_WORDS
        and not any(ch in name for ch in "<>&\"'")
    ):
        return name
    escaped = (
        name.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;")
    )
    return f'"{escaped}"'


def _attr(value: str) -> str:
    return (
        value.replace("&", "&amp;")
        .replace("<", "&lt;")
        .replace(">", "&gt;")
        .replace('"', "&quot;")
        .replace("\n", " ")
    )


def _comment_safe(text: str) -> str:
    return "".join(ch if ch.isprintable() and ch not in "<>" else "?" for ch in text)


def gen_text(automaton: Automaton | NondeterministicAutomaton, path: PathLike | None = None) -> str:
    """The libFAUDES ``.gen`` text of ``automaton`` (states relabelled if not strings).

    Raises :class:`FormatError` if a state or event name is not a valid libFAUDES
    symbol (see :func:`is_valid_symbol`).
    """
    a: Automaton | NondeterministicAutomaton
    if isinstance(automaton, NondeterministicAutomaton):
        a = automaton if all(isinstance(s, str) for s in automaton.states) else automaton.relabel()
        initials = [s for s in a.states if s in a.initials]
    else:
        a = string_states(automaton)
        initials = [] if a.initial is None else [a.initial]
    where = None if path is None else str(path)
    for e in a.events:
        if not is_valid_symbol(e.name):
            raise FormatError(f"cannot write event: {_symbol_problem(e.name)}", where)
    for s in a.states:
        assert isinstance(s, str)
        if not is_valid_symbol(s):
            raise FormatError(f"cannot write state: {_symbol_problem(s)}", where)
    out: list[str] = [f'<Generator name="{_attr(a.name)}" ftype="System">', ""]
    out += [
        "% ",
        f"%  Statistics for {_comment_safe(a.name)}",
        "% ",
        f"%  States:        {a.num_states}",
        f"%  Init/Marked:   {len(initials)}/{len(a.marked)}",
        f"%  Events:        {len(a.events)}",
        f"%  Transitions:   {a.num_transitions}",
        "%  Written by swarmdes",
        "% ",
        "",
        "<Alphabet>",
    ]
    ev_attr = a.attributes.get("event", {})
    st_attr = a.attributes.get("state", {})
    tr_attr = a.attributes.get("transition", {})
    for e in a.events:
        flags = ("C" if e.controllable else "") + ("" if e.observable else "o")
        raw = ev_attr.get(e.name, "")
        if raw.startswith("+"):  # extra flag letters kept from the file: one +...+
            extra, _, raw = raw[1:].partition("+")
            flags += extra
        # an attribute right after the name would be read as the flags (a hex integer
        # or a flag tag is one): an empty option string `++` keeps the default flags
        line = f"{_token(e.name)} +{flags}+" if flags or raw.strip() else _token(e.name)
        out.append(f"{line} {raw.strip()}".rstrip())
    out += ["</Alphabet>", "", "<States>"]
    out += [f"{_token(str(s))} {st_attr.get(s, '')}".rstrip() for s in a.states]
    out += ["</States>", "", "<TransRel>"]
    out += [
        f"{_token(str(s))} {_token(e)} {_token(str(t))} {tr_attr.get((s, e, t), '')}".rstrip()
        for s, e, t in a.transitions
    ]
    out += ["</TransRel>", "", "<InitStates>"]
    out += [_token(str(s)) for s in initials]
    out += ["</InitStates>", "", "<MarkedStates>"]
    out += [_token(str(s)) for s in a.states if s in a.marked]
    out += ["</MarkedStates>", "", "</Generator>", ""]
    return "\n".join(out)


def write_gen(automaton: Automaton | NondeterministicAutomaton, path: PathLike) -> None:
    """Write ``automaton`` as a libFAUDES ``.gen`` file (atomically)."""
    atomic_write_text(path, gen_text(automaton, path))
