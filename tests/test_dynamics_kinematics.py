"""Tests of nurbsplan.dynamics.kinematics: TCP forward kinematics against the naive URDF chain,
and the offset start pose."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from _dynamics_oracle import flange, read_chain
from nurbsplan.dynamics import dynamics
from nurbsplan.dynamics.kinematics import check_tool, offset_start, tcp_poses
from nurbsplan.dynamics.model import default_urdf_path
from nurbsplan.errors import InvalidInputError, UnreachableError

RNG = np.random.default_rng(7)
Q_PAPER = np.radians([0.0, -90.0714404, 123.360944, 0.0, 56.7104963, -180.0])


def tool(offset_z: float) -> np.ndarray:
    out = np.eye(4)
    out[2, 3] = offset_z
    return out


def test_tcp_poses_match_the_naive_chain() -> None:
    chain = read_chain(str(default_urdf_path()))
    q = RNG.uniform(-2.0, 2.0, size=(20, 6))
    poses = tcp_poses(dynamics(), q, tool(0.2))
    for k in range(q.shape[0]):
        assert_allclose(poses[k], flange(chain, q[k]) @ tool(0.2), rtol=0, atol=1e-14)


def test_paper_pose_has_the_flange_pointing_down_at_800_0_800_mm() -> None:
    pose = tcp_poses(dynamics(), Q_PAPER[None], np.eye(4))[0]
    assert_allclose(pose[:3, 3], [0.8, 0.0, 0.8], atol=1e-8)  # Q_PAPER given to 1e-7 deg
    assert_allclose(pose[:3, :3], np.diag([1.0, -1.0, -1.0]), atol=1e-8)


@pytest.mark.parametrize("offset", [[1e-3, 0, 0], [0, -2e-3, 5e-4], [0, 0, 0.05]])
def test_offset_start_moves_only_the_tcp_position(offset: list[float]) -> None:
    dyn = dynamics()
    t = tool(0.15)
    q0 = offset_start(dyn, Q_PAPER, np.array(offset), t)
    before, after = tcp_poses(dyn, np.stack([Q_PAPER, q0]), t)
    assert_allclose(after[:3, 3] - before[:3, 3], offset, atol=1e-13)
    assert_allclose(after[:3, :3], before[:3, :3], atol=1e-13)
    assert np.abs(q0 - Q_PAPER).max() < 0.1  # same IK branch


def test_zero_offset_is_the_desired_start() -> None:
    q0 = offset_start(dynamics(), Q_PAPER, np.zeros(3), np.eye(4))
    assert np.array_equal(q0, Q_PAPER)


def test_unreachable_offset() -> None:
    with pytest.raises(UnreachableError, match="Newton did not converge"):
        offset_start(dynamics(), Q_PAPER, np.array([5.0, 0.0, 0.0]), np.eye(4))


def test_check_tool_rejects_non_rigid_transforms() -> None:
    with pytest.raises(InvalidInputError, match="expected a finite"):
        check_tool(np.eye(3))
    bad = np.eye(4)
    bad[:3, :3] *= 2.0
    with pytest.raises(InvalidInputError, match="not a rigid transform"):
        check_tool(bad)
