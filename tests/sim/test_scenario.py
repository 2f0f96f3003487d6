"""Scenario specs: the registry, validation against the options' own homes, files."""

from __future__ import annotations

from pathlib import Path

import pytest

from swarmdes.des import ModelError
from swarmdes.mission.supervisors import REGROUP_STRATEGIES
from swarmdes.recovery.solve import ENGINES, SELECTIONS
from swarmdes.sim.backends import BACKENDS
from swarmdes.sim.controllers.catalogue import CONTROL_RATE, CONTROLLERS
from swarmdes.sim.scenario import ScenarioSpec, load_spec, make_spec, registry


def test_registry_has_every_table_row() -> None:
    names = set(registry())
    assert {"paper-t1-s1", "paper-t1-s2", "paper-t4-s5"} <= names and len(names) >= 14
    spec = make_spec("paper-t3-s7", seed=4)
    assert spec.estimate == (1, 2, 6, 7) and spec.start == 7 and spec.seed == 4
    with pytest.raises(ModelError, match="unknown scenario"):
        make_spec("nope")


@pytest.mark.parametrize(
    ("key", "allowed"),
    [
        ("backend", tuple(BACKENDS)),
        ("controller", CONTROLLERS),
        ("engine", ENGINES),
        ("select", SELECTIONS),
        ("regroup", REGROUP_STRATEGIES),
    ],
)
def test_options_come_from_their_homes(key: str, allowed: tuple[str, ...]) -> None:
    for value in allowed:
        assert getattr(ScenarioSpec(**{key: value}), key) == value  # type: ignore[arg-type]
    with pytest.raises(ModelError, match=f"{key}='bogus' is not one of {', '.join(allowed)}"):
        ScenarioSpec(**{key: "bogus"})  # type: ignore[arg-type]


def test_sense_rate_divides_the_control_rate() -> None:
    assert ScenarioSpec(sense_rate_hz=CONTROL_RATE / 5).sense_rate_hz == 48.0
    with pytest.raises(ModelError, match="must divide 240"):
        ScenarioSpec(sense_rate_hz=50.0)


def test_bad_values() -> None:
    for kwargs in ({"start": 3}, {"seed": -1}, {"drones": 0}, {"cruise_speed_mps": 2.0}):
        with pytest.raises(ModelError):
            ScenarioSpec(**kwargs)  # type: ignore[arg-type]


def test_files_round_trip(tmp_path: Path) -> None:
    spec = make_spec("paper-t2-s6", regroup="reverse", lost_drone=2)
    (tmp_path / "s.toml").write_text(spec.to_toml(), encoding="utf-8")
    (tmp_path / "s.json").write_text(spec.to_json(), encoding="utf-8")
    assert load_spec(tmp_path / "s.toml") == spec == load_spec(tmp_path / "s.json")
    with pytest.raises(ModelError, match="unknown key 'colour'"):
        ScenarioSpec.from_dict({"colour": 1})


def test_a_swarm_of_one_cannot_lose_its_only_drone() -> None:
    """The lost drone rejoins the swarm: one drone must stay with it (the CLI's
    ``--drones 1`` was a traceback in the patrol)."""
    with pytest.raises(ModelError, match="1 lost drone of 1; at most 0 may be lost"):
        ScenarioSpec(drones=1)
    assert ScenarioSpec(drones=2).drones == 2
