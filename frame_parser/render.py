"""Pictures of a parse for people: the stages sheet (like the paper's Fig. 8) and colour maps.

Nothing here feeds back into the pipeline.
"""

from __future__ import annotations

import cv2
import numpy as np

from frame_parser.manhattan import AXIS_X, AXIS_Y, AXIS_Z

_FIXED_LABEL_COLOURS = {0: (0, 0, 0), 1: (60, 90, 200), 2: (200, 200, 200), 3: (150, 150, 60)}


def colourize_depth(depth_m: np.ndarray, max_m: float = 6.0) -> np.ndarray:
    """(H, W) metres -> (H, W, 3) uint8 RGB (turbo), black where depth is 0."""
    scaled = np.clip(depth_m / max_m * 255.0, 0, 255).astype(np.uint8)
    rgb = cv2.cvtColor(cv2.applyColorMap(scaled, cv2.COLORMAP_TURBO), cv2.COLOR_BGR2RGB)
    rgb[depth_m <= 0] = 0
    return rgb


def colourize_labels(labels: np.ndarray) -> np.ndarray:
    """(H, W) structural labels (0, 1 floor, 2 ceiling, 10 + k walls) -> (H, W, 3) uint8 RGB."""
    out = np.zeros((*labels.shape, 3), np.uint8)
    for value in np.unique(labels):
        if int(value) in _FIXED_LABEL_COLOURS:
            colour = _FIXED_LABEL_COLOURS[int(value)]
        else:
            hue = int((int(value) - 10) * 47 % 180)
            colour = cv2.cvtColor(np.uint8([[[hue, 200, 230]]]), cv2.COLOR_HSV2RGB)[0, 0]
        out[labels == value] = colour
    return out


def colourize_index(index: np.ndarray, seed: int = 1) -> np.ndarray:
    """(H, W) int ids (-1 = none, black) -> (H, W, 3) uint8 random colours."""
    top = int(index.max()) + 1 if index.size and index.max() >= 0 else 1
    palette = np.random.default_rng(seed).integers(50, 256, (top + 1, 3)).astype(np.uint8)
    palette[-1] = 0
    return palette[np.where(index >= 0, index, top)]


def caption(image: np.ndarray, text: str) -> np.ndarray:
    """A copy of ``image`` with ``text`` on a black band in its top-left corner."""
    out = np.ascontiguousarray(image.copy())
    cv2.rectangle(out, (0, 0), (9 * len(text) + 10, 22), (0, 0, 0), -1)
    cv2.putText(out, text, (5, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1, cv2.LINE_AA)
    return out


def grid(tiles: list[list[np.ndarray]], scale: float = 0.5) -> np.ndarray:
    """Rows of equally sized RGB tiles, resized by ``scale``, into one image."""
    rows = []
    for row in tiles:
        resized = [cv2.resize(t, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA) for t in row]
        rows.append(np.concatenate(resized, axis=1))
    width = max(r.shape[1] for r in rows)
    rows = [np.pad(r, ((0, 0), (0, width - r.shape[1]), (0, 0))) for r in rows]
    return np.concatenate(rows, axis=0)


def stages_sheet(parse, scale: float = 0.5) -> np.ndarray:
    """The contact sheet of one parse: what each stage saw, to see why a parse went wrong.

    Image, segmentation (region boundaries), planes, wall points (pixels of
    the accepted walls), rectilinear structure (floor and horizontal planes
    blue, planes along Manhattan x red, along y green; the floor seen in
    colour beyond the sensor's range pale blue, its far end white), final
    layout labels.
    """
    frame = parse.frame
    rgb = frame.rgb
    labels = parse.segmentation.labels
    boundary = np.zeros(labels.shape, bool)
    boundary[:, 1:] |= labels[:, 1:] != labels[:, :-1]
    boundary[1:] |= labels[1:] != labels[:-1]
    segmentation = rgb.copy()
    segmentation[boundary] = (255, 40, 40)
    planes = colourize_index(parse.planes.labels)
    wall_points = (rgb // 3).astype(np.uint8)
    rectilinear = (rgb // 4).astype(np.uint8)
    if parse.walls is not None:
        shown = colourize_index(parse.walls.labels, seed=5)
        wall_points[parse.walls.labels >= 0] = shown[parse.walls.labels >= 0]
    if parse.manhattan.found:
        axis_of_pixel = np.append(parse.manhattan.plane_axis, -1)[parse.planes.labels]
        rectilinear[axis_of_pixel == AXIS_Z] = (60, 90, 230)
        rectilinear[axis_of_pixel == AXIS_X] = (230, 60, 50)
        rectilinear[axis_of_pixel == AXIS_Y] = (60, 200, 70)
    if parse.far_floor is not None and parse.far_floor.mask.any():  # the floor seen beyond the range: pale blue
        rectilinear[parse.far_floor.mask] = (150, 170, 245)
        columns, rows = parse.far_floor.boundary_px.T
        rectilinear[rows.clip(0, rgb.shape[0] - 1), columns] = (255, 255, 255)
    final = colourize_labels(parse.layout_labels)
    blended = (0.55 * final + 0.45 * rgb).astype(np.uint8) if parse.ok else rgb // 4
    n_walls = len(parse.walls.observed) if parse.walls is not None else 0
    title = "layout" if parse.ok else f"no layout: {parse.reason}"[:60]
    tiles = [[caption(rgb, f"image {frame.index:06d}"),
              caption(segmentation, f"segmentation: {parse.segmentation.n_regions} regions"),
              caption(planes, f"planes: {len(parse.planes.planes)}")],
             [caption(wall_points, f"wall points: {n_walls} walls"),
              caption(rectilinear, "rectilinear structure"),
              caption(blended, title)]]
    return grid(tiles, scale)
