"""A single colour + depth pair named on the command line (``--rgb``, ``--depth``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from frame_parser.errors import InputError
from mapper.sources.base import FileFrameSource
from mapper.sources.intrinsics import PRIMESENSE_DEFAULT, resolve_camera


class PairSource(FileFrameSource):
    """One frame from two image files; intrinsics from ``--camera``, the config or PrimeSense default."""

    kind = "pair"

    @classmethod
    def open(cls, rgb_path: str | Path, depth_path: str | Path, camera_file=None, config=None) -> "PairSource":
        """Check both files exist and read once; raise InputError otherwise."""
        rgb_path, depth_path = Path(rgb_path), Path(depth_path)
        for path, what in ((rgb_path, "colour"), (depth_path, "depth")):
            if not path.exists():
                raise InputError(f"{path}: {what} image not found")
        camera = resolve_camera(None, camera_file, getattr(config, "camera", None), PRIMESENSE_DEFAULT)
        source = cls(rgb_path, [rgb_path], [depth_path], camera, np.zeros(1))
        source._load(0)  # a single pair has nothing to skip to: any problem is an error now
        source.check_depth(config, name=depth_path)
        return source
