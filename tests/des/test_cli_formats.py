"""The model-file commands of the CLI: info, compose, convert, draw."""

from __future__ import annotations

import itertools
import json
import subprocess
import sys
from pathlib import Path

import pytest

from swarmdes.cli import main
from swarmdes.des import Automaton, Event
from swarmdes.des.formats import read_components, read_model, write_model, write_wmod

#: Malformed: a transition listed twice (a nondeterministic file is not bad input:
#: tests/des/test_cli_nondeterministic.py).
BAD_GEN = (
    '<Generator name="B">\n<Alphabet> a </Alphabet>\n<States> p q </States>\n'
    "<TransRel>\np a q\np a q\n</TransRel>\n<InitStates> p </InitStates>\n</Generator>\n"
)


def machine(name: str, start: str = "start", done: str = "done") -> Automaton:
    return Automaton(
        name,
        ("idle", "busy"),
        (Event(start), Event(done, False)),
        (("idle", start, "busy"), ("busy", done, "idle")),
        "idle",
        frozenset({"idle"}),
    )


def run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_error(err: str, prefix: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"swarmdes: error: {prefix}"), err
    assert "Traceback" not in err


# --- info ---------------------------------------------------------------------------


def test_info_text_and_json(des_benchmarks: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = str(des_benchmarks / "agv" / "plant-AGV1.gen")
    code, out, _ = run(["info", path], capsys)
    assert code == 0
    assert out.splitlines() == [
        f"{path}: AGV1",
        "  states:          4 (1 marked, initial l0)",
        "  transitions:     4",
        "  events:          4",
        "  controllable:    2  e11 e13",
        "  uncontrollable:  2  e10 e12",
        "  unobservable:    0",
    ]
    code, out, _ = run(["info", "--json", path, path], capsys)
    rows = json.loads(out)
    assert code == 0 and len(rows) == 2
    assert rows[0] | {"file": None} == {
        "file": None,
        "kind": None,
        "name": "AGV1",
        "states": 4,
        "transitions": 4,
        "marked": 1,
        "initial": "l0",
        "initials": ["l0"],
        "events": 4,
        "controllable": ["e11", "e13"],
        "uncontrollable": ["e10", "e12"],
        "unobservable": [],
        "nondeterministic": None,
    }


def test_info_lists_wmod_components_and_unobservable_events(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    sensor = Automaton("sensor", ("s",), (Event("ping", False, False),), (("s", "ping", "s"),), "s")
    write_wmod(tmp_path / "m.wmod", [("PLANT", machine("M1")), ("SPEC", sensor)])
    code, out, _ = run(["info", str(tmp_path / "m.wmod")], capsys)
    assert code == 0
    assert f"{tmp_path / 'm.wmod'} [PLANT]: M1" in out
    assert f"{tmp_path / 'm.wmod'} [SPEC]: sensor" in out
    assert "  unobservable:    1  ping" in out


# --- compose --------------------------------------------------------------------------


def test_compose_agv_plants_matches_libfaudes_figure(
    des_benchmarks: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    expected = json.loads((des_benchmarks / "expected.json").read_text())["agv"]
    plants = sorted(str(p) for p in (des_benchmarks / "agv").glob("plant-*.gen"))
    out = tmp_path / "plant.gen"
    code, stdout, _ = run(["compose", *plants, "-o", str(out)], capsys)
    assert code == 0
    a = read_model(out)
    assert (a.num_states, a.num_transitions) == (
        expected["plant_states"],
        expected["plant_transitions"],
    )
    assert a.initial == "l0.l0.l0.l0.l0"
    assert f"{expected['plant_states']} states" in stdout
    faudes = pytest.importorskip("faudes")
    g = faudes.System(str(out))
    assert (g.Size(), g.TransRelSize()) == (expected["plant_states"], expected["plant_transitions"])


def test_compose_across_formats_and_wmod_components(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    write_model(machine("M1", "s1", "f1"), tmp_path / "m1.json")
    write_wmod(
        tmp_path / "m2.wmod",
        [("PLANT", machine("M2", "s2", "f2")), ("PLANT", machine("M3", "s3", "f3"))],
    )
    out = tmp_path / "all.fsm"
    code, _, _ = run(
        [
            "compose",
            str(tmp_path / "m1.json"),
            str(tmp_path / "m2.wmod"),
            "-o",
            str(out),
            "--name",
            "cell",
        ],
        capsys,
    )
    assert code == 0
    a = read_model(out)
    assert a.num_states == 8 and a.num_transitions == 8 * 3
    assert a.initial == "idle.idle.idle" and a.marked == {"idle.idle.idle"}
    code, _, _ = run(
        ["compose", str(tmp_path / "m1.json"), "-o", str(tmp_path / "c.gen"), "--name", "cell"],
        capsys,
    )
    assert read_model(tmp_path / "c.gen").name == "cell"


# --- convert --------------------------------------------------------------------------


def test_convert_chain_keeps_the_automaton(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    write_model(machine("M"), tmp_path / "m.gen")
    chain = ["m.gen", "m.json", "m.wmod", "m2.gen", "m.fsm", "m3.json"]
    for src, dst in itertools.pairwise(chain):
        code, _, _ = run(["convert", str(tmp_path / src), str(tmp_path / dst)], capsys)
        assert code == 0
    a, b = machine("M"), read_model(tmp_path / "m3.json")
    assert (set(b.states), set(b.transitions), b.initial, b.marked, b.events) == (
        set(a.states),
        set(a.transitions),
        a.initial,
        a.marked,
        a.events,
    )
    code, _, _ = run(["convert", str(tmp_path / "m.gen"), str(tmp_path / "m.dot")], capsys)
    assert code == 0 and "digraph" in (tmp_path / "m.dot").read_text()


def test_convert_multi_component_wmod(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    write_wmod(tmp_path / "m.wmod", [("PLANT", machine("A")), ("SPEC", machine("B"))])
    code, _, err = run(["convert", str(tmp_path / "m.wmod"), str(tmp_path / "x.gen")], capsys)
    assert code == 2
    assert_one_line_error(err, f"{tmp_path / 'm.wmod'} holds 2 components (A, B)")
    assert not (tmp_path / "x.gen").exists()
    code, _, _ = run(
        ["convert", str(tmp_path / "m.wmod"), str(tmp_path / "x.gen"), "--component", "B"], capsys
    )
    assert code == 0 and read_model(tmp_path / "x.gen").name == "B"
    code, _, _ = run(["convert", str(tmp_path / "m.wmod"), str(tmp_path / "y.wmod")], capsys)
    assert code == 0
    assert [(k, a.name) for k, a in read_components(tmp_path / "y.wmod")] == [
        ("PLANT", "A"),
        ("SPEC", "B"),
    ]
    code, _, err = run(
        ["convert", str(tmp_path / "m.wmod"), str(tmp_path / "z.json"), "--component", "C"], capsys
    )
    assert code == 2 and "no component 'C'" in err


# --- draw --------------------------------------------------------------------------------


def test_draw_svg_and_png(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    write_model(machine("M"), tmp_path / "m.json")
    code, out, _ = run(
        ["draw", str(tmp_path / "m.json"), "-o", str(tmp_path / "m.svg"), "--engine", "python"],
        capsys,
    )
    assert code == 0 and "drawn with swarmdes" in out
    svg = (tmp_path / "m.svg").read_text()
    assert 'data-name="idle"' in svg and 'data-events="done"' in svg
    pytest.importorskip("matplotlib")
    code, _, _ = run(
        ["draw", str(tmp_path / "m.json"), "-o", str(tmp_path / "m.png"), "--engine", "python"],
        capsys,
    )
    assert code == 0 and (tmp_path / "m.png").read_bytes()[:4] == b"\x89PNG"


def test_draw_without_graphviz_is_a_clean_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    write_model(machine("M"), tmp_path / "m.json")
    monkeypatch.setenv("PATH", str(tmp_path / "nothing"))
    code, _, err = run(
        ["draw", str(tmp_path / "m.json"), "-o", str(tmp_path / "m.svg"), "--engine", "dot"], capsys
    )
    assert code == 2
    assert_one_line_error(err, f"{tmp_path / 'm.svg'}: Graphviz 'dot' is not on PATH")
    assert not (tmp_path / "m.svg").exists()


def test_draw_png_without_matplotlib_names_the_extra(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    write_model(machine("M"), tmp_path / "m.json")
    for mod in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")]:
        monkeypatch.delitem(sys.modules, mod)
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    code, _, err = run(
        ["draw", str(tmp_path / "m.json"), "-o", str(tmp_path / "m.png"), "--engine", "python"],
        capsys,
    )
    assert code == 2
    assert_one_line_error(err, str(tmp_path / "m.png"))
    assert "swarmdes[report]" in err
    assert not (tmp_path / "m.png").exists()


# --- bad input: one line, exit 2, no output -----------------------------------------------


@pytest.mark.parametrize(
    "command",
    [
        ["info", "{bad}"],
        ["compose", "{good}", "{bad}", "-o", "{out}.gen"],
        ["convert", "{bad}", "{out}.json"],
        ["draw", "{bad}", "-o", "{out}.svg", "--engine", "python"],
    ],
)
def test_malformed_input_one_line_error_and_no_output(
    command: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.gen"
    bad.write_text(BAD_GEN)
    write_model(machine("M"), tmp_path / "good.gen")
    argv = [a.format(bad=bad, good=tmp_path / "good.gen", out=tmp_path / "out") for a in command]
    code, _out, err = run(argv, capsys)
    assert code == 2
    assert_one_line_error(err, f"{bad}:6: transition (p, a, q) is listed twice")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.gen", "good.gen"]


def test_bad_output_names_and_missing_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    write_model(machine("M"), tmp_path / "m.gen")
    code, _, err = run(["convert", str(tmp_path / "m.gen"), str(tmp_path / "m.xml")], capsys)
    assert code == 2
    assert_one_line_error(err, f"{tmp_path / 'm.xml'}: unknown model format '.xml'")
    code, _, err = run(["compose", str(tmp_path / "m.gen"), "-o", str(tmp_path / "p.png")], capsys)
    assert code == 2 and "use 'swarmdes draw'" in err
    code, _, err = run(["draw", str(tmp_path / "m.gen"), "-o", str(tmp_path / "m.pdf")], capsys)
    assert code == 2 and "use .svg or .png" in err
    code, _, err = run(["info", str(tmp_path / "none.gen")], capsys)
    assert code == 2
    assert_one_line_error(err, f"{tmp_path / 'none.gen'}: No such file or directory")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.gen"]


def test_subprocess_error_has_no_traceback(tmp_path: Path) -> None:
    bad = tmp_path / "bad.json"
    write_model(machine("M"), bad)
    bad.write_text(bad.read_text().replace('"name": "M"', '"name": 7'))
    proc = subprocess.run(
        [sys.executable, "-m", "swarmdes.cli", "convert", str(bad), str(tmp_path / "out.gen")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr == f'swarmdes: error: {bad}:3: name: "name" must be a string\n'
    assert not (tmp_path / "out.gen").exists()


def test_info_shows_structured_initial_state_as_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from swarmdes.des import product

    write_model(product(machine("A"), machine("B", "go", "stop")), tmp_path / "p.json")
    code, out, _ = run(["info", str(tmp_path / "p.json")], capsys)
    assert code == 0
    assert '  states:          4 (1 marked, initial ["idle", "idle"])' in out
