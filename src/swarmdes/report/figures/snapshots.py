"""The paper's Fig. "Time-indexed snapshots of the secondary recovery": the lost
drone's return to the OR and its rejoining the swarm, in four panels."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ...foundation.plotting import new_figure
from ._print import DOUBLE_COLUMN_IN, MIN_FONT_PT, is_single, save_print
from ._style import COLOURS, at_time, hide_axes, quatrefoil, run_geometry
from .map import draw_map

if TYPE_CHECKING:
    from ...sim.record import RunResult

__all__ = ["PAPER_SNAPSHOT_RUN", "PAPER_SNAPSHOT_TIMES", "snapshot_times", "snapshots_figure"]

#: The paper's snapshot figure shows a secondary recovery at t = 0, 5, 16 and 20 s.
#: Read on absolute time (seconds since the run started) they fit its trial 2
#: start 11 row, whose recovery time is 16.4 s: re-entry near 16 s, rejoin near 20 s.
PAPER_SNAPSHOT_TIMES: tuple[float, ...] = (0.0, 5.0, 16.0, 20.0)
#: (estimate, start) of that row.
PAPER_SNAPSHOT_RUN: tuple[tuple[int, ...], int] = ((1, 6, 11), 11)


def snapshot_times(run: RunResult) -> list[float]:
    """Four times: re-entry, +1/3 and +2/3 of the secondary recovery, rejoin."""
    if run.t_reentry_s is None:
        raise ValueError(f"run {run.spec.name} never re-entered the OR; no secondary recovery")
    t0 = run.t_reentry_s
    t1 = run.t_rejoin_s if run.t_rejoin_s is not None else (run.times[-1] if run.times else t0)
    return [t0, t0 + (t1 - t0) / 3, t0 + 2 * (t1 - t0) / 3, t1]


def _view(run: RunResult, t_end: float) -> tuple[float, float, float, float]:
    """The window of every panel: the OR and the lost drone's path up to ``t_end``."""
    geom = run_geometry(run)
    s = geom.zone_size
    cx, cy = geom.centre(run.spec.map.or_zone)
    x0, x1, y0, y1 = cx - s / 2, cx + s / 2, cy - s / 2, cy + s / 2
    for t, frame in zip(run.times, run.positions, strict=False):
        if t > t_end + 1e-9:
            break
        x, y = frame[run.lost_drone][0], frame[run.lost_drone][1]
        x0, x1, y0, y1 = min(x0, x), max(x1, x), min(y0, y), max(y1, y)
    # whole zones, so every zone in view shows its number
    import math

    x0, y0 = math.floor(x0 / s + 1e-6) * s, math.floor(y0 / s + 1e-6) * s
    x1, y1 = math.ceil(x1 / s - 1e-6) * s, math.ceil(y1 / s - 1e-6) * s
    pad = 0.03 * s
    return x0 - pad, x1 + pad, y0 - pad, y1 + pad


#: Height of the label strips above and below the map of a panel, in points: the OR's
#: sub-zone letters and its number are written there, where no drone flies.
_STRIP_PT = 1.45 * MIN_FONT_PT


def _label_or(ax: Any, run: RunResult, top: float, bottom: float) -> None:
    """The OR's labels outside the zone: ``A  13  B`` over its north edge (at the
    sub-zones' centres, the number between them), ``D  C`` under its south edge."""
    geom = run_geometry(run)
    cx, _cy = geom.centre(run.spec.map.or_zone)
    q = geom.zone_size / 4
    style = {"ha": "center", "va": "center", "fontsize": MIN_FONT_PT, "zorder": 8}
    for text, x, y in (("A", cx - q, top), ("B", cx + q, top), ("D", cx - q, bottom)):
        ax.text(x, y, text, fontweight="bold", color="#2f6b2f", **style)
    ax.text(cx + q, bottom, "C", fontweight="bold", color="#2f6b2f", **style)
    ax.text(cx, top, str(run.spec.map.or_zone), color="#333333", **style)


def _or_box(run: RunResult) -> tuple[float, float, float, float]:
    geom = run_geometry(run)
    cx, cy = geom.centre(run.spec.map.or_zone)
    h = geom.zone_size / 2
    return cx - h, cy - h, cx + h, cy + h


def _mode_at(run: RunResult, t: float) -> str:
    mode = "NOMINAL"
    for e in run.events:
        if e.t > t + 1e-9:
            break
        if e.drone == run.lost_drone:
            mode = e.mode
    return mode


def snapshots_figure(
    run: RunResult,
    out_stem: str | Path,
    times: Sequence[float] | None = None,
    trail_s: float = 6.0,
    *,
    width_in: float = DOUBLE_COLUMN_IN,
) -> list[Path]:
    """Time-indexed snapshots of the secondary recovery (the paper's last figure).

    Each panel shows the OR and the lost drone's way to it: the swarm (black
    quatrefoils), the lost drone (red quatrefoil, drawn on top with a white rim) with
    its last ``trail_s`` seconds of path, and the circle within which the swarm
    counts as near (``swarm_range_m``, around the centroid of the other drones).
    ``times`` are seconds since the run started (default :func:`snapshot_times`).
    Four panels in a row at double-column width, two by two at single-column width.
    The OR's sub-zone letters and its number stand in strips over and under the map
    (``A 13 B`` north, ``D C`` south), where no drone covers them; drone icons are
    0.8 of the formation spacing wide, so the formation keeps its real extent (the
    lost drone 1.7).
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle, Rectangle

    geom = run_geometry(run)
    times = list(times) if times is not None else snapshot_times(run)
    spec = run.spec
    vx0, vx1, vy0, vy1 = _view(run, max(times))
    qf = quatrefoil()
    single = is_single(width_in)
    cols = 2 if single and len(times) > 2 else len(times)
    rows = -(-len(times) // cols)
    gap, margin = 0.06, 0.02
    panel_w = (width_in - 2 * margin - gap * (cols - 1)) / cols
    pts_per_m = panel_w * 72.0 / (vx1 - vx0)
    # the label strips above and below the map (the OR's letters and number)
    strip = _STRIP_PT / pts_per_m
    _or_x0, or_y0, _or_x1, or_y1 = _or_box(run)
    my0, my1 = vy0, vy1  # the map part of the view
    vy0, vy1 = min(vy0, or_y0 - strip), max(vy1, or_y1 + strip)
    aspect = (vy1 - vy0) / (vx1 - vx0)
    panel_h = panel_w * aspect
    # drone icons 0.8 of the formation spacing wide (the lost drone 1.7, to stand out), as
    # on the map: the swarm keeps its real extent and leaves room around it
    icon_pt = 0.8 * spec.swarm_spacing_m * pts_per_m
    lost_pt = 1.7 * spec.swarm_spacing_m * pts_per_m
    title_h = (2 * 1.25 * MIN_FONT_PT + 3) / 72
    legend_h = (3 if single else 1) * 1.4 * MIN_FONT_PT / 72 + 0.06
    height = rows * (panel_h + title_h) + legend_h + margin
    fig = new_figure(width_in, height)
    ts = run.times
    lost = run.lost_drone
    for k, t in enumerate(times):
        r, c = divmod(k, cols)
        x0 = margin + c * (panel_w + gap)
        y0 = height - margin - (r + 1) * (panel_h + title_h) + 0.0
        ax = fig.add_axes((x0 / width_in, y0 / height, panel_w / width_in, panel_h / height))
        draw_map(
            ax,
            geom,
            number_size=MIN_FONT_PT,
            markers=True,
            nfz_band=0.0,
            nfz_labels=False,
            subzone_labels=False,
            or_number=False,
        )
        # the strips are margins: white over the neighbouring zones, without their numbers
        for t_ in list(ax.texts):
            if not my0 <= t_.get_position()[1] <= my1:
                t_.remove()
        for y_lo, y_hi in ((vy0, my0), (my1, vy1)):
            if y_hi > y_lo:
                ax.add_patch(
                    Rectangle(
                        (vx0, y_lo), vx1 - vx0, y_hi - y_lo, facecolor="white", lw=0, zorder=7
                    )
                )
        _label_or(ax, run, or_y1 + strip / 2, or_y0 - strip / 2)
        i = at_time(ts, t)
        frame = run.positions[i]
        others = [p for j, p in enumerate(frame) if j != lost]
        ax.scatter(
            [p[0] for p in others],
            [p[1] for p in others],
            marker=qf,
            s=icon_pt**2,
            color="black",
            zorder=6,
            linewidths=0,
        )
        j0 = at_time(ts, t - trail_s)
        trail = [run.positions[m][lost] for m in range(j0, i + 1)]
        ax.plot(
            [p[0] for p in trail],
            [p[1] for p in trail],
            color=COLOURS["lost"],
            linewidth=1.2,
            alpha=0.7,
            zorder=6,
        )
        me = frame[lost]
        # on top of the swarm, with a white rim, so it stays visible when it rejoins
        ax.scatter(
            [me[0]],
            [me[1]],
            marker=qf,
            s=lost_pt**2,
            color=COLOURS["lost"],
            zorder=9,
            edgecolors="white",
            linewidths=0.6,
        )
        if others:
            gx = sum(p[0] for p in others) / len(others)
            gy = sum(p[1] for p in others) / len(others)
            ax.add_patch(
                Circle(
                    (gx, gy),
                    spec.swarm_range_m,
                    facecolor="none",
                    edgecolor="#1f5fa8",
                    linestyle=":",
                    linewidth=1.0,
                    zorder=5,
                )
            )
        ax.set_xlim(vx0, vx1)
        ax.set_ylim(vy0, vy1)
        hide_axes(ax)
        for side in ax.spines.values():
            side.set_visible(True)
            side.set_color("#bbbbbb")
        if run.t_reentry_s is not None and abs(t - run.t_reentry_s) < 1e-6:
            name = "re-entry"
        elif run.t_rejoin_s is not None and abs(t - run.t_rejoin_s) < 1e-6:
            name = "rejoin"
        else:
            name = _mode_at(run, ts[i]).lower()
        ax.set_title(f"({'abcdefgh'[k]}) t = {ts[i]:.1f} s\n{name}", fontsize=MIN_FONT_PT, pad=2)
    handles = [
        Line2D([], [], marker=qf, color="black", linestyle="none", markersize=7, label="swarm"),
        Line2D(
            [],
            [],
            marker=qf,
            color=COLOURS["lost"],
            linestyle="none",
            markersize=7,
            label=f"lost drone (last {trail_s:g} s of path)",
        ),
        Line2D(
            [],
            [],
            color="#1f5fa8",
            linestyle=":",
            label=f"swarm in range ({spec.swarm_range_m:g} m of its centroid)",
        ),
    ]
    fig.legend(
        handles=handles,
        loc="lower center",
        ncol=1 if single else 3,
        frameon=False,
        fontsize=MIN_FONT_PT,
        bbox_to_anchor=(0.5, 0.0),
        borderaxespad=0.2,
    )
    return save_print(fig, out_stem)
