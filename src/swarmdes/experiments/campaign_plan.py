"""What a campaign will run before it starts: the run count and a time estimate.

``swarmdes campaign`` prints :meth:`CampaignPlan.to_text` before the first run (and
``--dry-run`` prints only that), so a sweep of hundreds of runs says so up front.
"""

from __future__ import annotations

import statistics
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from ..des.errors import ModelError
from ..foundation.validation import counted
from .campaign_spec import CampaignSpec
from .expansion import EXPANSION_MAX_SECONDS, CampaignRun, expand
from .progress import format_duration
from .store import ResultStore

__all__ = ["DEFAULT_RUN_SECONDS", "CampaignPlan", "plan_campaign"]

#: Worker-seconds per run when the store holds none of this campaign's runs yet:
#: ``examples/campaign.toml`` (kinematic backend, PID, 576 runs) took about 20 min on
#: 2 cores, 2 x 1200 s / 576 = 4.2 s a run. Physics (pybullet) and MPC runs are slower.
DEFAULT_RUN_SECONDS = 4.2


@dataclass(frozen=True)
class CampaignPlan:
    """The runs of a campaign: in the sweep (after ``--limit``), stored, to run, and the
    estimated wall time on ``workers`` (``run_seconds`` a run: the mean of the runs
    stored so far, else :data:`DEFAULT_RUN_SECONDS`)."""

    name: str
    total: int
    selected: int
    stored: int
    workers: int
    run_seconds: float
    measured: bool

    @property
    def todo(self) -> int:
        return self.selected - self.stored

    @property
    def seconds(self) -> float:
        if self.todo == 0:
            return 0.0
        waves = -(-self.todo // self.workers)  # runs go out one per worker at a time
        return waves * self.run_seconds

    def to_text(self, store: str) -> str:
        head = f"campaign {self.name}: {counted(self.total, 'run')}"
        if self.selected != self.total:
            head += f" ({self.selected} with --limit)"
        head += f", {self.stored} already in {store}, {self.todo} to run"
        if self.todo == 0:
            return head
        source = "the runs stored so far" if self.measured else "the example campaign"
        return (
            f"{head}; about {format_duration(self.seconds)} on {counted(self.workers, 'worker')} "
            f"({self.run_seconds:.1f} s a run, from {source})"
        )


def plan_campaign(
    spec: CampaignSpec,
    store: str | Path,
    workers: int = 1,
    limit: int | None = None,
    max_seconds: float | None = EXPANSION_MAX_SECONDS,
    runs: Sequence[CampaignRun] | None = None,
) -> CampaignPlan:
    """Count ``spec``'s runs against ``store`` (read only; a missing store holds none);
    ``max_seconds`` is the expansion's budget (:func:`~.expansion.expand`). ``runs``:
    the runs of ``expand(spec)`` when the caller has them (then not expanded again)."""
    if workers < 1:
        raise ModelError(f"workers={workers!r} must be a positive integer")
    if runs is None:
        runs = expand(spec, max_seconds=max_seconds)
    selected = runs if limit is None else runs[:limit]
    done: set[str] = set()
    times: list[float] = []
    path = Path(store)
    if path.exists() and not (path.is_file() and path.stat().st_size == 0):
        with ResultStore(path, create=False) as db:  # refuses a directory, a bad file
            done = db.done_keys()
            keys = {r.key for r in runs}
            times = [
                float(row["wall_seconds"])
                for row in db.iter_rows(spec.name)
                if row["key"] in keys and row.get("wall_seconds")
            ]
    elif not path.parent.is_dir():
        raise ModelError(f"store {path}: directory {path.parent} does not exist")
    stored = sum(1 for r in selected if r.key in done)
    measured = bool(times)
    per_run = statistics.fmean(times) if measured else DEFAULT_RUN_SECONDS
    return CampaignPlan(spec.name, len(runs), len(selected), stored, workers, per_run, measured)
