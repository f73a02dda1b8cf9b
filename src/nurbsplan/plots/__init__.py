"""Figures (edge package: the numerics never import it).

- :mod:`nurbsplan.plots.kinematics`: the paper's Fig. 3 (joint accelerations and jerks against
  their limits), joint velocities, the feedrate / tangential acceleration / jerk profile;
- :mod:`nurbsplan.plots.simulation`: the paper's Fig. 2 (desired and actual TCP paths with two
  enlarged regions, contour error against time);
- :mod:`nurbsplan.plots.feedrate`: feedrate along the path, variable against constant, under the
  velocity-limit curve.

Every figure is written as PNG and SVG by :func:`save_figure`; :func:`png_bytes` renders one
for embedding in the HTML report.
"""

from __future__ import annotations

import io
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from matplotlib.figure import Figure  # noqa: E402

#: Resolution of the PNG files (dots per inch).
PNG_DPI = 150


def save_figure(fig: Figure, path: str | Path) -> tuple[Path, Path]:
    """Write ``fig`` as ``path.png`` (:data:`PNG_DPI`) and ``path.svg``; return both paths.

    A ``.png`` or ``.svg`` suffix on ``path`` is dropped; missing parent folders are created.
    """
    base = Path(path)
    if base.suffix in (".png", ".svg"):
        base = base.with_suffix("")
    base.parent.mkdir(parents=True, exist_ok=True)
    png, svg = base.with_suffix(".png"), base.with_suffix(".svg")
    fig.savefig(png, dpi=PNG_DPI)
    fig.savefig(svg)
    return png, svg


def png_bytes(fig: Figure, dpi: int = PNG_DPI) -> bytes:
    """``fig`` as PNG file content."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def svg_text(fig: Figure) -> str:
    """``fig`` as SVG file content."""
    buf = io.StringIO()
    fig.savefig(buf, format="svg")
    return buf.getvalue()
