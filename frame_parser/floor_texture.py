"""The floor's texture: where a floor-coloured stretch without depth lacks it, a wall stands (ours; for :mod:`far_floor`).

The far floor (:mod:`frame_parser.far_floor`) follows each image column up from
its topmost floor reading over pixels without depth that look like the floor in
colour. A pale wall beyond the sensor's range over pale tiles looks like the
floor too, and the run went on up the wall's face to a window's sill, a
picture or the ceiling: its boundary point lay far behind the wall, or nowhere
(a ray over the horizon).

A tiled or boarded floor, though, is textured: up any column its grout lines
or boards' ends cross every few tens of centimetres of floor, and a wall's
painted face shows no such edgels. So where the floor's readings are textured,
a stretch of unread, floor-coloured pixels up a column between two Canny
edgels that spans several of the floor's edge spacings -- where those spacings
are resolved, several rows each -- and would stand a metre tall as a face at
its lower end is a *bare* stretch: the face of a wall, standing on the edgel
under it (its foot, or the last grout line before it when the foot's low
contrast gave no edgel). Each column's stop is raised to the highest of its
neighbours' when it lies below it (the foot is a line), and a stretch of such
columns is kept only where most of them stand on a horizontal edgel (a foot or
a grout line; not a sliver between two converging lines of a floor seen along
its boards). The run then stops at the foot, and the far wall stands there.
"""

from __future__ import annotations

import cv2
import numba
import numpy as np

from frame_parser.config import FarFloorConfig

MERGE_PX = 2  # edgels this close up a column are one line
MIN_GAPS = 20  # fewest gaps between edgels for a spacing
MIN_COLUMNS = 40  # fewest textured columns for a spacing
FLOOR_ROWS = 10  # a column with this many floor readings counts towards the textured share
STOP_ROWS = 12  # rows marked not-floor at a stop (more than the run's gap closing)
NEAR_FOOT_PX = 2  # a stop within this of its neighbours' highest is on the foot
FOOT_STEP_PX = 3  # neighbouring stops this close are on one line
EDGEL_BELOW_PX = 3  # the stretch's edgel is looked for this many rows under it


@numba.njit(cache=True, nogil=True)
def _edge_gaps(edges, floor, floor_depth_m):  # pragma: no cover - compiled
    """Gaps (floor depth, m) between successive edgels among each column's floor readings, and
    the number of columns with two edgels or more."""
    h, w = edges.shape
    out = np.empty(h * w, np.float64)
    n = 0
    textured = 0
    for c in range(w):
        last = -1
        lines = 0
        for r in range(h - 1, -1, -1):
            if not floor[r, c] or not edges[r, c]:
                continue
            if last >= 0 and last - r > MERGE_PX:
                out[n] = floor_depth_m[r, c] - floor_depth_m[last, c]
                n += 1
            if last < 0 or last - r > MERGE_PX:
                lines += 1
            last = r
        if lines >= 2:
            textured += 1
    return out[:n], textured


@numba.njit(cache=True, nogil=True)
def _bare_stretches(edges, read, top, floor_depth_m, free, spacing_m, lines, min_rows, fy, height_m,
                    free_share):  # pragma: no cover - compiled
    """(H, W) bool: the bare stretches above each column's topmost floor reading ``top``."""
    h, w = edges.shape
    bare = np.zeros((h, w), np.bool_)
    for c in range(w):
        t = top[c]
        if t <= 0:
            continue
        low = t  # the row under the current stretch: the floor's top reading, or an edgel
        r = t - 1
        while r >= -1:
            if r >= 0 and not read[r, c] and not edges[r, c] and np.isfinite(floor_depth_m[r, c]):
                r -= 1
                continue
            rows = low - r - 1  # the stretch: rows r + 1 .. low - 1
            z_low = floor_depth_m[low, c]
            if rows >= min_rows and np.isfinite(z_low) and low >= 1:
                step = floor_depth_m[low - 1, c] - z_low  # floor depth per row at its foot
                per_spacing = spacing_m / step if step > 1e-9 else 1e9
                n_free = 0
                for q in range(r + 1, low):
                    n_free += free[q, c]
                if (floor_depth_m[r + 1, c] - z_low > lines * spacing_m and per_spacing >= min_rows
                        and rows * z_low / fy >= height_m and n_free >= free_share * rows):
                    for q in range(r + 1, low):
                        bare[q, c] = True
            if r < 0 or read[r, c] or not np.isfinite(floor_depth_m[r, c]):
                break
            while r >= 0 and edges[r, c]:  # over the edgel's rows
                r -= 1
            low = r + 1
    return bare


@numba.njit(cache=True, nogil=True)
def _horizontal(gray, r, c):  # pragma: no cover - compiled
    """The edge at (r, c) runs more across than up the image: its 3x3 Sobel gradient is at least
    as large up the column as along the row (the border reflected, as cv2.Sobel's default)."""
    h, w = gray.shape
    r0, r1 = abs(r - 1), h - 1 - abs(h - 2 - r)
    c0, c1 = abs(c - 1), w - 1 - abs(w - 2 - c)
    gx = (gray[r0, c1] + 2.0 * gray[r, c1] + gray[r1, c1]) - (gray[r0, c0] + 2.0 * gray[r, c0] + gray[r1, c0])
    gy = (gray[r1, c0] + 2.0 * gray[r1, c] + gray[r1, c1]) - (gray[r0, c0] + 2.0 * gray[r0, c] + gray[r0, c1])
    return abs(gy) >= abs(gx)


@numba.njit(cache=True, nogil=True)
def _foot_stops(bare, edges, top, gray, window, flat_share):  # pragma: no cover - compiled
    """(W,) each column's stop row at a bare stretch's foot (-1 for none); see the module's text."""
    h, w = bare.shape
    cut = np.full(w, -1, np.int64)
    flat = np.zeros(w, np.bool_)
    for c in range(w):
        for r in range(min(top[c], h) - 1, -1, -1):
            if bare[r, c]:
                cut[c] = r  # the lowest bare row above the floor's top
                break
        if cut[c] < 0:
            continue
        for r in range(cut[c] + 1, min(cut[c] + 1 + EDGEL_BELOW_PX, h)):
            if edges[r, c]:
                flat[c] = _horizontal(gray, r, c)
                break
    stop = cut.copy()
    half = window // 2
    for c in range(w):
        if cut[c] < 0:
            continue
        highest = h
        count = 0
        for k in range(max(c - half, 0), min(c + half + 1, w)):
            if cut[k] >= 0:
                count += 1
                highest = min(highest, cut[k])
        if count >= 3 and cut[c] - highest > NEAR_FOOT_PX:
            stop[c] = highest
    out = np.full(w, -1, np.int64)
    start = -1
    for c in range(w + 1):
        joins = (c < w and stop[c] >= 0 and start >= 0 and c - 1 >= 0 and stop[c - 1] >= 0
                 and abs(stop[c] - stop[c - 1]) <= FOOT_STEP_PX)
        if joins:
            continue
        if start >= 0:  # close the stretch of columns start .. c - 1
            n_flat = 0
            for k in range(start, c):
                n_flat += flat[k]
            if n_flat >= flat_share * (c - start):
                for k in range(start, c):
                    out[k] = stop[k]
        start = c if c < w and stop[c] >= 0 else -1
    return out


def bare_faces(rgb: np.ndarray, edges: np.ndarray, read: np.ndarray, floor: np.ndarray, top: np.ndarray,
               floor_depth_m: np.ndarray, free: np.ndarray, fy: float, config: FarFloorConfig) -> np.ndarray | None:
    """(H, W) bool: rows a run of far floor may not cross -- the foot of a bare stretch (see the
    module's text) in each column that has one -- or None when the floor is not textured.

    Parameters
    ----------
    rgb : (H, W, 3) uint8
    edges : (H, W) bool
        Canny edgels (:func:`frame_parser.segmentation.segment`).
    read, floor : (H, W) bool
        Pixels with depth; the floor plane's.
    top : (W,) int
        Each column's topmost floor reading, -1 for none.
    floor_depth_m : (H, W) float
        The depth (camera z) at which each pixel's ray meets the floor, inf above the horizon, m.
    free : (H, W) bool
        Pixels a run goes on over (floor readings, unread floor-like pixels).
    fy : float
        Focal length in rows, px.
    """
    gaps, textured = _edge_gaps(edges, floor, floor_depth_m)
    floor_columns = int((floor.sum(axis=0) >= FLOOR_ROWS).sum())
    if textured < MIN_COLUMNS or len(gaps) < MIN_GAPS or textured < config.bare_textured_share * floor_columns:
        return None
    spacing_m = float(np.quantile(gaps, config.bare_spacing_quantile))
    top = np.asarray(top, np.int64)
    bare = _bare_stretches(edges, read, top, floor_depth_m, free, spacing_m, config.bare_lines, config.bare_rows,
                           float(fy), config.bare_height_m, config.bare_free_share)
    if not bare.any():
        return None
    gray = cv2.GaussianBlur(cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY), (5, 5), 0).astype(np.float32)
    stops = _foot_stops(bare, edges, top, gray, config.bare_window_px, config.bare_flat_share)
    columns = np.flatnonzero(stops >= 0)
    if not len(columns):
        return None
    rows = stops[columns][None, :] - np.arange(STOP_ROWS)[:, None]
    keep = rows >= 0
    out = np.zeros_like(bare)
    out[rows[keep], np.broadcast_to(columns, rows.shape)[keep]] = True
    return out
