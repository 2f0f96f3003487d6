"""The speed-goal rows of ``swarmdes bench sim`` (bench.sim_goals)."""

from __future__ import annotations

import pytest

pytest.importorskip("numpy")

from swarmdes.bench.sim_goals import format_goals, run_mission_goals


def test_a_goal_row_is_the_mission_command_measured_in_a_fresh_process() -> None:
    (row,) = run_mission_goals(10.0, [("kinematic", "pid")], repeat=1)
    # the mission the issue names: one lost drone of ten, recovered and rejoined
    assert row["sim_s"] > 10.0
    assert row["cpu_s"] > 0.0
    assert row["rtf"] == pytest.approx(row["sim_s"] / row["cpu_s"])
    assert row["us_per_step"] == pytest.approx(1e6 * row["cpu_s"] / (240.0 * row["sim_s"]))
    assert row["floor_ratio"] == pytest.approx(row["us_per_step"] / 10.0)
    assert row["met"] == (row["rtf"] >= 500.0)
    # the start-up run (construction and the recovery at t = 0) costs part of the run
    assert 0.0 < row["startup_s"] < row["cpu_s"]
    assert row["controller_s"] >= 0.0 and row["filter_qps"] >= 0
    text = format_goals([row], 10.0)
    assert "kinematic  pid" in text and ">= 500x real time" in text


def test_a_floor_goal_without_a_floor_is_not_judged() -> None:
    row = {
        "backend": "pybullet", "controller": "mpc", "sim_s": 1.0, "cpu_s": 1.0,
        "cpu_s_median": 1.0, "us_per_step": 4166.7, "rtf": 1.0, "floor_ratio": None,
        "goal": "<= 5x floor", "met": None, "startup_s": 0.1, "controller_s": 0.05,
        "filter_qps": 3, "filter_s": 0.001,
    }  # fmt: skip
    assert "no floor" in format_goals([row], None)
