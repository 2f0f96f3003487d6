"""Reproduce Table I of the paper: every start cell of the four trials, ten drones.

:func:`reproduce` runs the rows through :mod:`.runner` (finished runs in
``<out>/runs/`` are reused) and writes ``<out>/results.json``, the input of the
report (``swarmdes.report.build.write_report``, called by the CLI: the report
layer sits above this one). The file holds:

- ``format`` (``swarmdes-reproduce/1``), ``created``, ``backend``, ``controller``,
  ``seed``, ``jobs``;
- ``rows``: one object per Table I row, in the table's order, with ``id``
  (``t<trial>-s<start>``), ``trial``, ``estimate``, ``start``,
  ``paper_recoverable``, ``paper_recovery_time_s`` (``null`` for trial 4),
  ``paper_moves`` (the zone-1 path the paper quotes, on start-1 rows that have
  one), ``recoverable``, ``reason``, ``moves`` (the lost drone's ``m_*`` events until
  ``b13``), ``recovery_time_s``, ``secondary_time_s``, ``stalled``, ``rejoined``,
  ``ok``, ``violations`` (a count) and ``violation_details``, ``lost_drone``,
  ``min_separation_m``, ``sim_seconds``, ``cpu_seconds``, ``backend``,
  ``controller``, ``seed``, ``key``, ``run_file`` (the full run, relative to the
  output directory, loadable with ``RunResult.load``), ``reused``, ``note`` (an
  explanation, or ``null``) and ``spec`` (the scenario spec that produced it);
- ``map``: the map of the trials; ``versions``: python, swarmdes, numpy,
  pybullet, casadi (``null`` when not installed);
- ``correlation``: Pearson's r between our ``recovery_time_s`` and the paper's
  over the recoverable rows that have both (``null`` below two rows or with no
  spread), and ``correlation_stats`` with r, Spearman's rho, n and the rows used,
  plus the same figures without the trial 1 start-2 row (section 4 of the design
  explains why that row cannot agree; it is reported, not tuned to);
- ``order``: per recoverable trial, the paper's and our order of start cells by
  recovery time;
- ``ok`` and ``failures``: the verdict behind the exit status.

Exit status 0 only when every row the paper calls recoverable recovered
(re-entered the OR) and rejoined with zero violations, and every row of trial 4
was found not recoverable and stalled safely (no violation).
"""

from __future__ import annotations

import math
import platform
import statistics
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from ..des.errors import ModelError
from ..foundation.validation import counted
from ..mission.catalogue import PAPER_TRIALS, TableRow, table_rows
from .runner import RUNS_DIR, row_task, run_table_rows

__all__ = [
    "ReproduceResult",
    "reproduce",
    "judge",
    "pearson",
    "spearman",
    "format_r",
    "MIN_CORRELATION_ROWS",
    "CORRELATION_DIGITS",
    "versions",
    "RESULTS_FORMAT",
    "RESULTS_FILE",
    "T1S2_NOTE",
]

RESULTS_FORMAT = "swarmdes-reproduce/1"
RESULTS_FILE = "results.json"

#: docs/design.md ("Trial 1, start 2") on the row no single strategy can match.
T1S2_NOTE = (
    "The paper's 32.5 s (faster than start 1) cannot follow from any single strategy that "
    "also gives the quoted zone-1 path m_e m_e m_s m_s: zones 1 and 2 look the same to the "
    "supervisor until b13, so the drone from zone 2 is enabled the same moves, and after "
    "m_e m_e m_s m_s it stands in zone 14, not in the OR. Having seen no b13, the supervisor "
    "goes on with the rest of its strategy{ours}, so this row takes longer than start 1. "
    'Reported side by side, not tuned to (docs/design.md, "Trial 1, start 2").'
)
_PACKAGES = ("swarmdes", "numpy", "pybullet", "casadi", "daqp")


@dataclass
class ReproduceResult:
    """What :func:`reproduce` did: the results dict, where it went, and the verdict."""

    out_dir: Path
    results_path: Path
    results: dict[str, Any]
    failures: list[str]
    ran: int
    reused: int
    seconds: float

    @property
    def ok(self) -> bool:
        return not self.failures

    @property
    def exit_status(self) -> int:
        return 0 if self.ok else 1

    @property
    def rows(self) -> list[dict[str, Any]]:
        return list(self.results["rows"])

    def to_dict(self) -> dict[str, Any]:
        """A short summary (the full data is :attr:`results`, as written to results.json)."""
        return {
            "out_dir": str(self.out_dir),
            "results": str(self.results_path),
            "ok": self.ok,
            "failures": list(self.failures),
            "ran": self.ran,
            "reused": self.reused,
            "seconds": round(self.seconds, 3),
            "correlation": self.results["correlation"],
        }

    def to_text(self, report_files: Sequence[object] = ()) -> str:
        """Table I as ``swarmdes reproduce`` prints it: one row per run, the correlation
        with the paper, what ran and what was written (``report_files``: the rendered
        report's files, written by the report layer), then the failures."""
        results = self.results
        lines = [
            f"Table I, {results['backend']}/{results['controller']}, seed {results['seed']}:",
            f"  {'trial':>5} {'estimate':<13} {'start':>5} {'paper (s)':>9} {'ours (s)':>9}  moves",
        ]
        for r in results["rows"]:
            paper = (
                "-" if r["paper_recovery_time_s"] is None else f"{r['paper_recovery_time_s']:.1f}"
            )
            if r["recovery_time_s"] is not None:
                ours = f"{r['recovery_time_s']:.1f}"
            else:
                ours = "stall" if r["stalled"] else "FAIL"
            est = "{" + ",".join(map(str, r["estimate"])) + "}"
            flag = f"  ({r['violations']} violations)" if r["violations"] else ""
            lines.append(
                f"  {r['trial']:>5} {est:<13} {r['start']:>5} {paper:>9} {ours:>9}  "
                f"{len(r['moves'])}{flag}"
            )
        stats = results["correlation_stats"]
        wo = stats["without_t1_s2"]
        line = f"  Pearson r vs the paper: {format_r(stats['pearson_r'], stats['n'])}"
        if wo["n"] != stats["n"]:
            line += f"; {format_r(wo['pearson_r'], wo['n'])} without trial 1 start 2 (its note)"
        lines.append(line)
        lines.append(
            f"  {counted(self.ran, 'run')} simulated, {self.reused} reused from {self.out_dir}/runs"
        )
        if report_files:
            shown = ", ".join(str(p) for p in report_files[:2])
            more = ", ..." if len(report_files) > 2 else ""
            lines.append(
                f"  wrote {self.results_path} and {len(report_files)} report files ({shown}{more})"
            )
        else:
            lines.append(f"  wrote {self.results_path}")
        lines.extend(f"  ! {f}" for f in self.failures)
        return "\n".join(lines)


def versions() -> dict[str, str | None]:
    """Python and package versions (``importlib.metadata``); ``None`` if not installed."""
    from importlib import metadata

    out: dict[str, str | None] = {"python": platform.python_version()}
    for name in _PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


#: Fewest pairs a correlation is reported for: any two points lie on a line, so over
#: two rows r is always -1 or +1 and says nothing.
MIN_CORRELATION_ROWS = 3
#: Digits of every correlation swarmdes shows (results.json, the CLI, the report).
CORRELATION_DIGITS = 3


def format_r(r: float | None, n: int) -> str:
    """A correlation over ``n`` rows as every output shows it: ``0.943 over 9 rows``,
    or ``none over 2 rows (...)`` saying why."""
    if r is not None:
        return f"{r:.{CORRELATION_DIGITS}f} over {n} rows"
    if n < MIN_CORRELATION_ROWS:
        return f"none over {n} rows (it needs {MIN_CORRELATION_ROWS}: any 2 points give r = ±1)"
    return f"none over {n} rows (a constant series)"


def pearson(xs: Sequence[float], ys: Sequence[float]) -> float | None:
    """Pearson's r, or ``None`` with fewer than :data:`MIN_CORRELATION_ROWS` pairs or a
    constant series."""
    if len(xs) != len(ys):
        raise ValueError("pearson: series of different lengths")
    if len(xs) < MIN_CORRELATION_ROWS:
        return None
    try:
        return float(statistics.correlation(list(xs), list(ys)))
    except statistics.StatisticsError:
        return None


def _ranks(values: Sequence[float]) -> list[float]:
    """Ranks 1..n, ties sharing the mean of their ranks."""
    order = sorted(range(len(values)), key=lambda i: values[i])
    ranks = [0.0] * len(values)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and values[order[j + 1]] == values[order[i]]:
            j += 1
        for k in range(i, j + 1):
            ranks[order[k]] = (i + j) / 2 + 1
        i = j + 1
    return ranks


def spearman(xs: Sequence[float], ys: Sequence[float]) -> float | None:
    """Spearman's rank correlation (Pearson's r of the tie-averaged ranks)."""
    if len(xs) != len(ys):
        raise ValueError("spearman: series of different lengths")
    return pearson(_ranks(xs), _ranks(ys))


def judge(rows: Sequence[dict[str, Any]]) -> list[str]:
    """Why the reproduction fails, one sentence per problem (empty: exit status 0)."""
    failures = []
    for r in rows:
        rid = r["id"]
        if r["violations"]:
            failures.append(f"{rid}: {r['violations']} violation(s)")
        if r["recoverable"] != r["paper_recoverable"]:
            word = "recoverable" if r["recoverable"] else "not recoverable"
            failures.append(f"{rid}: found {word}, the paper says the opposite")
        if r["paper_recoverable"]:
            if r["recovery_time_s"] is None:
                failures.append(f"{rid}: did not re-enter the OR")
            elif not r["rejoined"]:
                failures.append(f"{rid}: re-entered the OR but did not rejoin the swarm")
        elif not r["stalled"]:
            failures.append(f"{rid}: not recoverable but did not stall safely")
    return failures


def _correlations(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    def block(selected: list[dict[str, Any]]) -> dict[str, Any]:
        ours = [float(r["recovery_time_s"]) for r in selected]
        paper = [float(r["paper_recovery_time_s"]) for r in selected]
        return {
            "pearson_r": _round(pearson(ours, paper)),
            "spearman_rho": _round(spearman(ours, paper)),
            "n": len(selected),
            "rows": [r["id"] for r in selected],
        }

    used = [
        r
        for r in rows
        if r["paper_recoverable"]
        and r["recovery_time_s"] is not None
        and r["paper_recovery_time_s"] is not None
    ]
    stats = block(used)
    stats["without_t1_s2"] = block([r for r in used if r["id"] != "t1-s2"])
    stats["without_t1_s2"]["why"] = "docs/design.md, Trial 1, start 2 (see the row's note)"
    return stats


def _round(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else round(x, CORRELATION_DIGITS)


def _orders(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for t in PAPER_TRIALS:
        if not t.recoverable:
            continue
        mine = [r for r in rows if r["trial"] == t.number]
        if not mine or any(r["recovery_time_s"] is None for r in mine):
            continue
        paper = [z for z, _ in sorted(t.paper_times.items(), key=lambda kv: kv[1])]
        ours = [r["start"] for r in sorted(mine, key=lambda r: r["recovery_time_s"])]
        if sorted(paper) != sorted(ours):
            continue
        out[str(t.number)] = {"paper": paper, "ours": ours, "same": paper == ours}
    return out


def _note(row: dict[str, Any]) -> str | None:
    if row["id"] != "t1-s2":
        return None
    ours = f" (ours: {' '.join(row['moves'])})" if row["moves"] else ""
    return T1S2_NOTE.format(ours=ours)


def _select_rows(trials: Sequence[int] | None) -> list[TableRow]:
    rows = table_rows()
    if trials is None:
        return rows
    known = sorted({r.trial for r in rows})
    for n in trials:
        if n not in known:
            raise ModelError(
                f"trial {n!r} is not in the paper's catalogue ({', '.join(map(str, known))})"
            )
    return [r for r in rows if r.trial in set(trials)]


def reproduce(
    out_dir: str | Path = "swarmdes-report",
    backend: str = "pybullet",
    seed: int = 0,
    jobs: int = 1,
    controller: str = "mpc",
    trials: Sequence[int] | None = None,
    progress: bool = True,
    stream: TextIO | None = None,
    overrides: Mapping[str, Any] | None = None,
) -> ReproduceResult:
    """Run Table I into ``out_dir`` and write ``results.json``; see the module docstring.

    ``backend``, ``controller`` and ``seed`` (it picks the lost drone) apply to every
    row; ``overrides`` are further ScenarioSpec fields (e.g. ``max_time_s``), and are
    recorded in each row's spec. ``trials`` limits the run to some trial numbers.
    Every spec is built, and so validated, before the first run starts.
    """
    t0 = time.perf_counter()
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ModelError(f"--out {out}: exists and is not a directory")
    selected = _select_rows(trials)
    extra = dict(overrides or {})
    for key in ("backend", "controller", "seed", "name", "estimate", "start"):
        if key in extra:
            raise ModelError(f"overrides: {key!r} is fixed by the reproduction")
    tasks = [
        row_task(r, out, backend=backend, controller=controller, seed=seed, **extra)
        for r in selected
    ]
    rows = run_table_rows(
        tasks,
        out,
        jobs=jobs,
        progress=progress,
        stream=stream if stream is not None else sys.stderr,
    )
    for r in rows:
        r["note"] = _note(r)
    reused = sum(1 for r in rows if r["reused"])
    failures = judge(rows)
    stats = _correlations(rows)
    results: dict[str, Any] = {
        "format": RESULTS_FORMAT,
        "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "paper": "Table I (recovery performance across simulation trials)",
        "backend": backend,
        "controller": controller,
        "seed": seed,
        "jobs": jobs,
        "runs_dir": RUNS_DIR,
        "map": rows[0]["spec"]["map"] if rows else None,
        "rows": rows,
        "correlation": stats["pearson_r"],
        "correlation_stats": stats,
        "order": _orders(rows),
        "versions": versions(),
        "platform": platform.platform(),
        "ok": not failures,
        "failures": failures,
    }
    from ..foundation.fileio import atomic_write_json

    path = out / RESULTS_FILE
    atomic_write_json(path, results, indent=2)  # strict: a NaN is an error, not a file
    return ReproduceResult(
        out, path, results, failures, len(rows) - reused, reused, time.perf_counter() - t0
    )
