"""The variable-feedrate planner: caps, sequential LP, 1 kHz check and safety loop.

Stages (see docs/variable-feedrate.md):

1. evaluate the path on a grid and build the velocity-limit curve (:mod:`.limit_curve`);
2. choose the S-curve caps from and to rest (:mod:`.caps`);
3. optimise the squared feedrate between the caps by the sequential LP (:mod:`.programme`),
   keeping the fastest iterate;
4. check every limit at every sample (:mod:`.verify`); where a sample fails, add it as a
   constraint point, tighten the margin around it and re-solve (the safety loop);
5. return a :class:`VariablePlan` whose ``feasible`` flag is the check's verdict. A plan that
   fails the check is never flagged feasible.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from nurbsplan.errors import InfeasibleError
from nurbsplan.variable.basis import BREAK_OFFSET, knot_breakpoints
from nurbsplan.variable.caps import Cap, SegmentPlanner, choose_cap, make_cap, peak_speed
from nurbsplan.variable.law import LawPiece, SquaredFeedrateSpline, VariableFeedrateLaw
from nurbsplan.variable.limit_curve import VelocityLimitCurve, velocity_limit_curve
from nurbsplan.variable.limits import VariableLimits, VariableOptions
from nurbsplan.variable.path import PathDerivatives, PathFunction
from nurbsplan.variable.programme import (
    BoundFunction,
    Programme,
    build_programme,
    solve_programme,
)
from nurbsplan.variable.verify import SampleCheck, WorstRatio, check_law

#: A limit counts as binding when its worst sample ratio reaches this value.
BINDING_RATIO = 0.98
#: Caps end at most at this fraction of the velocity-limit curve (near the curve the joint
#: acceleration and jerk budgets are used up by the speed alone and the spline could not brake).
CAP_LIMIT_FRACTION = 0.9
#: Factor on the cap speeds when the LP between them is infeasible.
CAP_RETRY_FACTOR = 0.85
#: Attempts at lowering the cap speeds before the plan is declared infeasible.
CAP_RETRIES = 8
#: Caps closer than this fraction of the path length meet: the plan is a single S-curve peak.
CAPS_MEET_RTOL = 1e-9
#: Neighbourhood (in knot spacings) around a failing sample whose margin a repair tightens.
REPAIR_SPREAD = 2.0


def default_segment_planner() -> SegmentPlanner:
    """:func:`nurbsplan.profile.plan_scurve`, imported when first needed."""
    from nurbsplan.profile import plan_scurve

    return plan_scurve


@dataclass(frozen=True, eq=False)
class VariablePlan:
    """Result of :func:`plan_variable`.

    Attributes
    ----------
    law : VariableFeedrateLaw
        The feedrate law (``duration``, ``evaluate(t)``); when ``feasible`` is False this is
        the best attempt, kept for inspection only.
    duration : float
        Total time (s).
    feasible : bool
        True only if every limit holds at every sample within the check tolerance.
    check : SampleCheck
        The final sample check (worst ratio per joint and quantity, with its place).
    binding : tuple of WorstRatio
        The limits whose worst ratio is at least ``BINDING_RATIO``, largest first.
    limit_curve : VelocityLimitCurve
        The velocity-limit curve on the planning grid (for plots).
    iterations : int
        Linear programmes solved.
    repairs : int
        Safety-loop rounds used.
    planning_time : float
        Wall time of the planner (s).
    history : tuple of float
        Duration (s) of each successful LP iterate.
    message : str
        What happened, in one line.
    """

    law: VariableFeedrateLaw
    duration: float
    feasible: bool
    check: SampleCheck
    binding: tuple[WorstRatio, ...]
    limit_curve: VelocityLimitCurve
    iterations: int
    repairs: int
    planning_time: float
    history: tuple[float, ...]
    message: str

    def require_feasible(self) -> VariablePlan:
        """Return self, or raise :class:`InfeasibleError` naming the worst violation."""
        if self.feasible:
            return self
        w = self.check.violations[0]
        joint = "" if w.joint is None else f" of joint {w.joint + 1}"
        raise InfeasibleError(
            f"variable-feedrate plan breaks {w.quantity}{joint}: ratio {w.ratio:.6g} at "
            f"t = {w.t:.4f} s, s = {w.s * 1e3:.3f} mm ({self.message})"
        )


def _grid(path: PathFunction, n: int) -> NDArray[np.float64]:
    g = np.linspace(0.0, path.length, n)
    b = path.breaks
    return np.unique(np.concatenate([g, b - BREAK_OFFSET, b + BREAK_OFFSET]))


def _bounds(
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


def _binding(check: SampleCheck) -> tuple[WorstRatio, ...]:
    return tuple(sorted((w for w in check.worst if w.ratio >= BINDING_RATIO),
                        key=lambda w: -w.ratio))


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
        for k in range(len(self.options.trust_growth) + 1):
            sol = solve_programme(self.prog, u, self.limits)
            self.solves += 1
            if sol.coefficients is None:
                break
            spline = SquaredFeedrateSpline(self.prog.knots, sol.coefficients)
            self.history.append(spline.duration)
            if best is None or spline.duration < best.duration:
                best = spline
            if k == len(self.options.trust_growth):
                break
            x = spline.x(self.prog.points)
            u = np.minimum(self.prog.hard**2, self.options.trust_growth[k] * x)
        return best


def plan_variable(
    path: PathFunction,
    limits: VariableLimits,
    options: VariableOptions | None = None,
    segment_planner: SegmentPlanner | None = None,
) -> VariablePlan:
    """Plan the fastest rest-to-rest feedrate law along ``path`` that holds every limit.

    Parameters
    ----------
    path : PathFunction
        The joint path ``q(s)`` and its arc-length derivatives (and optionally the curvature).
    limits : VariableLimits
        Joint, tangential and tool-path limits (SI).
    options : VariableOptions, optional
        Numerical options.
    segment_planner : callable, optional
        ``(length, feedrate, acceleration, jerk, v_start, v_end) -> law`` for the S-curve caps;
        defaults to :func:`nurbsplan.profile.plan_scurve`.

    Returns
    -------
    VariablePlan
        ``feasible`` is the verdict of the sample check at ``options.period``.

    Raises
    ------
    InfeasibleError
        If no cap from or to rest holds the limits, or the LP has no solution even with slow
        caps.
    """
    t_start = time.perf_counter()
    opts = options or VariableOptions()
    segment = segment_planner or default_segment_planner()
    if path.evaluate(np.array([0.0])).q.shape[1] != limits.n_joints:
        from nurbsplan.errors import InvalidInputError

        raise InvalidInputError(
            f"path has {path.evaluate(np.array([0.0])).q.shape[1]} joints but limits have "
            f"{limits.n_joints}; expected the same"
        )
    s_grid = _grid(path, opts.grid_points)
    curve = velocity_limit_curve(path.evaluate(s_grid), limits, opts.period)
    hard_fn, cruise_fn = _bounds(limits, opts)
    joint_cruise = np.minimum(np.sqrt(opts.margin) * curve.joint_acceleration.min(axis=1),
                              np.cbrt(opts.margin) * curve.joint_jerk.min(axis=1))
    cap_curve = np.minimum(curve.hard, CAP_LIMIT_FRACTION * joint_cruise)
    _require_min_feedrate(curve, opts)
    L = path.length
    solves, repairs = 0, 0
    history: list[float] = []
    v_cap = np.inf
    last: tuple[VariableFeedrateLaw, SampleCheck] | None = None
    for _attempt in range(CAP_RETRIES + 1):
        c0 = choose_cap(path, limits, opts, s_grid, cap_curve, segment, True, v_cap)
        c1 = choose_cap(path, limits, opts, s_grid, cap_curve, segment, False, v_cap)
        if c0.length + c1.length >= L * (1.0 - CAPS_MEET_RTOL):
            vp = peak_speed(L, c0.acceleration, c0.jerk, c1.acceleration, c1.jerk)
            d0, law0 = make_cap(segment, vp, c0.acceleration, c0.jerk, True)
            d1, law1 = make_cap(segment, vp, c1.acceleration, c1.jerk, False)
            caps = (Cap(vp, c0.acceleration, c0.jerk, d0, law0, True, c0.worst_ratio),
                    Cap(vp, c1.acceleration, c1.jerk, L - d0, law1, False, c1.worst_ratio))
            law = _law(caps, None, L)
            check = check_law(law, path, limits, opts.period, opts.tolerance)
            if check.passed:
                return _result(law, check, curve, solves, 0, history, t_start,
                               "rest-to-rest S-curve (no interior stretch)")
            last = (law, check)
            v_cap = vp * CAP_RETRY_FACTOR
            continue
        caps = (c0, c1)
        s_a, s_b = c0.length, L - c1.length
        x_a, x_b = c0.speed**2, c1.speed**2
        floor = min(opts.min_feedrate**2, x_a, x_b)
        bp = knot_breakpoints(s_grid, curve.limit, s_a, s_b, opts.knot_time, opts.knot_min,
                              opts.knot_max)
        prog = build_programme(path, bp, opts.collocation, np.empty(0), hard_fn, cruise_fn,
                               opts.margin, x_a, x_b, floor)
        opt = _Optimiser(prog, limits, opts)
        spline = opt.run(np.minimum(prog.cruise, prog.hard) ** 2)
        solves += opt.solves
        history.extend(opt.history)
        if spline is None:
            v_cap = min(c0.speed, c1.speed) * CAP_RETRY_FACTOR
            continue
        law = _law(caps, spline, L)
        check = check_law(law, path, limits, opts.period, opts.tolerance)
        while not check.passed and repairs < opts.max_repairs:
            bad_s = check.s[check.violating_samples()]
            if np.any((bad_s < s_a) | (bad_s > s_b)):
                break  # a cap fails: slower caps below
            repairs += 1
            prog = _repair(prog, check, path, opts, hard_fn, cruise_fn)
            # cap at the current speed: the repaired LP may only slow down, and sqrt(u) is then
            # the current sd, so the jerk rows are tight where nothing failed
            u = np.minimum(prog.hard**2, np.maximum(spline.x(prog.points), floor))
            sol = solve_programme(prog, u, limits)
            solves += 1
            if sol.coefficients is None:
                break  # the fix needs slower caps
            spline = SquaredFeedrateSpline(prog.knots, sol.coefficients)
            history.append(spline.duration)
            law = _law(caps, spline, L)
            check = check_law(law, path, limits, opts.period, opts.tolerance)
        msg = "caps + squared-feedrate spline" + (f", {repairs} repairs" if repairs else "")
        if check.passed or repairs >= opts.max_repairs:
            return _result(law, check, curve, solves, repairs, history, t_start, msg)
        last = (law, check)
        v_cap = min(c0.speed, c1.speed) * CAP_RETRY_FACTOR
    if last is not None:
        return _result(last[0], last[1], curve, solves, repairs, history, t_start,
                       f"gave up after {CAP_RETRIES} lower cap speeds")
    raise InfeasibleError(
        "no plan found: the linear programme between the caps stays infeasible after "
        f"{CAP_RETRIES} lower cap speeds (last cap speed {v_cap * 1e3:.4g} mm/s); the smallest "
        f"velocity-limit value is {float(np.min(curve.limit)) * 1e3:.4g} mm/s at "
        f"s = {float(curve.s[np.argmin(curve.limit)]) * 1e3:.4g} mm "
        f"({curve.binding(int(np.argmin(curve.limit)))})"
    )


def _require_min_feedrate(curve: VelocityLimitCurve, opts: VariableOptions) -> None:
    """Raise if a speed bound that holds whatever sdd, sddd are falls below ``min_feedrate``
    inside the path: no plan can pass there without (nearly) stopping."""
    hard = curve.hard
    inside = np.arange(hard.size)[1:-1]
    if inside.size == 0:
        return
    k = int(inside[np.argmin(hard[inside])])
    if hard[k] < opts.min_feedrate:
        name, joint = curve.binding(k)
        which = name if joint is None else f"{name} of joint {joint + 1}"
        raise InfeasibleError(
            f"the velocity-limit curve drops to {hard[k] * 1e3:.4g} mm/s at s = "
            f"{curve.s[k] * 1e3:.4g} mm ({which}); expected at least min_feedrate = "
            f"{opts.min_feedrate * 1e3:.4g} mm/s"
        )


def _repair(
    prog: Programme, check: SampleCheck, path: PathFunction, opts: VariableOptions,
    hard_fn: BoundFunction, cruise_fn: BoundFunction,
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
                          prog.x_floor)
    margin = np.interp(new.points, prog.points, prog.margin)
    spread = REPAIR_SPREAD * opts.knot_max
    near = np.abs(new.points[:, None] - s_bad[None, :]) <= spread
    r_near = np.max(np.where(near, worst[None, :], 1.0), axis=1)
    tightened = np.where(r_near > 1.0, margin / r_near * 0.999, margin)
    return replace(new, margin=np.minimum(margin, tightened))


def _result(
    law: VariableFeedrateLaw, check: SampleCheck, curve: VelocityLimitCurve, solves: int,
    repairs: int, history: list[float], t_start: float, message: str,
) -> VariablePlan:
    feasible = check.passed
    if not feasible:
        message += "; FAILS the sample check"
    return VariablePlan(
        law=law, duration=law.duration, feasible=feasible, check=check,
        binding=_binding(check), limit_curve=curve, iterations=solves, repairs=repairs,
        planning_time=time.perf_counter() - t_start, history=tuple(history), message=message,
    )
