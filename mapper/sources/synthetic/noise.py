"""A Kinect-v1 depth model: triangulation noise, quantization and dropout.

Structured light measures disparity w = f b / Z. Gaussian noise on w with
1/8-pixel quantization gives a depth error that grows as Z^2
(sigma_Z ~= 1.425e-3 Z^2 m; Khoshelham & Elberink, Sensors 2012). Readings
drop out beyond the working range, at grazing incidence, along depth edges
(the projector's shadow) and on glass.
"""

from __future__ import annotations

import numpy as np

from frame_parser.config import SensorConfig


def apply_sensor_model(depth_m: np.ndarray, cos_incidence: np.ndarray, glass: np.ndarray,
                       sensor: SensorConfig, rng: np.random.Generator) -> np.ndarray:
    """Turn an exact depth image into what the sensor would report.

    Parameters
    ----------
    depth_m : (H, W) float32
        Exact depth (z), metres; 0 where a ray hits nothing.
    cos_incidence : (H, W) float
        |cos| of the angle between each pixel's ray and the surface normal.
    glass : (H, W) bool
        Pixels that see glass (no return).
    sensor : SensorConfig
    rng : numpy Generator

    Returns
    -------
    depth_m : (H, W) float32
        Noisy, quantized depth, 0 = missing.
    """
    z = depth_m.astype(np.float64)
    valid = z > 0
    fb = sensor.focal_baseline_px_m
    disparity = np.where(valid, fb / np.where(valid, z, 1.0), 0.0)
    disparity = disparity + rng.normal(0.0, sensor.disparity_noise_px, z.shape)
    step = sensor.disparity_step_px
    disparity = np.round(disparity / step) * step
    valid &= disparity > 0
    noisy = np.where(valid, fb / np.where(valid, disparity, 1.0), 0.0)

    keep = valid & ~glass & (z >= sensor.min_range_m)
    # Range: certain beyond max_range_m, rising linearly over the ramp before it.
    ramp_start = sensor.max_range_m - sensor.dropout_ramp_m
    p_range = np.clip((z - ramp_start) / max(sensor.dropout_ramp_m, 1e-6), 0.0, 1.0)
    keep &= rng.random(z.shape) >= p_range
    keep &= cos_incidence >= np.cos(np.radians(sensor.grazing_angle_deg))
    keep &= rng.random(z.shape) >= sensor.random_dropout_prob
    edges = depth_edges(depth_m, sensor.edge_jump_m)
    keep &= ~(edges & (rng.random(z.shape) < sensor.edge_dropout_prob))
    return np.where(keep, noisy, 0.0).astype(np.float32)


def depth_edges(depth_m: np.ndarray, jump_m: float) -> np.ndarray:
    """(H, W) bool: pixels next to a depth jump larger than ``jump_m`` (or next to no return)."""
    z = depth_m.astype(np.float64)
    padded = np.pad(z, 1, mode="edge")
    edges = np.zeros(z.shape, bool)
    for dy, dx in ((0, 1), (1, 0), (0, -1), (-1, 0)):
        neighbour = padded[1 + dy: 1 + dy + z.shape[0], 1 + dx: 1 + dx + z.shape[1]]
        edges |= np.abs(neighbour - z) > jump_m
    return edges
