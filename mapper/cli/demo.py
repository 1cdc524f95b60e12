"""``floorplan demo``: the main job on the embedded synthetic building.

Simulates the building of ``datasets/synthetic/office_corridor.toml`` (a
tour through every room), reads the written sequence back through the TUM
reader as any recording would be read, parses every ``--parse-every``-th
frame with Taylor & Cowley's method and scores the parses, then maps the
whole sequence twice — with the ground-truth poses (the mapping error alone)
and with RGB-D odometry — writes each map as ``floorplan map`` does, scores
them as ``floorplan eval`` does, and draws the maps over the true plan.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

DEFAULT_BUILDING = Path(__file__).resolve().parents[2] / "datasets" / "synthetic" / "office_corridor.toml"
DEMO_FPS = 15.0
"""The demo's camera rate: the same walk as at 30 Hz with half the frames (odometry tracks it; 6 Hz it does not)."""


def add_arguments(parser) -> None:
    parser.add_argument("--out", default="out/demo", metavar="DIR", help="output folder (default out/demo)")
    parser.add_argument("--building", default=str(DEFAULT_BUILDING), metavar="SPEC|synthetic:SEED",
                        help="building to simulate (default: the embedded office_corridor)")
    parser.add_argument("--frames", type=int, metavar="N", help="frames to simulate (default: one full tour)")
    parser.add_argument("--workers", type=int, default=2, metavar="N", help="render in N processes (default 2)")
    parser.add_argument("--parse-every", type=int, default=30, metavar="N", help="parse every N-th frame (default 30)")
    parser.add_argument("--config", metavar="FILE", help="TOML overrides (configs/*.toml)")


def run(args) -> int:
    import cv2
    import numpy as np

    from frame_parser.errors import InputError
    from mapper.cli.common import Progress, load, prepare_out_dir
    from mapper.sources import open_source
    from mapper.sources.images import read_depth
    from mapper.sources.synthetic.building import Building
    from mapper.sources.synthetic.source import SyntheticSource, parse_synthetic
    from mapper.sources.synthetic.tour import tour_length
    from mapper.sources.synthetic.writer import write_simulation
    from mapper.viz.sheets import caption, colourize_depth, colourize_labels, draw_plan, grid

    if not args.building.startswith("synthetic:") and not Path(args.building).is_file():
        raise InputError(f"{args.building}: building spec not found (run from a clone of the repository, "
                         "or pass --building SPEC|synthetic:SEED)")
    started = time.perf_counter()
    config = load(args)
    spec, seed = parse_synthetic(args.building)
    sim = dataclasses.replace(config.simulation, fps=DEMO_FPS)
    frames = args.frames or tour_length(Building(spec), sim)
    config = dataclasses.replace(config, simulation=dataclasses.replace(sim, frames=frames))
    out = prepare_out_dir(args.out)
    sequence_dir = prepare_out_dir(out / "sequence")
    print(f"demo: simulating {spec.name!r}: a {frames}-frame tour at {DEMO_FPS:g} Hz -> {sequence_dir}")
    summary = write_simulation(SyntheticSource(spec, config, seed, args.building), sequence_dir, args.workers,
                               Progress("simulate"))

    source = open_source(sequence_dir)  # read back exactly as a user's recording is read
    info = source.describe()
    rows = []
    for index in _telling_frames(sequence_dir, len(source), 4):
        frame = source[int(index)]
        labels = _labels(sequence_dir, index)
        layout = read_depth(sequence_dir / "gt" / "layout_depth" / f"{index:06d}.png", 1000.0)
        rows.append([caption(frame.rgb, f"frame {index:06d}"), caption(colourize_depth(frame.depth_m), "sensor depth"),
                     caption(colourize_labels(labels), "ground-truth layout labels"),
                     caption(colourize_depth(layout), "ground-truth layout depth")])
    frames_png = out / "frames.png"
    cv2.imwrite(str(frames_png), cv2.cvtColor(grid(rows, scale=0.4), cv2.COLOR_RGB2BGR))
    import json

    plan = json.loads((sequence_dir / "gt" / "building.json").read_text())
    trajectory = np.array([source.ground_truth_pose(i)[:2, 3] for i in range(len(source))])
    plan_png = out / "plan.png"
    cv2.imwrite(str(plan_png), cv2.cvtColor(draw_plan(plan, trajectory), cv2.COLOR_RGB2BGR))

    from frame_parser.output import write_parse
    from frame_parser.pipeline import parse_frame
    from mapper.evaluation.frames import evaluate_frames
    from mapper.sources import frame_name

    parse_dir = out / "parse"
    timings, telling = [], None
    progress = Progress("parse")
    to_parse = len(range(0, len(source), max(args.parse_every, 1)))
    for frame in source.frames(every=max(args.parse_every, 1)):
        parse = parse_frame(frame, config.parser, config.sensor)
        progress(len(timings) + 1, to_parse)
        write_parse(parse, parse_dir / "frames" / frame_name(frame.index))
        timings.append(parse.timings_ms["total"])
        if parse.ok and (telling is None or len(parse.walls.observed) > telling[1]):
            telling = (frame.index, len(parse.walls.observed))
    scores = evaluate_frames(parse_dir, sequence_dir)["summary"]
    stages_png = out / "stages.png"
    if telling is not None:
        import shutil

        shutil.copyfile(parse_dir / "frames" / frame_name(telling[0]) / "stages.png", stages_png)

    from mapper.evaluation.plan import evaluate_map, transform_plan
    from mapper.export.outputs import map_summary, write_map
    from mapper.config import write_resolved
    from mapper.session import map_sequence
    from mapper.viz.sheets import draw_map

    maps = {}
    for poses in ("gt", "odometry"):
        map_dir = prepare_out_dir(out / f"map_{poses}")
        t0 = time.perf_counter()
        progress = Progress(f"map ({poses} poses)")
        result = map_sequence(source, config, poses, progress=lambda done: progress(done, len(source)))
        write_map(result, map_dir)
        write_resolved(config, map_dir)
        (map_dir / "summary.json").write_text(json.dumps(map_summary(result, source, poses,
                                                                     time.perf_counter() - t0), indent=1) + "\n")
        scores_map = evaluate_map(map_dir, sequence_dir)
        (map_dir / "eval.json").write_text(json.dumps(scores_map, indent=1) + "\n")
        graph_scores = scores_map["graph"]
        aligned = transform_plan(json.loads((map_dir / "floorplan.json").read_text()),
                                 np.array(graph_scores["plan_alignment"]))
        estimate = result.world_from_camera[:, :3, 3] @ np.array(graph_scores["gt_from_estimate"])[:3, :3].T \
            + np.array(graph_scores["gt_from_estimate"])[:3, 3]
        picture = draw_map(plan, aligned, trajectory, estimate[:, :2])
        cv2.imwrite(str(out / f"map_{poses}.png"), cv2.cvtColor(picture, cv2.COLOR_RGB2BGR))
        maps[poses] = (map_dir, scores_map, len(result.keyframes))

    print(f"demo: read back {info['frames']} frames ({info['resolution'][0]}x{info['resolution'][1]}, "
          f"{info['duration_s']:.1f} s, ground truth for {info['ground_truth_frames']})")
    print(f"demo: building: {summary['rooms']} rooms, {summary['wall_faces']} wall faces, {summary['doors']} doors")
    print("demo: wrote")
    print(f"  {sequence_dir}/            TUM-format RGB-D sequence (rgb/, depth/, rgb.txt, depth.txt, groundtruth.txt, camera.json)")
    print(f"  {sequence_dir}/gt/         ground truth: building.json, labels/, layout_depth/, seen.json, spec.toml")
    print(f"  {frames_png}    frames with their ground truth")
    print(f"  {plan_png}      ground-truth floor plan and the camera's path")
    print(f"  {parse_dir}/frames/     {scores['frames']} parsed frames: parse.json, layout.png, layout_depth.png, stages.png")
    if telling is not None:
        print(f"  {stages_png}    the parser's stages on frame {telling[0]:06d}")
    print(f"demo: parser on {scores['frames']} frames: pixel accuracy {100 * scores['pixel_accuracy_mean']:.1f} %, "
          f"fully correct {scores['fully_correct']}, one wall wrong {scores['one_error']}, two or more "
          f"{scores['two_or_more']}; median {np.median(timings):.0f} ms per frame")
    for poses, (map_dir, scores_map, keyframes) in maps.items():
        print(f"  {map_dir}/    map with {'ground-truth' if poses == 'gt' else 'odometry'} poses: floorplan.json/.svg/.dxf, "
              f"trajectory.txt, summary.json, eval.json ({keyframes} keyframes); picture {out / f'map_{poses}.png'}")
    print(f"demo: {'map':22}{'ATE cm':>9}{'wall P':>9}{'wall R':>9}{'wall F1':>9}{'room IoU':>10}{'room F1':>9}")
    for poses, (_, scores_map, _) in maps.items():
        for label, title in (("graph", "graph"), ("odometry_only", "odometry alone")):
            r = scores_map[label]
            name = f"{'gt poses' if poses == 'gt' else 'odometry'}, {title}"
            print(f"demo: {name:22}{100 * r['ate_rmse_m']:9.1f}{r['wall_precision']:9.2f}{r['wall_recall']:9.2f}"
                  f"{r['wall_f1']:9.2f}{r['room_mean_iou']:10.2f}{r['room_f1']:9.2f}")
    print(f"demo: done in {time.perf_counter() - started:.0f} s")
    return 0


def _labels(sequence_dir: Path, index: int):
    import cv2

    return cv2.imread(str(sequence_dir / "gt" / "labels" / f"{index:06d}.png"), cv2.IMREAD_UNCHANGED)


def _telling_frames(sequence_dir: Path, count: int, wanted: int) -> list[int]:
    """One frame per stretch of the tour, the one whose layout shows the most walls and floor."""
    import numpy as np

    chosen = []
    for stretch in np.array_split(np.arange(count), wanted):
        best, best_score = int(stretch[0]), -1.0
        for index in stretch[:: max(1, len(stretch) // 12)]:
            labels = _labels(sequence_dir, int(index))
            values, counts = np.unique(labels, return_counts=True)
            share = counts / labels.size
            walls = int(np.sum((values >= 10) & (share > 0.03)))
            score = walls + 2.0 * float(share[values == 1].sum())
            if score > best_score:
                best, best_score = int(index), score
        chosen.append(best)
    return chosen
