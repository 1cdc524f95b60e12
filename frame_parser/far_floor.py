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

The layout (Sec. II-F) then counts a far-floor pixel ``layout.far_floor_weight``
against any wall that would stand in front of it, as it counts a reading
seen through a wall; the far walls give the intervals their ends.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from frame_parser.config import FarFloorConfig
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
        ``opening_rel``), m (0 elsewhere); see :func:`_through_openings`.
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


def colour_bins(rgb: np.ndarray, bins: tuple[int, int, int]) -> np.ndarray:
    """(H, W) int32: each pixel's bin of a (hue, saturation, value) histogram of ``bins`` bins."""
    hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV_FULL)
    shift = [8 - int(np.log2(b)) for b in bins]  # bins are powers of two: index = value >> shift
    return (((hsv[..., 0] >> shift[0]).astype(np.int32) * bins[1] + (hsv[..., 1] >> shift[1])) * bins[2]
            + (hsv[..., 2] >> shift[2]))


def floor_likeness(rgb: np.ndarray, floor: np.ndarray, other: np.ndarray, bins: tuple[int, int, int],
                   window_px: int, index: np.ndarray | None = None) -> np.ndarray:
    """(H, W) float32 in [0, 1]: how much a pixel's colour looks like the floor's.

    The ratio h_floor / (h_floor + h_other + u) of the two colour histograms (each a
    distribution, so equal priors) and a uniform one u (a colour neither has shown much of is no
    evidence: a carpet beyond the range in a bin where a few shaded floor pixels fell), looked
    up per pixel and averaged over ``window_px`` x ``window_px``.
    ``floor`` and ``other`` are (H, W) bool masks of the pixels that build the two histograms;
    ``index``: :func:`colour_bins` of ``rgb``, when already computed.
    """
    if index is None:
        index = colour_bins(rgb, bins)
    return cv2.blur(likeness_table(index, floor, other, bins)[index], (window_px, window_px))


def likeness_table(index: np.ndarray, floor: np.ndarray, other: np.ndarray, bins: tuple[int, int, int]
                   ) -> np.ndarray:
    """(bins product,) float32: :func:`floor_likeness`'s ratio per colour bin, before smoothing."""
    size = bins[0] * bins[1] * bins[2]
    h_floor = np.bincount(index[floor], minlength=size).astype(np.float64)
    h_other = np.bincount(index[other], minlength=size).astype(np.float64)
    h_floor /= max(h_floor.sum(), 1.0)
    h_other /= max(h_other.sum(), 1.0)
    return (h_floor / (h_floor + h_other + 1.0 / size)).astype(np.float32)


def find_far_floor(rgb: np.ndarray, depth_m: np.ndarray, intrinsics: CameraIntrinsics, planes: PlaneSet,
                   frame: ManhattanFrame, walls: WallSet, config: FarFloorConfig, far_m: float,
                   reliable_m: tuple[float, float] | None = None, grazing_deg: float = 90.0) -> FarFloor:
    """The far floor, its boundary points and the far walls (see the module's text).

    ``far_m``: the farthest depth the sensor reads at all, m; a boundary point must lie beyond
    it by ``beyond_rel`` (what stands there has no reading: not furniture at the range's edge).
    ``reliable_m``: (nearest, farthest) depth the sensor reads reliably, m; with
    ``config.unread_walls``, the floor's readings ending within it on unread rows that do not
    look like floor mark an *unread wall* there (one the sensor missed: met at a grazing angle).
    ``grazing_deg``: the sensor reads no surface met at a larger incidence, degrees.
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
    columns, stop_rows, length, last_blocked = _run_ends(free, read, top, config, config.unread_walls)
    openings = None
    if config.through_openings and reliable_m is not None:
        columns, stop_rows, length, openings = _through_openings(
            columns, stop_rows, length, last_blocked, depth_m, floor, on_floor, top, index, intrinsics, frame, walls,
            config, rgb, (reliable_m[0], reliable_m[1], far_m), np.cos(np.radians(grazing_deg)))
    if not len(columns):
        return nothing
    # The boundary point: where the run's top pixel's ray meets the floor, beyond the sensor's range.
    rays_m = _rays_m(columns, stop_rows + 0.5, intrinsics, frame)
    t = _floor_depth(rays_m, frame)
    down = np.isfinite(t)
    beyond = down & (t > far_m * (1.0 + config.beyond_rel)) & (t < config.max_depth_m) & (length >= config.min_run_px)
    unread = np.zeros_like(beyond)
    if config.unread_walls and reliable_m is not None:
        unread = down & (t >= reliable_m[0]) & (t <= reliable_m[1])
    keep = beyond | unread
    columns, stop_rows, t, rays_m, beyond = columns[keep], stop_rows[keep], t[keep], rays_m[keep], beyond[keep]
    if beyond.sum() < config.min_columns and (~beyond).sum() < config.min_columns:
        return nothing
    points_m = rays_m[:, :2] * t[:, None]
    mask = np.zeros((h, w), bool)
    for column, row in zip(columns[beyond], stop_rows[beyond]):
        mask[row + 1:top[column], column] = True
    mask &= ~read
    face = np.zeros((h, w), bool)
    face_rows = np.clip(stop_rows[None, :] - np.arange(config.end_rows)[:, None], 0, h - 1)
    face[face_rows, np.broadcast_to(columns, face_rows.shape)] = True
    face &= ~read
    top_height = frame.ceiling_height_m or frame.camera_height_m
    far, point_wall = far_walls(points_m, walls, config)  # a wall unread in range often goes on beyond it
    face_point = None
    if config.face_to_read and (beyond & (point_wall >= 0)).any():
        face_point = _faces(np.flatnonzero(beyond & (point_wall >= 0)), columns, stop_rows, t, point_wall, read,
                            rays_z, rgb, frame.camera_height_m, top_height, config)
    added = [Wall(len(walls.walls) + k, axis, position, segments, True, (), (0.0, float(top_height)), 0, far=True)
             for k, (axis, position, segments) in enumerate(far)]
    out_walls = WallSet(walls.walls + tuple(added), walls.labels) if added else walls
    return FarFloor(mask, face, points_m, np.stack([columns, stop_rows + 1], axis=1), out_walls, ~beyond, openings,
                    face_point, line_tolerances(points_m, config), point_wall)


def line_tolerances(points_m: np.ndarray, config: FarFloorConfig) -> np.ndarray:
    """(N, 2) how far a Manhattan line may pass from each boundary point's x (y) and hold it, m:
    ``line_tolerance_rel`` of the coordinate, never less than ``line_tolerance_m``."""
    return np.maximum(config.line_tolerance_rel * np.abs(points_m), config.line_tolerance_m)


def _faces(points: np.ndarray, columns: np.ndarray, stop_rows: np.ndarray, depth_m: np.ndarray,
           point_wall: np.ndarray, read: np.ndarray, rays_z: np.ndarray, rgb: np.ndarray, camera_height_m: float,
           top_m: float, config: FarFloorConfig) -> np.ndarray | None:
    """(H, W) int32 :attr:`FarFloor.face_point` for the boundary points ``points`` (indices), or None.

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
    shown = keep[point] & (height <= top_m)
    if not shown.any():
        return None
    out = np.full(read.shape, -1, np.int32)
    out[rows[shown], cols[shown]] = point[shown]
    return out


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


def _run_ends(free: np.ndarray, read: np.ndarray, top: np.ndarray, config: FarFloorConfig,
              short_runs: bool, long_gaps: tuple[int, int] = (0, 0)) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each column's run of ``free`` pixels up from its topmost floor reading ``top``, and its end.

    The run goes on over fewer than ``config.max_gap_px`` rows that are not free, and with
    ``long_gaps`` = (gap, stretch) over fewer than ``gap`` rows between two stretches of free
    rows ``stretch`` long or more (planks of two shades, not a chair's seat over the floor).

    Returns the columns whose run ends on something unread that is not floor (a wall beyond the
    range), not on a reading, with the ``end_rows`` above its end staying so; each one's stop row
    (the row above the run's top) and run length, rows (runs shorter than ``min_run_px`` only with
    ``short_runs``); and every column's stop row, (W,), -1 where none.
    """
    h = free.shape[0]
    rows = np.arange(h)[:, None]
    if config.max_gap_px > 0:  # a dark plank or a grout line on the floor does not end it
        kernel = np.ones((config.max_gap_px + 1, 1), np.uint8)
        free = cv2.morphologyEx(free.astype(np.uint8), cv2.MORPH_CLOSE, kernel).astype(bool) | free
    if long_gaps[0] > 0:
        stretches = cv2.morphologyEx(free.astype(np.uint8), cv2.MORPH_OPEN, np.ones((long_gaps[1], 1), np.uint8))
        free = cv2.morphologyEx(stretches, cv2.MORPH_CLOSE, np.ones((long_gaps[0] + 1, 1), np.uint8)).astype(bool) | free
    blocked = ~free & (rows < top[None, :])
    # The lowest blocked row above the floor's top ends the run; the run is the rows between.
    last_blocked = np.where(blocked.any(axis=0), h - 1 - np.argmax(blocked[::-1], axis=0), -1)
    length = top - (last_blocked + 1)
    columns = np.flatnonzero((top > 0) & (last_blocked >= 0) & ((length >= config.min_run_px) | short_runs))
    stop_rows = last_blocked[columns]
    above = np.clip(stop_rows[None, :] - np.arange(config.end_rows)[:, None], 0, h - 1)  # (end_rows, n)
    ends = (~read[stop_rows, columns] & (free[above, columns[None, :]].mean(axis=0) <= config.end_floor_share)
            & (read[above, columns[None, :]].mean(axis=0) <= config.end_floor_share))
    return columns[ends], stop_rows[ends], length[columns[ends]], last_blocked


def _rays_m(columns: np.ndarray, rows: np.ndarray, intrinsics: CameraIntrinsics, frame: ManhattanFrame
            ) -> np.ndarray:
    """(N, 3) the rays through image points (column, row: fractional rows allowed), Manhattan
    frame, scaled to unit depth (camera z)."""
    x_n = (columns - intrinsics.cx) / intrinsics.fx
    y_n = (rows - intrinsics.cy) / intrinsics.fy
    return np.stack([x_n, y_n, np.ones_like(x_n)], axis=1) @ frame.camera_from_manhattan


def _floor_depth(rays_m: np.ndarray, frame: ManhattanFrame) -> np.ndarray:
    """(N,) the depth (camera z) at which rays of unit depth (:func:`_rays_m`) meet the floor, m
    (inf where a ray does not point down)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(rays_m[:, 2] < -1e-6, frame.camera_height_m / -rays_m[:, 2], np.inf)


FLANKED_CHANCE = 1e-3
"""The read chance given a wall past the range where it is read either side of a doorway-wide
gap (``opening_flanked_m``): above 0, so the columns are tried, and below any
``opening_read_chance``, so they must pass :func:`_seen_through`'s test against the sides."""


def _through_openings(columns: np.ndarray, stop_rows: np.ndarray, length: np.ndarray, last_blocked: np.ndarray,
                      depth_m: np.ndarray, floor: np.ndarray, on_floor: np.ndarray, top: np.ndarray,
                      index: np.ndarray, intrinsics: CameraIntrinsics, frame: ManhattanFrame, walls: WallSet,
                      config: FarFloorConfig, rgb: np.ndarray, range_m: tuple[float, float, float],
                      cos_grazing: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """The floor through a doorway: the next room's floor, in its own colour (ours).

    A column whose floor (its readings, or unread pixels of its colour) ends on an observed wall's
    plane (to within ``opening_rel`` of its distance, either side) with no reading above -- where the wall
    would have been read -- looks through an opening in that wall down to the floor: a doorway.
    What shows right above the floor's end there is the next room's floor, whatever its colour;
    the run goes on up over pixels that look like *it* (a colour model from the
    ``opening_band_px`` rows above the floor's end, per opening, rebuilt ``opening_grow`` times
    from the run it gave) and ends where the next room's wall stands. Such runs replace the
    columns' runs over the near floor's colour, which stopped at the threshold. With
    ``opening_at_reading``, a column whose run ends on no wall is tried again from its topmost
    floor reading, up to ``opening_reading_rel`` past a wall's plane: the next room's floor, read
    past the threshold, joined the floor's colour model and the run went on over part of it.
    The wall is not there when its band is read less than ``opening_read_share`` as often as the
    sensor would read it (certainly within its reliable range, less and less over its dropout
    ramp: ``range_m`` = (nearest reading, ramp start, farthest reading), m; never where met more obliquely than
    the grazing angle, ``cos_grazing`` its cosine) and it would be read at least
    ``opening_read_chance`` of the time. Failing that, with ``opening_side_px``, the columns
    where the wall is read up to a door's height far less often than beside them are an
    opening (:func:`_seen_through`): the wall's foot may lie past the range while its upper
    part is read. Where the model gives the wall no chance at all (past the range), columns
    whose floor ends in a doorway-wide gap between two of the wall's segments
    (``opening_flanked_m``) are an opening when what shows above the floor's end there differs
    in colour from the wall's foot beside them (:func:`_unlike_wall`). The last run over the
    next room's floor goes on over long gaps between long stretches (``opening_max_gap_px``,
    ``opening_stretch_px``: boards of another shade).
    ``depth_m``: (H, W) the depth image, m (0: no reading).
    ``last_blocked``: (W,) each column's row above that run, -1 where none.
    Returns ``columns, stop_rows, length`` with them, and the openings: (H, W) float32, each
    opening column's unread pixels from the floor's end up to the wall's readings over it (the
    lintel: ``end_rows`` read rows) hold the depth where the floor ends, less ``opening_rel``
    of it (0 elsewhere), or None.
    """
    h, w = depth_m.shape
    read = depth_m > 0
    observed = [wall for wall in walls.observed if not wall.far and wall.segments_m]
    floor_end = last_blocked + 1  # the topmost row of each column's floor run
    if not observed:
        return columns, stop_rows, length, None
    candidates = np.flatnonzero((top > 0) & (last_blocked >= config.opening_band_px))
    read_chance, wall_of = _wall_at_floor_end(candidates, floor_end[candidates], read, intrinsics, frame, observed,
                                              config, range_m, cos_grazing, config.opening_beyond_rel)
    if config.opening_at_reading:
        # The next room's floor read just past the threshold can take this floor's colour model
        # too, and the run of floor-like pixels go on over it: where that run's end is on no wall,
        # the floor's topmost reading may be.
        missed = np.setdiff1d(np.flatnonzero(top >= config.opening_band_px), candidates[read_chance > 0])
        chance_at, wall_at = _wall_at_floor_end(missed, top[missed], read, intrinsics, frame, observed, config,
                                                range_m, cos_grazing, config.opening_reading_rel)
        at = chance_at > 0
        floor_end = floor_end.copy()
        floor_end[missed[at]] = top[missed[at]]
        keep = ~np.isin(candidates, missed[at])
        order = np.argsort(np.concatenate([candidates[keep], missed[at]]), kind="stable")
        candidates = np.concatenate([candidates[keep], missed[at]])[order]
        read_chance = np.concatenate([read_chance[keep], chance_at[at]])[order]
        wall_of = np.concatenate([wall_of[keep], wall_at[at]])[order]
    through = read_chance > 0
    candidates, read_chance, wall_of = candidates[through], read_chance[through], wall_of[through]
    if len(candidates) < config.min_columns:
        return columns, stop_rows, length, None
    other = read & ~floor
    breaks = np.flatnonzero(np.diff(candidates) > config.opening_gap_px) + 1
    openings = np.zeros((h, w), np.float32)
    new_columns, new_stops = [], []
    for piece, chance, piece_walls in zip(np.split(candidates, breaks), np.split(read_chance, breaks),
                                          np.split(wall_of, breaks)):
        if len(piece) < config.min_columns:
            continue  # too narrow
        band_rows = floor_end[piece][None, :] - 1 - np.arange(config.opening_band_px)[:, None]
        # Too far for its missing readings to say much, or read about as often as the wall would be.
        if (chance.mean() < config.opening_read_chance
                or read[band_rows, piece[None, :]].mean() > config.opening_read_share * chance.mean()):
            if config.opening_side_px <= 0:
                continue
            wall = observed[int(np.bincount(piece_walls).argmax())]
            if np.mean(chance == FLANKED_CHANCE) >= 0.5:
                if not _unlike_wall(piece, floor_end, rgb, config):
                    continue
            else:
                piece = _seen_through(piece, floor_end, depth_m, wall, intrinsics, frame, config)
            if not len(piece):
                continue
            band_rows = floor_end[piece][None, :] - 1 - np.arange(config.opening_band_px)[:, None]
        cols, stops = _next_floor_run(piece, floor_end, band_rows, read, on_floor, index, other, config)
        new_columns.append(cols)
        new_stops.append(stops)
        ends_depth = _floor_depth(_rays_m(piece, floor_end[piece] + 0.5, intrinsics, frame), frame)
        for column, end_depth in zip(piece, ends_depth):  # up from the floor's end to the lintel (or the top)
            above = read[:floor_end[column], column].astype(np.int32)
            solid = np.flatnonzero(np.convolve(above, np.ones(config.end_rows, np.int32), "valid") == config.end_rows)
            openings[solid[-1] + config.end_rows if len(solid) else 0:floor_end[column], column] = (
                end_depth * (1.0 - config.opening_rel))
    if not new_columns:
        return columns, stop_rows, length, None
    openings[read] = 0.0
    if not openings.any():
        openings = None
    columns, stop_rows, length = _replace_runs(columns, stop_rows, length, np.concatenate(new_columns),
                                               np.concatenate(new_stops), top)
    return columns, stop_rows, length, openings


def _replace_runs(columns: np.ndarray, stop_rows: np.ndarray, length: np.ndarray, replaced: np.ndarray,
                  replaced_stops: np.ndarray, top: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The runs ``columns, stop_rows, length`` with those of the columns ``replaced`` (any of them
    or not) replaced by runs up from ``top`` to ``replaced_stops``, sorted by column."""
    keep = ~np.isin(columns, replaced)
    all_columns = np.concatenate([columns[keep], replaced])
    order = np.argsort(all_columns, kind="stable")
    all_stops = np.concatenate([stop_rows[keep], replaced_stops])[order]
    all_lengths = np.concatenate([length[keep], top[replaced] - replaced_stops - 1])[order]
    return all_columns[order], all_stops, all_lengths


def _next_floor_run(piece: np.ndarray, floor_end: np.ndarray, band_rows: np.ndarray, read: np.ndarray,
                    on_floor: np.ndarray, index: np.ndarray, other: np.ndarray, config: FarFloorConfig
                    ) -> tuple[np.ndarray, np.ndarray]:
    """The run over the next room's floor up from ``floor_end`` (W,) in the columns ``piece``: a
    colour model from the unread pixels ``band_rows`` (rows, len(piece)) against ``other``,
    rebuilt ``opening_grow`` times from the run it gave (the floor's shading changes along it).
    Only the last run goes on over long gaps (``opening_max_gap_px``, ``opening_stretch_px``):
    a model grown from a run over a wrong one would take the wall too. Returns the columns
    whose run ends on a wall and their stop rows (:func:`_run_ends`)."""
    h, w = read.shape
    band = np.zeros((h, w), bool)
    band[band_rows, np.broadcast_to(piece, band_rows.shape)] = True
    band &= ~read
    c0, c1 = max(piece[0] - config.window_px, 0), min(piece[-1] + config.window_px + 1, w)
    r1 = int(floor_end[piece].max())
    piece_top = np.full(w, -1)
    piece_top[piece] = floor_end[piece]
    long_gaps = (config.opening_max_gap_px, config.opening_stretch_px)
    cols = stops = np.zeros(0, np.int64)
    for grown in range(1 + config.opening_grow):
        ratio = likeness_table(index, band, other, config.bins)
        looks = np.zeros((h, w), bool)
        looks[:r1, c0:c1] = (cv2.blur(ratio[index[:r1, c0:c1]], (config.window_px, config.window_px))
                             > config.likeness)
        cols, stops, _, _ = _run_ends(on_floor | (~read & looks), read, piece_top, config, True,
                                      long_gaps if grown == config.opening_grow else (0, 0))
        band = np.zeros((h, w), bool)
        for column, stop in zip(cols, stops):
            band[stop + 1:floor_end[column], column] = True
        band &= ~read
        if not band.any():
            break
    return cols, stops


def _wall_at_floor_end(columns: np.ndarray, ends: np.ndarray, read: np.ndarray, intrinsics: CameraIntrinsics,
                       frame: ManhattanFrame, observed: list[Wall], config: FarFloorConfig,
                       range_m: tuple[float, float, float], cos_grazing: float, beyond_rel: float
                       ) -> tuple[np.ndarray, np.ndarray]:
    """For image columns whose floor ends at rows ``ends`` (its topmost row): the chance the sensor
    reads the observed wall whose plane the floor ends on there, and that wall's index in
    ``observed`` (see :func:`_through_openings`). A column whose ``opening_band_px`` rows above
    the end are read more than ``end_floor_share`` of the time, or whose floor ends on no wall
    (within ``opening_rel`` before its plane, ``beyond_rel`` of its distance past it, and
    ``opening_margin_m`` of its extent), has chance 0 and wall -1."""
    read_chance = np.zeros(len(columns))
    wall_of = np.full(len(columns), -1)
    if not len(columns):
        return read_chance, wall_of
    # The band above the floor's end must be unread (the wall is not there).
    band_rows = ends[None, :] - 1 - np.arange(config.opening_band_px)[:, None]
    open_band = (~read[band_rows, columns[None, :]]).mean(axis=0) >= 1.0 - config.end_floor_share
    # Where the floor ends (x, y on it; NaN where the ray does not point down) ...
    end_rays_m = _rays_m(columns, ends + 0.5, intrinsics, frame)
    end_t = _floor_depth(end_rays_m, frame)
    points_m = end_rays_m[:, :2] * np.where(np.isfinite(end_t), end_t, np.nan)[:, None]
    # ... and the chance the sensor reads the wall there (its depth against the dropout ramp).
    rays_m = _rays_m(columns, ends - 0.5, intrinsics, frame)
    for j, wall in enumerate(observed):
        a, p = wall.axis, wall.position_m
        with np.errstate(invalid="ignore", divide="ignore"):
            beyond = points_m[:, a] * np.sign(p) / abs(p) - 1.0
            reached = (beyond >= -config.opening_rel) & (beyond <= beyond_rel)
            along = points_m[:, 1 - a] * p / points_m[:, a]  # where the ray crosses the wall
            depth = p / rays_m[:, a]
        lo = min(s for s, _ in wall.segments_m) - config.opening_margin_m
        hi = max(e for _, e in wall.segments_m) + config.opening_margin_m
        chance = np.clip((range_m[2] - depth) / max(range_m[2] - range_m[1], 1e-6), 0.0, 1.0)
        if config.opening_flanked_m[1] > 0:
            # Past the range, but read either side of a doorway-wide gap: a chance, if a small one.
            chance[(chance <= 0) & _in_flanked_gap(along, wall.segments_m, config.opening_flanked_m)] = FLANKED_CHANCE
        chance[depth < range_m[0]] = 0.0  # nearer than the sensor reads
        chance[np.abs(rays_m[:, a]) < cos_grazing * np.linalg.norm(rays_m, axis=1)] = 0.0  # met too obliquely
        crossed = open_band & reached & (along >= lo) & (along <= hi) & (chance > read_chance)
        read_chance[crossed], wall_of[crossed] = chance[crossed], j
    return read_chance, wall_of


def _in_flanked_gap(along: np.ndarray, segments_m: tuple[tuple[float, float], ...],
                    width_m: tuple[float, float]) -> np.ndarray:
    """Whether each position ``along`` a wall lies in a gap between two of its ``segments_m``
    (sorted, disjoint) that is ``width_m`` = (least, most) wide, m: a doorway read either side."""
    inside = np.zeros(len(along), bool)
    ends = sorted(segments_m)
    for (_, gap_start), (gap_end, _) in zip(ends[:-1], ends[1:]):
        if width_m[0] <= gap_end - gap_start <= width_m[1]:
            inside |= (along >= gap_start) & (along <= gap_end)
    return inside


def _unlike_wall(piece: np.ndarray, floor_end: np.ndarray, rgb: np.ndarray, config: FarFloorConfig) -> bool:
    """Whether what shows right above the floor's end in the columns ``piece`` (its
    ``opening_band_px`` rows) differs in colour from what shows above it in the
    ``opening_side_px`` columns either side (the wall's foot beside a doorway): mean CIELAB more
    than ``opening_flanked_colour`` apart, on each side that has ``min_columns`` such columns.
    Through a doorway it is the next room's floor; under a window whose sill the sensor does
    not reach, the wall itself. (The wall's read pixels will not do: shading darkens its foot.)"""
    h, w = rgb.shape[:2]

    def band_lab(cols: np.ndarray) -> np.ndarray:
        cols = cols[floor_end[cols] >= config.opening_band_px]
        if len(cols) < config.min_columns:
            return np.full(3, np.nan)
        rows = floor_end[cols][None, :] - 1 - np.arange(config.opening_band_px)[:, None]
        pixels = rgb[rows.ravel(), np.broadcast_to(cols, rows.shape).ravel()]
        return cv2.cvtColor(np.ascontiguousarray(pixels[:, None]), cv2.COLOR_RGB2LAB)[:, 0].astype(np.float64).mean(0)

    inside = band_lab(piece)
    sides = [band_lab(np.arange(max(piece[0] - config.opening_side_px, 0), piece[0])),
             band_lab(np.arange(piece[-1] + 1, min(piece[-1] + 1 + config.opening_side_px, w)))]
    apart = [np.linalg.norm(inside - side) for side in sides if np.all(np.isfinite(side))]
    return bool(apart) and np.all(np.isfinite(inside)) and min(apart) > config.opening_flanked_colour


def _seen_through(piece: np.ndarray, floor_end: np.ndarray, depth_m: np.ndarray, wall: Wall,
                  intrinsics: CameraIntrinsics, frame: ManhattanFrame, config: FarFloorConfig) -> np.ndarray:
    """The columns of ``piece`` where ``wall`` is read far less often than beside them: a doorway
    whose foot the sensor does not read (the wall's foot past the range, its upper part within).

    Over the rows from each column's floor end up to ``opening_side_height_m`` above the floor
    (at the wall's distance), the share of pixels read on the wall's plane (within
    ``opening_rel`` of its distance; readings in front of it, furniture, do not count) in the
    ``opening_side_px`` columns either side of the piece is how often the sensor reads the wall
    there; it must be at least ``opening_side_share``, and a column of the piece read on the
    plane less than ``opening_read_share`` as often as that looks through the wall. Returns
    those columns, or none when fewer than ``min_columns``."""
    h, w = depth_m.shape
    a, p = wall.axis, wall.position_m
    edge = _rays_m(np.array([piece[0], piece[-1]], np.float64), floor_end[[piece[0], piece[-1]]] - 0.5,
                   intrinsics, frame)
    with np.errstate(divide="ignore", invalid="ignore"):
        z = p / edge[:, a]
    if not np.all(np.isfinite(z) & (z > 0)):
        return piece[:0]
    rows_up = int(config.opening_side_height_m * intrinsics.fy / z.max())

    def shares(cols: np.ndarray, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rows = ends[None, :] - 1 - np.arange(rows_up)[:, None]  # (rows_up, n)
        inside = rows >= 0
        rows = np.maximum(rows, 0)
        c = np.broadcast_to(cols, rows.shape)
        depth = depth_m[rows, c]
        at = (_rays_m(c.ravel().astype(np.float64), rows.ravel() + 0.5, intrinsics, frame)[:, a]
              * depth.ravel()).reshape(rows.shape) * np.sign(p)
        on = inside & (depth > 0) & (np.abs(at - abs(p)) <= config.opening_rel * abs(p))
        counted = inside & ((depth <= 0) | (at > abs(p) * (1.0 - config.opening_rel)))
        return on.sum(axis=0), counted.sum(axis=0)

    left = np.arange(max(piece[0] - config.opening_side_px, 0), piece[0])
    right = np.arange(piece[-1] + 1, min(piece[-1] + 1 + config.opening_side_px, w))
    on_l, n_l = shares(left, np.full(len(left), floor_end[piece[0]]))
    on_r, n_r = shares(right, np.full(len(right), floor_end[piece[-1]]))
    counted = n_l.sum() + n_r.sum()
    if counted < config.min_columns or (on_l.sum() + on_r.sum()) < config.opening_side_share * counted:
        return piece[:0]
    side = (on_l.sum() + on_r.sum()) / counted
    on, n = shares(piece, floor_end[piece])
    through = piece[(n > 0) & (on <= config.opening_read_share * side * n)]
    return through if len(through) >= config.min_columns else piece[:0]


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
        along = np.sort(points_m[inliers, 1 - axis])
        gap = config.max_gap_rel * np.hypot(position, along[:-1])  # of each point's distance
        breaks = np.flatnonzero(np.diff(along) > gap)
        pieces = np.split(along, breaks + 1)
        segments = tuple((float(p[0]), float(p[-1])) for p in pieces if len(p) >= config.min_columns // 2)
        if not segments:
            continue
        assigned[inliers] = len(observed)
        out.append((axis, position, segments))
        observed.append(Wall(-1, axis, position, segments, True, (), (0.0, 0.0), 0))
    return out, assigned
