"""Supervisor synthesis and its checks, against libFAUDES and published figures."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarmdes.des import Automaton, Event, ModelError, lift, product
from swarmdes.des import _kernels as kernels
from swarmdes.des._kernels import product as kernel_product
from swarmdes.des.language import are_equivalent, is_included
from swarmdes.des.synthesis import (
    SynthesisProblem,
    _kernel_component,
    blocking_states,
    controllability_counterexample,
    is_controllable,
    is_nonblocking,
    supcon,
    supcon_many,
    synthesize,
)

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
fx = _load("fixtures")

# ../shared/benchmarks/des next to the repository (override: SWARMDES_BENCHMARKS).
BENCH = (
    Path(
        os.environ.get(
            "SWARMDES_BENCHMARKS", Path(__file__).resolve().parents[3] / "shared" / "benchmarks"
        )
    )
    / "des"
)
EXPECTED = json.loads((BENCH / "expected.json").read_text()) if BENCH.exists() else {}
needs_bench = pytest.mark.skipif(not BENCH.exists(), reason="shared benchmark models absent")


def load_dir(name: str) -> tuple[list[Automaton], list[Automaton]]:
    """Benchmark components, read by our .gen reader when present, else by libFAUDES."""
    root = BENCH / name
    try:
        from swarmdes.des.formats import read_model
    except ImportError:  # the formats module is written by another engineer
        return fb.load_model_dir(root)
    plants = [read_model(p) for p in sorted(root.glob("plant-*.gen"))]
    specs = [read_model(p) for p in sorted(root.glob("spec-*.gen"))]
    return plants, specs


def same_as_faudes(ours: Automaton, theirs: object) -> bool:
    """Language equality (L and L_m), decided by libFAUDES and by our own check."""
    by_faudes = fb.faudes_same_languages(fb.to_faudes(ours), theirs)
    by_us = are_equivalent(ours, fb.from_faudes(theirs))
    assert by_faudes == by_us, "libFAUDES and are_equivalent disagree"
    return by_faudes


# ---------------------------------------------------------------------------------
# published figures


@pytest.mark.parametrize("method", ["python", "numpy"])
def test_small_factory_supervisor_is_12_states_24_transitions(method: str) -> None:
    plants, specs = fx.small_factory()
    res = synthesize(SynthesisProblem(tuple(plants), tuple(specs), method=method))
    assert (res.states, res.transitions) == fx.SMALL_FACTORY_SUPER
    assert res.controllable and res.nonblocking
    assert product(*plants).num_states == 9 and product(*plants).num_transitions == 24
    assert same_as_faudes(res.supervisor, fb.faudes_supcon(plants, specs))


@pytest.mark.parametrize("method", ["python", "numpy"])
def test_transfer_line_supervisor_is_28_states_65_transitions(method: str) -> None:
    plants, specs = fx.transfer_line()
    res = synthesize(SynthesisProblem(tuple(plants), tuple(specs), method=method))
    assert (res.states, res.transitions) == fx.TRANSFER_LINE_SUPER
    assert same_as_faudes(res.supervisor, fb.faudes_supcon(plants, specs))


@needs_bench
@pytest.mark.parametrize("model", ["agv", "swarm_aggregation", "swarm_clustering"])
@pytest.mark.parametrize("method", ["python", "numpy"])
def test_benchmark_models_match_expected_and_libfaudes(model: str, method: str) -> None:
    plants, specs = load_dir(model)
    want = EXPECTED[model]
    assert (len(plants), len(specs)) == (want["plants"], want["specs"])
    assert product(*plants).num_states == want["plant_states"]
    res = synthesize(SynthesisProblem(tuple(plants), tuple(specs), method=method))
    assert (res.states, res.transitions) == (want["supcon_states"], want["supcon_transitions"])
    assert res.controllable is True and res.nonblocking is True
    sup = res.supervisor
    assert (sup.num_states, sup.num_transitions) == (res.states, res.transitions)
    assert same_as_faudes(sup, fb.faudes_supcon(plants, specs))


@pytest.mark.parametrize(("n", "capacity"), [(3, 1), (4, 2), (3, 3)])
def test_factory_line_matches_libfaudes(n: int, capacity: int) -> None:
    plants, specs = fx.factory_line(n, capacity)
    ref = fb.faudes_supcon(plants, specs)
    for method in ("python", "numpy"):
        sup = supcon_many(plants, specs, method=method)
        assert (sup.num_states, sup.num_transitions) == (ref.Size(), ref.TransRelSize())
        assert same_as_faudes(sup, ref)


# ---------------------------------------------------------------------------------
# the kernel against the reference, exactly


def _as_sets(a: Automaton) -> tuple[frozenset, frozenset, frozenset, object]:  # type: ignore[type-arg]
    return frozenset(a.states), frozenset(a.transitions), a.marked, a.initial


@pytest.mark.parametrize(("n", "capacity"), [(2, 1), (3, 2), (4, 1)])
def test_kernel_equals_reference_state_for_state(n: int, capacity: int) -> None:
    plants, specs = fx.factory_line(n, capacity)
    py = supcon_many(plants, specs, method="python")
    nu = supcon_many(plants, specs, method="numpy")
    assert _as_sets(py) == _as_sets(nu)
    single_py = supcon(product(*plants), product(*specs), method="python")
    single_nu = supcon(product(*plants), product(*specs), method="numpy")
    assert _as_sets(single_py) == _as_sets(single_nu) == _as_sets(py)


def test_kernel_paths_agree(monkeypatch: pytest.MonkeyPatch) -> None:
    """Dense vs hash index, matrix vs per-event expansion, compaction: same result."""
    plants, specs = fx.factory_line(4, 2)
    ref = _as_sets(supcon_many(plants, specs, method="python"))
    monkeypatch.setattr(kernel_product, "DENSE_LIMIT", 0)  # hash index
    assert _as_sets(supcon_many(plants, specs, method="numpy")) == ref
    monkeypatch.setattr(kernel_product, "MATRIX_LIMIT", 0)  # event-by-event expansion
    assert _as_sets(supcon_many(plants, specs, method="numpy")) == ref
    monkeypatch.setattr(kernel_product, "DENSE_LIMIT", 1 << 22)
    monkeypatch.setattr(kernel_product, "MATRIX_LIMIT", 1 << 40)  # matrices only
    assert _as_sets(supcon_many(plants, specs, method="numpy")) == ref
    # Group compaction (code overflow): a twin of MACH1 moving in lock step keeps the
    # reachable plant at 27 states while the flat code space is 1296 > limit > 432.
    plants, specs = fx.factory_line(3, 1)
    plants.append(plants[0].renamed("MACH1twin"))
    ref = _as_sets(supcon_many(plants, specs, method="python"))
    monkeypatch.setattr(kernel_product, "_CODE_LIMIT", 1000)
    assert _as_sets(supcon_many(plants, specs, method="numpy")) == ref
    monkeypatch.setattr(kernel_product, "_CODE_LIMIT", 60)  # too small even after compaction
    with pytest.raises(MemoryError):
        supcon_many(plants, specs, method="numpy")


def test_hash_index_round_trip() -> None:
    rng = np.random.default_rng(7)
    keys = np.unique(rng.integers(0, 2**40, 50_000))
    rng.shuffle(keys)
    idx = kernels.HashIndex(16)  # forces several rehashes
    idx.insert(keys[:30_000], np.arange(30_000))
    idx.insert(keys[30_000:], np.arange(30_000, keys.size))
    assert (idx.lookup(keys) == np.arange(keys.size)).all()
    absent = keys + 2**41
    assert (idx.lookup(absent) == -1).all()


# ---------------------------------------------------------------------------------
# random automata vs libFAUDES

POOL = ("a", "b", "c", "d")


@st.composite
def alphabets(draw: st.DrawFn) -> tuple[Event, ...]:
    k = draw(st.integers(2, 4))
    flags = draw(st.lists(st.booleans(), min_size=k, max_size=k))
    return tuple(Event(n, c) for n, c in zip(POOL[:k], flags, strict=True))


@st.composite
def automata(
    draw: st.DrawFn, events: tuple[Event, ...], name: str = "G", max_states: int = 6
) -> Automaton:
    n = draw(st.integers(1, max_states))
    states = tuple(f"{name.lower()}{i}" for i in range(n))
    trans = []
    for s in states:
        for e in events:
            if draw(st.integers(0, 9)) < 7:  # dense enough to be interesting
                trans.append((s, e.name, states[draw(st.integers(0, n - 1))]))
    marked = draw(st.sets(st.sampled_from(states), min_size=1))
    return Automaton(name, states, events, tuple(trans), states[0], frozenset(marked))


@st.composite
def problems(draw: st.DrawFn) -> tuple[Automaton, Automaton]:
    """A plant and a spec: either independent (over a sub-alphabet) or the plant with
    some transitions cut and a changed marking (so supervisors are rarely empty)."""
    events = draw(alphabets())
    plant = draw(automata(events, "G"))
    if draw(st.booleans()):
        sub = draw(st.sets(st.sampled_from(events), min_size=1))
        spec_events = tuple(e for e in events if e in sub)
        return plant, draw(automata(spec_events, "K"))
    keep = [t for t in plant.transitions if draw(st.integers(0, 3)) > 0]
    marked = draw(st.sets(st.sampled_from(plant.states), min_size=1))
    spec = Automaton(
        "K",
        tuple(f"k{s}" for s in plant.states),
        events,
        tuple((f"k{a}", e, f"k{b}") for a, e, b in keep),
        f"k{plant.initial}",
        frozenset(f"k{m}" for m in marked),
    )
    return plant, spec


SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _faudes_pair(plant: Automaton, spec: Automaton) -> tuple[object, object]:
    g = fb.to_faudes(plant)
    k = faudes.Generator(fb.to_faudes(spec))
    faudes.InvProject(k, g.Alphabet())
    return g, k


@SETTINGS
@given(problems(), st.sampled_from(["python", "numpy"]))
def test_random_supcon_equals_libfaudes(pk: tuple[Automaton, Automaton], method: str) -> None:
    plant, spec = pk
    sup = supcon(plant, spec, method=method)
    g, k = _faudes_pair(plant, spec)
    ref = faudes.Generator()
    faudes.SupCon(g, k, ref)
    assert same_as_faudes(sup, ref)
    # libFAUDES returns the same trim product structure.
    assert (sup.num_states, sup.num_transitions) == (ref.Size(), ref.TransRelSize())


@SETTINGS
@given(problems())
def test_random_kernel_equals_reference(pk: tuple[Automaton, Automaton]) -> None:
    plant, spec = pk
    assert _as_sets(supcon(plant, spec, method="numpy")) == _as_sets(
        supcon(plant, spec, method="python")
    )


@SETTINGS
@given(problems())
def test_random_is_controllable_equals_libfaudes(pk: tuple[Automaton, Automaton]) -> None:
    plant, spec = pk
    g, k = _faudes_pair(plant, spec)
    ours = is_controllable(plant, spec)
    assert ours == bool(faudes.IsControllable(g, k))
    witness = controllability_counterexample(plant, spec)
    assert (witness is None) == ours
    if witness is not None:
        *prefix, u = witness.split(" ")
        assert not plant.event(u).controllable
        p, s = plant.initial, spec.initial
        for e in prefix:
            p = plant.step(p, e)
            s = spec.step(s, e) if spec.has_event(e) else s
            assert p is not None and s is not None
        assert plant.step(p, u) is not None and spec.step(s, u) is None


@SETTINGS
@given(st.data())
def test_random_is_nonblocking_equals_libfaudes(data: st.DataObject) -> None:
    g = data.draw(automata(data.draw(alphabets())))
    ours = is_nonblocking(g)
    assert ours == bool(faudes.IsNonblocking(fb.to_faudes(g)))
    assert ours == (not blocking_states(g))


@SETTINGS
@given(st.data())
def test_random_product_equals_libfaudes_parallel(data: st.DataObject) -> None:
    events = data.draw(alphabets())
    a = data.draw(automata(events, "A"))
    sub = data.draw(st.sets(st.sampled_from(events), min_size=1))
    b = data.draw(automata(tuple(e for e in events if e in sub), "B"))
    ref = faudes.Parallel(fb.to_faudes(a), fb.to_faudes(b))
    ours = product(a, b)
    assert ours.num_states == ref.Size() and ours.num_transitions == ref.TransRelSize()
    assert same_as_faudes(ours, ref)
    # The kernel's product, with one extra event that no component has.
    index = {e.name: i for i, e in enumerate(ours.events)}
    comps = [_kernel_component(x, index) for x in (a, b)]
    mode = data.draw(st.sampled_from(["dense", "hash"]))
    prod = kernels.explore_product(comps, len(index) + 1, 2, mode=mode)
    assert prod.n == ours.num_states and prod.src.size == ours.num_transitions
    assert int(prod.marked.sum()) == len(ours.marked)
    assert not (prod.evt == len(index)).any()


# ---------------------------------------------------------------------------------
# algebraic laws


@SETTINGS
@given(st.data())
def test_product_commutes_up_to_language(data: st.DataObject) -> None:
    events = data.draw(alphabets())
    a = data.draw(automata(events, "A"))
    sub = data.draw(st.sets(st.sampled_from(events), min_size=1))
    b = data.draw(automata(tuple(e for e in events if e in sub), "B"))
    ab, ba = product(a, b), product(b, a)
    assert are_equivalent(ab, ba.replace(events=ab.events))
    assert ab.num_states == ba.num_states and ab.num_transitions == ba.num_transitions


@SETTINGS
@given(problems())
def test_supervisor_laws(pk: tuple[Automaton, Automaton]) -> None:
    plant, spec = pk
    sup = supcon(plant, spec)
    assert is_controllable(plant, sup)
    assert is_nonblocking(sup)
    lifted = lift(spec, plant.events)
    assert is_included(sup, lifted) and is_included(sup, plant)  # L_m(S) ⊆ K ∩ L_m(G)
    assert is_included(sup, plant, marked=False)
    again = supcon(plant, sup)
    assert are_equivalent(again, sup)  # idempotent
    if is_controllable(plant, lifted) and is_nonblocking(product(plant, lifted)):
        # A controllable nonblocking spec is its own supremal sublanguage.
        assert are_equivalent(sup, product(plant, lifted).replace(events=plant.events))


# ---------------------------------------------------------------------------------
# hand-made cases, errors, result object


def _u(n: str) -> Event:
    return Event(n, controllable=False)


def test_uncontrollable_escape_empties_supervisor() -> None:
    plant = Automaton(
        "G", ("0", "1"), (Event("a"), _u("u")), (("0", "u", "1"),), "0", frozenset({"0", "1"})
    )
    spec = Automaton("K", ("x",), (_u("u"),), (), "x", frozenset({"x"}))
    for method in ("python", "numpy"):
        assert supcon(plant, spec, method=method).is_empty
    assert controllability_counterexample(plant, spec) == "u"


def test_blocking_state_is_pruned_and_controllable_event_disabled() -> None:
    # 0 -a-> 1 (dead end, unmarked), 0 -b-> 2 marked; a controllable.
    plant = Automaton(
        "G",
        ("0", "1", "2"),
        (Event("a"), Event("b")),
        (("0", "a", "1"), ("0", "b", "2")),
        "0",
        frozenset({"2"}),
    )
    spec = Automaton(
        "K",
        ("k",),
        (Event("a"), Event("b")),
        (("k", "a", "k"), ("k", "b", "k")),
        "k",
        frozenset({"k"}),
    )
    assert blocking_states(plant) == {"1"}
    for method in ("python", "numpy"):
        sup = supcon(plant, spec, method=method)
        assert set(sup.states) == {("0", "k"), ("2", "k")}
        assert sup.initial == ("0", "k")
        assert ("0", "a", "1") not in sup.transitions


def test_spec_event_outside_plant_is_an_error() -> None:
    plant = Automaton("G", ("0",), (Event("a"),), (("0", "a", "0"),), "0", frozenset({"0"}))
    spec = Automaton("K", ("0",), (Event("zz"),), (), "0", frozenset({"0"}))
    with pytest.raises(ModelError, match="zz"):
        supcon(plant, spec)
    with pytest.raises(ModelError, match="zz"):
        is_controllable(plant, spec)
    with pytest.raises(ModelError, match="method"):
        supcon(plant, plant, method="fast")


def test_spec_attributes_come_from_the_plant() -> None:
    plant = Automaton("G", ("0", "1"), (_u("u"),), (("0", "u", "1"),), "0", frozenset({"1"}))
    spec = Automaton("K", ("0",), (Event("u"),), (), "0", frozenset({"0"}))  # says controllable
    assert supcon(plant, spec).is_empty  # u is uncontrollable in the plant: cannot disable


def test_no_specs_means_nonblocking_controllable_part_of_plant() -> None:
    plant = Automaton(
        "G",
        ("0", "1", "2"),
        (Event("a"), _u("u")),
        (("0", "a", "1"), ("1", "u", "2"), ("0", "u", "0")),
        "0",
        frozenset({"0"}),
    )
    for method in ("python", "numpy"):
        res = synthesize(SynthesisProblem((plant,), (), method=method))
        assert set(res.supervisor.states) == {(("0",), ())}


def test_result_is_lazy_and_serialisable() -> None:
    plants, specs = fx.factory_line(3, 1)
    res = synthesize(SynthesisProblem(tuple(plants), tuple(specs), name="fl", method="numpy"))
    assert "build" not in res.timings
    sup = res.supervisor
    assert res.supervisor is sup and "build" in res.timings
    d = res.to_dict()
    assert {k: d[k] for k in ("states", "transitions", "controllable", "nonblocking")} == {
        "states": 48,
        "transitions": 132,
        "controllable": True,
        "nonblocking": True,
    }
    # 108 product states are reachable; 63 are found when the 15 bad ones are not
    # expanded (counted independently in test_pruned_product_size_and_same_supervisor)
    assert d["product_states"] == 63 and d["seconds"] >= 0
    json.dumps(d)  # plain data
    assert sup.name == "fl" and isinstance(sup.initial, tuple) and len(sup.initial[0]) == 3


# ---------------------------------------------------------------------------------
# command line


def test_cli_supcon_writes_supervisor_and_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from swarmdes.cli import main

    formats = pytest.importorskip("swarmdes.des.formats")
    plants, specs = fx.transfer_line()
    pfiles, sfiles = [], []
    for a in plants:
        pfiles.append(str(tmp_path / f"{a.name}.json"))
        formats.write_model(a, pfiles[-1])
    for a in specs:
        sfiles.append(str(tmp_path / f"{a.name}.json"))
        formats.write_model(a, sfiles[-1])
    out = tmp_path / "sup.gen"
    rc = main(["supcon", "--plant", *pfiles, "--spec", *sfiles, "-o", str(out), "--json"])
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    assert set(d) == {"states", "transitions", "seconds", "controllable", "nonblocking"}
    assert (d["states"], d["transitions"]) == fx.TRANSFER_LINE_SUPER
    assert d["controllable"] is True and d["nonblocking"] is True
    written = formats.read_model(out)
    assert are_equivalent(written, supcon_many(plants, specs))


def test_cli_supcon_bad_input_is_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from swarmdes.cli import main

    formats = pytest.importorskip("swarmdes.des.formats")
    bad = tmp_path / "bad.gen"
    bad.write_text("not a generator\n")
    assert main(["supcon", "--plant", str(bad), "-o", str(tmp_path / "x.gen")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("swarmdes: error: ") and str(bad) in err and err.count("\n") == 1
    plant = Automaton("G", ("0",), (Event("a"),), (("0", "a", "0"),), "0", frozenset({"0"}))
    spec = Automaton("K", ("0",), (Event("zz"),), (), "0", frozenset({"0"}))
    formats.write_model(plant, tmp_path / "g.json")
    formats.write_model(spec, tmp_path / "k.json")
    rc = main(
        [
            "supcon",
            "--plant",
            str(tmp_path / "g.json"),
            "--spec",
            str(tmp_path / "k.json"),
            "-o",
            str(tmp_path / "x.gen"),
        ]
    )
    assert rc == 2
    err = capsys.readouterr().err
    assert "zz" in err and err.startswith("swarmdes: error: ")
    assert not (tmp_path / "x.gen").exists()


@needs_bench
def test_cli_bench_synthesis_small(capsys: pytest.CaptureFixture[str]) -> None:
    from swarmdes.cli import main

    assert main(["bench", "synthesis", "--max-states", "0"]) == 0
    out = capsys.readouterr().out
    names = ("agv", "swarm_aggregation", "swarm_clustering")
    rows = {
        line.split()[0]: line.split()
        for line in out.splitlines()
        if line.split()[:1] and (line.split()[0] in names or line.startswith("factory_line"))
    }
    assert set(rows) == {"agv", "swarm_aggregation", "swarm_clustering"}  # family skipped
    # 22,784 reachable product states, 16,612 without expanding the bad ones
    assert rows["agv"][1:4] == ["16612", "4406", "11338"]
    assert "MISMATCH" not in out and "failed" not in out
    assert main(["bench", "synthesis", "--max-states", "-1"]) == 2


def test_des_core_import_loads_no_numpy() -> None:
    code = (
        "import sys, swarmdes.des, swarmdes.des.synthesis, swarmdes.des.language, "
        "swarmdes.des.observers, swarmdes.des._kernels; "
        "assert 'numpy' not in sys.modules, 'numpy imported'"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_synthesis_pauses_the_collector_and_restores_it() -> None:
    import gc

    from swarmdes.foundation.memory import collector_paused

    with collector_paused():
        assert not gc.isenabled()
    assert gc.isenabled()
    plants, specs = fx.small_factory()
    sup = supcon_many(plants, specs)
    assert (sup.num_states, sup.num_transitions) == fx.SMALL_FACTORY_SUPER
    assert gc.isenabled()
