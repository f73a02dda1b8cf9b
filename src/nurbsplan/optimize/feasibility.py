"""One trial of a constant-feedrate plan: S-curve at (F, A_m, J_m) -> 1 kHz joint trajectory ->
limit check, and the feedrate-independent facts that decide feasibility before any search.

The joint path geometry does not depend on the feedrate law (docs/architecture.md): a
:class:`FeedrateProblem` tabulates ``q(s)`` and its s-derivatives once
(:mod:`nurbsplan.optimize.path_table`) and each trial only re-samples it at the trial's arc
lengths and combines it with the law's ``sd, sdd, sddd`` by the chain rule::

    qd   = q' sd
    qdd  = q'' sd^2 + q' sdd
    qddd = q''' sd^3 + 3 q'' sd sdd + q' sddd

The limit check is the library's one check, :func:`nurbsplan.limits.check_limits`, on that
trajectory (analytic derivatives and the finite differences a 1 kHz controller sees), plus the
profile's own tangential acceleration and jerk against ``A_m`` and ``J_m``.

Feedrate-independent bound (why many placements admit no feedrate): every S-curve starts and
ends at rest with jerk ``+-J_m`` (phase 1 and phase 7), where ``sd = sdd = 0``, so there
``qddd_i = q_i'(s) J_m`` whatever ``F`` is. If ``|q_i'(0)| J_m`` or ``|q_i'(L)| J_m`` exceeds
joint i's jerk limit, no constant feedrate works with that ``J_m``: :func:`rest_jerk_bound`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from nurbsplan.arclength import ArcLength, arc_length
from nurbsplan.errors import InvalidInputError
from nurbsplan.limits import QUANTITIES as LIMIT_QUANTITIES
from nurbsplan.limits import check_limits
from nurbsplan.nurbs import NurbsCurve
from nurbsplan.optimize.cruise import CruiseBounds, cruise_bounds, cruise_samples
from nurbsplan.optimize.path_table import JointPathTable, tabulate_path
from nurbsplan.profile import SCurveProfile, plan_scurve
from nurbsplan.robot.branch import IkOptions
from nurbsplan.robot.joint_path import (
    JointTrajectory,
    curve_derivatives_s,
    joint_path_from_points,
)
from nurbsplan.robot.model import JointLimits, RobotModel

if TYPE_CHECKING:
    from nurbsplan.robot.placement import Placement

Array = NDArray[np.float64]

QUANTITIES = LIMIT_QUANTITIES + ("path_acceleration", "path_jerk")
"""Names of the checked quantities; ``path_*`` are the tangential ones against A_m, J_m."""

PATH_LIMIT_RTOL = 1e-9
"""Slack on the profile's own |a| <= A_m and |j| <= J_m: the closed-form S-curve hits its
limits exactly, up to round-off of its phase integration."""

__all__ = [
    "PATH_LIMIT_RTOL",
    "QUANTITIES",
    "BindingConstraint",
    "FeedrateEvaluation",
    "FeedrateProblem",
    "SampledPlan",
    "feedrate_problem",
    "grid_size",
    "grid_times",
]


@dataclass(frozen=True)
class BindingConstraint:
    """The worst (largest) limit ratio of a trial and where it happens.

    Attributes
    ----------
    joint : int
        Joint number 1..6 (KUKA's A1..A6); 0 for the tangential ``path_*`` quantities.
    quantity : str
        One of :data:`QUANTITIES`.
    ratio : float
        |value| / limit (dimensionless); feasible iff <= 1 (position: distance past the range,
        reported as 1 + excess / range width).
    sample : int
        Sample index on the 1 kHz grid (-1 for a bound that is not tied to a sample).
    t : float
        Time of the sample (s).
    s : float
        Arc length of the sample (m).
    """

    joint: int
    quantity: str
    ratio: float
    sample: int
    t: float
    s: float

    def describe(self) -> str:
        """One line in the paper's units, e.g. ``"A4 jerk at 1.3 x its limit (t = ...)"``."""
        who = f"A{self.joint} {self.quantity}" if self.joint else self.quantity.replace("_", " ")
        where = (
            f"t = {self.t:.4f} s, s = {self.s * 1e3:.3f} mm"
            if self.sample >= 0
            else (f"s = {self.s * 1e3:.3f} mm")
        )
        ratio = f"{self.ratio:.6g}"
        if ratio == "1" and self.ratio != 1.0:  # say which side of the limit it is on
            ratio = f"{self.ratio:.10g}"
        return f"{who} at {ratio} x its limit ({where})"


@dataclass(frozen=True)
class FeedrateEvaluation:
    """One trial plan: its limits, duration and worst ratio.

    Attributes
    ----------
    feedrate, acceleration, jerk : float
        F (m/s), A_m (m/s^2), J_m (m/s^3) of the S-curve.
    duration : float
        Machining time (s).
    samples : int
        Samples on the 1 kHz grid.
    binding : BindingConstraint
        The largest ratio over all joints, quantities and samples.
    ratios : ndarray, shape (6, 4)
        Largest ratio per joint (rows A1..A6) and quantity (position, velocity, acceleration,
        jerk) over the checked samples. When cruise samples were skipped
        (:mod:`nurbsplan.optimize.cruise`), an entry below ``binding.ratio - SKIP_MARGIN`` may
        be smaller than over all samples; ``binding`` is always exact.
    checked : int
        Samples checked (``samples`` unless cruise samples were proven not to bind).
    """

    feedrate: float
    acceleration: float
    jerk: float
    duration: float
    samples: int
    binding: BindingConstraint
    ratios: Array
    checked: int = -1

    def __post_init__(self) -> None:
        if self.checked < 0:
            object.__setattr__(self, "checked", self.samples)

    @property
    def feasible(self) -> bool:
        """Every ratio <= 1."""
        return self.binding.ratio <= 1.0


KNOT_SIDE_RTOL = 1e-11
"""One-sided limits at a knot are taken this fraction of the parameter domain inside the span:
the s-derivatives then move by about |q^(4)| 1e-11 |C_u| (picometres), far below TABLE_RTOL."""

GRID_RTOL = 1e-9
"""Round-off absorbed when counting grid samples: N = ceil(duration / T - GRID_RTOL) + 1
(docs/architecture.md, *Sample grid*)."""


def grid_size(duration: float, period: float) -> int:
    """Samples N = ceil(duration / T - GRID_RTOL) + 1 on the grid of a motion of ``duration``."""
    return int(np.ceil(duration / period - GRID_RTOL)) + 1


def grid_times(duration: float, period: float) -> Array:
    """The 1 kHz grid ``t_k = k T``, ``k = 0 .. ceil(duration / T) - 1 + 1`` (s), shape (N,)."""
    return np.arange(grid_size(duration, period), dtype=float) * float(period)


@dataclass(frozen=True)
class SampledPlan:
    """A trial's 1 kHz joint trajectory: ``t, s, a, j`` shape (N,) (s, m, m/s^2, m/s^3: the
    law's time, arc length, tangential acceleration and jerk) and ``q, qd, qdd, qddd`` shape
    (N, 6) (rad/s^k).

    ``index`` (N,) is each row's sample number on the grid. A plan of selected samples has a
    row of NaN (index -1) between non-consecutive runs, so that no finite difference spans a
    gap: :func:`~nurbsplan.limits.check_limits` ignores the NaN values that follow it.
    """

    profile: SCurveProfile
    t: Array
    s: Array
    a: Array
    j: Array
    q: Array
    qd: Array
    qdd: Array
    qddd: Array
    index: NDArray[np.intp]


@dataclass(frozen=True)
class FeedrateProblem:
    """Everything a constant-feedrate trial needs that does not depend on (F, A_m, J_m).

    Attributes
    ----------
    table : JointPathTable
        The joint path q(s) and its s-derivatives, tabulated once.
    limits : JointLimits
        Joint position range (rad) and velocity, acceleration, jerk limits (rad/s^k).
    period : float
        Sampling period T (s), default 1 ms (the paper).
    bounds : CruiseBounds, optional
        Cruise-phase bounds of the table (computed from it when not given).
    """

    table: JointPathTable
    limits: JointLimits
    period: float = 1e-3
    bounds: CruiseBounds | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.bounds is None:
            object.__setattr__(self, "bounds", cruise_bounds(self.table, self.limits))

    @property
    def length(self) -> float:
        """Path length L (m)."""
        return self.table.length

    def profile(self, feedrate: float, acceleration: float, jerk: float) -> SCurveProfile:
        """The S-curve over the path (``nurbsplan.profile.plan_scurve``)."""
        return plan_scurve(self.length, feedrate, acceleration, jerk)

    def duration(self, feedrate: float, acceleration: float, jerk: float) -> float:
        """Machining time (s) of the S-curve: the objective, closed form and cheap."""
        return self.profile(feedrate, acceleration, jerk).duration

    def sample(
        self,
        feedrate: float,
        acceleration: float,
        jerk: float,
        index: NDArray[np.intp] | None = None,
    ) -> SampledPlan:
        """The 1 kHz joint trajectory of the S-curve at (F, A_m, J_m), by the chain rule.

        ``index`` (sorted sample numbers) selects samples; default: all of them.
        """
        return self._sample(self.profile(feedrate, acceleration, jerk), index)

    def _sample(self, profile: SCurveProfile, index: NDArray[np.intp] | None) -> SampledPlan:
        n = grid_size(profile.duration, self.period)
        k = np.arange(n, dtype=np.intp) if index is None else np.asarray(index, dtype=np.intp)
        t = np.asarray(k * float(self.period), dtype=np.float64)
        state = profile.evaluate(t)
        s = np.clip(state.s, 0.0, self.length)
        q, q1, q2, q3 = self.table.evaluate(s)
        v, a, j = state.v[:, None], state.a[:, None], state.j[:, None]
        qd = q1 * v
        qdd = q2 * v * v + q1 * a
        qddd = q3 * (v * v * v) + 3.0 * q2 * (v * a) + q1 * j
        gaps = np.flatnonzero(np.diff(k) > 1) + 1
        if gaps.size == 0:
            return SampledPlan(profile, t, s, state.a, state.j, q, qd, qdd, qddd, k)
        # row i goes to i + (gaps before it); the rows left over are the NaN separators
        rows = np.arange(k.size) + np.searchsorted(gaps, np.arange(k.size), side="right")
        size = k.size + gaps.size

        def spread(x: Array) -> Array:
            out = np.full((size,) + x.shape[1:], np.nan)
            out[rows] = x
            return out

        index = np.full(size, -1, dtype=np.intp)
        index[rows] = k
        return SampledPlan(
            profile, spread(t), spread(s), spread(state.a), spread(state.j), spread(q),
            spread(qd), spread(qdd), spread(qddd), index,
        )  # fmt: skip

    def check(self, plan: SampledPlan) -> tuple[Array, BindingConstraint]:
        """Largest ratio per joint and quantity (shape (6, 4)) and the worst one overall.

        The joint limits are checked by :func:`nurbsplan.limits.check_limits` (analytic values
        and backward finite differences from rest, the worse of the two); the tangential
        ``|a| <= A_m``, ``|j| <= J_m`` of the law here.
        """
        trajectory = JointTrajectory(
            t=plan.t,
            s=plan.s,
            u=np.full(plan.t.shape, np.nan),  # the table does not carry u; s locates samples
            q=plan.q,
            qd=plan.qd,
            qdd=plan.qdd,
            qddd=plan.qddd,
            period=self.period,
        )
        report = check_limits(trajectory, self.limits, tolerance=0.0)
        ratios = np.ascontiguousarray(report.ratio.T)
        quantity, joint = np.unravel_index(int(np.argmax(report.ratio)), report.ratio.shape)
        worst = BindingConstraint(
            joint=int(joint) + 1,
            quantity=QUANTITIES[int(quantity)],
            ratio=float(report.ratio[quantity, joint]),
            sample=int(plan.index[report.index[quantity, joint]]),
            t=float(report.t[quantity, joint]),
            s=float(report.s[quantity, joint]),
        )
        prof = plan.profile
        path = (
            ("path_acceleration", np.abs(plan.a) / prof.acceleration),
            ("path_jerk", np.abs(plan.j) / prof.jerk),
        )
        for name, r in path:
            i = int(np.argmax(np.nan_to_num(r, nan=-np.inf)))
            if r[i] > 1.0 + PATH_LIMIT_RTOL and r[i] > worst.ratio:
                worst = BindingConstraint(
                    0, name, float(r[i]), int(plan.index[i]), float(plan.t[i]), float(plan.s[i])
                )
        return ratios, worst

    def evaluate(
        self, feedrate: float, acceleration: float, jerk: float, exhaustive: bool = False
    ) -> FeedrateEvaluation:
        """One trial: sample the plan at (F, A_m, J_m) and check every limit.

        By default the cruise samples that provably cannot bind are skipped
        (:mod:`nurbsplan.optimize.cruise`: two passes, the ramps and the intervals with the
        largest bounds first, then every sample whose bound is not below the largest ratio
        found); ``binding`` is the same as with ``exhaustive=True``, which checks every sample.
        """
        profile = self.profile(feedrate, acceleration, jerk)
        n = grid_size(profile.duration, self.period)
        index = None
        if not exhaustive and self.bounds is not None:
            ratio = self.bounds.interval_ratio(float(profile.v[3]))
            first = cruise_samples(self.bounds, profile, self.period, n, ratio=ratio)
            if first is not None:
                threshold = self.check(self._sample(profile, first))[1].ratio
                index = cruise_samples(self.bounds, profile, self.period, n, threshold, ratio)
        plan = self._sample(profile, index)
        ratios, worst = self.check(plan)
        return FeedrateEvaluation(
            feedrate=feedrate,
            acceleration=acceleration,
            jerk=jerk,
            duration=profile.duration,
            samples=n,
            binding=worst,
            ratios=ratios,
            checked=int(np.count_nonzero(plan.index >= 0)),
        )

    def rest_jerk_bound(self, jerk: float) -> BindingConstraint:
        """Feedrate-independent jerk ratio ``max_i |q_i'(s_end)| J_m / J_i`` at s = 0 and L.

        Every S-curve holds jerk ``+-J_m`` at rest at both ends (``sd = sdd = 0``), where
        ``qddd = q'(s) J_m`` for every F: a ratio > 1 proves no constant feedrate works.
        """
        ends = np.array([0.0, self.length])
        q1 = self.table.evaluate(ends)[1]
        ratio = np.abs(q1) * jerk / self.limits.jerk  # (2, 6)
        end, joint = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
        return BindingConstraint(
            int(joint) + 1, "jerk", float(ratio[end, joint]), -1, float("nan"), float(ends[end])
        )


def feedrate_problem(
    curve: NurbsCurve,
    robot: RobotModel,
    placement: Placement,
    period: float = 1e-3,
    arc: ArcLength | None = None,
    nodes: int = 257,
    options: IkOptions | None = None,
) -> FeedrateProblem:
    """Tabulate the joint path of ``curve`` for ``robot`` at ``placement`` once, for many trials.

    Parameters
    ----------
    curve : NurbsCurve
        Tool path (m, workpiece frame).
    robot : RobotModel
        Kinematics and limits (``robot.limits``).
    placement : Placement
        Where the workpiece and tool are (``nurbsplan.robot.placement``).
    period : float
        Sampling period T (s), > 0.
    arc : ArcLength, optional
        Arc-length table of ``curve`` (computed if not given).
    nodes : int
        First node count of the table (refined until :data:`TABLE_RTOL` holds).
    options : IkOptions, optional
        IK branch choice; pass the scenario's anchored options so that every evaluation of
        the path picks the same branch and the same 2 pi shift of each joint.

    Returns
    -------
    FeedrateProblem

    Raises
    ------
    InvalidInputError
        Bad period, or a joint path the table cannot represent to its tolerance.
    UnreachableError
        The path leaves the workspace (from the IK).
    """
    if not (np.isfinite(period) and period > 0):
        raise InvalidInputError(f"period is {period!r}; expected a finite period > 0 (s)")
    arc = arc if arc is not None else arc_length(curve)
    knots = np.asarray(curve.breakpoints, dtype=float)[1:-1]
    u_lo, u_hi = curve.domain
    nudge = KNOT_SIDE_RTOL * (u_hi - u_lo)
    s_breaks = np.asarray(arc.s_of_u(knots), dtype=float) if knots.size else np.zeros(0)

    def source(s: Array, side: Array) -> tuple[Array, Array, Array, Array]:
        u = np.asarray(arc.u_of_s(s), dtype=float)
        # at a knot the third s-derivative jumps: take the one-sided limit asked for
        at = np.flatnonzero(np.isin(s, s_breaks) & (side != 0))
        if at.size:
            k = np.searchsorted(s_breaks, s[at])
            u[at] = knots[k] + side[at] * nudge
        c = curve_derivatives_s(curve, u, order=4)
        path = joint_path_from_points(
            robot, placement, s, c[0], c[1], c[2], c[3], c[4], options=options
        )
        return path.q, path.q_s, path.q_ss, path.q_sss

    table = tabulate_path(source, arc.length, breaks=s_breaks, nodes=nodes)
    return FeedrateProblem(table, robot.limits, period)
