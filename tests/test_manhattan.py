"""Sec. II-C: the floor and the Manhattan rotation, on planes laid out by hand."""

import dataclasses

import numpy as np

from frame_parser.config import ManhattanConfig
from frame_parser.frame import CameraIntrinsics
from frame_parser.manhattan import find_manhattan_frame
from frame_parser.planes import Plane, PlaneSet


def _plane(normal_c, offset_m, inliers):
    normal_c = np.asarray(normal_c, np.float64) / np.linalg.norm(normal_c)
    return Plane(normal_c, float(offset_m), np.zeros(3), int(inliers), 0.0)


def curtained_wall_view():
    """A camera 1.4 m above the floor facing a wall 3 m away; on the left, a curtain's folds.

    The folds are six narrow planes, all turned 25 degrees about the vertical
    from the wall: by count they outnumber the wall and the floor that agree
    with the wall's rotation; by pixels the wall is most of the image.
    """
    width, height = 160, 120
    intrinsics = CameraIntrinsics(100.0, 100.0, 79.5, 59.5, width, height)
    u = (np.arange(width) - intrinsics.cx) / intrinsics.fx
    v = (np.arange(height) - intrinsics.cy) / intrinsics.fy
    rays = np.stack([np.broadcast_to(u[None, :], (height, width)), np.broadcast_to(v[:, None], (height, width)),
                     np.ones((height, width))], axis=-1)
    turn = np.radians(25.0)
    planes = [((0.0, -1.0, 0.0), -1.4), ((0.0, 0.0, -1.0), -3.0)]  # floor (y down in the camera), the wall
    planes += [((np.sin(turn), 0.0, -np.cos(turn)), -(2.0 + 0.05 * k)) for k in range(6)]  # the folds
    labels = np.where(np.arange(height)[:, None] >= 80, 0, 1) * np.ones((1, width), np.int32)
    for k in range(6):
        labels[:80, 5 + 8 * k:11 + 8 * k] = 2 + k
    depth_m = np.zeros((height, width), np.float32)
    for k, (normal, offset) in enumerate(planes):
        on = labels == k
        depth_m[on] = offset / (rays[on] @ np.asarray(normal))
    sizes = [int((labels == k).sum()) for k in range(len(planes))]
    plane_set = PlaneSet(tuple(_plane(n, d, s) for (n, d), s in zip(planes, sizes)), labels.astype(np.int32),
                         labels.astype(np.int32), np.arange(len(planes), dtype=np.int32), 0.01)
    return depth_m, intrinsics, plane_set


def test_the_rotation_with_the_most_pixels_wins_over_the_one_with_the_most_planes():
    depth_m, intrinsics, planes = curtained_wall_view()
    config = ManhattanConfig(wall_min_fraction=0.001)
    frame = find_manhattan_frame(depth_m, intrinsics, planes, config)
    assert frame.found and frame.floor_plane == 0
    wall_axis = frame.camera_from_manhattan[:, 0]
    assert abs(wall_axis @ np.array([0.0, 0.0, -1.0])) > 0.999  # the wall's normal is a Manhattan axis
    # The paper's count: seven planes (the six folds and the floor) against two (the wall and the floor).
    by_count = find_manhattan_frame(depth_m, intrinsics, planes, dataclasses.replace(config, rotation_score="count"))
    assert abs(by_count.camera_from_manhattan[:, 0] @ np.array([0.0, 0.0, -1.0])) < 0.95  # the folds' rotation


def test_a_narrow_strip_off_a_wall_axis_is_on_it_and_a_door_leaf_or_a_curtain_fold_is_not():
    from frame_parser.manhattan import AXIS_NONE, _narrow_walls

    # Manhattan = camera axes here. Plane 0: a door's reveal, its points within 1 cm of x = 2 over
    # 0.12 m, its fitted normal 14 degrees off x. Plane 1: a door's leaf turned 14 degrees, its
    # points along it over 0.8 m. Plane 2: a reveal's strip fitted 30 degrees off, its points on
    # x = 3. Plane 3: a curtain's fold, truly 30 degrees off, 0.1 m across, its plane fitting it.
    # Plane 4: a noisy reveal fitted 30 degrees off, its points within 5 cm of x = 4 over 0.3 m.
    h, w = 8, 50
    labels = np.repeat(np.repeat(np.arange(5), 10)[None, :], h, axis=0)
    rng = np.random.default_rng(0)
    points = np.zeros((h, w, 3))
    along = np.linspace(0.0, 1.0, 10)
    points[:, :10, 0] = 2.0 + 0.01 * rng.uniform(-1, 1, (h, 10))
    points[:, :10, 1] = 0.12 * along
    t = np.radians(14.0)
    points[:, 10:20, 0] = 2.0 + 0.8 * along * np.sin(t)
    points[:, 10:20, 1] = 0.8 * along * np.cos(t)
    points[:, 20:30, 0] = 3.0 + 0.005 * rng.uniform(-1, 1, (h, 10))
    points[:, 20:30, 1] = 0.1 * along
    t = np.radians(30.0)
    points[:, 30:40, 0] = 2.5 + 0.1 * along * np.sin(t) + 0.002 * rng.uniform(-1, 1, (h, 10))
    points[:, 30:40, 1] = 0.1 * along * np.cos(t)
    points[:, 40:, 0] = 4.0 + 0.05 * rng.uniform(-1, 1, (h, 10))
    points[:, 40:, 1] = 0.3 * along
    points[..., 2] = np.linspace(-1.0, 1.0, h)[:, None]
    depth = np.ones((h, w))
    normal = lambda deg: np.array([np.cos(np.radians(deg)), -np.sin(np.radians(deg)), 0.0])  # noqa: E731
    along_axes = np.stack([normal(14.0), normal(14.0), normal(30.0), normal(30.0), normal(30.0)])
    offsets = np.array([np.median(points[:, 10 * k:10 * (k + 1)] @ along_axes[k]) for k in range(5)])
    plane_axis = np.full(5, AXIS_NONE, np.int8)
    sin_wall = np.sin(np.radians(10.0))

    def narrow(**settings):
        return _narrow_walls(plane_axis, along_axes, offsets, np.eye(3), points, depth, labels, sin_wall,
                             ManhattanConfig(**settings)).tolist()

    none = AXIS_NONE
    assert narrow() == [0, none, 0, none, 0]  # the defaults: 3 cm within 20 degrees, the closer fit up to 45
    assert narrow(narrow_noise_deg=20.0) == [0, none, none, none, none]  # within 20 degrees only
    # the 3 cm test alone up to 35 degrees takes the fold and drops the noisy reveal
    assert narrow(narrow_align_deg=35.0, narrow_noise_deg=35.0) == [0, none, 0, 0, none]
    assert narrow(narrow_align_deg=8.0, narrow_noise_deg=8.0) == [none] * 5  # none lies within 8 degrees
