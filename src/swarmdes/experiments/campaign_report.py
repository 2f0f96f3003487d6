"""Summaries of a campaign store: success rates, recovery-time distributions, failures.

:func:`summarize` reads a store (:mod:`.store`) and returns plain data, per
campaign: how many planned runs are stored, the counts of ``ok`` / ``failed`` /
``error`` runs and the success rate (a run succeeds when it recovered and rejoined
with no violation, or, not recoverable, stalled safely; see ``RunResult.ok``), the
rate of re-entry among the runs found recoverable, the distribution of the
recovery and secondary times, the success rate and recovery times per value of
every swept axis (an axis with a single value is not a comparison and is left
out), and every failure with its reason and its full scenario spec, so that it can
be re-run with ``swarmdes simulate --spec``.

:func:`format_summary` gives a summary as Markdown and :func:`recovery_time_samples`
the recovery times its figures plot. The report layer writes the files and draws
the figures (:func:`swarmdes.report.campaign.write_campaign_report`).

A campaign of several lost drones (a ``lost_count`` axis) also gets ``by_lost_count``
(per k: rejoin and stall rates, recovery times of every lost drone, least separation)
and ``checks`` (the study's claims, :mod:`.lost_summary`); its ``lost_count``,
``lost_draw`` and ``losses`` axes are shown there, not as axis tables.
"""

from __future__ import annotations

import json
import math
import statistics
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..foundation.errors import ModelError
from ..foundation.validation import counted
from .lost_summary import by_lost_count, lost_samples, study_checks
from .store import ResultStore

__all__ = [
    "summarize",
    "distribution",
    "format_summary",
    "recovery_time_samples",
    "lost_count_samples",
]

#: Axes of a several-lost-drones campaign summarized per k instead of as axis tables.
_LOST_AXES = ("lost_count", "lost_draw", "losses")

#: The order axes are shown in (others follow by name).
_AXIS_ORDER = (
    "map",
    "estimate",
    "estimate_size",
    "start",
    "lost_drone",
    "fault_time_s",
    "seed",
    "backend",
    "controller",
)


def distribution(values: Sequence[float]) -> dict[str, Any]:
    """n, mean, standard deviation, min, quartiles, 90th percentile and max of ``values``.

    Quantiles interpolate linearly between order statistics (the "inclusive" method
    of :func:`statistics.quantiles`); an empty input gives ``{"n": 0}``.
    """
    xs = sorted(float(v) for v in values)
    if not xs:
        return {"n": 0}

    def q(p: float) -> float:
        pos = p * (len(xs) - 1)
        lo = math.floor(pos)
        hi = min(lo + 1, len(xs) - 1)
        return xs[lo] + (xs[hi] - xs[lo]) * (pos - lo)

    out = {
        "n": len(xs),
        "mean": statistics.fmean(xs),
        "stdev": statistics.stdev(xs) if len(xs) > 1 else 0.0,
        "min": xs[0],
        "p25": q(0.25),
        "median": q(0.5),
        "p75": q(0.75),
        "p90": q(0.9),
        "max": xs[-1],
    }
    return {k: (round(v, 4) if isinstance(v, float) else v) for k, v in out.items()}


def _rate(num: int, den: int) -> float | None:
    return round(num / den, 4) if den else None


def _axis_order(name: str) -> tuple[int, str]:
    return (_AXIS_ORDER.index(name) if name in _AXIS_ORDER else len(_AXIS_ORDER), name)


def _axis_key(value: Any) -> tuple[int, Any]:
    # Numbers sort numerically, everything else as text, numbers first.
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return (0, value)
    return (1, str(value))


def _campaign_summary(name: str, planned: int, rows: list[dict[str, Any]]) -> dict[str, Any]:
    status = {"ok": 0, "failed": 0, "error": 0}
    for r in rows:
        status[r["status"]] = status.get(r["status"], 0) + 1
    recoverable = [r for r in rows if r["recoverable"]]
    reentered = [r for r in recoverable if r["recovery_time_s"] is not None]
    axes: dict[str, list[dict[str, Any]]] = {}
    names = sorted({k for r in rows for k in r["axes"] if k not in _LOST_AXES}, key=_axis_order)
    for axis in names:
        groups: dict[Any, list[dict[str, Any]]] = {}
        for r in rows:
            groups.setdefault(r["axes"].get(axis), []).append(r)
        if len(groups) < 2:
            continue
        table = []
        for value in sorted(groups, key=_axis_key):
            g = groups[value]
            ok = sum(1 for r in g if r["status"] == "ok")
            times = [r["recovery_time_s"] for r in g if r["recovery_time_s"] is not None]
            table.append(
                {
                    "value": value,
                    "runs": len(g),
                    "ok": ok,
                    "success_rate": _rate(ok, len(g)),
                    "recoverable": sum(1 for r in g if r["recoverable"]),
                    "recovery_time_s": distribution(times),
                }
            )
        axes[axis] = table
    failures = [
        {
            "key": r["key"],
            "idx": r["idx"],
            "name": r["name"],
            "status": r["status"],
            "reason": r["error"] if r["status"] == "error" else r["reason"],
            "violations": r["violations"],
            "violation_kinds": r["violation_kinds"],
            "axes": r["axes"],
            "spec": r["spec"],
        }
        for r in rows
        if r["status"] != "ok"
    ]
    per_k = by_lost_count(rows, distribution)
    extra: dict[str, Any] = {}
    if per_k:
        extra = {"by_lost_count": per_k, "checks": study_checks(rows)}
    return {
        **extra,
        "name": name,
        "planned": planned,
        "stored": len(rows),
        "missing": max(planned - len(rows), 0),
        "status": status,
        "success_rate": _rate(status["ok"], len(rows)),
        "recoverable_runs": len(recoverable),
        "reentry_rate": _rate(len(reentered), len(recoverable)),
        "recovery_time_s": distribution([r["recovery_time_s"] for r in reentered]),
        "secondary_time_s": distribution(
            [r["secondary_time_s"] for r in rows if r["secondary_time_s"] is not None]
        ),
        "cpu_seconds": round(sum(r["cpu_seconds"] or 0.0 for r in rows), 3),
        "axes": axes,
        "failures": failures,
    }


def summarize(store: str | Path, campaign: str | None = None) -> dict[str, Any]:
    """The summary of every campaign in ``store`` (or only ``campaign``); see the module."""
    with ResultStore(store, create=False) as db:
        known = db.campaigns()
        if campaign is not None:
            known = [c for c in known if c["name"] == campaign]
            if not known:
                names = ", ".join(c["name"] for c in db.campaigns()) or "none"
                raise ModelError(f"store {store}: no campaign {campaign!r} (campaigns: {names})")
        out = []
        for c in known:
            summary = _campaign_summary(c["name"], c["runs"], db.campaign_rows(c["name"]))
            summary["spec"] = json.loads(c["spec"])  # the campaign that produced it
            out.append(summary)
        meta = db.meta()
    return {"store": str(store), "schema_version": int(meta["schema_version"]), "campaigns": out}


def _fmt_time(d: dict[str, Any]) -> str:
    if not d.get("n"):
        return "-"
    return (
        f"median {d['median']:.1f} s (p25 {d['p25']:.1f}, p75 {d['p75']:.1f}, "
        f"max {d['max']:.1f}; n={d['n']})"
    )


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.1f}%"


def format_summary(
    summary: dict[str, Any], max_failures: int = 20, embed_spec: bool = False
) -> str:
    """Markdown text of a summary (what ``swarmdes campaign-report`` prints); with
    ``embed_spec`` each campaign ends with the full spec that produced it."""
    lines: list[str] = []
    if not summary["campaigns"]:
        return f"store {summary['store']}: no campaign\n"
    for c in summary["campaigns"]:
        st = c["status"]
        lines += [
            f"## Campaign {c['name']}",
            "",
            f"- runs stored: {c['stored']} of {c['planned']} planned"
            + (f" ({c['missing']} not run yet)" if c["missing"] else ""),
            f"- success: {st['ok']} ok, {st['failed']} failed, {counted(st['error'], 'error')} "
            f"({_pct(c['success_rate'])})",
            f"- re-entered the OR: {_pct(c['reentry_rate'])} of the "
            f"{counted(c['recoverable_runs'], 'recoverable run')}",
            f"- recovery time: {_fmt_time(c['recovery_time_s'])}",
            f"- secondary time: {_fmt_time(c['secondary_time_s'])}",
            "",
        ]
        if "by_lost_count" in c:
            lines += _lost_lines(c)
        for axis, table in c["axes"].items():
            lines += [
                f"### by {axis}",
                "",
                "| value | runs | ok | success | recovery time |",
                "|---|---:|---:|---:|---|",
            ]
            for t in table:
                lines.append(
                    f"| {t['value']} | {t['runs']} | {t['ok']} | "
                    f"{_pct(t['success_rate'])} | {_fmt_time(t['recovery_time_s'])} |"
                )
            lines.append("")
        if c["failures"]:
            lines += [f"### failures ({len(c['failures'])})", ""]
            for f in c["failures"][:max_failures]:
                axes = " ".join(f"{k}={f['axes'][k]}" for k in sorted(f["axes"], key=_axis_order))
                lines.append(
                    f"- run {f['idx']} [{f['status']}] key {f['key']}: {f['reason']} ({axes})"
                )
            if len(c["failures"]) > max_failures:
                lines.append(
                    f"- ... {len(c['failures']) - max_failures} more in summary.json "
                    "(each with its full spec)"
                )
            lines.append("")
        if embed_spec and c.get("spec") is not None:
            lines += [
                "### the campaign spec (as stored, defaults filled in)",
                "",
                "```json",
                json.dumps(c["spec"], indent=2, sort_keys=True, allow_nan=False),
                "```",
                "",
            ]
    return "\n".join(lines).rstrip() + "\n"


def _lost_lines(c: dict[str, Any]) -> list[str]:
    """The per-k table and the study's checks of a several-lost-drones campaign."""
    lines = [
        "### by number of lost drones",
        "",
        "| k | runs | ok | rejoined | stalled | moves = recover alone | recovery time "
        "| min separation | sep. violations | unsafe entries |",
        "|---:|---:|---:|---|---|---|---|---|---:|---:|",
    ]
    for t in c["by_lost_count"]:
        sep, ratio = t["min_separation_m"], t["min_separation_ratio"]
        sep_text = "-"
        if sep.get("n"):
            sep_text = (
                f"least {sep['min']:.3f} m, median {sep['median']:.3f} m; "
                f"ratio least {ratio.get('min', float('nan')):.3f}"
            )
        lines.append(
            f"| {t['k']} | {t['runs']} | {t['ok']} | {t['rejoined']}/{t['recoverable']} "
            f"({_pct(t['rejoin_rate'])}) | {t['stalled']}/{t['not_recoverable']} "
            f"({_pct(t['stall_rate'])}) | {t['moves_alone']}/{t['lost_drones']} | "
            f"{_fmt_time(t['recovery_time_s'])} | {sep_text} | "
            f"{t['separation_violations']} | {t['unsafe_entries']} |"
        )
    lines += ["", "### the study's checks", ""]
    checks = c["checks"]
    lines.append(f"- finished runs: {checks['runs']} ({counted(checks['errors'], 'error')})")
    for key, text in (
        ("moves_equal_recover_alone", "every lost drone's moves equal `swarmdes recover` alone"),
        ("zero_separation_violations", "zero separation violations (avoidance on)"),
        ("zero_unsafe_zone_entries", "zero unsafe-zone entries (avoidance on)"),
        ("recoverable_rejoin", "every recoverable drone rejoins"),
        ("not_recoverable_stall", "every non-recoverable drone stalls"),
    ):
        ch = checks[key]
        verdict = "holds" if ch["holds"] else "FAILS in " + ", ".join(ch["counter"])
        lines.append(f"- {text}: {verdict} ({ch['checked']} checked)")
    lines.append("")
    return lines


def lost_count_samples(store: str | Path, summary: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """Per campaign of ``summary`` with a ``lost_count`` axis: the values of its per-k
    figures (:func:`.lost_summary.lost_samples`) and, under ``"concurrent"``, the
    specs of the candidate runs for the several-recovering-at-once figure, best first."""
    from .lost_summary import pick_concurrent, run_name

    out: dict[str, dict[str, Any]] = {}
    with ResultStore(store, create=False) as db:
        for c in summary["campaigns"]:
            if "by_lost_count" not in c:
                continue
            rows = db.campaign_rows(c["name"])
            sample = lost_samples(rows)
            sample["concurrent"] = [
                (run_name({**r, "campaign": c["name"]}), r["spec"])
                for r in pick_concurrent(rows)[:5]
            ]
            out[c["name"]] = sample
    return out


def recovery_time_samples(store: str | Path, summary: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """The recovery times behind the campaign figures, per campaign of ``summary``.

    ``{name: {"recovery_time_s": [...], "by_axis": {axis: [[...], ...]}}}``: the
    recovery times of every stored run that re-entered the OR, and for every compared
    axis of the summary one list per value, in the order of ``summary``'s axis table.
    """
    out: dict[str, dict[str, Any]] = {}
    with ResultStore(store, create=False) as db:
        for c in summary["campaigns"]:
            rows = db.campaign_rows(c["name"])
            by_axis = {
                axis: [
                    [
                        r["recovery_time_s"]
                        for r in rows
                        if r["axes"].get(axis) == t["value"] and r["recovery_time_s"] is not None
                    ]
                    for t in table
                ]
                for axis, table in c["axes"].items()
            }
            out[c["name"]] = {
                "recovery_time_s": [
                    r["recovery_time_s"] for r in rows if r["recovery_time_s"] is not None
                ],
                "by_axis": by_axis,
            }
    return out
