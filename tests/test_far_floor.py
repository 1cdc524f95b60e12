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


def _rays():
    """The camera of :func:`_corridor`: its intrinsics and (H, W, 3) pixel rays, Manhattan frame."""
    k = CameraIntrinsics(525.0, 525.0, 319.5, 239.5, 640, 480)
    t = np.radians(12.0)
    camera_from_manhattan = np.array([[1.0, 0.0, 0.0], [0.0, -np.sin(t), np.cos(t)],
                                      [0.0, -np.cos(t), -np.sin(t)]]).T
    x_n, y_n = k.normalized_grid()
    return k, np.stack([x_n, y_n, np.ones_like(x_n)], -1) @ camera_from_manhattan


def _corridor(floor_rgb=(150, 95, 50), wall_rgb=(150, 150, 160), seed=0, doorway_m=None, sides_m=SIDES_M):
    """A camera 1.4 m above the floor of a corridor (walls x = -1 and x = 1.2, end wall y = 8),
    pitched down 12 deg, facing the end; depth only within 4.5 m (Manhattan frame x right, y
    forward, z up). ``sides_m``: the side walls' x instead. ``doorway_m`` (y0, y1): an opening
    in the right wall there, a room's wall x = 2.4 seen through it. Returns the frame, its true depth and the true label per pixel (1
    floor, 10 + k: side walls 0, 1; end wall 2; the room's wall 4)."""
    k, rays_m = _rays()
    with np.errstate(divide="ignore", invalid="ignore"):
        hits = [np.where(rays_m[..., 0] < 0, sides_m[0] / rays_m[..., 0], np.inf),
                np.where(rays_m[..., 0] > 0, sides_m[1] / rays_m[..., 0], np.inf),
                np.where(rays_m[..., 1] > 0, END_WALL_M / rays_m[..., 1], np.inf),
                np.where(rays_m[..., 2] < 0, HEIGHT_M / -rays_m[..., 2], np.inf),
                np.full(rays_m.shape[:2], np.inf)]
    if doorway_m is not None:
        with np.errstate(divide="ignore", invalid="ignore"):
            through = (hits[1] * rays_m[..., 1] > doorway_m[0]) & (hits[1] * rays_m[..., 1] < doorway_m[1])
            through &= hits[1] * rays_m[..., 2] > -HEIGHT_M
            hits[4] = np.where(through, 2.4 / rays_m[..., 0], np.inf)
            hits[1] = np.where(through, np.inf, hits[1])
    hits = np.stack(hits)
    which = np.argmin(hits, axis=0)
    depth = np.min(hits, axis=0)
    truth = np.where(which == 3, 1, 10 + which)
    rng = np.random.default_rng(seed)
    colours = np.array([wall_rgb, wall_rgb, (110, 125, 150), floor_rgb, wall_rgb], float)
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


def _boards_corridor(strip_m=None):
    """:func:`_corridor` with boards on its floor from 3.9 m on, read up to the range's end, and
    a wooden dado low on the left wall near the camera; ``strip_m`` (near, far): a strip of
    depths kept in the near floor's colour. Returns the frame and the true labels."""
    frame, depth, truth = _corridor(floor_rgb=(110, 110, 125))
    k, rays_m = _rays()
    with np.errstate(invalid="ignore"):
        y_m = depth * rays_m[..., 1]
        z_m = depth * rays_m[..., 2] + HEIGHT_M
    rng = np.random.default_rng(7)
    boards = (0.85 + 0.15 * rng.random(truth.shape))[..., None] * np.array([150, 95, 50])
    rgb = frame.rgb.copy()
    paint = (truth == 1) & (y_m > 3.9)
    if strip_m is not None:
        paint &= ~((depth > strip_m[0]) & (depth < strip_m[1]))
    paint |= (truth == 10) & (z_m < 0.9) & (depth < 3.0)
    rgb[paint] = boards[paint].astype(np.uint8)
    return RGBDFrame(rgb, frame.depth_m, k), truth


def _finds_the_end_wall(parse, truth) -> bool:
    """Whether a far wall stands at the corridor's end and the end wall's pixels get one wall."""
    far = [w for w in parse.walls.walls if w.far and w.axis == 1]
    end = truth == 12
    return bool(far and min(abs(abs(w.position_m) - END_WALL_M) for w in far) < 0.04 * END_WALL_M
                and np.mean(parse.layout_labels[end] == np.bincount(parse.layout_labels[end]).argmax()) > 0.8)


def test_a_floor_read_to_the_ranges_end_goes_on_in_its_own_colour():
    # From 3.9 m on the corridor's floor is boards, read up to the range's end; the floor's colour
    # model, from all its far readings, hardly knows them, and a wooden dado on the left wall
    # makes their colour something that is not floor. Their run stopped at their last reading.
    frame, truth = _boards_corridor()
    config = ParserConfig()
    assert _finds_the_end_wall(parse_frame(frame, config, SensorConfig()), truth)
    off = dataclasses.replace(config, far_floor=dataclasses.replace(config.far_floor, local_floor_rows=0))
    before = parse_frame(frame, off, SensorConfig())
    assert not any(w.far and w.axis == 1 and abs(abs(w.position_m) - END_WALL_M) < 0.5 for w in before.walls.walls)


def test_a_floor_whose_run_stops_a_few_rows_past_its_last_reading_goes_on_in_its_own_colour():
    # As above, but right past the range's end a strip of the near floor's colour (a grout line,
    # a tile of another shade): the boards' run goes a few rows over it before it stops.
    frame, truth = _boards_corridor(strip_m=(4.5, 4.62))
    config = ParserConfig()
    assert _finds_the_end_wall(parse_frame(frame, config, SensorConfig()), truth)
    # Counted as a run over the floor, those few rows kept the local model from being tried.
    short = dataclasses.replace(config, far_floor=dataclasses.replace(config.far_floor, local_floor_run_px=3))
    before = parse_frame(frame, short, SensorConfig())
    assert not any(w.far and w.axis == 1 and abs(abs(w.position_m) - END_WALL_M) < 0.5 for w in before.walls.walls)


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


def test_a_wall_the_sensor_missed_in_range_is_found_where_the_floor_readings_end():
    """A side wall beside the camera that reads nothing (met at a grazing angle, or too dark to
    return): the floor's readings end on it, within the sensor's range."""
    sides_m = (-1.0, 0.35)
    frame, depth, truth = _corridor(doorway_m=(3.4, 4.2), sides_m=sides_m)  # through it, a wall at x = 2.4
    _, rays_m = _rays()
    grazing = np.abs(rays_m[..., 0]) / np.linalg.norm(rays_m, axis=-1) < np.cos(np.radians(78.0))
    right = truth == 11
    missed = np.where(right, 0.0, frame.depth_m).astype(np.float32)
    frame = dataclasses.replace(frame, depth_m=missed)
    parse = parse_frame(frame, ParserConfig(), SensorConfig())
    side = [w for w in parse.walls.walls if w.far and w.axis == 0]
    assert len(side) == 1 and side[0].backdrop  # unobserved: the mapper skips it
    assert side[0].position_m == pytest.approx(sides_m[1], abs=0.05)
    assert parse.far_floor.unread.sum() >= 12
    # Its segment runs along the unread stretch in range (from the image's bottom, y = 1.9 m, on).
    y_in_range = (depth * rays_m[..., 1])[right & grazing & (depth < 4.0)]
    first = side[0].segments_m[0]
    assert first[0] == pytest.approx(1.9, abs=0.1) and first[1] > np.percentile(y_in_range, 50)

    off = dataclasses.replace(ParserConfig(), far_floor=dataclasses.replace(ParserConfig().far_floor,
                                                                            unread_walls=False))
    before = parse_frame(frame, off, SensorConfig())
    # Beyond the range only: the side wall's far part, where the floor seen in colour ends on it.
    assert all(s0 > 4.5 for w in before.walls.walls if w.far and w.axis == 0 for s0, _ in w.segments_m)


def _doorway_room(near_m=4.1, back_m=7.0, door_x_m=(-0.5, 0.4), door_height_m=2.0, next_floor_read=0.0,
                  shade_m=None):
    """The camera of :func:`_corridor` facing a wall y = ``near_m`` (sides x = -1.6 and 1.6) with a
    doorway ``door_x_m`` wide and ``door_height_m`` high; through it, the next room: a floor of
    another colour, its back wall y = ``back_m`` beyond the range, its sides x = -3 and 3.
    Depth only within 4.5 m, and none from the next room's floor (a dark carpet: none of it is
    read, so its colour is nowhere among the floor's readings; ``next_floor_read``: this share of
    it within the range is read, on the floor's plane like the rest; ``shade_m`` (y0, y1): the next
    room's floor is boards of a brown, a darker shade between these, m). Returns the frame and the true
    label per pixel (1 floor, 10: the near wall, 11: the back wall, 12: other walls)."""
    k, rays_m = _rays()
    with np.errstate(divide="ignore", invalid="ignore"):
        floor_t = np.where(rays_m[..., 2] < 0, HEIGHT_M / -rays_m[..., 2], np.inf)
        near_t = np.where(rays_m[..., 1] > 0, near_m / rays_m[..., 1], np.inf)
        side_t = np.where(rays_m[..., 0] != 0, np.where(rays_m[..., 0] < 0, -1.6, 1.6) / rays_m[..., 0], np.inf)
        back_t = np.where(rays_m[..., 1] > 0, back_m / rays_m[..., 1], np.inf)
        room_side_t = np.where(rays_m[..., 0] != 0, np.where(rays_m[..., 0] < 0, -3.0, 3.0) / rays_m[..., 0], np.inf)
    x_at_near, z_at_near = near_t * rays_m[..., 0], near_t * rays_m[..., 2] + HEIGHT_M
    in_door = (x_at_near > door_x_m[0]) & (x_at_near < door_x_m[1]) & (z_at_near < door_height_m)
    first = np.minimum(np.minimum(floor_t, side_t), near_t)
    floor_first = floor_t <= np.minimum(side_t, near_t)
    through = in_door & (near_t < np.minimum(floor_t, side_t))
    beyond = np.stack([floor_t, back_t, room_side_t])
    beyond_which = np.argmin(beyond, axis=0)  # 0 floor, 1 back wall, 2 the room's sides
    depth = np.where(through, np.min(beyond, axis=0), first)
    truth = np.where(floor_first, 1, np.where(side_t < near_t, 12, 10))
    truth = np.where(through, np.array([1, 11, 12])[beyond_which], truth)
    rng = np.random.default_rng(3)
    rgb = np.where((truth == 1)[..., None], np.array([150, 95, 50], float), np.array([150, 150, 160], float))
    rgb = np.where(((truth == 1) & through)[..., None], np.array([90, 95, 110], float), rgb)  # the next room's floor
    if shade_m is not None:
        with np.errstate(invalid="ignore"):
            y_m = floor_t * rays_m[..., 1]
        rgb = np.where(((truth == 1) & through)[..., None], np.array([100, 80, 60], float), rgb)
        darker = (truth == 1) & through & (y_m > shade_m[0]) & (y_m < shade_m[1])
        rgb = np.where(darker[..., None], np.array([50, 40, 28], float), rgb)
    rgb = np.where((truth == 11)[..., None], np.array([60, 70, 90], float), rgb)
    rgb = rgb * (0.85 + 0.15 * rng.random(truth.shape))[..., None]
    next_floor = (truth == 1) & through & (rng.random(truth.shape) >= next_floor_read)
    read = np.where((depth <= 4.5) & ~next_floor, depth, 0.0).astype(np.float32)
    return RGBDFrame(np.clip(rgb, 0, 255).astype(np.uint8), read, k), truth


def test_the_next_rooms_wall_is_found_through_a_doorway_over_its_own_floor():
    frame, truth = _doorway_room()
    parse = parse_frame(frame, ParserConfig(), SensorConfig())
    far = [w for w in parse.walls.walls if w.far]
    assert far and min(abs(abs(w.position_m) - 7.0) for w in far) < 0.07 * 7.0
    openings = parse.far_floor.openings
    assert openings is not None and np.mean(openings[truth == 11] > 0) > 0.8  # the doorway is seen through
    assert not (openings > 0)[truth == 10].any() or np.mean((openings > 0)[truth == 10]) < 0.01
    back = truth == 11
    labels = parse.layout_labels
    back_wall = np.bincount(labels[back]).argmax()
    assert back_wall >= 10 and parse.walls.walls[back_wall - 10].far and np.mean(labels[back] == back_wall) > 0.8

    # Without it the doorway shows the near wall (its floor is no colour the near floor has).
    config = ParserConfig()
    off = dataclasses.replace(config, far_floor=dataclasses.replace(config.far_floor, through_openings=False))
    before = parse_frame(frame, off, SensorConfig())
    assert before.far_floor.openings is None
    assert not any(w.far and abs(abs(w.position_m) - 7.0) < 0.5 for w in before.walls.walls)
    assert np.mean(before.layout_labels[back] == 10) > 0.8


def _sees_the_next_rooms_back_wall(parse, truth):
    """The next room's back wall of :func:`_doorway_room` (7 m) is a far wall, labelling its pixels."""
    assert any(w.far and abs(abs(w.position_m) - 7.0) < 0.07 * 7.0 for w in parse.walls.walls)
    back = truth == 11
    back_wall = np.bincount(parse.layout_labels[back]).argmax()
    assert back_wall >= 10 and parse.walls.walls[back_wall - 10].far
    assert np.mean(parse.layout_labels[back] == back_wall) > 0.8


def test_a_doorway_is_seen_where_the_wall_is_read_beside_it_and_not_in_it():
    # The near wall at 4.2 m, read as the sensor's dropout ramp (4-4.5 m) would read it: its foot,
    # farthest from the pitched camera, a fifth of the time. There the dropout model cannot tell
    # a doorway's unread pixels from the wall's (their chance is below opening_read_chance); the
    # wall read up to 1.5 m beside the doorway and never in it can.
    frame, truth = _doorway_room(near_m=4.2)
    rng = np.random.default_rng(5)
    depth = frame.depth_m.copy()
    chance = np.clip((4.5 - depth) / 0.5, 0.0, 1.0)
    depth[(truth == 10) & (rng.random(depth.shape) > chance)] = 0.0
    frame = RGBDFrame(frame.rgb, depth, frame.intrinsics)
    near = truth == 10
    assert 0.2 < (depth[near] > 0).mean() < 0.8
    config = ParserConfig()
    parse = parse_frame(frame, config, SensorConfig())
    _sees_the_next_rooms_back_wall(parse, truth)
    openings = parse.far_floor.openings
    assert openings is not None and np.mean((openings > 0)[near]) < 0.01  # the wall beside it is no opening

    off = dataclasses.replace(config, far_floor=dataclasses.replace(config.far_floor, opening_side_px=0))
    before = parse_frame(frame, off, SensorConfig())
    assert not any(w.far and abs(abs(w.position_m) - 7.0) < 0.5 for w in before.walls.walls)


def test_a_doorway_is_seen_from_the_floors_last_reading_when_the_next_rooms_floor_was_read_too():
    # A third of the next room's floor within the range is read, on the floor's plane: its colour
    # joins the floor's colour model, and the run of floor-like pixels goes on over it and ends
    # part-way, on no wall. The floor's topmost reading, just past the threshold, is on the wall.
    frame, truth = _doorway_room(near_m=4.0, next_floor_read=0.3)
    config = ParserConfig()
    parse = parse_frame(frame, config, SensorConfig())
    _sees_the_next_rooms_back_wall(parse, truth)

    # (The next room's floor read to the range's end, going on in its own colour, finds that wall too.)
    off = dataclasses.replace(config, far_floor=dataclasses.replace(config.far_floor, opening_at_reading=False,
                                                                    local_floor_rows=0))
    before = parse_frame(frame, off, SensorConfig())
    assert not any(w.far and abs(abs(w.position_m) - 7.0) < 0.5 for w in before.walls.walls)


def test_a_doorway_is_seen_where_the_wall_past_the_range_is_read_either_side_of_it():
    # The near wall at 4.6 m: the pitched camera reads only its upper part (depth under 4.5 m
    # from 1.4 m up), never its foot, so the dropout model gives the doorway's foot no chance
    # of a reading to miss. The wall is read either side of a gap a doorway wide, though, and
    # what shows above the floor's end in the gap is no colour of the wall's foot beside it.
    frame, truth = _doorway_room(near_m=4.6, door_height_m=2.6)
    assert not (frame.depth_m[truth == 10] > 0).all() and (frame.depth_m[truth == 10] > 0).any()
    config = ParserConfig()
    parse = parse_frame(frame, config, SensorConfig())
    _sees_the_next_rooms_back_wall(parse, truth)
    near = [w for w in parse.walls.observed if w.axis == 1 and abs(abs(w.position_m) - 4.6) < 0.2]
    assert near and len(near[0].segments_m) == 2  # read either side of the doorway

    # Without it the wall stands across the doorway -- unless its colour alone tells the doorway
    # (``far_openings``, :mod:`tests.test_far_doorways`: the wall's foot is past the range).
    off = dataclasses.replace(config, far_floor=dataclasses.replace(config.far_floor, opening_flanked_m=(0.0, 0.0),
                                                                    far_openings=False))
    before = parse_frame(frame, off, SensorConfig())
    assert not any(w.far and abs(abs(w.position_m) - 7.0) < 0.5 for w in before.walls.walls)
    by_colour = dataclasses.replace(off, far_floor=dataclasses.replace(off.far_floor, far_openings=True))
    _sees_the_next_rooms_back_wall(parse_frame(frame, by_colour, SensorConfig()), truth)


def test_a_window_in_a_wall_past_the_range_is_no_opening():
    # The same wall, its gap a window from 1.0 m up: above the floor's end in the gap shows the
    # wall's own foot, the colour beside it.
    frame, truth = _doorway_room(near_m=4.6, door_height_m=2.6)
    k, rays_m = _rays()
    t = 4.6 / np.where(rays_m[..., 1] > 0, rays_m[..., 1], np.nan)
    low = (truth != 10) & (t * rays_m[..., 2] + HEIGHT_M < 1.0) & (np.abs(t * rays_m[..., 0]) < 1.6)
    low &= (t * rays_m[..., 2] + HEIGHT_M > 0.0)
    wall_foot = frame.rgb[(truth == 10) & (t * rays_m[..., 2] + HEIGHT_M < 1.0)].mean(axis=0)
    rgb = frame.rgb.copy()
    rgb[low] = wall_foot.astype(np.uint8)
    depth = frame.depth_m.copy()
    depth[low] = 0.0
    frame = RGBDFrame(rgb, depth, k)
    config = ParserConfig()
    parse = parse_frame(frame, config, SensorConfig())
    assert not any(w.far and abs(abs(w.position_m) - 7.0) < 0.5 for w in parse.walls.walls)

    # Without the colour test the window's gap is taken for a doorway.
    blind = dataclasses.replace(config, far_floor=dataclasses.replace(config.far_floor, opening_flanked_colour=-1.0))
    assert parse_frame(frame, blind, SensorConfig()).far_floor.openings is not None


def test_the_next_rooms_floor_is_followed_over_boards_of_another_shade():
    # The colour model of the next room's floor comes from the few rows above the threshold: one
    # shade of its boards. Its run goes on over boards of another shade (12 rows) between two
    # stretches of the first.
    frame, truth = _doorway_room(shade_m=(4.6, 5.0))
    config = ParserConfig()
    parse = parse_frame(frame, config, SensorConfig())
    _sees_the_next_rooms_back_wall(parse, truth)

    # Without it the run stops at the darker boards and a wall stands there (``far_openings`` off:
    # it would take the darker boards for the floor of a room beyond, under the doorway's lintel).
    off = dataclasses.replace(config, far_floor=dataclasses.replace(config.far_floor, opening_max_gap_px=0,
                                                                    far_openings=False))
    before = parse_frame(frame, off, SensorConfig())
    assert not any(w.far and abs(abs(w.position_m) - 7.0) < 0.5 for w in before.walls.walls)


def _stepped_end(step_x_m=0.1, back_y_m=9.5, box_m=None, seed=4):
    """The corridor of :func:`_corridor` whose end wall steps back: y = 8 left of x =
    ``step_x_m``, y = ``back_y_m`` right of it (and the step's face between), all beyond the
    range. ``box_m`` (x0, x1, y0, y1, height): a box of another colour on the floor there.
    Returns the frame and the true label per pixel (1 floor, 10 the sides, 11 the near end,
    12 the far end, 13 the step, 14 the box)."""
    k, rays_m = _rays()
    x, y, z = rays_m[..., 0], rays_m[..., 1], rays_m[..., 2]
    inf = np.inf
    with np.errstate(divide="ignore", invalid="ignore"):
        side = np.where(x < 0, SIDES_M[0] / x, np.where(x > 0, SIDES_M[1] / x, inf))
        floor = np.where(z < 0, HEIGHT_M / -z, inf)
        near_end = np.where(y > 0, END_WALL_M / y, inf)
        near_end = np.where(near_end * x < step_x_m, near_end, inf)
        far_end = np.where(y > 0, back_y_m / y, inf)
        far_end = np.where(far_end * x >= step_x_m, far_end, inf)
        step = np.where(x > 0, step_x_m / x, inf)
        step = np.where((step * y >= END_WALL_M) & (step * y <= back_y_m), step, inf)
        surfaces = [side, floor, near_end, far_end, step]
        if box_m is not None:
            x0, x1, y0, _, top = box_m
            front = np.where(y > 0, y0 / y, inf)
            inside = (front * x >= x0) & (front * x <= x1) & (front * z + HEIGHT_M <= top)
            surfaces.append(np.where(inside, front, inf))
    hits = np.stack(surfaces)
    which, depth = np.argmin(hits, axis=0), np.min(hits, axis=0)
    truth = np.array([10, 1, 11, 12, 13, 14])[which]
    colours = np.array([(150, 150, 160), (150, 95, 50), (110, 125, 150), (110, 125, 150), (110, 125, 150),
                        (60, 150, 60)], float)
    rgb = colours[which] * (0.85 + 0.15 * np.random.default_rng(seed).random(which.shape))[..., None]
    read = np.where(depth <= 4.5, depth, 0.0).astype(np.float32)
    return RGBDFrame(np.clip(rgb, 0, 255).astype(np.uint8), read, k), truth


def _far_wall_at(parse, labels, truth_mask):
    """The wall most of ``truth_mask``'s pixels are labelled with, or None."""
    label = np.bincount(labels[truth_mask]).argmax()
    return parse.walls.walls[label - 10] if label >= 10 else None


def test_what_stands_where_the_far_floor_ends_is_seen_up_to_its_top():
    """A far end wall stepping back 1.5 m: the floor seen in colour ends on each part, and what
    shows above each end is that part -- the layout follows the step, which the few floor rows
    between the two feet could not make it do."""
    frame, truth = _stepped_end()
    parse = parse_frame(frame, ParserConfig(), SensorConfig())
    assert parse.far_floor.face_point is not None
    labels = parse.layout_labels
    for part, y_m in ((11, END_WALL_M), (12, 9.5)):
        wall = _far_wall_at(parse, labels, truth == part)
        assert wall is not None and wall.far and wall.position_m == pytest.approx(y_m, rel=0.04)
        assert np.mean(labels[truth == part] == 10 + wall.wall_id) > 0.85

    config = ParserConfig()
    off = dataclasses.replace(config, layout=dataclasses.replace(config.layout, far_face_weight=0.0))
    before = parse_frame(frame, off, SensorConfig())
    walls = [_far_wall_at(before, before.layout_labels, truth == part) for part in (11, 12)]
    assert walls[0] is walls[1]  # one wall for both parts: the step is lost


def test_a_box_beyond_the_range_shows_the_wall_over_it_and_gets_no_face():
    """A box 1.2 m wide and 0.35 m high on the far floor, 2.8 m before the end wall: the floor
    ends at its foot, but its face changes colour going up (the wall shows over it): not a wall."""
    frame, truth = _stepped_end(step_x_m=5.0, box_m=(-0.6, 0.6, 5.2, 5.5, 0.35))
    parse = parse_frame(frame, ParserConfig(), SensorConfig())
    far = parse.far_floor
    box_points = (np.abs(far.boundary_m[:, 1] - 5.2) < 0.25) & (np.abs(far.boundary_m[:, 0]) < 0.6)
    assert box_points.sum() >= 12  # the floor ends at the box's foot in many columns
    face = far.face_point if far.face_point is not None else np.full(truth.shape, -1)
    assert not np.isin(face, np.flatnonzero(box_points)).any()  # but none of them has a face
    end = _far_wall_at(parse, parse.layout_labels, truth == 11)
    assert end is not None and end.position_m == pytest.approx(END_WALL_M, rel=0.04)

    config = ParserConfig()
    no_colour = dataclasses.replace(config, far_floor=dataclasses.replace(config.far_floor, face_colour=0.0))
    faced = parse_frame(frame, no_colour, SensorConfig()).far_floor.face_point
    assert faced is not None and np.isin(faced, np.flatnonzero(box_points)).any()



def test_a_box_just_before_the_next_wall_is_no_far_wall():
    """A box 1.2 m wide and 0.35 m high 0.6 m before the far end wall: the floor ends at its foot
    in many columns, enough for a far wall of its own, but the face test takes that for
    furniture and the end wall lies just behind it: no wall there (``furniture_before_m``), and
    the box's pixels show the end wall."""
    frame, truth = _stepped_end(step_x_m=5.0, box_m=(-0.6, 0.6, 7.4, 7.7, 0.35))
    config = ParserConfig()
    parse = parse_frame(frame, config, SensorConfig())
    far = [wall.position_m for wall in parse.walls.walls if wall.far]
    assert far == [pytest.approx(END_WALL_M, rel=0.04)]
    end = _far_wall_at(parse, parse.layout_labels, truth == 14)
    assert end is not None and end.position_m == pytest.approx(END_WALL_M, rel=0.04)

    kept = dataclasses.replace(config, far_floor=dataclasses.replace(config.far_floor, furniture_before_m=0.0))
    before = parse_frame(frame, kept, SensorConfig())
    box_walls = [w for w in before.walls.walls if w.far and w.position_m == pytest.approx(7.4, abs=0.15)]
    assert len(box_walls) == 1  # without the rule the box is a far wall hypothesis



def _tiled_corridor(wall_rgb=(198, 198, 194), tile_m=0.4, grout_m=0.03, seed=3):
    """:func:`_corridor` with a floor of pale tiles (grey grout lines every ``tile_m``) and an end
    wall of ``wall_rgb`` -- as pale as the tiles, so the far floor's colour model takes it for
    floor -- under faint noise."""
    frame, depth, truth = _corridor(seed=seed)
    _, rays_m = _rays()
    with np.errstate(invalid="ignore"):
        points_m = depth[..., None] * rays_m
    floor = truth == 1
    grout = floor & ((np.mod(points_m[..., 0], tile_m) < grout_m) | (np.mod(points_m[..., 1], tile_m) < grout_m))
    rgb = np.empty(truth.shape + (3,))
    rgb[:] = (110, 125, 150)
    rgb[floor] = (205, 205, 200)
    rgb[grout] = (120, 120, 120)
    rgb[truth == 12] = wall_rgb
    rgb *= (0.98 + 0.02 * np.random.default_rng(seed).random(truth.shape))[..., None]
    return dataclasses.replace(frame, rgb=np.clip(rgb, 0, 255).astype(np.uint8)), depth, truth


def test_a_pale_wall_over_pale_tiles_stops_the_far_floor_at_its_foot():
    """The end wall looks like the tiles in colour; it lacks their grout lines (floor_texture)."""
    frame, depth, truth = _tiled_corridor()
    config = ParserConfig()
    parse = parse_frame(frame, config, SensorConfig())
    far = [w for w in parse.walls.walls if w.far and w.axis == 1]
    assert far and min(abs(abs(w.position_m) - END_WALL_M) for w in far) < 0.04 * END_WALL_M
    end = truth == 12
    wall = min(far, key=lambda w: abs(abs(w.position_m) - END_WALL_M))
    assert np.mean(parse.layout_labels[end] == 10 + wall.wall_id) > 0.8
    # The far floor stays off the wall's face.
    assert np.mean(truth[parse.far_floor.mask] == 1) > 0.95

    # Colour alone (bare_stop off): the run went on up the wall's face, and no far wall stands there.
    off = dataclasses.replace(config, far_floor=dataclasses.replace(config.far_floor, bare_stop=False))
    before = parse_frame(frame, off, SensorConfig())
    assert not any(w.far and w.axis == 1 and abs(abs(w.position_m) - END_WALL_M) < 0.04 * END_WALL_M
                   for w in before.walls.walls)


def test_a_pale_wall_with_a_rail_low_on_it_stops_the_far_floor_at_its_foot():
    """As above, with a dark rail across the end wall 0.85-0.9 m above the floor (a dado rail, a
    table's top before it): the bare stretch under it is 0.85 m tall, the one over it taller.
    Were only a metre's stretch a wall's face, the run would go on up the wall to the rail, and no
    far wall stand at its foot."""
    frame, depth, truth = _tiled_corridor()
    _, rays_m = _rays()
    with np.errstate(invalid="ignore"):
        z_m = depth * rays_m[..., 2] + HEIGHT_M
    rgb = frame.rgb.copy()
    rgb[(truth == 12) & (z_m > 0.85) & (z_m < 0.9)] = (70, 60, 50)
    frame = dataclasses.replace(frame, rgb=rgb)
    config = ParserConfig()

    def end_wall_share(parse):
        far = [w for w in parse.walls.walls if w.far and w.axis == 1
               and abs(abs(w.position_m) - END_WALL_M) < 0.04 * END_WALL_M]
        return max((np.mean(parse.layout_labels[truth == 12] == 10 + w.wall_id) for w in far), default=0.0)

    parse = parse_frame(frame, config, SensorConfig())
    assert end_wall_share(parse) > 0.8
    assert np.mean(truth[parse.far_floor.mask] == 1) > 0.95  # the far floor stays off the wall's face
    metre = dataclasses.replace(config, far_floor=dataclasses.replace(config.far_floor, bare_height_m=1.0))
    assert end_wall_share(parse_frame(frame, metre, SensorConfig())) < 0.5


def test_a_plain_floor_has_no_texture_to_lack():
    """Without edgels among the floor's readings there is no spacing, and no bare stretch."""
    from frame_parser.floor_texture import bare_faces
    h, w = 120, 200
    read = np.zeros((h, w), bool)
    read[80:] = True
    floor = read.copy()
    top = np.full(w, 80)
    depth_m = np.broadcast_to(((1.4 * 525.0) / (np.arange(h) - 20.0 + 1e-9))[:, None], (h, w)).copy()
    depth_m[:21] = np.inf
    free = np.ones((h, w), bool)
    rgb = np.full((h, w, 3), 200, np.uint8)
    edges = np.zeros((h, w), bool)
    assert bare_faces(rgb, edges, read, floor, top, depth_m, free, 525.0, ParserConfig().far_floor) is None
    # Grout lines every 6 rows among the readings only: textured, and the bare rows above are found.
    edges[80::6] = True
    stops = bare_faces(rgb, edges, read, floor, top, depth_m, free, 525.0, ParserConfig().far_floor)
    assert stops is not None and stops[79].all()


def _points_on(y_m, x_m):
    """(N, 2) floor points (Manhattan x, y) on the line y = ``y_m`` at ``x_m``."""
    return np.stack([np.asarray(x_m, float), np.full(len(x_m), y_m)], axis=1)


def _rays_to(angles_rad, wall):
    """(N, 2) where rays from the camera at the origin at ``angles_rad`` (from +y, toward +x)
    meet ``wall`` ("x" or "y", position m), Manhattan x, y."""
    axis, position = wall
    direction = np.stack([np.sin(angles_rad), np.cos(angles_rad)], axis=1)
    return direction * (position / direction[:, 0 if axis == "x" else 1])[:, None]


def test_a_side_wall_past_a_far_corner_keeps_its_first_stretch():
    from frame_parser.config import FarFloorConfig
    from frame_parser.far_floor import far_walls
    from frame_parser.walls import WallSet

    # Through a doorway, the next room's end wall y = 6 m and, past its corner at x = 1.8 m, its
    # side wall x = 1.8 m seen obliquely for 0.45 m, one point per column (0.08 deg): the first
    # half lies within the end wall's tolerance (4 % of 6 m along y), too few points remain.
    corner = np.arctan2(1.8, 6.0)
    end = _rays_to(np.linspace(-0.05, corner, 150), ("y", 6.0))
    side = _rays_to(np.linspace(corner + 0.0014, corner + 0.024, 18), ("x", 1.8))
    nothing = WallSet((), np.zeros((1, 1), np.int32))
    out, assigned = far_walls(np.concatenate([end, side]), nothing, FarFloorConfig())
    walls = sorted((axis, round(position, 1)) for axis, position, _ in out)
    assert walls == [(0, 1.8), (1, 6.0)]
    side_wall = [k for k, (axis, _, _) in enumerate(out) if axis == 0][0]
    assert (assigned[150:] == side_wall).mean() > 0.9  # the stretch the end wall took, given back
    (a, b), = [segments for axis, _, segments in out if axis == 0][0]
    assert a < 5.6 and b > 5.9  # it reaches the corner
    out, _ = far_walls(np.concatenate([end, side]), nothing, FarFloorConfig(corner_monotone=0.0))
    assert [(axis, round(position, 1)) for axis, position, _ in out] == [(1, 6.0)]  # the switch off

    # A stub in the middle of the end wall (the end wall's points on both sides of it) is no corner.
    # (x = 0.5 m from y = 6 m to 5 m, its face toward the camera's side, the end wall seen beyond it.)
    left = _rays_to(np.linspace(-0.3, 0.083, 120), ("y", 6.0))
    stub = _rays_to(np.linspace(0.0835, 0.0995, 14), ("x", 0.5))
    right = _rays_to(np.linspace(0.1, 0.3, 60), ("y", 6.0))
    out, _ = far_walls(np.concatenate([left, stub, right]), nothing, FarFloorConfig())
    assert [(axis, round(position, 1)) for axis, position, _ in out] == [(1, 6.0)]


def test_runs_stopped_short_of_a_far_wall_make_no_wall_of_their_own():
    from frame_parser.config import FarFloorConfig
    from frame_parser.far_floor import far_walls
    from frame_parser.walls import WallSet

    # A wall at y = 5 m, its points every 4 cm; among them, in the same columns, 20 runs that
    # stopped 0.4 m short (a floor shading into the wall's colour): the floor goes on behind them.
    rng = np.random.default_rng(0)
    wall = _points_on(5.0, np.linspace(-1.5, 1.5, 75))
    short = _points_on(4.6, rng.uniform(-1.2, 1.2, 20))
    points_m = np.concatenate([wall, short])
    nothing = WallSet((), np.zeros((1, 1), np.int32))
    out, assigned = far_walls(points_m, nothing, FarFloorConfig())
    assert [(axis, round(position, 1)) for axis, position, _ in out] == [(1, 5.0)]
    assert (assigned[:75] == 0).all() and (assigned[75:] == -1).all()
    out, _ = far_walls(points_m, nothing, FarFloorConfig(seen_through_share=0.0))  # the switch off: two walls
    assert sorted(round(position, 1) for _, position, _ in out) == [4.6, 5.0]

    # A wall at 4 m with a doorway 1 m wide, the next room's wall at 7 m seen through it: the
    # doorway is a gap between the wall's segments, and the points beyond it leave the wall be.
    wall = _points_on(4.0, np.concatenate([np.linspace(-2.0, -0.5, 40), np.linspace(0.5, 2.0, 40)]))
    beyond = _points_on(7.0, np.linspace(-0.45, 0.45, 30) * 7.0 / 4.0)
    out, _ = far_walls(np.concatenate([wall, beyond]), nothing, FarFloorConfig())
    assert sorted(round(position, 1) for _, position, _ in out) == [4.0, 7.0]
