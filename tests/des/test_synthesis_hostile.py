"""Synthesis on the problems a user may give: several plants and several specs sharing
events partly (the flat product's owner/member bookkeeping, src/swarmdes/des/_flat.py,
and the NumPy kernel), plants with events no spec has, specs forbidding
uncontrollable events from their very initial state, uncontrollable self-loops, empty
components, a problem without specs. The supervisor, built by
``Automaton._from_indexed``, must equal libFAUDES's ``SupCon`` of the plant product
against the lifted spec product: the same marked and closed languages and the same
trim product structure (states and transitions); a spec event that no plant has is
refused in one line (docs/limits.md, "Synthesis")."""

from __future__ import annotations

import random
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarmdes.des import Automaton, Event, ModelError
from swarmdes.des.synthesis import SynthesisProblem, synthesize

faudes: Any = pytest.importorskip("faudes")
pytest.importorskip("numpy")
from swarmdes.bench.faudes_bridge import faudes_parallel, to_faudes  # noqa: E402

POOL = (Event("a"), Event("b", False), Event("c"), Event("d", False), Event("e"), Event("f", False))


def _random_automaton(r: random.Random, name: str, events: list[Event]) -> Automaton:
    if r.random() < 0.03:
        return Automaton.empty(name, events)
    states = [f"{name}{k}" for k in range(r.randint(1, 4))]
    density = r.choice([0.3, 0.6, 0.9])  # sparse ones block, dense ones loop
    trans = [(s, e.name, r.choice(states)) for s in states for e in events if r.random() < density]
    marked = frozenset(s for s in states if r.random() < 0.8)
    return Automaton(name, tuple(states), tuple(events), tuple(trans), states[0], marked)


def random_problem(seed: int) -> tuple[list[Automaton], list[Automaton]]:
    """One to three plants over random sub-alphabets; none to three specs, each either
    random (over the plants' events, now and then one no plant has) or a plant with
    transitions cut and its marking changed (so that supervisors are not all empty)."""
    r = random.Random(seed)
    events = list(POOL[: r.randint(2, 6)])
    plants = [
        _random_automaton(r, f"P{j}", [e for e in events if r.random() < 0.7] or events[:1])
        for j in range(r.randint(1, 3))
    ]
    in_plants = {e.name for p in plants for e in p.events}
    specs = []
    for j in range(r.randint(0, 3)):
        base = r.choice(plants)
        if r.random() < 0.5 and base.states:
            keep = [t for t in base.transitions if r.random() < 0.75]
            marked = frozenset(f"k{q}" for q in base.states if r.random() < 0.8)
            specs.append(
                Automaton(
                    f"S{j}",
                    tuple(f"k{q}" for q in base.states),
                    base.events,
                    tuple((f"k{s}", e, f"k{t}") for s, e, t in keep),
                    f"k{base.initial}",
                    marked,
                )
            )
            continue
        pool = [e for e in events if e.name in in_plants] if r.random() < 0.9 else events
        specs.append(
            _random_automaton(r, f"S{j}", [e for e in pool if r.random() < 0.6] or pool[:1])
        )
    return plants, specs


def _closed(g: Any) -> Any:
    h = faudes.Generator(g)
    faudes.Accessible(h)
    h.InjectMarkedStates(h.States())
    return h


def libfaudes_supervisor(plants: list[Automaton], specs: list[Automaton]) -> Any:
    plant = faudes_parallel([to_faudes(p) for p in plants])
    spec = faudes.Generator(faudes_parallel([to_faudes(s) for s in specs]) if specs else plant)
    faudes.InvProject(spec, plant.Alphabet())
    out = faudes.Generator()
    faudes.SupCon(plant, spec, out)
    return out


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**32), st.sampled_from(["python", "numpy"]))
def test_the_supervisor_of_many_plants_and_specs_is_libfaudes_supcon(
    seed: int, method: str
) -> None:
    plants, specs = random_problem(seed)
    in_plants = {e.name for p in plants for e in p.events}
    foreign = sorted({e.name for s in specs for e in s.events} - in_plants)
    problem = SynthesisProblem(tuple(plants), tuple(specs), "sup", method, verify=True)
    if foreign:
        with pytest.raises(ModelError, match="not in the alphabet of plant") as err:
            synthesize(problem)
        assert "\n" not in str(err.value) and repr(foreign[0]) in str(err.value)
        return
    res = synthesize(problem)
    sup, ref = res.supervisor, libfaudes_supervisor(plants, specs)
    assert (sup.num_states, sup.num_transitions) == (ref.Size(), ref.TransRelSize())
    assert (res.states, res.transitions) == (ref.Size(), ref.TransRelSize())
    if sup.is_empty:
        return
    ours = to_faudes(sup)
    assert faudes.LanguageEquality(ours, ref)
    assert faudes.LanguageEquality(_closed(ours), _closed(ref))
    assert res.controllable and res.nonblocking
    # the index-built automaton answers as the checked constructor's would
    checked = Automaton(sup.name, sup.states, sup.events, sup.transitions, sup.initial, sup.marked)
    assert all(checked.enabled(s) == sup.enabled(s) for s in sup.states)


def test_a_spec_whose_initial_state_forbids_an_uncontrollable_plant_event_empties_it() -> None:
    a, u = Event("a"), Event("u", False)
    plant = Automaton("G", ("g",), (a, u), (("g", "a", "g"), ("g", "u", "g")), "g", {"g"})
    spec = Automaton("K", ("k",), (a, u), (("k", "a", "k"),), "k", {"k"})
    for method in ("python", "numpy"):
        res = synthesize(SynthesisProblem((plant,), (spec,), "sup", method))
        assert res.supervisor.is_empty and res.states == 0
    assert libfaudes_supervisor([plant], [spec]).Size() == 0
