"""What the plan exports draw, computed once for SVG and DXF: wall bodies, door symbols, room labels.

The plan knows each wall by its *face*: the line the cameras saw, its
normal pointing into the room. A drawing shows walls as bodies with a
thickness, so each face is extruded away from the room by
``thickness_m``; where two opposite faces stand within ``partition_m`` of
each other (both sides of a partition) the body fills the space between
them instead. Door symbols are the opening's threshold and a quarter-circle
leaf swing; room labels carry the area and the axis-aligned dimensions.
All coordinates are world metres (x, y), as in ``floorplan.json``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mapper.plan import FloorPlan, inside_polygon


@dataclass(frozen=True)
class WallBody:
    """One wall piece drawn with its thickness.

    Attributes
    ----------
    wall : int
        Id of the plan wall.
    polygon : (4, 2) float64
        Closed outline (counter-clockwise), world metres.
    """

    wall: int
    polygon: np.ndarray


@dataclass(frozen=True)
class DoorSymbol:
    """A door: threshold across the opening, and a leaf swung 90 degrees into the room it was seen from.

    Attributes
    ----------
    door : int
    threshold : (2, 2) float64
        The opening's two jamb points on the wall face, world metres.
    hinge : (2,) float64
        The jamb the leaf turns about.
    leaf_end : (2,) float64
        The leaf's free end, open (a quarter circle from the other jamb).
    radius : float
        Door width, m.
    start_deg, end_deg : float
        The swing arc about ``hinge``, counter-clockwise from +x, degrees.
    """

    door: int
    threshold: np.ndarray
    hinge: np.ndarray
    leaf_end: np.ndarray
    radius: float
    start_deg: float
    end_deg: float


@dataclass(frozen=True)
class RoomLabel:
    """Where and what to write in a room: name, area, dimensions (and ceiling height when seen)."""

    room: int
    anchor: tuple[float, float]
    lines: tuple[str, ...]
    width_m: float
    depth_m: float


def wall_bodies(plan: FloorPlan, thickness_m: float = 0.1, partition_m: float = 0.3) -> list[WallBody]:
    """Every wall piece of ``plan`` as a closed rectangle behind its face."""
    bodies = []
    for wall in plan.walls:
        normal = np.asarray(wall.normal, np.float64)
        axis = 0 if abs(normal[0]) > abs(normal[1]) else 1
        sign = float(np.sign(normal[axis]))
        face = wall.offset * sign  # the face's coordinate along its axis
        depth = thickness_m
        for other in plan.walls:  # the other face of a partition, if any, within partition_m behind this one
            other_normal = np.asarray(other.normal, np.float64)
            if other.id == wall.id or np.sign(other_normal[axis]) != -sign or abs(other_normal[axis]) < 0.9:
                continue
            gap = (face - other.offset * -sign) * sign  # > 0: the other face is behind this one
            if 0 < gap <= partition_m and _overlaps(wall.segments, other.segments, axis):
                depth = gap / 2.0  # each face fills half, the two meet in the middle
        for xa, ya, xb, yb in wall.segments:
            lo, hi = sorted((ya, yb) if axis == 0 else (xa, xb))
            # An end at a corner runs on through the perpendicular wall's body, so that corners are solid.
            lo -= _corner_extension(plan, axis, face, lo, -1.0, thickness_m)
            hi += _corner_extension(plan, axis, face, hi, 1.0, thickness_m)
            back = face - sign * depth
            if axis == 0:
                corners = [(face, lo), (back, lo), (back, hi), (face, hi)]
            else:
                corners = [(lo, face), (lo, back), (hi, back), (hi, face)]
            bodies.append(WallBody(wall.id, _counter_clockwise(np.array(corners, np.float64))))
    return bodies


def door_symbols(plan: FloorPlan) -> list[DoorSymbol]:
    """Every door of ``plan``: threshold and a leaf opening into the room its wall was seen from."""
    normals = {w.id: np.asarray(w.normal, np.float64) for w in plan.walls}
    symbols = []
    for door in plan.doors:
        centre = np.asarray(door.center, np.float64)
        along = np.array([1.0, 0.0]) if door.axis == "x" else np.array([0.0, 1.0])
        half = door.width / 2.0
        hinge, latch = centre - half * along, centre + half * along
        into_room = normals.get(door.wall, np.array([-along[1], along[0]]))
        leaf_end = hinge + door.width * into_room
        start = np.degrees(np.arctan2(*(latch - hinge)[::-1]))
        end = np.degrees(np.arctan2(*(leaf_end - hinge)[::-1]))
        if (end - start) % 360.0 > 180.0:  # sweep the quarter counter-clockwise
            start, end = end, start
        symbols.append(DoorSymbol(door.id, np.array([hinge, latch]), hinge, leaf_end, float(door.width),
                                  float(start % 360.0), float(end % 360.0)))
    return symbols


def room_labels(plan: FloorPlan) -> list[RoomLabel]:
    """A label per room, anchored at the point inside it farthest from its outline."""
    labels = []
    for room in plan.rooms:
        polygon = np.asarray(room.polygon, np.float64)
        width, depth = (polygon.max(axis=0) - polygon.min(axis=0)).tolist()
        lines = [f"room {room.id}", f"{room.area_m2:.1f} m\u00b2", f"{width:.2f} \u00d7 {depth:.2f} m"]
        if room.ceiling_height is not None:
            lines.append(f"ceiling {room.ceiling_height:.2f} m")
        labels.append(RoomLabel(room.id, interior_point(polygon), tuple(lines), float(width), float(depth)))
    return labels


def interior_point(polygon: np.ndarray, step_m: float = 0.1) -> tuple[float, float]:
    """A point inside ``polygon`` (P, 2) far from its edges (for an L-shaped room its centroid may lie outside)."""
    lo, hi = polygon.min(axis=0), polygon.max(axis=0)
    xs = np.arange(lo[0] + step_m / 2, hi[0], step_m)
    ys = np.arange(lo[1] + step_m / 2, hi[1], step_m)
    if len(xs) == 0 or len(ys) == 0:
        centre = polygon.mean(axis=0)
        return float(centre[0]), float(centre[1])
    grid = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    inside = inside_polygon(grid, polygon)
    if not inside.any():
        centre = polygon.mean(axis=0)
        return float(centre[0]), float(centre[1])
    grid = grid[inside]
    a, b = polygon, np.roll(polygon, -1, axis=0)
    ab = b - a
    t = np.clip(((grid[:, None] - a[None]) * ab[None]).sum(-1) / np.maximum((ab ** 2).sum(-1), 1e-12)[None], 0, 1)
    distance = np.linalg.norm(grid[:, None] - (a[None] + t[..., None] * ab[None]), axis=-1).min(axis=1)
    best = grid[int(np.argmax(distance))]
    return float(best[0]), float(best[1])


def scale_bar_m(extent_m: float) -> float:
    """A round scale-bar length, about a fifth of the drawing's extent: 0.5, 1, 2, 5, 10 ... m."""
    target = max(extent_m / 5.0, 0.1)
    for length in (0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0):
        if length >= target:
            return length
    return 100.0


def _corner_extension(plan: FloorPlan, axis: int, face: float, end: float, direction: float,
                      thickness_m: float, tolerance_m: float = 0.02) -> float:
    """How far a wall piece's end at ``end`` runs on (``direction`` +1: up the axis) into a perpendicular wall."""
    for other in plan.walls:
        normal = np.asarray(other.normal, np.float64)
        other_axis = 0 if abs(normal[0]) > abs(normal[1]) else 1
        if other_axis == axis:
            continue
        other_sign = float(np.sign(normal[other_axis]))
        other_face = other.offset * other_sign
        # The other wall's body lies behind its face; this end must be on its face, running into the body.
        if abs(other_face - end) > tolerance_m or other_sign != -direction:
            continue
        for xa, ya, xb, yb in other.segments:
            lo, hi = sorted((ya, yb) if other_axis == 0 else (xa, xb))
            if lo - thickness_m - tolerance_m <= face <= hi + thickness_m + tolerance_m:
                return thickness_m
    return 0.0


def _overlaps(a, b, axis: int) -> bool:
    index = (1, 3) if axis == 0 else (0, 2)
    for sa in a:
        lo_a, hi_a = sorted((sa[index[0]], sa[index[1]]))
        for sb in b:
            lo_b, hi_b = sorted((sb[index[0]], sb[index[1]]))
            if min(hi_a, hi_b) - max(lo_a, lo_b) > 0.05:
                return True
    return False


def _counter_clockwise(polygon: np.ndarray) -> np.ndarray:
    x, y = polygon[:, 0], polygon[:, 1]
    area = 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
    return polygon if area >= 0 else polygon[::-1].copy()
