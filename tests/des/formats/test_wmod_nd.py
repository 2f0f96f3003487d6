"""Nondeterministic Waters modules (issue 17): several ``Initial="true"`` nodes and
several edges of one node with the same event to different nodes, read by
``read_wmod_nd`` / ``parse_wmod_nd`` and written from a ``NondeterministicAutomaton``
(src/swarmdes/des/formats/wmod.py). The modules are written for the test; expected
automata are derived by hand in the comments, and the round trips through ``.gen``
are checked against libFAUDES, which reads the ``.gen`` files independently."""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_wmod_efa import BUFFER, b, c, edge, i
from test_wmod_mixed import zone

from swarmdes.des import (
    Automaton,
    Event,
    FormatError,
    NondeterministicAutomaton,
    as_nondeterministic,
    determinize,
    nd_product,
)
from swarmdes.des.formats import (
    parse_wmod,
    parse_wmod_nd,
    read_components,
    read_components_any,
    read_nondeterministic,
    read_wmod,
    read_wmod_nd,
    wmod_text,
    write_model,
    write_wmod,
)

NS = (
    'xmlns="http://waters.sourceforge.net/xsd/module" '
    'xmlns:B="http://waters.sourceforge.net/xsd/base"'
)
ACC = '<EventList><SimpleIdentifier Name=":accepting"/></EventList>'
GEOMETRY = '<PointGeometry><Point X="1" Y="2"/></PointGeometry>'


def label(src: str, dst: str, *events: str) -> str:
    ids = "".join(f'<SimpleIdentifier Name="{e}"/>' for e in events)
    return f'<Edge Source="{src}" Target="{dst}"><LabelBlock>{ids}</LabelBlock></Edge>'


# A sensor whose reading is not known in advance: 'read' goes to 'ok' or to 'fault'
# (lines 18 and 19); it may start idle or already faulty (two initial nodes, lines 13
# and 15). The SPEC 'watch' has no :accepting at all, so all its states are marked.
SENSOR = f"""<?xml version="1.0" encoding="UTF-8"?>
<Module Name="m" {NS}>
<EventDeclList>
<EventDecl Kind="PROPOSITION" Name=":accepting"/>
<EventDecl Kind="CONTROLLABLE" Name="read"/>
<EventDecl Kind="CONTROLLABLE" Name="reset"/>
<EventDecl Kind="UNCONTROLLABLE" Name="report" Observable="false"/>
</EventDeclList>
<ComponentList>
<SimpleComponent Kind="PLANT" Name="sensor">
<Graph Deterministic="false">
<NodeList>
<SimpleNode Initial="true" Name="idle">{ACC}{GEOMETRY}</SimpleNode>
<SimpleNode Name="ok"/>
<SimpleNode Initial="true" Name="fault"/>
</NodeList>
<EdgeList>
{label("idle", "ok", "read")}
{label("idle", "fault", "read")}
{label("ok", "idle", "report")}
{label("fault", "idle", "reset")}
</EdgeList>
</Graph>
</SimpleComponent>
<SimpleComponent Kind="SPEC" Name="watch">
<Graph>
<NodeList><SimpleNode Initial="true" Name="w"/><SimpleNode Name="v"/></NodeList>
<EdgeList>{label("w", "w", "report")}</EdgeList>
</Graph>
</SimpleComponent>
</ComponentList>
</Module>
"""
ONE_INITIAL = SENSOR.replace(
    '<SimpleNode Initial="true" Name="fault"/>', '<SimpleNode Name="fault"/>'
)

EVENTS = (Event("a", True), Event("b", False), Event("c", True, False))
PROPS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def nfas(draw: st.DrawFn) -> NondeterministicAutomaton:
    """Random NFAs over EVENTS (``c`` unobservable) with at least one initial state:
    a Waters graph with nodes and no initial node is not read (docs/formats.md)."""
    n = draw(st.integers(1, 5))
    states = tuple(f"q{k}" for k in range(n))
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
        frozenset(draw(st.sets(st.sampled_from(states), min_size=1, max_size=3))),
        frozenset(draw(st.sets(st.sampled_from(states), max_size=n))),
    )


def same(a: NondeterministicAutomaton, back: NondeterministicAutomaton) -> None:
    assert back.name == a.name and back.states == a.states
    assert back.initials == a.initials and back.marked == a.marked
    assert set(back.transitions) == set(a.transitions)
    assert back.events == a.events  # controllability and observability kept


# --- reading -----------------------------------------------------------------------------


def test_reads_several_initial_nodes_and_edges_on_one_event() -> None:
    name, ((k1, sensor), (k2, watch)) = parse_wmod_nd(SENSOR, "m.wmod")
    assert (name, k1, k2) == ("m", "PLANT", "SPEC")
    assert sensor.states == ("idle", "ok", "fault")
    assert sensor.initials == {"idle", "fault"} and sensor.marked == {"idle"}
    assert sensor.successors("idle", "read") == ("ok", "fault")
    assert sensor.event_names == ("read", "reset", "report")
    assert [(e.controllable, e.observable) for e in sensor.events] == [
        (True, True),
        (True, True),
        (False, False),
    ]
    assert sensor.nondeterminism() == (
        "2 initial states (fault, idle); state idle has 2 transitions on 'read' (to ok, fault)"
    )
    # Waters' rule: no :accepting in the alphabet, every state marked
    assert watch.is_deterministic and watch.marked == {"w", "v"}
    # the languages: from {idle, fault}, 'read' reaches {ok, fault}, 'reset' {idle}
    det = determinize(sensor)
    assert det.initial == frozenset({"idle", "fault"}) and det.initial in det.marked
    assert det.step(det.initial, "read") == frozenset({"ok", "fault"})
    assert det.step(det.initial, "reset") == frozenset({"idle"})


@pytest.mark.parametrize(
    ("text", "line", "fragment"),
    [
        (SENSOR, 15, "component 'sensor': 2 initial states ('idle', 'fault')"),
        (ONE_INITIAL, 19, "state 'idle' has two transitions on 'read' (to 'ok' at line 18 and"),
    ],
)
def test_plain_reader_refuses_nondeterminism_naming_the_line_and_the_nd_reader(
    text: str, line: int, fragment: str
) -> None:
    with pytest.raises(FormatError, match="read_wmod_nd") as info:
        parse_wmod(text, "m.wmod")
    assert fragment in str(info.value) and info.value.line == line
    assert str(info.value).startswith(f"m.wmod:{line}: ") and "\n" not in str(info.value)
    ((_, nd), _) = parse_wmod_nd(text, "m.wmod")[1]
    assert nd.successors("idle", "read") == ("ok", "fault")  # the nd reader takes it


#: SENSOR made deterministic (one initial node, no second 'read' edge; lines kept).
DETERMINISTIC = ONE_INITIAL.replace(label("idle", "fault", "read"), "")


@pytest.mark.parametrize(
    ("old", "new", "line", "fragment"),
    [
        # no initial node at all: not read (Waters' meaning of it was not established)
        ('<SimpleNode Initial="true" Name="w"/>', '<SimpleNode Name="w"/>', 26, "no initial"),
        ("<Graph>", '<Graph Deterministic="maybe">', 26, "Deterministic must be true or false"),
        (label("ok", "idle", "report"), label("idle", "ok", "read"), 20, "listed twice"),
        ('Source="ok"', 'Source="nowhere"', 20, "Source 'nowhere' is not a node"),
    ],
)
def test_bad_input_is_one_line_naming_the_line_for_both_readers(
    old: str, new: str, line: int, fragment: str
) -> None:
    text = DETERMINISTIC.replace(old, new, 1)
    for parse in (parse_wmod, parse_wmod_nd):
        with pytest.raises(FormatError) as info:
            parse(text, "m.wmod")
        assert fragment in str(info.value) and info.value.line == line, str(info.value)
        assert str(info.value).startswith(f"m.wmod:{line}: ") and "\n" not in str(info.value)


def test_a_deterministic_module_reads_the_same_either_way() -> None:
    det = parse_wmod(DETERMINISTIC, "m.wmod")[1]
    nd = parse_wmod_nd(DETERMINISTIC, "m.wmod")[1]
    assert [k for k, _ in det] == [k for k, _ in nd]
    for (_, a), (_, n) in zip(det, nd, strict=True):
        same(as_nondeterministic(a), n)


# --- writing and round trips -------------------------------------------------------------


@PROPS
@given(a=nfas())
def test_round_trip_nfa_wmod_nfa(a: NondeterministicAutomaton) -> None:
    text = wmod_text([("PLANT", a)], "m")
    ((kind, back),) = parse_wmod_nd(text)[1]
    assert kind == "PLANT"
    same(a, back)
    assert text.count('Initial="true"') == len(a.initials)
    assert ('<Graph Deterministic="false">' in text) == (not a.is_deterministic)
    assert wmod_text([("PLANT", back)], "m") == text


@PROPS
@given(a=nfas())
def test_gen_to_wmod_to_gen_agrees_with_libfaudes(a: NondeterministicAutomaton) -> None:
    faudes = pytest.importorskip("faudes")
    from swarmdes.bench.faudes_bridge import to_faudes

    with tempfile.TemporaryDirectory() as tmp:
        gen1, wmod, gen2 = Path(tmp) / "a.gen", Path(tmp) / "a.wmod", Path(tmp) / "b.gen"
        write_model(a, gen1)
        write_model(read_nondeterministic(gen1), wmod)
        back = read_nondeterministic(wmod)
        write_model(back, gen2)
        text1, text2 = gen1.read_text(encoding="utf-8"), gen2.read_text(encoding="utf-8")
        g1, g2 = faudes.System(str(gen1)), faudes.System(str(gen2))
    # the same lines: .wmod groups transitions by their two states, so their order moves
    assert sorted(text2.splitlines()) == sorted(text1.splitlines())
    lists1, lists2 = g1.ToLists(), g2.ToLists()
    assert [sorted(map(str, x)) for x in lists1] == [sorted(map(str, x)) for x in lists2]
    assert {g2.StateName(s) for s in g2.InitStates()} == set(a.initials)
    assert g2.TransRelSize() == len(a.transitions)
    reference = faudes.Generator()
    faudes.Deterministic(g1, reference)  # libFAUDES's subset construction of the .gen
    assert _same_languages(faudes, to_faudes(determinize(back).relabel()), reference)


def _same_languages(faudes: Any, g1: Any, g2: Any) -> bool:
    """libFAUDES's verdict on ``L_m(g1) = L_m(g2)`` and ``L(g1) = L(g2)``."""

    def closed(g: Any) -> Any:
        h = faudes.Generator(g)
        faudes.Accessible(h)
        for s in h.States():
            h.SetMarkedState(s)
        return h

    return bool(faudes.LanguageEquality(g1, g2)) and bool(
        faudes.LanguageEquality(closed(g1), closed(g2))
    )


def test_marking_keeps_waters_all_marked_rule() -> None:
    # no marked state: ':accepting' written as a blocked event, read back unmarked;
    # every state marked: each node carries it, read back all marked
    base = NondeterministicAutomaton(
        "N", ("p", "q"), (Event("a"),), (("p", "a", "p"), ("p", "a", "q")), frozenset({"p"})
    )
    for marked in (frozenset(), frozenset({"p", "q"})):
        a = NondeterministicAutomaton(
            base.name, base.states, base.events, base.transitions, base.initials, marked
        )
        ((_, back),) = parse_wmod_nd(wmod_text([("SPEC", a)], "m"))[1]
        assert back.marked == marked


def test_deterministic_automata_are_written_as_before() -> None:
    a = Automaton("A", ("p", "q"), (Event("a"),), (("p", "a", "q"),), "p", frozenset({"q"}))
    text = wmod_text([("PLANT", a)], "m")
    assert wmod_text([("PLANT", as_nondeterministic(a))], "m") == text
    assert "Deterministic" not in text
    ((_, back),) = parse_wmod(text)[1]
    assert back.transitions == a.transitions and back.initial == "p"


def test_writing_refuses_an_nfa_without_initial_state(tmp_path: Path) -> None:
    none = NondeterministicAutomaton("Z", ("p", "q"), (Event("a"),), (("p", "a", "q"),), ())
    with pytest.raises(FormatError) as info:
        write_model(none, tmp_path / "z.wmod")
    assert str(info.value).startswith(f"{tmp_path / 'z.wmod'}: cannot write Z: a .wmod component")
    assert "\n" not in str(info.value) and not (tmp_path / "z.wmod").exists()
    empty = NondeterministicAutomaton("E", (), (Event("a"),), (), ())  # no states: fine
    write_model(empty, tmp_path / "e.wmod")
    ((_, back),) = read_wmod_nd(tmp_path / "e.wmod")
    assert back.states == () and back.event_names == ("a",)


def test_product_states_are_relabelled_and_kinds_kept(tmp_path: Path) -> None:
    ((_, sensor), (_, watch)) = parse_wmod_nd(SENSOR)[1]
    prod = nd_product(sensor, watch)  # states are pairs
    write_wmod(tmp_path / "p.wmod", [("SUPERVISOR", prod), ("SPEC", watch)])
    ((k1, back), (k2, w)) = read_wmod_nd(tmp_path / "p.wmod")
    assert (k1, k2) == ("SUPERVISOR", "SPEC")
    same(prod.relabel(), back)
    assert back.initials == {"idle.w", "fault.w"}
    assert w.is_deterministic and w.marked == {"w", "v"}


def test_the_loaders_pick_the_nd_reader_for_wmod(tmp_path: Path) -> None:
    path = tmp_path / "m.wmod"
    path.write_text(SENSOR, encoding="utf-8")
    (k1, sensor), (k2, watch) = read_components_any(path)
    assert (k1, k2) == ("PLANT", "SPEC")
    assert isinstance(sensor, NondeterministicAutomaton) and isinstance(watch, Automaton)
    assert read_nondeterministic(path).initials == {"idle", "fault"}  # the first component
    with pytest.raises(FormatError, match="read_wmod_nd"):
        read_components(path)
    with pytest.raises(FormatError, match="read_wmod_nd"):
        read_wmod(path)


# --- extended finite automata --------------------------------------------------------------

# BUFFER (test_wmod_efa): x in 0..2 from 0, put while x < 2 (x += 1), get while x > 0.
# A second put edge at x == 0 sets x = 2: from S{x=0}, put leads to S{x=1} and S{x=2}.
TWO_PUTS = BUFFER.replace(
    "</EdgeList>",
    edge("S", "S", i("put"), b("==", i("x"), c(0)), b("=", i("x"), c(2))) + "</EdgeList>",
)


def test_efa_keeps_several_targets_when_read_nondeterministically() -> None:
    ((_, a),) = parse_wmod_nd(TWO_PUTS, "t.wmod")[1]
    assert a.initials == {"S{x=0}"} and a.marked == {"S{x=0}"}
    assert set(a.successors("S{x=0}", "put")) == {"S{x=1}", "S{x=2}"}
    assert set(a.transitions) == {
        ("S{x=0}", "put", "S{x=1}"),
        ("S{x=0}", "put", "S{x=2}"),
        ("S{x=1}", "put", "S{x=2}"),
        ("S{x=1}", "get", "S{x=0}"),
        ("S{x=2}", "get", "S{x=1}"),
    }
    with pytest.raises(FormatError) as info:
        parse_wmod(TWO_PUTS, "t.wmod")
    message = str(info.value)
    assert "nondeterministic: state 'S{x=0}' has several transitions on 'put'" in message
    assert message.endswith("; read it with read_wmod_nd (a NondeterministicAutomaton)")


def test_efa_initial_values_and_locations_combine_into_initial_states() -> None:
    # x may start at 0 or 1 (x <= 1), and the component at S or T (T: a copy of S
    # without edges): four initial states, S{x=0}, S{x=1}, T{x=0}, T{x=1}
    text = BUFFER.replace(b("==", i("x"), c(0)), b("<=", i("x"), c(1)), 1).replace(
        "</NodeList>", '<SimpleNode Name="T" Initial="true"/></NodeList>'
    )
    ((_, a),) = parse_wmod_nd(text, "t.wmod")[1]
    assert a.initials == {"S{x=0}", "S{x=1}", "T{x=0}", "T{x=1}"}
    assert set(a.states) == a.initials | {"S{x=2}"}
    # marking: S marked and x == 0 (the VariableMarking); T is not marked
    assert a.marked == {"S{x=0}"}
    with pytest.raises(FormatError, match="2 initial states"):
        parse_wmod(text, "t.wmod")
    with pytest.raises(FormatError) as info:  # two initial values alone
        parse_wmod(BUFFER.replace(b("==", i("x"), c(0)), b("<=", i("x"), c(1)), 1), "t.wmod")
    assert "variable 'x' has 2 initial values (0, 1)" in str(info.value)
    assert str(info.value).endswith("read_wmod_nd reads them as several initial states")
    none = BUFFER.replace(b("==", i("x"), c(0)), b("<", i("x"), c(0)), 1)
    for parse in (parse_wmod, parse_wmod_nd):
        with pytest.raises(FormatError, match="has 0 initial values"):
            parse(none, "t.wmod")


def test_mixed_kinds_stay_deterministic_when_read_nondeterministically() -> None:
    # the zone (test_wmod_mixed): a PLANT robot and a SPEC counter share q; the nd
    # reader gives what the deterministic one gives
    det = parse_wmod(zone(), "z.wmod")[1]
    nd = parse_wmod_nd(zone(), "z.wmod")[1]
    assert [(k, a.name) for k, a in det] == [(k, a.name) for k, a in nd]
    for (_, a), (_, n) in zip(det, nd, strict=True):
        same(as_nondeterministic(a), n)
    # a second initial node in such a group is refused, naming it
    two = zone().replace('<SimpleNode Name="busy">', '<SimpleNode Name="busy" Initial="true">')
    with pytest.raises(FormatError) as info:
        parse_wmod_nd(two, "z.wmod")
    assert "component 'Robot': 2 initial states; variables shared by PLANT" in str(info.value)
    assert info.value.line is not None and "\n" not in str(info.value)


def test_an_instance_of_a_nondeterministic_module(tmp_path: Path) -> None:
    # the sensor module instantiated as 'S': its components named S.sensor, S.watch,
    # its events S.read, ... (none is a parameter); read as written in the library
    (tmp_path / "sensor.wmod").write_text(SENSOR, encoding="utf-8")
    top = tmp_path / "top.wmod"
    top.write_text(
        f'<Module Name="top" {NS}><EventDeclList/><ComponentList>'
        '<InstanceComponent ModuleName="sensor" Name="S"/></ComponentList></Module>\n',
        encoding="utf-8",
    )
    ((k, sensor), (_, watch)) = read_wmod_nd(top)
    assert (k, sensor.name, watch.name) == ("PLANT", "S.sensor", "S.watch")
    assert sensor.initials == {"idle", "fault"}
    assert set(sensor.successors("idle", "S.read")) == {"ok", "fault"}
    with pytest.raises(FormatError, match="read_wmod_nd") as info:
        read_wmod(top)
    assert str(info.value).startswith(f"{tmp_path / 'sensor.wmod'}:15: ")


def test_cli_info_and_convert_on_an_nfa_module(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from swarmdes.cli import main

    path = tmp_path / "m.wmod"
    path.write_text(SENSOR, encoding="utf-8")
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"{path} [PLANT]: sensor"
    assert out[1] == "  states:          3 (1 marked, 2 initial: idle, fault)"
    assert out[7] == (
        "  nondeterministic: 2 initial states (fault, idle); state idle has 2 "
        "transitions on 'read' (to ok, fault)"
    )
    assert out[8] == f"{path} [SPEC]: watch" and "nondeterministic" not in "".join(out[8:])
    # one component to .gen keeps the NFA; the module to .wmod keeps both kinds
    gen = tmp_path / "s.gen"
    assert main(["convert", str(path), str(gen), "--component", "sensor"]) == 0
    same(parse_wmod_nd(SENSOR)[1][0][1], read_nondeterministic(gen))
    assert main(["convert", str(path), str(tmp_path / "m2.wmod")]) == 0
    again = read_wmod_nd(tmp_path / "m2.wmod")
    assert [k for k, _ in again] == ["PLANT", "SPEC"]
    for (_, a), (_, b2) in zip(parse_wmod_nd(SENSOR)[1], again, strict=True):
        same(a, b2)
    # bad input: one line, the file and line named, exit 2
    path.write_text(SENSOR.replace('Source="ok"', 'Source="nowhere"'), encoding="utf-8")
    capsys.readouterr()
    assert main(["info", str(path)]) == 2
    err = capsys.readouterr().err
    assert err == (
        f"swarmdes: error: {path}:20: component 'sensor': edge Source 'nowhere' is not a node\n"
    )
