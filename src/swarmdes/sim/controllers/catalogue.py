"""What the controllers package offers, without loading NumPy: the controller names
and the control rate every backend steps at.

Scenario specs and the command line validate against these, so they live apart from
the controllers themselves (which need NumPy, and DAQP or CasADi for the MPC).
"""

from __future__ import annotations

__all__ = ["CONTROLLERS", "CONTROL_RATE"]

#: The position controllers :func:`swarmdes.sim.controllers.make_controller` builds.
CONTROLLERS: tuple[str, ...] = ("mpc", "pid")

#: Control (and physics) rate of the paper: Delta t = 1/240 s ("A Case Study in Recovery
#: of Drones using Discrete-Event Systems", Burns et al., arXiv 2604.21740, Sec. IV-C).
CONTROL_RATE = 240.0
