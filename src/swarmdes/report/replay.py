"""The data the interactive page replays: runs and the recoverability atlas as plain
JSON-ready dicts (rendering only; the page's script, :mod:`.page_script`, draws them).

A replay keeps every ``stride``-th sample of the run (the run's own samples, not an
interpolation), so a position the page draws at time ``t`` is the run's sample there.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..experiments.atlas import Atlas
    from ..sim.record import RunResult

__all__ = ["REPLAY_HZ", "replay_data", "atlas_page_data"]

#: Samples per second kept in a replay (the page draws at most this often).
REPLAY_HZ = 10.0


def _map_data(spec: Any, zone_size_m: float) -> dict[str, Any]:
    return {
        "rows": spec.rows,
        "cols": spec.cols,
        "zone_size_m": zone_size_m,
        "or_zone": spec.or_zone,
        "unsafe": list(spec.unsafe_zones),
    }


def replay_data(run: RunResult, hz: float = REPLAY_HZ) -> dict[str, Any]:
    """One run as the page replays it: the map, the kept samples (``t`` and x, y of
    every drone in metres, to the millimetre), the sample indices they came from, and
    the lost drone's events with the mode each ran in."""
    ts = run.times
    if len(ts) > 1:
        dt = max((ts[-1] - ts[0]) / (len(ts) - 1), 1e-9)
        span = hz * dt  # samples kept per sample; 1 / span overflows for hz near 0
        stride = len(ts) if span * len(ts) <= 1.0 else max(1, round(1.0 / span))
    else:
        stride = 1
    keep = list(range(0, len(ts), stride))
    if ts and keep[-1] != len(ts) - 1:
        keep.append(len(ts) - 1)
    return {
        "name": run.spec.name,
        "map": _map_data(run.spec.map, run.spec.zone_size_m),
        "lost": run.lost_drone,
        "index": keep,
        "t": [round(ts[k], 4) for k in keep],
        "xy": [[[round(p[0], 3), round(p[1], 3)] for p in run.positions[k]] for k in keep],
        "events": [
            {"t": round(e.t, 4), "event": e.event, "mode": e.mode}
            for e in run.events
            if e.drone == run.lost_drone
        ],
        "t_reentry_s": run.t_reentry_s,
        "t_rejoin_s": run.t_rejoin_s,
    }


def atlas_page_data(atlas: Atlas) -> dict[str, Any]:
    """Every atlas estimate with its verdict, rank and, where recoverable, the moves
    from each zone of the estimate (from the ``dfs`` engine, the paper's order)."""
    from ..foundation.errors import SwarmdesError
    from ..mission.primary import recover_estimate

    spec = atlas.map
    entries = []
    for e in [*atlas.singles.values(), *atlas.pairs.values()]:
        moves: dict[str, list[str]] = {}
        if e.recoverable:
            try:
                rec = recover_estimate(spec, tuple(e.estimate), engine="dfs")
                moves = {str(z): list(m) for z, m in rec.moves().items()}
            except SwarmdesError:  # a verdict without its moves still informs
                moves = {}
        entries.append(
            {
                "estimate": list(e.estimate),
                "recoverable": e.recoverable,
                "rank": e.rank,
                "reason": e.reason,
                "moves": moves,
            }
        )
    return {"map": _map_data(spec, 1.0), "engine": atlas.engine, "entries": entries}
