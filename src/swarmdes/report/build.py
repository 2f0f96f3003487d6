"""Build the reproduction report: ``report.md``, ``report.html`` and ``figures/``.

:func:`write_report` takes the ``results.json`` dict of the experiments layer
(:mod:`swarmdes.experiments.reproduce`) and writes

* Table I with our recovery times beside the paper's, and their correlation
  (:mod:`.tables`);
* the explanation of the trial 1 start-2 row (docs/design.md, the trial 1 start-2
  row: no single strategy that gives the quoted zone-1 path can make start 2
  faster; we report it, we do not tune to it);
* the figures of :mod:`.figures` as PNG and SVG, the recoverability atlas computed
  by :mod:`swarmdes.experiments.atlas` among them;
* the results dict itself, embedded as JSON (DEVELOPERS.md: every report embeds the
  spec that produced it).

The page is one :class:`~.document.Document`, rendered by :mod:`.markdown_page` and
:mod:`.html_page`. The HTML page is self-contained apart from the figure files it
references by relative path. Only ``rows`` is required in ``results``; every other
key is used when present. Rows need ``trial``, ``estimate`` and ``start``;
``run_file`` (relative to the output directory, or to ``runs_dir``) lets the
trajectory and snapshot figures load the full run.

``python -m swarmdes.report.build --demo OUTDIR`` runs Table I on the kinematic
backend with the PID controller (about ten seconds) and writes a report there;
``python -m swarmdes.report.build RESULTS.json OUTDIR`` builds one from a saved file.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..foundation.errors import FormatError, ModelError
from ..foundation.validation import counted
from ..mission.grid import MapSpec
from .document import Document
from .html_page import render_html
from .markdown_page import render_markdown
from .replay import atlas_page_data, replay_data
from .tables import (
    correlation_summary,
    find_row,
    map_of,
    num,
    row_id,
    table_one,
    trial1_start2_explanation,
    within_trial_orders,
)

if TYPE_CHECKING:
    from ..experiments.relaxed_atlas import RelaxedAtlasResult

__all__ = ["write_report", "demo_results", "main", "PAPER_FIGURES", "TRAJECTORY_PANELS"]

#: The paper's figures this report recreates: our figure stem → the paper's caption.
PAPER_FIGURES: dict[str, str] = {
    "map": "Mission area grid map. Zones OR, BZ, and NFZ are cell 13, 1–25 except 13, and Δ. "
    "Zone 13 is divided into sub-zones A–D. Zones 10 and 16 (dark grey) are unsafe. The "
    "star is the base, the quatrefoils the drone swarm, the circles the reference markers.",
    "automaton_G_O": "Model of the inner navigation layer in zone 13, G_O. States A–D model the "
    "sub-zones, U is an unknown state; g_i are signals, m_i movements.",
    "automaton_G_M": "Automaton G_M, modelling the navigation layer: a state per zone, moves m_i "
    "between adjacent zones, the loss l, B13 for the detection of re-entry "
    "(b13). State Δ is unsafe.",
    "automaton_G_E": "G_E, the exploration cycle (omitted in the paper): roaming R, observing "
    "O, awaiting a movement decision M.",
    "automaton_G_D": "G_D, the directional scan (omitted in the paper): north → east → south "
    "→ west, restarted by a move.",
    "rbts": "(Part of the) Recovery Bipartite Transition System T from the post-"
    "desynchronization state estimate ({1,2},{R},{I}).",
    "trajectories": "Recovery trajectories under different initial state estimates. The "
    "quatrefoil is the lost drone's initial position, the arrows the recovery "
    "path taken.",
    "snapshots": "Time-indexed snapshots of the secondary recovery strategy: the drone's return "
    "to the operational region and reconnection with the swarm.",
    "atlas": "Not in the paper: which one- and two-zone estimates of the default map are "
    "recoverable, and their worst-case rank.",
    "relaxed_atlas": "Not in the paper: for every estimate of up to three zones (unsafe zones "
    "included), the probability saved by the strict answer and by the relaxed subset and "
    "observe answers (docs/relaxed.md); per zone, the mean over the estimates holding it.",
}

#: The paper's trajectory figure: (estimate, start zone) of its four panels.
TRAJECTORY_PANELS: tuple[tuple[tuple[int, ...], int], ...] = (
    ((1, 2), 1),
    ((1, 2), 2),
    ((1, 2, 6, 7), 1),
    ((1, 2, 6, 7), 2),
)


def _scenario_of(results: Mapping[str, Any]) -> Any | None:
    """The first row's ScenarioSpec (geometry and swarm of the figures), if readable."""
    from ..sim.scenario import ScenarioSpec

    for r in results.get("rows", []):
        spec = r.get("spec") if isinstance(r, Mapping) else None
        if isinstance(spec, Mapping):
            try:
                return ScenarioSpec.from_dict(spec, source="row spec")
            except ModelError:
                continue
    return None


# --- runs ----------------------------------------------------------------------------------


def _load_run(row: Mapping[str, Any], bases: Sequence[Path]) -> Any | None:
    """The RunResult of a row, or ``None`` when the row has no readable run file."""
    from ..sim.record import RunResult

    name = row.get("run_file")
    if not isinstance(name, str) or not name:
        return None
    p = Path(name)
    candidates = [p] if p.is_absolute() else [b / p for b in bases]
    for c in candidates:
        if c.is_file():
            try:
                return RunResult.load(c)
            except (FormatError, KeyError, TypeError, ModelError):
                return None
    return None


# --- the report ----------------------------------------------------------------------------


def _embedded(results: Mapping[str, Any]) -> dict[str, Any]:
    """What the report embeds: the results dict (rows with their specs) as given."""
    copy: dict[str, Any] = json.loads(json.dumps(results, default=str, allow_nan=False))
    return copy


def write_report(
    out_dir: Path | str,
    results: Mapping[str, Any],
    *,
    runs_dir: Path | str | None = None,
    atlas: bool = True,
    relaxed: RelaxedAtlasResult | None = None,
    title: str = "swarmdes — recovery of drones with discrete-event systems",
) -> list[Path]:
    """Write ``report.md``, ``report.html`` and ``figures/*`` into ``out_dir``.

    Returns every path written (reports first). ``runs_dir`` is another directory in
    which relative ``run_file`` paths are looked up (after ``out_dir`` and
    ``results["results_dir"]``). ``atlas=False`` skips the recoverability atlas
    (300 RBTS solutions, a few seconds). ``relaxed``, the result of
    :func:`swarmdes.experiments.relaxed_atlas.relaxed_atlas` (minutes to compute, so
    the caller passes it), adds the relaxed recoverability atlas.
    """
    from ..foundation.fileio import atomic_write_text
    from ..mission.primary import recover_estimate
    from . import figures as F

    if not isinstance(results, Mapping) or not isinstance(results.get("rows"), list):
        raise ModelError("results: a results dict needs a list under 'rows'")
    out = Path(out_dir)
    figdir = out / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    rows: list[Mapping[str, Any]] = [r for r in results["rows"] if isinstance(r, Mapping)]
    spec = map_of(results)
    bases = [out]
    if isinstance(results.get("results_dir"), str):
        bases.append(Path(results["results_dir"]))
    if runs_dir is not None:
        bases.append(Path(runs_dir))
    written: list[Path] = []
    made: dict[str, bool] = {}

    def fig(stem: str, make: Callable[[Path, float], list[Path]]) -> None:
        # every figure at both IEEE print widths: <stem>.* double, <stem>-1col.* single
        for suffix, width in F.PRINT_SIZES.items():
            written.extend(make(figdir / (stem + suffix), width))
        made[stem] = True

    # runs for the trajectory and snapshot figures
    runs: dict[str, Any] = {}
    for r in rows:
        run = _load_run(r, bases)
        if run is not None:
            runs[row_id(r)] = run

    doc = Document()
    doc.h(1, title)
    backend = results.get("backend")
    controller = results.get("controller")
    meta = []
    if backend:
        meta.append(
            f"runs on backend `{backend}`"
            + (f" with controller `{controller}`" if controller else "")
        )
    if results.get("created"):
        meta.append(f"created {results['created']}")
    vers = results.get("versions")
    if isinstance(vers, Mapping):
        meta.append("versions: " + ", ".join(f"{k} {v}" for k, v in vers.items() if v))
    doc.p(
        "Reproduction of Burns et al., \u201cA Case Study in Recovery of Drones using "
        "Discrete-Event Systems\u201d, with the concrete model of the project's docs/design.md. "
        + ("; ".join(meta)[:1].upper() + "; ".join(meta)[1:] + "." if meta else "")
    )

    # -- Table I
    doc.h(2, "Table I: recovery performance")
    header, body, align = table_one(rows)
    doc.table(header, body, align)
    corr = correlation_summary(results)

    def r_text(x: Any) -> str:
        return "undefined" if num(x) is None else f"{float(x):.3f}"

    doc.p(
        f"Correlation of our recovery times with the paper's over the {corr['n']} recoverable "
        f"rows with both: Pearson r = {r_text(corr['pearson_r'])}, Spearman ρ = "
        f"{r_text(corr['spearman_rho'])}. Without the trial 1 start-2 row (explained below): "
        f"r = {r_text(corr['without_t1_s2']['pearson_r'])}, ρ = "
        f"{r_text(corr['without_t1_s2']['spearman_rho'])} (n = {corr['without_t1_s2']['n']})."
    )
    orders = within_trial_orders(rows)
    if orders:
        doc.items(
            f"trial {t}: paper {' < '.join(map(str, p))}, ours {' < '.join(map(str, o))} — "
            + ("same order" if p == o else "different order")
            for t, (p, o) in orders.items()
        )
    doc.p(
        "Recovery time runs from the lost drone's first move out of its initial cell to its "
        "re-entry into the OR (`b13`); secondary time from re-entry to rejoining the swarm. "
        "Absolute times depend on the zone size, speeds and detection radii of the scenario "
        "spec (documented defaults for a Crazyflie-class drone), not on the paper's "
        "unpublished values; what the model fixes is the sequence of moves and searches."
    )
    doc.p(trial1_start2_explanation(results))

    # -- figures
    doc.h(2, "Mission model")
    scen = _scenario_of(results)
    if scen is not None and scen.map == spec:
        from ..sim.geometry import Geometry

        geom = Geometry(spec, scen.zone_size_m, scen.altitude_m)
        fig(
            "map",
            lambda p, w: F.map_figure(
                spec,
                p,
                geometry=geom,
                drones=scen.drones,
                spacing_m=scen.swarm_spacing_m,
                width_in=w,
            ),
        )
    else:
        fig("map", lambda p, w: F.map_figure(spec, p, width_in=w))
    doc.figure("map", "Fig. 1 — " + PAPER_FIGURES["map"])
    fig("automaton_G_O", lambda p, w: F.go_figure(spec, p, width_in=w))
    doc.figure("automaton_G_O", "Fig. 2 — " + PAPER_FIGURES["automaton_G_O"])
    fig("automaton_G_M", lambda p, w: F.gm_figure(spec, p, width_in=w))
    doc.figure("automaton_G_M", "Fig. 3 — " + PAPER_FIGURES["automaton_G_M"])
    fig("automaton_G_E", lambda p, w: F.ge_figure(p, width_in=w))
    doc.figure("automaton_G_E", PAPER_FIGURES["automaton_G_E"])
    fig("automaton_G_D", lambda p, w: F.gd_figure(p, width_in=w))
    doc.figure("automaton_G_D", PAPER_FIGURES["automaton_G_D"])

    doc.h(2, "Primary recovery: the RBTS")
    rec12 = recover_estimate(spec, (1, 2), engine="dfs") if _estimate_ok(spec, (1, 2)) else None
    if rec12 is not None:
        fig("rbts", lambda p, w: F.rbts_figure(rec12, p, width_in=w))
        doc.figure(
            "rbts",
            "Fig. 4 — " + PAPER_FIGURES["rbts"] + " Depth-first construction "
            "with the paper's decision order; the {m_n} branch is pruned because it "
            "leads G_M to Δ, {r} is chosen and {m_n, r} is never explored.",
        )
    doc.h(2, "Recovery trajectories")
    panels = []
    for est, start in TRAJECTORY_PANELS:
        row = find_row(rows, est, start)
        if row is not None and row_id(row) in runs:
            panels.append(runs[row_id(row)])
    if panels:
        fig("trajectories", lambda p, w: F.trajectories_figure(panels, p, width_in=w))
        doc.figure(
            "trajectories",
            "Fig. 5 — " + PAPER_FIGURES["trajectories"] + " Numbered "
            "arrows mark the zone crossings in order (the title lists them, → for m_e); "
            "colour runs from early to late. The short spurs from a cell centre to its "
            "borders are the directional scans of G_D (north, east, south, west: the "
            "drone looks for the next marker), not moves (docs/design.md, the "
            "directional scan).",
        )
    else:
        doc.p(
            "No run files of the paper's four trajectory rows were found; the trajectory "
            "figure is omitted."
        )
    doc.h(2, "Secondary recovery")
    snap_row = find_row(rows, *F.PAPER_SNAPSHOT_RUN)
    snap = runs.get(row_id(snap_row)) if snap_row is not None else None
    if snap is not None:
        times = F.PAPER_SNAPSHOT_TIMES
        fig("snapshots", lambda p, w: F.snapshots_figure(snap, p, times, width_in=w))
        reentry = "never" if snap.t_reentry_s is None else f"at {snap.t_reentry_s:.1f} s"
        rejoin = "never" if snap.t_rejoin_s is None else f"at {snap.t_rejoin_s:.1f} s"
        doc.figure(
            "snapshots",
            "Fig. 6 — " + PAPER_FIGURES["snapshots"] + f" Run `{snap.spec.name}` "
            "(trial 2, start 11) at the paper's instants t = "
            + ", ".join(f"{t:g}" for t in times)
            + " s, read as seconds since the run started: they fit this row of the "
            "paper, whose recovery time is 16.4 s (re-entry near 16 s, rejoin near 20 s). "
            f"In this run the drone re-enters the OR {reentry} and rejoins {rejoin}: a "
            "returning drone rejoins only a swarm that dwells in its sub-zone, not one "
            "passing through (docs/simulation.md, why a returning drone does not rejoin "
            "a moving swarm).",
        )
    else:
        doc.p("No run of trial 2 start 11 was found; the snapshot figure is omitted.")
    atlas_data: dict[str, Any] | None = None
    if atlas:
        from ..experiments.atlas import atlas_grid, atlas_summary, compute_atlas

        doc.h(2, "Recoverability atlas")
        at = compute_atlas(spec)
        atlas_data = atlas_page_data(at)
        fig("atlas", lambda p, w: F.atlas_figure(at, p, width_in=w))
        doc.figure("atlas", PAPER_FIGURES["atlas"])
        doc.items(atlas_summary(at))
        doc.p("Single-zone ranks laid out as the map (north up; ✗ = not recoverable):")
        grid_header, grid_rows = atlas_grid(at)
        doc.table(grid_header, grid_rows, ["c"] * len(grid_header))
    if relaxed is not None:
        doc.h(2, "Relaxed recoverability atlas")
        fig("relaxed_atlas", lambda p, _w: F.relaxed_atlas_figure(relaxed, p))
        doc.figure("relaxed_atlas", PAPER_FIGURES["relaxed_atlas"])
        c = relaxed.counts()
        doc.items(
            [
                f"{counted(c['estimates'], 'estimate')} of up to "
                f"{counted(relaxed.max_zones, 'zone')}: "
                f"{c['strict']} strictly recoverable",
                f"subset saves something of {c['subset']}, observe of {c['observe']}",
                f"observe saves more probability than subset on {c['observe_beats_subset']}",
                f"every relaxed answer verified: {'yes' if relaxed.verified else 'NO'}",
            ]
        )

    # -- the spec that produced the report
    doc.h(2, "Spec")
    embedded = _embedded(results)
    commit = git_commit() or "unknown (not a git checkout)"
    embedded.setdefault("git_commit", commit)
    doc.p(
        f"Made from swarmdes commit `{embedded['git_commit']}`. The results that produced "
        "this report (every row with the scenario spec that produced it, the map and the "
        "versions) are in [results.json](results.json) beside it; the HTML page also "
        'carries them as JSON in `<script id="swarmdes-spec">`, with the runs it replays.'
    )

    md_path, html_path = out / "report.md", out / "report.html"
    atomic_write_text(md_path, render_markdown(doc))
    replays = {rid: replay_data(run) for rid, run in runs.items()}
    atomic_write_text(
        html_path,
        render_html(doc, title, embedded, figures_dir=figdir, replays=replays, atlas=atlas_data),
    )
    return [md_path, html_path, *written]


def _estimate_ok(spec: MapSpec, zones: tuple[int, ...]) -> bool:
    try:
        spec.validate_estimate(zones)
    except ModelError:
        return False
    return True


def git_commit() -> str | None:
    """The commit of the swarmdes source this report came from (``git describe
    --always --dirty``), or ``None`` outside a git checkout."""
    import subprocess

    here = Path(__file__).resolve().parent
    try:
        done = subprocess.run(
            ["git", "-C", str(here), "describe", "--always", "--dirty", "--abbrev=40"],
            capture_output=True,
            text=True,
            timeout=10,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    out = done.stdout.strip()
    return out if done.returncode == 0 and out else None


# --- demo ----------------------------------------------------------------------------------


def demo_results(
    out_dir: Path | str, backend: str = "kinematic", controller: str = "pid", seed: int = 0
) -> dict[str, Any]:
    """Run every Table I row (9 recoverable + trial 4) and return the results dict.

    Uses :func:`swarmdes.experiments.reproduce.reproduce` (which also writes
    ``results.json`` and ``runs/``) on the given backend and controller.
    """
    from ..experiments.reproduce import reproduce

    res = reproduce(out_dir, backend=backend, controller=controller, seed=seed, progress=False)
    return res.results


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m swarmdes.report.build",
        description="Write report.md, report.html and figures/ from Table I results.",
    )
    parser.add_argument(
        "--demo",
        metavar="OUTDIR",
        help="run Table I (kinematic backend, PID) into OUTDIR and report there",
    )
    parser.add_argument(
        "results", nargs="?", help="a results.json written by the experiments layer"
    )
    parser.add_argument("out", nargs="?", help="output directory (default: next to results.json)")
    parser.add_argument("--no-atlas", action="store_true", help="skip the recoverability atlas")
    parser.add_argument(
        "--relaxed-atlas",
        action="store_true",
        help="add the relaxed recoverability atlas (every 1-3 zone estimate; minutes)",
    )
    parser.add_argument("--backend", default="kinematic", choices=("kinematic", "pybullet"))
    parser.add_argument("--controller", default="pid", choices=("pid", "mpc"))
    args = parser.parse_args(argv)
    try:
        if args.demo:
            out = Path(args.demo)
            results = demo_results(out, backend=args.backend, controller=args.controller)
        elif args.results:
            src = Path(args.results)
            try:
                results = json.loads(src.read_text(encoding="utf-8"))
            except OSError as err:
                raise FormatError(f"cannot read results: {err.strerror}", str(src)) from None
            except json.JSONDecodeError as err:
                raise FormatError(f"malformed JSON: {err.msg}", str(src), err.lineno) from None
            out = Path(args.out) if args.out else src.parent
            if not isinstance(results, dict):
                raise FormatError("a results file holds a JSON object", str(src))
            results.setdefault("results_dir", str(src.parent))
        else:
            parser.error("give --demo OUTDIR or RESULTS.json [OUTDIR]")
        relaxed = None
        if args.relaxed_atlas:
            from ..experiments.relaxed_atlas import relaxed_atlas

            relaxed = relaxed_atlas(map_of(results))
        paths = write_report(out, results, atlas=not args.no_atlas, relaxed=relaxed)
    except (ModelError, FormatError) as err:
        print(f"swarmdes: error: {err}", file=sys.stderr)
        return 2
    for p in paths[:2]:
        print(p)
    print(f"{len(paths) - 2} figure files in {paths[0].parent / 'figures'}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
