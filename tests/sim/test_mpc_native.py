"""The MPC's held steps in the compiled point-mass loop against NumPy stepping: the same
states, commands and lag estimates, bit for bit (sim.backends.point_mass_native)."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
import pytest

from swarmdes.sim.backends import kinematic as kinematic_module
from swarmdes.sim.backends.kinematic import KinematicBackend, TwinBackend
from swarmdes.sim.backends.point_mass_native import point_mass_library
from swarmdes.sim.controllers.state import Setpoints
from swarmdes.sim.hybrid import simulate
from swarmdes.sim.scenario import make_spec

pytestmark = pytest.mark.skipif(
    point_mass_library() is None, reason="no compiled path: gcc missing or SWARMDES_NATIVE=0"
)


@pytest.mark.parametrize("cls", [KinematicBackend, TwinBackend])
def test_mpc_advance_equals_stepping_bit_for_bit(cls: type[KinematicBackend]) -> None:
    rng = np.random.default_rng(11)
    n = 5
    compiled, stepped = cls(n, "mpc"), cls(n, "mpc")
    stepped._native = None  # the NumPy path
    start = rng.uniform(0.0, 3.0, size=(n, 3))
    compiled.reset(start)
    stepped.reset(start)
    for stretch in range(40):
        target = start + rng.uniform(-2.0, 2.0, size=(n, 3))
        sp: Any = Setpoints(target, rng.uniform(-0.3, 0.3, size=(n, 3))) if stretch % 4 else target
        if stretch == 15:
            for backend in (compiled, stepped):
                backend.set_disturbance(1, (0.3, -0.2, 0.1))
        steps = int(rng.integers(1, 13))
        a = compiled.advance(sp, steps)
        for _ in range(steps):
            b = stepped.step(sp)
        assert a.t == b.t
        assert np.array_equal(a.positions, b.positions)
        assert np.array_equal(a.velocities, b.velocities)
        ca, cb = compiled.controller, stepped.controller
        assert np.array_equal(ca.last_acceleration, cb.last_acceleration)
        assert np.array_equal(ca._a_hat, cb._a_hat)
        assert ca._tick == cb._tick and ca.n_qp_solves == cb.n_qp_solves
    assert float(np.abs(a.positions - start).max()) > 0.2  # the drones did move
    if cls is TwinBackend:  # the lag estimate is exercised, not zero throughout
        assert float(np.abs(compiled.controller._a_hat).max()) > 0.1


def test_mpc_held_steps_run_compiled() -> None:
    backend = KinematicBackend(3, "mpc")
    backend.reset(np.zeros((3, 3)))
    calls: list[int] = []
    ctrl = backend.controller
    compute = ctrl.compute
    ctrl.compute = lambda t, st, sp: calls.append(1) or compute(t, st, sp)  # type: ignore[method-assign]
    backend.advance(np.ones((3, 3)), 10)
    # steps 0 and 5 solve the MPC (in Python); the 8 held steps between run compiled
    assert len(calls) == 2 and ctrl._tick == 10 and backend.steps == 10


@pytest.mark.parametrize("backend", ["kinematic", "twin"])
def test_a_whole_mpc_run_with_avoidance_is_the_same_compiled_or_stepped(
    backend: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    spec = replace(make_spec("stress-crossing"), backend=backend, controller="mpc", max_time_s=6.0)
    compiled = simulate(spec)
    monkeypatch.setattr(kinematic_module, "point_mass_library", lambda: None)
    stepped = simulate(spec)
    assert compiled.backend_stats["avoidance"]["filtered_steps"] > 10
    assert compiled.events == stepped.events
    assert compiled.positions == stepped.positions
    assert compiled.min_separation_m == stepped.min_separation_m
