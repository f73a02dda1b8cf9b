"""Inverse kinematics of 10,000 poses: nurbsplan's vectorised OPW against py-opw-kinematics.

Same KR 16-2 parameters, same seeded poses (FK of random joint vectors within the position
limits), in one process. Timed (best of ``--repeat``):

- ours, all 8 solutions (:func:`nurbsplan.robot.opw.opw_inverse`) and one slot
  (:func:`nurbsplan.robot.opw.opw_inverse_branch`, what a path follower uses);
- py-opw-kinematics (Rust): ``Robot.inverse`` called once per pose (its per-pose API, all
  solutions of one pose), ``Robot.reach`` (all 8 slots of every pose in one call; it also
  computes a Jacobian SVD per branch) and ``Robot.batch_inverse`` (one ranked solution per pose
  in one call).

It checks that both sides' 8 solutions agree (to 1e-9 rad, modulo 2 pi) before timing, and
prints per-pose times and the ratios. Also times the joint path of the paper's star (IK plus
analytic derivatives) on a 7000-sample grid.

Run:  /work/venv/bin/python benchmarks/bench_ik.py [--poses 10000] [--repeat 5]
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from py_opw_kinematics import KinematicModel, RigidTransform, Robot

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from nurbsplan.arclength import arc_length  # noqa: E402
from nurbsplan.examples import star  # noqa: E402
from nurbsplan.robot.joint_path import (  # noqa: E402
    curve_derivatives_s,
    joint_path,
    joint_path_from_points,
)
from nurbsplan.robot.model import kr16_2  # noqa: E402
from nurbsplan.robot.opw import opw_forward, opw_inverse, opw_inverse_branch  # noqa: E402
from nurbsplan.robot.placement import paper_placement  # noqa: E402


def best(fn: Callable[[], object], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=10_000)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()

    robot = kr16_2()
    opw = robot.opw
    rng = np.random.default_rng(2014)
    q = rng.uniform(robot.limits.lower, robot.limits.upper, (args.poses, 6))
    poses = opw_forward(opw, q)
    peer = Robot(
        KinematicModel(
            a1=opw.a1, a2=opw.a2, b=opw.b, c1=opw.c1, c2=opw.c2, c3=opw.c3, c4=opw.c4,
            offsets=tuple(opw.offsets), flip_axes=tuple(bool(s < 0) for s in opw.sign_corrections),
        ),
        degrees=False,
    )  # fmt: skip
    transforms = RigidTransform.from_matrix(poses)
    single = [transforms[k] for k in range(args.poses)]

    ours = opw_inverse(opw, poses)
    theirs = peer.reach(transforms).joints
    same_valid = np.array_equal(ours.valid, ~np.isnan(theirs[..., 0]))
    diff = np.remainder(ours.q - theirs + np.pi, 2 * np.pi) - np.pi
    worst = float(np.nanmax(np.abs(diff)))
    print(f"machine: {platform.processor() or platform.machine()}, {platform.platform()}, "
          f"python {platform.python_version()}, numpy {np.__version__}")  # fmt: skip
    print(f"{args.poses} poses; 8 solutions agree: validity {same_valid}, "
          f"max |dq| = {worst:.2e} rad")  # fmt: skip
    if not same_valid or worst > 1e-9:
        raise SystemExit("solutions differ: benchmark aborted")

    n = args.poses
    t_ours8 = best(lambda: opw_inverse(opw, poses), args.repeat)
    t_ours1 = best(lambda: opw_inverse_branch(opw, poses, 0), args.repeat)
    t_reach = best(lambda: peer.reach(transforms), args.repeat)
    t_batch = best(lambda: peer.batch_inverse(transforms), args.repeat)
    t_loop = best(lambda: [peer.inverse(pose) for pose in single], args.repeat)

    def row(name: str, seconds: float) -> None:
        print(f"  {name:<46s} {seconds * 1e3:9.2f} ms  {seconds / n * 1e6:8.3f} us/pose")

    print("ours:")
    row("opw_inverse (all 8 solutions)", t_ours8)
    row("opw_inverse_branch (one slot)", t_ours1)
    print("py-opw-kinematics:")
    row("Robot.inverse, one call per pose", t_loop)
    row("Robot.reach (all 8 slots, one call)", t_reach)
    row("Robot.batch_inverse (one solution, one call)", t_batch)
    print("ratios (peer time / ours, all 8 solutions):")
    print(f"  vs per-pose Robot.inverse: {t_loop / t_ours8:7.1f}x")
    print(f"  vs Robot.reach:            {t_reach / t_ours8:7.1f}x")
    print(f"  vs Robot.batch_inverse:    {t_batch / t_ours8:7.1f}x "
          f"(one slot of ours: {t_batch / t_ours1:.1f}x)")  # fmt: skip

    curve = star()
    arc = arc_length(curve)
    placement = paper_placement()
    s = np.linspace(0.0, arc.length, 7000)
    u = arc.u_of_s(s)
    derivs = curve_derivatives_s(curve, u, order=4)
    t_path = best(lambda: joint_path(curve, robot, placement, s, arc=arc), args.repeat)
    t_u = best(lambda: arc.u_of_s(s), args.repeat)
    t_c = best(lambda: curve_derivatives_s(curve, u, order=4), args.repeat)
    t_j = best(lambda: joint_path_from_points(robot, placement, s, *derivs), args.repeat)
    print("joint path of the star, 7000 samples:")
    print(f"  joint_path(curve, ...) total                 {t_path * 1e3:9.2f} ms")
    print(f"    ArcLength.u_of_s                           {t_u * 1e3:9.2f} ms")
    print(f"    curve_derivatives_s (C and 4 s-derivatives) {t_c * 1e3:8.2f} ms")
    print(f"    joint_path_from_points (IK, checks, rates) {t_j * 1e3:9.2f} ms")


if __name__ == "__main__":
    main()
