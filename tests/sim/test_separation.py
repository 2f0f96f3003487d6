"""The ellipsoid separation metric and the CBF safety filter (one QP per step: DAQP by
default, or a CasADi conic plugin such as qpOASES)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("casadi")

from swarmdes.foundation.errors import ModelError
from swarmdes.sim.crazyflie import FlightLimits
from swarmdes.sim.separation import (
    Ellipsoid,
    Halfspace,
    SafetyFilter,
    min_separation,
    separation_ratios,
)

DT = 1.0 / 240.0
LIM = FlightLimits()
LO = np.array([-LIM.max_accel_xy, -LIM.max_accel_xy, -LIM.max_accel_down])
HI = np.array([LIM.max_accel_xy, LIM.max_accel_xy, LIM.max_accel_up])


def test_metric() -> None:
    e = Ellipsoid()
    p = np.array([[0.0, 0.0, 1.0], [0.15, 0.0, 1.0], [0.0, 0.0, 1.3], [2.0, 2.0, 2.0]])
    r = separation_ratios(p, e)
    assert r[0, 1] == pytest.approx(1.0) and r[0, 2] == pytest.approx(1.0)
    assert r[1, 0] == r[0, 1] and np.isinf(r[0, 0])
    d, ratio, pair = min_separation(p)
    assert d == pytest.approx(0.15) and ratio == pytest.approx(1.0)
    assert pair in ((0, 1), (0, 2))
    # 0.2 m below is a breach (downwash), 0.2 m beside is not
    d, ratio, pair = min_separation([[0, 0, 1.0], [0, 0, 0.8]])
    assert ratio == pytest.approx(0.2 / 0.3) and pair == (0, 1) and d == pytest.approx(0.2)
    assert min_separation([[0, 0, 1.0], [0.2, 0, 1.0]])[1] == pytest.approx(0.2 / 0.15)
    assert min_separation([[0, 0, 1]]) == (float("inf"), float("inf"), None)
    assert min_separation([[0, 0, 0], [1, 0, 0]], Ellipsoid(0.5, 1.0))[1] == pytest.approx(2.0)
    with pytest.raises(ModelError, match="horizontal"):
        Ellipsoid(horizontal=0.0)
    with pytest.raises(ModelError, match="shape"):
        min_separation([1.0, 2.0, 3.0])


def pd_nominal(p: np.ndarray, v: np.ndarray, goal: np.ndarray) -> np.ndarray:
    return np.clip(2.0 * (goal - p) - 2.5 * v, LO, HI)


def fly(
    p0: np.ndarray,
    goals: np.ndarray,
    seconds: float,
    filt: SafetyFilter | None,
    halfspaces: tuple[Halfspace, ...] = (),
) -> tuple[float, np.ndarray, list[np.ndarray], float]:
    """Double-integrator flight; returns the min ratio, final positions, the path, max slack."""
    p, v = p0.astype(float).copy(), np.zeros_like(p0, dtype=float)
    worst, slack, path = np.inf, 0.0, []
    for _ in range(int(seconds / DT)):
        u = pd_nominal(p, v, goals)
        if filt is not None:
            res = filt.filter(p, v, u, halfspaces)
            assert res.success
            slack = max(slack, res.max_slack)
            u = res.commands
        p = p + v * DT + 0.5 * u * DT**2
        v = v + u * DT
        path.append(p.copy())
        worst = min(worst, min_separation(p)[1])
    return worst, p, path, slack


HEAD_ON = np.array([[-1.0, 0.0, 1.0], [1.0, 0.01, 1.0]])


def test_head_on_breaches_without_the_filter() -> None:
    worst, p, _path, _ = fly(HEAD_ON, HEAD_ON[::-1].copy(), 6.0, None)
    assert worst < 0.2  # they fly through each other
    assert np.allclose(p, HEAD_ON[::-1], atol=0.05)


@pytest.mark.parametrize("solver", ["auto", "qpoases"])
def test_head_on_never_breaches_with_the_filter(solver: str) -> None:
    filt = SafetyFilter(2, lower=LO, upper=HI, solver=solver)
    worst, _p, _path, slack = fly(HEAD_ON, HEAD_ON[::-1].copy(), 8.0, filt)
    assert worst >= 1.0
    assert slack < 1e-6
    assert filt.stats()["solves"] > 0


def test_head_on_vertical_is_kept_apart_by_the_taller_axis() -> None:
    p0 = np.array([[0.0, 0.0, 0.5], [0.005, 0.0, 1.5]])
    filt = SafetyFilter(2, lower=LO, upper=HI)
    worst, _p, _path, slack = fly(p0, p0[::-1].copy(), 10.0, filt)
    assert worst >= 1.0 and slack < 1e-6


def test_velocity_dynamics_head_on() -> None:
    filt = SafetyFilter(2, dynamics="velocity", lower=-1.0, upper=1.0)
    p = HEAD_ON.copy()
    worst = np.inf
    for _ in range(int(5.0 / DT)):
        u = np.clip(1.5 * (HEAD_ON[::-1] - p), -1.0, 1.0)
        res = filt.filter(p, np.zeros_like(p), u)
        assert res.success
        p = p + res.commands * DT
        worst = min(worst, min_separation(p)[1])
    assert worst >= 1.0


def test_nominal_is_returned_untouched_when_nothing_is_active() -> None:
    filt = SafetyFilter(3, lower=LO, upper=HI)
    p = np.array([[0.0, 0.0, 1.0], [2.0, 0.0, 1.0], [0.0, 2.0, 1.0]])
    v = np.array([[0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.0]])
    u = np.array([[0.3, -0.2, 0.1], [0.0, 0.5, 0.0], [-1.0, 0.0, 0.2]])
    res = filt.filter(p, v, u)
    assert not res.solved and np.array_equal(res.commands, u)
    assert res.commands is not u
    assert filt.stats()["skipped"] == 1 and filt.stats()["solves"] == 0
    # outside the box: the QP clips it and changes nothing else
    res = filt.filter(p, v, u * 10)
    assert res.solved and np.allclose(res.commands, np.clip(u * 10, LO, HI), atol=1e-7)


@pytest.mark.parametrize("solver", ["auto", "qpoases"])
def test_halfspace_is_never_crossed(solver: str) -> None:
    # drone 0 wants to fly east to x = 1, but the border x <= 0.5 is not enabled
    p0 = np.array([[-1.0, 0.0, 1.0], [3.0, 3.0, 1.0]])
    goals = np.array([[1.0, 0.0, 1.0], [3.0, 3.0, 1.0]])
    border = (Halfspace(0, (1.0, 0.0, 0.0), 0.5),)
    filt = SafetyFilter(2, lower=LO, upper=HI, solver=solver)
    _w, p, path, _s = fly(p0, goals, 5.0, filt, border)
    xs = np.array([q[0, 0] for q in path])
    assert xs.max() <= 0.5 + 1e-9
    assert p[0, 0] == pytest.approx(0.5, abs=0.02)  # waits at the border
    _w, p, _path, _s = fly(p0, goals, 5.0, None)
    assert p[0, 0] > 0.9  # without the constraint it crosses
    with pytest.raises(ModelError, match="half-space for drone 5"):
        filt.filter(p0, np.zeros((2, 3)), np.zeros((2, 3)), (Halfspace(5, (1, 0, 0), 0.0),))
    with pytest.raises(ModelError, match="normal"):
        Halfspace(0, (0.0, 0.0, 0.0), 1.0)


def test_ten_random_swarms_stay_feasible_and_apart() -> None:
    rng = np.random.default_rng(2026)
    filt = SafetyFilter(10, lower=LO, upper=HI)
    for _case in range(10):
        # start well apart on a grid, fly to a random permutation of the start points
        grid = np.array([[x, y, 1.0 + 0.4 * ((x + y) % 2)] for x in range(5) for y in range(2)])
        p0 = grid[rng.permutation(10)] * np.array([0.6, 0.6, 1.0])
        goals = p0[rng.permutation(10)]
        p, v = p0.copy(), np.zeros_like(p0)
        worst = np.inf
        for _ in range(int(1.5 / DT)):
            res = filt.filter(p, v, pd_nominal(p, v, goals))
            assert res.success and res.max_slack < 1e-6
            u = res.commands
            assert np.all(u >= LO - 1e-7) and np.all(u <= HI + 1e-7)
            p = p + v * DT + 0.5 * u * DT**2
            v = v + u * DT
            worst = min(worst, min_separation(p)[1])
        assert worst >= 1.0
    s = filt.stats()
    assert s["solves"] > 100
    print(
        f"10 drones: {s['solves']} QP solves, mean {s['mean_solve_ms']:.3f} ms, "
        f"max {s['max_solve_ms']:.3f} ms, {s['skipped']} skipped"
    )


def test_bad_parameters() -> None:
    with pytest.raises(ModelError, match="n_drones"):
        SafetyFilter(0)
    with pytest.raises(ModelError, match="dynamics"):
        SafetyFilter(2, dynamics="jerk")  # type: ignore[arg-type]
    with pytest.raises(ModelError, match="lower bound above"):
        SafetyFilter(2, lower=1.0, upper=-1.0)
    with pytest.raises(ModelError, match="conic plugin"):
        SafetyFilter(2, solver="nope")


def test_a_per_step_box_replaces_the_filters_own() -> None:
    """The step's box (what keeps a velocity inside its speed limit) binds the QP: a
    leader that may not speed up forces the follower to brake instead."""
    filt = SafetyFilter(2, lower=LO, upper=HI)
    p = np.array([[0.0, 0.0, 1.0], [0.0, 0.16, 1.0]])  # 1 ahead of 0 along +y
    v = np.array([[0.0, 0.6, 0.0], [0.0, 0.6, 0.0]])
    u = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0]])  # the follower accelerates
    free = filt.filter(p, v, u)
    hi = np.tile(HI, (2, 1)).astype(float)
    hi[1, 1] = 0.0  # the leader is at its speed limit
    held = filt.filter(p, v, u, lower=np.tile(LO, (2, 1)), upper=hi)
    assert held.solved and held.success
    assert held.commands[1, 1] <= 1e-9
    assert held.commands[0, 1] < free.commands[0, 1] - 0.1
    with pytest.raises(ModelError, match="lower bound is above"):
        filt.filter(p, v, u, lower=hi + 1.0, upper=hi)


def test_the_compiled_feasibility_test_agrees_with_the_filters_own() -> None:
    """The avoidance's compiled C test (sim.avoidance_kernel) says "safe" exactly when
    the filter, given the realized commands and the step's speed-limited box, skips
    its QP."""
    from swarmdes.sim.avoidance_kernel import safe_check

    rng = np.random.default_rng(11)
    n, period = 6, 1.0 / 240.0
    filt = SafetyFilter(n, lower=LO, upper=HI)
    a_lo, a_hi = np.tile(LO, (n, 1)).astype(float), np.tile(HI, (n, 1)).astype(float)
    v_max = np.tile([LIM.max_speed_xy, LIM.max_speed_xy, LIM.max_speed_z], (n, 1))
    w = filt.ellipsoid.inverse_squares
    kernel = safe_check(a_lo, a_hi, v_max, period, True, w, filt.alpha, (1.0 + filt.margin) ** 2)
    if kernel is None:
        pytest.skip("no compiled path: gcc missing or SWARMDES_NATIVE=0")
    seen = set()
    for _case in range(300):
        p = rng.uniform(0.0, 0.8, size=(n, 3))
        v = rng.uniform(-1.0, 1.0, size=(n, 3)) * v_max
        u = rng.uniform(-1.0, 1.0, size=(n, 3)) * 3.0
        hs = [Halfspace(int(d), (1.0, 0.0, 0.0), 0.9) for d in rng.choice(n, 2, replace=False)]
        lo = np.minimum(np.maximum((-v_max - v) / period, a_lo), a_hi)
        hi = np.maximum(np.minimum((v_max - v) / period, a_hi), a_lo)
        realized = np.minimum(np.maximum(u, lo), hi)
        kernel.set_halfspaces(
            np.array([h.drone for h in hs], dtype=np.int64),
            np.array([h.normal for h in hs]),
            np.array([h.offset for h in hs]),
        )
        safe = kernel(p, v, u)
        res = filt.filter(p, v, realized, hs, lower=lo, upper=hi)
        assert safe == (not res.solved)
        seen.add(safe)
    assert seen == {True, False}
