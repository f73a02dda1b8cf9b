"""Figures: files written, curves and limit lines in the paper's units (deg, mm)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from nurbsplan import InvalidInputError
from nurbsplan.plots.kinematics import (
    plot_feedrate_profile,
    plot_joint_acceleration_jerk,
    plot_joint_velocities,
)
from nurbsplan.robot.model import kr16_2_limits


@dataclass(frozen=True)
class _Motion:
    t: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    qddd: np.ndarray
    v: np.ndarray
    a: np.ndarray
    j: np.ndarray


def _motion() -> _Motion:
    t = np.linspace(0.0, 1.0, 101)
    wave = np.sin(np.outer(t, np.arange(1, 7)))
    return _Motion(t, 0.1 * wave, 0.2 * wave, 0.3 * wave, 0.05 * t, 0.5 + 0 * t, 20 + 0 * t)


def test_fig3_writes_png_and_svg_with_limit_lines_in_degrees(tmp_path: Path) -> None:
    m, lim = _motion(), kr16_2_limits()
    fig = plot_joint_acceleration_jerk(m, lim, tmp_path / "fig3")
    assert (tmp_path / "fig3.png").stat().st_size > 0 and (tmp_path / "fig3.svg").exists()
    ax_a, ax_j = fig.axes[:2]
    curves = [line for line in ax_a.lines if len(line.get_xdata()) == m.t.size]
    np.testing.assert_allclose(curves[0].get_ydata(), np.degrees(m.qdd[:, 0]), rtol=1e-12)
    levels = {
        round(float(line.get_ydata()[0]), 6) for line in ax_j.lines if len(line.get_xdata()) == 2
    }
    assert 1500.0 in levels and -1500.0 in levels
    levels_a = {
        round(float(line.get_ydata()[0]), 6) for line in ax_a.lines if len(line.get_xdata()) == 2
    }
    assert {170.0, 160.0, 180.0, 350.0, 650.0} <= levels_a


def test_velocity_and_feedrate_figures(tmp_path: Path) -> None:
    m = _motion()
    fig = plot_joint_velocities(m, kr16_2_limits(), tmp_path / "vel")
    assert (tmp_path / "vel.svg").exists() and len(fig.axes) == 1
    fig = plot_feedrate_profile(m, 0.089, 0.5, 20.0, tmp_path / "law")
    assert (tmp_path / "law.png").exists() and len(fig.axes) == 3
    np.testing.assert_allclose(fig.axes[0].lines[0].get_ydata(), m.v * 1e3, rtol=1e-12)
    assert float(fig.axes[2].lines[1].get_ydata()[0]) == pytest.approx(20000.0)


def test_bad_shape_is_invalid_input() -> None:
    m = _motion()
    bad = _Motion(m.t, m.qd[:, :5], m.qdd, m.qddd, m.v, m.a, m.j)
    with pytest.raises(InvalidInputError, match="motion.qd"):
        plot_joint_velocities(bad, kr16_2_limits())
