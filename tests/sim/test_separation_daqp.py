"""The safety filter's direct DAQP path: the same QP, the same answer as qpOASES."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("daqp")
pytest.importorskip("casadi")

from swarmdes.foundation.errors import MissingExtraError, ModelError
from swarmdes.sim.crazyflie import FlightLimits
from swarmdes.sim.separation import Halfspace, SafetyFilter

LIM = FlightLimits()
LO = np.array([-LIM.max_accel_xy, -LIM.max_accel_xy, -LIM.max_accel_down])
HI = np.array([LIM.max_accel_xy, LIM.max_accel_xy, LIM.max_accel_up])
NORMALS = [(1.0, 0.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.6, -0.8, 0.0), (0, 0, 1)]


def random_case(
    rng: np.random.Generator, n: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[Halfspace], np.ndarray, np.ndarray]:
    """A crowded swarm: drones within a few ellipsoids of each other, flying at each
    other, some near a border; a per-step box that sometimes pins a component."""
    p = rng.uniform(0.0, 0.25 * n, size=(n, 3)) * np.array([1.0, 1.0, 2.0])
    v = rng.uniform(-1.0, 1.0, size=(n, 3)) * rng.choice([1.0, 0.1])
    u = rng.uniform(-1.5, 1.5, size=(n, 3)) * HI
    halfspaces = []
    for d in rng.choice(n, size=rng.integers(0, n + 1), replace=False):
        normal = NORMALS[rng.integers(len(NORMALS))]
        # a border 0.1 .. 1 m ahead of the drone
        offset = float(np.dot(normal, p[d])) + rng.uniform(0.1, 1.0)
        halfspaces.append(Halfspace(int(d), normal, offset))
    weak = rng.choice([1.0, 0.05])  # a weak box: pair constraints need their slack
    lo, hi = np.tile(LO * weak, (n, 1)), np.tile(HI * weak, (n, 1))
    pinned = rng.random((n, 3)) < 0.1  # a velocity at its limit: lo = hi
    lo[pinned] = hi[pinned] = rng.uniform(-1.0, 1.0, size=int(pinned.sum())) * weak
    return p, v, u, halfspaces, lo, hi


@pytest.mark.parametrize("dynamics", ["acceleration", "velocity"])
def test_daqp_commands_equal_the_qpoases_ones(dynamics: str) -> None:
    rng = np.random.default_rng(15)
    kinds = {"skipped": 0, "solved": 0, "slack": 0, "failed": 0}
    for n in (2, 3, 5, 8):
        box = {"lower": LO, "upper": HI} if n != 3 else {}  # n = 3: unbounded
        fast = SafetyFilter(n, dynamics=dynamics, solver="daqp", **box)  # type: ignore[arg-type]
        ref = SafetyFilter(n, dynamics=dynamics, solver="qpoases", **box)  # type: ignore[arg-type]
        assert fast.qp_solver == "daqp" and ref.qp_solver == "qpoases"
        for case in range(60):
            p, v, u, hs, lo, hi = random_case(rng, n)
            step = {"lower": lo, "upper": hi} if case % 4 else {}
            a = fast.filter(p, v, u, hs, **step)
            b = ref.filter(p, v, u, hs, **step)
            assert (a.solved, a.success) == (b.solved, b.success)
            if not a.solved:
                kinds["skipped"] += 1
                assert np.array_equal(a.commands, b.commands)
                continue
            if not a.success:
                kinds["failed"] += 1  # a half-space the box cannot keep: both fail
                continue
            kinds["solved"] += 1
            assert np.allclose(a.commands, b.commands, rtol=0.0, atol=1e-6)
            assert a.max_slack == pytest.approx(b.max_slack, rel=1e-6, abs=1e-6)
            kinds["slack"] += b.max_slack > 1e-3  # infeasible without the slacks
    # every kind of step occurred, so every comparison above was exercised
    assert all(count > 0 for count in kinds.values()), kinds


def test_a_pair_infeasible_without_slack_agrees() -> None:
    """Head-on inside the margin, a box too weak to brake: both solvers relax the pair
    constraint by the same slack."""
    p = np.array([[0.0, 0.0, 1.0], [0.16, 0.0, 1.0]])
    v = np.array([[0.5, 0.0, 0.0], [-0.5, 0.0, 0.0]])
    u = np.zeros((2, 3))
    results = [
        SafetyFilter(2, lower=-0.5, upper=0.5, solver=s).filter(p, v, u)
        for s in ("daqp", "qpoases")
    ]
    (a, b) = results
    assert a.success and b.success and a.max_slack > 1.0
    assert a.max_slack == pytest.approx(b.max_slack, rel=1e-9)
    assert np.allclose(a.commands, b.commands, atol=1e-9)
    assert a.commands[0, 0] == pytest.approx(-0.5) and a.commands[1, 0] == pytest.approx(0.5)


def test_a_failed_solve_is_reported_as_with_qpoases() -> None:
    """Drone 0 flies at 2 m/s 1 cm short of its border with 1 m/s² to brake: the
    half-space has no slack, the QP is infeasible, ``success`` is False."""
    p = np.array([[0.49, 0.0, 1.0], [3.0, 3.0, 1.0]])
    v = np.array([[2.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    u = np.array([[0.5, 0.2, 0.1], [0.3, 0.0, 0.0]])
    border = (Halfspace(0, (1.0, 0.0, 0.0), 0.5),)
    for solver in ("daqp", "qpoases"):
        res = SafetyFilter(2, lower=-1.0, upper=1.0, solver=solver).filter(p, v, u, border)
        assert res.solved and not res.success
    # DAQP out of iterations is a failure too (its exit flag < 0)
    p = np.array([[0.0, 0.0, 1.0], [0.16, 0.0, 1.0], [0.0, 0.16, 1.0]])
    v = np.array([[1.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    cramped = SafetyFilter(3, lower=LO, upper=HI, solver="daqp", solver_options={"iter_limit": 1})
    res = cramped.filter(p, v, np.zeros((3, 3)))
    assert res.solved and not res.success
    assert SafetyFilter(3, lower=LO, upper=HI).filter(p, v, np.zeros((3, 3))).success


def test_changed_halfspaces_are_seen() -> None:
    """The filter keeps the arrays of the last half-spaces: a new list, or the same
    list with another half-space in it, is a new QP."""
    p = np.array([[0.0, 0.0, 1.0], [3.0, 3.0, 1.0]])
    v = np.array([[0.5, 0.5, 0.0], [0.0, 0.0, 0.0]])
    u = np.array([[1.0, 1.0, 0.0], [0.0, 0.0, 0.0]])
    east, north = Halfspace(0, (1, 0, 0), 0.3), Halfspace(0, [0, 1, 0], 0.3)  # type: ignore[arg-type]
    assert north.normal == (0.0, 1.0, 0.0)  # stored as a tuple of floats
    filt = SafetyFilter(2, lower=LO, upper=HI)
    borders = [east]
    first = filt.filter(p, v, u, borders)
    borders[0] = north  # the same list object, now another border
    second = filt.filter(p, v, u, borders)
    fresh = SafetyFilter(2, lower=LO, upper=HI).filter(p, v, u, [north])
    assert np.array_equal(second.commands, fresh.commands)
    assert first.commands[0, 0] < 0.9 < second.commands[0, 0]  # east, then north held back
    assert second.commands[0, 1] < 0.9 < first.commands[0, 1]
    with pytest.raises(ModelError, match="half-space for drone 4 of 2"):
        filt.filter(p, v, u, [east, Halfspace(4, (1, 0, 0), 0.0)])


def test_a_single_drone_and_no_rows() -> None:
    """N = 1 has no pair: the QP is the box alone (a DAQP problem without rows)."""
    filt = SafetyFilter(1, lower=LO, upper=HI)
    res = filt.filter([[0.0, 0.0, 1.0]], [[0.0, 0.0, 0.0]], [[9.0, -9.0, 0.1]])
    assert res.solved and res.success and res.max_slack == 0.0
    assert np.allclose(res.commands, [[HI[0], LO[1], 0.1]], atol=1e-9)


def test_default_solver_and_options(monkeypatch: pytest.MonkeyPatch) -> None:
    assert SafetyFilter(2).qp_solver == "daqp"
    assert SafetyFilter(2, solver="osqp").qp_solver == "osqp"
    with pytest.raises(ModelError, match="solver_options bogus not all DAQP settings"):
        SafetyFilter(2, solver="daqp", solver_options={"bogus": 1})
    assert SafetyFilter(2, solver_options={"primal_tol": 1e-8}).qp_solver == "daqp"
    # without daqp: "auto" falls back on qpOASES, an explicit "daqp" names the extra
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "daqp" else real(name, *a)
    )
    assert SafetyFilter(2).qp_solver == "qpoases"
    monkeypatch.setitem(sys.modules, "daqp", None)  # import daqp raises ImportError
    with pytest.raises(MissingExtraError, match="sim"):
        SafetyFilter(2, solver="daqp")


def test_the_daqp_path_never_imports_casadi() -> None:
    code = (
        "import sys\n"
        "from swarmdes.sim.separation import SafetyFilter\n"
        "f = SafetyFilter(2, lower=-1.0, upper=1.0)\n"
        "r = f.filter([[0, 0, 1], [0.16, 0, 1]], [[0.5, 0, 0], [-0.5, 0, 0]], [[0, 0, 0]] * 2)\n"
        "print(f.qp_solver, r.solved, r.success, 'casadi' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["daqp", "True", "True", "False"]
