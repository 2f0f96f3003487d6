"""A pure-Python layered layout of an automaton, for pictures without Graphviz.

A small Sugiyama-style drawing: states are put in columns by breadth-first depth from
the initial states, ordered within a column by the barycenter heuristic (a few
alternating sweeps), and transitions are drawn as quadratic Bézier curves that bend
apart when several connect the same two states (or go backwards), with self-loops as
cubic loops around the state. :func:`layout` computes the geometry once, as a
:class:`Layout`; :mod:`swarmdes.des.formats.draw` renders it to SVG or PNG.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass, field

from ..automaton import State
from ..nondeterministic import NondeterministicAutomaton
from .dot import Drawable, drawn_states, edge_groups, initial_states

__all__ = [
    "Point",
    "NodeShape",
    "EdgeShape",
    "Layout",
    "layout",
    "NODE_FONT",
    "EDGE_FONT",
    "MARK_GAP",
]

Point = tuple[float, float]

NODE_FONT = 12.0
EDGE_FONT = 11.0
_CHAR_W = 0.6  # average glyph width / font size for Helvetica-like fonts
MARK_GAP = 4.0


@dataclass
class NodeShape:
    name: str
    x: float
    y: float
    rx: float
    ry: float
    marked: bool
    initial: bool


@dataclass
class EdgeShape:
    source: str
    target: str
    events: list[str]
    controllable: bool
    observable: bool
    path: list[Point]  # 3 points: quadratic Bézier; 4 points: cubic Bézier
    arrow: list[Point]  # triangle: tip, left, right
    label: Point
    label_size: Point

    @property
    def text(self) -> str:
        return ", ".join(self.events)


@dataclass
class Layout:
    name: str
    width: float
    height: float
    nodes: list[NodeShape] = field(default_factory=list)
    edges: list[EdgeShape] = field(default_factory=list)
    #: one (line, triangle) per initial state
    initial_arrows: list[tuple[list[Point], list[Point]]] = field(default_factory=list)

    @property
    def initial_arrow(self) -> tuple[list[Point], list[Point]] | None:
        """The first initial arrow (a deterministic automaton has at most one)."""
        return self.initial_arrows[0] if self.initial_arrows else None


def _text_width(text: str, size: float) -> float:
    return max(1, len(text)) * size * _CHAR_W


def _unit(dx: float, dy: float) -> Point:
    n = math.hypot(dx, dy)
    return (1.0, 0.0) if n == 0 else (dx / n, dy / n)


def _boundary(node: NodeShape, toward: Point) -> Point:
    """Where the ray from the node's centre toward ``toward`` leaves its outline."""
    rx = node.rx + (MARK_GAP if node.marked else 0.0)
    ry = node.ry + (MARK_GAP if node.marked else 0.0)
    ux, uy = _unit(toward[0] - node.x, toward[1] - node.y)
    s = 1.0 / math.sqrt((ux / rx) ** 2 + (uy / ry) ** 2)
    return node.x + ux * s, node.y + uy * s


def _arrow(
    tip: Point, frm: Point, length: float = 10.0, half: float = 4.0
) -> tuple[list[Point], Point]:
    """Arrowhead triangle at ``tip`` pointing away from ``frm``, and its base point."""
    ux, uy = _unit(tip[0] - frm[0], tip[1] - frm[1])
    bx, by = tip[0] - ux * length, tip[1] - uy * length
    return [tip, (bx - uy * half, by + ux * half), (bx + uy * half, by - ux * half)], (bx, by)


def _sample(path: list[Point], steps: int = 16) -> list[Point]:
    """Points along a quadratic (3 points) or cubic (4 points) Bézier curve."""
    out = []
    for i in range(steps + 1):
        t = i / steps
        u = 1 - t
        if len(path) == 3:
            w: tuple[float, ...] = (u * u, 2 * u * t, t * t)
        else:
            w = (u * u * u, 3 * u * u * t, 3 * u * t * t, t * t * t)
        out.append(
            (
                sum(wi * p[0] for wi, p in zip(w, path, strict=True)),
                sum(wi * p[1] for wi, p in zip(w, path, strict=True)),
            )
        )
    return out


def _targets(a: Drawable, s: State) -> Iterator[State]:
    """The successors of ``s``, one per transition (several per event in an NFA)."""
    if isinstance(a, NondeterministicAutomaton):
        for targets in a.enabled(s).values():
            yield from targets
    else:
        yield from a.enabled(s).values()


def _ranks(a: Drawable) -> dict[str, int]:
    rank: dict[str, int] = {}
    roots = initial_states(a) + list(a.states)
    for root in roots:
        assert isinstance(root, str)
        if root in rank:
            continue
        rank[root] = 0
        queue = deque([root])
        while queue:
            s = queue.popleft()
            for t in _targets(a, s):
                assert isinstance(t, str)
                if t not in rank:
                    rank[t] = rank[s] + 1
                    queue.append(t)
    return rank


def _order_layers(a: Drawable, rank: dict[str, int], sweeps: int = 8) -> list[list[str]]:
    depth = max(rank.values(), default=-1) + 1
    layers: list[list[str]] = [[] for _ in range(depth)]
    # breadth-first discovery order as the starting order
    for s in sorted(rank, key=lambda s: rank[s]):
        layers[rank[s]].append(s)
    neighbours: dict[str, set[str]] = {s: set() for s in rank}
    for src, _e, dst in a.transitions:
        if src != dst:
            neighbours[str(src)].add(str(dst))
            neighbours[str(dst)].add(str(src))
    pos = {s: i for layer in layers for i, s in enumerate(layer)}

    def sweep(indices: range, ref: int) -> None:
        for r in indices:
            layer = layers[r]
            keyed = []
            for i, s in enumerate(layer):
                near = [pos[t] for t in neighbours[s] if rank[t] == r + ref]
                keyed.append((sum(near) / len(near) if near else float(i), i, s))
            keyed.sort()
            layers[r] = [s for _, _, s in keyed]
            for i, s in enumerate(layers[r]):
                pos[s] = i

    for k in range(sweeps):
        if k % 2 == 0:
            sweep(range(1, depth), -1)
        else:
            sweep(range(depth - 2, -1, -1), +1)
    return layers


def layout(automaton: Drawable) -> Layout:
    """The geometry of a drawing of ``automaton`` (non-string states relabelled);
    a nondeterministic automaton gets one initial arrow per initial state."""
    a = drawn_states(automaton)
    initials = [str(s) for s in initial_states(a)]
    rank = _ranks(a)
    layers = _order_layers(a, rank)
    groups = edge_groups(a)
    loops: dict[str, list[tuple[bool, bool, list[str]]]] = {}
    for (src, dst, c, o), evs in groups.items():
        if src == dst:
            loops.setdefault(str(src), []).append((c, o, evs))

    nodes: dict[str, NodeShape] = {}
    for s in a.states:
        assert isinstance(s, str)
        w = _text_width(s, NODE_FONT)
        rx = max(18.0, w / 2 + 8)
        ry = rx if rx <= 30 else 20.0
        nodes[s] = NodeShape(s, 0.0, 0.0, rx, ry, s in a.marked, s in initials)

    # columns: width of states plus room for the labels of edges between columns
    gap_labels = [0.0] * len(layers)
    for (src, dst, _c, _o), evs in groups.items():
        if src != dst:
            r = max(rank[str(src)], rank[str(dst)])
            gap_labels[r] = max(gap_labels[r], _text_width(", ".join(evs), EDGE_FONT))
    x = 0.0
    heights = []
    for r, layer in enumerate(layers):
        half = max(nodes[s].rx + MARK_GAP for s in layer)
        if r > 0:
            prev = max(nodes[s].rx + MARK_GAP for s in layers[r - 1])
            x += prev + min(240.0, 60.0 + gap_labels[r]) + half
        y = 0.0
        for s in layer:
            n = nodes[s]
            above = 48.0 if loops.get(s) else 0.0  # loops 0, 2, 3 sit above
            below = 48.0 if len(loops.get(s, [])) > 1 else 0.0
            y += above + n.ry + MARK_GAP
            n.x, n.y = x, y
            y += n.ry + MARK_GAP + below + 46.0
        heights.append(y - 46.0)
    tallest = max(heights, default=0.0)
    for r, layer in enumerate(layers):
        shift = (tallest - heights[r]) / 2
        for s in layer:
            nodes[s].y += shift

    edges: list[EdgeShape] = []
    pairs: dict[tuple[str, str], list[tuple[str, str, bool, bool, list[str]]]] = {}
    for (src, dst, c, o), evs in groups.items():
        if src != dst:
            key = (str(src), str(dst)) if str(src) < str(dst) else (str(dst), str(src))
            pairs.setdefault(key, []).append((str(src), str(dst), c, o, evs))
    for (lo, hi), members in pairs.items():
        p_lo, p_hi = nodes[lo], nodes[hi]
        dx, dy = p_hi.x - p_lo.x, p_hi.y - p_lo.y
        length = math.hypot(dx, dy) or 1.0
        nx, ny = -dy / length, dx / length  # canonical normal (lo -> hi)
        count = len(members)
        for k, (src, dst, c, o, evs) in enumerate(members):
            offset = (k - (count - 1) / 2) * 30.0
            r_src, r_dst = rank[src], rank[dst]
            if count == 1:  # a lone edge is straight unless it goes back, sideways or far
                if r_dst < r_src:
                    offset = 0.22 * length + 12
                elif r_dst == r_src:
                    offset = 0.28 * length + 12
                elif r_dst - r_src > 1:
                    offset = 0.14 * length
            # the apex of a quadratic Bézier lies at half its control point's offset
            mx, my = (p_lo.x + p_hi.x) / 2, (p_lo.y + p_hi.y) / 2
            ctrl = (mx + nx * offset * 2, my + ny * offset * 2)
            s_node, t_node = nodes[src], nodes[dst]
            start = _boundary(s_node, ctrl)
            tip = _boundary(t_node, ctrl)
            tri, base = _arrow(tip, ctrl)
            apex = (
                0.25 * start[0] + 0.5 * ctrl[0] + 0.25 * tip[0],
                0.25 * start[1] + 0.5 * ctrl[1] + 0.25 * tip[1],
            )
            text = ", ".join(evs)
            size = (_text_width(text, EDGE_FONT) + 4, EDGE_FONT + 4)
            bend = (nx, ny) if offset >= 0 else (-nx, -ny)
            if abs(offset) < 1e-9:
                bend = (nx, ny) if ny < 0 or (ny == 0 and nx < 0) else (-nx, -ny)
            push = abs(bend[0]) * size[0] / 2 + abs(bend[1]) * size[1] / 2 + 2
            label = (apex[0] + bend[0] * push, apex[1] + bend[1] * push)
            edges.append(EdgeShape(src, dst, evs, c, o, [start, ctrl, base], tri, label, size))
    # self-loops go where no other edge touches the state (top and bottom first)
    used: dict[str, list[float]] = {s: [] for s in nodes}
    for e in edges:
        for end, pt in ((e.source, e.path[0]), (e.target, e.arrow[0])):
            used[end].append(math.atan2(pt[1] - nodes[end].y, pt[0] - nodes[end].x))
    for q in initials:
        used[q].append(math.pi)
    candidates = [math.radians(d) for d in (-90, 90, -45, -135, 45, 135, 0, 180)]

    def clearance(angle: float, taken: list[float]) -> float:
        return min((abs(math.remainder(angle - t, 2 * math.pi)) for t in taken), default=math.pi)

    for s, loop_groups in loops.items():
        node = nodes[s]
        for c, o, evs in loop_groups:
            theta = max(
                candidates,
                key=lambda ang: (round(clearance(ang, used[s]), 3), -candidates.index(ang)),
            )
            used[s].append(theta)
            reach = max(node.rx, node.ry) + (MARK_GAP if node.marked else 0) + 40.0
            spread = math.radians(32)

            def at(angle: float, dist: float, node: NodeShape = node) -> Point:
                return node.x + math.cos(angle) * dist, node.y + math.sin(angle) * dist

            c1, c2 = at(theta - spread, reach), at(theta + spread, reach)
            start = _boundary(node, at(theta - 0.45, 100.0))
            tip = _boundary(node, at(theta + 0.45, 100.0))
            tri, base = _arrow(tip, c2)
            text = ", ".join(evs)
            size = (_text_width(text, EDGE_FONT) + 4, EDGE_FONT + 4)
            ux, uy = math.cos(theta), math.sin(theta)
            apex_dist = reach * 0.78
            push = abs(ux) * size[0] / 2 + abs(uy) * size[1] / 2 + 3
            label = at(theta, apex_dist + push)
            edges.append(EdgeShape(s, s, evs, c, o, [start, c1, c2, base], tri, label, size))

    init_arrows = []
    for q in initials:
        node = nodes[q]
        frm = (node.x - node.rx - MARK_GAP - 34.0, node.y)
        tip = _boundary(node, frm)
        tri, base = _arrow(tip, frm)
        init_arrows.append(([frm, base], tri))

    # bounding box -> translate to a margin
    xs: list[float] = []
    ys: list[float] = []
    for n_ in nodes.values():
        extra = MARK_GAP if n_.marked else 0.0
        xs += [n_.x - n_.rx - extra, n_.x + n_.rx + extra]
        ys += [n_.y - n_.ry - extra, n_.y + n_.ry + extra]
        lw = _text_width(n_.name, NODE_FONT) / 2
        xs += [n_.x - lw, n_.x + lw]
    for e in edges:
        curve = _sample(e.path)
        xs += [p[0] for p in curve]
        ys += [p[1] for p in curve]
        xs += [e.label[0] - e.label_size[0] / 2, e.label[0] + e.label_size[0] / 2]
        ys += [e.label[1] - e.label_size[1] / 2, e.label[1] + e.label_size[1] / 2]
    for line, _tri in init_arrows:
        xs.append(line[0][0])
    title_w = _text_width(a.name, 14.0)
    legend_w = 420.0
    if not xs:
        xs, ys = [0.0], [0.0]
    margin, top, bottom = 20.0, 36.0, 34.0
    min_x, min_y = min(xs), min(ys)
    width = max(max(xs) - min_x, title_w, legend_w) + 2 * margin
    height = max(ys) - min_y + top + bottom
    ox, oy = margin - min_x, top - min_y

    def mv(p: Point) -> Point:
        return p[0] + ox, p[1] + oy

    for n_ in nodes.values():
        n_.x, n_.y = mv((n_.x, n_.y))
    for e in edges:
        e.path = [mv(p) for p in e.path]
        e.arrow = [mv(p) for p in e.arrow]
        e.label = mv(e.label)
    moved = [([mv(p) for p in line], [mv(p) for p in tri]) for line, tri in init_arrows]
    ordered = [nodes[str(s)] for s in a.states]
    return Layout(a.name, round(width, 1), round(height, 1), ordered, edges, moved)
