"""The C kernels of sim.native_rigid against the NumPy code they replace."""

from __future__ import annotations

import numpy as np
import pytest

from swarmdes.sim import native_rigid
from swarmdes.sim.controllers.attitude import AttitudeGains, LeadFilter
from swarmdes.sim.controllers.inner_model import _fit_lag, step_response
from swarmdes.sim.crazyflie import CrazyflieParams, FlightLimits
from swarmdes.sim.dynamics import quat_to_rotation

DT = 1.0 / 240.0


@pytest.fixture
def lib():
    lib = native_rigid.library()
    if lib is None:
        pytest.skip("compiled kernels off (SWARMDES_NATIVE=0 or no gcc)")
    return lib


def test_lead_filter_is_bitwise_the_numpy_filter(lib):
    rng = np.random.default_rng(1)
    fast, slow = LeadFilter(0.09, 0.03, DT), LeadFilter(0.09, 0.03, DT)
    slow._native = None
    fast.reset(5)
    slow.reset(5)
    assert fast._native is not None
    outs = []
    for _ in range(400):
        u = rng.normal(size=(5, 3))
        a, b = fast(u), slow(u)
        assert np.array_equal(a, b)
        outs.append(a)
    assert np.array_equal(fast.state, slow.state)
    assert len({id(o) for o in outs}) == len(outs)  # fresh arrays, not one buffer


def test_rotation_and_body_rates_match_numpy(lib):
    rng = np.random.default_rng(2)
    n = 50
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    rot = np.empty((n, 3, 3))
    lib.sw_quat_rot(n, q.ctypes.data, rot.ctypes.data)
    assert rot == pytest.approx(quat_to_rotation(q), abs=1e-15)
    rows = np.column_stack([rng.normal(size=(n, 3)), q, rng.normal(size=(n, 6))])
    pos, vel, r2, om = (np.empty(s) for s in ((n, 3), (n, 3), (n, 3, 3), (n, 3)))
    lib.sw_states(
        n, rows.ctypes.data, pos.ctypes.data, vel.ctypes.data, r2.ctypes.data, om.ctypes.data
    )
    assert np.array_equal(pos, rows[:, :3]) and np.array_equal(vel, rows[:, 7:10])
    assert np.array_equal(r2, rot)
    assert om == pytest.approx((rows[:, None, 10:13] @ rot)[:, 0, :], abs=1e-14)


@pytest.mark.parametrize(("axis", "seconds"), [(0, 0.4), (1, 0.4), (2, 0.1)])
@pytest.mark.parametrize("lead", [False, True])
def test_step_response_matches_the_numpy_loop(lib, axis, seconds, lead):
    prm, lim, gains = CrazyflieParams(), FlightLimits(), AttitudeGains()

    def filt():
        return LeadFilter(0.09, 0.03, DT) if lead else None

    fast = step_response(axis, prm, lim, gains, DT, seconds, lead=filt())
    slow = step_response(axis, prm, lim, gains, DT, seconds, lead=filt(), native=False)
    assert fast == pytest.approx(slow, abs=1e-12)
    # The identified lag is a grid point: rounding does not move it.
    assert _fit_lag(fast, DT)[0] == _fit_lag(slow, DT)[0]
    if axis < 2:
        assert abs(fast).max() > 0.5  # the drone did respond (the test can fail)


def test_step_response_with_substeps(lib):
    prm, lim, gains = CrazyflieParams(), FlightLimits(), AttitudeGains()
    fast = step_response(0, prm, lim, gains, DT, 0.2, substeps=3)
    slow = step_response(0, prm, lim, gains, DT, 0.2, substeps=3, native=False)
    assert fast == pytest.approx(slow, abs=1e-12)


def test_slot_pool_hands_out_each_slot_once():
    pool = native_rigid.SlotPool((2, 3), slots=4)
    seen = []
    for k in range(10):
        arr, addr = pool.take()
        assert arr.shape == (2, 3) and arr.ctypes.data == addr
        arr[...] = k
        seen.append(arr)
    assert [int(a[0, 0]) for a in seen] == list(range(10))
