"""The closed-form inverse-kinematics kernel of [B14] Sec. 3 (used by :mod:`.opw`).

M. Brandstötter, A. Angerer and M. Hofbaur, "An Analytical Solution of the Inverse Kinematics
Problem of Industrial Serial Manipulators with an Ortho-parallel Basis and a Spherical Wrist",
Austrian Robotics Workshop 2014. Conventions and slot order: :mod:`nurbsplan.robot.opw`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from nurbsplan.robot.opw import OpwParameters

FloatArray = NDArray[np.float64]

#: An ``acos`` argument up to this far outside [-1, 1] is taken as the boundary value (a pose
#: exactly on the workspace boundary, up to round-off); beyond it the branch does not exist.
ACOS_SLACK = 1e-12


def _clip_cosine(x: FloatArray) -> FloatArray:
    """``x`` clipped to [-1, 1] within ACOS_SLACK, NaN beyond (no such angle)."""
    clipped: FloatArray = np.where(np.abs(x) <= 1.0 + ACOS_SLACK, np.clip(x, -1.0, 1.0), np.nan)
    return clipped


def theta_solutions(
    params: OpwParameters,
    poses: FloatArray,
    arms: tuple[tuple[int, int], ...],
    flips: tuple[int, ...],
) -> FloatArray:
    """[B14] Sec. 3 for the arm choices ``arms`` = ((shoulder, elbow), ...) and wrist ``flips``.

    Returns theta of shape (6, len(flips), len(arms), n), joint-major and sample-last so that
    every operation below runs over contiguous rows; NaN where a branch does not exist. Angles
    are not wrapped. Transcendental functions are the cost here, so each is evaluated once per
    distinct value: theta1's cosine and sine come from the wrist centre's coordinates, and the
    flipped wrist is the unflipped one turned by pi ([B14] Eq. 11).
    """
    r = [[np.ascontiguousarray(poses[:, i, j]) for j in range(3)] for i in range(3)]
    cx = poses[:, 0, 3] - params.c4 * r[0][2]
    cy = poses[:, 1, 3] - params.c4 * r[1][2]
    cz = poses[:, 2, 3] - params.c4 * r[2][2]
    shoulders = sorted({h for h, _ in arms})
    back = np.array(shoulders)[:, None] == 1
    b = params.b
    with np.errstate(invalid="ignore", divide="ignore"):
        r_sq = cx * cx + cy * cy
        rho = np.sqrt(r_sq - b * b)  # NaN: wrist centre inside the cylinder of radius |b|
        phi = np.arctan2(cy, cx)
        beta = np.arctan2(b, rho) if b != 0.0 else 0.0
        theta1 = np.where(back, phi + beta - np.pi, phi - beta)  # (ms, n)
        # cos/sin of phi -+ beta from cos(phi) = cx/r, sin(phi) = cy/r, cos(beta) = rho/r,
        # sin(beta) = b/r; on the joint-1 axis (r = 0) atan2 gives phi = 0.
        on_axis = r_sq == 0.0
        inv = np.where(on_axis, 0.0, 1.0 / r_sq)
        c_front = np.where(on_axis, np.cos(beta), (cx * rho + cy * b) * inv)
        s_front = np.where(on_axis, -np.sin(beta), (cy * rho - cx * b) * inv)
        c_back = np.where(on_axis, -np.cos(beta), -(cx * rho - cy * b) * inv)
        s_back = np.where(on_axis, -np.sin(beta), -(cy * rho + cx * b) * inv)
        c1_sh = np.where(back, c_back, c_front)
        s1_sh = np.where(back, s_back, s_front)
        # Horizontal distance from the shoulder (joint-2 axis) to the wrist centre, in the
        # direction the arm faces: nx1 in front, -(nx1 + 2 a1) at the back ([B14] Eq. 6).
        reach = np.where(back, -(rho + params.a1), rho - params.a1)
        dz = cz - params.c1
        s_sq = reach * reach + dz * dz
        k = params.forearm
        dist = np.sqrt(s_sq)
        alpha = np.arctan2(reach, dz)
        cos_g = _clip_cosine((s_sq + params.c2**2 - k * k) / (2.0 * dist * params.c2))
        cos_d = _clip_cosine((s_sq - params.c2**2 - k * k) / (2.0 * params.c2 * k))
        gamma, delta = np.arccos(cos_g), np.arccos(cos_d)
        sin_g, sin_d = np.sqrt(1.0 - cos_g * cos_g), np.sqrt(1.0 - cos_d * cos_d)
        # theta23 = alpha + root (delta - gamma) - psi3: its cosine and sine by angle sums,
        # from cos/sin of alpha (dz/dist, reach/dist), gamma, delta and psi3 = atan2(a2, c3).
        cos_a, sin_a = dz / dist, reach / dist
        cos_dg = cos_d * cos_g + sin_d * sin_g
        sin_dg = sin_d * cos_g - cos_d * sin_g
    row = np.array([shoulders.index(h) for h, _ in arms])
    root = np.array([1.0 if e == 0 else -1.0 for _, e in arms])[:, None]
    psi3 = np.arctan2(params.a2, params.c3)
    theta1 = np.where(np.isnan(gamma + delta), np.nan, theta1)[row]  # (ma, n)
    theta2 = alpha[row] - root * gamma[row]
    theta3 = root * delta[row] - psi3
    c1, s1 = c1_sh[row], s1_sh[row]
    c_x, s_x = cos_dg[row], root * sin_dg[row]
    c_u = cos_a[row] * c_x - sin_a[row] * s_x
    s_u = sin_a[row] * c_x + cos_a[row] * s_x
    c23 = c_u * np.cos(psi3) + s_u * np.sin(psi3)
    s23 = s_u * np.cos(psi3) - c_u * np.sin(psi3)
    # Rce = Ry(-theta23) Rz(-theta1) R = Rz(theta4) Ry(theta5) Rz(theta6) (ZYZ angles).
    # m0j = row 0 of Rz(-theta1) R; eij = entries of Rce.
    m00 = c1 * r[0][0] + s1 * r[1][0]
    m01 = c1 * r[0][1] + s1 * r[1][1]
    m02 = c1 * r[0][2] + s1 * r[1][2]
    e00 = c23 * m00 - s23 * r[2][0]
    e01 = c23 * m01 - s23 * r[2][1]
    e02 = c23 * m02 - s23 * r[2][2]
    e10 = c1 * r[1][0] - s1 * r[0][0]
    e11 = c1 * r[1][1] - s1 * r[0][1]
    e12 = c1 * r[1][2] - s1 * r[0][2]
    e22 = s23 * m02 + c23 * r[2][2]
    sin5 = np.sqrt(e02 * e02 + e12 * e12)
    theta4 = np.arctan2(e12, e02)
    theta5 = np.arctan2(sin5, e22)
    with np.errstate(invalid="ignore", divide="ignore"):
        inv5 = 1.0 / sin5
        c4 = e02 * inv5
        s4 = e12 * inv5
    singular = sin5 == 0.0
    if singular.any():  # exactly on the wrist singularity: take theta4 = 0
        theta4[singular], c4[singular], s4[singular] = 0.0, 1.0, 0.0
    # theta6 from row 1 of Rz(-theta4) Rce = Ry(theta5) Rz(theta6) = (sin6, cos6, 0): unlike
    # the last row of Rce, this stays consistent with theta4 at and near theta5 = 0, so the
    # pose is reproduced to round-off even at the wrist singularity.
    theta6 = np.arctan2(c4 * e10 - s4 * e00, c4 * e11 - s4 * e01)
    out = np.empty((6, len(flips), len(arms), len(cx)))
    for w, flip in enumerate(flips):
        out[0, w] = theta1
        out[1, w] = theta2
        out[2, w] = theta3
        if flip:
            out[3, w] = theta4 + np.pi
            out[4, w] = -theta5
            out[5, w] = theta6 + np.pi
        else:
            out[3, w] = theta4
            out[4, w] = theta5
            out[5, w] = theta6
    return out
