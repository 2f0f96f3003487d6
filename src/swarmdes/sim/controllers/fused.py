"""The inner loop fused into one compiled call: acceleration -> attitude PD -> mixer -> rpm.

:meth:`AttitudeController.rpm <swarmdes.sim.controllers.attitude.AttitudeController.rpm>`
builds the same law from some forty NumPy calls on (N, 3) arrays; at the loop's sizes
each call costs its dispatch, not its arithmetic. :func:`fused_kernel` returns that law
as one C loop over the drones (:mod:`swarmdes.sim.native_rigid`, compiled by gcc at
run time and cached; about a millisecond to load in a new process), or None where the
compiled path is off (``SWARMDES_NATIVE=0``, no gcc), and the NumPy path runs.
:func:`plant_kernel` does the same for the PyBullet plant's rotor wrench (motor lag,
ground effect, drag, downwash, disturbance). Both paths compute the same numbers to
rounding (tests/sim/test_fused.py, tests/sim/test_native_rigid.py).

The wrappers returned here take NumPy arrays and ask NumPy for their addresses at every
call (about a microsecond each); the 240 Hz loops bind their buffers once instead
(:class:`~swarmdes.sim.native_rigid.SlotPool`).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

from ...foundation.extras import missing_extra
from ...foundation.native_build import array_address

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover - exercised by monkeypatched imports
    raise missing_extra("numpy", "sim") from _exc

__all__ = ["fused_kernel", "plant_kernel", "address"]


def address(arr: Any, name: str = "array") -> int:
    """The data address of ``arr``, a C-contiguous float64 array (a kernel reads it in
    place; a copy would lose what it writes)."""
    return array_address(arr, name, "float64")


def _in(arr: Any) -> Any:
    """An input array as the kernels read it: C-contiguous float64 (copied if not)."""
    return np.ascontiguousarray(arr, dtype=np.float64)


@functools.lru_cache(maxsize=1)
def fused_kernel() -> Callable[..., None] | None:
    """The compiled inner loop ``(acc, heading, rot, omega, out, consts) -> None`` writing
    rpm (N, 4) into ``out``, or None where the compiled path is off.

    ``consts``: :data:`~swarmdes.sim.native_rigid.ATTITUDE_CONSTS` then the mixer's
    ``inverse_t`` (4, 4) row by row (``AttitudeController.consts``).
    """
    from ..native_rigid import library

    lib = library()
    if lib is None:
        return None
    fn = lib.sw_attitude

    def kernel(acc: Any, heading: Any, rot: Any, omega: Any, out: Any, consts: Any) -> None:
        a, h, r, w, c = _in(acc), _in(heading), _in(rot), _in(omega), _in(consts)
        n = a.shape[0]
        if h.shape != (n, 3) or r.shape != (n, 3, 3) or w.shape != (n, 3) or c.size != 32:
            raise ValueError(f"inner loop kernel: inconsistent shapes for {n} drones")
        if out.shape != (n, 4):
            raise ValueError(f"out has shape {out.shape}, expected ({n}, 4)")
        fn(n, address(c), address(h), address(r), address(w), address(a), address(out, "out"))

    return kernel


@functools.lru_cache(maxsize=1)
def plant_kernel() -> Callable[..., None] | None:
    """The compiled rotor wrench of the PyBullet plant ``(command, rpm_state, positions,
    velocities, rot, disturbances, has_disturbance, consts, force, torque) -> None``
    (world-frame force and torque per drone written into ``force``, ``torque``; the
    motor state ``rpm_state`` advanced in place), or None where the compiled path is off.

    ``consts``: :data:`~swarmdes.sim.native_rigid.WRENCH_CONSTS` then the rotors' x, y
    and km * spin (``PyBulletBackend.wrench_consts``).
    """
    from ..native_rigid import library

    lib = library()
    if lib is None:
        return None
    fn = lib.sw_wrench

    def kernel(
        command: Any,
        rpm_state: Any,
        positions: Any,
        velocities: Any,
        rot: Any,
        disturbances: Any,
        has_disturbance: bool,
        consts: Any,
        force: Any,
        torque: Any,
    ) -> None:
        u, p, v, r, d, c = (
            _in(x) for x in (command, positions, velocities, rot, disturbances, consts)
        )
        n = u.shape[0]
        for name, arr, shape in (
            ("command", u, (n, 4)),
            ("rpm_state", rpm_state, (n, 4)),
            ("positions", p, (n, 3)),
            ("velocities", v, (n, 3)),
            ("rot", r, (n, 3, 3)),
            ("disturbances", d, (n, 3)),
            ("force", force, (n, 3)),
            ("torque", torque, (n, 3)),
        ):
            if arr.shape != shape:
                raise ValueError(f"{name} has shape {arr.shape}, expected {shape}")
        fn(
            n,
            address(c),
            address(u),
            address(rpm_state, "rpm_state"),
            address(p),
            address(v),
            address(r),
            address(d),
            int(bool(has_disturbance)),
            address(force, "force"),
            address(torque, "torque"),
        )

    return kernel
