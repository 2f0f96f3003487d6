"""Kinematic backend: N point masses (double integrators) with speed and acceleration limits.

The plant is :func:`swarmdes.sim.dynamics.double_integrator_step` written out for the
whole swarm with as few NumPy calls as possible (it runs every 1/240 s): the commanded
acceleration is clipped to the limit box, the disturbance added, the velocity clipped
to the speed box and the position advanced by the trapezoid rule (exact while no speed
limit is hit). Attitude is reported level at the heading held since reset.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ...foundation.extras import missing_extra
from .._ufuncs import clip
from ..controllers import CONTROL_RATE, Controller, MPCConfig, PIDGains, SwarmState
from ..controllers.attitude import AttitudeGains
from ..crazyflie import CrazyflieParams, FlightLimits
from ..dynamics import rotation_from_yaw
from .base import Backend

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover - exercised by monkeypatched imports
    raise missing_extra("numpy", "sim") from _exc

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = ["KinematicBackend"]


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
        state = self._state
        assert state is not None
        dt = self.dt
        # The plant enforces the acceleration box itself unless the controller
        # guarantees the same box (the built-in ones clip their output).
        a = command if self._trust_command else clip(command, self._a_lo, self._a_hi)
        if self._has_disturbance:
            a = a + self.disturbances
        v0 = state.velocities
        # Operators rather than ufunc(out=...) calls: keyword parsing costs more than
        # the temporaries at these sizes.
        v = clip(a * self._dt_n + v0, self._v_min, self._v_max)
        p = (v + v0) * self._half_dt_n + state.positions
        return SwarmState(self._steps * dt, p, v, self._attitudes, self._rotations, self._zeros)
