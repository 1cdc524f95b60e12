"""Where a recording's intrinsics come from, in order of precedence.

1. ``camera.json`` inside the recording's folder;
2. the ``--camera FILE`` the user names (same format);
3. the ``[camera]`` section of the ``--config`` sensor file;
4. the published values the format implies (TUM freiburg1/2/3 by folder
   name, the PrimeSense default that ICL-NUIM and Redwood use).

``camera.json``: ``{"width", "height", "fx", "fy", "cx", "cy", "depth_scale"}``,
stored depth value / depth_scale = metres. A negative ``fy`` (ICL-NUIM's
published value: the camera's y axis points up the image) is read as ``|fy|``
with the ground truth mirrored, so images stay upright and poses stay proper.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from frame_parser.errors import InputError
from frame_parser.frame import CameraIntrinsics

CAMERA_JSON = "camera.json"


@dataclass(frozen=True)
class PublishedCamera:
    """A sensor's published calibration."""

    name: str
    intrinsics: CameraIntrinsics
    depth_scale: float


# TUM RGB-D: https://cvg.cit.tum.de/data/datasets/rgbd-dataset/file_formats (ROS default for unknown)
TUM_FREIBURG1 = PublishedCamera("TUM freiburg1", CameraIntrinsics(517.3, 516.5, 318.6, 255.3, 640, 480), 5000.0)
TUM_FREIBURG2 = PublishedCamera("TUM freiburg2", CameraIntrinsics(520.9, 521.0, 325.1, 249.7, 640, 480), 5000.0)
TUM_FREIBURG3 = PublishedCamera("TUM freiburg3", CameraIntrinsics(535.4, 539.2, 320.1, 247.6, 640, 480), 5000.0)
PRIMESENSE_DEFAULT = PublishedCamera("PrimeSense default", CameraIntrinsics(525.0, 525.0, 319.5, 239.5, 640, 480), 1000.0)
PUBLISHED = {"tum_fr1": TUM_FREIBURG1, "tum_fr2": TUM_FREIBURG2, "tum_fr3": TUM_FREIBURG3,
             "primesense": PRIMESENSE_DEFAULT}


FIELD_OF_VIEW_DEG = (10.0, 150.0)
"""Fields of view (horizontal and vertical) a pinhole RGB-D camera can have, degrees (Kinect v1: 57 x 43,
RealSense D435 colour: 69 x 42, Azure Kinect wide: 120 x 120)."""
MAX_ASPECT = 2.0
"""Largest ratio of fx to fy (or fy to fx): square pixels give 1."""


def check_plausible(intrinsics: CameraIntrinsics, where: str) -> None:
    """Raise :class:`InputError` for intrinsics no RGB-D camera has (focal lengths not in pixels of this image).

    The size and the principal point are checked by :class:`CameraIntrinsics` itself; this checks
    the fields of view against :data:`FIELD_OF_VIEW_DEG` and the pixel aspect against :data:`MAX_ASPECT`.
    """
    k = intrinsics
    horizontal = math.degrees(k.horizontal_fov_rad)
    vertical = math.degrees(math.atan2(k.cy + 0.5, k.fy) + math.atan2(k.height - k.cy - 0.5, k.fy))
    low, high = FIELD_OF_VIEW_DEG
    if not (low <= horizontal <= high and low <= vertical <= high):
        raise InputError(
            f"{where}: intrinsics fx={k.fx:g}, fy={k.fy:g} give a {horizontal:.0f} x {vertical:.0f} degree field of "
            f"view on the {k.width}x{k.height} image, outside {low:g}-{high:g} degrees: focal lengths not in pixels "
            "of this image size?"
        )
    if not 1.0 / MAX_ASPECT <= k.fx / k.fy <= MAX_ASPECT:
        raise InputError(f"{where}: intrinsics fx={k.fx:g} and fy={k.fy:g} differ by more than {MAX_ASPECT:g} times")


@dataclass(frozen=True)
class ResolvedCamera:
    """Intrinsics as the project uses them, and where they came from."""

    intrinsics: CameraIntrinsics
    depth_scale: float
    """Stored depth value per metre."""
    origin: str
    """Human-readable provenance, e.g. 'camera.json in the folder'."""
    mirror_y: bool = False
    """The file's fy was negative: ground-truth poses are mirrored by diag(1, -1, 1)."""


def read_camera_json(path: str | Path, default_depth_scale: float | None = None) -> tuple[CameraIntrinsics, float, bool]:
    """Read a ``camera.json``.

    Returns
    -------
    intrinsics : CameraIntrinsics
        With ``fy`` made positive.
    depth_scale : float
    mirror_y : bool
        True when the file's ``fy`` was negative.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise InputError(f"{path}: camera file not found") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise InputError(f"{path}: not valid JSON ({error})") from None
    except OSError as error:
        raise InputError(f"{path}: cannot read ({error.strerror or error})") from None
    if not isinstance(data, dict):
        raise InputError(f"{path}: expected a JSON object with width, height, fx, fy, cx, cy")
    missing = [k for k in ("width", "height", "fx", "fy", "cx", "cy") if k not in data]
    if missing:
        raise InputError(f"{path}: intrinsics missing {', '.join(missing)}")
    depth_scale = data.get("depth_scale", default_depth_scale)
    if depth_scale is None:
        raise InputError(f"{path}: depth_scale missing (stored depth value per metre, e.g. 1000 or 5000)")
    if isinstance(depth_scale, bool) or not isinstance(depth_scale, (int, float)) or not math.isfinite(depth_scale) or depth_scale <= 0:
        raise InputError(f"{path}: depth_scale must be a positive number, got {depth_scale!r}")
    fy = data["fy"]
    mirror_y = isinstance(fy, (int, float)) and not isinstance(fy, bool) and fy < 0
    try:
        intrinsics = CameraIntrinsics(
            fx=data["fx"], fy=abs(fy) if mirror_y else fy, cx=data["cx"], cy=data["cy"],
            width=data["width"], height=data["height"],
        )
    except InputError as error:
        raise InputError(f"{path}: {error}") from None
    check_plausible(intrinsics, str(path))
    return intrinsics, float(depth_scale), mirror_y


def resolve_camera(folder: Path | None, camera_file: str | Path | None, config_camera: object | None,
                   published: PublishedCamera) -> ResolvedCamera:
    """Apply the precedence order of this module's docstring."""
    if folder is not None and (folder / CAMERA_JSON).is_file():
        intrinsics, scale, mirror = read_camera_json(folder / CAMERA_JSON, published.depth_scale)
        return ResolvedCamera(intrinsics, scale, f"{folder / CAMERA_JSON}", mirror)
    if camera_file is not None:
        intrinsics, scale, mirror = read_camera_json(camera_file, published.depth_scale)
        return ResolvedCamera(intrinsics, scale, f"--camera {camera_file}", mirror)
    if config_camera is not None:
        return ResolvedCamera(config_camera.intrinsics(), config_camera.depth_scale, "the [camera] section of the config")
    return ResolvedCamera(published.intrinsics, published.depth_scale, f"published {published.name} values (no camera.json)")
