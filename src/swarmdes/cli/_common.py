"""What every command family of the command line shares: argument types, the checks of
output paths and mission arguments, the model loader, the JSON printer and the
one-line error text.

Nothing here imports library code at module level beyond the foundation's errors, so
building the parser stays cheap (no NumPy).
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, NoReturn, TypeAlias

from ..foundation.errors import ModelError, UsageError
from ..foundation.native_output import stdout_to_stderr
from ._lazy import LazyOptions

if TYPE_CHECKING:
    from ..des.automaton import Automaton
    from ..des.nondeterministic import NondeterministicAutomaton
    from ..mission.grid import MapSpec

    #: A model read from a file: deterministic where it is, else nondeterministic.
    Model: TypeAlias = Automaton | NondeterministicAutomaton

__all__ = [
    "CONTROLLERS",
    "Handler",
    "HelpFormatter",
    "Parser",
    "Subparsers",
    "PATH_DESTS",
    "check_output",
    "estimate_arg",
    "load_deterministic",
    "load_map_arg",
    "load_models",
    "load_single",
    "needs_determinism",
    "native_stdout_to_stderr",
    "one_line",
    "path_arg",
    "per_estimate",
    "print_json",
    "read_estimates",
    "seed_arg",
]


#: ``--controller``: :data:`swarmdes.sim.controllers.catalogue.CONTROLLERS`, imported when used.
CONTROLLERS = LazyOptions("swarmdes.sim.controllers.catalogue", "CONTROLLERS")

#: A command's handler: the parsed arguments in, the exit status out.
Handler = Callable[[argparse.Namespace], int]
#: What ``ArgumentParser.add_subparsers`` returns (argparse gives it no public name);
#: each command family's ``register`` takes it.
Subparsers: TypeAlias = "argparse._SubParsersAction[argparse.ArgumentParser]"


class HelpFormatter(argparse.HelpFormatter):
    """``--help`` with each option's default: ``(default: X)`` is appended to the help of
    an option that has a default worth showing (not ``None``, not a flag's ``False``)
    unless its help already says what the default is."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help
        if text is None or "default" in text or text == argparse.SUPPRESS:
            return text
        default = action.default
        if not action.option_strings or default is None or default is False:
            return text
        if default == argparse.SUPPRESS:
            return text
        return f"{text} (default: %(default)s)"


class Parser(argparse.ArgumentParser):
    """argparse with the command line's one-line errors (exit status 2, no usage dump)
    and :class:`HelpFormatter`; sub-command parsers are of this class too."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        command = self.prog.removeprefix("swarmdes").strip()
        where = f"{command}: " if command else ""
        self.exit(2, f"swarmdes: error: {where}{one_line(message)} (see '{self.prog} --help')\n")


def print_json(obj: object) -> None:
    """One strict JSON document on one line of stdout (a NaN is a ModelError, exit 2)."""
    from ..foundation.fileio import json_text

    print(json_text(obj, where="--json"))


def one_line(message: str) -> str:
    """``message`` with line breaks escaped: a value typed with a newline in it must
    not split the error over two lines."""
    return message.replace("\r", "\\r").replace("\n", "\\n")


#: Native output of a library sent to stderr meanwhile (PyBullet's GUI chatter under
#: --json): the foundation's one way of doing it.
native_stdout_to_stderr = stdout_to_stderr


# --- argument types ---------------------------------------------------------------


def seed_arg(text: str) -> int:
    """``--seed``: a non-negative integer (``random.Random(-n)`` repeats seed ``n``)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid int value: {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {value}")
    return value


def path_arg(text: str) -> str:
    """A file or directory argument: empty (e.g. an unset shell variable) is an error."""
    if not text.strip():
        raise argparse.ArgumentTypeError("empty path")
    return text


#: The ``dest`` of every option and argument that names a file or directory; the
#: parser gives them ``type=path_arg`` (see :func:`swarmdes.cli.build_parser`).
PATH_DESTS = frozenset(
    {
        "files",
        "file",
        "input",
        "output",
        "out",
        "estimates_file",
        "map",
        "dot",
        "supervisor_out",
        "spec",
        "plant",
        "nominal",
        "regroup",
        "supervisor",
        "store",
    }
)


# --- output files -----------------------------------------------------------------


def check_output(path: str, *, model: bool = False) -> None:
    """Reject an output file that cannot be written before any work is done: a missing
    directory, a directory in its place and (``model``) an unknown model extension."""
    from pathlib import Path

    if model:
        from ..des.formats import format_of

        format_of(path, writing=True)
    p = Path(path)
    parent = p.parent
    if not parent.exists():
        raise UsageError(f"{parent}: No such directory")
    if not parent.is_dir():
        raise UsageError(f"{parent}: Not a directory")
    if p.is_dir():
        raise UsageError(f"{path}: Is a directory")


def per_estimate(path: str, est: tuple[int, ...], count: int) -> str:
    """With several estimates, ``out.gen`` becomes ``out-1-2.gen`` per estimate."""
    if count == 1:
        return path
    from pathlib import Path

    p = Path(path)
    return str(p.with_name(f"{p.stem}-{'-'.join(map(str, est))}{p.suffix}"))


# --- model files --------------------------------------------------------------------


def load_models(path: str, component: str | None = None) -> list[tuple[str | None, Model]]:
    """The command line's one reading of a model file: ``[(kind, model)]``, each model
    an ``Automaton`` when it is deterministic and a ``NondeterministicAutomaton`` when
    it is not (:func:`swarmdes.des.formats.read_components_any`); with ``component``
    only the one of that name."""
    from ..des.formats import read_components_any

    comps = read_components_any(path)
    if not comps:
        raise UsageError(f"{path}: the module has no components")
    if component is None:
        return comps
    chosen = [(k, a) for k, a in comps if a.name == component]
    if not chosen:
        names = ", ".join(repr(a.name) for _, a in comps)
        raise UsageError(f"{path}: no component {component!r} (the file holds {names})")
    return chosen


def needs_determinism(path: str, model: Model, operation: str) -> Automaton:
    """``model`` (read from ``path``) as an ``Automaton`` for ``operation``, or the
    one-line refusal naming the operation, the file, why it is not deterministic (the
    first initial states or state and event where it fails) and the command that
    determinizes it."""
    import shlex

    from ..des.automaton import Automaton

    if isinstance(model, Automaton):
        return model
    why = model.nondeterminism()
    if why is None:
        return model.to_automaton(operation)
    suffix = os.path.splitext(path)[1].lower()
    out = f"OUT{suffix if suffix in ('.gen', '.fsm', '.json', '.wmod', '.cif') else '.gen'}"
    raise UsageError(
        f"{operation}: {path}: automaton {model.name} is nondeterministic ({why}) and "
        f"{operation} needs a deterministic one; determinize it first: "
        f"swarmdes convert --determinize {shlex.quote(path)} {out}"
    )


def load_deterministic(
    path: str, operation: str, component: str | None = None
) -> list[tuple[str | None, Automaton]]:
    """:func:`load_models` for an ``operation`` that needs determinism (synthesis,
    code generation, the closed loop): each nondeterministic model is refused by
    :func:`needs_determinism`."""
    return [(k, needs_determinism(path, m, operation)) for k, m in load_models(path, component)]


def load_single(path: str, operation: str) -> Automaton:
    """The one deterministic automaton of ``path`` for ``operation`` (several
    components are an error naming them, as :func:`swarmdes.des.formats.read_single`)."""
    from ..des.formats import read_single_any

    return needs_determinism(path, read_single_any(path), operation)


# --- mission arguments: --map, --estimate, --estimates-file -------------------------


def load_map_arg(path: str | None) -> MapSpec:
    """``--map FILE.toml``, or the paper's map when it is not given."""
    from ..mission.grid import MapSpec, load_map

    return MapSpec() if path is None else load_map(path)


def estimate_arg(text: str, spec: MapSpec, option: str = "--estimate") -> tuple[int, ...]:
    """``--estimate Z1,Z2,...`` (or ``option``) parsed and checked against the map."""
    from ..mission.grid import parse_zone_list

    zones = parse_zone_list(text, source=option)
    try:
        checked: tuple[int, ...] = spec.validate_estimate(zones)
    except ModelError as err:
        raise UsageError(f"{option} {text}: {err}") from None
    return checked


def read_estimates(args: argparse.Namespace, spec: MapSpec) -> list[tuple[int, ...]]:
    """The estimates of ``--estimate`` and ``--estimates-file``, each checked against
    ``spec``; an error names the option or the file and line it came from."""
    from ..foundation.fileio import read_text
    from ..mission.grid import parse_zone_list

    sourced: list[tuple[str, str]] = [(f"--estimate {t}", t) for t in args.estimate or []]
    if args.estimates_file:
        try:
            text = read_text(args.estimates_file, fallback_latin1=False)
        except OSError as err:
            raise UsageError(f"{args.estimates_file}: {err.strerror}") from None
        found = False
        for no, line in enumerate(text.split("\n"), 1):
            line = line.split("#", 1)[0].strip()
            if line:
                sourced.append((f"{args.estimates_file}:{no}", line))
                found = True
        if not found:
            raise UsageError(f"{args.estimates_file}: no estimate in the file")
    if not sourced:
        raise UsageError("give at least one --estimate or an --estimates-file")
    out: list[tuple[int, ...]] = []
    for source, text in sourced:
        zones = parse_zone_list(text, source=source)
        try:
            out.append(spec.validate_estimate(zones))
        except ModelError as err:
            raise UsageError(f"{source}: {err}") from None
    return out
