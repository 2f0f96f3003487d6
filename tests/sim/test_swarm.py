"""The swarm of a hybrid run: slots, inner names, the stack per map, the patrol start."""

from __future__ import annotations

import pytest

pytest.importorskip("numpy")

from swarmdes.mission.grid import MapSpec
from swarmdes.sim.scenario import make_spec
from swarmdes.sim.swarm import InnerNames, SwarmRun, slot_offsets, supervisor_stack_of


def test_slot_offsets_form_a_centred_lattice() -> None:
    slots = slot_offsets(9, 0.5)
    assert len(set(slots)) == 9 and (0.0, 0.0) in slots
    assert sum(x for x, _ in slots) == pytest.approx(0.0)
    assert slot_offsets(1, 0.5) == [(0.0, 0.0)]


def test_inner_names_follow_the_or_zone() -> None:
    names = InnerNames.of(MapSpec(rows=3, cols=3, or_zone=5, unsafe_zones=()))
    assert names.move["e"] == "m5_e" and names.look["n"] == "o_n"
    assert (names.search, names.back) == ("s5", "r5")


def test_supervisor_stack_is_shared_per_map() -> None:
    a = supervisor_stack_of(MapSpec(), "wait")
    assert a is supervisor_stack_of(MapSpec(), "wait")
    nominal, secondary, plant = a
    assert nominal.num_states == 30 and secondary.name == "S_regroup" and plant.num_states == 30


def test_patrol_starts_with_every_drone_signalled_in_the_base() -> None:
    spec = make_spec("paper-t1-s1", controller="pid", drones=4, lost_drone=1)
    run = SwarmRun(spec)
    try:
        assert run.lost == 1 and len(run.drones) == 4
        run.start_patrol(0.0)
        assert [e.event for e in run.events] == ["g_a"] * 4
        assert all(d.mode == "NOMINAL" for d in run.drones) and not run.violations
        assert run.slot_position(0, "A") != run.slot_position(1, "A")
    finally:
        run.backend.close()


def test_slots_are_the_subzone_centre_plus_the_offset() -> None:
    spec = make_spec("paper-t1-s1", controller="pid", drones=4, lost_drone=1)
    run = SwarmRun(spec)
    try:
        for sub in ("A", "B", "C", "D"):
            cx, cy = run.geo.subzone_centre(sub)
            for i, (ox, oy) in enumerate(run.offsets):
                assert run.slot_position(i, sub) == (cx + ox, cy + oy)
    finally:
        run.backend.close()
