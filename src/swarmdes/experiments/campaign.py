"""Fault campaigns beyond the paper: sweep a base scenario over axes, store every run.

A campaign is read by :func:`load_campaign` (the file format: :mod:`.campaign_spec`
and ``docs/campaigns.md``), expanded into runs by :func:`expand`
(:mod:`.expansion`, generated estimates in :mod:`.estimates`) and run by
:func:`run_campaign`: what the store does not hold yet runs on one of the executors
of :mod:`.executors` (a local process pool or a Dask cluster), and each run is
stored the moment it finishes (see :mod:`.store`).
"""

from __future__ import annotations

import json
import os
import socket
import sys
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from ..des.errors import ModelError
from ..foundation.fileio import read_toml
from ..foundation.validation import counted
from .campaign_spec import CampaignSpec
from .estimates import SHAPES, generate_estimate
from .executors import EXECUTORS, DaskExecutor, Finished, make_executor
from .expansion import EXPANSION_MAX_SECONDS, CampaignRun, expand
from .records import flatten_run, run_reason
from .store import ClaimLease, ResultStore

__all__ = [
    "CampaignSpec",
    "CampaignRun",
    "CampaignResult",
    "load_campaign",
    "load_campaign_runs",
    "expand",
    "run_campaign",
    "execute_run",
    "generate_estimate",
    "SHAPES",
    "EXECUTORS",
]

_PAYLOAD_KEYS = ("campaign", "idx", "key", "name", "spec", "axes")
#: The columns of a store row taken from the run's flat record.
_RUN_FIELDS = (
    "ok",
    "recoverable",
    "stalled",
    "rejoined",
    "lost_drone",
    "recovery_time_s",
    "secondary_time_s",
    "violations",
    "violation_kinds",
    "moves",
    "min_separation_m",
    "sim_seconds",
    "cpu_seconds",
    "lost_count",
    "lost",
    "separation_violations",
    "min_separation_ratio",
    "unsafe_entries",
    "saved",
    "expected_kinds",
)


def load_campaign(
    path: str | Path, max_expand_seconds: float | None = EXPANSION_MAX_SECONDS
) -> CampaignSpec:
    """Read and fully validate a campaign TOML file (it is expanded once, nothing runs);
    ``max_expand_seconds`` is the expansion's seconds budget (``None`` lifts it)."""
    return load_campaign_runs(path, max_expand_seconds)[0]


def load_campaign_runs(
    path: str | Path, max_expand_seconds: float | None = EXPANSION_MAX_SECONDS
) -> tuple[CampaignSpec, list[CampaignRun]]:
    """:func:`load_campaign` and the runs its one expansion gave, to hand on to
    :func:`~.campaign_plan.plan_campaign` and :func:`run_campaign` (``runs=``) so that
    ``swarmdes campaign`` expands once, under one seconds budget."""
    p = Path(path)
    data = read_toml(p, what="campaign")
    spec = CampaignSpec.from_dict(data, source=str(p), default_name=p.stem)
    return spec, expand(spec, max_seconds=max_expand_seconds)


def execute_run(payload: Mapping[str, Any]) -> dict[str, Any]:
    """Run one campaign run (in any process or on any Dask worker); returns its store row.

    An exception inside the run becomes a row with ``status = "error"`` and the
    exception's one-line message, so that one bad run does not stop a campaign.
    """
    t0 = time.perf_counter()
    row: dict[str, Any] = {k: payload[k] for k in _PAYLOAD_KEYS}
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    try:
        from ..sim.hybrid import simulate
        from ..sim.scenario import ScenarioSpec

        record = flatten_run(
            simulate(ScenarioSpec.from_dict(payload["spec"], source=payload["name"]))
        )
        row["status"] = "ok" if record["ok"] else "failed"
        row.update({k: record[k] for k in _RUN_FIELDS})
        row["reason"] = run_reason(record)
    except Exception as err:
        text = str(err).strip().splitlines()[0] if str(err).strip() else ""
        row.update(status="error", ok=False, error=f"{type(err).__name__}: {text}")
    row["wall_seconds"] = round(time.perf_counter() - t0, 4)
    row["finished_at"] = time.time()
    return row


def _lost_row(payload: Mapping[str, Any], err: BaseException) -> dict[str, Any]:
    """The error row of a run whose worker failed (Dask: e.g. the worker died)."""
    row = {k: payload[k] for k in _PAYLOAD_KEYS}
    row.update(
        status="error", ok=False, error=f"{type(err).__name__}: {err}", finished_at=time.time()
    )
    return row


@dataclass
class CampaignResult:
    """What :func:`run_campaign` did."""

    name: str
    total: int
    skipped: int
    ran: int = 0
    ok: int = 0
    failed: int = 0
    errors: int = 0
    seconds: float = 0.0
    interrupted: bool = False
    executor: str = "local"
    workers: int = 1
    #: Runs this driver simulated that another driver had stored first (0 when the
    #: claims work; kept so that a lost claim would show).
    duplicates: int = 0

    @property
    def runs_per_second(self) -> float:
        return self.ran / self.seconds if self.seconds > 0 else 0.0

    def to_dict(self) -> dict[str, Any]:
        return {
            "campaign": self.name,
            "total": self.total,
            "skipped": self.skipped,
            "ran": self.ran,
            "ok": self.ok,
            "failed": self.failed,
            "errors": self.errors,
            "seconds": round(self.seconds, 3),
            "runs_per_second": round(self.runs_per_second, 3),
            "interrupted": self.interrupted,
            "executor": self.executor,
            "workers": self.workers,
            "duplicates": self.duplicates,
        }

    def to_text(self) -> str:
        """One line: runs, time, throughput, executor and the verdict counts."""
        return (
            f"campaign {self.name}: {counted(self.ran, 'run')} in {self.seconds:.1f} s "
            f"({self.runs_per_second:.2f} runs/s, {self.executor} x{self.workers}); "
            f"{self.skipped} already stored; {self.ok} ok, {self.failed} failed, "
            f"{counted(self.errors, 'error')}"
        )


def run_campaign(
    spec: CampaignSpec,
    store: str | Path | ResultStore,
    executor: str = "local",
    scheduler: str | None = None,
    workers: int = 1,
    progress: bool = False,
    stream: TextIO | None = None,
    retry_errors: bool = False,
    on_result: Callable[[dict[str, Any]], None] | None = None,
    limit: int | None = None,
    dask_options: dict[str, Any] | None = None,
    max_expand_seconds: float | None = EXPANSION_MAX_SECONDS,
    runs: Sequence[CampaignRun] | None = None,
) -> CampaignResult:
    """Run every run of ``spec`` the store does not hold yet; store each as it finishes.

    ``executor="local"``: a process pool of ``workers`` processes on this machine.
    ``executor="dask"``: a Dask cluster: the scheduler at ``scheduler``
    (``tcp://host:8786``), or a :class:`distributed.LocalCluster` of ``workers``
    single-threaded worker processes when it is ``None``. The campaign is expanded,
    and so validated, before the store is touched or a run starts.

    Interrupting (Ctrl-C) stops submitting; the local pool lets the runs in flight
    finish and stores them (a second Ctrl-C abandons them), Dask cancels them. A
    SIGKILL loses only the runs in flight.
    Either way every stored run is skipped on the next call. Several drivers may run
    one campaign on one store at once (on one machine or several sharing the file):
    each run is claimed in the store before it is submitted (:meth:`ResultStore.claim`),
    so every run is done once, by whichever driver claims it first. ``retry_errors``
    re-runs the runs stored with ``status = "error"``. ``on_result(row)`` is called
    after each row is committed. ``limit`` keeps only the first ``limit`` runs of
    the expansion (a smoke test of a large campaign; the rest stay planned).
    ``dask_options`` go to :class:`~swarmdes.experiments.executors.DaskExecutor`
    (``security``, ``dashboard``, ``allow_insecure``; docs/dask-security.md).
    ``max_expand_seconds`` bounds the expansion (docs/limits.md). ``runs``: the runs
    of ``expand(spec)`` when the caller has them already (:func:`load_campaign_runs`);
    the campaign is then not expanded again.
    """
    if executor not in EXECUTORS:  # "inline" is the executors' own, not a campaign's
        raise ModelError(f"executor {executor!r} is not one of {', '.join(EXECUTORS)}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ModelError(f"workers={workers!r} must be a positive integer")
    if scheduler is not None and executor != "dask":
        raise ModelError("a scheduler address needs executor 'dask'")
    if limit is not None and (isinstance(limit, bool) or not isinstance(limit, int) or limit < 1):
        raise ModelError(f"limit={limit!r} must be a positive integer")
    if runs is None:
        runs = expand(spec, max_seconds=max_expand_seconds)
    owned = not isinstance(store, ResultStore)
    db = ResultStore(store) if not isinstance(store, ResultStore) else store
    try:
        db.register_campaign(
            spec.name,
            json.dumps(spec.to_dict(), sort_keys=True, allow_nan=False),
            [(r.index, r.key, r.axes) for r in runs],
        )
        if retry_errors:
            db.delete(db.done_keys(statuses=("error",)) & {r.key for r in runs})
        done = db.done_keys()
        selected = runs if limit is None else runs[:limit]
        todo = [r for r in selected if r.key not in done]
        result = CampaignResult(
            spec.name, len(selected), len(selected) - len(todo), executor=executor, workers=workers
        )
        bar = None
        if progress:
            from .progress import TextProgress

            bar = TextProgress(
                f"campaign {spec.name}",
                total=max(len(todo), 1),
                stream=stream if stream is not None else sys.stderr,
            )
        t0 = time.perf_counter()

        def record(row: dict[str, Any]) -> None:
            if not db.put(row):
                result.duplicates += 1
            else:
                result.ran += 1
                if row["status"] == "ok":
                    result.ok += 1
                elif row["status"] == "failed":
                    result.failed += 1
                else:
                    result.errors += 1
            if bar is not None:
                elapsed = time.perf_counter() - t0
                bar.done = result.ran
                bar.log(f"run {row['idx']} {row['status']}")
                bar.update(
                    result.ran,
                    f"{result.ran}/{counted(len(todo), 'run')}, {result.failed} failed, "
                    f"{counted(result.errors, 'error')}, "
                    f"{result.ran / max(elapsed, 1e-9):.1f} runs/s",
                )
            if on_result is not None:
                on_result(row)

        lease = ClaimLease(db)

        def claimed() -> Iterator[dict[str, Any]]:
            # Claimed one at a time, as the executor has room: a run another driver
            # holds or has stored is left to it.
            for r in todo:
                if lease.claim(r.key):
                    yield r.payload(spec.name)

        def on_done(done: Finished[dict[str, Any], dict[str, Any]]) -> None:
            if done.error is not None and isinstance(pool, DaskExecutor):
                record(_lost_row(done.item, done.error))
            else:
                record(done.result())  # a local pool that broke stops the campaign

        try:
            if todo:
                with (
                    lease,
                    make_executor(
                        executor, workers, scheduler, stream=stream, dask_options=dask_options
                    ) as pool,
                ):
                    pool.run(execute_run, claimed(), on_done)
        except KeyboardInterrupt:
            result.interrupted = True
            raise
        finally:
            result.seconds = time.perf_counter() - t0
            if bar is not None:
                # interrupted, the bar keeps the fraction done (18/40 is 45%, not 100%)
                bar.done = result.ran
                bar.finish(
                    f"{result.ran}/{counted(len(todo), 'run')} "
                    f"({result.skipped} already stored), {result.failed} failed, "
                    f"{counted(result.errors, 'error')}"
                    + (", interrupted" if result.interrupted else ""),
                    complete=not result.interrupted,
                )
        return result
    finally:
        if owned:
            db.close()
