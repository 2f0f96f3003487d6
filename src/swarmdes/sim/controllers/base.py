"""The controller interface (the records it reads and writes are in :mod:`.state`).

A controller maps ``(t, states, setpoints)`` to one command per drone, for all drones
at once (arrays with a leading drone axis)::

    commands = controller.compute(t, states, setpoints)

Every controller here is a *position* controller producing a world-frame acceleration
command (m/s^2, gravity excluded); :meth:`Controller.compute` returns that directly when
``output == "acceleration"`` (the kinematic point-mass plant) or passes it through the
shared inner loop of :mod:`.attitude` (acceleration -> thrust and attitude -> attitude
PD at the control rate -> motor mixer) and returns rotor speeds in rpm when
``output == "rpm"`` (the PyBullet rigid body).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, ClassVar, Literal

from ...foundation.extras import missing_extra
from ..crazyflie import CrazyflieParams, FlightLimits, ParameterError
from .attitude import AttitudeController, AttitudeGains, LeadFilter
from .catalogue import CONTROL_RATE
from .state import Setpoints, SwarmState, as_setpoints, float_array

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover - exercised by monkeypatched imports
    raise missing_extra("numpy", "sim") from _exc

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = ["Output", "Controller", "COMMAND_PID", "COMMAND_HELD"]

Output = Literal["acceleration", "rpm"]

#: The command a compiled loop computes each step (its ``struct.command``, set by a
#: controller's :meth:`Controller.native_steps`): the PID position law, or a held
#: acceleration (the MPC's plan between solves).
COMMAND_PID = 0
COMMAND_HELD = 1


class Controller(ABC):
    """A position controller for N drones, optionally followed by the attitude/mixer loop.

    Subclasses implement :meth:`acceleration`; :meth:`compute` is the public entry point.
    ``dt`` is the period at which :meth:`compute` is called (default 1/240 s).
    """

    name: ClassVar[str] = "controller"
    #: True if :meth:`acceleration` guarantees its output lies in the limit box of
    #: ``self.limits`` (the built-in controllers clip it); a plant with the same limits
    #: may then skip clipping it again.
    bounded_output: ClassVar[bool] = False

    def __init__(
        self,
        *,
        output: Output = "acceleration",
        params: CrazyflieParams | None = None,
        limits: FlightLimits | None = None,
        attitude_gains: AttitudeGains | None = None,
        dt: float = 1.0 / CONTROL_RATE,
    ) -> None:
        if output not in ("acceleration", "rpm"):
            raise ParameterError(f"controller output={output!r} must be 'acceleration' or 'rpm'")
        self.output: Output = output
        self.params = params or CrazyflieParams()
        self.limits = (limits or FlightLimits()).validate(self.params)
        if not (dt > 0.0):
            raise ParameterError(f"control period dt={dt!r} must be positive")
        self.dt = float(dt)
        self.attitude: AttitudeController | None = None
        #: The lead filter before the attitude loop (AttitudeGains.lead_s), or None.
        self.lead: LeadFilter | None = None
        if output == "rpm":
            self.attitude = AttitudeController(self.params, self.limits, attitude_gains)
            gains = self.attitude.gains
            if gains.lead_s > 0.0:
                from .inner_model import identify_inner_loop

                tau = identify_inner_loop(self.params, self.limits, gains, self.dt).attitude_tau
                if tau > gains.lead_s:
                    self.lead = LeadFilter(tau, gains.lead_s, self.dt)
        lo = np.array([-self.limits.max_accel_xy] * 2 + [-self.limits.max_accel_down])
        hi = np.array([self.limits.max_accel_xy] * 2 + [self.limits.max_accel_up])
        self.accel_lower: NDArray[np.float64] = lo
        self.accel_upper: NDArray[np.float64] = hi
        self.speed_limit: NDArray[np.float64] = np.array(
            [self.limits.max_speed_xy] * 2 + [self.limits.max_speed_z]
        )
        #: ``f(t, states, acceleration) -> acceleration`` applied to every command before
        #: the attitude loop (the collision-avoidance safety filter, sim.avoidance).
        self.acceleration_filter: Callable[[float, SwarmState, NDArray[np.float64]], Any] | None = (
            None
        )
        self.n_drones = 0
        self.hold_yaws: NDArray[np.float64] = np.zeros(0)
        self.last_acceleration: NDArray[np.float64] = np.zeros((0, 3))
        self.accel_lower_n = self.accel_upper_n = np.zeros((0, 3))
        self.speed_limit_n = self.speed_lower_n = np.zeros((0, 3))

    # --- interface ----------------------------------------------------------------------
    def reset(self, n_drones: int, yaws: ArrayLike | None = None) -> None:
        """Forget all internal state (integrators, warm starts) for ``n_drones`` drones
        whose yaw is held at ``yaws`` (rad, default 0) unless setpoints give one."""
        if n_drones < 1:
            raise ParameterError(f"n_drones={n_drones!r} must be at least 1")
        self.n_drones = n = int(n_drones)
        self.hold_yaws = float_array("yaws", 0.0 if yaws is None else yaws, (n,))
        self.last_acceleration = np.zeros((n, 3))
        # Limits broadcast to (N, 3) once: same-shape ufuncs are ~2x cheaper than
        # broadcasting ones at these sizes, and this runs 240 times a second.
        self.accel_lower_n = np.tile(self.accel_lower, (n, 1))
        self.accel_upper_n = np.tile(self.accel_upper, (n, 1))
        self.speed_limit_n = np.tile(self.speed_limit, (n, 1))
        self.speed_lower_n = -self.speed_limit_n
        if self.lead is not None:
            self.lead.reset(n)
        self._reset(n)

    def compute(
        self, t: float, states: SwarmState, setpoints: Setpoints | ArrayLike
    ) -> NDArray[np.float64]:
        """Commands for all drones: accelerations (N, 3) in m/s^2 or rotor speeds (N, 4) in rpm."""
        if states.positions.shape[0] != self.n_drones:
            self.reset(states.positions.shape[0], states.attitudes[:, 2])
        sp = as_setpoints(setpoints, self.n_drones)
        acc = self.acceleration(t, states, sp)
        if self.acceleration_filter is not None:
            acc = self.acceleration_filter(t, states, acc)
        self.last_acceleration = acc
        if self.attitude is None:
            return acc
        yaws = self.hold_yaws if sp.yaws is None else sp.yaws
        if self.lead is not None:
            acc = self.lead(acc)
        return self.attitude.rpm(states, acc, yaws)

    @abstractmethod
    def acceleration(
        self, t: float, states: SwarmState, setpoints: Setpoints
    ) -> NDArray[np.float64]:
        """World-frame acceleration commands (N, 3), m/s^2, inside the limit box."""

    def native_steps(self, loop: Any, setpoints: Setpoints, steps: int) -> int:
        """How many of the next ``steps`` control steps a compiled point-mass loop
        (:class:`~swarmdes.sim.backends.point_mass_native.PointMassLoop`) may compute
        this controller's commands for, once this has loaded its settings and state
        into ``loop``. 0 (the default) means none: the backend calls :meth:`compute`.
        A controller says so only where the loop computes exactly what
        :meth:`acceleration` would (before the filter), and what follows it
        (:meth:`native_output`)."""
        return 0

    def native_output(self, loop: Any) -> bool:
        """Whether ``loop`` computes what :meth:`compute` does with the acceleration
        (after the filter): nothing more for an acceleration output; the lead filter and
        the attitude law for a rotor-speed output, where the loop runs them
        (``loop.runs_attitude``: the PyBullet backend's,
        :class:`~swarmdes.sim.backends.bullet_native.RigidLoop`, which loads
        :attr:`lead`'s state and :attr:`attitude`'s constants itself)."""
        return self.attitude is None or bool(getattr(loop, "runs_attitude", False))

    def native_taken(self, loop: Any, taken: int) -> None:
        """Take back the state ``loop`` left after ``taken`` compiled steps (at least
        one): ``last_acceleration`` and the controller's own memory. (A loop that runs
        the lead filter advances its state in place.)"""
        self.last_acceleration = loop.last.copy()

    def _reset(self, n_drones: int) -> None:  # noqa: B027 - optional hook
        """Subclass hook: clear internal state for ``n_drones`` drones."""

    def stats(self) -> dict[str, Any]:
        """Controller-specific counters (e.g. MPC solve times); JSON-serialisable."""
        return {"controller": self.name, "output": self.output}
