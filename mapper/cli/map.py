"""``floorplan map SOURCE --out DIR``: fuse every keyframe's walls in the factor graph into one floor plan."""

from __future__ import annotations

import json


def add_arguments(parser) -> None:
    from mapper.cli.common import add_source_arguments

    add_source_arguments(parser)
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="output folder: floorplan.json/.svg/.dxf, trajectory.txt, summary.json")
    parser.add_argument("--every", type=int, default=1, metavar="N", help="use every N-th frame")
    parser.add_argument("--limit", type=int, metavar="N", help="use at most N frames")
    parser.add_argument("--poses", choices=("odometry", "gt"), default="odometry",
                        help="camera poses from RGB-D odometry (default) or the source's ground truth")


def run(args) -> int:
    import time

    import numpy as np

    from mapper.cli.common import Progress, prepare_out_dir, start_run
    from mapper.export.dxf import write_dxf
    from mapper.export.json import write_json
    from mapper.export.svg import write_svg
    from mapper.poses import write_tum_trajectory
    from mapper.session import map_sequence

    config, source, out, total = start_run(args)
    progress = Progress("map")
    started = time.perf_counter()
    result = map_sequence(source, config, args.poses, args.every, args.limit, lambda done: progress(done, total))
    elapsed = time.perf_counter() - started
    write_json(result.plan, out / "floorplan.json")
    write_svg(result.plan, out / "floorplan.svg", result.world_from_camera[:, :2, 3])
    write_dxf(result.plan, out / "floorplan.dxf")
    write_tum_trajectory(out / "trajectory.txt", result.timestamps, result.world_from_camera)
    odometry_dir = prepare_out_dir(out / "odometry_only")
    write_json(result.plan_odometry, odometry_dir / "floorplan.json")
    write_svg(result.plan_odometry, odometry_dir / "floorplan.svg", result.world_from_camera_odometry[:, :2, 3])
    write_tum_trajectory(odometry_dir / "trajectory.txt", result.timestamps, result.world_from_camera_odometry)

    def stats(values):
        return {"median": round(float(np.median(values)), 2), "max": round(float(np.max(values)), 2),
                "count": len(values)} if values else None

    summary = {"schema": "map_summary/1", "source": str(source.path), "poses": args.poses,
               "frames": len(result.frame_indices), "keyframes": len(result.keyframes),
               "landmarks": result.landmarks, "walls": len(result.plan.walls), "rooms": len(result.plan.rooms),
               "doors": len(result.plan.doors), "lost_frames": result.lost_frames,
               "parse_failures": [{"index": i, "reason": r} for i, r in result.parse_failures],
               "skipped": [{"index": s.index, "reason": s.reason} for s in source.skipped],
               "seconds": round(elapsed, 2), "frames_per_s": round(len(result.frame_indices) / max(elapsed, 1e-9), 2),
               "timings_ms": {k: stats(v) for k, v in result.timings_ms.items()},
               "keyframe_indices": result.keyframes}
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    print(f"map: {summary['frames']} frames, {summary['keyframes']} keyframes, {summary['walls']} walls, "
          f"{summary['rooms']} rooms, {summary['doors']} doors in {elapsed:.1f} s "
          f"({summary['frames_per_s']:.1f} frames/s) -> {out}")
    return 0
