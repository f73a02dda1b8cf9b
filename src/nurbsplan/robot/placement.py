"""Where the path lies in the robot's workspace and how the tool is held along it.

Frames (4x4 homogeneous transforms, metres):

- ``workpiece_in_base``: the workpiece (path) frame in the robot base frame; a path point ``C``
  (workpiece coordinates) is at ``R_w C + t_w`` in the base frame.
- ``tool_in_flange``: the tool centre point (TCP) frame in the flange frame (default: the
  identity, TCP = flange).

Tool orientation along the path (of the TCP frame, in the base frame):

- ``"constant"``: always ``tool_rotation_in_base`` (default ``diag(1, -1, -1)``: tool z
  pointing down, -Z of the base, and tool x along +X of the base);
- ``"tangent"``: tool x along the path tangent; tool z is ``tool_rotation_in_base``'s z axis
  made perpendicular to it (Gram-Schmidt), tool y = z x x;
- ``"free_roll"``: the constant orientation turned about the tool's own z axis by the roll
  ``psi(s)`` of ``Placement.roll`` (a :class:`~nurbsplan.robot.roll.RollSpline`; None: no
  roll). The tool axis is the constant one exactly. :func:`tcp_motion` gives the base
  (constant) orientation; the roll needs the arc length and is applied by
  :func:`nurbsplan.robot.joint_path.joint_path_from_points` (:func:`rolled_motion`).

With ``Placement.tool_axis`` (``"constant"`` and ``"free_roll"`` only) the tool axis is not the
constant one but set by lead and tilt angles relative to the path, by an axis curve given
with it (:mod:`nurbsplan.robot.tilt`), or by axes at points along it (a program's tool
vectors, :mod:`nurbsplan.robot.axis_points`); the constant orientation is swung onto that
axis by the smallest rotation (:func:`tilted_motion`), and a free roll turns it about the axis
on top.

:func:`tcp_motion` also gives the s-derivatives of the TCP pose up to third order (position and
angular velocity), the input of the joint-path derivatives. In tangent mode the rotation's
derivatives come from the tangent's, so the path's fourth derivative is needed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nurbsplan.errors import InvalidInputError
from nurbsplan.robot.axis_points import AxisPoints
from nurbsplan.robot.jets import Jet, frame_rates, tangent_frame
from nurbsplan.robot.roll import RollSpline, rolled
from nurbsplan.robot.tilt import AxisCurve, LeadTilt, ToolAxis, lead_tilt_axis, swing

FloatArray = NDArray[np.float64]

#: Largest accepted deviation of a frame's rotation from a proper rotation (max |R^T R - I|).
FRAME_ATOL = 1e-9
MODES = ("constant", "tangent", "free_roll")
TOOL_DOWN = np.diag([1.0, -1.0, -1.0])


def _frame(name: str, value: ArrayLike, size: int) -> FloatArray:
    array = np.array(value, dtype=float)
    if array.shape != (size, size) or not np.all(np.isfinite(array)):
        raise InvalidInputError(
            f"{name} is {np.array2string(array, precision=4)}; expected a finite "
            f"{size}x{size} matrix"
        )
    rot = array[:3, :3]
    error = float(np.abs(rot.T @ rot - np.eye(3)).max())
    if error > FRAME_ATOL or np.linalg.det(rot) < 0:
        raise InvalidInputError(
            f"{name} has a rotation block with max |R^T R - I| = {error:.3g} and det "
            f"{np.linalg.det(rot):.6g}; expected a proper rotation (within {FRAME_ATOL})"
        )
    if size == 4 and not np.array_equal(array[3], [0.0, 0.0, 0.0, 1.0]):
        raise InvalidInputError(f"{name} has last row {array[3]}; expected [0, 0, 0, 1]")
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class Placement:
    """The workpiece frame, the tool frame and the tool-orientation rule (see the module doc).

    Parameters
    ----------
    workpiece_in_base : array_like, shape (4, 4)
        Default: the identity.
    tool_in_flange : array_like, shape (4, 4)
        Default: the identity (TCP = flange).
    orientation : {"constant", "tangent", "free_roll"}
    tool_rotation_in_base : array_like, shape (3, 3)
        The constant TCP orientation, or in tangent mode the frame whose z axis the tool z
        follows as closely as possible. Default: tool z down, x along +X of the base.
    roll : RollSpline, optional
        ``"free_roll"`` only: the tool's roll about its axis along s (None: no roll).
    tool_axis : LeadTilt, AxisCurve or AxisPoints, optional
        ``"constant"`` and ``"free_roll"`` only: the tool axis along the path (None: the
        constant orientation's z axis; :mod:`nurbsplan.robot.tilt`).
    """

    workpiece_in_base: FloatArray = field(default_factory=lambda: np.eye(4))
    tool_in_flange: FloatArray = field(default_factory=lambda: np.eye(4))
    orientation: str = "constant"
    tool_rotation_in_base: FloatArray = field(default_factory=lambda: TOOL_DOWN.copy())
    roll: RollSpline | None = None
    tool_axis: ToolAxis | None = None

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "workpiece_in_base", _frame("workpiece_in_base", self.workpiece_in_base, 4)
        )
        object.__setattr__(
            self, "tool_in_flange", _frame("tool_in_flange", self.tool_in_flange, 4)
        )
        object.__setattr__(
            self,
            "tool_rotation_in_base",
            _frame("tool_rotation_in_base", self.tool_rotation_in_base, 3),
        )
        if self.orientation not in MODES:
            raise InvalidInputError(
                f"orientation is {self.orientation!r}; expected one of {', '.join(MODES)}"
            )
        if self.roll is not None and self.orientation != "free_roll":
            raise InvalidInputError(
                f"a roll is given with orientation {self.orientation!r}; expected "
                "orientation \"free_roll\""
            )
        if self.tool_axis is not None:
            if not isinstance(self.tool_axis, LeadTilt | AxisCurve | AxisPoints):
                raise InvalidInputError(
                    f"tool_axis is a {type(self.tool_axis).__name__}; expected a LeadTilt, an "
                    "AxisCurve, an AxisPoints or None"
                )
            if self.orientation == "tangent":
                raise InvalidInputError(
                    "a tool axis (lead/tilt angles, an axis curve or axis points) is given with "
                    "orientation "
                    "\"tangent\"; expected orientation \"constant\" or \"free_roll\" (the "
                    "tangent rule sets the tool axis itself)"
                )

    @property
    def flange_in_tool(self) -> FloatArray:
        """Inverse of ``tool_in_flange``, shape (4, 4)."""
        inverse = np.eye(4)
        rot = self.tool_in_flange[:3, :3]
        inverse[:3, :3] = rot.T
        inverse[:3, 3] = -rot.T @ self.tool_in_flange[:3, 3]
        return inverse


def paper_placement() -> Placement:
    """The paper scenario's placement (``shared/kr16-2.md``): the star's origin at
    (800, 0, 800) mm in the base frame, no rotation, tool z down and x along +X, TCP = flange."""
    workpiece = np.eye(4)
    workpiece[:3, 3] = [0.8, 0.0, 0.8]
    return Placement(workpiece_in_base=workpiece)


def _points(name: str, value: ArrayLike, n: int | None = None) -> FloatArray:
    array = np.asarray(value, dtype=float)
    if array.ndim != 2 or array.shape[1] != 3 or (n is not None and len(array) != n):
        expected = f"({n}, 3)" if n is not None else "(n, 3)"
        raise InvalidInputError(f"{name} has shape {array.shape}; expected {expected}")
    finite = np.all(np.isfinite(array), axis=1)
    if not np.all(finite):
        k = int(np.flatnonzero(~finite)[0])
        raise InvalidInputError(f"{name}[{k}] is {array[k]}; expected finite values (m)")
    return array


def _orientation(placement: Placement, tangent: Jet | None, n: int) -> list[FloatArray]:
    if placement.orientation in ("constant", "free_roll"):
        rot = np.broadcast_to(placement.tool_rotation_in_base, (n, 3, 3))
        return [rot] + [np.zeros((n, 3, 3))] * (len(tangent) - 1 if tangent else 0)
    if tangent is None:
        raise InvalidInputError(
            "tangent orientation needs the path tangent (and its derivatives); expected "
            "tangents to be given"
        )
    rot_w = placement.workpiece_in_base[:3, :3]
    in_base = [t @ rot_w.T for t in tangent]
    return tangent_frame(in_base, placement.tool_rotation_in_base[:, 2])


def tcp_poses(
    placement: Placement, position: ArrayLike, tangent: ArrayLike | None = None
) -> FloatArray:
    """TCP poses in the base frame for path points (and tangents) in the workpiece frame.

    Parameters
    ----------
    placement : Placement
    position : array_like, shape (n, 3)
        Path points in the workpiece frame (m).
    tangent : array_like, shape (n, 3), optional
        Path tangents in the workpiece frame; needed in tangent mode.

    Returns
    -------
    ndarray, shape (n, 4, 4)
    """
    points = _points("position", position)
    n = len(points)
    tangents = None if tangent is None else [_points("tangent", tangent, n)]
    rot = _orientation(placement, tangents, n)[0]
    poses = np.zeros((n, 4, 4))
    poses[:, :3, :3] = rot
    poses[:, :3, 3] = points @ placement.workpiece_in_base[:3, :3].T
    poses[:, :3, 3] += placement.workpiece_in_base[:3, 3]
    poses[:, 3, 3] = 1.0
    return poses


def flange_poses(placement: Placement, tcp: FloatArray) -> FloatArray:
    """Flange poses (n, 4, 4) holding the TCP at ``tcp`` (n, 4, 4): ``tcp @ flange_in_tool``."""
    if np.array_equal(placement.tool_in_flange, np.eye(4)):
        return tcp
    result: FloatArray = tcp @ placement.flange_in_tool
    return result


@dataclass(frozen=True, eq=False)
class TcpMotion:
    """The TCP pose along the path and its s-derivatives, in the base frame.

    Attributes
    ----------
    pose : ndarray, shape (n, 4, 4)
        TCP poses.
    position : list of 4 ndarray, each shape (n, 3)
        ``p, p', p'', p'''`` (m, m/m, 1/m, 1/m^2).
    omega : list of 3 ndarray, each shape (n, 3)
        Angular rate ``w`` with ``R' = [w]x R`` and its first two s-derivatives (rad/m, ...).
    """

    pose: FloatArray
    position: list[FloatArray]
    omega: list[FloatArray]


def tcp_motion(
    placement: Placement,
    position: ArrayLike,
    c_s: ArrayLike,
    c_ss: ArrayLike,
    c_sss: ArrayLike,
    c_ssss: ArrayLike | None = None,
) -> TcpMotion:
    """TCP pose and its s-derivatives from path points and their s-derivatives.

    Parameters
    ----------
    placement : Placement
    position, c_s, c_ss, c_sss : array_like, each shape (n, 3)
        The path point ``C(s)`` in the workpiece frame and its first three arc-length
        derivatives (``c_s`` is the unit tangent).
    c_ssss : array_like, shape (n, 3), optional
        Fourth derivative; needed in tangent mode (the tool's angular acceleration rate
        ``w''`` depends on it).

    Returns
    -------
    TcpMotion

    Notes
    -----
    The angular rate of an orthonormal frame with columns ``r_i`` is
    ``w = 1/2 sum_i r_i x r_i'``; differentiating, ``w' = 1/2 sum_i r_i x r_i''`` and
    ``w'' = 1/2 sum_i (r_i' x r_i'' + r_i x r_i''')``.
    """
    points = _points("position", position)
    n = len(points)
    derivs = [_points(name, value, n) for name, value in
              (("c_s", c_s), ("c_ss", c_ss), ("c_sss", c_sss))]  # fmt: skip
    rot_w = placement.workpiece_in_base[:3, :3]
    p = [points @ rot_w.T + placement.workpiece_in_base[:3, 3]] + [d @ rot_w.T for d in derivs]
    if placement.orientation == "tangent":
        if c_ssss is None:
            raise InvalidInputError(
                "c_ssss is missing; expected the path's fourth s-derivative in tangent mode"
            )
        tangent: Jet | None = derivs + [_points("c_ssss", c_ssss, n)]
    else:
        tangent = None
    if tangent is None:
        rot = np.broadcast_to(placement.tool_rotation_in_base, (n, 3, 3))
        omega = [np.zeros((n, 3)) for _ in range(3)]
    else:
        frames = _orientation(placement, tangent, n)
        rot = frames[0]
        omega = frame_rates(frames)
    pose = np.zeros((n, 4, 4))
    pose[:, :3, :3] = rot
    pose[:, :3, 3] = p[0]
    pose[:, 3, 3] = 1.0
    return TcpMotion(pose=pose, position=p, omega=omega)


def rolled_motion(placement: Placement, motion: TcpMotion, s: ArrayLike) -> TcpMotion:
    """``motion`` (the base orientation of :func:`tcp_motion`) with the placement's roll at arc
    lengths ``s`` (n,) applied (module docstring); unchanged without a roll."""
    if placement.roll is None:
        return motion
    rot, omega = rolled(motion.pose[:, :3, :3], motion.omega, placement.roll.jet(s))
    pose = motion.pose.copy()
    pose[:, :3, :3] = rot
    return TcpMotion(pose=pose, position=motion.position, omega=omega)


def tilted_motion(placement: Placement, motion: TcpMotion, tangent: list[ArrayLike | None],
                  s: ArrayLike, u: ArrayLike | None = None) -> TcpMotion:
    """``motion`` (the constant orientation of :func:`tcp_motion`) swung onto the placement's
    tool axis (:func:`nurbsplan.robot.tilt.swing`); unchanged without one.

    Parameters
    ----------
    placement : Placement
    motion : TcpMotion
    tangent : list of 4 array_like, each shape (n, 3)
        ``C'`` to ``C''''`` (s-derivatives) in the workpiece frame; lead/tilt needs all four.
    s : array_like, shape (n,)
        Arc lengths (m).
    u : array_like, shape (n,), optional
        The samples' curve parameters: an axis curve is taken there (else at ``u(s)``);
        axis points need only ``s``.
    """
    law = placement.tool_axis
    if law is None:
        return motion
    rot_w = placement.workpiece_in_base[:3, :3]
    if isinstance(law, LeadTilt):
        given = [t for t in tangent if t is not None]
        if len(given) < 4:
            raise InvalidInputError(
                "c_ssss is missing; expected the path's fourth s-derivative with lead/tilt angles"
            )
        in_base = [np.asarray(t, dtype=float) @ rot_w.T for t in given]
        axis = lead_tilt_axis(in_base, rot_w[:, 2], *law.jet(s))
    else:
        axis = [d @ rot_w.T for d in law.direction(s, u)]
    rot, omega = swing(placement.tool_rotation_in_base, [-a for a in axis])
    pose = motion.pose.copy()
    pose[:, :3, :3] = rot
    return TcpMotion(pose=pose, position=motion.position, omega=omega)
