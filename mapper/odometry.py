"""Frame-to-frame RGB-D odometry and keyframe selection (the mapper's front end).

Open3D's multi-scale tensor RGB-D odometry (by default point-to-plane
on depth at half resolution; ``method = "hybrid"`` adds intensity) tracks
each frame against the previous one, started from an ORB + PnP estimate of
the step, or else from the previous motion (constant velocity).

- A view whose surface normals leave a motion unobservable (a corridor, a
  lone wall; :func:`alignment_information`, on the readings the alignment
  uses) is tracked with intensity and depth at once; with no feature
  matches either (a blank wall), the motion along the blind directions is
  the prediction's (:func:`keep_observable`). Then the image's texture
  measures that motion where it can (:mod:`mapper.photometric`: a
  corridor's floor does, a blank wall does not).
- A step that departs from the prediction by more than a walking camera's
  acceleration is aligned again with the other method; the answer nearer
  the prediction is kept.
- A step that fails (too few correspondences, or faster than a hand-held
  camera moves) is retried with intensity and depth from no motion; failing
  that it keeps the guess and is flagged, so that the graph weakens that link.

Conventions: ``previous_from_current`` maps points of the current camera
frame into the previous one; chaining them gives ``world_from_camera``.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from frame_parser.frame import CameraIntrinsics, RGBDFrame
from frame_parser.open3d_loader import import_open3d
from mapper.config import KeyframeConfig, OdometryConfig
from mapper.photometric import blind_photometric_step, twist_matrix


@dataclass(frozen=True)
class OdometryStep:
    """The motion between two consecutive frames.

    Attributes
    ----------
    previous_from_current : (4, 4) float64
        Rigid transform, metres.
    fitness : float
        Share of pixels with a correspondence (0 when not tracked).
    ok : bool
        False when tracking failed and ``previous_from_current`` is the constant-velocity guess.
    doubtful : bool
        The view constrained the motion poorly (degenerate normals) or the step departed from the
        prediction: it may have slipped, so that a loop closure may soon have to undo it.
    """

    previous_from_current: np.ndarray
    fitness: float
    ok: bool
    doubtful: bool = False


class RGBDOdometry:
    """Tracks a stream of frames; call :meth:`track` with each frame in order."""

    def __init__(self, intrinsics: CameraIntrinsics, config: OdometryConfig | None = None) -> None:
        self.config = config or OdometryConfig()
        self._o3d = import_open3d()
        if self.config.threads > 0:
            self._o3d.utility.set_max_threads(int(self.config.threads))
        scale = self.config.scale
        self._size = (max(int(round(intrinsics.width * scale)), 16), max(int(round(intrinsics.height * scale)), 16))
        sx, sy = self._size[0] / intrinsics.width, self._size[1] / intrinsics.height
        matrix = np.array([[intrinsics.fx * sx, 0.0, (intrinsics.cx + 0.5) * sx - 0.5],
                           [0.0, intrinsics.fy * sy, (intrinsics.cy + 0.5) * sy - 0.5],
                           [0.0, 0.0, 1.0]])
        self._camera_matrix = matrix
        core = self._o3d.core
        self._intrinsics = core.Tensor(matrix, core.Dtype.Float64)
        odometry = self._o3d.t.pipelines.odometry
        self._method = odometry_method(self._o3d, self.config.method)
        self._criteria = [odometry.OdometryConvergenceCriteria(int(n)) for n in self.config.iterations]
        self._fallback = odometry.Method.Hybrid
        self._loss = odometry.OdometryLossParams(self.config.depth_outlier_m, 0.05, 0.1)
        self._previous = None
        self._previous_gray: np.ndarray | None = None
        self._velocity = np.eye(4)
        self._trusted = False
        """Whether the constant-velocity prediction may be coasted onto (see OdometryConfig.max_coast_s)."""
        self._steady = np.eye(4)
        """The last step that was trusted: what a blind view's unseen motion is taken from after a surprise."""
        self._coasting = 0
        """Frames coasted in a row."""
        self._time: float | None = None
        self._features = None
        self._orb = cv2.ORB_create(nfeatures=1000)
        self._matcher = cv2.BFMatcher(cv2.NORM_HAMMING, crossCheck=True)
        self._dt = 1.0 / 30.0
        self.coasted = 0
        """Frames that took weakly seen motion from the prediction (both aligners unbelievable)."""
        self.photometric = 0
        """Degenerate frames whose blind motion the image's texture measured (:mod:`mapper.photometric`)."""

    def state(self) -> dict:
        """The tracker's memory besides the previous frame itself (see :meth:`restore`), for a checkpoint."""
        return {"velocity": self._velocity.copy(), "steady": self._steady.copy(), "trusted": self._trusted,
                "coasting": self._coasting,
                "time": self._time, "dt": self._dt, "coasted": self.coasted, "photometric": self.photometric}

    def restore(self, state: dict, previous: RGBDFrame | None) -> None:
        """Continue after ``previous``, the last frame tracked before :meth:`state` was taken.

        The previous image and its ORB features are recomputed from the frame
        (both are deterministic functions of it), so a resumed run tracks the
        next frame exactly as the uninterrupted run did.
        """
        self._velocity = np.array(state["velocity"], np.float64)
        self._steady = np.array(state.get("steady", state["velocity"]), np.float64)
        self._trusted, self._coasting = bool(state["trusted"]), int(state["coasting"])
        self._time, self._dt, self.coasted = state["time"], float(state["dt"]), int(state["coasted"])
        self.photometric = int(state.get("photometric", 0))
        self._previous = self._previous_gray = self._features = None
        if previous is not None:
            self._previous, self._previous_gray, _ = self._image(previous)
            if self.config.feature_guess:
                self._features = self._features_of(previous)

    def _features_of(self, frame: RGBDFrame) -> tuple:
        """ORB keypoints, descriptors and the depth they are lifted with."""
        keypoints, descriptors = self._orb.detectAndCompute(cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2GRAY), None)
        return keypoints, descriptors, frame.depth_m

    def _image(self, frame: RGBDFrame):
        """Open3D's RGBD image of ``frame`` at tracking scale; and its intensity (0-1) and depth there."""
        o3d = self._o3d
        rgb = cv2.resize(frame.rgb, self._size, interpolation=cv2.INTER_AREA)
        if self.config.depth_downsample == "mean":
            depth = block_mean_depth(frame.depth_m, self._size, self.config.depth_block_jump)
        else:
            depth = cv2.resize(frame.depth_m.astype(np.float32), self._size, interpolation=cv2.INTER_NEAREST)
        gray = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY).astype(np.float32) / 255.0
        image = o3d.t.geometry.RGBDImage(o3d.t.geometry.Image(np.ascontiguousarray(rgb)),
                                         o3d.t.geometry.Image(np.ascontiguousarray(depth)))
        return image, gray, depth

    def _measure_blind(self, previous_gray: np.ndarray, gray: np.ndarray, depth: np.ndarray,
                       transform: np.ndarray, predicted: np.ndarray, featured: bool,
                       information: np.ndarray) -> np.ndarray:
        """``transform`` with the motion along the blind directions measured on the image's texture.

        Measured twice, from the prediction's blind motion (damped without features, as for a blank wall)
        and from one acceleration gate beside it: the texture decided only if both starts end within a
        quarter gate of each other, and within a gate of the prediction (a walking camera's acceleration).
        Then the directions the texture pins take the image's answer and the others the prediction's;
        otherwise ``transform`` stays as the alignment logic left it. A sliver of floor under a blank
        wall pins nothing for sure: the answer then stays where it was started.
        """
        prior = predicted.copy()
        if not featured:
            prior[:3, 3] *= self.config.blind_damping
        start = keep_observable(prior, transform, information, self.config.degenerate_eigenvalue)
        values, vectors = np.linalg.eigh(information)
        blind = vectors[:, values < self.config.degenerate_eigenvalue]
        gate = self.config.max_accel_m_s2 * self._dt ** 2

        def measure(begin: np.ndarray):
            return blind_photometric_step(previous_gray, gray, depth, self._camera_matrix, begin, blind,
                                          depth_max_m=self.config.depth_max_m, sigma_m=self.config.photometric_sigma_m)

        first = measure(start)
        if first.measured == 0 or self._gates_apart(start, first.previous_from_current) > 1.0:
            return transform
        aside = start @ twist_matrix(blind @ np.full(blind.shape[1], gate / np.sqrt(max(blind.shape[1], 1))))
        second = measure(aside)
        step = first.previous_from_current
        if second.measured == 0 or self._gates_apart(step, second.previous_from_current) > 0.25:
            return transform
        self.photometric += 1
        return step

    def track(self, frame: RGBDFrame) -> OdometryStep:
        """Motion from the previous frame to ``frame`` (identity for the first)."""
        image, gray, depth = self._image(frame)
        previous, self._previous = self._previous, image
        previous_gray, self._previous_gray = self._previous_gray, gray
        dt, self._time = frame.timestamp - self._time if self._time is not None else 0.0, frame.timestamp
        if previous is None:
            return OdometryStep(np.eye(4), 1.0, True)
        self._dt = dt if dt > 0 else 1.0 / 30.0
        guess, featured = self._velocity, False
        if self.config.feature_guess:
            features = self._feature_guess(frame)
            if features is not None:
                guess, featured = features, True
        method = self._method
        # What the alignment can see: readings past depth_max_m are not aligned on, so they pin nothing (the
        # far end of a corridor at 4-4.5 m made a walk along it look seen, and depth alone then stalled).
        aligned_depth = np.where(frame.depth_m <= self.config.depth_max_m, frame.depth_m, 0.0)
        information = alignment_information(aligned_depth, frame.intrinsics, smooth=self.config.smooth_normals)
        degenerate = information is None or \
            np.linalg.eigvalsh(information[3:, 3:])[0] < self.config.degenerate_eigenvalue
        if method != self._fallback and degenerate:
            method = self._fallback  # too few surface orientations to pin translation: add intensity
        transform, fitness = self._align(image, previous, guess, method)
        blind_prior = None  # where the motion depth cannot see comes from, in a degenerate view
        # The prediction for it: the last step, unless that step was itself a surprise (a weakly seen view
        # that slid, a turn's first frame) -- carried on, one slide becomes many: then the last trusted one.
        predicted = self._velocity if self._trusted or not self.config.steady_prior else self._steady
        if degenerate and information is not None and self.config.keep_prediction:
            if not featured:
                # No features (a blank wall): the prediction's, its translation damped so that a camera that stops
                # (to turn, say) in front of the wall is not carried on forever.
                blind_prior = predicted.copy()
                blind_prior[:3, 3] *= self.config.blind_damping  # turning goes on, walking may have stopped
            elif self.config.confirm_features and self._gates_apart(guess, transform) > 1.0:
                # The alignment moved the feature guess where depth can see: its blind part is no better (matches
                # on a blank wall's noise or a carpet's speckle), and the prediction's is.
                blind_prior = predicted
        if blind_prior is not None:
            transform = keep_observable(blind_prior, transform, information, self.config.degenerate_eigenvalue)
        coasted = self.coasted
        if self.config.max_accel_m_s2 > 0 and self._surprise(transform) > 1.0:
            transform, fitness = self._second_opinion(image, previous, guess, method, transform, fitness, information)
            if blind_prior is not None and self.config.confirm_features:
                # The second opinion aligns from other starts: their blind part is theirs, not the view's.
                transform = keep_observable(blind_prior, transform, information, self.config.degenerate_eigenvalue)
        if degenerate and information is not None and self.config.blind_photometric:
            transform = self._measure_blind(previous_gray, gray, depth, transform, predicted, featured, information)
        ok = self._plausible(transform, fitness)
        if not ok and self._method != self._fallback:
            # Depth alone slides along a lone plane (a wall filling the view): intensity pins it.
            transform, fitness = self._align(image, previous, np.eye(4), self._fallback)
            ok = self._plausible(transform, fitness)
        if not ok:
            transform = guess if self._plausible(guess, 1.0) else np.eye(4)
        surprising = self.config.max_accel_m_s2 > 0 and self._surprise(transform) > 1.0
        doubtful = bool(degenerate or not ok or surprising)
        # A step that still departs from the prediction after a second opinion makes a poor prediction itself:
        # the next frame is not coasted onto it. Coasting keeps the prediction's trust, but only for so long
        # (a real change of motion while the view is blind must win in the end).
        self._coasting = self._coasting + 1 if self.coasted > coasted else 0
        self._trusted = ok and (not surprising or 0 < self._coasting * self._dt <= self.config.max_coast_s)
        self._velocity = transform
        if self._trusted:
            self._steady = transform
        return OdometryStep(transform, fitness, ok, doubtful)

    def _second_opinion(self, image, previous, guess: np.ndarray, method, transform: np.ndarray, fitness: float,
                        information: np.ndarray | None) -> tuple[np.ndarray, float]:
        """A step that departs from the constant-velocity prediction, aligned again; (transform, fitness).

        Either a jolt no walking camera makes, or the prediction itself is
        wrong (a turn that stops or starts): align again from no motion, and
        with the other method; the best-supported answer wins (fitness is
        compared within one method only: intensity terms make the hybrid's
        run higher), and the other method's only when it is nearer the
        prediction — but not over an answer both starts agreed on unless it
        has more support (a turn that starts within one frame: the stale
        prediction pulls the other method its way). Still unbelievable, the
        directions the view constrains only weakly take the prediction.
        """
        agreed = False  # two starts converged to one answer: the view, not the start, decided it
        if not np.allclose(guess, np.eye(4)):
            still, still_fitness = self._align(image, previous, np.eye(4), method)
            agreed = self._gates_apart(still, transform) < 1.0
            if still_fitness > fitness:
                transform, fitness = still, still_fitness
        if self._surprise(transform) > 1.0:
            other = self._fallback if method != self._fallback else odometry_method(self._o3d, "point_to_plane")
            candidate, candidate_fitness = self._align(image, previous, guess, other)
            # Nearer the prediction wins; against an answer two starts agreed on, only with more support.
            if self._surprise(candidate) < self._surprise(transform) and candidate_fitness >= self.config.min_fitness \
                    and (not agreed or candidate_fitness > fitness):
                transform, fitness = candidate, candidate_fitness
        if self.config.coast_surprise > 0 and self._surprise(transform) > self.config.coast_surprise \
                and information is not None and self._trusted:
            transform = keep_observable(self._velocity, transform, information, self.config.weak_eigenvalue)
            self.coasted += 1
        return transform, fitness

    def _feature_guess(self, frame: RGBDFrame) -> np.ndarray | None:
        """previous_from_current from ORB matches: previous 3D points against current pixels (PnP + RANSAC).

        Dense alignment converges only from near the answer; a large step (a
        quick turn, a low frame rate) starts it from this guess instead.
        """
        previous, self._features = self._features, self._features_of(frame)
        keypoints, descriptors = self._features[:2]
        if previous is None or descriptors is None or previous[1] is None or len(keypoints) < 20:
            return None
        prev_keypoints, prev_descriptors, prev_depth = previous
        matches = self._matcher.match(prev_descriptors, descriptors)
        if len(matches) < 20:
            return None
        k = frame.intrinsics
        uv_prev = np.array([prev_keypoints[m.queryIdx].pt for m in matches])
        uv_cur = np.array([keypoints[m.trainIdx].pt for m in matches])
        rows = np.clip(np.round(uv_prev[:, 1]).astype(int), 0, k.height - 1)
        cols = np.clip(np.round(uv_prev[:, 0]).astype(int), 0, k.width - 1)
        z = prev_depth[rows, cols].astype(np.float64)
        keep = (z > 0.3) & (z < self.config.depth_max_m)
        if keep.sum() < 20:
            return None
        points = np.stack([(uv_prev[keep, 0] - k.cx) / k.fx * z[keep], (uv_prev[keep, 1] - k.cy) / k.fy * z[keep],
                           z[keep]], axis=1)
        ok, rvec, tvec, inliers = cv2.solvePnPRansac(points, uv_cur[keep], k.camera_matrix, None,
                                                     reprojectionError=2.0, iterationsCount=100,
                                                     flags=cv2.SOLVEPNP_EPNP)
        if not ok or inliers is None or len(inliers) < 15:
            return None
        current_from_previous = np.eye(4)
        current_from_previous[:3, :3] = cv2.Rodrigues(rvec)[0]
        current_from_previous[:3, 3] = tvec.ravel()
        guess = np.linalg.inv(current_from_previous)
        return guess if self._plausible(guess, 1.0) else None

    def _align(self, image, previous, guess: np.ndarray, method) -> tuple[np.ndarray, float]:
        o3d = self._o3d
        try:
            result = o3d.t.pipelines.odometry.rgbd_odometry_multi_scale(
                image, previous, self._intrinsics, o3d.core.Tensor(guess), 1.0, self.config.depth_max_m,
                self._criteria, method, self._loss)
            return result.transformation.numpy().astype(np.float64), float(result.fitness)
        except RuntimeError:  # Open3D raises when too few pixels correspond
            return guess, 0.0

    def _surprise(self, transform: np.ndarray) -> float:
        """How far a step departs from the constant-velocity prediction, in units of the acceleration gates."""
        return self._gates_apart(self._velocity, transform)

    def _gates_apart(self, a: np.ndarray, b: np.ndarray) -> float:
        """How far two steps differ, in units of the acceleration gates over one frame."""
        translation, rotation = motion_since(np.linalg.inv(a) @ b)
        dt2 = self._dt ** 2
        return max(translation / (self.config.max_accel_m_s2 * dt2),
                   rotation / (self.config.max_angular_accel_deg_s2 * dt2))

    def _plausible(self, transform: np.ndarray, fitness: float) -> bool:
        """Enough correspondences and a motion a hand-held camera makes in the time between two frames."""
        if fitness < self.config.min_fitness or not np.all(np.isfinite(transform)):
            return False
        translation, rotation = motion_since(transform)
        return translation <= self.config.max_speed_m_s * self._dt and rotation <= self.config.max_turn_deg_s * self._dt


def block_mean_depth(depth_m: np.ndarray, size: tuple[int, int], max_jump: float) -> np.ndarray:
    """Depth resized to ``size`` (width, height); at exactly half size, the mean of each 2 x 2 block.

    A block's mean is taken over its valid readings (at least two) when they
    spread less than ``max_jump`` times their depth; a block across a depth
    edge, or at any other size, keeps the nearest-neighbour reading.
    Averaging four readings halves the sensor's noise, and point-to-plane
    alignment on noisy normals underestimates each step (regression
    dilution): on a simulated tour with Kinect noise the median step error
    fell from 2.1 to 0.7 mm.

    Parameters
    ----------
    depth_m : (H, W) float
        Metres, 0 where there is no reading.
    size : (w, h)
    max_jump : float
        Largest spread of a block's readings, as a fraction of their mean.

    Returns
    -------
    (h, w) float32
    """
    depth = depth_m.astype(np.float32, copy=False)
    nearest = cv2.resize(depth, size, interpolation=cv2.INTER_NEAREST)
    height, width = depth.shape
    if (width // 2, height // 2) != tuple(size):
        return nearest
    rows, cols = size[1] * 2, size[0] * 2
    # The four readings of each block as four strided views (no copies of the whole image).
    quarters = [depth[i:rows:2, j:cols:2] for i in (0, 1) for j in (0, 1)]
    count = np.zeros(quarters[0].shape, np.float32)
    total = np.zeros(quarters[0].shape, np.float32)
    high = np.zeros(quarters[0].shape, np.float32)
    low = np.full(quarters[0].shape, np.inf, np.float32)
    for quarter in quarters:
        valid = quarter > 0
        count += valid
        total += quarter  # a missing reading is 0 and adds nothing
        np.maximum(high, quarter, out=high)
        np.minimum(low, np.where(valid, quarter, np.inf), out=low)
    mean = total / np.maximum(count, 1.0)
    agree = (count >= 2) & (high - low <= max_jump * mean)
    return np.where(agree, mean, nearest).astype(np.float32)


def odometry_method(o3d, name: str):
    """Open3D's odometry method enum for a config name."""
    method = o3d.t.pipelines.odometry.Method
    return {"hybrid": method.Hybrid, "intensity": method.Intensity, "point_to_plane": method.PointToPlane}[name]


def alignment_information(depth_m: np.ndarray, intrinsics: CameraIntrinsics,
                          grid: tuple[int, int] = (80, 60), smooth: bool = False,
                          max_jump: float = 0.05) -> np.ndarray | None:
    """Information matrix of point-to-plane alignment on this view, (6, 6), per point; None with too few normals.

    The mean of J^T J over a coarse grid of the view's points p and surface
    normals n, with J = [p x n, n] the derivative of a point-to-plane
    residual by a small motion (rotation vector, translation) of the camera.
    Its eigenvectors of near-zero eigenvalue are the motions depth cannot
    see: along a corridor (walls and floor only), or sliding and spinning in
    front of a lone wall (Zhang, Kaess & Singh, "On degeneracy of
    optimization-based state estimation problems", ICRA 2016).

    With ``smooth``, each grid cell's point is the mean of its readings
    (none where fewer than half read, or where they spread more than
    ``max_jump`` times their depth), and triangles across a depth edge give
    no normal: one reading per cell carries the sensor's full noise (1 cm at
    2.5 m on a 4 cm cell spacing), whose tilted normals raise every
    eigenvalue, and an occluding edge's triangles point sideways.
    """
    gw, gh = grid
    if smooth:
        depth = _cell_mean_depth(depth_m, grid, max_jump)
    else:
        depth = cv2.resize(depth_m.astype(np.float32), (gw, gh), interpolation=cv2.INTER_NEAREST)
    step_u, step_v = intrinsics.width / gw, intrinsics.height / gh
    u = ((np.arange(gw) + 0.5) * step_u - 0.5 - intrinsics.cx) / intrinsics.fx
    v = ((np.arange(gh) + 0.5) * step_v - 0.5 - intrinsics.cy) / intrinsics.fy
    points = np.stack([u[None, :] * depth, v[:, None] * depth, depth], axis=-1).astype(np.float64)
    normals = np.cross(points[:-1, 1:] - points[:-1, :-1], points[1:, :-1] - points[:-1, :-1])
    valid = (depth[1:, :-1] > 0) & (depth[:-1, 1:] > 0) & (depth[:-1, :-1] > 0)
    if smooth:  # a triangle across a depth edge has no surface normal
        d0 = depth[:-1, :-1]
        valid &= (np.abs(depth[:-1, 1:] - d0) < max_jump * d0) & (np.abs(depth[1:, :-1] - d0) < max_jump * d0)
    normals, points = normals[valid], points[:-1, :-1][valid]
    length = np.linalg.norm(normals, axis=1)
    keep = length > 1e-9
    normals, points = normals[keep] / length[keep, None], points[keep]
    if len(normals) < 10:
        return None
    jacobian = np.concatenate([np.cross(points, normals), normals], axis=1)
    return jacobian.T @ jacobian / len(jacobian)


def _cell_mean_depth(depth_m: np.ndarray, grid: tuple[int, int], max_jump: float) -> np.ndarray:
    """Mean depth of each grid cell's readings; 0 where fewer than half read or they spread past ``max_jump``."""
    depth = depth_m.astype(np.float32, copy=False)
    valid = (depth > 0).astype(np.float32)
    share = cv2.resize(valid, grid, interpolation=cv2.INTER_AREA)
    total = cv2.resize(depth, grid, interpolation=cv2.INTER_AREA)
    squares = cv2.resize(depth * depth, grid, interpolation=cv2.INTER_AREA)
    enough = share >= 0.5
    mean = np.where(enough, total / np.maximum(share, 1e-6), 0.0)
    spread = np.sqrt(np.maximum(np.where(enough, squares / np.maximum(share, 1e-6), 0.0) - mean ** 2, 0.0))
    return np.where(enough & (spread < max_jump * mean), mean, 0.0).astype(np.float32)


def geometric_degeneracy(depth_m: np.ndarray, intrinsics: CameraIntrinsics, grid: tuple[int, int] = (80, 60)) -> float:
    """Smallest eigenvalue of the scatter of surface normals (mean n n^T) on a coarse grid, in [0, 1/3].

    Point-to-plane alignment cannot see a translation orthogonal to every
    normal in view: walking along a corridor (walls and floor only), or facing
    a single wall. Near 0 means such a direction exists.
    """
    information = alignment_information(depth_m, intrinsics, grid)
    return 0.0 if information is None else float(np.linalg.eigvalsh(information[3:, 3:])[0])


def keep_observable(guess: np.ndarray, aligned: np.ndarray, information: np.ndarray, threshold: float) -> np.ndarray:
    """``aligned`` where the view constrains the motion, ``guess`` along the directions it does not.

    The step from ``guess`` to ``aligned`` as a small motion (rotation vector,
    translation) loses its components along the eigenvectors of
    ``information`` whose eigenvalue is below ``threshold`` ("solution
    remapping", Zhang et al. 2016): depth alone lets the estimate drift there
    on noise, the prediction is the better answer.
    """
    delta = np.linalg.inv(guess) @ aligned
    twist = np.r_[cv2.Rodrigues(np.ascontiguousarray(delta[:3, :3]))[0].ravel(), delta[:3, 3]]
    values, vectors = np.linalg.eigh(information)
    blind = vectors[:, values < threshold]
    twist = twist - blind @ (blind.T @ twist)
    return guess @ twist_matrix(twist)


def motion_since(reference_from_camera: np.ndarray) -> tuple[float, float]:
    """(translation m, rotation degrees) of a relative pose."""
    rotation = reference_from_camera[:3, :3]
    angle = np.degrees(np.arccos(np.clip((np.trace(rotation) - 1.0) / 2.0, -1.0, 1.0)))
    return float(np.linalg.norm(reference_from_camera[:3, 3])), float(angle)


def is_keyframe(keyframe_from_camera: np.ndarray, frames_since: int, config: KeyframeConfig) -> bool:
    """Whether a frame this far from the last keyframe becomes one."""
    translation, rotation = motion_since(keyframe_from_camera)
    return (translation >= config.min_translation_m or rotation >= config.min_rotation_deg
            or frames_since >= config.max_gap_frames)
