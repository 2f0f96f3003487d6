"""How fast the rigid body realises a commanded acceleration: the inner loop's response.

On the PyBullet plant a position controller's acceleration command passes through the
attitude loop of :mod:`.attitude`: the drone must tilt before the horizontal
acceleration arrives, so it lags the command (the collective thrust, and with it the
vertical acceleration, acts at once). :func:`identify_inner_loop` measures this on the
simulated drone -- the rigid-body model :func:`swarmdes.sim.dynamics.quadrotor_rhs`
that PyBullet integrates, flown by the same :class:`AttitudeController` at the control
rate -- with a 1 m/s^2 step per axis from hover, and fits the first-order lag
``a_k = 1 - exp(-k dt / tau)`` by least squares. The MPC predicts with that lag
(:func:`swarmdes.sim.controllers.qp.build_condensed_qp`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass
from typing import Any

from ...foundation.extras import missing_extra
from ..crazyflie import CrazyflieParams, Effects, FlightLimits
from ..dynamics import quadrotor_rhs, quat_to_rotation
from ..native_rigid import library
from .attitude import AttitudeController, AttitudeGains, LeadFilter

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover - exercised by monkeypatched imports
    raise missing_extra("numpy", "sim") from _exc

__all__ = [
    "InnerLoopModel",
    "PlantResponse",
    "hover_drag",
    "identify_inner_loop",
    "rigid_body_response",
    "step_response",
]


@dataclass(frozen=True)
class InnerLoopModel:
    """First-order lags (s) from commanded to realised acceleration, horizontal and vertical,
    and the RMS fit residual (m/s^2) of the horizontal step; ``attitude_tau`` is the
    attitude loop's own lag (without the lead filter of ``AttitudeGains.lead_s``)."""

    tau_xy: float
    tau_z: float
    residual_xy: float
    attitude_tau: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def step_response(
    axis: int,
    params: CrazyflieParams,
    limits: FlightLimits,
    gains: AttitudeGains,
    dt: float,
    seconds: float = 0.4,
    substeps: int = 1,
    lead: LeadFilter | None = None,
    native: bool = True,
) -> Any:
    """Realised acceleration (K + 1,) along ``axis`` after a 1 m/s^2 step command at t = 0.

    One drone at rest and level; the attitude loop runs every ``dt`` (rotor speeds held),
    the rigid body is integrated with RK4 in ``substeps`` sub-steps; ``lead`` filters
    the command first, as :class:`~swarmdes.sim.controllers.base.Controller` does.
    With ``native`` (and the compiled kernels, :mod:`swarmdes.sim.native_rigid`) one C
    call does it, with the operations of the NumPy loop below (the same to rounding):
    identifying the inner loop then costs a millisecond instead of 0.3 s of NumPy calls
    at the start of every PyBullet run.
    """
    ctl = AttitudeController(params, limits, gains)
    steps = int(round(seconds / dt))
    lib = library() if native else None
    if lib is not None:
        out = np.zeros(steps + 1)
        pos = np.asarray(params.rotor_positions)
        rigid = np.array(
            [
                params.mass,
                params.gravity,
                params.kf,
                params.km,
                params.ixx,
                params.iyy,
                params.izz,
                params.max_rpm,
                *pos[:, 0],
                *pos[:, 1],
                *params.spin_directions,
            ],
            dtype=float,
        )
        lib.sw_step_response(
            axis,
            steps,
            dt,
            substeps,
            ctl.consts.ctypes.data,
            rigid.ctypes.data,
            int(lead is not None),
            0.0 if lead is None else lead.gain,
            0.0 if lead is None else lead.weight,
            out.ctypes.data,
        )
        return out
    x = np.zeros(13)
    x[2], x[9] = 1.0, 1.0
    cmd = np.zeros((1, 3))
    cmd[0, axis] = 1.0
    yaw = np.zeros(1)
    out = np.zeros(steps + 1)
    h = dt / substeps
    for k in range(steps + 1):
        q = x[6:10] / np.linalg.norm(x[6:10])
        rot = quat_to_rotation(q[None])
        c = cmd if lead is None else lead(cmd)
        rpm = ctl.mixer.rpm(*ctl.wrench(rot, x[None, 10:13], c, yaw))[0]
        out[k] = quadrotor_rhs(0.0, x, rpm, params)[3 + axis]
        for _ in range(substeps):
            k1 = quadrotor_rhs(0.0, x, rpm, params)
            k2 = quadrotor_rhs(0.0, x + 0.5 * h * k1, rpm, params)
            k3 = quadrotor_rhs(0.0, x + 0.5 * h * k2, rpm, params)
            k4 = quadrotor_rhs(0.0, x + h * k3, rpm, params)
            x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return out


def _fit_lag(response: Any, dt: float) -> tuple[float, float]:
    """(tau, RMS residual) of the best ``1 - exp(-k dt / tau)`` fit; tau = 0 if instant."""
    k = np.arange(response.shape[0], dtype=float)
    taus = np.geomspace(1e-3, 1.0, 600)
    model = 1.0 - np.exp(-np.outer(1.0 / taus, k * dt))
    err = ((model - response) ** 2).mean(axis=1)
    best = int(np.argmin(err))
    tau = float(taus[best])
    if tau <= 0.25 * dt:  # faster than the control rate can see: no lag
        tau = 0.0
    return tau, math.sqrt(float(err[best]))


@functools.lru_cache(maxsize=16)
def identify_inner_loop(
    params: CrazyflieParams | None = None,
    limits: FlightLimits | None = None,
    gains: AttitudeGains | None = None,
    dt: float = 1.0 / 240.0,
) -> InnerLoopModel:
    """Identify the inner loop's lags on the simulated drone (cached per parameter set):
    first the attitude loop's own lag, then -- with ``gains.lead_s`` > 0 -- the lag of
    the loop behind the lead filter built from it (what the position controllers see)."""
    params = params or CrazyflieParams()
    limits = limits or FlightLimits()
    gains = gains or AttitudeGains()
    tau_att, res = _fit_lag(step_response(0, params, limits, gains, dt), dt)
    tau_xy = tau_att
    if gains.lead_s > 0.0 and tau_att > 0.0:
        lead = LeadFilter(tau_att, gains.lead_s, dt)
        tau_xy, res = _fit_lag(step_response(0, params, limits, gains, dt, lead=lead), dt)
    tau_z, _ = _fit_lag(step_response(2, params, limits, gains, dt, seconds=0.1), dt)
    return InnerLoopModel(tau_xy, tau_z, res, tau_att)


def hover_drag(params: CrazyflieParams, effects: Effects | None) -> tuple[float, float]:
    """The plant's rotor drag linearised at hover, (horizontal, vertical) in 1/s: the drag
    force C sum_i omega_i v of :func:`swarmdes.sim.dynamics.drag_forces` at the hover
    rotor rates, divided by the mass (0 if the plant models no drag)."""
    if effects is None or not effects.drag:
        return 0.0, 0.0
    omega = 4.0 * params.hover_rpm * 2.0 * math.pi / 60.0
    return params.drag_coeff_xy * omega / params.mass, params.drag_coeff_z * omega / params.mass


@dataclass(frozen=True)
class PlantResponse:
    """How a plant realises a commanded acceleration, as the MPC predicts it: a
    first-order lag ``lag_s`` (s) on the horizontal axes and linear drags ``drag_xy``,
    ``drag_z`` (1/s). The kinematic twin of the rigid body flies exactly this
    (:class:`swarmdes.sim.backends.kinematic.TwinBackend`)."""

    lag_s: float = 0.0
    drag_xy: float = 0.0
    drag_z: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def rigid_body_response(
    params: CrazyflieParams | None = None,
    limits: FlightLimits | None = None,
    gains: AttitudeGains | None = None,
    dt: float = 1.0 / 240.0,
    effects: Effects | None = None,
) -> PlantResponse:
    """The rigid body's response (PyBullet's plant with ``effects``, default: its
    default effects): the lag identified by :func:`identify_inner_loop` behind the
    attitude loop and lead filter, and :func:`hover_drag`."""
    params = params or CrazyflieParams()
    inner = identify_inner_loop(params, limits, gains, dt)
    drag_xy, drag_z = hover_drag(params, Effects() if effects is None else effects)
    return PlantResponse(inner.tau_xy, drag_xy, drag_z)
