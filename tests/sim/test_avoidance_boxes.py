"""The avoidance filter's half-spaces: rebuilt exactly when a drone's discrete state
changes, and the same half-spaces as building every box afresh."""

from __future__ import annotations

import pytest

pytest.importorskip("numpy")

from swarmdes.mission.compass import DIRECTION_VECTORS, DIRECTIONS
from swarmdes.sim.avoidance import Avoidance
from swarmdes.sim.lost import LostDroneAgent
from swarmdes.sim.scenario import ScenarioSpec
from swarmdes.sim.separation import Halfspace
from swarmdes.sim.swarm import SwarmRun

SPEC = ScenarioSpec(drones=4, estimate=(1, 6, 11), start=11, backend="kinematic", controller="pid")


def _avoidance() -> tuple[SwarmRun, Avoidance]:
    run = SwarmRun(SPEC)
    agents = [
        LostDroneAgent(run, run.drones[i], loss)
        for i, loss in zip(run.lost_ids, SPEC.loss_list(), strict=True)
    ]
    return run, Avoidance(run, agents)


def _fresh_box(run: SwarmRun, i: int, sub: str, open_side: str | None) -> list[Halfspace]:
    cx, cy = run.geo.subzone_centre(sub)
    reach = SPEC.zone_size_m / 4 - 0.02
    out = []
    for d in DIRECTIONS:
        if d != open_side:
            ux, uy = DIRECTION_VECTORS[d]
            out.append(Halfspace(i, (ux, uy, 0.0), ux * cx + uy * cy + reach))
    return out


def test_refresh_follows_a_drones_sub_zone_and_move() -> None:
    run, av = _avoidance()
    try:
        av.refresh()
        first = av._hs_offset
        want = [h for d in run.drones for h in _fresh_box(run, d.i, d.subzone, None)]
        assert av.halfspaces == want
        av.refresh()
        assert av._hs_offset is first  # nothing changed: nothing rebuilt
        plain = next(d for d in run.drones if d.i not in av.agents)
        plain.pending_move = "e"
        av.refresh()
        assert av._hs_offset is not first
        box = _fresh_box(run, plain.i, plain.subzone, "e")
        assert [h for h in av.halfspaces if h.drone == plain.i] == box
        plain.subzone = "B"
        av.refresh()
        box = _fresh_box(run, plain.i, "B", "e")
        assert [h for h in av.halfspaces if h.drone == plain.i] == box
    finally:
        run.backend.close()


def test_the_sides_of_a_box_are_shared_by_runs() -> None:
    run_a, a = _avoidance()
    run_b, b = _avoidance()
    try:
        a.refresh()
        b.refresh()
        assert all(x is y for x, y in zip(a.halfspaces, b.halfspaces, strict=True))
    finally:
        run_a.backend.close()
        run_b.backend.close()
