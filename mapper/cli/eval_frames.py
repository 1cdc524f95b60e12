"""``floorplan eval-frames PRED GT``: per-frame layout accuracy against synthetic ground truth."""

from __future__ import annotations

import json


def add_arguments(parser) -> None:
    parser.add_argument("pred", metavar="PRED", help="output folder of floorplan parse")
    parser.add_argument("gt", metavar="GT", help="output folder of floorplan simulate (with gt/labels)")
    parser.add_argument("--json", metavar="PATH", help="also write every frame's scores here")
    parser.add_argument("--max-depth", type=float, default=4.5, metavar="M",
                        help="sensor range for the in-range accuracy, m (default 4.5, Kinect v1)")


def run(args) -> int:
    from mapper.evaluation.frames import evaluate_frames

    result = evaluate_frames(args.pred, args.gt, args.max_depth)
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(result, handle, indent=1)
    s = result["summary"]
    p = s["paper"]
    print(f"frames                 {s['frames']}")
    print(f"pixel accuracy         {100 * s['pixel_accuracy_mean']:.1f} % mean, {100 * s['pixel_accuracy_pooled']:.1f} % pooled "
          "(floor and wall pixels, walls matched one-to-one)")
    print(f"  within {args.max_depth:g} m      {100 * s['in_range_accuracy_mean']:.1f} % mean (pixels whose true layout the sensor could measure)")
    print(f"fully correct          {s['fully_correct']} ({100 * s['fully_correct_share']:.0f} %)   "
          f"paper: {p['fully_correct']} of {p['frames']} ({100 * p['fully_correct_share']:.0f} %)")
    print(f"one wall wrong         {s['one_error']}   paper: {p['one_error']}")
    print(f"two or more wrong      {s['two_or_more']}   paper: {p['two_or_more']}")
    print(f"  wrong walls          {s['wall_errors']}, of them {s['errors_beyond_range']} mostly beyond {args.max_depth:g} m; "
          f"fully correct but for those: {s['fully_correct_in_range']}")
    return 0
