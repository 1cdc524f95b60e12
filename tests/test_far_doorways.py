"""Ours: a doorway in a wall beyond the sensor's range, the next room seen through it."""

import dataclasses

import numpy as np

from frame_parser.config import ParserConfig, SensorConfig
from frame_parser.frame import RGBDFrame
from frame_parser.pipeline import parse_frame
from tests.test_far_floor import HEIGHT_M, _rays

NEAR_M, FAR_M, NEXT_M = 2.5, 5.0, 7.5  # the wall in range, the wall beyond it, the next room's back wall
COLOURS = {"floor": (150, 95, 50), "floor_b": (90, 95, 110), "floor_c": (70, 120, 80), "near": (150, 150, 160),
           "far": (175, 155, 130), "next": (120, 140, 175), "sides": (140, 140, 150), "panel": (120, 40, 40),
           "underside": (115, 100, 85)}


def _through(far_door=True, panel=False, next_rgb=COLOURS["next"], seed=0, far_m=FAR_M, next_floor_rgb=None,
             jambs_rgb=None, door_x_m=(-0.5, 0.5)):
    """Two doorways in a row: the camera of :func:`tests.test_far_floor._rays` faces a wall y =
    2.5 m (read) with a doorway 1.6 m wide; through it, a room's floor up to its back wall y = 5 m,
    beyond the 4.5 m the sensor reads. With ``far_door`` that wall has a doorway (x -0.5 to 0.5 m,
    2 m high, its lintel 0.1 m deep) onto a third room: another floor, its back wall y = 7.5 m in
    ``next_rgb``. ``panel``: no doorway, a dark panel 1 m wide and 0.7 m high on the wall there
    instead (a low cabinet's front). ``far_m``, ``next_floor_rgb``: that wall's y instead, the
    third room's floor's colour instead. ``jambs_rgb``: the far doorway framed, 6 cm each side, in
    this colour. ``door_x_m``: the far doorway's sides instead. Returns the frame and the true label per pixel (1 floor, 10
    the near wall, 11 the wall beyond the range, 12 the next room's back wall, 13 side walls, 2
    the far doorway's lintel seen from below)."""
    k, rays_m = _rays()
    rx, ry, rz = rays_m[..., 0], rays_m[..., 1], rays_m[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        floor_t = np.where(rz < 0, HEIGHT_M / -rz, np.inf)

        def plane_y(y):
            return np.where(ry > 0, y / ry, np.inf)

        def sides(x):
            return np.where(rx != 0, np.where(rx < 0, -x, x) / rx, np.inf)

    def door(t, x0, x1, top):
        return (t * rx > x0) & (t * rx < x1) & (t * rz + HEIGHT_M < top)

    depth = np.full(rx.shape, np.inf)
    label = np.zeros(rx.shape, np.int64)
    colour = np.zeros(rx.shape + (3,))

    def put(mask, t, code, rgb):
        mask = mask & (label == 0)
        depth[mask], label[mask], colour[mask] = t[mask], code, rgb

    # Room by room: the first room, through the near doorway the second, through the far one the third.
    rooms = [(0.0, NEAR_M, 1.6, "floor", 10, "near", lambda t: door(t, -0.8, 0.8, 2.1)),
             (NEAR_M, far_m, 2.5, "floor_b", 11, "far",
              (lambda t: door(t, *door_x_m, 2.0)) if far_door else (lambda t: np.zeros(t.shape, bool))),
             (far_m, NEXT_M, 3.0, "floor_c", 12, "next", lambda t: np.zeros(t.shape, bool))]
    for y0, y1, half_width, floor, code, wall, opening in rooms:
        in_room = label == 0
        side_t = sides(half_width)
        on_floor = in_room & (floor_t * ry >= y0) & (floor_t * ry < y1) & (floor_t <= side_t)
        put(on_floor, floor_t, 1, next_floor_rgb if code == 12 and next_floor_rgb is not None else COLOURS[floor])
        put(in_room & (side_t * ry >= y0) & (side_t * ry < y1), side_t, 13, COLOURS["sides"])
        wall_t = plane_y(y1)
        if panel and code == 11:
            put(in_room & door(wall_t, *door_x_m, 0.7), wall_t, 11, COLOURS["panel"])
        if code == 11 and far_door:  # the lintel's underside, 0.1 m deep, in shade (not scored)
            back_t = plane_y(y1 + 0.1)
            put(in_room & opening(wall_t) & (back_t * rz + HEIGHT_M > 2.0), wall_t, 2, COLOURS["underside"])
        if code == 11 and far_door and jambs_rgb is not None:
            x0, x1 = door_x_m
            put(in_room & (door(wall_t, x0 - 0.06, x0, 2.0) | door(wall_t, x1, x1 + 0.06, 2.0)), wall_t, 11, jambs_rgb)
        put(in_room & ~opening(wall_t), wall_t, code, next_rgb if code == 12 else COLOURS[wall])
    rng = np.random.default_rng(seed)
    rgb = colour * (0.85 + 0.15 * rng.random(label.shape))[..., None]
    read = np.where(depth <= 4.5, depth, 0.0).astype(np.float32)
    return RGBDFrame(np.clip(rgb, 0, 255).astype(np.uint8), read, k), label


def _share(parse, truth_mask, position_m):
    """The share of ``truth_mask`` labelled with a wall ``position_m`` from the camera (within 7 %;
    the parse's Manhattan axes are its own), and whether there is one."""
    walls = [w for w in parse.walls.walls if abs(abs(w.position_m) - position_m) < 0.07 * position_m]
    if not walls:
        return 0.0, False
    return float(np.isin(parse.layout_labels[truth_mask], [10 + w.wall_id for w in walls]).mean()), True


def _off(config):
    return dataclasses.replace(config, far_floor=dataclasses.replace(config.far_floor, far_openings=False))


def test_the_next_rooms_wall_is_found_through_a_doorway_in_a_wall_beyond_the_range():
    frame, truth = _through()
    config = ParserConfig()
    parse = parse_frame(frame, config, SensorConfig())
    assert any(w.far and abs(abs(w.position_m) - NEXT_M) < 0.07 * NEXT_M for w in parse.walls.walls)
    share, found = _share(parse, truth == 12, NEXT_M)
    assert found and share > 0.8
    # The wall with the doorway keeps its pixels beside the doorway and over its lintel: without
    # the lintel the next room's wall takes the doorway's columns up to the ceiling.
    share, _ = _share(parse, truth == 11, FAR_M)
    assert share > 0.95 and parse.far_floor.lintels is not None
    no_lintel = dataclasses.replace(config, far_floor=dataclasses.replace(config.far_floor,
                                                                          far_opening_lintel_m=(0.0, 0.0)))
    assert _share(parse_frame(frame, no_lintel, SensorConfig()), truth == 11, FAR_M)[0] < share - 0.05

    # Without it the wall beyond the range stands across its doorway.
    before = parse_frame(frame, _off(config), SensorConfig())
    assert not _share(before, truth == 12, NEXT_M)[1]
    assert _share(before, truth == 12, FAR_M)[0] > 0.8


def test_the_next_rooms_wall_shows_through_a_narrow_doorway_beyond_the_range():
    # A 0.7 m doorway: found, but two breaks at the discontinuity penalty each cost the layout
    # more than the next room's wall saves in so few columns -- unless the doorway's sides are
    # seen ends of the wall's lower part.
    frame, truth = _through(door_x_m=(-0.35, 0.35))
    config = ParserConfig()
    parse = parse_frame(frame, config, SensorConfig())
    far = [w for w in parse.walls.walls if w.far and abs(abs(w.position_m) - FAR_M) < 0.07 * FAR_M]
    assert far and any(len(w.low_segments_m) == 2 for w in far)  # the wall's foot either side of the doorway
    assert _share(parse, truth == 12, NEXT_M)[0] > 0.9
    assert _share(parse, truth == 11, FAR_M)[0] > 0.95
    sideless = dataclasses.replace(config, far_floor=dataclasses.replace(config.far_floor, far_opening_sides=False))
    before = parse_frame(frame, sideless, SensorConfig())
    assert before.far_floor.lintels is not None  # found all the same
    assert _share(before, truth == 12, NEXT_M)[0] < 0.1


def test_the_next_room_of_the_walls_colour_is_seen_under_the_lintel():
    # The next room's wall painted like the wall with the doorway: above the floor's end the
    # doorway differs from the wall beside it, higher up not, but the lintel shows.
    frame, truth = _through(next_rgb=COLOURS["far"])
    config = ParserConfig()
    parse = parse_frame(frame, config, SensorConfig())
    share, found = _share(parse, truth == 12, NEXT_M)
    assert found and share > 0.8
    no_lintel = dataclasses.replace(config, far_floor=dataclasses.replace(config.far_floor,
                                                                          far_opening_lintel_m=(0.0, 0.0)))
    assert not _share(parse_frame(frame, no_lintel, SensorConfig()), truth == 12, NEXT_M)[1]


def test_a_panel_before_a_wall_beyond_the_range_is_no_doorway():
    # A low cabinet's front against the wall differs from the wall's foot beside it as a
    # doorway's next room would; the wall shows over it, and no lintel does.
    frame, truth = _through(far_door=False, panel=True)
    config = ParserConfig()
    parse = parse_frame(frame, config, SensorConfig())
    assert not any(w.far and abs(w.position_m) > FAR_M * 1.1 for w in parse.walls.walls)
    assert _share(parse, truth == 11, FAR_M)[0] > 0.8
    assert parse.far_floor.lintels is None

    # Without the test over it, the panel's top is taken for the next room's floor's end.
    blind = dataclasses.replace(config, far_floor=dataclasses.replace(
        config.far_floor, far_opening_high_m=(0.0, 0.0)))
    assert any(w.far and abs(w.position_m) > FAR_M * 1.1 for w in parse_frame(frame, blind, SensorConfig()).walls.walls)


def test_the_next_rooms_wall_is_found_on_a_floor_of_its_colour():
    # The third room's floor a shade off its wall's colour: the run over it climbs the wall (the
    # noise spans both), but along the wall's foot line the mean colour steps.
    floor_c = (112, 132, 165)
    frame, truth = _through(next_floor_rgb=floor_c)
    config = ParserConfig()
    parse = parse_frame(frame, config, SensorConfig())
    share, found = _share(parse, truth == 12, NEXT_M)
    assert found and share > 0.8
    no_foot = dataclasses.replace(config, far_floor=dataclasses.replace(config.far_floor, far_opening_foot=False))
    assert not _share(parse_frame(frame, no_foot, SensorConfig()), truth == 12, NEXT_M)[1]


def test_a_doorway_is_found_in_a_wall_whose_foot_the_sensor_does_not_reach():
    # The wall with the doorway 4.45 m on: read from 0.7 m up (the camera looks down), its
    # foot and the threshold 4.6 m away, past the sensor's reach but short of a far wall's.
    far_m = 4.45
    frame, truth = _through(far_m=far_m)
    config = ParserConfig()
    parse = parse_frame(frame, config, SensorConfig())
    assert any(not w.far and abs(abs(w.position_m) - far_m) < 0.07 * far_m for w in parse.walls.walls)
    share, found = _share(parse, truth == 12, NEXT_M)
    assert found and share > 0.8
    no_edge = dataclasses.replace(config, far_floor=dataclasses.replace(config.far_floor, far_opening_edge=False))
    assert not _share(parse_frame(frame, no_edge, SensorConfig()), truth == 12, NEXT_M)[1]


def test_the_next_rooms_floor_as_pale_as_the_wall_is_seen_under_the_lintel():
    # The third room's floor a shade off the wall with the doorway: low down the doorway looks
    # like the wall beside it, higher up the next room's wall does not, under the lintel.
    frame, truth = _through(next_floor_rgb=(170, 152, 128), jambs_rgb=(90, 60, 40))
    config = ParserConfig()
    parse = parse_frame(frame, config, SensorConfig())
    share, found = _share(parse, truth == 12, NEXT_M)
    assert found and share > 0.8
    low_only = dataclasses.replace(config, far_floor=dataclasses.replace(config.far_floor,
                                                                         far_opening_lintel_either=False))
    assert not _share(parse_frame(frame, low_only, SensorConfig()), truth == 12, NEXT_M)[1]
