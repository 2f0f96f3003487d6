"""The token layer of libFAUDES ``.gen`` files (private to :mod:`.gen`).

libFAUDES 2.34.5 ``cfl_token.cpp``: ``%`` comments, quoted strings with XML entities,
``+...+`` option strings, markup, and bare strings that count as integers when they
read as one. See :mod:`swarmdes.des.formats.gen` for the facts and their sources.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field

from ..errors import FormatError
from .limits import MAX_NUMBER_DIGITS

# --- tokens -----------------------------------------------------------------------


@dataclass
class _Tok:
    kind: str  # "begin", "end", "str", "opt", "eof"
    value: str
    line: int
    quoted: bool = False
    attrs: dict[str, str] = field(default_factory=dict)
    integer: int | None = None  # a bare string that libFAUDES reads as an integer
    hex: bool = False
    start: int = 0  # offsets of the token in the text (for attributes kept verbatim)
    end: int = 0

    def describe(self) -> str:
        if self.kind == "begin":
            return f"<{self.value}>"
        if self.kind == "end":
            return f"</{self.value}>"
        if self.kind == "opt":
            return f"+{self.value}+"
        if self.kind == "eof":
            return "end of file"
        return repr(self.value)


_ENTITIES = {"&amp;": "&", "&quot;": '"', "&apos;": "'", "&lt;": "<", "&gt;": ">"}
_ENTITY_RE = re.compile(r"&[^;\s]*;")
_SPACE_RE = re.compile(r"[\x00-\x20\x7f]+")
_BARE_RE = re.compile(r"[^\x00-\x20\x7f<>]+")
_DIGITS_RE = re.compile(r"[0-9]+")
# a decimal number short enough to convert; longer runs of digits are refused
_DEC_RE = re.compile(rf"[0-9]{{1,{MAX_NUMBER_DIGITS}}}")
_HEX_RE = re.compile(r"0x[0-9a-fA-F]*")
_NAME_RE = re.compile(r"[^\x00-\x20\x7f/>=]+")
_ATTR_RE = re.compile(r"""\s*([^\s=/>]+)\s*=\s*(?:"([^"]*)"|'([^']*)'|([^\s/>]+))""", re.DOTALL)


def _unescape(text: str) -> str:
    if "&" not in text:
        return text
    return _ENTITY_RE.sub(lambda m: _ENTITIES.get(m.group(0), m.group(0)), text)


class _NumberTooLong(Exception):
    """A number token of more digits than any model file may hold."""


def _integer(word: str) -> tuple[int | None, bool]:
    """libFAUDES's ``Token::InterpretNumber`` restricted to what makes an Integer.

    Raises :class:`_NumberTooLong` for more than ``MAX_NUMBER_DIGITS`` digits (the
    lexer turns it into a :class:`FormatError` with the line)."""
    if _DIGITS_RE.fullmatch(word):
        if len(word) > MAX_NUMBER_DIGITS:
            raise _NumberTooLong(word)
        return int(word), False
    if _HEX_RE.fullmatch(word):
        if len(word) > MAX_NUMBER_DIGITS + 2:
            raise _NumberTooLong(word)
        return int(word[2:] or "0", 16), True
    if word in ("true", "True"):
        return 1, False
    if word in ("false", "False"):
        return 0, False
    if word == "inf":
        return 2**63 - 1, False
    if word == "-inf":
        return -(2**63) + 1, False
    return None, False


class _Lexer:
    """Tokens of a libFAUDES file with their line numbers, one token of look-ahead."""

    def __init__(self, text: str, path: str | None) -> None:
        self.text = text
        self.path = path
        self.pos = 0
        self.line = 1
        self._peeked: list[_Tok] = []
        self._pending: list[_Tok] = []  # the end token of an empty element <Tag/>
        self.tok_start = 0
        self.last_end = 0  # where the last token taken by next() ends

    def error(self, message: str, line: int | None = None) -> FormatError:
        return FormatError(message, self.path, self.line if line is None else line)

    def integer(self, word: str, line: int) -> tuple[int | None, bool]:
        """:func:`_integer`, a too long number being a :class:`FormatError` at ``line``."""
        try:
            return _integer(word)
        except _NumberTooLong:
            raise self.error(
                f"number {word[:20]}... of {len(word)} digits is too large "
                f"(at most {MAX_NUMBER_DIGITS} digits)",
                line,
            ) from None

    def peek(self) -> _Tok:
        if not self._peeked:
            self._peeked.append(self._scan())
        return self._peeked[0]

    def next(self) -> _Tok:
        tok = self._peeked.pop(0) if self._peeked else self._scan()
        self.last_end = tok.end
        return tok

    def _advance(self, end: int) -> None:
        self.line += self.text.count("\n", self.pos, end)
        self.pos = end

    def _scan(self) -> _Tok:
        if self._pending:
            return self._pending.pop(0)
        while True:  # comments, declarations and processing instructions yield no token
            tok = self._scan_one()
            if tok is not None:
                tok.start, tok.end = self.tok_start, self.pos
                return tok

    def _scan_one(self) -> _Tok | None:
        text = self.text
        while True:
            m = _SPACE_RE.match(text, self.pos)
            if m:
                self._advance(m.end())
            if self.pos < len(text) and text[self.pos] == "%":
                end = text.find("\n", self.pos)
                self._advance(len(text) if end < 0 else end)
                continue
            break
        self.tok_start = self.pos
        if self.pos >= len(text):
            return _Tok("eof", "", self.line)
        line = self.line
        c = text[self.pos]
        if c in "\"'":
            end = self.pos + 1
            while end < len(text) and text[end] not in (c, "\n", "<", ">"):
                end += 1
            if end >= len(text) or text[end] != c:
                raise self.error("unterminated quoted string", line)
            value = _unescape(text[self.pos + 1 : end])
            self._advance(end + 1)
            return _Tok("str", value, line, quoted=True)
        if c == "+":
            end = self.pos + 1
            while end < len(text) and text[end] not in "+<>\n":
                end += 1
            if end >= len(text) or text[end] != "+":
                raise self.error("unterminated option string (event flags '+...+')", line)
            value = text[self.pos + 1 : end]
            self._advance(end + 1)
            return _Tok("opt", value, line)
        if c == "=":
            raise self.error("binary ('=...=') tokens are not supported", line)
        if c == ">":
            raise self.error("unexpected '>'", line)
        if c == "<":
            return self._markup(line)  # None for a comment, declaration or PI
        m = _BARE_RE.match(text, self.pos)
        assert m is not None
        word = _unescape(m.group(0))
        self._advance(m.end())
        integer, is_hex = self.integer(word, line)
        return _Tok("str", word, line, integer=integer, hex=is_hex)

    def _markup(self, line: int) -> _Tok | None:
        text = self.text
        start = self.pos
        if text.startswith("<!--", start):
            end = text.find("-->", start + 4)
            if end < 0:
                raise self.error("unterminated XML comment '<!--'", line)
            self._advance(end + 3)
            return None
        if text.startswith("<![CDATA[", start):
            end = text.find("]]>", start)
            if end < 0:
                raise self.error("unterminated CDATA section", line)
            value = text[start + 9 : end]
            self._advance(end + 3)
            return _Tok("str", value, line, quoted=True)
        if text.startswith("<?", start) or text.startswith("<!", start):
            end = text.find(">", start)
            if end < 0:
                raise self.error("unterminated markup '<'", line)
            self._advance(end + 1)
            return None
        closing = text.startswith("</", start)
        m = _NAME_RE.match(text, start + (2 if closing else 1))
        if m is None:
            raise self.error("malformed markup: '<' must start a tag", line)
        name = m.group(0)
        end = text.find(">", m.end())
        nxt = text.find("<", m.end())
        if end < 0 or (0 <= nxt < end):
            raise self.error(f"unterminated tag <{'/' if closing else ''}{name}", line)
        inner = text[m.end() : end]
        self._advance(end + 1)
        if closing:
            if inner.strip():
                raise self.error(f"malformed end tag </{name}>: unexpected {inner.strip()!r}", line)
            return _Tok("end", name, line)
        empty = inner.rstrip().endswith("/")
        if empty:
            inner = inner.rstrip()[:-1]
        attrs: dict[str, str] = {}
        pos = 0
        # linear in the tag's length: match at pos, never re-slice the rest
        while _SPACE_RE.match(inner, pos) is not None or pos < len(inner):
            sm = _SPACE_RE.match(inner, pos)
            if sm is not None:
                pos = sm.end()
            if pos >= len(inner):
                break
            am = _ATTR_RE.match(inner, pos)
            if am is None:
                raise self.error(f"malformed attributes in <{name}>", line)
            raw = next(g for g in am.groups()[1:] if g is not None)
            attrs[am.group(1)] = _unescape(raw)
            pos = am.end()
        tok = _Tok("begin", name, line, attrs=attrs)
        if empty:
            self._pending.append(_Tok("end", name, line, start=self.pos, end=self.pos))
        return tok


#: Flag tags of an event in libFAUDES's XML-like form (``<Controllable/>``, ...).
_FLAG_TAGS = ("Controllable", "Observable", "Forcible", "HighLevel", "LowLevel")


def read_event_flags(
    lx: _Lexer, controllable: bool, observable: bool, expect_end: Callable[[str], _Tok]
) -> tuple[bool, bool, str]:
    """The flags after an event name: ``(controllable, observable, extra letters)``.

    ``+CO+`` option letters (``C``/``c``, ``O``/``o``; later checks win as in
    libFAUDES, the other letters are returned to be kept), a hex integer (bit 0x01
    controllable, 0x02 observable) or flag tags; none: the given defaults.
    """
    tok = lx.peek()
    if tok.kind == "opt":
        lx.next()
        flags = tok.value
        extra = "".join(ch for ch in flags if ch not in "CcOo")
        if "C" in flags:
            controllable = True
        if "c" in flags:
            controllable = False
        if "O" in flags:
            observable = True
        if "o" in flags:
            observable = False
        return controllable, observable, extra
    if tok.kind == "str" and tok.hex and not tok.quoted:
        lx.next()
        assert tok.integer is not None
        return bool(tok.integer & 0x01), bool(tok.integer & 0x02), ""
    while tok.kind == "begin" and tok.value in (*_FLAG_TAGS, "Flags"):
        lx.next()
        number = lx.integer(tok.attrs.get("value", "true"), tok.line)[0]
        on = number != 0 if number is not None else True
        if tok.value == "Controllable":
            controllable = on
        elif tok.value == "Observable":
            observable = on
        elif tok.value == "Flags":
            while lx.peek().kind == "str":
                word = lx.next()
                if word.integer is not None:
                    controllable = bool(word.integer & 0x01)
                    observable = bool(word.integer & 0x02)
        expect_end(tok.value)
        tok = lx.peek()
    return controllable, observable, ""


def is_valid_symbol(name: str) -> bool:
    """libFAUDES's ``SymbolTable::ValidSymbol``: non-empty printable ASCII without
    white space, ``"`` or ``#``."""
    return bool(name) and all("\x21" <= ch <= "\x7e" and ch not in '"#' for ch in name)


def _symbol_problem(name: str) -> str:
    return (
        f"{name!r} is not a valid libFAUDES name (names are printable ASCII without "
        "spaces, '\"' or '#')"
    )
