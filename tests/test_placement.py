"""Placement and tool orientation: oracles are hand-built transforms (scipy Rotation), the
exact angular rate of a tangent frame on a circle, and finite differences of the frame on a
helix."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.spatial.transform import Rotation

from nurbsplan.errors import InvalidInputError
from nurbsplan.robot.placement import (
    TOOL_DOWN,
    Placement,
    flange_poses,
    paper_placement,
    tcp_motion,
    tcp_poses,
)


def _transform(rotvec: list[float], xyz: list[float]) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = Rotation.from_rotvec(rotvec).as_matrix()
    out[:3, 3] = xyz
    return out


def test_paper_placement_puts_the_star_origin_at_800_0_800_mm_tool_down() -> None:
    pose = tcp_poses(paper_placement(), np.zeros((1, 3)))[0]
    assert_allclose(pose[:3, 3], [0.8, 0.0, 0.8], atol=1e-15)
    assert_allclose(pose[:3, 2], [0.0, 0.0, -1.0])  # tool z down (-Z of the base)
    assert_allclose(pose[:3, 0], [1.0, 0.0, 0.0])  # tool x along +X
    assert_allclose(np.linalg.det(pose[:3, :3]), 1.0)


def test_workpiece_frame_maps_points_by_rotation_then_translation() -> None:
    workpiece = _transform([0.1, -0.4, 0.7], [0.5, 0.2, 0.3])
    placement = Placement(workpiece_in_base=workpiece)
    points = np.random.default_rng(0).normal(size=(20, 3))
    expected = Rotation.from_rotvec([0.1, -0.4, 0.7]).apply(points) + [0.5, 0.2, 0.3]
    assert_allclose(tcp_poses(placement, points)[:, :3, 3], expected, atol=1e-15)


def test_flange_pose_carries_the_tool_to_the_tcp() -> None:
    tool = _transform([0.0, 0.3, 0.0], [0.0, 0.05, 0.2])
    placement = Placement(workpiece_in_base=paper_placement().workpiece_in_base,
                          tool_in_flange=tool)  # fmt: skip
    tcp = tcp_poses(placement, np.random.default_rng(1).normal(size=(5, 3)) * 0.1)
    assert_allclose(flange_poses(placement, tcp) @ tool, tcp, atol=1e-15)


def test_tangent_mode_x_along_tangent_z_closest_to_reference() -> None:
    placement = Placement(orientation="tangent")
    rng = np.random.default_rng(2)
    tangent = rng.normal(size=(50, 3))
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    rot = tcp_poses(placement, np.zeros((50, 3)), tangent)[:, :3, :3]
    assert_allclose(rot[:, :, 0], tangent, atol=1e-15)
    assert_allclose(np.einsum("nji,njk->nik", rot, rot), np.broadcast_to(np.eye(3), rot.shape),
                    atol=1e-15)  # fmt: skip
    assert_allclose(np.linalg.det(rot), 1.0)
    # z is the reference -Z made perpendicular to x: the closest unit vector to it.
    reference = np.array([0.0, 0.0, -1.0])
    projected = reference - (tangent @ reference)[:, None] * tangent
    assert_allclose(rot[:, :, 2], projected / np.linalg.norm(projected, axis=1, keepdims=True),
                    atol=1e-15)  # fmt: skip


def _circle(s: np.ndarray, radius: float) -> list[np.ndarray]:
    a = s / radius
    c, sn, z = np.cos(a), np.sin(a), np.zeros_like(a)
    out = [np.stack([radius * c, radius * sn, z], axis=1)]
    for k in range(1, 5):  # d^k/ds^k of (R cos, R sin) = R^(1-k) (cos, sin)(a + k pi/2)
        phase = a + k * np.pi / 2
        out.append(np.stack([np.cos(phase), np.sin(phase), z], axis=1) * radius ** (1 - k))
    return out


def test_tangent_frame_on_a_horizontal_circle_turns_at_one_over_r() -> None:
    radius = 0.1
    s = np.linspace(0.0, 0.5, 11)
    c, c1, c2, c3, c4 = _circle(s, radius)
    motion = tcp_motion(Placement(orientation="tangent"), c, c1, c2, c3, c4)
    # x follows the tangent of a counter-clockwise circle, z points down: w = +Z / R.
    assert_allclose(motion.omega[0], np.tile([0.0, 0.0, 1.0 / radius], (11, 1)), atol=1e-12)
    assert_allclose(motion.omega[1], 0.0, atol=1e-10)
    assert_allclose(motion.omega[2], 0.0, atol=1e-8)


def _helix(s: np.ndarray) -> list[np.ndarray]:
    """Unit-speed helix: radius r, pitch such that |C'| = 1."""
    r, h = 0.2, 0.1
    k = 1.0 / np.hypot(r, h)
    a = k * s
    out = [np.stack([r * np.cos(a), r * np.sin(a), h * a], axis=1)]
    for m in range(1, 5):
        phase = a + m * np.pi / 2
        z = np.full_like(a, h * k if m == 1 else 0.0)
        out.append(np.stack([r * k**m * np.cos(phase), r * k**m * np.sin(phase), z], axis=1))
    return out


def test_tangent_frame_rates_match_finite_differences_on_a_helix() -> None:
    """w from R' R^T, w' and w'' by differentiating w; 4th-order central differences with
    step h: truncation ~ h^4 |f^(5)| / 30, so 1e-7 at h = 1e-3 for these O(10) rates."""
    placement = Placement(orientation="tangent", tool_rotation_in_base=Rotation.from_rotvec(
        [0.3, 0.2, 0.0]).as_matrix())  # fmt: skip
    s0 = np.array([0.1, 0.4, 0.9])
    h = 1e-3

    def rot(s: np.ndarray) -> np.ndarray:
        return tcp_poses(placement, _helix(s)[0], _helix(s)[1])[:, :3, :3]

    def deriv(f, s: np.ndarray) -> np.ndarray:  # type: ignore[no-untyped-def]
        return (f(s - 2 * h) - 8 * f(s - h) + 8 * f(s + h) - f(s + 2 * h)) / (12 * h)

    def omega(s: np.ndarray) -> np.ndarray:
        skew = deriv(rot, s) @ np.swapaxes(rot(s), 1, 2)
        return np.stack([skew[:, 2, 1], skew[:, 0, 2], skew[:, 1, 0]], axis=1)

    motion = tcp_motion(placement, *_helix(s0))
    assert_allclose(motion.omega[0], omega(s0), atol=1e-7)
    ref_w = [tcp_motion(placement, *_helix(x)).omega for x in (s0 - 2 * h, s0 - h, s0 + h,
                                                                 s0 + 2 * h)]  # fmt: skip
    for order in (1, 2):
        fd = (ref_w[0][order - 1] - 8 * ref_w[1][order - 1] + 8 * ref_w[2][order - 1]
              - ref_w[3][order - 1]) / (12 * h)  # fmt: skip
        assert_allclose(motion.omega[order], fd, atol=1e-6)


def test_constant_mode_has_no_rotation_rate_and_maps_derivatives() -> None:
    workpiece = _transform([0.0, 0.0, 0.5], [0.8, 0.0, 0.8])
    c, c1, c2, c3, _ = _helix(np.linspace(0, 1, 5))
    motion = tcp_motion(Placement(workpiece_in_base=workpiece), c, c1, c2, c3)
    rot = workpiece[:3, :3]
    for got, want in zip(motion.position[1:], (c1, c2, c3), strict=True):
        assert_allclose(got, want @ rot.T, atol=1e-15)
    for w in motion.omega:
        assert np.all(w == 0.0)
    assert_allclose(motion.pose[:, :3, :3], np.broadcast_to(TOOL_DOWN, (5, 3, 3)))


def test_bad_placements_raise() -> None:
    mirror = np.diag([1.0, 1.0, -1.0, 1.0])
    with pytest.raises(InvalidInputError, match="workpiece_in_base.*proper rotation"):
        Placement(workpiece_in_base=mirror)
    with pytest.raises(InvalidInputError, match="orientation is 'normal'"):
        Placement(orientation="normal")
    bad_row = np.eye(4)
    bad_row[3, 0] = 1.0
    with pytest.raises(InvalidInputError, match="last row"):
        Placement(tool_in_flange=bad_row)
    with pytest.raises(InvalidInputError, match="tangent"):
        tcp_poses(Placement(orientation="tangent"), np.zeros((2, 3)))
    with pytest.raises(InvalidInputError, match="parallel"):
        tcp_poses(Placement(orientation="tangent"), np.zeros((1, 3)), [[0.0, 0.0, 1.0]])
    c, c1, c2, c3, _ = _helix(np.zeros(2))
    with pytest.raises(InvalidInputError, match="c_ssss"):
        tcp_motion(Placement(orientation="tangent"), c, c1, c2, c3)
    with pytest.raises(InvalidInputError, match=r"position\[1\]"):
        tcp_poses(paper_placement(), [[0.0, 0.0, 0.0], [np.nan, 0.0, 0.0]])
