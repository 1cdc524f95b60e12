"""``floorplan parse SOURCE --out DIR``: Taylor & Cowley's parser on every frame of a source."""

from __future__ import annotations

import json


def add_arguments(parser) -> None:
    parser.add_argument("source", nargs="?", metavar="SOURCE", help="a recording folder, a spec .toml or synthetic:SEED")
    parser.add_argument("--rgb", metavar="FILE", help="a single colour image (with --depth)")
    parser.add_argument("--depth", metavar="FILE", help="a single 16-bit depth PNG (with --rgb)")
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder: frames/<index>/ and summary.json")
    parser.add_argument("--camera", metavar="FILE", help="camera.json to use when the recording has none")
    parser.add_argument("--config", metavar="FILE", help="TOML overrides (configs/*.toml)")
    parser.add_argument("--every", type=int, default=1, metavar="N", help="parse every N-th frame")
    parser.add_argument("--limit", type=int, metavar="N", help="parse at most N frames")


def run(args) -> int:
    import numpy as np

    from frame_parser.errors import InputError
    from frame_parser.output import write_parse
    from frame_parser.pipeline import STAGES, parse_frame
    from mapper.cli.common import Progress, load, prepare_out_dir
    from mapper.config import write_resolved
    from mapper.sources import frame_name, open_pair, open_source

    config = load(args)
    if args.rgb or args.depth:
        if not (args.rgb and args.depth) or args.source:
            raise InputError("give either SOURCE or both --rgb and --depth")
        source = open_pair(args.rgb, args.depth, args.camera, config)
    elif args.source:
        source = open_source(args.source, args.camera, config)
    else:
        raise InputError("no SOURCE given (a recording folder, a spec .toml, synthetic:SEED, or --rgb/--depth)")
    if args.limit is not None and args.limit < 1:
        raise InputError(f"--limit must be >= 1, got {args.limit}")
    out = prepare_out_dir(args.out)
    write_resolved(config, out)
    total = len(range(0, len(source), max(args.every, 1)))
    total = min(total, args.limit) if args.limit else total
    progress = Progress("parse")
    frames, failures = [], []
    for count, frame in enumerate(source.frames(args.every, args.limit), start=1):
        parse = parse_frame(frame, config.parser, config.sensor)
        write_parse(parse, out / "frames" / frame_name(frame.index))
        frames.append({"index": frame.index, "ok": parse.ok, "walls": len(parse.walls.observed) if parse.walls else 0,
                       "timings_ms": parse.timings_ms})
        if not parse.ok:
            failures.append({"index": frame.index, "reason": parse.reason})
        progress(count, total)
    medians = {}
    for stage in (*STAGES, "total"):
        values = [f["timings_ms"][stage] for f in frames if stage in f["timings_ms"]]
        if values:
            medians[stage] = round(float(np.median(values)), 2)
    summary = {"schema": "parse_summary/1", "source": str(source.path), "frames": len(frames),
               "parsed": sum(f["ok"] for f in frames), "failures": failures,
               "skipped": [{"index": s.index, "reason": s.reason} for s in source.skipped],
               "median_timings_ms": medians, "per_frame": frames}
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    print(f"parse: {summary['parsed']} of {len(frames)} frames parsed, {len(failures)} without a layout, "
          f"{len(source.skipped)} unreadable and skipped; median {medians.get('total', 0):.0f} ms per frame -> {out}")
    return 0
