"""Pictures of automata: SVG and PNG, by Graphviz ``dot`` when it is installed,
else by the pure-Python layered layout of :mod:`swarmdes.des.formats.graph_layout`.

The layout's geometry is computed once and rendered either to SVG text (stdlib only)
or to PNG with matplotlib (the ``report`` extra; imported only then).

Conventions, shared with the DOT export: marked states are double circles, the
initial state (each one, in a nondeterministic automaton) has an incoming arrow from
nowhere, uncontrollable events are dashed, unobservable events are grey.
"""

from __future__ import annotations

import math
import shutil
import subprocess
from pathlib import Path

from ...foundation.errors import MissingExtraError, SwarmdesError
from ..errors import FormatError
from ._io import PathLike, atomic_write, atomic_write_text
from .dot import GREY, Drawable, dot_text
from .graph_layout import EDGE_FONT, MARK_GAP, NODE_FONT, Layout, Point, layout

__all__ = [
    "MissingExtraError",
    "DrawError",
    "Layout",
    "layout",
    "svg_text",
    "draw",
    "graphviz_available",
    "DRAW_ENGINES",
]

#: The drawing engines of :func:`draw`: Graphviz ``dot``, the built-in layout, or
#: ``auto`` (dot when it is on PATH, else python).
DRAW_ENGINES: tuple[str, ...] = ("auto", "dot", "python")


class DrawError(SwarmdesError, RuntimeError):
    """Graphviz failed or is unavailable."""


# --- SVG ------------------------------------------------------------------------------


def _esc(text: str) -> str:
    return (
        text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;")
    )


def _f(v: float) -> str:
    return f"{v:.1f}".rstrip("0").rstrip(".")


def _pts(points: list[Point]) -> str:
    return " ".join(f"{_f(x)},{_f(y)}" for x, y in points)


def _path_d(path: list[Point]) -> str:
    (x0, y0), rest = path[0], path[1:]
    cmd = "Q" if len(rest) == 2 else "C"
    return f"M{_f(x0)},{_f(y0)} {cmd}" + " ".join(f"{_f(x)},{_f(y)}" for x, y in rest)


def svg_text(lay: Layout) -> str:
    """SVG text of a layout (self-contained, no external resources)."""
    W, H = _f(lay.width), _f(lay.height)
    out = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" '
        f'viewBox="0 0 {W} {H}" font-family="Helvetica, Arial, sans-serif">',
        f"<title>{_esc(lay.name)}</title>",
        '<rect width="100%" height="100%" fill="white"/>',
        f'<text x="{_f(lay.width / 2)}" y="22" text-anchor="middle" font-size="14" '
        f'font-weight="bold">{_esc(lay.name)}</text>',
        '<g class="transitions">',
    ]
    for e in lay.edges:
        colour = GREY if not e.observable else "black"
        cls = (
            "transition"
            + ("" if e.controllable else " uncontrollable")
            + ("" if e.observable else " unobservable")
        )
        dash = "" if e.controllable else ' stroke-dasharray="6 4"'
        out.append(
            f'<g class="{cls}" data-source="{_esc(e.source)}" '
            f'data-target="{_esc(e.target)}" data-events="{_esc(e.text)}">'
        )
        out.append(
            f'<path d="{_path_d(e.path)}" fill="none" stroke="{colour}" stroke-width="1.3"{dash}/>'
        )
        out.append(f'<polygon points="{_pts(e.arrow)}" fill="{colour}"/>')
        lx, ly = e.label
        w, h = e.label_size
        out.append(
            f'<rect x="{_f(lx - w / 2)}" y="{_f(ly - h / 2)}" width="{_f(w)}" '
            f'height="{_f(h)}" fill="white" fill-opacity="0.85"/>'
        )
        out.append(
            f'<text x="{_f(lx)}" y="{_f(ly + EDGE_FONT * 0.35)}" text-anchor="middle" '
            f'font-size="{_f(EDGE_FONT)}" fill="{colour}">{_esc(e.text)}</text>'
        )
        out.append("</g>")
    out.append("</g>")
    for line, tri in lay.initial_arrows:
        out.append(
            f'<g class="initial"><line x1="{_f(line[0][0])}" y1="{_f(line[0][1])}" '
            f'x2="{_f(line[1][0])}" y2="{_f(line[1][1])}" stroke="black" '
            f'stroke-width="1.3"/><polygon points="{_pts(tri)}" fill="black"/></g>'
        )
    out.append('<g class="states">')
    for n in lay.nodes:
        out.append(
            f'<g class="state{" marked" if n.marked else ""}'
            f'{" initial" if n.initial else ""}" data-name="{_esc(n.name)}">'
        )
        if n.marked:
            out.append(
                f'<ellipse cx="{_f(n.x)}" cy="{_f(n.y)}" rx="{_f(n.rx + MARK_GAP)}" '
                f'ry="{_f(n.ry + MARK_GAP)}" fill="white" stroke="black" '
                f'stroke-width="1.3"/>'
            )
        out.append(
            f'<ellipse cx="{_f(n.x)}" cy="{_f(n.y)}" rx="{_f(n.rx)}" ry="{_f(n.ry)}" '
            f'fill="white" stroke="black" stroke-width="1.3"/>'
        )
        out.append(
            f'<text x="{_f(n.x)}" y="{_f(n.y + NODE_FONT * 0.35)}" '
            f'text-anchor="middle" font-size="{_f(NODE_FONT)}">{_esc(n.name)}</text>'
        )
        out.append("</g>")
    out.append("</g>")
    y = lay.height - 12
    out.append(
        f'<g class="legend" font-size="11"><line x1="20" y1="{_f(y - 4)}" x2="44" '
        f'y2="{_f(y - 4)}" stroke="black" stroke-width="1.3"/>'
        f'<text x="50" y="{_f(y)}">controllable</text>'
        f'<line x1="140" y1="{_f(y - 4)}" x2="164" y2="{_f(y - 4)}" stroke="black" '
        f'stroke-width="1.3" stroke-dasharray="6 4"/>'
        f'<text x="170" y="{_f(y)}">uncontrollable</text>'
        f'<line x1="270" y1="{_f(y - 4)}" x2="294" y2="{_f(y - 4)}" stroke="{GREY}" '
        f'stroke-width="1.3"/><text x="300" y="{_f(y)}" fill="{GREY}">unobservable</text></g>'
    )
    out.append("</svg>")
    return "\n".join(out) + "\n"


# --- PNG (matplotlib) -------------------------------------------------------------------


def _render_png(lay: Layout, path: PathLike) -> None:
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        from matplotlib.patches import Ellipse, PathPatch, Polygon
        from matplotlib.path import Path as MPath
    except ImportError:
        raise MissingExtraError(
            "PNG output needs matplotlib, which comes with the 'report' extra: "
            "pip install 'swarmdes[report]' (or write .svg)"
        ) from None
    px = 1.0 / 100  # 100 figure dots per layout pixel
    pt = 72.0 / 100  # font sizes are given in layout pixels
    fig = Figure(figsize=(lay.width * px, lay.height * px), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(0, lay.width)
    ax.set_ylim(lay.height, 0)
    ax.set_axis_off()
    lw = 1.3 * pt
    ax.text(
        lay.width / 2, 22, lay.name, ha="center", va="baseline", fontsize=14 * pt, fontweight="bold"
    )
    for e in lay.edges:
        colour = GREY if not e.observable else "black"
        codes = [MPath.MOVETO] + [MPath.CURVE3 if len(e.path) == 3 else MPath.CURVE4] * (
            len(e.path) - 1
        )
        style = (0, (6 / 1.3, 4 / 1.3)) if not e.controllable else "solid"
        ax.add_patch(
            PathPatch(
                MPath(e.path, codes),
                fill=False,
                edgecolor=colour,
                linewidth=lw,
                linestyle=style,
                zorder=1,
            )
        )
        ax.add_patch(Polygon(e.arrow, closed=True, facecolor=colour, edgecolor="none", zorder=1))
        ax.text(
            e.label[0],
            e.label[1],
            e.text,
            ha="center",
            va="center",
            fontsize=EDGE_FONT * pt,
            color=colour,
            zorder=2,
            bbox={"boxstyle": "square,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.85},
        )
    for line, tri in lay.initial_arrows:
        ax.plot(
            [line[0][0], line[1][0]],
            [line[0][1], line[1][1]],
            color="black",
            linewidth=lw,
            zorder=1,
        )
        ax.add_patch(Polygon(tri, closed=True, facecolor="black", edgecolor="none", zorder=1))
    for n in lay.nodes:
        if n.marked:
            ax.add_patch(
                Ellipse(
                    (n.x, n.y),
                    2 * (n.rx + MARK_GAP),
                    2 * (n.ry + MARK_GAP),
                    facecolor="white",
                    edgecolor="black",
                    linewidth=lw,
                    zorder=3,
                )
            )
        ax.add_patch(
            Ellipse(
                (n.x, n.y),
                2 * n.rx,
                2 * n.ry,
                facecolor="white",
                edgecolor="black",
                linewidth=lw,
                zorder=3,
            )
        )
        ax.text(n.x, n.y, n.name, ha="center", va="center", fontsize=NODE_FONT * pt, zorder=4)
    y = lay.height - 16
    ax.plot([20, 44], [y, y], color="black", linewidth=lw)
    ax.text(50, y, "controllable", va="center", fontsize=11 * pt)
    ax.plot([140, 164], [y, y], color="black", linewidth=lw, linestyle=(0, (6 / 1.3, 4 / 1.3)))
    ax.text(170, y, "uncontrollable", va="center", fontsize=11 * pt)
    ax.plot([270, 294], [y, y], color=GREY, linewidth=lw)
    ax.text(300, y, "unobservable", va="center", fontsize=11 * pt, color=GREY)
    # twice the layout resolution, but keep huge drawings below ~25 megapixels
    scale = min(2.0, math.sqrt(2.5e7 / max(1.0, lay.width * lay.height)))

    def produce(tmp: str) -> None:
        fig.savefig(tmp, format="png", dpi=100 * scale, facecolor="white")

    atomic_write(path, produce)


# --- entry point -----------------------------------------------------------------------


def graphviz_available() -> bool:
    return shutil.which("dot") is not None


def _draw_with_dot(automaton: Drawable, path: PathLike, fmt: str) -> None:
    exe = shutil.which("dot")
    if exe is None:
        raise DrawError("Graphviz 'dot' is not on PATH (install graphviz, or use --engine python)")
    source = dot_text(automaton)

    def produce(tmp: str) -> None:
        try:
            proc = subprocess.run(
                [exe, f"-T{fmt}", "-o", tmp],
                input=source.encode("utf-8"),
                capture_output=True,
                timeout=300,
                check=False,
            )
        except subprocess.TimeoutExpired:
            raise DrawError("Graphviz 'dot' timed out after 300 s") from None
        if proc.returncode != 0:
            msg = proc.stderr.decode("utf-8", "replace").strip().splitlines()
            raise DrawError(
                f"Graphviz 'dot' failed (exit {proc.returncode})" + (f": {msg[0]}" if msg else "")
            )

    atomic_write(path, produce)


def draw(automaton: Drawable, path: PathLike, engine: str = "auto") -> str:
    """Draw ``automaton`` to ``path`` (``.svg`` or ``.png``); returns the engine used.

    ``automaton`` may be a :class:`~swarmdes.des.NondeterministicAutomaton`: one
    initial arrow per initial state, one edge per target.

    ``engine`` is ``"dot"`` (Graphviz, must be on PATH), ``"python"`` (the built-in
    layout; PNG needs matplotlib) or ``"auto"`` (dot if available, else python).
    The file is written atomically.
    """
    fmt = Path(path).suffix.lower().lstrip(".")
    if fmt not in ("svg", "png"):
        raise FormatError(
            f"cannot draw to {('.' + fmt) if fmt else 'a file without extension'}"
            "; use .svg or .png",
            str(path),
        )
    if engine not in DRAW_ENGINES:
        raise ValueError(f"engine must be one of {', '.join(DRAW_ENGINES)}, not {engine!r}")
    if engine == "auto":
        engine = "dot" if graphviz_available() else "python"
    if engine == "dot":
        _draw_with_dot(automaton, path, fmt)
        return "dot"
    lay = layout(automaton)
    if fmt == "svg":
        atomic_write_text(path, svg_text(lay))
    else:
        _render_png(lay, path)
    return "python"
