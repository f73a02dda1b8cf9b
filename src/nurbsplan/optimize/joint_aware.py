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
    ConstantFeedrateResult,
    Optimality,
    Status,
    _infeasible_message,
)
from nurbsplan.optimize.feasibility import BindingConstraint, FeedrateEvaluation, FeedrateProblem
from nurbsplan.optimize.feedrate_search import ABOVE_RTOL, TrialCache, check_bounds, climb
from nurbsplan.optimize.pattern_search import (
    PatternSearchOptions,
    PatternSearchResult,
    pattern_search,
)

JOINT_AWARE_MESH_RTOL = 1e-4
"""Relative mesh tolerance of the (log F, log A_m, log J_m) search: A_m and J_m to about 1e-4
of their log-box width (2e-4 relative for a factor-10 box); F is then polished at fixed A_m, J_m
by the climb to a verified edge, so its resolution is the climb's, not the mesh's."""

__all__ = ["JOINT_AWARE_MESH_RTOL", "JointAwareResult", "optimal_feedrate_and_limits"]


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
        Of the pattern search.
    search : PatternSearchResult
        The raw result (over log F, log A, log J).
    message : str
    pattern_search_feedrate : float
        F of the pattern search (m/s) before the climb at fixed A_m, J_m; NaN if infeasible.
    above : FeedrateEvaluation | None
        The trial at (F (1 + ABOVE_RTOL), A_m, J_m); None when infeasible.
    optimality : Optimality
        Of F at fixed A_m, J_m (``EDGE``: every probe above F up to F (1 + ABOVE_RTOL) fails;
        in A_m and J_m the optimum is mesh-local).
    trials : int
        Trials (trajectory checks) spent by the search and the climb.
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
    pattern_search_feedrate: float = float("nan")
    above: FeedrateEvaluation | None = field(default=None, repr=False)
    optimality: Optimality = Optimality.NONE
    trials: int = 0

    @property
    def feasible(self) -> bool:
        """Whether an optimum exists."""
        return self.status is Status.OPTIMAL


def _start(
    initial: tuple[float, float, float] | ConstantFeedrateResult | None,
    boxes: list[tuple[float, float]],
) -> tuple[float, float, float]:
    if isinstance(initial, ConstantFeedrateResult):
        if initial.feasible:
            return (initial.feedrate, initial.acceleration, initial.jerk)
        initial = None
    # default: the paper's search start with the largest A_m, J_m allowed (the F-only
    # problem's corner), so the search begins where the paper's does rather than in the box's
    # middle (on the star the middle leads to a slow low-feedrate island)
    return (INITIAL_FEEDRATE, boxes[1][1], boxes[2][1]) if initial is None else initial


def optimal_feedrate_and_limits(
    problem: FeedrateProblem,
    feedrate_bounds: tuple[float, float] = FEEDRATE_BOUNDS,
    acceleration_bounds: tuple[float, float] = (0.05, PAPER_ACCELERATION),
    jerk_bounds: tuple[float, float] = (0.1, PAPER_JERK),
    initial: tuple[float, float, float] | ConstantFeedrateResult | None = None,
    options: PatternSearchOptions | None = None,
) -> JointAwareResult:
    """Extension: the pattern search over (F, A_m, J_m) together, within user bounds.

    Lowering J_m is what rescues placements where the rest-jerk bound ``|q'(0)| J_m`` breaks a
    joint's jerk limit at every F, and lowering A_m or J_m can let F rise; the search minimises
    the same machining time under the same limit check, in ``(log F, log A, log J)``, then
    climbs F at the found A_m, J_m to a verified edge
    (:func:`nurbsplan.optimize.feedrate_search.climb`).

    Parameters
    ----------
    problem : FeedrateProblem
    feedrate_bounds, acceleration_bounds, jerk_bounds : (float, float)
        Boxes for F (m/s), A_m (m/s^2), J_m (m/s^3); each ``0 < lower < upper``. The defaults
        cap A_m and J_m at the paper's values.
    initial : (float, float, float) or ConstantFeedrateResult, optional
        Start (F, A_m, J_m), clipped into the boxes; a feasible F-only result starts the search
        at its optimum (feasible from the first poll, so no phase one and, by the lazy rule, no
        trial slower than it: the cheapest start, and the answer is never slower than it when
        its A_m and J_m lie in the boxes). Default: (INITIAL_FEEDRATE, the largest A_m, the
        largest J_m).
    options : PatternSearchOptions, optional
        Default: relative mesh tolerance :data:`JOINT_AWARE_MESH_RTOL`.

    Returns
    -------
    JointAwareResult
        Always returned; ``status`` says whether an optimum exists.
    """
    boxes = [
        check_bounds("feedrate_bounds", feedrate_bounds),
        check_bounds("acceleration_bounds", acceleration_bounds),
        check_bounds("jerk_bounds", jerk_bounds),
    ]
    lower = np.log([b[0] for b in boxes])
    upper = np.log([b[1] for b in boxes])
    x0 = np.clip(np.log(_start(initial, boxes)), lower, upper)
    opts = options if options is not None else PatternSearchOptions(
        mesh_tolerance=JOINT_AWARE_MESH_RTOL
    )  # fmt: skip
    trials = TrialCache(problem)

    def trial(x: np.ndarray) -> FeedrateEvaluation:
        f, a, j = np.exp(x)
        return trials(float(f), float(a), float(j))

    search = pattern_search(
        lambda x: problem.duration(*(float(v) for v in np.exp(x))),
        x0,
        lower,
        upper,
        constraints=lambda x: trial(x).binding.ratio - 1.0,
        options=opts,
    )
    nan = float("nan")
    if not search.feasible:
        least = trials.least()
        return JointAwareResult(
            status=Status.INFEASIBLE,
            feedrate=nan,
            acceleration=nan,
            jerk=nan,
            duration=nan,
            binding=least.binding,
            ratio_at_optimum=least.binding.ratio,
            iterations=search.iterations,
            evaluations=search.evaluations,
            constraint_evaluations=search.constraint_evaluations,
            search=search,
            message=_infeasible_message(
                least,
                problem.rest_jerk_bound(least.jerk),
                "(F, A_m, J_m) in the bounds",
                *feedrate_bounds,
            ),
            trials=len(trials.cache),
        )
    found = trial(search.x)
    a, j = found.acceleration, found.jerk
    up = climb(trials, found.feedrate, boxes[0][1], a, j)
    best = trials(up.feedrate, a, j)
    above = trials(best.feedrate * (1.0 + ABOVE_RTOL), a, j)
    optimality = (
        Optimality.BOUND if up.at_bound else Optimality.EDGE if up.verified
        else Optimality.UNVERIFIED
    )  # fmt: skip
    message = (
        f"F = {best.feedrate * 1e3:.6g} mm/s, A_m = {a * 1e3:.6g} mm/s^2, "
        f"J_m = {j * 1e3:.6g} mm/s^3: machining time {best.duration:.6g} s; "
        f"binding: {best.binding.describe()}; at F (1 + {ABOVE_RTOL:g}): "
        f"{above.binding.describe()}. Pattern search F = {found.feedrate * 1e3:.6g} mm/s, "
        f"climbed at fixed A_m, J_m ({optimality.value})."
    )
    return JointAwareResult(
        status=Status.OPTIMAL,
        feedrate=best.feedrate,
        acceleration=a,
        jerk=j,
        duration=best.duration,
        binding=best.binding,
        ratio_at_optimum=best.binding.ratio,
        iterations=search.iterations,
        evaluations=search.evaluations,
        constraint_evaluations=search.constraint_evaluations,
        search=search,
        message=message,
        pattern_search_feedrate=found.feedrate,
        above=above,
        optimality=optimality,
        trials=len(trials.cache),
    )
