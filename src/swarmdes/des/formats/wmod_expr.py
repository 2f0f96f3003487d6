"""Expressions of Waters modules (``.wmod``): guards, actions, ranges, constants.

Waters writes every expression as an XML tree, for instance ``x < 3 & !b`` as::

    <BinaryExpression Operator="&amp;">
      <BinaryExpression Operator="&lt;"><SimpleIdentifier Name="x"/><IntConstant Value="3"/>
      </BinaryExpression>
      <UnaryExpression Operator="!"><SimpleIdentifier Name="b"/></UnaryExpression>
    </BinaryExpression>

(the ``Text`` attribute repeats the expression for display; it is not read).
:func:`expr_from_xml` turns such a tree into an :data:`Expr`; :func:`compile_expr`
turns an :data:`Expr` into a Python function of a variable valuation, with every
name that is not a variable (constants, ``foreach`` indices, enumeration atoms)
resolved once, at compile time. No ``eval``: the evaluator is a closure per node.

Values are integers (booleans are ``0``/``1``, as Waters' ``0..1`` ranges), enumeration
atoms (strings) and, for ``a..b``, Python ``range`` objects. Operators (Waters'
operator table, as its files write them): ``+ - * / %`` (integer division and
remainder, rounding toward zero), ``== != < <= > >=``, ``& |`` (also ``&& ||``), unary
``-`` and ``!``, and ``..``. Primed variables (``x'``) and function calls are refused.
Integers are 64-bit: a result outside ``-2**63 .. 2**63-1`` is refused naming its line
(so constants that square each other stop at once instead of growing without end).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from .wmod_xml import XmlNode

__all__ = [
    "Value",
    "Const",
    "Ident",
    "Unary",
    "Binary",
    "EnumSet",
    "Expr",
    "ExprError",
    "VarSlot",
    "expr_from_xml",
    "identifier_name",
    "evaluate",
    "compile_expr",
    "ASSIGNMENTS",
]

Value = int | str | range

INT_MIN, INT_MAX = -(2**63), 2**63 - 1
"""The integers an expression may compute (64-bit, the widest any DES tool uses)."""


class ExprError(Exception):
    """A bad expression; the reader turns it into a FormatError with file and line."""

    def __init__(self, message: str, line: int) -> None:
        super().__init__(message)
        self.message = message
        self.line = line


@dataclass(frozen=True)
class Const:
    value: Value
    line: int


@dataclass(frozen=True)
class Ident:
    """``name`` or ``name[i][j]`` (Waters ``IndexedIdentifier``)."""

    name: str
    indices: tuple[Expr, ...]
    line: int


@dataclass(frozen=True)
class Unary:
    op: str
    arg: Expr
    line: int


@dataclass(frozen=True)
class Binary:
    op: str
    left: Expr
    right: Expr
    line: int


@dataclass(frozen=True)
class EnumSet:
    """``[red, green]``: an enumerated range (its atoms, in order)."""

    atoms: tuple[str, ...]
    line: int


Expr = Const | Ident | Unary | Binary | EnumSet

_BINARY = {
    "+",
    "-",
    "*",
    "/",
    "%",
    "==",
    "!=",
    "<",
    "<=",
    ">",
    ">=",
    "&",
    "&&",
    "|",
    "||",
    "..",
}
ASSIGNMENTS = ("=", "+=", "-=", "*=")
"""The action operators: ``x = e``, ``x += e``, ``x -= e``, ``x *= e``."""
_UNARY = {"-", "!"}


def expr_from_xml(node: XmlNode) -> Expr:
    """The expression written by the element ``node`` (raises :class:`ExprError`)."""
    tag, line = node.tag, node.line
    parts = node.parts()
    if tag == "IntConstant":
        text = node.attrs.get("Value", "").strip()
        digits = text[1:] if text.startswith("-") else text
        if not (digits.isascii() and digits.isdigit()) or len(digits) > 18:
            raise ExprError(f"<IntConstant> has a bad Value {text[:40]!r}", line)
        return Const(int(text), line)
    if tag == "BooleanConstant":
        text = node.attrs.get("Value", "")
        if text not in ("true", "false"):
            raise ExprError(f"<BooleanConstant> has a bad Value {text[:40]!r}", line)
        return Const(1 if text == "true" else 0, line)
    if tag in ("SimpleIdentifier", "IndexedIdentifier"):
        name = node.attrs.get("Name")
        if not name:
            raise ExprError(f"<{tag}> without a Name", line)
        indices = tuple(expr_from_xml(c) for c in parts)
        if tag == "IndexedIdentifier" and not indices:
            raise ExprError(f"<IndexedIdentifier Name={name!r}> without an index", line)
        if tag == "SimpleIdentifier" and indices:
            raise ExprError(f"<SimpleIdentifier Name={name!r}> has child elements", line)
        return Ident(name, indices, line)
    if tag == "UnaryExpression":
        op = node.attrs.get("Operator", "")
        if op == "'":
            raise ExprError(
                "primed variables (next-state values, x') are not supported; "
                "write the update as an action",
                line,
            )
        if op not in _UNARY or len(parts) != 1:
            raise ExprError(f"unary operator {op!r} is not supported", line)
        return Unary(op, expr_from_xml(parts[0]), line)
    if tag == "BinaryExpression":
        op = node.attrs.get("Operator", "")
        if (op not in _BINARY and op not in ASSIGNMENTS) or len(parts) != 2:
            raise ExprError(f"binary operator {op!r} is not supported", line)
        return Binary(op, expr_from_xml(parts[0]), expr_from_xml(parts[1]), line)
    if tag == "EnumSetExpression":
        atoms = []
        for c in parts:
            if c.tag != "SimpleIdentifier" or not c.attrs.get("Name"):
                raise ExprError(f"<{c.tag}> in an enumeration is not supported", c.line)
            atoms.append(c.attrs["Name"])
        if len(set(atoms)) != len(atoms) or not atoms:
            raise ExprError("an enumeration needs distinct atoms", line)
        return EnumSet(tuple(atoms), line)
    raise ExprError(f"<{tag}> is not supported in expressions", line)


class VarSlot:
    """What a name compiles to when it is a variable: its index in the valuation."""

    __slots__ = ("index", "name")

    def __init__(self, index: int, name: str) -> None:
        self.index = index
        self.name = name


Lookup = Callable[[str, int], "Value | VarSlot"]
"""Resolves a full name (``x``, ``x[2]``) at a line: a value, a variable, or raises."""


def _int(value: Value, what: str, line: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ExprError(f"{what} needs an integer, got {value!r}", line)
    return value


def _bounded(value: int, what: str, line: int) -> int:
    if not INT_MIN <= value <= INT_MAX:
        raise ExprError(f"integer overflow: {what} leaves the 64-bit range", line)
    return value


def identifier_name(ident: Ident, constants: Lookup) -> str:
    """The full name of ``ident``: ``name`` or ``name[v1][v2]`` with the indices
    evaluated over constants only."""
    if not ident.indices:
        return ident.name
    out = ident.name
    for index in ident.indices:
        v = compile_expr(index, constants)(())
        if isinstance(v, range):
            raise ExprError(f"index of {ident.name!r} is a range", ident.line)
        out += f"[{v}]"
    return out


def evaluate(expr: Expr, constants: Lookup) -> Value:
    """The value of a constant expression (no variables)."""
    return compile_expr(expr, constants)(())


def compile_expr(expr: Expr, lookup: Lookup) -> Callable[[Sequence[Value]], Value]:
    """A function of a valuation (indexed by :class:`VarSlot`) computing ``expr``."""
    if isinstance(expr, Const):
        value = expr.value
        return lambda vals: value
    if isinstance(expr, EnumSet):
        atoms = expr.atoms
        raise ExprError(f"enumeration {{{', '.join(atoms)}}} used as a value", expr.line)
    if isinstance(expr, Ident):
        full = identifier_name(expr, lookup)
        target = lookup(full, expr.line)
        if isinstance(target, VarSlot):
            index = target.index
            return lambda vals: vals[index]
        constant = target
        return lambda vals: constant
    if isinstance(expr, Unary):
        arg = compile_expr(expr.arg, lookup)
        line = expr.line
        if expr.op == "-":
            return lambda vals: _bounded(-_int(arg(vals), "unary -", line), "unary -", line)
        return lambda vals: 0 if _int(arg(vals), "!", line) else 1
    left = compile_expr(expr.left, lookup)
    right = compile_expr(expr.right, lookup)
    return _binary(expr.op, left, right, expr.line)


def _binary(
    op: str,
    left: Callable[[Sequence[Value]], Value],
    right: Callable[[Sequence[Value]], Value],
    line: int,
) -> Callable[[Sequence[Value]], Value]:
    if op in ASSIGNMENTS:
        raise ExprError(f"assignment {op!r} inside an expression", line)
    if op == "==":
        return lambda v: 1 if left(v) == right(v) else 0
    if op == "!=":
        return lambda v: 1 if left(v) != right(v) else 0
    if op in ("&", "&&"):
        return lambda v: 1 if _int(left(v), op, line) and _int(right(v), op, line) else 0
    if op in ("|", "||"):
        return lambda v: 1 if _int(left(v), op, line) or _int(right(v), op, line) else 0

    def ints(v: Sequence[Value]) -> tuple[int, int]:
        return _int(left(v), op, line), _int(right(v), op, line)

    if op == "..":

        def span(v: Sequence[Value]) -> Value:
            a, b = ints(v)
            return range(a, b + 1)

        return span
    table: Mapping[str, Callable[[int, int], int]] = {
        "+": lambda a, b: a + b,
        "-": lambda a, b: a - b,
        "*": lambda a, b: a * b,
        "<": lambda a, b: int(a < b),
        "<=": lambda a, b: int(a <= b),
        ">": lambda a, b: int(a > b),
        ">=": lambda a, b: int(a >= b),
    }
    if op in table:
        fn = table[op]
        return lambda v: _bounded(fn(*ints(v)), repr(op), line)

    def divide(v: Sequence[Value]) -> Value:
        a, b = ints(v)
        if b == 0:
            raise ExprError(f"division by zero ({a} {op} 0)", line)
        q = abs(a) // abs(b) * (1 if (a >= 0) == (b >= 0) else -1)  # toward zero, as Java
        return _bounded(q, repr(op), line) if op == "/" else a - q * b

    return divide
