"""Derivative jumps of the joint path at its breaks, and what they cost at the sample rate.

At a knot of multiplicity ``k`` a degree-``p`` NURBS is only ``C^(p-k)`` in its parameter, and
so is the joint path ``q(s)`` in arc length (IK and the arc-length map are smooth): a cubic
with a simple knot is C2 (``q'''`` jumps), a degree-2 curve with a simple knot or a cubic with a
double knot is C1 (``q''`` jumps), a knot of multiplicity ``p`` is a C0 corner (``q'`` jumps).
The multiplicity is only a lower bound (control points may make the curve smoother), and the
planner sees paths, not curves, so it *measures* the jumps: one-sided values ``BREAK_OFFSET``
inside each side, corrected to first order (``q'(b+) = q'(b+d) - d q''(b+d) + O(d^2)``).

What a jump costs is set by the check (docs/architecture.md): the m-th backward difference of
the 1 kHz samples is the m-th derivative averaged with the uniform B-spline kernel of degree
``m - 1`` over the stencil, plus what the kernel makes of a jump. With ``theta = (t_k - t_b)/T``
(the sample's lag behind the break, in ``[0, 3]`` for the stencils that straddle it):

- ``q''`` jumps by ``D`` (``q'`` continuous): ``qdd`` jumps by ``D sd_b^2``, and the third
  difference of the jump is ``D sd_b^2 T^2 N_3(theta)`` with ``N_3`` the uniform quadratic
  B-spline on ``[0, 3]`` (``0 <= N_3 <= 3/4``, the maximum at ``theta = 3/2``). So the sampled
  jerk is ``avg(qddd) + N_3(theta) D sd_b^2 / T``; as ``avg(qddd)`` lies in the range of the
  analytic jerk over the stencil and the expression is linear in ``N_3``, it is within the
  limit for every ``theta`` if and only if (up to the spread of the analytic jerk over the
  window ``|t - t_b| <= 3 T``) both ``|qddd| <= J`` and ``|qddd + (3/4) D sd_b^2 / T| <= J``.
  With ``x = sd^2`` the second condition is linear in the spline's coefficients (the planner's
  programme adds it, :mod:`nurbsplan.variable.programme`). Alone it caps the speed at the
  break at ``sd_b <= sqrt(8 J T / (3 |D|))``, about 22 mm/s for ``|D| = 70 rad/m^2`` at 1 kHz.
- ``q'`` jumps by ``E`` (a corner): ``qd`` jumps by ``E sd_b``; the second difference of the
  kink is ``E sd_b T N_2`` (hat, at most 1) and the third ``E sd_b T (N_2(theta) - N_2(theta -
  1))`` (at most 1 in size), so the sampled acceleration and jerk reach ``|E| sd_b / T`` and
  ``|E| sd_b / T^2``: passing a 1 degree tool-path corner above a few um/s breaks the jerk
  limit. A C0 break is therefore a stop: the plan comes to rest there and starts again.

A jump whose worst sampled effect at the highest speed allowed there stays below
``KINK_RTOL`` of every limit is ignored (the planning margin absorbs it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from nurbsplan.variable.basis import BREAK_OFFSET
from nurbsplan.variable.limit_curve import velocity_limit_curve
from nurbsplan.variable.limits import VariableLimits
from nurbsplan.variable.path import PathFunction

#: Largest sampled effect of a jump, as a fraction of the limit, that the planner ignores.
KINK_RTOL = 1e-3
#: Peak of the uniform quadratic B-spline N_3 on [0, 3]: the sampled jerk of a unit jump of
#: ``qdd`` is at most this over the sample period.
QUADRATIC_KERNEL_PEAK = 0.75


@dataclass(frozen=True, eq=False)
class PathBreaks:
    """The derivative jumps of a joint path at its breaks.

    Attributes
    ----------
    s : ndarray, shape (k,)
        Arc lengths of the breaks (m), increasing, inside ``(0, L)``.
    q_s_jump, q_ss_jump : ndarray, shape (k, m)
        ``q'(b+) - q'(b-)`` (rad/m) and ``q''(b+) - q''(b-)`` (rad/m^2).
    continuity : ndarray of int, shape (k,)
        0: ``q'`` jumps (a corner, the plan stops); 1: ``q''`` jumps (the speed there is
        capped, see the module notes); 2: both jumps negligible (``q'''`` may jump; the
        constraint points on both sides handle it).
    speed : ndarray, shape (k,)
        The speed bound at the break that holds whatever ``sdd, sddd`` are (m/s, both sides).
    """

    s: NDArray[np.float64]
    q_s_jump: NDArray[np.float64]
    q_ss_jump: NDArray[np.float64]
    continuity: NDArray[np.intp]
    speed: NDArray[np.float64]

    @property
    def stops(self) -> NDArray[np.float64]:
        """Arc lengths of the C0 breaks, where the plan comes to rest (m)."""
        return self.s[self.continuity == 0]

    def rough(self) -> PathBreaks:
        """The C1 breaks only (where ``q''`` jumps)."""
        keep = self.continuity == 1
        return PathBreaks(self.s[keep], self.q_s_jump[keep], self.q_ss_jump[keep],
                          self.continuity[keep], self.speed[keep])

    def speed_cap(self, limits: VariableLimits, period: float, margin: float = 1.0
                  ) -> NDArray[np.float64]:
        """``sqrt(margin J_i T / ((3/4) |D_i|))`` minimised over the joints (m/s), shape (k,):
        the speed at which the sampled jerk of the ``q''`` jump alone reaches the limit."""
        d = np.abs(self.q_ss_jump)
        with np.errstate(divide="ignore"):
            cap = np.sqrt(margin * limits.joint_jerk[None, :] * period
                          / (QUADRATIC_KERNEL_PEAK * d))
        return np.asarray(np.min(cap, axis=1), dtype=float) if d.size else np.empty(0)


def path_breaks(path: PathFunction, limits: VariableLimits, period: float) -> PathBreaks:
    """Measure and classify the jumps of ``q'`` and ``q''`` at ``path.breaks``.

    Parameters
    ----------
    path : PathFunction
        The joint path; its ``breaks`` are where derivatives may jump.
    limits : VariableLimits
        Limits (SI): a jump counts if its sampled effect at the speed bound there exceeds
        ``KINK_RTOL`` of a joint's acceleration or jerk limit.
    period : float
        Sample period ``T`` (s).
    """
    b = path.breaks
    m = limits.n_joints
    if b.size == 0:
        z = np.empty((0, m))
        return PathBreaks(np.empty(0), z, z, np.empty(0, dtype=np.intp), np.empty(0))
    d = BREAK_OFFSET
    p = path.evaluate(np.concatenate([b - d, b + d]))
    k = b.size
    lo, hi = slice(0, k), slice(k, 2 * k)
    # one-sided limits to first order; what is left is O(d^2 q''') (1e-13 rad/m^2 and less)
    dq1 = (p.q_s[hi] - d * p.q_ss[hi]) - (p.q_s[lo] + d * p.q_ss[lo])
    dq2 = (p.q_ss[hi] - d * p.q_sss[hi]) - (p.q_ss[lo] + d * p.q_sss[lo])
    hard = velocity_limit_curve(p, limits, period).hard
    speed = np.minimum(hard[lo], hard[hi])
    v = speed[:, None]
    corner = np.any((np.abs(dq1) * v / period**2 > KINK_RTOL * limits.joint_jerk)
                    | (np.abs(dq1) * v / period > KINK_RTOL * limits.joint_acceleration),
                    axis=1)
    kinked = np.any(QUADRATIC_KERNEL_PEAK * np.abs(dq2) * v**2 / period
                    > KINK_RTOL * limits.joint_jerk, axis=1)
    continuity = np.where(corner, 0, np.where(kinked, 1, 2)).astype(np.intp)
    return PathBreaks(b.copy(), dq1, dq2, continuity, speed)
