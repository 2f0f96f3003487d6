"""Regression tests of issue 14, items 1-5: what a hostile file may not do."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from swarmdes.des import FormatError, ModelError
from swarmdes.des.formats.fsm import parse_fsm
from swarmdes.des.formats.gen import parse_gen
from swarmdes.des.formats.jsonfmt import parse_json
from swarmdes.des.formats.limits import ReadLimits, default_limits
from swarmdes.foundation.fileio import read_json, read_toml
from swarmdes.mission.grid import parse_zone_list

HUGE = "1" * 5000
_EMPTY_GEN = "<Generator><TransRel></TransRel></Generator>"


def test_huge_integers_are_format_errors(tmp_path: Path) -> None:
    with pytest.raises(FormatError, match="too large"):
        parse_gen(f"<Generator><States> {HUGE} </States><TransRel></TransRel></Generator>")
    with pytest.raises(FormatError, match="number of states"):
        parse_fsm(f"{HUGE}\n\ns0 0 0\n")
    with pytest.raises(FormatError, match="digits"):
        parse_json('{"states": [' + HUGE + "]}")
    with pytest.raises(ModelError, match="not a zone number"):
        parse_zone_list(HUGE)
    (tmp_path / "a.toml").write_text(f"a = {HUGE}\n", encoding="utf-8")
    with pytest.raises(FormatError, match=r"a\.toml"):
        read_toml(tmp_path / "a.toml")
    (tmp_path / "a.json").write_text(f'{{"a": {HUGE}}}', encoding="utf-8")
    with pytest.raises(FormatError, match="digits"):
        read_json(tmp_path / "a.json")


def test_every_toml_file_is_read_through_the_one_strict_reader(tmp_path: Path) -> None:
    """A campaign file once had its own TOML reading, and a 5,000-digit integer there
    ended in a ValueError traceback: now there is one TOML entry, and a test keeps it
    so."""
    from swarmdes.experiments.campaign import load_campaign

    (tmp_path / "c.toml").write_text(f'[campaign]\nname = "x"\nseed = {HUGE}\n', "utf-8")
    with pytest.raises(FormatError, match=r"c\.toml.*4300 digits"):
        load_campaign(tmp_path / "c.toml")
    (tmp_path / "d.toml").write_text('[campaign]\nname = "x"\nseed = 1\nseed = 2\n', "utf-8")
    with pytest.raises(FormatError) as err:
        load_campaign(tmp_path / "d.toml")
    assert str(err.value).startswith(f"{tmp_path / 'd.toml'}:4: malformed TOML")
    src = Path(__file__).resolve().parents[2] / "src" / "swarmdes"
    users = sorted(
        str(f.relative_to(src)) for f in src.rglob("*.py") if "import tomllib" in f.read_text()
    )
    assert users == ["foundation/fileio.py"]


@pytest.mark.parametrize("block", ["<!-- c -->", "<?pi x?>", "<!DOCTYPE x>"])
def test_thousands_of_comments_before_the_root(block: str) -> None:
    a = parse_gen(block * 5000 + _EMPTY_GEN)
    assert a.num_states == 0


def test_consecutive_expansion_is_limited() -> None:
    text = (
        "<Generator><States><Consecutive> 1 3000000 </Consecutive></States>"
        "<TransRel></TransRel></Generator>"
    )
    started = time.perf_counter()
    with pytest.raises(FormatError, match=r"limit 'states'.*SWARMDES_MAX_STATES"):
        parse_gen(text)
    assert time.perf_counter() - started < 1.0  # refused before expanding
    small = text.replace("3000000", "30")
    with pytest.raises(FormatError, match="limit 'states'"):
        parse_gen(small, limits=ReadLimits(states=10))
    raised = parse_gen(small.replace("</TransRel>", "</TransRel><InitStates>1</InitStates>"))
    assert raised.num_states == 30


def test_limits_come_from_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SWARMDES_MAX_STATES", "5")
    assert default_limits().states == 5
    with pytest.raises(FormatError, match="limit 'states'"):
        parse_fsm("9\n\n" + "".join(f"s{i} 0 0\n" for i in range(9)))
    monkeypatch.setenv("SWARMDES_MAX_STATES", "lots")
    with pytest.raises(FormatError, match="SWARMDES_MAX_STATES"):
        default_limits()


def test_many_attributes_parse_in_linear_time() -> None:
    attrs = " ".join(f'a{i}="v"' for i in range(60000))
    started = time.perf_counter()
    parse_gen(f"<Generator {attrs}><TransRel></TransRel></Generator>")
    assert time.perf_counter() - started < 3.0  # was 20 s (quadratic)


def test_duplicate_json_keys_are_refused_with_key_and_line() -> None:
    text = '{\n"format": "swarmdes-automaton/1",\n"transitions": [],\n"transitions": []\n}'
    with pytest.raises(FormatError, match="duplicate key 'transitions'") as info:
        parse_json(text, "x.json")
    assert info.value.line == 4
    with pytest.raises(FormatError, match="NaN"):
        parse_json('{"states": [NaN]}')


@pytest.mark.parametrize("bad", ["1;2", "+1", "01", "1,,2", "1 2", "-1"])
def test_one_zone_list_grammar(bad: str) -> None:
    with pytest.raises(ModelError, match="zone"):
        parse_zone_list(bad)
    assert parse_zone_list(" 1 , 2,10 ") == (1, 2, 10)
