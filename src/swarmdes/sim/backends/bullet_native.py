"""A PyBullet world driven through PyBullet's C API: one ctypes call per 240 Hz step.

Through the Python module, a step of N drones costs 4 N + 1 calls (one force, one
torque and two state reads per drone, then ``stepSimulation``), each with its argument
parsing, and a state read fetches the whole body state twice over. The functions of
:data:`swarmdes.sim.native_rigid.PYBULLET_API`, which PyBullet's extension module
exports, are called from C instead (``sw_world_*`` in :mod:`swarmdes.sim.native_rigid`):
the rotor wrench with its effects, one external force and one torque command per drone,
``stepSimulation`` and one state request per drone, in one call that writes the new
state into preallocated arrays. The commands are those the Python module issues, with
the same arguments, so the world evolves bitwise as one built through ``import
pybullet`` would (tests/sim/test_pybullet_native.py).

Several steps in one call (:meth:`NativeWorld.advance`, the hybrid loop's steps between
two sensing instants, :meth:`PyBulletBackend.advance
<swarmdes.sim.backends.pybullet_backend.PyBulletBackend.advance>`): per step, the
position controller's command (the PID, or the MPC's held acceleration: the C of
:mod:`.point_mass_native`, fed by the controllers' ``native_steps`` through a
:class:`RigidLoop`), the avoidance filter's feasibility test
(:data:`~swarmdes.sim.avoidance_kernel.SAFE_CHECK_C`; a step it fails is left to the
caller, which runs it through the filter's QP), the lead filter, the attitude law and
mixer (``sw_lead``, ``sw_attitude``), and the world's step above -- the kernels the
one-step path calls, in its order, so the states are bitwise those of stepping
(tests/sim/test_pybullet_advance.py).

Headless only (a ``DIRECT`` server): the GUI goes through the Python module.
"""

from __future__ import annotations

import ctypes
import functools
import importlib.util
from typing import TYPE_CHECKING, Any

from ...foundation.extras import missing_extra
from ...foundation.native_build import array_address as address
from ..controllers.state import SwarmState
from ..native_rigid import WORLD_GROUND, WORLD_NO_RENDERER, bind_pybullet, load_kernels
from .base import BackendError
from .point_mass_native import COMMAND_C, PointMassLoop

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover - exercised by monkeypatched imports
    raise missing_extra("numpy", "sim") from _exc

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = ["ADVANCE_C", "NativeWorld", "RigidLoop", "native_library"]

#: PyBullet's ``URDF_USE_INERTIA_FROM_FILE`` (SharedMemoryPublic.h of bullet3).
URDF_USE_INERTIA_FROM_FILE = 2


#: Several control steps of the world in one call (after the point-mass loop's command
#: part, :data:`~.point_mass_native.COMMAND_C`, and the kernels of native_rigid).
ADVANCE_C = (
    COMMAND_C
    + r"""
typedef struct {
    int32_t has_dist, lead, pad0, pad1;
    double lead_gain, lead_weight;
    double *lead_state;       /* (n, 3) the lead filter's state, advanced in place */
    const double *att_consts; /* AttitudeController.consts */
    const double *heading;    /* (n, 3) the unit headings of the held yaws */
    double *acc;              /* (n, 3) scratch: the lead filter's output */
    double *rpm;              /* (n, 4) scratch: the rotor speeds */
} RigidSteps;

/* Up to `steps` control periods, each what Backend.step does on this world: the
   command (pm_command, from the last state read), the avoidance test (a failure
   returns the steps taken: that step is the caller's), the controller's state
   (pm_commit, `last`), the lead filter, the attitude law and mixer, and sw_world_step
   (wrench, stepSimulation, the state read into slot `slot`). -1: a read failed. */
int sw_world_advance(world *w, PointMassLoop *c, const RigidSteps *r, int steps, int slot)
{
    const size_t bytes = 3 * (size_t)w->n * sizeof(double);
    for (int s = 0; s < steps; s++) {
        memcpy(c->p, w->pos, bytes);
        memcpy(c->v, w->vel, bytes);
        pm_command(c);
        if (c->check && !safe_check(&c->safe)) return s;
        pm_commit(c);
        memcpy(c->last, c->u, bytes);
        const double *acc = c->u;
        if (r->lead) {
            sw_lead(w->n, r->lead_gain, r->lead_weight, r->lead_state, c->u, r->acc);
            acc = r->acc;
        }
        sw_attitude(w->n, r->att_consts, r->heading, w->R, w->om, acc, r->rpm);
        if (sw_world_step(w, r->rpm, r->has_dist, slot) != 0) return -1;
    }
    return steps;
}
"""
)


class _RigidStruct(ctypes.Structure):
    _fields_ = [
        *((name, ctypes.c_int32) for name in ("has_dist", "lead", "pad0", "pad1")),
        ("lead_gain", ctypes.c_double),
        ("lead_weight", ctypes.c_double),
        *(
            (name, ctypes.c_void_p)
            for name in ("lead_state", "att_consts", "heading", "acc", "rpm")
        ),
    ]


@functools.lru_cache(maxsize=1)
def native_library() -> Any:
    """The compiled library bound to PyBullet's C API, or None (no compiled path, PyBullet
    not installed, or its module lacks one of the functions: use the Python module)."""
    lib = load_kernels("swarmdes-bullet", ADVANCE_C)
    if lib is None:
        return None
    spec = importlib.util.find_spec("pybullet")
    if spec is None or spec.origin is None:
        return None
    if not bind_pybullet(lib, spec.origin):
        return None
    fn = lib.sw_world_advance
    fn.argtypes = [ctypes.c_void_p] * 3 + [ctypes.c_int] * 2
    fn.restype = ctypes.c_int
    return lib


class RigidLoop(PointMassLoop):
    """A :class:`~.point_mass_native.PointMassLoop` (the controllers fill its command
    part through ``native_steps``) whose steps are the world's
    (:meth:`NativeWorld.advance`): it also runs the lead filter and the attitude law,
    whose state and constants :meth:`bind_inner` points it at."""

    runs_attitude = True

    def __init__(self, lib: Any, n: int, dt: float) -> None:
        super().__init__(lib, n, dt, steps=False)
        self.rigid = r = _RigidStruct()
        self._acc, self._rpm = np.zeros((n, 3)), np.zeros((n, 4))
        r.acc, r.rpm = int(self._acc.ctypes.data), int(self._rpm.ctypes.data)
        self.loop_addr = ctypes.addressof(self.struct)
        self.rigid_addr = ctypes.addressof(r)
        self._keep: tuple[Any, ...] = ()

    def bind_inner(
        self,
        lead: Any,
        consts: NDArray[np.float64],
        heading: NDArray[np.float64],
        has_disturbance: bool,
    ) -> None:
        """Point the steps at the lead filter ``lead`` (a LeadFilter, or None: off; its
        state advanced in place), the attitude law's ``consts``
        (``AttitudeController.consts``), the unit ``heading`` (n, 3) and the
        disturbance flag, all kept alive here while pointed at."""
        r = self.rigid
        state = None if lead is None else lead.state
        old = self._keep
        # most calls: the same arrays as the last (one identity test each, no tuple)
        if not old or state is not old[1] or heading is not old[3] or consts is not old[2]:
            keep = (lead, state, consts, heading)
            r.lead = int(lead is not None)
            if lead is not None:
                r.lead_gain, r.lead_weight = lead.gain, lead.weight
                r.lead_state = address(lead.state)
            r.att_consts, r.heading = address(consts), address(heading)
            self._keep = keep
        r.has_dist = int(has_disturbance)


class NativeWorld:
    """N bodies of ``urdf`` (plus a ground plane when ``ground``) in a fresh DIRECT server.

    ``consts`` (the wrench's constants), ``rpm_state`` (N, 4) and ``disturbances``
    (N, 3) are read -- and ``rpm_state`` written -- in place at every step: the
    caller must keep these arrays and modify them only in place.
    """

    def __init__(
        self,
        lib: Any,
        n: int,
        *,
        gravity: float,
        dt: float,
        urdf: str,
        starts: NDArray[np.float64],
        ground: bool,
        consts: NDArray[np.float64],
        rpm_state: NDArray[np.float64],
        disturbances: NDArray[np.float64],
        slots: int = 256,
    ) -> None:
        self._lib = lib
        self.n = n
        starts = np.ascontiguousarray(starts, dtype=np.float64)
        options = WORLD_NO_RENDERER | (WORLD_GROUND if ground else 0)
        ptr = lib.sw_world_new(
            n,
            gravity,
            dt,
            urdf.encode(),
            starts.ctypes.data,
            URDF_USE_INERTIA_FROM_FILE,
            options,
        )
        if not ptr:
            raise BackendError(f"pybullet: could not build a world of {n} drones from {urdf}")
        self._ptr: int | None = ptr
        ids = (ctypes.c_int * n)()
        ground_id = lib.sw_world_bodies(ptr, ids)
        self.body_ids = list(ids)
        self.ground_id: int | None = ground_id if ground_id >= 0 else None
        # The C side holds raw pointers to these: keep them alive with the world.
        self._held = (consts, rpm_state, disturbances)
        for arr in self._held:
            if not (arr.dtype == np.float64 and arr.flags.c_contiguous):
                raise BackendError("pybullet: the plant's arrays must be C-contiguous float64")
        self._slots = slots
        self._slot = slots  # no chunk yet: the first read allocates one
        self._views: tuple[list[NDArray[np.float64]], ...] = ()
        self._rot_addrs: list[int] = []
        self._om_addrs: list[int] = []
        self._step = lib.sw_world_step
        self._read = lib.sw_world_read
        self._advance = lib.sw_world_advance

    def _refill(self) -> None:
        """New state chunks: ``slots`` fresh (N, 3), (N, 3), (N, 3, 3), (N, 3) arrays."""
        n, s = self.n, self._slots
        chunks = (
            np.zeros((s, n, 3)),
            np.zeros((s, n, 3)),
            np.zeros((s, n, 3, 3)),
            np.zeros((s, n, 3)),
        )
        consts, rpm, dist = self._held
        self._lib.sw_world_config(
            self._ptr,
            consts.ctypes.data,
            rpm.ctypes.data,
            dist.ctypes.data,
            *(c.ctypes.data for c in chunks),
            s,
        )
        self._views = tuple(list(c) for c in chunks)
        rot0, om0 = int(chunks[2].ctypes.data), int(chunks[3].ctypes.data)
        self._rot_addrs = [rot0 + k * chunks[2].strides[0] for k in range(s)]
        self._om_addrs = [om0 + k * chunks[3].strides[0] for k in range(s)]
        self._chunks = chunks
        self._slot = 0

    def _next_slot(self) -> int:
        if self._ptr is None:
            raise BackendError("pybullet: the world is closed")
        if self._slot >= self._slots:
            self._refill()
        j = self._slot
        self._slot = j + 1
        return j

    def _state(self, t: float, j: int) -> tuple[SwarmState, int, int]:
        p, v, r, o = self._views
        return SwarmState(t, p[j], v[j], None, r[j], o[j]), self._rot_addrs[j], self._om_addrs[j]

    def place(self, i: int, xyz: NDArray[np.float64], yaw: float) -> None:
        """Put body ``i`` at rest at ``xyz`` (m) with heading ``yaw`` (rad)."""
        if self._ptr is None:
            raise BackendError("pybullet: the world is closed")
        pos = np.ascontiguousarray(xyz, dtype=np.float64)
        self._lib.sw_world_place(self._ptr, i, pos.ctypes.data, float(yaw))

    def read(self, t: float) -> tuple[SwarmState, int, int]:
        """The current state at time ``t`` (and the addresses of its rotations and body
        rates)."""
        j = self._next_slot()
        if self._read(self._ptr, j) != 0:
            raise BackendError("pybullet: reading a drone's state failed")
        return self._state(t, j)

    def step(
        self, command_addr: int, has_disturbance: bool, t: float
    ) -> tuple[SwarmState, int, int]:
        """Apply the rotor speeds at ``command_addr`` ((N, 4) rpm) for one period and
        return the state at time ``t`` (with the addresses of :meth:`read`)."""
        j = self._next_slot()
        if self._step(self._ptr, command_addr, has_disturbance, j) != 0:
            raise BackendError("pybullet: reading a drone's state failed")
        return self._state(t, j)

    def advance(self, loop: RigidLoop, steps: int) -> tuple[int, int]:
        """Run up to ``steps`` control periods of ``loop`` (its buffers, fields and
        :meth:`RigidLoop.bind_inner` set) from the last state read; return the steps
        taken (fewer when the avoidance test failed on the next one) and the slot the
        state after them is in (for :meth:`state`; none is used when none was taken)."""
        j = self._next_slot()
        taken = int(self._advance(self._ptr, loop.loop_addr, loop.rigid_addr, steps, j))
        if taken < 0:
            raise BackendError("pybullet: reading a drone's state failed")
        if taken == 0:
            self._slot = j  # the slot is still free
        return taken, j

    def state(self, t: float, j: int) -> tuple[SwarmState, int, int]:
        """The state in slot ``j`` (of :meth:`advance`) at time ``t``, as :meth:`read`."""
        return self._state(t, j)

    def close(self) -> None:
        """Disconnect the server (idempotent)."""
        if self._ptr is not None:
            self._lib.sw_world_free(self._ptr)
            self._ptr = None
