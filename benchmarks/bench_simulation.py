"""Closed-loop simulation speed and accuracy: nurbsplan's ZOH + RK4 loop against a peer.

Peer: the same sampled loop written the textbook way -- Eq. 3 as M(q) a + N(q, qd) from CRBA and
RNEA, and the plant integrated between samples by scipy's adaptive DOP853 (rtol 1e-10). It is
both the speed reference and the accuracy reference (it also checks the RK4 error).

Run:  /work/venv/bin/python benchmarks/bench_simulation.py [--period 1e-3] [--peer-samples 600]

Prints wall times, the real-time factor and the ratio against the peer (per sample, since the
peer is run on a prefix only: it is ~100x slower).
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from nurbsplan.dynamics import DynamicsModel, SimulationOptions, dynamics, simulate  # noqa: E402
from nurbsplan.dynamics.kinematics import offset_start  # noqa: E402

Q_PAPER = np.radians([0.0, -90.0714404, 123.360944, 0.0, 56.7104963, -180.0])


@dataclass(frozen=True)
class Motion:
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    period: float
    name: str


def synthetic(duration: float = 6.7, period: float = 1e-3) -> Motion:
    """q0 + dq sin^2(pi t / D) about the paper's start pose: a smooth 6.7 s stand-in."""
    dq = np.radians([5.0, 4.0, -4.0, 6.0, 5.0, 8.0])
    n = int(np.ceil(duration / period - 1e-9)) + 1
    t = np.arange(n) * period
    w = np.pi / duration
    s, c = np.sin(w * t)[:, None], np.cos(w * t)[:, None]
    return Motion(
        t, Q_PAPER + dq * s**2, dq * 2 * w * s * c, dq * 2 * w**2 * (c**2 - s**2), period,
        f"synthetic {duration} s",
    )


def desired_motion(period: float) -> Motion:
    """The paper's star at its optimal feedrate if the planner modules are available."""
    try:
        from star_trajectory import star_joint_trajectory  # type: ignore[import-not-found]
    except ImportError:
        return synthetic(period=period)
    traj = star_joint_trajectory(period)
    return Motion(traj.t, traj.q, traj.qd, traj.qdd, traj.period, "star (paper scenario)")


def peer(motion: Motion, samples: int) -> tuple[float, np.ndarray]:
    """Textbook loop: tau = M (qdd_d + kv e' + kp e + ki z) + N, plant by DOP853 per period."""
    dyn = dynamics()
    model, data = dyn.model, dyn.data
    q = offset_start(dyn, motion.q[0], np.array([1e-3, 0, 0]), np.eye(4))
    v = motion.qd[0].copy()
    z = np.zeros(6)
    e_prev = motion.q[0] - q
    out = np.empty((samples, 6))
    start = time.perf_counter()
    for k in range(samples):
        e = motion.q[k] - q
        if k:
            z += 0.5 * motion.period * (e_prev + e)
        e_prev = e
        m = pin.crba(model, data, q)
        m = np.triu(m) + np.triu(m, 1).T
        n = pin.nonLinearEffects(model, data, q, v)
        tau = m @ (motion.qdd[k] + 20.0 * (motion.qd[k] - v) + 100.0 * e + 500.0 * z) + n
        out[k] = q

        def rhs(_t: float, x: np.ndarray, tau: np.ndarray = tau) -> np.ndarray:
            return np.concatenate([x[6:], pin.aba(model, data, x[:6], x[6:], tau)])

        x = solve_ivp(
            rhs, (0.0, motion.period), np.concatenate([q, v]), method="DOP853",
            rtol=1e-10, atol=1e-12,
        ).y[:, -1]
        q, v = x[:6], x[6:]
    return time.perf_counter() - start, out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--period", type=float, default=1e-3)
    parser.add_argument("--peer-samples", type=int, default=600)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    motion = desired_motion(args.period)
    n = motion.t.size
    print(f"machine: {platform.processor() or platform.machine()}, {platform.python_version()}, "
          f"pinocchio {pin.__version__}, date {time.strftime('%Y-%m-%d')}")
    print(f"desired: {motion.name}, {n} samples, T = {motion.period * 1e3:g} ms, "
          f"duration {motion.t[-1]:.3f} s")
    simulate(motion)  # warm-up (imports, first model build)
    rows = []
    for substeps in (1, 2, 4):
        best = np.inf
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            result = simulate(motion, DynamicsModel(), None, SimulationOptions(substeps=substeps))
            best = min(best, time.perf_counter() - t0)
        rows.append((substeps, best, result))
    ref = simulate(motion, options=SimulationOptions(substeps=16))
    peer_time, peer_q = peer(motion, min(args.peer_samples, n))
    peer_per_sample = peer_time / peer_q.shape[0]
    print(f"peer (CRBA+NLE, DOP853 rtol 1e-10): {peer_per_sample * 1e6:.0f} us/sample "
          f"-> {peer_per_sample * n:.2f} s for the whole motion (extrapolated)")
    print("substeps | wall (s) | us/sample | x real time | peer/ours | max|q - q_ref| (rad)"
          " | max|q - q_peer| (rad, prefix)")
    for substeps, best, result in rows:
        print(
            f"{substeps:8d} | {best:8.3f} | {best / n * 1e6:9.1f} | {motion.t[-1] / best:11.1f} | "
            f"{peer_per_sample * n / best:9.0f} | {np.abs(result.q - ref.q).max():.2e}"
            f"           | {np.abs(result.q[: peer_q.shape[0]] - peer_q).max():.2e}"
        )
    default = rows[0][1]
    verdict = "meets" if default <= 1.0 else "MISSES"
    print(f"default integrator: {default:.3f} s wall for {motion.t[-1]:.2f} s of motion "
          f"({verdict} the <= 1 s target)")


if __name__ == "__main__":
    main()
