"""Experiment commands: ``reproduce`` (Table I of the paper), ``campaign`` (a fault sweep
into a result store) and ``campaign-report`` (its summary); the library side is
:mod:`swarmdes.experiments` (and :mod:`swarmdes.report` for the rendered Table I report).
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ..foundation.errors import UsageError
from ..foundation.validation import counted
from ._common import CONTROLLERS, Subparsers, print_json, seed_arg
from ._lazy import LazyOptions

EXECUTORS = LazyOptions("swarmdes.experiments.campaign", "EXECUTORS")
BACKENDS = LazyOptions("swarmdes.sim.backends", "BACKENDS")

__all__ = ["register"]


def _cmd_reproduce(args: argparse.Namespace) -> int:
    import os
    from pathlib import Path

    from ..experiments.reproduce import reproduce

    jobs = args.jobs if args.jobs is not None else (os.cpu_count() or 1)
    if jobs < 1:
        raise UsageError(f"--jobs must be >= 1, got {jobs}")
    overrides: dict[str, float] = {}
    if args.max_time is not None:
        overrides["max_time_s"] = args.max_time
    try:
        res = reproduce(
            Path(args.out),
            backend=args.backend,
            controller=args.controller,
            seed=args.seed,
            jobs=jobs,
            trials=args.trial,
            progress=not args.quiet,
            overrides=overrides,
        )
    except ImportError as err:
        raise UsageError(str(err)) from None
    written: list[object] = []
    if not args.no_report:
        # The report layer sits above experiments, so the CLI joins the two.
        try:
            from ..report.build import write_report
        except ImportError as err:
            print(
                f"swarmdes: note: the report renderer is not available ({err}); wrote "
                f"{res.results_path} only",
                file=sys.stderr,
            )
        else:
            try:
                written = list(write_report(res.out_dir, res.results))
            except ImportError as err:
                print(f"swarmdes: note: report not rendered: {err}", file=sys.stderr)
    if args.json:
        print_json(
            {
                "results": str(res.results_path),
                "ok": res.ok,
                "failures": res.failures,
                "correlation": res.results["correlation"],
                "ran": res.ran,
                "reused": res.reused,
                "report": [str(p) for p in written],
            }
        )
        return res.exit_status
    print(res.to_text(written))
    return res.exit_status


def _register_reproduce(sub: Subparsers) -> None:
    p = sub.add_parser(
        "reproduce",
        help="run Table I of the paper (every trial and start "
        "cell) and write results.json and the report",
    )
    p.add_argument("--backend", choices=BACKENDS, default="pybullet", help="physics backend")
    p.add_argument("--controller", choices=CONTROLLERS, default="mpc", help="position controller")
    p.add_argument(
        "--out",
        default="swarmdes-report",
        metavar="DIR",
        help="output directory (default ./swarmdes-report/); finished runs in DIR/runs are reused",
    )
    p.add_argument("--seed", type=seed_arg, default=0, help="seed of the lost-drone choice")
    p.add_argument(
        "--jobs", type=int, metavar="N", help="parallel runs (default: the number of CPUs)"
    )
    p.add_argument(
        "--trial", type=int, action="append", metavar="N", help="only this trial (repeatable)"
    )
    p.add_argument("--max-time", type=float, metavar="S", help="simulated seconds per run")
    p.add_argument("--no-report", action="store_true", help="write results.json only")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.add_argument("--json", action="store_true", help="print a short summary as JSON")
    p.set_defaults(func=_cmd_reproduce)


def _cmd_campaign(args: argparse.Namespace) -> int:
    import os

    from ..experiments.campaign import load_campaign_runs, run_campaign
    from ..experiments.campaign_plan import plan_campaign

    if args.scheduler is not None and args.executor != "dask":
        raise UsageError("--scheduler needs --executor dask")
    workers = args.workers if args.workers is not None else (os.cpu_count() or 1)
    if workers < 1:
        raise UsageError(f"--workers must be >= 1, got {workers}")
    if args.limit is not None and args.limit < 1:
        raise UsageError(f"--limit must be >= 1, got {args.limit}")
    tls = (args.tls_ca_file, args.tls_cert, args.tls_key)
    if any(tls) and not all(tls):
        raise UsageError("--tls-ca-file, --tls-cert and --tls-key go together")
    if (any(tls) or args.insecure or args.dashboard) and args.executor != "dask":
        raise UsageError("--tls-*, --insecure and --dashboard need --executor dask")
    if args.max_expand_seconds is None:
        from ..experiments.expansion import EXPANSION_MAX_SECONDS

        args.max_expand_seconds = EXPANSION_MAX_SECONDS
    # expanded once (validating every run first), under one seconds budget; the plan
    # and the campaign take these runs
    spec, runs = load_campaign_runs(args.spec, args.max_expand_seconds)
    plan = plan_campaign(spec, args.store, workers, args.limit, runs=runs)
    if args.dry_run:
        print(plan.to_text(args.store))
        return 0
    if not args.quiet:
        print(plan.to_text(args.store), file=sys.stderr, flush=True)
    try:
        res = run_campaign(
            spec,
            args.store,
            executor=args.executor,
            scheduler=args.scheduler,
            workers=workers,
            progress=not args.quiet,
            retry_errors=args.retry_errors,
            limit=args.limit,
            dask_options=_dask_options(args, tls) if args.executor == "dask" else None,
            max_expand_seconds=args.max_expand_seconds,
            runs=runs,
        )
    except ImportError as err:
        raise UsageError(str(err)) from None
    if args.json:
        print_json(res.to_dict())
    else:
        print(f"{res.to_text()} -> {args.store}")
    return 1 if res.errors else 0


def _dask_options(args: argparse.Namespace, tls: tuple[str | None, ...]) -> dict[str, Any]:
    """``DaskExecutor``'s security options from the command line."""
    from ..experiments.executors import dask_security

    security = dask_security(*tls) if all(tls) else None  # type: ignore[arg-type]
    return {"security": security, "dashboard": args.dashboard, "allow_insecure": args.insecure}


def _register_campaign(sub: Subparsers) -> None:
    p = sub.add_parser(
        "campaign",
        help="sweep faults over a base scenario into a SQLite store "
        "(resumable; local processes or a Dask cluster)",
    )
    p.add_argument(
        "--spec", required=True, metavar="FILE.toml", help="campaign file (docs/campaigns.md)"
    )
    p.add_argument(
        "--store",
        required=True,
        metavar="DB",
        help="SQLite result store (created if missing; finished runs are skipped)",
    )
    p.add_argument(
        "--executor",
        choices=EXECUTORS,
        default="local",
        help="local processes or a Dask cluster",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="Dask scheduler, e.g. tls://host:8786 (default: a local cluster on 127.0.0.1)",
    )
    tls = p.add_argument_group("Dask security (docs/dask-security.md)")
    tls.add_argument("--tls-ca-file", metavar="FILE", help="CA certificate of the cluster")
    tls.add_argument("--tls-cert", metavar="FILE", help="the cluster's shared certificate")
    tls.add_argument("--tls-key", metavar="FILE", help="its private key")
    tls.add_argument(
        "--insecure",
        action="store_true",
        help="allow a plain tcp:// scheduler on another machine (a network you trust)",
    )
    tls.add_argument(
        "--dashboard",
        action="store_true",
        help="open the local cluster's dashboard (on 127.0.0.1:8787)",
    )
    p.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="local processes or local Dask workers (default: the number of CPUs)",
    )
    p.add_argument(
        "--limit",
        type=int,
        metavar="N",
        help="only the first N runs in the sweep's order (map, then estimate, then start, "
        "...): a corner of the sweep, not a sample across it",
    )
    p.add_argument("--retry-errors", action="store_true", help="re-run runs stored as errors")
    p.add_argument("--dry-run", action="store_true", help="validate and count, run nothing")
    p.add_argument(
        "--max-expand-seconds",
        type=float,
        default=None,
        metavar="S",
        help="seconds the expansion may take (default: experiments.expansion."
        "EXPANSION_MAX_SECONDS)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print what ran as JSON")
    p.set_defaults(func=_cmd_campaign)


def _cmd_campaign_report(args: argparse.Namespace) -> int:
    from ..experiments.campaign_report import format_summary, summarize
    from ..report.campaign import write_campaign_report

    summary = summarize(args.store, args.campaign)
    written = []
    if args.out:
        try:
            written = write_campaign_report(
                args.store, args.out, args.campaign, plots=not args.no_plots
            )
        except ImportError as err:
            raise UsageError(str(err)) from None
    if args.json:
        print_json(summary)
        return 0
    if not written:
        print(format_summary(summary), end="")
        return 0
    # the summary is in summary.md: say what was written and where, not the whole file
    campaigns = summary.get("campaigns", [])
    for c in campaigns if isinstance(campaigns, list) else []:
        if isinstance(c, dict) and "name" in c:
            st = c["status"]
            print(
                f"campaign {c['name']}: {c['stored']} of {counted(c['planned'], 'run')} "
                f"stored; {st['ok']} ok, {st['failed']} failed, {counted(st['error'], 'error')}"
            )
    print(f"wrote {counted(len(written), 'file')} to {args.out}:")
    for path in written:
        print(f"  {path}")
    return 0


def _register_campaign_report(sub: Subparsers) -> None:
    p = sub.add_parser(
        "campaign-report",
        help="success rates, recovery-time distributions and failures of a campaign store",
    )
    p.add_argument("--store", required=True, metavar="DB", help="SQLite result store")
    p.add_argument("--campaign", metavar="NAME", help="only this campaign")
    p.add_argument("--out", metavar="DIR", help="write summary.json, summary.md and PNG plots")
    p.add_argument("--no-plots", action="store_true", help="with --out: no PNGs (no matplotlib)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_cmd_campaign_report)


def register(sub: Subparsers) -> None:
    """Add the experiment commands to ``sub``."""
    _register_reproduce(sub)
    _register_campaign(sub)
    _register_campaign_report(sub)
