"""Validation helpers shared by every spec and parameter class.

Each helper returns the value when it is acceptable and otherwise raises
:class:`~swarmdes.foundation.errors.ModelError` (or the subclass passed as ``error``)
with a one-line message that names the value: ``"{where}: {name}={value!r} must be ..."``.
Booleans are not numbers here (``True`` is not a drone count).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any, TypeVar

from .errors import ModelError

__all__ = [
    "check_int",
    "check_finite",
    "check_positive",
    "check_non_negative",
    "check_probability",
    "check_choice",
    "is_finite_number",
    "shown",
    "counted",
]

T = TypeVar("T")


def _prefix(where: str) -> str:
    return f"{where}: " if where else ""


def is_finite_number(value: Any) -> bool:
    """Whether ``value`` is an ``int`` or ``float`` (not a bool) that is a finite float:
    an integer of 400 digits is not (``math.isfinite`` raises ``OverflowError`` on it)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:  # an int past the float range
        return False


def shown(value: Any) -> str:
    """``repr(value)`` for a message, a huge integer abbreviated (its repr is thousands
    of digits, or past CPython's limit an error of its own)."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 64:
        return f"<an integer of about {int(value.bit_length() * 0.30103):,} digits>"
    return repr(value)


def counted(count: int, noun: str, plural: str | None = None) -> str:
    """``count`` and ``noun`` for a message: ``1 run``, ``0 runs``, ``2 runs`` (the
    plural, ``noun + "s"`` unless given, whenever the count is not 1)."""
    return f"{count} {noun if count == 1 else (plural or noun + 's')}"


def check_int(
    name: str,
    value: Any,
    *,
    minimum: int | None = None,
    where: str = "",
    error: type[ModelError] = ModelError,
) -> int:
    """``value`` as an ``int`` (not a bool), at least ``minimum`` when given."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise error(f"{_prefix(where)}{name}={value!r} must be an integer")
    if minimum is not None and value < minimum:
        raise error(f"{_prefix(where)}{name}={value!r} must be >= {minimum}")
    return value


def check_finite(
    name: str, value: Any, *, where: str = "", error: type[ModelError] = ModelError
) -> float:
    """``value`` as a finite ``float`` (ints accepted, bools and strings refused)."""
    if not is_finite_number(value):
        raise error(f"{_prefix(where)}{name}={shown(value)} must be a finite number")
    return float(value)


def check_positive(
    name: str, value: Any, *, where: str = "", error: type[ModelError] = ModelError
) -> float:
    """``value`` as a finite ``float`` greater than zero."""
    v = check_finite(name, value, where=where, error=error)
    if v <= 0:
        raise error(f"{_prefix(where)}{name}={value!r} must be a positive number")
    return v


def check_non_negative(
    name: str, value: Any, *, where: str = "", error: type[ModelError] = ModelError
) -> float:
    """``value`` as a finite ``float`` at least zero."""
    v = check_finite(name, value, where=where, error=error)
    if v < 0:
        raise error(f"{_prefix(where)}{name}={value!r} must be >= 0")
    return v


def check_probability(
    name: str, value: Any, *, where: str = "", error: type[ModelError] = ModelError
) -> float:
    """``value`` as a finite ``float`` in [0, 1]."""
    v = check_finite(name, value, where=where, error=error)
    if not 0.0 <= v <= 1.0:
        raise error(f"{_prefix(where)}{name}={value!r} must be in [0, 1]")
    return v


def check_choice(
    name: str,
    value: T,
    choices: Iterable[T],
    *,
    where: str = "",
    error: type[ModelError] = ModelError,
) -> T:
    """``value`` if it is one of ``choices``; the message lists the choices."""
    options = tuple(choices)
    if value not in options:
        listed = ", ".join(repr(c) for c in options)
        raise error(f"{_prefix(where)}{name}={value!r} must be one of {listed}")
    return value
