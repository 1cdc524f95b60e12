"""The floor beyond the sensor's range, seen in colour, and the walls that end it (ours).

Not in the paper: its fourth failure case is a wall beyond the depth
sensor's range, where the frame holds no depth at all -- the far end of a
corridor, a room seen through a doorway. The floor plane, though, is known,
and the colour image shows the floor going on past the last reading up to
where a wall stands on it. So:

1. Every pixel's colour is scored for looking like the floor: a histogram
   ratio (hue, saturation, value) of the floor plane's read pixels against
   every other read pixel, smoothed over a small window.
2. Each image column is followed up from its topmost floor reading through
   pixels without depth that look like floor. Where that run ends on
   something that does not look like floor -- and not on a reading, nor at
   the horizon -- the ray there meets the floor at a *far-floor boundary
   point*, beyond the sensor's range; the run's pixels are the *far floor*.
3. The boundary points lie on the floor plane where the far walls stand;
   runs of them on one Manhattan line become far walls (like the backdrop,
   unobserved in depth: ``Wall.backdrop`` and ``Wall.far``), whose extent
   along the line is their segment.

4. Where a column's floor readings end *within* the sensor's reliable range
   on unread rows that do not look like floor (``unread_walls``), a wall
   stands there that the sensor missed -- met at a grazing angle, past the
   incidence it returns at -- and those boundary points make far walls too
   (with the ones beyond the range: such a wall often runs on past it).

5. Where the floor ends on an observed wall with a doorway in it, the run goes
   on over the next room's floor in that floor's own colour
   (:mod:`frame_parser.doorways`). The colour model and the runs are in
   :mod:`frame_parser.floor_colour`.

6. Where it ends on a wall beyond the range with a doorway in it -- a room seen
   through two doorways in a row -- the colour over the threshold, unlike the
   wall's beside it, tells the doorway; the run goes on through it, the wall
   keeps the doorway's extent, and the model shows it above the doorway's
   lintel (:func:`frame_parser.doorways.through_far_openings`). So too in an
   observed wall whose foot lies just past the sensor's reach, its upper part
   read: the runs ending there make no boundary points, but those on its line
   are tried for a doorway all the same (``far_opening_edge``).

7. A pale wall over pale tiles looks like the floor in colour too; on a textured
   floor, the run stops where an unread stretch lacks the floor's texture
   (:mod:`frame_parser.floor_texture`): the wall's face, standing at its foot.

The layout (Sec. II-F) then counts a far-floor pixel ``layout.far_floor_weight``
against any wall that would stand in front of it, as it counts a reading
seen through a wall; the far walls give the intervals their ends.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from frame_parser.config import FarFloorConfig
from frame_parser.doorways import through_far_openings, through_openings
from frame_parser.floor_colour import (colour_bins, depth_to_floor, floor_likeness, looks_like_near, pixel_rays_m,
                                       replace_runs, run_ends)
from frame_parser.floor_texture import bare_faces
from frame_parser.frame import CameraIntrinsics
from frame_parser.manhattan import ManhattanFrame
from frame_parser.planes import PlaneSet
from frame_parser.walls import Wall, WallSet, coincides_with_observed


@dataclass(frozen=True)
class FarFloor:
    """The floor seen in colour beyond the sensor's range, and the walls standing at its end.

    Attributes
    ----------
    mask : (H, W) bool
        Far-floor pixels: no depth, floor-coloured, above a column's topmost floor reading and
        below its boundary point.
    face : (H, W) bool
        The ``end_rows`` unread, not floor-like pixels above each boundary point: what ends the
        floor there, seen not to be floor.
    boundary_m : (N, 2) float64
        The boundary points' x, y on the floor, Manhattan frame (camera above the origin), m.
    boundary_px : (N, 2) int64
        Their pixels, (column, row).
    walls : WallSet
        The input walls with the far walls appended (``far`` and ``backdrop`` set).
    unread : (N,) bool
        Boundary points within the sensor's reliable range: where the floor's readings end on an
        unread wall (``config.unread_walls``); their walls are far walls too.
    openings : (H, W) float32 or None
        Unread pixels seen through a doorway, with the depth where the floor ends there (less
        ``opening_rel``), m (0 elsewhere); see :func:`frame_parser.doorways.through_openings`.
    """

    mask: np.ndarray
    face: np.ndarray
    boundary_m: np.ndarray
    boundary_px: np.ndarray
    walls: WallSet
    unread: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    openings: np.ndarray | None = None
    """(H, W) float32 or None: unread pixels seen through a doorway (``config.through_openings``),
    from the floor's end up to the wall's readings over it, holding the depth where the floor
    ends there, less ``opening_rel`` (0 elsewhere): a wall nearer than that, in the sensor's
    range, would have been read."""
    face_point: np.ndarray | None = None
    """(H, W) int32 or None: per unread pixel over a boundary point beyond the range, from it up
    to the column's next reading or the far wall's top (``config.face_to_read``), that point's
    index in ``boundary_m`` (-1 elsewhere): the pixel shows what stands on the floor there."""
    tolerance_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    """(N, 2) how far from each boundary point's x (y) a line x = c (y = c) may pass and still
    hold it (``line_tolerance_rel`` of it, at least ``line_tolerance_m``), m."""
    point_wall: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    """(N,) each boundary point's wall in ``walls`` (a far wall fitted to it, or the wall its line
    coincides with), -1 for none; only points with one have a face (``face_point``)."""
    lintels: np.ndarray | None = None
    """(H, W) int32 or None: over a doorway in a wall beyond the range the floor was followed
    through (``config.far_openings``), the pixels above its lintel hold that wall's index in
    ``walls`` (-1 elsewhere): the model there shows the wall behind, the lintel is this one."""


def find_far_floor(rgb: np.ndarray, depth_m: np.ndarray, intrinsics: CameraIntrinsics, planes: PlaneSet,
                   frame: ManhattanFrame, walls: WallSet, config: FarFloorConfig, far_m: float,
                   reliable_m: tuple[float, float] | None = None, grazing_deg: float = 90.0,
                   edges: np.ndarray | None = None) -> FarFloor:
    """The far floor, its boundary points and the far walls (see the module's text).

    ``far_m``: the farthest depth the sensor reads at all, m; a boundary point must lie beyond
    it by ``beyond_rel`` (what stands there has no reading: not furniture at the range's edge).
    ``reliable_m``: (nearest, farthest) depth the sensor reads reliably, m; with
    ``config.unread_walls``, the floor's readings ending within it on unread rows that do not
    look like floor mark an *unread wall* there (one the sensor missed: met at a grazing angle).
    ``grazing_deg``: the sensor reads no surface met at a larger incidence, degrees.
    ``edges``: (H, W) bool Canny edgels; with ``config.bare_stop``, a run stops at the foot of a
    floor-coloured stretch without the floor's texture (:mod:`frame_parser.floor_texture`).
    """
    h, w = depth_m.shape
    nothing = FarFloor(np.zeros((h, w), bool), np.zeros((h, w), bool), np.zeros((0, 2)), np.zeros((0, 2), np.int64),
                       walls)
    if not config.enabled or not frame.found or frame.floor_plane < 0:
        return nothing
    floor = planes.labels == frame.floor_plane
    read = depth_m > 0
    if floor.sum() < config.min_floor_px or not (~read).any():
        return nothing
    other = read & ~floor
    # The floor's colour from its farthest readings (lit most like the floor beyond), when enough.
    reference = floor & (depth_m > config.reference_depth_m)
    if reference.sum() < config.min_floor_px:
        reference = floor
    index = colour_bins(rgb, config.bins)
    likeness = floor_likeness(rgb, reference, other, config.bins, config.window_px, index)
    looks_floor = likeness > config.likeness

    # Per column: its topmost floor reading, then the run up from it of unread, floor-like pixels.
    top = np.where(floor.any(axis=0), np.argmax(floor, axis=0), -1)  # (W,), -1: no floor in the column
    # A reading on the floor plane (the sparse ones near the range's end) continues the run too.
    rays_z = (((np.arange(h) - intrinsics.cy) / intrinsics.fy)[:, None] * frame.camera_from_manhattan[1, 2]
              + ((np.arange(w) - intrinsics.cx) / intrinsics.fx)[None, :] * frame.camera_from_manhattan[0, 2]
              + frame.camera_from_manhattan[2, 2])
    with np.errstate(divide="ignore", invalid="ignore"):
        floor_depth = np.where(rays_z < -1e-6, frame.camera_height_m / -rays_z, np.inf)
    on_floor = read & (np.abs(depth_m - floor_depth) < config.floor_band_rel * floor_depth)
    free = on_floor | (~read & looks_floor)
    bare = None
    if config.bare_stop and edges is not None:
        bare = bare_faces(rgb, edges, read, floor, top, floor_depth, free, intrinsics.fy, config)
        if bare is not None:
            free &= ~bare
    columns, stop_rows, length, last_blocked = run_ends(free, read, top, config, config.unread_walls)
    openings = None
    if config.through_openings and reliable_m is not None:
        columns, stop_rows, length, openings = through_openings(
            columns, stop_rows, length, last_blocked, depth_m, floor, on_floor, top, index, intrinsics, frame, walls,
            config, rgb, (reliable_m[0], reliable_m[1], far_m), np.cos(np.radians(grazing_deg)))
    if config.local_floor_rows > 0 and reliable_m is not None:
        columns, stop_rows, length = _local_floor(columns, stop_rows, length, top, free, likeness, read, floor, depth_m,
                                                  index, other, config, reliable_m[1], bare)
    if not len(columns):
        return nothing
    runs = (columns, stop_rows, length)
    columns, stop_rows, t, rays_m, beyond = _boundary_points(columns, stop_rows, length, intrinsics, frame, config,
                                                             far_m, reliable_m)
    edge = (_on_observed(*runs, intrinsics, frame, walls, config, reliable_m[1], far_m * (1.0 + config.beyond_rel))
            if config.far_openings and config.far_opening_edge and reliable_m is not None else None)
    if (beyond.sum() < config.min_columns and (~beyond).sum() < config.min_columns
            and (edge is None or len(edge[0]) < config.min_columns)):
        return nothing
    points_m = rays_m[:, :2] * t[:, None]
    far, point_wall = far_walls(points_m, walls, config)  # a wall unread in range often goes on beyond it
    lintel_runs: list[tuple[int, float, np.ndarray, np.ndarray]] = []
    threshold_columns, threshold_m = np.zeros(0, np.int64), np.zeros((0, 2))
    if config.far_openings and ((beyond & (point_wall >= 0)).any() or (edge is not None and len(edge[0]))):
        first = len(walls.walls)
        wall_lines = {j: (wall.axis, wall.position_m) for j, wall in enumerate(walls.walls)}
        wall_lines.update({first + k: (axis, position) for k, (axis, position, _) in enumerate(far)})
        lab = cv2.cvtColor(rgb, cv2.COLOR_RGB2LAB)
        tried = [columns[beyond], stop_rows[beyond], t[beyond], point_wall[beyond]]
        if edge is not None and len(edge[0]):
            # Tried apart from the points beyond on the same wall: those in a doorway alone, with
            # the wall's foot past them, may match its colour (tiles beside a grey wall).
            apart = first + len(far) + edge[3]
            wall_lines.update({int(k): wall_lines[int(j)] for k, j in zip(apart, edge[3])})
            tried = [np.concatenate([a, b]) for a, b in zip(tried, (*edge[:3], apart))]
        replaced, replaced_stops, lintel_runs = through_far_openings(
            *tried, wall_lines, read, on_floor, index, other, lab, rays_z, intrinsics, frame, config)
        if len(replaced):
            # The doorway's threshold still lies on its wall: its points keep the wall's extent.
            at_threshold = np.isin(columns, replaced) & beyond
            threshold_columns, threshold_m = columns[at_threshold], points_m[at_threshold]
            all_columns, all_stops, all_lengths = replace_runs(*runs, replaced, replaced_stops, top)
            columns, stop_rows, t, rays_m, beyond = _boundary_points(all_columns, all_stops, all_lengths, intrinsics,
                                                                     frame, config, far_m, reliable_m)
            points_m = rays_m[:, :2] * t[:, None]
            far, point_wall = far_walls(np.concatenate([points_m, threshold_m]), walls, config)
            point_wall = point_wall[:len(points_m)]
    mask = np.zeros((h, w), bool)
    for column, row in zip(columns[beyond], stop_rows[beyond]):
        mask[row + 1:top[column], column] = True
    mask &= ~read
    face = np.zeros((h, w), bool)
    face_rows = np.clip(stop_rows[None, :] - np.arange(config.end_rows)[:, None], 0, h - 1)
    face[face_rows, np.broadcast_to(columns, face_rows.shape)] = True
    face &= ~read
    top_height = frame.ceiling_height_m or frame.camera_height_m
    face_point = None
    if config.face_to_read and (beyond & (point_wall >= 0)).any():
        face_point, furniture = _faces(np.flatnonzero(beyond & (point_wall >= 0)), columns, stop_rows, t, point_wall,
                                       read, rays_z, rgb, frame.camera_height_m, top_height, config)
        furniture = np.pad(furniture, (0, len(walls.walls) + len(far) - len(furniture)))[len(walls.walls):]
        if config.furniture_before_m > 0 and furniture.any():
            dropped = _furniture_before_walls(far, furniture, walls, config.furniture_before_m)
            if dropped.any():
                # What stands there hides the wall behind: no wall, and its foot is no evidence.
                gone = np.isin(point_wall, len(walls.walls) + np.flatnonzero(dropped))
                face[face_rows[:, gone], np.broadcast_to(columns, face_rows.shape)[:, gone]] = False
                point_wall[gone] = -1
                far, point_wall = _kept(far, point_wall, ~dropped, None, len(walls.walls))
    doorways = _doorway_spans(lintel_runs, threshold_columns, threshold_m) if config.far_opening_sides else []
    added = [Wall(len(walls.walls) + k, axis, position, segments, True, (), (0.0, float(top_height)), 0,
                  low_segments_m=_open_at(segments, axis, position, doorways, config.observed_rel), far=True)
             for k, (axis, position, segments) in enumerate(far)]
    out_walls = WallSet(walls.walls + tuple(added), walls.labels, walls.furniture) if added else walls
    lintels = _lintels(lintel_runs, out_walls, (h, w), config) if lintel_runs else None
    return FarFloor(mask, face, points_m, np.stack([columns, stop_rows + 1], axis=1), out_walls, ~beyond, openings,
                    face_point, line_tolerances(points_m, config), point_wall, lintels)


def _doorway_spans(runs: list[tuple[int, float, np.ndarray, np.ndarray]], threshold_columns: np.ndarray,
                   threshold_m: np.ndarray) -> list[tuple[int, float, float, float]]:
    """Each far doorway under a lintel (``runs``: its wall's axis and position, m, its columns and
    lintel rows) as its wall's axis and position and its span along the wall, m: that of its
    threshold's points (``threshold_m`` (N, 2), Manhattan xy, in ``threshold_columns`` (N,))."""
    spans = []
    for axis, position, columns, _ in runs:
        along = threshold_m[np.isin(threshold_columns, columns), 1 - axis]
        if len(along) >= 2:
            spans.append((axis, position, float(along.min()), float(along.max())))
    return spans


def _open_at(segments: tuple[tuple[float, float], ...], axis: int, position: float,
             doorways: list[tuple[int, float, float, float]], rel: float) -> tuple[tuple[float, float], ...]:
    """A far wall's lower-part stretches (:attr:`frame_parser.walls.Wall.low_segments_m`): its
    ``segments`` (along it, m) less the spans of the ``doorways`` (:func:`_doorway_spans`) found
    under a lintel on its line (``axis``, ``position``, m; within ``rel`` of its distance) --
    their sides are seen ends, so breaking the wall there costs the layout less (ours); none
    without such a doorway."""
    spans = [(a0, a1) for on_axis, on, a0, a1 in doorways
             if on_axis == axis and abs(on - position) <= rel * abs(position)]
    if not spans:
        return ()
    pieces = list(segments)
    for a0, a1 in spans:
        pieces = [part for s0, s1 in pieces
                  for part in ((s0, min(s1, a0)), (max(s0, a1), s1)) if part[1] > part[0]]
    return tuple(pieces)


def _lintels(runs: list[tuple[int, float, np.ndarray, np.ndarray]], walls: WallSet, shape: tuple[int, int],
             config: FarFloorConfig) -> np.ndarray | None:
    """:attr:`FarFloor.lintels` from each far doorway's wall (axis, position, m), columns and
    lintel rows: the wall of ``walls`` on that line (within ``observed_rel`` of its distance)."""
    lintels = np.full(shape, -1, np.int32)
    for axis, position, columns, rows in runs:
        same = [wall for wall in walls.walls if wall.axis == axis
                and abs(wall.position_m - position) <= config.observed_rel * abs(position)]
        if not same:
            continue
        wall = min(same, key=lambda candidate: abs(candidate.position_m - position))
        for column, row in zip(columns, rows):
            lintels[:max(int(row), 0), column] = wall.wall_id  # a lintel over the image: none of it seen
    return lintels if (lintels >= 0).any() else None


def _boundary_points(columns: np.ndarray, stop_rows: np.ndarray, length: np.ndarray, intrinsics: CameraIntrinsics,
                     frame: ManhattanFrame, config: FarFloorConfig, far_m: float,
                     reliable_m: tuple[float, float] | None
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The runs ``columns, stop_rows, length`` that end in a boundary point: where the run's top
    pixel's ray meets the floor beyond the sensor's range (or, with ``unread_walls``, within its
    reliable range). Returns their columns, stop rows, depths there (m), rays (N, 3) and whether
    each lies beyond the range."""
    rays_m = pixel_rays_m(columns, stop_rows + 0.5, intrinsics, frame)
    t = depth_to_floor(rays_m, frame)
    down = np.isfinite(t)
    beyond = down & (t > far_m * (1.0 + config.beyond_rel)) & (t < config.max_depth_m) & (length >= config.min_run_px)
    unread = np.zeros_like(beyond)
    if config.unread_walls and reliable_m is not None:
        unread = down & (t >= reliable_m[0]) & (t <= reliable_m[1])
    keep = beyond | unread
    return columns[keep], stop_rows[keep], t[keep], rays_m[keep], beyond[keep]


def _on_observed(columns: np.ndarray, stop_rows: np.ndarray, length: np.ndarray, intrinsics: CameraIntrinsics,
                 frame: ManhattanFrame, walls: WallSet, config: FarFloorConfig, near_m: float, far_m: float
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The runs ``columns, stop_rows, length`` that end on the floor between ``near_m`` and
    ``far_m`` (camera z; past the reliable range, short of a boundary point's) on an observed
    wall's line (within :func:`line_tolerances`): an observed wall's foot past the sensor's
    reach, its upper part read -- where a doorway in it may be told by colour
    (``config.far_opening_edge``). Returns their columns, stop rows, depths (m) and walls
    (indices into ``walls.walls``)."""
    rays_m = pixel_rays_m(columns, stop_rows + 0.5, intrinsics, frame)
    t = depth_to_floor(rays_m, frame)
    at = np.isfinite(t) & (t > near_m) & (t <= far_m) & (length >= config.min_run_px)
    points_m = rays_m[:, :2] * np.where(at, t, 0.0)[:, None]
    tolerance = line_tolerances(points_m, config)
    wall_of = np.full(len(columns), -1, np.int64)
    for j, wall in enumerate(walls.walls):
        if wall.far or not wall.segments_m:
            continue
        on = at & (wall_of < 0) & (np.abs(points_m[:, wall.axis] - wall.position_m) <= tolerance[:, wall.axis])
        wall_of[on] = j
    keep = wall_of >= 0
    return columns[keep], stop_rows[keep], t[keep], wall_of[keep]


def _local_floor(columns: np.ndarray, stop_rows: np.ndarray, length: np.ndarray, top: np.ndarray, free: np.ndarray,
                 likeness: np.ndarray, read: np.ndarray, floor: np.ndarray, depth_m: np.ndarray, index: np.ndarray,
                 other: np.ndarray, config: FarFloorConfig, reliable_far_m: float, bare: np.ndarray | None = None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where the floor is read to the range's end and its run stops there, it goes on in its own
    colour (ours).

    The floor's colour model is built from its farthest readings over the whole image; the
    next room's floor read through a doorway up to the range's end, a colour the rest of the
    floor lacks (boards where this room has carpet, and a wooden desk among what is not floor),
    is then no floor-like colour, and its run stops at its last reading, so its far wall is
    never found. For columns ``min_columns`` together whose topmost floor reading lies past
    the reliable range (``reliable_far_m``) and whose run is shorter than ``local_floor_run_px``
    (after the runs through doorways, :func:`frame_parser.doorways.through_openings`), a
    model from the ``local_floor_rows`` rows of floor readings from there down, against
    ``other``, joins ``free`` (this floor's colour goes on mattering: the next room's floor
    past a strip of boards) for a new run -- unless those readings look like the floor to its
    own model (``likeness`` (H, W), above ``config.likeness`` on average): then what stopped
    the run is no floor, and the local model would only take it for one. ``bare`` (H, W), optional:
    rows no run crosses (:func:`frame_parser.floor_texture.bare_faces`). Returns ``columns, stop_rows, length`` with those
    runs replacing theirs (see :func:`frame_parser.floor_colour.run_ends`)."""
    h, w = read.shape
    short = columns[length < config.local_floor_run_px]
    at = short[depth_m[top[short], short] >= reliable_far_m]
    new_columns, new_stops = [], []
    for piece in np.split(at, np.flatnonzero(np.diff(at) > config.opening_gap_px) + 1):
        if len(piece) < config.min_columns:
            continue
        rows = np.clip(top[piece][None, :] + np.arange(config.local_floor_rows)[:, None], 0, h - 1)
        band = np.zeros((h, w), bool)
        band[rows, np.broadcast_to(piece, rows.shape)] = True
        band &= floor
        if not band.any() or likeness[band].mean() > config.likeness:
            continue  # a floor its own model knows
        looks = looks_like_near(index, band, other, piece, int(top[piece].max()), config)
        piece_top = np.full(w, -1)
        piece_top[piece] = top[piece]
        piece_free = free | (~read & looks)
        if bare is not None:
            piece_free &= ~bare
        cols, stops, _, _ = run_ends(piece_free, read, piece_top, config, True)
        longer = top[cols] - stops - 1 >= config.min_run_px
        new_columns.append(cols[longer])
        new_stops.append(stops[longer])
    if not new_columns:
        return columns, stop_rows, length
    return replace_runs(columns, stop_rows, length, np.concatenate(new_columns), np.concatenate(new_stops), top)


def line_tolerances(points_m: np.ndarray, config: FarFloorConfig) -> np.ndarray:
    """(N, 2) how far a Manhattan line may pass from each boundary point's x (y) and hold it, m:
    ``line_tolerance_rel`` of the coordinate, never less than ``line_tolerance_m``."""
    return np.maximum(config.line_tolerance_rel * np.abs(points_m), config.line_tolerance_m)


def _faces(points: np.ndarray, columns: np.ndarray, stop_rows: np.ndarray, depth_m: np.ndarray,
           point_wall: np.ndarray, read: np.ndarray, rays_z: np.ndarray, rgb: np.ndarray, camera_height_m: float,
           top_m: float, config: FarFloorConfig) -> tuple[np.ndarray | None, np.ndarray]:
    """(H, W) int32 :attr:`FarFloor.face_point` for the boundary points ``points`` (indices), or
    None; and per wall (index of ``point_wall``) whether it is furniture (see below).

    Each one's column from its stop row up to the row under the column's nearest reading above
    it, no higher than where a wall standing on the point reaches ``top_m`` above the floor
    (``rays_z`` (H, W): each pixel's ray's height per unit depth, Manhattan frame; ``depth_m``:
    each point's depth, camera z). With ``config.face_colour``, a column whose run changes
    colour going up -- the mean CIELAB colour ``face_low_m`` above the floor against that within
    ``face_high_m``, more than ``face_colour`` apart -- shows something lower than a wall (a box
    before the wall, which shows above it; a person, above whose head it does) and has no face;
    the run is followed up to the high band's top for this even where the face stops lower (an
    unseen ceiling is put at the camera's height). A column with pixels in one band only keeps
    its face. A wall (``point_wall``) whose points keep their faces less often than
    ``face_keep_share`` keeps none: furniture, with the wall showing over and between it.
    """
    reach = max(top_m, config.face_high_m[1]) if config.face_colour > 0 else top_m
    rows, cols, point, height = _runs_up(points, columns, stop_rows, depth_m, read, rays_z, camera_height_m, reach)
    keep = np.ones(len(depth_m), bool)
    if config.face_colour > 0 and len(rows):
        keep = ~_colour_changes(rows, cols, point, height, rgb, len(depth_m), config)
        walls_of = point_wall[points]
        before = np.bincount(walls_of, minlength=point_wall.max() + 1)
        after = np.bincount(walls_of[keep[points]], minlength=len(before))
        furniture = (before > 0) & (after < config.face_keep_share * before)
        keep &= ~furniture[np.maximum(point_wall, 0)]
    else:
        furniture = np.zeros(point_wall.max() + 1, bool)
    shown = keep[point] & (height <= top_m)
    if not shown.any():
        return None, furniture
    out = np.full(read.shape, -1, np.int32)
    out[rows[shown], cols[shown]] = point[shown]
    return out, furniture


def _furniture_before_walls(far: list[tuple[int, float, tuple[tuple[float, float], ...]]], furniture: np.ndarray,
                            walls: WallSet, before_m: float) -> np.ndarray:
    """(K,) bool: the far walls ``far`` to drop -- those the face test took for furniture
    (``furniture``, per far wall) whose rays through an end of their extent go on to meet another
    wall's line, observed or far and not itself furniture, at most ``before_m`` farther: a box
    before the next room's wall ends the floor's run there, the wall shows over it (ours)."""
    lines = [(w.axis, w.position_m) for w in walls.walls if not w.blind and w.segments_m]
    lines += [(axis, position) for (axis, position, segments), furn in zip(far, furniture) if not furn and segments]
    drop = np.zeros(len(far), bool)
    for k, (axis, position, segments) in enumerate(far):
        if not furniture[k] or not segments:
            continue
        ends_m = np.zeros((2, 2))
        ends_m[:, axis] = position
        ends_m[:, 1 - axis] = (segments[0][0], segments[-1][1])
        for other_axis, other in lines:
            with np.errstate(divide="ignore", invalid="ignore"):
                scale = other / ends_m[:, other_axis]  # the rays through the ends meet its line at scale * end
            farther = (scale > 1.0) & ((scale - 1.0) * np.linalg.norm(ends_m, axis=1) <= before_m)
            if farther.any():
                drop[k] = True
                break
    return drop


def _colour_changes(rows: np.ndarray, cols: np.ndarray, point: np.ndarray, height: np.ndarray, rgb: np.ndarray,
                    n: int, config: FarFloorConfig) -> np.ndarray:
    """(n,) bool: the points whose unread pixels above them (:func:`_runs_up`'s ``rows, cols,
    point, height``) change colour going up -- the mean CIELAB colour ``face_low_m`` above the
    floor against that within ``face_high_m``, more than ``face_colour`` apart; a point with
    pixels in one band only does not."""
    lab = cv2.cvtColor(np.ascontiguousarray(rgb[rows, cols][:, None]), cv2.COLOR_RGB2LAB)[:, 0].astype(np.float64)
    low = (height >= config.face_low_m[0]) & (height <= config.face_low_m[1])
    high = (height >= config.face_high_m[0]) & (height <= config.face_high_m[1])
    n_low, n_high = np.bincount(point[low], minlength=n), np.bincount(point[high], minlength=n)
    mean_low = np.stack([np.bincount(point[low], lab[low, c], n) for c in range(3)], 1) / np.maximum(n_low, 1)[:, None]
    mean_high = (np.stack([np.bincount(point[high], lab[high, c], n) for c in range(3)], 1)
                 / np.maximum(n_high, 1)[:, None])
    return (n_low > 0) & (n_high > 0) & (np.linalg.norm(mean_low - mean_high, axis=1) > config.face_colour)


def _runs_up(points: np.ndarray, columns: np.ndarray, stop_rows: np.ndarray, depth_m: np.ndarray,
             read: np.ndarray, rays_z: np.ndarray, camera_height_m: float, top_m: float
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The unread pixels over the boundary points ``points``: each one's column from its stop row
    up to the row under its nearest reading above, no higher than ``top_m`` above the floor at
    the point's depth. Returns their rows, columns, points and heights above the floor (m)."""
    h = read.shape[0]
    cols, stops = columns[points], stop_rows[points]
    r0 = max(int(np.argmax((rays_z[:, cols] * depth_m[points][None, :] <= top_m - camera_height_m).any(axis=1))), 0)
    rows = np.arange(r0, h)[:, None]
    band = read[r0:, cols]
    above = rows <= stops[None, :]
    read_above = band & above
    first = np.where(read_above.any(axis=0), r0 + len(rows) - np.argmax(read_above[::-1], axis=0), 0)  # under it
    height = camera_height_m + rays_z[r0:, cols] * depth_m[points][None, :]
    keep = above & (rows >= first[None, :]) & (height <= top_m) & ~band
    r, k = np.nonzero(keep)
    return r + r0, cols[k], points[k], height[r, k]


def far_walls(points_m: np.ndarray, walls: WallSet, config: FarFloorConfig
              ) -> tuple[list[tuple[int, float, tuple[tuple[float, float], ...]]], np.ndarray]:
    """Far walls from the boundary points: the Manhattan lines most of them lie on, greedily.

    A point lies on the line x = c (or y = c) within ``line_tolerance_rel`` of its own x (or y),
    never less than ``line_tolerance_m``: its error is along its ray, a few per cent of the range
    per image row at the floor's far end, and the line's coordinate takes that share of it. A line needs
    ``min_columns`` points, and is dropped when it is an observed wall. Its segments are its
    points' extent along it, split at gaps wider than ``max_gap_rel`` of the points' distance.

    Returns
    -------
    list of (axis, position_m, segments_m)
        The far walls.
    (N,) int64
        Each point's wall: its index in ``walls.walls`` followed by the far walls, -1 for none
        (a line of too few points, or one that ended up with no segment).
    """
    remaining = np.ones(len(points_m), bool)
    tolerances = line_tolerances(points_m, config)
    out: list[tuple[int, float, tuple[tuple[float, float], ...]]] = []
    observed = list(walls.walls)
    assigned = np.full(len(points_m), -1, np.int64)
    while remaining.sum() >= config.min_columns:
        best = None
        for axis in (0, 1):
            values, tolerance = points_m[:, axis], tolerances[:, axis]
            # Each remaining point proposes its own line; its support is the points within tolerance of it.
            near = np.abs(values[:, None] - values[None, :]) <= tolerance[None, :]
            support = (near & remaining[:, None] & remaining[None, :]).sum(axis=0)
            k = int(np.argmax(support))
            if best is None or support[k] > best[0]:
                best = (int(support[k]), axis, k)
        count, axis, k = best
        if count < config.min_columns:
            break
        inliers = remaining & (np.abs(points_m[:, axis] - points_m[k, axis]) <= tolerances[k, axis])
        remaining &= ~inliers
        position = float(np.median(points_m[inliers, axis]))
        if abs(position) < 1e-3:
            continue
        same = [j for j, w in enumerate(observed) if coincides_with_observed(axis, position, [w], config.observed_rel)]
        if same:  # the points lie on that wall (the nearest such)
            assigned[inliers] = min(same, key=lambda j: abs(observed[j].position_m - position))
            continue
        segments = _segments(points_m[inliers, 1 - axis], position, config)
        if not segments:
            continue
        assigned[inliers] = len(observed)
        out.append((axis, position, segments))
        observed.append(Wall(-1, axis, position, segments, True, (), (0.0, 0.0), 0))
    if config.corner_monotone > 0 and out:
        out, assigned = _corner_lines(points_m, assigned, out, observed, len(walls.walls), tolerances, config)
    if config.seen_through_share > 0 and out:
        out, assigned = _drop_seen_through(points_m, assigned, out, observed, len(walls.walls),
                                           config.seen_through_share)
    return out, assigned


def _segments(along: np.ndarray, position: float, config: FarFloorConfig) -> tuple[tuple[float, float], ...]:
    """A far line's segments: its points' coordinates ``along`` it (N,), split at gaps wider
    than ``max_gap_rel`` of their distance; pieces of fewer than half ``min_columns`` dropped."""
    along = np.sort(along)
    if len(along) == 0:
        return ()
    gap = config.max_gap_rel * np.hypot(position, along[:-1])  # of each point's distance
    pieces = np.split(along, np.flatnonzero(np.diff(along) > gap) + 1)
    return tuple((float(p[0]), float(p[-1])) for p in pieces if len(p) >= config.min_columns // 2)


def _corner_lines(points_m: np.ndarray, assigned: np.ndarray,
                  out: list[tuple[int, float, tuple[tuple[float, float], ...]]], lines: list[Wall],
                  n_walls: int, tolerances: np.ndarray, config: FarFloorConfig
                  ) -> tuple[list[tuple[int, float, tuple[tuple[float, float], ...]]], np.ndarray]:
    """Side walls past a far corner, from points the greedy search gave the far wall (ours).

    Seen obliquely, a side wall's points sweep along it a few centimetres per column, and
    its first stretch past the corner lies within the far wall's tolerance (a few per cent of
    its distance, along the rays): the far wall takes them and what remains is too few for a
    line. A line (proposed by a point unassigned or on a perpendicular far wall) takes the
    points within its tolerance that are unassigned or nearer to it than to their perpendicular
    far wall (in tolerances), where they number ``min_columns``, in the order of their rays
    their coordinate along it changes steadily (``corner_monotone``), and the far walls they
    leave keep no point beyond it (seen from the camera: a corner, not a stub); those keep
    the segments of the points they still have (none: dropped, with their points on none).
    ``lines`` (the observed walls then the far ones) is kept in step, in place.
    """
    assigned = assigned.copy()
    axes = np.array([line.axis for line in lines])
    positions = np.array([line.position_m for line in lines])
    direction = points_m.mean(axis=0)
    direction /= max(float(np.linalg.norm(direction)), 1e-9)
    angle = np.arctan2(direction[0] * points_m[:, 1] - direction[1] * points_m[:, 0], points_m @ direction)
    far = assigned >= n_walls
    for _ in range(len(points_m)):
        own_axis = np.where(far, axes[np.maximum(assigned, 0)], -1)
        # Each point's distance from its own line, in its tolerances (inf where it has none).
        own_residual = np.full(len(points_m), np.inf)
        idx = np.flatnonzero(far)
        own_residual[idx] = (np.abs(points_m[idx, own_axis[idx]] - positions[assigned[idx]])
                             / tolerances[idx, own_axis[idx]])
        best = None
        for axis in (0, 1):
            free = (assigned == -1) | (far & (own_axis == 1 - axis))
            values, tolerance = points_m[:, axis], tolerances[:, axis]
            offset = np.abs(values[:, None] - values[None, :])  # [i, k]: point i from k's line
            takes = (offset <= tolerance[None, :]) & free[:, None] & free[None, :]
            takes &= (offset / tolerance[:, None] < own_residual[:, None]) | (assigned == -1)[:, None]
            support = takes.sum(axis=0)
            for k in np.argsort(-support):
                if support[k] < config.min_columns or (best is not None and support[k] <= best[0]):
                    break
                members = np.flatnonzero(takes[:, k])
                if not np.any(assigned[members] >= 0):
                    continue  # the greedy search had these: too few
                order = members[np.argsort(angle[members])]
                along = points_m[order, 1 - axis]
                if np.ptp(along) <= 0 or np.ptp(angle[order]) <= 0:
                    continue
                steady = abs(float(np.corrcoef(angle[order], along)[0, 1]))
                if steady < config.corner_monotone:
                    continue
                position = float(np.median(values[members]))
                # A corner: what the walls it takes from keep lies on the camera's side of it.
                left = np.isin(assigned, np.unique(assigned[members][assigned[members] >= n_walls]))
                left[members] = False
                if np.any(np.sign(position) * values[left] > abs(position) + tolerance[left]):
                    continue
                best = (int(support[k]), axis, members, position)
                break
        if best is None:
            break
        _, axis, members, position = best
        if coincides_with_observed(axis, position, lines, config.observed_rel):
            break
        segments = _segments(points_m[members, 1 - axis], position, config)
        if not segments:
            break
        assigned[members] = len(lines)
        far[members] = True
        out.append((axis, position, segments))
        lines.append(Wall(-1, axis, position, segments, True, (), (0.0, 0.0), 0))
        axes = np.append(axes, axis)
        positions = np.append(positions, position)
    # The far walls that gave points keep the segments of those they still have.
    keep = np.ones(len(out), bool)
    for k, (axis, position, segments) in enumerate(out):
        own = assigned == n_walls + k
        new = _segments(points_m[own, 1 - axis], position, config)
        if new != segments:
            if new:
                out[k] = (axis, position, new)
            else:
                keep[k] = False
                assigned[own] = -1
    return _kept(out, assigned, keep, lines, n_walls)


def _kept(out: list[tuple[int, float, tuple[tuple[float, float], ...]]], assigned: np.ndarray, keep: np.ndarray,
          lines: list[Wall] | None, n_walls: int
          ) -> tuple[list[tuple[int, float, tuple[tuple[float, float], ...]]], np.ndarray]:
    """The far walls ``out`` that ``keep`` (bool per wall) keeps, and ``assigned`` renumbered to
    match (a dropped wall's points must already lie on none); ``lines`` (the observed walls then
    the far ones), where given, is cut to match, in place."""
    if keep.all():
        return out, assigned
    index = np.full(len(out), -1, np.int64)
    index[keep] = n_walls + np.arange(keep.sum())
    far = assigned >= n_walls
    assigned[far] = index[assigned[far] - n_walls]
    if lines is not None:
        lines[n_walls:] = [line for line, kept in zip(lines[n_walls:], keep) if kept]
    return [line for line, kept in zip(out, keep) if kept], assigned


def _drop_seen_through(points_m: np.ndarray, assigned: np.ndarray,
                       out: list[tuple[int, float, tuple[tuple[float, float], ...]]], lines: list[Wall],
                       n_walls: int, share: float
                       ) -> tuple[list[tuple[int, float, tuple[tuple[float, float], ...]]], np.ndarray]:
    """Far walls the floor is seen on behind, in the columns of their own points, dropped.

    Runs up a floor whose colour shades into the wall's stop short of its foot at random, by
    rows that are tenths of a metre there: the nearer of their points can make a line of their
    own, interleaved with the points on the wall. The points of a farther parallel line
    (``lines``: the observed walls then the far ones) whose rays cross a far wall within one of
    its segments show the floor going on behind it; where they number ``share`` times its own
    points or more, it is no wall, and its points lie on none (given to the farther line, they
    would fail its face test: :func:`_faces`, ``face_keep_share``); ``lines`` is cut to match,
    in place.
    """
    assigned = assigned.copy()
    keep = np.ones(len(out), bool)
    for k, (axis, position, segments) in enumerate(out):
        own = assigned == n_walls + k
        values = points_m[:, axis]
        with np.errstate(divide="ignore", invalid="ignore"):
            crossing = points_m[:, 1 - axis] * position / values  # where each point's ray meets the line
        within = np.zeros(len(points_m), bool)
        for a, b in segments:
            within |= (crossing >= a) & (crossing <= b)
        farther = [j for j, line in enumerate(lines) if j != n_walls + k and line.axis == axis
                   and np.sign(line.position_m) == np.sign(position) and abs(line.position_m) > abs(position)
                   and (j < n_walls or keep[j - n_walls])]
        behind = np.isin(assigned, farther) & within & (np.sign(values) == np.sign(position))
        if own.sum() and behind.sum() >= share * own.sum():
            keep[k] = False
            assigned[own] = -1
    return _kept(out, assigned, keep, lines, n_walls)
