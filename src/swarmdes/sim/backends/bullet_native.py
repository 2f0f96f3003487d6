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

Headless only (a ``DIRECT`` server): the GUI goes through the Python module.
"""

from __future__ import annotations

import ctypes
import functools
import importlib.util
from typing import TYPE_CHECKING, Any

from ...foundation.extras import missing_extra
from ..controllers.state import SwarmState
from ..native_rigid import WORLD_GROUND, WORLD_NO_RENDERER, bind_pybullet, library
from .base import BackendError

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover - exercised by monkeypatched imports
    raise missing_extra("numpy", "sim") from _exc

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = ["NativeWorld", "native_library"]

#: PyBullet's ``URDF_USE_INERTIA_FROM_FILE`` (SharedMemoryPublic.h of bullet3).
URDF_USE_INERTIA_FROM_FILE = 2


@functools.lru_cache(maxsize=1)
def native_library() -> Any:
    """The compiled library bound to PyBullet's C API, or None (no compiled path, PyBullet
    not installed, or its module lacks one of the functions: use the Python module)."""
    lib = library()
    if lib is None:
        return None
    spec = importlib.util.find_spec("pybullet")
    if spec is None or spec.origin is None:
        return None
    return lib if bind_pybullet(lib, spec.origin) else None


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

    def close(self) -> None:
        """Disconnect the server (idempotent)."""
        if self._ptr is not None:
            self._lib.sw_world_free(self._ptr)
            self._ptr = None
