"""Arc length s(u), its inverse u(s), curvature and the curvature peaks of a NURBS curve.

:func:`arc_length` cuts every knot span into pieces on which the speed ``v(u) = |C'(u)|`` is
resolved by its Chebyshev interpolant: ``SERIES_POINTS`` samples at the Chebyshev points of
the first kind give the coefficients of ``v`` in ``T_0 .. T_{n-1}`` (a discrete cosine
transform; Trefethen, *Approximation Theory and Approximation Practice*, ch. 3-4 and 19). A
piece is halved until its last ``TAIL_COEFFICIENTS`` coefficients fall below
``ARC_LENGTH_RTOL`` of the speed (or of the curve's mean speed, so that a cusp inside a span
still converges) plus the round-off floor of sampling ``v`` at floating-point parameters
(``NOISE_ULPS``; see :func:`_sampling_noise`). The exact integral of the series (Chebyshev
integration) is ``s(u)`` on the piece. The frozen :class:`ArcLength` holds the pieces (breaks
in u, cumulative s), the speed series, its integral and a Chebyshev interpolant of the inverse
``u(s)`` on each piece. Then

- ``s(u)`` is one Clenshaw sum (no curve evaluation);
- ``u(s)`` is the inverse interpolant, corrected where needed by safeguarded Newton on the
  same ``s(u)`` polynomial (``ds/du`` is the speed series), so ``s_of_u(u_of_s(s))`` returns
  ``s`` to ``U_OF_S_ATOL_M``, or to half the gap in s between the floats next to u where that
  is larger.

Curvature is ``kappa = |C' x C''| / |C'|^3`` (The NURBS Book, sec. 1.3 / any differential
geometry text); ``d kappa / ds = (d kappa / du) / |C'|``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.polynomial import chebyshev
from numpy.typing import ArrayLike, NDArray
from scipy.signal import find_peaks

from nurbsplan.errors import InvalidInputError, NurbsplanError
from nurbsplan.nurbs import NurbsCurve, span_grid
from nurbsplan.roots import bracketed_newton

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: Relative tolerance of the arc-length table: a piece is accepted when the last
#: ``TAIL_COEFFICIENTS`` Chebyshev coefficients of its speed are at most this fraction of its
#: largest speed or of the curve's mean speed, whichever is larger (plus the sampling noise
#: floor, see ``NOISE_ULPS``). The issue asks for 1e-10 or better. Measured against an
#: extended-precision reference the length is good to ~1e-15 (docs/geometry.md).
ARC_LENGTH_RTOL = 1e-12

#: Accuracy of ``u_of_s`` in arc length: ``|s_of_u(u_of_s(s)) - s| <= U_OF_S_ATOL_M`` (1e-9
#: mm) wherever the floats next to ``u`` are closer than ``2 * U_OF_S_ATOL_M`` in arc length
#: (``|C'(u)| * spacing(u) <= 2e-12 m``). Where the parametrisation is faster than that
#: (``|C'|`` above ~9,000 m per unit of u near u = 1), no float u does better than
#: ``|C'(u)| * spacing(u) / 2`` plus round-off; u(s) returns the best float to within one ulp.
U_OF_S_ATOL_M = 1e-12

#: Newton in u(s) stops once ``|s(u) - s|`` is below this (m), or when its next step would not
#: move u by one float.
U_OF_S_NEWTON_TOL_M = 0.1 * U_OF_S_ATOL_M

#: Chebyshev points (of the first kind) per piece: the speed series has degree 16.
SERIES_POINTS = 17

#: Number of trailing coefficients that must be below the tolerance.
TAIL_COEFFICIENTS = 4

#: Sampling noise floor, in ulps of u: a sample ``v(u_k)`` is taken at ``u_k`` rounded to a
#: float, so it carries an error up to ``|v'(u_k)| * spacing(u_k) / 2`` (plus as much again
#: from rounding the piece's ends into the nodes), and a coefficient up to twice the largest
#: sample error. Near a point where ``v'/v`` is ~1e5 (a near-stationary point, or a weight
#: of 3 beside 0.2) that is ~1e-11 of v, above ``ARC_LENGTH_RTOL``, on pieces of any width.
NOISE_ULPS = 2.0

#: Bisection levels allowed per knot span (2**-40 of a span is below double resolution).
MAX_LEVELS = 40

#: Iterations allowed in u(s) (Newton from the inverse interpolant needs 0-2; bisection
#: fallbacks at most ~60).
MAX_NEWTON_STEPS = 64

#: Samples per knot span used to locate the curvature peaks before refining them.
PEAK_SAMPLES_PER_SPAN = 64

#: A local maximum of curvature counts as a peak when its prominence exceeds this fraction of
#: the largest curvature: round-off ripple (~1e-15 on a circle) is not a peak.
PEAK_PROMINENCE_RTOL = 1e-9

_NODES = chebyshev.chebpts1(SERIES_POINTS)  # ascending, in (-1, 1)
_FRACTIONS = 0.5 * (1.0 + _NODES)
#: c = _TO_COEFFICIENTS @ values: the interpolating series (c_0 carries the 1/n, others 2/n).
_TO_COEFFICIENTS = chebyshev.chebvander(_NODES, SERIES_POINTS - 1).T * (2.0 / SERIES_POINTS)
_TO_COEFFICIENTS[0] *= 0.5
#: The integral of T_k over [-1, 1]: 2 / (1 - k^2) for even k, 0 for odd k.
_T_INTEGRALS = np.zeros(SERIES_POINTS)
_T_INTEGRALS[::2] = 2.0 / (1.0 - np.arange(0, SERIES_POINTS, 2) ** 2)


def speed(curve: NurbsCurve, u: ArrayLike) -> FloatArray:
    """Return ``|C'(u)|`` (m per parameter unit), shape u.shape."""
    return np.linalg.norm(curve.evaluate(u, nu=1), axis=-1)


def _series(coefficients: FloatArray, x: FloatArray) -> FloatArray:
    """Evaluate one Chebyshev series per element: ``coefficients`` (n, m), ``x`` (m,)."""
    return np.asarray(chebyshev.chebval(x, coefficients, tensor=False), dtype=float)


@dataclass(frozen=True, eq=False)
class ArcLength:
    """The arc-length table of a curve; build it with :func:`arc_length`.

    On piece ``j`` (``u_breaks[j] <= u <= u_breaks[j+1]``, half-width ``h_j``) the local
    coordinate is ``x = 2 (u - u_breaks[j]) / (u_breaks[j+1] - u_breaks[j]) - 1`` in [-1, 1],
    and ``s(u) = s_breaks[j] + h_j (F_j(x) - integral_start[j])`` with ``F_j`` the series of
    ``integral_coefficients[:, j]``.

    Attributes
    ----------
    curve : NurbsCurve
        The curve it measures.
    u_breaks : ndarray, shape (k + 1,)
        Parameters of the table's pieces (every knot is one of them).
    s_breaks : ndarray, shape (k + 1,)
        Arc length (m) from the start to each break; ``s_breaks[-1] == length``.
    speed_coefficients : ndarray, shape (SERIES_POINTS, k)
        Chebyshev coefficients of ``|C'|`` (m per unit of u) on each piece, in x.
    integral_coefficients : ndarray, shape (SERIES_POINTS + 1, k)
        Chebyshev coefficients of ``F_j``, an antiderivative of the speed series in x.
    integral_start : ndarray, shape (k,)
        ``F_j(-1)``, as the same Clenshaw sum computes it (so ``s(u_breaks[j])`` is exact).
    inverse_coefficients : ndarray, shape (SERIES_POINTS, k)
        Chebyshev coefficients of u (in ``sigma = 2 (s - s_breaks[j]) / (s_breaks[j+1] -
        s_breaks[j]) - 1``): the initial guess of u(s).
    length : float
        Total length (m), relative accuracy ``ARC_LENGTH_RTOL``.
    """

    curve: NurbsCurve
    u_breaks: FloatArray
    s_breaks: FloatArray
    speed_coefficients: FloatArray
    integral_coefficients: FloatArray
    integral_start: FloatArray
    inverse_coefficients: FloatArray
    length: float

    def s_of_u(self, u: ArrayLike) -> FloatArray:
        """Return the arc length from the start to ``u``, shape u.shape, in metres.

        Exactly 0 at the start, ``length`` at the end and ``s_breaks[j]`` at every break;
        non-decreasing across breaks (each piece's values are clipped to its own range).
        """
        uu = self.curve.check_parameter(u)
        flat = uu.reshape(-1)
        j = _piece(self.u_breaks, flat)
        return self._s_local(j, self._x(j, flat)).reshape(uu.shape)

    def u_of_s(self, s: ArrayLike) -> FloatArray:
        """Return the parameter at arc length ``s`` (m), shape s.shape.

        ``|s_of_u(u_of_s(s)) - s| <= U_OF_S_ATOL_M`` wherever floats near u are close enough
        to allow it (see ``U_OF_S_ATOL_M``); the ends map exactly onto the domain's ends.
        ``s`` within ``1e-12 * length`` outside ``[0, length]`` is clamped; further out is an
        error.
        """
        ss = np.array(s, dtype=float)
        slack = 1e-12 * self.length
        bad = ~np.isfinite(ss) | (ss < -slack) | (ss > self.length + slack)
        if np.any(bad):
            index = tuple(int(i) for i in np.argwhere(bad)[0]) if ss.ndim else ()
            where = f"s[{', '.join(map(str, index))}]" if ss.ndim else "s"
            raise InvalidInputError(
                f"{where} = {float(ss[index])!r} m is outside [0, {self.length!r}] m; "
                "expected an arc length along the curve"
            )
        flat = np.clip(ss, 0.0, self.length).reshape(-1)
        j = _piece(self.s_breaks, flat)
        a, b = self.u_breaks[j], self.u_breaks[j + 1]
        s0, s1 = self.s_breaks[j], self.s_breaks[j + 1]
        with np.errstate(divide="ignore", invalid="ignore"):
            sigma = np.where(s1 > s0, 2.0 * (flat - s0) / (s1 - s0) - 1.0, -1.0)
        guess = np.clip(_series(self.inverse_coefficients[:, j], sigma), a, b)
        # The ends of a piece invert exactly: s_of_u(u_breaks[j]) is s_breaks[j] bit for bit.
        guess = np.where(flat <= s0, a, np.where(flat >= s1, b, guess))
        return self._solve(j, flat, guess).reshape(ss.shape)

    def _x(self, j: IntArray, u: FloatArray) -> FloatArray:
        a, b = self.u_breaks[j], self.u_breaks[j + 1]
        return np.clip(2.0 * (u - a) / (b - a) - 1.0, -1.0, 1.0)

    def _s_local(self, j: IntArray, x: FloatArray) -> FloatArray:
        half = 0.5 * (self.u_breaks[j + 1] - self.u_breaks[j])
        f = _series(self.integral_coefficients[:, j], x) - self.integral_start[j]
        return np.clip(self.s_breaks[j] + half * f, self.s_breaks[j], self.s_breaks[j + 1])

    def _solve(self, j: IntArray, target: FloatArray, guess: FloatArray) -> FloatArray:
        """Solve ``s(u) = target`` on pieces ``j`` from ``guess`` by safeguarded Newton.

        The residual is ``s_of_u``'s own polynomial, so the answer round-trips. Steps that
        leave the bracket (or meet a non-positive slope) bisect; the best float evaluated is
        returned (within one ulp of the root when the tolerance is out of reach).
        """
        lo, hi = self.u_breaks[j].copy(), self.u_breaks[j + 1].copy()
        u, best = guess.copy(), guess.copy()
        best_err = np.full(u.shape, np.inf)
        active = np.arange(u.size)
        for _ in range(MAX_NEWTON_STEPS):
            ja, ua = j[active], u[active]
            x = self._x(ja, ua)
            err = self._s_local(ja, x) - target[active]
            better = np.abs(err) < best_err[active]
            best[active[better]], best_err[active[better]] = ua[better], np.abs(err[better])
            keep = np.abs(err) > U_OF_S_NEWTON_TOL_M
            active, ja, ua, x, err = active[keep], ja[keep], ua[keep], x[keep], err[keep]
            if active.size == 0:
                break
            la = np.where(err < 0, ua, lo[active])
            ha = np.where(err < 0, hi[active], ua)
            v = _series(self.speed_coefficients[:, ja], x)
            with np.errstate(divide="ignore", invalid="ignore"):
                step = ua - err / v
            newton = (v > 0) & (step >= la) & (step <= ha)
            nxt = np.where(newton, step, 0.5 * (la + ha))
            lo[active], hi[active], u[active] = la, ha, nxt
            # A step that rounds to u itself means no float is closer to the root.
            active = active[nxt != ua]
            if active.size == 0:
                break
        return best


def _piece(breaks: FloatArray, values: FloatArray) -> IntArray:
    j = np.searchsorted(breaks, values, side="right") - 1
    return np.clip(j, 0, len(breaks) - 2)


def _speed_series(
    curve: NurbsCurve, lo: FloatArray, hi: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Sample the speed on pieces ``[lo, hi]`` (k,): nodes (k, n), speeds (k, n), series (n, k)."""
    u = lo[:, None] + (hi - lo)[:, None] * _FRACTIONS
    v = speed(curve, u)
    return u, v, _TO_COEFFICIENTS @ v.T


def _sampling_noise(u: FloatArray, v: FloatArray) -> FloatArray:
    """Round-off floor (m per unit of u) of the coefficients from samples ``v`` at ``u`` (k, n).

    ``NOISE_ULPS * spacing(u) * max |dv/du|``, the slope taken between neighbouring nodes.
    """
    du, dv = np.diff(u, axis=1), np.abs(np.diff(v, axis=1))
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = np.where(du > 0, dv / du, 0.0)
    return NOISE_ULPS * np.spacing(np.max(np.abs(u), axis=1)) * np.max(slope, axis=1)


def arc_length(curve: NurbsCurve) -> ArcLength:
    """Build the arc-length table of ``curve`` (adaptive piecewise Chebyshev per knot span).

    Returns
    -------
    ArcLength
        With ``length`` accurate to a relative ``ARC_LENGTH_RTOL``, or, where the speed
        varies so fast that its samples carry more round-off than that, to the sampling noise
        floor (about ``NOISE_ULPS * spacing(u) * |dv/du|`` per unit of u on such pieces).

    Raises
    ------
    NurbsplanError
        If a piece fails to converge within ``MAX_LEVELS`` bisections (not seen in practice:
        the tolerance converges across kinks and the noise floor at fast spots).
    """
    b = curve.breakpoints
    lo, hi = b[:-1], b[1:]
    mean_speed = 0.0
    found: list[tuple[FloatArray, FloatArray]] = []
    for level in range(MAX_LEVELS):
        u, v, c = _speed_series(curve, lo, hi)
        if level == 0:
            mean_speed = float(np.sum(0.5 * (hi - lo) * (_T_INTEGRALS @ c))) / (b[-1] - b[0])
        tail = np.max(np.abs(c[-TAIL_COEFFICIENTS:]), axis=0)
        scale = np.maximum(np.max(v, axis=1), mean_speed)
        ok = tail <= ARC_LENGTH_RTOL * scale + _sampling_noise(u, v)
        found.append((lo[ok], c[:, ok]))
        mid = 0.5 * (lo + hi)
        lo, hi = np.concatenate([lo[~ok], mid[~ok]]), np.concatenate([mid[~ok], hi[~ok]])
        if lo.size == 0:
            break
    else:
        raise NurbsplanError(
            f"arc length did not converge to {ARC_LENGTH_RTOL:g} on {lo.size} pieces near "
            f"u = {float(lo[0])!r} after {MAX_LEVELS} bisections"
        )
    starts = np.concatenate([f[0] for f in found])
    order = np.argsort(starts, kind="stable")
    u_breaks = np.append(starts[order], b[-1])
    coefficients = np.ascontiguousarray(np.concatenate([f[1] for f in found], axis=1)[:, order])
    integral = np.asarray(chebyshev.chebint(coefficients, lbnd=-1, axis=0), dtype=float)
    k = len(order)
    start = _series(integral, np.full(k, -1.0))
    end = _series(integral, np.full(k, 1.0))
    half = 0.5 * np.diff(u_breaks)
    s_breaks = np.concatenate([[0.0], np.cumsum(np.maximum(half * (end - start), 0.0))])
    table = ArcLength(curve, u_breaks, s_breaks, coefficients, integral, start,
                      np.zeros((SERIES_POINTS, k)), length=float(s_breaks[-1]))
    inverse = _inverse_coefficients(table)
    for a in (u_breaks, s_breaks, coefficients, integral, start, inverse):
        a.setflags(write=False)
    return replace(table, inverse_coefficients=inverse)


def _inverse_coefficients(table: ArcLength) -> FloatArray:
    """Chebyshev coefficients (n, k) of u in sigma on each piece, from u(s) at the nodes."""
    k = len(table.u_breaks) - 1
    s0, ds = table.s_breaks[:-1], np.diff(table.s_breaks)
    a, du = table.u_breaks[:-1], np.diff(table.u_breaks)
    j = np.repeat(np.arange(k), SERIES_POINTS)
    target = (s0[:, None] + ds[:, None] * _FRACTIONS).reshape(-1)
    guess = (a[:, None] + du[:, None] * _FRACTIONS).reshape(-1)
    u = table._solve(j, target, guess).reshape(k, SERIES_POINTS)
    return np.ascontiguousarray(_TO_COEFFICIENTS @ u.T)


def curvature(curve: NurbsCurve, u: ArrayLike) -> FloatArray:
    """Return the curvature ``kappa = |C' x C''| / |C'|^3`` (1/m), shape u.shape.

    ``inf`` where ``C'(u) = 0`` (a stationary point of the parametrisation).
    """
    d = curve.derivatives(u, order=2)
    cross = np.linalg.norm(np.cross(d[1], d[2]), axis=-1)
    v = np.linalg.norm(d[1], axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(v > 0, cross / v**3, np.inf)


def curvature_derivative_s(curve: NurbsCurve, u: ArrayLike) -> FloatArray:
    """Return ``d kappa / ds`` (1/m^2), shape u.shape.

    With ``c = C' x C''``, ``c' = C' x C'''`` and ``v = |C'|``::

        d kappa/du = (c . c') / (|c| v^3) - 3 |c| (C' . C'') / v^5,   d kappa/ds = (d kappa/du) / v

    At interior knots this is the right-hand limit (``C'''`` may jump there). Where
    ``c = 0`` (a straight piece or an inflection) ``|c|`` is not differentiable and 0 is
    returned; ``nan`` where ``C' = 0``.
    """
    d = curve.derivatives(u, order=3)
    c = np.cross(d[1], d[2])
    dc = np.cross(d[1], d[3])
    norm_c = np.linalg.norm(c, axis=-1)
    v = np.linalg.norm(d[1], axis=-1)
    va = np.sum(d[1] * d[2], axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        first = np.where(norm_c > 0, np.sum(c * dc, axis=-1) / (norm_c * v**3), 0.0)
        dkappa_du = first - 3 * norm_c * va / v**5
        return np.where(v > 0, dkappa_du / v, np.nan)


@dataclass(frozen=True, eq=False)
class CurvaturePeaks:
    """Local maxima of curvature along a curve, in order of u.

    Attributes
    ----------
    u : ndarray, shape (k,)
        Parameters of the peaks.
    s : ndarray, shape (k,)
        Their arc-length positions (m).
    curvature : ndarray, shape (k,)
        Curvature at the peaks (1/m).
    radius : ndarray, shape (k,)
        Radius of curvature ``1 / curvature`` (m).
    """

    u: FloatArray
    s: FloatArray
    curvature: FloatArray
    radius: FloatArray


def curvature_peaks(
    curve: NurbsCurve,
    arc: ArcLength | None = None,
    prominence_rtol: float = PEAK_PROMINENCE_RTOL,
) -> CurvaturePeaks:
    """Find the local maxima of curvature (including maxima at the curve's ends).

    Curvature is sampled ``PEAK_SAMPLES_PER_SPAN`` times per knot span; sampled maxima whose
    prominence exceeds ``prominence_rtol`` times the largest curvature are refined by
    bisection on the sign change of ``d kappa / ds`` to the last ulp of u (a maximum at a
    knot, where ``d kappa / ds`` jumps, is found the same way).

    Parameters
    ----------
    curve : NurbsCurve
    arc : ArcLength, optional
        The curve's arc-length table (built if not given), for the ``s`` of each peak.
    prominence_rtol : float
        Relative prominence below which a maximum is ignored.

    Returns
    -------
    CurvaturePeaks
        Empty for a curve of constant curvature (a line, a circle).
    """
    if arc is None:
        arc = arc_length(curve)
    u = span_grid(curve, PEAK_SAMPLES_PER_SPAN)
    kappa = curvature(curve, u)
    # A stationary point (infinite curvature) is a peak: stand it above every finite value.
    regular = np.isfinite(kappa)
    ceiling = 2.0 * float(kappa[regular].max(initial=0.0)) + 1.0
    sampled = np.where(regular, kappa, ceiling)
    top = float(sampled.max())
    # Mirror the samples about both ends so that a maximum at an end is an ordinary peak
    # whose prominence is measured on the one side that exists.
    n = len(sampled)
    mirrored = np.concatenate([sampled[:0:-1], sampled, sampled[-2::-1]])
    found, _ = find_peaks(mirrored, prominence=max(prominence_rtol * top, 1e-300))
    index = found[(found >= n - 1) & (found <= 2 * n - 2)] - (n - 1)
    lo = u[np.maximum(index - 1, 0)]
    hi = u[np.minimum(index + 1, len(u) - 1)]
    slope_lo = curvature_derivative_s(curve, lo)
    slope_hi = curvature_derivative_s(curve, hi)
    bracketed = (slope_lo >= 0) & (slope_hi <= 0) & (index > 0) & (index < len(u) - 1)

    def minus_slope(x: FloatArray, idx: NDArray[np.intp]) -> tuple[FloatArray, FloatArray]:
        return -np.nan_to_num(curvature_derivative_s(curve, x)), np.zeros_like(x)

    refined = bracketed_newton(minus_slope, lo, hi, 0.5 * (lo + hi), ftol=0.0).x
    u_peak = np.where(bracketed, refined, u[index])
    k_peak = curvature(curve, u_peak)
    # Keep the better of the refined point and the sample (guards a bracket that holds a jump).
    use_sample = sampled[index] > k_peak
    u_peak = np.where(use_sample, u[index], u_peak)
    k_peak = np.where(use_sample, kappa[index], k_peak)
    with np.errstate(divide="ignore"):
        radius = 1.0 / k_peak
    return CurvaturePeaks(u=u_peak, s=arc.s_of_u(u_peak), curvature=k_peak, radius=radius)
