"""Shared fixtures: tiny recordings written by the tests themselves.

Nothing here is committed data; every image is generated in a temporary folder.
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

SHARED_DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
W, H = 64, 48
TINY_CAMERA = {"width": W, "height": H, "fx": 50.0, "fy": 50.0, "cx": 31.5, "cy": 23.5}


def shared_dataset(name: str) -> Path:
    """Path of a benchmark folder in ../shared/data, or skip the test with the reason."""
    path = SHARED_DATA / name
    if not path.is_dir():
        pytest.skip(f"{path} is absent (only developers' machines and CI have ../shared/data)")
    return path


def write_pair(color_path: Path, depth_path: Path, seed: int, depth_mm: float = 2000.0,
               size: tuple[int, int] = (W, H), depth_scale: float = 1000.0) -> np.ndarray:
    """Write a random colour PNG/JPEG and a uint16 depth PNG; return the depth in metres."""
    rng = np.random.default_rng(seed)
    w, h = size
    colour = rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
    depth_m = (depth_mm / 1000.0) + 0.1 * rng.random((h, w))
    depth_m[0, 0] = 0.0  # a missing reading
    color_path.parent.mkdir(parents=True, exist_ok=True)
    depth_path.parent.mkdir(parents=True, exist_ok=True)
    assert cv2.imwrite(str(color_path), colour)
    stored = np.round(depth_m * depth_scale).astype(np.uint16)
    assert cv2.imwrite(str(depth_path), stored)
    return stored.astype(np.float32) / np.float32(depth_scale)


def make_tum(root: Path, n: int = 5, dt: float = 1 / 30, depth_offset: float = 0.004,
             camera: dict | None = TINY_CAMERA, groundtruth: bool = True) -> Path:
    """A TUM folder of ``n`` frames; depth stamps trail colour by ``depth_offset`` s."""
    root.mkdir(parents=True, exist_ok=True)
    rgb_lines, depth_lines, gt_lines = ["# colour"], ["# depth"], ["# timestamp tx ty tz qx qy qz qw"]
    for i in range(n):
        t = 100.0 + i * dt
        name_c, name_d = f"rgb/{t:.6f}.png", f"depth/{t + depth_offset:.6f}.png"
        write_pair(root / name_c, root / name_d, seed=i, depth_scale=5000.0)
        rgb_lines.append(f"{t:.6f} {name_c}")
        depth_lines.append(f"{t + depth_offset:.6f} {name_d}")
        gt_lines.append(f"{t + 0.001:.6f} {0.1 * i} 0 0 0 0 0 1")
    (root / "rgb.txt").write_text("\n".join(rgb_lines) + "\n")
    (root / "depth.txt").write_text("\n".join(depth_lines) + "\n")
    if groundtruth:
        (root / "groundtruth.txt").write_text("\n".join(gt_lines) + "\n")
    if camera is not None:
        (root / "camera.json").write_text(json.dumps({**camera, "depth_scale": 5000.0}))
    return root


def make_redwood(root: Path, n: int = 4, color_dir: str = "image", camera: dict | None = TINY_CAMERA) -> Path:
    """A Redwood folder of ``n`` frames (JPEG colour, PNG depth at 1000 per metre) with a trajectory.log."""
    lines = []
    for i in range(n):
        write_pair(root / color_dir / f"{i:05d}.jpg", root / "depth" / f"{i:05d}.png", seed=10 + i)
        pose = np.eye(4)
        pose[0, 3] = 0.05 * i
        lines.append(f"{i} {i} {i + 1}")
        lines += [" ".join(f"{v:.8f}" for v in row) for row in pose]
    (root / "trajectory.log").write_text("\n".join(lines) + "\n")
    if camera is not None:
        (root / "camera.json").write_text(json.dumps({**camera, "depth_scale": 1000.0}))
    return root


@pytest.fixture
def tum_folder(tmp_path: Path) -> Path:
    return make_tum(tmp_path / "rgbd_dataset_tiny")


@pytest.fixture
def redwood_folder(tmp_path: Path) -> Path:
    return make_redwood(tmp_path / "redwood_tiny")


SPECS = Path(__file__).resolve().parents[1] / "datasets" / "synthetic"


def synthetic_source(spec_name: str, frames: int, views: str = "random", seed: int | None = None, noise: bool = True):
    """A SyntheticSource of ``datasets/synthetic/<spec_name>`` (or ``synthetic:N``) with test-sized settings."""
    import dataclasses

    from mapper.config import Config
    from mapper.sources.synthetic.source import SyntheticSource, parse_synthetic

    name = spec_name if spec_name.startswith("synthetic:") else str(SPECS / spec_name)
    spec, spec_seed = parse_synthetic(name)
    config = Config()
    config = dataclasses.replace(config, simulation=dataclasses.replace(config.simulation, frames=frames, views=views,
                                                                        noise=noise))
    return SyntheticSource(spec, config, spec_seed if seed is None else seed, spec_name)
