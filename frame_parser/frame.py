"""The parser's input: a pinhole camera and one registered RGB-D frame.

Conventions (``docs/conventions.md``): OpenCV camera frame, x right, y down,
z forward; pixel (u, v) = (column, row) with integer values at pixel centres;
depth is the z coordinate in metres (not the ray length), 0 = missing.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from frame_parser.errors import InputError


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics of a colour-registered depth camera.

    Parameters
    ----------
    fx, fy : float
        Focal lengths in pixels, > 0.
    cx, cy : float
        Principal point in pixels, inside the image.
    width, height : int
        Image size in pixels.
    """

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value <= 0:
                raise InputError(f"intrinsics: {name} must be a positive integer, got {value!r}")
        for name in ("fx", "fy", "cx", "cy"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.number)) or not math.isfinite(value):
                raise InputError(f"intrinsics: {name} must be a finite number, got {value!r}")
        if self.fx <= 0 or self.fy <= 0:
            raise InputError(f"intrinsics: focal lengths must be positive, got fx={self.fx}, fy={self.fy}")
        if not (0.0 <= self.cx < self.width and 0.0 <= self.cy < self.height):
            raise InputError(
                f"intrinsics: principal point ({self.cx}, {self.cy}) lies outside the "
                f"{self.width}x{self.height} image"
            )

    @property
    def camera_matrix(self) -> np.ndarray:
        """(3, 3) float64 — K, mapping camera points to homogeneous pixels."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def horizontal_fov_rad(self) -> float:
        """Horizontal field of view, radians."""
        return math.atan2(self.cx + 0.5, self.fx) + math.atan2(self.width - self.cx - 0.5, self.fx)

    def normalized_grid(self) -> tuple[np.ndarray, np.ndarray]:
        """Normalized image coordinates of every pixel centre.

        Returns
        -------
        x_n, y_n : (H, W) float64
            ``(u - cx) / fx`` and ``(v - cy) / fy``; a pixel's ray is (x_n, y_n, 1).
        """
        u = (np.arange(self.width, dtype=np.float64) - self.cx) / self.fx
        v = (np.arange(self.height, dtype=np.float64) - self.cy) / self.fy
        return np.broadcast_to(u, (self.height, self.width)), np.broadcast_to(v[:, None], (self.height, self.width))

    def normalized_pixels(self) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`normalized_grid` flattened row-major into contiguous arrays, for gathers by flat pixel index.

        Returns
        -------
        x_n, y_n : (H * W,) float64, read-only
            The same values as ``normalized_grid()[k].ravel()``; made once per intrinsics and
            shared, so that a frame does not copy two full images to gather from.
        """
        return _normalized_pixels(self)

    def backproject(self, depth_m: np.ndarray, stride: int = 1) -> np.ndarray:
        """Camera-frame points of a depth image.

        Parameters
        ----------
        depth_m : (H, W) float
            Depth (z) in metres; 0 = missing.
        stride : int
            Only every ``stride``-th pixel in each direction (``[::stride, ::stride]``).

        Returns
        -------
        points_c : (H', W', 3) float64
            Points in the camera frame, metres; zero where depth is missing.
        """
        if depth_m.shape != (self.height, self.width):
            raise InputError(f"depth_m: expected {(self.height, self.width)}, got {depth_m.shape}")
        x_n, y_n = (grid[::stride, ::stride] for grid in self.normalized_grid())
        depth_m = depth_m[::stride, ::stride]
        points_c = np.empty((*depth_m.shape, 3))
        np.multiply(x_n, depth_m, out=points_c[..., 0])  # in float64, as x_n * depth_m.astype(float64)
        np.multiply(y_n, depth_m, out=points_c[..., 1])
        points_c[..., 2] = depth_m
        return points_c

    def backproject_pixels(self, depth_m: np.ndarray, pixels: np.ndarray) -> np.ndarray:
        """Camera-frame points of some pixels of a depth image.

        Parameters
        ----------
        depth_m : (H, W) float
            Depth (z) in metres; 0 = missing.
        pixels : (...) int
            Flat (row-major) pixel indices.

        Returns
        -------
        points_c : (..., 3) float64
            The same values as ``backproject(depth_m).reshape(-1, 3)[pixels]``, without
            back-projecting the whole image.
        """
        if depth_m.shape != (self.height, self.width):
            raise InputError(f"depth_m: expected {(self.height, self.width)}, got {depth_m.shape}")
        x_n, y_n = self.normalized_pixels()
        depth_m = depth_m.reshape(-1)[pixels]
        points_c = np.empty((*depth_m.shape, 3))
        np.multiply(x_n[pixels], depth_m, out=points_c[..., 0])
        np.multiply(y_n[pixels], depth_m, out=points_c[..., 1])
        points_c[..., 2] = depth_m
        return points_c

    def to_dict(self) -> dict:
        """Plain-number form, as in ``camera.json`` (without a depth scale)."""
        return {"width": int(self.width), "height": int(self.height), "fx": float(self.fx),
                "fy": float(self.fy), "cx": float(self.cx), "cy": float(self.cy)}


@functools.lru_cache(maxsize=4)
def _normalized_pixels(intrinsics: CameraIntrinsics) -> tuple[np.ndarray, np.ndarray]:
    x_n, y_n = (np.ascontiguousarray(grid).ravel() for grid in intrinsics.normalized_grid())
    x_n.setflags(write=False)
    y_n.setflags(write=False)
    return x_n, y_n


MIN_SIZE_PX = 2
"""Smallest width and height of a frame: a one-pixel row or column has no surface to triangulate."""


@dataclass(frozen=True)
class RGBDFrame:
    """One registered colour + depth image, validated when built.

    Parameters
    ----------
    rgb : (H, W, 3) uint8
        Colour in RGB channel order.
    depth_m : (H, W) float32
        Depth (z) in metres, finite and >= 0; 0 = missing.
    intrinsics : CameraIntrinsics
        Camera of both images (depth is registered to colour); its size is (W, H).
    timestamp : float
        Seconds, from the source (index / 30 when the source has none).
    index : int
        0-based position of the frame in its source.
    """

    rgb: np.ndarray
    depth_m: np.ndarray
    intrinsics: CameraIntrinsics
    timestamp: float = 0.0
    index: int = 0

    def __post_init__(self) -> None:
        rgb, depth = self.rgb, self.depth_m
        if not isinstance(rgb, np.ndarray) or rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
            raise InputError(f"rgb: expected (H, W, 3) uint8, got {_describe(rgb)}")
        if not isinstance(depth, np.ndarray) or depth.dtype != np.float32 or depth.ndim != 2:
            raise InputError(f"depth_m: expected (H, W) float32, got {_describe(depth)}")
        if rgb.shape[:2] != depth.shape:
            raise InputError(
                f"colour is {rgb.shape[1]}x{rgb.shape[0]} but depth is {depth.shape[1]}x{depth.shape[0]}"
            )
        if min(depth.shape) < MIN_SIZE_PX:
            raise InputError(f"images are {depth.shape[1]}x{depth.shape[0]}: a frame needs at least "
                             f"{MIN_SIZE_PX} pixels each way")
        if not isinstance(self.intrinsics, CameraIntrinsics):
            raise InputError(f"intrinsics: expected CameraIntrinsics, got {type(self.intrinsics).__name__}")
        k = self.intrinsics
        if (k.width, k.height) != (depth.shape[1], depth.shape[0]):
            raise InputError(
                f"intrinsics are for {k.width}x{k.height} but the images are {depth.shape[1]}x{depth.shape[0]}"
            )
        if not np.all(np.isfinite(depth)):
            raise InputError("depth_m: contains NaN or infinite values (use 0 for missing depth)")
        if np.any(depth < 0):
            raise InputError("depth_m: contains negative values")
        if not math.isfinite(self.timestamp):
            raise InputError(f"timestamp: must be finite, got {self.timestamp!r}")
        rgb.setflags(write=False)
        depth.setflags(write=False)

    @property
    def size(self) -> tuple[int, int]:
        """(W, H) in pixels."""
        return self.intrinsics.width, self.intrinsics.height


def _describe(array: object) -> str:
    if isinstance(array, np.ndarray):
        return f"{array.shape} {array.dtype}"
    return type(array).__name__
