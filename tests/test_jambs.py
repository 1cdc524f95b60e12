"""Door jambs: found at the sides of a doorway, associated across keyframes, and fixing position along a corridor."""

import dataclasses

import numpy as np
import pytest

from mapper.config import Config, GraphConfig, JambConfig
from mapper.graph import JAMB_ID_BASE, WallGraph
from mapper.jambs import observe_jambs
from mapper.observe import KeyframeObservation, WallObservation
from mapper.session import _associate_jambs
from tests.test_mapper import pose

SHORT = 0.97  # odometry reads each step along the corridor this much of its length
UP_C = np.array([0.0, -1.0, 0.0])  # a level camera: x right, y down, z forward; the floor 1.4 m below


def stretches(*pairs, depth=2.0):
    """(K, 2, 3) floor-height stretches of the wall z = ``depth`` (camera frame), from x0 to x1 each."""
    return np.array([[[x0, 1.4, depth], [x1, 1.4, depth]] for x0, x1 in pairs], np.float64).reshape(-1, 2, 3)


def facing_wall(measured, through, depth=2.0):
    """The wall z = ``depth`` in front of the camera, its measured and seen-through stretches."""
    extent = stretches(*measured, depth=depth)
    return WallObservation(np.array([0.0, 0.0, -1.0]), -depth, extent, (0.0, 2.5), 5000,
                           through_c=stretches(*through, depth=depth), measured_c=extent)


def keyframe(*walls):
    return KeyframeObservation(0, UP_C, 1.4, None, tuple(walls), np.zeros((0, 3)))


@pytest.mark.parametrize("through", [[(-0.5, 0.4)], [(-0.5, -0.1)]], ids=["seen through", "far part edge-on"])
def test_the_two_sides_of_a_doorway_seen_through_are_jambs_across_the_wall(through):
    # Seen along a corridor, the rays through a door's far part meet its far reveal: the stretch seen through
    # stops short of the far side, which is still the end of the next measured stretch.
    jambs = observe_jambs(keyframe(facing_wall([(-2.0, -0.5), (0.4, 2.0)], through)), JambConfig(enabled=True))
    assert len(jambs) == 2
    by_side = {round(float(j.normal_c[0])): j for j in jambs}
    # The jamb's normal runs along the wall into the opening; its plane passes through the stretch's end.
    assert np.allclose(by_side[1].normal_c, [1.0, 0.0, 0.0]) and by_side[1].offset_m == pytest.approx(-0.5)
    assert np.allclose(by_side[-1].normal_c, [-1.0, 0.0, 0.0]) and by_side[-1].offset_m == pytest.approx(-0.4)
    for jamb in jambs:  # its extent: a short stretch across the wall at the edge
        (a, b), = jamb.extent_c
        assert abs(a[0] - b[0]) < 1e-9 and min(a[2], b[2]) < 2.0 < max(a[2], b[2]) and abs(b[2] - a[2]) < 0.2


@pytest.mark.parametrize("case", ["no opening", "barely seen through", "narrow gap", "wide gap", "short stretch",
                                  "far away", "opening elsewhere"])
def test_a_wall_end_is_no_jamb_without_a_doorway_seen_through_beside_it(case):
    measured, through, depth = [(-2.0, -0.5), (0.4, 2.0)], [(-0.5, 0.4)], 2.0
    if case == "no opening":  # the stretch ends where the view ends, or where something in front hides it
        through = []
    elif case == "narrow gap":  # a gap in the readings, not a doorway
        measured, through = [(-2.0, -0.1), (0.2, 2.0)], [(-0.1, 0.2)]
    elif case == "barely seen through":  # a gap in the wall's readings (something in front), not a doorway
        through = [(-0.5, -0.4)]
    elif case == "wide gap":  # two walls' ends far apart: no door between them
        measured, through = [(-3.0, -1.5), (1.5, 3.0)], [(-1.5, 1.5)]
    elif case == "short stretch":  # a sliver of wall is no reliable end
        measured = [(-0.6, -0.5), (0.4, 0.5)]
    elif case == "far away":
        depth = 4.0
    elif case == "opening elsewhere":
        through = [(1.0, 1.8)]
        measured = [(-2.0, -0.5)]
    assert observe_jambs(keyframe(facing_wall(measured, through, depth)), JambConfig(enabled=True)) == ()
    assert observe_jambs(keyframe(facing_wall([(-2.0, -0.5), (0.4, 2.0)], [(-0.5, 0.4)])),
                         JambConfig(enabled=False)) == ()


def test_one_jamb_seen_twice_is_one_landmark_and_a_jamb_of_another_wall_another():
    config = dataclasses.replace(Config().mapper, jambs=JambConfig(enabled=True))
    graph = WallGraph(config.graph)
    jambs = []
    here = pose(0.0, 0.0, 0.0, pitch_deg=0.0)
    first = observe_jambs(keyframe(facing_wall([(-2.0, -0.5), (0.4, 2.0)], [(-0.5, 0.4)])), config.jambs)
    factors = _associate_jambs(first, 0, here, graph, jambs, config)
    assert len(jambs) == 2 and sorted(j for j, *_ in factors) == [JAMB_ID_BASE, JAMB_ID_BASE + 1]
    graph.add_keyframe(0, here, walls=factors)
    # From 0.5 m to the right the same doorway: its ends 0.5 m further left in the camera frame.
    moved = here.copy()
    moved[:3, 3] += here[:3, :3] @ np.array([0.5, 0.0, 0.0])
    again = observe_jambs(keyframe(facing_wall([(-2.5, -1.0), (-0.1, 1.5)], [(-1.0, -0.1)])), config.jambs)
    assert sorted(j for j, *_ in _associate_jambs(again, 1, moved, graph, jambs, config)) == \
        [JAMB_ID_BASE, JAMB_ID_BASE + 1]
    assert len(jambs) == 2 and all(len(lm.observations) == 2 for lm in jambs)
    # A doorway at the same place along a wall 1 m farther: other jambs.
    farther = observe_jambs(keyframe(facing_wall([(-2.5, -1.0), (-0.1, 1.5)], [(-1.0, -0.1)], depth=3.0)),
                            config.jambs)
    assert sorted(j for j, *_ in _associate_jambs(farther, 1, moved, graph, jambs, config)) == \
        [JAMB_ID_BASE + 2, JAMB_ID_BASE + 3]


def corridor_walls(world_from_camera, jamb_x=None):
    """Measurements (for ``WallGraph.add_keyframe``) of a corridor along x (walls y = 0 and y = 2) and,
    given ``jamb_x``, of a door jamb there (the plane x = jamb_x, normal +x)."""
    camera_from_world = np.linalg.inv(world_from_camera)
    out = []
    planes = [(0, np.array([0.0, 1.0, 0.0]), 0.0), (1, np.array([0.0, -1.0, 0.0]), -2.0)]
    if jamb_x is not None:
        planes.append((JAMB_ID_BASE, np.array([1.0, 0.0, 0.0]), jamb_x))
    for j, normal_w, offset_w in planes:
        normal_c = camera_from_world[:3, :3] @ normal_w
        d_c = offset_w - normal_w @ world_from_camera[:3, 3]  # n_c . x_c = o - n_w . t
        out.append((j, normal_w, normal_c, float(d_c)))
    return out


@pytest.mark.parametrize("with_jamb", [False, True])
def test_a_jamb_seen_going_out_and_coming_back_fixes_position_along_a_corridor(with_jamb):
    # Walk 2.5 m along a corridor and back; odometry reads every step 3 % short along it (a corridor's
    # blind direction). The corridor's walls fix heading and the distance to each side, not how far along.
    # A jamb at x = 3 seen on the way out from x <= 0.5 and on the way back from the turn fixes that.
    xs = list(np.arange(0.0, 2.51, 0.25)) + list(np.arange(2.25, -0.01, -0.25))
    truth = [pose(-90.0 if k < 11 else 90.0, x, 1.0, pitch_deg=0.0) for k, x in enumerate(xs)]  # facing the walk
    graph = WallGraph(GraphConfig())
    estimate = truth[0]
    for k, world_from_camera in enumerate(truth):
        between = None
        if k:
            between = np.linalg.inv(truth[k - 1]) @ world_from_camera
            between[:3, 3] *= SHORT
            estimate = graph.pose(k - 1) @ between
        up_c = np.linalg.inv(world_from_camera)[:3, :3] @ np.array([0.0, 0.0, 1.0])
        facing_jamb = k < 11 and xs[k] <= 0.5 or k in (10, 11)
        walls = corridor_walls(world_from_camera, 3.0 if with_jamb and facing_jamb else None)
        graph.add_keyframe(k, estimate, k - 1 if k else None, between, True,
                           floor_c=(up_c, -world_from_camera[2, 3]), walls=walls)
    error_at_turn = abs(graph.pose(10)[0, 3] - truth[10][0, 3])
    if with_jamb:
        # Half of it taken out: the links claim 2 cm each, so ten of them are not overruled by 3 cm jambs alone
        # (and the jamb's residual is Huber-weighted when it comes in).
        assert error_at_turn < 0.04
    else:
        assert error_at_turn > 0.07  # 3 % of 2.5 m: the drift is real without the jamb
