"""Time-optimal variable feedrate along a fixed path under joint and tool-path limits (issue 7).

``plan_variable(path, limits, options)`` returns a :class:`VariablePlan` whose ``law`` is a
feedrate law (``duration``, ``evaluate(t)``) that the interpolators sample like the
constant-feedrate S-curve. Method and references: docs/variable-feedrate.md.
"""

from __future__ import annotations

from nurbsplan.variable.breaks import PathBreaks, path_breaks
from nurbsplan.variable.law import SquaredFeedrateSpline, VariableFeedrateLaw
from nurbsplan.variable.limit_curve import VelocityLimitCurve, velocity_limit_curve
from nurbsplan.variable.limits import VariableLimits, VariableOptions
from nurbsplan.variable.path import PathDerivatives, PathFunction, path_from_samples
from nurbsplan.variable.planner import VariablePlan, plan_variable
from nurbsplan.variable.verify import SampleCheck, WorstRatio, check_law

__all__ = [
    "PathBreaks",
    "PathDerivatives",
    "PathFunction",
    "SampleCheck",
    "SquaredFeedrateSpline",
    "VariableFeedrateLaw",
    "VariableLimits",
    "VariableOptions",
    "VariablePlan",
    "VelocityLimitCurve",
    "WorstRatio",
    "check_law",
    "path_breaks",
    "path_from_samples",
    "plan_variable",
    "velocity_limit_curve",
]
