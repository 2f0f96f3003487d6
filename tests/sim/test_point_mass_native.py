"""The compiled point-mass steps (sim.backends.point_mass_native) against NumPy stepping.

The compiled loop must compute the same floating-point operations in the same order as
the NumPy backends and controllers it replaces, so the states agree bit for bit.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
import pytest

from swarmdes.sim.backends import kinematic as kinematic_module
from swarmdes.sim.backends.kinematic import KinematicBackend, TwinBackend
from swarmdes.sim.backends.point_mass_native import point_mass_library
from swarmdes.sim.controllers.pid import PIDGains
from swarmdes.sim.controllers.state import Setpoints
from swarmdes.sim.hybrid import simulate
from swarmdes.sim.scenario import make_spec

pytestmark = pytest.mark.skipif(
    point_mass_library() is None, reason="no compiled path: gcc missing or SWARMDES_NATIVE=0"
)


def _pair(cls: type[KinematicBackend], n: int, **options: Any) -> tuple[Any, Any]:
    compiled = cls(n, "pid", **options)
    stepped = cls(n, "pid", **options)
    stepped._native = None  # the NumPy path
    return compiled, stepped


@pytest.mark.parametrize("cls", [KinematicBackend, TwinBackend])
def test_advance_equals_stepping_bit_for_bit(cls: type[KinematicBackend]) -> None:
    rng = np.random.default_rng(5)
    n = 7
    compiled, stepped = _pair(cls, n, pid=PIDGains(ki_xy=0.4, ki_z=0.6))
    start = rng.uniform(0.0, 3.0, size=(n, 3))
    compiled.reset(start)
    stepped.reset(start)
    for stretch in range(60):
        target = start + rng.uniform(-2.0, 2.0, size=(n, 3))
        if stretch % 3 == 0:
            sp: Any = Setpoints(target, rng.uniform(-0.5, 0.5, size=(n, 3)))
        else:
            sp = target
        if stretch == 20:
            for backend in (compiled, stepped):
                backend.set_disturbance(2, (0.3, -0.2, 0.1))
        if stretch == 40:
            for backend in (compiled, stepped):
                backend.clear_disturbances()
        steps = int(rng.integers(1, 12))
        a = compiled.advance(sp, steps)
        for _ in range(steps):
            b = stepped.step(sp)
        assert a.t == b.t
        assert np.array_equal(a.positions, b.positions)
        assert np.array_equal(a.velocities, b.velocities)
        assert np.array_equal(compiled.controller.last_acceleration, b_last(stepped))
        assert np.array_equal(compiled.controller._integral, stepped.controller._integral)
    # the commands moved the drones (the comparison is not of two resting swarms)
    assert float(np.abs(a.positions - start).max()) > 0.2


def b_last(backend: Any) -> Any:
    return backend.controller.last_acceleration


@pytest.mark.parametrize("backend", ["kinematic", "twin"])
def test_a_whole_run_with_avoidance_is_the_same_compiled_or_stepped(
    backend: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A run where the avoidance filter acts (three lost drones crossing) gives the same
    events, samples and least separation with and without the compiled loop."""
    spec = replace(make_spec("stress-crossing"), backend=backend, controller="pid", max_time_s=8.0)
    compiled = simulate(spec)
    monkeypatch.setattr(kinematic_module, "point_mass_library", lambda: None)
    stepped = simulate(spec)
    assert compiled.backend_stats["avoidance"]["checked_steps"] > 1000
    assert compiled.backend_stats["avoidance"]["filtered_steps"] > 10
    assert compiled.events == stepped.events
    assert compiled.positions == stepped.positions
    assert compiled.min_separation_m == stepped.min_separation_m
    assert compiled.backend_stats["avoidance"] == {
        **stepped.backend_stats["avoidance"],
        "mean_solve_ms": compiled.backend_stats["avoidance"]["mean_solve_ms"],
        "max_solve_ms": compiled.backend_stats["avoidance"]["max_solve_ms"],
    }


def test_a_filter_the_loop_cannot_run_is_stepped_in_python() -> None:
    seen: list[float] = []

    def halve(t: float, states: Any, acc: Any) -> Any:
        seen.append(t)
        return acc * 0.5

    backend = KinematicBackend(3, "pid")
    backend.controller.acceleration_filter = halve
    backend.reset(np.zeros((3, 3)))
    backend.advance(np.ones((3, 3)), 5)
    assert len(seen) == 5
