"""The sample-by-sample check of a feedrate law along a joint path.

At the sample times ``t_k = k T`` (``k = 0 .. N-1``, ``N = ceil(duration / T) + 1``, the grid of
docs/architecture.md) the law gives ``s, sd, sdd, sddd``; the path gives ``q, q', q'', q'''`` at
``s``; the chain rule gives the joint velocity, acceleration and jerk. Like
:func:`nurbsplan.limits.check_limits`, the check also takes the backward finite differences of
the sampled ``q`` (what a controller fed at ``1/T`` sees; the robot rests before ``t = 0`` and
after the end) and keeps the worse of the two. It works on any joint path (no robot model, no
position range); on a robot, :func:`nurbsplan.limits.check_limits` of the interpolated
trajectory is the end-to-end check (benchmarks/bench_variable.py, tests/test_variable_star.py).
Every ratio is ``|value| / limit``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from nurbsplan.interpolate import FeedrateLaw, sample_times
from nurbsplan.robot.joint_path import finite_difference_derivatives
from nurbsplan.variable.limits import VariableLimits
from nurbsplan.variable.path import PathDerivatives, PathFunction

JOINT_QUANTITIES = ("joint_velocity", "joint_acceleration", "joint_jerk")
PATH_QUANTITIES = (
    "feedrate",
    "tangential_acceleration",
    "tangential_jerk",
    "chord_error",
    "normal_acceleration",
)


#: A feedrate law (``duration``, ``evaluate(t) -> ProfileState``): the interpolators' protocol.
LawLike = FeedrateLaw


def joint_motion(
    path: PathDerivatives, v: NDArray, a: NDArray, j: NDArray
) -> tuple[NDArray, NDArray, NDArray]:
    """Joint velocity, acceleration and jerk from the chain rule (docs/architecture.md).

    Parameters
    ----------
    path : PathDerivatives
        ``q'``, ``q''``, ``q'''`` at the n samples, shape (n, m).
    v, a, j : ndarray, shape (n,)
        ``sd`` (m/s), ``sdd`` (m/s^2), ``sddd`` (m/s^3).

    Returns
    -------
    qd, qdd, qddd : ndarray, shape (n, m)
        rad/s, rad/s^2, rad/s^3.
    """
    vc, ac, jc = v[:, None], a[:, None], j[:, None]
    qd = path.q_s * vc
    qdd = path.q_ss * vc**2 + path.q_s * ac
    qddd = path.q_sss * vc**3 + 3.0 * path.q_ss * vc * ac + path.q_s * jc
    return qd, qdd, qddd


def _ratio(value: NDArray, limit: NDArray | float) -> NDArray[np.float64]:
    lim = np.asarray(limit, dtype=float)
    out: NDArray[np.float64] = np.where(np.isinf(lim), 0.0, np.abs(value) / lim)
    return out


def joint_ratios(
    path: PathDerivatives, v: NDArray, a: NDArray, j: NDArray, limits: VariableLimits
) -> dict[str, NDArray[np.float64]]:
    """Analytic ``|value| / limit`` of the joint quantities, each shape (n, m)."""
    qd, qdd, qddd = joint_motion(path, v, a, j)
    return {
        "joint_velocity": _ratio(qd, limits.joint_velocity[None, :]),
        "joint_acceleration": _ratio(qdd, limits.joint_acceleration[None, :]),
        "joint_jerk": _ratio(qddd, limits.joint_jerk[None, :]),
    }


def path_ratios(
    s: NDArray, v: NDArray, a: NDArray, j: NDArray, kappa: NDArray,
    limits: VariableLimits, period: float,
) -> dict[str, NDArray[np.float64]]:
    """Ratios of the tangential and tool-path quantities at the samples, each shape (n,).

    The chord error between consecutive samples is estimated from the arc between them and
    the curvature at its start: ``rho - sqrt(rho^2 - (ds/2)^2)`` (the chord is shorter than the
    arc, so this over-estimates).
    """
    out = {
        "feedrate": _ratio(v, limits.feedrate),
        "tangential_acceleration": _ratio(a, limits.acceleration),
        "tangential_jerk": _ratio(j, limits.jerk),
        "chord_error": np.zeros(s.size),
        "normal_acceleration": np.zeros(s.size),
    }
    if limits.normal_acceleration is not None:
        out["normal_acceleration"] = _ratio(v**2 * kappa, limits.normal_acceleration)
    if limits.chord_error is not None and s.size > 1:
        ds = np.diff(s)
        k = kappa[:-1]
        err = np.zeros(ds.size)
        curved = k > 0.0
        rho = 1.0 / k[curved]
        half = ds[curved] / 2.0
        err[curved] = np.where(half < rho, rho - np.sqrt(np.maximum(rho**2 - half**2, 0)), rho)
        out["chord_error"] = np.concatenate([err, [0.0]]) / limits.chord_error
    return out


@dataclass(frozen=True)
class WorstRatio:
    """The largest ``|value| / limit`` of one quantity (and joint) over all samples."""

    quantity: str
    joint: int | None
    ratio: float
    t: float
    s: float
    sample: int


@dataclass(frozen=True, eq=False)
class SampleCheck:
    """Outcome of the check of a feedrate law at every sample.

    Attributes
    ----------
    t, s : ndarray, shape (n,)
        Sample times (s) and arc lengths (m).
    ratios : dict of str to ndarray
        ``|value| / limit`` per quantity: joint quantities shape (n, m) (the worse of analytic
        and finite differences), path quantities shape (n,).
    worst : tuple of WorstRatio
        One entry per joint quantity and joint, then per path quantity.
    tolerance : float
        A sample passes if every ratio is at most ``1 + tolerance``.
    """

    t: NDArray[np.float64]
    s: NDArray[np.float64]
    ratios: dict[str, NDArray[np.float64]]
    worst: tuple[WorstRatio, ...]
    tolerance: float

    @property
    def max_ratio(self) -> float:
        """The largest ratio over every quantity, joint and sample."""
        return max(w.ratio for w in self.worst)

    @property
    def passed(self) -> bool:
        """Whether every sample holds every limit within the tolerance."""
        return self.max_ratio <= 1.0 + self.tolerance

    @property
    def violations(self) -> tuple[WorstRatio, ...]:
        """The worst entries that fail, largest first."""
        bad = [w for w in self.worst if w.ratio > 1.0 + self.tolerance]
        return tuple(sorted(bad, key=lambda w: -w.ratio))

    def violating_samples(self) -> NDArray[np.intp]:
        """Indices of the samples where any ratio exceeds ``1 + tolerance``."""
        bad = np.zeros(self.t.size, dtype=bool)
        for arr in self.ratios.values():
            r = arr if arr.ndim == 1 else arr.max(axis=1)
            bad |= r > 1.0 + self.tolerance
        return np.flatnonzero(bad)


def _finite_differences(q: NDArray, period: float) -> tuple[NDArray, NDArray, NDArray]:
    """Backward differences of samples (n, m) with the robot at rest before the first and after
    the last sample, as :func:`nurbsplan.limits.check_limits` with ``at_rest=True``: the
    robot module's :func:`~nurbsplan.robot.joint_path.finite_difference_derivatives` on the
    samples extended by three copies of the last, and the stencils that end after the last
    sample count at the last sample (their largest magnitude)."""
    n = q.shape[0]
    extended = np.concatenate([q, np.repeat(q[-1:], 3, axis=0)])
    out = []
    for d in finite_difference_derivatives(extended, period, start_at_rest=True):
        body = d[:n].copy()
        body[-1] = np.max(np.abs(d[n - 1 :]), axis=0)
        out.append(body)
    return out[0], out[1], out[2]


def check_law(
    law: LawLike,
    path: PathFunction,
    limits: VariableLimits,
    period: float,
    tolerance: float,
) -> SampleCheck:
    """Check every limit at every sample of ``law`` along ``path``.

    Parameters
    ----------
    law : feedrate law
        ``duration`` (s) and ``evaluate(t)`` -> ``t, s, v, a, j``.
    path : PathFunction
        The joint path (evaluated at the sample arc lengths).
    limits : VariableLimits
        The limits (SI).
    period : float
        Sample period ``T`` (s).
    tolerance : float
        Relative pass tolerance.
    """
    t = sample_times(law.duration, period)
    st = law.evaluate(t)
    p = path.evaluate(st.s)
    ratios = joint_ratios(p, st.v, st.a, st.j, limits)
    fd = _finite_differences(p.q, period)
    lims = (limits.joint_velocity, limits.joint_acceleration, limits.joint_jerk)
    for name, diff, lim in zip(JOINT_QUANTITIES, fd, lims, strict=True):
        ratios[name] = np.maximum(ratios[name], _ratio(diff, lim[None, :]))
    ratios.update(path_ratios(st.s, st.v, st.a, st.j, p.curvature, limits, period))
    worst: list[WorstRatio] = []
    for name in JOINT_QUANTITIES:
        arr = ratios[name]
        k = np.argmax(arr, axis=0)
        for i in range(arr.shape[1]):
            ki = int(k[i])
            worst.append(WorstRatio(name, i, float(arr[ki, i]), float(t[ki]), float(st.s[ki]), ki))
    for name in PATH_QUANTITIES:
        arr = ratios[name]
        ki = int(np.argmax(arr))
        worst.append(WorstRatio(name, None, float(arr[ki]), float(t[ki]), float(st.s[ki]), ki))
    return SampleCheck(t, st.s, ratios, tuple(worst), tolerance)
