"""Hypothesis strategies for valid random nurbsplan inputs (issue 9).

- :func:`nurbs_curves`: NURBS of degree 1 to 5 with 4 to 40 control points, clamped knots with
  interior knots repeated up to the degree, weights in [0.2, 5], planar or spatial, sized (10 mm
  to 400 mm) and placed around a point of the KR 16-2's workspace.
- :func:`path_limits`: feedrate, tangential acceleration and jerk over the ranges a machining
  robot uses.
- :func:`sample_periods`: 0.25 ms to 4 ms.
"""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from nurbsplan.nurbs import NurbsCurve

#: A point well inside the KR 16-2's workspace (m, base frame): the paper placement's.
WORKSPACE_CENTRE = np.array([0.8, 0.0, 0.8])

#: Smallest gap between distinct knots as a fraction of the domain (no near-degenerate spans
#: in the *valid* inputs; degenerate ones are tested as adversarial inputs).
MIN_KNOT_GAP = 1e-3


@st.composite
def clamped_knots(draw: st.DrawFn, degree: int, n_points: int) -> np.ndarray:
    """A clamped knot vector on [0, 1] for ``n_points`` control points of ``degree``."""
    interior = n_points - degree - 1
    multiplicities: list[int] = []
    while sum(multiplicities) < interior:
        remaining = interior - sum(multiplicities)
        multiplicities.append(draw(st.integers(1, min(degree, remaining))))
    count = len(multiplicities)
    raw = draw(
        st.lists(st.floats(0.0, 1.0), min_size=count + 1, max_size=count + 1)
    )
    gaps = np.asarray(raw) + MIN_KNOT_GAP
    values = np.cumsum(gaps)[:-1] / gaps.sum()
    knots = [0.0] * (degree + 1)
    for value, m in zip(values, multiplicities, strict=True):
        knots += [float(value)] * m
    knots += [1.0] * (degree + 1)
    return np.asarray(knots)


@st.composite
def nurbs_curves(
    draw: st.DrawFn, min_points: int = 4, max_points: int = 40, max_degree: int = 5,
    planar: bool | None = None,
) -> NurbsCurve:
    """A valid random NURBS curve placed around :data:`WORKSPACE_CENTRE` (metres)."""
    degree = draw(st.integers(1, max_degree))
    n_points = draw(st.integers(max(min_points, degree + 1), max_points))
    knots = draw(clamped_knots(degree, n_points))
    size = draw(st.floats(0.01, 0.4))
    is_planar = draw(st.booleans()) if planar is None else planar
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    points = rng.uniform(-0.5, 0.5, size=(n_points, 3)) * size
    if is_planar:
        points[:, 2] = 0.0
    points += WORKSPACE_CENTRE
    weights = np.exp(rng.uniform(np.log(0.2), np.log(5.0), size=n_points))
    return NurbsCurve(degree, knots, points, weights)


@st.composite
def path_limits(draw: st.DrawFn) -> tuple[float, float, float]:
    """(feedrate m/s, acceleration m/s^2, jerk m/s^3), log-uniform over useful ranges."""
    def log_uniform(low: float, high: float) -> st.SearchStrategy[float]:
        return st.floats(np.log(low), np.log(high)).map(lambda x: float(np.exp(x)))

    return (
        draw(log_uniform(1e-3, 2.0)),
        draw(log_uniform(1e-2, 20.0)),
        draw(log_uniform(0.1, 2000.0)),
    )


def sample_periods() -> st.SearchStrategy[float]:
    """Sample periods T from 0.25 ms to 4 ms."""
    return st.sampled_from([0.25e-3, 0.5e-3, 1e-3, 2e-3, 4e-3])
