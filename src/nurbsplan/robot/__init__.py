"""Robot model: closed-form (OPW) kinematics, the URDF through Pinocchio, placement of the path
in the robot's base frame, and joint paths and trajectories along a tool path.

Modules: :mod:`~nurbsplan.robot.opw` (OPW forward and inverse kinematics),
:mod:`~nurbsplan.robot.jacobian` (Jacobian and its derivatives),
:mod:`~nurbsplan.robot.model` (``RobotModel``, limits, the KR 16-2 preset),
:mod:`~nurbsplan.robot.placement` (workpiece and tool frames, tool orientation) and
:mod:`~nurbsplan.robot.joint_path` (IK along a path, ``JointPath``, ``JointTrajectory``).
"""
