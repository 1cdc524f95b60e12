"""MCAP recordings (ROS 2 bags, Foxglove): colour, depth and camera calibration messages as frames.

Supported messages, decoded with the published schemas the file carries:

- ROS 2 (CDR): ``sensor_msgs/msg/Image``, ``sensor_msgs/msg/CompressedImage``
  and ``sensor_msgs/msg/CameraInfo``;
- Foxglove (protobuf, or Foxglove's JSON encoding): ``foxglove.RawImage``,
  ``foxglove.CompressedImage`` and ``foxglove.CameraCalibration``.

Topics are found from the first message of each image channel: depth is
``16UC1`` / ``mono16`` (millimetres) or ``32FC1`` (metres), also as a
16-bit PNG (``compressedDepth``); colour is ``rgb8``, ``bgr8``, ``rgba8``,
``bgra8``, ``mono8`` or a JPEG / PNG. Several candidates of one kind are
decided by their names ('depth', 'color', 'rgb'), or by ``--rgb-topic`` /
``--depth-topic``. Each depth message is paired with the colour message
nearest in header stamp, within ``sources.pair_max_dt_s`` (as TUM's
associate.py). Intrinsics come from ``--camera``, else the calibration
message on the colour topic's namespace (else any), else the config, else
the PrimeSense default; depth is assumed registered to colour.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from frame_parser.errors import InputError
from frame_parser.frame import CameraIntrinsics, RGBDFrame
from mapper.sources.base import FrameSource
from mapper.sources.images import decode_quietly
from mapper.sources.intrinsics import PRIMESENSE_DEFAULT, check_plausible, read_camera_json

IMAGE_SCHEMAS = {"sensor_msgs/msg/Image": "ros_raw", "sensor_msgs/msg/CompressedImage": "ros_compressed",
                 "foxglove.RawImage": "fox_raw", "foxglove.CompressedImage": "fox_compressed"}
CALIBRATION_SCHEMAS = ("sensor_msgs/msg/CameraInfo", "foxglove.CameraCalibration")
DEPTH_ENCODINGS = {"16UC1": 1000.0, "mono16": 1000.0, "32FC1": 1.0}
"""Depth encoding -> stored value per metre."""
COLOUR_ENCODINGS = ("rgb8", "bgr8", "rgba8", "bgra8", "mono8")


@dataclass(frozen=True)
class _Message:
    stamp: float  # header stamp, s
    log_time: int  # ns, for finding the message again


def _decoders():
    from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoders
    from mcap_ros2.decoder import DecoderFactory as Ros2Decoders

    return [Ros2Decoders(), ProtobufDecoders(), _FoxgloveJsonDecoders()]


class _FoxgloveJsonDecoders:  # mcap's DecoderFactory interface: decoder_for
    """Foxglove's JSON encoding of its schemas (``bytes`` fields base64, times as ``{sec, nsec}``), read into
    objects with the protobuf messages' attribute names, so that one code path reads both."""

    def decoder_for(self, message_encoding: str, schema):
        if message_encoding != "json" or schema is None or not schema.name.startswith("foxglove."):
            return None
        return _decode_foxglove_json


def _decode_foxglove_json(data: bytes):
    import base64
    import json
    from types import SimpleNamespace

    fields = json.loads(data)
    stamp = fields.get("timestamp") or {}
    fields["timestamp"] = SimpleNamespace(seconds=int(stamp.get("sec", 0)), nanos=int(stamp.get("nsec", 0)))
    if isinstance(fields.get("data"), str):
        fields["data"] = base64.b64decode(fields["data"])
    return SimpleNamespace(**fields)


def _stamp(message) -> float:
    if hasattr(message, "header"):  # ROS 2
        return message.header.stamp.sec + 1e-9 * message.header.stamp.nanosec
    return message.timestamp.seconds + 1e-9 * message.timestamp.nanos  # Foxglove


def _kind(style: str, message) -> str | None:
    """'depth', 'colour' or None for an image message."""
    if style in ("ros_raw", "fox_raw"):
        if message.encoding in DEPTH_ENCODINGS:
            return "depth"
        return "colour" if message.encoding in COLOUR_ENCODINGS else None
    text = message.format.lower()
    if "compresseddepth" in text or "16uc1" in text:
        return "depth"
    return "colour" if any(f in text for f in ("jpeg", "jpg", "png", "webp")) else None


class McapSource(FrameSource):
    """RGB-D frames from one MCAP file."""

    kind = "mcap"

    @classmethod
    def open(cls, path: str | Path, camera_file=None, config=None, rgb_topic: str | None = None,
             depth_topic: str | None = None) -> "McapSource":
        """Index the file's colour and depth messages; :class:`InputError` with one clear line otherwise."""
        path = Path(path)
        max_dt = config.sources.pair_max_dt_s if config is not None else 0.02
        try:
            source = cls(path, camera_file, getattr(config, "camera", None), rgb_topic, depth_topic, max_dt)
            source.check_depth(config)
            return source
        except InputError:
            raise
        except Exception as error:  # mcap raises its own and struct/EOF errors for a damaged file
            raise InputError(f"{path}: truncated or corrupt MCAP ({type(error).__name__}: {error})") from None

    def __init__(self, path: Path, camera_file, config_camera, rgb_topic, depth_topic, max_dt: float) -> None:
        from mcap.reader import make_reader

        with open(path, "rb") as handle:
            reader = make_reader(handle, decoder_factories=_decoders())
            summary = reader.get_summary()
            if summary is None:
                raise InputError(f"{path}: MCAP without a summary section (cut short?); nothing indexed to read")
            channels = {c.id: c for c in summary.channels.values()}
            schemas = {s.id: s.name for s in summary.schemas.values()}
            image_topics = {c.topic: IMAGE_SCHEMAS[schemas[c.schema_id]] for c in channels.values()
                            if schemas.get(c.schema_id) in IMAGE_SCHEMAS}
            calibration_topics = [c.topic for c in channels.values() if schemas.get(c.schema_id) in CALIBRATION_SCHEMAS]
            if not image_topics:
                found = ", ".join(sorted(f"{c.topic} ({schemas.get(c.schema_id, '?')})" for c in channels.values()))
                raise InputError(f"{path}: no image topics (found: {found or 'no channels'}); "
                                 f"expected {', '.join(IMAGE_SCHEMAS)}")
            for topic, given in ((rgb_topic, "--rgb-topic"), (depth_topic, "--depth-topic")):
                if topic is not None and topic not in image_topics:
                    raise InputError(f"{path}: {given} {topic}: no such image topic "
                                     f"(image topics: {', '.join(sorted(image_topics))})")
            kinds: dict[str, str] = {}
            stamps: dict[str, list[_Message]] = {t: [] for t in image_topics}
            calibration = {}
            encodings: dict[str, str] = {}
            for schema, channel, message, decoded in reader.iter_decoded_messages(
                    topics=list(image_topics) + calibration_topics, log_time_order=True):
                topic = channel.topic
                if topic in calibration_topics:
                    calibration.setdefault(topic, decoded)
                    continue
                if topic not in kinds:
                    kinds[topic] = _kind(image_topics[topic], decoded) or "other"
                    encodings[topic] = getattr(decoded, "encoding", None) or getattr(decoded, "format", "")
                stamps[topic].append(_Message(_stamp(decoded), message.log_time))
        self._rgb_topic = rgb_topic or _choose(path, kinds, "colour", ("color", "rgb", "image"), "--rgb-topic")
        self._depth_topic = depth_topic or _choose(path, kinds, "depth", ("depth",), "--depth-topic")
        self._styles = {t: image_topics[t] for t in (self._rgb_topic, self._depth_topic)}
        colour, depth = stamps[self._rgb_topic], stamps[self._depth_topic]
        pairs = _associate(colour, depth, max_dt)
        if not pairs:
            raise InputError(f"{path}: no colour message of {self._rgb_topic} within {max_dt} s of a depth message of "
                             f"{self._depth_topic} ({len(colour)} colour, {len(depth)} depth messages)")
        self._pairs = pairs
        if camera_file is not None:
            intrinsics, _, _ = read_camera_json(camera_file, 1000.0)
            origin = f"--camera {camera_file}"
        else:
            info_topic = _calibration_for(self._rgb_topic, list(calibration)) or _calibration_for(
                self._depth_topic, list(calibration))
            if info_topic is not None:
                intrinsics = _intrinsics(path, info_topic, calibration[info_topic])
                origin = f"{info_topic} in the file"
            elif config_camera is not None:
                intrinsics, origin = config_camera.intrinsics(), "the [camera] section of the config"
            else:
                intrinsics = PRIMESENSE_DEFAULT.intrinsics
                origin = "PrimeSense default (no calibration message in the file)"
        per_metre = DEPTH_ENCODINGS.get(encodings.get(self._depth_topic), 1000.0)  # compressed depth: mm PNG
        super().__init__(path, intrinsics, origin, per_metre, np.array([d.stamp for _, d in pairs]))
        self.notes.append(f"colour {self._rgb_topic}, depth {self._depth_topic}: {len(pairs)} pairs of "
                          f"{len(colour)} colour and {len(depth)} depth messages")
        self._handle = None
        self._depth_encoding = encodings.get(self._depth_topic) or "compressed"

    def depth_scale_setting(self, scale: float) -> str:
        """An MCAP's depth scale is its depth encoding's (16UC1 millimetres, 32FC1 metres): the recording's to fix."""
        return f"the depth topic's encoding ({self._depth_encoding}) implies {self.depth_scale:g}; re-record or convert it"

    @property
    def topics(self) -> tuple[str, str]:
        """(colour topic, depth topic) in use."""
        return self._rgb_topic, self._depth_topic

    def _read(self, topic: str, log_time: int):
        from mcap.reader import SeekingReader

        if self._handle is None:
            self._handle = open(self.path, "rb")
            self._reader = SeekingReader(self._handle, decoder_factories=_decoders())
        for _, _, _, decoded in self._reader.iter_decoded_messages(topics=[topic], starting_at=log_time,
                                                                    ending_at=log_time):
            return decoded
        raise InputError(f"{self.path}: message of {topic} at log time {log_time} ns not found")

    def _load(self, index: int) -> RGBDFrame:
        colour_message, depth_message = self._pairs[index]
        try:
            rgb = _colour_image(self._styles[self._rgb_topic], self._read(self._rgb_topic, colour_message.log_time))
            depth_m = _depth_image(self._styles[self._depth_topic], self._read(self._depth_topic, depth_message.log_time))
        except InputError:
            raise
        except Exception as error:
            raise InputError(f"{self.path}: frame {index}: cannot decode ({type(error).__name__}: {error})") from None
        if rgb.shape[:2] != depth_m.shape:
            raise InputError(f"{self.path}: frame {index}: depth is {depth_m.shape[1]}x{depth_m.shape[0]} but colour "
                             f"is {rgb.shape[1]}x{rgb.shape[0]}")
        k = self.intrinsics
        if (k.width, k.height) != (rgb.shape[1], rgb.shape[0]):
            raise InputError(f"{self.path}: frame {index}: image is {rgb.shape[1]}x{rgb.shape[0]} but the intrinsics "
                             f"({self.intrinsics_origin}) are for {k.width}x{k.height}")
        return RGBDFrame(rgb, depth_m, k, float(self.timestamps[index]), index)

    def __del__(self) -> None:
        if getattr(self, "_handle", None) is not None:
            self._handle.close()


def _choose(path: Path, kinds: dict[str, str], kind: str, hints: tuple[str, ...], option: str) -> str:
    candidates = sorted(t for t, k in kinds.items() if k == kind)
    if not candidates:
        raise InputError(f"{path}: no {kind} image topic (image topics: "
                         f"{', '.join(f'{t} ({k})' for t, k in sorted(kinds.items()))}); name one with {option}")
    if len(candidates) > 1:
        named = [t for t in candidates if any(h in t.lower() for h in hints)]
        if len(named) != 1:
            raise InputError(f"{path}: several {kind} topics ({', '.join(candidates)}); choose one with {option}")
        return named[0]
    return candidates[0]


def _associate(colour: list[_Message], depth: list[_Message], max_dt: float) -> list[tuple[_Message, _Message]]:
    """Each depth message with the nearest unused colour message within ``max_dt``, in time order."""
    if not colour:
        return []
    times = np.array([c.stamp for c in colour])
    used: set[int] = set()
    pairs = []
    for d in sorted(depth, key=lambda m: m.stamp):
        nearest = int(np.argmin(np.abs(times - d.stamp)))
        if abs(times[nearest] - d.stamp) <= max_dt and nearest not in used:
            used.add(nearest)
            pairs.append((colour[nearest], d))
    return pairs


def _calibration_for(image_topic: str, calibration_topics: list[str]) -> str | None:
    """The calibration topic in the image topic's namespace (``/camera/color/image_raw`` -> ``/camera/color/...``)."""
    namespace = image_topic.rsplit("/", 1)[0]
    for topic in calibration_topics:
        if topic.rsplit("/", 1)[0] == namespace:
            return topic
    return calibration_topics[0] if len(calibration_topics) == 1 else None


def _intrinsics(path: Path, topic: str, message) -> CameraIntrinsics:
    k = list(message.k) if hasattr(message, "k") else list(message.K)
    if len(k) != 9 or k[0] <= 0 or k[4] <= 0 or message.width <= 0 or message.height <= 0:
        raise InputError(f"{path}: {topic}: calibration without a usable camera matrix K (or size)")
    try:
        intrinsics = CameraIntrinsics(float(k[0]), float(k[4]), float(k[2]), float(k[5]), int(message.width),
                                      int(message.height))
    except InputError as error:
        raise InputError(f"{path}: {topic}: {error}") from None
    check_plausible(intrinsics, f"{path}: {topic}")
    return intrinsics


def _raw_array(message, dtype, channels: int) -> np.ndarray:
    height, width, step = int(message.height), int(message.width), int(message.step)
    data = np.frombuffer(bytes(message.data), dtype=np.uint8)
    if step < width * channels * np.dtype(dtype).itemsize or len(data) < step * height:
        raise InputError(f"image data too short: {len(data)} bytes for {width}x{height}, step {step}")
    rows = data[:step * height].reshape(height, step)[:, :width * channels * np.dtype(dtype).itemsize]
    array = rows.copy().view(dtype)
    if getattr(message, "is_bigendian", False):
        array = array.byteswap()
    return array.reshape(height, width, channels) if channels > 1 else array.reshape(height, width)


def _colour_image(style: str, message) -> np.ndarray:
    if style in ("ros_raw", "fox_raw"):
        encoding = message.encoding
        channels = {"rgb8": 3, "bgr8": 3, "rgba8": 4, "bgra8": 4, "mono8": 1}.get(encoding)
        if channels is None:
            raise InputError(f"colour encoding {encoding!r} not supported ({', '.join(COLOUR_ENCODINGS)})")
        image = _raw_array(message, np.uint8, channels)
        if encoding == "mono8":
            return np.ascontiguousarray(np.repeat(image[..., None], 3, axis=2))
        image = image[..., :3]
        return np.ascontiguousarray(image[..., ::-1] if encoding.startswith("bgr") else image)
    decoded, said = decode_quietly(bytes(message.data), cv2.IMREAD_COLOR)
    if decoded is None or "Corrupt JPEG data" in said:
        raise InputError(f"compressed colour image ({message.format}) does not decode")
    return np.ascontiguousarray(decoded[..., ::-1])


def _depth_image(style: str, message) -> np.ndarray:
    if style in ("ros_raw", "fox_raw"):
        per_metre = DEPTH_ENCODINGS.get(message.encoding)
        if per_metre is None:
            raise InputError(f"depth encoding {message.encoding!r} not supported ({', '.join(DEPTH_ENCODINGS)})")
        dtype = np.float32 if message.encoding == "32FC1" else np.uint16
        depth = _raw_array(message, dtype, 1).astype(np.float32) / per_metre
    else:
        data = bytes(message.data)
        if "compresseddepth" in message.format.lower():
            data = data[12:]  # compressed_depth_image_transport's 12-byte config header precedes the PNG
        decoded, _ = decode_quietly(data, cv2.IMREAD_UNCHANGED)
        if decoded is None or decoded.dtype != np.uint16 or decoded.ndim != 2:
            raise InputError(f"compressed depth ({message.format}) is not a 16-bit single-channel PNG")
        depth = decoded.astype(np.float32) / 1000.0
    depth[~np.isfinite(depth) | (depth < 0)] = 0.0
    return depth
