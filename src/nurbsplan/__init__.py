"""nurbsplan: time-optimal, acceleration- and jerk-limited trajectories for 6-axis machining
robots along NURBS tool paths, checked sample by sample.

The data flow is one-way: curve -> arc length -> feedrate profile -> Cartesian trajectory ->
(IK) joint trajectory -> limit report -> simulation. SI units (m, s, rad) inside the library.
"""

from __future__ import annotations

from nurbsplan.errors import (
    InfeasibleError,
    InvalidInputError,
    JointLimitError,
    NurbsplanError,
    SingularityError,
    UnreachableError,
)

__version__ = "0.1.0"

__all__ = [
    "InfeasibleError",
    "InvalidInputError",
    "JointLimitError",
    "NurbsplanError",
    "SingularityError",
    "UnreachableError",
    "__version__",
]
