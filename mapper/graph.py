"""The factor graph: keyframe poses and wall planes, optimized incrementally with iSAM2.

Variables: ``X(k)`` a Pose3 per keyframe (world_from_camera), ``W(j)`` an
OrientedPlane3 per wall landmark (door jambs too, from ``JAMB_ID_BASE``), and
``F(m)`` an OrientedPlane3 per piece of the floor: the floor is a chain of
landmarks, each measured by ``GraphConfig.floor_landmark_keyframes``
keyframes, so that no variable joins every keyframe of the map
(:meth:`WallGraph._floor_landmark_factors`); with 0 the floor is the known
plane z = 0 instead and each keyframe's floor a unary factor on its pose
(:meth:`WallGraph._floor_factor`).
Factors:

- a prior on the first keyframe (it defines the world frame: z up, x and y
  along its Manhattan axes, the floor at z = 0);
- ``BetweenFactorPose3`` from odometry between consecutive keyframes;
- the floor a keyframe's parse found, Huber-weighted: an ``OrientedPlane3Factor``
  on its floor piece, whose normal an ``OrientedPlane3DirectionPrior`` holds
  along up and whose height a ``CustomFactor`` holds at the world's floor;
- ``OrientedPlane3Factor`` for every wall a keyframe's parse found,
  Huber-weighted: GTSAM 4.3's Python binding of this factor takes only a
  Gaussian noise model (``noiseModel.Robust`` is refused), so the Huber
  weight is applied when the factor is added, from its residual under the
  current estimate (sigma / sqrt(w), w = k / |whitened residual| beyond k);
  a wrong association thus pulls with a bounded force. Association gating
  (``mapper.association``) keeps most wrong matches out in the first place;
- the Manhattan structure as ``OrientedPlane3DirectionPrior``: each wall's
  normal along its world axis (the floor's is z by construction). Walls measured in a
  keyframe thus fix that keyframe's yaw absolutely (its floor, its tilt),
  which is what corrects odometry drift.

GTSAM writes a plane as n . x + d = 0; the parser as n . x = d. A landmark
seen once still has its three degrees of freedom fixed (one measurement of
three components plus the direction prior), so iSAM2 never sees an
indeterminate system from a wall seen by one keyframe only.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from mapper.config import GraphConfig


JAMB_ID_BASE = 1_000_000
"""Landmark ids from here on are door jambs (:mod:`mapper.jambs`): planes like walls, with sigmas of their own."""


def _gtsam():
    import gtsam

    return gtsam


class WallGraph:
    """Incremental graph of keyframe poses, wall landmarks and the floor."""

    def __init__(self, config: GraphConfig | None = None) -> None:
        gtsam = _gtsam()
        self.config = config or GraphConfig()
        params = gtsam.ISAM2Params()
        params.setRelinearizeThreshold(self.config.relinearize_threshold)
        self._isam = gtsam.ISAM2(params)
        self._keyframes: list[int] = []
        self._floor_z: float | None = None  # the floor's height in the world: where the first keyframe saw it
        self._floor_piece: int | None = None  # with GraphConfig.floor_landmark_keyframes: the floor landmark in use
        self._floor_seen = 0  # ... and how many keyframes have measured it
        self._anchors: dict[int, _Anchor] = {}  # wall j (every wall in the graph): its latest factor
        self.thinned = 0  # wall measurements left out of the graph (GraphConfig.tie_spacing_m)
        self.wall_factors = 0  # wall measurements in it
        self.update_ms: list[float] = []  # iSAM2 update per keyframe
        self.estimate_ms: list[float] = []  # the back-substitution after it (iSAM2's wildfire: the changed part only)
        self.journal: list[tuple[str, tuple]] = []
        """Every call that changed the graph, with its arguments: replaying them rebuilds it exactly
        (iSAM2 itself cannot be saved; see :meth:`replay`)."""

    @classmethod
    def replay(cls, config: GraphConfig | None, journal: list[tuple[str, tuple]]) -> "WallGraph":
        """A graph rebuilt by repeating ``journal``'s calls in order (a checkpoint's graph).

        iSAM2 is deterministic, so the result equals the graph that wrote the
        journal bit for bit.
        """
        graph = cls(config)
        for name, args in journal:
            {"add_keyframe": graph.add_keyframe, "tie": graph.tie, "settle": graph.settle}[name](*args)
        return graph

    # -- keys ---------------------------------------------------------------------------------
    @staticmethod
    def _x(k: int) -> int:
        return _gtsam().symbol("x", k)

    @staticmethod
    def _w(j: int) -> int:
        return _gtsam().symbol("w", j)

    @staticmethod
    def _f(m: int) -> int:
        return _gtsam().symbol("f", m)

    # -- noise models ---------------------------------------------------------------------------
    def _huber(self, sigmas: np.ndarray, measured: np.ndarray, pose, key: int):
        """Diagonal noise with the Huber weight of the measurement's residual under the current estimate."""
        gtsam = _gtsam()
        sigmas = np.asarray(sigmas, np.float64)
        if self._keyframes and self._isam.valueExists(key):
            predicted = self._plane(key).transform(pose)
            residual = gtsam.OrientedPlane3(np.asarray(measured, np.float64)).errorVector(predicted)
            sigmas = self._huber_scaled(sigmas, float(np.linalg.norm(residual / sigmas)))
        return gtsam.noiseModel.Diagonal.Sigmas(sigmas)

    def _wall_sigmas(self, distance_m: float, j: int = 0) -> np.ndarray:
        """Sigmas (normal, normal, distance) of a measurement of landmark ``j`` at ``distance_m``: a wall's, or
        from ``JAMB_ID_BASE`` on a door jamb's (:mod:`mapper.jambs`)."""
        c = self.config
        if j >= JAMB_ID_BASE:
            return np.array([c.jamb_normal_rad, c.jamb_normal_rad, c.jamb_distance_m + c.jamb_distance_per_m2 * distance_m**2])
        return np.array([c.wall_normal_rad, c.wall_normal_rad, c.wall_distance_m + c.wall_distance_per_m2 * distance_m**2])

    # -- building ------------------------------------------------------------------------------
    def add_keyframe(self, k: int, world_from_camera_guess: np.ndarray, previous: int | None = None,
                     previous_from_camera: np.ndarray | None = None, tracking_ok: bool = True,
                     link_scale: float = 1.0,
                     floor_c: tuple[np.ndarray, float] | None = None,
                     walls: list[tuple[int, np.ndarray, np.ndarray, float]] = (),
                     eye_height_m: float | None = None, loose_vertical: bool = False) -> None:
        """Add keyframe ``k`` with its factors and update iSAM2.

        Parameters
        ----------
        k : int
            Keyframe id (any integer, unique).
        world_from_camera_guess : (4, 4)
            Initial pose (odometry chained onto the optimized previous keyframe).
        previous, previous_from_camera : int, (4, 4), optional
            The previous keyframe and the odometry between them.
        tracking_ok : bool
            False widens the odometry link (tracking failed somewhere along it).
        link_scale : float
            Multiplies the odometry sigmas (ground-truth poses: ``gt_link_factor``).
        floor_c : ((3,), float), optional
            The floor measured in the camera frame: unit normal (up) and d of n . x = d.
        walls : list of (landmark j, axis_w (3,), normal_c (3,), d)
            Wall measurements: landmark id, the landmark's world Manhattan axis
            (used when j is new), and the plane in the camera frame (n . x = d).
        eye_height_m : float, optional
            The camera's usual height above the floor; a keyframe without a
            floor is held near it (``GraphConfig.eye_height_m`` sigma).
        loose_vertical : bool
            Widen the odometry link along the world's vertical only (by
            ``lost_factor``): the keyframe's own floor placed its height
            (a vertical slip), and the link still holds it in the horizontal.
        """
        copy = _frozen_copy
        self.journal.append(("add_keyframe", (k, copy(world_from_camera_guess), previous, copy(previous_from_camera),
                                              tracking_ok, link_scale, copy(floor_c), copy(list(walls)), eye_height_m,
                                              loose_vertical)))
        gtsam = _gtsam()
        c = self.config
        graph, values = gtsam.NonlinearFactorGraph(), gtsam.Values()
        pose = gtsam.Pose3(np.asarray(world_from_camera_guess, np.float64))
        values.insert(self._x(k), pose)
        if not self._keyframes:
            sigmas = np.r_[np.full(3, c.prior_rotation_rad), np.full(3, c.prior_translation_m)]
            graph.add(gtsam.PriorFactorPose3(self._x(k), pose, gtsam.noiseModel.Diagonal.Sigmas(sigmas)))
        if previous is not None and previous_from_camera is not None:
            scale = link_scale * (1.0 if tracking_ok else c.lost_factor)
            sigmas = scale * np.r_[np.full(3, c.odometry_rotation_rad), np.full(3, c.odometry_translation_m)]
            noise = gtsam.noiseModel.Diagonal.Sigmas(sigmas)
            if tracking_ok and loose_vertical:
                # The link's error is in the keyframe's camera frame ([rotation, translation]): widen the
                # translation along the world's up, seen from this camera, and nothing else.
                up_c = np.asarray(world_from_camera_guess, np.float64)[:3, :3].T @ np.array([0.0, 0.0, 1.0])
                covariance = np.diag(sigmas**2)
                covariance[3:, 3:] += (c.lost_factor**2 - 1.0) * sigmas[3] ** 2 * np.outer(up_c, up_c)
                noise = gtsam.noiseModel.Gaussian.Covariance(covariance)
            graph.add(gtsam.BetweenFactorPose3(self._x(previous), self._x(k),
                                               gtsam.Pose3(np.asarray(previous_from_camera, np.float64)), noise))
        if floor_c is not None:
            normal, d = floor_c
            if self._floor_z is None:
                self._floor_z = float(world_from_camera_guess[2][3]) + float(d)
            if c.floor_landmark_keyframes > 0:
                self._floor_landmark_factors(k, pose, normal, float(d), graph, values)
            else:
                graph.add(self._floor_factor(k, pose, normal, -float(d), c.floor_normal_rad, c.floor_distance_m))
        elif self._floor_z is not None and eye_height_m is not None and c.eye_height_m > 0:
            # No floor in view (a blank wall, a window): the camera is still carried at about the usual height,
            # which keeps a drifting odometry from sinking it through the floor. Up in the camera frame is taken
            # from the guess, so only the distance to the floor is constrained.
            up_c = pose.rotation().matrix().T @ np.array([0.0, 0.0, 1.0])
            graph.add(self._floor_factor(k, pose, up_c, eye_height_m, _FREE, c.eye_height_m, robust=False))
        removed, anchored = [], []  # factors the update replaces; (position in graph, wall) of anchor factors
        for j, axis_w, normal, d in walls:
            anchor = self._anchors.get(j)
            if anchor is not None and self._near(anchor, pose):
                self.thinned += 1
                if c.thinned_direction:
                    graph.add(self._direction_factor(k, pose, normal, axis_w))
                if c.thinned_offset and anchor.k == k:  # the same wall twice in one keyframe (two pieces)
                    anchor.offsets.append(float(d))
                elif c.thinned_offset:
                    # The plane seen from here, in the anchor keyframe's frame (x_a = R x + t): n_a . x_a = d + n_a . t.
                    anchor_from_camera = self._isam.calculateEstimatePose3(self._x(anchor.k)).between(pose)
                    normal_a = anchor_from_camera.rotation().matrix() @ np.asarray(normal, np.float64)
                    anchor.offsets.append(float(d) + float(normal_a @ anchor_from_camera.translation()))
                continue
            if anchor is not None:
                self._pool(anchor, j, graph, removed)  # its successor is made here; it is done with
            else:
                # Start the landmark on its Manhattan axis, at the measured offset (GTSAM's d = -offset).
                offset = _offset_along(_plane_to_world(pose, normal, d), axis_w)
                values.insert(self._w(j), gtsam.OrientedPlane3(gtsam.Unit3(np.asarray(axis_w, np.float64)), -offset))
                graph.add(gtsam.OrientedPlane3DirectionPrior(self._w(j), np.r_[axis_w, 0.0],
                                                             gtsam.noiseModel.Isotropic.Sigma(2, c.manhattan_rad)))
            self._anchors[j] = _Anchor(k, np.asarray(pose.translation(), np.float64), len(self._keyframes),
                                       np.array(normal, np.float64), [float(d)])
            graph.add(self._wall_factor(k, j, normal, d, pose))
            anchored.append((graph.size() - 1, j))
            self.wall_factors += 1
        started = time.perf_counter()
        result = self._isam.update(graph, values, removed)
        updated = time.perf_counter()
        self._isam.getDelta()  # back-substitution where the update changed something; estimates are read per key
        self._remember_indices(result, anchored)
        self.update_ms.append(1000.0 * (updated - started))
        self.estimate_ms.append(1000.0 * (time.perf_counter() - updated))
        self._keyframes.append(k)

    def _remember_indices(self, result, anchored: list[tuple[int, int]]) -> None:
        """Note in each wall's anchor the iSAM2 index of its factor: ``anchored`` holds (position in the
        update's graph, wall) and ``result`` is the update's ISAM2Result."""
        indices = result.getNewFactorsIndices()
        for position, j in anchored:
            self._anchors[j].index = int(indices[position])

    def _pool(self, anchor: "_Anchor", j: int, graph, removed: list) -> bool:
        """Replace ``anchor``'s factor by one measuring the mean of the offsets pooled into it, if any were
        pooled since its factor was made (whether it did).

        Done when the wall gets its next anchor (or at :meth:`settle`), so the
        wall is touched once per anchor, not once per measurement: the update
        then stays as cheap as without pooling.
        """
        if len(anchor.offsets) <= anchor.pooled or anchor.index is None:
            return False
        removed.append(anchor.index)
        pose = self._isam.calculateEstimatePose3(self._x(anchor.k))
        graph.add(self._wall_factor(anchor.k, j, anchor.normal_c, float(np.mean(anchor.offsets)), pose,
                                    len(anchor.offsets)))
        anchor.pooled, anchor.index = len(anchor.offsets), None  # the new factor's index comes with the update
        return True

    def settle(self) -> None:
        """Put every offset still waiting in an anchor into the graph (before the final estimates)."""
        self.journal.append(("settle", ()))
        gtsam = _gtsam()
        graph, removed, anchored = gtsam.NonlinearFactorGraph(), [], []
        for j, anchor in self._anchors.items():
            if self._pool(anchor, j, graph, removed):
                anchored.append((graph.size() - 1, j))
        if removed:
            self._remember_indices(self._isam.update(graph, gtsam.Values(), removed), anchored)

    def _near(self, anchor: "_Anchor", pose) -> bool:
        """Whether a measurement from ``pose`` (the keyframe's guess) is thinned onto ``anchor``.

        Yes while the camera is within ``tie_spacing_m`` of the anchor keyframe
        and fewer than ``tie_keyframes`` keyframes have passed since it. The
        factors on a wall thus grow with the path along which it was seen, not
        with the keyframes that saw it.
        """
        c = self.config
        return c.tie_spacing_m > 0 and len(self._keyframes) - anchor.keyframes < c.tie_keyframes and \
            float(np.linalg.norm(np.asarray(pose.translation(), np.float64) - anchor.position)) < c.tie_spacing_m

    def tie(self, k: int, j: int, normal_c: np.ndarray, d: float) -> None:
        """Add keyframe ``k``'s measurement of a wall (n . x = d, camera frame) to landmark ``j`` as well.

        Used when two landmarks converged onto one plane: the younger one's
        latest measurement, given to the older, binds the two through that
        keyframe's pose (GTSAM has no plane-to-plane factor).
        """
        self.journal.append(("tie", (k, j, _frozen_copy(normal_c), d)))
        gtsam = _gtsam()
        graph = gtsam.NonlinearFactorGraph()
        graph.add(self._wall_factor(k, j, normal_c, d, self._isam.calculateEstimatePose3(self._x(k))))
        self.wall_factors += 1
        self._isam.update(graph, gtsam.Values())

    def _floor_landmark_factors(self, k: int, pose, normal_c: np.ndarray, d: float, graph, values) -> None:
        """Keyframe ``k``'s floor (n . x = d, camera frame) as an ``OrientedPlane3Factor`` on a floor landmark.

        The floor is a chain of landmarks (``GraphConfig.floor_landmark_keyframes``), each an OrientedPlane3
        ``F(m)`` with its normal held along the world's up (``OrientedPlane3DirectionPrior``) and measured by
        that many keyframes; the keyframe that starts the next one measures both, which joins them. A single
        floor landmark would join every keyframe of the map and sit at the root of iSAM2's Bayes tree, so
        that every update reached the whole tree (0.1 -> 2.2 ms from 100 to 1,000 keyframes); a piece joins
        only the keyframes of its stretch of path, and the update stays flat.
        """
        gtsam = _gtsam()
        c = self.config
        measured = np.r_[np.asarray(normal_c, np.float64), -d]
        sigmas = np.array([c.floor_normal_rad, c.floor_normal_rad, c.floor_distance_m])
        up = np.array([0.0, 0.0, 1.0])
        if self._floor_piece is None or self._floor_seen >= c.floor_landmark_keyframes:
            if self._floor_piece is not None:  # the handover: this keyframe measures the old piece too
                graph.add(gtsam.OrientedPlane3Factor(measured, self._huber(sigmas, measured, pose, self._f(self._floor_piece)),
                                                     self._x(k), self._f(self._floor_piece)))
            self._floor_piece = 0 if self._floor_piece is None else self._floor_piece + 1
            self._floor_seen = 0
            offset = _offset_along(_plane_to_world(pose, normal_c, d), up)
            values.insert(self._f(self._floor_piece), gtsam.OrientedPlane3(gtsam.Unit3(up), -offset))
            graph.add(gtsam.OrientedPlane3DirectionPrior(self._f(self._floor_piece), np.r_[up, 0.0],
                                                         gtsam.noiseModel.Isotropic.Sigma(2, c.manhattan_rad)))
            graph.add(self._floor_height_prior(self._floor_piece))
            noise = gtsam.noiseModel.Diagonal.Sigmas(sigmas)  # the piece is new: nothing to weigh it against
        else:
            noise = self._huber(sigmas, measured, pose, self._f(self._floor_piece))
        graph.add(gtsam.OrientedPlane3Factor(measured, noise, self._x(k), self._f(self._floor_piece)))
        self._floor_seen += 1

    def _floor_height_prior(self, m: int):
        """Floor landmark ``m`` at the world's floor height (``floor_height_m`` sigma): the pieces are one floor.

        GTSAM's Python binding has no prior factor on an OrientedPlane3, so it is a ``CustomFactor`` on the
        plane's distance, whose derivative by the plane's tangent (two for the normal, one for the distance)
        is [0, 0, 1]. Without it each piece would take the height its keyframes drifted to.
        """
        gtsam = _gtsam()
        target = -float(self._floor_z)  # GTSAM's plane n . x + d = 0: d = -height for n = up

        def error(factor, values, jacobians):
            plane = values.atOrientedPlane3(factor.keys()[0])
            if jacobians is not None:
                jacobians[0] = np.array([[0.0, 0.0, 1.0]])
            return np.array([plane.distance() - target])

        return gtsam.CustomFactor(gtsam.noiseModel.Isotropic.Sigma(1, self.config.floor_height_m), [self._f(m)], error)

    def _floor_factor(self, k: int, pose, normal_c: np.ndarray, height_m: float, normal_sigma_rad: float,
                      height_sigma_m: float, robust: bool = True):
        """Keyframe ``k`` sees the floor with up ``normal_c`` (camera frame), ``height_m`` below the camera.

        A unary factor on the pose: what the floor fixes is the camera's tilt
        (two rotation directions) and its height, and nothing else. It is a
        ``PriorFactorPose3`` on the pose that satisfies the measurement (the
        guess tilted onto it, at the measured height), whose square-root
        information weighs only those three directions; the other three
        (turning about up, moving across it) carry ``_FREE`` sigmas. Both
        keep this exact for any yaw and horizontal position: a pose that
        differs from the mean by those alone has its error in their span.

        The floor is a unary factor, not a plane landmark every keyframe sees,
        because such a landmark joins every keyframe of the map: the root of
        iSAM2's Bayes tree then holds it, every update's back-substitution
        reaches the whole tree, and the update time grows with the map
        (0.1 -> 2.2 ms over 100 -> 1,000 keyframes).
        The floor is the world's horizontal plane at the height the first
        keyframe that saw it gave it (z = 0 in a mapping run: the first
        keyframe defines the world), so there is nothing to estimate about it.
        """
        translation = np.asarray(pose.translation(), np.float64)
        normal = np.asarray(normal_c, np.float64) / np.linalg.norm(normal_c)
        rotation, angle = _turned_onto(pose.rotation().matrix(), normal, np.array([0.0, 0.0, 1.0]))
        mean = np.eye(4)
        mean[:3, :3], mean[:3, 3] = rotation, (translation[0], translation[1], self._floor_z + height_m)
        sigmas = np.array([normal_sigma_rad, normal_sigma_rad, height_sigma_m])
        if robust:
            sigmas = self._huber_scaled(sigmas, np.hypot(angle / normal_sigma_rad,
                                                         (translation[2] - mean[2, 3]) / height_sigma_m))
        # Pose3's tangent is [rotation, translation], both in the camera frame, where up is ``normal``.
        side, across = _perpendiculars(normal)
        return self._partial_prior(k, mean, [np.r_[side, 0, 0, 0], np.r_[across, 0, 0, 0], np.r_[0, 0, 0, normal]],
                                   sigmas)

    def _direction_factor(self, k: int, pose, normal_c: np.ndarray, axis_w: np.ndarray):
        """Keyframe ``k`` sees a wall along world axis ``axis_w`` with normal ``normal_c`` (camera frame).

        The measurement's direction only, as a unary factor on the pose's
        rotation (the two directions that turn ``normal_c``; :meth:`_floor_factor`
        explains the form): what a thinned wall measurement
        (``GraphConfig.tie_spacing_m``) still gives, for it is what holds the
        camera's heading while it turns on the spot. The wall's offset, which
        would join the pose to the landmark, is left out.
        """
        normal = np.asarray(normal_c, np.float64) / np.linalg.norm(normal_c)
        turned = pose.rotation().matrix() @ normal
        target = np.asarray(axis_w, np.float64) * (1.0 if turned @ axis_w >= 0 else -1.0)
        rotation, angle = _turned_onto(pose.rotation().matrix(), normal, target)
        mean = np.eye(4)
        mean[:3, :3], mean[:3, 3] = rotation, np.asarray(pose.translation(), np.float64)
        sigma = self.config.wall_normal_rad
        sigmas = self._huber_scaled(np.array([sigma, sigma]), angle / sigma)
        side, across = _perpendiculars(normal)
        return self._partial_prior(k, mean, [np.r_[side, 0, 0, 0], np.r_[across, 0, 0, 0]], sigmas)

    def _huber_scaled(self, sigmas: np.ndarray, whitened: float) -> np.ndarray:
        """``sigmas`` widened by the Huber weight of a residual of ``whitened`` sigmas."""
        k = self.config.huber_k
        return sigmas * np.sqrt(whitened / k) if k > 0 and whitened > k else sigmas

    def _partial_prior(self, k: int, mean: np.ndarray, directions: list[np.ndarray], sigmas: np.ndarray):
        """A PriorFactorPose3 on keyframe ``k`` at ``mean`` (4, 4) that weighs only ``directions``.

        ``directions``: orthonormal (6,) vectors of Pose3's tangent, [rotation,
        translation] in the camera frame, each with its sigma; the rest of the
        tangent gets ``_FREE`` sigmas (no information, but a square root
        information matrix of full rank).
        """
        gtsam = _gtsam()
        measured = np.array(directions, np.float64)
        rest = np.linalg.svd(measured, full_matrices=True)[2][len(directions):]  # the orthogonal complement
        rows = np.vstack([measured / np.asarray(sigmas, np.float64)[:, None], rest / _FREE])
        return gtsam.PriorFactorPose3(self._x(k), gtsam.Pose3(mean), gtsam.noiseModel.Gaussian.SqrtInformation(rows))

    def _wall_factor(self, k: int, j: int, normal_c: np.ndarray, d: float, pose, count: int = 1):
        """OrientedPlane3Factor of keyframe ``k`` seeing wall ``j`` as n . x = d (camera frame), Huber-weighted.

        ``count``: ``d`` is the mean of this many measurements (its sigma / sqrt(count)).
        """
        measured = np.r_[np.asarray(normal_c, np.float64), -float(d)]
        sigmas = self._wall_sigmas(abs(d), j)
        sigmas[2] /= np.sqrt(count)
        noise = self._huber(sigmas, measured, pose, self._w(j))
        return _gtsam().OrientedPlane3Factor(measured, noise, self._x(k), self._w(j))

    # -- reading -------------------------------------------------------------------------------
    def _plane(self, key: int):
        """The current estimate of one OrientedPlane3: its linearization point moved by its delta.

        What ``calculateEstimate()`` gives for this key, without retracting every
        variable of the map (which grew linearly: 2.7 ms at 1,000 keyframes).
        GTSAM's Python binding has no ``calculateEstimate(key)`` for planes.
        """
        return self._isam.getLinearizationPoint().atOrientedPlane3(key).retract(self._isam.getDelta().at(key))

    def pose(self, k: int) -> np.ndarray:
        """(4, 4) optimized world_from_camera of keyframe ``k``."""
        return self._isam.calculateEstimatePose3(self._x(k)).matrix()

    def poses(self) -> dict[int, np.ndarray]:
        return {k: self.pose(k) for k in self._keyframes}

    def wall(self, j: int) -> tuple[np.ndarray, float]:
        """World plane of landmark ``j``: unit normal n (3,) and offset o with n . x = o."""
        plane = self._plane(self._w(j))
        return plane.normal().point3(), -float(plane.distance())

    def floor(self) -> tuple[np.ndarray, float] | None:
        """The floor, n . x = o (n is z), once a keyframe has seen it, else None."""
        if self._floor_z is None:
            return None
        if self._floor_piece is not None:
            plane = self._plane(self._f(self._floor_piece))
            return np.array([0.0, 0.0, 1.0]), _offset_along(plane, np.array([0.0, 0.0, 1.0]))
        return np.array([0.0, 0.0, 1.0]), self._floor_z

    @property
    def keyframes(self) -> list[int]:
        return list(self._keyframes)


@dataclass
class _Anchor:
    """A wall's latest factor: the keyframe it joins and the offsets pooled into it (``GraphConfig.tie_*``)."""

    k: int
    position: np.ndarray  # (3,) the keyframe's position when the factor was made, m
    keyframes: int  # how many keyframes the graph had then
    normal_c: np.ndarray  # (3,) the wall's normal as that keyframe measured it
    offsets: list  # every offset pooled (that keyframe's own first), in its frame, m
    index: int | None = None  # the factor's index in iSAM2 (None until the update that adds it)
    pooled: int = 1  # how many of the offsets the factor in the graph measures


_FREE = 1e3
"""Sigma of a direction a factor does not measure (rad or m): its information, 1e-6, is nothing."""


def _turned_onto(rotation: np.ndarray, vector_c: np.ndarray, target_w: np.ndarray) -> tuple[np.ndarray, float]:
    """The rotation nearest ``rotation`` (world_from_camera) that takes ``vector_c`` onto ``target_w``, and
    the angle it turned (rad): ``rotation`` times the smallest turn, in the camera frame, of ``vector_c``
    onto ``rotation.T @ target_w``."""
    gtsam = _gtsam()
    wanted_c = rotation.T @ target_w
    axis = np.cross(vector_c, wanted_c)
    angle = float(np.arctan2(np.linalg.norm(axis), vector_c @ wanted_c))
    if angle < 1e-12:
        return rotation, angle
    return rotation @ gtsam.Rot3.Expmap(axis / np.linalg.norm(axis) * angle).matrix(), angle


def _perpendiculars(vector: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors that make an orthonormal basis with the unit ``vector``."""
    side = np.cross(vector, [1.0, 0.0, 0.0] if abs(vector[0]) < 0.9 else [0.0, 1.0, 0.0])
    side /= np.linalg.norm(side)
    return side, np.cross(vector, side)


def _frozen_copy(value):
    """``value`` with every array in it (through tuples and lists) copied: a journal entry nobody can change."""
    if isinstance(value, np.ndarray):
        return value.copy()
    if isinstance(value, (tuple, list)):
        return type(value)(_frozen_copy(v) for v in value)
    return value


def _plane_to_world(world_from_camera, normal_c: np.ndarray, d_c: float):
    """OrientedPlane3 in the world of the camera-frame plane n . x = d."""
    gtsam = _gtsam()
    rotation, translation = world_from_camera.rotation().matrix(), world_from_camera.translation()
    normal_w = rotation @ np.asarray(normal_c, np.float64)
    offset_w = float(d_c + normal_w @ translation)  # n_w . x_w = d_c + n_w . t
    return gtsam.OrientedPlane3(gtsam.Unit3(normal_w), -offset_w)


def _offset_along(plane, axis_w: np.ndarray) -> float:
    """Offset o of the plane n . x = o re-expressed with the normal snapped to ``axis_w``."""
    normal = plane.normal().point3()
    offset = -float(plane.distance())
    return offset * float(np.sign(normal @ axis_w) or 1.0)
