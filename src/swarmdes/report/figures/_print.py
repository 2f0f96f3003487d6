"""Print sizes of the report's figures and the checks that keep them legible
(private to :mod:`swarmdes.report.figures`).

Every figure is laid out twice, for the two column widths of the IEEE two-column
template (IEEEtran: a 3.5 in column and a 7.16 in text width), and written as vector
PDF, SVG and a 300 dpi PNG. Its text is at least :data:`MIN_FONT_PT` points at that
width: the figure is saved at its own size (no ``bbox_inches="tight"`` growth), so a
figure placed at its column width prints its fonts at their nominal size.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

__all__ = [
    "DOUBLE_COLUMN_IN",
    "SINGLE_COLUMN_IN",
    "PRINT_SIZES",
    "MIN_FONT_PT",
    "PNG_DPI",
    "is_single",
    "save_print",
    "capture_figures",
    "text_issues",
    "marker_boxes",
    "marker_issues",
    "declutter",
    "fit_print",
]

#: IEEEtran's text width (two columns and the gap) and column width, in inches.
DOUBLE_COLUMN_IN = 7.16
SINGLE_COLUMN_IN = 3.5
#: The file suffix of each size: ``map.pdf`` is double column, ``map-1col.pdf`` single.
PRINT_SIZES: dict[str, float] = {"": DOUBLE_COLUMN_IN, "-1col": SINGLE_COLUMN_IN}
#: The smallest text at print size (IEEE's guidance for figure text).
MIN_FONT_PT = 7.0
PNG_DPI = 300

_CAPTURED: list[list[tuple[Path, Any]]] = []


def is_single(width_in: float) -> bool:
    """Whether ``width_in`` calls for the single-column layout."""
    return width_in < 5.0


def save_print(fig: Any, stem: str | Path) -> list[Path]:
    """Write ``<stem>.png`` (300 dpi), ``<stem>.svg`` and ``<stem>.pdf``; return them.

    The figure keeps its own size (no tight bounding box), which is its print size.
    SVG text stays text (``svg.fonttype = none``); PDF and SVG carry no date, so a
    rebuild of the same figure writes the same bytes.
    """
    from ...foundation.plotting import matplotlib

    mpl = matplotlib()
    base = Path(stem)
    base.parent.mkdir(parents=True, exist_ok=True)
    png = base.with_name(base.name + ".png")
    svg = base.with_name(base.name + ".svg")
    pdf = base.with_name(base.name + ".pdf")
    for sink in _CAPTURED:
        sink.append((base, fig))
    fig.savefig(png, dpi=PNG_DPI, facecolor="white")
    with mpl.rc_context({"svg.fonttype": "none", "svg.hashsalt": "swarmdes"}):
        fig.savefig(svg, facecolor="white", metadata={"Date": None})
    with mpl.rc_context({"pdf.fonttype": 42}):
        fig.savefig(pdf, facecolor="white", metadata={"CreationDate": None})
    return [png, svg, pdf]


@contextlib.contextmanager
def capture_figures() -> Iterator[list[tuple[Path, Any]]]:
    """Collect ``(stem, figure)`` of every figure saved inside the block (for tests)."""
    sink: list[tuple[Path, Any]] = []
    _CAPTURED.append(sink)
    try:
        yield sink
    finally:
        _CAPTURED.remove(sink)


def _texts(fig: Any) -> list[Any]:
    from matplotlib.text import Text

    # tick labels whose tick lies outside the view are not drawn (matplotlib draws
    # only the ticks inside the axis' view interval)
    undrawn: set[int] = set()
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            lo, hi = sorted(axis.get_view_interval())
            span = (hi - lo) * 1e-9
            for tick in [*axis.get_major_ticks(), *axis.get_minor_ticks()]:
                if not lo - span <= tick.get_loc() <= hi + span:
                    undrawn.update((id(tick.label1), id(tick.label2)))
    out = []
    for t in fig.findobj(Text):
        if id(t) in undrawn:
            continue
        if not t.get_visible() or not t.get_text().strip():
            continue
        ax = t.axes
        if ax is not None and not ax.get_visible():
            continue
        if ax is not None and t.get_clip_on() and t is not ax.title:
            # a clipped label whose anchor lies outside its axes is not drawn
            x, y = t.get_transform().transform(t.get_position())
            box = ax.get_window_extent()
            if not (box.x0 <= x <= box.x1 and box.y0 <= y <= box.y1):
                continue
        out.append(t)
    return out


#: matplotlib's mathtext sets sub- and superscripts at this fraction of the size
#: (``matplotlib._mathtext.SHRINK_FACTOR``).
SCRIPT_SHRINK = 0.7


def smallest_pt(t: Any) -> float:
    """The smallest glyph size of a text: its size, or its scripts' size when it is
    mathtext with a sub- or superscript (``$m_e$``)."""
    size = float(t.get_fontsize())
    text = t.get_text()
    if text.count("$") >= 2 and ("_" in text or "^" in text):
        return size * SCRIPT_SHRINK
    return size


def text_extent(t: Any, renderer: Any) -> Any:
    """The drawn box of text ``t`` in display pixels: its glyphs and, when it has one,
    its bbox patch (a numbered circle is as large as its circle, not its digits).
    ``Text.get_window_extent`` alone covers the glyphs only."""
    from matplotlib.transforms import Bbox

    bb = t.get_window_extent(renderer)
    patch = t.get_bbox_patch()
    if patch is None:
        return bb
    t.update_bbox_position_size(renderer)
    return Bbox.union([bb, patch.get_window_extent(renderer)])


def text_issues(fig: Any, min_pt: float = MIN_FONT_PT, slack_px: float = 0.5) -> list[str]:
    """What makes ``fig`` illegible at its own size: small fonts (a subscript counts at
    its own size, :func:`smallest_pt`), overlapping labels, text outside the figure.
    An empty list means it prints cleanly.

    Extents come from matplotlib's renderer (``Text.get_window_extent``), at the
    figure's dpi; two labels overlap when their boxes, shrunk by ``slack_px``,
    intersect.
    """
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    issues: list[str] = []
    texts = _texts(fig)
    boxes = []
    fw, fh = fig.bbox.width, fig.bbox.height
    for t in texts:
        size = smallest_pt(t)
        label = t.get_text().replace("\n", " ")[:40]
        if size < min_pt - 1e-6:
            issues.append(f"font {size:g} pt < {min_pt:g} pt: {label!r}")
        bb = text_extent(t, renderer)
        if bb.x0 < -1 or bb.y0 < -1 or bb.x1 > fw + 1 or bb.y1 > fh + 1:
            issues.append(f"outside the figure: {label!r}")
        boxes.append((bb, label))
    for i in range(len(boxes)):
        a, la = boxes[i]
        for j in range(i + 1, len(boxes)):
            b, lb = boxes[j]
            if (
                min(a.x1, b.x1) - max(a.x0, b.x0) > 2 * slack_px
                and min(a.y1, b.y1) - max(a.y0, b.y0) > 2 * slack_px
            ):
                issues.append(f"overlap: {la!r} and {lb!r}")
    return issues


def marker_boxes(fig: Any) -> list[tuple[Any, str]]:
    """The drawn box of every marker in the axes of ``fig``, in display pixels, with a
    name (``"scatter 3 #2"``: the third collection's second point).

    A scatter marker's box is its path under the collection's own size transform
    (``PathCollection.get_transforms``, already in pixels at the figure's dpi), placed
    at its offset; a line marker's is its ``MarkerStyle`` path scaled by
    ``markersize`` points. Half the edge width is added; a marker clipped by its axes
    keeps only the part inside, and one wholly outside is dropped. Legend handles (not
    in an axes) are not markers of the drawing.
    """
    import numpy as np
    from matplotlib.collections import PathCollection
    from matplotlib.markers import MarkerStyle
    from matplotlib.transforms import Affine2D, Bbox

    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    px_per_pt = fig.dpi / 72.0
    out: list[tuple[Any, str]] = []

    def keep(box: Any, ax: Any, clip: bool, name: str) -> None:
        if clip:
            frame = ax.get_window_extent(renderer)
            box = Bbox.intersection(box, frame)
            if box is None or box.width <= 0 or box.height <= 0:
                return
        out.append((box, name))

    for ax in fig.axes:
        if not ax.get_visible():
            continue
        for k, coll in enumerate(ax.collections):
            if not isinstance(coll, PathCollection) or not coll.get_visible():
                continue
            paths, sizes = coll.get_paths(), coll.get_transforms()
            offsets = coll.get_offset_transform().transform(coll.get_offsets())
            widths = np.atleast_1d(coll.get_linewidth())
            for i, (x, y) in enumerate(offsets):
                size = Affine2D(sizes[i % len(sizes)]) if len(sizes) else Affine2D()
                ext = paths[i % len(paths)].get_extents(size)
                rim = float(widths[i % len(widths)]) * px_per_pt / 2 if len(widths) else 0.0
                box = Bbox.from_extents(
                    x + ext.x0 - rim, y + ext.y0 - rim, x + ext.x1 + rim, y + ext.y1 + rim
                )
                keep(box, ax, coll.get_clip_on(), f"scatter {k} #{i}")
        for k, line in enumerate(ax.lines):
            marker = line.get_marker()
            if not line.get_visible() or marker in (None, "", " ", "None", "none"):
                continue
            style = MarkerStyle(marker)
            size = line.get_markersize() * px_per_pt
            tr = style.get_transform() + Affine2D().scale(size)
            ext = style.get_path().get_extents(tr)
            rim = line.get_markeredgewidth() * px_per_pt / 2
            for x, y in line.get_transform().transform(line.get_xydata()):
                box = Bbox.from_extents(
                    x + ext.x0 - rim, y + ext.y0 - rim, x + ext.x1 + rim, y + ext.y1 + rim
                )
                keep(box, ax, line.get_clip_on(), f"marker {marker!s} (line {k})")
    return out


def marker_issues(fig: Any, slack_px: float = 0.5) -> list[str]:
    """Labels that a marker touches: every drawn text box of ``fig`` (as
    :func:`text_issues` finds them) against every box of :func:`marker_boxes`, both
    shrunk by ``slack_px``. An empty list means no drone icon, base star or reference
    marker covers a label."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    marks = marker_boxes(fig)
    issues = []
    for t in _texts(fig):
        a = text_extent(t, renderer)
        label = t.get_text().replace("\n", " ")[:40]
        for b, name in marks:
            if (
                min(a.x1, b.x1) - max(a.x0, b.x0) > 2 * slack_px
                and min(a.y1, b.y1) - max(a.y0, b.y0) > 2 * slack_px
            ):
                issues.append(f"marker over label: {name} and {label!r}")
    return issues


def _overlap_area(a: Any, b: Any) -> float:
    w = min(a.x1, b.x1) - max(a.x0, b.x0)
    h = min(a.y1, b.y1) - max(a.y0, b.y0)
    return w * h if w > 0 and h > 0 else 0.0


def declutter(fig: Any, movable: list[Any], step_pt: float = 4.0, rings: int = 6) -> None:
    """Move each text of ``movable`` (in order) to the nearest free spot.

    A label that overlaps another text of the figure, or leaves its axes, is tried at
    offsets on rings of ``step_pt`` points around its anchor (8 directions a ring);
    it takes the first offset with no overlap, or else the one with the least.
    """
    import math

    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    others = [t for t in _texts(fig) if not any(t is m for m in movable)]
    fixed = [text_extent(t, renderer) for t in others]
    px_per_pt = fig.dpi / 72.0
    offsets = [(0.0, 0.0)]
    for ring in range(1, rings + 1):
        for k in range(8 * ring):
            a = 2 * math.pi * k / (8 * ring)
            offsets.append((ring * step_pt * math.cos(a), ring * step_pt * math.sin(a)))
    for t in movable:
        ax = t.axes
        inside = ax.get_window_extent(renderer) if ax is not None else fig.bbox
        x0, y0 = t.get_position()
        trans = t.get_transform()
        ax0, ay0 = trans.transform((x0, y0))
        best, best_cost = (x0, y0), math.inf
        for ox, oy in offsets:
            nx, ny = trans.inverted().transform((ax0 + ox * px_per_pt, ay0 + oy * px_per_pt))
            t.set_position((nx, ny))
            bb = text_extent(t, renderer)
            cost = sum(_overlap_area(bb, f) for f in fixed)
            out = _overlap_area(bb, inside)
            cost += bb.width * bb.height - out
            if cost < best_cost:
                best, best_cost = (nx, ny), cost
            if cost <= 0:
                break
        t.set_position(best)
        fixed.append(text_extent(t, renderer))


def fit_print(fig: Any, stem: str | Path, width_in: float) -> list[Path]:
    """Save a figure drawn at a design size at ``width_in`` instead.

    The figure is rescaled to ``width_in`` (aspect kept); every text scales with it
    and is then raised to at least :data:`MIN_FONT_PT`, so a small print size keeps
    legible text. Markers and line widths scale too. Then :func:`save_print`.
    """
    from matplotlib.lines import Line2D
    from matplotlib.text import Text

    w, h = fig.get_size_inches()
    k = width_in / w
    if abs(k - 1.0) > 1e-9:
        fig.set_size_inches(width_in, h * k)
        for t in fig.findobj(Text):
            t.set_fontsize(max(MIN_FONT_PT, t.get_fontsize() * k))
        for line in fig.findobj(Line2D):
            line.set_markersize(line.get_markersize() * k)
            line.set_linewidth(line.get_linewidth() * k)
    return save_print(fig, stem)
