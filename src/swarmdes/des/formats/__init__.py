"""File formats of the DES core: libFAUDES ``.gen``, Waters ``.wmod``, UMDES ``.fsm``,
Eclipse ESCET CIF ``.cif``, swarmdes JSON, and DOT (write-only).

:func:`read_model` and :func:`write_model` pick the format by the file extension.
Every malformed input raises :class:`~swarmdes.des.FormatError` whose ``str`` is
``FILE:LINE: message``; every write is atomic. :func:`write_model` and
:func:`write_components` warn (one :class:`~swarmdes.des.errors.FormatWarning` per
file) about what the format cannot hold, as :func:`~swarmdes.des.formats.losses.losses`
lists it. See docs/formats.md for the mapping of each format and the JSON schema.

Pictures (SVG/PNG) are made by :func:`swarmdes.des.formats.draw.draw`, imported
lazily because PNG output needs matplotlib (the ``report`` extra).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

from ...foundation.lazy import lazy_namespace
from ..automaton import Automaton, State
from ..errors import FormatError
from ..nondeterministic import NondeterministicAutomaton, as_nondeterministic
from ._io import PathLike
from .losses import losses, module_losses, warn_losses

if TYPE_CHECKING:
    from .cif import cif_text, parse_cif, parse_cif_nd, read_cif, read_cif_nd, write_cif
    from .dot import dot_text, write_dot
    from .fsm import fsm_text, parse_fsm, read_fsm, read_fsm_nd, write_fsm
    from .gen import gen_text, parse_gen, parse_gen_nd, read_gen, read_gen_nd, write_gen
    from .jsonfmt import (
        FORMAT_TAG,
        from_json_dict,
        json_text,
        parse_json,
        read_json,
        read_json_nd,
        to_json_dict,
        write_json,
    )
    from .wmod import (
        COMPONENT_KINDS,
        parse_wmod,
        parse_wmod_nd,
        read_wmod,
        read_wmod_nd,
        wmod_text,
        write_wmod,
    )

__all__ = [
    "READ_EXTENSIONS",
    "WRITE_EXTENSIONS",
    "COMPONENT_KINDS",
    "FORMAT_TAG",
    "format_of",
    "read_model",
    "read_single",
    "write_model",
    "write_components",
    "losses",
    "read_components",
    "read_components_any",
    "read_single_any",
    "read_nondeterministic",
    "model_summary",
    "read_gen",
    "write_gen",
    "parse_gen",
    "gen_text",
    "read_gen_nd",
    "parse_gen_nd",
    "read_fsm_nd",
    "read_json_nd",
    "read_wmod",
    "write_wmod",
    "parse_wmod",
    "wmod_text",
    "read_wmod_nd",
    "parse_wmod_nd",
    "read_fsm",
    "write_fsm",
    "parse_fsm",
    "fsm_text",
    "read_json",
    "write_json",
    "parse_json",
    "json_text",
    "to_json_dict",
    "from_json_dict",
    "write_dot",
    "dot_text",
    "read_cif",
    "write_cif",
    "parse_cif",
    "cif_text",
    "read_cif_nd",
    "parse_cif_nd",
]

READ_EXTENSIONS = (".gen", ".wmod", ".fsm", ".json", ".cif")
WRITE_EXTENSIONS = (".gen", ".wmod", ".fsm", ".json", ".cif", ".dot")
#: The formats that hold several components, each with a kind (PLANT, SPEC, ...).
_MODULE_READERS = {".wmod": "read_wmod", ".cif": "read_cif"}
#: Those of them that hold nondeterministic components (read as NondeterministicAutomaton).
_MODULE_READERS_ND = {".wmod": "read_wmod_nd", ".cif": "read_cif_nd"}

# Each format's module is imported when a file of that format is first read or
# written, so that reading a .gen file does not load the XML or JSON readers.
_LAZY: dict[str, str] = {
    **dict.fromkeys(("dot_text", "write_dot"), ".dot"),
    **dict.fromkeys(("fsm_text", "parse_fsm", "read_fsm", "read_fsm_nd", "write_fsm"), ".fsm"),
    **dict.fromkeys(
        ("gen_text", "parse_gen", "parse_gen_nd", "read_gen", "read_gen_nd", "write_gen"), ".gen"
    ),
    **dict.fromkeys(
        (
            "FORMAT_TAG",
            "from_json_dict",
            "json_text",
            "parse_json",
            "read_json",
            "read_json_nd",
            "to_json_dict",
            "write_json",
        ),
        ".jsonfmt",
    ),
    **dict.fromkeys(
        (
            "COMPONENT_KINDS",
            "parse_wmod",
            "parse_wmod_nd",
            "read_wmod",
            "read_wmod_nd",
            "wmod_text",
            "write_wmod",
        ),
        ".wmod",
    ),
    **dict.fromkeys(
        (
            "CIF_KINDS",
            "parse_cif",
            "parse_cif_nd",
            "read_cif",
            "read_cif_nd",
            "cif_text",
            "write_cif",
        ),
        ".cif",
    ),
}
_READ = {".gen": "read_gen", ".fsm": "read_fsm", ".json": "read_json"}
_READ_ND = {".gen": "read_gen_nd", ".fsm": "read_fsm_nd", ".json": "read_json_nd"}
_WRITE = {".gen": "write_gen", ".fsm": "write_fsm", ".json": "write_json", ".dot": "write_dot"}


__getattr__, __dir__ = lazy_namespace(__name__, _LAZY, __all__)

_M = TypeVar("_M", bound=Automaton | NondeterministicAutomaton)


def _function(name: str) -> Callable[..., Any]:
    function: Callable[..., Any] = __getattr__(name)
    return function


def format_of(path: PathLike, writing: bool = False) -> str:
    """The extension (lower case, with dot) naming the format of ``path``.

    Raises :class:`FormatError` naming the file if the extension is not a known
    model format (for reading, ``.dot`` is not one: DOT is write-only).
    """
    ext = Path(path).suffix.lower()
    known = WRITE_EXTENSIONS if writing else READ_EXTENSIONS
    if ext in known:
        return ext
    if ext == ".dot" and not writing:
        raise FormatError("DOT is a write-only format; read .gen, .wmod, .fsm or .json", str(path))
    hint = " (pictures: use 'swarmdes draw')" if ext in (".svg", ".png") else ""
    raise FormatError(
        f"unknown model format {ext or '(no extension)'!r}; known: {', '.join(known)}{hint}",
        str(path),
    )


def read_components(path: PathLike) -> list[tuple[str | None, Automaton]]:
    """All automata in ``path`` as ``(kind, automaton)``.

    ``kind`` is the Waters component kind for ``.wmod`` (PLANT, SPEC, ...) and
    ``None`` for the single-automaton formats.
    """
    ext = format_of(path)
    if ext in _MODULE_READERS:
        return [(k, a) for k, a in _function(_MODULE_READERS[ext])(path)]
    return [(None, _function(_READ[ext])(path))]


def read_components_any(
    path: PathLike,
) -> list[tuple[str | None, Automaton | NondeterministicAutomaton]]:
    """All automata in ``path`` as ``(kind, model)``, each an :class:`Automaton` when
    it is deterministic and a :class:`NondeterministicAutomaton` when it is not.

    One reading: the nondeterministic reader of the format (``.gen``, ``.fsm``,
    ``.json``, ``.wmod``, ``.cif``), whose result is converted where it is
    deterministic, so a deterministic file gives what :func:`read_components` gives
    (the deterministic readers refuse exactly the files the conversion does not take:
    several or no initial states, several targets on one event).
    """
    ext = format_of(path)
    models: list[tuple[str | None, NondeterministicAutomaton]]
    if ext in _READ_ND:
        models = [(None, _function(_READ_ND[ext])(path))]
    elif ext in _MODULE_READERS_ND:
        models = list(_function(_MODULE_READERS_ND[ext])(path))
    else:  # defensive: every readable format has a nondeterministic reader
        return list(read_components(path))
    return [(k, m.to_automaton() if m.is_deterministic else m) for k, m in models]


def read_model(path: PathLike, component: str | None = None) -> Automaton:
    """Read one automaton, choosing the format by extension.

    For ``.wmod`` this is the component named ``component``, or the first one (use
    :func:`read_wmod` or :func:`read_components` for all of them).
    """
    ext = format_of(path)
    if ext not in _MODULE_READERS:
        automaton: Automaton = _function(_READ[ext])(path)
        if component is not None and component != automaton.name:
            raise FormatError(
                f"no component {component!r} (the file holds {automaton.name!r})", str(path)
            )
        return automaton
    components: list[tuple[str, Automaton]] = _function(_MODULE_READERS[ext])(path)
    if not components:
        raise FormatError("the module has no components", str(path))
    if component is None:
        return components[0][1]
    for _, automaton in components:
        if automaton.name == component:
            return automaton
    names = ", ".join(repr(a.name) for _, a in components)
    raise FormatError(f"no component {component!r} (components: {names})", str(path))


def read_single(path: PathLike) -> Automaton:
    """The one automaton of ``path``, where one is expected (a nominal supervisor, a
    plant to check against): a ``.wmod`` holding several components is a
    :class:`FormatError` naming them, where :func:`read_model` would take the first."""
    return _only(read_components(path), path)


def read_single_any(path: PathLike) -> Automaton | NondeterministicAutomaton:
    """:func:`read_single` through :func:`read_components_any`: the one model of
    ``path``, a :class:`NondeterministicAutomaton` if it is not deterministic."""
    return _only(read_components_any(path), path)


def _only(comps: Sequence[tuple[str | None, _M]], path: PathLike) -> _M:
    if len(comps) == 1:
        return comps[0][1]
    if not comps:
        raise FormatError("the module has no components", str(path))
    names = ", ".join(repr(a.name) for _, a in comps)
    raise FormatError(
        f"holds {len(comps)} components ({names}) where one automaton is expected; "
        "extract one with 'swarmdes convert FILE OUT.gen --component NAME'",
        str(path),
    )


def read_nondeterministic(path: PathLike) -> NondeterministicAutomaton:
    """Read ``path`` as a :class:`NondeterministicAutomaton`: several (or no) initial
    states and several targets per event are allowed (``.gen``, ``.fsm``, ``.json``,
    ``.wmod``, ``.cif``; ``.wmod`` takes no graph without an initial node). A module
    gives its first component, as :func:`read_model` does."""
    ext = format_of(path)
    if ext in _READ_ND:
        automaton: NondeterministicAutomaton = _function(_READ_ND[ext])(path)
        return automaton
    if ext in _MODULE_READERS_ND:
        components: list[tuple[str, NondeterministicAutomaton]] = _function(
            _MODULE_READERS_ND[ext]
        )(path)
        if not components:
            raise FormatError("the module has no components", str(path))
        return components[0][1]
    return as_nondeterministic(read_model(path))


def write_model(automaton: Automaton | NondeterministicAutomaton, path: PathLike) -> None:
    """Write ``automaton`` in the format named by the extension of ``path``.

    ``.wmod`` and ``.cif`` get one PLANT component (use :func:`write_wmod` or
    :func:`~swarmdes.des.formats.cif.write_cif` for several). Writes are atomic: on
    error the target is left untouched. A nondeterministic automaton is written to
    ``.gen``, ``.json``, ``.cif``, ``.dot`` (one arrow per initial state), ``.wmod``
    (at least one initial state while it has states) and ``.fsm`` (exactly one);
    where the format cannot hold it, a :class:`FormatError` names the format.

    What the format cannot hold of ``automaton`` (attributes, observability in
    ``.cif``, the name in ``.fsm``, ...: :func:`~swarmdes.des.formats.losses.losses`)
    is left out, and one :class:`~swarmdes.des.errors.FormatWarning` naming the file
    lists it once the file is written.
    """
    ext = format_of(path, writing=True)
    found = losses(automaton, ext, path)
    _write_one(automaton, path, ext)
    warn_losses(found, path)


def _write_one(automaton: Automaton | NondeterministicAutomaton, path: PathLike, ext: str) -> None:
    if ext == ".wmod":
        _function("write_wmod")(path, [("PLANT", automaton)])
    elif ext == ".cif":
        _function("write_cif")(path, [("PLANT", automaton)])
    else:
        _function(_WRITE[ext])(automaton, path)


def write_components(
    path: PathLike,
    components: Sequence[tuple[str, Automaton | NondeterministicAutomaton]],
    module_name: str | None = None,
) -> None:
    """Write ``components`` (``(kind, automaton)`` pairs) to ``path``: a ``.wmod``
    module (:func:`write_wmod`; ``module_name`` as there, used by ``.wmod`` only) or
    ``.cif`` text (:func:`~swarmdes.des.formats.cif.write_cif`) holding all of them;
    the formats of one automaton take exactly one component (:func:`write_model`,
    the kind unused), else a :class:`FormatError` names the format.

    As :func:`write_model`, one :class:`~swarmdes.des.errors.FormatWarning` lists
    what the format cannot hold (each item naming its component when there are
    several), once the file is written.
    """
    ext = format_of(path, writing=True)
    comps = list(components)
    if ext not in _MODULE_READERS:
        if len(comps) != 1:
            raise FormatError(
                f"{ext} holds one automaton, not {len(comps)}; write .wmod or .cif", str(path)
            )
        found = losses(comps[0][1], ext, path)
        _write_one(comps[0][1], path, ext)
    else:
        found = module_losses(comps, ext)
        if ext == ".wmod":
            _function("write_wmod")(path, comps, module_name)
        else:
            _function("write_cif")(path, comps)
    warn_losses(found, path)


def model_summary(automaton: Automaton | NondeterministicAutomaton) -> dict[str, Any]:
    """Sizes and event classes of ``automaton`` (what ``swarmdes info`` shows).

    ``initial`` is the initial state of a deterministic automaton (``None`` for a
    nondeterministic one), ``initials`` the list of initial states (in state order),
    ``nondeterministic`` why the model is not deterministic (the first reason, as
    :meth:`NondeterministicAutomaton.nondeterminism`) or ``None``. States that are
    not strings are given as JSON values (tuples as arrays)."""
    from .jsonfmt import encode_state

    def shown(state: State) -> Any:
        return state if isinstance(state, str) else encode_state(state)

    kinds = automaton.events_by_kind()
    why: str | None = None
    if isinstance(automaton, NondeterministicAutomaton):
        why = automaton.nondeterminism()
        initials = [s for s in automaton.states if s in automaton.initials]
        initial = None if why is not None else next(iter(initials), None)
    else:
        initial = automaton.initial
        initials = [] if initial is None else [initial]
    return {
        "name": automaton.name,
        "states": automaton.num_states,
        "transitions": automaton.num_transitions,
        "marked": len(automaton.marked),
        "initial": None if initial is None else shown(initial),
        "initials": [shown(s) for s in initials],
        "events": len(automaton.events),
        "controllable": kinds["controllable"],
        "uncontrollable": kinds["uncontrollable"],
        "unobservable": kinds["unobservable"],
        "nondeterministic": why,
    }
