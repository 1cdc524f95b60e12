"""Pieces every subcommand shares: output folders, configs, progress."""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

from frame_parser.errors import InputError


def prepare_out_dir(path: str | Path) -> Path:
    """Create ``path`` (and parents) as a writable folder, or raise InputError."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise InputError(f"{path}: output path exists and is not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise InputError(f"{path}: cannot create output folder ({error.strerror or error})") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise InputError(f"{path}: output folder is not writable")
    return path


def add_config_arguments(parser) -> None:
    parser.add_argument("--config", metavar="FILE", help="TOML overrides of the defaults (configs/*.toml)")


def load(args):
    from mapper.config import load_config

    return load_config(getattr(args, "config", None))


class Progress:
    """A one-line progress report on stderr when it is a terminal; silent otherwise."""

    def __init__(self, label: str, stream=sys.stderr) -> None:
        self.label = label
        self.stream = stream
        self.enabled = stream.isatty()
        self.start = time.perf_counter()

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.start
        rate = done / elapsed if elapsed > 0 else 0.0
        eta = (total - done) / rate if rate > 0 else 0.0
        self.stream.write(f"\r{self.label}: {done}/{total} frames, {rate:.1f} frames/s, ETA {eta:.0f} s ")
        if done >= total:
            self.stream.write("\n")
        self.stream.flush()
