"""The avoidance filter's feasibility test compiled into one loop (the ``fast`` extra).

:meth:`Avoidance.nominal_is_safe <swarmdes.sim.avoidance.Avoidance.nominal_is_safe>`
runs at every 240 Hz control step and, in NumPy, costs some twenty calls on arrays of
N(N-1)/2 pairs: most of a kinematic run's time. With Numba installed,
:func:`safe_kernel` returns the same test (the step's speed-limited command box, the
realized accelerations, every pair's CBF condition and every half-space's) compiled as
one loop that stops at the first violated constraint; without it, None, and the NumPy
path runs. Both give the same answer (tests/sim/test_separation.py checks them on
random swarms). ``SWARMDES_NUMBA=0`` turns the compiled path off.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

from .controllers.fused import compiled_or_none

__all__ = ["safe_kernel"]


def _safe_source(  # pragma: no cover - compiled by Numba, checked against NumPy
    p: Any,
    v: Any,
    u: Any,
    a_lo: Any,
    a_hi: Any,
    v_max: Any,
    period: float,
    clips: bool,
    w: Any,
    alpha: float,
    h0: float,
    hs_drone: Any,
    hs_normal: Any,
    hs_offset: Any,
    tol: float,
) -> bool:
    n = p.shape[0]
    ur = u.copy()
    if clips:
        for i in range(n):
            for k in range(3):
                lo = min(max((-v_max[i, k] - v[i, k]) / period, a_lo[i, k]), a_hi[i, k])
                hi = max(min((v_max[i, k] - v[i, k]) / period, a_hi[i, k]), a_lo[i, k])
                ur[i, k] = min(max(u[i, k], lo), hi)
    a2 = alpha * alpha
    for i in range(n):
        for j in range(i + 1, n):
            h = -h0
            hdot = 0.0
            vwv = 0.0
            gdu = 0.0
            for k in range(3):
                d = p[i, k] - p[j, k]
                dv = v[i, k] - v[j, k]
                g = 2.0 * d * w[k]
                h += d * d * w[k]
                hdot += g * dv
                vwv += dv * dv * w[k]
                gdu += g * (ur[i, k] - ur[j, k])
            if gdu < -2.0 * vwv - 2.0 * alpha * hdot - a2 * h - tol:
                return False
    for m in range(hs_offset.shape[0]):
        d_m = hs_drone[m]
        np_ = 0.0
        nv = 0.0
        nu = 0.0
        for k in range(3):
            np_ += hs_normal[m, k] * p[d_m, k]
            nv += hs_normal[m, k] * v[d_m, k]
            nu += hs_normal[m, k] * ur[d_m, k]
        if -nu < 2.0 * alpha * nv - a2 * (hs_offset[m] - np_) - tol:
            return False
    return True


@functools.lru_cache(maxsize=1)
def safe_kernel() -> Callable[..., bool] | None:
    """The compiled test ``(p, v, u, a_lo, a_hi, v_max, period, clips, w, alpha, h0,
    hs_drone, hs_normal, hs_offset, tol) -> bool`` (every array (N, 3) or per
    half-space), or None without Numba."""
    return compiled_or_none(_safe_source)
