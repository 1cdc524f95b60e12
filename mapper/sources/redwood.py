"""Redwood / Open3D reconstruction-system folders (and ICL-NUIM in that layout).

``image/`` or ``color/`` and ``depth/`` hold frames that pair by file stem
(``00000.jpg`` with ``00000.png``), in numeric order; depth / 1000; an
optional ``trajectory.log`` gives camera-to-world poses. Frames carry no
timestamps: frame i is at i / fps.
"""

from __future__ import annotations

import logging
import re
from pathlib import Path

import numpy as np

from frame_parser.errors import InputError
from mapper.poses import read_redwood_log
from mapper.sources.base import FileFrameSource
from mapper.sources.intrinsics import PRIMESENSE_DEFAULT, resolve_camera

log = logging.getLogger("floorplan.sources")

COLOR_DIRS = ("image", "color", "rgb")
IMAGE_SUFFIXES = {".png", ".jpg", ".jpeg"}


def color_dir(path: Path) -> Path | None:
    """The colour folder of a Redwood layout, if ``path`` is one."""
    if not (path / "depth").is_dir():
        return None
    for name in COLOR_DIRS:
        if (path / name).is_dir():
            return path / name
    return None


def is_redwood_folder(path: Path) -> bool:
    """A folder with ``depth/`` and one of ``image/``, ``color/`` (or ``rgb/`` without TUM lists)."""
    return path.is_dir() and color_dir(path) is not None


def _sort_key(path: Path) -> tuple:
    digits = re.findall(r"\d+", path.stem)
    return (int(digits[-1]) if digits else -1, path.name)


def _images(folder: Path) -> dict[str, Path]:
    files = sorted((p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES), key=_sort_key)
    return {p.stem: p for p in files}


class RedwoodSource(FileFrameSource):
    """A Redwood / Open3D reconstruction folder."""

    kind = "redwood"

    @classmethod
    def open(cls, folder: Path, camera_file=None, config=None) -> "RedwoodSource":
        """Pair the images of ``folder`` by stem; raise InputError if none pair."""
        fps = config.sources.default_fps if config is not None else 30.0
        camera = resolve_camera(folder, camera_file, getattr(config, "camera", None), PRIMESENSE_DEFAULT)
        colour = _images(color_dir(folder))
        depth = _images(folder / "depth")
        if not colour:
            raise InputError(f"{color_dir(folder)}: no .png or .jpg colour images")
        if not depth:
            raise InputError(f"{folder / 'depth'}: no .png depth images")
        stems = sorted(set(colour) & set(depth), key=lambda s: _sort_key(colour[s]))
        if not stems:
            raise InputError(f"{folder}: no colour image has a depth image of the same name")
        notes = []
        unpaired = len(colour) + len(depth) - 2 * len(stems)
        if unpaired:
            notes.append(f"{unpaired} colour or depth images had no partner of the same name and were left out")
            log.warning("%s: %d images had no partner of the same name", folder, unpaired)
        ground_truth = None
        log_path = folder / "trajectory.log"
        if log_path.is_file():
            frame_ids, poses = read_redwood_log(log_path)
            ground_truth = np.full((len(stems), 4, 4), np.nan)
            valid = frame_ids < len(stems)
            ground_truth[frame_ids[valid]] = poses[valid]
            missing = int((~np.isfinite(ground_truth[:, 0, 0])).sum())
            if missing:
                notes.append(f"{missing} frames have no pose in trajectory.log")
            notes.append("trajectory.log read as ground truth (a reference trajectory)")
        stamps = np.arange(len(stems)) / fps
        notes.append(f"no timestamps in this layout: frame i is at i / {fps:g} s")
        source = cls(folder, [colour[s] for s in stems], [depth[s] for s in stems], camera, stamps, ground_truth)
        source.notes[:0] = notes
        source.check_readable(config)
        return source
