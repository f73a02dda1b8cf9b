"""The tool path of a contour: many segments, one exact NURBS, joints classified.

A :class:`Path` is a chain of NURBS segments (lines and arcs are NURBS too:
:mod:`nurbsplan.geometry.primitives`), each with its feedrate cap and its source. It is held
as **one** NURBS curve, :attr:`Path.curve`, which is the chain itself, exactly:

1. every segment is raised to the chain's highest degree ``q`` (:func:`primitives.elevate`);
2. its parameter is mapped onto ``[U_i, U_{i+1}]`` of a global parameter in [0, 1], the
   widths proportional to the segments' control-polygon lengths (so that ``|C'|`` stays of
   one order along the chain);
3. its weights are scaled by one factor so that its first weight equals the previous
   segment's last (a NURBS does not change when all its weights are scaled);
4. the knot vectors are joined with multiplicity ``q`` at each joint, where the shared
   control point is the joint itself (the curve is C0 in its parameter there whatever the
   geometry).

So every stage that takes a curve (arc length and u(s), the interpolators, the IK path, the
planners, the projection) takes a path: a single curve is a path of one segment. Across a
joint the derivatives with respect to the parameter may jump while the geometry is smooth;
the stages work in arc length, where a tangent (G1) joint is continuous in ``C'(s)`` and a
G2 joint also in ``C''(s)``.

Each joint is classified from the one-sided derivatives in arc length: a **corner** (C0: the
unit tangents differ by more than :data:`TANGENT_ANGLE_RTOL_RAD`) with its angle, **G1**
(tangent, the curvature vector jumps by more than :data:`CURVATURE_JUMP_RTOL` of the larger
curvature of the two segments or of ``1 / length``), or **G2** (curvature continuous).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nurbsplan.errors import InvalidInputError
from nurbsplan.geometry.arclength import ArcLength, arc_length
from nurbsplan.geometry.nurbs import NurbsCurve
from nurbsplan.geometry.primitives import elevate

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: Joints whose unit tangents differ by less than this angle (rad) are tangent (G1): 1 urad
#: is 1 um of sideways motion per metre, below any CAM output's tangency tolerance.
TANGENT_ANGLE_RTOL_RAD = 1e-6

#: A curvature-vector jump below this fraction of the larger curvature (or of 1 / length)
#: is curvature continuous (G2).
CURVATURE_JUMP_RTOL = 1e-6

#: Consecutive segments must meet within this distance (m); readers snap their gaps first.
JOINT_ATOL_M = 1e-9

SegmentKind = Literal["line", "arc", "helix", "spline", "blend"]
Vector = tuple[float, float, float]
JointKind = Literal["corner", "G1", "G2"]


@dataclass(frozen=True, eq=False)
class Segment:
    """One element of a path.

    Attributes
    ----------
    curve : NurbsCurve
        Its geometry (m), in its own parameter.
    kind : str
        ``"line"``, ``"arc"``, ``"helix"``, ``"spline"`` or ``"blend"`` (a corner blend).
    source : str
        Where it came from (``"part.ngc:12"``), for messages and the ``block`` column.
    feedrate : float or None
        Its feedrate cap (m/s); None: the job's F_max.
    tool_axis : (Vector, Vector) or None
        The tool axis at the segment's start and at its end: unit vectors from the tool tip
        towards the spindle, in the path's (workpiece) frame, as a program gives them (G-code
        I J K tool vectors); None where the program gives none up to this segment. Between
        its ends the axis is the planner's interpolation
        (:class:`~nurbsplan.robot.axis_points.AxisPoints`), not a property of the segment.
    """

    curve: NurbsCurve
    kind: SegmentKind = "spline"
    source: str = ""
    feedrate: float | None = None
    tool_axis: tuple[Vector, Vector] | None = None


@dataclass(frozen=True)
class Joint:
    """The joint between segments ``index - 1`` and ``index``.

    Attributes
    ----------
    index : int
    s : float
        Arc length of the joint along the path (m).
    kind : "corner" | "G1" | "G2"
    angle : float
        Angle between the incoming and outgoing unit tangents (rad); 0 for a tangent joint.
    curvature_jump : float
        ``|C''(s+) - C''(s-)|`` (1/m).
    """

    index: int
    s: float
    kind: JointKind
    angle: float
    curvature_jump: float


@dataclass(frozen=True, eq=False)
class Path:
    """A chain of segments as one exact NURBS curve; build it with :func:`make_path`.

    Attributes
    ----------
    segments : tuple of Segment
    curve : NurbsCurve
        The whole chain (module docstring), parameter in [0, 1].
    arc : ArcLength
        Arc length and u(s) of :attr:`curve`.
    u_breaks : ndarray, shape (k + 1,)
        Global parameter of the segment ends.
    s_breaks : ndarray, shape (k + 1,)
        Arc length (m) of the segment ends; ``s_breaks[-1] == length``.
    joints : tuple of Joint
        The ``k - 1`` interior joints.
    """

    segments: tuple[Segment, ...]
    curve: NurbsCurve
    arc: ArcLength
    u_breaks: FloatArray
    s_breaks: FloatArray
    joints: tuple[Joint, ...] = field(default=())

    @property
    def length(self) -> float:
        """Total arc length (m)."""
        return float(self.arc.length)

    def segment_index(self, s: ArrayLike) -> IntArray:
        """Index of the segment holding each arc length ``s`` (m); a joint belongs to the
        segment after it, the end to the last."""
        ss = np.asarray(s, dtype=float)
        idx = np.searchsorted(self.s_breaks, ss, side="right") - 1
        result: IntArray = np.clip(idx, 0, len(self.segments) - 1).astype(np.intp)
        return result

    def segment_lengths(self) -> FloatArray:
        """Arc length of each segment (m), shape (k,)."""
        result: FloatArray = np.diff(self.s_breaks)
        return result

    def corners(self) -> tuple[Joint, ...]:
        """The joints that are corners (C0)."""
        return tuple(j for j in self.joints if j.kind == "corner")

    def split(self, at: ArrayLike) -> tuple[Path, ...]:
        """The path cut at the joints with these indices, as consecutive paths (the segments
        themselves, with their feedrates and tool axes)."""
        cuts = sorted({int(i) for i in np.atleast_1d(np.asarray(at, dtype=int))})
        if any(not 0 < i < len(self.segments) for i in cuts):
            raise InvalidInputError(
                f"split at joints {cuts}; expected indices between 1 and {len(self.segments) - 1}"
            )
        bounds = [0, *cuts, len(self.segments)]
        return tuple(make_path(self.segments[a:b]) for a, b in zip(bounds[:-1], bounds[1:],
                                                                  strict=True))


def as_path(curve: NurbsCurve | Path) -> Path:
    """A path as it is, a curve as a path of one segment."""
    if isinstance(curve, Path):
        return curve
    return make_path([Segment(curve)])


def _polygon_length(curve: NurbsCurve) -> float:
    return float(np.sum(np.linalg.norm(np.diff(curve.control_points, axis=0), axis=1)))


def make_path(segments: list[Segment] | tuple[Segment, ...]) -> Path:
    """Join segments end to end into a :class:`Path` (module docstring).

    Raises
    ------
    InvalidInputError
        No segment, or a segment that does not start within :data:`JOINT_ATOL_M` of the end
        of the one before (naming both sources and the gap).
    """
    segments = tuple(segments)
    if not segments:
        raise InvalidInputError("a path needs at least one segment; got none")
    if len(segments) == 1:
        curve = segments[0].curve
        u0, u1 = curve.domain
        arc = arc_length(curve)
        return Path(segments, curve, arc, np.array([u0, u1]), np.array([0.0, arc.length]))
    for i in range(1, len(segments)):
        a = segments[i - 1].curve.evaluate(segments[i - 1].curve.domain[1])
        b = segments[i].curve.evaluate(segments[i].curve.domain[0])
        gap = float(np.linalg.norm(a - b))
        if gap > JOINT_ATOL_M:
            raise InvalidInputError(
                f"{segments[i].source or f'segment {i}'} starts {gap * 1e3:.6g} mm from the end of "
                f"{segments[i - 1].source or f'segment {i - 1}'}; expected consecutive segments "
                f"to meet within {JOINT_ATOL_M * 1e3:g} mm"
            )
    curve, u_breaks = _join([s.curve for s in segments])
    arc = arc_length(curve)
    s_breaks = np.asarray(arc.s_of_u(u_breaks), dtype=float)
    s_breaks[0], s_breaks[-1] = 0.0, arc.length
    joints = tuple(classify_joint(segments[i - 1].curve, segments[i].curve, i,
                                  float(s_breaks[i]), arc.length)
                   for i in range(1, len(segments)))
    return Path(segments, curve, arc, u_breaks, s_breaks, joints)


def _join(curves: list[NurbsCurve]) -> tuple[NurbsCurve, FloatArray]:
    q = max(c.degree for c in curves)
    raised = [elevate(c, q) for c in curves]
    widths = np.array([max(_polygon_length(c), 1e-300) for c in raised])
    u_breaks = np.concatenate([[0.0], np.cumsum(widths) / np.sum(widths)])
    u_breaks[-1] = 1.0
    knots: list[FloatArray] = [np.zeros(q + 1)]
    points: list[FloatArray] = []
    weights: list[FloatArray] = []
    scale = 1.0
    for i, c in enumerate(raised):
        lo, hi = c.domain
        mapped = u_breaks[i] + (c.knots - lo) * ((u_breaks[i + 1] - u_breaks[i]) / (hi - lo))
        interior = mapped[q + 1 : -(q + 1)]
        w = c.weights
        if i == 0:
            points.append(c.control_points)
            weights.append(w)
        else:
            # the joint is the previous segment's last control point; this segment's weights
            # are scaled so that its first weight equals that point's weight
            scale = float(weights[-1][-1]) / float(w[0])
            points.append(c.control_points[1:])
            weights.append(w[1:] * scale)
            knots.append(np.full(q, u_breaks[i]))
        knots.append(interior)
    knots.append(np.ones(q + 1))
    all_weights = np.concatenate(weights)
    all_weights /= np.max(all_weights)  # keep the weights of a long chain near 1
    curve = NurbsCurve(q, np.concatenate(knots), np.concatenate(points), all_weights)
    return curve, u_breaks


def end_derivatives(curve: NurbsCurve, at_start: bool) -> tuple[FloatArray, FloatArray]:
    """Unit tangent and curvature vector ``C''(s)`` (1/m) at the start or the end of a curve
    (the end's are the left-hand limits of its last span)."""
    u = curve.domain[0] if at_start else curve.domain[1]
    return unit_derivatives(curve, u)


def unit_derivatives(curve: NurbsCurve, u: float) -> tuple[FloatArray, FloatArray]:
    """Unit tangent and curvature vector ``C''(s) = (C'' - (C'' . t) t) / |C'|^2`` (1/m) at
    the parameter ``u`` (right-hand limits at a knot, left-hand at the domain's end)."""
    d = curve.derivatives(np.array([u]), order=2)[:, 0]
    speed = float(np.linalg.norm(d[1]))
    if not speed > 0:
        raise InvalidInputError(f"the path's parameter speed vanishes at u = {u:.17g}; "
                                "expected a regular curve")
    t = d[1] / speed
    k = (d[2] - np.dot(d[2], t) * t) / speed**2
    return t, k


def _curvature_scale(curve: NurbsCurve) -> float:
    """The largest curvature (1/m) of ``curve`` at 9 points: the scale of its round-off."""
    u = np.linspace(*curve.domain, 9)
    d = curve.derivatives(u, order=2)
    cross = np.linalg.norm(np.cross(d[1], d[2]), axis=-1)
    speed = np.linalg.norm(d[1], axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa = np.where(speed > 0, cross / speed**3, 0.0)
    return float(np.max(kappa))


def classify_joint(before: NurbsCurve, after: NurbsCurve, index: int, s: float,
                   length: float) -> Joint:
    """The :class:`Joint` where ``before`` ends and ``after`` starts (module docstring);
    ``length`` (m) of the whole path sets the curvature scale of a joint of two lines."""
    t0, k0 = end_derivatives(before, at_start=False)
    t1, k1 = end_derivatives(after, at_start=True)
    angle = float(math.atan2(np.linalg.norm(np.cross(t0, t1)), float(np.dot(t0, t1))))
    jump = float(np.linalg.norm(k1 - k0))
    scale = max(_curvature_scale(before), _curvature_scale(after), 1.0 / length)
    kind: JointKind
    if angle > TANGENT_ANGLE_RTOL_RAD:
        kind = "corner"
    elif jump > CURVATURE_JUMP_RTOL * scale:
        kind = "G1"
    else:
        kind = "G2"
    return Joint(index, s, kind, angle, jump)
