"""The simulator's speed goals, measured on whole mission runs in fresh processes.

Each row is one command a user types, ``swarmdes simulate --drones 10 --estimate 1,6,11
--start 11 --json --backend B --controller C``, run in a fresh interpreter so that every
start-up cost the command pays is in the figure: ``cpu_seconds`` is the process CPU time
of :func:`swarmdes.sim.hybrid.simulate` (building the supervisors, the plant and the
controller included) for ``sim_seconds`` simulated. The goals (docs/simulation.md, "Where
the time of a mission run goes"): kinematic + PID at least 500x real time, kinematic +
MPC at least 200x, PyBullet + MPC at most 5x the bare-physics floor per 240 Hz step, the
floor measured by the caller in the same run (:func:`swarmdes.bench.sim.physics_floor`).
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..sim.controllers.catalogue import CONTROL_RATE

__all__ = ["MISSION_ARGS", "GOALS", "STARTUP_RUN_S", "run_mission_goals", "format_goals"]

#: The mission command's arguments (after ``swarmdes simulate``).
MISSION_ARGS: tuple[str, ...] = (
    "--drones", "10", "--estimate", "1,6,11", "--start", "11", "--json",
)  # fmt: skip

#: (backend, controller) -> (kind, figure): "rtf" a least real-time factor, "floor" a
#: largest ratio of CPU per step to the bare-physics floor.
GOALS: dict[tuple[str, str], tuple[str, float]] = {
    ("kinematic", "pid"): ("rtf", 500.0),
    ("kinematic", "mpc"): ("rtf", 200.0),
    ("pybullet", "mpc"): ("floor", 5.0),
}


def _one(backend: str, controller: str, max_time: float | None = None) -> dict[str, Any]:
    """One fresh ``swarmdes simulate`` process; its figures (the saved run gives the
    controller's and the filter's shares)."""
    with tempfile.TemporaryDirectory() as tmp:
        saved = Path(tmp) / "run.json"
        cmd = [sys.executable, "-m", "swarmdes.cli", "simulate", *MISSION_ARGS]
        cmd += ["--backend", backend, "--controller", controller, "--out", str(saved)]
        if max_time is not None:
            cmd += ["--max-time", repr(max_time)]
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        # (exit 1: the run ended before the drone was back, as a start-up run does)
        if proc.returncode not in (0, 1) or not saved.exists():
            last = (proc.stderr.strip().splitlines() or ["no message"])[-1]
            raise RuntimeError(f"swarmdes simulate --backend {backend} failed: {last}")
        out = json.loads(proc.stdout)
        stats = json.loads(saved.read_text(encoding="utf-8")).get("backend_stats", {})
    avoidance = stats.get("avoidance", {})
    return {
        "sim_s": float(out["sim_seconds"]),
        "cpu_s": float(out["cpu_seconds"]),
        "controller_s": float(stats.get("controller", {}).get("cpu_time_total", 0.0)),
        "filter_qps": int(avoidance.get("solves", 0)),
        "filter_s": 1e-3
        * float(avoidance.get("mean_solve_ms", 0.0))
        * int(avoidance.get("solves", 0)),
    }


#: The simulated seconds of the start-up run: construction, the fault at t = 0 (the
#: lost drone's recovery) and a handful of steps.
STARTUP_RUN_S = 0.03


def run_mission_goals(
    floor_us: float | None,
    combos: Sequence[tuple[str, str]] = tuple(GOALS),
    repeat: int = 3,
) -> list[dict[str, Any]]:
    """Run each combination ``repeat`` times in fresh processes; return one row each:
    backend, controller, sim_s, cpu_s (best), cpu_s_median, us_per_step, rtf,
    floor_ratio (None without ``floor_us``), goal and met; and where the time goes:
    startup_s (the best of ``repeat`` runs of :data:`STARTUP_RUN_S` simulated seconds),
    controller_s (the controller's own ``cpu_time_total``; the MPC's solves), filter_qps
    and filter_s (the avoidance filter's QPs and their solve time) of the best run."""
    rows = []
    for backend, controller in combos:
        runs = [_one(backend, controller) for _ in range(repeat)]
        startup = min(_one(backend, controller, STARTUP_RUN_S)["cpu_s"] for _ in range(repeat))
        best = min(runs, key=lambda r: r["cpu_s"])
        steps = best["sim_s"] * CONTROL_RATE
        us = 1e6 * best["cpu_s"] / steps
        rtf = best["sim_s"] / max(best["cpu_s"], 1e-9)
        ratio = us / floor_us if floor_us else None
        kind, figure = GOALS.get((backend, controller), ("rtf", 0.0))
        if kind == "rtf":
            met: bool | None = rtf >= figure
            goal = f">= {figure:g}x real time"
        else:
            met = None if ratio is None else ratio <= figure
            goal = f"<= {figure:g}x floor"
        rows.append(
            {
                "backend": backend,
                "controller": controller,
                "sim_s": best["sim_s"],
                "cpu_s": best["cpu_s"],
                "cpu_s_median": statistics.median(r["cpu_s"] for r in runs),
                "us_per_step": us,
                "rtf": rtf,
                "floor_ratio": ratio,
                "goal": goal,
                "met": met,
                "startup_s": startup,
                "controller_s": best["controller_s"],
                "filter_qps": best["filter_qps"],
                "filter_s": best["filter_s"],
            }
        )
    return rows


def format_goals(rows: Sequence[dict[str, Any]], floor_us: float | None) -> str:
    """The rows as a text table, with the floor they are measured against."""
    floor = f"{floor_us:.1f} us/step" if floor_us else "not measured"
    lines = [
        f"whole mission runs, fresh process each: swarmdes simulate {' '.join(MISSION_ARGS)}",
        f"(bare-physics floor of this run: {floor})",
        f"{'backend':<10} {'controller':<10} {'sim s':>6} {'cpu s':>7} {'median':>7} "
        f"{'us/step':>8} {'RTF':>8} {'x floor':>8} {'start-up':>8} {'control':>7} "
        f"{'filter QPs':>12}  goal",
    ]
    for r in rows:
        ratio = f"{r['floor_ratio']:>7.1f}x" if r["floor_ratio"] is not None else f"{'-':>8}"
        verdict = {True: "met", False: "NOT met", None: "no floor"}[r["met"]]
        lines.append(
            f"{r['backend']:<10} {r['controller']:<10} {r['sim_s']:>6.1f} {r['cpu_s']:>7.3f} "
            f"{r['cpu_s_median']:>7.3f} {r['us_per_step']:>8.1f} {r['rtf']:>7.1f}x {ratio} "
            f"{1e3 * r['startup_s']:>6.1f}ms {1e3 * r['controller_s']:>5.1f}ms "
            f"{r['filter_qps']:>4} {1e3 * r['filter_s']:>5.1f}ms  {r['goal']}: {verdict}"
        )
    return "\n".join(lines)
