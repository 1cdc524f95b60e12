"""Accuracy floors of the per-frame parser on a small fixed synthetic set.

Regression guards, not targets: the floors sit just under what the parser
reaches today (benchmarks/parse_accuracy.py measures the targets on held-out
buildings). Everything is seeded, so the figures are exact for a given commit.
"""

import dataclasses
from pathlib import Path

import pytest

from frame_parser.output import write_parse
from frame_parser.pipeline import parse_frame
from mapper.config import Config, SimulationConfig
from mapper.evaluation.frames import evaluate_frames
from mapper.sources import frame_name, open_source
from mapper.sources.synthetic.source import SyntheticSource, parse_synthetic
from mapper.sources.synthetic.writer import write_simulation

SPECS = Path(__file__).resolve().parents[1] / "datasets" / "synthetic"
# (spec, views): measured at this commit (mean pixel accuracy, fully correct of 8)
FLOORS = {
    # reached 0.908, 4 at 7ca5578: the scan-line triangle fill lost one view of these 8 (0.910, 5 before;
    # on the 400 views of benchmarks/parse_accuracy.py it gained: 201-205 58 -> 60 fully correct). Before:
    # this set's one tall cabinet at a corner became a wall once a seen break got cheaper,
    # layout.observed_break_weight; 0.933, 6 at 9e82382, 0.903, 5 before 3325aa1
    # reached 0.919, 4 with blind walls (walls.blind_border_px; 0.917, 4 without), after a wall seen in
    # front of another counted more than clutter (layout.wall_front_weight 0.6; 0.909, 4 at 0.3)
    # reached 0.940, 4 with the far floor (parser.far_floor; 0.919, 4 without); 0.945, 5 with what ends
    # the far floor counted too and walls.free_top_of_read; 0.959, 5 with segments ending at their
    # points, not their bins' edges, once the walls are chosen (walls.segment_end_percentile; 0.970, 6
    # when the furniture rule saw the tighter ends too, which cost other sets' cabinets); 0.970, 6 once
    # the corner tests took a face's ends at its points (walls.protrusion_corner_at_points, 57313ff);
    # 0.973, 6 with the far floor's faces (cf5788a; 0.968, 5 before a wall whose points mostly lose
    # their faces kept none: desk legs beyond the range took the far wall of view 4)
    "office_corridor.toml": (0.965, 6),
    # reached 0.967, 5 (0.964, 5 at wall_front_weight 0.3; 0.966, 5 before 7ca5578; 0.970, 6 at 9e82382)
    # reached 0.975, 6 with the far floor (0.967, 5 without); 0.978, 5 with what ends the far floor
    # counted too and walls.free_top_of_read (the sixth view lost to the first); 0.987, 6 with
    # segments ending at their points (walls.segment_end_percentile); 0.985, 6 with the far floor's faces
    "two_rooms.toml": (0.98, 6),
}


@pytest.mark.parametrize("spec_name", sorted(FLOORS))
def test_layout_accuracy_floor(tmp_path, spec_name):
    spec, seed = parse_synthetic(str(SPECS / spec_name))
    config = dataclasses.replace(Config(), simulation=dataclasses.replace(SimulationConfig(), frames=8,
                                                                          views="random"))
    write_simulation(SyntheticSource(spec, config, seed, spec_name), tmp_path / "sim")
    for frame in open_source(tmp_path / "sim"):
        write_parse(parse_frame(frame, config.parser, config.sensor), tmp_path / "parse" / "frames" / frame_name(frame.index))
    summary = evaluate_frames(tmp_path / "parse", tmp_path / "sim")["summary"]
    accuracy_floor, fully_correct_floor = FLOORS[spec_name]
    assert summary["frames"] == 8
    assert summary["pixel_accuracy_mean"] >= accuracy_floor
    assert summary["fully_correct"] >= fully_correct_floor


def test_the_error_list_names_every_wall_the_count_calls_wrong(tmp_path):
    # benchmarks/parse_errors.py: one line per wrong wall; as many as eval-frames counts, view by view.
    import importlib.util

    spec_path = Path(__file__).resolve().parents[1] / "benchmarks" / "parse_errors.py"
    module_spec = importlib.util.spec_from_file_location("parse_errors", spec_path)
    parse_errors = importlib.util.module_from_spec(module_spec)
    module_spec.loader.exec_module(parse_errors)
    spec, seed = parse_synthetic(str(SPECS / "office_corridor.toml"))
    config = dataclasses.replace(Config(), simulation=dataclasses.replace(SimulationConfig(), frames=8,
                                                                          views="random"))
    write_simulation(SyntheticSource(spec, config, seed, "office_corridor"), tmp_path / "sim_1")
    for frame in open_source(tmp_path / "sim_1"):
        write_parse(parse_frame(frame, config.parser, config.sensor),
                    tmp_path / "parse_1" / "frames" / frame_name(frame.index))
    frames = evaluate_frames(tmp_path / "parse_1", tmp_path / "sim_1")["frames"]
    listed = parse_errors.wrong_walls(tmp_path / "sim_1", tmp_path / "parse_1")
    assert sum(f["wall_errors"] for f in frames) > 0  # the set has wrong walls to list
    for f in frames:
        assert sum(1 for w in listed if w["view"] == f["index"]) == f["wall_errors"]
    assert all(w["right"] < 0.8 and w["cover"] >= 0.02 and w["kind"] != "?" for w in listed)
