"""Camera paths through a building: walking tours and random single views.

Poses are ``world_from_camera`` (OpenCV camera: x right, y down, z forward;
world z up). A person carries the camera at eye height, tilted down a little
and rolled a little, walking from room to room through the openings and
turning to look around in each room, as someone mapping a building would.
"""

from __future__ import annotations

import math

import numpy as np

from mapper.config import SimulationConfig
from mapper.sources.synthetic.building import Building, clutter_boxes


def camera_pose(position_w: np.ndarray, yaw_rad: float, pitch_rad: float, roll_rad: float) -> np.ndarray:
    """``world_from_camera`` of a camera at ``position_w`` looking along heading ``yaw_rad``.

    Yaw is measured in the world xy plane from +x toward +y; pitch > 0 looks
    up; roll turns the image clockwise about the optical axis.
    """
    forward = np.array([math.cos(yaw_rad) * math.cos(pitch_rad), math.sin(yaw_rad) * math.cos(pitch_rad),
                        math.sin(pitch_rad)])
    right0 = np.array([math.sin(yaw_rad), -math.cos(yaw_rad), 0.0])
    down0 = np.cross(forward, right0)
    c, s = math.cos(roll_rad), math.sin(roll_rad)
    right = c * right0 + s * down0
    down = -s * right0 + c * down0
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([right, down, forward])
    pose[:3, 3] = position_w
    return pose


def _free(building: Building, x: float, y: float, clearance_m: float) -> bool:
    """(x, y) lies in a room, at least ``clearance_m`` from walls and clutter."""
    room = building.room_at(x, y)
    if room is None:
        return False
    rects = building.spec.rooms[room].rects
    for dx, dy in ((clearance_m, 0), (-clearance_m, 0), (0, clearance_m), (0, -clearance_m)):
        if not any(x0 <= x + dx <= x1 and y0 <= y + dy <= y1 for x0, y0, x1, y1 in rects) and \
                building.room_at(x + dx, y + dy) is None:
            return False
    for item in building.spec.clutter:
        for lo, hi in clutter_boxes(item):
            if lo[0] - clearance_m < x < hi[0] + clearance_m and lo[1] - clearance_m < y < hi[1] + clearance_m:
                return False
    return True


def random_views(building: Building, count: int, sim: SimulationConfig, rng: np.random.Generator,
                 accept=None) -> np.ndarray:
    """``count`` independent views from random free places in random rooms.

    A view looks into the room (``sim.min_view_depth_m`` of free space ahead);
    ``accept(world_from_camera) -> bool``, if given, vets each candidate further
    (the synthetic source checks with a coarse ray cast that the floor is in view).

    Returns
    -------
    world_from_camera : (count, 4, 4) float64
    """
    areas = np.array([sum((r[2] - r[0]) * (r[3] - r[1]) for r in room.rects) for room in building.spec.rooms])
    poses = []
    attempts = 0
    while len(poses) < count:
        attempts += 1
        if attempts > 200 * count + 1000:
            raise ValueError(f"building {building.spec.name!r}: no free place for a camera")
        room = building.spec.rooms[rng.choice(len(areas), p=areas / areas.sum())]
        x0, y0, x1, y1 = room.rects[rng.integers(len(room.rects))]
        x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
        if not _free(building, x, y, 0.4):
            continue
        yaw = rng.uniform(-math.pi, math.pi)
        if clear_distance(building, x, y, yaw) < sim.min_view_depth_m:
            continue  # a person parsing a room points the camera into it, not at a wall a step away
        height = sim.eye_height_m + rng.uniform(-1, 1) * sim.eye_height_jitter_m
        pitch = math.radians(rng.uniform(*sim.pitch_deg))
        roll = math.radians(rng.uniform(-1, 1) * sim.roll_deg)
        pose = camera_pose(np.array([x, y, height]), yaw, pitch, roll)
        if accept is not None and not accept(pose):
            continue
        poses.append(pose)
    return np.array(poses)


def clear_distance(building: Building, x: float, y: float, yaw_rad: float, step_m: float = 0.05,
                   limit_m: float = 20.0, eye_level_m: float = 1.2) -> float:
    """Free space from (x, y) along heading ``yaw_rad``, m: up to a wall or to clutter taller than
    ``eye_level_m`` (one looks over desks and chairs, not over cabinets and partitions)."""
    dx, dy = math.cos(yaw_rad), math.sin(yaw_rad)
    tall = [(lo, hi) for item in building.spec.clutter for lo, hi in clutter_boxes(item) if hi[2] > eye_level_m]
    distance = 0.0
    while distance < limit_m:
        distance += step_m
        px, py = x + dx * distance, y + dy * distance
        if building.room_at(px, py) is None and not building.in_opening(px, py):
            return distance
        if any(lo[0] <= px <= hi[0] and lo[1] <= py <= hi[1] for lo, hi in tall):
            return distance
    return limit_m


def _room_centre(building: Building, room: int) -> np.ndarray:
    rects = building.spec.rooms[room].rects
    x0, y0, x1, y1 = max(rects, key=lambda r: (r[2] - r[0]) * (r[3] - r[1]))
    return np.array([(x0 + x1) / 2, (y0 + y1) / 2])


def _room_order(building: Building) -> list[tuple[int, int | None]]:
    """Depth-first walk over rooms through openings: (room, opening used to enter)."""
    neighbours: dict[int, list[tuple[int, int]]] = {}
    for opening in building.openings:
        if len(opening.rooms) == 2:
            a, b = opening.rooms
            neighbours.setdefault(a, []).append((b, opening.opening_id))
            neighbours.setdefault(b, []).append((a, opening.opening_id))
    order: list[tuple[int, int | None]] = [(0, None)]
    visited = {0}

    def visit(room: int) -> None:
        for other, opening in sorted(neighbours.get(room, [])):
            if other in visited:
                continue
            visited.add(other)
            order.append((other, opening))
            visit(other)
            order.append((room, opening))  # walk back through the same opening

    visit(0)
    return order


def _waypoints(building: Building) -> list[tuple[np.ndarray, bool]]:
    """(x, y) targets of one pass, and whether to look around there."""
    order = _room_order(building)
    waypoints = [(_room_centre(building, 0), True)]
    for (room, opening_id), (previous, _) in zip(order[1:], order[:-1]):
        opening = building.openings[opening_id]
        centre = np.array(opening.center)
        normal = np.array([0.0, 1.0]) if opening.axis == "x" else np.array([1.0, 0.0])
        before, after = centre - 0.8 * normal, centre + 0.8 * normal
        if building.room_at(*before) != previous:
            before, after = after, before
        waypoints += [(before, False), (after, False), (_room_centre(building, room), True)]
    return waypoints


TURN_DEG_S = 90.0
"""Turning rate when turning on the spot to face the way on, degrees/s."""
TURN_ON_SPOT_DEG = 100.0
"""A change of direction larger than this is turned on the spot before walking on (smaller ones: while
walking, round the corner), degrees."""


def _walk(waypoints, sim: SimulationConfig, yaw: float) -> tuple[list[np.ndarray], list[float]]:
    """Positions and headings, one per frame, along ``waypoints`` (the polyline: :func:`tour` smooths it).

    The walker faces the way it goes: it turns on the spot first when the
    next leg lies more than ``TURN_ON_SPOT_DEG`` off its heading, and
    otherwise takes the corner walking.
    """
    dt = 1.0 / sim.fps
    step = sim.walk_speed_m_s * dt
    turn_rate = math.radians(sim.look_around_deg_s)
    position = waypoints[0][0].copy()
    positions, yaws = [], []
    for target, look_around in waypoints:
        delta = target - position
        distance = float(np.linalg.norm(delta))
        if distance >= step:
            heading = yaw + _wrap(math.atan2(delta[1], delta[0]) - yaw)  # unwrapped: no spurious full turn
            if abs(heading - yaw) > math.radians(TURN_ON_SPOT_DEG):
                while abs(heading - yaw) > 1e-9:
                    yaw = _approach(yaw, heading, math.radians(TURN_DEG_S) * dt)
                    positions.append(position.copy())
                    yaws.append(yaw)
            yaw = heading
            for _ in range(int(distance / step)):
                position = position + delta * (step / distance)
                positions.append(position.copy())
                yaws.append(yaw)
        position = target.copy()
        if look_around:
            for _ in range(int(2 * math.pi / (turn_rate * dt))):
                yaw += turn_rate * dt
                positions.append(position.copy())
                yaws.append(yaw)
    return positions, yaws


def _smooth(values: np.ndarray, sigma_frames: float) -> np.ndarray:
    """``values`` (N, ...) low-passed along axis 0 by a Gaussian of ``sigma_frames``, ends held."""
    if sigma_frames <= 0 or len(values) < 2:
        return values
    radius = int(math.ceil(3 * sigma_frames))
    kernel = np.exp(-0.5 * (np.arange(-radius, radius + 1) / sigma_frames) ** 2)
    kernel /= kernel.sum()
    padded = np.concatenate([np.repeat(values[:1], radius, axis=0), values, np.repeat(values[-1:], radius, axis=0)])
    flat = padded.reshape(len(padded), -1)
    out = np.stack([np.convolve(flat[:, c], kernel, mode="valid") for c in range(flat.shape[1])], axis=1)
    return out.reshape(values.shape)


def tour_length(building: Building, sim: SimulationConfig) -> int:
    """Frames of one pass of :func:`tour` through every room."""
    return len(_walk(_waypoints(building), sim, 0.0)[0])


def tour(building: Building, count: int, sim: SimulationConfig, rng: np.random.Generator) -> np.ndarray:
    """A walking tour of ``count`` frames: room to room through the openings.

    In each room the walker goes to its centre and turns around once; between
    rooms it passes each opening straight, 0.8 m before and after. Past the
    end of one pass it walks the same way back, and so on. Positions and
    heading are low-passed over ``sim.smooth_s`` (corners rounded, turns
    ramped: peak 110 deg/s, 220 deg/s^2, 0.9 m/s^2 at the defaults).

    Returns
    -------
    world_from_camera : (count, 4, 4) float64
    """
    waypoints = _waypoints(building)
    positions, yaws = [], []
    yaw = 0.0
    while len(positions) < count:
        more, more_yaws = _walk(waypoints, sim, yaw)
        if not more:
            more, more_yaws = [waypoints[0][0]], [yaw]
        positions += more
        yaws += more_yaws
        yaw = yaws[-1]
        waypoints = waypoints[::-1]
    dt = 1.0 / sim.fps
    # Nobody walks a polyline: corners are rounded and every turn ramps up and down (no instant 6 deg/frame).
    # Smoothed before the cut at ``count``: a shorter tour is the start of a longer one, frame for frame.
    positions = _smooth(np.array(positions), sim.smooth_s * sim.fps)[:count]
    yaws = _smooth(np.array(yaws), sim.smooth_s * sim.fps)[:count]
    phase = rng.uniform(0, 2 * math.pi, 3)
    poses = []
    lo, hi = sim.pitch_deg
    for i in range(count):
        t = i * dt
        height = sim.eye_height_m + sim.eye_height_jitter_m * math.sin(0.35 * t + phase[0])
        pitch = math.radians((lo + hi) / 2 + (hi - lo) / 2 * math.sin(0.23 * t + phase[1]))
        roll = math.radians(sim.roll_deg * math.sin(0.31 * t + phase[2]))
        poses.append(camera_pose(np.array([*positions[i], height]), yaws[i], pitch, roll))
    return np.array(poses)


def _wrap(angle: float) -> float:
    """``angle`` in [-pi, pi)."""
    return (angle + math.pi) % (2 * math.pi) - math.pi


def _approach(angle: float, target: float, max_step: float) -> float:
    return angle + float(np.clip(_wrap(target - angle), -max_step, max_step))
