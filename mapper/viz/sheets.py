"""Contact sheets of frames and drawings of floor plans, as PNG arrays.

Only for looking at: nothing here feeds back into the pipeline.
"""

from __future__ import annotations

import cv2
import numpy as np

_LABEL_COLOURS = {0: (0, 0, 0), 1: (60, 90, 200), 2: (200, 200, 200), 3: (150, 150, 60)}


def colourize_depth(depth_m: np.ndarray, max_m: float = 6.0) -> np.ndarray:
    """(H, W) metres -> (H, W, 3) uint8 RGB (turbo), black where depth is 0."""
    scaled = np.clip(depth_m / max_m * 255.0, 0, 255).astype(np.uint8)
    rgb = cv2.cvtColor(cv2.applyColorMap(scaled, cv2.COLORMAP_TURBO), cv2.COLOR_BGR2RGB)
    rgb[depth_m <= 0] = 0
    return rgb


def colourize_labels(labels: np.ndarray) -> np.ndarray:
    """(H, W) structural labels -> (H, W, 3) uint8 RGB; walls get distinct hues."""
    out = np.zeros((*labels.shape, 3), np.uint8)
    for value in np.unique(labels):
        if value in _LABEL_COLOURS:
            colour = _LABEL_COLOURS[int(value)]
        else:
            hue = int((int(value) - 10) * 47 % 180)
            colour = cv2.cvtColor(np.uint8([[[hue, 200, 230]]]), cv2.COLOR_HSV2RGB)[0, 0]
        out[labels == value] = colour
    return out


def caption(image: np.ndarray, text: str) -> np.ndarray:
    """A copy of ``image`` with ``text`` in its top-left corner."""
    out = image.copy()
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


def draw_plan(plan: dict, trajectory_xy: np.ndarray | None = None, px_per_m: float = 60.0,
              margin_m: float = 0.6) -> np.ndarray:
    """Draw a ground-truth building plan (``gt/building.json``) with an optional camera path.

    Returns
    -------
    image : (H, W, 3) uint8 RGB
        World +x to the right, +y up.
    """
    points = [p for room in plan["rooms"] for p in room["polygon"]]
    xy = np.array(points, np.float64)
    lo, hi = xy.min(axis=0) - margin_m, xy.max(axis=0) + margin_m
    width, height = (np.ceil((hi - lo) * px_per_m)).astype(int)
    image = np.full((height, width, 3), 255, np.uint8)

    def px(p):
        return (int(round((p[0] - lo[0]) * px_per_m)), int(round((hi[1] - p[1]) * px_per_m)))

    for room in plan["rooms"]:
        polygon = np.array([px(p) for p in room["polygon"]], np.int32)
        cv2.fillPoly(image, [polygon], (236, 240, 246))
    for wall in plan["walls"]:
        x0, y0, x1, y1 = wall["segment"]
        cv2.line(image, px((x0, y0)), px((x1, y1)), (30, 30, 30), 2, cv2.LINE_AA)
        for s0, s1, _z0, _z1 in wall.get("openings", []):
            a = (s0, y0) if y0 == y1 else (x0, s0)
            b = (s1, y0) if y0 == y1 else (x0, s1)
            cv2.line(image, px(a), px(b), (236, 240, 246), 3)
    for room in plan["rooms"]:
        centre = np.mean(np.array(room["polygon"]), axis=0)
        text = f"{room['name']} {room['area_m2']:.1f} m2"
        org = px(centre)
        cv2.putText(image, text, (org[0] - 4 * len(text), org[1]), cv2.FONT_HERSHEY_SIMPLEX, 0.4,
                    (90, 90, 90), 1, cv2.LINE_AA)
    if trajectory_xy is not None and len(trajectory_xy) > 1:
        path = np.array([px(p) for p in trajectory_xy], np.int32)
        cv2.polylines(image, [path], False, (220, 60, 40), 1, cv2.LINE_AA)
        cv2.circle(image, tuple(path[0]), 5, (40, 160, 40), -1)
    cv2.line(image, (10, height - 12), (10 + int(px_per_m), height - 12), (0, 0, 0), 2)
    cv2.putText(image, "1 m", (14, height - 18), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
    return image
