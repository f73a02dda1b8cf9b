"""Optimisers that loop back upstream: a generic generalised pattern search and the paper's
time-optimal constant feedrate (with the joint-aware (F, A_m, J_m) extension)."""

from __future__ import annotations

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
    "PatternSearchHistory",
    "PatternSearchOptions",
    "PatternSearchResult",
    "StopReason",
    "pattern_search",
]
