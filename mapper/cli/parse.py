"""``floorplan parse SOURCE --out DIR``: Taylor & Cowley's parser on every frame of a source."""

from __future__ import annotations

import json


def add_arguments(parser) -> None:
    from mapper.cli.common import add_source_arguments

    add_source_arguments(parser)
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder: frames/<index>/ and summary.json")
    parser.add_argument("--every", type=int, default=1, metavar="N", help="parse every N-th frame")
    parser.add_argument("--limit", type=int, metavar="N", help="parse at most N frames")


def run(args) -> int:
    import numpy as np

    from frame_parser.output import write_parse
    from frame_parser.pipeline import STAGES, parse_frame
    from mapper.cli.common import Progress, start_run
    from mapper.sources import frame_name

    config, source, out, total = start_run(args)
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
               "source_notes": list(source.notes),
               "median_timings_ms": medians, "per_frame": frames}
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    print(f"parse: {summary['parsed']} of {len(frames)} frames parsed, {len(failures)} without a layout, "
          f"{len(source.skipped)} unreadable and skipped; median {medians.get('total', 0):.0f} ms per frame -> {out}")
    return 0
