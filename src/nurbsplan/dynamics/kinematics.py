"""TCP kinematics of the simulated arm (Pinocchio forward kinematics) and the offset start pose.

The simulation measures its own TCP from the plant's kinematic tree, so the tracking and contour
errors are those of the plant's geometry (the URDF), independent of how the desired joint
trajectory was produced.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from nurbsplan.dynamics.model import N_JOINTS
from nurbsplan.dynamics.rigid_body import Dynamics
from nurbsplan.errors import InvalidInputError, UnreachableError

OFFSET_IK_TOL = 1e-12
"""Pose residual (m, and rad times 1 m) after which one last Newton step is taken."""

OFFSET_IK_MAX_ITERATIONS = 50
"""Newton iterations allowed for the offset start pose (it converges in 3-5 from q_d(0))."""


def check_tool(tool_in_flange: object) -> np.ndarray:
    """Validate a homogeneous transform, shape (4, 4), and return it as a read-only array."""
    tool = np.array(tool_in_flange, dtype=float)
    if tool.shape != (4, 4) or not np.all(np.isfinite(tool)):
        raise InvalidInputError(
            f"tool_in_flange has shape {tool.shape}; expected a finite (4, 4) transform"
        )
    rotation = tool[:3, :3]
    if not (
        np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-9)
        and np.linalg.det(rotation) > 0
        and np.allclose(tool[3], [0, 0, 0, 1])
    ):
        raise InvalidInputError(
            f"tool_in_flange is not a rigid transform (rotation orthonormal, last row 0 0 0 1): "
            f"{tool.tolist()}"
        )
    tool.setflags(write=False)
    return tool


def tcp_poses(dyn: Dynamics, q: np.ndarray, tool_in_flange: np.ndarray) -> np.ndarray:
    """TCP poses in the robot base frame.

    Parameters
    ----------
    q : ndarray, shape (n, 6)
        Joint positions (rad).
    tool_in_flange : ndarray, shape (4, 4)
        TCP pose in the flange frame ``tool0``.

    Returns
    -------
    ndarray, shape (n, 4, 4)
        ``base_T_flange(q) @ tool_in_flange`` per sample.
    """
    frame = dyn.model.getFrameId(dyn.spec.flange_frame)
    out = np.empty((q.shape[0], 4, 4))
    for k in range(q.shape[0]):
        pin.framesForwardKinematics(dyn.model, dyn.data, q[k])
        out[k] = dyn.data.oMf[frame].homogeneous
    return out @ tool_in_flange


def offset_start(
    dyn: Dynamics, q_desired: np.ndarray, offset: np.ndarray, tool_in_flange: np.ndarray
) -> np.ndarray:
    """Joint positions whose TCP is the desired start TCP moved by ``offset``, same orientation.

    Newton iteration on the full pose (position and orientation, ``pinocchio.log6`` error and the
    frame Jacobian), started from ``q_desired`` so the solution stays on its IK branch.

    Parameters
    ----------
    q_desired : ndarray, shape (6,)
        Desired start joints (rad).
    offset : ndarray, shape (3,)
        TCP position offset in the base frame (m).
    tool_in_flange : ndarray, shape (4, 4)

    Returns
    -------
    ndarray, shape (6,)
    """
    if not np.any(offset):
        return q_desired.copy()
    target = tcp_poses(dyn, q_desired[None], tool_in_flange)[0]
    target[:3, 3] += offset
    # Newton on the flange pose: the tool is rigid, so the flange target follows the TCP target.
    flange_target = pin.SE3(target @ np.linalg.inv(tool_in_flange))
    frame = dyn.model.getFrameId(dyn.spec.flange_frame)
    q = q_desired.copy()
    for _ in range(OFFSET_IK_MAX_ITERATIONS):
        pin.framesForwardKinematics(dyn.model, dyn.data, q)
        current = dyn.data.oMf[frame]
        error = pin.log6(current.actInv(flange_target)).vector
        converged = np.linalg.norm(error) < OFFSET_IK_TOL
        jac = pin.computeFrameJacobian(dyn.model, dyn.data, q, frame, pin.ReferenceFrame.LOCAL)
        q = q + np.linalg.solve(jac, error)
        if converged:  # one more (quadratically convergent) step takes it to round-off
            return q
    raise UnreachableError(
        f"no joint position puts the TCP at the start offset {offset.tolist()} m "
        f"(Newton did not converge in {OFFSET_IK_MAX_ITERATIONS} iterations from {q_desired})"
    )


__all__ = ["N_JOINTS", "check_tool", "offset_start", "tcp_poses"]
