"""The mission map: the grid of zones, the OR and its sub-zones, the NFZ band.

:func:`draw_map` draws the map into an axes (the trajectory, snapshot and atlas
figures draw on it too); :func:`map_figure` is the paper's Fig. "Mission area grid
map": zones, the OR split into sub-zones A (NW, base ★), B (NE), C (SE), D (SW),
the BZ, the NFZ Δ as a band around the grid, unsafe zones shaded dark grey,
reference markers (●) at the BZ zone centres and the swarm as quatrefoils in
sub-zone A.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ...foundation.plotting import new_figure
from ...mission.grid import MapSpec
from ...sim.geometry import Geometry
from ._print import DOUBLE_COLUMN_IN, is_single, save_print
from ._style import COLOURS, Point, hide_axes, quatrefoil

__all__ = ["map_figure", "draw_map", "default_geometry", "swarm_formation"]


def default_geometry(spec: MapSpec | None = None, zone_size_m: float = 3.0) -> Geometry:
    """The metric geometry used for figures when no run fixes one (3 m zones)."""
    return Geometry(spec or MapSpec(), zone_size_m, 1.0)


def swarm_formation(
    geom: Geometry, drones: int = 10, spacing_m: float = 0.35, subzone: str = "A"
) -> list[Point]:
    """Slots of a centred square lattice around a sub-zone centre.

    The same formation rule as the hybrid simulation (ten drones evenly spread over
    sub-zone A, design section 6), so the map shows where a run starts.
    """
    side = math.ceil(math.sqrt(drones))
    half = (side - 1) / 2
    cx, cy = geom.subzone_centre(subzone)
    out = []
    for k in range(drones):
        r, c = divmod(k, side)
        out.append((cx + (c - half) * spacing_m, cy + (half - r) * spacing_m))
    return out


def _zone_box(geom: Geometry, zone: int) -> tuple[float, float, float, float]:
    """(x0, y0, x1, y1) of a zone in metres (north is +y)."""
    cx, cy = geom.centre(zone)
    h = geom.zone_size / 2
    return cx - h, cy - h, cx + h, cy + h


def draw_map(
    ax: Any,
    geom: Geometry,
    *,
    numbers: bool = True,
    markers: bool = True,
    base: bool = True,
    subzone_labels: bool = True,
    nfz_band: float | None = None,
    number_size: float = 8.0,
    faded: bool = False,
    nfz_labels: bool = True,
    or_number: bool = True,
) -> None:
    """Draw the mission map into ``ax`` in metres (x east, y north; zone 1 top-left).

    The NFZ Δ is a hatched band of width ``nfz_band`` (default 0.35 zone) around the
    grid; unsafe zones are dark grey; the OR is split into its four sub-zones.
    ``or_number=False`` leaves the OR's number out (a figure that labels the OR
    itself, outside the drones' way).
    """
    from matplotlib.patches import Rectangle

    spec = geom.map
    s = geom.zone_size
    band = 0.35 * s if nfz_band is None else nfz_band

    def tone(colour: str) -> str:
        """``colour`` mixed with white when faded (an opaque tint, unlike alpha)."""
        if not faded:
            return colour
        r, g, b = (int(colour[i : i + 2], 16) for i in (1, 3, 5))
        k = 0.45
        return "#{:02x}{:02x}{:02x}".format(*(round(c + (255 - c) * k) for c in (r, g, b)))

    if band > 0:
        ax.add_patch(
            Rectangle(
                (-band, -band),
                geom.width + 2 * band,
                geom.height + 2 * band,
                facecolor=tone(COLOURS["nfz"]),
                edgecolor=tone(COLOURS["nfz_edge"]),
                hatch="///",
                linewidth=0.0,
                zorder=0,
            )
        )
        for x, y in (
            ()
            if not nfz_labels
            else (
                (geom.width / 2, geom.height + band / 2),
                (geom.width / 2, -band / 2),
                (-band / 2, geom.height / 2),
                (geom.width + band / 2, geom.height / 2),
            )
        ):
            ax.text(
                x,
                y,
                "Δ",
                ha="center",
                va="center",
                fontsize=number_size + 3,
                fontweight="bold",
                color=COLOURS["nfz_edge"],
                zorder=1,
                clip_on=True,
                bbox={"boxstyle": "round,pad=0.15", "fc": tone(COLOURS["nfz"]), "ec": "none"},
            )
    for z in spec.zones:
        x0, y0, x1, y1 = _zone_box(geom, z)
        unsafe = z in spec.unsafe_zones
        fill = (
            COLOURS["or"] if z == spec.or_zone else COLOURS["unsafe"] if unsafe else COLOURS["bz"]
        )
        ax.add_patch(
            Rectangle(
                (x0, y0),
                s,
                s,
                facecolor=fill if unsafe else tone(fill),
                edgecolor=COLOURS["grid"],
                linewidth=0.8,
                zorder=1,
            )
        )
        if numbers and (or_number or z != spec.or_zone):
            # the OR's number in its north-east corner: the swarm waits in A (north-west)
            ortop = z == spec.or_zone
            ax.text(
                x1 - 0.06 * s if ortop else x0 + 0.06 * s,
                y1 - 0.06 * s,
                str(z),
                ha="right" if ortop else "left",
                va="top",
                fontsize=number_size,
                color="white" if unsafe else "#333333",
                zorder=8,
                clip_on=True,
                # above paths and drones: a path across a corner must not hide its number
                bbox={"boxstyle": "square,pad=0.05", "fc": fill, "ec": "none", "alpha": 0.85},
            )
        if markers and z != spec.or_zone:
            cx, cy = geom.centre(z)
            ax.plot(
                [cx],
                [cy],
                marker="o",
                markersize=3.2,
                color="black",
                markeredgecolor="white" if unsafe else "black",
                markeredgewidth=0.5,
                zorder=3,
                linestyle="none",
            )
    # the OR and its sub-zones
    x0, y0, x1, y1 = _zone_box(geom, spec.or_zone)
    cx, cy = geom.centre(spec.or_zone)
    ax.plot([cx, cx], [y0, y1], color=COLOURS["grid"], linewidth=0.7, linestyle="--", zorder=2)
    ax.plot([x0, x1], [cy, cy], color=COLOURS["grid"], linewidth=0.7, linestyle="--", zorder=2)
    corner = {"A": (-1, 1), "B": (1, 1), "C": (1, -1), "D": (-1, -1)}
    sub_size = s / 2
    if subzone_labels:
        for sub, (ox, _oy) in corner.items():
            # in its own quadrant, in its lower outer corner: clear of the swarm
            # (upper part of A), the zone number (upper corner of B), the zone centre
            # and the crossing points; drawn above the drones
            sx, sy = geom.subzone_centre(sub)
            ax.text(
                sx + ox * 0.36 * sub_size,
                sy - 0.3 * sub_size,
                sub,
                ha="center",
                va="center",
                fontsize=number_size,
                fontweight="bold",
                color="#2f6b2f",
                zorder=8,
                clip_on=True,
                bbox={
                    "boxstyle": "square,pad=0.05",
                    "fc": COLOURS["or"],
                    "ec": "none",
                    "alpha": 0.85,
                },
            )
    if base:
        bx, by = geom.subzone_centre(spec.base_subzone)
        ox, oy = corner[spec.base_subzone]
        ax.plot(
            [bx - ox * 0.28 * sub_size],
            [by - oy * 0.28 * sub_size],
            marker="*",
            markersize=number_size + 2,
            color="black",
            markeredgecolor="white",
            markeredgewidth=0.5,
            zorder=8,
            linestyle="none",
        )
    ax.set_aspect("equal")
    ax.set_xlim(-band - 0.05 * s, geom.width + band + 0.05 * s)
    ax.set_ylim(-band - 0.05 * s, geom.height + band + 0.05 * s)


def map_figure(
    spec: MapSpec | None,
    out_stem: str | Path,
    *,
    geometry: Geometry | None = None,
    swarm_xy: Sequence[Point] | None = None,
    drones: int = 10,
    spacing_m: float = 0.35,
    width_in: float = DOUBLE_COLUMN_IN,
) -> list[Path]:
    """The mission area grid map (the paper's Fig. 1), with a legend.

    An enlarged view of the OR on the right shows the sub-zones, the base and the
    swarm's formation at a readable size (the real formation fills sub-zone A); the
    sub-zone letters are written there only, clear of the drone icons.
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    geom = geometry or default_geometry(spec)
    spec = geom.map
    single = is_single(width_in)
    band = 0.35 * geom.zone_size
    span_x = geom.width + 2 * band + 0.1 * geom.zone_size
    span_y = geom.height + 2 * band + 0.1 * geom.zone_size
    # single column: the map across the column, the enlarged OR and the legend below
    # it side by side; double column: the map on the left, the enlarged OR and the
    # legend in a column at its right. Fonts are set for the width, not rescaled.
    if single:
        map_w = width_in - 0.1
        map_h = map_w * span_y / span_x
        zoom_in = 1.45
        fig_h = map_h + zoom_in + 0.45
        fig = new_figure(width_in, fig_h)
        ax = fig.add_axes(
            (0.05 / width_in, (fig_h - map_h - 0.05) / fig_h, map_w / width_in, map_h / fig_h)
        )
        zoom_box = (0.12, 0.12)
        legend_at = ((0.12 + zoom_in + 0.2) / width_in, (0.12 + zoom_in / 2) / fig_h)
        legend_loc, ncol = "center left", 1
        numbers, zoom_numbers, fs = 7.5, 8.0, 7.0
    else:
        map_h = 4.4
        map_w = map_h * span_x / span_y
        zoom_in = 2.1
        fig_h = map_h + 0.1
        fig = new_figure(width_in, fig_h)
        ax = fig.add_axes((0.05 / width_in, 0.05 / fig_h, map_w / width_in, map_h / fig_h))
        right = 0.05 + map_w + 0.45
        zoom_box = (right + (width_in - right - zoom_in) / 2 - 0.05, fig_h - zoom_in - 0.3)
        legend_at = (right / width_in, 0.02)
        legend_loc, ncol = "lower left", 1
        numbers, zoom_numbers, fs = 9.0, 9.5, 8.0
    zoom = fig.add_axes(
        (zoom_box[0] / width_in, zoom_box[1] / fig_h, zoom_in / width_in, zoom_in / fig_h)
    )
    # the sub-zone letters only in the enlarged OR: on the map the formation fills
    # sub-zone A, and a letter there would sit under the drones
    draw_map(ax, geom, number_size=numbers, subzone_labels=False)
    swarm = list(swarm_xy) if swarm_xy is not None else swarm_formation(geom, drones, spacing_m)
    qf = quatrefoil()
    # a drone icon 0.8 of the formation's spacing wide: icons do not touch, and the
    # formation keeps its real extent (clear of the OR's number)
    pts_per_m = map_w * 72.0 / span_x
    icon = 0.8 * spacing_m * pts_per_m
    ax.scatter(
        [p[0] for p in swarm],
        [p[1] for p in swarm],
        marker=qf,
        s=icon**2,
        color="black",
        zorder=5,
        linewidths=0,
    )
    hide_axes(ax)
    # the OR, enlarged: exactly the zone, so no neighbour's edge shows at the frame
    draw_map(zoom, geom, number_size=zoom_numbers, nfz_band=0.0, numbers=False)
    zicon = 0.8 * spacing_m * zoom_in * 72.0 / geom.zone_size
    zoom.scatter(
        [p[0] for p in swarm],
        [p[1] for p in swarm],
        marker=qf,
        s=zicon**2,
        color="black",
        zorder=5,
        linewidths=0,
    )
    x0, y0, x1, y1 = _zone_box(geom, spec.or_zone)
    zoom.set_xlim(x0, x1)
    zoom.set_ylim(y0, y1)
    zoom.set_xticks([])
    zoom.set_yticks([])
    for side in zoom.spines.values():
        side.set_edgecolor("#555555")
        side.set_linewidth(0.8)
    zoom.set_title(f"OR (zone {spec.or_zone}) enlarged", fontsize=fs + 0.5, pad=3)
    # the OR framed on the map; no connector lines across the zones
    inset = ax.indicate_inset_zoom(zoom, edgecolor="#555555", linewidth=0.8)
    for line in getattr(inset, "connectors", None) or inset[1]:
        line.set_visible(False)
    unsafe = ", ".join(str(z) for z in spec.unsafe_zones) or "none"
    handles = [
        Patch(
            facecolor=COLOURS["or"],
            edgecolor=COLOURS["grid"],
            label=f"OR (zone {spec.or_zone})",
        ),
        Patch(facecolor=COLOURS["bz"], edgecolor=COLOURS["grid"], label="BZ"),
        Patch(facecolor=COLOURS["nfz"], edgecolor=COLOURS["nfz_edge"], hatch="///", label="NFZ Δ"),
        Patch(facecolor=COLOURS["unsafe"], edgecolor=COLOURS["grid"], label=f"unsafe ({unsafe})"),
        Line2D([], [], marker="*", color="black", linestyle="none", markersize=9, label="base"),
        Line2D(
            [],
            [],
            marker="o",
            color="black",
            linestyle="none",
            markersize=4,
            label="reference marker",
        ),
        Line2D(
            [],
            [],
            marker=qf,
            color="black",
            linestyle="none",
            markersize=9,
            label=f"swarm ({len(swarm)} drones)",
        ),
    ]
    fig.legend(
        handles=handles,
        loc=legend_loc,
        ncol=ncol,
        frameon=False,
        fontsize=fs,
        bbox_to_anchor=legend_at,
        handlelength=1.5,
        columnspacing=1.0,
        borderaxespad=0.0,
        labelspacing=0.35,
    )
    return save_print(fig, out_stem)
