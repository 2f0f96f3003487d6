"""CIF files a user may give (src/swarmdes/des/formats/cif.py): events declared after
the automata that use them (CIF has no declare-before-use rule), an automaton name
declared twice, files past the readers' limits, and mangled files, which must give a
result or the one-line :class:`FormatError`, nothing else."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarmdes.cli import main
from swarmdes.des import FormatError
from swarmdes.des.formats.cif import parse_cif, parse_cif_nd
from swarmdes.des.formats.limits import ReadLimits

LATE = """plant automaton G:
  location p: initial; marked; edge a goto q;
  location q: edge u goto p;
end
controllable a;
uncontrollable u;
"""


def test_an_event_may_be_declared_after_the_automaton_using_it() -> None:
    ((kind, g),) = parse_cif(LATE, "late.cif")
    assert kind == "PLANT"
    assert {(e.name, e.controllable) for e in g.events} == {("a", True), ("u", False)}
    assert set(g.transitions) == {("p", "a", "q"), ("q", "u", "p")}
    # an event declared nowhere is still refused, naming the edge's line
    with pytest.raises(FormatError, match=re.escape("late.cif:3: edge event 'u' is not declared")):
        parse_cif(LATE.replace("uncontrollable u;\n", ""), "late.cif")


def test_an_automaton_name_declared_twice_is_refused(tmp_path: Path) -> None:
    text = "controllable a;\nplant automaton G:\n location p: initial; edge a;\nend\n"
    text += "requirement automaton G:\n location p: initial; marked;\nend\n"
    with pytest.raises(FormatError, match=r"d.cif:5: automaton 'G' is declared twice \(first"):
        parse_cif_nd(text, "d.cif")
    (tmp_path / "d.cif").write_text(text)
    assert main(["info", str(tmp_path / "d.cif")]) == 2


def test_a_file_is_held_to_the_readers_limits() -> None:
    def ring(name: str, n: int) -> str:
        body = "".join(f"  location l{k}: edge a goto l{(k + 1) % n};\n" for k in range(n))
        return f"plant automaton {name}:\n{body}end\n"

    # two automata of 50 locations and 50 edges: the file's 100 states, 100 edges
    text = "controllable a;\n" + ring("G", 50) + ring("H", 50)
    assert len(parse_cif_nd(text, "t.cif", ReadLimits(states=100, transitions=100))) == 2
    with pytest.raises(FormatError, match="101 states, over the limit of 100"):
        parse_cif_nd(text + ring("K", 1), "t.cif", ReadLimits(states=100))
    with pytest.raises(FormatError, match="100 transitions, over the limit of 99"):
        parse_cif_nd(text, "t.cif", ReadLimits(transitions=99))
    with pytest.raises(FormatError, match="over the limit of 1 "):
        parse_cif_nd("controllable a, b;\n", "t.cif", ReadLimits(events=1))


VALID = """// a plant and a requirement
controllable a, c;
uncontrollable u;
plant automaton G:
  alphabet a, u;
  location p: initial; marked; edge a goto q; edge a;
  location q: edge u goto p;
end
requirement automaton K:
  location: initial; marked; edge a, c;
end
"""


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_mangled_cif_gives_a_result_or_one_line(data: st.DataObject) -> None:
    text = VALID
    for _ in range(data.draw(st.integers(1, 4))):
        at = data.draw(st.integers(0, len(text)))
        cut = data.draw(st.integers(0, 12))
        insert = data.draw(
            st.sampled_from(
                [
                    "",
                    ";",
                    ":",
                    ",",
                    "end",
                    "goto",
                    "location x:",
                    "initial;",
                    "$",
                    "/*",
                    "\n",
                    "edge a",
                    "é",
                ]
            )
        )
        text = text[:at] + insert + text[at + cut :]
    for reader in (parse_cif, parse_cif_nd):
        refused: FormatError | None = None
        try:
            reader(text, "m.cif")
        except FormatError as err:
            refused = err
        if refused is not None:
            assert "\n" not in str(refused) and str(refused).startswith("m.cif")
