"""Generalised pattern search (GPS) over a box in R^d, with an extreme-barrier constraint rule.

The algorithm is the coordinate-search instance of the generalised pattern search of Torczon
("On the convergence of pattern search algorithms", SIAM J. Optim. 7, 1997) with bound
handling after Lewis and Torczon ("Pattern search algorithms for bound constrained
minimization", SIAM J. Optim. 9, 1999), and the nonlinear-constraint rule of Audet and Dennis
("Mesh adaptive direct search algorithms for constrained optimization", SIAM J. Optim. 17, 2006,
the extreme barrier). It is the algorithm of MATLAB's ``patternsearch`` with its
``GPSPositiveBasis2N`` poll, which the paper used; that solver handles nonlinear constraints with
an augmented Lagrangian instead, see *Constraint handling* below for why this one does not.

Iteration
---------
The search works in the normalised coordinates ``z = (x - lower) / (upper - lower)`` so that one
mesh size ``delta`` serves every coordinate. Around the incumbent ``z_k`` it polls the ``2 d``
points ``z_k +- delta e_i`` (points outside the unit box are pulled back onto its face along
the same direction; a poll point equal to the incumbent is skipped). The direction of the last
success is polled first. With an opportunistic poll (default) the first better point is taken;
with ``complete_poll=True`` every poll point is evaluated and the best is taken. On success
``delta <- min(expansion * delta, max_mesh)``; on failure ``delta <- contraction * delta``. The
search stops when ``delta < mesh_tolerance`` (the *relative* mesh tolerance: the last failed poll
used steps of ``delta / contraction`` box widths, so the incumbent is a mesh-local minimiser at
that resolution in every coordinate), or at the iteration or evaluation budget.

Constraint handling
-------------------
``constraints(x)`` returns values ``g(x)`` with ``g <= 0`` meaning feasible; the violation is
``h(x) = max(0, max g(x))``. Points are ranked lexicographically: every feasible point beats
every infeasible one; feasible points are compared by ``f``, infeasible ones by ``h``. From a
feasible incumbent this *is* the extreme barrier (an infeasible point is worth ``+inf``). From an
infeasible start it is a phase-one search that minimises the violation until the first feasible
point appears, which is how a feasibility that is not monotone (feasible islands, infeasible
low-feedrate ramps) is handled: the search walks towards the least-violating region rather than
stalling on a wall of ``+inf``. If it ends with ``h > 0`` the result says ``feasible=False`` and
reports the least violation found, never a feasible-looking optimum.

Why not the augmented Lagrangian of MATLAB: it treats the constraints as smooth and is feasible
only in the limit, so the incumbent it returns may break a limit by a small margin. Our
constraints are maxima over thousands of samples (non-smooth), and our contract is that a
returned optimum satisfies every limit. The barrier guarantees that every feasible incumbent was
checked feasible. Known limitation: with a finite set of poll directions a GPS may stall on a
curved constraint boundary short of the optimum (Audet and Dennis 2006 give the example); MADS
fixes that with dense directions. For the one-dimensional feedrate problem this cannot happen.

Lazy constraint evaluation: when the incumbent is feasible, a poll point whose objective is not
better than the incumbent's cannot be a success, so its constraints are not evaluated. The
objective is assumed cheap relative to the constraints (true of the feedrate problem).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nurbsplan.errors import InvalidInputError

MESH_RTOL = 1e-6
"""Default relative mesh tolerance: stop when the mesh size is below this fraction of the box
width (in every coordinate, since the search runs in normalised coordinates)."""

__all__ = [
    "MESH_RTOL",
    "PatternSearchHistory",
    "PatternSearchOptions",
    "PatternSearchResult",
    "StopReason",
    "pattern_search",
]


class StopReason(StrEnum):
    """Why a pattern search stopped."""

    MESH_TOLERANCE = "mesh_tolerance"
    MAX_ITERATIONS = "max_iterations"
    MAX_EVALUATIONS = "max_evaluations"


@dataclass(frozen=True)
class PatternSearchOptions:
    """Options of :func:`pattern_search` (all dimensionless).

    Attributes
    ----------
    initial_mesh : float
        First mesh size, as a fraction of the box width, in (0, max_mesh].
    mesh_tolerance : float
        Relative mesh tolerance, in (0, initial_mesh): stop when the mesh size drops below it.
    expansion : float
        Mesh expansion factor on a successful poll, >= 1.
    contraction : float
        Mesh contraction factor on a failed poll, in (0, 1).
    max_mesh : float
        Largest mesh size, as a fraction of the box width, > 0.
    complete_poll : bool
        Evaluate every poll point and take the best (True) or take the first success (False).
    max_iterations, max_evaluations : int
        Budgets (iterations; objective evaluations), >= 1.
    """

    initial_mesh: float = 0.25
    mesh_tolerance: float = MESH_RTOL
    expansion: float = 2.0
    contraction: float = 0.5
    max_mesh: float = 1.0
    complete_poll: bool = False
    max_iterations: int = 10_000
    max_evaluations: int = 100_000

    def __post_init__(self) -> None:
        checks = [
            ("max_mesh", self.max_mesh, self.max_mesh > 0, "> 0"),
            (
                "initial_mesh",
                self.initial_mesh,
                0 < self.initial_mesh <= self.max_mesh,
                "in (0, max_mesh]",
            ),
            (
                "mesh_tolerance",
                self.mesh_tolerance,
                0 < self.mesh_tolerance < self.initial_mesh,
                "in (0, initial_mesh)",
            ),
            ("expansion", self.expansion, self.expansion >= 1, ">= 1"),
            ("contraction", self.contraction, 0 < self.contraction < 1, "in (0, 1)"),
            ("max_iterations", self.max_iterations, self.max_iterations >= 1, ">= 1"),
            ("max_evaluations", self.max_evaluations, self.max_evaluations >= 1, ">= 1"),
        ]
        for name, value, ok, expected in checks:
            if not (ok and np.isfinite(value)):
                raise InvalidInputError(
                    f"PatternSearchOptions.{name} is {value!r}; expected a finite value {expected}"
                )


@dataclass(frozen=True)
class PatternSearchHistory:
    """The incumbent after each iteration (row 0 is the start point).

    Attributes
    ----------
    x : ndarray, shape (k + 1, d)
        Incumbents.
    f : ndarray, shape (k + 1,)
        Their objective values.
    violation : ndarray, shape (k + 1,)
        Their constraint violations ``h`` (0 when feasible).
    mesh : ndarray, shape (k + 1,)
        Mesh size (fraction of the box width) used by the next poll.
    evaluations : ndarray of int, shape (k + 1,)
        Objective evaluations spent so far.
    """

    x: NDArray[np.float64]
    f: NDArray[np.float64]
    violation: NDArray[np.float64]
    mesh: NDArray[np.float64]
    evaluations: NDArray[np.int64]


@dataclass(frozen=True)
class PatternSearchResult:
    """Outcome of :func:`pattern_search`; always returned, feasible or not.

    Attributes
    ----------
    x : ndarray, shape (d,)
        Best point found (lexicographic order: feasible by ``f``, else least violation).
    f : float
        Objective at ``x``.
    violation : float
        ``h(x) = max(0, max g(x))``; 0 when feasible.
    feasible : bool
        Whether ``x`` satisfies every constraint (``g(x) <= 0``).
    iterations : int
        Polls performed.
    evaluations : int
        Objective evaluations.
    constraint_evaluations : int
        Constraint evaluations (fewer than ``evaluations`` thanks to the lazy rule).
    stop_reason : StopReason
        Why the search stopped.
    mesh_size : float
        Final mesh size (fraction of the box width).
    history : PatternSearchHistory
        The incumbent after each iteration.
    """

    x: NDArray[np.float64]
    f: float
    violation: float
    feasible: bool
    iterations: int
    evaluations: int
    constraint_evaluations: int
    stop_reason: StopReason
    mesh_size: float
    history: PatternSearchHistory = field(repr=False)


@dataclass
class _Workspace:
    """Mutable scratch of one search: counters and a cache of evaluated points."""

    objective: Callable[[NDArray[np.float64]], float]
    constraints: Callable[[NDArray[np.float64]], ArrayLike] | None
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    evaluations: int = 0
    constraint_evaluations: int = 0
    cache_f: dict[bytes, float] = field(default_factory=dict)
    cache_h: dict[bytes, float] = field(default_factory=dict)

    def x_of(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        # z == 1 maps to the upper bound exactly, so an optimum on the bound is the bound.
        return np.where(z >= 1.0, self.upper, self.lower + z * (self.upper - self.lower))

    def f(self, z: NDArray[np.float64]) -> float:
        key = z.tobytes()
        if key not in self.cache_f:
            self.evaluations += 1
            value = float(self.objective(self.x_of(z)))
            self.cache_f[key] = value if not np.isnan(value) else np.inf
        return self.cache_f[key]

    def h(self, z: NDArray[np.float64]) -> float:
        if self.constraints is None:
            return 0.0
        key = z.tobytes()
        if key not in self.cache_h:
            self.constraint_evaluations += 1
            g = np.asarray(self.constraints(self.x_of(z)), dtype=float)
            worst = float(np.max(g)) if g.size else -np.inf
            self.cache_h[key] = np.inf if np.isnan(worst) else max(0.0, worst)
        return self.cache_h[key]


def _as_box(lower: ArrayLike, upper: ArrayLike, x0: ArrayLike) -> tuple[NDArray[np.float64], ...]:
    lo = np.atleast_1d(np.asarray(lower, dtype=float))
    hi = np.atleast_1d(np.asarray(upper, dtype=float))
    x = np.atleast_1d(np.asarray(x0, dtype=float))
    if lo.ndim != 1 or lo.shape != hi.shape or lo.shape != x.shape or lo.size == 0:
        raise InvalidInputError(
            f"lower, upper and x0 have shapes {lo.shape}, {hi.shape}, {x.shape}; "
            "expected three equal shapes (d,) with d >= 1"
        )
    for name, arr in (("lower", lo), ("upper", hi), ("x0", x)):
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            i = int(bad[0])
            raise InvalidInputError(f"{name}[{i}] is {arr[i]!r}; expected a finite number")
    bad = np.flatnonzero(~(hi > lo))
    if bad.size:
        i = int(bad[0])
        raise InvalidInputError(f"upper[{i}] is {hi[i]!r}; expected > lower[{i}] = {lo[i]!r}")
    bad = np.flatnonzero((x < lo) | (x > hi))
    if bad.size:
        i = int(bad[0])
        raise InvalidInputError(
            f"x0[{i}] is {x[i]!r}; expected within [lower, upper] = [{lo[i]!r}, {hi[i]!r}]"
        )
    return lo, hi, x


def _better(f_new: float, h_new: float, f_old: float, h_old: float) -> bool:
    """Lexicographic order: feasible beats infeasible; then smaller f, or smaller h."""
    if h_new == 0.0 and h_old == 0.0:
        return f_new < f_old
    if h_new == 0.0 or h_old == 0.0:
        return h_new == 0.0
    return h_new < h_old


def pattern_search(
    objective: Callable[[NDArray[np.float64]], float],
    x0: ArrayLike,
    lower: ArrayLike,
    upper: ArrayLike,
    constraints: Callable[[NDArray[np.float64]], ArrayLike] | None = None,
    options: PatternSearchOptions | None = None,
) -> PatternSearchResult:
    """Minimise ``objective`` over the box ``[lower, upper]`` subject to ``constraints <= 0``.

    Parameters
    ----------
    objective : callable ``(d,) -> float``
        Objective; NaN counts as ``+inf``.
    x0 : array_like, shape (d,)
        Start point, inside the box (need not satisfy ``constraints``).
    lower, upper : array_like, shape (d,)
        Finite box bounds, ``lower < upper``.
    constraints : callable ``(d,) -> array_like``, optional
        Constraint values ``g(x)``, any shape; feasible iff every ``g <= 0``. NaN counts as
        ``+inf`` violation.
    options : PatternSearchOptions, optional
        Mesh sizes, factors, poll type and budgets.

    Returns
    -------
    PatternSearchResult
        Best point, objective, violation, feasibility, counts, stop reason and history.

    Raises
    ------
    InvalidInputError
        Bounds or start point malformed.

    Notes
    -----
    Algorithm and constraint rule: see the module docstring (Torczon 1997; Lewis and Torczon
    1999; Audet and Dennis 2006).
    """
    opts = options if options is not None else PatternSearchOptions()
    lo, hi, x_start = _as_box(lower, upper, x0)
    d = lo.size
    ws = _Workspace(objective, constraints, lo, hi)
    z = np.clip((x_start - lo) / (hi - lo), 0.0, 1.0)
    f_inc = ws.f(z)
    h_inc = ws.h(z)
    delta = opts.initial_mesh
    directions = np.concatenate([np.eye(d), -np.eye(d)])
    order = list(range(2 * d))
    hist_z, hist_f, hist_h = [z.copy()], [f_inc], [h_inc]
    hist_mesh, hist_evals = [delta], [ws.evaluations]
    iterations = 0
    stop = StopReason.MESH_TOLERANCE
    while True:
        if delta < opts.mesh_tolerance:
            stop = StopReason.MESH_TOLERANCE
            break
        if iterations >= opts.max_iterations:
            stop = StopReason.MAX_ITERATIONS
            break
        if ws.evaluations >= opts.max_evaluations:
            stop = StopReason.MAX_EVALUATIONS
            break
        iterations += 1
        best: tuple[int, NDArray[np.float64], float, float] | None = None
        for k in order:
            if ws.evaluations >= opts.max_evaluations:
                break
            trial = np.clip(z + delta * directions[k], 0.0, 1.0)
            if np.array_equal(trial, z):
                continue
            f_new = ws.f(trial)
            ref_f, ref_h = (best[2], best[3]) if best is not None else (f_inc, h_inc)
            if ref_h == 0.0 and not f_new < ref_f:
                continue  # lazy rule: cannot beat a feasible reference, skip its constraints
            h_new = ws.h(trial)
            if _better(f_new, h_new, ref_f, ref_h):
                best = (k, trial, f_new, h_new)
                if not opts.complete_poll:
                    break
        if best is not None:
            k, z, f_inc, h_inc = best
            order.remove(k)
            order.insert(0, k)
            delta = min(opts.expansion * delta, opts.max_mesh)
        else:
            delta *= opts.contraction
        hist_z.append(z.copy())
        hist_f.append(f_inc)
        hist_h.append(h_inc)
        hist_mesh.append(delta)
        hist_evals.append(ws.evaluations)
    history = PatternSearchHistory(
        x=ws.x_of(np.array(hist_z)),
        f=np.array(hist_f),
        violation=np.array(hist_h),
        mesh=np.array(hist_mesh),
        evaluations=np.array(hist_evals, dtype=np.int64),
    )
    return PatternSearchResult(
        x=ws.x_of(z),
        f=f_inc,
        violation=h_inc,
        feasible=h_inc == 0.0,
        iterations=iterations,
        evaluations=ws.evaluations,
        constraint_evaluations=ws.constraint_evaluations,
        stop_reason=stop,
        mesh_size=delta,
        history=history,
    )
