"""Issue 7 baselines in one run on the paper scenario (the star on the KR 16-2).

(a) the paper's constant-feedrate optimum (nurbsplan.optimize, issue 5);
(b) the jerk-free time-optimal lower bound from toppra (joint V, A, feedrate, A_m);
(c) the variable-feedrate plan (nurbsplan.variable).

Prints the three times and their ratios, the worst limit ratio of (a), (b), (c) at every 1 kHz
sample (robot end-to-end check for (a) and (c); the planner's sample check for (b), which has no
C2 law to interpolate), and the planning times (best of ``--repeat``). ``--plot DIR`` writes the
feedrate along the path against the velocity-limit curve (PNG and SVG).

Run: PYTHONPATH=src /work/venv/bin/python benchmarks/bench_variable.py [--repeat 3] [--plot DIR]
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import numpy as np

from nurbsplan.arclength import arc_length
from nurbsplan.examples import star
from nurbsplan.optimize import feedrate_problem, optimal_constant_feedrate
from nurbsplan.profile import plan_scurve
from nurbsplan.robot.model import kr16_2
from nurbsplan.robot.placement import paper_placement
from nurbsplan.variable import plan_variable
from nurbsplan.variable.lower_bound import toppra_lower_bound
from nurbsplan.variable.robot_path import check_on_robot, pin_branch, robot_limits, robot_path


def _best(fn, repeat):  # type: ignore[no-untyped-def]
    """Result and the best wall and CPU time (s) over ``repeat`` runs (the machine is shared:
    CPU time is the steadier number)."""
    best, best_cpu, out = np.inf, np.inf, None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        best = min(best, time.perf_counter() - t0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    return out, (best, best_cpu)


def _worst(check) -> str:  # type: ignore[no-untyped-def]
    q, j = check.report.worst
    return f"{check.report.max_ratio:.4f} (A{j + 1} {q})"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--plot", type=Path, default=None)
    args = ap.parse_args()
    curve, robot, placement = star(), kr16_2(), paper_placement()
    arc = arc_length(curve)
    ik = pin_branch(curve, robot, placement, arc)
    limits = robot_limits(robot.limits, feedrate=1.0, acceleration=0.5, jerk=20.0)
    path = robot_path(curve, robot, placement, arc, options=ik)
    q0 = np.degrees(path.evaluate(np.array([0.0])).q[0])
    print(f"machine: {platform.machine()} {platform.processor() or ''}, Python "
          f"{platform.python_version()}, {time.strftime('%Y-%m-%d')}")
    print(f"star: L = {arc.length * 1e3:.4f} mm, IK branch at s = 0: "
          f"{np.array2string(q0, precision=1)} deg")

    def constant():  # type: ignore[no-untyped-def]
        return optimal_constant_feedrate(feedrate_problem(curve, robot, placement, arc=arc))

    const, t_const = _best(constant, 1)
    const_law = plan_scurve(arc.length, const.feedrate, 0.5, 20.0)
    const_check = check_on_robot(const_law, curve, robot, placement, arc=arc, options=ik)
    bound, t_bound = _best(lambda: toppra_lower_bound(path, limits), args.repeat)
    plan, t_plan = _best(lambda: plan_variable(path, limits), args.repeat)
    plan_check = check_on_robot(plan.law, curve, robot, placement, arc=arc, options=ik)

    bound_acc = max(w.ratio for w in bound.check.worst if w.quantity == "joint_acceleration")
    bound_worst = max(bound.check.worst, key=lambda w: w.ratio)
    rows = [
        ("(a) constant F*", const.duration, t_const, _worst(const_check),
         f"F* = {const.feedrate * 1e3:.4f} mm/s"),
        ("(b) toppra, no jerk", bound.duration, t_bound,
         f"{bound_worst.ratio:.3g} ({bound_worst.quantity})", f"joint acc {bound_acc:.4f}"),
        ("(c) variable", plan.duration, t_plan, _worst(plan_check),
         f"{plan.iterations} LPs, {plan.repairs} repairs, feasible={plan.feasible}"),
    ]
    print(f"{'plan':22s} {'time (s)':>9s} {'/ (a)':>7s} {'/ (b)':>7s} "
          f"{'planning wall/cpu (s)':>22s}  worst 1 kHz ratio          note")
    for name, dur, tp, worst, note in rows:
        print(f"{name:22s} {dur:9.4f} {dur / const.duration:7.4f} {dur / bound.duration:7.4f} "
              f"{tp[0]:11.3f}/{tp[1]:.3f}  {worst:26s} {note}")
    print("binding (c):", ", ".join(
        f"{w.quantity}{'' if w.joint is None else f' A{w.joint + 1}'} {w.ratio:.4f}"
        for w in plan.binding))
    if args.plot is not None:
        _plot(args.plot, plan, const_law, bound, arc.length)


def _plot(out: Path, plan, const_law, bound, length: float) -> None:  # type: ignore[no-untyped-def]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(10, 4.5))
    c = plan.limit_curve
    ax.plot(c.s * 1e3, np.minimum(c.limit, 0.6) * 1e3, color="0.7", lw=1,
            label="velocity-limit curve at sdd = sddd = 0")
    for law, label, style in ((const_law, "(a) constant F*", "--"),
                              (bound.law, "(b) toppra (no jerk)", ":"),
                              (plan.law, "(c) variable", "-")):
        st = law.evaluate(np.linspace(0, law.duration, 3001))
        ax.plot(st.s * 1e3, st.v * 1e3, style, lw=1.4, label=f"{label}, {law.duration:.3f} s")
    ax.set_xlim(0, length * 1e3)
    ax.set_xlabel("arc length s (mm)")
    ax.set_ylabel("feedrate (mm/s)")
    ax.set_title("Star on the KR 16-2: feedrate along the path")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(out / f"variable_feedrate_star.{ext}", dpi=150)
    print(f"figure: {out / 'variable_feedrate_star.png'} (and .svg)")


if __name__ == "__main__":
    main()
