"""``floorplan info SOURCE``: what a recording holds, and how it will be read."""

from __future__ import annotations

import json


def add_arguments(parser) -> None:
    from mapper.cli.common import add_source_arguments

    add_source_arguments(parser)
    parser.add_argument("--check", action="store_true", help="read every frame and count the unreadable ones")
    parser.add_argument("--every", type=int, default=1, metavar="N", help="with --check: every N-th frame")
    parser.add_argument("--limit", type=int, metavar="N", help="with --check: at most N frames")
    parser.add_argument("--json", action="store_true", help="print JSON instead of text")


def run(args) -> int:
    from mapper.cli.common import check_every_limit, load, open_from_args

    check_every_limit(args)
    config = load(args)
    source = open_from_args(args, config)
    info = source.describe()
    if args.check:
        from mapper.cli.common import Progress

        total = len(range(0, len(source), args.every))
        total = min(total, args.limit) if args.limit else total
        progress, read = Progress("check"), 0
        for _ in source.frames(args.every, args.limit):
            read += 1
            progress(read, total)
        info["checked"] = {"read": read, "skipped": len(source.skipped),
                           "skipped_frames": [{"index": s.index, "reason": s.reason} for s in source.skipped]}
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    k = info["intrinsics"]
    scale = info["depth_scale"]
    print(f"source       {info['source']} ({info['kind']})")
    print(f"frames       {info['frames']} over {info['duration_s']:.2f} s")
    print(f"resolution   {info['resolution'][0]}x{info['resolution'][1]}")
    print(f"intrinsics   fx={k['fx']:g} fy={k['fy']:g} cx={k['cx']:g} cy={k['cy']:g}  (from {info['intrinsics_origin']})")
    print(f"depth scale  {'rendered in metres' if scale is None else f'{scale:g} per metre'}")
    gt = f"yes, {info['ground_truth_frames']} of {info['frames']} frames" if info["ground_truth"] else "no"
    print(f"ground truth {gt}")
    for note in info["notes"]:
        print(f"note         {note}")
    if args.check:
        checked = info["checked"]
        print(f"checked      {checked['read']} frames read, {checked['skipped']} skipped (unreadable)")
    return 0
