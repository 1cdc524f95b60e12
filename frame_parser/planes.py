"""Sec. II-B — planar surfaces fitted in disparity space.

A Kinect triangulates, so its error grows with Z^2 while its *disparity*
error is constant. A plane n . X = d in the camera frame, divided by Z, reads

    n_x u + n_y v + n_z = d w,      u = X / Z, v = Y / Z, w = 1 / Z,

so a plane is an affine function of the normalized image coordinates in the
disparity image: w = a u + b v + c with (a, b, c) = n / d. Each segmentation
region's depth samples go to RANSAC, which recursively splits them into
planar parts (the segmentation suggests good groupings, so few hypotheses
are needed); then coplanar segments are merged greedily into extended planes.

Ours, for speed (``planes.region_fit_fraction``; a value over 1 restores pure RANSAC):
the first hypothesis of every region is its least-squares plane, fitted for
all regions at once from per-region sums; a region it explains keeps it, and
only the rest (and what the fit leaves over) go through RANSAC.

The inlier band is a multiple of the sensor's disparity noise: with
sigma_Z = k Z^2, sigma_w = sigma_Z / Z^2 = k, the same at every depth.

The loops over pixels (the sort of pixels by region, the per-region sums of
the normal equations, RANSAC's scoring and refits, the final fits) are
compiled with numba; they add in the same order as the numpy they replaced.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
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


def fit_affine_groups(group: np.ndarray, u: np.ndarray, v: np.ndarray, w: np.ndarray, n_groups: int,
                      weight: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares (a, b, c) of every group at once, from per-group sums of the normal equations.

    Parameters
    ----------
    group : (N,) int
        Group index of each sample, in [0, n_groups).
    u, v, w : (N,) float64
    n_groups : int
    weight : (N,) bool, optional
        Only these samples count (for refits on inliers).

    Returns
    -------
    models : (n_groups, 3) float64
    ok : (n_groups,) bool
        Groups with at least 3 samples and a well-conditioned system.
    """
    keep = np.ones(len(group), bool) if weight is None else np.asarray(weight, bool)
    sums = _group_sums(np.asarray(group, np.int64), u, v, w, keep, n_groups)  # (n_groups, 9)
    n = sums[:, 8]
    normal = np.empty((n_groups, 3, 3))
    normal[:, 0, 0], normal[:, 1, 1], normal[:, 2, 2] = sums[:, 0], sums[:, 3], n
    normal[:, 0, 1] = normal[:, 1, 0] = sums[:, 1]
    normal[:, 0, 2] = normal[:, 2, 0] = sums[:, 2]
    normal[:, 1, 2] = normal[:, 2, 1] = sums[:, 4]
    rhs = sums[:, 5:8]
    ok = (n >= 3) & (np.abs(np.linalg.det(normal)) > 1e-12 * np.maximum(n, 1) ** 3)
    models = np.zeros((n_groups, 3))
    if ok.any():
        models[ok] = np.linalg.solve(normal[ok], rhs[ok][..., None])[..., 0]
    return models, ok


@numba.njit(cache=True, nogil=True, inline="always")
def _add_sample(s, u, v, w):  # pragma: no cover - compiled
    """Add one sample to the normal-equation sums ``s`` (9,): u u, u v, u, v v, v, u w, v w, w, count."""
    s[0] += u * u
    s[1] += u * v
    s[2] += u
    s[3] += v * v
    s[4] += v
    s[5] += u * w
    s[6] += v * w
    s[7] += w
    s[8] += 1.0


@numba.njit(cache=True, nogil=True)
def _group_sums(group, u, v, w, keep, n_groups):  # pragma: no cover - compiled
    """(n_groups, 9) normal-equation sums (:func:`_add_sample`) over the kept samples of each group.

    Sample by sample in input order, as ``np.bincount`` adds.
    """
    sums = np.zeros((n_groups, 9))
    for i in range(len(group)):
        if keep[i]:
            _add_sample(sums[group[i]], u[i], v[i], w[i])
    return sums


def _runs_within_band(models: np.ndarray, counts: np.ndarray, u: np.ndarray, v: np.ndarray, w: np.ndarray,
                      band: float) -> np.ndarray:
    """(N,) bool |a u + b v + c - w| < band for samples in runs: run g, ``counts[g]`` samples long, has model g.

    Parameters
    ----------
    models : (G, 3) float64
        (a, b, c) of each run; a NaN model admits no sample.
    counts : (G,) int
        Run lengths, summing to N.
    u, v, w : (N,) float64
    band : float

    Compiled, run by run with the run's coefficients as scalars; the residual is
    summed in the order the numpy it replaced did.
    """
    return _runs_within_band_kernel(np.ascontiguousarray(models, np.float64), np.asarray(counts, np.int64),
                                    u, v, w, band)


@numba.njit(cache=True, nogil=True)
def _runs_within_band_kernel(models, counts, u, v, w, band):  # pragma: no cover - compiled
    inside = np.empty(len(w), np.bool_)
    stop = 0
    for g in range(len(counts)):
        a, b, c = models[g, 0], models[g, 1], models[g, 2]
        for i in range(stop, stop + counts[g]):
            inside[i] = abs(u[i] * a + v[i] * b + c - w[i]) < band  # NaN: False
        stop += counts[g]
    return inside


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
    u, v, w = (np.ascontiguousarray(x, np.float64) for x in (u, v, w))
    status, model, inliers = _score_and_refine(models, sample, u, v, w, band)
    if status == 1:
        return None
    if status == 2:  # a singular refit: the general least squares
        for _ in range(2):
            inliers = np.abs(model[0] * u + model[1] * v + model[2] - w) < band
            if inliers.sum() < 3:
                return None
            model = fit_affine(u[inliers], v[inliers], w[inliers])
        inliers = np.abs(model[0] * u + model[1] * v + model[2] - w) < band
    return model, inliers


@numba.njit(cache=True, nogil=True)
def _score_and_refine(models, sample, u, v, w, band):  # pragma: no cover - compiled
    """RANSAC's scoring and refinement: the model with most inliers among ``sample``, refitted twice on its
    inliers among all points.

    Returns (status, model, inliers): status 0 done, 1 fewer than 3 inliers, 2 a singular refit
    (``model`` is then the best hypothesis, for the caller's general least squares).
    """
    best, best_count = 0, -1
    for k in range(models.shape[0]):
        a, b, c = models[k, 0], models[k, 1], models[k, 2]
        count = 0
        for i in sample:
            if abs(a * u[i] + b * v[i] + c - w[i]) < band:
                count += 1
        if count > best_count:
            best, best_count = k, count
    model = models[best].copy()
    inliers = np.empty(len(w), np.bool_)
    for _ in range(3):
        a, b, c = model[0], model[1], model[2]
        s = np.zeros(9)
        for i in range(len(w)):
            inside = abs(a * u[i] + b * v[i] + c - w[i]) < band
            inliers[i] = inside
            if inside:
                _add_sample(s, u[i], v[i], w[i])
        if _ == 2:
            break
        if s[8] < 3:
            return 1, model, inliers
        solved, ok = _solve_normal_equations(s)
        if not ok:
            return 2, models[best].copy(), inliers
        model = solved
    return 0, model, inliers


@numba.njit(cache=True, nogil=True)
def _solve_normal_equations(s):  # pragma: no cover - compiled
    """(a, b, c) from the sums of :func:`_group_sums`'s layout, by Cramer's rule; ok False when singular."""
    m = np.array([[s[0], s[1], s[2]], [s[1], s[3], s[4]], [s[2], s[4], s[8]]])
    r = np.array([s[5], s[6], s[7]])
    det = (m[0, 0] * (m[1, 1] * m[2, 2] - m[1, 2] * m[2, 1]) - m[0, 1] * (m[1, 0] * m[2, 2] - m[1, 2] * m[2, 0])
           + m[0, 2] * (m[1, 0] * m[2, 1] - m[1, 1] * m[2, 0]))
    out = np.zeros(3)
    if not abs(det) > 1e-12 * max(s[8], 1.0) ** 3:
        return out, False
    for k in range(3):
        mk = m.copy()
        mk[:, k] = r
        out[k] = (mk[0, 0] * (mk[1, 1] * mk[2, 2] - mk[1, 2] * mk[2, 1])
                  - mk[0, 1] * (mk[1, 0] * mk[2, 2] - mk[1, 2] * mk[2, 0])
                  + mk[0, 2] * (mk[1, 0] * mk[2, 1] - mk[1, 1] * mk[2, 0])) / det
    return out, True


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
    valid = (depth_m > config.min_depth_m) & (depth_m < config.max_depth_m)
    disparity = np.zeros((h, w))
    np.divide(1.0, depth_m, out=disparity, where=valid)  # in depth_m's precision, stored as float64
    band = max(config.inlier_sigmas * sensor.depth_noise_coeff_per_m, config.min_disparity_band_per_m)

    (u_all, v_all), w_all = intrinsics.normalized_pixels(), disparity.ravel()
    # The valid pixels sorted by region (stable: in pixel order within a region), with their u, v, w.
    flat_valid, region, u_v, v_v, w_v = _sort_by_region(segmentation.labels.ravel(), valid.ravel(),
                                                        max(segmentation.n_regions, 1), u_all, v_all, w_all)
    starts = np.flatnonzero(np.r_[True, region[1:] != region[:-1]]) if len(region) else np.zeros(0, np.int64)
    ends = np.r_[starts[1:], len(region)]

    # RANSAC's first hypothesis for every region is the least-squares plane of
    # all its samples, computed for all regions at once: a region the
    # segmentation got right (most of them) is one plane, and keeps it when
    # the fit (refined on its inliers) explains ``region_fit_fraction`` of it.
    # The others, and what the fit leaves over, are split by RANSAC.
    n_regions = int(region.max()) + 1 if len(region) else 0
    step = slice(None, None, 8)  # the hypothesis is fitted on every 8th sample, tested on all
    region_s = region[step].astype(np.intp)
    u_s, v_s, w_s = (np.ascontiguousarray(x[step]) for x in (u_v, v_v, w_v))  # contiguous for the sums
    inlier_s = None  # the first fit takes every sample
    present_s, count_s = np.unique(region_s, return_counts=True)
    for _ in range(2):
        models, fitted = fit_affine_groups(region_s, u_s, v_s, w_s, n_regions, inlier_s)
        inlier_s = _runs_within_band(models[present_s], count_s, u_s, v_s, w_s, band)
    present = region[starts]  # samples are sorted by region: expand per-region values by repetition
    inlier = _runs_within_band(np.where(fitted[present, None], models[present], np.nan), ends - starts,
                               u_v, v_v, w_v, band)  # NaN (no fit) is never an inlier
    size = np.zeros(n_regions, np.int64)
    size[present] = ends - starts
    inlier_count = np.zeros(n_regions, np.int64)
    if len(starts):
        inlier_count[present] = np.add.reduceat(inlier, starts, dtype=np.int64)
    accepted = fitted & (inlier_count >= np.maximum(config.min_points, config.region_fit_fraction * size))

    segment_pixels: list[np.ndarray] = []
    segment_models: list[np.ndarray] = []
    for start, end in zip(starts, ends):
        if end - start < config.min_points:
            continue
        pixels = flat_valid[start:end]
        splits = config.max_planes_per_region
        label = region[start]
        if accepted[label]:
            taken = inlier[start:end]
            segment_pixels.append(pixels[taken])
            segment_models.append(models[label])
            pixels, splits = pixels[~taken], splits - 1
        for _ in range(splits):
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
    groups, group_models = _merge_coplanar(segment_pixels, segment_models, u_all, v_all, w_all, band, config, rng)

    by_size = sorted(range(len(groups)), key=lambda g: -sum(len(segment_pixels[k]) for k in groups[g]))
    sized = [groups[g] for g in by_size]
    group_pixels = [np.concatenate([segment_pixels[k] for k in members]) for members in sized]
    extra = _absorb_small_regions(segment_labels, flat_valid, region, starts, ends,
                                  np.array([group_models[g] for g in by_size]).reshape(-1, 3),
                                  u_all, v_all, w_all, band)
    planes, labels = [], np.full(h * w, -1, np.int32)
    segment_plane = np.zeros(len(segment_pixels), np.int32)
    for index, members in enumerate(sized):
        pixels = np.concatenate([group_pixels[index], *extra.get(index, [])])
        fit = pixels[::2] if len(pixels) >= 2 * config.min_points else pixels  # every 2nd pixel is plenty
        model, rms = _fit_pixels(fit, u_all, v_all, w_all)
        if not np.all(np.isfinite(model)):  # singular normal equations: the general least squares
            model = fit_affine(u_all[fit], v_all[fit], w_all[fit])
            rms = float(np.sqrt(np.mean((u_all[fit] * model[0] + v_all[fit] * model[1] + model[2] - w_all[fit]) ** 2)))
        normal, offset = plane_from_model(model)
        planes.append(Plane(normal, offset, model, int(len(pixels)), float(rms)))
        labels[pixels] = index
        segment_plane[list(members)] = index
    return PlaneSet(tuple(planes), labels.reshape(h, w), segment_labels.reshape(h, w), segment_plane, band)


@numba.njit(cache=True, nogil=True)
def _fit_pixels(pixels, u_all, v_all, w_all):  # pragma: no cover - compiled
    """Least-squares (a, b, c) of the pixels (flat indices) and its RMS disparity residual; NaN if singular."""
    s = np.zeros(9)
    for p in pixels:
        _add_sample(s, u_all[p], v_all[p], w_all[p])
    model, ok = _solve_normal_equations(s)
    if not ok:
        return np.full(3, np.nan), np.nan
    square = 0.0
    for p in pixels:
        r = u_all[p] * model[0] + v_all[p] * model[1] + model[2] - w_all[p]
        square += r * r
    return model, np.sqrt(square / max(len(pixels), 1))


def _padded_samples(pixels: list[np.ndarray], count: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """(S, count) pixel indices drawn from each array (repeats fill small ones), and (S,) sizes."""
    sizes = np.array([len(p) for p in pixels], np.int64)
    picks = (rng.random((len(pixels), count)) * np.maximum(sizes, 1)[:, None]).astype(np.int64)
    offsets = np.r_[0, np.cumsum(sizes)[:-1]]
    flat = np.concatenate(pixels) if pixels else np.zeros(0, np.int64)
    return (flat[offsets[:, None] + picks] if len(flat) else picks), sizes


def _merge_coplanar(pixels: list[np.ndarray], models: list[np.ndarray], u, v, w, band: float,
                    config: PlanesConfig, rng: np.random.Generator,
                    samples_per_segment: int = 96) -> tuple[list[list[int]], list[np.ndarray]]:
    """Greedy merging: the largest unmerged segment's plane absorbs every segment it explains.

    Each segment is represented by a fixed number of its pixels, so one seed's
    test against all remaining segments is a single array operation; after
    absorbing, the plane is refitted on all members' samples and the test
    repeated until nothing more joins. Returns the groups (segment indices)
    and each group's model fitted on those samples.
    """
    n = len(pixels)
    if n == 0:
        return [], []
    cos_limit = np.cos(np.radians(config.merge_angle_deg))
    model_array = np.array(models, np.float64).reshape(-1, 3)
    normals = -model_array / np.linalg.norm(model_array, axis=1, keepdims=True)
    sample, sizes = _padded_samples(pixels, samples_per_segment, rng)
    su, sv, sw = u[sample], v[sample], w[sample]  # (S, K)
    order = np.argsort(-sizes, kind="stable")
    assigned = np.zeros(n, bool)
    tolerance = config.merge_residual_sigmas * band / max(config.inlier_sigmas, 1e-9)
    groups, group_models = [], []
    for seed_index in order:
        if assigned[seed_index]:
            continue
        assigned[seed_index] = True
        members = [int(seed_index)]
        model, normal = model_array[seed_index], normals[seed_index]
        while True:
            open_ = np.flatnonzero(~assigned & (normals @ normal >= cos_limit))
            if len(open_) == 0:
                break
            residual = np.abs(su[open_] * model[0] + sv[open_] * model[1] + model[2] - sw[open_])
            joins = open_[(np.median(residual, axis=1) <= tolerance) & ((residual < band).mean(axis=1) >= 0.8)]
            if len(joins) == 0:
                break
            assigned[joins] = True
            members += joins.tolist()
            model = fit_affine(su[members].ravel(), sv[members].ravel(), sw[members].ravel())
            normal = -model / np.linalg.norm(model)
        groups.append(members)
        group_models.append(model)
    return groups, group_models


def _absorb_small_regions(segment_labels, flat_valid, region, starts, ends, models: np.ndarray, u, v, w,
                          band: float, fraction: float = 0.8, samples_per_region: int = 32,
                          ) -> dict[int, list[np.ndarray]]:
    """Regions too small for RANSAC of their own join the extended plane that explains them.

    Textured surfaces (a wooden floor) break into many small regions; each is
    tested as a whole (on a fixed number of its pixels) against the merged
    planes and adopted by the one that puts at least ``fraction`` of its
    samples inside the band, so the plane keeps the segmentation's edges.
    """
    if len(models) == 0:
        return {}
    free = segment_labels[flat_valid] < 0
    pieces = [flat_valid[start:end][free[start:end]] for start, end in zip(starts, ends)]
    pieces = [p for p in pieces if len(p) >= 10]
    if not pieces:
        return {}
    sample, _ = _padded_samples(pieces, samples_per_region, np.random.default_rng(0))
    su, sv, sw = u[sample], v[sample], w[sample]  # (R, K)
    share = np.empty((len(pieces), len(models)))
    for g, model in enumerate(models):
        share[:, g] = (np.abs(su * model[0] + sv * model[1] + model[2] - sw) < band).mean(axis=1)
    best = np.argmax(share, axis=1)
    extra: dict[int, list[np.ndarray]] = {}
    for r in np.flatnonzero(share[np.arange(len(pieces)), best] >= fraction):
        extra.setdefault(int(best[r]), []).append(pieces[r])
    return extra


@numba.njit(cache=True, nogil=True)
def _sort_by_region(labels, valid, n_regions, u_all, v_all, w_all):  # pragma: no cover - compiled
    """Counting sort of the valid pixels by region: (pixel, region, u, v, w), each (N,)."""
    start = np.zeros(n_regions + 1, np.int64)
    for p in range(len(labels)):
        if valid[p]:
            start[labels[p] + 1] += 1
    for r in range(n_regions):
        start[r + 1] += start[r]
    n = start[n_regions]
    pixel, region = np.empty(n, np.int64), np.empty(n, labels.dtype)
    u, v, w = np.empty(n), np.empty(n), np.empty(n)
    for p in range(len(labels)):
        if valid[p]:
            r = labels[p]
            i = start[r]
            start[r] += 1
            pixel[i], region[i], u[i], v[i], w[i] = p, r, u_all[p], v_all[p], w_all[p]
    return pixel, region, u, v, w
