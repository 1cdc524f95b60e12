"""Per-frame layout accuracy, and the paper's count of fully correct frames.

Predicted walls (labels 10 + k of ``layout.png``) are matched one-to-one to
ground-truth wall planes (labels 10 + plane id of ``gt/labels``) by the
Hungarian method on pixel overlap. Then:

- *pixel accuracy*: over ground-truth floor and wall pixels, the share whose
  predicted label is the floor, resp. the matched wall;
- *the paper's count* (Taylor & Cowley, Sec. III): a frame is fully correct
  when every ground-truth wall covering at least 2% of the image has at least
  80% of its pixels labelled with its matched wall; each wall that fails is
  one error. The paper reports 20 fully correct, 16 with one error and 2 with
  more, of 38 frames.

Ground-truth codes other than floor and walls (nothing, ceiling, the
underside of a lintel) are not scored. Beside the accuracy over all floor and
wall pixels, the accuracy over those whose ground-truth layout lies within
the sensor's range (``gt/layout_depth`` <= ``max_depth_m``, 4.5 m for a
Kinect) is reported too: beyond it a single frame has no evidence (the
paper's fourth failure case, "beyond the range of the sensor"). Likewise
each wall error is told apart by where the wall lies: one whose pixels are
mostly beyond that range is counted in ``errors_beyond_range`` too, and the
frames whose every error is such a wall in ``fully_correct_in_range``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import cv2
import numpy as np
from scipy.optimize import linear_sum_assignment

from frame_parser.errors import InputError

FLOOR, WALL0 = 1, 10
PAPER_COUNTS = {"fully_correct": 20, "one_error": 16, "two_or_more": 2, "frames": 38}


@dataclass(frozen=True)
class FrameScore:
    """Scores of one frame."""

    index: int
    pixel_accuracy: float
    """Correct share of ground-truth floor and wall pixels."""
    scored_pixels: int
    in_range_accuracy: float
    """The same over pixels whose ground-truth layout depth is within range (1.0 if none)."""
    walls_scored: int
    """Ground-truth walls covering at least ``min_wall_fraction`` of the image."""
    wall_errors: int
    """Of those, walls with less than ``min_wall_recall`` of their pixels on their matched wall."""
    matches: dict
    """Ground-truth plane id -> predicted wall id."""
    errors_beyond_range: int = 0
    """Of ``wall_errors``, walls most of whose pixels lie beyond the sensor's range (``in_range`` False)."""


def score_frame(predicted: np.ndarray, truth: np.ndarray, index: int = 0, min_wall_fraction: float = 0.02,
                min_wall_recall: float = 0.8, in_range: np.ndarray | None = None) -> FrameScore:
    """Score one predicted label image against the ground truth.

    Parameters
    ----------
    predicted, truth : (H, W) integer
        Structural labels: 1 floor, 10 + k wall k (others ignored).
    in_range : (H, W) bool, optional
        Pixels whose ground-truth layout the sensor could measure.
    """
    if predicted.shape != truth.shape:
        raise InputError(f"frame {index:06d}: prediction is {predicted.shape[::-1]} but ground truth is {truth.shape[::-1]}")
    predicted = predicted.astype(np.int64)
    truth = truth.astype(np.int64)
    gt_walls = np.unique(truth[truth >= WALL0])
    pred_walls = np.unique(predicted[predicted >= WALL0])
    matches: dict[int, int] = {}
    if len(gt_walls) and len(pred_walls):
        gt_index = np.searchsorted(gt_walls, truth)
        pred_index = np.searchsorted(pred_walls, predicted)
        both = (truth >= WALL0) & (predicted >= WALL0)
        overlap = np.zeros((len(gt_walls), len(pred_walls)), np.int64)
        np.add.at(overlap, (gt_index[both], pred_index[both]), 1)
        rows, cols = linear_sum_assignment(-overlap)
        matches = {int(gt_walls[r]): int(pred_walls[c]) for r, c in zip(rows, cols) if overlap[r, c] > 0}
    scored = (truth == FLOOR) | (truth >= WALL0)
    correct = (truth == FLOOR) & (predicted == FLOOR)
    expected = np.full(truth.shape, -1, np.int64)
    for gt, pred in matches.items():
        expected[truth == gt] = pred
    correct |= (truth >= WALL0) & (predicted == expected)
    n_scored = int(scored.sum())
    accuracy = float(correct.sum() / n_scored) if n_scored else 1.0
    near = scored if in_range is None else scored & in_range
    in_range_accuracy = float(correct[near].mean()) if near.any() else 1.0
    walls_scored = errors = beyond = 0
    for gt in gt_walls:
        mask = truth == gt
        if mask.sum() < min_wall_fraction * truth.size:
            continue
        walls_scored += 1
        if (predicted[mask] == matches.get(int(gt), -1)).mean() < min_wall_recall:
            errors += 1
            beyond += in_range is not None and float(in_range[mask].mean()) < 0.5
    return FrameScore(index, accuracy, n_scored, in_range_accuracy, walls_scored, errors,
                      {str(k): v for k, v in matches.items()}, int(beyond))


def read_labels(path: Path) -> np.ndarray:
    """A uint16 label PNG, or one clear error."""
    from mapper.sources.images import decode_quietly

    if not path.is_file():
        raise InputError(f"{path}: label image not found")
    try:
        data = path.read_bytes()
    except OSError as error:
        raise InputError(f"{path}: cannot read ({error.strerror or error})") from None
    image, _ = decode_quietly(data, cv2.IMREAD_UNCHANGED)  # what the decoder says of a damaged file: not shown
    if image is None or image.ndim != 2:
        raise InputError(f"{path}: not a single-channel label PNG")
    return image


def evaluate_frames(pred_dir: str | Path, gt_dir: str | Path, max_depth_m: float = 4.5) -> dict:
    """Score every parsed frame of ``pred_dir`` (``floorplan parse``) against ``gt_dir`` (``floorplan simulate``).

    Returns
    -------
    dict
        ``frames`` (per-frame scores), ``summary`` (pixel accuracy mean and pooled,
        the paper's count as numbers and shares, beside the paper's own).
    """
    pred_dir, gt_dir = Path(pred_dir), Path(gt_dir)
    frames_dir = pred_dir / "frames"
    if not frames_dir.is_dir():
        raise InputError(f"{pred_dir}: no frames/ folder (expected the output of floorplan parse)")
    labels_dir = gt_dir / "gt" / "labels"
    if not labels_dir.is_dir():
        raise InputError(f"{gt_dir}: no gt/labels/ folder (expected the output of floorplan simulate)")
    scores = []
    for frame_dir in sorted(p for p in frames_dir.iterdir() if p.is_dir()):
        gt_path = labels_dir / f"{frame_dir.name}.png"
        if not gt_path.is_file():
            raise InputError(f"{gt_path}: no ground truth for parsed frame {frame_dir.name}")
        depth_path = gt_dir / "gt" / "layout_depth" / f"{frame_dir.name}.png"
        in_range = None
        if depth_path.is_file():
            in_range = (read_labels(depth_path).astype(np.float64) / 1000.0) <= max_depth_m
        scores.append(score_frame(read_labels(frame_dir / "layout.png"), read_labels(gt_path), int(frame_dir.name),
                                  in_range=in_range))
    if not scores:
        raise InputError(f"{frames_dir}: no parsed frames")
    return {"schema": "eval_frames/1", "pred": str(pred_dir), "gt": str(gt_dir),
            "summary": summarize(scores), "frames": [asdict(s) for s in scores]}


def summarize(scores: list[FrameScore]) -> dict:
    """Mean and pooled pixel accuracy; fully correct / one error / two or more, and the paper's."""
    n = len(scores)
    counts = {"fully_correct": sum(s.wall_errors == 0 for s in scores),
              "one_error": sum(s.wall_errors == 1 for s in scores),
              "two_or_more": sum(s.wall_errors >= 2 for s in scores)}
    pooled = sum(s.pixel_accuracy * s.scored_pixels for s in scores) / max(sum(s.scored_pixels for s in scores), 1)
    return {"frames": n, "pixel_accuracy_mean": round(float(np.mean([s.pixel_accuracy for s in scores])), 4),
            "pixel_accuracy_pooled": round(float(pooled), 4),
            "in_range_accuracy_mean": round(float(np.mean([s.in_range_accuracy for s in scores])), 4),
            **counts, "fully_correct_share": round(counts["fully_correct"] / n, 4),
            "wall_errors": sum(s.wall_errors for s in scores),
            "errors_beyond_range": sum(s.errors_beyond_range for s in scores),
            "fully_correct_in_range": sum(s.wall_errors == s.errors_beyond_range for s in scores),
            "paper": {**PAPER_COUNTS, "fully_correct_share": round(20 / 38, 4)}}
