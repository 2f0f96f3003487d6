"""Writing says what it drops (issue 17): ``losses`` and the one ``FormatWarning``
per written file, checked against what actually reads back and against the
construct table of docs/formats.md."""

from __future__ import annotations

import json
import re
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from swarmdes.cli import main
from swarmdes.des import Automaton, Event, FormatError
from swarmdes.des.automaton import _flat_name
from swarmdes.des.errors import FormatWarning
from swarmdes.des.formats import (
    losses,
    read_components_any,
    read_model,
    write_components,
    write_model,
)
from swarmdes.des.formats.losses import LOST_IN
from swarmdes.des.nondeterministic import NondeterministicAutomaton, as_nondeterministic

DOCS = Path(__file__).resolve().parents[2] / "docs" / "formats.md"
FORMATS = (".gen", ".fsm", ".json", ".wmod", ".cif")

Model = Automaton | NondeterministicAutomaton


def _model(
    attributes: dict[str, dict[Any, str]] | None = None,
    states: tuple[Any, ...] = ("s0", "s1"),
    events: tuple[Event, ...] = (Event("a"), Event("b", False)),
    nd: bool = False,
) -> Model:
    """``g``: s0 -a-> s1 -b-> s0 (states renamed by ``states``); nondeterministic: also
    s0 -a-> s0."""
    p, q = states
    trans = [(p, "a", q), (q, "b", p)]
    a = Automaton("g", states, events, tuple(trans), p, frozenset({p}), attributes or {})
    if not nd:
        return a
    n = as_nondeterministic(a)
    more = (*n.transitions, (p, "a", p))
    return NondeterministicAutomaton(
        "g", n.states, n.events, more, n.initials, n.marked, n.attributes
    )


def _attr(kind: str) -> Callable[[Model, Model], bool]:
    """The content of one attribute kind is the same in two models."""
    return lambda a, b: dict(a.attributes.get(kind, {})) == dict(b.attributes.get(kind, {}))


def _state_names(a: Model, b: Model) -> bool:
    if all(isinstance(s, str) for s in b.states) and not all(isinstance(s, str) for s in a.states):
        return [_flat_name(s) for s in a.states] == list(b.states)
    return list(a.states) == list(b.states)


def _flags(a: Model, b: Model) -> bool:
    return [(e.name, e.controllable, e.observable) for e in a.events] == [
        (e.name, e.controllable, e.observable) for e in b.events
    ]


T = ("s0", "a", "s1")
#: kind (a key of LOST_IN) -> (model having only that kind of content, what must read
#: back the same, the words the warning uses).
CASES: dict[str, tuple[Callable[[bool], Model], Callable[[Model, Model], bool], str]] = {
    "state attributes": (
        lambda nd: _model({"state": {"s1": "0x01"}}, nd=nd),
        _attr("state"),
        "1 state attribute",
    ),
    "event attributes": (
        lambda nd: _model({"event": {"a": "0x10", "b": "0x20"}}, nd=nd),
        _attr("event"),
        "2 event attributes",
    ),
    "transition attributes": (
        lambda nd: _model({"transition": {T: "+Q+"}}, nd=nd),
        _attr("transition"),
        "1 transition attribute",
    ),
    "extra event flags": (
        lambda nd: _model({"event": {"a": "+Yp+"}}, nd=nd),
        _attr("event"),
        re.escape("1 event's extra flags (+Yp+)"),
    ),
    "transition probabilities": (
        lambda nd: _model({"probability": {T: "0.25", ("s1", "b", "s0"): "1"}}, nd=nd),
        _attr("probability"),
        "2 transition probabilities",
    ),
    "other attribute kinds": (
        lambda nd: _model({"mine": {"s0": "x"}}, nd=nd),
        _attr("mine"),
        "1 attribute of kind 'mine'",
    ),
    "observability": (
        lambda nd: _model(events=(Event("a"), Event("b", False, False)), nd=nd),
        _flags,
        re.escape("the observability of 1 event ('b': read back observable)"),
    ),
    "events without transitions": (
        lambda nd: _model(events=(Event("a"), Event("b"), Event("idle")), nd=nd),
        lambda a, b: a.event_names == b.event_names,
        re.escape("1 event without transitions ('idle')"),
    ),
    "automaton name": (
        lambda nd: _model(nd=nd),
        lambda a, b: a.name == b.name,
        "the automaton's name 'g'",
    ),
    "colliding state names": (
        # ('a', 'b') and 'a.b' would both be named a.b: the writers number them
        lambda nd: _model(states=(("a", "b"), "a.b"), nd=nd),
        _state_names,
        re.escape("the names of 2 states (two would be named alike, so they are numbered 0..1)"),
    ),
    "state names that are not CIF identifiers": (
        lambda nd: _model(states=("s-0", "s1"), nd=nd),
        _state_names,
        re.escape("the names of 2 states (written q0..q1: 's-0' is not a CIF identifier)"),
    ),
}


def test_every_kind_of_loss_has_a_case() -> None:
    assert set(CASES) == set(LOST_IN)


def _write(model: Model, path: Path) -> list[warnings.WarningMessage]:
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        write_model(model, path)
    return [w for w in seen if issubclass(w.category, FormatWarning)]


def _read_back(path: Path) -> Model:
    [(_, back)] = read_components_any(path)
    return back


@pytest.mark.parametrize("nd", [False, True], ids=["dfa", "nfa"])
@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("kind", sorted(CASES))
def test_a_write_warns_exactly_when_the_content_does_not_read_back(
    kind: str, fmt: str, nd: bool, tmp_path: Path
) -> None:
    build, same, words = CASES[kind]
    model = build(nd)
    # the file is named after the automaton, so that only the case's content is at
    # stake, except for the name itself
    path = tmp_path / (("out" if kind == "automaton name" else model.name) + fmt)
    seen = _write(model, path)
    back = _read_back(path)
    lost = fmt in LOST_IN[kind]
    assert same(model, back) is not lost  # the loss is real, and only where it is said
    assert len(seen) == (1 if lost else 0), [str(w.message) for w in seen]
    if lost:
        message = str(seen[0].message)
        head = f"{path}: the {fmt} format cannot hold "
        assert message.startswith(head) and message.endswith("; they are not written")
        assert re.search(words, message), message
        listed = message.removeprefix(head).removesuffix("; they are not written")
        assert listed == ", ".join(losses(model, fmt, path))


@pytest.mark.parametrize("kind", sorted(CASES))
def test_dot_is_a_picture_and_says_nothing(kind: str, tmp_path: Path) -> None:
    model = CASES[kind][0](False)
    assert _write(model, tmp_path / "out.dot") == []
    assert losses(model, ".dot") == []


def test_with_pytest_warns_the_message_names_the_file_and_all_losses(tmp_path: Path) -> None:
    a = _model({"state": {"s1": "0x01"}, "event": {"a": "+Yp+"}})
    with pytest.warns(FormatWarning) as seen:
        write_model(a, tmp_path / "out.fsm")
    assert [str(w.message) for w in seen] == [
        f"{tmp_path / 'out.fsm'}: the .fsm format cannot hold 1 state attribute, 1 event's "
        "extra flags (+Yp+), the automaton's name 'g'; they are not written"
    ]
    assert seen[0].filename == __file__  # the warning points at the caller of write_model


def test_fsm_named_after_the_automaton_keeps_its_name(tmp_path: Path) -> None:
    a = _model()
    assert losses(a, ".fsm", tmp_path / "g.fsm") == []
    assert losses(a, ".fsm") == ["the automaton's name 'g'"]  # no file: the name is at stake
    assert _write(a, tmp_path / "g.fsm") == []
    assert read_model(tmp_path / "g.fsm").name == "g"


def test_many_events_are_counted_and_a_few_named() -> None:
    events = tuple(Event(n, False, False) for n in ("a", "b", "c", "d", "e"))
    a = Automaton("g", ("s",), events, (("s", "a", "s"),), "s")
    assert losses(a, ".cif") == [
        "the observability of 5 events ('a', 'b', 'c', ...: read back observable)"
    ]
    assert losses(a, ".fsm", "g.fsm") == ["4 events without transitions ('b', 'c', 'd', ...)"]
    flags = {"event": {"a": "+Yp+", "b": "+Yp+", "c": "+F+"}}
    assert losses(a.replace(attributes=flags), ".wmod")[0] == "3 events' extra flags (+Yp+, +F+)"


def test_attributes_of_unknown_states_are_not_the_model_content() -> None:
    a = _model({"state": {"gone": "0x01"}, "transition": {("s0", "b", "s1"): "+Q+"}})
    assert losses(a, ".fsm", "g.fsm") == []


def test_tuple_states_with_distinct_names_are_written_silently(tmp_path: Path) -> None:
    """Our choice (docs/formats.md, State names): the renaming is one to one."""
    a = _model({"state": {("c", "d"): "0x01"}}, states=(("a", "b"), ("c", "d")))
    for fmt in (".gen", ".json"):
        assert _write(a, tmp_path / f"g{fmt}") == []
    assert read_model(tmp_path / "g.gen").states == ("a.b", "c.d")
    assert read_model(tmp_path / "g.gen").attributes["state"] == {"c.d": "0x01"}
    assert read_model(tmp_path / "g.json").states == (("a", "b"), ("c", "d"))
    # CIF takes no dots in names: there the names are lost and said so
    assert losses(a, ".cif") == [
        "1 state attribute",
        "the names of 2 states (written q0..q1: 'a.b', 'c.d' are not CIF identifiers)",
    ]


def test_relabelling_keeps_probabilities_and_nfa_attributes(tmp_path: Path) -> None:
    """The attributes follow their states through relabel (Automaton and NFA), so the
    formats that hold them keep them for tuple states too."""
    probs = {"probability": {(("a", "b"), "a", ("c", "d")): "0.5"}}
    a = _model(probs, states=(("a", "b"), ("c", "d")))
    assert _write(a, tmp_path / "g.fsm") == []
    assert read_model(tmp_path / "g.fsm").attributes["probability"] == {("a.b", "a", "c.d"): "0.5"}
    nd = _model({"state": {("c", "d"): "0x01"}}, states=(("a", "b"), ("c", "d")), nd=True)
    assert nd.relabel().attributes["state"] == {"c.d": "0x01"}
    assert _write(nd, tmp_path / "g.gen") == []
    [(_, back)] = read_components_any(tmp_path / "g.gen")
    assert back.attributes["state"] == {"c.d": "0x01"}


def test_gen_json_gen_with_attributes_is_silent_and_libfaudes_reads_it(tmp_path: Path) -> None:
    pytest.importorskip("faudes")
    from faudes_bridge import load_gen

    a = _model(
        {
            "state": {"s1": "0x01"},
            "event": {"a": "+Yp+"},
            "transition": {T: "+Q+"},
            "probability": {T: "0.25"},
        }
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        write_model(a, tmp_path / "g.json")
        back = read_model(tmp_path / "g.json")
        write_model(back, tmp_path / "g2.json")
        no_probability = {**back.attributes, "probability": {}}  # .gen has no place for it
        write_model(back.replace(attributes=no_probability), tmp_path / "g.gen")
        again = read_model(tmp_path / "g.gen")
    assert {k: dict(v) for k, v in again.attributes.items()} == {
        "state": {"s1": "0x01"},
        "event": {"a": "+Yp+"},
        "transition": {T: "+Q+"},
    }
    assert (tmp_path / "g.json").read_text() == (tmp_path / "g2.json").read_text()
    ref = load_gen(tmp_path / "g.gen")  # libFAUDES skips the attributes
    assert set(ref.states) == set(a.states) and _flags(a, ref)


def _two_components() -> list[tuple[str, Model]]:
    g = _model({"state": {"s1": "0x01"}})
    h = Automaton("h", ("p",), (Event("a"), Event("u", False, False)), (("p", "u", "p"),), "p",
                  attributes={"probability": {("p", "u", "p"): "1"}})  # fmt: skip
    return [("PLANT", g), ("SPEC", h)]


def test_modules_warn_once_naming_each_component(tmp_path: Path) -> None:
    comps = _two_components()
    with pytest.warns(FormatWarning) as seen:
        write_components(tmp_path / "m.wmod", comps)
    assert [str(w.message) for w in seen] == [
        f"{tmp_path / 'm.wmod'}: the .wmod format cannot hold 1 state attribute of g, "
        "1 transition probability of h; they are not written"
    ]
    with pytest.warns(FormatWarning) as seen:
        write_components(tmp_path / "m.cif", comps)
    assert len(seen) == 1
    assert "1 state attribute of g, 1 transition probability of h, the observability of " in str(
        seen[0].message
    )
    assert [a.name for _, a in read_components_any(tmp_path / "m.cif")] == ["g", "h"]


def test_write_components_to_a_one_automaton_format(tmp_path: Path) -> None:
    with pytest.raises(FormatError, match=r"\.fsm holds one automaton, not 2"):
        write_components(tmp_path / "m.fsm", _two_components())
    assert not (tmp_path / "m.fsm").exists()
    with pytest.warns(FormatWarning, match="the automaton's name 'h'"):
        write_components(tmp_path / "m.fsm", _two_components()[1:])


def test_a_refused_write_does_not_warn(tmp_path: Path) -> None:
    nd = _model({"state": {"s1": "0x01"}}, nd=True)
    two = NondeterministicAutomaton(
        "g", nd.states, nd.events, nd.transitions, frozenset(nd.states), nd.marked, nd.attributes
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(FormatError, match="one initial state"):
            write_model(two, tmp_path / "g.fsm")


ATTR_GEN = """<Generator name="g">
<Alphabet>
a +CYp+ b
</Alphabet>
<States>
s0 s1 0x01
</States>
<TransRel>
s0 a s1
s1 b s0
</TransRel>
<InitStates> s0 </InitStates>
<MarkedStates> s0 </MarkedStates>
</Generator>
"""


def test_cli_convert_prints_the_one_warning_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    src = tmp_path / "attr.gen"
    src.write_text(ATTR_GEN)
    out = tmp_path / "out.fsm"
    assert main(["convert", str(src), str(out)]) == 0
    stdout, stderr = capsys.readouterr()
    assert stdout == f"{out}: g (2 states, 2 transitions)\n"
    assert stderr == (
        f"swarmdes: warning: {out}: the .fsm format cannot hold 1 state attribute, 1 "
        "event's extra flags (+Yp+), the automaton's name 'g'; they are not written\n"
    )
    # lossless: .gen -> .json -> .gen says nothing and keeps the attributes
    assert main(["convert", str(src), str(tmp_path / "g.json")]) == 0
    assert main(["convert", str(tmp_path / "g.json"), str(tmp_path / "back.gen")]) == 0
    assert capsys.readouterr().err == ""
    back = read_model(tmp_path / "back.gen")
    assert back.attributes == read_model(src).attributes
    # a module: one line for the file
    assert main(["convert", str(src), str(tmp_path / "m.wmod")]) == 0
    stderr = capsys.readouterr().err
    assert stderr.count("\n") == 1
    assert stderr.startswith(f"swarmdes: warning: {tmp_path / 'm.wmod'}: the .wmod format")


def test_cli_json_output_stays_parseable_with_a_warning(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    plant = _model()
    write_model(plant, tmp_path / "g.gen")
    code = main(["supcon", "--plant", str(tmp_path / "g.gen"), "-o", str(tmp_path / "s.fsm"),
                 "--json"])  # fmt: skip
    stdout, stderr = capsys.readouterr()
    assert code == 0
    assert json.loads(stdout)["states"] == 2
    assert stderr == (
        f"swarmdes: warning: {tmp_path / 's.fsm'}: the .fsm format cannot hold the "
        "automaton's name 'supervisor'; they are not written\n"
    )


def _docs_table() -> dict[str, dict[str, str]]:
    """The construct table of docs/formats.md: first cell -> {format: cell}."""
    text = DOCS.read_text("utf-8")
    section = text.split("## Constructs", 1)[1].split("\n## ", 1)[0]
    rows = [ln for ln in section.splitlines() if ln.startswith("| ")]
    header = [c.strip().strip("`") for c in rows[0].strip("|").split("|")]
    assert header[1:] == list(FORMATS)
    table = {}
    for row in rows[1:]:
        cells = [c.strip() for c in row.strip("|").split("|")]
        table[cells[0]] = dict(zip(header[1:], cells[1:], strict=True))
    return table


#: The rows of the docs table that speak of each kind of LOST_IN.
DOC_ROWS = {
    "state attributes": "state/event/transition attributes",
    "event attributes": "state/event/transition attributes",
    "transition attributes": "state/event/transition attributes",
    "extra event flags": "extra event flag letters",
    "transition probabilities": "transition probability",
    "other attribute kinds": "attributes of other kinds",
    "observability": "event controllability / observability",
    "events without transitions": "events without transitions",
    "automaton name": "the automaton's name",
    "colliding state names": "states whose relabelled names collide",
    "state names that are not CIF identifiers": "state names that are not CIF identifiers",
}


def test_the_docs_table_and_lost_in_agree() -> None:
    table = _docs_table()
    rows = {}
    for kind, start in DOC_ROWS.items():
        [label] = [label for label in table if label.startswith(start)]
        rows[kind] = label
        lost = {fmt for fmt, cell in table[label].items() if "lost" in cell}
        assert lost == LOST_IN[kind], (kind, label)
    # every "lost" cell of the table is a kind the writers warn about
    with_lost = {label for label, row in table.items() if any("lost" in c for c in row.values())}
    assert with_lost == set(rows.values())


def test_gen_event_attribute_without_flags_is_not_read_as_flags(tmp_path: Path) -> None:
    """An attribute after an event without C/o flags (``b 0x20``) would read back as
    its flags (0x20: unobservable); the writer puts an empty ``++`` first, which
    libFAUDES reads as the default flags too."""
    pytest.importorskip("faudes")
    from faudes_bridge import load_gen

    a = _model({"event": {"a": "0x10", "b": "0x20"}})
    write_model(a, tmp_path / "g.gen")
    assert "b ++ 0x20" in (tmp_path / "g.gen").read_text()
    back = read_model(tmp_path / "g.gen")
    assert _flags(a, back) and back.attributes["event"] == {"a": "0x10", "b": "0x20"}
    assert _flags(a, load_gen(tmp_path / "g.gen"))
