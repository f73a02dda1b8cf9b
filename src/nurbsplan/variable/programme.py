"""The sequential linear programme over the squared-feedrate spline (scipy HiGHS).

Unknowns: the B-spline coefficients ``c`` of ``x(s) = sd^2`` on ``[s_a, s_b]``. At each
constraint point ``s_k`` (``x_k = B0 c``, ``x'_k = B1 c``, ``x''_k = B2 c``):

- speed bounds: ``x_k <= u_k`` with ``u_k <= hard_k^2`` (feedrate, joint velocity, chord error,
  normal acceleration; linear and exact), and every coefficient ``<= F_max^2`` (by the convex
  hull property this holds the feedrate between the points too);
- joint acceleration: ``|q''_i x + q'_i x' / 2| <= A_i`` (linear and exact);
- tangential acceleration ``|x' / 2| <= A_m`` on the coefficients of ``x'`` (exact between the
  points too, by the convex hull property) and jerk ``sd |x'' / 2| <= J_m``;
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
    DEGREE,
    clamped_knots,
    collocation_points,
    derivative_coefficients,
    design_matrix,
    quadrature_weights,
)
from nurbsplan.variable.limits import VariableLimits
from nurbsplan.variable.path import PathDerivatives, PathFunction

BoundFunction = Callable[[PathDerivatives], NDArray[np.float64]]

#: HiGHS dual simplex with devex pricing: about 25 % faster than the default pricing on these
#: tall programmes (many more rows than coefficients), measured on the star.
HIGHS_OPTIONS = {"simplex_dual_edge_weight_strategy": "devex"}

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
    first : ndarray of int, shape (p,)
        Index of the first of the 4 coefficients whose basis functions are non-zero at each
        point.
    basis : ndarray, shape (3, p, 4)
        Values, first and second derivatives of those 4 basis functions at each point.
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
    first: NDArray[np.intp]
    basis: NDArray[np.float64]

    @property
    def n_coefficients(self) -> int:
        return int(self.knots.size - 4)

    def x(self, coefficients: NDArray[np.float64], order: int = 0) -> NDArray[np.float64]:
        """``d^order x / ds^order`` at the points for the given coefficients."""
        cols = self.first[:, None] + np.arange(DEGREE + 1)[None, :]
        return np.asarray(np.sum(self.basis[order] * coefficients[cols], axis=1), dtype=float)


@dataclass(frozen=True, eq=False)
class ProgrammeSolution:
    """One LP solve: coefficients (m^2/s^2) or the solver's failure."""

    coefficients: NDArray[np.float64] | None
    status: int
    message: str
    rows: int


def _blocks(points: NDArray[np.float64], knots: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
    """First active coefficient per point and the (3, p, 4) basis values and derivatives."""
    n = knots.size - DEGREE - 1
    first = np.clip(np.searchsorted(knots, points, side="right") - 1, DEGREE, n - 1) - DEGREE
    basis = np.zeros((3, points.size, DEGREE + 1))
    for order in range(3):
        coo = design_matrix(points, knots, order).tocoo()
        pos = coo.col - first[coo.row]
        ok = (pos >= 0) & (pos <= DEGREE)
        if not np.all(ok | (coo.data == 0.0)):
            raise AssertionError("basis support outside the expected 4 coefficients")
        np.add.at(basis[order], (coo.row[ok], pos[ok]), coo.data[ok])
    return first.astype(np.intp), basis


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
    """Assemble the constraint points and evaluate the path and the basis there.

    ``hard_fn`` and ``cruise_fn`` map :class:`PathDerivatives` to speed bounds (m/s).
    """
    pts = collocation_points(breakpoints, per_interval, path.breaks)
    extra = extra_points[(extra_points > breakpoints[0]) & (extra_points < breakpoints[-1])]
    pts = np.unique(np.concatenate([pts, extra]))
    p = path.evaluate(pts)
    hard = np.asarray(hard_fn(p), dtype=np.float64)
    cruise = np.asarray(cruise_fn(p), dtype=np.float64)
    knots = clamped_knots(breakpoints)
    first, basis = _blocks(pts, knots)
    return Programme(knots, pts, p, hard, cruise, np.full(pts.size, margin), x_start, x_end,
                     x_floor, first, basis)


def solve_programme(
    prog: Programme, u: NDArray[np.float64], limits: VariableLimits
) -> ProgrammeSolution:
    """Solve one LP with speed cap ``u`` (m^2/s^2, shape (p,)) at the constraint points."""
    p, m = prog.path, prog.margin
    b0, b1, b2 = prog.basis
    # a margin tightened by the safety loop also lowers the speed bounds there (x = sd^2)
    u = np.minimum(u, prog.hard**2 * (m / np.max(m)) ** 2)
    u = np.maximum(u, prog.x_floor)
    su = np.sqrt(u)
    xref = float(np.max(u))
    values: list[NDArray[np.float64]] = []
    firsts: list[NDArray[np.intp]] = []

    def add(block: NDArray[np.float64], bound: NDArray[np.float64], keep: NDArray) -> None:
        """Rows ``|block . c| <= bound`` at the kept points, scaled to a unit right side."""
        keep = keep & np.isfinite(bound)
        if not np.any(keep):
            return
        scaled = block[keep] * (xref / bound[keep])[:, None]
        values.extend([scaled, -scaled])
        firsts.extend([prog.first[keep]] * 2)

    a_m = m * limits.acceleration
    j_m = m * limits.jerk / su
    everywhere = np.ones(prog.points.size, dtype=bool)
    add(0.5 * b2, j_m, everywhere)
    for i in range(limits.n_joints):
        d1, d2, d3 = p.q_s[:, i], p.q_ss[:, i], p.q_sss[:, i]
        a_i = m * limits.joint_acceleration[i]
        worst_a = np.abs(d2) * u + np.abs(d1) * a_m
        add(d2[:, None] * b0 + 0.5 * d1[:, None] * b1, a_i, worst_a > PRUNE_FRACTION * a_i)
        j_i = m * limits.joint_jerk[i] / su
        worst_j = np.abs(d3) * u + 3.0 * np.abs(d2) * a_m + np.abs(d1) * j_m
        add(d3[:, None] * b0 + 1.5 * d2[:, None] * b1 + 0.5 * d1[:, None] * b2, j_i,
            worst_j > PRUNE_FRACTION * j_i)
    # x <= u and x >= floor, one-sided
    values.append(b0 * (xref / u)[:, None])
    firsts.append(prog.first)
    values.append(-b0 * (xref / prog.x_floor))
    firsts.append(prog.first)
    vals = np.concatenate(values)
    cols = np.concatenate(firsts)[:, None] + np.arange(DEGREE + 1)[None, :]
    n_block = vals.shape[0]
    rows = np.repeat(np.arange(n_block), DEGREE + 1)
    b_ub = np.ones(n_block)
    b_ub[-prog.points.size:] = -1.0
    block_matrix = sp.csr_array((vals.ravel(), (rows, cols.ravel())),
                                shape=(n_block, prog.n_coefficients))
    # |sdd| = |x'| / 2 <= A_m on the derivative's coefficients: holds between the points too.
    deriv = derivative_coefficients(prog.knots) * (0.5 * xref / (float(np.max(m))
                                                                 * limits.acceleration))
    a_ub = sp.vstack([block_matrix, deriv, -deriv], format="csc")
    b_ub = np.concatenate([b_ub, np.ones(2 * deriv.shape[0])])
    n = prog.n_coefficients
    lower = np.zeros(n)
    # A B-spline lies in the convex hull of its coefficients, so bounding every coefficient by
    # F_max^2 holds the feedrate exactly between the constraint points too.
    upper = np.full(n, limits.feedrate**2 / xref)
    # clamped spline: x(s_a) = c_0, x'(s_a) ~ c_1 - c_0; same at the end
    for idx, val in ((0, prog.x_start), (1, prog.x_start), (n - 2, prog.x_end),
                     (n - 1, prog.x_end)):
        lower[idx] = upper[idx] = val / xref
    w = quadrature_weights(prog.points)
    cost = np.zeros(n)
    np.add.at(cost, (prog.first[:, None] + np.arange(DEGREE + 1)[None, :]).ravel(),
              (b0 * w[:, None]).ravel())
    cost = -cost / float(np.sum(w))
    res = linprog(cost, A_ub=a_ub, b_ub=b_ub, bounds=np.column_stack([lower, upper]),
                  method="highs-ds", options=HIGHS_OPTIONS)
    if res.status != 0 or res.x is None:
        return ProgrammeSolution(None, int(res.status), str(res.message), int(a_ub.shape[0]))
    return ProgrammeSolution(np.asarray(res.x) * xref, 0, str(res.message), int(a_ub.shape[0]))
