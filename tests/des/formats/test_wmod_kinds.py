"""``swarmdes supcon`` and ``swarmdes compose`` take a Waters module's own component
kinds: PLANT components are the plant, SPEC and SUPERVISOR components the
specification, PROPERTY components are left out with a note on stderr."""

from __future__ import annotations

from pathlib import Path

import pytest
from test_wmod_efa import b, c, comp, edge, ev, i, module, node, var

from swarmdes.cli import main
from swarmdes.des.formats import read_components, read_model, write_model

# Plant: a buffer x in 0..3 (put controllable, get uncontrollable), marked at x == 0.
# Spec 'cap': at most two items (states s0, s1, s2), marked at s0.
# Property 'never3': one state with put; a PROPERTY, for verification only.
MODULE = module(
    ev("put") + ev("get", controllable=False),
    var("x", b("..", c(0), c(3)), b("==", i("x"), c(0)), b("==", i("x"), c(0)))
    + comp(
        "PLANT",
        "Buf",
        node("S", initial=True, marked=True),
        edge("S", "S", i("put"), actions=b("+=", i("x"), c(1)))
        + edge("S", "S", i("get"), actions=b("-=", i("x"), c(1))),
    )
    + comp(
        "SPEC",
        "cap",
        node("s0", initial=True, marked=True) + node("s1") + node("s2"),
        edge("s0", "s1", i("put"))
        + edge("s1", "s2", i("put"))
        + edge("s1", "s0", i("get"))
        + edge("s2", "s1", i("get")),
    )
    + comp("PROPERTY", "never3", node("p", initial=True), edge("p", "p", i("put"))),
)


def run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def files(tmp_path: Path) -> Path:
    (tmp_path / "m.wmod").write_text(MODULE)
    comps = read_components(tmp_path / "m.wmod")
    assert [k for k, _ in comps] == ["PLANT", "SPEC", "PROPERTY"]
    write_model(comps[0][1], tmp_path / "plant.gen")
    write_model(comps[1][1], tmp_path / "spec.gen")
    return tmp_path


def test_supcon_on_a_module_equals_supcon_on_its_components_as_files(
    files: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _, err = run(
        ["supcon", "--plant", str(files / "m.wmod"), "-o", str(files / "a.gen")], capsys
    )
    assert code == 0
    assert "PROPERTY components left out: never3" in err
    code, _, err = run(
        [
            "supcon",
            "--plant",
            str(files / "plant.gen"),
            "--spec",
            str(files / "spec.gen"),
            "-o",
            str(files / "b.gen"),
        ],
        capsys,
    )
    assert code == 0 and "PROPERTY" not in err
    a, sep = read_model(files / "a.gen"), read_model(files / "b.gen")
    # By hand: x may reach 2 (cap) and put at x == 2 is controllable, so it is
    # disabled: states x = 0, 1, 2; put 0->1, 1->2; get 1->0, 2->1.
    assert (a.num_states, a.num_transitions, len(a.marked)) == (3, 4, 1)
    assert (set(a.states), set(a.transitions), a.initial, a.marked) == (
        set(sep.states),
        set(sep.transitions),
        sep.initial,
        sep.marked,
    )


def test_supcon_of_the_unfolded_module_equals_libfaudes(
    files: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    faudes = pytest.importorskip("faudes")
    from swarmdes.bench.faudes_bridge import to_faudes

    comps = read_components(files / "m.wmod")
    plant, spec = to_faudes(comps[0][1]), to_faudes(comps[1][1])
    ref = faudes.Generator()
    faudes.SupCon(plant, faudes.Generator(spec), ref)
    assert (
        run(["supcon", "--plant", str(files / "m.wmod"), "-o", str(files / "a.gen")], capsys)[0]
        == 0
    )
    ours = faudes.Generator(str(files / "a.gen"))
    assert faudes.LanguageEquality(ours, ref)
    assert (ours.Size(), ours.TransRelSize()) == (ref.Size(), ref.TransRelSize())


def test_compose_leaves_out_property_components_with_a_note(
    files: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, err = run(["compose", str(files / "m.wmod"), "-o", str(files / "c.gen")], capsys)
    assert code == 0
    assert err.strip() == "swarmdes: note: compose: PROPERTY components left out: never3"
    # Buf || cap: x follows cap's state, so x <= 2: 3 states, 4 transitions, 1 marked.
    assert "3 states, 4 transitions, 1 marked" in out
    product = read_model(files / "c.gen")
    assert {e.name for e in product.events} == {"put", "get"}
