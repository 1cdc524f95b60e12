"""``floorplan batch``: many sequences on Dask, a failing one isolated, a summary of every one."""

from __future__ import annotations

import json
import shutil
import socket
import time
from pathlib import Path

import pytest

from tests.test_cli import assert_one_line_error, floorplan

# Small sequences: 320 x 240 (the PrimeSense camera at half size), a 2 s walk at 15 Hz; parse in the loop.
TINY_CONFIG = """\
[camera]
width = 320
height = 240
fx = 262.5
fy = 262.5
cx = 159.5
cy = 119.5
depth_scale = 5000.0

[simulation]
frames = 30
fps = 15.0

[mapper]
parse_workers = 0
"""


@pytest.fixture(scope="module")
def sequences(tmp_path_factory) -> dict:
    """Two simulated buildings on disk and a copy of one whose every depth PNG is truncated; the config."""
    from mapper.config import load_config
    from mapper.sources.synthetic.source import SyntheticSource, parse_synthetic
    from mapper.sources.synthetic.writer import write_simulation

    root = tmp_path_factory.mktemp("batch")
    config_path = root / "tiny.toml"
    config_path.write_text(TINY_CONFIG)
    config = load_config(config_path)
    folders = {}
    for name, building in (("office", "datasets/synthetic/two_rooms.toml"), ("seed3", "synthetic:3")):
        spec, seed = parse_synthetic(str(Path(__file__).resolve().parents[1] / building)
                                     if building.endswith(".toml") else building)
        folders[name] = root / name
        write_simulation(SyntheticSource(spec, config, seed, building), folders[name], workers=1)
    broken = root / "broken"
    shutil.copytree(folders["seed3"], broken)
    for png in (broken / "depth").glob("*.png"):
        png.write_bytes(png.read_bytes()[:100])
    return {**folders, "broken": broken, "config": config_path}


def test_a_local_cluster_maps_two_sequences_and_reports_the_broken_one(sequences, tmp_path):
    out = tmp_path / "out"
    result = floorplan("batch", sequences["office"], sequences["broken"], sequences["seed3"], "--out", out,
                       "--config", sequences["config"], "--workers", 2)
    assert result.returncode == 1, result.stderr  # the batch ran, one sequence failed
    assert "Traceback" not in result.stderr
    summary = json.loads((out / "batch_summary.json").read_text())
    assert summary["schema"] == "batch_summary/1" and summary["workers"] == 2
    assert (summary["sequences"], summary["ok"], summary["failed"]) == (3, 2, 1)
    rows = {r["name"]: r for r in summary["results"]}
    assert [r["name"] for r in summary["results"]] == ["office", "broken", "seed3"]  # the order given
    for name in ("office", "seed3"):
        row = rows[name]
        assert row["status"] == "ok" and row["error"] == ""
        assert row["frames"] == 30 and row["keyframes"] > 2 and row["walls"] > 0
        # Simulated folders carry their ground truth: scored as floorplan eval scores them.
        assert row["ate_rmse_m"] < 0.1 and 0 <= row["wall_f1"] <= 1 and row["room_mean_iou"] is not None
        for output in ("floorplan.json", "floorplan.svg", "trajectory.txt", "summary.json", "eval.json"):
            assert (out / name / output).is_file(), (name, output)
        summary = json.loads((out / name / "summary.json").read_text())
        tracking = summary["tracking"]
        assert set(tracking) == {"photometric", "coasted"} and 0 <= tracking["photometric"] <= 30
        assert summary["graph"]["wall_factors"] > 0 and summary["graph"]["keyframes"] == summary["keyframes"]
    broken = rows["broken"]
    assert broken["status"] == "failed" and broken["frames"] is None
    assert "no readable frame" in broken["error"] and "truncated PNG" in broken["error"]
    assert "\n" not in broken["error"] and "truncated PNG" in (out / "broken" / "error.txt").read_text()
    assert not (out / "broken" / "floorplan.json").exists()
    table = result.stdout[result.stdout.index("sequence "):]
    header, *lines = table.splitlines()
    assert header.split()[:4] == ["sequence", "status", "frames", "skipped"]
    assert lines[0].split()[:3] == ["office", "ok", "30"] and lines[1].split()[:2] == ["broken", "failed"]
    assert "2 of 3 sequences mapped" in table and "failed: broken: " in table


def test_an_existing_cluster_at_its_scheduler_address(sequences, tmp_path):
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        # A source rendered on the fly is scored on its own ground truth: ATE, no walls (no gt/ folder).
        result = floorplan("batch", sequences["office"], "synthetic:3", "--out", tmp_path / "out", "--limit", 12,
                           "--config", sequences["config"], "--scheduler", cluster.scheduler_address)
    assert result.returncode == 0, result.stderr
    summary = json.loads((tmp_path / "out" / "batch_summary.json").read_text())
    assert summary["scheduler"] == cluster.scheduler_address and summary["workers"] == 1
    rows = {r["name"]: r for r in summary["results"]}
    assert rows["office"]["frames"] == 12 and rows["synthetic_3"]["frames"] == 12
    assert rows["synthetic_3"]["ate_rmse_m"] < 0.1 and rows["synthetic_3"]["wall_f1"] is None
    assert (tmp_path / "out" / "synthetic_3" / "floorplan.json").is_file()
    assert "2 of 2 sequences mapped" in result.stdout


@pytest.mark.parametrize("listening", [False, True], ids=["nobody-listens", "accepts-but-never-answers"])
def test_an_unreachable_scheduler_is_one_line_and_fast(sequences, tmp_path, listening):
    with socket.socket() as port_holder:
        port_holder.bind(("127.0.0.1", 0))
        port = port_holder.getsockname()[1]
        if listening:  # the kernel completes the TCP connect; nobody ever sends Dask's handshake
            port_holder.listen()
        else:
            port_holder.close()
        started = time.perf_counter()
        result = floorplan("batch", sequences["office"], "--out", tmp_path / "out",
                           "--scheduler", f"tcp://127.0.0.1:{port}", "--timeout", 1)
    assert time.perf_counter() - started < 20  # interpreter and imports included; the connect gives up after 1 s
    assert_one_line_error(result, f"tcp://127.0.0.1:{port}", "cannot reach the Dask scheduler")
    assert not (tmp_path / "out" / "batch_summary.json").exists()


def test_a_scheduler_without_workers_is_one_line(sequences, tmp_path):
    from distributed import LocalCluster

    with LocalCluster(n_workers=0, processes=True, dashboard_address=None) as cluster:
        result = floorplan("batch", sequences["office"], "--out", tmp_path / "out",
                           "--scheduler", cluster.scheduler_address, "--timeout", 1)
    assert_one_line_error(result, "the scheduler has no worker")


def test_a_bug_in_one_sequence_is_isolated_with_its_type_and_traceback(tmp_path, monkeypatch):
    """The library on an in-process cluster (threads, so the patched map_one is the one that runs)."""
    from distributed import Client, LocalCluster

    import mapper.batch
    from frame_parser.errors import InputError
    from mapper.batch import SequenceResult, format_table, map_batch
    from mapper.config import Config

    def fake_map_one(source, out_dir, *args):
        if source.endswith("bug"):
            raise ZeroDivisionError("a bug")
        if source.endswith("bad"):
            raise InputError(f"{source}: unreadable")
        return SequenceResult(Path(out_dir).name, source, "ok", frames=3)

    monkeypatch.setattr(mapper.batch, "map_one", fake_map_one)
    seen = []
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        batch = map_batch(["a/good", "b/bad", "c/bug"], tmp_path, Config(), client, on_result=seen.append)
    assert [s.status for s in batch.sequences] == ["ok", "failed", "bug"] and len(seen) == 3
    assert batch.sequences[1].error == f"{Path.cwd() / 'b' / 'bad'}: unreadable"  # sent as absolute paths
    assert [s.source for s in batch.sequences] == ["a/good", "b/bad", "c/bug"]  # reported as given
    assert batch.sequences[2].error == "ZeroDivisionError: a bug"
    assert "fake_map_one" in (tmp_path / "bug" / "error.txt").read_text()  # the traceback, for the bug report
    assert [s.name for s in batch.failed] == ["bad", "bug"]
    assert "bug: bug: ZeroDivisionError: a bug" in format_table(batch)


def test_sequence_names_are_unique_and_read_like_their_paths():
    from frame_parser.errors import InputError
    from mapper.batch import sequence_names

    assert sequence_names(["data/b1/seq", "data/b2/seq/", "x/walk.mcap", "synthetic:7", "specs/office.toml"]) == \
        ["b1_seq", "b2_seq", "walk", "synthetic_7", "office"]
    assert sequence_names(["a/./s", "a//s2"]) == ["s", "s2"]
    with pytest.raises(InputError, match="given twice"):
        sequence_names(["a/s", "a/./s"])
