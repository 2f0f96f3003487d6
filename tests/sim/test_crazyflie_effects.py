"""The Crazyflie's rotor layout and spin directions, and the aerodynamic effects.

Reference values: Bitcraze crazyflie-firmware ``power_distribution_quadrotor.c``
(motor signs of the force/torque mixer) and gym-pybullet-drones' ``cf2x.urdf``
coefficients (see :mod:`swarmdes.sim.crazyflie`).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarmdes.sim.controllers import Controller, Mixer
from swarmdes.sim.crazyflie import CrazyflieParams, Effects, ParameterError
from swarmdes.sim.dynamics import (
    downwash_forces,
    drag_forces,
    ground_effect_thrusts,
    motor_lag_factor,
    quadrotor_rhs,
    rotation_from_yaw,
)

P = CrazyflieParams()
HZ = 240


def test_rotor_layout_is_the_crazyflie_motor_order():
    # M1 front-right, M2 rear-right, M3 rear-left, M4 front-left (x forward, y left).
    signs = [(np.sign(x), np.sign(y)) for x, y, _ in P.rotor_positions]
    assert signs == [(1, -1), (-1, -1), (-1, 1), (1, 1)]
    # M1 and M3 counter-clockwise (reaction -z), M2 and M4 clockwise (+z).
    assert P.spin_directions == (-1, 1, -1, 1)


def test_mixer_matches_the_firmware_force_torque_signs():
    """powerDistributionForceTorque: m1 = T-r-p-y, m2 = T-r+p+y, m3 = T+r+p-y, m4 = T+r-p+y."""
    mixer = Mixer(P)
    base = mixer.rotor_thrusts(np.array([P.weight]), np.zeros((1, 3)))[0]
    expected = {0: [-1, -1, 1, 1], 1: [-1, 1, 1, -1], 2: [-1, 1, -1, 1]}
    for axis, signs in expected.items():
        torque = np.zeros((1, 3))
        torque[0, axis] = 1e-5
        delta = mixer.rotor_thrusts(np.array([P.weight]), torque)[0] - base
        assert np.sign(delta).tolist() == signs


def _by_position(d: float) -> np.ndarray:
    """Rotor speeds h (1 + d) at the front-right and rear-left rotors (wherever they sit in
    the model's order), h (1 - d) at the other two: fixed by physical position."""
    h = P.hover_rpm
    return np.array([h * (1 + d) if x * y < 0 else h * (1 - d) for x, y, _ in P.rotor_positions])


def _yaw_after(rpm: np.ndarray, seconds: float) -> float:
    """Open-loop yaw (deg) of the rigid-body model under constant rotor speeds."""
    from scipy.integrate import solve_ivp

    x0 = np.r_[0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
    sol = solve_ivp(lambda t, x: quadrotor_rhs(t, x, rpm, P), (0.0, seconds), x0, rtol=1e-9)
    qx, qy, qz, qw = sol.y[6:10, -1]
    return math.degrees(math.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz)))


def test_open_loop_yaw_sign_follows_the_spin_directions():
    """Front-right and rear-left rotors (M1, M3: counter-clockwise) faster: the body
    turns clockwise seen from above (yaw < 0), as a real Crazyflie does.

    Yaw torque tau = km h^2 (2 (1 + d)^2 - 2 (1 - d)^2) = 8 d km h^2 and
    psi(t) = tau t^2 / (2 izz), with rpm = h (1 +- 1 %).
    """
    h = P.hover_rpm
    d = 0.01
    rpm = _by_position(d)
    tau = P.km * h * h * (2 * (1 + d) ** 2 - 2 * (1 - d) ** 2)
    t = 0.4
    expected = -math.degrees(tau * t * t / (2 * P.izz))
    yaw = _yaw_after(rpm, t)
    assert yaw < -10.0
    assert yaw == pytest.approx(expected, rel=0.02)


pybullet = pytest.importorskip("pybullet")


class _OpenLoop(Controller):
    name = "open-loop"

    def __init__(self, rpm: np.ndarray) -> None:
        super().__init__(output="rpm")
        self.rpm = rpm

    def acceleration(self, t, states, setpoints):
        return np.zeros((states.n_drones, 3))

    def compute(self, t, states, setpoints):
        return self.rpm


def test_pybullet_open_loop_yaw_sign():
    from swarmdes.sim.backends import make_backend

    rpm = _by_position(0.01)[None]
    with make_backend("pybullet", 1, _OpenLoop(rpm), effects=Effects.none()) as sim:
        sim.reset([[0.0, 0.0, 1.0]])
        traj = sim.rollout(np.zeros((1, 3)), int(0.4 * HZ))
    yaw = math.degrees(traj.attitudes[-1, 0, 2])
    assert yaw == pytest.approx(_yaw_after(rpm[0], traj.times[-1]), rel=0.03)
    assert yaw < -10.0


def test_drag_is_a_tenth_of_the_acceleration_box_at_one_metre_per_second():
    h = P.hover_rpm
    v = np.array([[1.0, 0.0, 0.0]])
    f = drag_forces(v, rotation_from_yaw(np.array([0.7])), np.full((1, 4), h), P)
    # 9.1785e-7 N s/(m rad) * 4 * 14468 rpm * 2 pi / 60 * 1 m/s = 5.56e-3 N: 0.206 m/s^2.
    expected = 9.1785e-7 * 4 * h * 2 * math.pi / 60
    assert f[0] == pytest.approx([-expected, 0.0, 0.0], abs=1e-12)
    assert expected / P.mass == pytest.approx(0.206, abs=0.002)


def test_ground_effect_at_the_clip_height_and_far_away():
    f = np.full((2, 4), P.weight / 4)
    pos = np.array([[0.0, 0.0, 0.01], [0.0, 0.0, 1.0]])
    extra = ground_effect_thrusts(f, pos, rotation_from_yaw(np.zeros(2)), P)
    h_clip = 0.25 * P.prop_radius * math.sqrt(15 * P.ground_effect_coeff / 4)
    assert h_clip == pytest.approx(0.0378, abs=1e-4)
    ratio = P.ground_effect_coeff * (P.prop_radius / (4 * h_clip)) ** 2
    assert extra[0] / f[0] == pytest.approx([ratio] * 4)
    assert ratio == pytest.approx(0.266, abs=0.002)
    assert (extra[1] / f[1]).max() < 5e-4


def test_downwash_pushes_only_the_drone_below():
    pos = np.array([[0.0, 0.0, 1.5], [0.0, 0.0, 1.0], [3.0, 0.0, 1.0]])
    f = downwash_forces(pos, P)
    alpha = P.downwash_coeff_1 * (P.prop_radius / (4 * 0.5)) ** 2
    assert f[0].tolist() == [0.0, 0.0, 0.0]
    assert f[1] == pytest.approx([0.0, 0.0, -alpha])
    assert abs(f[2, 2]) < 1e-12  # 3 m aside, the plume is ~3 cm wide


def test_motor_lag_and_effect_settings():
    assert motor_lag_factor(1 / HZ, 0.0) == 1.0
    assert motor_lag_factor(0.05, 0.05) == pytest.approx(1 - math.exp(-1))
    with pytest.raises(ParameterError, match="motor_time_constant"):
        Effects(motor_time_constant=-1.0)
    with pytest.raises(ParameterError, match="unknown effect"):
        Effects.from_dict({"wind": True})
    assert Effects.from_dict(Effects().to_dict()) == Effects()
    assert Effects().drag and Effects().ground_effect and not Effects().downwash


def test_pybullet_drag_decelerates_a_coasting_drone_and_motor_lag_delays_thrust():
    from swarmdes.sim.backends import make_backend

    h = P.hover_rpm
    hover = np.full((1, 4), h)
    # Coasting at 1 m/s with hover thrust: drag decelerates at about 0.206 m/s^2.
    with make_backend("pybullet", 1, _OpenLoop(hover), ground=False, native=False) as sim:
        sim.reset([[0.0, 0.0, 1.0]])
        sim._p.resetBaseVelocity(
            sim.body_ids[0], [1.0, 0, 0], [0, 0, 0], physicsClientId=sim._client
        )
        sim._state = sim._read_state()
        traj = sim.rollout(np.zeros((1, 3)), HZ // 2)
    decel = (traj.velocities[0, 0, 0] - traj.velocities[-1, 0, 0]) / traj.times[-1]
    assert decel == pytest.approx(0.206, rel=0.05)
    # A 20 % step in rotor speed through a 50 ms motor lag: less climb than without lag.
    climbs = []
    for tau in (0.0, 0.05):
        eff = Effects(drag=False, ground_effect=False, motor_time_constant=tau)
        with make_backend("pybullet", 1, _OpenLoop(hover * 1.2), effects=eff) as sim:
            sim.reset([[0.0, 0.0, 1.0]])
            traj = sim.rollout(np.zeros((1, 3)), HZ // 10)
        climbs.append(traj.positions[-1, 0, 2] - 1.0)
    assert climbs[1] < 0.6 * climbs[0]
