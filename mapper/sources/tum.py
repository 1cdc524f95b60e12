"""TUM RGB-D folders (Sturm et al., IROS 2012).

``rgb.txt`` and ``depth.txt`` list ``timestamp path`` per line; colour and
depth pair by nearest timestamp within ``pair_max_dt_s`` exactly as TUM's
``associate.py`` does (every candidate pair sorted by time difference, taken
greedily). An ``associations.txt`` (``t path t path``; either order, detected
from the paths: ICL-NUIM puts depth first) is used as given when present.
``groundtruth.txt`` (TUM trajectory, camera-to-world) gives each frame the
pose nearest its colour timestamp within the same tolerance. Depth / 5000.
"""

from __future__ import annotations

import logging
import re
from pathlib import Path

import numpy as np

from frame_parser.errors import InputError
from mapper.poses import read_tum_trajectory
from mapper.sources.base import FileFrameSource
from mapper.sources.intrinsics import (PRIMESENSE_DEFAULT, TUM_FREIBURG1, TUM_FREIBURG2, TUM_FREIBURG3,
                                       PublishedCamera, resolve_camera)

log = logging.getLogger("floorplan.sources")


def is_tum_folder(path: Path) -> bool:
    """A folder with rgb.txt and depth.txt, or with associations.txt."""
    return path.is_dir() and (((path / "rgb.txt").is_file() and (path / "depth.txt").is_file())
                              or (path / "associations.txt").is_file())


def published_for(folder: Path) -> PublishedCamera:
    """TUM freiburg1/2/3 by folder name; otherwise the PrimeSense default at TUM's depth scale."""
    match = re.search(r"(?:freiburg|fr)([123])", folder.resolve().name.lower())
    if match:
        return {"1": TUM_FREIBURG1, "2": TUM_FREIBURG2, "3": TUM_FREIBURG3}[match.group(1)]
    return PublishedCamera(PRIMESENSE_DEFAULT.name, PRIMESENSE_DEFAULT.intrinsics, 5000.0)


def read_file_list(path: Path) -> list[tuple[float, list[str]]]:
    """``timestamp data...`` lines of a TUM list, comments skipped."""
    try:
        text = path.read_text()
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text file") from None
    except OSError as error:
        raise InputError(f"{path}: cannot read ({error.strerror or error})") from None
    entries = []
    for number, line in enumerate(text.splitlines(), start=1):
        fields = line.replace(",", " ").split()
        if not fields or fields[0].startswith("#"):
            continue
        try:
            stamp = float(fields[0])
        except ValueError:
            raise InputError(f"{path}:{number}: expected 'timestamp path', got {line.strip()!r}") from None
        if len(fields) < 2:
            raise InputError(f"{path}:{number}: timestamp {fields[0]} has no file")
        entries.append((stamp, fields[1:]))
    return entries


def associate(first: np.ndarray, second: np.ndarray, max_dt_s: float) -> list[tuple[int, int]]:
    """Pair two timestamp lists as TUM's ``associate.py``.

    Every pair closer than ``max_dt_s`` is a candidate; candidates are taken in
    order of increasing difference, each stamp used at most once.

    Returns
    -------
    pairs : list of (i, j)
        Indices into ``first`` and ``second``, sorted by ``first``'s stamp.
    """
    first = np.asarray(first, np.float64)
    second = np.asarray(second, np.float64)
    order = np.argsort(second)
    sorted_second = second[order]
    candidates = []
    for i, stamp in enumerate(first):
        lo = np.searchsorted(sorted_second, stamp - max_dt_s, side="left")
        hi = np.searchsorted(sorted_second, stamp + max_dt_s, side="right")
        for k in range(lo, hi):
            dt = abs(sorted_second[k] - stamp)
            if dt < max_dt_s:
                candidates.append((dt, i, int(order[k])))
    candidates.sort()
    used_first, used_second, pairs = set(), set(), []
    for _, i, j in candidates:
        if i not in used_first and j not in used_second:
            used_first.add(i)
            used_second.add(j)
            pairs.append((i, j))
    pairs.sort(key=lambda p: (first[p[0]], p[0]))
    return pairs


class TumSource(FileFrameSource):
    """A TUM RGB-D folder."""

    kind = "tum"

    @classmethod
    def open(cls, folder: Path, camera_file=None, config=None) -> "TumSource":
        """Read the lists of ``folder``; raise InputError if they do not pair."""
        max_dt = config.sources.pair_max_dt_s if config is not None else 0.02
        camera = resolve_camera(folder, camera_file, getattr(config, "camera", None), published_for(folder))
        notes = []
        if (folder / "associations.txt").is_file():
            stamps, color_paths, depth_paths = _read_associations(folder)
            notes.append("paired by associations.txt")
            listed = folder / "associations.txt"
        else:
            stamps, color_paths, depth_paths, unpaired = _associate_lists(folder, max_dt)
            if unpaired:
                notes.append(f"{unpaired} colour or depth images had no partner within {max_dt} s and were left out")
                log.warning("%s: %d colour or depth images had no partner within %s s", folder, unpaired, max_dt)
            listed = folder / "rgb.txt"
        stamps, color_paths, depth_paths = _in_time_order(listed, stamps, color_paths, depth_paths, notes)
        ground_truth = None
        gt_path = folder / "groundtruth.txt"
        if gt_path.is_file():
            ground_truth, missing = _match_ground_truth(gt_path, stamps, max_dt)
            if missing:
                notes.append(f"{missing} frames have no ground-truth pose within {max_dt} s")
        source = cls(folder, color_paths, depth_paths, camera, stamps, ground_truth)
        source.notes[:0] = notes
        source.check_readable(config)
        return source


def _in_time_order(listed: Path, stamps: np.ndarray, color_paths: list[Path], depth_paths: list[Path],
                   notes: list[str]) -> tuple[np.ndarray, list[Path], list[Path]]:
    """Frames sorted by timestamp; a frame whose stamp repeats an earlier one's is left out, with a note and a
    warning (two frames at one instant make a motion of infinite speed)."""
    out_of_order = int(np.sum(np.diff(stamps) < 0))
    if out_of_order:
        notes.append(f"{listed.name} lists frames out of time order ({out_of_order} steps back in time): "
                     "read in time order")
        log.warning("%s: %d steps back in time; frames are read in time order", listed, out_of_order)
    order = np.argsort(stamps, kind="stable")
    stamps = stamps[order]
    keep = np.concatenate([[True], np.diff(stamps) > 0]) if len(stamps) else np.zeros(0, bool)
    repeated = int((~keep).sum())
    if repeated:
        first = float(stamps[~keep][0])
        notes.append(f"{repeated} frames share a timestamp with an earlier frame and were left out "
                     f"(first at {first:.6f} s)")
        log.warning("%s: %d frames share a timestamp with an earlier frame (first at %.6f s) and were left out",
                    listed, repeated, first)
    order = order[keep]
    return stamps[keep], [color_paths[i] for i in order], [depth_paths[i] for i in order]


def _read_associations(folder: Path) -> tuple[np.ndarray, list[Path], list[Path]]:
    path = folder / "associations.txt"
    entries = read_file_list(path)
    if not entries:
        raise InputError(f"{path}: no associations listed")
    stamps, color_paths, depth_paths = [], [], []
    for number, (stamp, fields) in enumerate(entries, start=1):
        if len(fields) != 3:
            raise InputError(f"{path}:{number}: expected 't path t path', got {len(fields) + 1} fields")
        first, second_stamp, second = fields
        depth_first = "depth" in first.lower() and "depth" not in second.lower()
        try:
            second_t = float(second_stamp)
        except ValueError:
            raise InputError(f"{path}:{number}: {second_stamp!r} is not a timestamp") from None
        color_t = second_t if depth_first else stamp
        color_name, depth_name = (second, first) if depth_first else (first, second)
        stamps.append(color_t)
        color_paths.append(folder / color_name)
        depth_paths.append(folder / depth_name)
    return np.array(stamps), color_paths, depth_paths


def _associate_lists(folder: Path, max_dt: float) -> tuple[np.ndarray, list[Path], list[Path], int]:
    rgb_list, depth_list = folder / "rgb.txt", folder / "depth.txt"
    colour = read_file_list(rgb_list)
    depth = read_file_list(depth_list)
    if not colour:
        raise InputError(f"{rgb_list}: lists no images")
    if not depth:
        raise InputError(f"{depth_list}: lists no images")
    pairs = associate(np.array([c[0] for c in colour]), np.array([d[0] for d in depth]), max_dt)
    if not pairs:
        raise InputError(
            f"{folder}: no colour and depth timestamps pair within {max_dt} s "
            f"(rgb.txt {colour[0][0]:.3f}..{colour[-1][0]:.3f}, depth.txt {depth[0][0]:.3f}..{depth[-1][0]:.3f})"
        )
    stamps = np.array([colour[i][0] for i, _ in pairs])
    color_paths = [folder / colour[i][1][0] for i, _ in pairs]
    depth_paths = [folder / depth[j][1][0] for _, j in pairs]
    unpaired = len(colour) + len(depth) - 2 * len(pairs)
    return stamps, color_paths, depth_paths, unpaired


def _match_ground_truth(path: Path, stamps: np.ndarray, max_dt: float) -> tuple[np.ndarray, int]:
    gt_stamps, gt_poses = read_tum_trajectory(path)
    poses = np.full((len(stamps), 4, 4), np.nan)
    if len(gt_stamps):
        order = np.argsort(gt_stamps)
        gt_stamps, gt_poses = gt_stamps[order], gt_poses[order]
        k = np.clip(np.searchsorted(gt_stamps, stamps), 1, max(len(gt_stamps) - 1, 1))
        for i, stamp in enumerate(stamps):
            best = min((j for j in (k[i] - 1, k[i]) if 0 <= j < len(gt_stamps)),
                       key=lambda j: abs(gt_stamps[j] - stamp))
            if abs(gt_stamps[best] - stamp) < max_dt:
                poses[i] = gt_poses[best]
    missing = int((~np.isfinite(poses[:, 0, 0])).sum())
    return poses, missing
