"""Direct photometric alignment along the motions depth cannot see (a corridor's length, a wall's face).

Point-to-plane alignment cannot see a translation orthogonal to every
surface normal in view: walking down a corridor whose far end is out of
range, the floor, walls and ceiling are all parallel to the walk. Worse than
blind, it is biased: the noise of the normals acts as a weak pull toward no
motion (regression dilution), and Open3D's hybrid term, whose depth part has
the same pull, followed it — on a held-out building a 2.5 m corridor walk was
tracked as 0.7 m (synthetic:9, frames 2254-2329).

The floor's texture still moves in the image. :func:`blind_photometric_step`
keeps the rotation and the seen translation that depth aligned, and solves
only for the blind part of the motion (the eigenvectors of
:func:`mapper.odometry.alignment_information` with small eigenvalues) by
Gauss-Newton on the brightness difference between the previous image and
the current one warped by the current depth, coarse to fine, Huber-weighted
(the "direct" image alignment of Kerl, Sturm & Cremers, "Robust odometry
estimation for RGB-D cameras", ICRA 2013, restricted to a subspace). Its
Gauss-Newton matrix says how well the texture determines each blind
direction: only the directions it pins to within ``sigma_m`` are taken; a
blank wall's are left to the prediction.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class BlindStep:
    """What the image said about the blind part of one step.

    Attributes
    ----------
    previous_from_current : (4, 4) float64
        The step with its well-determined blind directions measured (the rest as started).
    measured : int
        How many blind directions the texture determined (0: the start returned unchanged).
    sigma_m : (m,) float64
        Standard deviation of the estimate along each blind eigen-direction of the image information,
        metres of translation (rotation directions: radians times 1 m).
    """

    previous_from_current: np.ndarray
    measured: int
    sigma_m: np.ndarray


def _skew_rows(points: np.ndarray) -> np.ndarray:
    """(N, 3, 3): the matrix [p]x of each point (so that [p]x w = p x w)."""
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    zero = np.zeros_like(x)
    return np.stack([np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1), np.stack([-y, x, zero], -1)], 1)


def image_noise(gray: np.ndarray) -> float:
    """Standard deviation of an image's noise (Immerkaer, "Fast noise variance estimation", CVIU 1996).

    The mean absolute response to a Laplacian difference mask that cancels
    smooth brightness and straight edges; texture inflates it only a little.
    """
    mask = np.array([[1, -2, 1], [-2, 4, -2], [1, -2, 1]], np.float32)
    response = cv2.filter2D(gray.astype(np.float32), -1, mask)[1:-1, 1:-1]
    return float(np.sqrt(np.pi / 2.0) * np.mean(np.abs(response)) / 6.0)


@functools.lru_cache(maxsize=8)
def _gradient_gain(blur_px: float) -> float:
    """Standard deviation of one gradient component (blur, then Sobel / 8) per unit of white image noise."""
    impulse = np.zeros((41, 41), np.float32)
    impulse[20, 20] = 1.0
    kernel = cv2.Sobel(cv2.GaussianBlur(impulse, (0, 0), blur_px), cv2.CV_32F, 1, 0, ksize=3) / 8.0
    return float(np.sqrt(np.sum(kernel.astype(np.float64) ** 2)))


def _bilinear(image: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``image`` at the points (u, v), bilinear (in chunks: OpenCV's remap takes maps under 32,767 rows)."""
    u, v = np.asarray(u, np.float32).ravel(), np.asarray(v, np.float32).ravel()
    chunks = [cv2.remap(image, u[i:i + 32000].reshape(-1, 1), v[i:i + 32000].reshape(-1, 1), cv2.INTER_LINEAR,
                        borderMode=cv2.BORDER_REPLICATE).ravel() for i in range(0, len(u), 32000)]
    return np.concatenate(chunks) if chunks else np.zeros(0, image.dtype)


def twist_matrix(twist: np.ndarray) -> np.ndarray:
    """The rigid motion (4, 4) of a small twist (rotation vector, translation), applied on the right."""
    step = np.eye(4)
    step[:3, :3] = cv2.Rodrigues(np.ascontiguousarray(twist[:3], np.float64))[0]
    step[:3, 3] = twist[3:]
    return step


def blind_photometric_step(previous_gray: np.ndarray, current_gray: np.ndarray, current_depth_m: np.ndarray,
                           camera_matrix: np.ndarray, start: np.ndarray, blind: np.ndarray, *,
                           depth_max_m: float, sigma_m: float, levels: int = 2, iterations: int = 6,
                           huber: float = 0.04, max_points: int = 12000, blur_px: float = 1.0,
                           min_alignment: float = 0.5, min_gradient: float = 0.003, noise_factor: float = 4.0,
                           min_points: int = 200) -> BlindStep:
    """Refine ``start`` along the ``blind`` motion directions by photometric alignment.

    Parameters
    ----------
    previous_gray, current_gray : (H, W) float32
        Intensity in [0, 1] of the previous and the current frame, at tracking scale.
    current_depth_m : (H, W) float32
        The current frame's depth at the same scale, metres (0: no reading).
    camera_matrix : (3, 3)
        Intrinsics at that scale.
    start : (4, 4)
        previous_from_current to start from: the depth alignment with the prediction's blind part.
    blind : (6, m)
        Orthonormal motion directions (rotation vector, translation; current camera frame) to solve for.
    depth_max_m : float
        Readings beyond this are not used (as in the depth alignment).
    sigma_m : float
        A direction is taken only when the image pins it to this standard deviation, m.
    levels, iterations : int
        Pyramid levels (coarse to fine) and Gauss-Newton iterations on each.
    huber : float
        Huber threshold of the brightness residual, intensity units.
    max_points : int
        At most this many pixels (the most textured) are used.
    blur_px : float
        Both images are blurred by a Gaussian of this sigma first, pixels.
    min_alignment : float
        A pixel is used only where its brightness gradient is within acos(this) of the flow of one of the
        blind motions (texture they move across, not along).
    min_gradient, noise_factor : float
        ... and the gradient is at least ``min_gradient`` (intensity per pixel) and ``noise_factor`` times
        what the image's noise (:func:`image_noise`) gives a gradient component.
    min_points : int
        With fewer such pixels nothing is measured.

    Returns
    -------
    BlindStep
    """
    m = blind.shape[1]
    depth = current_depth_m
    rows, cols = np.nonzero((depth > 0.1) & (depth <= depth_max_m))
    if m == 0 or len(rows) < 100:
        return BlindStep(start, 0, np.full(m, np.inf))
    # A rendered or sharp image aliases thin lines (a plank's joint): they step from pixel to pixel, and
    # compared again after a motion along them, the steps say "no motion". A slight blur takes them out.
    current_raw = current_gray
    previous_gray = cv2.GaussianBlur(previous_gray, (0, 0), blur_px)
    current_gray = cv2.GaussianBlur(current_gray, (0, 0), blur_px)
    # Texture, not the sensor's noise: a gradient well above what the image's own noise gives one (a noise
    # gradient is no structure the next image repeats, and would fake information).
    gx = cv2.Sobel(current_gray, cv2.CV_32F, 1, 0, ksize=3)[rows, cols] / 8.0
    gy = cv2.Sobel(current_gray, cv2.CV_32F, 0, 1, ksize=3)[rows, cols] / 8.0
    magnitude = np.hypot(gx, gy)
    floor = max(min_gradient, noise_factor * image_noise(current_raw) * _gradient_gain(blur_px))
    textured = magnitude > floor
    if textured.sum() < min_points:
        return BlindStep(start, 0, np.full(m, np.inf))
    rows, cols, gx, gy, magnitude = rows[textured], cols[textured], gx[textured], gy[textured], magnitude[textured]
    fx, fy, cx, cy = camera_matrix[0, 0], camera_matrix[1, 1], camera_matrix[0, 2], camera_matrix[1, 2]
    z = depth[rows, cols].astype(np.float64)
    points_c = np.stack([(cols - cx) / fx * z, (rows - cy) / fy * z, z], axis=1)
    # d p / d twist for a motion (w, v) applied on the current side: p -> p + w x p + v = p - [p]x w + v
    point_jacobian = np.concatenate([-_skew_rows(points_c), np.broadcast_to(np.eye(3), (len(z), 3, 3))], axis=2)
    point_jacobian = point_jacobian @ blind  # (N, 3, m)
    # Only texture that the blind motions move across tells them apart: a line they slide along (a
    # corridor's edges, the joints between planks laid along it) does not, and its noise would pull.
    projection = np.stack([np.stack([fx / z, np.zeros_like(z), -fx * points_c[:, 0] / z ** 2], -1),
                           np.stack([np.zeros_like(z), fy / z, -fy * points_c[:, 1] / z ** 2], -1)], 1)
    flow = projection @ start[:3, :3] @ point_jacobian  # (N, 2, m): pixels per unit of each direction
    along = np.abs(gx[:, None] * flow[:, 0] + gy[:, None] * flow[:, 1])  # (N, m)
    aligned = along / (magnitude[:, None] * np.linalg.norm(flow, axis=1) + 1e-12)
    keep = np.flatnonzero(aligned.max(axis=1) > min_alignment)
    if len(keep) < min_points:
        return BlindStep(start, 0, np.full(m, np.inf))
    if len(keep) > max_points:
        keep = keep[np.argpartition(along[keep].max(axis=1), -max_points)[-max_points:]]
    rows, cols, points_c, point_jacobian = rows[keep], cols[keep], points_c[keep], point_jacobian[keep]
    flow = flow[keep]
    pyramid_prev, pyramid_cur = [previous_gray], [current_gray]
    for _ in range(levels - 1):
        pyramid_prev.append(cv2.pyrDown(pyramid_prev[-1]))
        pyramid_cur.append(cv2.pyrDown(pyramid_cur[-1]))
    coefficients = np.zeros(m)
    hessian = np.zeros((m, m))
    for level in range(levels - 1, -1, -1):
        scale = 0.5 ** level
        prev_image, cur_image = pyramid_prev[level], pyramid_cur[level]
        prev_gx = cv2.Sobel(prev_image, cv2.CV_32F, 1, 0, ksize=3) / 8.0
        prev_gy = cv2.Sobel(prev_image, cv2.CV_32F, 0, 1, ksize=3) / 8.0
        cur_values = _bilinear(cur_image, (cols + 0.5) * scale - 0.5, (rows + 0.5) * scale - 0.5)
        height, width = prev_image.shape
        for _ in range(iterations):
            transform = start @ twist_matrix(blind @ coefficients)
            rotation, translation = transform[:3, :3], transform[:3, 3]
            points_p = points_c @ rotation.T + translation
            zp = points_p[:, 2]
            ok = zp > 0.1
            u = (fx * points_p[:, 0] / np.where(ok, zp, 1.0) + cx + 0.5) * scale - 0.5
            v = (fy * points_p[:, 1] / np.where(ok, zp, 1.0) + cy + 0.5) * scale - 0.5
            ok &= (u > 1) & (u < width - 2) & (v > 1) & (v < height - 2)
            if ok.sum() < 50:
                return BlindStep(start, 0, np.full(m, np.inf))
            residual = _bilinear(prev_image, u[ok], v[ok]) - cur_values[ok]
            grad_u, grad_v = _bilinear(prev_gx, u[ok], v[ok]), _bilinear(prev_gy, u[ok], v[ok])
            zi, xi, yi = zp[ok], points_p[ok, 0], points_p[ok, 1]
            # image gradient times the projection's Jacobian (pixels at this level per metre), then the rotation
            row = np.stack([grad_u * fx * scale / zi, grad_v * fy * scale / zi,
                            -(grad_u * fx * scale * xi + grad_v * fy * scale * yi) / zi ** 2], axis=1)
            jacobian = np.einsum("ni,ij,njk->nk", row, rotation, point_jacobian[ok])
            weight = np.minimum(1.0, huber / np.maximum(np.abs(residual), 1e-12))
            hessian = (jacobian * weight[:, None]).T @ jacobian
            gradient = (jacobian * weight[:, None]).T @ residual
            try:
                delta = -np.linalg.solve(hessian + 1e-9 * np.eye(m), gradient)
            except np.linalg.LinAlgError:
                return BlindStep(start, 0, np.full(m, np.inf))
            coefficients = coefficients + delta
            if np.abs(delta).max() < 1e-5:
                break
    # How well the image pins each direction: the residual's robust spread over the fine level's information.
    # How well the image pins each direction of the answer. Each eigen-direction of the Gauss-Newton matrix
    # counts only the pixels whose gradient lies along its own flow: an edge nearly parallel to a motion
    # (a skirting board's, 3 degrees off a slide along it) formally pins it, but its aliasing and blur
    # decide the answer. Then the residual's robust spread over that information gives a standard
    # deviation, optimistic as it treats pixels as independent.
    spread = 1.4826 * float(np.median(np.abs(residual)))
    values, vectors = np.linalg.eigh(hessian)
    sigma = np.full(m, np.inf)
    seen_flow = flow[ok] @ vectors  # (n, 2, m): each pixel's flow along each eigen-direction
    gradient_seen = np.stack([grad_u, grad_v], axis=1)
    for k in range(m):
        along = np.abs(np.einsum("ni,ni->n", gradient_seen, seen_flow[:, :, k]))
        cosine = along / (np.hypot(grad_u, grad_v) * np.linalg.norm(seen_flow[:, :, k], axis=1) + 1e-12)
        support = cosine > min_alignment
        if support.sum() >= min_points:
            information = float(np.sum(weight[support] * (jacobian[support] @ vectors[:, k]) ** 2))
            sigma[k] = spread / np.sqrt(max(information, 1e-30))
    pinned = vectors[:, sigma < sigma_m]
    coefficients = pinned @ (pinned.T @ coefficients)  # the poorly pinned directions keep the start's motion
    return BlindStep(start @ twist_matrix(blind @ coefficients), int(pinned.shape[1]), sigma)
