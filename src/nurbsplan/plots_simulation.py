"""Fig. 2 of the paper: desired and actual TCP paths with two enlarged regions, and the contour
error against time (edge module: the numerics never import it).

The upper panel shows the desired (time-synchronised) and the actual TCP path in one plane of the
base frame (mm), with two insets: the start, where the actual TCP begins offset from the desired
start, and the place of the largest contour error after the initial transient. The lower panel
plots the contour error (um, logarithmic) against time with the end of the transient marked.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from nurbsplan.dynamics.contour import ContourReport  # noqa: E402
from nurbsplan.dynamics.simulate import SimulationResult  # noqa: E402
from nurbsplan.errors import InvalidInputError  # noqa: E402

PLANES = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}
"""Base-frame coordinate pairs the path panel can show."""

INSET_MARGIN = 6.0
"""Half-width of an inset window in multiples of the error it shows (at least 20 um)."""


def _window(ax: Axes, centre: np.ndarray, half: float) -> None:
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_aspect("equal", adjustable="box")
    ax.tick_params(labelsize=6)


def plot_contour_tracking(
    result: SimulationResult, report: ContourReport, plane: str = "xy", title: str | None = None
) -> Figure:
    """Draw Fig. 2 for a simulated motion and its contour report.

    Parameters
    ----------
    result : SimulationResult
        Actual and desired TCP positions (base frame, m).
    report : ContourReport
        Contour errors of ``result`` (same samples).
    plane : {"xy", "xz", "yz"}
        Base-frame plane of the path panel (default ``"xy"``, the paper scenario's curve plane).
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    if plane not in PLANES:
        raise InvalidInputError(f"plane is {plane!r}; expected one of {sorted(PLANES)}")
    if report.error.shape != result.t.shape:
        raise InvalidInputError(
            f"report has {report.error.shape[0]} samples, result {result.t.shape[0]}; "
            "expected the same"
        )
    i, j = PLANES[plane]
    desired = result.tcp_desired[:, [i, j]] * 1e3
    actual = result.tcp[:, [i, j]] * 1e3
    fig, (ax_path, ax_err) = plt.subplots(
        2, 1, figsize=(7.0, 8.5), gridspec_kw={"height_ratios": [2.2, 1.0]}
    )
    labels = "xyz"
    ax_path.plot(desired[:, 0], desired[:, 1], "-", color="tab:blue", lw=1.2, label="desired")
    ax_path.plot(actual[:, 0], actual[:, 1], "--", color="tab:red", lw=1.0, label="actual")
    ax_path.set_xlabel(f"{labels[i]} (mm)")
    ax_path.set_ylabel(f"{labels[j]} (mm)")
    ax_path.set_aspect("equal", adjustable="datalim")
    ax_path.legend(loc="lower left", fontsize=8)

    # Place the insets on the side away from the path's centre.
    lo, hi = desired.min(axis=0), desired.max(axis=0)
    span = hi - lo
    ax_path.set_xlim(lo[0] - 0.9 * span[0], hi[0] + 0.9 * span[0])
    ax_path.set_ylim(lo[1] - 0.1 * span[1], hi[1] + 0.1 * span[1])
    offset_mm = float(np.linalg.norm(actual[0] - desired[0]))
    k = report.max_after_index
    insets = [
        ("start", 0, max(INSET_MARGIN * offset_mm / 3.0, 0.02), [0.02, 0.55, 0.3, 0.42]),
        (
            f"max after transient: {report.max_after_transient * 1e6:.2f} um "
            f"at t = {result.t[k]:.3f} s",
            k,
            max(INSET_MARGIN * report.max_after_transient * 1e3, 0.02),
            [0.68, 0.55, 0.3, 0.42],
        ),
    ]
    for label, index, half, bounds in insets:
        inset = ax_path.inset_axes(bounds)
        inset.plot(desired[:, 0], desired[:, 1], "-", color="tab:blue", lw=1.2)
        inset.plot(actual[:, 0], actual[:, 1], "--", color="tab:red", lw=1.0)
        inset.plot(*actual[index], "o", color="tab:red", ms=3)
        inset.plot(*desired[index], "o", color="tab:blue", ms=3)
        _window(inset, actual[index], half)
        inset.set_title(label, fontsize=7)
        ax_path.indicate_inset_zoom(inset, edgecolor="0.4")

    error_um = np.maximum(report.error * 1e6, 1e-6)
    ax_err.semilogy(result.t, error_um, color="tab:red", lw=1.0, label="contour error")
    ax_err.semilogy(
        result.t, np.maximum(result.cartesian_error * 1e6, 1e-6), color="0.5", lw=0.8,
        ls=":", label="tracking error",
    )
    ax_err.axvline(report.transient_end, color="0.3", ls="--", lw=0.8)
    ax_err.annotate(
        f"transient ends {report.transient_end:.2f} s", (report.transient_end, error_um.max()),
        fontsize=7, ha="left", va="top", xytext=(4, 0), textcoords="offset points",
    )
    ax_err.plot(result.t[k], report.max_after_transient * 1e6, "o", color="k", ms=4)
    ax_err.set_xlabel("t (s)")
    ax_err.set_ylabel("error (um)")
    ax_err.legend(loc="upper right", fontsize=8)
    ax_err.grid(True, which="both", lw=0.3)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def save_figure(fig: Figure, stem: str | Path) -> tuple[Path, Path]:
    """Write ``fig`` as ``stem.png`` (200 dpi) and ``stem.svg``; return both paths."""
    stem = Path(stem)
    png, svg = stem.with_suffix(".png"), stem.with_suffix(".svg")
    fig.savefig(png, dpi=200)
    fig.savefig(svg)
    return png, svg
