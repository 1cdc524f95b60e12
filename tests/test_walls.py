"""Sec. II-D, walls and wall segments: our rules over which planes are walls."""

import dataclasses

import numpy as np

from frame_parser.config import ParserConfig, SensorConfig
from frame_parser.frame import RGBDFrame
from frame_parser.pipeline import parse_frame
from tests.test_far_floor import HEIGHT_M, _rays


def _cabinet_before_wall(cabinet_top_m=1.6):
    """The camera of :func:`_rays` facing a wall 3 m off (side walls x = -2, 2) with a cabinet's
    front 2.5 m off across the whole view, ``cabinet_top_m`` tall."""
    k, rays_m = _rays()  # pitched down 12 deg: the image's top meets the wall 2.06 m up
    with np.errstate(divide="ignore", invalid="ignore"):
        to_floor = np.where(rays_m[..., 2] < 0, HEIGHT_M / -rays_m[..., 2], np.inf)
        to_cabinet = 2.5 / rays_m[..., 1]
        cabinet = (to_cabinet * rays_m[..., 2] + HEIGHT_M < cabinet_top_m) & (to_cabinet < to_floor)
        to_wall = 3.0 / rays_m[..., 1]
        sides = [np.where(rays_m[..., 0] < 0, -2.0 / rays_m[..., 0], np.inf),
                 np.where(rays_m[..., 0] > 0, 2.0 / rays_m[..., 0], np.inf)]
    depth = np.minimum.reduce([np.where(cabinet, to_cabinet, np.inf), to_wall, to_floor, *sides])
    which = np.select([depth == to_floor, cabinet & (depth == to_cabinet), depth == to_wall], [0, 1, 2], 3)
    colours = np.array([(150, 95, 50), (110, 80, 60), (150, 150, 160), (120, 140, 150)], float)
    rgb = colours[which] * (0.9 + 0.1 * np.random.default_rng(5).random(which.shape))[..., None]
    return RGBDFrame(rgb.astype(np.uint8), depth.astype(np.float32), k)


def test_a_wall_seen_only_over_a_tall_cabinet_is_a_wall():
    """The cabinet hides the wall up to 1.64 m; from there to the image's top 0.42 m of it shows."""
    frame = _cabinet_before_wall()
    config = ParserConfig()

    def back_walls(c):
        parse = parse_frame(frame, c, SensorConfig())
        return [w for w in parse.walls.walls if not w.backdrop and abs(abs(w.position_m) - 3.0) < 0.1]

    assert len(back_walls(config)) == 1
    off = dataclasses.replace(config, walls=dataclasses.replace(config.walls, over_clutter_share=0.0))
    assert back_walls(off) == []
