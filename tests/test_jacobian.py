"""Jacobian and its derivatives: oracles are Pinocchio (WORLD Jacobian, its time variation),
a finite-difference second derivative of Pinocchio's twist along a polynomial joint motion, and
numpy's dense solve."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.testing import assert_allclose

from nurbsplan.robot.jacobian import (
    drift_terms,
    joint_screws,
    rates_along,
    solve_twist,
    spatial_jacobian,
)
from nurbsplan.robot.model import kr16_2, pinocchio_model
from nurbsplan.robot.opw import opw_forward

ROBOT = kr16_2()
MODEL = pinocchio_model(ROBOT)
FRAME = MODEL.getFrameId("tool0")
RNG = np.random.default_rng(11)
Q = RNG.uniform(ROBOT.limits.lower, ROBOT.limits.upper, (40, 6))
QD = RNG.normal(size=(40, 6))
QDD = RNG.normal(size=(40, 6))
QDDD = RNG.normal(size=(40, 6))


def _pin_twist(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    data = MODEL.createData()
    pin.computeJointJacobians(MODEL, data, q)
    pin.updateFramePlacements(MODEL, data)
    return pin.getFrameJacobian(MODEL, data, FRAME, pin.WORLD) @ qd


def test_flange_of_the_screws_is_the_opw_forward_kinematics() -> None:
    assert_allclose(joint_screws(ROBOT.opw, Q).flange, opw_forward(ROBOT.opw, Q), atol=1e-15)


def test_spatial_jacobian_equals_pinocchio_world_jacobian() -> None:
    jac = spatial_jacobian(joint_screws(ROBOT.opw, Q))
    data = MODEL.createData()
    for k in range(len(Q)):
        pin.computeJointJacobians(MODEL, data, Q[k])
        pin.updateFramePlacements(MODEL, data)
        ref = pin.getFrameJacobian(MODEL, data, FRAME, pin.WORLD)
        assert_allclose(jac[k], ref, rtol=0, atol=1e-14)  # same closed form, round-off


def test_first_drift_term_equals_pinocchio_jacobian_time_variation() -> None:
    first, second = drift_terms(joint_screws(ROBOT.opw, Q), QD)
    assert np.all(second == 0.0)
    data = MODEL.createData()
    for k in range(len(Q)):
        pin.computeJointJacobiansTimeVariation(MODEL, data, Q[k], QD[k])
        pin.updateFramePlacements(MODEL, data)
        ref = pin.getFrameJacobianTimeVariation(MODEL, data, FRAME, pin.WORLD) @ QD[k]
        assert_allclose(first[k], ref, rtol=0, atol=1e-13)


def test_second_derivative_of_the_twist_matches_finite_differences_of_pinocchio() -> None:
    """d2V/dt2 = J qddd + 2 Jd qdd + Jdd qd along q(t) = q + qd t + qdd t^2/2 + qddd t^3/6.

    Oracle: the 5-point second difference of Pinocchio's twist, truncation h^4/90 |V^(6)|
    (|V^(6)| ~ 1e3 for these unit rates: ~1e-11 at h = 1e-3) plus round-off 16 eps |V| / (3 h^2)
    (~1e-9 for |V| ~ 1e0..1e1); 1e-7 absolute covers both with margin.
    """
    screws = joint_screws(ROBOT.opw, Q)
    jac = spatial_jacobian(screws)
    _, second = drift_terms(screws, QD, QDD)
    h = 1e-3
    for k in range(0, len(Q), 4):
        def twist(t: float, k: int = k) -> np.ndarray:
            q = Q[k] + QD[k] * t + QDD[k] * t**2 / 2 + QDDD[k] * t**3 / 6
            qd = QD[k] + QDD[k] * t + QDDD[k] * t**2 / 2
            return _pin_twist(q, qd)

        fd = (-twist(2 * h) + 16 * twist(h) - 30 * twist(0) + 16 * twist(-h) - twist(-2 * h))
        fd /= 12 * h * h
        assert_allclose(jac[k] @ QDDD[k] + second[k], fd, rtol=0, atol=1e-7)


def test_solve_twist_equals_dense_solve() -> None:
    screws = joint_screws(ROBOT.opw, Q)
    jac = spatial_jacobian(screws)
    rhs = RNG.normal(size=(len(Q), 6))
    ours = solve_twist(screws, rhs)
    ref = np.linalg.solve(jac, rhs[..., None])[..., 0]
    cond = np.linalg.cond(jac)
    # Backward-stable solves agree to ~ cond * eps * |x|.
    bound = 1e2 * cond[:, None] * np.finfo(float).eps * np.abs(ref).max(axis=1, keepdims=True)
    assert np.all(np.abs(ours - ref) <= bound)


def test_rates_along_inverts_the_forward_relations() -> None:
    """Build V, V', V'' from known (qd, qdd, qddd) and recover them."""
    screws = joint_screws(ROBOT.opw, Q)
    jac = spatial_jacobian(screws)
    first, second = drift_terms(screws, QD, QDD)
    twist = np.einsum("nij,nj->ni", jac, QD)
    twist_1 = np.einsum("nij,nj->ni", jac, QDD) + first
    twist_2 = np.einsum("nij,nj->ni", jac, QDDD) + second
    q1, q2, q3 = rates_along(screws, twist, twist_1, twist_2)
    cond = np.linalg.cond(jac)[:, None]
    eps = np.finfo(float).eps
    # q' is one backward-stable solve: error ~ cond eps. q'' and q''' solve again with a
    # right-hand side built from the previous (perturbed) rates times screw rates of order 10,
    # so their error grows like cond^2 eps (observed up to ~1e-9 at cond ~ 240).
    assert np.all(np.abs(q1 - QD) <= 1e2 * cond * eps)
    for got, want in ((q2, QDD), (q3, QDDD)):
        assert np.all(np.abs(got - want) <= 1e2 * cond**2 * eps * (1.0 + np.abs(want)))
