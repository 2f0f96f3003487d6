"""Waters modules with extended finite automata, foreach blocks, constants and aliases,
unfolded into plain automata (src/swarmdes/des/formats/wmod_efa.py). Every module
here is written for the test; the expected states, transitions and marking are
derived by hand in the comments. libFAUDES checks the shared-variable composition."""

from __future__ import annotations

from pathlib import Path

import pytest

from swarmdes.des import Automaton, FormatError
from swarmdes.des.formats import parse_wmod, read_components
from swarmdes.des.formats.limits import ReadLimits

NS = (
    'xmlns="http://waters.sourceforge.net/xsd/module" '
    'xmlns:B="http://waters.sourceforge.net/xsd/base"'
)


def c(v: int) -> str:
    return f'<IntConstant Value="{v}"/>'


def i(name: str, *index: str) -> str:
    if not index:
        return f'<SimpleIdentifier Name="{name}"/>'
    return f'<IndexedIdentifier Name="{name}">{"".join(index)}</IndexedIdentifier>'


def b(op: str, left: str, right: str) -> str:
    op = op.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    return f'<BinaryExpression Operator="{op}">{left}{right}</BinaryExpression>'


def u(op: str, arg: str) -> str:
    return f'<UnaryExpression Operator="{op}">{arg}</UnaryExpression>'


def var(name: str, rng: str, init: str, marking: str = "") -> str:
    mark = (
        f'<VariableMarking><SimpleIdentifier Name=":accepting"/>{marking}</VariableMarking>'
        if marking
        else ""
    )
    return (
        f'<VariableComponent Name="{name}"><VariableRange>{rng}</VariableRange>'
        f"<VariableInitial>{init}</VariableInitial>{mark}</VariableComponent>"
    )


def node(name: str, initial: bool = False, marked: bool = False) -> str:
    init = ' Initial="true"' if initial else ""
    mark = '<EventList><SimpleIdentifier Name=":accepting"/></EventList>' if marked else ""
    return f'<SimpleNode Name="{name}"{init}>{mark}</SimpleNode>'


def edge(src: str, dst: str, labels: str, guards: str = "", actions: str = "") -> str:
    block = ""
    if guards or actions:
        block = (
            "<GuardActionBlock>"
            + (f"<Guards>{guards}</Guards>" if guards else "")
            + (f"<Actions>{actions}</Actions>" if actions else "")
            + "</GuardActionBlock>"
        )
    return f'<Edge Source="{src}" Target="{dst}"><LabelBlock>{labels}</LabelBlock>{block}</Edge>'


def comp(kind: str, name: str, nodes: str, edges: str, ident: str = "") -> str:
    head = f'<SimpleComponent Kind="{kind}"' + (f' Name="{name}">' if not ident else f">{ident}")
    graph = f"<Graph><NodeList>{nodes}</NodeList><EdgeList>{edges}</EdgeList></Graph>"
    return f"{head}{graph}</SimpleComponent>"


def module(events: str, components: str, before: str = "") -> str:
    return (
        f'<?xml version="1.0" encoding="UTF-8"?>\n<Module Name="m" {NS}>\n{before}'
        '<EventDeclList><EventDecl Kind="PROPOSITION" Name=":accepting"/>'
        f"{events}</EventDeclList>\n"
        f"<ComponentList>\n{components}\n</ComponentList>\n</Module>\n"
    )


def ev(name: str, controllable: bool = True, rng: str = "") -> str:
    kind = "CONTROLLABLE" if controllable else "UNCONTROLLABLE"
    body = f"<RangeList>{rng}</RangeList>" if rng else ""
    return f'<EventDecl Kind="{kind}" Name="{name}">{body}</EventDecl>'


def read(text: str, limits: ReadLimits | None = None) -> list[tuple[str, Automaton]]:
    return parse_wmod(text.encode(), "t.wmod", limits)[1]


def facts(a: Automaton) -> tuple[set[str], set[tuple[str, str, str]], str, set[str]]:
    return (
        {str(s) for s in a.states},
        {(str(s), e, str(t)) for s, e, t in a.transitions},
        str(a.initial),
        {str(s) for s in a.marked},
    )


PUT, GET = ev("put"), ev("get", controllable=False)
BUFFER = module(
    PUT + GET,
    var("x", b("..", c(0), c(2)), b("==", i("x"), c(0)), b("==", i("x"), c(0)))
    + comp(
        "PLANT",
        "Buf",
        node("S", initial=True, marked=True),
        edge("S", "S", i("put"), b("<", i("x"), c(2)), b("+=", i("x"), c(1)))
        + edge("S", "S", i("get"), b(">", i("x"), c(0)), b("-=", i("x"), c(1))),
    ),
)


def test_counter_unfolds_over_its_range_with_variable_marking() -> None:
    # x in 0..2 from 0: put while x < 2 (x += 1), get while x > 0 (x -= 1);
    # marked where S is marked and x == 0.
    ((kind, a),) = read(BUFFER)
    assert kind == "PLANT" and a.name == "Buf"
    assert facts(a) == (
        {"S{x=0}", "S{x=1}", "S{x=2}"},
        {
            ("S{x=0}", "put", "S{x=1}"),
            ("S{x=1}", "put", "S{x=2}"),
            ("S{x=1}", "get", "S{x=0}"),
            ("S{x=2}", "get", "S{x=1}"),
        },
        "S{x=0}",
        {"S{x=0}"},
    )
    assert {e.name: e.controllable for e in a.events} == {"put": True, "get": False}


def test_an_update_that_leaves_the_range_disables_the_transition() -> None:
    # No guards at all: put at x == 2 would give 3 and get at x == 0 would give -1,
    # both outside 0..2, so those transitions do not exist (Supremica issue 151).
    text = BUFFER.replace("<Guards>" + b("<", i("x"), c(2)) + "</Guards>", "").replace(
        "<Guards>" + b(">", i("x"), c(0)) + "</Guards>", ""
    )
    assert "<Guards>" not in text
    ((_, a),) = read(text)
    assert facts(a) == facts(read(BUFFER)[0][1])


def test_booleans_conjunction_negation_and_plain_assignment() -> None:
    # A -inc-> A: x = x + 1 (x in 0..1: only from x = 0); A -go-> B when x == 1 & !b,
    # b = 1; B -back-> A: x = x - 1. Reachable, by hand:
    # A{0,0} -inc-> A{1,0} -go-> B{1,1} -back-> A{0,1} -inc-> A{1,1} (go blocked by b).
    text = module(
        ev("inc") + ev("go") + ev("back"),
        var("x", b("..", c(0), c(1)), b("==", i("x"), c(0)))
        + var("b", b("..", c(0), c(1)), b("==", i("b"), c(0)))
        + comp(
            "SPEC",
            "G",
            node("A", initial=True) + node("B"),
            edge("A", "A", i("inc"), actions=b("=", i("x"), b("+", i("x"), c(1))))
            + edge(
                "A",
                "B",
                i("go"),
                b("&", b("==", i("x"), c(1)), u("!", i("b"))),
                b("=", i("b"), c(1)),
            )
            + edge("B", "A", i("back"), actions=b("=", i("x"), b("-", i("x"), c(1)))),
        ),
    )
    ((kind, a),) = read(text)
    assert kind == "SPEC"
    assert facts(a) == (
        {"A{x=0,b=0}", "A{x=1,b=0}", "B{x=1,b=1}", "A{x=0,b=1}", "A{x=1,b=1}"},
        {
            ("A{x=0,b=0}", "inc", "A{x=1,b=0}"),
            ("A{x=1,b=0}", "go", "B{x=1,b=1}"),
            ("B{x=1,b=1}", "back", "A{x=0,b=1}"),
            ("A{x=0,b=1}", "inc", "A{x=1,b=1}"),
        },
        "A{x=0,b=0}",
        # no :accepting anywhere in G's alphabet: every state is marked (Waters)
        {"A{x=0,b=0}", "A{x=1,b=0}", "B{x=1,b=1}", "A{x=0,b=1}", "A{x=1,b=1}"},
    )


def test_enumerated_variable() -> None:
    colours = "<EnumSetExpression>" + i("red") + i("green") + "</EnumSetExpression>"
    text = module(
        ev("flip"),
        var("c", colours, b("==", i("c"), i("red")))
        + comp(
            "PLANT",
            "L",
            node("q", initial=True, marked=True),
            edge("q", "q", i("flip"), b("==", i("c"), i("red")), b("=", i("c"), i("green")))
            + edge("q", "q", i("flip"), b("==", i("c"), i("green")), b("=", i("c"), i("red"))),
        ),
    )
    ((_, a),) = read(text)
    assert facts(a) == (
        {"q{c=red}", "q{c=green}"},
        {("q{c=red}", "flip", "q{c=green}"), ("q{c=green}", "flip", "q{c=red}")},
        "q{c=red}",
        {"q{c=red}", "q{c=green}"},
    )


N_MINUS_1 = b("..", c(0), b("-", i("N"), c(1)))
FOREACH = module(
    ev("start", rng=N_MINUS_1) + ev("finish", controllable=False, rng=N_MINUS_1),
    '<ForeachComponent Name="k">'
    + N_MINUS_1
    + "<ComponentList>"
    + comp(
        "PLANT",
        "",
        node("idle", initial=True, marked=True) + node("busy"),
        edge("idle", "busy", i("start", i("k"))) + edge("busy", "idle", i("finish", i("k"))),
        ident=i("machine", i("k")),
    )
    + "</ComponentList></ForeachComponent>"
    + comp(
        "SPEC",
        "mutex",
        node("free", initial=True, marked=True) + node("used"),
        edge("free", "used", i("starts"))
        + edge(
            "used",
            "free",
            '<ForeachEvent Name="j">'
            + N_MINUS_1
            + "<EventList>"
            + i("finish", i("j"))
            + "</EventList></ForeachEvent>",
        ),
    ),
    before='<ConstantAliasList><ConstantAlias Name="N"><ConstantAliasExpression>'
    + c(2)
    + "</ConstantAliasExpression></ConstantAlias></ConstantAliasList>\n"
    + '<EventAliasList><EventAlias Name="starts"><EventListExpression><EventList>'
    + '<ForeachEvent Name="j">'
    + N_MINUS_1
    + "<EventList>"
    + i("start", i("j"))
    + "</EventList></ForeachEvent></EventList></EventListExpression></EventAlias>"
    + "</EventAliasList>\n",
)


def test_foreach_constants_indexed_names_and_event_aliases() -> None:
    # N = 2: machine[0], machine[1] over start[k]/finish[k]; the alias 'starts' is
    # start[0], start[1]; the spec's ForeachEvent gives finish[0], finish[1].
    comps = read(FOREACH)
    assert [(k, a.name) for k, a in comps] == [
        ("PLANT", "machine[0]"),
        ("PLANT", "machine[1]"),
        ("SPEC", "mutex"),
    ]
    for n in (0, 1):
        a = comps[n][1]
        assert facts(a) == (
            {"idle", "busy"},
            {("idle", f"start[{n}]", "busy"), ("busy", f"finish[{n}]", "idle")},
            "idle",
            {"idle"},
        )
        assert {e.name: e.controllable for e in a.events} == {
            f"start[{n}]": True,
            f"finish[{n}]": False,
        }
    assert facts(comps[2][1])[1] == {
        ("free", "start[0]", "used"),
        ("free", "start[1]", "used"),
        ("used", "finish[0]", "free"),
        ("used", "finish[1]", "free"),
    }


SHARED = module(
    ev("acquire") + ev("release"),
    var("n", b("..", c(0), c(1)), b("==", i("n"), c(0)), b("==", i("n"), c(0)))
    + comp(
        "PLANT",
        "P1",
        node("a", initial=True, marked=True),
        edge("a", "a", i("acquire"), b("==", i("n"), c(0)), b("=", i("n"), c(1))),
    )
    + comp(
        "PLANT",
        "P2",
        node("p", initial=True, marked=True) + node("r"),
        edge("p", "r", i("release"), b("==", i("n"), c(1)), b("=", i("n"), c(0)))
        + edge("r", "p", i("acquire")),
    ),
)


def test_components_sharing_a_variable_are_unfolded_together() -> None:
    # P1 acquires when n == 0 (n = 1); P2 releases from p when n == 1 (n = 0) and
    # goes back to p on acquire (shared event: both must take it). From a.p{n=0}:
    # acquire needs P2's acquire edge, which leaves r, not p; release needs n == 1.
    # So one state and no transitions.
    ((kind, a),) = read(SHARED)
    assert kind == "PLANT" and a.name == "P1||P2"
    assert facts(a) == ({"a.p{n=0}"}, set(), "a.p{n=0}", {"a.p{n=0}"})
    # Starting P2 in r instead: a.r{n=0} -acquire-> a.p{n=1} -release-> a.r{n=0}.
    text = SHARED.replace('Name="p" Initial="true"', 'Name="p"').replace(
        '<SimpleNode Name="r">', '<SimpleNode Name="r" Initial="true">'
    )
    ((_, a),) = read(text)
    assert facts(a) == (
        {"a.r{n=0}", "a.p{n=1}"},
        {("a.r{n=0}", "acquire", "a.p{n=1}"), ("a.p{n=1}", "release", "a.r{n=0}")},
        "a.r{n=0}",
        set(),  # r is unmarked; at a.p the variable n == 1 fails its marking n == 0
    )


def test_shared_variable_unfolding_equals_libfaudes_product_with_the_variable() -> None:
    """The joint unfolding has the languages of libFAUDES's product of the components
    as plain automata with the variable as a third automaton (states = values)."""
    faudes = pytest.importorskip("faudes")
    from swarmdes.bench.faudes_bridge import faudes_parallel, to_faudes
    from swarmdes.des import Event

    text = SHARED.replace('Name="p" Initial="true"', 'Name="p"').replace(
        '<SimpleNode Name="r">', '<SimpleNode Name="r" Initial="true">'
    )
    ((_, ours),) = read(text)
    acq, rel = Event("acquire", True), Event("release", True)
    p1 = Automaton("P1", ("a",), (acq,), (("a", "acquire", "a"),), "a", frozenset({"a"}))
    p2 = Automaton(
        "P2",
        ("p", "r"),
        (acq, rel),
        (("p", "release", "r"), ("r", "acquire", "p")),
        "r",
        frozenset({"p"}),
    )
    n = Automaton(
        "n",
        ("0", "1"),
        (acq, rel),
        (("0", "acquire", "1"), ("1", "release", "0")),
        "0",
        frozenset({"0"}),
    )
    ref = faudes_parallel([to_faudes(p1), to_faudes(p2), to_faudes(n)])
    g = to_faudes(ours)
    assert faudes.LanguageEquality(g, ref)
    for h in (g, ref):
        for s in h.States():
            h.SetMarkedState(s)
    assert faudes.LanguageEquality(g, ref)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            # a SPEC's memory n read by a PLANT on an uncontrollable event (test_wmod_mixed)
            SHARED.replace('Kind="PLANT" Name="P2"', 'Kind="SPEC" Name="P2"').replace(
                'EventDecl Kind="CONTROLLABLE" Name="acquire"',
                'EventDecl Kind="UNCONTROLLABLE" Name="acquire"',
            ),
            "on the uncontrollable event 'acquire' assigns variable 'n', which SPEC 'P2' updates",
        ),
        (
            BUFFER.replace(
                b("==", i("x"), c(0)) + "</VariableInitial>",
                b(">=", i("x"), c(0)) + "</VariableInitial>",
            ),
            "variable 'x' has 3 initial values (0, 1, 2)",
        ),
        (
            BUFFER.replace(b("<", i("x"), c(2)), b("<", i("y"), c(2))),
            "unknown name 'y'",
        ),
        (
            BUFFER.replace(b("<", i("x"), c(2)), u("'", i("x"))),
            "primed variables",
        ),
        (
            BUFFER.replace("<ComponentList>\n", '<ComponentList>\n<InstanceComponent Name="I"/>'),
            "instance 'I': <InstanceComponent> without a ModuleName",
        ),
        (
            # two put edges enabled at x = 0 leading to different valuations
            BUFFER.replace(
                "</EdgeList>",
                edge("S", "S", i("put"), b("==", i("x"), c(0)), b("=", i("x"), c(2)))
                + "</EdgeList>",
            ),
            "nondeterministic: state 'S{x=0}' has several transitions on 'put'",
        ),
        (
            BUFFER.replace(
                b("+=", i("x"), c(1)), b("+=", i("x"), b("/", c(1), b("-", i("x"), i("x"))))
            ),
            "division by zero",
        ),
    ],
)
def test_unsupported_or_ill_formed_efa_names_file_line_and_construct(
    text: str, message: str
) -> None:
    with pytest.raises(FormatError) as err:
        read(text)
    assert message in err.value.message
    assert err.value.path == "t.wmod" and err.value.line is not None


def test_the_unfolding_stops_at_the_state_limit() -> None:
    text = BUFFER.replace(b("..", c(0), c(2)), b("..", c(0), c(500))).replace(
        b("<", i("x"), c(2)), b("<", i("x"), c(500))
    )
    assert read(text)[0][1].num_states == 501
    with pytest.raises(FormatError) as err:
        read(text, ReadLimits(states=100))
    assert "limit 'states'" in err.value.message and "SWARMDES_MAX_STATES" in err.value.message


def test_read_components_gives_the_unfolded_automata(tmp_path: Path) -> None:
    path = tmp_path / "m.wmod"
    path.write_text(FOREACH)
    assert [(k, a.name) for k, a in read_components(path)] == [
        ("PLANT", "machine[0]"),
        ("PLANT", "machine[1]"),
        ("SPEC", "mutex"),
    ]


def test_indexed_variables_inside_foreach() -> None:
    # foreach k in 0..1: variable cnt[k] in 0..1 from 0 and component C[k] whose
    # tick[k] sets cnt[k] = 1 once (then the guard cnt[k] == 0 fails): 2 states each.
    body = var("", b("..", c(0), c(1)), b("==", i("cnt", i("k")), c(0))).replace(
        '<VariableComponent Name="">', "<VariableComponent>" + i("cnt", i("k"))
    ) + comp(
        "PLANT",
        "",
        node("q", initial=True),
        edge(
            "q",
            "q",
            i("tick", i("k")),
            b("==", i("cnt", i("k")), c(0)),
            b("=", i("cnt", i("k")), c(1)),
        ),
        ident=i("C", i("k")),
    )
    text = module(
        ev("tick", rng=b("..", c(0), c(1))),
        '<ForeachComponent Name="k">'
        + b("..", c(0), c(1))
        + f"<ComponentList>{body}</ComponentList></ForeachComponent>",
    )
    comps = read(text)
    assert [a.name for _, a in comps] == ["C[0]", "C[1]"]
    for n, (_, a) in enumerate(comps):
        assert facts(a) == (
            {f"q{{cnt[{n}]=0}}", f"q{{cnt[{n}]=1}}"},
            {(f"q{{cnt[{n}]=0}}", f"tick[{n}]", f"q{{cnt[{n}]=1}}")},
            f"q{{cnt[{n}]=0}}",
            {f"q{{cnt[{n}]=0}}", f"q{{cnt[{n}]=1}}"},
        )


# --- hostile input: each of these once ended in a traceback, ran away or read wrongly --


def const(name: str, expr: str) -> str:
    return (
        f'<ConstantAlias Name="{name}"><ConstantAliasExpression>{expr}'
        "</ConstantAliasExpression></ConstantAlias>"
    )


def constants(*aliases: str) -> str:
    return f"<ConstantAliasList>{''.join(aliases)}</ConstantAliasList>"


ONE = comp("PLANT", "P", node("s", initial=True), "")


def foreach(index: str, rng: str, body: str) -> str:
    return (
        f'<ForeachComponent Name="{index}">{rng}<ComponentList>{body}</ComponentList>'
        "</ForeachComponent>"
    )


def nested(depth: int) -> str:
    expr = i("x")
    for _ in range(depth):
        expr = u("-", expr)
    return expr


ENUM = (
    "<EnumSetExpression>"
    + i("x")  # an atom named like the variable itself: 'x == x' would mean two things
    + i("y")
    + "</EnumSetExpression>"
)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        # 3,000 nested operators: a RecursionError before the nesting limit
        (
            BUFFER.replace(b("<", i("x"), c(2)), b("<", nested(3000), c(2))),
            "elements nested more than 200 deep (<UnaryExpression>)",
        ),
        # a variable over 0..1000000000 filled the memory building its values first
        (
            BUFFER.replace(b("..", c(0), c(2)), b("..", c(0), c(10**9))),
            "asks for 1,000,000,001 states",
        ),
        (
            module(ev("e", rng=b("..", c(0), c(10**9))), ONE),
            "asks for 1,000,000,001 states",
        ),
        (
            module(PUT, foreach("k", b("..", c(0), c(10**9)), ONE)),
            "asks for 1,000,000,001 states",
        ),
        # two event index ranges of 0..999 each: the product is counted before it is built
        (
            module(
                ev("e", rng=b("..", c(0), c(999)) + b("..", c(0), c(999))),
                ONE,
            ),
            "asks for 1,000,000 events",
        ),
        # nested foreach blocks: 4 million components, built one by one, ran for minutes
        (
            module(
                PUT,
                foreach(
                    "j",
                    b("..", c(0), c(1999)),
                    foreach(
                        "k",
                        b("..", c(0), c(1999)),
                        comp("PLANT", "", node("s", True), "", ident=i("C", i("j"), i("k"))),
                    ),
                ),
            ),
            "the foreach blocks and instances expand to more than 6,000,000 elements",
        ),
        # even with an empty body, every iteration costs
        (
            module(
                PUT,
                ONE
                + foreach(
                    "j",
                    b("..", c(0), c(999_999)),
                    foreach("k", b("..", c(0), c(999_999)), ""),
                ),
            ),
            "the foreach blocks and instances expand to more than 6,000,000 elements",
        ),
        # constants squaring each other grew without end (digits doubling each time)
        (
            module(
                PUT,
                ONE,
                before=constants(
                    const("A0", c(10**17)),
                    *(const(f"A{k + 1}", b("*", i(f"A{k}"), i(f"A{k}"))) for k in range(40)),
                ),
            ),
            "integer overflow: '*' leaves the 64-bit range",
        ),
        # a marking predicate that divides by zero: an ExprError (no SwarmdesError) escaped
        (
            BUFFER.replace(
                b("==", i("x"), c(0)) + "</VariableMarking>",
                b("==", b("/", c(1), i("x")), c(0)) + "</VariableMarking>",
            ),
            "division by zero (1 / 0)",
        ),
        # aliases doubling each other: 2**40 labels
        (
            BUFFER.replace(
                "</EventDeclList>",
                "</EventDeclList><EventAliasList>"
                + "".join(
                    f'<EventAlias Name="A{k}"><EventListExpression><EventList>'
                    + (i("put") * 2 if k == 0 else i(f"A{k - 1}") * 2)
                    + "</EventList></EventListExpression></EventAlias>"
                    for k in range(40)
                )
                + "</EventAliasList>",
            ),
            "limit 'events'",
        ),
        # an alias named like a proposition
        (
            BUFFER.replace(
                "</EventDeclList>",
                '</EventDeclList><EventAliasList><EventAlias Name=":accepting">'
                "<EventListExpression><EventList>"
                + i("get")
                + "</EventList></EventListExpression></EventAlias></EventAliasList>",
            ),
            "event alias ':accepting' clashes with an earlier name",
        ),
        # an enumeration atom named like a variable or a constant read silently as that
        (
            BUFFER.replace(b("..", c(0), c(2)), ENUM),
            "enumeration atom 'x' is also the name of a constant, foreach index or variable",
        ),
        (
            BUFFER.replace(b("..", c(0), c(2)), ENUM.replace('"x"', '"N"')).replace(
                "<EventDeclList>", constants(const("N", c(5))) + "<EventDeclList>"
            ),
            "enumeration atom 'N' is also the name",
        ),
        # a guard whose value is an enumeration atom or a range counted as true
        (
            BUFFER.replace(b("<", i("x"), c(2)), b("..", c(0), c(1))),
            "a predicate has the value range(0, 2), not true or false",
        ),
        # assigning a range disabled the edge silently, as if out of range
        (
            BUFFER.replace(b("+=", i("x"), c(1)), b("=", i("x"), b("..", c(0), c(1)))),
            "'=' assigns the range 0..1",
        ),
        # a component named like the unfolding of two that share a variable
        (
            SHARED.replace(
                "</ComponentList>",
                comp("PLANT", "P1||P2", node("s", True), "") + "</ComponentList>",
            ),
            "component 'P1||P2' is defined twice after unfolding",
        ),
    ],
)
def test_hostile_modules_are_refused_quickly_naming_the_line(text: str, message: str) -> None:
    with pytest.raises(FormatError) as err:
        read(text)
    assert message in err.value.message
    assert err.value.path == "t.wmod" and err.value.line is not None


def test_many_variables_stop_at_the_state_budget_quickly() -> None:
    # 30 variables of 0..1000 (1001**30 valuations): the unfolding is reachable-only and
    # stops at the budget; 30 variables of 0..999999 are refused before any is built.
    acts = "".join(b("+=", i(f"v{k}"), c(1)) for k in range(30))
    body = comp(
        "PLANT",
        "P",
        node("s", True),
        edge("s", "s", i("put"), "", acts) + edge("s", "s", i("get"), "", b("-=", i("v0"), c(1))),
    )

    def variables(top: int) -> str:
        return "".join(
            var(f"v{k}", b("..", c(0), c(top)), b("==", i(f"v{k}"), c(0))) for k in range(30)
        )

    with pytest.raises(FormatError, match="limit 'states'"):
        read(module(PUT + GET, variables(1000) + body), ReadLimits(states=2000))
    with pytest.raises(FormatError, match="asks for 2,000,000 states"):
        read(module(PUT + GET, variables(999_999) + body))


def test_odd_but_valid_ranges_and_guards_read_as_written() -> None:
    # an empty foreach range expands to nothing; an always-false guard leaves the
    # initial state alone; a negative range is a range like any other
    assert read(module(PUT, ONE + foreach("k", b("..", c(3), c(1)), ONE.replace("P", "Q"))))
    ((_, a),) = read(BUFFER.replace(b("<", i("x"), c(2)), c(0)))
    assert {str(s) for s in a.states} == {"S{x=0}"}
    neg = BUFFER.replace(b("..", c(0), c(2)), b("..", u("-", c(2)), c(0)))
    ((_, a),) = read(neg)
    assert a.num_states == 1  # from x = 0, put (x < 2) leaves the range -2..0
