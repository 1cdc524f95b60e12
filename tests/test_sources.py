"""Frame sources: TUM, Redwood, single pairs; one test per failure mode."""

import json
import logging

import cv2
import numpy as np
import pytest

from frame_parser import InputError
from mapper.sources import open_pair, open_source
from mapper.sources.tum import associate
from tests.conftest import TINY_CAMERA, make_redwood, make_tum, write_pair

ATOL_M = 1e-3


# -- TUM -------------------------------------------------------------------

def test_tum_reads_pairs_in_order_with_ground_truth(tum_folder):
    source = open_source(tum_folder)
    assert source.kind == "tum" and len(source) == 5
    assert source.intrinsics.width == 64 and "camera.json" in source.intrinsics_origin
    frames = list(source)
    assert [f.index for f in frames] == [0, 1, 2, 3, 4]
    assert np.all(np.diff(source.timestamps) > 0)
    expected = cv2.imread(str(source.depth_paths[2]), cv2.IMREAD_UNCHANGED) / 5000.0
    np.testing.assert_allclose(frames[2].depth_m, expected, atol=1e-6)
    assert frames[2].depth_m[0, 0] == 0.0
    assert source.has_ground_truth
    np.testing.assert_allclose(source.ground_truth_pose(3)[:3, 3], [0.3, 0, 0], atol=1e-9)


def test_associate_matches_tums_greedy_rule():
    first = np.array([0.0, 0.033, 0.066, 0.1])
    second = np.array([0.001, 0.030, 0.035, 0.5])
    # 0.033 pairs with 0.035 (dt 0.002) before 0.030 (0.003); 0.1 has nothing within 0.02.
    # 0.066 is 0.031 from 0.035 and 0.036 from 0.030: beyond 0.02, like 0.1 and 0.5.
    assert associate(first, second, 0.02) == [(0, 0), (1, 2)]
    assert associate(first, second, 0.05) == [(0, 0), (1, 2), (2, 1)]


def test_tum_published_intrinsics_by_folder_name(tmp_path):
    folder = make_tum(tmp_path / "rgbd_dataset_freiburg2_desk", camera=None)
    with pytest.raises(InputError, match="images are|image is 64x48 but the intrinsics"):
        open_source(folder)  # fr2 intrinsics are for 640x480, the tiny images are not
    big = tmp_path / "rgbd_dataset_freiburg3_x"
    big.mkdir()
    write_pair(big / "rgb" / "1.0.png", big / "depth" / "1.0.png", 0, size=(640, 480), depth_scale=5000.0)
    (big / "rgb.txt").write_text("1.0 rgb/1.0.png\n")
    (big / "depth.txt").write_text("1.0 depth/1.0.png\n")
    source = open_source(big)
    assert source.intrinsics.fx == 535.4 and "freiburg3" in source.intrinsics_origin


def test_camera_option_is_used_when_the_folder_has_none(tmp_path):
    folder = make_tum(tmp_path / "seq", camera=None)
    camera = tmp_path / "cam.json"
    camera.write_text(json.dumps({**TINY_CAMERA, "fx": 55.0, "depth_scale": 5000.0}))
    source = open_source(folder, camera=camera)
    assert source.intrinsics.fx == 55.0 and "--camera" in source.intrinsics_origin


def test_associations_file_depth_first_and_longer_ground_truth(tmp_path):
    folder = tmp_path / "icl_like"
    lines, gt = [], []
    for i in range(1, 4):
        write_pair(folder / "rgb" / f"{i}.png", folder / "depth" / f"{i}.png", i, depth_scale=5000.0)
        lines.append(f"{i} depth/{i}.png {i} rgb/{i}.png")
    for i in range(0, 10):
        gt.append(f"{i} {i} 0 0 0 0 0 1")
    (folder / "associations.txt").write_text("\n".join(lines) + "\n")
    (folder / "groundtruth.txt").write_text("\n".join(gt) + "\n")
    (folder / "camera.json").write_text(json.dumps({**TINY_CAMERA, "fy": -50.0, "depth_scale": 5000.0}))
    source = open_source(folder)
    assert source.color_paths[0].name == "1.png" and source.color_paths[0].parent.name == "rgb"
    assert source.depth_paths[0].parent.name == "depth"
    assert source.intrinsics.fy == 50.0
    assert any("fy < 0" in note for note in source.notes)
    pose = source.ground_truth_pose(1)  # stamp 2
    np.testing.assert_allclose(pose[:3, 3], [2, 0, 0])
    assert np.linalg.det(pose[:3, :3]) == pytest.approx(1.0)


def test_missing_ground_truth_lines_are_counted(tmp_path):
    folder = make_tum(tmp_path / "seq")
    lines = (folder / "groundtruth.txt").read_text().splitlines()
    (folder / "groundtruth.txt").write_text("\n".join(lines[:3]) + "\n")  # header + 2 poses
    source = open_source(folder)
    assert source.ground_truth_pose(4) is None and source.ground_truth_pose(0) is not None
    assert any("3 frames have no ground-truth pose" in n for n in source.notes)


def test_timestamps_that_do_not_pair(tmp_path):
    folder = make_tum(tmp_path / "seq", depth_offset=0.5)
    with pytest.raises(InputError, match=r"no colour and depth timestamps pair within 0.02 s"):
        open_source(folder)


def test_partly_unpaired_timestamps_warn_with_a_count(tmp_path, caplog):
    folder = make_tum(tmp_path / "seq", n=4)
    with (folder / "rgb.txt").open("a") as f:
        f.write("900.0 rgb/absent.png\n")
    with caplog.at_level(logging.WARNING):
        source = open_source(folder)
    assert len(source) == 4
    assert any("1 colour or depth images had no partner" in n for n in source.notes)
    assert "no partner" in caplog.text


# -- Redwood -----------------------------------------------------------------

@pytest.mark.parametrize("color_dir", ["image", "color"])
def test_redwood_pairs_by_stem_with_trajectory(tmp_path, color_dir):
    source = open_source(make_redwood(tmp_path / "r", color_dir=color_dir))
    assert source.kind == "redwood" and len(source) == 4
    frame = source[2]
    assert frame.index == 2 and frame.timestamp == pytest.approx(2 / 30)
    assert frame.rgb.shape == (48, 64, 3)
    np.testing.assert_allclose(source.ground_truth_pose(3)[0, 3], 0.15)
    assert 1.9 < float(np.median(frame.depth_m)) < 2.2


def test_redwood_defaults_to_primesense_depth_scale(tmp_path):
    folder = make_redwood(tmp_path / "r", camera=None)
    with pytest.raises(InputError, match="PrimeSense default"):
        open_source(folder)  # 640x480 published intrinsics against 64x48 images


# -- single pair --------------------------------------------------------------

def test_single_pair(tmp_path):
    depth = write_pair(tmp_path / "c.png", tmp_path / "d.png", 1)
    camera = tmp_path / "cam.json"
    camera.write_text(json.dumps({**TINY_CAMERA, "depth_scale": 1000.0}))
    source = open_pair(tmp_path / "c.png", tmp_path / "d.png", camera)
    assert len(source) == 1
    np.testing.assert_allclose(source[0].depth_m, depth)


# -- bad input: one test per failure mode ----------------------------------------

def test_missing_folder(tmp_path):
    with pytest.raises(InputError, match=r"absent: no such file or directory"):
        open_source(tmp_path / "absent")


def test_unknown_layout(tmp_path):
    (tmp_path / "x").mkdir()
    with pytest.raises(InputError, match="not a recording this tool reads"):
        open_source(tmp_path / "x")


def test_missing_image_file(tmp_path):
    camera = tmp_path / "cam.json"
    camera.write_text(json.dumps({**TINY_CAMERA, "depth_scale": 1000.0}))
    write_pair(tmp_path / "c.png", tmp_path / "d.png", 1)
    with pytest.raises(InputError, match=r"nothere.png: depth image not found"):
        open_pair(tmp_path / "c.png", tmp_path / "nothere.png", camera)


def test_unreadable_png(tmp_path):
    write_pair(tmp_path / "c.png", tmp_path / "d.png", 1)
    (tmp_path / "d.png").write_bytes(b"\x89PNG\r\n\x1a\n" + b"garbage" * 20 + b"IEND\xaeB`\x82")
    with pytest.raises(InputError, match=r"d.png: not a readable image"):
        open_pair(tmp_path / "c.png", tmp_path / "d.png", _tiny_camera(tmp_path))


def test_truncated_png(tmp_path):
    write_pair(tmp_path / "c.png", tmp_path / "d.png", 1)
    data = (tmp_path / "d.png").read_bytes()
    (tmp_path / "d.png").write_bytes(data[: len(data) // 2])
    with pytest.raises(InputError, match=r"d.png: truncated PNG"):
        open_pair(tmp_path / "c.png", tmp_path / "d.png", _tiny_camera(tmp_path))


def test_truncated_jpeg(tmp_path):
    write_pair(tmp_path / "c.jpg", tmp_path / "d.png", 1)
    data = (tmp_path / "c.jpg").read_bytes()
    (tmp_path / "c.jpg").write_bytes(data[: len(data) // 2])
    with pytest.raises(InputError, match=r"c.jpg: truncated JPEG"):
        open_pair(tmp_path / "c.jpg", tmp_path / "d.png", _tiny_camera(tmp_path))


def test_zero_byte_image(tmp_path):
    write_pair(tmp_path / "c.png", tmp_path / "d.png", 1)
    (tmp_path / "c.png").write_bytes(b"")
    with pytest.raises(InputError, match=r"c.png: colour image is an empty \(zero-byte\) file"):
        open_pair(tmp_path / "c.png", tmp_path / "d.png", _tiny_camera(tmp_path))


def test_depth_not_16_bit(tmp_path):
    write_pair(tmp_path / "c.png", tmp_path / "d.png", 1)
    cv2.imwrite(str(tmp_path / "d.png"), np.full((48, 64), 20, np.uint8))
    with pytest.raises(InputError, match=r"d.png: depth is not 16-bit \(got uint8\)"):
        open_pair(tmp_path / "c.png", tmp_path / "d.png", _tiny_camera(tmp_path))


def test_depth_with_three_channels(tmp_path):
    write_pair(tmp_path / "c.png", tmp_path / "d.png", 1)
    cv2.imwrite(str(tmp_path / "d.png"), np.full((48, 64, 3), 20, np.uint16))
    with pytest.raises(InputError, match=r"d.png: depth must be single-channel"):
        open_pair(tmp_path / "c.png", tmp_path / "d.png", _tiny_camera(tmp_path))


def test_colour_and_depth_of_different_sizes(tmp_path):
    write_pair(tmp_path / "c.png", tmp_path / "d.png", 1)
    cv2.imwrite(str(tmp_path / "d.png"), np.full((24, 32), 2000, np.uint16))
    with pytest.raises(InputError, match=r"d.png: depth is 32x24 but colour c.png is 64x48"):
        open_pair(tmp_path / "c.png", tmp_path / "d.png", _tiny_camera(tmp_path))


def test_intrinsics_missing_a_key(tmp_path):
    folder = make_tum(tmp_path / "seq", camera=None)
    (folder / "camera.json").write_text(json.dumps({"width": 64, "height": 48, "fx": 50.0}))
    with pytest.raises(InputError, match=r"camera.json: intrinsics missing fy, cx, cy"):
        open_source(folder)


def test_intrinsics_inconsistent_with_the_image_size(tmp_path):
    folder = make_tum(tmp_path / "seq", camera={**TINY_CAMERA, "width": 640, "height": 480})
    with pytest.raises(InputError, match=r"image is 64x48 but the intrinsics .* are for 640x480"):
        open_source(folder)


def test_principal_point_outside_the_image(tmp_path):
    folder = make_tum(tmp_path / "seq", camera={**TINY_CAMERA, "cx": 300.0})
    with pytest.raises(InputError, match=r"camera.json: intrinsics: principal point \(300.0, 23.5\) lies outside"):
        open_source(folder)


def test_camera_json_not_json(tmp_path):
    folder = make_tum(tmp_path / "seq")
    (folder / "camera.json").write_text("{fx: 1")
    with pytest.raises(InputError, match=r"camera.json: not valid JSON"):
        open_source(folder)


def test_a_few_bad_frames_are_skipped_with_warning_and_count(tmp_path, caplog):
    folder = make_tum(tmp_path / "seq", n=6)
    source = open_source(folder)
    source.depth_paths[2].write_bytes(b"")
    data = source.color_paths[4].read_bytes()
    source.color_paths[4].write_bytes(data[:40])
    with caplog.at_level(logging.WARNING):
        frames = list(source.frames())
    assert [f.index for f in frames] == [0, 1, 3, 5]
    assert [s.index for s in source.skipped] == [2, 4]
    assert "zero-byte" in source.skipped[0].reason and "truncated PNG" in source.skipped[1].reason
    assert caplog.text.count("skipping frame") == 2
    with pytest.raises(InputError, match="zero-byte"):
        source[2]


def test_every_and_limit(tum_folder):
    source = open_source(tum_folder)
    assert [f.index for f in source.frames(every=2)] == [0, 2, 4]
    assert [f.index for f in source.frames(every=2, limit=2)] == [0, 2]
    with pytest.raises(InputError, match="--every must be >= 1"):
        list(source.frames(every=0))


def test_no_readable_frame_at_all(tmp_path):
    folder = make_tum(tmp_path / "seq", n=3)
    for path in (folder / "depth").iterdir():
        path.write_bytes(b"")
    with pytest.raises(InputError, match=r"no readable frame among the first 3"):
        open_source(folder)


def test_malformed_list_line(tmp_path):
    folder = make_tum(tmp_path / "seq")
    (folder / "rgb.txt").write_text("abc rgb/x.png\n")
    with pytest.raises(InputError, match=r"rgb.txt:1: expected 'timestamp path'"):
        open_source(folder)


def test_malformed_ground_truth_line(tmp_path):
    folder = make_tum(tmp_path / "seq")
    (folder / "groundtruth.txt").write_text("1.0 2.0 3.0\n")
    with pytest.raises(InputError, match=r"groundtruth.txt:1: expected 8 values"):
        open_source(folder)


def _tiny_camera(tmp_path):
    camera = tmp_path / "cam.json"
    camera.write_text(json.dumps({**TINY_CAMERA, "depth_scale": 1000.0}))
    return camera
