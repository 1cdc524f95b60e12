"""Writing a parse: ``parse.json``, ``layout.png``, ``layout_depth.png``, ``stages.png``.

``parse.json`` (schema ``frame_parse/1``): image size; gravity and the floor in
the camera frame; ``camera_from_manhattan``; the ceiling height (null when
none was seen); walls with their camera-frame plane (n . x = d, n toward the
camera), Manhattan axis, backdrop flag (not observed) and observed segments
``[x0, y0, x1, y1]`` in the Manhattan frame (camera at the origin, z up,
metres) — for a ``blind`` wall (a hypothesis where the image's side has no
reading, nearer than the sensor reads) the band it would fill, for a ``far``
wall (where the floor seen in colour beyond the sensor's range ends) the
stretch where it does; the labelled
intervals; per-stage timings; ``ok`` and ``reason``.
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np

from frame_parser.errors import InputError
from frame_parser.render import stages_sheet

SCHEMA = "frame_parse/1"


def parse_to_dict(parse) -> dict:
    """The JSON form of a FrameParse."""
    k = parse.frame.intrinsics
    m = parse.manhattan
    out = {"schema": SCHEMA, "image_size": [k.width, k.height], "frame_index": parse.frame.index,
           "timestamp": parse.frame.timestamp, "ok": parse.ok, "reason": parse.reason,
           "gravity_c": _round(m.gravity_c), "camera_from_manhattan": _round(m.camera_from_manhattan),
           "floor": None, "ceiling_height_m": None if m.ceiling_height_m is None else round(m.ceiling_height_m, 4),
           "camera_height_m": round(m.camera_height_m, 4) if m.found or m.floor_plane >= 0 else None,
           "walls": [], "intervals": [], "timings_ms": parse.timings_ms,
           "frames": "normal_c/offset_m: camera frame, n . x = d, n toward the camera; segments: "
                     "[x0, y0, x1, y1] in the Manhattan frame (camera at origin, z up), metres"}
    if m.floor_plane >= 0:
        floor = parse.planes.planes[m.floor_plane]
        out["floor"] = {"normal_c": _round(floor.normal_c), "offset_m": round(floor.offset_m, 4)}
    if parse.walls is not None:
        for wall in parse.walls.walls:
            segments = []
            for s0, s1 in wall.segments_m:
                a, b = np.zeros(2), np.zeros(2)
                a[wall.axis] = b[wall.axis] = wall.position_m
                a[1 - wall.axis], b[1 - wall.axis] = s0, s1
                segments.append(_round(np.concatenate([a, b])))
            out["walls"].append({"id": wall.wall_id, "normal_c": _round(wall.normal_c(m.camera_from_manhattan)),
                                 "offset_m": round(wall.offset_m, 4), "axis": "xy"[wall.axis],
                                 "backdrop": wall.backdrop, "blind": wall.blind, "far": wall.far,
                                 "segments": segments,
                                 "z_range_m": _round(np.array(wall.z_range_m))})
    if parse.layout is not None:
        out["intervals"] = [{"start_rad": round(a, 5), "end_rad": round(b, 5), "wall": int(j)}
                            for a, b, j in parse.layout.spans]
    return out


def write_parse(parse, out_dir: str | Path) -> Path:
    """Write the four per-frame outputs into ``out_dir`` (created)."""
    out_dir = Path(out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise InputError(f"{out_dir}: cannot create output folder ({error.strerror or error})") from None
    (out_dir / "parse.json").write_text(json.dumps(parse_to_dict(parse), indent=1) + "\n")
    cv2.imwrite(str(out_dir / "layout.png"), parse.layout_labels.astype(np.uint16))
    depth_mm = np.clip(np.round(parse.layout_depth_m * 1000.0), 0, 65535).astype(np.uint16)
    cv2.imwrite(str(out_dir / "layout_depth.png"), depth_mm)
    cv2.imwrite(str(out_dir / "stages.png"), cv2.cvtColor(stages_sheet(parse), cv2.COLOR_RGB2BGR))
    return out_dir


def _round(values: np.ndarray, digits: int = 6) -> list:
    return np.round(np.asarray(values, np.float64), digits).tolist()
