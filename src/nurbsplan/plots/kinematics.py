"""Figures of a planned motion (edge module, matplotlib): the paper's Fig. 3 and companions.

- :func:`plot_joint_acceleration_jerk`: the paper's Fig. 3, joint angular acceleration (a) and
  jerk (b) of all six joints against time, with each joint's limit lines.
- :func:`plot_feedrate_profile`: feedrate, tangential acceleration and jerk against time, with
  F, A_m and J_m.
- :func:`plot_joint_velocities`: joint velocities against their limits.

Each takes arrays in SI units (the library's) and draws in the paper's (mm, deg); each returns
the figure and, given ``path`` (without suffix), writes ``path.png`` and ``path.svg``. The
numerics never import this module.
"""

from __future__ import annotations

from pathlib import Path
from typing import Protocol

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from nurbsplan.errors import InvalidInputError
from nurbsplan.plots import save_figure  # noqa: E402

Array = NDArray[np.float64]

__all__ = [
    "JointMotion",
    "LimitSet",
    "PathMotion",
    "plot_feedrate_profile",
    "plot_joint_acceleration_jerk",
    "plot_joint_velocities",
    "save_figure",
]

_DEG = 180.0 / np.pi
_COLOURS = ("C0", "C1", "C2", "C3", "C4", "C5")


class JointMotion(Protocol):
    """A sampled joint trajectory: ``t`` (n,) s; ``qd, qdd, qddd`` (n, 6) rad/s^k."""

    @property
    def t(self) -> Array: ...
    @property
    def qd(self) -> Array: ...
    @property
    def qdd(self) -> Array: ...
    @property
    def qddd(self) -> Array: ...


class LimitSet(Protocol):
    """Joint limits: ``velocity, acceleration, jerk`` (6,) rad/s^k."""

    @property
    def velocity(self) -> Array: ...
    @property
    def acceleration(self) -> Array: ...
    @property
    def jerk(self) -> Array: ...


class PathMotion(Protocol):
    """A sampled feedrate law: ``t, v, a, j`` (n,) in s, m/s, m/s^2, m/s^3."""

    @property
    def t(self) -> Array: ...
    @property
    def v(self) -> Array: ...
    @property
    def a(self) -> Array: ...
    @property
    def j(self) -> Array: ...


def _check_joint_motion(motion: JointMotion) -> None:
    n = np.asarray(motion.t).shape[0]
    for name in ("qd", "qdd", "qddd"):
        shape = np.asarray(getattr(motion, name)).shape
        if shape != (n, 6):
            raise InvalidInputError(f"motion.{name} has shape {shape}; expected ({n}, 6)")


def _joint_panel(ax: plt.Axes, t: Array, values: Array, limit: Array, unit: str) -> None:
    for i in range(6):
        ax.plot(t, values[:, i] * _DEG, color=_COLOURS[i], lw=1.0, label=f"A{i + 1}")
        for sign in (1.0, -1.0):
            ax.axhline(sign * limit[i] * _DEG, color=_COLOURS[i], lw=0.8, ls="--", alpha=0.7)
    ax.set_ylabel(unit)
    ax.grid(True, alpha=0.3)


def plot_joint_acceleration_jerk(
    motion: JointMotion, limits: LimitSet, path: str | Path | None = None, title: str = ""
) -> Figure:
    """The paper's Fig. 3: (a) joint angular accelerations, (b) joint angular jerks, vs time.

    Dashed lines are each joint's +-limit, in the joint's colour.
    """
    _check_joint_motion(motion)
    fig, (ax_a, ax_j) = plt.subplots(2, 1, figsize=(9, 7), sharex=True, constrained_layout=True)
    t = np.asarray(motion.t)
    _joint_panel(ax_a, t, np.asarray(motion.qdd), np.asarray(limits.acceleration), "deg/s$^2$")
    ax_a.set_title("(a) joint angular acceleration")
    _joint_panel(ax_j, t, np.asarray(motion.qddd), np.asarray(limits.jerk), "deg/s$^3$")
    ax_j.set_title("(b) joint angular jerk")
    ax_j.set_xlabel("t (s)")
    ax_a.legend(ncol=6, fontsize=8, loc="upper right")
    if title:
        fig.suptitle(title)
    if path is not None:
        save_figure(fig, path)
    return fig


def plot_joint_velocities(
    motion: JointMotion, limits: LimitSet, path: str | Path | None = None, title: str = ""
) -> Figure:
    """Joint velocities of all six joints vs time, with their +-limits (dashed)."""
    _check_joint_motion(motion)
    fig, ax = plt.subplots(figsize=(9, 4), constrained_layout=True)
    _joint_panel(
        ax, np.asarray(motion.t), np.asarray(motion.qd), np.asarray(limits.velocity), "deg/s"
    )
    ax.set_title("joint angular velocity")
    ax.set_xlabel("t (s)")
    ax.legend(ncol=6, fontsize=8, loc="upper right")
    if title:
        fig.suptitle(title)
    if path is not None:
        save_figure(fig, path)
    return fig


def plot_feedrate_profile(
    law: PathMotion,
    feedrate: float,
    acceleration: float,
    jerk: float,
    path: str | Path | None = None,
    title: str = "",
) -> Figure:
    """Feedrate, tangential acceleration and jerk vs time, with F, +-A_m, +-J_m (dashed).

    ``feedrate, acceleration, jerk`` are F (m/s), A_m (m/s^2), J_m (m/s^3).
    """
    t = np.asarray(law.t)
    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True, constrained_layout=True)
    rows = (
        (law.v, (feedrate,), "feedrate (mm/s)"),
        (law.a, (acceleration, -acceleration), "acceleration (mm/s$^2$)"),
        (law.j, (jerk, -jerk), "jerk (mm/s$^3$)"),
    )
    for ax, (values, lines, label) in zip(axes, rows, strict=True):
        ax.plot(t, np.asarray(values) * 1e3, color="C0", lw=1.0)
        for value in lines:
            ax.axhline(value * 1e3, color="C3", lw=0.8, ls="--")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("t (s)")
    if title:
        fig.suptitle(title)
    if path is not None:
        save_figure(fig, path)
    return fig
