"""Table I reproduction: results.json, the exit status, reuse of finished runs."""

from __future__ import annotations

import io
import json
import sys
import types
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from swarmdes.cli import main
from swarmdes.des.errors import ModelError
from swarmdes.experiments.progress import TextProgress, format_duration
from swarmdes.experiments.reproduce import format_r, judge, pearson, reproduce, spearman
from swarmdes.experiments.store import spec_key
from swarmdes.mission.catalogue import PAPER_TRIALS, table_rows
from swarmdes.mission.grid import MapSpec
from swarmdes.sim.record import RunResult
from swarmdes.sim.scenario import ScenarioSpec

FAST: dict[str, Any] = {"backend": "kinematic", "controller": "pid"}
REQUIRED = (
    "trial",
    "estimate",
    "start",
    "recoverable",
    "moves",
    "recovery_time_s",
    "secondary_time_s",
    "paper_recovery_time_s",
    "violations",
    "spec",
)


@pytest.fixture(scope="module")
def table(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Any]:
    """One kinematic/PID reproduction of all of Table I (about 5 s), shared."""
    out = tmp_path_factory.mktemp("repro")
    return out, reproduce(out, jobs=2, progress=False, **FAST)


def test_results_json_has_every_table_row_with_its_spec(table: tuple[Path, Any]) -> None:
    out, res = table
    data = json.loads((out / "results.json").read_text())
    assert data == json.loads(json.dumps(res.results))
    assert data["format"] == "swarmdes-reproduce/1"
    rows = data["rows"]
    assert [(r["trial"], tuple(r["estimate"]), r["start"]) for r in rows] == [
        (r.trial, r.estimate, r.start) for r in table_rows()
    ]
    for r, cat in zip(rows, table_rows(), strict=True):
        assert all(k in r for k in REQUIRED), r.keys()
        assert r["paper_recovery_time_s"] == cat.paper_recovery_time_s
        spec = ScenarioSpec.from_dict(r["spec"])
        assert (spec.estimate, spec.start, spec.backend, spec.controller, spec.drones) == (
            cat.estimate,
            cat.start,
            "kinematic",
            "pid",
            10,
        )
        run = RunResult.load(out / r["run_file"])
        assert spec_key(run.spec) == spec_key(spec)
        assert run.recovery_time_s == r["recovery_time_s"] and run.moves == r["moves"]
    assert data["map"] == MapSpec().to_dict()
    assert set(data["versions"]) == {"python", "swarmdes", "numpy", "pybullet", "casadi", "daqp"}
    assert data["versions"]["numpy"] == np.__version__


def test_the_verdicts_match_the_paper_and_the_exit_status_is_zero(table: tuple[Path, Any]) -> None:
    _, res = table
    rows = {r["id"]: r for r in res.rows}
    for t in PAPER_TRIALS:
        for r in (x for x in res.rows if x["trial"] == t.number):
            assert r["recoverable"] == t.recoverable and r["violations"] == 0
            if t.recoverable:
                assert r["recovery_time_s"] > 0 and r["rejoined"]
                assert r["secondary_time_s"] is not None
            else:
                assert r["stalled"] and r["moves"] == [] and r["recovery_time_s"] is None
    # The zone-1 paths the paper quotes (Sec. V), and the moves end where b13 fired.
    assert rows["t1-s1"]["moves"] == rows["t1-s1"]["paper_moves"] == ["m_e", "m_e", "m_s", "m_s"]
    assert rows["t3-s1"]["moves"] == ["m_e", "m_e", "m_s", "m_n", "m_s", "m_s"]
    assert (
        rows["t1-s2"]["note"] and "docs/design.md" in rows["t1-s2"]["note"]
    )  # the citation moved into the repo
    assert all(r["note"] is None for r in res.rows if r["id"] != "t1-s2")
    assert res.ok and res.exit_status == 0 and res.results["failures"] == []


def test_the_correlation_is_pearson_r_over_the_recoverable_rows(table: tuple[Path, Any]) -> None:
    _, res = table
    used = [r for r in res.rows if r["paper_recoverable"]]
    ours = [r["recovery_time_s"] for r in used]
    paper = [r["paper_recovery_time_s"] for r in used]
    r = float(np.corrcoef(ours, paper)[0, 1])
    stats = res.results["correlation_stats"]
    assert res.results["correlation"] == pytest.approx(r, abs=5e-4)  # 3 digits
    assert stats["n"] == 9 and stats["rows"] == [x["id"] for x in used]
    wo = [x for x in used if x["id"] != "t1-s2"]
    r_wo = float(
        np.corrcoef([x["recovery_time_s"] for x in wo], [x["paper_recovery_time_s"] for x in wo])[
            0, 1
        ]
    )
    assert stats["without_t1_s2"]["pearson_r"] == pytest.approx(r_wo, abs=5e-4)
    assert -1 <= stats["spearman_rho"] <= 1


def test_a_second_run_into_the_same_directory_reuses_every_finished_run(
    table: tuple[Path, Any],
) -> None:
    out, first = table
    files = sorted((out / "runs").glob("*.json"))
    assert len(files) == 14
    stamps = {p.name: p.stat().st_mtime_ns for p in files}
    again = reproduce(out, jobs=1, progress=False, **FAST)
    assert (again.ran, again.reused) == (0, 14)
    assert {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*.json")} == stamps
    assert [r["recovery_time_s"] for r in again.rows] == [r["recovery_time_s"] for r in first.rows]
    # A lost (or never finished) run is the only one simulated again.
    victim = out / first.rows[4]["run_file"]
    victim.unlink()
    third = reproduce(out, jobs=1, progress=False, **FAST)
    assert (third.ran, third.reused) == (1, 13) and victim.exists()
    assert [r["reused"] for r in third.rows] == [i != 4 for i in range(14)]


def test_another_seed_is_another_run(tmp_path: Path) -> None:
    a = reproduce(tmp_path, trials=[1], seed=0, progress=False, **FAST)
    b = reproduce(tmp_path, trials=[1], seed=5, progress=False, **FAST)
    assert (a.ran, b.ran, b.reused) == (2, 2, 0)
    assert {r["key"] for r in a.rows}.isdisjoint({r["key"] for r in b.rows})
    assert len(list((tmp_path / "runs").glob("*.json"))) == 4
    with pytest.raises(ModelError, match="trial 7"):
        reproduce(tmp_path, trials=[7], progress=False, **FAST)
    with pytest.raises(ModelError, match="jobs=0"):
        reproduce(tmp_path, trials=[1], jobs=0, progress=False, **FAST)


# --- the exit status ---------------------------------------------------------------------------


def good_row(**changes: Any) -> dict[str, Any]:
    row = {
        "id": "t1-s1",
        "trial": 1,
        "paper_recoverable": True,
        "recoverable": True,
        "recovery_time_s": 40.0,
        "rejoined": True,
        "stalled": False,
        "violations": 0,
    }
    row.update(changes)
    return row


def stall_row(**changes: Any) -> dict[str, Any]:
    row = {
        "id": "t4-s3",
        "trial": 4,
        "paper_recoverable": False,
        "recoverable": False,
        "recovery_time_s": None,
        "rejoined": False,
        "stalled": True,
        "violations": 0,
    }
    row.update(changes)
    return row


def test_judge_fails_on_every_kind_of_problem() -> None:
    assert judge([good_row(), stall_row()]) == []
    assert judge([good_row(violations=2)]) == ["t1-s1: 2 violation(s)"]
    assert judge([good_row(recovery_time_s=None, rejoined=False)]) == [
        "t1-s1: did not re-enter the OR"
    ]
    assert "did not rejoin" in judge([good_row(rejoined=False)])[0]
    assert "did not stall" in judge([stall_row(stalled=False)])[0]
    assert "paper says the opposite" in judge([stall_row(recoverable=True)])[0]
    assert "paper says the opposite" in judge([good_row(recoverable=False)])[0]


def test_the_cli_exits_1_when_a_recoverable_row_does_not_recover(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # 30 simulated seconds are too few for either start cell of trial 1 (about 40 s).
    code = main(
        [
            "reproduce",
            "--backend",
            "kinematic",
            "--controller",
            "pid",
            "--trial",
            "1",
            "--max-time",
            "30",
            "--out",
            str(tmp_path),
            "--no-report",
            "--quiet",
        ]
    )
    out = capsys.readouterr().out
    assert code == 1
    assert "! t1-s1: did not re-enter the OR" in out
    data = json.loads((tmp_path / "results.json").read_text())
    assert data["ok"] is False and all(r["spec"]["max_time_s"] == 30.0 for r in data["rows"])


def test_the_cli_hands_results_to_the_report_renderer(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    calls: list[tuple[Path, dict[str, Any]]] = []

    def write_report(out_dir: Path, results: dict[str, Any]) -> list[Path]:
        calls.append((out_dir, results))
        return [out_dir / "report.html", out_dir / "report.md"]

    fake = types.ModuleType("swarmdes.report.build")
    fake.write_report = write_report  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "swarmdes.report.build", fake)
    code = main(
        [
            "reproduce",
            "--backend",
            "kinematic",
            "--controller",
            "pid",
            "--trial",
            "4",
            "--out",
            str(tmp_path),
            "--quiet",
        ]
    )
    out = capsys.readouterr().out
    assert code == 0
    ((out_dir, results),) = calls
    assert out_dir == tmp_path and [r["id"] for r in results["rows"]] == [
        f"t4-s{z}" for z in (1, 2, 3, 4, 5)
    ]
    assert results == json.loads((tmp_path / "results.json").read_text())
    assert str(tmp_path / "report.html") in out


def test_the_cli_writes_results_json_when_the_renderer_is_missing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "swarmdes.report.build", None)  # import -> ImportError
    code = main(
        [
            "reproduce",
            "--backend",
            "kinematic",
            "--controller",
            "pid",
            "--trial",
            "4",
            "--out",
            str(tmp_path),
            "--quiet",
        ]
    )
    err = capsys.readouterr().err
    assert code == 0 and (tmp_path / "results.json").is_file()
    assert "swarmdes: note: the report renderer is not available" in err


def test_cli_rejects_bad_jobs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["reproduce", "--jobs", "0", "--out", str(tmp_path)]) == 2
    assert "--jobs must be >= 1" in capsys.readouterr().err


# --- statistics and the progress bar -----------------------------------------------------------


def test_pearson_and_spearman() -> None:
    assert pearson([1, 2, 3], [2, 4, 6]) == pytest.approx(1.0)
    assert pearson([1, 2, 3], [3, 2, 1]) == pytest.approx(-1.0)
    assert pearson([1, 2, 3], [5, 5, 5]) is None and pearson([1], [2]) is None
    assert pearson([1, 2], [2, 1]) is None  # two points always give r = -1 or +1
    assert format_r(0.94296, 9) == "0.943 over 9 rows"
    assert format_r(None, 2).startswith("none over 2 rows (it needs 3")
    assert spearman([1, 2, 3, 4], [1, 4, 9, 16]) == pytest.approx(1.0)  # monotone, not linear
    r = pearson([1, 2, 3, 4], [1, 4, 9, 16])
    assert r is not None and 0.9 < r < 1.0
    assert spearman([1, 2, 2, 3], [1, 2, 3, 4]) == pytest.approx(0.9486833, abs=1e-6)


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_the_progress_bar_redraws_on_a_terminal_and_logs_each_run_elsewhere() -> None:
    now = [0.0]
    tty = _Tty()
    bar = TextProgress(
        "trial 1", total=2, stream=tty, width=10, min_interval=0.0, clock=lambda: now[0]
    )
    now[0] = 30.0
    bar.update(1, "1/2 runs")
    bar.log("t1-s1 34.0s")  # on a terminal the bar shows it
    now[0] = 65.0
    bar.finish("2/2 runs")
    text = tty.getvalue()
    assert "\rtrial 1 [#####-----]  50%  ETA 30s  1/2 runs" in text
    assert text.endswith("\rtrial 1 [##########] 100%  in 1m05s  2/2 runs\x1b[K\n")
    assert "t1-s1" not in text
    now[0] = 0.0
    log = io.StringIO()
    bar = TextProgress("trial 2", total=3, stream=log, width=10, clock=lambda: now[0])
    assert bar.eta() == "ETA --"
    now[0] = 10.0
    bar.update(1)
    bar.log("t2-s1 20.0s")
    now[0] = 20.0
    bar.update(2)
    bar.log("t2-s2 21.0s")
    bar.finish("3/3 runs")
    bar.finish("again")
    assert log.getvalue() == (
        "trial 2: t2-s1 20.0s  (1/3, ETA 20s)\n"
        "trial 2: t2-s2 21.0s  (2/3, ETA 10s)\n"
        "trial 2 [##########] 100%  in 20s  3/3 runs\n"
    )
    assert format_duration(3725) == "1h02m" and format_duration(59.6) == "1m00s"


def test_progress_reaches_stderr_per_trial(tmp_path: Path) -> None:
    stream = io.StringIO()
    reproduce(tmp_path, trials=[1, 4], progress=True, stream=stream, **FAST)
    lines = stream.getvalue().splitlines()
    # off a terminal: one line per finished run, then each trial's finished bar
    runs = [line for line in lines if ": t" in line]
    bars = [line for line in lines if " [" in line]
    assert len(runs) == 7 and len(bars) == 2 and len(lines) == 9
    assert runs[0].startswith("trial 1 {1,2}: t1-s") and "(1/2, ETA " in runs[0]
    assert bars[0].startswith("trial 1 {1,2} [") and "2/2 runs" in bars[0] and " in " in bars[0]
    assert bars[1].startswith("trial 4 {1,2,3,4,5} [") and "s5: stalled" in bars[1]


def test_one_trial_prints_no_correlation_over_two_rows(tmp_path: Path) -> None:
    res = reproduce(tmp_path, trials=[1], progress=False, **FAST)
    text = res.to_text()
    assert "Pearson r vs the paper: none over 2 rows (it needs 3: any 2 points give r = ±1)" in text
    assert "-1.0" not in text and res.results["correlation"] is None
