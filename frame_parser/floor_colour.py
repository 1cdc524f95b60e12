"""The floor's colour and runs of floor-like pixels up image columns (ours; for :mod:`far_floor`).

What the far floor and the floor through doorways (:mod:`frame_parser.doorways`) share: a
colour-histogram likeness to a floor, each column's run of floor-like pixels up from its
floor readings and where it ends, and the rays that take an image point to the floor.
"""

from __future__ import annotations

import cv2
import numpy as np

from frame_parser.config import FarFloorConfig
from frame_parser.frame import CameraIntrinsics
from frame_parser.manhattan import ManhattanFrame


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


def likeness_table(index: np.ndarray, floor: np.ndarray, other: np.ndarray | None, bins: tuple[int, int, int],
                   other_counts: np.ndarray | None = None) -> np.ndarray:
    """(bins product,) float32: :func:`floor_likeness`'s ratio per colour bin, before smoothing.
    ``other_counts``: the histogram of ``other``'s bins, when already counted (``other`` unused)."""
    size = bins[0] * bins[1] * bins[2]
    h_floor = np.bincount(index[floor], minlength=size).astype(np.float64)
    if other_counts is None:
        other_counts = np.bincount(index[other], minlength=size)
    h_other = other_counts.astype(np.float64)
    h_floor /= max(h_floor.sum(), 1.0)
    h_other /= max(h_other.sum(), 1.0)
    return (h_floor / (h_floor + h_other + 1.0 / size)).astype(np.float32)


def looks_like_near(index: np.ndarray, model: np.ndarray, other: np.ndarray | None, columns: np.ndarray,
                    below_row: int, config: FarFloorConfig, other_counts: np.ndarray | None = None) -> np.ndarray:
    """(H, W) bool: the pixels above ``below_row`` within ``window_px`` of the sorted ``columns``
    whose colour, smoothed over ``window_px``, looks like the pixels ``model`` against ``other``
    (:func:`likeness_table` over ``config.likeness``; ``other_counts`` as there); False elsewhere."""
    h, w = index.shape
    ratio = likeness_table(index, model, other, config.bins, other_counts)
    c0, c1 = max(columns[0] - config.window_px, 0), min(columns[-1] + config.window_px + 1, w)
    looks = np.zeros((h, w), bool)
    looks[:below_row, c0:c1] = (cv2.blur(ratio[index[:below_row, c0:c1]], (config.window_px, config.window_px))
                                > config.likeness)
    return looks


def run_ends(free: np.ndarray, read: np.ndarray, top: np.ndarray, config: FarFloorConfig,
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
        bridged = cv2.morphologyEx(stretches, cv2.MORPH_CLOSE, np.ones((long_gaps[0] + 1, 1), np.uint8))
        free = bridged.astype(bool) | free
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


def pixel_rays_m(columns: np.ndarray, rows: np.ndarray, intrinsics: CameraIntrinsics, frame: ManhattanFrame
            ) -> np.ndarray:
    """(N, 3) the rays through image points (column, row: fractional rows allowed), Manhattan
    frame, scaled to unit depth (camera z)."""
    x_n = (columns - intrinsics.cx) / intrinsics.fx
    y_n = (rows - intrinsics.cy) / intrinsics.fy
    return np.stack([x_n, y_n, np.ones_like(x_n)], axis=1) @ frame.camera_from_manhattan


def depth_to_floor(rays_m: np.ndarray, frame: ManhattanFrame) -> np.ndarray:
    """(N,) the depth (camera z) at which rays of unit depth (:func:`pixel_rays_m`) meet the floor, m
    (inf where a ray does not point down)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(rays_m[:, 2] < -1e-6, frame.camera_height_m / -rays_m[:, 2], np.inf)


def replace_runs(columns: np.ndarray, stop_rows: np.ndarray, length: np.ndarray, replaced: np.ndarray,
                  replaced_stops: np.ndarray, top: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The runs ``columns, stop_rows, length`` with those of the columns ``replaced`` (any of them
    or not) replaced by runs up from ``top`` to ``replaced_stops``, sorted by column."""
    keep = ~np.isin(columns, replaced)
    all_columns = np.concatenate([columns[keep], replaced])
    order = np.argsort(all_columns, kind="stable")
    all_stops = np.concatenate([stop_rows[keep], replaced_stops])[order]
    all_lengths = np.concatenate([length[keep], top[replaced] - replaced_stops - 1])[order]
    return all_columns[order], all_stops, all_lengths
