"""The XML tree of a Waters module (``.wmod``): elements with their attributes and
line numbers, read with the standard library's expat parser (no external entities).

Shared by the module reader (:mod:`.wmod_read`) and the expression reader
(:mod:`.wmod_expr`); namespaces are dropped, so ``B:Comment`` is ``Comment``.
"""

from __future__ import annotations

import xml.parsers.expat
from dataclasses import dataclass, field

from ..errors import FormatError

__all__ = ["XmlNode", "parse_xml", "IGNORED_TAGS", "MAX_DEPTH"]

MAX_DEPTH = 200
"""Deepest element nesting read. The readers walk the tree (and compile expressions)
recursively; a Supremica module nests about ten levels plus its deepest expression,
so 200 leaves any real guard room while keeping every walk far from Python's
recursion limit (an expression 3,000 levels deep is refused naming its line instead
of ending in a ``RecursionError``)."""

IGNORED_TAGS = frozenset(
    {
        "Comment",
        "PointGeometry",
        "LabelGeometry",
        "InitialArrowGeometry",
        "SplineGeometry",
        "StartPointGeometry",
        "EndPointGeometry",
        "ColorGeometry",
        "BoxGeometry",
        "AttributeMap",
        "Attribute",
        "GraphGeometry",
    }
)
"""Layout, comments and attribute maps: no meaning for the automata."""


@dataclass
class XmlNode:
    """One element: local tag name, attributes (local names), line, children."""

    tag: str
    attrs: dict[str, str]
    line: int
    children: list[XmlNode] = field(default_factory=list)

    def parts(self) -> list[XmlNode]:
        """The children that carry meaning (not geometry or comments)."""
        return [c for c in self.children if c.tag not in IGNORED_TAGS]


def _local(name: str) -> str:
    return name.rsplit(":", 1)[-1]


def parse_xml(data: bytes | str, where: str | None) -> XmlNode:
    """The root element of ``data``; a :class:`FormatError` with the line on bad XML."""
    parser = xml.parsers.expat.ParserCreate()
    stack: list[XmlNode] = []
    root: list[XmlNode] = []

    def start(name: str, attrs: dict[str, str]) -> None:
        node = XmlNode(
            _local(name), {_local(k): v for k, v in attrs.items()}, parser.CurrentLineNumber
        )
        if len(stack) >= MAX_DEPTH:
            raise FormatError(
                f"elements nested more than {MAX_DEPTH} deep (<{node.tag}>)",
                where,
                parser.CurrentLineNumber,
            )
        if stack:
            stack[-1].children.append(node)
        else:
            root.append(node)
        stack.append(node)

    def end(name: str) -> None:
        stack.pop()

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    try:
        parser.Parse(data, True)
    except FormatError:
        raise
    except xml.parsers.expat.ExpatError as err:
        raise FormatError(
            f"XML syntax error: {xml.parsers.expat.ErrorString(err.code)}", where, err.lineno
        ) from None
    except (LookupError, ValueError) as err:  # unknown encoding declared
        raise FormatError(f"cannot decode XML: {err}", where, 1) from None
    return root[0]
