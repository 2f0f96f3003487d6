"""Where native code's standard output goes: file descriptor 1, below Python.

C and C++ libraries (qpOASES's licence banner, PyBullet's GUI chatter) write to
descriptor 1 directly, past ``sys.stdout``; a command whose stdout must stay one JSON
object, or a solver built in a loop, redirects the descriptor itself. The two ways the
package does so live here: :func:`silenced_stdout` and :func:`stdout_to_stderr`.
"""

from __future__ import annotations

import contextlib
import ctypes
import io
import os
import sys
from collections.abc import Iterator

__all__ = ["silenced_stdout", "stdout_to_stderr"]


def _flush_c_stdout() -> None:
    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):  # pragma: no cover - no C runtime to flush
        pass


@contextlib.contextmanager
def silenced_stdout() -> Iterator[None]:
    """Silence file descriptor 1 meanwhile (and Python's ``sys.stdout``, through which
    CasADi routes its C++ output).

    C's stdio buffer is flushed before the descriptor is restored, else a buffered
    banner would reach the real stdout later.
    """
    sys.stdout.flush()
    _flush_c_stdout()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as null, contextlib.redirect_stdout(io.StringIO()):
            os.dup2(null.fileno(), 1)
            try:
                yield
            finally:
                _flush_c_stdout()
                os.dup2(saved, 1)
    finally:
        os.close(saved)


@contextlib.contextmanager
def stdout_to_stderr() -> Iterator[None]:
    """Send whatever native code writes to file descriptor 1 to stderr meanwhile."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        os.dup2(2, 1)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)
