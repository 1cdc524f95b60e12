"""Sec. II-C — the floor, gravity and the dominant rectilinear structure.

The image's vertical axis is assumed roughly along gravity. The floor is a
large plane near the bottom of the image whose normal is roughly the image's
up direction and under which (almost) no other point lies; its normal is the
up direction, against gravity. Every extended plane perpendicular to gravity
is a candidate wall and defines a rotation ``camera_from_manhattan`` =
[x y z] with z up, x along the wall's normal and y = z x x; the rotation that
the most other planes align with wins (the paper's count,
``rotation_score = "count"``), or, by default, the one whose aligned planes
hold the most pixels (ours: a curtain's folds are many small parallel
planes, and by count they outvote the wall they hang in front of: on the
ICL living room one keyframe's walls turned 32 degrees, and the mapped
trajectory's ATE rose from 1.5 to 3.9 cm). Finally four *backdrop* walls, an
axis-aligned box around every measured point, give every pixel a default
explanation.

Frames: the Manhattan frame is centred on the camera, z up (against
gravity), x and y along the walls; ``points_m = camera_from_manhattan.T @ points_c``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from frame_parser.config import ManhattanConfig
from frame_parser.frame import CameraIntrinsics
from frame_parser.planes import PlaneSet

AXIS_NONE, AXIS_X, AXIS_Y, AXIS_Z = -1, 0, 1, 2


@dataclass(frozen=True)
class ManhattanFrame:
    """Result of Sec. II-C.

    Attributes
    ----------
    found : bool
        False when no floor or no wall was recovered; ``reason`` says which.
    reason : str
    floor_plane : int
        Index of the floor in the PlaneSet, -1 if none.
    up_c : (3,) float64
        Unit up direction (against gravity), camera frame: the floor's normal.
    camera_from_manhattan : (3, 3) float64
        Columns: the Manhattan x, y, z axes in the camera frame.
    camera_height_m : float
        Camera above the floor, m.
    ceiling_plane : int
        Index of the ceiling plane, -1 if none was seen.
    ceiling_height_m : float or None
        Floor to ceiling, m.
    plane_axis : (P,) int8
        Per plane: 0 / 1 aligned with Manhattan x / y (a wall orientation), 2 with z (horizontal), -1 none.
    wall_candidates : tuple of int
        Plane indices that were tried as the defining wall.
    backdrop_m : (4,) float64
        x_min, x_max, y_min, y_max of the box around all points, Manhattan frame, m.
    """

    found: bool
    reason: str
    floor_plane: int
    up_c: np.ndarray
    camera_from_manhattan: np.ndarray
    camera_height_m: float
    ceiling_plane: int
    ceiling_height_m: float | None
    plane_axis: np.ndarray
    wall_candidates: tuple[int, ...]
    backdrop_m: np.ndarray

    @property
    def gravity_c(self) -> np.ndarray:
        """(3,) unit gravity direction (down), camera frame."""
        return -self.up_c


def _not_found(reason: str, n_planes: int, up_c=None, floor=-1, height=0.0) -> ManhattanFrame:
    up = np.array([0.0, -1.0, 0.0]) if up_c is None else up_c
    return ManhattanFrame(False, reason, floor, up, np.eye(3), height, -1, None, np.full(n_planes, AXIS_NONE, np.int8),
                          (), np.zeros(4))


def find_manhattan_frame(depth_m: np.ndarray, intrinsics: CameraIntrinsics, planes: PlaneSet,
                         config: ManhattanConfig, points_c: np.ndarray | None = None) -> ManhattanFrame:
    """Floor, gravity, camera_from_manhattan and the backdrop of one frame (Sec. II-C).

    Parameters
    ----------
    depth_m : (H, W) float32
    intrinsics : CameraIntrinsics
    planes : PlaneSet
        Extended planes of Sec. II-B.
    config : ManhattanConfig
    points_c : (H, W, 3) float, optional
        The back-projected depth (if not given, every 2nd pixel's is computed).
    """
    n_planes = len(planes.planes)
    h, w = depth_m.shape
    # Statistics (points under the floor, floor and ceiling heights, the backdrop) use every 2nd pixel.
    points_image_c = intrinsics.backproject(depth_m, stride=2) if points_c is None else points_c[::2, ::2]
    sampled_depth, sampled_labels = depth_m[::2, ::2], planes.labels[::2, ::2]
    points_c = _points_where(points_image_c, sampled_depth, sampled_labels, -1)  # every point with depth
    if len(points_c) > 20000:
        points_c = points_c[:: len(points_c) // 20000 + 1]
    if n_planes == 0 or len(points_c) == 0:
        return _not_found("no planes in the frame", n_planes)

    floor = _find_floor(planes, points_c, h, w, config)
    if floor < 0:
        return _not_found("no floor: no large, roughly horizontal plane below the other points", n_planes)
    up = planes.planes[floor].normal_c
    camera_height = -planes.planes[floor].offset_m

    normals = np.array([p.normal_c for p in planes.planes])
    sizes = np.array([p.inliers for p in planes.planes], np.float64)
    sin_wall = np.sin(np.radians(config.wall_max_tilt_deg))
    candidates = tuple(int(k) for k in np.flatnonzero((np.abs(normals @ up) < sin_wall)
                                                      & (sizes >= config.wall_min_fraction * h * w)))
    if not candidates:
        return _not_found("no wall: no large plane perpendicular to the floor", n_planes, up, floor, camera_height)

    cos_align = np.cos(np.radians(config.align_deg))
    best, best_score = None, (-1, -1.0)
    for k in candidates:
        rotation = rotation_from(up, normals[k])
        aligned = np.max(np.abs(normals @ rotation), axis=1) > cos_align
        count, support = int(aligned.sum()), float(sizes[aligned].sum())
        score = (count, support) if config.rotation_score == "count" else (support, count)
        if score > best_score:
            best, best_score = rotation, score
    rotation = best
    if config.refine_rotation:
        rotation = _refine(rotation, normals, sizes, cos_align)
    # With the refined up direction, the camera height is the median height of the floor's own
    # pixels: extrapolating the floor's fitted plane to the camera amplifies its tilt error.
    up = rotation[:, 2]
    floor_points = _points_where(points_image_c, sampled_depth, sampled_labels, floor)
    camera_height = float(np.median(-(floor_points @ up)))
    along = normals @ rotation  # (P, 3): components along the Manhattan axes
    axis = np.argmax(np.abs(along), axis=1)
    plane_axis = np.where(np.max(np.abs(along), axis=1) > cos_align, axis, AXIS_NONE).astype(np.int8)
    if config.narrow_align_deg > config.align_deg:
        plane_axis = _narrow_walls(plane_axis, along, np.array([p.offset_m for p in planes.planes]), rotation,
                                   points_image_c, sampled_depth, sampled_labels, sin_wall, config)

    ceiling, ceiling_height = -1, None
    for k in np.argsort(-sizes):
        if (plane_axis[k] == AXIS_Z and along[k, 2] < 0 and sizes[k] >= config.ceiling_min_fraction * h * w
                and -planes.planes[k].offset_m > 0.3):
            ceiling_points = _points_where(points_image_c, sampled_depth, sampled_labels, int(k))
            ceiling, ceiling_height = int(k), float(camera_height + np.median(ceiling_points @ up))
            break
    points_m = points_c @ rotation
    backdrop = np.array([points_m[:, 0].min(), points_m[:, 0].max(), points_m[:, 1].min(), points_m[:, 1].max()])
    return ManhattanFrame(True, "", floor, up, rotation, float(camera_height), ceiling, ceiling_height, plane_axis,
                          candidates, backdrop)


def _narrow_walls(plane_axis: np.ndarray, along: np.ndarray, offsets_m: np.ndarray, rotation: np.ndarray,
                  points_image_c: np.ndarray, depth_m: np.ndarray, labels: np.ndarray, sin_wall: float,
                  config: ManhattanConfig) -> np.ndarray:
    """``plane_axis`` with narrow vertical planes off an axis given that axis (ours).

    A door's reveal seen at a slant is a strip a few centimetres across in the image; its
    fitted normal is poorly fixed across the strip and lands 9-37 degrees off the wall axis it
    lies on, beyond ``align_deg``. A vertical plane (within ``sin_wall`` of horizontal, its sine)
    within ``narrow_align_deg`` of a wall axis whose points (``points_image_c`` every 2nd pixel,
    with ``depth_m`` and ``labels`` sampled alike) lie within ``narrow_residual_m`` of the
    axis-aligned plane through their median, in 90 % of them, is on that axis. A door's leaf
    turned as far is wider: its points stray farther. Farther off, up to ``narrow_noise_deg``,
    its points must lie no farther from the axis-aligned plane than from its own fitted plane
    instead (``along`` (P, 3) the normals in the Manhattan frame, ``offsets_m`` (P,) their
    offsets; 90th percentiles): its fitted tilt is noise, not shape -- a curtain's fold is as
    narrow, and its own plane fits it closer; so does a door's leaf."""
    out = plane_axis.copy()
    cos_narrow = np.cos(np.radians(config.narrow_align_deg))
    cos_noise = min(cos_narrow, np.cos(np.radians(config.narrow_noise_deg)))
    for k in np.flatnonzero(plane_axis == AXIS_NONE):
        horizontal = np.abs(along[k, :2])
        a = int(np.argmax(horizontal))
        if abs(along[k, 2]) >= sin_wall or horizontal[a] < cos_noise:
            continue
        points_m = _points_where(points_image_c, depth_m, labels, int(k)) @ rotation
        if len(points_m) < 10:
            continue
        on_axis = np.percentile(np.abs(points_m[:, a] - np.median(points_m[:, a])), 90)
        if horizontal[a] >= cos_narrow:
            if on_axis > config.narrow_residual_m:
                continue
        elif on_axis > np.percentile(np.abs(points_m @ along[k] - offsets_m[k]), 90):
            continue  # its own plane fits it closer: its tilt is its shape
        out[k] = a
    return out


def rotation_from(up_c: np.ndarray, wall_normal_c: np.ndarray) -> np.ndarray:
    """[x y z]: z = up, x = the wall normal made perpendicular to z, y = z x x."""
    z = up_c / np.linalg.norm(up_c)
    x = wall_normal_c - (wall_normal_c @ z) * z
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _find_floor(planes: PlaneSet, points_c: np.ndarray, h: int, w: int, config: ManhattanConfig) -> int:
    """The largest plane that is roughly horizontal, low in the image, and under the points."""
    image_up = np.array([0.0, -1.0, 0.0])
    cos_tilt = np.cos(np.radians(config.floor_max_tilt_deg))
    rows = np.arange(h)
    best, best_size = -1, 0
    for k, plane in enumerate(planes.planes):
        if plane.inliers < config.floor_min_fraction * h * w or plane.normal_c @ image_up < cos_tilt:
            continue
        if -plane.offset_m < config.min_camera_height_m:
            continue
        per_row = np.count_nonzero(planes.labels == k, axis=1)
        mean_row = float(int(per_row @ rows) / max(int(per_row.sum()), 1))
        if mean_row < 0.4 * h:  # near the bottom of the image
            continue
        height_above = points_c @ plane.normal_c - plane.offset_m
        if np.mean(height_above > -config.floor_below_tolerance_m) < config.floor_below_fraction:
            continue
        if plane.inliers > best_size:
            best, best_size = k, plane.inliers
    return best


def _refine(rotation: np.ndarray, normals: np.ndarray, sizes: np.ndarray, cos_align: float) -> np.ndarray:
    """Least-squares rotation taking each aligned plane's normal to its axis (Kabsch), inlier-weighted."""
    along = normals @ rotation
    strength = np.max(np.abs(along), axis=1)
    keep = strength > cos_align
    if keep.sum() < 2:
        return rotation
    axis = np.argmax(np.abs(along[keep]), axis=1)
    targets = np.zeros((keep.sum(), 3))
    targets[np.arange(len(axis)), axis] = np.sign(along[keep][np.arange(len(axis)), axis])
    weights = sizes[keep]
    # Find R minimizing sum w |R^T n - t|^2 : maximize trace(R^T (sum w n t^T)).
    covariance = (normals[keep] * weights[:, None]).T @ targets
    u, _, vt = np.linalg.svd(covariance)
    fix = np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt))])
    refined = u @ fix @ vt
    # Planes of a single axis direction leave a rotation about it free: keep the original there.
    if len(np.unique(axis)) < 2:
        return rotation
    return refined


@numba.njit(cache=True, nogil=True)
def _points_where(points_c, depth_m, labels, label):  # pragma: no cover - compiled
    """(N, 3) the points (H, W, 3) with depth, of plane ``label`` (any if negative), in raster order."""
    h, w = depth_m.shape
    count = 0
    for r in range(h):
        for c in range(w):
            if depth_m[r, c] > 0 and (label < 0 or labels[r, c] == label):
                count += 1
    out = np.empty((count, 3))
    i = 0
    for r in range(h):
        for c in range(w):
            if depth_m[r, c] > 0 and (label < 0 or labels[r, c] == label):
                out[i, 0], out[i, 1], out[i, 2] = points_c[r, c, 0], points_c[r, c, 1], points_c[r, c, 2]
                i += 1
    return out
