"""Position controllers of the continuous layer (MPC, PID) and their shared inner loop.

``make_controller("mpc" | "pid", output=...)`` builds one; ``output="acceleration"``
drives the kinematic point mass, ``output="rpm"`` the PyBullet rigid body through
:mod:`.attitude`. CasADi is imported only when an MPC uses one of its conic plugins
(the default QP solver is DAQP, called directly).

Importing this package loads no NumPy: :data:`CONTROLLERS` and :data:`CONTROL_RATE`
come from :mod:`.catalogue`, every other name is imported from its module on first use.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ...foundation.lazy import lazy_namespace
from ..crazyflie import CrazyflieParams, Effects, FlightLimits, ParameterError
from .catalogue import CONTROL_RATE, CONTROLLERS

if TYPE_CHECKING:
    from .attitude import AttitudeController, AttitudeGains, Mixer, desired_attitude
    from .base import Controller, Output
    from .inner_model import PlantResponse
    from .mpc import MPCConfig, MPCController, MPCSolveResult
    from .pid import PIDController, PIDGains
    from .state import Setpoints, SwarmState, as_setpoints

__all__ = [
    "CONTROL_RATE",
    "Controller",
    "Output",
    "SwarmState",
    "Setpoints",
    "as_setpoints",
    "AttitudeGains",
    "AttitudeController",
    "Mixer",
    "desired_attitude",
    "MPCConfig",
    "MPCController",
    "MPCSolveResult",
    "PIDGains",
    "PIDController",
    "CONTROLLERS",
    "make_controller",
]

#: Name -> the module that defines it, imported on first access.
_LAZY: dict[str, str] = {
    "Controller": ".base",
    "Output": ".base",
    "SwarmState": ".state",
    "Setpoints": ".state",
    "as_setpoints": ".state",
    "AttitudeGains": ".attitude",
    "AttitudeController": ".attitude",
    "Mixer": ".attitude",
    "desired_attitude": ".attitude",
    "MPCConfig": ".mpc",
    "MPCController": ".mpc",
    "MPCSolveResult": ".mpc",
    "PIDGains": ".pid",
    "PIDController": ".pid",
}


__getattr__, __dir__ = lazy_namespace(__name__, _LAZY, __all__)


def make_controller(
    name: str,
    *,
    output: Output = "acceleration",
    params: CrazyflieParams | None = None,
    limits: FlightLimits | None = None,
    mpc: MPCConfig | None = None,
    pid: PIDGains | None = None,
    attitude_gains: AttitudeGains | None = None,
    dt: float = 1.0 / CONTROL_RATE,
    plant_effects: Effects | None = None,
    plant_response: PlantResponse | None = None,
) -> Controller:
    """Build the controller called ``name`` (``mpc`` or ``pid``).

    ``plant_effects``: the aerodynamic effects the plant models, for the MPC's
    prediction model (it includes the drag the plant applies); ``plant_response``: how
    an acceleration plant realises a command (the twin's lag and drag), likewise."""
    common: dict[str, Any] = {
        "output": output,
        "params": params,
        "limits": limits,
        "attitude_gains": attitude_gains,
        "dt": dt,
    }
    if name == "mpc":
        from .mpc import MPCController

        return MPCController(
            mpc, plant_effects=plant_effects, plant_response=plant_response, **common
        )
    if name == "pid":
        from .pid import PIDController

        return PIDController(pid, **common)
    raise ParameterError(f"controller={name!r} is not one of {', '.join(CONTROLLERS)}")
