"""Simulation commands: ``simulate`` (one hybrid trial, :mod:`swarmdes.sim.hybrid`) and
``eventsim`` (the event-level run of one lost drone, :mod:`swarmdes.mission.eventsim`).
"""

from __future__ import annotations

import argparse
import sys

from ..foundation.errors import UsageError
from ._common import (
    CONTROLLERS,
    Subparsers,
    check_output,
    estimate_arg,
    load_map_arg,
    native_stdout_to_stderr,
    print_json,
    seed_arg,
)
from ._lazy import LazyOptions

__all__ = ["register"]

#: The options of ``simulate`` that override the scenario spec's field of the same name.
_SPEC_OPTIONS = ("start", "backend", "controller", "drones", "seed", "engine", "select", "regroup")
POLICIES = LazyOptions("swarmdes.mission.eventsim", "POLICIES")
REGROUP_STRATEGIES = LazyOptions("swarmdes.mission.supervisors", "REGROUP_STRATEGIES")
ENGINES = LazyOptions("swarmdes.recovery.solve", "ENGINES")
SELECTIONS = LazyOptions("swarmdes.recovery.solve", "SELECTIONS")
BACKENDS = LazyOptions("swarmdes.sim.backends", "BACKENDS")
RELAXED_CHOICES = LazyOptions("swarmdes.sim.scenario", "RELAXED_CHOICES")


def _cmd_simulate(args: argparse.Namespace) -> int:
    from ..mission.grid import parse_zone_list

    try:
        from ..sim.hybrid import simulate
        from ..sim.losses import parse_loss
        from ..sim.scenario import ScenarioSpec, load_spec, make_spec
    except ImportError as err:
        raise UsageError(str(err)) from None
    if args.spec and args.scenario:
        raise UsageError("give --spec or --scenario, not both")
    if args.lost and (args.estimate is not None or args.start is not None):
        raise UsageError("--lost replaces --estimate/--start (its one-drone shorthand)")
    if args.scenario:
        spec = make_spec(args.scenario)
    else:
        spec = load_spec(args.spec) if args.spec else ScenarioSpec()
    changes: dict[str, object] = {}
    if args.lost:
        changes["losses"] = tuple(parse_loss(text) for text in args.lost)
    if args.no_avoidance:
        changes["avoidance"] = False
    if args.map is not None:
        changes["map"] = load_map_arg(args.map)  # also over the map of a --spec file
    if args.estimate is not None:
        changes["estimate"] = parse_zone_list(args.estimate, source="--estimate")
    for key in _SPEC_OPTIONS:
        value = getattr(args, key)
        if value is not None:
            changes[key] = value
    if args.relaxed is not None:
        changes["relaxed"] = args.relaxed
    if args.prior is not None:
        from .recovery_commands import _prior_arg

        changes["prior"] = _prior_arg(args.prior)
    if args.gui:
        changes["gui"] = True
    if args.max_time is not None:
        changes["max_time_s"] = args.max_time
    if "estimate" in changes and "start" not in changes:
        changes["start"] = changes["estimate"][0]  # type: ignore[index]
    spec = spec.replace(name=spec.name if args.spec or args.scenario else "cli", **changes)
    if args.out:
        check_output(args.out)
    if args.animate:
        check_output(args.animate)
        from ..report.animation import check_animation_path

        check_animation_path(args.animate)
    if args.animate_speed is not None and not args.animate:
        raise UsageError("--animate-speed needs --animate FILE.gif|mp4")
    if args.animate_speed is not None:
        from ..foundation.validation import check_positive

        check_positive("--animate-speed", args.animate_speed)  # before the run, not after
    if spec.gui:
        # The PyBullet GUI prints its OpenGL and thread chatter from C onto fd 1; keep
        # it off stdout so that --json stays one parseable object.
        with native_stdout_to_stderr():
            result = simulate(spec)
    else:
        result = simulate(spec)
    if args.out:
        result.save(args.out)
    # the run's result is printed before the animation is rendered: a failed or
    # interrupted rendering (a full disk, Ctrl-C) loses only the animation
    if args.json:
        print_json(result.summary())
    else:
        print(result.to_text())
    sys.stdout.flush()
    if args.animate:
        from ..report.animation import DEFAULT_SPEED, animate_run

        speed = DEFAULT_SPEED if args.animate_speed is None else args.animate_speed
        wrote = animate_run(result, args.animate, speed=speed).to_text()
        # with --json, stdout stays one JSON object
        print(wrote, file=sys.stderr if args.json else sys.stdout)
    return 0 if result.ok else 1


def _register_simulate(sub: Subparsers) -> None:
    p = sub.add_parser(
        "simulate",
        help="run one hybrid trial (lost drone, recovery, regroup)",
        description="Run one hybrid trial. The options other than --spec override the "
        "scenario of --spec (or the default scenario) when given.",
    )
    p.add_argument("--spec", metavar="FILE.toml|json", help="scenario spec file")
    p.add_argument(
        "--scenario",
        metavar="NAME",
        help="a registered scenario (paper-t<trial>-s<start>, stress-crossing, ...)",
    )
    p.add_argument(
        "--lost",
        action="append",
        metavar="ESTIMATE:START[@FAULT_S]",
        help="one lost drone (repeat for several): its estimate, true start zone and fault "
        "time, e.g. --lost 1,2:1 --lost 6,7:7@12",
    )
    p.add_argument(
        "--no-avoidance",
        action="store_true",
        help="turn the collision-avoidance safety filter off",
    )
    p.add_argument(
        "--estimate", metavar="Z1,Z2,...", help="post-desynchronization estimate (one lost drone)"
    )
    p.add_argument(
        "--start", type=int, help="the lost drone's true start zone (default: the estimate's first)"
    )
    p.add_argument("--backend", choices=BACKENDS, help="physics backend")
    p.add_argument("--controller", choices=CONTROLLERS, help="position controller")
    p.add_argument("--drones", type=int, help="size of the swarm")
    p.add_argument(
        "--seed", type=seed_arg, help="seed of the run's random choices (lost drone, --select)"
    )
    p.add_argument("--engine", choices=ENGINES, help="RBTS solver")
    p.add_argument("--select", choices=SELECTIONS, help="decision selection of the supervisor")
    p.add_argument("--regroup", choices=REGROUP_STRATEGIES, help="secondary (regroup) strategy")
    p.add_argument(
        "--relaxed",
        choices=RELAXED_CHOICES,
        help="when the estimate is not strictly recoverable, fly the relaxed supervisor "
        "that saves what can be saved (docs/relaxed.md); strict: the paper's question",
    )
    p.add_argument(
        "--prior",
        metavar="FILE|Z:P,...",
        help="with --relaxed: each zone's probability (as for recover --prior)",
    )
    p.add_argument("--map", metavar="FILE.toml", help="map spec (keys left out keep the paper's)")
    p.add_argument("--max-time", type=float, metavar="S", help="simulated seconds at most")
    p.add_argument("--gui", action="store_true", help="open the PyBullet window (needs a display)")
    p.add_argument("--out", metavar="RUN.json", help="save the full run")
    p.add_argument("--json", action="store_true", help="print the run's summary as JSON")
    p.add_argument(
        "--animate",
        metavar="RUN.gif|RUN.mp4",
        help="write the run's replay as an animation: the map, the drones, the lost "
        "drone's mode and event, the sim time (GIF by Pillow; MP4 needs ffmpeg)",
    )
    p.add_argument(
        "--animate-speed",
        type=float,
        metavar="X",
        help="with --animate: simulated seconds per second of animation, at 10 frames "
        "a second (default: 10, one frame per simulated second)",
    )
    p.set_defaults(func=_cmd_simulate)


def _cmd_eventsim(args: argparse.Namespace) -> int:
    from ..mission.eventsim import LostDroneScenario, simulate_events

    spec = load_map_arg(args.map)
    scenario = LostDroneScenario(
        estimate_arg(args.estimate, spec),
        start=args.start,
        policy=args.policy,
        seed=args.seed,
        regroup=args.regroup,
        swarm_delay=args.swarm_delay,
        warmup=args.warmup,
        map=spec,
    )
    run = simulate_events(scenario)
    if args.json:
        print_json(run.to_dict())
    else:
        print(run.to_text())
    return 0 if not run.unsafe_visited and (run.recovered or run.stalled) else 1


def _register_eventsim(sub: Subparsers) -> None:
    p = sub.add_parser(
        "eventsim",
        help="event-level run of one lost drone through the supervisor stack (no physics)",
    )
    p.add_argument(
        "--estimate", required=True, metavar="Z1,Z2,...", help="post-desynchronization estimate"
    )
    p.add_argument("--start", type=int, help="true start zone (default: the first of the estimate)")
    p.add_argument(
        "--policy",
        choices=POLICIES,
        default="first",
        help="how the world picks among the enabled events",
    )
    p.add_argument(
        "--seed", type=seed_arg, default=0, help="seed of --policy random and the entry sub-zone"
    )
    p.add_argument(
        "--regroup",
        choices=REGROUP_STRATEGIES,
        default="wait",
        help="secondary (regroup) strategy",
    )
    p.add_argument(
        "--swarm-delay",
        type=int,
        default=6,
        metavar="N",
        help="drone events in SECONDARY before the swarm is within range",
    )
    p.add_argument(
        "--warmup", type=int, default=0, metavar="N", help="nominal events before the fault"
    )
    p.add_argument("--map", metavar="FILE.toml", help="map spec (keys left out keep the paper's)")
    p.add_argument("--json", action="store_true", help="print the run (log and trace) as JSON")
    p.set_defaults(func=_cmd_eventsim)


def register(sub: Subparsers) -> None:
    """Add the simulation commands to ``sub``."""
    _register_simulate(sub)
    _register_eventsim(sub)
