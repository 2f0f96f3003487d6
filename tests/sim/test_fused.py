"""The compiled inner loop and rotor wrench (C, run-time gcc) compute what NumPy computes."""

from __future__ import annotations

import numpy as np
import pytest

from swarmdes.sim import native_rigid
from swarmdes.sim.controllers import AttitudeController, SwarmState
from swarmdes.sim.controllers.fused import fused_kernel, plant_kernel
from swarmdes.sim.crazyflie import CrazyflieParams, FlightLimits
from swarmdes.sim.dynamics import quat_to_rotation


def _compiled() -> None:
    if native_rigid.library() is None:
        pytest.skip("compiled kernels off (SWARMDES_NATIVE=0 or no gcc)")


def _random_state(rng: np.random.Generator, n: int) -> SwarmState:
    q = rng.normal(size=(n, 4)) * [0.2, 0.2, 1.0, 1.0]
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    pos = np.column_stack([rng.uniform(-1, 1, (n, 2)), rng.uniform(0.0, 1.5, n)])
    return SwarmState(
        0.0, pos, rng.normal(size=(n, 3)), None, quat_to_rotation(q), rng.normal(size=(n, 3))
    )


def test_fused_kernel_matches_the_numpy_inner_loop():
    _compiled()
    ctl = AttitudeController(CrazyflieParams(), FlightLimits())
    assert ctl.kernel is not None
    rng = np.random.default_rng(7)
    n = 12
    for _ in range(20):
        state = _random_state(rng, n)
        # Ordinary, saturating (tilt cap, rotor limits) and free-fall commands.
        acc = rng.normal(size=(n, 3)) * 3.0
        acc[0] = [20.0, 0.0, 0.0]
        acc[1] = [0.0, 0.0, -20.0]
        yaws = rng.uniform(-3, 3, size=n)
        fast = ctl.rpm(state, acc, yaws)
        slow = ctl.rpm_numpy(state, acc, yaws)
        assert fast == pytest.approx(slow, rel=1e-12, abs=1e-9)
        # The wrapper (addresses asked per call) is the same kernel.
        out = np.empty((n, 4))
        heading = np.column_stack([np.cos(yaws), np.sin(yaws), np.zeros(n)])
        ctl.kernel(acc, heading, state.rotations, state.angular_velocities, out, ctl.consts)
        assert np.array_equal(out, fast)


def test_compiled_outputs_are_fresh_arrays():
    _compiled()
    ctl = AttitudeController(CrazyflieParams(), FlightLimits())
    rng = np.random.default_rng(3)
    state = _random_state(rng, 4)
    first = ctl.rpm(state, rng.normal(size=(4, 3)), np.zeros(4))
    kept = first.copy()
    for _ in range(300):  # past the end of a pool's chunk
        ctl.rpm(state, rng.normal(size=(4, 3)), np.zeros(4))
    assert np.array_equal(first, kept)


def test_the_hinted_state_is_read_in_place():
    _compiled()
    ctl = AttitudeController(CrazyflieParams(), FlightLimits())
    rng = np.random.default_rng(5)
    state = _random_state(rng, 3)
    acc = rng.normal(size=(3, 3))
    plain = ctl.rpm(state, acc, np.zeros(3)).copy()
    ctl.plant_hint = (state, state.rotations.ctypes.data, state.angular_velocities.ctypes.data)
    assert np.array_equal(ctl.rpm(state, acc, np.zeros(3)), plain)
    other = _random_state(rng, 3)  # not the hinted one: copied, not read in place
    assert ctl.rpm(other, acc, np.zeros(3)) == pytest.approx(
        ctl.rpm_numpy(other, acc, np.zeros(3)), rel=1e-12
    )


def test_without_the_compiled_path_numpy_runs(monkeypatch):
    monkeypatch.setenv("SWARMDES_NATIVE", "0")
    for cached in (native_rigid.library, fused_kernel, plant_kernel):
        cached.cache_clear()
    try:
        ctl = AttitudeController(CrazyflieParams(), FlightLimits())
        assert ctl.kernel is None and plant_kernel() is None
        rot = np.broadcast_to(np.eye(3), (2, 3, 3)).copy()
        state = SwarmState(0.0, np.zeros((2, 3)), np.zeros((2, 3)), None, rot, np.zeros((2, 3)))
        rpm = ctl.rpm(state, np.zeros((2, 3)), np.zeros(2))
        assert rpm == pytest.approx(np.full((2, 4), CrazyflieParams().hover_rpm))
    finally:
        for cached in (native_rigid.library, fused_kernel, plant_kernel):
            cached.cache_clear()


def test_compiled_plant_wrench_matches_numpy():
    pytest.importorskip("pybullet")
    _compiled()
    from swarmdes.sim.backends import make_backend
    from swarmdes.sim.crazyflie import Effects

    rng = np.random.default_rng(11)
    n = 6
    for eff in (
        Effects(),
        Effects(motor_time_constant=0.03, downwash=True),
        Effects.none(),
    ):
        with make_backend("pybullet", n, "pid", effects=eff) as sim:
            assert sim.kernel is not None
            for k in range(10):
                state = _random_state(rng, n)
                state.positions[:, 2] = rng.uniform(0.0, 0.5 if k % 2 else 3.0, n)
                if k % 3 == 0:
                    sim.set_disturbance(int(rng.integers(n)), rng.normal(size=3))
                cmd = rng.uniform(-1000.0, 25000.0, size=(n, 4))
                start = sim._rpm.copy()
                fast = sim._wrench(cmd, state)
                lagged = sim._rpm.copy()
                sim._rpm[:] = start
                slow = sim._wrench_numpy(cmd, state)
                assert np.array_equal(sim._rpm, lagged)
                assert fast[0] == pytest.approx(slow[0], rel=1e-12, abs=1e-15)
                assert fast[1] == pytest.approx(slow[1], rel=1e-12, abs=1e-18)
