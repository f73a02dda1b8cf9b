"""Jacobian of an OPW arm and its first two derivatives along a motion, vectorised over samples.

Twists are *spatial*, expressed in the base frame and ordered ``[v; w]`` as Pinocchio's
``WORLD`` Jacobians: ``w`` is the angular velocity and ``v`` the velocity of the body point
that coincides with the base origin (the TCP moves at ``v + w x p``). Joint ``i`` turns about
the unit axis ``z_i`` (the direction ``+q_i`` turns, sign corrections included) through the
point ``p_i``; its screw is ``S_i = [p_i x z_i; z_i]`` and the Jacobian is ``J = [S_1 .. S_6]``.

Derivatives (Featherstone, *Rigid Body Dynamics Algorithms*, Sec. 2.9 and 3.4 for the first
order; the second order by differentiating once more). Axis ``i`` is fixed in link ``i - 1``,
whose spatial twist is ``V_i = sum_{j<i} S_j qd_j``; a screw carried by a body of twist ``V``
changes as ``dS/dt = ad(V) S`` with ``ad([v; w]) [u; z] = [w x u + v x z; w x z]``. So

    V     = J qd,
    dV/dt = J qdd  + sum_i Sd_i qd_i,                          Sd_i  = ad(V_i) S_i,
    d2V/dt2 = J qddd + sum_i (2 Sd_i qdd_i + Sdd_i qd_i),      Sdd_i = ad(A_i) S_i + ad(V_i) Sd_i,

with ``A_i = dV_i/dt = sum_{j<i} (S_j qdd_j + Sd_j qd_j)``. Everything holds with any scalar
(here the arc length s) in place of t. See docs/robot-model.md for the derivation.

Solving ``J x = r``: moving the reference point to the wrist centre ``c`` (``v -> v + w x c``)
makes the wrist screws' linear parts vanish, so ``J`` becomes block lower-triangular with two
3x3 blocks, solved in closed form (Cramer's rule via cross products) for all samples at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from nurbsplan.robot.opw import OpwParameters, opw_theta

FloatArray = NDArray[np.float64]


def cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """Cross product over the *first* axis (length 3): vectors are stored component-major,
    shape (3, n), so that every line below is one contiguous vector operation."""
    out = np.empty(a.shape if a.shape == b.shape else np.broadcast_shapes(a.shape, b.shape))
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


def _dot(a: FloatArray, b: FloatArray) -> FloatArray:
    result: FloatArray = a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    return result


@dataclass(frozen=True, eq=False)
class JointScrews:
    """Joint axes of a batch of n configurations, in the base frame, component-major.

    Attributes
    ----------
    axis : ndarray, shape (6, 3, n)
        Unit axis ``z_i`` of each joint, oriented so that ``+q_i`` turns positively about it.
    point : ndarray, shape (6, 3, n)
        A point ``p_i`` on each axis (m).
    centre : ndarray, shape (3, n)
        The wrist centre (m), on axes 4, 5, 6.
    flange : ndarray, shape (n, 4, 4)
        Flange poses.
    linear : ndarray, shape (6, 3, n)
        Linear parts ``p_i x z_i`` of the screws.
    """

    axis: FloatArray
    point: FloatArray
    centre: FloatArray
    flange: FloatArray
    linear: FloatArray


def joint_screws(params: OpwParameters, q: FloatArray) -> JointScrews:
    """Axes, axis points, wrist centre and flange pose for joint vectors ``q`` (n, 6), rad.

    The geometry is that of :func:`~nurbsplan.robot.opw.opw_forward` (module docstring there).
    """
    th = np.ascontiguousarray(opw_theta(params, np.asarray(q, dtype=float)).T)  # (6, n)
    n = th.shape[1]
    c, s = np.cos(th), np.sin(th)
    c1, s1, c2, s2 = c[0], s[0], c[1], s[1]
    th23 = th[1] + th[2]
    c23, s23 = np.cos(th23), np.sin(th23)
    c4, s4, c5, s5, c6, s6 = c[3], s[3], c[4], s[4], c[5], s[5]
    ex = np.array([c1 * c23, s1 * c23, -s23])  # R0c e_x
    ey = np.array([-s1, c1, np.zeros(n)])  # R0c e_y = Rz(theta1) e_y
    ez = np.array([c1 * s23, s1 * s23, c23])  # R0c e_z
    axis = np.empty((6, 3, n))
    axis[0] = np.array([0.0, 0.0, 1.0])[:, None]
    axis[1] = ey
    axis[2] = ey
    axis[3] = ez
    axis[4] = c4 * ey - s4 * ex
    axis[5] = (c4 * s5) * ex + (s4 * s5) * ey + c5 * ez
    point = np.empty((6, 3, n))
    point[0] = 0.0
    point[1, 0] = c1 * params.a1 - s1 * params.b
    point[1, 1] = s1 * params.a1 + c1 * params.b
    point[1, 2] = params.c1
    point[2] = point[1] + params.c2 * np.array([c1 * s2, s1 * s2, c2])
    centre = point[2] + params.a2 * ex + params.c3 * ez
    point[3:] = centre
    # Flange rotation R0c Rz(theta4) Ry(theta5) Rz(theta6): x column, and z = axis 6.
    x_col = (c4 * c5 * c6 - s4 * s6) * ex + (s4 * c5 * c6 + c4 * s6) * ey - (s5 * c6) * ez
    z_col = axis[5].copy()
    axis *= params.sign_corrections[:, None, None]
    flange = np.zeros((n, 4, 4))
    flange[:, :3, 0] = x_col.T
    flange[:, :3, 1] = cross(z_col, x_col).T
    flange[:, :3, 2] = z_col.T
    flange[:, :3, 3] = (centre + params.c4 * z_col).T
    flange[:, 3, 3] = 1.0
    linear = np.empty((6, 3, n))
    linear[0] = 0.0  # axis 1 passes through the base origin
    for i in range(1, 6):
        linear[i] = cross(point[i], axis[i])
    return JointScrews(axis=axis, point=point, centre=centre, flange=flange, linear=linear)


def spatial_jacobian(screws: JointScrews) -> FloatArray:
    """The 6x6 spatial Jacobian ``[v; w]`` per unit joint rate (Pinocchio ``WORLD``), (n, 6, 6)."""
    n = screws.axis.shape[2]
    jac = np.empty((n, 6, 6))
    jac[:, :3, :] = screws.linear.transpose(2, 1, 0)
    jac[:, 3:, :] = screws.axis.transpose(2, 1, 0)
    return jac


Twist = tuple[FloatArray, FloatArray]
"""A twist (or screw) as its linear and angular parts, each shape (3, n)."""


def _ad(vw: Twist, uz: Twist) -> Twist:
    v, w = vw
    u, z = uz
    return cross(w, u) + cross(v, z), cross(w, z)


@dataclass
class _DriftState:
    """Scratch of the first pass, reused by the second: ``V_i`` and ``Sd_i`` per joint."""

    rates: FloatArray
    twists: list[Twist]
    screw_rates: list[Twist]


def _first_pass(screws: JointScrews, qd: FloatArray) -> tuple[FloatArray, _DriftState]:
    rates = np.ascontiguousarray(np.asarray(qd, dtype=float).T)  # (6, n)
    n = rates.shape[1]
    zero = np.zeros((3, n))
    twist: Twist = (zero, zero)
    first = np.zeros((2, 3, n))
    twists: list[Twist] = []
    screw_rates: list[Twist] = []
    for i in range(6):
        s_i = (screws.linear[i], screws.axis[i])
        sd = _ad(twist, s_i) if i else (zero, zero)
        first[0] += sd[0] * rates[i]
        first[1] += sd[1] * rates[i]
        twists.append(twist)
        screw_rates.append(sd)
        twist = (twist[0] + s_i[0] * rates[i], twist[1] + s_i[1] * rates[i])
    return first.reshape(6, n).T, _DriftState(rates, twists, screw_rates)


def _second_pass(screws: JointScrews, state: _DriftState, qdd: FloatArray) -> FloatArray:
    accs = np.ascontiguousarray(np.asarray(qdd, dtype=float).T)
    rates = state.rates
    n = rates.shape[1]
    second = np.zeros((2, 3, n))
    accel: Twist = (np.zeros((3, n)), np.zeros((3, n)))  # A_i = dV_i/dt
    for i in range(6):
        s_i = (screws.linear[i], screws.axis[i])
        sd = state.screw_rates[i]
        if i:
            a_s = _ad(accel, s_i)
            v_sd = _ad(state.twists[i], sd)
            for k in range(2):
                second[k] += 2.0 * accs[i] * sd[k] + rates[i] * (a_s[k] + v_sd[k])
        accel = (accel[0] + s_i[0] * accs[i] + sd[0] * rates[i],
                 accel[1] + s_i[1] * accs[i] + sd[1] * rates[i])  # fmt: skip
    return second.reshape(6, n).T


def drift_terms(
    screws: JointScrews, qd: FloatArray, qdd: FloatArray | None = None
) -> tuple[FloatArray, FloatArray]:
    """The velocity-product terms of the twist's first and second derivative.

    Parameters
    ----------
    screws : JointScrews
    qd : ndarray, shape (n, 6)
        First derivative of q (rad per unit of the scalar).
    qdd : ndarray, shape (n, 6), optional
        Second derivative of q.

    Returns
    -------
    first : ndarray, shape (n, 6)
        ``sum_i Sd_i qd_i`` (= ``dJ/dt qd``; Pinocchio's ``WORLD`` Jacobian time variation
        times ``qd``), ordered ``[v; w]``.
    second : ndarray, shape (n, 6)
        ``sum_i (2 Sd_i qdd_i + Sdd_i qd_i)`` when ``qdd`` is given, else zeros.
    """
    first, state = _first_pass(screws, qd)
    if qdd is None:
        return first, np.zeros_like(first)
    return first, _second_pass(screws, state, qdd)


def rates_along(
    screws: JointScrews, twist: FloatArray, twist_1: FloatArray, twist_2: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``x, x', x''`` with ``J x = V``, differentiated: the module docstring's equations.

    Parameters
    ----------
    screws : JointScrews
    twist, twist_1, twist_2 : ndarray, shape (n, 6)
        ``V, V', V''`` (spatial, ``[v; w]``) per unit of the scalar (s or t).

    Returns
    -------
    tuple of 3 ndarray, shape (n, 6)
        ``q', q'', q'''``.
    """
    inverse = _block_inverse(screws)
    q1 = solve_twist(screws, twist, inverse)
    first, state = _first_pass(screws, q1)
    q2 = solve_twist(screws, twist_1 - first, inverse)
    q3 = solve_twist(screws, twist_2 - _second_pass(screws, state, q2), inverse)
    return q1, q2, q3


@dataclass(frozen=True, eq=False)
class _BlockInverse:
    """The rows of the two 3x3 block inverses (Cramer: row i = (c_j x c_k) / det)."""

    arm: tuple[FloatArray, FloatArray, FloatArray]
    wrist: tuple[FloatArray, FloatArray, FloatArray]


def _cramer_rows(cols: list[FloatArray]) -> tuple[FloatArray, FloatArray, FloatArray]:
    c12 = cross(cols[1], cols[2])
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / _dot(cols[0], c12)
    return c12 * inv, cross(cols[2], cols[0]) * inv, cross(cols[0], cols[1]) * inv


def _block_inverse(screws: JointScrews) -> _BlockInverse:
    c = screws.centre
    ang = screws.axis
    # Linear columns of the arm joints about the wrist centre: z_i x (c - p_i).
    arm = [cross(ang[i], c - screws.point[i]) for i in range(3)]
    return _BlockInverse(_cramer_rows(arm), _cramer_rows([ang[3], ang[4], ang[5]]))


def solve_twist(
    screws: JointScrews, rhs: FloatArray, inverse: _BlockInverse | None = None
) -> FloatArray:
    """Solve ``J x = rhs`` for every sample (block-triangular closed form, module docstring).

    Parameters
    ----------
    screws : JointScrews
    rhs : ndarray, shape (n, 6)
        Spatial twists ``[v; w]``.
    inverse : optional
        The block inverse of these screws, when solving several right-hand sides.

    Returns
    -------
    ndarray, shape (n, 6)
        Joint rates; inf/NaN where J is singular (callers check singularities first).
    """
    inv = inverse if inverse is not None else _block_inverse(screws)
    ang = screws.axis
    r = np.ascontiguousarray(np.asarray(rhs, dtype=float).T)  # (6, n)
    x = np.empty((6, r.shape[1]))
    target = r[:3] + cross(r[3:], screws.centre)
    for i in range(3):
        x[i] = _dot(inv.arm[i], target)
    rest = r[3:] - ang[0] * x[0] - ang[1] * x[1] - ang[2] * x[2]
    for i in range(3):
        x[3 + i] = _dot(inv.wrist[i], rest)
    return x.T
