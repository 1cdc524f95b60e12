"""Contact sheets of frames and drawings of floor plans, as PNG arrays.

Only for looking at: nothing here feeds back into the pipeline.
"""

from __future__ import annotations

import cv2
import numpy as np

from frame_parser.render import caption, colourize_depth, colourize_labels, grid

__all__ = ["caption", "colourize_depth", "colourize_labels", "draw_map", "draw_plan", "grid"]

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


def draw_map(building: dict, plan: dict, gt_trajectory_xy: np.ndarray | None = None,
             trajectory_xy: np.ndarray | None = None, px_per_m: float = 60.0, margin_m: float = 0.6) -> np.ndarray:
    """A mapped plan (``floorplan.json``, already in the ground-truth frame) drawn over the true building.

    Ground truth as :func:`draw_plan` (grey rooms, black walls, red true path);
    the map on top: rooms outlined green, walls magenta, doors blue, the
    estimated path blue.
    """
    image = draw_plan(building, gt_trajectory_xy, px_per_m, margin_m)
    xy = np.array([p for room in building["rooms"] for p in room["polygon"]], np.float64)
    lo, hi = xy.min(axis=0) - margin_m, xy.max(axis=0) + margin_m

    def px(p):
        return (int(round((p[0] - lo[0]) * px_per_m)), int(round((hi[1] - p[1]) * px_per_m)))

    for room in plan["rooms"]:
        cv2.polylines(image, [np.array([px(p) for p in room["polygon"]], np.int32)], True, (60, 170, 60), 2,
                      cv2.LINE_AA)
    for wall in plan["walls"]:
        for s in wall["segments"]:
            cv2.line(image, px(s[:2]), px(s[2:]), (200, 30, 200), 3, cv2.LINE_AA)
    for door in plan.get("doors", []):
        cv2.circle(image, px(door["center"]), 5, (40, 110, 230), -1)
    if trajectory_xy is not None and len(trajectory_xy) > 1:
        cv2.polylines(image, [np.array([px(p) for p in trajectory_xy], np.int32)], False, (30, 120, 230), 1,
                      cv2.LINE_AA)
    return image
