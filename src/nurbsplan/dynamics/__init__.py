"""Robot dynamics (Pinocchio), the paper's PID computed-torque loop and tracking errors.

- :mod:`~nurbsplan.dynamics.model`: frozen plant/controller descriptions (scaling, payload,
  friction) and the Pinocchio model they build;
- :mod:`~nurbsplan.dynamics.rigid_body`: M(q) (CRBA), N(q, qd) (RNEA), ABA, energies;
- :mod:`~nurbsplan.dynamics.controller`: Eq. 3 gains, ideal error dynamics, the transient rule;
- :mod:`~nurbsplan.dynamics.simulate`: the sampled closed loop (ZOH + RK4);
- :mod:`~nurbsplan.dynamics.kinematics`: TCP forward kinematics and the offset start pose;
- :mod:`~nurbsplan.dynamics.contour`: contour error against the desired curve.
"""

from __future__ import annotations

from nurbsplan.dynamics.contour import ContourReport, ContourTracking, contour_report, track_contour
from nurbsplan.dynamics.controller import PidGains
from nurbsplan.dynamics.model import DynamicsModel, JointFriction, Payload, build_pinocchio_model
from nurbsplan.dynamics.rigid_body import (
    Dynamics,
    dynamics,
    forward_dynamics,
    gravity_torque,
    inertia_ratios,
    inverse_dynamics,
    kinetic_energy,
    mass_matrix,
    nonlinear_effects,
    potential_energy,
)
from nurbsplan.dynamics.simulate import SimulationOptions, SimulationResult, simulate

__all__ = [
    "ContourReport",
    "ContourTracking",
    "Dynamics",
    "DynamicsModel",
    "JointFriction",
    "Payload",
    "PidGains",
    "SimulationOptions",
    "SimulationResult",
    "build_pinocchio_model",
    "contour_report",
    "dynamics",
    "forward_dynamics",
    "gravity_torque",
    "inertia_ratios",
    "inverse_dynamics",
    "kinetic_energy",
    "mass_matrix",
    "nonlinear_effects",
    "potential_energy",
    "simulate",
    "track_contour",
]
