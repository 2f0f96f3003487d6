"""Run the rows of Table I: one hybrid simulation per (trial, start cell).

Each finished run is saved as ``<out>/runs/<key>.json`` (the full
:class:`~swarmdes.sim.record.RunResult`, written atomically by ``RunResult.save``)
the moment it finishes. ``<key>`` names the row and ends with the hash of the
scenario spec (:func:`~swarmdes.experiments.store.spec_key`), so a re-run into the
same directory reuses a file only when it was produced by exactly the same spec; a
changed default, seed or backend runs again. An interrupted reproduction loses no
finished run.

Progress goes to stderr as one small text bar per trial (:class:`TextProgress`),
fed by the ``progress(t, max_t)`` callback of ``simulate``. The rows run on the
executors of :mod:`.executors`: in this process for ``jobs == 1``, else on a local
process pool whose workers send their progress back with
:func:`~swarmdes.experiments.executors.emit` and return the flat record of their run
(:func:`~swarmdes.experiments.records.flatten_run`).
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from ..des.errors import FormatError, ModelError
from ..foundation.errors import SwarmdesWarning
from ..foundation.validation import counted
from ..mission.catalogue import TableRow, trial
from .executors import Executor, Finished, InlineExecutor, LocalExecutor, emit
from .progress import TextProgress
from .records import _RECORD_KEYS, flatten_run
from .store import spec_key

__all__ = [
    "TextProgress",
    "RowTask",
    "row_task",
    "run_key",
    "table_row",
    "run_table_rows",
    "RUNS_DIR",
]

#: Sub-directory of the output directory holding one JSON file per finished run.
RUNS_DIR = "runs"
#: The fields of a results.json row taken from the run's flat record, in file order.
# (the record's keys but the violations' kinds, which results.json rows never had: one
# list of the keys, records._RECORD_KEYS)
_RUN_FIELDS = tuple(key for key in _RECORD_KEYS if key != "violation_kinds")


@dataclass(frozen=True)
class RowTask:
    """One Table I row to run: the catalogue row, its spec (as a dict) and its run file."""

    row: TableRow
    spec: dict[str, Any]
    key: str
    path: Path

    @property
    def row_id(self) -> str:
        return f"t{self.row.trial}-s{self.row.start}"


def run_key(row: TableRow, spec_dict: dict[str, Any]) -> str:
    """``t<trial>-s<start>-<backend>-<controller>-<spec hash>``: readable and exact."""
    return (
        f"t{row.trial}-s{row.start}-{spec_dict['backend']}-{spec_dict['controller']}-"
        f"{spec_key(spec_dict)}"
    )


def row_task(row: TableRow, out_dir: Path, **overrides: Any) -> RowTask:
    """The task of one row: the registered ``paper-t<trial>-s<start>`` spec with overrides."""
    from ..sim.scenario import make_spec

    try:
        spec = make_spec(f"paper-t{row.trial}-s{row.start}", **overrides)
    except TypeError as err:  # dataclasses.replace: an unknown field
        raise ModelError(f"scenario override: {err}") from None
    d = spec.to_dict()
    key = run_key(row, d)
    return RowTask(row, d, key, Path(out_dir) / RUNS_DIR / f"{key}.json")


def table_row(task: RowTask, record: dict[str, Any], out_dir: Path, reused: bool) -> dict[str, Any]:
    """The results.json row of one run from its flat record (:func:`flatten_run`).

    See :mod:`swarmdes.experiments.reproduce` for the row's meaning.
    """
    row = task.row
    paper = trial(row.trial)
    return {
        "id": task.row_id,
        "trial": row.trial,
        "estimate": list(row.estimate),
        "start": row.start,
        "paper_recoverable": paper.recoverable,
        "paper_recovery_time_s": row.paper_recovery_time_s,
        "paper_moves": (
            list(paper.paper_zone1_moves)
            if paper.paper_zone1_moves is not None and row.start == 1
            else None
        ),
        **{k: record[k] for k in _RUN_FIELDS},
        "key": task.key,
        "run_file": task.path.relative_to(out_dir).as_posix(),
        "reused": reused,
        "spec": task.spec,
    }


def _load_finished(task: RowTask) -> Any | None:
    """The saved run of ``task`` if it exists, loads, and came from the same spec."""
    from ..sim.record import RunResult

    if not task.path.is_file():
        return None
    try:
        result = RunResult.load(task.path)
    except (FormatError, ModelError, KeyError, TypeError) as err:
        # Unreadable, edited (its checksum fails) or foreign: run it again, and say so.
        warnings.warn(f"{err}; running {task.row_id} again", SwarmdesWarning, stacklevel=2)
        return None
    if spec_key(result.spec.to_dict()) != spec_key(task.spec):
        return None
    return result


# -- task side (in a worker process, or in this one for jobs == 1) ----------------------


def _run_row(task: RowTask) -> dict[str, Any]:
    """Simulate one row, save its run file, return its flat record."""
    from ..sim.hybrid import simulate
    from ..sim.scenario import ScenarioSpec

    last = [0.0]

    def progress(t: float, max_t: float) -> None:
        now = time.monotonic()
        if now - last[0] >= 0.1:
            last[0] = now
            emit((task.key, t, max_t))

    result = simulate(ScenarioSpec.from_dict(task.spec, source=task.key), progress=progress)
    result.save(task.path)  # atomic: the run counts as finished once this returns
    return flatten_run(result)


# -- driver --------------------------------------------------------------------------------


class _Board:
    """One :class:`TextProgress` per trial; rows report sim time and completion."""

    def __init__(self, tasks: Sequence[RowTask], stream: TextIO | None, enabled: bool) -> None:
        self.enabled = enabled
        self.stream = stream
        self.by_trial: dict[int, list[RowTask]] = {}
        for t in tasks:
            self.by_trial.setdefault(t.row.trial, []).append(t)
        self.partial: dict[str, float] = {}
        self.finished: dict[str, str] = {}
        self.bars: dict[int, TextProgress] = {}
        if enabled:
            for number, rows in self.by_trial.items():
                est = ",".join(map(str, rows[0].row.estimate))
                self.bars[number] = TextProgress(
                    f"trial {number} {{{est}}}", total=len(rows), stream=stream
                )

    def _note(self, number: int) -> str:
        rows = self.by_trial[number]
        done = sum(1 for t in rows if t.key in self.finished)
        parts = [f"{done}/{counted(len(rows), 'run')}"]
        parts += [self.finished[t.key] for t in rows if t.key in self.finished]
        return "  ".join(parts)

    def progress(self, key: str, t: float, max_t: float) -> None:
        if not self.enabled:
            return
        task = self._task(key)
        self.partial[key] = min(t / max_t, 0.99) if max_t > 0 else 0.0
        number = task.row.trial
        self.bars[number].update(
            self._amount(number), f"{self._note(number)}  {task.row_id} t={t:.0f}s"
        )

    def _amount(self, number: int) -> float:
        return sum(
            1.0 if x.key in self.finished else self.partial.get(x.key, 0.0)
            for x in self.by_trial[number]
        )

    def done(self, task: RowTask, row: dict[str, Any]) -> None:
        rt = row["recovery_time_s"]
        verdict = f"{rt:.1f}s" if rt is not None else ("stalled" if row["stalled"] else "FAILED")
        if row["violations"]:
            verdict += f" ({row['violations']} violations)"
        if row["reused"]:
            verdict += " (reused)"
        self.finished[task.key] = f"s{task.row.start}: {verdict}"
        if not self.enabled:
            return
        number = task.row.trial
        rows = self.by_trial[number]
        bar = self.bars[number]
        bar.done = self._amount(number)
        bar.log(f"{task.row_id} {verdict}")
        if all(t.key in self.finished for t in rows):
            self.bars[number].finish(self._note(number))
        else:
            self.bars[number].update(self._amount(number), self._note(number), force=True)

    def _task(self, key: str) -> RowTask:
        for rows in self.by_trial.values():
            for t in rows:
                if t.key == key:
                    return t
        raise KeyError(key)


def run_table_rows(
    tasks: Sequence[RowTask],
    out_dir: Path,
    jobs: int = 1,
    progress: bool = True,
    stream: TextIO | None = None,
) -> list[dict[str, Any]]:
    """Run (or reuse) every task; returns the results.json rows in the order of ``tasks``.

    Finished runs found in ``out_dir/runs`` are reused without simulating. Each new
    run is saved the moment it finishes; an exception in one run stops the
    reproduction, and Ctrl-C stops it once the runs in flight are saved: every run
    finished before stays on disk.
    """
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ModelError(f"jobs={jobs!r} must be a positive integer")
    out_dir = Path(out_dir)
    (out_dir / RUNS_DIR).mkdir(parents=True, exist_ok=True)
    board = _Board(tasks, stream, progress)
    rows: dict[str, dict[str, Any]] = {}
    todo: list[RowTask] = []
    for task in tasks:
        old = _load_finished(task)
        if old is None:
            todo.append(task)
            continue
        rows[task.key] = table_row(task, flatten_run(old), out_dir, reused=True)
        board.done(task, rows[task.key])

    def on_message(message: Any) -> None:
        board.progress(*message)

    def on_done(done: Finished[RowTask, dict[str, Any]]) -> None:
        task = done.item
        rows[task.key] = table_row(task, done.result(), out_dir, reused=False)
        board.done(task, rows[task.key])

    executor: Executor
    if jobs == 1 or len(todo) <= 1:
        executor = InlineExecutor(on_message=on_message, stream=stream)
    else:
        executor = LocalExecutor(jobs, on_message=on_message, stream=stream)
    with executor:
        executor.run(_run_row, todo, on_done)
    return [rows[t.key] for t in tasks]
