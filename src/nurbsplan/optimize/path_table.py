"""A feedrate-independent table of the joint path q(s) and its s-derivatives, for fast re-sampling.

The joint path ``q(s)`` (IK of the tool pose at arc length ``s``) and its derivatives
``q1 = dq/ds``, ``q2 = d2q/ds2``, ``q3 = d3q/ds3`` do not depend on the feedrate law; only the
arc lengths of the 1 kHz samples do (docs/architecture.md, *Joint derivatives along the path*).
An optimiser that tries many feedrates therefore computes the path once on a uniform grid of
nodes and re-samples it at each trial's ``s`` values.

Interpolants (piecewise two-point Hermite):

- ``q`` from the degree-7 Hermite matching ``q, q1, q2, q3`` at both ends of every interval
  (error ``O(h^8 |q^(8)|)`` for node spacing ``h``);
- ``q1``, ``q2``, ``q3`` from the degree-5 Hermite matching ``q1, q2, q3`` (its value, first and
  second derivative; error ``O(h^6)``, ``O(h^5)``, ``O(h^4)`` times ``|q^(7)|``).

Why two: the higher derivatives of an interpolant built on the values ``q`` carry the values'
round-off amplified by ``1/h^k`` (about ``1e-16 / h^3`` for ``q3``, which at ``h = 1 mm`` is
already 1e-7 of an O(1) path); building ``q3`` from ``q1`` data reduces that to ``1/h^2``.

The table checks itself: it evaluates the source at every interval midpoint (where the Hermite
error is largest) and doubles the interval count of every piece between breaks whose largest
difference of a derivative, relative to that derivative's largest magnitude over the path, is
above :data:`TABLE_RTOL`, until every piece passes; it raises if a piece's error stops
shrinking (round-off floor, or a source that is not smooth). A long path of many knot spans
(issue 14) thus gets nodes where it needs them, at least one interval per span.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from math import factorial

import numpy as np
from numpy.typing import NDArray

from nurbsplan.errors import InvalidInputError

TABLE_RTOL = 1e-6
"""Largest midpoint error of each of q, q1, q2, q3 relative to its largest magnitude over the
path. The IK source's own s-derivatives on the star carry about 2e-7 of relative round-off
(the table stops improving there at 16k nodes), so 1e-6: the limit ratios of a trial are then
within about 1e-6 of a direct evaluation, and the optimum is re-checked against the direct
path (docs/optimisation.md)."""

BREAK_JUMP_RTOL = 1e-6
"""One-sided values at a break that differ by less than this fraction of the derivative's
largest magnitude are the same value up to the source's round-off (and are averaged); larger
differences are real jumps (a C1 knot's q'', a corner's q') and are kept."""

TABLE_MAX_PIECE_INTERVALS = 1 << 16
"""Refinement gives up beyond this many intervals in one piece (between two breaks)."""

TABLE_STALL_INTERVALS = 64
"""A piece whose error stops halving is refused only from this many intervals on: before, the
refinement may not have reached the asymptotic rate yet (a 10 um corner blend of a plunge,
whose joint jerk varies by orders of magnitude within its 40 um, halved its error only from 8
intervals on and was refused at 4)."""

SOURCE_CHUNK = 50_000
"""Points per call of the source (bounds the memory of the IK's temporaries)."""

Array = NDArray[np.float64]
PathDerivatives = tuple[Array, Array, Array, Array]
"""``(q, q1, q2, q3)``: q and its first three s-derivatives, each shape (n, dof)."""

__all__ = [
    "TABLE_MAX_PIECE_INTERVALS",
    "TABLE_RTOL",
    "JointPathTable",
    "PathDerivatives",
    "PathSource",
    "tabulate_path",
]


def _falling(j: int, k: int) -> float:
    """``j! / (j - k)!`` (the k-th derivative factor of tau^j), 0 when k > j."""
    return float(factorial(j) // factorial(j - k)) if j >= k else 0.0


def _hermite(left: Array, right: Array, h: Array) -> Array:
    """Coefficients in ``tau = (s - s_left) / h`` of two-point Hermite interpolants.

    ``left, right`` have shape (n_int, K, dof): derivatives 0..K-1 (per unit s) at the interval
    ends. Returns shape (n_int, 2K, dof) with ``p(tau) = sum_j a_j tau^j`` of degree 2K - 1.
    """
    k_orders = left.shape[1]
    scale = (h[:, None] ** np.arange(k_orders))[:, :, None]
    d_left, d_right = left * scale, right * scale
    a = np.empty((left.shape[0], 2 * k_orders, left.shape[2]))
    a[:, :k_orders] = d_left / np.array([factorial(j) for j in range(k_orders)])[None, :, None]
    low = np.array([[_falling(j, k) for j in range(k_orders)] for k in range(k_orders)])
    high = np.array(
        [[_falling(j, k) for j in range(k_orders, 2 * k_orders)] for k in range(k_orders)]
    )
    rhs = d_right - np.einsum("kj,njd->nkd", low, a[:, :k_orders])
    a[:, k_orders:] = np.einsum("jk,nkd->njd", np.linalg.inv(high), rhs)
    return a


@dataclass(frozen=True)
class JointPathTable:
    """Piecewise Hermite table of a joint path and its first three s-derivatives.

    Attributes
    ----------
    s_nodes : ndarray, shape (m,)
        Node arc lengths (m) from 0 to ``length``, uniform within each piece between breaks.
    length : float
        Path length (m).
    midpoint_error : ndarray, shape (4,)
        Largest midpoint difference table vs source of q, q1, q2, q3 relative to each one's
        largest magnitude (dimensionless), measured when the table was built.
    left, width : ndarray, shape (m - 1,)
        Left end (m) and width (m) of every interval.
    coefficients : tuple of 2 ndarray, shapes (8, m - 1, dof) and (6, m - 1, dof)
        Power-basis coefficients in ``tau = (s - s_k) / h`` of the degree-7 piece for q and the
        degree-5 piece for q1 (whose tau-derivatives give q2 and q3).
    """

    s_nodes: Array
    length: float
    midpoint_error: Array
    coefficients: tuple[Array, Array] = field(repr=False)
    left: Array = field(repr=False, default_factory=lambda: np.zeros(0))
    width: Array = field(repr=False, default_factory=lambda: np.zeros(0))

    def evaluate(self, s: Array) -> PathDerivatives:
        """``(q, q1, q2, q3)`` at arc lengths ``s`` (shape (n,), m, within [0, length]).

        Returns four arrays of shape (n, dof); per metre, per metre squared, per metre cubed.
        """
        s = np.asarray(s, dtype=float)
        idx = np.clip(np.searchsorted(self.left, s, side="right") - 1, 0, self.left.size - 1)
        h = self.width[idx][:, None]
        tau = (s[:, None] - self.left[idx][:, None]) / h
        c0 = np.take(self.coefficients[0], idx, axis=1)  # (8, n, dof)
        q = c0[-1].copy()
        for j in range(c0.shape[0] - 2, -1, -1):
            q *= tau
            q += c0[j]
        # Horner with derivatives (value, first, half the second) of the degree-5 q1 piece.
        c1 = np.take(self.coefficients[1], idx, axis=1)  # (6, n, dof)
        p = c1[-1].copy()
        d1 = np.zeros_like(p)
        d2 = np.zeros_like(p)
        for j in range(c1.shape[0] - 2, -1, -1):
            d2 *= tau
            d2 += d1
            d1 *= tau
            d1 += p
            p *= tau
            p += c1[j]
        return q, p, d1 * (1.0 / h), d2 * (2.0 / h**2)


def _build(
    left_values: PathDerivatives, right_values: PathDerivatives, h: Array
) -> tuple[Array, Array]:
    lo = np.stack(left_values, axis=1)  # (n_int, 4, dof): derivatives 0..3 at left ends
    hi = np.stack(right_values, axis=1)
    a0 = _hermite(lo, hi, h)  # degree 7, for q
    a1 = _hermite(lo[:, 1:], hi[:, 1:], h)  # degree 5, for q1 (and q2, q3)
    # layout (degree + 1, n_int, dof): each Horner step reads one contiguous block
    return (
        np.ascontiguousarray(a0.transpose(1, 0, 2)),
        np.ascontiguousarray(a1.transpose(1, 0, 2)),
    )


def _continuous_at_breaks(values: PathDerivatives, last: NDArray[np.intp]) -> PathDerivatives:
    """Give both pieces at each break the same q, q1, q2 (their mean); q3 stays one-sided.

    ``values`` are at ``s_all`` (left, right end of every interval); ``last`` are the indices of
    the last interval of every piece but the final one, so the two sides of break b are at
    ``2 last[b] + 1`` and ``2 last[b] + 2``. A source's one-sided values differ there by its
    own round-off or one-sided evaluation (the NURBS source nudges u by 1e-11 of the domain:
    about 1e-11 rad in q), and a jump in q of e shows in a sampled third difference as 3 e / T^3:
    2e-3 of a 1500 deg/s^3 limit at T = 1 ms. With equal node data the table is C^2 at breaks,
    as the path is.
    """
    if last.size == 0:
        return values
    a, b = 2 * last + 1, 2 * last + 2
    out = []
    for k, v in enumerate(values):
        v = np.array(v, dtype=float, copy=True)
        if k < 3:
            # Only where the path really is continuous: a C1 knot (q2 jumps) or a C0 corner
            # (q1 jumps) keeps its one-sided values, or the table would smear a real jump.
            scale = max(float(np.max(np.abs(v))), 1e-300)
            same = np.abs(v[a] - v[b]) <= BREAK_JUMP_RTOL * scale
            mean = 0.5 * (v[a] + v[b])
            v[a] = np.where(same, mean, v[a])
            v[b] = np.where(same, mean, v[b])
        out.append(v)
    return out[0], out[1], out[2], out[3]


PathSource = Callable[[Array, Array], PathDerivatives]
"""``source(s, side) -> (q, q1, q2, q3)``: the exact path at arc lengths ``s`` (n,), sorted;
``side`` (n,) is -1 for the limit from the left at a break, +1 from the right, 0 inside."""


def _validate(length: float, nodes: int, rtol: float, breaks: Array | None) -> Array:
    if not (np.isfinite(length) and length > 0):
        raise InvalidInputError(f"length is {length!r}; expected a finite length > 0 (m)")
    if nodes < 2:
        raise InvalidInputError(f"nodes is {nodes!r}; expected >= 2")
    if not (np.isfinite(rtol) and rtol > 0):
        raise InvalidInputError(f"rtol is {rtol!r}; expected > 0")
    inner = np.unique(np.asarray(breaks if breaks is not None else [], dtype=float))
    if inner.size and not (inner[0] > 0 and inner[-1] < length):
        raise InvalidInputError(f"breaks span [{inner[0]!r}, {inner[-1]!r}]; expected in (0, L)")
    return inner


def _evaluate(source: PathSource, s: Array, side: Array) -> PathDerivatives:
    """``source`` in sorted calls of at most ``SOURCE_CHUNK`` points (bounded memory)."""
    if s.size <= SOURCE_CHUNK:
        return source(s, side)
    parts = [source(s[k : k + SOURCE_CHUNK], side[k : k + SOURCE_CHUNK])
             for k in range(0, s.size, SOURCE_CHUNK)]
    out = tuple(np.concatenate([p[d] for p in parts]) for d in range(4))
    return out[0], out[1], out[2], out[3]


def tabulate_path(
    source: PathSource,
    length: float,
    breaks: Array | None = None,
    nodes: int = 257,
    rtol: float = TABLE_RTOL,
) -> JointPathTable:
    """Tabulate ``source`` on ``[0, length]``, refining each piece until its midpoint error is
    within rtol.

    Parameters
    ----------
    source : callable ``(s (n,), side (n,)) -> (q, q1, q2, q3)``, each (n, dof)
        The exact joint path and its s-derivatives; ``side`` asks for one-sided limits at the
        breaks (see :data:`PathSource`).
    length : float
        Path length (m), > 0.
    breaks : array_like, shape (k,), optional
        Arc lengths in (0, length) where ``q3`` may jump (the s of a cubic NURBS's knots: the
        path is only C^2 there). Each piece between breaks gets its own nodes; both pieces get
        the mean of the two one-sided q, q1, q2, so the table is C^2 there.
    nodes : int
        First total node count, >= 2: every piece starts with its share of ``nodes - 1``
        intervals by length, and at least one, so a path of many knot spans starts with one
        interval per span at least.
    rtol : float
        Target relative midpoint error, > 0.

    Returns
    -------
    JointPathTable

    Notes
    -----
    The error of each derivative is relative to its largest magnitude over the whole path.
    Every piece whose error is above ``rtol`` has its interval count doubled, the others are
    kept, until every piece passes. A smooth piece's error falls by 2^4 (``q3``, degree-5
    Hermite) or more per doubling; a piece whose error no longer halves (round-off floor, or a
    source that is not smooth there), or that would need more than ``TABLE_MAX_PIECE_INTERVALS``
    intervals, makes the table give up.

    Raises
    ------
    InvalidInputError
        Bad length, breaks, nodes or rtol, or a piece whose error stops shrinking above rtol.
    """
    inner = _validate(length, nodes, rtol, breaks)
    edges = np.concatenate([[0.0], inner, [float(length)]])
    count = np.maximum(1, np.round((int(nodes) - 1) * np.diff(edges) / length)).astype(int)
    # the one-sided values at the piece ends do not change with the refinement
    ends_s = np.repeat(edges, 2)[1:-1]
    ends_side = np.tile([1.0, -1.0], edges.size - 1)
    ends = _continuous_at_breaks(_evaluate(source, ends_s, ends_side),
                                 np.arange(edges.size - 2))
    pieces: list[tuple[Array, Array, Array, Array] | None] = [None] * count.size
    error = np.full((count.size, 4), np.inf)
    scale = np.zeros(4)
    todo = np.arange(count.size)
    while todo.size:
        lefts, widths, owner = [], [], []
        for p in todo:
            k = int(count[p])
            a, b = edges[p], edges[p + 1]
            left = a + (b - a) * np.arange(k) / k
            right = np.concatenate([left[1:], [b]])
            lefts.append(left)
            widths.append(right - left)
            owner.append(np.full(k, p))
        left, h, who = np.concatenate(lefts), np.concatenate(widths), np.concatenate(owner)
        right = left + h
        # node values: one call with all points in order (IK follows its branch along s)
        s_all = np.empty(2 * left.size)
        s_all[0::2], s_all[1::2] = left, right
        side = np.zeros(s_all.size)
        first = np.concatenate([[True], who[1:] != who[:-1]])
        last = np.concatenate([who[1:] != who[:-1], [True]])
        values = _evaluate(source, s_all, side)
        lo_v = [np.array(v[0::2]) for v in values]
        hi_v = [np.array(v[1::2]) for v in values]
        for d in range(4):  # piece ends: the averaged one-sided values
            lo_v[d][first] = ends[d][2 * who[first]]
            hi_v[d][last] = ends[d][2 * who[last] + 1]
            hi_v[d][:-1][~last[:-1]] = lo_v[d][1:][~last[:-1]]
            scale[d] = max(scale[d], float(np.max(np.abs(lo_v[d]))),
                           float(np.max(np.abs(hi_v[d]))))
        coefficients = _build(tuple(lo_v), tuple(hi_v), h)  # type: ignore[arg-type]
        part = JointPathTable(np.concatenate([left, right[-1:]]), float(length), np.zeros(4),
                              coefficients, left, h)
        mids = left + 0.5 * h
        exact = _evaluate(source, mids, np.zeros(mids.size))
        approx = part.evaluate(mids)
        diff = np.stack([np.max(np.abs(approx[d] - exact[d]), axis=1) for d in range(4)], 1)
        again = []
        for p in todo:
            sel = who == p
            err = diff[sel].max(axis=0) / np.where(scale > 0, scale, 1.0)
            worst = float(np.max(err))
            pieces[p] = (left[sel], h[sel], coefficients[0][:, sel], coefficients[1][:, sel])
            if worst <= rtol:
                error[p] = err
                continue
            stalled = worst > 0.5 * float(np.max(error[p])) and count[p] >= TABLE_STALL_INTERVALS
            if stalled or 2 * count[p] > TABLE_MAX_PIECE_INTERVALS:
                d = int(np.argmax(err))
                raise InvalidInputError(
                    f"joint path table: relative error of derivative {d} is {err[d]:.3g} on "
                    f"s in [{edges[p] * 1e3:.6g}, {edges[p + 1] * 1e3:.6g}] mm at "
                    f"{count[p]} intervals and no longer shrinks; expected <= {rtol:g} (is the "
                    "path smooth between its breaks and away from singularities?)"
                )
            error[p] = err
            count[p] *= 2
            again.append(p)
        todo = np.asarray(again, dtype=int)
    done = [pc for pc in pieces if pc is not None]
    left = np.concatenate([pc[0] for pc in done])
    h = np.concatenate([pc[1] for pc in done])
    coefficients = (np.ascontiguousarray(np.concatenate([pc[2] for pc in done], axis=1)),
                    np.ascontiguousarray(np.concatenate([pc[3] for pc in done], axis=1)))
    err = np.max(error, axis=0)
    return JointPathTable(np.concatenate([left, [float(length)]]), float(length), err,
                          coefficients, left, h)
