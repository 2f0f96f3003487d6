"""File formats: libFAUDES .gen (checked against the ``faudes`` package), Waters .wmod,
UMDES .fsm, swarmdes JSON, DOT, and the pure-Python drawing."""

from __future__ import annotations

import json
import os
import re
import stat
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarmdes.des import Automaton, Event, FormatError, ModelError, product
from swarmdes.des.formats import (
    dot_text,
    json_text,
    parse_fsm,
    parse_gen,
    parse_json,
    parse_wmod,
    read_components,
    read_gen,
    read_model,
    read_wmod,
    write_gen,
    write_model,
    write_wmod,
)
from swarmdes.des.formats.dot import GREY
from swarmdes.des.formats.draw import (
    DrawError,
    MissingExtraError,
    draw,
    layout,
    svg_text,
)
from swarmdes.des.formats.graph_layout import _sample

faudes = pytest.importorskip("faudes")

FORMATS = (".gen", ".wmod", ".fsm", ".json")


# --- helpers ------------------------------------------------------------------------


def faudes_view(path: Path | str) -> dict[str, Any]:
    """What libFAUDES reads from a file, by state/event name (index if anonymous)."""
    g = faudes.System(str(path))

    def nm(s: int) -> str:
        return g.StateName(s) or str(s)

    it = g.TransRelBegin()
    trans = set()
    for _ in range(g.TransRelSize()):
        trans.add((nm(it.X1()), g.EventName(it.Ev()), nm(it.X2())))
        it.Inc()
    events = {}
    for e in g.Alphabet():
        name = g.EventName(e)
        events[name] = (bool(g.Controllable(name)), bool(g.Observable(name)))
    return {
        "name": g.Name(),
        "states": {nm(s) for s in g.States()},
        "events": events,
        "transitions": trans,
        "initial": {nm(s) for s in g.InitStates()},
        "marked": {nm(s) for s in g.MarkedStates()},
    }


def view(a: Automaton) -> dict[str, Any]:
    return {
        "name": a.name,
        "states": set(a.states),
        "events": {e.name: (e.controllable, e.observable) for e in a.events},
        "transitions": set(a.transitions),
        "initial": set() if a.initial is None else {a.initial},
        "marked": set(a.marked),
    }


def drone() -> Automaton:
    ev = [
        Event("take_off"),
        Event("land"),
        Event("fail", False),
        Event("repair"),
        Event("tick", True, False),
        Event("blip", False, False),
        Event("unused"),
    ]
    return Automaton(
        "Drone",
        ("ground", "air", "broken", "hover"),
        ev,
        (
            ("ground", "take_off", "air"),
            ("air", "land", "ground"),
            ("air", "fail", "broken"),
            ("broken", "repair", "ground"),
            ("air", "tick", "air"),
            ("air", "blip", "hover"),
            ("hover", "land", "ground"),
            ("hover", "tick", "hover"),
            ("broken", "blip", "broken"),
        ),
        "ground",
        frozenset({"ground", "hover"}),
    )


# Names valid in every format: printable ASCII, no space/#/"/:, plus words libFAUDES
# would read as numbers unless quoted.
_NAME = st.one_of(
    st.from_regex(r"\A[A-Za-z0-9_.+%-]{1,5}\Z"),
    st.sampled_from(["true", "false", "inf", "0x1", "12", "a&b", "<x>", "'q", "%c"]),
)


@st.composite
def automata(draw_: st.DrawFn, min_states: int = 0) -> Automaton:
    states = draw_(st.lists(_NAME, min_size=min_states, max_size=6, unique=True))
    names = draw_(st.lists(_NAME, min_size=0, max_size=5, unique=True))
    events = [Event(n, draw_(st.booleans()), draw_(st.booleans())) for n in names]
    trans = []
    for s in states:
        for e in names:
            if draw_(st.integers(0, 2)) == 0:
                trans.append((s, e, draw_(st.sampled_from(states))))
    initial = draw_(st.sampled_from(states)) if states else None
    marked = draw_(st.sets(st.sampled_from(states))) if states else set()
    name = draw_(st.from_regex(r"\A[A-Za-z][A-Za-z0-9 _|.-]{0,8}\Z"))
    return Automaton(name, tuple(states), tuple(events), tuple(trans), initial, frozenset(marked))


def carried(a: Automaton, chain: tuple[str, ...], last_path: Path) -> dict[str, Any]:
    """What survives writing ``a`` through the formats of ``chain``."""
    v = view(a)
    if ".fsm" in chain:  # no alphabet section: only events on transitions survive
        used = {e for _, e, _ in a.transitions}
        v["events"] = {k: f for k, f in v["events"].items() if k in used}
    if chain[-1] == ".fsm":
        v["name"] = last_path.stem  # no name in the format
    elif ".fsm" in chain:
        v["name"] = None
    return v


# --- libFAUDES .gen -------------------------------------------------------------------


def test_every_benchmark_file_reads_as_libfaudes_reads_it(
    des_benchmarks: Path, tmp_path: Path
) -> None:
    files = sorted(des_benchmarks.glob("*/*.gen"))
    assert len(files) >= 27
    for path in files:
        ours = read_gen(path)
        assert view(ours) == faudes_view(path), path
        # and libFAUDES reads back what we write, unchanged
        out = tmp_path / path.name
        write_gen(ours, out)
        assert faudes_view(out) == view(ours), path


def test_benchmark_controllability_comes_from_the_C_flags(des_benchmarks: Path) -> None:
    a = read_gen(des_benchmarks / "agv" / "plant-AGV1.gen")
    assert a.controllable() == {"e11", "e13"}
    assert a.uncontrollable() == {"e10", "e12"}
    assert a.unobservable() == frozenset()
    assert (a.initial, a.marked, a.num_transitions) == ("l0", {"l0"}, 4)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(automata())
def test_libfaudes_reads_what_we_write(a: Automaton) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "g.gen"
        write_gen(a, path)
        assert faudes_view(path) == view(a)


def _to_faudes(a: Automaton) -> Any:
    g = faudes.System()
    g.Name(a.name)
    for e in a.events:
        g.InsEvent(e.name)
        (g.SetControllable if e.controllable else g.ClrControllable)(e.name)
        (g.SetObservable if e.observable else g.ClrObservable)(e.name)
    for s in a.states:
        g.InsState(s)
    for s, e, t in a.transitions:
        g.SetTransition(s, e, t)
    if a.initial is not None:
        g.SetInitState(a.initial)
    for m in a.marked:
        g.SetMarkedState(m)
    return g


_NUMBER_WORDS = {"true", "false", "inf"}


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(automata())
def test_we_read_what_libfaudes_writes(a: Automaton) -> None:
    # libFAUDES writes these names bare and then reads them as indices itself; a
    # separate test shows that we refuse such a file instead of misreading it.
    if _NUMBER_WORDS & set(a.states):
        return
    with tempfile.TemporaryDirectory() as tmp:
        for xml in (False, True):
            path = Path(tmp) / f"g{int(xml)}.gen"
            g = _to_faudes(a)
            (g.XWrite if xml else g.Write)(str(path))
            ours = read_gen(path)
            expect = view(a)
            if not a.name:
                expect["name"] = ours.name
            assert view(ours) == expect


def test_libfaudes_index_forms_consecutive_and_large_transrel(tmp_path: Path) -> None:
    # anonymous states: <Consecutive> in States and MarkedStates
    g = faudes.System()
    g.InsControllableEvent("a")
    for _ in range(40):
        g.InsState()
    g.SetInitState(1)
    for i in range(1, 40):
        g.SetMarkedState(i)
    for i in range(1, 40):
        g.SetTransition(i, g.EventIndex("a"), i + 1)
    g.Write(str(tmp_path / "anon.gen"))
    text = (tmp_path / "anon.gen").read_text()
    assert "<Consecutive>" in text
    a = read_gen(tmp_path / "anon.gen")
    # a generator without a name is named after its file (libFAUDES: "Generator")
    assert view(a) == faudes_view(tmp_path / "anon.gen") | {"name": "anon"}
    assert a.initial == "1" and len(a.marked) == 39 and a.num_states == 40
    # a big named generator: libFAUDES writes its TransRel by index
    big = faudes.System()
    big.InsUncontrollableEvent("u")
    for i in range(300):
        big.InsState(f"s{i}")
    for i in range(299):
        big.SetTransition(f"s{i}", "u", f"s{i + 1}")
    big.SetInitState("s0")
    big.SetMarkedState("s299")
    big.Write(str(tmp_path / "big.gen"))
    assert re.search(r"<TransRel>\s+1\s+u\s+2", (tmp_path / "big.gen").read_text())
    b = read_gen(tmp_path / "big.gen")
    assert ("s0", "u", "s1") in b.transitions and b.num_transitions == 299
    assert view(b) == faudes_view(tmp_path / "big.gen") | {"name": "big"}


def test_event_flags_match_libfaudes(tmp_path: Path) -> None:
    flags = [
        "+C+",
        "+o+",
        "+Co+",
        "+oC+",
        "+cO+",
        "+Cc+",
        "+oO+",
        "0x00",
        "0x01",
        "0x02",
        "0x03",
        "0x0b",
        "+F+",
        "<Controllable/>",
        '<Observable value="false"/>',
        "",
    ]
    body = "\n".join(f"e{i} {f}" for i, f in enumerate(flags))
    path = tmp_path / "flags.gen"
    path.write_text(
        f"<Generator>\n<Alphabet>\n{body}\n</Alphabet>\n<States> p </States>\n"
        "<TransRel>\n</TransRel>\n<InitStates> p </InitStates>\n</Generator>\n"
    )
    ours = {e.name: (e.controllable, e.observable) for e in read_gen(path).events}
    assert ours == faudes_view(path)["events"]
    assert ours["e2"] == (True, False) and ours["e6"] == (False, False)  # +Co+, +oO+


def test_quoting_entities_old_name_form_and_short_labels(tmp_path: Path) -> None:
    path = tmp_path / "odd.gen"
    path.write_text(
        "<Generator>\n\"old &amp; name\"\n% comment with < and >\n<A> a +C+ 'q r' </A>\n"
        '<T>\n"1" a p\np \'q r\' "1"\n</T>\n<I> "1" </I>\n<M> p </M>\n</Generator>\n'
    )
    with pytest.raises(FormatError, match="not a valid libFAUDES name") as err:
        read_gen(path)
    assert err.value.line == 4
    path.write_text(path.read_text().replace("'q r'", "'q&lt;r'"))
    a = read_gen(path)
    assert view(a) == faudes_view(path)
    assert a.name == "old & name" and a.has_event("q<r") and a.initial == "1"
    out = tmp_path / "out.gen"
    write_gen(a, out)
    assert '"q&lt;r"' in out.read_text() and faudes_view(out) == view(a)


def test_bare_true_written_by_libfaudes_is_refused_not_misread(tmp_path: Path) -> None:
    g = faudes.System()
    g.InsEvent("a")
    for s in ("s0", "true"):
        g.InsState(s)
    g.SetTransition("s0", "a", "true")
    g.SetInitState("s0")
    g.Write(str(tmp_path / "t.gen"))
    states = re.search(r"<States>(.*)</States>", (tmp_path / "t.gen").read_text(), re.S)
    assert states is not None and states.group(1).split() == ["s0", "true"]  # bare: no quotes
    with pytest.raises(FormatError, match=r"already state 's0'.*quote such names"):
        read_gen(tmp_path / "t.gen")
    # we quote it, so both libFAUDES and we read the state named "true"
    a = Automaton("t", ("s0", "true"), (Event("a"),), (("s0", "a", "true"),), "s0")
    write_gen(a, tmp_path / "ours.gen")
    assert '"true"' in (tmp_path / "ours.gen").read_text()
    assert faudes_view(tmp_path / "ours.gen") == view(a) == view(read_gen(tmp_path / "ours.gen"))


GOOD_HEAD = '<Generator name="G">\n<Alphabet> a b +C+ </Alphabet>\n<States> p q </States>\n'
BAD_GEN = [
    (
        "<Generator>\n<Alphabet> a </Alphabet>\n<States> p </States>\n<InitStates> p </InitStates>"
        "\n</Generator>",
        4,
        "missing <TransRel>",
    ),
    (GOOD_HEAD + "<TransRel>\np a q\np c q\n</TransRel>\n</Generator>", 6, "unknown event 'c'"),
    (
        GOOD_HEAD + "<TransRel>\np a q\nq b p\np a p\n</TransRel>\n<InitStates> p </InitStates>"
        "\n</Generator>",
        7,
        "nondeterministic: state 'p' has two transitions on 'a'",
    ),
    (GOOD_HEAD + "<TransRel>\np a q\np a q\n</TransRel>\n</Generator>", 6, "listed twice"),
    (
        "<Generator>\n<Alphabet> a\nb\na +C+ </Alphabet>\n<TransRel></TransRel>\n</Generator>",
        4,
        "event 'a' is listed twice",
    ),
    (
        "<Generator>\n<Alphabet> a </Alphabet>\n<States> p\nq\np </States>\n<TransRel> </TransRel>"
        "\n</Generator>",
        5,
        "state 'p' is listed twice",
    ),
    (
        GOOD_HEAD + "<TransRel> p a q </TransRel>\n<InitStates>\np\nq\n</InitStates>\n</Generator>",
        7,
        "2 initial states",
    ),
    (
        GOOD_HEAD + "<TransRel> p a q </TransRel>\n<MarkedStates> q </MarkedStates>\n</Generator>",
        6,
        "no initial state",
    ),
    (GOOD_HEAD + '<TransRel>\np a "q\n</TransRel>\n</Generator>', 5, "unterminated quoted"),
    (GOOD_HEAD + "<TransRel>\np a r\n</TransRel>\n</Generator>", 5, "unknown state 'r'"),
    (GOOD_HEAD + "<TransRel>\np a 7\n</TransRel>\n</Generator>", 5, "unknown state index 7"),
    (
        GOOD_HEAD + "<TransRel>\np a q\n</TransRel>\n<InitStates> p </InitStates>\n",
        8,
        "missing </Generator>",
    ),
    ("<Generator>\n<Alphabet> a\n</States>\n</Generator>", 3, "</States> does not close"),
    ('<Generator>\n<Alphabet> a\n"b c" </Alphabet>\n</Generator>', 3, "not a valid libFAUDES name"),
    ("<Sys>\n</Sys>", 1, "expected <Generator>"),
    (
        "<Generator>\n<States>\n<Consecutive> 5 2 </Consecutive>\n</States>\n</Generator>",
        3,
        "invalid range",
    ),
    ("", 1, "expected <Generator>, found end of file"),
    (GOOD_HEAD + "<TransRel>\np a\n</TransRel>\n</Generator>", 6, "lacks its target"),
    (
        GOOD_HEAD + "<TransRel> p a q </TransRel>\n<InitStates> p </InitStates>\n"
        "<MarkedStates>\nx\n</MarkedStates>\n</Generator>",
        7,
        "unknown state 'x'",
    ),
    (
        GOOD_HEAD + "<TransRel> p a q </TransRel>\n<InitStates> p </InitStates>\n"
        "<InitStates> q </InitStates>\n</Generator>",
        6,
        "appears twice",
    ),
    ("<Generator>\n<Alphabet> a =AAA= </Alphabet>\n</Generator>", 2, "binary"),
]


@pytest.mark.parametrize(("text", "line", "message"), BAD_GEN)
def test_malformed_gen_names_file_and_line(text: str, line: int, message: str) -> None:
    with pytest.raises(FormatError) as err:
        parse_gen(text, "bad.gen")
    assert err.value.line == line, str(err.value)
    assert message in err.value.message
    assert str(err.value).startswith(f"bad.gen:{line}: ")


def test_multiple_initial_states_file_error_via_read_model(tmp_path: Path) -> None:
    g = faudes.System()
    g.InsEvent("a")
    g.InsState("p")
    g.InsState("q")
    g.SetInitState("p")
    g.SetInitState("q")
    g.Write(str(tmp_path / "two.gen"))
    with pytest.raises(FormatError, match="2 initial states") as err:
        read_model(tmp_path / "two.gen")
    assert str(err.value).startswith(f"{tmp_path / 'two.gen'}:")
    assert err.value.line is not None


def test_writing_an_invalid_libfaudes_name_fails_cleanly(tmp_path: Path) -> None:
    target = tmp_path / "x.gen"
    target.write_text("old content")
    bad = Automaton("x", ("a b",), (Event("e"),), (), "a b")
    with pytest.raises(FormatError, match="not a valid libFAUDES name"):
        write_model(bad, target)
    assert target.read_text() == "old content"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.gen"]


# --- round trips through every format ---------------------------------------------------


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(automata(), st.sampled_from(FORMATS), st.sampled_from(FORMATS))
def test_round_trip_through_any_two_formats(a: Automaton, first: str, second: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        p1 = Path(tmp) / f"one{first}"
        p2 = Path(tmp) / f"two{second}"
        write_model(a, p1)
        b = read_model(p1)
        write_model(b, p2)
        c = read_model(p2)
        got = view(c)
        expect = carried(a, (first, second), p2)
        if expect["name"] is None:
            got["name"] = None
        assert got == expect
        if ".fsm" not in (first, second):  # these formats also keep the order
            assert c.states == a.states
            assert c.event_names == a.event_names
        if {first, second} <= {".gen", ".json"}:  # .wmod groups transitions into edges
            assert c.transitions == a.transitions


@pytest.mark.parametrize("fmt", FORMATS)
def test_each_format_keeps_flags_unused_events_and_empty_marking(fmt: str, tmp_path: Path) -> None:
    a = drone()
    none_marked = a.replace(marked=frozenset())
    for auto in (a, none_marked, Automaton.empty("E", a.events)):
        path = tmp_path / f"m{fmt}"
        write_model(auto, path)
        b = read_model(path)
        expect = view(auto)
        if fmt == ".fsm":
            used = {e for _, e, _ in auto.transitions}
            expect["events"] = {k: v for k, v in expect["events"].items() if k in used}
            expect["name"] = "m"
        assert view(b) == expect, auto.name
    assert not read_model(tmp_path / f"m{fmt}").states


# --- Waters .wmod --------------------------------------------------------------------------

SUPREMICA_STYLE = """<?xml version="1.0" encoding="windows-1252"?>
<Module xmlns="http://waters.sourceforge.net/xsd/module"
        xmlns:B="http://waters.sourceforge.net/xsd/base" Name="cell">
<B:Comment>A cell with a robot and a sensor \xe9</B:Comment>
<EventDeclList>
<EventDecl Kind="PROPOSITION" Name=":accepting"/>
<EventDecl Kind="CONTROLLABLE" Name="start"/>
<EventDecl Kind="UNCONTROLLABLE" Name="done"/>
<EventDecl Kind="UNCONTROLLABLE" Name="glitch" Observable="false"/>
<EventDecl Kind="CONTROLLABLE" Name="reset"/>
</EventDeclList>
<ComponentList>
<SimpleComponent Kind="PLANT" Name="robot">
<Graph>
<NodeList>
<SimpleNode Initial="true" Name="idle">
<EventList><SimpleIdentifier Name=":accepting"/></EventList>
<PointGeometry><Point X="10" Y="20"/></PointGeometry>
</SimpleNode>
<SimpleNode Name="busy"><PointGeometry><Point X="90" Y="20"/></PointGeometry></SimpleNode>
</NodeList>
<EdgeList>
<Edge Source="idle" Target="busy">
<LabelBlock><SimpleIdentifier Name="start"/>
<LabelGeometry Anchor="NW"><Point X="0" Y="0"/></LabelGeometry></LabelBlock>
</Edge>
<Edge Source="busy" Target="idle">
<LabelBlock><SimpleIdentifier Name="done"/><SimpleIdentifier Name="glitch"/></LabelBlock>
<SplineGeometry><Point X="50" Y="40"/></SplineGeometry>
</Edge>
</EdgeList>
</Graph>
</SimpleComponent>
<SimpleComponent Kind="SPEC" Name="order">
<Graph>
<LabelBlock><SimpleIdentifier Name="reset"/></LabelBlock>
<NodeList>
<SimpleNode Initial="true" Name="s0"/>
<SimpleNode Name="s1"/>
</NodeList>
<EdgeList>
<Edge Source="s0" Target="s1"><LabelBlock><SimpleIdentifier Name="start"/></LabelBlock></Edge>
<Edge Source="s1" Target="s0"><LabelBlock><SimpleIdentifier Name="done"/></LabelBlock></Edge>
</EdgeList>
</Graph>
</SimpleComponent>
</ComponentList>
</Module>
"""


def test_wmod_components_kinds_multi_event_edges_blocked_events_and_marking(tmp_path: Path) -> None:
    path = tmp_path / "cell.wmod"
    path.write_bytes(SUPREMICA_STYLE.encode("cp1252"))
    comps = read_wmod(path)
    assert [(k, a.name) for k, a in comps] == [("PLANT", "robot"), ("SPEC", "order")]
    robot, order = comps[0][1], comps[1][1]
    assert set(robot.transitions) == {
        ("idle", "start", "busy"),
        ("busy", "done", "idle"),
        ("busy", "glitch", "idle"),
    }
    assert robot.event("glitch") == Event("glitch", False, False)
    assert robot.event_names == ("start", "done", "glitch")  # not 'reset': not used here
    assert robot.marked == {"idle"}
    # 'order' never mentions :accepting, so in Waters every state is marked
    assert order.marked == {"s0", "s1"}
    assert order.has_event("reset") and not any(e == "reset" for _, e, _ in order.transitions)
    # round trip of the whole module keeps kinds, alphabets and markings
    out = tmp_path / "again.wmod"
    write_wmod(out, comps, "cell")
    again = read_wmod(out)
    assert [(k, view(a)) for k, a in again] == [(k, view(a)) for k, a in comps]
    assert parse_wmod(out.read_bytes())[0] == "cell"
    text = out.read_text()
    assert text.count("<Edge ") == 4  # done and glitch share one edge
    assert 'Observable="false"' in text
    # read_model takes the first component, or the named one
    assert read_model(path).name == "robot"
    assert read_model(path, component="order").name == "order"
    with pytest.raises(FormatError, match="no component 'x'"):
        read_model(path, component="x")
    assert [k for k, _ in read_components(path)] == ["PLANT", "SPEC"]


def test_wmod_without_marked_states_stays_unmarked(tmp_path: Path) -> None:
    a = drone().replace(marked=frozenset())
    write_wmod(tmp_path / "u.wmod", [("spec", a)])
    text = (tmp_path / "u.wmod").read_text()
    assert re.search(r"<Graph>\s*<LabelBlock>\s*<SimpleIdentifier Name=\":accepting\"/>", text)
    ((kind, b),) = read_wmod(tmp_path / "u.wmod")
    assert kind == "SPEC" and b.marked == frozenset()


def test_write_wmod_rejects_conflicting_event_attributes(tmp_path: Path) -> None:
    a = Automaton("A", ("p",), (Event("e", True),), (("p", "e", "p"),), "p")
    b = Automaton("B", ("p",), (Event("e", False),), (("p", "e", "p"),), "p")
    with pytest.raises(FormatError, match="'e' is controllable/observable in one component"):
        write_wmod(tmp_path / "m.wmod", [("PLANT", a), ("PLANT", b)])
    with pytest.raises(FormatError, match="unique"):
        write_wmod(tmp_path / "m.wmod", [("PLANT", a), ("SPEC", a)])
    with pytest.raises(FormatError, match="kind 'machine'"):
        write_wmod(tmp_path / "m.wmod", [("machine", a)])
    assert not (tmp_path / "m.wmod").exists()


def _module(graph: str, decls: str = '<EventDecl Kind="CONTROLLABLE" Name="a"/>') -> str:
    return (
        '<Module Name="m">\n<EventDeclList>\n' + decls + "\n</EventDeclList>\n"
        '<ComponentList>\n<SimpleComponent Kind="PLANT" Name="G">\n<Graph>\n'
        + graph
        + "\n</Graph>\n</SimpleComponent>\n</ComponentList>\n</Module>\n"
    )


NODES = '<NodeList>\n<SimpleNode Initial="true" Name="p"/>\n<SimpleNode Name="q"/>\n</NodeList>'
BAD_WMOD = [
    ("<Module Name='m'>\n<EventDeclList>\n</EventDecl>\n</Module>", 3, "XML syntax error"),
    (
        _module(
            NODES + '\n<EdgeList>\n<Edge Source="p" Target="q"><LabelBlock>'
            '<SimpleIdentifier Name="b"/></LabelBlock></Edge>\n</EdgeList>'
        ),
        13,
        "unknown event 'b'",
    ),
    (
        _module(
            NODES + '\n<EdgeList>\n<Edge Source="p" Target="q"><LabelBlock>'
            '<SimpleIdentifier Name="a"/></LabelBlock></Edge>\n<Edge Source="p" Target="p">'
            '<LabelBlock>\n<SimpleIdentifier Name="a"/></LabelBlock></Edge>\n</EdgeList>'
        ),
        15,
        "nondeterministic: state 'p' has two transitions on 'a'",
    ),
    (
        _module(
            NODES,
            '<EventDecl Kind="CONTROLLABLE" Name="a"/>\n'
            '<EventDecl Kind="UNCONTROLLABLE" Name="a"/>',
        ),
        4,
        "declared twice",
    ),
    (
        _module(
            NODES + '\n<EdgeList>\n<Edge Source="p" Target="q"><LabelBlock><SimpleIdentifier'
            ' Name="a"/></LabelBlock>\n<GuardActionBlock><Guards><FunctionCallExpression/>'
            "</Guards></GuardActionBlock></Edge>\n</EdgeList>"
        ),
        14,
        "<FunctionCallExpression> is not supported in expressions",
    ),
    (
        _module(
            '<NodeList>\n<SimpleNode Initial="true" Name="p"/>\n<SimpleNode Initial="true" '
            'Name="q"/>\n</NodeList>'
        ),
        10,
        "2 initial states",
    ),
    (_module('<NodeList>\n<SimpleNode Name="p"/>\n</NodeList>'), 7, "no initial state"),
    (
        _module(
            NODES + '\n<EdgeList>\n<Edge Source="p" Target="z"><LabelBlock>'
            '<SimpleIdentifier Name="a"/></LabelBlock></Edge>\n</EdgeList>'
        ),
        13,
        "Target 'z' is not a node",
    ),
    (
        _module(
            '<NodeList>\n<SimpleNode Initial="true" Name="p"/>\n<SimpleNode Name="p"/>\n</NodeList>'
        ),
        10,
        "listed twice",
    ),
    (
        '<Module Name="m">\n<EventDeclList/>\n<ComponentList>\n<VariableComponent Name="v"/>\n'
        "</ComponentList>\n</Module>",
        4,
        "variable 'v' needs one <VariableRange>",
    ),
    (
        _module(
            NODES + '\n<EdgeList>\n<Edge Source="p" Target="q"><LabelBlock>\n'
            '<IndexedIdentifier Name="a"/></LabelBlock></Edge>\n</EdgeList>'
        ),
        14,
        "<IndexedIdentifier Name='a'> without an index",
    ),
    ("<Graph/>", 1, "expected a Waters <Module>"),
    (_module(NODES, '<EventDecl Kind="FANCY" Name="a"/>'), 3, "Kind must be"),
]


@pytest.mark.parametrize(("text", "line", "message"), BAD_WMOD)
def test_malformed_wmod_names_file_and_line(text: str, line: int, message: str) -> None:
    with pytest.raises(FormatError) as err:
        parse_wmod(text.encode(), "bad.wmod")
    assert err.value.line == line, str(err.value)
    assert message in err.value.message
    assert str(err.value).startswith(f"bad.wmod:{line}: ")


# --- UMDES .fsm ------------------------------------------------------------------------------


def test_fsm_layout_initial_first_and_flags(tmp_path: Path) -> None:
    a = drone().replace(states=("air", "ground", "broken", "hover"))
    write_model(a, tmp_path / "d.fsm")
    lines = (tmp_path / "d.fsm").read_text().split("\n")
    assert lines[0] == "4" and lines[1] == ""
    assert lines[2] == "ground\t1\t1"  # the initial state comes first
    assert lines[3] == "take_off\tair\tc\to"
    assert "blip\thover\tuc\tuo" in lines and "tick\tair\tc\tuo" in lines
    b = read_model(tmp_path / "d.fsm")
    assert b.initial == "ground" and b.name == "d"
    assert b.event("blip") == Event("blip", False, False)


BAD_FSM = [
    ("", 1, "empty file"),
    ("two\n", 1, "expected the number of states"),
    ("1\n\np 1\n", 3, "expected a state line"),
    ("1\n\np 2 0\n", 3, "marked flag must be 0 or 1"),
    ("1\n\np 1 1\na p x o\n", 4, "controllability must be c or uc"),
    ("1\n\np 1 1\na p c yes\n", 4, "observability must be o, uo, 1 or 0"),
    ("2\n\np 1 1\na q c o\n\nq 0 1\na p uc o\n", 7, "event 'a' is uc/o here but c/o at line 4"),
    ("1\n\np 1 2\na p c o\na p2 c o\n", 5, "nondeterministic"),
    ("1\n\np 1 1\na z c o\n", 4, "target 'z' is not a listed state"),
    ("2\n\np 1 0\n", 3, "file ends after 1 of 2 states"),
    ("1\n\np 1 0\nq 0 0\n", 4, "more lines than the 1 declared states"),
    ("2\n\np 1 0\np 0 0\n", 4, "listed twice"),
    ("1\n\np 1 2\na p c o\n", 4, "declares 2 transitions"),
]


@pytest.mark.parametrize(("text", "line", "message"), BAD_FSM)
def test_malformed_fsm_names_file_and_line(text: str, line: int, message: str) -> None:
    with pytest.raises(FormatError) as err:
        parse_fsm(text, "bad.fsm")
    assert err.value.line == line, str(err.value)
    assert message in err.value.message
    assert str(err.value).startswith(f"bad.fsm:{line}: ")


def test_fsm_cannot_write_names_with_spaces(tmp_path: Path) -> None:
    with pytest.raises(FormatError, match="white space"):
        write_model(Automaton("x", ("a b",), (), (), "a b"), tmp_path / "x.fsm")
    assert not (tmp_path / "x.fsm").exists()


# --- JSON ---------------------------------------------------------------------------------------


def test_json_keeps_product_tuple_and_frozenset_states(tmp_path: Path) -> None:
    a = drone()
    b = Automaton(
        "Count",
        ("zero", "one"),
        (Event("land"), Event("take_off")),
        (("zero", "take_off", "one"), ("one", "land", "zero")),
        "zero",
        frozenset({"zero"}),
    )
    p = product(a, b)
    assert isinstance(p.initial, tuple)
    write_model(p, tmp_path / "p.json")
    q = read_model(tmp_path / "p.json")
    assert view(q) == view(p) and q.states == p.states
    data = json.loads((tmp_path / "p.json").read_text())
    assert data["format"] == "swarmdes-automaton/1"
    assert data["initial"] == ["ground", "zero"]
    sets = Automaton(
        "obs",
        (frozenset({"a", "b"}), frozenset()),
        (Event("e"),),
        ((frozenset({"a", "b"}), "e", frozenset()),),
        frozenset({"a", "b"}),
    )
    write_model(sets, tmp_path / "s.json")
    assert view(read_model(tmp_path / "s.json")) == view(sets)
    assert '{"set": ["a", "b"]}' in (tmp_path / "s.json").read_text()
    # other formats write product states relabelled
    write_model(p, tmp_path / "p.gen")
    assert read_model(tmp_path / "p.gen").initial == "ground.zero"


def test_json_refuses_states_it_cannot_represent(tmp_path: Path) -> None:
    a = Automaton("f", (1.5,), (), (), 1.5)
    with pytest.raises(FormatError, match="no JSON form"):
        write_model(a, tmp_path / "f.json")
    assert list(tmp_path.iterdir()) == []


def _json(**changes: Any) -> str:
    a = drone()
    text = json_text(a)
    for old, new in changes.items():
        text = text.replace(old.replace("_", " "), new, 1)
    return text


BAD_JSON = [
    ('{\n"format": "swarmdes-automaton/1",\n"name": "x",,\n}', 3, "invalid JSON"),
    ('{"name": "x"}', 1, 'no "format" key'),
    ('{\n  "format": "swarmdes-automaton/2"\n}', 2, "unsupported format"),
    (
        json_text(drone()).replace('"name": "Drone"', '"name": "Drone", "colour": 1'),
        3,
        "unknown key(s) 'colour'",
    ),
    (
        json_text(drone()).replace('["hover", "tick", "hover"]', '["hover", "tock", "hover"]'),
        32,
        "unknown event 'tock'",
    ),
    (
        json_text(drone()).replace('["hover", "tick", "hover"]', '["hover", "land", "air"]'),
        32,
        "nondeterministic",
    ),
    (json_text(drone()).replace('"broken",\n', '"ground",\n', 1), 16, "listed twice"),
    (json_text(drone()).replace('{"name": "land"', '{"name": "take_off"', 1), 6, "listed twice"),
    (json_text(drone()).replace('"initial": "ground"', '"initial": true'), 19, "not a state"),
    (
        json_text(drone()).replace('"initial": "ground"', '"initial": "nowhere"'),
        19,
        'not in "states"',
    ),
    (
        json_text(drone()).replace('["air", "land", "ground"]', '["air", "land"]'),
        26,
        "must be [source",
    ),
    (
        json_text(drone()).replace('"controllable": false', '"controllable": "no"', 1),
        7,
        "must be true or false",
    ),
]


@pytest.mark.parametrize(("text", "line", "message"), BAD_JSON)
def test_malformed_json_names_file_and_line(text: str, line: int, message: str) -> None:
    with pytest.raises(FormatError) as err:
        parse_json(text, "bad.json")
    assert err.value.line == line, (str(err.value), text.split("\n")[line - 1])
    assert message in err.value.message
    assert str(err.value).startswith(f"bad.json:{line}: ")


def test_json_is_utf8_only(tmp_path: Path) -> None:
    path = tmp_path / "x.json"
    path.write_bytes(b'{\n"name": "\xff"\n}')
    with pytest.raises(FormatError, match="invalid UTF-8") as err:
        read_model(path)
    assert err.value.line == 2


# --- dispatch and atomic writes ----------------------------------------------------------------


def test_unknown_extensions_name_the_file(tmp_path: Path) -> None:
    with pytest.raises(FormatError, match=r"unknown model format '\.txt'") as err:
        read_model(tmp_path / "m.txt")
    assert str(err.value).startswith(str(tmp_path / "m.txt"))
    with pytest.raises(FormatError, match="write-only"):
        read_model(tmp_path / "m.dot")
    with pytest.raises(FormatError, match="use 'swarmdes draw'"):
        write_model(drone(), tmp_path / "m.svg")
    assert list(tmp_path.iterdir()) == []


def test_failed_replace_leaves_target_and_no_temp_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    target = tmp_path / "d.json"
    target.write_text("keep me")

    def boom(src: str, dst: str) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError, match="No space"):
        write_model(drone(), target)
    assert target.read_text() == "keep me"
    assert [p.name for p in tmp_path.iterdir()] == ["d.json"]


def test_new_files_get_umask_permissions(tmp_path: Path) -> None:
    old = os.umask(0o022)
    try:
        write_model(drone(), tmp_path / "d.gen")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "d.gen").stat().st_mode) == 0o644


def test_missing_output_directory_is_named(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError) as err:
        write_model(drone(), tmp_path / "nope" / "d.gen")
    assert err.value.filename == str(tmp_path / "nope")


# --- DOT and drawing ---------------------------------------------------------------------------


def test_dot_styles() -> None:
    text = dot_text(drone())
    assert '"ground" [shape=doublecircle];' in text and '"air" [shape=circle];' in text
    assert '"__initial__" -> "ground";' in text
    fail = next(ln for ln in text.splitlines() if '"air" -> "broken"' in ln)
    assert "style=dashed" in fail and "color" not in fail
    blip = next(ln for ln in text.splitlines() if '"air" -> "hover"' in ln)
    assert "style=dashed" in blip and GREY in blip
    tick = next(ln for ln in text.splitlines() if '"air" -> "air"' in ln)
    assert "dashed" not in tick and GREY in tick
    land = next(ln for ln in text.splitlines() if '"air" -> "ground"' in ln)
    assert "dashed" not in land and "color" not in land
    weird = Automaton('a"b', ('x"y',), (Event("e"),), (('x"y', "e", 'x"y'),), 'x"y')
    assert 'digraph "a\\"b"' in dot_text(weird)


@pytest.mark.skipif(not __import__("shutil").which("dot"), reason="Graphviz not installed")
def test_graphviz_accepts_our_dot(tmp_path: Path) -> None:  # pragma: no cover - optional
    (tmp_path / "d.dot").write_text(dot_text(drone()))
    subprocess.run(
        ["dot", "-Tsvg", "-o", str(tmp_path / "d.svg"), str(tmp_path / "d.dot")], check=True
    )


def _svg(a: Automaton) -> ET.Element:
    return ET.fromstring(svg_text(layout(a)))


NS = "{http://www.w3.org/2000/svg}"


def test_svg_drawing_shows_every_state_transition_and_style() -> None:
    a = drone()
    root = _svg(a)
    groups = root.iter(f"{NS}g")
    states = [g for g in groups if "state" in g.get("class", "").split()]
    assert [g.get("data-name") for g in states] == list(a.states)
    marked = [g.get("data-name") for g in states if "marked" in g.get("class", "")]
    assert set(marked) == a.marked
    for g in states:  # a double circle for each marked state
        assert len(g.findall(f"{NS}ellipse")) == (2 if g.get("data-name") in a.marked else 1)
        assert g.find(f"{NS}text").text == g.get("data-name")
    drawn = set()
    for g in root.iter(f"{NS}g"):
        if "transition" not in g.get("class", "").split():
            continue
        path = g.find(f"{NS}path")
        events = g.get("data-events").split(", ")
        for ev in events:
            drawn.add((g.get("data-source"), ev, g.get("data-target")))
            e = a.event(ev)
            assert (path.get("stroke-dasharray") is not None) == (not e.controllable)
            assert (path.get("stroke") == GREY) == (not e.observable)
        assert g.find(f"{NS}text").text == ", ".join(events)
    assert drawn == set(a.transitions)
    assert root.find(f".//{NS}g[@class='initial']") is not None


@settings(max_examples=25, deadline=None)
@given(automata(min_states=1))
def test_layout_keeps_everything_on_the_canvas_and_states_apart(a: Automaton) -> None:
    lay = layout(a)
    for n in lay.nodes:
        assert n.rx <= n.x <= lay.width - n.rx and n.ry <= n.y <= lay.height - n.ry
    for e in lay.edges:
        for x, y in _sample(e.path) + e.arrow:  # the curve, not its control points
            assert -1 <= x <= lay.width + 1 and -1 <= y <= lay.height + 1
    for i, m in enumerate(lay.nodes):
        for n in lay.nodes[i + 1 :]:
            assert ((m.x - n.x) ** 2 + (m.y - n.y) ** 2) ** 0.5 > max(m.rx, m.ry) + max(n.rx, n.ry)


def test_draw_png_with_matplotlib(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    out = tmp_path / "d.png"
    assert draw(drone(), out, engine="python") == "python"
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width = int.from_bytes(data[16:20], "big")
    height = int.from_bytes(data[20:24], "big")
    lay = layout(drone())
    assert abs(width - 2 * lay.width) <= 2 and abs(height - 2 * lay.height) <= 2


def test_png_without_matplotlib_names_the_extra(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    for mod in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")]:
        monkeypatch.delitem(sys.modules, mod)
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(MissingExtraError, match=r"swarmdes\[report\]"):
        draw(drone(), tmp_path / "d.png", engine="python")
    assert list(tmp_path.iterdir()) == []
    draw(drone(), tmp_path / "d.svg", engine="python")  # SVG needs nothing
    assert (tmp_path / "d.svg").read_text().startswith("<?xml")


def _fake_dot(bindir: Path, body: str) -> None:
    bindir.mkdir()
    script = bindir / "dot"
    script.write_text(f"#!{sys.executable}\nimport sys\n{body}\n")
    script.chmod(0o755)


def test_draw_engines_dot_and_auto(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # a stand-in for Graphviz that records its arguments and input
    _fake_dot(
        tmp_path / "bin",
        (
            "args = sys.argv[1:]\nsrc = sys.stdin.read()\n"
            "open(args[args.index('-o') + 1], 'w').write('FAKE ' + args[0] + ' ' + src[:7])"
        ),
    )
    monkeypatch.setenv("PATH", str(tmp_path / "bin"))
    out = tmp_path / "d.svg"
    assert draw(drone(), out) == "dot"
    assert out.read_text() == "FAKE -Tsvg digraph"
    assert draw(drone(), out, engine="python") == "python"
    assert "<svg" in out.read_text()
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    assert draw(drone(), out, engine="auto") == "python"
    with pytest.raises(DrawError, match="not on PATH"):
        draw(drone(), tmp_path / "x.svg", engine="dot")
    assert not (tmp_path / "x.svg").exists()


def test_failing_graphviz_leaves_no_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    _fake_dot(tmp_path / "bin", "sys.stderr.write('Error: syntax error in line 3\\n')\nsys.exit(1)")
    monkeypatch.setenv("PATH", str(tmp_path / "bin"))
    with pytest.raises(DrawError, match=r"exit 1.*syntax error in line 3"):
        draw(drone(), tmp_path / "d.png", engine="dot")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bin"]


def test_draw_rejects_other_extensions(tmp_path: Path) -> None:
    with pytest.raises(FormatError, match=r"use \.svg or \.png"):
        draw(drone(), tmp_path / "d.pdf")


def test_model_error_is_not_swallowed_as_format_error() -> None:
    # sanity: a FormatError is a ModelError, so the CLI reports both the same way
    assert issubclass(FormatError, ModelError)


def test_json_deeply_nested_state_is_a_format_error() -> None:
    deep = "[" * 900 + "]" * 900
    text = (
        '{"format": "swarmdes-automaton/1", "name": "x", "events": [], '
        f'"states": [{deep}], "initial": null, "transitions": []}}'
    )
    with pytest.raises(FormatError, match="nested too deeply"):
        parse_json(text, "deep.json")
