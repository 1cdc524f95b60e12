"""The floorplan command as a user meets it: fast help, working subcommands, one-line errors."""

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.conftest import make_tum, shared_dataset

SPECS = Path(__file__).resolve().parents[1] / "datasets" / "synthetic"


def floorplan(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "mapper.cli.main", *map(str, args)], capture_output=True,
                          text=True, cwd=cwd, timeout=600)


def assert_one_line_error(result, *fragments):
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr
    for fragment in fragments:
        assert fragment in lines[0]


def test_help_is_instant_and_lists_subcommands():
    started = time.perf_counter()
    result = floorplan("--help")
    assert result.returncode == 0
    for name in ("demo", "simulate", "info"):
        assert name in result.stdout
    assert time.perf_counter() - started < 5.0
    code = ("import contextlib, io, sys\nfrom mapper.cli.main import main\n"
            "with contextlib.suppress(SystemExit), contextlib.redirect_stdout(io.StringIO()):\n    main(['--help'])\n"
            "print(sorted(m for m in ('open3d', 'gtsam', 'rerun', 'cv2', 'numpy') if m in sys.modules))")
    imported = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert imported.stdout.strip().endswith("[]")


def test_info_on_a_tum_folder(tmp_path):
    folder = make_tum(tmp_path / "seq")
    result = floorplan("info", folder)
    assert result.returncode == 0, result.stderr
    assert "frames       5" in result.stdout and "64x48" in result.stdout and "ground truth yes" in result.stdout
    as_json = json.loads(floorplan("info", folder, "--json").stdout)
    assert as_json["depth_scale"] == 5000.0 and as_json["kind"] == "tum"


def test_info_on_shared_living_room():
    result = floorplan("info", shared_dataset("icl_livingroom1_micro"))
    assert result.returncode == 0 and "211" in result.stdout and "PrimeSense" not in result.stdout


def test_simulate_writes_a_dataset_that_info_reads(tmp_path):
    out = tmp_path / "sim"
    result = floorplan("simulate", SPECS / "two_rooms.toml", "--out", out, "--frames", 3, "--workers", 1)
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["frames"] == 3
    for name in ("rgb.txt", "depth.txt", "groundtruth.txt", "camera.json", "config.resolved.toml",
                 "gt/building.json", "gt/seen.json", "gt/spec.toml", "gt/labels/000002.png"):
        assert (out / name).is_file(), name
    info = json.loads(floorplan("info", out, "--json").stdout)
    assert info["frames"] == 3 and info["ground_truth_frames"] == 3
    # the written spec renders the same building again
    again = floorplan("simulate", out / "gt" / "spec.toml", "--out", tmp_path / "again", "--frames", 1, "--workers", 1)
    assert again.returncode == 0, again.stderr
    assert (tmp_path / "again" / "gt" / "building.json").read_text() == (out / "gt" / "building.json").read_text()


def test_simulate_procedural_seed(tmp_path):
    result = floorplan("simulate", "synthetic:4", "--out", tmp_path / "s", "--frames", 2, "--views", "random",
                       "--workers", 1)
    assert result.returncode == 0, result.stderr
    plan = json.loads((tmp_path / "s" / "gt" / "building.json").read_text())
    assert plan["rooms"][0]["name"] == "corridor" and len(plan["rooms"]) >= 4


@pytest.mark.parametrize("args, fragments", [
    (("info", "/nonexistent/folder"), ("/nonexistent/folder: no such file or directory",)),
    (("info",), ("no SOURCE given",)),
    (("simulate", "synthetic:x", "--out", "OUT"), ("synthetic:x", "integer seed")),
    (("simulate", "missing.toml", "--out", "OUT"), ("missing.toml: no such file",)),
    (("parse", "synthetic:1", "--out", "OUT", "--every", "0"), ("--every must be >= 1",)),
    (("parse", "synthetic:1", "--out", "OUT", "--limit", "0"), ("--limit must be >= 1",)),
    (("parse", "--rgb", "a.png", "--out", "OUT"), ("give either SOURCE or both --rgb and --depth",)),
])
def test_errors_are_one_line_with_exit_code_2(tmp_path, args, fragments):
    args = [a.replace("OUT", str(tmp_path / "o")) for a in args]
    assert_one_line_error(floorplan(*args), *fragments)


def test_bad_config_is_one_line(tmp_path):
    config = tmp_path / "c.toml"
    config.write_text("[simulation]\nframez = 3\n")
    assert_one_line_error(floorplan("simulate", "synthetic:1", "--out", tmp_path / "o", "--config", config),
                          str(config), "unknown key 'simulation.framez'")


def test_output_folder_that_is_a_file(tmp_path):
    target = tmp_path / "file"
    target.write_text("x")
    assert_one_line_error(floorplan("simulate", "synthetic:1", "--out", target, "--frames", 1),
                          "output path exists and is not a folder")
    assert target.read_text() == "x"  # nothing lost


def test_truncated_image_in_info_is_one_line(tmp_path):
    folder = make_tum(tmp_path / "seq", n=1)
    for path in (folder / "rgb").iterdir():
        path.write_bytes(path.read_bytes()[:30])
    assert_one_line_error(floorplan("info", folder), "no readable frame", "truncated PNG")


def test_unknown_subcommand_option_exits_2(tmp_path):
    result = floorplan("info", "--bogus")
    assert result.returncode == 2 and "Traceback" not in result.stderr


def test_info_check_counts_skipped_frames_at_the_end(tmp_path):
    folder = make_tum(tmp_path / "seq", n=5)
    bad = sorted((folder / "depth").iterdir())[3]
    bad.write_bytes(b"")
    result = floorplan("info", folder, "--check")
    assert result.returncode == 0, result.stderr
    assert "checked      4 frames read, 1 skipped" in result.stdout
    assert "skipping frame 000003" in result.stderr and "zero-byte" in result.stderr


def test_parse_and_eval_frames_end_to_end(tmp_path):
    sim, out = tmp_path / "sim", tmp_path / "parsed"
    assert floorplan("simulate", SPECS / "two_rooms.toml", "--out", sim, "--frames", 3, "--views", "random",
                     "--workers", 1).returncode == 0
    result = floorplan("parse", sim, "--out", out, "--every", 2)
    assert result.returncode == 0, result.stderr
    assert "2 frames parsed" in result.stdout or "of 2 frames" in result.stdout
    for name in ("parse.json", "layout.png", "layout_depth.png", "stages.png"):
        assert (out / "frames" / "000002" / name).is_file()
    parse = json.loads((out / "frames" / "000000" / "parse.json").read_text())
    assert parse["schema"] == "frame_parse/1" and parse["image_size"] == [640, 480]
    assert len(parse["camera_from_manhattan"]) == 3 and parse["walls"] and parse["intervals"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["frames"] == 2 and "total" in summary["median_timings_ms"]
    assert (out / "config.resolved.toml").is_file()
    scored = floorplan("eval-frames", out, sim, "--json", tmp_path / "e.json")
    assert scored.returncode == 0, scored.stderr
    assert "pixel accuracy" in scored.stdout and "paper: 20 of 38" in scored.stdout
    assert json.loads((tmp_path / "e.json").read_text())["summary"]["frames"] == 2


def test_parse_a_single_pair(tmp_path):
    shared = shared_dataset("icl_livingroom1_micro")
    result = floorplan("parse", "--rgb", shared / "image" / "00050.jpg", "--depth", shared / "depth" / "00050.png",
                       "--out", tmp_path / "one")
    assert result.returncode == 0, result.stderr
    parse = json.loads((tmp_path / "one" / "frames" / "000000" / "parse.json").read_text())
    assert parse["ok"] and parse["floor"] is not None


def test_eval_frames_on_the_wrong_folder_is_one_line(tmp_path):
    assert_one_line_error(floorplan("eval-frames", tmp_path, tmp_path), "no frames/ folder")
