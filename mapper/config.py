"""The project's configuration: every section, defaults in code.

``configs/default.toml`` restates the defaults; per-sensor files
(``configs/kinect_v1.toml`` ...) override the camera and sensor sections.
Load with :func:`load_config`; write the resolved form with :func:`write_resolved`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from frame_parser.config import ParserConfig, SensorConfig, from_mapping, load_toml, merge, to_toml
from frame_parser.errors import ConfigError
from frame_parser.frame import CameraIntrinsics

RESOLVED_CONFIG_NAME = "config.resolved.toml"


@dataclass(frozen=True)
class CameraConfig:
    """Intrinsics a sensor file supplies when a recording has no ``camera.json``."""

    width: int = 640
    """Image width, px."""
    height: int = 480
    """Image height, px."""
    fx: float = 525.0
    """Focal length along u, px."""
    fy: float = 525.0
    """Focal length along v, px."""
    cx: float = 319.5
    """Principal point u, px."""
    cy: float = 239.5
    """Principal point v, px."""
    depth_scale: float = 1000.0
    """Stored depth value per metre (PNG value / depth_scale = metres)."""

    def __post_init__(self) -> None:
        self.intrinsics()  # raises InputError for an impossible camera
        if not self.depth_scale > 0:
            raise ConfigError(f"camera.depth_scale must be positive, got {self.depth_scale}")

    def intrinsics(self) -> CameraIntrinsics:
        """The pinhole model of this section."""
        return CameraIntrinsics(self.fx, self.fy, self.cx, self.cy, self.width, self.height)


@dataclass(frozen=True)
class SourceConfig:
    """How recordings are read."""

    pair_max_dt_s: float = 0.02
    """Colour and depth (and ground truth) pair when their stamps differ by less, s (TUM associate.py)."""
    default_fps: float = 30.0
    """Frame rate assumed for sources without timestamps (timestamp = index / fps), Hz."""


@dataclass(frozen=True)
class SimulationConfig:
    """The synthetic building world's renderer and camera tours."""

    frames: int = 300
    """Frames per simulated sequence."""
    fps: float = 30.0
    """Frame rate of the simulated camera, Hz."""
    views: str = "tour"
    """'tour' (walk through the rooms and doors) or 'random' (independent single views)."""
    walk_speed_m_s: float = 0.5
    """Camera speed along a tour, m/s (a slow walk, as when mapping)."""
    look_around_deg_s: float = 45.0
    """Turning rate while looking around at a room's centre, degrees/s."""
    eye_height_m: float = 1.45
    """Mean camera height above the floor, m."""
    eye_height_jitter_m: float = 0.1
    """Amplitude of the camera height variation, m."""
    pitch_deg: tuple[float, float] = (-25.0, -5.0)
    """Range of camera tilt, degrees (negative looks down)."""
    roll_deg: float = 4.0
    """Amplitude of camera roll, degrees."""
    min_view_depth_m: float = 2.5
    """Random views look into the room: at least this much free floor straight ahead, m."""
    min_view_floor: float = 0.08
    """... and the floor covers at least this share of the image (a coarse ray cast checks)."""
    max_view_clutter: float = 0.4
    """... and clutter covers at most this share (not a close-up of a cabinet)."""
    noise: bool = True
    """Apply the sensor model (noise, quantization, dropout) to the rendered depth."""
    image_noise: float = 2.0
    """Standard deviation of colour noise, 8-bit levels."""
    depth_scale: float = 5000.0
    """Stored depth value per metre in the written TUM folder (TUM: 5000)."""


@dataclass(frozen=True)
class Config:
    """Everything configurable, one section per concern."""

    camera: CameraConfig | None = None
    """Fallback intrinsics for recordings without camera.json (the sensor's published values)."""
    sensor: SensorConfig = field(default_factory=SensorConfig)
    sources: SourceConfig = field(default_factory=SourceConfig)
    simulation: SimulationConfig = field(default_factory=SimulationConfig)
    parser: ParserConfig = field(default_factory=ParserConfig)


def load_config(path: str | Path | None = None) -> Config:
    """Defaults, overridden by the TOML file at ``path`` (if given).

    Raises
    ------
    ConfigError
        The file is missing, not TOML, or has an unknown key or a wrong type.
    """
    if path is None:
        return Config()
    data = load_toml(path)
    base = Config()
    try:
        if "camera" in data:
            base = Config(camera=from_mapping(CameraConfig, data.pop("camera"), "camera"))
        return merge(base, data)
    except ConfigError as error:
        raise ConfigError(f"{path}: {error}") from None


def write_resolved(config: Config, out_dir: str | Path) -> Path:
    """Write the resolved configuration as ``out_dir/config.resolved.toml``."""
    path = Path(out_dir) / RESOLVED_CONFIG_NAME
    path.write_text("# resolved configuration of this run (defaults + overrides)\n" + to_toml(config))
    return path


__all__ = ["CameraConfig", "Config", "ConfigError", "SimulationConfig", "SourceConfig",
           "load_config", "write_resolved"]
