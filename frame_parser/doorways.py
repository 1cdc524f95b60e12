"""The floor through a doorway: the next room's floor, in its own colour (ours; for :mod:`far_floor`).

Where the floor ends on an observed wall's plane and the wall is not read above that end where
the sensor would read it -- or it is read either side of a doorway-wide gap -- the wall has a
doorway there, and the floor's run goes on over the next room's floor, whatever its colour, to
the next room's wall (:func:`through_openings`).
"""

from __future__ import annotations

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
