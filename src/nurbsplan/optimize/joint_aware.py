"""Extension beyond the paper: the pattern search over (F, A_m, J_m) together, within user bounds.

The paper fixes the path's A_m and J_m and searches F alone. Where the S-curve's rest jerk
``|q'(0)| J_m`` breaks a joint's jerk limit, no F can help, but a lower J_m can; and where F alone
is feasible, trading A_m or J_m can shorten the plan further. The same machining-time objective,
the same limit check and the same pattern search, in ``(log F, log A_m, log J_m)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from nurbsplan.optimize.constant import (
    FEEDRATE_BOUNDS,
    INITIAL_FEEDRATE,
    PAPER_ACCELERATION,
    PAPER_JERK,
    Status,
    _check_bounds,
    _infeasible_message,
    _Trials,
)
from nurbsplan.optimize.feasibility import BindingConstraint, FeedrateEvaluation, FeedrateProblem
from nurbsplan.optimize.pattern_search import (
    PatternSearchOptions,
    PatternSearchResult,
    pattern_search,
)

__all__ = ["JointAwareResult", "optimal_feedrate_and_limits"]


@dataclass(frozen=True)
class JointAwareResult:
    """The extension: (F, A_m, J_m) searched together within user bounds.

    Attributes
    ----------
    status : Status
    feedrate, acceleration, jerk : float
        The optimum (m/s, m/s^2, m/s^3); NaN when infeasible.
    duration : float
        Machining time (s); NaN when infeasible.
    binding : BindingConstraint
        Worst constraint at the optimum (or at the least-violating point).
    ratio_at_optimum : float
        Largest ratio there.
    iterations, evaluations, constraint_evaluations : int
    search : PatternSearchResult
        The raw result (over log F, log A, log J).
    message : str
    """

    status: Status
    feedrate: float
    acceleration: float
    jerk: float
    duration: float
    binding: BindingConstraint
    ratio_at_optimum: float
    iterations: int
    evaluations: int
    constraint_evaluations: int
    search: PatternSearchResult = field(repr=False)
    message: str = ""

    @property
    def feasible(self) -> bool:
        """Whether an optimum exists."""
        return self.status is Status.OPTIMAL


def optimal_feedrate_and_limits(
    problem: FeedrateProblem,
    feedrate_bounds: tuple[float, float] = FEEDRATE_BOUNDS,
    acceleration_bounds: tuple[float, float] = (0.05, PAPER_ACCELERATION),
    jerk_bounds: tuple[float, float] = (0.1, PAPER_JERK),
    initial: tuple[float, float, float] | None = None,
    options: PatternSearchOptions | None = None,
) -> JointAwareResult:
    """Extension: the pattern search over (F, A_m, J_m) together, within user bounds.

    Lowering J_m is what rescues placements where the rest-jerk bound ``|q'(0)| J_m`` breaks a
    joint's jerk limit at every F, and lowering A_m or J_m can let F rise; the search minimises
    the same machining time under the same limit check, in ``(log F, log A, log J)``.

    Parameters
    ----------
    problem : FeedrateProblem
    feedrate_bounds, acceleration_bounds, jerk_bounds : (float, float)
        Boxes for F (m/s), A_m (m/s^2), J_m (m/s^3); each ``0 < lower < upper``. The defaults
        cap A_m and J_m at the paper's values.
    initial : (float, float, float), optional
        Start (F, A_m, J_m); default: (INITIAL_FEEDRATE, the largest A_m, the largest J_m).
    options : PatternSearchOptions, optional

    Returns
    -------
    JointAwareResult
        Always returned; ``status`` says whether an optimum exists.
    """
    boxes = [
        _check_bounds("feedrate_bounds", feedrate_bounds),
        _check_bounds("acceleration_bounds", acceleration_bounds),
        _check_bounds("jerk_bounds", jerk_bounds),
    ]
    lower = np.log([b[0] for b in boxes])
    upper = np.log([b[1] for b in boxes])
    # default start: the paper's search start with the largest A_m, J_m allowed (the F-only
    # problem's corner), so the search begins where the paper's does rather than in the box's
    # middle (on the star the middle leads to a slow low-feedrate island)
    start = (INITIAL_FEEDRATE, boxes[1][1], boxes[2][1]) if initial is None else initial
    x0 = np.clip(np.log(start), lower, upper)
    trials = _Trials(problem)

    def trial(x: np.ndarray) -> FeedrateEvaluation:
        f, a, j = np.exp(x)
        return trials(float(f), float(a), float(j))

    search = pattern_search(
        lambda x: problem.duration(*(float(v) for v in np.exp(x))),
        x0,
        lower,
        upper,
        constraints=lambda x: trial(x).binding.ratio - 1.0,
        options=options,
    )
    best = trial(search.x) if search.feasible else trials.least()
    nan = float("nan")
    if search.feasible:
        message = (
            f"F = {best.feedrate * 1e3:.6g} mm/s, A_m = {best.acceleration * 1e3:.6g} mm/s^2, "
            f"J_m = {best.jerk * 1e3:.6g} mm/s^3: machining time {best.duration:.6g} s; "
            f"binding: {best.binding.describe()}."
        )
    else:
        message = _infeasible_message(
            best,
            problem.rest_jerk_bound(best.jerk),
            "(F, A_m, J_m) in the bounds",
            *feedrate_bounds,
        )
    return JointAwareResult(
        status=Status.OPTIMAL if search.feasible else Status.INFEASIBLE,
        feedrate=best.feedrate if search.feasible else nan,
        acceleration=best.acceleration if search.feasible else nan,
        jerk=best.jerk if search.feasible else nan,
        duration=best.duration if search.feasible else nan,
        binding=best.binding,
        ratio_at_optimum=best.binding.ratio,
        iterations=search.iterations,
        evaluations=search.evaluations,
        constraint_evaluations=search.constraint_evaluations,
        search=search,
        message=message,
    )
