"""Every report figure at both IEEE print widths (3.5 in single column, 7.16 in
double column): text at least 7 pt at print size, no two labels' boxes overlapping
and no text outside the figure, measured with matplotlib's own renderer
(``Text.get_window_extent``) on the figure as saved. In the map and snapshot
figures no marker (drone icon, base star, reference marker) touches a label either."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("matplotlib")

from swarmdes.mission.grid import MapSpec
from swarmdes.report import figures as F
from swarmdes.report.figures import _print as P


@pytest.fixture(scope="module")
def runs() -> dict[str, Any]:
    """The runs of the trajectory and snapshot figures (kinematic backend, PID)."""
    from swarmdes.sim.hybrid import simulate
    from swarmdes.sim.scenario import make_spec

    names = ("t1-s1", "t1-s2", "t3-s1", "t3-s2", "t2-s11")
    return {
        n: simulate(make_spec(f"paper-{n}", controller="pid", backend="kinematic")) for n in names
    }


def _makers(runs: dict[str, Any]) -> dict[str, Callable[[Path, float], list[Path]]]:
    from swarmdes.experiments.atlas import compute_atlas
    from swarmdes.mission.primary import recover_estimate

    spec = MapSpec()
    traj = [runs[k] for k in ("t1-s1", "t1-s2", "t3-s1", "t3-s2")]
    return {
        "map": lambda s, w: F.map_figure(spec, s, width_in=w),
        "automaton_G_O": lambda s, w: F.go_figure(spec, s, width_in=w),
        "automaton_G_M": lambda s, w: F.gm_figure(spec, s, width_in=w),
        "automaton_G_E": lambda s, w: F.ge_figure(s, width_in=w),
        "automaton_G_D": lambda s, w: F.gd_figure(s, width_in=w),
        "rbts": lambda s, w: F.rbts_figure(
            recover_estimate(spec, (1, 2), engine="dfs"), s, width_in=w
        ),
        "trajectories": lambda s, w: F.trajectories_figure(traj, s, width_in=w),
        "snapshots": lambda s, w: F.snapshots_figure(
            runs["t2-s11"], s, F.PAPER_SNAPSHOT_TIMES, width_in=w
        ),
        "atlas": lambda s, w: F.atlas_figure(compute_atlas(spec, pairs=True), s, width_in=w),
    }


#: The figures whose markers are checked against their labels (the drone icons sit on
#: the map there).
MARKER_CHECKED = {"map", "snapshots"}

#: Figure/size pairs whose layout is not yet clean: the check runs and must fail until
#: fixed (none left: every figure has a layout per width).
NOT_YET_CLEAN: set[tuple[str, str]] = set()

CASES = [
    pytest.param(
        name,
        suffix,
        marks=[pytest.mark.xfail(strict=True, reason="layout not yet clean at this width")]
        if (name, suffix) in NOT_YET_CLEAN
        else [],
        id=f"{name}{suffix or '-2col'}",
    )
    for name in (
        "map",
        "automaton_G_O",
        "automaton_G_M",
        "automaton_G_E",
        "automaton_G_D",
        "rbts",
        "trajectories",
        "snapshots",
        "atlas",
    )
    for suffix in P.PRINT_SIZES
]


@pytest.mark.parametrize(("name", "suffix"), CASES)
def test_figure_prints_cleanly(
    name: str, suffix: str, runs: dict[str, Any], tmp_path: Path
) -> None:
    width = P.PRINT_SIZES[suffix]
    with P.capture_figures() as got:
        paths = _makers(runs)[name](tmp_path / (name + suffix), width)
    assert [p.suffix for p in paths] == [".png", ".svg", ".pdf"]
    assert paths[2].read_bytes()[:5] == b"%PDF-"
    assert got, "the figure was not saved through save_print"
    for _stem, fig in got:
        assert fig.get_figwidth() == pytest.approx(width, abs=0.01)
        assert fig.dpi * 0 + P.PNG_DPI == 300
        issues = P.text_issues(fig)
        if name in MARKER_CHECKED:
            assert P.marker_boxes(fig), "no marker found: the check would pass vacuously"
            issues += P.marker_issues(fig)
        assert issues == [], "\n".join(issues)


def test_the_checker_sees_small_fonts_and_overlaps() -> None:
    from swarmdes.foundation.plotting import new_figure

    fig = new_figure(3.5, 2.0)
    ax = fig.add_axes((0.1, 0.1, 0.8, 0.8))
    ax.text(0.5, 0.5, "one label", fontsize=8)
    ax.text(0.52, 0.5, "another", fontsize=8)
    ax.text(0.1, 0.1, "tiny", fontsize=5)
    issues = P.text_issues(fig)
    assert any(i.startswith("overlap: 'one label'") for i in issues)
    assert any(i.startswith("font 5 pt") for i in issues)


def test_the_checker_sees_the_circle_around_a_number() -> None:
    """Numbered circles (the trajectory figure's crossings) overlap when their circles
    do, though their digits do not: the checker measures the circle."""
    from swarmdes.foundation.plotting import new_figure

    fig = new_figure(3.5, 2.0)
    ax = fig.add_axes((0.1, 0.1, 0.8, 0.8))
    ax.set_axis_off()
    circle = {"boxstyle": "circle,pad=0.4", "fc": "white"}
    ax.text(0.5, 0.5, "6", fontsize=8, ha="center", va="center", bbox=circle)
    ax.text(0.545, 0.5, "7", fontsize=8, ha="center", va="center", bbox=circle)
    assert P.text_issues(fig) == ["overlap: '6' and '7'"]
    for t in ax.texts:
        t.set_bbox(None)
    assert P.text_issues(fig) == []


def test_the_checker_sees_markers_over_labels() -> None:
    from swarmdes.foundation.plotting import new_figure

    fig = new_figure(3.5, 2.0)
    ax = fig.add_axes((0.1, 0.1, 0.8, 0.8))
    ax.set_xlim(0, 10)
    ax.set_ylim(0, 10)
    ax.text(2, 5, "A", fontsize=8, ha="center", va="center")
    ax.text(8, 5, "B", fontsize=8, ha="center", va="center")
    ax.scatter([2.0], [5.0], marker=F.quatrefoil(), s=36)  # over A
    ax.plot([8.0], [2.0], marker="*", markersize=9)  # 3 units under B: clear
    issues = P.marker_issues(fig)
    assert issues == ["marker over label: scatter 0 #0 and 'A'"]
    # the star moved onto B: seen too
    ax.lines[0].set_data([8.0], [5.2])
    assert "marker over label: marker * (line 0) and 'B'" in P.marker_issues(fig)
    # a marker clipped away by its axes draws nothing
    ax.lines[0].set_data([80.0], [5.0])
    assert len(P.marker_issues(fig)) == 1


def _campaign_summary() -> tuple[dict[str, Any], dict[str, Any]]:
    """A campaign summary as :func:`swarmdes.experiments.campaign_report.summarize`
    shapes it: nine starts, all but one always successful (the bars at 100 %)."""
    starts = [1, 2, 3, 4, 5, 6, 7, 8, 10]
    table = [{"value": z, "runs": 4, "success_rate": 0.0 if z == 10 else 1.0} for z in starts]
    groups = [[] if z == 10 else [20.0 + z, 24.0 + z, 31.0, 40.0 - z] for z in starts]
    times = [t for g in groups for t in g]
    summary = {"campaigns": [{"name": "demo", "axes": {"start": table}}]}
    samples = {"demo": {"recovery_time_s": times, "by_axis": {"start": groups}}}
    return summary, samples


@pytest.mark.parametrize("suffix", list(P.PRINT_SIZES), ids=["2col", "1col"])
def test_campaign_figures_print_cleanly(suffix: str, tmp_path: Path) -> None:
    width = P.PRINT_SIZES[suffix]
    summary, samples = _campaign_summary()
    with P.capture_figures() as got:
        paths = F.campaign_figures(summary, samples, tmp_path, width_in=width)
    assert sorted(p.name for p in paths if p.suffix == ".png") == [
        "demo-by-start.png",
        "demo-recovery-times.png",
    ]
    assert {p.suffix for p in paths} == {".png", ".svg", ".pdf"}
    assert len(got) == 2
    for _stem, fig in got:
        assert fig.get_figwidth() == pytest.approx(width, abs=0.01)
        assert P.text_issues(fig) == []
        for ax in fig.axes:  # every panel says what its axes are
            assert ax.get_xlabel() and ax.get_ylabel()
    by_start = got[1][1]
    success = by_start.axes[0]
    # the 100 % bars are not pinned to the frame: headroom, and each bar is labelled
    assert success.get_ylim()[1] > 110
    labels = [t.get_text() for t in success.texts]  # the bars' own labels, not ticks
    assert labels.count("100") == 8 and labels.count("0") == 1
