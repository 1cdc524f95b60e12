"""From wall landmarks to a floor plan: walls with their extents, corners, doors, rooms.

World frame: z up against gravity, the floor at z = 0, x and y along the
Manhattan axes of the first keyframe. A wall is a line n . p = offset with
n the unit 2D normal pointing into the space it was seen from.

1. Landmarks with the same normal whose offsets agree within
   ``association.merge_offset_m`` and whose extents touch are one wall.
2. A wall's extent is the union of every observed stretch (parser segments
   and dynamic-programming spans), small gaps closed, slivers dropped.
3. Corners: a wall end near the line of a perpendicular wall that reaches it
   is moved onto the intersection (extended or trimmed).
4. Doors: gaps of door width inside a wall.
5. Rooms: the floor every keyframe saw (fans from the camera to its layout's
   walls, each ray cut where it crosses a wall of the plan: no floor is seen
   through a wall) rasterized, walls and door gaps drawn across it as barriers; each
   connected piece of free floor large enough, outlined mostly by walls and
   walled on three sides of its bounding box at least (not a corner's
   floor), is a room, its outline a polygon, its ceiling the median ceiling
   height seen from inside it (the building's median where fewer than
   ``min_ceiling_readings`` keyframes in it saw the ceiling). A reading below
   the tallest wall around the room is not its ceiling (a window's or a
   door's head seen from below) and is left out; with no reading left in the
   building either, the room's tallest wall stands for its ceiling.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from mapper.config import AssociationConfig, PlanConfig

SCHEMA = "floorplan/1"
WORLD = ("z up against gravity, floor at z = 0; x and y along the Manhattan axes of the first keyframe, "
         "origin below its camera")


@dataclass(frozen=True)
class PlanWall:
    """A wall of the plan: the line normal . p = offset and its pieces."""

    id: int
    normal: tuple[float, float]
    offset: float
    segments: tuple[tuple[float, float, float, float], ...]
    z_range: tuple[float, float]
    keyframes: int


@dataclass(frozen=True)
class PlanDoor:
    """A door: a gap of door width in a wall."""

    id: int
    wall: int
    center: tuple[float, float]
    width: float
    axis: str


@dataclass(frozen=True)
class PlanRoom:
    """A room: a closed polygon of free floor, counter-clockwise, m."""

    id: int
    polygon: tuple[tuple[float, float], ...]
    area_m2: float
    ceiling_height: float | None


@dataclass(frozen=True)
class FloorPlan:
    walls: tuple[PlanWall, ...]
    doors: tuple[PlanDoor, ...]
    rooms: tuple[PlanRoom, ...]

    def to_dict(self) -> dict:
        """The ``floorplan.json`` document (schema floorplan/1)."""
        return {
            "schema": SCHEMA, "units": "m", "world": WORLD,
            "walls": [{"id": w.id, "normal": list(w.normal), "offset": round(w.offset, 4),
                       "segments": [[round(v, 4) for v in s] for s in w.segments],
                       "z_range": [round(z, 3) for z in w.z_range], "keyframes": w.keyframes} for w in self.walls],
            "rooms": [{"id": r.id, "polygon": [[round(x, 4), round(y, 4)] for x, y in r.polygon],
                       "area_m2": round(r.area_m2, 3),
                       "ceiling_height": None if r.ceiling_height is None else round(r.ceiling_height, 3)}
                      for r in self.rooms],
            "doors": [{"id": d.id, "wall": d.wall, "center": [round(v, 4) for v in d.center],
                       "width": round(d.width, 3), "axis": d.axis} for d in self.doors],
        }


@dataclass(frozen=True)
class WallEvidence:
    """What the plan needs of one landmark: its line and every stretch and height it was seen at."""

    id: int
    axis: int
    sign: float
    offset: float
    stretches: np.ndarray  # (M, 2) along the wall, m
    keyframes: frozenset
    top_m: float
    through: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # (J, 2) seen through (openings), m
    measured: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # (I, 2) part of stretches measured, m


THROUGH_MERGE_M = 0.05
"""Seen-through stretches closer than this are one opening, m."""

T_JUNCTION_M = 0.2
"""A wall measured this far past a perpendicular wall's line runs on there (a T-junction): no corner snap cuts
it back, m. Less is what a few centimetres of pose error make of an L-corner's overshoot."""


def subtract_intervals(pieces: list[list[float]], holes: list[list[float]]) -> list[list[float]]:
    """Intervals ``pieces`` minus the intervals ``holes`` (both lists of [lo, hi])."""
    out = []
    for a, b in pieces:
        current = [[a, b]]
        for h0, h1 in holes:
            current = [part for lo, hi in current
                       for part in ([lo, min(hi, h0)], [max(lo, h1), hi]) if part[1] - part[0] > 1e-6]
        out.extend(current)
    return out


def covered(intervals: np.ndarray, times: int) -> list[list[float]]:
    """Where at least ``times`` of the 1D intervals (N, 2) overlap, as sorted [lo, hi] pieces."""
    intervals = np.asarray(intervals, np.float64).reshape(-1, 2)
    if len(intervals) < times or times < 1:
        return [] if times >= 1 else union_intervals(intervals, 0.0, 0.0)
    events = sorted([(lo, 1) for lo in intervals[:, 0]] + [(hi, -1) for hi in intervals[:, 1]], key=lambda e: (e[0], -e[1]))
    out, depth, start = [], 0, None
    for x, step in events:
        depth += step
        if depth >= times and start is None:
            start = x
        elif depth < times and start is not None:
            if x > start:
                out.append([start, x])
            start = None
    return out


def union_intervals(intervals: np.ndarray, close_gap_m: float, min_length_m: float) -> list[list[float]]:
    """Sorted union of 1D intervals (N, 2), gaps under ``close_gap_m`` closed, pieces under ``min_length_m`` dropped."""
    merged: list[list[float]] = []
    for lo, hi in sorted(np.asarray(intervals, np.float64).reshape(-1, 2).tolist()):
        if merged and lo <= merged[-1][1] + close_gap_m:
            merged[-1][1] = max(merged[-1][1], hi)
        else:
            merged.append([lo, hi])
    return [piece for piece in merged if piece[1] - piece[0] >= min_length_m]


def merge_evidence(evidence: list[WallEvidence], association: AssociationConfig, plan: PlanConfig) -> list[WallEvidence]:
    """Landmarks that converged to one wall (same normal, offsets within the merge gate, touching extents)."""
    parent = list(range(len(evidence)))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    pieces = [union_intervals(e.stretches, plan.close_gap_m, 0.0) for e in evidence]
    for i, a in enumerate(evidence):
        for j in range(i + 1, len(evidence)):
            b = evidence[j]
            if a.axis != b.axis or a.sign != b.sign or abs(a.offset - b.offset) > association.merge_offset_m:
                continue
            if any(lo <= hi2 + plan.close_gap_m and lo2 <= hi + plan.close_gap_m
                   for lo, hi in pieces[i] for lo2, hi2 in pieces[j]):
                parent[find(j)] = find(i)
    groups: dict[int, list[WallEvidence]] = {}
    for i, item in enumerate(evidence):
        groups.setdefault(find(i), []).append(item)
    merged = []
    for members in groups.values():
        weights = np.array([len(m.stretches) or 1 for m in members], np.float64)
        merged.append(WallEvidence(
            min(m.id for m in members), members[0].axis, members[0].sign,
            float(np.average([m.offset for m in members], weights=weights)),
            np.concatenate([m.stretches for m in members]).reshape(-1, 2),
            frozenset().union(*(m.keyframes for m in members)), max(m.top_m for m in members),
            np.concatenate([m.through for m in members]).reshape(-1, 2),
            np.concatenate([m.measured for m in members]).reshape(-1, 2)))
    return sorted(merged, key=lambda e: e.id)


def build_plan(evidence: list[WallEvidence], floor_fans_w: list[np.ndarray], cameras_w: list[tuple[np.ndarray, float | None]],
               association: AssociationConfig, config: PlanConfig) -> FloorPlan:
    """Assemble the floor plan.

    Parameters
    ----------
    evidence : list of WallEvidence
        One per landmark (world frame).
    floor_fans_w : list of (P, 2)
        Floor seen by each keyframe, world xy polygons.
    cameras_w : list of ((2,) xy, ceiling height or None)
        Each keyframe's camera position and the ceiling height it measured.
    """
    walls = [e for e in merge_evidence(evidence, association, config) if len(e.keyframes) >= config.min_keyframes]
    fans = [np.asarray(f, np.float64).reshape(-1, 2) for f in floor_fans_w]
    cameras = [np.asarray(xy, np.float64) for xy, _ in cameras_w]
    lines = []  # (evidence, coordinate along its axis, pieces)
    for e in walls:
        pieces = union_intervals(e.stretches, config.close_gap_m, 0.0)
        # Wherever keyframes saw through the wall low down, it is open (a door), whatever other views inferred;
        # two at least, so that one keyframe placed badly does not carve a doorway into a wall.
        holes = union_intervals(np.array(covered(e.through, config.min_through_keyframes)), THROUGH_MERGE_M, 0.0)
        pieces = [piece for piece in subtract_intervals(pieces, holes) if piece[1] - piece[0] >= config.min_segment_m]
        behind = _walls_behind(e, walls, config)
        pieces = [piece for piece in pieces
                  if _seen_through(e, e.offset * e.sign, piece, fans, cameras, behind, config) <= config.max_seen_through]
        if pieces:
            lines.append((e, e.offset * e.sign, pieces))
    _trim_overhangs(lines, config.overhang_m, config.corner_snap_m)
    _snap_corners(lines, config.corner_snap_m)
    lines = _drop_furniture_fronts(lines, config.furniture_front_m, config.furniture_depth_m)
    lines = _drop_free_standing(lines, config.min_group_m, config.max_stub_m, config.touch_m)
    _cut_where_walls_abut(lines, config.abutting_wall_m)

    plan_walls, doors = [], []
    for e, coordinate, pieces in lines:
        pieces = union_intervals(np.array(pieces), 1e-6, config.min_segment_m)
        if not pieces:
            continue
        segments = []
        for lo, hi in pieces:
            if e.axis == 0:
                segments.append((coordinate, lo, coordinate, hi))
            else:
                segments.append((lo, coordinate, hi, coordinate))
        for (_, hi), (lo, _) in zip(pieces[:-1], pieces[1:]):
            width = lo - hi
            if config.door_width_m[0] <= width <= config.door_width_m[1]:
                middle = (lo + hi) / 2.0
                center = (coordinate, middle) if e.axis == 0 else (middle, coordinate)
                doors.append(PlanDoor(len(doors), len(plan_walls), (float(center[0]), float(center[1])), float(width),
                                      "y" if e.axis == 0 else "x"))
        normal = (e.sign, 0.0) if e.axis == 0 else (0.0, e.sign)
        plan_walls.append(PlanWall(len(plan_walls), normal, float(e.offset), tuple(segments),
                                   (0.0, float(e.top_m)), len(e.keyframes)))
    rooms = _rooms(plan_walls, floor_fans_w, cameras_w, config)
    return FloorPlan(tuple(plan_walls), tuple(_one_door_per_opening(doors)), tuple(rooms))


def _one_door_per_opening(doors: list[PlanDoor], thickness_m: float = 0.35, along_m: float = 0.3) -> list[PlanDoor]:
    """Both faces of a wall show its doorway as a gap: one door per opening (the first face's), ids renumbered."""
    kept: list[PlanDoor] = []
    for door in doors:
        along, across = (0, 1) if door.axis == "x" else (1, 0)
        if any(k.axis == door.axis and abs(k.center[along] - door.center[along]) <= along_m
               and abs(k.center[across] - door.center[across]) <= thickness_m for k in kept):
            continue
        kept.append(door)
    return [PlanDoor(i, d.wall, d.center, d.width, d.axis) for i, d in enumerate(kept)]


def inside_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """(N,) bool: points (N, 2) inside a polygon (P, 2), even-odd rule."""
    x, y = points[:, 0:1], points[:, 1:2]
    x0, y0 = polygon[:, 0][None], polygon[:, 1][None]
    x1, y1 = np.roll(polygon[:, 0], -1)[None], np.roll(polygon[:, 1], -1)[None]
    crosses = ((y0 > y) != (y1 > y)) & (x < (x1 - x0) * (y - y0) / np.where(y1 != y0, y1 - y0, 1e-12) + x0)
    return crosses.sum(axis=1) % 2 == 1


def _walls_behind(e: "WallEvidence", walls: list["WallEvidence"], config: PlanConfig) -> list[list[float]]:
    """The stretches along ``e`` where a parallel wall facing the same way stands at least ``behind_m`` behind it."""
    coordinate = e.offset * e.sign
    return [piece for w in walls if w.axis == e.axis and w.sign == e.sign
            and e.sign * (coordinate - w.offset * w.sign) >= config.behind_m
            for piece in union_intervals(w.stretches, config.close_gap_m, 0.0)]


def _seen_through(e: "WallEvidence", coordinate: float, piece: list[float], fans: list[np.ndarray],
                  cameras: list[np.ndarray], behind: list[list[float]], config: PlanConfig) -> float:
    """Share of the floor just behind a wall piece that keyframes in front of it saw through it.

    A wall hides what is behind it; a cabinet, a desk or a person standing in
    a room does not hide the wall behind them from every keyframe. Points
    ``behind_m`` behind the piece count as seen through when a keyframe whose
    camera stands in front of the wall has them in its seen-floor fan along a
    ray that crosses the piece, for ``min_through_keyframes`` keyframes (one
    keyframe placed badly sees through anything). Keyframes behind the wall
    (the room on its other side) do not count, so partitions keep both faces.
    Only points with a wall of the plan standing behind them (``behind``:
    stretches along the piece) count: furniture stands in front of the
    room's walls, while a glazed wall has no wall behind it, only the
    balcony or the street the layout saw through the glass, and stays.
    """
    a, s = e.axis, e.sign
    lo, hi = piece
    step = 0.1
    along = np.arange(lo + step / 2, hi, step)
    if len(along) == 0:
        return 0.0
    points = np.empty((len(along), 2))
    points[:, a] = coordinate - s * config.behind_m
    points[:, 1 - a] = along
    seen = np.zeros(len(along), int)  # keyframes that saw each point through the piece
    needed = max(config.min_through_keyframes, 1)
    for fan, camera in zip(fans, cameras):
        if len(fan) < 3 or s * (camera[a] - coordinate) < config.behind_m:
            continue
        fraction = (coordinate - camera[a]) / (points[:, a] - camera[a])  # where the ray meets the wall line
        crossing = camera[1 - a] + fraction * (points[:, 1 - a] - camera[1 - a])
        through = (crossing >= lo) & (crossing <= hi) & (seen < needed)
        if through.any():
            seen[through] += inside_polygon(points[through], fan)
    backed = np.zeros(len(along), bool)
    for lo_behind, hi_behind in behind:
        backed |= (along >= lo_behind) & (along <= hi_behind)
    return float(((seen >= needed) & backed).mean())


def _trim_overhangs(lines: list, overhang_m: float, reach_m: float, thickness_m: float = 0.3) -> None:
    """Cut wall ends that run on behind a perpendicular wall at an outside corner (in place).

    A wall's layout stretches may continue up to ``max_inferred_m`` past what
    was measured, and at an outside corner that runs into space behind the
    perpendicular wall, which no camera saw. A piece end that passes behind a
    perpendicular wall (against that wall's normal) by at most ``overhang_m``
    is cut back to it, unless the wall has a back face within ``thickness_m``
    (a partition between two rooms, which walls continue past). Only the
    inferred part is cut: what keyframes measured on the wall's own pixels
    stays (a partition running on behind a desk's front face).
    """
    for e, coordinate, pieces in lines:
        measured = union_intervals(e.measured, THROUGH_MERGE_M, 0.0)
        cuts = []  # perpendicular walls that would cut this line: (coordinate, sign)
        for other, other_coordinate, other_pieces in lines:
            if other.axis == e.axis or not any(lo - reach_m <= coordinate <= hi + reach_m for lo, hi in other_pieces):
                continue
            if any(b.axis == other.axis and b.sign == -other.sign
                   and 0 < (other_coordinate - b_coordinate) * other.sign <= thickness_m
                   and any(lo - reach_m <= coordinate <= hi + reach_m for lo, hi in b_pieces)
                   for b, b_coordinate, b_pieces in lines):
                continue
            cuts.append((other_coordinate, other.sign))
        for piece in pieces:
            original = list(piece)
            for end in (0, 1):
                # Behind a wall facing +sign is where (x - c) * sign < 0; the cut nearest the end wins (once).
                eligible = [c for c, sign in cuts
                            if -overhang_m <= (original[end] - c) * sign < 0 < (original[1 - end] - c) * sign]
                if eligible:
                    cut = min(eligible, key=lambda c: abs(original[end] - c))
                    # ... but not into what was measured between the cut and the end.
                    if end == 1:
                        reach = [min(hi, original[1]) for lo, hi in measured if hi > cut and lo < original[1]]
                        piece[1] = max([cut] + reach)
                    else:
                        reach = [max(lo, original[0]) for lo, hi in measured if lo < cut and hi > original[0]]
                        piece[0] = min([cut] + reach)


def distance_to_segments(points: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """(N, S) Euclidean distances of points (N, 2) to segments (S, 4: x0, y0, x1, y1)."""
    if len(segments) == 0:
        return np.full((len(points), 0), np.inf)
    a, b = segments[:, :2], segments[:, 2:]
    ab = b - a
    length2 = np.maximum((ab**2).sum(axis=1), 1e-12)
    t = np.clip(((points[:, None, :] - a[None]) * ab[None]).sum(axis=2) / length2, 0.0, 1.0)
    nearest = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(points[:, None, :] - nearest, axis=2)


def _drop_furniture_fronts(lines: list, length_m: tuple[float, float], depth_m: tuple[float, float],
                           cover: float = 0.9) -> list:
    """The lines without the pieces that are a cabinet's front standing against a wall.

    A piece ``length_m`` long, ``depth_m`` in front of a wall that faces the
    same way (on the side its normal points to) and whose pieces run behind
    ``cover`` of it: the keyframes saw the wall behind it, or the layout
    inferred it there, so the piece is furniture. Its side faces, left with
    one end free, go with :func:`_drop_free_standing`'s stub rule.
    """
    if length_m[1] <= 0:
        return lines
    kept = []
    for e, coordinate, pieces in lines:
        behind = union_intervals(np.array([p for w, c, w_pieces in lines if w.axis == e.axis and w.sign == e.sign
                                           and depth_m[0] <= e.sign * (coordinate - c) <= depth_m[1]
                                           for p in w_pieces], np.float64), 1e-6, 0.0)
        remaining = []
        for lo, hi in pieces:
            if behind and length_m[0] <= hi - lo <= length_m[1]:
                hidden = sum(max(0.0, min(hi, b1) - max(lo, b0)) for b0, b1 in behind)
                if hidden >= cover * (hi - lo):
                    continue
            remaining.append((lo, hi))
        if remaining:
            kept.append((e, coordinate, remaining))
    return kept


def _drop_free_standing(lines: list, min_group_m: float, max_stub_m: float, touch_m: float,
                        corner_m: float = 0.3) -> list:
    """The lines without the pieces that stand free of the building's walls (furniture faces).

    Pieces touch when an end of one lies within ``touch_m`` of the other.
    A group of touching pieces shorter than ``min_group_m`` in all touches
    no wall of the building: a cabinet's front and sides. A piece shorter
    than ``max_stub_m`` whose one end touches only the inside of a
    perpendicular piece (more than ``corner_m`` from its ends: a T, not a
    corner) and whose other end touches nothing is a cabinet's side against
    a wall; a door's reveal touches its wall at the wall's end, and stays.
    """
    pieces = [(i, j, np.array([[coordinate, lo], [coordinate, hi]]) if e.axis == 0 else
               np.array([[lo, coordinate], [hi, coordinate]]))
              for i, (e, coordinate, line_pieces) in enumerate(lines) for j, (lo, hi) in enumerate(line_pieces)]
    n = len(pieces)
    if n == 0 or (min_group_m <= 0 and max_stub_m <= 0):
        return lines
    ends = np.array([p[2] for p in pieces])  # (n, 2 ends, 2)
    lengths = np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1)
    # distance[a, k, b]: from end k of piece a to piece b
    distance = distance_to_segments(ends.reshape(-1, 2), ends.reshape(n, 4)).reshape(n, 2, n)
    distance[np.arange(n), :, np.arange(n)] = np.inf
    touches = distance <= touch_m  # (n, 2, n)

    # Groups of touching pieces, and each group's length.
    _, group = connected_components(csr_matrix(touches.any(axis=1)), directed=False)
    dropped = set(np.flatnonzero(np.bincount(group, lengths)[group] < min_group_m).tolist())
    axis = np.array([lines[i][0].axis for i, _, _ in pieces])
    for a in np.flatnonzero(lengths < max_stub_m):
        for k in (0, 1):
            held, free = np.flatnonzero(touches[a, k]), not touches[a, 1 - k].any()
            from_ends = [np.linalg.norm(ends[b] - ends[a, k], axis=1).min() for b in held]
            if free and len(held) and all(axis[b] != axis[a] and gap > corner_m for b, gap in zip(held, from_ends)):
                dropped.add(int(a))
    kept_pieces = {(i, j) for a, (i, j, _) in enumerate(pieces) if a not in dropped}
    kept = []
    for i, (e, coordinate, line_pieces) in enumerate(lines):
        remaining = [piece for j, piece in enumerate(line_pieces) if (i, j) in kept_pieces]
        if remaining:
            kept.append((e, coordinate, remaining))
    return kept


def _cut_where_walls_abut(lines: list, thickness_m: float, tolerance_m: float = 0.03) -> None:
    """Cut each wall between the two faces of a perpendicular wall that ends on it (in place).

    An inner wall meeting an outer one at a T: the outer wall's face runs
    up to one face of the inner wall and on from the other, and between
    them is the inner wall's end, not a face. The wall's landmark is one
    plane across both rooms, so its line crossed the inner wall's thickness
    (0.15 m at every such junction, ~2 % of synthetic:3's plan, all of it
    scored wrong). Two faces qualify when both have a piece ending on this
    wall's line (after the corner snap) on the side it faces, they face away
    from each other (a solid between them; a door's reveals face each other)
    and are at most ``thickness_m`` apart.
    """
    if thickness_m <= 0:
        return
    for e, coordinate, pieces in lines:
        ending = []  # (coordinate, sign) of perpendicular faces with a piece ending on this line, room side
        for other, other_coordinate, other_pieces in lines:
            if other.axis == e.axis:
                continue
            if any((abs(min(piece) - coordinate) <= tolerance_m) if e.sign > 0 else
                   (abs(max(piece) - coordinate) <= tolerance_m) for piece in other_pieces):
                ending.append((other_coordinate, other.sign))
        holes = [(low, high) for low, low_sign in ending for high, high_sign in ending
                 if low_sign < 0 < high_sign and 0 < high - low <= thickness_m]
        if holes:
            pieces[:] = subtract_intervals([sorted(piece) for piece in pieces], [list(hole) for hole in holes])


def _snap_corners(lines: list, snap_m: float) -> None:
    """Move wall ends near a perpendicular wall's line onto the corner (in place); the nearest line wins.

    An end moves outward onto a corner freely, but inward only as far as
    what keyframes measured on the wall: a perpendicular wall that meets
    this one short of a door jamb (a T-junction, a room's side wall behind
    the corridor's) must not take the stretch of wall between them with it.
    """
    for e, coordinate, pieces in lines:
        # The other wall must reach (within snap) the point where the two lines cross.
        crossing = [other_coordinate for other, other_coordinate, other_pieces in lines
                    if other.axis != e.axis and any(lo - snap_m <= coordinate <= hi + snap_m for lo, hi in other_pieces)]
        if not crossing:
            continue
        crossing = np.array(crossing)
        measured = union_intervals(e.measured, THROUGH_MERGE_M, 0.0)
        for piece in pieces:
            for end in (0, 1):
                distance = np.abs(crossing - piece[end])
                if distance.min() <= snap_m:
                    corner = float(crossing[distance.argmin()])
                    if (corner > piece[0]) if end == 0 else (corner < piece[1]):  # shrinking the piece
                        lo, hi = sorted((corner, piece[end]))
                        seen = sum(max(0.0, min(hi, m_hi) - max(lo, m_lo)) for m_lo, m_hi in measured)
                        if seen >= T_JUNCTION_M:  # measured wall past the corner: a T-junction, it stays
                            continue
                    piece[end] = corner
        for piece in pieces:
                if piece[0] > piece[1]:
                    piece[0], piece[1] = piece[1], piece[0]


def clip_fan(fan_w: np.ndarray, segments_w: np.ndarray, min_distance_m: float = 0.25) -> np.ndarray:
    """A floor fan with each ray cut where it first crosses a wall segment: no floor is seen through a wall.

    A keyframe's fan runs from its camera to the walls its layout chose; where
    that layout missed a wall (a wrong interval label, an out-of-range wall
    capped at the sensor's range) the fan runs on through the wall the map
    did find, and a room would leak out through the nearest gap. Crossings
    nearer than ``min_distance_m`` to the camera are ignored: a camera placed
    a few centimetres behind the wall it stands against must not lose its fan.

    Parameters
    ----------
    fan_w : (P, 2) float64
        World xy; row 0 the camera's foot point, then the far ends of the rays.
    segments_w : (M, 4) float64
        Wall segments (x0, y0, x1, y1), world, m.

    Returns
    -------
    (P, 2) float64
    """
    if len(fan_w) < 2 or len(segments_w) == 0:
        return fan_w
    camera = fan_w[0]
    rays = fan_w[1:] - camera  # (N, 2)
    start, along = segments_w[:, :2], segments_w[:, 2:] - segments_w[:, :2]  # (M, 2)

    def cross(a, b):
        return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]

    denominator = cross(rays[:, None, :], along[None, :, :])  # (N, M)
    to_start = (start - camera)[None, :, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = cross(to_start, along[None, :, :]) / denominator  # along the ray, 1 = its far end
        s = cross(to_start, rays[:, None, :]) / denominator  # along the segment
    length = np.maximum(np.linalg.norm(rays, axis=1), 1e-9)[:, None]
    hits = (np.abs(denominator) > 1e-12) & (s >= 0.0) & (s <= 1.0) & (t * length >= min_distance_m) & (t < 1.0)
    nearest = np.where(hits, t, 1.0).min(axis=1)
    out = fan_w.copy()
    out[1:] = camera + rays * nearest[:, None]
    return out


def doorways(walls: list[PlanWall], max_width_m: float, across_m: float = 0.35) -> list[tuple[np.ndarray, np.ndarray]]:
    """The gaps up to a door's width between wall pieces in line: each as the two facing end points (x, y).

    A doorway separates rooms like its wall does. The pieces either side of it
    are usually one wall, but may be two landmarks a few centimetres apart
    (one of them placed after an odometry slip) or the two faces of the wall;
    so any two pieces along the same axis whose lines lie within ``across_m``
    count, each piece's end paired with the nearest start beyond it.
    """
    pieces = []  # (axis, coordinate across, lo, hi) with lo <= hi along the wall
    for wall in walls:
        axis = 0 if abs(wall.normal[0]) > abs(wall.normal[1]) else 1  # 0: the wall is a line x = const
        for x0, y0, x1, y1 in wall.segments:
            coordinate, lo, hi = ((x0 + x1) / 2, y0, y1) if axis == 0 else ((y0 + y1) / 2, x0, x1)
            pieces.append((axis, coordinate, min(lo, hi), max(lo, hi)))
    gaps = []
    for axis, coordinate, _, hi in pieces:
        beyond = [(lo2, c2) for a2, c2, lo2, _ in pieces
                  if a2 == axis and abs(c2 - coordinate) <= across_m and hi <= lo2 <= hi + max_width_m]
        if beyond:
            lo2, c2 = min(beyond)
            if axis == 0:
                gaps.append((np.array([coordinate, hi]), np.array([c2, lo2])))
            else:
                gaps.append((np.array([hi, coordinate]), np.array([lo2, c2])))
    return gaps


CEILING_MARGIN_M = 0.05
"""A ceiling reading this far below the tallest wall around its room still counts (the walls' tops are
measured, with noise), m."""


def _walled_sides(outline_px: np.ndarray, near_wall: np.ndarray, share: float, min_side_px: int,
                  margin_px: int = 2) -> int:
    """How many sides of a room's bounding box walls run along, for ``share`` of the side's outline cells.

    A side shorter than ``min_side_px`` (a corner's tip) is not walled.
    """
    walled = 0
    for axis in (0, 1):
        for side in (outline_px[:, axis].min(), outline_px[:, axis].max()):
            on_side = np.abs(outline_px[:, axis] - side) <= margin_px
            extent = np.ptp(outline_px[on_side, 1 - axis])
            walled += bool(extent >= min_side_px and near_wall[on_side].mean() >= share)
    return walled


def _rooms(walls: list[PlanWall], fans_w: list[np.ndarray],
           cameras_w: list[tuple[np.ndarray, float | None]], config: PlanConfig) -> list[PlanRoom]:
    segment_points = [np.array(s).reshape(2, 2) for w in walls for s in w.segments]
    segments_w = np.array([pts.ravel() for pts in segment_points]).reshape(-1, 4)
    points = [np.asarray(f, np.float64).reshape(-1, 2) for f in fans_w if len(f) >= 3]
    if not points:
        return []
    everything = np.concatenate(points + segment_points)
    origin = everything.min(axis=0) - 1.0
    cell = config.grid_m
    size = np.ceil((everything.max(axis=0) + 1.0 - origin) / cell).astype(int) + 1
    if size.prod() > 40_000_000:  # a runaway map: no rooms rather than no memory
        return []

    def to_px(xy: np.ndarray) -> np.ndarray:
        return np.round((np.asarray(xy, np.float64) - origin) / cell).astype(np.int32)

    free = np.zeros((size[1], size[0]), np.uint8)
    # Floor a fan shows behind a wall of the plan counts where several keyframes saw it there: the layout
    # infers walls behind furniture (and the plan may keep a tall cabinet as a wall), but one keyframe
    # whose layout missed a real wall would let its room leak out through the nearest gap.
    through = np.zeros(free.shape, np.int32)
    unclipped = np.zeros_like(free)
    for polygon in points:
        clipped = clip_fan(polygon, segments_w)
        cv2.fillPoly(free, [to_px(clipped)], 1)
        if not np.array_equal(clipped, polygon):
            unclipped[:] = 0
            cv2.fillPoly(unclipped, [to_px(polygon)], 1)
            cv2.fillPoly(unclipped, [to_px(clipped)], 0)
            through += unclipped
    free |= (through >= max(config.min_through_keyframes, 1)).astype(np.uint8)
    if segment_points:  # no room reaches past the outermost walls (floor seen through a window or a gap)
        walls_xy = np.concatenate(segment_points)
        lo, hi = to_px(walls_xy.min(axis=0) - config.seal_m), to_px(walls_xy.max(axis=0) + config.seal_m)
        inside = np.zeros_like(free)
        inside[max(lo[1], 0):hi[1] + 1, max(lo[0], 0):hi[0] + 1] = 1
        free &= inside
    barrier = np.zeros_like(free)
    for pts in segment_points:
        # Each wall reaches a little past its ends, so that a corner missed by a few centimetres still seals.
        direction = (pts[1] - pts[0]) / max(float(np.linalg.norm(pts[1] - pts[0])), 1e-9)
        a, b = to_px(pts[0] - config.seal_m * direction), to_px(pts[1] + config.seal_m * direction)
        cv2.line(barrier, tuple(int(v) for v in a), tuple(int(v) for v in b), 1, 2)
    for first, second in doorways(walls, config.door_width_m[1]):
        a, b = to_px(first), to_px(second)
        cv2.line(barrier, tuple(int(v) for v in a), tuple(int(v) for v in b), 1, 2)
    # The tallest wall reaching each cell (walls drawn lowest first): a room's ceiling is at least that high.
    wall_tops = np.zeros(free.shape, np.float64)
    for wall in sorted(walls, key=lambda w: w.z_range[1]):
        for segment in wall.segments:
            a, b = to_px(np.array(segment[:2])), to_px(np.array(segment[2:]))
            cv2.line(wall_tops, tuple(int(v) for v in a), tuple(int(v) for v in b), float(wall.z_range[1]), 2)
    wall_tops = cv2.dilate(wall_tops, np.ones((5, 5), np.uint8))
    open_floor = (free > 0) & (barrier == 0)
    count, labels = cv2.connectedComponents(open_floor.astype(np.uint8), connectivity=4)
    min_cells = config.min_room_area_m2 / cell**2
    rooms = []
    tallest_wall = max((float(w.z_range[1]) for w in walls), default=0.0)
    building_heights = [height for _, height in cameras_w
                        if height is not None and height >= tallest_wall - CEILING_MARGIN_M]
    for label in range(1, count):
        mask = labels == label
        if mask.sum() < min_cells:
            continue
        # Give back the half of the barrier on the room's side.
        mask = cv2.dilate(mask.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
        contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        contour = max(contours, key=cv2.contourArea)
        # A room is walled: most of its outline runs along the plan's walls (not floor seen through a door).
        outline = contour.reshape(-1, 2)
        near_wall = cv2.dilate(barrier, np.ones((5, 5), np.uint8))[outline[:, 1], outline[:, 0]] > 0
        if near_wall.mean() < config.min_walled_fraction:
            continue
        # The floor seen in a corner (two walls and the floor between them, open to the unseen rest) is no room;
        # a room seen from inside with its fourth wall behind the camera is.
        if _walled_sides(outline, near_wall, config.min_side_walled, round(0.5 / cell)) < 3:
            continue
        contour = cv2.approxPolyDP(contour, 1.5, True).reshape(-1, 2)
        polygon = contour * cell + origin
        area = 0.5 * float(np.sum(polygon[:, 0] * np.roll(polygon[:, 1], -1) - np.roll(polygon[:, 0], -1) * polygon[:, 1]))
        if area < 0:
            polygon, area = polygon[::-1], -area
        heights = []
        lowest = float(wall_tops[outline[:, 1], outline[:, 0]].max()) - CEILING_MARGIN_M
        for xy, height in cameras_w:
            px = to_px(xy)
            if height is not None and 0 <= px[1] < mask.shape[0] and 0 <= px[0] < mask.shape[1] and mask[px[1], px[0]] \
                    and height >= lowest:
                heights.append(height)
        if len(heights) < config.min_ceiling_readings:
            # Few keyframes saw this room's ceiling, and a door's lintel seen from below is a ceiling to the
            # parser (2.12 m in a 2.65 m building): the building's readings decide instead, and where none
            # reaches its tallest wall either (a high ceiling, 2.95 m, shows only from 4.2 m away at eye
            # height), the room's tallest wall is the best bound there is.
            heights = building_heights or ([lowest + CEILING_MARGIN_M] if lowest > 0 else [])
        rooms.append(PlanRoom(len(rooms), tuple((float(x), float(y)) for x, y in polygon), area,
                              float(np.median(heights)) if heights else None))
    return rooms
