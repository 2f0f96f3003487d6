"""Expansion of a campaign: the cross product of its axes, one validated spec per run.

The order is fixed (map, estimate, start, lost drone, fault time, seed, backend,
controller, then the other fields in name order). A ``start`` zone list keeps, for
each estimate, the listed zones inside it. Each run is keyed by
:func:`~swarmdes.experiments.store.spec_key`; two runs of one campaign with the same
key are refused.

With ``lost_count`` (several lost drones, :mod:`.campaign_spec`) the order is map,
draw, lost count, seed, backend, controller, then the other fields (draw outermost,
so that a campaign stopped early has runs of every k); the campaign's
estimates are the pool each loss draws from (:func:`~.estimates.draw_losses`, with
``random.Random`` seeded by the campaign seed, the map name, k and the draw index, so
a draw is the same for every seed, backend and controller of the run).

Expansion runs under a budget (docs/limits.md): ``campaign.max_runs`` is checked before
a single run spec is built (from the number of estimates and the product of the other
axes), ``sweep.estimate_count`` may not ask for more estimates than ``max_runs``
allows, and the whole expansion stops after ``max_seconds`` (default
:data:`EXPANSION_MAX_SECONDS`). Each limit answers "too large" with the figures reached.
"""

from __future__ import annotations

import itertools
import math
import random
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any

from ..des.errors import ModelError
from ..foundation.validation import counted, shown
from ..mission.grid import MapSpec
from .campaign_spec import CampaignSpec
from .estimates import draw_losses, generate_estimate
from .store import spec_key

__all__ = ["CampaignRun", "expand", "EXPANSION_MAX_SECONDS"]

#: Seconds an expansion may take before it is refused as too large (``expand``'s
#: ``max_seconds`` raises it; ``None`` lifts it).
EXPANSION_MAX_SECONDS = 60.0


class _Deadline:
    """The seconds budget of one expansion, read every few calls."""

    def __init__(self, src: str, max_seconds: float | None) -> None:
        self.src = src
        self.max_seconds = max_seconds
        self.t0 = time.perf_counter()
        self.calls = 0

    def check(self, what: str, count: int) -> None:
        self.calls += 1
        if self.max_seconds is None or (self.calls != 1 and self.calls % 256):
            return
        spent = time.perf_counter() - self.t0
        if spent > self.max_seconds:
            raise ModelError(
                f"{self.src}: the campaign is too large to expand: {count} {what} after "
                f"{spent:.1f} seconds, past the budget of {self.max_seconds:g} seconds"
            )


@dataclass(frozen=True)
class CampaignRun:
    """One run of an expanded campaign: its index, key, spec and axis values."""

    index: int
    key: str
    spec: Any  # ScenarioSpec
    axes: dict[str, Any]

    def payload(self, campaign: str) -> dict[str, Any]:
        """What a worker needs (plain data: it crosses process and machine borders)."""
        return {
            "campaign": campaign,
            "idx": self.index,
            "key": self.key,
            "name": self.spec.name,
            "spec": self.spec.to_dict(),
            "axes": self.axes,
        }


class _Runs:
    """The runs of one expansion as they are built: the run budget, the seconds budget
    and the keys seen (both expansions build each run through these three steps)."""

    def __init__(self, spec: CampaignSpec, deadline: _Deadline) -> None:
        self.spec = spec
        self.deadline = deadline
        self.runs: list[CampaignRun] = []
        self.keys: dict[str, int] = {}

    def next_index(self, what: str) -> int:
        """The index of the next run, refused past ``campaign.max_runs`` or the deadline."""
        idx = len(self.runs)
        self.deadline.check(what, idx)
        if idx >= self.spec.max_runs:
            raise ModelError(
                f"{self.spec.source}: the campaign expands to more than "
                f"campaign.max_runs = {counted(self.spec.max_runs, 'run')}"
            )
        return idx

    def build(self, changes: Mapping[str, Any], where: str) -> Any:
        """The base spec with ``changes``; an invalid one is named by ``where``."""
        from ..sim.scenario import ScenarioSpec

        src = self.spec.source
        try:
            return ScenarioSpec(**{**_shallow(self.spec.base), **changes})
        except ModelError as err:
            raise ModelError(f"{src}: {where}: {str(err).split(': ', 1)[-1]}") from None
        except TypeError as err:
            raise ModelError(f"{src}: sweep: {err}") from None

    def add(self, run_spec: Any, axes: dict[str, Any], described: str) -> None:
        """Keep the run, refusing a second run of the same scenario."""
        idx = len(self.runs)
        key = spec_key(run_spec)
        if key in self.keys:
            raise ModelError(
                f"{self.spec.source}: sweep: runs {self.keys[key]} and {idx} are the same "
                f"scenario ({described})"
            )
        self.keys[key] = idx
        self.runs.append(CampaignRun(idx, key, run_spec, axes))


def expand(
    spec: CampaignSpec, max_seconds: float | None = EXPANSION_MAX_SECONDS
) -> list[CampaignRun]:
    """Every run of the campaign, in its fixed order, each spec built (so validated).

    Refuses (:class:`ModelError`, "too large" with the figures) a campaign of more
    than ``campaign.max_runs`` runs before building any, and one whose expansion takes
    more than ``max_seconds``.
    """

    deadline = _Deadline(spec.source, max_seconds)
    if spec.lost_counts:
        return _expand_losses(spec, deadline)
    src = spec.source
    maps = list(spec.maps) or [spec.base.map]
    lost = list(spec.lost_drones) or [spec.base.lost_drone]
    faults: list[float | None] = list(spec.fault_times_s) or [None]
    seeds = list(spec.seeds) or [spec.base.seed]
    backends = list(spec.backends) or [spec.base.backend]
    controllers = list(spec.controllers) or [spec.base.controller]
    other_keys = [k for k, _ in spec.sweep]
    other_values = list(itertools.product(*(v for _, v in spec.sweep))) or [()]
    drones_swept = "drones" in other_keys
    for d in lost:
        if d is not None and not drones_swept and d >= spec.base.drones:
            raise ModelError(
                f"{src}: sweep.lost_drone: {d} is out of 0..{spec.base.drones - 1} "
                f"(drones = {spec.base.drones})"
            )
    sizes: list[Sequence[object]] = [lost, faults, seeds, backends, controllers, other_values]
    per_start = math.prod(len(a) for a in sizes)
    plan: list[tuple[MapSpec, tuple[int, ...], list[int]]] = []
    total = 0
    for m in maps:
        room = spec.max_runs // max(1, per_start) - len(plan)
        for estimate in _estimates_for(spec, m, room, deadline):
            starts = _starts_for(spec, estimate)
            total += len(starts) * per_start
            if total > spec.max_runs:
                raise ModelError(
                    f"{src}: the campaign is too large: it expands to more than "
                    f"campaign.max_runs = {counted(spec.max_runs, 'run')} ({total} counted "
                    f"over {counted(len(plan) + 1, 'estimate')}, "
                    f"{counted(per_start, 'run')} per start zone)"
                )
            plan.append((m, estimate, starts))
    built = _Runs(spec, deadline)
    used_starts: set[int] = set()
    for m, estimate, starts in plan:
        if not starts:
            raise ModelError(
                f"{src}: sweep.start: none of the zones "
                f"{', '.join(map(str, spec.starts or ()))} lies in the estimate "
                f"{{{', '.join(map(str, estimate))}}}"
            )
        used_starts.update(starts)
        combos = itertools.product(starts, lost, faults, seeds, backends, controllers, other_values)
        for start, drone, fault, seed, backend, controller, values in combos:
            idx = built.next_index("runs built")
            changes: dict[str, Any] = dict(zip(other_keys, values, strict=True))
            changes.update(
                name=f"{spec.name}#{idx:05d}",
                map=m,
                estimate=estimate,
                start=start,
                lost_drone=drone,
                seed=seed,
                backend=backend,
                controller=controller,
            )
            if fault is not None:
                changes["fault_time_s"] = fault
            described = _describe(changes, other_keys)
            run_spec = built.build(changes, f"sweep: {described}")
            axes = {
                "map": m.name,
                "estimate": ",".join(map(str, estimate)),
                "estimate_size": len(estimate),
                "start": start,
                "lost_drone": "seeded" if drone is None else drone,
                "fault_time_s": run_spec.fault_time_s,
                "seed": seed,
                "backend": backend,
                "controller": controller,
                **dict(zip(other_keys, values, strict=True)),
            }
            built.add(run_spec, axes, described)
    if isinstance(spec.starts, tuple):
        for z in spec.starts:
            if z not in used_starts:
                raise ModelError(f"{src}: sweep.start: zone {z} is in no estimate of the campaign")
    return built.runs


def _expand_losses(spec: CampaignSpec, deadline: _Deadline) -> list[CampaignRun]:
    """The runs of a campaign with a ``lost_count`` axis (see the module)."""

    src = spec.source
    maps = list(spec.maps) or [spec.base.map]
    seeds = list(spec.seeds) or [spec.base.seed]
    backends = list(spec.backends) or [spec.base.backend]
    controllers = list(spec.controllers) or [spec.base.controller]
    other_keys = [k for k, _ in spec.sweep]
    other_values = list(itertools.product(*(v for _, v in spec.sweep))) or [()]
    total = len(maps) * spec.lost_draws * len(spec.lost_counts) * len(seeds)
    total *= len(backends) * len(controllers) * len(other_values)
    if total > spec.max_runs:
        raise ModelError(
            f"{src}: the campaign is too large: it expands to {total} runs, more than "
            f"campaign.max_runs = {spec.max_runs}"
        )
    built = _Runs(spec, deadline)
    for m in maps:
        pool = _estimates_for(spec, m, spec.max_runs, deadline)
        drawn: dict[tuple[int, int], list[tuple[Any, ...]]] = {}
        for draw in range(spec.lost_draws):
            for k in spec.lost_counts:
                combos = itertools.product(seeds, backends, controllers, other_values)
                for seed, backend, controller, values in combos:
                    idx = built.next_index("runs")
                    changes: dict[str, Any] = dict(zip(other_keys, values, strict=True))
                    drones = changes.get("drones", spec.base.drones)
                    if (k, drones) not in drawn:
                        drawn[k, drones] = _draws(spec, m, pool, k, drones)
                    losses = drawn[k, drones][draw]
                    changes.update(
                        name=f"{spec.name}#{idx:05d}",
                        map=m,
                        losses=losses,
                        seed=seed,
                        backend=backend,
                        controller=controller,
                    )
                    run_spec = built.build(
                        changes, f"sweep.lost_count: map={m.name} k={k} draw={draw}"
                    )
                    axes = {
                        "map": m.name,
                        "lost_count": k,
                        "lost_draw": draw,
                        "losses": " ".join(
                            f"{x.drone}={x.describe()}" for x in run_spec.loss_list()
                        ),
                        "seed": seed,
                        "backend": backend,
                        "controller": controller,
                        **dict(zip(other_keys, values, strict=True)),
                    }
                    built.add(run_spec, axes, axes["losses"])
    return built.runs


#: How often a draw that repeats an earlier one of the same k is drawn again.
_REDRAWS = 100


def _draws(
    spec: CampaignSpec, m: MapSpec, pool: list[tuple[int, ...]], k: int, drones: int
) -> list[tuple[Any, ...]]:
    """The ``lost_draws`` distinct loss tuples of ``k`` drones of ``drones`` on map ``m``.

    Draw ``d`` uses ``random.Random("swarmdes-losses:<seed>:<map>:<k>:<d>:<attempt>")``
    from attempt 0; a draw equal to an earlier one of the same k is drawn again with the
    next attempt (losses in another drone order are different runs).
    """
    from ..sim.losses import LossSpec

    out: list[tuple[Any, ...]] = []
    seen: set[tuple[Any, ...]] = set()
    for draw in range(spec.lost_draws):
        for attempt in range(_REDRAWS):
            rng = random.Random(f"swarmdes-losses:{spec.seed}:{m.name}:{k}:{draw}:{attempt}")
            where = f"{spec.source}: sweep.lost_count: map={m.name} k={k} draw={draw}"
            try:
                picked = draw_losses(m, pool, k, drones, spec.lost_fault_window_s, rng)
            except ModelError as err:
                raise ModelError(f"{where}: {err}") from None
            losses = tuple(LossSpec(e, s, f, d) for d, e, s, f in picked)
            if losses not in seen:
                break
        else:
            raise ModelError(
                f"{where}: no new draw in {_REDRAWS} attempts; lost_draws = "
                f"{spec.lost_draws} is more than the estimates and fault window allow"
            )
        seen.add(losses)
        out.append(losses)
    return out


def _shallow(spec: Any) -> dict[str, Any]:
    return {f.name: getattr(spec, f.name) for f in fields(spec)}


def _describe(changes: Mapping[str, Any], other: Sequence[str]) -> str:
    parts = [
        f"map={changes['map'].name}",
        f"estimate={{{','.join(map(str, changes['estimate']))}}}",
        f"start={changes['start']}",
    ]
    for key in ("lost_drone", "fault_time_s", "seed", "backend", "controller", *other):
        if key in changes:
            parts.append(f"{key}={shown(changes[key])}")
    return " ".join(parts)


def _starts_for(spec: CampaignSpec, estimate: tuple[int, ...]) -> list[int]:
    mode = spec.starts
    if mode is None:
        mode = "all" if spec.estimate_swept else None
    if mode is None:
        return [spec.base.start]
    if mode == "all":
        return list(estimate)
    if mode == "first":
        return [estimate[0]]
    return [z for z in mode if z in estimate]


def _estimates_for(
    spec: CampaignSpec, m: MapSpec, room: int, deadline: _Deadline
) -> list[tuple[int, ...]]:
    """The estimates of map ``m``; more than ``room`` (what max_runs leaves) is refused."""
    src = spec.source
    if spec.estimate_sizes and spec.estimate_count > spec.max_runs:
        raise ModelError(
            f"{src}: the campaign is too large: sweep.estimate_count = "
            f"{spec.estimate_count} asks for more estimates than campaign.max_runs = "
            f"{counted(spec.max_runs, 'run')} allow{'s' if spec.max_runs == 1 else ''}"
        )
    out: list[tuple[int, ...]] = []
    # an estimate is a set of zones: a generated one equal to a listed one in another
    # order is the same estimate (the listed ones are told apart by campaign_spec)
    seen: set[frozenset[int]] = set()
    for i, est in enumerate(spec.estimates):
        try:
            m.validate_estimate(est)
        except ModelError as err:
            raise ModelError(f"{src}: sweep.estimate[{i}] on map {m.name!r}: {err}") from None
        seen.add(frozenset(est))
        out.append(est)
    for size in spec.estimate_sizes:
        if size > len(m.bz_zones):
            raise ModelError(
                f"{src}: sweep.estimate_sizes: {size} zones is more than the "
                f"{len(m.bz_zones)} BZ zones of map {m.name!r}"
            )
        for k in range(spec.estimate_count):
            deadline.check("estimates generated", len(out))
            rng = random.Random(
                f"swarmdes-estimate:{spec.seed}:{m.name}:{spec.estimate_shape}:{size}:{k}"
            )
            try:
                est = generate_estimate(m, size, spec.estimate_shape, spec.estimate_anchor, rng)
            except ModelError as err:
                raise ModelError(f"{src}: sweep.estimate_sizes: {err}") from None
            if frozenset(est) not in seen:  # identical generated estimates run once
                seen.add(frozenset(est))
                out.append(est)
                if len(out) > room:
                    raise ModelError(
                        f"{src}: the campaign is too large: more than "
                        f"{counted(room, 'estimate')} "
                        f"on map {m.name!r} would pass campaign.max_runs = {spec.max_runs}"
                    )
    if not out:
        out.append(spec.base.estimate)
    return out
