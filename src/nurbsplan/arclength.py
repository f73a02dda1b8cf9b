"""Arc length s(u), its inverse u(s), curvature and the curvature peaks of a NURBS curve.

:func:`arc_length` integrates the speed ``|C'(u)|`` by Gauss-Legendre quadrature on every knot
span, bisecting a span's pieces until two successive refinements agree to
``ARC_LENGTH_RTOL``; the accepted pieces form a table (breaks in u, cumulative s) held by the
frozen :class:`ArcLength`. ``s(u)`` adds one more Gauss-Legendre rule from the table break
below u; ``u(s)`` starts from a cubic Hermite guess on the table (slopes ``du/ds = 1/|C'|``)
and finishes with safeguarded Newton (``ds/du = |C'|``) to ``U_OF_S_ATOL_M``.

Curvature is ``kappa = |C' x C''| / |C'|^3`` (The NURBS Book, sec. 1.3 / any differential
geometry text); ``d kappa / ds = (d kappa / du) / |C'|``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial.legendre import leggauss
from numpy.typing import ArrayLike, NDArray
from scipy.signal import find_peaks

from nurbsplan.errors import InvalidInputError, NurbsplanError
from nurbsplan.nurbs import NurbsCurve, span_grid
from nurbsplan.roots import bracketed_newton

FloatArray = NDArray[np.float64]

#: Relative tolerance of the arc-length table: a piece is accepted when its Gauss-Legendre
#: value and the sum over its two halves differ by at most this fraction (of the piece's
#: length, or of the curve's length times its share of the domain, whichever is larger, so
#: that a kink inside a span still converges). The issue asks for 1e-10 or better.
ARC_LENGTH_RTOL = 1e-12

#: Accuracy of ``u_of_s`` in arc length: ``|s(u(s)) - s| <= U_OF_S_ATOL_M`` (1e-9 mm).
U_OF_S_ATOL_M = 1e-12

#: Gauss-Legendre nodes per piece (exact for polynomials of degree 15). More pieces of a
#: lower-order rule make s(u) and u(s) cheaper than fewer pieces of a higher one.
GAUSS_NODES = 8

#: Bisection levels allowed per knot span (2**-40 of a span is below double resolution).
MAX_LEVELS = 40

#: Samples per knot span used to locate the curvature peaks before refining them.
PEAK_SAMPLES_PER_SPAN = 64

#: A local maximum of curvature counts as a peak when its prominence exceeds this fraction of
#: the largest curvature: round-off ripple (~1e-15 on a circle) is not a peak.
PEAK_PROMINENCE_RTOL = 1e-9

#: Newton steps allowed in u(s) (quadratic convergence from the Hermite guess needs 2-3;
#: bisection fallbacks need at most ~60).
MAX_NEWTON_STEPS = 100

#: Nodes of the Gauss-Legendre rule that integrates a short Newton step in u(s).
SHORT_GAUSS_NODES = 6

#: A Newton step shorter than this fraction of its piece is integrated with the short rule.
SHORT_STEP = 1e-2

_FULL = leggauss(GAUSS_NODES)
_SHORT = leggauss(SHORT_GAUSS_NODES)


def speed(curve: NurbsCurve, u: ArrayLike) -> FloatArray:
    """Return ``|C'(u)|`` (m per parameter unit), shape u.shape."""
    return np.linalg.norm(curve.evaluate(u, nu=1), axis=-1)


def _gauss(
    curve: NurbsCurve,
    a: FloatArray,
    b: FloatArray,
    rule: tuple[FloatArray, FloatArray] = _FULL,
) -> FloatArray:
    """Integrate the speed from ``a`` to ``b`` (shape (k,) each) with one Gauss-Legendre rule."""
    nodes, weights = rule
    half = 0.5 * (b - a)
    u = (0.5 * (a + b))[:, None] + half[:, None] * nodes
    # Elementwise product and np.sum, not a BLAS dot: np.sum of the 8 weights is exactly 2.0
    # (the dot gives 2 - 2e-16), so a constant speed integrates without a stray ulp.
    return half * np.sum(speed(curve, u) * weights, axis=-1)


@dataclass(frozen=True, eq=False)
class ArcLength:
    """The arc-length table of a curve; build it with :func:`arc_length`.

    Attributes
    ----------
    curve : NurbsCurve
        The curve it measures.
    u_breaks : ndarray, shape (k + 1,)
        Parameters of the table's pieces (every knot is one of them).
    s_breaks : ndarray, shape (k + 1,)
        Arc length (m) from the start to each break; ``s_breaks[-1] == length``.
    speed_start, speed_end : ndarray, shape (k,)
        ``|C'|`` at the start and end of each piece (one-sided), for the u(s) initial guess.
    length : float
        Total length (m), relative accuracy ``ARC_LENGTH_RTOL``.
    """

    curve: NurbsCurve
    u_breaks: FloatArray
    s_breaks: FloatArray
    speed_start: FloatArray
    speed_end: FloatArray
    length: float

    def s_of_u(self, u: ArrayLike) -> FloatArray:
        """Return the arc length from the start to ``u``, shape u.shape, in metres."""
        uu = self.curve.check_parameter(u)
        flat = uu.reshape(-1)
        j = self._piece(self.u_breaks, flat)
        s = self.s_breaks[j] + _gauss(self.curve, self.u_breaks[j], flat)
        return s.reshape(uu.shape)

    def u_of_s(self, s: ArrayLike) -> FloatArray:
        """Return the parameter at arc length ``s`` (m), shape s.shape.

        Accurate to ``|s_of_u(u_of_s(s)) - s| <= U_OF_S_ATOL_M``. ``s`` within
        ``1e-12 * length`` outside ``[0, length]`` is clamped; further out is an error.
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
        j = self._piece(self.s_breaks, flat)
        u0, u1 = self.u_breaks[j], self.u_breaks[j + 1]
        s0, ds = self.s_breaks[j], np.diff(self.s_breaks)[j]
        guess = _hermite_guess(flat, u0, u1, s0, ds, self.speed_start[j], self.speed_end[j])
        return _newton_u_of_s(self.curve, flat, u0, u1, s0, guess).reshape(ss.shape)

    def _piece(self, breaks: FloatArray, values: FloatArray) -> NDArray[np.intp]:
        j = np.searchsorted(breaks, values, side="right") - 1
        return np.clip(j, 0, len(breaks) - 2)


def _newton_u_of_s(
    curve: NurbsCurve,
    target: FloatArray,
    u0: FloatArray,
    u1: FloatArray,
    s0: FloatArray,
    guess: FloatArray,
) -> FloatArray:
    """Solve ``s(u) = target`` on the pieces ``[u0, u1]`` (``s(u0) = s0``) by safeguarded Newton.

    ``s`` at the guess comes from one full Gauss-Legendre rule from ``u0``; each Newton step
    then adds the integral over the step, with ``SHORT_GAUSS_NODES`` nodes when the step is
    below ``SHORT_STEP`` of the piece (error ~ (step/piece)**12 relative, far below round-off),
    so an iteration costs a fraction of a full rule. Steps that leave the bracket bisect.
    """
    lo, hi = u0.copy(), u1.copy()
    u = guess.copy()
    s_u = s0 + _gauss(curve, u0, u)
    active = np.arange(u.size)
    for _ in range(MAX_NEWTON_STEPS):
        ua, err = u[active], s_u[active] - target[active]
        below = err < 0
        lo[active] = np.where(below, ua, lo[active])
        hi[active] = np.where(below, hi[active], ua)
        la, ha = lo[active], hi[active]
        done = (np.abs(err) <= 0.1 * U_OF_S_ATOL_M) | (ha - la <= 4 * np.spacing(ha))
        active, ua, err, la, ha = active[~done], ua[~done], err[~done], la[~done], ha[~done]
        if active.size == 0:
            break
        v = speed(curve, ua)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = ua - err / v
        newton = (v > 0) & (step > la) & (step < ha)
        u_next = np.where(newton, step, 0.5 * (la + ha))
        short = newton & (np.abs(u_next - ua) <= SHORT_STEP * (u1[active] - u0[active]))
        s_next = np.empty_like(u_next)
        s_next[short] = s_u[active[short]] + _gauss(curve, ua[short], u_next[short], _SHORT)
        far = active[~short]
        s_next[~short] = s0[far] + _gauss(curve, u0[far], u_next[~short])
        u[active], s_u[active] = u_next, s_next
    return u


def _hermite_guess(
    s: FloatArray,
    u0: FloatArray,
    u1: FloatArray,
    s0: FloatArray,
    ds: FloatArray,
    v0: FloatArray,
    v1: FloatArray,
) -> FloatArray:
    """Cubic Hermite interpolation of u(s) on a piece, with end slopes ``1 / |C'|``."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(ds > 0, (s - s0) / ds, 0.0)
        m0 = np.where(v0 > 0, ds / v0, u1 - u0)
        m1 = np.where(v1 > 0, ds / v1, u1 - u0)
    t2, t3 = t * t, t * t * t
    u = (2 * t3 - 3 * t2 + 1) * u0 + (t3 - 2 * t2 + t) * m0
    u += (-2 * t3 + 3 * t2) * u1 + (t3 - t2) * m1
    return np.clip(u, u0, u1)


def arc_length(curve: NurbsCurve) -> ArcLength:
    """Build the arc-length table of ``curve`` (adaptive Gauss-Legendre per knot span).

    Returns
    -------
    ArcLength
        With ``length`` accurate to a relative ``ARC_LENGTH_RTOL``.

    Raises
    ------
    NurbsplanError
        If a piece fails to converge within ``MAX_LEVELS`` bisections (not seen in practice:
        the tolerance rule converges even across kinks).
    """
    b = curve.breakpoints
    lo, hi = b[:-1], b[1:]
    whole = _gauss(curve, lo, hi)
    estimate = float(whole.sum())
    width = b[-1] - b[0]
    pieces_lo: list[FloatArray] = []
    pieces_s: list[FloatArray] = []
    for _ in range(MAX_LEVELS):
        mid = 0.5 * (lo + hi)
        left, right = _gauss(curve, lo, mid), _gauss(curve, mid, hi)
        halves = left + right
        scale = np.maximum(halves, estimate * (hi - lo) / width)
        ok = np.abs(whole - halves) <= ARC_LENGTH_RTOL * scale
        pieces_lo += [lo[ok], mid[ok]]
        pieces_s += [left[ok], right[ok]]
        lo, hi = np.concatenate([lo[~ok], mid[~ok]]), np.concatenate([mid[~ok], hi[~ok]])
        whole = np.concatenate([left[~ok], right[~ok]])
        if lo.size == 0:
            break
    else:
        raise NurbsplanError(
            f"arc length did not converge to {ARC_LENGTH_RTOL:g} on {lo.size} pieces near "
            f"u = {float(lo[0])!r} after {MAX_LEVELS} bisections"
        )
    starts = np.concatenate(pieces_lo)
    order = np.argsort(starts, kind="stable")
    u_breaks = np.append(starts[order], b[-1])
    piece_s = np.concatenate(pieces_s)[order]
    s_breaks = np.concatenate([[0.0], np.cumsum(piece_s)])
    speed_start = speed(curve, u_breaks[:-1])
    # One-sided speed at each piece's end: evaluate just inside the piece.
    speed_end = speed(curve, np.maximum(np.nextafter(u_breaks[1:], -np.inf), u_breaks[:-1]))
    arrays = (u_breaks, s_breaks, speed_start, speed_end)
    for a in arrays:
        a.setflags(write=False)
    return ArcLength(curve, *arrays, length=float(s_breaks[-1]))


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
