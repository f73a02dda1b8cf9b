"""The sequential linear programme over the squared-feedrate spline (scipy HiGHS).

Unknowns: the B-spline coefficients ``c`` of ``x(s) = sd^2`` on ``[s_a, s_b]``. At each
constraint point ``s_k`` (``x_k = B0 c``, ``x'_k = B1 c``, ``x''_k = B2 c``):

- speed bounds: ``x_k <= u_k`` with ``u_k <= hard_k^2`` (feedrate, joint velocity, chord error,
  normal acceleration; linear and exact), and every coefficient ``<= F_max^2`` (by the convex
  hull property this holds the feedrate between the points too);
- joint acceleration: ``|q''_i x + q'_i x' / 2| <= A_i`` (linear and exact);
- tangential acceleration ``|x' / 2| <= A_m`` and jerk ``sd |x'' / 2| <= J_m``;
- joint jerk ``sd |q'''_i x + 3/2 q''_i x' + 1/2 q'_i x''| <= J_i``.

The jerk rows carry the factor ``sd = sqrt(x)``. Replacing it by ``sqrt(u_k)`` while imposing
``x_k <= u_k`` gives an *inner* (conservative) linear approximation, so every solution holds the
true jerk limits at the constraint points. The sequence ``u^(k+1) = min(hard^2, g_k x^(k))``
with trust factors ``g_k`` decreasing towards 1 lets the speed grow where the jerk budget allows
and converges to plans that use ``1 / sqrt(g_last)`` of it: a convex-restriction scheme in the
spirit of the sequential convex programming of Debrouwere et al. (2013) for the non-convex jerk
constraints of time-optimal path following, with the linear programme of Erkorkmaz et al.
(2017) for spline tool paths.

Objective: maximise ``integral x ds`` (trapezoid over the points), the standard linear surrogate
of minimum time (for the first-order problem its maximiser is the time-optimal one; Verscheure
et al. 2009).

Every row is divided by its right-hand side and the coefficients by a reference ``x``, so HiGHS
sees unit-scaled data.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray
from scipy.optimize import linprog

from nurbsplan.variable.basis import (
    clamped_knots,
    collocation_points,
    design_matrix,
    quadrature_weights,
)
from nurbsplan.variable.limits import VariableLimits
from nurbsplan.variable.path import PathDerivatives, PathFunction

BoundFunction = Callable[[PathDerivatives], NDArray[np.float64]]

#: Rows whose worst-case value stays below this fraction of their bound are dropped.
PRUNE_FRACTION = 1.0


@dataclass(frozen=True, eq=False)
class Programme:
    """Fixed data of the linear programme on one stretch ``[s_a, s_b]``.

    Attributes
    ----------
    knots : ndarray, shape (n + 4,)
        Clamped cubic knot vector of ``x(s)``.
    points : ndarray, shape (p,)
        Constraint points (m).
    path : PathDerivatives
        The joint path at the points.
    hard : ndarray, shape (p,)
        Speed bounds independent of ``sdd, sddd`` at the points (m/s).
    cruise : ndarray, shape (p,)
        The velocity-limit curve at the points (m/s), the first trust cap.
    margin : ndarray, shape (p,)
        Fraction of each joint and tangential acceleration/jerk limit planned to, per point.
    x_start, x_end : float
        ``x`` at ``s_a`` and ``s_b`` (m^2/s^2); ``x'`` is zero at both.
    x_floor : float
        Smallest ``x`` allowed at the points (m^2/s^2).
    """

    knots: NDArray[np.float64]
    points: NDArray[np.float64]
    path: PathDerivatives
    hard: NDArray[np.float64]
    cruise: NDArray[np.float64]
    margin: NDArray[np.float64]
    x_start: float
    x_end: float
    x_floor: float

    @property
    def n_coefficients(self) -> int:
        return int(self.knots.size - 4)


@dataclass(frozen=True, eq=False)
class ProgrammeSolution:
    """One LP solve: coefficients (m^2/s^2) or the solver's failure."""

    coefficients: NDArray[np.float64] | None
    status: int
    message: str
    rows: int


def build_programme(
    path: PathFunction,
    breakpoints: NDArray[np.float64],
    per_interval: int,
    extra_points: NDArray[np.float64],
    hard_fn: BoundFunction,
    cruise_fn: BoundFunction,
    margin: float,
    x_start: float,
    x_end: float,
    x_floor: float,
) -> Programme:
    """Assemble the constraint points and evaluate the path there.

    ``hard_fn`` and ``cruise_fn`` map :class:`PathDerivatives` to speed bounds (m/s).
    """
    pts = collocation_points(breakpoints, per_interval, path.breaks)
    extra = extra_points[(extra_points > breakpoints[0]) & (extra_points < breakpoints[-1])]
    pts = np.unique(np.concatenate([pts, extra]))
    p = path.evaluate(pts)
    hard = np.asarray(hard_fn(p), dtype=np.float64)
    cruise = np.asarray(cruise_fn(p), dtype=np.float64)
    return Programme(
        clamped_knots(breakpoints), pts, p, hard, cruise, np.full(pts.size, margin),
        x_start, x_end, x_floor,
    )


def solve_programme(
    prog: Programme, u: NDArray[np.float64], limits: VariableLimits
) -> ProgrammeSolution:
    """Solve one LP with speed cap ``u`` (m^2/s^2, shape (p,)) at the constraint points."""
    pts, p, m = prog.points, prog.path, prog.margin
    u = np.maximum(u, prog.x_floor)
    su = np.sqrt(u)
    b0 = design_matrix(pts, prog.knots, 0)
    b1 = design_matrix(pts, prog.knots, 1)
    b2 = design_matrix(pts, prog.knots, 2)
    xref = float(np.max(u))
    rows: list[sp.csr_array] = []
    rhs_rows: list[NDArray[np.float64]] = []

    def add(mat: sp.csr_array, bound: NDArray[np.float64], keep: NDArray[np.bool_]) -> None:
        keep = keep & np.isfinite(bound)
        if not np.any(keep):
            return
        scaled = sp.csr_array(sp.diags_array(xref / bound[keep]) @ mat[keep])
        rows.extend([scaled, -scaled])
        rhs_rows.extend([np.ones(int(keep.sum()))] * 2)

    a_m = m * limits.acceleration
    j_m = m * limits.jerk / su
    everywhere = np.ones(pts.size, dtype=bool)
    add(0.5 * b1, a_m, everywhere)
    add(0.5 * b2, j_m, everywhere)
    for i in range(limits.n_joints):
        d1, d2, d3 = p.q_s[:, i], p.q_ss[:, i], p.q_sss[:, i]
        a_i = m * limits.joint_acceleration[i]
        worst_a = np.abs(d2) * u + np.abs(d1) * a_m
        acc = sp.csr_array(sp.diags_array(d2) @ b0 + sp.diags_array(0.5 * d1) @ b1)
        add(acc, a_i, worst_a > PRUNE_FRACTION * a_i)
        j_i = m * limits.joint_jerk[i] / su
        worst_j = np.abs(d3) * u + 3.0 * np.abs(d2) * a_m + np.abs(d1) * j_m
        jerk = sp.csr_array(
            sp.diags_array(d3) @ b0 + sp.diags_array(1.5 * d2) @ b1
            + sp.diags_array(0.5 * d1) @ b2
        )
        add(jerk, j_i, worst_j > PRUNE_FRACTION * j_i)
    # x <= u and x >= floor, one-sided
    cap = sp.csr_array(sp.diags_array(xref / u) @ b0)
    rows.append(cap)
    rhs_rows.append(np.ones(pts.size))
    rows.append(sp.csr_array(-b0 * (1.0 / prog.x_floor) * xref))
    rhs_rows.append(-np.ones(pts.size))
    a_ub = sp.vstack(rows, format="csc")
    b_ub = np.concatenate(rhs_rows)
    n = prog.n_coefficients
    lower = np.zeros(n)
    # A B-spline lies in the convex hull of its coefficients, so bounding every coefficient by
    # F_max^2 holds the feedrate exactly between the constraint points too.
    upper = np.full(n, limits.feedrate**2 / xref)
    # clamped spline: x(s_a) = c_0, x'(s_a) ~ c_1 - c_0; same at the end
    for idx, val in ((0, prog.x_start), (1, prog.x_start), (n - 2, prog.x_end),
                     (n - 1, prog.x_end)):
        lower[idx] = upper[idx] = val / xref
    w = quadrature_weights(pts)
    cost = -np.asarray(b0.T @ w, dtype=float) / float(np.sum(w))
    res = linprog(cost, A_ub=a_ub, b_ub=b_ub, bounds=np.column_stack([lower, upper]),
                  method="highs")
    if res.status != 0 or res.x is None:
        return ProgrammeSolution(None, int(res.status), str(res.message), int(a_ub.shape[0]))
    return ProgrammeSolution(np.asarray(res.x) * xref, 0, str(res.message), int(a_ub.shape[0]))
