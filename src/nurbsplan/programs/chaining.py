"""Chaining loose elements (lines, arcs, splines) end to end into contours.

A drawing stores a pocket as separate entities in any order and direction; a tool path needs
them joined head to tail. :func:`chain_moves` does this greedily (the rule is stated there),
closing gaps up to a tolerance by moving the joining end of the incoming element onto the
contour, and recognises closed contours. It works on the plain
:class:`~nurbsplan.programs.moves.Move` data only: points are ``(x, y, z)`` tuples in metres.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial import cKDTree

from nurbsplan.programs.moves import Arc, Geometry, Line, Move, Point, Spline

#: Chords shorter than this (m) count as coincident ends when an arc's start is moved onto its
#: own end (it becomes a full circle); 1e-15 m is round-off on coordinates of metres.
_COINCIDENT_M = 1e-15


@dataclass(frozen=True)
class Contour:
    """Feed moves joined end to end: each move starts exactly where the previous one ends.

    Attributes
    ----------
    moves : tuple of Move
        In cutting order.
    closed : bool
        True when the last move ends exactly at the first one's start.
    """

    moves: tuple[Move, ...]
    closed: bool

    @property
    def start(self) -> Point:
        """Start point of the first move (m)."""
        return start_point(self.moves[0].geometry)

    @property
    def end(self) -> Point:
        """End point of the last move (m)."""
        return end_point(self.moves[-1].geometry)


@dataclass(frozen=True)
class Chaining:
    """The result of :func:`chain_moves`.

    Attributes
    ----------
    contours : tuple of Contour
        In the order of their first element in the input.
    largest_gap : float
        The largest distance (m) between two ends that were joined by snapping (0 when every
        joint met exactly), closing joints included.
    """

    contours: tuple[Contour, ...]
    largest_gap: float


def start_point(geometry: Geometry) -> Point:
    """The point (m) where ``geometry`` starts."""
    if isinstance(geometry, Spline):
        return geometry.control_points[0]  # a clamped NURBS interpolates its end points
    return geometry.start


def end_point(geometry: Geometry) -> Point:
    """The point (m) where ``geometry`` ends."""
    if isinstance(geometry, Spline):
        return geometry.control_points[-1]
    return geometry.end


def reversed_move(move: Move) -> Move:
    """The move traversed the other way: its geometry (:func:`reversed_geometry`) and its
    tool axis ends swapped."""
    axis = None if move.tool_axis is None else (move.tool_axis[1], move.tool_axis[0])
    return replace(move, geometry=reversed_geometry(move.geometry), tool_axis=axis)


def reversed_geometry(geometry: Geometry) -> Geometry:
    """The same element traversed the other way.

    A line swaps its ends; an arc swaps its ends and flips its normal (counter-clockwise about
    ``-n`` is clockwise about ``n``) and its axial travel; a spline reverses its control
    points and weights and maps its knots by ``u -> a + b - u`` over its domain ``[a, b]``
    (The NURBS Book, section 6.1, curve reversal).
    """
    if isinstance(geometry, Line):
        return Line(geometry.end, geometry.start)
    if isinstance(geometry, Arc):
        nx, ny, nz = geometry.normal
        a = geometry.axial  # along -n from the old end back to the old start: the same a
        cx, cy, cz = geometry.centre
        return replace(
            geometry,
            start=geometry.end,
            end=geometry.start,
            centre=(cx + a * nx, cy + a * ny, cz + a * nz),  # in the plane of the new start
            normal=(-nx, -ny, -nz),
        )
    knots = geometry.knots
    total = knots[0] + knots[-1]
    return Spline(
        geometry.degree,
        tuple(total - k for k in reversed(knots)),
        tuple(reversed(geometry.control_points)),
        tuple(reversed(geometry.weights)),
    )


def with_start(geometry: Geometry, point: Point) -> Geometry:
    """``geometry`` with its start moved onto ``point`` (a snapped gap).

    A line or spline moves its first point (a clamped spline's first control point is its
    start). An arc keeps its end and normal and moves its centre to the nearest point, in the
    plane of the new start, that is equidistant from the new start and the end, so that it
    stays an exact circular arc; an out-of-plane gap becomes axial travel. A full circle
    (start equal to end) is translated as a whole.
    """
    if isinstance(geometry, Line):
        return Line(point, geometry.end)
    if isinstance(geometry, Spline):
        return replace(geometry, control_points=(point, *geometry.control_points[1:]))
    return _arc_with_start(geometry, point)


def with_end(geometry: Geometry, point: Point) -> Geometry:
    """``geometry`` with its end moved onto ``point`` (see :func:`with_start`)."""
    return reversed_geometry(with_start(reversed_geometry(geometry), point))


def _arc_with_start(arc: Arc, point: Point) -> Arc:
    n = np.array(arc.normal)
    old_start, new_start = np.array(arc.start), np.array(point)
    end, centre = np.array(arc.end), np.array(arc.centre)
    if arc.start == arc.end:  # a full circle
        return replace(arc, start=point, end=point, centre=_point(centre + new_start - old_start))
    axial = float((end - new_start) @ n)
    end_in_plane = end - axial * n
    centre_in_plane = centre - float((centre - new_start) @ n) * n
    chord = end_in_plane - new_start
    bisector = np.cross(n, chord)
    length = float(np.linalg.norm(bisector))
    if length <= _COINCIDENT_M:  # the new start meets the end: the arc becomes a full circle
        return replace(arc, start=point, end=point, centre=_point(centre_in_plane), axial=0.0)
    bisector /= length
    middle = 0.5 * (new_start + end_in_plane)
    new_centre = middle + float((centre_in_plane - middle) @ bisector) * bisector
    return replace(arc, start=point, centre=_point(new_centre), axial=axial)


def closes_itself(geometry: Geometry, tolerance: float) -> bool:
    """Whether one element is a closed contour by itself: its ends within ``tolerance``.

    A line never is (a line that short is degenerate); an arc only when it is a full circle
    or sweeps more than half a turn (a tiny arc's ends are close too, but it is no loop).
    """
    gap = _distance(start_point(geometry), end_point(geometry))
    if isinstance(geometry, Line) or gap > tolerance:
        return False
    if isinstance(geometry, Arc) and gap > 0.0:
        u = np.subtract(geometry.start, geometry.centre)
        v = np.subtract(geometry.end, geometry.centre)
        turn = float(np.cross(u, v) @ np.array(geometry.normal))
        return bool(turn < 0.0 or (turn == 0.0 and u @ v < 0.0))  # beyond half a turn
    return True


def _point(values: np.ndarray) -> Point:
    return (float(values[0]), float(values[1]), float(values[2]))


def _distance(a: Point, b: Point) -> float:
    return float(np.linalg.norm(np.subtract(a, b)))


def chain_moves(moves: Sequence[Move], tolerance: float) -> Chaining:
    """Join ``moves`` end to end into contours.

    Rule (greedy nearest end, deterministic): the first unused move in input order starts a
    contour in its own direction. The contour grows at its end: among the unused moves with an
    end within ``tolerance`` of the contour's end, the nearest one is appended (ties: the
    earliest in input order, its start before its end), reversed when it is its end that meets
    the contour. When the contour's own start is at least as near as that candidate, the
    contour is closed instead. When nothing is within reach, it grows at its start the same
    way (prepending), so an open chain entered in the middle is found whole. A move whose ends
    are within ``tolerance`` of each other (a circle, a closed spline) is a closed contour
    by itself. Every joined gap is closed by moving the incoming move's end onto the contour
    (:func:`with_start`, :func:`with_end`); a closing gap moves the last move's end.

    Parameters
    ----------
    moves : sequence of Move
        Feed moves in drawing order.
    tolerance : float
        Largest gap (m) closed by snapping; ends further apart start a new contour.

    Returns
    -------
    Chaining
        The contours and the largest gap closed.

    Notes
    -----
    End points are looked up in a k-d tree (:class:`scipy.spatial.cKDTree`), so the cost is
    about ``n log n`` for ``n`` moves of an ordinary drawing.
    """
    n = len(moves)
    if n == 0:
        return Chaining((), 0.0)
    ends = np.array(
        [p for m in moves for p in (start_point(m.geometry), end_point(m.geometry))], float
    )
    tree = cKDTree(ends)
    used = np.zeros(n, dtype=bool)
    contours: list[Contour] = []
    largest = 0.0

    def nearest(point: Point) -> tuple[int, float] | None:
        """The unused end nearest to ``point`` within the tolerance: (end index, distance)."""
        found = tree.query_ball_point(point, tolerance)
        best: tuple[float, int] | None = None
        for index in found:
            if used[index // 2]:
                continue
            candidate = (float(np.linalg.norm(ends[index] - point)), index)
            if best is None or candidate < best:
                best = candidate
        return None if best is None else (best[1], best[0])

    for first in range(n):
        if used[first]:
            continue
        used[first] = True
        chain = [moves[first]]
        closed = closes_itself(chain[0].geometry, tolerance)
        if closed:
            start, end = start_point(chain[0].geometry), end_point(chain[0].geometry)
            largest = max(largest, _distance(start, end))
            chain[0] = _snapped_end(chain[0], start)
        while not closed:
            head = end_point(chain[-1].geometry)
            found = nearest(head)
            close_gap = _distance(head, start_point(chain[0].geometry))
            reach = close_gap <= tolerance and len(chain) > 1
            if reach and (found is None or close_gap <= found[1]):
                closed = True
                largest = max(largest, close_gap)
                chain[-1] = _snapped_end(chain[-1], start_point(chain[0].geometry))
                break
            if found is None:
                break
            index, gap = found
            used[index // 2] = True
            largest = max(largest, gap)
            move = moves[index // 2]
            move = move if index % 2 == 0 else reversed_move(move)
            chain.append(replace(move, geometry=with_start(move.geometry, head)))
        while not closed:
            tail = start_point(chain[0].geometry)
            found = nearest(tail)
            if found is None:
                break
            index, gap = found
            used[index // 2] = True
            largest = max(largest, gap)
            move = moves[index // 2]
            move = move if index % 2 == 1 else reversed_move(move)
            chain.insert(0, replace(move, geometry=with_end(move.geometry, tail)))
            close_gap = _distance(start_point(chain[0].geometry), end_point(chain[-1].geometry))
            if close_gap <= tolerance:
                closed = True
                largest = max(largest, close_gap)
                chain[-1] = _snapped_end(chain[-1], start_point(chain[0].geometry))
        contours.append(Contour(tuple(chain), closed))
    return Chaining(tuple(contours), largest)


def _snapped_end(move: Move, point: Point) -> Move:
    if end_point(move.geometry) == point:
        return move
    return replace(move, geometry=with_end(move.geometry, point))
