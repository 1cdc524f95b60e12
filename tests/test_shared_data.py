"""Real benchmark data nobody here wrote (../shared/data); skipped where it is absent."""

import json

import numpy as np
import pytest
from scipy.spatial import cKDTree

from mapper.sources import open_source
from mapper.sources.base import MIRROR_Y
from tests.conftest import shared_dataset
from tests.test_cli import floorplan

OVERLAP_MEDIAN_M = 0.04  # two nearby frames back-projected with the ground truth overlay this well


def world_cloud(source, index, pose=None):
    frame = source[index]
    pose = source.ground_truth_pose(index) if pose is None else pose
    points_c = source.intrinsics.backproject(frame.depth_m).reshape(-1, 3)
    points_c = points_c[frame.depth_m.ravel() > 0][::7]
    return points_c @ pose[:3, :3].T + pose[:3, 3]


def median_gap(a, b):
    return float(np.median(cKDTree(a).query(b)[0]))


def test_icl_livingroom_reads_as_redwood_with_its_trajectory():
    source = open_source(shared_dataset("icl_livingroom1_micro"))
    assert source.kind == "redwood" and len(source) == 211
    assert (source.intrinsics.width, source.intrinsics.height, source.intrinsics.fx) == (640, 480, 525.0)
    assert source.has_ground_truth and all(source.ground_truth_pose(i) is not None for i in range(211))
    frame = source[100]
    valid = frame.depth_m[frame.depth_m > 0]
    assert valid.size > 0.8 * frame.depth_m.size and 0.3 < np.median(valid) < 6.0
    assert len(list(source.frames(every=10))) == 22 and not source.skipped
    assert median_gap(world_cloud(source, 0), world_cloud(source, 30)) < OVERLAP_MEDIAN_M


def test_icl_office_reads_depth_first_associations_and_mirrors_negative_fy():
    source = open_source(shared_dataset("icl_office_kt0"))
    assert source.kind == "tum" and len(source) == 100
    assert source.intrinsics.fy == 480.0 and any("fy < 0" in n for n in source.notes)
    assert source.color_paths[0].parent.name == "rgb" and source.depth_paths[0].parent.name == "depth"
    assert source.timestamps[0] == 2.0
    for i in (0, 50, 99):
        assert np.linalg.det(source.ground_truth_pose(i)[:3, :3]) == pytest.approx(1.0)
    ours = median_gap(world_cloud(source, 0), world_cloud(source, 60))
    literal = median_gap(world_cloud(source, 0, MIRROR_Y @ source.ground_truth_pose(0) @ MIRROR_Y),
                         world_cloud(source, 60, MIRROR_Y @ source.ground_truth_pose(60) @ MIRROR_Y))
    assert ours < OVERLAP_MEDIAN_M
    assert literal > 2 * ours  # read literally (fy = +480, poses unmirrored) the frames do not overlay


def test_icl_livingroom_maps_within_the_trajectory_target_with_its_back_and_balcony_walls(tmp_path):
    """The issue's 3 cm against trajectory.log (1.55 cm at d7c1a4e; 3.89 cm when one keyframe's walls turned),
    and the room's two walls the camera saw, meeting in the corner: the back wall (3 m of it up to that
    corner) and the glazed balcony wall (0.65 m of wall from the corner to the glass door)."""
    data, out = shared_dataset("icl_livingroom1_micro"), tmp_path / "map"
    assert floorplan("map", data, "--out", out).returncode == 0
    scored = floorplan("eval", out, data, "--json", tmp_path / "e.json")
    assert scored.returncode == 0, scored.stderr
    assert json.loads((tmp_path / "e.json").read_text())["graph"]["ate_rmse_m"] < 0.03
    plan = json.loads((out / "floorplan.json").read_text())
    lengths = [sum(np.hypot(x1 - x0, y1 - y0) for x0, y0, x1, y1 in wall["segments"]) for wall in plan["walls"]]
    back = int(np.argmax(lengths))
    assert lengths[back] > 2.5
    back_ends = np.array(plan["walls"][back]["segments"]).reshape(-1, 2)
    across = [wall for wall in plan["walls"] if abs(np.dot(wall["normal"], plan["walls"][back]["normal"])) < 0.5]
    balcony_ends = np.array([s for wall in across for s in wall["segments"]
                             if np.hypot(s[2] - s[0], s[3] - s[1]) > 0.4]).reshape(-1, 2)
    gaps = np.linalg.norm(balcony_ends[:, None] - back_ends[None], axis=2) if len(balcony_ends) else np.array([np.inf])
    assert gaps.min() < 0.05  # a perpendicular wall over 0.4 m long ends where the back wall ends: the corner
