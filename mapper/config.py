"""The project's configuration: every section, defaults in code.

``configs/default.toml`` restates the defaults; per-sensor files
(``configs/kinect_v1.toml`` ...) override the camera and sensor sections.
Load with :func:`load_config`; write the resolved form with :func:`write_resolved`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from frame_parser.config import ParserConfig, SensorConfig, from_mapping, load_toml, merge, to_toml
from frame_parser.errors import ConfigError, InputError
from frame_parser.frame import CameraIntrinsics

RESOLVED_CONFIG_NAME = "config.resolved.toml"


@dataclass(frozen=True)
class CameraConfig:
    """Intrinsics a sensor file supplies when a recording has no ``camera.json``."""

    width: int = 640
    """Image width, px."""
    height: int = 480
    """Image height, px."""
    fx: float = 525.0
    """Focal length along u, px."""
    fy: float = 525.0
    """Focal length along v, px."""
    cx: float = 319.5
    """Principal point u, px."""
    cy: float = 239.5
    """Principal point v, px."""
    depth_scale: float = 1000.0
    """Stored depth value per metre (PNG value / depth_scale = metres)."""

    def __post_init__(self) -> None:
        from mapper.sources.intrinsics import check_plausible

        check_plausible(self.intrinsics(), "camera")  # raises InputError for an impossible camera
        if not self.depth_scale > 0:
            raise ConfigError(f"camera.depth_scale must be positive, got {self.depth_scale}")

    def intrinsics(self) -> CameraIntrinsics:
        """The pinhole model of this section."""
        return CameraIntrinsics(self.fx, self.fy, self.cx, self.cy, self.width, self.height)


@dataclass(frozen=True)
class SourceConfig:
    """How recordings are read."""

    pair_max_dt_s: float = 0.02
    """Colour and depth (and ground truth) pair when their stamps differ by less, s (TUM associate.py)."""
    default_fps: float = 30.0
    """Frame rate assumed for sources without timestamps (timestamp = index / fps), Hz."""
    check_depth_scale: bool = True
    """Refuse a recording whose first frames' median depth lies outside the sensor's range (the depth scale
    is then almost always wrong, e.g. a TUM folder read as millimetres); false reads it as it is."""


@dataclass(frozen=True)
class SimulationConfig:
    """The synthetic building world's renderer and camera tours."""

    frames: int = 300
    """Frames per simulated sequence."""
    fps: float = 30.0
    """Frame rate of the simulated camera, Hz."""
    views: str = "tour"
    """'tour' (walk through the rooms and doors) or 'random' (independent single views)."""
    walk_speed_m_s: float = 0.5
    """Camera speed along a tour, m/s (a slow walk, as when mapping)."""
    look_around_deg_s: float = 45.0
    """Turning rate while looking around at a room's centre, degrees/s."""
    smooth_s: float = 0.3
    """A person's motion is smooth: a tour's positions and heading are low-passed over this (Gaussian
    sigma), s. It rounds the path's corners and ramps every turn up and down (0: the polyline's corners,
    turned in one frame, and turns that start at full rate)."""
    eye_height_m: float = 1.45
    """Mean camera height above the floor, m."""
    eye_height_jitter_m: float = 0.1
    """Amplitude of the camera height variation, m."""
    pitch_deg: tuple[float, float] = (-25.0, -5.0)
    """Range of camera tilt, degrees (negative looks down)."""
    roll_deg: float = 4.0
    """Amplitude of camera roll, degrees."""
    min_view_depth_m: float = 2.5
    """Random views look into the room: at least this much free floor straight ahead, m."""
    min_view_floor: float = 0.08
    """... and the floor covers at least this share of the image (a coarse ray cast checks)."""
    max_view_clutter: float = 0.4
    """... and clutter covers at most this share (not a close-up of a cabinet)."""
    noise: bool = True
    """Apply the sensor model (noise, quantization, dropout) to the rendered depth."""
    image_noise: float = 2.0
    """Standard deviation of colour noise, 8-bit levels."""
    depth_scale: float = 5000.0
    """Stored depth value per metre in the written TUM folder (TUM: 5000)."""


@dataclass(frozen=True)
class OdometryConfig:
    """Frame-to-frame RGB-D odometry (Open3D's multi-scale tensor odometry)."""

    method: str = "point_to_plane"
    """'point_to_plane' (depth only), 'hybrid' (depth and intensity) or 'intensity'."""
    scale: float = 0.5
    """Images are resized by this factor before tracking (0.5: 320 x 240 from VGA)."""
    depth_downsample: str = "nearest"
    """How depth is halved for tracking: 'mean' averages each 2 x 2 block of readings that agree (halving the
    sensor's noise, which otherwise biases point-to-plane steps short), 'nearest' keeps one reading of four."""
    depth_block_jump: float = 0.03
    """... a block whose readings spread more than this fraction of their depth straddles an edge and keeps
    one reading."""
    iterations: tuple[int, ...] = (10, 5, 3)
    """Gauss-Newton iterations per pyramid level, in Open3D's order (its default)."""
    depth_max_m: float = 4.0
    """Depth beyond this is ignored (the sensor's reliable range), m."""
    depth_outlier_m: float = 0.07
    """Correspondences whose depths differ by more are outliers, m."""
    min_fitness: float = 0.25
    """Share of pixels with a correspondence below which tracking counts as lost."""
    max_speed_m_s: float = 3.0
    """A frame-to-frame motion faster than this is implausible for a hand-held camera: retried, else lost, m/s."""
    max_turn_deg_s: float = 300.0
    """... or a turn faster than this, degrees/s."""
    feature_guess: bool = True
    """Start the dense alignment from an ORB + PnP estimate of the step (large or fast motions)."""
    degenerate_eigenvalue: float = 0.02
    """Below this smallest eigenvalue of the normals' scatter, depth alone cannot pin translation
    (corridor, lone wall) and intensity joins in ('hybrid'). 0.06 with ``smooth_normals = false``, whose
    noisy normals raise every eigenvalue."""
    smooth_normals: bool = True
    """Normals for the degeneracy test from the mean depth of each 8 x 8 cell (cells and triangles across a
    depth edge left out) instead of one reading per cell. With one reading, the Kinect's noise at 2.5 m
    tilts the normals enough that a lone wall and the floor look constrained sideways (smallest eigenvalue
    0.065 where the geometry gives 0.001), and depth alone then slides along the wall."""
    keep_prediction: bool = True
    """In such a view with no feature matches either (a blank wall), keep the constant-velocity motion along
    the directions depth cannot see (Zhang et al. 2016); False: the aligner's answer in every direction."""
    confirm_features: bool = True
    """In such a view, the ORB guess's motion along the blind directions is kept only when the alignment left
    the guess within one acceleration gate (its seen part confirmed); otherwise the prediction's, and after a
    second opinion too. False: the ORB guess's always, the second opinion's as it comes."""
    steady_prior: bool = True
    """... the prediction is the last *trusted* step when the last step was a surprise (it departed from its own
    prediction and no second opinion brought it back): a weakly seen view that slid 8 cm in one frame was
    otherwise carried on, blind frame after blind frame (synthetic:3, frames 2056-2067). False: the last step."""
    blind_photometric: bool = True
    """In such a view, measure the motion along the blind directions on the image's texture (the floor's,
    walking down a corridor): Gauss-Newton on brightness over those directions alone, the rest as depth
    aligned (:mod:`mapper.photometric`). Depth, and the hybrid's depth term, pull that motion toward none:
    a 2.5 m corridor walk was tracked as 0.7 m (synthetic:9)."""
    photometric_sigma_m: float = 0.004
    """... a direction is measured only where the texture pins it to this standard deviation per frame, m
    (a blank wall's are not: they keep the prediction's)."""
    blind_damping: float = 0.97
    """... the prediction's translation shrunk by this factor each such frame (a camera that stops in front
    of a blank wall must not be carried on far: at 0.97 it is carried at most 33 steps' worth, about 1 m at
    a walk and 15 Hz; 1: constant velocity, unbounded). A factor per frame, so at 30 Hz the prediction
    fades twice as fast. On the smoothed tours (85ab6d5), ATE of five buildings at 0.9 / 0.97 / 1.0:
    office_corridor 1.9 / 2.1 / 2.3 cm, synthetic:2 2.7 / 1.8 / 1.4, synthetic:11 2.2 / 2.1 / 2.4,
    synthetic:3 2.3 / 2.2 / 2.3, synthetic:7 8.0 / 6.5 / 4.1 (a 23-frame walk facing a blank wall that
    0.9 lost 37 cm of). The old tours' sudden turns wanted 0.9 (1 gave 36 and 53 cm there)."""
    max_accel_m_s2: float = 5.0
    """A step that departs from the constant-velocity prediction by more than this acceleration (or the
    next) is re-aligned with the other method and the answer nearer the prediction kept, m/s^2 (0: off)."""
    max_angular_accel_deg_s2: float = 300.0
    """... the same for rotation, degrees/s^2 (a hand-held camera starting or stopping a turn)."""
    coast_surprise: float = 5.0
    """When both aligners depart from the prediction by more than this many times those gates (a door jamb
    or blank panel filling the view), motion along weakly seen directions is the prediction's."""
    weak_eigenvalue: float = 0.1
    """... weakly seen: eigenvalue of the alignment information below this (see degenerate_eigenvalue)."""
    max_coast_s: float = 0.2
    """... for at most this long in a row; and never onto a prediction that was itself a surprising step
    (a sudden turn: the aligner, not the stale prediction, is then right), s."""
    threads: int = 1
    """Threads Open3D's alignment may use (0: all cores). Its parallel reductions sum in a varying order, so
    with more than one thread the same recording tracks differently by a few micrometres per frame, and a
    long run ends in a visibly different map; 1 makes runs repeatable (and resumable: ``--resume``)."""

    def __post_init__(self) -> None:
        for key, value, allowed in (("method", self.method, ("hybrid", "intensity", "point_to_plane")),
                                    ("depth_downsample", self.depth_downsample, ("mean", "nearest"))):
            if value not in allowed:
                raise ConfigError(f"mapper.odometry.{key} must be one of {', '.join(allowed)}, got {value!r}")


@dataclass(frozen=True)
class KeyframeConfig:
    """When a tracked frame becomes a keyframe (parsed and put in the graph)."""

    min_translation_m: float = 0.25
    """Camera travel since the last keyframe that makes a new one, m."""
    min_rotation_deg: float = 12.0
    """... or rotation since the last keyframe, degrees."""
    max_gap_frames: int = 30
    """... or this many frames since the last keyframe."""


@dataclass(frozen=True)
class GraphConfig:
    """Noise models of the factor graph (1-sigma values, physical units)."""

    odometry_rotation_rad: float = 0.01
    """Rotation error of one keyframe-to-keyframe odometry link, rad (about 0.6 deg)."""
    odometry_translation_m: float = 0.02
    """Translation error of one odometry link, m."""
    lost_factor: float = 20.0
    """An odometry link whose tracking failed gets its sigmas multiplied by this."""
    gt_link_factor: float = 0.05
    """With ground-truth poses (``--poses gt``) the links are this much tighter (1 mm): walls cannot move them."""
    wall_normal_rad: float = 0.03
    """Direction error of a wall the parser measured, rad (about 2 deg)."""
    wall_distance_m: float = 0.1
    """Distance error of a measured wall at 1 m, m (the sensor is better; the parser's planes are not:
    curtains, skirting and furniture shift a wall by 5-10 cm on real frames) ..."""
    wall_distance_per_m2: float = 0.003
    """... growing with the square of the distance (the Kinect's depth error), m per m^2."""
    jamb_distance_m: float = 0.03
    """Distance error of a door jamb (:mod:`mapper.jambs`) at 1 m, m: where a wall's measured pixels end beside
    an opening, a pixel or two off, or a reveal's face counted in (on synthetic:9, 79 jambs within
    2.3 cm in the median of their doors' sides, 5.2 cm at the 90th percentile) ..."""
    jamb_distance_per_m2: float = 0.005
    """... growing with the square of the distance, m per m^2."""
    jamb_normal_rad: float = 0.2
    """Direction error of a jamb's plane, rad: loose, since it is the wall's direction turned about up, which
    the wall's own factor already measures."""
    floor_normal_rad: float = 0.01
    """Direction error of the measured floor, rad (large, well-fitted plane)."""
    floor_landmark_keyframes: int = 30
    """N > 0: the floor is a chain of OrientedPlane3 landmarks, each measured by N keyframes
    (``OrientedPlane3Factor``), the keyframe that starts the next measuring both (WallGraph._floor_landmark_factors);
    0: each keyframe's floor is a unary factor on its pose against the world's floor plane (where the first
    keyframe saw it). On eleven tours the two agree to 0.06 cm of ATE (one building 0.24) and 0.004 of room
    IoU, walls identical; iSAM2's update stays flat with both (0.07-0.15 against 0.06-0.13 ms per update
    over 1,128 keyframes, the graph replayed)."""
    floor_height_m: float = 0.005
    """With floor landmarks: how far a piece of the floor may sit above or below the world's floor (where the
    first keyframe saw it), m: one level floor, to a few millimetres over a storey."""
    floor_distance_m: float = 0.02
    """Camera height error from the floor plane, m."""
    eye_height_m: float = 0.15
    """A keyframe that sees no floor is held at the camera's usual height (the median it measured so far)
    within this, m: a hand-held or head-worn camera stays within a hand's breadth of it (0: off)."""
    manhattan_rad: float = 0.005
    """How far a wall's (or the floor's) normal may leave its Manhattan axis, rad."""
    huber_k: float = 1.345
    """Huber threshold of the wall and floor factors, in sigmas (95 % efficiency)."""
    prior_rotation_rad: float = 0.001
    """The first keyframe's pose prior (it defines the world frame), rad ..."""
    prior_translation_m: float = 0.001
    """... and m."""
    relinearize_threshold: float = 0.01
    """iSAM2 relinearization threshold."""
    tie_spacing_m: float = 0.3
    """A wall measured by a keyframe gets a factor of its own only when the camera has moved this far since
    that wall's last factor, m ... (0: every measurement). Every factor on a wall makes each later update
    that touches it slower (iSAM2 re-gathers them all), and a keyframe's factor on the wall makes the
    update touch it; a measurement left out is pooled (thinned_offset, thinned_direction)."""
    tie_keyframes: int = 30
    """... or this many keyframes have passed (a later pass along the same stretch of wall)."""
    thinned_offset: bool = True
    """A measurement left out still adds its offset to the wall's latest factor (the keyframe it joins is
    within tie_spacing_m): that factor measures the mean offset, its sigma over sqrt(count), and replaces
    the one before. The wall keeps the information of every measurement without a factor for each."""
    thinned_direction: bool = True
    """A measurement left out still holds the keyframe's heading: its normal goes in as a factor on the
    pose's rotation alone (wall_normal_rad), which joins no landmark (a camera turning on the spot)."""


@dataclass(frozen=True)
class AssociationConfig:
    """Matching an observed wall to a wall landmark."""

    axis_tolerance_deg: float = 20.0
    """An observed wall whose world normal is farther than this from every Manhattan axis is dropped, deg."""
    offset_gate_m: float = 0.15
    """Largest offset difference between an observation and its landmark, m. Parallel faces 0.2-0.3 m
    apart that meet end to end (a door's reveal and the room wall beside it, a cabinet's front and the
    wall behind) were one landmark at 0.3, and its plane sat between them (synthetic:3's office_s1/s2
    wall 6 cm off); drift past the gate is the relocalization's job (``max_shift_m``)."""
    gap_gate_m: float = 1.5
    """Largest gap along the wall between an observation's extent and its landmark's, m."""
    merge_offset_m: float = 0.1
    """Landmarks with the same normal this close (and touching extents) are one wall, m."""
    manhattan_snap: bool = True
    """Turn each keyframe's pose so that its own floor faces up and its walls lie on the world axes before
    association (rotation fixed to a multiple of 90 degrees by the Manhattan assumption)."""
    slip_deg: float = 3.0
    """A snap larger than this means odometry slipped: the keyframe's link to the previous one is loosened
    (``graph.lost_factor``), degrees."""
    height_slip_m: float = 0.1
    """A keyframe's own floor placing its camera farther than this above or below where odometry put it means
    odometry slipped (a hand-held camera does not jump in height between keyframes): the keyframe is put at
    the measured height and its link loosened, m (0: off). Only when the measured height is nearer the
    camera's usual height than odometry's is; otherwise the "floor" is a desk top (the real floor out of
    view) and the keyframe's floor measurement is left out."""
    misread_floor_m: float = 0.2
    """... but a measured height within this of the usual one is never a desk top (a desk is 0.7 m high; a
    hand-held camera goes up and down by 0.1-0.2 m): the floor is believed and the keyframe put at it, m.
    synthetic:2 frames 200-305: the camera lowered by 0.13-0.17 m while odometry stayed high, and a hundred
    frames of real floor were dropped as desk tops. 0.3 also believed a "floor" 0.23 m off on office_corridor
    (frame 1032, something low taken for the floor; 25 cm of error); the bound was chosen on those two cases. 0: only floors nearer the usual height than
    odometry's are believed (the rule before)."""
    misfit_tilt_deg: float = 5.0
    """A keyframe whose floor is off the usual height by more than ``misread_floor_m`` *and* tilted this far
    from the gravity odometry carries is a misfit (a sliver of floor under a blank wall, fitted 17 degrees
    off on synthetic:2's frame 176): its whole parse is left out, walls too, since the parser built them on
    that floor. A desk top is level and keeps its walls, degrees (0: off)."""
    max_shift_m: float = 0.8
    """Loop closure: a keyframe may be moved this far to make its walls coincide with landmarks, m (0: off)."""
    inlier_m: float = 0.06
    """... a moved wall coincides with a landmark within this offset, m."""
    min_overlap_m: float = 1.0
    """... and lay at least this much more observed wall onto landmarks than not moving does, m."""
    doubt_keyframes: int = 5
    """... only this many keyframes after a doubtful odometry step (a slip shows when known walls come back)."""


@dataclass(frozen=True)
class PlanConfig:
    """From wall landmarks to the floor plan."""

    min_keyframes: int = 2
    """A wall appears in the plan when at least this many keyframes observed it."""
    max_range_m: float = 5.0
    """Wall extents from the layout are trusted up to this distance from the camera, m."""
    max_inferred_m: float = 1.0
    """... and up to this far past the wall's measured segments (a wall continued behind furniture), m."""
    max_seen_through: float = 0.7
    """A wall piece whose floor just behind was seen through it by this share of its length, where a wall of the
    plan stands behind it, is furniture (a glazed wall, with no wall behind, stays)."""
    min_through_keyframes: int = 2
    """A wall is cut open where at least this many keyframes saw through it low down (a doorway)."""
    behind_m: float = 0.3
    """... 'just behind': this far behind the wall (more than a partition's thickness), m."""
    close_gap_m: float = 0.25
    """Gaps in a wall's extent narrower than this are closed, m."""
    min_segment_m: float = 0.2
    """Shorter wall pieces are dropped, m."""
    corner_snap_m: float = 0.5
    """A wall end this close to the line of a perpendicular wall is extended or trimmed to the corner, m."""
    overhang_m: float = 1.5
    """A wall end running on behind a perpendicular wall (an outside corner) by up to this is cut back, m
    (0: off); only what the layout inferred there, never what was measured on the wall's own pixels (which
    kept partitions from being cut at a desk's face and rooms from merging). As far as the layout may infer
    past a measurement (max_inferred_m) and the measurement's end may miss the corner (corner_snap_m): at
    1.0, a corridor's walls ran on 1.05 m past its end wall, out of the building."""
    abutting_wall_m: float = 0.3
    """A wall is cut between the two faces of a perpendicular wall at most this thick that both end on it
    (an inner wall meeting an outer one: there the outer wall has no face, the inner wall's end is), m (0:
    off). Faces that face each other (a door's reveals) are a gap, not a wall, and cut nothing."""
    min_group_m: float = 1.0
    """Wall pieces joined end to wall (within touch_m) into a group shorter than this in all stand free of
    the building's walls: a cabinet's faces, dropped, m (0: off)."""
    max_stub_m: float = 0.7
    """A piece shorter than this with one end on the inside of a perpendicular wall (a T, not a corner)
    and the other end free is a piece of furniture's side against that wall, dropped, m (0: off). A door's
    reveal ends at its wall's end, not inside it, and stays."""
    furniture_front_m: tuple[float, float] = (0.3, 0.9)
    """A piece this long standing ``furniture_depth_m`` in front of a wall that faces the same way and
    runs behind all but a tenth of it is a cabinet's front, dropped (its sides then stand free), m
    ([0, 0]: off)."""
    furniture_depth_m: tuple[float, float] = (0.35, 0.7)
    """... this far in front of that wall (a cabinet's depth; a door's reveal is the wall's thickness), m."""
    touch_m: float = 0.25
    """A piece's end this close to another piece touches it (half of corner_snap_m), m."""
    door_width_m: tuple[float, float] = (0.6, 1.4)
    """A gap of this width inside a wall (or between its piece and a corner) is a door, m."""
    grid_m: float = 0.05
    """Cell size of the free-space grid rooms are cut from, m."""
    min_room_area_m2: float = 1.0
    """Smaller free-space pieces are not rooms, m^2."""
    min_walled_fraction: float = 0.6
    """A room's outline runs along walls for at least this share (floor seen through a door is not a room)."""
    min_side_walled: float = 0.3
    """... and along three sides of its bounding box at least (each 0.5 m long or more) for at least this share
    of each (the floor seen in a corner between two walls is not a room)."""
    seal_m: float = 0.2
    """Rooms are cut by walls drawn this much longer at each end (a corner missed by a little still closes), m."""
    min_ceiling_readings: int = 3
    """A room's ceiling height is the median of what keyframes inside it measured when at least this many did;
    with fewer, the building's median (one door lintel seen from below is no room's ceiling)."""


@dataclass(frozen=True)
class JambConfig:
    """Door jambs as plane landmarks (:mod:`mapper.jambs`): what fixes position along a corridor.

    Their sigmas are the graph's (``GraphConfig.jamb_*``)."""

    enabled: bool = False
    """Find the sides of openings in each keyframe's walls and put them in the graph."""
    max_range_m: float = 3.5
    """A jamb farther than this from the camera (horizontally) is not used, m: a wall's end is measured to a
    centimetre or two nearer, while at 4 m the sensor's readings thin out and the end recedes."""
    min_stretch_m: float = 0.15
    """The measured wall stretch that ends at the jamb is at least this long, m."""
    min_opening_m: float = 0.5
    """A doorway, the gap between two measured stretches of a wall, is at least this wide, m ..."""
    max_opening_m: float = 2.5
    """... and at most this wide, m ..."""
    min_through_share: float = 0.3
    """... and seen through over this share of its width at least (the rest: its far reveal, seen edge-on)."""
    touch_m: float = 0.15
    """A stretch's end with no stretch beyond is a jamb where a stretch seen through, ``min_opening_m`` wide,
    begins within this of it, m."""
    offset_gate_m: float = 0.1
    """Largest offset difference between an observed jamb and its landmark, m (two doors' jambs on one wall
    line are a door's width or more apart)."""
    gap_gate_m: float = 0.3
    """Largest gap between an observed jamb's extent (across its wall) and its landmark's, m: the jambs of
    two walls' doors at the same place along a corridor stay apart."""


@dataclass(frozen=True)
class MapperConfig:
    """Sequence mapping: odometry, keyframes, the factor graph, association, the plan."""

    odometry: OdometryConfig = field(default_factory=OdometryConfig)
    keyframes: KeyframeConfig = field(default_factory=KeyframeConfig)
    graph: GraphConfig = field(default_factory=GraphConfig)
    association: AssociationConfig = field(default_factory=AssociationConfig)
    plan: PlanConfig = field(default_factory=PlanConfig)
    jambs: JambConfig = field(default_factory=JambConfig)
    parse_workers: int = 1
    """Processes that parse keyframes beside the mapping loop (0: parse in the loop, one core)."""
    parse_queue: int = 1
    """The graph takes each keyframe's parse this many keyframes later, waiting for it then (the worker parses
    while the loop tracks on). Fixed, so that a run does not depend on how busy the machine is."""
    checkpoint_keyframes: int = 50
    """``floorplan map`` saves its state every this many keyframes, for ``--resume`` after a crash (0: never)."""
    blend_frames: bool = True
    """A frame between two keyframes is placed by odometry from both, blended by how far along it is (a drift
    the graph removed at the later keyframe is removed from the frames before it); False: from the earlier
    keyframe only."""


@dataclass(frozen=True)
class Config:
    """Everything configurable, one section per concern."""

    camera: CameraConfig | None = None
    """Fallback intrinsics for recordings without camera.json (the sensor's published values)."""
    sensor: SensorConfig = field(default_factory=SensorConfig)
    sources: SourceConfig = field(default_factory=SourceConfig)
    simulation: SimulationConfig = field(default_factory=SimulationConfig)
    parser: ParserConfig = field(default_factory=ParserConfig)
    mapper: MapperConfig = field(default_factory=MapperConfig)


def load_config(path: str | Path | None = None) -> Config:
    """Defaults, overridden by the TOML file at ``path`` (if given).

    Raises
    ------
    ConfigError
        The file is missing, not TOML, or has an unknown key or a wrong type.
    """
    if path is None:
        return Config()
    data = load_toml(path)
    base = Config()
    try:
        if "camera" in data:
            base = Config(camera=from_mapping(CameraConfig, data.pop("camera"), "camera"))
        return merge(base, data)
    except ConfigError as error:
        raise ConfigError(f"{path}: {error}") from None


def write_resolved(config: Config, out_dir: str | Path) -> Path:
    """Write the resolved configuration as ``out_dir/config.resolved.toml``."""
    path = Path(out_dir) / RESOLVED_CONFIG_NAME
    try:
        path.write_text("# resolved configuration of this run (defaults + overrides)\n" + to_toml(config))
    except OSError as error:
        raise InputError(f"{path}: cannot write ({error.strerror or error})") from None
    return path


__all__ = ["AssociationConfig", "CameraConfig", "Config", "ConfigError", "GraphConfig", "JambConfig", "KeyframeConfig",
           "MapperConfig", "OdometryConfig", "PlanConfig", "SimulationConfig", "SourceConfig",
           "load_config", "write_resolved"]
