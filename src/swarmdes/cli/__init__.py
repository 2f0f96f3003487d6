"""The ``swarmdes`` command line: a thin layer, each command calls one library function
and prints what its result formats (``to_text()``, or ``to_dict()`` as JSON).

The commands live in one module per family: :mod:`.model_commands` (model files:
info, compose, convert, draw, supcon, codegen, export-mission), :mod:`.recovery_commands`
(recover, stack), :mod:`.simulation_commands` (simulate, eventsim),
:mod:`.experiment_commands` (reproduce, campaign, campaign-report) and
:mod:`.bench_command` (bench). Handlers import library code lazily, so
``swarmdes --help`` and ``swarmdes info FILE`` load no NumPy.

Every error of the package (:class:`swarmdes.foundation.errors.SwarmdesError`, e.g. a
:class:`ModelError` from the user's input or a :class:`UsageError`) and every
:class:`OSError` is printed as one line ``swarmdes: error: ...`` with exit status 2;
never a traceback.
"""

from __future__ import annotations

import os
import sys
import warnings
from collections.abc import Sequence
from typing import Any, TextIO

from .. import __version__
from ..foundation.errors import SwarmdesError, SwarmdesWarning, UsageError
from . import (
    bench_command,
    experiment_commands,
    flight_commands,
    model_commands,
    recovery_commands,
    simulation_commands,
)
from ._common import PATH_DESTS, Handler, Parser, one_line, path_arg

# The hybrid simulation's test checks the GUI's fd-1 redirection under its old name.
from ._common import native_stdout_to_stderr as _native_stdout_to_stderr  # noqa: F401
from ._lazy import OnlyCommand

__all__ = ["main", "build_parser", "UsageError", "BLAS_THREAD_VARIABLES"]

#: BLAS thread counts the command line sets to 1 unless the user set them: every matrix
#: of the package is small (at most a few hundred rows), so extra BLAS threads only spin
#: and their CPU time counts in the ``cpu_seconds`` a run reports (an OpenBLAS pool of
#: two threads made a PyBullet mission run 12 % dearer). Set before NumPy is imported.
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")

#: The command families, in the order ``swarmdes --help`` lists them.
_FAMILIES = (
    model_commands,
    recovery_commands,
    simulation_commands,
    experiment_commands,
    flight_commands,
    bench_command,
)


def build_parser(command: str | None = None) -> Parser:
    """The ``swarmdes`` parser with every sub-command; file arguments reject ``""``.

    With ``command``, only that sub-command gets its options (the others are listed
    with their help line): what :func:`main` builds, so that a command imports only
    what it needs (``""``: none, for ``swarmdes --help``)."""
    parser = Parser(
        prog="swarmdes",
        description="Supervisory control for drone swarms: DES core, recovery, simulation.",
    )
    parser.add_argument(
        "--version", action="version", version=f"swarmdes {__version__}", help="print the version"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    registry: Any = sub if command is None else OnlyCommand(sub, command)
    for family in _FAMILIES:
        family.register(registry)
    for command_parser in sub.choices.values():
        for action in command_parser._actions:
            if action.dest in PATH_DESTS and action.type is None and action.nargs != 0:
                action.type = path_arg
    return parser


def _show_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: TextIO | None = None,
    line: str | None = None,
) -> None:
    """A :class:`SwarmdesWarning` as one line ``swarmdes: warning: ...``; others as usual."""
    if issubclass(category, SwarmdesWarning):
        print(f"swarmdes: warning: {one_line(str(message))}", file=sys.stderr)
    else:
        sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line on ``argv`` (default ``sys.argv[1:]``); the exit status."""
    for var in BLAS_THREAD_VARIABLES:
        os.environ.setdefault(var, "1")
    args_list = list(sys.argv[1:] if argv is None else argv)
    first = args_list[0] if args_list else ""
    parser = build_parser("" if first.startswith("-") else first)
    warnings.showwarning = _show_warning
    args = parser.parse_args(args_list)
    func: Handler | None = getattr(args, "func", None)
    if func is None:
        parser.print_help()
        return 2
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("always", SwarmdesWarning)
            warnings.showwarning = _show_warning
            return func(args)
    except SwarmdesError as err:
        print(f"swarmdes: error: {one_line(str(err))}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # The reader (e.g. `| head`) went away: not an error of ours.
        sys.stderr.close()
        return 0
    except OSError as err:
        name = getattr(err, "filename", None)
        msg = f"{name}: {err.strerror}" if name else str(err)
        print(f"swarmdes: error: {one_line(msg)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("swarmdes: interrupted", file=sys.stderr)
        return 130
