"""``nurbsplan inspect PATH|star``: describe a tool path.

Prints the degree, the number of control points, the length, the curvature peaks (arc-length
position and radius) and the bounding box, in mm; ``--json`` prints the same as one JSON object
on stdout. :func:`describe` builds the data and :func:`format_text` renders it, so further
sections (feedrate results, say) are added by putting more keys into the dictionary and more
lines into the text.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from nurbsplan.arclength import arc_length, curvature_peaks
from nurbsplan.io import load_curve
from nurbsplan.nurbs import NurbsCurve, bounding_box

NAME = "inspect"
HELP = "describe a curve: degree, control points, length, curvature peaks, bounding box (mm)"

MM_PER_M = 1000.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``inspect`` options to ``parser``."""
    parser.add_argument(
        "curve",
        metavar="PATH|star",
        help="a curve file (.toml, .json, .dxf) or a built-in curve name (star)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    parser.add_argument(
        "--spline",
        metavar="INDEX|HANDLE",
        default=None,
        help="for DXF files holding several SPLINE entities: the 0-based index, or the handle "
        "(write #30 for a handle made of digits)",
    )


def run(args: argparse.Namespace) -> int:
    """Load the curve, describe it and print the description; return the exit code."""
    curve = load_curve(args.curve, spline=parse_spline(args.spline))
    data = describe(curve, source=args.curve)
    print(json.dumps(data, indent=2) if args.json else format_text(data))
    return 0


def parse_spline(value: str | None) -> int | str | None:
    """``"3"`` -> index 3; ``"2F"`` or ``"#30"`` -> handle; ``None`` stays ``None``."""
    if value is None:
        return None
    if value.isdigit():
        return int(value)
    return value.removeprefix("#")


def describe(curve: NurbsCurve, source: str) -> dict[str, Any]:
    """Return the description of ``curve`` as JSON-ready data (lengths in mm).

    Keys: ``source``, ``degree``, ``control_points`` (count), ``knot_spans``, ``domain``,
    ``length_mm``, ``curvature_peaks`` (list of ``{u, s_mm, radius_mm}``),
    ``min_radius_mm`` (``null`` without peaks), ``bounding_box_mm`` (``{min, max}``).
    """
    arc = arc_length(curve)
    peaks = curvature_peaks(curve, arc)
    low, high = bounding_box(curve)
    radii = [float(r) * MM_PER_M for r in peaks.radius]
    return {
        "source": source,
        "degree": curve.degree,
        "control_points": curve.n_control_points,
        "knot_spans": len(curve.breakpoints) - 1,
        "domain": list(curve.domain),
        "length_mm": arc.length * MM_PER_M,
        "curvature_peaks": [
            {"u": float(u), "s_mm": float(s) * MM_PER_M, "radius_mm": r}
            for u, s, r in zip(peaks.u, peaks.s, radii, strict=True)
        ],
        "min_radius_mm": min(radii) if radii else None,
        "bounding_box_mm": {
            "min": (low * MM_PER_M).tolist(),
            "max": (high * MM_PER_M).tolist(),
        },
    }


def format_text(data: dict[str, Any]) -> str:
    """Render :func:`describe`'s data as aligned lines for a terminal."""
    box = data["bounding_box_mm"]
    extent = ", ".join(
        f"{axis} [{lo:.3f}, {hi:.3f}]"
        for axis, lo, hi in zip("xyz", box["min"], box["max"], strict=True)
    )
    lines = [
        f"curve            {data['source']}",
        f"degree           {data['degree']}",
        f"control points   {data['control_points']}",
        f"knot spans       {data['knot_spans']} (u in [{data['domain'][0]:g}, "
        f"{data['domain'][1]:g}])",
        f"length           {data['length_mm']:.6f} mm",
        f"bounding box     {extent} mm",
    ]
    peaks = data["curvature_peaks"]
    if not peaks:
        lines.append("curvature peaks  none (constant curvature)")
    else:
        lines.append(
            f"curvature peaks  {len(peaks)}; smallest radius {data['min_radius_mm']:.3f} mm"
        )
        lines.append(f"  {'s (mm)':>12}  {'radius (mm)':>12}  {'u':>10}")
        lines += [f"  {p['s_mm']:12.3f}  {p['radius_mm']:12.3f}  {p['u']:10.6f}" for p in peaks]
    return "\n".join(lines)
