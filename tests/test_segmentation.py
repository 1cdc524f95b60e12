"""Sec. II-A segmentation: invariants, edge accuracy, determinism."""

import numpy as np
import pytest

from frame_parser.config import SegmentationConfig
from frame_parser.segmentation import colour_embedding, rasterize, segment, triangulate, triangulation_vertices

CONFIG = SegmentationConfig()
EDGE_TOL_PX = 2


def two_tone(h=120, w=160, split=70):
    rgb = np.zeros((h, w, 3), np.uint8)
    # Canny runs on intensity (Sec. II-A), so the halves differ in brightness, not only in hue.
    rgb[:, :split] = (210, 150, 90)
    rgb[:, split:] = (50, 70, 140)
    rng = np.random.default_rng(0)
    return np.clip(rgb + rng.normal(0, 2, rgb.shape), 0, 255).astype(np.uint8)


def test_every_pixel_in_exactly_one_region():
    seg = segment(two_tone(), CONFIG)
    assert seg.labels.shape == (120, 160) and seg.labels.dtype == np.int32
    assert seg.labels.min() == 0 and seg.labels.max() == seg.n_regions - 1
    assert seg.region_px.sum() == 120 * 160 and np.all(seg.region_px > 0)
    assert len(seg.triangle_region) == len(seg.triangles)


def test_regions_follow_a_colour_edge():
    seg = segment(two_tone(), CONFIG)
    left, right = seg.labels[:, :70 - EDGE_TOL_PX], seg.labels[:, 70 + EDGE_TOL_PX:]
    assert not set(np.unique(left)) & set(np.unique(right))  # no region crosses the edge
    # Flat halves merge into few regions (one each, give or take border slivers).
    big = seg.region_px[seg.region_px > 500]
    assert len(big) == 2 and big.sum() > 0.95 * seg.labels.size


def test_uniform_image_is_one_region():
    rgb = np.full((96, 128, 3), 128, np.uint8)
    assert segment(rgb, CONFIG).n_regions == 1


def test_triangulation_covers_the_image_without_overlap():
    seg = segment(two_tone(), CONFIG)
    a, b, c = (seg.vertices_px[seg.triangles[:, k]] for k in range(3))
    area = 0.5 * np.abs((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))
    assert area.sum() == pytest.approx((160 - 1) * (120 - 1), rel=1e-6)


def test_each_pixel_belongs_to_the_last_triangle_that_holds_its_centre():
    rng = np.random.default_rng(4)
    w, h = 40, 30
    inner = np.stack([rng.integers(1, w - 1, 60), rng.integers(1, h - 1, 60)], axis=1)
    border = [(0, 0), (w - 1, 0), (0, h - 1), (w - 1, h - 1), (17, 0), (0, 11), (w - 1, 20), (25, h - 1)]
    vertices = np.unique(np.concatenate([inner, border]), axis=0).astype(np.float64)
    triangles = triangulate(vertices, (w, h))
    image = rasterize(vertices, triangles, (w, h))
    v, u = np.mgrid[0:h, 0:w]
    expected = np.full((h, w), -1)
    for k, (a, b, c) in enumerate(vertices[triangles]):
        sides = [(q[0] - p[0]) * (v - p[1]) - (q[1] - p[1]) * (u - p[0]) for p, q in ((a, b), (b, c), (c, a))]
        inside = np.all([s >= 0 for s in sides], axis=0) | np.all([s <= 0 for s in sides], axis=0)
        expected[inside] = k
    assert expected.min() >= 0  # the triangulation covers every pixel centre
    np.testing.assert_array_equal(image, expected)


def test_vertices_include_border_corners_and_edgels():
    edges = np.zeros((60, 80), bool)
    edges[30, 10:70] = True
    vertices = triangulation_vertices(edges, CONFIG)
    for corner in ((0, 0), (79, 0), (0, 59), (79, 59)):
        assert any(np.all(vertices == corner, axis=1))
    on_edge = vertices[(vertices[:, 1] == 30) & (vertices[:, 0] >= 10) & (vertices[:, 0] < 70)]
    assert len(on_edge) >= 60 // CONFIG.edgel_spacing_px
    triangles = triangulate(vertices, (80, 60))
    assert triangles.min() >= 0 and triangles.max() < len(vertices)


def test_hue_wraps_in_the_colour_embedding():
    reds = np.array([[[255, 0, 10], [255, 10, 0]]], np.uint8)  # hue just below and above 0
    embedded = colour_embedding(reds)
    assert np.linalg.norm(embedded[0, 0] - embedded[0, 1]) < 0.1


def test_segmentation_is_deterministic():
    rgb = two_tone()
    np.testing.assert_array_equal(segment(rgb, CONFIG).labels, segment(rgb, CONFIG).labels)


def test_components_match_scipy_numbering_on_random_graphs():
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from frame_parser.segmentation import _components

    rng = np.random.default_rng(3)
    for _ in range(200):
        n = int(rng.integers(1, 60))
        m = int(rng.integers(0, 2 * n))
        a, b = rng.integers(0, n, m), rng.integers(0, n, m)
        count, component = _components(n, a, b)
        expected_count, expected = connected_components(coo_matrix((np.ones(m), (a, b)), shape=(n, n)), directed=False)
        assert count == expected_count and np.array_equal(component, expected)
