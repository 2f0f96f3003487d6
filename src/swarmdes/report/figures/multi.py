"""The figures of a study of several lost drones (docs/multi.md, "Study").

* :func:`lost_count_figure`: per number k of drones lost at once, the recovery time
  of every lost drone (box plot), the rejoin rate of the recoverable drones and the
  stall rate of the others, and the distribution of each run's least separation, in
  the ellipsoid ratio (limit 1) and in metres (the horizontal semi-axis marked);
* :func:`concurrent_figure`: one run with several drones recovering at once: their
  paths over the map, when each was in PRIMARY and SECONDARY recovery, and the least
  separation ratio of any pair over time, with the limit.

The numbers come from the experiments layer
(:mod:`swarmdes.experiments.lost_summary`); this module only draws, through
:mod:`swarmdes.foundation.plotting`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ...foundation.plotting import new_figure
from ._style import COLOURS, hide_axes, quatrefoil, run_geometry
from .map import draw_map

if TYPE_CHECKING:
    from ...sim.record import LostOutcome, RunResult

__all__ = ["lost_count_figure", "concurrent_figure", "recovering_together"]

#: One colour per lost drone (Paul Tol's "bright" qualitative scheme).
_DRONE_COLOURS = ("#4477aa", "#ee6677", "#228833", "#ccbb44", "#66ccee", "#aa3377", "#bbbbbb")
_LIMIT = "#b5473a"


def _save(fig: Any, out_stem: Path) -> list[Path]:
    path = Path(out_stem).with_suffix(".png")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130, facecolor="white", bbox_inches="tight")
    return [path]


def _box(ax: Any, groups: Sequence[Sequence[float]], labels: Sequence[str]) -> None:
    kept = [(lab, list(g)) for lab, g in zip(labels, groups, strict=True) if g]
    if not kept:
        ax.text(0.5, 0.5, "no data", ha="center", va="center", transform=ax.transAxes)
        return
    pos = [labels.index(lab) + 1 for lab, _ in kept]
    ax.boxplot(
        [g for _, g in kept],
        positions=pos,
        widths=0.55,
        flierprops={"markersize": 3, "markeredgecolor": "#666666"},
        medianprops={"color": "black"},
    )
    ax.set_xticks(range(1, len(labels) + 1), labels)
    ax.set_xlim(0.4, len(labels) + 0.6)


def lost_count_figure(
    name: str, per_k: Sequence[Mapping[str, Any]], sample: Mapping[str, Any], out_stem: Path
) -> list[Path]:
    """Write ``<out_stem>.png``: the four per-k panels of a campaign.

    ``per_k`` is the campaign summary's ``by_lost_count`` and ``sample`` its
    :func:`~swarmdes.experiments.lost_summary.lost_samples`.
    """
    ks = [int(k) for k in sample["k"]]
    labels = [str(k) for k in ks]
    fig = new_figure(10.0, 6.4)
    (a1, a2), (a3, a4) = fig.subplots(2, 2)
    _box(a1, [s["recovery_time_s"] for s in sample["per_k"]], labels)
    a1.set_xlabel("drones lost at once (k)")
    a1.set_ylabel("recovery time (s)")
    a1.set_title("recovery time of each lost drone", fontsize=10)

    by_k = {int(t["k"]): t for t in per_k}
    x = list(range(len(ks)))
    rejoin = [100 * (by_k[k]["rejoin_rate"] or 0.0) for k in ks]
    stall = [100 * (by_k[k]["stall_rate"] or 0.0) for k in ks]
    bars1 = a2.bar(
        [i - 0.2 for i in x], rejoin, 0.4, color="#228833", label="recoverable: rejoined"
    )
    bars2 = a2.bar(
        [i + 0.2 for i in x], stall, 0.4, color="#777777", label="not recoverable: stalled"
    )
    for bars, key, den in (
        (bars1, "rejoined", "recoverable"),
        (bars2, "stalled", "not_recoverable"),
    ):
        for bar, k in zip(bars, ks, strict=True):
            t = by_k[k]
            # inside the bar, upright: two counts of three digits side by side do not
            # fit above a pair of bars
            a2.text(
                bar.get_x() + bar.get_width() / 2,
                max(bar.get_height(), 0.0) / 2
                if bar.get_height() >= 40
                else bar.get_height() + 1.5,
                f"{t[key]}/{t[den]}",
                ha="center",
                va="center" if bar.get_height() >= 40 else "bottom",
                rotation=90,
                color="white" if bar.get_height() >= 40 else "black",
                fontsize=7,
            )
    a2.set_xticks(x, labels)
    a2.set_ylim(0, 135)
    a2.set_xlabel("drones lost at once (k)")
    a2.set_ylabel("lost drones (%)")
    a2.set_title("rejoin and stall rates", fontsize=10)
    a2.legend(fontsize=7, loc="upper center", ncol=2, frameon=False)

    _box(a3, [s["min_separation_ratio"] for s in sample["per_k"]], labels)
    a3.axhline(1.0, color=_LIMIT, linestyle="--", linewidth=1.2)
    a3.text(0.45, 1.0, " limit: ratio 1", color=_LIMIT, fontsize=7, va="bottom")
    lo = min([1.0] + [v for s in sample["per_k"] for v in s["min_separation_ratio"]])
    a3.set_ylim(min(0.9, lo - 0.05), None)
    a3.set_xlabel("drones lost at once (k)")
    a3.set_ylabel("least separation ratio of a run")
    a3.set_title("minimum separation (ellipsoid metric)", fontsize=10)

    horizontal = float(sample["separation_horizontal_m"])
    _box(a4, [s["min_separation_m"] for s in sample["per_k"]], labels)
    a4.axhline(horizontal, color=_LIMIT, linestyle="--", linewidth=1.2)
    a4.text(
        0.45,
        horizontal,
        f" horizontal semi-axis {horizontal:g} m",
        color=_LIMIT,
        fontsize=7,
        va="bottom",
    )
    a4.set_ylim(0, None)
    a4.set_xlabel("drones lost at once (k)")
    a4.set_ylabel("least distance of a run (m)")
    a4.set_title("minimum separation (Euclidean)", fontsize=10)
    runs = sum(int(by_k[k]["runs"]) for k in ks)
    fig.suptitle(f"{name}: {runs} runs, per number of drones lost at once", fontsize=11)
    fig.tight_layout()
    return _save(fig, out_stem)


def recovering_together(run: RunResult) -> list[LostOutcome]:
    """The largest set of the run's lost drones in primary recovery at one instant
    (each between leaving its start zone and re-entering the OR)."""
    spans = [
        (x.t_leave_s, x.t_reentry_s, x)
        for x in run.lost
        if x.t_leave_s is not None and x.t_reentry_s is not None
    ]
    best: list[LostOutcome] = []
    for t0, _, _ in spans:
        now = [x for a, b, x in spans if a <= t0 <= b]
        if len(now) > len(best):
            best = now
    return best


def _pair_ratio(run: RunResult) -> tuple[list[float], list[float]]:
    """The least separation ratio of any pair at every sample of ``run``."""
    a = run.spec.separation_horizontal_m
    c = run.spec.separation_vertical_m
    ts, rs = [], []
    for t, frame in zip(run.times, run.positions, strict=False):
        best = math.inf
        for i in range(len(frame)):
            xi, yi, zi = frame[i]
            for j in range(i + 1, len(frame)):
                xj, yj, zj = frame[j]
                r = math.sqrt(((xi - xj) / a) ** 2 + ((yi - yj) / a) ** 2 + ((zi - zj) / c) ** 2)
                best = min(best, r)
        ts.append(t)
        rs.append(best)
    return ts, rs


def concurrent_figure(run: RunResult, out_stem: Path, title: str | None = None) -> list[Path]:
    """Write ``<out_stem>.png``: a run with several drones recovering at once.

    Left, the map with every lost drone's path from its start cell (where its fault
    put it; a quatrefoil) to rejoining (solid in primary recovery, dotted after
    re-entering the OR);
    right, each lost drone's PRIMARY and SECONDARY intervals, and the least
    separation ratio of any pair of the swarm over time with the limit 1.
    """
    from matplotlib.gridspec import GridSpec

    geom = run_geometry(run)
    fig = new_figure(10.5, 5.0)
    grid = GridSpec(2, 2, figure=fig, width_ratios=[1.0, 1.15], height_ratios=[1.0, 1.0])
    ax = fig.add_subplot(grid[:, 0])
    draw_map(
        ax, geom, number_size=7, subzone_labels=False, faded=True, nfz_band=0.22 * geom.zone_size
    )
    times = run.times
    for n, x in enumerate(run.lost):
        colour = _DRONE_COLOURS[n % len(_DRONE_COLOURS)]
        # drones flying the same strategy share their path: later ones are drawn
        # thinner on top, so that every one stays visible
        width = max(0.9, 3.4 - 0.8 * n)
        end = x.t_rejoin_s if x.t_rejoin_s is not None else (times[-1] if times else 0.0)
        split = x.t_reentry_s if x.t_reentry_s is not None else end
        # At its fault a drone is relocated to its start cell (the desynchronization):
        # its path begins at the first sample there.
        placed = next(
            (
                t
                for t, f in zip(times, run.positions, strict=False)
                if t >= x.fault_time_s and geom.zone_at(f[x.drone][0], f[x.drone][1]) == x.start
            ),
            x.fault_time_s,
        )
        pri = [
            (f[x.drone][0], f[x.drone][1])
            for t, f in zip(times, run.positions, strict=False)
            if placed <= t <= split
        ]
        sec = [
            (f[x.drone][0], f[x.drone][1])
            for t, f in zip(times, run.positions, strict=False)
            if split <= t <= end
        ]
        label = f"drone {x.drone}: {{{','.join(map(str, x.estimate))}}} from {x.start}"
        if not x.recoverable:
            label += " (stalls)"
        if pri:
            ax.plot(
                [p[0] for p in pri],
                [p[1] for p in pri],
                color=colour,
                lw=width,
                zorder=6 + 0.01 * n,
                label=label,
            )
            ax.scatter(
                [pri[0][0]],
                [pri[0][1]],
                marker=quatrefoil(),
                s=110,
                color=colour,
                zorder=8,
                linewidths=0,
            )
        if len(sec) > 1:
            ax.plot(
                [p[0] for p in sec], [p[1] for p in sec], color=colour, lw=1.2, ls=":", zorder=6
            )
    hide_axes(ax)
    ax.legend(fontsize=6.5, loc="upper center", bbox_to_anchor=(0.5, -0.01), ncol=1, frameon=False)

    a1 = fig.add_subplot(grid[0, 1])
    for n, x in enumerate(run.lost):
        colour = _DRONE_COLOURS[n % len(_DRONE_COLOURS)]
        if x.t_leave_s is not None and x.t_reentry_s is not None:
            a1.barh(n, x.t_reentry_s - x.t_leave_s, left=x.t_leave_s, color=colour, height=0.6)
            if x.t_rejoin_s is not None:
                a1.barh(
                    n,
                    x.t_rejoin_s - x.t_reentry_s,
                    left=x.t_reentry_s,
                    color=colour,
                    alpha=0.35,
                    height=0.6,
                )
        elif not x.recoverable:
            t_end = times[-1] if times else x.fault_time_s
            a1.barh(
                n, t_end - x.fault_time_s, left=x.fault_time_s, color=COLOURS["grid"], height=0.3
            )
        a1.plot([x.fault_time_s], [n], marker="v", color="black", markersize=4)
    a1.set_yticks(range(len(run.lost)), [f"drone {x.drone}" for x in run.lost], fontsize=7)
    a1.invert_yaxis()
    a1.set_xlabel("time (s)")
    a1.set_title("primary (solid) and secondary (light) recovery; ▼ fault", fontsize=9)

    a2 = fig.add_subplot(grid[1, 1], sharex=a1)
    ts, rs = _pair_ratio(run)
    a2.plot(ts, rs, color="#4477aa", lw=1.0)
    a2.axhline(1.0, color=_LIMIT, ls="--", lw=1.2)
    a2.text(ts[0] if ts else 0.0, 1.0, " limit", color=_LIMIT, fontsize=7, va="bottom")
    a2.set_ylim(0, max(4.0, 1.2))
    a2.set_xlabel("time (s)")
    a2.set_ylabel("least pair ratio")
    least = min(rs) if rs else math.inf
    a2.set_title(f"least separation ratio of any pair (run minimum {least:.2f})", fontsize=9)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return _save(fig, out_stem)
