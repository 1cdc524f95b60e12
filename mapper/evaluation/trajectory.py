"""Absolute trajectory error in the TUM RGB-D benchmark's convention.

Estimated and ground-truth poses are paired by timestamp (nearest, within
``max_dt_s``, each used once, as ``associate.py``), the estimate is aligned to
the ground truth by the rigid (rotation + translation, no scale) least-squares
transform of Horn / Umeyama over the paired camera positions, and the ATE is
the RMSE of the remaining position differences (Sturm et al., IROS 2012).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mapper.sources.tum import associate


@dataclass(frozen=True)
class TrajectoryError:
    """ATE of one trajectory against ground truth.

    Attributes
    ----------
    rmse_m, mean_m, median_m, max_m : float
        Statistics of the aligned position errors, m.
    pairs : int
        Poses paired by timestamp.
    gt_from_estimate : (4, 4) float64
        The rigid alignment applied to the estimate.
    """

    rmse_m: float
    mean_m: float
    median_m: float
    max_m: float
    pairs: int
    gt_from_estimate: np.ndarray

    def to_dict(self) -> dict:
        return {"ate_rmse_m": self.rmse_m, "ate_mean_m": self.mean_m, "ate_median_m": self.median_m,
                "ate_max_m": self.max_m, "pairs": self.pairs,
                "gt_from_estimate": np.round(self.gt_from_estimate, 9).tolist()}


def nearest_rotation(matrix: np.ndarray) -> np.ndarray:
    """(3, 3) the rotation nearest a matrix in the Frobenius norm (SVD, reflection removed)."""
    u, _, vt = np.linalg.svd(matrix)
    sign = np.eye(3)
    sign[2, 2] = np.sign(np.linalg.det(u @ vt)) or 1.0
    return u @ sign @ vt


def rigid_alignment(source: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(4, 4) rigid transform T minimizing sum |target - T source|^2 (Umeyama 1991, scale fixed to 1).

    Parameters
    ----------
    source, target : (N, 3) float
        Paired points, N >= 1 (N >= 3 non-collinear for a unique rotation).
    """
    source, target = np.asarray(source, np.float64), np.asarray(target, np.float64)
    mu_s, mu_t = source.mean(axis=0), target.mean(axis=0)
    rotation = nearest_rotation((target - mu_t).T @ (source - mu_s))
    transform = np.eye(4)
    transform[:3, :3] = rotation
    transform[:3, 3] = mu_t - rotation @ mu_s
    return transform


def absolute_trajectory_error(estimate_stamps: np.ndarray, estimate_poses: np.ndarray, gt_stamps: np.ndarray,
                              gt_poses: np.ndarray, max_dt_s: float = 0.02) -> TrajectoryError:
    """ATE RMSE of ``estimate`` (N, 4, 4) world_from_camera against ``gt`` (M, 4, 4), TUM convention.

    Raises
    ------
    ValueError
        Fewer than 3 poses pair within ``max_dt_s``.
    """
    finite = np.isfinite(gt_poses[:, 0, 0])
    gt_stamps, gt_poses = np.asarray(gt_stamps)[finite], np.asarray(gt_poses)[finite]
    pairs = associate(np.asarray(estimate_stamps, np.float64), gt_stamps, max_dt_s)
    if len(pairs) < 3:
        raise ValueError(f"only {len(pairs)} poses pair with the ground truth within {max_dt_s} s")
    est = np.array([estimate_poses[i][:3, 3] for i, _ in pairs])
    ref = np.array([gt_poses[j][:3, 3] for _, j in pairs])
    alignment = rigid_alignment(est, ref)
    error = np.linalg.norm(est @ alignment[:3, :3].T + alignment[:3, 3] - ref, axis=1)
    return TrajectoryError(float(np.sqrt(np.mean(error**2))), float(error.mean()), float(np.median(error)),
                           float(error.max()), len(pairs), alignment)


def pose_alignment(estimate_poses: np.ndarray, gt_poses: np.ndarray) -> np.ndarray:
    """(4, 4) rigid transform from paired full poses: the chordal mean of gt R_est^T, then the mean offset.

    Unlike :func:`rigid_alignment` it is determined when the camera barely moved
    (a look-around from one spot), because orientations fix the rotation.
    """
    rotation = nearest_rotation(sum(g[:3, :3] @ e[:3, :3].T for e, g in zip(estimate_poses, gt_poses)))
    transform = np.eye(4)
    transform[:3, :3] = rotation
    transform[:3, 3] = np.mean([g[:3, 3] - rotation @ e[:3, 3] for e, g in zip(estimate_poses, gt_poses)], axis=0)
    return transform


def plan_alignment(estimate_stamps: np.ndarray, estimate_poses: np.ndarray, gt_stamps: np.ndarray,
                   gt_poses: np.ndarray, max_dt_s: float = 0.02, min_spread_m: float = 0.5) -> np.ndarray:
    """gt_from_estimate for scoring a map: the ATE's position alignment when the positions span at least
    ``min_spread_m`` in two directions, else the orientation-aware :func:`pose_alignment`."""
    finite = np.isfinite(gt_poses[:, 0, 0])
    gt_stamps, gt_poses = np.asarray(gt_stamps)[finite], np.asarray(gt_poses)[finite]
    pairs = associate(np.asarray(estimate_stamps, np.float64), gt_stamps, max_dt_s)
    est = np.array([estimate_poses[i] for i, _ in pairs])
    ref = np.array([gt_poses[j] for _, j in pairs])
    spread = np.linalg.svd(ref[:, :3, 3] - ref[:, :3, 3].mean(axis=0), compute_uv=False) / np.sqrt(len(ref))
    if len(spread) >= 2 and spread[1] >= min_spread_m / 2:
        return rigid_alignment(est[:, :3, 3], ref[:, :3, 3])
    return pose_alignment(est, ref)
