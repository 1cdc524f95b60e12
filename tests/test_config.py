"""Configuration: defaults in code, TOML overrides, unknown keys rejected, resolved config written."""

from pathlib import Path

import pytest

from frame_parser import ConfigError
from mapper.config import RESOLVED_CONFIG_NAME, Config, load_config, write_resolved
from mapper.sources.intrinsics import PUBLISHED

CONFIGS = Path(__file__).resolve().parents[1] / "configs"


def test_default_toml_restates_the_code_defaults():
    assert load_config(CONFIGS / "default.toml") == Config()


@pytest.mark.parametrize("name", ["kinect_v1", "primesense", "tum_fr1", "tum_fr2", "tum_fr3"])
def test_sensor_files_agree_with_the_published_table(name):
    config = load_config(CONFIGS / f"{name}.toml")
    published = PUBLISHED["primesense" if name == "kinect_v1" else name]
    assert config.camera.intrinsics() == published.intrinsics
    assert config.camera.depth_scale == published.depth_scale


def test_the_realsense_file_loads_with_a_stereo_noise_model():
    config = load_config(CONFIGS / "realsense_d435.toml")
    assert config.camera.intrinsics().width == 640 and config.camera.depth_scale == 1000.0
    sensor = config.sensor
    # sigma_Z = c Z^2 and the stereo relation c = sigma_d / (f b) with sigma_d = 0.08 px
    assert abs(sensor.depth_noise_coeff_per_m - 0.08 / sensor.focal_baseline_px_m) < 1e-4
    assert sensor.max_range_m > sensor.min_range_m > 0


def test_override_keeps_other_defaults(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text("[simulation]\nframes = 7\n[sensor]\nmax_range_m = 5\n")
    config = load_config(path)
    assert config.simulation.frames == 7
    assert config.sensor.max_range_m == 5.0 and isinstance(config.sensor.max_range_m, float)
    assert config.simulation.fps == Config().simulation.fps


@pytest.mark.parametrize("text, message", [
    ("[simulation]\nframez = 7\n", r"unknown key 'simulation.framez'"),
    ("[nonsense]\na = 1\n", r"unknown key 'nonsense'"),
    ("[simulation]\nframes = \"many\"\n", r"simulation.frames: expected an integer, got a string"),
    ("[simulation]\nnoise = 1\n", r"simulation.noise: expected true or false"),
    ("[simulation]\npitch_deg = [1.0]\n", r"simulation.pitch_deg: expected 2 values"),
    ("[camera]\nfx = -5.0\n", r"focal lengths must be positive|camera"),
    ("simulation = 3\n", r"expected a table"),
    ("[simulation\n", r"not valid TOML"),
    ("[mapper.odometry]\nmethod = \"icp\"\n", r"mapper.odometry.method must be one of hybrid"),
    ("[mapper.odometry]\ndepth_downsample = \"median\"\n", r"depth_downsample must be one of mean, nearest"),
])
def test_bad_config_names_the_file_and_key(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message) as info:
        load_config(path)
    assert str(path) in str(info.value)


def test_missing_config_file(tmp_path):
    with pytest.raises(ConfigError, match="no such file"):
        load_config(tmp_path / "absent.toml")


def test_resolved_config_round_trips(tmp_path):
    config = load_config(CONFIGS / "tum_fr2.toml")
    path = write_resolved(config, tmp_path)
    assert path.name == RESOLVED_CONFIG_NAME
    assert load_config(path) == config
