"""The avoidance filter's feasibility test compiled into one C loop.

:meth:`Avoidance.nominal_is_safe <swarmdes.sim.avoidance.Avoidance.nominal_is_safe>`
runs at every 240 Hz control step and, in NumPy, costs some twenty calls on arrays of
N(N-1)/2 pairs: most of a kinematic run's time. With gcc on the PATH
(:mod:`swarmdes.foundation.native_build`), :class:`SafeCheck` evaluates the same test
(the step's speed-limited command box, the realized accelerations, every pair's CBF
condition and every half-space's) as one loop that stops at the first violated
constraint; without it, :func:`safe_check` returns None and the NumPy path runs. Both
give the same answer (tests/sim/test_separation.py checks them on random swarms).
``SWARMDES_NATIVE=0`` turns the compiled path off.

:data:`SAFE_CHECK_C` is also compiled into the point-mass loop
(:mod:`swarmdes.sim.backends.point_mass_native`), which runs the test inside its steps.
"""

from __future__ import annotations

import ctypes
from typing import TYPE_CHECKING, Any

from ..foundation.native_build import array_address as address
from ..foundation.native_build import load_optional

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = ["SAFE_CHECK_C", "SafeCheckStruct", "SafeCheck", "safe_check"]

#: The check as C: ``swarmdes_safe(const SafeCheck *c)`` is 1 when the commands ``u``
#: need no filtering. The inequalities are those of Avoidance.nominal_is_safe, on the
#: commands clipped to the step's box where the plant clips the speed (``clips``).
SAFE_CHECK_C = r"""
#include <stdint.h>
#include <stddef.h>

typedef struct {
    int32_t n, m, clips, pad;
    double period, alpha, h0, tol;
    double w[3];
    const double *p, *v, *u, *a_lo, *a_hi, *v_max;
    const int64_t *hs_drone;
    const double *hs_normal, *hs_offset;
    double *ur; /* scratch (n, 3): the realized commands */
} SafeCheck;

static double safe_min(double a, double b) { return a < b ? a : b; }
static double safe_max(double a, double b) { return a > b ? a : b; }

static int safe_check(const SafeCheck *c) {
    const int n = c->n;
    const double *p = c->p, *v = c->v, *u = c->u, *w = c->w;
    double *ur = c->ur;
    for (int q = 0; q < 3 * n; q++) {
        if (c->clips) {
            double lo = safe_max((-c->v_max[q] - v[q]) / c->period, c->a_lo[q]);
            double hi = safe_min((c->v_max[q] - v[q]) / c->period, c->a_hi[q]);
            lo = safe_min(lo, c->a_hi[q]);
            hi = safe_max(hi, c->a_lo[q]);
            ur[q] = safe_min(safe_max(u[q], lo), hi);
        } else {
            ur[q] = u[q];
        }
    }
    const double a2 = c->alpha * c->alpha;
    for (int i = 0; i < n; i++) {
        for (int j = i + 1; j < n; j++) {
            double h = -c->h0, hdot = 0.0, vwv = 0.0, gdu = 0.0;
            for (int k = 0; k < 3; k++) {
                double d = p[3 * i + k] - p[3 * j + k];
                double dv = v[3 * i + k] - v[3 * j + k];
                double g = 2.0 * d * w[k];
                h += d * d * w[k];
                hdot += g * dv;
                vwv += dv * dv * w[k];
                gdu += g * (ur[3 * i + k] - ur[3 * j + k]);
            }
            if (gdu < -2.0 * vwv - 2.0 * c->alpha * hdot - a2 * h - c->tol) return 0;
        }
    }
    for (int s = 0; s < c->m; s++) {
        int64_t d = c->hs_drone[s];
        double np_ = 0.0, nv = 0.0, nu = 0.0;
        for (int k = 0; k < 3; k++) {
            double nk = c->hs_normal[3 * s + k];
            np_ += nk * p[3 * d + k];
            nv += nk * v[3 * d + k];
            nu += nk * ur[3 * d + k];
        }
        if (-nu < 2.0 * c->alpha * nv - a2 * (c->hs_offset[s] - np_) - c->tol) return 0;
    }
    return 1;
}
"""

_EXPORT_C = SAFE_CHECK_C + "\nint swarmdes_safe(const SafeCheck *c) { return safe_check(c); }\n"

_dp = ctypes.POINTER(ctypes.c_double)


class SafeCheckStruct(ctypes.Structure):
    """The C ``SafeCheck`` (same field order and types)."""

    _fields_ = [
        ("n", ctypes.c_int32),
        ("m", ctypes.c_int32),
        ("clips", ctypes.c_int32),
        ("pad", ctypes.c_int32),
        ("period", ctypes.c_double),
        ("alpha", ctypes.c_double),
        ("h0", ctypes.c_double),
        ("tol", ctypes.c_double),
        ("w", ctypes.c_double * 3),
        ("p", ctypes.c_void_p),
        ("v", ctypes.c_void_p),
        ("u", ctypes.c_void_p),
        ("a_lo", ctypes.c_void_p),
        ("a_hi", ctypes.c_void_p),
        ("v_max", ctypes.c_void_p),
        ("hs_drone", ctypes.c_void_p),
        ("hs_normal", ctypes.c_void_p),
        ("hs_offset", ctypes.c_void_p),
        ("ur", ctypes.c_void_p),
    ]


class SafeCheck:
    """The compiled test for one swarm: ``check(p, v, u)`` with the limits fixed.

    The arrays are copied into buffers the C structure points at (one copy of an
    (N, 3) array costs less than converting it as a ctypes argument); the half-spaces
    are re-pointed by :meth:`set_halfspaces` when the filter's change.
    """

    def __init__(
        self,
        lib: ctypes.CDLL,
        a_lo: NDArray[Any],
        a_hi: NDArray[Any],
        v_max: NDArray[Any],
        period: float,
        clips: bool,
        w: NDArray[Any],
        alpha: float,
        h0: float,
        tol: float = 1e-9,
    ) -> None:
        import numpy as np

        n = a_lo.shape[0]
        self._fn = lib.swarmdes_safe
        self._fn.argtypes = [ctypes.POINTER(SafeCheckStruct)]
        self._fn.restype = ctypes.c_int
        self.p = np.zeros((n, 3))
        self.v = np.zeros((n, 3))
        self.u = np.zeros((n, 3))
        self._keep: list[Any] = [
            np.ascontiguousarray(a_lo, dtype=float),
            np.ascontiguousarray(a_hi, dtype=float),
            np.ascontiguousarray(v_max, dtype=float),
            np.zeros((n, 3)),
        ]
        s = SafeCheckStruct()
        s.n, s.m, s.clips = n, 0, int(bool(clips))
        s.period, s.alpha, s.h0, s.tol = float(period), float(alpha), float(h0), float(tol)
        for k in range(3):
            s.w[k] = float(w[k])
        s.p, s.v, s.u = address(self.p), address(self.v), address(self.u)
        s.a_lo, s.a_hi, s.v_max, s.ur = (address(a) for a in self._keep)
        self.struct = s
        self._ref = ctypes.byref(s)
        self._hs: tuple[Any, ...] = ()
        #: Counts the half-space changes (a loop that copied them re-copies on a change).
        self.version = 0
        self.set_halfspaces(np.zeros(0, dtype=np.int64), np.zeros((0, 3)), np.zeros(0))

    def set_halfspaces(
        self, drone: NDArray[Any], normal: NDArray[Any], offset: NDArray[Any]
    ) -> None:
        """Point the check at these half-spaces (kept alive here)."""
        import numpy as np

        hs = (
            np.ascontiguousarray(drone, dtype=np.int64),
            np.ascontiguousarray(normal, dtype=float).reshape(-1, 3),
            np.ascontiguousarray(offset, dtype=float),
        )
        self._hs = hs
        self.version += 1
        s = self.struct
        s.m = len(hs[2])
        # an empty array may have no storage: point at a live one-element buffer
        s.hs_drone = address(hs[0]) if s.m else address(self._keep[3])
        s.hs_normal = address(hs[1]) if s.m else address(self._keep[3])
        s.hs_offset = address(hs[2]) if s.m else address(self._keep[3])

    def __call__(self, p: NDArray[Any], v: NDArray[Any], u: NDArray[Any]) -> bool:
        self.p[...] = p
        self.v[...] = v
        self.u[...] = u
        return bool(self._fn(self._ref))


def safe_library() -> ctypes.CDLL | None:
    """The compiled check's library, or None (no gcc, ``SWARMDES_NATIVE=0``)."""
    return load_optional("swarmdes-safe", _EXPORT_C)


def safe_check(
    a_lo: NDArray[Any],
    a_hi: NDArray[Any],
    v_max: NDArray[Any],
    period: float,
    clips: bool,
    w: NDArray[Any],
    alpha: float,
    h0: float,
) -> SafeCheck | None:
    """A :class:`SafeCheck` for these limits (arrays (N, 3)), or None without gcc."""
    lib = safe_library()
    if lib is None:
        return None
    return SafeCheck(lib, a_lo, a_hi, v_max, period, clips, w, alpha, h0)
