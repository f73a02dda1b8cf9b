"""Input and output at the edge of the library: files speak mm, the library speaks metres.

- :mod:`nurbsplan.io.curve_files`: the TOML / JSON curve format (``degree``, ``knots``,
  ``control_points_mm``, ``weights``), written and read back losslessly;
- :mod:`nurbsplan.io.dxf`: SPLINE entities of DXF drawings (through ezdxf);
- :func:`load_curve`: one reader for all of them and the built-in curves (``star``).
"""

from __future__ import annotations

from nurbsplan.io.loader import load_curve

__all__ = ["load_curve"]
