"""Benchmark of the constant-feedrate optimiser on the paper's star at the default placement.

Prints: the table build time, the cost of one trial on the table against the same trial with
the joint path recomputed by IK at every sample (the peer: what a search without the
feedrate-independent table would pay), the pattern search's own time and evaluation counts,
and the whole optimisation (search + scan + bisection + checks).

Run: ``/work/venv/bin/python benchmarks/bench_optimize.py`` from the repository root.
"""

from __future__ import annotations

import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from nurbsplan.arclength import arc_length  # noqa: E402
from nurbsplan.examples import star  # noqa: E402
from nurbsplan.optimize.constant import (  # noqa: E402
    FEEDRATE_BOUNDS,
    INITIAL_FEEDRATE,
    PAPER_ACCELERATION,
    PAPER_JERK,
    optimal_constant_feedrate,
)
from nurbsplan.optimize.feasibility import FeedrateProblem, feedrate_problem  # noqa: E402
from nurbsplan.optimize.pattern_search import pattern_search  # noqa: E402
from nurbsplan.robot.joint_path import joint_path  # noqa: E402
from nurbsplan.robot.model import kr16_2  # noqa: E402
from nurbsplan.robot.placement import paper_placement  # noqa: E402


def best_of(fn, repeats: int = 7) -> float:  # noqa: ANN001
    """Smallest wall time of ``repeats`` calls (s): the least disturbed by other load."""
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return float(best)


def main() -> None:
    curve, robot, placement = star(), kr16_2(), paper_placement()
    arc = arc_length(curve)
    t0 = time.perf_counter()
    problem = feedrate_problem(curve, robot, placement, arc=arc)
    t_table = time.perf_counter() - t0
    a, j = PAPER_ACCELERATION, PAPER_JERK
    result = optimal_constant_feedrate(problem)
    f_star = result.feedrate if result.feasible else 0.08

    t_trial = best_of(lambda: problem.evaluate(f_star, a, j))
    plan = problem.sample(f_star, a, j)

    def direct_trial() -> None:
        path = joint_path(curve, robot, placement, plan.s, arc=arc)
        FeedrateProblem(problem.table, problem.limits).check(plan)
        del path

    t_direct = best_of(direct_trial, repeats=3)

    def search_only() -> None:
        cache: dict[float, float] = {}

        def ratio(x: np.ndarray) -> float:
            f = float(np.exp(x[0]))
            if f not in cache:
                cache[f] = problem.evaluate(f, a, j).binding.ratio
            return cache[f] - 1.0

        pattern_search(
            lambda x: problem.duration(float(np.exp(x[0])), a, j),
            [np.log(INITIAL_FEEDRATE)],
            [np.log(FEEDRATE_BOUNDS[0])],
            [np.log(FEEDRATE_BOUNDS[1])],
            constraints=ratio,
        )

    t_search = best_of(search_only, repeats=3)
    t_all = best_of(lambda: optimal_constant_feedrate(problem), repeats=3)
    print(
        f"machine: {platform.processor() or platform.machine()}, python {platform.python_version()}"
    )
    print(f"date: {time.strftime('%Y-%m-%d')}")
    print(
        f"star length {arc.length * 1e3:.4f} mm; table {problem.table.s_nodes.size} nodes, "
        f"midpoint error {problem.table.midpoint_error.max():.2e}, built in {t_table:.3f} s"
    )
    print(f"status {result.status}; {result.message}")
    print(
        f"one trial at F* ({plan.t.size} samples): table {t_trial * 1e3:.2f} ms, "
        f"direct IK {t_direct * 1e3:.2f} ms, ratio direct/table {t_direct / t_trial:.1f}"
    )
    print(
        f"pattern search: {result.iterations} iterations, {result.evaluations} objective "
        f"evaluations, {result.constraint_evaluations} trajectory checks, {t_search:.3f} s"
    )
    print(
        f"whole optimisation (search + scan + bisection + checks): {t_all:.3f} s "
        f"(scan {result.scan.feedrates.size} + bisection {result.scan.bisection_evaluations})"
    )


if __name__ == "__main__":
    main()
