"""The grid map: numbering, neighbours, estimates and the map files."""

from __future__ import annotations

from pathlib import Path

import pytest

from swarmdes.des import ModelError
from swarmdes.foundation.errors import FormatError
from swarmdes.mission.grid import MapSpec, load_map, parse_zone_list


def test_paper_map_numbering_and_neighbours() -> None:
    spec = MapSpec()
    assert spec.num_zones == 25 and spec.or_zone == 13 and 13 not in spec.bz_zones
    assert spec.cell(13) == (2, 2) and spec.zone_at(2, 2) == 13
    assert [spec.neighbour(13, d) for d in "nesw"] == [8, 14, 18, 12]
    assert spec.neighbour(1, "n") is None and spec.neighbour(5, "e") is None


def test_validate_estimate() -> None:
    spec = MapSpec()
    assert spec.validate_estimate([1, 6, 11]) == (1, 6, 11)
    for bad in ([], [13], [1, 1], [26]):
        with pytest.raises(ModelError):
            spec.validate_estimate(bad)


@pytest.mark.parametrize(
    "kwargs", [{"rows": 0}, {"or_zone": 26}, {"unsafe_zones": (13,)}, {"base_subzone": "E"}]
)
def test_bad_maps_are_rejected(kwargs: dict[str, object]) -> None:
    with pytest.raises(ModelError):
        MapSpec(**kwargs)  # type: ignore[arg-type]


def test_parse_zone_list() -> None:
    assert parse_zone_list("1, 2,6") == (1, 2, 6)
    assert parse_zone_list("  ") == ()
    for bad in ("1,,2", "1_2", "x", "1;2", "+1", "01", "1" * 5000, "\u0663"):
        with pytest.raises(ModelError):
            parse_zone_list(bad)


def test_toml_and_json_round_trip(tmp_path: Path) -> None:
    spec = MapSpec(rows=4, cols=6, or_zone=9, unsafe_zones=(2,), name="m")
    (tmp_path / "m.toml").write_text(spec.to_toml(), encoding="utf-8")
    (tmp_path / "m.json").write_text(spec.to_json(), encoding="utf-8")
    assert load_map(tmp_path / "m.toml") == spec == load_map(tmp_path / "m.json")
    (tmp_path / "bad.toml").write_text("rows = [", encoding="utf-8")
    with pytest.raises(FormatError):
        load_map(tmp_path / "bad.toml")
    with pytest.raises(ModelError, match="unknown key"):
        MapSpec.from_dict({"colour": 1})


@pytest.mark.parametrize(
    "make",
    [
        lambda: MapSpec(rows=10**5000),
        lambda: MapSpec(or_zone=10**400),
        lambda: MapSpec(unsafe_zones=(10**400,)),
        lambda: MapSpec().check_zone(10**5000),
    ],
)
def test_a_huge_integer_is_named_by_its_size_not_printed(make) -> None:  # type: ignore[no-untyped-def]
    """One short line: a 5,000-digit value once ended in CPython's int-to-str
    ValueError, and a 400-digit one filled the message."""
    with pytest.raises(ModelError) as err:
        make()
    assert "digits>" in str(err.value) and len(str(err.value)) < 200
