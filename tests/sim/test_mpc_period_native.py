"""The MPC's compiled period (sim.controllers.mpc_native) against the NumPy path: the
same instances judged failing, the same QP data, the same plans bit for bit, on random
states of the three prediction models."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

pytest.importorskip("daqp")

from swarmdes.sim.controllers import MPCConfig, MPCController
from swarmdes.sim.controllers import mpc as mpc_module
from swarmdes.sim.controllers.inner_model import PlantResponse
from swarmdes.sim.controllers.mpc_native import _choose_fused, mpc_library
from swarmdes.sim.controllers.state import Setpoints, SwarmState

pytestmark = pytest.mark.skipif(
    mpc_library() is None, reason="no compiled path: gcc missing or SWARMDES_NATIVE=0"
)

#: kinematic (one plain group), twin (lag and drag on x, y; drag on z), and a lag only
RESPONSES = [None, PlantResponse(0.045, 0.35, 0.2), PlantResponse(0.06, 0.0, 0.0)]


def _state(pos: Any, vel: Any) -> SwarmState:
    n = pos.shape[0]
    return SwarmState(0.0, pos, vel, None, np.tile(np.eye(3), (n, 1, 1)), np.zeros((n, 3)))


def _controller(
    monkeypatch: pytest.MonkeyPatch, path: str, response: PlantResponse | None, **config: Any
) -> MPCController:
    """A controller on ``path``: numpy, compiled (DAQP's Python wrapper) or
    compiled+daqp-c."""
    with monkeypatch.context() as m:
        if path == "numpy":
            m.setattr(mpc_module, "mpc_library", lambda: None)
        elif path == "compiled":
            m.setattr(mpc_module, "daqp_c_api", lambda lib: None)
        ctl = MPCController(MPCConfig(**config), plant_response=response)
        ctl.reset(8)
    assert ctl.period_path == path
    return ctl


def _random_flight(ctls: list[MPCController], seed: int, steps: int = 60) -> list[list[Any]]:
    """The same random states, setpoints and lag estimates into every controller; per
    controller and period: (plan, method, violation, instances so far)."""
    rng = np.random.default_rng(seed)
    n = ctls[0].n_drones
    out: list[list[Any]] = [[] for _ in ctls]
    for k in range(steps):
        pos = rng.uniform(-1.0, 1.0, (n, 3))
        # mostly near the setpoint (the shortcut), some far or fast (constrained); every
        # third period the whole swarm holds
        quiet = k % 3 == 1
        far = (rng.random(n) < 0.3) & (not quiet)
        near = rng.normal(0, 0.02, (n, 3))
        target = pos + np.where(far[:, None], rng.normal(0, 3.0, (n, 3)), near)
        fast = (rng.random(n) < 0.2) & (not quiet)
        vel = rng.normal(0, 0.05 if quiet else 0.3, (n, 3)) * np.where(fast, 4.0, 1.0)[:, None]
        vref = rng.normal(0, 0.3, (n, 3)) if k % 3 == 0 else None
        a_hat = rng.normal(0, 0.1 if quiet else 1.0, (n, 3))
        for c, rec in zip(ctls, out, strict=True):
            c._a_hat = a_hat.copy()
            res = c.solve(k / 48, _state(pos, vel), Setpoints(target, vref))
            rec.append((res.plan, res.method, res.max_violation, c.n_qp_instances))
    return out


@pytest.mark.parametrize(
    ("response", "horizon"), [*((r, 20) for r in RESPONSES), (None, 11), (RESPONSES[1], 7)]
)
def test_compiled_period_equals_numpy_bit_for_bit(
    monkeypatch: pytest.MonkeyPatch, response: PlantResponse | None, horizon: int
) -> None:
    ref = _controller(monkeypatch, "numpy", response, horizon=horizon)
    com = _controller(monkeypatch, "compiled", response, horizon=horizon)
    a, b = _random_flight([ref, com], seed=15)
    methods = [r[1] for r in a]
    assert 10 < methods.count("qp") < len(methods)  # both branches are exercised
    for (pa, ma, va, na), (pb, mb, vb, nb) in zip(a, b, strict=True):
        assert np.array_equal(pa, pb)
        assert ma == mb and na == nb  # the same instances went to the solver
        assert vb == pytest.approx(va, abs=1e-12)
    assert ref.stats()["qp_iterations"] == com.stats()["qp_iterations"] > 0
    assert com._native is not None and ref._native is None


@pytest.mark.parametrize("response", RESPONSES)
def test_the_failing_instances_are_those_numpy_judges_failing(
    monkeypatch: pytest.MonkeyPatch, response: PlantResponse | None
) -> None:
    ctl = _controller(monkeypatch, "compiled", response)
    rng = np.random.default_rng(4)
    kernel = ctl._native
    assert kernel is not None
    judged = 0
    for _ in range(30):
        pos = rng.uniform(-1.0, 1.0, (8, 3))
        target = pos + rng.normal(0, 0.6, (8, 3))
        vel = rng.normal(0, 0.5, (8, 3))
        ctl._a_hat = rng.normal(0, 1.0, (8, 3))
        ctl.solve(0.0, _state(pos, vel), Setpoints(target))
        x = np.stack([(pos - target).reshape(-1), vel.reshape(-1), np.zeros(24)])
        for q, group in enumerate(ctl._groups):
            xg = x if group.cols is None else x[:, group.cols]
            if group.qp.lagged:
                xg = np.vstack([xg, ctl._a_hat.reshape(-1)[group.cols]])
            y = group.free @ xg
            want = np.flatnonzero((np.abs(y - group.centre) > group.radius).any(axis=0))
            assert np.array_equal(kernel.failing(q), want)
            judged += want.size
            # the QP data of those instances are the NumPy path's
            rows = np.empty((group.m, group.qp.horizon))
            np.matmul(group.qp.gradient_gain, xg, out=rows.T)  # as the NumPy path does
            assert np.array_equal(group.rows_g[want], rows[want])
    assert judged > 20


def test_the_products_reproduce_numpy_on_fresh_states(monkeypatch: pytest.MonkeyPatch) -> None:
    lib = mpc_library()
    assert lib is not None
    ctl = _controller(monkeypatch, "compiled", RESPONSES[1])
    fused = _choose_fused(lib, ctl._groups)
    assert ctl._native is not None and ctl._native.fused == fused
    fn = lib.swarmdes_mpc_product
    rng = np.random.default_rng(99)
    for group in ctl._groups:
        a = np.ascontiguousarray(group.free)
        x = rng.normal(size=(a.shape[1], group.m))
        out = np.empty((a.shape[0], group.m))
        fn(int(fused), a.ctypes.data, a.shape[0], a.shape[1], x.ctypes.data, group.m,
           out.ctypes.data)  # fmt: skip
        want = a @ x
        assert np.max(np.abs(out - want)) <= 1e-12 * np.max(np.abs(want))
        if fused or not lib.swarmdes_mpc_has_fma():  # the probe's pick is exact here
            assert np.array_equal(out, want)


def test_without_the_shortcut_every_instance_is_solved_alike(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    ref = _controller(monkeypatch, "numpy", RESPONSES[1], shortcut=False)
    com = _controller(monkeypatch, "compiled", RESPONSES[1], shortcut=False)
    a, b = _random_flight([ref, com], seed=2, steps=8)
    for ra, rb in zip(a, b, strict=True):
        assert np.array_equal(ra[0], rb[0]) and ra[1] == rb[1] == "qp"
    assert com.n_qp_instances == 8 * 24


def test_a_failed_solve_falls_back_alike(monkeypatch: pytest.MonkeyPatch) -> None:
    # one iteration is not enough: DAQP fails even from scratch, and the group's plans
    # become the clipped LQR plans in both paths
    paths = ("numpy", "compiled", "compiled+daqp-c")
    ctls = [_controller(monkeypatch, p, None, solver_options={"iter_limit": 1}) for p in paths]
    out = _random_flight(ctls, seed=8, steps=10)
    for rec in out[1:]:
        for ra, rb in zip(out[0], rec, strict=True):
            assert np.array_equal(ra[0], rb[0])
            assert rb[2] == pytest.approx(ra[2], abs=1e-12)
    fails = [c.stats()["qp_failures"] for c in ctls]
    assert fails[0] == fails[1] == fails[2] > 0


def test_the_plan_of_the_last_result_is_kept(monkeypatch: pytest.MonkeyPatch) -> None:
    ctl = _controller(monkeypatch, "compiled+daqp-c", None)
    pos = np.zeros((8, 3))
    first = ctl.solve(0.0, _state(pos, pos), Setpoints(pos + 3.0))
    kept = first.plan.copy()
    ctl.solve(1 / 48, _state(pos + 1.0, pos), Setpoints(pos))
    assert np.array_equal(first.plan, kept)  # not a view of the kernel's buffer
    assert ctl.last_result is not None and not np.array_equal(ctl.last_result.plan, kept)
    assert np.array_equal(ctl.last_result.accelerations, ctl.last_result.plan[0])


@pytest.mark.parametrize("horizon", [20, 11])
def test_the_vectorised_test_equals_the_scalar_one(
    monkeypatch: pytest.MonkeyPatch, horizon: int
) -> None:
    vec = _controller(monkeypatch, "compiled+daqp-c", RESPONSES[1], horizon=horizon)
    sca = _controller(monkeypatch, "compiled+daqp-c", RESPONSES[1], horizon=horizon)
    assert vec._native is not None and sca._native is not None
    if not vec._native.struct.simd:
        pytest.skip("no AVX2 (or products not fused): the scalar test is the only one")
    sca._native.struct.simd = 0
    a, b = _random_flight([vec, sca], seed=21, steps=30)
    for ra, rb in zip(a, b, strict=True):
        assert np.array_equal(ra[0], rb[0]) and ra[1:] == rb[1:]


def test_a_horizon_beyond_the_kernel_runs_on_the_numpy_path() -> None:
    """The kernel's stack buffers hold MAX_HORIZON steps: a longer horizon is the NumPy
    path's (as without gcc), not an error at reset."""
    from swarmdes.sim.controllers.mpc_native_c import MAX_HORIZON

    ctl = MPCController(MPCConfig(horizon=MAX_HORIZON + 1))
    ctl.reset(1)
    assert ctl.period_path == "numpy"
    pos = np.zeros((1, 3))
    res = ctl.solve(0.0, _state(pos, pos), Setpoints(pos + 0.5))
    assert res.plan.shape == (MAX_HORIZON + 1, 1, 3) and res.accelerations[0, 0] > 0.0
