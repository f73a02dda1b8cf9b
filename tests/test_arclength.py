"""Arc length, its inverse, curvature and curvature peaks against analytic cases and quadpack."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.integrate import quad

from nurbsplan import InvalidInputError
from nurbsplan.arclength import (
    ARC_LENGTH_RTOL,
    U_OF_S_ATOL_M,
    arc_length,
    curvature,
    curvature_derivative_s,
    curvature_peaks,
    speed,
)
from nurbsplan.examples import circle, star
from nurbsplan.nurbs import NurbsCurve, uniform_clamped_knots

# Analytic values computed in double precision carry ~1e-15 relative round-off.
ROUNDOFF = 1e-13


def parabola() -> NurbsCurve:
    """y = x^2 on [-1, 1] (m) as a quadratic Bezier: control points (-1, 1), (0, -1), (1, 1)."""
    return NurbsCurve.bspline(2, [0, 0, 0, 1, 1, 1], [[-1, 1], [0, -1], [1, 1]])


def random_curve(seed: int) -> NurbsCurve:
    rng = np.random.default_rng(seed)
    p = int(rng.integers(2, 5))
    n = int(rng.integers(p + 1, p + 10))
    return NurbsCurve(p, uniform_clamped_knots(p, n), rng.normal(scale=0.2, size=(n, 3)),
                      rng.uniform(0.3, 3.0, n))


@pytest.mark.parametrize("radius", [1e-3, 0.05, 0.3, 2.0])
def test_circle_length_is_two_pi_r(radius: float) -> None:
    arc = arc_length(circle(radius, center=(0.4, -0.1, 0.2)))
    assert abs(arc.length - 2 * np.pi * radius) <= ARC_LENGTH_RTOL * 2 * np.pi * radius


def test_circle_s_of_u_is_radius_times_angle() -> None:
    radius = 0.3
    curve = circle(radius)
    arc = arc_length(curve)
    u = np.linspace(0, 1, 1001)
    points = curve.evaluate(u)
    angle = np.unwrap(np.arctan2(points[:, 1], points[:, 0]))
    assert_allclose(arc.s_of_u(u), radius * (angle - angle[0]), atol=ROUNDOFF * radius)


def test_line_with_uneven_parametrisation_measures_chord() -> None:
    direction = np.array([0.6, 0.0, -0.8])
    along = np.array([0.0, 0.01, 0.3, 0.31, 0.9, 1.0])
    curve = NurbsCurve(3, [0, 0, 0, 0, 0.1, 0.7, 1, 1, 1, 1], along[:, None] * direction,
                       [1, 4, 0.3, 2, 1, 1])
    arc = arc_length(curve)
    u = np.linspace(0, 1, 301)
    chord = np.linalg.norm(curve.evaluate(u) - curve.evaluate(0.0), axis=-1)
    assert_allclose(arc.s_of_u(u), chord, atol=ROUNDOFF)
    assert arc.length == pytest.approx(1.0, rel=ROUNDOFF)


def test_star_length_matches_quadpack_span_by_span() -> None:
    curve = star()
    arc = arc_length(curve)
    b = curve.breakpoints
    # QUADPACK (independent adaptive Gauss-Kronrod), asked for near machine precision.
    reference = sum(
        quad(lambda x: float(speed(curve, x)), lo, hi, epsabs=0, epsrel=1e-13, limit=200)[0]
        for lo, hi in zip(b[:-1], b[1:], strict=True)
    )
    assert abs(arc.length - reference) <= ARC_LENGTH_RTOL * reference
    u = np.array([0.05, 0.3224, 0.41, 0.77])
    partial = [quad(lambda x: float(speed(curve, x)), 0, x, epsabs=0, epsrel=1e-13, limit=200,
                    points=b[1:-1][b[1:-1] < x])[0] for x in u]
    assert_allclose(arc.s_of_u(u), partial, rtol=ARC_LENGTH_RTOL)
    assert arc.s_of_u(1.0) == arc.length and arc.s_of_u(0.0) == 0.0


def test_star_u_of_s_hits_its_arc_length_to_1e_12_m() -> None:
    arc = arc_length(star())
    s = np.linspace(0, arc.length, 10_001)
    u = arc.u_of_s(s)
    assert np.max(np.abs(arc.s_of_u(u) - s)) <= U_OF_S_ATOL_M
    assert u[0] == 0.0 and u[-1] == 1.0
    assert np.all(np.diff(u) > 0)
    assert arc.u_of_s(np.float64(arc.length / 2)).shape == ()


def test_knots_are_table_breaks_and_u_of_s_keeps_shape() -> None:
    curve = star()
    arc = arc_length(curve)
    assert set(curve.breakpoints) <= set(arc.u_breaks)
    assert arc.u_of_s(np.zeros((2, 3))).shape == (2, 3)


def test_s_outside_the_curve_is_rejected() -> None:
    arc = arc_length(star())
    with pytest.raises(InvalidInputError, match=r"s\[1\] = -0.001 m is outside \[0, "):
        arc.u_of_s([0.1, -1e-3])
    with pytest.raises(InvalidInputError, match="s = nan m"):
        arc.u_of_s(np.nan)
    assert arc.u_of_s(arc.length * (1 + 1e-14)) == 1.0


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_u_of_s_inverts_s_of_u(seed: int) -> None:
    curve = random_curve(seed)
    arc = arc_length(curve)
    u = np.random.default_rng(seed).random(50)
    back = arc.u_of_s(arc.s_of_u(u))
    # Measured along the curve: the parameter error times the speed is the position error.
    assert np.all(np.abs(back - u) * speed(curve, u) <= 2 * U_OF_S_ATOL_M)


def test_circle_curvature_is_one_over_r_and_line_is_zero() -> None:
    u = np.linspace(0, 1, 1001)
    assert_allclose(curvature(circle(0.2), u), 5.0, rtol=ROUNDOFF)
    assert_allclose(curvature_derivative_s(circle(0.2), u), 0.0, atol=1e-10)
    line = NurbsCurve.bspline(2, [0, 0, 0, 1, 1, 1], [[0, 0, 0], [0.1, 0.2, 0], [0.5, 1.0, 0]])
    assert_allclose(curvature(line, u), 0.0, atol=ROUNDOFF)
    assert_allclose(curvature_derivative_s(line, u), 0.0, atol=ROUNDOFF)
    assert len(curvature_peaks(line).u) == 0
    assert len(curvature_peaks(circle(0.2)).u) == 0


def test_parabola_curvature_and_its_derivative_match_the_closed_form() -> None:
    curve = parabola()
    u = np.linspace(0, 1, 201)
    x = curve.evaluate(u)[:, 0]
    # y = x^2: kappa = 2 / (1 + 4x^2)^(3/2), d kappa/ds = -24 x / (1 + 4x^2)^3.
    assert_allclose(curvature(curve, u), 2 / (1 + 4 * x**2) ** 1.5, rtol=ROUNDOFF)
    assert_allclose(curvature_derivative_s(curve, u), -24 * x / (1 + 4 * x**2) ** 3,
                    rtol=1e-12, atol=ROUNDOFF)
    peaks = curvature_peaks(curve)
    assert_allclose(peaks.u, [0.5], atol=1e-15)
    assert_allclose(peaks.radius, [0.5], rtol=1e-15)
    assert_allclose(peaks.s, [arc_length(curve).length / 2], rtol=1e-14)


def test_curvature_derivative_matches_finite_differences_on_the_star() -> None:
    curve = star()
    arc = arc_length(curve)
    # Away from the knots, where d kappa/ds jumps and a central difference straddles the jump.
    u = np.random.default_rng(5).uniform(0.01, 0.99, 200)
    u = u[np.min(np.abs(u[:, None] - curve.knots), axis=1) > 1e-3]
    s = arc.s_of_u(u)
    h = 1e-6  # m; central differences: truncation ~h^2 |kappa'''| and round-off ~eps kappa / h
    k_plus, k_minus = curvature(curve, arc.u_of_s(s + h)), curvature(curve, arc.u_of_s(s - h))
    finite = (k_plus - k_minus) / (2 * h)
    exact = curvature_derivative_s(curve, arc.u_of_s(s))
    assert_allclose(exact, finite, rtol=1e-5, atol=1e-5 * np.max(np.abs(exact)))


def test_star_peaks_are_symmetric_local_maxima_and_none_is_missed() -> None:
    curve = star()
    arc = arc_length(curve)
    peaks = curvature_peaks(curve, arc)
    assert len(peaks.u) == 11  # 4 outer tips, 5 inner corners, both ends (the tip at 0)
    assert_allclose(peaks.s + peaks.s[::-1], arc.length, rtol=1e-12)
    assert_allclose(peaks.radius, peaks.radius[::-1], rtol=1e-9)
    assert_allclose(peaks.radius, 1 / curvature(curve, peaks.u), rtol=1e-15)
    inner = peaks.u[1:-1]
    for du in (1e-6, 1e-4):
        assert np.all(curvature(curve, inner + du) < peaks.curvature[1:-1])
        assert np.all(curvature(curve, inner - du) < peaks.curvature[1:-1])
    # Peaks at knots (where d kappa/ds jumps) land on the knot.
    assert_allclose(peaks.u[[3, 7]], [0.3224, 0.6776], atol=1e-14)
    # A brute-force scan over 200,001 parameters finds the same maxima.
    u = np.linspace(0, 1, 200_001)
    k = curvature(curve, u)
    interior = np.flatnonzero((k[1:-1] > k[:-2]) & (k[1:-1] >= k[2:])) + 1
    assert_allclose(u[interior], inner, atol=2e-5)
