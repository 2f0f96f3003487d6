"""The losses of a scenario: which drones are lost, from where, and when.

A scenario loses k drones (1 <= k <= N - 1). Each :class:`LossSpec` gives the lost
drone's post-desynchronization estimate (a set of zones), its true start zone, the
time of its fault and, optionally, which drone it is (``None``: chosen with the
scenario's seed). On the command line a loss is written
``ESTIMATE:START[@FAULT_S]``, e.g. ``1,2:1`` or ``6,7:7@12`` (:func:`parse_loss`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ..foundation.errors import ModelError
from ..foundation.validation import is_finite_number, shown
from ..mission.grid import ZoneEstimate, parse_zone_list

__all__ = ["LossSpec", "parse_loss"]

_LOSS_KEYS = ("estimate", "start", "fault_time_s", "drone")
_START_RE = re.compile(r"[0-9]+")


@dataclass(frozen=True)
class LossSpec:
    """One lost drone: its estimate, its true start zone, its fault time, its index."""

    estimate: ZoneEstimate
    start: int
    fault_time_s: float = 0.0
    drone: int | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.estimate, (list, tuple)):
            raise ModelError(f"loss: estimate={self.estimate!r} must be a list of zones")
        object.__setattr__(self, "estimate", tuple(self.estimate))
        if isinstance(self.start, bool) or not isinstance(self.start, int):
            raise ModelError(f"loss: start={self.start!r} must be an integer")
        ft = self.fault_time_s
        if not is_finite_number(ft):  # 10**400 included (math.isfinite overflows on it)
            raise ModelError(f"loss: fault_time_s={shown(ft)} must be a finite number")
        object.__setattr__(self, "fault_time_s", float(ft))
        d = self.drone
        if d is not None and (isinstance(d, bool) or not isinstance(d, int)):
            raise ModelError(f"loss: drone={d!r} must be an integer")

    def describe(self) -> str:
        """The command-line form ``ESTIMATE:START@FAULT_S``."""
        text = ",".join(map(str, self.estimate)) + f":{self.start}"
        if self.fault_time_s:
            text += f"@{self.fault_time_s:g}"
        return text

    def to_dict(self) -> dict[str, Any]:
        return {
            "estimate": list(self.estimate),
            "start": self.start,
            "fault_time_s": self.fault_time_s,
            "drone": self.drone,
        }

    @classmethod
    def from_dict(cls, data: Any, source: str = "loss") -> LossSpec:
        if isinstance(data, LossSpec):
            return data
        if not isinstance(data, Mapping):
            raise ModelError(f"{source}: a loss holds a table of keys ({', '.join(_LOSS_KEYS)})")
        for key in data:
            if key not in _LOSS_KEYS:
                raise ModelError(f"{source}: unknown key {key!r}")
        if "estimate" not in data or "start" not in data:
            raise ModelError(f"{source}: a loss needs an estimate and a start")
        try:
            return cls(**dict(data))
        except ModelError as err:
            raise ModelError(f"{source}: {str(err).removeprefix('loss: ')}") from None


def parse_loss(text: str, source: str = "--lost") -> LossSpec:
    """``"1,2:1"`` or ``"6,7:7@12"`` -> a :class:`LossSpec` (drone chosen by the seed)."""
    body, at, fault = text.strip().partition("@")
    zones, colon, start = body.partition(":")
    if not colon:
        raise ModelError(f"{source}: {text.strip()!r} is not ESTIMATE:START[@FAULT_S]")
    estimate = parse_zone_list(zones, source)
    if not estimate:
        raise ModelError(f"{source}: {text.strip()!r} has an empty estimate")
    if not _START_RE.fullmatch(start.strip()):
        raise ModelError(f"{source}: start {start.strip()!r} is not a zone number")
    fault_s = 0.0
    if at:
        try:
            fault_s = float(fault)
        except ValueError:
            raise ModelError(f"{source}: fault time {fault.strip()!r} is not a number") from None
        if not math.isfinite(fault_s) or fault_s < 0:
            raise ModelError(f"{source}: fault time {fault.strip()!r} must be >= 0")
    return LossSpec(estimate, int(start), fault_s)
