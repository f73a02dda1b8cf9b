"""Tests of nurbsplan.dynamics.contour: contour error against analytic distances to a circle."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from nurbsplan.arclength import arc_length
from nurbsplan.dynamics.contour import contour_report
from nurbsplan.dynamics.simulate import SimulationResult
from nurbsplan.errors import InvalidInputError
from nurbsplan.examples import circle

RADIUS = 0.1
RNG = np.random.default_rng(11)


def rotation_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def workpiece_pose() -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3] = rotation_z(0.7) @ np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]])  # tilted
    pose[:3, 3] = [0.8, -0.1, 0.6]
    return pose


def fake_result(t: np.ndarray, tcp: np.ndarray, transient_end: float) -> SimulationResult:
    n = t.size
    z6, z3, z1 = np.zeros((n, 6)), np.zeros((n, 3)), np.zeros(n)
    return SimulationResult(
        t=t, q=z6, qd=z6, tau=z6, saturated=np.zeros((n, 6), bool), q_desired=z6,
        qd_desired=z6, tcp=tcp, tcp_desired=z3, joint_error=z6, cartesian_error=z1,
        orientation_error=z1, transient_end=transient_end, period=float(t[1] - t[0]), substeps=1,
    )


def test_contour_error_is_the_distance_to_the_circle() -> None:
    # Points at angle theta, radial offset d_r and out-of-plane offset d_z from a circle: the
    # distance to the circle is exactly hypot(d_r, d_z) (for |d_r| < R).
    n = 400
    t = np.arange(n) * 1e-3
    theta = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    d_r = 1e-4 * np.sin(7 * theta) + 2e-5 * RNG.standard_normal(n)
    d_z = 5e-5 * np.cos(3 * theta)
    local = np.column_stack(
        [(RADIUS + d_r) * np.cos(theta), (RADIUS + d_r) * np.sin(theta), d_z]
    )
    pose = workpiece_pose()
    tcp = local @ pose[:3, :3].T + pose[:3, 3]
    curve = circle(RADIUS)
    arc = arc_length(curve)
    u_hint = np.asarray(arc.u_of_s(RADIUS * theta))
    report = contour_report(fake_result(t, tcp, transient_end=0.2), curve, u_hint, pose, arc)
    expected = np.hypot(d_r, d_z)
    # closest_point is accurate to ~1e-13 m; the analytic distance to round-off.
    assert_allclose(report.error, expected, rtol=0, atol=1e-12)
    foot = RADIUS * np.column_stack([np.cos(theta), np.sin(theta), np.zeros(n)])
    assert_allclose(report.closest, foot @ pose[:3, :3].T + pose[:3, 3], atol=1e-12)
    assert report.max_index == int(np.argmax(expected))
    after = t >= 0.2
    k = int(np.flatnonzero(after)[np.argmax(expected[after])])
    assert report.max_after_index == k
    assert report.max_after_transient == pytest.approx(expected[k], abs=1e-12)
    assert report.max_after_t == t[k]


def test_bad_hints() -> None:
    t = np.arange(3) * 1e-3
    result = fake_result(t, np.zeros((3, 3)) + [RADIUS, 0, 0], 0.0)
    with pytest.raises(InvalidInputError, match="u_desired has shape"):
        contour_report(result, circle(RADIUS), np.zeros(2))
    with pytest.raises(InvalidInputError, match="workpiece_in_base"):
        contour_report(result, circle(RADIUS), np.zeros(3), np.eye(3))
