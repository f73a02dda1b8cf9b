"""The paper's scenario from Python: plan, check, simulate (run by the tests).

Run it with ``python examples/api.py``; it prints the numbers of the README's reproduction table.
"""

from __future__ import annotations

import nurbsplan


def main() -> None:
    scenario = nurbsplan.paper_scenario()
    constant = nurbsplan.plan_constant(scenario)
    variable = nurbsplan.plan_variable_feedrate(scenario)
    if constant.plan is None or variable.plan is None:
        raise SystemExit(constant.result.message + " / " + variable.result.message)
    print(f"path length        {scenario.arc.length * 1e3:.3f} mm")
    print(f"constant F*        {constant.result.feedrate * 1e3:.4f} mm/s "
          f"(paper: 89.035 mm/s), {constant.plan.duration:.4f} s")
    print(f"variable feedrate  {variable.plan.duration:.4f} s "
          f"({variable.plan.duration / constant.plan.duration:.3f} x constant)")
    report = nurbsplan.check(variable.plan.joints, scenario.limits)
    print(f"variable plan check: {report.summary()}")
    sim = nurbsplan.simulate_plan(scenario, constant.plan)
    print(f"max contour error after the transient {sim.contour.max_after_transient * 1e6:.2f} um "
          f"(paper: 67.2 um overall)")


if __name__ == "__main__":
    main()
