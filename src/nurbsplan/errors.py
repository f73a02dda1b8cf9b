"""Exception types of nurbsplan.

Every error the library raises derives from :class:`NurbsplanError`. Messages follow one
pattern: what is wrong, which element (field, index, sample), its value, and what was expected,
e.g. ``"weights has 17 entries but there are 15 control points; expected 15"``. The command
line turns any of them into one line on stderr and exit code 2.
"""

from __future__ import annotations


class NurbsplanError(Exception):
    """Base class of every error raised by nurbsplan."""


class InvalidInputError(NurbsplanError, ValueError):
    """Input that does not describe a valid curve, profile, robot, job or file."""


class InfeasibleError(NurbsplanError):
    """No plan satisfies the requested limits."""


class UnreachableError(NurbsplanError):
    """A pose lies outside the robot's workspace (or no IK branch can follow the path)."""


class SingularityError(UnreachableError):
    """The path passes through (or too close to) a kinematic singularity."""


class JointLimitError(UnreachableError):
    """A joint position needed by the path lies outside the joint's position range."""
