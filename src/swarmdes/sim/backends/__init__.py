"""Simulation backends: ``kinematic`` (NumPy point masses), ``pybullet`` (rigid bodies)
and ``twin`` (point masses that realise commands as the rigid body does).

``make_backend(name, n_drones, controller="mpc", **options)`` imports the backend's
module only when it is asked for, so choosing ``kinematic`` never loads PyBullet.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from ..crazyflie import ParameterError

if TYPE_CHECKING:
    from ..controllers import Controller
    from .base import Backend

__all__ = ["BACKENDS", "make_backend"]

#: Backend name -> (module, class), imported lazily.
BACKENDS: dict[str, tuple[str, str]] = {
    "kinematic": (".kinematic", "KinematicBackend"),
    "pybullet": (".pybullet_backend", "PyBulletBackend"),
    "twin": (".kinematic", "TwinBackend"),
}


def make_backend(
    name: str, n_drones: int, controller: Controller | str = "mpc", **options: Any
) -> Backend:
    """Build backend ``name`` for ``n_drones`` drones flown by ``controller``.

    ``options`` go to the backend class: ``params``, ``limits``, ``mpc``, ``pid``,
    ``attitude_gains``, ``dt``; for ``pybullet`` also ``gui``, ``ground``, ``urdf_dir``.
    """
    try:
        module_name, class_name = BACKENDS[name]
    except KeyError:
        raise ParameterError(
            f"backend={name!r} is not one of {', '.join(sorted(BACKENDS))}"
        ) from None
    module = importlib.import_module(module_name, __name__)
    cls = getattr(module, class_name)
    backend: Backend = cls(n_drones, controller, **options)
    return backend
