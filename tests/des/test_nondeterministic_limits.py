"""Limits of the constructions on nondeterministic automata (src/swarmdes/des/
nondeterministic.py): the subset construction of ``n`` states can have ``2^n``
(Cassandras & Lafortune 2008, Sec. 2.3.4, the language ``(a+b)* a (a+b)^(n-1)``), and
a product of many automata multiplies their sizes. ``determinize`` and ``nd_product``
stop past ``max_states`` / ``max_transitions`` with :class:`ConstructionTooLarge`;
``swarmdes convert --determinize`` and ``swarmdes compose`` hold them to the model
files' limits (SWARMDES_MAX_STATES, SWARMDES_MAX_TRANSITIONS) and say so in one line.
The product's enabled-events walk is checked against the definition written out
(every event of the alphabet tried in every state)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarmdes.cli import main
from swarmdes.des import Event, NondeterministicAutomaton, determinize, nd_product
from swarmdes.des.automaton import State, Transition
from swarmdes.des.events import merge_alphabets
from swarmdes.des.formats import write_model
from swarmdes.des.nondeterministic import ConstructionTooLarge, as_nondeterministic


def exploding(n: int) -> NondeterministicAutomaton:
    """``(a+b)* a (a+b)^(n-1)``: n + 1 states; its minimal DFA has 2^n states."""
    states = tuple(f"q{k}" for k in range(n + 1))
    trans = [("q0", "a", "q0"), ("q0", "b", "q0"), ("q0", "a", "q1")]
    for k in range(1, n):
        trans += [(f"q{k}", "a", f"q{k + 1}"), (f"q{k}", "b", f"q{k + 1}")]
    return NondeterministicAutomaton(
        "blow",
        states,
        (Event("a"), Event("b", False)),
        tuple(trans),
        frozenset({"q0"}),
        frozenset({f"q{n}"}),
    )


def test_the_subset_construction_has_2_to_the_n_states_and_stops_at_its_limit() -> None:
    assert determinize(exploding(10)).num_states == 2**10
    assert determinize(exploding(10), max_states=2**10).num_states == 2**10
    start = time.perf_counter()
    with pytest.raises(ConstructionTooLarge) as err:
        determinize(exploding(40), max_states=5_000)
    assert time.perf_counter() - start < 10  # 2^40 states were not built
    e = err.value
    assert (e.operation, e.model, e.what, e.limit) == ("determinize", "blow", "states", 5_000)
    assert "\n" not in str(e) and "passed 5,000 states" in str(e)
    assert "SWARMDES_MAX_STATES" in str(e)
    with pytest.raises(ConstructionTooLarge, match="passed 100 transitions"):
        determinize(exploding(12), max_transitions=100)


def test_the_product_stops_at_its_limits() -> None:
    def ring(k: int) -> NondeterministicAutomaton:
        states = tuple(f"s{j}" for j in range(10))
        trans = tuple((f"s{j}", f"e{k}", f"s{(j + 1) % 10}") for j in range(10))
        return NondeterministicAutomaton(
            f"R{k}", states, (Event(f"e{k}"),), trans, frozenset({"s0"}), frozenset({"s0"})
        )

    # private events interleave: 10 x 10 x 10 states, 3 transitions each
    ab = nd_product(ring(0), ring(1))
    abc = nd_product(ab, ring(2), max_states=1_000, max_transitions=3_000)
    assert (abc.num_states, abc.num_transitions) == (1_000, 3_000)
    with pytest.raises(ConstructionTooLarge, match=r"nd_product of R0.*passed 999 states"):
        nd_product(ab, ring(2), max_states=999)
    with pytest.raises(ConstructionTooLarge, match="passed 2,999 transitions"):
        nd_product(ab, ring(2), max_transitions=2_999)


def test_a_reason_names_a_few_states_not_thousands() -> None:
    states = tuple(f"s{k}" for k in range(2_000))
    trans = tuple(("s0", "a", s) for s in states)
    nd = NondeterministicAutomaton("M", states, (Event("a"),), trans, frozenset(states))
    why = nd.nondeterminism()
    assert why is not None and len(why) < 200
    assert "2000 initial states (s0, s1, s10, s100, s1000, ... (2000 in all))" in why
    assert "state s0 has 2000 transitions on 'a' (to s0, s1, s2, s3, s4, ... (2000 in all))" in why


def _cli(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_convert_determinize_stops_at_swarmdes_max_states(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    src, out = tmp_path / "blow.gen", tmp_path / "det.gen"
    write_model(exploding(40), src)
    monkeypatch.setenv("SWARMDES_MAX_STATES", "3000")
    start = time.perf_counter()
    code, stdout, err = _cli(["convert", "--determinize", str(src), str(out)], capsys)
    assert time.perf_counter() - start < 10
    assert code == 2 and stdout == "" and not out.exists()
    assert err.count("\n") == 1 and err.startswith("swarmdes: error: determinize of blow")
    assert "passed 3,000 states" in err and "SWARMDES_MAX_STATES=N" in err
    # below the limit the construction runs as before
    write_model(exploding(11), src)
    code, stdout, err = _cli(["convert", "--determinize", str(src), str(out)], capsys)
    assert code == 0 and "blow (2048 states, 4096 transitions)" in stdout


def test_compose_of_many_nfas_stops_at_the_limits(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    files = []
    for k in range(12):  # 10^12 product states
        states = tuple(f"s{j}" for j in range(10))
        trans = tuple((f"s{j}", f"e{k}", f"s{(j + 1) % 10}") for j in range(10))
        nd = NondeterministicAutomaton(
            f"M{k}",
            states,
            (Event(f"e{k}"),),
            (*trans, ("s0", f"e{k}", "s5")),
            frozenset({"s0"}),
            frozenset({"s0"}),
        )
        files.append(str(tmp_path / f"m{k}.gen"))
        write_model(nd, files[-1])
    monkeypatch.setenv("SWARMDES_MAX_TRANSITIONS", "20000")
    out = tmp_path / "p.gen"
    code, _, err = _cli(["compose", *files, "-o", str(out)], capsys)
    assert code == 2 and not out.exists() and err.count("\n") == 1
    assert "nd_product of M0||M1||M2||M3" in err and "passed 20,000 transitions" in err


# --- the product walks the enabled events: the same result as the definition ---------


def definition_product(a: Any, b: Any) -> NondeterministicAutomaton:
    """Sec. 2.3.2 written out: every event of the merged alphabet tried in every state
    (the walk nd_product did before it looked at the enabled events only)."""
    x, y = as_nondeterministic(a), as_nondeterministic(b)
    events = merge_alphabets([x.events, y.events])
    in_x, in_y = set(x.event_names), set(y.event_names)
    starts = [(p, q) for p in x.states if p in x.initials for q in y.states if q in y.initials]
    seen: dict[tuple[State, State], None] = dict.fromkeys(starts)
    stack = list(starts)
    trans: list[Transition] = []
    while stack:
        p, q = stack.pop()
        for e in events:
            left = x.successors(p, e.name) if e.name in in_x else (p,)
            right = y.successors(q, e.name) if e.name in in_y else (q,)
            for p2 in left:
                for q2 in right:
                    trans.append(((p, q), e.name, (p2, q2)))
                    if (p2, q2) not in seen:
                        seen[(p2, q2)] = None
                        stack.append((p2, q2))
    states = tuple(seen)
    marked = frozenset(s for s in states if s[0] in x.marked and s[1] in y.marked)
    return NondeterministicAutomaton(
        f"{x.name}||{y.name}", states, events, tuple(trans), frozenset(starts), marked
    )


EVENTS = {"a": Event("a"), "b": Event("b", False), "c": Event("c"), "d": Event("d", False)}


@st.composite
def nfas(draw: st.DrawFn, prefix: str) -> NondeterministicAutomaton:
    names = draw(st.lists(st.sampled_from(sorted(EVENTS)), min_size=1, max_size=4, unique=True))
    n = draw(st.integers(1, 5))
    states = tuple(f"{prefix}{i}" for i in range(n))
    triples = draw(
        st.sets(
            st.tuples(st.sampled_from(states), st.sampled_from(names), st.sampled_from(states)),
            max_size=12,
        )
    )
    initials = draw(st.sets(st.sampled_from(states), max_size=2))
    marked = draw(st.sets(st.sampled_from(states), max_size=n))
    return NondeterministicAutomaton(
        prefix.upper(),
        states,
        tuple(EVENTS[e] for e in names),
        tuple(sorted(triples)),
        frozenset(initials),
        frozenset(marked),
    )


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(nfas("p"), nfas("q"))
def test_the_product_equals_the_definition_state_for_state(
    a: NondeterministicAutomaton, b: NondeterministicAutomaton
) -> None:
    ours, ref = nd_product(a, b), definition_product(a, b)
    assert ours.states == ref.states
    assert ours.transitions == ref.transitions
    assert (ours.initials, ours.marked, ours.events) == (ref.initials, ref.marked, ref.events)


def definition_determinize(nd: NondeterministicAutomaton, hidden: frozenset[str]) -> Any:
    """The subset construction written out (Sec. 2.3.4): every kept event tried on
    every block, breadth first; the erased events folded into the blocks."""
    from collections import deque

    def closure(start: set[State]) -> frozenset[State]:
        seen, stack = set(start), list(start)
        while stack:
            s = stack.pop()
            for ev in hidden:
                for t in nd.successors(s, ev):
                    if t not in seen:
                        seen.add(t)
                        stack.append(t)
        return frozenset(seen)

    kept = [e.name for e in nd.events if e.name not in hidden]
    if not nd.initials:
        return [], []
    start = closure(set(nd.initials))
    order, queue, trans = [start], deque([start]), []
    while queue:
        block = queue.popleft()
        for ev in kept:
            targets = {t for s in block for t in nd.successors(s, ev)}
            if targets:
                nxt = closure(targets)
                trans.append((block, ev, nxt))
                if nxt not in order:
                    order.append(nxt)
                    queue.append(nxt)
    return order, trans


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(nfas("q"), st.sets(st.sampled_from(sorted(EVENTS)), max_size=2))
def test_determinize_equals_the_definition_state_for_state(
    a: NondeterministicAutomaton, hidden: set[str]
) -> None:
    det = determinize(a, hidden)
    order, trans = definition_determinize(a, frozenset(hidden))
    assert list(det.states) == order
    assert list(det.transitions) == trans
    assert det.marked == frozenset(b for b in order if b & a.marked)
