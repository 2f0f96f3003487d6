"""Inner loop shared by every position controller: acceleration -> rotor speeds.

1. :func:`desired_attitude` -- the thrust vector m (a + g e_z), with its tilt clipped to
   ``max_tilt``, fixes the desired body z axis; the held yaw fixes the rest of R_d.
2. :class:`AttitudeController` -- a PD law on SO(3) run at the control rate (240 Hz):
   tau = J (-k_R e_R - k_w e_w) + w x J w with e_R = vee(R_d^T R - R^T R_d) / 2 and
   e_w = w (rest as the target rate), after T. Lee, M. Leok, N. H. McClamroch,
   "Geometric tracking control of a quadrotor UAV on SE(3)", CDC 2010. Gains are
   given as natural frequency and damping per axis (k_R = omega^2, k_w = 2 zeta omega).
3. :class:`Mixer` -- inverts the rotor map (collective thrust, body torque) = M f, shifts
   the collective to keep the torques when a rotor would leave [0, f_max], and
   returns rpm = sqrt(f / kf), clipped to [0, max_rpm].

All functions work on N drones at once (leading axis).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

from ...foundation.extras import missing_extra
from ..crazyflie import CrazyflieParams, FlightLimits, ParameterError, check_positive
from ..native_rigid import SlotPool

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover - exercised by monkeypatched imports
    raise missing_extra("numpy", "sim") from _exc

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from .state import SwarmState

__all__ = ["AttitudeGains", "LeadFilter", "Mixer", "AttitudeController", "desired_attitude"]


@dataclass(frozen=True)
class AttitudeGains:
    """Closed-loop natural frequencies (rad/s) and damping ratios of the attitude loop.

    Roll/pitch at 20 rad/s keep the loop ~6x faster than the position loops (~3 rad/s)
    and ~12x below the 240 Hz sampling rate.

    ``lead_s`` (s, 0 = off): the horizontal acceleration commands first pass a lead
    filter (tau s + 1) / (lead_s s + 1), tau the attitude loop's identified lag
    (:func:`.inner_model.identify_inner_loop`, about 0.09 s), so that the rigid body
    realises them with a lag of about ``lead_s`` instead of tau -- the inverse of the
    identified first-order model, a classical lead compensator. It brings the PyBullet
    drone closer to the kinematic twin (issue 15).
    """

    omega_rp: float = 20.0
    zeta_rp: float = 0.9
    omega_yaw: float = 6.0
    zeta_yaw: float = 1.0
    lead_s: float = 0.03

    def __post_init__(self) -> None:
        for name in ("omega_rp", "zeta_rp", "omega_yaw", "zeta_yaw"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        lead = float(self.lead_s)
        if not (math.isfinite(lead) and lead >= 0.0):
            raise ParameterError(f"lead_s={self.lead_s!r} s must be >= 0")
        object.__setattr__(self, "lead_s", lead)

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


class LeadFilter:
    """Discrete lead (tau s + 1) / (target s + 1) on the horizontal axes of (N, 3) commands.

    Output c = a + (tau / target) (u - a), with a advanced by the exact step of
    da/dt = (u - a) / target: driving a first-order lag tau with c makes it follow u
    with the lag ``target``. The vertical axis passes unchanged (the collective
    thrust acts at once). With the compiled kernels (:mod:`swarmdes.sim.native_rigid`)
    one C call does it, with the same operations (bitwise the same result).
    """

    def __init__(self, tau: float, target: float, dt: float) -> None:
        self.gain = tau / target
        self.weight = float(-np.expm1(-dt / target))
        self.state = np.zeros((0, 3))
        from ..native_rigid import library

        lib = library()
        self._native = None if lib is None else lib.sw_lead
        # (state, its address, input buffer, its address, output pool) of the C path.
        self._bound: tuple[NDArray[np.float64], int, NDArray[np.float64], int, SlotPool] | None
        self._bound = None

    def reset(self, n_drones: int) -> None:
        self.state = np.zeros((n_drones, 3))

    def _bind(
        self, a: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], int, NDArray[np.float64], int, SlotPool] | None:
        if not (a.dtype == np.float64 and a.ndim == 2 and a.shape[1] == 3 and a.flags.c_contiguous):
            return None
        buf = np.zeros(a.shape)
        self._bound = (a, int(a.ctypes.data), buf, int(buf.ctypes.data), SlotPool(a.shape))
        return self._bound

    def __call__(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        a = self.state
        if a.shape != u.shape:
            a = self.state = np.zeros_like(u)
        fn = self._native
        if fn is not None:
            bound = self._bound
            if bound is None or bound[0] is not a:
                bound = self._bind(a)
            if bound is not None:
                bound[2][...] = u
                out, addr = bound[4].take()
                fn(a.shape[0], self.gain, self.weight, bound[1], bound[3], addr)
                return out
        d = u - a
        c = a + self.gain * d
        c[:, 2] = u[:, 2]
        a += d * self.weight
        return c


# Index pairs for cross products and for vee(E - E^T) without np.cross/np.stack, whose
# Python-level overhead dominates at swarm sizes of 1-10 (this runs 240 times a second).
_I1 = np.array([1, 2, 0])
_I2 = np.array([2, 0, 1])


def _cross(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Row-wise cross product of (N, 3) arrays."""
    out: NDArray[np.float64] = a[:, _I1] * b[:, _I2]
    out -= a[:, _I2] * b[:, _I1]
    return out


class Mixer:
    """Rotor thrusts from (collective thrust, body torque) for the rotor layout of ``params``."""

    def __init__(self, params: CrazyflieParams) -> None:
        pos = np.asarray(params.rotor_positions)
        spin = np.asarray(params.spin_directions, dtype=float)
        # Rows: collective thrust, roll, pitch and yaw moment of unit rotor thrusts.
        self.matrix = np.vstack([np.ones(4), pos[:, 1], -pos[:, 0], spin * params.yaw_coefficient])
        self.inverse_t = np.linalg.inv(self.matrix).T.copy()  # (4, 4), for w @ inverse_t
        self.kf = params.kf
        self.max_rotor_thrust = params.kf * params.max_rpm**2
        self.max_rpm = params.max_rpm

    def rotor_thrusts(
        self, thrust: NDArray[np.float64], torque: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """Rotor thrusts (N, 4) in N for collective ``thrust`` (N,) and body ``torque`` (N, 3).

        When a rotor would need negative thrust (or more than its maximum) the four are
        shifted together: the torques -- the attitude -- win over the collective thrust.
        """
        w = np.empty((thrust.shape[0], 4))
        w[:, 0] = thrust
        w[:, 1:] = torque
        f: NDArray[np.float64] = w @ self.inverse_t
        fmax = self.max_rotor_thrust
        if f.min() < 0.0 or f.max() > fmax:
            lo = f.min(axis=1)
            hi = f.max(axis=1)
            shift = np.maximum(-lo, 0.0) - np.maximum(hi - fmax, 0.0)
            f += shift[:, None]
            np.clip(f, 0.0, fmax, out=f)
        return f

    def rpm(self, thrust: NDArray[np.float64], torque: NDArray[np.float64]) -> NDArray[np.float64]:
        """Rotor speeds (N, 4) in rpm, in [0, max_rpm]."""
        f = self.rotor_thrusts(thrust, torque)
        f *= 1.0 / self.kf
        out = np.sqrt(f, out=f)
        return np.minimum(out, self.max_rpm, out=out)


def desired_attitude(
    acceleration: NDArray[np.float64],
    yaw: NDArray[np.float64],
    params: CrazyflieParams,
    max_tilt: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Thrust vectors (N, 3) in N and desired rotations R_d (N, 3, 3) for accelerations (N, 3).

    The thrust vector is m (a + g e_z); its vertical part is kept above 10 % of the weight
    (a falling drone would lose attitude authority) and its horizontal part scaled so the
    tilt stays below ``max_tilt``. R_d has that direction as body z and heading ``yaw``.
    """
    heading = np.zeros((yaw.shape[0], 3))
    heading[:, 0] = np.cos(yaw)
    heading[:, 1] = np.sin(yaw)
    f, r_d_t = _desired_attitude_t(
        acceleration, heading, params.mass, params.gravity, math.tan(max_tilt)
    )
    return f, np.swapaxes(r_d_t, 1, 2)


def _desired_attitude_t(
    acceleration: NDArray[np.float64],
    heading: NDArray[np.float64],
    mass: float,
    gravity: float,
    tan_tilt: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """As :func:`desired_attitude`, with the heading as unit vectors (N, 3) and R_d^T
    returned (its rows are the desired body axes)."""
    f = acceleration * mass
    fz = f[:, 2]
    fz += mass * gravity
    np.maximum(fz, 0.1 * mass * gravity, out=fz)
    horiz = np.hypot(f[:, 0], f[:, 1])
    cap = fz * tan_tilt
    if (horiz > cap).any():
        scale = np.minimum(1.0, cap / np.maximum(horiz, 1e-12))
        f[:, :2] *= scale[:, None]
    n = f.shape[0]
    r_d_t = np.empty((n, 3, 3))
    b3 = f / np.sqrt(np.einsum("ij,ij->i", f, f))[:, None]
    b2 = _cross(b3, heading)
    b2 /= np.sqrt(np.einsum("ij,ij->i", b2, b2))[:, None]
    r_d_t[:, 0, :] = _cross(b2, b3)
    r_d_t[:, 1, :] = b2
    r_d_t[:, 2, :] = b3
    return f, r_d_t


class AttitudeController:
    """Acceleration commands -> rotor speeds, for N drones, at the control rate."""

    def __init__(
        self,
        params: CrazyflieParams,
        limits: FlightLimits,
        gains: AttitudeGains | None = None,
    ) -> None:
        self.params = params
        self.limits = limits
        self.gains = gains or AttitudeGains()
        gn = self.gains
        self.inertia = np.array([params.ixx, params.iyy, params.izz])
        self.k_r = self.inertia * np.array([gn.omega_rp**2, gn.omega_rp**2, gn.omega_yaw**2])
        self.k_w = self.inertia * np.array(
            [
                2 * gn.zeta_rp * gn.omega_rp,
                2 * gn.zeta_rp * gn.omega_rp,
                2 * gn.zeta_yaw * gn.omega_yaw,
            ]
        )
        self.mixer = Mixer(params)
        self.max_thrust = params.max_thrust
        self._tan_tilt = math.tan(limits.max_tilt)
        self._yaw_cache: (
            tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], int] | None
        ) = None
        from ..native_rigid import library
        from .fused import fused_kernel

        #: The compiled inner loop (a wrapper taking arrays), or None: the NumPy path.
        self.kernel = fused_kernel()
        lib = library()
        self._native = None if lib is None else lib.sw_attitude
        #: The kernel's constants: native_rigid.ATTITUDE_CONSTS, then inverse_t.
        self.consts = np.concatenate(
            [
                [
                    params.mass,
                    params.gravity,
                    self._tan_tilt,
                    self.max_thrust,
                    self.mixer.max_rotor_thrust,
                    params.kf,
                    params.max_rpm,
                ],
                self.k_r,
                self.k_w,
                self.inertia,
                self.mixer.inverse_t.ravel(),
            ]
        )
        self._consts_addr = int(self.consts.ctypes.data)
        #: ``(state, rotations address, body rates address)`` set by a plant whose
        #: states live in :class:`~swarmdes.sim.native_rigid.SlotPool` arrays: for that
        #: state the compiled path reads them in place instead of copying them.
        self.plant_hint: tuple[SwarmState, int, int] | None = None
        #: The last compiled output and its address (a plant may read it in place).
        self.last_out: tuple[NDArray[np.float64], int] | None = None
        self._n = -1
        self._bufs: tuple[NDArray[np.float64], ...] = ()
        self._addrs: tuple[int, ...] = ()
        self._pool: SlotPool | None = None

    def _heading(self, yaws: NDArray[np.float64]) -> NDArray[np.float64]:
        return self.heading_vectors(yaws)[0]

    @property
    def compiled(self) -> bool:
        """Whether :meth:`rpm` runs the compiled law (else NumPy, equal to rounding)."""
        return self._native is not None

    def heading_vectors(self, yaws: NDArray[np.float64]) -> tuple[NDArray[np.float64], int]:
        """The unit heading vectors (N, 3) of ``yaws`` and their data address (a
        compiled loop reads them in place)."""
        # Yaw is usually held constant: reuse the unit heading vectors while it is.
        cache = self._yaw_cache
        if cache is not None and (cache[0] is yaws or np.array_equal(cache[1], yaws)):
            return cache[2], cache[3]
        heading = np.zeros((yaws.shape[0], 3))
        heading[:, 0] = np.cos(yaws)
        heading[:, 1] = np.sin(yaws)
        self._yaw_cache = (yaws, yaws.copy(), heading, int(heading.ctypes.data))
        return heading, self._yaw_cache[3]

    def _bind(self, n: int) -> None:
        """Input buffers and the output pool of the compiled path for ``n`` drones."""
        bufs = (np.zeros((n, 3)), np.zeros((n, 3, 3)), np.zeros((n, 3)))
        self._bufs = bufs
        self._addrs = tuple(int(b.ctypes.data) for b in bufs)
        self._pool = SlotPool((n, 4))
        self._n = n

    def wrench(
        self,
        rotations: NDArray[np.float64],
        angular_velocities: NDArray[np.float64],
        acceleration: NDArray[np.float64],
        yaws: NDArray[np.float64],
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Collective thrust (N,) in N and body torques (N, 3) in N m."""
        f, r_d_t = _desired_attitude_t(
            acceleration,
            self._heading(yaws),
            self.params.mass,
            self.params.gravity,
            self._tan_tilt,
        )
        # Collective thrust: the thrust vector projected on the current body z axis.
        thrust = np.einsum("ij,ij->i", f, rotations[:, :, 2])
        np.clip(thrust, 0.0, self.max_thrust, out=thrust)
        e = r_d_t @ rotations  # R_d^T R
        e_r = e[:, _I2, _I1]  # (E21, E02, E10)
        e_r -= e[:, _I1, _I2]  # minus (E12, E20, E01)
        e_r *= -0.5 * self.k_r  # -k_R e_R
        w = angular_velocities
        e_r -= self.k_w * w
        e_r += _cross(w, w * self.inertia)
        return thrust, e_r

    def rpm(
        self,
        states: SwarmState,
        acceleration: NDArray[np.float64],
        yaws: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """Rotor speeds (N, 4) in rpm realising ``acceleration`` (N, 3) at heading ``yaws``."""
        fn = self._native
        if fn is None:
            return self.rpm_numpy(states, acceleration, yaws)
        n = acceleration.shape[0]
        if n != self._n:
            self._bind(n)
        pool = self._pool
        assert pool is not None
        acc_buf, rot_buf, om_buf = self._bufs
        acc_addr, rot_addr, om_addr = self._addrs
        _heading, head_addr = self.heading_vectors(yaws)
        hint = self.plant_hint
        if hint is not None and hint[0] is states:
            rot_addr, om_addr = hint[1], hint[2]
        else:
            rot_buf[...] = states.rotations
            om_buf[...] = states.angular_velocities
        acc_buf[...] = acceleration
        out, out_addr = pool.take()
        fn(n, self._consts_addr, head_addr, rot_addr, om_addr, acc_addr, out_addr)
        self.last_out = (out, out_addr)
        return out

    def rpm_numpy(
        self,
        states: SwarmState,
        acceleration: NDArray[np.float64],
        yaws: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """:meth:`rpm` by NumPy calls (the path without the compiled kernels)."""
        thrust, torque = self.wrench(
            states.rotations, states.angular_velocities, acceleration, yaws
        )
        return self.mixer.rpm(thrust, torque)

    def to_dict(self) -> dict[str, Any]:
        return {"gains": self.gains.to_dict()}
