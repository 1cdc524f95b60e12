"""``floorplan map SOURCE --out DIR``: fuse every keyframe's walls in the factor graph into one floor plan."""

from __future__ import annotations

import json


def add_arguments(parser) -> None:
    from mapper.cli.common import add_source_arguments

    add_source_arguments(parser)
    parser.add_argument("--out", metavar="DIR",
                        help="output folder: floorplan.json/.svg/.dxf, trajectory.txt, summary.json "
                             "(and checkpoint.pkl while the run lasts)")
    parser.add_argument("--resume", metavar="DIR",
                        help="carry on a killed run from the checkpoint in its output folder DIR (same SOURCE "
                             "and options; --out defaults to DIR)")
    parser.add_argument("--every", type=int, default=1, metavar="N", help="use every N-th frame")
    parser.add_argument("--limit", type=int, metavar="N", help="use at most N frames")
    parser.add_argument("--poses", choices=("odometry", "gt"), default="odometry",
                        help="camera poses from RGB-D odometry (default) or the source's ground truth")
    parser.add_argument("--mcap-out", metavar="FILE.mcap",
                        help="also write poses, walls and the plan as MCAP (Foxglove schemas)")
    viewer = parser.add_mutually_exclusive_group()
    viewer.add_argument("--rerun", metavar="FILE.rrd", help="record the run for the rerun viewer (rerun FILE.rrd)")
    viewer.add_argument("--spawn", action="store_true", help="stream the run to a new rerun viewer")
    viewer.add_argument("--connect", metavar="ADDR", help="stream the run to a running rerun viewer (HOST:PORT or URL)")


def run(args) -> int:
    import time

    from mapper.checkpoint import remove_checkpoint
    from mapper.cli.common import Progress, start_run
    from mapper.export.outputs import map_summary, write_map
    from mapper.session import map_sequence

    from pathlib import Path

    from frame_parser.errors import InputError

    if args.mcap_out and (Path(args.mcap_out).is_dir() or not Path(args.mcap_out).parent.exists()):
        raise InputError(f"{args.mcap_out}: cannot write an MCAP there (a folder, or its folder is missing)")
    if args.out is None and args.resume is None:
        raise InputError("--out DIR is required (or --resume DIR)")
    if args.out is None:
        args.out = args.resume
    if args.resume is not None and not Path(args.resume).is_dir():
        raise InputError(f"{args.resume}: no such run folder to resume")
    config, source, out, total = start_run(args)
    if args.poses == "gt" and source.has_ground_truth:
        from mapper.sources.base import GroundTruthFrames

        source = GroundTruthFrames(source)  # frames without a pose are skipped and counted, not guessed
    recorder = None
    if args.rerun or args.spawn or args.connect:
        from mapper.export.rerun_recording import RerunRecorder

        recorder = RerunRecorder(source.intrinsics, save=args.rerun, spawn=args.spawn, connect=args.connect)
    progress = Progress("map")
    started = time.perf_counter()
    try:
        result = map_sequence(source, config, args.poses, args.every, args.limit, lambda done: progress(done, total),
                              recorder, checkpoint_dir=out, resume_from=args.resume)
        if recorder is not None:
            recorder.finish(result)
    finally:
        if recorder is not None:
            recorder.close()
    elapsed = time.perf_counter() - started
    write_map(result, out)
    if args.mcap_out:
        from mapper.export.mcap_out import write_mcap

        write_mcap(result, args.mcap_out)
    summary = map_summary(result, source, args.poses, elapsed)
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    remove_checkpoint(out)  # the outputs are complete: nothing left to resume
    print(f"map: {summary['frames']} frames, {summary['keyframes']} keyframes, {summary['walls']} walls, "
          f"{summary['rooms']} rooms, {summary['doors']} doors in {elapsed:.1f} s "
          f"({summary['frames_per_s']:.1f} frames/s) -> {out}")
    return 0
