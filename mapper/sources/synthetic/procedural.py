"""Procedural buildings from a seed: a corridor with offices on both sides.

Every building has a corridor along x, two to four rooms north of it and one
to three south, each with a door (lintel above) onto the corridor; some
neighbouring rooms share a door; some rooms have an alcove; exterior walls
have windows; rooms hold desks, chairs, tall cabinets, office partitions,
boxes and standing people, kept clear of the doors and of the room centre
(where a tour turns around).
"""

from __future__ import annotations

import numpy as np

from mapper.sources.synthetic.spec import (BuildingSpec, ClutterSpec, OpeningSpec, RoomSpec, WallFeatureSpec)


def procedural_building(seed: int) -> BuildingSpec:
    """The building of ``synthetic:SEED``: deterministic in ``seed``."""
    rng = np.random.default_rng(seed)
    t = float(rng.choice([0.1, 0.12, 0.15, 0.2]))
    height = float(np.round(rng.uniform(2.5, 3.0), 2))
    corridor_w = float(np.round(rng.uniform(1.6, 2.2), 2))
    north_widths = np.round(rng.uniform(3.0, 4.6, int(rng.integers(2, 5))), 2)
    length = float(north_widths.sum() + t * (len(north_widths) - 1))
    north_depth = float(np.round(rng.uniform(3.4, 5.0), 2))
    south_depth = float(np.round(rng.uniform(3.2, 4.6), 2))
    rooms = [RoomSpec("corridor", ((0.0, 0.0, length, corridor_w),))]
    openings, windows, posters, clutter = [], [], [], []
    door_spans: dict[int, list] = {0: []}

    def add_door(room_index, x_or_y, axis, along, width=0.9):
        h = float(np.round(rng.uniform(2.0, 2.15), 2))
        at = (along, x_or_y) if axis == "x" else (x_or_y, along)
        openings.append(OpeningSpec((float(at[0]), float(at[1])), axis, width, h))
        for r in room_index:
            door_spans.setdefault(r, []).append((axis, along, width))

    x = 0.0
    north = []
    for k, width in enumerate(north_widths):
        y0 = corridor_w + t
        rects = [(x, y0, x + float(width), y0 + north_depth)]
        if rng.random() < 0.4 and width > 3.2:  # an alcove off the far wall
            a_w = float(np.round(rng.uniform(1.2, 2.0), 2))
            a0 = float(np.round(x + rng.uniform(0.3, width - a_w - 0.3), 2))
            rects.append((a0, y0 + north_depth, a0 + a_w, y0 + north_depth + float(np.round(rng.uniform(0.6, 1.0), 2))))
        rooms.append(RoomSpec(f"office_n{k + 1}", tuple(rects)))
        index = len(rooms) - 1
        north.append((index, x, x + float(width)))
        add_door((0, index), corridor_w + t / 2, "x", float(np.round(rng.uniform(x + 0.7, x + width - 0.7), 2)))
        # The window goes on the longest stretch of the far wall the alcove leaves.
        parts = [(x, x + float(width))] if len(rects) == 1 else [(x, rects[1][0]), (rects[1][2], x + float(width))]
        lo, hi = max(parts, key=lambda p: p[1] - p[0])
        if hi - lo >= 1.2:
            windows.append(WallFeatureSpec((float(np.round((lo + hi) / 2, 3)), y0 + north_depth), "x",
                                           float(np.round(min(hi - lo - 0.6, rng.uniform(1.0, 1.8)), 2)), 0.9, 1.2))
        x += float(width) + t
    for (a, _, a1), (b, _, _) in zip(north[:-1], north[1:]):
        if rng.random() < 0.35:
            add_door((a, b), a1 + t / 2, "y", float(np.round(corridor_w + t + rng.uniform(0.8, north_depth - 0.8), 2)))
    south_count = int(rng.integers(1, 4))
    widths = rng.uniform(2.8, 4.5, south_count)
    widths = np.round(widths * min(1.0, (length - t * (south_count - 1)) / widths.sum()), 2)
    x = float(np.round(rng.uniform(0.0, max(length - widths.sum() - t * (south_count - 1), 0.0)), 2))
    for k, width in enumerate(widths):
        rects = ((x, -t - south_depth, x + float(width), -t),)
        rooms.append(RoomSpec(f"office_s{k + 1}", rects))
        index = len(rooms) - 1
        add_door((0, index), -t / 2, "x", float(np.round(rng.uniform(x + 0.6, x + width - 0.6), 2)))
        windows.append(WallFeatureSpec((float(x + width / 2), -t - south_depth), "x", float(np.round(min(width - 1.0, rng.uniform(1.0, 1.6)), 2)), 0.9, 1.2))
        x += float(width) + t
    for r, room in enumerate(rooms):
        clutter.extend(_furnish(rng, r, room, door_spans.get(r, []), r == 0))
        x0, y0, x1, y1 = room.rects[0]
        if r:
            posters.append(WallFeatureSpec((x0, float(np.round((y0 + y1) / 2, 2))), "y", 0.6, 1.2, 0.8))
        else:
            for _ in range(2):
                posters.append(WallFeatureSpec((float(np.round(rng.uniform(x0 + 0.6, x1 - 0.6), 2)), y0), "x", 0.7, 1.3, 0.9))
    return BuildingSpec(name=f"synthetic_{seed}", ceiling_height_m=height, wall_thickness_m=t, seed=int(seed),
                        rooms=tuple(rooms), openings=tuple(openings), windows=tuple(windows),
                        posters=tuple(posters), clutter=tuple(clutter),
                        description=f"procedural office floor, seed {seed}")


def _furnish(rng: np.random.Generator, index: int, room: RoomSpec, doors, is_corridor: bool) -> list[ClutterSpec]:
    """Clutter along the walls of a room's main rectangle, clear of doors and of the centre."""
    x0, y0, x1, y1 = room.rects[0]
    keep_clear = [((x0 + x1) / 2 - 0.9, (y0 + y1) / 2 - 0.9, (x0 + x1) / 2 + 0.9, (y0 + y1) / 2 + 0.9)]
    for axis, along, width in doors:
        if axis == "x":
            keep_clear.append((along - width / 2 - 0.3, -1e9, along + width / 2 + 0.3, 1e9))
        else:
            keep_clear.append((-1e9, along - width / 2 - 0.3, 1e9, along + width / 2 + 0.3))
    placed: list = []
    items: list[ClutterSpec] = []
    if is_corridor:
        wishes = [("person", (0.45, 0.3, float(rng.uniform(1.6, 1.85))))] * int(rng.integers(0, 2))
        wishes += [("cabinet", (0.5, 0.4, float(rng.uniform(1.6, 2.0))))] * int(rng.integers(0, 2))
    else:
        wishes = [("desk", (float(rng.uniform(1.2, 1.6)), 0.7, 0.75)) for _ in range(int(rng.integers(1, 3)))]
        wishes += [("cabinet", (float(rng.uniform(0.45, 0.9)), 0.45, float(rng.uniform(1.7, 2.1))))
                   for _ in range(int(rng.integers(0, 3)))]
        wishes += [("box", (float(rng.uniform(0.3, 0.6)), float(rng.uniform(0.3, 0.6)), float(rng.uniform(0.3, 0.6))))
                   for _ in range(int(rng.integers(0, 3)))]
        if rng.random() < 0.5:
            wishes.append(("partition", (1.4, 0.06, float(rng.uniform(1.4, 1.8)))))
        if rng.random() < 0.5:
            wishes.append(("person", (0.45, 0.3, float(rng.uniform(1.6, 1.85)))))
    for kind, size in wishes:
        for _ in range(30):
            sx, sy, sz = size
            wall = int(rng.integers(4))
            if kind in ("person", "partition") and not is_corridor:
                if kind == "partition" and rng.random() < 0.5:
                    sx, sy = sy, sx
                cx = rng.uniform(x0 + 0.4 + sx / 2, x1 - 0.4 - sx / 2) if x1 - x0 > sx + 0.8 else (x0 + x1) / 2
                cy = rng.uniform(y0 + 0.4 + sy / 2, y1 - 0.4 - sy / 2) if y1 - y0 > sy + 0.8 else (y0 + y1) / 2
            else:
                if wall >= 2:
                    sx, sy = sy, sx
                gap = 0.02
                if wall == 0:
                    cx, cy = rng.uniform(x0 + sx / 2, x1 - sx / 2), y0 + gap + sy / 2
                elif wall == 1:
                    cx, cy = rng.uniform(x0 + sx / 2, x1 - sx / 2), y1 - gap - sy / 2
                elif wall == 2:
                    cx, cy = x0 + gap + sx / 2, rng.uniform(y0 + sy / 2, y1 - sy / 2)
                else:
                    cx, cy = x1 - gap - sx / 2, rng.uniform(y0 + sy / 2, y1 - sy / 2)
            box = (cx - sx / 2, cy - sy / 2, cx + sx / 2, cy + sy / 2)
            if any(_overlaps(box, other, 0.1) for other in placed) or any(_overlaps(box, c, 0.0) for c in keep_clear):
                continue
            placed.append(box)
            items.append(ClutterSpec(kind, (float(np.round(cx, 3)), float(np.round(cy, 3))),
                                     (float(np.round(sx, 3)), float(np.round(sy, 3)), float(np.round(sz, 3)))))
            if kind == "desk":  # a chair in front of the desk, on the room side
                chair = _chair_for(box, (x0, y0, x1, y1))
                if not any(_overlaps(chair, c, 0.0) for c in keep_clear[:1]) and not any(_overlaps(chair, o, 0.05) for o in placed):
                    placed.append(chair)
                    items.append(ClutterSpec("chair", (float(np.round((chair[0] + chair[2]) / 2, 3)),
                                                       float(np.round((chair[1] + chair[3]) / 2, 3))), (0.45, 0.45, 0.9)))
            break
    return items


def _chair_for(desk, room):
    cx, cy = (desk[0] + desk[2]) / 2, (desk[1] + desk[3]) / 2
    rx, ry = (room[0] + room[2]) / 2, (room[1] + room[3]) / 2
    if desk[2] - desk[0] >= desk[3] - desk[1]:
        y = desk[3] + 0.3 if ry > cy else desk[1] - 0.3
        return (cx - 0.225, y - 0.225, cx + 0.225, y + 0.225)
    x = desk[2] + 0.3 if rx > cx else desk[0] - 0.3
    return (x - 0.225, cy - 0.225, x + 0.225, cy + 0.225)


def _overlaps(a, b, margin: float) -> bool:
    return a[0] < b[2] + margin and b[0] < a[2] + margin and a[1] < b[3] + margin and b[1] < a[3] + margin
