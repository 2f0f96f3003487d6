"""The command line on nondeterministic automata (issue 17, item 2): ``info``,
``convert`` (``--determinize``), ``compose`` and ``draw`` take them; every command
that needs determinism refuses them in one line naming the operation, the file, where
determinism fails and the command that determinizes. libFAUDES is the reference for
the languages of the subset construction and of the product."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from swarmdes.cli import main
from swarmdes.des import (
    Automaton,
    Event,
    FormatError,
    ModelError,
    NondeterministicAutomaton,
    determinize,
    nd_product,
    require_deterministic,
)
from swarmdes.des.formats import (
    read_components_any,
    read_gen_nd,
    read_model,
    read_nondeterministic,
    read_single_any,
    write_model,
)

#: Two initial states (s1, s2) and two targets of state s1 on 'a' (s2 and s3).
NFA_GEN = """<Generator name="N">
<Alphabet> a +C+ b +U+ c </Alphabet>
<States> s1 s2 s3 s4 </States>
<TransRel>
s1 a s2
s1 a s3
s2 b s4
s3 c s4
s4 a s1
</TransRel>
<InitStates> s1 s2 </InitStates>
<MarkedStates> s4 </MarkedStates>
</Generator>
"""
#: Where determinism fails, as every refusal names it.
WHY = "2 initial states (s1, s2); state s1 has 2 transitions on 'a' (to s2, s3)"


def machine(name: str = "M") -> Automaton:
    """A deterministic partner sharing 'a' with the NFA."""
    return Automaton(
        name,
        ("x", "y"),
        (Event("a"), Event("d", False)),
        (("x", "a", "y"), ("y", "d", "x")),
        "x",
        frozenset({"x"}),
    )


@pytest.fixture
def nfa(tmp_path: Path) -> Path:
    path = tmp_path / "nfa.gen"
    path.write_text(NFA_GEN, encoding="utf-8")
    return path


def run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def one_line_error(err: str, *fragments: str) -> None:
    assert err.count("\n") == 1 and err.startswith("swarmdes: error: "), err
    assert "Traceback" not in err
    for fragment in fragments:
        assert fragment in err, err


def same_model(a: NondeterministicAutomaton, b: NondeterministicAutomaton) -> None:
    assert set(a.states) == set(b.states)
    assert set(a.transitions) == set(b.transitions)
    assert (a.initials, a.marked) == (b.initials, b.marked)
    assert {(e.name, e.controllable, e.observable) for e in a.events} == {
        (e.name, e.controllable, e.observable) for e in b.events
    }


# --- the loader ------------------------------------------------------------------------


def test_loader_reads_deterministic_files_as_automata_and_the_others_not(
    nfa: Path, tmp_path: Path
) -> None:
    write_model(machine(), tmp_path / "m.gen")
    ((kind, det),) = read_components_any(tmp_path / "m.gen")
    assert kind is None and isinstance(det, Automaton)
    assert det.transitions == read_model(tmp_path / "m.gen").transitions
    (_, nd) = read_components_any(nfa)[0]
    assert isinstance(nd, NondeterministicAutomaton)
    same_model(nd, read_gen_nd(nfa))
    assert isinstance(read_single_any(nfa), NondeterministicAutomaton)
    # a nondeterministic file that happens to be deterministic is an Automaton
    one = tmp_path / "one.gen"
    one.write_text(NFA_GEN.replace("s1 a s3\n", "").replace("> s1 s2 </", "> s1 </"))
    assert isinstance(read_single_any(one), Automaton)


# --- info --------------------------------------------------------------------------------


def test_info_on_an_nfa_counts_initial_states_and_says_why(
    nfa: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, err = run(["info", str(nfa)], capsys)
    assert (code, err) == (0, "")
    assert out.splitlines() == [
        f"{nfa}: N",
        "  states:          4 (1 marked, 2 initial: s1, s2)",
        "  transitions:     5",
        "  events:          3",
        "  controllable:    1  a",
        "  uncontrollable:  2  b c",
        "  unobservable:    0",
        f"  nondeterministic: {WHY}",
    ]
    code, out, _ = run(["info", "--json", str(nfa)], capsys)
    (row,) = json.loads(out)
    assert code == 0
    assert row == {
        "file": str(nfa),
        "kind": None,
        "name": "N",
        "states": 4,
        "transitions": 5,
        "marked": 1,
        "initial": None,
        "initials": ["s1", "s2"],
        "events": 3,
        "controllable": ["a"],
        "uncontrollable": ["b", "c"],
        "unobservable": [],
        "nondeterministic": WHY,
    }


def test_info_on_a_cif_module_with_an_nfa_component(
    nfa: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "n.cif"
    write_model(read_gen_nd(nfa), path)
    code, out, _ = run(["info", "--json", str(path)], capsys)
    (row,) = json.loads(out)
    assert code == 0 and row["kind"] == "PLANT" and row["nondeterministic"] == WHY


# --- convert -----------------------------------------------------------------------------


@pytest.mark.parametrize("chain", [["n.json", "n2.gen"], ["n.cif", "n2.gen"], ["n.gen"]])
def test_convert_keeps_the_nfa(
    chain: list[str], nfa: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    src = nfa
    for name in chain:
        code, out, _ = run(["convert", str(src), str(tmp_path / name)], capsys)
        assert code == 0 and f"nondeterministic: {WHY}" in out
        src = tmp_path / name
    same_model(read_gen_nd(src), read_gen_nd(nfa))


def test_convert_to_fsm_keeps_two_targets_and_refuses_two_initial_states(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    one = tmp_path / "one.gen"
    one.write_text(NFA_GEN.replace("> s1 s2 </", "> s1 </"))
    code, _, _ = run(["convert", str(one), str(tmp_path / "one.fsm")], capsys)
    assert code == 0
    same_model(read_nondeterministic(tmp_path / "one.fsm"), read_gen_nd(one))
    two = tmp_path / "two.gen"
    two.write_text(NFA_GEN)
    code, _, err = run(["convert", str(two), str(tmp_path / "two.fsm")], capsys)
    assert code == 2
    one_line_error(err, f"{tmp_path / 'two.fsm'}: cannot write N: .fsm holds one initial state")
    assert not (tmp_path / "two.fsm").exists()


def test_fsm_refuses_an_nfa_without_initial_state(tmp_path: Path) -> None:
    """The .fsm format's first state is the initial one: writing an automaton with no
    initial state would read back with one (a nonempty language)."""
    none = NondeterministicAutomaton("Z", ("p", "q"), (Event("a"),), (("p", "a", "q"),), ())
    with pytest.raises(FormatError, match="without an initial state"):
        write_model(none, tmp_path / "z.fsm")
    assert not (tmp_path / "z.fsm").exists()


def test_convert_keeps_the_nfa_in_wmod_and_info_reads_it(
    nfa: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    wmod = tmp_path / "n.wmod"
    code, out, _ = run(["convert", str(nfa), str(wmod)], capsys)
    assert code == 0 and out == f"{wmod}: N (4 states, 5 transitions, nondeterministic: {WHY})\n"
    text = wmod.read_text(encoding="utf-8")
    assert text.count('Initial="true"') == 2 and '<Graph Deterministic="false">' in text
    code, out, _ = run(["info", "--json", str(wmod)], capsys)
    (row,) = json.loads(out)
    assert code == 0 and row["kind"] == "PLANT" and row["nondeterministic"] == WHY
    assert row["initials"] == ["s1", "s2"] and row["initial"] is None
    # and back: the same model as the .gen file read by its own nd reader
    code, _, _ = run(["convert", str(wmod), str(tmp_path / "n2.gen")], capsys)
    assert code == 0
    same_model(read_gen_nd(tmp_path / "n2.gen"), read_gen_nd(nfa))
    # --determinize still gives the subset construction in .wmod
    code, _, _ = run(["convert", "--determinize", str(nfa), str(tmp_path / "d.wmod")], capsys)
    text = (tmp_path / "d.wmod").read_text(encoding="utf-8")
    assert code == 0 and read_model(tmp_path / "d.wmod").num_states == 4
    assert "Deterministic" not in text


def test_convert_to_wmod_refuses_an_nfa_without_initial_state(
    nfa: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    none = tmp_path / "none.gen"
    none.write_text(NFA_GEN.replace("<InitStates> s1 s2 </InitStates>", ""), encoding="utf-8")
    code, _, err = run(["convert", str(none), str(tmp_path / "z.wmod")], capsys)
    assert code == 2
    one_line_error(
        err, f"{tmp_path / 'z.wmod'}: cannot write N: a .wmod component", "write .gen, .json"
    )
    assert not (tmp_path / "z.wmod").exists()


def test_supcon_on_an_nfa_module_names_the_wmod_hint(
    nfa: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    wmod = tmp_path / "n.wmod"
    write_model(read_gen_nd(nfa), wmod)
    code, _, err = run(["supcon", "--plant", str(wmod), "-o", str(tmp_path / "s.gen")], capsys)
    assert code == 2
    one_line_error(
        err,
        f"supcon: {wmod}: automaton N is nondeterministic ({WHY})",
        f"swarmdes convert --determinize {wmod} OUT.wmod",
    )


def _faudes_reference(path: Path) -> Any:
    faudes = pytest.importorskip("faudes")
    out = faudes.Generator()
    faudes.Deterministic(faudes.System(str(path)), out)
    return out


def test_convert_determinize_has_the_languages_of_libfaudes_deterministic(
    nfa: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    reference = _faudes_reference(nfa)
    import faudes
    from faudes_bridge import faudes_same_languages

    out = tmp_path / "det.gen"
    code, stdout, _ = run(["convert", "--determinize", str(nfa), str(out)], capsys)
    assert code == 0 and "nondeterministic" not in stdout
    det = read_model(out)  # the deterministic reader takes it
    assert det.name == "N" and det.initial == "{s1,s2}"
    assert faudes_same_languages(faudes.System(str(out)), reference)
    # not vacuous: the NFA's first initial state alone has other languages
    single = faudes.System(str(nfa))
    single.ClrInitState("s2")
    single_det = faudes.Generator()
    faudes.Deterministic(single, single_det)
    assert not faudes_same_languages(single_det, reference)
    # the library's hint names the flag that exists
    with pytest.raises(ModelError) as caught:
        require_deterministic(read_gen_nd(nfa), "supcon")
    assert "'swarmdes convert --determinize IN OUT'" in str(caught.value)


def test_convert_determinize_keeps_deterministic_components(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    write_model(machine(), tmp_path / "m.gen")
    code, _, _ = run(
        ["convert", "--determinize", str(tmp_path / "m.gen"), str(tmp_path / "m.json")], capsys
    )
    assert code == 0
    assert read_model(tmp_path / "m.json").transitions == machine().transitions


# --- compose -----------------------------------------------------------------------------


def test_compose_with_an_nfa_is_nd_product(
    nfa: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    write_model(machine(), tmp_path / "m.json")
    out = tmp_path / "p.gen"
    code, stdout, _ = run(["compose", str(nfa), str(tmp_path / "m.json"), "-o", str(out)], capsys)
    assert code == 0
    expected = nd_product(read_gen_nd(nfa), machine()).relabel()
    back = read_gen_nd(out)
    same_model(back, expected)
    assert back.name == "N||M" and back.initials == {"s1.x", "s2.x"}
    assert f"{out}: N||M: {expected.num_states} states" in stdout and "nondeterministic" in stdout
    # libFAUDES: the languages of Parallel(nfa, m), determinized
    faudes = pytest.importorskip("faudes")
    from faudes_bridge import faudes_same_languages, to_faudes

    par = faudes.System()
    faudes.Parallel(faudes.System(str(nfa)), to_faudes(machine()), par)
    reference = faudes.Generator()
    faudes.Deterministic(par, reference)
    assert faudes_same_languages(to_faudes(determinize(back).relabel()), reference)


def test_compose_of_two_nfas_kept_in_wmod_and_refused_in_fsm(
    nfa: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    other = tmp_path / "other.json"
    write_model(read_gen_nd(nfa), other)
    out = tmp_path / "pp.json"
    code, _, _ = run(["compose", str(nfa), str(other), "-o", str(out), "--name", "NN"], capsys)
    assert code == 0
    nd = read_gen_nd(nfa)
    expected = nd_product(nd, nd).relabel()
    back = read_nondeterministic(out)
    assert back.name == "NN"
    same_model(back, expected)
    assert len(back.initials) == 4
    code, _, _ = run(["compose", str(nfa), str(other), "-o", str(tmp_path / "pp.wmod")], capsys)
    assert code == 0
    same_model(read_nondeterministic(tmp_path / "pp.wmod"), expected)
    # .fsm holds one initial state, the product has four
    code, _, err = run(["compose", str(nfa), str(other), "-o", str(tmp_path / "pp.fsm")], capsys)
    assert code == 2
    one_line_error(err, f"{tmp_path / 'pp.fsm'}: cannot write N||N: .fsm holds one initial")
    assert not (tmp_path / "pp.fsm").exists()


# --- draw --------------------------------------------------------------------------------


def test_draw_an_nfa_with_an_arrow_per_initial_state(
    nfa: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, _ = run(
        ["draw", str(nfa), "-o", str(tmp_path / "n.svg"), "--engine", "python"], capsys
    )
    assert code == 0 and "drawn with swarmdes" in out
    svg = (tmp_path / "n.svg").read_text()
    assert svg.count('<g class="initial">') == 2
    assert svg.count('class="state initial"') == 2  # states s1 and s2, unmarked
    assert svg.count('data-events="a"') == 3  # s1 -a-> s2, s1 -a-> s3, s4 -a-> s1
    code, _, _ = run(["convert", str(nfa), str(tmp_path / "n.dot")], capsys)
    dot = (tmp_path / "n.dot").read_text()
    assert code == 0
    assert '"__initial__" -> "s1";' in dot and '"__initial__1" -> "s2";' in dot
    assert '"s1" -> "s2" [label="a"];' in dot and '"s1" -> "s3" [label="a"];' in dot


def test_a_deterministic_drawing_keeps_one_initial_arrow(tmp_path: Path) -> None:
    from swarmdes.des.formats.draw import layout

    lay = layout(machine())
    assert len(lay.initial_arrows) == 1 and lay.initial_arrow == lay.initial_arrows[0]
    assert [n.name for n in lay.nodes if n.initial] == ["x"]


# --- what needs determinism --------------------------------------------------------------


@pytest.mark.parametrize(
    ("operation", "argv"),
    [
        ("supcon", ["supcon", "--plant", "{nfa}", "-o", "{out}/s.gen"]),
        ("supcon", ["supcon", "--plant", "{m}", "--spec", "{nfa}", "-o", "{out}/s.gen"]),
        ("supcon", ["supcon", "--plant", "{nfa}", "--normal", "-o", "{out}/s.gen"]),
        ("codegen", ["codegen", "{nfa}", "-o", "{out}/c"]),
        ("codegen", ["codegen", "{m}", "--plant", "{nfa}", "-o", "{out}/c"]),
        ("stack", ["stack", "--nominal", "{nfa}"]),
        ("stack", ["stack", "--regroup", "{nfa}"]),
    ],
)
def test_commands_that_need_determinism_refuse_an_nfa(
    operation: str, argv: list[str], nfa: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    out.mkdir()
    write_model(machine(), tmp_path / "m.gen")
    args = [a.format(nfa=nfa, m=tmp_path / "m.gen", out=out) for a in argv]
    code, stdout, err = run(args, capsys)
    assert (code, stdout) == (2, "")
    one_line_error(
        err,
        f"swarmdes: error: {operation}: {nfa}: automaton N is nondeterministic ({WHY}) "
        f"and {operation} needs a deterministic one; determinize it first: "
        f"swarmdes convert --determinize {nfa} OUT.gen",
    )
    assert list(out.iterdir()) == []


def test_the_hint_works_and_supcon_then_runs(
    nfa: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    det = tmp_path / "OUT.gen"
    assert run(["convert", "--determinize", str(nfa), str(det)], capsys)[0] == 0
    code, _, err = run(["supcon", "--plant", str(det), "-o", str(tmp_path / "s.gen")], capsys)
    assert (code, err) == (0, "")
    assert read_model(tmp_path / "s.gen").num_states > 0


def test_refusal_from_a_subprocess_has_no_traceback(nfa: Path, tmp_path: Path) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "swarmdes.cli", "supcon", "--plant", str(nfa), "-o", "s.gen"],
        capture_output=True,
        text=True,
        check=False,
        cwd=tmp_path,
    )
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert f"supcon: {nfa}: automaton N is nondeterministic" in proc.stderr
