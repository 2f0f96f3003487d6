"""The report's figures: every function writes a PNG and an SVG that show the model.

SVGs keep their text as text (``svg.fonttype = none``), so the labels a figure must
carry (zone numbers, states, events, decisions) are checked by reading them back.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("matplotlib")

from swarmdes.experiments import atlas as A
from swarmdes.foundation.errors import MissingExtraError as MissingReportExtra
from swarmdes.mission.grid import MapSpec
from swarmdes.mission.navigation import map_automaton
from swarmdes.mission.primary import recover_estimate
from swarmdes.report import figures as F
from swarmdes.report.figures import rbts as R
from swarmdes.report.figures._style import at_time, event_tex, events_tex

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def svg_texts(path: Path) -> list[str]:
    """Every text element of an SVG written by matplotlib, unescaped. A mathtext label
    (``$m_{e}$``) is written glyph by glyph under a comment holding its source: the
    comment stands for it."""
    svg = path.read_text(encoding="utf-8")
    raw = re.findall(r"<text[^>]*>([^<]*)</text>", svg)
    raw += re.findall(r"<!-- (.*\$.*) -->", svg)
    return [t.replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&") for t in raw]


def check_pair(paths: list[Path], stem: Path, min_png: int = 15_000) -> tuple[Path, Path]:
    png, svg = stem.with_name(stem.name + ".png"), stem.with_name(stem.name + ".svg")
    assert paths == [png, svg, stem.with_name(stem.name + ".pdf")]
    data = png.read_bytes()
    assert data[:8] == PNG_MAGIC
    assert len(data) > min_png, f"{png.name} is only {len(data)} bytes"
    assert svg.read_text(encoding="utf-8").lstrip().startswith("<?xml")
    return png, svg


@pytest.fixture(scope="module")
def runs() -> dict[str, object]:
    """Two real runs of trial 1 (kinematic backend, PID): about a second each."""
    from swarmdes.sim.hybrid import simulate
    from swarmdes.sim.scenario import make_spec

    return {
        name: simulate(make_spec(name, controller="pid", backend="kinematic"))
        for name in ("paper-t1-s1", "paper-t1-s2")
    }


def test_map_figure_shows_every_zone_the_nfz_and_the_legend(tmp_path: Path) -> None:
    _png, svg = check_pair(F.map_figure(MapSpec(), tmp_path / "map"), tmp_path / "map")
    texts = svg_texts(svg)
    for z in range(1, 26):
        assert str(z) in texts, f"zone {z} is not labelled"
    assert texts.count("Δ") == 4  # one label on each side of the band
    for sub in "ABCD":
        assert texts.count(sub) == 1  # in the enlarged OR only (the drones fill A on the map)
    assert "unsafe (10, 16)" in texts
    assert "swarm (10 drones)" in texts


def test_map_figure_follows_the_map_spec(tmp_path: Path) -> None:
    spec = MapSpec(rows=3, cols=4, or_zone=6, unsafe_zones=(1,), name="small")
    _png, svg = check_pair(F.map_figure(spec, tmp_path / "m"), tmp_path / "m", min_png=5_000)
    texts = svg_texts(svg)
    assert "12" in texts and "13" not in texts
    assert "unsafe (1)" in texts
    assert "OR (zone 6) enlarged" in texts


def test_quatrefoil_is_a_closed_four_lobed_marker() -> None:
    path = F.quatrefoil()
    verts = path.vertices
    assert tuple(verts[0]) == pytest.approx(tuple(verts[-1]))
    radii = [float((x * x + y * y) ** 0.5) for x, y in verts]
    # four lobes reaching 1 and four waists at the hub (0.3)
    assert max(radii) == pytest.approx(1.0, abs=1e-6)
    assert min(radii) == pytest.approx(0.3, abs=1e-3)
    n = len(radii) - 1  # the last vertex closes the path
    peaks = sum(
        1
        for i in range(n)
        if radii[i] >= radii[(i - 1) % n] and radii[i] > radii[(i + 1) % n] and radii[i] > 0.99
    )
    assert peaks == 4


def test_swarm_formation_fits_in_subzone_a() -> None:
    geom = F.default_geometry()
    slots = F.swarm_formation(geom, 10, 0.35)
    assert len(slots) == 10 and len(set(slots)) == 10
    for x, y in slots:
        assert geom.subzone_at(x, y) == "A"
        assert geom.zone_at(x, y) == 13


def test_gm_figure_draws_every_state_and_transition(tmp_path: Path) -> None:
    _png, svg = check_pair(F.gm_figure(MapSpec(), tmp_path / "gm"), tmp_path / "gm")
    texts = svg_texts(svg)
    a = map_automaton(MapSpec())
    for s in a.states:
        if s != "NFZ":  # Δ is drawn as the band around the grid
            assert str(s) in texts, f"state {s} missing"
    moves = [t for t in a.transitions if t[1].startswith("m_")]
    assert len(moves) == 96
    # the double-column figure labels every move, typeset as the paper does (m_e as
    # m with subscript e); the single-column one names the moves in a key instead
    assert sum(1 for t in texts if re.fullmatch(r"\$m_\{[nesw]\}\$", t)) == len(moves)
    assert texts.count(event_tex("l") + " (lost)") == 2  # from zones 10 and 16
    assert event_tex("b13") in texts


@pytest.mark.parametrize(
    ("name", "labels"),
    [
        (
            "ge",
            ["R", "O", "M", "s_n, s_e, s_s, s_w", "b_n, b_e, b_s, b_w", "m_n, m_e, m_s, m_w, r"],
        ),
        (
            "gd",
            [
                "I",
                "N",
                "E",
                "S",
                "W",
                "s_n",
                "s_e",
                "s_s",
                "s_w",
                "m_n",
                "m_e",
                "m_s",
                "m_w",
                "b_n",
                "b_e",
                "b_s",
                "b_w",
            ],
        ),
        (
            "go",
            [
                "U",
                "A",
                "B",
                "C",
                "D",
                "g_a",
                "g_b",
                "g_c",
                "g_d",
                "m13_e",
                "m13_w",
                "m13_n",
                "m13_s",
            ],
        ),
    ],
)
def test_small_automata_carry_their_labels(tmp_path: Path, name: str, labels: list[str]) -> None:
    stem = tmp_path / name
    make = {
        "ge": lambda: F.ge_figure(stem),
        "gd": lambda: F.gd_figure(stem),
        "go": lambda: F.go_figure(MapSpec(), stem),
    }[name]
    _png, svg = check_pair(make(), stem, min_png=10_000)
    texts = svg_texts(svg)
    for label in labels:
        # event names are typeset as the paper sets them: m_e as m with subscript e
        want = label if len(label) == 1 else events_tex(label.split(", "))
        assert want in texts, f"{name}: {want!r} missing"
    if name == "gd":
        assert texts.count(event_tex("r")) == 4  # the return loop on N, E, S and W
    if name == "go":  # every event of G_O is observable: no legend entry for what is not drawn
        assert "unobservable" not in texts


def test_rbts_tree_matches_the_papers_first_steps() -> None:
    rec = recover_estimate(MapSpec(), (1, 2), engine="dfs")
    root = R._rbts_tree(rec, max_y=5)
    assert root.kind == "Y" and root.label == "({1,2},R,I)"
    # ({1,2},R,I) -{s_n}-> ({1,2},O,N) -Σuc-> ({1,2},M,N)
    ((_e, z0),) = root.children
    assert z0.label.endswith("{s_n} ∪ Σuc") and z0.status == "chosen"
    ((ev, y1),) = z0.children
    assert ev == "s_n" and y1.label == "({1,2},O,N)"
    ((_e, z1),) = y1.children
    ((ev, y2),) = z1.children
    assert ev == "b_n" and y2.label == "({1,2},M,N)"
    zs = [z for _e, z in y2.children]
    assert [z.label.split("\n")[1] for z in zs] == ["{m_n} ∪ Σuc", "{r} ∪ Σuc", "{m_n, r} ∪ Σuc"]
    assert [z.status for z in zs] == ["pruned", "chosen", "unexplored"]
    ((ev, unsafe),) = zs[0].children
    assert ev == "m_n" and unsafe.label == "(Δ,R,I)" and unsafe.status == "unsafe"
    assert zs[2].children == []


def test_rbts_figure_labels_and_engine_check(tmp_path: Path) -> None:
    rec = recover_estimate(MapSpec(), (1, 2), engine="dfs")
    _png, svg = check_pair(F.rbts_figure(rec, tmp_path / "rbts"), tmp_path / "rbts")
    texts = svg_texts(svg)
    for label in (
        "({1,2},R,I)",
        "({1,2},O,N)",
        "({1,2},M,N)",
        "(Δ,R,I)",
        "{m_n} ∪ Σuc",
        "{r} ∪ Σuc",
        "{m_n, r} ∪ Σuc",
        "pruned (leads to Δ)",
        "not explored",
    ):
        assert label in texts, label
    fix = recover_estimate(MapSpec(), (1, 2), engine="fixpoint")
    with pytest.raises(ValueError, match="dfs"):
        F.rbts_figure(fix, tmp_path / "bad")


def test_trajectories_figure_numbers_every_crossing(tmp_path: Path, runs: dict) -> None:
    r1, r2 = runs["paper-t1-s1"], runs["paper-t1-s2"]
    assert r1.moves == ["m_e", "m_e", "m_s", "m_s"]  # the paper's zone-1 path
    stem = tmp_path / "traj"
    _png, svg = check_pair(F.trajectories_figure([r1, r2], stem), stem, min_png=40_000)
    texts = svg_texts(svg)
    numbers = [t for t in texts if t.isdigit() and int(t) <= len(r2.moves)]
    # zone numbers 1..25 appear once per panel; crossing numbers come on top of them
    for n in range(1, len(r2.moves) + 1):
        expected = 2 + (1 if n <= len(r1.moves) else 0) + 1
        assert numbers.count(str(n)) == expected, n
    assert any("recovery" in t and t.endswith(": → → ↓ ↓") for t in texts)
    with pytest.raises(ValueError, match="at least one run"):
        F.trajectories_figure([], tmp_path / "none")


def test_snapshot_times_span_the_secondary_recovery(runs: dict) -> None:
    run = runs["paper-t1-s2"]
    times = F.snapshot_times(run)
    assert times[0] == run.t_reentry_s and times[-1] == run.t_rejoin_s
    assert times == sorted(times) and len(times) == 4


def test_snapshots_figure(tmp_path: Path, runs: dict) -> None:
    run = runs["paper-t1-s2"]
    t0 = run.t_reentry_s
    times = [t0, t0 + 2.0, t0 + 4.0, t0 + 6.0]
    _png, svg = check_pair(
        F.snapshots_figure(run, tmp_path / "snap", times=times), tmp_path / "snap"
    )
    texts = svg_texts(svg)
    titles = [t for t in texts if t.startswith("(")]
    assert titles == [
        f"({c}) t = {run.times[at_time(run.times, t)]:.1f} s"
        for c, t in zip("abcd", times, strict=True)
    ]
    # each title's second line: the event at re-entry, else the lost drone's mode
    assert texts.count("re-entry") == 1 and texts.count("secondary") == 3


def test_snapshot_times_need_a_reentry(runs: dict) -> None:
    from dataclasses import replace

    stalled = replace(runs["paper-t1-s1"], t_reentry_s=None)
    with pytest.raises(ValueError, match="never re-entered"):
        F.snapshot_times(stalled)


# --- the atlas --------------------------------------------------------------------------


@pytest.fixture(scope="module")
def atlas() -> A.Atlas:
    return A.compute_atlas(MapSpec())


def test_atlas_singles(atlas: A.Atlas) -> None:
    assert len(atlas.singles) == 24 and len(atlas.pairs) == 24 * 23 // 2
    bad = {z for z, e in atlas.singles.items() if not e.recoverable}
    assert bad == {10, 16}  # unsafe zones drift into Δ unobservably
    # zone 18: s_n, b_n, m_n, b13 is the quickest way into the OR
    assert atlas.entry(18).rank == 4
    r8, r18 = atlas.entry(8).rank, atlas.entry(18).rank
    assert r8 is not None and r18 is not None and r8 > r18


def test_atlas_pairs_obey_monotonicity(atlas: A.Atlas) -> None:
    """A strategy for {a, b} is one for {a}: the pair is never easier than its members."""
    assert atlas.entry(2, 1).recoverable  # trial 1 of the paper
    for (a, b), e in atlas.pairs.items():
        if 10 in (a, b) or 16 in (a, b):
            assert e.recoverable is False
        if e.recoverable:
            sa, sb = atlas.singles[a], atlas.singles[b]
            assert sa.recoverable and sb.recoverable
            assert e.rank is not None and sa.rank is not None and sb.rank is not None
            assert e.rank >= max(sa.rank, sb.rank), (a, b)


def test_atlas_round_trips_and_renders(tmp_path: Path, atlas: A.Atlas) -> None:
    back = A.Atlas.from_dict(atlas.to_dict())
    assert back.singles == atlas.singles and back.pairs == atlas.pairs
    header, rows = A.atlas_grid(atlas)
    assert len(header) == 5 and rows[2][2] == "OR 13" and rows[1][4] == "10: ✗"
    assert rows[3][2] == "18: 4"
    md = A.atlas_markdown(atlas)
    assert "22 of 24 recoverable" in md
    _png, svg = check_pair(F.atlas_figure(atlas, tmp_path / "atlas"), tmp_path / "atlas")
    texts = svg_texts(svg)
    assert texts.count("✗") == 2 and "4" in texts


# --- the optional extra -------------------------------------------------------------------


def test_missing_matplotlib_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    from swarmdes.foundation import plotting as _mpl

    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(MissingReportExtra, match=r"swarmdes\[report\]"):
        _mpl.matplotlib()


def test_importing_the_report_layer_loads_no_matplotlib() -> None:
    code = (
        "import sys\nimport swarmdes.report.build, swarmdes.report.figures, "
        "swarmdes.report.campaign, swarmdes.report.tables, swarmdes.experiments.atlas"
        "\nprint('matplotlib' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
