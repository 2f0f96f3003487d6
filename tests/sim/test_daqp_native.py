"""DAQP's C functions called from the MPC's compiled period (sim.controllers.daqp_native)
against DAQP's Python wrapper and CasADi's qpOASES, and the guard that keeps them to the
DAQP release whose layout the code was written for."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

pytest.importorskip("daqp")
pytest.importorskip("casadi")

import daqp

from swarmdes.sim.controllers import MPCConfig, MPCController, daqp_native
from swarmdes.sim.controllers import mpc as mpc_module
from swarmdes.sim.controllers.daqp_native import (
    PINNED_VERSION,
    DaqpApi,
    _layout_holds,
    daqp_c_api,
    daqp_version,
)
from swarmdes.sim.controllers.mpc_native import MpcKernel, mpc_library
from swarmdes.sim.controllers.qp import build_condensed_qp
from swarmdes.sim.controllers.qp_casadi import CasadiInstances
from swarmdes.sim.controllers.qp_daqp import DEFAULT_SETTINGS, DaqpInstances
from swarmdes.sim.controllers.qp_group import InstanceGroup
from swarmdes.sim.controllers.state import Setpoints, SwarmState

LIB = mpc_library()
pytestmark = [
    pytest.mark.skipif(LIB is None, reason="no compiled path: gcc missing or SWARMDES_NATIVE=0"),
    pytest.mark.skipif(
        daqp_version(daqp) != PINNED_VERSION, reason=f"daqp is not {PINNED_VERSION}"
    ),
]
MODELS = [(0.0, 0.0), (0.0, 0.35), (0.045, 0.35)]  # plain, drag, lag and drag


def _kernel(lag: float, drag: float, m: int, rng: np.random.Generator) -> MpcKernel:
    """Every instance solved (no shortcut), DAQP from C; random boxes and speed limits
    per instance (the kernel relaxes the speed rows as the MPC does)."""
    assert LIB is not None
    api = daqp_c_api(LIB)
    assert api is not None
    qp = build_condensed_qp(MPCConfig(), lag, drag)
    lower, upper = -rng.uniform(0.5, 3.0, m), rng.uniform(0.5, 3.0, m)
    group = InstanceGroup("_t", qp, None, lower, upper, rng.uniform(0.2, 1.5, m))
    return MpcKernel(LIB, [group], m // 3, False, api, dict(DEFAULT_SETTINGS))


def _states(kernel: MpcKernel, rng: np.random.Generator, scale: float = 1.0) -> None:
    n = kernel.n_drones
    kernel.pos[...] = rng.normal(0, 3.0 * scale, (n, 3))
    kernel.sp[...] = 0.0
    kernel.vel[...] = rng.normal(0, 1.0 * scale, (n, 3))
    kernel.vref[...] = rng.normal(0, 0.3, (n, 3))
    kernel.a_hat[...] = rng.normal(0, 1.0, (n, 3))
    kernel.struct.has_vref = 1


def _rows(kernel: MpcKernel) -> tuple[Any, ...]:
    """The instances' QP data as (horizon, m) arrays: g, lba, uba, lbx, ubx."""
    group = kernel.groups[0]
    n = group.qp.horizon
    lo, up = group.rows_lower, group.rows_upper
    return group.rows_g.T, lo[:, n:].T, up[:, n:].T, lo[:, :n].T, up[:, :n].T


def _python_daqp(kernel: MpcKernel) -> DaqpInstances:
    g = kernel.groups[0]
    return DaqpInstances(g.qp, g.rows_g, g.rows_upper, g.rows_lower)


@pytest.mark.parametrize(("lag", "drag"), MODELS)
def test_c_daqp_equals_the_python_wrapper_and_qpoases(lag: float, drag: float) -> None:
    rng = np.random.default_rng(15)
    m = 48
    kernel = _kernel(lag, drag, m, rng)
    _states(kernel, rng)
    assert kernel.run()[0] == m
    c_plans = kernel._sols[0].T.copy()
    py_plans = _python_daqp(kernel).solve(np.arange(m))
    assert np.max(np.abs(c_plans - py_plans)) < 1e-9
    g, lba, uba, lbx, ubx = _rows(kernel)
    qp = kernel.groups[0].qp
    ref = CasadiInstances(qp, "_c", "qpoases", "instances", {}).solve_all(
        g, lba, uba, lbx, ubx, np.zeros_like(g)
    )
    assert np.max(np.abs(c_plans - ref)) < 1e-6
    # the test has teeth: most instances have an active constraint
    free = -qp.hessian_inverse @ g
    dv = qp.constraint @ free
    outside = ((free < lbx - 1e-6) | (free > ubx + 1e-6)).any(axis=0) | (
        (dv < lba - 1e-6) | (dv > uba + 1e-6)
    ).any(axis=0)
    assert outside.sum() > m // 2
    assert kernel.daqp_counts() == (kernel.struct.groups[0].iterations, 0)


def test_c_daqp_hot_starts_as_the_wrapper_does() -> None:
    # drifting instances re-solved: each workspace starts from its last active set,
    # takes the wrapper's iterations, and lands on qpOASES's optimum
    rng = np.random.default_rng(3)
    m = 24
    kernel = _kernel(0.045, 0.35, m, rng)
    _states(kernel, rng)
    base = (kernel.pos.copy(), kernel.vel.copy())
    wrapper: DaqpInstances | None = None
    qp = kernel.groups[0].qp
    ref = CasadiInstances(qp, "_h", "qpoases", "instances", {})
    hot, cold = [], []
    for k in range(12):
        kernel.pos[...] = base[0] * (1.0 + 0.1 * np.sin(k)) + rng.normal(0, 0.05, base[0].shape)
        kernel.vel[...] = base[1] + rng.normal(0, 0.05, base[1].shape)
        before = kernel.struct.groups[0].iterations
        kernel.run()
        c_iter = kernel.struct.groups[0].iterations - before
        c_plans = kernel._sols[0].T.copy()
        if wrapper is None:
            wrapper = _python_daqp(kernel)
        w_before = wrapper.iterations
        py_plans = wrapper.solve(np.arange(m))
        assert wrapper.iterations - w_before == c_iter
        assert np.max(np.abs(c_plans - py_plans)) < 1e-9
        g, lba, uba, lbx, ubx = _rows(kernel)
        assert np.max(np.abs(c_plans - ref.solve_all(g, lba, uba, lbx, ubx, 0 * g))) < 1e-6
        scratch = _python_daqp(kernel)
        scratch.solve(np.arange(m))
        hot.append(c_iter)
        cold.append(scratch.iterations)
    assert sum(hot[1:]) < 0.5 * sum(cold[1:])  # the hot start saves most iterations


def test_c_daqp_in_closed_loop_equals_the_wrapper(monkeypatch: pytest.MonkeyPatch) -> None:
    def flight(path_api: bool) -> tuple[MPCController, list[Any]]:
        with monkeypatch.context() as mp:
            if not path_api:
                mp.setattr(mpc_module, "daqp_c_api", lambda lib: None)
            ctl = MPCController(MPCConfig())
            ctl.reset(4)
        pos = np.zeros((4, 3))
        pos[:, 0] = np.arange(4)
        vel = np.zeros((4, 3))
        target = pos + np.array([[3.0, -2.5, 0.8], [0.02, 0, 0], [0, 0, 0], [0, 0, 0]])
        plans = []
        for k in range(40):
            st = SwarmState(k / 48, pos, vel, None, np.tile(np.eye(3), (4, 1, 1)), 0 * pos)
            res = ctl.solve(k / 48, st, Setpoints(target))
            plans.append(res.plan)
            a = res.accelerations
            pos, vel = pos + vel / 48 + 0.5 * a / 48**2, vel + a / 48
        return ctl, plans

    c_ctl, c_plans = flight(True)
    p_ctl, p_plans = flight(False)
    assert c_ctl.period_path == "compiled+daqp-c" and p_ctl.period_path == "compiled"
    assert np.max(np.abs(np.array(c_plans) - np.array(p_plans))) < 1e-9
    cs, ps = c_ctl.stats(), p_ctl.stats()
    assert cs["qp_iterations"] == ps["qp_iterations"] > 0 and cs["n_qp_solves"] > 10


def test_the_layout_check_passes_on_the_pinned_release() -> None:
    assert LIB is not None
    assert daqp_version(daqp) == PINNED_VERSION
    assert _layout_holds(LIB, DaqpApi(daqp.__file__), daqp)


def test_another_daqp_version_keeps_the_python_wrapper(monkeypatch: pytest.MonkeyPatch) -> None:
    assert LIB is not None
    monkeypatch.setattr(daqp_native, "_CHECKED", {})
    monkeypatch.setattr(daqp, "__version__", "0.10.0", raising=False)
    assert daqp_version(daqp) == "0.10.0"
    assert daqp_c_api(LIB) is None
    ctl = MPCController(MPCConfig())
    ctl.reset(2)
    assert ctl.period_path == "compiled" and ctl._groups[0].daqp is not None
    monkeypatch.setattr(daqp_native, "_CHECKED", {})
    monkeypatch.delattr(daqp, "__version__", raising=False)
    assert daqp_c_api(LIB) is not None  # back on the pinned one


def test_the_environment_turns_the_c_path_off(monkeypatch: pytest.MonkeyPatch) -> None:
    assert LIB is not None
    monkeypatch.setenv("SWARMDES_DAQP_C", "0")
    assert daqp_c_api(LIB) is None
    monkeypatch.delenv("SWARMDES_DAQP_C")
    assert daqp_c_api(LIB) is not None


def test_settings_are_converted_as_the_wrapper_converts_them() -> None:
    """An integer setting given as a float (``iter_limit=100.7``) is truncated, as
    :attr:`daqp.Model.settings` does, not refused: the compiled period accepts what the
    wrapper's path accepts."""
    assert LIB is not None
    api = daqp_c_api(LIB)
    assert api is not None
    given = {"iter_limit": 100.7, "cycle_tol": 4.0, "primal_tol": 1}
    s = api.settings(given)
    model = daqp.Model()
    model.settings = given
    want = model.settings
    assert (s.iter_limit, s.cycle_tol, s.primal_tol) == (100, 4, 1.0)
    assert all(getattr(s, k) == want[k] for k in given)
    ctl = MPCController(MPCConfig(solver_options=given))
    ctl.reset(1)
    assert ctl.period_path == "compiled+daqp-c"
