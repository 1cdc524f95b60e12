"""Property tests (hypothesis): pairing, pose round trips, input validation never crashes."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from frame_parser import CameraIntrinsics, InputError, RGBDFrame
from mapper.poses import matrix_from_tum, tum_from_matrix
from mapper.sources.tum import associate

stamps = st.lists(st.floats(0, 10, allow_nan=False), min_size=0, max_size=30)


def brute_force_associate(first, second, max_dt):
    candidates = sorted((abs(a - b), i, j) for i, a in enumerate(first) for j, b in enumerate(second)
                        if abs(a - b) < max_dt)
    used_i, used_j, pairs = set(), set(), []
    for _, i, j in candidates:
        if i not in used_i and j not in used_j:
            used_i.add(i)
            used_j.add(j)
            pairs.append((i, j))
    return sorted(pairs, key=lambda p: (first[p[0]], p[0]))


@given(stamps, stamps, st.floats(0.001, 1.0))
def test_associate_equals_the_brute_force_greedy_rule(first, second, max_dt):
    pairs = associate(np.array(first), np.array(second), max_dt)
    assert set(pairs) == set(brute_force_associate(first, second, max_dt))
    assert all(abs(first[i] - second[j]) < max_dt for i, j in pairs)


@given(arrays(np.float64, 3, elements=st.floats(-10, 10)), arrays(np.float64, 4, elements=st.floats(-1, 1)))
def test_tum_pose_round_trip(translation, quaternion):
    if np.linalg.norm(quaternion) < 1e-3:
        return
    pose = matrix_from_tum(np.concatenate([translation, quaternion]))
    assert np.allclose(pose[:3, :3] @ pose[:3, :3].T, np.eye(3), atol=1e-9)
    again = matrix_from_tum(tum_from_matrix(pose))
    np.testing.assert_allclose(again, pose, atol=1e-9)


K = CameraIntrinsics(10.0, 10.0, 3.5, 2.5, 8, 6)


@settings(max_examples=60)
@given(arrays(np.float32, (6, 8), elements=st.floats(width=32, allow_nan=True, allow_infinity=True)))
def test_frame_validation_accepts_or_raises_input_error(depth):
    rgb = np.zeros((6, 8, 3), np.uint8)
    try:
        frame = RGBDFrame(rgb, depth, K)
    except InputError:
        assert not np.all(np.isfinite(depth)) or np.any(depth < 0)
    else:
        assert np.all(frame.depth_m >= 0)
