"""The cubic B-spline basis of the squared feedrate ``x(s) = sd(s)^2`` and its constraint points.

With ``x = sd^2`` the path acceleration is ``sdd = x' / 2`` and the path jerk is
``sddd = sd x'' / 2`` (``' = d/ds``), so the joint velocity and acceleration limits are linear in
the spline coefficients and the jerk limits are linear once ``sd`` is bounded (see
:mod:`nurbsplan.variable.programme`). The spline is the feedrate parameterisation of Sencer,
Altintas and Croft (2008) and of Erkorkmaz et al. (2017), in squared form.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray
from scipy.interpolate import BSpline

#: Spline degree: cubic, so x is C2, sdd is C1 and sddd is continuous inside the plan.
DEGREE = 3
#: Fewest knot intervals of a spline (keeps the basis non-degenerate on short stretches).
MIN_INTERVALS = 4
#: Offset (m) of the constraint points placed on both sides of a path break.
BREAK_OFFSET = 1e-9


def knot_breakpoints(
    s_grid: NDArray[np.float64],
    speed: NDArray[np.float64],
    start: float,
    end: float,
    knot_time: float,
    knot_min: float,
    knot_max: float,
) -> NDArray[np.float64]:
    """Breakpoints on ``[start, end]`` spaced about ``knot_time * speed(s)`` apart.

    Slow stretches (tight corners, the tips of the star) get dense knots, because there the
    jerk changes quickly in ``s``; the spacing is clipped to ``[knot_min, knot_max]`` (m).

    Parameters
    ----------
    s_grid, speed : ndarray, shape (n,)
        A grid covering ``[start, end]`` and a speed scale on it (m/s), e.g. the velocity-limit
        curve.
    """
    spacing = np.clip(knot_time * np.asarray(speed, dtype=float), knot_min, knot_max)
    inside = (s_grid > start) & (s_grid < end)
    xs = np.concatenate([[start], s_grid[inside], [end]])
    h = np.interp(xs, s_grid, spacing)
    density = 1.0 / h
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (density[1:] + density[:-1]) * np.diff(xs))])
    n = max(int(np.ceil(cum[-1])), MIN_INTERVALS)
    b = np.interp(np.linspace(0.0, cum[-1], n + 1), cum, xs)
    b[0], b[-1] = start, end
    return np.asarray(b, dtype=float)


def clamped_knots(breakpoints: NDArray[np.float64]) -> NDArray[np.float64]:
    """The clamped knot vector of a cubic spline with these breakpoints."""
    b = np.asarray(breakpoints, dtype=float)
    return np.concatenate([[b[0]] * DEGREE, b, [b[-1]] * DEGREE])


def derivative_coefficients(knots: NDArray[np.float64]) -> sp.csr_array:
    """Sparse ``D`` mapping the coefficients of the cubic spline to those of its derivative (a
    quadratic spline on ``knots[1:-1]``): ``c'_i = 3 (c_{i+1} - c_i) / (t_{i+4} - t_{i+1})``.

    A B-spline lies in the convex hull of its coefficients, so bounds on ``D @ c`` bound the
    derivative everywhere, not only at constraint points.
    """
    t = np.asarray(knots, dtype=float)
    n = t.size - DEGREE - 1
    d = DEGREE / (t[DEGREE + 1 : n + DEGREE] - t[1:n])
    return sp.csr_array(sp.diags_array([-d, d], offsets=[0, 1], shape=(n - 1, n), format="csr"))


def design_matrix(x: NDArray[np.float64], knots: NDArray[np.float64], order: int) -> sp.csr_array:
    """Sparse matrix ``D`` with ``(D @ c)[k] = d^order/ds^order x(x_k)`` for coefficients ``c``.

    Derivatives use the coefficient recursion ``c'_i = k (c_{i+1} - c_i) / (t_{i+k+1} -
    t_{i+1})`` (de Boor, A Practical Guide to Splines, ch. X), then scipy's value matrix of the
    lower-degree spline.
    """
    k = DEGREE
    t = np.asarray(knots, dtype=float)
    n = t.size - k - 1
    m: sp.csr_array = sp.csr_array(sp.identity(n, format="csr"))
    for _ in range(order):
        nn = t.size - k - 1
        d = k / (t[k + 1 : nn + k] - t[1:nn])
        diff = sp.diags_array([-d, d], offsets=[0, 1], shape=(nn - 1, nn), format="csr")
        m = sp.csr_array(diff @ m)
        t = t[1:-1]
        k -= 1
    values = BSpline.design_matrix(np.asarray(x, dtype=float), t, k)
    return sp.csr_array(values @ m)


def collocation_points(
    breakpoints: NDArray[np.float64], per_interval: int, breaks: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Constraint points: ``per_interval`` evenly spaced in each knot interval (from its left
    end), the last breakpoint, and both sides of every path break inside the range."""
    b = np.asarray(breakpoints, dtype=float)
    frac = np.arange(per_interval) / per_interval
    pts = (b[:-1, None] + np.diff(b)[:, None] * frac[None, :]).ravel()
    inner = breaks[(breaks > b[0] + 2 * BREAK_OFFSET) & (breaks < b[-1] - 2 * BREAK_OFFSET)]
    extra = np.concatenate([inner - BREAK_OFFSET, inner + BREAK_OFFSET])
    return np.unique(np.concatenate([pts, [b[-1]], extra]))


def quadrature_weights(points: NDArray[np.float64]) -> NDArray[np.float64]:
    """Trapezoid weights (m) of sorted points: ``sum(w * f) ~ integral of f``."""
    p = np.asarray(points, dtype=float)
    w = np.zeros(p.size)
    d = np.diff(p)
    w[:-1] += d / 2
    w[1:] += d / 2
    return w
