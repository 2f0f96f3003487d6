"""The separation monitor: batched measurement gives what measuring each instant did."""

from __future__ import annotations

import math
from typing import Any

import pytest

pytest.importorskip("numpy")

import numpy as np

from swarmdes.foundation.errors import ModelError
from swarmdes.sim.monitor import SeparationMonitor
from swarmdes.sim.record import Violation
from swarmdes.sim.scenario import ScenarioSpec
from swarmdes.sim.swarm import SwarmRun

SPEC = ScenarioSpec(drones=5, estimate=(1, 6, 11), start=11, backend="kinematic", controller="pid")


class _Reference:
    """The monitor as it was before batching: every instant measured at once."""

    def __init__(self, spec: ScenarioSpec) -> None:
        self.min_distance = math.inf
        self.min_ratio = math.inf
        h, v = spec.separation_horizontal_m, spec.separation_vertical_m
        self.scale = np.array([h, h, v])
        self.i, self.j = np.triu_indices(spec.drones, 1)
        self.breached: set[tuple[int, int]] = set()
        self.violations: list[Violation] = []

    def check(self, t: float, pos: Any) -> None:
        diff = pos[self.i] - pos[self.j]
        dist2 = (diff**2).sum(axis=1)
        ratio2 = ((diff / self.scale) ** 2).sum(axis=1)
        self.min_distance = min(self.min_distance, math.sqrt(float(dist2.min())))
        least = float(ratio2.min())
        self.min_ratio = min(self.min_ratio, math.sqrt(least))
        if least >= 1.0 and not self.breached:
            return
        inside = np.flatnonzero(np.sqrt(ratio2) < 1.0)
        now = {(int(self.i[k]), int(self.j[k])) for k in inside}
        for a, b in sorted(now - self.breached):
            k = int(np.flatnonzero((self.i == a) & (self.j == b))[0])
            detail = (
                f"drones {a} and {b} at {math.sqrt(float(dist2[k])):.3f} m "
                f"(ellipsoid ratio {math.sqrt(float(ratio2[k])):.3f})"
            )
            self.violations.append(Violation(round(t, 6), a, "separation", detail))
        self.breached = now


def _flights(seed: int, instants: int) -> list[Any]:
    """Five drones on random walks in a 0.6 m box: pairs close in and part often."""
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0.0, 0.6, size=(5, 3))
    out = []
    for _ in range(instants):
        pos = np.clip(pos + rng.normal(0.0, 0.03, size=pos.shape), 0.0, 0.6)
        out.append(pos.copy())
    return out


@pytest.fixture(scope="module")
def run() -> SwarmRun:
    return SwarmRun(SPEC)


@pytest.mark.parametrize("batch", [1, 7, 128])
def test_batches_record_what_each_instant_alone_recorded(run: SwarmRun, batch: int) -> None:
    for seed in range(3):
        run._violations.clear()
        monitor = SeparationMonitor(run, SPEC, batch=batch)
        ref = _Reference(SPEC)
        for k, pos in enumerate(_flights(seed, 300)):
            monitor.check(k / 48, pos)
            ref.check(k / 48, pos)
        assert ref.violations, "the walks must breach, or the test shows nothing"
        assert run.violations == ref.violations
        assert monitor.min_distance == ref.min_distance
        assert monitor.min_ratio == ref.min_ratio


def test_a_later_violation_of_another_kind_comes_after_the_pending_breaches(
    run: SwarmRun,
) -> None:
    run._violations.clear()
    monitor = SeparationMonitor(run, SPEC, batch=128)
    pos = np.array([[0.0, 0.0, 1.0], [0.05, 0.0, 1.0], [3, 3, 1], [6, 6, 1], [9, 9, 1.0]])
    monitor.check(1.0, pos)  # a breach, still pending
    run.violation(1.0, 3, "nfz", "left the grid")
    assert [v.kind for v in run._violations] == ["separation", "nfz"]


def test_an_instant_with_a_nan_is_passed_over(run: SwarmRun) -> None:
    run._violations.clear()
    monitor = SeparationMonitor(run, SPEC)
    far = np.array([[0.0, 0, 1], [2, 0, 1], [4, 0, 1], [6, 0, 1], [8, 0, 1.0]])
    bad = far.copy()
    bad[0, 0] = math.nan
    monitor.check(0.0, bad)
    monitor.check(0.1, far)
    assert monitor.min_distance == 2.0 and run.violations == []


def test_a_batch_that_is_no_positive_integer_is_refused(run: SwarmRun) -> None:
    with pytest.raises(ModelError, match="batch=0"):
        SeparationMonitor(run, SPEC, batch=0)
