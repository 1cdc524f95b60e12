"""``floorplan map --rerun``: the recording is written, read back with rerun's own tools, and holds the run."""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

from tests.test_cli import SPECS, assert_one_line_error, floorplan

EXPECTED = {  # entity -> a component it must carry
    "/world": "ViewCoordinates:xyz",
    "/world/camera": "Transform3D:translation",
    "/world/camera/image": "Pinhole:image_from_camera",
    "/world/camera/image/rgb": "EncodedImage:blob",
    "/world/camera/image/depth": "DepthImage:buffer",
    "/world/camera/image/segments": "SegmentationImage:buffer",
    "/world/camera/image/planes": "SegmentationImage:buffer",
    "/world/camera/image/layout": "SegmentationImage:buffer",
    "/world/trajectory": "LineStrips3D:strips",
    "/world/walls": "Mesh3D:vertex_positions",
    "/world/plan": "LineStrips3D:strips",
    "/stats/walls_in_view": "Scalars:scalars",
    "/stats/landmarks": "Scalars:scalars",
    "/stats/plan_walls": "Scalars:scalars",
    "/stats/ms/odometry": "Scalars:scalars",
}


def rerun_cli() -> str:
    found = shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")
    assert found, "the rerun-sdk package installs the rerun command next to python"
    return found


def _group_alive(group: int) -> bool:
    try:
        os.killpg(group, 0)
        return True
    except ProcessLookupError:
        return False


def test_map_writes_a_rerun_recording_that_rerun_reads_back(tmp_path):
    recording = tmp_path / "run.rrd"
    result = floorplan("map", SPECS / "two_rooms.toml", "--limit", "60", "--every", "2", "--poses", "gt",
                       "--out", tmp_path / "map", "--rerun", recording)
    assert result.returncode == 0, result.stderr
    verify = subprocess.run([rerun_cli(), "rrd", "verify", str(recording)], capture_output=True, text=True, timeout=120)
    assert verify.returncode == 0, verify.stderr
    printed = subprocess.run([rerun_cli(), "rrd", "print", str(recording)], capture_output=True, text=True, timeout=120)
    assert printed.returncode == 0, printed.stderr
    columns: dict[str, set] = {}
    for entity, data in re.findall(r" - (/\S+) - data columns: \[([^\]]*)\]", printed.stdout):
        columns.setdefault(entity, set()).update(data.split())
    for entity, component in EXPECTED.items():
        assert component in columns.get(entity, set()), f"{entity} lacks {component}"
    assert any(entity.startswith("/view/") for entity in columns)  # the default blueprint came along


def test_a_recording_into_a_missing_folder_is_one_line(tmp_path):
    result = floorplan("map", SPECS / "two_rooms.toml", "--limit", "4", "--out", tmp_path / "map",
                       "--rerun", tmp_path / "no" / "run.rrd")
    assert_one_line_error(result, "run.rrd")


def test_map_streams_to_a_running_viewer_with_connect(tmp_path):
    import signal
    import socket
    import time

    with socket.socket() as probe:  # a free port
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    saved = tmp_path / "received.rrd"
    # The rerun command is a Python wrapper around the viewer binary: signal the whole process group, or the
    # binary outlives the test (orphaned, serving on its port after make test has finished).
    server = subprocess.Popen([rerun_cli(), "--serve-grpc", "--port", str(port), "--save", str(saved)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)

    def signal_group(number: int) -> None:
        try:
            os.killpg(server.pid, number)
        except ProcessLookupError:
            pass

    try:
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:  # wait until the server listens
            with socket.socket() as client:
                if client.connect_ex(("127.0.0.1", port)) == 0:
                    break
            time.sleep(0.2)
        result = floorplan("map", SPECS / "two_rooms.toml", "--limit", "20", "--every", "2", "--poses", "gt",
                           "--out", tmp_path / "map", "--connect", f"127.0.0.1:{port}")
        assert result.returncode == 0, result.stderr
        time.sleep(1.0)
    finally:
        signal_group(signal.SIGINT)  # the server finishes the file on Ctrl-C
        # In a full make test it has sat out the Ctrl-C (twice on 2026-12-16, not when run alone): then it is
        # stopped harder; what it wrote as the data arrived is checked below either way.
        for stop in (lambda: None, lambda: signal_group(signal.SIGTERM), lambda: signal_group(signal.SIGKILL)):
            stop()
            try:
                server.wait(timeout=30)
                break
            except subprocess.TimeoutExpired:
                continue
        deadline = time.monotonic() + 30  # the viewer binary may still be finishing the file
        while time.monotonic() < deadline and _group_alive(server.pid):
            time.sleep(0.2)
        signal_group(signal.SIGKILL)
    printed = subprocess.run([rerun_cli(), "rrd", "print", str(saved)], capture_output=True, text=True, timeout=120)
    entities = set(re.findall(r" - (/\S+) - data columns", printed.stdout))
    assert {"/world/camera", "/world/camera/image/layout", "/world/plan"} <= entities
