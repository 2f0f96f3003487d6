"""The backend interface: N drones, a controller, one control period per :meth:`Backend.step`.

A backend owns the plant (point mass or PyBullet rigid body) and a position controller
from :mod:`swarmdes.sim.controllers`. The hybrid loop above calls, every Delta t =
1/240 s::

    state = backend.step(setpoints)     # setpoints: (N, 3) targets in m, or Setpoints

and reads positions, velocities and attitudes from the returned :class:`SwarmState`.
Simulation time is ``t = k * dt`` with ``k`` the number of steps since :meth:`reset`
(Burns et al., "A Case Study in Recovery of Drones using Discrete-Event Systems",
arXiv 2604.21740, Sec. IV-C). :meth:`set_disturbance` adds a persistent world-frame
acceleration to one drone -- e.g. the drift of an unsafe zone toward the no-fly zone.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

from swarmdes.des.errors import ModelError

from ...foundation.extras import missing_extra, require
from ..controllers import (
    CONTROL_RATE,
    Controller,
    Output,
    Setpoints,
    SwarmState,
    make_controller,
)
from ..controllers.attitude import AttitudeGains
from ..controllers.inner_model import PlantResponse
from ..crazyflie import CrazyflieParams, Effects, FlightLimits, ParameterError

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover - exercised by monkeypatched imports
    raise missing_extra("numpy", "sim") from _exc

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    # annotations only: a PID run never loads the MPC's modules
    from ..controllers import MPCConfig, PIDGains

__all__ = ["BackendError", "Backend", "Trajectory", "SetpointSource"]


class BackendError(ModelError):
    """A backend cannot do what was asked (no display for the GUI, not reset, ...)."""


#: Setpoints for a rollout: fixed, or a function of (t, state) called every step.
SetpointSource = Setpoints | np.ndarray | Callable[[float, SwarmState], Any]


@dataclass(frozen=True)
class Trajectory:
    """A recorded rollout: times (K,) in s; positions, velocities, attitudes (K, N, 3)."""

    times: NDArray[np.float64]
    positions: NDArray[np.float64]
    velocities: NDArray[np.float64]
    attitudes: NDArray[np.float64]

    def to_dict(self) -> dict[str, Any]:
        return {
            "times": self.times.tolist(),
            "positions": self.positions.tolist(),
            "velocities": self.velocities.tolist(),
            "attitudes": self.attitudes.tolist(),
        }

    def plot(self, ax: Any = None) -> Any:
        """Plot x, y, z of every drone against time (needs the ``report`` extra)."""
        plt = require("matplotlib.pyplot", "report")
        if ax is None:
            _fig, ax = plt.subplots(3, 1, sharex=True)
        for k, label in enumerate("xyz"):
            ax[k].plot(self.times, self.positions[:, :, k])
            ax[k].set_ylabel(f"{label} [m]")
        ax[-1].set_xlabel("t [s]")
        return ax


class Backend(ABC):
    """N simulated drones flown by one controller.

    ``controller`` is a name (``mpc``, ``pid``) or a ready :class:`Controller` whose
    ``output`` must match the plant (``acceleration`` for kinematic, ``rpm`` for
    PyBullet). ``params``/``limits`` are validated on construction.
    """

    name: ClassVar[str] = "backend"
    #: The controller output the plant consumes.
    command: ClassVar[Output] = "acceleration"
    #: Whether the plant itself holds every velocity inside the controller's speed box
    #: (so an acceleration pushing past it is not realized: the safety filter must
    #: reason with the realized one, sim.avoidance).
    clips_speed: ClassVar[bool] = False
    #: The aerodynamic effects the plant models (None: none; set before __init__ runs
    #: by a plant that has them, so the MPC can predict with them).
    effects: Effects | None = None
    #: How an acceleration plant realises a command, when not at once (None: at once;
    #: set before __init__ runs, so the MPC can predict with it: the twin's lag, drag).
    response: PlantResponse | None = None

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
        if isinstance(n_drones, bool) or not isinstance(n_drones, int) or n_drones < 1:
            raise ParameterError(f"n_drones={n_drones!r} must be a positive integer")
        if not dt > 0.0:
            raise ParameterError(f"dt={dt!r} must be positive")
        self.n_drones = n_drones
        self.dt = float(dt)
        self.params = params or CrazyflieParams()
        self.limits = (limits or FlightLimits()).validate(self.params)
        if isinstance(controller, str):
            controller = make_controller(
                controller,
                output=self.command,
                params=self.params,
                limits=self.limits,
                mpc=mpc,
                pid=pid,
                attitude_gains=attitude_gains,
                dt=self.dt,
                plant_effects=self.effects,
                plant_response=self.response,
            )
        elif controller.output != self.command:
            raise ParameterError(
                f"the {self.name} backend needs a controller with output={self.command!r}, "
                f"got {controller.output!r}"
            )
        self.controller = controller
        self.disturbances = np.zeros((n_drones, 3))
        self._has_disturbance = False
        self._steps = 0
        self._state: SwarmState | None = None

    # --- public interface -----------------------------------------------------------------
    @property
    def t(self) -> float:
        """Simulation time in s: steps since reset times dt."""
        return self._steps * self.dt

    @property
    def steps(self) -> int:
        return self._steps

    def reset(self, positions: ArrayLike, yaws: ArrayLike | None = None) -> SwarmState:
        """Place the drones at rest at ``positions`` (N, 3) m with headings ``yaws`` (N,) rad.

        Resets time to 0, the controller, and clears all disturbances.
        """
        pos = np.array(positions, dtype=float)
        if pos.shape != (self.n_drones, 3):
            raise ParameterError(f"positions has shape {pos.shape}, expected ({self.n_drones}, 3)")
        yaw = np.zeros(self.n_drones) if yaws is None else np.array(yaws, dtype=float)
        if yaw.shape != (self.n_drones,):
            raise ParameterError(f"yaws has shape {yaw.shape}, expected ({self.n_drones},)")
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(yaw))):
            raise ParameterError("reset positions/yaws hold a non-finite value")
        self._steps = 0
        self.disturbances[:] = 0.0
        self._has_disturbance = False
        self.controller.reset(self.n_drones, yaw)
        self._state = self._reset(pos, yaw)
        return self._state

    def step(self, setpoints: Setpoints | ArrayLike) -> SwarmState:
        """Advance one control period dt under ``setpoints``; return the new state."""
        state = self._state
        if state is None:
            raise BackendError(f"{self.name} backend: call reset(positions) before step()")
        command = self.controller.compute(self._steps * self.dt, state, setpoints)
        self._steps += 1
        self._state = self._advance(command)
        return self._state

    def advance(self, setpoints: Setpoints | ArrayLike, steps: int) -> SwarmState:
        """Advance ``steps`` control periods under the same ``setpoints``: what as many
        :meth:`step` calls return (the hybrid loop's steps between two sensing
        instants, when nothing the discrete layer owns changes). A backend may run
        them compiled; the result is the same."""
        state = self.state()
        for _ in range(steps):
            state = self.step(setpoints)
        return state

    def state(self) -> SwarmState:
        """The current state (as returned by the last :meth:`step` or :meth:`reset`)."""
        if self._state is None:
            raise BackendError(f"{self.name} backend: call reset(positions) first")
        return self._state

    def set_disturbance(self, i: int, accel_xyz: ArrayLike) -> None:
        """Add a persistent world-frame acceleration (m/s^2) to drone ``i`` (0-based);
        ``(0, 0, 0)`` removes it. It acts on the plant, the controllers do not know it."""
        if (
            isinstance(i, bool)
            or not isinstance(i, int | np.integer)
            or not (0 <= i < self.n_drones)
        ):
            raise ParameterError(f"drone index {i!r} out of range 0..{self.n_drones - 1}")
        a = np.asarray(accel_xyz, dtype=float)
        if a.shape != (3,) or not np.all(np.isfinite(a)):
            raise ParameterError(f"disturbance {accel_xyz!r} must be 3 finite numbers (m/s^2)")
        self.disturbances[i] = a
        self._has_disturbance = bool(np.any(self.disturbances))

    def relocate(self, i: int, position: ArrayLike) -> SwarmState:
        """Put drone ``i`` at rest at ``position`` (m), as the paper's fault does at t = 0:
        the lost drone is relocated to a BZ zone. Other drones are untouched."""
        if (
            isinstance(i, bool)
            or not isinstance(i, int | np.integer)
            or not (0 <= i < self.n_drones)
        ):
            raise ParameterError(f"drone index {i!r} out of range 0..{self.n_drones - 1}")
        xyz = np.asarray(position, dtype=float)
        if xyz.shape != (3,) or not np.all(np.isfinite(xyz)):
            raise ParameterError(f"position {position!r} must be 3 finite numbers (m)")
        if self._state is None:
            raise BackendError(f"{self.name} backend: call reset(positions) first")
        self._state = self._relocate(int(i), xyz)
        return self._state

    def _relocate(self, i: int, position: NDArray[np.float64]) -> SwarmState:
        state = self._state
        assert state is not None
        pos = state.positions.copy()
        vel = state.velocities.copy()
        pos[i] = position
        vel[i] = 0.0
        return SwarmState(
            state.t, pos, vel, state.attitudes, state.rotations, state.angular_velocities
        )

    def clear_disturbances(self) -> None:
        self.disturbances[:] = 0.0
        self._has_disturbance = False

    def rollout(
        self,
        setpoints: SetpointSource,
        n_steps: int,
        *,
        record_every: int = 1,
    ) -> Trajectory:
        """Step ``n_steps`` times (setpoints fixed or ``f(t, state)``) and record the states.

        The first sample is the state before the first step.
        """
        if n_steps < 0 or record_every < 1:
            raise ParameterError(f"n_steps={n_steps!r}/record_every={record_every!r} invalid")
        state = self.state()
        times, pos, vel, att = [state.t], [state.positions], [state.velocities], [state.attitudes]
        for k in range(n_steps):
            if callable(setpoints):
                state = self.step(setpoints(self.t, state))
            else:
                state = self.step(setpoints)
            if (k + 1) % record_every == 0:
                times.append(state.t)
                pos.append(state.positions)
                vel.append(state.velocities)
                att.append(state.attitudes)
        return Trajectory(np.array(times), np.array(pos), np.array(vel), np.array(att))

    def close(self) -> None:  # noqa: B027 - optional hook, nothing to release by default
        """Release the plant's resources (idempotent)."""

    def stats(self) -> dict[str, Any]:
        """Steps, simulated time and the controller's counters (MPC solve times)."""
        return {
            "backend": self.name,
            "n_drones": self.n_drones,
            "steps": self._steps,
            "sim_time": self.t,
            "controller": self.controller.stats(),
        }

    def __enter__(self) -> Backend:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- plant hooks ------------------------------------------------------------------------
    @abstractmethod
    def _reset(self, positions: NDArray[np.float64], yaws: NDArray[np.float64]) -> SwarmState:
        """Place the plant at rest; return the state at t = 0."""

    @abstractmethod
    def _advance(self, command: NDArray[np.float64]) -> SwarmState:
        """Apply ``command`` for one period dt (time already advanced); return the state."""
