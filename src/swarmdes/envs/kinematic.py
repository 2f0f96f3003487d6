"""The ``kinematic`` backend of the environments: the lost drone flies between decisions.

A :class:`KinematicWorld` is a :class:`~swarmdes.envs.world.RecoveryWorld` whose plant
is the simulation's: the lost drone is one point mass of
:class:`~swarmdes.sim.backends.kinematic.KinematicBackend` flown by the position PID
(:mod:`swarmdes.sim.controllers.pid`) at the hybrid loop's transit altitude and cruise
speed (the :class:`~swarmdes.sim.scenario.ScenarioSpec` defaults). Each step the agent's
decision γ is applied to the same discrete game; then the drone flies, from where it
is, the low-level behaviour of the hybrid loop's lost drone
(:class:`swarmdes.sim.lost.LostDroneAgent`): to the zone centre, then searching toward
the border its scan asks for, waiting there, crossing toward the neighbour's centre or
returning to the centre, into the OR toward the re-entry depth. The event is *sensed*
from positions by the hybrid loop's own rules (:class:`swarmdes.sim.sensing.PrimarySensing`,
shared with the lost drone of the simulation) and thresholds: a crossing past
``hysteresis_m`` in every phase, ``b<OR>`` at ``reentry_depth_m`` inside the OR, the
search ``s_d`` on arrival at the centre (``arrive_tol_m``), the border ``b_d`` within
``border_detect_m``; the return ``r`` is emitted at once.

The sensed event must be one of γ that the discrete plant allows in its true state,
else the flight and the game disagree and :class:`ModelError` says so (a bug, never a
silently wrong episode). Outside the re-entry state ``B<OR>`` at most one event of γ
is feasible, so the flight senses exactly the event the event backend fires; in
``B<OR>`` the event backend draws between ``b<OR>`` and the enabled search, while the
flying drone, on its way into the OR, always senses ``b<OR>`` first, as the hybrid loop
does (docs/envs.md). The plant makes no random choice here: the episode's generator
only draws the scenario.

Integration: the backend's step is ``flight_dt`` (default :data:`FLIGHT_DT`, 1/24 s;
the hybrid loop integrates at 1/240 s and senses at 48 Hz); the geometry senses after
every step. Every Table I start, under the RBTS and under masked-random decisions,
gives the same events and verdicts at 1/240 s, 1/48 s, 1/24 s, 0.05 s and 0.1 s, its
simulated time within about 1 s of 1/240 s's at 1/24 s (docs/envs.md; tests/envs
check the longest start).
"""

from __future__ import annotations

import random
from collections.abc import Sequence
from functools import lru_cache
from numbers import Real
from typing import Any

from ..des.errors import ModelError
from ..foundation.extras import require
from ..mission.grid import MapSpec
from ..sim.backends import make_backend
from ..sim.crazyflie import FlightLimits
from ..sim.geometry import Geometry
from ..sim.scenario import ScenarioSpec
from ..sim.sensing import PrimarySensing
from .world import RecoveryWorld

np: Any = require("numpy", "envs")

__all__ = [
    "FLIGHT_DT",
    "MAX_FLIGHT_S",
    "KinematicWorld",
    "continuous_bounds",
    "flight_settings",
    "rest_state",
]

#: The default integration and sensing step (s): every other sensing instant of the
#: hybrid loop; the PID's velocity gain times it is 1/3 (docs/envs.md, integration).
FLIGHT_DT = 1.0 / 24.0

#: The longest flight of one step (simulated s); a flight that senses nothing by then
#: is a bug in the coupling, reported as such.
MAX_FLIGHT_S = 120.0


@lru_cache(maxsize=1)
def flight_settings() -> ScenarioSpec:
    """The geometry, thresholds and speeds the drone flies with: the simulation's defaults."""
    return ScenarioSpec()


Vec3 = tuple[float, float, float]


def continuous_bounds(spec: MapSpec) -> tuple[Vec3, Vec3, Vec3]:
    """Bounds of the continuous observation: position low, position high, speed per axis.

    The drone flies inside the grid and less than one zone beyond it (a crossing into
    the NFZ is sensed ``hysteresis_m`` past the edge, and the episode ends), between
    the ground and twice the transit altitude, within the plant's speed box (the
    cruise speed horizontally, ``FlightLimits.max_speed_z`` vertically), plus 1 %.
    """
    fs = flight_settings()
    s = fs.zone_size_m
    top = 2.0 * (fs.altitude_m + fs.transit_climb_m)
    vz = FlightLimits().max_speed_z
    return (
        (-s, -s, 0.0),
        ((spec.cols + 1) * s, (spec.rows + 1) * s, top),
        (fs.cruise_speed_mps * 1.01, fs.cruise_speed_mps * 1.01, vz * 1.01),
    )


def rest_state(spec: MapSpec, zone: int) -> tuple[Vec3, Vec3]:
    """Position and velocity of a drone at rest over ``zone``'s centre at transit altitude."""
    fs = flight_settings()
    x, y = Geometry(spec, fs.zone_size_m, fs.altitude_m).centre(zone)
    return (x, y, fs.altitude_m + fs.transit_climb_m), (0.0, 0.0, 0.0)


def _flight_step(flight_dt: object) -> float:
    """``flight_dt`` (``None``: :data:`FLIGHT_DT`) as seconds in (0, 0.1]: any real
    number, NumPy's included; a bool, a string or nan is refused."""
    dt = FLIGHT_DT if flight_dt is None else flight_dt
    if isinstance(dt, bool) or not isinstance(dt, Real) or not 0.0 < float(dt) <= 0.1:
        raise ModelError(f"flight_dt must be in (0, 0.1] s, got {flight_dt!r}")
    return float(dt)


class KinematicWorld(RecoveryWorld):
    """One lost drone's episode with a flying plant (see the module docstring).

    The drone starts at rest over the centre of its start zone at the transit altitude
    (where the hybrid loop relocates a lost drone). ``flight_dt`` is the integration
    step in seconds (``None``: :data:`FLIGHT_DT`); the PID needs it below 0.1 s.
    """

    def __init__(
        self,
        spec: MapSpec,
        estimate: Sequence[int],
        start: int,
        rng: random.Random,
        flight_dt: float | None = None,
    ) -> None:
        super().__init__(spec, estimate, start, rng)
        if start in self.unsafe_zones:
            raise ModelError(f"start zone {start} is unsafe: the kinematic drone would drift out")
        dt = _flight_step(flight_dt)
        fs = flight_settings()
        self.settings = fs
        self.geo = Geometry(spec, fs.zone_size_m, fs.altitude_m)
        self.dt = dt
        self.backend = make_backend(
            "kinematic",
            1,
            "pid",
            limits=FlightLimits(max_speed_xy=fs.cruise_speed_mps),
            dt=self.dt,
        )
        self.altitude = fs.altitude_m + fs.transit_climb_m
        # The hybrid loop's sensing rules, from their one home (sim.sensing).
        self.sensing = PrimarySensing(self.geo, spec, fs, start, self._set_target)
        target = self.sensing.target
        self._setpoint = np.array([[target[0], target[1], self.altitude]])
        self._state = self.backend.reset(self._setpoint.copy())
        self._ticks = 0
        self._max_ticks = int(MAX_FLIGHT_S / self.dt)
        self._gamma = 0

    # -- the continuous state -------------------------------------------------------------

    @property
    def sim_time(self) -> float:
        """Simulated seconds since the episode began."""
        return self._ticks * self.dt

    def continuous_state(self) -> tuple[Vec3, Vec3]:
        p = self._state.positions[0]
        v = self._state.velocities[0]
        return (
            (float(p[0]), float(p[1]), float(p[2])),
            (float(v[0]), float(v[1]), float(v[2])),
        )

    # -- the plant's turn: fly until the geometry senses an event -------------------------

    def _plant_event(self, enabled: list[int]) -> int:
        game = self.game
        allowed = {game.events[e].name: e for e in enabled}
        # γ's names: what the drone's supervisor enables (lost.py's ``enabled``).
        gamma = {ev.name for i, ev in enumerate(game.events) if self._gamma >> i & 1}
        gm, ge, gd = (str(c) for c in game.states[self.state])
        for _ in range(self._max_ticks):
            pos = self._state.positions
            sensed = self.sensing.sense(
                float(pos[0, 0]), float(pos[0, 1]), (gm, ge, gd), lambda: gamma
            )
            if sensed is not None:
                if sensed not in allowed:
                    raise ModelError(
                        f"the flight sensed {sensed} in zone {self.zone}, which the plant "
                        f"does not allow in {game.states[self.state]} under this decision"
                    )
                return allowed[sensed]
            self._state = self.backend.step(self._setpoint)
            self._ticks += 1
        raise ModelError(
            f"the kinematic drone sensed nothing in {MAX_FLIGHT_S:g} s "
            f"(phase {self.sensing.phase}, zone {self.zone}, state {game.states[self.state]})"
        )

    def step(self, action: int) -> Any:
        self._gamma = self.action_mask_bits(action)
        return super().step(action)

    def _set_target(self, target: tuple[float, float]) -> None:
        self._setpoint[0, 0], self._setpoint[0, 1] = target

    @property
    def zone(self) -> int:
        return self.sensing.zone
