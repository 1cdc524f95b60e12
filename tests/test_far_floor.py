"""Ours: the floor seen in colour beyond the sensor's range, and the far wall where it ends."""

import dataclasses

import numpy as np
import pytest

from frame_parser.config import ParserConfig, SensorConfig
from frame_parser.frame import CameraIntrinsics, RGBDFrame
from frame_parser.pipeline import parse_frame

END_WALL_M = 8.0  # the corridor's end wall, beyond the 4.5 m the sensor reads
SIDES_M = (-1.0, 1.2)
HEIGHT_M = 1.4


def _corridor(floor_rgb=(150, 95, 50), wall_rgb=(150, 150, 160), seed=0):
    """A camera 1.4 m above the floor of a corridor (walls x = -1 and x = 1.2, end wall y = 8),
    pitched down 12 deg, facing the end; depth only within 4.5 m (Manhattan frame x right, y
    forward, z up). Returns the frame, its true depth and the true label per pixel (1 floor,
    10 + k: side walls 0, 1; end wall 2)."""
    k = CameraIntrinsics(525.0, 525.0, 319.5, 239.5, 640, 480)
    t = np.radians(12.0)
    camera_from_manhattan = np.array([[1.0, 0.0, 0.0], [0.0, -np.sin(t), np.cos(t)],
                                      [0.0, -np.cos(t), -np.sin(t)]]).T
    x_n, y_n = k.normalized_grid()
    rays_m = np.stack([x_n, y_n, np.ones_like(x_n)], -1) @ camera_from_manhattan
    with np.errstate(divide="ignore", invalid="ignore"):
        hits = [np.where(rays_m[..., 0] < 0, SIDES_M[0] / rays_m[..., 0], np.inf),
                np.where(rays_m[..., 0] > 0, SIDES_M[1] / rays_m[..., 0], np.inf),
                np.where(rays_m[..., 1] > 0, END_WALL_M / rays_m[..., 1], np.inf),
                np.where(rays_m[..., 2] < 0, HEIGHT_M / -rays_m[..., 2], np.inf)]
    hits = np.stack(hits)
    which = np.argmin(hits, axis=0)
    depth = np.min(hits, axis=0)
    truth = np.where(which == 3, 1, 10 + which)
    rng = np.random.default_rng(seed)
    colours = np.array([wall_rgb, wall_rgb, (110, 125, 150), floor_rgb], float)
    rgb = colours[which] * (0.85 + 0.15 * rng.random(which.shape))[..., None]
    read = np.where(depth <= 4.5, depth, 0.0).astype(np.float32)
    frame = RGBDFrame(np.clip(rgb, 0, 255).astype(np.uint8), read, k)
    return frame, depth, truth


def test_a_wall_beyond_the_range_is_found_where_the_floor_seen_in_colour_ends():
    frame, depth, truth = _corridor()
    parse = parse_frame(frame, ParserConfig(), SensorConfig())
    far = [w for w in parse.walls.walls if w.far]
    assert len(far) == 1 and far[0].axis == 1 and far[0].backdrop  # unobserved: the mapper skips it
    assert far[0].position_m == pytest.approx(END_WALL_M, rel=0.04)
    mask = parse.far_floor.mask
    assert mask.sum() > 2000 and not (frame.depth_m[mask] > 0).any()  # only where nothing was read
    assert np.mean(truth[mask] == 1) > 0.97  # and it is floor
    # The end wall's pixels get the far wall, and the floor runs on to it.
    end = truth == 12
    assert np.mean(parse.layout_labels[end] == 10 + far[0].wall_id) > 0.9
    floor_beyond = (truth == 1) & (depth > 5.0)
    assert np.mean(parse.layout_labels[floor_beyond] == 1) > 0.9

    # Without it (the paper) the floor ends at the box around what was read.
    off = dataclasses.replace(ParserConfig(), far_floor=dataclasses.replace(ParserConfig().far_floor, enabled=False))
    paper = parse_frame(frame, off, SensorConfig())
    assert not any(w.far for w in paper.walls.walls) and not paper.far_floor.mask.any()
    assert np.mean(paper.layout_labels[floor_beyond] == 1) < 0.5


def test_a_floor_coloured_like_its_walls_gives_no_far_floor():
    frame, _, _ = _corridor(floor_rgb=(150, 150, 160))
    parse = parse_frame(frame, ParserConfig(), SensorConfig())
    assert not any(w.far for w in parse.walls.walls)


def test_a_run_ending_on_a_reading_is_not_a_far_floor_boundary():
    """Something read standing on the floor ends the run: no boundary point beyond the range there."""
    frame, depth, truth = _corridor()
    blocked = frame.depth_m.copy()
    beyond = (frame.depth_m == 0) & (truth == 12)
    blocked[beyond] = 4.0  # as if a read object filled the end of the corridor
    parse = parse_frame(dataclasses.replace(frame, depth_m=blocked), ParserConfig(), SensorConfig())
    assert not any(w.far for w in parse.walls.walls)
