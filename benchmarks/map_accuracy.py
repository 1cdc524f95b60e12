"""Mapping accuracy on several synthetic buildings: the graph against odometry alone, and against ground-truth poses.

    python benchmarks/map_accuracy.py [--buildings office_corridor synthetic:2 synthetic:11 synthetic:3] [--fps 15]
                                      [--cache DIR] [--frames N] [--poses odometry gt]
                                      [--repeat N] [--json PATH]

For each building (a corridor and at least three rooms each) it simulates
the whole walking tour at ``--fps`` with the sensor model (rendered once into
``--cache``, reused by later runs), maps it twice with ``floorplan map`` —
odometry poses and ground-truth poses — and scores both with
``floorplan eval``: ATE RMSE, wall precision / recall / F1, mean room IoU and
room F1, for the graph and for the same keyframes placed by odometry alone.
Prints one table and the medians over the buildings; the issue's targets
(odometry poses: wall F1 >= 0.95, room IoU >= 0.9, ATE <= 3 cm) beside them.

Runs of one tour differ: Open3D's odometry is not bit-repeatable, and a
millimetre of difference can change a keyframe's association. ``--repeat N``
maps every tour N times; each building then counts with the median of its
runs (its spread printed beside it), and the medians over buildings are
taken of those.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_BUILDINGS = ("office_corridor", "synthetic:2", "synthetic:11", "synthetic:3")
"""The first three were tuned on; synthetic:3 is held out (it exposed 151ac91's blind-view slide)."""
TARGETS = {"ate_rmse_m": 0.03, "wall_f1": 0.95, "room_mean_iou": 0.9}
KEYS = ("ate_rmse_m", "wall_precision", "wall_recall", "wall_f1", "room_mean_iou", "room_f1")


def floorplan(*args) -> None:
    command = [sys.executable, "-m", "mapper.cli.main", *map(str, args)]
    result = subprocess.run(command, capture_output=True, text=True, cwd=ROOT)
    if result.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed: {result.stderr.strip()}")


def spec_of(building: str) -> str:
    if building.startswith("synthetic:"):
        return building
    return str(ROOT / "datasets" / "synthetic" / f"{building}.toml")


def render(building: str, fps: float, frames: int | None, cache: Path) -> Path:
    """The building's tour, simulated once per (building, fps, frames)."""
    from mapper.config import load_config
    from mapper.sources.synthetic.building import Building
    from mapper.sources.synthetic.source import parse_synthetic
    from mapper.sources.synthetic.tour import tour_length

    fps_config = cache / f"fps{fps:g}.toml"
    cache.mkdir(parents=True, exist_ok=True)
    fps_config.write_text(f"[simulation]\nfps = {fps}\n")
    spec, _ = parse_synthetic(spec_of(building))
    whole = tour_length(Building(spec), load_config(fps_config).simulation)
    count = whole if frames is None else min(frames, whole)
    folder = cache / (f"{building.replace(':', '_')}_{fps:g}hz" + ("" if count == whole else f"_{count}"))
    if not (folder / "gt" / "seen.json").is_file():
        print(f"  rendering {building}: {count} frames at {fps:g} Hz -> {folder}", flush=True)
        floorplan("simulate", spec_of(building), "--out", folder, "--frames", count, "--config", fps_config)
    return folder


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--buildings", nargs="+", default=list(DEFAULT_BUILDINGS),
                        help="spec names in datasets/synthetic or synthetic:SEED")
    parser.add_argument("--fps", type=float, default=15.0, help="simulated camera rate, Hz (default 15)")
    parser.add_argument("--frames", type=int, help="at most this many frames of each tour (default: all)")
    parser.add_argument("--cache", type=Path, default=Path(tempfile.gettempdir()) / "floorplan_map_accuracy",
                        help="where rendered tours are kept between runs")
    parser.add_argument("--config", help="TOML overrides for floorplan map")
    parser.add_argument("--poses", nargs="+", choices=("odometry", "gt"), default=["odometry", "gt"],
                        help="which pose sources to map with (default both; gt isolates mapping error)")
    parser.add_argument("--repeat", type=int, default=1, metavar="N",
                        help="map each tour N times; a building counts with its runs' median (default 1)")
    parser.add_argument("--json", metavar="PATH")
    args = parser.parse_args()
    if args.repeat < 1:
        parser.error("--repeat must be at least 1")

    rows = []
    for building in args.buildings:
        folder = render(building, args.fps, args.frames, args.cache)
        for poses, run in ((p, r) for p in args.poses for r in range(args.repeat)):
            out = args.cache / "maps" / (f"{folder.name}_{poses}" + (f"_run{run}" if args.repeat > 1 else ""))
            started = time.perf_counter()
            extra = ["--config", args.config] if args.config else []
            floorplan("map", folder, "--out", out, "--poses", poses, *extra)
            seconds = time.perf_counter() - started
            scores_path = out / "eval.json"
            floorplan("eval", out, folder, "--json", scores_path)
            scores = json.loads(scores_path.read_text())
            frames = json.loads((out / "summary.json").read_text()).get("frames")
            for variant in ("graph", "odometry_only"):
                rows.append({"building": building, "poses": poses, "run": run, "variant": variant, "frames": frames,
                             "seconds": round(seconds, 1),
                             **{k: scores[variant].get(k) for k in KEYS},
                             "rooms_visited": scores[variant].get("rooms_visited"),
                             "rooms_predicted": scores[variant].get("rooms_predicted")})
            graph = rows[-2]
            print(f"{building:16} {poses:8}{f' run {run}' if args.repeat > 1 else ''} ATE {100 * graph['ate_rmse_m']:5.1f} cm (odometry alone "
                  f"{100 * rows[-1]['ate_rmse_m']:5.1f})  walls P/R/F1 {graph['wall_precision']:.2f}/"
                  f"{graph['wall_recall']:.2f}/{graph['wall_f1']:.2f} (alone F1 {rows[-1]['wall_f1']:.2f})  rooms IoU "
                  f"{graph['room_mean_iou']:.2f} F1 {graph['room_f1']:.2f} (alone {rows[-1]['room_mean_iou']:.2f}/"
                  f"{rows[-1]['room_f1']:.2f})  {frames} frames {seconds:.0f} s", flush=True)

    per_building = {}  # (building, poses, variant) -> the median of its runs
    for row in rows:
        per_building.setdefault((row["building"], row["poses"], row["variant"]), []).append(row)
    per_building = {key: {k: float(np.median([r[k] for r in runs])) for k in KEYS} |
                    {"ate_runs_m": [r["ate_rmse_m"] for r in runs], "wall_f1_runs": [r["wall_f1"] for r in runs]}
                    for key, runs in per_building.items()}
    if args.repeat > 1:
        print(f"\nmedian of {args.repeat} runs      ATE cm (runs)                wall F1 (runs)")
        for (building, poses, variant), med in per_building.items():
            if variant == "graph":
                ate_runs = "(" + " ".join(f"{100 * a:.1f}" for a in med["ate_runs_m"]) + ")"
                f1_runs = "(" + " ".join(f"{f:.2f}" for f in med["wall_f1_runs"]) + ")"
                print(f"  {building:16} {poses:8} {100 * med['ate_rmse_m']:5.1f} {ate_runs:22} {med['wall_f1']:.3f} {f1_runs}")
    print("\nmedian over buildings        ATE cm  wall F1  room IoU  room F1")
    summary = {}
    for poses in args.poses:
        for variant in ("graph", "odometry_only"):
            chosen = [m for (b, p, v), m in per_building.items() if p == poses and v == variant]
            med = {k: float(np.median([r[k] for r in chosen])) for k in KEYS}
            summary[f"{poses}/{variant}"] = med
            print(f"  {poses + ' poses, ' + variant:27} {100 * med['ate_rmse_m']:6.1f}  {med['wall_f1']:7.3f}  "
                  f"{med['room_mean_iou']:8.3f}  {med['room_f1']:7.3f}")
    print(f"  targets (odometry poses)    {100 * TARGETS['ate_rmse_m']:6.1f}  {TARGETS['wall_f1']:7.3f}  "
          f"{TARGETS['room_mean_iou']:8.3f}")
    if args.json:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                cwd=ROOT).stdout.strip()
        Path(args.json).write_text(json.dumps({"benchmark": "map_accuracy", "fps": args.fps, "commit": commit,
                                               "repeat": args.repeat, "rows": rows, "median": summary},
                                              indent=1) + "\n")


if __name__ == "__main__":
    main()
