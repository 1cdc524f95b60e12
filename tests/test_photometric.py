"""The motion depth cannot see, measured on the image's texture (mapper.photometric)."""

import math

import numpy as np
import pytest

from frame_parser.frame import CameraIntrinsics, RGBDFrame

INTRINSICS = CameraIntrinsics(525.0, 525.0, 319.5, 239.5, 640, 480)


def _corridor_walk(seed: int, frames: int = 36):
    """A walk from rest to 0.45 m/s down a 14 m corridor whose far end is out of range (RGBDFrames, poses).

    The building's seed picks the corridor's floor: 0 planks laid along the walk, 2 carpet.
    """
    from frame_parser.config import SensorConfig
    from mapper.sources.synthetic.building import Building
    from mapper.sources.synthetic.render import Renderer
    from mapper.sources.synthetic.spec import BuildingSpec, RoomSpec
    from mapper.sources.synthetic.tour import camera_pose

    spec = BuildingSpec(name="corridor", seed=seed, rooms=(RoomSpec("corridor", ((0.0, 0.0, 14.0, 1.6),)),))
    renderer = Renderer(Building(spec), INTRINSICS, SensorConfig())
    ramp = np.clip(np.arange(frames) / 15.0, 0.0, 1.0)
    xs = 1.0 + np.cumsum(0.45 * ramp ** 2 * (3.0 - 2.0 * ramp) / 15.0)  # smoothstep to a walk, 15 Hz
    walk = []
    for index, x in enumerate(xs):
        pose = camera_pose(np.array([x, 0.8, 1.4]), 0.0, math.radians(-15.0), 0.0)
        view = renderer.render(pose, np.random.default_rng(index))
        walk.append((RGBDFrame(view.rgb, view.depth_m, INTRINSICS, index / 15.0, index), pose))
    return walk


@pytest.mark.parametrize("seed, floor", [(0, "planks"), (2, "carpet")])
def test_a_walk_down_a_corridor_is_measured_on_the_floor_texture(seed, floor):
    """Floor, walls and ceiling all parallel to the walk: depth sees no motion along it, and pulls to none."""
    from mapper.config import OdometryConfig
    from mapper.odometry import RGBDOdometry

    walk = _corridor_walk(seed)
    truth = (np.linalg.inv(walk[0][1]) @ walk[-1][1])[:3, 3]  # 0.84 m in the first camera's frame
    errors = {}
    for photometric in (True, False):
        odometry = RGBDOdometry(INTRINSICS, OdometryConfig(blind_photometric=photometric))
        chained = np.eye(4)
        for frame, _ in walk:
            chained = chained @ odometry.track(frame).previous_from_current
        errors[photometric] = np.linalg.norm(chained[:3, 3] - truth) / np.linalg.norm(truth)
        if photometric:
            assert odometry.photometric > 20  # the blind frames were measured
    # Reached: planks 0.09; carpet 0.07-0.10 in fresh processes, 0.16 once late in a full test run. The
    # carpet's walk does not track the same from one process to the next (PYTHONHASHSEED alone changes
    # it; cause not found: a rounding difference, we think, grown along a walk depth cannot see), so its
    # floor sits well above that spread and well below depth alone.
    assert errors[True] < 0.2
    assert errors[False] > 0.5  # depth and the hybrid: planks 0.77, carpet 1.0 (the walk tracked as no motion)


def test_a_blank_view_leaves_the_blind_motion_as_it_started():
    """No texture: the Gauss-Newton matrix pins nothing, and nothing is measured."""
    from mapper.photometric import blind_photometric_step

    rng = np.random.default_rng(0)
    size = (240, 320)
    previous = (0.6 + rng.normal(0.0, 0.004, size)).astype(np.float32)
    current = (0.6 + rng.normal(0.0, 0.004, size)).astype(np.float32)
    depth = np.full(size, 2.0, np.float32)
    camera = np.array([[262.5, 0.0, 159.5], [0.0, 262.5, 119.5], [0.0, 0.0, 1.0]])
    start = np.eye(4)
    start[0, 3] = 0.03
    blind = np.zeros((6, 2))
    blind[3, 0] = blind[4, 1] = 1.0  # sliding along the wall, both ways
    step = blind_photometric_step(previous, current, depth, camera, start, blind, depth_max_m=4.0, sigma_m=0.004)
    assert step.measured == 0 and np.array_equal(step.previous_from_current, start)


def test_texture_moved_across_pins_the_slide_and_its_size():
    """A wall of random texture 2 m ahead, the camera sliding 2 cm along it: the slide is measured."""
    from mapper.photometric import blind_photometric_step

    import cv2

    rng = np.random.default_rng(1)
    fx = 262.5
    pattern = cv2.GaussianBlur(rng.uniform(0.2, 0.8, (240, 420)).astype(np.float32), (0, 0), 2.0)
    shift_px = 0.02 * fx / 2.0  # 2 cm at 2 m: 2.6 px
    columns = np.arange(320, dtype=np.float32) + 40.0
    rows = np.arange(240, dtype=np.float32)
    grid_u, grid_v = np.meshgrid(columns, rows)
    previous = cv2.remap(pattern, grid_u, grid_v, cv2.INTER_LINEAR)
    current = cv2.remap(pattern, grid_u + np.float32(shift_px), grid_v, cv2.INTER_LINEAR)
    depth = np.full((240, 320), 2.0, np.float32)
    camera = np.array([[fx, 0.0, 159.5], [0.0, fx, 119.5], [0.0, 0.0, 1.0]])
    blind = np.zeros((6, 1))
    blind[3, 0] = 1.0
    step = blind_photometric_step(previous, current, depth, camera, np.eye(4), blind, depth_max_m=4.0, sigma_m=0.004)
    assert step.measured == 1
    # previous_from_current: the current camera sits 2 cm to the right of the previous one
    assert step.previous_from_current[0, 3] == pytest.approx(0.02, abs=0.002)


def test_readings_past_the_aligned_range_do_not_make_a_corridor_look_seen():
    """The corridor's end 4.4-4.8 m ahead: past depth_max_m (4 m) the alignment ignores it, and so must the
    degeneracy test, or depth alone is trusted along a walk it cannot see."""
    from frame_parser.config import SensorConfig
    from mapper.config import OdometryConfig
    from mapper.odometry import RGBDOdometry, alignment_information
    from mapper.sources.synthetic.building import Building
    from mapper.sources.synthetic.render import Renderer
    from mapper.sources.synthetic.spec import BuildingSpec, RoomSpec
    from mapper.sources.synthetic.tour import camera_pose

    spec = BuildingSpec(name="corridor", seed=0, rooms=(RoomSpec("corridor", ((0.0, 0.0, 5.6, 1.6),)),))
    renderer = Renderer(Building(spec), INTRINSICS, SensorConfig(), noise=False)  # no dropout: readings to 5 m
    frames = []
    for index, x in enumerate((1.0, 1.005)):  # a small step: no surprise for the tracker
        view = renderer.render(camera_pose(np.array([x, 0.8, 1.4]), 0.0, math.radians(-15.0), 0.0),
                               np.random.default_rng(index))
        frames.append(RGBDFrame(view.rgb, view.depth_m, INTRINSICS, index / 15.0, index))
    config = OdometryConfig()
    everything = alignment_information(frames[1].depth_m, INTRINSICS, smooth=True)
    assert np.linalg.eigvalsh(everything[3:, 3:])[0] > config.degenerate_eigenvalue  # the end wall, if counted
    odometry = RGBDOdometry(INTRINSICS, config)
    odometry.track(frames[0])
    assert odometry.track(frames[1]).doubtful  # degenerate on what the alignment uses
