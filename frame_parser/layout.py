"""Sec. II-F — labelling the intervals with walls by exact dynamic programming.

1. Every pixel gets the wall that best predicts its observed disparity and,
   where it lies on a fitted plane, its orientation (or none).
2. The cost f_i(j) of wall j on interval i is the fraction of the pixels
   inside the quadrilateral bounded by the interval's end points and the floor
   and ceiling heights on wall j whose best wall is not j, times the interval's
   angular width over the horizontal field of view. The quadrilateral's image
   is exactly the set of pixels whose ray has its horizontal angle in the
   interval and meets wall j between floor and ceiling, which is how it is
   computed here (per pixel, with cumulative sums along the sorted angles)
   instead of rasterizing one polygon per (interval, wall).
3. The transition cost e_i(j, k) is the paper's 0.03 when walls j and k do
   not meet at the junction (a depth discontinuity), 0 when they do (a corner,
   or the same wall). Ours: where the nearer of the two is seen to end at the
   junction (an end of one of its segments, a door jamb or a wall's edge),
   the break is observed rather than guessed and costs
   ``observed_break_weight`` times as much (0.3; 1 restores the paper).
4. O(l) = sum_i f_i(l_i) + e_i(l_i, l_{i-1}) (eq. 1) is minimized exactly:
   D[i, j] = min_k f_i(j) + e_i(j, k) + D[i-1, k] (eq. 2), O(n_i n_w^2).

The labelled intervals, with walls standing on the floor up to the ceiling,
are the 2.5D model; :func:`render_layout` turns it into per-pixel labels and
depth, walls behind furniture included (pixel by pixel, compiled with numba).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from frame_parser.config import LayoutConfig, SensorConfig
from frame_parser.frame import CameraIntrinsics
from frame_parser.intervals import Intervals, pixel_rays, ray_angles
from frame_parser.manhattan import AXIS_X, AXIS_Y, ManhattanFrame
from frame_parser.planes import PlaneSet
from frame_parser.walls import WallSet

LABEL_NONE, LABEL_FLOOR, LABEL_CEILING, LABEL_WALL0 = 0, 1, 2, 10


@dataclass(frozen=True)
class Layout:
    """Result of Sec. II-F.

    Attributes
    ----------
    pixel_wall : (H, W) int32
        Best wall of each pixel, -1 where no wall explains it (evaluated on every
        ``pixel_stride``-th pixel and repeated over its block).
    costs : (n_i, n_w) float64
        f_i(j); inf where wall j is not in front of the camera over interval i.
    labels : (n_i,) int32
        The optimal wall of each interval.
    total_cost : float
        O(l) at the optimum.
    spans : tuple of (float, float, int)
        Merged result: (start_rad, end_rad, wall id), neighbours with one wall joined.
    ceiling_height_m : float
        Top of the 2.5D model above the floor (observed, assumed, or inf), m.
    """

    pixel_wall: np.ndarray
    costs: np.ndarray
    labels: np.ndarray
    total_cost: float
    spans: tuple[tuple[float, float, int], ...]
    ceiling_height_m: float


def model_ceiling(frame: ManhattanFrame, walls: WallSet, config: LayoutConfig) -> float:
    """The ceiling of the 2.5D model above the floor, m.

    The observed ceiling when a ceiling plane was found; otherwise the assumed
    ``default_ceiling_height_m`` raised to every wall's top, or, when that is
    0 (the default), no ceiling at all: walls rise out of the image, since a
    guessed ceiling would cut real walls short.
    """
    if frame.ceiling_height_m is not None:
        return float(frame.ceiling_height_m)
    if config.default_ceiling_height_m <= 0:
        return float("inf")
    tops = [w.z_range_m[1] for w in walls.observed]
    return float(max([config.default_ceiling_height_m, *tops]))


def wall_depths(rays_m: np.ndarray, walls: WallSet) -> np.ndarray:
    """(n_w, ...) depth t along each ray (z = 1 in the camera frame) to each wall; inf behind."""
    out = np.empty((len(walls.walls), *rays_m.shape[:-1]))
    for j, wall in enumerate(walls.walls):
        with np.errstate(divide="ignore", invalid="ignore"):
            np.divide(wall.position_m, rays_m[..., wall.axis], out=out[j])
        np.copyto(out[j], np.inf, where=~(out[j] > 1e-6))  # behind, parallel (+-inf) or 0 / 0
    return out


def best_wall_per_pixel(depth_m: np.ndarray, rays_m: np.ndarray, plane_labels: np.ndarray, planes: PlaneSet,
                        frame: ManhattanFrame, walls: WallSet, config: LayoutConfig, band: float,
                        t: np.ndarray | None = None) -> np.ndarray:
    """(...) int32: the wall that best explains each pixel's disparity and orientation, -1 if none.

    ``depth_m``, ``rays_m`` (..., 3) and ``plane_labels`` cover the same pixels (all, or a sample);
    ``t`` (n_w, ...), the rays' depths to the walls, is computed if not given.
    """
    if t is None:
        t = wall_depths(rays_m, walls)  # (n_w, ...)
    valid = depth_m > 0
    observed = np.where(valid, 1.0 / np.where(valid, depth_m, 1.0), np.inf)  # no depth: agrees with nothing
    # Orientation: a pixel on a fitted plane agrees only with walls of that plane's orientation --
    # the wall axis the Manhattan stage put it on, where it did (a narrow strip's fitted normal
    # may lie far off it: ``ManhattanConfig.narrow_align_deg``, ``narrow_noise_deg``), else its normal's.
    cos_limit = np.cos(np.radians(config.pixel_normal_deg))
    agrees = None
    if planes.planes:
        plane_normals_m = np.array([p.normal_c for p in planes.planes]) @ frame.camera_from_manhattan
        wall_normals_m = np.array([wall.normal_m for wall in walls.walls])
        agrees = np.vstack([(plane_normals_m @ wall_normals_m.T > cos_limit),
                            np.ones((1, len(walls.walls)), bool)])  # (P + 1, n_w); row -1: no plane
        if len(frame.plane_axis) == len(planes.planes):
            on_axis = np.flatnonzero(np.isin(frame.plane_axis, (AXIS_X, AXIS_Y)))
            axes = frame.plane_axis[on_axis].astype(np.int64)
            same_side = np.sign(plane_normals_m[on_axis, axes])[:, None] == np.sign(wall_normals_m[:, axes].T)
            agrees[on_axis] = (np.array([wall.axis for wall in walls.walls])[None, :] == axes[:, None]) & same_side
    if agrees is None:
        agrees = np.ones((1, len(walls.walls)), bool)
    agrees[:, [wall.far for wall in walls.walls]] = False  # nothing read lies on a far wall (ours)
    # The first wall of least residual (argmin's choice on ties); observed in depth_m's precision.
    shape = np.shape(depth_m)
    best = _best_wall(np.ascontiguousarray(t.reshape(len(t), -1)), np.ascontiguousarray(observed).ravel(),
                      np.ascontiguousarray(plane_labels).ravel(), agrees, band)
    return best.reshape(shape)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _best_wall(t, observed, plane_labels, agrees, band):  # pragma: no cover - compiled
    """(N,) int32 best wall of each pixel, -1 if none within ``band``; see :func:`best_wall_per_pixel`."""
    n_walls, n = t.shape
    best = np.full(n, -1, np.int32)
    for p in range(n):
        row = plane_labels[p] if 0 <= plane_labels[p] < agrees.shape[0] - 1 else agrees.shape[0] - 1
        chosen, least = 0, np.inf
        for j in range(n_walls):
            residual = abs(1.0 / t[j, p] - np.float64(observed[p])) if agrees[row, j] else np.inf
            if j == 0 or residual < least:
                chosen, least = j, residual
        if least < band:
            best[p] = chosen
    return best


def interval_costs(theta: np.ndarray, inside: np.ndarray, penalty: np.ndarray, intervals: Intervals,
                   legal: np.ndarray) -> np.ndarray:
    """f_i(j) from per-pixel angles and, per wall, the pixels of its quadrilaterals.

    Parameters
    ----------
    theta : (N,) float64
        Horizontal angle of each (sampled) pixel.
    inside : (n_w, N) bool
        The pixel's ray meets wall j between floor and ceiling.
    penalty : (n_w, N) float64
        How much the pixel speaks against wall j: 0 if j is its best wall, else 1 (the paper),
        or the occlusion-aware weights.
    intervals : Intervals
    legal : (n_i, n_w) bool
        Wall j lies in front of the camera over the whole of interval i.
    """
    n_i = intervals.n_intervals
    interval = np.clip(np.searchsorted(intervals.edges_rad, theta, side="right") - 1, 0, n_i - 1)
    n_in, against = _sum_per_interval(interval, inside, penalty, n_i)  # per wall, its quadrilaterals' pixels
    with np.errstate(invalid="ignore", divide="ignore"):
        mismatch = np.where(n_in > 0, against / n_in, 1.0)
    width = np.diff(intervals.edges_rad) / (intervals.fov_rad[1] - intervals.fov_rad[0])
    return np.where(legal, mismatch * width[:, None], np.inf)


@numba.njit(cache=True, nogil=True)
def _sum_per_interval(interval, inside, penalty, n_intervals):  # pragma: no cover - compiled
    """(n_i, n_w) count and penalty sum of the pixels inside wall j's quadrilateral on interval i."""
    n_walls = inside.shape[0]
    n_in, against = np.zeros((n_intervals, n_walls)), np.zeros((n_intervals, n_walls))
    for j in range(n_walls):
        for p in range(len(interval)):
            if inside[j, p] and 0 <= interval[p] < n_intervals:
                n_in[interval[p], j] += 1.0
                against[interval[p], j] += penalty[j, p]
    return n_in, against


def behind_furniture(penalty: np.ndarray, t: np.ndarray, observed_disparity: np.ndarray, plane_labels: np.ndarray,
                     walls: WallSet, config: LayoutConfig) -> None:
    """Lower, in place, what a furniture face's pixels count against the walls that may stand behind it (ours).

    The furniture rule (:func:`frame_parser.furniture.protrusions`) saw a wall beyond both ends of
    each face it dropped: over the face's pixels that wall counts ``furniture_back_weight``
    against it, and any other wall behind the face and no farther along the ray than it (by
    ``furniture_reach_rel``) ``furniture_corner_weight``, where both would count
    ``front_weight`` as behind clutter. Where a room wall meets the wall behind at a corner the
    face hides (:func:`_meeting_behind`), the nearer of the two along each ray counts
    ``furniture_back_weight``. A wall farther than the one behind would be seen through it; one
    nearer than the face, through the face.

    Parameters
    ----------
    penalty : (n_w, N) float64
        :func:`pixel_penalties`' result for the sampled pixels, changed in place.
    t : (n_w, N) float64
        Depth along each sampled pixel's ray to each wall; inf behind the camera.
    observed_disparity : (N,) float64
        1 / the reading's depth, 0 where none.
    plane_labels : (N,) int
        Each sampled pixel's plane (PlaneSet index, -1 none).
    """
    for face in walls.furniture:
        backs = [j for j, wall in enumerate(walls.walls) if wall.axis == face.axis and not wall.backdrop
                 and abs(wall.position_m - face.back_position_m) < 0.1]
        if not backs:  # the wall behind is gone (a far or seen-through rule took it)
            continue
        back = min(backs, key=lambda j: abs(walls.walls[j].position_m - face.back_position_m))
        on_face = np.flatnonzero(np.isin(plane_labels, face.planes))
        if not len(on_face):
            continue
        reach = t[back, on_face] * (1.0 + config.furniture_reach_rel)
        near = (t[:, on_face] <= reach) & (observed_disparity[on_face] > 1.0 / t[:, on_face])  # behind the face
        penalty[:, on_face] = np.where(near, np.minimum(penalty[:, on_face], config.furniture_corner_weight),
                                       penalty[:, on_face])
        # Over each ray, the nearest of the wall behind and the room walls meeting it behind the
        # face (a corner the face hides) is the one that stands there.
        candidates = [back] + _meeting_behind(face, back, walls, config.furniture_corner_gap_m)
        depth = np.where(near[candidates], t[candidates][:, on_face], np.inf)
        depth[0] = t[back, on_face]
        first = np.asarray(candidates)[np.argmin(depth, axis=0)]
        penalty[first, on_face] = np.minimum(penalty[first, on_face], config.furniture_back_weight)


def _meeting_behind(face, back: int, walls: WallSet, gap_m: float) -> list[int]:
    """Observed walls at right angles to a furniture face whose seen stretch ends, on the face's
    side of the camera, within ``gap_m`` of the face's line (hidden behind it from there) or of the
    wall behind's (meeting it at a corner): the walls a corner behind the face may join (ours)."""
    face_at, back_at = abs(face.position_m), abs(walls.walls[back].position_m)
    side = np.sign(face.position_m)
    return [j for j, wall in enumerate(walls.walls)
            if wall.axis != face.axis and not wall.backdrop
            and any(np.sign(end) == side and min(abs(abs(end) - face_at), abs(abs(end) - back_at)) <= gap_m
                    for segment in wall.segments_m for end in segment)]


def pixel_penalties(best: np.ndarray, observed_disparity: np.ndarray, t: np.ndarray, band: float,
                    config: LayoutConfig, measurable: np.ndarray | None = None) -> np.ndarray:
    """(n_w, N) how much each sampled pixel speaks against each wall (see ``LayoutConfig.cost``).

    A pixel seen in front of wall j counts ``front_weight`` against it when
    it is clutter (no best wall), ``wall_front_weight`` when it lies on
    another wall: a wall standing in front of j is no furniture that j may
    run on behind (ours).
    ``measurable`` (n_w, N) bool or float in [0, 1] marks where wall j, were it there, would lie
    within the sensor's reliable range and face it steeply enough to return
    depth (or how likely it would be read there); a pixel without depth there counts
    ``missing_in_range_weight`` instead of ``missing_weight`` against j (or in between, by that
    likelihood).
    """
    n_w = len(t)
    if config.cost == "paper":
        penalty = np.ones(t.shape)
    elif config.cost != "occlusion":
        raise ValueError(f"layout.cost must be 'paper' or 'occlusion', got {config.cost!r}")
    else:
        # Nearer than wall j's predicted disparity (plus the band): an occluder, another wall or
        # clutter; no reading: missing.
        seen = np.zeros((0, 0)) if measurable is None else np.asarray(measurable, np.float64)
        penalty = _occlusion_penalties(np.ascontiguousarray(t), np.ascontiguousarray(observed_disparity),
                                       np.ascontiguousarray(best, np.int32).ravel(), seen, band,
                                       config.front_weight, config.wall_front_weight,
                                       config.missing_in_range_weight, config.missing_weight)
    on_wall = np.flatnonzero((best >= 0) & (best < n_w))
    penalty[best[on_wall], on_wall] = 0.0  # the pixel's own best wall
    return penalty


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _occlusion_penalties(t, observed, best, measurable, band, front, wall_front, missing_in_range,
                         missing):  # pragma: no cover
    """(n_w, N) the occlusion-aware penalties of :func:`pixel_penalties`, before a pixel's own wall is cleared."""
    n_walls, n = t.shape
    penalty = np.ones((n_walls, n))
    for j in range(n_walls):
        for p in range(n):
            if not observed[p] > 0:
                seen = measurable[j, p] if measurable.shape[0] else 0.0
                penalty[j, p] = missing + (missing_in_range - missing) * seen
            elif observed[p] > 1.0 / t[j, p] + band:
                penalty[j, p] = wall_front if best[p] >= 0 else front
    return penalty


def measurable_walls(rays_m: np.ndarray, t: np.ndarray, walls: WallSet, sensor: SensorConfig,
                     ramp: bool = False) -> np.ndarray:
    """(n_w, N) float in [0, 1]: how likely wall j, met by ray n at depth ``t[j, n]``, would give
    the sensor a reading.

    1 within ``[min_range_m, max_range_m - dropout_ramp_m]`` (before dropouts
    start) and at an incidence below ``grazing_angle_deg``, else 0: a missing reading
    there is evidence that wall j is not where the ray meets it (an opening
    the sensor looked through into the distance), not an accident of range. With ``ramp``,
    falling linearly over the dropout ramp to 0 at ``max_range_m``, as the sensor's dropouts
    rise (ours: a doorway in a wall at the ramp is read nowhere, the wall beside it half the time).
    """
    near, far = sensor.min_range_m, sensor.max_range_m - sensor.dropout_ramp_m
    ramp_m = sensor.dropout_ramp_m if ramp else 0.0
    cos_grazing = np.cos(np.radians(sensor.grazing_angle_deg))
    axes = np.array([wall.axis for wall in walls.walls], np.int64)
    return _measurable(np.ascontiguousarray(t), *(np.ascontiguousarray(rays_m[:, k]) for k in range(3)), axes,
                       near, far, ramp_m, cos_grazing)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _measurable(t, x, y, z, axes, near, far, ramp_m, cos_grazing):  # pragma: no cover - compiled
    n_walls, n = t.shape
    out = np.zeros((n_walls, n))
    for p in range(n):
        norm = np.sqrt(x[p] * x[p] + y[p] * y[p] + z[p] * z[p])
        facing_x, facing_y = abs(x[p]) / norm > cos_grazing, abs(y[p]) / norm > cos_grazing
        for j in range(n_walls):
            if not (facing_x if axes[j] == 0 else facing_y) or t[j, p] < near:
                continue
            if t[j, p] <= far:
                out[j, p] = 1.0
            elif t[j, p] < far + ramp_m:
                out[j, p] = 1.0 - (t[j, p] - far) / ramp_m
    return out


def transition_costs(intervals: Intervals, walls: WallSet, config: LayoutConfig,
                     tolerance_rad: float = np.radians(0.35), sensor: SensorConfig | None = None) -> np.ndarray:
    """(n_i, n_w, n_w) e_i(j, k): 0 where walls j and k meet at the junction before interval i.

    ``tolerance_rad``: a segment end this close to a junction lies at it (the intervals' merge width).
    ``sensor``: with ``config.limit_ends_near_m``, ends where the sensor stops reading a wall near
    the camera are no seen ends.
    """
    n_i, n_w = intervals.n_intervals, len(walls.walls)
    directions = intervals.direction(intervals.edges_rad[:-1])  # junction angles, (n_i, 2)
    ranges = np.empty((n_i, n_w))
    for j, wall in enumerate(walls.walls):
        with np.errstate(divide="ignore", invalid="ignore"):
            t = wall.position_m / directions[:, wall.axis]
        ranges[:, j] = np.where(t > 1e-6, t, np.inf)
    finite = np.isfinite(ranges[:, :, None]) & np.isfinite(ranges[:, None, :])
    with np.errstate(invalid="ignore"):
        gap = np.where(finite, np.abs(ranges[:, :, None] - ranges[:, None, :]), np.inf)
    tolerance = np.maximum(config.meet_tolerance_m, config.meet_tolerance_rel * np.minimum(ranges[:, :, None], ranges[:, None, :]))
    meet = gap < tolerance
    meet |= np.eye(n_w, dtype=bool)[None]
    if config.meet_tolerance_deg > 0:
        meet |= corners_at(intervals, walls, np.radians(config.meet_tolerance_deg))
    penalty = np.full((n_i, n_w, n_w), config.discontinuity_penalty)
    if config.observed_break_weight != 1.0:
        reads_near = sensor is not None and config.limit_ends_near_m > 0
        nearest = sensor.min_range_m + config.limit_ends_near_m if reads_near else 0.0
        ends = observed_ends(intervals, walls, tolerance_rad, config.observed_break_low, nearest)  # (n_i, n_w)
        if config.observed_break_mode == "either":
            evidence = ends[:, :, None] | ends[:, None, :]
        elif config.observed_break_mode != "nearer":
            raise ValueError(f"layout.observed_break_mode must be 'nearer' or 'either', got {config.observed_break_mode!r}")
        else:
            nearer_is_j = ranges[:, :, None] <= ranges[:, None, :]
            evidence = np.where(nearer_is_j, ends[:, :, None], ends[:, None, :])
        penalty = np.where(evidence, config.discontinuity_penalty * config.observed_break_weight, penalty)
    return np.where(meet, 0.0, penalty)


def corners_at(intervals: Intervals, walls: WallSet, tolerance_rad: float) -> np.ndarray:
    """(n_i, n_w, n_w) bool: perpendicular walls j and k whose corner, ahead of the camera, lies
    within ``tolerance_rad`` of the junction before interval i (ours)."""
    junctions = intervals.edges_rad[:-1]
    n_w = len(walls.walls)
    out = np.zeros((len(junctions), n_w, n_w), bool)
    for j, a in enumerate(walls.walls):
        for k, b in enumerate(walls.walls):
            if k <= j or a.axis == b.axis:
                continue
            corner = np.zeros(2)
            corner[a.axis], corner[b.axis] = a.position_m, b.position_m
            if corner @ intervals.forward_m <= 1e-6:
                continue
            near = np.abs(junctions - intervals.angle(corner[None])[0]) < tolerance_rad
            out[near, j, k] = out[near, k, j] = True
    return out


def observed_ends(intervals: Intervals, walls: WallSet, tolerance_rad: float, low: bool = False,
                  nearest_m: float = 0.0) -> np.ndarray:
    """(n_i, n_w) bool: an end of one of wall j's segments lies at the junction before interval i.

    ``low``: the ends of its lower-part stretches (``Wall.low_segments_m``: the sides of a doorway
    under a lintel) count too. An end of an observed wall nearer than ``nearest_m`` (horizontally)
    is where the sensor stops reading it and does not count (a wall beside the camera). A reveal
    hypothesis (``Wall.side_end_m``) ends at the wall it belongs to and at its depth's end (ours).
    """
    junctions = intervals.edges_rad[:-1]
    out = np.zeros((len(junctions), len(walls.walls)), bool)
    for j, wall in enumerate(walls.walls):
        stretches = wall.segments_m + (wall.low_segments_m if low else ())
        if wall.side_end_m is not None:  # a reveal hypothesis ends where it is built to
            stretches += ((wall.side_from_m, wall.side_end_m),)
        if not stretches:
            continue
        points = np.zeros((2 * len(stretches), 2))
        points[:, wall.axis] = wall.position_m
        points[:, 1 - wall.axis] = np.ravel(stretches)
        ahead = points @ intervals.forward_m > 1e-6
        if nearest_m > 0 and not wall.blind:  # a blind wall's ends are its band's: where readings start
            ahead &= np.linalg.norm(points, axis=1) >= nearest_m
        if not ahead.any():
            continue
        angles = intervals.angle(points[ahead])
        out[:, j] = (np.abs(junctions[:, None] - angles[None]) < tolerance_rad).any(axis=1)
    return out


def solve_chain(costs: np.ndarray, transitions: np.ndarray) -> tuple[np.ndarray, float]:
    """Exact minimum of eq. (1) by the recursion of eq. (2).

    Parameters
    ----------
    costs : (n_i, n_w) float64
        f_i(j), inf for illegal labels.
    transitions : (n_i, n_w, n_w) float64
        e_i(j, k): cost of label j on interval i after label k on interval i - 1 (row 0 unused).

    Returns
    -------
    labels : (n_i,) int32
    total : float
    """
    n_i, n_w = costs.shape
    cumulative = costs[0].copy()
    back = np.zeros((n_i, n_w), np.int64)
    for i in range(1, n_i):
        candidates = transitions[i] + cumulative[None, :]  # [j, k]
        back[i] = np.argmin(candidates, axis=1)
        cumulative = costs[i] + candidates[np.arange(n_w), back[i]]
    labels = np.zeros(n_i, np.int64)
    labels[-1] = int(np.argmin(cumulative))
    total = float(cumulative[labels[-1]])
    for i in range(n_i - 1, 0, -1):
        labels[i - 1] = back[i, labels[i]]
    return labels.astype(np.int32), total


def extract_layout(depth_m: np.ndarray, intrinsics: CameraIntrinsics, planes: PlaneSet, frame: ManhattanFrame,
                   walls: WallSet, intervals: Intervals, config: LayoutConfig,
                   sensor: SensorConfig | None = None, far_floor=None) -> Layout:
    """Per-pixel best walls, interval costs and the optimal labelling (Sec. II-F).

    The sensor's disparity noise (``depth_noise_coeff_per_m``, 1/m) sets the
    band within which a pixel agrees with a wall (``pixel_band_sigmas`` of it,
    never tighter than the plane fitting's own band); its range and grazing
    angle say where a missing reading speaks against a wall. ``far_floor``
    (:class:`frame_parser.far_floor.FarFloor`, optional): pixels without depth seen in colour to
    be floor beyond the sensor's range, each counting ``far_floor_weight`` against a wall in
    front of it, and the pixels that end that floor, seen not to be floor, each counting as much
    against a wall that would leave it floor (ours: the paper's cost looks inside a wall's
    quadrilateral only).
    """
    sensor = sensor or SensorConfig()
    rotation = frame.camera_from_manhattan
    band = max(config.pixel_band_sigmas * sensor.depth_noise_coeff_per_m, planes.disparity_band)
    stride = max(config.pixel_stride, 1)
    sampled_rays = pixel_rays(intrinsics, rotation, stride)
    sampled_depth = depth_m[::stride, ::stride]
    t_image = wall_depths(sampled_rays, walls)  # (n_w, H', W')
    sampled_wall = best_wall_per_pixel(sampled_depth, sampled_rays, planes.labels[::stride, ::stride], planes, frame,
                                       walls, config, band, t_image)
    h, w = depth_m.shape
    pixel_wall = np.repeat(np.repeat(sampled_wall, stride, axis=0), stride, axis=1)[:h, :w]
    ceiling = model_ceiling(frame, walls, config)
    sampled_rays = sampled_rays.reshape(-1, 3)
    theta = ray_angles(sampled_rays, intervals.forward_m, intervals.right_m)
    t = t_image.reshape(len(walls.walls), -1)  # (n_w, N)
    inside = _between_floor_and_ceiling(t, sampled_rays[:, 2], frame.camera_height_m, ceiling)
    sampled_depth = sampled_depth.ravel().astype(np.float64)
    observed = np.where(sampled_depth > 0, 1.0 / np.where(sampled_depth > 0, sampled_depth, 1.0), 0.0)
    measurable = measurable_walls(sampled_rays, t, walls, sensor, config.missing_ramp)
    blind = [(j, _angular_extent(wall, intervals)) for j, wall in enumerate(walls.walls) if wall.blind]
    if blind:
        # In a blind band the floor would have been read: whatever blocks it is nearer than the
        # sensor reads, so a missing reading there speaks against every wall that would lie
        # farther (a wall running on into the band, nearer than that, explains it as well).
        seeing = np.array([not wall.blind for wall in walls.walls])
        # A wall met at grazing incidence returns nothing either: it explains the band as well.
        axes = np.array([wall.axis for wall in walls.walls])
        facing = (np.abs(sampled_rays[:, axes].T) / np.linalg.norm(sampled_rays, axis=1)
                  > np.cos(np.radians(sensor.grazing_angle_deg)))  # (n_w, N)
        for _, (a0, a1) in blind:
            in_band = (theta > a0) & (theta < a1)
            near_enough = seeing[:, None] & (t[:, in_band] >= sensor.min_range_m) & facing[:, in_band]
            measurable[:, in_band] = np.maximum(measurable[:, in_band], near_enough)
    penalty = pixel_penalties(sampled_wall.ravel(), observed, t, band, config, measurable)
    if walls.furniture and config.cost == "occlusion":
        behind_furniture(penalty, t, observed, planes.labels[::stride, ::stride].ravel(), walls, config)
    if far_floor is not None and config.cost == "occlusion":
        beyond = np.flatnonzero(far_floor.mask[::stride, ::stride].ravel())
        penalty[:, beyond] = config.far_floor_weight  # a wall in front of the floor seen beyond it: seen through
        face = np.flatnonzero(far_floor.face[::stride, ::stride].ravel())
        if len(face):
            down = sampled_rays[face, 2] < 0
            with np.errstate(divide="ignore"):
                to_floor = np.where(down, frame.camera_height_m / -np.where(down, sampled_rays[face, 2], -1.0), np.inf)
            floor_first = to_floor[None, :] < t[:, face]  # wall j would show this pixel as floor
            inside[:, face] |= floor_first
            penalty[:, face] = np.where(floor_first, config.far_floor_weight, penalty[:, face])
        if far_floor.face_point is not None and config.far_face_weight > 0:
            # Over a boundary point, unread up to the next reading: what stands on the floor there.
            # A wall standing on that point shows it; another shows something else there.
            point = far_floor.face_point[::stride, ::stride].ravel()
            over = np.flatnonzero(point >= 0)
            ends_m, tolerance_m = far_floor.boundary_m[point[over]], far_floor.tolerance_m[point[over]]
            own = far_floor.point_wall[point[over]]
            # The floor's colour may run on over a skirting board: the point then lies past the wall.
            skirting = config.far_face_skirting_m / max(frame.camera_height_m, 1e-6)
            for j, wall in enumerate(walls.walls):
                past = (wall.position_m - ends_m[:, wall.axis]) * np.sign(ends_m[:, wall.axis])  # > 0: wall beyond
                reach = tolerance_m[:, wall.axis]
                elsewhere = (own != j) & ((past > reach) | (past < -reach - skirting * np.abs(ends_m[:, wall.axis])))
                penalty[j, over] = np.where(elsewhere, np.maximum(penalty[j, over], config.far_face_weight), 0.0)
                inside[j, over] |= elsewhere
        if far_floor.openings is not None:
            # Seen through a doorway: a wall in front of where the floor ends that the sensor would
            # read at all (nearer than its farthest reading) is not there, as within its reliable range.
            opening_depth = far_floor.openings[::stride, ::stride].ravel()
            through = np.flatnonzero(opening_depth)
            readable = (t[:, through] <= sensor.max_range_m) & (t[:, through] < opening_depth[through])
            penalty[:, through] = np.where(readable, np.maximum(penalty[:, through], config.missing_in_range_weight),
                                           penalty[:, through])
    # A wall is a legal label on an interval only if it is in front of the camera at both end points.
    ends = intervals.direction(intervals.edges_rad)  # (n_i + 1, 2)
    in_front = np.stack([wall.position_m / np.where(np.abs(ends[:, wall.axis]) > 1e-12, ends[:, wall.axis], 1e-12) > 0
                         for wall in walls.walls], axis=1)
    legal = in_front[:-1] & in_front[1:]
    centres = 0.5 * (intervals.edges_rad[:-1] + intervals.edges_rad[1:])
    for j, (a0, a1) in blind:  # a blind wall is a hypothesis for its band only
        legal[:, j] &= (centres > a0) & (centres < a1)
    directions = intervals.direction(centres)
    for j, wall in enumerate(walls.walls):
        if wall.side_from_m is not None:  # an end face's side face runs on behind the end face only
            legal[:, j] &= behind_end_face(wall, directions)
    costs = interval_costs(theta, inside, penalty, intervals, legal)
    transitions = transition_costs(intervals, walls, config, sensor=sensor)
    labels, total = solve_chain(costs, transitions)
    spans = []
    for i, label in enumerate(labels):
        start, end = float(intervals.edges_rad[i]), float(intervals.edges_rad[i + 1])
        if spans and spans[-1][2] == label:
            spans[-1] = (spans[-1][0], end, int(label))
        else:
            spans.append((start, end, int(label)))
    return Layout(pixel_wall, costs, labels, total, tuple(spans), ceiling)


def behind_end_face(wall, directions_m: np.ndarray) -> np.ndarray:
    """(n,) bool: the rays ``directions_m`` (n, 2), Manhattan xy, meet the side-face hypothesis
    ``wall`` (``Wall.side_from_m``) behind its end face, where a side face can be -- no farther
    than ``Wall.side_depth_m`` behind it, when set (a reveal; ours)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        along = wall.position_m / directions_m[:, wall.axis] * directions_m[:, 1 - wall.axis]
    behind = np.nan_to_num(along * np.sign(wall.side_from_m), nan=-np.inf) - abs(wall.side_from_m)
    return (behind >= 0) & (behind <= (np.inf if wall.side_depth_m is None else wall.side_depth_m))


def _angular_extent(wall, intervals: Intervals) -> tuple[float, float]:
    """(lo, hi) horizontal angles of a wall's first segment's two ends, radians."""
    ends = np.zeros((2, 2))
    ends[:, wall.axis], ends[:, 1 - wall.axis] = wall.position_m, wall.segments_m[0]
    lo, hi = np.sort(intervals.angle(ends))
    return float(lo), float(hi)


def render_layout(intrinsics: CameraIntrinsics, frame: ManhattanFrame, walls: WallSet, intervals: Intervals,
                  layout: Layout) -> tuple[np.ndarray, np.ndarray]:
    """The 2.5D model rendered into the image.

    Returns
    -------
    labels : (H, W) uint16
        0 nothing, 1 floor, 2 ceiling, 10 + wall id.
    depth_m : (H, W) float32
        Depth of the model, 0 where the ray meets nothing.
    """
    h, w = intrinsics.height, intrinsics.width
    labels = np.zeros((h, w), np.uint16)
    depth = np.zeros((h, w), np.float32)
    if not layout.spans:
        return labels, depth
    starts = np.array([s[0] for s in layout.spans])
    span_wall = np.array([s[2] for s in layout.spans])
    span_position = np.array([wall.position_m for wall in walls.walls], np.float32)[span_wall]
    span_along_x = np.array([wall.axis for wall in walls.walls])[span_wall] == 0
    # A pixel's ray lies at or past a span's start angle s when sin(theta - s) >= 0 (theta and s both
    # within the field of view, less than 180 degrees wide): a cos s - f sin s >= 0 for the ray's
    # components a to the right and f forward, which are linear in the pixel's normalized (x, y). So
    # each start is one separable comparison, with no angle per pixel.
    x_n, y_n = intrinsics.normalized_grid()
    column_x, row_y = x_n[0].astype(np.float64), y_n[:, 0].astype(np.float64)
    rotation = frame.camera_from_manhattan
    right_c = rotation[:, :2] @ intervals.right_m  # a = (x, y, 1) . right_c
    forward_c = rotation[:, :2] @ intervals.forward_m
    side = np.array([np.cos(start) * right_c - np.sin(start) * forward_c for start in starts[1:]]).reshape(-1, 3)
    # Every pixel, in single precision (the rays as pixel_rays(..., dtype=np.float32) makes them).
    _render_pixels(column_x, row_y, rotation.astype(np.float32), side, span_wall, span_position, span_along_x,
                   np.float32(frame.camera_height_m), np.float32(layout.ceiling_height_m),
                   np.float32(layout.ceiling_height_m - frame.camera_height_m), labels, depth)
    return labels, depth


def show_walls_in_front(labels: np.ndarray, depth_m: np.ndarray, readings_m: np.ndarray, intrinsics: CameraIntrinsics,
                        frame: ManhattanFrame, walls: WallSet, tolerance_rel: float) -> None:
    """Where the rendered model shows an unobserved wall, readings on an observed wall in front
    show that wall (ours; in place).

    The 2.5D model gives a column one wall from floor to ceiling: through a doorway, the far wall
    beyond it (:mod:`frame_parser.far_floor`) or a backdrop face, so the lintel over the opening
    -- read, on the doorway's wall -- gets the wall behind. A pixel whose reading lies on an
    observed wall's plane (it is among that wall's pixels, ``walls.labels``, and the plane's depth
    along its ray is within ``tolerance_rel`` of the reading) and at least that fraction in front
    of the model's depth, where the model shows a backdrop or far wall, takes that wall's label and
    depth (the plane's, along the ray). An observed wall the layout chose is left alone: the
    dynamic programme weighed its readings.

    Parameters
    ----------
    labels : (H, W) uint16
        Rendered labels (:func:`render_layout`), updated.
    depth_m : (H, W) float32
        Rendered depth, updated.
    readings_m : (H, W) float32
        The frame's depth, 0 where none.
    """
    if not walls.walls:
        return
    unobserved = np.zeros(LABEL_WALL0 + len(walls.walls), bool)
    unobserved[LABEL_WALL0:] = [wall.backdrop for wall in walls.walls]
    on = walls.labels
    rows, cols = np.nonzero(_in_front_of_unobserved(on, readings_m, labels, depth_m, unobserved,
                                                    np.float32(1.0 - tolerance_rel)))
    if not len(rows):
        return
    wall = on[rows, cols]
    plane_m = _plane_depth(rows, cols, wall, intrinsics, frame, walls)
    reading = readings_m[rows, cols]
    on_plane = np.abs(plane_m - reading) <= tolerance_rel * reading
    rows, cols = rows[on_plane], cols[on_plane]
    labels[rows, cols] = LABEL_WALL0 + wall[on_plane]
    depth_m[rows, cols] = plane_m[on_plane]


def show_far_lintels(labels: np.ndarray, depth_m: np.ndarray, lintels: np.ndarray, intrinsics: CameraIntrinsics,
                     frame: ManhattanFrame, walls: WallSet) -> None:
    """Over a doorway in a wall beyond the range, the wall shows above its lintel (ours; in place).

    The floor followed through such a doorway (:func:`frame_parser.doorways.through_far_openings`)
    gives its columns the next room's wall from floor to ceiling; above the doorway's lintel
    (``lintels`` (H, W): :attr:`frame_parser.far_floor.FarFloor.lintels`) the doorway's own wall
    stands in front of it. Where the rendered model shows a wall farther along the ray than that
    wall's plane, the pixel takes its label and depth.
    """
    rows, cols = np.nonzero(lintels >= 0)
    if not len(rows):
        return
    wall = lintels[rows, cols]
    plane_m = _plane_depth(rows, cols, wall, intrinsics, frame, walls)
    shown = labels[rows, cols]
    behind = (shown >= LABEL_WALL0) & (shown != LABEL_WALL0 + wall) & (plane_m > 0) & (plane_m < depth_m[rows, cols])
    labels[rows[behind], cols[behind]] = LABEL_WALL0 + wall[behind]
    depth_m[rows[behind], cols[behind]] = plane_m[behind]


def _plane_depth(rows: np.ndarray, cols: np.ndarray, wall: np.ndarray, intrinsics: CameraIntrinsics,
                 frame: ManhattanFrame, walls: WallSet) -> np.ndarray:
    """(N,) the depth (camera z) along each pixel's ray of the plane of its ``wall`` (indices into
    ``walls.walls``), m (inf or negative where the ray does not meet it ahead)."""
    rays_m = np.stack([(cols - intrinsics.cx) / intrinsics.fx, (rows - intrinsics.cy) / intrinsics.fy,
                       np.ones(len(rows))], axis=1) @ frame.camera_from_manhattan
    axes = np.array([w.axis for w in walls.walls])[wall]
    positions = np.array([w.position_m for w in walls.walls])[wall]
    with np.errstate(divide="ignore", invalid="ignore"):
        return positions / rays_m[np.arange(len(rows)), axes]


@numba.njit(cache=True, nogil=True)
def _render_pixels(column_x, row_y, rotation, side, span_wall, span_position, span_along_x, camera_height,
                   ceiling_height, above_camera, labels, depth):  # pragma: no cover - compiled
    """Fill ``labels`` and ``depth`` (H, W) pixel by pixel; see :func:`render_layout`."""
    u, v = column_x.astype(np.float32), row_y.astype(np.float32)
    width = labels.shape[1]
    span_of = np.empty(width + 1, np.int64)
    for row in range(labels.shape[0]):
        ray_row = np.empty(3, np.float32)
        for k in range(3):
            ray_row[k] = v[row] * rotation[1, k] + rotation[2, k]
        # The last span starting at or before each column's ray (the first if none): the number of
        # starts whose test x * a >= b holds. ``column_x`` grows with the column, and so (rounding
        # is monotonic) does x * a for a > 0 (falls for a < 0): each start's test holds on a run of
        # columns from one end, found by bisection, and the counts are a running sum.
        span_of[:] = 0
        for s in range(side.shape[0]):
            bound = -(row_y[row] * side[s, 1] + side[s, 2])
            lo, hi = 0, width  # the first column of the run (a > 0) or the first past it (a <= 0)
            if side[s, 0] > 0:
                while lo < hi:
                    mid = (lo + hi) // 2
                    if column_x[mid] * side[s, 0] >= bound:
                        hi = mid
                    else:
                        lo = mid + 1
                span_of[lo] += 1
            else:
                while lo < hi:
                    mid = (lo + hi) // 2
                    if column_x[mid] * side[s, 0] >= bound:
                        lo = mid + 1
                    else:
                        hi = mid
                span_of[0] += 1
                span_of[lo] -= 1
        span = 0
        for col in range(width):
            span += span_of[col]
            ray_x = u[col] * rotation[0, 0] + ray_row[0]
            ray_y = u[col] * rotation[0, 1] + ray_row[1]
            ray_z = u[col] * rotation[0, 2] + ray_row[2]
            along = ray_x if span_along_x[span] else ray_y
            t_wall = span_position[span] / along if along != 0 else np.float32(np.inf)
            if not t_wall > np.float32(1e-6):
                t_wall = np.float32(np.inf)
            height = camera_height + t_wall * ray_z
            if np.isfinite(t_wall) and height >= 0 and height <= ceiling_height:
                labels[row, col] = 10 + span_wall[span]
                depth[row, col] = t_wall
            elif ray_z < 0:
                t_floor = -camera_height / ray_z
                if t_floor > 0 and t_floor < t_wall:
                    labels[row, col] = LABEL_FLOOR
                    depth[row, col] = t_floor
            elif ray_z > 0:
                t_ceiling = above_camera / ray_z
                if t_ceiling > 0 and t_ceiling < t_wall:
                    labels[row, col] = LABEL_CEILING
                    depth[row, col] = t_ceiling


@numba.njit(cache=True, nogil=True)
def _in_front_of_unobserved(on, readings_m, labels, depth_m, unobserved, keep):  # pragma: no cover - compiled
    """(H, W) bool: :func:`show_walls_in_front`'s candidates -- on an observed wall's pixels
    (``on`` >= 0), read, where the model shows an ``unobserved`` label (indexed by label, the
    last entry standing for any higher one), the reading nearer than ``keep`` times its depth."""
    out = np.zeros(on.shape, np.bool_)
    last = len(unobserved) - 1
    for row in range(on.shape[0]):
        for col in range(on.shape[1]):
            reading = readings_m[row, col]
            if (on[row, col] >= 0 and reading > 0 and unobserved[min(labels[row, col], last)]
                    and reading < depth_m[row, col] * keep):
                out[row, col] = True
    return out


@numba.njit(cache=True, nogil=True)
def _between_floor_and_ceiling(t, ray_z, camera_height, ceiling):  # pragma: no cover - compiled
    """(n_w, N) bool: ray n meets wall j (at depth ``t[j, n]``) between the floor and the ceiling."""
    n_walls, n = t.shape
    inside = np.empty((n_walls, n), np.bool_)
    for j in range(n_walls):
        for p in range(n):
            height = t[j, p] * ray_z[p] + camera_height
            inside[j, p] = np.isfinite(t[j, p]) and 0.0 <= height <= ceiling
    return inside
