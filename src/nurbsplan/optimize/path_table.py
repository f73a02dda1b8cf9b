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
error is largest) and doubles the node count until the largest difference of each derivative,
relative to that derivative's largest magnitude, is below :data:`TABLE_RTOL`; it raises if the
error stops shrinking (round-off floor, or a source that is not smooth).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from math import factorial

import numpy as np
from numpy.typing import NDArray

from nurbsplan.errors import InvalidInputError

TABLE_RTOL = 1e-9
"""Largest midpoint error of each of q, q1, q2, q3 relative to its largest magnitude over the
path. 1e-9 keeps the joint limit ratios within about 1e-9 of a direct evaluation, far below
the optimiser's mesh tolerance."""

TABLE_MAX_NODES = 1 << 16
"""Refinement gives up beyond this node count."""

Array = NDArray[np.float64]
PathDerivatives = tuple[Array, Array, Array, Array]
"""``(q, q1, q2, q3)``: q and its first three s-derivatives, each shape (n, dof)."""

__all__ = ["TABLE_MAX_NODES", "TABLE_RTOL", "JointPathTable", "PathDerivatives", "tabulate_path"]


def _falling(j: int, k: int) -> float:
    """``j! / (j - k)!`` (the k-th derivative factor of tau^j), 0 when k > j."""
    return float(factorial(j) // factorial(j - k)) if j >= k else 0.0


def _hermite(left: Array, right: Array, h: float) -> Array:
    """Coefficients in ``tau = (s - s_left) / h`` of two-point Hermite interpolants.

    ``left, right`` have shape (n_int, K, dof): derivatives 0..K-1 (per unit s) at the interval
    ends. Returns shape (n_int, 2K, dof) with ``p(tau) = sum_j a_j tau^j`` of degree 2K - 1.
    """
    k_orders = left.shape[1]
    scale = (h ** np.arange(k_orders))[None, :, None]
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
        Node arc lengths (m), uniform from 0 to ``length``.
    length : float
        Path length (m).
    midpoint_error : ndarray, shape (4,)
        Largest midpoint difference table vs source of q, q1, q2, q3 relative to each one's
        largest magnitude (dimensionless), measured when the table was built.
    coefficients : tuple of 2 ndarray, shapes (8, m - 1, dof) and (6, m - 1, dof)
        Power-basis coefficients in ``tau = (s - s_k) / h`` of the degree-7 piece for q and the
        degree-5 piece for q1 (whose tau-derivatives give q2 and q3).
    """

    s_nodes: Array
    length: float
    midpoint_error: Array
    coefficients: tuple[Array, Array] = field(repr=False)

    def evaluate(self, s: Array) -> PathDerivatives:
        """``(q, q1, q2, q3)`` at arc lengths ``s`` (shape (n,), m, within [0, length]).

        Returns four arrays of shape (n, dof); per metre, per metre squared, per metre cubed.
        """
        s = np.asarray(s, dtype=float)
        n_int = self.s_nodes.size - 1
        h = self.length / n_int
        x = s * (1.0 / h)
        idx = np.clip(np.floor(x).astype(np.intp), 0, n_int - 1)
        tau = (x - idx)[:, None]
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


def _build(values: PathDerivatives, h: float) -> tuple[Array, Array]:
    data = np.stack(values, axis=1)  # (m, 4, dof)
    a0 = _hermite(data[:-1], data[1:], h)  # degree 7, for q
    a1 = _hermite(data[:-1, 1:], data[1:, 1:], h)  # degree 5, for q1 (and q2, q3)
    # layout (degree + 1, n_int, dof): each Horner step reads one contiguous block
    return (
        np.ascontiguousarray(a0.transpose(1, 0, 2)),
        np.ascontiguousarray(a1.transpose(1, 0, 2)),
    )


def tabulate_path(
    source: Callable[[Array], PathDerivatives],
    length: float,
    nodes: int = 257,
    rtol: float = TABLE_RTOL,
) -> JointPathTable:
    """Tabulate ``source`` on ``[0, length]``, refining until the midpoint error is within rtol.

    Parameters
    ----------
    source : callable ``s (n,) -> (q, q1, q2, q3)``, each (n, dof)
        The exact joint path and its s-derivatives (e.g. from
        ``nurbsplan.robot.joint_path.joint_path``).
    length : float
        Path length (m), > 0.
    nodes : int
        First node count, >= 2; the interval count doubles until the check passes.
    rtol : float
        Target relative midpoint error, > 0.

    Returns
    -------
    JointPathTable

    Raises
    ------
    InvalidInputError
        Bad length, nodes or rtol, or the error stops shrinking above rtol.
    """
    if not (np.isfinite(length) and length > 0):
        raise InvalidInputError(f"length is {length!r}; expected a finite length > 0 (m)")
    if nodes < 2:
        raise InvalidInputError(f"nodes is {nodes!r}; expected >= 2")
    if not (np.isfinite(rtol) and rtol > 0):
        raise InvalidInputError(f"rtol is {rtol!r}; expected > 0")
    m = nodes
    previous = np.inf
    while True:
        s_nodes = np.linspace(0.0, length, m)
        values = source(s_nodes)
        coefficients = _build(values, length / (m - 1))
        table = JointPathTable(s_nodes, float(length), np.zeros(4), coefficients)
        mids = 0.5 * (s_nodes[1:] + s_nodes[:-1])
        exact = source(mids)
        approx = table.evaluate(mids)
        err = np.empty(4)
        for k in range(4):
            scale = max(float(np.max(np.abs(values[k]))), float(np.max(np.abs(exact[k]))))
            diff = float(np.max(np.abs(approx[k] - exact[k])))
            err[k] = diff / scale if scale > 0 else diff
        worst = float(np.max(err))
        if worst <= rtol:
            return JointPathTable(s_nodes, float(length), err, coefficients)
        if 2 * m - 1 > TABLE_MAX_NODES or worst > 0.5 * previous:
            k = int(np.argmax(err))
            raise InvalidInputError(
                f"joint path table: relative error of derivative {k} is {err[k]:.3g} at {m} "
                f"nodes and no longer shrinks; expected <= {rtol:g} (is the path smooth and "
                "away from singularities?)"
            )
        previous = worst
        m = 2 * m - 1
