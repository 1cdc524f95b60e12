"""Speed of the synthetic world: ray casting, shading and the sensor model per frame.

    python benchmarks/simulate.py [--frames 30] [--json PATH]

Warm-up first (the scene's BVH), then the median over ``--frames`` random
views of the embedded building at 640x480, one process. Records the commit,
CPU and package versions alongside the figures.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import platform
import subprocess
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=30)
    parser.add_argument("--building", default=str(ROOT / "datasets" / "synthetic" / "office_corridor.toml"))
    parser.add_argument("--json", metavar="PATH")
    args = parser.parse_args()

    from frame_parser.open3d_loader import import_open3d
    from mapper.config import Config
    from mapper.sources.synthetic.source import SyntheticSource, parse_synthetic

    o3d = import_open3d()
    spec, seed = parse_synthetic(args.building)
    config = Config()
    config = dataclasses.replace(config, simulation=dataclasses.replace(config.simulation, frames=args.frames + 1,
                                                                        views="random"))
    source = SyntheticSource(spec, config, seed, args.building)
    started = time.perf_counter()
    source.render(0)
    first = time.perf_counter() - started
    times = []
    for index in range(1, args.frames + 1):
        started = time.perf_counter()
        source.render(index)
        times.append(time.perf_counter() - started)
    result = {
        "benchmark": "simulate", "building": spec.name, "frames": args.frames, "resolution": [640, 480],
        "first_frame_s": round(first, 4), "median_frame_s": round(float(np.median(times)), 4),
        "p90_frame_s": round(float(np.percentile(times, 90)), 4),
        "commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                 cwd=ROOT).stdout.strip(),
        "cpu": platform.processor() or platform.machine(), "python": platform.python_version(),
        "numpy": np.__version__, "open3d": o3d.__version__,
    }
    print(json.dumps(result, indent=2))
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
