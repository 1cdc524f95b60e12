"""Pieces every subcommand shares: output folders, configs, progress."""

from __future__ import annotations

import os
import sys
import tempfile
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
    try:  # os.access says yes to root on a read-only file system or a pseudo-file system: try
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as error:
        raise InputError(f"{path}: output folder is not writable ({error.strerror or error})") from None
    return path


def add_source_arguments(parser, source_help: str = "a recording folder, an .mcap file, a spec .toml or "
                                                   "synthetic:SEED") -> None:
    """SOURCE, or --rgb and --depth for one pair; --camera and --config; MCAP topics."""
    parser.add_argument("source", nargs="?", metavar="SOURCE", help=source_help)
    parser.add_argument("--rgb-topic", metavar="TOPIC", help="MCAP: the colour image topic (default: detected)")
    parser.add_argument("--depth-topic", metavar="TOPIC", help="MCAP: the depth image topic (default: detected)")
    parser.add_argument("--rgb", metavar="FILE", help="a single colour image (with --depth)")
    parser.add_argument("--depth", metavar="FILE", help="a single 16-bit depth PNG (with --rgb)")
    parser.add_argument("--camera", metavar="FILE", help="camera.json to use when the recording has none")
    add_config_arguments(parser)


def open_from_args(args, config):
    """The frame source the arguments of :func:`add_source_arguments` name."""
    from mapper.sources import open_pair, open_source

    if args.rgb or args.depth:
        if not (args.rgb and args.depth) or args.source:
            raise InputError("give either SOURCE or both --rgb and --depth")
        return open_pair(args.rgb, args.depth, args.camera, config)
    if args.source:
        return open_source(args.source, args.camera, config, getattr(args, "rgb_topic", None),
                           getattr(args, "depth_topic", None))
    raise InputError("no SOURCE given (a recording folder, a spec .toml, synthetic:SEED, or --rgb/--depth)")


def check_every_limit(args) -> None:
    """--every and --limit must be positive."""
    if getattr(args, "every", 1) < 1:
        raise InputError(f"--every must be >= 1, got {args.every}")
    if getattr(args, "limit", None) is not None and args.limit < 1:
        raise InputError(f"--limit must be >= 1, got {args.limit}")


def add_config_arguments(parser) -> None:
    parser.add_argument("--config", metavar="FILE", help="TOML overrides of the defaults (configs/*.toml)")


def load(args):
    from mapper.config import load_config

    return load_config(getattr(args, "config", None))


class Progress:
    """A one-line progress report on stderr when it is a terminal; silent otherwise."""

    def __init__(self, label: str, stream=None) -> None:
        self.label = label
        self.stream = sys.stderr if stream is None else stream  # the stderr of now, not of import time
        self.enabled = self.stream.isatty()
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


def start_run(args):
    """The shared start of a subcommand over a source: checked --every/--limit, the config, the source,
    the output folder (with ``config.resolved.toml``), and how many frames will be used.

    Returns
    -------
    (config, source, out, total)
    """
    from mapper.config import write_resolved

    check_every_limit(args)
    config = load(args)
    source = open_from_args(args, config)
    out = prepare_out_dir(args.out)
    write_resolved(config, out)
    total = len(range(0, len(source), args.every))
    return config, source, out, (min(total, args.limit) if args.limit else total)
