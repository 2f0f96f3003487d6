"""Files: decoding input, structured (TOML/JSON) reading, atomic output.

Writes are atomic: the text goes to a temporary file in the target's directory and
is moved over the target with :func:`os.replace` only once it is complete, so a
failed or interrupted write never leaves a half-written or truncated file behind.
Reads turn every way a file can be unreadable (missing, not UTF-8, malformed, nested
too deeply) into one :class:`~swarmdes.foundation.errors.FormatError` that names the
file and, where known, the line.
"""

from __future__ import annotations

import json
import math
import os
import re
import tempfile
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

from .errors import FormatError, ModelError
from .strictjson import loads as _strict_json_loads

__all__ = [
    "PathLike",
    "read_text",
    "read_json",
    "read_toml",
    "parse_toml",
    "read_table",
    "atomic_write",
    "atomic_write_text",
    "atomic_write_bytes",
    "atomic_write_json",
    "json_text",
    "line_of",
]

PathLike = str | os.PathLike[str]


def line_of(text: str, index: int) -> int:
    """The 1-based line number of character ``index`` in ``text``."""
    return text.count("\n", 0, index) + 1


def read_text(path: PathLike, *, fallback_latin1: bool = True) -> str:
    """The file's text: UTF-8, else (if allowed) Latin-1, which accepts every byte.

    libFAUDES and UMDES are byte oriented and their files are often Latin-1; JSON is
    UTF-8 by definition (RFC 8259), so it is read without the fallback and a bad byte
    is a :class:`FormatError` naming its line.
    """
    data = Path(path).read_bytes()
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        if not fallback_latin1:
            line = data.count(b"\n", 0, err.start) + 1
            raise FormatError(
                f"invalid UTF-8 byte 0x{data[err.start]:02x}", str(path), line
            ) from None
        text = data.decode("latin-1")
    if text.startswith("\ufeff"):
        text = text[1:]
    # Universal newlines, so that line numbers and parsers see only "\n".
    return text.replace("\r\n", "\n").replace("\r", "\n")


def _new_file_mode(target: Path) -> int:
    try:
        return target.stat().st_mode & 0o7777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def atomic_write(path: PathLike, produce: Callable[[str], None]) -> None:
    """Create ``path`` atomically: ``produce(tmp)`` writes a temporary file in the
    same directory, which then replaces ``path``. On any error the temporary file is
    removed and ``path`` is left as it was."""
    target = Path(path)
    directory = target.parent if str(target.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=directory)
    except FileNotFoundError as err:
        raise FileNotFoundError(err.errno, "No such directory", str(directory)) from None
    except OSError as err:  # e.g. the directory is a file, or not writable
        raise type(err)(err.errno, err.strerror, str(directory)) from None
    os.close(fd)
    try:
        produce(tmp)
        os.chmod(tmp, _new_file_mode(target))
        os.replace(tmp, target)
    except BaseException as err:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(err, OSError) and err.filename == tmp:
            # Name the user's file, not our temporary one (e.g. "OUT: Is a directory").
            raise type(err)(err.errno, err.strerror, str(path)) from None
        raise


def atomic_write_text(path: PathLike, text: str) -> None:
    """Write ``text`` (UTF-8, ``\\n`` newlines) to ``path`` atomically."""

    def produce(tmp: str) -> None:
        with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
            _write_all(fh, text)

    atomic_write(path, produce)


def atomic_write_bytes(path: PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""

    def produce(tmp: str) -> None:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())

    atomic_write(path, produce)


def _write_all(fh: IO[str], text: str) -> None:
    fh.write(text)
    fh.flush()
    os.fsync(fh.fileno())


def _non_finite(obj: Any, where: str = "") -> str | None:
    """The path (``rows[1].t``) of the first NaN or infinity in ``obj``, or ``None``."""
    if isinstance(obj, float):
        return None if math.isfinite(obj) else (where or "the value")
    if isinstance(obj, dict):
        for k, v in obj.items():
            found = _non_finite(v, f"{where}.{k}" if where else str(k))
            if found is not None:
                return found
    elif isinstance(obj, list | tuple):
        for i, v in enumerate(obj):
            found = _non_finite(v, f"{where}[{i}]")
            if found is not None:
                return found
    return None


def json_text(
    obj: Any,
    *,
    indent: int | None = None,
    sort_keys: bool = False,
    separators: tuple[str, str] | None = None,
    where: str = "",
) -> str:
    """``obj`` as strict JSON text (RFC 8259 has no NaN or Infinity, which Python's
    ``json`` writes by default); a non-finite number raises :class:`ModelError` naming
    its place in ``obj``. Every JSON the package writes goes through this."""
    try:
        return json.dumps(
            obj, indent=indent, sort_keys=sort_keys, separators=separators, allow_nan=False
        )
    except ValueError:
        at = _non_finite(obj) or "a value"
        prefix = f"{where}: " if where else ""
        raise ModelError(
            f"{prefix}{at} is not a finite number (JSON has no NaN or Infinity)"
        ) from None


def atomic_write_json(path: PathLike, obj: Any, *, indent: int | None = 2) -> None:
    """Write ``obj`` as strict JSON (:func:`json_text`; UTF-8, trailing newline) to
    ``path`` atomically; nothing is written when it has a NaN or an infinity."""
    atomic_write_text(path, json_text(obj, indent=indent, where=str(path)) + "\n")


def _decode_utf8(path: PathLike, what: str) -> str:
    label = f"cannot read {what}" if what else "cannot read"
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as err:
        raise FormatError(f"{label}: {err.strerror}", str(path)) from None
    except UnicodeDecodeError as err:
        raise FormatError(
            f"{label}: invalid UTF-8 byte 0x{err.object[err.start]:02x}", str(path)
        ) from None
    return text


def read_json(path: PathLike, *, what: str = "") -> Any:
    """The JSON value in ``path``; every failure is a :class:`FormatError` naming the
    file (and the line of a syntax error). ``what`` names the kind of file in messages.
    Strict (:func:`swarmdes.foundation.strictjson.loads`): a key given twice, NaN or
    Infinity, or an integer of thousands of digits is refused naming the line."""
    text = _decode_utf8(path, what)
    return _strict_json_loads(text, str(path))


def read_toml(path: PathLike, *, what: str = "") -> dict[str, Any]:
    """The TOML table in ``path``; every failure is a :class:`FormatError` naming the
    file and the line of a syntax error."""
    return parse_toml(_decode_utf8(path, what), str(path))


def parse_toml(text: str, path: str | None = None) -> dict[str, Any]:
    """The TOML table in ``text`` (read from ``path``, for messages); every failure is
    a :class:`FormatError` naming the file and the line of a syntax error. The one
    TOML entry of the package: every TOML file is read through it."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        # Python 3.11's error has no lineno attribute (3.14 adds one): its message
        # ends "(at line N, column M)".
        msg = str(err)
        found = re.search(r" \(at line (\d+), column \d+\)$", msg)
        line = getattr(err, "lineno", None) or (int(found.group(1)) if found else None)
        if found:
            msg = msg[: found.start()]
        raise FormatError(f"malformed TOML: {msg}", path, line) from None
    except RecursionError:
        raise FormatError("malformed TOML: nested too deeply", path) from None
    except ValueError as err:  # e.g. an integer past CPython's 4,300-digit limit
        raise FormatError(f"malformed TOML: {str(err).split(';')[0]}", path) from None


def read_table(path: PathLike, *, what: str = "") -> dict[str, Any]:
    """A table of keys from ``.json`` (by suffix) or TOML (anything else)."""
    data = (
        read_json(path, what=what) if Path(path).suffix == ".json" else read_toml(path, what=what)
    )
    if not isinstance(data, dict):
        raise FormatError(f"a {what or 'spec'} file holds a table of keys", str(path))
    return data
