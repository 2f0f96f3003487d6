"""The kinematic twins and the PyBullet rigid body fly trial 1 start 1 alike (issue 15).

Two twins: ``kinematic``, the paper's point mass, on a shortened run (the first 20 s:
the lost drone's first legs of the search, the swarm's patrol), where every drone of
the PyBullet run is within 0.3 m of it (0.35 m before issue 15; the gap grows by the
attitude loop's lag every leg, 1.6 m by the end of the run); and ``twin``, the point
mass that realises commands as the rigid body does (the identified inner-loop lag and
the hover drag, :class:`swarmdes.sim.backends.kinematic.TwinBackend`), over the whole
run, where it stays within 0.3 m at every sample (0.08 m measured).
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pybullet")


def _largest_gap(a: object, b: object) -> float:
    pa, pb = np.array(a.positions), np.array(b.positions)  # type: ignore[attr-defined]
    n = min(len(pa), len(pb))
    return float(np.linalg.norm(pa[:n] - pb[:n], axis=2).max())


def test_pybullet_stays_within_0_3_m_of_the_kinematic_twin():
    from swarmdes.sim.hybrid import simulate
    from swarmdes.sim.scenario import make_spec

    runs = {
        b: simulate(make_spec("paper-t1-s1", backend=b, max_time_s=20.0))
        for b in ("kinematic", "pybullet")
    }
    kin, pyb = runs["kinematic"], runs["pybullet"]
    assert kin.times == pyb.times
    gap = np.linalg.norm(np.array(kin.positions) - np.array(pyb.positions), axis=2)
    assert gap.shape[0] > 400  # every sample of 20 s
    assert gap.max() < 0.3


def test_the_rigid_body_twin_stays_within_0_3_m_of_pybullet_over_the_whole_run():
    from swarmdes.sim.hybrid import simulate
    from swarmdes.sim.scenario import make_spec

    twin = simulate(make_spec("paper-t1-s1", backend="twin"))
    pyb = simulate(make_spec("paper-t1-s1", backend="pybullet"))
    point = simulate(make_spec("paper-t1-s1", backend="kinematic"))
    assert twin.moves == pyb.moves and twin.recoverable and pyb.recoverable
    # the whole run: both end within a few samples of each other (1,876 and 1,880)
    assert abs(len(twin.times) - len(pyb.times)) <= 24
    assert len(twin.times) > 1500
    assert _largest_gap(twin, pyb) < 0.3
    assert abs(twin.summary()["recovery_time_s"] - pyb.summary()["recovery_time_s"]) < 0.2
    # the point mass does not: the comparison can fail
    assert _largest_gap(point, pyb) > 0.5


def test_the_twin_backend_predicts_with_the_response_it_flies():
    from swarmdes.sim.backends import make_backend
    from swarmdes.sim.controllers.inner_model import identify_inner_loop

    twin = make_backend("twin", 2, "mpc")
    r = twin.response
    assert r is not None
    assert r.lag_s == pytest.approx(identify_inner_loop().tau_xy)
    assert 0.03 < r.lag_s < 0.06 and 0.15 < r.drag_xy < 0.3 and 0.15 < r.drag_z < 0.3
    assert twin.controller.stats()["plant_response"] == r.to_dict()
    # a step command is realised through the lag: 1 - exp(-dt / tau) of it at once
    twin.reset(np.tile([0.0, 0.0, 1.0], (2, 1)))
    cmd = np.zeros((2, 3))
    cmd[:, 0] = 1.0
    state = twin._advance(cmd)
    w = -np.expm1(-twin.dt / r.lag_s)
    assert state.velocities[0, 0] == pytest.approx(w * twin.dt)
    # the paper's point mass realises it at once and its MPC predicts no lag
    point = make_backend("kinematic", 2, "mpc")
    assert point.response is None and point.controller.stats()["plant_response"] is None
