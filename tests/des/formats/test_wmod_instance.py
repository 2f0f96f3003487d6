"""Instances of other modules (``<InstanceComponent>``, src/swarmdes/des/formats/
wmod_instance.py): the instantiated file is found next to the including one, its
parameters bound, its names prefixed with the instance name. Each module is written
for the test; the reference for what an instance means is the same model written
out flat by hand (names as Waters gives them), read by the same reader, and, for
the product, libFAUDES."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from test_wmod_efa import NS, b, c, comp, edge, ev, facts, i, node, var

from swarmdes.des import Automaton, FormatError
from swarmdes.des.formats import parse_wmod, read_wmod
from swarmdes.des.formats.limits import ReadLimits


def param(name: str, kind: str = "CONTROLLABLE", scope: str = "REQUIRED_PARAMETER") -> str:
    return f'<EventDecl Kind="{kind}" Name="{name}" Scope="{scope}"/>'


def const(name: str, expr: str = "", scope: str = "REQUIRED_PARAMETER") -> str:
    body = f"<ConstantAliasExpression>{expr}</ConstantAliasExpression>" if expr else ""
    return f'<ConstantAlias Name="{name}" Scope="{scope}">{body}</ConstantAlias>'


def mod(events: str, components: str, constants: str = "") -> str:
    consts = f"<ConstantAliasList>{constants}</ConstantAliasList>" if constants else ""
    return (
        f'<?xml version="1.0" encoding="UTF-8"?>\n<Module Name="m" {NS}>\n{consts}'
        '<EventDeclList><EventDecl Kind="PROPOSITION" Name=":accepting"/>'
        f"{events}</EventDeclList>\n<ComponentList>\n{components}\n</ComponentList>\n</Module>\n"
    )


def inst(name: str, module: str, **bindings: str) -> str:
    body = "".join(
        f'<ParameterBinding Name="{k}">{v}</ParameterBinding>' for k, v in bindings.items()
    )
    return f'<InstanceComponent ModuleName="{module}" Name="{name}">{body}</InstanceComponent>'


# A cell: a machine whose counter x counts up to the bound constant N on 'go' (a
# required event parameter), and 'fin' (uncontrollable, required) resets it; 'tick' is
# the cell's own event; 'M' an optional constant (default 1) that the guard adds.
CELL = mod(
    param("go") + param("fin", "UNCONTROLLABLE") + ev("tick"),
    var("x", b("..", c(0), i("N")), b("==", i("x"), c(0)), b("==", i("x"), c(0)))
    + comp(
        "PLANT",
        "Mach",
        node("s", initial=True, marked=True),
        edge(
            "s",
            "s",
            i("go"),
            b("<", i("x"), b("+", i("N"), b("-", i("M"), c(1)))),
            b("+=", i("x"), c(1)),
        )
        + edge("s", "s", i("fin"), actions=b("=", i("x"), c(0)))
        + edge("s", "s", i("tick")),
    ),
    const("N") + const("M", c(1), "OPTIONAL_PARAMETER"),
)

TOP = mod(
    ev("goA") + ev("goB") + ev("fin", controllable=False),
    inst("A", "cell", go=i("goA"), fin=i("fin"), N=c(1))
    + inst("B", "cell", go=i("goB"), fin=i("fin"), N=b("+", c(1), c(1)))
    + comp(
        "SPEC",
        "order",
        node("a", initial=True, marked=True) + node("b"),
        edge("a", "b", i("goA")) + edge("b", "a", i("goB")),
    ),
)

# The same model written out flat by hand, named as Waters names instances.
FLAT = mod(
    ev("goA") + ev("goB") + ev("fin", controllable=False) + ev("A.tick") + ev("B.tick"),
    "".join(
        var(f"{n}.x", b("..", c(0), c(top)), b("==", i(f"{n}.x"), c(0)), b("==", i(f"{n}.x"), c(0)))
        + comp(
            "PLANT",
            f"{n}.Mach",
            node("s", initial=True, marked=True),
            edge("s", "s", i(f"go{n}"), b("<", i(f"{n}.x"), c(top)), b("+=", i(f"{n}.x"), c(1)))
            + edge("s", "s", i("fin"), actions=b("=", i(f"{n}.x"), c(0)))
            + edge("s", "s", i(f"{n}.tick")),
        )
        for n, top in (("A", 1), ("B", 2))
    )
    + comp(
        "SPEC",
        "order",
        node("a", initial=True, marked=True) + node("b"),
        edge("a", "b", i("goA")) + edge("b", "a", i("goB")),
    ),
)


def write(folder: Path, **files: str) -> Path:
    for name, text in files.items():
        path = folder / f"{name}.wmod"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return folder / f"{next(iter(files))}.wmod"


def normalised(comps: list[tuple[str, Automaton]]) -> list[tuple[str, str, object]]:
    return [
        (kind, a.name, (facts(a), {(e.name, e.controllable) for e in a.events}))
        for kind, a in comps
    ]


def test_instances_read_as_the_same_model_written_flat(tmp_path: Path) -> None:
    top = write(tmp_path, top=TOP, cell=CELL)
    comps = read_wmod(top)
    assert [(k, a.name) for k, a in comps] == [
        ("PLANT", "A.Mach"),
        ("PLANT", "B.Mach"),
        ("SPEC", "order"),
    ]
    flat = parse_wmod(FLAT.encode(), tmp_path / "flat.wmod")[1]
    assert normalised(comps) == normalised(flat)
    # by hand: A counts to N = 1 (2 states), B to N = 2 (3 states); fin resets both
    a, bb = comps[0][1], comps[1][1]
    assert (a.num_states, bb.num_states) == (2, 3)
    assert {e.name for e in a.events} == {"goA", "fin", "A.tick"}
    assert a.event("fin").controllable is False


def test_the_product_of_the_instances_equals_libfaudes_on_the_flat_model(tmp_path: Path) -> None:
    faudes = pytest.importorskip("faudes")
    from swarmdes.bench.faudes_bridge import faudes_parallel, to_faudes

    ours = faudes_parallel(
        [to_faudes(a) for _, a in read_wmod(write(tmp_path, top=TOP, cell=CELL))]
    )
    ref = faudes_parallel([to_faudes(a) for _, a in parse_wmod(FLAT.encode(), "flat.wmod")[1]])
    assert faudes.LanguageEquality(ours, ref)
    assert (ours.Size(), ours.TransRelSize()) == (ref.Size(), ref.TransRelSize())


def test_nested_instances_in_folders_foreach_indices_and_event_lists(tmp_path: Path) -> None:
    # top -> lib/pair (two cells C[0], C[1] by foreach, N bound to k + 1) -> lib/cell,
    # found next to lib/pair; pair's 'go' is bound to a list of two events
    pair = mod(
        param("go") + param("fin", "UNCONTROLLABLE"),
        '<ForeachComponent Name="k">'
        + b("..", c(0), c(1))
        + "<ComponentList>"
        + '<InstanceComponent ModuleName="cell">'
        + i("C", i("k"))
        + '<ParameterBinding Name="go">'
        + i("go")
        + '</ParameterBinding><ParameterBinding Name="fin">'
        + i("fin")
        + '</ParameterBinding><ParameterBinding Name="N">'
        + b("+", i("k"), c(1))
        + "</ParameterBinding></InstanceComponent></ComponentList></ForeachComponent>",
    )
    top = mod(
        ev("g", rng=b("..", c(0), c(1))) + ev("f", controllable=False),
        inst(
            "P",
            "lib/pair",
            go="<EventListExpression><EventList>"
            + i("g", c(0))
            + i("g", c(1))
            + "</EventList></EventListExpression>",
            fin=i("f"),
        ),
    )
    path = write(tmp_path, top=top, **{"lib/pair": pair, "lib/cell": CELL})
    comps = read_wmod(path)
    assert [a.name for _, a in comps] == ["P.C[0].Mach", "P.C[1].Mach"]
    c0, c1 = comps[0][1], comps[1][1]
    assert {e.name for e in c0.events} == {"g[0]", "g[1]", "f", "P.C[0].tick"}
    # the counter of C[k] goes to k + 1 on either g event
    assert (c0.num_states, c1.num_states) == (2, 3)
    assert ("s{P.C[0].x=0}", "g[1]", "s{P.C[0].x=1}") in c0.transitions


def test_an_unbound_optional_parameter_is_the_instances_own(tmp_path: Path) -> None:
    sub = mod(
        param("e", scope="OPTIONAL_PARAMETER"),
        comp("PLANT", "G", node("s", initial=True), edge("s", "s", i("e"))),
    )
    top = mod(ev("a"), inst("I", "sub") + inst("J", "sub", e=i("a")))
    comps = read_wmod(write(tmp_path, top=top, sub=sub))
    assert [sorted(e.name for e in a.events) for _, a in comps] == [["I.e"], ["a"]]
    # read by itself, a module's parameters are its own names
    ((_, g),) = read_wmod(tmp_path / "sub.wmod")
    assert [e.name for e in g.events] == ["e"]


def test_mixed_kinds_inside_an_instance_keep_their_kinds(tmp_path: Path) -> None:
    from test_wmod_mixed import ZONE

    zone = ZONE
    for name in ("fill", "take", "done"):
        zone = zone.replace(f'Name="{name}">', f'Name="{name}" Scope="REQUIRED_PARAMETER">')
    top = mod(
        ev("fill") + ev("take") + ev("done", controllable=False),
        inst("Z", "zone", fill=i("fill"), take=i("take"), done=i("done")),
    )
    comps = read_wmod(write(tmp_path, top=top, zone=zone))
    assert [(k, a.name) for k, a in comps] == [("PLANT", "Z.Robot"), ("SPEC", "Z.Zone")]
    # as the module read by itself, the variable named Z.q
    alone = {
        str(s).replace("q=", "Z.q=") for s in read_wmod(write(tmp_path, zone=zone))[1][1].states
    }
    assert {str(s) for s in comps[1][1].states} == alone and len(alone) == 6


def _error(tmp_path: Path, **files: str) -> FormatError:
    with pytest.raises(FormatError) as err:
        read_wmod(write(tmp_path, **files))
    assert "\n" not in str(err.value) and err.value.line is not None
    return err.value


SIMPLE = mod(param("e"), comp("PLANT", "G", node("s", initial=True), edge("s", "s", i("e"))))


@pytest.mark.parametrize(
    ("top", "sub", "message", "in_sub"),
    [
        (mod(ev("a"), inst("I", "nosuch", e=i("a"))), SIMPLE, "cannot read module 'nosuch'", False),
        (
            mod(ev("a"), inst("I", "sub")),
            SIMPLE,
            "required event parameter 'e' is not bound",
            False,
        ),
        (
            mod(ev("a"), inst("I", "sub", e=i("a"), z=i("a"))),
            SIMPLE,
            "module 'sub' declares no parameter 'z'",
            False,
        ),
        (
            mod(ev("a"), inst("I", "sub", e=i("a"), t=i("a"))),
            SIMPLE.replace(param("e"), param("e") + ev("t")),
            "'t' of module 'sub' is not a parameter (its Scope is LOCAL",
            False,
        ),
        (
            mod(
                ev("a"),
                inst("I", "sub", e=i("a")).replace(
                    "</Inst", '<ParameterBinding Name="e">' + i("a") + "</ParameterBinding></Inst"
                ),
            ),
            SIMPLE,
            "parameter 'e' is bound twice",
            False,
        ),
        (
            mod(ev("u", controllable=False), inst("I", "sub", e=i("u"))),
            SIMPLE,
            "parameter 'e' of module 'sub' is an event of kind CONTROLLABLE, but 'u' is an "
            "event of kind UNCONTROLLABLE",
            False,
        ),
        (
            mod(ev("a"), inst("I", "sub", e=i("b"))),
            SIMPLE,
            "parameter 'e' is bound to 'b', which is not a declared event",
            False,
        ),
        (
            mod(ev("a"), inst("I", "sub", e=i("a"))),
            mod(param("e"), comp("PLANT", "G", node("s", initial=True), "")).replace(
                "</ComponentList>", var("v", b("..", c(0), i("K")), c(1)) + "</ComponentList>"
            ),
            "unknown name 'K'",
            True,
        ),
        (
            mod(ev("a"), inst("I", "sub", e=i("a"))),
            SIMPLE.replace(param("e"), param("e") + "<Foo/>"),
            "<Foo> in <EventDeclList> is not supported",
            True,
        ),
        (
            mod(ev("a"), inst("I", "sub", e=i("a"))),
            mod(param("e"), "", const("N")),
            "required constant parameter 'N' is not bound",
            False,
        ),
        (
            mod(ev("a"), inst("I", "sub", e=i("a"))),
            SIMPLE.replace(edge("s", "s", i("e")), edge("s", "s", i("a"))),
            "unknown event 'I.a'",
            True,
        ),
        (
            mod(ev("a"), inst("I", "sub", e=i("a"))),
            SIMPLE.replace("</ComponentList>", inst("J", "sub", e=i("e")) + "</ComponentList>"),
            "module 'sub' instantiates itself (top -> sub -> sub)",
            True,
        ),
        (
            mod(ev("a"), inst("I", "top", e=i("a"))),
            SIMPLE,
            "module 'top' instantiates itself (top -> top)",
            False,
        ),
    ],
)
def test_bad_instances_are_refused_naming_file_and_line(
    tmp_path: Path, top: str, sub: str, message: str, in_sub: bool
) -> None:
    err = _error(tmp_path, top=top, sub=sub)
    assert message in err.message
    assert err.path == str(tmp_path / ("sub.wmod" if in_sub else "top.wmod"))


def test_mutual_and_deep_recursion_stop(tmp_path: Path) -> None:
    a = mod(ev("a"), inst("B", "b"))
    bmod = mod(ev("a"), inst("A", "a"))
    err = _error(tmp_path, a=a, b=bmod)
    assert "module 'a' instantiates itself (a -> b -> a)" in err.message
    # a chain of 40 distinct files, each instantiating the next
    chain = {f"m{k}": mod(ev("a"), inst("N", f"m{k + 1}")) for k in range(40)}
    chain["m40"] = mod(ev("a"), comp("PLANT", "G", node("s", initial=True), ""))
    err = _error(tmp_path, **chain)
    assert "instances nested more than 32 deep" in err.message


def test_a_module_without_a_path_cannot_resolve_instances() -> None:
    with pytest.raises(FormatError, match="given without a path"):
        parse_wmod(mod(ev("a"), inst("I", "sub")).encode())


def test_instances_multiplying_stop_at_the_limits_quickly(tmp_path: Path) -> None:
    # four levels of 50 instances each: 6.25 million leaves, refused before they are read
    files = {
        f"l{k}": mod(ev("a"), "".join(inst(f"I{n}", f"l{k + 1}") for n in range(50)))
        for k in range(4)
    }
    files["l4"] = mod(ev("a"), comp("PLANT", "G", node("s", initial=True), ""))
    write(tmp_path, **files)
    start = time.perf_counter()
    with pytest.raises(FormatError) as err:
        read_wmod(tmp_path / "l0.wmod", ReadLimits(states=20_000, transitions=20_000))
    message = "the foreach blocks and instances expand to more than 40,000 elements"
    assert message in err.value.message
    assert time.perf_counter() - start < 20
