"""Recovery commands: ``recover`` (decide an estimate and synthesize its recovery
supervisor; with ``--relaxed``, save the part of the estimate that can be saved) and
``stack`` (the closed loop of one drone's supervisor stack); the library side is
:mod:`swarmdes.mission.primary`, :mod:`swarmdes.mission.relaxed` and
:mod:`swarmdes.mission.stack`.
"""

from __future__ import annotations

import argparse
import os
from typing import TYPE_CHECKING

from ..foundation.errors import UsageError
from ._common import (
    Subparsers,
    check_output,
    estimate_arg,
    load_map_arg,
    load_single,
    per_estimate,
    print_json,
    read_estimates,
    seed_arg,
)

if TYPE_CHECKING:
    from collections.abc import Callable

    from ..des.automaton import Automaton
    from ..mission.grid import MapSpec
    from ..recovery.budget import SolveBudget

__all__ = ["register"]
from ._lazy import LazyOptions, lazy_text

REGROUP_STRATEGIES = LazyOptions("swarmdes.mission.supervisors", "REGROUP_STRATEGIES")
ENGINES = LazyOptions("swarmdes.recovery.solve", "ENGINES")
RELAXED_MODES = LazyOptions("swarmdes.recovery.relaxed", "RELAXED_MODES")
SELECTIONS = LazyOptions("swarmdes.recovery.solve", "SELECTIONS")


def _prior_arg(text: str) -> dict[int, float]:
    """``--prior``: a TOML/JSON file (by its suffix, or because it exists) or ``Z:P,...``."""
    from ..mission.relaxed import load_prior, parse_prior

    if os.path.splitext(text)[1].lower() in (".toml", ".json") or os.path.isfile(text):
        return load_prior(text)
    return parse_prior(text)


def _cmd_recover_relaxed(
    args: argparse.Namespace, spec: MapSpec, estimates: list[tuple[int, ...]]
) -> int:
    from ..mission.relaxed import relaxed_recover_estimate

    if args.dot:
        raise UsageError("--dot draws the strict RBTS; it does not combine with --relaxed")
    if args.engine != "dfs" or args.select != "first" or args.seed is not None:
        raise UsageError(
            "--relaxed uses its own exact solvers; --engine, --select and --seed do not apply"
        )
    if args.supervisor_out:
        check_output(args.supervisor_out, model=True)
    prior = _prior_arg(args.prior) if args.prior is not None else None
    for est in estimates:
        res = relaxed_recover_estimate(spec, est, args.relaxed, prior)
        sup = res.result.supervisor
        if args.supervisor_out and sup is not None:
            from ..des.formats import write_model

            name = f"relaxed_{args.relaxed}_" + "_".join(map(str, est))
            write_model(
                sup.to_automaton(name), per_estimate(args.supervisor_out, est, len(estimates))
            )
        if args.json:
            print_json(res.to_dict())
        else:
            print(res.to_text())
    return 0


def add_budget_args(p: argparse.ArgumentParser) -> None:
    """``--max-y-states``, ``--max-plant-states``, ``--max-seconds`` (docs/limits.md).

    Their defaults are ``recovery.budget.DEFAULT_BUDGET``'s, filled in by
    :func:`budget_from_args` so that building the parser imports no solver code.
    """
    for option, kind, what in (
        ("--max-y-states", int, "Y-states the solver may build"),
        ("--max-plant-states", int, "plant states it may index"),
        ("--max-seconds", float, "seconds the solve may take"),
    ):
        p.add_argument(
            option,
            type=_limit(kind),
            default=argparse.SUPPRESS,
            help=f"{what} (default: DEFAULT_BUDGET's, docs/limits.md; 'none' for no limit)",
        )


def _limit(kind: type[int] | type[float]) -> Callable[[str], int | float | None]:
    def parse(text: str) -> int | float | None:
        if text.strip().lower() == "none":
            return None
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not value >= 0 or value == float("inf"):
            raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text!r}")
        return value

    return parse


def budget_from_args(args: argparse.Namespace) -> SolveBudget:
    """The :class:`~swarmdes.recovery.budget.SolveBudget` of :func:`add_budget_args`."""
    from ..recovery.budget import DEFAULT_BUDGET, SolveBudget

    return SolveBudget(
        max_y_states=getattr(args, "max_y_states", DEFAULT_BUDGET.max_y_states),
        max_plant_states=getattr(args, "max_plant_states", DEFAULT_BUDGET.max_plant_states),
        max_seconds=getattr(args, "max_seconds", DEFAULT_BUDGET.max_seconds),
    )


def _cmd_recover(args: argparse.Namespace) -> int:
    from ..mission.primary import recover_estimate

    if args.prior is not None and args.relaxed is None:
        raise UsageError("--prior needs --relaxed (the strict question has no prior)")
    spec = load_map_arg(args.map)
    estimates = read_estimates(args, spec)
    if args.relaxed is not None:
        return _cmd_recover_relaxed(args, spec, estimates)
    if args.dot:
        check_output(args.dot)
    if args.supervisor_out:
        check_output(args.supervisor_out, model=True)
    for est in estimates:
        res = recover_estimate(
            spec,
            est,
            engine=args.engine,
            select=args.select,
            seed=args.seed,
            record=args.dot is not None,
            budget=budget_from_args(args),
        )
        written: list[str] = []
        if args.dot:
            from ..foundation.fileio import atomic_write_text

            dot = per_estimate(args.dot, est, len(estimates))
            atomic_write_text(dot, res.result.to_dot())
            written.append(f"wrote {dot}: the explored RBTS as Graphviz DOT")
        sup = res.result.supervisor
        if args.supervisor_out:
            out = per_estimate(args.supervisor_out, est, len(estimates))
            if sup is None:
                written.append(f"no supervisor to write to {out}: the estimate is not recoverable")
            else:
                from ..des.formats import write_model

                automaton = sup.to_automaton("recovery_" + "_".join(map(str, est)))
                write_model(automaton, out)
                written.append(
                    f"wrote {out}: recovery supervisor {automaton.name}, "
                    f"{automaton.num_states} states, {automaton.num_transitions} transitions"
                )
        if args.json:
            print_json({**res.to_dict(), "written": written} if written else res.to_dict())
        else:
            print("\n".join([res.to_text(), *(f"  {w}" for w in written)]))
    return 0


def _register_recover(sub: Subparsers) -> None:
    p = sub.add_parser(
        "recover", help="decide recoverability and synthesize the recovery supervisor"
    )
    p.add_argument(
        "--estimate",
        action="append",
        metavar="Z1,Z2,...",
        help="post-desynchronization estimate (repeatable)",
    )
    p.add_argument("--estimates-file", metavar="FILE", help="one estimate per line")
    p.add_argument(
        "--engine",
        choices=ENGINES,
        default="dfs",
        help="RBTS solver: depth-first, the same search in generated C (needs gcc), or fixpoint",
    )
    p.add_argument(
        "--select",
        choices=SELECTIONS,
        default="first",
        help="which admissible decision the supervisor takes",
    )
    p.add_argument("--seed", type=seed_arg, default=None, help="seed of --select random")
    add_budget_args(p)
    p.add_argument("--map", metavar="FILE.toml", help="map spec (keys left out keep the paper's)")
    p.add_argument("--json", action="store_true", help="one JSON object per estimate")
    p.add_argument("--dot", metavar="FILE", help="write the explored RBTS as DOT")
    p.add_argument(
        "--supervisor-out",
        metavar="FILE",
        help="write the recovery supervisor (.gen, .wmod, .json, .fsm, .dot)",
    )
    p.add_argument(
        "--relaxed",
        choices=RELAXED_MODES,
        help="save what can be saved: the best strictly recoverable part of the estimate "
        "(subset) or one strategy on the whole estimate (observe); see docs/relaxed.md",
    )
    p.add_argument(
        "--prior",
        metavar="FILE|Z:P,...",
        help="with --relaxed: each zone's probability, as a TOML/JSON table or inline "
        "(zones left out get 0; default: uniform over the estimate)",
    )
    p.set_defaults(func=_cmd_recover)


def _cmd_stack(args: argparse.Namespace) -> int:
    from ..des.formats import READ_EXTENSIONS
    from ..mission.stack import closed_loop

    spec = load_map_arg(args.map)
    zones = estimate_arg(args.estimate, spec)
    nominal = load_single(args.nominal, "stack") if args.nominal else None
    secondary: str | Automaton
    if args.regroup in REGROUP_STRATEGIES:
        secondary = args.regroup
    elif os.path.splitext(args.regroup)[1].lower() in READ_EXTENSIONS:
        secondary = load_single(args.regroup, "stack")
    else:
        strategies = ", ".join(repr(s) for s in REGROUP_STRATEGIES)
        raise UsageError(
            f"--regroup {args.regroup}: not {strategies} or a model file "
            f"({', '.join(READ_EXTENSIONS)})"
        )
    if args.lost:
        from ..mission.multi import multi_closed_loop

        estimates = [estimate_arg(text, spec, "--lost") for text in args.lost]
        multi = multi_closed_loop(spec, estimates, nominal=nominal, secondary=secondary)
        if args.json:
            print_json(multi.to_dict())
        else:
            print(multi.to_text())
        return 0 if multi.proved else 1
    loop = closed_loop(spec, zones, nominal=nominal, secondary=secondary)
    if args.json:
        print_json(loop.to_dict())
    else:
        print(loop.to_text())
    return 0 if loop.nonblocking and loop.controllable else 1


def _register_stack(sub: Subparsers) -> None:
    p = sub.add_parser(
        "stack",
        help="compose the supervisor stack of one drone with its plant "
        "and check the closed loop nonblocking (exit 1 if not)",
    )
    p.add_argument("--estimate", default="1,2", metavar="Z1,Z2,...", help="fault estimate")
    p.add_argument(
        "--lost",
        action="append",
        metavar="Z1,Z2,...",
        help="one lost drone's estimate (repeat for several): compose the drones' closed "
        "loops with a fault environment of up to k losses and prove the whole "
        "controllable and nonblocking (exit 1 with a shortest counterexample if not)",
    )
    p.add_argument(
        "--nominal",
        metavar="FILE",
        help="nominal supervisor file (default: "
        "synthesized patrol); its events must be the inner plant's",
    )
    p.add_argument(
        "--regroup",
        default="wait",
        metavar=lazy_text(lambda: "|".join((*REGROUP_STRATEGIES, "FILE"))),
        help="secondary supervisor: a strategy or a file",
    )
    p.add_argument("--map", metavar="FILE.toml", help="map spec (keys left out keep the paper's)")
    p.add_argument("--json", action="store_true", help="print the verdicts as JSON")
    p.set_defaults(func=_cmd_stack)


def register(sub: Subparsers) -> None:
    """Add the recovery commands to ``sub``."""
    _register_recover(sub)
    _register_stack(sub)
