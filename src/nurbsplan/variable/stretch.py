"""One rest-to-rest stretch of the plan: caps, sequential LP, sample check and safety loop.

The planner (:mod:`nurbsplan.variable.planner`) cuts the path at its corners (C0 breaks, where
the plan must stop, :mod:`nurbsplan.variable.breaks`) and plans every stretch between them
here, from rest to rest:

1. choose the S-curve caps from and to rest (:mod:`.caps`), ending before the first and after
   the last C1 break's window;
2. optimise the squared feedrate between the caps by the sequential LP (:mod:`.programme`),
   keeping the fastest iterate;
3. check every limit at every sample (:mod:`.verify`); where a sample fails, add it as a
   constraint point, tighten the margin around it and re-solve (the safety loop); a failure
   on a cap, or an LP without solution, sends the stretch back to 1 with slower caps.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from nurbsplan.errors import InfeasibleError
from nurbsplan.variable.basis import BREAK_OFFSET, knot_breakpoints
from nurbsplan.variable.breaks import PathBreaks
from nurbsplan.variable.caps import Cap, SegmentPlanner, choose_cap, make_cap, peak_speed
from nurbsplan.variable.law import LawPiece, SquaredFeedrateSpline, VariableFeedrateLaw
from nurbsplan.variable.limit_curve import VelocityLimitCurve, velocity_limit_curve
from nurbsplan.variable.limits import VariableLimits, VariableOptions
from nurbsplan.variable.path import PathDerivatives, PathFunction
from nurbsplan.variable.programme import (
    BoundFunction,
    Programme,
    break_window,
    build_programme,
    solve_programme,
)
from nurbsplan.variable.verify import SampleCheck, check_law

#: Caps end at most at this fraction of the velocity-limit curve (near the curve the joint
#: acceleration and jerk budgets are used up by the speed alone and the spline could not brake).
CAP_LIMIT_FRACTION = 0.9
#: Factors on the cap speeds when the LP between them is infeasible or a cap fails the check:
#: gentle first, then halving (the last caps are 0.85**6 0.5**6 = 0.6 % of the first).
CAP_RETRY_FACTORS = (0.85,) * 6 + (0.5,) * 6
#: Caps closer than this fraction of the path length meet: the plan is a single S-curve peak.
CAPS_MEET_RTOL = 1e-9
#: Neighbourhood (in knot spacings) around a failing sample whose margin a repair tightens.
REPAIR_SPREAD = 2.0


@dataclass(frozen=True, eq=False)
class StretchPlan:
    """The plan of one stretch (arc length and time from its own start)."""

    law: VariableFeedrateLaw
    check: SampleCheck
    solves: int
    repairs: int
    history: tuple[float, ...]
    message: str


def planning_grid(path: PathFunction, n: int) -> NDArray[np.float64]:
    """``n`` uniform arc lengths plus both sides of every break (m)."""
    g = np.linspace(0.0, path.length, n)
    b = path.breaks
    return np.unique(np.concatenate([g, b - BREAK_OFFSET, b + BREAK_OFFSET]))


def speed_bounds(
    limits: VariableLimits, options: VariableOptions
) -> tuple[BoundFunction, BoundFunction]:
    """Functions PathDerivatives -> (hard, cruise) speed bounds with the planning margin."""
    m = options.margin

    def curve(p: PathDerivatives) -> VelocityLimitCurve:
        return velocity_limit_curve(p, limits, options.period)

    def hard(p: PathDerivatives) -> NDArray[np.float64]:
        c = curve(p)
        return np.minimum.reduce([
            c.feedrate, m * c.chord, np.sqrt(m) * c.normal,
            m * c.joint_velocity.min(axis=1),
        ])

    def cruise(p: PathDerivatives) -> NDArray[np.float64]:
        c = curve(p)
        return np.minimum.reduce([
            hard(p), np.sqrt(m) * c.joint_acceleration.min(axis=1),
            np.cbrt(m) * c.joint_jerk.min(axis=1),
        ])

    return hard, cruise


def _law(
    caps: tuple[Cap, Cap], spline: SquaredFeedrateSpline | None, length: float
) -> VariableFeedrateLaw:
    c0, c1 = caps
    pieces = [LawPiece(0.0, 0.0, c0.law, "start cap")]
    t, s = c0.law.duration, c0.length
    if spline is not None:
        pieces.append(LawPiece(t, s, spline, "spline"))
        t, s = t + spline.duration, s + spline.length
    pieces.append(LawPiece(t, length - c1.length, c1.law, "end cap"))
    return VariableFeedrateLaw(tuple(pieces), length)


class _Optimiser:
    """Runs the sequential LP on one stretch and keeps the fastest iterate."""

    def __init__(self, prog: Programme, limits: VariableLimits, options: VariableOptions):
        self.prog, self.limits, self.options = prog, limits, options
        self.solves = 0
        self.history: list[float] = []

    def run(self, u0: NDArray[np.float64]) -> SquaredFeedrateSpline | None:
        """The fastest spline over the trust schedule (None if the first LP is infeasible)."""
        best: SquaredFeedrateSpline | None = None
        u = u0
        start: NDArray[np.float64] | None = None  # the first LP has every row
        for k in range(len(self.options.trust_growth) + 1):
            sol = solve_programme(self.prog, u, self.limits, start)
            self.solves += 1
            if sol.coefficients is None:
                break
            start = sol.coefficients
            spline = SquaredFeedrateSpline(self.prog.knots, sol.coefficients)
            self.history.append(spline.duration)
            if best is None or spline.duration < best.duration:
                best = spline
            if k == len(self.options.trust_growth):
                break
            x = spline.x(self.prog.points)
            u = np.minimum(self.prog.hard**2, self.options.trust_growth[k] * x)
        return best


def _reach(rough: PathBreaks, limits: VariableLimits, period: float, length: float
           ) -> tuple[float | None, float | None]:
    """How far (m) the start and end caps may reach: up to the window of the first and the
    last C1 break (None: no limit, or a break so close to the end that the cap must cross)."""
    if rough.s.size == 0:
        return None, None
    half = break_window(rough, limits, period)
    start = float(rough.s[0] - half[0])
    end = float(length - (rough.s[-1] + half[-1]))
    return (start if start > 0.0 else None), (end if end > 0.0 else None)


def plan_stretch(
    path: PathFunction,
    limits: VariableLimits,
    opts: VariableOptions,
    segment: SegmentPlanner,
    rough: PathBreaks,
    grid: tuple[NDArray[np.float64], VelocityLimitCurve] | None = None,
) -> StretchPlan:
    """Plan ``path`` from rest to rest (see the module notes).

    ``rough`` holds the C1 breaks of ``path`` (arc lengths from its start); ``grid`` its
    planning grid and velocity-limit curve, if already evaluated.

    Raises
    ------
    InfeasibleError
        If no cap holds the limits, or the LP has no solution even with slow caps.
    """
    if grid is None:
        s_grid = planning_grid(path, opts.grid_points)
        curve = velocity_limit_curve(path.evaluate(s_grid), limits, opts.period)
    else:
        s_grid, curve = grid
    hard_fn, cruise_fn = speed_bounds(limits, opts)
    joint_cruise = np.minimum(np.sqrt(opts.margin) * curve.joint_acceleration.min(axis=1),
                              np.cbrt(opts.margin) * curve.joint_jerk.min(axis=1))
    cap_curve = np.minimum(curve.hard, CAP_LIMIT_FRACTION * joint_cruise)
    L = path.length
    reach0, reach1 = _reach(rough, limits, opts.period, L)
    solves, repairs = 0, 0
    history: list[float] = []
    v_cap = tried = np.inf
    last: tuple[VariableFeedrateLaw, SampleCheck] | None = None
    for factor in (*CAP_RETRY_FACTORS, 0.0):
        c0 = choose_cap(path, limits, opts, s_grid, cap_curve, segment, True, v_cap, reach0)
        c1 = choose_cap(path, limits, opts, s_grid, cap_curve, segment, False, v_cap, reach1)
        tried = min(c0.speed, c1.speed)
        if c0.length + c1.length >= L * (1.0 - CAPS_MEET_RTOL):
            vp = peak_speed(L, c0.acceleration, c0.jerk, c1.acceleration, c1.jerk)
            d0, law0 = make_cap(segment, vp, c0.acceleration, c0.jerk, True)
            d1, law1 = make_cap(segment, vp, c1.acceleration, c1.jerk, False)
            caps = (Cap(vp, c0.acceleration, c0.jerk, d0, law0, True, c0.worst_ratio),
                    Cap(vp, c1.acceleration, c1.jerk, L - d0, law1, False, c1.worst_ratio))
            law = _law(caps, None, L)
            check = check_law(law, path, limits, opts.period, opts.tolerance)
            if check.passed:
                return StretchPlan(law, check, solves, 0, tuple(history),
                                   "rest-to-rest S-curve (no interior stretch)")
            last = (law, check)
            v_cap = vp * factor
            continue
        caps = (c0, c1)
        s_a, s_b = c0.length, L - c1.length
        x_a, x_b = c0.speed**2, c1.speed**2
        floor = min(opts.min_feedrate**2, x_a, x_b)
        bp = knot_breakpoints(s_grid, curve.limit, s_a, s_b, opts.knot_time, opts.knot_min,
                              opts.knot_max)
        prog = build_programme(path, bp, opts.collocation, np.empty(0), hard_fn, cruise_fn,
                               opts.margin, x_a, x_b, floor, rough, limits, opts.period)
        opt = _Optimiser(prog, limits, opts)
        spline = opt.run(np.minimum(prog.cruise, prog.hard) ** 2)
        solves += opt.solves
        history.extend(opt.history)
        if spline is None:
            v_cap = min(c0.speed, c1.speed) * factor
            continue
        law = _law(caps, spline, L)
        check = check_law(law, path, limits, opts.period, opts.tolerance)
        while not check.passed and repairs < opts.max_repairs:
            bad_s = check.s[check.violating_samples()]
            if np.any((bad_s < s_a) | (bad_s > s_b)):
                break  # a cap fails: slower caps below
            repairs += 1
            prog = _repair(prog, check, path, opts, hard_fn, cruise_fn, limits)
            # cap at the current speed: the repaired LP may only slow down, and sqrt(u) is then
            # the current sd, so the jerk rows are tight where nothing failed
            u = np.minimum(prog.hard**2, np.maximum(spline.x(prog.points), floor))
            sol = solve_programme(prog, u, limits, spline.coefficients)
            solves += 1
            if sol.coefficients is None:
                break  # the fix needs slower caps
            spline = SquaredFeedrateSpline(prog.knots, sol.coefficients)
            history.append(spline.duration)
            law = _law(caps, spline, L)
            check = check_law(law, path, limits, opts.period, opts.tolerance)
        msg = "caps + squared-feedrate spline" + (f", {repairs} repairs" if repairs else "")
        if check.passed or repairs >= opts.max_repairs:
            return StretchPlan(law, check, solves, repairs, tuple(history), msg)
        last = (law, check)
        v_cap = min(c0.speed, c1.speed) * factor
    n = len(CAP_RETRY_FACTORS)
    if last is not None:
        return StretchPlan(last[0], last[1], solves, repairs, tuple(history),
                           f"gave up after {n} lower cap speeds")
    raise InfeasibleError(
        "no plan found: the linear programme between the caps stays infeasible after "
        f"{n} lower cap speeds (last cap speed {tried * 1e3:.4g} mm/s); the smallest "
        f"velocity-limit value is {float(np.min(curve.limit)) * 1e3:.4g} mm/s at "
        f"s = {float(curve.s[np.argmin(curve.limit)]) * 1e3:.4g} mm "
        f"({curve.binding(int(np.argmin(curve.limit)))})"
    )


def _repair(
    prog: Programme, check: SampleCheck, path: PathFunction, opts: VariableOptions,
    hard_fn: BoundFunction, cruise_fn: BoundFunction, limits: VariableLimits,
) -> Programme:
    """Add the failing samples as constraint points and tighten the margin around them.

    Within ``REPAIR_SPREAD`` knot spacings of a failing sample whose worst ratio is ``r``, the
    margin becomes ``margin / r`` (times 0.999); overlapping neighbourhoods take the largest
    ``r``, they do not compound.
    """
    bad = check.violating_samples()
    s_bad = check.s[bad]
    worst = np.ones(bad.size)
    for arr in check.ratios.values():
        r = arr if arr.ndim == 1 else arr.max(axis=1)
        worst = np.maximum(worst, r[bad])
    bp = np.unique(prog.knots)
    new = build_programme(path, bp, opts.collocation, np.concatenate([prog.points, s_bad]),
                          hard_fn, cruise_fn, opts.margin, prog.x_start, prog.x_end,
                          prog.x_floor, prog.rough, limits, prog.period)
    margin = np.interp(new.points, prog.points, prog.margin)
    spread = REPAIR_SPREAD * opts.knot_max
    near = np.abs(new.points[:, None] - s_bad[None, :]) <= spread
    r_near = np.max(np.where(near, worst[None, :], 1.0), axis=1)
    tightened = np.where(r_near > 1.0, margin / r_near * 0.999, margin)
    return replace(new, margin=np.minimum(margin, tightened))
