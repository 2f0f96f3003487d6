"""The relaxed recoverability atlas and the search for estimates ``observe`` saves more of.

:func:`relaxed_atlas` answers, for every estimate of up to ``max_zones`` zones of a
map (unsafe zones included, the OR excluded), the strict question and both relaxed
ones, verifies every relaxed answer independently, and times it.
:func:`search_observe_advantage` looks, over every map up to a given size and every
OR and unsafe-zone placement it is given, for an estimate where ``observe`` saves
strictly more prior mass than ``subset`` (docs/relaxed.md argues none exists).
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

from ..foundation.validation import counted
from ..mission.grid import MapSpec
from ..mission.primary import recover_estimate
from ..mission.relaxed import relaxed_recover_estimate
from ..recovery.relaxed import RELAXED_MODES
from ..recovery.relaxed_verify import verify_relaxed

__all__ = [
    "RelaxedAtlasRow",
    "RelaxedAtlasResult",
    "relaxed_atlas",
    "ObserveSearchResult",
    "search_observe_advantage",
]


@dataclass(frozen=True)
class RelaxedAtlasRow:
    estimate: tuple[int, ...]
    strict: bool
    saved: dict[str, tuple[int, ...]]
    saved_probability: dict[str, float]
    verified: bool

    def to_dict(self) -> dict[str, Any]:
        return {
            "estimate": list(self.estimate),
            "strict": self.strict,
            "saved": {m: list(z) for m, z in self.saved.items()},
            "saved_probability": self.saved_probability,
            "verified": self.verified,
        }


@dataclass
class RelaxedAtlasResult:
    map: MapSpec
    max_zones: int
    rows: list[RelaxedAtlasRow] = field(default_factory=list)
    seconds: float = 0.0

    @property
    def verified(self) -> bool:
        return all(r.verified for r in self.rows)

    def counts(self) -> dict[str, int]:
        """Estimates with something saved, per mode (``strict`` = all of it)."""
        out = {"estimates": len(self.rows), "strict": sum(r.strict for r in self.rows)}
        for m in RELAXED_MODES:
            out[m] = sum(bool(r.saved[m]) for r in self.rows)
        out["observe_beats_subset"] = sum(
            r.saved_probability["observe"] > r.saved_probability["subset"] + 1e-12
            for r in self.rows
        )
        return out

    def to_dict(self) -> dict[str, Any]:
        return {
            "map": self.map.to_dict(),
            "max_zones": self.max_zones,
            "seconds": round(self.seconds, 3),
            "verified": self.verified,
            "counts": self.counts(),
            "rows": [r.to_dict() for r in self.rows],
        }

    def to_text(self) -> str:
        lines = [
            f"{'estimate':<14} {'strict':<7} {'subset saves':<16} {'observe saves':<16} verified"
        ]
        for r in self.rows:
            lines.append(
                f"{'{' + ','.join(map(str, r.estimate)) + '}':<14} "
                f"{'yes' if r.strict else 'no':<7} "
                f"{'{' + ','.join(map(str, r.saved['subset'])) + '}':<16} "
                f"{'{' + ','.join(map(str, r.saved['observe'])) + '}':<16} "
                f"{'yes' if r.verified else 'NO'}"
            )
        c = self.counts()
        lines.append(
            f"{counted(c['estimates'], 'estimate')} of up to {counted(self.max_zones, 'zone')} "
            f"in {self.seconds:.1f} s: "
            f"strict {c['strict']}, subset saves some of {c['subset']}, observe of "
            f"{c['observe']}; observe saves more than subset on {c['observe_beats_subset']}; "
            f"all verified: {'yes' if self.verified else 'NO'}"
        )
        return "\n".join(lines)


def estimates_up_to(spec: MapSpec, max_zones: int) -> Iterable[tuple[int, ...]]:
    """Every estimate of 1..``max_zones`` zones outside the OR, in lexicographic order."""
    zones = [z for z in range(1, spec.rows * spec.cols + 1) if z != spec.or_zone]
    for k in range(1, max_zones + 1):
        yield from itertools.combinations(zones, k)


def relaxed_atlas(
    spec: MapSpec | None = None,
    max_zones: int = 3,
    progress: Callable[[int], None] | None = None,
) -> RelaxedAtlasResult:
    """Strict, ``subset`` and ``observe`` for every estimate of up to ``max_zones`` zones,
    uniform prior, each relaxed answer checked by :func:`verify_relaxed`."""
    spec = spec or MapSpec()
    out = RelaxedAtlasResult(spec, max_zones)
    t0 = time.perf_counter()
    for n, est in enumerate(estimates_up_to(spec, max_zones)):
        strict = recover_estimate(spec, est, record=False).recoverable
        saved: dict[str, tuple[int, ...]] = {}
        mass: dict[str, float] = {}
        ok = True
        for mode in RELAXED_MODES:
            res = relaxed_recover_estimate(spec, est, mode)
            saved[mode] = res.saved_zones
            mass[mode] = round(res.saved_probability, 12)
            ok = ok and verify_relaxed(res.result).ok
        out.rows.append(RelaxedAtlasRow(est, strict, saved, mass, ok))
        if progress is not None:
            progress(n + 1)
    out.seconds = time.perf_counter() - t0
    return out


@dataclass
class ObserveSearchResult:
    maps: int
    estimates: int
    found: list[dict[str, Any]]
    seconds: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "maps": self.maps,
            "estimates": self.estimates,
            "found": self.found,
            "seconds": round(self.seconds, 3),
        }


def _all_maps(
    max_side: int, unsafe_counts: Iterable[int], maps_per_size: int | None
) -> Iterable[MapSpec]:
    counts = tuple(unsafe_counts)
    for rows in range(2, max_side + 1):
        for cols in range(rows, max_side + 1):
            zones = list(range(1, rows * cols + 1))
            placed = 0
            for or_zone in zones:
                others = [z for z in zones if z != or_zone]
                for k in counts:
                    for unsafe in itertools.combinations(others, k):
                        if maps_per_size is not None and placed >= maps_per_size:
                            break
                        placed += 1
                        yield MapSpec(rows=rows, cols=cols, or_zone=or_zone, unsafe_zones=unsafe)


def search_observe_advantage(
    max_side: int = 6,
    max_zones: int = 3,
    unsafe_counts: Iterable[int] = (1, 2),
    maps_per_size: int | None = None,
    maps: Iterable[MapSpec] | None = None,
) -> ObserveSearchResult:
    """Search maps from 2 x 2 to ``max_side`` x ``max_side`` (OR at every zone, unsafe
    zones: every placement of each count, or the first ``maps_per_size`` placements per
    size) for an estimate of up to ``max_zones`` zones where ``observe`` saves more prior
    mass (uniform) than ``subset``. ``maps`` searches exactly those maps instead."""
    t0 = time.perf_counter()
    n_maps = estimates = 0
    found: list[dict[str, Any]] = []
    for spec in _all_maps(max_side, unsafe_counts, maps_per_size) if maps is None else maps:
        n_maps += 1
        for est in estimates_up_to(spec, max_zones):
            estimates += 1
            a = relaxed_recover_estimate(spec, est, "subset").saved_probability
            b = relaxed_recover_estimate(spec, est, "observe").saved_probability
            if b > a + 1e-12:
                found.append(
                    {"map": spec.to_dict(), "estimate": list(est), "subset": a, "observe": b}
                )
    return ObserveSearchResult(n_maps, estimates, found, time.perf_counter() - t0)
