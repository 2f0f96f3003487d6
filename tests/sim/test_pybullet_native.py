"""The PyBullet world driven through the C API evolves bitwise as the Python module's."""

from __future__ import annotations

import numpy as np
import pytest

pybullet = pytest.importorskip("pybullet")

from swarmdes.sim.backends import make_backend  # noqa: E402
from swarmdes.sim.backends.bullet_native import native_library  # noqa: E402
from swarmdes.sim.crazyflie import CrazyflieParams, Effects, write_urdf  # noqa: E402


@pytest.fixture(autouse=True)
def _native():
    if native_library() is None:
        pytest.skip("compiled kernels off, or PyBullet's C API not found")


def _fly(native: bool, controller: str, effects: Effects, n: int = 4) -> list[np.ndarray]:
    """A rollout with a relocation and a disturbance; every state as one array."""
    start = np.column_stack([0.6 * np.arange(n), np.zeros(n), np.full(n, 0.4)])
    out = []
    with make_backend("pybullet", n, controller, effects=effects, native=native) as sim:
        assert (sim.native is not None) is native
        sim.reset(start, yaws=np.linspace(-0.5, 0.5, n))
        target = start + np.array([0.5, 0.3, 0.6])
        for k in range(480):
            if k == 100:
                sim.set_disturbance(1, [0.8, -0.4, 0.0])
            if k == 200:
                sim.relocate(2, np.array([1.0, 1.0, 0.3]))
            if k == 300:
                sim.clear_disturbances()
            st = sim.step(target)
            out.append(
                np.concatenate(
                    [
                        st.positions.ravel(),
                        st.velocities.ravel(),
                        st.rotations.ravel(),
                        st.angular_velocities.ravel(),
                    ]
                )
            )
    return out


@pytest.mark.parametrize(
    ("controller", "effects"),
    [
        ("pid", Effects()),
        ("mpc", Effects()),
        ("pid", Effects(downwash=True, motor_time_constant=0.03)),
    ],
)
def test_native_world_is_bitwise_the_module_world(controller, effects):
    native = _fly(True, controller, effects)
    module = _fly(False, controller, effects)
    assert np.ptp(np.array(native)[:, :12]) > 0.3  # the drones flew (the test can fail)
    for k, (a, b) in enumerate(zip(native, module, strict=True)):
        assert np.array_equal(a, b), f"step {k}: max difference {np.abs(a - b).max()}"


def test_states_are_snapshots():
    with make_backend("pybullet", 3, "pid") as sim:
        first = sim.reset(np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [2.0, 0.0, 1.0]]))
        kept = (first.positions.copy(), first.rotations.copy())
        for _ in range(600):  # past the end of a chunk of state slots
            last = sim.step(np.array([[0.5, 0.0, 1.2], [1.5, 0.0, 1.2], [2.5, 0.0, 1.2]]))
        assert np.array_equal(first.positions, kept[0])
        assert np.array_equal(first.rotations, kept[1])
        assert np.abs(last.positions[:, 0] - [0.5, 1.5, 2.5]).max() < 0.05


def test_native_world_needs_headless():
    from swarmdes.sim.backends.base import BackendError

    with pytest.raises(BackendError, match="headless"):
        make_backend("pybullet", 1, "pid", gui=True, native=True)


def test_urdf_without_visuals_has_the_same_dynamics():
    prm = CrazyflieParams()
    cid = pybullet.connect(pybullet.DIRECT)
    try:
        bodies = [
            pybullet.loadURDF(
                str(write_urdf(prm, visual=v)),
                [float(k), 0.0, 1.0],
                flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
                physicsClientId=cid,
            )
            for k, v in enumerate((True, False))
        ]
        infos = [pybullet.getDynamicsInfo(b, -1, physicsClientId=cid) for b in bodies]
        assert infos[0] == infos[1]
        assert infos[0][0] == pytest.approx(prm.mass)
        assert infos[0][2] == pytest.approx((prm.ixx, prm.iyy, prm.izz))
        # Seven visual shapes (hub, two arms, four rotors); without them only the
        # collision cylinder is drawn.
        shapes = [len(pybullet.getVisualShapeData(b, physicsClientId=cid)) for b in bodies]
        assert shapes == [7, 1]
    finally:
        pybullet.disconnect(physicsClientId=cid)
