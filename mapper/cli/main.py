"""The ``floorplan`` command: one console script, one module per subcommand.

Subcommand modules are imported only when run, so ``floorplan --help`` is
instant. A :class:`FloorplanError` becomes one line on stderr and exit code 2;
anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys

SUBCOMMANDS = {
    "demo": ("mapper.cli.demo", "run the main job on the embedded synthetic building"),
    "simulate": ("mapper.cli.simulate", "render a synthetic building into a TUM-format folder with ground truth"),
    "parse": ("mapper.cli.parse", "parse every frame with Taylor & Cowley's method: walls, intervals, 2.5D layout"),
    "map": ("mapper.cli.map", "fuse every keyframe's walls in a GTSAM factor graph into one floor plan"),
    "batch": ("mapper.cli.batch", "map many sequences in parallel on Dask (local or remote cluster) with a summary table"),
    "export": ("mapper.cli.export", "draw a floorplan.json as SVG, DXF (CAD, metres) and PNG"),
    "eval": ("mapper.cli.eval", "score a map against ground truth: ATE, wall precision / recall / F1, room IoU"),
    "eval-frames": ("mapper.cli.eval_frames", "score parsed frames against synthetic ground truth (pixel accuracy, the paper's count)"),
    "info": ("mapper.cli.info", "describe a recording: frames, resolution, intrinsics, depth scale, ground truth"),
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="floorplan",
        description="RGB-D sequences to building floor plans (Taylor & Cowley, RSS 2012, and a GTSAM mapper).",
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress and details")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module, help_text) in SUBCOMMANDS.items():
        sub.add_parser(name, help=help_text, add_help=False)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser()
    # Parse the global part first; the chosen subcommand builds its own parser lazily.
    index = next((i for i, a in enumerate(argv) if a in SUBCOMMANDS), None)
    if index is None:
        parser.parse_args(argv)  # --help, or an error for an unknown command
        parser.print_help()
        return 0 if not argv else 2
    globals_ns = parser.parse_args(argv[:index])
    name = argv[index]
    module_name, help_text = SUBCOMMANDS[name]
    logging.basicConfig(level=logging.INFO if globals_ns.verbose else logging.WARNING,
                        format="floorplan: %(levelname)s: %(message)s")
    from frame_parser.errors import FloorplanError

    try:
        module = importlib.import_module(module_name)
        sub_parser = argparse.ArgumentParser(prog=f"floorplan {name}", description=help_text)
        module.add_arguments(sub_parser)
        args = sub_parser.parse_args(argv[index + 1:])
        return int(module.run(args) or 0)
    except FloorplanError as error:
        print(f"floorplan {name}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"floorplan {name}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into head and the like: stop quietly
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
