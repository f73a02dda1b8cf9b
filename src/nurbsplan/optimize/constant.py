"""The paper's time-optimal constant feedrate, by pattern search, checked by the problem's
structure; and the joint-aware extension that searches (F, A_m, J_m) together.

Problem (paper, Eq. 2 and the text around it): choose the S-curve's feedrate ``F`` to minimise
the machining time ``T(F)`` subject to every joint's ``|qd|, |qdd|, |qddd|`` limit at every
1 kHz sample, the path's ``A_m`` and ``J_m`` fixed. ``T`` decreases with ``F`` (until the
S-curve can no longer reach ``F`` on the path, where it is flat), so the optimum is the largest
feasible ``F``; feasibility itself need not be monotone in ``F``.

Method:

1. **Pattern search, as the paper** (:func:`nurbsplan.optimize.pattern_search.pattern_search`)
   over ``log F`` in the user's box, objective ``T(F)`` (closed form, cheap), constraint
   ``max ratio - 1 <= 0`` (one 1 kHz trajectory and limit check per constraint evaluation),
   extreme barrier, phase-one search from an infeasible start. Searching ``log F`` makes the
   relative mesh tolerance a relative feedrate tolerance.
2. **Structure check and polish**: a geometric scan of the box (feasibility map; says whether
   the feasible set looks like an interval) and a bisection between the largest feasible scan
   point and the next one, to :data:`BISECTION_RTOL`. The reported optimum is the larger of the
   two feasible answers; both are reported.
3. **Verification**: the limit ratio at ``F*`` (<= 1) and at ``F* (1 + ABOVE_RTOL)`` (> 1 when
   the optimum is a limit, not the box bound).

The (F, A_m, J_m) extension is :mod:`nurbsplan.optimize.joint_aware`.

Infeasibility: the feedrate-independent rest-jerk bound
(:func:`nurbsplan.optimize.feasibility.rest_jerk_bound`) and the least-violating plan found are
both reported; an infeasible problem never yields a feedrate.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from nurbsplan.errors import InfeasibleError, InvalidInputError
from nurbsplan.optimize.feasibility import BindingConstraint, FeedrateEvaluation, FeedrateProblem
from nurbsplan.optimize.pattern_search import (
    MESH_RTOL,
    PatternSearchOptions,
    PatternSearchResult,
    pattern_search,
)

PAPER_ACCELERATION = 0.5
"""The paper's A_m = 500 mm/s^2, in m/s^2."""

PAPER_JERK = 20.0
"""The paper's J_m = 20000 mm/s^3, in m/s^3."""

PAPER_FEEDRATE = 0.089035
"""The paper's optimum F = 89.035 mm/s (star, KR 16, unknown placement), in m/s."""

FEEDRATE_BOUNDS = (0.01, 1.0)
"""Default search box for F (m/s): 10 to 1000 mm/s. The lower end bounds the cost of one trial
(samples = L / (F T)); the upper end is beyond the speed the star's S-curve can reach."""

INITIAL_FEEDRATE = 0.05
"""Default start of the pattern search (m/s), as the paper's search "starts with an initial
value for F"."""

ABOVE_RTOL = 1e-3
"""The "just above the optimum" check is at F* (1 + ABOVE_RTOL)."""

BISECTION_RTOL = 1e-7
"""The bisection stops when its bracket is narrower than this fraction of F."""

SCAN_POINTS = 24
"""Feedrates in the geometric scan of the box (the structure check)."""

__all__ = [
    "ABOVE_RTOL",
    "BISECTION_RTOL",
    "FEEDRATE_BOUNDS",
    "INITIAL_FEEDRATE",
    "PAPER_ACCELERATION",
    "PAPER_FEEDRATE",
    "PAPER_JERK",
    "SCAN_POINTS",
    "ConstantFeedrateResult",
    "FeedrateScan",
    "Status",
    "optimal_constant_feedrate",
]


class Status(StrEnum):
    """Outcome of an optimisation."""

    OPTIMAL = "optimal"
    INFEASIBLE = "infeasible"


@dataclass(frozen=True)
class FeedrateScan:
    """Geometric scan of the feedrate box and the bisection on its last feasibility boundary.

    Attributes
    ----------
    feedrates : ndarray, shape (k,)
        Scanned F (m/s), increasing.
    max_ratio : ndarray, shape (k,)
        Largest limit ratio at each (feasible iff <= 1).
    feasible_intervals : int
        Runs of consecutive feasible scan points (1 for an interval-shaped feasible set; > 1
        shows feasibility is not monotone in F).
    bisection_feedrate : float
        Largest feasible F found by bisection (m/s); NaN when no scan point is feasible.
    bisection_evaluations : int
        Trials spent by the bisection.
    """

    feedrates: np.ndarray
    max_ratio: np.ndarray
    feasible_intervals: int
    bisection_feedrate: float
    bisection_evaluations: int


@dataclass(frozen=True)
class ConstantFeedrateResult:
    """The paper's optimum: the constant feedrate that minimises machining time within limits.

    Attributes
    ----------
    status : Status
        ``OPTIMAL`` or ``INFEASIBLE``.
    feedrate : float
        F* (m/s); NaN when infeasible (never an infeasible F).
    duration : float
        Machining time at F* (s); NaN when infeasible.
    acceleration, jerk : float
        The fixed A_m (m/s^2) and J_m (m/s^3).
    pattern_search_feedrate : float
        The pattern search's own answer (m/s; NaN if it found no feasible F).
    bisection_feedrate : float
        The structure check's answer (m/s; NaN if the scan found no feasible F).
    iterations, evaluations, constraint_evaluations : int
        Pattern-search polls, objective evaluations and trajectory checks.
    binding : BindingConstraint
        Worst constraint at F* (optimal) or at the least-violating F found (infeasible).
    ratio_at_optimum : float
        Largest ratio at F* (<= 1); the least ratio found when infeasible.
    above : FeedrateEvaluation | None
        The trial at F* (1 + ABOVE_RTOL) (its ratio > 1 unless F* is the box's upper bound);
        None when infeasible.
    least_violating_feedrate : float
        F with the smallest largest ratio among all trials (m/s).
    rest_jerk_bound : BindingConstraint
        The feedrate-independent lower bound on the jerk ratio (> 1 proves infeasibility).
    scan : FeedrateScan
        The structure check.
    search : PatternSearchResult
        The raw pattern-search result (over log F).
    message : str
        One paragraph for people: the answer, or why there is none.
    """

    status: Status
    feedrate: float
    duration: float
    acceleration: float
    jerk: float
    pattern_search_feedrate: float
    bisection_feedrate: float
    iterations: int
    evaluations: int
    constraint_evaluations: int
    binding: BindingConstraint
    ratio_at_optimum: float
    above: FeedrateEvaluation | None
    least_violating_feedrate: float
    rest_jerk_bound: BindingConstraint
    scan: FeedrateScan = field(repr=False)
    search: PatternSearchResult = field(repr=False)
    message: str = ""

    @property
    def feasible(self) -> bool:
        """Whether an optimum exists."""
        return self.status is Status.OPTIMAL

    def require(self) -> float:
        """F* (m/s), or raise :class:`InfeasibleError` with :attr:`message`."""
        if not self.feasible:
            raise InfeasibleError(self.message)
        return self.feedrate


def _check_bounds(name: str, bounds: tuple[float, float]) -> tuple[float, float]:
    lo, hi = float(bounds[0]), float(bounds[1])
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
        raise InvalidInputError(f"{name} is ({lo!r}, {hi!r}); expected 0 < lower < upper, finite")
    return lo, hi


class _Trials:
    """Memo of trials by (F, A, J), so the search, scan and checks never repeat one."""

    def __init__(self, problem: FeedrateProblem) -> None:
        self.problem = problem
        self.cache: dict[tuple[float, float, float], FeedrateEvaluation] = {}

    def __call__(self, f: float, a: float, j: float) -> FeedrateEvaluation:
        key = (float(f), float(a), float(j))
        if key not in self.cache:
            self.cache[key] = self.problem.evaluate(*key)
        return self.cache[key]

    def least(self) -> FeedrateEvaluation:
        return min(self.cache.values(), key=lambda e: e.binding.ratio)


def _scan(trials: _Trials, lo: float, hi: float, a: float, j: float, rtol: float) -> FeedrateScan:
    feedrates = np.geomspace(lo, hi, SCAN_POINTS)
    ratios = np.array([trials(f, a, j).binding.ratio for f in feedrates])
    ok = ratios <= 1.0
    intervals = int(np.count_nonzero(ok[1:] & ~ok[:-1]) + (1 if ok[0] else 0))
    if not ok.any():
        return FeedrateScan(feedrates, ratios, 0, float("nan"), 0)
    k = int(np.flatnonzero(ok)[-1])
    if k == feedrates.size - 1:
        return FeedrateScan(feedrates, ratios, intervals, float(hi), 0)
    good, bad, n = float(feedrates[k]), float(feedrates[k + 1]), 0
    while bad - good > rtol * good:
        mid = float(np.sqrt(good * bad))
        n += 1
        if trials(mid, a, j).feasible:
            good = mid
        else:
            bad = mid
    return FeedrateScan(feedrates, ratios, intervals, good, n)


def _infeasible_message(
    least: FeedrateEvaluation, bound: BindingConstraint, what: str, lo: float, hi: float
) -> str:
    text = (
        f"no {what} in [{lo * 1e3:.6g}, {hi * 1e3:.6g}] mm/s satisfies the limits: the least "
        f"violation found is {least.binding.describe()} at F = {least.feedrate * 1e3:.6g} mm/s."
    )
    if bound.ratio > 1.0:
        text += (
            f" Proof for every feedrate: an S-curve starts and ends at rest with jerk "
            f"J_m = {least.jerk * 1e3:.6g} mm/s^3, where the joint jerk is q'(s) J_m; "
            f"{bound.describe()} whatever F is. Lower J_m or move the path."
        )
    return text


def optimal_constant_feedrate(
    problem: FeedrateProblem,
    acceleration: float = PAPER_ACCELERATION,
    jerk: float = PAPER_JERK,
    bounds: tuple[float, float] = FEEDRATE_BOUNDS,
    initial: float = INITIAL_FEEDRATE,
    options: PatternSearchOptions | None = None,
) -> ConstantFeedrateResult:
    """The time-optimal constant feedrate of the paper, by pattern search plus structure check.

    Parameters
    ----------
    problem : FeedrateProblem
        The tabulated joint path, limits and sampling period
        (:func:`nurbsplan.optimize.feasibility.feedrate_problem`).
    acceleration, jerk : float
        A_m (m/s^2) and J_m (m/s^3) of the S-curve, > 0 (default: the paper's).
    bounds : (float, float)
        Search box for F (m/s), ``0 < lower < upper``.
    initial : float
        Start of the pattern search (m/s), clipped into the box.
    options : PatternSearchOptions, optional
        Mesh options (defaults: :class:`PatternSearchOptions`, relative mesh tolerance
        :data:`~nurbsplan.optimize.pattern_search.MESH_RTOL` of the log-F box).

    Returns
    -------
    ConstantFeedrateResult
        Always returned; ``status`` says whether an optimum exists.

    Raises
    ------
    InvalidInputError
        Non-positive or non-finite limits or bounds.
    """
    lo, hi = _check_bounds("bounds", bounds)
    for name, value in (("acceleration", acceleration), ("jerk", jerk)):
        if not (np.isfinite(value) and value > 0):
            raise InvalidInputError(f"{name} is {value!r}; expected a finite value > 0")
    trials = _Trials(problem)
    x0 = np.log(np.clip(float(initial), lo, hi))
    search = pattern_search(
        lambda x: problem.duration(float(np.exp(x[0])), acceleration, jerk),
        [x0],
        [np.log(lo)],
        [np.log(hi)],
        constraints=lambda x: trials(float(np.exp(x[0])), acceleration, jerk).binding.ratio - 1,
        options=options,
    )
    f_ps = float(np.exp(search.x[0])) if search.feasible else float("nan")
    mesh = options.mesh_tolerance if options is not None else MESH_RTOL
    scan = _scan(trials, lo, hi, acceleration, jerk, min(BISECTION_RTOL, mesh))
    bound = problem.rest_jerk_bound(jerk)
    candidates = [f for f in (f_ps, scan.bisection_feedrate) if np.isfinite(f)]
    if not candidates:
        least = trials.least()
        return ConstantFeedrateResult(
            status=Status.INFEASIBLE,
            feedrate=float("nan"),
            duration=float("nan"),
            acceleration=acceleration,
            jerk=jerk,
            pattern_search_feedrate=f_ps,
            bisection_feedrate=scan.bisection_feedrate,
            iterations=search.iterations,
            evaluations=search.evaluations,
            constraint_evaluations=search.constraint_evaluations,
            binding=least.binding,
            ratio_at_optimum=least.binding.ratio,
            above=None,
            least_violating_feedrate=least.feedrate,
            rest_jerk_bound=bound,
            scan=scan,
            search=search,
            message=_infeasible_message(least, bound, "constant feedrate", lo, hi),
        )
    best = trials(max(candidates), acceleration, jerk)
    above = trials(best.feedrate * (1.0 + ABOVE_RTOL), acceleration, jerk)
    least = trials.least()
    note = ""
    if scan.feasible_intervals > 1:
        note = (
            f" Feasibility is not monotone in F: the scan found {scan.feasible_intervals} "
            "separate feasible ranges."
        )
    if best.feedrate >= hi:
        note += " F* is the upper bound of the box: widen it to look further."
    message = (
        f"F* = {best.feedrate * 1e3:.6g} mm/s, machining time {best.duration:.6g} s; binding: "
        f"{best.binding.describe()}; at F* (1 + {ABOVE_RTOL:g}): {above.binding.describe()}."
        f" Pattern search {f_ps * 1e3:.6g} mm/s, bisection "
        f"{scan.bisection_feedrate * 1e3:.6g} mm/s.{note}"
    )
    return ConstantFeedrateResult(
        status=Status.OPTIMAL,
        feedrate=best.feedrate,
        duration=best.duration,
        acceleration=acceleration,
        jerk=jerk,
        pattern_search_feedrate=f_ps,
        bisection_feedrate=scan.bisection_feedrate,
        iterations=search.iterations,
        evaluations=search.evaluations,
        constraint_evaluations=search.constraint_evaluations,
        binding=best.binding,
        ratio_at_optimum=best.binding.ratio,
        above=above,
        least_violating_feedrate=least.feedrate,
        rest_jerk_bound=bound,
        scan=scan,
        search=search,
        message=message,
    )
