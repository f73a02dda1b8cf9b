"""The planner on a robot: a NURBS tool path at a placement, and the end-to-end check.

:func:`robot_path` turns ``(curve, robot, placement)`` into the planner's path function: the
joint path is the robot module's (:func:`nurbsplan.robot.joint_path.joint_path_from_points` on
the curve's arc-length derivatives) evaluated wherever the planner asks (closed-form IK plus
analytic Jacobian derivatives, no table), the curvature is ``|C' x C''|`` from the same
derivatives, and the breaks are the arc lengths of the curve's interior
knots (a cubic NURBS is only C2 there, so ``q'''`` jumps).

:func:`check_on_robot` is the independent final word shared with the constant-feedrate plan:
exact interpolation of the law at the sample period (:func:`nurbsplan.interpolate.
interpolate_exact`), IK at every sample (:func:`nurbsplan.robot.joint_path.joint_trajectory`)
and :func:`nurbsplan.limits.check_limits` (position range, velocity, acceleration, jerk; the
analytic derivatives and the finite differences of the sampled ``q``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from nurbsplan.arclength import ArcLength, arc_length
from nurbsplan.interpolate import interpolate_exact
from nurbsplan.limits import LIMIT_RTOL, LimitReport, check_limits
from nurbsplan.nurbs import NurbsCurve
from nurbsplan.robot.branch import IkOptions
from nurbsplan.robot.joint_path import (
    JointTrajectory,
    curve_derivatives_s,
    joint_path,
    joint_path_from_points,
    joint_trajectory,
)
from nurbsplan.robot.model import JointLimits, RobotModel
from nurbsplan.robot.placement import Placement
from nurbsplan.variable.limits import VariableLimits
from nurbsplan.variable.path import PathDerivatives, PathFunction
from nurbsplan.variable.verify import LawLike


def pin_branch(
    curve: NurbsCurve,
    robot: RobotModel,
    placement: Placement,
    arc: ArcLength | None = None,
    options: IkOptions | None = None,
) -> IkOptions:
    """IK options that fix the branch the whole path follows.

    :func:`~nurbsplan.robot.joint_path.joint_path` picks the branch (and the 2 pi shifts of the
    wrist joints) at the first sample of each call, so calls starting at different arc lengths
    could follow different branches. This applies the robot module's rule once, from ``s = 0``,
    and returns options with that ``configuration`` and the start's joint angles as ``seed``.
    """
    base = options if options is not None else IkOptions()
    if base.configuration is not None and base.seed is not None:
        return base
    table = arc if arc is not None else arc_length(curve)
    probe = joint_path(curve, robot, placement, np.linspace(0.0, table.length, 65), arc=table,
                       options=base)
    return replace(base, configuration=probe.configuration,
                   seed=tuple(float(x) for x in probe.q[0]))


def robot_path(
    curve: NurbsCurve,
    robot: RobotModel,
    placement: Placement,
    arc: ArcLength | None = None,
    options: IkOptions | None = None,
) -> PathFunction:
    """The joint path of ``curve`` on ``robot`` at ``placement`` as a :class:`PathFunction`.

    Parameters
    ----------
    curve : NurbsCurve
        Tool path (m, workpiece frame).
    robot : RobotModel
        Kinematics (the limits are passed separately, see :func:`robot_limits`).
    placement : Placement
        Workpiece and tool frames.
    arc : ArcLength, optional
        The curve's arc-length table (built if not given).
    options : IkOptions, optional
        IK branch choice (default: the robot module's rule at ``s = 0``). The branch is pinned
        (:func:`pin_branch`) so every evaluation follows the same one; give
        :func:`check_on_robot` the same pinned options.
    """
    table = arc if arc is not None else arc_length(curve)
    knots = np.asarray(curve.breakpoints, dtype=float)[1:-1]
    breaks = np.asarray(table.s_of_u(knots), dtype=float) if knots.size else np.empty(0)
    options = pin_branch(curve, robot, placement, table, options)

    def joints(s: NDArray[np.float64]) -> PathDerivatives:
        # one u(s) solve per call: the joint path and the curvature share the derivatives
        c, c1, c2, c3, c4 = curve_derivatives_s(curve, table.u_of_s(s), order=4)
        jp = joint_path_from_points(robot, placement, s, c, c1, c2, c3, c4, options=options)
        kappa = np.linalg.norm(np.cross(c1, c2), axis=1)  # |C' x C''| with |C'| = 1 in s
        return PathDerivatives(s, jp.q, jp.q_s, jp.q_ss, jp.q_sss, kappa)

    return PathFunction(float(table.length), joints, None, breaks)


def robot_limits(
    joint: JointLimits,
    feedrate: float,
    acceleration: float,
    jerk: float,
    chord_error: float | None = None,
    normal_acceleration: float | None = None,
) -> VariableLimits:
    """:class:`VariableLimits` from a robot's joint limits and the tool-path limits (SI).

    The position range is not a planner limit (the joint path already lies inside it, or
    :func:`~nurbsplan.robot.joint_path.joint_path` raises); :func:`check_on_robot` checks it.
    """
    return VariableLimits(
        joint_velocity=joint.velocity,
        joint_acceleration=joint.acceleration,
        joint_jerk=joint.jerk,
        feedrate=feedrate,
        acceleration=acceleration,
        jerk=jerk,
        chord_error=chord_error,
        normal_acceleration=normal_acceleration,
    )


@dataclass(frozen=True, eq=False)
class RobotCheck:
    """The end-to-end check of a law on a robot: the joint trajectory and its limit report."""

    trajectory: JointTrajectory
    report: LimitReport

    @property
    def passed(self) -> bool:
        return self.report.passed


def check_on_robot(
    law: LawLike,
    curve: NurbsCurve,
    robot: RobotModel,
    placement: Placement,
    period: float = 1e-3,
    arc: ArcLength | None = None,
    tolerance: float = LIMIT_RTOL,
    options: IkOptions | None = None,
) -> RobotCheck:
    """Interpolate ``law`` exactly, run the IK at every sample and check ``robot.limits``."""
    table = arc if arc is not None else arc_length(curve)
    cart = interpolate_exact(curve, law, period=period, arc=table)
    traj = joint_trajectory(cart, robot, placement, curve, options=options)
    return RobotCheck(traj, check_limits(traj, robot.limits, tolerance=tolerance))
