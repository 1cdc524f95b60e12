"""Long runs: ``floorplan map`` checkpoints, survives ``kill -9``, resumes to the same plan; runs repeat exactly."""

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


def test_the_same_run_twice_writes_byte_identical_plans(walk, tmp_path):
    sim, config = walk
    for name in ("a", "b"):
        result = floorplan("map", sim, "--out", tmp_path / name, "--config", config, "--every", 2)
        assert result.returncode == 0, result.stderr
        assert not (tmp_path / name / "checkpoint.pkl").exists()  # a finished run leaves no checkpoint
    for name in ("floorplan.json", "trajectory.txt"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name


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
    for name in ("floorplan.json", "trajectory.txt"):
        assert (killed / name).read_bytes() == (whole / name).read_bytes(), name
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
