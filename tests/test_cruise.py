"""Cruise-phase bounds: Bernstein bounds hold on every interval (dense sampling as the oracle),
range unions match a naive set union, and a trial that skips cruise samples reports exactly the
binding constraint of checking every sample (the exhaustive trial as the oracle)."""

from __future__ import annotations

from math import comb

import numpy as np
import pytest
from numpy.polynomial import polynomial as npoly

from nurbsplan.optimize.cruise import (
    SKIP_MARGIN,
    _ranges_to_index,
    bernstein_coefficients,
)
from nurbsplan.optimize.feasibility import FeedrateProblem
from nurbsplan.optimize.path_table import PathDerivatives, tabulate_path
from nurbsplan.robot.model import kr16_2_limits

LIMITS = kr16_2_limits()
LENGTH = 0.6
AMP = np.array([0.3, 0.2, 0.25, 0.5, 0.2, 0.4])  # rad
WAVE = np.array([20.0, 14.0, 9.0, 25.0, 6.0, 31.0])  # rad/m
PHASE = np.array([0.3, 1.2, -0.4, 2.0, 0.1, -1.3])
OFFSET = np.array([0.0, -1.0, 0.5, 0.0, 2.0, 0.0])  # A5 comes within 3 % of its +130 deg stop


def _waves(s: np.ndarray, side: np.ndarray | None = None) -> PathDerivatives:
    x = np.asarray(s)[:, None] * WAVE + PHASE
    return (
        OFFSET + AMP * np.sin(x),
        AMP * WAVE * np.cos(x),
        -AMP * WAVE**2 * np.sin(x),
        -AMP * WAVE**3 * np.cos(x),
    )


@pytest.fixture(scope="module")
def problem() -> FeedrateProblem:
    return FeedrateProblem(tabulate_path(_waves, LENGTH, nodes=129, rtol=1e-9), LIMITS)


def test_bernstein_form_reproduces_the_polynomial() -> None:
    # identity: sum_i b_i C(n, i) tau^i (1 - tau)^(n - i) == sum_j a_j tau^j
    rng = np.random.default_rng(11)
    power = rng.standard_normal((8, 5))
    b = bernstein_coefficients(power)
    tau = rng.uniform(0.0, 1.0, 50)
    n = power.shape[0] - 1
    bern = np.array([comb(n, i) * tau**i * (1 - tau) ** (n - i) for i in range(n + 1)])
    want = npoly.polyval(tau, power).T  # (50, 5)
    np.testing.assert_allclose(bern.T @ b, want, rtol=0, atol=1e-12)  # round-off of degree 7


def test_interval_bounds_contain_every_sampled_value(problem: FeedrateProblem) -> None:
    table, bounds = problem.table, problem.bounds
    assert bounds is not None
    # 40 points in every interval, both ends included
    tau = np.linspace(0.0, 1.0, 40)
    s = (table.left[:, None] + tau * table.width[:, None]).ravel()
    q, q1, q2, q3 = table.evaluate(s)
    rows = table.left.size
    mid = 0.5 * (LIMITS.lower + LIMITS.upper)
    half = 0.5 * (LIMITS.upper - LIMITS.lower)
    sampled = [
        np.max((np.abs(q - mid) / half).reshape(rows, 40, 6), axis=(1, 2)),
        np.max((np.abs(q1) / LIMITS.velocity).reshape(rows, 40, 6), axis=(1, 2)),
        np.max((np.abs(q2) / LIMITS.acceleration).reshape(rows, 40, 6), axis=(1, 2)),
        np.max((np.abs(q3) / LIMITS.jerk).reshape(rows, 40, 6), axis=(1, 2)),
    ]
    got = [bounds.position, *bounds.derivative]
    for k in range(4):
        slack = 1e-12 * np.max(sampled[k])  # round-off of the Bernstein sums
        assert np.all(got[k] >= sampled[k] - slack)
        # and tight: the Bernstein bound of a short piece is within O(h^2) of its maximum
        assert np.all(got[k] <= 1.05 * sampled[k] + 1e-9)
    # the finite differences see the degree-7 piece of q: its derivatives are covered too
    c7 = table.coefficients[0]
    scale = (LIMITS.velocity, LIMITS.acceleration, LIMITS.jerk)
    for k in range(1, 4):
        values = npoly.polyval(tau, npoly.polyder(c7, k, axis=0))  # (m - 1, 6, 40) per tau^k
        ratio = np.abs(values) / table.width[:, None, None] ** k / scale[k - 1][None, :, None]
        assert np.all(bounds.derivative[k - 1] >= np.max(ratio, axis=(1, 2)) * (1 - 1e-12))


def test_range_union_matches_a_naive_set_union() -> None:
    rng = np.random.default_rng(5)
    for _ in range(50):
        lo = rng.integers(-20, 200, 12)
        hi = lo + rng.integers(-3, 30, 12)
        start, stop = int(rng.integers(0, 50)), int(rng.integers(60, 220))
        want = sorted({k for a, b in zip(lo, hi, strict=True) for k in range(a, b)
                       if start <= k < stop})  # fmt: skip
        got = _ranges_to_index(lo.astype(np.intp), hi.astype(np.intp), start, stop)
        assert got.tolist() == want


def _cruise_time(problem: FeedrateProblem, f: float, a: float, j: float) -> tuple[float, float]:
    p = problem.profile(f, a, j)
    return float(p.t[3]), float(p.t[4])


def test_skipping_cruise_samples_gives_the_exhaustive_binding(problem: FeedrateProblem) -> None:
    rng = np.random.default_rng(2026)
    skipped = in_cruise = position = 0
    for _ in range(40):
        f = float(np.exp(rng.uniform(np.log(0.01), np.log(0.3))))
        a = float(np.exp(rng.uniform(np.log(0.05), np.log(3.0))))
        j = float(np.exp(rng.uniform(np.log(0.5), np.log(50.0))))
        fast = problem.evaluate(f, a, j)
        full = problem.evaluate(f, a, j, exhaustive=True)
        # exact: same samples, same arithmetic, so the same float and the same sample
        assert fast.binding == full.binding
        assert fast.samples == full.samples == full.checked
        assert fast.checked <= fast.samples
        # every per-joint entry is a sample value: never above the exhaustive one, and equal
        # wherever it could bind
        assert np.all(fast.ratios <= full.ratios)
        close = full.ratios >= full.binding.ratio - SKIP_MARGIN
        np.testing.assert_array_equal(fast.ratios[close], full.ratios[close])
        skipped += fast.checked < fast.samples // 4
        t3, t4 = _cruise_time(problem, f, a, j)
        in_cruise += t3 < fast.binding.t < t4 and fast.checked < fast.samples
        position += fast.binding.quantity == "position"
    # the cases exercised: much skipped, binding inside a checked cruise block, position binding
    assert skipped >= 10 and in_cruise >= 5 and position >= 1


def test_fast_trial_at_low_feedrate_checks_a_few_samples(problem: FeedrateProblem) -> None:
    fast = problem.evaluate(0.003, 0.5, 1.0)
    full = problem.evaluate(0.003, 0.5, 1.0, exhaustive=True)
    assert fast.binding == full.binding
    assert fast.samples > 190_000 and fast.checked < fast.samples / 50
