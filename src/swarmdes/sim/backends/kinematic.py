"""Kinematic backend: N point masses (double integrators) with speed and acceleration limits.

The plant is :func:`swarmdes.sim.dynamics.double_integrator_step` written out for the
whole swarm with as few NumPy calls as possible (it runs every 1/240 s): the commanded
acceleration is clipped to the limit box, the disturbance added, the velocity clipped
to the speed box and the position advanced by the trapezoid rule (exact while no speed
limit is hit). Attitude is reported level at the heading held since reset.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ...foundation.extras import missing_extra
from .._ufuncs import clip
from ..controllers import CONTROL_RATE, Controller, SwarmState
from ..controllers.attitude import AttitudeGains
from ..controllers.inner_model import rigid_body_response
from ..controllers.state import Setpoints, as_setpoints
from ..crazyflie import CrazyflieParams, Effects, FlightLimits, ParameterError
from ..dynamics import rotation_from_yaw
from .base import Backend
from .point_mass_native import COMMAND_HELD, PointMassLoop, point_mass_library

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover - exercised by monkeypatched imports
    raise missing_extra("numpy", "sim") from _exc

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from ..controllers import MPCConfig, PIDGains

__all__ = ["KinematicBackend", "TwinBackend"]


def _frozen(a: NDArray[np.float64]) -> NDArray[np.float64]:
    a.flags.writeable = False
    return a


class KinematicBackend(Backend):
    """Vectorised double-integrator swarm; the controller outputs accelerations."""

    name = "kinematic"
    command = "acceleration"
    clips_speed = True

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
    ) -> None:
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
        lim = self.limits
        n = n_drones
        # Limits and constants pre-broadcast to (N, 3): see Controller.reset.
        self._a_lo = np.tile([-lim.max_accel_xy, -lim.max_accel_xy, -lim.max_accel_down], (n, 1))
        self._a_hi = np.tile([lim.max_accel_xy, lim.max_accel_xy, lim.max_accel_up], (n, 1))
        self._v_max = np.tile([lim.max_speed_xy, lim.max_speed_xy, lim.max_speed_z], (n, 1))
        self._v_min = -self._v_max
        self._trust_command = (
            self.controller.bounded_output and self.controller.limits == self.limits
        )
        self._dt_n = np.full((n, 3), self.dt)
        self._half_dt_n = np.full((n, 3), 0.5 * self.dt)
        self._zeros = _frozen(np.zeros((n, 3)))
        self._attitudes = self._zeros
        self._rotations = _frozen(np.broadcast_to(np.eye(3), (n, 3, 3)).copy())
        # the compiled steps (False: not looked up yet; None: none, step in NumPy)
        self._native: PointMassLoop | bool | None = False
        self._loop_state: SwarmState | None = None  # the state the loop's p, v hold
        self._loop_check: tuple[Any, int | None] = (False, None)  # the test it runs

    def advance(self, setpoints: Setpoints | ArrayLike, steps: int) -> SwarmState:
        """:meth:`Backend.advance`, in one compiled call per stretch of steps where the
        controller and the avoidance filter allow it (:mod:`.point_mass_native`); a
        step the filter changes runs through :meth:`step`. The same states, bit for
        bit, as stepping."""
        loop = self._loop()
        state = self._state
        if loop is None or state is None:
            return super().advance(setpoints, steps)
        ctrl = self.controller
        filt: Any = ctrl.acceleration_filter  # an Avoidance, when the loop can run it
        check = getattr(filt, "compiled_check", None) if filt is not None else None
        if filt is not None and check is None:
            return super().advance(setpoints, steps)  # a filter the loop cannot run
        sp = as_setpoints(setpoints, self.n_drones)
        done = 0
        while done < steps:
            want = ctrl.native_steps(loop, sp, steps - done)
            if want <= 0:  # the controller's step in Python (an MPC solve)
                state = self._python_command_step(loop, sp, state)
                done += 1
                continue
            seen = (check, None if check is None else check.version)
            if seen != self._loop_check:  # the filter's half-spaces changed
                loop.use_check(check)
                self._loop_check = seen
            if state is not self._loop_state:  # the loop's buffers hold an older state
                loop.p[...] = state.positions
                loop.v[...] = state.velocities
            self._load_plant(loop)
            taken = loop.run(want)
            if filt is not None:
                filt.checks += taken
            if taken:
                ctrl.native_taken(loop, taken)
                self._store_plant(loop)
                self._steps += taken
                state = self._state_from_loop(loop)
                done += taken
            if taken < want:  # the filter changes this step's commands: in Python
                state = self._python_command_step(loop, sp, state)
                done += 1
        return state

    def _python_command_step(
        self, loop: PointMassLoop, sp: Setpoints, state: SwarmState
    ) -> SwarmState:
        """:meth:`step` with the command from :meth:`Controller.compute` (a solve, the
        filter's QP) and the plant's step compiled: the loop holds that command for
        one step, without the filter's test (the command is the filter's) or the
        controller's own updates (compute made them), then gets its settings back."""
        command = self.controller.compute(self._steps * self.dt, state, sp)
        self._steps += 1
        s = loop.struct
        kept = (s.command, s.mpc_lag, s.check)
        s.command, s.mpc_lag, s.check = COMMAND_HELD, 0, 0
        loop.held[: self.n_drones] = command
        if state is not self._loop_state:
            loop.p[...] = state.positions
            loop.v[...] = state.velocities
        self._load_plant(loop)
        loop.run(1)
        self._store_plant(loop)
        s.command, s.mpc_lag, s.check = kept
        return self._state_from_loop(loop)

    def _state_from_loop(self, loop: PointMassLoop) -> SwarmState:
        """The state the loop's buffers hold (copied: a state is a snapshot), now the
        backend's."""
        state = SwarmState(
            self._steps * self.dt,
            loop.p.copy(),
            loop.v.copy(),
            self._attitudes,
            self._rotations,
            self._zeros,
        )
        self._state = self._loop_state = state
        return state

    def _loop(self) -> PointMassLoop | None:
        loop = self._native
        if loop is False:
            lib = point_mass_library()
            loop = self._native = (
                None if lib is None else PointMassLoop(lib, self.n_drones, self.dt)
            )
            if loop is not None:
                s = loop.struct
                s.trust = int(self._trust_command)
                for name, values in (
                    ("pa_lo", self._a_lo[0]),
                    ("pa_hi", self._a_hi[0]),
                    ("v_max", self._v_max[0]),
                ):
                    loop.set_vector(name, values)
                self._configure_plant(loop)
        return self._native if isinstance(self._native, PointMassLoop) else None

    def _configure_plant(self, loop: PointMassLoop) -> None:
        """The plant's constants in a new loop (the point mass has none beyond the
        boxes)."""

    def _load_plant(self, loop: PointMassLoop) -> None:
        """The plant's part of the loop's state (the disturbance; the twin's lag)."""
        disturbed = self._has_disturbance
        loop.struct.disturbed = int(disturbed)
        if disturbed:
            loop.held[self.n_drones :] = self.disturbances

    def _store_plant(self, loop: PointMassLoop) -> None:
        """Take back the plant's part of the state after compiled steps."""

    def _reset(self, positions: NDArray[np.float64], yaws: NDArray[np.float64]) -> SwarmState:
        att = np.zeros((self.n_drones, 3))
        att[:, 2] = yaws
        self._attitudes = _frozen(att)
        self._rotations = _frozen(rotation_from_yaw(yaws))
        return SwarmState(
            0.0,
            positions,
            np.zeros((self.n_drones, 3)),
            self._attitudes,
            self._rotations,
            self._zeros,
        )

    def _advance(self, command: NDArray[np.float64]) -> SwarmState:
        # The plant enforces the acceleration box itself unless the controller
        # guarantees the same box (the built-in ones clip their output).
        a = command if self._trust_command else clip(command, self._a_lo, self._a_hi)
        return self._integrate(a)

    def _integrate(self, a: NDArray[np.float64]) -> SwarmState:
        """One step with the acceleration ``a`` realised (before the disturbance)."""
        state = self._state
        assert state is not None
        dt = self.dt
        if self._has_disturbance:
            a = a + self.disturbances
        v0 = state.velocities
        # Operators rather than ufunc(out=...) calls: keyword parsing costs more than
        # the temporaries at these sizes.
        v = clip(a * self._dt_n + v0, self._v_min, self._v_max)
        p = (v + v0) * self._half_dt_n + state.positions
        return SwarmState(self._steps * dt, p, v, self._attitudes, self._rotations, self._zeros)


class TwinBackend(KinematicBackend):
    """The kinematic twin of the PyBullet rigid body (backend ``twin``).

    The point mass of :class:`KinematicBackend`, but a command is realised as the rigid
    body realises it (:func:`~swarmdes.sim.controllers.inner_model.rigid_body_response`):
    horizontally through the first-order lag identified on the simulated drone behind
    its attitude loop and lead filter (0.040 s with the default gains), vertically at
    once, and against the rotor drag linearised at hover (cf2x coefficients, 0.21 and
    0.23 1/s), the drag the PyBullet plant applies by default (``Effects``). The MPC
    predicts with the same response, as it does on PyBullet. Trial 1 start 1 flies within
    0.1 m of the PyBullet run at every sample (tests/sim/test_twin.py), where the
    paper's point mass (``kinematic``) drifts 1.6 m apart over the run; it stays the
    default backend of the paper's discrete analysis.
    """

    name = "twin"

    def __init__(
        self,
        n_drones: int,
        controller: Controller | str = "mpc",
        *,
        effects: Effects | None = None,
        **options: Any,
    ) -> None:
        """``options`` are :class:`KinematicBackend`'s; ``effects`` those of the rigid
        body whose response is twinned (default: PyBullet's default effects)."""
        params = options.pop("params", None) or CrazyflieParams()
        limits = (options.pop("limits", None) or FlightLimits()).validate(params)
        dt = options.get("dt", 1.0 / CONTROL_RATE)
        if isinstance(dt, bool) or not isinstance(dt, int | float) or not dt > 0.0:
            raise ParameterError(f"dt={dt!r} must be positive")
        gains = options.get("attitude_gains")
        # set before the controller is built, so the MPC predicts with it
        self.response = rigid_body_response(params, limits, gains, dt, effects)
        super().__init__(n_drones, controller, params=params, limits=limits, **options)
        r = self.response
        self._lag_weight = float(-np.expm1(-self.dt / r.lag_s)) if r.lag_s > 0.0 else 1.0
        self._drag = np.tile([r.drag_xy, r.drag_xy, r.drag_z], (n_drones, 1))
        self._realised = np.zeros((n_drones, 3))

    def _reset(self, positions: NDArray[np.float64], yaws: NDArray[np.float64]) -> SwarmState:
        self._realised = np.zeros((self.n_drones, 3))
        return super()._reset(positions, yaws)

    def _configure_plant(self, loop: PointMassLoop) -> None:
        s = loop.struct
        s.twin, s.lag_w = 1, self._lag_weight
        loop.set_vector("drag", self._drag[0])

    def _load_plant(self, loop: PointMassLoop) -> None:
        super()._load_plant(loop)
        loop.realised[...] = self._realised

    def _store_plant(self, loop: PointMassLoop) -> None:
        self._realised[...] = loop.realised

    def _advance(self, command: NDArray[np.float64]) -> SwarmState:
        state = self._state
        assert state is not None
        a = command if self._trust_command else clip(command, self._a_lo, self._a_hi)
        real = self._realised
        real[:, :2] += (a[:, :2] - real[:, :2]) * self._lag_weight
        real[:, 2] = a[:, 2]
        return self._integrate(real - self._drag * state.velocities)
