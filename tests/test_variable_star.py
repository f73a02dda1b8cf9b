"""The variable-feedrate planner on the paper scenario: the star on the KR 16-2.

Oracles: the robot module's end-to-end check (exact interpolation, IK at every 1 kHz sample,
check_limits), the constant-feedrate optimum of nurbsplan.optimize (issue 5) and toppra's
jerk-free lower bound.
"""

from __future__ import annotations

import numpy as np
import pytest

from nurbsplan.arclength import arc_length
from nurbsplan.examples import star
from nurbsplan.nurbs import NurbsCurve
from nurbsplan.optimize import feedrate_problem, optimal_constant_feedrate
from nurbsplan.robot.model import kr16_2
from nurbsplan.robot.placement import Placement, paper_placement
from nurbsplan.variable import plan_variable
from nurbsplan.variable.robot_path import check_on_robot, pin_branch, robot_limits, robot_path

#: Issue 7's target: variable-feedrate time at most this fraction of the constant optimum.
TARGET_RATIO = 0.65


@pytest.fixture(scope="module")
def scenario():
    curve, robot, placement = star(), kr16_2(), paper_placement()
    arc = arc_length(curve)
    ik = pin_branch(curve, robot, placement, arc)
    path = robot_path(curve, robot, placement, arc, ik)
    limits = robot_limits(robot.limits, feedrate=1.0, acceleration=0.5, jerk=20.0)
    return curve, robot, placement, arc, ik, path, limits, plan_variable(path, limits)


def test_star_plan_holds_every_limit_at_every_sample_on_the_robot(scenario):
    curve, robot, placement, arc, ik, path, limits, plan = scenario
    assert plan.feasible, plan.message
    check = check_on_robot(plan.law, curve, robot, placement, arc=arc, options=ik)
    assert check.passed, check.report.summary()
    # the planner's own check and the robot's agree on the worst joint ratio
    ours = max(w.ratio for w in plan.check.worst if w.quantity.startswith("joint"))
    assert check.report.max_ratio == pytest.approx(ours, rel=1e-4)


def test_star_beats_the_constant_feedrate_optimum(scenario):
    curve, robot, placement, arc, ik, path, limits, plan = scenario
    constant = optimal_constant_feedrate(feedrate_problem(curve, robot, placement, arc=arc))
    assert constant.feedrate == pytest.approx(0.0893166, rel=1e-4)  # docs/optimisation.md
    assert plan.duration <= TARGET_RATIO * constant.duration


def test_star_is_above_the_jerk_free_lower_bound(scenario):
    pytest.importorskip("toppra")
    from nurbsplan.variable.lower_bound import toppra_lower_bound

    *_, path, limits, plan = scenario
    bound = toppra_lower_bound(path, limits)
    assert bound.duration <= plan.duration
    assert not bound.check.passed  # it ignores jerk


@pytest.mark.parametrize("seed", [11, 12])
def test_star_at_seeded_random_placements_holds_every_limit(seed):
    rng = np.random.default_rng(seed)
    frame = np.eye(4)
    angle = rng.uniform(-0.5, 0.5)
    frame[:2, :2] = [[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]]
    frame[:3, 3] = [rng.uniform(0.75, 0.95), rng.uniform(-0.2, 0.2), rng.uniform(0.6, 0.9)]
    curve, robot, placement = star(), kr16_2(), Placement(workpiece_in_base=frame)
    arc = arc_length(curve)
    ik = pin_branch(curve, robot, placement, arc)
    limits = robot_limits(robot.limits, feedrate=1.0, acceleration=0.5, jerk=20.0)
    plan = plan_variable(robot_path(curve, robot, placement, arc, ik), limits)
    assert plan.feasible, plan.message
    check = check_on_robot(plan.law, curve, robot, placement, arc=arc, options=ik)
    assert check.passed, check.report.summary()


def _random_curve(rng: np.random.Generator) -> NurbsCurve:
    """A planar cubic NURBS with 7 control points in a 0.12 m square, random weights."""
    n = 7
    points = np.zeros((n, 3))
    points[:, 0] = np.sort(rng.uniform(0.0, 0.12, n))
    points[:, 1] = rng.uniform(-0.06, 0.06, n)
    inner = np.sort(rng.uniform(0.15, 0.85, n - 4))
    knots = np.concatenate([[0.0] * 4, inner, [1.0] * 4])
    return NurbsCurve(3, knots, points, rng.uniform(0.7, 1.5, n))


@pytest.mark.parametrize("seed", [21, 22])
def test_seeded_random_curves_hold_every_limit(seed):
    rng = np.random.default_rng(seed)
    curve, robot = _random_curve(rng), kr16_2()
    frame = np.eye(4)
    frame[:3, 3] = [rng.uniform(0.7, 0.9), rng.uniform(-0.15, 0.15), rng.uniform(0.6, 0.9)]
    placement = Placement(workpiece_in_base=frame)
    arc = arc_length(curve)
    ik = pin_branch(curve, robot, placement, arc)
    limits = robot_limits(robot.limits, feedrate=0.5, acceleration=0.5, jerk=20.0)
    plan = plan_variable(robot_path(curve, robot, placement, arc, ik), limits)
    assert plan.feasible, plan.message
    check = check_on_robot(plan.law, curve, robot, placement, arc=arc, options=ik)
    assert check.passed, check.report.summary()
