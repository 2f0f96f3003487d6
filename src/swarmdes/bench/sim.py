"""Real-time factor of the continuous layer: backend x controller x swarm size.

Scenario (the paper's patrol in miniature): drones on a 0.6 m grid at 1 m
altitude, each flying the corners of its own 1 m square, a new corner every 2.5 s --
so every run mixes constrained transits (speed and acceleration limits active) with
holds. The control loop runs at 240 Hz, advanced five steps at a time (from one 48 Hz
sensing instant to the next, as the hybrid loop advances it); the MPC at its default 48 Hz.

Real-time factor = simulated seconds / process CPU seconds of the stepping loop
(``time.process_time``; construction excluded, reported separately). BLAS threads are
pinned to one so that the figure is single-core.

The same run first measures the bare-physics floor: N identical single-link bodies
(our Crazyflie URDF) stepped at 240 Hz by PyBullet with one ``applyExternalForce``
each per step and nothing else. Every row is then given as CPU microseconds per
240 Hz step, real-time factor and ratio to the floor of the same N, best and median
of ``repeat`` runs, so that figures from a loaded machine can still be compared.

Run: ``swarmdes bench sim`` or ``python -m swarmdes.bench.sim [--seconds 30] [--drones 1 10]``.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402 - after pinning BLAS threads
import math  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from collections.abc import Sequence  # noqa: E402
from typing import Any  # noqa: E402

__all__ = ["run_sim_benchmark", "run_lost_benchmark", "physics_floor", "format_table", "main"]

_CORNERS = ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.0, 1.0, 0.0), (0.0, 1.0, 0.0))
_LEG = 2.5  # s per corner
#: Steps per Backend.advance call: the 240 Hz steps between two 48 Hz sensing instants.
_SENSE_STEPS = 5


def _start_positions(n: int) -> Any:
    import numpy as np

    side = max(1, math.ceil(math.sqrt(n)))
    idx = np.arange(n)
    return np.stack([0.6 * (idx % side), 0.6 * (idx // side), np.ones(n)], axis=1)


def _run_one(
    backend: str, controller: str, n: int, seconds: float, mpc: Any = None
) -> dict[str, Any]:
    import numpy as np

    from ..sim.backends import make_backend

    t0 = time.process_time()
    sim = make_backend(backend, n, controller, mpc=mpc)
    build = time.process_time() - t0
    try:
        start = _start_positions(n)
        sim.reset(start)
        corners = [start + np.array(c) for c in _CORNERS]
        steps = int(round(seconds / sim.dt))
        per_leg = int(round(_LEG / sim.dt))
        advance = sim.advance
        w0, c0 = time.perf_counter(), time.process_time()
        k = 0
        while k < steps:  # as the hybrid loop steps: up to each 48 Hz sensing instant
            n_k = min(_SENSE_STEPS, steps - k, per_leg - k % per_leg)
            state = advance(corners[(k // per_leg + 1) % 4], n_k)
            k += n_k
        cpu = time.process_time() - c0
        wall = time.perf_counter() - w0
        target = corners[((steps - 1) // per_leg + 1) % 4]
        final_err = float(np.max(np.linalg.norm(state.positions - target, axis=1)))
        ctl = sim.stats()["controller"]
        solve_times = list(getattr(sim.controller, "solve_times", []))
    finally:
        sim.close()
    row: dict[str, Any] = {
        "backend": backend,
        "controller": controller,
        "drones": n,
        "sim_s": seconds,
        "cpu_s": cpu,
        "wall_s": wall,
        "rtf": seconds / cpu if cpu > 0 else math.inf,
        "us_per_step": 1e6 * cpu / steps,
        "build_s": build,
        "final_err_m": final_err,
    }
    if controller == "mpc":
        row["mpc_solver"] = ctl.get("solver", ctl["config"]["solver"])
        row["mpc_rate_hz"] = ctl["config"]["rate"]
        row["mpc_solves"] = ctl["n_solves"]
        row["mpc_qp_share"] = ctl["n_qp_solves"] / max(ctl["n_solves"], 1)
        row["mpc_ms_mean"] = 1e3 * ctl["cpu_time_mean"]
        row["mpc_ms_p99"] = 1e3 * float(np.percentile(solve_times, 99))
        row["mpc_ms_max"] = 1e3 * ctl["cpu_time_max"]
    return row


def physics_floor(n: int, seconds: float) -> float:
    """CPU microseconds per 240 Hz step of bare PyBullet: ``n`` single-link bodies (our
    Crazyflie URDF), one ``applyExternalForce`` each (the hover thrust) per step."""
    import pybullet as p

    from ..sim.crazyflie import CrazyflieParams, write_urdf

    prm = CrazyflieParams()
    cid = p.connect(p.DIRECT)
    try:
        p.setGravity(0.0, 0.0, -prm.gravity, physicsClientId=cid)
        p.setTimeStep(1.0 / 240.0, physicsClientId=cid)
        # The backend's world: a ground plane and the drones.
        p.createMultiBody(
            0.0, p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid), physicsClientId=cid
        )
        urdf = str(write_urdf(prm))
        bodies = []
        for i in range(n):
            b = p.loadURDF(
                urdf, [0.5 * i, 0.0, 1.0], flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=cid
            )
            p.changeDynamics(b, -1, linearDamping=0.0, angularDamping=0.0, physicsClientId=cid)
            bodies.append(b)
        force, where, link = [0.0, 0.0, prm.weight], [0.0, 0.0, 0.0], p.LINK_FRAME
        apply_force, step = p.applyExternalForce, p.stepSimulation
        steps = int(round(seconds * 240.0))
        c0 = time.process_time()
        for _ in range(steps):
            for b in bodies:
                apply_force(b, -1, force, where, link, cid)
            step(cid)
        return 1e6 * (time.process_time() - c0) / steps
    finally:
        p.disconnect(physicsClientId=cid)


def format_table(
    rows: Sequence[dict[str, Any]], floors: dict[int, tuple[float, float]] | None = None
) -> str:
    """The benchmark rows as a fixed-width text table (``floors``: N -> best, median us)."""
    head = (
        f"{'backend':<10} {'controller':<17} {'N':>3} {'us/step':>8} {'median':>8} "
        f"{'RTF':>8} {'median':>8} {'x floor':>7} {'median':>7} "
        f"{'MPC ms/solve mean/p99/max':>27} {'QP share':>8} {'final err m':>11}"
    )
    lines = [head, "-" * len(head)]
    for n, (best, med) in sorted((floors or {}).items()):
        rtf, rtf_m = 1e6 / 240.0 / best, 1e6 / 240.0 / med
        lines.append(
            f"{'floor':<10} {'bare stepSimulation':<17} {n:>3} {best:>8.1f} {med:>8.1f} "
            f"{rtf:>7.1f}x {rtf_m:>7.1f}x {1.0:>6.1f}x {1.0:>6.1f}x {'-':>27} {'-':>8} {'-':>11}"
        )
    for r in rows:
        if r["controller"] == "mpc":
            name = f"mpc {r['mpc_solver']} {r['mpc_rate_hz']:g}Hz"
            mpc = f"{r['mpc_ms_mean']:.3f} / {r['mpc_ms_p99']:.2f} / {r['mpc_ms_max']:.2f}"
            share = f"{100 * r['mpc_qp_share']:.0f} %"
        else:
            name, mpc, share = r["controller"], "-", "-"
        floor = (floors or {}).get(r["drones"])
        us_med = r.get("us_per_step_median", r["us_per_step"])
        if floor:
            ratio = f"{r['us_per_step'] / floor[0]:>6.1f}x {us_med / floor[1]:>6.1f}x"
        else:
            ratio = f"{'-':>7} {'-':>7}"
        lines.append(
            f"{r['backend']:<10} {name:<17} {r['drones']:>3} {r['us_per_step']:>8.1f} "
            f"{us_med:>8.1f} {r['rtf']:>7.1f}x {r.get('rtf_median', r['rtf']):>7.1f}x "
            f"{ratio} {mpc:>27} {share:>8} {r['final_err_m']:>11.4f}"
        )
    return "\n".join(lines)


def run_sim_benchmark(
    seconds: float = 30.0,
    drones: Sequence[int] = (1, 10),
    backends: Sequence[str] = ("kinematic", "pybullet"),
    controllers: Sequence[str] = ("mpc", "pid"),
    *,
    mpc_solver: str = "auto",
    mpc_rate: float = 48.0,
    repeat: int = 3,
    print_table: bool = True,
    lost: bool = True,
) -> list[dict[str, Any]]:
    """Run every combination, print the table (unless ``print_table=False``), return the rows.

    Each row: backend, controller, drones, sim_s, cpu_s, wall_s, rtf (real-time factor),
    us_per_step, build_s, final_err_m, and for MPC mpc_solver, mpc_rate_hz, mpc_solves,
    mpc_qp_share (fraction of solves that needed the QP solver), mpc_ms_mean /
    mpc_ms_p99 / mpc_ms_max (CPU ms per solve for the whole swarm).

    Each combination runs ``repeat`` times; the row is the run with the least CPU time
    (as ``timeit`` reports its best: slower repeats measure the machine's other load,
    and on this VM the CPU speed varies by tens of percent between runs), and
    ``rtf_median`` is the median real-time factor over the repeats. With ``lost``
    (and PyBullet and MPC among the combinations) the same run then prints
    :func:`run_lost_benchmark`: whole mission runs with 1 and with 4 drones lost, and
    :func:`~.sim_goals.run_mission_goals`: the mission command in fresh processes
    against the speed goals and this run's 10-drone floor.
    """
    from ..sim.controllers import MPCConfig

    mpc = MPCConfig(solver=mpc_solver, rate=mpc_rate)
    if repeat < 1:
        raise ValueError(f"repeat must be >= 1, got {repeat}")
    floors: dict[int, tuple[float, float]] = {}
    if "pybullet" in backends:
        for n in drones:
            runs_us = [physics_floor(n, seconds) for _ in range(repeat)]
            floors[n] = (min(runs_us), statistics.median(runs_us))
    rows = []
    for b in backends:
        for c in controllers:
            for n in drones:
                runs = [
                    _run_one(b, c, n, seconds, mpc if c == "mpc" else None) for _ in range(repeat)
                ]
                best = min(runs, key=lambda r: r["cpu_s"])
                best["repeats"] = repeat
                best["rtf_median"] = statistics.median(r["rtf"] for r in runs)
                best["us_per_step_median"] = statistics.median(r["us_per_step"] for r in runs)
                if n in floors:
                    best["floor_us_per_step"] = floors[n][0]
                    best["floor_us_per_step_median"] = floors[n][1]
                    best["floor_ratio"] = best["us_per_step"] / floors[n][0]
                    best["floor_ratio_median"] = best["us_per_step_median"] / floors[n][1]
                rows.append(best)
    if print_table:
        print(format_table(rows, floors))
        print(
            "us/step = process CPU us per 240 Hz step (time.process_time); RTF = simulated s "
            "/ CPU s; x floor = us/step over the bare-physics floor of the same N measured "
            f"in this run. MPC {mpc_rate:g} Hz, horizon {mpc.horizon}, solver "
            f"{mpc_solver!r}. Steps run as the hybrid loop runs them, 5 per advance call. "
            f"Best of {repeat} runs, then their median."
        )
    if lost and "pybullet" in backends and "mpc" in controllers:
        print()
        run_lost_benchmark(seconds, "pybullet", "mpc", print_table=print_table)
        # the issue's goals, on the mission command itself, against this run's floor
        from .sim_goals import format_goals, run_mission_goals

        if print_table:  # (nine fresh processes: only when someone reads them)
            floor = floors[10][0] if 10 in floors else physics_floor(10, seconds)
            print()
            print(format_goals(run_mission_goals(floor, repeat=repeat), floor))
    return rows


#: The mission runs of :func:`run_lost_benchmark`: one lost drone, and four at once
#: (two recoverable, crossing paths from zone 1, one from zone 11, one not recoverable).
LOSSES: dict[int, tuple[str, ...]] = {
    1: ("1,2:1",),
    4: ("1,2:1", "1,2:2", "1,6,11:11", "1,2,3,4,5:4"),
}


def run_lost_benchmark(
    seconds: float = 30.0,
    backend: str = "pybullet",
    controller: str = "mpc",
    counts: Sequence[int] = (1, 4),
    repeat: int = 1,
    print_table: bool = True,
) -> list[dict[str, Any]]:
    """Whole hybrid mission runs of 10 drones with 1 and with 4 lost, avoidance on.

    Real-time factor = simulated s / process CPU s of :func:`swarmdes.sim.simulate`,
    start-up included (the nominal supervisor is synthesized once per process, before
    the first row). Each row: lost, sim_s, cpu_s, rtf, filter QPs
    solved, separation violations and the least separation ratio.
    """
    from ..mission.grid import MapSpec
    from ..sim.hybrid import simulate
    from ..sim.losses import parse_loss
    from ..sim.scenario import ScenarioSpec
    from ..sim.swarm import supervisor_stack_of

    supervisor_stack_of(MapSpec(), "wait")  # synthesized once per process: not in a row
    rows = []
    for k in counts:
        runs = []
        for _ in range(repeat):
            spec = ScenarioSpec(
                name=f"bench-{k}-lost",
                losses=tuple(parse_loss(x) for x in LOSSES[k]),
                backend=backend,
                controller=controller,
                max_time_s=seconds,
            )
            res = simulate(spec)
            av = res.backend_stats.get("avoidance", {})
            runs.append(
                {
                    "lost": k,
                    "sim_s": res.sim_seconds,
                    "cpu_s": res.cpu_seconds,
                    "rtf": res.sim_seconds / max(res.cpu_seconds, 1e-9),
                    "filter_qps": av.get("solves", 0),
                    "separation_violations": res.separation_violations,
                    "min_ratio": res.min_separation_ratio,
                }
            )
        rows.append(min(runs, key=lambda r: r["cpu_s"]))
    if print_table:
        print(f"mission runs: {backend}/{controller}, 10 drones, avoidance on, {seconds:g} s")
        print(
            f"{'lost':>4} {'sim s':>6} {'cpu s':>7} {'RTF':>7} {'filter QPs':>10} "
            f"{'breaches':>8} {'min ratio':>9}"
        )
        for r in rows:
            print(
                f"{r['lost']:>4} {r['sim_s']:>6.1f} {r['cpu_s']:>7.2f} {r['rtf']:>6.1f}x "
                f"{r['filter_qps']:>10} {r['separation_violations']:>8} {r['min_ratio']:>9.3f}"
            )
        if len(rows) >= 2:
            print(
                f"{rows[-1]['lost']} lost keep {rows[-1]['rtf'] / rows[0]['rtf']:.0%} of the "
                f"{rows[0]['lost']}-lost real-time factor"
            )
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=30.0, help="simulated seconds per run")
    parser.add_argument("--drones", type=int, nargs="+", default=[1, 10])
    parser.add_argument("--backends", nargs="+", default=["kinematic", "pybullet"])
    parser.add_argument("--controllers", nargs="+", default=["mpc", "pid"])
    parser.add_argument(
        "--solver",
        default="auto",
        help="the MPC's QP solver (MPCConfig.solver: auto, daqp, or a CasADi conic plugin)",
    )
    parser.add_argument("--mpc-rate", type=float, default=48.0, help="MPC rate in Hz")
    parser.add_argument("--repeat", type=int, default=3, help="runs per combination")
    args = parser.parse_args(argv)
    run_sim_benchmark(
        args.seconds,
        args.drones,
        args.backends,
        args.controllers,
        mpc_solver=args.solver,
        mpc_rate=args.mpc_rate,
        repeat=args.repeat,
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
