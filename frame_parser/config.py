"""Configuration: nested frozen dataclasses with defaults in code.

TOML files in ``configs/`` only override these defaults. Unknown keys and
values of the wrong type are a :class:`ConfigError` naming the file and key.
:func:`to_toml` writes the resolved configuration next to every output.

This module holds the machinery and the sections the parser needs; the
mapper's top-level :class:`mapper.config.Config` nests them.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

from frame_parser.errors import ConfigError

T = TypeVar("T")


@dataclass(frozen=True)
class SensorConfig:
    """Depth-sensor model of a triangulating (structured-light) camera.

    Kinect v1 measures disparity, so depth noise grows with Z^2
    (Khoshelham & Elberink 2012: sigma_Z ~= 1.425e-3 Z^2 m). The simulator
    draws noise from this model and the parser weighs residuals with it.
    """

    depth_noise_coeff_per_m: float = 1.425e-3
    """sigma_Z / Z^2, 1/m: depth standard deviation at 1 m, in metres."""
    focal_baseline_px_m: float = 43.5
    """Disparity (px) times depth (m): IR focal length 580 px times 0.075 m baseline."""
    disparity_step_px: float = 0.125
    """Disparity quantization step, px (Kinect v1: 1/8 pixel)."""
    min_range_m: float = 0.5
    """Nearest measurable depth, m."""
    max_range_m: float = 4.5
    """Depth beyond which readings drop out, m."""
    dropout_ramp_m: float = 0.5
    """Dropout probability rises linearly over this band before max_range_m, m."""
    grazing_angle_deg: float = 78.0
    """Incidence angle (ray against surface normal) beyond which readings drop out, degrees."""
    edge_jump_m: float = 0.1
    """A depth jump larger than this between neighbours is a depth edge, m."""
    edge_dropout_prob: float = 0.6
    """Probability that a pixel on a depth edge reads nothing."""
    random_dropout_prob: float = 0.002
    """Isolated missing readings anywhere, probability per pixel."""

    @property
    def disparity_noise_px(self) -> float:
        """Gaussian disparity noise (px) such that, with quantization, sigma_Z = c Z^2."""
        total = self.depth_noise_coeff_per_m * self.focal_baseline_px_m
        quantization = self.disparity_step_px**2 / 12.0
        return math.sqrt(max(total**2 - quantization, 0.0))


@dataclass(frozen=True)
class SegmentationConfig:
    """Sec. II-A: Canny edges, Delaunay triangulation of the edgels, heap merging."""

    blur_sigma_px: float = 1.0
    """Gaussian blur before Canny, px (0 = none): sensor noise makes spurious edgels."""
    canny_low: float = 30.0
    """Canny hysteresis low threshold, 8-bit intensity gradient."""
    canny_high: float = 80.0
    """Canny hysteresis high threshold."""
    edgel_spacing_px: int = 3
    """Keep at most one edgel per cell of this size as a triangulation vertex, px."""
    border_spacing_px: int = 16
    """Vertices along the image border, px apart."""
    grid_spacing_px: int = 48
    """Extra vertices on a coarse grid, px apart, so that textureless areas get bounded triangles
    (the paper is silent; without them one sliver can span a whole wall and the floor). 0 = none."""
    merge: str = "rounds"
    """'heap' (the paper: pop the cheapest adjacent pair, merge, re-key its neighbours) or
    'rounds' (ours, vectorized Boruvka rounds: every region merges with its cheapest neighbour)."""
    merge_threshold: float = 0.10
    """Stop merging when the cheapest normalized boundary cost exceeds this."""
    edge_weight: float = 0.25
    """Cost added per unit fraction of a shared boundary lying on Canny edgels."""
    min_region_px: int = 120
    """Regions smaller than this are merged into their cheapest neighbour at the end, px."""


@dataclass(frozen=True)
class PlanesConfig:
    """Sec. II-B: affine disparity models per region by RANSAC, then coplanar merging."""

    min_points: int = 150
    """Fewest depth samples that make a planar segment."""
    ransac_iterations: int = 24
    """Hypotheses per RANSAC round (the segmentation seeds them well, so few are needed)."""
    inlier_sigmas: float = 3.0
    """Inlier band in disparity, in units of the sensor's disparity noise."""
    min_disparity_band_per_m: float = 0.0015
    """Floor of the inlier band in disparity, 1/m (keeps clean synthetic or real depth from over-splitting)."""
    region_fit_fraction: float = 0.9
    """A region whose least-squares plane (refined on its inliers) explains this share of its samples
    keeps that plane without RANSAC (a value over 1 sends every region to RANSAC)."""
    max_planes_per_region: int = 4
    """Recursive splits of one region's points into planar parts."""
    merge_angle_deg: float = 6.0
    """Segments merge when their normals differ by less than this, degrees."""
    merge_residual_sigmas: float = 2.0
    """... and the merged fit's median disparity residual stays within this many noise sigmas."""
    min_depth_m: float = 0.3
    """Depth samples nearer than this are ignored, m."""
    max_depth_m: float = 8.0
    """Depth samples farther than this are ignored, m."""


@dataclass(frozen=True)
class ManhattanConfig:
    """Sec. II-C: floor, gravity, the dominant rectilinear orientation, the backdrop."""

    floor_max_tilt_deg: float = 40.0
    """The floor's normal lies within this of the image's up direction (-y), degrees."""
    floor_min_fraction: float = 0.02
    """Fewest floor pixels, as a fraction of the image."""
    floor_below_fraction: float = 0.9
    """Share of all 3D points that must lie on or above a floor candidate."""
    floor_below_tolerance_m: float = 0.08
    """Points this far under the floor still count as on it (noise), m."""
    min_camera_height_m: float = 0.3
    """A floor candidate nearer the camera than this is a table top, m."""
    wall_max_tilt_deg: float = 10.0
    """A candidate wall's normal is within this of horizontal, degrees."""
    wall_min_fraction: float = 0.01
    """Fewest pixels of a candidate wall, as a fraction of the image."""
    align_deg: float = 8.0
    """A plane supports a rotation when its normal is within this of one of its axes, degrees."""
    narrow_align_deg: float = 20.0
    """A vertical plane this near a wall axis is on it when its points lie within
    ``narrow_residual_m`` of the axis-aligned plane (a door's reveal seen at a slant, its fitted
    normal poorly fixed across the strip; ours; at most ``align_deg`` = off, this and the next),
    degrees ..."""
    narrow_residual_m: float = 0.03
    """... in 90 % of its points, m."""
    narrow_noise_deg: float = 45.0
    """... and farther off, up to this (45: any vertical plane), when its points lie no farther
    from the axis-aligned plane than from its own fitted one instead (90th percentiles): its tilt
    is noise (a reveal fitted 20-37 degrees off), not shape (a curtain's fold; ours; at most
    ``narrow_align_deg`` = off), degrees."""
    rotation_score: str = "support"
    """'count' (the paper: how many planes align with the rotation's axes; their pixels break ties) or
    'support' (ours: how many pixels those planes hold; the count breaks ties). A curtain's folds are
    many small parallel planes: by count they outvote the wall they hang on."""
    refine_rotation: bool = True
    """Refine the chosen rotation on every aligned plane (least squares; not in the paper)."""
    ceiling_min_fraction: float = 0.01
    """Fewest pixels of a ceiling plane, as a fraction of the image."""

    def __post_init__(self) -> None:
        if self.rotation_score not in ("count", "support"):
            raise ValueError(f"rotation_score must be 'count' or 'support', got {self.rotation_score!r}")


@dataclass(frozen=True)
class WallsConfig:
    """Sec. II-D: which aligned planes are walls, and their contiguous segments."""

    min_height_m: float = 0.8
    """Vertical extent of a wall's points, m (tall cabinets and partitions pass; desks do not), unless
    its pixels span the image from top to bottom (a wall the camera stands close to; ours)."""
    min_top_m: float = 1.2
    """A wall's points reach at least this high above the floor, m."""
    side_cut_top_m: float = 0.9
    """... unless its topmost pixels lie at the image's side and reach this high: the image's
    side bounds it (ours; 0 = off), m."""
    bottom_cut_height: bool = True
    """A wall the image's bottom cuts need not show ``min_height_m`` of itself: it goes on below
    the view (a wall beside the camera; ours)."""
    min_width_m: float = 0.06
    """Horizontal extent of a wall's points, m (door jambs, 10-20 cm deep, are walls too; seen
    at a slant and at the image's edge, less of them shows)."""
    merge_offset_m: float = 0.06
    """Aligned planes of one axis and side closer than this are one wall, m."""
    split_gap_m: float = 0.25
    """For the furniture rule, a wall's planes leaving a gap wider than this along it are separate
    things (a cabinet's face and a desk's front on one line), joined again after it (ours; 0 =
    off), m."""
    max_free_top_fraction: float = 0.4
    """A plane that we see over is furniture: reject it when, in more than this share of its
    image columns, the pixels just above its top edge lie behind it (not in the paper, which
    counts tall cabinets and partitions as walls; 1 disables)."""
    free_top_margin_m: float = 0.15
    """How far behind the plane a pixel above it must lie to count as seen over it, m."""
    over_clutter_share: float = 0.5
    """A plane from the image's top down to furniture in front of it -- the band under its lowest
    pixel read nearer in at least this share of its columns -- need not show ``min_height_m``:
    a wall seen over what hides its lower part (ours; 0 = off)."""
    free_top_of_read: bool = True
    """A column is seen over when most of the band's readings above the plane lie behind it (a
    quarter of the band read at least), not most of its pixels: a wall behind, in the sensor's
    dropout ramp, reads in patches; and only columns where the plane's upper edge runs flatter
    than 45 degrees count (a steeper one is its side, seen past) (ours; false = most of the pixels,
    every column)."""
    protrusion_width_m: tuple[float, float] = (0.3, 1.0)
    """A plane this wide (a cabinet, a person; narrower is a wall's end at a doorway) standing in
    front of a parallel wall that shows beyond both of its ends is furniture, not a wall, m (not in
    the paper; (0, 0) disables)."""
    protrusion_unlike_m: tuple[float, float] = (1.5, 1.5)
    """... or up to this wide and this far before the wall behind when its mean colour differs
    from that wall's by ``protrusion_flush_colour`` at least (a partition; a jog is painted like
    its wall; ours, the bounds above = off), m."""
    protrusion_sliver_m: float = 0.2
    """... its extent along the wall taken without a stretch narrower than this at either end lying
    more than ``split_gap_m`` off the rest: a door's reveal on the line of a cabinet's front, fitted
    in one plane with it (ours; 0 = every stretch), m."""
    protrusion_depth_m: tuple[float, float] = (0.1, 1.0)
    """... when the wall behind it is this far behind it, m."""
    protrusion_back_seen_m: float = 0.3
    """... and seen over this much at least, its stretches together: a sliver of a wall seen past
    the plane's end (a reveal at a corridor's end, fitted far off its axis) is no wall a cabinet
    stands before (ours; 0 = any), m."""
    protrusion_gap_m: float = 0.1
    """... and shows within this of its ends (beyond what its own side face hides), m."""
    protrusion_edge_floor_m: float = 0.4
    """... where the image's side border cuts such a plane, the wall behind need not show beyond
    that end if the plane is seen down to this height above the floor (tall furniture at the edge
    of the view), m (ours; negative = the wall behind must show at both ends)."""
    protrusion_border_px: int = 80
    """... a face whose pixels come this near the image's left or right side is cut by it there:
    between them lie its side face, too steep to read, or the wall behind it out of view (ours;
    3 = at the border only), px."""
    protrusion_bottom_cut: bool = True
    """... or if the image's bottom border cuts it (seen down as far as the view goes: a tall
    cabinet beside the camera; ours; false = the height alone)."""
    protrusion_side_border: bool = True
    """An end of the plane joined by its side face, which the image's side border cuts, counts as
    cut by the border (ours; false = the plane's own ends only)."""
    protrusion_corner: bool = True
    """... and so does an end beside which a room wall stands, reaching back to the wall behind, not
    touching the end but near enough that the corner between is hidden (a cabinet in a corner; ours)."""
    protrusion_corner_past_face: bool = True
    """... where that room wall is seen to the plane's depth at least (within ``protrusion_gap_m``),
    the rest of it hidden behind the plane (ours; false: seen back to the wall behind)."""
    protrusion_corner_at_points: bool = True
    """... the plane's ends, for these two corner tests, where its points end
    (``segment_end_percentile``), not its segments' bins, up to a bin or more beyond (ours)."""
    protrusion_flush_depth_m: float = 0.7
    """... or, with the wall behind no deeper than this, a room wall meets that end, its seen
    stretch ending at the plane's depth: a cabinet pushed into a corner (ours; a wall's jog there
    looks the same, and is mostly deeper; 0 = off), m."""
    protrusion_flush_colour: float = 30.0
    """... unless its colour (CIELAB mean, 8-bit units) lies within this of the wall behind's: the
    same paint, a jog of that wall (ours; 0 = no colour test)."""
    protrusion_flush_gap_m: float = 0.25
    """... meeting it within this of the end and of the plane's depth, m."""
    protrusion_cut_colour: float = 10.0
    """An end out of view (cut by the image's side, its side face cut, a hidden corner) does not
    count for a plane coloured within this (CIELAB) of the wall behind: the same paint under the
    same light, a jog, whose end out of view is none; furniture differs by 19 or more in our
    renders (ours; 0 = off)."""
    protrusion_lintel_share: float = 0.5
    """No plane is furniture that stands under a lintel: in this share of its columns at least, what
    lies just over its top edge is read, no farther than it and below the ceiling -- a doorway's side,
    cut at the door's height (ours; 0 = off)."""
    side_face_bins: float = 1.0
    """A side face of furniture may run this many ``bin_m`` beyond it and the wall behind (its
    seen stretch ends at its end bins' outer edges; ours, 0 = ``protrusion_gap_m`` only)."""
    bin_m: float = 0.05
    """Histogram bin along a wall for finding its segments, m."""
    segment_end_percentile: float = 0.2
    """Once the walls are chosen, a segment ends at this percentile of its points' positions (and
    100 minus it), not at its end bins' outer edges, up to ``bin_m`` beyond (ours; negative = the
    bins' edges)."""
    min_bin_points: int = 4
    """Points that make a bin occupied."""
    max_gap_m: float = 0.15
    """Gaps up to this close within a segment, m."""
    min_segment_m: float = 0.15
    """Shorter segments are dropped, m; a wall left with none keeps those of ``min_width_m`` or more
    (a door jamb seen at a slant)."""
    low_band_m: tuple[float, float] = (0.1, 1.0)
    """Heights above the floor of a wall's *lower part*, whose stretches add interval end points
    (a doorway under a seen lintel; ours), m."""
    unseen_near: bool = True
    """A wall so near that the sensor reads none of it above its seen part (nearer than the sensor's
    ``min_range_m``, no readings up to the image's top) goes on, unseen, to the image's top: its
    height and its spanning the image are judged with that part (ours; false = its points only)."""
    blind_border_px: int = 8
    """A band at least this many columns wide at the image's left or right side with no reading in
    (all but ``blind_missing_share`` of) its pixels, though the floor at the image's bottom there
    would lie within the sensor's range, is a wall nearer than the sensor reads: two hypothesis
    walls (one per axis) are offered there, unobserved like the backdrop (ours; 0 = off)."""
    blind_missing_share: float = 0.03
    """... the share of a band column's pixels that may hold readings (speckle)."""
    blind_inner: bool = True
    """... a band between columns with readings too, not only one at the image's side: a door's
    frame passing close by the camera (ours)."""
    blind_all_rows: bool = True
    """... its segment spanning the band's rays in the image's top, middle and bottom rows, not the
    middle row's only: a pitched camera's columns sweep other angles at the top and bottom (ours)."""
    blind_merge_m: float = 0.1
    """A backdrop face this near a blind wall, parallel, is the same wall: the blind wall takes the
    face's position and place, m (two hypotheses for one wall split its pixels; ours; 0 = both)."""
    end_face_m: float = 0.25
    """An observed wall seen whole (neither end at the image's side) no wider than this -- a wall's
    end face, its thickness: a door jamb -- has its side face as a hypothesis too: the plane at
    right angles through its end nearer the camera, running on away from the camera behind it.
    Seen at a grazing angle, that face reads nothing (ours; 0 = none), m."""
    reveal_depth_m: float = 0.25
    """An observed wall wider than ``end_face_m`` whose end nearer the camera along it lies inside
    the image has its reveal there as a hypothesis: the plane at right angles through that end,
    from the wall back this far behind it -- a doorway's side, the wall's thickness, unread at a
    grazing angle. Its far end is an interval end point and a seen end for the discontinuity
    penalty (``layout.observed_break_weight``) (ours; 0 = none), m."""
    reveal_free_share: float = 0.5
    """... when at least this share of the pixels just beyond that end in the image read nothing or
    read past the wall (:func:`frame_parser.walls.free_beyond_end`): not an end where something
    in front hides the wall."""
    backdrop_merge_rel: float = 0.04
    """A backdrop face this close to an observed parallel wall on its side of the camera, as a
    fraction of its distance, is that wall and is not added again (ours: two labels for one
    plane split its pixels between them; 0 = the paper's four faces always)."""
    backdrop_merge_m: float = 0.15
    """... or this close in metres, whatever its distance: near the camera a wall's points and the
    floor's farthest reading beside it lie a few cm apart, more than the fraction allows (ours; 0 = off), m."""


@dataclass(frozen=True)
class FarFloorConfig:
    """Ours: the floor seen in colour beyond the sensor's range, and far walls where it ends
    (:mod:`frame_parser.far_floor`; the paper's fourth failure case)."""

    enabled: bool = True
    """False: no far floor and no far walls (the paper)."""
    unread_walls: bool = True
    """Where the floor's readings end within the sensor's reliable range on rows without depth
    that do not look like floor, a wall the sensor missed (met at a grazing angle) stands: far
    walls from those points too (ours; false = beyond the range only)."""
    bins: tuple[int, int, int] = (16, 8, 8)
    """Colour histogram bins over hue, saturation, value (powers of two)."""
    window_px: int = 5
    """The floor-likeness is averaged over this square window, px."""
    likeness: float = 0.7
    """A pixel looks like floor above this histogram ratio (0.5: as like floor as anything else)."""
    reference_depth_m: float = 2.0
    """The floor's colour is taken from its readings beyond this depth (the far part), when enough, m."""
    min_floor_px: int = 2000
    """Fewest floor readings for a colour model."""
    floor_band_rel: float = 0.05
    """A reading within this fraction of the floor's depth along its ray is floor (continues a run)."""
    max_gap_px: int = 6
    """A run of floor goes on over fewer rows than this that do not look like floor, px."""
    end_rows: int = 10
    """The run's end: this many rows above it ...,"""
    end_floor_share: float = 0.2
    """... at most this share of them floor-like, and as few read (what stands there is beyond range)."""
    min_run_px: int = 3
    """Fewest rows of unread floor above a column's floor readings for a boundary point."""
    beyond_rel: float = 0.05
    """A boundary point lies beyond the sensor's farthest reading by this fraction of it."""
    max_depth_m: float = 20.0
    """Boundary points farther than this are dropped (the floor near the horizon), m."""
    min_columns: int = 12
    """Fewest boundary points (image columns) on one Manhattan line for a far wall."""
    line_tolerance_rel: float = 0.04
    """A boundary point lies on a line x = c (y = c) within this fraction of its x (y), ..."""
    line_tolerance_m: float = 0.05
    """... and never less than this, m."""
    max_gap_rel: float = 0.15
    """A far wall's points split into segments at gaps wider than this fraction of its distance."""
    observed_rel: float = 0.06
    """A far wall this close to an observed or backdrop wall (fraction of its distance) is dropped."""
    seen_through_share: float = 1.0
    """A far wall whose extent shows, among its own points, at least this many (times its own
    count) points of a farther parallel wall -- the floor seen on behind it in the same columns --
    is runs stopped short of that wall, not a wall: its points lie on none (ours; 0 = off)."""
    corner_monotone: float = 0.98
    """A line of too few boundary points of its own may take the points at the end of a
    perpendicular far wall that lie nearer to it than to that wall -- a side wall seen
    obliquely past a far corner, whose first stretch lies within the far wall's tolerance --
    where, in the order of their rays, its points' coordinate along it changes this steadily
    (the correlation's magnitude; the ray sweeps along a real side wall, over the runs of one
    wall it wanders at random) (ours; 0 = off)."""
    local_floor_rows: int = 8
    """Where the floor is read to the range's end and its run stops there, it goes on in its own
    colour: a model from this many rows of floor readings from its topmost one down, per stretch
    of such columns (ours; 0 = off)."""
    local_floor_run_px: int = 6
    """... and its run stops there: it is shorter than this, rows (a tile of another shade or a
    grout line right past the last reading ends a run over a floor the model barely knows)."""
    through_openings: bool = True
    """Where the floor's readings reach an observed wall's plane with no reading of the wall above
    them -- a doorway -- the run goes on over the next room's floor in its own colour (ours)."""
    opening_rel: float = 0.05
    """The floor ends on the wall's plane when within this fraction of the wall's distance of it."""
    opening_beyond_rel: float = 0.05
    """... or beyond it by at most this fraction (the next room's floor read past the doorway)."""
    opening_margin_m: float = 0.5
    """... and where its ray crosses the wall within this of the wall's observed extent, m."""
    opening_at_reading: bool = True
    """Where the run of floor-like pixels ends on no wall, the floor's topmost reading may end
    on one: the next room's floor, read past the threshold, took this floor's colour model and
    the run went on over it (ours)."""
    opening_reading_rel: float = 0.15
    """... read past the wall's plane by at most this fraction of its distance."""
    opening_read_chance: float = 0.3
    """An opening's wall must be this likely to be read there (its depth against the dropout ramp) ..."""
    opening_read_share: float = 0.2
    """... and its band read less than this share as often as that."""
    opening_side_px: int = 20
    """Failing that, columns where the wall is read up to ``opening_side_height_m`` less than
    ``opening_read_share`` as often as in this many columns either side of them are an opening
    too (ours; 0 = off)."""
    opening_flanked_m: tuple[float, float] = (0.5, 2.5)
    """... and so are columns the dropout model gives the wall no chance of being read in, where
    the floor ends in a gap this wide between two of the wall's observed segments: the wall is
    read either side of a doorway in it (ours; (0, 0) = off). Such an opening needs what
    shows above the floor's end there to differ from the wall's colour by ...
    """
    opening_flanked_colour: float = 15.0
    """... more than this (mean CIELAB; under a window the sensor does not reach it is the wall)."""
    opening_side_height_m: float = 1.5
    """... over the rows from the floor's end up to this height at the wall, m ..."""
    opening_side_share: float = 0.1
    """... where the wall must be read at least this often beside them (a column's rows are
    many: a share this low still tells a wall from an opening)."""
    opening_band_px: int = 4
    """The next room's floor colour from this many rows above the floor's last reading, px."""
    opening_grow: int = 2
    opening_max_gap_px: int = 16
    """A run over the next room's floor goes on over fewer rows unlike it than this (its colour
    model, from ``opening_band_px`` rows, may have seen one shade of its planks; 0 = off), px ..."""
    opening_stretch_px: int = 8
    """... between stretches of rows like it at least this long (not a chair's seat), px."""
    """The colour model is rebuilt this many times from the run it gave (the floor's shading)."""
    opening_gap_px: int = 3
    """Doorway columns this far apart are one opening (one colour model), px."""
    far_openings: bool = True
    """A doorway in a wall beyond the range: where the colour over the floor's end on such a wall
    differs from the colour beside it (the wall's paint), the run goes on over it -- the next
    room's floor -- to the next room's wall (ours;
    :func:`frame_parser.doorways.through_far_openings`)."""
    far_opening_colour: float = 12.0
    """... by more than this (mean CIELAB, 8-bit units) ..."""
    far_opening_band_m: tuple[float, float] = (0.15, 0.35)
    """... at these heights above the floor on the wall (over a skirting board), m ..."""
    far_opening_width_m: tuple[float, float] = (0.5, 1.6)
    """... over a doorway's width along the wall, m ..."""
    far_opening_high_m: tuple[float, float] = (1.0, 1.8)
    """... and as much at these heights too, unless a lintel is found (the wall shows over a chair
    before it, whose front differs from the wall's foot; (0, 0) = no such test), m."""
    far_opening_lintel_m: tuple[float, float] = (1.8, 2.5)
    """The doorway's lintel: where the colour over it changes most between these heights on the
    wall; the model shows the wall above it, the next room's below ((0, 0) = none), m."""
    far_opening_alone: bool = True
    """A wall seen as that one piece only (in a nearer doorway) is a doorway when a lintel is found
    and its colour at ``far_opening_band_m`` differs from that at ``far_opening_high_m``."""
    far_opening_depth_m: tuple[float, float] = (1.0, 6.0)
    """The run through must end this far behind the wall, m (at least: not up a skirting board; at
    most: not up a wall's face to a window's sill)."""
    far_opening_lintel_either: bool = True
    """Under a lintel found, a far doorway's low band may match a flank's where its high band
    does not (the next room's pale floor beside a pale wall; ours)."""
    far_opening_edge: bool = True
    """... also in an observed wall whose foot lies past the reliable range but short of a boundary
    point's (``beyond_rel``): its upper part read, its foot and doorway not (ours)."""
    far_opening_foot: bool = True
    """Where no run over the next room's floor ends there, its wall is where the colour over the
    doorway changes most along a line parallel to the wall, ``far_opening_depth_m`` behind it
    (a floor and a wall of like colours; ours, :func:`frame_parser.doorways._wall_foot`)."""
    far_opening_foot_colour: float = 6.0
    """... by more than this on average (mean CIELAB, 8-bit units)."""
    far_opening_sides: bool = True
    """A far doorway found under a lintel leaves a gap in its far wall's lower-part stretches
    (``Wall.low_segments_m``): its sides are seen ends, where the layout breaks the wall for the
    next room's at ``layout.observed_break_weight`` of the discontinuity penalty (ours)."""
    face_to_read: bool = True
    """What stands on a boundary point beyond the range is seen, unread, from it up to the
    column's next reading (a lintel) or the wall's top: ``FarFloor.face_point`` (ours; false: the
    ``end_rows`` above it only)."""
    face_colour: float = 30.0
    """... and a column keeps it only when its mean colour (CIELAB, 8-bit units) at
    ``face_low_m`` above the floor is within this of its colour at ``face_high_m``: a box's
    front, lower than a wall, shows the wall above it (0 = no colour test)."""
    face_low_m: tuple[float, float] = (0.15, 0.35)
    """Heights of a face's low band (above a skirting board, under a box's top), m."""
    face_high_m: tuple[float, float] = (0.9, 2.2)
    """Heights of a face's high band, m: up to over a person's head (the colours looked at there
    even where the face itself stops lower, under an unseen ceiling at the camera's height)."""
    face_keep_share: float = 0.5
    """A wall whose points keep their faces less often than this after the colour test keeps none:
    furniture (a desk's legs, a chair's) with the wall showing over and between it."""
    furniture_before_m: float = 1.0
    """A far wall the face test takes for furniture (``face_keep_share``) whose rays through an end
    of its extent go on to meet another wall's line -- observed or far, seen somewhere, not
    furniture -- at most this farther is dropped, and its points' faces with it: a box or a
    cabinet's side before the next room's wall, which shows over it (ours; 0 = kept)."""
    bare_stop: bool = True
    """A floor-coloured stretch without depth that lacks the floor's texture -- no edgel where a
    textured floor's grout lines or boards would show several -- is a wall's face, not floor: a
    run of far floor stops at its foot (ours; :mod:`frame_parser.floor_texture`). A pale wall
    over pale tiles looks like the floor in colour and the run went on up it."""
    bare_textured_share: float = 0.5
    """The floor is textured when at least this share of its columns (with 10 floor readings or
    more) show two edgels or more among its readings; the floor's edge spacing is then ..."""
    bare_spacing_quantile: float = 0.75
    """... this quantile of the gaps between successive edgels up its columns, as floor depth, m."""
    bare_lines: float = 3.0
    """A bare stretch spans at least this many of those spacings of floor depth ..."""
    bare_rows: int = 4
    """... where one spacing spans at least this many rows (the grout lines there are resolved) ..."""
    bare_height_m: float = 0.8
    """... and is this tall stood up at its foot (a wall's face to a sill, a rail or the ceiling,
    not a patch of floor between converging lines), m ..."""
    bare_free_share: float = 0.8
    """... with at least this share of its pixels floor-like (colour alone would not stop the run)."""
    bare_window_px: int = 21
    """The foot is a line: each column's stop is raised to the highest within this many columns
    where it lies more than 2 rows below it (the foot's edgel missed, the stretch started at the
    grout line before it), px ..."""
    bare_flat_share: float = 0.5
    """... and a stretch of such columns keeps its stops when at least this share of them stand on
    a horizontal edgel (a foot or a grout line, not a sliver between two converging lines)."""


@dataclass(frozen=True)
class IntervalsConfig:
    """Sec. II-E: end points of the horizontal field of view's intervals."""

    min_width_deg: float = 0.3
    """End points closer than this are one, degrees (the DP merges neighbours anyway)."""
    furniture_ends: bool = True
    """The ends of the faces the furniture rule took for furniture are end points too: where the
    wall behind one may give way to another (ours; false = walls' segments and corners only)."""


@dataclass(frozen=True)
class LayoutConfig:
    """Sec. II-F: per-pixel best wall, interval costs, dynamic programming."""

    cost: str = "occlusion"
    """'paper': f_i(j) counts every pixel whose best wall is not j. 'occlusion' (ours): a pixel
    seen in front of wall j counts only ``front_weight`` (clutter may hide a wall), one seen
    behind it counts fully (no one sees through a wall), one without depth ``missing_weight``."""
    front_weight: float = 0.3
    """Weight of a pixel observed in front of the wall, 'occlusion' cost."""
    wall_front_weight: float = 0.6
    """... when that pixel lies on another wall (its best wall): a wall, not clutter, stands in
    front there (ours; ``front_weight`` = off)."""
    missing_weight: float = 0.5
    """Weight of a pixel without depth, 'occlusion' cost, where the wall would be out of the sensor's range."""
    missing_in_range_weight: float = 1.0
    """... and where the wall would lie within its reliable range, facing it: the sensor would have
    measured the wall, so it is not there (an opening looked through into the distance)."""
    missing_ramp: bool = False
    """Over the sensor's dropout ramp the weight goes linearly from ``missing_in_range_weight`` to
    ``missing_weight``, as the chance of a reading falls (ours; false: a step at the ramp's start)."""
    discontinuity_penalty: float = 0.03
    """Transition cost between neighbouring intervals whose walls do not meet (the paper's 0.03)."""
    observed_break_weight: float = 0.3
    """... times this where the nearer of the two walls is seen to end at the junction (an end of
    one of its segments): the break is observed, not guessed (ours; 1 = the paper)."""
    observed_break_mode: str = "nearer"
    """Which wall's observed end counts: 'nearer' or 'either'."""
    observed_break_low: bool = True
    """The ends of a wall's lower-part stretches (``walls.low_band_m``) count as seen ends too: a
    doorway under a lintel breaks the wall there though its full-height segment runs on (ours)."""
    limit_ends_near_m: float = 0.15
    """A segment end within this of the sensor's nearest reading (``sensor.min_range_m``) is where
    the sensor stops reading the wall, not where the wall is seen to end: no cheaper break there
    (ours; 0 = every end counts), m."""
    meet_tolerance_m: float = 0.1
    """Two walls meet at a junction when their ranges there differ by less than this, m ..."""
    meet_tolerance_rel: float = 0.03
    """... or by less than this fraction of the range."""
    meet_tolerance_deg: float = 0.6
    """... or, perpendicular, when their corner lies within this angle of the junction: at a
    grazing wall's corner with a far wall the ranges change by metres per degree (ours; 0 = off)."""
    pixel_band_sigmas: float = 4.0
    """A pixel agrees with a wall when its disparity is within this many noise sigmas, ..."""
    pixel_normal_deg: float = 25.0
    """... and, if it lies on a fitted plane, that plane's normal is within this of the wall's, degrees
    (a plane the Manhattan stage put on a wall axis agrees with that axis's walls facing its way)."""
    pixel_stride: int = 2
    """Cost evaluation uses every n-th pixel in both directions (speed)."""
    furniture_back_weight: float = 0.0
    """A pixel of a face the furniture rule dropped (``walls.protrusion_*``) against the wall it saw
    behind the face: the face stands in front of that wall (ours; ``front_weight`` = off)."""
    furniture_corner_weight: float = 0.05
    """... against another wall no farther along the ray than that one: a corner hidden behind the
    face (ours; ``front_weight`` = off)."""
    furniture_reach_rel: float = 0.04
    """... no farther by more than this fraction of the depth to the wall behind."""
    furniture_corner_gap_m: float = 0.15
    """A room wall whose seen stretch ends this near the face's line or the wall behind's meets
    the wall behind at a corner the face hides: the nearer of the two counts
    ``furniture_back_weight`` (ours; 0 = the wall behind only unless exactly there), m."""
    far_floor_weight: float = 1.0
    """Weight of a far-floor pixel (:mod:`frame_parser.far_floor`) against a wall that would stand
    in front of it, as of a reading seen through the wall (ours)."""
    far_face_weight: float = 1.0
    """Weight of an unread pixel over a far-floor boundary point (``FarFloor.face_point``) against
    a wall not standing on that point, within the far walls' line tolerance; a wall standing there
    gets none (ours; 0 = off)."""
    far_face_skirting_m: float = 0.1
    """... nor a wall up to this much nearer, over the camera's height, of the point's distance:
    the floor's colour run on over a skirting board this high ends past the wall, m."""
    walls_in_front_rel: float = 0.05
    """A reading lying on an observed wall's plane (within this fraction of its depth) and this much
    in front of the unobserved wall -- backdrop or far -- the layout gives its pixel shows that
    wall there: the lintel over a doorway a far wall is seen through (ours; 0 = off, the paper's
    2.5D model)."""
    default_ceiling_height_m: float = 0.0
    """Ceiling assumed for the 2.5D model when none was seen (raised to the highest wall point), m;
    0 = none: walls rise out of the image."""


@dataclass(frozen=True)
class ParserConfig:
    """Every setting of the per-frame parser; one setting serves every frame, as in the paper."""

    segmentation: SegmentationConfig = field(default_factory=SegmentationConfig)
    planes: PlanesConfig = field(default_factory=PlanesConfig)
    manhattan: ManhattanConfig = field(default_factory=ManhattanConfig)
    walls: WallsConfig = field(default_factory=WallsConfig)
    far_floor: FarFloorConfig = field(default_factory=FarFloorConfig)
    intervals: IntervalsConfig = field(default_factory=IntervalsConfig)
    layout: LayoutConfig = field(default_factory=LayoutConfig)


# --------------------------------------------------------------------------
# Loading and writing


def load_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file; any problem is one :class:`ConfigError` naming it."""
    path = Path(path)
    try:
        with path.open("rb") as handle:
            return tomllib.load(handle)
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise ConfigError(f"{path}: is a directory, expected a TOML file") from None
    except PermissionError:
        raise ConfigError(f"{path}: not readable (permission denied)") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise ConfigError(f"{path}: not valid TOML ({error})") from None


def from_mapping(cls: type[T], data: dict[str, Any], where: str = "") -> T:
    """Build dataclass ``cls`` from a nested mapping, rejecting unknown keys.

    Parameters
    ----------
    cls : dataclass type
        The (frozen) dataclass to build; missing keys keep their defaults.
    data : dict
        Parsed TOML.
    where : str
        Dotted key path of ``data`` for error messages, e.g. ``"sensor"``.
    """
    if not isinstance(data, dict):
        raise ConfigError(f"{where or 'config'}: expected a table, got {_toml_type(data)}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ConfigError(f"unknown key {_join(where, unknown[0])!r} (known here: {', '.join(sorted(fields))})")
    values = {}
    for name, value in data.items():
        values[name] = _coerce(value, hints[name], _join(where, name))
    try:
        return cls(**values)
    except ConfigError:
        raise
    except (TypeError, ValueError) as error:
        raise ConfigError(f"{where or 'config'}: {error}") from None


def merge(base: Any, overrides: dict[str, Any], where: str = "") -> Any:
    """Return dataclass ``base`` with the keys of ``overrides`` replaced (recursively)."""
    if not isinstance(overrides, dict):
        raise ConfigError(f"{where or 'config'}: expected a table, got {_toml_type(overrides)}")
    hints = typing.get_type_hints(type(base))
    names = {f.name for f in dataclasses.fields(base)}
    changes = {}
    for key, value in overrides.items():
        if key not in names:
            raise ConfigError(f"unknown key {_join(where, key)!r} (known here: {', '.join(sorted(names))})")
        current = getattr(base, key)
        if dataclasses.is_dataclass(current) and isinstance(value, dict):
            changes[key] = merge(current, value, _join(where, key))
        else:
            changes[key] = _coerce(value, hints[key], _join(where, key))
    try:
        return dataclasses.replace(base, **changes)
    except ConfigError:
        raise
    except (TypeError, ValueError) as error:
        raise ConfigError(f"{where or 'config'}: {error}") from None


def _join(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


def _coerce(value: Any, hint: Any, where: str) -> Any:
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        options = [a for a in args if a is not type(None)]
        errors = []
        for option in options:
            try:
                return _coerce(value, option, where)
            except ConfigError as error:
                errors.append(str(error))
        raise ConfigError(errors[0])
    if dataclasses.is_dataclass(hint):
        return from_mapping(hint, value, where)
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{where}: expected an array, got {_toml_type(value)}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(v, args[0], f"{where}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConfigError(f"{where}: expected {len(args)} values, got {len(value)}")
        return tuple(_coerce(v, a, f"{where}[{i}]") for i, (v, a) in enumerate(zip(value, args)))
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true or false, got {_toml_type(value)}")
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected an integer, got {_toml_type(value)}")
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where}: expected a number, got {_toml_type(value)}")
        return float(value)
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, got {_toml_type(value)}")
        return value
    raise ConfigError(f"{where}: unsupported setting type {hint!r}")  # a bug in a dataclass, named


def _toml_type(value: Any) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string",
            list: "an array", dict: "a table"}.get(type(value), type(value).__name__)


def to_toml(config: Any) -> str:
    """Serialize a nested dataclass as TOML (the resolved configuration)."""
    lines: list[str] = []
    _write_table(config, [], lines)
    return "\n".join(lines).strip() + "\n"


def _write_table(obj: Any, path: list[str], lines: list[str]) -> None:
    scalars, tables = [], []
    for item in dataclasses.fields(obj):
        value = getattr(obj, item.name)
        (tables if dataclasses.is_dataclass(value) else scalars).append((item.name, value))
    if path and scalars:
        lines.append(f"\n[{'.'.join(path)}]")
    for name, value in scalars:
        if value is None:
            lines.append(f"# {name} = (unset)")
        else:
            lines.append(f"{name} = {_toml_value(value)}")
    for name, value in tables:
        _write_table(value, path + [name], lines)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} as TOML")
