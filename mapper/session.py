"""The mapping loop: track every frame, parse keyframes, fuse their walls in the graph, build the plan.

``map_sequence`` is the whole of ``floorplan map`` without the file writing:
odometry (or the source's ground truth) for every frame, a keyframe when the
camera has moved enough, the per-frame parser on each keyframe, association
of its walls to landmarks, one iSAM2 update per keyframe, and at the end the
plan from the optimized landmarks and poses. The same observations are also
placed with odometry alone (no graph), so that a run shows what the graph buys.
"""

from __future__ import annotations

import bisect
import dataclasses
import logging
import time
from dataclasses import dataclass, field

import numpy as np

from mapper.association import Landmark, associate, gap, manhattan_snap, relocalize, world_extent, world_offset
from mapper.config import Config
from mapper.graph import JAMB_ID_BASE, WallGraph
from mapper.jambs import observe_jambs
from mapper.keyframe_parsing import KeyframeParser
from mapper.observe import KeyframeObservation, WallObservation
from mapper.odometry import RGBDOdometry, is_keyframe, motion_since
from mapper.plan import FloorPlan, WallEvidence, build_plan
from mapper.poses import blend_poses
from mapper.sources.base import FrameSource, SkippedFrame

log = logging.getLogger(__name__)

POSES = ("odometry", "gt")


@dataclass
class MapResult:
    """Everything a mapping run produced.

    Attributes
    ----------
    plan, plan_odometry : FloorPlan
        With the graph's poses and landmarks; with odometry poses only.
    frame_indices : list of int
    timestamps : (N,) float64
    world_from_camera : (N, 4, 4)
        Optimized pose of every processed frame.
    world_from_camera_odometry : (N, 4, 4)
        The same frames placed by odometry alone.
    keyframes : list of int
        Frame indices of the keyframes.
    timings_ms : dict of lists
    """

    plan: FloorPlan
    plan_odometry: FloorPlan
    frame_indices: list[int]
    timestamps: np.ndarray
    world_from_camera: np.ndarray
    world_from_camera_odometry: np.ndarray
    keyframes: list[int]
    landmarks: int
    lost_frames: int
    parse_failures: list[tuple[int, str]] = field(default_factory=list)
    timings_ms: dict = field(default_factory=dict)
    corrections: dict = field(default_factory=dict)
    """Keyframes the walls turned back after an odometry slip ('turned'), put back at the height their own
    floor measured ('lifted'), whose floor was a desk top and was left out ('floor_dropped'), whose parse
    stood on a misfit floor and was left out whole ('misfit') and moved onto
    known walls ('moved'); landmarks merged into an older one they converged onto ('merged')."""
    tracking: dict = field(default_factory=dict)
    """Frames whose motion along directions depth could not see was measured on the image's texture
    ('photometric'), and frames that kept the prediction's motion after two aligners disagreed with it
    ('coasted'); empty with ground-truth poses."""
    graph_size: dict = field(default_factory=dict)
    """The factor graph's size: wall measurements in it ('wall_factors') and those left out because the
    same wall was measured from nearly the same place just before ('wall_measurements_thinned')."""
    jambs: dict = field(default_factory=dict)
    """Door jambs (``mapper.jambs``): landmarks ('landmarks') and keyframe measurements of them ('measured')."""


def map_sequence(source: FrameSource, config: Config, poses: str = "odometry", every: int = 1,
                 limit: int | None = None, progress=None, recorder=None, checkpoint_dir=None,
                 resume_from=None) -> MapResult:
    """Map a source into a floor plan (see the module docstring).

    ``recorder`` (a :class:`mapper.export.rerun_recording.RerunRecorder`, or
    anything with its ``frame`` / ``keyframe`` / ``plan`` methods) is told
    every frame, every keyframe and the growing plan.

    With ``checkpoint_dir``, the run's state is saved there every
    ``mapper.checkpoint_keyframes`` keyframes (:mod:`mapper.checkpoint`).
    With ``resume_from`` (a folder holding a checkpoint of this same run),
    the run starts from that checkpoint instead of from the first frame, and
    ends as the uninterrupted run would.
    """
    if poses not in POSES:
        raise ValueError(f"poses must be one of {POSES}, got {poses!r}")
    if poses == "gt" and not source.has_ground_truth:
        from frame_parser.errors import InputError

        raise InputError(f"{source.path}: --poses gt needs ground-truth poses, and this source has none")
    mapper = config.mapper
    odometry = RGBDOdometry(source.intrinsics, mapper.odometry) if poses == "odometry" else None
    graph = WallGraph(mapper.graph)
    landmarks: list[Landmark] = []
    jambs: list[Landmark] = []  # door jambs (mapper.jambs): plane landmarks across the walls, ids JAMB_ID_BASE + i
    observations: dict[int, KeyframeObservation] = {}
    timings: dict[str, list[float]] = {"odometry": [], "parse": [], "graph": [], "frame": []}
    frame_indices, stamps, anchors, odometry_poses = [], [], [], []
    keyframes: list[int] = []  # in the graph, in order
    decided: dict[int, tuple[np.ndarray, bool]] = {}  # keyframe -> (its odometry pose, link trusted)
    odom = np.eye(4)  # camera pose in the odometry frame
    keyframe_odom = None  # odometry pose of the last keyframe chosen
    last_key = None
    previous_gt = None
    lost = 0
    lost_since_keyframe = False
    doubt = 0  # keyframes still allowed to close loops past the gates after a doubtful odometry step
    world_from_odom = None
    failures: list[tuple[int, str]] = []
    graph_odom: dict[int, np.ndarray] = {}
    heights: list[float] = []  # camera heights above the floor measured so far
    corrections = {"turned": 0, "lifted": 0, "floor_dropped": 0, "misfit": 0, "moved": 0, "merged": 0}
    held: dict = {}  # keyframe -> its frame, until parsed (only for a recorder)
    submitted = 0  # keyframes sent to the parser
    fingerprint, start = None, 0  # start: the first frame index read (after a checkpoint's last frame)
    if checkpoint_dir is not None or resume_from is not None:
        from mapper import checkpoint

        fingerprint = checkpoint.run_fingerprint(source, config, poses, every, limit)
    if resume_from is not None:
        saved = checkpoint.load_checkpoint(resume_from, fingerprint)
        (landmarks, observations, timings, frame_indices, stamps, anchors, odometry_poses, keyframes, odom,
         keyframe_odom, last_key, previous_gt, lost, lost_since_keyframe, doubt, world_from_odom, failures,
         graph_odom, heights, corrections, submitted, jambs) = (saved[name] for name in _LOOP_STATE)
        graph = WallGraph.replay(mapper.graph, saved["graph_journal"])
        source.skipped.extend(saved["skipped"])
        if odometry is not None:
            odometry.restore(saved["odometry"], source[frame_indices[-1]])
        start = frame_indices[-1] + every

    def save_checkpoint() -> None:
        state = {"landmarks": landmarks, "observations": observations, "timings": timings,
                 "frame_indices": frame_indices, "stamps": stamps, "anchors": anchors,
                 "odometry_poses": odometry_poses, "keyframes": keyframes, "odom": odom, "keyframe_odom": keyframe_odom,
                 "last_key": last_key, "previous_gt": previous_gt, "lost": lost,
                 "lost_since_keyframe": lost_since_keyframe, "doubt": doubt, "world_from_odom": world_from_odom,
                 "failures": failures, "graph_odom": graph_odom, "heights": heights, "corrections": corrections,
                 "submitted": submitted, "jambs": jambs}  # every name of _LOOP_STATE, which the resume above unpacks
        state.update(fingerprint=fingerprint, graph_journal=graph.journal, skipped=list(source.skipped),
                     odometry=None if odometry is None else odometry.state())
        checkpoint.save_checkpoint(checkpoint_dir, state)

    def add_keyframe(k: int, result) -> bool:
        """Put parsed keyframe ``k`` in the graph; False when the map has not started and ``k`` has no floor."""
        nonlocal world_from_odom
        observation, reason, parse_ms = result[:3]
        key_frame = held.pop(k, None)
        timings["parse"].append(parse_ms)
        if observation is None:
            failures.append((k, reason))
        key_odom, link_ok, doubtful = decided.pop(k)
        if world_from_odom is None:
            if observation is None:  # the map starts at the first keyframe with a floor
                return False
            world_from_odom = _world_from_first(observation) @ np.linalg.inv(key_odom)
        t1 = time.perf_counter()
        previous = keyframes[-1] if keyframes else None
        between = None if previous is None else np.linalg.inv(graph_odom[previous]) @ key_odom
        guess = world_from_odom @ key_odom if previous is None else graph.pose(previous) @ between
        walls, misread_floor, loose_vertical = [], False, False
        usual = float(np.median(heights)) if heights else None  # the camera's usual height above the floor, m
        if observation is not None and previous is not None and heights and mapper.association.misfit_tilt_deg > 0:
            up_c = guess[:3, :3].T @ np.array([0.0, 0.0, 1.0])
            tilt_deg = float(np.degrees(np.arccos(np.clip(observation.floor_normal_c @ up_c, -1.0, 1.0))))
            if tilt_deg > mapper.association.misfit_tilt_deg and \
                    abs(observation.camera_height_m - usual) > mapper.association.misread_floor_m:
                # A floor at an odd height and tilted off the gravity odometry carries: a misfit (a sliver of
                # floor under a blank wall), and every wall the parser built on it is tilted with it.
                failures.append((k, f"floor misfit: tilted {tilt_deg:.0f} deg from the tracked gravity, "
                                    f"{observation.camera_height_m:.2f} m below the camera; parse left out"))
                corrections["misfit"] += 1
                observation = None
        if observation is not None and previous is not None and mapper.association.manhattan_snap:
            snapped = manhattan_snap(guess, observation.floor_normal_c, observation.walls)
            if motion_since(np.linalg.inv(guess) @ snapped)[1] > mapper.association.slip_deg:
                link_ok = False  # odometry slipped: the walls place this keyframe, the link barely holds it
                corrections["turned"] += 1
            guess = snapped
        if observation is not None and previous is not None:  # the keyframe's own floor checks its height
            floor_w = graph.floor()
            if floor_w is not None and heights and mapper.association.height_slip_m > 0:
                measured, guessed = observation.camera_height_m, guess[2, 3] - floor_w[1]  # above the floor, m
                if abs(guessed - measured) > mapper.association.height_slip_m:
                    if abs(measured - usual) < abs(guessed - usual) or \
                            abs(measured - usual) <= mapper.association.misread_floor_m:
                        # A vertical slip (a jolt, a view without depth): the keyframe's own floor places it,
                        # the link still holds it in the horizontal. Also when odometry is nearer the usual
                        # height but the measured one is a height a hand-held camera is carried at: the person
                        # lowered it, and odometry missed that or slipped (only a desk top is far off).
                        loose_vertical = True
                        corrections["lifted"] += 1
                        guess = guess.copy()
                        guess[2, 3] = floor_w[1] + measured
                    else:
                        # A desk top taken for the floor (the real one out of view): the measured height is
                        # the odd one out. Kept, keyframe after keyframe, it would drag the camera down.
                        misread_floor = True
                        corrections["floor_dropped"] += 1
        if observation is not None:
            observations[k] = observation
            before = guess
            walls, guess = _associate_walls(observation, k, guess, graph, landmarks, mapper.association, doubtful)
            corrections["moved"] += guess is not before
            walls += _associate_jambs(observe_jambs(observation, mapper.jambs), k, guess, graph, jambs, mapper)
        floor = None if observation is None or misread_floor else \
            (observation.floor_normal_c, -observation.camera_height_m)
        if floor is not None:
            heights.append(observation.camera_height_m)
        graph.add_keyframe(k, guess, previous, between, link_ok,
                           mapper.graph.gt_link_factor if poses == "gt" else 1.0, floor, walls,
                           float(np.median(heights)) if heights else None, loose_vertical)
        keyframes.append(k)
        graph_odom[k] = key_odom
        if walls:
            corrections["merged"] += _merge_converged(graph, landmarks, {j for j, *_ in walls if j < JAMB_ID_BASE},
                                                      mapper)
        timings["graph"].append(1000.0 * (time.perf_counter() - t1))
        if recorder is not None and key_frame is not None:
            recorder.keyframe(key_frame, observation, result[3] if len(result) > 3 else None, len(walls),
                              len(landmarks))
            if len(keyframes) % recorder.plan_every == 0:
                recorder.plan(_plan(landmarks, observations, graph.poses(),
                                    {lm.id: _landmark_offset(graph, lm) for lm in landmarks}, config))
        return True

    with KeyframeParser(config, mapper.parse_workers, mapper.parse_queue, stages=recorder is not None) as parser:
        remaining = None if limit is None else limit - len(frame_indices)
        for frame in source.frames(every=every, limit=remaining, start=start):
            started = time.perf_counter()
            if odometry is not None:
                step = odometry.track(frame)
                odom = odom @ step.previous_from_current
                lost += not step.ok
                lost_since_keyframe |= not step.ok
                if step.doubtful:  # a slip may follow: let the next few keyframes close loops past the gates
                    doubt = mapper.association.doubt_keyframes
            else:
                gt = source.ground_truth_pose(frame.index)
                if gt is None:  # no place in the map: carrying the last pose over it would misplace its walls
                    log.warning("skipping frame %06d: no ground-truth pose", frame.index)
                    source.skipped.append(SkippedFrame(frame.index, "no ground-truth pose"))
                    continue
                odom = gt if previous_gt is None else odom @ (np.linalg.inv(previous_gt) @ gt)
                previous_gt = gt
            timings["odometry"].append(1000.0 * (time.perf_counter() - started))

            since = 0 if last_key is None else frame.index - last_key
            if keyframe_odom is None or is_keyframe(np.linalg.inv(keyframe_odom) @ odom, since // max(every, 1),
                                                    mapper.keyframes):
                k = frame.index
                decided[k] = (odom.copy(), not lost_since_keyframe, doubt > 0)
                doubt = max(doubt - 1, 0)
                last_key, keyframe_odom, lost_since_keyframe = k, odom.copy(), False
                if recorder is not None:
                    held[k] = frame
                ready = parser.submit(k, frame)
                submitted += 1
                checkpoint_now = checkpoint_dir is not None and mapper.checkpoint_keyframes > 0 and \
                    submitted % mapper.checkpoint_keyframes == 0
                if world_from_odom is None or checkpoint_now:  # until the map starts, wait: a keyframe without
                    ready += parser.drain()                    # a floor is dropped; a checkpoint holds no queue
                for done, result in ready:
                    if not add_keyframe(done, result):
                        keyframe_odom = last_key = None
            else:
                checkpoint_now = False
            frame_indices.append(frame.index)
            stamps.append(source.timestamps[frame.index])
            anchors.append(None if last_key is None else (last_key, np.linalg.inv(keyframe_odom) @ odom))
            odometry_poses.append(odom.copy())
            if checkpoint_now and world_from_odom is not None:
                saving = time.perf_counter()
                save_checkpoint()
                timings.setdefault("checkpoint", []).append(1000.0 * (time.perf_counter() - saving))
            timings["frame"].append(1000.0 * (time.perf_counter() - started))
            if recorder is not None:
                estimate = None
                if world_from_odom is not None and keyframes:
                    newest = keyframes[-1]
                    estimate = graph.pose(newest) @ np.linalg.inv(graph_odom[newest]) @ odom
                recorder.frame(frame, estimate, {"odometry": timings["odometry"][-1], "frame": timings["frame"][-1]})
            if progress is not None:
                progress(len(frame_indices))
        for done, result in parser.drain():
            add_keyframe(done, result)

    if world_from_odom is None:
        from frame_parser.errors import InputError

        raise InputError(f"{source.path}: no frame had a recoverable floor; nothing to map")
    graph.settle()  # the wall offsets still pooled in their latest factors
    optimized = graph.poses()
    world_poses = frame_poses(frame_indices, anchors, odometry_poses, optimized, graph_odom, world_from_odom,
                              keyframes[0], mapper.blend_frames)
    odometry_world = [world_from_odom @ odom_pose for odom_pose in odometry_poses]
    odometry_by_frame = dict(zip(frame_indices, odometry_poses))
    odometry_keyposes = {k: world_from_odom @ odometry_by_frame[k] for k in keyframes}

    plan = _plan(landmarks, observations, optimized, {lm.id: _landmark_offset(graph, lm) for lm in landmarks}, config)
    plan_odometry = _plan(landmarks, observations, odometry_keyposes, None, config)
    timings["graph_update"] = list(graph.update_ms)
    timings["graph_estimate"] = list(graph.estimate_ms)
    tracking = {"photometric": odometry.photometric, "coasted": odometry.coasted} if odometry is not None else {}
    graph_size = {"keyframes": len(graph.keyframes), "wall_factors": graph.wall_factors,
                  "wall_measurements_thinned": graph.thinned}
    return MapResult(plan, plan_odometry, frame_indices, np.array(stamps), np.array(world_poses),
                     np.array(odometry_world), keyframes, len(landmarks), lost, failures, timings, corrections,
                     tracking, graph_size, {"landmarks": len(jambs),
                                            "measured": sum(len(lm.observations) for lm in jambs)})


def frame_poses(frame_indices: list[int], anchors: list, odometry_poses: list[np.ndarray],
                optimized: dict[int, np.ndarray], keyframe_odometry: dict[int, np.ndarray],
                world_from_odom: np.ndarray, first_key: int, blend: bool = True) -> list[np.ndarray]:
    """world_from_camera of every frame from the optimized keyframes and the odometry between them.

    Parameters
    ----------
    frame_indices : list of int
    anchors : list of (keyframe, (4, 4) keyframe_from_camera) or None
        Each frame's latest keyframe at the time and the odometry since (None: before the first).
    odometry_poses : list of (4, 4)
        odom_from_camera of each frame.
    optimized : dict of keyframe -> (4, 4)
        The graph's world_from_camera.
    keyframe_odometry : dict of keyframe -> (4, 4)
        odom_from_camera of each keyframe in the graph.
    blend : bool
        Between two keyframes, place a frame by odometry from the one before and back from the one after,
        blended by how far along it is (``mapper.blend_frames``): a drift that grew frame by frame (a slide
        in front of a blank wall) and that the graph took out at the later keyframe is taken out of the
        frames before it too. False: from the keyframe before only.
    """
    mapped_keys = sorted(optimized)
    # Before the map started a frame hangs off the first keyframe (world_from_odom, up to rounding).
    world_from_odom_first = optimized[first_key] @ np.linalg.inv(np.linalg.inv(world_from_odom) @ optimized[first_key])
    poses = []
    for index, anchor, odom_pose in zip(frame_indices, anchors, odometry_poses):
        if anchor is None or anchor[0] not in optimized:
            poses.append(world_from_odom_first @ odom_pose)
            continue
        key, key_from_camera = anchor
        pose = optimized[key] @ key_from_camera
        later = bisect.bisect_right(mapped_keys, key)
        if blend and later < len(mapped_keys) and index > key:
            after = mapped_keys[later]
            from_after = optimized[after] @ np.linalg.inv(keyframe_odometry[after]) @ odom_pose
            pose = blend_poses(pose, from_after, (index - key) / (after - key))
        poses.append(pose)
    return poses


_LOOP_STATE = ("landmarks", "observations", "timings", "frame_indices", "stamps", "anchors", "odometry_poses",
               "keyframes", "odom", "keyframe_odom", "last_key", "previous_gt", "lost", "lost_since_keyframe",
               "doubt", "world_from_odom", "failures", "graph_odom", "heights", "corrections", "submitted", "jambs")
"""The mapping loop's variables a checkpoint keeps (with the graph's journal and the odometry's memory)."""


class _PosesOf(dict):
    """The graph's keyframe poses, read one by one when asked for (not all of them every keyframe)."""

    def __init__(self, graph: WallGraph) -> None:
        super().__init__()
        self._graph, self._keys = graph, set(graph.keyframes)

    def __contains__(self, k) -> bool:
        return dict.__contains__(self, k) or k in self._keys

    def __missing__(self, k):
        if k not in self._keys:
            raise KeyError(k)
        self[k] = pose = self._graph.pose(k)
        return pose


def _merge_converged(graph: WallGraph, landmarks: list[Landmark], touched: set[int], mapper) -> int:
    """Merge each landmark just observed into an older one it converged onto; how many were merged.

    Same normal, offsets within ``association.merge_offset_m``, extents
    touching: one wall that odometry drift had made two. The younger one's
    observations move to the older (extents, plan), future observations find
    only the older, and its latest measurement is given to the older as well,
    which binds the two planes in the graph.
    """
    poses = _PosesOf(graph)
    merged = 0
    for j in sorted(touched):
        young = landmarks[j]
        if young.merged_into is not None:
            continue
        offset = _landmark_offset(graph, young)
        extent = young.extent(poses)
        for old in landmarks[:j]:
            if old.merged_into is not None or old.axis != young.axis or old.sign != young.sign:
                continue
            if abs(_landmark_offset(graph, old) - offset) > mapper.association.merge_offset_m:
                continue
            if gap(extent, old.extent(poses)) > mapper.plan.close_gap_m:
                continue
            k, wall = young.observations[-1]
            graph.tie(k, old.id, wall.normal_c, wall.offset_m)
            old.observations.extend(young.observations)
            young.observations = []
            young.merged_into = old.id
            merged += 1
            break
    return merged


def _associate_walls(observation: KeyframeObservation, k: int, guess: np.ndarray, graph: WallGraph,
                     landmarks: list[Landmark], config, doubtful: bool = True) -> tuple[list, np.ndarray]:
    """Match keyframe ``k``'s walls to landmarks (new ones when nothing matches).

    Returns the graph's wall factors and the keyframe's pose guess, moved
    onto known walls when odometry may have slipped (``doubtful``) past the
    gates (loop closure).
    """
    current = _PosesOf(graph)
    offsets = {lm.id: _landmark_offset(graph, lm) for lm in landmarks if lm.merged_into is None}
    extents: dict[int, np.ndarray] = {}

    def extent_of(j: int) -> np.ndarray:  # computed when a candidate needs it, once per keyframe
        if j not in extents:
            extents[j] = landmarks[j].extent(current)
        return extents[j]

    shift = relocalize(observation.walls, guess, landmarks, offsets, extent_of, config) if doubtful else np.zeros(2)
    if np.any(shift):
        guess = guess.copy()
        guess[:2, 3] += shift  # the link to the previous keyframe stays: the graph spreads the correction
    current[k] = guess
    walls = [_observe_landmark(wall, k, guess, landmarks, offsets, extent_of, config) for wall in observation.walls]
    return [factor for factor in walls if factor is not None], guess


def _observe_landmark(observed: WallObservation, k: int, guess: np.ndarray, landmarks: list[Landmark],
                      offsets: dict, extent_of, config, key_base: int = 0) -> tuple | None:
    """Give keyframe ``k``'s ``observed`` plane to the landmark it matches (a new one when none does); its
    graph factor (landmark key, world axis, normal_c, offset), keys from ``key_base``; None if not Manhattan."""
    matched = associate(observed, guess, landmarks, offsets, extent_of, config)
    if matched is None:
        return None
    j, axis, sign = matched
    if j is None:
        j = len(landmarks)
        landmarks.append(Landmark(j, axis, sign))
    landmarks[j].observations.append((k, observed))
    return key_base + j, landmarks[j].normal_w, observed.normal_c, observed.offset_m


def _associate_jambs(observed: tuple, k: int, guess: np.ndarray, graph: WallGraph, jambs: list[Landmark],
                     mapper) -> list:
    """Match keyframe ``k``'s jambs (:func:`mapper.jambs.observe_jambs`) to jamb landmarks, new ones when
    nothing matches; the graph's factors for them (landmark ids from ``JAMB_ID_BASE``)."""
    if not observed:
        return []
    gates = dataclasses.replace(mapper.association, offset_gate_m=mapper.jambs.offset_gate_m,
                                gap_gate_m=mapper.jambs.gap_gate_m)
    current = _PosesOf(graph)
    current[k] = guess
    offsets = {lm.id: _landmark_offset(graph, lm, JAMB_ID_BASE + lm.id) for lm in jambs}
    factors = [_observe_landmark(jamb, k, guess, jambs, offsets, lambda i: jambs[i].extent(current), gates,
                                 JAMB_ID_BASE) for jamb in observed]
    return [factor for factor in factors if factor is not None]


def _world_from_first(observation: KeyframeObservation) -> np.ndarray:
    """world_from_camera of the first keyframe: its Manhattan axes, the floor at z = 0 below the camera."""
    up = observation.floor_normal_c
    walls = [w.normal_c for w in observation.walls]
    # x along the first wall's normal made horizontal; with no wall, along the camera's view direction.
    reference = walls[0] if walls else np.array([0.0, 0.0, 1.0])
    x_axis = reference - (reference @ up) * up
    if np.linalg.norm(x_axis) < 1e-6:
        x_axis = np.array([1.0, 0.0, 0.0]) - up[0] * up
    x_axis /= np.linalg.norm(x_axis)
    y_axis = np.cross(up, x_axis)
    camera_from_world = np.stack([x_axis, y_axis, up], axis=1)
    pose = np.eye(4)
    pose[:3, :3] = camera_from_world.T
    pose[:3, 3] = (0.0, 0.0, observation.camera_height_m)
    return pose


def _landmark_offset(graph: WallGraph, landmark: Landmark, key: int | None = None) -> float:
    """The landmark's offset along its own normal; ``key``: its id in the graph, if not its own (a jamb's)."""
    normal, offset = graph.wall(landmark.id if key is None else key)
    return float(offset * np.sign(normal @ landmark.normal_w))


def _plan(landmarks: list[Landmark], observations: dict[int, KeyframeObservation], poses: dict[int, np.ndarray],
          offsets: dict[int, float] | None, config: Config) -> FloorPlan:
    """The plan from landmarks placed by ``poses``; offsets from the graph, or (None) the median observation."""
    evidence = []
    for lm in landmarks:
        seen = [(k, obs) for k, obs in lm.observations if k in poses]
        if not seen:
            continue
        stretches = np.concatenate([world_extent(obs, poses[k], lm.axis) for k, obs in seen]).reshape(-1, 2)
        offset = offsets[lm.id] if offsets is not None else \
            float(np.median([world_offset(obs, poses[k], lm.normal_w) for k, obs in seen]))
        top = float(np.percentile([obs.z_range_m[1] for _, obs in seen], 90))
        through = np.concatenate([world_extent(obs, poses[k], lm.axis, obs.through_c) for k, obs in seen]).reshape(-1, 2)
        measured = np.concatenate([world_extent(obs, poses[k], lm.axis, obs.measured_c)
                                   for k, obs in seen]).reshape(-1, 2)
        evidence.append(WallEvidence(lm.id, lm.axis, lm.sign, offset, stretches, frozenset(k for k, _ in seen), top,
                                     through, measured))
    fans, cameras = [], []
    for k, obs in observations.items():
        if k not in poses:
            continue
        pose = poses[k]
        if len(obs.floor_fan_c):
            fans.append((obs.floor_fan_c @ pose[:3, :3].T + pose[:3, 3])[:, :2])
        cameras.append((pose[:2, 3], obs.ceiling_height_m))
    return build_plan(evidence, fans, cameras, config.mapper.association, config.mapper.plan)
