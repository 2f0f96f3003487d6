"""A user's worst ``.wmod`` modules: instances (``<InstanceComponent>``, src/swarmdes/
des/formats/wmod_instance.py) found through odd paths, cycles, collisions of names
after prefixing and wrong bindings, and variables shared by PLANT and SPEC components
(wmod_kinds.py). Every outcome must be a result or the package's one-line
:class:`FormatError` naming a file and line, never a traceback, a run-away or a wrong
answer; each finding of the review keeps its test here. The reference for the mixed
kinds is the same module with every component a PLANT (its joint unfolding), whose
languages libFAUDES compares with the product of the parts."""

from __future__ import annotations

import os
import random
import re
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_wmod_efa import b, c, comp, edge, ev, i, module, node, var
from test_wmod_instance import SIMPLE, const, inst, mod, param, write
from test_wmod_mixed import all_plant

from swarmdes.des import FormatError, ModelError, supcon_many
from swarmdes.des.formats import parse_wmod, read_wmod
from swarmdes.des.formats.limits import ReadLimits


def _names(path: Path, limits: ReadLimits | None = None) -> list[tuple[str, str]]:
    return [(k, a.name) for k, a in read_wmod(path, limits)]


def _refused(path: Path) -> FormatError:
    with pytest.raises(FormatError) as err:
        read_wmod(path)
    assert "\n" not in str(err.value) and err.value.line is not None
    return err.value


TOP = mod(ev("a"), inst("I", "sub", e=i("a")))


# --- where the instantiated module is found ------------------------------------------


def test_paths_with_dotdot_and_absolute_paths_are_read(tmp_path: Path) -> None:
    # ModuleName is a path relative to the including file; '..' climbs, and an
    # absolute one stands for itself (Path's '/' semantics): both read the module
    up = write(tmp_path, **{"deep/top": mod(ev("a"), inst("I", "../sub", e=i("a"))), "sub": SIMPLE})
    assert _names(up) == [("PLANT", "I.G")]
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "m.wmod").write_text(SIMPLE)
    absolute = write(tmp_path, top2=mod(ev("a"), inst("J", str(tmp_path / "lib" / "m"), e=i("a"))))
    assert _names(absolute) == [("PLANT", "J.G")]


def test_a_directory_and_a_dangling_link_are_refused(tmp_path: Path) -> None:
    top = write(tmp_path, top=TOP)
    (tmp_path / "sub.wmod").mkdir()
    assert "cannot read module 'sub'" in _refused(top).message
    (tmp_path / "sub.wmod").rmdir()
    os.symlink(tmp_path / "nowhere.wmod", tmp_path / "sub.wmod")
    err = _refused(top)
    assert "cannot read module 'sub'" in err.message and "No such file" in err.message


def test_the_top_module_reached_again_through_a_link_is_a_cycle(tmp_path: Path) -> None:
    top = write(tmp_path, top=mod(ev("a"), inst("I", "alias", e=i("a"))))
    os.symlink(top, tmp_path / "alias.wmod")
    assert "module 'alias' instantiates itself (top -> top)" in _refused(top).message


def test_one_module_under_two_names_is_two_instances_not_a_cycle(tmp_path: Path) -> None:
    top = write(
        tmp_path,
        top=mod(ev("a"), inst("I", "sub", e=i("a")) + inst("J", "./sub", e=i("a"))),
        sub=SIMPLE,
    )
    assert _names(top) == [("PLANT", "I.G"), ("PLANT", "J.G")]


@pytest.mark.parametrize("loop", ["self", "pair"])
def test_a_loop_of_symbolic_links_is_refused_in_one_line(tmp_path: Path, loop: str) -> None:
    top = write(tmp_path, top=TOP)
    if loop == "self":
        os.symlink(tmp_path / "sub.wmod", tmp_path / "sub.wmod")
    else:
        os.symlink(tmp_path / "other.wmod", tmp_path / "sub.wmod")
        os.symlink(tmp_path / "sub.wmod", tmp_path / "other.wmod")
    err = _refused(top)
    assert err.path == str(top) and err.line == 5  # the <InstanceComponent>
    assert "instance 'I': cannot resolve module 'sub' (a loop of symbolic links)" in err.message


# --- names after prefixing -----------------------------------------------------------


@pytest.mark.parametrize(
    ("files", "message"),
    [
        # a component literally named like an instance's
        (
            {
                "top": mod(
                    ev("a"),
                    inst("I", "sub", e=i("a"))
                    + comp("PLANT", "I.G", node("s", initial=True), edge("s", "s", i("a"))),
                ),
                "sub": SIMPLE,
            },
            "component 'I.G' is defined twice",
        ),
        # an event of the including module named like the instance's local event
        (
            {
                "top": mod(ev("a") + ev("I.t"), inst("I", "sub", e=i("a"))),
                "sub": SIMPLE.replace(param("e"), param("e") + ev("t")),
            },
            "event 'I.t' is declared twice",
        ),
        # an instance 'A.B' and an instance 'B' inside an instance 'A'
        (
            {
                "top": mod(ev("a"), inst("A.B", "sub", e=i("a")) + inst("A", "y", e=i("a"))),
                "sub": SIMPLE,
                "y": mod(param("e"), inst("B", "sub", e=i("e"))),
            },
            "component 'A.B.G' is defined twice",
        ),
        # a variable 'I.x' of the including module and the instance's own 'x'
        (
            {
                "top": mod(
                    ev("a"),
                    var("I.x", b("..", c(0), c(1)), b("==", i("I.x"), c(0)))
                    + inst("I", "sub", e=i("a")),
                ),
                "sub": mod(
                    param("e"),
                    var("x", b("..", c(0), c(1)), b("==", i("x"), c(0)))
                    + comp(
                        "PLANT",
                        "G",
                        node("s", initial=True),
                        edge("s", "s", i("e"), actions=b("=", i("x"), c(1))),
                    ),
                ),
            },
            "variable 'x' clashes with an earlier name",
        ),
    ],
    ids=["component", "event", "nested-instance", "variable"],
)
def test_names_colliding_after_prefixing_are_refused(
    tmp_path: Path, files: dict[str, str], message: str
) -> None:
    assert message in _refused(write(tmp_path, **files)).message


def test_unicode_instance_and_module_names_are_kept(tmp_path: Path) -> None:
    top = write(tmp_path, top=mod(ev("a"), inst("Zelle-Ü💡", "süb", e=i("a"))), **{"süb": SIMPLE})
    assert _names(top) == [("PLANT", "Zelle-Ü💡.G")]


def test_two_instances_with_one_name_are_refused_where_they_are_written(tmp_path: Path) -> None:
    top = write(
        tmp_path,
        top=mod(ev("a"), inst("I", "sub", e=i("a")) + "\n" + inst("I", "sub", e=i("a"))),
        sub=SIMPLE.replace(param("e"), param("e") + ev("t")),
    )
    err = _refused(top)
    assert err.path == str(top) and err.line == 6
    assert err.message == "instance 'I' is defined twice in this module (lines 5 and 6)"


def test_a_loop_of_symbolic_links_on_the_command_line_is_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from swarmdes.cli import main

    top = write(tmp_path, top=TOP)
    os.symlink(tmp_path / "sub.wmod", tmp_path / "sub.wmod")
    assert main(["info", str(top)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(f"swarmdes: error: {top}:5: instance 'I': cannot resolve module 'sub'")


def test_one_instance_name_in_two_modules_is_two_instances(tmp_path: Path) -> None:
    # the name is checked per module: 'I' in top and 'I' inside the instance 'J'
    top = write(
        tmp_path,
        top=mod(ev("a"), inst("I", "sub", e=i("a")) + "\n" + inst("J", "mid", e=i("a"))),
        mid=mod(param("e"), inst("I", "sub", e=i("e"))),
        sub=SIMPLE,
    )
    assert _names(top) == [("PLANT", "I.G"), ("PLANT", "J.I.G")]


# --- bindings of the wrong kind --------------------------------------------------------


CONST_SUB = mod(
    param("e"),
    var("x", b("..", c(0), i("N")), b("==", i("x"), c(0)))
    + comp(
        "PLANT", "G", node("s", initial=True), edge("s", "s", i("e"), actions=b("=", i("x"), c(0)))
    ),
    '<ConstantAlias Name="N" Scope="REQUIRED_PARAMETER"/>',
)


@pytest.mark.parametrize(
    ("top", "sub", "message"),
    [
        (
            mod(ev("a"), inst("I", "sub", e=i(":accepting"))),
            SIMPLE,
            "but ':accepting' is a proposition",
        ),
        (
            mod(ev("a"), inst("I", "sub", e=c(3))),
            SIMPLE,
            "<IntConstant> in instance 'I' binding 'e'",
        ),
        (
            mod(ev("g", rng=b("..", c(0), c(1))), inst("I", "sub", e=i("g", c(5)))),
            SIMPLE,
            "parameter 'e' is bound to 'g[5]', which is not a declared event",
        ),
        (
            mod(ev("a"), inst("I", "sub", e=i("a"), N=c(10**12))),
            CONST_SUB,
            "1,000,000,000,001 states, over the limit",
        ),
        (
            mod(ev("a"), inst("I", "sub", e=i("a"), N=b("..", c(0), c(3)))),
            CONST_SUB,
            ".. needs an integer",
        ),
        (
            mod(ev("a"), inst("I", "sub", e=i("a"), N=i("a"))),
            CONST_SUB,
            "instance 'I' binding 'N' (a constant parameter of module 'sub'): event 'a' "
            "where a constant is needed",
        ),
        (
            mod(ev("a"), inst("I", "sub", e=i("a"), N=b("+", i(":accepting"), c(1)))),
            CONST_SUB,
            "binding 'N' (a constant parameter of module 'sub'): proposition ':accepting' "
            "where a constant is needed",
        ),
        (
            mod(ev("a"), inst("I", "sub", e=i("K")), const("K", c(1), "LOCAL")),
            SIMPLE,
            "parameter 'e' is bound to 'K', which is a constant, not an event",
        ),
    ],
    ids=[
        "proposition-for-event",
        "number-for-event",
        "bad-index",
        "huge-range",
        "range-for-int",
        "event-for-constant",
        "proposition-in-constant",
        "constant-for-event",
    ],
)
def test_bindings_of_the_wrong_kind_are_refused(
    tmp_path: Path, top: str, sub: str, message: str
) -> None:
    assert message in _refused(write(tmp_path, top=top, sub=sub)).message


# --- fan-out ---------------------------------------------------------------------------


def test_a_deep_binary_tree_of_instances_is_refused_before_it_is_expanded(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from swarmdes.des.formats.wmod_read import ModuleReader

    depth = 30
    files = {"l0": mod(ev("a"), inst("I0", "l1", e=i("a")) + inst("I1", "l1", e=i("a")))}
    for k in range(1, depth):
        nxt = f"l{k + 1}"
        files[f"l{k}"] = mod(param("e"), inst("I0", nxt, e=i("e")) + inst("I1", nxt, e=i("e")))
    files[f"l{depth}"] = mod(param("e"), "")
    top = write(tmp_path, **files)
    calls = 0
    expand = ModuleReader.expand

    def counted(self: ModuleReader) -> None:
        nonlocal calls
        calls += 1
        expand(self)

    monkeypatch.setattr(ModuleReader, "expand", counted)
    with pytest.raises(FormatError, match="expand to more than 40,000 elements"):
        read_wmod(top, ReadLimits(states=20_000, transitions=20_000))
    assert calls < 100


def test_an_instance_is_counted_once_whatever_its_bindings_expand_to(tmp_path: Path) -> None:
    from swarmdes.des.formats.wmod_count import module_file, module_size
    from swarmdes.des.formats.wmod_read import ModuleReader, ModuleState
    from swarmdes.des.formats.wmod_xml import parse_xml

    # 100 instances of a module of S elements: measured before they are expanded and
    # counted once (a limit between 100 S and 200 S reads them), and a foreach whose
    # range a binding makes long is counted as it expands, after its measure
    sub = mod(param("e"), comp("PLANT", "G", node("s", initial=True), edge("s", "s", i("e"))))
    top = write(
        tmp_path,
        top=mod(ev("a"), "".join(inst(f"I{k}", "sub", e=i("a")) for k in range(100))),
        sub=sub,
    )
    path, key = module_file(str(top), "sub")
    size = module_size(ModuleState(ReadLimits()), path, key, ())
    assert size == len(re.findall(r"<[A-Za-z]", sub))  # every element of the file
    limit = 150 * size
    limits = ReadLimits(states=limit // 2, transitions=limit - limit // 2)
    assert [n for _, n in _names(top, limits)] == [f"I{k}.G" for k in range(100)]
    reader = ModuleReader(parse_xml(top.read_bytes(), str(top)), str(top), limits)
    reader.read()
    assert 100 * size <= reader.state.elements <= 100 * (size + 3) + 20
    looped = mod(
        param("e"),
        '<ForeachComponent Name="k">'
        + b("..", c(1), i("N"))
        + "<ComponentList>"
        + comp("PLANT", "", node("s", initial=True), edge("s", "s", i("e")), i("G", i("k")))
        + "</ComponentList></ForeachComponent>",
        const("N"),
    )
    few = write(tmp_path, top=mod(ev("a"), inst("I", "sub", e=i("a"), N=c(3))), sub=looped)
    assert len(_names(few)) == 3
    many = write(tmp_path, top=mod(ev("a"), inst("I", "sub", e=i("a"), N=c(15_000))), sub=looped)
    with pytest.raises(FormatError, match="expand to more than 40,000 elements") as err:
        read_wmod(many, ReadLimits(states=20_000, transitions=20_000))
    assert err.value.path == str(tmp_path / "sub.wmod")


# --- variables shared by PLANT and SPEC ---------------------------------------------------


def test_an_unfolded_name_equal_to_a_component_name_is_refused_in_one_line() -> None:
    text = module(
        ev("a"),
        var("v", b("..", c(0), c(1)), b("==", i("v"), c(0)))
        + comp("PLANT", "A||B||C", node("s", initial=True), edge("s", "s", i("a")))
        + comp(
            "PLANT",
            "A||B",
            node("s", initial=True),
            edge("s", "s", i("a"), actions=b("=", i("v"), c(1))),
        )
        + comp(
            "PLANT",
            "C",
            node("s", initial=True),
            edge("s", "s", i("a"), guards=b("==", i("v"), c(1))),
        ),
    )
    with pytest.raises(FormatError) as err:
        parse_wmod(text.encode(), "t.wmod")
    e = err.value
    assert "\n" not in str(e) and e.path == "t.wmod"
    assert e.message.startswith(
        "component 'A||B||C' is defined twice after unfolding: the component at line "
    )
    assert "and the components sharing variables with 'A||B' (at line " in e.message


EVENTS = (("c1", True), ("c2", True), ("u1", False), ("u2", False))


def random_mixed_module(seed: int) -> str:
    """One or two PLANT and one or two SPEC components over variables x (the plants'
    mostly) and y (the specs' mostly), with random guards and updates, on controllable
    and uncontrollable events: specs updating their memory on uncontrollable events,
    plants reading it on controllable ones, and some modules the reader must refuse."""
    r = random.Random(seed)
    variables = [("x", r.randint(1, 2)), ("y", r.randint(1, 2))][: r.randint(1, 2)]
    text = ""
    for name, top in variables:
        marking = b("==", i(name), c(0)) if r.random() < 0.5 else ""
        text += var(name, b("..", c(0), c(top)), b("==", i(name), c(0)), marking)
    kinds = ["PLANT"] * r.randint(1, 2) + ["SPEC"] * r.randint(1, 2)
    for k, kind in enumerate(kinds):
        n = r.randint(1, 2)
        nodes = "".join(node(f"l{j}", initial=j == 0, marked=r.random() < 0.6) for j in range(n))
        edges = ""
        owned = variables[:1] if kind == "PLANT" else variables[-1:]
        for _ in range(r.randint(1, 4)):
            name = r.choice(EVENTS[:3] if kind == "PLANT" else EVENTS)[0]
            controllable = dict(EVENTS)[name]
            guard = action = ""
            if r.random() < 0.5:
                vname, top = r.choice(variables if kind != "PLANT" or controllable else owned)
                guard = b(r.choice(["==", "<", ">"]), i(vname), c(r.randint(0, top)))
            if r.random() < 0.5:
                vname, top = r.choice(owned if r.random() < 0.8 else variables)
                action = r.choice([b("=", i(vname), c(r.randint(0, top))), b("+=", i(vname), c(1))])
            edges += edge(f"l{r.randrange(n)}", f"l{r.randrange(n)}", i(name), guard, action)
        text += comp(kind, f"{kind[0]}{k}", nodes, edges)
    return module("".join(ev(name, ctrl) for name, ctrl in EVENTS), text)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 10**6))
def test_the_parts_of_random_mixed_modules_compose_to_their_joint_unfolding(seed: int) -> None:
    faudes: Any = pytest.importorskip("faudes")
    from swarmdes.bench.faudes_bridge import faudes_parallel, to_faudes

    text = random_mixed_module(seed)
    refused: FormatError | None = None
    try:
        parts = parse_wmod(text.encode(), "t.wmod")[1]
    except FormatError as err:  # the cases the kinds cannot be kept apart in
        refused = err
    if refused is not None:
        assert "\n" not in str(refused) and refused.line is not None
        return
    joint = parse_wmod(all_plant(text).encode(), "t.wmod")[1]
    ours = faudes_parallel([to_faudes(a) for _, a in parts])
    ref = faudes_parallel([to_faudes(a) for _, a in joint])

    def closed(g: Any) -> Any:
        h = faudes.Generator(g)
        h.InjectMarkedStates(h.States())
        return h

    assert faudes.LanguageEquality(ours, ref)
    assert faudes.LanguageEquality(closed(ours), closed(ref))
    # and the supervisor of the parts is libFAUDES's (a spec with an event no plant
    # has is refused by supcon, as docs/formats.md says)
    plants = [a for k, a in parts if k == "PLANT"]
    specs = [a for k, a in parts if k == "SPEC"]
    foreign = {e.name for s in specs for e in s.events} - {e.name for p in plants for e in p.events}
    if foreign:
        with pytest.raises(ModelError, match="not in the alphabet of plant"):
            supcon_many(plants, specs)
        return
    sup = supcon_many(plants, specs)
    plant = faudes_parallel([to_faudes(a) for a in plants])
    spec = faudes.Generator(faudes_parallel([to_faudes(a) for a in specs]))
    faudes.InvProject(spec, plant.Alphabet())
    theirs = faudes.Generator()
    faudes.SupCon(plant, spec, theirs)
    if sup.is_empty:
        assert theirs.Size() == 0
    else:
        assert faudes.LanguageEquality(to_faudes(sup), theirs)
        assert faudes.LanguageEquality(closed(to_faudes(sup)), closed(theirs))
