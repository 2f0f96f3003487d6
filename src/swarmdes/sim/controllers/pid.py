"""Position PID baseline: cascaded position-P / velocity-PI, as in the PX4 and Crazyflie
firmware position controllers.

    v_sp = clip(v_ff + Kp (p_sp - p), +-v_max)               (speed limit respected)
    a    = clip(Kv (v_sp - v) + Ki integral (p_sp - p) dt, accel box)

Expanded, this is a PID on the position error (P = Kv Kp, D = Kv on the measurement,
I = Ki) with a speed clamp, so both controllers honour the same
:class:`~swarmdes.sim.crazyflie.FlightLimits`. Anti-windup: the error is integrated
only near the target (integral separation) and the integral term is clamped.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

from ...foundation.extras import missing_extra
from .._ufuncs import clip
from ..crazyflie import CrazyflieParams, FlightLimits, ParameterError, check_positive
from .base import COMMAND_PID, Controller, Output
from .catalogue import CONTROL_RATE
from .state import Setpoints, SwarmState

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover - exercised by monkeypatched imports
    raise missing_extra("numpy", "sim") from _exc

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from .attitude import AttitudeGains

__all__ = ["PIDGains", "PIDController"]


@dataclass(frozen=True)
class PIDGains:
    """Gains of the cascade, horizontal (xy) and vertical (z).

    Units: kp in 1/s (position error -> speed), kv in 1/s (speed error -> acceleration),
    ki in 1/s^2 (integrated position error -> acceleration); ``integral_limit`` bounds
    the integral term in m/s^2; the error is integrated only within ``integral_zone``
    (m) of the target. The defaults (equivalent position PD: 20 1/s^2, 8 1/s,
    i.e. 4.5 rad/s at damping 0.9) were tuned on a 1 m step in both backends (under
    10 cm after 1.3 s, overshoot below 5 mm) and on a steady 0.5 m/s^2 push (error
    below 1 cm after 5 s).
    """

    kp_xy: float = 2.5
    kp_z: float = 2.5
    kv_xy: float = 8.0
    kv_z: float = 8.0
    ki_xy: float = 4.0
    ki_z: float = 4.0
    integral_limit: float = 2.0
    integral_zone: float = 0.1

    def __post_init__(self) -> None:
        for name in ("kp_xy", "kp_z", "kv_xy", "kv_z", "integral_limit", "integral_zone"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        for name in ("ki_xy", "ki_z"):
            v = float(getattr(self, name))
            if not v >= 0.0:
                raise ParameterError(f"{name}={v!r} must be non-negative")
            object.__setattr__(self, name, v)

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


class PIDController(Controller):
    """Cascaded PID position controller for N drones (see the module docstring)."""

    name = "pid"
    bounded_output = True

    def __init__(
        self,
        gains: PIDGains | None = None,
        *,
        output: Output = "acceleration",
        params: CrazyflieParams | None = None,
        limits: FlightLimits | None = None,
        attitude_gains: AttitudeGains | None = None,
        dt: float = 1.0 / CONTROL_RATE,
    ) -> None:
        super().__init__(
            output=output, params=params, limits=limits, attitude_gains=attitude_gains, dt=dt
        )
        self.gains = gains or PIDGains()
        g = self.gains
        self._kp = np.array([g.kp_xy, g.kp_xy, g.kp_z])
        self._kv = np.array([g.kv_xy, g.kv_xy, g.kv_z])
        self._ki_dt = np.array([g.ki_xy, g.ki_xy, g.ki_z]) * self.dt
        self._ilim = g.integral_limit
        self._integrating = g.ki_xy > 0.0 or g.ki_z > 0.0
        self._reset(0)

    def _reset(self, n_drones: int) -> None:
        self._integral = np.zeros((n_drones, 3))
        self._integral_taken: Any = None  # the integral a compiled loop last left
        self._kp_n = np.tile(self._kp, (n_drones, 1))
        self._kv_n = np.tile(self._kv, (n_drones, 1))
        self._ki_dt_n = np.tile(self._ki_dt, (n_drones, 1))
        self._ilim_hi_n = np.full((n_drones, 3), self._ilim)
        self._ilim_lo_n = -self._ilim_hi_n
        self._izone_hi_n = np.full((n_drones, 3), self.gains.integral_zone)
        self._izone_lo_n = -self._izone_hi_n

    def acceleration(
        self, t: float, states: SwarmState, setpoints: Setpoints
    ) -> NDArray[np.float64]:
        e = setpoints.positions - states.positions
        v_sp = e * self._kp_n
        if setpoints.velocities is not None:
            v_sp += setpoints.velocities
        v_cmd = clip(v_sp, self.speed_lower_n, self.speed_limit_n)
        integral = self._integral
        raw = (v_cmd - states.velocities) * self._kv_n + integral
        acc = clip(raw, self.accel_lower_n, self.accel_upper_n)
        if self._integrating:
            # Anti-windup by integral separation: the position error is integrated only
            # on axes within integral_zone of the target, so a transit (error ~1 m) does
            # not wind the integrator up, while near the target -- where a steady
            # disturbance is balanced -- the integral is the plain one. The integral term
            # itself is clamped to integral_limit.
            step = e * self._ki_dt_n
            step *= np.abs(e) < self._izone_hi_n
            self._integral = clip(integral + step, self._ilim_lo_n, self._ilim_hi_n)
        return acc

    def native_steps(self, loop: Any, setpoints: Setpoints, steps: int) -> int:
        # The compiled loop is this class's acceleration() (then, for rotor speeds, the
        # inner loop where the loop runs it); a subclass may compute something else,
        # and a fresh swarm size resets first.
        if type(self) is not PIDController or not self.native_output(loop):
            return 0
        if self.n_drones != loop.n:
            return 0
        if loop.configured_by is not self:
            s = loop.struct
            s.command, s.integrating = COMMAND_PID, int(self._integrating)
            s.ilim, s.izone = self._ilim, self.gains.integral_zone
            for name, values in (
                ("kp", self._kp),
                ("kv", self._kv),
                ("ki_dt", self._ki_dt),
                ("sp_lo", -self.speed_limit),
                ("sp_hi", self.speed_limit),
                ("a_lo", self.accel_lower),
                ("a_hi", self.accel_upper),
            ):
                loop.set_vector(name, values)
            loop.configured_by = self
            self._integral_taken = None  # the loop's buffers are not this one's yet
        loop.sp[...] = setpoints.positions
        feedforward = setpoints.velocities
        if feedforward is not None:
            loop.sp_vel[...] = feedforward
        if (feedforward is not None) != loop.feedforward:
            loop.use_velocity_feedforward(feedforward is not None)
        if self._integral is not self._integral_taken:  # a Python step replaced it
            loop.integral[...] = self._integral
        return steps

    def native_taken(self, loop: Any, taken: int) -> None:
        super().native_taken(loop, taken)
        # (the loop's buffer still holds this value: nothing to load next time)
        self._integral = self._integral_taken = loop.integral.copy()

    def stats(self) -> dict[str, Any]:
        out = super().stats()
        out["gains"] = self.gains.to_dict()
        return out
