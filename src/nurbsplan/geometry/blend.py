"""Corner blending: a curvature-continuous quintic in place of a corner, within a tolerance.

At a corner ``P`` between segments ``a`` and ``b`` both are trimmed by the same arc length
``d`` (at most :data:`MAX_TRIM_FRACTION` of either, so that the blends at the two ends of a
segment never meet), and the gap is closed by the quintic Bezier that matches, at each trim
point, the point, the unit tangent ``T`` and the curvature vector ``K = C''(s)``: with the
parametric speed ``lambda`` at both ends and no parametric acceleration of arc length
(``B' = lambda T``, ``B'' = lambda^2 K``)::

    Q1 = Q0 + lambda T0 / 5        Q2 = Q0 + 2 lambda T0 / 5 + lambda^2 K0 / 20
    Q4 = Q5 - lambda T5 / 5        Q3 = Q5 - 2 lambda T5 / 5 + lambda^2 K5 / 20

(``B'(0) = 5 (Q1 - Q0)``, ``B''(0) = 20 (Q2 - 2 Q1 + Q0)``), ``lambda`` the chord
``|Q5 - Q0|``. Position, tangent and curvature are continuous at both ends: the joints are G2.
``d`` is the largest trim whose blend's distance from the corner ``P``, measured by the
closest-point projection (:func:`nurbsplan.geometry.projection.closest_point`), is at most
the tolerance: ``d`` starts at its largest value and shrinks by 0.999 times the ratio
tolerance / deviation until it holds. The blend's midpoint, whose distance from the corner
bounds the deviation from above (and equals it for a corner of two lines, by symmetry),
steers the search; the projection measures the blend that is kept.

Tool axes (:attr:`Segment.tool_axis <nurbsplan.geometry.path.Segment.tool_axis>`): a blend
takes the corner's axis at both its ends (the end axis of the segment before the corner, or,
if that one has none, the start axis of the one after); a trimmed segment keeps its start
axis at its (cut) start and its end axis at its (cut) end. So the axis at every joint of the
blended chain is the programmed axis of the corner it replaces, and a segment whose start and
end axes differ turns over its shortened length.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from nurbsplan.errors import InvalidInputError
from nurbsplan.geometry.arclength import ArcLength, arc_length
from nurbsplan.geometry.nurbs import NurbsCurve
from nurbsplan.geometry.path import Segment, unit_derivatives
from nurbsplan.geometry.primitives import sub_curve
from nurbsplan.geometry.projection import closest_point

FloatArray = NDArray[np.float64]

#: A blend may use at most this fraction of each neighbouring segment's length.
MAX_TRIM_FRACTION = 0.45

#: Corners turning by more than this (rad) are not blended (a reversal would need a loop):
#: they stay exact stops. 179 deg.
MAX_BLEND_ANGLE_RAD = np.deg2rad(179.0)

#: Shrink steps allowed when searching the trim.
MAX_TRIM_STEPS = 60


@dataclass(frozen=True)
class BlendReport:
    """What a blend did: the corner's ``source`` (the segment before it), the trim ``d`` (m)
    on each side, and the blend's measured deviation from the corner (m)."""

    source: str
    trim: float
    deviation: float
    tolerance: float


def quintic_blend(q0: FloatArray, t0: FloatArray, k0: FloatArray, q5: FloatArray,
                  t5: FloatArray, k5: FloatArray) -> NurbsCurve:
    """The G2 quintic Bezier from ``q0`` (tangent ``t0``, curvature vector ``k0``) to ``q5``
    (``t5``, ``k5``); module docstring."""
    lam = float(np.linalg.norm(q5 - q0))
    points = np.array([
        q0,
        q0 + lam * t0 / 5,
        q0 + 2 * lam * t0 / 5 + lam**2 * k0 / 20,
        q5 - 2 * lam * t5 / 5 + lam**2 * k5 / 20,
        q5 - lam * t5 / 5,
        q5,
    ])
    return NurbsCurve.bspline(5, np.array([0.0] * 6 + [1.0] * 6), points)


def _trimmed(curve: NurbsCurve, arc: ArcLength, start: float, end: float) -> NurbsCurve:
    """``curve`` without ``start`` m of arc length at its start and ``end`` m at its end."""
    if start == 0.0 and end == 0.0:
        return curve
    u_lo, u_hi = curve.domain
    if start > 0:
        u_lo = float(arc.u_of_s(np.array([start]))[0])
    if end > 0:
        u_hi = float(arc.u_of_s(np.array([arc.length - end]))[0])
    return sub_curve(curve, u_lo, u_hi)


def _end_state(curve: NurbsCurve, arc: ArcLength, at_start: bool,
               trim: float) -> tuple[FloatArray, ...]:
    """Point, unit tangent and curvature vector of ``curve`` at arc length ``trim`` from
    its start (``at_start``) or its end."""
    s = trim if at_start else arc.length - trim
    u = float(arc.u_of_s(np.array([s]))[0])
    t, k = unit_derivatives(curve, u)
    return curve.evaluate(np.array([u]))[0], t, k


def blend_corner(a: NurbsCurve, b: NurbsCurve, tolerance: float, *,
                 max_trim: float | None = None, arcs: tuple[ArcLength, ArcLength] | None = None
                 ) -> tuple[NurbsCurve, float, float]:
    """The blend of the corner where ``a`` ends and ``b`` starts: ``(blend, d, deviation)``.

    ``max_trim`` (m) bounds the trim ``d`` (default :data:`MAX_TRIM_FRACTION` of the shorter
    segment); ``arcs`` are the two curves' arc-length tables, when the caller has them.
    """
    arc_a, arc_b = arcs if arcs is not None else (arc_length(a), arc_length(b))
    corner = a.evaluate(a.domain[1])
    if max_trim is None:
        max_trim = MAX_TRIM_FRACTION * min(arc_a.length, arc_b.length)
    d = max_trim
    if not (np.isfinite(tolerance) and tolerance > 0):
        raise InvalidInputError(f"corner tolerance is {tolerance!r} m; expected > 0")
    for _ in range(MAX_TRIM_STEPS):
        q0, t0, k0 = _end_state(a, arc_a, False, d)
        q5, t5, k5 = _end_state(b, arc_b, True, d)
        blend = quintic_blend(q0, t0, k0, q5, t5, k5)
        # the blend's midpoint bounds the distance from above (exact for a symmetric corner
        # of two lines): the projection runs once that bound is within the tolerance
        deviation = float(np.linalg.norm(blend.evaluate(0.5) - corner))
        if deviation <= tolerance:
            deviation = float(closest_point(blend, corner).distance)
            return blend, d, deviation
        # the deviation is proportional to d between lines, nearly so elsewhere
        d *= max(0.25, min(0.99, 0.999 * tolerance / deviation))
    raise InvalidInputError(
        f"no corner blend within {tolerance * 1e6:.6g} um found (deviation "
        f"{deviation * 1e6:.6g} um at a trim of {d * 1e3:.3g} mm); expected a larger tolerance"
    )


def blend_corners(segments: list[Segment], tolerances: list[float | None],
                  angles: list[float]) -> tuple[list[Segment], list[BlendReport]]:
    """Blend the corners of a chain of segments.

    Parameters
    ----------
    segments : list of Segment
        The chain (consecutive segments meet).
    tolerances : list of float or None, length ``len(segments) - 1``
        For joint ``i`` (between segments ``i`` and ``i + 1``): the blend tolerance (m), or
        None for an exact stop (not blended).
    angles : list of float
        The joints' corner angles (rad); tangent joints (0) are never blended.

    Returns
    -------
    segments, reports
        The new chain with a ``"blend"`` segment in every blended corner (its source is the
        segment before the corner's), and one :class:`BlendReport` per blend.
    """
    n = len(segments)
    if len(tolerances) != n - 1 or len(angles) != n - 1:
        raise InvalidInputError(f"{len(tolerances)} tolerances and {len(angles)} angles for "
                                f"{n - 1} joints; expected {n - 1} of each")
    arcs = [arc_length(s.curve) for s in segments]
    lengths = [a.length for a in arcs]
    blended = [tol is not None and 0 < ang <= MAX_BLEND_ANGLE_RAD
               for tol, ang in zip(tolerances, angles, strict=True)]
    trims_end = [0.0] * n
    trims_start = [0.0] * n
    blends: dict[int, tuple[NurbsCurve, BlendReport]] = {}
    for i in range(n - 1):
        tol = tolerances[i]
        if not blended[i] or tol is None:
            continue
        a, b = segments[i].curve, segments[i + 1].curve
        curve, d, dev = blend_corner(
            a, b, tol, max_trim=MAX_TRIM_FRACTION * min(lengths[i], lengths[i + 1]),
            arcs=(arcs[i], arcs[i + 1]))
        trims_end[i] = d
        trims_start[i + 1] = d
        blends[i] = (curve, BlendReport(segments[i].source, d, dev, tol))
    out: list[Segment] = []
    reports: list[BlendReport] = []
    for i, seg in enumerate(segments):
        curve = _trimmed(seg.curve, arcs[i], trims_start[i], trims_end[i])
        out.append(Segment(curve, seg.kind, seg.source, seg.feedrate, seg.tool_axis))
        if i in blends:
            curve_b, report = blends[i]
            feed = _lower(seg.feedrate, segments[i + 1].feedrate)
            axis = corner_axis(seg, segments[i + 1])
            out.append(Segment(curve_b, "blend", seg.source, feed,
                               None if axis is None else (axis, axis)))
            reports.append(report)
    return out, reports


def corner_axis(before: Segment, after: Segment) -> tuple[float, float, float] | None:
    """The tool axis at the corner where ``before`` ends and ``after`` starts (module
    docstring): ``before``'s end axis, else ``after``'s start axis, else None."""
    if before.tool_axis is not None:
        return before.tool_axis[1]
    if after.tool_axis is not None:
        return after.tool_axis[0]
    return None


def _lower(a: float | None, b: float | None) -> float | None:
    if a is None:
        return b
    if b is None:
        return a
    return min(a, b)
