"""Door jambs: the side of an opening in a wall, as a plane landmark that fixes position along the wall.

Walking down a corridor, every wall in view runs along the walk: the walls fix
the camera's heading and its distance to each side, and nothing fixes how far
along it has come but odometry, which on a long corridor runs a few percent
short or long. The openings in the corridor's walls do fix it. Where a wall's
measured stretch ends and the frame sees through the wall just beyond (a
doorway: :func:`mapper.observe.observe` keeps those stretches), the end is the
opening's side, a vertical edge whose place along the wall every keyframe
that sees it measures alike. The jamb there is a plane across the wall, its
normal along the wall and pointing into the opening; as an ``OrientedPlane3``
landmark it joins the graph exactly as walls do (:mod:`mapper.graph`), with
a distance sigma of its own (``mapper.jambs``).

A jamb observation is a :class:`mapper.observe.WallObservation`: its plane in
the camera frame and, as its extent, a short stretch across the wall at the
edge (so that association tells the jambs of one door line from another's).
"""

from __future__ import annotations

import numpy as np

from mapper.config import JambConfig
from mapper.observe import KeyframeObservation, WallObservation

ACROSS_M = 0.06
"""Half the extent of a jamb across its wall (about half a partition's thickness), m."""


def _stretches(pieces_c: np.ndarray, along_c: np.ndarray) -> list[tuple[float, float, np.ndarray, np.ndarray]]:
    """Each (2, 3) piece as (s_low, s_high, point at s_low, point at s_high), s = along_c . point."""
    out = []
    for a, b in np.asarray(pieces_c, np.float64).reshape(-1, 2, 3):
        sa, sb = float(along_c @ a), float(along_c @ b)
        out.append((sa, sb, a, b) if sa <= sb else (sb, sa, b, a))
    return out


def observe_jambs(observation: KeyframeObservation, config: JambConfig) -> tuple[WallObservation, ...]:
    """The jambs keyframe ``observation`` saw: ends of measured wall stretches beside a doorway.

    A doorway is a gap between two measured stretches of one wall (on the
    wall's own pixels), ``min_opening_m`` to ``max_opening_m`` wide, that the
    frame saw through over at least ``min_through_share`` of its width: both
    of the gap's ends are jambs (seen along a corridor, the rays through a
    door's far part meet its far reveal, not the room behind, so the stretch
    seen through does not reach the far side). A stretch's end with no
    stretch beyond is a jamb where a stretch seen through, at least
    ``min_opening_m`` wide, begins within ``touch_m`` of it. Each stretch
    must be at least ``min_stretch_m`` long and each jamb lie within
    ``max_range_m`` of the camera (horizontally), where a wall's end is
    measured to a centimetre or two.

    Returns
    -------
    tuple of WallObservation
        Each jamb's plane in the camera frame (normal along the wall, into the
        opening), its extent a (1, 2, 3) stretch across the wall at floor height.
    """
    if not config.enabled:
        return ()
    up_c = np.asarray(observation.floor_normal_c, np.float64)
    jambs = []
    for wall in observation.walls:
        if len(wall.measured_c) == 0 or len(wall.through_c) == 0:
            continue
        normal_c = np.asarray(wall.normal_c, np.float64)
        along_c = np.cross(up_c, normal_c)
        along_c /= np.linalg.norm(along_c)
        through = [(lo, hi) for lo, hi, _, _ in _stretches(wall.through_c, along_c)]
        measured = sorted(_stretches(wall.measured_c, along_c), key=lambda piece: piece[0])
        ends = []  # (point, side): side +1 where the opening lies beyond the end, -1 before it
        for k, (lo, hi, p_lo, p_hi) in enumerate(measured):
            if hi - lo < config.min_stretch_m:
                continue
            for side, s, point, neighbour in ((1.0, hi, p_hi, measured[k + 1] if k + 1 < len(measured) else None),
                                              (-1.0, lo, p_lo, measured[k - 1] if k > 0 else None)):
                if neighbour is not None:
                    a, b = (s, neighbour[0]) if side > 0 else (neighbour[1], s)
                    seen = sum(max(0.0, min(b, t1) - max(a, t0)) for t0, t1 in through)
                    if config.min_opening_m <= b - a <= config.max_opening_m and \
                            seen >= config.min_through_share * (b - a):
                        ends.append((point, side))
                else:
                    begins = [(t0, t1) for t0, t1 in through if t1 - t0 >= config.min_opening_m and
                              abs((t0 if side > 0 else t1) - s) <= config.touch_m]
                    if begins:
                        ends.append((point, side))
        for point, side in ends:
            horizontal = point - (point @ up_c) * up_c
            if np.linalg.norm(horizontal) > config.max_range_m:
                continue
            jamb_normal = side * along_c
            extent = np.stack([point - ACROSS_M * normal_c, point + ACROSS_M * normal_c])[None]
            jambs.append(WallObservation(jamb_normal, float(jamb_normal @ point), extent, wall.z_range_m,
                                         wall.points, measured_c=extent))
    return tuple(jambs)
