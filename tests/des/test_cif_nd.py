"""Nondeterministic ESCET CIF automata (issue 17): several ``initial;`` locations,
none, and several edges of a location with one event; read by ``read_cif_nd`` and
written from a ``NondeterministicAutomaton``. The round trips through ``.gen`` are
checked against libFAUDES, which reads the ``.gen`` files independently."""

from __future__ import annotations

import tempfile
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarmdes.des import (
    Event,
    FormatError,
    NondeterministicAutomaton,
    as_nondeterministic,
    determinize,
    nd_product,
)
from swarmdes.des.formats import (
    read_components,
    read_model,
    read_nondeterministic,
    write_model,
)
from swarmdes.des.formats.cif import cif_text, parse_cif, parse_cif_nd, read_cif_nd, write_cif
from swarmdes.des.generators import small_factory

EVENTS = (Event("a", True), Event("b", False), Event("c", True))

# A sensor whose reading is not known in advance: 'read' goes to 'ok' or to
# 'fault'; it may start idle or already reading (two potential initial locations).
SENSOR = """
controllable read, reset;
uncontrollable report;

plant automaton sensor:
  location idle:
    initial; marked;
    edge read goto ok;
    edge read goto fault;
  location ok:
    edge report goto idle;
  location fault:
    initial;
    edge reset goto idle;
end

requirement automaton watch:
  alphabet report;
  location w:
    initial; marked;
    edge report;
end
"""


@st.composite
def nfas(draw: st.DrawFn) -> NondeterministicAutomaton:
    n = draw(st.integers(1, 5))
    states = tuple(f"q{i}" for i in range(n))
    names = tuple(e.name for e in EVENTS)
    triples = draw(
        st.sets(
            st.tuples(st.sampled_from(states), st.sampled_from(names), st.sampled_from(states)),
            max_size=10,
        )
    )
    return NondeterministicAutomaton(
        "N",
        states,
        EVENTS,
        tuple(sorted(triples)),
        frozenset(draw(st.sets(st.sampled_from(states), max_size=3))),  # none allowed
        frozenset(draw(st.sets(st.sampled_from(states), max_size=n))),
    )


PROPS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def test_reads_several_initial_locations_and_edges_on_one_event() -> None:
    (k1, sensor), (k2, watch) = parse_cif_nd(SENSOR, "m.cif")
    assert (k1, k2) == ("PLANT", "SPEC")
    assert sensor.initials == {"idle", "fault"} and sensor.marked == {"idle"}
    assert sensor.successors("idle", "read") == ("ok", "fault")
    assert sensor.event_names == ("read", "report", "reset")
    assert [e.controllable for e in sensor.events] == [True, False, True]
    assert watch.is_deterministic and watch.successors("w", "report") == ("w",)
    # the same language as the hand-made subset construction: from {idle, fault}
    det = determinize(sensor)
    start = det.initial
    assert start == frozenset({"idle", "fault"}) and start in det.marked
    assert det.step(start, "read") == frozenset({"ok", "fault"})
    assert det.step(start, "reset") == frozenset({"idle"})


@pytest.mark.parametrize(
    ("text", "line", "fragment"),
    [
        (SENSOR, 9, "has two edges on 'read' (to 'ok' at line 8 and to 'fault')"),
        (SENSOR.replace("    edge read goto fault;\n", ""), 12, "2 initial locations"),
        ("event e;\nplant automaton p:\n  location l:\n    edge e;\nend\n", 5, "no initial"),
    ],
)
def test_plain_reader_refuses_nondeterminism_naming_the_line_and_the_nd_reader(
    text: str, line: int, fragment: str
) -> None:
    with pytest.raises(FormatError, match="read_cif_nd") as info:
        parse_cif(text, "m.cif")
    assert fragment in str(info.value) and info.value.line == line
    assert str(info.value).startswith(f"m.cif:{line}: ") and "\n" not in str(info.value)
    assert parse_cif_nd(text, "m.cif")  # the nondeterministic reader takes it


def test_no_initial_location_is_the_empty_language() -> None:
    ((_, p),) = parse_cif_nd("event e;\nplant automaton p:\n  location l: marked;\nend\n")
    assert p.states == ("l",) and p.initials == frozenset() and p.marked == {"l"}
    assert p.nondeterminism() == "no initial state"
    assert determinize(p).num_states == 0
    assert "initial;" not in cif_text([("PLANT", p)])


@PROPS
@given(a=nfas())
def test_round_trip_nfa_cif_nfa(a: NondeterministicAutomaton) -> None:
    text = cif_text([("PLANT", a)])
    ((kind, back),) = parse_cif_nd(text)
    assert kind == "PLANT" and back.name == a.name
    assert back.states == a.states and back.initials == a.initials
    assert set(back.transitions) == set(a.transitions) and back.marked == a.marked
    assert back.events == a.events  # controllability kept; all observable here
    assert text.count("    initial;") == len(a.initials)
    assert cif_text([("PLANT", back)]) == text


@PROPS
@given(a=nfas())
def test_gen_to_cif_to_gen_agrees_with_libfaudes(a: NondeterministicAutomaton) -> None:
    faudes = pytest.importorskip("faudes")
    from faudes_bridge import faudes_same_languages, to_faudes

    with tempfile.TemporaryDirectory() as tmp:
        gen1, cif, gen2 = Path(tmp) / "a.gen", Path(tmp) / "a.cif", Path(tmp) / "b.gen"
        write_model(a, gen1)
        write_model(read_nondeterministic(gen1), cif)
        back = read_nondeterministic(cif)
        write_model(back, gen2)
        assert gen2.read_text(encoding="utf-8") == gen1.read_text(encoding="utf-8")
        g1, g2 = faudes.System(str(gen1)), faudes.System(str(gen2))
    assert {g2.StateName(s) for s in g2.InitStates()} == set(a.initials)
    assert g2.TransRelSize() == g1.TransRelSize() == len(a.transitions)
    reference = faudes.Generator()
    faudes.Deterministic(g1, reference)  # libFAUDES's subset construction of the .gen
    assert faudes_same_languages(to_faudes(determinize(back).relabel()), reference)


def test_write_model_and_read_nondeterministic_pick_cif_by_extension(tmp_path: Path) -> None:
    ((_, sensor), (_, watch)) = parse_cif_nd(SENSOR)
    write_model(sensor, tmp_path / "s.cif")
    back = read_nondeterministic(tmp_path / "s.cif")
    assert back.initials == sensor.initials and back.transitions == sensor.transitions
    with pytest.raises(FormatError, match="read_cif_nd"):
        read_model(tmp_path / "s.cif")
    write_cif(tmp_path / "m.cif", [("PLANT", sensor), ("SPEC", watch.to_automaton())])
    assert [(k, a.name) for k, a in read_cif_nd(tmp_path / "m.cif")] == [
        ("PLANT", "sensor"),
        ("SPEC", "watch"),
    ]
    assert read_nondeterministic(tmp_path / "m.cif").name == "sensor"  # the first, as read_model
    with pytest.raises(FormatError, match="read_cif_nd"):
        read_components(tmp_path / "m.cif")
    (tmp_path / "empty.cif").write_text("event e;\n", encoding="utf-8")
    with pytest.raises(FormatError, match="no components"):
        read_nondeterministic(tmp_path / "empty.cif")


def test_deterministic_automata_are_written_as_before() -> None:
    plants, specs = small_factory()
    comps: list[tuple[str, Any]] = [("PLANT", p) for p in plants] + [("SPEC", s) for s in specs]
    as_nd = [(k, as_nondeterministic(a)) for k, a in comps]
    assert cif_text(as_nd) == cif_text(comps)
    pairs = zip(parse_cif(cif_text(as_nd)), parse_cif_nd(cif_text(comps)), strict=True)
    for (_, a), (_, nd) in pairs:
        b = nd.to_automaton()
        assert (a.states, a.events, a.transitions, a.initial, a.marked) == (
            b.states, b.events, b.transitions, b.initial, b.marked
        )  # fmt: skip


def test_tuple_states_are_numbered_and_observability_is_lost() -> None:
    x = NondeterministicAutomaton(
        "X", ("s", "t"), (Event("a"), Event("h", True, False)),
        (("s", "a", "s"), ("s", "a", "t"), ("t", "h", "s")), frozenset({"s"}), frozenset({"t"}),
    )  # fmt: skip
    y = NondeterministicAutomaton(
        "Y", ("u",), (Event("a"),), (("u", "a", "u"),), frozenset({"u"}), frozenset({"u"})
    )
    prod = replace(nd_product(x, y), name="XY")  # states are pairs, not CIF identifiers
    ((_, back),) = parse_cif_nd(cif_text([("PLANT", prod)]))
    number = {s: f"q{i}" for i, s in enumerate(prod.states)}
    assert back.states == tuple(number.values())
    assert set(back.transitions) == {(number[s], e, number[t]) for s, e, t in prod.transitions}
    assert back.initials == {number[s] for s in prod.initials}
    assert all(e.observable for e in back.events)  # CIF has no observability


@pytest.mark.parametrize(
    ("text", "line", "fragment"),
    [
        ("event a;\nplant automaton p:\n location l: initial;\n edge a goto m;\n"
         " edge a goto m;\n location m;\nend", 5, "listed twice (first at line 4)"),
        ("event a;\nplant automaton p:\n location l: initial;\n edge a goto z;\nend", 4,
         "unknown location 'z'"),
        ("event a;\nplant automaton p:\n location l: initial;\n edge b;\nend", 4, "'b' is not"),
        ("event a;\nplant automaton p:\n alphabet a, b;\n location l: initial;\nend", 3,
         "alphabet event 'b'"),
        ("event a;\nplant automaton p:\n location l:\n initial; edge a when x;\nend", 4,
         "'when'"),
    ],
)  # fmt: skip
def test_bad_input_is_one_line_naming_the_line(text: str, line: int, fragment: str) -> None:
    for parse in (parse_cif, parse_cif_nd):
        with pytest.raises(FormatError) as info:
            parse(text, "m.cif")
        assert fragment in str(info.value) and info.value.line == line
        assert "\n" not in str(info.value)
