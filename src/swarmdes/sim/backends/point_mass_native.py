"""The point-mass backends' control steps compiled: several 240 Hz steps in one C call.

Between two sensing instants of the hybrid loop nothing the discrete layer owns
changes, so :meth:`Backend.advance <swarmdes.sim.backends.base.Backend.advance>` may run
the steps to the next one at once. :class:`PointMassLoop` does that for the kinematic
and twin plants: per step, the command (the PID position controller of
:mod:`swarmdes.sim.controllers.pid`, or the MPC's held acceleration), the avoidance
filter's feasibility test (:data:`~swarmdes.sim.avoidance_kernel.SAFE_CHECK_C`), the
twin's lag and drag, the disturbance, and the plant's clipped trapezoid step, each the
same floating-point operations in the same order as the NumPy code it replaces (the
two paths agree bit for bit: tests/sim/test_point_mass_native.py). A step whose
commands the filter would change is left undone: the C call returns the steps it took
and the backend runs that one step through the Python filter (a QP), then goes on.

Built with gcc at run time (:mod:`swarmdes.foundation.native_build`); without gcc, or
with ``SWARMDES_NATIVE=0``, :func:`point_mass_library` is None and the backends step in
NumPy.
"""

from __future__ import annotations

import ctypes
from typing import TYPE_CHECKING, Any, ClassVar

from ...foundation.native_build import array_address as address
from ...foundation.native_build import load_optional
from ..avoidance_kernel import SAFE_CHECK_C, SafeCheckStruct
from ..controllers.base import COMMAND_HELD, COMMAND_PID

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover
    from ...foundation.extras import missing_extra

    raise missing_extra("numpy", "sim") from _exc

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = [
    "COMMAND_PID",
    "COMMAND_HELD",
    "COMMAND_C",
    "PointMassLoop",
    "point_mass_library",
]

# (the command codes' home is the controllers' base: they set them)

#: The loop's structure and its controller part, as C (``pm_command``: this step's
#: commands into ``u`` from ``p``, ``v``; ``pm_commit``: the controller's own state once
#: the step is taken), with :data:`SAFE_CHECK_C`: also compiled into the PyBullet
#: backend's steps (:mod:`.bullet_native`), which run the same commands.
COMMAND_C = (
    SAFE_CHECK_C
    + r"""
typedef struct {
    int32_t n, command, trust, disturbed, twin, mpc_lag, check, integrating;
    double dt, half_dt, lag_w, mpc_lag_w, ilim, izone;
    double kp[3], kv[3], ki_dt[3], sp_lo[3], sp_hi[3], a_lo[3], a_hi[3];
    double pa_lo[3], pa_hi[3], v_max[3], drag[3]; /* the plant's boxes and drag */
    double *p, *v;          /* (n, 3) state, advanced in place */
    const double *sp;       /* (n, 3) position setpoints */
    const double *sp_vel;   /* (n, 3) velocity feed-forward or NULL */
    const double *held;     /* (n, 3) the held command (COMMAND_HELD) */
    double *integral;       /* (n, 3) the PID's integral term, in place */
    double *realised;       /* (n, 3) the twin's realised acceleration, in place */
    double *a_hat;          /* (n, 3) the MPC's estimate of it, in place */
    double *last;           /* (n, 3) the last command sent, in place */
    double *u;              /* (n, 3) scratch: this step's command */
    double *a;              /* (n, 3) scratch: the acceleration integrated */
    SafeCheck safe;         /* its p, v, u point at the arrays above */
} PointMassLoop;

static double clip3(double x, double lo, double hi) {
    double y = x > lo ? x : lo;
    return y < hi ? y : hi;
}

/* This step's commands u from the state p, v: the PID or the held command. */
static void pm_command(PointMassLoop *c) {
    const int n3 = 3 * c->n;
    const double *p = c->p, *v = c->v;
    double *u = c->u;
    for (int q = 0; q < n3; q++) {
        int k = q % 3;
        if (c->command == 0) {
            double e = c->sp[q] - p[q];
            double v_sp = e * c->kp[k];
            if (c->sp_vel) v_sp += c->sp_vel[q];
            double v_cmd = clip3(v_sp, c->sp_lo[k], c->sp_hi[k]);
            double raw = (v_cmd - v[q]) * c->kv[k] + c->integral[q];
            u[q] = clip3(raw, c->a_lo[k], c->a_hi[k]);
        } else {
            u[q] = c->held[q];
        }
    }
}

/* The step is taken: the controller's own state (the PID's integral, the MPC's lag
   estimate from the last command sent). */
static void pm_commit(PointMassLoop *c) {
    const int n3 = 3 * c->n;
    const double *p = c->p;
    for (int q = 0; q < n3; q++) {
        int k = q % 3;
        if (c->command == 0 && c->integrating) {
            double e = c->sp[q] - p[q];
            double inc = e * c->ki_dt[k];
            inc *= (e < 0.0 ? -e : e) < c->izone ? 1.0 : 0.0;
            c->integral[q] = clip3(c->integral[q] + inc, -c->ilim, c->ilim);
        }
        if (c->mpc_lag) c->a_hat[q] += (c->last[q] - c->a_hat[q]) * c->mpc_lag_w;
    }
}
"""
)

_LOOP_C = (
    COMMAND_C
    + r"""
int swarmdes_point_masses(PointMassLoop *c, int steps) {
    const int n3 = 3 * c->n;
    for (int s = 0; s < steps; s++) {
        double *p = c->p, *v = c->v, *u = c->u, *a = c->a;
        pm_command(c);
        if (c->check && !safe_check(&c->safe)) return s;
        /* committed: the controller's own state, then the plant */
        pm_commit(c);
        for (int q = 0; q < n3; q++) {
            int k = q % 3;
            double cmd = c->trust ? u[q] : clip3(u[q], c->pa_lo[k], c->pa_hi[k]);
            c->last[q] = u[q];
            if (c->twin) {
                if (k < 2) c->realised[q] += (cmd - c->realised[q]) * c->lag_w;
                else c->realised[q] = cmd;
                a[q] = c->realised[q] - c->drag[k] * v[q];
            } else {
                a[q] = cmd;
            }
        }
        for (int q = 0; q < n3; q++) {
            int k = q % 3;
            double aq = a[q];
            if (c->disturbed) aq = aq + c->held[n3 + q];
            double v0 = v[q];
            double v1 = clip3(aq * c->dt + v0, -c->v_max[k], c->v_max[k]);
            p[q] = (v1 + v0) * c->half_dt + p[q];
            v[q] = v1;
        }
    }
    return steps;
}
"""
)


class _LoopStruct(ctypes.Structure):
    _fields_ = [
        *((name, ctypes.c_int32) for name in (
            "n", "command", "trust", "disturbed", "twin", "mpc_lag", "check", "integrating",
        )),
        *((name, ctypes.c_double) for name in (
            "dt", "half_dt", "lag_w", "mpc_lag_w", "ilim", "izone",
        )),
        *((name, ctypes.c_double * 3) for name in (
            "kp", "kv", "ki_dt", "sp_lo", "sp_hi", "a_lo", "a_hi", "pa_lo", "pa_hi", "v_max",
            "drag",
        )),
        *((name, ctypes.c_void_p) for name in (
            "p", "v", "sp", "sp_vel", "held", "integral", "realised", "a_hat", "last", "u", "a",
        )),
        ("safe", SafeCheckStruct),
    ]  # fmt: skip


def point_mass_library() -> ctypes.CDLL | None:
    """The compiled loop's library, or None (no gcc, ``SWARMDES_NATIVE=0``)."""
    return load_optional("swarmdes-point-mass", _LOOP_C)


class PointMassLoop:
    """The buffers and settings of one backend's compiled steps.

    The caller fills the buffers (``p``, ``v``, ``sp``, ``held``, ``integral``,
    ``realised``, ``a_hat``, ``last``; the disturbance in ``held[n:]``) and the flags,
    calls :meth:`run`, and reads the buffers back.
    """

    #: Whether the loop also runs what :meth:`Controller.compute
    #: <swarmdes.sim.controllers.base.Controller.compute>` does after the filter for a
    #: rotor-speed output (lead filter, attitude law, mixer): the PyBullet backend's.
    runs_attitude: ClassVar[bool] = False

    def __init__(self, lib: ctypes.CDLL, n: int, dt: float, *, steps: bool = True) -> None:
        """``steps``: bind the point-mass steps of ``lib`` (:meth:`run`); False for a
        loop whose steps are another library's (it uses only the buffers and fields)."""
        self._fn: Any = None
        if steps:
            fn = lib.swarmdes_point_masses
            fn.argtypes = [ctypes.POINTER(_LoopStruct), ctypes.c_int]
            fn.restype = ctypes.c_int
            self._fn = fn
        self.n = n
        z = np.zeros
        self.p, self.v, self.sp, self.sp_vel = z((n, 3)), z((n, 3)), z((n, 3)), z((n, 3))
        self.held = z((2 * n, 3))  # the held command, then the disturbance
        self.integral, self.realised, self.a_hat = z((n, 3)), z((n, 3)), z((n, 3))
        self.last, self._u, self._a, self._ur = z((n, 3)), z((n, 3)), z((n, 3)), z((n, 3))
        s = _LoopStruct()
        s.n, s.dt, s.half_dt = n, float(dt), 0.5 * float(dt)
        for name in ("p", "v", "sp", "held", "integral", "realised", "a_hat", "last"):
            setattr(s, name, address(getattr(self, name)))
        s.u, s.a = address(self._u), address(self._a)
        s.sp_vel = None
        s.safe.n = n
        s.safe.p, s.safe.v, s.safe.u, s.safe.ur = s.p, s.v, s.u, address(self._ur)
        self.struct = s
        self._ref = ctypes.byref(s)
        self._check_keep: Any = None
        #: The controller whose constants the structure holds (set by it).
        self.configured_by: Any = None
        #: Whether the PID adds the velocity feed-forward ``sp_vel``.
        self.feedforward = False

    def set_vector(self, name: str, values: NDArray[np.float64]) -> None:
        """Set a per-axis constant from 3 numbers: the PID's ``kp``, ``kv``, ``ki_dt``,
        speed box ``sp_lo``/``sp_hi`` and acceleration box ``a_lo``/``a_hi``; the
        plant's acceleration box ``pa_lo``/``pa_hi``, speed limit ``v_max`` and twin
        ``drag``."""
        field = getattr(self.struct, name)
        for k in range(3):
            field[k] = float(values[k])

    def use_velocity_feedforward(self, on: bool) -> None:
        """Add ``sp_vel`` to the PID's velocity setpoint (or not)."""
        self.struct.sp_vel = address(self.sp_vel) if on else None
        self.feedforward = on

    def use_check(self, check: Any) -> None:
        """Run this :class:`~swarmdes.sim.avoidance_kernel.SafeCheck`'s test (its limits
        and current half-spaces) inside the steps, or none (``None``)."""
        s = self.struct
        if check is None:
            s.check = 0
            return
        src = check.struct
        if check is not self._check_keep:
            for name in ("clips", "period", "alpha", "h0", "tol", "a_lo", "a_hi", "v_max"):
                setattr(s.safe, name, getattr(src, name))
            for k in range(3):
                s.safe.w[k] = src.w[k]
            self._check_keep = check  # its buffers stay alive while pointed at
        safe = s.safe
        safe.m, safe.hs_drone, safe.hs_normal, safe.hs_offset = (
            src.m,
            src.hs_drone,
            src.hs_normal,
            src.hs_offset,
        )
        s.check = 1

    def run(self, steps: int) -> int:
        """Advance up to ``steps`` steps; return how many were taken (fewer when the
        avoidance test failed on the next one: that step is left to the caller)."""
        return int(self._fn(self._ref, steps))
