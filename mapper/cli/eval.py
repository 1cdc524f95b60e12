"""``floorplan eval PRED GT``: a map's trajectory, walls and rooms against ground truth."""

from __future__ import annotations

import json


def add_arguments(parser) -> None:
    parser.add_argument("pred", metavar="PRED", help="output folder of floorplan map")
    parser.add_argument("gt", metavar="GT", help="a source with ground-truth poses (a simulated building scores walls and rooms too)")
    parser.add_argument("--json", metavar="PATH", help="also write the scores here")


def run(args) -> int:
    from mapper.evaluation.plan import evaluate_map

    result = evaluate_map(args.pred, args.gt)
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(result, handle, indent=1)
    labels = [k for k in ("graph", "odometry_only") if k in result]
    print(f"{'':26}" + "".join(f"{k:>16}" for k in labels))
    rows = [("ATE RMSE (cm)", "ate_rmse_m", 100.0), ("ATE max (cm)", "ate_max_m", 100.0),
            ("wall precision", "wall_precision", 1.0), ("wall recall", "wall_recall", 1.0), ("wall F1", "wall_f1", 1.0),
            ("room mean IoU", "room_mean_iou", 1.0), ("room F1 @ IoU 0.5", "room_f1", 1.0)]
    for title, key, scale in rows:
        if key in result[labels[0]]:
            print(f"{title:26}" + "".join(f"{scale * result[k][key]:16.3f}" for k in labels))
    first = result[labels[0]]
    if "rooms_visited" in first:
        print(f"rooms visited {first['rooms_visited']}, predicted {first['rooms_predicted']}; "
              f"poses paired {first['pairs']}")
    return 0
