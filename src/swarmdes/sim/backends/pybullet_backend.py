"""PyBullet backend: N Crazyflie 2.x rigid bodies, rotor forces applied every 1/240 s.

Follows the physics of gym-pybullet-drones, the simulator of the paper (Burns et al.,
"A Case Study in Recovery of Drones using Discrete-Event Systems", arXiv 2604.21740,
Sec. IV-C): physics at 240 Hz (one ``stepSimulation`` per control step, no real-time
sleep), per-rotor thrust kf rpm^2 and drag torque km rpm^2, rotor speeds clipped to
[0, max_rpm]. Our own URDF (:func:`swarmdes.sim.crazyflie.write_urdf`) is a single
rigid link, so the four rotor forces and the reaction torques add up to one wrench on
it: one ``applyExternalForce`` (the collective thrust along body z plus drag, downwash
and any disturbance, world frame, at the centre of mass) and one
``applyExternalTorque`` (the rotor moments, world frame) per drone and step -- the
same wrench as gym-pybullet-drones' four forces on rigidly attached rotor links and a
torque, in two calls instead of five. PyBullet's default velocity damping is switched
off: the plant is :func:`swarmdes.sim.dynamics.quadrotor_rhs` with the
:class:`~swarmdes.sim.crazyflie.Effects` of ``effects`` (default: drag and ground
effect on, downwash and motor lag off), integrated by PyBullet.

Headless, the world is driven through PyBullet's C API (:mod:`.bullet_native`): one
ctypes call per step computes the wrench (:mod:`swarmdes.sim.native_rigid`), issues the
force and torque commands and ``stepSimulation``, and reads every drone's state (one
request each) into preallocated arrays; it issues the commands the Python module would,
so the states are bitwise those of the module path (tests/sim/test_pybullet_native.py).
The GUI, or a machine without gcc (``SWARMDES_NATIVE=0``), goes through the Python
module: two calls per drone read the state into one (N, 13) array. Euler angles are
computed only when :attr:`SwarmState.attitudes` is read.

:meth:`PyBulletBackend.advance` (the hybrid loop's steps between two sensing instants)
runs whole stretches of steps in one call on the native world -- the controller's
command, the avoidance test, the lead filter, the attitude law, the wrench, PyBullet's
step and the state read (:meth:`.bullet_native.NativeWorld.advance`) -- where the
controller allows it (the PID; the MPC between its solves), with the states of
stepping, bit for bit (tests/sim/test_pybullet_advance.py).

Headless (``p.DIRECT``) by default; ``gui=True`` opens the PyBullet window and needs a
display.
"""

from __future__ import annotations

import importlib.util
import math
import os
import sys
from dataclasses import replace
from typing import TYPE_CHECKING, Any

from ...foundation.extras import missing_extra, require
from ..controllers import CONTROL_RATE, Controller, MPCConfig, PIDGains, SwarmState
from ..controllers.attitude import AttitudeController, AttitudeGains, LeadFilter
from ..controllers.state import Setpoints, as_setpoints
from ..crazyflie import CrazyflieParams, Effects, FlightLimits, write_urdf
from ..dynamics import (
    downwash_forces,
    drag_forces,
    ground_effect_thrusts,
    motor_lag_factor,
    quat_to_rotation,
)
from ..native_rigid import library
from .base import Backend, BackendError
from .bullet_native import NativeWorld, RigidLoop, native_library

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover - exercised by monkeypatched imports
    raise missing_extra("numpy", "sim") from _exc

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = ["PyBulletBackend"]


def _has_display() -> bool:
    if sys.platform.startswith("linux"):
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


def _pybullet_installed() -> bool:
    try:
        return importlib.util.find_spec("pybullet") is not None
    except (ImportError, ValueError):
        return False


class PyBulletBackend(Backend):
    """N Crazyflies in one PyBullet world; the controller outputs rotor speeds (rpm).

    gui: open the PyBullet GUI (needs a display); ground: add a ground plane at z = 0;
    urdf_dir: where to write the generated URDF (default: a per-user cache dir);
    effects: the aerodynamic effects modelled (:class:`Effects`, default ``Effects()``;
    the ground effect needs ``ground``); native: drive the world through PyBullet's C
    API (:mod:`.bullet_native`; default: when headless and the compiled kernels are
    available), or through its Python module (``False``; ``_p`` and ``_client`` are
    then the module and the client id, for tests that reach into the world).
    """

    name = "pybullet"
    command = "rpm"

    def __init__(
        self,
        n_drones: int,
        controller: Controller | str = "mpc",
        *,
        params: CrazyflieParams | None = None,
        limits: FlightLimits | None = None,
        mpc: MPCConfig | None = None,
        pid: PIDGains | None = None,
        attitude_gains: AttitudeGains | None = None,
        dt: float = 1.0 / CONTROL_RATE,
        gui: bool = False,
        ground: bool = True,
        urdf_dir: str | None = None,
        effects: Effects | None = None,
        native: bool | None = None,
    ) -> None:
        eff = effects or Effects()
        if not ground and eff.ground_effect:
            eff = replace(eff, ground_effect=False)
        self.effects = self._effects = eff
        super().__init__(
            n_drones,
            controller,
            params=params,
            limits=limits,
            mpc=mpc,
            pid=pid,
            attitude_gains=attitude_gains,
            dt=dt,
        )
        prm = self.params
        pos = np.asarray(prm.rotor_positions)
        spin = np.asarray(prm.spin_directions, dtype=float)
        # Body torque = f @ thrust_map + w2 @ yaw_map for rotor thrusts f, rpm^2 w2.
        self._thrust_map = np.column_stack([pos[:, 1], -pos[:, 0], np.zeros(4)])
        self._yaw_map = np.column_stack([np.zeros(4), np.zeros(4), prm.km * spin])
        self._ground_effect = eff.ground_effect
        self._ground_far = 0.25 * prm.prop_radius * math.sqrt(prm.ground_effect_coeff / 4e-5)
        self._lag = motor_lag_factor(self.dt, eff.motor_time_constant)
        self._rpm = np.full((n_drones, 4), prm.hover_rpm)
        h_clip = 0.25 * prm.prop_radius * math.sqrt(15.0 * prm.ground_effect_coeff / 4.0)
        #: The wrench kernel's constants (native_rigid.WRENCH_CONSTS, then the rotors'
        #: x, y and km * spin).
        self.wrench_consts = np.array(
            [
                prm.kf,
                prm.max_rpm,
                self._lag,
                1.0 if eff.ground_effect else 0.0,
                1.0 if eff.drag else 0.0,
                1.0 if eff.downwash else 0.0,
                prm.prop_radius,
                prm.ground_effect_coeff,
                h_clip,
                0.0,
                self._ground_far,
                prm.drag_coeff_xy,
                prm.drag_coeff_z,
                prm.downwash_coeff_1,
                prm.downwash_coeff_2,
                prm.downwash_coeff_3,
                prm.mass,
                *pos[:, 0],
                *pos[:, 1],
                *(prm.km * spin),
            ]
        )
        from ..controllers.fused import plant_kernel

        #: The compiled rotor wrench (a wrapper taking arrays), or None: NumPy.
        self.kernel = plant_kernel()
        att = self.controller.attitude
        #: The attitude loop whose compiled output the plant may read in place.
        self._att = att if isinstance(att, AttitudeController) else None
        self._cmd = np.zeros((n_drones, 4))
        self._cmd_addr = int(self._cmd.ctypes.data)
        starts = np.array([[0.5 * i, 0.0, 1.0] for i in range(n_drones)])
        self.gui = gui
        self._client = -1
        self._p: Any = None
        #: The world driven through PyBullet's C API (headless), or None: the module.
        self.native: NativeWorld | None = None
        if not _pybullet_installed():
            require("pybullet", "sim")  # raises the error naming the extra
        if native and gui:
            raise BackendError("pybullet native=True drives a headless world: not with gui=True")
        lib = None if gui or native is False else native_library()
        if native and lib is None:
            raise BackendError(
                "pybullet native=True needs the compiled kernels (gcc, SWARMDES_NATIVE "
                "not 0) and PyBullet's C API"
            )
        #: The compiled steps of :meth:`advance` (None: stepped one by one).
        self.loop: RigidLoop | None = None
        if lib is not None:
            self.loop = RigidLoop(lib, n_drones, self.dt)
            self.native = NativeWorld(
                lib,
                n_drones,
                gravity=prm.gravity,
                dt=self.dt,
                urdf=str(write_urdf(prm, urdf_dir, visual=False)),
                starts=starts,
                ground=ground,
                consts=self.wrench_consts,
                rpm_state=self._rpm,
                disturbances=self.disturbances,
            )
            self.body_ids = self.native.body_ids
            self.ground_id = self.native.ground_id
        else:
            self._connect_module(gui, ground, urdf_dir, starts)

    def _connect_module(self, gui: bool, ground: bool, urdf_dir: str | None, starts: Any) -> None:
        """Build the world through PyBullet's Python module (the GUI, or no compiled path)."""
        p = require("pybullet", "sim")
        self._p = p
        if gui and not _has_display():
            raise BackendError(
                "pybullet gui=True needs a display, but DISPLAY is not set; "
                "run headless (gui=False) or set DISPLAY"
            )
        client = p.connect(p.GUI if gui else p.DIRECT)
        if client < 0:
            raise BackendError("pybullet could not connect to a physics server")
        self._client = client
        cid = {"physicsClientId": client}
        if gui:
            p.resetSimulation(**cid)
            p.configureDebugVisualizer(p.COV_ENABLE_GUI, 0, **cid)
        else:
            # As the C-API world (bullet_native): a fresh server's world is already
            # empty, and the renderer only serves getCameraImage (the same states).
            plugin = p.loadPlugin("tinyRendererPlugin", **cid)
            if plugin >= 0:
                p.unloadPlugin(plugin, **cid)
        p.setGravity(0.0, 0.0, -self.params.gravity, **cid)
        p.setTimeStep(self.dt, **cid)
        p.setRealTimeSimulation(0, **cid)
        self.ground_id = None
        if ground:
            shape = p.createCollisionShape(p.GEOM_PLANE, **cid)
            self.ground_id = p.createMultiBody(0.0, shape, **cid)
        urdf = str(write_urdf(self.params, urdf_dir, visual=gui))
        self.body_ids = []
        for xyz in starts:
            body = p.loadURDF(
                urdf, xyz.tolist(), [0.0, 0.0, 0.0, 1.0], flags=p.URDF_USE_INERTIA_FROM_FILE, **cid
            )
            # The model has no aerodynamic drag; PyBullet's default damping would add
            # an unphysical one.
            p.changeDynamics(body, -1, linearDamping=0.0, angularDamping=0.0, **cid)
            self.body_ids.append(body)
        self._world = p.WORLD_FRAME
        lib = library()
        self._states_fn = None if lib is None else lib.sw_states

    def advance(self, setpoints: Setpoints | ArrayLike, steps: int) -> SwarmState:
        """:meth:`Backend.advance`, in one compiled call per stretch of steps where the
        controller and the avoidance filter allow it (:class:`.bullet_native.RigidLoop`);
        a step the filter changes, or the controller computes in Python (an MPC solve),
        runs through :meth:`step`. The same states, bit for bit, as stepping."""
        loop, world, state = self.loop, self.native, self._state
        ctrl = self.controller
        att, lead = ctrl.attitude, ctrl.lead
        n = self.n_drones
        if (
            loop is None
            or world is None
            or state is None
            or type(att) is not AttitudeController
            or not att.compiled  # the attitude law in NumPy: agrees only to rounding
            or not (lead is None or (type(lead) is LeadFilter and lead.state.shape == (n, 3)))
        ):
            return super().advance(setpoints, steps)
        filt: Any = ctrl.acceleration_filter  # an Avoidance, when the loop can run it
        check = getattr(filt, "compiled_check", None) if filt is not None else None
        if filt is not None and check is None:
            return super().advance(setpoints, steps)  # a filter the loop cannot run
        sp = as_setpoints(setpoints, n)
        heading, _addr = att.heading_vectors(ctrl.hold_yaws if sp.yaws is None else sp.yaws)
        loop.bind_inner(lead, att.consts, heading, self._has_disturbance)
        done = 0
        while done < steps:
            want = ctrl.native_steps(loop, sp, steps - done)
            if want <= 0:
                state = self.step(sp)
                done += 1
                continue
            loop.use_check(check)
            taken, slot = world.advance(loop, want)
            if filt is not None:
                filt.checks += taken
            if taken:
                ctrl.native_taken(loop, taken)
                self._steps += taken
                state = self._state = self._publish(world.state(self._steps * self.dt, slot))
                done += taken
            if taken < want:  # the filter changes this step's commands: in Python
                state = self.step(sp)
                done += 1
        return state

    # --- plant ------------------------------------------------------------------------------
    def _publish(self, read: tuple[SwarmState, int, int]) -> SwarmState:
        """The state of a native read; the attitude loop is told where its arrays are."""
        state = read[0]
        if self._att is not None:
            self._att.plant_hint = read
        return state

    def _read_state(self) -> SwarmState:
        world = self.native
        if world is not None:
            return self._publish(world.read(self._steps * self.dt))
        get_pose, get_vel, cid = (
            self._p.getBasePositionAndOrientation,
            self._p.getBaseVelocity,
            self._client,
        )
        rows = []
        for body in self.body_ids:
            xyz, q = get_pose(body, cid)
            v, w = get_vel(body, cid)
            rows.append(xyz + q + v + w)
        x = np.array(rows)
        n = self.n_drones
        fn = self._states_fn
        if fn is not None:
            # The native world's arithmetic (bitwise the same states).
            pos, vel, rot, omega_body = (
                np.empty((n, 3)),
                np.empty((n, 3)),
                np.empty((n, 3, 3)),
                np.empty((n, 3)),
            )
            fn(n, x.ctypes.data, *(a.ctypes.data for a in (pos, vel, rot, omega_body)))
            return SwarmState(self._steps * self.dt, pos, vel, None, rot, omega_body)
        rot = quat_to_rotation(x[:, 3:7])
        # Body rates: w_body = R^T w_world, computed as the row vector w_world^T R.
        omega_body = (x[:, None, 10:13] @ rot)[:, 0, :]
        return SwarmState(self._steps * self.dt, x[:, 0:3], x[:, 7:10], None, rot, omega_body)

    def _place(self, i: int, xyz: NDArray[np.float64], yaw: float) -> None:
        world = self.native
        if world is not None:
            world.place(i, xyz, yaw)
            return
        p, cid = self._p, self._client
        q = p.getQuaternionFromEuler([0.0, 0.0, yaw])
        p.resetBasePositionAndOrientation(self.body_ids[i], xyz.tolist(), q, physicsClientId=cid)
        p.resetBaseVelocity(self.body_ids[i], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], physicsClientId=cid)

    def _reset(self, positions: NDArray[np.float64], yaws: NDArray[np.float64]) -> SwarmState:
        for i in range(self.n_drones):
            self._place(i, positions[i], float(yaws[i]))
        self._rpm[:] = self.params.hover_rpm
        return self._read_state()

    def _relocate(self, i: int, position: NDArray[np.float64]) -> SwarmState:
        state = self._state
        assert state is not None
        self._place(i, position, float(state.attitudes[i, 2]))
        return self._read_state()

    def _wrench(
        self, command: NDArray[np.float64], state: SwarmState
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """World-frame force and torque (N, 3) on the drones: the rotors (with lag, ground
        effect, drag), downwash and disturbances."""
        kernel = self.kernel
        if kernel is not None:
            force = np.empty((self.n_drones, 3))
            torque = np.empty((self.n_drones, 3))
            kernel(
                command,
                self._rpm,
                state.positions,
                state.velocities,
                state.rotations,
                self.disturbances,
                self._has_disturbance,
                self.wrench_consts,
                force,
                torque,
            )
            return force, torque
        return self._wrench_numpy(command, state)

    def _wrench_numpy(
        self, command: NDArray[np.float64], state: SwarmState
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """:meth:`_wrench` by NumPy calls (the path without the compiled kernels)."""
        prm = self.params
        rpm = np.minimum(np.maximum(command, 0.0), prm.max_rpm)
        if self._lag < 1.0:
            self._rpm += (rpm - self._rpm) * self._lag
            rpm = self._rpm
        w2 = rpm * rpm
        f = w2 * prm.kf
        rot = state.rotations
        # Above _ground_far the ground effect is below 4e-5 of the thrust: skipped.
        low = state.positions[:, 2] < self._ground_far
        if self._ground_effect and low.any():
            extra = ground_effect_thrusts(f, state.positions, rot, prm)
            extra[~low] = 0.0
            f = f + extra
        torque_body = f @ self._thrust_map + w2 @ self._yaw_map
        force = rot[:, :, 2] * f.sum(axis=1)[:, None]
        if self._effects.drag:
            force += drag_forces(state.velocities, rot, rpm, prm)
        torque: NDArray[np.float64] = (rot @ torque_body[:, :, None])[:, :, 0]
        if self._effects.downwash:
            force += downwash_forces(state.positions, prm)
        if self._has_disturbance:
            force += prm.mass * self.disturbances
        return force, torque

    def _advance(self, command: NDArray[np.float64]) -> SwarmState:
        world = self.native
        if world is not None:
            last = self._att.last_out if self._att is not None else None
            if last is not None and last[0] is command:
                addr = last[1]  # the attitude loop's output, read in place
            else:
                self._cmd[...] = command
                addr = self._cmd_addr
            return self._publish(world.step(addr, self._has_disturbance, self._steps * self.dt))
        p, cid = self._p, self._client
        state = self._state
        assert state is not None
        force, torque = self._wrench(command, state)
        apply_force, apply_torque, world_frame = (
            p.applyExternalForce,
            p.applyExternalTorque,
            self._world,
        )
        for body, f_i, x_i, t_i in zip(
            self.body_ids, force.tolist(), state.positions.tolist(), torque.tolist(), strict=True
        ):
            apply_force(body, -1, f_i, x_i, world_frame, cid)
            apply_torque(body, -1, t_i, world_frame, cid)
        p.stepSimulation(cid)
        return self._read_state()

    def close(self) -> None:
        if self.native is not None:
            self.native.close()
        if self._client >= 0:
            try:
                self._p.disconnect(physicsClientId=self._client)
            except Exception:
                pass
            self._client = -1

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass

    def stats(self) -> dict[str, Any]:
        out = super().stats()
        out["gui"] = self.gui
        out["effects"] = self._effects.to_dict()
        return out
