"""Feedrate along the path: the variable plan against the constant one, under the
velocity-limit curve (issue 7's figure)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from nurbsplan.errors import InvalidInputError  # noqa: E402


def plot_feedrate_along_path(
    plans: Sequence[tuple[str, Any, Any]],
    limit_curve: Any | None = None,
    title: str = "",
) -> Figure:
    """Feedrate (mm/s) against arc length (mm) for several plans.

    Parameters
    ----------
    plans : sequence of (label, s, sd)
        Arc length (m) and feedrate (m/s) samples of each plan, shape (n,) each.
    limit_curve : VelocityLimitCurve, optional
        Drawn as the pointwise speed bound from every limit (``limit``: velocity, acceleration
        at zero path acceleration, jerk at zero path acceleration and jerk), and its part that
        holds for any path acceleration (``hard``).
    """
    fig, ax = plt.subplots(figsize=(9, 4.5), constrained_layout=True)
    if limit_curve is not None:
        s = np.asarray(limit_curve.s) * 1e3
        ax.fill_between(s, np.asarray(limit_curve.limit) * 1e3, color="0.85", lw=0,
                        label="velocity-limit curve (all limits)")
        hard = np.asarray(limit_curve.hard) * 1e3
        if np.all(np.isfinite(hard)):
            ax.plot(s, hard, color="0.55", lw=0.8, ls=":", label="joint-velocity / F_max bound")
    for k, (label, s_plan, sd) in enumerate(plans):
        s_arr, sd_arr = np.asarray(s_plan), np.asarray(sd)
        if s_arr.shape != sd_arr.shape:
            raise InvalidInputError(
                f"plan {label!r}: s has shape {s_arr.shape} but sd {sd_arr.shape}; expected equal"
            )
        ax.plot(s_arr * 1e3, sd_arr * 1e3, color=f"C{k}", lw=1.2, label=label)
    ymax = max(float(np.max(np.asarray(sd))) for _, _, sd in plans) if plans else 1.0
    ax.set_ylim(0, 1.6 * ymax * 1e3)
    ax.set_xlabel("arc length s (mm)")
    ax.set_ylabel("feedrate (mm/s)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    if title:
        ax.set_title(title)
    return fig
