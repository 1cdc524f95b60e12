"""Where the per-frame parser's wrong walls come from: one line per wall a view gets wrong.

    python benchmarks/parse_errors.py WORK [--seeds 201 202 ...] [--why] [--config FILE]

``WORK`` is a folder ``benchmarks/parse_accuracy.py --work WORK`` kept (``sim_SEED`` and
``parse_SEED`` in it). For every ground-truth wall covering 2 % of a view that fewer than 80 % of
its pixels label with its matched wall (the paper's count), prints its cover, median depth, the
columns it spans, and what its wrong pixels show instead: ``floor``, ``none`` / ``ceiling``, or
another wall ``front`` of it, at the ``same`` depth (within 5 %: mostly a corner put off) or
``behind`` it. With ``--why``, the view is parsed again and the wall's read pixels are sorted by
where they went: ``unread`` (no depth: past the range, the grazing angle, too near),
``unoriented`` (in no plane on a wall axis, Sec. II-C), ``rejected`` (in a wall-axis plane the
walls stage dropped, Sec. II-D) or ``in-wall`` (in an observed wall the layout did not give them,
Sec. II-F). Ends with the count of wrong walls per kind, near (within 4.5 m) and far.
"""

from __future__ import annotations

import argparse
import collections
import sys
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from frame_parser.manhattan import AXIS_X, AXIS_Y  # noqa: E402
from frame_parser.pipeline import parse_frame  # noqa: E402
from mapper.config import load_config  # noqa: E402
from mapper.evaluation.frames import score_frame  # noqa: E402
from mapper.sources import open_source  # noqa: E402

MIN_COVER = 0.02  # the paper's count: walls covering 2 % of the image ...
MIN_RIGHT = 0.8  # ... must have 80 % of their pixels on their matched wall
SAME_REL = 0.05  # a wrong wall within this fraction of the true depth is at the same depth
FAR_M = 4.5  # the sensor's range in our renders


def wrong_walls(sim: Path, parse: Path) -> list[dict]:
    """Every wrong ground-truth wall of the views in ``sim`` parsed into ``parse``."""
    labels = sorted((sim / "gt" / "labels").glob("*.png"))
    depths = sorted((sim / "gt" / "layout_depth").glob("*.png"))
    out = []
    for index, (label_path, depth_path) in enumerate(zip(labels, depths)):
        frame_dir = parse / "frames" / f"{index:06d}"
        pred = cv2.imread(str(frame_dir / "layout.png"), cv2.IMREAD_UNCHANGED).astype(np.int64)
        pred_depth = cv2.imread(str(frame_dir / "layout_depth.png"), cv2.IMREAD_UNCHANGED) / 1000.0
        truth = cv2.imread(str(label_path), cv2.IMREAD_UNCHANGED).astype(np.int64)
        depth = cv2.imread(str(depth_path), cv2.IMREAD_UNCHANGED) / 1000.0
        matches = {int(k): int(v) for k, v in score_frame(pred, truth).matches.items()}
        for wall in np.unique(truth[truth >= 10]):
            mask = truth == wall
            n = int(mask.sum())
            matched = matches.get(int(wall), -1)
            if n < MIN_COVER * truth.size or (pred[mask] == matched).mean() >= MIN_RIGHT:
                continue
            shown, rel = pred[mask], (pred_depth[mask] - depth[mask]) / np.maximum(depth[mask], 1e-3)
            wrong = shown != matched
            kinds = {"floor": wrong & (shown == 1), "none": wrong & (shown == 0), "ceiling": wrong & (shown == 2),
                     "front": wrong & (shown >= 10) & (rel < -SAME_REL),
                     "same": wrong & (shown >= 10) & (np.abs(rel) <= SAME_REL),
                     "behind": wrong & (shown >= 10) & (rel > SAME_REL)}
            shares = {k: float(v.sum()) / n for k, v in kinds.items() if v.sum() > 0.05 * n}
            columns = np.flatnonzero(mask.any(axis=0))
            out.append({"view": index, "wall": int(wall), "cover": n / truth.size, "depth_m": float(np.median(depth[mask])),
                        "columns": (int(columns[0]), int(columns[-1])), "right": float((shown == matched).mean()),
                        "shares": shares, "kind": max(shares, key=shares.get) if shares else "?"})
    return out


def where_pixels_went(sim: Path, view: int, wall: int, config) -> dict[str, float]:
    """Parse view ``view`` again: the share of ground-truth wall ``wall``'s pixels in each stage's bin."""
    for frame in open_source(sim, config=config):
        if frame.index == view:
            break
    parse = parse_frame(frame, config.parser, config.sensor)
    truth = cv2.imread(str(sorted((sim / "gt" / "labels").glob("*.png"))[view]), cv2.IMREAD_UNCHANGED)
    mask = truth == wall
    read = frame.depth_m > 0
    plane = parse.planes.labels
    oriented = np.zeros_like(mask)
    if parse.manhattan.found:
        has = plane >= 0
        oriented[has] = np.isin(parse.manhattan.plane_axis[plane[has]], (AXIS_X, AXIS_Y))
    in_wall = parse.walls.labels >= 0 if parse.walls is not None else np.zeros_like(mask)
    n = max(int(mask.sum()), 1)
    return {"unread": (mask & ~read).sum() / n, "unoriented": (mask & read & ~oriented).sum() / n,
            "rejected": (mask & oriented & ~in_wall).sum() / n, "in-wall": (mask & in_wall).sum() / n}


def _fail(message: str) -> None:
    """One line naming the file and the problem, exit code 2 (the project's rule for bad input)."""
    print(f"parse_errors: {message}", file=sys.stderr)
    sys.exit(2)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("work", type=Path, help="a folder parse_accuracy.py --work kept")
    parser.add_argument("--seeds", type=int, nargs="+", help="default: every sim_SEED in WORK")
    parser.add_argument("--why", action="store_true", help="parse each view again: where the pixels went")
    parser.add_argument("--config", metavar="FILE", help="TOML overrides for --why")
    args = parser.parse_args()
    seeds = args.seeds or sorted(int(p.name[4:]) for p in args.work.glob("sim_*"))
    if not seeds:
        _fail(f"{args.work}: no sim_SEED folders (run benchmarks/parse_accuracy.py --work {args.work})")
    config = load_config(args.config)
    counts: collections.Counter = collections.Counter()
    for seed in seeds:
        sim, parse = args.work / f"sim_{seed}", args.work / f"parse_{seed}"
        if not parse.exists() or not (sim / "gt" / "labels").is_dir():
            _fail(f"{parse if sim.exists() else sim}: missing (run benchmarks/parse_accuracy.py --work {args.work})")
        for w in wrong_walls(sim, parse):
            band = "far" if w["depth_m"] > FAR_M else "near"
            counts[(band, w["kind"])] += 1
            line = (f"{seed}/{w['view']} wall {w['wall']}: cover {100 * w['cover']:.1f} %, depth {w['depth_m']:.1f} m, "
                    f"columns {w['columns'][0]}-{w['columns'][1]}, right {100 * w['right']:.0f} %; "
                    + " ".join(f"{k} {100 * v:.0f}" for k, v in w["shares"].items()))
            if args.why:
                went = where_pixels_went(sim, w["view"], w["wall"], config)
                line += " | " + " ".join(f"{k} {100 * v:.0f}" for k, v in went.items())
            print(line)
    print("wrong walls by kind:", ", ".join(f"{band} {kind} {n}" for (band, kind), n in sorted(counts.items())))


if __name__ == "__main__":
    main()
