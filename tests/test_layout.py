"""Sec. II-C..F: the DP is exact, and the pipeline recovers a rendered room's layout."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from frame_parser.config import ParserConfig
from frame_parser.frame import CameraIntrinsics, RGBDFrame
from frame_parser.layout import solve_chain
from frame_parser.manhattan import rotation_from
from frame_parser.pipeline import parse_frame
from tests.conftest import synthetic_source

UP_TOL_DEG = 1.0
HEIGHT_TOL_M = 0.03


def brute_force(costs, transitions):
    n_i, n_w = costs.shape
    best = (np.inf, None)
    for labels in itertools.product(range(n_w), repeat=n_i):
        total = costs[0, labels[0]] + sum(costs[i, labels[i]] + transitions[i, labels[i], labels[i - 1]]
                                          for i in range(1, n_i))
        best = min(best, (total, labels), key=lambda x: x[0])
    return best


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 5), st.integers(1, 4), st.integers(0, 10_000))
def test_dynamic_programming_equals_brute_force(n_i, n_w, seed):
    rng = np.random.default_rng(seed)
    costs = rng.random((n_i, n_w))
    costs[rng.random((n_i, n_w)) < 0.15] = np.inf
    costs[:, 0] = np.where(np.isinf(costs[:, 0]), 0.5, costs[:, 0])  # keep one legal label everywhere
    transitions = np.where(rng.random((n_i, n_w, n_w)) < 0.5, 0.0, 0.03)
    transitions[:, np.arange(n_w), np.arange(n_w)] = 0.0
    labels, total = solve_chain(costs, transitions)
    expected_total, _ = brute_force(costs, transitions)
    assert total == pytest.approx(expected_total)
    recomputed = costs[0, labels[0]] + sum(costs[i, labels[i]] + transitions[i, labels[i], labels[i - 1]]
                                           for i in range(1, n_i))
    assert recomputed == pytest.approx(total)


def test_rotation_from_is_proper_and_aligned():
    up = np.array([0.05, -0.99, 0.1])
    up /= np.linalg.norm(up)
    wall = np.array([0.9, 0.1, -0.4])
    rotation = rotation_from(up, wall)
    np.testing.assert_allclose(rotation.T @ rotation, np.eye(3), atol=1e-12)
    assert np.linalg.det(rotation) == pytest.approx(1.0)
    np.testing.assert_allclose(rotation[:, 2], up)


@pytest.fixture(scope="module")
def parsed_views():
    source = synthetic_source("two_rooms.toml", frames=4, seed=7)
    config = source.config
    return source, [parse_frame(source[i], config.parser, config.sensor) for i in range(len(source))]


def test_gravity_and_camera_height_of_rendered_views(parsed_views):
    source, parses = parsed_views
    for index, parse in enumerate(parses):
        assert parse.ok, parse.reason
        pose = source.ground_truth_pose(index)
        up_truth = pose[:3, :3].T @ np.array([0.0, 0.0, 1.0])
        angle = np.degrees(np.arccos(np.clip(parse.manhattan.up_c @ up_truth, -1, 1)))
        assert angle < UP_TOL_DEG
        assert abs(parse.manhattan.camera_height_m - pose[2, 3]) < HEIGHT_TOL_M
        rotation = parse.manhattan.camera_from_manhattan
        np.testing.assert_allclose(rotation.T @ rotation, np.eye(3), atol=1e-9)


def test_layout_covers_the_image_and_timings_are_recorded(parsed_views):
    _, parses = parsed_views
    for parse in parses:
        labels = parse.layout_labels
        assert labels.dtype == np.uint16 and labels.shape == (480, 640)
        assert (labels > 0).mean() > 0.99  # every ray meets the 2.5D model
        walls = np.unique(labels[labels >= 10]) - 10
        assert set(walls.tolist()) <= set(range(len(parse.walls.walls)))
        assert np.all(parse.layout_depth_m[labels > 0] > 0)
        assert set(parse.timings_ms) >= {"segmentation", "planes", "manhattan", "walls", "intervals", "layout", "total"}
        edges = parse.intervals.edges_rad
        assert np.all(np.diff(edges) > 0)
        spans = parse.layout.spans
        assert spans[0][0] == pytest.approx(edges[0]) and spans[-1][1] == pytest.approx(edges[-1])


def test_the_rendered_layout_is_the_2p5d_model_pixel_by_pixel(parsed_views):
    """Each labelled pixel's ray, at the rendered depth, lies on what its label says (render_layout)."""
    _, parses = parsed_views
    rng = np.random.default_rng(3)
    for parse in parses:
        manhattan, layout = parse.manhattan, parse.layout
        labels, depth = parse.layout_labels, parse.layout_depth_m
        rows, cols = rng.integers(0, 480, 4000), rng.integers(0, 640, 4000)
        x_n, y_n = parse.frame.intrinsics.normalized_grid()
        rays_m = np.stack([x_n[rows, cols], y_n[rows, cols], np.ones(len(rows))], axis=1) @ manhattan.camera_from_manhattan
        points_m = rays_m * depth[rows, cols, None]
        height = manhattan.camera_height_m + points_m[:, 2]
        label = labels[rows, cols].astype(int)
        floor, ceiling, wall = label == 1, label == 2, label >= 10
        assert floor.any() and wall.any()
        np.testing.assert_allclose(height[floor], 0.0, atol=1e-4)
        np.testing.assert_allclose(height[ceiling], layout.ceiling_height_m, atol=1e-4)
        theta = parse.intervals.angle(rays_m[:, :2])
        starts = np.array([s[0] for s in layout.spans])
        span = np.clip(np.searchsorted(starts, theta, side="right") - 1, 0, len(starts) - 1)
        near_a_start = np.min(np.abs(theta[:, None] - starts[None, 1:]), axis=1, initial=np.inf) < 1e-3
        for k in np.flatnonzero(wall):
            piece = parse.walls.walls[label[k] - 10]
            assert points_m[k, piece.axis] == pytest.approx(piece.position_m, abs=1e-4 * float(depth[rows[k], cols[k]]))
            assert -1e-4 <= height[k] <= layout.ceiling_height_m + 1e-4
            shown = layout.spans[span[k]][2]
            # The wall of the ray's span, or an observed one in front of the unobserved wall there
            # (show_walls_in_front: a lintel over a doorway).
            in_front = (parse.walls.walls[shown].backdrop and not piece.backdrop
                        and parse.walls.labels[rows[k], cols[k]] == piece.wall_id)
            assert shown == label[k] - 10 or near_a_start[k] or in_front


def test_a_frame_without_depth_is_a_result_not_a_crash():
    k = CameraIntrinsics(100.0, 100.0, 79.5, 59.5, 160, 120)
    frame = RGBDFrame(np.full((120, 160, 3), 90, np.uint8), np.zeros((120, 160), np.float32), k)
    parse = parse_frame(frame, ParserConfig())
    assert not parse.ok and "no planes" in parse.reason
    assert np.all(parse.layout_labels == 0)


def _two_parallel_walls(near_end_m: float):
    """A near wall y = 2 ending at x = near_end_m and a far wall y = 4 behind it, camera at the origin."""
    from frame_parser.intervals import Intervals
    from frame_parser.walls import Wall, WallSet

    near = Wall(0, 1, 2.0, ((-3.0, near_end_m),), False, (), (0.0, 2.5), 1000)
    far = Wall(1, 1, 4.0, ((0.5, 3.0),), False, (), (0.0, 2.5), 1000)
    forward, right = np.array([0.0, 1.0]), np.array([1.0, 0.0])
    junction = np.arctan2(near_end_m, 2.0)
    edges = np.array([-0.6, junction, 0.6])
    return Intervals(edges, forward, right, (-0.6, 0.6)), WallSet((near, far), np.zeros((1, 1), np.int32))


def test_a_break_where_the_nearer_wall_is_seen_to_end_costs_less():
    from frame_parser.config import LayoutConfig
    from frame_parser.layout import transition_costs

    intervals, walls = _two_parallel_walls(0.2)  # the near wall's segment ends at the junction
    paper = transition_costs(intervals, walls, LayoutConfig(observed_break_weight=1.0))
    ours = transition_costs(intervals, walls, LayoutConfig(observed_break_weight=0.3))
    assert paper[1, 0, 1] == pytest.approx(0.03) and paper[1, 1, 0] == pytest.approx(0.03)
    assert ours[1, 0, 1] == pytest.approx(0.009) and ours[1, 1, 0] == pytest.approx(0.009)
    assert ours[1, 0, 0] == 0.0
    # The far wall's end is no evidence of a break in the near one ('nearer'), but counts for 'either'.
    intervals, walls = _two_parallel_walls(0.9)
    far_end = np.arctan2(0.5, 4.0)
    intervals = type(intervals)(np.array([-0.6, far_end, 0.6]), intervals.forward_m, intervals.right_m, (-0.6, 0.6))
    assert transition_costs(intervals, walls, LayoutConfig())[1, 0, 1] == pytest.approx(0.03)
    assert transition_costs(intervals, walls, LayoutConfig(observed_break_mode="either"))[1, 0, 1] == pytest.approx(0.009)
    with pytest.raises(ValueError, match="observed_break_mode"):
        transition_costs(intervals, walls, LayoutConfig(observed_break_mode="both"))


def test_a_grazing_wall_meets_a_far_one_at_their_corner_by_angle():
    from frame_parser.config import LayoutConfig
    from frame_parser.intervals import Intervals
    from frame_parser.layout import transition_costs
    from frame_parser.walls import Wall, WallSet

    # A wall x = 0.2 beside the camera, running ahead, meets a far wall y = 8 at (0.2, 8): seen at
    # 1.4 degrees from it, where a tenth of a degree moves the side wall's range by ~0.5 m.
    side = Wall(0, 0, 0.2, ((0.5, 2.0),), False, (), (0.0, 2.5), 1000)
    far = Wall(1, 1, 8.0, ((-2.0, 0.0),), False, (), (0.0, 2.5), 1000)
    forward, right = np.array([0.0, 1.0]), np.array([1.0, 0.0])
    corner = np.arctan2(0.2, 8.0)
    edges = np.array([-0.6, corner - np.radians(0.2), 0.6])  # the junction where merging left it
    intervals, walls = Intervals(edges, forward, right, (-0.6, 0.6)), WallSet((side, far), np.zeros((1, 1), np.int32))
    assert transition_costs(intervals, walls, LayoutConfig(meet_tolerance_deg=0.0))[1, 0, 1] == pytest.approx(0.03)
    ours = transition_costs(intervals, walls, LayoutConfig(meet_tolerance_deg=0.6))
    assert ours[1, 0, 1] == 0.0 and ours[1, 1, 0] == 0.0
    # Far from the corner, or parallel walls: no meeting.
    away = Intervals(np.array([-0.6, corner - np.radians(2.0), 0.6]), forward, right, (-0.6, 0.6))
    assert transition_costs(away, walls, LayoutConfig(meet_tolerance_deg=0.6))[1, 0, 1] == pytest.approx(0.03)
    intervals, walls = _two_parallel_walls(0.2)
    assert transition_costs(intervals, walls, LayoutConfig(meet_tolerance_deg=5.0))[1, 0, 1] > 0


def test_where_the_sensor_stops_reading_a_wall_near_the_camera_it_is_not_seen_to_end():
    from frame_parser.config import LayoutConfig, SensorConfig
    from frame_parser.intervals import Intervals
    from frame_parser.layout import transition_costs
    from frame_parser.walls import Wall, WallSet

    # A wall y = 0.3 beside the camera, read from x = 0.55 on (nearer than the 0.5 m minimum range
    # plus a margin: nothing), a far wall y = 4 behind: the near end is the sensor's, not the wall's.
    sensor = SensorConfig(min_range_m=0.5)
    near = Wall(0, 1, 0.3, ((0.55, 3.0),), False, (), (0.0, 2.5), 1000)
    far = Wall(1, 1, 4.0, ((-3.0, 3.0),), False, (), (0.0, 2.5), 1000)
    forward, right = np.array([0.0, 1.0]), np.array([1.0, 0.0])
    junction = np.arctan2(0.55, 0.3)
    intervals = Intervals(np.array([-0.2, junction, 1.3]), forward, right, (-0.2, 1.3))
    walls = WallSet((near, far), np.zeros((1, 1), np.int32))
    seen = transition_costs(intervals, walls, LayoutConfig(limit_ends_near_m=0.0), sensor=sensor)
    ours = transition_costs(intervals, walls, LayoutConfig(limit_ends_near_m=0.15), sensor=sensor)
    assert seen[1, 1, 0] == pytest.approx(0.009) and ours[1, 1, 0] == pytest.approx(0.03)
    assert transition_costs(intervals, walls, LayoutConfig(limit_ends_near_m=0.15))[1, 1, 0] == pytest.approx(0.009)
    # Farther than that, the end counts.
    far_end = WallSet((Wall(0, 1, 0.3, ((0.9, 3.0),), False, (), (0.0, 2.5), 1000), far), walls.labels)
    at = Intervals(np.array([-0.2, np.arctan2(0.9, 0.3), 1.3]), forward, right, (-0.2, 1.3))
    assert transition_costs(at, far_end, LayoutConfig(limit_ends_near_m=0.15), sensor=sensor)[1, 1, 0] == pytest.approx(0.009)


def test_a_backdrop_face_beside_an_observed_wall_near_the_camera_is_that_wall():
    from frame_parser.walls import Wall, coincides_with_observed

    beside = [Wall(0, 0, 0.21, ((0.5, 1.0),), False, (), (0.0, 2.5), 1000)]
    assert not coincides_with_observed(0, 0.31, beside, 0.04)  # 4 % of 0.31 m: 1 cm
    assert coincides_with_observed(0, 0.31, beside, 0.04, 0.15)
    assert not coincides_with_observed(0, -0.31, beside, 0.04, 0.15)  # the other side of the camera
    assert not coincides_with_observed(1, 0.31, beside, 0.04, 0.15)  # the other axis
    assert coincides_with_observed(0, 4.2, [Wall(0, 0, 4.1, ((0.5, 1.0),), False, (), (0.0, 2.5), 1000)], 0.04, 0.0)


def test_a_wall_seen_in_front_of_another_speaks_against_it_more_than_clutter():
    from frame_parser.config import LayoutConfig
    from frame_parser.layout import pixel_penalties

    t = np.array([[2.0] * 4, [4.0] * 4])  # every pixel's ray meets wall 0 at 2 m, wall 1 at 4 m
    depth = np.array([2.0, 1.0, 4.0, 0.0])  # on wall 0 (a jamb, say); clutter at 1 m; on wall 1; no reading
    best = np.array([0, -1, 1, -1])
    observed = np.where(depth > 0, 1.0 / np.where(depth > 0, depth, 1.0), 0.0)
    ours = pixel_penalties(best, observed, t, 0.01, LayoutConfig(front_weight=0.3, wall_front_weight=0.6))
    # Against wall 1 (behind): the jamb 0.6, the clutter 0.3, its own pixel 0, no reading 0.5.
    np.testing.assert_allclose(ours[1], [0.6, 0.3, 0.0, 0.5])
    # Against wall 0: its own pixel 0, clutter in front 0.3, a pixel seen through it 1.
    np.testing.assert_allclose(ours[0], [0.0, 0.3, 1.0, 0.5])
    off = pixel_penalties(best, observed, t, 0.01, LayoutConfig(front_weight=0.3, wall_front_weight=0.3))
    np.testing.assert_allclose(off[1], [0.3, 0.3, 0.0, 0.5])


def test_a_doorway_under_a_lintel_is_a_seen_end_of_its_wall():
    import dataclasses

    from frame_parser.config import LayoutConfig
    from frame_parser.layout import transition_costs

    intervals, walls = _two_parallel_walls(0.2)
    near, far = walls.walls
    # The near wall runs on above a doorway from x = 0.2 to 1.1: its full-height segment does not
    # end at the junction, its lower part does.
    lintel = dataclasses.replace(near, segments_m=((-3.0, 3.0),), low_segments_m=((-3.0, 0.2), (1.1, 3.0)))
    walls = type(walls)((lintel, far), walls.labels)
    assert transition_costs(intervals, walls, LayoutConfig())[1, 0, 1] == pytest.approx(0.009)
    assert transition_costs(intervals, walls, LayoutConfig(observed_break_low=False))[1, 0, 1] == pytest.approx(0.03)


def test_a_wall_filling_the_image_from_top_to_bottom_is_a_wall_however_little_of_it_shows():
    from frame_parser.walls import spans_image_height

    mask = np.zeros((48, 64), bool)
    mask[:, 40:] = True
    assert spans_image_height(mask)
    mask[:10] = False  # leaves the image at the bottom only: a desk front seen from above
    assert not spans_image_height(mask)


def _near_wall_view(distance_m: float, near_m: float = 0.5, pitch_deg: float = 30.0):
    """A camera 1.4 m above the floor, pitched down, facing the wall y = ``distance_m`` (Manhattan
    frame: x right, y forward, z up) that fills the view; depth only where it is ``near_m`` or more."""
    from frame_parser.frame import CameraIntrinsics

    k = CameraIntrinsics(52.5, 52.5, 31.5, 23.5, 64, 48)
    t = np.radians(pitch_deg)
    # camera axes (x right, y down, z forward) in the Manhattan frame, as columns of manhattan_from_camera
    manhattan_from_camera = np.array([[1.0, 0.0, 0.0], [0.0, -np.sin(t), np.cos(t)], [0.0, -np.cos(t), -np.sin(t)]])
    camera_from_manhattan = manhattan_from_camera.T
    x_n, y_n = k.normalized_grid()
    rays_m = np.stack([x_n, y_n, np.ones_like(x_n)], -1) @ camera_from_manhattan
    depth = distance_m / rays_m[..., 1]
    above_floor = depth * rays_m[..., 2] > -1.4
    depth_m = np.where((depth >= near_m) & above_floor, depth, 0.0).astype(np.float32)
    return k, camera_from_manhattan, depth_m


def test_a_wall_too_near_to_read_above_its_seen_part_goes_on_to_the_image_top():
    from frame_parser.walls import unseen_near_top

    k, rotation, depth_m = _near_wall_view(0.45)
    mask = depth_m > 0
    assert mask.any() and not mask[:3].any()  # the sensor reads only its lower part
    found = unseen_near_top(mask, depth_m, k, rotation, 1, 0.45, near_m=0.5)
    assert found is not None
    height_m, spans = found
    assert spans  # from the image's bottom rows, and on to its top
    x_n, y_n = k.normalized_grid()
    top_rays = np.stack([x_n[0], y_n[0], np.ones(64)], -1) @ rotation
    assert height_m == pytest.approx(float(np.max(0.45 / top_rays[:, 1] * top_rays[:, 2])))
    # A sensor that reads from 0.3 m would have seen the wall above: the empty rows are not it.
    assert unseen_near_top(mask, depth_m, k, rotation, 1, 0.45, near_m=0.3) is None
    # Readings above its top (something farther, over a cabinet): not a wall going on unseen.
    over = depth_m.copy()
    over[~mask] = 3.0
    assert unseen_near_top(mask, over, k, rotation, 1, 0.45, near_m=0.5) is None


def _room_view(pitch_deg: float = 20.0):
    """A camera 1.4 m above the floor, pitched down, facing the wall y = 3 across a floor (Manhattan
    frame: x right, y forward, z up); the (64, 48) depth of both."""
    k = CameraIntrinsics(52.5, 52.5, 31.5, 23.5, 64, 48)
    t = np.radians(pitch_deg)
    camera_from_manhattan = np.array([[1.0, 0.0, 0.0], [0.0, -np.sin(t), np.cos(t)], [0.0, -np.cos(t), -np.sin(t)]]).T
    x_n, y_n = k.normalized_grid()
    rays_m = np.stack([x_n, y_n, np.ones_like(x_n)], -1) @ camera_from_manhattan
    to_wall = 3.0 / rays_m[..., 1]
    with np.errstate(divide="ignore"):
        to_floor = np.where(rays_m[..., 2] < 0, 1.4 / -rays_m[..., 2], np.inf)
    return k, camera_from_manhattan, np.minimum(to_wall, to_floor).astype(np.float32)


def test_a_side_of_the_image_without_readings_where_the_floor_would_be_read_gets_a_blind_wall():
    from frame_parser.walls import blind_walls

    k, rotation, depth_m = _room_view()
    depth_m[:, :12] = 0.0  # something nearer than the sensor reads blocks the image's left side
    found = blind_walls(depth_m, k, rotation, 1.4, near_m=0.5, far_m=4.0, min_px=8, missing_share=0.03,
                        all_rows=False)
    assert {axis for axis, _, _ in found} == {0, 1}  # one hypothesis per axis
    x_n, y_n = k.normalized_grid()
    band_m = np.stack([x_n[24, :12], y_n[24, :12], np.ones(12)], -1) @ rotation
    for axis, position, (s0, s1) in found:
        depth = position / band_m[:, axis]
        assert np.all(depth > 0) and np.all(depth <= 0.8 * 0.5 + 1e-9)  # nearer than the sensor reads
        along = depth * band_m[:, 1 - axis]
        assert s0 == pytest.approx(along.min()) and s1 == pytest.approx(along.max())
    # Pitched down, the band's columns sweep other angles at the image's top and bottom: with
    # all_rows (the default) its segment spans the rays of the band's every pixel there too.
    spans = {axis: segment for axis, _, segment in found}
    rays_m = np.stack([x_n[:, :12], y_n[:, :12], np.ones((48, 12))], -1).reshape(-1, 3) @ rotation
    for axis, position, (s0, s1) in blind_walls(depth_m, k, rotation, 1.4, 0.5, 4.0, 8, 0.03):
        meets = rays_m[rays_m[:, axis] * np.sign(position) > 0]
        along = position / meets[:, axis] * meets[:, 1 - axis]
        assert s0 <= along.min() + 1e-9 and s1 >= along.max() - 1e-9
        assert s1 - s0 > spans[axis][1] - spans[axis][0] + 0.01  # wider than the middle row's
    # Not blind: too narrow a band, a band with readings, a floor beyond the range (nothing to miss).
    assert blind_walls(depth_m, k, rotation, 1.4, 0.5, 4.0, min_px=20, missing_share=0.03) == []
    speckled = depth_m.copy()
    speckled[::4, :12] = 2.0
    assert blind_walls(speckled, k, rotation, 1.4, 0.5, 4.0, 8, 0.03) == []
    assert blind_walls(depth_m, k, rotation, 1.4, 0.5, 0.6, 8, 0.03) == []
    k2, rotation2, clear = _room_view()
    assert blind_walls(clear, k2, rotation2, 1.4, 0.5, 4.0, 8, 0.03) == []
    # A band between columns with readings (a door's frame passing close by): hypotheses where its
    # rays meet them, nearer than the sensor reads (walls.blind_inner; off: none).
    framed = clear.copy()
    framed[:, 40:52] = 0.0
    inner = blind_walls(framed, k2, rotation2, 1.4, 0.5, 4.0, 8, 0.03)
    assert inner and all(abs(position) <= 0.8 * 0.5 for _, position, _ in inner)
    band_m = np.stack([x_n[:, 40:52].ravel(), y_n[:, 40:52].ravel(), np.ones(48 * 12)], -1) @ rotation2
    for axis, position, (s0, s1) in inner:
        along = position / band_m[:, axis] * band_m[:, 1 - axis]
        assert s0 == pytest.approx(along.min()) and s1 == pytest.approx(along.max())
    assert blind_walls(framed, k2, rotation2, 1.4, 0.5, 4.0, 8, 0.03, inner=False) == []


def test_a_backdrop_face_beside_a_blind_wall_is_that_wall():
    from frame_parser.walls import Wall, _blind_takes_face

    observed = Wall(0, 0, -2.0, ((0.5, 3.0),), False, (), (0.0, 2.5), 1000)
    faces = [Wall(1, 1, 0.41, (), True, (), (0.0, 2.5), 0), Wall(2, 1, 4.6, (), True, (), (0.0, 2.5), 0)]
    walls, position = _blind_takes_face([observed] + faces, 1, 0.38, 0.1)
    assert position == 0.41 and [(w.wall_id, w.position_m) for w in walls] == [(0, -2.0), (1, 4.6)]
    assert _blind_takes_face([observed] + faces, 1, 0.38, 0.0) == ([observed] + faces, 0.38)  # off: both
    assert _blind_takes_face([observed] + faces, 0, 0.38, 0.1)[1] == 0.38  # the other axis
    assert _blind_takes_face([observed] + faces, 1, -0.38, 0.1)[1] == -0.38  # the other side
    assert _blind_takes_face([observed] + faces, 0, -1.95, 0.1)[1] == -1.95  # an observed wall is no face


def test_a_blind_band_is_labelled_with_its_blind_wall_and_only_it(parsed_views):
    import dataclasses

    from frame_parser.config import ParserConfig, WallsConfig

    source, parses = parsed_views
    frame = source[0]
    blanked = dataclasses.replace(frame, depth_m=np.where(np.arange(640)[None, :] < 60, 0.0, frame.depth_m)
                                  .astype(np.float32))
    base = source.config.parser
    on = dataclasses.replace(base, walls=dataclasses.replace(base.walls, blind_border_px=8))
    parse = parse_frame(blanked, on, source.config.sensor)
    blind = [w.wall_id for w in parse.walls.walls if w.blind]
    assert blind and all(parse.walls.walls[j].backdrop for j in blind)  # unobserved: the mapper skips them
    band = parse.layout_labels[:, 5:55]
    shown = np.unique(band[band >= 10]) - 10
    assert set(shown.tolist()) & set(blind)
    assert (np.isin(band, [10 + j for j in blind])).mean() > 0.8
    # Nowhere else: the hypothesis is for its band only.
    rest = parse.layout_labels[:, 120:]  # (the band's edge, a line of constant horizontal angle, slants)
    assert not np.isin(rest, [10 + j for j in blind]).any()
    off = parse_frame(blanked, dataclasses.replace(base, walls=dataclasses.replace(base.walls, blind_border_px=0)),
                      source.config.sensor)
    assert not any(w.blind for w in off.walls.walls)


def _cabinet_scene(width_m: float, back_segments=((-2.0, 0.1), (1.0, 2.5)), top_m: float = 1.9):
    """A cabinet face y = 2.5 from x = 0.2 (``width_m`` wide), its side face x = 0.2 + width, and
    the wall y = 3.0 behind it, camera at the origin (Manhattan frame)."""
    from frame_parser.walls import Wall

    x1 = 0.2 + width_m
    face = Wall(0, 1, 2.5, ((0.2, x1),), False, (), (0.0, top_m), 1000)
    wall = Wall(1, 1, 3.0, tuple(back_segments), False, (), (0.0, 2.4), 5000)
    side = Wall(2, 0, x1, ((2.5, 2.95),), False, (), (0.0, top_m), 300)
    corner = Wall(3, 0, -2.0, ((0.5, 3.0),), False, (), (0.0, 2.4), 3000)  # a room wall far from it
    return [face, wall, side, corner]


def test_furniture_in_front_of_a_wall_seen_beyond_both_its_ends_is_not_a_wall():
    from frame_parser.config import WallsConfig
    from frame_parser.furniture import protrusions

    config = WallsConfig()
    assert protrusions(_cabinet_scene(0.6), config) == {0, 2}  # the face and its side face
    assert protrusions(_cabinet_scene(0.6), config, ceiling_height_m=2.5) == {0, 2}  # its top is under the ceiling
    # What stays a wall: too wide for furniture, a wall's end at a doorway, the wall behind seen on one
    # side only, a face up to the ceiling (a chimney breast), and everything with the rule off (the paper).
    assert protrusions(_cabinet_scene(1.4), config) == set()
    assert protrusions(_cabinet_scene(0.2), config) == set()
    assert protrusions(_cabinet_scene(0.6, back_segments=((-2.0, 0.1),)), config) == set()
    assert protrusions(_cabinet_scene(0.6, back_segments=((-2.0, -1.0), (1.0, 2.5))), config) == set()
    assert protrusions(_cabinet_scene(0.6, top_m=2.45), config, ceiling_height_m=2.5) == set()
    assert protrusions(_cabinet_scene(0.6), WallsConfig(protrusion_width_m=(0.0, 0.0))) == set()


def test_a_wall_cut_by_the_images_side_is_no_cabinet_before_a_sliver_of_wall_past_its_end():
    """The face of :func:`_cabinet_scene`, its near end cut by the image's side, the wall behind
    seen past its far end only: furniture when that wall is seen over 0.4 m, a wall when over a
    0.25 m sliver of it only (a reveal seen at a corridor's end) -- unless any sliver will do."""
    import dataclasses

    from frame_parser.config import WallsConfig
    from frame_parser.furniture import protrusions

    config = WallsConfig()
    cut = {0: (True, False)}
    face, wall, side, corner = _cabinet_scene(0.6)
    seen = [face, dataclasses.replace(wall, segments_m=((1.0, 1.4),)), side, corner]
    assert protrusions(seen, config, at_border=cut) == {0, 2}
    sliver = [face, dataclasses.replace(wall, segments_m=((1.0, 1.25),)), side, corner]
    assert protrusions(sliver, config, at_border=cut) == set()
    assert protrusions(sliver, dataclasses.replace(config, protrusion_back_seen_m=0.0), at_border=cut) == {0, 2}


def test_a_sliver_fitted_with_a_cabinet_front_does_not_widen_it():
    """A door's reveal 0.15 m wide, 0.4 m along the line from a cabinet's front, fitted in one plane
    with it: the cabinet is still furniture; a stretch wider than ``protrusion_sliver_m``, or the
    rule off, makes the plane 1.15 m wide, too wide for furniture."""
    import dataclasses

    from frame_parser.config import WallsConfig
    from frame_parser.furniture import protrusions

    config = WallsConfig()
    face, wall, side, corner = _cabinet_scene(0.6)
    slivered = [dataclasses.replace(face, segments_m=((0.2, 0.8), (1.2, 1.35))), wall, side, corner]
    assert protrusions(slivered, config) == {0, 2}
    assert protrusions(slivered, dataclasses.replace(config, protrusion_sliver_m=0.0)) == set()
    wider = [dataclasses.replace(face, segments_m=((0.2, 0.8), (1.2, 1.45))), wall, side, corner]
    assert protrusions(wider, config) == set()


def test_the_wall_behind_furniture_counts_all_its_pieces():
    import dataclasses

    from frame_parser.config import WallsConfig
    from frame_parser.furniture import protrusions

    # The wall behind the cabinet split into two pieces along it (split_gap_m: one beyond each
    # end of the cabinet, its planes 0.9 m apart), its right piece a wall of its own (index 4).
    face, wall, side, corner = _cabinet_scene(0.6)
    left = dataclasses.replace(wall, segments_m=((-2.0, 0.1),))
    right = dataclasses.replace(wall, wall_id=4, position_m=3.01, segments_m=((1.0, 2.5),))
    walls = [face, left, side, corner, right]
    config = WallsConfig()
    assert protrusions(walls, config, origin=[0, 1, 2, 3, 1]) == {0, 2}  # one group: seen on both sides
    assert protrusions(walls, config) == set()  # each piece alone shows beyond one end only
    assert protrusions(walls, config, origin=[0, 1, 2, 3, 4]) == set()  # two groups: two walls


def test_the_furniture_rule_names_the_wall_it_saw_behind_each_face():
    from frame_parser.config import WallsConfig
    from frame_parser.furniture import protrusions

    behind: dict[int, int] = {}
    assert protrusions(_cabinet_scene(0.6), WallsConfig(), behind=behind) == {0, 2}
    assert behind == {0: 1}  # the face, not its side face, and the wall y = 3.0
    behind.clear()
    protrusions(_cabinet_scene(1.4), WallsConfig(), behind=behind)
    assert behind == {}


def _furniture_before_a_doorway():
    """A cabinet face y = 1.0 from x = -0.2 to 0.2 before the wall y = 1.5, whose doorway beyond it
    shows the floor up to the far wall y = 4.0; a wall x = 0.1 seen from y = 0.2 to 0.6 only (meeting
    neither the face's line nor the wall behind); camera at the origin looking along +y. Returns the
    walls and rays through the face."""
    from frame_parser.furniture import Furniture
    from frame_parser.walls import Wall, WallSet

    back = Wall(0, 1, 1.5, ((-2.0, -0.6),), False, (), (0.0, 2.4), 5000)
    far = Wall(1, 1, 4.0, ((-0.6, 0.6),), False, (), (0.0, 2.4), 5000)
    side = Wall(2, 0, 0.1, ((0.2, 0.6),), False, (), (0.0, 2.4), 3000)
    face = Furniture((7,), 1, 1.0, (-0.2, 0.2), 1.5)
    walls = WallSet((back, far, side), np.zeros((1, 1), np.int32), (face,))
    x = np.array([-0.15, -0.05, 0.08, 0.15])  # where the rays cross the face, m
    rays = np.stack([x, np.ones(4), np.zeros(4)], 1)  # (N, 3) Manhattan, y = 1 at the face
    return walls, rays


def test_a_furniture_face_counts_for_the_wall_behind_it_and_a_corner_it_hides_not_for_one_seen_through():
    from frame_parser.config import LayoutConfig
    from frame_parser.layout import behind_furniture, wall_depths

    walls, rays = _furniture_before_a_doorway()
    t = wall_depths(rays, walls)  # (3, 4): back 1.5, far 4.0, side 0.1 / x (inf left of it)
    observed = np.ones(4)  # each pixel read on the face, 1 m along its ray
    on_face = np.array([7, 7, 7, 7])
    config = LayoutConfig()
    penalty = np.full((3, 4), config.front_weight)  # each pixel clutter in front of every wall ...
    penalty[2, 3] = 1.0  # ... but the side wall, which this ray meets before the face: seen through it
    behind_furniture(penalty, t, observed, on_face, walls, config)
    # The wall behind: free; the far wall, seen through it: still clutter's weight; the wall x = 0.1
    # met between the face and the wall behind (x = 0.08: at 1.25 m): nearly free; met behind the
    # camera (x < 0) or before the face (x = 0.15, at 0.67 m): unchanged.
    np.testing.assert_allclose(penalty[0], [0.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(penalty[1], [0.3, 0.3, 0.3, 0.3])
    np.testing.assert_allclose(penalty[2], [0.3, 0.3, config.furniture_corner_weight, 1.0])
    # A pixel on no plane of the face: unchanged.
    other = np.full((3, 4), 0.3)
    behind_furniture(other, t, observed, np.array([7, 7, 7, -1]), walls, config)
    assert other[0, 3] == 0.3 and other[0, 0] == 0.0
    # Off (the weights at front_weight), or the wall behind gone: nothing changes.
    off = np.full((3, 4), 0.3)
    behind_furniture(off, t, observed, on_face, walls,
                     LayoutConfig(furniture_back_weight=0.3, furniture_corner_weight=0.3))
    np.testing.assert_allclose(off, 0.3)
    import dataclasses
    gone = dataclasses.replace(walls, furniture=(dataclasses.replace(walls.furniture[0], back_position_m=2.5),))
    off = np.full((3, 4), 0.3)
    behind_furniture(off, t, observed, on_face, gone, config)
    np.testing.assert_allclose(off, 0.3)


def test_a_room_corner_hidden_behind_furniture_is_where_the_nearer_wall_takes_over():
    from frame_parser.config import LayoutConfig
    from frame_parser.layout import behind_furniture, wall_depths
    from frame_parser.furniture import Furniture
    from frame_parser.walls import Wall, WallSet

    # A cabinet face y = 1.0 from x = 0.2 to 0.6 before the wall y = 1.5; the room's side wall x = 0.7
    # seen up to y = 1.0, where the face hides it, so their corner (0.7, 1.5) lies behind the face.
    def scene(side_end_m):
        back = Wall(0, 1, 1.5, ((-2.0, 0.1),), False, (), (0.0, 2.4), 5000)
        side = Wall(1, 0, 0.7, ((0.0, side_end_m),), False, (), (0.0, 2.4), 3000)
        face = Furniture((7,), 1, 1.0, (0.2, 0.6), 1.5)
        return WallSet((back, side), np.zeros((1, 1), np.int32), (face,))

    x = np.array([0.3, 0.55])  # rays crossing the face left and right of the corner's direction (0.467)
    rays = np.stack([x, np.ones(2), np.zeros(2)], 1)
    config = LayoutConfig()
    for side_end, side_first in ((1.0, 0.0), (1.45, 0.0), (0.5, config.furniture_corner_weight)):
        walls = scene(side_end)
        t = wall_depths(rays, walls)  # the side wall meets the right ray at 1.27 m, before the wall behind
        penalty = np.full((2, 2), config.front_weight)
        behind_furniture(penalty, t, np.ones(2), np.array([7, 7]), walls, config)
        # Left of the corner the wall behind; right of it the side wall, if it runs on to the face's
        # line or the wall behind's (seen to 0.5 m it ends short of both: the wall behind stays first).
        assert penalty[0, 0] == 0.0 and penalty[1, 0] == config.front_weight  # the side wall there lies beyond
        assert penalty[1, 1] == side_first
        assert penalty[0, 1] == (config.furniture_corner_weight if side_first == 0.0 else 0.0)


def test_the_ends_of_a_furniture_face_are_interval_end_points():
    from frame_parser.config import IntervalsConfig
    from frame_parser.intervals import divide_field_of_view
    from frame_parser.manhattan import ManhattanFrame

    walls, _ = _furniture_before_a_doorway()
    intrinsics = CameraIntrinsics(525.0, 525.0, 319.5, 239.5, 640, 480)
    rotation = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # looking along +y, level
    frame = ManhattanFrame(True, "", 0, np.array([0.0, -1.0, 0.0]), rotation, 1.4, -1, None,
                           np.zeros(0, np.int8), (), np.zeros(4))
    ends = np.arctan2(np.array([-0.2, 0.2]), 1.0)
    with_ends = divide_field_of_view(intrinsics, frame, walls, IntervalsConfig()).edges_rad
    without = divide_field_of_view(intrinsics, frame, walls, IntervalsConfig(furniture_ends=False)).edges_rad
    assert all(np.isclose(with_ends, a).any() for a in ends)
    assert not any(np.isclose(without, a).any() for a in ends)


def test_walls_without_the_furniture_are_renumbered_and_relabelled():
    from frame_parser.walls import _without

    walls = _cabinet_scene(0.6)
    labels = np.array([[0, 1, 2, 3, -1]], np.int32)
    kept, relabelled = _without(walls, labels, {0, 2})
    assert [w.wall_id for w in kept] == [0, 1] and [w.position_m for w in kept] == [3.0, -2.0]
    assert relabelled.tolist() == [[-1, 0, -1, 1, -1]]


def test_a_backdrop_face_on_an_observed_wall_is_that_wall(parsed_views):
    from frame_parser.walls import Wall, coincides_with_observed

    far = Wall(0, 1, 4.0, ((0.5, 3.0),), False, (), (0.0, 2.5), 1000)
    # The box's face at the farthest point lies ~1.5 % of the range behind the wall's median.
    assert coincides_with_observed(1, 4.06, [far], 0.04)
    assert not coincides_with_observed(1, 4.4, [far], 0.04)   # a room beyond, seen through a door
    assert not coincides_with_observed(1, -4.06, [far], 0.04)  # behind the camera
    assert not coincides_with_observed(0, 4.06, [far], 0.04)   # the other axis
    assert not coincides_with_observed(1, 4.06, [far], 0.0)    # the paper: four faces always
    _, parses = parsed_views
    for parse in parses:
        observed = list(parse.walls.observed)
        for face in parse.walls.walls[len(observed):]:
            assert face.backdrop
            assert not coincides_with_observed(face.axis, face.position_m, observed, 0.04)


def test_tall_furniture_cut_by_the_image_border_needs_the_wall_behind_on_one_side_only():
    import dataclasses

    from frame_parser.config import WallsConfig
    from frame_parser.furniture import protrusions

    config = WallsConfig()
    one_side = _cabinet_scene(0.6, back_segments=((-2.0, 0.1),))  # the wall behind shows left of it only
    assert protrusions(one_side, config) == set()
    assert protrusions(one_side, config, at_border={0: (False, True)}) == {0, 2}  # its right end leaves the image
    assert protrusions(one_side, config, at_border={0: (True, False)}) == set()  # the wrong end is cut
    hanging = [dataclasses.replace(one_side[0], z_range_m=(0.7, 1.9))] + one_side[1:]  # a band, not on the floor
    assert protrusions(hanging, config, at_border={0: (False, True)}) == set()
    # ... unless the image's bottom cuts it too: seen down as far as the view goes (a cabinet beside the camera).
    assert protrusions(hanging, config, at_border={0: (False, True)}, at_bottom={0}) == {0, 2}
    assert protrusions(hanging, dataclasses.replace(config, protrusion_bottom_cut=False),
                       at_border={0: (False, True)}, at_bottom={0}) == set()
    assert protrusions(hanging, config, at_border={0: (False, False)}, at_bottom={0}) == set()  # no side cut
    assert protrusions(one_side, WallsConfig(protrusion_edge_floor_m=-1.0), at_border={0: (False, True)}) == set()
    nowhere = _cabinet_scene(0.6, back_segments=((-2.0, -1.0),))  # the wall behind shows at neither end
    assert protrusions(nowhere, config, at_border={0: (True, True)}) == set()
    # Coloured like the wall behind under the same light (4 apart, CIELAB), it is that wall's jog, whose end
    # out of view is no end; a grey cabinet 19 apart is still furniture.
    wall_colour = np.array([180.0, 130.0, 135.0])
    jog = {0: wall_colour + [4.0, 0.0, 0.0], 1: wall_colour}
    cabinet = {0: wall_colour - [19.0, 0.0, 0.0], 1: wall_colour}
    assert protrusions(one_side, config, at_border={0: (False, True)}, colours=jog) == set()
    assert protrusions(one_side, config, at_border={0: (False, True)}, colours=cabinet) == {0, 2}
    assert protrusions(one_side, dataclasses.replace(config, protrusion_cut_colour=0.0), at_border={0: (False, True)},
                       colours=jog) == {0, 2}


def test_tall_furniture_whose_side_face_the_image_border_cuts_is_furniture():
    import dataclasses

    from frame_parser.config import WallsConfig
    from frame_parser.furniture import protrusions
    from frame_parser.walls import Wall

    config = WallsConfig()
    one_side = _cabinet_scene(0.6, back_segments=((-2.0, 0.1),))  # the wall behind shows left of it only
    # Its side face (x = 0.8, from the face back to the wall behind) leaves the image: that end is hidden.
    assert protrusions(one_side, config, at_border={2: (False, True)}) == {0, 2}
    assert protrusions(one_side, dataclasses.replace(config, protrusion_side_border=False),
                       at_border={2: (False, True)}) == set()
    # A room wall at that end, running toward the camera from the face, is no side face: a wall's
    # jog when the step is deeper than a cabinet (0.5 m here: a cabinet pushed into the corner).
    jog = one_side[:2] + [Wall(2, 0, 0.8, ((0.5, 2.5),), False, (), (0.0, 1.9), 3000)] + one_side[3:]
    no_flush = dataclasses.replace(config, protrusion_flush_depth_m=0.0)
    assert protrusions(jog, no_flush, at_border={2: (False, True)}) == set()
    assert protrusions(jog, config, at_border={2: (False, True)}) == {0}
    deep_jog = [jog[0], dataclasses.replace(jog[1], position_m=3.5)] + jog[2:]
    assert protrusions(deep_jog, config, at_border={2: (False, True)}) == set()
    # Nor does a side face help the end the wall behind shows beyond.
    assert protrusions(_cabinet_scene(0.6, back_segments=((1.0, 2.5),)), config, at_border={2: (False, True)}) == set()


def _board_view(top_rows: np.ndarray, behind_m: float = 3.0, read_every: int = 2):
    """A board y = 2 facing a level camera (Manhattan: x right, y forward, z up) over columns
    100-199, its top at ``top_rows`` (per column), and the wall y = ``behind_m`` behind it read
    in every ``read_every``-th row only (the sensor's dropout ramp)."""
    k = CameraIntrinsics(525.0, 525.0, 319.5, 239.5, 640, 480)
    level = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # camera_from_manhattan
    depth = np.zeros((480, 640), np.float32)
    depth[::read_every] = behind_m
    mask = np.zeros((480, 640), bool)
    for column, top in zip(range(100, 200), top_rows):
        mask[top:400, column] = True
    depth[mask] = 2.0
    return k, level, depth, mask


def test_a_board_is_seen_over_where_the_readings_above_it_lie_behind_however_sparse():
    import dataclasses

    from frame_parser.config import WallsConfig
    from frame_parser.walls import free_top_fraction

    config = WallsConfig()
    k, level, depth, mask = _board_view(np.full(100, 150))

    def points_at(pixels):
        return k.backproject_pixels(depth, pixels)

    assert free_top_fraction(mask, depth, points_at, level, 1, 2.0, config) == pytest.approx(1.0)
    # Most of the band's pixels, not of its readings: half of them unread, so not seen over.
    old = dataclasses.replace(config, free_top_of_read=False)
    assert free_top_fraction(mask, depth, points_at, level, 1, 2.0, old) == 0.0
    # Too few readings are no evidence; nor is a wall right behind (within the margin).
    k, level, sparse, mask = _board_view(np.full(100, 150), read_every=8)  # 1 of the band's 8 rows
    assert free_top_fraction(mask, sparse, lambda p: k.backproject_pixels(sparse, p), level, 1, 2.0, config) == 0.0
    k, level, close, mask = _board_view(np.full(100, 150), behind_m=2.1)
    assert free_top_fraction(mask, close, lambda p: k.backproject_pixels(close, p), level, 1, 2.0, config) == 0.0
    # An upper edge steeper than 45 degrees is the board's side, seen past, not over.
    k, level, steep, mask = _board_view(30 + 3 * np.arange(100))
    assert free_top_fraction(mask, steep, lambda p: k.backproject_pixels(steep, p), level, 1, 2.0, config) == 0.0
    assert free_top_fraction(mask, steep, lambda p: k.backproject_pixels(steep, p), level, 1, 2.0, old) == 0.0


def test_a_face_under_a_lintel_is_a_doorway_side_not_furniture():
    from frame_parser.config import WallsConfig
    from frame_parser.furniture import protrusions
    from frame_parser.walls import lintel_fraction

    config = WallsConfig()

    def share(behind_m, read_every=1, ceiling_z_m=None):
        k, level, depth, mask = _board_view(np.full(100, 150), behind_m=behind_m, read_every=read_every)
        return lintel_fraction(mask, depth, lambda p: k.backproject_pixels(depth, p), level, 1, 2.0, config,
                               ceiling_z_m)

    # What lies just over its top (0.35-0.4 m above the camera) is read at its depth: a lintel.
    assert share(2.1) == pytest.approx(1.0) and share(2.1, ceiling_z_m=2.0) == pytest.approx(1.0)
    # Not: the wall behind seen over it, too few readings, or the ceiling itself close over it.
    assert share(3.0) == 0.0 and share(2.1, read_every=4) == 0.0 and share(2.1, ceiling_z_m=0.6) == 0.0
    # The furniture rule leaves a face under a lintel a wall (and so its side face too).
    assert protrusions(_cabinet_scene(0.6), config) == {0, 2}
    assert protrusions(_cabinet_scene(0.6), config, under_lintel={0}) == set()


def test_tall_furniture_in_a_corner_it_does_not_touch_is_furniture():
    import dataclasses

    from frame_parser.config import WallsConfig
    from frame_parser.furniture import protrusions
    from frame_parser.walls import Wall

    config = WallsConfig()
    # The cabinet face y = 2.5 from x = 0.2 to 0.8; the wall behind (y = 3) shows left of it only;
    # a room wall x = 1.0 runs back to it, 0.2 m beyond the cabinet's end: the corner is hidden.
    corner = _cabinet_scene(0.6, back_segments=((-2.0, 0.1),))
    room_wall = Wall(4, 0, 1.0, ((1.0, 3.0),), False, (), (0.0, 2.4), 3000)
    assert protrusions(corner + [room_wall], config) == {0, 2}
    assert protrusions(corner + [room_wall], dataclasses.replace(config, protrusion_corner=False)) == set()
    # A wall's jog: its face meets the room wall (within protrusion_gap_m) -- a wall.
    touching = dataclasses.replace(room_wall, position_m=0.85)
    assert protrusions(corner + [touching], config) == set()
    # A room wall so far beyond the end that the wall behind would show between: no evidence.
    far_off = dataclasses.replace(room_wall, position_m=2.0)
    assert protrusions(corner + [far_off], config) == set()
    # One that stops short of the face's depth is no room wall reaching back to it ...
    short = dataclasses.replace(room_wall, segments_m=((1.0, 2.0),))
    assert protrusions(corner + [short], config) == set()
    # ... but one seen past the face's depth is, the rest of it hidden behind the cabinet.
    hidden = dataclasses.replace(room_wall, segments_m=((1.0, 2.8),))
    assert protrusions(corner + [hidden], config) == {0, 2}
    # Seen to within protrusion_gap_m of the face's depth (the face's own side hides the rest) counts.
    assert protrusions(corner + [dataclasses.replace(room_wall, segments_m=((1.0, 2.45),))], config) == {0, 2}
    assert protrusions(corner + [hidden], dataclasses.replace(config, protrusion_corner_past_face=False)) == set()
    # Its bins reach 0.8 but its points end at 0.65: a room wall at 0.85 is 0.2 m beyond, a corner.
    beside = dataclasses.replace(room_wall, position_m=0.85)
    assert protrusions(corner + [beside], config) == set()  # by its bins: touching, a jog
    assert protrusions(corner + [beside], config, point_ends={0: (0.25, 0.65)}) == {0, 2}


def test_a_cabinet_pushed_into_a_corner_is_furniture_and_a_deep_jog_a_wall():
    import dataclasses

    from frame_parser.config import WallsConfig
    from frame_parser.furniture import protrusions
    from frame_parser.walls import Wall

    config = WallsConfig()
    # The cabinet face y = 2.5 from x = 0.2 to 0.8, 0.5 m deep; the wall behind (y = 3) shows left
    # of it only; the room wall x = 0.85 meets its end, seen up to the face's depth (the rest hidden).
    scene = _cabinet_scene(0.6, back_segments=((-2.0, 0.1),))[:2] + [_cabinet_scene(0.6)[3]]
    room_wall = Wall(2, 0, 0.85, ((1.0, 2.45),), False, (), (0.0, 2.4), 3000)
    assert protrusions(scene + [room_wall], config) == {0}
    assert protrusions(scene + [room_wall], dataclasses.replace(config, protrusion_flush_depth_m=0.0)) == set()
    # The same 1 m deep is a wall's jog (a room's corner), and so is one reaching the seen ceiling.
    deep = [scene[0], dataclasses.replace(scene[1], position_m=3.5), scene[2]]
    assert protrusions(deep + [room_wall], config) == set()
    assert protrusions(scene + [room_wall], config, ceiling_height_m=2.0) == set()
    # A room wall whose seen stretch runs on past the face does not meet it there.
    assert protrusions(scene + [dataclasses.replace(room_wall, segments_m=((1.0, 3.0),))], config) == set()
    # Painted like the wall behind it, the face is that wall's jog; a grey cabinet before a white wall is not.
    white, grey = np.array([230.0, 128.0, 128.0]), np.array([150.0, 128.0, 131.0])
    assert protrusions(scene + [room_wall], config, colours={0: white + 5.0, 1: white, 2: white, 3: white}) == set()
    assert protrusions(scene + [room_wall], config, colours={0: grey, 1: white, 2: white, 3: white}) == {0}


def test_a_side_face_seen_to_its_bins_edges_goes_with_its_cabinet():
    import dataclasses

    from frame_parser.config import WallsConfig
    from frame_parser.furniture import protrusions

    config = WallsConfig()
    cabinet = _cabinet_scene(0.6)
    side = dataclasses.replace(cabinet[2], segments_m=((2.35, 3.05),))  # 5 cm past each of its 0.1 m gaps
    assert protrusions(cabinet[:2] + [side] + cabinet[3:], config) == {0, 2}
    assert protrusions(cabinet[:2] + [side] + cabinet[3:], dataclasses.replace(config, side_face_bins=0.0)) == {0}


def test_a_wall_end_beside_the_camera_is_bounded_by_the_image_not_its_top():
    from frame_parser.walls import top_at_side

    mask = np.zeros((48, 64), bool)
    for row in range(20, 48):  # a wedge: a wall's end seen from the image's right side down to its bottom
        mask[row, 64 - (row - 18) // 2:] = True
    assert top_at_side(mask)
    assert top_at_side(mask[:, ::-1])  # at the left side too
    shifted = np.zeros_like(mask)
    shifted[:, :50] = mask[:, 14:]  # its top away from the sides: the top edge is seen
    assert not top_at_side(shifted)
    desk = np.zeros((48, 64), bool)
    desk[30:40, 20:50] = True
    assert not top_at_side(desk) and not top_at_side(np.zeros((48, 64), bool))


def test_planes_far_apart_on_one_line_meet_the_furniture_rule_apart_and_are_one_wall_after():
    from frame_parser.walls import Wall, _rejoin, _split_along

    def piece(plane, lo, hi, n=50):  # (axis, position, plane, pixels, coords): a plane x = -2.5 along y
        coords = np.stack([np.full(n, -2.5), np.linspace(lo, hi, n), np.linspace(-1.4, 0.4, n)], 1)
        return (0, -2.5, plane, np.arange(n) + 100 * plane, coords)

    desk, cabinet, panel = piece(0, -1.05, -0.65), piece(1, 1.6, 2.15, 80), piece(2, 2.3, 2.6)
    groups, group_of = _split_along([[cabinet, desk, panel]], 1.0)
    assert [[p[2] for p in g] for g in groups] == [[0], [1, 2]] and group_of == [0, 0]  # largest plane leads
    # Two kept pieces of one group are one wall again: segments, planes and points pooled.
    walls = [Wall(0, 0, -2.5, ((-1.05, -0.65),), False, (0,), (0.0, 1.3), 50),
             Wall(1, 0, -2.52, ((1.6, 2.6),), False, (1, 2), (0.0, 1.8), 150)]
    labels = np.array([[0, 1, -1]])
    runs = [(np.array([-1.0]), np.array([])), (np.array([2.0, 2.5]), np.array([2.0]))]
    merged, merged_labels, merged_runs = _rejoin(walls, labels, runs, [0, 0])
    (wall,) = merged
    assert wall.segments_m == ((-1.05, -0.65), (1.6, 2.6)) and wall.planes == (0, 1, 2) and wall.points == 200
    assert wall.position_m == pytest.approx(-2.515) and wall.z_range_m == (0.0, 1.8)
    assert merged_labels.tolist() == [[0, 0, -1]] and len(merged_runs[0][0]) == 3


def test_which_end_of_a_wall_the_image_border_cuts():
    from frame_parser.walls import ends_at_image_border

    level = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])  # camera_from_manhattan: x right, y forward, z up
    mask = np.zeros((48, 64), bool)
    mask[10:40, 50:] = True  # the wall y = 2.5 from x = 0.5 to x = 3: it leaves the image on the right
    assert ends_at_image_border(mask, ((0.5, 3.0),), 1, 2.5, level) == (False, True)
    mask = mask[:, ::-1]  # mirrored: the wall from x = -3 to -0.5 leaves on the left, at its first end
    assert ends_at_image_border(mask, ((-3.0, -0.5),), 1, 2.5, level) == (True, False)
    assert ends_at_image_border(np.zeros((48, 64), bool), ((0.5, 3.0),), 1, 2.5, level) == (False, False)
    # A face ending 10 px short of the right side (its side face between, unread): cut within 12 px.
    short = np.zeros((48, 64), bool)
    short[10:40, 40:54] = True
    assert ends_at_image_border(short, ((0.5, 3.0),), 1, 2.5, level) == (False, False)
    assert ends_at_image_border(short, ((0.5, 3.0),), 1, 2.5, level, border_px=12) == (False, True)


def test_a_door_jamb_seen_at_a_slant_keeps_its_one_short_stretch():
    from frame_parser.config import WallsConfig
    from frame_parser.walls import wall_segments

    config = WallsConfig()
    jamb = np.linspace(-1.47, -1.37, 400)  # 10 cm of a 15 cm jamb: wider than min_width_m, shorter than min_segment_m
    assert wall_segments(jamb, config) == ()
    (segment,) = wall_segments(jamb, config, min_length_m=config.min_width_m)
    assert segment[0] <= -1.47 and segment[1] >= -1.37 and segment[1] - segment[0] < config.min_segment_m


def test_a_segment_ends_where_its_points_do_not_at_its_bins_edges():
    from frame_parser.config import WallsConfig
    from frame_parser.walls import ends_at_points, wall_segments

    config = WallsConfig()
    wall = np.concatenate([np.linspace(0.52, 1.37, 2000), np.linspace(1.63, 2.91, 3000)])  # a doorway between
    bins = wall_segments(wall, config)
    assert np.allclose(bins, [(0.5, 1.4), (1.6, 2.95)])  # up to one bin beyond the points
    assert np.allclose(ends_at_points(bins, wall, 0.2), [(0.52, 1.37), (1.63, 2.91)], atol=0.005)
    # Stray points beyond the 0.2 / 99.8 percentiles do not stretch it.
    strays = np.concatenate([wall[:2000], [0.505, 1.395]])
    assert np.allclose(ends_at_points(((0.5, 1.4),), strays, 0.2), [(0.52, 1.37)], atol=0.005)
    assert ends_at_points((), wall, 0.2) == ()


def test_readings_on_an_observed_wall_in_front_of_an_unobserved_one_show_that_wall():
    import dataclasses
    from types import SimpleNamespace

    from frame_parser.layout import show_walls_in_front
    from frame_parser.walls import Wall, WallSet

    k = CameraIntrinsics(525.0, 525.0, 319.5, 239.5, 640, 480)
    level = SimpleNamespace(camera_from_manhattan=np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]))
    # A doorway's wall y = 3 (observed: its lintel, rows 0-99, is read and among its pixels), the
    # far wall y = 6 beyond the opening (unobserved), which the layout shows over columns 200-399.
    doorway = Wall(0, 1, 3.0, ((-1.0, 1.0),), False, (), (0.0, 2.5), 5000)
    far = Wall(1, 1, 6.0, ((-0.5, 0.5),), True, (), (0.0, 2.5), 0, far=True)
    on_wall = np.full((480, 640), -1, np.int32)
    on_wall[:100] = 0
    walls = WallSet((doorway, far), on_wall)
    readings = np.zeros((480, 640), np.float32)
    readings[:100] = 3.0
    readings[100:120, 250:300] = 2.0  # something read nearer, not on the wall's plane (it stays)
    on_wall[100:120, 250:300] = 0
    labels = np.full((480, 640), 10, np.uint16)
    labels[:, 200:400] = 11
    depth = np.where(labels == 11, 6.0, 3.0).astype(np.float32)
    shown, shown_depth = labels.copy(), depth.copy()
    show_walls_in_front(shown, shown_depth, readings, k, level, walls, 0.05)
    x_n, y_n = k.normalized_grid()
    plane_m = 3.0 / (np.stack([x_n, y_n, np.ones_like(x_n)], -1) @ level.camera_from_manhattan.T.T)[..., 1]
    assert (shown[:100, 200:400] == 10).all() and np.allclose(shown_depth[:100, 200:400], plane_m[:100, 200:400])
    assert (shown[100:, 200:400] == 11).all()  # the opening, and what stands in it off the wall's plane
    assert (shown[:, :200] == 10).all() and (shown[:, 400:] == 10).all()
    # Where the layout chose an observed wall it stays, whatever lies in front.
    observed = dataclasses.replace(far, backdrop=False, far=False)
    kept = labels.copy()
    show_walls_in_front(kept, depth.copy(), readings, k, level, WallSet((doorway, observed), on_wall), 0.05)
    assert (kept == labels).all()


def test_a_partition_wider_and_farther_before_its_wall_is_furniture_when_coloured_unlike_it():
    import dataclasses

    from frame_parser.config import WallsConfig
    from frame_parser.furniture import protrusions
    from frame_parser.walls import Wall

    config = WallsConfig()
    # A free-standing partition y = 2.0 from x = -0.7 to 0.7 (1.4 m wide), the wall behind y = 3.2
    # (1.2 m behind) seen beyond both its ends: past the rule's 1 m width and 1 m depth.
    partition = Wall(0, 1, 2.0, ((-0.7, 0.7),), False, (), (0.0, 1.6), 4000)
    back = Wall(1, 1, 3.2, ((-3.0, -1.4), (1.4, 3.0)), False, (), (0.0, 2.4), 9000)
    white, navy = np.array([230.0, 128.0, 128.0]), np.array([40.0, 135.0, 110.0])
    assert protrusions([partition, back], config) == set()  # no colours: the bounds as before
    assert protrusions([partition, back], config, colours={0: navy, 1: white}) == {0}
    # Painted like the wall behind it, it is that wall's jog (a chimney breast, a wide pilaster).
    assert protrusions([partition, back], config, colours={0: white + 5.0, 1: white}) == set()
    # Off: the bounds of protrusion_width_m and protrusion_depth_m only.
    off = dataclasses.replace(config, protrusion_unlike_m=(1.0, 1.0))
    assert protrusions([partition, back], off, colours={0: navy, 1: white}) == set()
    # Wider than 1.5 m or more than 1.5 m before the wall, a wall whatever its colour.
    wider = dataclasses.replace(partition, segments_m=((-0.85, 0.85),))
    assert protrusions([wider, back], config, colours={0: navy, 1: white}) == set()
    farther = dataclasses.replace(back, position_m=3.7, segments_m=((-3.0, -1.6), (1.6, 3.0)))
    assert protrusions([partition, farther], config, colours={0: navy, 1: white}) == set()


def _wall_beside_camera(near_m=0.9, pitch_deg=20.0):
    """A camera 1.4 m above the floor pitched down ``pitch_deg``, facing y: a room's back wall
    y = 4 and side wall x = -1.5 left; right, a door's jamb beside the camera: its wall y =
    ``near_m`` from x = 0.15 to 0.5 (the image's bottom cuts it; of its height only 0.5-1.27 m is
    read, the rows above unread, a glossy band), the reveal x = 0.5 and the next wall y =
    ``near_m`` + 0.2 beyond. Returns the frame and the true label per pixel (1 floor, 10 the
    jamb's wall, 11 the back wall, 12 other walls)."""
    k = CameraIntrinsics(525.0, 525.0, 319.5, 239.5, 640, 480)
    t = np.radians(pitch_deg)
    camera_from_manhattan = np.array([[1.0, 0.0, 0.0], [0.0, -np.sin(t), np.cos(t)],
                                      [0.0, -np.cos(t), -np.sin(t)]]).T
    x_n, y_n = k.normalized_grid()
    rays_m = np.stack([x_n, y_n, np.ones_like(x_n)], -1) @ camera_from_manhattan
    with np.errstate(divide="ignore", invalid="ignore"):
        floor = np.where(rays_m[..., 2] < 0, 1.4 / -rays_m[..., 2], np.inf)
        near = np.where(rays_m[..., 1] > 0, near_m / rays_m[..., 1], np.inf)
        near = np.where((near * rays_m[..., 0] > 0.15) & (near * rays_m[..., 0] < 0.5), near, np.inf)
        reveal = np.where(rays_m[..., 0] > 0, 0.5 / rays_m[..., 0], np.inf)
        reveal = np.where((reveal * rays_m[..., 1] > near_m) & (reveal * rays_m[..., 1] < near_m + 0.2), reveal, np.inf)
        beyond = np.where(rays_m[..., 1] > 0, (near_m + 0.2) / rays_m[..., 1], np.inf)
        beyond = np.where(beyond * rays_m[..., 0] > 0.5, beyond, np.inf)
        back = np.where(rays_m[..., 1] > 0, 4.0 / rays_m[..., 1], np.inf)
        side = np.where(rays_m[..., 0] < 0, -1.5 / rays_m[..., 0], np.inf)
    hits = np.stack([floor, near, back, side, reveal, beyond])
    which = np.argmin(hits, axis=0)
    depth = hits.min(axis=0)
    truth = np.array([1, 10, 11, 12, 12, 12])[which]
    rng = np.random.default_rng(6)
    colours = np.array([(150, 95, 50), (170, 160, 150), (150, 150, 160), (160, 150, 150), (165, 155, 150),
                        (170, 160, 150)], float)
    rgb = colours[which] * (0.85 + 0.15 * rng.random(which.shape))[..., None]
    read = np.where(depth <= 4.5, depth, 0.0).astype(np.float32)
    height = 1.4 + depth * rays_m[..., 2]
    read[(truth == 10) & (height > 1.27)] = 0.0
    return RGBDFrame(np.clip(rgb, 0, 255).astype(np.uint8), read, k), truth


def test_a_wall_beside_the_camera_cut_by_the_images_bottom_is_a_wall_however_little_of_it_shows():
    import dataclasses

    from frame_parser.config import SensorConfig

    frame, truth = _wall_beside_camera()
    config = ParserConfig()
    parse = parse_frame(frame, config, SensorConfig())
    near = truth == 10
    assert near.mean() > 0.1
    observed = [w for w in parse.walls.observed if not w.far and abs(abs(w.position_m) - 0.9) < 0.05]
    assert observed
    assert np.mean(parse.layout_labels[near] == 10 + observed[0].wall_id) > 0.9

    off = dataclasses.replace(config, walls=dataclasses.replace(config.walls, bottom_cut_height=False))
    before = parse_frame(frame, off, SensorConfig())
    assert not [w for w in before.walls.observed if not w.far and abs(abs(w.position_m) - 0.9) < 0.05]


def _end_face_scene(segment=(0.3, 0.5), mask_columns=(300, 340)):
    """An observed wall y = 2.5 seen whole along ``segment`` (x, m) -- a wall's end face -- and the
    far wall y = 4.5, camera at the origin looking along +y; the end face's pixels in ``mask_columns``."""
    from frame_parser.walls import Wall

    face = Wall(0, 1, 2.5, (segment,), False, (), (0.0, 2.4), 800)
    far = Wall(1, 1, 4.5, ((-2.0, 2.0),), False, (), (0.0, 2.4), 9000)
    labels = np.full((480, 640), -1, np.int32)
    labels[100:400, slice(*mask_columns)] = 0
    labels[50:300, 0:640] = np.where(labels[50:300, 0:640] < 0, 1, labels[50:300, 0:640])
    camera_from_manhattan = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # x right, y ahead
    return [face, far], labels, camera_from_manhattan


def test_a_narrow_wall_seen_whole_has_its_side_face_as_a_hypothesis_behind_it():
    from frame_parser.config import WallsConfig
    from frame_parser.layout import behind_end_face
    from frame_parser.walls import _side_faces

    config = WallsConfig(end_face_m=0.35)
    walls, labels, rotation = _end_face_scene()
    side, = _side_faces(walls, labels, rotation, config, 2.4)
    # At right angles through the end nearer the camera, running on behind the end face.
    assert (side.wall_id, side.axis, side.position_m, side.side_from_m) == (2, 0, 0.3, 2.5)
    assert side.backdrop and not side.segments_m
    forward_by = np.array([0.05, 0.2, -0.1])  # angles right of straight ahead, rad
    directions = np.stack([np.sin(forward_by), np.cos(forward_by)], axis=1)  # Manhattan xy
    # x = 0.3 is met at y = 0.3 / tan(angle): behind the face (y >= 2.5) below 0.119 rad, never to the left.
    assert behind_end_face(side, directions).tolist() == [True, False, False]
    # No side face for: a wider wall, the camera between its ends, an end the image's side may cut,
    # the switch off, or an observed wall there already.
    assert _side_faces(*_end_face_scene((0.3, 0.9)), config, 2.4) == []
    assert _side_faces(*_end_face_scene((-0.1, 0.1)), config, 2.4) == []
    assert _side_faces(*_end_face_scene(mask_columns=(0, 40)), config, 2.4) == []
    assert _side_faces(walls, labels, rotation, WallsConfig(end_face_m=0.0), 2.4) == []
    from frame_parser.walls import Wall
    beside = Wall(2, 0, 0.31, ((2.6, 4.4),), False, (), (0.0, 2.4), 3000)
    assert _side_faces(walls + [beside], labels, rotation, config, 2.4) == []


def _reveal_scene(beyond_depth_m, columns=(383, 635)):
    """A wall y = 2.5 from x = 0.3 to 1.5, camera at the origin looking along +y (x right), its
    pixels in ``columns``; the pixels left of it read ``beyond_depth_m`` (0: nothing)."""
    from frame_parser.walls import Wall

    intrinsics = CameraIntrinsics(525.0, 525.0, 319.5, 239.5, 640, 480)
    wall = Wall(0, 1, 2.5, ((0.3, 1.5),), False, (), (0.0, 2.4), 50000)
    labels = np.full((480, 640), -1, np.int32)
    labels[100:400, slice(*columns)] = 0
    depth_m = np.zeros((480, 640), np.float32)
    depth_m[100:400, slice(*columns)] = 2.5
    depth_m[100:400, :columns[0]] = beyond_depth_m
    camera_from_manhattan = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
    return [wall], labels, camera_from_manhattan, depth_m, intrinsics


def test_a_wide_wall_ending_in_view_has_its_reveal_as_a_hypothesis_where_the_view_goes_on_past_it():
    from frame_parser.config import WallsConfig
    from frame_parser.layout import behind_end_face
    from frame_parser.walls import _side_faces, free_beyond_end

    config = WallsConfig(end_face_m=0.25, reveal_depth_m=0.25)
    walls, labels, rotation, depth_m, intrinsics = _reveal_scene(4.5)  # the far wall beyond the end
    assert free_beyond_end(labels == 0, depth_m, intrinsics, rotation, walls[0], 0.3) == 1.0
    reveal, = _side_faces(walls, labels, rotation, config, 2.4, depth_m, intrinsics)
    # At right angles through the end nearer the camera, from the wall 0.25 m back.
    assert (reveal.axis, reveal.position_m, reveal.side_from_m, reveal.side_depth_m) == (0, 0.3, 2.5, 0.25)
    assert reveal.side_end_m == pytest.approx(2.75)
    # Rays meet x = 0.3 at y = 0.3 / tan(angle): 2.5 to 2.75 between 0.1086 and 0.1194 rad.
    angles = np.array([0.105, 0.112, 0.118, 0.125])
    directions = np.stack([np.sin(angles), np.cos(angles)], axis=1)
    assert behind_end_face(reveal, directions).tolist() == [False, True, True, False]
    # Unread past the end (a grazing reveal, a far room) counts as the view going on too.
    assert _side_faces(*_reveal_scene(0.0)[:3], config, 2.4, *_reveal_scene(0.0)[3:])
    # None where something in front hides the end, where the image's side cuts it, with the
    # switch off, or with no depth to look at.
    occluded = _reveal_scene(1.0)
    assert free_beyond_end(occluded[1] == 0, occluded[3], occluded[4], occluded[2], walls[0], 0.3) == 0.0
    assert _side_faces(*occluded[:3], config, 2.4, *occluded[3:]) == []
    cut = _reveal_scene(4.5, columns=(0, 635))
    assert _side_faces(*cut[:3], config, 2.4, *cut[3:]) == []
    assert _side_faces(walls, labels, rotation, WallsConfig(end_face_m=0.25, reveal_depth_m=0.0), 2.4, depth_m,
                       intrinsics) == []
    assert _side_faces(walls, labels, rotation, config, 2.4) == []


def test_a_reveal_ends_an_interval_and_its_end_is_a_seen_end():
    from frame_parser.intervals import Intervals
    from frame_parser.layout import observed_ends
    from frame_parser.walls import Wall, WallSet

    wall = Wall(0, 1, 2.5, ((0.3, 1.5),), False, (), (0.0, 2.4), 50000)
    reveal = Wall(1, 0, 0.3, (), True, (), (0.0, 2.4), 0, side_from_m=2.5, side_depth_m=0.25)
    far = Wall(2, 1, 4.5, (), True, (), (0.0, 2.4), 0)
    corner, end = np.arctan2(0.3, 2.5), np.arctan2(0.3, 2.75)
    intervals = Intervals(np.array([-0.5, end, corner, 0.5]), np.array([0.0, 1.0]), np.array([1.0, 0.0]), (-0.5, 0.5))
    ends = observed_ends(intervals, WallSet((wall, reveal, far), np.zeros((1, 1), np.int32)), np.radians(0.35))
    # Junctions before intervals 1 (the reveal's depth ends) and 2 (its corner with the wall).
    assert ends[:, 1].tolist() == [False, True, True]
    assert ends[:, 0].tolist() == [False, False, True] and not ends[:, 2].any()


def test_a_pixel_on_a_plane_put_on_a_wall_axis_agrees_with_that_axis_however_its_normal_was_fitted():
    from frame_parser.config import LayoutConfig
    from frame_parser.layout import best_wall_per_pixel
    from frame_parser.manhattan import AXIS_NONE, AXIS_X, ManhattanFrame
    from frame_parser.planes import Plane, PlaneSet
    from frame_parser.walls import Wall, WallSet

    # Manhattan = camera axes. One pixel's ray meets the wall x = 2 and the wall y = 1 both at
    # depth 2, where it reads; it lies on a narrow plane whose fitted normal is 35 degrees off x.
    t = np.radians(35.0)
    plane = Plane(np.array([-np.cos(t), -np.sin(t), 0.0]), -2.0, np.zeros(3), 200, 0.004)
    planes = PlaneSet((plane,), np.zeros((1, 1), np.int32), np.zeros((1, 1), np.int32), np.zeros(1, np.int32), 0.01)
    walls = WallSet((Wall(0, 0, 2.0, ((0.0, 1.0),), False, (), (0.0, 2.5), 100),
                     Wall(1, 1, 1.0, ((1.0, 3.0),), False, (), (0.0, 2.5), 100)), np.zeros((1, 1), np.int32))

    def best(plane_axis: int) -> int:
        frame = ManhattanFrame(True, "", -1, np.array([0.0, 0.0, 1.0]), np.eye(3), 1.2, -1, None,
                               np.array([plane_axis], np.int8), (), np.zeros(4))
        return int(best_wall_per_pixel(np.array([2.0]), np.array([[1.0, 0.5, 1.0]]), np.array([0]), planes, frame,
                                       walls, LayoutConfig(), 0.01)[0])

    assert best(AXIS_NONE) == -1  # by its fitted normal it agrees with neither wall
    assert best(AXIS_X) == 0  # put on x by the Manhattan stage, it is the wall x = 2's
