"""Per-frame indoor scene parsing after Taylor & Cowley, RSS 2012.

One RGB-D frame in, the floor, the Manhattan rotation, the walls and a 2.5D
layout out. This package never imports :mod:`mapper`.
"""

from frame_parser.errors import ConfigError, FloorplanError, InputError
from frame_parser.frame import CameraIntrinsics, RGBDFrame

__all__ = ["CameraIntrinsics", "ConfigError", "FloorplanError", "InputError", "RGBDFrame"]
