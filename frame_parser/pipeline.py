"""``parse_frame``: the paper's six stages in order, each result kept, each timed.

Sec. II-A segmentation -> II-B planes -> II-C Manhattan frame -> II-D walls
-> II-E intervals -> II-F layout. A frame without a recoverable floor or
walls is a result (``FrameParse.ok`` is False and ``reason`` says why), not
an exception.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from frame_parser.config import ParserConfig, SensorConfig
from frame_parser.far_floor import FarFloor, find_far_floor
from frame_parser.frame import RGBDFrame
from frame_parser.intervals import Intervals, divide_field_of_view
from frame_parser.layout import Layout, extract_layout, render_layout, show_far_lintels, show_walls_in_front
from frame_parser.manhattan import ManhattanFrame, find_manhattan_frame
from frame_parser.planes import PlaneSet, extract_planes
from frame_parser.segmentation import Segmentation, segment
from frame_parser.walls import WallSet, find_walls

STAGES = ("segmentation", "planes", "manhattan", "walls", "far_floor", "intervals", "layout", "render")


@dataclass(frozen=True)
class FrameParse:
    """Everything the parser found in one frame.

    Attributes
    ----------
    frame : RGBDFrame
    segmentation, planes, manhattan, walls, intervals, layout
        Each stage's result (the last three are None when the frame has no floor or walls).
    layout_labels : (H, W) uint16
        The 2.5D model per pixel: 0 nothing, 1 floor, 2 ceiling, 10 + wall id.
    layout_depth_m : (H, W) float32
        Its depth, 0 where none.
    timings_ms : dict
        Milliseconds per stage, and ``total``.
    far_floor : FarFloor or None
        The floor seen in colour beyond the sensor's range and the far walls (ours; None without a floor).
    """

    frame: RGBDFrame
    segmentation: Segmentation
    planes: PlaneSet
    manhattan: ManhattanFrame
    walls: WallSet | None
    intervals: Intervals | None
    layout: Layout | None
    layout_labels: np.ndarray
    layout_depth_m: np.ndarray
    timings_ms: dict = field(default_factory=dict)
    far_floor: FarFloor | None = None

    @property
    def ok(self) -> bool:
        """A layout was recovered."""
        return self.layout is not None

    @property
    def reason(self) -> str:
        """Why there is no layout ('' when there is one)."""
        if self.ok:
            return ""
        if not self.manhattan.found:
            return self.manhattan.reason
        return "no wall survived the wall tests of Sec. II-D"


def parse_frame(frame: RGBDFrame, config: ParserConfig | None = None, sensor: SensorConfig | None = None,
                seed: int = 0) -> FrameParse:
    """Parse one RGB-D frame (Taylor & Cowley, RSS 2012, Sec. II).

    Parameters
    ----------
    frame : RGBDFrame
    config : ParserConfig, optional
        Defaults if omitted.
    sensor : SensorConfig, optional
        The depth noise model (sets the disparity bands).
    seed : int
        RANSAC seed; the parse is deterministic for a given seed.
    """
    config = config or ParserConfig()
    sensor = sensor or SensorConfig()
    timings: dict[str, float] = {}
    clock = time.perf_counter()

    def lap(name: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        timings[name] = round((now - clock) * 1000.0, 2)
        clock = now

    started = clock
    seg = segment(frame.rgb, config.segmentation)
    lap("segmentation")
    planes = extract_planes(frame.depth_m, frame.intrinsics, seg, config.planes, sensor, seed)
    lap("planes")
    # The Manhattan and wall stages back-project only the pixels they use (every 2nd; the walls' own).
    manhattan = find_manhattan_frame(frame.depth_m, frame.intrinsics, planes, config.manhattan)
    lap("manhattan")
    walls = intervals = layout = far = None
    h, w = frame.depth_m.shape
    labels, depth = np.zeros((h, w), np.uint16), np.zeros((h, w), np.float32)
    if manhattan.found:
        walls = find_walls(frame.depth_m, frame.intrinsics, planes, manhattan, config.walls,
                           near_m=sensor.min_range_m, far_m=sensor.max_range_m - sensor.dropout_ramp_m, rgb=frame.rgb)
        lap("walls")
        far = find_far_floor(frame.rgb, frame.depth_m, frame.intrinsics, planes, manhattan, walls, config.far_floor,
                             sensor.max_range_m, (sensor.min_range_m, sensor.max_range_m - sensor.dropout_ramp_m),
                             sensor.grazing_angle_deg, seg.edges)
        walls = far.walls
        lap("far_floor")
        if walls.observed:
            intervals = divide_field_of_view(frame.intrinsics, manhattan, walls, config.intervals)
            lap("intervals")
            layout = extract_layout(frame.depth_m, frame.intrinsics, planes, manhattan, walls, intervals,
                                    config.layout, sensor, far)
            lap("layout")
            labels, depth = render_layout(frame.intrinsics, manhattan, walls, intervals, layout)
            if config.layout.walls_in_front_rel > 0:
                show_walls_in_front(labels, depth, frame.depth_m, frame.intrinsics, manhattan, walls,
                                    config.layout.walls_in_front_rel)
            if far.lintels is not None:
                show_far_lintels(labels, depth, far.lintels, frame.intrinsics, manhattan, walls)
            lap("render")
    timings["total"] = round((time.perf_counter() - started) * 1000.0, 2)
    return FrameParse(frame, seg, planes, manhattan, walls, intervals, layout, labels, depth, timings, far)
