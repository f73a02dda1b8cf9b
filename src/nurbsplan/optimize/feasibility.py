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

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from nurbsplan.arclength import ArcLength, arc_length
from nurbsplan.errors import InvalidInputError
from nurbsplan.interpolate import check_sample_count
from nurbsplan.limits import QUANTITIES as LIMIT_QUANTITIES
from nurbsplan.limits import check_limits
from nurbsplan.nurbs import NurbsCurve
from nurbsplan.optimize.path_table import JointPathTable, tabulate_path
from nurbsplan.profile import SCurveProfile, plan_scurve
from nurbsplan.robot.branch import IkOptions
from nurbsplan.robot.joint_path import (
    JointTrajectory,
    curve_derivatives_s,
    joint_path,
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
    "pinned_ik_options",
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
        return f"{who} at {self.ratio:.6g} x its limit ({where})"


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
        jerk).
    """

    feedrate: float
    acceleration: float
    jerk: float
    duration: float
    samples: int
    binding: BindingConstraint
    ratios: Array

    @property
    def feasible(self) -> bool:
        """Every ratio <= 1."""
        return self.binding.ratio <= 1.0


KNOT_SIDE_ULPS = 4
"""One-sided limits at a knot: the right-hand limit is the value at the knot itself (the curve
evaluates derivatives there from the right), the left-hand one is taken this many ulps of u
below it. The point then moves by ``KNOT_SIDE_ULPS ulp(u) |C_u|`` (1e-13 m even for a span
traversed at |C_u| = 100 m), so the node's value belongs to its s to round-off. A nudge
proportional to the domain (1e-11 of it, the first version) moved a short span's point by
nanometres (1.75e-9 m on a span with |C_u| = 175 m), an offset the table's refinement turned
into a second-derivative error growing as 1/h (regression test
``test_fuzz_pipeline.py::test_regression_table_converges_next_to_a_fast_span``)."""

GRID_RTOL = 1e-9
"""Round-off absorbed when counting grid samples: N = ceil(duration / T - GRID_RTOL) + 1
(docs/architecture.md, *Sample grid*)."""


def grid_times(duration: float, period: float) -> Array:
    """The 1 kHz grid ``t_k = k T``, ``k = 0 .. ceil(duration / T) - 1 + 1`` (s), shape (N,)."""
    check_sample_count(duration / period + 1.0, duration, period)  # before ceil: may be inf
    n = int(np.ceil(duration / period - GRID_RTOL)) + 1
    return np.arange(n, dtype=float) * float(period)


@dataclass(frozen=True)
class SampledPlan:
    """A trial's 1 kHz joint trajectory: ``t, s, a, j`` shape (N,) (s, m, m/s^2, m/s^3: the
    law's time, arc length, tangential acceleration and jerk) and ``q, qd, qdd, qddd`` shape
    (N, 6) (rad/s^k)."""

    profile: SCurveProfile
    t: Array
    s: Array
    a: Array
    j: Array
    q: Array
    qd: Array
    qdd: Array
    qddd: Array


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
    """

    table: JointPathTable
    limits: JointLimits
    period: float = 1e-3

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

    def sample(self, feedrate: float, acceleration: float, jerk: float) -> SampledPlan:
        """The 1 kHz joint trajectory of the S-curve at (F, A_m, J_m), by the chain rule."""
        profile = self.profile(feedrate, acceleration, jerk)
        t = grid_times(profile.duration, self.period)
        state = profile.evaluate(t)
        s = np.clip(state.s, 0.0, self.length)
        q, q1, q2, q3 = self.table.evaluate(s)
        v, a, j = state.v[:, None], state.a[:, None], state.j[:, None]
        qd = q1 * v
        qdd = q2 * v * v + q1 * a
        qddd = q3 * (v * v * v) + 3.0 * q2 * (v * a) + q1 * j
        return SampledPlan(profile, t, s, state.a, state.j, q, qd, qdd, qddd)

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
            sample=int(report.index[quantity, joint]),
            t=float(report.t[quantity, joint]),
            s=float(report.s[quantity, joint]),
        )
        prof = plan.profile
        path = (
            ("path_acceleration", np.abs(plan.a) / prof.acceleration),
            ("path_jerk", np.abs(plan.j) / prof.jerk),
        )
        for name, r in path:
            i = int(np.argmax(r))
            if r[i] > 1.0 + PATH_LIMIT_RTOL and r[i] > worst.ratio:
                worst = BindingConstraint(
                    0, name, float(r[i]), i, float(plan.t[i]), float(plan.s[i])
                )
        return ratios, worst

    def evaluate(self, feedrate: float, acceleration: float, jerk: float) -> FeedrateEvaluation:
        """One trial: sample the plan at (F, A_m, J_m) and check every limit."""
        plan = self.sample(feedrate, acceleration, jerk)
        ratios, worst = self.check(plan)
        return FeedrateEvaluation(
            feedrate=feedrate,
            acceleration=acceleration,
            jerk=jerk,
            duration=plan.profile.duration,
            samples=plan.t.size,
            binding=worst,
            ratios=ratios,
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


#: Samples of the probe that fixes the IK branch (:func:`pinned_ik_options`).
BRANCH_PROBE_SAMPLES = 65


def pinned_ik_options(
    curve: NurbsCurve,
    robot: RobotModel,
    placement: Placement,
    arc: ArcLength | None = None,
    options: IkOptions | None = None,
) -> IkOptions:
    """IK options that make every joint-path call follow the branch the path has from s = 0.

    :func:`~nurbsplan.robot.joint_path.joint_path` chooses the branch *and* each joint's 2 pi
    shift at the first sample of each call (the solution nearest the middle of the ranges).
    A call starting elsewhere can choose differently: with the tool down and the path at
    y = 0, joint 6 sits at +-180 deg and the nearest shift flips between calls, 360 deg apart
    (regression test ``test_fuzz_pipeline.py::test_regression_joint_6_at_180_degrees``).
    ``options`` that already fix both the configuration and the seed (a scenario's anchored
    ones) are returned as they are; otherwise the rule is applied once, from s = 0, and that
    configuration is returned with the start's joint angles as the seed.
    """
    base = options if options is not None else IkOptions()
    if base.configuration is not None and base.seed is not None:
        return base
    table = arc if arc is not None else arc_length(curve)
    s = np.linspace(0.0, table.length, BRANCH_PROBE_SAMPLES)
    probe = joint_path(curve, robot, placement, s, arc=table, options=base)
    return replace(
        base, configuration=probe.configuration, seed=tuple(float(x) for x in probe.q[0])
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
        the path picks the same branch and the same 2 pi shift of each joint (without them,
        :func:`pinned_ik_options` anchors the branch at s = 0).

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
    options = pinned_ik_options(curve, robot, placement, arc, options)
    knots = np.asarray(curve.breakpoints, dtype=float)[1:-1]
    s_breaks = np.asarray(arc.s_of_u(knots), dtype=float) if knots.size else np.zeros(0)

    def source(s: Array, side: Array) -> tuple[Array, Array, Array, Array]:
        u = np.asarray(arc.u_of_s(s), dtype=float)
        # at a knot the third s-derivative jumps: take the one-sided limit asked for
        at = np.flatnonzero(np.isin(s, s_breaks) & (side != 0))
        if at.size:
            k = np.searchsorted(s_breaks, s[at])
            left = side[at] < 0
            below = knots[k] - KNOT_SIDE_ULPS * np.spacing(knots[k])
            u[at] = np.where(left, below, knots[k])
        c = curve_derivatives_s(curve, u, order=4)
        path = joint_path_from_points(
            robot, placement, s, c[0], c[1], c[2], c[3], c[4], options=options
        )
        return path.q, path.q_s, path.q_ss, path.q_sss

    table = tabulate_path(source, arc.length, breaks=s_breaks, nodes=nodes)
    return FeedrateProblem(table, robot.limits, period)
