"""Per-frame indoor scene parsing after Taylor & Cowley, RSS 2012.

One RGB-D frame in, the floor, the Manhattan rotation, the walls and a 2.5D
layout out: ``frame_parser.parse_frame(frame, config) -> FrameParse``. This
package never imports :mod:`mapper`.
"""

from frame_parser.errors import ConfigError, FloorplanError, InputError
from frame_parser.frame import CameraIntrinsics, RGBDFrame

__all__ = ["CameraIntrinsics", "ConfigError", "FloorplanError", "FrameParse", "InputError", "RGBDFrame",
           "parse_frame"]


def __getattr__(name: str):
    # The pipeline pulls in OpenCV and the compiled stages: loaded on first use, so that reading frames
    # and configs stays light (PEP 562).
    if name in ("parse_frame", "FrameParse"):
        from frame_parser import pipeline

        return getattr(pipeline, name)
    raise AttributeError(f"module 'frame_parser' has no attribute {name!r}")
