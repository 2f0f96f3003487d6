"""A recoverability atlas of a mission map: which small estimates can be recovered.

For every BZ zone z the estimate {z}, and for every two BZ zones a < b the estimate
{a, b}, is solved as a primary-recovery problem (docs/design.md, primary recovery)
with the whole-RBTS ``fixpoint`` engine and the ``shortest`` selection. Each
entry records the verdict and the worst-case rank: the largest number of observed
events the supervisor may need before ``b<OR>`` when it always picks a decision of
least worst-case rank (:class:`swarmdes.recovery.solve.RecoveryResult`). The rank is
a property of the estimate, not of a particular search order, which is why the
atlas does not use the paper-faithful DFS.

:func:`compute_atlas` returns an :class:`Atlas` (stdlib only, ``to_dict`` /
``from_dict``); :func:`atlas_summary`, :func:`atlas_grid` and :func:`atlas_markdown`
give it as text. The report layer draws it
(:func:`swarmdes.report.figures.atlas_figure`): a heat map of the single-zone
estimates on the map, and the matrix of the two-zone estimates.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from ..foundation.validation import counted
from ..mission.grid import MapSpec

__all__ = [
    "AtlasEntry",
    "Atlas",
    "compute_atlas",
    "atlas_markdown",
    "atlas_summary",
    "atlas_grid",
    "DEFAULT_MAX_Y_STATES",
]

#: Whole-RBTS budget per estimate; two-zone estimates of the paper's map stay far below.
DEFAULT_MAX_Y_STATES = 50_000


@dataclass(frozen=True)
class AtlasEntry:
    """One estimate of the atlas.

    ``recoverable`` is ``None`` when the RBTS exceeded the Y-state budget (undecided);
    ``rank`` is the worst-case number of observed events to the OR under the
    shortest strategy, ``None`` unless recoverable.
    """

    estimate: tuple[int, ...]
    recoverable: bool | None
    rank: int | None
    y_states: int
    reason: str | None = None

    def to_dict(self) -> dict[str, Any]:
        return {
            "estimate": list(self.estimate),
            "recoverable": self.recoverable,
            "rank": self.rank,
            "y_states": self.y_states,
            "reason": self.reason,
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> AtlasEntry:
        return cls(
            tuple(d["estimate"]),
            d["recoverable"],
            d.get("rank"),
            d.get("y_states", 0),
            d.get("reason"),
        )


@dataclass
class Atlas:
    """Verdicts and ranks for every one- and two-zone estimate of a map."""

    map: MapSpec
    engine: str
    select: str
    singles: dict[int, AtlasEntry]
    pairs: dict[tuple[int, int], AtlasEntry] = field(default_factory=dict)
    seconds: float = 0.0

    def entry(self, *zones: int) -> AtlasEntry:
        """The entry of {zones} (one or two BZ zones, any order)."""
        if len(zones) == 1:
            return self.singles[zones[0]]
        if len(zones) == 2:
            a, b = sorted(zones)
            return self.pairs[(a, b)]
        raise KeyError(f"the atlas holds estimates of one or two zones, not {len(zones)}")

    def summary(self) -> dict[str, Any]:
        def count(entries: Any) -> dict[str, int]:
            es = list(entries)
            return {
                "estimates": len(es),
                "recoverable": sum(1 for e in es if e.recoverable),
                "not_recoverable": sum(1 for e in es if e.recoverable is False),
                "undecided": sum(1 for e in es if e.recoverable is None),
            }

        return {"singles": count(self.singles.values()), "pairs": count(self.pairs.values())}

    def to_dict(self) -> dict[str, Any]:
        return {
            "map": self.map.to_dict(),
            "engine": self.engine,
            "select": self.select,
            "seconds": round(self.seconds, 3),
            "summary": self.summary(),
            "singles": [e.to_dict() for e in self.singles.values()],
            "pairs": [e.to_dict() for e in self.pairs.values()],
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Atlas:
        singles = {e["estimate"][0]: AtlasEntry.from_dict(e) for e in d["singles"]}
        pairs: dict[tuple[int, int], AtlasEntry] = {}
        for e in d.get("pairs", []):
            a, b = sorted(e["estimate"])
            pairs[(a, b)] = AtlasEntry.from_dict(e)
        return cls(
            MapSpec.from_dict(d["map"]),
            d["engine"],
            d["select"],
            singles,
            pairs,
            d.get("seconds", 0.0),
        )


def _solve(
    spec: MapSpec, zones: tuple[int, ...], engine: str, select: str, max_y_states: int | None
) -> AtlasEntry:
    from ..mission.primary import recover_estimate
    from ..recovery.engines import RBTSTooLarge

    try:
        r = recover_estimate(
            spec, zones, engine=engine, select=select, record=False, max_y_states=max_y_states
        )
    except RBTSTooLarge as err:
        return AtlasEntry(zones, None, None, max_y_states or 0, str(err))
    return AtlasEntry(
        zones, r.recoverable, r.result.worst_case_observations, r.result.y_states, r.reason
    )


def compute_atlas(
    spec: MapSpec | None = None,
    *,
    pairs: bool = True,
    engine: str = "fixpoint",
    select: str = "shortest",
    max_y_states: int | None = DEFAULT_MAX_Y_STATES,
) -> Atlas:
    """Solve every single-zone and (with ``pairs``) every two-zone estimate of ``spec``.

    The paper's map has 24 single and 276 two-zone estimates; with the fixpoint engine
    the whole atlas takes a few seconds.
    """
    spec = spec or MapSpec()
    t0 = time.perf_counter()
    singles = {z: _solve(spec, (z,), engine, select, max_y_states) for z in spec.bz_zones}
    two: dict[tuple[int, int], AtlasEntry] = {}
    if pairs:
        for a, b in itertools.combinations(spec.bz_zones, 2):
            two[(a, b)] = _solve(spec, (a, b), engine, select, max_y_states)
    return Atlas(spec, engine, select, singles, two, time.perf_counter() - t0)


def atlas_summary(atlas: Atlas) -> list[str]:
    """One line per fact: the method, and how many estimates are recoverable."""
    s = atlas.summary()
    undecided = s["pairs"]["undecided"] + s["singles"]["undecided"]
    return [
        f"engine `{atlas.engine}`, selection `{atlas.select}`; rank = worst-case number of "
        "observed events before re-entry into the OR",
        f"single-zone estimates: {s['singles']['recoverable']} of {s['singles']['estimates']} "
        "recoverable",
        f"two-zone estimates: {s['pairs']['recoverable']} of {s['pairs']['estimates']} recoverable",
        *(
            [f"{counted(undecided, 'estimate')} undecided within the Y-state budget"]
            if undecided
            else []
        ),
    ]


def atlas_grid(atlas: Atlas) -> tuple[list[str], list[list[str]]]:
    """The single-zone ranks laid out as the map (north up): header and rows.

    A cell reads ``zone: rank``, ``zone: ✗`` (not recoverable) or ``zone: ?``
    (undecided); the OR cell reads ``OR 13``.
    """
    spec = atlas.map
    header = [f"col {c + 1}" for c in range(spec.cols)]
    rows = []
    for row in range(spec.rows):
        cells = []
        for col in range(spec.cols):
            z = spec.zone_at(row, col)
            assert z is not None
            e = atlas.singles.get(z)
            if z == spec.or_zone:
                cells.append(f"OR {z}")
            elif e is None:
                cells.append(f"{z}: –")
            elif e.recoverable:
                cells.append(f"{z}: {e.rank}")
            else:
                cells.append(f"{z}: {'?' if e.recoverable is None else '✗'}")
        rows.append(cells)
    return header, rows


def atlas_markdown(atlas: Atlas) -> str:
    """:func:`atlas_summary` as a list and :func:`atlas_grid` as a table, in Markdown."""
    header, rows = atlas_grid(atlas)
    lines = [f"- {x}" for x in atlas_summary(atlas)]
    lines += [
        "",
        "Single-zone ranks on the map (north up; ✗ = not recoverable):",
        "",
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
    ]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"
