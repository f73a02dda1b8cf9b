"""The pipeline as a Python API: a few calls from a job or a scenario to verified results.

>>> import nurbsplan
>>> scenario = nurbsplan.paper_scenario()                 # or nurbsplan.load_scenario("job.toml")
>>> constant = nurbsplan.plan_constant(scenario)          # the paper's pattern search
>>> variable = nurbsplan.plan_variable_feedrate(scenario) # beyond the paper
>>> report = nurbsplan.check(variable.plan.joints, scenario.limits)
>>> sim = nurbsplan.simulate_plan(scenario, constant.plan)  # PID computed torque (Eq. 3)

Every plan is verified by the same sample-by-sample limit check
(:func:`nurbsplan.pipeline.verify_law`); ``outcome.plan`` is ``None`` only when the planner
reports infeasibility, and its ``result.message`` then says why.
"""

from __future__ import annotations

from pathlib import Path

from nurbsplan.jobs import load_job
from nurbsplan.limits import LimitReport, check_limits
from nurbsplan.pipeline import (
    ConstantOutcome,
    SimulationOutcome,
    VariableOutcome,
    VerifiedPlan,
    plan_constant,
    plan_variable_feedrate,
    simulate_plan,
    verify_law,
)
from nurbsplan.robot.joint_path import JointTrajectory
from nurbsplan.robot.model import JointLimits
from nurbsplan.scenario import Scenario, paper_scenario, scenario_from_job


def load_scenario(job_file: str | Path) -> Scenario:
    """Read a job file (``examples/job.toml`` documents every field) into a scenario."""
    return scenario_from_job(load_job(job_file))


def check(trajectory: JointTrajectory, limits: JointLimits) -> LimitReport:
    """Check a joint trajectory at every sample against joint limits (the paper's Eq. 2)."""
    return check_limits(trajectory, limits)


__all__ = [
    "ConstantOutcome",
    "LimitReport",
    "Scenario",
    "SimulationOutcome",
    "VariableOutcome",
    "VerifiedPlan",
    "check",
    "load_scenario",
    "paper_scenario",
    "plan_constant",
    "plan_variable_feedrate",
    "scenario_from_job",
    "simulate_plan",
    "verify_law",
]
