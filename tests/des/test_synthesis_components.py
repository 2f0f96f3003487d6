"""Synthesis over several plant and spec components: both methods, the NumPy kernel's
table merging, the exploration that stops at bad states, and the ``auto`` rule.

References: libFAUDES ``SupCon`` on ``Parallel`` of the components, and the product
counted here from :func:`swarmdes.des.compose.product` and ``lift``, not from the
synthesis code.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarmdes.des import Automaton, Event, lift, product
from swarmdes.des import synthesis as synthesis_module
from swarmdes.des._kernels import product as kernel_product
from swarmdes.des.generators import factory_line
from swarmdes.des.language import are_equivalent
from swarmdes.des.synthesis import SynthesisProblem, _estimate, supcon_many, synthesize

faudes = pytest.importorskip("faudes")
np = pytest.importorskip("numpy")


def _load(name: str) -> ModuleType:
    """Import a helper next to this file under a unique name (no package needed)."""
    key = f"_swarmdes_tests_des_{name}"
    if key not in sys.modules:
        spec = importlib.util.spec_from_file_location(key, Path(__file__).with_name(f"{name}.py"))
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules[key] = module
        spec.loader.exec_module(module)
    return sys.modules[key]


fb = _load("faudes_bridge")

POOL = ("a", "b", "c", "d", "e")
SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def _component(draw: st.DrawFn, events: tuple[Event, ...], name: str) -> Automaton:
    """A random deterministic component over a non-empty part of ``events``."""
    sub = draw(st.sets(st.sampled_from(events), min_size=1))
    own = tuple(e for e in events if e in sub)
    n = draw(st.integers(1, 3))
    states = tuple(f"{name.lower()}{i}" for i in range(n))
    trans = [
        (s, e.name, states[draw(st.integers(0, n - 1))])
        for s in states
        for e in own
        if draw(st.integers(0, 9)) < 7
    ]
    marked = draw(st.sets(st.sampled_from(states), min_size=1))
    initial = states[draw(st.integers(0, n - 1))]  # not always the first state
    return Automaton(name, states, own, tuple(trans), initial, frozenset(marked))


@st.composite
def components(draw: st.DrawFn) -> tuple[list[Automaton], list[Automaton]]:
    """1-3 plant components and 0-3 spec components over the plants' events."""
    k = draw(st.integers(2, 5))
    flags = draw(st.lists(st.booleans(), min_size=k, max_size=k))
    events = tuple(Event(n, c) for n, c in zip(POOL[:k], flags, strict=True))
    plants = [draw(_component(events, f"G{i}")) for i in range(draw(st.integers(1, 3)))]
    used = tuple(e for e in events if any(p.has_event(e.name) for p in plants))
    specs = [draw(_component(used, f"K{i}")) for i in range(draw(st.integers(0, 3)))]
    return plants, specs


def pruned_product_size(plants: list[Automaton], specs: list[Automaton]) -> tuple[int, int]:
    """States and transitions of ``plant x lifted spec`` explored from the initial
    state without expanding bad states (an uncontrollable plant event the spec
    forbids), counted on the textbook product automata."""
    plant = product(*plants)
    if plant.initial is None:
        return 0, 0
    spec = lift(product(*specs), plant.events) if specs else None
    if spec is not None and spec.initial is None:
        return 0, 0
    unc = plant.uncontrollable()
    start = (plant.initial, spec.initial if spec is not None else None)
    seen = {start}
    queue = [start]
    n_trans = 0
    for p, s in queue:
        prow = plant.enabled(p)
        srow = spec.enabled(s) if spec is not None else prow
        if any(e in unc and e not in srow for e in prow):
            continue
        for e, p2 in prow.items():
            if e not in srow:
                continue
            nxt = (p2, srow[e] if spec is not None else None)
            n_trans += 1
            if nxt not in seen:
                seen.add(nxt)
                queue.append(nxt)
    return len(seen), n_trans


def _as_sets(a: Automaton) -> tuple[frozenset, frozenset, frozenset, object]:  # type: ignore[type-arg]
    return frozenset(a.states), frozenset(a.transitions), a.marked, a.initial


@SETTINGS
@given(components())
def test_random_components_both_methods_equal_libfaudes(
    parts: tuple[list[Automaton], list[Automaton]],
) -> None:
    plants, specs = parts
    py = supcon_many(plants, specs, method="python")
    nu = supcon_many(plants, specs, method="numpy")
    assert _as_sets(py) == _as_sets(nu)
    with pytest.MonkeyPatch.context() as mp:  # one table per component
        mp.setattr(kernel_product, "MERGE_LIMIT", 0)
        assert _as_sets(supcon_many(plants, specs, method="numpy")) == _as_sets(py)
        mp.setattr(kernel_product, "MATRIX_LIMIT", 0)  # and event by event
        assert _as_sets(supcon_many(plants, specs, method="numpy")) == _as_sets(py)
    if specs:
        ref = fb.faudes_supcon(plants, specs)
        assert (py.num_states, py.num_transitions) == (ref.Size(), ref.TransRelSize())
        assert fb.faudes_same_languages(fb.to_faudes(py), ref)
        assert are_equivalent(py, fb.from_faudes(ref).replace(events=py.events))


@SETTINGS
@given(components())
def test_random_pruned_product_and_unpruned_fixpoint(
    parts: tuple[list[Automaton], list[Automaton]],
) -> None:
    """Both methods explore exactly the pruned product, and the fixpoint on the whole
    reachable product (the kernel told not to stop at bad states) keeps the same
    supervisor."""
    plants, specs = parts
    want = pruned_product_size(plants, specs)
    results = {
        m: synthesize(SynthesisProblem(tuple(plants), tuple(specs), method=m, verify=False))
        for m in ("python", "numpy")
    }
    with pytest.MonkeyPatch.context() as mp:  # the kernel's event-by-event expansion
        mp.setattr(kernel_product, "MATRIX_LIMIT", 0)
        results["numpy, by event"] = synthesize(
            SynthesisProblem(tuple(plants), tuple(specs), method="numpy", verify=False)
        )
    for res in results.values():
        assert (res.product_states, res.product_transitions) == want
    real = kernel_product.explore_product

    def unpruned(*args: object, **kwargs: object) -> object:
        return real(*args, **{**kwargs, "stop_at_bad": False})  # type: ignore[arg-type]

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr("swarmdes.des._kernels.explore_product", unpruned)
        full = synthesize(SynthesisProblem(tuple(plants), tuple(specs), method="numpy"))
    plant = product(*plants)
    whole = product(plant, lift(product(*specs), plant.events)) if specs else plant
    assert full.product_states == whole.num_states >= want[0]
    assert _as_sets(full.supervisor) == _as_sets(results["python"].supervisor)
    assert full.controllable and full.nonblocking


def test_factory_line_pruned_product_sizes() -> None:
    """The bad states cut the factory lines' products: for (3, 1) 63 of 108 states
    are found, for (5, 1) 1,104 of 3,888, with the same supervisor."""
    for (n, c), size in (((3, 1), 63), ((5, 1), 1104), ((4, 2), 1344)):
        plants, specs = factory_line(n, c)
        want = pruned_product_size(plants, specs)
        assert want[0] == size
        for method in ("python", "numpy"):
            res = synthesize(SynthesisProblem(tuple(plants), tuple(specs), method=method))
            assert (res.product_states, res.product_transitions) == want
            assert res.controllable and res.nonblocking


def test_merged_tables_keep_codes_and_numbering() -> None:
    """Merging consecutive component tables leaves every product code and state
    number as it was; only the number of tables changes."""
    plants, specs = factory_line(4, 2)
    problem = SynthesisProblem(tuple(plants), tuple(specs), method="numpy", verify=False)
    alphabet = synthesis_module._plant_alphabet(plants)
    index = {e.name: i for i, e in enumerate(alphabet)}
    unc = [not e.controllable for e in alphabet]
    comps = [synthesis_module._kernel_component(a, index) for a in plants + specs]
    merged = kernel_product.explore_product(comps, len(alphabet), len(plants), unc)
    single = kernel_product.explore_product(comps, len(alphabet), len(plants), unc, merge=False)
    assert len(merged.tables) == 2 and len(single.tables) == len(comps)
    assert (merged.codes == single.codes).all() and (merged.bad == single.bad).all()
    assert (merged.marked == single.marked).all()
    assert (merged.component_states() == single.component_states()).all()

    def triples(p: object) -> set[tuple[int, int, int]]:
        return set(zip(p.src.tolist(), p.evt.tolist(), p.dst.tolist(), strict=True))  # type: ignore[attr-defined]

    assert triples(merged) == triples(single)
    assert synthesize(problem).states == 1029


def test_auto_picks_numpy_from_the_bound_on() -> None:
    plants, specs = factory_line(4, 2)
    bound = _estimate(plants + specs)  # 81 * 27 * 8 = 17,496
    assert bound == 17_496

    def chosen(limit: int) -> str:
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(synthesis_module, "AUTO_NUMPY_STATES", limit)
            return synthesize(SynthesisProblem(tuple(plants), tuple(specs), verify=False)).method

    assert chosen(bound) == "numpy" and chosen(bound + 1) == "python"
    # the default: (4, 2) stays in Python, (4, 3) with a bound of 41,472 goes to NumPy
    default = synthesize(SynthesisProblem(tuple(plants), tuple(specs), verify=False))
    assert default.method == "python"
    plants, specs = factory_line(4, 3)
    assert synthesize(SynthesisProblem(tuple(plants), tuple(specs), verify=False)).method == (
        "numpy"
    )


def _rechecked(a: Automaton) -> Automaton:
    """``a`` rebuilt by the checked constructor (every transition validated)."""
    return Automaton(a.name, a.states, a.events, a.transitions, a.initial, a.marked)


@SETTINGS
@given(components())
def test_supervisors_built_without_checks_equal_the_checked_construction(
    parts: tuple[list[Automaton], list[Automaton]],
) -> None:
    # Automaton._from_indexed skips __post_init__'s checks for the synthesis output;
    # the supervisor it gives must be the automaton the checked constructor gives.
    plants, specs = parts
    for method in ("python", "numpy"):
        sup = supcon_many(plants, specs, method=method)
        ref = _rechecked(sup)
        assert sup.states == ref.states and sup.transitions == ref.transitions
        assert sup.initial == ref.initial and sup.marked == ref.marked
        assert sup.events == ref.events
        assert {s: dict(r) for s, r in sup.delta.items()} == {
            s: dict(r) for s, r in ref.delta.items()
        }
        assert [sup.event(e.name) for e in sup.events] == list(sup.events)
