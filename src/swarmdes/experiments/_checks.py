"""Small validators of the campaign parser (TOML tables to typed values, and back)."""

from __future__ import annotations

import difflib
import json
from collections.abc import Mapping, Sequence
from typing import Any

from ..des.errors import ModelError
from ..foundation.validation import is_finite_number, shown


def _check_keys(data: Mapping[str, Any], allowed: Sequence[str], source: str, prefix: str) -> None:
    for key in data:
        if key not in allowed:
            hint = difflib.get_close_matches(key, list(allowed), n=1)
            more = f" (did you mean {prefix}{hint[0]!r}?)" if hint else ""
            raise ModelError(
                f"{source}: unknown key '{prefix}{key}'{more} (known: "
                f"{', '.join(prefix + k for k in allowed)})"
            )


def _table(data: Mapping[str, Any], key: str, source: str) -> Mapping[str, Any]:
    value = data.get(key, {})
    if not isinstance(value, Mapping):
        raise ModelError(f"{source}: '{key}' must be a table ([{key}])")
    return value


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _int(v: Any, source: str, key: str, minimum: int | None = None) -> int:
    if not _is_int(v):
        raise ModelError(f"{source}: {key}={v!r} must be an integer")
    if minimum is not None and v < minimum:
        raise ModelError(f"{source}: {key}={v!r} must be >= {minimum}")
    return int(v)


def _number(v: Any, source: str, key: str) -> float:
    if not is_finite_number(v):  # 10**400 included (math.isfinite overflows on it)
        raise ModelError(f"{source}: {key}={shown(v)} must be a finite number")
    return float(v)


def _toml(v: Any) -> str:
    """A TOML value: strings as basic strings, lists inline, numbers as Python spells them."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v, allow_nan=False)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    if isinstance(v, (int, float)):
        return repr(v)
    raise ModelError(f"cannot write {v!r} to TOML")
