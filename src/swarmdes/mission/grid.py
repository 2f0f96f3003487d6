"""The parametric grid map of the mission (docs/design.md, the map).

Zones are numbered row-major from the north-west corner: zone = cols*row + col + 1,
row 0 is north, column 0 is west. The operational region (OR) is one zone; every
other zone is the buffer zone (BZ); everything off the grid is the no-fly zone (Δ).
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

from ..des.errors import ModelError
from ..foundation.validation import shown
from .compass import GRID_OFFSETS, SUBZONES

__all__ = ["MapSpec", "ZoneEstimate", "load_map", "parse_zone_list"]

#: A post-desynchronization estimate: the BZ zone numbers the lost drone may be in,
#: in the order given (the first is the default start zone).
ZoneEstimate = tuple[int, ...]

_MAX_SIDE = 200


@dataclass(frozen=True)
class MapSpec:
    """A mission map. Defaults are the paper's 5 x 5 map, OR 13, unsafe zones {10, 16}.

    ``base_subzone`` names the OR sub-zone holding the base (the paper's ★ is in A).
    Validated when built: a bad value raises :class:`ModelError` naming it.
    """

    rows: int = 5
    cols: int = 5
    or_zone: int = 13
    unsafe_zones: tuple[int, ...] = (10, 16)
    base_subzone: str = "A"
    name: str = field(default="paper-5x5")

    def __post_init__(self) -> None:
        for key in ("rows", "cols", "or_zone"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, int):
                raise ModelError(f"map: {key} must be an integer, got {shown(value)}")
        if not 1 <= self.rows <= _MAX_SIDE or not 1 <= self.cols <= _MAX_SIDE:
            raise ModelError(
                f"map: rows and cols must be between 1 and {_MAX_SIDE}, "
                f"got {shown(self.rows)} x {shown(self.cols)}"
            )
        if self.rows * self.cols < 2:
            raise ModelError("map: a map needs at least two zones (the OR and one BZ zone)")
        if not 1 <= self.or_zone <= self.num_zones:
            raise ModelError(
                f"map: or_zone {shown(self.or_zone)} is outside the {self.rows} x {self.cols} grid"
            )
        unsafe = tuple(self.unsafe_zones)
        object.__setattr__(self, "unsafe_zones", unsafe)
        seen: set[int] = set()
        for z in unsafe:
            if isinstance(z, bool) or not isinstance(z, int):
                raise ModelError(f"map: unsafe zone {shown(z)} is not an integer")
            if not 1 <= z <= self.num_zones:
                raise ModelError(
                    f"map: unsafe zone {shown(z)} is outside the {self.rows} x {self.cols} grid"
                )
            if z == self.or_zone:
                raise ModelError(f"map: unsafe zone {z} is the OR zone")
            if z in seen:
                raise ModelError(f"map: unsafe zone {z} is listed twice")
            seen.add(z)
        if not isinstance(self.name, str):
            raise ModelError(f"map: name must be a string, got {self.name!r}")
        if self.base_subzone not in SUBZONES:
            raise ModelError(
                f"map: base_subzone must be one of {', '.join(SUBZONES)}, got {self.base_subzone!r}"
            )

    # -- geometry ------------------------------------------------------------------

    @property
    def num_zones(self) -> int:
        return self.rows * self.cols

    @property
    def zones(self) -> range:
        return range(1, self.num_zones + 1)

    @property
    def bz_zones(self) -> tuple[int, ...]:
        return tuple(z for z in self.zones if z != self.or_zone)

    def zone_at(self, row: int, col: int) -> int | None:
        """The zone at (row, col), or ``None`` off the grid (the NFZ)."""
        if 0 <= row < self.rows and 0 <= col < self.cols:
            return self.cols * row + col + 1
        return None

    def cell(self, zone: int) -> tuple[int, int]:
        """(row, col) of a zone."""
        self.check_zone(zone)
        return divmod(zone - 1, self.cols)

    def neighbour(self, zone: int, direction: str) -> int | None:
        """The zone next to ``zone`` in ``direction`` (n/e/s/w), ``None`` if off the grid."""
        row, col = self.cell(zone)
        dr, dc = GRID_OFFSETS[direction]
        return self.zone_at(row + dr, col + dc)

    def check_zone(self, zone: int) -> None:
        if isinstance(zone, bool) or not isinstance(zone, int):
            raise ModelError(f"zone {shown(zone)} is not a zone number (an integer)")
        if not 1 <= zone <= self.num_zones:
            raise ModelError(
                f"zone {shown(zone)} is outside the {self.rows} x {self.cols} map "
                f"(1..{self.num_zones})"
            )

    def validate_estimate(self, zones: Iterable[int]) -> ZoneEstimate:
        """Check a post-desynchronization estimate of BZ zones; returns it as a tuple.

        An empty estimate, a zone outside the map, the OR zone or a duplicated zone is
        an error naming the value. An unsafe zone is valid (the estimate is then simply
        not recoverable).
        """
        out: list[int] = []
        for z in zones:
            self.check_zone(z)
            if z == self.or_zone:
                raise ModelError(f"zone {z} is the OR zone; an estimate holds BZ zones only")
            if z in out:
                raise ModelError(f"zone {z} is listed twice in the estimate")
            out.append(z)
        if not out:
            raise ModelError("the estimate is empty")
        return tuple(out)

    # -- serialization ---------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["unsafe_zones"] = list(self.unsafe_zones)
        return d

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = "map") -> MapSpec:
        """Build from a mapping; unknown keys are an error naming them."""
        known = {f.name for f in fields(cls)}
        for key in data:
            if key not in known:
                raise ModelError(
                    f"{source}: unknown key {key!r} (known: {', '.join(sorted(known))})"
                )
        kwargs = dict(data)
        if "unsafe_zones" in kwargs:
            uz = kwargs["unsafe_zones"]
            if not isinstance(uz, (list, tuple)):
                raise ModelError(f"{source}: unsafe_zones must be a list, got {uz!r}")
            kwargs["unsafe_zones"] = tuple(uz)
        try:
            return cls(**kwargs)
        except ModelError as err:
            raise ModelError(f"{source}: {str(err).removeprefix('map: ')}") from None

    def to_toml(self) -> str:
        lines = [
            f'name = "{self.name}"',
            f"rows = {self.rows}",
            f"cols = {self.cols}",
            f"or_zone = {self.or_zone}",
            f"unsafe_zones = [{', '.join(str(z) for z in self.unsafe_zones)}]",
            f'base_subzone = "{self.base_subzone}"',
        ]
        return "\n".join(lines) + "\n"

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), allow_nan=False)


def load_map(path: str | Path) -> MapSpec:
    """Read a map from TOML (``.toml``) or JSON; keys left out keep the paper's default."""
    from ..foundation.fileio import read_table

    data = read_table(path, what="map")
    return MapSpec.from_dict(data, source=str(path))


_ZONE_RE = re.compile(r"0|[1-9][0-9]{0,8}")
_ZONE_GRAMMAR = "zones are written 'Z1,Z2,...': decimal numbers without sign or leading zero"


def parse_zone_list(text: str, source: str = "estimate") -> ZoneEstimate:
    """Parse a zone list such as ``"1,2,6"``; the one grammar of every zone list
    (``--estimate``, estimates files, zone lists in ``--map`` files)::

        zone-list := "" | zone ("," zone)*      (white space around items is ignored)
        zone      := "0" | [1-9][0-9]{0,8}

    Blank text is the empty estimate. Anything else is a :class:`ModelError` naming
    the item: an empty item (``"1,,2"``), another separator (``"1;2"``), a sign
    (``"+1"``), a leading zero (``"01"``), non-ASCII digits, or more than nine digits.
    """
    if not text.strip():
        return ()
    out: list[int] = []
    for t in (t.strip() for t in text.split(",")):
        if not t:
            raise ModelError(f"{source}: empty zone number in {text.strip()[:80]!r}")
        if not _ZONE_RE.fullmatch(t):
            raise ModelError(f"{source}: {t[:40]!r} is not a zone number ({_ZONE_GRAMMAR})")
        out.append(int(t))
    return tuple(out)
