"""Fuzzing (hypothesis): arrays of the right dtypes and shapes but arbitrary content, and byte garbage for
every reader, never raise anything but the project's own errors (issue 6).

Each test calls one entry point and lets a :class:`FloorplanError` pass; any other exception is a bug
and fails the test with hypothesis' smallest example. Images are small (64 x 48) and example counts
modest, so the module runs in seconds; ``FLOORPLAN_FUZZ_EXAMPLES=2000`` searches harder.
"""

from __future__ import annotations

import json
import math
import os

import cv2
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from frame_parser import CameraIntrinsics, FloorplanError, RGBDFrame
from frame_parser.pipeline import parse_frame

W, H = 64, 48
K = CameraIntrinsics(55.0, 55.0, 31.5, 23.5, W, H)
EXAMPLES = int(os.environ.get("FLOORPLAN_FUZZ_EXAMPLES", "40"))
FUZZ = settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                       HealthCheck.function_scoped_fixture])


def survives(call, *args, **kwargs):
    """The call's result, or None when it raised one of the project's errors."""
    try:
        return call(*args, **kwargs)
    except FloorplanError as error:
        assert str(error) and "\n" not in str(error), repr(error)  # one line, never empty
        return None


# -- arrays: the right dtypes and shapes, arbitrary content ---------------------------------------

def box_room_depth(size_m, where, angles_deg) -> np.ndarray:
    """(H, W) depth of the camera :data:`K` inside an axis-aligned box room (floor z = 0).

    size_m: the room's x, y, z extent; where: the camera's position as fractions of it (kept 5 cm
    inside); angles_deg: yaw, pitch, roll.
    """
    from mapper.sources.synthetic.tour import camera_pose

    size = np.array(size_m)
    position = 0.05 + np.array(where) * (size - 0.1)
    pose = camera_pose(position, *np.radians(angles_deg))
    x_n, y_n = K.normalized_grid()
    rays_c = np.stack([x_n, y_n, np.ones_like(x_n)], -1)
    rays_w = rays_c @ pose[:3, :3].T
    with np.errstate(divide="ignore", invalid="ignore"):
        far = np.where(rays_w > 0, (size - position) / rays_w, -position / rays_w)
    t = np.min(np.where(np.isfinite(far) & (far > 0), far, np.inf), axis=-1)  # along the ray, to the nearest face
    return np.where(np.isfinite(t), t, 0.0)  # z = t for rays_c with z = 1


@st.composite
def depth_images(draw, dtype=np.float32):
    """(H, W) depth in metres: constant, noise, tilted planes, sparse readings, extremes; some missing."""
    kind = draw(st.sampled_from(["room", "room", "constant", "noise", "plane", "sparse", "extreme", "steps"]))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    if kind == "room":  # the inside of a box room from anywhere, looking anywhere: every stage gets to run
        held = st.tuples(st.floats(1.5, 12.0), st.floats(1.5, 12.0), st.floats(2.0, 5.0), st.floats(0, 1),
                         st.floats(0, 1), st.floats(0.2, 0.8), st.floats(-180, 180), st.floats(-45, -10),
                         st.floats(-10, 10))  # a room, and a camera held as a person holds it
        anyhow = st.tuples(*[st.floats(0.2, 30.0)] * 3, *[st.floats(0, 1)] * 3, st.floats(-180, 180),
                           st.floats(-90, 90), st.floats(-180, 180))
        room = draw(st.one_of(held, anyhow))
        depth = box_room_depth(room[:3], room[3:6], room[6:])
        depth = depth * (1.0 + rng.normal(0.0, draw(st.sampled_from([0.0, 0.002, 0.05])), depth.shape))
    elif kind == "constant":
        depth = np.full((H, W), draw(st.floats(0, 70, width=32)), np.float64)
    elif kind == "noise":
        depth = rng.uniform(0, draw(st.floats(0.01, 70)), (H, W))
    elif kind == "plane":  # inverse depth linear in the pixel: any plane in front of the camera
        u, v = np.meshgrid(np.arange(W), np.arange(H))
        a, b = draw(st.floats(-0.05, 0.05)), draw(st.floats(-0.05, 0.05))
        depth = 1.0 / np.clip(a * (u - K.cx) / K.fx + b * (v - K.cy) / K.fy + draw(st.floats(0.05, 3.0)), 1e-3, None)
    elif kind == "sparse":
        depth = np.asarray(draw(arrays(np.float32, (H, W), elements=st.floats(0, 20, width=32, allow_subnormal=False),
                                       fill=st.just(0.0))))
    elif kind == "extreme":
        # The extremes a float32 holds, but no subnormals: a library loaded beside numpy may set the CPU to
        # flush them to zero, and hypothesis then refuses to draw them (seen 2026-12-18).
        tiny = float(np.finfo(np.float32).tiny)
        depth = np.asarray(draw(arrays(np.float32, (H, W), elements=st.floats(0, float(np.float32(3e38)), width=32,
                                                                              allow_subnormal=False),
                                       fill=st.sampled_from([0.0, tiny, float(np.float32(3e38))]))))
    else:  # a few flat steps: depth discontinuities everywhere
        depth = np.repeat(rng.uniform(0.3, 8.0, (H // 8, W // 8)), 8, 0).repeat(8, 1)
    missing = rng.random((H, W)) < draw(st.sampled_from([0.0, 0.0, 0.01, 0.1, 0.5, 0.99]))
    depth = np.where(missing, 0.0, depth)
    return depth.astype(dtype)


@st.composite
def colour_images(draw):
    """(H, W, 3) uint8: constant, noise, blocks, stripes, sparse."""
    kind = draw(st.sampled_from(["constant", "noise", "blocks", "stripes", "sparse"]))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    if kind == "constant":
        return np.full((H, W, 3), draw(st.integers(0, 255)), np.uint8)
    if kind == "noise":
        return rng.integers(0, 256, (H, W, 3), dtype=np.uint8)
    if kind == "blocks":
        return np.repeat(rng.integers(0, 256, (H // 6, W // 8, 3), dtype=np.uint8), 6, 0).repeat(8, 1)
    if kind == "stripes":
        return np.broadcast_to((np.arange(W)[None, :, None] // draw(st.integers(1, 9)) % 2 * 255).astype(np.uint8),
                               (H, W, 3)).copy()
    return np.asarray(draw(arrays(np.uint8, (H, W, 3), elements=st.integers(0, 255), fill=st.just(0))))


@settings(max_examples=max(100, EXAMPLES), deadline=None)
@given(arrays(np.float32, (H, W),
              elements=st.floats(width=32, allow_nan=True, allow_infinity=True, allow_subnormal=False),
              fill=st.sampled_from([0.0, 1.0, float("nan"), float("inf"), -1.0])),
       arrays(np.uint8, (H, W, 3), elements=st.integers(0, 255), fill=st.just(0)),
       st.floats(allow_nan=True, allow_infinity=True))
def test_frame_construction_accepts_or_raises_the_projects_error(depth, rgb, timestamp):
    frame = survives(RGBDFrame, rgb, depth, K, timestamp)
    if frame is None:
        assert not np.all(np.isfinite(depth)) or np.any(depth < 0) or not math.isfinite(timestamp)
    else:
        assert np.all(np.isfinite(frame.depth_m)) and np.all(frame.depth_m >= 0)


@settings(max_examples=60, deadline=None)
@given(st.sampled_from([np.uint16, np.float64, np.int32, np.uint8]), st.sampled_from([(H, W), (H, W, 1), (H + 1, W),
                                                                                        (W, H), (0, 0)]))
def test_frame_of_the_wrong_dtype_or_shape_is_the_projects_error(dtype, shape):
    assert survives(RGBDFrame, np.zeros((H, W, 3), np.uint8), np.zeros(shape, dtype), K) is None


@FUZZ
@given(colour_images(), depth_images())
def test_parse_frame_never_raises_on_arbitrary_content(rgb, depth):
    frame = survives(RGBDFrame, rgb, depth, K)
    assume(frame is not None)
    parse = survives(parse_frame, frame)
    assert parse is not None, "a valid frame always parses (a degenerate scene is a value)"
    assert parse.ok or parse.reason
    assert parse.layout_labels.shape == (H, W) and parse.layout_depth_m.shape == (H, W)
    assert np.all(np.isfinite(parse.layout_depth_m))


@FUZZ
@given(colour_images(), st.integers(0, 2**32 - 1), st.sampled_from([1000.0, 5000.0]))
def test_parse_frame_on_uint16_depth_as_a_reader_makes_it(rgb, seed, scale):
    stored = np.random.default_rng(seed).integers(0, 65536, (H, W), dtype=np.uint16)
    stored[np.random.default_rng(seed + 1).random((H, W)) < 0.3] = 0
    frame = RGBDFrame(rgb, (stored.astype(np.float32) / np.float32(scale)).astype(np.float32), K)
    assert survives(parse_frame, frame) is not None


# -- byte garbage into every reader ----------------------------------------------------------------

def valid_png(depth: bool) -> bytes:
    image = (np.arange(W * H, dtype=np.uint16).reshape(H, W) * 7) if depth else \
        np.random.default_rng(0).integers(0, 256, (H, W, 3), dtype=np.uint8)
    return cv2.imencode(".png", image)[1].tobytes()


VALID = {"png": valid_png(False), "depth_png": valid_png(True),
         "jpeg": cv2.imencode(".jpg", np.random.default_rng(1).integers(0, 256, (H, W, 3), dtype=np.uint8))[1].tobytes()}


@st.composite
def damaged(draw, data: bytes) -> bytes:
    """``data`` with bytes flipped, cut, inserted or its tail replaced."""
    data = bytearray(data)
    for _ in range(draw(st.integers(1, 4))):
        how = draw(st.sampled_from(["flip", "cut", "insert", "tail"]))
        at = draw(st.integers(0, max(len(data) - 1, 0)))
        if how == "flip" and data:
            data[at] ^= 1 << draw(st.integers(0, 7))
        elif how == "cut":
            del data[at: at + draw(st.integers(1, 64))]
        elif how == "insert":
            data[at:at] = draw(st.binary(min_size=1, max_size=32))
        else:
            data[at:] = draw(st.binary(max_size=64))
    return bytes(data)


def garbage(kind: str):
    return st.one_of(st.binary(max_size=512), damaged(VALID[kind]),
                     st.binary(max_size=64).map(lambda b: VALID[kind][:16] + b + VALID[kind][-12:]))


@pytest.mark.parametrize("kind", ["png", "jpeg", "depth_png"])
def test_image_readers_on_byte_garbage(tmp_path, kind):
    from mapper.sources.images import read_color, read_depth

    path = tmp_path / ("f.jpg" if kind == "jpeg" else "f.png")

    @FUZZ
    @given(garbage(kind))
    def check(data):
        path.write_bytes(data)
        for image in (survives(read_color, path), survives(read_depth, path, 1000.0)):
            assert image is None or (image.dtype in (np.uint8, np.float32) and image.size)

    check()


def json_values():
    scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6), st.floats(allow_nan=True),
                        st.text(max_size=8))
    return st.recursive(scalars, lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=6), inner,
                                                                                            max_size=3), max_leaves=8)


CAMERA_KEYS = ("width", "height", "fx", "fy", "cx", "cy", "depth_scale")


@FUZZ
@given(st.one_of(st.binary(max_size=200).map(lambda b: ("bytes", b)),
                 st.dictionaries(st.sampled_from(CAMERA_KEYS), json_values(), max_size=7).map(lambda d: ("json", d)),
                 st.fixed_dictionaries({k: st.one_of(st.integers(-5, 2000), st.floats(allow_nan=True), json_values())
                                        for k in CAMERA_KEYS}).map(lambda d: ("json", d))))
def test_camera_json_reader_on_garbage(tmp_path_factory, content):
    from mapper.sources.intrinsics import read_camera_json

    path = tmp_path_factory.mktemp("camera") / "camera.json"
    kind, value = content
    if kind == "bytes":
        path.write_bytes(value)
    else:
        path.write_text(json.dumps(value))  # NaN and Infinity as JSON writes them: read as numbers
    result = survives(read_camera_json, path)
    if result is not None:
        intrinsics, scale, _ = result
        assert math.isfinite(scale) and scale > 0 and intrinsics.fx > 0


def text_lines(fields: int):
    number = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr), st.integers().map(str),
                       st.sampled_from(["nan", "inf", "-0", "1e309", "", "x", "#"]))
    line = st.lists(number, min_size=0, max_size=fields + 2).map(" ".join)
    return st.one_of(st.lists(line, max_size=8).map("\n".join), st.text(max_size=200))


@FUZZ
@given(st.one_of(text_lines(8).map(str.encode), st.binary(max_size=200)))
def test_trajectory_and_list_readers_on_garbage(tmp_path_factory, data):
    from mapper.poses import read_redwood_log, read_tum_trajectory
    from mapper.sources.tum import read_file_list

    path = tmp_path_factory.mktemp("text") / "groundtruth.txt"
    path.write_bytes(data)
    result = survives(read_tum_trajectory, path)
    if result is not None:
        stamps, poses = result
        assert len(stamps) == len(poses) and np.all(np.isfinite(poses))
    survives(read_file_list, path)
    log = survives(read_redwood_log, path)
    if log is not None:
        assert np.all(np.isfinite(log[1]))


SECTIONS = {"camera": ("width", "fx", "depth_scale", "bogus"), "sensor": ("max_range_m", "min_range_m"),
            "sources": ("pair_max_dt_s", "check_depth_scale"), "simulation": ("frames", "pitch_deg", "views"),
            "parser": ("segmentation", "bogus"), "mapper": ("parse_workers", "plan")}


def toml_value():
    return st.one_of(st.integers(-10**20, 10**20).map(str), st.floats(allow_nan=True, allow_infinity=True).map(
        lambda f: "nan" if f != f else ("inf" if f == math.inf else "-inf" if f == -math.inf else repr(f))),
                     st.booleans().map(lambda b: "true" if b else "false"), st.text(max_size=5).map(json.dumps),
                     st.lists(st.integers(-3, 3).map(str), max_size=3).map(lambda v: "[" + ", ".join(v) + "]"),
                     st.just("{}"))


@st.composite
def toml_documents(draw):
    lines = []
    for section in draw(st.lists(st.sampled_from(sorted(SECTIONS)), max_size=3, unique=True)):
        lines.append(f"[{section}]")
        for key in draw(st.lists(st.sampled_from(SECTIONS[section]), max_size=3, unique=True)):
            lines.append(f"{key} = {draw(toml_value())}")
    return "\n".join(lines) + "\n"


@FUZZ
@given(st.one_of(toml_documents().map(str.encode), st.binary(max_size=120)))
def test_config_loader_on_garbage(tmp_path_factory, data):
    from mapper.config import Config, load_config

    path = tmp_path_factory.mktemp("config") / "c.toml"
    path.write_bytes(data)
    config = survives(load_config, path)
    assert config is None or isinstance(config, Config)


@FUZZ
@given(st.one_of(st.binary(max_size=200), json_values().map(lambda v: json.dumps(v).encode()),
                 st.dictionaries(st.sampled_from(["walls", "doors", "rooms"]), json_values(), max_size=3).map(
                     lambda d: json.dumps({"schema": "floorplan/1", **d}).encode())))
def test_plan_reader_on_garbage(tmp_path_factory, data):
    from mapper.export.json import read_plan

    path = tmp_path_factory.mktemp("plan") / "floorplan.json"
    path.write_bytes(data)
    survives(read_plan, path)


@pytest.fixture(scope="module")
def valid_mcap(tmp_path_factory):
    from frame_parser import RGBDFrame as Frame
    from tests.test_mcap import write_ros2

    rng = np.random.default_rng(2)
    u, v = np.meshgrid(np.arange(W), np.arange(H))
    frames = [Frame(rng.integers(0, 256, (H, W, 3), dtype=np.uint8), (1.5 + 0.01 * (u + v) + i).astype(np.float32), K)
              for i in range(2)]
    path = tmp_path_factory.mktemp("mcap") / "bag.mcap"
    write_ros2(path, frames, K)
    return path.read_bytes()


def test_mcap_reader_on_garbage(tmp_path, valid_mcap):
    from mapper.sources import open_source

    path = tmp_path / "bag.mcap"

    @settings(max_examples=max(30, EXAMPLES // 2), deadline=None)
    @given(st.one_of(st.binary(max_size=300), damaged(valid_mcap)))
    def check(data):
        path.write_bytes(data)
        source = survives(open_source, path)
        if source is not None:
            for index in range(len(source)):
                survives(source.__getitem__, index)

    check()


@settings(max_examples=EXAMPLES, deadline=None)
@given(st.integers(1, 12), st.integers(1, 12), st.floats(0.5, 1e4), st.floats(0.0, 1.0), st.floats(0.0, 1.0),
       st.integers(0, 2**32 - 1))
def test_parse_frame_on_any_image_size_and_camera(w, h, f, a, b, seed):
    """Tiny images and any focal length: a layout, a reason, or (below 2 x 2 pixels) the frame's own error."""
    k = CameraIntrinsics(f, f, min(a * w, w - 1e-3), min(b * h, h - 1e-3), w, h)
    rng = np.random.default_rng(seed)
    frame = survives(RGBDFrame, rng.integers(0, 256, (h, w, 3), dtype=np.uint8),
                     rng.uniform(0.0, 5.0, (h, w)).astype(np.float32), k)
    assert (frame is None) == (min(w, h) < 2)
    if frame is not None:
        parse = parse_frame(frame)
        assert parse.ok or parse.reason


@pytest.mark.parametrize("shape", [(48, 1, 3), (1, 64, 3)])
def test_segment_on_a_one_pixel_wide_image(shape):
    """Collinear vertices: cv2.Subdiv2D yields no triangles (an empty tuple, once a crash); one region."""
    from frame_parser.config import SegmentationConfig
    from frame_parser.segmentation import segment

    result = segment(np.full(shape, 100, np.uint8), SegmentationConfig())
    assert result.labels.shape == shape[:2]
