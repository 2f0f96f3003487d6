"""Closed-loop flights on both backends: hover, a 1 m zone move, disturbances, errors.

Each test simulates a few seconds (under a second of wall time, including the
10-drone PyBullet patrol), so none needs the ``slow`` mark.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

from swarmdes.des.errors import ModelError
from swarmdes.sim.backends import make_backend
from swarmdes.sim.backends.base import BackendError
from swarmdes.sim.controllers import Controller, MPCConfig, PIDController
from swarmdes.sim.crazyflie import CrazyflieParams, Effects, FlightLimits, ParameterError
from swarmdes.sim.dynamics import quadrotor_rhs, quat_to_rotation, rotation_to_euler

P = CrazyflieParams()
LIM = FlightLimits()
HZ = 240


def tilt_deg(att: np.ndarray) -> np.ndarray:
    """Tilt angle (deg) of roll/pitch arrays (..., 3)."""
    return np.degrees(np.arccos(np.cos(att[..., 0]) * np.cos(att[..., 1])))


def move_metrics(traj, target: np.ndarray, drone: int = 0):
    """(time to within 10 cm, overshoot along the move in m, final error in m)."""
    pos = traj.positions[:, drone]
    err = np.linalg.norm(pos - target, axis=1)
    inside = np.nonzero(err < 0.10)[0]
    t_in = traj.times[inside[0]] if inside.size else math.inf
    d = target - pos[0]
    along = (pos - pos[0]) @ (d / np.linalg.norm(d))
    return t_in, float(along.max() - np.linalg.norm(d)), float(err[-1])


# --- kinematic ----------------------------------------------------------------------------


@pytest.mark.parametrize("controller", ["pid", "mpc"])
def test_kinematic_swarm_tracks_zone_moves_within_the_limits(controller):
    n = 10
    start = np.column_stack([np.arange(n) * 0.6, np.zeros(n), np.ones(n)])
    target = start + np.array([1.0, -0.5, 0.3])
    sim = make_backend("kinematic", n, controller)
    sim.reset(start)
    traj = sim.rollout(target, 4 * HZ)
    for i in range(n):
        t_in, overshoot, final = move_metrics(traj, target[i], i)
        assert t_in < 1.6
        assert overshoot < 0.01
        assert final < 0.005
    v = traj.velocities
    assert np.abs(v[..., :2]).max() <= LIM.max_speed_xy + 1e-9
    assert np.abs(v[..., 2]).max() <= LIM.max_speed_z + 1e-9
    acc = np.diff(v, axis=0) * HZ
    assert np.abs(acc[..., :2]).max() <= LIM.max_accel_xy + 1e-6
    assert traj.times[-1] == pytest.approx(4.0)
    assert sim.state().t == pytest.approx(4.0) and sim.steps == 4 * HZ


def test_kinematic_follows_a_setpoint_function_with_velocity_feedforward():
    from swarmdes.sim.controllers import Setpoints

    sim = make_backend("kinematic", 1, "pid")
    sim.reset([[0.0, 0.0, 1.0]])

    # a target moving at 0.4 m/s along x, with its velocity given as feed-forward
    def moving(t, _state):
        return Setpoints(np.array([[0.4 * t, 0.0, 1.0]]), np.array([[0.4, 0.0, 0.0]]))

    traj = sim.rollout(moving, 5 * HZ)
    lag = 0.4 * traj.times[-1] - traj.positions[-1, 0, 0]
    assert abs(lag) < 0.01


def test_disturbance_beyond_the_acceleration_limit_drifts_the_drone_away():
    """The unsafe-zone drift: a push stronger than the drone can counter wins."""
    for controller in ("pid", "mpc"):
        sim = make_backend("kinematic", 2, controller)
        sim.reset([[0.0, 0.0, 1.0], [2.0, 0.0, 1.0]])
        hold = sim.state().positions.copy()
        sim.set_disturbance(0, [0.0, LIM.max_accel_xy + 1.0, 0.0])
        traj = sim.rollout(hold, 3 * HZ)
        # drone 0 drifts in +y at (1 m/s^2 net) until its speed saturates
        assert traj.positions[-1, 0, 1] > 2.0
        assert np.allclose(traj.positions[:, 1], hold[1], atol=1e-9)  # drone 1 unaffected
        sim.set_disturbance(0, [0.0, 0.0, 0.0])
        assert not sim.disturbances.any()


def test_mild_disturbance_is_rejected_by_pid_and_offsets_mpc():
    d = 0.5
    sims = {c: make_backend("kinematic", 1, c) for c in ("pid", "mpc")}
    final = {}
    for c, sim in sims.items():
        sim.reset([[0.0, 0.0, 1.0]])
        sim.set_disturbance(0, [d, 0.0, 0.0])
        final[c] = sim.rollout(np.array([[0.0, 0.0, 1.0]]), 15 * HZ).positions[-1, 0, 0]
    assert abs(final["pid"]) < 0.005  # integral action
    # The MPC has no disturbance model: steady offset u = -d = -K_e e.
    ctl = sims["mpc"].controller
    k_e = ctl.qp.gain[0, 0]
    assert final["mpc"] == pytest.approx(d / -k_e, rel=1e-3)


def test_trajectory_serialises_and_plots():
    sim = make_backend("kinematic", 2, "pid")
    sim.reset([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0]])
    traj = sim.rollout(np.array([[0.5, 0.0, 1.0], [1.0, 0.5, 1.0]]), 48, record_every=12)
    assert traj.times.shape == (5,) and traj.positions.shape == (5, 2, 3)
    d = traj.to_dict()
    assert len(d["positions"]) == 5 and d["times"][-1] == pytest.approx(0.2)
    assert sim.stats()["steps"] == 48 and sim.stats()["controller"]["controller"] == "pid"
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    axes = traj.plot()
    assert len(axes) == 3 and len(axes[0].lines) == 2


def test_backend_input_errors_are_model_errors():
    sim = make_backend("kinematic", 2, "pid")
    with pytest.raises(BackendError, match="reset"):
        sim.step(np.zeros((2, 3)))
    with pytest.raises(ParameterError, match=r"shape \(3, 3\)"):
        sim.reset(np.zeros((3, 3)))
    sim.reset(np.zeros((2, 3)))
    with pytest.raises(ParameterError, match="setpoint positions"):
        sim.step(np.zeros((5, 3)))
    with pytest.raises(ParameterError, match="drone index 2"):
        sim.set_disturbance(2, [0, 0, 0])
    with pytest.raises(ParameterError, match="disturbance"):
        sim.set_disturbance(0, [0, 0])
    with pytest.raises(ParameterError, match="backend='gazebo'"):
        make_backend("gazebo", 1)
    with pytest.raises(ParameterError, match="n_drones=0"):
        make_backend("kinematic", 0)
    with pytest.raises(ParameterError, match="output='rpm'"):
        make_backend("pybullet", 1, PIDController(output="acceleration"))
    with pytest.raises(ModelError, match="mass=-1"):
        make_backend("kinematic", 1, "pid", params=CrazyflieParams(mass=-1))
    with pytest.raises(ModelError, match="max_accel_up=12"):
        make_backend("kinematic", 1, "pid", limits=FlightLimits(max_accel_up=12))


# --- pybullet -----------------------------------------------------------------------------

pybullet = pytest.importorskip("pybullet")


@pytest.mark.parametrize("controller", ["pid", "mpc"])
def test_pybullet_hover_is_stable(controller):
    with make_backend("pybullet", 1, controller) as sim:
        sim.reset([[0.3, -0.2, 1.0]], [0.5])
        traj = sim.rollout(np.array([[0.3, -0.2, 1.0]]), 3 * HZ)
    pos = traj.positions[:, 0]
    assert np.abs(pos[:, 2] - 1.0).max() < 0.05
    assert np.abs(pos[:, :2] - [0.3, -0.2]).max() < 0.01
    assert tilt_deg(traj.attitudes[:, 0]).max() < 1.0
    assert np.abs(traj.attitudes[:, 0, 2] - 0.5).max() < 0.01  # yaw held


@pytest.mark.parametrize("controller", ["mpc", "pid"])
def test_pybullet_zone_move_meets_the_tracking_bounds(controller):
    """A 1 m move to the neighbouring zone centre (plus a 0.2 m climb)."""
    start = np.array([[0.0, 0.0, 1.0]])
    target = np.array([1.0, 0.0, 1.2])
    with make_backend("pybullet", 1, controller) as sim:
        sim.reset(start)
        traj = sim.rollout(target[None], 4 * HZ)
    t_in, overshoot, final = move_metrics(traj, target)
    assert t_in < 2.0  # min-time at 1 m/s, 2 m/s^2 is 1.5 s to the centre
    assert overshoot < 0.02
    assert final < 0.01
    assert tilt_deg(traj.attitudes[:, 0]).max() < math.degrees(LIM.max_tilt)
    # the speed box holds for the commanded accelerations; the attitude lag of the
    # rigid body lets the speed overshoot it a little
    assert np.abs(traj.velocities[:, 0, 0]).max() < LIM.max_speed_xy * 1.1


def test_pybullet_applies_rotor_forces_like_the_rigid_body_model():
    """Open-loop rotor speeds: PyBullet and quadrotor_rhs (SciPy, tight tolerances) agree."""
    from scipy.integrate import solve_ivp

    h = P.hover_rpm
    rpm = np.array([[h * 1.01, h, h * 0.995, h * 1.004]])

    class OpenLoop(Controller):
        name = "open-loop"

        def acceleration(self, t, states, setpoints):
            return np.zeros((1, 3))

        def compute(self, t, states, setpoints):
            return rpm

    with make_backend(
        "pybullet", 1, OpenLoop(output="rpm"), ground=False, effects=Effects.none()
    ) as sim:
        sim.reset([[0.0, 0.0, 1.0]], [0.3])
        traj = sim.rollout(np.zeros((1, 3)), HZ // 2)
    x0 = np.r_[0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, math.sin(0.15), math.cos(0.15), 0, 0, 0]
    sol = solve_ivp(
        lambda t, x: quadrotor_rhs(t, x, rpm[0], P),
        (0.0, traj.times[-1]),
        x0,
        t_eval=traj.times,
        rtol=1e-10,
        atol=1e-12,
    )
    q = sol.y[6:10].T
    eul = rotation_to_euler(quat_to_rotation(q / np.linalg.norm(q, axis=1, keepdims=True)))
    # Over 0.5 s the drone tumbles to ~40 deg: a sign error anywhere would show.
    assert tilt_deg(traj.attitudes[-1, 0]) > 20
    assert np.abs(sol.y[:3].T - traj.positions[:, 0]).max() < 5e-3
    assert np.degrees(np.abs(eul - traj.attitudes[:, 0])).max() < 1.0


def test_pybullet_loads_our_urdf_with_the_crazyflie_mass_and_inertia():
    with make_backend("pybullet", 1, "pid", native=False) as sim:
        info = pybullet.getDynamicsInfo(sim.body_ids[0], -1, physicsClientId=sim._client)
    assert info[0] == pytest.approx(P.mass)
    assert info[2] == pytest.approx((P.ixx, P.iyy, P.izz))


def test_pybullet_disturbance_pushes_the_drone():
    with make_backend("pybullet", 1, "pid") as sim:
        sim.reset([[0.0, 0.0, 1.0]])
        sim.set_disturbance(0, [LIM.max_accel_xy + 1.0, 0.0, 0.0])
        traj = sim.rollout(np.array([[0.0, 0.0, 1.0]]), 2 * HZ)
    assert traj.positions[-1, 0, 0] > 0.5
    assert abs(traj.positions[-1, 0, 1]) < 0.02


def test_pybullet_gui_without_a_display_is_a_clear_error(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(sys, "platform", "linux")
    with pytest.raises(BackendError, match="DISPLAY"):
        make_backend("pybullet", 1, "pid", gui=True)


def test_pybullet_without_the_package_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "pybullet", None)
    with pytest.raises(ImportError, match=r"swarmdes\[sim\]"):
        make_backend("pybullet", 1, "pid")


def test_pybullet_close_is_idempotent_and_state_needs_reset():
    sim = make_backend("pybullet", 2, "pid", ground=False)
    with pytest.raises(BackendError):
        sim.state()
    st = sim.reset([[0, 0, 1.0], [1, 0, 1.0]])
    assert st.positions.shape == (2, 3) and st.rotations.shape == (2, 3, 3)
    sim.close()
    sim.close()


@pytest.mark.parametrize("controller", ["mpc", "pid"])
def test_pybullet_ten_drone_patrol(controller):
    """Ten drones fly the corners of 1 m squares for 10 s: every leg meets the bounds."""
    n = 10
    start = np.column_stack([0.6 * (np.arange(n) % 4), 0.6 * (np.arange(n) // 4), np.ones(n)])
    corners = [start + c for c in ([1.0, 0, 0], [1.0, 1.0, 0], [0, 1.0, 0], [0, 0, 0])]
    with make_backend("pybullet", n, controller, mpc=MPCConfig()) as sim:
        sim.reset(start)
        for corner in corners:
            traj = sim.rollout(corner, int(2.5 * HZ))
            err = np.linalg.norm(traj.positions[-1] - corner, axis=1)
            assert err.max() < 0.02
            assert tilt_deg(traj.attitudes).max() < math.degrees(LIM.max_tilt)
