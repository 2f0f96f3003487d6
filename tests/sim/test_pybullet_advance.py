"""The PyBullet backend's compiled steps (PyBulletBackend.advance) against stepping.

The compiled loop (sim.backends.bullet_native.RigidLoop) runs the kernels the one-step
path calls, in its order, so the states agree bit for bit.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
import pytest

pytest.importorskip("pybullet")

from swarmdes.sim.backends import (
    bullet_native,
    make_backend,
)
from swarmdes.sim.backends import pybullet_backend as pybullet_module
from swarmdes.sim.controllers.pid import PIDGains
from swarmdes.sim.controllers.state import Setpoints
from swarmdes.sim.crazyflie import Effects
from swarmdes.sim.hybrid import simulate
from swarmdes.sim.scenario import make_spec


@pytest.fixture(autouse=True)
def _native() -> None:
    if bullet_native.native_library() is None:
        pytest.skip("compiled kernels off, or PyBullet's C API not found")


@pytest.fixture
def compiled_steps(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """The steps each compiled call took (recorded)."""
    taken: list[int] = []
    original = bullet_native.NativeWorld.advance

    def advance(self: Any, loop: Any, steps: int) -> tuple[int, int]:
        out = original(self, loop, steps)
        taken.append(out[0])
        return out

    monkeypatch.setattr(bullet_native.NativeWorld, "advance", advance)
    return taken


def _snapshot(sim: Any) -> np.ndarray:
    st = sim.state()
    ctrl = sim.controller
    parts = [
        st.positions,
        st.velocities,
        st.rotations,
        st.angular_velocities,
        sim._rpm,
        ctrl.last_acceleration,
        ctrl.lead.state,
    ]
    if hasattr(ctrl, "_integral"):
        parts.append(ctrl._integral)
    if hasattr(ctrl, "_a_hat"):
        parts.append(ctrl._a_hat)
    return np.concatenate([np.ravel(a) for a in parts] + [[st.t]])


def _fly(controller: str, compiled: bool, effects: Effects, n: int = 4) -> list[np.ndarray]:
    """Stretches of 1 to 5 steps with a disturbance, a relocation and velocity
    feed-forward; a snapshot of the state and the controller's memory after each."""
    rng = np.random.default_rng(3)
    start = np.column_stack([0.6 * np.arange(n), np.zeros(n), np.full(n, 0.4)])
    out = []
    options: dict[str, Any] = {"effects": effects}
    if controller == "pid":
        options["pid"] = PIDGains(ki_xy=0.4, ki_z=0.6)
    with make_backend("pybullet", n, controller, **options) as sim:
        if not compiled:
            sim.loop = None
        sim.reset(start, yaws=np.linspace(-0.5, 0.5, n))
        for stretch in range(120):
            target = start + rng.uniform(-0.5, 0.5, size=(n, 3)) + [0.0, 0.0, 0.5]
            sp: Any = target
            if stretch % 4 == 1:
                sp = Setpoints(target, rng.uniform(-0.3, 0.3, size=(n, 3)))
            if stretch == 30:
                sim.set_disturbance(1, [0.8, -0.4, 0.0])
            if stretch == 50:
                sim.relocate(2, np.array([1.0, 1.0, 0.3]))
            if stretch == 70:
                sim.clear_disturbances()
            sim.advance(sp, int(rng.integers(1, 6)))
            out.append(_snapshot(sim))
    return out


@pytest.mark.parametrize(
    ("controller", "effects"),
    [
        ("pid", Effects()),
        ("mpc", Effects()),
        ("pid", Effects(downwash=True, motor_time_constant=0.03)),
    ],
)
def test_advance_is_bitwise_stepping(
    controller: str, effects: Effects, compiled_steps: list[int]
) -> None:
    compiled = _fly(controller, True, effects)
    assert sum(compiled_steps) > 150  # most steps ran compiled (the MPC solves do not)
    stepped = _fly(controller, False, effects)
    assert np.ptp(np.array(compiled)[:, :12]) > 0.3  # the drones flew (the test can fail)
    for k, (a, b) in enumerate(zip(compiled, stepped, strict=True)):
        assert np.array_equal(a, b), f"stretch {k}: max difference {np.abs(a - b).max()}"


@pytest.mark.parametrize("controller", ["pid", "mpc"])
def test_a_run_with_avoidance_is_the_same_compiled_or_stepped(
    controller: str, compiled_steps: list[int], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Three lost drones crossing (the filter acts): the same events, samples, least
    separation and filter counts with and without the compiled steps."""
    spec = replace(
        make_spec("stress-crossing"), backend="pybullet", controller=controller, max_time_s=6.0
    )
    compiled = simulate(spec)
    assert sum(compiled_steps) > 300
    monkeypatch.setattr(pybullet_module, "RigidLoop", lambda *args: None)
    del compiled_steps[:]
    stepped = simulate(spec)
    assert not compiled_steps  # stepped: no compiled call
    avoid = compiled.backend_stats["avoidance"]
    assert avoid["filtered_steps"] > 10
    assert compiled.events == stepped.events
    assert compiled.positions == stepped.positions
    assert compiled.min_separation_m == stepped.min_separation_m
    assert avoid == {
        **stepped.backend_stats["avoidance"],
        "mean_solve_ms": avoid["mean_solve_ms"],
        "max_solve_ms": avoid["max_solve_ms"],
    }
