"""The synthetic building world: ground truth checked against the render itself."""

import dataclasses
import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from frame_parser import InputError
from frame_parser.config import SensorConfig
from mapper.config import Config, SimulationConfig
from mapper.sources import open_source
from mapper.sources.images import read_depth
from mapper.sources.synthetic.building import (LABEL_CEILING, LABEL_FLOOR, LABEL_WALL0, Building, clutter_boxes,
                                               polygon_area, room_boundary)
from mapper.sources.synthetic.noise import apply_sensor_model
from mapper.sources.synthetic.procedural import procedural_building
from mapper.sources.synthetic.source import SyntheticSource, parse_synthetic
from mapper.sources.synthetic.spec import load_building_spec
from mapper.sources.synthetic.tour import camera_pose, tour, tour_length
from mapper.sources.synthetic.writer import write_simulation

SPECS = Path(__file__).resolve().parents[1] / "datasets" / "synthetic"
PLANE_TOL_M = 0.01          # the bound: label pixels back-project onto their plane within 1 cm
NOISE_REL_TOL = 0.20        # std within 20% of 1.425e-3 Z^2


def config(frames=6, views="random", noise=True):
    return dataclasses.replace(Config(), simulation=dataclasses.replace(SimulationConfig(), frames=frames,
                                                                        views=views, noise=noise))


def world_points(source, index, depth_m):
    pose = source.ground_truth_pose(index)
    points_c = source.intrinsics.backproject(depth_m).reshape(-1, 3)
    return points_c @ pose[:3, :3].T + pose[:3, 3]


@pytest.fixture(scope="module")
def office():
    spec = load_building_spec(SPECS / "office_corridor.toml")
    return SyntheticSource(spec, config(frames=8, views="random"), 5, "office_corridor")


def test_specs_in_datasets_load_and_build():
    for path in sorted(SPECS.glob("*.toml")):
        building = Building(load_building_spec(path))
        assert building.faces and building.openings


@pytest.mark.parametrize("seed", range(8))
def test_procedural_buildings_have_a_corridor_rooms_and_doors(seed):
    building = Building(procedural_building(seed))
    plan = building.floor_plan()
    assert plan["rooms"][0]["name"] == "corridor" and len(plan["rooms"]) >= 4
    assert all(len(o.rooms) == 2 for o in building.openings)  # every door joins two rooms
    assert all(r["area_m2"] > 2.0 for r in plan["rooms"])
    assert procedural_building(seed) == procedural_building(seed)


def test_room_boundary_of_an_l_shape():
    segments, polygon = room_boundary([(0, 0, 4, 3), (1, 3, 2, 4)])
    assert polygon_area(polygon) == pytest.approx(13.0)
    assert len(polygon) == 8
    assert len(segments) == 8  # the far wall is split by the alcove into two faces
    for axis, line, s0, s1, normal in segments:
        mid = ((s0 + s1) / 2, line) if axis == "x" else (line, (s0 + s1) / 2)
        inside = (mid[0] + 0.01 * normal[0], mid[1] + 0.01 * normal[1])
        assert (0 < inside[0] < 4 and 0 < inside[1] < 3) or (1 < inside[0] < 2 and 3 <= inside[1] < 4)


def test_wall_labels_back_project_onto_their_planes(office):
    building = office.building
    checked = 0
    for index in range(len(office)):
        view = office.render(index)
        points_w = world_points(office, index, view.layout_depth_m)
        labels = view.labels.ravel()
        for plane in building.planes:
            mask = labels == LABEL_WALL0 + plane["plane_id"]
            if mask.sum() < 50:
                continue
            n = np.array([*plane["normal_2d"], 0.0])
            residual = points_w[mask] @ n - plane["offset"]
            assert np.abs(residual).max() < PLANE_TOL_M, (index, plane)
            checked += 1
        floor = labels == LABEL_FLOOR
        ceiling = labels == LABEL_CEILING
        assert np.abs(points_w[floor, 2]).max() < PLANE_TOL_M
        if ceiling.any():
            assert np.abs(points_w[ceiling, 2] - building.spec.ceiling_height_m).max() < PLANE_TOL_M
    assert checked > 10


def test_layout_and_sensor_depth_agree_where_no_clutter_is_in_front(office):
    view = office.render(1)
    clear = (view.exact_depth_m > 0) & (np.abs(view.exact_depth_m - view.layout_depth_m) < 1e-4)
    assert clear.mean() > 0.3
    # Clutter is never behind the layout.
    both = (view.exact_depth_m > 0) & (view.layout_depth_m > 0)
    assert np.all(view.exact_depth_m[both] <= view.layout_depth_m[both] + 1e-4)


def test_written_sequence_reads_back_with_exact_ground_truth(tmp_path):
    spec, seed = parse_synthetic(str(SPECS / "two_rooms.toml"))
    source = SyntheticSource(spec, config(frames=4, views="tour"), seed, "two_rooms")
    summary = write_simulation(source, tmp_path)
    assert summary["frames"] == 4
    read = open_source(tmp_path)
    assert read.kind == "tum" and len(read) == 4 and read.has_ground_truth
    for index in range(4):
        frame = read[index]
        view = source.render(index)
        np.testing.assert_array_equal(frame.rgb, view.rgb)
        np.testing.assert_allclose(frame.depth_m, view.depth_m, atol=1.0 / 5000)
        np.testing.assert_allclose(read.ground_truth_pose(index), source.ground_truth_pose(index), atol=1e-6)
        labels = cv2.imread(str(tmp_path / "gt" / "labels" / f"{index:06d}.png"), cv2.IMREAD_UNCHANGED)
        np.testing.assert_array_equal(labels, view.labels)
        layout = read_depth(tmp_path / "gt" / "layout_depth" / f"{index:06d}.png", 1000.0)
        # Wall pixels from the written files still land on their planes within 1 cm.
        points_w = world_points(read, index, layout)
        for plane in source.building.planes:
            mask = labels.ravel() == LABEL_WALL0 + plane["plane_id"]
            if mask.any():
                n = np.array([*plane["normal_2d"], 0.0])
                assert np.abs(points_w[mask] @ n - plane["offset"]).max() < PLANE_TOL_M
    plan = json.loads((tmp_path / "gt" / "building.json").read_text())
    assert {r["name"] for r in plan["rooms"]} == {"room_a", "room_b"}
    seen = json.loads((tmp_path / "gt" / "seen.json").read_text())
    assert any(face["seen"] for face in seen["faces"])
    for face in seen["faces"]:  # observed is a subset of seen
        for s0, s1 in face["observed"]:
            assert any(a <= s0 + 1e-9 and s1 <= b + 1e-9 for a, b in face["seen"])


def test_wall_normals_point_into_their_rooms(office):
    building = office.building
    for face in building.faces:
        if face.kind != "wall":
            continue
        mid = face.point((face.s0 + face.s1) / 2)
        probe = (mid[0] + 0.05 * face.normal_2d[0], mid[1] + 0.05 * face.normal_2d[1])
        assert building.room_at(*probe) == face.room


@pytest.mark.parametrize("depth_m", [1.0, 2.0, 4.0])
def test_noise_std_follows_the_kinect_model(depth_m):
    sensor = SensorConfig()
    rng = np.random.default_rng(int(depth_m * 10))
    exact = np.full((480, 640), depth_m, np.float32)
    noisy = apply_sensor_model(exact, np.ones(exact.shape), np.zeros(exact.shape, bool), sensor, rng)
    kept = noisy[noisy > 0]
    assert kept.size > 0.9 * exact.size
    expected = sensor.depth_noise_coeff_per_m * depth_m**2
    assert np.std(kept) == pytest.approx(expected, rel=NOISE_REL_TOL)
    assert abs(np.mean(kept) - depth_m) < 0.5 * expected


def test_noise_std_through_the_renderer_on_a_facing_wall():
    spec = load_building_spec(SPECS / "two_rooms.toml")
    spec = dataclasses.replace(spec, clutter=(), windows=(), posters=())
    source = SyntheticSource(spec, config(frames=1), 0, "two_rooms")
    # Face the x = 0 wall of room_a from 2 m, level, so every wall pixel sits at Z = 2 m.
    pose = camera_pose(np.array([2.0, 1.75, 1.3]), np.pi, 0.0, 0.0)
    source._ground_truth[0] = pose
    view = source.render(0)
    plane = next(p for p in source.building.planes if p["axis"] == "y" and p["line"] == 0.0)
    wall = (view.labels == LABEL_WALL0 + plane["plane_id"]) & (view.depth_m > 0)
    points_w = world_points(source, 0, view.layout_depth_m)
    facing = wall & (np.abs(points_w[:, 0] - 0.0) < 1e-3).reshape(wall.shape)
    residual = view.depth_m[facing] - view.layout_depth_m[facing]
    assert facing.sum() > 10000
    assert np.std(residual) == pytest.approx(1.425e-3 * 4.0, rel=NOISE_REL_TOL)


def test_dropout_beyond_range_on_glass_and_at_grazing_angles():
    sensor = SensorConfig()
    rng = np.random.default_rng(0)
    exact = np.full((100, 100), 2.0, np.float32)
    exact[:, :20] = 6.0
    cos = np.ones(exact.shape)
    cos[:, 20:40] = np.cos(np.radians(85.0))
    glass = np.zeros(exact.shape, bool)
    glass[:, 40:60] = True
    noisy = apply_sensor_model(exact, cos, glass, sensor, rng)
    assert np.all(noisy[:, :20] == 0) and np.all(noisy[:, 21:40] == 0) and np.all(noisy[:, 41:60] == 0)
    assert (noisy[:, 62:] > 0).mean() > 0.99


def test_rendering_is_deterministic(office):
    a = office.render(3)
    fresh = SyntheticSource(office.spec, office.config, office.seed, "again")
    b = fresh.render(3)
    np.testing.assert_array_equal(a.rgb, b.rgb)
    np.testing.assert_array_equal(a.depth_m, b.depth_m)


def test_images_have_edges_inside_walls(office):
    view = office.render(0)
    edges = cv2.Canny(cv2.cvtColor(view.rgb, cv2.COLOR_RGB2GRAY), 30, 90) > 0
    walls = view.labels >= LABEL_WALL0
    floor = view.labels == LABEL_FLOOR
    assert edges[walls | floor].mean() > 0.002  # textures, posters, skirting boards, tiles


def test_tour_cameras_stay_inside_rooms_clear_of_clutter():
    spec = load_building_spec(SPECS / "office_corridor.toml")
    frames = tour_length(Building(spec), SimulationConfig())
    source = SyntheticSource(spec, config(frames=frames, views="tour"), 0, "tour")
    building = source.building
    positions = source.poses[:, :3, 3]
    steps = np.linalg.norm(np.diff(positions[:, :2], axis=0), axis=1)
    assert steps.max() < 0.05  # a walk, no jumps
    for x, y, z in positions[::10]:
        assert building.room_at(x, y) is not None or building.in_opening(x, y)
        assert 1.2 < z < 1.7
        for item in spec.clutter:
            for lo, hi in clutter_boxes(item):
                inside = lo[0] < x < hi[0] and lo[1] < y < hi[1] and z < hi[2]
                assert not inside
    visited = {building.room_at(x, y) for x, y, _ in positions} - {None}
    assert visited == set(range(len(spec.rooms)))
    rotations = source.poses[:, :3, :3]
    assert np.allclose(np.einsum("nij,nkj->nik", rotations, rotations), np.eye(3), atol=1e-9)
    down = rotations[:, :, 1]  # camera y axis in the world
    tilt = np.degrees(np.arccos(np.clip(-down[:, 2], -1, 1)))
    assert tilt.max() < 30.0  # the image's vertical axis stays roughly along gravity


@pytest.mark.parametrize("seed", [2, 3])
def test_tour_moves_as_a_person_does(seed):
    """Turns ramp up and down and corners are rounded; the camera faces roughly the way it walks."""
    building = Building(procedural_building(seed))
    sim = dataclasses.replace(SimulationConfig(), fps=15.0)
    poses = tour(building, tour_length(building, sim), sim, np.random.default_rng(0))
    forward = poses[:, :3, 2]
    yaw = np.unwrap(np.arctan2(forward[:, 1], forward[:, 0]))
    rate_deg_s = np.degrees(np.diff(yaw)) * sim.fps
    assert np.abs(rate_deg_s).max() < 150.0
    assert np.abs(np.diff(rate_deg_s)).max() * sim.fps < 400.0  # deg/s^2: no turn starts at full rate
    velocity = np.diff(poses[:, :2, 3], axis=0) * sim.fps
    assert (np.linalg.norm(np.diff(velocity, axis=0), axis=1) * sim.fps).max() < 1.5  # m/s^2: no sharp corners
    walking = np.linalg.norm(velocity, axis=1) > 0.1
    crab = np.degrees(np.abs((np.arctan2(velocity[:, 1], velocity[:, 0]) - yaw[1:] + np.pi) % (2 * np.pi) - np.pi))
    assert np.percentile(crab[walking], 99) < 30.0
    assert walking.mean() > 0.3
    unsmoothed = tour(building, 600, dataclasses.replace(sim, smooth_s=0.0), np.random.default_rng(0))
    assert np.degrees(np.abs(np.diff(np.unwrap(np.arctan2(unsmoothed[:, 1, 2], unsmoothed[:, 0, 2]))))).max() \
        * sim.fps > 400.0  # the raw polyline turns its corners in one frame


def test_bad_specs_are_one_clear_error(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('name = "x"\n[[rooms]]\nname = "a"\nrects = [[0.0, 0.0, 1.0]]\n')
    with pytest.raises(InputError, match=r"bad.toml: rooms\[0\].rects\[0\]: expected 4 values"):
        load_building_spec(path)
    path.write_text('name = "x"\n[[rooms]]\nname = "a"\nrects = [[0, 0, 2, 2]]\n[[rooms]]\nname = "b"\nrects = [[1, 1, 3, 3]]\n')
    with pytest.raises(InputError, match="rooms 'a' and 'b' overlap"):
        load_building_spec(path)
    path.write_text('name = "x"\n[[rooms]]\nname = "a"\nrects = [[0, 0, 2, 2]]\n[[clutter]]\nkind = "sofa"\nat = [1, 1]\nsize = [1, 1, 1]\n')
    with pytest.raises(InputError, match="kind must be one of"):
        load_building_spec(path)
    with pytest.raises(InputError, match="synthetic:SEED with an integer seed"):
        parse_synthetic("synthetic:abc")
