"""Hostile inputs: every reader and command against a corpus of broken recordings (issue 6).

Each row of :data:`CASES` builds one hostile input in a temporary folder, most of them from a
small clean recording (a simulated walk through ``two_rooms``: 16 frames of 160 x 120, TUM
layout with ``camera.json`` and ground truth), and runs one ``floorplan`` command on it in a
subprocess, as a user would. Every row expects one of two outcomes:

- ``Error``: exit code 2 and exactly one line on stderr, naming the file and the problem;
- ``Skip``: the run finishes (exit code 0), the skip is logged on stderr, and counted in what the
  command writes (``summary.json``, or the ``checked`` line of ``floorplan info --check``).

Never a traceback, never a silently wrong map. Nothing here is committed data.
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import pytest

SPECS = Path(__file__).resolve().parents[1] / "datasets" / "synthetic"
W, H = 160, 120
SMALL_CAMERA = {"width": W, "height": H, "fx": 131.25, "fy": 131.25, "cx": 79.5, "cy": 59.5}
FRAMES = 32
MAPPED = "mapped"  # the clean recording's map, a folder inside it (the TUM reader ignores it)
PARSED = "parsed"  # ... and its first two frames parsed
MIDDLE = 7  # the frame a per-frame corruption hits
GT_GAP = 3  # frames MIDDLE, MIDDLE + 1, ... without a ground-truth pose


# -- the clean recording every case starts from -------------------------------------------------

@pytest.fixture(scope="module")
def clean(tmp_path_factory) -> Path:
    """A simulated TUM folder of ``FRAMES`` frames at 160 x 120 (depth 5000 per metre)."""
    import dataclasses

    from mapper.config import CameraConfig, Config
    from mapper.sources.synthetic.source import SyntheticSource, parse_synthetic
    from mapper.sources.synthetic.writer import write_simulation

    config = Config(camera=CameraConfig(**SMALL_CAMERA, depth_scale=5000.0))
    config = dataclasses.replace(config, simulation=dataclasses.replace(config.simulation, frames=FRAMES))
    spec, seed = parse_synthetic(str(SPECS / "two_rooms.toml"))
    out = tmp_path_factory.mktemp("clean") / "rgbd_two_rooms"
    write_simulation(SyntheticSource(spec, config, seed, str(SPECS / "two_rooms.toml")), out, workers=1)
    mapped = floorplan("map", out, "--out", out / MAPPED)  # for eval and export to read
    assert mapped.returncode == 0, mapped.stderr
    parsed = floorplan("parse", out, "--out", out / PARSED, "--limit", "2")  # for eval-frames
    assert parsed.returncode == 0, parsed.stderr
    return out


def colour_files(seq: Path) -> list[Path]:
    return [seq / line.split()[1] for line in (seq / "rgb.txt").read_text().splitlines() if not line.startswith("#")]


def depth_files(seq: Path) -> list[Path]:
    return [seq / line.split()[1] for line in (seq / "depth.txt").read_text().splitlines() if not line.startswith("#")]


def stored_depth(path: Path) -> np.ndarray:
    return cv2.imread(str(path), cv2.IMREAD_UNCHANGED)


def set_camera(seq: Path, **changes) -> Path:
    camera = json.loads((seq / "camera.json").read_text())
    camera.update(changes)
    (seq / "camera.json").write_text(json.dumps(camera))
    return seq / "camera.json"


def truncate(path: Path, keep: float = 0.5) -> Path:
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * keep)])
    return path


def garble(path: Path) -> Path:
    """Keep the format's signature and end marker, scramble what lies between."""
    data = path.read_bytes()
    body = bytes(np.random.default_rng(0).integers(0, 256, len(data) - 20, dtype=np.uint8))
    path.write_bytes(data[:8] + body + data[-12:])
    return path


def to_jpeg(seq: Path) -> list[Path]:
    """Re-encode every colour image as JPEG (and list those in rgb.txt)."""
    lines, paths = [], []
    for line in (seq / "rgb.txt").read_text().splitlines():
        if line.startswith("#"):
            continue
        stamp, name = line.split()
        jpeg = (seq / name).with_suffix(".jpg")
        cv2.imwrite(str(jpeg), cv2.imread(str(seq / name)))
        (seq / name).unlink()
        lines.append(f"{stamp} {Path(name).with_suffix('.jpg').as_posix()}")
        paths.append(jpeg)
    (seq / "rgb.txt").write_text("\n".join(lines) + "\n")
    return paths


def write_config(tmp: Path, text: str) -> Path:
    path = tmp / "hostile.toml"
    path.write_text(text)
    return path


# -- builders: each makes one hostile input from a fresh copy `seq` of the clean recording ----------
# A builder returns (the words that replace SOURCE on the command line, the path the error must name).

def every_colour_truncated(seq, tmp):
    for path in colour_files(seq):
        truncate(path)
    return [seq], colour_files(seq)[0]


def every_depth_garbled(seq, tmp):
    for path in depth_files(seq):
        garble(path)
    return [seq], depth_files(seq)[0]


def every_jpeg_truncated(seq, tmp):
    for path in to_jpeg(seq):
        truncate(path)
    return [seq], colour_files(seq)[0]


def every_jpeg_garbled(seq, tmp):
    for path in to_jpeg(seq):
        garble(path)
    return [seq], colour_files(seq)[0]


def every_depth_zero_bytes(seq, tmp):
    for path in depth_files(seq):
        path.write_bytes(b"")
    return [seq], depth_files(seq)[0]


def every_depth_8_bit(seq, tmp):
    for path in depth_files(seq):
        cv2.imwrite(str(path), (stored_depth(path) // 256).astype(np.uint8))
    return [seq], depth_files(seq)[0]


def every_depth_other_size(seq, tmp):
    for path in depth_files(seq):
        cv2.imwrite(str(path), cv2.resize(stored_depth(path), (W // 2, H // 2), interpolation=cv2.INTER_NEAREST))
    return [seq], depth_files(seq)[0]


def every_depth_all_zero(seq, tmp):
    for path in depth_files(seq):
        cv2.imwrite(str(path), np.zeros((H, W), np.uint16))
    return [seq], seq


def every_depth_absurd(seq, tmp):
    for path in depth_files(seq):  # 60 m everywhere (the PNG's largest values are 13 m at 5000 per metre)
        cv2.imwrite(str(path), np.full((H, W), 60000, np.uint16))
    set_camera(seq, depth_scale=1000.0)
    return [seq], seq


def tum_read_as_millimetres(seq, tmp):
    set_camera(seq, depth_scale=1000.0)  # the folder stores 5000 per metre
    return [seq], seq


def tum_read_as_millimetres_by_config(seq, tmp):
    (seq / "camera.json").unlink()  # then the config's [camera] section gives intrinsics and scale
    config = write_config(tmp, "[camera]\n" + "".join(f"{k} = {v}\n" for k, v in SMALL_CAMERA.items())
                          + "depth_scale = 1000.0\n")
    return ["--config", config, seq], seq


def millimetres_read_as_tum(seq, tmp):
    for path in depth_files(seq):  # rewrite the depth as millimetres; camera.json still says 5000
        cv2.imwrite(str(path), np.round(stored_depth(path).astype(np.float64) / 5.0).astype(np.uint16))
    return [seq], seq


def intrinsics_for_another_size(seq, tmp):
    set_camera(seq, width=640, height=480, fx=525.0, fy=525.0, cx=319.5, cy=239.5)
    return [seq], colour_files(seq)[0]


def intrinsics_absurd_focal_length(seq, tmp):
    return [seq], set_camera(seq, fx=2.0, fy=2.0)


def intrinsics_principal_point_outside(seq, tmp):
    return [seq], set_camera(seq, cx=500.0)


def as_redwood(seq: Path) -> Path:
    """The same frames as a Redwood folder (image/, depth/, trajectory.log, camera.json), beside ``seq``."""
    from mapper.poses import read_tum_trajectory, write_redwood_log

    folder = seq.parent / "redwood"
    (folder / "image").mkdir(parents=True)
    (folder / "depth").mkdir()
    for i, (colour, depth) in enumerate(zip(colour_files(seq), depth_files(seq))):
        shutil.copy(colour, folder / "image" / f"{i:05d}.png")
        shutil.copy(depth, folder / "depth" / f"{i:05d}.png")
    shutil.copy(seq / "camera.json", folder / "camera.json")
    write_redwood_log(folder / "trajectory.log", read_tum_trajectory(seq / "groundtruth.txt")[1])
    return folder


def redwood_log_garbage(seq, tmp):
    folder = as_redwood(seq)
    (folder / "trajectory.log").write_bytes(bytes(range(256)))
    return [folder], folder / "trajectory.log"


def redwood_log_cut(seq, tmp):
    folder = as_redwood(seq)
    lines = (folder / "trajectory.log").read_text().splitlines()
    (folder / "trajectory.log").write_text("\n".join(lines[:12]) + "\n")
    return [folder], folder / "trajectory.log"


def redwood_depth_truncated(seq, tmp):
    folder = as_redwood(seq)
    for path in sorted((folder / "depth").iterdir()):
        truncate(path)
    return [folder], folder / "depth" / "00000.png"


def camera_json_garbage(seq, tmp):
    (seq / "camera.json").write_bytes(bytes(range(256)))
    return [seq], seq / "camera.json"


def camera_json_wrong_type(seq, tmp):
    return [seq], set_camera(seq, fx="fifty")


def rgb_list_garbage(seq, tmp):
    (seq / "rgb.txt").write_bytes(b"\x00\xff\xfe" * 50)
    return [seq], seq / "rgb.txt"


def groundtruth_garbage(seq, tmp):
    (seq / "groundtruth.txt").write_bytes(b"\x89PNG\x00\xff" * 30)
    return [seq], seq / "groundtruth.txt"


def groundtruth_nan(seq, tmp):
    lines = (seq / "groundtruth.txt").read_text().splitlines()
    lines[3] = lines[3].split()[0] + " nan 0 0 0 0 0 1"
    (seq / "groundtruth.txt").write_text("\n".join(lines) + "\n")
    return [seq], seq / "groundtruth.txt"


def unknown_config_key(seq, tmp):
    config = write_config(tmp, "[sources]\npair_max_dt = 0.1\n")
    return ["--config", config, seq], config


def wrong_config_type(seq, tmp):
    config = write_config(tmp, "[sensor]\nmax_range_m = \"far\"\n")
    return ["--config", config, seq], config


def config_not_toml(seq, tmp):
    config = tmp / "hostile.toml"
    config.write_bytes(b"\x00\x01[camera\xff")
    return ["--config", config, seq], config


def mcap_cut_mid_chunk(seq, tmp):
    path = _mcap_of(seq, tmp)
    truncate(path)
    return [path], path


def mcap_without_image_topics(seq, tmp):
    from mcap_ros2.writer import Writer

    from tests.test_mcap import CAMERA_INFO_DEF, header

    path = tmp / "info_only.mcap"
    with open(path, "wb") as handle:
        writer = Writer(handle)
        schema = writer.register_msgdef("sensor_msgs/msg/CameraInfo", CAMERA_INFO_DEF)
        writer.write_message("/camera_info", schema, {"header": header(1.0), "height": H, "width": W,
                                                     "k": [1.0] * 9}, 1, 1)
        writer.finish()
    return [path], path


def mcap_zero_bytes(seq, tmp):
    path = tmp / "empty.mcap"
    path.write_bytes(b"")
    return [path], path


def _mcap_of(seq, tmp) -> Path:
    from mapper.sources import open_source
    from tests.test_mcap import write_ros2

    source = open_source(seq)
    path = tmp / "bag.mcap"
    write_ros2(path, [source[i] for i in range(4)], source.intrinsics)
    return path


def out_is_a_file(seq, tmp):
    (tmp / "out").write_text("precious")
    return [seq], tmp / "out"


def out_inside_a_file(seq, tmp):
    (tmp / "out").write_text("precious")
    return [seq], tmp / "out"


def out_not_writable(seq, tmp):
    return [seq], Path("/sys/kernel")  # exists, a folder, and not writable even by root


# per-frame corruption in the middle of the sequence: a counted skip

def one_colour_truncated(seq, tmp):
    return [seq], truncate(colour_files(seq)[MIDDLE])


def one_depth_zero_bytes(seq, tmp):
    path = depth_files(seq)[MIDDLE]
    path.write_bytes(b"")
    return [seq], path


def one_depth_8_bit(seq, tmp):
    path = depth_files(seq)[MIDDLE]
    cv2.imwrite(str(path), np.full((H, W), 40, np.uint8))
    return [seq], path


def one_depth_other_size(seq, tmp):
    path = depth_files(seq)[MIDDLE]
    cv2.imwrite(str(path), np.full((H // 2, W // 2), 10000, np.uint16))
    return [seq], path


def one_jpeg_truncated(seq, tmp):
    return [seq], truncate(to_jpeg(seq)[MIDDLE])


def one_depth_all_zero(seq, tmp):
    path = depth_files(seq)[MIDDLE]
    cv2.imwrite(str(path), np.zeros((H, W), np.uint16))
    return [seq], path


def one_depth_absurd(seq, tmp):
    path = depth_files(seq)[MIDDLE]
    cv2.imwrite(str(path), np.full((H, W), 65535, np.uint16))  # 13.1 m everywhere: beyond range
    return [seq], path


def one_colour_dark(seq, tmp):
    path = colour_files(seq)[MIDDLE]
    cv2.imwrite(str(path), np.zeros((H, W, 3), np.uint8))
    return [seq], path


def timestamps_shuffled(seq, tmp):
    for name in ("rgb.txt", "depth.txt"):
        lines = (seq / name).read_text().splitlines()
        body = lines[1:]
        np.random.default_rng(1).shuffle(body)
        (seq / name).write_text("\n".join([lines[0], *body]) + "\n")
    return [seq], seq


def associations_shuffled(seq, tmp):
    lines = [f"{c.stem} {c.relative_to(seq)} {d.stem} {d.relative_to(seq)}"
             for c, d in zip(colour_files(seq), depth_files(seq))]
    np.random.default_rng(2).shuffle(lines)
    (seq / "associations.txt").write_text("\n".join(lines) + "\n")
    return [seq], seq


def timestamps_duplicated(seq, tmp):
    for name in ("rgb.txt", "depth.txt"):
        lines = (seq / name).read_text().splitlines()
        stamp = lines[1 + MIDDLE].split()[0]
        lines[2 + MIDDLE] = f"{stamp} {lines[2 + MIDDLE].split()[1]}"  # frame MIDDLE + 1 shares MIDDLE's stamp
        (seq / name).write_text("\n".join(lines) + "\n")
    return [seq], seq


def groundtruth_lines_missing(seq, tmp):
    lines = (seq / "groundtruth.txt").read_text().splitlines()
    del lines[1 + MIDDLE: 1 + MIDDLE + GT_GAP]  # the motion capture lost the camera for GT_GAP frames
    (seq / "groundtruth.txt").write_text("\n".join(lines) + "\n")
    return [seq], seq


# floorplan eval and export, on a copy of the clean recording's map in seq / MAPPED

def trajectory_garbage(seq, tmp):
    (seq / MAPPED / "trajectory.txt").write_bytes(bytes(range(256)) * 4)
    return [seq / MAPPED, seq], seq / MAPPED / "trajectory.txt"


def trajectory_nan(seq, tmp):
    path = seq / MAPPED / "trajectory.txt"
    lines = path.read_text().splitlines()
    lines[-1] = lines[-1].split()[0] + " 0 0 nan 0 0 0 1"
    path.write_text("\n".join(lines) + "\n")
    return [seq / MAPPED, seq], path


def trajectory_of_another_time(seq, tmp):
    path = seq / MAPPED / "trajectory.txt"
    lines = [line.split() for line in path.read_text().splitlines() if not line.startswith("#")]
    path.write_text("".join(f"{float(f[0]) + 1000.0:.6f} {' '.join(f[1:])}\n" for f in lines))
    return [seq / MAPPED, seq], path


def ground_truth_absent(seq, tmp):
    (seq / "groundtruth.txt").unlink()
    return [seq / MAPPED, seq], seq


def plan_garbage(seq, tmp):
    (seq / MAPPED / "floorplan.json").write_bytes(b"\x00\xff{" * 40)
    return [seq / MAPPED / "floorplan.json"], seq / MAPPED / "floorplan.json"


def plan_zero_bytes(seq, tmp):
    (seq / MAPPED / "floorplan.json").write_bytes(b"")
    return [seq / MAPPED / "floorplan.json"], seq / MAPPED / "floorplan.json"


def plan_wrong_type(seq, tmp):
    path = seq / MAPPED / "floorplan.json"
    plan = json.loads(path.read_text())
    plan["walls"] = [{**plan["walls"][0], "offset": "north"}] if plan["walls"] else [{"id": "x"}]
    path.write_text(json.dumps(plan))
    return [path], path


def building_cut_short(seq, tmp):
    (seq / "gt" / "building.json").write_bytes(b"{\"rooms\": [1, 2")  # cut short
    return [seq / MAPPED, seq], seq / "gt" / "building.json"


def building_wrong_structure(seq, tmp):
    (seq / "gt" / "building.json").write_text(json.dumps({"rooms": "none", "walls": 3}))
    return [seq / MAPPED, seq], seq / "gt" / "building.json"


def map_plan_garbage(seq, tmp):
    (seq / MAPPED / "floorplan.json").write_text("[1, 2, 3]")
    return [seq / MAPPED, seq], seq / MAPPED / "floorplan.json"


def layout_png_garbage(seq, tmp):
    path = seq / PARSED / "frames" / "000001" / "layout.png"
    garble(path)
    return [seq / PARSED, seq], path


def label_png_truncated(seq, tmp):
    return [seq / PARSED, seq], truncate(seq / "gt" / "labels" / "000000.png")


def plan_fine(seq, tmp):
    return [seq / MAPPED / "floorplan.json"], Path("/sys/kernel")


@dataclass(frozen=True)
class Error:
    """Exit code 2, one line on stderr naming the file, with these fragments."""

    fragments: tuple[str, ...]


@dataclass(frozen=True)
class Skip:
    """Exit code 0; ``count`` frames reported under ``key`` (at least ``count`` unless ``exact``), the hostile
    frame among them; ``log`` on stderr (when given)."""

    key: str
    count: int
    log: str = ""
    exact: bool = True


def error(*fragments: str) -> Error:
    return Error(fragments)


INFO = ("info", "SOURCE")
CHECK = ("info", "SOURCE", "--check")
PARSE = ("parse", "SOURCE", "--out", "OUT", "--limit", "3")
PARSE_ALL = ("parse", "SOURCE", "--out", "OUT")
MAP = ("map", "SOURCE", "--out", "OUT", "--limit", "6")
MAP_ALL = ("map", "SOURCE", "--out", "OUT")

# id, command, builder, expected outcome
CASES = [
    ("colour PNG truncated, every frame", INFO, every_colour_truncated, error("no readable frame", "truncated PNG")),
    ("colour PNG truncated, every frame", MAP, every_colour_truncated, error("no readable frame", "truncated PNG")),
    ("depth PNG corrupt, every frame", PARSE, every_depth_garbled, error("no readable frame", "not a readable image")),
    ("colour JPEG truncated, every frame", INFO, every_jpeg_truncated, error("truncated JPEG")),
    ("colour JPEG corrupt, every frame", PARSE, every_jpeg_garbled, error("not a readable image")),
    ("depth zero-byte files", INFO, every_depth_zero_bytes, error("zero-byte")),
    ("depth zero-byte files", MAP, every_depth_zero_bytes, error("zero-byte")),
    ("depth 8-bit", PARSE, every_depth_8_bit, error("depth is not 16-bit (got uint8)")),
    ("depth another size than colour", INFO, every_depth_other_size, error("depth is 80x60 but colour")),
    ("depth all zero, every frame", INFO, every_depth_all_zero, error("no depth reading")),
    ("depth all zero, every frame", MAP, every_depth_all_zero, error("no depth reading")),
    ("depth absurd (60 m), every frame", PARSE, every_depth_absurd, error("implausible", "60.00 m")),
    ("TUM folder read as millimetres (camera.json)", INFO, tum_read_as_millimetres,
     error("implausible", "at 5000 per metre", "camera.json")),
    ("TUM folder read as millimetres (camera.json)", MAP, tum_read_as_millimetres,
     error("implausible", "at 5000 per metre")),
    ("TUM folder read as millimetres (config [camera])", PARSE, tum_read_as_millimetres_by_config,
     error("implausible", "at 5000 per metre", "[camera]")),
    ("millimetre folder read at 5000 per metre", INFO, millimetres_read_as_tum,
     error("implausible", "at 1000 per metre")),
    ("intrinsics for another image size", INFO, intrinsics_for_another_size, error("image is 160x120", "640x480")),
    ("intrinsics with an absurd focal length", PARSE, intrinsics_absurd_focal_length, error("field of view")),
    ("intrinsics with the principal point outside", INFO, intrinsics_principal_point_outside,
     error("principal point", "lies outside")),
    ("Redwood trajectory.log byte garbage", INFO, redwood_log_garbage, error("trajectory.log")),
    ("Redwood trajectory.log cut mid-block", PARSE, redwood_log_cut, error("expected blocks of 5 lines")),
    ("Redwood depth PNG truncated, every frame", MAP, redwood_depth_truncated, error("truncated PNG")),
    ("camera.json byte garbage", INFO, camera_json_garbage, error("not valid JSON")),
    ("camera.json fx of the wrong type", INFO, camera_json_wrong_type, error("fx must be a finite number")),
    ("rgb.txt byte garbage", INFO, rgb_list_garbage, error("rgb.txt")),
    ("groundtruth.txt byte garbage", INFO, groundtruth_garbage, error("not a text file")),
    ("groundtruth.txt pose with NaN", INFO, groundtruth_nan, error("not a valid pose")),
    ("config with an unknown key", PARSE, unknown_config_key, error("unknown key 'sources.pair_max_dt'")),
    ("config with an unknown key", MAP, unknown_config_key, error("unknown key 'sources.pair_max_dt'")),
    ("config with a wrong type", INFO, wrong_config_type, error("sensor.max_range_m: expected a number")),
    ("config not TOML", PARSE, config_not_toml, error("hostile.toml")),
    ("MCAP cut mid-chunk", INFO, mcap_cut_mid_chunk, error("truncated or corrupt MCAP")),
    ("MCAP cut mid-chunk", MAP, mcap_cut_mid_chunk, error("truncated or corrupt MCAP")),
    ("MCAP without image topics", PARSE, mcap_without_image_topics, error("no image topics")),
    ("MCAP zero bytes", INFO, mcap_zero_bytes, error("MCAP")),
    ("output folder is a file", PARSE, out_is_a_file, error("output path exists and is not a folder")),
    ("output folder is a file", MAP, out_is_a_file, error("output path exists and is not a folder")),
    ("output folder inside a file", ("parse", "SOURCE", "--out", "OUT/sub"), out_inside_a_file,
     error("cannot create output folder")),
    ("output folder not writable", ("parse", "SOURCE", "--out", "/sys/kernel"), out_not_writable,
     error("not writable")),
    ("output folder not writable", ("map", "SOURCE", "--out", "/sys/kernel"), out_not_writable,
     error("not writable")),
    ("trajectory.txt byte garbage", ("eval", "SOURCE"), trajectory_garbage, error("trajectory.txt")),
    ("trajectory.txt pose with NaN", ("eval", "SOURCE"), trajectory_nan, error("not a valid pose")),
    ("trajectory.txt of another time", ("eval", "SOURCE"), trajectory_of_another_time, error("trajectory.txt")),
    ("ground truth absent", ("eval", "SOURCE"), ground_truth_absent, error("no ground-truth poses")),
    ("gt/building.json cut short", ("eval", "SOURCE"), building_cut_short, error("not JSON")),
    ("gt/building.json of another structure", ("eval", "SOURCE"), building_wrong_structure,
     error("not a simulated building's ground truth")),
    ("the map's floorplan.json not a plan", ("eval", "SOURCE"), map_plan_garbage, error("not a floor plan")),
    ("a parsed layout.png corrupt", ("eval-frames", "SOURCE"), layout_png_garbage,
     error("not a single-channel label PNG")),
    ("a ground-truth label PNG truncated", ("eval-frames", "SOURCE"), label_png_truncated,
     error("not a single-channel label PNG")),
    ("floorplan.json byte garbage", ("export", "SOURCE", "--svg", "OUT.svg"), plan_garbage, error("floorplan.json")),
    ("floorplan.json zero bytes", ("export", "SOURCE", "--dxf", "OUT.dxf"), plan_zero_bytes, error("not JSON")),
    ("floorplan.json a wall of the wrong type", ("export", "SOURCE", "--svg", "OUT.svg"), plan_wrong_type,
     error("walls[0]")),
    ("export into a folder not writable", ("export", "SOURCE", "--svg", "/sys/kernel/plan.svg"), plan_fine,
     error("not writable")),
    ("export into a folder not writable", ("export", "SOURCE", "--dxf", "/sys/kernel/plan.dxf"), plan_fine,
     error("not writable")),
    ("export into a folder not writable", ("export", "SOURCE", "--png", "/sys/kernel/plan.png"), plan_fine,
     error("not writable")),
    # one bad frame in the middle of the sequence: skipped, logged, counted
    ("one colour PNG truncated", CHECK, one_colour_truncated, Skip("checked", 1, "truncated PNG")),
    ("one colour PNG truncated", PARSE_ALL, one_colour_truncated, Skip("skipped", 1, "truncated PNG")),
    ("one colour PNG truncated", MAP_ALL, one_colour_truncated, Skip("skipped", 1, "truncated PNG")),
    ("one colour JPEG truncated", CHECK, one_jpeg_truncated, Skip("checked", 1, "truncated JPEG")),
    ("one depth zero-byte file", PARSE_ALL, one_depth_zero_bytes, Skip("skipped", 1, "zero-byte")),
    ("one depth 8-bit", CHECK, one_depth_8_bit, Skip("checked", 1, "not 16-bit")),
    ("one depth another size", MAP_ALL, one_depth_other_size, Skip("skipped", 1, "depth is 80x60")),
    ("one depth all zero", PARSE_ALL, one_depth_all_zero, Skip("failures", 1, exact=False)),
    ("one depth all zero", MAP_ALL, one_depth_all_zero, Skip("lost_frames", 1, exact=False)),
    ("one depth absurd (13 m)", PARSE_ALL, one_depth_absurd, Skip("failures", 1, exact=False)),
    ("one colour fully dark", MAP_ALL, one_colour_dark, Skip("skipped", 0)),
    ("timestamps out of order (rgb.txt, depth.txt)", PARSE_ALL, timestamps_shuffled, Skip("skipped", 0)),
    ("timestamps out of order (associations.txt)", PARSE_ALL, associations_shuffled,
     Skip("source_notes", 2, "steps back in time")),
    ("timestamps duplicated", PARSE_ALL, timestamps_duplicated,
     Skip("source_notes", 1, "share a timestamp", exact=False)),
    ("timestamps duplicated", MAP_ALL, timestamps_duplicated, Skip("source_notes", 1, "share a timestamp", exact=False)),
    ("ground-truth lines missing", ("map", "SOURCE", "--out", "OUT", "--poses", "gt"), groundtruth_lines_missing,
     Skip("skipped", GT_GAP, "no ground-truth pose")),
    ("ground-truth lines missing", INFO, groundtruth_lines_missing, Skip("notes", GT_GAP)),
]


def floorplan(*args):
    """The command in its own process, as a user runs it."""
    return subprocess.run([sys.executable, "-m", "mapper.cli.main", *map(str, args)], capture_output=True,
                          text=True, timeout=300)


def floorplan_here(capfd, *args):
    """The command in this process (no interpreter start-up: the error rows are many); stdout and stderr
    captured at the file descriptors, so what OpenCV or libjpeg would print there is seen too."""
    import logging

    from mapper.cli.main import main

    root = logging.getLogger()
    handlers, level = list(root.handlers), root.level
    capfd.readouterr()
    try:
        code = main([str(a) for a in args])
    finally:  # main's logging.basicConfig may bind a handler to this test's captured stderr: undo it
        root.handlers[:] = handlers
        root.setLevel(level)
    out, err = capfd.readouterr()
    return subprocess.CompletedProcess(args, code, out, err)


@pytest.mark.parametrize("command, build, expected",
                         [pytest.param(c, b, e, id=f"{i}: {c[0]}{' --check' if '--check' in c else ''}")
                          for i, c, b, e in CASES])
def test_hostile_input(clean, tmp_path, capfd, command, build, expected):
    seq = tmp_path / clean.name
    shutil.copytree(clean, seq)
    source_words, named = build(seq, tmp_path)
    args = []
    for word in command:
        if word == "SOURCE":
            args += source_words
        else:
            args.append(word.replace("OUT", str(tmp_path / "out")))
    # errors in this process; runs that finish (and log their skips) in their own, logging as a user sees it
    result = floorplan_here(capfd, *args) if isinstance(expected, Error) else floorplan(*args)
    assert "Traceback" not in result.stderr, result.stderr
    if isinstance(expected, Error):
        lines = result.stderr.strip().splitlines()
        assert result.returncode == 2, result.stderr
        assert len(lines) == 1, result.stderr
        assert lines[0].startswith(f"floorplan {command[0]}: error: ")
        assert Path(named).name in lines[0], (named, lines[0])
        for fragment in expected.fragments:
            assert fragment in lines[0], (fragment, lines[0])
        if command[0] in ("parse", "map") and "--out" in command and Path(named) == tmp_path / "out":
            assert (tmp_path / "out").read_text() == "precious"  # nothing lost
        return
    assert result.returncode == 0, result.stderr
    if expected.log:
        assert expected.log in result.stderr and "WARNING" in result.stderr, result.stderr
    if command[0] == "info" and expected.key == "checked":
        assert f"{expected.count} skipped" in result.stdout, result.stdout
        return
    if command[0] == "info":
        assert f"{expected.count} frames have no ground-truth pose" in result.stdout, result.stdout
        return
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    counted = summary[expected.key]
    number = counted if isinstance(counted, int) else len(counted)
    assert number == expected.count if expected.exact else number >= expected.count, counted
    if expected.key in ("skipped", "failures") and expected.count:
        reasons = [entry["reason"] for entry in counted if entry["index"] == MIDDLE]
        assert reasons and all(reasons), counted
    if command[0] == "map" and "gt" not in command:  # (with a gap in the poses, too little is left for a wall)
        plan = json.loads((tmp_path / "out" / "floorplan.json").read_text())
        assert plan["walls"], "a map of the readable frames has walls"


# -- scenes the parser cannot lay out: a result with a reason, never a crash, never a made-up map ------

@pytest.fixture(scope="module")
def renderer():
    from frame_parser import CameraIntrinsics
    from frame_parser.config import SensorConfig
    from mapper.sources.synthetic.building import Building
    from mapper.sources.synthetic.render import Renderer
    from mapper.sources.synthetic.spec import load_building_spec

    k = SMALL_CAMERA
    intrinsics = CameraIntrinsics(k["fx"], k["fy"], k["cx"], k["cy"], k["width"], k["height"])
    return Renderer(Building(load_building_spec(SPECS / "two_rooms.toml")), intrinsics, SensorConfig())


def view(renderer, position, yaw_deg, pitch_deg, seed=0):
    from mapper.sources.synthetic.tour import camera_pose

    pose = camera_pose(np.array(position, float), math.radians(yaw_deg), math.radians(pitch_deg), 0.0)
    rendered = renderer.render(pose, np.random.default_rng(seed))
    return rendered.rgb, rendered.depth_m


ROOM_VIEW = ((0.6, 3.0, 1.45), -40.0, -15.0)  # room_a from its north-west corner: floor and two walls
SCENES = {  # name: (rendered view, how to spoil it)
    "facing the floor": (((2.0, 1.7, 1.45), 0.0, -89.0), None),
    "facing the ceiling": (((2.0, 1.7, 1.45), 0.0, 89.0), None),
    "facing one wall": (((3.2, 2.8, 1.45), 0.0, 0.0), None),
    "nothing in range (no reading)": (ROOM_VIEW, lambda rgb, d: (rgb, np.zeros_like(d))),
    "nothing in range (all beyond 20 m)": (ROOM_VIEW, lambda rgb, d: (rgb, d * 10.0)),
    "textureless": (ROOM_VIEW, lambda rgb, d: (np.full_like(rgb, 128), d)),
    "fully dark": (ROOM_VIEW, lambda rgb, d: (np.zeros_like(rgb), d)),
    "dark, nothing in range": (ROOM_VIEW, lambda rgb, d: (np.zeros_like(rgb), np.zeros_like(d))),
}
NO_LAYOUT = {"facing the floor", "facing the ceiling", "facing one wall", "nothing in range (no reading)",
             "nothing in range (all beyond 20 m)", "dark, nothing in range"}


def scene(renderer, name, seed=0):
    (position, yaw, pitch), spoil = SCENES[name]
    rgb, depth = view(renderer, position, yaw, pitch, seed)
    return spoil(rgb, depth) if spoil else (rgb, depth)


@pytest.mark.parametrize("name", SCENES)
def test_parse_frame_on_a_scene_without_a_room_gives_a_reason(renderer, name):
    from frame_parser import RGBDFrame
    from frame_parser.pipeline import parse_frame

    rgb, depth = scene(renderer, name)
    parse = parse_frame(RGBDFrame(rgb, depth.astype(np.float32), renderer.intrinsics))
    if name in NO_LAYOUT:
        assert not parse.ok and parse.reason, parse.reason
        assert parse.walls is None or not parse.walls.observed
        assert not parse.layout_labels.any() and not parse.layout_depth_m.any()  # no made-up layout
    else:  # the depth alone carries the room: a layout with walls
        assert parse.ok and parse.walls.observed, parse.reason


@pytest.mark.parametrize("name, expected", [
    ("facing the floor", "no floor"),  # (the floor is the only plane: nothing lies above it to tell it is one)
    ("facing the ceiling", "no floor"),
    ("facing one wall", "no floor"),
    ("textureless", ""),
    ("nothing in range (no reading)", "error: no depth reading in its only frame"),
    ("nothing in range (all beyond 20 m)", "error: depth implausible"),
])
def test_parse_of_one_pair_writes_the_reason_or_says_why_not(renderer, tmp_path, capfd, name, expected):
    from mapper.sources.images import write_color, write_depth

    rgb, depth = scene(renderer, name)
    write_color(tmp_path / "c.png", rgb)
    write_depth(tmp_path / "d.png", depth, 1000.0)
    (tmp_path / "camera.json").write_text(json.dumps({**SMALL_CAMERA, "depth_scale": 1000.0}))
    result = floorplan_here(capfd, "parse", "--rgb", tmp_path / "c.png", "--depth", tmp_path / "d.png",
                            "--camera", tmp_path / "camera.json", "--out", tmp_path / "out")
    if expected.startswith("error: "):
        assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1, result.stderr
        assert expected[len("error: "):] in result.stderr and "d.png" in result.stderr
        return
    assert result.returncode == 0 and not result.stderr, result.stderr
    parse = json.loads((tmp_path / "out" / "frames" / "000000" / "parse.json").read_text())
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    if expected:
        assert not parse["ok"] and expected in parse["reason"] and not parse["walls"]
        assert summary["failures"] == [{"index": 0, "reason": parse["reason"]}]
    else:
        assert parse["ok"] and parse["walls"] and summary["parsed"] == 1


@pytest.mark.parametrize("name", ["facing the floor", "facing one wall"])
def test_map_of_a_sequence_that_never_sees_a_room_is_one_error_not_an_empty_plan(renderer, tmp_path, capfd, name):
    from mapper.sources.images import write_color, write_depth

    seq = tmp_path / "seq"
    rgb_lines, depth_lines = [], []
    for i in range(6):
        rgb, depth = scene(renderer, name, seed=i)
        t = f"{i / 30:.6f}"
        (seq / "rgb").mkdir(parents=True, exist_ok=True)
        (seq / "depth").mkdir(exist_ok=True)
        write_color(seq / "rgb" / f"{t}.png", rgb)
        write_depth(seq / "depth" / f"{t}.png", depth, 5000.0)
        rgb_lines.append(f"{t} rgb/{t}.png")
        depth_lines.append(f"{t} depth/{t}.png")
    (seq / "rgb.txt").write_text("\n".join(rgb_lines) + "\n")
    (seq / "depth.txt").write_text("\n".join(depth_lines) + "\n")
    (seq / "camera.json").write_text(json.dumps({**SMALL_CAMERA, "depth_scale": 5000.0}))
    result = floorplan_here(capfd, "map", seq, "--out", tmp_path / "out")
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert "no frame had a recoverable floor; nothing to map" in result.stderr and str(seq) in result.stderr
    assert not (tmp_path / "out" / "floorplan.json").exists()


def _float_depth_mcap(path, depth_m: np.ndarray, frames: int = 3) -> Path:
    """A ROS 2 MCAP of grey colour and 32FC1 depth (metres) with the given depth in every frame."""
    from mcap_ros2.writer import Writer

    from tests.test_mcap import IMAGE_DEF, header

    with open(path, "wb") as handle:
        writer = Writer(handle)
        image = writer.register_msgdef("sensor_msgs/msg/Image", IMAGE_DEF)
        for i in range(frames):
            t = 10.0 + i / 30.0
            ns = int(t * 1e9)
            writer.write_message("/camera/color/image_raw", image, {
                "header": header(t), "height": H, "width": W, "encoding": "rgb8", "is_bigendian": 0, "step": 3 * W,
                "data": np.full((H, W, 3), 90, np.uint8).tobytes()}, ns, ns)
            writer.write_message("/camera/depth/image_raw", image, {
                "header": header(t), "height": H, "width": W, "encoding": "32FC1", "is_bigendian": 0, "step": 4 * W,
                "data": depth_m.astype(np.float32).tobytes()}, ns, ns)
        writer.finish()
    return path


def test_mcap_float_depth_with_nan_inf_and_negatives_reads_them_as_missing(tmp_path):
    from mapper.sources import open_source

    depth = np.full((H, W), 2.0, np.float32)
    depth[0] = np.nan
    depth[1] = np.inf
    depth[2] = -np.inf
    depth[3] = -1.5
    camera = tmp_path / "camera.json"
    camera.write_text(json.dumps({**SMALL_CAMERA, "depth_scale": 1000.0}))
    source = open_source(_float_depth_mcap(tmp_path / "float.mcap", depth), camera=camera)
    frame = source[1]
    assert np.all(frame.depth_m[:4] == 0.0) and np.all(frame.depth_m[4:] == 2.0)


def test_mcap_float_depth_all_nan_is_one_error(tmp_path, capfd):
    camera = tmp_path / "camera.json"
    camera.write_text(json.dumps({**SMALL_CAMERA, "depth_scale": 1000.0}))
    path = _float_depth_mcap(tmp_path / "nan.mcap", np.full((H, W), np.nan, np.float32))
    result = floorplan_here(capfd, "info", path, "--camera", camera)
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert "nan.mcap: no depth reading in the first 3 frames" in result.stderr


def test_mcap_float_depth_in_millimetres_is_one_error_that_says_so(tmp_path, capfd):
    camera = tmp_path / "camera.json"
    camera.write_text(json.dumps({**SMALL_CAMERA, "depth_scale": 1000.0}))
    path = _float_depth_mcap(tmp_path / "mm.mcap", np.full((H, W), 2000.0, np.float32))  # 32FC1 is metres
    result = floorplan_here(capfd, "info", path, "--camera", camera)
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert "mm.mcap: depth implausible" in result.stderr and "median 2000.00 m" in result.stderr
    assert "at 1000 per metre it would be 2.00 m: the depth topic's encoding (32FC1)" in result.stderr


def test_a_tum_folder_missing_a_list_is_an_error_not_a_redwood_folder(tmp_path):
    """Without rgb.txt a TUM folder's rgb/ and depth/ look like a Redwood recording: read so, it would map at
    index / 30 s with no ground truth, silently. It is one line instead."""
    from tests.conftest import make_tum

    for name in ("rgb.txt", "depth.txt"):
        folder = make_tum(tmp_path / name, n=3)
        (folder / name).unlink()
        result = subprocess.run([sys.executable, "-m", "mapper.cli.main", "info", str(folder)], capture_output=True,
                                text=True)
        assert result.returncode == 2 and f"without {name}" in result.stderr
        assert len(result.stderr.strip().splitlines()) == 1
