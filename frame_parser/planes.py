"""Sec. II-B — planar surfaces fitted in disparity space.

A Kinect triangulates, so its error grows with Z^2 while its *disparity*
error is constant. A plane n . X = d in the camera frame, divided by Z, reads

    n_x u + n_y v + n_z = d w,      u = X / Z, v = Y / Z, w = 1 / Z,

so a plane is an affine function of the normalized image coordinates in the
disparity image: w = a u + b v + c with (a, b, c) = n / d. Each segmentation
region's depth samples go to RANSAC, which recursively splits them into
planar parts (the segmentation suggests good groupings, so few hypotheses
are needed); then coplanar segments are merged greedily into extended planes.

The inlier band is a multiple of the sensor's disparity noise: with
sigma_Z = k Z^2, sigma_w = sigma_Z / Z^2 = k, the same at every depth.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from frame_parser.config import PlanesConfig, SensorConfig
from frame_parser.frame import CameraIntrinsics
from frame_parser.segmentation import Segmentation


@dataclass(frozen=True)
class Plane:
    """One extended plane.

    Attributes
    ----------
    normal_c : (3,) float64
        Unit normal, camera frame, pointing toward the camera.
    offset_m : float
        d in n . X = d (negative: the camera is on the normal's side).
    disparity_model : (3,) float64
        (a, b, c) with w = a u + b v + c, w in 1/m.
    inliers : int
        Pixels of the plane.
    rms_disparity : float
        RMS disparity residual of its pixels, 1/m.
    """

    normal_c: np.ndarray
    offset_m: float
    disparity_model: np.ndarray
    inliers: int
    rms_disparity: float


@dataclass(frozen=True)
class PlaneSet:
    """Result of Sec. II-B.

    Attributes
    ----------
    planes : tuple of Plane
        Extended planes after coplanar merging, largest first.
    labels : (H, W) int32
        Plane index of each pixel, -1 where none.
    segment_labels : (H, W) int32
        Planar segment (before merging) of each pixel, -1 where none.
    segment_plane : (S,) int32
        The extended plane each segment was merged into.
    disparity_band : float
        Inlier band used, 1/m.
    """

    planes: tuple[Plane, ...]
    labels: np.ndarray
    segment_labels: np.ndarray
    segment_plane: np.ndarray
    disparity_band: float

    def mask(self, index: int) -> np.ndarray:
        """(H, W) bool pixel mask of plane ``index``."""
        return self.labels == index

    @property
    def n_segments(self) -> int:
        return int(self.segment_plane.shape[0])


def plane_from_model(model: np.ndarray) -> tuple[np.ndarray, float]:
    """(a, b, c) of w = a u + b v + c -> (unit normal toward the camera, offset d)."""
    norm = float(np.linalg.norm(model))
    normal = -np.asarray(model, np.float64) / norm
    return normal, -1.0 / norm


def fit_affine(u: np.ndarray, v: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Least-squares (a, b, c) of w = a u + b v + c, by the 3x3 normal equations.

    Normalized coordinates lie within about +-0.7 and are centred on the
    principal point, so the normal equations are well conditioned; they cost
    a few sums instead of a QR of an (N, 3) matrix.
    """
    n = float(len(u))
    su, sv, sw = u.sum(), v.sum(), w.sum()
    normal = np.array([[u @ u, u @ v, su], [u @ v, v @ v, sv], [su, sv, n]])
    rhs = np.array([u @ w, v @ w, sw])
    try:
        return np.linalg.solve(normal, rhs)
    except np.linalg.LinAlgError:
        model, *_ = np.linalg.lstsq(np.stack([u, v, np.ones_like(u)], axis=1), w, rcond=None)
        return model


def ransac_affine(u: np.ndarray, v: np.ndarray, w: np.ndarray, band: float, iterations: int,
                  rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray] | None:
    """Best affine disparity model of the points by RANSAC, refined on its inliers.

    Returns
    -------
    (model, inliers) or None
        ``model`` (3,), ``inliers`` (N,) bool; None if no non-degenerate sample exists.
    """
    n = len(w)
    if n < 3:
        return None
    picks = rng.integers(0, n, (iterations, 3))
    design = np.stack([u[picks], v[picks], np.ones((iterations, 3))], axis=2)  # (K, 3, 3)
    det = np.linalg.det(design)
    good = np.abs(det) > 1e-10
    if not good.any():
        return None
    models = np.linalg.solve(design[good], w[picks[good]][..., None])[..., 0]  # (K', 3)
    # Score on at most 4000 points; the refit below uses all.
    sample = np.arange(n) if n <= 4000 else rng.choice(n, 4000, replace=False)
    predicted = models @ np.stack([u[sample], v[sample], np.ones(len(sample))])
    counts = (np.abs(predicted - w[sample]) < band).sum(axis=1)
    model = models[int(np.argmax(counts))]
    for _ in range(2):
        inliers = np.abs(model[0] * u + model[1] * v + model[2] - w) < band
        if inliers.sum() < 3:
            return None
        model = fit_affine(u[inliers], v[inliers], w[inliers])
    inliers = np.abs(model[0] * u + model[1] * v + model[2] - w) < band
    return model, inliers


def extract_planes(depth_m: np.ndarray, intrinsics: CameraIntrinsics, segmentation: Segmentation,
                   config: PlanesConfig, sensor: SensorConfig, seed: int = 0) -> PlaneSet:
    """Fit planar segments per region (recursive RANSAC) and merge coplanar ones (Sec. II-B).

    Parameters
    ----------
    depth_m : (H, W) float32
        Depth, metres, 0 = missing.
    intrinsics : CameraIntrinsics
    segmentation : Segmentation
        Regions of Sec. II-A: each seeds its own RANSAC.
    config : PlanesConfig
    sensor : SensorConfig
        Its noise model sets the disparity inlier band.
    seed : int
        RANSAC's random seed (results are deterministic for a seed).
    """
    rng = np.random.default_rng(seed)
    h, w = depth_m.shape
    u_img, v_img = intrinsics.normalized_grid()
    valid = (depth_m > config.min_depth_m) & (depth_m < config.max_depth_m)
    disparity = np.zeros((h, w))
    disparity[valid] = 1.0 / depth_m[valid]
    band = max(config.inlier_sigmas * sensor.depth_noise_coeff_per_m, config.min_disparity_band_per_m)

    flat_valid = np.flatnonzero(valid.ravel())
    region = segmentation.labels.ravel()[flat_valid]
    order = np.argsort(region, kind="stable")
    flat_valid, region = flat_valid[order], region[order]
    starts = np.flatnonzero(np.r_[True, region[1:] != region[:-1]])
    ends = np.r_[starts[1:], len(region)]
    u_all, v_all, w_all = u_img.ravel(), v_img.ravel(), disparity.ravel()

    segment_pixels: list[np.ndarray] = []
    segment_models: list[np.ndarray] = []
    for start, end in zip(starts, ends):
        if end - start < config.min_points:
            continue
        pixels = flat_valid[start:end]
        for _ in range(config.max_planes_per_region):
            if len(pixels) < config.min_points:
                break
            found = ransac_affine(u_all[pixels], v_all[pixels], w_all[pixels], band, config.ransac_iterations, rng)
            if found is None:
                break
            model, inliers = found
            if inliers.sum() < config.min_points:
                break
            segment_pixels.append(pixels[inliers])
            segment_models.append(model)
            pixels = pixels[~inliers]

    segment_labels = np.full(h * w, -1, np.int32)
    for k, pixels in enumerate(segment_pixels):
        segment_labels[pixels] = k
    groups = _merge_coplanar(segment_pixels, segment_models, u_all, v_all, w_all, band, config, rng)

    sized = sorted(groups, key=lambda g: -sum(len(segment_pixels[k]) for k in g))
    group_pixels = [np.concatenate([segment_pixels[k] for k in members]) for members in sized]
    extra = _absorb_small_regions(segment_labels, flat_valid, region, starts, ends, group_pixels,
                                  u_all, v_all, w_all, band, config)
    planes, labels = [], np.full(h * w, -1, np.int32)
    segment_plane = np.zeros(len(segment_pixels), np.int32)
    for index, members in enumerate(sized):
        pixels = np.concatenate([group_pixels[index], *extra.get(index, [])])
        model = fit_affine(u_all[pixels], v_all[pixels], w_all[pixels])
        residual = u_all[pixels] * model[0] + v_all[pixels] * model[1] + model[2] - w_all[pixels]
        normal, offset = plane_from_model(model)
        planes.append(Plane(normal, offset, model, int(len(pixels)), float(np.sqrt(np.mean(residual**2)))))
        labels[pixels] = index
        segment_plane[list(members)] = index
    return PlaneSet(tuple(planes), labels.reshape(h, w), segment_labels.reshape(h, w), segment_plane, band)


def _merge_coplanar(pixels: list[np.ndarray], models: list[np.ndarray], u, v, w, band: float,
                    config: PlanesConfig, rng: np.random.Generator) -> list[list[int]]:
    """Greedy merging: the largest group absorbs every segment its plane explains."""
    n = len(pixels)
    cos_limit = np.cos(np.radians(config.merge_angle_deg))
    normals = np.array([plane_from_model(m)[0] for m in models]).reshape(-1, 3)
    samples = [p if len(p) <= 600 else p[rng.choice(len(p), 600, replace=False)] for p in pixels]
    order = sorted(range(n), key=lambda k: -len(pixels[k]))
    assigned = np.zeros(n, bool)
    groups = []
    tolerance = config.merge_residual_sigmas * band / max(config.inlier_sigmas, 1e-9)
    for seed_index in order:
        if assigned[seed_index]:
            continue
        members = [seed_index]
        assigned[seed_index] = True
        model = models[seed_index]
        normal = normals[seed_index]
        for other in order:
            if assigned[other] or float(normals[other] @ normal) < cos_limit:
                continue
            s = samples[other]
            residual = np.abs(u[s] * model[0] + v[s] * model[1] + model[2] - w[s])
            if np.median(residual) > tolerance or np.mean(residual < band) < 0.8:
                continue
            members.append(other)
            assigned[other] = True
            joined = np.concatenate([samples[k] for k in members])
            model = fit_affine(u[joined], v[joined], w[joined])
            normal = plane_from_model(model)[0]
        groups.append(members)
    return groups


def _absorb_small_regions(segment_labels, flat_valid, region, starts, ends, group_pixels, u, v, w, band,
                          config: PlanesConfig, fraction: float = 0.8) -> dict[int, list[np.ndarray]]:
    """Regions too small for RANSAC of their own join the extended plane that explains them.

    Textured surfaces (a wooden floor) break into many small regions; each is
    tested as a whole against the merged planes and adopted by the one that
    puts at least ``fraction`` of its samples inside the band, so the plane
    keeps the segmentation's edges.
    """
    if not group_pixels:
        return {}
    models = []
    for pixels in group_pixels:
        models.append(fit_affine(u[pixels], v[pixels], w[pixels]) if len(pixels) >= 3 else np.zeros(3))
    models = np.array(models)
    extra: dict[int, list[np.ndarray]] = {}
    for start, end in zip(starts, ends):
        pixels = flat_valid[start:end]
        pixels = pixels[segment_labels[pixels] < 0]
        if len(pixels) < 10:
            continue
        residual = np.abs(models @ np.stack([u[pixels], v[pixels], np.ones(len(pixels))]) - w[pixels])
        share = (residual < band).mean(axis=1)
        best = int(np.argmax(share))
        if share[best] >= fraction:
            extra.setdefault(best, []).append(pixels)
    return extra
