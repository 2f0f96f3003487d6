"""Several drones lost at once: specs, the decentralized stacks, separation."""

from __future__ import annotations

import json
import shutil

import pytest

from swarmdes.foundation.errors import ModelError
from swarmdes.mission.primary import recover_estimate
from swarmdes.sim.hybrid import simulate
from swarmdes.sim.losses import LossSpec, parse_loss
from swarmdes.sim.scenario import ScenarioSpec, make_spec
from swarmdes.sim.swarm import HOVER_QUANTUM_S, choose_lost_drones

FAST = {"backend": "kinematic", "controller": "pid"}


def test_parse_loss_reads_estimate_start_and_fault_time() -> None:
    assert parse_loss("1,2:1") == LossSpec((1, 2), 1, 0.0)
    assert parse_loss("6,7:7@12") == LossSpec((6, 7), 7, 12.0)
    for bad, message in [
        ("1,2", "ESTIMATE:START"),
        (":1", "empty estimate"),
        ("1,2:x", "not a zone number"),
        ("1,2:1@-3", ">= 0"),
        ("1,2:1@nan", ">= 0"),
    ]:
        with pytest.raises(ModelError, match=message):
            parse_loss(bad)


def test_one_loss_has_one_form_and_serializes_as_before() -> None:
    a = ScenarioSpec(estimate=(1, 6, 11), start=6)
    b = ScenarioSpec(losses=(LossSpec((1, 6, 11), 6),))
    assert a == b
    assert "losses" not in a.to_dict()
    assert a.loss_list() == (LossSpec((1, 6, 11), 6, 0.0, None),)


def test_several_losses_round_trip_through_json_and_toml(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from swarmdes.sim.scenario import load_spec

    spec = ScenarioSpec(losses=(parse_loss("1,2:1"), LossSpec((6, 7), 7, 12.0, 3)))
    assert spec.estimate == (1, 2) and spec.start == 1
    assert ScenarioSpec.from_dict(json.loads(spec.to_json())) == spec
    path = tmp_path / "s.toml"
    path.write_text(spec.to_toml())
    assert load_spec(path) == spec


@pytest.mark.parametrize(
    ("losses", "message"),
    [
        ((LossSpec((1, 2), 3), LossSpec((6,), 6)), "start cell 3 is not in the estimate"),
        ((LossSpec((6,), 6), LossSpec((1, 2), 3)), "start 3 is not in its estimate"),
        ((LossSpec((1, 2), 1, 0, 4), LossSpec((6,), 6, 0, 4)), "drone 4 is lost twice"),
        ((LossSpec((1, 2), 1), LossSpec((6,), 6, 900.0)), "outside the run"),
        ((LossSpec((1, 2), 1), LossSpec((13,), 13)), "OR zone"),
        ((LossSpec((1, 2), 1), LossSpec((6,), 6, 0, 10)), "out of 0..9"),
    ],
)
def test_bad_losses_are_refused_naming_the_loss(losses: tuple[LossSpec, ...], message: str) -> None:
    with pytest.raises(ModelError, match=message):
        ScenarioSpec(losses=losses)


def test_k_must_leave_one_drone_with_the_swarm() -> None:
    with pytest.raises(ModelError, match="at most 2 may be lost"):
        ScenarioSpec(drones=3, losses=tuple(LossSpec((1, 2), 1) for _ in range(3)))


def test_the_lost_drones_are_distinct_and_the_first_draw_is_the_one_loss_draw() -> None:
    one = ScenarioSpec(seed=5)
    many = ScenarioSpec(seed=5, losses=tuple(LossSpec((1, 2), 1) for _ in range(9)))
    ids = choose_lost_drones(many)
    assert ids[0] == choose_lost_drones(one)[0]
    assert sorted(ids) == sorted(set(ids)) and len(ids) == 9


@pytest.fixture(scope="module")
def three_lost() -> object:
    """Three drones lost at different times: two recoverable, one not (trial 4)."""
    spec = ScenarioSpec(
        losses=(parse_loss("1,2:1"), parse_loss("1,6,11:11@5"), parse_loss("1,2,3,4,5:3@8")),
        **FAST,
    )
    return simulate(spec)


def test_each_lost_drone_flies_what_recover_gives_for_its_estimate_alone(three_lost) -> None:  # type: ignore[no-untyped-def]
    assert len(three_lost.lost) == 3
    for x in three_lost.lost:
        alone = recover_estimate(three_lost.spec.map, x.estimate)
        assert x.recoverable == alone.recoverable
        if x.recoverable:
            assert list(x.moves) == alone.moves()[x.start]
            assert x.rejoined
        else:
            assert x.stalled and not x.moves


def test_the_run_is_safe_and_reports_every_lost_drone(three_lost) -> None:  # type: ignore[no-untyped-def]
    assert three_lost.violations == []
    assert three_lost.ok
    s = three_lost.summary()
    assert s["separation_violations"] == 0 and s["min_separation_ratio"] >= 1.0
    keys = {"drone", "estimate", "start", "fault_time_s", "recoverable", "moves"}
    keys |= {"recovery_time_s", "secondary_time_s", "rejoined", "stalled", "compute_ms"}
    for row in s["lost"]:
        assert keys <= set(row)
        assert row["compute_ms"] > 0
    # The time to compute is charged as hover before the drone leaves its start cell.
    fault = {x.drone: x.fault_time_s for x in three_lost.lost}
    for x in three_lost.lost:
        if x.t_leave_s is not None:
            assert x.t_leave_s >= fault[x.drone] + HOVER_QUANTUM_S


def test_the_stress_scenario_breaches_without_avoidance_and_not_with_it() -> None:
    base = make_spec("stress-crossing", max_time_s=60.0, **FAST)
    off = simulate(base.replace(avoidance=False))
    assert off.separation_violations > 0
    assert off.min_separation_ratio is not None and off.min_separation_ratio < 1.0
    breach = next(v for v in off.violations if v.kind == "separation")
    assert "drones" in breach.detail and " m " in breach.detail
    on = simulate(base)
    assert on.separation_violations == 0
    assert on.min_separation_ratio is not None and on.min_separation_ratio >= 1.0
    # Avoidance never pushed a drone over a border its supervisor had not enabled.
    assert not [v for v in on.violations if v.kind in ("disabled-event", "desync")]
    assert on.backend_stats["avoidance"]["filtered_steps"] > 0


# --- the discrete proof on the command line -----------------------------------------------


def test_stack_proves_two_recoverable_drones_and_refutes_trial_4(
    capsys: pytest.CaptureFixture[str],
) -> None:
    from swarmdes.cli import main

    assert main(["stack", "--lost", "1,2", "--lost", "1,6,11", "--json"]) == 0
    proved = json.loads(capsys.readouterr().out)
    assert proved["nonblocking"] and proved["controllable"]
    assert [d["estimate"] for d in proved["drones"]] == [[1, 2], [1, 6, 11]]
    assert main(["stack", "--lost", "1,2", "--lost", "1,2,3,4,5"]) == 1
    out = capsys.readouterr().out
    assert "counterexample (drone 2): f_1@2 desync@2 stall@2 calm" in out
    assert main(["stack", "--lost", "1,2", "--lost", "13"]) == 2
    assert "--lost 13" in capsys.readouterr().err


def test_simulate_lost_prints_every_lost_drone_as_json(capsys: pytest.CaptureFixture[str]) -> None:
    from swarmdes.cli import main

    code = main(
        [
            "simulate",
            "--backend",
            "kinematic",
            "--controller",
            "pid",
            "--lost",
            "1,6,11:11",
            "--lost",
            "6,7:7@2",
            "--json",
        ]
    )
    data = json.loads(capsys.readouterr().out)  # one JSON object: no solver banner
    assert code == 0
    assert [x["start"] for x in data["lost"]] == [11, 7]
    assert data["separation_violations"] == 0 and data["min_separation_ratio"] >= 1
    for key in ("violations", "min_separation_m", "sim_seconds", "cpu_seconds"):
        assert key in data


# --- recovery computed on board (the c engine) --------------------------------------------


@pytest.mark.skipif(shutil.which("gcc") is None, reason="the c engine needs gcc")
def test_the_c_engine_flies_the_dfs_moves_and_a_small_arena_stalls_the_drone() -> None:
    spec = ScenarioSpec(estimate=(1, 6, 11), start=11, engine="c", **FAST)
    run = simulate(spec)
    alone = recover_estimate(spec.map, (1, 6, 11))
    assert run.moves == alone.moves()[11] and run.rejoined
    assert run.lost[0].compute_ms > 0
    tiny = simulate(spec.replace(onboard_arena_bytes=256))
    (lost,) = tiny.lost
    assert not lost.recoverable and lost.stalled
    assert lost.reason is not None and "out of memory on board" in lost.reason


def test_the_onboard_arena_is_validated() -> None:
    with pytest.raises(ModelError, match="onboard_arena_bytes"):
        ScenarioSpec(onboard_arena_bytes=8)


def test_a_follower_at_the_speed_limit_keeps_its_distance() -> None:
    """A run of the study (kinematic, PID) where drone 6 followed drone 9 south at the
    speed limit: the filter counted on an acceleration the plant clips away and the
    pair closed to a ratio of 0.983. Reasoning with the realized accelerations keeps
    it at the filter's margin."""
    spec = ScenarioSpec(
        losses=(LossSpec((1, 2), 2, 5.8, 6), LossSpec((1, 6, 11), 6, 6.2, 9)),
        drones=10,
        max_time_s=60.0,
        **FAST,
    )
    run = simulate(spec)
    assert run.separation_violations == 0
    assert run.min_separation_ratio is not None and run.min_separation_ratio >= 1.0


def test_a_drone_lost_into_a_cell_another_lost_drone_flies_in_is_put_clear_of_it() -> None:
    """A run of the study: drone 8 was lost into zone 11 at 7.9 s and flying there when
    drone 5's fault put it at its formation offset in the same cell, 0.14 m away (a
    breach no filter can undo). The relocation now takes a clear spot of the cell."""
    spec = ScenarioSpec(
        losses=(
            LossSpec((1, 6, 11), 11, 9.6, 5),
            LossSpec((1, 6, 11), 11, 7.9, 8),
            LossSpec((11, 16), 11, 6.8, 6),
        ),
        drones=10,
        max_time_s=12.0,
        **FAST,
    )
    run = simulate(spec)
    assert run.separation_violations == 0
    assert run.min_separation_ratio is not None and run.min_separation_ratio >= 1.0


def test_avoidance_never_pushes_a_drone_into_an_unsafe_zone() -> None:
    """A run of the study: drone 8 had sensed the east border of zone 9 (zone 10, east
    of it, is unsafe) and turned back, while drone 6 came up behind it on the same
    scan; the filter pushed drone 8 up to its box, which then lay a half hysteresis
    past the border, and the monitor counted an entry into zone 10. A box now ends
    short of the border itself."""
    spec = ScenarioSpec(
        losses=(
            LossSpec((1, 2, 6, 7), 7, 6.7, 8),
            LossSpec((1, 2), 2, 8.5, 6),
            LossSpec((1, 2), 2, 9.5, 0),
            LossSpec((11, 16), 11, 1.9, 7),
        ),
        drones=10,
        max_time_s=63.0,
        **FAST,
    )
    run = simulate(spec)
    assert [v.kind for v in run.violations] == []
