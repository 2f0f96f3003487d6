"""The campaign plan: run count and time estimate before a campaign starts."""

from __future__ import annotations

from pathlib import Path

import pytest

from swarmdes.cli import main
from swarmdes.experiments.campaign import load_campaign
from swarmdes.experiments.campaign_plan import DEFAULT_RUN_SECONDS, plan_campaign

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_the_example_campaigns_are_counted_and_estimated(tmp_path: Path) -> None:
    full = plan_campaign(load_campaign(EXAMPLES / "campaign.toml"), tmp_path / "s.db", workers=2)
    assert (full.total, full.todo, full.measured) == (576, 576, False)
    assert full.seconds == pytest.approx(288 * DEFAULT_RUN_SECONDS)
    assert "576 runs, 0 already in s.db, 576 to run; about 20m10s on 2 workers" in full.to_text(
        "s.db"
    )
    quick = plan_campaign(load_campaign(EXAMPLES / "campaign_quick.toml"), tmp_path / "s.db")
    assert quick.total == 6 and quick.seconds < 60
    limited = plan_campaign(load_campaign(EXAMPLES / "campaign.toml"), tmp_path / "s.db", 2, 5)
    assert (limited.selected, limited.todo) == (5, 5) and "(5 with --limit)" in limited.to_text("s")


def test_cli_prints_the_plan_before_starting(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = tmp_path / "c.toml"
    spec.write_text(
        '[campaign]\nname = "tiny"\n[base]\nscenario = "paper-t1-s1"\nbackend = "kinematic"\n'
        'controller = "pid"\nmax_time_s = 2.0\n[sweep]\nseed = [0, 1]\n'
    )
    store = tmp_path / "s.db"
    argv = ["campaign", "--spec", str(spec), "--store", str(store), "--workers", "1"]
    assert main(argv) == 0
    err = capsys.readouterr().err
    first = err.splitlines()[0]
    assert (
        first.startswith("campaign tiny: 2 runs, 0 already in") and "about 8s on 1 worker " in first
    )
    # once runs are stored, the estimate comes from their measured times
    assert main([*argv, "--dry-run"]) == 0
    assert capsys.readouterr().out.strip().endswith("2 already in " + str(store) + ", 0 to run")
    plan = plan_campaign(load_campaign(spec), store)
    assert plan.measured and plan.run_seconds > 0
