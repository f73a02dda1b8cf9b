"""The constant-feedrate safeguard: the paper's S-curve as a plan the planner must beat.

The constant-feedrate optimum (one feedrate ``F`` with the tangential ``A_m``, ``J_m`` over the
whole path: the paper's plan, :mod:`nurbsplan.optimize`) is itself a feasible feedrate law
whenever it exists. The variable plan is normally far faster; where it might not be (or where
it has no plan at all), the planner searches the fastest constant S-curve that passes its own
sample check and returns whichever is faster. So a variable plan is never slower than the
constant optimum found by the same check.

1. :func:`constant_feedrate_estimate`: an S-curve cruises at ``F`` on ``[d(F), L - d(F)]``
   (``d`` the distance of the jerk-limited ramp from rest to ``F``) with ``sdd = sddd = 0``,
   where every pointwise speed bound of the velocity-limit curve must hold. So
   ``F* <= F_est = sup {F <= F_max : F <= min of the curve over [d(F), L - d(F)]}``, up to the
   samples missing the curve's minimum (a fraction of a per cent). The planner compares its
   plan with the S-curve at ``F_est`` (``BASELINE_TRIGGER``) before it searches.
2. :func:`constant_baseline`: from ``F_est``, secant steps on ``log(ratio)`` against
   ``log(F)`` (the worst ratio grows like ``F^p``, ``p`` from 1 for a velocity limit to 3 for
   a jerk limit) inside a bracket ``[feasible, infeasible]``, down to ``F_min`` (the plan
   to beat: a slower S-curve is of no use); it returns the fastest S-curve that passes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nurbsplan.variable.caps import SegmentPlanner, velocity_change
from nurbsplan.variable.limit_curve import VelocityLimitCurve
from nurbsplan.variable.limits import VariableLimits, VariableOptions
from nurbsplan.variable.path import PathFunction
from nurbsplan.variable.verify import LawLike, SampleCheck, check_law

#: The planner searches the constant baseline only if its own plan takes longer than this
#: fraction of the S-curve at the estimate ``F_est`` (which is at most a fraction of a per
#: cent faster than the true constant optimum), or has no feasible plan.
BASELINE_TRIGGER = 0.9
#: Relative bracket width ``(F_infeasible - F_feasible) / F_feasible`` at which the search
#: stops: the S-curve's duration is then within about this of the constant optimum's.
BASELINE_FTOL = 1e-7
#: Sample checks the search may spend.
BASELINE_STEPS = 16


@dataclass(frozen=True, eq=False)
class ConstantBaseline:
    """The fastest constant-feedrate S-curve found that passes the sample check."""

    feedrate: float
    law: LawLike
    check: SampleCheck
    checks: int


def constant_feedrate_estimate(
    curve: VelocityLimitCurve, length: float, limits: VariableLimits
) -> float:
    """``F_est`` (m/s) of the module notes, from the velocity-limit curve (no margin)."""
    limit = curve.limit
    edge = np.minimum(curve.s, length - curve.s)  # distance to the nearer end
    order = np.argsort(-edge)
    # lowest bound over the points at least edge[order[k]] from both ends
    inner_min = np.minimum.accumulate(limit[order])
    candidates = np.unique(np.concatenate([limit[np.isfinite(limit)], [limits.feedrate]]))
    candidates = candidates[(candidates > 0.0) & (candidates <= limits.feedrate)]
    ramp = velocity_change(0.0, candidates, limits.acceleration, limits.jerk)[1]
    # points with edge >= ramp: the first len(...) entries of `order`
    count = np.searchsorted(-edge[order], -ramp, side="right")
    cruise_min = np.where(count > 0, inner_min[np.maximum(count - 1, 0)], np.inf)
    ok = candidates <= cruise_min
    return float(np.max(candidates[ok])) if np.any(ok) else float(np.min(candidates))


def constant_baseline(
    path: PathFunction,
    limits: VariableLimits,
    options: VariableOptions,
    segment: SegmentPlanner,
    f_start: float,
    f_min: float,
) -> ConstantBaseline | None:
    """The fastest S-curve ``(F, A_m, J_m)`` with ``f_min < F <= F_max`` that passes the check.

    Starts at ``f_start`` (m/s; e.g. :func:`constant_feedrate_estimate`). Returns None if none
    is found: the rest jerk ``|q'| J_m`` breaks a joint's jerk limit at an end of the path (no
    S-curve from rest works), or every S-curve tried above ``f_min`` fails.
    """
    L = path.length
    ends = path.evaluate(np.array([0.0, L]))
    rest = np.max(np.abs(ends.q_s) * limits.jerk / limits.joint_jerk)
    if rest > 1.0 + options.tolerance or f_min >= limits.feedrate:
        return None
    lo, hi = f_min, np.inf  # largest feasible F (or f_min), smallest infeasible
    best: ConstantBaseline | None = None
    F = float(np.clip(f_start, np.nextafter(f_min, np.inf), limits.feedrate))
    prev: tuple[float, float] | None = None
    for k in range(BASELINE_STEPS):
        law = segment(L, F, limits.acceleration, limits.jerk, 0.0, 0.0)
        check = check_law(law, path, limits, options.period, options.tolerance)
        r = check.max_ratio
        if check.passed:
            lo = F
            best = ConstantBaseline(F, law, check, k + 1)
            if F >= limits.feedrate:
                break
        else:
            hi = F
        if np.isfinite(hi) and hi - lo <= BASELINE_FTOL * max(lo, f_min):
            break
        p = 3.0
        if prev is not None and prev[0] != F and prev[1] > 0.0 and r > 0.0:
            p = float(np.clip(np.log(r / prev[1]) / np.log(F / prev[0]), 1.0, 3.0))
        prev = (F, r)
        guess = F * r ** (-1.0 / p) if r > 0.0 else 2.0 * F
        hi_eff = hi if np.isfinite(hi) else limits.feedrate * (1.0 + 1e-12)
        if not (lo < guess < hi_eff):
            guess = 0.5 * (lo + hi_eff)
        F = float(min(guess, limits.feedrate))
    return best
