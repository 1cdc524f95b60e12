"""Floor plan accuracy against a synthetic building's ground truth: walls and rooms.

The predicted plan is first moved into the ground-truth world by the rigid
alignment of the trajectories (the ATE's Horn / Umeyama transform; for a
camera that barely moved, the orientation-aware alignment of the full poses),
so the plan is scored in the same frame as the camera.

Walls (points every 2 cm, 5 cm tolerance, normals within 30 degrees):

- precision: a point on a predicted segment is right when it lies on an
  observed ground-truth wall face (one the sensor measured somewhere) whose
  normal agrees, outside the face's doorways;
- recall: a point of an observed stretch (``gt/seen.json``) is covered when a
  predicted segment with an agreeing normal passes within 5 cm;
- F1 of the two.

Rooms: the ground-truth rooms the camera stood in, matched one-to-one to
predicted rooms by IoU (Hungarian), mean IoU over those rooms (an unmatched
room scores 0), and room precision / recall / F1 at IoU 0.5.
"""

from __future__ import annotations

import cv2
import numpy as np
from scipy.optimize import linear_sum_assignment

from mapper.plan import distance_to_segments

STEP_M = 0.02
TOLERANCE_M = 0.05
NORMAL_COS = float(np.cos(np.radians(30.0)))
ROOM_GRID_M = 0.02


def transform_plan(plan: dict, gt_from_estimate: np.ndarray) -> dict:
    """The plan dict moved by a (4, 4) rigid transform (its horizontal part)."""
    rotation, translation = gt_from_estimate[:3, :3], gt_from_estimate[:3, 3]

    def point(x, y):
        p = rotation @ np.array([x, y, 0.0]) + translation
        return [float(p[0]), float(p[1])]

    def direction(x, y):
        d = rotation[:2, :2] @ np.array([x, y])
        return (d / max(np.linalg.norm(d), 1e-12)).tolist()

    walls = [{**w, "normal": direction(*w["normal"]),
              "segments": [point(s[0], s[1]) + point(s[2], s[3]) for s in w["segments"]]} for w in plan["walls"]]
    rooms = [{**r, "polygon": [point(x, y) for x, y in r["polygon"]]} for r in plan["rooms"]]
    return {**plan, "walls": walls, "rooms": rooms}


def _samples(segment, step: float = STEP_M) -> np.ndarray:
    a, b = np.array(segment[:2], np.float64), np.array(segment[2:], np.float64)
    n = max(int(np.ceil(np.linalg.norm(b - a) / step)), 1)
    return a + (b - a) * (np.arange(n + 1) / n)[:, None]


def _face_pieces(face: dict) -> list[list[float]]:
    """A ground-truth face's segment with its doorways (openings from the floor) cut out."""
    x0, y0, x1, y1 = face["segment"]
    along_x = abs(y1 - y0) < 1e-9
    lo, hi = sorted((x0, x1) if along_x else (y0, y1))
    cuts = sorted((s0, s1) for s0, s1, z0, _ in face.get("openings", []) if z0 <= 0.05)
    pieces, start = [], lo
    for s0, s1 in cuts:
        if s0 > start:
            pieces.append((start, s0))
        start = max(start, s1)
    if hi > start:
        pieces.append((start, hi))
    return [[a, y0, b, y0] if along_x else [x0, a, x0, b] for a, b in pieces]


def wall_scores(plan: dict, building: dict, seen: dict) -> dict:
    """Precision, recall and F1 of the plan's walls (plan already in the ground-truth frame)."""
    observed = {f["id"]: f["observed"] for f in seen["faces"]}
    faces = [f for f in building["walls"] if observed.get(f["id"])]
    gt_segments, gt_normals = [], []
    for face in faces:
        for piece in _face_pieces(face):
            gt_segments.append(piece)
            gt_normals.append(face["normal"])
    gt_segments, gt_normals = np.array(gt_segments).reshape(-1, 4), np.array(gt_normals).reshape(-1, 2)

    right = total = 0
    pred_segments, pred_normals = [], []
    for wall in plan["walls"]:
        for segment in wall["segments"]:
            pred_segments.append(segment)
            pred_normals.append(wall["normal"])
            points = _samples(segment)
            agree = gt_normals @ np.asarray(wall["normal"]) > NORMAL_COS
            distance = distance_to_segments(points, gt_segments[agree])
            right += int((distance.min(axis=1) <= TOLERANCE_M).sum()) if distance.shape[1] else 0
            total += len(points)
    pred_segments, pred_normals = np.array(pred_segments).reshape(-1, 4), np.array(pred_normals).reshape(-1, 2)

    covered = length = 0
    for face in faces:
        x0, y0, x1, y1 = face["segment"]
        along_x = abs(y1 - y0) < 1e-9
        agree = pred_normals @ np.asarray(face["normal"]) > NORMAL_COS
        # Doorways (openings from the floor) are not wall: the observed stretches are cut at them, as above.
        solid = [(p[0], p[2]) if along_x else (p[1], p[3]) for p in _face_pieces(face)]
        stretches = [(max(s0, a), min(s1, b)) for s0, s1 in observed[face["id"]] for a, b in solid
                     if min(s1, b) > max(s0, a)]
        for s0, s1 in stretches:
            segment = [s0, y0, s1, y0] if along_x else [x0, s0, x0, s1]
            points = _samples(segment)
            distance = distance_to_segments(points, pred_segments[agree])
            covered += int((distance.min(axis=1) <= TOLERANCE_M).sum()) if distance.shape[1] else 0
            length += len(points)
    precision = right / total if total else 0.0
    recall = covered / length if length else 0.0
    f1 = 2 * precision * recall / (precision + recall) if precision + recall > 0 else 0.0
    return {"wall_precision": precision, "wall_recall": recall, "wall_f1": f1,
            "predicted_wall_m": total * STEP_M, "observed_gt_wall_m": length * STEP_M}


def room_scores(plan: dict, building: dict, camera_xy: np.ndarray) -> dict:
    """Mean IoU and F1 at 0.5 over the ground-truth rooms the camera stood in."""
    visited = [r for r in building["rooms"]
               if any(cv2.pointPolygonTest(np.array(r["polygon"], np.float32), (float(x), float(y)), False) >= 0
                      for x, y in camera_xy)]
    predicted = [r for r in plan["rooms"] if len(r["polygon"]) >= 3]
    polygons = [np.array(r["polygon"], np.float64) for r in visited + predicted]
    if not visited:
        return {"rooms_visited": 0, "rooms_predicted": len(predicted), "room_mean_iou": 0.0, "room_f1": 0.0,
                "room_precision": 0.0, "room_recall": 0.0, "room_iou": []}
    xy = np.concatenate(polygons)
    origin = xy.min(axis=0) - 0.1
    size = np.ceil((xy.max(axis=0) + 0.1 - origin) / ROOM_GRID_M).astype(int) + 1

    def mask(polygon: np.ndarray) -> np.ndarray:
        image = np.zeros((size[1], size[0]), np.uint8)
        cv2.fillPoly(image, [np.round((polygon - origin) / ROOM_GRID_M).astype(np.int32)], 1)
        return image.astype(bool)

    gt_masks = [mask(np.array(r["polygon"])) for r in visited]
    pred_masks = [mask(np.array(r["polygon"])) for r in predicted]
    iou = np.zeros((len(gt_masks), len(pred_masks)))
    for i, g in enumerate(gt_masks):
        for j, p in enumerate(pred_masks):
            union = np.logical_or(g, p).sum()
            iou[i, j] = np.logical_and(g, p).sum() / union if union else 0.0
    per_room = np.zeros(len(gt_masks))
    matched = 0
    if iou.size:
        rows, cols = linear_sum_assignment(-iou)
        per_room[rows] = iou[rows, cols]
        matched = int((iou[rows, cols] >= 0.5).sum())
    precision = matched / len(pred_masks) if pred_masks else 0.0
    recall = matched / len(gt_masks)
    f1 = 2 * precision * recall / (precision + recall) if precision + recall > 0 else 0.0
    return {"rooms_visited": len(visited), "rooms_predicted": len(predicted),
            "room_mean_iou": float(per_room.mean()), "room_precision": precision, "room_recall": recall,
            "room_f1": f1, "room_iou": [{"gt_room": r.get("name", r["id"]), "iou": round(float(v), 4)}
                                        for r, v in zip(visited, per_room)]}


def _read_json(path) -> object:
    """A JSON file, or one :class:`InputError` naming it."""
    import json

    from frame_parser.errors import InputError

    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as error:
        raise InputError(f"{path}: cannot read ({getattr(error, 'strerror', None) or error})") from None
    except json.JSONDecodeError as error:
        raise InputError(f"{path}: not JSON ({error.msg} at line {error.lineno})") from None


def evaluate_map(pred_dir, gt_path, max_dt_s: float = 0.02) -> dict:
    """Score a ``floorplan map`` output folder against a ground truth.

    ``gt_path`` is any source with ground-truth poses (a simulated building's
    folder, a TUM or Redwood recording); walls and rooms are scored when it
    holds a synthetic building's ``gt/building.json`` and ``gt/seen.json``.
    """
    from pathlib import Path

    from frame_parser.errors import InputError
    from mapper.evaluation.trajectory import absolute_trajectory_error, plan_alignment
    from mapper.poses import read_tum_trajectory
    from mapper.sources import open_source

    pred_dir, gt_path = Path(pred_dir), Path(gt_path)
    for name in ("trajectory.txt", "floorplan.json"):
        if not (pred_dir / name).is_file():
            raise InputError(f"{pred_dir}: no {name} (is this a floorplan map output folder?)")
    source = open_source(gt_path)
    if not source.has_ground_truth:
        raise InputError(f"{gt_path}: no ground-truth poses to score against")
    gt_poses = np.array([source.ground_truth_pose(i) if source.ground_truth_pose(i) is not None
                         else np.full((4, 4), np.nan) for i in range(len(source))])
    result = {"schema": "map_eval/1", "pred": str(pred_dir), "gt": str(gt_path)}
    plans = {"graph": pred_dir}
    if (pred_dir / "odometry_only" / "trajectory.txt").is_file():
        plans["odometry_only"] = pred_dir / "odometry_only"
    building_file, seen_file = gt_path / "gt" / "building.json", gt_path / "gt" / "seen.json"
    building = _read_json(building_file) if building_file.is_file() else None
    seen = _read_json(seen_file) if seen_file.is_file() else None
    finite = np.isfinite(gt_poses[:, 0, 0])
    for label, folder in plans.items():
        stamps, poses = read_tum_trajectory(folder / "trajectory.txt")
        try:
            ate = absolute_trajectory_error(stamps, poses, source.timestamps, gt_poses, max_dt_s)
        except ValueError as error:
            raise InputError(f"{folder / 'trajectory.txt'}: {error}") from None
        scores = ate.to_dict()
        if building is not None and seen is not None:
            from mapper.export.json import read_plan

            alignment = plan_alignment(stamps, poses, source.timestamps, gt_poses, max_dt_s)
            read_plan(folder / "floorplan.json")  # one clear error if it is no floor plan
            plan = transform_plan(_read_json(folder / "floorplan.json"), alignment)
            scores["plan_alignment"] = np.round(alignment, 9).tolist()
            try:
                scores.update(wall_scores(plan, building, seen))
                scores.update(room_scores(plan, building, gt_poses[finite][:, :2, 3]))
            except (KeyError, IndexError, TypeError, ValueError) as error:
                raise InputError(f"{building_file} or {seen_file.name}: not a simulated building's ground truth "
                                 f"({type(error).__name__}: {error})") from None
        result[label] = scores
    return result
