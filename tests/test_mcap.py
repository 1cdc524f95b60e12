"""MCAP recordings as frame sources: files the tests write with the mcap library and the published schemas."""

import json

import cv2
import numpy as np
import pytest

from frame_parser.errors import InputError
from mapper.sources import open_source
from tests.conftest import synthetic_source
from tests.test_cli import assert_one_line_error, floorplan

TIME_MSG = "int32 sec\nuint32 nanosec\n"
HEADER_MSG = "builtin_interfaces/Time stamp\nstring frame_id\n"
SEPARATOR = "=" * 80 + "\n"


def ros2_msgdef(body: str, *dependencies: tuple[str, str]) -> str:
    """A ROS 2 message definition with its dependencies, in the concatenated form rosbag2 writes."""
    text = body
    for name, definition in dependencies:
        text += SEPARATOR + f"MSG: {name}\n" + definition
    return text


HEADER_DEPS = (("std_msgs/Header", HEADER_MSG), ("builtin_interfaces/Time", TIME_MSG))
IMAGE_DEF = ros2_msgdef("std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\n"
                        "uint32 step\nuint8[] data\n", *HEADER_DEPS)
COMPRESSED_DEF = ros2_msgdef("std_msgs/Header header\nstring format\nuint8[] data\n", *HEADER_DEPS)
CAMERA_INFO_DEF = ros2_msgdef(
    "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\nfloat64[] d\nfloat64[9] k\n"
    "float64[9] r\nfloat64[12] p\nuint32 binning_x\nuint32 binning_y\nsensor_msgs/RegionOfInterest roi\n",
    *HEADER_DEPS, ("sensor_msgs/RegionOfInterest",
                   "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n"))


@pytest.fixture(scope="module")
def frames():
    source = synthetic_source("two_rooms.toml", 3, views="random", seed=5)
    return [source[i] for i in range(3)], source.intrinsics


def header(t: float) -> dict:
    return {"stamp": {"sec": int(t), "nanosec": int(round((t - int(t)) * 1e9))}, "frame_id": "camera"}


def write_ros2(path, frames, intrinsics, colour_encoding="rgb8", compressed_colour=False, with_info=True):
    from mcap_ros2.writer import Writer

    with open(path, "wb") as handle:
        writer = Writer(handle)
        image = writer.register_msgdef("sensor_msgs/msg/Image", IMAGE_DEF)
        compressed = writer.register_msgdef("sensor_msgs/msg/CompressedImage", COMPRESSED_DEF)
        info = writer.register_msgdef("sensor_msgs/msg/CameraInfo", CAMERA_INFO_DEF)
        for i, frame in enumerate(frames):
            t = 100.0 + i / 30.0
            ns = int(t * 1e9)
            h, w = frame.depth_m.shape
            if compressed_colour:
                ok, png = cv2.imencode(".png", frame.rgb[..., ::-1])
                writer.write_message("/camera/color/image_raw/compressed", compressed,
                                     {"header": header(t), "format": "png", "data": png.tobytes()}, ns, ns)
            else:
                rgb = frame.rgb[..., ::-1] if colour_encoding == "bgr8" else frame.rgb
                writer.write_message("/camera/color/image_raw", image,
                                     {"header": header(t), "height": h, "width": w, "encoding": colour_encoding,
                                      "is_bigendian": 0, "step": 3 * w, "data": np.ascontiguousarray(rgb).tobytes()},
                                     ns, ns)
            depth_mm = np.round(frame.depth_m * 1000.0).astype(np.uint16)
            writer.write_message("/camera/depth/image_rect_raw", image,
                                 {"header": header(t + 0.004), "height": h, "width": w, "encoding": "16UC1",
                                  "is_bigendian": 0, "step": 2 * w, "data": depth_mm.tobytes()}, ns + 4_000_000,
                                 ns + 4_000_000)
            if with_info and i == 0:
                k = intrinsics
                writer.write_message("/camera/color/camera_info", info, {
                    "header": header(t), "height": h, "width": w, "distortion_model": "plumb_bob", "d": [0.0] * 5,
                    "k": [k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0], "r": [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0],
                    "p": [k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0], "binning_x": 0,
                    "binning_y": 0, "roi": {"x_offset": 0, "y_offset": 0, "height": 0, "width": 0,
                                            "do_rectify": False}}, ns, ns)
        writer.finish()


def write_foxglove(path, frames, intrinsics):
    from foxglove_schemas_protobuf.CameraCalibration_pb2 import CameraCalibration
    from foxglove_schemas_protobuf.CompressedImage_pb2 import CompressedImage
    from foxglove_schemas_protobuf.RawImage_pb2 import RawImage
    from mcap_protobuf.writer import Writer

    with open(path, "wb") as handle:
        writer = Writer(handle)
        for i, frame in enumerate(frames):
            t = 5.0 + i / 15.0
            ns = int(t * 1e9)
            h, w = frame.depth_m.shape
            colour = CompressedImage(frame_id="cam", format="png", data=cv2.imencode(".png", frame.rgb[..., ::-1])[1].tobytes())
            colour.timestamp.FromNanoseconds(ns)
            writer.write_message("/cam/rgb", colour, log_time=ns, publish_time=ns)
            depth = RawImage(frame_id="cam", width=w, height=h, encoding="32FC1", step=4 * w,
                             data=frame.depth_m.astype(np.float32).tobytes())
            depth.timestamp.FromNanoseconds(ns)
            writer.write_message("/cam/depth", depth, log_time=ns, publish_time=ns)
            if i == 0:
                k = intrinsics
                calibration = CameraCalibration(frame_id="cam", width=w, height=h, distortion_model="plumb_bob",
                                                K=[k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0])
                calibration.timestamp.FromNanoseconds(ns)
                writer.write_message("/cam/calibration", calibration, log_time=ns, publish_time=ns)
        writer.finish()


@pytest.mark.parametrize("encoding", ["rgb8", "bgr8", "png"])
def test_a_ros2_mcap_reads_as_the_frames_written(tmp_path, frames, encoding):
    written, intrinsics = frames
    path = tmp_path / "bag.mcap"
    write_ros2(path, written, intrinsics, "bgr8" if encoding == "bgr8" else "rgb8", compressed_colour=encoding == "png")
    source = open_source(path)
    assert source.kind == "mcap" and len(source) == 3
    assert source.topics[1] == "/camera/depth/image_rect_raw"
    assert source.intrinsics == intrinsics and "camera_info" in source.intrinsics_origin
    assert np.allclose(source.timestamps, 100.004 + np.arange(3) / 30.0, atol=1e-6)  # depth header stamps
    for i, frame in enumerate(source):
        assert np.array_equal(frame.rgb, written[i].rgb)
        assert np.abs(frame.depth_m - written[i].depth_m).max() <= 0.0005 + 1e-6  # millimetre storage


def test_a_foxglove_mcap_reads_as_the_frames_written(tmp_path, frames):
    written, intrinsics = frames
    path = tmp_path / "fox.mcap"
    write_foxglove(path, written, intrinsics)
    source = open_source(path)
    assert source.topics == ("/cam/rgb", "/cam/depth") and len(source) == 3
    assert source.intrinsics == intrinsics
    frame = source[2]
    assert np.array_equal(frame.rgb, written[2].rgb) and np.array_equal(frame.depth_m, written[2].depth_m)
    assert abs(frame.timestamp - (5.0 + 2 / 15.0)) < 1e-6


def test_topics_can_be_named_and_bad_mcaps_are_one_clear_error(tmp_path, frames):
    written, intrinsics = frames
    path = tmp_path / "bag.mcap"
    write_ros2(path, written, intrinsics, with_info=False)
    source = open_source(path, rgb_topic="/camera/color/image_raw", depth_topic="/camera/depth/image_rect_raw")
    assert "PrimeSense default" in source.intrinsics_origin  # no calibration message
    with pytest.raises(InputError, match="--depth-topic /nope: no such image topic"):
        open_source(path, depth_topic="/nope")
    cut = tmp_path / "cut.mcap"
    data = path.read_bytes()
    cut.write_bytes(data[: len(data) // 2])  # cut mid-chunk
    with pytest.raises(InputError, match="cut.mcap: truncated or corrupt MCAP"):
        open_source(cut)
    info_only = tmp_path / "info.mcap"
    from mcap_ros2.writer import Writer

    with open(info_only, "wb") as handle:
        writer = Writer(handle)
        schema = writer.register_msgdef("sensor_msgs/msg/CameraInfo", CAMERA_INFO_DEF)
        writer.write_message("/camera_info", schema, {"header": header(1.0), "height": 480, "width": 640,
                                                     "k": [1.0] * 9}, 1, 1)
        writer.finish()
    with pytest.raises(InputError, match="info.mcap: no image topics"):
        open_source(info_only)
    assert_one_line_error(floorplan("info", cut), "cut.mcap", "truncated or corrupt MCAP")
    assert_one_line_error(floorplan("info", path, "--rgb-topic", "/nope"), "--rgb-topic /nope")
    described = floorplan("info", path, "--json")
    assert described.returncode == 0 and '"kind": "mcap"' in described.stdout


def test_map_writes_poses_walls_and_plan_as_mcap_for_foxglove(tmp_path):
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    from tests.test_cli import SPECS

    out = tmp_path / "run.mcap"
    result = floorplan("map", SPECS / "two_rooms.toml", "--limit", "40", "--every", "2", "--poses", "gt",
                       "--out", tmp_path / "map", "--mcap-out", out)
    assert result.returncode == 0, result.stderr
    plan = json.loads((tmp_path / "map" / "floorplan.json").read_text())
    messages: dict[str, list] = {}
    with open(out, "rb") as handle:
        reader = make_reader(handle, decoder_factories=[DecoderFactory()])
        schemas = {c.topic: reader.get_summary().schemas[c.schema_id].name
                   for c in reader.get_summary().channels.values()}
        for _, channel, _, decoded in reader.iter_decoded_messages():
            messages.setdefault(channel.topic, []).append(decoded)
    assert schemas == {"/tf": "foxglove.FrameTransform", "/trajectory": "foxglove.PosesInFrame",
                       "/walls": "foxglove.SceneUpdate", "/floorplan": "foxglove.SceneUpdate"}
    assert len(messages["/tf"]) == 40 and len(messages["/trajectory"][0].poses) == 40
    (walls,) = messages["/walls"]
    assert len(walls.entities) == len(plan["walls"]) > 0
    assert sum(len(e.cubes) for e in walls.entities) == sum(len(w["segments"]) for w in plan["walls"])
    (drawing,) = messages["/floorplan"]
    texts = [t.text for e in drawing.entities for t in e.texts]
    assert len(texts) == len(plan["rooms"]) and all("m\u00b2" in t for t in texts)
    with pytest.raises(InputError, match="no image topics"):  # a map is not a recording
        open_source(out)


def test_a_foxglove_mcap_in_json_encoding_reads_too(tmp_path, frames):
    import base64

    from mcap.writer import Writer

    written, intrinsics = frames
    path = tmp_path / "fox_json.mcap"
    with open(path, "wb") as handle:
        writer = Writer(handle)
        writer.start()
        # Foxglove's JSON schemas are jsonschema text; reading needs only their names.
        schemas = {name: writer.register_schema(f"foxglove.{name}", "jsonschema", b"{}")
                   for name in ("RawImage", "CameraCalibration")}
        channels = {topic: writer.register_channel(topic, "json", schemas[name])
                    for topic, name in (("/rgb", "RawImage"), ("/depth", "RawImage"), ("/info", "CameraCalibration"))}
        k = intrinsics
        for i, frame in enumerate(written):
            ns = 10_000_000_000 + i * 50_000_000
            stamp = {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}
            h, w = frame.depth_m.shape
            messages = {"/rgb": {"timestamp": stamp, "frame_id": "cam", "width": w, "height": h, "encoding": "rgb8",
                                 "step": 3 * w, "data": base64.b64encode(frame.rgb.tobytes()).decode()},
                        "/depth": {"timestamp": stamp, "frame_id": "cam", "width": w, "height": h,
                                   "encoding": "16UC1", "step": 2 * w,
                                   "data": base64.b64encode(np.round(frame.depth_m * 1000).astype(np.uint16)
                                                            .tobytes()).decode()}}
            if i == 0:
                messages["/info"] = {"timestamp": stamp, "frame_id": "cam", "width": w, "height": h,
                                     "K": [k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1]}
            for topic, message in messages.items():
                writer.add_message(channels[topic], ns, json.dumps(message).encode(), ns)
        writer.finish()
    source = open_source(path)
    assert source.topics == ("/rgb", "/depth") and len(source) == 3 and source.intrinsics == intrinsics
    frame = source[1]
    assert np.array_equal(frame.rgb, written[1].rgb) and np.abs(frame.depth_m - written[1].depth_m).max() <= 5e-4 + 1e-6
