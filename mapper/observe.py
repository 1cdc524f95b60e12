"""What the mapper keeps of one keyframe's parse: its floor, its walls and where it saw them.

A :class:`KeyframeObservation` is the per-frame parse reduced to the camera
frame: the floor plane, each observed (non-backdrop) wall as a plane with the
stretches of it the frame supports, and the patch of floor the frame saw,
as a fan polygon from the camera to the layout's walls. Wall stretches come
from the parser's wall segments (Sec. II-D, observed pixels) and from the
spans of the dynamic programme (Sec. II-F), which continue a wall behind
furniture; the latter are trusted up to ``max_range_m`` from the camera and
up to ``max_inferred_m`` beyond the wall's measured segments.

All geometry stays in the camera frame so that the graph can move the
keyframe and everything it saw moves with it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from frame_parser.intervals import pixel_rays
from frame_parser.pipeline import FrameParse
from mapper.plan import subtract_intervals, union_intervals


@dataclass(frozen=True)
class WallObservation:
    """One wall as a keyframe saw it.

    Attributes
    ----------
    normal_c : (3,) float64
        Unit normal, camera frame, pointing toward the camera.
    offset_m : float
        d in n . X = d, camera frame (negative: the camera is in front), m.
    extent_c : (K, 2, 3) float64
        Stretches of the wall at floor height, camera frame: K pairs of end points, m.
    z_range_m : (float, float)
        Heights above the floor its pixels span, m.
    points : int
        Pixels it was fitted from.
    through_c : (J, 2, 3) float64
        Stretches of the wall the frame saw through (an opening), same form as ``extent_c``.
    measured_c : (I, 2, 3) float64
        The part of ``extent_c`` measured on the wall's own pixels (Sec. II-D segments), not inferred by
        the layout behind furniture or past the last measurement; same form.
    """

    normal_c: np.ndarray
    offset_m: float
    extent_c: np.ndarray
    z_range_m: tuple[float, float]
    points: int
    through_c: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 3)))
    measured_c: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 3)))


@dataclass(frozen=True)
class KeyframeObservation:
    """The parse of one keyframe, reduced to what the mapper fuses.

    Attributes
    ----------
    index : int
        Frame index in the source.
    floor_normal_c : (3,) float64
        Up (the floor's normal), camera frame.
    camera_height_m : float
        Camera above the floor, m.
    ceiling_height_m : float or None
        Floor to ceiling when a ceiling was seen, m.
    walls : tuple of WallObservation
    floor_fan_c : (P, 3) float64
        Polygon of floor the frame saw (camera, then the layout's wall points left to right), camera frame.
    """

    index: int
    floor_normal_c: np.ndarray
    camera_height_m: float
    ceiling_height_m: float | None
    walls: tuple[WallObservation, ...]
    floor_fan_c: np.ndarray


def observe(parse: FrameParse, max_range_m: float = 5.0, max_inferred_m: float = 1.0,
            fan_step_rad: float = 0.05, through_heights_m: tuple[float, float] = (0.05, 0.7),
            over_heights_m: tuple[float, float] = (0.1, 0.7)) -> KeyframeObservation | None:
    """Reduce a parse to a :class:`KeyframeObservation`; None when the frame has no floor.

    A wall's stretches lose the places the frame saw through it: where rays
    crossing the wall's plane low down (``through_heights_m`` above the
    floor: below any window sill, within any door) measured a surface well
    beyond it. That keeps a doorway a gap even when the layout closed it,
    and drops the layout's stretches of a plane across open floor. Likewise
    where rays crossing the plane ``over_heights_m`` above the wall's top
    measured a surface beyond it: the frame saw over it, so it is furniture
    lower than the room (a partition, a cabinet), not a wall.
    """
    manhattan = parse.manhattan
    if not manhattan.found:
        return None
    rotation = manhattan.camera_from_manhattan  # camera_from_manhattan @ p_m = p_c
    floor_z = -manhattan.camera_height_m

    def to_camera(xy_m: np.ndarray) -> np.ndarray:
        xy_m = np.asarray(xy_m, np.float64).reshape(-1, 2)
        points_m = np.concatenate([xy_m, np.full((len(xy_m), 1), floor_z)], axis=1)
        return points_m @ rotation.T

    walls = []
    stretches: dict[int, list[tuple[float, float]]] = {}
    if parse.walls is not None:
        for wall in parse.walls.observed:
            stretches[wall.wall_id] = list(wall.segments_m)
    if parse.layout is not None and parse.intervals is not None:
        intervals = parse.intervals
        for start, end, index in parse.layout.spans:
            wall = parse.walls.walls[index]
            if wall.backdrop:
                continue
            if abs(wall.position_m) >= max_range_m:
                continue
            # Along the wall, the stretch ends where the span's rays meet it, clipped to the trusted range.
            limit = float(np.sqrt(max_range_m**2 - wall.position_m**2))
            ends = []
            for theta in (start, end):
                direction = intervals.direction(theta)
                along = direction[wall.axis]
                if abs(along) < 1e-9 or wall.position_m / along <= 0:
                    break
                ends.append(float(np.clip(direction[1 - wall.axis] * wall.position_m / along, -limit, limit)))
            if len(ends) == 2 and abs(ends[1] - ends[0]) > 1e-6:
                stretches.setdefault(index, []).append((min(ends), max(ends)))
    if parse.walls is not None:
        for index, pieces in list(stretches.items()):
            # The layout may continue a wall behind furniture, but not indefinitely past what was measured.
            measured = parse.walls.walls[index].segments_m
            if measured:
                lo, hi = measured[0][0] - max_inferred_m, measured[-1][1] + max_inferred_m
                pieces = [(max(a, lo), min(b, hi)) for a, b in pieces if min(b, hi) > max(a, lo)]
            stretches[index] = pieces
        points_m = _points_m(parse, rotation)
        for index, pieces in stretches.items():
            wall = parse.walls.walls[index]
            through = _seen_through(points_m, wall.axis, wall.position_m, floor_z, through_heights_m)
            # Seen over: rays crossing the plane just above the wall's top measured the room behind it (a
            # partition, a cabinet). A wall that leaves the image at the top shows no such rays.
            top = float(wall.z_range_m[1])
            over = _seen_through(points_m, wall.axis, wall.position_m, floor_z,
                                 (top + over_heights_m[0], top + over_heights_m[1]))
            through = union_intervals(np.array(through + over).reshape(-1, 2), 1e-6, 0.0)
            pieces = subtract_intervals(pieces, through)

            def on_wall(intervals):
                ends = []
                for s0, s1 in intervals:
                    pair = np.zeros((2, 2))
                    pair[:, wall.axis] = wall.position_m
                    pair[:, 1 - wall.axis] = (s0, s1)
                    ends.append(to_camera(pair))
                return np.array(ends).reshape(-1, 2, 3)

            measured = subtract_intervals([list(m) for m in wall.segments_m], through)
            walls.append(WallObservation(wall.normal_c(rotation), wall.offset_m, on_wall(pieces),
                                         tuple(float(z) for z in wall.z_range_m), int(wall.points), on_wall(through),
                                         on_wall(measured)))
    return KeyframeObservation(parse.frame.index, manhattan.up_c.copy(), float(manhattan.camera_height_m),
                               manhattan.ceiling_height_m, tuple(walls), _floor_fan(parse, to_camera, max_range_m,
                                                                                     fan_step_rad))


THROUGH_BEYOND_M = 0.3
"""A measured point this far behind a wall's plane shows the frame saw through the wall there, m."""
THROUGH_BIN_M = 0.05


def _points_m(parse: FrameParse, rotation: np.ndarray, stride: int = 4) -> np.ndarray:
    """(N, 3) measured points of every ``stride``-th pixel, Manhattan frame (floor beyond a door included)."""
    depth = parse.frame.depth_m[::stride, ::stride]
    rays_m = pixel_rays(parse.frame.intrinsics, rotation, stride)
    points = (rays_m * depth[..., None]).reshape(-1, 3)
    keep = depth.reshape(-1) > 0
    return points[keep]


def _seen_through(points_m: np.ndarray, axis: int, position_m: float, floor_z: float,
                  heights_m: tuple[float, float]) -> list[tuple[float, float]]:
    """Stretches of the wall ``axis = position_m`` (Manhattan frame) the frame saw through, sorted."""
    if len(points_m) == 0 or abs(position_m) < 1e-6:
        return []
    across = points_m[:, axis] * np.sign(position_m)
    distance = abs(position_m)
    ahead = across > 1e-3
    t = np.where(ahead, distance / np.maximum(across, 1e-3), 0.0)  # where the ray meets the wall's plane
    crossing_z = points_m[:, 2] * t - floor_z
    low = ahead & (crossing_z >= heights_m[0]) & (crossing_z <= heights_m[1])
    through = low & (across > distance + THROUGH_BEYOND_M)
    on = low & (np.abs(across - distance) <= 0.1)
    if not through.any():
        return []
    along = points_m[:, 1 - axis] * t
    lo = np.floor(along[through | on].min() / THROUGH_BIN_M)
    bins_through = np.bincount((np.floor(along[through] / THROUGH_BIN_M) - lo).astype(int))
    bins_on = np.bincount((np.floor(along[on] / THROUGH_BIN_M) - lo).astype(int), minlength=len(bins_through))
    bins_on = bins_on[:len(bins_through)]
    open_bins = (bins_through >= 2) & (bins_through > 2 * bins_on)
    out = []
    for start, stop in _runs(open_bins):
        if stop - start >= 2:  # 10 cm at least
            out.append((float((lo + start) * THROUGH_BIN_M), float((lo + stop) * THROUGH_BIN_M)))
    return out


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) of each run of True."""
    padded = np.concatenate([[False], mask, [False]]).astype(np.int8)
    edges = np.flatnonzero(np.diff(padded))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist()))


def _floor_fan(parse: FrameParse, to_camera, max_range_m: float, step_rad: float) -> np.ndarray:
    """The floor the layout says the frame saw: camera foot point, then wall points across the field of view."""
    if parse.layout is None or parse.intervals is None:
        return np.zeros((0, 3))
    intervals = parse.intervals
    points = [np.zeros(2)]
    for start, end, index in parse.layout.spans:
        wall = parse.walls.walls[index]
        for theta in np.linspace(start, end, max(int(np.ceil((end - start) / step_rad)), 1) + 1):
            direction = intervals.direction(theta)
            along = direction[wall.axis]
            distance = wall.position_m / along if abs(along) > 1e-9 else np.inf
            if not distance > 0:
                distance = max_range_m
            points.append(direction * min(distance, max_range_m))
    return to_camera(np.array(points))
