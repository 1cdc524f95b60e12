"""CameraIntrinsics and RGBDFrame: validated when built."""

import numpy as np
import pytest

from frame_parser import CameraIntrinsics, InputError, RGBDFrame

K = CameraIntrinsics(525.0, 525.0, 319.5, 239.5, 640, 480)
ATOL_M = 1e-9


def frame(**changes):
    args = dict(rgb=np.zeros((480, 640, 3), np.uint8), depth_m=np.ones((480, 640), np.float32), intrinsics=K,
                timestamp=1.0, index=3)
    args.update(changes)
    return RGBDFrame(**args)


def test_valid_frame_is_read_only():
    f = frame()
    assert f.size == (640, 480)
    with pytest.raises(ValueError):
        f.depth_m[0, 0] = 2.0


@pytest.mark.parametrize("changes, message", [
    ({"rgb": np.zeros((480, 640), np.uint8)}, r"rgb: expected \(H, W, 3\) uint8"),
    ({"rgb": np.zeros((480, 640, 3), np.float32)}, "rgb: expected"),
    ({"depth_m": np.ones((480, 640), np.float64)}, r"depth_m: expected \(H, W\) float32"),
    ({"depth_m": np.ones((480, 640, 3), np.float32)}, "depth_m: expected"),
    ({"depth_m": np.ones((240, 320), np.float32)}, "colour is 640x480 but depth is 320x240"),
    ({"depth_m": np.full((480, 640), np.nan, np.float32)}, "NaN or infinite"),
    ({"depth_m": -np.ones((480, 640), np.float32)}, "negative"),
    ({"intrinsics": CameraIntrinsics(525.0, 525.0, 159.5, 119.5, 320, 240)}, "intrinsics are for 320x240"),
    ({"timestamp": float("nan")}, "timestamp"),
])
def test_invalid_frames_raise_input_error(changes, message):
    with pytest.raises(InputError, match=message):
        frame(**changes)


@pytest.mark.parametrize("args, message", [
    ((525.0, 525.0, 700.0, 239.5, 640, 480), "principal point"),
    ((0.0, 525.0, 319.5, 239.5, 640, 480), "focal lengths must be positive"),
    ((525.0, -525.0, 319.5, 239.5, 640, 480), "focal lengths must be positive"),
    ((525.0, 525.0, 319.5, 239.5, 0, 480), "width must be a positive integer"),
    ((525.0, 525.0, 319.5, 239.5, 640.5, 480), "width must be a positive integer"),
    ((float("inf"), 525.0, 319.5, 239.5, 640, 480), "fx must be a finite number"),
])
def test_invalid_intrinsics(args, message):
    with pytest.raises(InputError, match=message):
        CameraIntrinsics(*args)


def test_backproject_round_trips_through_the_camera_matrix():
    rng = np.random.default_rng(0)
    depth = rng.uniform(0.5, 5.0, (480, 640))
    points_c = K.backproject(depth)
    pixels = points_c.reshape(-1, 3) @ K.camera_matrix.T
    uv = pixels[:, :2] / pixels[:, 2:]
    v, u = np.mgrid[0:480, 0:640]
    np.testing.assert_allclose(uv, np.stack([u.ravel(), v.ravel()], axis=1), atol=1e-6)
    np.testing.assert_allclose(points_c[..., 2], depth, atol=ATOL_M)


def test_horizontal_fov_of_a_kinect():
    assert np.degrees(K.horizontal_fov_rad) == pytest.approx(62.7, abs=0.2)


def test_the_package_offers_parse_frame_as_the_issue_names_it():
    import frame_parser
    from frame_parser import pipeline

    assert frame_parser.parse_frame is pipeline.parse_frame and frame_parser.FrameParse is pipeline.FrameParse
    assert "parse_frame" in frame_parser.__all__
    with pytest.raises(AttributeError):
        frame_parser.no_such_stage
