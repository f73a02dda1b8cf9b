"""The geometry of one G-code motion from its line's words and the modal state.

Pure construction of :class:`~nurbsplan.programs.moves.Line` end points, :class:`Arc` values
(G2/G3), Bezier :class:`Spline` values (G5, G5.1), the NURBS of a G5.2 ... G5.3 block
(:class:`NurbsBlock`), in metres, with LinuxCNC's rules and checks, and the tool vector of a
G0/G1 (:func:`tool_vector`); the interpreter (:mod:`nurbsplan.programs.gcode`) keeps the modal
state and emits the moves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from nurbsplan.geometry.nurbs import MAX_COORDINATE_M, MIN_EXTENT_M
from nurbsplan.programs.gcode_codes import Block
from nurbsplan.programs.gcode_geometry import (
    Plane,
    Units,
    centre_from_radius,
    check_centre,
    linuxcnc_knots,
)
from nurbsplan.programs.gcode_words import Word, gcode_error
from nurbsplan.programs.moves import Arc, Point, Spline

#: Largest number of turns (P) of one arc.
MAX_ARC_TURNS = 10_000

#: Largest order L of a G5.2 NURBS (degree 15).
MAX_NURBS_ORDER = 16

#: Tool vectors closer than this angle (rad) are the same axis: 1 nrad, far above the
#: round-off of normalising one vector written with other digits (``I1 J1 K1``, ``I2 J2 K2``)
#: and far below any orientation a program means to change.
TOOL_AXIS_ATOL_RAD = 1e-9


@dataclass(frozen=True)
class Modes:
    """The modal state the geometry of a motion depends on."""

    units: Units
    plane: Plane
    incremental: bool
    arc_incremental: bool


def length(word: Word, units: Units) -> float:
    """The word's number as a length in metres (one rounding of the exact product)."""
    return float(word.value * units.metres)


def check_point(point: Point, where: str, word: str) -> Point:
    """Return ``point`` (m) if every coordinate is within ``nurbs.MAX_COORDINATE_M``."""
    for axis, value in zip("XYZ", point, strict=True):
        if not abs(value) <= MAX_COORDINATE_M:
            bound = f"{MAX_COORDINATE_M * 1e3:.0e}".replace("e+0", "e")
            raise gcode_error(where, word, f"the {axis} coordinate {value * 1e3:.6g} mm is "
                              f"beyond {bound} mm", f"|coordinate| <= {bound} mm")  # fmt: skip
    return point


def target(block: Block, start: Point, modes: Modes) -> Point:
    """The end point (m) of the line's X, Y, Z words: absolute (G90) or from ``start`` (G91)."""
    p = list(start)
    for axis, letter in enumerate("XYZ"):
        word = block.words.get(letter)
        if word is not None:
            value = length(word, modes.units)
            p[axis] = p[axis] + value if modes.incremental else value
            check_point((p[0], p[1], p[2]), block.where, word.name)
    return (p[0], p[1], p[2])


def tool_vector(block: Block, label: str) -> Point | None:
    """The unit tool axis of a G0/G1 line's I J K words (tool centre point control type 2,
    as Fanuc's G43.5): from the tool tip towards the spindle, in the program's coordinates.

    The vector is a direction, not a distance: G20/G21 and G90/G91 do not change it, and its
    length does not matter. None when the line has no I, J or K.

    Raises
    ------
    InvalidInputError
        Only some of I, J and K given (naming the first given and the missing letters), or a
        zero or non-finite vector.
    """
    words = block.words
    given = [words[letter] for letter in "IJK" if letter in words]
    if not given:
        return None
    if len(given) < 3:
        missing = " and ".join(letter for letter in "IJK" if letter not in words)
        raise gcode_error(block.where, given[0].name, f"a tool vector on {label} without "
                          f"{missing}", "all three of I, J and K (the tool axis) on a G0 or "
                          "G1 that gives any of them")  # fmt: skip
    i, j, k = (float(w.value) for w in given)
    norm = math.hypot(i, j, k)
    shown = " ".join(w.name for w in given)
    if not (math.isfinite(norm) and norm > 0):
        raise gcode_error(block.where, given[0].name, f"the tool vector {shown} has length "
                          f"{norm!r}", "a nonzero direction (I J K from the tool tip towards "
                          "the spindle)")  # fmt: skip
    axis = (i / norm, j / norm, k / norm)
    if not all(math.isfinite(x) for x in axis):
        raise gcode_error(block.where, given[0].name, f"the tool vector {shown} does not "
                          "normalise to a finite direction", "a nonzero direction")  # fmt: skip
    return axis


def axis_angle(a: Point, b: Point) -> float:
    """The angle (rad) between the unit vectors ``a`` and ``b``, accurate near 0."""
    cross = (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
    return math.atan2(math.hypot(*cross), a[0] * b[0] + a[1] * b[1] + a[2] * b[2])


def modal_tool_axis(block: Block, label: str, current: Point | None, start: Point,
                    end: Point) -> Point | None:
    """The tool axis in effect after a G0/G1 line from ``start`` to ``end`` (m): its tool
    vector if it gives one, else ``current``.

    Raises
    ------
    InvalidInputError
        What :func:`tool_vector` refuses, and a vector that turns the axis in effect by more
        than :data:`TOOL_AXIS_ATOL_RAD` on a move that goes nowhere (``end`` within
        ``nurbs.MIN_EXTENT_M`` of ``start``): a reorientation in place, which a path planner
        cannot follow (the move is dropped, and the axis would jump at a joint).
    """
    axis = tool_vector(block, label)
    if axis is None:
        return current
    if current is not None and math.dist(start, end) <= MIN_EXTENT_M:
        angle = axis_angle(current, axis)
        if angle > TOOL_AXIS_ATOL_RAD:
            raise gcode_error(block.where, block.words["I"].name, f"the tool axis turns by "
                              f"{math.degrees(angle):.6g} deg on a {label} that does not move "
                              "(a reorientation in place is not supported)", "the new tool "
                              "vector on a move to another point")  # fmt: skip
    return axis


def arc(code: str, block: Block, label: str, start: Point, end: Point, modes: Modes) -> Arc:
    """The G2 (clockwise) or G3 arc of the line, in the selected plane.

    Centre format: the offsets of the two in-plane axes (I J in G17, I K in G18, J K in G19),
    from the start (G91.1) or absolute (G90.1, both required), checked with
    :func:`~nurbsplan.programs.gcode_geometry.check_centre`; an end equal to the start in the
    plane is a full circle. Radius format:
    :func:`~nurbsplan.programs.gcode_geometry.centre_from_radius`.
    ``P`` turns (default 1) give ``Arc.turns = P - 1``; the axis word normal to the plane
    makes a helix (``Arc.axial``). A centre-format end within ``nurbs.MIN_EXTENT_M`` of the
    start in the plane is moved onto it (a full circle, not a vanishing arc); the caller
    continues from ``Arc.end``.
    """
    plane, words, where = modes.plane, block.words, block.where
    a, b, c = plane.a, plane.b, plane.c
    letters = ("IJK"[a], "IJK"[b])
    offsets = " and ".join(sorted(letters))
    if "IJK"[c] in words:
        raise gcode_error(where, words["IJK"[c]].name, f"a {'IJK'[c]} offset with an arc in "
                          f"the {plane.name} plane ({plane.code})", f"{offsets} offsets")
    radius = words.get("R")
    has_offsets = any(letter in words for letter in letters)
    if radius is not None and has_offsets:
        raise gcode_error(where, radius.name, "both a radius R and centre offsets",
                          "either R or centre offsets")  # fmt: skip
    if radius is None and not has_offsets:
        raise gcode_error(where, label, "an arc without R, I, J or K",
                          "R (radius format) or centre offsets (centre format)")  # fmt: skip
    turns = _turns(block)
    s_ab, e_ab = (start[a], start[b]), (end[a], end[b])
    if radius is not None:
        if math.dist(s_ab, e_ab) <= MIN_EXTENT_M:
            raise gcode_error(where, radius.name, "a radius-format arc ending where it starts "
                              "(a full circle has no unique centre)", f"{offsets} centre "
                              "offsets for a full circle")  # fmt: skip
        centre_ab = centre_from_radius(s_ab, e_ab, length(radius, modes.units), code == "G2",
                                       modes.units, where, radius.name)  # fmt: skip
        culprit = radius.name
    else:
        centre_ab = _centre(block, s_ab, letters, label, modes)
        check_centre(s_ab, e_ab, centre_ab, modes.units, where, label)
        culprit = next(words[x].name for x in letters if x in words)
        if math.dist(s_ab, e_ab) <= MIN_EXTENT_M:  # a full circle, despite round-off
            snapped = list(end)
            snapped[a], snapped[b] = s_ab
            end = (snapped[0], snapped[1], snapped[2])
    centre = list(start)
    centre[a], centre[b] = centre_ab
    sign = 1.0 if code == "G3" else -1.0
    normal = [0.0, 0.0, 0.0]
    normal[c] = sign
    return Arc(start, end, check_point((centre[0], centre[1], centre[2]), where, culprit),
               (normal[0], normal[1], normal[2]), turns - 1,
               (end[c] - start[c]) * sign + 0.0)  # fmt: skip


def _centre(block: Block, start: tuple[float, float], letters: tuple[str, str], label: str,
            modes: Modes) -> tuple[float, float]:  # fmt: skip
    values = []
    for origin, letter in zip(start, letters, strict=True):
        word = block.words.get(letter)
        if modes.arc_incremental:
            values.append(origin + (length(word, modes.units) if word is not None else 0.0))
        elif word is None:
            raise gcode_error(block.where, label, f"{letter} missing with absolute arc centres "
                              "(G90.1)", f"both {letters[0]} and {letters[1]} with G90.1")
        else:
            values.append(length(word, modes.units))
    return values[0], values[1]


def _turns(block: Block) -> int:
    word = block.words.get("P")
    if word is None:
        return 1
    if word.value != word.value.to_integral_value() or not 1 <= word.value <= MAX_ARC_TURNS:
        raise gcode_error(block.where, word.name, "the number of turns is not an integer from "
                          f"1 to {MAX_ARC_TURNS}", "P1 (one turn, the default), P2, ...")
    return int(word.value)


def _xy_only(block: Block, label: str, code: str, plane: Plane) -> None:
    if plane.code != "G17":
        raise gcode_error(block.where, label, f"{code} in the {plane.name} plane "
                          f"({plane.code})", f"G17: LinuxCNC defines {code} in the XY "
                          "plane")  # fmt: skip
    if "Z" in block.words:
        raise gcode_error(block.where, block.words["Z"].name, f"a Z word with {code} (the "
                          "curve lies in the XY plane)", "X and Y words only")  # fmt: skip


def cubic(block: Block, label: str, start: Point, end: Point, modes: Modes,
          tangent: tuple[float, float] | None) -> tuple[Spline, tuple[float, float]]:  # fmt: skip
    """G5: the Bezier cubic ``start, start + (I, J), end + (P, Q), end`` and its ``(P, Q)``.

    Without I and J the first offset is ``-(P, Q)`` of the previous G5, ``tangent`` (the
    curve continues tangentially); that needs a G5 just before.
    """
    words, where, units = block.words, block.where, modes.units
    _xy_only(block, label, "G5", modes.plane)
    if "P" not in words or "Q" not in words:
        raise gcode_error(where, label, "G5 needs both P and Q", "G5 X- Y- <I- J-> P- Q-")
    if ("I" in words) != ("J" in words):
        given = words["I"] if "I" in words else words["J"]
        raise gcode_error(where, given.name, "only one of I and J", "both, or neither")
    if "I" in words:
        i, j = length(words["I"], units), length(words["J"], units)
    elif tangent is None:
        raise gcode_error(where, label, "I and J omitted but the previous move is not a G5",
                          "I and J on the first G5 of a series")  # fmt: skip
    else:
        i, j = -tangent[0], -tangent[1]
    p, q = length(words["P"], units), length(words["Q"], units)
    z = start[2]
    points = (start, check_point((start[0] + i, start[1] + j, z), where, label),
              check_point((end[0] + p, end[1] + q, z), where, label), end)  # fmt: skip
    return Spline(3, linuxcnc_knots(4, 4), points, (1.0,) * 4), (p, q)


def quadratic(block: Block, label: str, start: Point, end: Point, modes: Modes) -> Spline:
    """G5.1: the Bezier quadratic ``start, start + (I, J), end`` (a missing offset is 0)."""
    words, units = block.words, modes.units
    _xy_only(block, label, "G5.1", modes.plane)
    i = length(words["I"], units) if "I" in words else 0.0
    j = length(words["J"], units) if "J" in words else 0.0
    if i == 0 and j == 0:
        raise gcode_error(block.where, label, "G5.1 without a control point offset (I and J "
                          "missing or zero)", "I or J")  # fmt: skip
    middle = check_point((start[0] + i, start[1] + j, start[2]), block.where, label)
    return Spline(2, linuxcnc_knots(3, 3), (start, middle, end), (1.0,) * 3)


class NurbsBlock:
    """An open G5.2 ... G5.3 NURBS block (a workspace, filled line by line).

    LinuxCNC's rules (``Interp::convert_nurbs``, ``src/emc/rs274ngc/interp_convert.cc``):
    the current position is the first control point, of weight 1, or of weight P when the
    opening G5.2 line has P but no X Y; every further control point is an ``X- Y- P-`` line
    with a positive weight P; L sets the order (default 3; LinuxCNC reads any L below 3 as
    3, which this reader refuses as ambiguous); the block closes with G5.3, which needs at
    least L control points; the curve is
    :func:`~nurbsplan.programs.gcode_geometry.linuxcnc_knots`'s NURBS of degree L - 1, in the
    XY plane at the start's Z. Refused beyond LinuxCNC: a Z word (LinuxCNC ignores it) and
    G91 control points (LinuxCNC measures them from the block's start, not the previous
    point).

    Attributes
    ----------
    where : str
        ``"FILE:LINE"`` of the opening G5.2 line, the source of the move.
    points : list of Point
        Control points so far (m).
    weights : list of float
    order : int
    """

    def __init__(self, block: Block, label: str, start: Point, modes: Modes) -> None:
        if modes.plane.code != "G17":
            raise gcode_error(block.where, label, f"a NURBS block in the {modes.plane.name} "
                              f"plane ({modes.plane.code})", "G17: LinuxCNC's G5.2 is defined "
                              "in the XY plane")  # fmt: skip
        words = block.words
        has_xy = "X" in words or "Y" in words
        first = _weight(words["P"], block.where) if "P" in words and not has_xy else 1.0
        self.where = block.where
        self.points: list[Point] = [start]
        self.weights: list[float] = [first]
        self.order = 3
        self._add(block, modes, opening=True)

    def add(self, block: Block, modes: Modes) -> None:
        """Read a further line of the block (a control point, maybe a new L)."""
        self._add(block, modes, opening=False)

    def _add(self, block: Block, modes: Modes, opening: bool) -> None:
        words, where = block.words, block.where
        if "L" in words:
            self.order = _order(words["L"], where)
        if "Z" in words:
            raise gcode_error(where, words["Z"].name, "a Z word in a NURBS block (LinuxCNC "
                              "ignores it: the curve lies in the XY plane)", "X, Y and P words "
                              "only")  # fmt: skip
        if "X" not in words and "Y" not in words:
            if "P" in words and not opening:
                raise gcode_error(where, words["P"].name, "a weight without X and Y after the "
                                  "block's first line", "X- Y- P- control points")  # fmt: skip
            return
        if "X" not in words or "Y" not in words:
            given = words["X"] if "X" in words else words["Y"]
            raise gcode_error(where, given.name, "a control point needs both X and Y",
                              "X- Y- P- on every control point line")  # fmt: skip
        if modes.incremental:
            raise gcode_error(where, words["X"].name, "incremental (G91) control points: "
                              "LinuxCNC measures them from the block's start, not from the "
                              "previous point", "G90 in NURBS blocks")  # fmt: skip
        if "P" not in words:
            raise gcode_error(where, words["X"].name, "a control point without a weight P",
                              "P > 0 on every control point line (LinuxCNC requires it)")
        point = (length(words["X"], modes.units), length(words["Y"], modes.units),
                 self.points[0][2])  # fmt: skip
        self.points.append(check_point(point, where, words["X"].name))
        self.weights.append(_weight(words["P"], where))

    def close(self, block: Block, label: str) -> Spline:
        """The block's NURBS, at its G5.3 line."""
        n = len(self.points)
        if n < self.order:
            raise gcode_error(block.where, label, f"the NURBS block opened at {self.where} has "
                              f"{n} control points, the start point included", f"at least its "
                              f"order L = {self.order}")  # fmt: skip
        return Spline(self.order - 1, linuxcnc_knots(n, self.order), tuple(self.points),
                      tuple(self.weights))  # fmt: skip


def _weight(word: Word, where: str) -> float:
    if not word.value > 0:
        raise gcode_error(where, word.name, "a weight that is not positive", "P > 0")
    return float(word.value)


def _order(word: Word, where: str) -> int:
    value = word.value
    if value != value.to_integral_value() or not 3 <= value <= MAX_NURBS_ORDER:
        raise gcode_error(where, word.name, "the order is not an integer from 3 to "
                          f"{MAX_NURBS_ORDER} (LinuxCNC uses order 3 for any L below 3)",
                          f"L3 (quadratic, the default) to L{MAX_NURBS_ORDER}")  # fmt: skip
    return int(value)
