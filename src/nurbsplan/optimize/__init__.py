"""Optimisers that loop back upstream: a generic generalised pattern search
(:mod:`~nurbsplan.optimize.pattern_search`), the paper's time-optimal constant feedrate
(:mod:`~nurbsplan.optimize.constant`, its one-dimensional scan, bisection and climb in
:mod:`~nurbsplan.optimize.feedrate_search`, trials in :mod:`~nurbsplan.optimize.feasibility` on a
joint-path table from :mod:`~nurbsplan.optimize.path_table`, cheap thanks to the cruise bounds of
:mod:`~nurbsplan.optimize.cruise`) and the joint-aware
(F, A_m, J_m) extension (:mod:`~nurbsplan.optimize.joint_aware`)."""

from __future__ import annotations

from nurbsplan.optimize.constant import (
    ConstantFeedrateResult,
    FeedrateScan,
    Optimality,
    Status,
    optimal_constant_feedrate,
)
from nurbsplan.optimize.feasibility import (
    BindingConstraint,
    FeedrateEvaluation,
    FeedrateProblem,
    feedrate_problem,
)
from nurbsplan.optimize.feedrate_search import Climb
from nurbsplan.optimize.joint_aware import JointAwareResult, optimal_feedrate_and_limits
from nurbsplan.optimize.pattern_search import (
    MESH_RTOL,
    PatternSearchHistory,
    PatternSearchOptions,
    PatternSearchResult,
    StopReason,
    pattern_search,
)

__all__ = [
    "MESH_RTOL",
    "BindingConstraint",
    "Climb",
    "ConstantFeedrateResult",
    "FeedrateEvaluation",
    "FeedrateProblem",
    "FeedrateScan",
    "JointAwareResult",
    "Optimality",
    "PatternSearchHistory",
    "PatternSearchOptions",
    "PatternSearchResult",
    "Status",
    "StopReason",
    "feedrate_problem",
    "optimal_constant_feedrate",
    "optimal_feedrate_and_limits",
    "pattern_search",
]
