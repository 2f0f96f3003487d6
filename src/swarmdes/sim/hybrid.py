"""The hybrid loop: supervisors decide, the plant's low-level behaviour flies.

One run of the paper's experiment (Sec. IV-C; docs/design.md, the continuous layer):
``drones`` drones start spread over OR sub-zone A and patrol A -> B -> C -> D; at
t = 0 a drone chosen with the seed is lost and relocated to the scenario's start
cell. Its primary recovery supervisor is computed from the estimate (RBTS); the
drone's plant part roams, searches for borders, waits at a border for the supervisor, crosses or
returns, and emits events that are *sensed from positions* (:mod:`.geometry`), never
scripted. On ``b<OR>`` it switches to the regroup supervisor, and on ``swarm_near``
back to nominal patrol. A run monitor records every entry into an unsafe zone or the
NFZ and every event that occurred while the drone's supervisor had it disabled.

The plant's discrete state is advanced with the mission's own automata (G_M, G_E,
G_D), so the continuous layer cannot drift away from the DES model.

The parts: :mod:`.swarm` (the drones' supervisor stacks and the swarm's patrol),
:mod:`.lost` (the lost drone), :mod:`.record` (the :class:`RunResult` this returns,
NumPy-free); here only the loop that steps them.
"""

from __future__ import annotations

import time
from typing import Any

from ..foundation.extras import missing_extra
from ..foundation.memory import collector_paused
from ..mission.supervisors import PATROL_ORDER
from .avoidance import Avoidance
from .lost import LostDroneAgent
from .monitor import SeparationMonitor
from .record import LostOutcome, RunResult
from .scenario import ScenarioSpec
from .separation import Ellipsoid
from .swarm import SwarmRun

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover
    raise missing_extra("numpy", "sim") from _exc

__all__ = ["simulate", "RELOCATION_CLEARANCE"]

#: The least separation ratio a relocated lost drone keeps from every other drone when
#: a spot of its start cell allows it (2: twice the ellipsoid, room for the avoidance
#: filter to act on a drone flying toward it).
RELOCATION_CLEARANCE = 2.0


def simulate(spec: ScenarioSpec, progress: Any = None) -> RunResult:
    """Run one trial; ``progress(sim_time, max_time)`` is called about once a second.

    All drones patrol nominally until a loss's fault time; at it, that drone leaves the
    swarm, is relocated to its start cell and computes its own primary supervisor from
    its own estimate (it hovers meanwhile). Several drones may be lost, at the same or
    at different times (docs/multi.md). The run ends once every lost drone is back in
    its slot, has stalled for ``stall_time_s`` or (abandoned by a relaxed supervisor,
    docs/relaxed.md) has left the grid, or at ``max_time_s``.
    """
    # The run's objects are freed by reference counting; the cyclic collector would only
    # walk them again and again (a 252 s Table I run with it paused leaves some 2,600
    # cyclic objects, all from start-up), so it is paused for the run.
    with collector_paused():
        return _simulate(spec, progress)


def _simulate(spec: ScenarioSpec, progress: Any) -> RunResult:
    cpu0 = time.process_time()
    run = SwarmRun(spec)
    losses = spec.loss_list()
    agents = [
        LostDroneAgent(run, run.drones[i], loss)
        for i, loss in zip(run.lost_ids, losses, strict=True)
    ]
    geo = run.geo
    init = np.zeros((spec.drones, 3))
    init[:, 2] = spec.altitude_m
    for i in range(spec.drones):
        init[i, :2] = run.slot_position(i, PATROL_ORDER[run.waypoint])
        run.setpoints[i, :2] = init[i, :2]
    backend = run.backend
    several = len(agents) > 1
    avoidance = Avoidance(run, agents) if spec.avoidance else None
    if avoidance is not None:
        backend.controller.acceleration_filter = avoidance

    # Where a relocated drone may be put in its start cell, when several are lost: its
    # own formation offset first, then a lattice over the middle of the cell (well
    # inside the border-sensing distance, so the relocation senses nothing).
    half = 0.3 * spec.zone_size_m
    ticks = np.linspace(-half, half, 9)
    lattice = np.array([(dx, dy) for dx in ticks for dy in ticks])
    weights = Ellipsoid(spec.separation_horizontal_m, spec.separation_vertical_m).inverse_squares

    def relocation(agent: LostDroneAgent, positions: Any) -> Any:
        # One lost drone goes to the cell's centre, as in the paper. Several may share
        # a start cell, and another lost drone may already be flying there: the
        # relocation must not put a drone inside another's separation ellipsoid (no
        # filter can undo a breach made by teleporting). So it takes the first spot
        # clear by RELOCATION_CLEARANCE, or else the clearest one.
        x, y = geo.centre(agent.loss.start)
        z = run.transit_altitude
        if not several:
            return np.array([x, y, z])
        spots = np.add(np.vstack([run.offsets[agent.i], lattice]), (x, y))
        spots = np.column_stack([spots, np.full(len(spots), z)])
        others = np.delete(positions, agent.i, axis=0)
        d = spots[:, None, :] - others[None, :, :]
        least = np.sqrt(np.einsum("kjd,d,kjd->kj", d, weights, d)).min(axis=1)
        clear = np.flatnonzero(least >= RELOCATION_CLEARANCE)
        return spots[clear[0] if clear.size else int(np.argmax(least))]

    for agent in agents:
        if agent.loss.fault_time_s == 0.0:
            init[agent.i] = relocation(agent, init)
    state = backend.reset(init)
    run.start_patrol(0.0)

    def fault(agent: LostDroneAgent, t: float) -> Any:
        # The fault: the drone leaves the swarm and is relocated to its start cell.
        run.members.remove(agent.i)
        run.drones[agent.i].pending_move = None
        where = relocation(agent, state.positions)
        run.setpoints[agent.i] = where
        agent.fault(t)
        # It roams to its start cell's centre first (where it already is when alone).
        run.set_target(agent.i, agent.target)
        return backend.relocate(agent.i, where)

    dt = backend.dt
    sense_every = max(1, round(1.0 / (spec.sense_rate_hz * dt)))
    sample_every = max(1, round(1.0 / (spec.sample_rate_hz * dt)))
    max_steps = int(round(spec.max_time_s / dt))
    settle_steps = int(round(2.0 / dt))
    times: list[float] = []
    samples: list[Any] = []  # the sampled (N, 3) arrays, rounded once at the end
    monitor = SeparationMonitor(run, spec)
    done_step: dict[int, int] = {}
    last_progress = 0.0
    k = 0
    try:
        while k <= max_steps and not run.done:
            pos = state.positions
            if k % sample_every == 0:
                times.append(round(k * dt, 6))
                samples.append(pos.copy())
            if k % sense_every == 0:
                t = k * dt
                for agent in agents:
                    if not agent.faulted and t >= agent.loss.fault_time_s:
                        state = fault(agent, t)
                pos = state.positions
                monitor.check(t, pos)
                for agent in agents:
                    if agent.faulted:
                        agent.tick(t, float(pos[agent.i, 0]), float(pos[agent.i, 1]))
                run.patrol(t, pos)
                if avoidance is not None:
                    avoidance.refresh()
                for agent in agents:
                    if agent.i in done_step or not agent.faulted:
                        continue
                    stall_over = t >= agent.loss.fault_time_s + spec.stall_time_s
                    stalled = agent.drone.mode == "STALL" and stall_over
                    if agent.i in run.joined or stalled or agent.gone:
                        done_step[agent.i] = k
                if len(done_step) == len(agents):
                    # Every lost drone is home (give the last one 2 s to settle) or stalled.
                    last = max(done_step.values())
                    settled = all(
                        agent.i not in run.joined or k - done_step[agent.i] >= settle_steps
                        for agent in agents
                    )
                    if settled or k - last >= settle_steps:
                        break
                if progress is not None and t - last_progress >= 1.0:
                    progress(t, spec.max_time_s)
                    last_progress = t
            # Nothing the discrete layer owns changes before the next sensing or
            # sampling instant: the steps up to it run at once (compiled where the
            # backend can, Backend.advance).
            upto = min(
                k + sense_every - k % sense_every,
                k + sample_every - k % sample_every,
                max_steps + 1,
            )
            state = backend.advance(run.setpoints, upto - k)
            k = upto
        stats = backend.stats()
        if avoidance is not None:
            stats["avoidance"] = avoidance.stats()
    finally:
        backend.close()
    final = state.positions
    # rounding the stacked samples is element for element the rounding of each
    positions: list[list[list[float]]] = np.round(np.stack(samples), 3).tolist() if samples else []
    outcomes = [
        _outcome(run, agent, (float(final[agent.i, 0]), float(final[agent.i, 1])))
        for agent in agents
    ]
    first = outcomes[0]
    return RunResult(
        spec=spec,
        lost_drone=first.drone,
        recoverable=first.recoverable,
        reason=first.reason,
        stalled=first.stalled,
        rejoined=first.rejoined,
        moves=list(first.moves),
        events=run.events,
        violations=run.violations,
        times=times,
        positions=positions,
        t_leave_s=first.t_leave_s,
        t_reentry_s=first.t_reentry_s,
        t_rejoin_s=first.t_rejoin_s,
        min_separation_m=monitor.min_distance,
        sim_seconds=k * dt,
        cpu_seconds=time.process_time() - cpu0,
        backend_stats=_jsonable(stats),
        lost=outcomes,
        min_separation_ratio=monitor.min_ratio,
        expected=run.expected,
    )


def _fate(run: SwarmRun, agent: LostDroneAgent, xy: tuple[float, float]) -> str:
    """Where a relaxed drone went: rejoined, left the grid, or the zone it ended in."""
    if agent.t_rejoin is not None:
        return "rejoined"
    zone = run.geo.zone_at(*xy)
    if agent.gone or zone is None:
        return "left the grid"
    if agent.drone.mode == "STALL":
        return f"stalled in zone {zone}"
    return f"was in zone {zone} ({agent.drone.mode}) when the run ended"


def _outcome(run: SwarmRun, agent: LostDroneAgent, xy: tuple[float, float]) -> LostOutcome:
    rec = agent.recovery
    loss = agent.loss
    reason: str | None
    if agent.i in run.plan_failures:
        recoverable, reason = False, run.plan_failures[agent.i]
    elif rec is None:  # its fault time was never reached
        recoverable, reason = False, "the run ended before this drone's fault"
    else:
        recoverable, reason = rec.recoverable, rec.reason
    return LostOutcome(
        drone=agent.i,
        estimate=tuple(loss.estimate),
        start=loss.start,
        fault_time_s=loss.fault_time_s,
        recoverable=recoverable,
        reason=reason,
        moves=tuple(agent.moves),
        t_leave_s=agent.t_leave,
        t_reentry_s=agent.t_reentry,
        t_rejoin_s=agent.t_rejoin,
        rejoined=agent.t_rejoin is not None,
        # Stalled safely: it stopped, and nothing unsafe happened to it on the way.
        stalled=agent.drone.mode == "STALL"
        and not any(
            v.drone == agent.i for v in (*run.violations, *run.expected) if v.kind != "separation"
        ),
        compute_ms=run.compute_s.get(agent.i, 0.0) * 1000.0,
        **_relaxed_fields(run, agent, xy),
    )


def _relaxed_fields(run: SwarmRun, agent: LostDroneAgent, xy: tuple[float, float]) -> Any:
    rel = agent.relaxed
    if rel is None:
        return {}
    return {
        "relaxed": rel.mode,
        "saved": not agent.abandoned,
        "saved_zones": rel.saved_zones,
        "stall_reason": agent.drone.ctrl.stall_reason,
        "fate": _fate(run, agent, xy),
    }


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (int, float, str, bool)) or obj is None:
        return obj
    try:
        return float(obj)
    except (TypeError, ValueError):
        return str(obj)
