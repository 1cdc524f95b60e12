"""The mapper: trajectory error, the wall graph correcting drift, the plan, the map and eval commands."""

import dataclasses
import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from mapper.association import Landmark, associate, snap_axis
from mapper.config import AssociationConfig, GraphConfig, PlanConfig
from mapper.evaluation.plan import room_scores, wall_scores
from mapper.evaluation.trajectory import absolute_trajectory_error, rigid_alignment
from mapper.graph import WallGraph
from mapper.observe import WallObservation
from mapper.plan import WallEvidence, build_plan, union_intervals
from tests.test_cli import SPECS, assert_one_line_error, floorplan


def pose(yaw_deg, x, y, z=1.4, pitch_deg=-15.0):
    """world_from_camera: camera z forward at ``yaw`` (about world z), tilted down; world z up."""
    camera_to_level = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])  # camera (x right, y down, z fwd) -> world
    rotation = Rotation.from_euler("z", yaw_deg, degrees=True).as_matrix() @ camera_to_level \
        @ Rotation.from_euler("x", pitch_deg, degrees=True).as_matrix()
    out = np.eye(4)
    out[:3, :3], out[:3, 3] = rotation, (x, y, z)
    return out


def test_rigid_alignment_recovers_a_transform():
    rng = np.random.default_rng(0)
    points = rng.normal(size=(50, 3))
    truth = np.eye(4)
    truth[:3, :3] = Rotation.from_euler("zyx", [30, 5, -10], degrees=True).as_matrix()
    truth[:3, 3] = (1.0, -2.0, 0.5)
    moved = points @ truth[:3, :3].T + truth[:3, 3]
    assert np.allclose(rigid_alignment(points, moved), truth, atol=1e-9)


def test_ate_is_invariant_to_a_rigid_motion_and_pairs_by_time():
    stamps = np.arange(40) / 30.0
    gt = np.array([pose(3 * i, 0.05 * i, 0.02 * i) for i in range(40)])
    offset = pose(50, 3, -1)
    estimate = np.array([offset @ p for p in gt])
    estimate[:, :3, 3] += np.random.default_rng(1).normal(0, 0.01, (40, 3))
    error = absolute_trajectory_error(stamps + 0.005, estimate, stamps, gt)
    assert error.pairs == 40 and 0.005 < error.rmse_m < 0.02
    with pytest.raises(ValueError):
        absolute_trajectory_error(stamps + 10.0, estimate, stamps, gt)


# A 6 x 4 m room: walls x = 0 (normal +x), x = 6 (-x), y = 0 (+y), y = 4 (-y); a camera circling inside.
ROOM = [(0, +1.0, 0.0), (0, -1.0, 6.0), (1, +1.0, 0.0), (1, -1.0, 4.0)]  # (axis, sign of normal, coordinate)


def observe_walls(world_from_camera):
    """Exact wall planes (camera frame, n . x = d, normal toward the camera) of the room's four walls."""
    out = []
    camera_from_world = np.linalg.inv(world_from_camera)
    for index, (axis, sign, coordinate) in enumerate(ROOM):
        normal_w = np.zeros(3)
        normal_w[axis] = sign
        offset_w = sign * coordinate  # n . x = offset on the wall
        normal_c = camera_from_world[:3, :3] @ normal_w
        d_c = offset_w - normal_w @ world_from_camera[:3, 3]
        out.append((index, normal_w, normal_c, d_c))
    return out


@pytest.mark.parametrize("floor_landmark_keyframes", [0, 4], ids=["floor unary", "floor landmarks"])
def test_wall_graph_corrects_odometry_drift(floor_landmark_keyframes):
    truth = [pose(20 * k, 3 + 1.2 * np.cos(0.35 * k), 2 + 0.8 * np.sin(0.35 * k)) for k in range(18)]
    drift = np.eye(4)
    drift[:3, :3] = Rotation.from_euler("z", 1.5, degrees=True).as_matrix()  # 1.5 deg of yaw error per step
    drift[:3, 3] = (0.02, -0.01, 0.0)
    # Exact walls here: the sensor's own 3 cm, not the parser's.
    graph = WallGraph(GraphConfig(wall_distance_m=0.03, floor_landmark_keyframes=floor_landmark_keyframes))
    odometry_pose = truth[0].copy()
    odometry_poses = [odometry_pose.copy()]
    for k, world_from_camera in enumerate(truth):
        between = None
        if k:
            between = np.linalg.inv(truth[k - 1]) @ world_from_camera @ drift
            odometry_pose = odometry_pose @ between
            odometry_poses.append(odometry_pose.copy())
        guess = truth[0] if k == 0 else graph.pose(k - 1) @ between
        up_c = np.linalg.inv(world_from_camera)[:3, :3] @ np.array([0.0, 0.0, 1.0])
        graph.add_keyframe(k, guess, k - 1 if k else None, between, True, floor_c=(up_c, -world_from_camera[2, 3]),
                           walls=observe_walls(world_from_camera))
    optimized = graph.poses()
    graph_error = max(np.linalg.norm(optimized[k][:3, 3] - truth[k][:3, 3]) for k in range(18))
    odometry_error = max(np.linalg.norm(odometry_poses[k][:3, 3] - truth[k][:3, 3]) for k in range(18))
    assert odometry_error > 0.3  # the drift is real ...
    assert graph_error < 0.05  # ... and the walls take it out
    def tilt_deg(poses):  # the largest angle between a keyframe's up (seen from it) and the truth's
        return max(np.degrees(np.arccos(np.clip(poses[k][2, :3] @ truth[k][2, :3], -1, 1))) for k in range(18))

    # The drift turns the camera about its optical axis, which tilts it; the floor holds every keyframe
    # level, as a unary factor or as landmarks.
    assert tilt_deg(odometry_poses) > 5 and tilt_deg(optimized) < 2
    normal, offset = graph.floor()
    assert np.allclose(normal, [0, 0, 1]) and abs(offset) < 0.01  # the floor stays at z = 0
    for j, (axis, sign, coordinate) in enumerate(ROOM):
        normal, offset = graph.wall(j)
        assert abs(normal[axis] - sign) < 1e-3 and abs(offset - sign * coordinate) < 0.03


def test_association_matches_by_axis_offset_and_extent():
    world_from_camera = pose(0, 3, 2, pitch_deg=0.0)
    obs = WallObservation(np.array([0.0, 0.0, -1.0]), -2.0, np.array([[[-1.0, 1.4, 2.0], [1.0, 1.4, 2.0]]]),
                          (0.0, 2.5), 1000)
    config = AssociationConfig()
    axis, sign = snap_axis(world_from_camera[:3, :3] @ obs.normal_c, config.axis_tolerance_deg)
    assert (axis, sign) == (1, -1.0)  # the camera looks along +y at the wall y = 4
    landmark = Landmark(0, 1, -1.0)
    assert associate(obs, world_from_camera, [landmark], {0: -4.0}, lambda j: np.array([[1.0, 5.0]]), config)[0] == 0
    assert associate(obs, world_from_camera, [landmark], {0: -4.6}, lambda j: np.array([[1.0, 5.0]]), config)[0] is None
    assert associate(obs, world_from_camera, [landmark], {0: -4.0}, lambda j: np.array([[7.0, 9.0]]), config)[0] is None


def test_a_keyframe_turned_by_a_slip_is_turned_back_onto_its_walls():
    from mapper.association import manhattan_snap

    truth = pose(30.0, 3, 2, pitch_deg=-10.0)
    camera_from_world = np.linalg.inv(truth)[:3, :3]
    up_c = camera_from_world @ np.array([0.0, 0.0, 1.0])
    walls = (WallObservation(camera_from_world @ np.array([-1.0, 0.0, 0.0]), -2.0, np.zeros((0, 2, 3)), (0, 2.5), 900),
             WallObservation(camera_from_world @ np.array([0.0, -1.0, 0.0]), -3.0, np.zeros((0, 2, 3)), (0, 2.5), 400))
    slipped = truth.copy()
    slipped[:3, :3] = Rotation.from_euler("zx", [25.0, 2.0], degrees=True).as_matrix() @ truth[:3, :3]
    snapped = manhattan_snap(slipped, up_c, walls)
    assert np.allclose(snapped[:3, :3], truth[:3, :3], atol=1e-9) and np.allclose(snapped[:3, 3], truth[:3, 3])
    beyond = slipped.copy()  # past 45 degrees the nearest axis is the wrong one: turned by 90 degrees
    beyond[:3, :3] = Rotation.from_euler("z", 50.0, degrees=True).as_matrix() @ truth[:3, :3]
    wrong = manhattan_snap(beyond, up_c, walls)
    assert np.allclose(wrong[:3, :3], Rotation.from_euler("z", 90.0, degrees=True).as_matrix() @ truth[:3, :3])


def test_relocalize_moves_a_slipped_keyframe_back_onto_a_long_known_wall():
    from mapper.association import relocalize

    config = AssociationConfig()
    world_from_camera = pose(0, 3, 2, pitch_deg=0.0)  # looking along +y at the wall y = 4, 2 m ahead
    wall = WallObservation(np.array([0.0, 0.0, -1.0]), -2.0, np.array([[[-1.5, 1.4, 2.0], [1.5, 1.4, 2.0]]]),
                           (0.0, 2.5), 1000)
    landmarks = [Landmark(0, 1, -1.0), Landmark(1, 0, 1.0)]
    offsets = {0: -4.0, 1: 0.0}  # the wall y = 4 seen from below, and x = 0
    extents = {0: np.array([[0.5, 6.0]]), 1: np.array([[0.0, 4.0]])}
    slipped = world_from_camera.copy()
    slipped[1, 3] -= 0.5  # odometry slipped 0.5 m back, past the 0.3 m gate
    shift = relocalize((wall,), slipped, landmarks, offsets, extents.__getitem__, config)
    assert abs(shift[1] - 0.5) < 1e-9 and shift[0] == 0.0
    assert relocalize((wall,), world_from_camera, landmarks, offsets, extents.__getitem__, config).tolist() == [0, 0]
    short = WallObservation(wall.normal_c, -2.0, np.array([[[-0.3, 1.4, 2.0], [0.3, 1.4, 2.0]]]), (0.0, 2.5), 100)
    assert not relocalize((short,), slipped, landmarks, offsets, extents.__getitem__, config).any()  # 0.6 m: too little
    far = slipped.copy()
    far[1, 3] -= 0.6  # 1.1 m: beyond max_shift_m
    assert not relocalize((wall,), far, landmarks, offsets, extents.__getitem__, config).any()


def test_plan_snaps_corners_finds_the_door_and_the_room():
    def evidence(j, axis, sign, coordinate, stretches):
        return WallEvidence(j, axis, sign, sign * coordinate, np.array(stretches, float), frozenset({0, 1, 2}), 2.5)

    walls = [evidence(0, 0, 1.0, 0.0, [[0.3, 3.8]]), evidence(1, 0, -1.0, 6.0, [[0.2, 3.7]]),
             evidence(2, 1, 1.0, 0.0, [[0.25, 2.0], [2.9, 5.8]]),  # a 0.9 m door from x = 2 to 2.9
             evidence(3, 1, -1.0, 4.0, [[0.1, 5.7]])]
    fan = np.array([[0.0, 0.0], [6.0, 0.0], [6.0, 4.0], [0.0, 4.0]])
    plan = build_plan(walls, [fan], [(np.array([3.0, 2.0]), 2.6)], AssociationConfig(), PlanConfig())
    assert len(plan.walls) == 4
    ends = sorted(round(v, 3) for w in plan.walls for s in w.segments for v in s)
    assert {0.0, 4.0, 6.0} <= set(ends) and 0.3 not in ends  # every end moved onto a corner
    assert len(plan.doors) == 1 and abs(plan.doors[0].width - 0.9) < 1e-6 and plan.doors[0].axis == "x"
    assert len(plan.rooms) == 1 and abs(plan.rooms[0].area_m2 - 24.0) < 1.0 and plan.rooms[0].ceiling_height == 2.6
    building = {"walls": [{"id": 0, "segment": [0, 0, 0, 4], "normal": [1, 0]},
                          {"id": 1, "segment": [6, 0, 6, 4], "normal": [-1, 0]},
                          {"id": 2, "segment": [0, 0, 6, 0], "normal": [0, 1], "openings": [[2.0, 2.9, 0.0, 2.1]]},
                          {"id": 3, "segment": [0, 4, 6, 4], "normal": [0, -1]}],
                "rooms": [{"id": 0, "name": "room", "polygon": [[0, 0], [6, 0], [6, 4], [0, 4]]}]}
    seen = {"faces": [{"id": 0, "observed": [[0, 4]]}, {"id": 1, "observed": [[0, 4]]},
                      {"id": 2, "observed": [[0, 6]]}, {"id": 3, "observed": [[0, 6]]}]}  # a door is no wall to find
    scores = wall_scores(plan.to_dict(), building, seen)
    assert scores["wall_precision"] > 0.99 and scores["wall_recall"] > 0.99
    rooms = room_scores(plan.to_dict(), building, np.array([[3.0, 2.0]]))
    assert rooms["room_mean_iou"] > 0.95 and rooms["room_f1"] == 1.0


def test_union_intervals_closes_small_gaps_and_drops_slivers():
    assert union_intervals(np.array([[0, 1], [1.1, 2], [3, 3.1], [5, 6]]), 0.2, 0.2) == [[0, 2], [5, 6]]


def test_map_and_eval_end_to_end(tmp_path):
    sim, out = tmp_path / "sim", tmp_path / "map"
    assert floorplan("simulate", SPECS / "two_rooms.toml", "--out", sim, "--frames", 90).returncode == 0
    result = floorplan("map", sim, "--out", out, "--poses", "gt", "--every", 2)
    assert result.returncode == 0, result.stderr
    for name in ("floorplan.json", "floorplan.svg", "floorplan.dxf", "trajectory.txt", "summary.json",
                 "config.resolved.toml", "odometry_only/trajectory.txt"):
        assert (out / name).is_file(), name
    plan = json.loads((out / "floorplan.json").read_text())
    assert plan["schema"] == "floorplan/1" and plan["units"] == "m" and plan["walls"]
    for wall in plan["walls"]:
        assert abs(np.linalg.norm(wall["normal"]) - 1) < 1e-9 and wall["segments"]
    poses = [line for line in (out / "trajectory.txt").read_text().splitlines() if not line.startswith("#")]
    assert len(poses) == 45 and all(len(line.split()) == 8 for line in poses)
    scored = floorplan("eval", out, sim, "--json", tmp_path / "e.json")
    assert scored.returncode == 0, scored.stderr
    scores = json.loads((tmp_path / "e.json").read_text())["graph"]
    assert scores["ate_rmse_m"] < 0.02  # ground-truth poses: the graph barely moves them
    # Floors near what this 3 s look-around reaches (135 degrees of it: precision 1.00, recall 0.81, and one
    # room at IoU 0.49, its third wall barely in view; the tours before 85ab6d5 gave 0.95 / 0.82 / 0.55):
    assert scores["wall_precision"] > 0.9 and scores["wall_recall"] > 0.75
    assert scores["rooms_predicted"] >= 1 and scores["room_mean_iou"] > 0.4


def test_map_errors_are_one_line(tmp_path):
    assert_one_line_error(floorplan("map", tmp_path / "missing", "--out", tmp_path / "o"), "missing")
    from tests.conftest import make_tum

    folder = make_tum(tmp_path / "tum", n=3, groundtruth=False)
    assert_one_line_error(floorplan("map", folder, "--out", tmp_path / "o", "--poses", "gt"), "ground-truth")
    assert_one_line_error(floorplan("eval", tmp_path / "o", folder), "no trajectory.txt")


def test_a_wall_seen_through_is_furniture_and_is_dropped():
    def evidence(j, axis, sign, coordinate, stretches):
        return WallEvidence(j, axis, sign, sign * coordinate, np.array(stretches, float), frozenset({0, 1, 2}), 2.0)

    room = [evidence(0, 0, 1.0, 0.0, [[0, 4]]), evidence(1, 0, -1.0, 6.0, [[0, 4]]),
            evidence(2, 1, 1.0, 0.0, [[0, 6]]), evidence(3, 1, -1.0, 4.0, [[0, 6]])]
    cabinet = evidence(4, 0, -1.0, 4.0, [[1.0, 2.5]])  # a 1.5 m panel at x = 4 facing -x, inside the room
    fan = np.array([[1.0, 2.0], [6.0, 0.0], [6.0, 4.0]])  # from (1, 2) the floor up to the far wall x = 6
    cameras = [(np.array([1.0, 2.0]), None)] * 3
    plan = build_plan(room + [cabinet], [fan] * 3, cameras, AssociationConfig(), PlanConfig())
    assert len(plan.walls) == 4 and not any(w.normal == (-1.0, 0.0) and w.offset == -4.0 for w in plan.walls)
    # Floor behind it seen only by cameras on its far side (another room): a partition, it stays.
    behind = [(np.array([5.5, 2.0]), None)] * 3
    fan_behind = np.array([[5.5, 2.0], [4.0, 0.5], [4.0, 3.0]])
    kept = build_plan(room + [cabinet], [fan_behind] * 3, behind, AssociationConfig(), PlanConfig())
    assert len(kept.walls) == 5


def test_a_wall_seen_through_with_no_wall_behind_it_is_glass_and_stays():
    """The ICL living room's glazed balcony wall: the layout saw the balcony through it, but no wall stands
    behind it in the plan, so it is the room's wall and not furniture in front of one."""
    def evidence(j, axis, sign, coordinate, stretches):
        return WallEvidence(j, axis, sign, sign * coordinate, np.array(stretches, float), frozenset({0, 1, 2}), 2.0)

    three_walls = [evidence(0, 0, 1.0, 0.0, [[0, 4]]), evidence(2, 1, 1.0, 0.0, [[0, 4]]),
                   evidence(3, 1, -1.0, 4.0, [[0, 4]])]
    glass = evidence(4, 0, -1.0, 4.0, [[0.0, 4.0]])  # x = 4 facing -x, the balcony seen through it up to x = 6
    fan = np.array([[1.0, 2.0], [0.0, 0.0], [6.0, 0.0], [6.0, 4.0], [0.0, 4.0]])
    cameras = [(np.array([1.0, 2.0]), None)] * 3
    plan = build_plan(three_walls + [glass], [fan] * 3, cameras, AssociationConfig(), PlanConfig())
    assert any(w.normal == (-1.0, 0.0) and w.offset == -4.0 for w in plan.walls)
    assert len(plan.rooms) == 1 and 12.0 < plan.rooms[0].area_m2 < 16.5  # the room, not the balcony's 8 m^2
    # The balcony's own far wall found too: now the panel stands in front of a wall, and is furniture.
    balcony = evidence(1, 0, -1.0, 6.0, [[0, 4]])
    plan = build_plan(three_walls + [glass, balcony], [fan] * 3, cameras, AssociationConfig(), PlanConfig())
    assert not any(w.normal == (-1.0, 0.0) and w.offset == -4.0 for w in plan.walls)


def test_the_floor_seen_in_a_corner_is_no_room_but_a_room_seen_from_inside_is():
    """Two walls and the floor between them, open to the unseen rest of a room, are no room (the ICL living
    room's back wall and balcony wall); three walls with the camera on the open side are."""
    def evidence(j, axis, sign, coordinate, stretches):
        return WallEvidence(j, axis, sign, sign * coordinate, np.array(stretches, float), frozenset({0, 1, 2}), 2.5)

    corner = [evidence(0, 0, 1.0, 0.0, [[0.0, 4.0]]), evidence(1, 1, 1.0, 0.0, [[0.0, 4.0]])]
    cameras = [(np.array([2.0, 2.0]), None)] * 3
    # The triangle of floor between them, seen from (2, 2): two thirds of its outline is wall.
    fan = np.array([[2.0, 2.0], [0.0, 4.0], [0.0, 0.0], [4.0, 0.0]])
    assert build_plan(corner, [fan] * 3, cameras, AssociationConfig(), PlanConfig()).rooms == ()
    u_shape = corner + [evidence(2, 0, -1.0, 3.0, [[0.0, 4.0]])]
    fan = np.array([[1.5, 3.0], [3.0, 3.0], [3.0, 0.0], [0.0, 0.0], [0.0, 3.0]])  # seen from its open side
    rooms = build_plan(u_shape, [fan] * 3, [(np.array([1.5, 3.0]), None)] * 3, AssociationConfig(),
                       PlanConfig()).rooms
    assert len(rooms) == 1 and abs(rooms[0].area_m2 - 9.0) < 1.0


def test_frames_between_keyframes_share_the_correction_the_graph_made_at_the_next_one():
    """Odometry drifting 1 cm a frame (a slide in front of a blank wall), keyframe 10 put back by the graph:
    blended, the frames between lose the drift too; from the keyframe before only, they keep it."""
    from mapper.session import frame_poses

    odometry = [np.eye(4) for _ in range(13)]
    for i, pose in enumerate(odometry):
        pose[0, 3] = 0.01 * i
    anchors = [(0 if i < 10 else 10, np.linalg.inv(odometry[0 if i < 10 else 10]) @ odometry[i]) for i in range(13)]
    optimized = {0: np.eye(4), 10: np.eye(4)}  # the graph: the camera never moved
    keyframe_odometry = {0: odometry[0], 10: odometry[10]}
    args = (list(range(13)), anchors, odometry, optimized, keyframe_odometry, np.eye(4), 0)
    blended = np.array([pose[0, 3] for pose in frame_poses(*args, blend=True)])
    assert np.allclose(blended[:11], 0.0, atol=1e-12)
    assert np.allclose(blended[11:], [0.01, 0.02])  # after the last keyframe: odometry from it
    forward = np.array([pose[0, 3] for pose in frame_poses(*args, blend=False)])
    assert np.allclose(forward[:10], 0.01 * np.arange(10))


def test_blend_poses_slerps_the_rotation_and_lerps_the_translation():
    from scipy.spatial.transform import Rotation

    from mapper.poses import blend_poses

    first, second = np.eye(4), np.eye(4)
    second[:3, :3] = Rotation.from_euler("z", 90, degrees=True).as_matrix()
    second[:3, 3] = [2.0, 0.0, 0.0]
    middle = blend_poses(first, second, 0.25)
    assert np.allclose(Rotation.from_matrix(middle[:3, :3]).as_euler("xyz", degrees=True), [0, 0, 22.5])
    assert np.allclose(middle[:3, 3], [0.5, 0.0, 0.0])
    assert np.allclose(blend_poses(first, second, 1.0), second) and np.allclose(blend_poses(first, second, 0.0), first)


def test_a_link_loosened_in_height_only_lets_the_floor_place_the_height_and_still_holds_the_rest():
    """A keyframe's own floor 0.3 m off the height odometry gave it (a vertical slip): loosened along the
    vertical only, the link lets the floor put it at its height; a tight link would hold it (and tilt the
    floor); the horizontal stays the link's either way."""
    from mapper.config import GraphConfig
    from mapper.graph import WallGraph

    heights = {}
    for loose in (False, True):
        graph = WallGraph(GraphConfig())
        graph.add_keyframe(0, np.eye(4), floor_c=(np.array([0.0, 0.0, 1.0]), -1.4))
        step = np.eye(4)
        step[0, 3] = 1.0
        graph.add_keyframe(1, step, 0, step.copy(), True, 1.0, (np.array([0.0, 0.0, 1.0]), -1.1), [], 1.4,
                           loose_vertical=loose)
        position = graph.pose(1)[:3, 3]
        assert abs(position[0] - 1.0) < 0.01 and abs(position[1]) < 0.01
        heights[loose] = position[2]
    assert abs(heights[True] + 0.3) < 0.02 and heights[False] > -0.1


def test_odometry_follows_a_synthetic_walk():
    from mapper.config import OdometryConfig
    from mapper.odometry import RGBDOdometry
    from tests.conftest import synthetic_source

    source = synthetic_source("office_corridor.toml", 24, views="tour")
    odometry = RGBDOdometry(source.intrinsics, OdometryConfig())
    errors, previous = [], None
    for index in range(0, 24, 2):  # 15 Hz
        frame = source[index]
        step = odometry.track(frame)
        truth = source.ground_truth_pose(index)
        if previous is not None:
            relative = np.linalg.inv(previous) @ truth
            errors.append(np.linalg.norm((np.linalg.inv(relative) @ step.previous_from_current)[:3, 3]))
        previous = truth
    assert np.median(errors) < 0.005  # 5 mm per step at most (reached: 0.5 mm)


def test_a_parse_worker_maps_as_the_loop_does():
    import dataclasses

    from mapper.config import Config
    from mapper.session import map_sequence
    from tests.conftest import synthetic_source

    source = synthetic_source("two_rooms.toml", 40, views="tour")
    runs = []
    for workers in (0, 1):
        base = Config()
        config = dataclasses.replace(base, mapper=dataclasses.replace(base.mapper, parse_workers=workers))
        runs.append(map_sequence(source, config, "gt", every=2))
    in_loop, in_worker = runs
    assert in_loop.keyframes == in_worker.keyframes and len(in_loop.keyframes) > 3
    assert len(in_loop.plan.walls) == len(in_worker.plan.walls) > 0
    # BLAS threads and Open3D's reductions differ between processes: equal to well under a millimetre.
    assert np.abs(in_loop.world_from_camera - in_worker.world_from_camera).max() < 1e-4


def test_facing_a_blank_wall_keeps_the_predicted_slide_and_spin():
    from frame_parser.frame import CameraIntrinsics
    from mapper.odometry import alignment_information, geometric_degeneracy, keep_observable

    intrinsics = CameraIntrinsics(525.0, 525.0, 319.5, 239.5, 640, 480)
    wall = np.full((480, 640), 1.2)  # a wall 1.2 m ahead, filling the view
    assert geometric_degeneracy(wall, intrinsics) < 0.01
    information = alignment_information(wall, intrinsics)
    guess = pose(3.0, 0.01, 0.0, 0.0, pitch_deg=0.0) @ np.linalg.inv(pose(0.0, 0.0, 0.0, 0.0, pitch_deg=0.0))
    slide = np.eye(4)
    slide[:3, :3] = Rotation.from_euler("z", 2.0, degrees=True).as_matrix()  # spin about the wall's normal
    slide[:3, 3] = (0.05, -0.03, 0.02)  # slide along the wall (x, y) and a step toward it (z)
    aligned = guess @ slide
    kept = keep_observable(guess, aligned, information, 0.03)
    step = np.linalg.inv(guess) @ kept
    assert np.allclose(step[:2, 3], 0.0, atol=1e-3) and abs(step[2, 3] - 0.02) < 1e-3  # the step toward it stays
    assert np.allclose(step[:3, :3], np.eye(3), atol=1e-3)


@pytest.mark.parametrize("panel", [False, True])
def test_a_noisy_lone_wall_is_blind_sideways_with_cell_mean_normals(panel):
    """Kinect noise at 2.5 m tilts one-reading normals; cell means see the wall and floor for what they are."""
    from frame_parser.frame import CameraIntrinsics
    from mapper.odometry import alignment_information

    intrinsics = CameraIntrinsics(525.0, 525.0, 319.5, 239.5, 640, 480)
    rays_y = np.broadcast_to(((np.arange(480) - 239.5) / 525.0)[:, None], (480, 640))
    depth = np.minimum(2.5, np.where(rays_y > 0, 0.8 / np.maximum(rays_y, 1e-9), np.inf))
    if panel:  # a door leaf 1 m ahead on the left, parallel to the wall: its edges are no sideways evidence
        depth[:, :200] = np.minimum(depth[:, :200], 1.0)
    rng = np.random.default_rng(3)
    noisy = depth + rng.normal(0.0, 1.0, depth.shape) * 1.425e-3 * depth ** 2  # the Kinect's sigma_Z = c Z^2
    smooth = alignment_information(noisy, intrinsics, smooth=True)
    values, vectors = np.linalg.eigh(smooth[3:, 3:])
    assert values[0] < 0.005 and abs(vectors[0, 0]) > 0.99  # sliding along the wall: unseen
    raw = alignment_information(noisy, intrinsics)
    assert np.linalg.eigvalsh(raw[3:, 3:])[0] > 0.03  # what one reading per cell made of it


def _track_a_blind_wall(config, guesses: list, frames: int) -> list:
    """Odometry steps over a wall 3 m ahead and the floor 0.8 m below, where sliding along x changes nothing
    depth sees: ORB guesses as given (None: no features), dense alignment that pins z and keeps the start's x."""
    from frame_parser.frame import CameraIntrinsics, RGBDFrame
    from mapper.odometry import RGBDOdometry

    intrinsics = CameraIntrinsics(525.0, 525.0, 319.5, 239.5, 640, 480)
    rays_y = np.broadcast_to(((np.arange(480) - 239.5) / 525.0)[:, None], (480, 640))
    depth = np.minimum(3.0, np.where(rays_y > 0, 0.8 / np.maximum(rays_y, 1e-9), np.inf)).astype(np.float32)
    rgb = np.full((480, 640, 3), 128, np.uint8)
    odometry = RGBDOdometry(intrinsics, config)
    queue = iter(guesses)
    odometry._feature_guess = lambda frame: next(queue)

    def align(image, previous, start, method):
        aligned = start.copy()
        aligned[2, 3] = 0.0
        return aligned, 0.9

    odometry._align = align
    return [odometry.track(RGBDFrame(rgb, depth, intrinsics, index / 15.0, index)) for index in range(frames)]


def _slide_x(metres: float, toward_m: float = 0.0) -> np.ndarray:
    step = np.eye(4)
    step[0, 3], step[2, 3] = metres, toward_m
    return step


@pytest.mark.parametrize("confirm", [True, False])
def test_a_feature_guess_the_alignment_moved_does_not_decide_the_blind_motion(confirm):
    from mapper.config import OdometryConfig

    walk = _slide_x(0.03)  # 3 cm per frame along the wall (0.45 m/s at 15 Hz)
    wrong = _slide_x(0.10, 0.06)  # ORB matches on noise: 10 cm along the wall and 6 cm toward it
    steps = _track_a_blind_wall(OdometryConfig(confirm_features=confirm), [walk, walk, walk, wrong], 5)
    assert all(abs(step.previous_from_current[0, 3] - 0.03) < 1e-6 for step in steps[1:4])  # confirmed guesses
    last = steps[-1].previous_from_current
    assert abs(last[2, 3]) < 1e-6 and last[0, 3] == pytest.approx(0.03 if confirm else 0.10, abs=1e-3)


@pytest.mark.parametrize("steady", [True, False])
def test_a_blind_view_does_not_carry_on_a_slide_that_was_a_surprise(steady):
    """One step slid along a blank wall (confirmed features, 9 cm off the walk); the next blind frame's motion."""
    from mapper.config import OdometryConfig

    config = OdometryConfig(steady_prior=steady)
    walk, slide = _slide_x(0.03), _slide_x(0.12)  # along the wall: 3 cm a frame, then one step 9 cm further
    steps = _track_a_blind_wall(config, [walk, walk, walk, slide, None], 6)
    assert steps[4].previous_from_current[0, 3] == pytest.approx(0.12) and steps[4].doubtful  # the surprise itself
    expected = 0.03 if steady else 0.12  # the last trusted step's, or the slide's carried on
    assert steps[5].previous_from_current[0, 3] == pytest.approx(expected * config.blind_damping, abs=1e-6)


def test_tracking_depth_averages_agreeing_readings_and_keeps_edges():
    from mapper.odometry import block_mean_depth

    rng = np.random.default_rng(0)
    depth = np.full((480, 640), 2.0) + rng.normal(0.0, 0.01, (480, 640))
    depth[:, 321:] += 1.0  # a depth edge inside the blocks of columns 320-321
    depth[100, 100] = 0.0  # a missing reading
    halved = block_mean_depth(depth, (320, 240), 0.03)
    assert halved.shape == (240, 320) and halved.dtype == np.float32
    assert 0.004 < np.std(halved[:, :150]) < 0.006  # four readings: half the noise (0.01)
    edge = halved[:, 160]  # the blocks across the edge keep one reading, never a blend of 2 and 3 m
    assert np.all((np.abs(edge - 2.0) < 0.05) | (np.abs(edge - 3.0) < 0.05))
    assert abs(halved[50, 50] - 2.0) < 0.03  # three valid readings still average
    assert block_mean_depth(np.zeros((480, 640)), (320, 240), 0.03).max() == 0.0
    odd = block_mean_depth(depth, (200, 150), 0.03)  # not half size: nearest neighbour
    assert odd.shape == (150, 200)


def test_a_doorway_seen_through_is_cut_out_of_the_wall():
    from mapper.observe import _seen_through
    from mapper.plan import subtract_intervals

    floor_z = -1.4  # camera 1.4 m above the floor, wall x = 2 ahead, a doorway from y = 0.5 to 1.4
    y, z = np.meshgrid(np.arange(-1.0, 3.0, 0.01), np.arange(floor_z + 0.1, floor_z + 0.65, 0.05))
    on_wall = np.stack([np.full(y.size, 2.0), y.ravel(), z.ravel()], axis=1)
    in_door = (on_wall[:, 1] > 0.5) & (on_wall[:, 1] < 1.4)
    points = np.where(in_door[:, None], on_wall * 2.0, on_wall)  # through the door the rays reach x = 4
    through = _seen_through(points, 0, 2.0, floor_z, (0.05, 0.7))
    assert len(through) == 1 and abs(through[0][0] - 0.5) <= 0.05 and abs(through[0][1] - 1.4) <= 0.05
    assert _seen_through(on_wall, 0, 2.0, floor_z, (0.05, 0.7)) == []  # a closed wall
    pieces = subtract_intervals([[-1.0, 3.0]], [list(t) for t in through])
    assert len(pieces) == 2 and 0.85 <= pieces[1][0] - pieces[0][1] <= 1.0  # the layout's wall keeps a door


def test_a_partition_seen_over_is_not_a_wall_but_a_wall_leaving_the_image_is():
    from mapper.observe import _seen_through

    floor_z = -1.4  # camera 1.4 m above the floor; a 1.6 m partition at x = 2 from y = -0.5 to 0.9, a wall at x = 4
    y, z = np.meshgrid(np.arange(-1.0, 1.5, 0.01), np.arange(floor_z + 0.1, floor_z + 2.5, 0.05))
    rays = np.stack([np.ones(y.size), y.ravel() / 2.0, z.ravel() / 2.0], axis=1)  # through (2, y, z)
    hits_partition = (np.abs(rays[:, 1] * 2.0 - 0.2) < 0.7) & (rays[:, 2] * 2.0 - floor_z <= 1.6)
    points = rays * np.where(hits_partition, 2.0, 4.0)[:, None]
    over = _seen_through(points, 0, 2.0, floor_z, (1.6 + 0.1, 1.6 + 0.7))
    assert len(over) == 1 and over[0][0] <= -0.5 and over[0][1] >= 0.9  # all of it (and the open space beside)
    # A wall whose pixels end at the image's top edge (no rays above it): nothing seen over.
    in_view = points[:, 2] - floor_z <= 1.6 + 2e-3
    wall = rays[in_view] * 2.0
    assert _seen_through(wall, 0, 2.0, floor_z, (1.6 + 0.1, 1.6 + 0.7)) == []


def test_a_wall_end_snaps_to_the_nearest_perpendicular_wall():
    from mapper.plan import _snap_corners

    def evidence(axis, sign, coordinate):
        return WallEvidence(0, axis, sign, sign * coordinate, np.zeros((0, 2)), frozenset({0}), 2.5)

    wall = [evidence(1, 1.0, 0.0), 0.0, [[-0.05, 4.0]]]  # along x, its west end 5 cm past x = 0
    lines = [wall, [evidence(0, 1.0, 0.0), 0.0, [[0.0, 3.0]]],  # the room's west wall
             [evidence(0, 1.0, 0.45), 0.45, [[0.3, 1.0]]]]  # a cabinet's face 0.45 m in, also within reach
    _snap_corners(lines, 0.5)
    assert wall[2][0][0] == 0.0  # onto the corner, not onto the cabinet


def _walled_room(top_m: float) -> tuple[list, np.ndarray]:
    """The four walls (measured up to ``top_m``) of a 6 x 4 m room and the floor a keyframe saw in it."""
    def evidence(j, axis, sign, coordinate, stretches):
        return WallEvidence(j, axis, sign, sign * coordinate, np.array(stretches, float), frozenset({0, 1, 2}), top_m)

    walls = [evidence(0, 0, 1.0, 0.0, [[0.0, 4.0]]), evidence(1, 0, -1.0, 6.0, [[0.0, 4.0]]),
             evidence(2, 1, 1.0, 0.0, [[0.0, 6.0]]), evidence(3, 1, -1.0, 4.0, [[0.0, 6.0]])]
    return walls, np.array([[0.0, 0.0], [6.0, 0.0], [6.0, 4.0], [0.0, 4.0]])


def test_a_room_whose_ceiling_few_keyframes_saw_takes_the_buildings():
    walls, fan = _walled_room(2.5)
    # Inside the room one keyframe under the door saw its lintel (2.12 m); elsewhere three saw the 2.65 m ceiling.
    cameras = [(np.array([3.0, 2.0]), 2.12)] + [(np.array([20.0, 20.0 + k]), 2.65) for k in range(3)]
    plan = build_plan(walls, [fan], cameras, AssociationConfig(), PlanConfig())
    assert len(plan.rooms) == 1 and plan.rooms[0].ceiling_height == 2.65
    trusting = build_plan(walls, [fan], cameras, AssociationConfig(), PlanConfig(min_ceiling_readings=1))
    assert trusting.rooms[0].ceiling_height == 2.65  # 2.12 is lower than the room's walls reach: no ceiling
    low_walls, _ = _walled_room(2.0)
    trusting = build_plan(low_walls, [fan], cameras, AssociationConfig(), PlanConfig(min_ceiling_readings=1))
    assert trusting.rooms[0].ceiling_height == 2.12


def test_a_window_head_seen_from_below_is_not_the_rooms_ceiling():
    walls, fan = _walled_room(2.4)
    # Three keyframes at the room's centre took a window's head (2.1 m) for the ceiling; the walls reach 2.4 m.
    cameras = [(np.array([3.0, 2.0]), 2.1)] * 3 + [(np.array([20.0, 20.0 + k]), 2.7) for k in range(5)]
    plan = build_plan(walls, [fan], cameras, AssociationConfig(), PlanConfig())
    assert len(plan.rooms) == 1 and plan.rooms[0].ceiling_height == 2.7
    cameras += [(np.array([3.5, 2.0]), 2.71), (np.array([2.5, 2.0]), 2.69), (np.array([3.0, 1.0]), 2.7)]
    assert build_plan(walls, [fan], cameras, AssociationConfig(), PlanConfig()).rooms[0].ceiling_height == 2.7
    # Every reading in the building a door's head (a 2.95 m ceiling is out of view from eye height):
    # the room's tallest wall, not the door heads' 2.05 m.
    heads = [(np.array([3.0, 2.0]), 2.05)] * 3 + [(np.array([20.0, 20.0 + k]), 2.05) for k in range(5)]
    assert build_plan(walls, [fan], heads, AssociationConfig(), PlanConfig()).rooms[0].ceiling_height == 2.4


def test_furniture_standing_free_of_the_walls_is_dropped_but_a_reveal_stays():
    def evidence(j, axis, sign, coordinate, stretches):  # all of it measured (no corner snap shortens it)
        return WallEvidence(j, axis, sign, sign * coordinate, np.array(stretches, float), frozenset({0, 1, 2}), 2.5,
                            measured=np.array(stretches, float))

    room = [evidence(0, 0, 1.0, 0.0, [[0.0, 4.0]]), evidence(1, 0, -1.0, 6.0, [[0.0, 4.0]]),
            evidence(2, 1, 1.0, 0.0, [[0.0, 2.0], [2.9, 6.0]]),  # a door from x = 2 to 2.9
            evidence(3, 1, -1.0, 4.0, [[0.0, 6.0]])]
    reveal = evidence(4, 0, 1.0, 2.9, [[-0.25, 0.0]])  # the door's jamb, at the end of the wall's piece
    cabinet = [evidence(5, 1, -1.0, 2.0, [[2.0, 2.6]]), evidence(6, 0, 1.0, 2.6, [[2.0, 2.3]])]  # an L, 0.9 m
    side = evidence(7, 0, -1.0, 4.5, [[0.0, 0.5]])  # 0.5 m off the inside of the south wall, its end free
    fan = np.array([[0.0, 0.0], [6.0, 0.0], [6.0, 4.0], [0.0, 4.0]])
    cameras = [(np.array([3.0, 3.0]), 2.6)]

    def lines(config):
        plan = build_plan(room + [reveal] + cabinet + [side], [fan], cameras, AssociationConfig(), config)
        return {(w.normal, round(w.offset, 6)) for w in plan.walls}

    kept = lines(PlanConfig())
    assert ((1.0, 0.0), 2.9) in kept and len(kept) == 5  # the room and the reveal
    assert ((0.0, -1.0), -2.0) in lines(PlanConfig(min_group_m=0.0))  # the cabinet, kept without the rule
    assert ((-1.0, 0.0), -4.5) in lines(PlanConfig(max_stub_m=0.0))  # the side, kept without the rule


def test_a_cabinet_against_a_wall_is_dropped_front_and_sides_but_a_wide_jog_stays():
    def evidence(j, axis, sign, coordinate, stretches):
        return WallEvidence(j, axis, sign, sign * coordinate, np.array(stretches, float), frozenset({0, 1, 2}), 2.5,
                            measured=np.array(stretches, float))

    room = [evidence(0, 0, 1.0, 0.0, [[0.0, 4.0]]), evidence(1, 0, -1.0, 6.0, [[0.0, 4.0]]),
            evidence(2, 1, 1.0, 0.0, [[0.0, 6.0]]), evidence(3, 1, -1.0, 4.0, [[0.0, 6.0]])]
    # A cabinet 0.8 m wide and 0.5 m deep against the north wall y = 4, whose line the keyframes saw
    # (or the layout inferred) behind it: its front and its two sides.
    cabinet = [evidence(4, 1, -1.0, 3.5, [[1.0, 1.8]]), evidence(5, 0, -1.0, 1.0, [[3.5, 4.0]]),
               evidence(6, 0, 1.0, 1.8, [[3.5, 4.0]])]
    jog = evidence(7, 1, -1.0, 3.4, [[3.5, 4.7]])  # 1.2 m wide: a chimney breast's face, say
    fan = np.array([[0.0, 0.0], [6.0, 0.0], [6.0, 4.0], [0.0, 4.0]])
    cameras = [(np.array([3.0, 1.0]), 2.6)]

    def lines(config):
        plan = build_plan(room + cabinet + [jog], [fan], cameras, AssociationConfig(), config)
        return {(w.normal, round(w.offset, 6)) for w in plan.walls}

    kept = lines(PlanConfig())
    assert ((0.0, -1.0), -3.5) not in kept  # the front
    assert ((-1.0, 0.0), -1.0) not in kept and ((1.0, 0.0), 1.8) not in kept  # its sides, left free
    assert ((0.0, -1.0), -3.4) in kept and ((0.0, -1.0), -4.0) in kept  # the wide jog and the wall behind
    off = lines(PlanConfig(furniture_front_m=(0.0, 0.0)))
    assert {((0.0, -1.0), -3.5), ((-1.0, 0.0), -1.0), ((1.0, 0.0), 1.8)} <= off


def test_a_corner_snap_does_not_cut_measured_wall_at_a_t_junction():
    from mapper.plan import _snap_corners

    def evidence(axis, sign, coordinate, measured=((0.0, 0.0),)):
        return WallEvidence(0, axis, sign, sign * coordinate, np.zeros((0, 2)), frozenset({0}), 2.5,
                            measured=np.array(measured, float))

    # A corridor wall measured up to a door jamb at x = 2.6; a room's side wall behind it meets its line at 2.25.
    corridor = [evidence(1, 1.0, 0.0, [[0.0, 2.6]]), 0.0, [[0.0, 2.6]]]
    overshoot = [evidence(1, 1.0, 3.0, [[0.0, 2.33]]), 3.0, [[0.0, 2.33]]]  # an L-corner, 8 cm past
    side = [evidence(0, 1.0, 2.25), 2.25, [[-3.0, 3.1]]]
    _snap_corners([corridor, overshoot, side], 0.5)
    assert corridor[2][0] == [0.0, 2.6]  # the wall up to the jamb stays
    assert overshoot[2][0] == [0.0, 2.25]  # the overshoot snaps onto the corner


def test_a_wall_running_on_past_an_outside_corner_is_cut_back_but_not_past_a_partition():
    def evidence(j, axis, sign, coordinate, stretches):
        return WallEvidence(j, axis, sign, sign * coordinate, np.array(stretches, float), frozenset({0, 1, 2}), 2.5)

    room = [evidence(0, 0, 1.0, 0.0, [[0.0, 4.0]]), evidence(1, 0, -1.0, 6.0, [[0.0, 4.0]]),
            evidence(2, 1, 1.0, 0.0, [[-0.8, 6.9]]),  # runs on 0.8 m past x = 0 and 0.9 m past x = 6
            evidence(3, 1, -1.0, 4.0, [[0.0, 6.0]])]
    fan = np.array([[0.0, 0.0], [6.0, 0.0], [6.0, 4.0], [0.0, 4.0]])
    trim = PlanConfig(overhang_m=1.0)
    plan = build_plan(room, [fan], [(np.array([3.0, 2.0]), 2.6)], AssociationConfig(), trim)
    south = next(w for w in plan.walls if w.normal == (0.0, 1.0))
    assert [round(v, 6) for v in south.segments[0]] == [0.0, 0.0, 6.0, 0.0]
    untrimmed = build_plan(room, [fan], [(np.array([3.0, 2.0]), 2.6)], AssociationConfig(), PlanConfig(overhang_m=0.0))
    assert max(max(s[0], s[2]) for w in untrimmed.walls if w.normal == (0.0, 1.0) for s in w.segments) > 6.5
    # What keyframes measured on the wall's own pixels is not cut: only the layout's inference past the corner.
    measured = dataclasses.replace(room[2], measured=np.array([[-0.7, 2.0], [4.0, 6.8]]))
    kept = build_plan(room[:2] + [measured] + room[3:], [fan], [(np.array([3.0, 2.0]), 2.6)], AssociationConfig(), trim)
    south = next(w for w in kept.walls if w.normal == (0.0, 1.0))
    assert [round(v, 6) for v in south.segments[0]] == [-0.7, 0.0, 6.8, 0.0]
    # A partition at x = 3 with both faces: the long wall goes on into the next room.
    partition = [evidence(4, 0, -1.0, 2.925, [[0.0, 4.0]]), evidence(5, 0, 1.0, 3.075, [[0.0, 4.0]])]
    long_wall = [evidence(2, 1, 1.0, 0.0, [[0.0, 3.8]])]  # measured 0.8 m past the partition
    kept = build_plan(partition + long_wall, [fan], [(np.array([1.5, 2.0]), 2.6)], AssociationConfig(), trim)
    south = next(w for w in kept.walls if w.normal == (0.0, 1.0))
    assert abs(max(max(s[0], s[2]) for s in south.segments) - 3.8) < 1e-6


def test_a_wall_is_cut_across_the_end_of_an_inner_wall_that_meets_it_but_not_across_a_gap():
    def evidence(j, axis, sign, coordinate, stretches):
        return WallEvidence(j, axis, sign, sign * coordinate, np.array(stretches, float), frozenset({0, 1, 2}), 2.5)

    outer = [evidence(0, 1, 1.0, 0.0, [[0.0, 6.0]]), evidence(1, 1, -1.0, 4.0, [[0.0, 6.0]]),
             evidence(2, 0, 1.0, 0.0, [[0.0, 4.0]]), evidence(3, 0, -1.0, 6.0, [[0.0, 4.0]])]
    fans = [np.array([[0.0, 0.0], [2.9, 0.0], [2.9, 4.0], [0.0, 4.0]]),
            np.array([[3.1, 0.0], [6.0, 0.0], [6.0, 4.0], [3.1, 4.0]])]
    cameras = [(np.array([1.5, 2.0]), 2.6), (np.array([4.5, 2.0]), 2.6)]

    def south(faces, config=PlanConfig()):
        plan = build_plan(outer + faces, fans, cameras, AssociationConfig(), config)
        wall = next(w for w in plan.walls if w.normal == (0.0, 1.0))
        return sorted([round(min(s[0], s[2]), 3), round(max(s[0], s[2]), 3)] for s in wall.segments), plan

    inner = [evidence(4, 0, -1.0, 2.925, [[0.0, 4.0]]), evidence(5, 0, 1.0, 3.075, [[0.0, 4.0]])]  # 15 cm thick
    pieces, plan = south(inner)
    assert pieces == [[0.0, 2.925], [3.075, 6.0]] and len(plan.rooms) == 2 and not plan.doors
    assert south(inner, PlanConfig(abutting_wall_m=0.0))[0] == [[0.0, 6.0]]
    # Two faces that face each other (a gap's sides, 15 cm apart) are no wall: nothing is cut.
    facing = [evidence(4, 0, 1.0, 2.925, [[0.0, 1.0]]), evidence(5, 0, -1.0, 3.075, [[0.0, 1.0]])]
    assert south(facing)[0] == [[0.0, 6.0]]


def test_a_keyframe_without_floor_is_held_near_the_usual_camera_height():
    graph = WallGraph(GraphConfig())
    first = pose(0.0, 1.0, 1.0, z=1.4)
    up_c = np.linalg.inv(first)[:3, :3] @ np.array([0.0, 0.0, 1.0])
    graph.add_keyframe(0, first, floor_c=(up_c, -1.4), eye_height_m=1.4)
    sunk = pose(90.0, 1.5, 1.0, z=0.8)  # odometry lost 0.6 m of height facing a blank wall
    between = np.linalg.inv(first) @ sunk
    graph.add_keyframe(1, sunk, 0, between, False, eye_height_m=1.4)  # the link is loose: tracking failed
    assert abs(graph.pose(1)[2, 3] - 1.4) < 0.1
    off = WallGraph(GraphConfig(eye_height_m=0.0))
    off.add_keyframe(0, first, floor_c=(up_c, -1.4), eye_height_m=1.4)
    off.add_keyframe(1, sunk, 0, between, False, eye_height_m=1.4)
    assert abs(off.pose(1)[2, 3] - 0.8) < 0.05


@pytest.mark.parametrize("floor_landmark_keyframes", [0, 30], ids=["floor unary", "floor landmarks"])
def test_the_floor_places_a_keyframes_tilt_and_height_and_leaves_its_heading_and_position_alone(
        floor_landmark_keyframes):
    """The floor measures 3 of a pose's 6 directions (as a unary factor exactly; as a landmark too). The
    (loose) link puts a keyframe tilted 4 deg and 0.3 m too high; its floor takes the tilt and the height
    out. The heading and the horizontal position stay the link's, though the guess the floor factor is
    built at is 10 deg and 0.5 m away from them."""
    graph = WallGraph(GraphConfig(floor_landmark_keyframes=floor_landmark_keyframes))
    first = pose(0.0, 1.0, 1.0, z=1.4)
    up_c = np.linalg.inv(first)[:3, :3] @ np.array([0.0, 0.0, 1.0])
    graph.add_keyframe(0, first, floor_c=(up_c, -1.4))
    truth = pose(30.0, 2.0, 1.5, z=1.4)
    linked = truth.copy()
    linked[:3, :3] = Rotation.from_euler("x", 4.0, degrees=True).as_matrix() @ linked[:3, :3]
    linked[2, 3] += 0.3
    guess = pose(40.0, 2.5, 1.5, z=1.7)
    truth_up_c = np.linalg.inv(truth)[:3, :3] @ np.array([0.0, 0.0, 1.0])
    graph.add_keyframe(1, guess, 0, np.linalg.inv(first) @ linked, False, floor_c=(truth_up_c, -1.4))
    placed = graph.pose(1)
    assert abs(placed[2, 3] - 1.4) < 0.01 and np.allclose(placed[:2, 3], linked[:2, 3], atol=0.01)
    assert np.degrees(np.arccos(np.clip(placed[:3, 2] @ truth[:3, 2], -1, 1))) < 0.5  # the view axis: untilted
    normal, offset = graph.floor()
    assert np.allclose(normal, [0.0, 0.0, 1.0]) and abs(offset) < (1e-9 if floor_landmark_keyframes == 0 else 0.005)


def test_a_wall_measured_again_from_nearly_the_same_place_enters_the_graph_only_once_the_camera_moved():
    """60 keyframes 5 cm apart along a room: each wall gets a factor per 0.3 m of path (and one at least
    every 30 keyframes), not one per keyframe; the poses and walls come out as with every factor."""
    def run(spacing_m):
        graph = WallGraph(GraphConfig(wall_distance_m=0.03, tie_spacing_m=spacing_m))
        truth = [pose(10.0, 2.0 + 0.05 * k, 2.0) for k in range(60)]
        for k, world_from_camera in enumerate(truth):
            up_c = np.linalg.inv(world_from_camera)[:3, :3] @ np.array([0.0, 0.0, 1.0])
            between = None if not k else np.linalg.inv(truth[k - 1]) @ world_from_camera
            graph.add_keyframe(k, world_from_camera, k - 1 if k else None, between, True,
                               floor_c=(up_c, -world_from_camera[2, 3]), walls=observe_walls(world_from_camera))
        return graph, truth

    thinned, truth = run(0.3)
    every, _ = run(0.0)
    # A wall measured thrice by one keyframe 1 m on (pieces of it): the first makes a factor, the others join it.
    before, onward = thinned.thinned, pose(10.0, 2.0 + 0.05 * 59 + 1.0, 2.0)
    first_wall = observe_walls(onward)[0]
    thinned.add_keyframe(60, onward, 59, np.linalg.inv(truth[-1]) @ onward, True, walls=[first_wall] * 3)
    thinned.settle()
    assert thinned.thinned - before == 2 and abs(thinned.wall(0)[1] - every.wall(0)[1]) < 0.01
    walls = len(ROOM)
    kept_per_wall = 60 - before / walls
    assert every.thinned == 0 and 8 <= kept_per_wall <= 11  # 3 m of path: a factor per 0.3 m
    for k in range(60):
        assert np.linalg.norm(thinned.pose(k)[:3, 3] - truth[k][:3, 3]) < 0.01
    for j in range(walls):
        assert abs(thinned.wall(j)[1] - every.wall(j)[1]) < 0.01


def test_the_offsets_of_thinned_measurements_are_pooled_so_a_wall_keeps_the_information_of_all_of_them():
    """60 keyframes 5 cm apart, each wall's offset measured with 4 cm of noise (8 draws): thinned to one
    factor per 0.3 m, the walls' offsets are as good as with a factor per measurement (1.4 cm RMS) once the
    left-out offsets are pooled into the factors they were thinned onto (1.1 cm), and worse when they are
    dropped (2.5 cm)."""
    def offset_errors_m(noise, **graph_config):
        graph = WallGraph(GraphConfig(wall_distance_m=0.04, **graph_config))
        truth = [pose(10.0, 2.0 + 0.05 * k, 2.0) for k in range(60)]
        for k, world_from_camera in enumerate(truth):
            up_c = np.linalg.inv(world_from_camera)[:3, :3] @ np.array([0.0, 0.0, 1.0])
            between = None if not k else np.linalg.inv(truth[k - 1]) @ world_from_camera
            walls = [(j, axis, normal_c, d + noise[k, j]) for j, axis, normal_c, d in observe_walls(world_from_camera)]
            graph.add_keyframe(k, world_from_camera, k - 1 if k else None, between, True,
                               floor_c=(up_c, -world_from_camera[2, 3]), walls=walls)
        graph.settle()
        return [graph.wall(j)[1] - sign * coordinate for j, (axis, sign, coordinate) in enumerate(ROOM)]

    errors = {"every": [], "pooled": [], "dropped": []}
    for seed in range(8):
        noise = np.random.default_rng(seed).normal(0.0, 0.04, size=(60, len(ROOM)))
        errors["every"] += offset_errors_m(noise, tie_spacing_m=0.0)
        errors["pooled"] += offset_errors_m(noise)
        errors["dropped"] += offset_errors_m(noise, thinned_offset=False)
    rms = {name: float(np.sqrt(np.mean(np.square(values)))) for name, values in errors.items()}
    assert rms["pooled"] < 1.2 * rms["every"] and rms["dropped"] > 1.5 * rms["every"], rms


def test_a_camera_turning_on_the_spot_keeps_its_heading_from_walls_whose_measurements_were_thinned():
    """12 keyframes turning 15 deg each on the spot, odometry over-turning 1.5 deg a step: the walls'
    measurements after the first are thinned (no travel), yet their normals still hold the heading, as
    well as every measurement in the graph does (2.2 deg at the newest keyframe, against 16 without)."""
    drift = np.eye(4)
    drift[:3, :3] = Rotation.from_euler("y", 1.5, degrees=True).as_matrix()  # camera y is down: a yaw error

    def last_heading_error_deg(thinned_direction, spacing_m=0.3):
        graph = WallGraph(GraphConfig(thinned_direction=thinned_direction, tie_spacing_m=spacing_m))
        truth = [pose(15.0 * k, 3.0, 2.0) for k in range(12)]
        for k, world_from_camera in enumerate(truth):
            up_c = np.linalg.inv(world_from_camera)[:3, :3] @ np.array([0.0, 0.0, 1.0])
            between = None if not k else np.linalg.inv(truth[k - 1]) @ world_from_camera @ drift
            guess = world_from_camera if not k else graph.pose(k - 1) @ between
            graph.add_keyframe(k, guess, k - 1 if k else None, between, True,
                               floor_c=(up_c, -world_from_camera[2, 3]), walls=observe_walls(world_from_camera))
        assert graph.thinned == (11 * len(ROOM) if spacing_m else 0)
        view, true_view = graph.pose(11)[:3, 2], truth[11][:3, 2]
        return float(np.degrees(np.arccos(np.clip(view[:2] @ true_view[:2] / np.linalg.norm(view[:2])
                                                  / np.linalg.norm(true_view[:2]), -1, 1))))

    every = last_heading_error_deg(False, 0.0)
    assert every < 3.0 and abs(last_heading_error_deg(True) - every) < 0.5
    assert last_heading_error_deg(False) > 10.0


def test_two_landmarks_that_converge_onto_one_wall_are_merged():
    from mapper.config import MapperConfig
    from mapper.session import _merge_converged

    graph = WallGraph(GraphConfig())
    landmarks = [Landmark(0, 1, -1.0), Landmark(1, 1, -1.0)]  # the wall y = 4 seen from below, twice
    for k, (x, j) in enumerate([(3.0, 0), (3.6, 1)]):
        world_from_camera = pose(90.0, x, 2.0, pitch_deg=0.0)  # looking along +y
        camera_from_world = np.linalg.inv(world_from_camera)
        normal_c = camera_from_world[:3, :3] @ np.array([0.0, -1.0, 0.0])
        obs = WallObservation(normal_c, -2.0, (np.array([[[x - 1, 4.0, 0], [x + 1, 4.0, 0]]]) @ camera_from_world[:3, :3].T
                                               + camera_from_world[:3, 3]), (0.0, 2.5), 1000)
        up_c = camera_from_world[:3, :3] @ np.array([0.0, 0.0, 1.0])
        graph.add_keyframe(k, world_from_camera, k - 1 if k else None,
                           None if not k else np.linalg.inv(pose(90.0, 3.0, 2.0, pitch_deg=0.0)) @ world_from_camera,
                           True, floor_c=(up_c, -1.4), walls=[(j, np.array([0.0, -1.0, 0.0]), normal_c, -2.0)])
        landmarks[j].observations.append((k, obs))
    assert _merge_converged(graph, landmarks, {1}, MapperConfig()) == 1
    assert landmarks[1].merged_into == 0 and len(landmarks[0].observations) == 2 and not landmarks[1].observations
    normal, offset = graph.wall(0)
    assert abs(offset * normal[1] - 4.0) < 0.02  # the merged wall stays where both saw it


def test_odometry_follows_a_sudden_change_of_direction_instead_of_coasting_on_the_old_one():
    """At 30 Hz the tour turns its walking direction within one frame in front of a far wall (a yaw-slide
    ambiguity): the stale constant-velocity prediction must not be coasted onto, frame after frame."""
    from mapper.config import OdometryConfig
    from mapper.odometry import RGBDOdometry
    from mapper.sources.synthetic.building import Building
    from mapper.sources.synthetic.tour import tour_length
    from tests.conftest import synthetic_source

    probe = synthetic_source("office_corridor.toml", 1, views="tour")
    frames = tour_length(Building(probe.spec), probe.config.simulation)  # 30 Hz
    source = synthetic_source("office_corridor.toml", frames, views="tour")
    odometry = RGBDOdometry(source.intrinsics, OdometryConfig())
    errors = []
    for index in range(2276, 2300):  # the turn is at frame 2286
        step = odometry.track(source[index])
        if index > 2276:
            relative = np.linalg.inv(source.ground_truth_pose(index - 1)) @ source.ground_truth_pose(index)
            errors.append(np.linalg.norm((np.linalg.inv(relative) @ step.previous_from_current)[:3, 3]))
    assert np.median(errors[10:]) < 0.005  # reached 1 mm; coasting on the old direction: 40 mm every frame


def test_odometry_keeps_the_answer_two_starts_agree_on_when_a_turn_starts():
    """synthetic:11 at 15 Hz, frame 426: the walker starts turning at 90 deg/s within one frame. Point-to-plane
    from the prediction and from rest agree on the true step; the hybrid alignment lands nearer the (stale)
    prediction with less support and must not win."""
    import dataclasses

    from mapper.config import Config, OdometryConfig
    from mapper.odometry import RGBDOdometry
    from mapper.sources.synthetic.building import Building
    from mapper.sources.synthetic.source import SyntheticSource, parse_synthetic
    from mapper.sources.synthetic.tour import tour_length

    spec, seed = parse_synthetic("synthetic:11")
    base = Config()
    sim = dataclasses.replace(base.simulation, fps=15.0, views="tour")
    sim = dataclasses.replace(sim, frames=tour_length(Building(spec), sim))
    source = SyntheticSource(spec, dataclasses.replace(base, simulation=sim), seed, "synthetic:11")
    odometry = RGBDOdometry(source.intrinsics, OdometryConfig())
    errors = {}
    for index in range(418, 431):
        step = odometry.track(source[index])
        if index > 418:
            relative = np.linalg.inv(source.ground_truth_pose(index - 1)) @ source.ground_truth_pose(index)
            errors[index] = np.linalg.norm((np.linalg.inv(relative) @ step.previous_from_current)[:3, 3])
    assert max(errors[k] for k in range(426, 431)) < 0.02  # reached 0.4 mm; nearer-the-prediction: 98-155 mm


def test_mapping_with_ground_truth_poses_skips_frames_that_have_none():
    """A gap in the ground truth: those frames are skipped and counted, not placed at the last known pose."""
    import dataclasses

    from mapper.config import Config
    from mapper.session import map_sequence
    from tests.conftest import synthetic_source

    source = synthetic_source("two_rooms.toml", 24, views="tour")
    known = source.ground_truth_pose
    source.ground_truth_pose = lambda index: None if 8 <= index < 12 else known(index)
    base = Config()
    config = dataclasses.replace(base, mapper=dataclasses.replace(base.mapper, parse_workers=0))
    result = map_sequence(source, config, "gt", every=2)
    assert [i for i in result.frame_indices if 8 <= i < 12] == []
    assert [s.index for s in source.skipped] == [8, 10] and "no ground-truth pose" in source.skipped[0].reason
    for index, pose in zip(result.frame_indices, result.world_from_camera):  # every frame placed where it was
        assert np.linalg.norm(pose[:3, 3] - (result.world_from_camera[0] @ np.linalg.inv(known(0)) @ known(index))[:3, 3]) < 0.01


def test_a_room_does_not_reach_past_the_outermost_walls():
    """Floor seen through a gap in an outer wall (an unmapped stretch, a window) stays out of the room."""
    def evidence(j, axis, sign, coordinate, stretches):
        return WallEvidence(j, axis, sign, sign * coordinate, np.array(stretches, float), frozenset({0, 1, 2}), 2.5)

    walls = [evidence(0, 0, 1.0, 0.0, [[0.0, 1.0], [3.0, 4.0]]),  # x = 0, a 2 m stretch never mapped
             evidence(1, 0, -1.0, 6.0, [[0.0, 4.0]]),
             evidence(2, 1, 1.0, 0.0, [[0.0, 6.0]]), evidence(3, 1, -1.0, 4.0, [[0.0, 6.0]])]
    fan = np.array([[5.0, 2.0], [6.0, 0.0], [0.0, 0.0], [-3.0, 1.0], [-3.0, 3.0], [0.0, 4.0], [6.0, 4.0]])
    plan = build_plan(walls, [fan] * 3, [(np.array([5.0, 2.0]), None)] * 3, AssociationConfig(), PlanConfig())
    assert len(plan.rooms) == 1
    polygon = np.array(plan.rooms[0].polygon)
    # 24 m^2 less the 2 m^2 behind the camera its fan leaves out (the triangle (5, 2), (6, 0), (6, 4)).
    assert polygon[:, 0].min() > -0.35 and abs(plan.rooms[0].area_m2 - 22.0) < 1.0
    # The outer wall's two stretches stay although the fan runs through them: no wall stands behind them.
    assert len(plan.walls) == 4


def test_clip_fan_cuts_rays_at_walls_but_not_through_gaps_or_at_the_camera():
    from mapper.plan import clip_fan

    walls = np.array([[0.0, 4.0, 3.0, 4.0],  # y = 4 from x = 0 to 3; a gap from 3 to 6
                      [-1.0, 0.1, 1.0, 0.1]])  # 0.1 m behind the camera's foot point: a misplaced camera
    fan = np.array([[0.0, 0.0], [0.0, 6.0], [6.0, 6.0], [0.0, -2.0]])
    clipped = clip_fan(fan, walls)
    assert np.allclose(clipped[0], [0.0, 0.0])
    assert np.allclose(clipped[1], [0.0, 4.0])  # through the wall: cut on it
    assert np.allclose(clipped[2], [6.0, 6.0])  # through the gap (crosses y = 4 at x = 4): kept
    assert np.allclose(clipped[3], [0.0, -2.0])  # does not cross
    assert np.allclose(clip_fan(np.array([[0.0, 0.0], [0.0, 1.0]]), walls)[1], [0.0, 1.0])  # 0.1 m: ignored


def test_floor_seen_through_a_wall_does_not_join_the_room():
    """A layout that missed a wall runs its fan through it; where the map has that wall, no floor lies behind.

    A 6 x 4 m room with a 2 x 1 m alcove in its top right corner whose left
    side the map never found: the fan that ran on through the room's top wall
    would reach the alcove round that missing side and the room would leak
    into the strip above its top wall.
    """
    def evidence(j, axis, sign, coordinate, stretches):
        return WallEvidence(j, axis, sign, sign * coordinate, np.array(stretches, float), frozenset({0, 1, 2}), 2.5)

    walls = [evidence(0, 0, 1.0, 0.0, [[0.0, 4.0]]), evidence(1, 0, -1.0, 6.0, [[0.0, 5.0]]),
             evidence(2, 1, 1.0, 0.0, [[0.0, 6.0]]), evidence(3, 1, -1.0, 4.0, [[0.0, 4.0]]),
             evidence(4, 1, -1.0, 5.0, [[4.0, 6.0]])]  # the alcove's far wall; its left side (x = 4) unmapped
    far = [[x, 5.8] for x in np.linspace(6.0, 0.0, 25)]
    through = np.array([[2.0, 2.0], [0.0, 0.0], [6.0, 0.0], *far, [0.0, 0.0]])  # one keyframe's layout missed the top wall
    room = np.array([[2.0, 2.0], [0.0, 0.0], [6.0, 0.0], [6.0, 4.0], [0.0, 4.0], [0.0, 0.0]])
    alcove = np.array([[5.0, 2.0], [6.0, 2.0], [6.0, 5.0], [4.0, 5.0], [4.0, 4.0]])  # seen through its opening
    cameras = [(np.array(xy), None) for xy in ([2.0, 2.0], [2.0, 2.0], [2.0, 2.0], [5.0, 2.0])]
    plan = build_plan(walls, [through, room, room, alcove], cameras, AssociationConfig(), PlanConfig())
    assert len(plan.rooms) == 1
    polygon = np.array(plan.rooms[0].polygon)
    left_of_alcove = polygon[polygon[:, 0] < 3.8]
    assert left_of_alcove[:, 1].max() < 4.2, polygon  # nothing above the top wall left of the alcove
    assert polygon[:, 1].max() > 4.8  # the alcove itself, seen through its opening, is the room's
    assert abs(plan.rooms[0].area_m2 - 26.0) < 1.5


def _height_check_config(height_slip_m: float, **association_changes):
    """Default config, parsing in-process, ground-truth links as loose as odometry's, the given height check
    (and any other ``mapper.association`` settings given)."""
    from mapper.config import Config

    base = Config()
    graph = dataclasses.replace(base.mapper.graph, gt_link_factor=1.0)
    association = dataclasses.replace(base.mapper.association, height_slip_m=height_slip_m, **association_changes)
    return dataclasses.replace(base, mapper=dataclasses.replace(base.mapper, parse_workers=0, graph=graph,
                                                                association=association))


def test_a_keyframe_whose_floor_disagrees_with_its_height_is_put_back_at_the_measured_height():
    """Poses that sink 0.4 m at frame 12 (an odometry slip): the keyframes' own floors lift the camera back."""
    from mapper.session import map_sequence
    from tests.conftest import synthetic_source

    source = synthetic_source("two_rooms.toml", 24, views="tour")
    known = source.ground_truth_pose

    def sunk(index):
        moved = known(index).copy()
        moved[2, 3] -= 0.4 if index >= 12 else 0.0
        return moved

    source.ground_truth_pose = sunk
    runs = {}
    for height_slip_m in (0.1, 0.0):
        runs[height_slip_m] = map_sequence(source, _height_check_config(height_slip_m), "gt", every=2)
    for height_slip_m, result in runs.items():
        first = result.world_from_camera[0] @ np.linalg.inv(known(0))  # world_from_truth
        errors = [abs((first @ known(index))[2, 3] - pose[2, 3])
                  for index, pose in zip(result.frame_indices, result.world_from_camera) if index >= 12]
        if height_slip_m > 0:
            assert max(errors) < 0.05 and result.corrections["lifted"] >= 1
        else:
            assert min(errors) > 0.3 and result.corrections["lifted"] == 0  # without: the slip stays


def test_floor_behind_a_wall_of_the_plan_counts_where_several_keyframes_saw_it_there():
    """The layout infers walls behind furniture: a cabinet the plan kept as a wall casts no shadow on the room
    when two keyframes saw the floor behind it, but does when only one did (that one may have missed a wall)."""
    from mapper.plan import PlanWall, _rooms

    walls = [PlanWall(0, (1.0, 0.0), 0.0, ((0.0, 0.0, 0.0, 4.0),), (0.0, 2.5), 3),
             PlanWall(1, (-1.0, 0.0), -6.0, ((6.0, 0.0, 6.0, 4.0),), (0.0, 2.5), 3),
             PlanWall(2, (0.0, 1.0), 0.0, ((0.0, 0.0, 6.0, 0.0),), (0.0, 2.5), 3),
             PlanWall(3, (0.0, -1.0), -4.0, ((0.0, 4.0, 6.0, 4.0),), (0.0, 2.5), 3),
             PlanWall(4, (0.0, -1.0), -2.0, ((1.0, 2.0, 2.0, 2.0),), (0.0, 1.9), 3)]  # a cabinet's face
    fan = np.array([[1.5, 0.5], [0.0, 0.0], [6.0, 0.0], *[[x, 4.0] for x in np.linspace(6.0, 0.0, 25)], [0.0, 0.0]])
    cameras = [(np.array([1.5, 0.5]), None)] * 2
    twice = _rooms(walls, [fan, fan], cameras, PlanConfig())
    once = _rooms(walls, [fan], cameras[:1], PlanConfig())
    assert len(twice) == 1 and abs(twice[0].area_m2 - 24.0) < 1.0
    assert len(once) == 1 and once[0].area_m2 < 24.0 - 2.0  # the 3.3 m^2 behind the cabinet, seen once


def _floors_read_lower_from_frame_8(monkeypatch, metres: float) -> None:
    """Every keyframe parse from frame 8 on measures the camera ``metres`` lower above its floor."""
    import mapper.keyframe_parsing as keyframe_parsing

    parse = keyframe_parsing.parse_keyframe

    def lowered(frame, config, stages=False):
        observation, *rest = parse(frame, config, stages)
        if observation is not None and frame.index >= 8:
            observation = dataclasses.replace(observation, camera_height_m=observation.camera_height_m - metres)
        return (observation, *rest)

    monkeypatch.setattr(keyframe_parsing, "parse_keyframe", lowered)


def test_a_desk_top_taken_for_the_floor_does_not_drag_the_camera_down(monkeypatch):
    """Keyframes from frame 8 on read a desk top 0.75 m up as their floor (the real floor out of view): left out."""
    from mapper.session import map_sequence
    from tests.conftest import synthetic_source

    _floors_read_lower_from_frame_8(monkeypatch, 0.75)
    source = synthetic_source("two_rooms.toml", 36, views="tour")  # keyframes 12, 22 (no floor in view), 30
    worst = {}
    for height_slip_m in (0.1, 0.0):
        result = map_sequence(source, _height_check_config(height_slip_m), "gt", every=2)
        first = result.world_from_camera[0] @ np.linalg.inv(source.ground_truth_pose(0))
        worst[height_slip_m] = max(abs((first @ source.ground_truth_pose(index))[2, 3] - pose[2, 3])
                                   for index, pose in zip(result.frame_indices, result.world_from_camera))
        assert (result.corrections["floor_dropped"] >= 2) == (height_slip_m > 0)
    assert worst[0.1] < 0.02 and worst[0.0] > 0.05  # without: dragged down 10 cm within two keyframes


@pytest.mark.parametrize("misread_floor_m", [0.2, 0.0])
def test_a_camera_lowered_a_little_is_believed_not_taken_for_a_desk_top(monkeypatch, misread_floor_m):
    """From frame 8 on every keyframe's floor says the camera is 0.15 m lower than its poses (which stay high):
    a person lowering the camera, odometry missing it. Within misread_floor_m the floor is believed."""
    from mapper.session import map_sequence
    from tests.conftest import synthetic_source

    _floors_read_lower_from_frame_8(monkeypatch, 0.15)
    source = synthetic_source("two_rooms.toml", 24, views="tour")
    result = map_sequence(source, _height_check_config(0.1, misread_floor_m=misread_floor_m), "gt", every=2)
    first = result.world_from_camera[0] @ np.linalg.inv(source.ground_truth_pose(0))
    drops = [(first @ source.ground_truth_pose(index))[2, 3] - pose[2, 3]
             for index, pose in zip(result.frame_indices, result.world_from_camera) if index >= 12]
    if misread_floor_m > 0:
        assert result.corrections["floor_dropped"] == 0 and result.corrections["lifted"] >= 1
        assert min(drops) > 0.1  # put at the height its floor measured
    else:
        assert result.corrections["floor_dropped"] >= 1 and max(drops) < 0.05  # the old rule: a desk top


@pytest.mark.parametrize("misfit_tilt_deg", [5.0, 0.0])
def test_a_parse_on_a_tilted_sliver_of_floor_is_left_out_walls_and_all(monkeypatch, misfit_tilt_deg):
    """Frames 8-13 parse as on a sliver of floor fitted 17 degrees off: the floor, and every wall built on
    it, tilted, the camera 0.7 m 'higher' (synthetic:2's frame 176). Left out, the track keeps its tilt."""
    import mapper.keyframe_parsing as keyframe_parsing
    from mapper.session import map_sequence
    from tests.conftest import synthetic_source

    parse = keyframe_parsing.parse_keyframe
    c, s = np.cos(np.radians(17.0)), np.sin(np.radians(17.0))
    tilt = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])  # about the camera's x axis

    def misfit(frame, config, stages=False):
        observation, *rest = parse(frame, config, stages)
        if observation is not None and 8 <= frame.index <= 13:
            walls = tuple(dataclasses.replace(w, normal_c=tilt @ w.normal_c, extent_c=w.extent_c @ tilt.T,
                                              through_c=w.through_c @ tilt.T, measured_c=w.measured_c @ tilt.T)
                          for w in observation.walls)
            observation = dataclasses.replace(observation, floor_normal_c=tilt @ observation.floor_normal_c,
                                              camera_height_m=observation.camera_height_m + 0.7, walls=walls)
        return (observation, *rest)

    monkeypatch.setattr(keyframe_parsing, "parse_keyframe", misfit)
    source = synthetic_source("two_rooms.toml", 24, views="tour")
    result = map_sequence(source, _height_check_config(0.1, misfit_tilt_deg=misfit_tilt_deg), "odometry", every=2)
    first = result.world_from_camera[0] @ np.linalg.inv(source.ground_truth_pose(0))
    tilts = [np.degrees(np.arccos(np.clip(((first @ source.ground_truth_pose(i))[:3, 2] @ pose[:3, 2]), -1, 1)))
             for i, pose in zip(result.frame_indices, result.world_from_camera)]
    if misfit_tilt_deg > 0:
        assert result.corrections["misfit"] >= 1
        assert any(reason.startswith("floor misfit") for _, reason in result.parse_failures)
        assert max(tilts) < 2.0  # 0.2 deg; without the check 16.8
    else:
        assert result.corrections["misfit"] == 0 and max(tilts) > 5.0  # the tilted walls turned the track


def test_a_doorway_between_two_landmarks_of_one_wall_separates_rooms():
    """The pieces either side of a door are two landmarks 4 cm apart (one placed after a slip): still a door."""
    from mapper.plan import PlanWall, doorways

    walls = [PlanWall(0, (0.0, 1.0), 0.0, ((0.0, 0.0, 2.0, 0.0),), (0.0, 2.5), 3),
             PlanWall(1, (0.0, 1.0), 0.04, ((2.9, 0.04, 5.0, 0.04),), (0.0, 2.5), 3),  # 0.9 m on: the door
             PlanWall(2, (0.0, 1.0), 0.0, ((7.0, 0.0, 8.0, 0.0),), (0.0, 2.5), 3),  # 2 m on: no door
             PlanWall(3, (0.0, 1.0), 0.6, ((5.2, 0.6, 6.0, 0.6),), (0.0, 2.5), 3)]  # 0.6 m across: not in line
    gaps = doorways(walls, 1.4)
    assert len(gaps) == 1
    assert np.allclose(gaps[0][0], [2.0, 0.0]) and np.allclose(gaps[0][1], [2.9, 0.04])
