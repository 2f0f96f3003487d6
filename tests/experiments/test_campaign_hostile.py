"""Campaign files a user may get wrong (src/swarmdes/experiments/expansion.py): runs
that repeat one scenario, ``campaign.max_runs`` passed, the seconds budget of the
expansion. The messages are compared with docs/campaigns.md ("Bad input") and
docs/limits.md ("Campaigns"); each finding of the review keeps its test here."""

from __future__ import annotations

import io
import re
from pathlib import Path
from typing import Any

import pytest

from swarmdes.cli import main
from swarmdes.des.errors import ModelError
from swarmdes.experiments.campaign import CampaignSpec, expand

FAST = {"backend": "kinematic", "controller": "pid", "max_time_s": 60.0}


def campaign(sweep: dict[str, Any], **head: Any) -> CampaignSpec:
    return CampaignSpec.from_dict(
        {"campaign": {"name": "h", **head}, "base": dict(FAST), "sweep": sweep},
        source="h.toml",
    )


@pytest.mark.parametrize(
    ("sweep", "message"),
    [
        ({"seed": [0, 0]}, "h.toml: sweep.seed lists 0 twice"),
        ({"fault_time_s": [0.0, 0]}, "sweep.fault_time_s lists 0 twice"),
        ({"estimate": [[1, 2], [1, 2]]}, "sweep.estimate lists [1, 2] twice"),
        ({"estimate": [[1, 2]], "start": [1, 1]}, "sweep.start lists 1 twice"),
        ({"estimate": [[1, 1, 2]]}, "zone 1 is listed twice in the estimate"),
        ({"cruise_speed_mps": [0.4, 0.40000000000000001]}, "lists 0.4 twice"),
        ({"lost_count": [1, 1]}, "sweep.lost_count lists 1 twice"),
    ],
)
def test_an_axis_listing_a_value_twice_is_refused(sweep: dict[str, Any], message: str) -> None:
    with pytest.raises(ModelError) as err:
        expand(campaign(sweep))
    assert message in str(err.value) and "\n" not in str(err.value)


def test_passing_max_runs_is_too_large_with_the_figures() -> None:
    with pytest.raises(ModelError) as err:
        expand(campaign({"seed": list(range(6))}, max_runs=5))
    assert str(err.value) == (
        "h.toml: the campaign is too large: it expands to more than campaign.max_runs = 5 "
        "runs (6 counted over 1 estimate, 6 runs per start zone)"
    )
    with pytest.raises(
        ModelError, match=re.escape("it expands to 1000 runs, more than campaign.max_runs")
    ):
        expand(campaign({"lost_count": [1], "lost_draws": 1000}, max_runs=50))
    with pytest.raises(ModelError, match=re.escape("campaign.max_runs=0 must be >= 1")):
        campaign({}, max_runs=0)


def test_an_estimate_listed_again_in_another_order_is_not_a_second_run() -> None:
    # docs/campaigns.md: an estimate is a set of zones, so a permutation is the value
    # listed twice, refused naming both (as [1, 2] twice is)
    with pytest.raises(ModelError) as err:
        campaign({"estimate": [[1, 2], [2, 1]], "start": [1]})
    assert str(err.value) == (
        "h.toml: sweep.estimate lists [1, 2] twice: sweep.estimate[0] = [1, 2] and "
        "sweep.estimate[1] = [2, 1] (an estimate is a set of zones)"
    )
    with pytest.raises(ModelError, match=re.escape("sweep.estimate[0] = [3, 1, 2] and")):
        campaign({"estimate": [[3, 1, 2], [1, 6], [2, 3, 1]]})
    # a zone twice in one estimate is the map's error, not a permutation
    with pytest.raises(ModelError, match="zone 2 is listed twice in the estimate"):
        expand(campaign({"estimate": [[1, 2], [2, 1, 2]]}))


def test_a_generated_estimate_equal_to_a_listed_one_in_another_order_runs_once() -> None:
    # the generated compact 2-zone estimate from zone 1 is (1, 2); listed as [2, 1]
    # it is the same set of zones: one estimate, so one run per start zone
    listed = campaign({"estimate": [[2, 1]], "estimate_sizes": [2], "seed": [0]})
    runs = expand(listed)
    assert [r.axes["estimate"] for r in runs] == ["2,1", "2,1"]
    assert sorted(r.axes["start"] for r in runs) == [1, 2]
    assert len({r.key for r in runs}) == 2


def test_the_campaign_command_expands_the_campaign_once(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from swarmdes.experiments import campaign as campaign_module
    from swarmdes.experiments import campaign_plan, expansion

    calls = 0
    real = expansion.expand

    def counted(*args: Any, **kwargs: Any) -> Any:
        nonlocal calls
        calls += 1
        return real(*args, **kwargs)

    for module in (expansion, campaign_module, campaign_plan):
        monkeypatch.setattr(module, "expand", counted)
    spec = tmp_path / "c.toml"
    spec.write_text(
        '[campaign]\nname = "h"\n[base]\nbackend = "kinematic"\ncontroller = "pid"\n'
        "[sweep]\nseed = [0, 1]\n"
    )
    assert (
        main(["campaign", "--spec", str(spec), "--store", str(tmp_path / "s.db"), "--dry-run"]) == 0
    )
    assert "2 runs" in capsys.readouterr().out
    assert calls == 1
    # and once when it runs (the plan and the runs take the one expansion)
    calls = 0
    store = tmp_path / "s.db"
    assert main(["campaign", "--spec", str(spec), "--store", str(store), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert calls == 1 and "campaign h: 2 runs in" in out and "0 errors" in out


# --- wording ---------------------------------------------------------------------------


def test_an_interrupted_campaign_bar_shows_the_fraction_done(tmp_path: Path) -> None:
    from swarmdes.experiments.campaign import run_campaign

    spec = campaign({"seed": [0, 1, 2, 3]})
    stream = io.StringIO()
    ran: list[str] = []

    def interrupt_after_one(row: dict[str, Any]) -> None:
        ran.append(row["key"])
        if len(ran) == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_campaign(
            spec,
            tmp_path / "s.db",
            workers=1,
            progress=True,
            stream=stream,
            on_result=interrupt_after_one,
        )
    last = stream.getvalue().splitlines()[-1]
    done = len(ran)
    assert 1 <= done < 4 and last.endswith(", interrupted")
    assert f" {100 * done // 4:3d}%" in last and "100%" not in last
    assert f"{done}/4 runs (0 already stored)" in last


def test_the_bar_finishes_full_unless_told_it_stopped_early() -> None:
    from swarmdes.experiments.progress import TextProgress

    for complete, shown_pct in ((True, "100%"), (False, " 45%")):
        stream = io.StringIO()
        bar = TextProgress("c", total=40, stream=stream, clock=lambda: 0.0)
        bar.done = 18
        bar.finish("18/40 runs", complete=complete)
        assert f"] {shown_pct}" in stream.getvalue() and stream.getvalue().endswith("\n")


def test_counts_of_one_are_singular() -> None:
    from swarmdes.experiments.campaign import CampaignResult
    from swarmdes.experiments.campaign_plan import CampaignPlan
    from swarmdes.foundation.validation import counted

    assert [counted(n, "run") for n in (0, 1, 2)] == ["0 runs", "1 run", "2 runs"]
    assert counted(1, "query", "queries") + counted(3, "query", "queries") == "1 query3 queries"
    one = CampaignResult("h", 1, 0, ran=1, ok=0, failed=0, errors=1, seconds=2.0)
    assert one.to_text().startswith("campaign h: 1 run in 2.0 s") and "0 failed, 1 error" in (
        one.to_text()
    )
    plan = CampaignPlan("h", 1, 1, 0, 1, 4.2, False)
    assert plan.to_text("s.db") == (
        "campaign h: 1 run, 0 already in s.db, 1 to run; about 4s on 1 worker "
        "(4.2 s a run, from the example campaign)"
    )
    with pytest.raises(ModelError, match=re.escape("campaign.max_runs = 1 run (2 counted")):
        expand(campaign({"seed": [0, 1]}, max_runs=1))
