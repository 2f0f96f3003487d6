"""Declarative scenario specs for the hybrid simulation (Gymnasium-style registry).

A :class:`ScenarioSpec` fixes everything one trial needs: the map, the lost drone's
post-desynchronization estimate and true start cell, the swarm, the backend and
controller, the geometry and speeds, and the seed of every random choice. It is
validated before anything is simulated, serializes to JSON and TOML, and is embedded
in every result. Defaults are physically plausible for a Crazyflie-class drone
flying indoors (docs/design.md, the continuous layer); they are not tuned to the paper's times.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from ..des.errors import ModelError
from ..foundation.validation import counted, is_finite_number, shown
from ..mission.catalogue import PAPER_TRIALS
from ..mission.grid import MapSpec, ZoneEstimate
from ..mission.supervisors import REGROUP_STRATEGIES
from ..recovery.csolver import DEFAULT_ARENA_BYTES
from ..recovery.relaxed import RELAXED_MODES
from ..recovery.solve import ENGINES, SELECTIONS
from .backends import BACKENDS
from .controllers.catalogue import CONTROL_RATE, CONTROLLERS
from .losses import LossSpec

__all__ = ["ScenarioSpec", "RELAXED_CHOICES", "register", "registry", "make_spec", "load_spec"]

#: A conservative horizontal speed a Crazyflie 2.x sustains under its PID/MPC stack
#: (the limit checked against thrust lives in sim.crazyflie.FlightLimits).
_MAX_CRUISE = 1.0

#: What ``relaxed`` may be: ``"strict"`` (the paper's question, stored as ``None``) or
#: one of the relaxed questions of :mod:`swarmdes.recovery.relaxed`.
RELAXED_CHOICES: tuple[str, ...] = ("strict", *RELAXED_MODES)

#: How far a prior's sum may be from one (as :mod:`swarmdes.recovery.relaxed` allows).
_PRIOR_TOLERANCE = 1e-9

#: The values each option key of a scenario may take, from the option's own home.
_CHOICES: dict[str, tuple[str, ...]] = {
    "backend": tuple(BACKENDS),
    "controller": CONTROLLERS,
    "engine": ENGINES,
    "select": SELECTIONS,
    "regroup": REGROUP_STRATEGIES,
}


@dataclass(frozen=True)
class ScenarioSpec:
    """One trial of the hybrid simulation.

    Geometry: zone ``zone_size_m`` metres square; zone (row, col) spans
    x in [col*S, (col+1)*S], y in [(rows-1-row)*S, (rows-row)*S] (north is +y); every
    drone flies at ``altitude_m``. ``border_detect_m``: a border is found when the drone
    is this close to it. ``hysteresis_m``: a zone crossing (the observed ``m_*``) is
    sensed only once the drone is this far past the border; re-entry ``b<OR>`` when it
    is ``reentry_depth_m`` inside the OR. ``swarm_range_m``: the regroup event fires
    when the lost drone is this close to the swarm's centroid. ``unsafe_drift_mps2``:
    the undetectable push toward the NFZ inside an unsafe zone.

    ``relaxed``: ``None`` (or ``"strict"``) asks the paper's recovery question; ``"subset"``
    or ``"observe"`` lets a lost drone whose estimate is not strictly recoverable fly
    the relaxed supervisor (docs/relaxed.md, "Flown"). ``prior``: with ``relaxed``, the
    probability of each zone of the estimate, as (zone, probability) pairs (a table
    ``{"9" = 0.5, ...}`` in a file; zones left out get 0; empty: uniform); one lost
    drone only.
    """

    name: str = "custom"
    map: MapSpec = field(default_factory=MapSpec)
    estimate: ZoneEstimate = (1, 2)
    start: int = 1
    drones: int = 10
    lost_drone: int | None = None  # None: chosen with the seed
    fault_time_s: float = 0.0  # the swarm patrols this long before the drone is lost
    backend: str = "kinematic"
    controller: str = "mpc"
    mpc_rate_hz: float = 48.0
    engine: str = "dfs"
    select: str = "first"
    regroup: str = "wait"  # or "reverse": patrol D -> C -> B -> A to meet the swarm
    seed: int = 0
    zone_size_m: float = 3.0
    altitude_m: float = 1.0
    transit_climb_m: float = 0.6
    cruise_speed_mps: float = 0.6
    border_detect_m: float = 0.25
    hysteresis_m: float = 0.10
    reentry_depth_m: float = 0.30
    arrive_tol_m: float = 0.10
    swarm_spacing_m: float = 0.35
    swarm_range_m: float = 0.9
    patrol_dwell_s: float = 6.0
    regroup_period_s: float = 1.0
    unsafe_drift_mps2: float = 0.6
    sense_rate_hz: float = 48.0
    sample_rate_hz: float = 24.0
    max_time_s: float = 900.0
    stall_time_s: float = 20.0
    gui: bool = False
    #: Several drones lost at once (docs/multi.md): with two or more entries they replace
    #: estimate/start/lost_drone/fault_time_s, which then mirror the first loss. A list
    #: of one is folded into those fields, so a one-drone spec has one form.
    losses: tuple[LossSpec, ...] = ()
    #: The separation ellipsoid of every drone (semi-axes, m) and the safety filter that
    #: keeps it (docs/multi.md, the separation constraint).
    separation_horizontal_m: float = 0.15
    separation_vertical_m: float = 0.3
    avoidance: bool = True
    #: The arena (bytes) of the on-board C solver when ``engine = "c"``: the drone solves
    #: its RBTS within it at the fault, and stalls when it is exhausted (docs/onboard.md).
    onboard_arena_bytes: int = DEFAULT_ARENA_BYTES
    relaxed: str | None = None
    prior: tuple[tuple[int, float], ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise ModelError(f"scenario: name={self.name!r} must be a string")
        if isinstance(self.map, Mapping):
            object.__setattr__(self, "map", MapSpec.from_dict(self.map, source="scenario map"))
        if not isinstance(self.map, MapSpec):
            raise ModelError(f"scenario {self.name}: map={self.map!r} must be a table of map keys")
        if not isinstance(self.estimate, (list, tuple)):
            raise ModelError(
                f"scenario {self.name}: estimate={self.estimate!r} must be a list of zones"
            )
        object.__setattr__(self, "estimate", tuple(self.estimate))
        for key in ("start", "seed"):
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, int):
                raise ModelError(f"scenario {self.name}: {key}={v!r} must be an integer")
        if self.seed < 0:
            # random.Random(-n) is random.Random(n): a negative seed would repeat a run.
            raise ModelError(f"scenario {self.name}: seed={self.seed} must be >= 0")
        for key in ("gui", "avoidance"):
            if not isinstance(getattr(self, key), bool):
                raise ModelError(
                    f"scenario {self.name}: {key}={getattr(self, key)!r} must be true or false"
                )
        self._fold_losses()
        try:
            self.map.validate_estimate(self.estimate)
        except ModelError as err:
            raise ModelError(f"scenario {self.name}: estimate: {err}") from None
        if self.start not in self.estimate:
            raise ModelError(
                f"scenario {self.name}: start cell {self.start} is not in the estimate "
                f"{{{', '.join(map(str, self.estimate))}}}"
            )
        if isinstance(self.drones, bool) or not isinstance(self.drones, int) or self.drones < 1:
            raise ModelError(
                f"scenario {self.name}: drones={self.drones!r} must be a positive integer"
            )
        ld = self.lost_drone
        if ld is not None and (isinstance(ld, bool) or not isinstance(ld, int)):
            raise ModelError(f"scenario {self.name}: lost_drone={ld!r} must be an integer")
        if ld is not None and not 0 <= ld < self.drones:
            raise ModelError(
                f"scenario {self.name}: lost_drone={self.lost_drone} out of 0..{self.drones - 1}"
            )
        for key, allowed in _CHOICES.items():
            if getattr(self, key) not in allowed:
                raise ModelError(
                    f"scenario {self.name}: {key}={getattr(self, key)!r} is not one of "
                    f"{', '.join(allowed)}"
                )
        positive = (
            "zone_size_m",
            "altitude_m",
            "transit_climb_m",
            "cruise_speed_mps",
            "border_detect_m",
            "hysteresis_m",
            "reentry_depth_m",
            "arrive_tol_m",
            "swarm_spacing_m",
            "swarm_range_m",
            "patrol_dwell_s",
            "regroup_period_s",
            "sense_rate_hz",
            "sample_rate_hz",
            "max_time_s",
            "stall_time_s",
            "mpc_rate_hz",
            "separation_horizontal_m",
            "separation_vertical_m",
        )
        for key in (*positive, "fault_time_s", "unsafe_drift_mps2"):
            v = getattr(self, key)
            if not is_finite_number(v):  # 10**400 included: math.isfinite overflows on it
                raise ModelError(f"scenario {self.name}: {key}={shown(v)} must be a finite number")
        for key in positive:
            v = getattr(self, key)
            if v <= 0:
                raise ModelError(f"scenario {self.name}: {key}={v!r} must be a positive number")
        ft = self.fault_time_s
        if (
            isinstance(ft, bool)
            or not isinstance(ft, (int, float))
            or not 0 <= ft < self.max_time_s
        ):
            raise ModelError(
                f"scenario {self.name}: fault_time_s={ft!r} must be in [0, max_time_s)"
            )
        self._check_losses()
        self._check_relaxed()
        ab = self.onboard_arena_bytes
        if isinstance(ab, bool) or not isinstance(ab, int) or ab < 64:
            raise ModelError(
                f"scenario {self.name}: onboard_arena_bytes={ab!r} must be an integer >= 64"
            )
        if self.unsafe_drift_mps2 < 0:
            raise ModelError(
                f"scenario {self.name}: unsafe_drift_mps2={self.unsafe_drift_mps2!r} must be >= 0"
            )
        if self.cruise_speed_mps > _MAX_CRUISE:
            raise ModelError(
                f"scenario {self.name}: cruise_speed_mps={self.cruise_speed_mps} is beyond what "
                f"the drone's flight limits allow ({_MAX_CRUISE} m/s)"
            )
        half = self.zone_size_m / 2
        if self.border_detect_m + self.arrive_tol_m >= half:
            raise ModelError(
                f"scenario {self.name}: zone_size_m={self.zone_size_m} is too small for "
                f"border_detect_m={self.border_detect_m}"
            )
        if self.hysteresis_m >= self.border_detect_m or self.reentry_depth_m >= half:
            raise ModelError(
                f"scenario {self.name}: hysteresis_m must be below border_detect_m and "
                "reentry_depth_m below half a zone"
            )
        # Ten drones must fit in one OR sub-zone with their spacing.
        side = math.isqrt(self.drones - 1) + 1  # ceil(sqrt(n)), exact for any int
        # int against float compares exactly: no OverflowError for drones = 10**400
        if side - 1 > (half - 2 * self.hysteresis_m) / self.swarm_spacing_m:
            raise ModelError(
                f"scenario {self.name}: {shown(self.drones)} drones at swarm_spacing_m="
                f"{self.swarm_spacing_m} do not fit in a sub-zone of {half} m"
            )
        if (
            CONTROL_RATE % self.sense_rate_hz > 1e-9
            and abs(CONTROL_RATE % self.sense_rate_hz - self.sense_rate_hz) > 1e-9
        ):
            raise ModelError(
                f"scenario {self.name}: sense_rate_hz={self.sense_rate_hz} must divide "
                f"{CONTROL_RATE:g}"
            )

    # -- losses ------------------------------------------------------------------------

    def _fold_losses(self) -> None:
        if not isinstance(self.losses, (list, tuple)):
            raise ModelError(f"scenario {self.name}: losses={self.losses!r} must be a list")
        losses = tuple(
            LossSpec.from_dict(x, f"scenario {self.name}: losses[{k}]")
            for k, x in enumerate(self.losses)
        )
        if losses:
            first = losses[0]
            object.__setattr__(self, "estimate", first.estimate)
            object.__setattr__(self, "start", first.start)
            object.__setattr__(self, "fault_time_s", first.fault_time_s)
            object.__setattr__(self, "lost_drone", first.drone)
        object.__setattr__(self, "losses", losses if len(losses) > 1 else ())

    def _check_losses(self) -> None:
        losses = self.loss_list()
        where = f"scenario {self.name}"
        if len(losses) > self.drones - 1:
            raise ModelError(
                f"{where}: {counted(len(losses), 'lost drone')} of {self.drones}; at most "
                f"{self.drones - 1} may be lost (one must stay with the swarm it rejoins)"
            )
        named: set[int] = set()
        for k, loss in enumerate(losses):
            tag = f"{where}: loss {k + 1} ({loss.describe()})"
            try:
                self.map.validate_estimate(loss.estimate)
            except ModelError as err:
                raise ModelError(f"{tag}: estimate: {err}") from None
            if loss.start not in loss.estimate:
                raise ModelError(f"{tag}: start {loss.start} is not in its estimate")
            if not 0 <= loss.fault_time_s < self.max_time_s:
                raise ModelError(
                    f"{tag}: fault time {loss.fault_time_s:g} s is outside the run "
                    f"[0, {self.max_time_s:g})"
                )
            if loss.drone is not None:
                if not 0 <= loss.drone < self.drones:
                    raise ModelError(f"{tag}: drone {loss.drone} out of 0..{self.drones - 1}")
                if loss.drone in named:
                    raise ModelError(f"{where}: drone {loss.drone} is lost twice")
                named.add(loss.drone)

    def _check_relaxed(self) -> None:
        where = f"scenario {self.name}"
        if self.relaxed == "strict":
            object.__setattr__(self, "relaxed", None)
        if self.relaxed is not None and self.relaxed not in RELAXED_CHOICES:
            raise ModelError(
                f"{where}: relaxed={self.relaxed!r} is not one of {', '.join(RELAXED_CHOICES)}"
            )
        raw = self.prior
        if isinstance(raw, Mapping):
            items = list(raw.items())
        elif isinstance(raw, (list, tuple)) and all(
            isinstance(x, (list, tuple)) and len(x) == 2 for x in raw
        ):
            items = [(x[0], x[1]) for x in raw]
        else:
            raise ModelError(f"{where}: prior={raw!r} must be a table of zone = probability")
        if not items:
            object.__setattr__(self, "prior", ())
            return
        if self.relaxed is None:
            raise ModelError(f"{where}: prior needs relaxed (the strict question has no prior)")
        if len(self.loss_list()) > 1:
            raise ModelError(f"{where}: prior applies to one lost drone, not to several")
        out: dict[int, float] = {}
        for key, p in items:
            text = str(key).strip()
            if isinstance(key, bool) or not text.isdigit():
                raise ModelError(f"{where}: prior: {key!r} is not a zone number")
            zone = int(text)
            if zone in out:
                raise ModelError(f"{where}: prior: zone {zone} is given twice")
            if zone not in self.estimate:
                raise ModelError(
                    f"{where}: prior: zone {zone} is not in the estimate "
                    f"{{{', '.join(map(str, self.estimate))}}}"
                )
            if not is_finite_number(p):
                raise ModelError(
                    f"{where}: prior: zone {zone} has probability {shown(p)}, not a number"
                )
            if p < 0:
                raise ModelError(f"{where}: prior: zone {zone} has a negative probability {p!r}")
            out[zone] = float(p)
        total = math.fsum(out.values())
        if abs(total - 1.0) > _PRIOR_TOLERANCE:
            raise ModelError(f"{where}: prior: the probabilities sum to {total!r}, not 1")
        object.__setattr__(self, "prior", tuple(sorted(out.items())))

    def prior_map(self) -> dict[int, float] | None:
        """The prior as zone -> probability, ``None`` when uniform."""
        return dict(self.prior) if self.prior else None

    def loss_list(self) -> tuple[LossSpec, ...]:
        """Every loss of the run, in order (one, from the top-level fields, by default)."""
        if self.losses:
            return self.losses
        return (LossSpec(self.estimate, self.start, self.fault_time_s, self.lost_drone),)

    # -- serialization -----------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["map"] = self.map.to_dict()
        d["estimate"] = list(self.estimate)
        if self.losses:
            d["losses"] = [loss.to_dict() for loss in self.losses]
        else:
            # One form for a one-drone spec: its serialization (and so the key of its
            # stored runs) is what it was before several losses existed.
            del d["losses"]
        # Likewise a strict spec serializes as it did before the relaxed questions.
        if self.relaxed is None:
            del d["relaxed"]
        if self.prior:
            d["prior"] = {str(z): p for z, p in self.prior}
        else:
            del d["prior"]
        return d

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = "scenario") -> ScenarioSpec:
        """Build from a mapping; an error names ``source`` (the file) and the key."""
        if not isinstance(data, Mapping):
            raise ModelError(f"{source}: a scenario holds a table of keys")
        known = {f.name for f in fields(cls)}
        for key in data:
            if key not in known:
                raise ModelError(f"{source}: unknown key {key!r}")
        kwargs = dict(data)
        if "map" in kwargs and isinstance(kwargs["map"], Mapping):
            kwargs["map"] = MapSpec.from_dict(kwargs["map"], source=f"{source}: map")
        try:
            return cls(**kwargs)
        except ModelError as err:
            name = kwargs.get("name", cls.name)
            msg = str(err).removeprefix(f"scenario {name}: ").removeprefix("scenario: ")
            raise ModelError(f"{source}: {msg}") from None
        except TypeError as err:
            raise ModelError(f"{source}: {err}") from None

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, allow_nan=False)

    def to_toml(self) -> str:
        lines = []
        for key, value in self.to_dict().items():
            if key in ("map", "losses", "prior") or value is None:
                continue
            lines.append(f"{key} = {_toml_value(value)}")
        lines.append("")
        lines.append("[map]")
        for key, value in self.map.to_dict().items():
            lines.append(f"{key} = {_toml_value(value)}")
        if self.prior:
            lines.append("")
            lines.append("[prior]")
            for z, p in self.prior:
                lines.append(f'"{z}" = {p!r}')
        for loss in self.losses:
            lines.append("")
            lines.append("[[losses]]")
            for key, value in loss.to_dict().items():
                if value is not None:
                    lines.append(f"{key} = {_toml_value(value)}")
        return "\n".join(lines) + "\n"

    def replace(self, **changes: Any) -> ScenarioSpec:
        return replace(self, **changes)


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v, allow_nan=False)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(v)


def load_spec(path: str | Path) -> ScenarioSpec:
    """Read a scenario from ``.toml`` or ``.json``; unknown keys are rejected by name."""
    from ..foundation.fileio import read_json, read_toml

    data: Any = read_json(path) if Path(path).suffix == ".json" else read_toml(path)
    return ScenarioSpec.from_dict(data, source=str(path))


_REGISTRY: dict[str, ScenarioSpec] = {}


def register(spec: ScenarioSpec) -> ScenarioSpec:
    _REGISTRY[spec.name] = spec
    return spec


def registry() -> dict[str, ScenarioSpec]:
    """Registered scenarios by name: ``paper-t<trial>-s<start>`` for every Table I row."""
    return dict(_REGISTRY)


def make_spec(name: str, **overrides: Any) -> ScenarioSpec:
    try:
        base = _REGISTRY[name]
    except KeyError:
        raise ModelError(
            f"unknown scenario {name!r} (known: {', '.join(sorted(_REGISTRY))})"
        ) from None
    return base.replace(**overrides) if overrides else base


#: Lost drones whose recovery paths cross, lost at the same instant: two start in zone
#: 1 and one in zone 2 with the same estimate, so they fly the same strategy through
#: the same zones together. Without the safety filter their ellipsoids are breached
#: (tests/sim/test_multi.py), so the separation check is not vacuous.
register(
    ScenarioSpec(
        name="stress-crossing",
        losses=(LossSpec((1, 2), 1), LossSpec((1, 2), 2), LossSpec((1, 2), 1)),
    )
)

for _t in PAPER_TRIALS:
    for _row in _t.rows():
        register(
            ScenarioSpec(
                name=f"paper-t{_t.number}-s{_row.start}", estimate=_t.estimate, start=_row.start
            )
        )
