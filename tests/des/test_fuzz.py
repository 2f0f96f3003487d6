"""Fuzzing every model reader and the command line (issue 14, item 6).

Each target is fed (1) arbitrary bytes and (2) near-valid files: a valid file of the
format with random edits drawn from the format's own vocabulary (tags, keywords,
numbers of every size, separators). The only acceptable outcomes are a result or
the package's own error (:class:`SwarmdesError`); anything else (a ``ValueError``,
``RecursionError``, ``KeyError`` traceback, or a run past the deadline) fails.

The default run tries a few hundred cases per target; ``pytest -m fuzz`` runs the
``fuzz``-marked copies with ``SWARMDES_FUZZ_EXAMPLES`` cases each (default 20,000).
"""

from __future__ import annotations

import contextlib
import io
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarmdes.des import Automaton, Event
from swarmdes.des.formats import fsm_text, gen_text, json_text, wmod_text
from swarmdes.des.formats.fsm import parse_fsm
from swarmdes.des.formats.gen import parse_gen
from swarmdes.des.formats.jsonfmt import parse_json
from swarmdes.des.formats.limits import ReadLimits
from swarmdes.des.formats.wmod import parse_wmod, parse_wmod_nd
from swarmdes.foundation import strictjson
from swarmdes.foundation.errors import SwarmdesError
from swarmdes.foundation.fileio import parse_toml
from swarmdes.mission.grid import parse_zone_list

DEFAULT_EXAMPLES = 150
FUZZ_EXAMPLES = int(os.environ.get("SWARMDES_FUZZ_EXAMPLES", "20000"))
# small limits keep each case fast; the limit error is one of the package's own
LIMITS = ReadLimits(states=5000, transitions=20000, events=500)


def _seed_automaton() -> Automaton:
    ev = (Event("a", True), Event("b", False), Event("u", False, False))
    trans = (("s0", "a", "s1"), ("s1", "b", "s0"), ("s1", "u", "s2"), ("s2", "a", "s2"))
    return Automaton("G", ("s0", "s1", "s2"), ev, trans, "s0", frozenset({"s0", "s2"}))


_SEED = _seed_automaton()
_GEN = gen_text(_SEED) + (
    "\n<!-- extra -->\n<Generator>\n<States><Consecutive> 1 3 </Consecutive> x +Q+ </States>"
    "<TransRel> 1 a 2 </TransRel><InitStates> 1 </InitStates></Generator>\n"
)

_VOCAB: dict[str, list[str]] = {
    "gen": [
        "<Generator>",
        "</Generator>",
        "<States>",
        "</States>",
        "<TransRel>",
        "</TransRel>",
        "<InitStates>",
        "</InitStates>",
        "<MarkedStates>",
        "</MarkedStates>",
        "<Alphabet>",
        "</Alphabet>",
        "<Consecutive>",
        "</Consecutive>",
        "<!--",
        "-->",
        "<?x?>",
        "<!DOCTYPE x>",
        "+C+",
        "+QYp+",
        "0x01",
        '"q"',
        "'",
        '"',
        "%",
        "#",
        "<",
        ">",
        "/>",
        "<S/>",
        "=",
        "<StateSet>",
        '<State id="1">',
        "</State>",
        '<Consecutive from="1" to="9"/>',
        "<cGenerator>",
        "<System>",
        '<Attr a="1" b="2">',
        "&amp;",
        "&#x41;",
        "inf",
        "true",
    ],
    "fsm": ["\n", "\t", " ", "0", "1", "c", "uc", "o", "uo", "0.5", "-1", "s0", "s9", "a"],
    "json": [
        "{",
        "}",
        "[",
        "]",
        ",",
        ":",
        '"states"',
        '"transitions"',
        '"marked"',
        '"initial"',
        '"events"',
        '"name"',
        '"format"',
        '"set"',
        "null",
        "true",
        "NaN",
        "Infinity",
        "-0",
        "1e999",
        '"\\ud800"',
        '"a"',
    ],
    "wmod": [
        "<Module>",
        "</Module>",
        '<EventDecl Kind="CONTROLLABLE" Name="x"/>',
        "<!DOCTYPE m [",
        '<!ENTITY e "&e;&e;">',
        "]>",
        "&e;",
        '<SimpleComponent Kind="SPEC" Name="H">',
        "</SimpleComponent>",
        '<SimpleNode Name="n" Initial="true"/>',
        '<Edge Source="s0"',
        'Target="zz"/>',
        '<VariableComponent Name="v">',
        '<ForeachComponent Name="i">',
        "<",
        ">",
        '"',
        "&",
        "<![CDATA[",
        "]]>",
    ],
}
_NUMBERS = ["0", "1", "18446744073709551616", "1" * 5000, "-1", "0x" + "f" * 40, "3000000"]

_SEEDS = {
    "gen": _GEN,
    "fsm": fsm_text(_SEED),
    "json": json_text(_SEED),
    "wmod": wmod_text([("PLANT", _SEED)], "M"),
}

_PARSERS: dict[str, Callable[[str], Any]] = {
    "gen": lambda t: parse_gen(t, "f.gen", limits=LIMITS),
    "fsm": lambda t: parse_fsm(t, "f.fsm", limits=LIMITS),
    "json": lambda t: parse_json(t, "f.json", limits=LIMITS),
    "wmod": lambda t: parse_wmod(t, "f.wmod"),
    "wmod-efa": lambda t: parse_wmod(t, "f.wmod", LIMITS),
    "wmod-nd": lambda t: parse_wmod_nd(t, "f.wmod", LIMITS),
    "zones": lambda t: parse_zone_list(t, "--estimate"),
    "strictjson": lambda t: strictjson.loads(t, "f.json"),
    "toml": lambda t: parse_toml(t, "f.toml"),
}
_SEEDS["zones"] = "1, 2,6"
_VOCAB["zones"] = [",", " ", ";", "+", "01", "٣", "_"]
_SEEDS["strictjson"] = '{"a": 1, "b": [1, 2, {"c": null}]}'
_VOCAB["strictjson"] = _VOCAB["json"]
# An extended-finite-automaton module: a bounded counter, a foreach over a constant
# range, guards and actions (docs/formats.md, Waters modules).
_SEEDS["wmod-efa"] = (
    '<?xml version="1.0" encoding="UTF-8"?>\n<Module Name="m" '
    'xmlns="http://waters.sourceforge.net/xsd/module" '
    'xmlns:B="http://waters.sourceforge.net/xsd/base">'
    '<ConstantAliasList><ConstantAlias Name="N"><ConstantAliasExpression>'
    '<IntConstant Value="2"/></ConstantAliasExpression></ConstantAlias></ConstantAliasList>'
    '<EventDeclList><EventDecl Kind="PROPOSITION" Name=":accepting"/>'
    '<EventDecl Kind="CONTROLLABLE" Name="put"/>'
    '<EventDecl Kind="UNCONTROLLABLE" Name="get"/></EventDeclList><ComponentList>'
    '<VariableComponent Name="x"><VariableRange><BinaryExpression Operator="..">'
    '<IntConstant Value="0"/><SimpleIdentifier Name="N"/></BinaryExpression></VariableRange>'
    '<VariableInitial><BinaryExpression Operator="=="><SimpleIdentifier Name="x"/>'
    '<IntConstant Value="0"/></BinaryExpression></VariableInitial></VariableComponent>'
    '<ForeachComponent Name="i"><BinaryExpression Operator="..">'
    '<IntConstant Value="0"/><IntConstant Value="1"/></BinaryExpression><ComponentList>'
    '<SimpleComponent Kind="PLANT"><IndexedIdentifier Name="B">'
    '<SimpleIdentifier Name="i"/></IndexedIdentifier><Graph><NodeList>'
    '<SimpleNode Name="S" Initial="true"><EventList><SimpleIdentifier Name=":accepting"/>'
    '</EventList></SimpleNode></NodeList><EdgeList><Edge Source="S" Target="S"><LabelBlock>'
    '<SimpleIdentifier Name="put"/></LabelBlock><GuardActionBlock><Guards>'
    '<BinaryExpression Operator="&lt;"><SimpleIdentifier Name="x"/>'
    '<SimpleIdentifier Name="N"/></BinaryExpression></Guards><Actions>'
    '<BinaryExpression Operator="+="><SimpleIdentifier Name="x"/><IntConstant Value="1"/>'
    "</BinaryExpression></Actions></GuardActionBlock></Edge></EdgeList></Graph>"
    "</SimpleComponent></ComponentList></ForeachComponent></ComponentList></Module>\n"
)
_VOCAB["wmod-efa"] = _VOCAB["wmod"] + [
    '<BinaryExpression Operator="+=">',
    '<BinaryExpression Operator="..">',
    "</BinaryExpression>",
    '<IntConstant Value="',
    '<SimpleIdentifier Name="x"/>',
    '<IndexedIdentifier Name="B">',
    "<Guards>",
    "</Guards>",
    "<Actions>",
    '<UnaryExpression Operator="!">',
    "<EnumSetExpression>",
]
# The same module read nondeterministically, with a second initial node and a second
# target of 'get' (issue 17: read_wmod_nd).
_SEEDS["wmod-nd"] = (
    _SEEDS["wmod-efa"]
    .replace("</NodeList>", '<SimpleNode Name="T" Initial="true"/></NodeList>')
    .replace(
        "</EdgeList>",
        '<Edge Source="S" Target="S"><LabelBlock><SimpleIdentifier Name="get"/></LabelBlock>'
        '</Edge><Edge Source="S" Target="T"><LabelBlock><SimpleIdentifier Name="get"/>'
        "</LabelBlock></Edge></EdgeList>",
    )
)
_VOCAB["wmod-nd"] = _VOCAB["wmod-efa"] + ['Initial="true"', '<Graph Deterministic="false">']
_SEEDS["toml"] = (
    '[campaign]\nname = "c"\nseed = 1\n[base]\nmax_time_s = 60.0\n'
    "[sweep]\nestimate = [[1, 2], [6, 7]]\ntrial = { a = 1 }\n"
)
_VOCAB["toml"] = ["[", "]", "[[", "]]", "=", '"', "'" * 3, ".", ",", "{", "}", "\n", "#"]
_VOCAB["toml"] += ["1e999", "nan", "inf", "0x", "1" * 5000, "true", "1979-05-27", "\\u"]


@st.composite
def near_valid(draw: st.DrawFn, kind: str) -> str:
    """The seed file of ``kind`` with a few edits: insert, delete, replace or repeat."""
    text = _SEEDS[kind]
    words = _VOCAB[kind] + _NUMBERS
    for _ in range(draw(st.integers(1, 6))):
        op = draw(st.sampled_from(["insert", "delete", "replace", "repeat"]))
        at = draw(st.integers(0, len(text)))
        if op == "insert":
            text = text[:at] + draw(st.sampled_from(words)) + text[at:]
        elif op == "delete":
            text = text[:at] + text[at + draw(st.integers(1, 40)) :]
        elif op == "replace":
            text = text[:at] + draw(st.text(max_size=8)) + text[at + draw(st.integers(0, 8)) :]
        else:
            piece = draw(st.sampled_from(words))
            text = text[:at] + piece * draw(st.integers(2, 2000)) + text[at:]
    return text


def _decoded(data: bytes) -> str:
    return data.decode("utf-8", errors="surrogateescape")


def _run(kind: str, text: str) -> None:
    try:
        _PARSERS[kind](text)
    except SwarmdesError:
        pass


_KINDS = sorted(_PARSERS)


def _cases(max_examples: int) -> Callable[[Callable[..., None]], Callable[..., None]]:
    return settings(
        max_examples=max_examples,
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
        database=None,
    )


@pytest.mark.parametrize("kind", _KINDS)
@_cases(DEFAULT_EXAMPLES)
@given(data=st.data())
def test_reader_survives_near_valid_text(kind: str, data: st.DataObject) -> None:
    _run(kind, data.draw(near_valid(kind)))


@pytest.mark.parametrize("kind", _KINDS)
@_cases(DEFAULT_EXAMPLES // 3)
@given(raw=st.binary(max_size=400))
def test_reader_survives_bytes(kind: str, raw: bytes) -> None:
    _run(kind, _decoded(raw))


@pytest.mark.fuzz
@pytest.mark.parametrize("kind", _KINDS)
@_cases(FUZZ_EXAMPLES)
@given(data=st.data())
def test_fuzz_reader_near_valid(kind: str, data: st.DataObject) -> None:
    _run(kind, data.draw(near_valid(kind)))


@pytest.mark.fuzz
@pytest.mark.parametrize("kind", _KINDS)
@_cases(FUZZ_EXAMPLES // 4)
@given(raw=st.binary(max_size=2000))
def test_fuzz_reader_bytes(kind: str, raw: bytes) -> None:
    _run(kind, _decoded(raw))


# --- the command line ------------------------------------------------------------


def _cli(tmp: Path, ext: str, data: bytes, command: str) -> None:
    from swarmdes.cli import main

    path = tmp / f"model{ext}"
    path.write_bytes(data)
    out, err = io.StringIO(), io.StringIO()
    if command == "info":
        argv = ["info", str(path)]
    else:
        argv = ["supcon", "--plant", str(path), "--spec", str(path), "-o", str(tmp / "s.gen")]
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as stop:  # argparse's own usage errors
            code = stop.code if isinstance(stop.code, int) else 2
    assert code in (0, 2), (code, err.getvalue()[-400:])
    lines = err.getvalue().splitlines()
    assert "Traceback" not in err.getvalue()
    if code == 2 and "usage:" not in err.getvalue():
        # warnings (one line each, e.g. a tolerated stray flag) may come before the error
        assert lines and lines[-1].startswith("swarmdes: error: "), lines[-3:]
        assert all(x.startswith("swarmdes: warning: ") for x in lines[:-1]), lines[:3]
    elif code == 0:
        assert all(x.startswith("swarmdes: warning: ") for x in lines), lines[:3]


_EXT = {"gen": ".gen", "fsm": ".fsm", "json": ".json", "wmod": ".wmod"}


@pytest.mark.parametrize("kind", sorted(_EXT))
@_cases(DEFAULT_EXAMPLES // 3)
@given(data=st.data())
def test_cli_survives_near_valid_files(
    kind: str, data: st.DataObject, tmp_path_factory: pytest.TempPathFactory
) -> None:
    text = data.draw(near_valid(kind))
    command = data.draw(st.sampled_from(["info", "supcon"]))
    _cli(
        tmp_path_factory.mktemp("cli"), _EXT[kind], text.encode("utf-8", "surrogateescape"), command
    )


@pytest.mark.fuzz
@pytest.mark.parametrize("kind", sorted(_EXT))
@_cases(FUZZ_EXAMPLES // 10)
@given(data=st.data())
def test_fuzz_cli(kind: str, data: st.DataObject, tmp_path_factory: pytest.TempPathFactory) -> None:
    text = data.draw(near_valid(kind))
    if data.draw(st.booleans()):
        text = _decoded(data.draw(st.binary(max_size=300)))
    command = data.draw(st.sampled_from(["info", "supcon"]))
    _cli(
        tmp_path_factory.mktemp("cli"), _EXT[kind], text.encode("utf-8", "surrogateescape"), command
    )
