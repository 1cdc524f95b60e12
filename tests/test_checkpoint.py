"""Long runs: ``floorplan map`` checkpoints, survives ``kill -9``, resumes to the same plan; runs repeat (to 1 mm)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

SPECS = Path(__file__).resolve().parents[1] / "datasets" / "synthetic"


def floorplan(*args, **kwargs):
    return subprocess.run([sys.executable, "-m", "mapper.cli.main", *map(str, args)], capture_output=True,
                          text=True, **kwargs)


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    """A 4 s walk through two rooms (60 frames at 15 Hz used) and a config that checkpoints every 2 keyframes."""
    root = tmp_path_factory.mktemp("checkpoint")
    sim = root / "sim"
    result = floorplan("simulate", SPECS / "two_rooms.toml", "--out", sim, "--frames", 120)
    assert result.returncode == 0, result.stderr
    config = root / "checkpoint.toml"
    config.write_text("[mapper]\ncheckpoint_keyframes = 2\n")
    return sim, config


def assert_same_plan(a: Path, b: Path, tolerance_m: float = 1e-3) -> None:
    """The two runs' plans and trajectories agree: the same walls, segments, rooms and doors, every
    coordinate and pose within ``tolerance_m``.

    Not byte for byte: on some machines (seen 2026-12-18) the same run twice differs by up to 0.1 mm in
    a pose, from floating-point sums whose order depends on memory alignment and thread timing in the
    libraries (two runs without address-space randomization, on one core and with no parse worker,
    matched to the byte; with any of the three back, they did not). A resume that took a different
    path -- another association, a lost keyframe -- moves walls by centimetres and changes counts,
    which this still catches.
    """
    import json

    import numpy as np

    plan_a, plan_b = (json.loads((d / "floorplan.json").read_text()) for d in (a, b))
    for key in ("walls", "rooms", "doors"):
        assert len(plan_a[key]) == len(plan_b[key]), key
    for wall_a, wall_b in zip(plan_a["walls"], plan_b["walls"]):
        assert wall_a["id"] == wall_b["id"] and len(wall_a["segments"]) == len(wall_b["segments"])
        np.testing.assert_allclose(wall_a["segments"], wall_b["segments"], atol=tolerance_m)
        assert abs(wall_a["offset"] - wall_b["offset"]) <= tolerance_m
    for room_a, room_b in zip(plan_a["rooms"], plan_b["rooms"]):
        assert abs(room_a["area_m2"] - room_b["area_m2"]) <= 0.01
    trajectory_a, trajectory_b = (np.loadtxt(d / "trajectory.txt") for d in (a, b))
    assert trajectory_a.shape == trajectory_b.shape
    np.testing.assert_array_equal(trajectory_a[:, 0], trajectory_b[:, 0])  # the same frames
    np.testing.assert_allclose(trajectory_a[:, 1:], trajectory_b[:, 1:], atol=tolerance_m)


def test_the_same_run_twice_writes_the_same_plan(walk, tmp_path):
    sim, config = walk
    for name in ("a", "b"):
        result = floorplan("map", sim, "--out", tmp_path / name, "--config", config, "--every", 2)
        assert result.returncode == 0, result.stderr
        assert not (tmp_path / name / "checkpoint.pkl").exists()  # a finished run leaves no checkpoint
    assert_same_plan(tmp_path / "a", tmp_path / "b")


def test_a_run_killed_mid_way_resumes_to_the_plan_of_an_uninterrupted_run(walk, tmp_path):
    sim, config = walk
    whole, killed = tmp_path / "whole", tmp_path / "killed"
    assert floorplan("map", sim, "--out", whole, "--config", config, "--every", 2).returncode == 0
    command = [sys.executable, "-m", "mapper.cli.main", "map", str(sim), "--out", str(killed), "--config",
               str(config), "--every", "2"]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    checkpoint = killed / "checkpoint.pkl"
    deadline = time.monotonic() + 120
    while not checkpoint.exists() and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    first = checkpoint.stat().st_mtime_ns if checkpoint.exists() else None
    while checkpoint.exists() and checkpoint.stat().st_mtime_ns == first and process.poll() is None \
            and time.monotonic() < deadline:  # wait for a second checkpoint: killed well into the run
        time.sleep(0.01)
    os.killpg(process.pid, signal.SIGKILL)  # the loop and its parse worker, mid-run
    process.wait()
    assert process.returncode == -signal.SIGKILL, "the run finished before it could be killed"
    assert checkpoint.exists() and not (killed / "floorplan.json").exists()

    resumed = floorplan("map", sim, "--resume", killed, "--config", config, "--every", 2)
    assert resumed.returncode == 0, resumed.stderr
    assert_same_plan(killed, whole)
    assert not checkpoint.exists() and not list(killed.glob(".checkpoint.pkl.*"))  # no leftovers


def test_resume_errors_are_one_line(walk, tmp_path):
    sim, config = walk
    run = tmp_path / "run"
    # No checkpoint yet.
    run.mkdir()
    result = floorplan("map", sim, "--resume", run, "--config", config)
    assert result.returncode == 2 and "no checkpoint" in result.stderr and len(result.stderr.splitlines()) == 1
    # A damaged checkpoint.
    (run / "checkpoint.pkl").write_bytes(b"\x80\x05 not a pickle at all")
    result = floorplan("map", sim, "--resume", run, "--config", config)
    assert result.returncode == 2 and "unreadable checkpoint" in result.stderr
    assert len(result.stderr.splitlines()) == 1
    # A checkpoint of another command: different --every.
    from mapper.checkpoint import run_fingerprint, save_checkpoint
    from mapper.config import load_config
    from mapper.sources import open_source

    loaded = load_config(config)
    save_checkpoint(run, {"fingerprint": run_fingerprint(open_source(sim, config=loaded), loaded, "odometry", 3,
                                                         None)})
    result = floorplan("map", sim, "--resume", run, "--config", config, "--every", 2)
    assert result.returncode == 2 and "another every" in result.stderr and len(result.stderr.splitlines()) == 1
    result = floorplan("map", sim, "--resume", tmp_path / "absent")
    assert result.returncode == 2 and "no such run folder" in result.stderr
