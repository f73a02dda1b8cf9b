"""OPW closed-form kinematics: oracles are Pinocchio (FK of the shipped URDF), round trips,
py-opw-kinematics (all 8 solutions) and the geometric meaning of the configuration flags."""

from __future__ import annotations

from importlib import resources

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from py_opw_kinematics import KinematicModel, RigidTransform, Robot

from nurbsplan.errors import InvalidInputError
from nurbsplan.robot.opw import (
    Configuration,
    OpwParameters,
    opw_forward,
    opw_inverse,
    opw_inverse_branch,
    opw_theta,
)

# shared/kr16-2.md (kuka_kr16_support/config/opw_parameters_kr16_2.yaml, a2 in our sign).
KR16 = OpwParameters(
    a1=0.26, a2=0.035, b=0.0, c1=0.675, c2=0.68, c3=0.67, c4=0.158,
    offsets=[0.0, -np.pi / 2, 0.0, 0.0, 0.0, 0.0],
    sign_corrections=[-1, 1, 1, -1, 1, -1],
)  # fmt: skip
# A made-up OPW arm with every parameter nonzero, to exercise b, offsets and signs.
GENERIC = OpwParameters(
    a1=0.15, a2=-0.12, b=0.08, c1=0.5, c2=0.7, c3=0.6, c4=0.1,
    offsets=[0.1, -0.3, 0.2, -0.4, 0.5, -0.6],
    sign_corrections=[1, -1, 1, 1, -1, 1],
)  # fmt: skip

# Round-trip tolerance (issue 4): FK(IK(pose)) within 1e-9 m and 1e-9 rad. The closed form
# loses a few ulps per operation; 1e-9 leaves room for poses near (not at) singular values.
ROUNDTRIP_ATOL = 1e-9
# Two independent implementations of the same closed form agree to round-off; 1e-9 rad is
# generous for generic poses (worst observed ~1e-13).
PEER_ATOL = 1e-9


def _urdf_model() -> tuple[pin.Model, int]:
    text = (resources.files("nurbsplan.robot") / "data" / "kr16_2.urdf").read_text()
    model = pin.buildModelFromXML(text)
    return model, model.getFrameId("tool0")


def _rotation_angle(r_a: np.ndarray, r_b: np.ndarray) -> np.ndarray:
    """Angle (rad) of R_a^T R_b, robust for tiny angles (norm of the skew part)."""
    rel = np.swapaxes(r_a, -1, -2) @ r_b
    skew = np.stack(
        [rel[..., 2, 1] - rel[..., 1, 2], rel[..., 0, 2] - rel[..., 2, 0],
         rel[..., 1, 0] - rel[..., 0, 1]], axis=-1,
    )  # fmt: skip
    trace = np.trace(rel, axis1=-2, axis2=-1)
    return np.arctan2(0.5 * np.linalg.norm(skew, axis=-1), 0.5 * (trace - 1.0))


def _angle_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(np.remainder(a - b + np.pi, 2 * np.pi) - np.pi)


def _random_q(rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.uniform(-np.pi, np.pi, (n, 6))


def test_opw_forward_equals_pinocchio_fk_of_shipped_urdf() -> None:
    model, frame = _urdf_model()
    data = model.createData()
    q = _random_q(np.random.default_rng(1), 200)
    ours = opw_forward(KR16, q)
    for k in range(len(q)):
        pin.framesForwardKinematics(model, data, q[k])
        ref = data.oMf[frame]
        assert_allclose(ours[k, :3, 3], ref.translation, rtol=0, atol=1e-12)
        assert_allclose(ours[k, :3, :3], ref.rotation, rtol=0, atol=1e-12)


def test_a2_with_the_other_sign_does_not_describe_the_urdf() -> None:
    """shared/kr16-2.md warns that a2's sign differs between publications: -0.035 is wrong
    for our convention (the wrist centre moves by ~2 a2 sin(theta23) and more)."""
    model, frame = _urdf_model()
    data = model.createData()
    wrong = OpwParameters(0.26, -0.035, 0.0, 0.675, 0.68, 0.67, 0.158,
                          KR16.offsets, KR16.sign_corrections)  # fmt: skip
    q = np.array([0.1, -1.2, 1.0, 0.3, 0.5, 0.2])
    pin.framesForwardKinematics(model, data, q)
    error = np.linalg.norm(opw_forward(wrong, q)[:3, 3] - data.oMf[frame].translation)
    assert error > 0.05


def test_zero_theta_is_the_arm_pointing_up_with_flange_aligned() -> None:
    q = KR16.sign_corrections * (np.zeros(6) + KR16.offsets)
    pose = opw_forward(KR16, q)
    assert_allclose(pose[:3, :3], np.eye(3), atol=1e-15)
    assert_allclose(pose[:3, 3], [0.26 + 0.035, 0.0, 0.675 + 0.68 + 0.67 + 0.158], atol=1e-15)
    assert_allclose(opw_theta(KR16, q), np.zeros(6), atol=1e-15)


@pytest.mark.parametrize("params", [KR16, GENERIC], ids=["kr16_2", "generic"])
def test_round_trip_all_eight_solutions(params: OpwParameters) -> None:
    rng = np.random.default_rng(2)
    q = _random_q(rng, 2000)
    poses = opw_forward(params, q)
    solutions = opw_inverse(params, poses)
    assert solutions.q.shape == (2000, 8, 6)
    assert solutions.valid.shape == (2000, 8)
    # Every pose made by FK is reachable in at least the configuration it came from, and the
    # valid count is 4 or 8 (front/back existence, each with both elbows and both wrists).
    counts = solutions.valid.sum(axis=1)
    assert set(np.unique(counts)) <= {4, 8}
    for slot in range(8):
        ok = solutions.valid[:, slot]
        back = opw_forward(params, solutions.q[ok, slot])
        assert_allclose(back[:, :3, 3], poses[ok, :3, 3], rtol=0, atol=ROUNDTRIP_ATOL)
        angle = _rotation_angle(back[:, :3, :3], poses[ok, :3, :3])
        assert np.max(angle) < ROUNDTRIP_ATOL
        assert np.all((solutions.q[ok, slot] >= -np.pi) & (solutions.q[ok, slot] < np.pi))
    # The joint vector the pose was made from is one of the 8 (modulo 2 pi).
    distance = np.nanmin(_angle_diff(solutions.q, q[:, None, :]).max(axis=2), axis=1)
    assert np.max(distance) < ROUNDTRIP_ATOL


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-3.1, 3.1), min_size=6, max_size=6))
def test_round_trip_property(q: list[float]) -> None:
    pose = opw_forward(KR16, np.array(q))
    solutions = opw_inverse(KR16, pose)
    assert solutions.valid.any()
    for slot in np.flatnonzero(solutions.valid[0]):
        back = opw_forward(KR16, solutions.q[0, slot])
        # Hypothesis finds the wrist singularity (theta5 = 0, where only theta4 + theta6 is
        # determined): theta6 is computed consistently with theta4, so the bound still holds.
        assert_allclose(back, pose, rtol=0, atol=ROUNDTRIP_ATOL)


def _peer_robot(params: OpwParameters) -> Robot:
    model = KinematicModel(
        a1=params.a1, a2=params.a2, b=params.b, c1=params.c1, c2=params.c2, c3=params.c3,
        c4=params.c4, offsets=tuple(params.offsets),
        flip_axes=tuple(bool(s < 0) for s in params.sign_corrections),
    )  # fmt: skip
    return Robot(model, degrees=False)


@pytest.mark.parametrize("params", [KR16, GENERIC], ids=["kr16_2", "generic"])
def test_eight_solutions_equal_py_opw_kinematics(params: OpwParameters) -> None:
    rng = np.random.default_rng(3)
    poses = opw_forward(params, _random_q(rng, 500))
    # Add poses that are not made by FK of a valid q: random positions, some unreachable.
    rot = RigidTransform.from_matrix(poses[:100]).rotation.as_matrix()
    extra = np.tile(np.eye(4), (100, 1, 1))
    extra[:, :3, :3] = rot
    extra[:, :3, 3] = rng.uniform(-2.2, 2.2, (100, 3))
    poses = np.concatenate([poses, extra])
    ours = opw_inverse(params, poses)
    peer = _peer_robot(params).reach(RigidTransform.from_matrix(poses)).joints
    peer_valid = ~np.isnan(peer[..., 0])
    assert np.array_equal(ours.valid, peer_valid)
    assert (~ours.valid[100 * 5 :]).any(), "expected some unreachable random poses"
    diff = _angle_diff(ours.q[ours.valid], peer[peer_valid])
    assert np.max(diff) < PEER_ATOL


def test_configuration_flags_have_their_geometric_meaning() -> None:
    """front: the shoulder (joint-2 axis) is on the wrist centre's side of the joint-1 axis;
    elbow_up: the elbow lies above the shoulder-to-wrist line in the arm plane; wrist
    flipped: theta5 < 0. Each checked on points computed here from the joint angles."""
    params = KR16
    rng = np.random.default_rng(4)
    poses = opw_forward(params, _random_q(rng, 300))
    sol = opw_inverse(params, poses)
    for slot in range(8):
        ok = sol.valid[:, slot]
        th = opw_theta(params, sol.q[ok, slot])
        t1, t2 = th[:, 0], th[:, 1]
        heading = np.stack([np.cos(t1), np.sin(t1)], axis=1)
        shoulder = params.a1 * heading
        elbow = shoulder + params.c2 * np.sin(t2)[:, None] * heading
        shoulder_z = np.full(len(th), params.c1)
        elbow_z = shoulder_z + params.c2 * np.cos(t2)
        wrist = poses[ok, :3, 3] - params.c4 * poses[ok, :3, 2]
        # In-plane coordinate along the horizontal direction from joint 1 to the wrist centre.
        toward = wrist[:, :2] / np.linalg.norm(wrist[:, :2], axis=1, keepdims=True)
        h_sh = np.sum(shoulder * toward, axis=1)
        h_el = np.sum(elbow * toward, axis=1)
        h_wr = np.linalg.norm(wrist[:, :2], axis=1)
        assert np.all((h_sh > 0) == sol.front[slot])
        cross = (h_wr - h_sh) * (elbow_z - shoulder_z) - (wrist[:, 2] - shoulder_z) * (h_el - h_sh)
        assert np.all((cross > 0) == sol.elbow_up[slot])
        assert np.all((th[:, 4] < 0) == sol.wrist_flipped[slot])
        config = Configuration(
            front=bool(sol.front[slot]),
            elbow_up=bool(sol.elbow_up[slot]),
            wrist_flipped=bool(sol.wrist_flipped[slot]),
        )
        assert config.slot == slot
        assert Configuration.from_slot(slot) == config


def test_single_branch_equals_the_slot_of_all_eight() -> None:
    rng = np.random.default_rng(5)
    poses = opw_forward(GENERIC, _random_q(rng, 300))
    every = opw_inverse(GENERIC, poses)
    for slot in range(8):
        one = opw_inverse_branch(GENERIC, poses, slot)
        assert np.array_equal(np.isnan(one[:, 0]), ~every.valid[:, slot])
        assert_allclose(one, every.q[:, slot], rtol=0, atol=1e-15)


def test_unreachable_pose_has_no_valid_branch() -> None:
    pose = np.eye(4)
    pose[:3, 3] = [3.0, 0.0, 0.5]  # beyond the 1.611 m reach
    sol = opw_inverse(KR16, pose)
    assert not sol.valid.any()
    assert np.all(np.isnan(sol.q))


def test_single_pose_and_single_joint_vector_shapes() -> None:
    q = np.array([0.2, -1.0, 0.8, 0.1, 0.6, -0.3])
    assert opw_forward(KR16, q).shape == (4, 4)
    assert opw_inverse(KR16, opw_forward(KR16, q)).q.shape == (1, 8, 6)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"c2": 0.0}, "c2"),
        ({"a1": float("nan")}, "a1"),
        ({"offsets": [0.0] * 5}, "offsets"),
        ({"sign_corrections": [1, 1, 1, 1, 1, 0.5]}, r"sign_corrections\[5\]"),
    ],
)
def test_bad_parameters_raise(kwargs: dict[str, object], match: str) -> None:
    base: dict[str, object] = {
        "a1": 0.26, "a2": 0.035, "b": 0.0, "c1": 0.675, "c2": 0.68, "c3": 0.67, "c4": 0.158,
        "offsets": KR16.offsets, "sign_corrections": KR16.sign_corrections,
    }  # fmt: skip
    base.update(kwargs)
    with pytest.raises(InvalidInputError, match=match):
        OpwParameters(**base)  # type: ignore[arg-type]


def test_bad_poses_and_joints_raise() -> None:
    with pytest.raises(InvalidInputError, match="shape"):
        opw_inverse(KR16, np.eye(3))
    skewed = np.tile(np.eye(4), (3, 1, 1))
    skewed[2, 0, 1] = 0.1
    with pytest.raises(InvalidInputError, match=r"poses\[2\].*orthonormal"):
        opw_inverse(KR16, skewed)
    with pytest.raises(InvalidInputError, match=r"q\[1\]"):
        opw_forward(KR16, [[0.0] * 6, [0.0, np.inf, 0, 0, 0, 0]])
    with pytest.raises(InvalidInputError, match="slot"):
        opw_inverse_branch(KR16, np.eye(4), 8)


def test_round_trip_at_the_wrist_singularity() -> None:
    """theta5 = 0 exactly: theta4 and theta6 are not unique but the pose is reproduced."""
    q = np.array([[0.3, -1.0, 0.7, 0.4, 0.0, -0.2], [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]])
    poses = opw_forward(KR16, q)
    sol = opw_inverse(KR16, poses)
    for slot in range(8):
        ok = sol.valid[:, slot]
        assert_allclose(opw_forward(KR16, sol.q[ok, slot]), poses[ok], rtol=0, atol=1e-12)


def _wrap(angle: np.ndarray) -> np.ndarray:
    return np.remainder(angle + np.pi, 2 * np.pi) - np.pi


@pytest.mark.parametrize("params", [KR16, GENERIC], ids=["kr16_2", "generic"])
def test_flipped_wrist_is_the_unflipped_turned_by_pi(params: OpwParameters) -> None:
    """[B14] Eq. 11, the identity the kernel derives slots 4-7 from: same arm joints,
    theta4 + pi, -theta5, theta6 + pi, i.e. q4 + pi, 2 sign5 offset5 - q5, q6 + pi."""
    sol = opw_inverse(params, opw_forward(params, _random_q(np.random.default_rng(6), 400)))
    plain, flipped = sol.q[:, :4], sol.q[:, 4:]
    assert np.array_equal(sol.valid[:, :4], sol.valid[:, 4:])
    assert np.array_equal(plain[..., :3], flipped[..., :3], equal_nan=True)
    expected = plain[..., 3:].copy()
    expected[..., 0] += np.pi
    expected[..., 1] = 2.0 * params.sign_corrections[4] * params.offsets[4] - expected[..., 1]
    expected[..., 2] += np.pi
    ok = sol.valid[:, :4]
    # Round-off of one wrap (a few ulps of pi).
    assert np.max(_angle_diff(flipped[..., 3:][ok], expected[ok])) < 1e-14
    # Every missing branch is NaN in all six joints.
    assert np.array_equal(np.isnan(sol.q).all(axis=2), ~sol.valid)
    assert np.array_equal(np.isnan(sol.q).any(axis=2), ~sol.valid)


def test_blocks_give_the_same_solutions_as_single_poses(monkeypatch: pytest.MonkeyPatch) -> None:
    """Equal blocks of at most IK_BLOCK poses, each with its own cached workspace, compute
    exactly what one pose at a time does (elementwise arithmetic), and bad poses are named by
    their index in the whole batch."""
    from nurbsplan.robot import opw

    poses = opw_forward(GENERIC, _random_q(np.random.default_rng(7), 23))
    one_by_one = np.stack([opw_inverse(GENERIC, pose).q[0] for pose in poses])
    monkeypatch.setattr(opw, "IK_BLOCK", 5)  # 5 blocks of 4-5 poses
    assert np.array_equal(opw_inverse(GENERIC, poses).q, one_by_one, equal_nan=True)
    assert np.array_equal(
        opw_inverse_branch(GENERIC, poses, 6), one_by_one[:, 6], equal_nan=True
    )
    skewed = poses.copy()
    skewed[17, 0, 0] += 1e-3
    with pytest.raises(InvalidInputError, match=r"poses\[17\]"):
        opw_inverse(GENERIC, skewed)


def test_wrist_centre_on_the_joint_1_axis() -> None:
    """b = 0: theta1 is free there; the convention is atan2(0, 0) = 0 (front) and pi (back),
    and the pose is reproduced. b != 0: the centre lies inside the cylinder of radius |b|,
    so no branch exists."""
    pose = np.eye(4)
    pose[:3, :3] = np.diag([1.0, -1.0, -1.0])
    pose[:3, 3] = [0.0, 0.0, 0.4 - KR16.c4]  # wrist centre at (0, 0, 0.4)
    sol = opw_inverse(KR16, pose)
    assert sol.valid[0].sum() == 8
    theta1 = opw_theta(KR16, sol.q[0])[:, 0]
    assert_allclose(_angle_diff(theta1, np.where(sol.front, 0.0, np.pi)), 0.0, atol=1e-15)
    for slot in range(8):
        assert_allclose(opw_forward(KR16, sol.q[0, slot]), pose, rtol=0, atol=ROUNDTRIP_ATOL)
    pose[:3, 3] = [0.0, 0.0, 0.4] + GENERIC.c4 * pose[:3, 2]
    assert not opw_inverse(GENERIC, pose).valid.any()


def test_threads_do_not_share_work_arrays() -> None:
    """The kernels' work arrays are cached per thread: concurrent calls (numpy releases the
    GIL inside ufunc loops) give the serial results."""
    import threading

    batches = [opw_forward(KR16, _random_q(np.random.default_rng(10 + i), 3000)) for i in range(2)]
    serial = [opw_inverse(KR16, poses).q for poses in batches]
    results: list[list[np.ndarray]] = [[], []]
    barrier = threading.Barrier(2)

    def work(i: int) -> None:
        barrier.wait()
        for _ in range(5):
            results[i].append(opw_inverse(KR16, batches[i]).q)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    for i in range(2):
        assert len(results[i]) == 5
        for q in results[i]:
            assert np.array_equal(q, serial[i], equal_nan=True)
