"""The automata of the mission model: G_M on the grid (Δ drawn as the surrounding
band), G_E, G_D and G_O, each read from the model's own automaton."""

from __future__ import annotations

import math
from collections.abc import Hashable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ...des.automaton import Automaton
from ...foundation.plotting import new_figure
from ...mission.grid import MapSpec
from ._canvas import Canvas, EdgeStyle, polar
from ._print import DOUBLE_COLUMN_IN, declutter, is_single, save_print
from ._style import COLOURS, DIR_VEC, Point, event_rank, event_tex, events_tex

__all__ = ["gm_figure", "ge_figure", "gd_figure", "go_figure", "automata_figures"]


def _edge_groups(a: Automaton) -> dict[tuple[Hashable, Hashable, bool, bool], list[str]]:
    """Transitions grouped by (source, target, controllable, observable), events sorted."""
    groups: dict[tuple[Hashable, Hashable, bool, bool], list[str]] = {}
    for src, ev, dst in a.transitions:
        e = a.event(ev)
        groups.setdefault((src, dst, e.controllable, e.observable), []).append(ev)
    return {k: sorted(v, key=event_rank) for k, v in groups.items()}


def _edge_kinds(a: Automaton) -> set[str]:
    """Which of "controllable", "uncontrollable", "unobservable" ``a`` has edges of."""
    kinds = set()
    for _src, ev, _dst in a.transitions:
        e = a.event(ev)
        if not e.observable:
            kinds.add("unobservable")
        else:
            kinds.add("controllable" if e.controllable else "uncontrollable")
    return kinds


def _legend_handles(kinds: set[str], extra: Sequence[Any] = ()) -> tuple[list[Any], list[str]]:
    """Legend entries for the edge kinds the figure draws (no entry for a kind it has
    no edge of), then ``extra``, then the marked state."""
    from matplotlib.lines import Line2D

    dashed = (0, (4, 2.5))
    every = [
        ("controllable", Line2D([], [], color="black", linewidth=1.1)),
        ("uncontrollable", Line2D([], [], color="black", linewidth=1.1, linestyle=dashed)),
        (
            "unobservable",
            Line2D([], [], color=COLOURS["unobservable"], linewidth=1.1, linestyle=dashed),
        ),
    ]
    handles = [h for k, h in every if k in kinds]
    labels = [k for k, _h in every if k in kinds]
    handles += list(extra)
    labels += [h.get_label() for h in extra]
    marked = (
        Line2D(
            [],
            [],
            marker="o",
            markersize=10,
            markerfacecolor="white",
            markeredgecolor="black",
            linestyle="none",
        ),
        Line2D(
            [],
            [],
            marker="o",
            markersize=6.5,
            markerfacecolor="white",
            markeredgecolor="black",
            linestyle="none",
        ),
    )
    return [*handles, marked], [*labels, "marked state"]


@dataclass
class _Layout:
    """Where a small automaton goes at one print width.

    Edge labels carry subscripts at 0.7 of their size (mathtext), so they are set at
    10 pt or more: the subscripts print at 7 pt. Double column: the diagram on the
    left, at most ``max_h`` tall, the legend in one
    column at its right. Single column: the diagram across the column, the legend
    below it in two columns. Fonts are set in points for the width, never rescaled.
    """

    single: bool
    fontsize: float  # edge labels
    node_fontsize: float
    legend_fontsize: float


def _layout(width_in: float) -> _Layout:
    if is_single(width_in):
        return _Layout(True, 10.0, 9.0, 7.5)
    return _Layout(False, 10.5, 10.5, 8.5)


def _abstract_figure(
    x0: float,
    x1: float,
    y0: float,
    y1: float,
    width_in: float,
    n_legend: int,
    *,
    max_h: float = 3.4,
    legend_w: float = 1.55,
) -> tuple[Any, Any, Any]:
    """A figure ``width_in`` wide with one equal-aspect axes over [x0, x1] × [y0, y1]
    and a legend placer: ``place(handles, labels, fontsize)``."""
    lay = _layout(width_in)
    dw, dh = x1 - x0, y1 - y0
    row_in = 0.19
    legend_x = 0.0
    if lay.single:
        leg_h = math.ceil(n_legend / 2) * row_in + 0.08
        k = min(width_in / dw, max_h / dh)
        h = dh * k
        fig = new_figure(width_in, h + leg_h)
        W = dw * k / width_in
        ax = fig.add_axes(((1 - W) / 2, leg_h / (h + leg_h), W, h / (h + leg_h)))
    else:
        avail = width_in - legend_w - 0.2
        k = min(avail / dw, max_h / dh)
        h = max(dh * k, n_legend * row_in + 0.2)
        fig = new_figure(width_in, h)
        # the diagram and the legend beside it, centred as one block
        left_in = (width_in - (dw * k + 0.2 + legend_w)) / 2
        ax = fig.add_axes((left_in / width_in, (h - dh * k) / 2 / h, dw * k / width_in, dh * k / h))
        legend_x = (left_in + dw * k + 0.2) / width_in
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_axis_off()

    def place(handles: list[Any], labels: list[str], fontsize: float) -> None:
        if lay.single:
            fig.legend(
                handles=handles,
                labels=labels,
                loc="lower center",
                ncol=2,
                frameon=False,
                fontsize=fontsize,
                bbox_to_anchor=(0.5, 0.0),
                handlelength=2.0,
                columnspacing=1.2,
                borderaxespad=0.2,
                labelspacing=0.3,
            )
        else:
            fig.legend(
                handles=handles,
                labels=labels,
                loc="center left",
                ncol=1,
                frameon=False,
                fontsize=fontsize,
                bbox_to_anchor=(legend_x, 0.5),
                handlelength=2.2,
                borderaxespad=0.2,
            )

    return fig, ax, place


def _design_figure(
    x0: float, x1: float, y0: float, y1: float, scale: float, legend_in: float = 0.35
) -> tuple[Any, Any]:
    """G_M's figure at its design size (rescaled to the print width by ``fit_print``)."""
    w, h = (x1 - x0) * scale, (y1 - y0) * scale
    fig = new_figure(w, h + legend_in)
    ax = fig.add_axes((0, legend_in / (h + legend_in), 1, h / (h + legend_in)))
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_axis_off()
    return fig, ax


def gm_figure(
    spec: MapSpec | None, out_stem: str | Path, *, width_in: float = DOUBLE_COLUMN_IN
) -> list[Path]:
    """G_M on the grid: zone states at their map positions, Δ the band around them.

    Read from :func:`swarmdes.mission.navigation.map_automaton`: every transition of the
    automaton is drawn (moves, ``l``, ``b<OR>``); moves off the grid end in the band.
    """
    from matplotlib.patches import Patch, Rectangle

    from ...mission.events import NFZ_STATE, border_state, or_state
    from ...mission.navigation import map_automaton

    spec = spec or MapSpec()
    a = map_automaton(spec)
    gap = 2.0  # distance between zone centres
    r = 0.36
    band = 0.95

    def at(zone: int) -> Point:
        row, col = spec.cell(zone)
        return col * gap, (spec.rows - 1 - row) * gap

    b_or, the_or = border_state(spec.or_zone), or_state(spec.or_zone)
    pos: dict[Hashable, Point] = {str(z): at(z) for z in spec.bz_zones}
    pos[b_or] = at(spec.or_zone)
    pos[the_or] = (pos[b_or][0] + 0.7, pos[b_or][1] - 0.7)
    radius: dict[Hashable, float] = {s: r for s in pos}
    radius[the_or] = 0.3
    xmin, ymin = -gap / 2, -gap / 2
    xmax, ymax = (spec.cols - 0.5) * gap, (spec.rows - 0.5) * gap
    handles, labels = _legend_handles(
        _edge_kinds(a),
        [
            Patch(facecolor=COLOURS["unsafe"], edgecolor="black", label="unsafe zone"),
            Patch(
                facecolor=COLOURS["nfz"],
                edgecolor=COLOURS["nfz_edge"],
                hatch="///",
                label="Δ (one state)",
            ),
        ],
    )
    single = is_single(width_in)
    lay = _layout(width_in)
    fig, ax, place = _abstract_figure(
        xmin - band - 0.1,
        xmax + band + 0.1,
        ymin - band - 0.1,
        ymax + band + 0.1,
        width_in,
        len(labels) + (2 if single else 0),
        max_h=3.7 if single else 5.4,
    )
    key_y = (math.ceil(len(labels) / 2) * 0.19 + 0.14) / fig.get_figheight()
    # moves labelled on their edges (double column) or by the key (single column)
    move_label = (lambda ev: "") if single else event_tex
    cv = Canvas(ax, head=0.14, lw=1.0, fontsize=lay.fontsize if not single else 7.5)
    # Δ: one state, drawn as the frame it stands for
    ax.add_patch(
        Rectangle(
            (xmin - band, ymin - band),
            xmax - xmin + 2 * band,
            ymax - ymin + 2 * band,
            facecolor=COLOURS["nfz"],
            edgecolor=COLOURS["nfz_edge"],
            linewidth=1.2,
            hatch="///",
            zorder=0,
        )
    )
    ax.add_patch(
        Rectangle(
            (xmin, ymin),
            xmax - xmin,
            ymax - ymin,
            facecolor="white",
            edgecolor=COLOURS["nfz_edge"],
            linewidth=1.2,
            zorder=0,
        )
    )
    for row in range(spec.rows + 1):
        y = ymin + row * gap
        ax.plot([xmin, xmax], [y, y], color="#e4e4e4", linewidth=0.6, zorder=0)
    for col in range(spec.cols + 1):
        x = xmin + col * gap
        ax.plot([x, x], [ymin, ymax], color="#e4e4e4", linewidth=0.6, zorder=0)
    # the band's corners carry no transitions: label Δ there
    for x, y in (
        (xmin - band / 2, ymax + band / 2),
        (xmax + band / 2, ymax + band / 2),
        (xmin - band / 2, ymin - band / 2),
        (xmax + band / 2, ymin - band / 2),
    ):
        ax.text(
            x,
            y,
            "Δ",
            ha="center",
            va="center",
            fontsize=13,
            fontweight="bold",
            color=COLOURS["nfz_edge"],
            zorder=1,
            bbox={"boxstyle": "round,pad=0.15", "fc": COLOURS["nfz"], "ec": "none"},
        )
    groups = _edge_groups(a)
    pairs = {(k[0], k[1]) for k in groups}
    lost_labels: list[Any] = []
    for (src, dst, c, o), evs in groups.items():
        style = EdgeStyle(c, o)
        if dst == NFZ_STATE:
            p = pos[src]
            for ev in evs:
                if ev.startswith("m_"):
                    d = ev[2:]
                    ux, uy = DIR_VEC[d]
                    # toward the band, a little left of the straight line
                    nx, ny = -uy, ux
                    s = (p[0] + ux * r + nx * 0.08, p[1] + uy * r + ny * 0.08)
                    e = (
                        p[0] + ux * (gap / 2 + 0.5) + nx * 0.08,
                        p[1] + uy * (gap / 2 + 0.5) + ny * 0.08,
                    )
                    cv.arrow([s, e], style)
                    if move_label(ev):
                        side = 0.24 if uy == 0 else 0.34
                        cv.label(
                            (p[0] + ux * 0.8 + nx * side, p[1] + uy * 0.8 + ny * side),
                            move_label(ev),
                            style,
                        )
                else:  # the unobservable drift l of an unsafe zone
                    z = int(str(src))
                    row, col = spec.cell(z)
                    # aim diagonally at the nearest part of the band, away from the moves
                    gaps = {"w": col, "e": spec.cols - 1 - col, "n": row, "s": spec.rows - 1 - row}
                    near = min(gaps, key=gaps.__getitem__)
                    deg = {"e": 38.0, "w": 218.0, "n": 128.0, "s": 308.0}[near]
                    dist = (gaps[near] + 0.5) * gap / abs(
                        math.cos(math.radians(deg - {"e": 0, "w": 180, "n": 90, "s": 270}[near]))
                    ) + 0.45
                    cv.arrow([polar(p, r, deg), polar(p, dist, deg)], style)
                    lost_labels.append(
                        cv.label(
                            polar(p, 1.0, deg + 17),
                            f"{event_tex(ev)} (lost)",
                            style,
                            fontsize=7.5,
                        )
                    )
            continue
        p, q = pos[src], pos[dst]
        rev = (dst, src) in pairs
        if src == b_or and dst == the_or:
            cv.straight(
                p,
                radius[src],
                q,
                radius[dst],
                style,
                events_tex(evs),
                # the single-column figure's larger text needs the label further out
                label_shift=0.6 if single else 0.3,
                label_side=-1.0,
            )
            continue
        vertical = abs(p[0] - q[0]) < 1e-9
        text = (
            events_tex(evs)
            if not all(e.startswith("m_") for e in evs)
            else (move_label(evs[0]) if len(evs) == 1 else "")
        )
        cv.straight(
            p,
            radius[src],
            q,
            radius[dst],
            style,
            text,
            offset=0.09 if rev else 0.0,
            label_shift=0.34 if vertical else 0.22,
        )
    for state, p in pos.items():
        zone = int(str(state)) if str(state).isdigit() and state != the_or else None
        unsafe = zone is not None and zone in spec.unsafe_zones
        cv.node(
            p,
            str(state),
            radius[state],
            marked=state in a.marked,
            fill=COLOURS["unsafe"]
            if unsafe
            else (COLOURS["or"] if state in (the_or, b_or) else "white"),
            text_colour="white" if unsafe else "black",
            fontsize=(7.0 if single else 9.0) + (0.0 if state != b_or else -0.0),
        )
    cv.initial(pos[the_or], radius[the_or], -45.0, length=0.28)
    place(handles, labels, lay.legend_fontsize)
    # the drift labels beside their arrows, clear of the move labels
    declutter(fig, lost_labels, step_pt=3.0, rings=8)
    if single:
        # no room for 96 move labels at 7 pt: a key names the moves by direction
        fig.text(
            0.5,
            key_y,
            "moves: $m_{n}$ ↑,  $m_{e}$ →,  $m_{s}$ ↓,  $m_{w}$ ←",
            ha="center",
            va="center",
            fontsize=10.0,
        )
    return save_print(fig, out_stem)


def ge_figure(out_stem: str | Path, *, width_in: float = DOUBLE_COLUMN_IN) -> list[Path]:
    """G_E, the exploration cycle R (roaming) → O (observing) → M (awaiting a move)."""
    from ...mission.navigation import exploration_automaton

    a = exploration_automaton()
    lay = _layout(width_in)
    pos: dict[Hashable, Point] = {"R": (0.0, 0.0), "O": (2.6, 1.1), "M": (2.6, -1.1)}
    r = 0.36
    handles, labels = _legend_handles(_edge_kinds(a))
    # the O → M label sits right of its arc: room for it on the right
    fig, ax, place = _abstract_figure(-0.95, 5.0, -1.55, 1.6, width_in, len(labels))
    cv = Canvas(ax, head=0.14, fontsize=lay.fontsize)
    bends = {("R", "O"): -0.12, ("O", "M"): -0.25, ("M", "R"): -0.12}
    shifts = {("R", "O"): 0.42, ("O", "M"): 0.1, ("M", "R"): 0.42}
    for (src, dst, c, o), evs in _edge_groups(a).items():
        key = (str(src), str(dst))
        cv.curved(
            pos[src],
            r,
            pos[dst],
            r,
            EdgeStyle(c, o),
            events_tex(evs),
            bend=bends[key],
            label_shift=shifts[key],
            label_ha="left" if key == ("O", "M") else "center",
        )
    for st, p in pos.items():
        cv.node(p, str(st), r, marked=st in a.marked, fontsize=lay.node_fontsize)
    assert a.initial is not None
    cv.initial(pos[a.initial], r, 180.0)
    place(handles, labels, lay.legend_fontsize)
    return save_print(fig, out_stem)


def gd_figure(out_stem: str | Path, *, width_in: float = DOUBLE_COLUMN_IN) -> list[Path]:
    """G_D, the directional scan, drawn as a compass: I in the centre, N E S W around it."""
    from ...mission.navigation import scan_automaton

    a = scan_automaton()
    lay = _layout(width_in)
    k = 2.1
    pos: dict[Hashable, Point] = {
        "I": (0.0, 0.0),
        "N": (0.0, k),
        "E": (k, 0.0),
        "S": (0.0, -k),
        "W": (-k, 0.0),
    }
    outward = {"N": 90.0, "E": 0.0, "S": 270.0, "W": 180.0}
    r = 0.36
    handles, labels = _legend_handles(_edge_kinds(a))
    # the canvas ends where the loops and their labels do
    fig, ax, place = _abstract_figure(-k - 1.15, k + 1.15, -k - 1.0, k + 1.0, width_in, len(labels))
    cv = Canvas(ax, head=0.14, fontsize=lay.fontsize)
    groups = _edge_groups(a)
    pairs = {(g[0], g[1]) for g in groups}
    loops: dict[Hashable, int] = {}
    for (src, dst, c, o), evs in groups.items():
        style = EdgeStyle(c, o)
        text = events_tex(evs)
        if src == dst:
            n = loops.get(src, 0)
            loops[src] = n + 1
            deg = outward[str(src)] + (38.0 if n == 0 else -38.0)
            cv.loop(pos[src], r, deg, style, text, size=2.3)
        elif (dst, src) in pairs:
            cv.straight(pos[src], r, pos[dst], r, style, text, offset=0.1, label_shift=0.27)
        elif "I" in (src, dst):
            cv.straight(pos[src], r, pos[dst], r, style, text, label_shift=0.25)
        else:  # the ring N → E → S → W, bulging outward
            cv.curved(pos[src], r, pos[dst], r, style, text, bend=-0.18, label_shift=0.28)
    for st, p in pos.items():
        cv.node(p, str(st), r, marked=st in a.marked, fontsize=lay.node_fontsize)
    assert a.initial is not None
    cv.initial(pos[a.initial], r, 135.0, length=0.5)
    place(handles, labels, lay.legend_fontsize)
    return save_print(fig, out_stem)


def go_figure(
    spec: MapSpec | None, out_stem: str | Path, *, width_in: float = DOUBLE_COLUMN_IN
) -> list[Path]:
    """G_O, the inner navigation of the OR: U in the centre, sub-zones where they lie.

    Read from :func:`swarmdes.mission.inner.subzone_automaton`; the legend lists only
    the edge kinds G_O has (its events are all observable).
    """
    from matplotlib.patches import Rectangle

    from ...mission.inner import subzone_automaton

    a = subzone_automaton(spec)
    lay = _layout(width_in)
    k = 1.6
    pos: dict[Hashable, Point] = {
        "U": (0.0, 0.0),
        "A": (-k, k),
        "B": (k, k),
        "C": (k, -k),
        "D": (-k, -k),
    }
    r = 0.36
    handles, labels = _legend_handles(_edge_kinds(a))
    fig, ax, place = _abstract_figure(
        -k - 0.75, k + 0.75, -k - 0.75, k + 0.75, width_in, len(labels)
    )
    for sub, (x, y) in pos.items():
        if sub != "U":
            ax.add_patch(
                Rectangle(
                    (min(0.0, x * 1.45), min(0.0, y * 1.45)),
                    abs(x) * 1.45,
                    abs(y) * 1.45,
                    facecolor=COLOURS["or"],
                    edgecolor="white",
                    linewidth=3,
                    zorder=0,
                    alpha=0.6,
                )
            )
    cv = Canvas(ax, head=0.14, fontsize=lay.fontsize)
    groups = _edge_groups(a)
    pairs = {(g[0], g[1]) for g in groups}
    for (src, dst, c, o), evs in groups.items():
        style = EdgeStyle(c, o)
        text = events_tex(evs)
        if src == "U":
            cv.straight(pos[src], r, pos[dst], r, style, text, label_shift=0.0, label_t=0.42)
        else:
            cv.straight(
                pos[src],
                r,
                pos[dst],
                r,
                style,
                text,
                offset=0.1 if (dst, src) in pairs else 0.0,
                label_shift=0.3,
            )
    for st, p in pos.items():
        cv.node(p, str(st), r, marked=st in a.marked, fontsize=lay.node_fontsize)
    assert a.initial is not None
    cv.initial(pos[a.initial], r, 90.0, length=0.5)
    place(handles, labels, lay.legend_fontsize)
    return save_print(fig, out_stem)


def automata_figures(spec: MapSpec | None, out_dir: str | Path) -> list[Path]:
    """G_M, G_E, G_D and G_O into ``out_dir`` as ``automaton_G_*.png|svg``."""
    d = Path(out_dir)
    return [
        *gm_figure(spec, d / "automaton_G_M"),
        *ge_figure(d / "automaton_G_E"),
        *gd_figure(d / "automaton_G_D"),
        *go_figure(spec, d / "automaton_G_O"),
    ]
