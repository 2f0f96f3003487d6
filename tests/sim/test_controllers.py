"""Physical parameters, the inner attitude loop and mixer, the PID and the MPC.

Everything here runs without PyBullet (NumPy, SciPy, CasADi only); the closed-loop
flights are in test_backends.py.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

from swarmdes.des.errors import ModelError
from swarmdes.foundation.extras import MissingExtraError, require
from swarmdes.sim.controllers import (
    AttitudeController,
    Mixer,
    MPCConfig,
    MPCController,
    PIDController,
    PIDGains,
    Setpoints,
    SwarmState,
    desired_attitude,
    make_controller,
)
from swarmdes.sim.controllers.mpc import build_condensed_qp
from swarmdes.sim.crazyflie import CrazyflieParams, FlightLimits, ParameterError, urdf_text
from swarmdes.sim.dynamics import (
    double_integrator_rhs,
    double_integrator_step,
    quadrotor_rhs,
    quat_to_rotation,
    rotation_from_yaw,
    rotation_to_euler,
    rotor_wrench,
)

P = CrazyflieParams()
LIM = FlightLimits()


def level_state(positions, velocities=None, yaw=0.0) -> SwarmState:
    pos = np.atleast_2d(np.asarray(positions, dtype=float))
    n = pos.shape[0]
    vel = np.zeros((n, 3)) if velocities is None else np.atleast_2d(velocities).astype(float)
    att = np.zeros((n, 3))
    att[:, 2] = yaw
    return SwarmState(0.0, pos, vel, att, rotation_from_yaw(att[:, 2]), np.zeros((n, 3)))


# --- parameters -------------------------------------------------------------------------


def test_crazyflie_derived_quantities_match_the_sources():
    # 4 kf rpm_max^2 = 2.25 m g with kf = 3.16e-10, m = 0.027, g = 9.8 (cf2x.urdf).
    assert P.max_rpm == pytest.approx(21702.6, abs=0.5)
    assert P.hover_rpm == pytest.approx(14468.4, abs=0.5)
    assert P.max_thrust == pytest.approx(2.25 * 0.027 * 9.8)
    assert 4 * P.kf * P.hover_rpm**2 == pytest.approx(P.weight)
    assert P.max_speed == pytest.approx(30 / 3.6)
    # Rotors on the diagonals at the arm length.
    for x, y, z in P.rotor_positions:
        assert math.hypot(x, y) == pytest.approx(0.0397)
        assert z == 0.0


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"mass": 0.0}, "mass=0.0"),
        ({"mass": -0.027}, "mass=-0.027"),
        ({"arm": -1}, "arm=-1"),
        ({"kf": float("nan")}, "kf=nan"),
        ({"thrust_to_weight": 0.9}, "thrust_to_weight=0.9"),
        ({"ixx": 1e-5, "iyy": 1e-5, "izz": 5e-5}, "triangle inequality"),
        ({"spin_directions": (1, 1, 1, 1)}, "spin_directions"),
    ],
)
def test_bad_crazyflie_parameters_raise_one_line_model_errors(kwargs, name):
    with pytest.raises(ParameterError) as info:
        CrazyflieParams(**kwargs)
    msg = str(info.value)
    assert name in msg and "\n" not in msg
    assert isinstance(info.value, ModelError) and isinstance(info.value, ValueError)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"max_speed_xy": 0.0}, "max_speed_xy=0.0"),
        ({"max_speed_xy": 9.0}, "max_speed_xy=9.0"),  # > 30 km/h
        ({"max_speed_z": -1.0}, "max_speed_z=-1.0"),
        ({"max_accel_down": 9.8}, "max_accel_down=9.8"),  # rotors cannot push down
        ({"max_accel_up": 10.0}, "max_accel_up=10.0"),  # needs more than 85 % thrust
        ({"max_accel_xy": 11.0, "max_tilt": math.radians(80)}, "max_accel_xy=11.0"),
        ({"max_accel_xy": 4.5}, "max_tilt"),  # 30 deg of tilt give 5.66/sqrt(2) m/s^2
        ({"thrust_margin": 1.5}, "thrust_margin=1.5"),
    ],
)
def test_flight_limits_beyond_the_airframe_are_rejected(kwargs, name):
    with pytest.raises(ParameterError) as info:
        FlightLimits(**kwargs).validate(P)
    assert name in str(info.value) and "\n" not in str(info.value)


def test_default_limits_are_inside_the_envelope_and_serialise():
    assert FlightLimits().validate(P) == LIM
    assert FlightLimits.from_dict(LIM.to_dict()) == LIM
    assert CrazyflieParams.from_dict(P.to_dict()) == P
    with pytest.raises(ParameterError, match="unknown"):
        FlightLimits.from_dict({"max_speed": 1.0})


def test_urdf_carries_the_parameters():
    text = urdf_text(CrazyflieParams(mass=0.03))
    assert '<mass value="0.03"/>' in text
    assert 'ixx="1.4e-05"' in text and 'izz="2.17e-05"' in text
    assert "cf2x_swarmdes" in text


# --- dynamics ---------------------------------------------------------------------------


def test_quaternion_and_euler_conversions_agree():
    rng = np.random.default_rng(0)
    eul = rng.uniform([-1, -1, -3], [1, 1, 3], size=(20, 3))
    # Quaternion of intrinsic Z-Y-X angles (roll phi, pitch theta, yaw psi).
    cr, sr = np.cos(eul[:, 0] / 2), np.sin(eul[:, 0] / 2)
    cp, sp = np.cos(eul[:, 1] / 2), np.sin(eul[:, 1] / 2)
    cy, sy = np.cos(eul[:, 2] / 2), np.sin(eul[:, 2] / 2)
    q = np.stack(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ],
        axis=1,
    )
    r = quat_to_rotation(q)
    assert np.allclose(r @ np.swapaxes(r, 1, 2), np.eye(3), atol=1e-12)
    assert np.allclose(rotation_to_euler(r), eul, atol=1e-12)
    assert np.allclose(
        rotation_from_yaw(eul[:, 2]),
        quat_to_rotation(np.stack([0 * cy, 0 * cy, sy, cy], axis=1)),
        atol=1e-12,
    )


def test_hover_rpm_is_an_equilibrium_of_the_rigid_body():
    x = np.zeros(13)
    x[2] = 1.0
    x[9] = 1.0  # identity quaternion (w = 1)
    dx = quadrotor_rhs(0.0, x, np.full(4, P.hover_rpm), P)
    assert np.allclose(dx, 0.0, atol=1e-12)
    # rpm beyond the motor limit saturates: no more than thrust2weight g upward
    dx = quadrotor_rhs(0.0, x, np.full(4, 1e6), P)
    assert dx[5] == pytest.approx((P.thrust_to_weight - 1) * P.gravity)


def test_double_integrator_respects_its_limits():
    x = np.zeros((2, 6))
    x[1, 3] = LIM.max_speed_xy  # at the speed limit
    u = np.array([[10.0, -10.0, 10.0], [1.0, 0.0, 0.0]])
    dx = double_integrator_rhs(0.0, x, u, LIM)
    assert np.allclose(dx[0, 3:], [LIM.max_accel_xy, -LIM.max_accel_xy, LIM.max_accel_up])
    assert dx[1, 3] == 0.0  # would push beyond the speed limit
    xs = x
    for _ in range(480):
        xs = double_integrator_step(xs, u, 1 / 240, LIM)
    assert np.all(np.abs(xs[:, 3:5]) <= LIM.max_speed_xy + 1e-12)
    assert np.all(np.abs(xs[:, 5]) <= LIM.max_speed_z + 1e-12)
    # Exact while no limit is hit: p = a t^2 / 2.
    one = double_integrator_step(np.zeros(6), np.array([1.0, 0, 0]), 0.5)
    assert one[0] == pytest.approx(0.125) and one[3] == pytest.approx(0.5)


# --- mixer and attitude loop ------------------------------------------------------------


def test_mixer_inverts_the_rotor_model():
    mixer = Mixer(P)
    rng = np.random.default_rng(1)
    thrust = rng.uniform(0.8, 1.2, 8) * P.weight
    torque = rng.uniform(-1, 1, (8, 3)) * np.array([2e-4, 2e-4, 5e-5])
    rpm = mixer.rpm(thrust, torque)
    t2, tau2 = rotor_wrench(rpm, P)
    assert np.allclose(t2, thrust, rtol=1e-9)
    assert np.allclose(tau2, torque, atol=1e-12)


def test_mixer_keeps_torque_and_clips_to_the_motor_range():
    mixer = Mixer(P)
    # Near-zero thrust with a roll torque: the collective is raised to keep the torque.
    rpm = mixer.rpm(np.array([0.0]), np.array([[2e-4, 0.0, 0.0]]))
    _, tau = rotor_wrench(rpm, P)
    assert tau[0, 0] == pytest.approx(2e-4)
    rpm = mixer.rpm(np.array([10.0]), np.zeros((1, 3)))
    assert np.all(rpm <= P.max_rpm) and np.allclose(rpm, P.max_rpm)


def test_desired_attitude_tilts_toward_the_acceleration_and_caps_the_tilt():
    acc = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [100.0, 0.0, 0.0]])
    f, r_d = desired_attitude(acc, np.zeros(3), P, math.radians(30))
    eul = rotation_to_euler(r_d)
    assert np.allclose(eul[0], 0.0)
    assert eul[1, 1] == pytest.approx(math.atan2(2.0, P.gravity))  # pitch forward
    assert eul[2, 1] == pytest.approx(math.radians(30))  # capped
    assert np.allclose(f[0], [0.0, 0.0, P.weight])
    _, r_yaw = desired_attitude(np.zeros((1, 3)), np.array([0.7]), P, 0.5)
    assert rotation_to_euler(r_yaw)[0, 2] == pytest.approx(0.7)


def test_attitude_loop_levels_a_tilted_drone_on_the_rigid_body_model():
    """RK4 on quadrotor_rhs: from 20 deg roll and 10 deg pitch, level in under 0.5 s."""
    ctl = AttitudeController(P, LIM)
    x = np.zeros(13)
    x[2] = 1.0
    half = np.radians([20.0, 10.0, 0.0]) / 2
    # roll then pitch: q = q_pitch * q_roll (small angles; exact value not needed)
    x[6:10] = [
        np.sin(half[0]) * np.cos(half[1]),
        np.cos(half[0]) * np.sin(half[1]),
        -np.sin(half[0]) * np.sin(half[1]),
        np.cos(half[0]) * np.cos(half[1]),
    ]
    dt = 1 / 240
    tilt, vz = [], []
    for _ in range(240):
        r = quat_to_rotation(x[6:10])[None]
        rpm = ctl.mixer.rpm(*ctl.wrench(r, x[None, 10:13], np.zeros((1, 3)), np.zeros(1)))[0]

        def f(y, rpm=rpm):
            return quadrotor_rhs(0.0, y, rpm, P)

        k1 = f(x)
        k2 = f(x + dt / 2 * k1)
        k3 = f(x + dt / 2 * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        x[6:10] /= np.linalg.norm(x[6:10])
        r = quat_to_rotation(x[6:10])
        tilt.append(math.degrees(math.acos(min(1.0, r[2, 2]))))
        vz.append(x[5])
    assert tilt[0] > 15
    assert max(tilt[120:]) < 1.0  # settled after 0.5 s
    # Thrust is the weight projected on the body axis: once level, no vertical acceleration
    # (the altitude lost while tilted is the position loop's business).
    assert abs(vz[-1] - vz[180]) < 2e-3


# --- PID ----------------------------------------------------------------------------------


def test_pid_outputs_stay_in_the_box_and_vanish_at_the_target():
    pid = PIDController()
    pid.reset(3)
    st = level_state([[0, 0, 1], [0, 0, 1], [5, 5, 5]])
    sp = np.array([[0, 0, 1], [10, -10, 10], [5, 5, 5]], dtype=float)
    acc = pid.compute(0.0, st, sp)
    assert np.allclose(acc[0], 0.0) and np.allclose(acc[2], 0.0)
    assert np.allclose(acc[1], [LIM.max_accel_xy, -LIM.max_accel_xy, LIM.max_accel_up])


def test_pid_integral_rejects_a_constant_disturbance():
    """Point mass with a steady 0.5 m/s^2 push: the integral term brings it back."""
    pid = PIDController()
    pid.reset(1)
    x = np.array([[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]])
    d = np.array([[0.5, 0.0, 0.0]])
    target = np.array([[0.0, 0.0, 1.0]])
    for k in range(240 * 15):
        st = level_state(x[:, :3], x[:, 3:])
        x = double_integrator_step(x, pid.compute(k / 240, st, target), 1 / 240, LIM, d)
    assert abs(x[0, 0]) < 0.002
    # without the integral the offset is d / (kp kv) = 0.5 / 20 = 2.5 cm
    pd = PIDController(PIDGains(ki_xy=0.0, ki_z=0.0))
    pd.reset(1)
    x = np.array([[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]])
    for k in range(240 * 10):
        st = level_state(x[:, :3], x[:, 3:])
        x = double_integrator_step(x, pd.compute(k / 240, st, target), 1 / 240, LIM, d)
    assert x[0, 0] == pytest.approx(0.5 / (2.5 * 8.0), rel=1e-3)


# --- MPC ----------------------------------------------------------------------------------


def test_condensed_qp_reproduces_the_prediction():
    cfg = MPCConfig(horizon=10)
    qp = build_condensed_qp(cfg)
    rng = np.random.default_rng(2)
    u = rng.normal(size=10)
    p, v = 0.3, -0.2
    vs = []
    for uk in u:
        p, v = p + qp.dt * v + 0.5 * qp.dt**2 * uk, v + qp.dt * uk
        vs.append(v)
    assert np.allclose(qp.constraint @ u, np.array(vs) + 0.2)  # velocity changes
    # The unconstrained gain minimises the quadratic: H u* + g = 0.
    x = np.array([0.3, -0.2, 0.1])
    ustar = qp.gain @ x
    assert np.allclose(qp.hessian @ ustar + qp.gradient_gain @ x, 0.0, atol=1e-9)
    assert np.all(np.linalg.eigvalsh(qp.hessian) > 0)


def test_mpc_shortcut_equals_the_qp_solution_when_no_constraint_is_active():
    st = level_state([[0.0, 0.0, 1.0], [1.0, 1.0, 1.0]], [[0.1, 0.0, 0.0], [0.0, 0.0, 0.0]])
    sp = Setpoints(np.array([[0.05, 0.02, 1.0], [1.0, 1.0, 1.03]]))
    fast = MPCController()
    fast.reset(2)
    slow = MPCController(MPCConfig(shortcut=False))
    slow.reset(2)
    a = fast.solve(0.0, st, sp)
    b = slow.solve(0.0, st, sp)
    assert a.method == "unconstrained" and b.method == "qp"
    assert np.allclose(a.plan, b.plan, atol=1e-7)


@pytest.mark.parametrize("solver", ["qpoases", "osqp", "daqp"])
@pytest.mark.parametrize("batch", ["instances", "map", "block"])
def test_mpc_constrained_plan_respects_the_limits(solver, batch):
    st = level_state([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]], [[0.0, 0.0, 0.0], [0.9, 0.0, 0.0]])
    sp = Setpoints(np.array([[3.0, -3.0, 2.0], [0.0, 0.0, 1.0]]))
    ctl = MPCController(MPCConfig(solver=solver, batch=batch))
    ctl.reset(2)
    res = ctl.solve(0.0, st, sp)
    assert res.method == "qp"
    assert res.max_violation < 1e-4
    # Drone 0 accelerates at the box toward a far target; drone 1 brakes at the box.
    assert np.allclose(
        res.accelerations[0], [LIM.max_accel_xy, -LIM.max_accel_xy, LIM.max_accel_up], atol=1e-4
    )
    assert res.accelerations[1, 0] == pytest.approx(-LIM.max_accel_xy, abs=1e-4)
    plan = res.plan  # (horizon, N, 3)
    v = st.velocities[None] + np.cumsum(plan, axis=0) / ctl.config.rate
    assert np.all(np.abs(v[..., :2]) <= LIM.max_speed_xy + 1e-4)
    assert np.all(np.abs(v[..., 2]) <= LIM.max_speed_z + 1e-4)
    # All solver plugins and batchings agree on the optimum.
    ref = MPCController()
    ref.reset(2)
    assert np.allclose(ref.solve(0.0, st, sp).plan, plan, atol=2e-3)


def test_mpc_stays_feasible_beyond_the_speed_limit_and_brakes():
    # A disturbance pushed the drone to 2 m/s > 1 m/s: the relaxed speed box keeps the
    # QP feasible and the MPC brakes at the box.
    ctl = MPCController()
    ctl.reset(1)
    st = level_state([[0, 0, 1]], [[2.0, 0, 0]])
    res = ctl.solve(0.0, st, Setpoints(np.array([[0, 0, 1.0]])))
    assert res.accelerations[0, 0] == pytest.approx(-LIM.max_accel_xy, abs=1e-6)
    assert np.isfinite(res.plan).all()


def test_mpc_holds_its_command_between_solves_and_records_cpu_time():
    ctl = MPCController(MPCConfig(rate=48.0))
    assert ctl.steps_per_solve == 5
    ctl.reset(1)
    st = level_state([[0, 0, 1]])
    sp = np.array([[1.0, 0, 1]])
    outs = [ctl.compute(k / 240, st, sp).copy() for k in range(10)]
    assert len(ctl.solve_times) == 2 and all(t >= 0 for t in ctl.solve_times)
    assert all(np.array_equal(outs[0], o) for o in outs[:5])
    stats = ctl.stats()
    assert stats["n_solves"] == 2 and stats["cpu_time_mean"] >= 0
    assert stats["n_qp_solves"] + stats["n_shortcuts"] == 2


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"rate": 50.0}, "mpc rate=50.0"),
        ({"rate": 480.0}, "mpc rate=480.0"),
        ({"horizon": 0}, "mpc horizon=0"),
        ({"solver": "nonesuch"}, "mpc solver='nonesuch'"),
        ({"q_position": -1.0}, "mpc q_position=-1.0"),
        ({"batch": "lots"}, "mpc batch='lots'"),
    ],
)
def test_bad_mpc_settings_raise_model_errors(kwargs, needle):
    with pytest.raises(ModelError) as info:
        MPCController(MPCConfig(**kwargs))
    assert needle in str(info.value)


def test_make_controller_names_and_outputs():
    assert isinstance(make_controller("pid"), PIDController)
    ctl = make_controller("mpc", output="rpm")
    assert isinstance(ctl, MPCController) and ctl.attitude is not None
    ctl.reset(2)
    rpm = ctl.compute(0.0, level_state([[0, 0, 1], [1, 0, 1]]), np.array([[0, 0, 1.0], [1, 0, 1]]))
    assert rpm.shape == (2, 4) and np.allclose(rpm, P.hover_rpm, rtol=1e-6)
    with pytest.raises(ParameterError, match="controller='lqr'"):
        make_controller("lqr")


# --- missing extras -----------------------------------------------------------------------


def test_require_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "casadi", None)
    with pytest.raises(ImportError) as info:
        require("casadi", "sim")
    assert isinstance(info.value, MissingExtraError)
    assert "swarmdes[sim]" in str(info.value) and "casadi" in str(info.value)


def test_mpc_without_casadi_names_the_extra(monkeypatch):
    # a CasADi plugin needs CasADi (the default, DAQP, does not: tests/sim/test_qp_daqp.py)
    monkeypatch.setitem(sys.modules, "casadi", None)
    with pytest.raises(ImportError, match=r"swarmdes\[sim\]"):
        MPCController(MPCConfig(solver="qpoases"))


def test_sim_modules_without_numpy_name_the_extra(monkeypatch):
    for name in list(sys.modules):
        if name == "numpy" or name.startswith("numpy.") or name.startswith("swarmdes.sim"):
            monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "numpy", None)
    import importlib

    with pytest.raises(ImportError, match=r"swarmdes\[sim\]"):
        importlib.import_module("swarmdes.sim.dynamics")


@pytest.mark.parametrize("batch", ["instances", "map", "block"])
def test_mpc_solves_only_the_constrained_instances_and_matches_the_full_qp(batch):
    # drone 0 flies a long way (speed and acceleration limits active on x and y),
    # drones 1-4 hold position: their plans are the unconstrained optimum
    pos = [[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [2.0, 0.0, 1.0], [3.0, 0.0, 1.0], [4.0, 0.0, 1.0]]
    vel = [[0.5, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    st = level_state(pos, vel)
    target = np.array(pos)
    target[0] = [4.0, -3.0, 1.0]
    target[2] += [0.02, 0.0, 0.0]
    sp = Setpoints(target)
    partial = MPCController(MPCConfig(batch=batch))
    partial.reset(5)
    full = MPCController(MPCConfig(batch=batch, shortcut=False))
    full.reset(5)
    for k in range(6):  # a few solves, so hot starts and warm plans are exercised
        a = partial.solve(k / 48, st, sp)
        b = full.solve(k / 48, st, sp)
        assert a.method == b.method == "qp"
        assert np.allclose(a.plan, b.plan, atol=1e-6)
    assert partial.n_qp_instances < 6 * 15  # only drone 0's constrained axes went to the solver
    assert full.n_qp_instances == 6 * 15
    assert partial.n_qp_instances >= 6  # drone 0 really is constrained every time
