"""Speed of the per-frame parser, per stage, against Open3D's plane detection on the same frames.

    python benchmarks/parse_frame.py [--source SOURCE] [--frames 50] [--warmup 3] [--cpu 0] [--config FILE]
                                     [--json PATH]

One process pinned to one core (``sched_setaffinity``, BLAS limited to one thread). For each frame, in the
same run: our ``parse_frame`` (every stage timed) and what a user would reach
for in Open3D — ``estimate_normals`` (KNN 30) plus ``detect_planar_patches``
on the frame's point cloud. Medians after warm-up, and the ratio of the two.
The default source is 60 random views of synthetic:201 (rendered before any
timing); ``--source ../shared/data/icl_livingroom1_micro`` times real frames.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import subprocess
import time
from pathlib import Path

# One core means one core: BLAS thread pools started by importing numpy would
# otherwise run on the other core (and wait on it when it is busy).
for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--source", default="synthetic:201")
    parser.add_argument("--frames", type=int, default=50)
    parser.add_argument("--warmup", type=int, default=3)
    parser.add_argument("--cpu", type=int, default=0, help="core to pin to")
    parser.add_argument("--config", metavar="FILE", help="TOML overrides (e.g. segmentation.merge = 'heap')")
    parser.add_argument("--json", metavar="PATH")
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {args.cpu})

    from frame_parser.open3d_loader import import_open3d
    from frame_parser.pipeline import STAGES, parse_frame
    from mapper.config import load_config
    from mapper.sources import open_source

    o3d = import_open3d()
    config = load_config(args.config)
    if args.source.startswith("synthetic:"):
        config = dataclasses.replace(config, simulation=dataclasses.replace(
            config.simulation, frames=args.frames + args.warmup, views="random"))
    source = open_source(args.source, config=config)
    step = max(1, len(source) // (args.frames + args.warmup))
    frames = [source[i] for i in range(0, len(source), step)][: args.frames + args.warmup]

    ours: dict[str, list[float]] = {stage: [] for stage in (*STAGES, "total")}
    theirs: dict[str, list[float]] = {"normals": [], "planar_patches": [], "total": []}
    patches, walls = [], []
    for n, frame in enumerate(frames):
        parse = parse_frame(frame, config.parser, config.sensor)
        points = frame.intrinsics.backproject(frame.depth_m)[frame.depth_m > 0]
        cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
        t0 = time.perf_counter()
        cloud.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(30))
        t1 = time.perf_counter()
        found = cloud.detect_planar_patches(normal_variance_threshold_deg=60, coplanarity_deg=75,
                                            outlier_ratio=0.75, min_plane_edge_length=0.0, min_num_points=0,
                                            search_param=o3d.geometry.KDTreeSearchParamKNN(30))
        t2 = time.perf_counter()
        if n < args.warmup:
            continue
        for stage in ours:
            if stage in parse.timings_ms:
                ours[stage].append(parse.timings_ms[stage])
        theirs["normals"].append(1000 * (t1 - t0))
        theirs["planar_patches"].append(1000 * (t2 - t1))
        theirs["total"].append(1000 * (t2 - t0))
        patches.append(len(found))
        walls.append(len(parse.walls.observed) if parse.walls else 0)

    median = {k: round(float(np.median(v)), 2) for k, v in ours.items() if v}
    median_o3d = {k: round(float(np.median(v)), 2) for k, v in theirs.items()}
    result = {
        "benchmark": "parse_frame", "source": args.source, "frames": len(ours["total"]),
        "resolution": [frames[0].intrinsics.width, frames[0].intrinsics.height], "cpu_pinned": args.cpu,
        "segmentation_merge": config.parser.segmentation.merge, "layout_cost": config.parser.layout.cost,
        "ours_median_ms": median, "open3d_median_ms": median_o3d,
        "ratio_ours_over_open3d": round(median["total"] / median_o3d["total"], 3),
        "median_walls": float(np.median(walls)), "median_open3d_patches": float(np.median(patches)),
        "commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                 cwd=ROOT).stdout.strip(),
        "cpu": platform.processor() or platform.machine(), "python": platform.python_version(),
        "numpy": np.__version__, "open3d": o3d.__version__,
    }
    print(f"{'stage':<14}{'ours (ms)':>10}")
    for stage, value in median.items():
        print(f"{stage:<14}{value:>10.1f}")
    print(f"open3d normals {median_o3d['normals']:.1f} ms + detect_planar_patches {median_o3d['planar_patches']:.1f} ms"
          f" = {median_o3d['total']:.1f} ms; ours / open3d = {result['ratio_ours_over_open3d']:.2f}")
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
