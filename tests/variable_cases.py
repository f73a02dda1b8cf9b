"""Test support for tests/test_variable*.py: analytic joint paths and an independent check.

The paths are closed-form ``q(s)`` with exact derivatives; :func:`independent_check` is a naive
sample check written without nurbsplan.variable.verify.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from nurbsplan.variable import PathDerivatives, PathFunction, VariableLimits

# ---------------------------------------------------------------------------- analytic paths


def line_path(
    length: float, direction: NDArray[np.float64], q0: NDArray | None = None
) -> PathFunction:
    """q(s) = q0 + direction * s: a straight line in joint space (q'' = q''' = 0)."""
    d = np.asarray(direction, dtype=float)
    base = np.zeros(d.size) if q0 is None else np.asarray(q0, dtype=float)

    def joints(s: NDArray) -> PathDerivatives:
        n = s.size
        z = np.zeros((n, d.size))
        return PathDerivatives(s, base + s[:, None] * d, np.tile(d, (n, 1)), z, z, np.zeros(n))

    return PathFunction(length, joints)


def polar_circle_path(centre: complex, radius: float, turns: float = 1.0) -> PathFunction:
    """A circle z(s) = c + r exp(i s / r) seen by a 'polar robot' with q = (arg z, ln |z|).

    With w(s) = log z(s) holomorphic, q1 = Im w and q2 = Re w, so
    w' = z'/z, w'' = z''/z - (z'/z)^2, w''' = z'''/z - 3 z' z''/z^2 + 2 (z'/z)^3 exactly.
    The Cartesian curvature is 1/r.
    """
    r, c = radius, complex(centre)

    def joints(s: NDArray) -> PathDerivatives:
        e = np.exp(1j * s / r)
        z = c + r * e
        z1, z2, z3 = 1j * e, -e / r, -1j * e / r**2
        w0 = np.log(z)
        w1 = z1 / z
        w2 = z2 / z - w1**2
        w3 = z3 / z - 3 * z1 * z2 / z**2 + 2 * w1**3
        st = [np.column_stack([np.unwrap(w.imag) if k == 0 else w.imag, w.real])
              for k, w in enumerate((w0, w1, w2, w3))]
        return PathDerivatives(s, *st, curvature=np.full(s.size, 1.0 / r))

    return PathFunction(2 * np.pi * r * turns, joints, curvature=lambda s: np.full(s.size, 1 / r))


def sine_path(length: float, amplitude: float, omega: float, slope: float) -> PathFunction:
    """q1 = amplitude sin(omega s), q2 = slope s: the acceleration limit curve
    sqrt(A1 / (amplitude omega^2 |sin omega s|)) has its minima where |sin| = 1."""

    def joints(s: NDArray) -> PathDerivatives:
        ws = omega * s
        a, w = amplitude, omega
        q = np.column_stack([a * np.sin(ws), slope * s])
        q1 = np.column_stack([a * w * np.cos(ws), np.full(s.size, slope)])
        q2 = np.column_stack([-a * w**2 * np.sin(ws), np.zeros(s.size)])
        q3 = np.column_stack([-a * w**3 * np.cos(ws), np.zeros(s.size)])
        return PathDerivatives(s, q, q1, q2, q3, np.zeros(s.size))

    return PathFunction(length, joints)


def random_path(rng: np.random.Generator, n_joints: int = 3, length: float | None = None
                ) -> PathFunction:
    """Sum of random sines per joint plus a drift; smooth, analytic derivatives."""
    L = float(rng.uniform(0.1, 0.6)) if length is None else length
    k = 3
    amp = rng.uniform(0.02, 0.3, (k, n_joints))
    om = rng.uniform(2.0, 40.0, (k, n_joints))
    ph = rng.uniform(0, 2 * np.pi, (k, n_joints))
    drift = rng.uniform(-1.5, 1.5, n_joints)

    def joints(s: NDArray) -> PathDerivatives:
        arg = om[None] * s[:, None, None] + ph[None]
        q = (amp * np.sin(arg)).sum(1) + drift * s[:, None]
        q1 = (amp * om * np.cos(arg)).sum(1) + drift
        q2 = (-amp * om**2 * np.sin(arg)).sum(1)
        q3 = (-amp * om**3 * np.cos(arg)).sum(1)
        return PathDerivatives(s, q, q1, q2, q3, np.zeros(s.size))

    return PathFunction(L, joints)


def random_limits(rng: np.random.Generator, n_joints: int) -> VariableLimits:
    return VariableLimits(
        joint_velocity=rng.uniform(1.0, 3.0, n_joints),
        joint_acceleration=rng.uniform(2.0, 8.0, n_joints),
        joint_jerk=rng.uniform(20.0, 80.0, n_joints),
        feedrate=float(rng.uniform(0.1, 0.5)),
        acceleration=float(rng.uniform(0.3, 2.0)),
        jerk=float(rng.uniform(5.0, 40.0)),
    )


def independent_check(law, path: PathFunction, limits: VariableLimits, period: float) -> dict:
    """Naive reference check written independently of nurbsplan.variable.verify: analytic
    chain rule at every sample plus central finite differences of q; returns worst ratios."""
    n = int(np.ceil(law.duration / period - 1e-9)) + 1
    t = np.arange(n) * period
    st = law.evaluate(t)
    p = path.joints(np.clip(st.s, 0, path.length))
    out = {}
    for name, value, lim in (
        ("v", p.q_s * st.v[:, None], limits.joint_velocity),
        ("a", p.q_ss * st.v[:, None] ** 2 + p.q_s * st.a[:, None], limits.joint_acceleration),
        ("j", p.q_sss * st.v[:, None] ** 3 + 3 * p.q_ss * (st.v * st.a)[:, None]
         + p.q_s * st.j[:, None], limits.joint_jerk),
    ):
        out[name] = np.max(np.abs(value) / lim[None, :])
    q = np.concatenate([np.repeat(p.q[:1], 2, 0), p.q, np.repeat(p.q[-1:], 2, 0)])
    fd_v = (q[3:-1] - q[1:-3]) / (2 * period)
    fd_a = (q[3:-1] - 2 * q[2:-2] + q[1:-3]) / period**2
    fd_j = (q[4:] - 2 * q[3:-1] + 2 * q[1:-3] - q[:-4]) / (2 * period**3)
    out["v_fd"] = np.max(np.abs(fd_v) / limits.joint_velocity)
    out["a_fd"] = np.max(np.abs(fd_a) / limits.joint_acceleration)
    out["j_fd"] = np.max(np.abs(fd_j) / limits.joint_jerk)
    out["F"] = np.max(st.v) / limits.feedrate
    out["A_m"] = np.max(np.abs(st.a)) / limits.acceleration
    out["J_m"] = np.max(np.abs(st.j)) / limits.jerk
    out["s_end"] = st.s[-1]
    out["v_end"] = st.v[-1]
    out["min_v_inside"] = np.min(st.v[1:-1]) if n > 2 else 0.0
    return out
