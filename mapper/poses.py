"""Rigid poses and the trajectory file formats we read and write.

Poses are 4x4 float64 ``world_from_camera`` matrices (camera-to-world).
TUM: ``timestamp tx ty tz qx qy qz qw`` per line, quaternion scalar last.
Redwood / Open3D ``.log``: a header ``i j k`` then the 4 rows of the matrix.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from frame_parser.errors import InputError


def matrix_from_tum(values: np.ndarray) -> np.ndarray:
    """(7,) ``tx ty tz qx qy qz qw`` -> (4, 4) float64 pose (quaternion normalized)."""
    values = np.asarray(values, np.float64)
    pose = np.eye(4)
    quaternion = values[3:7]
    norm = np.linalg.norm(quaternion)
    if not np.isfinite(norm) or norm < 1e-9:
        raise ValueError("quaternion has zero length")
    pose[:3, :3] = Rotation.from_quat(quaternion / norm).as_matrix()
    pose[:3, 3] = values[:3]
    return pose


def tum_from_matrix(pose: np.ndarray) -> np.ndarray:
    """(4, 4) pose -> (7,) ``tx ty tz qx qy qz qw`` with qw >= 0."""
    quaternion = Rotation.from_matrix(pose[:3, :3]).as_quat()
    if quaternion[3] < 0:
        quaternion = -quaternion
    return np.concatenate([pose[:3, 3], quaternion])


def read_tum_trajectory(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read a TUM trajectory file.

    Returns
    -------
    timestamps : (N,) float64
        Seconds, in file order.
    world_from_camera : (N, 4, 4) float64
    """
    path = Path(path)
    stamps, poses = [], []
    for number, line in enumerate(_read_lines(path), start=1):
        fields = line.split()
        if not fields or fields[0].startswith("#"):
            continue
        if len(fields) != 8:
            raise InputError(f"{path}:{number}: expected 8 values 'timestamp tx ty tz qx qy qz qw', got {len(fields)}")
        try:
            values = np.array([float(f) for f in fields])
            if not np.all(np.isfinite(values)):
                raise ValueError("not finite")
            pose = matrix_from_tum(values[1:])
        except ValueError as error:
            raise InputError(f"{path}:{number}: not a valid pose ({error})") from None
        stamps.append(values[0])
        poses.append(pose)
    return np.array(stamps, np.float64), np.array(poses, np.float64).reshape(-1, 4, 4)


def blend_poses(first: np.ndarray, second: np.ndarray, weight: float) -> np.ndarray:
    """(4, 4) pose ``weight`` of the way from ``first`` to ``second``: rotation slerped, translation lerped."""
    pose = np.eye(4)
    turn = Rotation.from_matrix(first[:3, :3].T @ second[:3, :3]).as_rotvec()
    pose[:3, :3] = first[:3, :3] @ Rotation.from_rotvec(weight * turn).as_matrix()
    pose[:3, 3] = (1.0 - weight) * first[:3, 3] + weight * second[:3, 3]
    return pose


def write_tum_trajectory(path: str | Path, timestamps: np.ndarray, world_from_camera: np.ndarray) -> None:
    """Write ``timestamp tx ty tz qx qy qz qw`` lines (camera-to-world)."""
    lines = ["# timestamp tx ty tz qx qy qz qw (world_from_camera)"]
    for stamp, pose in zip(timestamps, world_from_camera):
        lines.append(f"{stamp:.6f} " + " ".join(f"{v:.9f}" for v in tum_from_matrix(pose)))
    Path(path).write_text("\n".join(lines) + "\n")


def read_redwood_log(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read an Open3D / Redwood ``.log`` trajectory.

    Returns
    -------
    frame_ids : (N,) int64
        The first integer of each block's header: the frame the pose belongs to.
    world_from_camera : (N, 4, 4) float64
        In file order.
    """
    path = Path(path)
    rows = [line.split() for line in _read_lines(path) if line.strip()]
    if len(rows) % 5:
        raise InputError(f"{path}: expected blocks of 5 lines (a header and 4 matrix rows), got {len(rows)} lines")
    poses, frame_ids = [], []
    for block in range(len(rows) // 5):
        header, *matrix = rows[5 * block: 5 * block + 5]
        try:
            pose = np.array([[float(v) for v in row] for row in matrix], np.float64)
        except ValueError:
            raise InputError(f"{path}:{5 * block + 2}: matrix rows must be numbers") from None
        if pose.shape != (4, 4) or not np.all(np.isfinite(pose)) or len(header) != 3 or not header[0].isdigit():
            raise InputError(f"{path}:{5 * block + 1}: malformed pose block")
        frame_ids.append(int(header[0]))
        poses.append(pose)
    return np.array(frame_ids, np.int64), np.array(poses, np.float64).reshape(-1, 4, 4)


def write_redwood_log(path: str | Path, world_from_camera: np.ndarray) -> None:
    """Write poses as an Open3D / Redwood ``.log`` file."""
    lines = []
    n = len(world_from_camera)
    for i, pose in enumerate(world_from_camera):
        lines.append(f"{i} {i} {i + 1 if i + 1 < n else 0}")
        lines.extend(" ".join(f"{v:.8f}" for v in row) for row in pose)
    Path(path).write_text("\n".join(lines) + "\n")


def _read_lines(path: Path) -> list[str]:
    try:
        return path.read_text().splitlines()
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text file") from None
    except OSError as error:
        raise InputError(f"{path}: cannot read ({error.strerror or error})") from None
