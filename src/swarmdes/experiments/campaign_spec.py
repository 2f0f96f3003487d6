"""Campaign files: parse and validate the TOML tables of a campaign (format in docs/campaigns.md).

A campaign file has three tables:

- ``[campaign]``: ``name`` (default: the file's stem), ``seed`` (the seed of every
  generated estimate), ``max_runs`` (a guard, default 100000).
- ``[base]``: a scenario spec (any :class:`~swarmdes.sim.scenario.ScenarioSpec`
  key, ``[base.map]`` for the map), optionally starting from a registered one with
  ``scenario = "paper-t3-s1"``.
- ``[sweep]``: axes, each a list of values, named after the spec field they set:
  ``lost_drone`` (drone indices, or ``"seeded"``: chosen with the run's seed),
  ``fault_time_s``, ``start`` (zones, ``"all"`` or ``"first"``), ``estimate``
  (explicit estimates), ``map`` (an array of map tables: ``[[sweep.map]]``),
  ``seed``, ``backend``, ``controller``, and any other scalar ScenarioSpec field
  (``cruise_speed_mps = [0.4, 0.6]``). Estimates can also be generated
  (:mod:`.estimates`): ``estimate_sizes`` (a list), ``estimate_shape`` (``compact``,
  ``line`` or ``random``), ``estimate_count`` (per size, default 1) and
  ``estimate_anchor`` (a zone every generated estimate holds, default 1, or
  ``"random"``).

Everything is validated before the first run: an unknown key is a
:class:`~swarmdes.des.errors.ModelError` naming it, an impossible value one naming
the key and the value; :func:`~swarmdes.experiments.campaign.load_campaign` reads a
file and also expands it once (:mod:`.expansion`), so a campaign it returns runs.

``fault_time_s`` sets ScenarioSpec's field of that name: the swarm patrols
nominally for that long before the drone is lost; it must lie in [0, max_time_s).

Several lost drones (docs/multi.md, the study): ``lost_count`` (a list of k >= 1)
makes every run lose k drones drawn at random (:mod:`.expansion`):
``lost_draws`` runs per k (default 1), each loss with an estimate drawn from the
campaign's estimates (explicit and generated; the base's when there are none), a
start drawn among that estimate's zones outside the unsafe zones, a fault time drawn
uniformly from ``lost_fault_window_s = [lo, hi]`` (default ``[0, 0]``) and k distinct
drones. With ``lost_count`` the ``start``, ``lost_drone`` and ``fault_time_s`` axes
are drawn, so they cannot also be swept.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

from ..des.errors import ModelError
from ..foundation.validation import shown
from ..mission.grid import MapSpec
from ._checks import _check_keys, _int, _is_int, _number, _table, _toml
from .estimates import SHAPES

__all__ = ["CampaignSpec"]

_TOP_KEYS = ("campaign", "base", "sweep")
_CAMPAIGN_KEYS = ("name", "seed", "max_runs", "description")
_GENERATOR_KEYS = (
    "estimate_sizes",
    "estimate_shape",
    "estimate_count",
    "estimate_anchor",
    "lost_draws",
    "lost_fault_window_s",
)
#: Axes with their own handling; every other sweep key must be a scalar spec field.
_SPECIAL_AXES = (
    "map",
    "estimate",
    "start",
    "lost_drone",
    "lost_count",
    "fault_time_s",
    "seed",
    "backend",
    "controller",
)
_NOT_SWEPT = ("name", "gui")
_SEEDED = ("seeded", "random")


def _spec_fields() -> dict[str, Any]:
    from ..sim.scenario import ScenarioSpec

    return {f.name: f for f in fields(ScenarioSpec)}


@dataclass(frozen=True)
class CampaignSpec:
    """A parsed campaign; build with :meth:`from_dict` or :func:`load_campaign`.

    Empty axes mean "the base's value". ``sweep`` holds the other swept spec
    fields, name -> values.
    """

    name: str
    base: Any  # ScenarioSpec
    seed: int = 0
    max_runs: int = 100_000
    description: str = ""
    maps: tuple[MapSpec, ...] = ()
    estimates: tuple[tuple[int, ...], ...] = ()
    estimate_sizes: tuple[int, ...] = ()
    estimate_shape: str = "compact"
    estimate_count: int = 1
    estimate_anchor: int | str = 1
    starts: tuple[int, ...] | str | None = None  # None: "all" if the estimate is swept
    lost_drones: tuple[int | None, ...] = ()
    fault_times_s: tuple[float, ...] = ()
    seeds: tuple[int, ...] = ()
    backends: tuple[str, ...] = ()
    controllers: tuple[str, ...] = ()
    #: Several lost drones drawn at random (the module's last paragraph); () = one drone.
    lost_counts: tuple[int, ...] = ()
    lost_draws: int = 1
    lost_fault_window_s: tuple[float, float] = (0.0, 0.0)
    sweep: tuple[tuple[str, tuple[Any, ...]], ...] = ()
    source: str = field(default="campaign", compare=False)

    # -- parsing ------------------------------------------------------------------------

    @classmethod
    def from_dict(
        cls, data: Mapping[str, Any], source: str = "campaign", default_name: str = "campaign"
    ) -> CampaignSpec:
        """Parse the TOML tables; raises ModelError naming the first bad key or value."""
        from ..sim.scenario import ScenarioSpec, make_spec

        _check_keys(data, _TOP_KEYS, source, "")
        head = _table(data, "campaign", source)
        _check_keys(head, _CAMPAIGN_KEYS, source, "campaign.")
        name = head.get("name", default_name)
        if not isinstance(name, str) or not name.strip() or "\n" in name:
            raise ModelError(f"{source}: campaign.name={name!r} must be a one-line string")
        seed = _int(head.get("seed", 0), source, "campaign.seed")
        max_runs = _int(head.get("max_runs", 100_000), source, "campaign.max_runs", minimum=1)
        description = head.get("description", "")
        if not isinstance(description, str):
            raise ModelError(f"{source}: campaign.description must be a string")

        base_data = dict(_table(data, "base", source))
        registered = base_data.pop("scenario", None)
        if registered is not None:
            if not isinstance(registered, str):
                raise ModelError(f"{source}: base.scenario={registered!r} must be a scenario name")
            try:
                start = make_spec(registered).to_dict()
            except ModelError as err:
                raise ModelError(f"{source}: base.scenario: {err}") from None
            if "map" in base_data and isinstance(base_data["map"], Mapping):
                base_data["map"] = {**start["map"], **base_data["map"]}
            base_data = {**start, **base_data}
        base = ScenarioSpec.from_dict(base_data, source=f"{source}: base")
        if base.gui:
            raise ModelError(f"{source}: base.gui=true: a campaign runs headless")

        sweep = dict(_table(data, "sweep", source))
        spec_fields = _spec_fields()
        allowed = set(_SPECIAL_AXES) | set(_GENERATOR_KEYS) | (set(spec_fields) - set(_NOT_SWEPT))
        for key in sweep:
            if key not in allowed:
                hint = difflib.get_close_matches(key, sorted(allowed), n=1)
                more = f" (did you mean {hint[0]!r}?)" if hint else ""
                why = " (it cannot be swept)" if key in _NOT_SWEPT else ""
                raise ModelError(f"{source}: unknown key 'sweep.{key}'{why}{more}")

        def axis(key: str) -> list[Any]:
            if key not in sweep:
                return []
            values = sweep[key]
            if not isinstance(values, list) or not values:
                raise ModelError(f"{source}: sweep.{key} must be a non-empty list, got {values!r}")
            # a set, not a list: 200,000 seeds took minutes to check pairwise
            seen: set[Any] = set()
            for v in values:
                if isinstance(v, dict):
                    continue  # map tables: told apart by their names
                frozen = _frozen(v)
                if frozen in seen:
                    raise ModelError(f"{source}: sweep.{key} lists {shown(v)} twice")
                seen.add(frozen)
            return list(values)

        maps: list[MapSpec] = []
        for i, m in enumerate(axis("map")):
            if not isinstance(m, Mapping):
                raise ModelError(f"{source}: sweep.map[{i}] must be a table of map keys")
            spec_map = MapSpec.from_dict(
                {"name": _map_name(m), **m}, source=f"{source}: sweep.map[{i}]"
            )
            for j, earlier in enumerate(maps):
                if earlier.name == spec_map.name:
                    raise ModelError(
                        f"{source}: sweep.map[{i}] has the name {spec_map.name!r} of sweep.map[{j}]"
                    )
            maps.append(spec_map)

        estimates: list[tuple[int, ...]] = []
        as_sets: dict[frozenset[Any], int] = {}  # an estimate is a set of zones
        for i, est in enumerate(axis("estimate")):
            if not isinstance(est, list) or not all(_is_int(z) for z in est):
                raise ModelError(f"{source}: sweep.estimate[{i}]={est!r} must be a list of zones")
            zones = frozenset(est)
            if zones in as_sets and len(zones) == len(est):  # a zone twice: the map says so
                j = as_sets[zones]
                raise ModelError(
                    f"{source}: sweep.estimate lists {shown(sorted(est))} twice: "
                    f"sweep.estimate[{j}] = {shown(list(estimates[j]))} and "
                    f"sweep.estimate[{i}] = {shown(est)} (an estimate is a set of zones)"
                )
            as_sets.setdefault(zones, i)
            estimates.append(tuple(est))

        sizes = []
        if "estimate_sizes" in sweep:
            for v in axis("estimate_sizes"):
                sizes.append(_int(v, source, "sweep.estimate_sizes", minimum=1))
        shape = sweep.get("estimate_shape", "compact")
        if shape not in SHAPES:
            raise ModelError(
                f"{source}: sweep.estimate_shape={shape!r} is not one of {', '.join(SHAPES)}"
            )
        count = _int(sweep.get("estimate_count", 1), source, "sweep.estimate_count", minimum=1)
        anchor = sweep.get("estimate_anchor", 1)
        if not (_is_int(anchor) or anchor == "random"):
            raise ModelError(
                f'{source}: sweep.estimate_anchor={anchor!r} must be a zone or "random"'
            )
        for key in ("estimate_shape", "estimate_count", "estimate_anchor"):
            if key in sweep and not sizes:
                raise ModelError(f"{source}: sweep.{key} needs sweep.estimate_sizes")
        if sizes and count > 1 and shape != "random" and anchor != "random":
            raise ModelError(
                f"{source}: sweep.estimate_count={count}: a {shape} estimate from "
                f"the fixed anchor {anchor} is the same every time; set "
                'estimate_anchor = "random"'
            )

        starts: tuple[int, ...] | str | None = None
        if "start" in sweep:
            raw = sweep["start"]
            if raw in ("all", "first"):
                starts = raw
            else:
                starts = tuple(_int(z, source, "sweep.start", minimum=1) for z in axis("start"))

        lost: list[int | None] = []
        for v in axis("lost_drone"):
            if v in _SEEDED:
                lost.append(None)
            else:
                lost.append(_int(v, source, "sweep.lost_drone", minimum=0))
        faults = []
        for v in axis("fault_time_s"):
            t = _number(v, source, "sweep.fault_time_s")
            if t < 0:
                raise ModelError(f"{source}: sweep.fault_time_s={v!r} must be >= 0")
            faults.append(float(t))
        counts = tuple(_int(v, source, "sweep.lost_count", minimum=1) for v in axis("lost_count"))
        draws = _int(sweep.get("lost_draws", 1), source, "sweep.lost_draws", minimum=1)
        window = sweep.get("lost_fault_window_s", [0.0, 0.0])
        if not isinstance(window, list) or len(window) != 2:
            raise ModelError(f"{source}: sweep.lost_fault_window_s={window!r} must be [lo, hi]")
        lo, hi = (_number(v, source, "sweep.lost_fault_window_s") for v in window)
        if not 0 <= lo <= hi:
            raise ModelError(f"{source}: sweep.lost_fault_window_s={window!r} needs 0 <= lo <= hi")
        if hi >= base.max_time_s and "max_time_s" not in sweep:
            raise ModelError(
                f"{source}: sweep.lost_fault_window_s={window!r}: a fault at {hi:g} s is "
                f"outside the run (max_time_s = {base.max_time_s:g})"
            )
        for key in ("lost_draws", "lost_fault_window_s"):
            if key in sweep and not counts:
                raise ModelError(f"{source}: sweep.{key} needs sweep.lost_count")
        if counts:
            for key in ("start", "lost_drone", "fault_time_s"):
                if key in sweep:
                    raise ModelError(
                        f"{source}: sweep.{key} cannot be swept with sweep.lost_count "
                        "(every loss draws its own)"
                    )
        seeds = tuple(_int(v, source, "sweep.seed", minimum=0) for v in axis("seed"))
        backends = tuple(axis("backend"))
        controllers = tuple(axis("controller"))
        other: list[tuple[str, tuple[Any, ...]]] = []
        for key in sorted(set(sweep) - set(_SPECIAL_AXES) - set(_GENERATOR_KEYS)):
            values = axis(key)
            for v in values:
                if isinstance(v, (list, dict)):
                    raise ModelError(f"{source}: sweep.{key}: {v!r} is not a scalar value")
            other.append((key, tuple(values)))

        spec = cls(
            name=name,
            base=base,
            seed=seed,
            max_runs=max_runs,
            description=description,
            maps=tuple(maps),
            estimates=tuple(estimates),
            estimate_sizes=tuple(sizes),
            estimate_shape=shape,
            estimate_count=count,
            estimate_anchor=anchor,
            starts=starts,
            lost_drones=tuple(lost),
            fault_times_s=tuple(faults),
            seeds=seeds,
            backends=backends,
            controllers=controllers,
            lost_counts=counts,
            lost_draws=draws,
            lost_fault_window_s=(lo, hi),
            sweep=tuple(other),
            source=source,
        )
        return spec

    def to_dict(self) -> dict[str, Any]:
        """The campaign as TOML-shaped tables (what the store records with it)."""
        sweep: dict[str, Any] = {}
        if self.maps:
            sweep["map"] = [m.to_dict() for m in self.maps]
        if self.estimates:
            sweep["estimate"] = [list(e) for e in self.estimates]
        if self.estimate_sizes:
            sweep.update(
                estimate_sizes=list(self.estimate_sizes),
                estimate_shape=self.estimate_shape,
                estimate_count=self.estimate_count,
                estimate_anchor=self.estimate_anchor,
            )
        if self.starts is not None:
            sweep["start"] = self.starts if isinstance(self.starts, str) else list(self.starts)
        if self.lost_drones:
            sweep["lost_drone"] = ["seeded" if d is None else d for d in self.lost_drones]
        if self.lost_counts:
            sweep.update(
                lost_count=list(self.lost_counts),
                lost_draws=self.lost_draws,
                lost_fault_window_s=list(self.lost_fault_window_s),
            )
        for key, values in (
            ("fault_time_s", self.fault_times_s),
            ("seed", self.seeds),
            ("backend", self.backends),
            ("controller", self.controllers),
        ):
            if values:
                sweep[key] = list(values)
        for key, values in self.sweep:
            sweep[key] = list(values)
        return {
            "campaign": {
                "name": self.name,
                "seed": self.seed,
                "max_runs": self.max_runs,
                "description": self.description,
            },
            "base": self.base.to_dict(),
            "sweep": sweep,
        }

    def to_toml(self) -> str:
        """The campaign as a TOML file that :func:`load_campaign` reads back to an equal spec."""
        d = self.to_dict()
        lines = ["[campaign]"]
        lines += [f"{k} = {_toml(v)}" for k, v in d["campaign"].items()]
        lines += ["", "[base]"]
        lines += [f"{k} = {_toml(v)}" for k, v in d["base"].items() if k != "map" and v is not None]
        lines += ["", "[base.map]"]
        lines += [f"{k} = {_toml(v)}" for k, v in d["base"]["map"].items()]
        lines += ["", "[sweep]"]
        lines += [f"{k} = {_toml(v)}" for k, v in d["sweep"].items() if k != "map"]
        for m in d["sweep"].get("map", []):
            lines += ["", "[[sweep.map]]"] + [f"{k} = {_toml(v)}" for k, v in m.items()]
        return "\n".join(lines) + "\n"

    @property
    def estimate_swept(self) -> bool:
        return bool(self.estimates or self.estimate_sizes)


def _frozen(v: Any) -> Any:
    """``v`` hashable and equal where ``v`` is (lists as tuples, tables as their items)."""
    if isinstance(v, list):
        return tuple(_frozen(x) for x in v)
    if isinstance(v, dict):
        return ("<table>", tuple(sorted((k, _frozen(x)) for k, x in v.items())))
    return v


def _map_name(m: Mapping[str, Any]) -> str:
    """A readable default name for a map variant that has none."""
    if "name" in m:
        return str(m["name"])
    d = MapSpec()
    rows, cols = m.get("rows", d.rows), m.get("cols", d.cols)
    orz = m.get("or_zone", d.or_zone)
    unsafe = m.get("unsafe_zones", d.unsafe_zones)
    tail = "-".join(map(str, unsafe)) if isinstance(unsafe, (list, tuple)) else str(unsafe)
    return f"{rows}x{cols}-or{orz}-unsafe{tail or 'none'}"
