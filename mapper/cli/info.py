"""``floorplan info SOURCE``: what a recording holds, and how it will be read."""

from __future__ import annotations

import json


def add_arguments(parser) -> None:
    parser.add_argument("source", nargs="?", metavar="SOURCE", help="a recording folder, a spec .toml or synthetic:SEED")
    parser.add_argument("--rgb", metavar="FILE", help="a single colour image (with --depth)")
    parser.add_argument("--depth", metavar="FILE", help="a single 16-bit depth PNG (with --rgb)")
    parser.add_argument("--camera", metavar="FILE", help="camera.json to use when the recording has none")
    parser.add_argument("--config", metavar="FILE", help="TOML overrides (configs/*.toml)")
    parser.add_argument("--check", action="store_true", help="read every frame and count the unreadable ones")
    parser.add_argument("--every", type=int, default=1, metavar="N", help="with --check: every N-th frame")
    parser.add_argument("--limit", type=int, metavar="N", help="with --check: at most N frames")
    parser.add_argument("--json", action="store_true", help="print JSON instead of text")


def run(args) -> int:
    from frame_parser.errors import InputError
    from mapper.cli.common import load
    from mapper.sources import open_pair, open_source

    config = load(args)
    if args.rgb or args.depth:
        if not (args.rgb and args.depth) or args.source:
            raise InputError("give either SOURCE or both --rgb and --depth")
        source = open_pair(args.rgb, args.depth, args.camera, config)
    elif args.source:
        source = open_source(args.source, args.camera, config)
    else:
        raise InputError("no SOURCE given (a recording folder, a spec .toml, synthetic:SEED, or --rgb/--depth)")
    info = source.describe()
    if args.check:
        read = sum(1 for _ in source.frames(args.every, args.limit))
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
