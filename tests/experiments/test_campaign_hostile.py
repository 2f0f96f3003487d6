"""Campaign files a user may get wrong (src/swarmdes/experiments/expansion.py): runs
that repeat one scenario, ``campaign.max_runs`` passed, the seconds budget of the
expansion. The messages are compared with docs/campaigns.md ("Bad input") and
docs/limits.md ("Campaigns"). What the expansion does not do yet is marked
``xfail(strict=True)`` with the finding as the reason."""

from __future__ import annotations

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
        "runs (6 counted over 1 estimates, 6 runs per start zone)"
    )
    with pytest.raises(
        ModelError, match=re.escape("it expands to 1000 runs, more than campaign.max_runs")
    ):
        expand(campaign({"lost_count": [1], "lost_draws": 1000}, max_runs=50))
    with pytest.raises(ModelError, match=re.escape("campaign.max_runs=0 must be >= 1")):
        campaign({}, max_runs=0)


@pytest.mark.xfail(
    strict=True,
    reason="finding: an estimate is a set of zones, but the expansion keys it as the "
    "tuple written: [1, 2] and [2, 1] with the same start are two runs with two store "
    "keys of one scenario (stored, run and reported twice), where [1, 2] twice is "
    "refused. Fix: refuse a permutation of an earlier estimate as a value listed "
    "twice (or key the estimate sorted)",
)
def test_an_estimate_listed_again_in_another_order_is_not_a_second_run() -> None:
    spec = campaign({"estimate": [[1, 2], [2, 1]], "start": [1]})
    refused: ModelError | None = None
    try:
        runs = expand(spec)
    except ModelError as err:
        refused = err
    if refused is not None:
        assert "twice" in str(refused)
    else:
        assert len({r.key for r in runs}) == 1


@pytest.mark.xfail(
    strict=True,
    reason="finding: 'swarmdes campaign' expands the campaign three times (load_campaign "
    "to validate, plan_campaign, run_campaign; --dry-run twice), each under its own "
    "--max-expand-seconds budget: a file that takes 54 s to expand ran 1 min 41 s in "
    "--dry-run under the documented 60 s budget. Fix: expand once and hand the runs on",
)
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
