"""The closed-form inverse-kinematics kernel of [B14] Sec. 3 (used by :mod:`.opw`).

M. Brandstötter, A. Angerer and M. Hofbaur, "An Analytical Solution of the Inverse Kinematics
Problem of Industrial Serial Manipulators with an Ortho-parallel Basis and a Spherical Wrist",
Austrian Robotics Workshop 2014. Conventions and slot order: :mod:`nurbsplan.robot.opw`.

Cost model, measured on this project's machines (docs/robot-model.md, section 8): numpy's
``arctan2`` and ``arccos`` are scalar libm calls (22-55 ns per element), ``arctan`` is 10-15 ns,
arithmetic 0.3 ns per element on contiguous operands (0.5-0.8 with broadcasting or strides),
and every ufunc call or view costs 0.3-1 us of Python-side overhead. Hence:

- every angle is an ``atan2`` computed as ``atan(y / x) + copysign(pi/2, x)``
  (:func:`half_turn_angle`, the angle plus pi/2 modulo 2 pi), every ``acos`` the ``atan2`` of
  the cosine and its sine, which the angle sums need anyway;
- each distinct value is computed once: the 8 solutions share 2 values of theta1 (one
  ``arctan`` when ``b = 0``), 2 of (alpha, gamma, delta) (one per shoulder) and 4 wrists (one
  per arm); the flipped wrist ([B14] Eq. 11) is derived from the unflipped one's joint angles
  (q4 + pi, -q5, q6 + pi up to offsets). Per pose: 19 ``arctan`` (20 with ``b != 0``) for all
  8 solutions, 6 (7) for one;
- quantities computed alike are stacked on a leading axis (one ufunc call does the work of up
  to 6), and all arithmetic is in place in the buffers of an :class:`OpwKernel`, whose views
  are built once per block width, so that a block costs about 110 ufunc calls and nothing else.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from nurbsplan.errors import InvalidInputError

if TYPE_CHECKING:
    from nurbsplan.robot.opw import OpwParameters

FloatArray = NDArray[np.float64]

#: An ``acos`` argument up to this far outside [-1, 1] is taken as the boundary value (a pose
#: exactly on the workspace boundary, up to round-off); beyond it the branch does not exist.
ACOS_SLACK = 1e-12
#: Largest accepted deviation of a pose's rotation block from orthonormality (max |R^T R - I|).
ORTHONORMAL_ATOL = 1e-6

_TWO_PI = 2.0 * np.pi
_HALF_PI = 0.5 * np.pi


def _turns_bias(shift: float) -> float:
    """``shift / 2 pi + 1/2`` plus the whole number of turns that puts it in [2, 3)."""
    bias = shift / _TWO_PI + 0.5
    return float(bias + 2.0 - math.floor(bias))


def _column(values: list[float], ndim: int) -> FloatArray:
    """``values`` as an array of shape ``(len(values),) + (1,) * ndim``."""
    return np.array(values, dtype=float).reshape((len(values),) + (1,) * ndim)


def half_turn_angle(out: FloatArray, y: FloatArray, x: FloatArray) -> None:
    """``out = atan2(y, x) + pi/2`` modulo 2 pi, as ``atan(y / x) + copysign(pi/2, x)``;
    overwrites ``x`` (with ``copysign(pi/2, x)``).

    For ``x > 0`` this is ``atan2 + pi/2``; for ``x < 0`` (also ``x = -0``) ``atan2 + pi/2``
    or that minus 2 pi; ``x = +-0`` with ``y != 0`` gives ``atan(+-inf) = +-pi/2``, right in
    every sign combination. Only ``x = y = 0`` (NaN) needs the callers' care. The result lies
    in [-pi, pi] with an error of a few ulps of pi, like ``arctan2``'s. ``y`` broadcasts to
    ``out``; ``x`` has its shape.
    """
    np.divide(y, x, out=out)
    np.arctan(out, out=out)
    np.copysign(_HALF_PI, x, out=x)
    out += x


class _Buffers:
    """Contiguous work arrays carved from one allocation, each of shape ``shape + (m,)``."""

    def __init__(self, width: int, shapes: dict[str, tuple[int, ...]]) -> None:
        sizes = {name: math.prod(shape) * width for name, shape in shapes.items()}
        memory = np.empty(sum(sizes.values()))
        offset = 0
        self.arrays: dict[str, FloatArray] = {}
        for name, shape in shapes.items():
            self.arrays[name] = memory[offset : offset + sizes[name]].reshape(*shape, width)
            offset += sizes[name]


class OpwKernel:
    """[B14] Sec. 3 for blocks of ``width`` poses and a choice of slots, with its work arrays.

    A workspace (mutable; one per thread, see :func:`nurbsplan.robot.opw.opw_inverse`): the
    buffers and every view the solve needs are made here, once. :meth:`load` copies a block of
    poses in (checking their rotations); :meth:`solve` writes their joint angles.

    Parameters
    ----------
    params : OpwParameters
    shoulders, elbows, flips : tuple of int
        ``h``, ``e``, ``w`` of the slots ``4 w + 2 h + e`` wanted (module :mod:`.opw`).
    width : int
        Poses per block (m).
    """

    def __init__(
        self,
        params: OpwParameters,
        shoulders: tuple[int, ...],
        elbows: tuple[int, ...],
        flips: tuple[int, ...],
        width: int,
    ) -> None:
        n_h, n_e = len(shoulders), len(elbows)
        self.width, self.flips = width, flips
        self.b_is_zero = params.b == 0.0
        arm3 = (3, n_h, n_e)
        self._buffers = _Buffers(width, {
            "rows": (12,), "t3": (3,), "r_sq": (), "rho": (), "gram": (6,), "gram_t": (6,),
            "xy": (2, 3, n_h), "cs1": (2, n_h), "theta1": (n_h,), "s_sq": (n_h,),
            "inv_dist": (n_h,), "work": (2, n_h), "ap": (2, n_h), "dg": (2, n_h),
            "sums": (2, n_h), "angles": (3, n_h), "m0": (3, n_h), "e1": (3, n_h),
            "cs23": (2, n_h, n_e), "e": (5, n_h, n_e), "wy": arm3, "wrist": arm3,
            "arm": arm3, "frac": arm3, "spare": arm3,
        })  # fmt: skip
        b = self._buffers.arrays
        self.rows = b["rows"]
        self._views(b, n_h, n_e)
        self._constants(params, shoulders, elbows, flips)

    def _views(self, b: dict[str, FloatArray], n_h: int, n_e: int) -> None:
        rows = b["rows"]
        self.r = [rows[4 * i : 4 * i + 3] for i in range(3)]  # matrix rows i, (3, m)
        self.centre, self.zcol = rows[3::4], rows[2::4]
        self.t3, self.r_sq, self.rho = b["t3"], b["r_sq"], b["rho"]
        self.gram, self.gram_t = b["gram"], b["gram_t"]
        xy = self.xy = b["xy"]
        self.x, self.y = xy[0], xy[1]
        self.reach, self.dz_rows, self.dz = xy[1, 0], xy[0, 0], xy[0, 0, 0]
        self.cos, self.sin = xy[0, 1:], xy[1, 1:]
        self.cos_d_sin_d, self.sin_d_cos_d = xy[:, 2], xy[::-1, 2]
        self.cs1, self.theta1 = b["cs1"], b["theta1"]
        self.x1_row0, self.y1_row0 = self.cs1[0, 0], self.cs1[1, 0]
        self.s_sq, self.inv_dist, self.work = b["s_sq"], b["inv_dist"], b["work"]
        self.ap, self.dg, self.sums, self.angles = b["ap"], b["dg"], b["sums"], b["angles"]
        self.ap_rev = self.ap[::-1]
        self.m0, self.e1 = b["m0"], b["e1"]
        self.r0b, self.r1b = self.r[0][:, None, :], self.r[1][:, None, :]
        self.r2b, self.r22 = self.r[2][:, None, None, :], self.r[2][2]
        self.cs23 = b["cs23"]
        self.e, self.wy, self.wrist = b["e"], b["wy"], b["wrist"]
        self.m0b, self.m02b = self.m0[:, :, None, :], self.m0[2][:, None, :]
        self.e10b, self.e11b = self.e1[0][:, None, :], self.e1[1][:, None, :]
        self.e12b = self.e1[2][:, None, :]
        self.arm, self.frac, self.spare = b["arm"], b["frac"], b["spare"]
        self.theta1b = self.theta1[:, None, :]

    def _constants(
        self, params: OpwParameters, shoulders: tuple[int, ...], elbows: tuple[int, ...],
        flips: tuple[int, ...],
    ) -> None:
        k, c2 = params.forearm, params.c2
        sign, offset = params.sign_corrections, params.offsets
        self.roots = [1.0 if e == 0 else -1.0 for e in elbows]
        self.shoulder_sign = _column([1.0 if h == 0 else -1.0 for h in shoulders], 1)
        psi3 = math.atan2(params.a2, params.c3)
        cos_psi, sin_psi = params.c3 / k, params.a2 / k
        scalars = {
            "c4": params.c4, "a1": params.a1, "c1": params.c1, "b_sq": params.b**2,
            "one": 1.0, "minus_one": -1.0, "zero": 0.0, "half": 0.5, "half_pi": _HALF_PI,
            "pi": np.pi, "two_pi": _TWO_PI, "acos_bound": 1.0 + ACOS_SLACK,
        }  # fmt: skip
        self.c = {name: np.array(value) for name, value in scalars.items()}  # 0-d: fast
        self.b_pair = _column([params.b, -params.b], 1)
        self.cos_shift = _column([c2 * c2 - k * k, -(c2 * c2 + k * k)], 2)
        self.cos_scale = _column([0.5 / c2, 0.5 / (c2 * k)], 2)
        self.psi_reach = _column([sin_psi, cos_psi], 2)
        self.psi_dz = _column([cos_psi, -sin_psi], 1)
        self.plus_minus = _column([1.0, -1.0], 2)
        self.minus_plus = _column([-1.0, 1.0], 2)
        # q_i = sign_i (theta_i + offset_i), wrapped by _wrap; every kernel angle carries
        # + pi/2: theta1 = t1 - pi/2, theta2 = (alpha - root gamma) - pi/2 + root pi/2,
        # theta3 = root delta - root pi/2 - psi3, theta4..6 = t - pi/2.
        self.arm_gain = _column(list(sign[:3] / _TWO_PI), 3)
        self.arm_bias = np.array([
            [_turns_bias(sign[0] * (offset[0] - _HALF_PI)) for r in self.roots],
            [_turns_bias(sign[1] * (offset[1] - _HALF_PI + r * _HALF_PI)) for r in self.roots],
            [_turns_bias(sign[2] * (offset[2] - r * _HALF_PI - psi3)) for r in self.roots],
        ]).reshape(3, 1, len(elbows), 1)  # fmt: skip
        # The wrist stack is ordered (theta4, theta6, theta5).
        order = [3, 5, 4]
        self.wrist_gain = _column([sign[j] / _TWO_PI for j in order], 3)
        self.wrist_bias = _column([_turns_bias(sign[j] * (offset[j] - _HALF_PI)) for j in order], 3)
        # Flipped q5 = wrap(2 sign5 offset5 - q5): fraction frac(c - frac5), c in [3/2, 5/2).
        self.c["flip5"] = np.array(_turns_bias(2.0 * sign[4] * offset[4]) - 0.5)

    def load(self, poses: FloatArray, start: int) -> None:
        """Copy ``poses`` (shape (m, 4, 4)) into the rows; raise unless every rotation block is
        orthonormal within :data:`ORTHONORMAL_ATOL` (naming the pose as ``start + k``)."""
        self.rows.reshape(3, 4, -1)[...] = poses[:, :3, :].transpose(1, 2, 0)
        # The six distinct entries of R^T R - I, (d00, d11, d22, d01, d12, d02): column dot
        # products summed over the matrix rows r_i.
        gram, term = self.gram, self.gram_t
        for i, (target, r) in enumerate(((gram, self.r[0]), (term, self.r[1]), (term, self.r[2]))):
            np.multiply(r, r, out=target[0:3])
            np.multiply(r[0:2], r[1:3], out=target[3:5])
            np.multiply(r[0], r[2], out=target[5])
            if i:
                gram += term
        gram[0:3] -= self.c["one"]
        np.abs(gram, out=gram)
        error = np.max(gram, axis=0)
        bad = np.flatnonzero(~(error <= ORTHONORMAL_ATOL))
        if bad.size:
            k = int(bad[0])
            raise InvalidInputError(
                f"poses[{start + k}] has a rotation block with max |R^T R - I| = "
                f"{error[k]:.3g}; expected an orthonormal rotation (within {ORTHONORMAL_ATOL})"
            )

    def solve(self, out: FloatArray) -> None:
        """Joint angles of the loaded poses into ``out``, shape (6, W, H, E, m): the robot's
        ``q`` (rad) wrapped to [-pi, pi), NaN (all six) where a branch does not exist."""
        with np.errstate(invalid="ignore", divide="ignore"):
            self._arm()
            self._wrist()
            self._wrap(out)

    def _arm(self) -> None:
        """theta1, (alpha, gamma, delta) and (cos, sin) of theta1 and theta23 ([B14] Eq. 4-9),
        all + pi/2 and NaN where the branch does not exist."""
        c, t3, x, y, cos, sin, work = self.c, self.t3, self.x, self.y, self.cos, self.sin, self.work
        cs1, theta1, reach, dz, r_sq = self.cs1, self.theta1, self.reach, self.dz, self.r_sq
        # Wrist centre c = p - c4 z, in place of p.
        np.multiply(self.zcol, c["c4"], out=t3)
        self.centre -= t3
        cx_cy = self.centre[:2]
        # theta1 = atan2(cy, cx) - atan2(b, rho) in front, + pi at the back; its cosine and
        # sine are (x1, y1) / r^2 with rho signed by the shoulder ([B14] Eq. 4-5).
        np.multiply(cx_cy, cx_cy, out=t3[:2])
        np.add(t3[0], t3[1], out=r_sq)
        np.subtract(r_sq, c["b_sq"], out=self.rho)
        np.sqrt(self.rho, out=self.rho)  # NaN: wrist centre inside the cylinder of radius |b|
        np.multiply(self.shoulder_sign, self.rho, out=reach)  # rho signed, for now
        np.multiply(cx_cy[:, None, :], reach, out=cs1)  # (x1, y1)
        if self.b_is_zero:
            on_axis = r_sq == 0.0
            if on_axis.any():  # wrist centre on the joint-1 axis: take phi = 0
                cs1[0][:, on_axis] = self.shoulder_sign
                cs1[1][:, on_axis] = 0.0
                r_sq[on_axis] = 1.0
            # y1 / x1 = cy / cx for both shoulders: one arctan.
            np.divide(self.y1_row0, self.x1_row0, out=t3[0])
            np.arctan(t3[0], out=t3[0])
            np.copysign(c["half_pi"], cs1[0], out=theta1)
            theta1 += t3[0]
        else:
            np.multiply(cx_cy[::-1], self.b_pair, out=t3[:2])
            cs1 += t3[:2, None, :]
            np.copyto(work[0], cs1[0])
            half_turn_angle(theta1, cs1[1], work[0])
        cs1 /= r_sq
        # The arm plane: shoulder-to-wrist-centre vector (reach, dz), length dist ([B14] Eq. 6).
        reach -= c["a1"]
        np.subtract(self.centre[2], c["c1"], out=self.dz_rows)
        s_sq, inv_dist = self.s_sq, self.inv_dist
        np.multiply(reach, reach, out=s_sq)
        np.multiply(dz, dz, out=t3[0])
        s_sq += t3[0]
        np.sqrt(s_sq, out=inv_dist)
        np.divide(c["one"], inv_dist, out=inv_dist)
        # Law of cosines: gamma at the shoulder, delta the bend at the elbow.
        np.add(s_sq, self.cos_shift, out=cos)
        cos[0] *= inv_dist
        cos *= self.cos_scale
        # missing = NaN where either cosine is beyond [-1, 1] by more than ACOS_SLACK (the
        # branch does not exist), else 0; it makes every angle of that branch NaN.
        np.abs(cos, out=work)
        missing = work[0]
        np.maximum(work[0], work[1], out=missing)
        np.subtract(c["acos_bound"], missing, out=missing)
        np.sqrt(missing, out=missing)
        missing *= c["zero"]
        np.clip(cos, c["minus_one"], c["one"], out=cos)
        cos += missing
        theta1 += missing
        np.subtract(c["one"], cos, out=sin)
        np.add(c["one"], cos, out=work)
        sin *= work
        np.sqrt(sin, out=sin)
        # theta23 = alpha + root (delta - gamma) - psi3 (theta2 = alpha - root gamma, theta3 =
        # root delta - psi3, psi3 = atan2(a2, c3)): cosine and sine by angle sums of
        # alpha - psi3 (from reach, dz) and delta - gamma.
        ap, dg, sums = self.ap, self.dg, self.sums
        np.multiply(reach, self.psi_reach, out=ap)
        np.multiply(dz, self.psi_dz, out=t3[:2])
        ap += t3[:2, None, :]
        ap *= inv_dist
        np.multiply(self.cos_d_sin_d, cos[0], out=dg)  # (cos d cos g, sin d cos g)
        np.multiply(self.sin_d_cos_d, sin[0], out=work)  # (sin d sin g, cos d sin g)
        work *= self.plus_minus
        dg += work
        np.multiply(ap, dg[0], out=sums)  # (cos ap cos dg, sin ap cos dg)
        np.multiply(self.ap_rev, dg[1], out=work)  # (sin ap sin dg, cos ap sin dg)
        work *= self.minus_plus
        for i, root in enumerate(self.roots):
            (np.add if root > 0 else np.subtract)(sums, work, out=self.cs23[:, :, i])
        half_turn_angle(self.angles, y, x)  # alpha, gamma, delta; x is overwritten

    def _wrist(self) -> None:
        """theta4, theta6, theta5 (each + pi/2) ([B14] Eq. 10-11): Rce = Ry(-theta23)
        Rz(-theta1) R = Rz(theta4) Ry(theta5) Rz(theta6) (ZYZ angles); m0j = row 0 of
        Rz(-theta1) R (per shoulder), whose row 1 is row 1 (e1j) of Rce."""
        m0, e1, e, wy, wrist = self.m0, self.e1, self.e, self.wy, self.wrist
        c1, s1 = self.cs1[0], self.cs1[1]
        c23, s23 = self.cs23[0], self.cs23[1]
        work = wy[:, :, 0]
        np.multiply(self.r0b, c1, out=m0)
        np.multiply(self.r1b, s1, out=work)
        m0 += work
        np.multiply(self.r1b, c1, out=e1)
        np.multiply(self.r0b, s1, out=work)
        e1 -= work
        # e = (e00, e01, e02, x6, e22); wy = (e12, y6, sin5): the wrist angles' (y, x) are
        # (wy, e[2:5]) in the order (theta4, theta6, theta5).
        e0, e02, e12 = e[0:3], e[2], self.e12b
        np.multiply(self.m0b, c23, out=e0)
        np.multiply(self.r2b, s23, out=wy)
        e0 -= wy
        np.multiply(self.m02b, s23, out=e[4])
        np.multiply(self.r22, c23, out=wrist[0])
        e[4] += wrist[0]
        np.copyto(wy[0], e12)
        sin5 = wy[2]
        np.multiply(e02, e02, out=sin5)
        np.multiply(e12, e12, out=wrist[0][:, :1])
        sin5 += wrist[0][:, :1]
        np.sqrt(sin5, out=sin5)
        # theta6 from row 1 of Rz(-theta4) Rce = Ry(theta5) Rz(theta6) = (sin6, cos6, 0), times
        # sin5 > 0 (cos4 = e02 / sin5, sin4 = e12 / sin5): unlike the last row of Rce, this
        # stays consistent with theta4 at and near theta5 = 0, so the pose is reproduced to
        # round-off even at the wrist singularity.
        np.multiply(e02, self.e10b, out=wy[1])
        np.multiply(e12, e[0], out=wrist[0])
        wy[1] -= wrist[0]
        np.multiply(e12, e[1], out=wrist[0])
        np.multiply(e02, self.e11b, out=e[3])
        e[3] -= wrist[0]
        half_turn_angle(wrist, wy, e[2:5])  # e[2:5] is overwritten
        singular = sin5 == 0.0
        if singular.any():  # exactly on the wrist singularity: take theta4 = 0
            shape = singular.shape
            e10 = np.broadcast_to(self.e10b, shape)[singular]
            e11 = np.broadcast_to(self.e11b, shape)[singular]
            wrist[0][singular] = _HALF_PI
            wrist[1][singular] = np.arctan2(e10, e11) + _HALF_PI

    def _fraction(self, theta: FloatArray, gain: FloatArray, bias: FloatArray) -> None:
        """``frac = frac(theta gain + bias) - 1/2`` for ``|theta| <= 2 pi`` and ``bias`` in
        [2, 3): the argument is >= 1, where ``u - floor(u)`` is exact and below 1 (a negative
        u within an ulp of 0 would round to 1), so ``2 pi frac`` lies in [-pi, pi)."""
        frac, spare = self.frac, self.spare
        np.multiply(theta, gain, out=frac)
        frac += bias
        np.floor(frac, out=spare)
        frac -= spare
        frac -= self.c["half"]

    def _wrap(self, out: FloatArray) -> None:
        """``q_i = sign_i (theta_i + offset_i)`` wrapped to [-pi, pi), written into ``out``."""
        c, arm, frac, spare = self.c, self.arm, self.frac, self.spare
        angles = self.angles
        # Joints 1-3, shared by both wrists: theta1, alpha - root gamma, root delta.
        np.copyto(arm[0], self.theta1b)
        for i, root in enumerate(self.roots):
            (np.subtract if root > 0 else np.add)(angles[0], angles[1], out=arm[1, :, i])
            (np.copyto(arm[2, :, i], angles[2]) if root > 0
             else np.negative(angles[2], out=arm[2, :, i]))  # fmt: skip
        self._fraction(arm, self.arm_gain, self.arm_bias)
        for w in range(len(self.flips)):
            np.multiply(frac, c["two_pi"], out=out[:3, w])
        # Joints 4-6 of the wrist w = 0 from the kernel's angles; the flipped wrist ([B14]
        # Eq. 11) has q4 + pi and q6 + pi (q - copysign(pi, q) stays in [-pi, pi): q = 2 pi
        # frac is never -0 and never within 1e-15 of 0 unless 0) and q5' = wrap(2 sign5
        # offset5 - q5), in turns frac(c - frac5).
        self._fraction(self.wrist, self.wrist_gain, self.wrist_bias)
        q46, frac5 = spare[0:2], frac[2]
        np.multiply(frac[0:2], c["two_pi"], out=q46)
        if 0 in self.flips:
            w0 = out[:, self.flips.index(0)]
            np.copyto(w0[3:6:2], q46)
            np.multiply(frac5, c["two_pi"], out=w0[4])
        if 1 in self.flips:
            w1 = out[:, self.flips.index(1)]
            np.copysign(c["pi"], q46, out=frac[0:2])
            np.subtract(q46, frac[0:2], out=w1[3:6:2])
            frac5 += c["half"]
            np.subtract(c["flip5"], frac5, out=frac5)
            np.floor(frac5, out=spare[2])
            frac5 -= spare[2]
            frac5 -= c["half"]
            np.multiply(frac5, c["two_pi"], out=w1[4])
