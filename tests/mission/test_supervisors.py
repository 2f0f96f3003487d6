"""The synthesized nominal patrol supervisor and the secondary (regroup) supervisors."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from swarmdes.des import Automaton, Event, ModelError, product
from swarmdes.des.formats import write_model
from swarmdes.des.reach import accessible_states
from swarmdes.des.synthesis import is_controllable, is_nonblocking
from swarmdes.mission.compass import SUBZONES
from swarmdes.mission.inner import inner_plant
from swarmdes.mission.supervisors import (
    PATROL_ORDER,
    REVERSE_PATROL_ORDER,
    check_alphabet,
    nominal_supervisor,
    patrol_spec,
    regroup_supervisor,
    synthesize_patrol,
    wait_supervisor,
)


def _moves(sup: Automaton) -> set[tuple[str, str]]:
    """(from sub-zone, to sub-zone) of every inner move the supervisor allows."""
    out = set()
    for s, e, t in sup.transitions:
        if e.startswith("m13_"):
            out.add((s[0][0], t[0][0]))  # type: ignore[index]
    return out


def test_nominal_is_synthesized_controllable_and_nonblocking() -> None:
    res = synthesize_patrol()
    sup = res.supervisor
    plant = inner_plant()
    assert (res.states, res.transitions) == (30, 73)
    assert res.controllable and res.nonblocking
    # independent of the result's own flags
    assert is_controllable(plant, sup)
    assert is_nonblocking(product(plant, sup))
    assert is_nonblocking(sup)
    # supcon removed exactly the four moves off the route (plant has 77 transitions)
    assert plant.num_transitions - sup.num_transitions == 4
    assert res.to_dict()["supervisor"]["states"] == 30


def test_nominal_enforces_the_patrol_route() -> None:
    sup = nominal_supervisor()
    assert _moves(sup) == {("A", "B"), ("B", "C"), ("C", "D"), ("D", "A")}
    # maximally permissive: searching and returning stay free, also at the route's border
    assert sup.step(sup.initial, "s13") is not None
    at_a_east = next(s for s in sup.states if s[0] == ("A", "M_e"))  # type: ignore[index]
    assert set(sup.enabled(at_a_east)) == {"m13_e", "r13"}
    at_a_south = next(s for s in sup.states if s[0] == ("A", "M_s"))  # type: ignore[index]
    assert set(sup.enabled(at_a_south)) == {"r13"}  # A -> D is off the route


def test_nominal_matches_libfaudes_supcon(tmp_path: Path) -> None:
    faudes = pytest.importorskip("faudes")
    res = synthesize_patrol()
    paths = {}
    for a in (res.plant, res.spec, res.supervisor):
        paths[a.name] = tmp_path / f"{a.name}.gen"
        write_model(a, paths[a.name])
    plant = faudes.System(str(paths[res.plant.name]))
    spec = faudes.Generator(str(paths[res.spec.name]))
    faudes.InvProject(spec, plant.Alphabet())
    theirs = faudes.System()
    faudes.SupCon(plant, spec, theirs)
    ours = faudes.System(str(paths[res.supervisor.name]))
    assert (theirs.Size(), theirs.TransRelSize()) == (30, 73)
    assert faudes.LanguageEquality(ours, theirs)
    assert faudes.IsControllable(plant, ours)
    assert faudes.IsNonblocking(ours)


def test_patrol_spec_rejects_bad_routes() -> None:
    with pytest.raises(ModelError, match="not adjacent"):
        patrol_spec(order=("A", "C", "B", "D"))
    with pytest.raises(ModelError, match="each of A, B, C, D once"):
        patrol_spec(order=("A", "B", "C"))
    spec = patrol_spec()
    assert spec.marked == frozenset({"A"})  # the base


def test_wait_supervisor_never_moves() -> None:
    sup = wait_supervisor()
    plant = inner_plant()
    assert sup.num_states == 2
    assert sup.step("searching", "s13") == "returning"
    assert sup.step("returning", "r13") == "searching"
    assert sup.step("searching", "r13") is None and sup.step("returning", "s13") is None
    assert not any(e.startswith("m13_") for _s, e, _t in sup.transitions)
    assert set(sup.event_names) == set(plant.event_names)
    loop = product(plant, sup)
    assert is_controllable(plant, sup) and is_nonblocking(loop)
    # in the closed loop the drone never leaves the sub-zone its signal named
    states: list[Any] = list(loop.states)
    for (zone, _x), _r in states:
        assert zone in ("U", *SUBZONES)
    transitions: list[Any] = list(loop.transitions)
    for (p, _r), e, (q, _r2) in transitions:
        if p[0] != "U":
            assert p[0] == q[0], (p, e, q)


def test_reverse_patrol_option() -> None:
    sup = regroup_supervisor(strategy="reverse")
    assert _moves(sup) == {("A", "D"), ("D", "C"), ("C", "B"), ("B", "A")}
    assert is_controllable(inner_plant(), sup)
    assert REVERSE_PATROL_ORDER == ("D", "C", "B", "A")  # the paper's second strategy
    assert PATROL_ORDER == ("A", "B", "C", "D")
    with pytest.raises(ModelError, match="unknown regroup strategy"):
        regroup_supervisor(strategy="circle")


def test_check_alphabet() -> None:
    plant = inner_plant()
    check_alphabet(nominal_supervisor(), plant)
    wrong = wait_supervisor().replace(
        events=tuple(
            Event(e.name, not e.controllable, e.observable) if e.name == "g_a" else e
            for e in wait_supervisor().events
        )
    )
    with pytest.raises(
        ModelError, match="'g_a' is controllable/observable but uncontrollable/observable in plant"
    ):
        check_alphabet(wrong, plant)
    extra = Automaton("X", ("q",), (Event("zz"),), (), "q")
    with pytest.raises(ModelError, match="'zz' is not an event of plant"):
        check_alphabet(extra, plant)
    small = Automaton("Y", ("q",), (Event("s13"),), (("q", "s13", "q"),), "q")
    check_alphabet(small, plant, exact=False)
    with pytest.raises(ModelError, match="missing"):
        check_alphabet(small, plant)


def test_every_nominal_state_is_reachable_and_marked_at_the_base() -> None:
    sup = nominal_supervisor()
    assert accessible_states(sup) == set(sup.states)
    assert sup.marked == frozenset({(("A", "R"), "A")})


def test_the_run_supervisors_are_the_checked_synthesis_results() -> None:
    # nominal_supervisor and the reverse regroup skip synthesize_patrol's two checks;
    # the automata must be those it checks.
    def same(a: Automaton, b: Automaton) -> bool:
        return (a.name, a.states, a.events, a.transitions, a.initial, a.marked) == (
            b.name, b.states, b.events, b.transitions, b.initial, b.marked,
        )  # fmt: skip

    checked = synthesize_patrol()
    assert checked.controllable and checked.nonblocking
    assert same(nominal_supervisor(), checked.supervisor)
    reverse = synthesize_patrol(order=REVERSE_PATROL_ORDER, name="S_regroup_reverse")
    assert same(regroup_supervisor(strategy="reverse"), reverse.supervisor)
