"""Crash-safe checkpoints of a mapping run, and resuming from them.

``floorplan map`` writes ``OUT/checkpoint.pkl`` every
``mapper.checkpoint_keyframes`` keyframes: the loop's whole state (frame
position, odometry memory, landmarks with their observations, the per-frame
poses so far) and the factor graph as the journal of its calls — iSAM2
cannot be saved, but replaying its updates in order rebuilds it bit for bit.
The file is written beside itself and renamed over the old one
(``os.replace``, after ``fsync``), so a run killed at any moment (``kill -9``,
a power cut) leaves either the previous checkpoint or the new one, never half
of one. ``floorplan map ... --resume OUT`` loads it, re-reads the last frame
tracked (the odometry continues from it) and carries on; with the default
single-threaded tracking (``mapper.odometry.threads = 1``) the resumed run
ends with the plan of an uninterrupted one: the same walls, rooms and doors,
within 0.1 mm (byte for byte on some machines; see tests/test_checkpoint.py).

A checkpoint is a pickle: load only checkpoints your own runs wrote.
"""

from __future__ import annotations

import hashlib
import os
import pickle
from pathlib import Path

from frame_parser.errors import InputError

CHECKPOINT = "checkpoint.pkl"
SCHEMA = "floorplan_checkpoint/1"


def run_fingerprint(source, config, poses: str, every: int, limit: int | None) -> dict:
    """What must not change between a run and its resumption: the input, the settings, the options."""
    from mapper.config import to_toml

    return {"source": str(source.path), "frames": len(source), "poses": poses, "every": every, "limit": limit,
            "config_sha1": hashlib.sha1(to_toml(config).encode()).hexdigest()}


def save_checkpoint(out_dir: str | Path, state: dict) -> Path:
    """Write ``state`` atomically to ``out_dir/checkpoint.pkl``; its path."""
    path = Path(out_dir) / CHECKPOINT
    temporary = path.with_name(f".{CHECKPOINT}.{os.getpid()}.tmp")
    with open(temporary, "wb") as handle:
        pickle.dump({"schema": SCHEMA, **state}, handle, protocol=pickle.HIGHEST_PROTOCOL)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(temporary, path)
    try:  # the rename itself survives a power cut only once the folder is synced too
        folder = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(folder)
        finally:
            os.close(folder)
    except OSError:
        pass
    return path


def load_checkpoint(run_dir: str | Path, fingerprint: dict) -> dict:
    """The state saved in ``run_dir``, checked against this run's ``fingerprint``; or one clear error."""
    path = Path(run_dir) / CHECKPOINT
    if not path.is_file():
        raise InputError(f"{path}: no checkpoint to resume from (the run finished, or never reached its first "
                         f"checkpoint)")
    try:
        with open(path, "rb") as handle:
            state = pickle.load(handle)
    except Exception as error:  # a damaged file can fail in many ways; all mean the same to the user
        raise InputError(f"{path}: unreadable checkpoint ({type(error).__name__})") from None
    if not isinstance(state, dict) or state.get("schema") != SCHEMA:
        raise InputError(f"{path}: not a {SCHEMA} checkpoint")
    saved = state.get("fingerprint", {})
    for key, value in fingerprint.items():
        if saved.get(key) != value:
            what = "settings (--config, --camera)" if key == "config_sha1" else key
            raise InputError(f"{path}: the checkpoint was written with another {what} "
                             f"({saved.get(key)!r}, now {value!r}); resume with the same command")
    return state


def remove_checkpoint(out_dir: str | Path) -> None:
    """Delete the checkpoint once the run's outputs are written (and any temporary file a kill left)."""
    (Path(out_dir) / CHECKPOINT).unlink(missing_ok=True)
    for leftover in Path(out_dir).glob(f".{CHECKPOINT}.*.tmp"):
        leftover.unlink(missing_ok=True)
