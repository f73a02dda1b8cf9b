"""Tests of nurbsplan.dynamics.simulate: the closed loop against identities and analytic limits.

Oracles: energy balance computed by the naive (Pinocchio-free) oracle; an independent integrator
(scipy DOP853) replaying the same zero-order-hold torques; the analytic error dynamics of Eq. 3;
the static error of a PD law under an unmodelled load.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

from _dynamics_oracle import energy, read_chain
from nurbsplan.dynamics import (
    DynamicsModel,
    JointFriction,
    Payload,
    PidGains,
    SimulationOptions,
    dynamics,
    forward_dynamics,
    gravity_torque,
    mass_matrix,
    simulate,
)
from nurbsplan.dynamics.model import default_urdf_path
from nurbsplan.errors import InvalidInputError

# The paper scenario's start pose: flange at (0.8, 0, 0.8) m pointing down (shared/kr16-2.md).
Q_PAPER = np.radians([0.0, -90.0714404, 123.360944, 0.0, 56.7104963, -180.0])
SWING = np.radians([5.0, 4.0, -4.0, 6.0, 5.0, 8.0])
NO_OFFSET = SimulationOptions(initial_offset=(0.0, 0.0, 0.0))


@dataclass(frozen=True)
class Motion:
    """q(t) = q0 + dq sin^2(pi t / D): starts and ends at rest at q0; exact derivatives."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    period: float


def motion(duration: float, period: float, dq: np.ndarray = SWING, q0: np.ndarray = Q_PAPER):
    n = int(np.ceil(duration / period - 1e-9)) + 1
    t = np.arange(n) * period
    w = np.pi / duration
    s = np.sin(w * t)[:, None]
    c = np.cos(w * t)[:, None]
    return Motion(t, q0 + dq * s**2, dq * 2 * w * s * c, dq * 2 * w**2 * (c**2 - s**2), period)


def test_gravity_torque_holds_a_pose() -> None:
    hold = motion(0.5, 1e-3, dq=np.zeros(6))
    result = simulate(hold, options=NO_OFFSET)
    assert_allclose(result.q, hold.q, rtol=0, atol=1e-13)
    assert_allclose(result.qd, 0.0, atol=1e-12)
    assert_allclose(result.tau, gravity_torque(dynamics(), hold.q), rtol=1e-12, atol=1e-10)


def test_energy_balance_of_the_frictionless_plant() -> None:
    # Within a period the torque is constant, so the work done is exactly tau_k . (q_k+1 - q_k)
    # and E_k+1 - E_k must equal it; E by the naive oracle (no Pinocchio). |E| ~ 2e3 J, RK4 with
    # 1 ms steps conserves it to ~1e-12 J: 1e-10 J leaves a factor 100.
    result = simulate(motion(0.4, 1e-3))
    chain = read_chain(str(default_urdf_path()))
    e = np.array([energy(chain, q, qd) for q, qd in zip(result.q, result.qd, strict=True)])
    work = np.einsum("ni,ni->n", result.tau[:-1], np.diff(result.q, axis=0))
    assert np.abs(work).max() > 0.01  # the test moves the arm (27 mJ per step at the peak)
    assert_allclose(np.diff(e), work, rtol=0, atol=1e-10)


def test_friction_dissipates() -> None:
    friction = JointFriction(np.full(6, 2.0), np.full(6, 3.0), velocity_scale=0.5)
    result = simulate(motion(0.3, 1e-3), plant=DynamicsModel(friction=friction))
    chain = read_chain(str(default_urdf_path()))
    e = np.array([energy(chain, q, qd) for q, qd in zip(result.q, result.qd, strict=True)])
    work = np.einsum("ni,ni->n", result.tau[:-1], np.diff(result.q, axis=0))
    moving = np.abs(result.qd[1:]).max(axis=1) > 1e-3
    assert np.all((np.diff(e) - work)[moving] < 0)


def test_rk4_matches_an_independent_integrator() -> None:
    # Replay the recorded ZOH torques through scipy's DOP853 (rtol 1e-12) on the first 200 periods.
    result = simulate(motion(1.0, 1e-3))
    plant = dynamics()
    x = np.concatenate([result.q[0], result.qd[0]])
    worst = 0.0
    for k in range(200):
        def rhs(_t: float, y: np.ndarray, k: int = k) -> np.ndarray:
            return np.concatenate([y[6:], forward_dynamics(plant, y[:6], y[6:], result.tau[k])])

        x = solve_ivp(rhs, (0, 1e-3), x, method="DOP853", rtol=1e-12, atol=1e-14).y[:, -1]
        worst = max(worst, np.abs(x[:6] - result.q[k + 1]).max())
        x = np.concatenate([result.q[k + 1], result.qd[k + 1]])  # per-step (local) error
    # Measured ~1e-15 rad per 1 ms step (RK4 local error h^5 * |d^5 q| is tiny here).
    assert worst < 1e-12


def test_tracking_error_vanishes_with_the_sample_period() -> None:
    # Perfect model, no offset: the only error source is the zero-order hold, O(T).
    errors = []
    for period in (2e-3, 1e-3, 5e-4, 2.5e-4):
        errors.append(simulate(motion(1.5, period), options=NO_OFFSET).max_cartesian_error)
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert_allclose(ratios, 2.0, rtol=0.05)  # first order in T
    assert errors[-1] < errors[0] / 7  # 8x smaller from 2 ms to 0.25 ms


def test_offset_start_and_its_decay_follow_eq3() -> None:
    offset = np.array([1e-4, 0.0, 0.0])
    hold = motion(3.0, 1e-3, dq=np.zeros(6))
    result = simulate(hold, options=SimulationOptions(initial_offset=offset))
    assert_allclose(result.tcp[0] - result.tcp_desired[0], offset, atol=1e-13)
    assert result.orientation_error[0] < 1e-12
    # e(t) = e(0) r(t) per joint, r the ideal response; discretisation at T = 1 ms and the
    # small nonlinearity of a 0.1 mm move leave ~2e-3 of e(0) (0.19 % measured).
    e0 = result.joint_error[0]
    ideal = np.outer(PidGains().error_response(result.t), e0)
    assert np.abs(result.joint_error - ideal).max() < 5e-3 * np.abs(e0).max()
    assert_allclose(result.transient_end, PidGains().transient_duration())
    assert simulate(hold, options=NO_OFFSET).transient_end == 0.0


def test_substeps_converge() -> None:
    one = simulate(motion(0.5, 2e-3))
    four = simulate(motion(0.5, 2e-3), options=SimulationOptions(substeps=4))
    # Global RK4 error of the 2 ms step over 0.5 s: measured 1.2e-10 rad (the 0.5 ms step is
    # 256x more accurate); 1e-9 rad is 1 nm at a 1 m lever.
    assert_allclose(one.q, four.q, rtol=0, atol=1e-9)


def test_pd_static_error_under_an_unmodelled_payload() -> None:
    # Holding a pose with ki = 0, the controller's torque M_c kp e + g_c(q) must balance the
    # plant's g_p(q): e = kp^-1 M_c(q)^-1 (g_p(q) - g_c(q)) at the settled q.
    payload = Payload.point_mass(10.0, (0.0, 0.0, 0.1))
    plant = DynamicsModel(payload=payload)
    gains = PidGains(kp=100.0, kv=20.0, ki=0.0)
    hold = motion(8.0, 4e-3, dq=np.zeros(6))
    options = SimulationOptions(gains, initial_offset=(0, 0, 0))
    result = simulate(hold, plant, DynamicsModel(), options)
    q_end = result.q[-1]
    ctrl = dynamics()
    load = gravity_torque(dynamics(plant), q_end) - gravity_torque(ctrl, q_end)
    expected = np.linalg.solve(mass_matrix(ctrl, q_end), load) / gains.kp
    assert_allclose(result.joint_error[-1], expected, rtol=1e-6, atol=1e-9)
    assert np.abs(expected).max() > 1e-3  # the load is felt
    # With the integral term the same load leaves no static error.
    pid = simulate(hold, plant, DynamicsModel(), SimulationOptions(initial_offset=(0, 0, 0)))
    assert np.abs(pid.joint_error[-1]).max() < 1e-2 * np.abs(expected).max()


def test_holding_integral_starts_a_mismatched_plant_in_equilibrium() -> None:
    # "hold": k_i M_c z_0 = g_p - g_c, so tau_0 = g_p(q_0) and a plant at rest stays at rest.
    plant = DynamicsModel().scaled(1.2).with_payload(Payload.point_mass(10.0, (0, 0, 0.1)))
    hold = motion(0.5, 1e-3, dq=np.zeros(6))
    held = simulate(hold, plant, DynamicsModel(), NO_OFFSET)
    assert_allclose(held.q, hold.q, rtol=0, atol=1e-12)
    assert_allclose(held.tau[0], gravity_torque(dynamics(plant), Q_PAPER), rtol=1e-12, atol=1e-10)
    zero = SimulationOptions(initial_offset=(0, 0, 0), initial_integral="zero")
    sagging = simulate(hold, plant, DynamicsModel(), zero)
    assert sagging.max_cartesian_error > 1e-3  # > 1 mm: the arm sags before z catches up
    with pytest.raises(InvalidInputError, match="initial_integral"):
        SimulationOptions(initial_integral="warm")


@pytest.mark.parametrize(("alpha", "stable"), [(0.4, True), (0.15, False)])
def test_inertia_ratio_threshold_predicts_stability(alpha: float, stable: bool) -> None:
    # Plant 1/alpha times heavier than the controller believes: Routh says Eq. 3 with the
    # paper's gains is stable iff alpha > ki / (kv kp) = 0.25 (controller module docstring).
    # The scaled gravity's gradient adds a stiffness mismatch, so the stable case settles to
    # a small static error rather than to zero: compare the error's growth from one second to
    # the next (measured x0.95 at alpha = 0.4, x5.2 at alpha = 0.15).
    hold = motion(4.0, 2e-3, dq=np.zeros(6))
    options = SimulationOptions(initial_offset=(1e-4, 0.0, 0.0), substeps=2)
    result = simulate(hold, DynamicsModel().scaled(1.0 / alpha), DynamicsModel(), options)
    third = np.abs(result.joint_error[(result.t >= 2.0) & (result.t < 3.0)]).max()
    fourth = np.abs(result.joint_error[result.t >= 3.0]).max()
    assert (fourth <= third) if stable else (fourth > 3.0 * third)


def test_uniform_inertial_scaling_of_plant_and_controller_changes_nothing() -> None:
    # M, N and g all scale with the inertials; Eq. 3's torque scales with them and ABA divides
    # the factor out again: the motion is identical to round-off. (So with a perfect model the
    # estimated KR 16-2 inertials matter only through their distribution over the links.)
    moving = motion(0.5, 1e-3)
    nominal = simulate(moving)
    scaled = DynamicsModel().scaled(2.5)
    other = simulate(moving, scaled, scaled)
    assert_allclose(other.q, nominal.q, rtol=0, atol=1e-13)
    assert_allclose(other.tau, 2.5 * nominal.tau, rtol=1e-12, atol=1e-9)


def test_model_mismatch_degrades_tracking() -> None:
    moving = motion(1.5, 1e-3)
    perfect = simulate(moving, options=NO_OFFSET).max_cartesian_error
    heavy = simulate(moving, DynamicsModel().scaled(1.2), DynamicsModel(), NO_OFFSET)
    light = simulate(moving, DynamicsModel().scaled(0.8), DynamicsModel(), NO_OFFSET)
    assert heavy.max_cartesian_error > 3 * perfect
    assert light.max_cartesian_error > 3 * perfect


def test_torque_limits_saturate_and_are_reported() -> None:
    free = simulate(motion(1.0, 1e-3))
    # Joint 2 gets 99 % of the torque it needs at its peak; the others are unconstrained.
    limits = np.full(6, 1e4)
    limits[1] = 0.99 * np.abs(free.tau[:, 1]).max()
    result = simulate(motion(1.0, 1e-3), options=SimulationOptions(torque_limits=limits))
    assert np.all(np.abs(result.tau) <= limits)
    assert result.saturation_count[1] > 0
    assert result.saturation_count[[0, 2, 3, 4, 5]].sum() == 0
    after = result.t > 0.2  # past the start, where the offset dominates both runs
    # Measured 1.56x the unsaturated error past 0.2 s.
    assert result.cartesian_error[after].max() > 1.3 * free.cartesian_error[after].max()


def test_stiff_friction_is_rejected() -> None:
    friction = JointFriction(np.zeros(6), np.full(6, 20.0), velocity_scale=1e-4)
    with pytest.raises(InvalidInputError, match="substeps >="):
        simulate(motion(0.1, 1e-3), plant=DynamicsModel(friction=friction))


def test_bad_desired_motion() -> None:
    good = motion(0.1, 1e-3)
    with pytest.raises(InvalidInputError, match="desired must have"):
        simulate(object())  # type: ignore[arg-type]
    bent = Motion(good.t * np.linspace(1, 1.01, good.t.size), good.q, good.qd, good.qdd, 1e-3)
    with pytest.raises(InvalidInputError, match="uniform grid"):
        simulate(bent)
    with pytest.raises(InvalidInputError, match=r"desired.qdd has shape"):
        simulate(Motion(good.t, good.q, good.qd, good.qdd[:, :5], 1e-3))
    with pytest.raises(InvalidInputError, match="substeps"):
        SimulationOptions(substeps=0)
    with pytest.raises(InvalidInputError, match="torque_limits"):
        SimulationOptions(torque_limits=[1.0] * 5)
    with pytest.raises(InvalidInputError, match="tool_in_flange"):
        SimulationOptions(tool_in_flange=np.diag([1.0, 1.0, -1.0, 1.0]))
