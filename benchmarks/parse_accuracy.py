"""Accuracy of the per-frame parser on synthetic buildings it was not tuned on.

    python benchmarks/parse_accuracy.py [--seeds 201 202 203 204 205] [--views 20] [--json PATH]
                                        [--config FILE] [--work DIR]

For each seed: ``floorplan simulate synthetic:SEED --views random`` (realistic
single views: at least 2.5 m of free space ahead, with sensor noise), then
``floorplan parse`` and ``floorplan eval-frames``, all through the library.
Prints per-seed and pooled pixel accuracy and the paper's count (fully
correct / one wall wrong / two or more) beside the paper's 20 / 16 / 2 of 38.
Tuning used seeds 101 and 102; the default seeds are held out.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import platform
import subprocess
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[201, 202, 203, 204, 205])
    parser.add_argument("--views", type=int, default=20, help="random views per building")
    parser.add_argument("--config", metavar="FILE", help="TOML overrides (e.g. layout.cost = 'paper')")
    parser.add_argument("--work", metavar="DIR", help="keep the simulated and parsed folders here")
    parser.add_argument("--json", metavar="PATH")
    args = parser.parse_args()

    from frame_parser.output import write_parse
    from frame_parser.pipeline import parse_frame
    from mapper.config import load_config
    from mapper.evaluation.frames import FrameScore, evaluate_frames, summarize
    from mapper.sources import frame_name, open_source
    from mapper.sources.synthetic.source import SyntheticSource, parse_synthetic
    from mapper.sources.synthetic.writer import write_simulation

    config = load_config(args.config)
    config = dataclasses.replace(config, simulation=dataclasses.replace(config.simulation, frames=args.views,
                                                                        views="random"))
    work = Path(args.work) if args.work else Path(tempfile.mkdtemp(prefix="parse_accuracy_"))
    per_seed, all_scores, started = {}, [], time.perf_counter()
    for seed in args.seeds:
        spec, _ = parse_synthetic(f"synthetic:{seed}")
        sim_dir, parse_dir = work / f"sim_{seed}", work / f"parse_{seed}"
        write_simulation(SyntheticSource(spec, config, seed, f"synthetic:{seed}"), sim_dir, workers=1)
        for frame in open_source(sim_dir, config=config):
            write_parse(parse_frame(frame, config.parser, config.sensor), parse_dir / "frames" / frame_name(frame.index))
        result = evaluate_frames(parse_dir, sim_dir)
        per_seed[seed] = result["summary"]
        all_scores += [FrameScore(**f) for f in result["frames"]]
        s = result["summary"]
        print(f"seed {seed}: {s['frames']} views, pixel accuracy {100 * s['pixel_accuracy_mean']:.1f} %, "
              f"fully correct {s['fully_correct']}, one wrong {s['one_error']}, two or more {s['two_or_more']}")
    pooled = summarize(all_scores)
    print(f"all: {pooled['frames']} views of {len(args.seeds)} buildings (seeds {' '.join(map(str, args.seeds))}): "
          f"pixel accuracy {100 * pooled['pixel_accuracy_mean']:.1f} % mean "
          f"({100 * pooled['in_range_accuracy_mean']:.1f} % within 4.5 m), "
          f"fully correct {pooled['fully_correct']} ({100 * pooled['fully_correct_share']:.0f} %), "
          f"one wrong {pooled['one_error']}, two or more {pooled['two_or_more']}   "
          f"[paper: 20 / 16 / 2 of 38 = {100 * 20 / 38:.0f} % fully correct]")
    print(f"     {pooled['wall_errors']} wrong walls, {pooled['errors_beyond_range']} of them mostly beyond 4.5 m "
          f"(no depth there); fully correct but for those: {pooled['fully_correct_in_range']}")
    record = {"benchmark": "parse_accuracy", "seeds": args.seeds, "views_per_seed": args.views,
              "layout_cost": config.parser.layout.cost, "per_seed": per_seed, "all": pooled,
              "seconds": round(time.perf_counter() - started, 1), "work": str(work),
              "commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                       cwd=ROOT).stdout.strip(), "python": platform.python_version()}
    if args.json:
        Path(args.json).write_text(json.dumps(record, indent=2) + "\n")


if __name__ == "__main__":
    main()
