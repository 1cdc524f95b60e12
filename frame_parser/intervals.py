"""Sec. II-E — dividing the horizontal field of view into intervals.

After rectifying tilt and roll with ``camera_from_manhattan``, vertical lines
in the scene (corners, the ends of walls, occlusion boundaries) become lines
of constant *horizontal angle*. Candidate end points are the extents of the
wall segments and the intersections of every pair of perpendicular walls
(possible corners); ours besides, the extents of each wall's lower part,
which end at a doorway even where the lintel above it was seen. Their horizontal angles, sorted, cut the field of view
into intervals; extra end points are harmless, since the labelling of
Sec. II-F merges neighbours with the same wall.

Angles: a horizontal direction d (Manhattan xy) has angle
theta = atan2(d . right, d . forward), forward and right being the camera's
z and x axes projected onto the floor; theta grows to the right of the image.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from frame_parser.config import IntervalsConfig
from frame_parser.frame import CameraIntrinsics
from frame_parser.manhattan import ManhattanFrame
from frame_parser.walls import WallSet


@dataclass(frozen=True)
class Intervals:
    """Result of Sec. II-E.

    Attributes
    ----------
    edges_rad : (n + 1,) float64
        Sorted end points; interval i is [edges_rad[i], edges_rad[i + 1]).
    forward_m, right_m : (2,) float64
        Unit horizontal directions of angle 0 and +pi/2, Manhattan xy.
    fov_rad : (float, float)
        Horizontal angles spanned by the image's pixels.
    """

    edges_rad: np.ndarray
    forward_m: np.ndarray
    right_m: np.ndarray
    fov_rad: tuple[float, float]

    @property
    def n_intervals(self) -> int:
        return int(len(self.edges_rad) - 1)

    def direction(self, theta_rad: np.ndarray) -> np.ndarray:
        """(..., 2) unit horizontal directions of angles ``theta_rad``."""
        theta = np.asarray(theta_rad, np.float64)[..., None]
        return np.cos(theta) * self.forward_m + np.sin(theta) * self.right_m

    def angle(self, xy_m: np.ndarray) -> np.ndarray:
        """Horizontal angles of directions or points ``xy_m`` (..., 2)."""
        xy = np.asarray(xy_m, np.float64)
        return np.arctan2(xy @ self.right_m, xy @ self.forward_m)


def horizontal_axes(camera_from_manhattan: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Forward and right: the camera's z and x axes projected onto the Manhattan xy plane."""
    forward = camera_from_manhattan.T @ np.array([0.0, 0.0, 1.0])
    forward = forward[:2] / np.linalg.norm(forward[:2])
    right = np.array([forward[1], -forward[0]])  # clockwise from forward, seen from above
    camera_x = (camera_from_manhattan.T @ np.array([1.0, 0.0, 0.0]))[:2]
    if camera_x @ right < 0:  # a mirrored Manhattan frame (x, y swapped): keep theta growing with u
        right = -right
    return forward, right


def pixel_rays(intrinsics: CameraIntrinsics, camera_from_manhattan: np.ndarray, stride: int = 1,
               dtype=np.float64) -> np.ndarray:
    """(H', W', 3) ray of every ``stride``-th pixel (z = 1 in the camera), Manhattan frame.

    The array is stored component by component: each ``[..., k]`` is one contiguous (H', W')
    image (the consumers work per component), and ``reshape(-1, 3)`` needs no copy.
    """
    x_n, y_n = intrinsics.normalized_grid()
    u, v = x_n[0, ::stride].astype(dtype), y_n[::stride, 0].astype(dtype)
    rotation = camera_from_manhattan.astype(dtype)
    rays_m = np.empty((3, len(v), len(u)), dtype)
    for k in range(3):  # (x_n, y_n, 1) @ R, separable in the row and the column
        np.add((u * rotation[0, k])[None, :], (v * rotation[1, k] + rotation[2, k])[:, None], out=rays_m[k])
    return rays_m.transpose(1, 2, 0)


def ray_angles(rays_m: np.ndarray, forward: np.ndarray, right: np.ndarray) -> np.ndarray:
    """(...) horizontal angle of rays (..., 3) in the Manhattan frame, radians."""
    return np.arctan2(rays_m[..., 0] * right[0] + rays_m[..., 1] * right[1],
                      rays_m[..., 0] * forward[0] + rays_m[..., 1] * forward[1])


def pixel_angles(intrinsics: CameraIntrinsics, camera_from_manhattan: np.ndarray, forward: np.ndarray,
                 right: np.ndarray, stride: int = 1) -> np.ndarray:
    """(H', W') horizontal angle of every ``stride``-th pixel's ray, radians."""
    return ray_angles(pixel_rays(intrinsics, camera_from_manhattan, stride), forward, right)


def field_of_view(intrinsics: CameraIntrinsics, camera_from_manhattan: np.ndarray, forward: np.ndarray,
                  right: np.ndarray) -> tuple[float, float]:
    """(lo, hi) horizontal angles the image spans, radians.

    The angle grows with the column in every row, so its extremes lie on the
    image border; only the border's rays are cast.
    """
    x_n, y_n = intrinsics.normalized_grid()
    border = np.concatenate([np.stack([x_n[:, 0], y_n[:, 0]], 1), np.stack([x_n[:, -1], y_n[:, -1]], 1),
                             np.stack([x_n[0], y_n[0]], 1), np.stack([x_n[-1], y_n[-1]], 1)])
    rays_m = np.concatenate([border, np.ones((len(border), 1))], axis=1) @ camera_from_manhattan
    theta = ray_angles(rays_m, forward, right)
    return float(theta.min()), float(theta.max())


def divide_field_of_view(intrinsics: CameraIntrinsics, frame: ManhattanFrame, walls: WallSet,
                         config: IntervalsConfig) -> Intervals:
    """End points from wall segments and perpendicular-wall intersections, sorted (Sec. II-E);
    also where a reveal hypothesis ends (``Wall.side_end_m``; ours)."""
    forward, right = horizontal_axes(frame.camera_from_manhattan)
    lo, hi = field_of_view(intrinsics, frame.camera_from_manhattan, forward, right)
    def on_line(axis: int, position_m: float, along_m: float) -> np.ndarray:
        point = np.zeros(2)
        point[axis], point[1 - axis] = position_m, along_m
        return point

    points = []
    for wall in walls.walls:
        for s0, s1 in wall.segments_m + wall.low_segments_m:
            points += [on_line(wall.axis, wall.position_m, s0), on_line(wall.axis, wall.position_m, s1)]
        if wall.side_end_m is not None:  # where a reveal ends (ours)
            points.append(on_line(wall.axis, wall.position_m, wall.side_end_m))
    if config.furniture_ends:
        for face in walls.furniture:  # where the wall behind furniture may give way to another (ours)
            points += [on_line(face.axis, face.position_m, s) for s in face.extent_m]
    x_walls = [w for w in walls.walls if w.axis == 0]
    y_walls = [w for w in walls.walls if w.axis == 1]
    for a in x_walls:
        for b in y_walls:
            points.append(np.array([a.position_m, b.position_m]))
    angles = [lo, hi]
    if points:
        pts = np.array(points)
        ahead = pts @ forward > 1e-6
        a = np.arctan2(pts[ahead] @ right, pts[ahead] @ forward)
        angles += a[(a > lo) & (a < hi)].tolist()
    edges = np.unique(np.array(angles))
    minimum = np.radians(config.min_width_deg)
    kept = [edges[0]]
    for value in edges[1:-1]:
        if value - kept[-1] >= minimum and hi - value >= minimum:
            kept.append(value)
    kept.append(edges[-1])
    return Intervals(np.array(kept), forward, right, (lo, hi))
