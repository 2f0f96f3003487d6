"""The MPC's direct DAQP path against CasADi's qpOASES, and the NumPy linear algebra of
the condensation against SciPy's."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("daqp")
pytest.importorskip("casadi")

from swarmdes.foundation.errors import MissingExtraError
from swarmdes.sim.controllers import MPCConfig, MPCController
from swarmdes.sim.controllers.qp import (
    axis_model,
    build_condensed_qp,
    expm,
    solve_dare,
)
from swarmdes.sim.controllers.qp_casadi import CasadiInstances
from swarmdes.sim.controllers.qp_daqp import DaqpInstances
from swarmdes.sim.controllers.state import Setpoints, SwarmState

SRC = Path(__file__).resolve().parents[2] / "src"
MODELS = [(0.0, 0.0), (0.0, 0.35), (0.045, 0.35)]  # plain, drag, lag and drag


def _state(positions, velocities=None) -> SwarmState:
    pos = np.atleast_2d(np.asarray(positions, dtype=float))
    n = pos.shape[0]
    vel = np.zeros((n, 3)) if velocities is None else np.atleast_2d(velocities).astype(float)
    return SwarmState(
        0.0, pos, vel, np.zeros((n, 3)), np.tile(np.eye(3), (n, 1, 1)), np.zeros((n, 3))
    )


def _random_instances(qp, m, rng):
    """Gradients from random states through the real condensation and random (feasible)
    bounds: the box around 0, the speed rows around the reachable velocity changes."""
    nx = 4 if qp.lagged else 3
    x = rng.normal(size=(nx, m)) * np.array([3.0, 1.0, 0.3, 1.0][:nx])[:, None]
    g = qp.gradient_gain @ x
    n = qp.horizon
    lo, hi = -rng.uniform(0.5, 3.0, m), rng.uniform(0.5, 3.0, m)
    lbx, ubx = np.tile(lo, (n, 1)), np.tile(hi, (n, 1))
    vmax = rng.uniform(0.2, 1.5, m)
    # relaxed as the MPC does: never tighter than what the box can reach
    lba = np.minimum(-vmax - x[1], qp.constraint @ ubx)
    uba = np.maximum(vmax - x[1], qp.constraint @ lbx)
    return g, lba, uba, lbx, ubx


def _daqp(qp, g, lba, uba, lbx, ubx):
    m = g.shape[1]
    rows_g = np.ascontiguousarray(g.T)
    upper = np.ascontiguousarray(np.vstack([ubx, uba]).T)
    lower = np.ascontiguousarray(np.vstack([lbx, lba]).T)
    return DaqpInstances(qp, rows_g, upper, lower), np.arange(m)


@pytest.mark.parametrize(("lag", "drag"), MODELS)
def test_daqp_equals_qpoases_on_random_instances_of_the_condensed_qp(lag, drag):
    rng = np.random.default_rng(15)
    qp = build_condensed_qp(MPCConfig(), lag, drag)
    m = 64
    g, lba, uba, lbx, ubx = _random_instances(qp, m, rng)
    solver, cols = _daqp(qp, g, lba, uba, lbx, ubx)
    u = solver.solve(cols)
    ref = CasadiInstances(qp, "_t", "qpoases", "instances", {}).solve_all(
        g, lba, uba, lbx, ubx, np.zeros_like(g)
    )
    assert np.max(np.abs(u - ref)) < 1e-6
    # the test has teeth: most instances have an active constraint
    free = -qp.hessian_inverse @ g
    dv = qp.constraint @ free
    outside = ((free < lbx - 1e-6) | (free > ubx + 1e-6)).any(axis=0) | (
        (dv < lba - 1e-6) | (dv > uba + 1e-6)
    ).any(axis=0)
    assert outside.sum() > m // 2
    assert solver.failures == 0


def test_daqp_hot_start_follows_changing_instances_like_qpoases():
    # the same instances re-solved with drifting data: each model starts from its last
    # active set, and must still land on qpOASES's optimum
    rng = np.random.default_rng(3)
    qp = build_condensed_qp(MPCConfig())
    g, lba, uba, lbx, ubx = _random_instances(qp, 16, rng)
    solver, cols = _daqp(qp, g, lba, uba, lbx, ubx)
    ref = CasadiInstances(qp, "_h", "qpoases", "instances", {})
    for k in range(12):
        gk = g * (1.0 + 0.2 * np.sin(k)) + 5.0 * rng.normal(size=g.shape)
        solver.gradients[:] = gk.T
        u = solver.solve(cols)
        r = ref.solve_all(gk, lba, uba, lbx, ubx, np.zeros_like(gk))
        assert np.max(np.abs(u - r)) < 1e-6


def test_a_constrained_instance_is_solved_with_its_constraints_active():
    qp = build_condensed_qp(MPCConfig())
    n = qp.horizon
    x = np.array([[-4.0], [0.0], [0.0]])  # 4 m behind the reference, at rest
    g = qp.gradient_gain @ x
    lbx, ubx = np.full((n, 1), -2.0), np.full((n, 1), 2.0)
    lba, uba = np.full((n, 1), -0.5), np.full((n, 1), 0.5)  # reached after 12 steps
    free = qp.gain @ x
    assert free.max() > 2.0  # the unconstrained plan leaves the box
    solver, cols = _daqp(qp, g, lba, uba, lbx, ubx)
    u = solver.solve(cols)[:, 0]
    dv = qp.constraint @ u
    assert np.all(u <= 2.0 + 1e-9) and np.all(dv <= 0.5 + 1e-9)
    assert np.isclose(u[0], 2.0, atol=1e-9)  # accelerate at the box first ...
    assert np.isclose(dv.max(), 0.5, atol=1e-9)  # ... up to the speed limit
    # and it is the optimum: KKT holds with the multipliers of the active rows
    active_box = np.isclose(u, 2.0, atol=1e-9)
    active_speed = np.isclose(dv, 0.5, atol=1e-9)
    grad = qp.hessian @ u + g[:, 0]
    basis = np.hstack([np.eye(n)[:, active_box], qp.constraint.T[:, active_speed]])
    lam, *_ = np.linalg.lstsq(basis, -grad, rcond=None)
    assert np.allclose(basis @ lam, -grad, atol=1e-6) and np.all(lam >= -1e-6)


def test_a_failed_daqp_solve_falls_back_to_the_clipped_lqr():
    st = _state([[0.0, 0.0, 1.0]])
    sp = Setpoints(np.array([[4.0, 0.0, 1.0]]))
    ctl = MPCController(MPCConfig(solver="daqp", solver_options={"iter_limit": 1}))
    ctl.reset(1)
    res = ctl.solve(0.0, st, sp)
    stats = ctl.stats()
    assert stats["qp_failures"] > 0
    assert np.isfinite(res.plan).all()
    assert res.accelerations[0, 0] == pytest.approx(ctl.accel_upper[0])  # clipped LQR


def _flight(solver: str, steps: int = 40):
    """A few MPC periods of 4 drones, drone 0 flying far (constrained), closed loop."""
    ctl = MPCController(MPCConfig(solver=solver))
    n = 4
    ctl.reset(n)
    pos = np.zeros((n, 3))
    pos[:, 0] = np.arange(n)
    pos[:, 2] = 1.0
    vel = np.zeros((n, 3))
    target = pos.copy()
    target[0] += [3.0, -2.5, 0.8]
    target[1] += [0.02, 0.0, 0.0]
    plans = []
    for k in range(steps):
        res = ctl.solve(k / 48, _state(pos, vel), Setpoints(target))
        plans.append(res.plan)
        a = res.accelerations
        pos, vel = pos + vel / 48 + 0.5 * a / 48**2, vel + a / 48
    return ctl, np.array(plans)


def test_the_default_solver_is_daqp_and_matches_qpoases_in_closed_loop():
    ctl, plans = _flight("auto")
    assert ctl.stats()["solver"] == "daqp" and ctl.n_qp_solves > 10
    ref, ref_plans = _flight("qpoases")
    assert ref.stats()["solver"] == "casadi:qpoases"
    assert np.max(np.abs(plans - ref_plans)) < 1e-6
    # CasADi's own DAQP interface stays selectable by its prefixed name
    via, via_plans = _flight("casadi:daqp", steps=5)
    assert via.stats()["solver"] == "casadi:daqp"
    assert np.max(np.abs(via_plans - ref_plans[:5])) < 1e-5


def test_without_daqp_auto_falls_back_to_qpoases_and_daqp_names_the_extra(monkeypatch):
    _, plans = _flight("auto", steps=10)
    monkeypatch.setitem(sys.modules, "daqp", None)
    ctl, fallback = _flight("auto", steps=10)
    assert ctl.stats()["solver"] == "casadi:qpoases"
    assert np.max(np.abs(plans - fallback)) < 1e-6
    with pytest.raises(MissingExtraError, match=r"swarmdes\[sim\]"):
        MPCController(MPCConfig(solver="daqp"))


def test_the_default_mpc_imports_neither_casadi_nor_scipy():
    code = (
        "import sys, numpy as np\n"
        "from swarmdes.sim.controllers import MPCController, MPCConfig\n"
        "from swarmdes.sim.controllers.state import Setpoints, SwarmState\n"
        "c = MPCController(); c.reset(2)\n"
        "p = np.array([[0, 0, 1.0], [1, 0, 1]])\n"
        "s = SwarmState(0.0, p, np.zeros((2, 3)), np.zeros((2, 3)), np.tile(np.eye(3), (2, 1, 1)),"
        " np.zeros((2, 3)))\n"
        "assert c.solve(0.0, s, Setpoints(p + [[5, 0, 0], [0, 0, 0]])).method == 'qp'\n"
        "print(sorted(m for m in ('casadi', 'scipy', 'daqp') if m in sys.modules))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, "PYTHONPATH": str(SRC)},
    )
    assert out.stdout.split("\n")[-2] == "['daqp']"


@pytest.mark.parametrize(("lag", "drag"), [(0.0, 0.3), (0.045, 0.0), (0.045, 0.35), (0.2, 5.0)])
def test_expm_equals_scipys(lag, drag):
    scipy_linalg = pytest.importorskip("scipy.linalg")
    nx = 3 if lag > 0.0 else 2
    m = np.zeros((nx + 1, nx + 1))
    m[0, 1], m[1, 1] = 1.0, -drag
    if lag > 0.0:
        m[1, 2], m[2, 2], m[2, 3] = 1.0, -1.0 / lag, 1.0 / lag
    else:
        m[1, 2] = 1.0
    for scale in (1.0 / 48.0, 1.0, 7.0):  # inside and beyond the Taylor series' norm 1/2
        ref = scipy_linalg.expm(m * scale)
        assert np.max(np.abs(expm(m * scale) - ref)) <= 1e-13 * np.abs(ref).max()


@pytest.mark.parametrize(("lag", "drag"), [(0.0, 0.0), *MODELS[1:], (0.2, 5.0)])
@pytest.mark.parametrize("q_velocity", [8.0, 0.0])
def test_solve_dare_equals_scipys_and_solves_the_equation(lag, drag, q_velocity):
    scipy_linalg = pytest.importorskip("scipy.linalg")
    a, b = axis_model(1.0 / 48.0, lag, drag)
    nx = a.shape[0]
    q = np.zeros((nx, nx))
    q[0, 0], q[1, 1] = 64.0, q_velocity
    r = np.array([[1.0]])
    x = solve_dare(a, b, q, r)
    ref = scipy_linalg.solve_discrete_are(a, b, q, r)
    scale = np.abs(ref).max()
    assert np.max(np.abs(x - ref)) <= 1e-12 * scale
    residual = a.T @ x @ a - a.T @ x @ b @ np.linalg.solve(r + b.T @ x @ b, b.T @ x @ a) + q - x
    assert np.max(np.abs(residual)) <= 1e-13 * scale
    assert np.all(
        np.abs(np.linalg.eigvals(a - b @ np.linalg.solve(r + b.T @ x @ b, b.T @ x @ a))) < 1
    )


def test_solve_dare_refuses_an_unstabilisable_system():
    a = np.diag([1.5, 0.5])  # the unstable mode is not reached by b
    b = np.array([[0.0], [1.0]])
    with pytest.raises(ValueError, match="riccati equation"):
        solve_dare(a, b, np.eye(2), np.eye(1))


@pytest.mark.parametrize("rate", [1e-10, 1e-100])
def test_an_mpc_rate_without_a_riccati_solution_is_a_one_line_error(
    rate: float, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A rate the MPC accepts (it divides 240 Hz) but whose period has no stabilising
    Riccati solution, or overflows it, names the rate (exit 2 at the CLI, no traceback)."""
    from swarmdes.cli import main
    from swarmdes.sim.crazyflie import ParameterError

    with pytest.raises(ParameterError, match="mpc rate="):
        build_condensed_qp(MPCConfig(rate=rate))
    spec = tmp_path / "spec.toml"
    spec.write_text(f"mpc_rate_hz = {rate!r}\nmax_time_s = 0.1\n")
    assert main(["simulate", "--spec", str(spec)]) == 2
    err = capsys.readouterr().err
    assert "mpc rate=" in err and "Traceback" not in err
