"""Sec. II-D, ours: the furniture rule -- which candidate walls are furniture standing before a wall.

The paper counts tall cabinets, partitions and people as walls when they are
tall enough; the clutter-free ground truth of a floor plan does not. A narrow
plane (a cabinet's front, a person, a partition) parallel to a wall a little
behind it, on the same side of the camera, is furniture when that wall shows
just beyond both of its ends as seen from the camera (:func:`protrusions`).
An end needs no wall beyond it where the image's side border cuts the plane
or its side face, or where a room wall beside it hides the corner between
(a cabinet in a corner); a plane painted like the wall behind is a jog of
that wall, one under a lintel a doorway's side, one up to the ceiling a
chimney breast or a column. :func:`find_furniture` gathers the evidence from
the walls stage -- each wall's mean colour, where its points end, the
lintel shares -- and names, per face, the wall seen behind it
(:class:`Furniture`), which the layout then counts over the face's pixels.
Every test here has a switch in :class:`frame_parser.config.WallsConfig`
(``protrusion_*``; ``protrusion_width_m = (0, 0)`` turns the rule off: the paper).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import cv2
import numpy as np

from frame_parser.config import WallsConfig

if TYPE_CHECKING:
    from frame_parser.walls import Wall


@dataclass(frozen=True)
class Furniture:
    """A face :func:`protrusions` found standing in front of a wall (ours).

    Attributes
    ----------
    planes : tuple of int
        PlaneSet indices of the face.
    axis : int
        Axis of the face and of the wall behind it.
    position_m : float
        The face's coordinate along ``axis``, m (Manhattan frame, camera at 0).
    extent_m : (float, float)
        Its observed stretch along the other horizontal axis, m.
    back_position_m : float
        The coordinate of the wall behind it, m.
    """

    planes: tuple[int, ...]
    axis: int
    position_m: float
    extent_m: tuple[float, float]
    back_position_m: float


def protrusions(walls: list[Wall], config: WallsConfig, ceiling_height_m: float | None = None,
                at_border: dict[int, tuple[bool, bool]] | None = None, at_bottom: set[int] = frozenset(),
                point_ends: dict[int, tuple[float, float]] | None = None,
                colours: dict[int, np.ndarray] | None = None, under_lintel: set[int] = frozenset(),
                origin: list[int] | None = None, behind: dict[int, int] | None = None) -> set[int]:
    """Walls that are furniture standing in front of a wall seen on both sides of it (ours).

    A narrow plane (its observed extent within ``protrusion_width_m``)
    parallel to a wall ``protrusion_depth_m`` behind it, on the same side of
    the camera, is a cabinet, a person or a partition in front of that wall
    when the wall behind shows just beyond both of its ends, as seen from the
    camera (the wall's segments projected onto the plane's, through the
    camera; the gap allowed at each end is what the plane's own side face
    can hide, plus ``protrusion_gap_m``). At an end the image's side border cuts
    (``at_border``: wall index -> (first end, last end)), the wall behind need
    not show, when the plane is seen down to ``protrusion_edge_floor_m`` above
    the floor or the image's bottom border cuts it too (``at_bottom``, with
    ``protrusion_bottom_cut``): tall furniture at the edge of the view stands
    on the floor, while a wall close by shows a band of itself and a soffit
    hangs from above.
    ``point_ends`` (wall index -> first, last): where each wall's points end, for the corner
    tests (its segments end at their bins' edges, up to a bin or more beyond).
    The wall behind must show beyond one end at least, and be seen over
    ``protrusion_back_seen_m`` at least in all. The perpendicular walls that join
    its ends to the wall behind -- its side faces -- go with it. A plane that
    reaches the seen ceiling is kept (a chimney breast, a column). Paper
    Sec. II-D counts tall cabinets and partitions as walls; the ground truth
    of a floor plan does not. Nor is one under a lintel (``under_lintel``, wall indices:
    :func:`lintel_fraction`): a doorway's side. ``origin`` (per wall: its group, split apart
    along it by ``split_gap_m``): the wall behind shows wherever any piece of its group does --
    a cabinet in front of a wall splits the wall's planes into pieces, one beyond each end.

    Returns
    -------
    set of int
        Indices into ``walls``.
    """
    found: set[int] = set()
    width_lo, width_hi = config.protrusion_width_m
    depth_lo, depth_hi = config.protrusion_depth_m
    gap = config.protrusion_gap_m
    for near in walls:
        if not near.segments_m:
            continue
        n0, n1 = _body_extent(near.segments_m, config)
        # Wider, or farther before the wall behind, it is furniture only coloured unlike that wall.
        unlike_width, unlike_depth = config.protrusion_unlike_m
        wide = 0 < width_hi < n1 - n0 <= unlike_width
        if not (width_lo <= n1 - n0 <= width_hi or (wide and colours is not None)):
            continue
        if ceiling_height_m is not None and near.z_range_m[1] > ceiling_height_m - 2 * config.free_top_margin_m:
            continue
        if near.wall_id in under_lintel:
            continue
        cut0, cut1 = (at_border or {}).get(near.wall_id, (False, False))
        stands_on_floor = 0 <= config.protrusion_edge_floor_m and (
            near.z_range_m[0] <= config.protrusion_edge_floor_m
            or (config.protrusion_bottom_cut and near.wall_id in at_bottom))
        for back in walls:
            if back.axis != near.axis or np.sign(back.position_m) != np.sign(near.position_m):
                continue
            step = abs(back.position_m) - abs(near.position_m)
            deep = 0 < depth_hi < step <= unlike_depth and colours is not None
            if not (depth_lo <= step <= depth_hi or deep):
                continue
            apart = _colour_apart(near, back, colours)  # None: a colour unknown
            if (wide or deep) and not (apart is not None and apart >= config.protrusion_flush_colour):
                continue  # painted like the wall behind: its jog
            ratio = near.position_m / back.position_m  # central projection of `back` onto `near`'s plane
            seen = back.segments_m if origin is None else [
                s for w in walls if w.axis == back.axis and origin[w.wall_id] == origin[back.wall_id]
                for s in w.segments_m]
            if sum(s1 - s0 for s0, s1 in seen) < config.protrusion_back_seen_m:
                continue  # a sliver of a wall: no wall that furniture stands before
            projected = [(s0 * ratio, s1 * ratio) for s0, s1 in seen]
            reach0 = abs(n0) * (1 - ratio) + gap
            reach1 = abs(n1) * (1 - ratio) + gap
            left = any(q0 < n0 - gap and q1 >= n0 - reach0 for q0, q1 in projected)
            right = any(q1 > n1 + gap and q0 <= n1 + reach1 for q0, q1 in projected)
            if stands_on_floor:
                side0, side1 = (_side_cut(near, back, walls, at_border, gap) if config.protrusion_side_border
                                else (False, False))
                if config.protrusion_corner:
                    corner0, corner1 = _hidden_corner(near, back, walls, gap, reach0, reach1,
                                                      config.protrusion_corner_past_face,
                                                      (point_ends or {}).get(near.wall_id))
                    side0, side1 = side0 or corner0, side1 or corner1
                # A face painted like the wall behind it is a jog of that wall, however shallow.
                painted = apart is not None and apart < config.protrusion_flush_colour
                if config.protrusion_flush_depth_m > 0 and step <= config.protrusion_flush_depth_m and not painted:
                    flush0, flush1 = _flush_corner(near, walls, config.protrusion_flush_gap_m,
                                                   (point_ends or {}).get(near.wall_id))
                    side0, side1 = side0 or flush0, side1 or flush1
                if apart is not None and apart < config.protrusion_cut_colour:
                    cut0 = cut1 = side0 = side1 = False  # the same paint: a jog, whose end out of view is none
                left, right = left or (right and (cut0 or side0)), right or (left and (cut1 or side1))
            if not (left and right):
                continue
            found.add(near.wall_id)
            if behind is not None:
                behind[near.wall_id] = back.wall_id
            # Its side faces: perpendicular, at one of its ends, between it and the wall behind (their
            # seen stretches run to their end bins' edges, up to a bin beyond their points).
            side_gap = gap + config.bin_m * config.side_face_bins
            for side in walls:
                if (_between(side, near, back, side_gap)
                        and min(abs(side.position_m - n0), abs(side.position_m - n1)) <= gap):
                    found.add(side.wall_id)
            break
    return found


def _body_extent(segments_m: tuple[tuple[float, float], ...], config: WallsConfig) -> tuple[float, float]:
    """The extent of a plane's seen stretches along its wall, without a sliver at either end --
    a stretch narrower than ``protrusion_sliver_m`` lying more than ``split_gap_m`` off the
    rest (a door's reveal on a cabinet front's line, fitted with it; ours), m."""
    sliver = config.protrusion_sliver_m
    segments = list(segments_m)
    while len(segments) > 1 and sliver > 0:
        if segments[0][1] - segments[0][0] < sliver and segments[1][0] - segments[0][1] > config.split_gap_m:
            segments.pop(0)
        elif segments[-1][1] - segments[-1][0] < sliver and segments[-1][0] - segments[-2][1] > config.split_gap_m:
            segments.pop()
        else:
            break
    return segments[0][0], segments[-1][1]


def _colour_apart(near: Wall, back: Wall, colours: dict[int, np.ndarray] | None) -> float | None:
    """How far apart the two walls' mean colours are (CIELAB, 8-bit units), or None if one is unknown."""
    if colours is None or near.wall_id not in colours or back.wall_id not in colours:
        return None
    return float(np.linalg.norm(colours[near.wall_id] - colours[back.wall_id]))


def _between(side: Wall, near: Wall, back: Wall, gap: float) -> bool:
    """``side`` is perpendicular to ``near`` and its seen stretch runs between ``near`` and the
    parallel wall ``back`` behind it, no farther (within ``gap``): a side face of ``near``'s."""
    if side.axis == near.axis or not side.segments_m:
        return False
    lo, hi = sorted((abs(near.position_m) - gap, abs(back.position_m) + gap))
    sign = np.sign(near.position_m)
    s0, s1 = side.segments_m[0][0] * sign, side.segments_m[-1][1] * sign
    return lo <= min(s0, s1) and max(s0, s1) <= hi


def _side_cut(near: Wall, back: Wall, walls: list[Wall], at_border: dict[int, tuple[bool, bool]] | None,
              gap: float) -> tuple[bool, bool]:
    """(first, last): a side face of ``near`` at that end -- perpendicular, running from it back to
    the wall ``back`` behind, and no farther -- is cut by the image's side border: it hides what
    lies beyond that end as the border would (a cabinet at the edge of the view, seen at a slant)."""
    first = last = False
    n0, n1 = near.segments_m[0][0], near.segments_m[-1][1]
    for side in walls:
        if not any((at_border or {}).get(side.wall_id, ())) or not _between(side, near, back, gap):
            continue
        first |= abs(side.position_m - n0) <= gap
        last |= abs(side.position_m - n1) <= gap
    return first, last


def _hidden_corner(near: Wall, back: Wall, walls: list[Wall], gap: float, reach0: float, reach1: float,
                   past_face: bool = False, ends: tuple[float, float] | None = None) -> tuple[bool, bool]:
    """(first, last): a room wall stands just beyond that end of ``near`` -- perpendicular, reaching
    from ``near``'s depth back to the wall ``back`` behind, farther than ``gap`` from the end but
    within what ``near`` hides of ``back`` there (``reach0`` / ``reach1``) -- so the stretch of
    ``back`` beyond that end lies in a corner the camera cannot see into (a cabinet in a corner).
    One touching the end (within ``gap``) is not: a wall's jog meets the wall beside it.
    ``ends``: ``near``'s ends where its points end, not its segments' bins (ours; None: its
    segments')."""
    first = last = False
    n0, n1 = ends if ends is not None else (near.segments_m[0][0], near.segments_m[-1][1])
    sign = np.sign(near.position_m)
    for side in walls:
        if side.axis == near.axis or not side.segments_m:
            continue
        s0, s1 = sorted((side.segments_m[0][0] * sign, side.segments_m[-1][1] * sign))
        # It must run from the face's depth back to the wall behind -- or, with ``past_face``, on
        # to the face's depth at least, within ``gap`` (the rest hidden behind the face itself).
        reach = abs(near.position_m) - gap if past_face else abs(back.position_m) - gap
        if s0 > abs(near.position_m) + gap or s1 < reach:
            continue
        first |= gap < n0 - side.position_m <= reach0
        last |= gap < side.position_m - n1 <= reach1
    return first, last


def _flush_corner(near: Wall, walls: list[Wall], gap: float, ends: tuple[float, float] | None = None
                  ) -> tuple[bool, bool]:
    """(first, last): a room wall meets that end of ``near`` -- perpendicular, within ``gap`` of the
    end, its seen stretch ending at ``near``'s depth (within ``gap``) -- as the side wall of a
    room meets a cabinet pushed into its corner (ours; a wall's jog there looks the same, but a
    jog reaching the seen ceiling is kept). ``ends``: as :func:`_hidden_corner`'s."""
    first = last = False
    n0, n1 = ends if ends is not None else (near.segments_m[0][0], near.segments_m[-1][1])
    sign = np.sign(near.position_m)
    for side in walls:
        if side.axis == near.axis or not side.segments_m or side.backdrop:
            continue
        s0, s1 = sorted((side.segments_m[0][0] * sign, side.segments_m[-1][1] * sign))
        if abs(s1 - abs(near.position_m)) > gap:
            continue  # its seen stretch does not end at the face
        first |= abs(n0 - side.position_m) <= gap
        last |= abs(side.position_m - n1) <= gap
    return first, last


def find_furniture(walls: list[Wall], labels: np.ndarray, runs_m: list[np.ndarray], origin: list[int],
                   at_border: dict[int, tuple[bool, bool]], at_bottom: set[int], lintel: dict[int, float],
                   rgb: np.ndarray | None, ceiling_height_m: float | None, config: WallsConfig
                   ) -> tuple[set[int], tuple[Furniture, ...]]:
    """The walls that are furniture (:func:`protrusions`), with the evidence gathered for it.

    Parameters
    ----------
    walls : list of Wall
        The observed candidate walls, indexed by ``wall_id``.
    labels : (H, W) int32
        Each pixel's wall index, -1 elsewhere.
    runs_m : list of (N_k,) float64
        Per wall, its points' coordinates along it, m (where its points end: the corner tests).
    origin : list of int
        Per wall, the group of planes it was split from along its line (``split_gap_m``).
    at_border, at_bottom
        The walls whose ends the image's side border cuts, and those its bottom border cuts.
    lintel : dict of int to float
        Per narrow wall, the share of its columns under a lintel.
    rgb : (H, W, 3) uint8 or None
        The colour image, for the colour tests (None: off).
    ceiling_height_m : float or None
        The ceiling's height above the floor, m, where seen.

    Returns
    -------
    set of int
        Indices into ``walls``: the furniture, side faces included.
    tuple of Furniture
        Each face with the wall seen behind it.
    """
    point_ends = None
    if config.protrusion_corner_at_points and config.segment_end_percentile >= 0:
        q = config.segment_end_percentile
        point_ends = {k: tuple(float(v) for v in np.percentile(runs_m[k], [q, 100 - q])) for k in range(len(walls))}
    colours = None
    if rgb is not None and config.protrusion_flush_colour > 0:  # each wall's mean colour, every 4th pixel
        lab = cv2.cvtColor(np.ascontiguousarray(rgb[::4, ::4]), cv2.COLOR_RGB2LAB).reshape(-1, 3)
        flat = labels[::4, ::4].ravel()
        has = flat >= 0
        count = np.maximum(np.bincount(flat[has], minlength=len(walls)), 1)
        sums = np.stack([np.bincount(flat[has], lab[has, c].astype(np.float64), len(walls)) for c in range(3)], 1)
        colours = dict(enumerate(sums / count[:, None]))
    under_lintel = {k for k, share in lintel.items() if share >= config.protrusion_lintel_share}
    behind: dict[int, int] = {}
    furniture = protrusions(walls, config, ceiling_height_m, at_border, at_bottom, point_ends, colours,
                            under_lintel, origin, behind)
    faces = tuple(Furniture(walls[k].planes, walls[k].axis, walls[k].position_m,
                            (walls[k].segments_m[0][0], walls[k].segments_m[-1][1]), walls[b].position_m)
                  for k, b in sorted(behind.items()))
    return furniture, faces
