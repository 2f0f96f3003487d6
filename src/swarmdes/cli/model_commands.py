"""Commands on DES model files: ``info``, ``compose``, ``convert``, ``draw``, ``supcon``,
``codegen`` and ``export-mission`` (the library side: :mod:`swarmdes.des.formats`,
:mod:`swarmdes.des.synthesis`, :mod:`swarmdes.des.codegen`, :mod:`swarmdes.mission.export`).

Files are read by :func:`._common.load_models`: a nondeterministic automaton (several
initial states, several targets on one event) is read as a
:class:`~swarmdes.des.NondeterministicAutomaton`. ``info``, ``compose`` (by
:func:`~swarmdes.des.nd_product`), ``convert`` (``--determinize``: the subset
construction) and ``draw`` take one; ``supcon`` and ``codegen`` (and ``stack``, in
:mod:`.recovery_commands`) refuse it in one line (:func:`._common.needs_determinism`).
"""

from __future__ import annotations

import argparse
import json
from typing import TYPE_CHECKING, Any, TypedDict

from ..foundation.errors import UsageError
from ._common import (
    Subparsers,
    check_output,
    estimate_arg,
    load_deterministic,
    load_map_arg,
    load_models,
    needs_determinism,
    print_json,
)
from ._lazy import LazyOptions, lazy_text

LAYOUTS = LazyOptions("swarmdes.des.codegen", "LAYOUTS")
DRAW_ENGINES = LazyOptions("swarmdes.des.formats.draw", "DRAW_ENGINES")
METHODS = LazyOptions("swarmdes.des.synthesis", "METHODS")
EXPORT_FORMATS = LazyOptions("swarmdes.mission.export", "EXPORT_FORMATS")
PAPER_SUPERVISORS = LazyOptions("swarmdes.mission.export", "PAPER_SUPERVISORS")

if TYPE_CHECKING:
    from ..des.automaton import Automaton
    from ._common import Model

__all__ = ["register"]


def _note_properties(given: list[tuple[str | None, Model]], command: str) -> None:
    """One stderr line naming the PROPERTY components ``command`` leaves out: in Waters
    they are properties to verify, not part of the system (docs/formats.md)."""
    import sys

    # the same module given as plant and spec lists its properties once
    names = list(dict.fromkeys(a.name for kind, a in given if kind == "PROPERTY"))
    if names:
        print(
            f"swarmdes: note: {command}: PROPERTY components left out: {', '.join(names)}",
            file=sys.stderr,
        )


# --- info -------------------------------------------------------------------------


#: How many initial states of a nondeterministic automaton ``info`` names (JSON: all).
_LISTED_INITIALS = 5


def _info_text(row: dict[str, Any]) -> str:
    """One ``swarmdes info`` block: a row of :func:`swarmdes.des.formats.model_summary`
    with the file and component kind it came from; a nondeterministic automaton's
    block counts its initial states and ends with why it is not deterministic."""

    def shown(state: Any) -> str:
        return state if isinstance(state, str) else json.dumps(state, allow_nan=False)

    kind = f" [{row['kind']}]" if row["kind"] else ""
    if row["nondeterministic"] is None:
        initial = f"initial {shown(row['initial'])}"
    else:
        initials = row["initials"]
        listed = ", ".join(shown(s) for s in initials[:_LISTED_INITIALS])
        more = ", ..." if len(initials) > _LISTED_INITIALS else ""
        initial = f"{len(initials)} initial: {listed}{more}" if initials else "no initial state"
    lines = [
        f"{row['file']}{kind}: {row['name']}",
        f"  states:          {row['states']} ({row['marked']} marked, {initial})",
        f"  transitions:     {row['transitions']}",
        f"  events:          {row['events']}",
    ]
    for cls in ("controllable", "uncontrollable", "unobservable"):
        names = row[cls]
        listing = f"  {' '.join(names)}" if names else ""
        lines.append(f"  {cls + ':':<16} {len(names)}{listing}")
    if row["nondeterministic"] is not None:
        lines.append(f"  nondeterministic: {row['nondeterministic']}")
    return "\n".join(lines)


def _cmd_info(args: argparse.Namespace) -> int:
    from ..des.formats import model_summary

    rows = []
    for path in args.files:
        for kind, automaton in load_models(path):
            rows.append({"file": path, "kind": kind, **model_summary(automaton)})
    if args.json:
        print_json(rows)
        return 0
    for row in rows:
        print(_info_text(row))
    return 0


def _register_info(sub: Subparsers) -> None:
    p = sub.add_parser("info", help="sizes and event classes of the automata in model files")
    p.add_argument(
        "files",
        nargs="+",
        metavar="FILE",
        help=".gen, .wmod, .fsm, .json or .cif (nondeterministic automata too)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON array")
    p.set_defaults(func=_cmd_info)


# --- compose, convert, draw ---------------------------------------------------------


def _nd_note(model: Model) -> str:
    """``", nondeterministic: WHY"`` for a nondeterministic model, else ``""``."""
    from ..des.nondeterministic import NondeterministicAutomaton

    if isinstance(model, NondeterministicAutomaton):
        why = model.nondeterminism()
        if why is not None:
            return f", nondeterministic: {why}"
    return ""


def _cmd_compose(args: argparse.Namespace) -> int:
    import dataclasses

    from ..des.automaton import Automaton
    from ..des.compose import product
    from ..des.formats import write_model
    from ..des.nondeterministic import as_nondeterministic, nd_product

    check_output(args.output, model=True)  # reject a bad output name before the work
    given = [item for path in args.files for item in load_models(path)]
    models = [a for k, a in given if k != "PROPERTY"]
    _note_properties(given, "compose")
    if not models:
        raise UsageError("compose: the files hold no plant or specification component")
    result: Model
    deterministic = [a for a in models if isinstance(a, Automaton)]
    if len(deterministic) == len(models):
        result = product(*deterministic, name=args.name, **_bounds()).relabel()
    else:
        # the product of nondeterministic automata is defined without determinizing
        # (Cassandras & Lafortune 2008, Sec. 2.3.2); written as one, each part bounded
        nd = as_nondeterministic(models[0])
        for other in models[1:]:
            nd = nd_product(nd, other, **_bounds())
        name = args.name or "||".join(a.name for a in models)
        result = dataclasses.replace(nd, name=name).relabel()
    write_model(result, args.output)
    print(
        f"{args.output}: {result.name}: {result.num_states} states, "
        f"{result.num_transitions} transitions, {len(result.marked)} marked{_nd_note(result)}"
    )
    return 0


def _register_compose(sub: Subparsers) -> None:
    p = sub.add_parser("compose", help="synchronous product of all automata of all files")
    p.add_argument(
        "files",
        nargs="+",
        metavar="FILE",
        help="model files; every automaton in them is a factor, except the PROPERTY "
        "components of a .wmod or .cif module (left out, with a note on stderr)",
    )
    p.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="OUT",
        help="output model file (.gen, .wmod, .fsm, .json, .cif, .dot); with a "
        "nondeterministic factor the product is nondeterministic (.fsm: one initial state)",
    )
    p.add_argument("--name", help="name of the product (default A||B||...)")
    p.set_defaults(func=_cmd_compose)


class _Bounds(TypedDict):
    max_states: int
    max_transitions: int


def _bounds() -> _Bounds:
    """The model-file limits (SWARMDES_MAX_STATES, ..._TRANSITIONS) as a construction's
    ``max_states``/``max_transitions`` (n^k product states, 2^n subsets: docs/limits.md)."""
    from ..des.formats.limits import default_limits

    limits = default_limits()
    return _Bounds(max_states=limits.states, max_transitions=limits.transitions)


def _determinized(model: Model) -> Automaton:
    """``model`` itself if deterministic, else its subset construction with the same
    name and string states (``{q1,q2}``), held to the model-file limits (the subset
    construction of ``n`` states can have ``2^n``: docs/limits.md)."""
    from ..des.automaton import Automaton
    from ..des.nondeterministic import determinize

    if isinstance(model, Automaton):
        return model
    return determinize(model, name=model.name, **_bounds()).relabel()


def _cmd_convert(args: argparse.Namespace) -> int:
    from ..des.formats import format_of, write_components, write_model

    check_output(args.output, model=True)
    out_fmt = format_of(args.output, writing=True)
    comps: list[tuple[str | None, Model]] = list(load_models(args.input, args.component))
    if args.determinize:
        comps = [(k, _determinized(a)) for k, a in comps]
    if out_fmt == ".wmod":  # every component, nondeterministic ones too
        write_components(args.output, [(k or "PLANT", a) for k, a in comps])
    elif len(comps) != 1:
        names = ", ".join(a.name for _, a in comps)
        raise UsageError(
            f"{args.input} holds {len(comps)} components ({names}); "
            f"{out_fmt} holds one: pick it with --component NAME, or combine "
            "them with 'swarmdes compose'"
        )
    else:
        write_model(comps[0][1], args.output)
    print(
        f"{args.output}: "
        + ", ".join(
            f"{a.name} ({a.num_states} states, {a.num_transitions} transitions{_nd_note(a)})"
            for _, a in comps
        )
    )
    return 0


def _register_convert(sub: Subparsers) -> None:
    p = sub.add_parser("convert", help="convert a model file (formats by extension)")
    p.add_argument("input", metavar="IN", help=".gen, .wmod, .fsm, .json or .cif")
    p.add_argument(
        "output",
        metavar="OUT",
        help=".gen, .wmod, .fsm, .json, .cif or .dot (a nondeterministic automaton "
        "stays one; .fsm holds one initial state, .wmod at least one)",
    )
    p.add_argument(
        "--component", metavar="NAME", help="the component of a .wmod or .cif module to take"
    )
    p.add_argument(
        "--determinize",
        action="store_true",
        help="write each nondeterministic automaton as its subset construction (the "
        "same languages; states named {q1,q2,...}); deterministic ones are kept",
    )
    p.set_defaults(func=_cmd_convert)


def _cmd_draw(args: argparse.Namespace) -> int:
    from ..des.formats.draw import DrawError, MissingExtraError, draw

    check_output(args.output)
    comps = load_models(args.file, args.component)
    if len(comps) != 1:
        names = ", ".join(a.name for _, a in comps)
        raise UsageError(
            f"{args.file} holds {len(comps)} components ({names}); pick one with --component NAME"
        )
    try:
        engine = draw(comps[0][1], args.output, engine=args.engine)
    except (DrawError, MissingExtraError) as err:
        raise UsageError(f"{args.output}: {err}") from None
    print(f"{args.output}: drawn with {'Graphviz dot' if engine == 'dot' else 'swarmdes'}")
    return 0


def _register_draw(sub: Subparsers) -> None:
    p = sub.add_parser("draw", help="draw an automaton as SVG or PNG")
    p.add_argument(
        "file",
        metavar="FILE",
        help=".gen, .wmod, .fsm, .json or .cif (nondeterministic: one arrow per initial state)",
    )
    p.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="OUT.svg|OUT.png",
        help="the drawing (format by extension)",
    )
    p.add_argument(
        "--engine",
        choices=DRAW_ENGINES,
        default="auto",
        help="Graphviz dot, the built-in layout, or dot if installed (default)",
    )
    p.add_argument(
        "--component", metavar="NAME", help="the component of a .wmod or .cif module to draw"
    )
    p.set_defaults(func=_cmd_draw)


# --- supcon -------------------------------------------------------------------------


def _cmd_supcon(args: argparse.Namespace) -> int:
    from ..des.formats import write_model
    from ..des.synthesis import SynthesisProblem, synthesize

    def load(paths: list[str]) -> list[tuple[str, str | None, Model]]:
        return [(path, kind, a) for path in paths for kind, a in load_models(path)]

    check_output(args.output, model=True)
    # A module's own kinds decide (Waters/CIF): PLANT is plant, SPEC and SUPERVISOR
    # restrict it as specifications, PROPERTY is for verification and takes no part.
    given = load(args.plant)
    spec_given = load(args.spec or [])
    _note_properties([(kind, a) for _, kind, a in given + spec_given], "supcon")
    plants = [needs_determinism(p, a, "supcon") for p, k, a in given if k in (None, "PLANT")]
    specs = [needs_determinism(p, a, "supcon") for p, k, a in given if k in ("SPEC", "SUPERVISOR")]
    specs += [needs_determinism(p, a, "supcon") for p, k, a in spec_given if k != "PROPERTY"]
    if not plants:
        raise UsageError("--plant: the files hold no automaton")
    name = args.name or "supervisor"
    if args.normal:
        return _supcon_normal(args, plants, specs, name)
    result = synthesize(  # the explored product held to the limits, as compose is
        SynthesisProblem(tuple(plants), tuple(specs), name=name, method=args.method), **_bounds()
    )
    write_model(result.supervisor.relabel(), args.output)
    if args.json:
        d = result.to_dict()
        print_json(
            {k: d[k] for k in ("states", "transitions", "seconds", "controllable", "nonblocking")}
        )
        return 0
    print(f"{args.output}: {result.to_text()}")
    return 0


def _supcon_normal(
    args: argparse.Namespace, plants: list[Automaton], specs: list[Automaton], name: str
) -> int:
    """``supcon --normal``: the supremal controllable and normal supervisor."""
    import time

    from ..des.compose import product
    from ..des.formats import write_model
    from ..des.normal import is_normal, supcon_normal
    from ..des.synthesis import is_controllable, is_nonblocking

    t0 = time.perf_counter()
    plant = plants[0] if len(plants) == 1 else product(*plants, name="plant", **_bounds())
    spec = (
        (specs[0] if len(specs) == 1 else product(*specs, name="spec", **_bounds()))
        if specs
        else plant
    )
    sup = supcon_normal(plant, spec, name=name)
    seconds = time.perf_counter() - t0
    write_model(sup, args.output)
    figures = {
        "states": sup.num_states,
        "transitions": sup.num_transitions,
        "seconds": seconds,
        "controllable": is_controllable(plant, sup),
        "normal": is_normal(plant, sup),
        "nonblocking": is_nonblocking(sup),
    }
    if args.json:
        print_json(figures)
        return 0
    empty = " (empty: no controllable, normal, nonblocking behaviour)" if not sup.num_states else ""
    print(
        f"{args.output}: supervisor {name!r}: {sup.num_states} states, "
        f"{sup.num_transitions} transitions{empty}\n  supremal controllable and normal; "
        f"{seconds:.3f} s; controllable {figures['controllable']}, normal "
        f"{figures['normal']}, nonblocking {figures['nonblocking']}"
    )
    return 0


def _register_supcon(sub: Subparsers) -> None:
    p = sub.add_parser(
        "supcon",
        help="monolithic supervisor synthesis (supremal controllable nonblocking sublanguage)",
    )
    p.add_argument(
        "--plant",
        nargs="+",
        required=True,
        metavar="FILE",
        help="plant component files; in a .wmod or .cif module the components' own kinds "
        "decide (PLANT: plant; SPEC, SUPERVISOR: spec; PROPERTY: ignored)",
    )
    p.add_argument(
        "--spec",
        nargs="+",
        metavar="FILE",
        help="specification component files (lifted to the plant alphabet)",
    )
    p.add_argument(
        "-o", "--output", required=True, metavar="OUT", help="supervisor file (format by extension)"
    )
    p.add_argument("--name", help="name of the supervisor (default 'supervisor')")
    p.add_argument(
        "--normal",
        action="store_true",
        help="partial observation: the supremal controllable and normal supervisor "
        "(it sees only the plant's observable events)",
    )
    p.add_argument(
        "--method",
        choices=METHODS,
        default="auto",
        help="fixpoint kernel (auto: NumPy for large problems when it is installed)",
    )
    p.add_argument(
        "--json",
        action="store_true",
        help="print states, transitions, seconds, controllable, nonblocking",
    )
    p.set_defaults(func=_cmd_supcon)


# --- codegen, export-mission (src/swarmdes/mission/export.py) ------------------------


def _cmd_codegen(args: argparse.Namespace) -> int:
    if args.solver:
        return _codegen_solver(args)
    if args.supervisor is None:
        raise UsageError("codegen: give a SUPERVISOR (or --solver for the on-board RBTS solver)")
    from ..des.errors import FormatError
    from ..mission.export import codegen_supervisor

    try:
        report = codegen_supervisor(
            args.supervisor,
            args.output,
            prefix=args.name,
            layout=args.layout,
            spec=load_map_arg(args.map),
            rename_states=args.rename_states,
            plant=args.plant,
            driver=not args.no_driver,
        )
    except FormatError:
        # The deterministic reader refuses a nondeterministic file naming the _nd
        # reader; say instead that code generation needs determinism and how to get it.
        for ref in (args.supervisor, args.plant):
            if ref is not None and not ref.startswith("paper:"):
                load_deterministic(ref, "codegen")
        raise
    if args.json:
        print_json(report.to_dict())
        return 0
    print(report.to_text())
    return 0


def _codegen_solver(args: argparse.Namespace) -> int:
    """``codegen --solver``: the map's C99 RBTS solver (docs/onboard.md)."""
    from ..mission.grid import MapSpec
    from ..mission.onboard import write_solver

    if args.supervisor is not None:
        raise UsageError("codegen --solver takes no SUPERVISOR (it solves the map's RBTS)")
    if args.arena < 64:
        raise UsageError(f"--arena must be at least 64 bytes, got {args.arena}")
    from ..des.codegen import c_prefix_problem

    prefix = args.name or "rbts"
    problem = c_prefix_problem(prefix)
    if problem is not None:
        raise UsageError(f"--name {prefix!r} {problem}")
    spec = load_map_arg(args.map) or MapSpec()
    paths = write_solver(args.output, spec, args.arena, prefix=prefix, driver=not args.no_driver)
    if args.json:
        print_json({"files": [str(p) for p in paths], "arena_bytes": args.arena})
        return 0
    for path in paths:
        print(f"wrote {path}")
    return 0


def _default_arena() -> int:
    from ..recovery.csolver import DEFAULT_ARENA_BYTES

    return DEFAULT_ARENA_BYTES


def _register_codegen(sub: Subparsers) -> None:
    p = sub.add_parser(
        "codegen",
        help="write a supervisor as a dependency-free C99 module and print its table's flash size",
    )

    def paper() -> str:
        names = ("recovery:Z1,Z2,..." if n == "recovery" else n for n in PAPER_SUPERVISORS)
        return f"model file, or paper:{'|'.join(names)}|all (none with --solver)"

    p.add_argument("supervisor", metavar="SUPERVISOR", nargs="?", help=lazy_text(paper))
    p.add_argument(
        "--solver",
        action="store_true",
        help="write the map's on-board C99 RBTS solver instead of a finished supervisor",
    )
    p.add_argument(
        "--arena",
        type=int,
        default=_default_arena() if isinstance(p, argparse.ArgumentParser) else None,
        metavar="BYTES",
        help="--solver: the solver's fixed arena (a compile-time constant)",
    )
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="output directory")
    p.add_argument(
        "--name",
        metavar="PREFIX",
        help="C prefix (a C identifier; default 'sup' "
        "for files, the supervisor's role for paper:...)",
    )
    p.add_argument(
        "--layout", choices=LAYOUTS, default="dense", help="transition table layout in flash"
    )
    p.add_argument(
        "--plant",
        metavar="FILE",
        help="check the supervisor's events against this plant (paper:inner for G_O || G_OE)",
    )
    p.add_argument(
        "--rename-states",
        action="store_true",
        help="number the states q0, q1, ... (by default each state keeps its name, with "
        "characters C does not allow replaced by '_', listed in the header's name table)",
    )
    p.add_argument("--no-driver", action="store_true", help="omit PREFIX_replay.c")
    p.add_argument(
        "--map", metavar="FILE.toml", help="map spec of paper:... (keys left out keep the paper's)"
    )
    p.add_argument("--json", action="store_true", help="print the modules and sizes as JSON")
    p.set_defaults(func=_cmd_codegen)


def _cmd_export_mission(args: argparse.Namespace) -> int:
    from ..mission.export import export_mission

    spec = load_map_arg(args.map)
    estimate = estimate_arg(args.estimate, spec)
    report = export_mission(args.output, args.format, spec, closed_loop_estimate=estimate)
    if args.json:
        print_json(report.to_dict())
        return 0
    print(report.to_text())
    return 0


def _register_export_mission(sub: Subparsers) -> None:
    p = sub.add_parser(
        "export-mission",
        help="write every automaton of the mission for Supremica (.wmod) or libFAUDES (.gen)",
    )
    p.add_argument(
        "--format", choices=EXPORT_FORMATS, required=True, help="model file format to write"
    )
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="output directory")
    p.add_argument("--map", metavar="FILE.toml", help="map spec (keys left out keep the paper's)")
    p.add_argument(
        "--estimate",
        default="1,2",
        metavar="Z1,Z2,...",
        help="fault estimate of the exported closed loop",
    )
    p.add_argument("--json", action="store_true", help="print the files and manifest as JSON")
    p.set_defaults(func=_cmd_export_mission)


def register(sub: Subparsers) -> None:
    """Add the model-file commands to ``sub``."""
    for add in (
        _register_info,
        _register_compose,
        _register_convert,
        _register_draw,
        _register_supcon,
        _register_codegen,
        _register_export_mission,
    ):
        add(sub)
