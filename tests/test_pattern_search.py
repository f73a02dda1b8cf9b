"""Generalised pattern search: analytic minima, constrained optima in closed form, infeasibility,
budgets, and a naive reference GPS written here (no cache, no lazy rule) as the oracle."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from nurbsplan import InvalidInputError
from nurbsplan.optimize.pattern_search import (
    MESH_RTOL,
    PatternSearchOptions,
    PatternSearchResult,
    StopReason,
    pattern_search,
)

Vec = np.ndarray


def _last_step(result: PatternSearchResult) -> float:
    """Mesh size (box fraction) of the final, failed poll."""
    assert result.stop_reason is StopReason.MESH_TOLERANCE
    return float(result.history.mesh[-2])


def test_quadratic_gradient_bound_from_mesh_local_optimality() -> None:
    # f = 1/2 (x - c)^T A (x - c). A failed poll with step h means f(x +- h_i e_i) >= f(x),
    # i.e. |grad_i| <= h_i A_ii / 2, hence |x - c| <= ||A^-1|| ||grad||: an exact bound.
    rng = np.random.default_rng(7)
    q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    a = q @ np.diag([1.0, 2.0, 4.0]) @ q.T
    c = np.array([0.3, -0.2, 0.1])
    lower, upper = np.full(3, -1.0), np.full(3, 1.0)
    res = pattern_search(lambda x: 0.5 * (x - c) @ a @ (x - c), np.zeros(3), lower, upper)
    h = _last_step(res) * (upper - lower)
    grad = a @ (res.x - c)
    assert np.all(np.abs(grad) <= 0.5 * h * np.diag(a) * (1 + 1e-12))
    bound = np.linalg.norm(0.5 * h * np.diag(a)) / 1.0  # smallest eigenvalue is 1
    assert np.linalg.norm(res.x - c) <= bound
    assert res.feasible and res.violation == 0.0
    assert res.mesh_size < MESH_RTOL
    assert res.f == pytest.approx(0.0, abs=1e-10)


def test_complete_poll_converges_too() -> None:
    c = np.array([0.25, 0.6])
    res = pattern_search(
        lambda x: float(np.sum((x - c) ** 2)),
        [0.9, 0.1],
        [0.0, 0.0],
        [1.0, 1.0],
        options=PatternSearchOptions(complete_poll=True),
    )
    # separable, A_ii = 2: |x_i - c_i| <= h / 2
    assert np.all(np.abs(res.x - c) <= 0.5 * _last_step(res))


def test_minimum_outside_box_lands_exactly_on_bound() -> None:
    # min at (2, -3) outside [-1, 1]^2: the pull-back poll reaches the faces exactly.
    res = pattern_search(
        lambda x: (x[0] - 2.0) ** 2 + (x[1] + 3.0) ** 2, [0.1, 0.2], [-1.0, -1.0], [1.0, 1.0]
    )
    assert res.x[0] == 1.0 and res.x[1] == -1.0


def test_constrained_1d_optimum_on_boundary() -> None:
    # min -x s.t. x^3 <= 2: x* = 2^(1/3). The incumbent is feasible, and the last failed poll
    # step was infeasible, so 0 <= x* - x < h w.
    res = pattern_search(lambda x: -x[0], [0.5], [0.0], [3.0], constraints=lambda x: x**3 - 2.0)
    x_star = 2.0 ** (1.0 / 3.0)
    assert res.feasible
    assert 0.0 <= x_star - res.x[0] < _last_step(res) * 3.0
    assert res.constraint_evaluations < res.evaluations  # the lazy rule skipped some


def test_constrained_2d_optimum_on_boundary_with_interior_coordinate() -> None:
    # min (x1 - 2)^2 + (x2 - 1)^2 s.t. x1^3 <= 1: x* = (1, 1), x1 on the constraint boundary.
    res = pattern_search(
        lambda x: (x[0] - 2.0) ** 2 + (x[1] - 1.0) ** 2,
        [0.0, 0.0],
        [-2.0, -2.0],
        [3.0, 3.0],
        constraints=lambda x: [x[0] ** 3 - 1.0],
    )
    h = _last_step(res) * 5.0
    assert res.feasible
    assert 0.0 <= 1.0 - res.x[0] < h
    assert abs(res.x[1] - 1.0) <= 0.5 * h


def test_separable_nonlinear_constraints_closed_form() -> None:
    res = pattern_search(
        lambda x: -(x[0] + x[1]),
        [0.0, 0.0],
        [-1.0, -1.0],
        [2.0, 2.0],
        constraints=lambda x: [x[0] ** 3 - 2.0, np.exp(x[1]) - 3.0],
    )
    h = _last_step(res) * 3.0
    assert_allclose(res.x, [2.0 ** (1 / 3), np.log(3.0)], rtol=0, atol=h)
    assert np.all(res.x <= [2.0 ** (1 / 3), np.log(3.0)])


def test_curved_boundary_result_is_feasible_and_never_better_than_optimum() -> None:
    # min x1 + x2 on the unit disc: optimum -sqrt(2). Coordinate GPS may stall on the curved
    # boundary (documented), but it must never return an infeasible or too-good point.
    res = pattern_search(
        lambda x: x[0] + x[1],
        [0.0, 0.0],
        [-2.0, -2.0],
        [2.0, 2.0],
        constraints=lambda x: x @ x - 1.0,
    )
    assert res.feasible and res.x @ res.x <= 1.0
    assert res.f >= -np.sqrt(2.0)


def test_phase_one_reaches_a_feasible_island_from_an_infeasible_start() -> None:
    # feasible set [3, 4]; minimise x: x* = 3, approached from inside the island.
    res = pattern_search(
        lambda x: x[0], [0.5], [0.0], [10.0], constraints=lambda x: max(3.0 - x[0], x[0] - 4.0)
    )
    assert res.feasible
    assert 0.0 <= res.x[0] - 3.0 < _last_step(res) * 10.0
    assert res.history.violation[0] > 0.0 and res.history.violation[-1] == 0.0


def test_infeasible_problem_reports_least_violation_not_an_optimum() -> None:
    res = pattern_search(
        lambda x: -x[0], [0.0], [-5.0], [5.0], constraints=lambda x: 1.0 + (x[0] - 2.0) ** 2
    )
    assert not res.feasible
    h = _last_step(res) * 10.0
    assert 1.0 <= res.violation <= 1.0 + h**2
    assert abs(res.x[0] - 2.0) <= h


def test_nan_objective_counts_as_infinite() -> None:
    res = pattern_search(lambda x: np.nan if x[0] > 0.5 else -x[0], [0.0], [0.0], [1.0])
    assert res.x[0] <= 0.5 and np.isfinite(res.f)


def test_budgets_stop_the_search() -> None:
    f: Callable[[Vec], float] = lambda x: float(np.sum(x**2))  # noqa: E731
    res = pattern_search(
        f, [0.7, 0.7], [-1, -1], [1, 1], options=PatternSearchOptions(max_evaluations=5)
    )
    assert res.stop_reason is StopReason.MAX_EVALUATIONS and res.evaluations == 5
    res = pattern_search(
        f, [0.7, 0.7], [-1, -1], [1, 1], options=PatternSearchOptions(max_iterations=3)
    )
    assert res.stop_reason is StopReason.MAX_ITERATIONS and res.iterations == 3
    assert res.history.x.shape == (4, 2)


def _naive_gps(
    f: Callable[[Vec], float], g: Callable[[Vec], float], x0: float, lo: float, hi: float
) -> list[float]:
    """1-D GPS written plainly: every poll point gets f and g, no cache; returns incumbents."""
    z, delta, order = (x0 - lo) / (hi - lo), 0.25, [1.0, -1.0]

    def value(zz: float) -> tuple[float, float]:
        x = np.array([lo + zz * (hi - lo)])
        return f(x), max(0.0, g(x))

    fz, hz = value(z)
    out = [lo + z * (hi - lo)]
    while delta >= MESH_RTOL:
        moved = False
        for sgn in list(order):
            t = min(max(z + sgn * delta, 0.0), 1.0)
            if t == z:
                continue
            ft, ht = value(t)
            better = (
                (ft < fz)
                if (ht == 0 and hz == 0)
                else (ht == 0 if (ht == 0 or hz == 0) else ht < hz)
            )
            if better:
                z, fz, hz, moved = t, ft, ht, True
                order.remove(sgn)
                order.insert(0, sgn)
                break
        delta = min(2 * delta, 1.0) if moved else delta / 2
        out.append(lo + z * (hi - lo))
    return out


def test_matches_naive_reference_iteration_by_iteration() -> None:
    def f(x: Vec) -> float:
        return float(np.cos(3 * x[0]) + 0.1 * x[0] ** 2)

    def g(x: Vec) -> float:
        return float(np.sin(2 * x[0]) - 0.5)

    res = pattern_search(f, [1.3], [-2.0], [4.0], constraints=g)
    ref = _naive_gps(f, g, 1.3, -2.0, 4.0)
    assert_allclose(res.history.x[:, 0], ref, rtol=0, atol=1e-15)


@settings(max_examples=40, deadline=None)
@given(
    c=st.lists(st.floats(-3, 3), min_size=1, max_size=4),
    seed=st.integers(0, 2**32 - 1),
)
def test_separable_quadratic_converges_or_hits_bound(c: list[float], seed: int) -> None:
    rng = np.random.default_rng(seed)
    cc = np.array(c)
    a = rng.uniform(0.5, 5.0, cc.size)
    x0 = rng.uniform(-1.0, 1.0, cc.size)
    res = pattern_search(
        lambda x: float(a @ (x - cc) ** 2), x0, -np.ones(cc.size), np.ones(cc.size)
    )
    h = _last_step(res) * 2.0
    target = np.clip(cc, -1.0, 1.0)
    inside = np.abs(cc) < 1.0 - h
    assert np.all(np.abs(res.x - target)[inside] <= 0.5 * h)
    outside = np.abs(cc) > 1.0
    assert np.all(res.x[outside] == target[outside])


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        ({"lower": [0.0], "upper": [0.0], "x0": [0.0]}, "upper[0]"),
        ({"lower": [0.0], "upper": [1.0], "x0": [2.0]}, "x0[0]"),
        ({"lower": [0.0, 0.0], "upper": [1.0], "x0": [0.5]}, "shapes"),
        ({"lower": [np.nan], "upper": [1.0], "x0": [0.5]}, "lower[0]"),
    ],
)
def test_bad_box_is_invalid_input(kwargs: dict[str, list[float]], word: str) -> None:
    with pytest.raises(InvalidInputError, match=word.replace("[", r"\[").replace("]", r"\]")):
        pattern_search(lambda x: 0.0, **kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "kwargs",
    [
        {"contraction": 1.0},
        {"expansion": 0.5},
        {"mesh_tolerance": 0.5},
        {"initial_mesh": 2.0},
        {"max_evaluations": 0},
    ],
)
def test_bad_options_are_invalid_input(kwargs: dict[str, float]) -> None:
    with pytest.raises(InvalidInputError, match="PatternSearchOptions"):
        PatternSearchOptions(**kwargs)  # type: ignore[arg-type]
