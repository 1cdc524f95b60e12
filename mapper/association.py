"""Data association: an observed wall to a wall landmark, gated by axis, offset and extent.

A wall observation, moved into the world by its keyframe's pose, has a
normal that must lie near one of the four horizontal Manhattan directions
(+-x, +-y; the side it was seen from matters: the two faces of one partition
are two landmarks). It matches the landmark with that normal whose offset is
within ``offset_gate_m`` and whose extent overlaps the observation's or lies
within ``gap_gate_m`` of it; the nearest offset wins. With no match, a new
landmark starts. Revisiting a wall re-observes its landmark, which closes the
loop through the graph.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mapper.config import AssociationConfig
from mapper.observe import WallObservation

AXES_W = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0]])


@dataclass
class Landmark:
    """A wall landmark and every observation of it (mutable bookkeeping of the session).

    Attributes
    ----------
    id : int
    axis : int
        0: the normal is along world x (the wall is x = const); 1: along y.
    sign : float
        +1 or -1: normal = sign * e_axis, pointing into the space it was seen from.
    observations : list of (keyframe, WallObservation)
    merged_into : int or None
    """

    id: int
    axis: int
    sign: float
    observations: list[tuple[int, WallObservation]] = field(default_factory=list)
    merged_into: int | None = None
    """Set when the landmark converged onto an older one and was merged into it (its observations moved there)."""

    @property
    def normal_w(self) -> np.ndarray:
        normal = np.zeros(3)
        normal[self.axis] = self.sign
        return normal

    def offsets(self, poses: dict[int, np.ndarray]) -> np.ndarray:
        """Offset (n . x = o, world) each observation implies under ``poses``."""
        return np.array([world_offset(obs, poses[k], self.normal_w) for k, obs in self.observations if k in poses])

    def extent(self, poses: dict[int, np.ndarray]) -> np.ndarray:
        """(M, 2) observed stretches along the wall (the other world axis), unsorted, m."""
        pieces = [world_extent(obs, poses[k], self.axis) for k, obs in self.observations if k in poses]
        return np.concatenate(pieces) if pieces else np.zeros((0, 2))


def world_normal(observation: WallObservation, world_from_camera: np.ndarray) -> np.ndarray:
    return world_from_camera[:3, :3] @ observation.normal_c


def world_offset(observation: WallObservation, world_from_camera: np.ndarray, normal_w: np.ndarray) -> float:
    """Offset o of the observed plane along ``normal_w`` (n . x = o in the world)."""
    measured = world_normal(observation, world_from_camera)
    offset = observation.offset_m + measured @ world_from_camera[:3, 3]  # measured . x_w = offset
    return float(offset * np.sign(measured @ normal_w))


def world_extent(observation: WallObservation, world_from_camera: np.ndarray, axis: int,
                 stretches_c: np.ndarray | None = None) -> np.ndarray:
    """(K, 2) stretches of an observation along the wall, world coordinate ``1 - axis``, m.

    ``stretches_c`` (K, 2, 3) in place of the observation's ``extent_c`` (for instance its ``through_c``).
    """
    stretches_c = observation.extent_c if stretches_c is None else stretches_c
    if len(stretches_c) == 0:
        return np.zeros((0, 2))
    points = stretches_c.reshape(-1, 3) @ world_from_camera[:3, :3].T + world_from_camera[:3, 3]
    along = points[:, 1 - axis].reshape(-1, 2)
    return np.sort(along, axis=1)


def snap_axis(normal_w: np.ndarray, tolerance_deg: float) -> tuple[int, float] | None:
    """(axis, sign) of the Manhattan direction nearest a world normal, None if none is within tolerance."""
    horizontal = np.asarray(normal_w, np.float64)
    scores = AXES_W @ horizontal
    best = int(np.argmax(scores))
    if scores[best] < np.cos(np.radians(tolerance_deg)):
        return None
    axis = 0 if best < 2 else 1
    return axis, float(AXES_W[best, axis])


def gap(a: np.ndarray, b: np.ndarray) -> float:
    """Smallest distance between two sets of 1D intervals ((N, 2), (M, 2)); 0 when they overlap."""
    if len(a) == 0 or len(b) == 0:
        return np.inf
    lo = np.maximum(a[:, None, 0], b[None, :, 0])
    hi = np.minimum(a[:, None, 1], b[None, :, 1])
    return float(max(np.min(lo - hi), 0.0))


def associate(observation: WallObservation, world_from_camera: np.ndarray, landmarks: list[Landmark],
              offsets: dict[int, float], extent_of, config: AssociationConfig) -> tuple[int | None, int, float] | None:
    """Match an observation to a landmark.

    Parameters
    ----------
    observation : WallObservation
    world_from_camera : (4, 4)
        Current estimate of the observing keyframe.
    landmarks : list of Landmark
    offsets : dict
        Current offset of each landmark id.
    extent_of : callable
        Landmark id -> its current extent (M, 2); called only for landmarks past the axis and offset gates.
    config : AssociationConfig

    Returns
    -------
    (landmark id or None for a new one, axis, sign), or None if the observation is not Manhattan.
    """
    snapped = snap_axis(world_normal(observation, world_from_camera), config.axis_tolerance_deg)
    if snapped is None:
        return None
    axis, sign = snapped
    normal = np.zeros(3)
    normal[axis] = sign
    offset = world_offset(observation, world_from_camera, normal)
    extent = world_extent(observation, world_from_camera, axis)
    best, best_distance = None, np.inf
    for landmark in landmarks:
        if landmark.axis != axis or landmark.sign != sign or landmark.id not in offsets:
            continue
        distance = abs(offsets[landmark.id] - offset)
        if distance > config.offset_gate_m or distance >= best_distance:
            continue
        if gap(extent, extent_of(landmark.id)) > config.gap_gate_m:
            continue
        best, best_distance = landmark.id, distance
    return best, axis, sign


def rotation_about(axis: np.ndarray, angle_rad: float) -> np.ndarray:
    """(3, 3) rotation by ``angle_rad`` about the unit ``axis`` (Rodrigues)."""
    axis = np.asarray(axis, np.float64)
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + np.sin(angle_rad) * k + (1.0 - np.cos(angle_rad)) * (k @ k)


def manhattan_snap(world_from_camera: np.ndarray, floor_normal_c: np.ndarray,
                   walls: tuple[WallObservation, ...]) -> np.ndarray:
    """The pose turned about its camera centre so that its floor faces up and its walls lie on the world axes.

    A keyframe's own floor and walls fix its rotation up to a multiple of 90
    degrees about the vertical (the Manhattan assumption); the multiple is the
    one nearest the pose's estimate. So an odometry slip of up to 45 degrees
    is undone before association, whatever the drift so far.
    """
    rotation = world_from_camera[:3, :3]
    up_w = rotation @ np.asarray(floor_normal_c, np.float64)
    axis = np.cross(up_w, [0.0, 0.0, 1.0])
    sin = np.linalg.norm(axis)
    tilt = np.eye(3) if sin < 1e-12 else rotation_about(axis / sin, np.arctan2(sin, up_w[2]))
    rotation = tilt @ rotation
    if walls:
        residuals, weights = [], []
        for wall in walls:
            normal = rotation @ wall.normal_c
            yaw = np.arctan2(normal[1], normal[0])
            residuals.append((yaw + np.pi / 4) % (np.pi / 2) - np.pi / 4)  # from the nearest axis, (-45, 45] deg
            weights.append(max(wall.points, 1))
        order = np.argsort(residuals)
        cumulative = np.cumsum(np.asarray(weights, np.float64)[order])
        median = float(np.asarray(residuals)[order][np.searchsorted(cumulative, cumulative[-1] / 2)])
        rotation = rotation_about(np.array([0.0, 0.0, 1.0]), -median) @ rotation
    out = np.array(world_from_camera, np.float64, copy=True)
    out[:3, :3] = rotation
    return out


def overlap(a: np.ndarray, b: np.ndarray) -> float:
    """Length of ``a`` ((N, 2) intervals) that some interval of ``b`` ((M, 2)) covers, m (pairwise, capped)."""
    if len(a) == 0 or len(b) == 0:
        return 0.0
    lo = np.maximum(a[:, None, 0], b[None, :, 0])
    hi = np.minimum(a[:, None, 1], b[None, :, 1])
    covered = np.clip(hi - lo, 0.0, None).sum(axis=1)
    return float(np.minimum(covered, a[:, 1] - a[:, 0]).sum())


def relocalize(walls: tuple[WallObservation, ...], world_from_camera: np.ndarray, landmarks: list[Landmark],
               offsets: dict[int, float], extent_of, config: AssociationConfig) -> np.ndarray:
    """World shift (x, y) of a keyframe that lays its walls onto the landmarks best (loop closure).

    Odometry can slip by more than the offset gate (through a door, along a
    featureless corridor); the walls seen afterwards then start new
    landmarks and the map doubles. For each world axis, every pairing of an
    observed wall with a landmark of the same normal proposes a shift; a
    shift scores the length of observed wall it lays within ``inlier_m`` of
    a landmark, along stretches the landmark was seen. The best shift, no
    longer than ``max_shift_m`` and longer than the offset gate (shorter
    ones are ordinary association's), is taken if it scores at least
    ``min_overlap_m`` more than no shift does. Otherwise the shift is zero.
    The session asks only after a doubtful odometry step (a degenerate view,
    a jolt): a camera tracked well does not slip.
    """
    shift = np.zeros(2)
    if config.max_shift_m <= 0:
        return shift
    by_axis: dict[int, list] = {0: [], 1: []}
    for wall in walls:
        snapped = snap_axis(world_normal(wall, world_from_camera), config.axis_tolerance_deg)
        if snapped is None:
            continue
        axis, sign = snapped
        normal = np.zeros(3)
        normal[axis] = sign
        by_axis[axis].append((sign, world_offset(wall, world_from_camera, normal),
                              world_extent(wall, world_from_camera, axis)))
    for axis, observed in by_axis.items():
        pairs = []  # (observation index, shift along the axis, overlap length)
        for i, (sign, offset, extent) in enumerate(observed):
            for landmark in landmarks:
                if landmark.axis != axis or landmark.sign != sign or landmark.id not in offsets:
                    continue
                delta = sign * (offsets[landmark.id] - offset)  # moving the camera by delta along +axis
                if abs(delta) <= config.max_shift_m:
                    length = overlap(extent, extent_of(landmark.id))
                    if length > 0:
                        pairs.append((i, delta, length))
        if not pairs:
            continue
        table = np.array(pairs)

        def score(delta: float) -> float:
            near = table[np.abs(table[:, 1] - delta) <= config.inlier_m]
            best: dict[int, float] = {}
            for i, _, length in near:  # each observed wall counts once, with its best landmark
                best[int(i)] = max(best.get(int(i), 0.0), length)
            return sum(best.values())

        best_score, _, best = max((score(d), -abs(d), d) for d in table[:, 1])
        # Shifts within the offset gate are left to ordinary association and the graph.
        if abs(best) > config.offset_gate_m and best_score >= score(0.0) + config.min_overlap_m:
            shift[axis] = best
    return shift
