"""The rigid-body inner loop in C: attitude law, mixer, lead filter, rotor wrench, PyBullet.

One C file (with :data:`swarmdes.sim.native_world.WORLD_SOURCE`), compiled at run time
by :func:`swarmdes.foundation.native_build.load_optional` (gcc, cached by content hash,
IEEE-exact flags) and called through ctypes. It holds:

* ``sw_attitude`` -- :meth:`AttitudeController.rpm
  <swarmdes.sim.controllers.attitude.AttitudeController.rpm>` for N drones: desired
  attitude, the PD law on SO(3), the mixer (Lee et al., CDC 2010; see
  :mod:`swarmdes.sim.controllers.attitude`);
* ``sw_lead`` -- :class:`~swarmdes.sim.controllers.attitude.LeadFilter`;
* ``sw_wrench`` -- the PyBullet plant's rotor wrench with the
  :class:`~swarmdes.sim.crazyflie.Effects` (motor lag, ground effect, drag, downwash,
  disturbance), the formulas of :mod:`swarmdes.sim.dynamics`;
* ``sw_step_response`` -- :func:`swarmdes.sim.controllers.inner_model.step_response`
  (the attitude loop flying :func:`swarmdes.sim.dynamics.quadrotor_rhs`, RK4);
* ``sw_world_*`` -- a PyBullet world driven through PyBullet's own C API (its source
  in :mod:`swarmdes.sim.native_world`; the ``b3*`` functions PyBullet's extension
  module exports are handed over by :func:`bind_pybullet`), so that a 240 Hz step --
  wrench, one external force and one torque per drone, ``stepSimulation``, reading
  every state -- is one call from Python instead of 4 N + 1
  (:mod:`swarmdes.sim.backends.bullet_native`).

Every kernel performs the operations of the NumPy expression it replaces, in the same
order, except where NumPy hands a small matrix product to BLAS (whose summation order
and fused multiply-adds are its own): the two paths agree to rounding
(tests/sim/test_native_rigid.py).
"""

from __future__ import annotations

import ctypes
import functools
from typing import TYPE_CHECKING

from ..foundation.extras import missing_extra
from ..foundation.native_build import load_optional, native_enabled
from .native_world import (
    PYBULLET_API,
    WORLD_GROUND,
    WORLD_NO_RENDERER,
    WORLD_RESET,
    WORLD_SOURCE,
)

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover - exercised by monkeypatched imports
    raise missing_extra("numpy", "sim") from _exc

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = [
    "SOURCE",
    "ATTITUDE_CONSTS",
    "WRENCH_CONSTS",
    "PYBULLET_API",
    "WORLD_GROUND",
    "WORLD_RESET",
    "WORLD_NO_RENDERER",
    "SlotPool",
    "library",
    "load_kernels",
    "bind_pybullet",
]

#: Layout of the attitude kernel's constants (one double array).
ATTITUDE_CONSTS = (
    "mass",
    "gravity",
    "tan_tilt",
    "max_thrust",
    "max_rotor_thrust",
    "kf",
    "max_rpm",
    "k_r0",
    "k_r1",
    "k_r2",
    "k_w0",
    "k_w1",
    "k_w2",
    "ixx",
    "iyy",
    "izz",
    # then inverse_t, (4, 4) row-major: rotor thrusts = (T, tau) @ inverse_t
)

#: Layout of the wrench kernel's constants (one double array).
WRENCH_CONSTS = (
    "kf",
    "max_rpm",
    "lag",  # motor lag weight (1: no lag)
    "ground",  # 1: ground effect on
    "drag",  # 1: drag on
    "downwash",  # 1: downwash on
    "prop_radius",
    "ground_coeff",
    "h_clip",
    "floor_z",
    "ground_far",  # above this height the ground effect is skipped
    "drag_xy",
    "drag_z",
    "dw1",
    "dw2",
    "dw3",
    "mass",
    # then rotor x (4), rotor y (4), km * spin (4)
)

SOURCE = r"""
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------ attitude */
/* One drone: acceleration command a (3), unit heading h (3), rotation R (9, row-major,
   body -> world), body rates w (3) -> rotor speeds out (4). c: ATTITUDE_CONSTS then
   inverse_t (16). The NumPy path: attitude.py, _desired_attitude_t, wrench, Mixer. */
static void attitude_one(const double *a, const double *h, const double *R,
                         const double *w, double *out, const double *c)
{
    double mass = c[0], gravity = c[1], tan_tilt = c[2], max_thrust = c[3];
    double fmax = c[4], kf = c[5], max_rpm = c[6];
    const double *k_r = c + 7, *k_w = c + 10, *J = c + 13, *inv = c + 16;
    double fx = a[0] * mass, fy = a[1] * mass, fz = a[2] * mass;
    double floor_fz = 0.1 * mass * gravity;
    fz += mass * gravity;
    if (fz < floor_fz) fz = floor_fz;
    double horiz = hypot(fx, fy);
    double cap = fz * tan_tilt;
    if (horiz > cap) {
        double s = cap / (horiz > 1e-12 ? horiz : 1e-12);
        if (s < 1.0) { fx *= s; fy *= s; }
    }
    double norm = sqrt(fx * fx + fy * fy + fz * fz);
    double b3x = fx / norm, b3y = fy / norm, b3z = fz / norm;
    double b2x = b3y * h[2] - b3z * h[1];
    double b2y = b3z * h[0] - b3x * h[2];
    double b2z = b3x * h[1] - b3y * h[0];
    double nb = sqrt(b2x * b2x + b2y * b2y + b2z * b2z);
    b2x /= nb; b2y /= nb; b2z /= nb;
    double b1x = b2y * b3z - b2z * b3y;
    double b1y = b2z * b3x - b2x * b3z;
    double b1z = b2x * b3y - b2y * b3x;
    double thrust = fx * R[2] + fy * R[5] + fz * R[8];
    if (thrust < 0.0) thrust = 0.0;
    if (thrust > max_thrust) thrust = max_thrust;
    /* E = R_d^T R: rows of R_d^T are b1, b2, b3. */
    double e[9];
    for (int col = 0; col < 3; col++) {
        double r0 = R[col], r1 = R[3 + col], r2 = R[6 + col];
        e[col] = b1x * r0 + b1y * r1 + b1z * r2;
        e[3 + col] = b2x * r0 + b2y * r1 + b2z * r2;
        e[6 + col] = b3x * r0 + b3y * r1 + b3z * r2;
    }
    double wx = w[0], wy = w[1], wz = w[2];
    double jx = wx * J[0], jy = wy * J[1], jz = wz * J[2];
    double t[4];
    t[0] = thrust;
    t[1] = (e[7] - e[5]) * (-0.5 * k_r[0]) - k_w[0] * wx + (wy * jz - wz * jy);
    t[2] = (e[2] - e[6]) * (-0.5 * k_r[1]) - k_w[1] * wy + (wz * jx - wx * jz);
    t[3] = (e[3] - e[1]) * (-0.5 * k_r[2]) - k_w[2] * wz + (wx * jy - wy * jx);
    double f[4], lo = INFINITY, hi = -INFINITY;
    for (int j = 0; j < 4; j++) {
        f[j] = t[0] * inv[j] + t[1] * inv[4 + j] + t[2] * inv[8 + j] + t[3] * inv[12 + j];
        if (f[j] < lo) lo = f[j];
        if (f[j] > hi) hi = f[j];
    }
    if (lo < 0.0 || hi > fmax) {
        /* Shift all four: the torques (the attitude) win over the collective. */
        double shift = (-lo > 0.0 ? -lo : 0.0) - (hi - fmax > 0.0 ? hi - fmax : 0.0);
        for (int j = 0; j < 4; j++) {
            double v = f[j] + shift;
            f[j] = v < 0.0 ? 0.0 : (v > fmax ? fmax : v);
        }
    }
    double inv_kf = 1.0 / kf;
    for (int j = 0; j < 4; j++) {
        double r = sqrt(f[j] * inv_kf);
        out[j] = r < max_rpm ? r : max_rpm;
    }
}

void sw_attitude(int n, const double *c, const double *heading, const double *rot,
                 const double *omega, const double *acc, double *out)
{
    for (int i = 0; i < n; i++)
        attitude_one(acc + 3 * i, heading + 3 * i, rot + 9 * i, omega + 3 * i, out + 4 * i, c);
}

/* ---------------------------------------------------------------------- lead */
/* c = a + gain (u - a) on x and y, c_z = u_z; a += (u - a) weight (LeadFilter). */
void sw_lead(int n, double gain, double weight, double *state, const double *u, double *out)
{
    for (int k = 0; k < 3 * n; k++) {
        double a = state[k], d = u[k] - a;
        out[k] = (k % 3 == 2) ? u[k] : a + gain * d;
        state[k] = a + d * weight;
    }
}

/* --------------------------------------------------------------------- plant */
/* Rotation matrix (row-major) of the quaternion q = (x, y, z, w) as the quadratic form
   of dynamics.quat_to_rotation (no normalisation). */
static void quat_rot(const double *q, double *R)
{
    double x = q[0], y = q[1], z = q[2], w = q[3];
    R[0] = x * x - y * y - z * z + w * w;
    R[1] = 2.0 * (x * y) - 2.0 * (w * z);
    R[2] = 2.0 * (x * z) + 2.0 * (w * y);
    R[3] = 2.0 * (x * y) + 2.0 * (w * z);
    R[4] = -(x * x) + y * y - z * z + w * w;
    R[5] = 2.0 * (y * z) - 2.0 * (w * x);
    R[6] = 2.0 * (x * z) - 2.0 * (w * y);
    R[7] = 2.0 * (y * z) + 2.0 * (w * x);
    R[8] = -(x * x) - y * y + z * z + w * w;
}

void sw_quat_rot(int n, const double *q, double *R)
{
    for (int i = 0; i < n; i++) quat_rot(q + 4 * i, R + 9 * i);
}

/* World-frame force and torque (N, 3) of the rotors under `command` (N, 4) rpm for
   drones at pos, vel (N, 3), R (N, 9); rpm_state (N, 4) the motors (lag); dist (N, 3)
   world accelerations added when has_dist. c: WRENCH_CONSTS then x (4), y (4),
   km * spin (4). */
void sw_wrench(int n, const double *c, const double *command, double *rpm_state,
               const double *pos, const double *vel, const double *R, const double *dist,
               int has_dist, double *force, double *torque)
{
    double kf = c[0], max_rpm = c[1], lag = c[2];
    int ground = c[3] > 0.0, drag = c[4] > 0.0, downwash = c[5] > 0.0;
    double radius = c[6], g_coeff = c[7], h_clip = c[8], floor_z = c[9], far = c[10];
    double cxy = c[11], cz = c[12], dw1 = c[13], dw2 = c[14], dw3 = c[15], mass = c[16];
    const double *rx = c + 17, *ry = c + 21, *kms = c + 25;
    const double to_rad = 2.0 * 3.141592653589793 / 60.0;
    for (int i = 0; i < n; i++) {
        const double *Ri = R + 9 * i;
        double rpm[4], w2[4], f[4];
        for (int j = 0; j < 4; j++) {
            double v = command[4 * i + j];
            if (v < 0.0) v = 0.0;
            if (v > max_rpm) v = max_rpm;
            if (lag < 1.0) {
                double s = rpm_state[4 * i + j];
                v = s + (v - s) * lag;
                rpm_state[4 * i + j] = v;
            }
            rpm[j] = v;
            w2[j] = v * v;
            f[j] = w2[j] * kf;
        }
        /* Above `far` the ground effect is below 4e-5 of the thrust: skipped. */
        if (ground && pos[3 * i + 2] < far && Ri[8] > 0.0) {
            for (int j = 0; j < 4; j++) {
                double h = Ri[6] * rx[j] + Ri[7] * ry[j];
                h += pos[3 * i + 2] - floor_z;
                if (h < h_clip) h = h_clip;
                double ratio = radius / (4.0 * h);
                ratio *= ratio;
                ratio *= g_coeff;
                f[j] = f[j] + f[j] * ratio;
            }
        }
        double tx = 0.0, ty = 0.0, tz = 0.0;
        for (int j = 0; j < 4; j++) {
            tx += f[j] * ry[j];
            ty += f[j] * -rx[j];
            tz += w2[j] * kms[j];
        }
        double total = ((f[0] + f[1]) + f[2]) + f[3];
        double *F = force + 3 * i;
        for (int r = 0; r < 3; r++) F[r] = Ri[3 * r + 2] * total;
        if (drag) {
            double om = (((rpm[0] + rpm[1]) + rpm[2]) + rpm[3]) * to_rad;
            const double *v = vel + 3 * i;
            double u[3], fb[3];
            for (int k = 0; k < 3; k++) u[k] = v[0] * Ri[k] + v[1] * Ri[3 + k] + v[2] * Ri[6 + k];
            fb[0] = u[0] * cxy * -om;
            fb[1] = u[1] * cxy * -om;
            fb[2] = u[2] * cz * -om;
            for (int r = 0; r < 3; r++)
                F[r] += Ri[3 * r] * fb[0] + Ri[3 * r + 1] * fb[1] + Ri[3 * r + 2] * fb[2];
        }
        double *T = torque + 3 * i;
        for (int r = 0; r < 3; r++)
            T[r] = Ri[3 * r] * tx + Ri[3 * r + 1] * ty + Ri[3 * r + 2] * tz;
    }
    if (downwash && n > 1) {
        /* Drone j below drone i is pushed down (dynamics.downwash_forces). */
        for (int j = 0; j < n; j++) {
            double push = 0.0;
            for (int i = 0; i < n; i++) {
                double dz = pos[3 * i + 2] - pos[3 * j + 2];
                if (!(dz > 1e-6)) continue;
                double dxy = hypot(pos[3 * i] - pos[3 * j], pos[3 * i + 1] - pos[3 * j + 1]);
                double q = radius / (4.0 * dz);
                double alpha = dw1 * (q * q);
                double width = fabs(dw2 * dz + dw3);
                if (width < 1e-6) width = 1e-6;
                double s = dxy / width;
                push += alpha * exp(-0.5 * (s * s));
            }
            force[3 * j + 2] += -push;
        }
    }
    if (has_dist)
        for (int k = 0; k < 3 * n; k++) force[k] += mass * dist[k];
}

/* ------------------------------------------------------------ step response */
/* dx/dt of the ideal rigid body (dynamics.quadrotor_rhs without effects) under rotor
   speeds rpm (4); p: mass, gravity, kf, km, ixx, iyy, izz, max_rpm, x (4), y (4),
   spin (4). */
static void rigid_rhs(const double *x, const double *rpm_in, const double *p, double *dx)
{
    double mass = p[0], gravity = p[1], kf = p[2], km = p[3], max_rpm = p[7];
    const double *J = p + 4, *rx = p + 8, *ry = p + 12, *spin = p + 16;
    double qn = sqrt(x[6] * x[6] + x[7] * x[7] + x[8] * x[8] + x[9] * x[9]);
    double q[4] = {x[6] / qn, x[7] / qn, x[8] / qn, x[9] / qn};
    double R[9];
    quat_rot(q, R);
    double f[4], w2[4], thrust = 0.0, tx = 0.0, ty = 0.0, tz = 0.0;
    for (int j = 0; j < 4; j++) {
        double r = rpm_in[j] < 0.0 ? 0.0 : (rpm_in[j] > max_rpm ? max_rpm : rpm_in[j]);
        w2[j] = r * r;
        f[j] = kf * w2[j];
    }
    for (int j = 0; j < 4; j++) {
        thrust += f[j];
        tx += f[j] * ry[j];
        ty += f[j] * rx[j];
        tz += w2[j] * spin[j];
    }
    ty = -ty;
    tz = km * tz;
    double a = thrust / mass;
    dx[0] = x[3]; dx[1] = x[4]; dx[2] = x[5];
    dx[3] = R[2] * a; dx[4] = R[5] * a; dx[5] = R[8] * a - gravity;
    const double *w = x + 10;
    double jw[3] = {w[0] * J[0], w[1] * J[1], w[2] * J[2]};
    dx[10] = (tx - (w[1] * jw[2] - w[2] * jw[1])) / J[0];
    dx[11] = (ty - (w[2] * jw[0] - w[0] * jw[2])) / J[1];
    dx[12] = (tz - (w[0] * jw[1] - w[1] * jw[0])) / J[2];
    dx[6] = 0.5 * (q[3] * w[0] + (q[1] * w[2] - q[2] * w[1]));
    dx[7] = 0.5 * (q[3] * w[1] + (q[2] * w[0] - q[0] * w[2]));
    dx[8] = 0.5 * (q[3] * w[2] + (q[0] * w[1] - q[1] * w[0]));
    dx[9] = -0.5 * (q[0] * w[0] + q[1] * w[1] + q[2] * w[2]);
}

/* The realised acceleration along `axis` after a unit step command from hover at
   1 m (inner_model.step_response): steps + 1 samples into out. The attitude loop (c:
   the attitude kernel's constants) runs every dt, optionally behind the lead filter
   (use_lead, gain, weight); the body is integrated with RK4 in `substeps` sub-steps. */
void sw_step_response(int axis, int steps, double dt, int substeps, const double *c,
                      const double *p, int use_lead, double gain, double weight, double *out)
{
    double x[13] = {0}, k1[13], k2[13], k3[13], k4[13], y[13];
    x[2] = 1.0; x[9] = 1.0;
    double cmd[3] = {0.0, 0.0, 0.0}, lead_state[3] = {0.0, 0.0, 0.0}, u[3];
    cmd[axis] = 1.0;
    double heading[3] = {1.0, 0.0, 0.0};
    double h = dt / substeps;
    for (int k = 0; k <= steps; k++) {
        double qn = sqrt(x[6] * x[6] + x[7] * x[7] + x[8] * x[8] + x[9] * x[9]);
        double q[4] = {x[6] / qn, x[7] / qn, x[8] / qn, x[9] / qn}, R[9], rpm[4];
        quat_rot(q, R);
        if (use_lead) sw_lead(1, gain, weight, lead_state, cmd, u);
        else memcpy(u, cmd, sizeof u);
        attitude_one(u, heading, R, x + 10, rpm, c);
        rigid_rhs(x, rpm, p, k1);
        out[k] = k1[3 + axis];
        for (int s = 0; s < substeps; s++) {
            if (s > 0) rigid_rhs(x, rpm, p, k1);
            for (int m = 0; m < 13; m++) y[m] = x[m] + 0.5 * h * k1[m];
            rigid_rhs(y, rpm, p, k2);
            for (int m = 0; m < 13; m++) y[m] = x[m] + 0.5 * h * k2[m];
            rigid_rhs(y, rpm, p, k3);
            for (int m = 0; m < 13; m++) y[m] = x[m] + h * k3[m];
            rigid_rhs(y, rpm, p, k4);
            for (int m = 0; m < 13; m++)
                x[m] = x[m] + h / 6.0 * (k1[m] + 2.0 * k2[m] + 2.0 * k3[m] + k4[m]);
        }
    }
}
"""


@functools.lru_cache(maxsize=1)
def library() -> ctypes.CDLL | None:
    """The compiled kernels with their ctypes signatures, or None where the compiled
    path is off (``SWARMDES_NATIVE=0``, no gcc, a failed build: use NumPy)."""
    return load_kernels("swarmdes-rigid")


def load_kernels(prefix: str, extra: str = "") -> ctypes.CDLL | None:
    """:data:`SOURCE` and :data:`WORLD_SOURCE`, then ``extra`` (more C using them),
    compiled as the library ``prefix`` with the kernels' ctypes signatures; None where
    the compiled path is off. (A loop a layer up that drives the world with more of its
    own code -- :mod:`swarmdes.sim.backends.bullet_native` -- needs it in the world's
    library: the bound PyBullet functions are that library's.)"""
    if not native_enabled():  # checked here too: load_optional keeps what it loaded
        return None
    lib = load_optional(prefix, SOURCE + WORLD_SOURCE + extra)
    if lib is None:
        return None
    p, i, d = ctypes.c_void_p, ctypes.c_int, ctypes.c_double
    sigs: dict[str, tuple[list[type], type | None]] = {
        "sw_attitude": ([i, p, p, p, p, p, p], None),
        "sw_lead": ([i, d, d, p, p, p], None),
        "sw_quat_rot": ([i, p, p], None),
        "sw_states": ([i, p, p, p, p, p], None),
        "sw_wrench": ([i, p, p, p, p, p, p, p, i, p, p], None),
        "sw_step_response": ([i, i, d, i, p, p, i, d, d, p], None),
        "sw_bind": ([p, i], i),
        "sw_world_new": ([i, d, d, ctypes.c_char_p, p, i, i], p),
        "sw_world_free": ([p], None),
        "sw_world_bodies": ([p, p], i),
        "sw_world_config": ([p, p, p, p, p, p, p, p, i], None),
        "sw_world_place": ([p, i, p, d], i),
        "sw_world_read": ([p, i], i),
        "sw_world_step": ([p, p, i, i], i),
    }
    for name, (args, res) in sigs.items():
        fn = getattr(lib, name)
        fn.argtypes = args
        fn.restype = res
    return lib


def bind_pybullet(lib: ctypes.CDLL, pybullet_path: str) -> bool:
    """Hand the addresses of :data:`PYBULLET_API` in the PyBullet extension module at
    ``pybullet_path`` to the library; False if one is missing (use the Python module)."""
    try:
        so = ctypes.CDLL(pybullet_path)
        table = (ctypes.c_void_p * len(PYBULLET_API))(
            *(ctypes.cast(getattr(so, name), ctypes.c_void_p).value for name in PYBULLET_API)
        )
    except (OSError, AttributeError):
        return False
    return bool(lib.sw_bind(table, len(PYBULLET_API)) == 0)


class SlotPool:
    """Fresh float64 arrays of one shape with known addresses, for the compiled loops.

    A kernel called through ctypes needs the address of every array it touches, and
    NumPy takes about 1.4 us to tell it; a loop writing a new state at 240 Hz would pay
    that for each array. A pool hands out the consecutive slots of a preallocated chunk
    (``take``: the array and its address), each slot once -- so every array handed out
    is new, as :class:`~swarmdes.sim.controllers.state.SwarmState` snapshots must be --
    and allocates the next chunk when one is used up.
    """

    __slots__ = ("addrs", "chunk", "next", "shape", "slots", "views")

    def __init__(self, shape: tuple[int, ...], slots: int = 256) -> None:
        self.shape = shape
        self.slots = slots
        self.chunk: NDArray[np.float64] = np.empty((0, *shape))
        self.views: list[NDArray[np.float64]] = []
        self.addrs: list[int] = []
        self.next = 0
        self.refill()

    def refill(self) -> None:
        """Start a new chunk (a kernel told of the old one's address must be told again)."""
        self.chunk = np.zeros((self.slots, *self.shape))
        base, stride = int(self.chunk.ctypes.data), self.chunk.strides[0]
        self.views = list(self.chunk)
        self.addrs = [base + k * stride for k in range(self.slots)]
        self.next = 0

    def take(self) -> tuple[NDArray[np.float64], int]:
        """A fresh array of the pool's shape and its address."""
        k = self.next
        if k == self.slots:
            self.refill()
            k = 0
        self.next = k + 1
        return self.views[k], self.addrs[k]
