"""Tests of nurbsplan.dynamics.rigid_body: Pinocchio's algorithms against each other and
against a naive Jacobian-based oracle written without Pinocchio (tests/_dynamics_oracle.py)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from _dynamics_oracle import gravity as naive_gravity
from _dynamics_oracle import mass_matrix as naive_mass_matrix
from _dynamics_oracle import read_chain, scaled, with_point_payload
from nurbsplan.dynamics import (
    DynamicsModel,
    JointFriction,
    Payload,
    dynamics,
    forward_dynamics,
    gravity_torque,
    inverse_dynamics,
    kinetic_energy,
    mass_matrix,
    nonlinear_effects,
    potential_energy,
)
from nurbsplan.dynamics.model import default_urdf_path
from nurbsplan.errors import InvalidInputError

# Identities between algorithms hold to round-off: |M| ~ 1e2 kg m^2, |g| ~ 1e3 N m, so 1e-9
# relative (about 1e6 ulp) leaves room for the different summation orders and nothing else.
IDENTITY_RTOL = 1e-9
IDENTITY_ATOL = 1e-9

RNG = np.random.default_rng(20240611)
LOW = np.radians([-185, -155, -130, -350, -130, -350])
HIGH = np.radians([185, 35, 154, 350, 130, 350])


def random_states(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    q = RNG.uniform(LOW, HIGH, size=(n, 6))
    qd = RNG.uniform(-2.0, 2.0, size=(n, 6))
    qdd = RNG.uniform(-5.0, 5.0, size=(n, 6))
    return q, qd, qdd


def path_through_workspace(n: int = 50) -> np.ndarray:
    s = np.linspace(0.0, 1.0, n)[:, None]
    return LOW * 0.9 * (1 - s) + HIGH * 0.9 * s


def test_mass_matrix_symmetric_positive_definite_along_a_path() -> None:
    dyn = dynamics()
    m = mass_matrix(dyn, path_through_workspace())
    assert_allclose(m, np.swapaxes(m, 1, 2), rtol=0, atol=0)  # symmetrised exactly
    eig = np.linalg.eigvalsh(m)
    # The smallest eigenvalue is the wrist roll's ~1e-2 kg m^2; far above round-off.
    assert eig.min() > 1e-3


def test_rnea_equals_m_qdd_plus_n() -> None:
    dyn = dynamics()
    q, qd, qdd = random_states(40)
    lhs = inverse_dynamics(dyn, q, qd, qdd)
    rhs = np.einsum("nij,nj->ni", mass_matrix(dyn, q), qdd) + nonlinear_effects(dyn, q, qd)
    assert_allclose(lhs, rhs, rtol=IDENTITY_RTOL, atol=IDENTITY_ATOL)


def test_aba_inverts_rnea_with_friction() -> None:
    friction = JointFriction(np.full(6, 3.0), np.full(6, 5.0), velocity_scale=0.1)
    dyn = dynamics(DynamicsModel(friction=friction))
    q, qd, qdd = random_states(40)
    tau = inverse_dynamics(dyn, q, qd, qdd)
    assert_allclose(forward_dynamics(dyn, q, qd, tau), qdd, rtol=IDENTITY_RTOL, atol=1e-8)


def test_gravity_holds_the_robot_at_rest() -> None:
    dyn = dynamics()
    q, _, _ = random_states(40)
    g = gravity_torque(dyn, q)
    assert_allclose(nonlinear_effects(dyn, q, np.zeros_like(q)), g, rtol=1e-12, atol=1e-10)
    # tau = g(q) at rest: zero acceleration (ABA), to round-off of |M^-1| |g| ~ 1e2 * 1e-13.
    assert_allclose(forward_dynamics(dyn, q, np.zeros_like(q), g), 0.0, atol=1e-10)


@pytest.mark.parametrize(
    "spec_kwargs",
    [
        {},
        {"mass_scale": [1.2, 0.8, 1.1, 0.9, 1.3, 0.7]},
        {"payload": Payload.point_mass(10.0, (0.02, -0.01, 0.12))},
    ],
    ids=["nominal", "scaled", "payload"],
)
def test_mass_matrix_and_gravity_match_the_naive_oracle(spec_kwargs: dict) -> None:
    chain = read_chain(str(default_urdf_path()))
    if "mass_scale" in spec_kwargs:
        chain = scaled(chain, np.array(spec_kwargs["mass_scale"]))
    if "payload" in spec_kwargs:
        p = spec_kwargs["payload"]
        chain = with_point_payload(chain, p.mass, p.com_in_flange)
    dyn = dynamics(DynamicsModel(**spec_kwargs))
    q, _, _ = random_states(20)
    m = mass_matrix(dyn, q)
    g = gravity_torque(dyn, q)
    for k in range(q.shape[0]):
        assert_allclose(m[k], naive_mass_matrix(chain, q[k]), rtol=1e-10, atol=1e-10)
        assert_allclose(g[k], naive_gravity(chain, q[k]), rtol=1e-10, atol=1e-9)


def test_payload_inertia_about_its_com_enters_the_wrist() -> None:
    # A payload with rotational inertia J about the flange z axis (= link 6's roll axis, through
    # the COM) raises M[5, 5] by exactly J and moves no torque at rest.
    inertia = np.diag([0.0, 0.0, 0.25])
    base = dynamics()
    loaded = dynamics(DynamicsModel(payload=Payload(0.0, (0, 0, 0), inertia)))
    q, _, _ = random_states(5)
    diff = mass_matrix(loaded, q) - mass_matrix(base, q)
    assert_allclose(diff[:, 5, 5], 0.25, rtol=1e-12)


def test_energies_are_consistent() -> None:
    dyn = dynamics()
    q, qd, _ = random_states(10)
    ke = kinetic_energy(dyn, q, qd)
    assert_allclose(ke, 0.5 * np.einsum("ni,nij,nj->n", qd, mass_matrix(dyn, q), qd))
    # dV/dq = g(q), by central differences (step 1e-6 rad: truncation ~1e-12 relative).
    h = 1e-6
    for k in range(3):
        grad = np.array(
            [
                potential_energy(dyn, q[k] + h * e) - potential_energy(dyn, q[k] - h * e)
                for e in np.eye(6)
            ]
        ) / (2 * h)
        assert_allclose(grad, gravity_torque(dyn, q[k]), rtol=1e-7, atol=1e-6)


def test_single_sample_shapes() -> None:
    dyn = dynamics()
    q, qd, qdd = (a[0] for a in random_states(1))
    assert mass_matrix(dyn, q).shape == (6, 6)
    assert nonlinear_effects(dyn, q, qd).shape == (6,)
    assert inverse_dynamics(dyn, q, qd, qdd).shape == (6,)
    assert np.shape(kinetic_energy(dyn, q, qd)) == ()


def test_bad_inputs_name_the_field() -> None:
    dyn = dynamics()
    with pytest.raises(InvalidInputError, match="q has shape"):
        mass_matrix(dyn, np.zeros(5))
    with pytest.raises(InvalidInputError, match="qd"):
        nonlinear_effects(dyn, np.zeros((3, 6)), np.zeros((2, 6)))
    with pytest.raises(InvalidInputError, match=r"tau\[1\]"):
        forward_dynamics(dyn, np.zeros((2, 6)), np.zeros((2, 6)), [[0] * 6, [np.nan] * 6])
    with pytest.raises(InvalidInputError, match="DynamicsModel"):
        dynamics("kr16")  # type: ignore[arg-type]


def test_inertia_ratios_of_a_uniformly_scaled_plant() -> None:
    from nurbsplan.dynamics import inertia_ratios

    q, _, _ = random_states(4)
    ratios = inertia_ratios(dynamics(), dynamics(DynamicsModel().scaled(1.25)), q)
    assert_allclose(ratios, 0.8, rtol=1e-10)
    # A payload only adds inertia: every ratio <= 1, and some < 1.
    loaded = inertia_ratios(dynamics(), dynamics(DynamicsModel(payload=Payload.point_mass(5.0))), q)
    assert np.all(loaded <= 1 + 1e-12) and loaded.min() < 0.9
