"""The inner loop fused into one kernel: acceleration -> attitude PD -> mixer -> rpm.

:meth:`AttitudeController.rpm <swarmdes.sim.controllers.attitude.AttitudeController.rpm>`
builds the same law from some forty NumPy calls on (N, 3) arrays; at the loop's sizes
each call costs its dispatch, not its arithmetic. With the optional ``fast`` extra
(Numba) installed, :func:`fused_kernel` returns that law compiled as one loop over the
drones (cached on disk after the first compilation); without it, None, and the NumPy
path runs. :func:`plant_kernel` does the same for the PyBullet plant's rotor wrench
(motor lag, ground effect, drag). ``SWARMDES_NUMBA=0`` in the environment turns the
compiled paths off.
Both paths compute the same numbers (tests/sim/test_fused.py checks them to 1e-9).
"""

from __future__ import annotations

import functools
import math as m
import os
from collections.abc import Callable
from typing import Any

from ...foundation.extras import missing_extra

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover - exercised by monkeypatched imports
    raise missing_extra("numpy", "sim") from _exc

__all__ = ["fused_kernel", "plant_kernel", "numba_available", "compiled_or_none"]


def numba_available() -> bool:
    """True if Numba can be imported and ``SWARMDES_NUMBA`` is not ``0``."""
    if os.environ.get("SWARMDES_NUMBA", "1") == "0":
        return False
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def _kernel_source(  # pragma: no cover - compiled by Numba, checked against NumPy
    acc: Any,
    heading: Any,
    rot: Any,
    omega: Any,
    out: Any,
    consts: Any,
    k_r: Any,
    k_w: Any,
    inertia: Any,
    inv_t: Any,
) -> None:
    mass, gravity, tan_tilt, max_thrust, fmax, kf, max_rpm = (
        consts[0],
        consts[1],
        consts[2],
        consts[3],
        consts[4],
        consts[5],
        consts[6],
    )
    n = acc.shape[0]
    for i in range(n):
        fx = acc[i, 0] * mass
        fy = acc[i, 1] * mass
        fz = acc[i, 2] * mass + mass * gravity
        if fz < 0.1 * mass * gravity:
            fz = 0.1 * mass * gravity
        horiz = m.hypot(fx, fy)
        cap = fz * tan_tilt
        if horiz > cap:
            s = cap / max(horiz, 1e-12)
            if s < 1.0:
                fx *= s
                fy *= s
        norm = m.sqrt(fx * fx + fy * fy + fz * fz)
        b3x, b3y, b3z = fx / norm, fy / norm, fz / norm
        hx, hy, hz = heading[i, 0], heading[i, 1], heading[i, 2]
        b2x = b3y * hz - b3z * hy
        b2y = b3z * hx - b3x * hz
        b2z = b3x * hy - b3y * hx
        nb = m.sqrt(b2x * b2x + b2y * b2y + b2z * b2z)
        b2x, b2y, b2z = b2x / nb, b2y / nb, b2z / nb
        b1x = b2y * b3z - b2z * b3y
        b1y = b2z * b3x - b2x * b3z
        b1z = b2x * b3y - b2y * b3x
        thrust = fx * rot[i, 0, 2] + fy * rot[i, 1, 2] + fz * rot[i, 2, 2]
        thrust = min(max(thrust, 0.0), max_thrust)
        # E = R_d^T R, rows of R_d^T are b1, b2, b3.
        e = np.empty((3, 3))
        for c in range(3):
            r0, r1, r2 = rot[i, 0, c], rot[i, 1, c], rot[i, 2, c]
            e[0, c] = b1x * r0 + b1y * r1 + b1z * r2
            e[1, c] = b2x * r0 + b2y * r1 + b2z * r2
            e[2, c] = b3x * r0 + b3y * r1 + b3z * r2
        wx, wy, wz = omega[i, 0], omega[i, 1], omega[i, 2]
        jx, jy, jz = wx * inertia[0], wy * inertia[1], wz * inertia[2]
        tx = (e[2, 1] - e[1, 2]) * (-0.5 * k_r[0]) - k_w[0] * wx + (wy * jz - wz * jy)
        ty = (e[0, 2] - e[2, 0]) * (-0.5 * k_r[1]) - k_w[1] * wy + (wz * jx - wx * jz)
        tz = (e[1, 0] - e[0, 1]) * (-0.5 * k_r[2]) - k_w[2] * wz + (wx * jy - wy * jx)
        lo, hi = 1e300, -1e300
        for j in range(4):
            f = thrust * inv_t[0, j] + tx * inv_t[1, j] + ty * inv_t[2, j] + tz * inv_t[3, j]
            out[i, j] = f
            lo = min(lo, f)
            hi = max(hi, f)
        shift = 0.0
        if lo < 0.0 or hi > fmax:
            shift = max(-lo, 0.0) - max(hi - fmax, 0.0)
        for j in range(4):
            f = min(max(out[i, j] + shift, 0.0), fmax)
            out[i, j] = min(m.sqrt(f / kf), max_rpm)


def compiled_or_none(source: Callable[..., Any]) -> Callable[..., Any] | None:
    """``source`` compiled by Numba (cached on disk), or None without Numba, with
    ``SWARMDES_NUMBA=0`` or when compilation fails (a broken install: use NumPy)."""
    if not numba_available():
        return None
    import numba

    try:
        compiled: Callable[..., Any] = numba.njit(cache=True)(source)
    except Exception:  # pragma: no cover - a broken Numba install: use NumPy
        return None
    return compiled


@functools.lru_cache(maxsize=1)
def fused_kernel() -> Callable[..., None] | None:
    """The compiled kernel ``(acc, heading, rot, omega, out, consts, k_r, k_w, inertia,
    inverse_t) -> None`` writing rpm into ``out``, or None without Numba."""
    return compiled_or_none(_kernel_source)


def _plant_source(  # pragma: no cover - compiled by Numba, checked against NumPy
    command: Any,
    rpm_state: Any,
    lag: float,
    positions: Any,
    velocities: Any,
    rot: Any,
    rotor_xy: Any,
    spin: Any,
    consts: Any,
    force: Any,
    torque: Any,
) -> None:
    kf, km, max_rpm, radius, g_coeff, h_clip, floor_z, far, cxy, cz = (
        consts[0],
        consts[1],
        consts[2],
        consts[3],
        consts[4],
        consts[5],
        consts[6],
        consts[7],
        consts[8],
        consts[9],
    )
    ground, drag = consts[10] > 0.0, consts[11] > 0.0
    n = command.shape[0]
    to_rad = 2.0 * m.pi / 60.0
    for i in range(n):
        total, tx, ty, tz, omega = 0.0, 0.0, 0.0, 0.0, 0.0
        for j in range(4):
            w = min(max(command[i, j], 0.0), max_rpm)
            if lag < 1.0:
                w = rpm_state[i, j] + (w - rpm_state[i, j]) * lag
                rpm_state[i, j] = w
            w2 = w * w
            f = kf * w2
            if ground and positions[i, 2] < far and rot[i, 2, 2] > 0.0:
                h = (
                    rot[i, 2, 0] * rotor_xy[j, 0]
                    + rot[i, 2, 1] * rotor_xy[j, 1]
                    + positions[i, 2]
                    - floor_z
                )
                h = max(h, h_clip)
                ratio = radius / (4.0 * h)
                f += f * (ratio * ratio * g_coeff)
            total += f
            tx += f * rotor_xy[j, 1]
            ty -= f * rotor_xy[j, 0]
            tz += km * w2 * spin[j]
            omega += w * to_rad
        bx, by, bz = 0.0, 0.0, total  # body-frame force
        if drag:
            vx, vy, vz = velocities[i, 0], velocities[i, 1], velocities[i, 2]
            # R^T v, then -C omega_sum (R^T v).
            ux = rot[i, 0, 0] * vx + rot[i, 1, 0] * vy + rot[i, 2, 0] * vz
            uy = rot[i, 0, 1] * vx + rot[i, 1, 1] * vy + rot[i, 2, 1] * vz
            uz = rot[i, 0, 2] * vx + rot[i, 1, 2] * vy + rot[i, 2, 2] * vz
            bx -= cxy * omega * ux
            by -= cxy * omega * uy
            bz -= cz * omega * uz
        for r in range(3):
            force[i, r] = rot[i, r, 0] * bx + rot[i, r, 1] * by + rot[i, r, 2] * bz
            torque[i, r] = rot[i, r, 0] * tx + rot[i, r, 1] * ty + rot[i, r, 2] * tz


@functools.lru_cache(maxsize=1)
def plant_kernel() -> Callable[..., None] | None:
    """The compiled rotor wrench of the PyBullet plant (motor lag, ground effect, drag;
    world-frame force and torque per drone), or None without Numba."""
    return compiled_or_none(_plant_source)
