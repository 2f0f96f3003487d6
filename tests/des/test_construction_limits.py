"""Limits of the deterministic constructions (src/swarmdes/des/compose.py ``product``,
synthesis: src/swarmdes/des/_flat.py and the NumPy kernel's ``explore_product``): a
product of k automata of n states can have n^k states (Cassandras & Lafortune 2008,
Sec. 2.3.2). ``max_states`` / ``max_transitions`` (default: no limit) stop them with
the one :class:`ConstructionTooLarge` the nondeterministic constructions raise, and
``swarmdes compose`` / ``swarmdes supcon`` hold them to SWARMDES_MAX_STATES /
SWARMDES_MAX_TRANSITIONS (docs/limits.md). Sizes at the limit are compared with the
unbounded construction, and the unbounded product with libFAUDES's ``Parallel``."""

from __future__ import annotations

import random
import time
from pathlib import Path
from typing import Any

import pytest

from swarmdes.cli import main
from swarmdes.des import Automaton, ConstructionTooLarge, Event, product
from swarmdes.des.formats import write_model
from swarmdes.des.synthesis import METHODS, SynthesisProblem, supcon, supcon_many, synthesize


def ring(k: int, n: int = 10, shared: bool = False) -> Automaton:
    """``n`` states in a cycle on the private event ``e<k>`` (with ``shared``, also
    the uncontrollable ``u`` from state 0 to 1); every state marked."""
    states = tuple(f"s{j}" for j in range(n))
    trans = [(f"s{j}", f"e{k}", f"s{(j + 1) % n}") for j in range(n)]
    events = [Event(f"e{k}")]
    if shared:
        trans.append(("s0", "u", "s1"))
        events.append(Event("u", False))
    return Automaton(f"M{k}", states, tuple(events), tuple(trans), "s0", frozenset(states))


def random_automaton(r: random.Random, name: str) -> Automaton:
    events = [Event("a"), Event("b", False), Event("c"), Event(f"p{name}")]
    states = [f"q{j}" for j in range(r.randint(2, 6))]
    trans = [(s, e.name, r.choice(states)) for s in states for e in events if r.random() < 0.6]
    marked = frozenset(s for s in states if r.random() < 0.6)
    return Automaton(name, tuple(states), tuple(events), tuple(trans), states[0], marked)


def shape(a: Automaton) -> tuple[Any, ...]:
    """What an automaton is, element for element (in order)."""
    return (a.name, a.states, a.events, a.transitions, a.initial, a.marked)


def test_one_error_class_for_every_construction() -> None:
    from swarmdes.des import errors, nondeterministic

    assert ConstructionTooLarge is errors.ConstructionTooLarge
    assert ConstructionTooLarge is nondeterministic.ConstructionTooLarge


@pytest.mark.parametrize("seed", range(12))
def test_product_stops_exactly_past_its_limits(seed: int) -> None:
    r = random.Random(seed)
    parts = [random_automaton(r, f"G{j}") for j in range(r.randint(2, 4))]
    full = product(*parts)
    n, m = full.num_states, full.num_transitions
    # the default, and limits the product meets exactly, change nothing
    assert shape(product(*parts, max_states=None, max_transitions=None)) == shape(full)
    assert shape(product(*parts, max_states=n, max_transitions=m)) == shape(full)
    if n > 1:
        with pytest.raises(ConstructionTooLarge) as err:
            product(*parts, max_states=n - 1)
        e = err.value
        assert (e.operation, e.what, e.limit) == ("product", "states", n - 1)
        assert e.model == "||".join(p.name for p in parts) and "\n" not in str(e)
        assert f"passed {n - 1:,} states" in str(e) and "SWARMDES_MAX_STATES=N" in str(e)
    if m > 0:
        with pytest.raises(ConstructionTooLarge, match=f"passed {m - 1:,} transitions"):
            product(*parts, max_transitions=m - 1)


def test_product_has_the_size_libfaudes_gives() -> None:
    faudes: Any = pytest.importorskip("faudes")
    from swarmdes.bench.faudes_bridge import faudes_parallel, to_faudes

    del faudes
    r = random.Random(7)
    for _ in range(10):
        parts = [random_automaton(r, f"G{j}") for j in range(3)]
        ref = faudes_parallel([to_faudes(p) for p in parts])
        full = product(*parts, max_states=10**6, max_transitions=10**6)
        assert (full.num_states, full.num_transitions) == (ref.Size(), ref.TransRelSize())


def test_a_product_of_eight_ten_state_automata_stops_at_once() -> None:
    start = time.perf_counter()
    with pytest.raises(ConstructionTooLarge, match=r"of M0\|\|M1\|\|M2.*passed 1,000 states"):
        product(*(ring(k) for k in range(8)), max_states=1_000)
    with pytest.raises(ConstructionTooLarge, match="passed 5,000 transitions"):
        product(*(ring(k) for k in range(8)), max_transitions=5_000)
    assert time.perf_counter() - start < 5  # 10^8 states were not built


@pytest.mark.parametrize("method", [m for m in METHODS if m != "auto"])
@pytest.mark.parametrize("seed", range(10))
def test_synthesis_stops_exactly_past_its_limits(method: str, seed: int) -> None:
    if method == "numpy":
        pytest.importorskip("numpy")
    r = random.Random(seed)
    plants = [random_automaton(r, f"P{j}") for j in range(r.randint(1, 3))]
    spec = random_automaton(r, "S")
    spec = spec.replace(
        events=tuple(e for e in spec.events if e.name != "pS"),
        transitions=tuple(t for t in spec.transitions if t[1] != "pS"),
    )
    problem = SynthesisProblem(tuple(plants), (spec,), method=method, verify=False)
    full = synthesize(problem)
    n, m = full.product_states, full.product_transitions
    at = synthesize(problem, max_states=n, max_transitions=m)
    assert (at.states, at.transitions, at.product_states) == (full.states, full.transitions, n)
    assert shape(at.supervisor) == shape(full.supervisor)
    if n > 1:
        with pytest.raises(ConstructionTooLarge) as err:
            synthesize(problem, max_states=n - 1)
        e = err.value
        assert (e.operation, e.what, e.limit) == ("supcon", "states", n - 1)
        assert e.model == "||".join(a.name for a in [*plants, spec])
    if m > 0:
        with pytest.raises(ConstructionTooLarge, match=f"passed {m - 1:,} transitions"):
            synthesize(problem, max_transitions=m - 1)


@pytest.mark.parametrize("method", ["python", "numpy"])
def test_synthesis_of_eight_ten_state_automata_stops_at_once(method: str) -> None:
    if method == "numpy":
        pytest.importorskip("numpy")
    plants = [ring(k, shared=True) for k in range(8)]
    start = time.perf_counter()
    with pytest.raises(ConstructionTooLarge, match=r"supcon of M0\|\|M1\|\|M2\|\|M3\|\|\.\.\."):
        supcon_many(plants, [], method=method, max_states=1_000)
    with pytest.raises(ConstructionTooLarge, match="passed 3,000 transitions"):
        supcon_many(plants, [], method=method, max_transitions=3_000)
    with pytest.raises(ConstructionTooLarge, match="passed 50 states"):
        supcon(product(ring(0), ring(1)), ring(1), method=method, max_states=50)
    assert time.perf_counter() - start < 10


def _cli(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize(
    "command",
    [
        ["compose", "{files}", "-o", "{out}"],
        ["supcon", "--plant", "{files}", "-o", "{out}"],
        ["supcon", "--plant", "{files}", "--spec", "{first}", "-o", "{out}", "--method", "numpy"],
        ["supcon", "--normal", "--plant", "{files}", "-o", "{out}"],
    ],
    ids=["compose", "supcon", "supcon-numpy", "supcon-normal"],
)
def test_compose_and_supcon_of_eight_automata_stop_at_swarmdes_max_states(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    command: list[str],
) -> None:
    if "numpy" in command:
        pytest.importorskip("numpy")
    files = []
    for k in range(8):
        files.append(str(tmp_path / f"m{k}.gen"))
        write_model(ring(k, shared=True), files[-1])
    out = tmp_path / "out.gen"

    def argv(given: list[str]) -> list[str]:
        words: list[str] = []
        for word in command:
            words += {"{files}": given, "{first}": given[:1], "{out}": [str(out)]}.get(word, [word])
        return words

    monkeypatch.setenv("SWARMDES_MAX_STATES", "1000")
    start = time.perf_counter()
    code, stdout, err = _cli(argv(files), capsys)
    assert time.perf_counter() - start < 10
    assert code == 2 and stdout == "" and not out.exists()
    assert err.count("\n") == 1 and err.startswith("swarmdes: error: ")
    assert "too large: it passed 1,000 states" in err and "SWARMDES_MAX_STATES=N" in err
    # within the limits the same command runs: 3 automata, 10^3 states
    code, stdout, err = _cli(argv(files[:3]), capsys)
    assert code == 0 and out.exists() and "1000 states" in stdout, err


def test_compose_limits_the_transitions_too(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    files = []
    for k in range(4):
        files.append(str(tmp_path / f"m{k}.gen"))
        write_model(ring(k), files[-1])
    monkeypatch.setenv("SWARMDES_MAX_TRANSITIONS", "20000")
    code, _, err = _cli(["compose", *files, "-o", str(tmp_path / "p.gen")], capsys)
    assert code == 2 and err.count("\n") == 1
    assert "product of M0||M1||M2||M3 too large: it passed 20,000 transitions" in err
