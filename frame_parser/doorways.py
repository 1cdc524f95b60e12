"""The floor through a doorway: the next room's floor, in its own colour (ours; for :mod:`far_floor`).

Where the floor ends on an observed wall's plane and the wall is not read above that end where
the sensor would read it -- or it is read either side of a doorway-wide gap -- the wall has a
doorway there, and the floor's run goes on over the next room's floor, whatever its colour, to
the next room's wall (:func:`through_openings`). A wall beyond the range has no readings to
miss: there the colour over the floor's end, unlike the wall's beside it, tells its doorway
(:func:`through_far_openings`).
"""

from __future__ import annotations

from collections.abc import Callable

import cv2
import numpy as np

from frame_parser.config import FarFloorConfig
from frame_parser.floor_colour import depth_to_floor, looks_like_near, pixel_rays_m, replace_runs, run_ends
from frame_parser.frame import CameraIntrinsics
from frame_parser.manhattan import ManhattanFrame
from frame_parser.walls import Wall, WallSet


FLANKED_CHANCE = 1e-3
"""The read chance given a wall past the range where it is read either side of a doorway-wide
gap (``opening_flanked_m``): above 0, so the columns are tried, and below any
``opening_read_chance``, so they must pass :func:`_seen_through`'s test against the sides."""


def through_openings(columns: np.ndarray, stop_rows: np.ndarray, length: np.ndarray, last_blocked: np.ndarray,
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
        ends_depth = depth_to_floor(pixel_rays_m(piece, floor_end[piece] + 0.5, intrinsics, frame), frame)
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
    columns, stop_rows, length = replace_runs(columns, stop_rows, length, np.concatenate(new_columns),
                                               np.concatenate(new_stops), top)
    return columns, stop_rows, length, openings


def _next_floor_run(piece: np.ndarray, floor_end: np.ndarray, band_rows: np.ndarray, read: np.ndarray,
                    on_floor: np.ndarray, index: np.ndarray, other: np.ndarray, config: FarFloorConfig
                    ) -> tuple[np.ndarray, np.ndarray]:
    """The run over the next room's floor up from ``floor_end`` (W,) in the columns ``piece``: a
    colour model from the unread pixels ``band_rows`` (rows, len(piece)) against ``other``,
    rebuilt ``opening_grow`` times from the run it gave (the floor's shading changes along it).
    Only the last run goes on over long gaps (``opening_max_gap_px``, ``opening_stretch_px``):
    a model grown from a run over a wrong one would take the wall too. Returns the columns
    whose run ends on a wall and their stop rows (:func:`run_ends`)."""
    h, w = read.shape
    band = np.zeros((h, w), bool)
    band[band_rows, np.broadcast_to(piece, band_rows.shape)] = True
    band &= ~read
    r1 = int(floor_end[piece].max())
    piece_top = np.full(w, -1)
    piece_top[piece] = floor_end[piece]
    long_gaps = (config.opening_max_gap_px, config.opening_stretch_px)
    cols = stops = np.zeros(0, np.int64)
    for grown in range(1 + config.opening_grow):
        looks = looks_like_near(index, band, other, piece, r1, config)
        cols, stops, _, _ = run_ends(on_floor | (~read & looks), read, piece_top, config, True,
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
    ``observed`` (see :func:`through_openings`). A column whose ``opening_band_px`` rows above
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
    end_rays_m = pixel_rays_m(columns, ends + 0.5, intrinsics, frame)
    end_t = depth_to_floor(end_rays_m, frame)
    points_m = end_rays_m[:, :2] * np.where(np.isfinite(end_t), end_t, np.nan)[:, None]
    # ... and the chance the sensor reads the wall there (its depth against the dropout ramp).
    rays_m = pixel_rays_m(columns, ends - 0.5, intrinsics, frame)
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
    w = rgb.shape[1]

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
    return bool(apart) and bool(np.all(np.isfinite(inside))) and min(apart) > config.opening_flanked_colour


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
    edge = pixel_rays_m(np.array([piece[0], piece[-1]], np.float64), floor_end[[piece[0], piece[-1]]] - 0.5,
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
        at = (pixel_rays_m(c.ravel().astype(np.float64), rows.ravel() + 0.5, intrinsics, frame)[:, a]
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


def through_far_openings(columns: np.ndarray, stop_rows: np.ndarray, depth_m: np.ndarray, point_wall: np.ndarray,
                         wall_lines: dict[int, tuple[int, float]], read: np.ndarray, on_floor: np.ndarray,
                         index: np.ndarray, other: np.ndarray, lab: np.ndarray, rays_z: np.ndarray,
                         intrinsics: CameraIntrinsics, frame: ManhattanFrame, config: FarFloorConfig
                         ) -> tuple[np.ndarray, np.ndarray, list[tuple[int, float, np.ndarray, np.ndarray]]]:
    """A doorway in a wall beyond the range: the floor's run goes on through it (ours).

    Beyond the range no reading tells a doorway in a far wall from the wall: the floor's run
    stops at the threshold wherever the next room's floor differs in colour from this one, and
    the wall stands across the doorway. The colour over the floor's end tells them apart: the
    wall's paint beside the doorway, the next room's floor (or its wall's foot) in it.

    Each wall's boundary points beyond the range (``columns, stop_rows``, their depths
    ``depth_m`` (N,; camera z, m) and walls ``point_wall`` (N,); ``wall_lines``: wall index ->
    (axis, position, m)) are cut along the image into pieces of one colour at
    ``far_opening_band_m`` above the floor on the wall (mean CIELAB ``lab`` (H, W, 3), each
    column's the median over five; ``rays_z`` (H, W): each pixel's ray's height per unit depth,
    Manhattan frame). A piece is tried as a doorway (:func:`_is_doorway`); then the run goes on
    up from its band over pixels like the band (against ``other`` and the band beside it), and
    where it stops on the floor ``far_opening_depth_m`` behind the wall, in ``min_columns`` or
    more columns, those runs replace the piece's (:func:`frame_parser.floor_colour.run_ends`;
    ``read``, ``on_floor``, ``index`` as there). Where it does not -- the next room's floor
    like its wall, the run climbing both -- a doorway with a lintel takes the next room's wall
    where the mean colour splits along a line parallel to the wall (``far_opening_foot``:
    :func:`_wall_foot`).

    Returns the columns replaced, their new stop rows, and per doorway with a lintel found
    (:func:`_lintel_height`) its wall's axis and position, its columns and the lintel's rows.
    """
    h, w = read.shape
    out_columns, out_stops, lintels = [], [], []
    other_counts = None
    for wall, (axis, position) in wall_lines.items():
        at = np.flatnonzero(point_wall == wall)
        at = at[np.argsort(columns[at], kind="stable")]
        if len(at) < config.min_columns:
            continue
        rows, inside = _band_pixels(columns[at], stop_rows[at], depth_m[at], config.far_opening_band_m, rays_z,
                                    intrinsics, frame)
        raw = _band_colour(columns[at], rows, inside, lab)
        seen = np.isfinite(raw[:, 0])
        if seen.sum() < config.min_columns:
            continue
        at, raw, rows, inside = at[seen], raw[seen], rows[:, seen], inside[:, seen]
        cols, stops, depth = columns[at], stop_rows[at], depth_m[at]

        def high(indices: np.ndarray) -> np.ndarray:  # the high band's colour, only where asked for
            return _band_colour(cols[indices], *_band_pixels(cols[indices], stops[indices], depth[indices],
                                                             config.far_opening_high_m, rays_z, intrinsics, frame), lab)

        colour = np.median(np.lib.stride_tricks.sliding_window_view(np.pad(raw, ((2, 2), (0, 0)), mode="edge"), 5,
                                                                    axis=0), axis=2)
        pieces = _colour_pieces(cols, colour, config)
        for k, piece in enumerate(pieces):
            flanks = [pieces[j] for j in (k - 1, k + 1) if 0 <= j < len(pieces)
                      and len(pieces[j]) >= config.min_columns // 2
                      and abs(int(cols[pieces[j][0 if j > k else -1]]) - int(cols[piece[-1 if j > k else 0]]))
                      <= config.opening_side_px]
            lintel_m = _is_doorway(piece, flanks, len(pieces) == 1, cols, stops, depth, axis, colour, high, lab,
                                   intrinsics, frame, config)
            if lintel_m is None:
                continue
            if flanks:  # out to the jambs, column by column (the median blurs them)
                piece = _grown(piece, cols, raw, colour[piece].mean(axis=0),
                               [colour[f].mean(axis=0) for f in flanks], config)
            piece_columns = cols[piece]
            model = _mask(piece_columns, rows[:, piece], inside[:, piece], (h, w)) & ~read
            beside = np.concatenate(flanks) if flanks else np.zeros(0, np.int64)
            if other_counts is None:  # counted once: the image's other pixels are many
                other_counts = np.bincount(index[other], minlength=int(np.prod(config.bins)))
            beside_band = _mask(cols[beside], rows[:, beside], inside[:, beside], (h, w)) & ~read & ~other
            not_floor_counts = other_counts + np.bincount(index[beside_band], minlength=len(other_counts))
            start = np.full(w, -1)
            start[piece_columns] = np.where(inside[:, piece], rows[:, piece], -1).max(axis=0) + 1
            looks = looks_like_near(index, model, None, piece_columns, int(start.max()), config, not_floor_counts)
            new_columns, new_stops, _, _ = run_ends(on_floor | (~read & looks), read, start, config, True)
            deeper = _deeper(new_columns, new_stops, axis, position, intrinsics, frame, config)
            if deeper.sum() < config.min_columns and config.far_opening_foot and np.isfinite(lintel_m):
                new_columns, new_stops = _wall_foot(piece_columns, start[piece_columns], axis, position, lab,
                                                    read, intrinsics, frame, config)
                deeper = _deeper(new_columns, new_stops, axis, position, intrinsics, frame, config)
            if deeper.sum() < config.min_columns:
                continue
            out_columns.append(new_columns[deeper])
            out_stops.append(new_stops[deeper])
            if np.isfinite(lintel_m):
                lintel_rows = _rows_at_height(piece_columns.astype(np.float64), depth[piece], np.array([lintel_m]),
                                              intrinsics, frame)[0]
                lintels.append((axis, position, piece_columns, np.rint(lintel_rows).astype(np.int64)))
    if not out_columns:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), lintels
    return np.concatenate(out_columns), np.concatenate(out_stops), lintels


def _deeper(columns: np.ndarray, stop_rows: np.ndarray, axis: int, position: float, intrinsics: CameraIntrinsics,
            frame: ManhattanFrame, config: FarFloorConfig) -> np.ndarray:
    """(N,) bool: the runs ``columns, stop_rows`` that end on the floor ``far_opening_depth_m``
    behind the wall on (``axis``, ``position``, m), nearer than ``max_depth_m``."""
    if not len(columns):
        return np.zeros(0, bool)
    rays_m = pixel_rays_m(columns, stop_rows + 0.5, intrinsics, frame)
    t = depth_to_floor(rays_m, frame)
    with np.errstate(invalid="ignore"):
        behind = np.where(np.isfinite(t), np.abs(rays_m[:, axis] * t) - abs(position), -np.inf)
    return ((behind >= config.far_opening_depth_m[0]) & (behind <= config.far_opening_depth_m[1])
            & (t < config.max_depth_m))


def _wall_foot(columns: np.ndarray, start_rows: np.ndarray, axis: int, position: float, lab: np.ndarray,
               read: np.ndarray, intrinsics: CameraIntrinsics, frame: ManhattanFrame, config: FarFloorConfig,
               step_m: float = 0.05, min_floor_rows: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """The next room's wall seen through a far doorway, where no run over its floor's colour
    ends on it: the line parallel to the doorway's wall (``axis``, ``position``, m),
    ``far_opening_depth_m`` behind it, that best splits the doorway's ``columns`` (N,) in colour
    ``lab`` (H, W, 3) -- the mean over the unread rows from ``start_rows`` (N,) up to the line
    (the next room's floor) against that over the line's ``far_opening_band_m[1]`` of wall --
    by more than ``far_opening_foot_colour`` (a floor and a wall of like colours, which one run
    over both does not tell apart, differ there on average). Searched in steps of ``step_m``;
    a column counts where both sides are shown, the floor ``min_floor_rows`` rows deep on
    average, and a best split at the search's near end is none (it may lie nearer). Returns
    the columns and their stop rows (the wall's lowest row), or none."""
    h = lab.shape[0]
    n = len(columns)
    rows = np.arange(h, dtype=np.float64)
    rays_m = pixel_rays_m(np.repeat(columns.astype(np.float64), h), np.tile(rows + 0.5, n), intrinsics, frame)
    t = depth_to_floor(rays_m, frame).reshape(n, h)
    with np.errstate(invalid="ignore"):
        behind = np.where(np.isfinite(t), np.abs(rays_m[:, axis].reshape(n, h) * t) - abs(position), np.inf)
    depths = np.arange(config.far_opening_depth_m[0], config.far_opening_depth_m[1] + 1e-9, step_m)
    foot = np.full((len(depths), n), -1)
    for k in range(n):
        above = np.arange(int(start_rows[k]) - 1, -1, -1)  # up from the run's start, to a reading
        stop = np.flatnonzero(~np.isfinite(behind[k, above]) | read[above, columns[k]])
        above = above[:stop[0]] if len(stop) else above
        if not len(above):
            continue
        at = np.searchsorted(np.maximum.accumulate(behind[k, above]), depths)  # first row up that far behind
        foot[at < len(above), k] = above[at[at < len(above)]]
    # The wall's band over each foot: up to far_opening_band_m[1] at the foot's depth.
    cumulative = np.concatenate([np.zeros((1, n, 3)), np.cumsum(lab[:, columns].astype(np.float64), axis=0)])
    best, best_step, best_shown = -1, config.far_opening_foot_colour, None
    for d in range(len(depths)):
        shown = foot[d] >= 0
        if shown.sum() < max(config.min_columns, n // 2):
            continue
        k = np.flatnonzero(shown)
        rows_k = foot[d, k]
        z = t[k, rows_k]
        top = np.rint(_rows_at_height(columns[k].astype(np.float64), z, np.array([config.far_opening_band_m[1]]),
                                      intrinsics, frame)[0]).astype(np.int64)
        top = np.clip(top, 0, rows_k)
        upto = np.clip(start_rows[k], rows_k + 1, h)
        over_n, below_n = (rows_k - top).sum(), (upto - rows_k - 1).sum()
        if over_n < config.min_columns or below_n < min_floor_rows * len(k):
            continue
        over = (cumulative[rows_k, k] - cumulative[top, k]).sum(axis=0) / over_n
        below = (cumulative[upto, k] - cumulative[rows_k + 1, k]).sum(axis=0) / below_n
        step = float(np.linalg.norm(over - below))
        if step > best_step:
            best, best_step, best_shown = d, step, k
    if best <= 0:  # none, or at the search's near end: the split may lie nearer (on the band)
        return columns[:0], columns[:0]
    return columns[best_shown], foot[best, best_shown].astype(np.int64)


def _is_doorway(piece: np.ndarray, flanks: list[np.ndarray], alone: bool, columns: np.ndarray,
                stop_rows: np.ndarray, depth_m: np.ndarray, axis: int, colour: np.ndarray,
                high: Callable[[np.ndarray], np.ndarray], lab: np.ndarray, intrinsics: CameraIntrinsics, frame: ManhattanFrame, config: FarFloorConfig
                ) -> float | None:
    """Whether the wall's ``piece`` (indices into its boundary points ``columns, stop_rows,
    depth_m``) looks like a doorway, given its neighbours ``flanks``, the low band's colours
    ``colour`` (N, 3; smoothed) and ``high``, which gives the high band's (n, 3) for indices.
    Returns None if not, else the lintel's height above the floor (m; NaN where none was found:
    :func:`_lintel_height`).

    It needs ``min_columns`` columns and a doorway's width along the wall
    (``far_opening_width_m``). With flanks, its low band must differ from each flank's by more
    than ``far_opening_colour``, and its high band too unless a lintel is found over it (a
    chair before the wall differs low, not high); under a lintel, with
    ``far_opening_lintel_either``, a flank its low band matches will do where its high band
    differs. A wall seen as this one piece only (``alone``;
    ``far_opening_alone``: in a nearer doorway) needs a lintel and its low band unlike its high one.
    """
    if len(piece) < config.min_columns:
        return None
    mean = colour[piece].mean(axis=0)
    low_apart = [bool(np.linalg.norm(mean - colour[f].mean(axis=0)) > config.far_opening_colour) for f in flanks]
    if flanks and not all(low_apart) and not config.far_opening_lintel_either:
        return None
    if not flanks and not (alone and config.far_opening_alone):
        return None
    ends = np.array([piece[0], piece[-1]])
    along = (pixel_rays_m(columns[ends].astype(np.float64), stop_rows[ends] + 0.5, intrinsics, frame)[:, 1 - axis]
             * depth_m[ends])
    if not config.far_opening_width_m[0] <= abs(along[1] - along[0]) <= config.far_opening_width_m[1]:
        return None
    lintel_m = _lintel_height(columns[piece], depth_m[piece], lab, intrinsics, frame, config)
    if flanks and not all(low_apart):
        # A pale floor through the doorway may be as pale as the wall beside it: under a lintel,
        # the next room's wall higher up unlike this one's will do there instead (ours).
        if not (np.isfinite(lintel_m) and all(low or _apart(high(piece), high(f), config.far_opening_colour)
                                              for f, low in zip(flanks, low_apart))):
            return None
        return lintel_m
    if not flanks:  # the next room's floor low and its wall higher up, under a lintel
        if not np.isfinite(lintel_m) or not _apart(colour[piece], high(piece), config.far_opening_colour):
            return None
    elif (not np.isfinite(lintel_m) and config.far_opening_high_m[1] > 0
          and not all(_apart(high(piece), high(f), config.far_opening_colour) for f in flanks)):
        return None  # the wall shows over it, and no lintel: a chair before the wall
    return lintel_m


def _rows_at_height(columns: np.ndarray, depth_m: np.ndarray, height_m: np.ndarray, intrinsics: CameraIntrinsics,
                    frame: ManhattanFrame) -> np.ndarray:
    """(K, N) the (fractional) image rows at ``height_m`` (K,) above the floor at ``depth_m``
    (N,; camera z) in ``columns`` (N,)."""
    r = frame.camera_from_manhattan
    x_n = (columns - intrinsics.cx) / intrinsics.fx
    z = (height_m[:, None] - frame.camera_height_m) / depth_m[None, :]  # ray height per unit depth
    return intrinsics.cy + intrinsics.fy * (z - x_n[None, :] * r[0, 2] - r[2, 2]) / r[1, 2]


def _lintel_height(columns: np.ndarray, depth_m: np.ndarray, lab: np.ndarray, intrinsics: CameraIntrinsics,
                   frame: ManhattanFrame, config: FarFloorConfig, step_m: float = 0.02, window: int = 3) -> float:
    """The height above the floor of a far doorway's lintel (its underside's edge), m: where
    within ``far_opening_lintel_m`` (at the threshold's depths ``depth_m``, camera z, in
    ``columns``) the colour ``lab`` (H, W, 3), averaged over the columns, changes most between
    the ``window`` steps of ``step_m`` below and above -- by more than ``far_opening_colour``
    (over the heights shown in every column); NaN where it changes less, where fewer than
    ``2 window + 1`` heights are shown, or with the search off."""
    if config.far_opening_lintel_m[1] <= 0:
        return float("nan")
    h = lab.shape[0]
    heights = np.arange(config.far_opening_lintel_m[0], config.far_opening_lintel_m[1] + 1e-9, step_m)
    rows = np.rint(_rows_at_height(columns.astype(np.float64), depth_m, heights, intrinsics, frame)).astype(np.int64)
    shown = ((rows >= 0) & (rows < h)).all(axis=1)
    if shown.sum() < 2 * window + 1:
        return float("nan")
    heights, rows = heights[shown], rows[shown]
    profile = lab[rows, columns[None, :]].mean(axis=1, dtype=np.float64)  # (K, 3)
    steps = [np.linalg.norm(profile[k:k + window].mean(axis=0) - profile[k - window:k].mean(axis=0))
             for k in range(window, len(profile) - window + 1)]
    k = int(np.argmax(steps))
    return float(heights[k + window]) if steps[k] > config.far_opening_colour else float("nan")


def _band_pixels(columns: np.ndarray, stop_rows: np.ndarray, depth_m: np.ndarray, heights_m: tuple[float, float],
                 rays_z: np.ndarray, intrinsics: CameraIntrinsics, frame: ManhattanFrame
                 ) -> tuple[np.ndarray, np.ndarray]:
    """The pixels above each of ``columns``' ``stop_rows`` at ``heights_m`` above the floor at
    ``depth_m`` (camera z, m; ``rays_z`` (H, W): each pixel's ray's height per unit depth,
    Manhattan frame): their rows (R, N), clipped to the image, and whether each is one (R, N)."""
    max_rows = int(np.ceil(heights_m[1] * intrinsics.fy / max(float(depth_m.min()), 0.5))) + 1
    rows = stop_rows[None, :] - np.arange(1, max_rows + 1)[:, None]
    height = frame.camera_height_m + rays_z[np.maximum(rows, 0), columns[None, :]] * depth_m[None, :]
    inside = (rows >= 0) & (height >= heights_m[0]) & (height <= heights_m[1])
    return np.maximum(rows, 0), inside


def _band_colour(columns: np.ndarray, rows: np.ndarray, inside: np.ndarray, lab: np.ndarray) -> np.ndarray:
    """(N, 3) each column's mean colour ``lab`` (H, W, 3) over its :func:`_band_pixels`; NaN
    where it has none."""
    which, column_of = np.nonzero(inside)
    pixels = lab[rows[which, column_of], columns[column_of]].astype(np.float64)
    n = len(columns)
    sums = np.stack([np.bincount(column_of, pixels[:, c], n) for c in range(3)], axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return sums / np.bincount(column_of, minlength=n)[:, None]


def _mask(columns: np.ndarray, rows: np.ndarray, inside: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """(H, W) bool: the :func:`_band_pixels` of ``columns``."""
    mask = np.zeros(shape, bool)
    mask[rows[inside], np.broadcast_to(columns, rows.shape)[inside]] = True
    return mask


def _apart(colour: np.ndarray, other: np.ndarray, distance: float) -> bool:
    """Whether the mean of the finite rows of ``colour`` (N, 3) lies more than ``distance`` from that
    of ``other`` (M, 3); False when either has none."""
    a, b = colour[np.isfinite(colour[:, 0])], other[np.isfinite(other[:, 0])]
    return bool(len(a) and len(b) and np.linalg.norm(a.mean(axis=0) - b.mean(axis=0)) > distance)


def _grown(piece: np.ndarray, columns: np.ndarray, colour: np.ndarray, mean: np.ndarray, flank_means: list,
           config: FarFloorConfig) -> np.ndarray:
    """``piece`` (indices into ``columns``) grown over its neighbours, one at a time each way, while
    a neighbour's own ``colour`` (N, 3; not smoothed: the doorway's jamb is sharp) is nearer the
    piece's ``mean`` than every flank's mean and lies within ``opening_gap_px`` columns."""
    lo, hi = int(piece[0]), int(piece[-1])

    def like(i: int) -> bool:
        d = np.linalg.norm(colour[i] - mean)
        return bool(all(d < np.linalg.norm(colour[i] - f) for f in flank_means))

    while lo > 0 and columns[lo] - columns[lo - 1] <= config.opening_gap_px and like(lo - 1):
        lo -= 1
    while hi < len(columns) - 1 and columns[hi + 1] - columns[hi] <= config.opening_gap_px and like(hi + 1):
        hi += 1
    return np.arange(lo, hi + 1)


def _colour_pieces(columns: np.ndarray, colour: np.ndarray, config: FarFloorConfig, window: int = 6
                   ) -> list[np.ndarray]:
    """The sorted ``columns`` cut into pieces (index arrays) where the next one lies more than
    ``opening_gap_px`` on, and where the mean ``colour`` (N, 3) of the ``window`` columns before
    and after a cut differs most, and by more than ``far_opening_colour``."""
    cuts = set((np.flatnonzero(np.diff(columns) > config.opening_gap_px) + 1).tolist())
    n = len(columns)
    if n > 2 * window:
        sums = np.concatenate([np.zeros((1, 3)), np.cumsum(colour, axis=0)])
        at = np.arange(window, n - window + 1)
        before = (sums[at] - sums[at - window]) / window
        after = (sums[at + window] - sums[at]) / window
        step = np.linalg.norm(after - before, axis=1)
        for k in np.flatnonzero(step > config.far_opening_colour):
            lo, hi = max(k - window, 0), min(k + window + 1, len(step))
            if step[k] == step[lo:hi].max():
                cuts.add(int(at[k]))
    bounds = [0] + sorted(cuts) + [n]
    return [np.arange(a, b) for a, b in zip(bounds[:-1], bounds[1:]) if b > a]
