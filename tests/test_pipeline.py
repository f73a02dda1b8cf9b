"""The pipeline on small scenarios: plans are verified; C1 knots keep their jumps."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from nurbsplan import pipeline
from nurbsplan.jobs import parse_job
from nurbsplan.scenario import Scenario, scenario_from_job

C1_QUADRATIC = """
[path]
degree = 2
knots = [0, 0, 0, 0.5, 1, 1, 1]
control_points_mm = [[0, 0], [30, 20], [60, -20], [90, 0]]
"""


def _scenario(text: str) -> Scenario:
    return scenario_from_job(parse_job(tomllib.loads(text), "<test>", Path(".")))


def test_constant_plan_on_a_curve_whose_curvature_jumps() -> None:
    # Regression: the optimiser's joint-path table averaged the two one-sided q'' at a C1
    # knot (meant for round-off only) and its refinement then never converged.
    scenario = _scenario(C1_QUADRATIC)
    outcome = pipeline.plan_constant(scenario)
    assert outcome.plan is not None, outcome.result.message
    assert outcome.plan.feasible
    assert outcome.plan.report.max_ratio == pytest.approx(1.0, abs=1e-3)
    variable = pipeline.plan_variable_feedrate(scenario)
    assert variable.plan is not None and variable.plan.feasible
    assert variable.plan.duration <= outcome.plan.duration * (1 + 1e-6)


def test_joint_aware_plan_stays_inside_the_tangential_limits() -> None:
    scenario = _scenario(C1_QUADRATIC)
    outcome = pipeline.plan_constant(scenario, joint_aware=True)
    assert outcome.joint_aware is not None and outcome.joint_aware_plan is not None
    plan = outcome.joint_aware_plan
    assert plan.path_limits["acceleration"] <= scenario.acceleration
    assert plan.path_limits["jerk"] <= scenario.jerk
    assert plan.feasible
