"""Sec. II-D — candidate walls and wall segments.

A wall is an extended plane whose normal lies along the Manhattan x or y
axis and whose points have an appropriate horizontal and vertical extent
(they need not reach floor or ceiling: tall cabinets and office partitions
count; a wall so near that the image shows less than the minimum height of
it counts when it fills the image from top to bottom, the part above it too
near for the sensor to read included). Walls are infinite
planes x = c or y = c in the Manhattan frame; their *segments* are the
contiguous stretches of the wall actually observed (a wall may stop and
start, occluded or broken by a doorway). The four backdrop walls of
Sec. II-C are appended, with no segments; then (ours) the *blind* walls, two
hypotheses for each side band of the image without any reading where the
floor would have been read -- a wall nearer than the sensor reads
(:func:`blind_walls`), unobserved like the backdrop, with the band as segment.

Two tests are ours, each with a switch back to the paper: a plane we see
over is furniture (``max_free_top_fraction``), and so is a narrow plane in
front of a parallel wall that shows beyond both of its ends
(:func:`frame_parser.furniture.protrusions`) -- the paper lets tall cabinets
serve as walls, the clutter-free ground truth of a floor plan does not.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numba
import numpy as np

from frame_parser.config import WallsConfig
from frame_parser.frame import CameraIntrinsics
from frame_parser.furniture import Furniture, find_furniture
from frame_parser.manhattan import AXIS_X, AXIS_Y, ManhattanFrame
from frame_parser.planes import PlaneSet


@dataclass(frozen=True)
class Wall:
    """One wall in the Manhattan frame (camera at the origin, z up).

    Attributes
    ----------
    wall_id : int
        Index in WallSet.walls.
    axis : int
        0: the wall's normal is along Manhattan x (the wall is x = position_m); 1: along y.
    position_m : float
        Its coordinate along ``axis``, m (Manhattan frame, camera at 0).
    segments_m : tuple of (float, float)
        Observed stretches along the other horizontal axis, m, sorted.
    backdrop : bool
        Not observed: one of the four bounding-box walls, or a blind wall.
    planes : tuple of int
        PlaneSet indices it was made from.
    z_range_m : (float, float)
        Heights above the floor its points span, m.
    points : int
        Pixels it was made from.
    low_segments_m : tuple of (float, float)
        Observed stretches of its lower part (``low_band_m`` above the floor): a doorway under a
        lintel seen whole is a gap here though not in ``segments_m`` (ours: more interval end points).
    blind : bool
        A hypothesis where the image's side has no reading at all, nearer than the sensor reads
        (``walls.blind_border_px``); ``segments_m`` is the band it would fill, and the layout may
        give it no other interval (ours).
    far : bool
        A hypothesis where the floor ends on pixels without depth: beyond the sensor's range,
        where the floor seen in colour ends, or within it, on a wall the sensor missed
        (:mod:`frame_parser.far_floor`); ``segments_m`` is the stretch where it does (ours).
    side_from_m : float or None
        A hypothesis for the side face of a narrow observed wall, an end face (``walls.end_face_m``):
        the end face's coordinate along this wall, m, from which the side face runs on away from
        the camera; the layout gives it no interval nearer than that (ours).
    side_depth_m : float or None
        With ``side_from_m``: the side face ends this far behind the end face, m -- a wall's
        reveal at a doorway, its thickness (``walls.reveal_depth_m``); None: it runs on (ours).
    """

    wall_id: int
    axis: int
    position_m: float
    segments_m: tuple[tuple[float, float], ...]
    backdrop: bool
    planes: tuple[int, ...]
    z_range_m: tuple[float, float]
    points: int
    low_segments_m: tuple[tuple[float, float], ...] = ()
    blind: bool = False
    far: bool = False
    side_from_m: float | None = None
    side_depth_m: float | None = None

    @property
    def side_end_m(self) -> float | None:
        """Where a side face of limited depth (``side_depth_m``) ends along it, m; else None."""
        if self.side_from_m is None or self.side_depth_m is None:
            return None
        return self.side_from_m + float(np.sign(self.side_from_m)) * self.side_depth_m

    @property
    def normal_m(self) -> np.ndarray:
        """(3,) unit normal toward the camera, Manhattan frame."""
        normal = np.zeros(3)
        normal[self.axis] = -np.sign(self.position_m) if self.position_m != 0 else 1.0
        return normal

    @property
    def offset_m(self) -> float:
        """d in n . p = d (Manhattan or camera frame: they share the origin), m; negative."""
        return float(self.normal_m[self.axis] * self.position_m)

    def normal_c(self, camera_from_manhattan: np.ndarray) -> np.ndarray:
        """(3,) the normal in the camera frame."""
        return camera_from_manhattan @ self.normal_m


@dataclass(frozen=True)
class WallSet:
    """Result of Sec. II-D: observed walls first, then the four backdrop walls."""

    walls: tuple[Wall, ...]
    labels: np.ndarray
    """(H, W) int32 wall index of each pixel whose plane became a wall, -1 elsewhere."""
    furniture: tuple["Furniture", ...] = ()
    """The planes the furniture rule took for furniture, each with the wall seen behind it (ours)."""

    @property
    def observed(self) -> tuple[Wall, ...]:
        return tuple(w for w in self.walls if not w.backdrop)


def find_walls(depth_m: np.ndarray, intrinsics: CameraIntrinsics, planes: PlaneSet, frame: ManhattanFrame,
               config: WallsConfig, points_c: np.ndarray | None = None, near_m: float = 0.0,
               far_m: float = 0.0, rgb: np.ndarray | None = None) -> WallSet:
    """Walls and their segments (Sec. II-D), plus the backdrop (Sec. II-C).

    ``points_c`` (H, W, 3), the back-projected depth: points are gathered from it if
    given, else back-projected at just the pixels that need them (the same values).
    ``near_m``: the sensor's nearest reading (depth), m; 0 turns ``config.unseen_near`` off.
    ``far_m``: the farthest depth it reads reliably, m; with ``near_m`` it decides where a band
    without readings is a blind wall (``config.blind_border_px``; 0 turns that off).
    ``rgb`` (H, W, 3) uint8: the colour image, for the furniture rule's colour test
    (``config.protrusion_flush_colour``); None turns that test off.
    """
    h, w = depth_m.shape
    labels = np.full((h, w), -1, np.int32)
    if not frame.found:
        return WallSet((), labels)
    if points_c is None:
        def points_at(pixels: np.ndarray) -> np.ndarray:
            return intrinsics.backproject_pixels(depth_m, pixels)
    else:
        def points_at(pixels: np.ndarray) -> np.ndarray:
            return points_c.reshape(-1, 3)[pixels]
    rotation = frame.camera_from_manhattan
    height = frame.camera_height_m
    unseen_near = config.unseen_near and near_m > 0
    step = 2  # wall statistics from every 2nd pixel of a plane (its label mask keeps all of them)

    # Pixels of every wall-oriented plane at once: one sort of their labels, then slices.
    oriented = np.isin(frame.plane_axis, (AXIS_X, AXIS_Y))
    # Each plane's pixels in raster order, planes one after another: plane k's are order[bounds[k]:bounds[k + 1]].
    order, bounds = _pixels_by_label(planes.labels.ravel(), oriented)
    pieces = []  # (axis, position, plane index, pixel indices, coordinates)
    for k in range(len(planes.planes)):
        axis = int(frame.plane_axis[k])
        if axis not in (AXIS_X, AXIS_Y):
            continue
        pixels = order[bounds[k]:bounds[k + 1]]
        coords = points_at(pixels[::step]) @ rotation  # (N / step, 3), Manhattan frame
        pieces.append((axis, float(np.median(coords[:, axis])), k, pixels, coords))
    pieces.sort(key=lambda p: -len(p[4]))
    groups: list[list] = []
    for piece in pieces:
        for group in groups:
            lead = group[0]
            if lead[0] == piece[0] and np.sign(lead[1]) == np.sign(piece[1]) and abs(lead[1] - piece[1]) < config.merge_offset_m:
                group.append(piece)
                break
        else:
            groups.append([piece])

    origin: list[int] = []  # per wall: the group it came from (split apart along it: ``split_gap_m``)
    if config.split_gap_m > 0:
        groups, group_of = _split_along(groups, config.split_gap_m)
    else:
        group_of = list(range(len(groups)))
    walls = []
    at_border: dict[int, tuple[bool, bool]] = {}  # wall index -> its (first, last) end is cut by the image's side
    at_bottom: set[int] = set()  # wall indices the image's bottom border cuts
    lintel: dict[int, float] = {}  # wall index -> share of its columns under a lintel (narrow walls only)
    runs: list[tuple[np.ndarray, np.ndarray]] = []  # per wall: its points' positions along it, all and low
    for group, group_id in zip(groups, group_of):
        axis = group[0][0]
        coords = np.concatenate([p[4] for p in group])
        z0, z1 = np.percentile(coords[:, 2] + height, [2, 98])
        run = coords[:, 1 - axis]
        r0, r1 = np.percentile(run, [1, 99])
        if r1 - r0 < config.min_width_m or (z1 < config.min_top_m and not unseen_near):
            continue
        mask = np.zeros(h * w, bool)
        mask[np.concatenate([p[3] for p in group])] = True
        mask = mask.reshape(h, w)
        position = group[0][1] if len(group) == 1 else float(np.median(coords[:, axis]))  # one plane: its median
        spans = spans_image_height(mask)
        if unseen_near and (z1 < config.min_top_m or (z1 - z0 < config.min_height_m and not spans)):
            unseen = unseen_near_top(mask, depth_m, intrinsics, rotation, axis, position, near_m)
            if unseen is not None:
                z1, spans = max(z1, height + unseen[0]), spans or unseen[1]
        if (config.side_cut_top_m > 0 and z1 >= config.side_cut_top_m and (z1 < config.min_top_m or not spans)
                and top_at_side(mask)):
            # The image's side, not the wall, bounds its top (ours); its bottom too when the image's
            # bottom cuts it.
            z1, spans = max(z1, config.min_top_m), spans or bool(mask[-3:].any())
        # The image's bottom cutting it, its height goes on below the view (a wall beside the camera; ours).
        cut_below = config.bottom_cut_height and bool(mask[-3:].any())
        short = z1 - z0 < config.min_height_m and not spans and not cut_below
        if (short and z1 >= config.min_top_m and config.over_clutter_share > 0 and mask[:3].any()
                and _front_below(mask, depth_m, points_at, rotation, axis, position, config)
                >= config.over_clutter_share):
            short = False  # seen from the image's top down to what stands before it (ours)
        if z1 < config.min_top_m or short:
            continue
        band = _over_top(mask, depth_m, points_at, rotation, axis, position, config)  # seen over / under a lintel
        if _free_share(band, config) > config.max_free_top_fraction:
            continue
        segments = wall_segments(run, config, weight=step)
        if not segments:  # a narrow wall (a door jamb seen at a slant): its one short stretch is its segment
            segments = wall_segments(run, config, weight=step, min_length_m=config.min_width_m)
        if not segments:
            continue
        above_floor = coords[:, 2] + height
        low = (above_floor >= config.low_band_m[0]) & (above_floor <= config.low_band_m[1])
        index = len(walls)
        labels[mask] = index
        if config.protrusion_lintel_share > 0 and r1 - r0 <= max(config.protrusion_unlike_m[0],
                                                                  config.protrusion_width_m[1]):
            lintel[index] = _lintel_share(band, config, None if frame.ceiling_height_m is None
                                          else frame.ceiling_height_m - height)
        if config.protrusion_edge_floor_m >= 0:
            at_border[index] = ends_at_image_border(mask, segments, axis, position, rotation,
                                                   config.protrusion_border_px)
            if mask[-3:].any():
                at_bottom.add(index)
        walls.append(Wall(index, axis, position, segments, False, tuple(sorted(p[2] for p in group)),
                          (float(z0), float(z1)), int(sum(len(p[3]) for p in group)),
                          wall_segments(run[low], config, weight=step)))
        runs.append((run, run[low]))
        origin.append(group_id)
    kept = list(range(len(walls)))
    faces: tuple[Furniture, ...] = ()
    if config.protrusion_width_m[1] > 0:
        furniture, faces = find_furniture(walls, labels, [run for run, _ in runs], origin, at_border, at_bottom,
                                          lintel, rgb, frame.ceiling_height_m, config)
        if furniture:
            walls, labels = _without(walls, labels, furniture)
            kept = [k for k in kept if k not in furniture]
    if config.split_gap_m > 0:  # what the furniture rule kept of one group is one wall again
        walls, labels, runs = _rejoin(walls, labels, [runs[k] for k in kept], [origin[k] for k in kept])
        kept = list(range(len(walls)))
    if config.segment_end_percentile >= 0:
        q = config.segment_end_percentile
        walls = [dataclasses.replace(wall, segments_m=ends_at_points(wall.segments_m, runs[k][0], q),
                                     low_segments_m=ends_at_points(wall.low_segments_m, runs[k][1], q))
                 for wall, k in zip(walls, kept)]
    x0, x1, y0, y1 = frame.backdrop_m
    top = frame.ceiling_height_m or height
    for axis, position in ((AXIS_X, x0), (AXIS_X, x1), (AXIS_Y, y0), (AXIS_Y, y1)):
        if abs(position) < 1e-3 or coincides_with_observed(axis, position, walls, config.backdrop_merge_rel,
                                                                 config.backdrop_merge_m):
            continue
        walls.append(Wall(len(walls), axis, float(position), (), True, (), (0.0, float(top)), 0))
    if config.blind_border_px > 0 and near_m > 0 and far_m > near_m and walls:
        for axis, position, segment in blind_walls(depth_m, intrinsics, rotation, height, near_m, far_m,
                                                    config.blind_border_px, config.blind_missing_share,
                                                    all_rows=config.blind_all_rows, inner=config.blind_inner):
            walls, position = _blind_takes_face(walls, axis, position, config.blind_merge_m)
            walls.append(Wall(len(walls), axis, position, (segment,), True, (), (0.0, float(top)), 0, blind=True))
    if config.end_face_m > 0:
        walls = walls + _side_faces(walls, labels, rotation, config, top, depth_m, intrinsics)
    return WallSet(tuple(walls), labels, faces)


def _side_faces(walls: list[Wall], labels: np.ndarray, camera_from_manhattan: np.ndarray, config: WallsConfig,
                top_m: float, depth_m: np.ndarray | None = None, intrinsics: CameraIntrinsics | None = None
                ) -> list[Wall]:
    """Hypothesis walls for the side faces of the observed walls no wider than ``end_face_m``
    (``WallsConfig.end_face_m``; ``top_m`` their top above the floor): each one's face at right
    angles through its end nearer the camera along it (none where the camera stands between its
    ends, or where the image's side cuts either end: ``labels`` (H, W) the walls' pixels), unless an
    observed wall lies there already (``backdrop_merge_rel``). With ``reveal_depth_m``, a wider
    wall has one too, ``reveal_depth_m`` deep, its reveal, where the image's side does not cut that
    end and the view goes on past it (:func:`free_beyond_end` at least ``reveal_free_share``;
    ``depth_m`` (H, W) the frame's depth, m, and ``intrinsics`` for it; None: no reveals)."""
    out: list[Wall] = []
    observed = [wall for wall in walls if not wall.backdrop and wall.segments_m]
    for wall in observed:
        s0, s1 = wall.segments_m[0][0], wall.segments_m[-1][1]
        narrow = s1 - s0 <= config.end_face_m
        if not (narrow or config.reveal_depth_m > 0) or s0 <= 0.0 <= s1:
            continue
        position = s0 if s0 > 0 else s1
        mask = labels == wall.wall_id
        cut = ends_at_image_border(mask, wall.segments_m, wall.axis, wall.position_m, camera_from_manhattan, 3)
        if narrow and any(cut):  # the image's side, not the wall's end, may bound it: not known narrow
            continue
        if not narrow and (cut[0 if s0 > 0 else 1] or depth_m is None  # a reveal where the image's side cuts: unknown
                           or free_beyond_end(mask, depth_m, intrinsics, camera_from_manhattan, wall, position)
                           < config.reveal_free_share):
            continue  # (or beyond that end something nearer hides it: an end by occlusion, not the wall's)
        axis = 1 - wall.axis
        if abs(position) < 1e-3 or coincides_with_observed(axis, position, observed, config.backdrop_merge_rel,
                                                               config.backdrop_merge_m):
            continue
        out.append(Wall(len(walls) + len(out), axis, float(position), (), True, (), (0.0, float(top_m)), 0,
                        side_from_m=float(wall.position_m), side_depth_m=None if narrow else config.reveal_depth_m))
    return out


def free_beyond_end(mask: np.ndarray, depth_m: np.ndarray, intrinsics: CameraIntrinsics,
                    camera_from_manhattan: np.ndarray, wall: Wall, end_m: float, band_px: tuple[int, int] = (3, 10),
                    margin_rel: float = 0.05) -> float:
    """The share of the pixels just beyond a wall's end in the image (``band_px`` columns past its
    pixels' edge on that side, in every row it has pixels; ``mask`` (H, W) bool) that read nothing
    or read farther than the wall's plane along their rays (by ``margin_rel``): beyond a wall's
    own end the view goes on past it, beyond an end where something stands in front of it, it
    does not (ours). ``end_m``: the end's coordinate along the wall, m."""
    w = mask.shape[1]
    rows = np.flatnonzero(mask.any(axis=1))
    if not len(rows):
        return 0.0
    ends_m = np.zeros((2, 3))  # this end, then the other
    ends_m[:, wall.axis] = wall.position_m
    ends_m[0, 1 - wall.axis] = end_m
    ends_m[1, 1 - wall.axis] = wall.segments_m[-1][1] if end_m == wall.segments_m[0][0] else wall.segments_m[0][0]
    ends_c = ends_m @ camera_from_manhattan.T  # at the camera's height: only the image column matters
    if not np.all(ends_c[:, 2] > 1e-6):
        return 0.0
    end_right = ends_c[0, 0] / ends_c[0, 2] > ends_c[1, 0] / ends_c[1, 2]
    sub = mask[rows]
    edge = (w - 1 - np.argmax(sub[:, ::-1], axis=1)) if end_right else np.argmax(sub, axis=1)
    offsets = np.arange(band_px[0], band_px[1] + 1)
    cols = edge[:, None] + (offsets if end_right else -offsets)[None, :]
    rr = np.broadcast_to(rows[:, None], cols.shape)
    inside = (cols >= 0) & (cols < w)
    rr, cols = rr[inside], cols[inside]
    if not len(cols):
        return 0.0
    rays_m = np.stack([(cols - intrinsics.cx) / intrinsics.fx, (rr - intrinsics.cy) / intrinsics.fy,
                       np.ones(len(cols))], axis=1) @ camera_from_manhattan
    with np.errstate(divide="ignore", invalid="ignore"):
        plane = wall.position_m / rays_m[:, wall.axis]
    reading = depth_m[rr, cols]
    beyond = (reading <= 0) | ~(plane > 0) | (reading > plane * (1.0 + margin_rel))
    return float(beyond.mean())


def _blind_takes_face(walls: list[Wall], axis: int, position_m: float, merge_m: float) -> tuple[list[Wall], float]:
    """A backdrop face within ``merge_m`` of a blind wall at ``position_m``, parallel, is the same
    wall: it leaves ``walls`` (the rest renumbered) and the blind wall takes its position -- where
    the readings put it; two hypotheses for one wall split its pixels between them (ours)."""
    same = [k for k, wall in enumerate(walls) if wall.backdrop and not wall.blind and wall.axis == axis
            and np.sign(wall.position_m) == np.sign(position_m) and abs(wall.position_m - position_m) <= merge_m]
    if not same:
        return walls, position_m
    k = same[0]
    return [dataclasses.replace(w, wall_id=j) for j, w in enumerate(walls[:k] + walls[k + 1:])], walls[k].position_m


def blind_walls(depth_m: np.ndarray, intrinsics: CameraIntrinsics, camera_from_manhattan: np.ndarray,
                camera_height_m: float, near_m: float, far_m: float, min_px: int, missing_share: float,
                closeness: float = 0.8, min_across: float = 0.2,
                all_rows: bool = True, inner: bool = True) -> list[tuple[int, float, tuple[float, float]]]:
    """Hypothesis walls where a side of the image has no readings though the floor would (ours).

    A column without readings from top to bottom, whose bottom pixel's ray
    would meet the floor within ``[near_m, far_m]``, looks at something nearer
    than the sensor reads: a camera in a doorway, a wall's end beside it. For
    each band of such columns, at least ``min_px`` wide, that reaches the
    image's left or right side -- or, with ``inner``, lies between columns
    with readings (a door's frame close by) -- one wall per axis is placed where the band's
    rays meet it no farther than ``closeness`` x ``near_m`` (the band's ray
    nearest to running along it decides), skipped where its rays run within
    ``min_across`` (the sine) of along it; its segment runs between the
    band's two edge rays, in the image's middle row, or with ``all_rows`` in
    its top, middle and bottom rows (a pitched camera's columns sweep other
    angles there; ours).

    Returns
    -------
    list of (axis, position_m, (s0, s1))
    """
    h, w = depth_m.shape
    blind = (depth_m > 0).sum(axis=0) <= missing_share * h
    if not blind.any():
        return []  # the common case
    x_n, y_n = intrinsics.normalized_pixels()
    rays_m = np.stack([x_n[(h - 1) * w:], y_n[(h - 1) * w:], np.ones(w)], 1) @ camera_from_manhattan  # bottom row
    with np.errstate(divide="ignore", invalid="ignore"):
        floor_depth = np.where(rays_m[:, 2] < 0, camera_height_m / -rays_m[:, 2], np.inf)
    blind &= (floor_depth >= near_m) & (floor_depth <= far_m)
    # Runs of blind columns [c0, c1): the image's left side's, its right side's, then (``inner``)
    # those with readings on both sides -- a door's frame passing close by (ours).
    edges = np.flatnonzero(np.diff(np.concatenate([[0], blind.astype(np.int8), [0]])))
    runs = [(int(c0), int(c1)) for c0, c1 in zip(edges[::2], edges[1::2])]
    bands = ([r for r in runs if r[0] == 0] + [r for r in runs if r[1] == w and r[0] > 0]
             + ([r for r in runs if 0 < r[0] and r[1] < w] if inner else []))
    out = []
    for c0, c1 in bands:
        if c1 - c0 < min_px:
            continue
        row = h // 2
        band = np.stack([x_n[row * w + c0:row * w + c1], y_n[row * w + c0:row * w + c1], np.ones(c1 - c0)], 1)
        band_m = band @ camera_from_manhattan
        horizontal = np.linalg.norm(band_m[:, :2], axis=1)
        for axis in (AXIS_X, AXIS_Y):
            across = band_m[:, axis]
            if not (np.all(across > 0) or np.all(across < 0)) or np.min(np.abs(across) / horizontal) < min_across:
                continue
            position = float(np.sign(across[0]) * closeness * near_m * np.min(np.abs(across)))
            along = position / across * band_m[:, 1 - axis]  # where the band's rays meet it, along it
            if all_rows:
                # Under a pitched or rolled camera the band's columns sweep other angles at the image's
                # top and bottom than at its middle: its segment spans those rows' rays too.
                rim = np.concatenate([np.arange(c0, c1) + r * w for r in (0, h - 1)])
                rim_m = np.stack([x_n[rim], y_n[rim], np.ones(len(rim))], 1) @ camera_from_manhattan
                rim_m = rim_m[rim_m[:, axis] * np.sign(position) > 1e-9]  # rays that meet it
                along = np.concatenate([along, position / rim_m[:, axis] * rim_m[:, 1 - axis]])
            out.append((axis, position, (float(along.min()), float(along.max()))))
    return out


def coincides_with_observed(axis: int, position_m: float, walls: list[Wall], tolerance_rel: float,
                            tolerance_m: float = 0.0) -> bool:
    """A backdrop face at ``position_m`` is an observed wall of ``walls``: parallel, on the same side
    of the camera, within ``tolerance_rel`` of its distance (ours).

    The box face lies at the farthest point, the wall at its points' median: at range r they
    differ by about 1.5 % of r (disparity noise), other walls by 5 % and more. Within
    ``tolerance_m`` they are the same wall at any range (a wall beside the camera).
    """
    tolerance = max(tolerance_rel * abs(position_m), tolerance_m)
    return any(w.axis == axis and np.sign(w.position_m) == np.sign(position_m)
               and abs(w.position_m - position_m) <= tolerance for w in walls)


def ends_at_image_border(mask: np.ndarray, segments: tuple[tuple[float, float], ...], axis: int, position_m: float,
                         camera_from_manhattan: np.ndarray, border_px: int = 3) -> tuple[bool, bool]:
    """(first, last): the image's left or right border cuts the wall at its first / last segment end.

    ``mask`` (H, W) bool holds the wall's pixels; its ends are the first segment's start and the
    last segment's end along the wall, which of them lies left in the image is read off their
    projections.
    """
    left, right = bool(mask[:, :border_px].any()), bool(mask[:, -border_px:].any())
    if not (left or right):
        return (False, False)
    ends_m = np.zeros((2, 3))
    ends_m[:, axis] = position_m
    ends_m[:, 1 - axis] = (segments[0][0], segments[-1][1])
    ends_c = ends_m @ camera_from_manhattan.T  # at the camera's height: only the image column matters
    if not np.all(ends_c[:, 2] > 1e-6):
        return (False, False)
    first_left = ends_c[0, 0] / ends_c[0, 2] < ends_c[1, 0] / ends_c[1, 2]
    return ((left and first_left) or (right and not first_left), (right and first_left) or (left and not first_left))


def _split_along(groups: list[list], gap_m: float) -> tuple[list[list], list[int]]:
    """Each group of aligned planes split where its planes' extents along it leave a gap wider
    than ``gap_m``: a cabinet's face and a desk's front 3 m apart on one line are two things for
    the furniture rule (ours). Returns the pieces and, per piece, its group's index."""
    out, group_of = [], []
    for g, group in enumerate(groups):
        axis = group[0][0]
        spans = []
        for piece in group:
            along = piece[4][:, 1 - axis]
            lo, hi = np.percentile(along, [1, 99]) if len(along) else (0.0, 0.0)
            spans.append((float(lo), float(hi), piece))
        spans.sort(key=lambda span: span[0])
        clusters = [[spans[0]]]
        for span in spans[1:]:
            if span[0] - max(c[1] for c in clusters[-1]) > gap_m:
                clusters.append([span])
            else:
                clusters[-1].append(span)
        for cluster in clusters:
            # The group's largest plane leads (its position stands for a one-plane wall).
            out.append(sorted((c[2] for c in cluster), key=lambda piece: -len(piece[4])))
            group_of.append(g)
    return out, group_of


def _rejoin(walls: list[Wall], labels: np.ndarray, runs: list[tuple[np.ndarray, np.ndarray]], origin: list[int]
            ) -> tuple[list[Wall], np.ndarray, list[tuple[np.ndarray, np.ndarray]]]:
    """Walls of one group (``origin``) merged back into one: segments, planes, heights and points
    pooled, position weighted by points; renumbered, with their pixel labels and runs to match."""
    order: dict[int, list[int]] = {}
    for i, g in enumerate(origin):
        order.setdefault(g, []).append(i)
    merged, merged_runs = [], []
    lookup = np.full(len(walls) + 1, -1, np.int32)  # the last entry maps -1 to -1
    for members in sorted(order.values()):
        index = len(merged)
        lookup[members] = index
        if len(members) == 1:
            merged.append(dataclasses.replace(walls[members[0]], wall_id=index))
            merged_runs.append(runs[members[0]])
            continue
        parts = [walls[i] for i in members]
        weights = np.array([max(w.points, 1) for w in parts], float)
        merged.append(dataclasses.replace(
            parts[0], wall_id=index,
            position_m=float(np.average([w.position_m for w in parts], weights=weights)),
            segments_m=tuple(sorted(s for w in parts for s in w.segments_m)),
            low_segments_m=tuple(sorted(s for w in parts for s in w.low_segments_m)),
            planes=tuple(sorted(p for w in parts for p in w.planes)),
            z_range_m=(min(w.z_range_m[0] for w in parts), max(w.z_range_m[1] for w in parts)),
            points=int(sum(w.points for w in parts))))
        merged_runs.append((np.concatenate([runs[i][0] for i in members]),
                            np.concatenate([runs[i][1] for i in members])))
    return merged, lookup[labels], merged_runs


def _without(walls: list[Wall], labels: np.ndarray, dropped: set[int]) -> tuple[list[Wall], np.ndarray]:
    """The walls minus ``dropped``, renumbered, and their pixel labels to match (-1 for the dropped)."""
    kept = [w for w in walls if w.wall_id not in dropped]
    lookup = np.full(len(walls) + 1, -1, np.int32)  # old index -> new; the last entry maps -1 to -1
    for new, wall in enumerate(kept):
        lookup[wall.wall_id] = new
    labels = lookup[labels]
    return [dataclasses.replace(w, wall_id=i) for i, w in enumerate(kept)], labels


def wall_segments(run_m: np.ndarray, config: WallsConfig, weight: float = 1.0,
                  min_length_m: float | None = None) -> tuple[tuple[float, float], ...]:
    """Contiguous stretches of positions along a wall (histogram, small gaps closed).

    A stretch runs from its first bin's lower edge to its last bin's upper edge (up to ``bin_m``
    beyond its points; :func:`ends_at_points` moves the ends onto them).
    ``weight``: pixels each position stands for (the positions may be a sample);
    ``min_length_m``: shorter stretches are dropped (``config.min_segment_m`` if None).
    """
    min_length_m = config.min_segment_m if min_length_m is None else min_length_m
    if len(run_m) == 0:
        return ()
    lo = np.floor(run_m.min() / config.bin_m)
    bins = (np.floor(run_m / config.bin_m) - lo).astype(np.int64)
    occupied = np.bincount(bins) * weight >= config.min_bin_points
    segments = []
    gap_bins = int(round(config.max_gap_m / config.bin_m))
    start, last = None, None
    for b in np.flatnonzero(occupied):
        if start is None:
            start = last = b
        elif b - last - 1 <= gap_bins:
            last = b
        else:
            segments.append((start, last))
            start = last = b
    if start is not None:
        segments.append((start, last))
    out = []
    for a, b in segments:
        s0, s1 = (lo + a) * config.bin_m, (lo + b + 1) * config.bin_m
        if s1 - s0 >= min_length_m:
            out.append((float(s0), float(s1)))
    return tuple(out)


def ends_at_points(segments: tuple[tuple[float, float], ...], run_m: np.ndarray, percentile: float
                   ) -> tuple[tuple[float, float], ...]:
    """Segments moved in to where their points end: the ``percentile`` and 100 minus it of the
    positions within each (against stray points), not its bins' outer edges (ours).

    A segment from :func:`wall_segments` reaches up to one bin beyond its points at each end, and
    its ends become interval end points: at a doorway or a jamb 5 cm at 3 m moved a corner by
    5-10 px. The walls' own rules (furniture, jambs) keep the bins' ends they were set for.
    """
    out = []
    for s0, s1 in segments:
        inside = run_m[(run_m >= s0) & (run_m <= s1)]
        if len(inside):
            s0, s1 = np.percentile(inside, [percentile, 100.0 - percentile])
        out.append((float(s0), float(s1)))
    return tuple(out)


def free_top_fraction(mask: np.ndarray, depth_m: np.ndarray, points_at: Callable[[np.ndarray], np.ndarray],
                      camera_from_manhattan: np.ndarray, axis: int, position: float, config: WallsConfig,
                      band_px: tuple[int, int] = (3, 10)) -> float:
    """Share of a plane's image columns in which we see over its top edge.

    ``points_at`` maps flat pixel indices (...) to their camera-frame points (..., 3).

    In each column the plane occupies, the pixels 3 to 10 rows above its
    topmost pixel are examined; the column is *free* when most of them have
    depth and lie more than ``free_top_margin_m`` behind the plane. Columns
    whose plane pixels reach the top of the image are bounded by the image,
    not free. A wall meets the ceiling (nearer than the wall there) or leaves
    the image; a cabinet, a partition or a person leaves the wall behind it in
    view.
    """
    return _free_share(_over_top(mask, depth_m, points_at, camera_from_manhattan, axis, position, config, band_px),
                       config)


def _front_below(mask, depth_m, points_at, camera_from_manhattan, axis, position, config, band_px=(3, 10)) -> float:
    """Share of a plane's columns whose band under its lowest pixel is read in front of it (most of
    the band's rows): a wall seen over furniture that hides its lower part (ours)."""
    h = mask.shape[0]
    columns = np.flatnonzero(mask.any(axis=0))
    if len(columns) == 0:
        return 0.0
    bottom = h - 1 - np.argmax(mask[::-1, columns], axis=0)
    near, far = band_px
    examined = bottom + far < h
    if not examined.any():
        return 0.0
    cols = columns[examined]
    rows = bottom[examined][None, :] + np.arange(near, far + 1)[:, None]
    depth, plane_depth, _ = _band_depths(depth_m, points_at, camera_from_manhattan, axis, position, rows, cols)
    front = (depth > 0) & (depth < plane_depth - config.free_top_margin_m) & (plane_depth > 0)
    return float((front.mean(axis=0) > 0.5).sum() / len(columns))


def _free_share(band, config: WallsConfig) -> float:
    """:func:`free_top_fraction` from the band :func:`_over_top` gave."""
    if band is None:
        return 0.0
    behind, read, n_columns, _ = band
    if config.free_top_of_read:
        # Most of the band's readings lie behind, and a quarter of it at least is read: a wall behind
        # in the sensor's dropout ramp leaves gaps that are no evidence either way.
        counts = read.sum(axis=0)
        free = (behind.sum(axis=0) > 0.5 * counts) & (counts >= 0.25 * len(read))
    else:
        free = behind.mean(axis=0) > 0.5
    return float(free.sum() / n_columns)


def lintel_fraction(mask: np.ndarray, depth_m: np.ndarray, points_at: Callable[[np.ndarray], np.ndarray],
                    camera_from_manhattan: np.ndarray, axis: int, position: float, config: WallsConfig,
                    ceiling_z_m: float | None = None, band_px: tuple[int, int] = (3, 10)) -> float:
    """Share of a plane's image columns in which what lies just over its top edge is no farther than
    the plane (within ``free_top_margin_m``) and under the ceiling: most of the band above read,
    and read there -- a lintel over a doorway's side, where furniture leaves the wall behind it in
    view, or the ceiling close over it (ours).

    ``ceiling_z_m``: the ceiling's height above the camera, m (None: unknown; no test). The same
    band as :func:`free_top_fraction`; columns whose top it cannot examine count as not.
    """
    return _lintel_share(_over_top(mask, depth_m, points_at, camera_from_manhattan, axis, position, config,
                                   band_px), config, ceiling_z_m)


def _lintel_share(band, config: WallsConfig, ceiling_z_m: float | None) -> float:
    """:func:`lintel_fraction` from the band :func:`_over_top` gave."""
    if band is None:
        return 0.0
    behind, read, n_columns, z_m = band
    front = read & ~behind
    if ceiling_z_m is not None:
        front &= z_m < ceiling_z_m - 2 * config.free_top_margin_m
    counts = read.sum(axis=0)
    covered = (front.sum(axis=0) > 0.5 * counts) & (counts >= 0.5 * len(read))
    return float(covered.sum() / n_columns)


def _band_depths(depth_m, points_at, camera_from_manhattan, axis, position, rows, cols):
    """A band of pixels (``rows`` (band, C), ``cols`` (C,)) beside a plane's edge: their readings,
    the plane's own depth along their rays, and their points (band, C, 3), Manhattan frame, m."""
    w = depth_m.shape[1]
    depth = depth_m[rows, cols[None, :]]
    points_m = points_at(rows * w + cols[None, :]) @ camera_from_manhattan  # (band, C, 3)
    along = points_m[..., axis] / np.where(depth > 0, depth, 1.0)  # ray component per unit depth
    with np.errstate(divide="ignore", invalid="ignore"):
        plane_depth = position / along
    return depth, plane_depth, points_m


def _over_top(mask, depth_m, points_at, camera_from_manhattan, axis, position, config, band_px=(3, 10)):
    """The band over a plane's top edge (:func:`free_top_fraction`): per examined column, which of its
    pixels lie behind the plane and which are read, (band, C) bool each, the plane's column count,
    and the pixels' heights above the camera, (band, C) m; None when no column is examined."""
    columns = np.flatnonzero(mask.any(axis=0))
    if len(columns) == 0:
        return None
    top = np.argmax(mask[:, columns], axis=0)
    near, far = band_px
    examined = top >= far
    if config.free_top_of_read and len(columns) > 1:
        # Over its top, not past its side: where the plane's upper edge climbs steeper than 45 degrees it
        # is a vertical edge seen at a slant (a wall's end beside a doorway), and above it lies what is beyond.
        examined &= np.abs(np.gradient(top.astype(np.float64), columns)) <= 1.0
    if not examined.any():
        return None
    cols = columns[examined]
    rows = top[examined][None, :] - np.arange(near, far + 1)[:, None]  # (band, C)
    depth, plane_depth, points_m = _band_depths(depth_m, points_at, camera_from_manhattan, axis, position, rows, cols)
    read = depth > 0
    behind = read & (depth > plane_depth + config.free_top_margin_m) & (plane_depth > 0)
    return behind, read, len(columns), points_m[..., 2]


def unseen_near_top(mask: np.ndarray, depth_m: np.ndarray, intrinsics: CameraIntrinsics,
                    camera_from_manhattan: np.ndarray, axis: int, position_m: float, near_m: float,
                    tolerance: float = 1.15, border_px: int = 3, empty_share: float = 0.05
                    ) -> tuple[float, bool] | None:
    """Where a wall goes on above its seen part, too near for the sensor to read (ours).

    A camera that stands close to a wall reads only the part of it beyond the
    sensor's nearest depth ``near_m``: the rows above its pixels are empty.
    In each column of ``mask`` whose pixels above the wall's topmost one are
    (all but ``empty_share``) without depth, and where the plane x or y =
    ``position_m`` lies, along the rays just above that pixel and at the
    image's top row, nearer than ``tolerance`` x ``near_m``, the wall is taken
    to go on to the image's top.

    Returns
    -------
    (height_m, spans) or None
        The highest such point's height relative to the camera, m (Manhattan
        z), and whether in such a column the wall's pixels also reach the
        image's bottom rows; None when no column qualifies.
    """
    w = mask.shape[1]
    columns = np.flatnonzero(mask.any(axis=0))
    top = np.argmax(mask[:, columns], axis=0)
    keep = top >= border_px
    columns, top = columns[keep], top[keep]
    if len(columns) == 0:
        return None
    readings_above = np.cumsum(depth_m[:, columns] > 0, axis=0)[top - 1, np.arange(len(columns))]
    empty = readings_above <= empty_share * top
    x_n, y_n = intrinsics.normalized_pixels()
    heights, reaching = [], []
    for row in (top - 1, np.zeros_like(top)):  # just above the wall's top pixel, and the image's top row
        rays_m = np.stack([x_n[row * w + columns], y_n[row * w + columns], np.ones(len(columns))], 1) @ camera_from_manhattan
        with np.errstate(divide="ignore", invalid="ignore"):
            depth = position_m / rays_m[:, axis]  # rays have unit z: the parameter is the depth
        reaching.append((depth > 0) & (depth < tolerance * near_m))
        heights.append(depth * rays_m[:, 2])
    qualifies = empty & reaching[0] & reaching[1]
    if not qualifies.any():
        return None
    bottom = mask[-border_px:, columns].any(axis=0)
    return float(heights[1][qualifies].max()), bool((qualifies & bottom).any())


def top_at_side(mask: np.ndarray, border_px: int = 3) -> bool:
    """The plane's topmost pixels lie at the image's left or right side: the side border, not
    the plane's top edge, bounds it there (a wall's end beside the camera, seen up to the
    image's side; ours)."""
    rows = np.flatnonzero(mask.any(axis=1))
    if not len(rows):
        return False
    top = mask[rows[0]]
    return bool(top[:border_px].any() or top[-border_px:].any())


def spans_image_height(mask: np.ndarray, border_px: int = 3) -> bool:
    """The plane's pixels run from the image's top rows to its bottom rows in some column.

    A wall the camera stands close to shows less than ``min_height_m`` of itself: the image,
    not the wall, bounds its height (ours).
    """
    top = mask[:border_px].any(axis=0)
    bottom = mask[-border_px:].any(axis=0)
    return bool((top & bottom).any())


@numba.njit(cache=True, nogil=True)
def _pixels_by_label(labels, included):  # pragma: no cover - compiled
    """Counting sort of the pixels whose label l >= 0 has ``included[l]``: (flat indices, (L + 1,) bounds)."""
    bounds = np.zeros(len(included) + 1, np.int64)
    for p in range(len(labels)):
        label = labels[p]
        if 0 <= label < len(included) and included[label]:
            bounds[label + 1] += 1
    for k in range(len(included)):
        bounds[k + 1] += bounds[k]
    fill = bounds[:-1].copy()
    order = np.empty(bounds[-1], np.int64)
    for p in range(len(labels)):
        label = labels[p]
        if 0 <= label < len(included) and included[label]:
            order[fill[label]] = p
            fill[label] += 1
    return order, bounds
