"""Sec. II-B planes in disparity space: model algebra, RANSAC, and planes of a rendered room."""

import numpy as np
import pytest

from frame_parser.config import PlanesConfig, SegmentationConfig, SensorConfig
from frame_parser.frame import CameraIntrinsics
from frame_parser.planes import extract_planes, fit_affine, fit_affine_groups, plane_from_model, ransac_affine
from frame_parser.segmentation import segment
from tests.conftest import synthetic_source
ANGLE_TOL_DEG = 2.0
OFFSET_TOL_M = 0.03


def test_plane_from_model_round_trip():
    normal = np.array([0.2, -0.3, -0.9])
    normal /= np.linalg.norm(normal)
    offset = -2.5  # camera on the normal's side
    model = normal / offset  # n . X = d  =>  w = n . (u, v, 1) / d
    n, d = plane_from_model(model)
    np.testing.assert_allclose(n, normal, atol=1e-12)
    assert d == pytest.approx(offset)
    # Points on the plane satisfy the affine disparity model.
    rng = np.random.default_rng(0)
    u, v = rng.uniform(-0.5, 0.5, (2, 100))
    z = offset / (normal @ np.stack([u, v, np.ones(100)]))
    np.testing.assert_allclose(model @ np.stack([u, v, np.ones(100)]), 1 / z, atol=1e-12)


def test_ransac_finds_the_plane_among_outliers_and_every_inlier_is_in_band():
    rng = np.random.default_rng(1)
    u, v = rng.uniform(-0.5, 0.5, (2, 2000))
    truth = np.array([0.05, -0.1, 0.4])
    w = truth @ np.stack([u, v, np.ones_like(u)]) + rng.normal(0, 1e-3, u.shape)
    w[:600] = rng.uniform(0.1, 1.0, 600)  # 30 % outliers
    model, inliers = ransac_affine(u, v, w, 0.004, 24, rng)
    np.testing.assert_allclose(model, truth, atol=2e-3)
    assert inliers[600:].mean() > 0.95 and inliers[:600].mean() < 0.1
    assert np.all(np.abs(model @ np.stack([u, v, np.ones_like(u)]) - w)[inliers] < 0.004)
    np.testing.assert_allclose(fit_affine(u[600:], v[600:], w[600:]), truth, atol=2e-3)


def test_the_fits_of_all_groups_at_once_are_each_groups_least_squares():
    rng = np.random.default_rng(5)
    n, n_groups = 3000, 7
    group = rng.integers(0, n_groups - 1, n)  # the last group stays empty
    u, v = rng.uniform(-0.6, 0.6, (2, n))
    truth = rng.normal(0, 0.3, (n_groups, 3))
    w = np.einsum("nk,nk->n", truth[group], np.stack([u, v, np.ones(n)], axis=1)) + rng.normal(0, 1e-3, n)
    keep = rng.random(n) < 0.7
    models, ok = fit_affine_groups(group, u, v, w, n_groups, keep)
    assert ok.tolist() == [True] * (n_groups - 1) + [False]
    for g in range(n_groups - 1):
        mine = (group == g) & keep
        expected, *_ = np.linalg.lstsq(np.stack([u[mine], v[mine], np.ones(mine.sum())], axis=1), w[mine], rcond=None)
        np.testing.assert_allclose(models[g], expected, rtol=1e-9, atol=1e-12)


@pytest.fixture(scope="module")
def room_view():
    return synthetic_source("two_rooms.toml", frames=3, seed=2), 1


def gt_planes_c(source, index):
    """The building's wall planes and the floor in the camera frame: (normal toward camera, offset)."""
    pose = source.ground_truth_pose(index)
    rotation, translation = pose[:3, :3], pose[:3, 3]
    world = [(np.array([*p["normal_2d"], 0.0]), p["offset"]) for p in source.building.planes]
    world.append((np.array([0.0, 0.0, 1.0]), 0.0))
    # n_w . (R x_c + t) = d_w  =>  (R^T n_w) . x_c = d_w - n_w . t
    return [(rotation.T @ n_w, d_w - n_w @ translation) for n_w, d_w in world]


def test_large_planes_of_a_rendered_room_match_its_walls_and_floor(room_view):
    source, index = room_view
    frame = source[index]
    seg = segment(frame.rgb, SegmentationConfig())
    planes = extract_planes(frame.depth_m, frame.intrinsics, seg, PlanesConfig(), SensorConfig())
    truth = gt_planes_c(source, index)
    large = [p for p in planes.planes if p.inliers > 0.05 * frame.depth_m.size]
    assert len(large) >= 2
    for plane in large:
        best = min(truth, key=lambda t: np.degrees(np.arccos(np.clip(plane.normal_c @ t[0], -1, 1)))
                   + 100 * abs(plane.offset_m - t[1]))
        angle = np.degrees(np.arccos(np.clip(plane.normal_c @ best[0], -1, 1)))
        assert angle < ANGLE_TOL_DEG and abs(plane.offset_m - best[1]) < OFFSET_TOL_M
    # Planes are disjoint, and each plane's pixels fit its model within a few noise sigmas.
    u, v = frame.intrinsics.normalized_grid()
    for k, plane in enumerate(planes.planes[:5]):
        mask = planes.mask(k)
        w = 1.0 / frame.depth_m[mask]
        residual = plane.disparity_model @ np.stack([u[mask], v[mask], np.ones(mask.sum())]) - w
        assert np.median(np.abs(residual)) < planes.disparity_band
    assert planes.labels.max() == len(planes.planes) - 1


def test_normals_point_toward_the_camera(room_view):
    source, index = room_view
    frame = source[index]
    planes = extract_planes(frame.depth_m, frame.intrinsics, segment(frame.rgb, SegmentationConfig()),
                            PlanesConfig(), SensorConfig())
    for plane in planes.planes:
        assert plane.offset_m < 0
        assert abs(np.linalg.norm(plane.normal_c) - 1) < 1e-9


def test_no_depth_gives_no_planes():
    k = CameraIntrinsics(100.0, 100.0, 79.5, 59.5, 160, 120)
    rgb = np.full((120, 160, 3), 100, np.uint8)
    planes = extract_planes(np.zeros((120, 160), np.float32), k, segment(rgb, SegmentationConfig()),
                            PlanesConfig(), SensorConfig())
    assert planes.planes == () and np.all(planes.labels == -1)
