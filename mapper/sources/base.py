"""The frame-source interface every reader implements.

A source is a sequence of :class:`~frame_parser.frame.RGBDFrame` in source
order, indexed 0, 1, ...; that index, zero-padded to 6 digits, names every
per-frame output. Iterating skips frames that cannot be read, with a warning
each and a count in :attr:`FrameSource.skipped`; indexing raises
:class:`InputError` for them.
"""

from __future__ import annotations

import abc
import logging
import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from frame_parser.errors import InputError
from frame_parser.frame import CameraIntrinsics, RGBDFrame
from mapper.sources.images import read_color, read_depth

log = logging.getLogger("floorplan.sources")

MIRROR_Y = np.diag([1.0, -1.0, 1.0, 1.0])

PLAUSIBLE_FRAMES = 5
"""Frames with depth readings :meth:`FrameSource.check_depth` looks at ..."""
PLAUSIBLE_SEARCH = 20
"""... among the first this many."""
NEAR_FACTOR, FAR_FACTOR = 0.9, 1.5
"""The plausible median depth: from NEAR_FACTOR x sensor.min_range_m to FAR_FACTOR x sensor.max_range_m."""
COMMON_DEPTH_SCALES = (1000.0, 5000.0)
"""Stored depth values per metre that recordings use (millimetres; TUM), tried when the scale looks wrong."""
TYPICAL_DEPTH_M = 2.0
"""Of several scales that fit, the one whose median is nearest this (log ratio) is suggested, m."""


def frame_name(index: int) -> str:
    """The 6-digit name of frame ``index`` in every per-frame output."""
    return f"{index:06d}"


@dataclass
class SkippedFrame:
    """A frame that could not be read, and why."""

    index: int
    reason: str


class FrameSource(abc.ABC):
    """An ordered, indexable sequence of RGB-D frames.

    Attributes
    ----------
    kind : str
        'tum', 'redwood', 'pair' or 'synthetic'.
    path : Path
        What the user named.
    intrinsics : CameraIntrinsics
    intrinsics_origin : str
        Where the intrinsics came from, for the user.
    depth_scale : float or None
        Stored depth value per metre (None for sources that render metres).
    timestamps : (N,) float64
        Seconds, per frame.
    notes : list of str
        Things the user should know about how the source was read.
    skipped : list of SkippedFrame
        Frames iteration had to skip.
    """

    kind: str = "source"

    def __init__(self, path: Path, intrinsics: CameraIntrinsics, intrinsics_origin: str,
                 depth_scale: float | None, timestamps: np.ndarray,
                 ground_truth: np.ndarray | None = None) -> None:
        self.path = path
        self.intrinsics = intrinsics
        self.intrinsics_origin = intrinsics_origin
        self.depth_scale = depth_scale
        self.timestamps = np.asarray(timestamps, np.float64)
        self._ground_truth = ground_truth
        self.notes: list[str] = []
        self.skipped: list[SkippedFrame] = []

    def __len__(self) -> int:
        return len(self.timestamps)

    def __getitem__(self, index: int) -> RGBDFrame:
        if isinstance(index, (bool, np.bool_)) or not isinstance(index, (int, np.integer)):
            raise TypeError(f"frame index must be an integer, got {type(index).__name__}")
        n = len(self)
        if not -n <= index < n:
            raise IndexError(f"frame {index} out of range (source has {n} frames)")
        return self._load(int(index) % n)

    def __iter__(self) -> Iterator[RGBDFrame]:
        return self.frames()

    def frames(self, every: int = 1, limit: int | None = None, start: int = 0) -> Iterator[RGBDFrame]:
        """Yield readable frames ``start``, ``start + every``, ..., at most ``limit`` of them.

        Unreadable frames are skipped with a warning and recorded in
        :attr:`skipped`; they do not count toward ``limit``.
        """
        if every < 1:
            raise InputError(f"--every must be >= 1, got {every}")
        yielded = 0
        for index in range(start, len(self), every):
            if limit is not None and yielded >= limit:
                return
            try:
                frame = self[index]
            except InputError as error:
                self.skipped.append(SkippedFrame(index, str(error)))
                log.warning("skipping frame %s: %s", frame_name(index), error)
                continue
            yielded += 1
            yield frame

    @property
    def has_ground_truth(self) -> bool:
        """Whether ground-truth camera poses exist for (some) frames."""
        return self._ground_truth is not None and bool(np.isfinite(self._ground_truth[:, 0, 0]).any())

    def ground_truth_pose(self, index: int) -> np.ndarray | None:
        """(4, 4) float64 ``world_from_camera`` of frame ``index``, or None if unknown."""
        if self._ground_truth is None:
            return None
        pose = self._ground_truth[index]
        return None if not np.isfinite(pose[0, 0]) else pose.copy()

    @property
    def duration_s(self) -> float:
        """Time from the first to the last frame, s."""
        return float(self.timestamps[-1] - self.timestamps[0]) if len(self) > 1 else 0.0

    @abc.abstractmethod
    def _load(self, index: int) -> RGBDFrame:
        """Read frame ``index`` (0 <= index < len); raise InputError if it cannot be read."""

    def check_depth(self, config=None, frames: int = PLAUSIBLE_FRAMES, search: int = PLAUSIBLE_SEARCH,
                    name: str | Path | None = None) -> None:
        """Raise :class:`InputError` when the first frames' depth is no scene an indoor RGB-D sensor measures.

        The median of the depth readings (every 4th pixel of up to ``frames`` frames with any,
        among the first ``search``) must lie within the sensor's range, from 0.9 x
        ``sensor.min_range_m`` to 1.5 x ``sensor.max_range_m`` (0.45 to 6.75 m for a Kinect v1).
        Outside it the depth scale is almost always wrong -- a TUM folder (5000 per metre) read as
        millimetres is five times too deep -- and the message names the scale that fits. No reading
        at all (every pixel 0) is an error too. ``sources.check_depth_scale = false`` turns it off.
        ``name`` is what the message names (default: the source's path).
        """
        from frame_parser.config import SensorConfig

        sensor = config.sensor if config is not None else SensorConfig()
        if self.depth_scale is None or (config is not None and not config.sources.check_depth_scale):
            return
        samples, looked = [], 0
        for index in range(min(len(self), search)):
            looked += 1
            try:
                depth = self._load(index).depth_m[::4, ::4]
            except InputError:
                continue
            if np.any(depth > 0):
                samples.append(depth[depth > 0])
                if len(samples) >= frames:
                    break
        where = "its only frame" if looked == 1 else f"the first {looked} frames"
        name = self.path if name is None else name
        if not samples:
            raise InputError(f"{name}: no depth reading in {where} (every depth pixel is 0): "
                             "nothing in the sensor's range, or blank depth images")
        median = float(np.median(np.concatenate(samples)))
        low, high = NEAR_FACTOR * sensor.min_range_m, FAR_FACTOR * sensor.max_range_m
        if low <= median <= high:
            return
        side = f"beyond the sensor's {sensor.max_range_m:g} m" if median > high else \
            f"nearer than the sensor's {sensor.min_range_m:g} m"
        message = (f"{name}: depth implausible for an indoor RGB-D sensor: median {median:.2f} m over "
                   f"{len(samples)} frame{'s' if len(samples) > 1 else ''} at depth_scale {self.depth_scale:g} per "
                   f"metre (from {self.intrinsics_origin}), {side}")
        fits = [(abs(math.log(median * self.depth_scale / s / TYPICAL_DEPTH_M)), s) for s in COMMON_DEPTH_SCALES
                if s != self.depth_scale and low <= median * self.depth_scale / s <= high]
        if fits:
            scale = min(fits)[1]
            message += (f"; at {scale:g} per metre it would be {median * self.depth_scale / scale:.2f} m: "
                        f"{self.depth_scale_setting(scale)}")
        else:
            message += (f"; no common depth scale ({' or '.join(f'{s:g}' for s in COMMON_DEPTH_SCALES)} per metre) "
                        "makes it plausible: damaged depth images, or not depth")
        raise InputError(message + " (sources.check_depth_scale = false reads it as it is)")

    def depth_scale_setting(self, scale: float) -> str:
        """How the user sets the depth scale to ``scale`` for this source (for messages)."""
        origin = self.intrinsics_origin
        if origin.startswith("--camera "):
            return f'set "depth_scale": {scale:g} in {origin[len("--camera "):]}'
        if origin.endswith("camera.json"):
            return f'set "depth_scale": {scale:g} in {origin}'
        if "[camera]" in origin:
            return f"set depth_scale = {scale:g} in the config's [camera] section"
        return f'give it a camera.json with "depth_scale": {scale:g}'

    def describe(self) -> dict:
        """What ``floorplan info`` reports."""
        k = self.intrinsics
        gt_count = 0 if self._ground_truth is None else int(np.isfinite(self._ground_truth[:, 0, 0]).sum())
        return {
            "source": str(self.path), "kind": self.kind, "frames": len(self),
            "resolution": [k.width, k.height],
            "intrinsics": {"fx": k.fx, "fy": k.fy, "cx": k.cx, "cy": k.cy},
            "intrinsics_origin": self.intrinsics_origin,
            "depth_scale": self.depth_scale,
            "duration_s": round(self.duration_s, 3),
            "ground_truth": self.has_ground_truth, "ground_truth_frames": gt_count,
            "notes": list(self.notes),
        }


class FileFrameSource(FrameSource):
    """A source whose frames are pairs of image files (TUM, Redwood, a single pair)."""

    def __init__(self, path: Path, color_paths: list[Path], depth_paths: list[Path], camera,
                 timestamps: np.ndarray, ground_truth: np.ndarray | None = None) -> None:
        super().__init__(path, camera.intrinsics, camera.origin, camera.depth_scale, timestamps, ground_truth)
        self.color_paths = color_paths
        self.depth_paths = depth_paths
        if camera.mirror_y:
            self.notes.append(
                "fy < 0 in the camera file (y axis up the image): using |fy| and the ground truth "
                "mirrored by diag(1, -1, 1), so images stay upright and poses stay proper rotations"
            )
            if ground_truth is not None:
                self._ground_truth = MIRROR_Y @ ground_truth @ MIRROR_Y

    def _load(self, index: int) -> RGBDFrame:
        color_path, depth_path = self.color_paths[index], self.depth_paths[index]
        rgb = read_color(color_path)
        depth_m = read_depth(depth_path, self.depth_scale)
        if rgb.shape[:2] != depth_m.shape:
            raise InputError(
                f"{depth_path}: depth is {depth_m.shape[1]}x{depth_m.shape[0]} but colour "
                f"{color_path.name} is {rgb.shape[1]}x{rgb.shape[0]}"
            )
        k = self.intrinsics
        if (k.width, k.height) != (rgb.shape[1], rgb.shape[0]):
            raise IntrinsicsMismatch(
                f"{color_path}: image is {rgb.shape[1]}x{rgb.shape[0]} but the intrinsics "
                f"({self.intrinsics_origin}) are for {k.width}x{k.height}"
            )
        return RGBDFrame(rgb, depth_m, k, float(self.timestamps[index]), index)

    def check_readable(self, config=None) -> None:
        """Read frames until one loads, then check the depth is plausible (:meth:`check_depth`);
        raise if intrinsics mismatch, nothing loads or the depth is implausible.

        Called once when the source is opened, so that a wrong camera file or depth scale is
        one error up front rather than a skip, or a wrong plan, on every frame.
        """
        first_error = None
        for index in range(len(self)):
            try:
                self._load(index)
                break
            except IntrinsicsMismatch:
                raise
            except InputError as error:
                first_error = first_error or error
                if index >= 20:
                    raise InputError(f"{self.path}: no readable frame among the first 21 ({first_error})") from None
        else:
            raise InputError(f"{self.path}: no readable frame among the first {len(self)} ({first_error})")
        self.check_depth(config)


class GroundTruthFrames(FrameSource):
    """The frames of a source that have a ground-truth pose; the others are skipped (warned and counted).

    For mapping with ground-truth poses: a frame without one has no place in the map, and carrying
    the last pose over it would put its walls in the wrong place.
    """

    def __init__(self, source: FrameSource) -> None:
        super().__init__(source.path, source.intrinsics, source.intrinsics_origin, source.depth_scale,
                         source.timestamps, source._ground_truth)
        self.kind = source.kind
        self.source = source
        self.notes = source.notes
        self.skipped = source.skipped

    def _load(self, index: int) -> RGBDFrame:
        if self.ground_truth_pose(index) is None:
            raise InputError(f"no ground-truth pose for this frame (at {self.timestamps[index]:.6f} s)")
        return self.source._load(index)


class IntrinsicsMismatch(InputError):
    """The images are not of the size the intrinsics describe."""

